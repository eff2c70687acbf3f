//! The Pololu Maestro serial protocols (user's guide 0J40, "Serial Servo Commands"): encoders
//! and decoders as pure functions over bytes.
//!
//! Targets, speeds and accelerations are 14-bit numbers sent as two 7-bit data bytes
//! `lo = v & 0x7F, hi = (v >> 7) & 0x7F`; targets are in quarter-microseconds.

use crate::{Error, Result, crc7};

/// The largest 14-bit value a command carries (a target of 4095.75 µs in quarter-µs).
pub const MAX_WORD: u16 = 0x3FFF;

/// The default device number of a Maestro in the Pololu protocol.
pub const DEFAULT_DEVICE: u8 = 12;

/// How commands are framed on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Framing {
    /// The command byte (MSB set), then data: for one board on the line.
    Compact,
    /// `0xAA, device, command & 0x7F`, then data: boards share a line by device number.
    Pololu {
        /// Device number, 0–127 (factory default 12).
        device: u8,
    },
}

/// Maestro models: how many channels they have and whether they take Set Multiple Targets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Model {
    /// Micro Maestro 6: 6 channels, no Set Multiple Targets.
    Micro6,
    /// Mini Maestro 12.
    Mini12,
    /// Mini Maestro 18.
    Mini18,
    /// Mini Maestro 24.
    Mini24,
}

impl Model {
    /// Number of channels.
    pub fn channels(self) -> u8 {
        match self {
            Self::Micro6 => 6,
            Self::Mini12 => 12,
            Self::Mini18 => 18,
            Self::Mini24 => 24,
        }
    }

    /// Every model, by its name.
    pub const ALL: [(&'static str, Self); 4] = [
        ("micro6", Self::Micro6),
        ("mini12", Self::Mini12),
        ("mini18", Self::Mini18),
        ("mini24", Self::Mini24),
    ];

    /// The model's name as the command line and the Python binding spell it.
    pub fn as_str(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(_, m)| *m == self)
            .map_or("mini12", |(n, _)| n)
    }

    /// True when the model understands Set Multiple Targets (the Mini Maestros).
    pub fn supports_multiple_targets(self) -> bool {
        !matches!(self, Self::Micro6)
    }
}

impl core::str::FromStr for Model {
    type Err = String;

    /// `micro6`, `mini12`, `mini18` or `mini24`.
    fn from_str(name: &str) -> core::result::Result<Self, String> {
        Self::ALL
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, m)| *m)
            .ok_or_else(|| {
                format!(
                    "unknown Maestro model '{name}' (expected micro6, mini12, mini18 or mini24)"
                )
            })
    }
}

/// One Maestro command.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Command {
    /// Set Target (0x84): a pulse width in quarter-µs (0 stops the pulses).
    SetTarget {
        /// Channel.
        channel: u8,
        /// Target (quarter-µs).
        target_qus: u16,
    },
    /// Set Multiple Targets (0x9F): consecutive channels from `first`.
    SetMultipleTargets {
        /// First channel.
        first: u8,
        /// Targets (quarter-µs), one per channel from `first` on.
        targets_qus: Vec<u16>,
    },
    /// Set Speed (0x87): units of 0.25 µs per 10 ms (0 = unlimited).
    SetSpeed {
        /// Channel.
        channel: u8,
        /// Speed limit.
        speed: u16,
    },
    /// Set Acceleration (0x89): units of 0.25 µs per 10 ms per 80 ms (0 = unlimited).
    SetAcceleration {
        /// Channel.
        channel: u8,
        /// Acceleration limit.
        acceleration: u16,
    },
    /// Get Position (0x90): answers 2 bytes, little-endian quarter-µs.
    GetPosition {
        /// Channel.
        channel: u8,
    },
    /// Get Moving State (0x93): answers 1 byte, 1 while any servo moves.
    GetMovingState,
    /// Get Errors (0xA1): answers 2 bytes, little-endian flags; reading clears them.
    GetErrors,
    /// Go Home (0xA2): every channel to its home setting.
    GoHome,
}

impl Command {
    /// The command byte (MSB set).
    pub fn code(&self) -> u8 {
        match self {
            Self::SetTarget { .. } => 0x84,
            Self::SetMultipleTargets { .. } => 0x9F,
            Self::SetSpeed { .. } => 0x87,
            Self::SetAcceleration { .. } => 0x89,
            Self::GetPosition { .. } => 0x90,
            Self::GetMovingState => 0x93,
            Self::GetErrors => 0xA1,
            Self::GoHome => 0xA2,
        }
    }

    /// Bytes the board answers with.
    pub fn reply_len(&self) -> usize {
        match self {
            Self::GetPosition { .. } | Self::GetErrors => 2,
            Self::GetMovingState => 1,
            _ => 0,
        }
    }

    /// True when sending it twice does what sending it once does (safe to retry): the
    /// queries, except Get Errors, whose reading clears the register (a retry would answer
    /// "no errors" for errors the lost reply carried).
    pub fn repeat_safe(&self) -> bool {
        matches!(self, Self::GetPosition { .. } | Self::GetMovingState)
    }

    fn data(&self, out: &mut Vec<u8>) -> Result<()> {
        let channel = |c: u8| {
            if c < 0x80 {
                Ok(c)
            } else {
                Err(Error::BadChannel {
                    channel: c,
                    max: 127,
                })
            }
        };
        let push = |out: &mut Vec<u8>, v: u16| {
            out.push((v & 0x7F) as u8);
            out.push(((v >> 7) & 0x7F) as u8);
        };
        let target = |out: &mut Vec<u8>, channel: u8, v: u16| -> Result<()> {
            if v > MAX_WORD {
                return Err(Error::PulseOutOfRange {
                    channel,
                    pulse_us: f64::from(v) / 4.0,
                    min_us: 0.0,
                    max_us: f64::from(MAX_WORD) / 4.0,
                });
            }
            push(out, v);
            Ok(())
        };
        let limit = |out: &mut Vec<u8>, channel: u8, what, value: u16| -> Result<()> {
            if value > MAX_WORD {
                return Err(Error::LimitOutOfRange {
                    channel,
                    what,
                    value,
                    max: MAX_WORD,
                });
            }
            push(out, value);
            Ok(())
        };
        match self {
            Self::SetTarget {
                channel: c,
                target_qus: v,
            } => {
                out.push(channel(*c)?);
                target(out, *c, *v)?;
            }
            Self::SetSpeed {
                channel: c,
                speed: v,
            } => {
                out.push(channel(*c)?);
                limit(out, *c, "speed", *v)?;
            }
            Self::SetAcceleration {
                channel: c,
                acceleration: v,
            } => {
                out.push(channel(*c)?);
                limit(out, *c, "acceleration", *v)?;
            }
            Self::SetMultipleTargets { first, targets_qus } => {
                let first = channel(*first)?;
                let max = 0x80 - usize::from(first);
                let count = targets_qus.len();
                if !(1..=max).contains(&count) {
                    return Err(Error::TargetCount { first, count, max });
                }
                out.push(count as u8); // at most 128
                out.push(first);
                for (v, c) in targets_qus.iter().zip(first..) {
                    target(out, c, *v)?;
                }
            }
            Self::GetPosition { channel: c } => out.push(channel(*c)?),
            Self::GetMovingState | Self::GetErrors | Self::GoHome => {}
        }
        Ok(())
    }
}

/// The bytes of `command` in `framing`, with the CRC-7 byte appended when `crc` is on (the
/// board must then have "Enable CRC" set).
///
/// # Examples
/// ```
/// use servo_link::maestro::{encode, Command, Framing};
/// let set = Command::SetTarget { channel: 2, target_qus: 6000 }; // 1500 µs
/// assert_eq!(encode(&set, Framing::Compact, false)?, [0x84, 0x02, 0x70, 0x2E]);
/// assert_eq!(encode(&set, Framing::Pololu { device: 12 }, false)?, [0xAA, 0x0C, 0x04, 0x02, 0x70, 0x2E]);
/// # Ok::<(), servo_link::Error>(())
/// ```
pub fn encode(command: &Command, framing: Framing, crc: bool) -> Result<Vec<u8>> {
    let mut out = Vec::with_capacity(8);
    match framing {
        Framing::Compact => out.push(command.code()),
        Framing::Pololu { device } => {
            if device > 0x7F {
                return Err(Error::BadDevice { device });
            }
            out.extend_from_slice(&[0xAA, device, command.code() & 0x7F]);
        }
    }
    command.data(&mut out)?;
    if crc {
        out.push(crc7(&out));
    }
    Ok(out)
}

/// A pulse width (µs) as a Maestro target (quarter-µs, rounded), for pulses in 0–4095.75 µs.
pub fn quarter_us(channel: u8, pulse_us: f64) -> Result<u16> {
    let q = (pulse_us * 4.0).round();
    if !(0.0..=16383.0).contains(&q) {
        return Err(Error::PulseOutOfRange {
            channel,
            pulse_us,
            min_us: 0.0,
            max_us: 4095.75,
        });
    }
    Ok(q as u16)
}

fn two_bytes(reply: &[u8]) -> Result<u16> {
    match reply {
        [lo, hi] => Ok(u16::from_le_bytes([*lo, *hi])),
        _ => Err(Error::ShortReply {
            expected: 2,
            got: reply.len(),
        }),
    }
}

/// The answer to Get Position: the pulse width (quarter-µs). A value no Maestro can hold
/// (above 4095.75 µs: a stray or late byte shifted the reply) is [`Error::Garbage`].
pub fn decode_position(reply: &[u8]) -> Result<u16> {
    let v = two_bytes(reply)?;
    if v > MAX_WORD {
        return Err(Error::Garbage { byte: reply[1] });
    }
    Ok(v)
}

/// The answer to Get Moving State: true while any servo is still moving.
pub fn decode_moving(reply: &[u8]) -> Result<bool> {
    match reply {
        [0] => Ok(false),
        [1] => Ok(true),
        [b] => Err(Error::Garbage { byte: *b }),
        _ => Err(Error::ShortReply {
            expected: 1,
            got: reply.len(),
        }),
    }
}

/// The Maestro's error register, from Get Errors.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct ErrorFlags(pub u16);

impl ErrorFlags {
    /// Bit names, bit 0 first (user's guide, "Errors").
    pub const NAMES: [&'static str; 9] = [
        "serial signal error",
        "serial overrun error",
        "serial RX buffer full",
        "serial CRC error",
        "serial protocol error",
        "serial timeout error",
        "script stack error",
        "script call stack error",
        "script program counter error",
    ];

    /// True when no flag is set.
    pub fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The names of the flags that are set.
    pub fn names(self) -> impl Iterator<Item = &'static str> {
        Self::NAMES
            .iter()
            .enumerate()
            .filter(move |(i, _)| self.0 & (1 << i) != 0)
            .map(|(_, n)| *n)
    }
}

/// The answer to Get Errors.
pub fn decode_errors(reply: &[u8]) -> Result<ErrorFlags> {
    two_bytes(reply).map(ErrorFlags)
}

/// The commands that set `targets_qus` on consecutive channels from `first`: one Set Multiple
/// Targets where the model takes it, else one Set Target per channel.
pub fn set_targets(model: Model, first: u8, targets_qus: &[u16]) -> Result<Vec<Command>> {
    let last = usize::from(first) + targets_qus.len();
    if last > usize::from(model.channels()) {
        return Err(Error::BadChannel {
            channel: u8::try_from(last - 1).unwrap_or(u8::MAX),
            max: model.channels() - 1,
        });
    }
    if model.supports_multiple_targets() && targets_qus.len() > 1 {
        return Ok(vec![Command::SetMultipleTargets {
            first,
            targets_qus: targets_qus.to_vec(),
        }]);
    }
    Ok(targets_qus
        .iter()
        .zip(first..)
        .map(|(&target_qus, channel)| Command::SetTarget {
            channel,
            target_qus,
        })
        .collect())
}
