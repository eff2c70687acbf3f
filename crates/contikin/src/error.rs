//! The crate's one error type.

use crate::text::{G, Outside};

/// Everything that can go wrong in contikin, with the offending value and the allowed range.
///
/// A failed inverse-kinematics solve is not an error: it is an [`IkResult`](crate::IkResult)
/// whose [`IkStatus`](crate::IkStatus) says what happened.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum Error {
    /// A robot parameter (a length in mm, a servo speed in deg/s) outside
    /// [[`MIN_PARAMETER`](crate::MIN_PARAMETER), [`MAX_COORDINATE_MM`](crate::MAX_COORDINATE_MM)].
    #[error("{}: {field} must be finite, within [{}, {}], got {}", Segment(*.segment), G(crate::MIN_PARAMETER), G(crate::MAX_COORDINATE_MM), G(*.value))]
    NotPositive {
        /// Index of the segment (0 = base).
        segment: usize,
        /// Name of the field, e.g. `"length_mm"`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A backbone description that gives no stiffness, or an incomplete or mixed one.
    #[error("{}: {reason}", BackboneOf(*.segment))]
    Backbone {
        /// Index of the segment (0 = base; [`ROBOT_WIDE`] for the robot-wide backbone).
        segment: usize,
        /// What is missing or wrong.
        reason: &'static str,
    },
    /// A robot file's segment that mixes the `hole_angles_rad` shorthand with `tendons`, or
    /// lacks its actuator; or a robot-wide `[actuator]` no segment uses (`segment` None).
    #[error("{}{reason}", InFile(*.segment))]
    RobotFile {
        /// Index of the segment (0 = base), None for the file as a whole.
        segment: Option<usize>,
        /// What is wrong.
        reason: &'static str,
    },
    /// A robot parameter outside its range (a mass below 0, a point mass beyond its segment,
    /// a stiffness of 0).
    #[error("{}: {field} must be {}, got {}", Segment(*.segment), Range(*.min, *.max), Outside(*.value, *.min, *.max))]
    OutOfRange {
        /// Index of the segment (0 = base; [`ROBOT_WIDE`] for the robot-wide backbone).
        segment: usize,
        /// Name of the field, e.g. `"mass_g"`.
        field: &'static str,
        /// The value given.
        value: f64,
        /// Smallest allowed (`f64::MIN_POSITIVE`: above 0).
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// A robot parameter that must be finite is NaN or infinite.
    #[error("{}: {field} must be finite, got {}", Segment(*.segment), G(*.value))]
    NotFinite {
        /// Index of the segment (0 = base).
        segment: usize,
        /// Name of the field, e.g. `"hole_angle_rad"`.
        field: &'static str,
        /// The value given.
        value: f64,
    },
    /// A segment has fewer than 3 tendons (it could not bend in every direction) or more than
    /// [`MAX_TENDONS_PER_SEGMENT`](crate::MAX_TENDONS_PER_SEGMENT).
    #[error("{}: {count} tendons given, allowed 3..={max}", Segment(*.segment))]
    TendonCount {
        /// Index of the segment (0 = base).
        segment: usize,
        /// Number of tendons given.
        count: usize,
        /// Largest number allowed.
        max: usize,
    },
    /// Two tendon holes of one segment are at the same angle, or all holes lie within a half
    /// circle, so the tendons cannot determine every bending direction.
    #[error("{}: tendon hole angles do not span every bending direction", Segment(*.segment))]
    DegenerateHoles {
        /// Index of the segment (0 = base).
        segment: usize,
    },
    /// The bend limit θmax is outside (0, π] rad.
    #[error("{}: bend_limit_rad must be in (0, pi], got {}", Segment(*.segment), G(*.theta_max))]
    BendLimit {
        /// Index of the segment (0 = base).
        segment: usize,
        /// The value given (rad).
        theta_max: f64,
    },
    /// A servo range is empty, or does not contain the neutral angle.
    #[error(
        "segment {segment} tendon {tendon}: servo range [{}, {}] deg must be finite, non-empty and contain neutral {} deg", G(*.min_deg), G(*.max_deg), G(*.neutral_deg)
    )]
    ServoRange {
        /// Index of the segment (0 = base).
        segment: usize,
        /// Index of the tendon within the segment.
        tendon: usize,
        /// Lower end of the range (deg).
        min_deg: f64,
        /// Upper end of the range (deg).
        max_deg: f64,
        /// Neutral angle (deg).
        neutral_deg: f64,
    },
    /// A configuration bends a segment past its bend limit, or has a negative or non-finite θ.
    #[error("{}: theta {} rad is outside [0, {}] rad", Segment(*.segment), G(*.theta), G(*.max))]
    OutOfLimits {
        /// Index of the segment (0 = base).
        segment: usize,
        /// The bend angle θ (rad).
        theta: f64,
        /// The bend limit θmax (rad).
        max: f64,
    },
    /// A servo angle computed for a configuration falls outside the servo's range.
    #[error("tendon {tendon}: servo angle {} deg is outside [{}, {}] deg", Outside(*.angle_deg, *.min_deg, *.max_deg), G(*.min_deg), G(*.max_deg))]
    ServoOutOfRange {
        /// Index of the tendon in robot order (segment by segment).
        tendon: usize,
        /// The computed angle (deg).
        angle_deg: f64,
        /// Lower end of the range (deg).
        min_deg: f64,
        /// Upper end of the range (deg).
        max_deg: f64,
    },
    /// A tendon would carry more than its rated load ([`Tendon::max_tension_n`](crate::Tendon::max_tension_n)).
    #[error("tendon {tendon}: tension {} N is above its max_tension_n {} N", G(*.tension_n), G(*.max_n))]
    OverTension {
        /// Index of the tendon in robot order.
        tendon: usize,
        /// The tension (N).
        tension_n: f64,
        /// Its rated load (N).
        max_n: f64,
    },
    /// A schedule asks a servo to turn faster than its actuator's speed.
    #[error("tendon {tendon}: servo speed {} deg/s is above its actuator's {} deg/s", G(*.speed_deg_per_s), G(*.limit_deg_per_s))]
    ServoTooFast {
        /// Index of the tendon in robot order.
        tendon: usize,
        /// The fastest the schedule turns it (deg/s).
        speed_deg_per_s: f64,
        /// Its actuator's speed (deg/s).
        limit_deg_per_s: f64,
    },
    /// A slice has the wrong number of values.
    #[error("{what}: expected {expected} values, got {found}")]
    WrongLength {
        /// What the slice holds, e.g. `"tendon displacements"`.
        what: &'static str,
        /// Number expected.
        expected: usize,
        /// Number given.
        found: usize,
    },
    /// An input value is NaN or infinite.
    #[error("{what}: value {index} is not finite")]
    NonFiniteInput {
        /// What the input holds, e.g. `"configuration"`.
        what: &'static str,
        /// Index of the first non-finite value.
        index: usize,
    },
    /// A configuration angle beyond [`MAX_ANGLE_RAD`](crate::MAX_ANGLE_RAD) in magnitude.
    #[error("{what}: value {index} is {} rad, beyond the largest angle allowed, ±{} rad", G(*.value), G(*.max))]
    AngleTooLarge {
        /// What the input holds, e.g. `"configuration"`.
        what: &'static str,
        /// Index of the value in the flat form (φ1, θ1, φ2, ...).
        index: usize,
        /// The value given (rad).
        value: f64,
        /// The largest magnitude allowed (rad).
        max: f64,
    },
    /// A target point lies off the arc family of a single segment of fixed length (eq. 4 has no
    /// exact solution there).
    #[error("target is {} mm from the nearest point the segment can reach", G(*.residual_mm))]
    OffArc {
        /// Distance from the target to the tip of the closed-form configuration (mm).
        residual_mm: f64,
    },
    /// A target outside the robot's constant-curvature workspace (the start of the inverse
    /// statics).
    #[error("target is {} mm from the nearest point the robot can reach", G(*.residual_mm))]
    UnreachableTarget {
        /// Distance from the target to the closest tip found (mm).
        residual_mm: f64,
    },
    /// A path generator's input that cannot make a path: a count below one, a radius or a
    /// normal of zero length, a coordinate beyond [`MAX_COORDINATE_MM`](crate::MAX_COORDINATE_MM).
    #[error("{what}: {reason}, got {}", G(*.value))]
    PathInput {
        /// The input, e.g. `"circle radius_mm"`.
        what: &'static str,
        /// What it must be.
        reason: &'static str,
        /// The value given.
        value: f64,
    },
    /// A solver option outside its allowed range.
    #[error("{name} must be finite and within [{}, {}], got {}", G(*.min), G(*.max), Outside(*.value, *.min, *.max))]
    BadOption {
        /// The option's name, e.g. `"tolerance_mm"`.
        name: &'static str,
        /// The value given.
        value: f64,
        /// Smallest allowed.
        min: f64,
        /// Largest allowed.
        max: f64,
    },
    /// A name that is not one of a setting's names, e.g. a convention of `"papre"`.
    #[error("{what}: expected {}", ExpectedNames(.expected))]
    UnknownName {
        /// The setting, e.g. `"convention"`.
        what: &'static str,
        /// Its names, e.g. `["paper", "torsion-free"]`.
        expected: &'static [&'static str],
    },
    /// A model has no answer for the commands it was given (a statics solve that did not
    /// converge, with why).
    #[error("{model} model: {reason}")]
    ModelFailed {
        /// The model's name, e.g. `"statics"`.
        model: &'static str,
        /// What happened.
        reason: &'static str,
    },
    /// A simulation asked to do what it cannot (e.g. a command of the other kind than it
    /// started with).
    #[error("dynamics: {reason}")]
    Dynamics {
        /// What is wrong.
        reason: &'static str,
    },
    /// Calibration input that cannot be fitted as asked.
    #[error("calibration: {reason}")]
    Calibration {
        /// What is wrong.
        reason: &'static str,
    },
    /// Fewer distinct samples than the calibration's parameters need.
    #[error(
        "calibrating {parameters} parameters needs at least {needed} distinct samples (different servo angles, finite, not held out), got {found}"
    )]
    TooFewSamples {
        /// Parameters asked for.
        parameters: usize,
        /// Distinct samples needed.
        needed: usize,
        /// Distinct samples in the fit (finite rows not held out, repeats counted once).
        found: usize,
    },
    /// Calibration: the model has no tip for one of the samples.
    #[error("calibration: sample row {row} (0 = first data row): {reason}")]
    CalibrationSample {
        /// The row.
        row: usize,
        /// Why it has no tip.
        reason: &'static str,
    },
    /// Calibration: a sample's servo angle is outside its actuator's range.
    #[error("calibration: sample row {row} (0 = first data row): tendon {tendon}'s servo angle {} deg is outside [{}, {}] deg", Outside(*.angle_deg, *.min_deg, *.max_deg), G(*.min_deg), G(*.max_deg))]
    CalibrationServo {
        /// The row.
        row: usize,
        /// The tendon (robot order), whose servo it is.
        tendon: usize,
        /// The angle (deg).
        angle_deg: f64,
        /// Lower end of the range (deg).
        min_deg: f64,
        /// Upper end of the range (deg).
        max_deg: f64,
    },
    /// Calibration: the model has no tip for some sample when a parameter moves by its
    /// finite-difference step, either way, so the fit has no derivative for it.
    #[error(
        "calibration: no derivative for {group}[{index}]: the model has no tip for some sample when it moves by its finite-difference step either way (a statics solve that fails there)"
    )]
    CalibrationDerivative {
        /// The parameter's group name.
        group: &'static str,
        /// Its index in the group.
        index: usize,
    },
    /// A robot with no segments, or more than [`MAX_SEGMENTS`](crate::MAX_SEGMENTS).
    #[error("a robot has 1 to {max} segments, got {found}")]
    SegmentsOutOfRange {
        /// Number of segments given.
        found: usize,
        /// Most allowed.
        max: usize,
    },
    /// A robot description has a different number of segments than the robot type.
    #[error("robot description has {found} segments, expected {expected}")]
    SegmentCount {
        /// Number of segments of the robot type.
        expected: usize,
        /// Number in the description.
        found: usize,
    },
}

/// The segment index that stands for the robot-wide `[backbone]` in an error.
pub const ROBOT_WIDE: usize = usize::MAX;

/// "segment 2", or "robot-wide [backbone]" for [`ROBOT_WIDE`].
struct Segment(usize);

impl core::fmt::Display for Segment {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.0 {
            ROBOT_WIDE => f.write_str("robot-wide [backbone]"),
            i => write!(f, "segment {i}"),
        }
    }
}

/// "segment 2: " for a segment of a robot file, nothing for the file as a whole.
struct InFile(Option<usize>);

impl core::fmt::Display for InFile {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.0 {
            Some(i) => write!(f, "{}: ", Segment(i)),
            None => Ok(()),
        }
    }
}

/// "segment 2: backbone", or "robot-wide [backbone]" for [`ROBOT_WIDE`] (which [`Segment`]
/// already says).
struct BackboneOf(usize);

impl core::fmt::Display for BackboneOf {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self.0 {
            ROBOT_WIDE => write!(f, "{}", Segment(ROBOT_WIDE)),
            i => write!(f, "{}: backbone", Segment(i)),
        }
    }
}

/// `min`..`max` as a rule: "finite and > 0" for (`f64::MIN_POSITIVE`, ∞), else "within
/// [min, max]".
struct Range(f64, f64);

impl core::fmt::Display for Range {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Range(min, max) if min == f64::MIN_POSITIVE && max == f64::INFINITY => {
                f.write_str("finite and > 0")
            }
            Range(min, max) => write!(f, "within [{}, {}]", G(min), G(max)),
        }
    }
}

/// `'a', 'b' or 'c'`.
struct ExpectedNames<'a>(&'a [&'a str]);

impl core::fmt::Display for ExpectedNames<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        for (i, name) in self.0.iter().enumerate() {
            match i {
                0 => {}
                _ if i + 1 == self.0.len() => f.write_str(" or ")?,
                _ => f.write_str(", ")?,
            }
            write!(f, "'{name}'")?;
        }
        Ok(())
    }
}

impl Error {
    /// Each option `(name, value, min, max)` within its range, else the first that is not as
    /// [`Error::BadOption`] (NaN is never within).
    pub(crate) fn check_options(options: &[(&'static str, f64, f64, f64)]) -> Result<(), Error> {
        for &(name, value, min, max) in options {
            if !(value >= min && value <= max) {
                return Err(Error::BadOption {
                    name,
                    value,
                    min,
                    max,
                });
            }
        }
        Ok(())
    }
}
