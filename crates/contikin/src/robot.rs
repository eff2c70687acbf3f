//! The robot description: segments, tendons, actuators, frame convention and tendon routing,
//! validated on construction.

use core::f64::consts::{FRAC_PI_2, PI, TAU};

use crate::{BackboneDescription, Damping, Error};

/// Most tendons one segment may have.
pub const MAX_TENDONS_PER_SEGMENT: usize = 8;
/// Most segments a robot (and a [`RobotDescription`]) may have, in Rust and in Python alike:
/// the multi-segment tendon robots of the literature have two or three.
pub const MAX_SEGMENTS: usize = 4;
/// Most tendons a robot may have in all: every segment at [`MAX_TENDONS_PER_SEGMENT`].
pub const MAX_TENDONS: usize = MAX_SEGMENTS * MAX_TENDONS_PER_SEGMENT;

/// The smallest length (mm) or servo speed (deg/s) a robot may have: a nanometre keeps every
/// ratio the kinematics form (a displacement over a pulley radius, a length over a radius)
/// finite.
pub const MIN_PARAMETER: f64 = 1e-6;

/// One value per tendon of the robot, in robot order (segment 0's tendons first).
pub type TendonValues = heapless::Vec<f64, MAX_TENDONS>;

/// One flag per tendon, robot order (e.g. which are over their rated load).
pub type TendonFlags = heapless::Vec<bool, MAX_TENDONS>;

/// How the segments' bending directions φ are measured.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Convention {
    /// The paper's chain `T = Rz(φ)·Ry(θ)` per segment (eq. 1): each segment's frame is turned
    /// by φ about its own axis, so segment i's φ is measured from a frame twisted by all the
    /// φ before it. The paper's printed numbers use this.
    #[default]
    Paper,
    /// The torsion-free chain `Rz(φ)·Ry(θ)·Rz(−φ)` (Webster & Jones 2010): each φ is measured
    /// in the untwisted frame at the end of the previous segment.
    TorsionFree,
}

/// How tendon length changes of distal segments are counted.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Coupling {
    /// A tendon's length change is charged only to its own segment (the paper's mapping, which
    /// reproduces its printed servo angles).
    #[default]
    Uncoupled,
    /// A tendon runs through the disks of every segment before its own, so it changes length
    /// with their bending too (coupled tendon drive, Camarillo et al. 2009). Physically right
    /// for a real multi-segment robot.
    PassThrough,
}

/// Which way a servo turns when its tendon shortens.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum ServoDirection {
    /// Shortening the tendon increases the servo angle.
    #[default]
    Normal,
    /// Shortening the tendon decreases the servo angle.
    Reversed,
}

/// The names of an enum's variants as the robot files spell them (kebab-case, the serde
/// names): `as_str`, `FromStr` and `NAMES`, so that bindings and command lines parse the
/// same words the files hold.
macro_rules! named_variants {
    ($ty:ident, $what:literal, $($variant:ident => $name:literal),+ $(,)?) => {
        impl $ty {
            /// Every variant's name, as robot files spell it.
            pub const NAMES: &'static [&'static str] = &[$($name),+];

            /// The variant's name, as robot files spell it.
            pub const fn as_str(self) -> &'static str {
                match self {
                    $(Self::$variant => $name),+
                }
            }
        }

        impl core::str::FromStr for $ty {
            type Err = Error;

            fn from_str(s: &str) -> Result<Self, Error> {
                match s {
                    $($name => Ok(Self::$variant),)+
                    _ => Err(Error::UnknownName {
                        what: $what,
                        expected: Self::NAMES,
                    }),
                }
            }
        }

        impl core::fmt::Display for $ty {
            fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
                f.write_str(self.as_str())
            }
        }
    };
}

named_variants!(Convention, "convention", Paper => "paper", TorsionFree => "torsion-free");
named_variants!(Coupling, "coupling", Uncoupled => "uncoupled", PassThrough => "pass-through");
named_variants!(ServoDirection, "direction", Normal => "normal", Reversed => "reversed");

impl ServoDirection {
    /// +1 for [`Normal`](Self::Normal), −1 for [`Reversed`](Self::Reversed).
    pub fn sign(self) -> f64 {
        match self {
            Self::Normal => 1.0,
            Self::Reversed => -1.0,
        }
    }
}

/// The servo and pulley that pull one tendon. Paper eq. (8): `l − lᵢ = R·γᵢ`, with the angle
/// read from a neutral position: `γ = neutral + direction·(l − lᵢ)/R`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Actuator {
    /// Pulley (flywheel) radius R (mm).
    pub pulley_radius_mm: f64,
    /// Servo angle at which the tendon has its straight-robot length (deg).
    pub neutral_deg: f64,
    /// Which way the servo turns to shorten the tendon.
    #[cfg_attr(feature = "serde", serde(default))]
    pub direction: ServoDirection,
    /// Smallest servo angle allowed (deg).
    pub min_deg: f64,
    /// Largest servo angle allowed (deg).
    pub max_deg: f64,
    /// The fastest the servo turns (deg/s): a schedule asking more is not feasible
    /// ([`ServoSchedule`](crate::ServoSchedule)). Files that leave it out get the MG996R's,
    /// [`MG996R_SPEED_DEG_PER_S`].
    #[cfg_attr(feature = "serde", serde(default = "mg996r_speed"))]
    pub speed_deg_per_s: f64,
}

/// The MG996R's no-load speed, about 60° in 0.17 s at 4.8 V (deg/s): the paper's servo.
pub const MG996R_SPEED_DEG_PER_S: f64 = 60.0 / 0.17;

#[cfg(feature = "serde")]
fn mg996r_speed() -> f64 {
    MG996R_SPEED_DEG_PER_S
}

#[cfg(feature = "serde")]
fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl Actuator {
    /// The paper's actuator: an MG996R servo (0–180°, neutral 90°, 353 deg/s) on a pulley of
    /// 25.5 mm.
    ///
    /// The paper does not print R; 25.5 mm (any value in 25.50–25.56 mm) reproduces its six
    /// printed servo angles exactly after rounding.
    pub const fn paper() -> Self {
        Self {
            pulley_radius_mm: 25.5,
            neutral_deg: 90.0,
            direction: ServoDirection::Normal,
            min_deg: 0.0,
            max_deg: 180.0,
            speed_deg_per_s: MG996R_SPEED_DEG_PER_S,
        }
    }

    /// The servo angle (deg) that shortens the tendon by `displacement_mm`, paper eq. (8),
    /// not range-checked.
    ///
    /// # Examples
    /// ```
    /// let a = contikin::Actuator::paper();
    /// // Shortening the tendon by one pulley radius turns the servo one radian from neutral.
    /// assert!((a.angle_deg(25.5) - (90.0 + 180.0 / std::f64::consts::PI)).abs() < 1e-12);
    /// ```
    pub fn angle_deg(&self, displacement_mm: f64) -> f64 {
        self.neutral_deg
            + self.direction.sign() * (displacement_mm / self.pulley_radius_mm) * (180.0 / PI)
    }
}

/// One tendon: where its hole is around the segment's axis, and what pulls it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Tendon {
    /// Angle ψ of the tendon hole around the axis, from the segment frame's x axis (rad).
    pub hole_angle_rad: f64,
    /// The servo and pulley that pull it.
    pub actuator: Actuator,
    /// The tendon's axial stiffness EA (N) for the statics: under tension τ it stretches by
    /// τ/EA of its length, so the servo must pull it in that much further. `None` (the
    /// default): inextensible.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub stiffness_n: Option<f64>,
    /// The tendon's rated load (N): the most tension it (and its servo, pulley and anchor)
    /// may carry. A robot with limits needs a backbone, since the statics predict the
    /// tensions: results flag a tension above it (`over_limit`), and the controller, `send`
    /// and `play` refuse a command that would cause one before anything is sent. `None`
    /// (the default): no limit.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub max_tension_n: Option<f64>,
    /// Coulomb friction coefficient μ between the tendon and its guides (dimensionless, 0 to
    /// [`MAX_FRICTION_COEFFICIENT`](crate::MAX_FRICTION_COEFFICIENT)), for the statics: where
    /// it slides, its tension changes by μ per radian it turns (the capstan law), so what
    /// reaches the segment depends on the direction the servo last moved
    /// ([`TensionProfile`](crate::TensionProfile)). 0 (the default): frictionless.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_zero"))]
    pub friction_coefficient: f64,
}

impl Tendon {
    /// A tendon through the hole at `hole_angle_rad` (rad) pulled by `actuator`: inextensible,
    /// with no rated load.
    pub const fn new(hole_angle_rad: f64, actuator: Actuator) -> Self {
        Self {
            hole_angle_rad,
            actuator,
            stiffness_n: None,
            max_tension_n: None,
            friction_coefficient: 0.0,
        }
    }
}

/// True when `tension_n` is above the rated load `max_n` (N), or not a number: the one rule
/// for [`Robot::over_limit`] and the statics results' flags.
pub(crate) fn over_rating(tension_n: f64, max_n: f64) -> bool {
    tension_n.is_nan() || tension_n > max_n
}

/// Why a robot with rated loads but no backbone is refused.
pub(crate) const TENSION_LIMITS_NEED_A_BACKBONE: &str = "max_tension_n is given, but there is no backbone stiffness: the tension limits are checked by the statics, which need the robot's [backbone] (or the segment's own)";

/// The most point masses one segment carries besides its end mass.
pub const MAX_POINT_MASSES: usize = 8;

/// A point mass along a segment: a disk, a sensor, a clamp. Its weight acts on the backbone
/// point `at_mm` from the segment's base, in the statics.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct PointMass {
    /// Arc length from the segment's base (mm), within its length.
    pub at_mm: f64,
    /// Mass (g).
    pub mass_g: f64,
}

/// One constant-curvature segment with its tendons.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(deny_unknown_fields))]
pub struct Segment {
    /// Backbone arc length L (mm); the segment does not extend.
    pub length_mm: f64,
    /// Distance d of the tendon holes from the backbone axis (mm).
    pub tendon_radius_mm: f64,
    /// Largest bend angle θmax (rad), in (0, π].
    pub bend_limit_rad: f64,
    /// The segment's tendons, 3 to [`MAX_TENDONS_PER_SEGMENT`].
    pub tendons: heapless::Vec<Tendon, MAX_TENDONS_PER_SEGMENT>,
    /// The segment's mass (g), disks included, spread evenly along it: its weight for the
    /// statics. 0 when left out.
    #[cfg_attr(feature = "serde", serde(default))]
    pub mass_g: f64,
    /// A point mass at the segment's end (g): its end disk, or on the last segment the tip
    /// tool; its weight acts there in the statics. 0 when left out.
    #[cfg_attr(feature = "serde", serde(default, skip_serializing_if = "is_zero"))]
    pub end_mass_g: f64,
    /// Point masses along the segment (up to [`MAX_POINT_MASSES`]): disks or instruments
    /// whose weight acts where they sit, in the statics. None when left out.
    #[cfg_attr(
        feature = "serde",
        serde(
            default,
            skip_serializing_if = "heapless::Vec::is_empty",
            deserialize_with = "at_most"
        )
    )]
    pub point_masses: heapless::Vec<PointMass, MAX_POINT_MASSES>,
    /// The segment's own backbone, when it differs from the robot's.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub backbone: Option<BackboneDescription>,
}

impl Segment {
    /// A segment whose tendons all use the same actuator model. Errors name segment 0;
    /// [`Robot::new`] checks again and names the segment's real index.
    ///
    /// # Examples
    /// ```
    /// use contikin::{Actuator, Segment};
    /// let deg = core::f64::consts::PI / 180.0;
    /// let s = Segment::new(155.0, 22.0, 90.0 * deg, &[90.0 * deg, 210.0 * deg, 330.0 * deg], Actuator::paper())?;
    /// assert_eq!(s.tendons.len(), 3);
    /// assert!(Segment::new(155.0, 22.0, 90.0 * deg, &[0.0, 1.0], Actuator::paper()).is_err());
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn new(
        length_mm: f64,
        tendon_radius_mm: f64,
        bend_limit_rad: f64,
        hole_angles_rad: &[f64],
        actuator: Actuator,
    ) -> Result<Self, Error> {
        if hole_angles_rad.len() > MAX_TENDONS_PER_SEGMENT {
            return Err(Error::TendonCount {
                segment: 0,
                count: hole_angles_rad.len(),
                max: MAX_TENDONS_PER_SEGMENT,
            });
        }
        let tendons = hole_angles_rad
            .iter()
            .map(|&hole_angle_rad| Tendon::new(hole_angle_rad, actuator))
            .collect();
        let segment = Self {
            length_mm,
            tendon_radius_mm,
            bend_limit_rad,
            tendons,
            mass_g: 0.0,
            end_mass_g: 0.0,
            point_masses: heapless::Vec::new(),
            backbone: None,
        };
        segment.validate(0)?;
        Ok(segment)
    }

    /// Checks every field; `index` is the segment's place in the robot, for the error.
    pub fn validate(&self, index: usize) -> Result<(), Error> {
        let positive = |field, value: f64| {
            if (MIN_PARAMETER..=crate::MAX_COORDINATE_MM).contains(&value) {
                Ok(())
            } else {
                Err(Error::NotPositive {
                    segment: index,
                    field,
                    value,
                })
            }
        };
        positive("length_mm", self.length_mm)?;
        positive("tendon_radius_mm", self.tendon_radius_mm)?;
        if !(self.bend_limit_rad > 0.0 && self.bend_limit_rad <= PI) {
            return Err(Error::BendLimit {
                segment: index,
                theta_max: self.bend_limit_rad,
            });
        }
        let count = self.tendons.len();
        if count < 3 {
            return Err(Error::TendonCount {
                segment: index,
                count,
                max: MAX_TENDONS_PER_SEGMENT,
            });
        }
        for (t, tendon) in self.tendons.iter().enumerate() {
            if !tendon.hole_angle_rad.is_finite() {
                return Err(Error::NotFinite {
                    segment: index,
                    field: "hole_angle_rad",
                    value: tendon.hole_angle_rad,
                });
            }
            if let Some(k) = tendon.stiffness_n {
                positive("stiffness_n (a tendon's EA)", k)?;
            }
            if let Some(most) = tendon.max_tension_n {
                positive("max_tension_n", most)?;
            }
            let mu = tendon.friction_coefficient;
            if !(0.0..=crate::MAX_FRICTION_COEFFICIENT).contains(&mu) {
                return Err(Error::OutOfRange {
                    segment: index,
                    field: "friction_coefficient",
                    value: mu,
                    min: 0.0,
                    max: crate::MAX_FRICTION_COEFFICIENT,
                });
            }
            let a = &tendon.actuator;
            positive("pulley_radius_mm", a.pulley_radius_mm)?;
            if !a.neutral_deg.is_finite() {
                return Err(Error::NotFinite {
                    segment: index,
                    field: "neutral_deg",
                    value: a.neutral_deg,
                });
            }
            positive("speed_deg_per_s", a.speed_deg_per_s)?;
            let range_ok = a.min_deg.is_finite()
                && a.max_deg.is_finite()
                && a.min_deg < a.max_deg
                && (a.min_deg..=a.max_deg).contains(&a.neutral_deg);
            if !range_ok {
                return Err(Error::ServoRange {
                    segment: index,
                    tendon: t,
                    min_deg: a.min_deg,
                    max_deg: a.max_deg,
                    neutral_deg: a.neutral_deg,
                });
            }
        }
        let most_g = crate::MAX_COORDINATE_MM;
        let mut ranges =
            heapless::Vec::<(&'static str, f64, f64, f64), { 2 + 2 * MAX_POINT_MASSES }>::new();
        let _ = ranges.push(("mass_g", self.mass_g, 0.0, most_g));
        let _ = ranges.push(("end_mass_g", self.end_mass_g, 0.0, most_g));
        for p in &self.point_masses {
            let _ = ranges.push(("point_masses mass_g", p.mass_g, 0.0, most_g));
            let _ = ranges.push(("point_masses at_mm", p.at_mm, 0.0, self.length_mm));
        }
        for (field, value, min, max) in ranges {
            if !(value >= min && value <= max) {
                return Err(Error::OutOfRange {
                    segment: index,
                    field,
                    value,
                    min,
                    max,
                });
            }
        }
        if let Some(b) = &self.backbone {
            b.stiffness(index)?;
        }
        if !holes_span_all_directions(self.tendons.iter().map(|t| t.hole_angle_rad)) {
            return Err(Error::DegenerateHoles { segment: index });
        }
        Ok(())
    }
}

/// True when no gap between neighbouring hole angles reaches π: then pulling tendons can bend
/// the segment every way, and the tendon map can be inverted.
fn holes_span_all_directions(angles: impl Iterator<Item = f64>) -> bool {
    let mut sorted: heapless::Vec<f64, MAX_TENDONS_PER_SEGMENT> =
        angles.map(crate::config::wrap_angle).collect();
    sorted.sort_unstable_by(f64::total_cmp);
    let (Some(&first), Some(&last)) = (sorted.first(), sorted.last()) else {
        return false;
    };
    let largest_gap = sorted
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(first + TAU - last, f64::max);
    let smallest_gap = sorted
        .windows(2)
        .map(|w| w[1] - w[0])
        .fold(first + TAU - last, f64::min);
    largest_gap < PI - 1e-9 && smallest_gap > 1e-9
}

/// A tendon-driven continuum robot of `N` constant-curvature segments (base first).
///
/// Build it with [`Robot::new`] (validated) or take the paper's robot, [`Robot::paper`].
/// Kinematics are methods: [`tip_position`](Robot::tip_position),
/// [`jacobian`](Robot::jacobian), [`tendon_displacements_mm`](Robot::tendon_displacements_mm),
/// [`solve`](Robot::solve), ...
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(try_from = "RobotDescription", into = "RobotDescription")
)]
pub struct Robot<const N: usize> {
    segments: [Segment; N],
    convention: Convention,
    coupling: Coupling,
    /// The backbone of every segment without its own, for the statics.
    backbone: Option<BackboneDescription>,
    /// The damping of its motion, for the dynamics (none when absent).
    damping: Option<Damping>,
    n_tendons: usize,
    /// d·(cos ψ, sin ψ) per tendon, robot order (mm): derived from the segments once, since
    /// every tendon length change is this vector dotted with a bending vector.
    tendon_axes: heapless::Vec<nalgebra::Vector2<f64>, MAX_TENDONS>,
}

impl<const N: usize> Robot<N> {
    /// A validated robot. Every error names the segment and the field.
    pub fn new(
        segments: [Segment; N],
        convention: Convention,
        coupling: Coupling,
    ) -> Result<Self, Error> {
        if N == 0 || N > MAX_SEGMENTS {
            return Err(Error::SegmentsOutOfRange {
                found: N,
                max: MAX_SEGMENTS,
            });
        }
        let mut n_tendons = 0;
        for (i, s) in segments.iter().enumerate() {
            s.validate(i)?;
            // At most MAX_TENDONS in all: each segment has at most MAX_TENDONS_PER_SEGMENT.
            n_tendons += s.tendons.len();
        }
        let tendon_axes = segments
            .iter()
            .flat_map(|s| {
                s.tendons.iter().map(|t| {
                    let (sin, cos) = libm::sincos(t.hole_angle_rad);
                    nalgebra::Vector2::new(cos, sin) * s.tendon_radius_mm
                })
            })
            .collect();
        Ok(Self {
            segments,
            convention,
            coupling,
            backbone: None,
            damping: None,
            n_tendons,
            tendon_axes,
        })
    }

    /// The segments, base first.
    pub fn segments(&self) -> &[Segment; N] {
        &self.segments
    }

    /// How the configurations this robot takes and returns measure φ.
    pub fn convention(&self) -> Convention {
        self.convention
    }

    /// How tendon length changes are counted.
    pub fn coupling(&self) -> Coupling {
        self.coupling
    }

    /// d·(cos ψ, sin ψ) of every tendon, robot order (mm).
    pub(crate) fn tendon_axes(&self) -> &[nalgebra::Vector2<f64>] {
        &self.tendon_axes
    }

    /// Sum of the segment lengths (mm): no point farther from the base is reachable.
    pub fn reach_mm(&self) -> f64 {
        self.segments().iter().map(|s| s.length_mm).sum()
    }

    /// Number of tendons (and servos) in all.
    pub fn n_tendons(&self) -> usize {
        self.n_tendons
    }

    /// Number of configuration variables, 2 per segment (φ, θ).
    pub const fn dof(&self) -> usize {
        2 * N
    }

    /// Every tendon in robot order.
    pub fn tendons(&self) -> impl Iterator<Item = &Tendon> {
        self.segments().iter().flat_map(|s| s.tendons.iter())
    }

    /// True when some tendon has a rated load ([`Tendon::max_tension_n`]).
    pub fn has_tension_limits(&self) -> bool {
        self.tendons().any(|t| t.max_tension_n.is_some())
    }

    /// Which tendons carry more than their rated load at `tensions_n` (N, robot order):
    /// true where a tension is above its tendon's [`Tendon::max_tension_n`] (or not finite).
    pub fn over_limit(&self, tensions_n: &[f64]) -> TendonFlags {
        self.tendons()
            .zip(tensions_n)
            .map(|(t, &tension)| over_rating(tension, t.max_tension_n.unwrap_or(f64::INFINITY)))
            .collect()
    }

    /// Checks tensions (N, robot order) against the tendons' rated loads: the first one over
    /// its limit is [`Error::OverTension`], naming the tendon.
    ///
    /// # Examples
    /// ```
    /// let mut d = contikin::RobotDescription::from(contikin::Robot::tdcr_modeling());
    /// d.segments[0].tendons[1].max_tension_n = Some(5.0);
    /// let robot = contikin::Robot::<2>::try_from(d)?;
    /// assert!(robot.check_tensions(&[9.0, 5.0, 0.0, 0.0, 0.0, 0.0]).is_ok());
    /// let e = robot.check_tensions(&[0.0, 5.5, 0.0, 0.0, 0.0, 0.0]).unwrap_err();
    /// assert_eq!(e.to_string(), "tendon 1: tension 5.5 N is above its max_tension_n 5 N");
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn check_tensions(&self, tensions_n: &[f64]) -> Result<(), Error> {
        let flags = self.over_limit(tensions_n);
        match flags.iter().position(|&over| over) {
            Some(tendon) => Err(Error::OverTension {
                tendon,
                tension_n: tensions_n[tendon],
                max_n: self
                    .tendons()
                    .nth(tendon)
                    .and_then(|t| t.max_tension_n)
                    .unwrap_or(f64::INFINITY),
            }),
            None => Ok(()),
        }
    }

    /// Checks that every θ is in [0, θmax] of its segment and every value is finite.
    pub fn check_limits(&self, q: &crate::Config<N>) -> Result<(), Error> {
        for (segment, (s, b)) in self.segments().iter().zip(&q.0).enumerate() {
            let ok = b.phi.is_finite() && (0.0..=s.bend_limit_rad).contains(&b.theta);
            if !ok {
                return Err(Error::OutOfLimits {
                    segment,
                    theta: b.theta,
                    max: s.bend_limit_rad,
                });
            }
        }
        Ok(())
    }

    /// The same robot with another frame convention (configurations then mean other things).
    pub fn with_convention(mut self, convention: Convention) -> Self {
        self.convention = convention;
        self
    }

    /// The same robot with `backbone` for every segment that has none of its own (for the
    /// statics); checked.
    ///
    /// # Examples
    /// ```
    /// use contikin::{BackboneDescription, Robot};
    /// // The paper does not give its spring backbone's stiffness: assume one.
    /// let spring = BackboneDescription {
    ///     bending_stiffness_nmm2: Some(5e4),
    ///     torsional_stiffness_nmm2: Some(4e4),
    ///     axial_stiffness_n: Some(2e3),
    ///     shear_stiffness_n: Some(1e3),
    ///     ..BackboneDescription::default()
    /// };
    /// let robot = Robot::paper().with_backbone(spring)?;
    /// assert!(contikin::Rod::from_robot(&robot).is_ok());
    /// assert!(contikin::Rod::from_robot(&Robot::paper()).is_err()); // names what is missing
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn with_backbone(mut self, backbone: BackboneDescription) -> Result<Self, Error> {
        if self.segments.iter().any(|s| s.backbone.is_none()) {
            backbone.stiffness(crate::error::ROBOT_WIDE)?;
        }
        self.backbone = Some(backbone);
        Ok(self)
    }

    /// The robot-wide backbone, if any.
    pub fn backbone_description(&self) -> Option<&BackboneDescription> {
        self.backbone.as_ref()
    }

    /// The same robot with `damping` for its dynamics (checked: [`Damping::validate`]).
    ///
    /// # Examples
    /// ```
    /// use contikin::{Damping, Robot};
    /// let robot = Robot::paper().with_damping(Damping { bending_torsion_nmm2s: 500.0, ..Default::default() })?;
    /// assert_eq!(robot.damping().bending_torsion_nmm2s, 500.0);
    /// assert_eq!(Robot::paper().damping(), Damping::default()); // none given: none
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn with_damping(mut self, damping: Damping) -> Result<Self, Error> {
        damping.validate()?;
        self.damping = Some(damping);
        Ok(self)
    }

    /// The damping of its motion (zero when the robot gives none).
    pub fn damping(&self) -> Damping {
        self.damping.unwrap_or_default()
    }

    /// The same robot with another tendon routing.
    pub fn with_coupling(mut self, coupling: Coupling) -> Self {
        self.coupling = coupling;
        self
    }
}

impl Robot<2> {
    /// The paper's robot: two 155 mm segments, tendon holes at 90°, 210°, 330° and 22 mm from
    /// the axis, θ ∈ [0, π/2], pulleys of 25.5 mm with servos neutral at 90°, the paper's frame
    /// convention and its uncoupled tendon mapping (so its printed numbers reproduce).
    ///
    /// # Examples
    /// ```
    /// let robot = contikin::Robot::paper();
    /// assert_eq!((robot.dof(), robot.n_tendons()), (4, 6));
    /// ```
    pub fn paper() -> Self {
        let deg = PI / 180.0;
        let holes = [90.0 * deg, 210.0 * deg, 330.0 * deg];
        let mut segment = Segment::new(155.0, 22.0, FRAC_PI_2, &holes, Actuator::paper())
            .expect("the paper's segment is valid");
        // Table 1: 37.6 g per segment. Its spring backbone's stiffness is not given: the
        // statics ask for one (`with_backbone`).
        segment.mass_g = 37.6;
        Self::new(
            [segment.clone(), segment],
            Convention::Paper,
            Coupling::Uncoupled,
        )
        .expect("the paper's robot is valid")
    }
}

impl Robot<2> {
    /// The robot of tdcr-modeling (Rao et al. 2021), the published reference for the
    /// load-aware statics: two 100 mm segments, tendons 8 mm (segment 1) and 6 mm (segment 2)
    /// from the axis, holes at 90°, −30°, 210° in both, θ up to π, torsion-free frames and
    /// pass-through tendons (its tendons run through the segments before their own), and its
    /// weightless NiTi backbone (E = 60 GPa, ν = 0.3, radius 0.5 mm).
    pub fn tdcr_modeling() -> Self {
        let deg = PI / 180.0;
        let holes = [90.0 * deg, -30.0 * deg, 210.0 * deg];
        let segment = |radius_mm| {
            Segment::new(100.0, radius_mm, PI, &holes, Actuator::paper())
                .expect("the tdcr-modeling segment is valid")
        };
        Self::new(
            [segment(8.0), segment(6.0)],
            Convention::TorsionFree,
            Coupling::PassThrough,
        )
        .and_then(|r| r.with_backbone(BackboneDescription::round_rod(60e3, 0.3, 0.5)))
        .expect("the tdcr-modeling robot is valid")
    }
}

impl Robot<1> {
    /// The tendon robot of Till, Aloi & Rucker's public dynamics example (IJRR 2019,
    /// `02_Dynamics/03_Tendon_Robot`): one 714.4 mm spring-steel rod (E = 207 GPa, ν = 0.3,
    /// radius 0.675 mm, 34 g), its tendon 15.06 mm from the axis at hole angle 0 with an axial
    /// stiffness of 9324 N (his 1e-4 /N compliance over the rod and his 51.8 mm from the base
    /// to the motor, carried on the rod's length: EA = 1e4 N · 714.4 / 766.2). A segment here
    /// has three tendons: the two more at 120° and 240° are his robot's absent ones (let them
    /// out: slack). Its damping: [`Damping::TILL_TENDON_ROBOT`].
    pub fn till_tendon_robot() -> Self {
        let third = 2.0 * PI / 3.0;
        let mut segment = Segment::new(
            714.4,
            15.06,
            PI,
            &[0.0, third, 2.0 * third],
            Actuator::paper(),
        )
        .expect("the Till segment is valid");
        segment.mass_g = 34.0;
        for t in &mut segment.tendons {
            t.stiffness_n = Some(1e4 * 714.4 / (714.4 + 51.8));
        }
        Self::new([segment], Convention::TorsionFree, Coupling::Uncoupled)
            .and_then(|r| r.with_backbone(BackboneDescription::round_rod(207e3, 0.3, 0.675)))
            .and_then(|r| r.with_damping(Damping::TILL_TENDON_ROBOT))
            .expect("the Till robot is valid")
    }
}

/// A robot description whose segment count is known only at run time (up to
/// [`MAX_SEGMENTS`]): what a TOML or JSON file holds. Turn it into a [`Robot`] with
/// `Robot::<N>::try_from`.
///
/// In a file (serde), a segment whose tendons share one actuator may give its hole angles
/// alone, `hole_angles_rad = [...]`, with that actuator as the segment's `actuator` or the
/// file's robot-wide `[actuator]`; files are written that way where it says the same thing
/// ([`crate::robot_file`]).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(
    feature = "serde",
    serde(
        try_from = "crate::robot_file::RobotFile",
        into = "crate::robot_file::RobotFile"
    )
)]
pub struct RobotDescription {
    /// The segments, base first (1 to [`MAX_SEGMENTS`]; a file with more or none is refused
    /// with [`Error::SegmentsOutOfRange`]'s message).
    pub segments: heapless::Vec<Segment, MAX_SEGMENTS>,
    /// How φ is measured.
    pub convention: Convention,
    /// How tendon length changes are counted.
    pub coupling: Coupling,
    /// The backbone of every segment without its own (for the statics).
    pub backbone: Option<BackboneDescription>,
    /// The damping of the robot's motion (for the dynamics; a file's `[damping]`).
    pub damping: Option<Damping>,
}

impl RobotDescription {
    /// The robot as built, when its actuators differ from the design: every pulley radius
    /// times `pulley_factor`, and servo i's neutral moved so that it turns to
    /// `servo_offsets_deg[i]` more than commanded (tendon order; servos past the slice are
    /// left alone). For simulations and calibration tests; checked when it becomes a
    /// [`Robot`].
    ///
    /// # Examples
    /// ```
    /// use contikin::{Robot, RobotDescription};
    /// let built = RobotDescription::from(Robot::paper()).with_actuator_errors(1.04, &[2.0, -3.0]);
    /// let a = &built.segments[0].tendons[0].actuator;
    /// assert_eq!((a.pulley_radius_mm, a.neutral_deg), (25.5 * 1.04, 88.0));
    /// assert_eq!(built.segments[0].tendons[2].actuator.neutral_deg, 90.0);
    /// ```
    pub fn with_actuator_errors(mut self, pulley_factor: f64, servo_offsets_deg: &[f64]) -> Self {
        let tendons = self.segments.iter_mut().flat_map(|s| s.tendons.iter_mut());
        for (k, t) in tendons.enumerate() {
            t.actuator.pulley_radius_mm *= pulley_factor;
            t.actuator.neutral_deg -= servo_offsets_deg.get(k).copied().unwrap_or(0.0);
        }
        self
    }
}

/// Reads a list of at most `CAP` entries (point masses of a segment), refusing a longer one
/// with its length and the limit (serde's own message for a full `heapless::Vec` says only
/// "expected a sequence").
#[cfg(feature = "serde")]
pub(crate) fn at_most<
    'de,
    D: serde::Deserializer<'de>,
    T: serde::Deserialize<'de>,
    const CAP: usize,
>(
    deserializer: D,
) -> Result<heapless::Vec<T, CAP>, D::Error> {
    struct Entries<T, const CAP: usize>(core::marker::PhantomData<T>);
    impl<'de, T: serde::Deserialize<'de>, const CAP: usize> serde::de::Visitor<'de>
        for Entries<T, CAP>
    {
        type Value = heapless::Vec<T, CAP>;

        fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            write!(f, "a list of at most {CAP}")
        }

        fn visit_seq<A: serde::de::SeqAccess<'de>>(
            self,
            mut seq: A,
        ) -> Result<Self::Value, A::Error> {
            let mut out = heapless::Vec::new();
            while let Some(entry) = seq.next_element::<T>()? {
                if out.push(entry).is_err() {
                    let mut found = CAP + 1;
                    while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                        found += 1;
                    }
                    return Err(serde::de::Error::invalid_length(found, &self));
                }
            }
            Ok(out)
        }
    }
    deserializer.deserialize_seq(Entries::<T, CAP>(core::marker::PhantomData))
}

impl<const N: usize> TryFrom<RobotDescription> for Robot<N> {
    type Error = Error;

    fn try_from(d: RobotDescription) -> Result<Self, Error> {
        let found = d.segments.len();
        let segments: [Segment; N] = d
            .segments
            .into_array()
            .map_err(|_| Error::SegmentCount { expected: N, found })?;
        let robot = Self::new(segments, d.convention, d.coupling)?;
        let robot = match d.backbone {
            Some(b) => robot.with_backbone(b)?,
            None => robot,
        };
        let robot = match d.damping {
            Some(damping) => robot.with_damping(damping)?,
            None => robot,
        };
        // A rated load is enforced through the statics: a robot file that gives one must give
        // what they need.
        if robot.has_tension_limits()
            && let Some(segment) = robot
                .segments()
                .iter()
                .position(|s| s.backbone.is_none() && robot.backbone.is_none())
        {
            return Err(Error::Backbone {
                segment,
                reason: TENSION_LIMITS_NEED_A_BACKBONE,
            });
        }
        Ok(robot)
    }
}

impl<const N: usize> From<Robot<N>> for RobotDescription {
    fn from(r: Robot<N>) -> Self {
        Self {
            segments: r.segments.into_iter().collect(),
            convention: r.convention,
            coupling: r.coupling,
            backbone: r.backbone,
            damping: r.damping,
        }
    }
}
