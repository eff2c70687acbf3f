//! The crate's error type.

/// What can go wrong between computed angles and a servo board.
#[non_exhaustive]
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Error {
    /// An angle outside a channel's calibrated range: refused, nothing was sent.
    #[error(
        "channel {channel}: {angle_deg} deg is outside the calibrated range [{min_deg}, {max_deg}] deg"
    )]
    AngleOutOfRange {
        /// Board channel.
        channel: u8,
        /// The angle asked for (deg).
        angle_deg: f64,
        /// Smallest calibrated angle (deg).
        min_deg: f64,
        /// Largest calibrated angle (deg).
        max_deg: f64,
    },
    /// A pulse width outside what the protocol can carry or the channel allows.
    #[error("channel {channel}: pulse {pulse_us} us is outside [{min_us}, {max_us}] us")]
    PulseOutOfRange {
        /// Board channel.
        channel: u8,
        /// The pulse width asked for (µs).
        pulse_us: f64,
        /// Smallest allowed (µs).
        min_us: f64,
        /// Largest allowed (µs).
        max_us: f64,
    },
    /// A calibration that cannot be used.
    #[error("channel {channel}: invalid calibration: {reason}")]
    InvalidCalibration {
        /// Board channel.
        channel: u8,
        /// What is wrong.
        reason: &'static str,
    },
    /// A channel number the protocol cannot address.
    #[error("channel {channel} is not addressable (at most {max})")]
    BadChannel {
        /// The channel asked for.
        channel: u8,
        /// The largest channel.
        max: u8,
    },
    /// A reply that is shorter than the protocol says.
    #[error("short reply: expected {expected} bytes, got {got}")]
    ShortReply {
        /// Bytes expected.
        expected: usize,
        /// Bytes received.
        got: usize,
    },
    /// A reply byte that the protocol does not allow.
    #[error("unexpected reply byte 0x{byte:02X}")]
    Garbage {
        /// The byte.
        byte: u8,
    },
    /// No complete reply within the port's timeout.
    #[error("no reply within the timeout ({got} of {expected} bytes arrived)")]
    Timeout {
        /// Bytes expected.
        expected: usize,
        /// Bytes that arrived.
        got: usize,
    },
    /// The port failed (closed, unplugged, ...).
    #[error("serial port: {message}")]
    Io {
        /// The kind of failure.
        kind: std::io::ErrorKind,
        /// The operating system's description.
        message: String,
    },
    /// The number of angles does not match the channel map.
    #[error("expected {expected} angles, got {got}")]
    WrongCount {
        /// Number of mapped channels.
        expected: usize,
        /// Number of angles given.
        got: usize,
    },
}

/// The crate's result type.
pub type Result<T> = core::result::Result<T, Error>;

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Self::Io {
            kind: e.kind(),
            message: e.to_string(),
        }
    }
}
