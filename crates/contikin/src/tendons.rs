//! Tendon length changes and servo angles from a configuration (paper eqs. 5–8), and back.
//!
//! A tendon at hole angle ψ, d from the axis, shortens by `d·θ·cos(ψ − φ)` over a segment bent
//! by θ in direction φ (eqs. 6–7, with αᵢ = ψᵢ − φ), i.e. by `d·(cos ψ, sin ψ)·u` in the bending
//! vector u: linear, so the inverse map is a small least-squares fit. φ here is the segment's
//! direction in its own base disk's frame, the torsion-free φ (for segment 2 of the paper's
//! chain, φ1 + φ2).

use core::f64::consts::PI;

#[cfg(not(feature = "std"))]
use nalgebra::ComplexField; // float maths (libm) without std
use nalgebra::{Matrix2, Vector2};

use crate::{BendingVectors, Config, Coupling, Error, Robot, Tendon, TendonValues};

/// A configuration fitted to tendon length changes, with how well it fits.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TendonFit<const N: usize> {
    /// The configuration, in the robot's convention (φ in [0, 2π)).
    pub config: Config<N>,
    /// Largest difference between a given and the fitted tendon length change (mm); 0 for
    /// length changes that a constant-curvature configuration can produce.
    pub residual_mm: f64,
}

fn check_input(values: &[f64], expected: usize, what: &'static str) -> Result<(), Error> {
    if values.len() != expected {
        return Err(Error::WrongLength {
            what,
            expected,
            found: values.len(),
        });
    }
    match values.iter().position(|v| !v.is_finite()) {
        Some(index) => Err(Error::NonFiniteInput { what, index }),
        None => Ok(()),
    }
}

impl<const N: usize> Robot<N> {
    /// Tendon length changes `l − lᵢ` (mm, positive = shortened) of torsion-free bending
    /// vectors u (rad), in robot order.
    pub fn tendon_displacements_u(&self, u: &BendingVectors<N>) -> TendonValues {
        let mut out = TendonValues::new();
        self.for_each_displacement_u(u, |_, _, dl| {
            // Capacity: Robot::new checked n_tendons <= MAX_TENDONS.
            let _ = out.push(dl);
        });
        out
    }

    /// Servo angles (deg, not range-checked) of torsion-free bending vectors u (rad), written
    /// into `out` (`n_tendons` values): eqs. (6)–(8) in one pass, without a temporary.
    #[cfg(feature = "std")]
    pub(crate) fn write_servo_angles_u(&self, u: &BendingVectors<N>, out: &mut [f64]) {
        self.for_each_displacement_u(u, |k, t, dl| out[k] = t.actuator.angle_deg(dl));
    }

    /// Calls `f(k, tendon, l − lₖ)` for every tendon k in robot order (mm, eqs. 6–7).
    #[inline]
    fn for_each_displacement_u(
        &self,
        u: &BendingVectors<N>,
        mut f: impl FnMut(usize, &Tendon, f64),
    ) {
        let mut through = Vector2::zeros();
        let mut axes = self.tendon_axes().iter().enumerate();
        for (segment, u) in self.segments().iter().zip(u) {
            let bend = match self.coupling() {
                Coupling::Uncoupled => *u,
                Coupling::PassThrough => {
                    through += u;
                    through
                }
            };
            for (tendon, (k, axis)) in segment.tendons.iter().zip(axes.by_ref()) {
                f(k, tendon, axis.dot(&bend));
            }
        }
    }

    /// Tendon length changes `l − lᵢ` (mm, positive = shortened), paper eqs. (6)–(7), in robot
    /// order (segment 0's tendons first).
    ///
    /// # Examples
    /// ```
    /// let robot = contikin::Robot::paper();
    /// let q = contikin::Config::<2>::from_flat(&[0.0, 0.5, 0.0, 0.0])?;
    /// // Bent towards +x: the tendon at 90° keeps its length (cos 90° = 0).
    /// assert!(robot.tendon_displacements_mm(&q)[0].abs() < 1e-12);
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn tendon_displacements_mm(&self, q: &Config<N>) -> TendonValues {
        self.tendon_displacements_u(&q.to_bending_vectors(self.convention()))
    }

    /// Servo angles (deg), paper eq. (8), without checking the servo ranges.
    pub fn servo_angles_unchecked_deg(&self, q: &Config<N>) -> TendonValues {
        self.servo_angles_from_displacements_deg(&self.tendon_displacements_mm(q))
    }

    /// Servo angles (deg) of tendon length changes (mm, robot order), paper eq. (8), without
    /// checking the servo ranges.
    pub fn servo_angles_from_displacements_deg(&self, displacements_mm: &[f64]) -> TendonValues {
        self.tendons()
            .zip(displacements_mm)
            .map(|(t, &dl)| t.actuator.angle_deg(dl))
            .collect()
    }

    /// Servo angles (deg), paper eq. (8): `γ = neutral + direction·(l − lᵢ)/R`. An angle
    /// outside its servo's range is an error naming the tendon, never silently clamped.
    ///
    /// # Examples
    /// ```
    /// let robot = contikin::Robot::paper();
    /// let q = contikin::Config::<2>::from_flat(&[5.8336, 0.3105, 5.7595, 1.4306])?;
    /// let gamma = robot.servo_angles_deg(&q)?;
    /// let rounded: Vec<f64> = gamma.iter().map(|g| g.round()).collect();
    /// assert_eq!(rounded, [83.0, 81.0, 105.0, 32.0, 85.0, 154.0]); // the paper's numbers
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn servo_angles_deg(&self, q: &Config<N>) -> Result<TendonValues, Error> {
        let angles = self.servo_angles_unchecked_deg(q);
        self.check_servo_angles(&angles)?;
        Ok(angles)
    }

    /// Checks servo angles (deg, robot order) against every servo's range: the first one
    /// outside is an error naming the tendon and the range.
    pub fn check_servo_angles(&self, angles_deg: &[f64]) -> Result<(), Error> {
        for (tendon, (t, &angle_deg)) in self.tendons().zip(angles_deg).enumerate() {
            let a = &t.actuator;
            if !(a.min_deg..=a.max_deg).contains(&angle_deg) {
                return Err(Error::ServoOutOfRange {
                    tendon,
                    angle_deg,
                    min_deg: a.min_deg,
                    max_deg: a.max_deg,
                });
            }
        }
        Ok(())
    }

    /// Tendon length changes (mm) from servo angles (deg): eq. (8) inverted. An angle outside
    /// its servo's range is an error naming the tendon (no servo turns there).
    pub fn tendon_displacements_from_servo_angles(
        &self,
        angles_deg: &[f64],
    ) -> Result<TendonValues, Error> {
        check_input(angles_deg, self.n_tendons(), "servo angles")?;
        self.check_servo_angles(angles_deg)?;
        Ok(self
            .tendons()
            .zip(angles_deg)
            .map(|(t, &g)| {
                let a = &t.actuator;
                a.direction.sign() * (g - a.neutral_deg) * (PI / 180.0) * a.pulley_radius_mm
            })
            .collect())
    }

    /// The configuration whose tendon length changes (mm, robot order) fit the given ones best
    /// (least squares per segment), with the largest misfit. A fit whose angles are beyond
    /// ±[`MAX_ANGLE_RAD`](crate::MAX_ANGLE_RAD) is an error; a θ past the bend limit is not
    /// (check it with [`Robot::check_limits`]).
    ///
    /// # Examples
    /// ```
    /// let robot = contikin::Robot::paper();
    /// let q = contikin::Config::<2>::from_flat(&[1.0, 0.4, 2.0, 0.9])?;
    /// let fit = robot.config_from_tendon_displacements(&robot.tendon_displacements_mm(&q))?;
    /// assert!(fit.residual_mm < 1e-12);
    /// assert!((fit.config.0[1].theta - 0.9).abs() < 1e-12);
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn config_from_tendon_displacements(
        &self,
        displacements_mm: &[f64],
    ) -> Result<TendonFit<N>, Error> {
        check_input(displacements_mm, self.n_tendons(), "tendon displacements")?;
        let mut offset = 0;
        let axes = self.tendon_axes();
        let mut previous = Vector2::zeros();
        let mut u = [Vector2::zeros(); N];
        let mut residual_mm: f64 = 0.0;
        for (i, segment) in self.segments().iter().enumerate() {
            let count = segment.tendons.len();
            let values = &displacements_mm[offset..offset + count];
            let axes = &axes[offset..offset + count];
            offset += count;
            let (normal, rhs) = axes
                .iter()
                .zip(values)
                .fold((Matrix2::zeros(), Vector2::zeros()), |(m, r), (c, &dl)| {
                    (m + c * c.transpose(), r + c * dl)
                });
            // Invertible: Segment::validate checked the holes span every direction.
            let bend = normal.lu().solve(&rhs).unwrap_or_else(Vector2::zeros);
            for (c, &dl) in axes.iter().zip(values) {
                let misfit = (c.dot(&bend) - dl).abs();
                residual_mm = residual_mm.max(misfit);
            }
            u[i] = match self.coupling() {
                Coupling::Uncoupled => bend,
                Coupling::PassThrough => bend - previous,
            };
            previous = bend;
        }
        let config = Config::from_bending_vectors(&u, self.convention());
        config.check_angles("configuration fitted to tendon displacements")?;
        Ok(TendonFit {
            config,
            residual_mm,
        })
    }

    /// The configuration that servo angles (deg, robot order) produce, via eq. (8) and
    /// [`config_from_tendon_displacements`](Self::config_from_tendon_displacements). Angles
    /// outside their servo's range are an error.
    ///
    /// # Examples
    /// ```
    /// let robot = contikin::Robot::paper();
    /// let fit = robot.config_from_servo_angles(&[90.0; 6])?;
    /// assert_eq!(fit.config.0[0].theta, 0.0);
    /// assert!(robot.config_from_servo_angles(&[90.0, 90.0, 90.0, 90.0, 90.0, -1e9]).is_err());
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn config_from_servo_angles(&self, angles_deg: &[f64]) -> Result<TendonFit<N>, Error> {
        let dl = self.tendon_displacements_from_servo_angles(angles_deg)?;
        self.config_from_tendon_displacements(&dl)
    }
}
