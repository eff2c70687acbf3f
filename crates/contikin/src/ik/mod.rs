//! Inverse kinematics: the public types and options, and the two solvers.
//!
//! - [`robust`]: the default, damped least squares in bending vectors inside the bend limits,
//!   with restarts ([`Robot::solve`]).
//! - [`paper`]: the paper's Newton–Raphson with the Moore–Penrose pseudoinverse (eq. 12),
//!   faithful ([`Robot::solve_paper`]).
//! - [`linalg`]: the small 3 × 3 linear algebra both use.
//! - [`solver`]: each as an object built once from its options, which are checked then
//!   ([`RobustIk`], [`PaperIk`], behind [`IkSolver`]): the way in. The methods of [`Robot`]
//!   (`robot.solve(&target, q0, &IkOptions)`, `robot.solve_paper(..)`) stay as conveniences
//!   that trust their options; paths go through [`TrajectorySolver`](crate::TrajectorySolver)
//!   ([`IkSolver::trajectory`]), which walks any [`IkSolver`]: a new solver is one type.

mod linalg;
mod paper;
mod robust;
mod solver;

pub use solver::{IkSolver, PaperIk, RobustIk};

use nalgebra::Vector3;

use crate::{Config, Robot};

/// The default seed of the restart starts: "contikin" in ASCII.
const DEFAULT_SEED: u64 = 0x636f_6e74_696b_696e;

/// How a solve ended.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IkStatus {
    /// ‖f(q) − target‖ < tolerance, with q inside the bend limits.
    Converged,
    /// The iteration budget ran out while the error was still falling.
    MaxIterations,
    /// Every attempt stalled at a configuration that is not a solution, or the target is
    /// farther from the base than the robot is long: the target is outside the workspace
    /// (the result holds the closest configuration found).
    Unreachable,
    /// The target or the start configuration holds NaN or an infinity.
    NonFiniteInput,
    /// The paper solver's iteration ran off to non-finite values (the result holds the last
    /// finite iterate).
    Diverged,
    /// The paper solver met the tolerance at a configuration outside the bend limits
    /// (θ < 0 or θ > θmax).
    OutsideLimits,
}

impl IkStatus {
    /// A short lower-case name: `"converged"`, `"max-iterations"`, `"unreachable"`,
    /// `"non-finite-input"`, `"diverged"`, `"outside-limits"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::MaxIterations => "max-iterations",
            Self::Unreachable => "unreachable",
            Self::NonFiniteInput => "non-finite-input",
            Self::Diverged => "diverged",
            Self::OutsideLimits => "outside-limits",
        }
    }
}

impl core::fmt::Display for IkStatus {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// What a solve found. `q` is always finite, in the robot's convention, φ in [0, 2π).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkResult<const N: usize> {
    /// The configuration found (the best one, when not converged).
    pub q: Config<N>,
    /// How the solve ended.
    pub status: IkStatus,
    /// Iterations used, over every attempt.
    pub iterations: u32,
    /// Restarts used (0 when the first attempt succeeded).
    pub restarts: u32,
    /// ‖f(q) − target‖ (mm).
    pub residual_mm: f64,
}

impl<const N: usize> IkResult<N> {
    /// True when the status is [`IkStatus::Converged`].
    pub fn converged(&self) -> bool {
        self.status == IkStatus::Converged
    }
}

/// Settings of the robust solver, [`Robot::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IkOptions {
    /// Stop when ‖f(q) − target‖ is below this (mm). Default 1e-6 (the paper's ε).
    pub tolerance_mm: f64,
    /// Iterations per attempt. Default 100 (the paper's N).
    pub max_iterations: u32,
    /// Further attempts after the first one fails: the first from the straight robot (when
    /// the first attempt started elsewhere), then from seeded random starts. Default 12.
    pub max_restarts: u32,
    /// Initial μ in λ = μ·‖e‖² (dimensionless). Default 0.1.
    pub damping: f64,
    /// Largest change of one segment's bending vector in one iteration (rad). Default 1.0.
    pub max_step_rad: f64,
    /// Seed of the restart starts: the same seed gives the same answers on any thread count.
    pub seed: u64,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            tolerance_mm: 1e-6,
            max_iterations: 100,
            max_restarts: 12,
            damping: 0.1,
            max_step_rad: 1.0,
            seed: DEFAULT_SEED,
        }
    }
}

/// The tolerances a solve may ask for, relative to the robot's reach (mm per mm of reach):
/// below 1e-10 the answer is at the level of floating-point rounding of the forward
/// kinematics (reachable targets would be reported unreachable), above 1e-2 "converged" would
/// mean a centimetre off on the paper's robot.
pub const TOLERANCE_BAND_PER_REACH: (f64, f64) = (1e-10, 1e-2);

/// Checks a tolerance (mm) and an iteration count against [`TOLERANCE_BAND_PER_REACH`].
fn check_tolerance(
    tolerance_mm: f64,
    max_iterations: u32,
    reach_mm: f64,
) -> Result<(), crate::Error> {
    let (lo, hi) = TOLERANCE_BAND_PER_REACH;
    let (min, max) = (lo * reach_mm, hi * reach_mm);
    if !(tolerance_mm.is_finite() && (min..=max).contains(&tolerance_mm)) {
        return Err(crate::Error::BadOption {
            name: "tolerance_mm",
            value: tolerance_mm,
            min,
            max,
        });
    }
    if max_iterations == 0 {
        return Err(crate::Error::BadOption {
            name: "max_iterations",
            value: 0.0,
            min: 1.0,
            max: f64::from(u32::MAX),
        });
    }
    Ok(())
}

impl IkOptions {
    /// Checks the options for a robot of reach `reach_mm` ([`Robot::reach_mm`]): tolerance
    /// inside [`TOLERANCE_BAND_PER_REACH`], at least one iteration, damping and step limit
    /// finite and > 0. Every binding and command line calls this before solving.
    ///
    /// # Examples
    /// ```
    /// use contikin::{IkOptions, Robot};
    /// let reach = Robot::paper().reach_mm();
    /// assert!(IkOptions::default().validate(reach).is_ok());
    /// let sloppy = IkOptions { tolerance_mm: 1e300, ..IkOptions::default() };
    /// assert!(sloppy.validate(reach).unwrap_err().to_string().contains("tolerance_mm"));
    /// ```
    pub fn validate(&self, reach_mm: f64) -> Result<(), crate::Error> {
        check_tolerance(self.tolerance_mm, self.max_iterations, reach_mm)?;
        for (name, value) in [
            ("damping", self.damping),
            ("max_step_rad", self.max_step_rad),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(crate::Error::BadOption {
                    name,
                    value,
                    min: 0.0,
                    max: f64::INFINITY,
                });
            }
        }
        Ok(())
    }
}

impl PaperOptions {
    /// Checks the options for a robot of reach `reach_mm`, as [`IkOptions::validate`].
    pub fn validate(&self, reach_mm: f64) -> Result<(), crate::Error> {
        check_tolerance(self.tolerance_mm, self.max_iterations, reach_mm)
    }
}

/// Settings of the paper's solver, [`Robot::solve_paper`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PaperOptions {
    /// ε: stop when ‖f(X) − target‖ is below this (mm). Default 1e-6.
    pub tolerance_mm: f64,
    /// N: most iterations. Default 100.
    pub max_iterations: u32,
}

impl Default for PaperOptions {
    fn default() -> Self {
        Self {
            tolerance_mm: 1e-6,
            max_iterations: 100,
        }
    }
}

/// Which solver to use, with its options: for [`Robot::solve_with`], trajectories and the
/// bindings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solver {
    /// The robust default, [`Robot::solve`].
    Robust(IkOptions),
    /// The paper's eq. (12), [`Robot::solve_paper`].
    Paper(PaperOptions),
}

impl Default for Solver {
    fn default() -> Self {
        Self::Robust(IkOptions::default())
    }
}

impl<const N: usize> Robot<N> {
    /// Solves `target` (mm) with `solver`: [`solve`](Self::solve) from `q0` or the straight
    /// robot, or [`solve_paper`](Self::solve_paper) from `q0` or the straight robot (from
    /// which eq. 12 often runs away: give it a start).
    ///
    /// # Examples
    /// ```
    /// use contikin::{Robot, Solver};
    /// let robot = Robot::paper();
    /// let r = robot.solve_with(&nalgebra::Vector3::new(100.0, -100.0, 230.0), None, &Solver::default());
    /// assert!(r.converged());
    /// ```
    pub fn solve_with(
        &self,
        target: &Vector3<f64>,
        q0: Option<&Config<N>>,
        solver: &Solver,
    ) -> IkResult<N> {
        IkSolver::solve(solver, self, target, q0)
    }

    /// The result for a target or start that is not finite: the start (or the straight
    /// robot) as it is, with a finite residual or +∞.
    pub(crate) fn non_finite_result(&self, target: &Vector3<f64>, q: Config<N>) -> IkResult<N> {
        let residual_mm = (self.tip_position(&q) - target).norm();
        IkResult {
            q: q.wrapped(),
            status: IkStatus::NonFiniteInput,
            iterations: 0,
            restarts: 0,
            residual_mm: if residual_mm.is_finite() {
                residual_mm
            } else {
                f64::INFINITY
            },
        }
    }
}
