//! Streaming a solved trajectory to a board at a fixed period.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crate::link::Transport;
use crate::{Board, Result};

/// How a stream ended.
#[derive(Clone, Debug, PartialEq)]
pub struct PlayReport {
    /// Points sent, from the first.
    pub sent: usize,
    /// True when `stop` was raised before the end: nothing was sent after it.
    pub stopped: bool,
}

impl<T: Transport> Board<T> {
    /// Sends one row of servo angles (deg, robot tendon order) every `period`, on a fixed
    /// schedule (lateness does not accumulate). Every row is range-checked before it is sent.
    /// With `wait_for_motion`, waits after the last row until the board reports no motion.
    ///
    /// Raising `stop` (e.g. from a Ctrl-C handler) ends the stream before the next row; an
    /// error ends it at once. Either way the board holds the last row it was sent: a defined
    /// state, with no half-sent row (each row is checked whole before any byte goes out).
    pub fn play(
        &mut self,
        rows: &[Vec<f64>],
        period: Duration,
        wait_for_motion: bool,
        stop: &AtomicBool,
    ) -> Result<PlayReport> {
        let start = Instant::now();
        for (k, row) in rows.iter().enumerate() {
            if stop.load(Ordering::SeqCst) {
                return Ok(PlayReport {
                    sent: k,
                    stopped: true,
                });
            }
            let due = start + period * u32::try_from(k).unwrap_or(u32::MAX);
            if let Some(wait) = due.checked_duration_since(Instant::now()) {
                std::thread::sleep(wait);
            }
            self.set_angles(row)?;
        }
        if wait_for_motion {
            while self.moving()? {
                if stop.load(Ordering::SeqCst) {
                    return Ok(PlayReport {
                        sent: rows.len(),
                        stopped: true,
                    });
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
