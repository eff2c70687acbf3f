//! Configurations: each segment's bending direction φ and bend angle θ, in either frame
//! convention, and the bending vectors u = θ·(cos φ, sin φ) the solvers work in.

use core::f64::consts::TAU;

use nalgebra::Vector2;

use crate::{Convention, Error};

/// Largest |φ| or |θ| (rad) a configuration may hold.
///
/// No bend reaches it (a bend limit is at most π), and below it every kinematic quantity of a
/// robot whose lengths are within [`MAX_COORDINATE_MM`](crate::MAX_COORDINATE_MM) is finite:
/// the forward maps take any configuration [`Config::from_flat`] accepts and return finite
/// values, and configurations fitted from tendons are held to the same bound.
pub const MAX_ANGLE_RAD: f64 = 1e6;

/// Wraps an angle into [0, 2π) rad.
pub(crate) fn wrap_angle(angle: f64) -> f64 {
    // Fast paths for what atan2 and differences of wrapped angles give.
    if (0.0..TAU).contains(&angle) {
        return angle;
    }
    if (-TAU..0.0).contains(&angle) {
        let r = angle + TAU;
        return if r >= TAU { 0.0 } else { r };
    }
    // Sums of two wrapped angles (the paper convention's φ1 + φ2); the difference is exact.
    if (TAU..2.0 * TAU).contains(&angle) {
        return angle - TAU;
    }
    let r = angle % TAU;
    let r = if r < 0.0 { r + TAU } else { r };
    if r >= TAU { 0.0 } else { r }
}

/// The bending of one segment.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Bend {
    /// Bending direction φ around the segment's base axis (rad).
    pub phi: f64,
    /// Bend angle θ, the angle the tip tangent turns through (rad); 0 is straight.
    pub theta: f64,
}

impl Bend {
    /// A bend of θ (rad) in direction φ (rad).
    pub const fn new(phi: f64, theta: f64) -> Self {
        Self { phi, theta }
    }

    /// The bending vector u = θ·(cos φ, sin φ) (rad).
    pub fn to_vector(self) -> Vector2<f64> {
        let (s, c) = libm::sincos(self.phi);
        Vector2::new(self.theta * c, self.theta * s)
    }

    /// The bend of a bending vector u (rad): θ = ‖u‖, φ = atan2(u_y, u_x) in [0, 2π)
    /// (0 for the straight segment).
    pub fn from_vector(u: Vector2<f64>) -> Self {
        let norm = u.norm();
        Self {
            phi: wrap_angle(libm::atan2(u.y, u.x)),
            // The plain norm (the solvers clamp with it, so θ stays within their limit to the
            // last bit); hypot only where u.x² overflows.
            theta: if norm.is_finite() {
                norm
            } else {
                libm::hypot(u.x, u.y)
            },
        }
    }
}

/// A configuration of an `N`-segment robot: one [`Bend`] per segment, base first, in the
/// robot's [`Convention`]. Flat order is the paper's X = (φ1, θ1, φ2, θ2, ...).
///
/// [`from_flat`](Self::from_flat) checks the values; one built from its public field should
/// pass [`check_angles`](Self::check_angles) before the forward maps are trusted with it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config<const N: usize>(pub [Bend; N]);

impl<const N: usize> Default for Config<N> {
    fn default() -> Self {
        Self::straight()
    }
}

impl<const N: usize> Config<N> {
    /// Every segment straight.
    pub const fn straight() -> Self {
        Self([Bend::new(0.0, 0.0); N])
    }

    /// From the flat form (φ1, θ1, φ2, θ2, ...) (rad); checks the length, finiteness and that
    /// every value is within ±[`MAX_ANGLE_RAD`].
    ///
    /// # Examples
    /// ```
    /// let q = contikin::Config::<2>::from_flat(&[5.8336, 0.3105, 5.7595, 1.4306])?;
    /// assert_eq!(q.0[1].theta, 1.4306);
    /// assert!(contikin::Config::<2>::from_flat(&[0.0, f64::NAN, 0.0, 0.0]).is_err());
    /// assert!(contikin::Config::<2>::from_flat(&[0.0, 1e200, 0.0, 0.0]).is_err());
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn from_flat(values: &[f64]) -> Result<Self, Error> {
        if values.len() != 2 * N {
            return Err(Error::WrongLength {
                what: "configuration",
                expected: 2 * N,
                found: values.len(),
            });
        }
        let config = Self(core::array::from_fn(|i| {
            Bend::new(values[2 * i], values[2 * i + 1])
        }));
        config.check_angles("configuration")?;
        Ok(config)
    }

    /// Checks that every φ and θ is finite and within ±[`MAX_ANGLE_RAD`]; `what` names the
    /// input in the error.
    pub fn check_angles(&self, what: &'static str) -> Result<(), Error> {
        let values = self.0.iter().flat_map(|b| [b.phi, b.theta]);
        for (index, value) in values.enumerate() {
            if !value.is_finite() {
                return Err(Error::NonFiniteInput { what, index });
            }
            if value.abs() > MAX_ANGLE_RAD {
                return Err(Error::AngleTooLarge {
                    what,
                    index,
                    value,
                    max: MAX_ANGLE_RAD,
                });
            }
        }
        Ok(())
    }

    /// Writes the flat form (φ1, θ1, φ2, θ2, ...) into `out`, which must hold 2N values.
    pub fn write_flat(&self, out: &mut [f64]) -> Result<(), Error> {
        if out.len() != 2 * N {
            return Err(Error::WrongLength {
                what: "configuration output",
                expected: 2 * N,
                found: out.len(),
            });
        }
        for (pair, bend) in out.chunks_exact_mut(2).zip(&self.0) {
            pair[0] = bend.phi;
            pair[1] = bend.theta;
        }
        Ok(())
    }

    /// True when every φ and θ is finite.
    pub fn is_finite(&self) -> bool {
        self.0
            .iter()
            .all(|b| b.phi.is_finite() && b.theta.is_finite())
    }

    /// The same configuration with every φ wrapped into [0, 2π) (θ is left as it is).
    pub fn wrapped(mut self) -> Self {
        for b in &mut self.0 {
            b.phi = wrap_angle(b.phi);
        }
        self
    }

    /// Converts a configuration measured in `from` into the torsion-free convention.
    ///
    /// Paper to torsion-free: φᵢ(torsion-free) = φ1 + … + φᵢ (paper), θ unchanged; the tips
    /// agree exactly and the tip frames differ by a twist about the tip axis (docs/paper.md).
    pub fn to_torsion_free(self, from: Convention) -> Self {
        match from {
            Convention::TorsionFree => self,
            Convention::Paper => {
                let mut sum = 0.0;
                Self(self.0.map(|b| {
                    sum += b.phi;
                    Bend::new(wrap_angle(sum), b.theta)
                }))
            }
        }
    }

    /// Converts a torsion-free configuration into convention `to`; the inverse of
    /// [`to_torsion_free`](Self::to_torsion_free). φ comes back wrapped into [0, 2π).
    pub fn from_torsion_free(self, to: Convention) -> Self {
        match to {
            Convention::TorsionFree => self.wrapped(),
            Convention::Paper => {
                let mut previous = 0.0;
                Self(self.0.map(|b| {
                    let phi = wrap_angle(b.phi - previous);
                    previous = b.phi;
                    Bend::new(phi, b.theta)
                }))
            }
        }
    }

    /// The bending vectors u = θ·(cos φ, sin φ) of the torsion-free form (rad).
    pub fn to_bending_vectors(self, from: Convention) -> [Vector2<f64>; N] {
        self.to_torsion_free(from).0.map(Bend::to_vector)
    }

    /// The configuration, in convention `to`, of torsion-free bending vectors u (rad).
    ///
    /// A straight segment (u = 0) has no direction; it gets the direction of the segment
    /// before it, so that in the paper's convention its φ is 0.
    pub fn from_bending_vectors(u: &[Vector2<f64>; N], to: Convention) -> Self {
        let mut previous_phi = 0.0;
        let tf = Self(core::array::from_fn(|i| {
            let mut bend = Bend::from_vector(u[i]);
            if bend.theta == 0.0 {
                bend.phi = previous_phi;
            }
            previous_phi = bend.phi;
            bend
        }));
        tf.from_torsion_free(to)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_angle_lands_in_range() {
        for a in [
            -7.0 * TAU,
            -1e-18,
            0.0,
            1.0,
            TAU,
            TAU - 1e-17,
            TAU + 1e-15,
            1.5 * TAU,
            2.0 * TAU - 1e-15,
            1e6,
        ] {
            let w = wrap_angle(a);
            assert!((0.0..TAU).contains(&w), "{a} -> {w}");
            let d = (w - a) / TAU;
            assert!((d - d.round()).abs() < 1e-9);
        }
    }

    #[test]
    fn paper_to_torsion_free_sums_phi() {
        let q = Config([Bend::new(1.0, 0.2), Bend::new(2.0, 0.3)]);
        let tf = q.to_torsion_free(Convention::Paper);
        assert!((tf.0[1].phi - 3.0).abs() < 1e-15);
        let back = tf.from_torsion_free(Convention::Paper);
        assert!((back.0[1].phi - 2.0).abs() < 1e-15);
    }
}
