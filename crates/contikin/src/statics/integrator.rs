//! One explicit Runge–Kutta step of the rod's state and its tendons' path lengths.
//!
//! The shots use J. C. Butcher's seven-stage method of order 6 (its order checked by the test
//! below): on the tdcr-modeling robot its error falls as h⁶, and 12 steps per segment (84 derivatives) put the tip nearer the 256-step answer
//! (1.2e-4 mm at worst over the 40 reference cases) than classic fourth-order Runge–Kutta did
//! with 32 (128 derivatives, 2.9e-4 mm); see the test
//! `twelve_steps_are_within_a_fifth_of_a_micrometre_of_256_on_the_reference_cases` in
//! `crates/contikin/tests/statics.rs`.

use nalgebra::SVector;

use super::rod::{Derivative, State};
use crate::MAX_TENDONS;

/// An explicit Runge–Kutta method with `S` stages: the strictly lower-triangular `a` (row i
/// holds stage i's weights of the stages before it) and the weights `b`.
pub(crate) struct Tableau<const S: usize> {
    pub a: [[f64; S]; S],
    pub b: [f64; S],
}

/// Butcher's order-6 method with seven stages (nodes 0, 1/3, 2/3, 1/3, 1/2, 1/2, 1).
pub(crate) const BUTCHER_6: Tableau<7> = Tableau {
    a: [
        [0.0; 7],
        [1.0 / 3.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [0.0, 2.0 / 3.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0 / 12.0, 1.0 / 3.0, -1.0 / 12.0, 0.0, 0.0, 0.0, 0.0],
        [
            -1.0 / 16.0,
            9.0 / 8.0,
            -3.0 / 16.0,
            -3.0 / 8.0,
            0.0,
            0.0,
            0.0,
        ],
        [0.0, 9.0 / 8.0, -3.0 / 8.0, -3.0 / 4.0, 1.0 / 2.0, 0.0, 0.0],
        [
            9.0 / 44.0,
            -9.0 / 11.0,
            63.0 / 44.0,
            18.0 / 11.0,
            0.0,
            -16.0 / 11.0,
            0.0,
        ],
    ],
    b: [
        11.0 / 120.0,
        0.0,
        27.0 / 40.0,
        27.0 / 40.0,
        -4.0 / 15.0,
        -4.0 / 15.0,
        11.0 / 120.0,
    ],
};

/// Classic fourth-order Runge–Kutta, for the order test below.
#[cfg(test)]
pub(super) const CLASSIC_4: Tableau<4> = Tableau {
    a: [
        [0.0; 4],
        [0.5, 0.0, 0.0, 0.0],
        [0.0, 0.5, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
    ],
    b: [1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0],
};

/// Advances `y` and the first `tendons` of `paths` (mm) by one step of length `h` (mm) of
/// `method`, with `derivative` the state's and the path lengths' rates at a state.
pub(super) fn step<const S: usize>(
    method: &Tableau<S>,
    y: &mut State,
    paths: &mut [f64; MAX_TENDONS],
    tendons: usize,
    h: f64,
    derivative: impl Fn(&State) -> Derivative,
) {
    step_staged(method, y, paths, tendons, h, |_, at| {
        let k = derivative(at);
        (k.state, k.path_rates)
    });
}

/// [`step`] for a state of any size `M`, with `derivative(stage, state)` told which stage
/// (0 to S − 1) it evaluates: what the dynamics need to find each stage's time history.
pub(crate) fn step_staged<const S: usize, const M: usize>(
    method: &Tableau<S>,
    y: &mut SVector<f64, M>,
    paths: &mut [f64; MAX_TENDONS],
    tendons: usize,
    h: f64,
    mut derivative: impl FnMut(usize, &SVector<f64, M>) -> (SVector<f64, M>, [f64; MAX_TENDONS]),
) {
    let mut stages: [SVector<f64, M>; S] = [SVector::zeros(); S];
    let mut increment = SVector::<f64, M>::zeros();
    for i in 0..S {
        let mut at = *y;
        for (j, stage) in stages.iter().enumerate().take(i) {
            let a = method.a[i][j];
            if a != 0.0 {
                at += stage * (a * h);
            }
        }
        let (rate, path_rates) = derivative(i, &at);
        let b = method.b[i];
        if b != 0.0 {
            increment += rate * (b * h);
            for (p, r) in paths.iter_mut().zip(&path_rates).take(tendons) {
                *p += r * (b * h);
            }
        }
        stages[i] = rate;
    }
    *y += increment;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The methods' order on a nonlinear system with a known solution: the state is a
    /// rotation-like pair (y₀, y₁) = (cos s², sin s²) with y′ = 2s·(−y₁, y₀) carried by a
    /// third component y₂ = s. Halving the step divides the error by about 2^order.
    #[test]
    fn halving_the_step_divides_the_error_by_two_to_the_order() {
        fn error<const S: usize>(method: &Tableau<S>, steps: usize) -> f64 {
            let mut y = State::zeros();
            y[0] = 1.0;
            let mut paths = [0.0; MAX_TENDONS];
            let h = 1.5 / steps as f64;
            for _ in 0..steps {
                step(method, &mut y, &mut paths, 1, h, |x| {
                    let mut state = State::zeros();
                    let s = x[2];
                    state[0] = -2.0 * s * x[1];
                    state[1] = 2.0 * s * x[0];
                    state[2] = 1.0;
                    let mut path_rates = [0.0; MAX_TENDONS];
                    // ∫ 2s ds = s²: the path lengths take the same weights.
                    path_rates[0] = 2.0 * s;
                    Derivative { state, path_rates }
                });
            }
            let s2 = 1.5_f64 * 1.5;
            assert!((paths[0] - s2).abs() < 1e-12, "{}", paths[0]);
            ((y[0] - libm::cos(s2)).powi(2) + (y[1] - libm::sin(s2)).powi(2)).sqrt()
        }
        for (order, coarse, fine) in [
            (6.0, error(&BUTCHER_6, 16), error(&BUTCHER_6, 32)),
            (4.0, error(&CLASSIC_4, 32), error(&CLASSIC_4, 64)),
        ] {
            let measured = libm::log2(coarse / fine);
            assert!(
                (measured - order).abs() < 0.3,
                "order {measured} instead of {order} ({coarse:e}, {fine:e})"
            );
        }
    }
}
