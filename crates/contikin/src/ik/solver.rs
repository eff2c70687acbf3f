//! Inverse-kinematics solvers as objects built once from their options, which are checked
//! then (the shape of openrr/k's `JacobianIkSolver`): holding one means its options are valid
//! for the robot it was built for, so no call on it can start from a bad tolerance.

use nalgebra::Vector3;

use crate::{
    Config, Error, IkOptions, IkResult, PaperOptions, Robot, Solver, TrajectorySolver, Walk,
};

/// An inverse-kinematics solver: a target in, a configuration out. A new solver is one type
/// implementing [`solve`](Self::solve); the trajectory walker ([`TrajectorySolver`]) takes it
/// as it is.
pub trait IkSolver<const N: usize> {
    /// Solves `target` (mm) from `q0` (None: the solver's own start).
    fn solve(&self, robot: &Robot<N>, target: &Vector3<f64>, q0: Option<&Config<N>>)
    -> IkResult<N>;

    /// Solves the next point `target` (mm) of a path from where `walk` stands, and moves the
    /// walk on if it converged. By default: [`solve`](Self::solve) from the last good
    /// configuration. The robust solver predicts and takes chord steps instead.
    fn step_along(
        &self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        walk: &mut Walk<N>,
    ) -> IkResult<N> {
        let result = self.solve(robot, target, Some(walk.last()));
        walk.accept(&result);
        result
    }

    /// A walker along a path with this solver, warm-started point to point from `q0` or the
    /// straight robot (paper §4).
    fn trajectory<'a>(
        &self,
        robot: &'a Robot<N>,
        q0: Option<&Config<N>>,
    ) -> TrajectorySolver<'a, N, Self>
    where
        Self: Sized + Clone,
    {
        TrajectorySolver::new(robot, q0, self.clone())
    }
}

/// The robust solver ([`Robot::solve`]) with options checked for its robot.
///
/// # Examples
/// ```
/// use contikin::{IkOptions, IkSolver, Robot, RobustIk};
/// let robot = Robot::paper();
/// let ik = RobustIk::new(&robot, IkOptions::default())?;
/// let r = ik.solve(&robot, &contikin::nalgebra::Vector3::new(100.0, -100.0, 230.0), None);
/// assert!(r.converged());
/// let sloppy = IkOptions { tolerance_mm: 50.0, ..IkOptions::default() };
/// assert!(RobustIk::new(&robot, sloppy).unwrap_err().to_string().contains("tolerance_mm"));
/// # Ok::<(), contikin::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RobustIk {
    options: IkOptions,
}

impl RobustIk {
    /// The solver with `options`, checked for `robot` ([`IkOptions::validate`]).
    pub fn new<const N: usize>(robot: &Robot<N>, options: IkOptions) -> Result<Self, Error> {
        options.validate(robot.reach_mm())?;
        Ok(Self { options })
    }

    /// Its options.
    pub fn options(&self) -> &IkOptions {
        &self.options
    }
}

impl<const N: usize> IkSolver<N> for RobustIk {
    fn solve(
        &self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        q0: Option<&Config<N>>,
    ) -> IkResult<N> {
        robot.solve(target, q0, &self.options)
    }

    fn step_along(
        &self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        walk: &mut Walk<N>,
    ) -> IkResult<N> {
        walk.step_robust(robot, target, &self.options)
    }
}

/// The paper's eq. (12) ([`Robot::solve_paper`]) with options checked for its robot; it
/// starts from `q0` or the straight robot (from which eq. 12 often runs away: give it a
/// start).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperIk {
    options: PaperOptions,
}

impl PaperIk {
    /// The solver with `options`, checked for `robot` ([`PaperOptions::validate`]).
    pub fn new<const N: usize>(robot: &Robot<N>, options: PaperOptions) -> Result<Self, Error> {
        options.validate(robot.reach_mm())?;
        Ok(Self { options })
    }

    /// Its options.
    pub fn options(&self) -> &PaperOptions {
        &self.options
    }
}

impl<const N: usize> IkSolver<N> for PaperIk {
    fn solve(
        &self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        q0: Option<&Config<N>>,
    ) -> IkResult<N> {
        robot.solve_paper(target, &q0.copied().unwrap_or_default(), &self.options)
    }
}

/// The enum of the two solvers with unchecked options ([`Solver::check`] checks them): each
/// answers as its object does.
impl<const N: usize> IkSolver<N> for Solver {
    fn solve(
        &self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        q0: Option<&Config<N>>,
    ) -> IkResult<N> {
        match *self {
            Solver::Robust(options) => RobustIk { options }.solve(robot, target, q0),
            Solver::Paper(options) => PaperIk { options }.solve(robot, target, q0),
        }
    }

    fn step_along(
        &self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        walk: &mut Walk<N>,
    ) -> IkResult<N> {
        match *self {
            Solver::Robust(options) => RobustIk { options }.step_along(robot, target, walk),
            Solver::Paper(options) => PaperIk { options }.step_along(robot, target, walk),
        }
    }
}

impl Solver {
    /// Checks this solver's options for `robot`, as [`RobustIk::new`] and [`PaperIk::new`] do.
    pub fn check<const N: usize>(&self, robot: &Robot<N>) -> Result<(), Error> {
        match self {
            Solver::Robust(o) => o.validate(robot.reach_mm()),
            Solver::Paper(o) => o.validate(robot.reach_mm()),
        }
    }
}
