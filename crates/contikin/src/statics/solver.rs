//! The statics solvers as objects built once from their options, which are checked then:
//! holding one means its options are valid for the rod or robot it was built for. Both take
//! one problem at a time, warm-started from the answer to a nearby one ([`WarmSolver`]).

use nalgebra::Vector3;

use super::{InverseStaticsOptions, InverseStaticsResult, Loads, StaticsOptions, StaticsResult};
use crate::{Backbone, Coupling, Error, Robot, Rod, TendonValues};

/// A solver of one problem at a time, from the answer to a nearby problem (the previous
/// point of a path) or cold.
pub trait WarmSolver {
    /// What is asked.
    type Problem;
    /// What is found.
    type Answer;

    /// Solves `problem`, from `start` or cold. Bad input is an error; a solve that does not
    /// converge is an answer whose status says so.
    fn solve(
        &self,
        problem: &Self::Problem,
        start: Option<&Self::Answer>,
    ) -> Result<Self::Answer, Error>;
}

/// How the tendons are commanded (robot order).
#[derive(Clone, Debug, PartialEq)]
pub enum TendonCommand {
    /// Each tendon's tension (N, ≥ 0).
    TensionsN(TendonValues),
    /// Each tendon's shortening (mm, positive = pulled in); each is taut or slack.
    DisplacementsMm(TendonValues),
}

/// The forward statics of one rod: tendon commands and loads in, the rod's equilibrium out.
///
/// # Examples
/// ```
/// use contikin::{TendonCommand, ForwardStatics, Loads, Rod, StaticsOptions, WarmSolver};
/// let rod = Rod::tdcr_modeling();
/// let statics = ForwardStatics::new(&rod, StaticsOptions::default())?;
/// let pull = TendonCommand::TensionsN([1.0, 0.0, 0.0, 0.0, 0.0, 0.0].as_slice().try_into().unwrap());
/// let r = statics.solve(&(pull, Loads::default()), None)?;
/// assert!(r.converged() && r.tip_mm.y > 10.0); // towards the tendon at 90°
/// let sloppy = StaticsOptions { tolerance: 0.1, ..Default::default() };
/// assert!(ForwardStatics::new(&rod, sloppy).is_err());
/// # Ok::<(), contikin::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ForwardStatics<'a, const N: usize> {
    rod: &'a Rod<N>,
    options: StaticsOptions,
}

impl<'a, const N: usize> ForwardStatics<'a, N> {
    /// The solver of `rod` with `options` ([`StaticsOptions::validate`]).
    pub fn new(rod: &'a Rod<N>, options: StaticsOptions) -> Result<Self, Error> {
        options.validate()?;
        Ok(Self { rod, options })
    }

    /// Its options.
    pub fn options(&self) -> &StaticsOptions {
        &self.options
    }

    /// Its rod.
    pub fn rod(&self) -> &'a Rod<N> {
        self.rod
    }

    /// The equilibrium at tendon `tensions_n` (N) ([`Rod::solve`]).
    pub fn tensions(
        &self,
        tensions_n: &[f64],
        loads: &Loads,
        start: Option<&StaticsResult>,
    ) -> Result<StaticsResult, Error> {
        self.rod.solve(tensions_n, loads, start, &self.options)
    }

    /// The equilibrium at tendon shortenings `displacements_mm` (mm)
    /// ([`Rod::solve_displacements`]).
    pub fn displacements(
        &self,
        displacements_mm: &[f64],
        loads: &Loads,
        start: Option<&StaticsResult>,
    ) -> Result<StaticsResult, Error> {
        self.rod
            .solve_displacements(displacements_mm, loads, start, &self.options)
    }
}

impl<const N: usize> WarmSolver for ForwardStatics<'_, N> {
    type Problem = (TendonCommand, Loads);
    type Answer = StaticsResult;

    fn solve(
        &self,
        (command, loads): &(TendonCommand, Loads),
        start: Option<&StaticsResult>,
    ) -> Result<StaticsResult, Error> {
        match command {
            TendonCommand::TensionsN(t) => self.tensions(t, loads, start),
            TendonCommand::DisplacementsMm(d) => self.displacements(d, loads, start),
        }
    }
}

/// The inverse statics of one robot: a target and loads in, the tendon commands that put the
/// loaded tip there out ([`Rod::solve_inverse`]). It owns the robot's rod, so that the two
/// cannot disagree.
///
/// # Examples
/// ```
/// use contikin::{InverseStatics, InverseStaticsOptions, Loads, Robot, WarmSolver};
/// use nalgebra::Vector3;
/// let robot = Robot::tdcr_modeling();
/// let inverse = InverseStatics::new(&robot, InverseStaticsOptions::default())?;
/// let sag = Loads { tip_force_n: Vector3::new(0.0, 0.0, -0.05), ..Loads::default() };
/// let r = inverse.solve(&(Vector3::new(40.0, 30.0, 170.0), sag), None)?;
/// assert!(r.converged && r.residual_mm < 1e-3);
/// let next = inverse.solve(&(Vector3::new(41.0, 30.0, 170.0), sag), Some(&r))?;
/// assert!(next.converged && next.iterations < r.iterations);
/// # Ok::<(), contikin::Error>(())
/// ```
#[derive(Clone, Debug, PartialEq)]
pub struct InverseStatics<const N: usize> {
    /// The robot, with pass-through coupling (the rod's tendons run through every segment up
    /// to their own).
    map: Robot<N>,
    rod: Rod<N>,
    options: InverseStaticsOptions,
}

impl<const N: usize> InverseStatics<N> {
    /// The solver of `robot` with its own backbone ([`Rod::from_robot`]) and `options`
    /// ([`InverseStaticsOptions::validate`]); its tendons must bend every segment every way.
    pub fn new(robot: &Robot<N>, options: InverseStaticsOptions) -> Result<Self, Error> {
        Self::with_rod(robot, Rod::from_robot(robot)?, options)
    }

    /// The solver of `robot` with `backbones[i]` for segment i ([`Rod::new`]).
    pub fn with_backbones(
        robot: &Robot<N>,
        backbones: [Backbone; N],
        options: InverseStaticsOptions,
    ) -> Result<Self, Error> {
        Self::with_rod(robot, Rod::new(robot, backbones)?, options)
    }

    fn with_rod(
        robot: &Robot<N>,
        rod: Rod<N>,
        options: InverseStaticsOptions,
    ) -> Result<Self, Error> {
        options.validate(robot.reach_mm())?;
        rod.check_spans()?;
        Ok(Self {
            map: robot.clone().with_coupling(Coupling::PassThrough),
            rod,
            options,
        })
    }

    /// Its options.
    pub fn options(&self) -> &InverseStaticsOptions {
        &self.options
    }

    /// Its rod.
    pub fn rod(&self) -> &Rod<N> {
        &self.rod
    }

    /// This solver from the tendons' friction history `previous` left ([`Rod::with_history`]):
    /// its answers are the commands that put the tip on target when the move starts there,
    /// each tendon sticking or sliding the way the move takes it (the robot's own from where
    /// it came). Without friction, the solver as it is.
    pub fn with_history(&self, previous: &StaticsResult) -> Self {
        Self {
            map: self.map.clone(),
            rod: self.rod.with_history(previous),
            options: self.options,
        }
    }

    /// [`with_history`](Self::with_history) from the friction part of a result alone.
    pub fn with_friction_state(&self, state: &super::FrictionState) -> Self {
        Self {
            map: self.map.clone(),
            rod: self.rod.with_friction_state(state),
            options: self.options,
        }
    }

    /// The commands for `target` (mm) under `loads`, from `start` or the constant-curvature
    /// answer.
    pub fn solve_target(
        &self,
        target: &Vector3<f64>,
        loads: &Loads,
        start: Option<&InverseStaticsResult<N>>,
    ) -> Result<InverseStaticsResult<N>, Error> {
        self.rod
            .inverse(&self.map, target, loads, start, &self.options)
    }
}

impl<const N: usize> WarmSolver for InverseStatics<N> {
    type Problem = (Vector3<f64>, Loads);
    type Answer = InverseStaticsResult<N>;

    fn solve(
        &self,
        (target, loads): &(Vector3<f64>, Loads),
        start: Option<&InverseStaticsResult<N>>,
    ) -> Result<InverseStaticsResult<N>, Error> {
        self.solve_target(target, loads, start)
    }
}
