//! BDF-α, the implicit time discretisation of Till, Aloi & Rucker (IJRR 2019): the time
//! derivative of every time-differentiated variable z at step i is approximated as
//!
//! ```text
//! z_t(i) ≈ c0·z(i) + c1·z(i−1) + c2·z(i−2) + d1·z_t(i−1)
//! c0 = (1.5 + α)/(dt(1 + α)),  c1 = −2/dt,  c2 = (0.5 + α)/(dt(1 + α)),  d1 = α/(1 + α)
//! ```
//!
//! so that z_t(i) = c0·z(i) + z_h(i), with the history z_h(i) known before step i is solved.
//! α = 0 is BDF2 (second order, exact on quadratics, and it damps the fastest modes: the
//! numerical damping that keeps a stiff rod quiet); α = −0.5 is the trapezoidal rule
//! (c2 = 0, d1 = −1: no numerical damping); between, less damping as α goes to −0.5. Every α
//! is exact on straight lines.

use nalgebra::SVector;

/// The coefficients of BDF-α for one time step dt and α.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct BdfAlpha {
    /// c0 (1/s): the weight of the unknown present value.
    pub c0: f64,
    c1_plus_d1_c0: f64,
    c2: f64,
    d1: f64,
}

impl BdfAlpha {
    /// The scheme for step `dt_s` (s) and `alpha` (in [−0.5, 0]).
    pub fn new(dt_s: f64, alpha: f64) -> Self {
        let c0 = (1.5 + alpha) / (dt_s * (1.0 + alpha));
        let c1 = -2.0 / dt_s;
        let c2 = (0.5 + alpha) / (dt_s * (1.0 + alpha));
        let d1 = alpha / (1.0 + alpha);
        Self {
            c0,
            c1_plus_d1_c0: c1 + d1 * c0,
            c2,
            d1,
        }
    }

    /// The history of a variable at rest at `z0` (its past equal to it, its derivative 0):
    /// z_h = −c0·z0, so that z_t = c0·(z − z0).
    pub fn at_rest<const M: usize>(&self, z0: &SVector<f64, M>) -> SVector<f64, M> {
        -z0 * self.c0
    }

    /// The history of the next step from this step's value `current`, the last step's
    /// `previous` and this step's `history`: z_h(i+1) = (c1 + d1·c0)·z(i) + c2·z(i−1) +
    /// d1·z_h(i) (z_t(i) = c0·z(i) + z_h(i) substituted).
    pub fn next_history<const M: usize>(
        &self,
        current: &SVector<f64, M>,
        previous: &SVector<f64, M>,
        history: &SVector<f64, M>,
    ) -> SVector<f64, M> {
        current * self.c1_plus_d1_c0 + previous * self.c2 + history * self.d1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector1;

    /// Runs the scheme on a known z(t) from rest at z(0) and returns the worst error of its
    /// derivative estimate over the steps after the first two.
    fn worst_error(alpha: f64, dt: f64, z: impl Fn(f64) -> f64, zt: impl Fn(f64) -> f64) -> f64 {
        let bdf = BdfAlpha::new(dt, alpha);
        // Start as if the past were the exact function: z_t(0) and z(−1) given.
        let mut previous = Vector1::new(z(-dt));
        let mut current = Vector1::new(z(0.0));
        // z_t(0) = c0 z(0) + z_h(0) ⇒ z_h(0) = z_t(0) − c0 z(0) (the exact derivative).
        let mut history = Vector1::new(zt(0.0) - bdf.c0 * z(0.0));
        let mut worst = 0.0_f64;
        let steps = libm::round(0.5 / dt) as usize;
        for i in 1..=steps {
            history = bdf.next_history(&current, &previous, &history);
            previous = current;
            let t = i as f64 * dt;
            current = Vector1::new(z(t));
            let estimate = bdf.c0 * current[0] + history[0];
            if i > 2 {
                worst = worst.max((estimate - zt(t)).abs());
            }
        }
        worst
    }

    /// BDF-α is second order for every α: exact on parabolas, and on a cubic halving the
    /// step quarters the error; at rest the derivative is zero.
    #[test]
    fn the_derivative_is_second_order_for_every_alpha() {
        for alpha in [-0.5, -0.3, -0.2, 0.0] {
            let line = worst_error(alpha, 0.01, |t| 3.0 * t - 1.0, |_| 3.0);
            let parabola = worst_error(alpha, 0.01, |t| 2.0 * t * t + t, |t| 4.0 * t + 1.0);
            assert!(
                line < 1e-9 && parabola < 1e-9,
                "α = {alpha}: {line} {parabola}"
            );
            let cubic = |dt| worst_error(alpha, dt, |t: f64| t.powi(3), |t: f64| 3.0 * t * t);
            let order = libm::log2(cubic(0.01) / cubic(0.005));
            assert!((order - 2.0).abs() < 0.1, "α = {alpha}: order {order}");
        }
        let bdf = BdfAlpha::new(0.05, -0.2);
        let z0 = Vector1::new(7.0);
        let h = bdf.at_rest(&z0);
        assert!((bdf.c0 * z0[0] + h[0]).abs() < 1e-12);
        let h1 = bdf.next_history(&z0, &z0, &h);
        assert!((bdf.c0 * z0[0] + h1[0]).abs() < 1e-9);
    }
}
