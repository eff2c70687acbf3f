#![doc = include_str!("../README.md")]
#![no_std]
#![forbid(unsafe_code)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(feature = "std")]
extern crate std;

mod arc;
mod closed_form;
mod config;
mod error;
mod ik;
mod kinematics;
mod robot;
mod sampling;
mod tendons;
mod text;
mod trajectory;

pub use config::{Bend, Config, MAX_ANGLE_RAD};
pub use error::Error;
pub use ik::{IkOptions, IkResult, IkStatus, PaperOptions, TOLERANCE_BAND_PER_REACH};
pub use kinematics::{BendingVectors, DiskFrames, Jacobian};
pub use robot::{
    Actuator, Convention, Coupling, MAX_SEGMENTS, MAX_TENDONS, MAX_TENDONS_PER_SEGMENT, Robot,
    RobotDescription, Segment, ServoDirection, Tendon, TendonValues,
};
pub use sampling::RandomConfigs;
pub use tendons::TendonFit;
pub use text::G;
pub use trajectory::{MAX_COORDINATE_MM, Solver, TrajectorySolver, circle, line, polyline};
#[cfg(feature = "std")]
pub use trajectory::{
    MG996R_SPEED_DEG_PER_S, ServoSchedule, Steps, TrajectorySolution, on_threads,
};

/// The nalgebra this crate is built on, so that users get the same version.
pub use nalgebra;

/// The repository README's examples, run as doctests (not part of the packaged crate).
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct RepositoryReadme;
