//! A robot whose segment count is known only at run time: the Rust [`Robot`] has the count
//! in its type, so Python's robot is one variant per count, and `dispatch!` runs code on
//! whichever it is.

use contikin::{Error, MAX_SEGMENTS, Robot, RobotDescription};

/// A robot of 1 to [`MAX_SEGMENTS`] segments: the Rust type has the count in its type, so
/// it is kept as one variant per count.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one robot per Python object: size does not matter
pub enum AnyRobot {
    S1(Robot<1>),
    S2(Robot<2>),
    S3(Robot<3>),
    S4(Robot<4>),
}

/// Runs `$body` with `$r` bound to the robot of whichever segment count it has.
macro_rules! dispatch_impl {
    ($any:expr, $r:ident => $body:expr) => {
        match $any {
            AnyRobot::S1($r) => $body,
            AnyRobot::S2($r) => $body,
            AnyRobot::S3($r) => $body,
            AnyRobot::S4($r) => $body,
        }
    };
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

pub(crate) use dispatch_impl as dispatch;

// One variant per segment count the core allows.
const _: () = assert!(MAX_SEGMENTS == 4, "AnyRobot has variants S1..S4");
