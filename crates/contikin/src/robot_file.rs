//! The robot files' form of [`RobotDescription`] (TOML, JSON): the schema's fields, plus a
//! shorthand for a segment whose tendons share one actuator: its hole angles alone,
//! `hole_angles_rad = [...]`, with the actuator as the segment's `actuator` or the file's
//! robot-wide `[actuator]` (what `Robot(...)` takes in Python as keywords). Files are written
//! in the shortest form that says the same thing.
//!
//! ```
//! let file = r#"{
//!   "actuator": {"pulley_radius_mm": 25.5, "neutral_deg": 90, "min_deg": 0, "max_deg": 180},
//!   "segments": [{"length_mm": 155, "tendon_radius_mm": 22, "bend_limit_rad": 1.5707963267948966,
//!                 "hole_angles_rad": [1.5707963267948966, 3.665191429188092, 5.759586531581287]}]
//! }"#;
//! let d: contikin::RobotDescription = serde_json::from_str(file)?;
//! assert_eq!(d.segments[0].tendons.len(), 3);
//! assert_eq!(d.segments[0].tendons[2].actuator, contikin::Actuator::paper());
//! // Written back, it is as short as it was.
//! let again = serde_json::to_string(&d)?;
//! assert!(again.contains("hole_angles_rad") && !again.contains("tendons"));
//! # Ok::<(), serde_json::Error>(())
//! ```

use crate::RobotDescription;
use crate::robot::{Actuator, Convention, Coupling, PointMass, Segment, Tendon, at_most};
use crate::{
    BackboneDescription, Damping, Error, MAX_POINT_MASSES, MAX_SEGMENTS, MAX_TENDONS_PER_SEGMENT,
};

/// A robot file.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RobotFile {
    #[serde(deserialize_with = "segments_in_range")]
    segments: heapless::Vec<SegmentFile, MAX_SEGMENTS>,
    #[serde(default)]
    convention: Convention,
    #[serde(default)]
    coupling: Coupling,
    /// The actuator of every `hole_angles_rad` segment without its own.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    actuator: Option<Actuator>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    backbone: Option<BackboneDescription>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    damping: Option<Damping>,
}

/// A segment in a file: [`Segment`]'s fields, with its tendons listed or as hole angles on
/// one actuator.
#[derive(serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct SegmentFile {
    length_mm: f64,
    tendon_radius_mm: f64,
    bend_limit_rad: f64,
    #[serde(
        default,
        skip_serializing_if = "heapless::Vec::is_empty",
        deserialize_with = "at_most"
    )]
    hole_angles_rad: heapless::Vec<f64, MAX_TENDONS_PER_SEGMENT>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    actuator: Option<Actuator>,
    #[serde(
        default,
        skip_serializing_if = "heapless::Vec::is_empty",
        deserialize_with = "at_most"
    )]
    tendons: heapless::Vec<Tendon, MAX_TENDONS_PER_SEGMENT>,
    #[serde(default)]
    mass_g: f64,
    #[serde(default, skip_serializing_if = "is_zero")]
    end_mass_g: f64,
    #[serde(
        default,
        skip_serializing_if = "heapless::Vec::is_empty",
        deserialize_with = "at_most"
    )]
    point_masses: heapless::Vec<PointMass, MAX_POINT_MASSES>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    backbone: Option<BackboneDescription>,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl TryFrom<RobotFile> for RobotDescription {
    type Error = Error;

    fn try_from(file: RobotFile) -> Result<Self, Error> {
        let mut segments = heapless::Vec::new();
        let mut robot_wide_used = false;
        for (index, s) in file.segments.into_iter().enumerate() {
            let bad = |reason| Error::RobotFile {
                segment: Some(index),
                reason,
            };
            let tendons = match (s.hole_angles_rad.is_empty(), s.tendons.is_empty()) {
                (false, false) => {
                    return Err(bad(
                        "give either 'hole_angles_rad' (every tendon on one actuator) or 'tendons', not both",
                    ));
                }
                (false, true) => {
                    robot_wide_used |= s.actuator.is_none();
                    let actuator = s.actuator.or(file.actuator).ok_or(bad(
                        "'hole_angles_rad' needs an 'actuator': the segment's, or the robot's [actuator]",
                    ))?;
                    s.hole_angles_rad
                        .iter()
                        .map(|&hole_angle_rad| Tendon::new(hole_angle_rad, actuator))
                        .collect()
                }
                (true, _) if s.actuator.is_some() => {
                    return Err(bad(
                        "a segment's 'actuator' goes with 'hole_angles_rad' (each of 'tendons' has its own)",
                    ));
                }
                (true, _) => s.tendons,
            };
            // Capacity: the file has at most MAX_SEGMENTS segments.
            let _ = segments.push(Segment {
                length_mm: s.length_mm,
                tendon_radius_mm: s.tendon_radius_mm,
                bend_limit_rad: s.bend_limit_rad,
                tendons,
                mass_g: s.mass_g,
                end_mass_g: s.end_mass_g,
                point_masses: s.point_masses,
                backbone: s.backbone,
            });
        }
        // A robot-wide actuator that no segment uses is a mistake, not a default.
        if file.actuator.is_some() && !robot_wide_used {
            return Err(Error::RobotFile {
                segment: None,
                reason: "[actuator] is for segments given by 'hole_angles_rad' without their own 'actuator', and there are none",
            });
        }
        Ok(Self {
            segments,
            convention: file.convention,
            coupling: file.coupling,
            backbone: file.backbone,
            damping: file.damping,
        })
    }
}

/// The actuator every tendon of `s` has, when they share one and carry nothing else of
/// their own (no stiffness, no rated load, no friction): then its hole angles say it all.
fn shared_actuator(s: &Segment) -> Option<Actuator> {
    let first = s.tendons.first()?.actuator;
    s.tendons
        .iter()
        .all(|t| {
            t.actuator == first
                && t.stiffness_n.is_none()
                && t.max_tension_n.is_none()
                && t.friction_coefficient == 0.0
        })
        .then_some(first)
}

impl From<RobotDescription> for RobotFile {
    fn from(d: RobotDescription) -> Self {
        let shared: heapless::Vec<Option<Actuator>, MAX_SEGMENTS> =
            d.segments.iter().map(shared_actuator).collect();
        // One actuator for the whole robot when every segment's tendons share the same.
        let robot_wide = match shared.first() {
            Some(Some(first)) if shared.iter().all(|a| *a == Some(*first)) => Some(*first),
            _ => None,
        };
        let segments = d
            .segments
            .into_iter()
            .zip(shared)
            .map(|(s, actuator)| {
                let (hole_angles_rad, tendons, actuator) = match actuator {
                    Some(a) => (
                        s.tendons.iter().map(|t| t.hole_angle_rad).collect(),
                        heapless::Vec::new(),
                        (robot_wide != Some(a)).then_some(a),
                    ),
                    None => (heapless::Vec::new(), s.tendons, None),
                };
                SegmentFile {
                    length_mm: s.length_mm,
                    tendon_radius_mm: s.tendon_radius_mm,
                    bend_limit_rad: s.bend_limit_rad,
                    hole_angles_rad,
                    actuator,
                    tendons,
                    mass_g: s.mass_g,
                    end_mass_g: s.end_mass_g,
                    point_masses: s.point_masses,
                    backbone: s.backbone,
                }
            })
            .collect();
        Self {
            segments,
            convention: d.convention,
            coupling: d.coupling,
            actuator: robot_wide,
            backbone: d.backbone,
            damping: d.damping,
        }
    }
}

/// Reads a robot file's segment list, refusing an empty one or one longer than
/// [`MAX_SEGMENTS`] with the count (the rest of the list is read only to count it).
fn segments_in_range<'de, D: serde::Deserializer<'de>, T: serde::Deserialize<'de>>(
    deserializer: D,
) -> Result<heapless::Vec<T, MAX_SEGMENTS>, D::Error> {
    struct Segments<T>(core::marker::PhantomData<T>);
    impl<'de, T: serde::Deserialize<'de>> serde::de::Visitor<'de> for Segments<T> {
        type Value = heapless::Vec<T, MAX_SEGMENTS>;

        fn expecting(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
            write!(f, "a list of 1 to {MAX_SEGMENTS} segments")
        }

        fn visit_seq<A: serde::de::SeqAccess<'de>>(
            self,
            mut seq: A,
        ) -> Result<Self::Value, A::Error> {
            let mut segments = heapless::Vec::new();
            let mut found = 0;
            while found < MAX_SEGMENTS {
                match seq.next_element::<T>()? {
                    Some(s) => {
                        let _ = segments.push(s);
                        found += 1;
                    }
                    None => break,
                }
            }
            if found == MAX_SEGMENTS {
                while seq.next_element::<serde::de::IgnoredAny>()?.is_some() {
                    found += 1;
                }
            }
            if found == 0 || found > MAX_SEGMENTS {
                let e = Error::SegmentsOutOfRange {
                    found,
                    max: MAX_SEGMENTS,
                };
                return Err(serde::de::Error::custom(e));
            }
            Ok(segments)
        }
    }
    deserializer.deserialize_seq(Segments(core::marker::PhantomData))
}
