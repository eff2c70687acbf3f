//! The model interface: servo commands in, the tip out.
//!
//! A [`TipModel`] says where a robot's tip goes for its servo angles (deg), how the tip moves
//! with them (the Jacobian, mm/deg) and, for a path, which angles put the tip on it (the open
//! loop). Calibration fits a model's robot parameters to measured tips
//! ([`CalibrationOptions::model`](crate::CalibrationOptions::model)) and the tip controller
//! steps with its Jacobian and starts from its open loop
//! ([`ControllerOptions::model`](crate::ControllerOptions::model)), through this trait alone: a new model (dynamics, friction) is one new type, with no edit
//! to either.
//!
//! The models here: [`ConstantCurvature`] (geometry only), [`LoadAware`] (the Cosserat
//! statics under loads, the tendons held at the servo angles' shortenings), and [`Model`],
//! the choice between the two by name that the files, Python and the command line use.

use nalgebra::{SMatrix, SVector, Vector3};

use crate::statics::Differences;
use crate::{
    Error, Linearization, Loads, MAX_TENDONS, Robot, Rod, StaticsOptions, StaticsResult,
    TendonValues,
};

/// A model of how a robot's tip answers its servo commands.
///
/// Every method takes the robot (its tendon map, servo ranges, geometry, backbone) and the
/// model's per-use state `warm`: what one evaluation leaves for the next nearby one (a warm
/// start, a cached linearization). State is a value: it can be copied, kept per sample, or
/// reset with `Default`.
///
/// # Examples
/// A model is one type. This one is constant curvature with the tip 1 mm higher:
/// ```
/// use contikin::nalgebra::Vector3;
/// use contikin::{ConstantCurvature, Error, Robot, TipModel};
///
/// struct Raised;
///
/// impl<const N: usize> TipModel<N> for Raised {
///     type Warm = ();
///     fn name(&self) -> &'static str { "raised" }
///     fn tip_mm(&self, robot: &Robot<N>, angles_deg: &[f64], _: &mut ()) -> Result<Vector3<f64>, Error> {
///         Ok(ConstantCurvature.tip_mm(robot, angles_deg, &mut ())? + Vector3::z())
///     }
/// }
///
/// let robot = Robot::paper();
/// let angles = [100.0, 85.0, 80.0, 95.0, 75.0, 110.0];
/// let cc = ConstantCurvature.tip_mm(&robot, &angles, &mut ())?;
/// assert!((Raised.tip_mm(&robot, &angles, &mut ())? - cc - Vector3::z()).norm() < 1e-12);
/// // The Jacobian comes by differences unless the model gives its own.
/// let j = Raised.jacobian_mm_per_deg(&robot, &angles, 0.0, &mut ())?;
/// let jc = ConstantCurvature.jacobian_mm_per_deg(&robot, &angles, 0.0, &mut ())?;
/// assert!((j - jc).norm() < 1e-6);
/// # Ok::<(), contikin::Error>(())
/// ```
pub trait TipModel<const N: usize> {
    /// What one evaluation leaves for the next: a warm start, a cached linearization; `()`
    /// for none.
    type Warm: Clone + Default + core::fmt::Debug + Send;

    /// A short name for messages, e.g. `"cc"`.
    fn name(&self) -> &'static str;

    /// True when the model uses the robot's backbone (its stiffness can then be fitted).
    fn uses_backbone(&self) -> bool {
        false
    }

    /// True when a tip costs a solve (about a millisecond), so that many samples are worth
    /// spreading over threads; false for closed forms (a microsecond).
    fn costly(&self) -> bool {
        false
    }

    /// True when a tip depends on the commands before it, not on the servo angles alone
    /// (tendon friction): each [`tip_mm`](Self::tip_mm) then takes `warm` as the state the
    /// last command left, so samples must be evaluated in the order they were commanded, each
    /// from the one before. Default: false.
    fn history_dependent(&self, robot: &Robot<N>) -> bool {
        let _ = robot;
        false
    }

    /// Checks that `robot` has what the model needs (a backbone for the statics), with an
    /// error that says what is missing.
    fn check(&self, robot: &Robot<N>) -> Result<(), Error> {
        let _ = robot;
        Ok(())
    }

    /// The loads the model assumes besides the tendons (gravity, a tip load): what the
    /// tendons' rated loads are checked under ([`TensionGuard`](crate::TensionGuard)).
    /// Default: none, as for a geometric model.
    fn loads(&self) -> Loads {
        Loads::default()
    }

    /// The tip (mm, base frame) at `servo_angles_deg` (deg, robot order), from and updating
    /// `warm`. Angles outside the servo ranges, and a model that has no answer there, are
    /// errors; a non-finite tip is never returned.
    fn tip_mm(
        &self,
        robot: &Robot<N>,
        servo_angles_deg: &[f64],
        warm: &mut Self::Warm,
    ) -> Result<Vector3<f64>, Error>;

    /// The tip's Jacobian in the servo angles (mm/deg, columns past `n_tendons` zero) at
    /// `servo_angles_deg`. A model whose Jacobian is costly may reuse the one it computed
    /// last while the angles are within `reuse_within_deg` (the norm over all servos) of
    /// where it did. Default: forward differences of [`tip_mm`](Self::tip_mm), stepping
    /// inward at a range's end.
    fn jacobian_mm_per_deg(
        &self,
        robot: &Robot<N>,
        servo_angles_deg: &[f64],
        reuse_within_deg: f64,
        warm: &mut Self::Warm,
    ) -> Result<SMatrix<f64, 3, MAX_TENDONS>, Error> {
        let _ = reuse_within_deg;
        differenced_jacobian(robot, servo_angles_deg, |a| self.tip_mm(robot, a, warm))
    }

    /// The open-loop servo angles (deg) for each point of a path (mm), each from the one
    /// before. Default: constant curvature's, moved by how far this model's tip is from
    /// constant curvature's at each of them (one correction).
    #[cfg(feature = "std")]
    fn plan_deg(
        &self,
        robot: &Robot<N>,
        points_mm: &[Vector3<f64>],
    ) -> Result<std::vec::Vec<TendonValues>, OutOfReach> {
        let mut warm = Self::Warm::default();
        let cc = ConstantCurvature.plan_deg(robot, points_mm)?;
        let mut shifted = std::vec::Vec::with_capacity(points_mm.len());
        for (index, (p, a)) in points_mm.iter().zip(cc).enumerate() {
            let failed = |e| OutOfReach::failed(index, e);
            let offset = self.tip_mm(robot, &a, &mut warm).map_err(failed)?
                - ConstantCurvature
                    .tip_mm(robot, &a, &mut ())
                    .map_err(failed)?;
            let again = ConstantCurvature
                .plan_deg(robot, &[p - offset])
                .map_err(|o| OutOfReach { index, ..o })?;
            shifted.extend(again);
        }
        Ok(shifted)
    }
}

/// Where a model has no open-loop answer inside the servo ranges: point `index` of the path
/// is `residual_mm` from the tip of the model's best answer; or the model reaches it, but only
/// with a servo past its range (`past_servo_range`, with that servo's
/// [`Error::ServoOutOfRange`] as `cause`); or the model failed there (`cause`, e.g. a robot
/// without a backbone for the statics, with `residual_mm` infinite).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OutOfReach {
    /// The path point (0 for a single target).
    pub index: usize,
    /// The model's best miss (mm): about 0 when only a servo range is in the way.
    pub residual_mm: f64,
    /// The model's error, when it failed rather than missed; the first servo angle past its
    /// range, when that is what is in the way.
    pub cause: Option<Error>,
    /// True when the model reaches the point, but only with a servo past its range.
    pub past_servo_range: bool,
}

impl OutOfReach {
    /// Point `index` missed by `residual_mm`.
    pub fn missed(index: usize, residual_mm: f64) -> Self {
        Self {
            index,
            residual_mm,
            cause: None,
            past_servo_range: false,
        }
    }

    /// Point `index` is reached `residual_mm` close, but only with a servo past its range
    /// (`error`, the first one).
    pub fn past_servo_range(index: usize, residual_mm: f64, error: Error) -> Self {
        Self {
            cause: Some(error),
            past_servo_range: true,
            ..Self::missed(index, residual_mm)
        }
    }

    /// The model failed at point `index` with `error`: an unreachable target is a miss by its
    /// distance, any other error its cause.
    pub fn failed(index: usize, error: Error) -> Self {
        match error {
            Error::UnreachableTarget { residual_mm } => Self::missed(index, residual_mm),
            e => Self {
                index,
                residual_mm: f64::INFINITY,
                cause: Some(e),
                past_servo_range: false,
            },
        }
    }
}

/// One angle per servo of `robot`: their count, or the error that says so.
fn check_count<const N: usize>(robot: &Robot<N>, angles_deg: &[f64]) -> Result<usize, Error> {
    let n = robot.n_tendons();
    if angles_deg.len() != n {
        return Err(Error::WrongLength {
            what: "servo angles",
            expected: n,
            found: angles_deg.len(),
        });
    }
    Ok(n)
}

/// Step of the differenced Jacobians (deg).
const FD_STEP_DEG: f64 = 1e-4;

/// The Jacobian (mm/deg) of `tip` at `angles_deg` by forward differences, each step inward
/// from its servo's range's end.
fn differenced_jacobian<const N: usize>(
    robot: &Robot<N>,
    angles_deg: &[f64],
    mut tip: impl FnMut(&[f64]) -> Result<Vector3<f64>, Error>,
) -> Result<SMatrix<f64, 3, MAX_TENDONS>, Error> {
    let n = check_count(robot, angles_deg)?;
    let mut a = [0.0; MAX_TENDONS];
    a[..n].copy_from_slice(angles_deg);
    let at = tip(&a[..n])?;
    let mut j = SMatrix::<f64, 3, MAX_TENDONS>::zeros();
    for (c, t) in robot.tendons().enumerate() {
        let h = if a[c] + FD_STEP_DEG <= t.actuator.max_deg {
            FD_STEP_DEG
        } else {
            -FD_STEP_DEG
        };
        a[c] += h;
        j.set_column(c, &((tip(&a[..n])? - at) / h));
        a[c] -= h;
    }
    Ok(j)
}

/// Constant curvature: the servo angles' tendon shortenings fitted to a configuration
/// (eq. 8 and the tendon map inverted), and its tip (eqs. 1–4). Geometry only: no loads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ConstantCurvature;

impl<const N: usize> TipModel<N> for ConstantCurvature {
    type Warm = ();

    fn name(&self) -> &'static str {
        "cc"
    }

    fn tip_mm(
        &self,
        robot: &Robot<N>,
        servo_angles_deg: &[f64],
        _: &mut (),
    ) -> Result<Vector3<f64>, Error> {
        let fit = robot.config_from_servo_angles(servo_angles_deg)?;
        Ok(robot.tip_position(&fit.config))
    }

    /// Inverse kinematics along the path (the trajectory walker, warm-started point to
    /// point), each answer inside the servo ranges.
    #[cfg(feature = "std")]
    fn plan_deg(
        &self,
        robot: &Robot<N>,
        points_mm: &[Vector3<f64>],
    ) -> Result<std::vec::Vec<TendonValues>, OutOfReach> {
        let mut solver = crate::TrajectorySolver::new(robot, None, crate::Solver::default());
        let mut plan = std::vec::Vec::with_capacity(points_mm.len());
        for (index, p) in points_mm.iter().enumerate() {
            let ik = solver.step(p);
            if !ik.converged() {
                return Err(OutOfReach::missed(index, ik.residual_mm));
            }
            match robot.servo_angles_deg(&ik.q) {
                Ok(a) => plan.push(a),
                Err(e) => return Err(OutOfReach::past_servo_range(index, ik.residual_mm, e)),
            }
        }
        Ok(plan)
    }
}

/// Runge–Kutta steps per segment of the load-aware Jacobian (the controller's model).
/// Measured on the paper robot on the demo's spring under gravity, against 32 steps, over 20
/// servo-angle sets within ±15° of the control bench's: the tip within 0.41 µm, the Jacobian
/// within 2.9e-4 (relative; as close as 6 steps get, the finite differences' own error; test
/// `three_steps_keep_the_controllers_model_within_a_micrometre`). Measured once on strong bends
/// (the first segment at 0.6 to 3 rad, the same weight): 3 steps within 0.6 mm of 12, where 2
/// miss by 11 mm.
const JACOBIAN_STEPS: usize = 3;

/// How the load-aware Jacobian differences the rod: forward, one shot a column. It only
/// steers a loop that measures where the tip went, where the public [`Rod::linearize`] is an
/// answer and takes central differences: where every tendon is taut (the tendons'
/// compliance is ill-conditioned there) those were 4e-4 off on a case where forward ones were
/// 1 % off, but took a fresh control cycle from 176 to 277 µs (control bench, 2026-12-13),
/// past its 200 µs target.
const JACOBIAN_DIFFERENCES: Differences = Differences::Forward;

/// The largest equilibrium error (a share of the load scale) of a predicted linearization
/// point before the Jacobian solves the statics again.
const MAX_PREDICTED_RESIDUAL: f64 = 1e-3;

/// The load-aware statics under `loads`: the Cosserat rod with tendons
/// ([`Rod`]), the tendons held at the servo angles' shortenings (displacement control, each
/// taut or slack). Needs the robot's backbone.
///
/// Its tip is the full statics (12 steps per segment). Its Jacobian is through the taut
/// tendons' compliance at the equilibrium ([`Rod::linearize`]), on a 3-step integration by
/// forward differences, moved along by the tendons' linear response ([`Rod::relinearize`], no
/// solve) while that point's equilibrium error stays below 1e-3 of the load scale and no
/// tendon changes between slack and taut (then solved again). Its open loop is the inverse
/// statics, warm-started along the path.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoadAware {
    /// The loads besides the tendons.
    pub loads: Loads,
}

/// What the load-aware model keeps between evaluations.
#[derive(Clone, Debug, Default)]
pub struct LoadAwareWarm {
    /// The last equilibrium: the next solve's warm start and, with tendon friction, the
    /// tendons' history it continues from.
    pub statics: Option<StaticsResult>,
    /// The angles and tendon displacements the rod was last linearized at, and that
    /// linearization.
    pub linearized: Option<(SVector<f64, MAX_TENDONS>, TendonValues, Linearization)>,
}

impl LoadAware {
    /// The statics at `displacements_mm` (warm-started from `start`), linearized there.
    fn solve_and_linearize<const N: usize>(
        &self,
        rod: &Rod<N>,
        displacements_mm: &[f64],
        start: Option<&StaticsResult>,
        o: &StaticsOptions,
    ) -> Result<Linearization, Error> {
        let at = rod.solve_displacements(displacements_mm, &self.loads, start, o)?;
        if !at.converged() {
            return Err(Error::ModelFailed {
                model: "statics",
                reason: statics_failure(at.status),
            });
        }
        Ok(rod.linearize_by(&at, &self.loads, o, JACOBIAN_DIFFERENCES))
    }
}

/// A Jacobian per mm of tendon displacement as one per degree of servo: each displacement
/// moves with its own servo only, by direction·R·π/180 mm/deg.
fn per_degree<const N: usize>(
    robot: &Robot<N>,
    mut j: SMatrix<f64, 3, MAX_TENDONS>,
) -> SMatrix<f64, 3, MAX_TENDONS> {
    for (c, t) in robot.tendons().enumerate() {
        let a = &t.actuator;
        let slope = a.direction.sign() * a.pulley_radius_mm * (core::f64::consts::PI / 180.0);
        for r in 0..3 {
            j[(r, c)] *= slope;
        }
    }
    j
}

/// Why a statics solve has no answer, in words.
pub(crate) fn statics_failure(status: crate::StaticsStatus) -> &'static str {
    match status {
        crate::StaticsStatus::NonFinite => {
            "the statics solve left finite numbers (status non-finite): commands or loads beyond what the rod carries"
        }
        crate::StaticsStatus::Stalled => "the statics solve stalled: no equilibrium found",
        crate::StaticsStatus::Unstable => {
            "the statics found only an unstable equilibrium: the rod would not stay there"
        }
        _ => "the statics solve ran out of iterations",
    }
}

impl<const N: usize> TipModel<N> for LoadAware {
    type Warm = LoadAwareWarm;

    fn name(&self) -> &'static str {
        "statics"
    }

    fn uses_backbone(&self) -> bool {
        true
    }

    fn costly(&self) -> bool {
        true
    }

    fn check(&self, robot: &Robot<N>) -> Result<(), Error> {
        Rod::from_robot(robot).map(|_| ())
    }

    /// True when some tendon has friction with its guides: the tip then depends on the
    /// tendons' history, which `warm`'s last equilibrium carries.
    fn history_dependent(&self, robot: &Robot<N>) -> bool {
        robot.tendons().any(|t| t.friction_coefficient > 0.0)
    }

    fn loads(&self) -> Loads {
        self.loads
    }

    fn tip_mm(
        &self,
        robot: &Robot<N>,
        servo_angles_deg: &[f64],
        warm: &mut LoadAwareWarm,
    ) -> Result<Vector3<f64>, Error> {
        let rod = Rod::from_robot(robot)?;
        // With friction the last equilibrium is the tendons' history too: the tensions this
        // command leaves depend on the way it was approached.
        let rod = match &warm.statics {
            Some(last) if rod.has_friction() => rod.with_history(last),
            _ => rod,
        };
        let d = robot.tendon_displacements_from_servo_angles(servo_angles_deg)?;
        let r = rod.solve_displacements(
            &d,
            &self.loads,
            warm.statics.as_ref(),
            &StaticsOptions::default(),
        )?;
        if !r.converged() {
            return Err(Error::ModelFailed {
                model: "statics",
                reason: statics_failure(r.status),
            });
        }
        let tip = r.tip_mm;
        warm.statics = Some(r);
        Ok(tip)
    }

    fn jacobian_mm_per_deg(
        &self,
        robot: &Robot<N>,
        servo_angles_deg: &[f64],
        reuse_within_deg: f64,
        warm: &mut LoadAwareWarm,
    ) -> Result<SMatrix<f64, 3, MAX_TENDONS>, Error> {
        let n = check_count(robot, servo_angles_deg)?;
        let mut now = SVector::<f64, MAX_TENDONS>::zeros();
        now.as_mut_slice()[..n].copy_from_slice(servo_angles_deg);
        // Near the last linearization: its Jacobian again, with no rod to build.
        if let Some((at, _, last)) = &warm.linearized
            && (now - at).norm() <= reuse_within_deg
        {
            return Ok(per_degree(robot, last.jacobian));
        }
        let d = robot.tendon_displacements_from_servo_angles(servo_angles_deg)?;
        let o = StaticsOptions {
            steps_per_segment: JACOBIAN_STEPS,
            ..StaticsOptions::default()
        };
        let rod = Rod::from_robot(robot)?;
        let lin = match &warm.linearized {
            // Moved on from the last point by the tendons' linear response, unless its
            // equilibrium error has grown or a tendon changes between slack and taut, which
            // the linear response cannot see: a taut one let out to zero tension, or a slack
            // one whose shortening there falls below its command (pulled in, or its path
            // lengthened by the rod's motion), so it would be stretched. Then solved again.
            Some((_, commanded, last)) => {
                let change: TendonValues = d.iter().zip(commanded).map(|(a, b)| a - b).collect();
                let next = rod.relinearize_by(last, &change, &self.loads, &o, JACOBIAN_DIFFERENCES);
                let slack = |l: &Linearization, i: usize| l.point.tensions_n[i] <= 0.0;
                let same_tendons = (0..n).all(|i| {
                    slack(last, i) == slack(&next, i)
                        && (!slack(&next, i) || next.shortenings_mm[i] >= d[i])
                });
                if next.residual <= MAX_PREDICTED_RESIDUAL && same_tendons {
                    next
                } else {
                    self.solve_and_linearize(&rod, &d, Some(&last.point), &o)?
                }
            }
            None => self.solve_and_linearize(&rod, &d, None, &o)?,
        };
        let j = per_degree(robot, lin.jacobian);
        warm.linearized = Some((now, d, lin));
        Ok(j)
    }

    /// The inverse statics under the loads, each point warm-started from the one before.
    #[cfg(feature = "std")]
    fn plan_deg(
        &self,
        robot: &Robot<N>,
        points_mm: &[Vector3<f64>],
    ) -> Result<std::vec::Vec<TendonValues>, OutOfReach> {
        let inverse = crate::InverseStatics::new(robot, Default::default())
            .map_err(|e| OutOfReach::failed(0, e))?;
        let mut last: Option<crate::InverseStaticsResult<N>> = None;
        let mut plan = std::vec::Vec::with_capacity(points_mm.len());
        for (index, p) in points_mm.iter().enumerate() {
            let r = inverse
                .solve_target(p, &self.loads, last.as_ref())
                .map_err(|e| OutOfReach::failed(index, e))?;
            let angles = robot.servo_angles_from_displacements_deg(&r.tendon_displacements_mm);
            if !r.converged {
                return Err(OutOfReach::missed(index, r.residual_mm));
            }
            if let Err(e) = robot.check_servo_angles(&angles) {
                return Err(OutOfReach::past_servo_range(index, r.residual_mm, e));
            }
            plan.push(angles);
            last = Some(r);
        }
        Ok(plan)
    }
}

/// The models by name: what robot files, Python and the command line choose between, for
/// calibration and the tip controller alike.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// [`ConstantCurvature`].
    ConstantCurvature,
    /// [`LoadAware`] under these loads.
    Statics(Loads),
}

impl Model {
    /// Every model's name: `"cc"`, `"statics"`.
    pub const NAMES: [&'static str; 2] = ["cc", "statics"];

    /// The model named `name` ([`NAMES`](Self::NAMES)); the load-aware one under `loads`
    /// (constant curvature has none to take).
    ///
    /// # Examples
    /// ```
    /// use contikin::{Loads, Model};
    /// assert_eq!(Model::from_name("cc", Loads::default())?, Model::ConstantCurvature);
    /// assert!(matches!(Model::from_name("statics", Loads::default())?, Model::Statics(_)));
    /// let e = Model::from_name("static", Loads::default()).unwrap_err();
    /// assert_eq!(e.to_string(), "model: expected 'cc' or 'statics'");
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn from_name(name: &str, loads: Loads) -> Result<Self, Error> {
        match name {
            "cc" => Ok(Model::ConstantCurvature),
            "statics" => Ok(Model::Statics(loads)),
            _ => Err(Error::UnknownName {
                what: "model",
                expected: &Self::NAMES,
            }),
        }
    }
}

impl Default for Model {
    /// Constant curvature.
    fn default() -> Self {
        Model::ConstantCurvature
    }
}

impl<const N: usize> TipModel<N> for Model {
    type Warm = LoadAwareWarm;

    fn name(&self) -> &'static str {
        match self {
            Model::ConstantCurvature => "cc",
            Model::Statics(_) => "statics",
        }
    }

    fn uses_backbone(&self) -> bool {
        matches!(self, Model::Statics(_))
    }

    fn costly(&self) -> bool {
        matches!(self, Model::Statics(_))
    }

    fn check(&self, robot: &Robot<N>) -> Result<(), Error> {
        match self {
            Model::ConstantCurvature => Ok(()),
            Model::Statics(loads) => LoadAware { loads: *loads }.check(robot),
        }
    }

    fn loads(&self) -> Loads {
        match self {
            Model::ConstantCurvature => Loads::default(),
            Model::Statics(loads) => *loads,
        }
    }

    fn tip_mm(
        &self,
        robot: &Robot<N>,
        servo_angles_deg: &[f64],
        warm: &mut LoadAwareWarm,
    ) -> Result<Vector3<f64>, Error> {
        match self {
            Model::ConstantCurvature => ConstantCurvature.tip_mm(robot, servo_angles_deg, &mut ()),
            Model::Statics(loads) => {
                LoadAware { loads: *loads }.tip_mm(robot, servo_angles_deg, warm)
            }
        }
    }

    fn jacobian_mm_per_deg(
        &self,
        robot: &Robot<N>,
        servo_angles_deg: &[f64],
        reuse_within_deg: f64,
        warm: &mut LoadAwareWarm,
    ) -> Result<SMatrix<f64, 3, MAX_TENDONS>, Error> {
        match self {
            Model::ConstantCurvature => ConstantCurvature.jacobian_mm_per_deg(
                robot,
                servo_angles_deg,
                reuse_within_deg,
                &mut (),
            ),
            Model::Statics(loads) => LoadAware { loads: *loads }.jacobian_mm_per_deg(
                robot,
                servo_angles_deg,
                reuse_within_deg,
                warm,
            ),
        }
    }

    #[cfg(feature = "std")]
    fn plan_deg(
        &self,
        robot: &Robot<N>,
        points_mm: &[Vector3<f64>],
    ) -> Result<std::vec::Vec<TendonValues>, OutOfReach> {
        match self {
            Model::ConstantCurvature => ConstantCurvature.plan_deg(robot, points_mm),
            Model::Statics(loads) => LoadAware { loads: *loads }.plan_deg(robot, points_mm),
        }
    }
}
