//! The smooth scalar functions of one constant-curvature arc, exact and finite at θ = 0.
//!
//! With the bend angle θ and s = θ², a segment of length L bent by θ in direction φ has its tip
//! at `L·[cos φ·θ·a(s), sin φ·θ·a(s), b(s)]` (paper eq. 3, rewritten so that r = L/θ never
//! appears) and its rotation is `I + b(s)[ω]× + a(s)[ω]×²` (Rodrigues) with ω = θ·axis, where
//!
//! - `a(s) = (1 − cos θ)/θ²`
//! - `b(s) = sin θ/θ`
//! - `c(s) = (θ − sin θ)/θ³` (for the rotation Jacobian).
//!
//! All three are power series in s with no odd terms, so they and their s-derivatives are
//! smooth at the straight pose. Below θ = 0.5 rad the series (eight terms, truncation error
//! below 1e-17 relative) is used; above, the closed forms, whose cancellation costs at most two
//! digits there.

// Float maths (sin, atan2, ...) come from these traits (libm) without std.
#[cfg_attr(feature = "std", allow(unused_imports))]
use nalgebra::ComplexField;

/// Below this s = θ² (rad²) the series are used.
const SERIES_BELOW: f64 = 0.25;
/// Number of series terms.
const TERMS: usize = 8;

/// `coef[k] = (−1)^k / (2k + offset)!`
const fn alternating_inverse_factorials(offset: usize) -> [f64; TERMS] {
    let mut out = [0.0; TERMS];
    let mut k = 0;
    while k < TERMS {
        let mut fact = 1.0;
        let mut i = 2;
        while i <= 2 * k + offset {
            fact *= i as f64;
            i += 1;
        }
        out[k] = if k % 2 == 0 { 1.0 / fact } else { -1.0 / fact };
        k += 1;
    }
    out
}

const B_COEF: [f64; TERMS] = alternating_inverse_factorials(1);
const A_COEF: [f64; TERMS] = alternating_inverse_factorials(2);
const C_COEF: [f64; TERMS] = alternating_inverse_factorials(3);

/// Σ coef[k]·s^k by Horner's rule.
fn series(coef: &[f64; TERMS], s: f64) -> f64 {
    coef.iter().rev().fold(0.0, |acc, &c| acc * s + c)
}

/// d/ds Σ coef[k]·s^k = Σ k·coef[k]·s^(k−1).
fn series_derivative(coef: &[f64; TERMS], s: f64) -> f64 {
    (1..TERMS)
        .rev()
        .fold(0.0, |acc, k| acc * s + k as f64 * coef[k])
}

/// `a(s)` and `b(s)` of the module docs, for s = θ² ≥ 0.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ArcCoefficients {
    /// (1 − cos θ)/θ²
    pub a: f64,
    /// sin θ/θ
    pub b: f64,
}

/// `a`, `b`, `c` and the s-derivatives of `a` and `b`, for the Jacobians.
#[derive(Clone, Copy, Debug)]
pub(crate) struct ArcCoefficientsWithDerivatives {
    /// (1 − cos θ)/θ²
    pub a: f64,
    /// sin θ/θ
    pub b: f64,
    /// (θ − sin θ)/θ³
    pub c: f64,
    /// da/ds
    pub da: f64,
    /// db/ds
    pub db: f64,
}

impl ArcCoefficients {
    /// The coefficients at s = θ² (rad²).
    pub(crate) fn new(s: f64) -> Self {
        if s < SERIES_BELOW {
            Self {
                a: series(&A_COEF, s),
                b: series(&B_COEF, s),
            }
        } else {
            let theta = s.sqrt();
            let (sin, cos) = theta.sin_cos();
            Self {
                a: (1.0 - cos) / s,
                b: sin / theta,
            }
        }
    }
}

impl ArcCoefficientsWithDerivatives {
    /// The coefficients and derivatives at s = θ² (rad²).
    pub(crate) fn new(s: f64) -> Self {
        if s < SERIES_BELOW {
            Self {
                a: series(&A_COEF, s),
                b: series(&B_COEF, s),
                c: series(&C_COEF, s),
                da: series_derivative(&A_COEF, s),
                db: series_derivative(&B_COEF, s),
            }
        } else {
            let theta = s.sqrt();
            let (sin, cos) = theta.sin_cos();
            Self {
                a: (1.0 - cos) / s,
                b: sin / theta,
                c: (theta - sin) / (s * theta),
                da: (theta * sin - 2.0 * (1.0 - cos)) / (2.0 * s * s),
                db: (theta * cos - sin) / (2.0 * s * theta),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed forms evaluated at a θ where they are accurate, against the series just below
    /// and just above the switch: the two branches must meet.
    #[test]
    fn branches_meet_at_the_switch() {
        let below = ArcCoefficientsWithDerivatives::new(SERIES_BELOW * (1.0 - 1e-12));
        let above = ArcCoefficientsWithDerivatives::new(SERIES_BELOW);
        for (x, y) in [
            (below.a, above.a),
            (below.b, above.b),
            (below.c, above.c),
            (below.da, above.da),
            (below.db, above.db),
        ] {
            assert!((x - y).abs() <= 1e-13 * y.abs(), "{x} vs {y}");
        }
    }

    #[test]
    fn straight_values_are_the_limits() {
        let c = ArcCoefficientsWithDerivatives::new(0.0);
        assert_eq!(c.a, 0.5);
        assert_eq!(c.b, 1.0);
        assert_eq!(c.c, 1.0 / 6.0);
        assert_eq!(c.da, -1.0 / 24.0);
        assert_eq!(c.db, -1.0 / 6.0);
    }

    /// The series against the closed forms at θ = 0.3 rad, where the closed forms still have
    /// about 13 good digits.
    #[test]
    fn series_match_closed_forms() {
        let theta: f64 = 0.3;
        let s = theta * theta;
        let c = ArcCoefficientsWithDerivatives::new(s);
        assert!((c.a - (1.0 - theta.cos()) / s).abs() < 1e-14);
        assert!((c.b - theta.sin() / theta).abs() < 1e-15);
        assert!((c.c - (theta - theta.sin()) / (s * theta)).abs() < 1e-13);
        let da = (theta * theta.sin() - 2.0 * (1.0 - theta.cos())) / (2.0 * s * s);
        assert!((c.da - da).abs() < 1e-11);
    }
}
