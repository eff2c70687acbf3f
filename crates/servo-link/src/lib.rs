#![doc = include_str!("../README.md")]
#![forbid(unsafe_code)]

mod board;
mod calibration;
mod crc7;
mod error;
pub mod link;
pub mod maestro;
#[cfg(feature = "plant")]
pub mod plant;
pub mod sim;
pub mod ssc32;
mod stream;
pub mod table;
pub mod text;

pub use board::{Board, Protocol};
pub use calibration::{CalibrationFile, ChannelCalibration, ChannelEntry, ChannelMap};
pub use crc7::crc7;
pub use error::{Error, Result, SettingKind};
pub use stream::{MAX_SCHEDULE_S, PlayReport, Timing};
pub use table::TrajectoryTable;
