//! The segment count at run time. The core's types carry it in their type (`Robot<N>`,
//! `TipController<N>`, `SimulatedRobot<N>`); a Python object holds one of them whatever the
//! count, as one variant per count of [`PerSegments`]. `dispatch!` runs code on whichever it
//! is; `map_segments!` builds the same count's value of another family from it.

use contikin::{Error, MAX_SEGMENTS, Robot, RobotDescription, TipController};
use servo_link::plant::SimulatedRobot;

/// A type with the segment count as its parameter: `Of<N>` for each count.
pub trait Family {
    type Of<const N: usize>;
}

/// One value of a [`Family`], of 1 to [`MAX_SEGMENTS`] segments.
#[allow(clippy::large_enum_variant)] // one per Python object: size does not matter
pub enum PerSegments<F: Family> {
    S1(F::Of<1>),
    S2(F::Of<2>),
    S3(F::Of<3>),
    S4(F::Of<4>),
}

/// Runs `$body` with `$x` bound to the value of whichever segment count it has.
macro_rules! dispatch_impl {
    ($any:expr, $x:ident => $body:expr) => {
        match $any {
            $crate::segments::PerSegments::S1($x) => $body,
            $crate::segments::PerSegments::S2($x) => $body,
            $crate::segments::PerSegments::S3($x) => $body,
            $crate::segments::PerSegments::S4($x) => $body,
        }
    };
}

/// The value `$body` of the same segment count as `$any` (in another family), `$x` bound to
/// `$any`'s.
macro_rules! map_segments_impl {
    ($any:expr, $x:ident => $body:expr) => {
        match $any {
            $crate::segments::PerSegments::S1($x) => $crate::segments::PerSegments::S1($body),
            $crate::segments::PerSegments::S2($x) => $crate::segments::PerSegments::S2($body),
            $crate::segments::PerSegments::S3($x) => $crate::segments::PerSegments::S3($body),
            $crate::segments::PerSegments::S4($x) => $crate::segments::PerSegments::S4($body),
        }
    };
}

pub(crate) use dispatch_impl as dispatch;
pub(crate) use map_segments_impl as map_segments;

/// Robots: [`AnyRobot`].
pub struct Robots;
impl Family for Robots {
    type Of<const N: usize> = Robot<N>;
}

/// Tip controllers (on the named model).
pub struct Controllers;
impl Family for Controllers {
    type Of<const N: usize> = TipController<N>;
}

/// Simulated robots.
pub struct Simulated;
impl Family for Simulated {
    type Of<const N: usize> = SimulatedRobot<N>;
}

/// A robot of 1 to [`MAX_SEGMENTS`] segments.
pub type AnyRobot = PerSegments<Robots>;

impl Clone for AnyRobot {
    fn clone(&self) -> Self {
        map_segments!(self, r => r.clone())
    }
}

impl core::fmt::Debug for AnyRobot {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        dispatch!(self, r => r.fmt(f))
    }
}

impl AnyRobot {
    pub fn from_description(d: RobotDescription) -> Result<Self, Error> {
        Ok(match d.segments.len() {
            1 => Self::S1(d.try_into()?),
            2 => Self::S2(d.try_into()?),
            3 => Self::S3(d.try_into()?),
            4 => Self::S4(d.try_into()?),
            found => {
                return Err(Error::SegmentsOutOfRange {
                    found,
                    max: MAX_SEGMENTS,
                });
            }
        })
    }

    pub fn description(&self) -> RobotDescription {
        dispatch!(self, r => r.clone().into())
    }
}

// One variant per segment count the core allows.
const _: () = assert!(MAX_SEGMENTS == 4, "PerSegments has variants S1..S4");
