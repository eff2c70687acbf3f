//! Calibration: the robot's parameters fitted to measured tips.
//!
//! Each sample is the servo angles commanded (deg) and the tip a tracker measured (mm, in the
//! tracker's frame). The model maps the angles to tendon shortenings (eq. 8, through each
//! servo's offset and pulley), then to a tip: the constant-curvature configuration fitted to
//! them, or the load-aware statics holding them ([`Model`]); the tip goes through the base pose
//! (base frame → tracker frame). Levenberg–Marquardt moves the chosen parameter groups
//! ([`Group`]) to minimise a robust sum of the tip errors (iteratively reweighted: [`Loss`]);
//! the Jacobian is by forward differences. The standard deviations come from the Jacobian at
//! the answer and the residuals' variance. A parameter the data cannot see (its column zero, or
//! a direction of the Jacobian the data do not constrain that is that parameter alone) is named
//! in a warning and gets an infinite standard deviation instead of a confident value; a
//! combination of several that the data do not constrain is named, and stays at its nominal
//! value.

use std::string::{String, ToString};
use std::vec::Vec;
use std::{format, vec};

use nalgebra::{DMatrix, DVector, Matrix4, Rotation3, Vector3};

use crate::{BackboneDescription, Error, Model, Robot, RobotDescription, Stiffness, TipModel};

/// A group of parameters to fit; the names are the Python and command-line contract.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Group {
    /// Each segment's length (mm).
    LengthMm,
    /// Each segment's tendon hole radius (mm).
    TendonRadiusMm,
    /// A turn of each segment's hole pattern about its axis (rad), added to every hole angle.
    HoleAngleOffsetRad,
    /// One pulley radius for every servo (mm).
    PulleyRadiusMm,
    /// Each servo's own pulley radius (mm).
    PulleyRadiusMmPerTendon,
    /// Each servo's offset (deg): the angle it really turns to minus the one commanded.
    ServoOffsetDeg,
    /// The transform from the robot's base frame to the measurement frame: a rotation vector
    /// (rad, 3) and a translation (mm, 3).
    BasePose,
    /// Each segment's backbone bending stiffness EI (N·mm²): the load-aware model only.
    BendingStiffness,
    /// One friction coefficient μ for every tendon on its guides (dimensionless): the
    /// load-aware model only, from samples in the order they were commanded (friction's
    /// hysteresis shows where a servo reverses).
    FrictionCoefficient,
}

impl Group {
    /// Every group's name, in the order [`Group::ALL`] lists them.
    pub const NAMES: [&'static str; 9] = [
        "length_mm",
        "tendon_radius_mm",
        "hole_angle_offset_rad",
        "pulley_radius_mm",
        "pulley_radius_mm/tendon",
        "servo_offset_deg",
        "base_pose",
        "bending_stiffness",
        "friction_coefficient",
    ];

    /// Every group.
    pub const ALL: [Group; 9] = [
        Group::LengthMm,
        Group::TendonRadiusMm,
        Group::HoleAngleOffsetRad,
        Group::PulleyRadiusMm,
        Group::PulleyRadiusMmPerTendon,
        Group::ServoOffsetDeg,
        Group::BasePose,
        Group::BendingStiffness,
        Group::FrictionCoefficient,
    ];

    /// The group's name, e.g. `"servo_offset_deg"`.
    pub fn as_str(self) -> &'static str {
        Self::NAMES[Self::ALL.iter().position(|g| *g == self).unwrap_or(0)]
    }

    /// How many parameters the group has on `robot`.
    fn count<const N: usize>(self, robot: &Robot<N>) -> usize {
        match self {
            Group::LengthMm
            | Group::TendonRadiusMm
            | Group::HoleAngleOffsetRad
            | Group::BendingStiffness => N,
            Group::PulleyRadiusMm | Group::FrictionCoefficient => 1,
            Group::PulleyRadiusMmPerTendon | Group::ServoOffsetDeg => robot.n_tendons(),
            Group::BasePose => 6,
        }
    }
}

impl core::str::FromStr for Group {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        Self::NAMES
            .iter()
            .position(|n| *n == s)
            .map(|i| Self::ALL[i])
            .ok_or(Error::UnknownName {
                what: "calibration parameter group",
                expected: &Self::NAMES,
            })
    }
}

/// How tip errors count in the fit: squared (`"linear"`, least squares), or robustly, so that
/// a few gross outliers do not pull the answer: Huber (squared up to the scale, linear beyond)
/// or soft-L1 (2·s²·(√(1 + (e/s)²) − 1), smooth, about linear beyond the scale s).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loss {
    /// Squared errors.
    Linear,
    /// Huber's loss.
    Huber,
    /// Soft-L1.
    SoftL1,
}

impl Loss {
    /// Every loss's name.
    pub const NAMES: [&'static str; 3] = ["linear", "huber", "soft_l1"];

    /// The weight of a sample whose tip error is `e` (mm) at scale `s` (mm), in the
    /// reweighted least squares: dρ/d(e²) for the loss ρ(e²) (1 for squared errors).
    fn weight(self, e: f64, s: f64) -> f64 {
        match self {
            Loss::Linear => 1.0,
            Loss::Huber => {
                if e <= s {
                    1.0
                } else {
                    s / e
                }
            }
            Loss::SoftL1 => 1.0 / (1.0 + (e / s) * (e / s)).sqrt(),
        }
    }
}

impl core::str::FromStr for Loss {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "linear" => Ok(Loss::Linear),
            "huber" => Ok(Loss::Huber),
            "soft_l1" => Ok(Loss::SoftL1),
            _ => Err(Error::UnknownName {
                what: "loss",
                expected: &Self::NAMES,
            }),
        }
    }
}

/// Settings of [`calibrate`]: the model whose tips are fitted (any [`TipModel`]; by default
/// the named [`Model`]s, constant curvature unless told), and how.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationOptions<M = Model> {
    /// The groups to fit (each once).
    pub groups: Vec<Group>,
    /// The model. Default constant curvature.
    pub model: M,
    /// How errors count. Default soft-L1.
    pub loss: Loss,
    /// The error (mm) beyond which the robust losses stop counting it squared. Default 1.
    pub loss_scale_mm: f64,
    /// The share of the samples held out of the fit and evaluated on its answer, spread
    /// evenly through the data (0 to 0.9). Default 0.
    pub holdout: f64,
    /// Levenberg–Marquardt iterations at most, over every run. Default 100.
    pub max_iterations: u32,
    /// The RMS tip error (mm, inliers) above which a settled fit is
    /// [`CalibrationStatus::PoorFit`] instead of converged: the model does not explain the
    /// data. Default 5.
    pub max_rms_mm: f64,
}

impl<M> CalibrationOptions<M> {
    /// The default settings with another model.
    pub fn for_model(model: M) -> Self {
        let d = CalibrationOptions::<Model>::default();
        CalibrationOptions {
            groups: d.groups,
            model,
            loss: d.loss,
            loss_scale_mm: d.loss_scale_mm,
            holdout: d.holdout,
            max_iterations: d.max_iterations,
            max_rms_mm: d.max_rms_mm,
        }
    }
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        Self {
            groups: vec![Group::ServoOffsetDeg, Group::PulleyRadiusMm],
            model: Model::ConstantCurvature,
            loss: Loss::SoftL1,
            loss_scale_mm: 1.0,
            holdout: 0.0,
            max_iterations: 100,
            max_rms_mm: 5.0,
        }
    }
}

/// One fitted parameter.
#[derive(Clone, Debug, PartialEq)]
pub struct FittedParameter {
    /// Its group.
    pub group: Group,
    /// Its index in the group (segment, tendon, or base-pose component).
    pub index: usize,
    /// The value it started from (the robot's; 0 for offsets and the base pose).
    pub nominal: f64,
    /// The fitted value.
    pub value: f64,
    /// Its standard deviation; infinite when the data cannot see it.
    pub std: f64,
}

impl FittedParameter {
    /// `"group[index]"`, or the group's name for a one-parameter group.
    pub fn name(&self) -> String {
        if self.group == Group::PulleyRadiusMm {
            self.group.as_str().to_string()
        } else {
            format!("{}[{}]", self.group.as_str(), self.index)
        }
    }
}

/// What [`calibrate`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration<const N: usize> {
    /// The robot with the fitted parameters (servo offsets as shifted neutral angles).
    pub robot: Robot<N>,
    /// The base pose: base frame → measurement frame (4 × 4, mm); identity when not fitted.
    pub base_pose: Matrix4<f64>,
    /// Every fitted parameter, in the order of the groups asked for.
    pub parameters: Vec<FittedParameter>,
    /// RMS tip error of the fitted samples with the nominal parameters (mm), every one.
    pub rms_mm_before: f64,
    /// RMS tip error of the fitted samples with the fitted parameters (mm), outliers left
    /// out.
    pub rms_mm: f64,
    /// RMS tip error of the held-out samples with the fitted parameters (mm), outliers left
    /// out, when some were held out.
    pub holdout_rms_mm: Option<f64>,
    /// Each input row's tip error, model minus measured (mm); `None` for a row skipped for
    /// values that are not finite.
    pub residuals_mm: Vec<Option<Vector3<f64>>>,
    /// The same with the nominal parameters (mm).
    pub residuals_mm_before: Vec<Option<Vector3<f64>>>,
    /// Rows whose error is beyond 4 times the robust spread of the errors (for Gaussian noise
    /// of the same size on each axis about one sample in a thousand).
    pub outliers: Vec<usize>,
    /// Rows held out of the fit.
    pub held_out: Vec<usize>,
    /// What the data could not determine, by name.
    pub warnings: Vec<String>,
    /// Rows skipped for values that are not finite.
    pub skipped: usize,
    /// Levenberg–Marquardt iterations, over every run.
    pub iterations: u32,
    /// How the fit ended; only [`CalibrationStatus::Converged`] is a calibration to use.
    pub status: CalibrationStatus,
}

/// The parameter layout: (group, index in group) per unknown.
type Layout = Vec<(Group, usize)>;

/// The model of the robot with parameters `x` (in `layout`'s order): the robot, and the base
/// pose as rotation and translation.
fn apply<const N: usize>(
    nominal: &RobotDescription,
    layout: &Layout,
    x: &[f64],
) -> Result<(Robot<N>, Rotation3<f64>, Vector3<f64>), Error> {
    let mut d = nominal.clone();
    let mut omega = Vector3::zeros();
    let mut shift = Vector3::zeros();
    for (&(group, index), &v) in layout.iter().zip(x) {
        match group {
            Group::LengthMm => d.segments[index].length_mm = v,
            Group::TendonRadiusMm => d.segments[index].tendon_radius_mm = v,
            Group::HoleAngleOffsetRad => {
                let base = &nominal.segments[index];
                for (t, b) in d.segments[index].tendons.iter_mut().zip(&base.tendons) {
                    t.hole_angle_rad = b.hole_angle_rad + v;
                }
            }
            Group::PulleyRadiusMm => {
                for s in d.segments.iter_mut() {
                    for t in s.tendons.iter_mut() {
                        t.actuator.pulley_radius_mm = v;
                    }
                }
            }
            Group::PulleyRadiusMmPerTendon => {
                tendon_mut(&mut d, index).actuator.pulley_radius_mm = v
            }
            Group::ServoOffsetDeg => {
                // The servo turns to commanded + offset: the tendon is straight at a commanded
                // angle of neutral − offset.
                let neutral = tendon(nominal, index).actuator.neutral_deg;
                tendon_mut(&mut d, index).actuator.neutral_deg = neutral - v;
            }
            Group::BasePose => {
                if index < 3 {
                    omega[index] = v;
                } else {
                    shift[index - 3] = v;
                }
            }
            Group::FrictionCoefficient => {
                for s in d.segments.iter_mut() {
                    for t in s.tendons.iter_mut() {
                        t.friction_coefficient = v;
                    }
                }
            }
            Group::BendingStiffness => {
                let st = backbone_of(nominal, index)?;
                d.segments[index].backbone = Some(BackboneDescription {
                    bending_stiffness_nmm2: Some(v),
                    torsional_stiffness_nmm2: Some(st.torsional_nmm2),
                    axial_stiffness_n: Some(st.axial_n),
                    shear_stiffness_n: Some(st.shear_n),
                    ..BackboneDescription::default()
                });
            }
        }
    }
    let robot = Robot::try_from(d)?;
    Ok((robot, Rotation3::new(omega), shift))
}

/// Segment `index`'s backbone stiffness in `d` (its own description or the robot's).
fn backbone_of(d: &RobotDescription, index: usize) -> Result<Stiffness, Error> {
    d.segments[index]
        .backbone
        .as_ref()
        .or(d.backbone.as_ref())
        .ok_or(Error::Calibration {
            reason: "\"bending_stiffness\" needs the robot's backbone (backbone= or [backbone]) as its start",
        })?
        .stiffness(index)
}

fn tendon(d: &RobotDescription, index: usize) -> &crate::Tendon {
    d.segments
        .iter()
        .flat_map(|s| s.tendons.iter())
        .nth(index)
        .expect("a tendon index below n_tendons")
}

fn tendon_mut(d: &mut RobotDescription, index: usize) -> &mut crate::Tendon {
    d.segments
        .iter_mut()
        .flat_map(|s| s.tendons.iter_mut())
        .nth(index)
        .expect("a tendon index below n_tendons")
}

/// The nominal value of every parameter of `layout`.
fn nominal_values(d: &RobotDescription, layout: &Layout) -> Vec<f64> {
    layout
        .iter()
        .map(|&(group, index)| match group {
            Group::LengthMm => d.segments[index].length_mm,
            Group::TendonRadiusMm => d.segments[index].tendon_radius_mm,
            Group::PulleyRadiusMm => tendon(d, 0).actuator.pulley_radius_mm,
            Group::PulleyRadiusMmPerTendon => tendon(d, index).actuator.pulley_radius_mm,
            Group::BendingStiffness => backbone_of(d, index).map_or(0.0, |s| s.bending_nmm2),
            Group::FrictionCoefficient => tendon(d, 0).friction_coefficient,
            Group::HoleAngleOffsetRad | Group::ServoOffsetDeg | Group::BasePose => 0.0,
        })
        .collect()
}

/// The samples the fit sees: their rows, angles and tips; `sequential` when the model's tip
/// depends on the commands before it (friction), so that every commanded row is evaluated in
/// order, each from the one before, and `rows` only picks the errors.
struct Samples<'a> {
    rows: Vec<usize>,
    angles: &'a [f64],
    tips: &'a [Vector3<f64>],
    width: usize,
    sequential: bool,
}

/// Why the model has no tip for a sample (`row`, 0 = first data row), or no robot at all
/// (`row` None: the parameters make no valid robot).
#[derive(Clone, Copy, Debug)]
struct SampleFailure {
    row: Option<usize>,
    reason: &'static str,
    /// The model's own error for that row, when it names more (a servo out of its range).
    cause: Option<Error>,
}

impl Samples<'_> {
    /// Each sample's tip error (mm) under parameters `x` with `model`, or the first sample the
    /// model has no tip for, and why. Each sample's model state is kept in `warm` (the
    /// statics start from that sample's last answer); the samples run in parallel.
    fn errors<const N: usize, M: TipModel<N> + Sync>(
        &self,
        nominal: &RobotDescription,
        layout: &Layout,
        x: &[f64],
        model: &M,
        warm: &Warm<M::Warm>,
    ) -> Result<Vec<Vector3<f64>>, SampleFailure> {
        use rayon::prelude::*;
        let (robot, rotation, shift) =
            apply::<N>(nominal, layout, x).map_err(|_| SampleFailure {
                row: None,
                reason: "the parameters make no valid robot (a length, radius or stiffness out of its range)",
                cause: None,
            })?;
        let angles = |row: usize| &self.angles[row * self.width..(row + 1) * self.width];
        let failure = |row: usize, e: Error| SampleFailure {
            row: Some(row),
            reason: match e {
                Error::ModelFailed { reason, .. } => reason,
                Error::ServoOutOfRange { .. } => {
                    "its servo angles are outside the robot's servo ranges"
                }
                _ => "the model has no tip for its servo angles",
            },
            cause: matches!(e, Error::ServoOutOfRange { .. }).then_some(e),
        };
        let tip = |&row: &usize| {
            warm.with(row, |state| model.tip_mm(&robot, angles(row), state))
                .map_err(|e| failure(row, e))
        };
        // A model whose tip is a solve runs the samples in parallel; constant curvature's
        // microsecond is cheaper than a thread's wake-up. A model with a history runs every
        // commanded row in order, from rest, each from the state the one before left (the
        // rows this fit leaves out were commanded too).
        let tips: Vec<Vector3<f64>> = if self.sequential {
            let mut state = M::Warm::default();
            let mut at = vec![None; self.tips.len()];
            for row in (0..self.tips.len()).filter(|&r| angles(r).iter().all(|v| v.is_finite())) {
                at[row] = Some(
                    model
                        .tip_mm(&robot, angles(row), &mut state)
                        .map_err(|e| failure(row, e))?,
                );
            }
            self.rows
                .iter()
                .map(|&row| at[row].expect("a fitted row has finite angles"))
                .collect()
        } else if model.costly() {
            self.rows.par_iter().map(tip).collect::<Result<_, _>>()?
        } else {
            self.rows.iter().map(tip).collect::<Result<_, _>>()?
        };
        self.rows
            .iter()
            .zip(tips)
            .map(|(&row, tip)| {
                let e = rotation * tip + shift - self.tips[row];
                if e.iter().all(|v| v.is_finite()) {
                    Ok(e)
                } else {
                    Err(SampleFailure {
                        row: Some(row),
                        reason: "its model tip is not finite",
                        cause: None,
                    })
                }
            })
            .collect()
    }
}

/// Each sample's model state, the start of its next evaluation.
struct Warm<W>(Vec<std::sync::Mutex<W>>);

impl<W: Default> Warm<W> {
    fn new(rows: usize) -> Self {
        Self(
            (0..rows)
                .map(|_| std::sync::Mutex::new(W::default()))
                .collect(),
        )
    }
    /// `f` on row `row`'s state, in place (a model's state can be kilobytes: the load-aware
    /// one's cached linearization; copying it per sample took a constant-curvature fit of 500
    /// samples from 16 to 100 ms).
    fn with<R>(&self, row: usize, f: impl FnOnce(&mut W) -> R) -> R {
        let mut guard = self.0[row]
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        f(&mut guard)
    }
}

fn rms(errors: &[Vector3<f64>]) -> f64 {
    if errors.is_empty() {
        return 0.0;
    }
    (errors.iter().map(|e| e.norm_squared()).sum::<f64>() / errors.len() as f64).sqrt()
}

/// Relative step of the forward differences.
const FD_STEP: f64 = 1e-6;

/// Eigenvalues of the column-scaled normal matrix below this share of the largest mark a
/// direction of the parameters the data do not determine (a condition number of 1e6 in the
/// Jacobian).
const UNIDENTIFIABLE_SHARE: f64 = 1e-12;

/// A component of such a direction above this size names its parameter.
const UNIDENTIFIABLE_COMPONENT: f64 = 0.3;

/// Two parameters whose entry of the weak directions' projector is above this are tied in a
/// combination the data do not determine.
const TIED_SHARE: f64 = 0.05;

/// A direction this much along one parameter is that parameter alone.
const ALONE_COMPONENT: f64 = 0.95;

/// A column this small against the largest (scaled by the weights) has no effect on the data.
const NO_EFFECT_SHARE: f64 = 1e-9;

/// Median tip error of 3-D Gaussian noise of σ per axis, in σ (the Maxwell distribution's).
const MAXWELL_MEDIAN: f64 = 1.538;

/// Outliers lie beyond this many robust σ.
const OUTLIER_SIGMAS: f64 = 4.0;

/// The least measurement noise (mm per axis) assumed when deciding what the data determine:
/// exact synthetic data would otherwise make any parameter look determined (σ → 0).
const NOISE_FLOOR_MM: f64 = 0.01;

/// A parameter whose standard deviation (with at least the noise floor) is above this share
/// of its scale ([`Group::scale`]) is not determined by the data: it stays nominal.
const DETERMINED_SHARE: f64 = 0.1;

/// Levenberg–Marquardt: the first damping, its change after a step that lowers the cost
/// (divided) or one that does not (multiplied), its floor, the trial steps per iteration, and
/// the least relative gain of the cost that counts as progress.
const LM_FIRST_DAMPING: f64 = 1e-3;
const LM_DAMPING_DOWN: f64 = 3.0;
const LM_DAMPING_UP: f64 = 4.0;
const LM_LEAST_DAMPING: f64 = 1e-12;
const LM_TRIALS: usize = 12;
const LM_LEAST_GAIN: f64 = 1e-14;
/// The least gain of the cost, a share of it, a trial's step must be predicted to make.
const LM_LEAST_PREDICTED_GAIN: f64 = 1e-6;

/// Measured tips that spread this many times the model's look like another unit than mm.
const UNIT_RATIOS: [(f64, &str); 4] = [
    (1e-3, "metres"),
    (1e-1, "centimetres"),
    (1.0 / 25.4, "inches"),
    (1e3, "micrometres"),
];

impl Group {
    /// The size against which a parameter's standard deviation says whether the data
    /// determine it: the nominal value for sizes and stiffnesses, 1 rad for angles, 50° for
    /// servo offsets, 100 mm for the base pose's translation, 1 for the friction coefficient
    /// (guides have 0.05 to 0.5).
    fn scale(self, index: usize, nominal: f64) -> f64 {
        match self {
            Group::LengthMm
            | Group::TendonRadiusMm
            | Group::PulleyRadiusMm
            | Group::PulleyRadiusMmPerTendon
            | Group::BendingStiffness => nominal.abs(),
            Group::HoleAngleOffsetRad | Group::FrictionCoefficient => 1.0,
            Group::ServoOffsetDeg => 50.0,
            Group::BasePose if index < 3 => 1.0,
            Group::BasePose => 100.0,
        }
    }
}

/// How a calibration ended.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CalibrationStatus {
    /// The fit stopped improving, and its RMS error is within
    /// [`CalibrationOptions::max_rms_mm`].
    Converged,
    /// The iterations ran out first.
    MaxIterations,
    /// The progress callback stopped it.
    Interrupted,
    /// The fit settled, but its RMS error is above [`CalibrationOptions::max_rms_mm`]: the
    /// model cannot explain the data (tips in another unit, a wrong robot, model or frame); a
    /// warning says which is likely. Not an answer to write into a robot file.
    PoorFit,
}

impl CalibrationStatus {
    /// `"converged"`, `"max-iterations"`, `"interrupted"` or `"poor-fit"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::MaxIterations => "max-iterations",
            Self::Interrupted => "interrupted",
            Self::PoorFit => "poor-fit",
        }
    }
}

impl<const N: usize> Calibration<N> {
    /// True when the fit converged within [`CalibrationOptions::max_rms_mm`]: the only
    /// calibration to write into a robot file.
    pub fn converged(&self) -> bool {
        self.status == CalibrationStatus::Converged
    }
}

/// Fits `options.groups` of `robot` to samples of commanded servo angles (`servo_angles_deg`,
/// row-major, `n_tendons` per sample, deg) and measured tips (`tips_mm`, mm, the tracker's
/// frame). Rows with values that are not finite are skipped and counted. Too few distinct
/// samples for the parameters, a group asked for twice, or bad options are errors that say
/// what is needed. What the data cannot determine stays at its nominal value with an infinite
/// standard deviation, named in a warning; a fit the model cannot explain is
/// [`CalibrationStatus::PoorFit`], not converged.
///
/// # Examples
/// ```
/// use contikin::{calibrate, CalibrationOptions, Group, Robot};
/// // Data from a robot whose pulleys are 4 % larger than the nominal 25.5 mm.
/// let nominal = Robot::paper();
/// let mut d = contikin::RobotDescription::from(nominal.clone());
/// for s in d.segments.iter_mut() { for t in s.tendons.iter_mut() { t.actuator.pulley_radius_mm = 26.52; } }
/// let truth = Robot::<2>::try_from(d)?;
/// let mut angles = Vec::new();
/// let mut tips = Vec::new();
/// for k in 0..20 {
///     let row: Vec<f64> = (0..6).map(|i| 90.0 + 20.0 * ((k * 7 + i * 3) as f64).sin()).collect();
///     tips.push(truth.tip_position(&truth.config_from_servo_angles(&row)?.config));
///     angles.extend(row);
/// }
/// let options = CalibrationOptions { groups: vec![Group::PulleyRadiusMm], ..Default::default() };
/// let fit = calibrate(&nominal, &angles, &tips, &options)?;
/// assert!(fit.converged());
/// assert!((fit.parameters[0].value - 26.52).abs() < 1e-6);
/// assert!(fit.rms_mm < 1e-6 && fit.rms_mm_before > 1.0);
/// # Ok::<(), contikin::Error>(())
/// ```
pub fn calibrate<const N: usize, M: TipModel<N> + Sync>(
    robot: &Robot<N>,
    servo_angles_deg: &[f64],
    tips_mm: &[Vector3<f64>],
    options: &CalibrationOptions<M>,
) -> Result<Calibration<N>, Error> {
    calibrate_with_progress(robot, servo_angles_deg, tips_mm, options, |_, _| true)
}

/// The fitting problem: the parameter layout and nominal values, the samples split into
/// fitted and held out, the model.
struct Problem<'a, const N: usize, M: TipModel<N>> {
    nominal: RobotDescription,
    layout: Layout,
    x0: Vec<f64>,
    fitted: Samples<'a>,
    held_rows: Vec<usize>,
    finite: Vec<usize>,
    options: &'a CalibrationOptions<M>,
    warm: Warm<M::Warm>,
}

impl<'a, const N: usize, M: TipModel<N> + Sync> Problem<'a, N, M> {
    /// Checks the options and data, and lays the parameters out.
    fn new(
        robot: &Robot<N>,
        servo_angles_deg: &'a [f64],
        tips_mm: &'a [Vector3<f64>],
        options: &'a CalibrationOptions<M>,
    ) -> Result<Self, Error> {
        let width = robot.n_tendons();
        if servo_angles_deg.len() != tips_mm.len() * width {
            return Err(Error::WrongLength {
                what: "servo angles (n_tendons per measured tip)",
                expected: tips_mm.len() * width,
                found: servo_angles_deg.len(),
            });
        }
        Error::check_options(&[
            ("loss_scale_mm", options.loss_scale_mm, 1e-9, 1e9),
            ("holdout", options.holdout, 0.0, 0.9),
            ("max_rms_mm", options.max_rms_mm, 1e-9, 1e9),
        ])?;
        let mut groups = options.groups.clone();
        groups.sort_unstable();
        if groups.windows(2).any(|w| w[0] == w[1]) {
            return Err(Error::Calibration {
                reason: "a parameter group is asked for twice",
            });
        }
        if groups.contains(&Group::PulleyRadiusMm)
            && groups.contains(&Group::PulleyRadiusMmPerTendon)
        {
            return Err(Error::Calibration {
                reason: "fit \"pulley_radius_mm\" (one for all) or \"pulley_radius_mm/tendon\", not both",
            });
        }
        if groups.contains(&Group::BendingStiffness) && !options.model.uses_backbone() {
            return Err(Error::Calibration {
                reason: "\"bending_stiffness\" is a parameter of a model with a backbone (model \"statics\")",
            });
        }
        if groups.contains(&Group::FrictionCoefficient) && !options.model.uses_backbone() {
            return Err(Error::Calibration {
                reason: "\"friction_coefficient\" is a parameter of a model with tendon tensions (model \"statics\")",
            });
        }
        // The model's own error says what the robot lacks (the backbone's parameters).
        options.model.check(robot)?;
        let layout: Layout = options
            .groups
            .iter()
            .flat_map(|&g| (0..g.count(robot)).map(move |i| (g, i)))
            .collect();
        let nominal = RobotDescription::from(robot.clone());
        if groups.contains(&Group::BendingStiffness) {
            for k in 0..N {
                backbone_of(&nominal, k)?;
            }
        }
        // Rows with every value finite, split into fitted and held out (evenly spread).
        let finite: Vec<usize> = (0..tips_mm.len())
            .filter(|&r| {
                tips_mm[r].iter().all(|v| v.is_finite())
                    && servo_angles_deg[r * width..(r + 1) * width]
                        .iter()
                        .all(|v| v.is_finite())
            })
            .collect();
        let (mut fit_rows, mut held_rows) = (Vec::new(), Vec::new());
        for (k, &row) in finite.iter().enumerate() {
            let h = options.holdout;
            if ((k + 1) as f64 * h).floor() > (k as f64 * h).floor() {
                held_rows.push(row);
            } else {
                fit_rows.push(row);
            }
        }
        // Repeats of one sample add no information: count the distinct servo-angle sets.
        let mut distinct: Vec<&[f64]> = fit_rows
            .iter()
            .map(|&r| &servo_angles_deg[r * width..(r + 1) * width])
            .collect();
        distinct.sort_by(|a, b| {
            a.iter()
                .zip(b.iter())
                .map(|(x, y)| x.total_cmp(y))
                .find(|o| o.is_ne())
                .unwrap_or(core::cmp::Ordering::Equal)
        });
        distinct.dedup();
        let p = layout.len();
        let needed = p / 3 + 2;
        if distinct.len() < needed {
            return Err(Error::TooFewSamples {
                parameters: p,
                needed,
                found: distinct.len(),
            });
        }
        let x0 = nominal_values(&nominal, &layout);
        let sequential =
            groups.contains(&Group::FrictionCoefficient) || options.model.history_dependent(robot);
        Ok(Self {
            nominal,
            layout,
            x0,
            fitted: Samples {
                rows: fit_rows,
                angles: servo_angles_deg,
                tips: tips_mm,
                width,
                sequential,
            },
            held_rows,
            finite,
            options,
            warm: Warm::new(tips_mm.len()),
        })
    }

    /// The fitted samples' tip errors under `x`, or the error that says which sample the
    /// model has no tip for.
    fn errors(&self, x: &[f64]) -> Result<Vec<Vector3<f64>>, Error> {
        self.errors_of(&self.fitted, x)
    }

    fn errors_of(&self, samples: &Samples<'_>, x: &[f64]) -> Result<Vec<Vector3<f64>>, Error> {
        samples
            .errors(
                &self.nominal,
                &self.layout,
                x,
                &self.options.model,
                &self.warm,
            )
            .map_err(|f| match (f.row, f.cause) {
                (
                    Some(row),
                    Some(Error::ServoOutOfRange {
                        tendon,
                        angle_deg,
                        min_deg,
                        max_deg,
                    }),
                ) => Error::CalibrationServo {
                    row,
                    tendon,
                    angle_deg,
                    min_deg,
                    max_deg,
                },
                (Some(row), _) => Error::CalibrationSample {
                    row,
                    reason: f.reason,
                },
                (None, _) => Error::Calibration { reason: f.reason },
            })
    }

    /// The name of parameter `c`, e.g. `"servo_offset_deg[2]"`.
    fn name(&self, c: usize) -> String {
        FittedParameter {
            group: self.layout[c].0,
            index: self.layout[c].1,
            nominal: 0.0,
            value: 0.0,
            std: 0.0,
        }
        .name()
    }

    /// True when some servo reverses its direction of motion along the commanded rows, in
    /// their order (a pull, then a release, or the other way).
    fn any_reversal(&self) -> bool {
        let s = &self.fitted;
        let commanded: Vec<&[f64]> = s
            .angles
            .chunks_exact(s.width)
            .filter(|a| a.iter().all(|v| v.is_finite()))
            .collect();
        (0..s.width).any(|servo| {
            let mut last_direction = 0.0;
            commanded.windows(2).any(|w| {
                let change = w[1][servo] - w[0][servo];
                if change == 0.0 {
                    return false;
                }
                let reversed = last_direction * change < 0.0;
                last_direction = change;
                reversed
            })
        })
    }

    /// Parameters the samples cannot show at all, whatever the values: a servo's own pulley
    /// radius when its offset is fitted too and the servo never moves (only their product
    /// reaches the tendon). Each with its warning.
    fn unexcited(&self) -> Vec<(usize, String)> {
        let fits_offsets = self.options.groups.contains(&Group::ServoOffsetDeg);
        let s = &self.fitted;
        (0..self.layout.len())
            .filter_map(|c| {
                let (group, tendon) = self.layout[c];
                if group != Group::PulleyRadiusMmPerTendon || !fits_offsets {
                    return None;
                }
                let mut angles = s.rows.iter().map(|&r| s.angles[r * s.width + tendon]);
                let first = angles.next()?;
                angles.all(|a| a == first).then(|| {
                    (
                        c,
                        format!(
                            "{} cannot be told from servo_offset_deg[{tendon}]: servo {} stays at {first} deg in every sample (move it to fit both); left at its nominal value, not fitted",
                            self.name(c),
                            tendon + 1
                        ),
                    )
                })
            })
            .collect()
    }
}

/// The weights of the robust loss, 0 for the rows in `outlier`.
fn loss_weights<M>(
    options: &CalibrationOptions<M>,
    errors: &[Vector3<f64>],
    outlier: &[bool],
) -> Vec<f64> {
    errors
        .iter()
        .zip(outlier)
        .map(|(e, &out)| {
            if out {
                0.0
            } else {
                options.loss.weight(e.norm(), options.loss_scale_mm)
            }
        })
        .collect()
}

fn weighted_cost(errors: &[Vector3<f64>], w: &[f64]) -> f64 {
    errors
        .iter()
        .zip(w)
        .map(|(e, w)| w * e.norm_squared())
        .sum()
}

/// The Jacobian of the tip errors in the free parameters by forward differences (a held
/// parameter's column is zero). A perturbed solve that fails is tried the other way; failing
/// both ways is an error, never a column of zeros.
fn raw_jacobian<const N: usize, M: TipModel<N> + Sync>(
    problem: &Problem<'_, N, M>,
    x: &[f64],
    at: &[Vector3<f64>],
    held: &[bool],
) -> Result<DMatrix<f64>, Error> {
    use rayon::prelude::*;
    let m = at.len();
    let p = x.len();
    let column = |c: usize| {
        let h = FD_STEP * (1.0 + x[c].abs());
        for step in [h, -h] {
            let mut xc = x.to_vec();
            xc[c] += step;
            if let Ok(e) = problem.errors(&xc) {
                return Ok((c, e, step));
            }
        }
        let (group, index) = problem.layout[c];
        Err(Error::CalibrationDerivative {
            group: group.as_str(),
            index,
        })
    };
    let free: Vec<usize> = (0..p).filter(|&c| !held[c]).collect();
    // Samples in order (a model with a history) cannot be spread over threads: the columns
    // are instead.
    let columns: Vec<(usize, Vec<Vector3<f64>>, f64)> = if problem.fitted.sequential {
        free.par_iter()
            .map(|&c| column(c))
            .collect::<Result<_, _>>()?
    } else {
        free.iter().map(|&c| column(c)).collect::<Result<_, _>>()?
    };
    let mut j = DMatrix::zeros(3 * m, p);
    for (c, e, step) in columns {
        for (s, (a, b)) in e.iter().zip(at).enumerate() {
            for k in 0..3 {
                j[(3 * s + k, c)] = (a[k] - b[k]) / step;
            }
        }
    }
    Ok(j)
}

/// `j` (the raw Jacobian at the errors `at`) weighted by `w`, its columns scaled to unit
/// length (a zero column stays zero), the weighted residual, and the column norms.
fn weighted(mut j: DMatrix<f64>, at: &[Vector3<f64>], w: &[f64]) -> WeightedJacobian {
    let m = at.len();
    let p = j.ncols();
    let mut r = DVector::zeros(3 * m);
    for s in 0..m {
        let sw = w[s].sqrt();
        for k in 0..3 {
            r[3 * s + k] = at[s][k] * sw;
            for c in 0..p {
                j[(3 * s + k, c)] *= sw;
            }
        }
    }
    let norms: Vec<f64> = (0..p).map(|c| j.column(c).norm()).collect();
    for (c, n) in norms.iter().enumerate() {
        if *n > 0.0 {
            j.column_mut(c).scale_mut(1.0 / n);
        }
    }
    (j, r, norms)
}

/// The weighted, column-scaled Jacobian, the weighted residual and the column norms.
type WeightedJacobian = (DMatrix<f64>, DVector<f64>, Vec<f64>);

/// Where a Levenberg–Marquardt run ended: the parameters, the tip errors there, and why.
type LmOutcome = (Vec<f64>, Vec<Vector3<f64>>, LmStop);

/// How a Levenberg–Marquardt run ended.
#[derive(Clone, Copy, PartialEq)]
enum LmStop {
    Settled,
    OutOfIterations,
    Interrupted,
}

/// Levenberg–Marquardt on the free parameters from `x` (iteratively reweighted for the robust
/// loss), counting into `iterations` up to the options' budget. Steps are taken in the
/// column-scaled coordinates, so that a direction the data do not see does not move.
fn levenberg_marquardt<const N: usize, M: TipModel<N> + Sync>(
    problem: &Problem<'_, N, M>,
    mut x: Vec<f64>,
    held: &[bool],
    iterations: &mut u32,
    progress: &mut impl FnMut(u32, f64) -> bool,
) -> Result<LmOutcome, Error> {
    let options = problem.options;
    let p = x.len();
    let mut errors = problem.errors(&x)?;
    let none = vec![false; errors.len()];
    let mut lambda = LM_FIRST_DAMPING;
    loop {
        if *iterations >= options.max_iterations {
            return Ok((x, errors, LmStop::OutOfIterations));
        }
        if !progress(*iterations, rms(&errors)) {
            return Ok((x, errors, LmStop::Interrupted));
        }
        *iterations += 1;
        let w = loss_weights(options, &errors, &none);
        let current = weighted_cost(&errors, &w);
        let raw = raw_jacobian(problem, &x, &errors, held)?;
        let (js, r, norms) = weighted(raw, &errors, &w);
        let jtj = js.transpose() * &js;
        let g = js.transpose() * &r;
        let mut improved = false;
        for _ in 0..LM_TRIALS {
            let a = &jtj + DMatrix::identity(p, p) * lambda;
            let Some(z) = a.cholesky().map(|ch| ch.solve(&(-&g))) else {
                lambda *= 10.0;
                continue;
            };
            let trial: Vec<f64> = (0..p)
                .map(|c| {
                    if norms[c] > 0.0 && !held[c] {
                        x[c] + z[c] / norms[c]
                    } else {
                        x[c]
                    }
                })
                .collect();
            // A step whose predicted gain (the linear model's: ‖r + J·z‖² against ‖r‖²) is
            // below LM_LEAST_PREDICTED_GAIN of the cost is settled: it would move the
            // parameters by a small share of their deviations (ΔF/F = (Δx/σ)²/dof), and a
            // model solved to a tolerance (the statics) has a cost that is only smooth down to
            // about there, so its trials would grind on the noise.
            let predicted = -(2.0 * g.dot(&z) + z.dot(&(&jtj * &z)));
            if predicted <= LM_LEAST_PREDICTED_GAIN * current {
                break;
            }
            // A trial the model has no tip for is a step too far, like one that costs more.
            if let Ok(e) = problem.errors(&trial) {
                let c = weighted_cost(&e, &w);
                if c < current {
                    let relative = (current - c) / current.max(f64::MIN_POSITIVE);
                    x = trial;
                    errors = e;
                    lambda = (lambda / LM_DAMPING_DOWN).max(LM_LEAST_DAMPING);
                    improved = relative > LM_LEAST_GAIN;
                    break;
                }
            }
            lambda *= LM_DAMPING_UP;
        }
        if !improved {
            return Ok((x, errors, LmStop::Settled));
        }
    }
}

/// What the data determine at an answer.
struct Identifiability {
    /// Each parameter's standard deviation (inf for held ones), from the inliers.
    std: Vec<f64>,
    /// Parameters found not determined here, to hold at nominal and fit again without.
    newly_held: Vec<(usize, String)>,
    /// Directions (raw parameter coordinates) of combinations the data do not determine.
    combinations: Vec<Vec<f64>>,
    /// A warning per group of parameters that such combinations tie together.
    combination_warnings: Vec<String>,
}

/// The rows of `errors` beyond [`OUTLIER_SIGMAS`] robust standard deviations.
fn outlier_flags(errors: &[Vector3<f64>]) -> (Vec<bool>, f64) {
    let mut sizes: Vec<f64> = errors.iter().map(|e| e.norm()).collect();
    sizes.sort_by(f64::total_cmp);
    let sigma = sizes.get(sizes.len() / 2).copied().unwrap_or(0.0) / MAXWELL_MEDIAN;
    let flags = errors
        .iter()
        .map(|e| e.norm() > OUTLIER_SIGMAS * sigma && e.norm() > 1e-9)
        .collect();
    (flags, sigma)
}

/// The covariance of the free parameters at `x` from the inliers' residuals, and what the
/// data do not determine: a parameter with no effect, a direction of the normal matrix below
/// [`UNIDENTIFIABLE_SHARE`] that is one parameter alone, or a parameter whose deviation
/// (with at least [`NOISE_FLOOR_MM`] of noise) is above [`DETERMINED_SHARE`] of its scale, is
/// to be held; a weak direction of several is a combination.
fn identifiability<const N: usize, M: TipModel<N> + Sync>(
    problem: &Problem<'_, N, M>,
    x: &[f64],
    errors: &[Vector3<f64>],
    held: &[bool],
) -> Result<Identifiability, Error> {
    let p = x.len();
    let (outlier, _) = outlier_flags(errors);
    // Weights of mean 1 over the inliers: the variance is then in mm², comparable with the
    // noise floor, whatever the loss scale (the deviations do not depend on it).
    let mut w = loss_weights(problem.options, errors, &outlier);
    let mean = w.iter().sum::<f64>() / w.iter().filter(|v| **v > 0.0).count().max(1) as f64;
    if mean > 0.0 {
        w.iter_mut().for_each(|v| *v /= mean);
    }
    // A fresh Jacobian here, not the last iteration's: the statics' warm starts have moved
    // with its trial steps, and the decisions below were measured on fresh differences (the
    // last iteration's took the statics fit from 5 to 10 iterations through extra holds).
    let (js, _, norms) = weighted(raw_jacobian(problem, x, errors, held)?, errors, &w);
    let inliers = outlier.iter().filter(|o| !**o).count();
    let free = held.iter().filter(|h| !**h).count();
    let dof = (3 * inliers).saturating_sub(free).max(1);
    let variance = weighted_cost(errors, &w) / dof as f64;
    let decision_variance = variance.max(NOISE_FLOOR_MM * NOISE_FLOOR_MM);
    let largest = norms.iter().copied().fold(0.0, f64::max);
    let mut newly_held = Vec::new();
    let mut blind = held.to_vec();
    for c in (0..p).filter(|&c| !held[c]) {
        if norms[c] <= NO_EFFECT_SHARE * largest.max(f64::MIN_POSITIVE) {
            blind[c] = true;
            newly_held.push((
                c,
                format!(
                    "{} has no effect on these data: left at its nominal value, not fitted",
                    problem.name(c)
                ),
            ));
        }
    }
    let eigen = (js.transpose() * &js).symmetric_eigen();
    let top = eigen.eigenvalues.iter().copied().fold(0.0, f64::max);
    let mut std2 = vec![0.0; p];
    let mut combinations = Vec::new();
    let mut scaled: Vec<DVector<f64>> = Vec::new();
    for (k, &value) in eigen.eigenvalues.iter().enumerate() {
        let direction = eigen.eigenvectors.column(k);
        if value > UNIDENTIFIABLE_SHARE * top {
            for c in 0..p {
                std2[c] += direction[c] * direction[c] / value;
            }
            continue;
        }
        let involved: Vec<usize> = (0..p)
            .filter(|&c| !blind[c] && direction[c].abs() > UNIDENTIFIABLE_COMPONENT)
            .collect();
        match involved.as_slice() {
            [] => {}
            [one] if direction[*one].abs() > ALONE_COMPONENT => {
                blind[*one] = true;
                newly_held.push((
                    *one,
                    format!(
                        "{} is not determined by these data: left at its nominal value, not fitted",
                        problem.name(*one)
                    ),
                ));
            }
            _ => {
                // Back to the parameters' own units: the scaled direction over the norms.
                let raw: Vec<f64> = (0..p)
                    .map(|c| {
                        if blind[c] || norms[c] == 0.0 {
                            0.0
                        } else {
                            direction[c] / norms[c]
                        }
                    })
                    .collect();
                combinations.push(raw);
                scaled.push(direction.clone_owned());
            }
        }
    }
    // The weak directions span a space whose basis the eigensolver may mix (two segments'
    // common servo offsets come out as two blends of both): its projector does not. The
    // parameters it ties together fall into groups, one warning each.
    let projector = scaled
        .iter()
        .fold(DMatrix::zeros(p, p), |a, d| a + d * d.transpose());
    let involved: Vec<usize> = (0..p)
        .filter(|&c| projector[(c, c)] > UNIDENTIFIABLE_COMPONENT * UNIDENTIFIABLE_COMPONENT)
        .collect();
    let mut group: Vec<usize> = (0..p).collect();
    let root = |g: &[usize], mut c: usize| {
        while g[c] != c {
            c = g[c];
        }
        c
    };
    for &a in &involved {
        for &b in &involved {
            if a < b && projector[(a, b)].abs() > TIED_SHARE {
                let (ra, rb) = (root(&group, a), root(&group, b));
                group[rb] = ra;
            }
        }
    }
    let mut combination_warnings = Vec::new();
    let mut roots: Vec<usize> = involved.iter().map(|&c| root(&group, c)).collect();
    roots.dedup();
    roots.sort_unstable();
    roots.dedup();
    for r in roots {
        let members: Vec<usize> = involved
            .iter()
            .copied()
            .filter(|&c| root(&group, c) == r)
            .collect();
        let count = members
            .iter()
            .map(|&c| projector[(c, c)])
            .sum::<f64>()
            .round()
            .max(1.0);
        combination_warnings.push(format!(
            "{} move the tips alike in {}, which these data do not determine: {} at {} nominal value (the deviations are those of the rest)",
            members.iter().map(|&c| problem.name(c)).collect::<Vec<_>>().join(", "),
            if count == 1.0 { "one combination".to_string() } else { format!("{count} combinations") },
            if count == 1.0 { "that combination stays" } else { "those combinations stay" },
            if count == 1.0 { "its" } else { "their" },
        ));
    }
    let mut std = vec![f64::INFINITY; p];
    let seen: Vec<usize> = (0..p).filter(|&c| !blind[c]).collect();
    for c in seen {
        std[c] = (variance * std2[c]).sqrt() / norms[c];
        let at_floor = (decision_variance * std2[c]).sqrt() / norms[c];
        let (group, index) = problem.layout[c];
        let scale = group.scale(index, problem.x0[c]);
        if at_floor.is_nan() || at_floor > DETERMINED_SHARE * scale {
            blind[c] = true;
            newly_held.push((
                c,
                format!(
                    "{} is not determined by these data (its deviation would be {}, more than {} % of {}): left at its nominal value, not fitted",
                    problem.name(c),
                    crate::text::G(at_floor),
                    DETERMINED_SHARE * 100.0,
                    crate::text::G(scale)
                ),
            ));
        }
    }
    Ok(Identifiability {
        std,
        newly_held,
        combinations,
        combination_warnings,
    })
}

/// Why the fit cannot explain the data: the measured tips' spread against the model's (a
/// unit), or else the model.
fn poor_fit_warning(
    rms_mm: f64,
    max_rms_mm: f64,
    measured: &[Vector3<f64>],
    model: &[Vector3<f64>],
) -> String {
    let spread = |p: &[Vector3<f64>]| {
        let mean = p.iter().fold(Vector3::zeros(), |a, b| a + b) / p.len().max(1) as f64;
        rms(&p.iter().map(|q| q - mean).collect::<Vec<_>>())
    };
    let ratio = spread(measured) / spread(model);
    let cause = UNIT_RATIOS
        .iter()
        .find(|(r, _)| (ratio / r).ln().abs() < 1.5f64.ln())
        .map_or_else(
            || "the model cannot explain the data: a wrong robot file, model or tracker frame (fit base_pose?), or the wrong groups".to_string(),
            |(_, unit)| {
                format!(
                    "the measured tips spread {}x as far as the model's: are they in {unit}, not mm?",
                    crate::text::G(ratio)
                )
            },
        );
    format!(
        "the fit's RMS tip error is {} mm, above max_rms_mm = {} mm: {cause}; not converged, not a calibration to use",
        crate::text::G(rms_mm),
        crate::text::G(max_rms_mm)
    )
}

/// [`calibrate`], calling `progress(iteration, rms_mm)` before each Levenberg–Marquardt
/// iteration with the RMS tip error so far (mm, every fitted sample); returning false stops
/// the fit there (the answer so far is returned, [`CalibrationStatus::Interrupted`]).
///
/// The fit runs again without a parameter found not determined (held at its nominal value),
/// until every free one is; the iterations of every run count against
/// [`CalibrationOptions::max_iterations`].
pub fn calibrate_with_progress<const N: usize, M: TipModel<N> + Sync>(
    robot: &Robot<N>,
    servo_angles_deg: &[f64],
    tips_mm: &[Vector3<f64>],
    options: &CalibrationOptions<M>,
    mut progress: impl FnMut(u32, f64) -> bool,
) -> Result<Calibration<N>, Error> {
    let problem = Problem::new(robot, servo_angles_deg, tips_mm, options)?;
    let p = problem.layout.len();
    let x0 = problem.x0.clone();
    let start = problem.errors(&x0)?;
    let rms_mm_before = rms(&start);
    let mut held = vec![false; p];
    let mut warnings = Vec::new();
    for (c, warning) in problem.unexcited() {
        held[c] = true;
        warnings.push(warning);
    }
    if options.groups.contains(&Group::FrictionCoefficient) && !problem.any_reversal() {
        warnings.push(
            "friction_coefficient: no servo reverses its direction in these samples, so they show no hysteresis and the friction is told from a loss of bend alone (which the stiffness and pulley radius also explain); move the servos back and forth, in the order the samples were taken".to_string(),
        );
    }
    let mut iterations = 0;
    let mut x = x0.clone();
    let (errors, stop, analysis) = loop {
        let (fitted, errors, stop) =
            levenberg_marquardt(&problem, x, &held, &mut iterations, &mut progress)?;
        x = fitted;
        let analysis = identifiability(&problem, &x, &errors, &held)?;
        if analysis.newly_held.is_empty() || stop == LmStop::Interrupted {
            break (errors, stop, analysis);
        }
        for (c, warning) in &analysis.newly_held {
            held[*c] = true;
            x[*c] = x0[*c];
            warnings.push(warning.clone());
        }
    };
    let _ = errors;
    // A combination the data do not determine stays where it started: the change from the
    // nominal values less its part in the span of those directions (least squares, all at
    // once: the directions need not be orthogonal in the parameters' own units).
    if !analysis.combinations.is_empty() {
        let k = analysis.combinations.len();
        let u = DMatrix::from_fn(p, k, |c, j| analysis.combinations[j][c]);
        let change = DVector::from_fn(p, |c, _| x[c] - x0[c]);
        if let Some(coefficients) = (u.transpose() * &u)
            .cholesky()
            .map(|ch| ch.solve(&(u.transpose() * &change)))
        {
            let along = &u * coefficients;
            for c in 0..p {
                x[c] -= along[c];
            }
        }
        warnings.extend(analysis.combination_warnings.iter().cloned());
    }
    let std: Vec<f64> = (0..p)
        .map(|c| {
            if held[c] {
                f64::INFINITY
            } else {
                analysis.std[c]
            }
        })
        .collect();
    let (calibrated, rotation, shift) = apply::<N>(&problem.nominal, &problem.layout, &x)?;
    // Every finite row's error with the answer, the held-out RMS, and the outliers.
    let all = Samples {
        rows: problem.finite.clone(),
        angles: servo_angles_deg,
        tips: tips_mm,
        width: robot.n_tendons(),
        sequential: problem.fitted.sequential,
    };
    let final_errors = problem.errors_of(&all, &x)?;
    let mut residuals_mm = vec![None; tips_mm.len()];
    for (&row, e) in problem.finite.iter().zip(&final_errors) {
        residuals_mm[row] = Some(*e);
    }
    let mut residuals_mm_before = vec![None; tips_mm.len()];
    if let Ok(before) = problem.errors_of(&all, &x0) {
        for (&row, e) in problem.finite.iter().zip(&before) {
            residuals_mm_before[row] = Some(*e);
        }
    }
    let fit_errors: Vec<Vector3<f64>> = problem
        .fitted
        .rows
        .iter()
        .filter_map(|&r| residuals_mm[r])
        .collect();
    let (_, sigma) = outlier_flags(&fit_errors);
    let outlier = |e: &Vector3<f64>| e.norm() > OUTLIER_SIGMAS * sigma && e.norm() > 1e-9;
    let outliers: Vec<usize> = problem
        .finite
        .iter()
        .copied()
        .filter(|&r| residuals_mm[r].is_some_and(|e| outlier(&e)))
        .collect();
    // The RMS errors of the samples that are not outliers.
    let inliers = |rows: &[usize]| -> Vec<Vector3<f64>> {
        rows.iter()
            .filter_map(|&r| residuals_mm[r])
            .filter(|e| !outlier(e))
            .collect()
    };
    let fit_inliers = inliers(&problem.fitted.rows);
    let held_inliers = inliers(&problem.held_rows);
    let rms_mm = rms(&fit_inliers);
    let status = match stop {
        LmStop::Interrupted => CalibrationStatus::Interrupted,
        LmStop::OutOfIterations => CalibrationStatus::MaxIterations,
        LmStop::Settled if rms_mm.is_nan() || rms_mm > options.max_rms_mm => {
            let rows = &problem.fitted.rows;
            let measured: Vec<Vector3<f64>> = rows.iter().map(|&r| tips_mm[r]).collect();
            let model: Vec<Vector3<f64>> = rows
                .iter()
                .filter_map(|&r| residuals_mm_before[r].map(|e| e + tips_mm[r]))
                .collect();
            warnings.push(poor_fit_warning(
                rms_mm,
                options.max_rms_mm,
                &measured,
                &model,
            ));
            CalibrationStatus::PoorFit
        }
        LmStop::Settled => CalibrationStatus::Converged,
    };
    if status == CalibrationStatus::MaxIterations {
        warnings.push(format!(
            "the fit used its {} iterations without settling: not converged",
            options.max_iterations
        ));
    }
    let mut base_pose = Matrix4::identity();
    base_pose
        .fixed_view_mut::<3, 3>(0, 0)
        .copy_from(rotation.matrix());
    base_pose.fixed_view_mut::<3, 1>(0, 3).copy_from(&shift);
    let parameters = problem
        .layout
        .iter()
        .enumerate()
        .map(|(c, &(group, index))| FittedParameter {
            group,
            index,
            nominal: x0[c],
            value: x[c],
            std: std[c],
        })
        .collect();
    Ok(Calibration {
        robot: calibrated,
        base_pose,
        parameters,
        rms_mm_before,
        rms_mm,
        holdout_rms_mm: (!problem.held_rows.is_empty()).then(|| rms(&held_inliers)),
        residuals_mm,
        residuals_mm_before,
        outliers,
        held_out: problem.held_rows.clone(),
        warnings,
        skipped: tips_mm.len() - problem.finite.len(),
        iterations,
        status,
    })
}
