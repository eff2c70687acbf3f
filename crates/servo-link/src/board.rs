//! Boards driven by servo angles: calibration applied, ranges enforced, every command
//! confirmed by the board, replies checked.

use crate::link::{Transport, exchange};
use crate::maestro::{self, Command, ErrorFlags, Framing, Model};
use crate::ssc32;
use crate::{ChannelMap, Error, Result, SettingKind};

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

impl Protocol {
    /// The protocol a command line or a binding names: `"maestro"` (with a model name, CRC,
    /// and a device number for the Pololu framing, else the Compact one) or `"ssc32"`.
    ///
    /// # Examples
    /// ```
    /// use servo_link::Protocol;
    /// assert!(Protocol::from_names("maestro", "mini12", false, None).is_ok());
    /// assert!(Protocol::from_names("maestr0", "mini12", false, None).unwrap_err().to_string().contains("maestro"));
    /// ```
    pub fn from_names(protocol: &str, model: &str, crc: bool, device: Option<u8>) -> Result<Self> {
        match protocol {
            "maestro" => {
                if let Some(device) = device.filter(|d| *d > 0x7F) {
                    return Err(Error::BadDevice { device });
                }
                Ok(Self::Maestro {
                    model: model
                        .parse()
                        .map_err(|m| Error::setting(SettingKind::Model, m))?,
                    framing: device.map_or(Framing::Compact, |device| Framing::Pololu { device }),
                    crc,
                })
            }
            "ssc32" => Ok(Self::Ssc32 { move_time_ms: None }),
            other => Err(Error::setting(
                SettingKind::Protocol,
                format!("unknown protocol '{other}' (expected maestro or ssc32)"),
            )),
        }
    }

    /// The pulse resolution on the wire (µs): 0.25 on the Maestro, 1 on the SSC-32.
    pub fn pulse_step_us(self) -> f64 {
        match self {
            Self::Maestro { .. } => 0.25,
            Self::Ssc32 { .. } => 1.0,
        }
    }

    /// The protocol's name for people: `"Maestro"` or `"SSC-32"`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Maestro { .. } => "Maestro",
            Self::Ssc32 { .. } => "SSC-32",
        }
    }
}

/// A servo board on a link, with the robot's channel map.
pub struct Board<T: Transport> {
    link: T,
    protocol: Protocol,
    map: ChannelMap,
    /// Extra tries of a query that timed out or came back short.
    pub retries: u32,
    /// After every command, ask the board whether it understood (Maestro: Get Errors must be
    /// empty; SSC-32: the motion query must be answered). On by default: it is what catches
    /// the wrong protocol, baud rate or CRC setting.
    pub confirm: bool,
    stale_bytes: u64,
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
            confirm: true,
            stale_bytes: 0,
        })
    }

    /// The link, for tests and for closing it.
    pub fn into_link(self) -> T {
        self.link
    }

    /// The link, for simulations (a simulated board's clock) and tests.
    pub fn link_mut(&mut self) -> &mut T {
        &mut self.link
    }

    /// Maestro: limits every mapped servo's speed to `deg_per_s` (one per tendon, through
    /// its channel's µs per degree, Set Speed in 0.25 µs per 10 ms, at least 1; 0 or a
    /// non-finite value lifts the limit). The SSC-32 takes speeds per move instead: an error.
    pub fn set_speed_limits(&mut self, deg_per_s: &[f64]) -> Result<()> {
        self.set_limits(deg_per_s, 4.0 * 0.01, |channel, speed| Command::SetSpeed {
            channel,
            speed,
        })
    }

    /// Maestro: limits every mapped servo's acceleration to `deg_per_s2` (one per tendon,
    /// Set Acceleration in 0.25 µs per 10 ms per 80 ms, at least 1; 0 lifts the limit).
    pub fn set_acceleration_limits(&mut self, deg_per_s2: &[f64]) -> Result<()> {
        self.set_limits(deg_per_s2, 4.0 * 0.01 * 0.08, |channel, acceleration| {
            Command::SetAcceleration {
                channel,
                acceleration,
            }
        })
    }

    /// Sends one limit command per mapped channel, `units_per_us` board units per µs/s (or
    /// µs/s²) of each value turned into µs through the channel's calibration.
    fn set_limits(
        &mut self,
        values: &[f64],
        units_per_us: f64,
        command: impl Fn(u8, u16) -> Command,
    ) -> Result<()> {
        if !matches!(self.protocol, Protocol::Maestro { .. }) {
            return Err(Error::setting(
                SettingKind::Limits,
                "speed and acceleration limits are Maestro settings (the SSC-32 takes a time or speed per move)",
            ));
        }
        if values.len() != self.map.channels.len() {
            return Err(Error::setting(
                SettingKind::Limits,
                format!(
                    "expected {} limits, one per mapped channel, got {}",
                    self.map.channels.len(),
                    values.len()
                ),
            ));
        }
        let channels = self.map.channels.clone();
        for (&(channel, c), &v) in channels.iter().zip(values) {
            let us_per_deg = (c.max_us - c.min_us) / (c.max_deg - c.min_deg);
            let units = if v.is_finite() && v > 0.0 {
                (v * us_per_deg * units_per_us).round().clamp(1.0, 16383.0) as u16
            } else {
                0
            };
            self.maestro(&command(channel, units))?;
        }
        if self.confirm {
            self.check_understood()?;
        }
        Ok(())
    }

    /// The channel map.
    pub fn map(&self) -> &ChannelMap {
        &self.map
    }

    /// The protocol.
    pub fn protocol(&self) -> Protocol {
        self.protocol
    }

    /// Bytes that arrived unasked for (late or stray) and were dropped before an exchange,
    /// since the board was opened. Anything but 0 means the line was out of step at times.
    pub fn stale_bytes(&self) -> u64 {
        self.stale_bytes
    }

    fn exchange(&mut self, request: &[u8], reply_len: usize, repeat_safe: bool) -> Result<Vec<u8>> {
        let stale = self.link.pending_input().unwrap_or(0);
        self.stale_bytes += stale as u64;
        // `exchange` retries only repeat-safe commands.
        exchange(
            &mut self.link,
            request,
            reply_len,
            repeat_safe,
            self.retries,
        )
    }

    fn maestro(&mut self, command: &Command) -> Result<Vec<u8>> {
        let Protocol::Maestro { framing, crc, .. } = self.protocol else {
            return Err(Error::setting(
                SettingKind::WrongBoard,
                "a Maestro command to a board opened as SSC-32",
            ));
        };
        let bytes = maestro::encode(command, framing, crc)?;
        self.exchange(&bytes, command.reply_len(), command.repeat_safe())
    }

    /// The bytes that move every mapped servo to its angle (deg, robot tendon order). The
    /// whole row is checked against every channel's calibration and the protocol first: one
    /// value wrong and there are no bytes. Nothing is sent.
    pub fn encode_angles(&self, angles_deg: &[f64]) -> Result<Vec<u8>> {
        let pulses = self
            .map
            .pulses_quantized(angles_deg, self.protocol.pulse_step_us())?;
        match self.protocol {
            Protocol::Maestro {
                model,
                framing,
                crc,
            } => {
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
                let mut bytes = Vec::new();
                for c in &commands {
                    bytes.extend(maestro::encode(c, framing, crc)?);
                }
                Ok(bytes)
            }
            Protocol::Ssc32 { move_time_ms } => {
                let moves: Vec<ssc32::Move> = pulses
                    .iter()
                    .map(|&(channel, us)| ssc32::Move {
                        channel,
                        // A whole number of µs inside the calibrated range (quantized above).
                        pulse_us: us as u16,
                        speed_us_per_s: None,
                    })
                    .collect();
                ssc32::group_move(&moves, move_time_ms)
            }
        }
    }

    /// Sends bytes from [`encode_angles`](Self::encode_angles), then (with
    /// [`confirm`](Self::confirm)) asks the board whether it understood them.
    pub fn send_encoded(&mut self, bytes: &[u8]) -> Result<()> {
        self.exchange(bytes, 0, false)?;
        if self.confirm {
            self.check_understood()?;
        }
        Ok(())
    }

    /// Asks the board whether it understood what it was sent: a Maestro's error register
    /// must be empty; an SSC-32 must answer the motion query.
    pub fn check_understood(&mut self) -> Result<()> {
        let protocol = self.protocol.name();
        let unconfirmed = |error: Error| match error {
            e @ Error::Io { .. } => e,
            e => Error::Unconfirmed {
                protocol,
                error: Box::new(e),
            },
        };
        match self.protocol {
            Protocol::Maestro { .. } => {
                let flags = self.errors().map_err(unconfirmed)?;
                if flags.is_empty() {
                    Ok(())
                } else {
                    Err(Error::BoardErrors {
                        flags: flags.0,
                        names: flags.names().collect::<Vec<_>>().join(", "),
                    })
                }
            }
            Protocol::Ssc32 { .. } => self.moving().map(|_| ()).map_err(unconfirmed),
        }
    }

    /// Moves every mapped servo to its angle (deg, robot tendon order). All angles are checked
    /// against their calibration first: one out of range and nothing is sent. Then the board
    /// is asked whether it understood (see [`confirm`](Self::confirm)).
    pub fn set_angles(&mut self, angles_deg: &[f64]) -> Result<()> {
        let bytes = self.encode_angles(angles_deg)?;
        self.send_encoded(&bytes)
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
                let reply = self.exchange(&request, channels.len(), true)?;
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
                let reply = self.exchange(ssc32::QUERY_MOVING, 1, true)?;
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
            Protocol::Maestro { .. } => {
                self.maestro(&Command::GoHome)?;
                if self.confirm {
                    self.check_understood()?;
                }
                Ok(())
            }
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
