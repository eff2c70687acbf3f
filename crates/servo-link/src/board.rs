//! Boards driven by servo angles: calibration applied, ranges enforced, replies checked.

use crate::link::{Transport, exchange};
use crate::maestro::{self, Command, ErrorFlags, Framing, Model};
use crate::ssc32;
use crate::{ChannelMap, Error, Result};

/// Which protocol a board speaks.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Protocol {
    /// Pololu Maestro, in the given framing, with or without CRC-7.
    Maestro {
        /// The board model (channel count, Set Multiple Targets).
        model: Model,
        /// Compact or Pololu framing.
        framing: Framing,
        /// Append CRC-7 bytes (the board must have CRC enabled).
        crc: bool,
    },
    /// Lynxmotion SSC-32 / SSC-32U.
    Ssc32 {
        /// Time each group move takes (ms), if any.
        move_time_ms: Option<u32>,
    },
}

/// A servo board on a link, with the robot's channel map.
pub struct Board<T: Transport> {
    link: T,
    protocol: Protocol,
    map: ChannelMap,
    /// Extra tries of a query that timed out or came back short.
    pub retries: u32,
}

impl<T: Transport> Board<T> {
    /// A board on `link`; the channel map is validated, and every channel must exist on it.
    pub fn new(link: T, protocol: Protocol, map: ChannelMap) -> Result<Self> {
        map.validate()?;
        let max = match protocol {
            Protocol::Maestro { model, .. } => model.channels() - 1,
            Protocol::Ssc32 { .. } => ssc32::MAX_CHANNEL,
        };
        if let Some(&(channel, _)) = map.channels.iter().find(|(c, _)| *c > max) {
            return Err(Error::BadChannel { channel, max });
        }
        Ok(Self {
            link,
            protocol,
            map,
            retries: 2,
        })
    }

    /// The link, for tests and for closing it.
    pub fn into_link(self) -> T {
        self.link
    }

    fn send(&mut self, bytes: &[u8]) -> Result<()> {
        exchange(&mut self.link, bytes, 0, false, 0).map(|_| ())
    }

    fn maestro(&mut self, command: &Command) -> Result<Vec<u8>> {
        let Protocol::Maestro { framing, crc, .. } = self.protocol else {
            unreachable!("only called for Maestro boards")
        };
        let bytes = maestro::encode(command, framing, crc)?;
        exchange(
            &mut self.link,
            &bytes,
            command.reply_len(),
            command.repeat_safe(),
            self.retries,
        )
    }

    /// Moves every mapped servo to its angle (deg, robot tendon order). All angles are checked
    /// against their calibration first: one out of range and nothing is sent.
    pub fn set_angles(&mut self, angles_deg: &[f64]) -> Result<()> {
        let pulses = self.map.pulses(angles_deg)?;
        match self.protocol {
            Protocol::Maestro { model, .. } => {
                let mut targets = Vec::with_capacity(pulses.len());
                for &(ch, us) in &pulses {
                    targets.push((ch, maestro::quarter_us(ch, us)?));
                }
                let consecutive = targets.windows(2).all(|w| w[1].0 == w[0].0 + 1);
                let commands = if consecutive && !targets.is_empty() {
                    let values: Vec<u16> = targets.iter().map(|t| t.1).collect();
                    maestro::set_targets(model, targets[0].0, &values)?
                } else {
                    targets
                        .iter()
                        .map(|&(channel, target_qus)| Command::SetTarget {
                            channel,
                            target_qus,
                        })
                        .collect()
                };
                for c in &commands {
                    self.maestro(c)?;
                }
                Ok(())
            }
            Protocol::Ssc32 { move_time_ms } => {
                let moves: Vec<ssc32::Move> = pulses
                    .iter()
                    .map(|&(channel, us)| ssc32::Move {
                        channel,
                        pulse_us: us.round() as u16,
                        speed_us_per_s: None,
                    })
                    .collect();
                let bytes = ssc32::group_move(&moves, move_time_ms)?;
                self.send(&bytes)
            }
        }
    }

    /// The pulse widths (µs) the board reports for the mapped channels, robot tendon order.
    pub fn pulses_us(&mut self) -> Result<Vec<f64>> {
        let channels: Vec<u8> = self.map.channels.iter().map(|c| c.0).collect();
        match self.protocol {
            Protocol::Maestro { .. } => channels
                .iter()
                .map(|&channel| {
                    let reply = self.maestro(&Command::GetPosition { channel })?;
                    Ok(f64::from(maestro::decode_position(&reply)?) / 4.0)
                })
                .collect(),
            Protocol::Ssc32 { .. } => {
                let request = ssc32::query_pulses(&channels)?;
                let reply = exchange(&mut self.link, &request, channels.len(), true, self.retries)?;
                Ok(ssc32::decode_pulses(&reply, channels.len())?
                    .into_iter()
                    .map(f64::from)
                    .collect())
            }
        }
    }

    /// The angles (deg) the reported pulses stand for, through each channel's calibration.
    pub fn angles_deg(&mut self) -> Result<Vec<f64>> {
        let pulses = self.pulses_us()?;
        Ok(self
            .map
            .channels
            .iter()
            .zip(pulses)
            .map(|((_, c), us)| c.angle_deg(us))
            .collect())
    }

    /// True while any servo is still moving.
    pub fn moving(&mut self) -> Result<bool> {
        match self.protocol {
            Protocol::Maestro { .. } => {
                maestro::decode_moving(&self.maestro(&Command::GetMovingState)?)
            }
            Protocol::Ssc32 { .. } => {
                let reply = exchange(&mut self.link, ssc32::QUERY_MOVING, 1, true, self.retries)?;
                ssc32::decode_moving(&reply)
            }
        }
    }

    /// The Maestro's error flags (reading clears them); the SSC-32 has none to report.
    pub fn errors(&mut self) -> Result<ErrorFlags> {
        match self.protocol {
            Protocol::Maestro { .. } => maestro::decode_errors(&self.maestro(&Command::GetErrors)?),
            Protocol::Ssc32 { .. } => Ok(ErrorFlags::default()),
        }
    }

    /// Every channel to its home position (Maestro: Go Home; SSC-32: every mapped servo to the
    /// middle of its calibrated range).
    pub fn go_home(&mut self) -> Result<()> {
        match self.protocol {
            Protocol::Maestro { .. } => self.maestro(&Command::GoHome).map(|_| ()),
            Protocol::Ssc32 { .. } => {
                let middle: Vec<f64> = self
                    .map
                    .channels
                    .iter()
                    .map(|(_, c)| (c.min_deg + c.max_deg) / 2.0 - c.offset_deg)
                    .collect();
                self.set_angles(&middle)
            }
        }
    }
}
