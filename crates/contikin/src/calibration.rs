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

use crate::{
    BackboneDescription, Error, Loads, Robot, RobotDescription, Rod, StaticsOptions, StaticsResult,
    Stiffness,
};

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
}

impl Group {
    /// Every group's name, in the order [`Group::ALL`] lists them.
    pub const NAMES: [&'static str; 8] = [
        "length_mm",
        "tendon_radius_mm",
        "hole_angle_offset_rad",
        "pulley_radius_mm",
        "pulley_radius_mm/tendon",
        "servo_offset_deg",
        "base_pose",
        "bending_stiffness",
    ];

    /// Every group.
    pub const ALL: [Group; 8] = [
        Group::LengthMm,
        Group::TendonRadiusMm,
        Group::HoleAngleOffsetRad,
        Group::PulleyRadiusMm,
        Group::PulleyRadiusMmPerTendon,
        Group::ServoOffsetDeg,
        Group::BasePose,
        Group::BendingStiffness,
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
            Group::PulleyRadiusMm => 1,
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

/// The model whose tips are fitted to the measured ones.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Model {
    /// Constant curvature: the servo angles' tendon shortenings fitted to a configuration.
    ConstantCurvature,
    /// The load-aware statics (the Cosserat rod with tendons) under these loads, the tendons
    /// held at the servo angles' shortenings (displacement control); needs the robot's
    /// backbone.
    Statics(Loads),
}

/// Settings of [`calibrate`].
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationOptions {
    /// The groups to fit (each once).
    pub groups: Vec<Group>,
    /// The model. Default constant curvature.
    pub model: Model,
    /// How errors count. Default soft-L1.
    pub loss: Loss,
    /// The error (mm) beyond which the robust losses stop counting it squared. Default 1.
    pub loss_scale_mm: f64,
    /// The share of the samples held out of the fit and evaluated on its answer, spread
    /// evenly through the data (0 to 0.9). Default 0.
    pub holdout: f64,
    /// Levenberg–Marquardt iterations at most. Default 100.
    pub max_iterations: u32,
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
    /// Levenberg–Marquardt iterations.
    pub iterations: u32,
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
            Group::HoleAngleOffsetRad | Group::ServoOffsetDeg | Group::BasePose => 0.0,
        })
        .collect()
}

/// The samples the fit sees: their rows, angles and tips.
struct Samples<'a> {
    rows: Vec<usize>,
    angles: &'a [f64],
    tips: &'a [Vector3<f64>],
    width: usize,
}

impl Samples<'_> {
    /// Each sample's tip error (mm) under parameters `x` with `model`; `None` when the
    /// parameters make no valid robot, a sample's angles are refused by it, or (statics) a
    /// solve does not converge. The statics start from each sample's last answer in `warm`.
    fn errors<const N: usize>(
        &self,
        nominal: &RobotDescription,
        layout: &Layout,
        x: &[f64],
        model: &Model,
        warm: &Warm,
    ) -> Option<Vec<Vector3<f64>>> {
        let (robot, rotation, shift) = apply::<N>(nominal, layout, x).ok()?;
        let angles = |row: usize| &self.angles[row * self.width..(row + 1) * self.width];
        let tips: Vec<Vector3<f64>> = match model {
            Model::ConstantCurvature => self
                .rows
                .iter()
                .map(|&row| {
                    let fit = robot.config_from_servo_angles(angles(row)).ok()?;
                    Some(robot.tip_position(&fit.config))
                })
                .collect::<Option<_>>()?,
            Model::Statics(loads) => {
                use rayon::prelude::*;
                let rod = Rod::from_robot(&robot).ok()?;
                let options = StaticsOptions::default();
                self.rows
                    .par_iter()
                    .map(|&row| {
                        let d = robot
                            .tendon_displacements_from_servo_angles(angles(row))
                            .ok()?;
                        let start = warm.get(row);
                        let r = rod
                            .solve_displacements(&d, loads, start.as_ref(), &options)
                            .ok()?;
                        if !r.converged() {
                            return None;
                        }
                        let tip = r.tip_mm;
                        warm.set(row, r);
                        Some(tip)
                    })
                    .collect::<Option<_>>()?
            }
        };
        self.rows
            .iter()
            .zip(tips)
            .map(|(&row, tip)| {
                let e = rotation * tip + shift - self.tips[row];
                e.iter().all(|v| v.is_finite()).then_some(e)
            })
            .collect()
    }
}

/// Each sample's last statics answer, the start of its next solve (the load-aware model).
struct Warm(Vec<std::sync::Mutex<Option<StaticsResult>>>);

impl Warm {
    fn new(rows: usize) -> Self {
        Self((0..rows).map(|_| std::sync::Mutex::new(None)).collect())
    }
    fn get(&self, row: usize) -> Option<StaticsResult> {
        self.0[row].lock().ok().and_then(|s| s.clone())
    }
    fn set(&self, row: usize, r: StaticsResult) {
        if let Ok(mut s) = self.0[row].lock() {
            *s = Some(r);
        }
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

/// A direction this much along one parameter is that parameter alone.
const ALONE_COMPONENT: f64 = 0.95;

/// Median tip error of 3-D Gaussian noise of σ per axis, in σ (the Maxwell distribution's).
const MAXWELL_MEDIAN: f64 = 1.538;

/// Outliers lie beyond this many robust σ.
const OUTLIER_SIGMAS: f64 = 4.0;

/// Fits `options.groups` of `robot` to samples of commanded servo angles (`servo_angles_deg`,
/// row-major, `n_tendons` per sample, deg) and measured tips (`tips_mm`, mm, the tracker's
/// frame). Rows with values that are not finite are skipped and counted. Too few samples for
/// the parameters, a group asked for twice, or bad options are errors that say what is needed.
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
/// assert!((fit.parameters[0].value - 26.52).abs() < 1e-6);
/// assert!(fit.rms_mm < 1e-6 && fit.rms_mm_before > 1.0);
/// # Ok::<(), contikin::Error>(())
/// ```
pub fn calibrate<const N: usize>(
    robot: &Robot<N>,
    servo_angles_deg: &[f64],
    tips_mm: &[Vector3<f64>],
    options: &CalibrationOptions,
) -> Result<Calibration<N>, Error> {
    calibrate_with_progress(robot, servo_angles_deg, tips_mm, options, |_, _| true)
}

/// [`calibrate`], calling `progress(iteration, rms_mm)` before each Levenberg–Marquardt
/// iteration with the RMS tip error so far (mm, every fitted sample); returning false stops
/// the fit there (the answer so far is returned, as after the last iteration).
pub fn calibrate_with_progress<const N: usize>(
    robot: &Robot<N>,
    servo_angles_deg: &[f64],
    tips_mm: &[Vector3<f64>],
    options: &CalibrationOptions,
    mut progress: impl FnMut(u32, f64) -> bool,
) -> Result<Calibration<N>, Error> {
    let width = robot.n_tendons();
    if servo_angles_deg.len() != tips_mm.len() * width {
        return Err(Error::WrongLength {
            what: "servo angles (n_tendons per measured tip)",
            expected: tips_mm.len() * width,
            found: servo_angles_deg.len(),
        });
    }
    if !(options.loss_scale_mm.is_finite() && options.loss_scale_mm > 0.0) {
        return Err(Error::PathInput {
            what: "calibration options",
            reason: "loss_scale_mm must be finite and > 0 (mm)",
            value: options.loss_scale_mm,
        });
    }
    if !(0.0..=0.9).contains(&options.holdout) {
        return Err(Error::PathInput {
            what: "calibration options",
            reason: "holdout is a share of the samples, 0 to 0.9",
            value: options.holdout,
        });
    }
    let mut groups = options.groups.clone();
    groups.sort_unstable();
    if groups.windows(2).any(|w| w[0] == w[1]) {
        return Err(Error::Calibration {
            reason: "a parameter group is asked for twice",
        });
    }
    if groups.contains(&Group::PulleyRadiusMm) && groups.contains(&Group::PulleyRadiusMmPerTendon) {
        return Err(Error::Calibration {
            reason: "fit \"pulley_radius_mm\" (one for all) or \"pulley_radius_mm/tendon\", not both",
        });
    }
    if groups.contains(&Group::BendingStiffness) && options.model == Model::ConstantCurvature {
        return Err(Error::Calibration {
            reason: "\"bending_stiffness\" is a parameter of the load-aware model (model \"statics\")",
        });
    }
    if let Model::Statics(_) = options.model {
        // The backbone's own error says which parameters are missing.
        Rod::from_robot(robot)?;
    }
    let warm = Warm::new(tips_mm.len());
    let layout: Layout = options
        .groups
        .iter()
        .flat_map(|&g| (0..g.count(robot)).map(move |i| (g, i)))
        .collect();
    let p = layout.len();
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
    let skipped = tips_mm.len() - finite.len();
    let (mut fit_rows, mut held_rows) = (Vec::new(), Vec::new());
    for (k, &row) in finite.iter().enumerate() {
        let h = options.holdout;
        if ((k + 1) as f64 * h).floor() > (k as f64 * h).floor() {
            held_rows.push(row);
        } else {
            fit_rows.push(row);
        }
    }
    let needed = p / 3 + 2;
    if fit_rows.len() < needed {
        return Err(Error::TooFewSamples {
            parameters: p,
            needed,
            found: fit_rows.len(),
        });
    }
    let fitted = Samples {
        rows: fit_rows,
        angles: servo_angles_deg,
        tips: tips_mm,
        width,
    };
    let x0 = nominal_values(&nominal, &layout);
    let start = fitted
        .errors::<N>(&nominal, &layout, &x0, &options.model, &warm)
        .ok_or(Error::Calibration {
            reason: "the nominal robot refuses some of the servo angles (outside their range?), or, with the statics, has no backbone or a solve failed",
        })?;
    let rms_mm_before = rms(&start);
    let m = fitted.rows.len();
    let scale = options.loss_scale_mm;
    let weights = |errors: &[Vector3<f64>]| -> Vec<f64> {
        errors
            .iter()
            .map(|e| options.loss.weight(e.norm(), scale))
            .collect()
    };
    let cost = |errors: &[Vector3<f64>], w: &[f64]| -> f64 {
        errors
            .iter()
            .zip(w)
            .map(|(e, w)| w * e.norm_squared())
            .sum()
    };
    let jacobian = |x: &[f64], at: &[Vector3<f64>]| -> DMatrix<f64> {
        let mut j = DMatrix::zeros(3 * m, p);
        for c in 0..p {
            let mut xc = x.to_vec();
            let h = FD_STEP * (1.0 + x[c].abs());
            xc[c] += h;
            if let Some(e) = fitted.errors::<N>(&nominal, &layout, &xc, &options.model, &warm) {
                for (s, (a, b)) in e.iter().zip(at).enumerate() {
                    for k in 0..3 {
                        j[(3 * s + k, c)] = (a[k] - b[k]) / h;
                    }
                }
            }
        }
        j
    };
    // The weighted Jacobian with its columns scaled to unit length (a zero column stays zero):
    // Levenberg–Marquardt steps in these coordinates never move a direction the data do not
    // see, so such a combination stays at its nominal value.
    let weighted = |x: &[f64], errors: &[Vector3<f64>], w: &[f64]| {
        let mut j = jacobian(x, errors);
        let mut r = DVector::zeros(3 * m);
        for s in 0..m {
            let sw = w[s].sqrt();
            for k in 0..3 {
                r[3 * s + k] = errors[s][k] * sw;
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
    };
    let mut x = x0.clone();
    let mut errors = start;
    let mut lambda = 1e-3;
    let mut iterations = 0;
    while iterations < options.max_iterations {
        if !progress(iterations, rms(&errors)) {
            break;
        }
        iterations += 1;
        let w = weights(&errors);
        let current = cost(&errors, &w);
        let (js, r, norms) = weighted(&x, &errors, &w);
        let jtj = js.transpose() * &js;
        let g = js.transpose() * &r;
        let mut improved = false;
        for _ in 0..12 {
            let a = &jtj + DMatrix::identity(p, p) * lambda;
            let Some(z) = a.cholesky().map(|ch| ch.solve(&(-&g))) else {
                lambda *= 10.0;
                continue;
            };
            let step: Vec<f64> = (0..p)
                .map(|c| if norms[c] > 0.0 { z[c] / norms[c] } else { 0.0 })
                .collect();
            let trial: Vec<f64> = x.iter().zip(&step).map(|(a, b)| a + b).collect();
            if let Some(e) = fitted.errors::<N>(&nominal, &layout, &trial, &options.model, &warm) {
                let c = cost(&e, &w);
                if c < current {
                    let relative = (current - c) / current.max(f64::MIN_POSITIVE);
                    x = trial;
                    errors = e;
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = relative > 1e-14;
                    break;
                }
            }
            lambda *= 4.0;
        }
        if !improved {
            break;
        }
    }
    // Statistics at the answer: the residual variance, the directions the data do not
    // determine, and the covariance σ²·(JᵀWJ)⁺ of the rest (in the scaled coordinates).
    let w = weights(&errors);
    let (js, _, norms) = weighted(&x, &errors, &w);
    let dof = (3 * m).saturating_sub(p).max(1);
    let variance = cost(&errors, &w) / dof as f64;
    let largest = norms.iter().copied().fold(0.0, f64::max);
    let mut warnings = Vec::new();
    let name = |c: usize| {
        FittedParameter {
            group: layout[c].0,
            index: layout[c].1,
            nominal: 0.0,
            value: 0.0,
            std: 0.0,
        }
        .name()
    };
    let mut blind = vec![false; p];
    for c in 0..p {
        if norms[c] <= 1e-9 * largest.max(f64::MIN_POSITIVE) {
            blind[c] = true;
            warnings.push(format!(
                "{} has no effect on these data: left at its nominal value, not fitted",
                name(c)
            ));
        }
    }
    let eigen = (js.transpose() * &js).symmetric_eigen();
    let top = eigen.eigenvalues.iter().copied().fold(0.0, f64::max);
    let mut std2 = vec![0.0; p];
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
                warnings.push(format!(
                    "{} is not determined by these data: its value is not confident",
                    name(*one)
                ));
            }
            many => warnings.push(format!(
                "{} move the tips alike in one combination, which these data do not determine \
                 (it stays at its nominal value; the deviations are those of the rest)",
                many.iter().map(|&c| name(c)).collect::<Vec<_>>().join(", ")
            )),
        }
    }
    let std: Vec<f64> = (0..p)
        .map(|c| {
            if blind[c] {
                f64::INFINITY
            } else {
                (variance * std2[c]).sqrt() / norms[c]
            }
        })
        .collect();
    let (calibrated, rotation, shift) = apply::<N>(&nominal, &layout, &x)?;
    // Every finite row's error with the answer, the held-out RMS, and the outliers.
    let all = Samples {
        rows: finite.clone(),
        angles: servo_angles_deg,
        tips: tips_mm,
        width,
    };
    let final_errors = all
        .errors::<N>(&nominal, &layout, &x, &options.model, &warm)
        .ok_or(Error::Calibration {
            reason: "the calibrated robot refuses some of the servo angles",
        })?;
    let mut residuals_mm = vec![None; tips_mm.len()];
    for (&row, e) in finite.iter().zip(&final_errors) {
        residuals_mm[row] = Some(*e);
    }
    let mut residuals_mm_before = vec![None; tips_mm.len()];
    if let Some(before) = all.errors::<N>(&nominal, &layout, &x0, &options.model, &warm) {
        for (&row, e) in finite.iter().zip(&before) {
            residuals_mm_before[row] = Some(*e);
        }
    }
    let fit_errors: Vec<Vector3<f64>> = fitted
        .rows
        .iter()
        .filter_map(|&r| residuals_mm[r])
        .collect();
    let mut sizes: Vec<f64> = fit_errors.iter().map(|e| e.norm()).collect();
    sizes.sort_by(f64::total_cmp);
    let sigma = sizes[sizes.len() / 2] / MAXWELL_MEDIAN;
    let outlier = |e: &Vector3<f64>| e.norm() > OUTLIER_SIGMAS * sigma && e.norm() > 1e-9;
    let outliers: Vec<usize> = finite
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
    let fit_inliers = inliers(&fitted.rows);
    let held_inliers = inliers(&held_rows);
    let mut base_pose = Matrix4::identity();
    base_pose
        .fixed_view_mut::<3, 3>(0, 0)
        .copy_from(rotation.matrix());
    base_pose.fixed_view_mut::<3, 1>(0, 3).copy_from(&shift);
    let parameters = layout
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
        rms_mm: rms(&fit_inliers),
        holdout_rms_mm: (!held_rows.is_empty()).then(|| rms(&held_inliers)),
        residuals_mm,
        residuals_mm_before,
        outliers,
        held_out: held_rows,
        warnings,
        skipped,
        iterations,
    })
}
