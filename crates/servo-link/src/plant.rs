//! A simulated robot for closed-loop control without hardware, through the real code path:
//! servo angles → the board's bytes ([`Board`], range checks and all) → a simulated board
//! (its speed and acceleration ramps) → servos with deadband and backlash → the load-aware
//! statics of a "true" robot (whose pulleys, servo zeros and stiffness the controller need not
//! know) → a tip sensor with noise, latency, dropouts and an offset.
//!
//! The servo model, per servo: the shaft ignores a commanded change smaller than its deadband
//! (it moves to the pulse's angle once the difference reaches the deadband), and the horn
//! follows the shaft with a play of `backlash_deg` (it stays put until the shaft has taken up
//! the play). The tendons see the horn.

use std::collections::VecDeque;

use contikin::nalgebra::Vector3;
use contikin::{
    ControlledRobot, DynamicsOptions, G, Loads, Robot, Rod, Simulation, Slot, StaticsOptions,
    StaticsResult, TendonCommand, TipReading,
};
use rand::SeedableRng;
use rand_distr::{Distribution, StandardNormal};
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::sim::{Fault, MaestroSim, SimLink, SimulatedBoard, Ssc32Sim};
use crate::{Board, ChannelMap, Protocol};

/// Either simulated board.
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)] // one board per simulated robot: size does not matter
pub enum AnySim {
    /// A Maestro.
    Maestro(MaestroSim),
    /// An SSC-32.
    Ssc32(Ssc32Sim),
}

impl AnySim {
    /// The pulse a channel puts out now (µs).
    pub fn position_us(&self, channel: u8) -> f64 {
        let c = usize::from(channel);
        match self {
            Self::Maestro(b) => f64::from(b.positions[c]) / 4.0,
            Self::Ssc32(b) => f64::from(b.positions[c]),
        }
    }

    /// The pulse a channel is told to reach (µs).
    pub fn target_us(&self, channel: u8) -> f64 {
        let c = usize::from(channel);
        match self {
            Self::Maestro(b) => f64::from(b.targets[c]) / 4.0,
            Self::Ssc32(b) => f64::from(b.targets[c]),
        }
    }
}

impl SimulatedBoard for AnySim {
    fn feed(&mut self, bytes: &[u8]) -> Vec<u8> {
        match self {
            Self::Maestro(b) => b.feed(bytes),
            Self::Ssc32(b) => b.feed(bytes),
        }
    }

    fn tick(&mut self, ms: u32) {
        match self {
            Self::Maestro(b) => b.tick(ms),
            Self::Ssc32(b) => b.tick(ms),
        }
    }
}

/// How the simulated sensor reads the tip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorModel {
    /// Standard deviation of the noise on each coordinate (mm).
    pub noise_mm: f64,
    /// Readings arrive this many control periods after the tip was there.
    pub latency_cycles: usize,
    /// And no sooner than this (s) after it: a latency in time rather than periods.
    pub latency_s: f64,
    /// The chance that a reading is lost, in [0, 1].
    pub dropout_probability: f64,
    /// A constant error of every reading (mm): a tracker registered slightly off.
    pub offset_mm: [f64; 3],
}

impl Default for SensorModel {
    fn default() -> Self {
        Self {
            noise_mm: 0.1,
            latency_cycles: 0,
            latency_s: 0.0,
            dropout_probability: 0.0,
            offset_mm: [0.0; 3],
        }
    }
}

/// Settings of a [`SimulatedRobot`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantOptions {
    /// The loads on the true robot (gravity, tip force and moment).
    pub loads: Loads,
    /// The sensor.
    pub sensor: SensorModel,
    /// Which board the bytes go to: `"maestro"` (speed ramps from each actuator's
    /// `speed_deg_per_s`, set by Set Speed) or `"ssc32"` (moves at once).
    pub protocol: &'static str,
    /// Maestro: an acceleration limit for every servo (deg/s²), set by Set Acceleration;
    /// None: unlimited.
    pub acceleration_deg_per_s2: Option<f64>,
    /// A servo ignores commanded changes smaller than this (deg).
    pub deadband_deg: f64,
    /// Play between a servo's shaft and its horn (deg).
    pub backlash_deg: f64,
    /// Seed of the sensor's noise and dropouts.
    pub seed: u64,
    /// The true robot in time ([`Simulation`]: its inertia and the robot's
    /// [`damping`](Robot::damping)), stepped every `dt_s` (a whole number of milliseconds) with
    /// the servos' horns driving the tendons; None: it settles at once on its statics.
    pub dynamics: Option<DynamicsOptions>,
}

impl Default for PlantOptions {
    fn default() -> Self {
        Self {
            loads: Loads {
                gravity_mps2: Vector3::new(0.0, 0.0, -9.81),
                ..Loads::default()
            },
            sensor: SensorModel::default(),
            protocol: "maestro",
            acceleration_deg_per_s2: None,
            deadband_deg: 0.0,
            backlash_deg: 0.0,
            seed: 0,
            dynamics: None,
        }
    }
}

/// What goes wrong in the simulated robot.
#[derive(Debug, thiserror::Error)]
pub enum PlantError {
    /// The board refused or failed a command (as real hardware would).
    #[error(transparent)]
    Board(#[from] crate::Error),
    /// The true robot's model cannot be built or evaluated.
    #[error(transparent)]
    Model(#[from] contikin::Error),
    /// A setting that is not usable: its name, and the message saying why (with the name).
    #[error("simulated robot: {message}")]
    Setting {
        /// The setting (`noise_mm`, `acceleration_deg_per_s2`, `period_s`, ...).
        name: &'static str,
        /// What is wrong with it.
        message: String,
    },
    /// A time step of the true robot's dynamics did not converge.
    #[error(
        "simulated robot: the dynamics' step at t = {time_s} s did not converge at the servo angles {angles_deg:?} ({status})"
    )]
    Dynamics {
        /// The plant's time (s).
        time_s: f64,
        /// The horn angles (deg).
        angles_deg: Vec<f64>,
        /// How the step's solve ended.
        status: &'static str,
    },
    /// The statics of the true robot did not converge at the servos' angles.
    #[error(
        "simulated robot: the statics did not converge at the servo angles {angles_deg:?} (residual {residual_n} N)"
    )]
    Statics {
        /// The horn angles (deg).
        angles_deg: Vec<f64>,
        /// The solver's force residual (N).
        residual_n: f64,
    },
}

/// A simulated robot: a board, servos, the true robot's statics and a sensor, on a clock that
/// advances only by [`wait`](ControlledRobot::wait).
pub struct SimulatedRobot<const N: usize> {
    truth: Robot<N>,
    rod: Rod<N>,
    options: PlantOptions,
    board: Board<SimLink<AnySim>>,
    shaft_deg: Vec<f64>,
    horn_deg: Vec<f64>,
    statics: Option<StaticsResult>,
    /// The true robot in time, when it moves ([`PlantOptions::dynamics`]).
    motion: Option<Simulation<N, Vec<Slot>>>,
    tip_mm: Vector3<f64>,
    clock_s: f64,
    /// Milliseconds of board time owed (the clock runs in f64 seconds, the board in ms).
    owed_ms: f64,
    /// The sensor's readings on their way: when each was taken, and what (None: lost).
    readings: VecDeque<(f64, Option<TipReading>)>,
    rng: Xoshiro256PlusPlus,
    sensor_answering: bool,
}

impl<const N: usize> SimulatedRobot<N> {
    /// A simulated `truth` (it needs a backbone stiffness for its statics), its servos at the
    /// board's power-on pulses (1500 µs), tendon i on channel i with the MG996R calibration.
    pub fn new(truth: Robot<N>, options: PlantOptions) -> Result<Self, PlantError> {
        let s = &options.sensor;
        let bad = |name: &'static str, message: String| {
            Err(PlantError::Setting {
                name,
                message: format!("{name} {message}"),
            })
        };
        if !(s.noise_mm.is_finite() && s.noise_mm >= 0.0) {
            return bad(
                "noise_mm",
                format!("must be finite and >= 0 (mm), got {}", G(s.noise_mm)),
            );
        }
        if !(0.0..=1.0).contains(&s.dropout_probability) {
            let p = G(s.dropout_probability);
            return bad(
                "dropout_probability",
                format!("must be within [0, 1], got {p}"),
            );
        }
        if s.latency_cycles > 1000 {
            let c = s.latency_cycles;
            return bad("latency_cycles", format!("must be at most 1000, got {c}"));
        }
        if !(s.latency_s.is_finite() && (0.0..=60.0).contains(&s.latency_s)) {
            let l = G(s.latency_s);
            return bad("latency_s", format!("must be within [0, 60] s, got {l}"));
        }
        if !s.offset_mm.iter().all(|v| v.is_finite()) {
            return bad("offset_mm", "must be finite (mm)".into());
        }
        for (name, v) in [
            ("deadband_deg", options.deadband_deg),
            ("backlash_deg", options.backlash_deg),
        ] {
            if !(v.is_finite() && (0.0..=10.0).contains(&v)) {
                return bad(name, format!("must be within [0, 10] deg, got {}", G(v)));
            }
        }
        if let Some(a) = options.acceleration_deg_per_s2
            && !(a.is_finite() && a > 0.0)
        {
            // The Maestro reads 0 as "no limit": a NaN or 0 here would lift it silently.
            return bad(
                "acceleration_deg_per_s2",
                format!("must be finite and > 0 (deg/s^2), got {}", G(a)),
            );
        }
        let rod = Rod::from_robot(&truth)?;
        let n = truth.n_tendons();
        let map = ChannelMap::load(None, n)?;
        let protocol = Protocol::from_names(options.protocol, "mini24", false, None)?;
        let sim = match protocol {
            Protocol::Maestro { .. } => AnySim::Maestro(MaestroSim::new(12, false)),
            Protocol::Ssc32 { .. } => AnySim::Ssc32(Ssc32Sim::default()),
        };
        let mut board = Board::new(SimLink::new(sim), protocol, map)?;
        if let Protocol::Maestro { .. } = protocol {
            let speeds: Vec<f64> = truth
                .tendons()
                .map(|t| t.actuator.speed_deg_per_s)
                .collect();
            board.set_speed_limits(&speeds)?;
            if let Some(a) = options.acceleration_deg_per_s2 {
                board.set_acceleration_limits(&vec![a; n])?;
            }
        }
        let mut robot = Self {
            truth,
            rod,
            options,
            board,
            shaft_deg: Vec::new(),
            horn_deg: Vec::new(),
            statics: None,
            motion: None,
            tip_mm: Vector3::zeros(),
            clock_s: 0.0,
            owed_ms: 0.0,
            readings: VecDeque::new(),
            rng: Xoshiro256PlusPlus::seed_from_u64(options.seed),
            sensor_answering: true,
        };
        robot.shaft_deg = robot.pulse_angles_deg();
        robot.horn_deg = robot.shaft_deg.clone();
        robot.settle()?;
        if let Some(dynamics) = options.dynamics {
            let step_ms = dynamics.dt_s * 1e3;
            if !(step_ms >= 1.0 && (step_ms - step_ms.round()).abs() < 1e-9 && step_ms <= 100.0) {
                return bad(
                    "dt_s",
                    format!(
                        "(dynamics) must be a whole number of milliseconds from 1 to 100 (the board's clock), got {} s",
                        G(dynamics.dt_s)
                    ),
                );
            }
            let start = TendonCommand::DisplacementsMm(robot.horn_displacements_mm()?);
            let sim = Simulation::from_robot(&robot.truth, dynamics, &start, &robot.options.loads)?;
            robot.tip_mm = sim.state().tip_mm;
            robot.motion = Some(sim);
        }
        Ok(robot)
    }

    /// The tendons' shortenings (mm) at the horns' angles, clamped to the servos' mechanical
    /// ranges.
    fn horn_displacements_mm(&self) -> Result<contikin::TendonValues, PlantError> {
        Ok(self
            .truth
            .tendon_displacements_from_servo_angles(&self.clamped_horn_deg())?)
    }

    /// The horns' angles (deg) clamped to the servos' mechanical ranges.
    fn clamped_horn_deg(&self) -> Vec<f64> {
        self.truth
            .tendons()
            .zip(&self.horn_deg)
            .map(|(t, &a)| a.clamp(t.actuator.min_deg, t.actuator.max_deg))
            .collect()
    }

    /// One time step of the true robot's dynamics to the horns' angles now.
    fn step_motion(&mut self) -> Result<(), PlantError> {
        let d = TendonCommand::DisplacementsMm(self.horn_displacements_mm()?);
        let loads = self.options.loads;
        if let Some(sim) = self.motion.as_mut() {
            let s = sim.step(&d, &loads)?;
            if !s.converged() {
                return Err(PlantError::Dynamics {
                    time_s: s.time_s,
                    angles_deg: self.horn_deg.clone(),
                    status: s.status.as_str(),
                });
            }
            self.tip_mm = s.tip_mm;
        }
        Ok(())
    }

    /// The angles (deg) the board's pulses stand for now, through the channel map.
    fn pulse_angles_deg(&mut self) -> Vec<f64> {
        let map = self.board.map().channels.clone();
        let sim = &self.board.link_mut().board;
        map.iter()
            .map(|&(channel, c)| c.angle_deg(sim.position_us(channel)))
            .collect()
    }

    /// The true robot's statics at the horns' angles (clamped to its servos' mechanical
    /// ranges), warm-started from the last answer; with tendon friction in the true robot, from
    /// the last answer's tendon history too (its tendons stick and slip, so the same angles
    /// approached from two sides are two shapes and two sets of tensions).
    fn settle(&mut self) -> Result<(), PlantError> {
        let horn = self.clamped_horn_deg();
        let d = self.truth.tendon_displacements_from_servo_angles(&horn)?;
        let with_history;
        let rod = match &self.statics {
            Some(last) if self.rod.has_friction() => {
                with_history = self.rod.with_history(last);
                &with_history
            }
            _ => &self.rod,
        };
        let r = rod.solve_displacements(
            &d,
            &self.options.loads,
            self.statics.as_ref(),
            &StaticsOptions::default(),
        )?;
        if !r.converged() {
            return Err(PlantError::Statics {
                angles_deg: horn,
                residual_n: r.residual_n,
            });
        }
        self.tip_mm = r.tip_mm;
        self.statics = Some(r);
        Ok(())
    }

    /// The simulated board's channel map (tendon i on channel i, the MG996R calibration): what
    /// a controller's commands must fit ([`ChannelMap::check_actuators`]).
    pub fn channel_map(&self) -> &ChannelMap {
        self.board.map()
    }

    /// The true robot.
    pub fn truth(&self) -> &Robot<N> {
        &self.truth
    }

    /// The true tip now (mm): what a perfect sensor would read.
    pub fn true_tip_mm(&self) -> Vector3<f64> {
        self.tip_mm
    }

    /// The true robot's last statics answer (its tensions, its friction history); `None`
    /// before the first, and while it moves ([`PlantOptions::dynamics`]).
    pub fn true_statics(&self) -> Option<&StaticsResult> {
        self.statics.as_ref()
    }

    /// The horns' angles now (deg, robot order): where the tendons are pulled to.
    pub fn horn_angles_deg(&self) -> &[f64] {
        &self.horn_deg
    }

    /// The pulses (µs) the board was last told to put out, robot order.
    pub fn target_pulses_us(&mut self) -> Vec<f64> {
        let map = self.board.map().channels.clone();
        let sim = &self.board.link_mut().board;
        map.iter().map(|&(c, _)| sim.target_us(c)).collect()
    }

    /// Makes the sensor stop (false) or resume (true) answering.
    pub fn set_sensor_answering(&mut self, answering: bool) {
        self.sensor_answering = answering;
    }

    /// Spoils the board's next reply with `fault` (the link's fault injection).
    pub fn inject_fault(&mut self, fault: Fault) {
        self.board.link_mut().faults.push_back(fault);
    }

    /// The servo model: shaft after the deadband, horn after the backlash.
    fn move_servos(&mut self) {
        let pulse = self.pulse_angles_deg();
        let (deadband, play) = (self.options.deadband_deg, self.options.backlash_deg / 2.0);
        for ((p, shaft), horn) in pulse
            .iter()
            .zip(&mut self.shaft_deg)
            .zip(&mut self.horn_deg)
        {
            if (p - *shaft).abs() >= deadband {
                *shaft = *p;
            }
            if *shaft - *horn > play {
                *horn = *shaft - play;
            } else if *horn - *shaft > play {
                *horn = *shaft + play;
            }
        }
    }

    /// A reading of the tip now: noise and offset added, or lost.
    fn read_sensor(&mut self) -> Option<TipReading> {
        let s = self.options.sensor;
        let lost = self.options.sensor.dropout_probability > 0.0
            && rand::RngExt::random::<f64>(&mut self.rng) < s.dropout_probability;
        let mut noise = || -> f64 {
            let z: f64 = StandardNormal.sample(&mut self.rng);
            z * s.noise_mm
        };
        let tip =
            self.tip_mm + Vector3::new(noise(), noise(), noise()) + Vector3::from(s.offset_mm);
        (!lost).then_some(TipReading {
            time_s: self.clock_s,
            tip_mm: tip,
        })
    }
}

impl<const N: usize> ControlledRobot for SimulatedRobot<N> {
    type Error = PlantError;

    fn command(&mut self, angles_deg: &[f64]) -> Result<(), PlantError> {
        Ok(self.board.set_angles(angles_deg)?)
    }

    /// Advances the board in steps of at most 10 ms (its speed unit's period), moves the
    /// servos, solves the statics and takes the sensor's reading of the new tip; with
    /// [`PlantOptions::dynamics`], in the dynamics' steps, the rod following each.
    fn wait(&mut self, period_s: f64) -> Result<(), PlantError> {
        if !(period_s.is_finite() && period_s > 0.0 && period_s <= 60.0) {
            return Err(PlantError::Setting {
                name: "period_s",
                message: format!(
                    "wait: period_s must be within (0, 60] s, got {}",
                    G(period_s)
                ),
            });
        }
        self.owed_ms += period_s * 1e3;
        // Moving, the board ticks in the dynamics' steps and the rod follows each; else in
        // steps of at most 10 ms, the rod settling once at the end.
        let step_ms = self
            .options
            .dynamics
            .map_or(10.0, |d| (d.dt_s * 1e3).round());
        let smallest_ms = if self.motion.is_some() { step_ms } else { 1.0 };
        while self.owed_ms >= smallest_ms - 1e-9 {
            let ms = self.owed_ms.min(step_ms).floor();
            self.board.link_mut().board.tick(ms as u32);
            self.owed_ms -= ms;
            self.move_servos();
            if self.motion.is_some() {
                self.step_motion()?;
            }
        }
        self.clock_s += period_s;
        if self.motion.is_none() {
            self.settle()?;
        }
        let reading = self.read_sensor();
        self.readings.push_back((self.clock_s, reading));
        Ok(())
    }

    fn measure(&mut self) -> Result<Option<TipReading>, PlantError> {
        let mut seen = None;
        let s = self.options.sensor;
        // Arrived: `latency_cycles` newer readings behind it, and `latency_s` old (to a
        // nanosecond, the clock's rounding).
        while self.readings.len() > s.latency_cycles
            && self
                .readings
                .front()
                .is_some_and(|(t, _)| self.clock_s - t >= s.latency_s - 1e-9)
        {
            seen = self.readings.pop_front().and_then(|(_, r)| r).or(seen);
        }
        Ok(seen.filter(|_| self.sensor_answering))
    }

    fn now_s(&self) -> f64 {
        self.clock_s
    }

    fn moving(&mut self) -> Result<bool, PlantError> {
        Ok(self.board.moving()?)
    }
}
