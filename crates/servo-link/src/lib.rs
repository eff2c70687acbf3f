//! Servo controller board protocols for contikin.
//!
//! Placeholder crate: the protocol encoders, calibration and simulated boards are tracked in
//! the servo-link issue and are not implemented yet.
#![no_std]
