//! From servo degrees to pulse widths, per channel, and from tendons to channels.

use crate::{Error, Result};

/// How one channel's servo maps angles (deg) to pulse widths (µs), and what it may be sent.
///
/// The pulse is linear in the angle between (`min_deg`, `min_us`) and (`max_deg`, `max_us`)
/// (swapped ends when `reversed`), after adding `offset_deg`. Nothing outside
/// [`min_deg`, `max_deg`] is ever turned into a pulse.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ChannelCalibration {
    /// Pulse width at `min_deg` (µs).
    pub min_us: f64,
    /// Pulse width at `max_deg` (µs).
    pub max_us: f64,
    /// Smallest angle allowed (deg).
    pub min_deg: f64,
    /// Largest angle allowed (deg).
    pub max_deg: f64,
    /// The servo turns the other way: `min_deg` maps to `max_us`.
    pub reversed: bool,
    /// Added to every angle before mapping (deg): trims a horn mounted off centre.
    pub offset_deg: f64,
}

impl ChannelCalibration {
    /// The MG996R's nominal calibration: 1000 µs at 0° to 2000 µs at 180°, no offset.
    ///
    /// Real units differ (measured ~770 to ~2200 µs end to end): calibrate each one before
    /// driving a tendon to its limits.
    pub const MG996R: Self = Self {
        min_us: 1000.0,
        max_us: 2000.0,
        min_deg: 0.0,
        max_deg: 180.0,
        reversed: false,
        offset_deg: 0.0,
    };

    /// Checks the calibration (finite, non-empty ranges at least 1 µs wide, pulses inside
    /// 500–2500 µs).
    pub fn validate(&self, channel: u8) -> Result<()> {
        let bad = |reason| Err(Error::InvalidCalibration { channel, reason });
        let all = [
            self.min_us,
            self.max_us,
            self.min_deg,
            self.max_deg,
            self.offset_deg,
        ];
        if all.iter().any(|v| !v.is_finite()) {
            return bad("values must be finite");
        }
        if self.min_deg >= self.max_deg {
            return bad("min_deg must be below max_deg");
        }
        if self.max_us - self.min_us < 1.0 {
            return bad("max_us must be at least 1 us above min_us");
        }
        if self.min_us < 500.0 || self.max_us > 2500.0 {
            return bad("pulses must lie within 500..=2500 us");
        }
        Ok(())
    }

    /// The pulse width (µs) for `angle_deg`, or an error naming the channel and the range.
    ///
    /// # Examples
    /// ```
    /// use servo_link::ChannelCalibration;
    /// let c = ChannelCalibration::MG996R;
    /// assert_eq!(c.pulse_us(3, 90.0)?, 1500.0);
    /// assert!(c.pulse_us(3, 181.0).is_err());
    /// # Ok::<(), servo_link::Error>(())
    /// ```
    pub fn pulse_us(&self, channel: u8, angle_deg: f64) -> Result<f64> {
        let angle = angle_deg + self.offset_deg;
        if !(self.min_deg..=self.max_deg).contains(&angle) {
            return Err(Error::AngleOutOfRange {
                channel,
                angle_deg,
                min_deg: self.min_deg - self.offset_deg,
                max_deg: self.max_deg - self.offset_deg,
            });
        }
        Ok(self.pulse_of_offset_angle(angle))
    }

    /// Like [`pulse_us`](Self::pulse_us), rounded to a multiple of `step_us` (the protocol's
    /// resolution: 1 µs on the SSC-32, 0.25 µs on the Maestro) that lies inside
    /// [`min_us`, `max_us`]: rounding never leaves the calibrated range.
    ///
    /// # Examples
    /// ```
    /// use servo_link::ChannelCalibration;
    /// let c = ChannelCalibration { min_us: 1000.4, ..ChannelCalibration::MG996R };
    /// assert_eq!(c.pulse_us_quantized(0, 0.0, 1.0)?, 1001.0); // 1000 would be below min_us
    /// # Ok::<(), servo_link::Error>(())
    /// ```
    pub fn pulse_us_quantized(&self, channel: u8, angle_deg: f64, step_us: f64) -> Result<f64> {
        let us = self.pulse_us(channel, angle_deg)?;
        let lo = (self.min_us / step_us).ceil();
        let hi = (self.max_us / step_us).floor();
        if lo > hi {
            return Err(Error::InvalidCalibration {
                channel,
                reason: "the pulse range holds no pulse the protocol can send",
            });
        }
        Ok((us / step_us).round().clamp(lo, hi) * step_us)
    }

    /// The pulse (µs) of an angle that already includes the offset and lies in the range.
    fn pulse_of_offset_angle(&self, angle: f64) -> f64 {
        let mut t = (angle - self.min_deg) / (self.max_deg - self.min_deg);
        if self.reversed {
            t = 1.0 - t;
        }
        self.min_us + t * (self.max_us - self.min_us)
    }

    /// The angle (deg) a pulse width (µs) stands for: the inverse of [`pulse_us`](Self::pulse_us).
    pub fn angle_deg(&self, pulse_us: f64) -> f64 {
        let mut t = (pulse_us - self.min_us) / (self.max_us - self.min_us);
        if self.reversed {
            t = 1.0 - t;
        }
        self.min_deg + t * (self.max_deg - self.min_deg) - self.offset_deg
    }

    /// Like [`pulse_us`](Self::pulse_us), but an angle outside the range is first clamped to
    /// it: for callers who explicitly prefer a saturated servo to a refused command.
    pub fn pulse_us_clamped(&self, channel: u8, angle_deg: f64) -> Result<f64> {
        let lo = self.min_deg - self.offset_deg;
        let hi = self.max_deg - self.offset_deg;
        if angle_deg.is_nan() {
            return Err(Error::AngleOutOfRange {
                channel,
                angle_deg,
                min_deg: lo,
                max_deg: hi,
            });
        }
        // Clamped where the range is defined (offset included), so rounding cannot push the
        // clamped angle back outside.
        let angle = (angle_deg + self.offset_deg).clamp(self.min_deg, self.max_deg);
        Ok(self.pulse_of_offset_angle(angle))
    }
}

impl Default for ChannelCalibration {
    fn default() -> Self {
        Self::MG996R
    }
}

/// Which board channel drives which tendon (robot order), with each channel's calibration.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelMap {
    /// `(channel, calibration)` per tendon, in the robot's tendon order.
    pub channels: Vec<(u8, ChannelCalibration)>,
}

/// One entry of a calibration file: a channel and its calibration (MG996R defaults for any
/// field left out). Unknown keys are an error, so a misspelt `reversed` cannot be ignored.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ChannelEntry {
    /// Board channel.
    pub channel: u8,
    /// Pulse width at `min_deg` (µs).
    #[serde(default = "defaults::min_us")]
    pub min_us: f64,
    /// Pulse width at `max_deg` (µs).
    #[serde(default = "defaults::max_us")]
    pub max_us: f64,
    /// Smallest angle allowed (deg).
    #[serde(default = "defaults::min_deg")]
    pub min_deg: f64,
    /// Largest angle allowed (deg).
    #[serde(default = "defaults::max_deg")]
    pub max_deg: f64,
    /// The servo turns the other way.
    #[serde(default)]
    pub reversed: bool,
    /// Added to every angle before mapping (deg).
    #[serde(default)]
    pub offset_deg: f64,
}

mod defaults {
    use super::ChannelCalibration as C;
    pub fn min_us() -> f64 {
        C::MG996R.min_us
    }
    pub fn max_us() -> f64 {
        C::MG996R.max_us
    }
    pub fn min_deg() -> f64 {
        C::MG996R.min_deg
    }
    pub fn max_deg() -> f64 {
        C::MG996R.max_deg
    }
}

impl ChannelEntry {
    /// The entry's calibration.
    pub fn calibration(&self) -> ChannelCalibration {
        ChannelCalibration {
            min_us: self.min_us,
            max_us: self.max_us,
            min_deg: self.min_deg,
            max_deg: self.max_deg,
            reversed: self.reversed,
            offset_deg: self.offset_deg,
        }
    }
}

/// A calibration file: `[[channels]]` entries in the robot's tendon order.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationFile {
    /// The entries, tendon 0 first.
    pub channels: Vec<ChannelEntry>,
}

impl CalibrationFile {
    /// Parses a TOML calibration file. Unknown keys are an error naming the nearest known one.
    ///
    /// # Examples
    /// ```
    /// use servo_link::CalibrationFile;
    /// let err = CalibrationFile::from_toml("[[channels]]\nchannel = 0\nrevresed = true\n").unwrap_err();
    /// assert!(err.to_string().contains("did you mean `reversed`?"), "{err}");
    /// ```
    pub fn from_toml(text: &str) -> Result<Self> {
        toml::from_str(text).map_err(|e| {
            let line = e
                .span()
                .map(|s| text[..s.start.min(text.len())].matches('\n').count() + 1);
            let at = line.map(|l| format!("line {l}: ")).unwrap_or_default();
            Error::CalibrationFile(format!("{at}{}", crate::text::did_you_mean(e.message())))
        })
    }
}

impl From<CalibrationFile> for ChannelMap {
    fn from(f: CalibrationFile) -> Self {
        Self {
            channels: f
                .channels
                .into_iter()
                .map(|e| (e.channel, e.calibration()))
                .collect(),
        }
    }
}

impl ChannelMap {
    /// Tendon i on channel i, every channel with the same calibration.
    pub fn identity(tendons: usize, calibration: ChannelCalibration) -> Result<Self> {
        if tendons == 0 || tendons > 32 {
            return Err(Error::CalibrationFile(format!(
                "channels: expected 1 to 32 mapped channels, got {tendons}"
            )));
        }
        let channels: Vec<_> = (0..tendons)
            .map(|i| (u8::try_from(i).unwrap_or(u8::MAX), calibration))
            .collect();
        let map = Self { channels };
        map.validate()?;
        Ok(map)
    }

    /// The channel map a command line or a binding asks for: the calibration file at `path`
    /// (TOML, validated; its entries say how many channels), or else `channels` tendons on
    /// channels 0, 1, … with the MG996R's nominal calibration.
    pub fn load(path: Option<&std::path::Path>, channels: usize) -> Result<Self> {
        let Some(path) = path else {
            return Self::identity(channels, ChannelCalibration::MG996R);
        };
        let text = std::fs::read(path)
            .map_err(|e| Error::CalibrationFile(format!("cannot read {}: {e}", path.display())))?;
        let text = String::from_utf8(text)
            .map_err(|_| Error::CalibrationFile(format!("{}: not UTF-8 text", path.display())))?;
        let map =
            Self::from(CalibrationFile::from_toml(&text).map_err(|e| {
                Error::CalibrationFile(format!("calibration {}: {e}", path.display()))
            })?);
        if map.channels.is_empty() {
            return Err(Error::CalibrationFile(format!(
                "calibration {}: no [[channels]] entries",
                path.display()
            )));
        }
        map.validate()?;
        Ok(map)
    }

    /// Checks that a robot with these actuators (robot order) fits the map: one channel per
    /// tendon, and every actuator's servo range inside its channel's calibrated range, so that
    /// nothing the robot's kinematics may ask for is refused mid-run. [`Error::RobotMismatch`]
    /// names the tendon and the channel.
    ///
    /// # Examples
    /// ```
    /// let map = servo_link::ChannelMap::load(None, 6)?; // the MG996R's 0-180 deg
    /// let paper = contikin::Robot::paper();
    /// assert!(map.check_actuators(paper.tendons().map(|t| &t.actuator)).is_ok());
    /// let mut wide = *paper.tendons().next().unwrap();
    /// wide.actuator.max_deg = 200.0;
    /// let e = map.check_actuators(std::iter::repeat_n(&wide.actuator, 6)).unwrap_err();
    /// assert!(e.to_string().contains("tendon 0's servo range [0, 200] deg is outside channel 0's"));
    /// # Ok::<(), servo_link::Error>(())
    /// ```
    pub fn check_actuators<'a>(
        &self,
        actuators: impl Iterator<Item = &'a contikin::Actuator>,
    ) -> Result<()> {
        let actuators: Vec<&contikin::Actuator> = actuators.collect();
        if actuators.len() != self.channels.len() {
            return Err(Error::RobotMismatch(format!(
                "robot: {} tendons, but the board maps {} channels (channels={} or a calibration file with one entry per tendon)",
                actuators.len(),
                self.channels.len(),
                actuators.len()
            )));
        }
        for (tendon, (a, (channel, c))) in actuators.iter().zip(&self.channels).enumerate() {
            if a.min_deg < c.min_deg || a.max_deg > c.max_deg {
                return Err(Error::RobotMismatch(format!(
                    "robot: tendon {tendon}'s servo range [{}, {}] deg is outside channel {channel}'s calibrated range [{}, {}] deg",
                    crate::text::G(a.min_deg),
                    crate::text::G(a.max_deg),
                    crate::text::G(c.min_deg),
                    crate::text::G(c.max_deg)
                )));
            }
        }
        Ok(())
    }

    /// Checks every calibration, and that no channel is used twice.
    pub fn validate(&self) -> Result<()> {
        for (i, (channel, c)) in self.channels.iter().enumerate() {
            c.validate(*channel)?;
            if self.channels[..i].iter().any(|(other, _)| other == channel) {
                return Err(Error::InvalidCalibration {
                    channel: *channel,
                    reason: "channel used by two tendons",
                });
            }
        }
        Ok(())
    }

    /// `(channel, pulse µs)` for each tendon's angle (deg), each pulse a multiple of `step_us`
    /// inside its channel's pulse range; all or nothing: one angle out of range and nothing is
    /// returned.
    pub fn pulses_quantized(&self, angles_deg: &[f64], step_us: f64) -> Result<Vec<(u8, f64)>> {
        self.check_count(angles_deg)?;
        self.channels
            .iter()
            .zip(angles_deg)
            .map(|((ch, c), &a)| Ok((*ch, c.pulse_us_quantized(*ch, a, step_us)?)))
            .collect()
    }

    fn check_count(&self, angles_deg: &[f64]) -> Result<()> {
        if angles_deg.len() != self.channels.len() {
            return Err(Error::WrongCount {
                expected: self.channels.len(),
                got: angles_deg.len(),
            });
        }
        Ok(())
    }

    /// `(channel, pulse µs)` for each tendon's angle (deg); all or nothing: one angle out of
    /// range and nothing is returned.
    pub fn pulses(&self, angles_deg: &[f64]) -> Result<Vec<(u8, f64)>> {
        self.check_count(angles_deg)?;
        self.channels
            .iter()
            .zip(angles_deg)
            .map(|((ch, c), &a)| Ok((*ch, c.pulse_us(*ch, a)?)))
            .collect()
    }
}
