//! The time-stepping object: the rod's state and the history of its grid, stepped with tendon
//! commands and loads.

use core::cell::{Cell, RefCell};

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector6};

use super::bdf::BdfAlpha;
use super::pde::{
    INERTIA_TO_N, STATE, SegmentInertia, State, Timed, acceleration, set_static_part, static_part,
    timed_of, velocity,
};
use super::{Damping, DynamicsOptions};
use crate::model::statics_failure;
use crate::statics::integrator::{BUTCHER_6, step_staged};
use crate::statics::newton;
use crate::statics::rod::{base_state, reorthonormalize};
use crate::{
    Error, Loads, MAX_TENDONS, Rod, StaticsOptions, StaticsResult, StaticsStatus, TendonCommand,
    TendonValues,
};

/// Unknowns of a time step: the base wrench (6, scaled as the statics' shooting), then one
/// per tendon under displacement control: its tension (N) where positive, its slack times
/// its tension per millimetre where negative.
const D: usize = 6 + MAX_TENDONS;

/// The continuation of a failed time step ([`Simulation::step`]) gives up when its share of
/// the change falls below this: a take-up of a nearly slack tendon on the paper's robot under
/// the moving-plant reach needed shares below 1/64 (`crates/servo-link/tests/moving_plant.rs`).
const SMALLEST_SHARE: f64 = 1.0 / 1024.0;

/// Runge–Kutta stages per arc-length step (each a point with a history).
const STAGES: usize = 7;

/// One point of a simulation's arc-length grid and its memory: the time-differentiated
/// variables now, one step ago and their history term, and where the point is. A
/// [`Simulation`] needs [`Simulation::slots_needed`] of them; they are opaque.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Slot {
    history: Timed,
    previous: Timed,
    current: Timed,
    point_mm: Vector3<f64>,
    velocity_mm_per_s: Vector3<f64>,
    on_backbone: bool,
}

impl Default for Slot {
    fn default() -> Self {
        Self {
            history: Timed::zeros(),
            previous: Timed::zeros(),
            current: Timed::zeros(),
            point_mm: Vector3::zeros(),
            velocity_mm_per_s: Vector3::zeros(),
            on_backbone: false,
        }
    }
}

/// The rod at one instant of a [`Simulation`].
#[derive(Clone, Debug, PartialEq)]
pub struct DynamicsState {
    /// Time since the start (s).
    pub time_s: f64,
    /// Tip position (mm, base frame).
    pub tip_mm: Vector3<f64>,
    /// Tip rotation (body → base).
    pub tip_rotation: Matrix3<f64>,
    /// Tip velocity (mm/s, base frame).
    pub tip_velocity_mm_per_s: Vector3<f64>,
    /// Each tendon's tension (N), robot order: the command under tension control, found under
    /// displacement control (0 when slack).
    pub tensions_n: TendonValues,
    /// Each tendon's length change as the shape gives it (mm, positive = shortened): its
    /// straight length minus its unstretched path.
    pub tendon_displacements_mm: TendonValues,
    /// How this step's solve ended ([`StaticsStatus::Converged`] when the rod's equations at
    /// this instant hold to the tolerance; never for a state that is not finite).
    pub status: StaticsStatus,
    /// Largest tip equilibrium error of this step (N, or N·mm per total length).
    pub residual_n: f64,
    /// Newton iterations of this step.
    pub iterations: u32,
}

impl DynamicsState {
    /// True when the status is [`StaticsStatus::Converged`].
    pub fn converged(&self) -> bool {
        self.status == StaticsStatus::Converged
    }
}

/// The end of one integration of the rod at one time step.
struct Shot {
    tip: State,
    residual: Vector6<f64>,
    path_lengths_mm: [f64; MAX_TENDONS],
    tensions_n: [f64; MAX_TENDONS],
}

/// The time terms of one integration: c0, the grid's memory, and whether this integration
/// is the one to remember (its time-differentiated variables written as `current`).
struct Time<'a> {
    c0: f64,
    at_rest: bool,
    slots: &'a mut [Slot],
    record: bool,
}

impl Time<'_> {
    fn history(&self, slot: usize) -> Timed {
        if self.at_rest {
            Timed::zeros()
        } else {
            self.slots.get(slot).map_or(Timed::zeros(), |s| s.history)
        }
    }

    fn record(&mut self, slot: usize, z: Timed, y: &State, on_backbone: bool) {
        if self.record
            && let Some(s) = self.slots.get_mut(slot)
        {
            s.current = z;
            s.point_mm = Vector3::new(y[0], y[1], y[2]);
            s.velocity_mm_per_s = velocity(y);
            s.on_backbone = on_backbone;
        }
    }
}

/// A rod in time: built at the static equilibrium of its first commands and loads, then
/// stepped by [`step`](Self::step), each step one implicit BDF-α step of
/// [`DynamicsOptions::dt_s`]. `H` holds the grid's memory ([`Slot`]s): a `Vec` for
/// [`new`](Self::new), any buffer for [`with_storage`](Self::with_storage) (no_std).
///
/// # Examples
/// A rod released from a pull swings back towards straight:
/// ```
/// use contikin::{Damping, DynamicsOptions, Loads, Robot, Rod, Simulation, TendonCommand};
/// let rod = Rod::tdcr_modeling();
/// let pull = |t: f64| TendonCommand::TensionsN([t, 0.0, 0.0, 0.0, 0.0, 0.0].as_slice().try_into().unwrap());
/// let options = DynamicsOptions { dt_s: 2e-3, steps_per_segment: 6, ..Default::default() };
/// let mut sim = Simulation::new(&rod, Damping::default(), options, &pull(2.0), &Loads::default())?;
/// let bent = sim.state().tip_mm.xy().norm(); // mm off the axis
/// for _ in 0..5 {
///     assert!(sim.step(&pull(0.0), &Loads::default())?.converged());
/// }
/// assert!(sim.state().tip_mm.xy().norm() < bent); // moving back towards the axis
/// # Ok::<(), contikin::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Simulation<const N: usize, H> {
    rod: Rod<N>,
    inertia: [SegmentInertia; N],
    damping: Damping,
    options: DynamicsOptions,
    bdf: BdfAlpha,
    slots: H,
    n_slots: usize,
    by_displacement: bool,
    x: SVector<f64, D>,
    x_previous: SVector<f64, D>,
    x_before: SVector<f64, D>,
    jacobian: Option<SMatrix<f64, D, D>>,
    state: DynamicsState,
    /// The last step's commands and loads (where a continuation starts).
    last: (TendonCommand, Loads),
}

#[cfg(feature = "std")]
impl<const N: usize> Simulation<N, std::vec::Vec<Slot>> {
    /// The simulation of `rod` with `damping` and `options`, starting at rest in the static
    /// equilibrium of `command` and `loads` (an error when the statics find none, or when an
    /// input is out of range).
    pub fn new(
        rod: &Rod<N>,
        damping: Damping,
        options: DynamicsOptions,
        command: &TendonCommand,
        loads: &Loads,
    ) -> Result<Self, Error> {
        options.validate()?;
        let storage = std::vec![Slot::default(); Self::slots_needed(rod, &options)];
        Self::with_storage(rod, damping, options, command, loads, storage)
    }

    /// [`new`](Self::new) for `robot`'s own rod ([`Rod::from_robot`]) and damping
    /// ([`Robot::damping`]).
    ///
    /// [`Robot::damping`]: crate::Robot::damping
    pub fn from_robot(
        robot: &crate::Robot<N>,
        options: DynamicsOptions,
        command: &TendonCommand,
        loads: &Loads,
    ) -> Result<Self, Error> {
        Self::new(
            &Rod::from_robot(robot)?,
            robot.damping(),
            options,
            command,
            loads,
        )
    }
}

impl<const N: usize, H: AsRef<[Slot]> + AsMut<[Slot]>> Simulation<N, H> {
    /// How many [`Slot`]s the grid of `rod` takes with `options`: per segment one at its
    /// start, 7 per arc-length step, 2 per point mass inside it and one at its end.
    pub fn slots_needed(rod: &Rod<N>, options: &DynamicsOptions) -> usize {
        let steps = options.steps_per_segment.max(1);
        rod.segments
            .iter()
            .map(|s| {
                let spans = s.spans(steps);
                let masses = spans.iter().filter(|p| p.mass_at_end_g.is_some()).count();
                let grid: usize = spans.iter().map(|p| p.steps).sum();
                2 + STAGES * grid + 2 * masses
            })
            .sum()
    }

    /// How many points [`backbone_mm`](Self::backbone_mm) gives for `rod` with `options`: the
    /// start of every arc-length step, and the tip.
    pub fn backbone_points(rod: &Rod<N>, options: &DynamicsOptions) -> usize {
        let steps = options.steps_per_segment.max(1);
        1 + rod
            .segments
            .iter()
            .map(|s| s.spans(steps).iter().map(|p| p.steps).sum::<usize>())
            .sum::<usize>()
    }

    /// [`new`](Self::new) with the grid's memory in `storage`, which must hold at least
    /// [`slots_needed`](Self::slots_needed) slots (no allocation: no_std).
    pub fn with_storage(
        rod: &Rod<N>,
        damping: Damping,
        options: DynamicsOptions,
        command: &TendonCommand,
        loads: &Loads,
        storage: H,
    ) -> Result<Self, Error> {
        options.validate()?;
        damping.validate()?;
        if rod.has_friction() {
            return Err(Error::Dynamics {
                reason: "tendon friction (friction_coefficient > 0) is modelled in the statics only: simulate the robot with its tendons' friction_coefficient at 0",
            });
        }
        let n_slots = Self::slots_needed(rod, &options);
        let found = storage.as_ref().len();
        if found < n_slots {
            return Err(Error::WrongLength {
                what: "simulation storage (slots)",
                expected: n_slots,
                found,
            });
        }
        let statics_options = StaticsOptions {
            steps_per_segment: options.steps_per_segment,
            ..StaticsOptions::default()
        };
        let by_displacement = matches!(command, TendonCommand::DisplacementsMm(_));
        let first = match command {
            TendonCommand::TensionsN(t) => rod.solve(t, loads, None, &statics_options)?,
            TendonCommand::DisplacementsMm(d) => {
                rod.solve_displacements(d, loads, None, &statics_options)?
            }
        };
        if !first.converged() {
            return Err(Error::ModelFailed {
                model: "dynamics (its first state, the statics of the first commands)",
                reason: statics_failure(first.status),
            });
        }
        let mut inertia = [SegmentInertia::new(&rod.segments[0], &damping); N];
        for (i, s) in inertia.iter_mut().zip(&rod.segments) {
            *i = SegmentInertia::new(s, &damping);
        }
        let x = rod.start_unknowns(&first, command);
        let mut sim = Self {
            rod: rod.clone(),
            inertia,
            damping,
            options,
            bdf: BdfAlpha::new(options.dt_s, options.alpha),
            slots: storage,
            n_slots,
            by_displacement,
            x,
            x_previous: x,
            x_before: x,
            jacobian: None,
            state: DynamicsState {
                time_s: 0.0,
                tip_mm: first.tip_mm,
                tip_rotation: first.tip_rotation,
                tip_velocity_mm_per_s: Vector3::zeros(),
                tensions_n: first.tensions_n.clone(),
                tendon_displacements_mm: first.tendon_displacements_mm.clone(),
                status: StaticsStatus::Converged,
                residual_n: first.residual_n,
                iterations: 0,
            },
            last: (command.clone(), *loads),
        };
        // The rest state on this grid (the statics' own equations with every time derivative
        // zero), remembered as a past at rest.
        let settled = sim.solve_step(command, loads, true, (x, None))?;
        if !settled.0.converged() {
            return Err(Error::ModelFailed {
                model: "dynamics (its first state, the statics of the first commands)",
                reason: statics_failure(settled.0.status),
            });
        }
        let bdf = sim.bdf;
        for slot in &mut sim.slots.as_mut()[..n_slots] {
            slot.previous = slot.current;
            slot.history = bdf.at_rest(&slot.current);
        }
        sim.state = settled.0;
        sim.x = settled.1;
        sim.x_previous = settled.1;
        sim.x_before = settled.1;
        Ok(sim)
    }

    /// The exponent k·L of single shooting at this time step, Σ over the segments of
    /// L·(ρA·c0²/EI)^¼: a perturbation of the base wrench grows about e^(kL) along the rod
    /// (the rod's bending waves over one time step), so each step's solve loses about
    /// 2·kL/ln 10 digits. Measured: every step converges up to about 13 (a steel cantilever at
    /// 1 ms is 12.3); past 13–16 steps begin to fail (a 1 MPa rod at 10 ms is 16.4), reported
    /// as not converged. A longer `dt_s` lowers it as dt^(−½).
    pub fn shooting_exponent(&self) -> f64 {
        let c0 = self.bdf.c0;
        self.rod
            .segments
            .iter()
            .zip(&self.inertia)
            .map(|(s, i)| {
                let k4 = i.mass_per_mm * c0 * c0 * super::pde::INERTIA_TO_N / s.kbt.x;
                s.length_mm * libm::sqrt(libm::sqrt(k4))
            })
            .sum()
    }

    /// The state now.
    pub fn state(&self) -> &DynamicsState {
        &self.state
    }

    /// The rod simulated.
    pub fn rod(&self) -> &Rod<N> {
        &self.rod
    }

    /// The options.
    pub fn options(&self) -> &DynamicsOptions {
        &self.options
    }

    /// The damping.
    pub fn damping(&self) -> &Damping {
        &self.damping
    }

    /// The backbone now, base to tip (mm, base frame): the start of every arc-length step and
    /// the tip.
    pub fn backbone_mm(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        self.backbone().map(|s| s.point_mm)
    }

    /// The velocity of the backbone's points of [`backbone_mm`](Self::backbone_mm) (mm/s,
    /// base frame).
    pub fn backbone_velocity_mm_per_s(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        self.backbone().map(|s| s.velocity_mm_per_s)
    }

    fn backbone(&self) -> impl Iterator<Item = &Slot> + '_ {
        self.slots.as_ref()[..self.n_slots]
            .iter()
            .filter(|s| s.on_backbone)
    }

    /// Advances the rod by one time step to the `command` and `loads` at its end: one
    /// implicit step, solved from the last three states' quadratic extrapolation (with the last
    /// step's Jacobian). The command must be of the kind the simulation started with (tensions
    /// or displacements). A step whose solve fails is still taken (the best found), its status
    /// saying so.
    pub fn step(
        &mut self,
        command: &TendonCommand,
        loads: &Loads,
    ) -> Result<&DynamicsState, Error> {
        let by_displacement = matches!(command, TendonCommand::DisplacementsMm(_));
        if by_displacement != self.by_displacement {
            return Err(Error::Dynamics {
                reason: if self.by_displacement {
                    "this simulation started under displacement control: command tendon displacements (mm), not tensions"
                } else {
                    "this simulation started under tension control: command tendon tensions (N), not displacements"
                },
            });
        }
        let predicted = self.x * 3.0 - self.x_previous * 3.0 + self.x_before;
        let (mut state, mut x) =
            self.solve_step(command, loads, false, (predicted, self.jacobian))?;
        if !state.converged() {
            // Once more from the last state with fresh differences; then by continuation in
            // the commands and loads, from the last step's to this one's within the same time
            // step (a sudden command, e.g. tendons taken up at once from rest, crosses the
            // kinks of several tendons' conditions at zero tension in one solve).
            let mut iterations = state.iterations;
            let again = self.solve_step(command, loads, false, (self.x, None))?;
            iterations += again.0.iterations;
            let mut best = if again.0.converged() || again.0.residual_n < state.residual_n {
                (again.0, again.1, true)
            } else {
                (state, x, false)
            };
            if !best.0.converged() {
                let (staged, spent) = self.continued(command, loads)?;
                iterations += spent;
                if let Some(found) = staged {
                    best = (found.0, found.1, true);
                } else {
                    best.2 = false;
                }
            }
            if !best.2 {
                // The slots remember the last attempt: remember the best one's instead.
                self.remember(command, loads, &best.1)?;
            }
            (state, x) = (best.0, best.1);
            state.iterations = iterations;
        }
        self.last = (command.clone(), *loads);
        let bdf = self.bdf;
        for slot in &mut self.slots.as_mut()[..self.n_slots] {
            let next = bdf.next_history(&slot.current, &slot.previous, &slot.history);
            slot.previous = slot.current;
            slot.history = next;
        }
        self.x_before = self.x_previous;
        self.x_previous = self.x;
        self.x = x;
        state.time_s = self.state.time_s + self.options.dt_s;
        self.state = state;
        Ok(&self.state)
    }

    /// This time step solved by continuation from the last step's commands and loads to
    /// `command` and `loads`, each stage started from the last (shares growing by half after a
    /// success, halved after a failure, down to [`SMALLEST_SHARE`]): the answer, if one was found, and the
    /// iterations spent.
    #[allow(clippy::type_complexity)]
    fn continued(
        &mut self,
        command: &TendonCommand,
        loads: &Loads,
    ) -> Result<(Option<(DynamicsState, SVector<f64, D>)>, u32), Error> {
        let (from_command, from_loads) = self.last.clone();
        let blend = |a: &TendonValues, b: &TendonValues, share: f64| -> TendonValues {
            a.iter().zip(b).map(|(x, y)| x + (y - x) * share).collect()
        };
        let (mut done, mut increment, mut spent) = (0.0_f64, 0.25_f64, 0);
        let mut at = (self.x, None);
        while increment >= SMALLEST_SHARE {
            let share = (done + increment).min(1.0);
            let staged_command = match (&from_command, command) {
                (TendonCommand::TensionsN(a), TendonCommand::TensionsN(b)) => {
                    TendonCommand::TensionsN(blend(a, b, share))
                }
                (TendonCommand::DisplacementsMm(a), TendonCommand::DisplacementsMm(b)) => {
                    TendonCommand::DisplacementsMm(blend(a, b, share))
                }
                _ => command.clone(),
            };
            let staged_loads = Loads {
                tip_force_n: from_loads.tip_force_n.lerp(&loads.tip_force_n, share),
                tip_moment_nmm: from_loads.tip_moment_nmm.lerp(&loads.tip_moment_nmm, share),
                gravity_mps2: from_loads.gravity_mps2.lerp(&loads.gravity_mps2, share),
            };
            let (state, x) = self.solve_step(&staged_command, &staged_loads, false, at)?;
            spent += state.iterations;
            if !state.converged() {
                increment *= 0.5;
                continue;
            }
            if share >= 1.0 {
                return Ok((Some((state, x)), spent));
            }
            at = (x, self.jacobian);
            done = share;
            increment *= 1.5;
        }
        Ok((None, spent))
    }

    /// Integrates the rod once at the unknowns `x` of this time step, its time-differentiated
    /// variables kept in the slots (no iteration).
    fn remember(
        &mut self,
        command: &TendonCommand,
        loads: &Loads,
        x: &SVector<f64, D>,
    ) -> Result<(), Error> {
        let options = self.options;
        self.options.max_iterations = 0;
        let jacobian = self.jacobian;
        let done = self.solve_step(command, loads, false, (*x, None));
        self.options = options;
        self.jacobian = jacobian;
        done.map(|_| ())
    }

    /// Solves one time step (`at_rest`: the statics on the grid) from `start`, leaving the
    /// answer's time-differentiated variables in the slots' `current`; the new Jacobian is
    /// kept for the next step.
    fn solve_step(
        &mut self,
        command: &TendonCommand,
        loads: &Loads,
        at_rest: bool,
        start: (SVector<f64, D>, Option<SMatrix<f64, D, D>>),
    ) -> Result<(DynamicsState, SVector<f64, D>), Error> {
        let n_tendons = self.rod.n_tendons();
        let (fixed, displacements) = match command {
            TendonCommand::TensionsN(t) => {
                self.rod.check(t, loads)?;
                (Some(t), None)
            }
            TendonCommand::DisplacementsMm(d) => {
                self.rod.check(&[0.0; MAX_TENDONS][..n_tendons], loads)?;
                self.rod.check_displacements(d)?;
                (None, Some(d))
            }
        };
        let active = if displacements.is_some() {
            6 + n_tendons
        } else {
            6
        };
        let scale_tensions: TendonValues = match fixed {
            Some(t) => t.clone(),
            None => self.state.tensions_n.clone(),
        };
        let tolerance = self.options.tolerance * self.rod.load_scale(&scale_tensions, loads);
        let c0 = if at_rest { 0.0 } else { self.bdf.c0 };
        let rod = &self.rod;
        let inertia = &self.inertia;
        let steps = self.options.steps_per_segment;
        let slots = RefCell::new(&mut self.slots.as_mut()[..self.n_slots]);
        let recorded_at: Cell<Option<SVector<f64, D>>> = Cell::new(None);
        let eval = |x: &SVector<f64, D>, coarse: bool| {
            let mut tensions = [0.0; MAX_TENDONS];
            match fixed {
                Some(t) => tensions[..n_tendons].copy_from_slice(t),
                None => {
                    for (t, v) in tensions.iter_mut().zip(&x.as_slice()[6..6 + n_tendons]) {
                        *t = v.max(0.0);
                    }
                }
            }
            let mut borrowed = slots.borrow_mut();
            let mut time = Time {
                c0,
                at_rest,
                slots: &mut borrowed,
                record: !coarse,
            };
            let shot =
                rod.shoot_in_time(inertia, x, &tensions[..n_tendons], loads, steps, &mut time);
            if !coarse {
                recorded_at.set(Some(*x));
            }
            let mut r = SVector::<f64, D>::zeros();
            r.fixed_rows_mut::<6>(0).copy_from(&shot.residual);
            if let Some(d) = displacements {
                for i in 0..n_tendons {
                    r[6 + i] = rod.length_gap(i, &shot, x[6 + i], d[i]);
                }
            }
            (r, shot)
        };
        let outcome = newton::solve(start, active, self.options.max_iterations, tolerance, eval);
        if recorded_at.get() != Some(outcome.x) {
            // The last remembered integration was a rejected trial: remember the answer's.
            let _ = eval(&outcome.x, false);
        }
        self.jacobian = outcome.jacobian;
        let shot = &outcome.payload;
        let residual_n = newton::largest(&outcome.residual);
        let finite = shot.tip.iter().all(|v| v.is_finite());
        let status = if finite || outcome.status != StaticsStatus::Converged {
            outcome.status
        } else {
            StaticsStatus::NonFinite
        };
        let tip = static_part(&shot.tip);
        let tendon_displacements_mm = rod.shot_shortenings(shot);
        let state = DynamicsState {
            time_s: self.state.time_s,
            tip_mm: Vector3::new(tip[0], tip[1], tip[2]),
            tip_rotation: Matrix3::from_column_slice(&tip.as_slice()[3..12]),
            tip_velocity_mm_per_s: velocity(&shot.tip),
            tensions_n: shot.tensions_n[..n_tendons].try_into().unwrap_or_default(),
            tendon_displacements_mm,
            status,
            residual_n,
            iterations: outcome.iterations,
        };
        Ok((state, outcome.x))
    }
}

impl<const N: usize> Rod<N> {
    /// The unknowns of a time step at a statics answer: its base wrench, and under
    /// displacement control each tendon's tension, or its slack (mm) times minus its tension
    /// per millimetre.
    fn start_unknowns(&self, result: &StaticsResult, command: &TendonCommand) -> SVector<f64, D> {
        let mut x = SVector::<f64, D>::zeros();
        x.fixed_rows_mut::<6>(0)
            .copy_from(&self.unknowns(&result.base_force_n, &result.base_moment_nmm));
        if let TendonCommand::DisplacementsMm(d) = command {
            for (i, (&tau, &shortening)) in result
                .tensions_n
                .iter()
                .zip(&result.tendon_displacements_mm)
                .enumerate()
            {
                x[6 + i] = if tau > 0.0 {
                    tau
                } else {
                    -(shortening - d[i]).max(0.0) * self.tension_per_mm(i)
                };
            }
        }
        x
    }

    /// Checks displacement commands: one per tendon, finite, each less than the tendon's
    /// straight length (a tendon cannot be pulled in by more than it is long).
    fn check_displacements(&self, displacements_mm: &[f64]) -> Result<(), Error> {
        if displacements_mm.len() != self.n_tendons() {
            return Err(Error::WrongLength {
                what: "tendon displacements",
                expected: self.n_tendons(),
                found: displacements_mm.len(),
            });
        }
        for (t, &d) in self.tendons.iter().zip(displacements_mm) {
            if !(d.is_finite() && d < t.straight_mm) {
                return Err(Error::PathInput {
                    what: "tendon displacements",
                    reason: "must be finite and shorter than the tendon's straight length (mm)",
                    value: d,
                });
            }
        }
        Ok(())
    }

    /// Tendon `i`'s length condition (N): its tension per millimetre times its unstretched
    /// path plus its slack less the commanded unstretched length. `unknown` is its tension
    /// when positive, minus its slack times its tension per millimetre when negative.
    fn length_gap(&self, i: usize, shot: &Shot, unknown: f64, displacement_mm: f64) -> f64 {
        let t = &self.tendons[i];
        let k = self.tension_per_mm(i);
        let tau = unknown.max(0.0);
        let slack_mm = (-unknown).max(0.0) / k;
        let unstretched = shot.path_lengths_mm[i] / (1.0 + tau * t.compliance_per_n);
        k * (unstretched + slack_mm - (t.straight_mm - displacement_mm))
    }

    /// Each tendon's straight length less its unstretched path at `shot` (mm).
    fn shot_shortenings(&self, shot: &Shot) -> TendonValues {
        self.tendons
            .iter()
            .zip(&shot.path_lengths_mm)
            .zip(&shot.tensions_n)
            .map(|((t, path), tau)| t.straight_mm - path / (1.0 + tau * t.compliance_per_n))
            .collect()
    }

    /// Integrates the rod at one time step from the base wrench in `x` (the statics'
    /// scaling), base fixed (at rest), with every point's time terms from `time`.
    fn shoot_in_time(
        &self,
        inertia: &[SegmentInertia; N],
        x: &SVector<f64, D>,
        tensions_n: &[f64],
        loads: &Loads,
        steps: usize,
        time: &mut Time<'_>,
    ) -> Shot {
        let c0 = time.c0;
        let mut y = State::zeros();
        set_static_part(&mut y, &base_state());
        let wrench = Vector6::from_column_slice(&x.as_slice()[..6]);
        let (n0, m0) = self.wrench_of(&wrench);
        let mut slot = 0;
        self.set_dynamic_wrench(0, &inertia[0], &mut y, &n0, &m0, c0, &time.history(slot));
        time.record(
            slot,
            timed_of(&y, &Vector3::zeros(), &Vector3::zeros()),
            &y,
            false,
        );
        slot += 1;
        let mut paths = [0.0; MAX_TENDONS];
        let n_tendons = self.n_tendons();
        let mut residual = Vector6::zeros();
        let node = |y: &State| timed_of(y, &Vector3::zeros(), &Vector3::zeros());
        for (k, segment) in self.segments.iter().enumerate() {
            let at = &inertia[k];
            let weight = loads.weight_n(segment.mass_per_mm);
            for span in segment.spans(steps) {
                for _ in 0..span.steps {
                    step_staged(
                        &BUTCHER_6,
                        &mut y,
                        &mut paths,
                        n_tendons,
                        span.step_mm,
                        |stage, point| {
                            let here = slot + stage;
                            let rates = self.point_rates(
                                k,
                                at,
                                point,
                                tensions_n,
                                &weight,
                                c0,
                                &time.history(here),
                            );
                            time.record(here, rates.timed, point, stage == 0);
                            (rates.state, rates.path_rates)
                        },
                    );
                    slot += STAGES;
                }
                let mut part = static_part(&y);
                reorthonormalize(&mut part);
                set_static_part(&mut y, &part);
                if let Some(mass_g) = span.mass_at_end_g {
                    // A point mass: the internal force jumps by its weight less its inertia.
                    let history = time.history(slot);
                    let (n, m) = self.dynamic_wrench(k, at, &y, c0, &history);
                    let inertial = acceleration(&y, c0, &history) * (mass_g * INERTIA_TO_N);
                    time.record(slot, node(&y), &y, false);
                    slot += 1;
                    let jump = loads.weight_n(mass_g) - inertial;
                    let history = time.history(slot);
                    self.across_disk(
                        &mut y,
                        static_part,
                        (n - jump, m),
                        (tensions_n, |i| self.tendons[i].last_segment >= k),
                        |y, n, m| self.set_dynamic_wrench(k, at, y, n, m, c0, &history),
                    );
                    time.record(slot, node(&y), &y, false);
                    slot += 1;
                }
            }
            let history = time.history(slot);
            let (n, m) = self.dynamic_wrench(k, at, &y, c0, &history);
            let disk_g = segment.mass_on_end_disk_g();
            let inertial = acceleration(&y, c0, &history) * (disk_g * INERTIA_TO_N);
            time.record(slot, node(&y), &y, k + 1 == N);
            slot += 1;
            let (pull, moment) = self.end_loads(k, &static_part(&y), tensions_n);
            let force = pull + loads.weight_n(disk_g) - inertial;
            if k + 1 < N {
                let history = time.history(slot);
                self.across_disk(
                    &mut y,
                    static_part,
                    (n - force, m - moment),
                    (tensions_n, |i| self.tendons[i].last_segment > k),
                    |y, n, m| {
                        self.set_dynamic_wrench(k + 1, &inertia[k + 1], y, n, m, c0, &history)
                    },
                );
                time.record(slot, node(&y), &y, false);
                slot += 1;
            } else {
                let f = n - force - loads.tip_force_n;
                let l = (m - moment - loads.tip_moment_nmm) / self.length_mm();
                residual = Vector6::new(f.x, f.y, f.z, l.x, l.y, l.z);
            }
        }
        let mut tensions = [0.0; MAX_TENDONS];
        tensions[..tensions_n.len()].copy_from_slice(tensions_n);
        Shot {
            tip: y,
            residual,
            path_lengths_mm: paths,
            tensions_n: tensions,
        }
    }
}

const _: () = assert!(STATE == 24);
