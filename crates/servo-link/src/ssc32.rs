//! The Lynxmotion SSC-32 / SSC-32U ASCII protocol (user's manual): group moves and queries.
//! No checksum and no acknowledgement: only the queries answer.

use core::fmt::Write as _;

use crate::{Error, Result};

/// Highest channel of the SSC-32.
pub const MAX_CHANNEL: u8 = 31;
/// The pulse range the board accepts (µs).
pub const PULSE_RANGE_US: (u16, u16) = (500, 2500);

/// One servo of a group move: channel, pulse width (µs), optional speed (µs/s).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Move {
    /// Channel 0–31.
    pub channel: u8,
    /// Pulse width (µs), 500–2500.
    pub pulse_us: u16,
    /// Speed limit of this servo (µs per second).
    pub speed_us_per_s: Option<u32>,
}

/// A group move: every servo starts and ends together, in `time_ms` when given.
///
/// # Examples
/// ```
/// use servo_link::ssc32::{group_move, Move};
/// let moves = [Move { channel: 0, pulse_us: 1500, speed_us_per_s: None }, Move { channel: 1, pulse_us: 1600, speed_us_per_s: None }];
/// assert_eq!(group_move(&moves, Some(1000))?, b"#0P1500#1P1600T1000\r");
/// # Ok::<(), servo_link::Error>(())
/// ```
pub fn group_move(moves: &[Move], time_ms: Option<u32>) -> Result<Vec<u8>> {
    let mut s = String::new();
    for m in moves {
        if m.channel > MAX_CHANNEL {
            return Err(Error::BadChannel {
                channel: m.channel,
                max: MAX_CHANNEL,
            });
        }
        if !(PULSE_RANGE_US.0..=PULSE_RANGE_US.1).contains(&m.pulse_us) {
            return Err(Error::PulseOutOfRange {
                channel: m.channel,
                pulse_us: f64::from(m.pulse_us),
                min_us: f64::from(PULSE_RANGE_US.0),
                max_us: f64::from(PULSE_RANGE_US.1),
            });
        }
        let _ = write!(s, "#{}P{}", m.channel, m.pulse_us);
        if let Some(speed) = m.speed_us_per_s {
            let _ = write!(s, "S{speed}");
        }
    }
    if let Some(t) = time_ms {
        let _ = write!(s, "T{t}");
    }
    s.push('\r');
    Ok(s.into_bytes())
}

/// The movement query `Q`: the board answers `.` when done, `+` while moving.
pub const QUERY_MOVING: &[u8] = b"Q\r";

/// The pulse-width query for `channels`: `QP0QP1...\r`, answered with one byte per channel.
pub fn query_pulses(channels: &[u8]) -> Result<Vec<u8>> {
    let mut s = String::new();
    for &c in channels {
        if c > MAX_CHANNEL {
            return Err(Error::BadChannel {
                channel: c,
                max: MAX_CHANNEL,
            });
        }
        let _ = write!(s, "QP{c}");
    }
    s.push('\r');
    Ok(s.into_bytes())
}

/// The answer to `Q`: true while moving.
pub fn decode_moving(reply: &[u8]) -> Result<bool> {
    match reply {
        [b'.'] => Ok(false),
        [b'+'] => Ok(true),
        [b] => Err(Error::Garbage { byte: *b }),
        _ => Err(Error::ShortReply {
            expected: 1,
            got: reply.len(),
        }),
    }
}

/// The answer to `QP`: pulse widths (µs), one byte per channel holding pulse / 10 (0 for a
/// channel that sends no pulses). A reply of the wrong length, or a byte that stands for a
/// pulse outside the board's 500–2500 µs, is an error: the line is out of step.
pub fn decode_pulses(reply: &[u8], channels: usize) -> Result<Vec<u16>> {
    if reply.len() < channels {
        return Err(Error::ShortReply {
            expected: channels,
            got: reply.len(),
        });
    }
    if let Some(&extra) = reply.get(channels) {
        return Err(Error::Garbage { byte: extra });
    }
    let range = (PULSE_RANGE_US.0 / 10)..=(PULSE_RANGE_US.1 / 10);
    reply
        .iter()
        .map(|&b| match b {
            0 => Ok(0),
            b if range.contains(&u16::from(b)) => Ok(u16::from(b) * 10),
            b => Err(Error::Garbage { byte: b }),
        })
        .collect()
}
