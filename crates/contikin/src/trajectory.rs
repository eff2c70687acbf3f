//! Solving a path point by point with warm starts, the paper's X₀(tₙ₊₁) = X(tₙ) (§4).

#[cfg(not(feature = "std"))]
use nalgebra::ComplexField; // float maths (libm) without std
use nalgebra::{Matrix3, Vector2, Vector3};

use crate::kinematics::Linearization;
use crate::{
    BendingVectors, Config, IkOptions, IkResult, IkSolver, IkStatus, Jacobian, Robot, Solver,
};

/// `u + du`, segment by segment (rad).
fn add<const N: usize>(u: &BendingVectors<N>, du: &BendingVectors<N>) -> BendingVectors<N> {
    core::array::from_fn(|i| u[i] + du[i])
}

/// How far (rad, summed over segments in quadrature) the robot may move from where the chord
/// Jacobian was frozen before it is frozen again: the chord step's contraction factor grows
/// about in proportion, and stays near 1e-2 below this.
const REFREEZE_DISTANCE_RAD: f64 = 0.01;

/// Most chord steps per point: a good prediction needs one or two; more would cost what a
/// fresh Newton solve costs.
const MAX_CHORD_STEPS: u32 = 3;

/// A chord step is kept only when it cuts the error by this factor (tenfold): a contraction
/// weaker than that means the frozen Jacobian is too far from the current shape.
const CHORD_CONTRACTION: f64 = 0.1;

/// λ of the frozen Gram matrix, as a share of its trace: invertible where J loses rank, and
/// nine digits below the step's scale elsewhere.
const CHORD_DAMPING_PER_TRACE: f64 = 1e-9;

/// The last converged solutions, newest first, each corrected by one chord step computed from
/// its known residual (no forward kinematics): extrapolating the corrected points instead of
/// the accepted ones keeps each accepted residual (up to the tolerance) from being amplified
/// into the next prediction.
#[derive(Clone, Copy, Debug)]
struct History<const N: usize> {
    points: [BendingVectors<N>; 3],
    len: usize,
}

impl<const N: usize> History<N> {
    const EMPTY: Self = Self {
        points: [[Vector2::new(0.0, 0.0); N]; 3],
        len: 0,
    };

    fn push(&mut self, u: BendingVectors<N>) {
        self.points = [u, self.points[0], self.points[1]];
        self.len = (self.len + 1).min(3);
    }

    /// The next point by polynomial extrapolation through the last two or three: the secant
    /// `2·u₀ − u₁`, or the quadratic `3·u₀ − 3·u₁ + u₂` (rad).
    fn predict(&self) -> Option<BendingVectors<N>> {
        let [u0, u1, u2] = &self.points;
        match self.len {
            2 => Some(core::array::from_fn(|i| u0[i] * 2.0 - u1[i])),
            3 => Some(core::array::from_fn(|i| (u0[i] - u1[i]) * 3.0 + u2[i])),
            _ => None,
        }
    }
}

/// Where a walk along a path stands: the warm start the next point is solved from. Every
/// solver steps from the last good configuration; the robust solver also keeps its
/// linearization there, a frozen chord Jacobian and the converged points behind its
/// prediction ([`IkSolver::step_along`](crate::IkSolver::step_along)).
#[derive(Clone, Debug)]
pub struct Walk<const N: usize> {
    /// The last solution (or the start), linearized: made when the robust solver needs it.
    at: Option<Linearization<N>>,
    /// The frozen Jacobian for chord steps, while it still works.
    chord: Option<Chord<N>>,
    /// The converged points behind the prediction; emptied by a failed point.
    history: History<N>,
    /// The last solution (or the start), robot convention.
    q: Config<N>,
}

impl<const N: usize> Walk<N> {
    /// A walk starting from `q0` (robot convention; a non-finite one is ignored) or the
    /// straight robot.
    pub fn new(q0: Option<&Config<N>>) -> Self {
        let q = q0.copied().filter(Config::is_finite).unwrap_or_default();
        Self {
            at: None,
            chord: None,
            history: History::EMPTY,
            q,
        }
    }

    /// The configuration the next point starts from: the last solution, or the start.
    pub fn last(&self) -> &Config<N> {
        &self.q
    }

    /// Takes `result` as the next point's start if it converged (a failed point leaves the
    /// walk where it was): how a solver without a walk of its own steps.
    pub fn accept(&mut self, result: &IkResult<N>) {
        if result.converged() {
            self.q = result.q;
            self.at = None;
            self.chord = None;
            self.history = History::EMPTY;
        }
    }

    /// The robust solver's step (the [`TrajectorySolver`] docs say how).
    pub(crate) fn step_robust(
        &mut self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        o: &IkOptions,
    ) -> IkResult<N> {
        if !target.iter().all(|v| v.is_finite()) {
            return robot.solve(target, Some(&self.q), o);
        }
        let at = *self
            .at
            .get_or_insert_with(|| robot.linearize(self.q.to_bending_vectors(robot.convention())));
        let start = self.start(robot, target, at);
        let (mut current, err, chord_steps) = self.chord_steps(robot, target, start, o);
        let result = if err < o.tolerance_mm {
            IkResult {
                q: Config::from_bending_vectors(&current.u, robot.convention()),
                status: IkStatus::Converged,
                iterations: chord_steps,
                restarts: 0,
                residual_mm: err,
            }
        } else {
            let (mut result, end) = robot.solve_from(target, current, o);
            current = end;
            if result.converged() {
                self.chord = Chord::new(robot, &end);
            }
            result.iterations += chord_steps;
            result
        };
        if result.converged() {
            self.remember(robot, target, current, result.q);
        } else {
            self.history = History::EMPTY;
        }
        result
    }

    /// The prediction from the history, with only its tip-moving part of the change from the
    /// newest point, if its tip is closer to `target` than the last solution's.
    fn start(
        &self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        at: Linearization<N>,
    ) -> Linearization<N> {
        let Some(mut predicted) = self.history.predict() else {
            return at;
        };
        if let Some(chord) = &self.chord {
            let newest = &self.history.points[0];
            let change = core::array::from_fn(|i| predicted[i] - newest[i]);
            predicted = add(newest, &chord.tip_moving_part(&change));
        }
        let predicted = robot.evaluate(predicted);
        let closer = (target - predicted.tip).norm_squared() < (target - at.tip).norm_squared();
        if closer { predicted } else { at }
    }

    /// Chord steps from `start` (at most [`MAX_CHORD_STEPS`]) until the tolerance is met or a
    /// step fails to cut the error by [`CHORD_CONTRACTION`] (which unfreezes the Jacobian):
    /// where they ended, the error there (mm) and how many were taken.
    fn chord_steps(
        &mut self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        start: Linearization<N>,
        o: &IkOptions,
    ) -> (Linearization<N>, f64, u32) {
        let (mut current, mut steps) = (start, 0);
        let mut err = (target - current.tip).norm();
        while let Some(chord) = &self.chord {
            if err < o.tolerance_mm || steps >= o.max_iterations.min(MAX_CHORD_STEPS) {
                break;
            }
            let trial = robot.evaluate(add(&current.u, &chord.step(&(target - current.tip))));
            let trial_err = (target - trial.tip).norm();
            steps += 1;
            if trial_err < CHORD_CONTRACTION * err {
                current = trial;
                err = trial_err;
            } else {
                self.chord = None;
            }
        }
        (current, err, steps)
    }

    /// Makes the converged `solution` (configuration `q`) of `target` the warm start:
    /// refreezes the chord Jacobian if the robot has moved too far from it, and adds the
    /// chord-corrected solution to the history.
    fn remember(
        &mut self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        solution: Linearization<N>,
        q: Config<N>,
    ) {
        let stale = self.chord.as_ref().is_some_and(|c| {
            c.distance_squared(&solution.u) > REFREEZE_DISTANCE_RAD * REFREEZE_DISTANCE_RAD
        });
        if stale {
            self.chord = Chord::new(robot, &solution);
        }
        self.history.push(match &self.chord {
            Some(chord) => add(&solution.u, &chord.step(&(target - solution.tip))),
            None => solution.u,
        });
        self.at = Some(solution);
        self.q = q;
    }
}

/// Solves targets one after another with any [`IkSolver`], each warm-started from the last
/// solution (paper §4): allocation-free, for a controller loop. A solver steps as its
/// [`IkSolver::step_along`] says; by default from the last good configuration.
///
/// With the robust solver the start is a prediction extrapolated from the last two or three
/// converged points (quadratic once there are three), when its tip is closer to the target
/// than the last solution's. Only the part of the extrapolated change that moves the tip is
/// kept, so the redundant arm's shape does not coast along the Jacobian's null space: walking
/// a path back and forth retraces the same shapes. The start is corrected by chord steps:
/// Newton steps with a Jacobian frozen at an earlier solution, whose factorization serves many
/// points and is refrozen once the robot has moved 0.01 rad from it. Only when a chord step
/// fails to cut the error tenfold does the full solver run (and refreeze the Jacobian at its
/// answer). On a densely sampled path most predictions already meet the tolerance: one forward
/// kinematics per point. The paper solver keeps the paper's X₀(tₙ₊₁) = X(tₙ).
///
/// # Examples
/// ```
/// use contikin::{Robot, Solver, TrajectorySolver};
/// use nalgebra::Vector3;
/// let robot = Robot::paper();
/// let mut solver = TrajectorySolver::new(&robot, None, Solver::default());
/// for p in contikin::line(Vector3::new(201.0, 139.0, 104.0), Vector3::new(228.0, -68.0, 104.0), 6)? {
///     assert!(solver.step(&p).converged());
/// }
/// # Ok::<(), contikin::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct TrajectorySolver<'a, const N: usize, S: IkSolver<N> = Solver> {
    robot: &'a Robot<N>,
    solver: S,
    walk: Walk<N>,
}

impl<'a, const N: usize, S: IkSolver<N>> TrajectorySolver<'a, N, S> {
    /// A walker with `solver` starting from `q0` (robot convention) or the straight robot.
    pub fn new(robot: &'a Robot<N>, q0: Option<&Config<N>>, solver: S) -> Self {
        Self {
            robot,
            solver,
            walk: Walk::new(q0),
        }
    }

    /// Solves `target` (mm) from the previous solution. A point that fails does not move the
    /// warm start, so the next point starts from the last good configuration.
    pub fn step(&mut self, target: &Vector3<f64>) -> IkResult<N> {
        self.solver.step_along(self.robot, target, &mut self.walk)
    }

    /// The solver, giving the walker up.
    pub fn into_solver(self) -> S {
        self.solver
    }
}

/// A frozen Jacobian with its inverted damped Gram matrix, for chord (simplified Newton) steps
/// `Δu = Jᵀ·(J·Jᵀ + λI)⁻¹·e` along a densely sampled path: one factorization serves many
/// points while the robot's shape changes little.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Chord<const N: usize> {
    /// Where the Jacobian was frozen (rad).
    frozen_at: BendingVectors<N>,
    jacobian: Jacobian<N>,
    /// (J·Jᵀ + λI)⁻¹ (1/mm²).
    inverse_gram: Matrix3<f64>,
}

impl<const N: usize> Chord<N> {
    /// Freezes the Jacobian of the robot at `at` (computing it if `at` has none);
    /// λ = [`CHORD_DAMPING_PER_TRACE`]·trace(J·Jᵀ) keeps a rank-deficient J invertible.
    pub(crate) fn new(robot: &Robot<N>, at: &Linearization<N>) -> Option<Self> {
        let jacobian = match at.jacobian {
            Some(j) => j,
            None => robot.jacobian_u(&at.u),
        };
        let gram = jacobian.gram();
        let factor =
            (gram + Matrix3::identity() * (CHORD_DAMPING_PER_TRACE * gram.trace())).cholesky()?;
        Some(Self {
            frozen_at: at.u,
            jacobian,
            inverse_gram: factor.inverse(),
        })
    }

    /// The part of the bending-vector change `du` (rad) that moves the tip to first order:
    /// its projection J⁺·J·du onto the frozen Jacobian's row space. What is removed moves the
    /// robot's shape without moving its tip (the null space of the redundant arm).
    pub(crate) fn tip_moving_part(&self, du: &BendingVectors<N>) -> BendingVectors<N> {
        let moved = self
            .jacobian
            .0
            .iter()
            .zip(du)
            .fold(Vector3::zeros(), |acc, (b, d)| acc + b * d);
        self.step(&moved)
    }

    /// Squared distance (rad²) from `u` to where the Jacobian was frozen.
    pub(crate) fn distance_squared(&self, u: &BendingVectors<N>) -> f64 {
        u.iter()
            .zip(&self.frozen_at)
            .map(|(a, b)| (a - b).norm_squared())
            .sum()
    }

    /// The chord step for the task-space error `e` (mm): bending-vector change (rad).
    pub(crate) fn step(&self, e: &Vector3<f64>) -> BendingVectors<N> {
        let y = self.inverse_gram * e;
        self.jacobian.0.map(|b| b.transpose() * y)
    }
}

#[cfg(feature = "std")]
pub use with_std::*;

#[cfg(feature = "std")]
mod with_std {
    use std::vec::Vec;

    use nalgebra::Vector3;

    use crate::{Config, IkResult, Robot, Solver, TrajectorySolver};

    /// A solved trajectory: one result per target, in order.
    #[derive(Clone, Debug, PartialEq)]
    pub struct TrajectorySolution<const N: usize> {
        /// One result per target; failed points are kept and flagged by their status.
        pub points: Vec<IkResult<N>>,
    }

    impl<const N: usize> TrajectorySolution<N> {
        /// True when every point converged.
        pub fn all_converged(&self) -> bool {
            self.points.iter().all(IkResult::converged)
        }

        /// Indices of the points that did not converge.
        pub fn failures(&self) -> impl Iterator<Item = usize> + '_ {
            self.points
                .iter()
                .enumerate()
                .filter(|(_, r)| !r.converged())
                .map(|(i, _)| i)
        }
    }

    impl<const N: usize> Robot<N> {
        /// Solves `targets` (mm) in order, each warm-started from the previous solution
        /// (paper §4), the first from `q0` or the straight robot.
        ///
        /// # Examples
        /// ```
        /// use contikin::{Robot, Solver};
        /// use nalgebra::Vector3;
        /// let robot = Robot::paper();
        /// let line = contikin::line(Vector3::new(201.0, 139.0, 104.0), Vector3::new(228.0, -68.0, 104.0), 1000)?;
        /// let solution = robot.solve_trajectory(line, None, Solver::default());
        /// assert!(solution.all_converged());
        /// assert!(solution.max_joint_step_rad(&robot) < 0.01);
        /// # Ok::<(), contikin::Error>(())
        /// ```
        pub fn solve_trajectory(
            &self,
            targets: impl IntoIterator<Item = Vector3<f64>>,
            q0: Option<&Config<N>>,
            solver: Solver,
        ) -> TrajectorySolution<N> {
            let mut s = TrajectorySolver::new(self, q0, solver);
            TrajectorySolution {
                points: targets.into_iter().map(|p| s.step(&p)).collect(),
            }
        }
    }
}
