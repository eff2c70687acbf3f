//! Streaming a whole trajectory to a board on a schedule: every row is checked and encoded
//! before the first byte is sent.

use std::time::{Duration, Instant};

use crate::link::Transport;
use crate::text::G;
use crate::{Board, Error, Result};

/// The longest schedule [`Board::play`] keeps (s): a day. Longer is refused as a likely unit
/// mistake (and would not fit the clock's arithmetic for absurd values such as 1e20 s).
pub const MAX_SCHEDULE_S: f64 = 86_400.0;

/// How often stop is checked while waiting for the next row (ms).
const STOP_POLL_MS: u64 = 20;

/// When each row of a stream is sent.
#[derive(Clone, Debug, PartialEq)]
pub enum Timing {
    /// One row every this many seconds, the first at once.
    Every(f64),
    /// Row k at `times_s[k]` seconds from the start (non-decreasing, the first ≥ 0).
    At(Vec<f64>),
}

impl Timing {
    /// The send time of every row (s from the start), checked: finite, non-negative,
    /// non-decreasing, within [`MAX_SCHEDULE_S`], one time per row.
    pub fn times_s(&self, rows: usize) -> Result<Vec<f64>> {
        let bad = |m: String| Err(Error::Timing(m));
        let times: Vec<f64> = match self {
            Self::Every(dt) => {
                if !(dt.is_finite() && *dt > 0.0) {
                    return bad(format!("dt: must be finite and > 0 (s), got {}", G(*dt)));
                }
                (0..rows).map(|k| k as f64 * dt).collect()
            }
            Self::At(t) => {
                if t.len() != rows {
                    return bad(format!("{} times for {rows} rows", t.len()));
                }
                if let Some((k, v)) = t
                    .iter()
                    .enumerate()
                    .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
                {
                    return bad(format!(
                        "t_s: row {k}: {} s is not a finite time >= 0",
                        G(*v)
                    ));
                }
                if let Some(k) = t.windows(2).position(|w| w[1] < w[0]) {
                    return bad(format!(
                        "t_s: row {}: {} s is before the row above it ({} s)",
                        k + 1,
                        G(t[k + 1]),
                        G(t[k])
                    ));
                }
                t.clone()
            }
        };
        if let Some(&last) = times.last().filter(|l| **l > MAX_SCHEDULE_S) {
            let what = match self {
                Self::Every(_) => "dt",
                Self::At(_) => "t_s",
            };
            return bad(format!(
                "{what}: the schedule lasts {} s, longer than the {} s allowed",
                G(last),
                G(MAX_SCHEDULE_S)
            ));
        }
        Ok(times)
    }
}

/// How a stream ended.
#[derive(Clone, Debug, PartialEq)]
pub struct PlayReport {
    /// Points sent, from the first.
    pub sent: usize,
    /// True when `stop` answered true before the end: nothing was sent after it.
    pub stopped: bool,
}

impl<T: Transport> Board<T> {
    /// Sends rows of servo angles (deg, robot tendon order) on a fixed schedule (lateness
    /// does not accumulate). With `wait_for_motion`, waits after the last row until the board
    /// reports no motion.
    ///
    /// Before anything is sent, the schedule and **every** row are checked (count, every
    /// channel's calibrated range, the protocol's limits) and encoded: one bad value anywhere
    /// and nothing is sent, with an [`Error::InRow`] naming the row.
    ///
    /// `stop` is asked before each row and every few milliseconds while waiting (e.g. a Ctrl-C
    /// flag, or a binding's signal check); when it answers true the stream ends before the
    /// next row. An error ends it at once. Either way the board holds the last row it was
    /// sent, whole.
    pub fn play(
        &mut self,
        rows: &[Vec<f64>],
        timing: &Timing,
        wait_for_motion: bool,
        stop: &mut dyn FnMut() -> bool,
    ) -> Result<PlayReport> {
        let times = timing.times_s(rows.len())?;
        let encoded = rows
            .iter()
            .enumerate()
            .map(|(row, angles)| {
                self.encode_angles(angles).map_err(|e| Error::InRow {
                    row,
                    error: Box::new(e),
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let start = Instant::now();
        let stopped = |sent| PlayReport {
            sent,
            stopped: true,
        };
        for (k, (bytes, t)) in encoded.iter().zip(&times).enumerate() {
            // Checked above: 0 <= t <= MAX_SCHEDULE_S, so the conversion cannot fail.
            let due = start + Duration::from_secs_f64(*t);
            loop {
                if stop() {
                    return Ok(stopped(k));
                }
                let Some(wait) = due.checked_duration_since(Instant::now()) else {
                    break;
                };
                std::thread::sleep(wait.min(Duration::from_millis(STOP_POLL_MS)));
            }
            self.send_encoded(bytes).map_err(|e| Error::InRow {
                row: k,
                error: Box::new(e),
            })?;
        }
        if wait_for_motion {
            while self.moving()? {
                if stop() {
                    return Ok(stopped(rows.len()));
                }
                std::thread::sleep(Duration::from_millis(10));
            }
        }
        Ok(PlayReport {
            sent: rows.len(),
            stopped: false,
        })
    }
}
