//! Closed-form inverse of one segment, paper eq. (4).

#[cfg(not(feature = "std"))]
use nalgebra::{ComplexField, RealField}; // float maths (libm) without std
use nalgebra::{Vector2, Vector3};

use crate::arc::ArcCoefficients;
use crate::config::wrap_angle;
use crate::{Bend, Error, Segment};

impl Segment {
    /// The bend that puts this segment's tip at `tip` (mm, in the segment's base frame), paper
    /// eq. (4) with atan2 for every quadrant: φ = atan2(y, x), θ = 2·atan2(√(x² + y²), z).
    ///
    /// The segment has a fixed length, so only points on its arc family have an exact answer:
    /// a target farther than `tolerance_mm` from the tip of that bend is
    /// [`Error::OffArc`] with the distance. θ is not checked against the bend limit.
    ///
    /// # Examples
    /// ```
    /// let robot = contikin::Robot::paper();
    /// let segment = &robot.segments()[0];
    /// let q = contikin::Config([contikin::Bend::new(1.2, 0.7)]);
    /// let one = contikin::Robot::new([segment.clone()], robot.convention(), robot.coupling())?;
    /// let bend = segment.closed_form_inverse(one.tip_position(&q), 1e-9)?;
    /// assert!((bend.phi - 1.2).abs() < 1e-12 && (bend.theta - 0.7).abs() < 1e-12);
    /// assert!(segment.closed_form_inverse(nalgebra::Vector3::new(0.0, 0.0, 100.0), 1e-6).is_err());
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn closed_form_inverse(&self, tip: Vector3<f64>, tolerance_mm: f64) -> Result<Bend, Error> {
        if let Some(index) = tip.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFiniteInput {
                what: "target",
                index,
            });
        }
        let radial = tip.x.hypot(tip.y);
        let phi = wrap_angle(tip.y.atan2(tip.x));
        let theta = 2.0 * radial.atan2(tip.z);
        let bend = Bend::new(phi, theta);
        let u: Vector2<f64> = bend.to_vector();
        let c = ArcCoefficients::new(theta * theta);
        let reached = Vector3::new(u.x * c.a, u.y * c.a, c.b) * self.length_mm;
        let residual_mm = (reached - tip).norm();
        if residual_mm > tolerance_mm {
            return Err(Error::OffArc { residual_mm });
        }
        Ok(bend)
    }
}
