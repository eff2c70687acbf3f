//! Dynamics: the Cosserat rod with tendons in time (Till, Aloi & Rucker, "Real-time dynamics
//! of soft and continuum robots based on Cosserat rod models", IJRR 38(6), 2019 — the paper's
//! ref. [8]).
//!
//! The rod of the statics ([`Rod`]) gains its inertia (the segment's `mass_g` spread along
//! it, point and end masses as concentrated masses, rotational inertia ρJ), Kelvin–Voigt
//! strain-rate damping and square-law air drag ([`Damping`]). Time is discretised implicitly
//! by BDF-α ([`DynamicsOptions::alpha`]; no stability limit on the step), and each time step
//! is a boundary-value problem in arc length solved by shooting with the statics' machinery
//! (the same order-6 Runge–Kutta steps, the same quasi-Newton solver), warm-started from the
//! last step. The first state is the static equilibrium, so a rod left alone stays there.
//!
//! - [`pde`]: the equations at one point of the rod at one time step.
//! - [`bdf`]: the time discretisation.
//! - [`simulation`]: the time-stepping object, [`Simulation`].
//!
//! One choice of discretisation, stated: the history of the time derivatives is kept at every
//! Runge–Kutta stage of the fixed arc-length grid (7 per step), each stage's time derivative
//! being BDF-α's of that stage's own values. At rest every time derivative vanishes and the
//! arc-length integration is the statics' exactly (order 6); the dynamic terms are consistent
//! to second order in the arc-length step at least (measured in the tests).

mod bdf;
mod pde;
mod simulation;

pub use simulation::{DynamicsState, Simulation, Slot};

use crate::Error;
#[cfg(doc)]
use crate::Rod;

/// Damping of the rod's motion (the same for every segment): Kelvin–Voigt strain-rate damping
/// of bending and torsion, Bbt = diag(b, b, b), and of shear and extension, Bse = diag(b, b, b),
/// and air drag by the square law, a distributed force −C·q∘|q| per length at body-frame
/// velocity q (Till et al.'s form). All zero: no damping.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Damping {
    /// Bbt (N·mm²·s): internal moment per rate of curvature (Till's B_bt; his tendon robot's
    /// 5e-4 N·m²·s is 500 N·mm²·s).
    #[cfg_attr(feature = "serde", serde(default))]
    pub bending_torsion_nmm2s: f64,
    /// Bse (N·s): internal force per rate of strain (Till's B_se).
    #[cfg_attr(feature = "serde", serde(default))]
    pub shear_extension_ns: f64,
    /// C (kg/m², SI): the drag force per length (N/m) per squared speed ((m/s)²).
    #[cfg_attr(feature = "serde", serde(default))]
    pub drag_kg_per_m2: f64,
}

impl Damping {
    /// The damping of Till, Aloi & Rucker's tendon robot ([`Robot::till_tendon_robot`]):
    /// Bbt = 5e-4 N·m²·s = 500 N·mm²·s, Bse = 0, drag C = 1e-4 kg/m².
    ///
    /// [`Robot::till_tendon_robot`]: crate::Robot::till_tendon_robot
    pub const TILL_TENDON_ROBOT: Self = Self {
        bending_torsion_nmm2s: 500.0,
        shear_extension_ns: 0.0,
        drag_kg_per_m2: 1e-4,
    };

    /// Damping assumed for the paper's robot on its assumed spring
    /// ([`BackboneDescription::ASSUMED_PAPER_SPRING`](crate::BackboneDescription::ASSUMED_PAPER_SPRING)),
    /// which the paper does not give: Till's tendon robot's ratio of bending damping to bending
    /// stiffness (5e-4 N·m²·s over EI = 0.0339 N·m², 0.0148 s) on EI = 5e4 N·mm², 740 N·mm²·s,
    /// and his drag, 1e-4 kg/m². An assumption, not a measurement: what `contikin simulate` and
    /// the demo put the paper's robot on.
    pub const ASSUMED_PAPER_SPRING: Self = Self {
        bending_torsion_nmm2s: 740.0,
        shear_extension_ns: 0.0,
        drag_kg_per_m2: 1e-4,
    };
}

/// Till, Aloi & Rucker's tendon command for [`Robot::till_tendon_robot`] at `t_s` (s): the
/// tendon pulled in 16.19 mm over 3.652 to 3.967 s, held, let back out over 17.63 to 17.94 s
/// (mm, positive = pulled in): the input of their published example and of contikin's test
/// and benchmark against it.
///
/// [`Robot::till_tendon_robot`]: crate::Robot::till_tendon_robot
///
/// # Examples
/// ```
/// use contikin::till_tendon_pull_mm;
/// assert_eq!(till_tendon_pull_mm(1.0), 0.0);
/// assert_eq!(till_tendon_pull_mm(10.0), 16.19);
/// assert!((till_tendon_pull_mm(17.785) - 16.19 / 2.0).abs() < 1e-9);
/// ```
pub fn till_tendon_pull_mm(t_s: f64) -> f64 {
    let (depth, t1, t2, t3, t4) = (16.19, 3.652, 3.967, 17.63, 17.94);
    if t_s > t1 && t_s <= t2 {
        depth * (t_s - t1) / (t2 - t1)
    } else if t_s > t2 && t_s <= t3 {
        depth
    } else if t_s > t3 && t_s <= t4 {
        depth * (t4 - t_s) / (t4 - t3)
    } else {
        0.0
    }
}

/// The largest damping coefficient accepted (any unit): beyond it the motion is frozen for
/// any rod a robot file can describe.
pub const MAX_DAMPING: f64 = 1e12;

impl Damping {
    /// Checks that every coefficient is finite, ≥ 0 and at most [`MAX_DAMPING`].
    ///
    /// # Examples
    /// ```
    /// let d = contikin::Damping { bending_torsion_nmm2s: -1.0, ..Default::default() };
    /// assert!(d.validate().unwrap_err().to_string().contains("bending_torsion_nmm2s"));
    /// ```
    pub fn validate(&self) -> Result<(), Error> {
        Error::check_options(&[
            (
                "bending_torsion_nmm2s",
                self.bending_torsion_nmm2s,
                0.0,
                MAX_DAMPING,
            ),
            (
                "shear_extension_ns",
                self.shear_extension_ns,
                0.0,
                MAX_DAMPING,
            ),
            ("drag_kg_per_m2", self.drag_kg_per_m2, 0.0, MAX_DAMPING),
        ])
    }
}

/// Settings of a [`Simulation`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DynamicsOptions {
    /// The time step (s). Default 1 ms.
    pub dt_s: f64,
    /// BDF-α's α, in [−0.3, 0]: 0 is BDF2 (numerical damping of the fastest modes, the
    /// default), less damping towards −0.3. Below −0.3 the scheme, with the stiff extension
    /// and shear modes of a rod and the stage-wise history of this discretisation, was seen
    /// to grow without bound: a free steel cantilever (Till's) diverged after 45 steps of 1 ms
    /// at −0.4, 200 steps of 2 ms at −0.45, 505 of 1 ms at −0.35, within 40–280 steps at
    /// −0.5 (the trapezoidal rule); −0.3 ran 3000 steps at 1, 2 and 4 ms (measured
    /// 2026-12-17).
    pub alpha: f64,
    /// Runge–Kutta steps per segment (order 6, 7 stages each, every stage a point with a
    /// history). Default 12, as the statics.
    pub steps_per_segment: usize,
    /// Stop each step's solve when every tip residual is below this share of the load scale
    /// (as [`StaticsOptions::tolerance`](crate::StaticsOptions::tolerance)). Default 1e-9.
    pub tolerance: f64,
    /// Newton iterations per time step at most. Default 30.
    pub max_iterations: u32,
}

impl Default for DynamicsOptions {
    fn default() -> Self {
        Self {
            dt_s: 1e-3,
            alpha: 0.0,
            steps_per_segment: 12,
            tolerance: 1e-9,
            max_iterations: 30,
        }
    }
}

/// The smallest α accepted ([`DynamicsOptions::alpha`]).
pub const MIN_ALPHA: f64 = -0.3;

/// The most arc-length steps per segment a simulation takes (each keeps 7 points of history).
pub const MAX_DYNAMICS_STEPS: usize = 1000;

impl DynamicsOptions {
    /// Checks the options: a step of 1 µs to 1 s, α in [−0.3, 0], 1 to
    /// [`MAX_DYNAMICS_STEPS`] steps per segment, a tolerance from 1e-15 to 1e-4, at least one
    /// iteration.
    ///
    /// # Examples
    /// ```
    /// use contikin::DynamicsOptions;
    /// assert!(DynamicsOptions::default().validate().is_ok());
    /// let bad = DynamicsOptions { alpha: 0.3, ..Default::default() };
    /// assert!(bad.validate().unwrap_err().to_string().starts_with("alpha"));
    /// ```
    pub fn validate(&self) -> Result<(), Error> {
        Error::check_options(&[
            ("dt_s", self.dt_s, 1e-6, 1.0),
            ("alpha", self.alpha, MIN_ALPHA, 0.0),
            (
                "steps_per_segment",
                self.steps_per_segment as f64,
                1.0,
                MAX_DYNAMICS_STEPS as f64,
            ),
            ("tolerance", self.tolerance, 1e-15, 1e-4),
            ("max_iterations", f64::from(self.max_iterations), 1.0, 1e6),
        ])
    }
}
