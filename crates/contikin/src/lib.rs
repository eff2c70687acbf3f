#![doc = include_str!("../README.md")]
#![no_std]
#![forbid(unsafe_code)]
#![warn(clippy::std_instead_of_core, clippy::alloc_instead_of_core)]
#![cfg_attr(docsrs, feature(doc_cfg))]

#[cfg(feature = "std")]
extern crate std;

mod arc;
#[cfg(feature = "std")]
mod calibration;
mod closed_form;
mod config;
mod control;
mod dynamics;
mod error;
mod ik;
mod kinematics;
mod model;
#[cfg(feature = "std")]
mod parallel;
mod path;
mod robot;
#[cfg(feature = "serde")]
pub mod robot_file;
mod sampling;
#[cfg(feature = "std")]
mod schedule;
mod statics;
mod tendons;
mod text;
mod trajectory;

#[cfg(feature = "std")]
pub use calibration::{
    Calibration, CalibrationOptions, CalibrationStatus, FittedParameter, Group, Loss, calibrate,
    calibrate_with_progress,
};
pub use config::{Bend, Config, MAX_ANGLE_RAD};
#[allow(deprecated)]
pub use control::ControllerModel;
pub use control::{
    Command, ControllerOptions, Hold, JacobianSource, MAX_LATENCY_CYCLES, TipController,
};
#[cfg(feature = "std")]
pub use control::{ControlledRobot, Cycle, CycleState, Failure, Run, RunOptions, Stop, TipReading};
pub use dynamics::{
    Damping, DynamicsOptions, DynamicsState, MAX_DAMPING, MAX_DYNAMICS_STEPS, MIN_ALPHA,
    Simulation, Slot, till_tendon_pull_mm,
};
pub use error::{Error, ROBOT_WIDE};
pub use ik::{
    IkOptions, IkResult, IkSolver, IkStatus, PaperIk, PaperOptions, RobustIk, Solver,
    TOLERANCE_BAND_PER_REACH,
};
pub use kinematics::{BendingVectors, DiskFrames, Jacobian};
pub use model::{ConstantCurvature, LoadAware, LoadAwareWarm, Model, OutOfReach, TipModel};
#[cfg(feature = "std")]
pub use parallel::{CHUNK_POINTS, on_threads};
pub use path::{MAX_COORDINATE_MM, circle, line, polyline};
pub use robot::{
    Actuator, Convention, Coupling, MAX_POINT_MASSES, MAX_SEGMENTS, MAX_TENDONS,
    MAX_TENDONS_PER_SEGMENT, MG996R_SPEED_DEG_PER_S, MIN_PARAMETER, PointMass, Robot,
    RobotDescription, Segment, ServoDirection, Tendon, TendonFlags, TendonValues,
};
pub use sampling::RandomConfigs;
#[cfg(feature = "std")]
pub use schedule::{ServoSchedule, Steps, max_servo_step_deg};
pub use statics::{
    Backbone, BackboneDescription, ForwardStatics, FrictionState, InverseStatics,
    InverseStaticsOptions, InverseStaticsResult, Linearization, Loads, MAX_FRICTION_COEFFICIENT,
    MAX_PRETENSION_N, MAX_REVERSALS, MAX_STEPS_PER_SEGMENT, Rod, Stability, StaticsOptions,
    StaticsResult, StaticsStatus, Stiffness, TendonCommand, TensionGuard, TensionProfile,
    WarmSolver, WarmStart,
};
pub use tendons::TendonFit;
pub use text::{G, Outside};
#[cfg(feature = "std")]
pub use trajectory::TrajectorySolution;
pub use trajectory::{TrajectorySolver, Walk};

/// The nalgebra this crate is built on, so that users get the same version.
pub use nalgebra;

/// The repository README's examples, run as doctests (not part of the packaged crate).
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
struct RepositoryReadme;
