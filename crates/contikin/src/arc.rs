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
//! smooth at the straight pose. Below θ = 0.5 rad the series (eight terms by Horner's rule,
//! truncation error below 1e-17 relative) is used; above, the closed forms, whose cancellation
//! costs at most two digits there. (A longer series over the whole range was measured slower:
//! its Horner chain is longer than a sine and cosine.)

#[cfg(not(feature = "std"))]
use nalgebra::ComplexField; // float maths (libm) without std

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

/// The coefficients of `d/ds Σ coef[k]·s^k = Σ (k + 1)·coef[k + 1]·s^k` (last one 0).
const fn derivative(coef: [f64; TERMS]) -> [f64; TERMS] {
    let mut out = [0.0; TERMS];
    let mut k = 0;
    while k + 1 < TERMS {
        out[k] = (k + 1) as f64 * coef[k + 1];
        k += 1;
    }
    out
}

const B_COEF: [f64; TERMS] = alternating_inverse_factorials(1);
const A_COEF: [f64; TERMS] = alternating_inverse_factorials(2);
const C_COEF: [f64; TERMS] = alternating_inverse_factorials(3);
const DA_COEF: [f64; TERMS] = derivative(A_COEF);
const DB_COEF: [f64; TERMS] = derivative(B_COEF);

/// `Σ coef[k]·s^k` by Horner's rule.
fn series(coef: &[f64; TERMS], s: f64) -> f64 {
    coef.iter().rev().fold(0.0, |acc, &c| acc * s + c)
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
            let (sin, cos) = libm::sincos(theta);
            Self {
                a: (1.0 - cos) * (1.0 / s),
                b: sin * (1.0 / theta),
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
                da: series(&DA_COEF, s),
                db: series(&DB_COEF, s),
            }
        } else {
            let theta = s.sqrt();
            let (sin, cos) = libm::sincos(theta);
            let inv_s = 1.0 / s;
            let inv_theta = 1.0 / theta;
            Self {
                a: (1.0 - cos) * inv_s,
                b: sin * inv_theta,
                c: (theta - sin) * inv_s * inv_theta,
                da: (theta * sin - 2.0 * (1.0 - cos)) * (0.5 * inv_s * inv_s),
                db: (theta * cos - sin) * (0.5 * inv_s * inv_theta),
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

    /// At θ = 0.3 rad, just inside the series, the closed forms still have about 11 good
    /// digits: the series must agree with them there.
    #[test]
    fn series_match_closed_forms_inside_the_series_range() {
        let theta = 0.3_f64;
        let s = theta * theta;
        let c = ArcCoefficientsWithDerivatives::new(s);
        let (sin, cos) = (theta.sin(), theta.cos());
        let tol = 1e-11;
        assert!((c.a - (1.0 - cos) / s).abs() < tol);
        assert!((c.b - sin / theta).abs() < tol);
        assert!((c.c - (theta - sin) / (s * theta)).abs() < tol);
    }

    /// Identities that tie the three functions together, on both branches: `b = 1 − s·c`
    /// (from c's definition) and `a(s) = b(s/4)²/2` (from 1 − cos θ = 2 sin²(θ/2)). Each side
    /// comes from different coefficients or a different branch, so a wrong coefficient, a
    /// wrong closed form or a wrong switch breaks one of them.
    #[test]
    fn coefficients_satisfy_trigonometric_identities() {
        for k in 1..=64 {
            let theta = core::f64::consts::PI * f64::from(k) / 64.0;
            let s = theta * theta;
            let c = ArcCoefficientsWithDerivatives::new(s);
            let half = ArcCoefficients::new(s / 4.0);
            assert!(
                (c.b - (1.0 - s * c.c)).abs() < 1e-14,
                "b = 1 - s c at {theta}"
            );
            assert!(
                (c.a - half.b * half.b / 2.0).abs() < 1e-14,
                "a = b(s/4)^2/2 at {theta}"
            );
            let plain = ArcCoefficients::new(s);
            assert_eq!((plain.a, plain.b), (c.a, c.b));
        }
    }

    /// The derivatives against central differences of `a` and `b` (step 1e-5 rad², truncation
    /// about 1e-11), on both branches.
    #[test]
    fn derivatives_match_central_differences() {
        let h = 1e-5;
        for k in 1..=32 {
            let theta = core::f64::consts::PI * f64::from(k) / 32.0;
            let s = theta * theta;
            let c = ArcCoefficientsWithDerivatives::new(s);
            let (up, down) = (ArcCoefficients::new(s + h), ArcCoefficients::new(s - h));
            assert!(
                (c.da - (up.a - down.a) / (2.0 * h)).abs() < 1e-9,
                "da at {theta}"
            );
            assert!(
                (c.db - (up.b - down.b) / (2.0 * h)).abs() < 1e-9,
                "db at {theta}"
            );
        }
    }
}
