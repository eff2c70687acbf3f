//! The crate's error type.

use crate::text::G;

/// What can go wrong between computed angles and a servo board.
#[non_exhaustive]
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Error {
    /// An angle outside a channel's calibrated range: refused, nothing was sent.
    #[error(
        "channel {channel}: {} deg is outside the calibrated range [{}, {}] deg",
        contikin::Outside(*.angle_deg, *.min_deg, *.max_deg),
        G(*.min_deg),
        G(*.max_deg)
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
    #[error(
        "channel {channel}: pulse {} us is outside [{}, {}] us",
        G(*.pulse_us),
        G(*.min_us),
        G(*.max_us)
    )]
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
    /// A Set Multiple Targets with no targets, or more than the channels from `first` on.
    #[error("Set Multiple Targets from channel {first}: {count} targets given, allowed 1..={max}")]
    TargetCount {
        /// The first channel.
        first: u8,
        /// Number of targets given.
        count: usize,
        /// Most targets from `first` (to channel 127).
        max: usize,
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
    #[error("expected {expected} angles (one per mapped channel), got {got}")]
    WrongCount {
        /// Number of mapped channels.
        expected: usize,
        /// Number of angles given.
        got: usize,
    },
    /// A Pololu-protocol device number above 127.
    #[error("device number {device} is not addressable (at most 127)")]
    BadDevice {
        /// The device number asked for.
        device: u8,
    },
    /// A speed or acceleration limit that does not fit the protocol's 14 bits.
    #[error("channel {channel}: {what} {value} is outside [0, {max}]")]
    LimitOutOfRange {
        /// Board channel.
        channel: u8,
        /// `"speed"` or `"acceleration"`.
        what: &'static str,
        /// The value asked for (protocol units).
        value: u16,
        /// Largest allowed.
        max: u16,
    },
    /// One row of a stream is wrong: nothing of the stream was sent.
    #[error("row {row}: {error}")]
    InRow {
        /// Index of the row (0 = first data row).
        row: usize,
        /// What is wrong with it.
        error: Box<Error>,
    },
    /// The board reported errors after a command (Maestro Get Errors).
    #[error(
        "the board reports: {names} (error register 0x{flags:04X}); is the protocol, baud rate or CRC setting right?"
    )]
    BoardErrors {
        /// The error register.
        flags: u16,
        /// The names of the flags set, comma-separated.
        names: String,
    },
    /// The board did not answer the check that follows every command: it may not speak the
    /// protocol the link was opened with.
    #[error(
        "no confirmation from the board after a command ({error}); is it an {protocol} board, on the right port and baud rate?"
    )]
    Unconfirmed {
        /// The protocol the command was sent in.
        protocol: &'static str,
        /// What the check got.
        error: Box<Error>,
    },
    /// A send schedule that cannot be kept: a period or time that is negative, not finite or
    /// too long, or times that go backwards.
    #[error("{0}")]
    Timing(String),
    /// A trajectory file that cannot be played as it is (columns, numbers, rows).
    #[error("{0}")]
    Table(String),
    /// A setting the board cannot take: a protocol or model name that names nothing known,
    /// or a Maestro setting for another board. Its kind says which; the message says why.
    #[error("{message}")]
    Setting {
        /// Which setting.
        kind: SettingKind,
        /// What is wrong with it.
        message: String,
    },
    /// A calibration file that cannot be read or parsed.
    #[error("{0}")]
    CalibrationFile(String),
    /// A robot that does not fit the board's channel map: another tendon count, or an
    /// actuator's servo range (what the kinematics may ask for) outside its channel's
    /// calibrated range (what the board sends).
    #[error("{0}")]
    RobotMismatch(String),
}

/// Which setting an [`Error::Setting`] is about.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SettingKind {
    /// The protocol name (`maestro`, `ssc32`).
    Protocol,
    /// The Maestro model name (`micro6`, `mini12`, `mini18`, `mini24`).
    Model,
    /// Speed or acceleration limits: Maestro only, one per mapped channel.
    Limits,
    /// A command in another board's protocol than the one the link was opened with.
    WrongBoard,
}

impl Error {
    /// An [`Error::Setting`] of `kind`.
    pub(crate) fn setting(kind: SettingKind, message: impl Into<String>) -> Self {
        Self::Setting {
            kind,
            message: message.into(),
        }
    }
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
