//! Task-space trajectories (lines, circles, polylines) and solving them point by point with
//! warm starts, the paper's X₀(tₙ₊₁) = X(tₙ) (§4).

use core::f64::consts::TAU;

use nalgebra::{ComplexField, Vector2, Vector3};

use crate::ik::{Chord, Linearization};
use crate::{BendingVectors, Config, Error, IkOptions, IkResult, IkStatus, PaperOptions, Robot};

/// The largest coordinate a path generator takes (mm, 1000 km): far beyond any robot, and
/// far below where squared distances overflow, so paths never collapse or turn NaN.
pub const MAX_COORDINATE_MM: f64 = 1e9;

fn check_point(p: &Vector3<f64>, what: &'static str) -> Result<(), Error> {
    if let Some(index) = p.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFiniteInput { what, index });
    }
    match p.iter().find(|v| v.abs() > MAX_COORDINATE_MM) {
        Some(&value) => Err(Error::PathInput {
            what,
            reason: "coordinates must lie within +-1e9 mm",
            value,
        }),
        None => Ok(()),
    }
}

fn check_count(n: usize) -> Result<(), Error> {
    if n == 0 {
        return Err(Error::PathInput {
            what: "n",
            reason: "a path needs at least 1 point",
            value: 0.0,
        });
    }
    Ok(())
}

/// `n` points evenly spaced on the segment from `a` to `b` (mm), both ends included (`n = 1`
/// gives `a`).
///
/// # Examples
/// ```
/// use nalgebra::Vector3;
/// // The paper's Fig. 8 line, at t = 0, 0.2, ..., 1 s.
/// let points: Vec<_> = contikin::line(Vector3::new(201.0, 139.0, 104.0), Vector3::new(228.0, -68.0, 104.0), 6)?.collect();
/// assert_eq!(points.len(), 6);
/// assert!((points[5] - Vector3::new(228.0, -68.0, 104.0)).norm() < 1e-12);
/// # Ok::<(), contikin::Error>(())
/// ```
pub fn line(
    a: Vector3<f64>,
    b: Vector3<f64>,
    n: usize,
) -> Result<impl DoubleEndedIterator<Item = Vector3<f64>> + ExactSizeIterator + Clone, Error> {
    check_point(&a, "line start")?;
    check_point(&b, "line end")?;
    check_count(n)?;
    let denominator = (n.max(2) - 1) as f64;
    Ok((0..n).map(move |k| a.lerp(&b, k as f64 / denominator)))
}

/// `n` points evenly spaced around the circle of `radius` (mm) about `center` (mm) in the
/// plane normal to `normal`, counter-clockwise seen from the side `normal` points to, starting
/// on the in-plane axis nearest to +x (+y when `normal` is nearly x). The start is not repeated.
///
/// # Examples
/// ```
/// use nalgebra::Vector3;
/// let c = Vector3::new(0.0, 0.0, 250.0);
/// let points: Vec<_> = contikin::circle(c, 140.0, Vector3::z(), 8)?.collect();
/// assert!(points.iter().all(|p| ((p - c).norm() - 140.0).abs() < 1e-12));
/// assert!((points[0] - Vector3::new(140.0, 0.0, 250.0)).norm() < 1e-12);
/// # Ok::<(), contikin::Error>(())
/// ```
pub fn circle(
    center: Vector3<f64>,
    radius_mm: f64,
    normal: Vector3<f64>,
    n: usize,
) -> Result<impl DoubleEndedIterator<Item = Vector3<f64>> + ExactSizeIterator + Clone, Error> {
    check_point(&center, "circle centre")?;
    if let Some(index) = normal.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFiniteInput {
            what: "circle normal",
            index,
        });
    }
    check_count(n)?;
    if !(radius_mm.is_finite() && radius_mm > 0.0 && radius_mm <= MAX_COORDINATE_MM) {
        return Err(Error::PathInput {
            what: "circle radius_mm",
            reason: "must be > 0 and at most 1e9 mm",
            value: radius_mm,
        });
    }
    // Scaled by its largest component first, so that no length of a finite normal overflows.
    let scale = normal.amax();
    let norm = if scale > 0.0 {
        (normal / scale).norm()
    } else {
        0.0
    };
    if norm.is_nan() || scale == 0.0 || scale * norm < 1e-12 {
        return Err(Error::PathInput {
            what: "circle normal",
            reason: "must have a length of at least 1e-12",
            value: scale * norm,
        });
    }
    let n_hat = normal / scale / norm;
    let seed = if n_hat.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = (seed - n_hat * seed.dot(&n_hat)).normalize();
    let e2 = n_hat.cross(&e1);
    Ok((0..n).map(move |k| {
        let (s, c) = (TAU * k as f64 / n as f64).sin_cos();
        center + (e1 * c + e2 * s) * radius_mm
    }))
}

/// `n` points evenly spaced by arc length along the polyline through `waypoints` (mm), both
/// ends included.
///
/// # Examples
/// ```
/// use nalgebra::Vector3;
/// let w = [Vector3::zeros(), Vector3::new(10.0, 0.0, 0.0), Vector3::new(10.0, 10.0, 0.0)];
/// let points: Vec<_> = contikin::polyline(&w, 5)?.collect();
/// assert!((points[2] - Vector3::new(10.0, 0.0, 0.0)).norm() < 1e-12);
/// # Ok::<(), contikin::Error>(())
/// ```
pub fn polyline(
    waypoints: &[Vector3<f64>],
    n: usize,
) -> Result<impl DoubleEndedIterator<Item = Vector3<f64>> + ExactSizeIterator + Clone + '_, Error> {
    check_count(n)?;
    if waypoints.is_empty() {
        return Err(Error::WrongLength {
            what: "waypoints",
            expected: 1,
            found: 0,
        });
    }
    for p in waypoints {
        check_point(p, "waypoint")?;
    }
    let total: f64 = waypoints.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let denominator = (n.max(2) - 1) as f64;
    Ok((0..n).map(move |k| {
        let mut wanted = total * k as f64 / denominator;
        for w in waypoints.windows(2) {
            let length = (w[1] - w[0]).norm();
            if wanted <= length && length > 0.0 {
                return w[0].lerp(&w[1], wanted / length);
            }
            wanted -= length;
        }
        waypoints[waypoints.len() - 1]
    }))
}

/// Which solver a trajectory uses.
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

/// `u + du`, segment by segment (rad).
fn add<const N: usize>(u: &BendingVectors<N>, du: &BendingVectors<N>) -> BendingVectors<N> {
    core::array::from_fn(|i| u[i] + du[i])
}

/// How far (rad, summed over segments in quadrature) the robot may move from where the chord
/// Jacobian was frozen before it is frozen again: the chord step's contraction factor grows
/// about in proportion, and stays near 1e-2 below this.
const REFREEZE_DISTANCE_RAD: f64 = 0.01;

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

/// Solves targets one after another, each warm-started from the last solution (paper §4):
/// allocation-free, for a controller loop.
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
pub struct TrajectorySolver<'a, const N: usize> {
    robot: &'a Robot<N>,
    solver: Solver,
    /// Warm start for the robust solver: the last solution (or the start), linearized.
    at: Linearization<N>,
    /// The frozen Jacobian for chord steps, while it still works.
    chord: Option<Chord<N>>,
    /// The converged points behind the prediction; emptied by a failed point.
    history: History<N>,
    /// Warm start for the paper solver.
    q: Config<N>,
}

impl<'a, const N: usize> TrajectorySolver<'a, N> {
    /// A solver starting from `q0` (robot convention) or the straight robot.
    pub fn new(robot: &'a Robot<N>, q0: Option<&Config<N>>, solver: Solver) -> Self {
        let q = q0.copied().filter(Config::is_finite).unwrap_or_default();
        Self {
            robot,
            solver,
            at: robot.linearize(q.to_bending_vectors(robot.convention())),
            chord: None,
            history: History::EMPTY,
            q,
        }
    }

    /// Solves `target` (mm) from the previous solution. A point that fails does not move the
    /// warm start, so the next point starts from the last good configuration.
    pub fn step(&mut self, target: &Vector3<f64>) -> IkResult<N> {
        match self.solver {
            Solver::Robust(o) => self.step_robust(target, &o),
            Solver::Paper(o) => {
                let result = self.robot.solve_paper(target, &self.q, &o);
                if result.converged() {
                    self.q = result.q;
                }
                result
            }
        }
    }

    fn step_robust(&mut self, target: &Vector3<f64>, o: &IkOptions) -> IkResult<N> {
        if !target.iter().all(|v| v.is_finite()) {
            let q = Config::from_bending_vectors(&self.at.u, self.robot.convention());
            return self.robot.solve(target, Some(&q), o);
        }
        let start = self.start(target);
        let (mut current, err, chord_steps) = self.chord_steps(target, start, o);
        let result = if err < o.tolerance_mm {
            IkResult {
                q: Config::from_bending_vectors(&current.u, self.robot.convention()),
                status: IkStatus::Converged,
                iterations: chord_steps,
                restarts: 0,
                residual_mm: err,
            }
        } else {
            let (mut result, end) = self.robot.solve_from(target, current, o);
            current = end;
            if result.converged() {
                self.chord = Chord::new(self.robot, &end);
            }
            result.iterations += chord_steps;
            result
        };
        if result.converged() {
            self.remember(target, current);
        } else {
            self.history = History::EMPTY;
        }
        result
    }

    /// The prediction from the history, with only its tip-moving part of the change from the
    /// newest point, if its tip is closer to `target` than the last solution's.
    fn start(&self, target: &Vector3<f64>) -> Linearization<N> {
        let Some(mut predicted) = self.history.predict() else {
            return self.at;
        };
        if let Some(chord) = &self.chord {
            let newest = &self.history.points[0];
            let change = core::array::from_fn(|i| predicted[i] - newest[i]);
            predicted = add(newest, &chord.tip_moving_part(&change));
        }
        let predicted = self.robot.evaluate(predicted);
        let closer =
            (target - predicted.tip).norm_squared() < (target - self.at.tip).norm_squared();
        if closer { predicted } else { self.at }
    }

    /// Chord steps from `start` (at most 3) until the tolerance is met or a step fails to cut
    /// the error tenfold (which unfreezes the Jacobian): where they ended, the error there
    /// (mm) and how many were taken.
    fn chord_steps(
        &mut self,
        target: &Vector3<f64>,
        start: Linearization<N>,
        o: &IkOptions,
    ) -> (Linearization<N>, f64, u32) {
        let (mut current, mut steps) = (start, 0);
        let mut err = (target - current.tip).norm();
        while let Some(chord) = &self.chord {
            if err < o.tolerance_mm || steps >= o.max_iterations.min(3) {
                break;
            }
            let trial = self
                .robot
                .evaluate(add(&current.u, &chord.step(&(target - current.tip))));
            let trial_err = (target - trial.tip).norm();
            steps += 1;
            if trial_err < 0.1 * err {
                current = trial;
                err = trial_err;
            } else {
                self.chord = None;
            }
        }
        (current, err, steps)
    }

    /// Makes the converged `solution` of `target` the warm start: refreezes the chord Jacobian
    /// if the robot has moved too far from it, and adds the chord-corrected solution to the
    /// history.
    fn remember(&mut self, target: &Vector3<f64>, solution: Linearization<N>) {
        let stale = self.chord.as_ref().is_some_and(|c| {
            c.distance_squared(&solution.u) > REFREEZE_DISTANCE_RAD * REFREEZE_DISTANCE_RAD
        });
        if stale {
            self.chord = Chord::new(self.robot, &solution);
        }
        self.history.push(match &self.chord {
            Some(chord) => add(&solution.u, &chord.step(&(target - solution.tip))),
            None => solution.u,
        });
        self.at = solution;
    }
}

#[cfg(feature = "std")]
pub use with_std::*;

#[cfg(feature = "std")]
mod with_std {
    use std::vec::Vec;

    use super::*;
    use crate::TendonValues;

    /// The MG996R's no-load speed, about 60° in 0.17 s (deg/s).
    pub const MG996R_SPEED_DEG_PER_S: f64 = 60.0 / 0.17;

    /// A solved trajectory: one result per target, in order.
    #[derive(Clone, Debug, PartialEq)]
    pub struct TrajectorySolution<const N: usize> {
        /// One result per target; failed points are kept and flagged by their status.
        pub points: Vec<IkResult<N>>,
    }

    /// The largest changes between neighbouring points of a solved trajectory.
    #[derive(Clone, Copy, Debug, Default, PartialEq)]
    pub struct Steps {
        /// Largest ‖Δuᵢ‖ of one segment's bending vector (rad).
        pub max_joint_step_rad: f64,
        /// Largest |Δγ| of one servo (deg).
        pub max_servo_step_deg: f64,
    }

    impl Steps {
        /// The steps from one point (bending vectors, servo angles) to the next.
        fn between<const N: usize>(
            u0: &crate::BendingVectors<N>,
            a0: &[f64],
            u1: &crate::BendingVectors<N>,
            a1: &[f64],
        ) -> Self {
            Self {
                max_joint_step_rad: u0
                    .iter()
                    .zip(u1)
                    .map(|(a, b)| (a - b).norm())
                    .fold(0.0, f64::max),
                max_servo_step_deg: a0
                    .iter()
                    .zip(a1)
                    .map(|(a, b)| (a - b).abs())
                    .fold(0.0, f64::max),
            }
        }

        /// The larger of each.
        fn max(self, other: Self) -> Self {
            Self {
                max_joint_step_rad: self.max_joint_step_rad.max(other.max_joint_step_rad),
                max_servo_step_deg: self.max_servo_step_deg.max(other.max_servo_step_deg),
            }
        }
    }

    /// Servo angles along a solved trajectory and how fast they change.
    #[derive(Clone, Debug, PartialEq)]
    pub struct ServoSchedule {
        /// Servo angles (deg) per point, robot tendon order.
        pub angles_deg: Vec<TendonValues>,
        /// Time between points (s).
        pub dt_s: f64,
        /// Largest |Δγ| over neighbouring points and servos (deg).
        pub max_step_deg: f64,
        /// Largest |Δγ|/dt over neighbouring points and servos (deg/s).
        pub max_speed_deg_per_s: f64,
        /// The speed limit compared against (deg/s).
        pub speed_limit_deg_per_s: f64,
        /// The first servo angle outside its range, if any.
        pub out_of_range: Option<Error>,
    }

    impl ServoSchedule {
        /// True when no servo must turn faster than the limit and none leaves its range.
        pub fn feasible(&self) -> bool {
            self.max_speed_deg_per_s <= self.speed_limit_deg_per_s && self.out_of_range.is_none()
        }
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

        /// Largest change of one segment's bending vector ‖Δuᵢ‖ between neighbouring points
        /// (rad): how far the robot's shape jumps (unlike Δφ, it is small near straight).
        pub fn max_joint_step_rad(&self, robot: &Robot<N>) -> f64 {
            let mut scratch = std::vec![0.0; self.points.len() * robot.n_tendons()];
            self.servo_angles_into(robot, &mut scratch)
                .map_or(0.0, |s| s.max_joint_step_rad)
        }

        /// Writes every point's servo angles (deg, unchecked, `n_tendons` per point, row-major)
        /// into `out`, and returns the largest steps between neighbours. Runs on rayon's pool
        /// in chunks of points; the result does not depend on the thread count.
        pub fn servo_angles_into(&self, robot: &Robot<N>, out: &mut [f64]) -> Result<Steps, Error> {
            use rayon::prelude::*;
            const CHUNK: usize = 1024;
            let width = robot.n_tendons();
            if out.len() != self.points.len() * width {
                return Err(Error::WrongLength {
                    what: "servo angle output",
                    expected: self.points.len() * width,
                    found: out.len(),
                });
            }
            let bending = |k: usize| self.points[k].q.to_bending_vectors(robot.convention());
            let steps = out
                .par_chunks_mut((width * CHUNK).max(1))
                .enumerate()
                .map(|(c, rows)| {
                    let first = c * CHUNK;
                    let mut steps = Steps::default();
                    // The point before the chunk, for the step across its start.
                    let mut before = [0.0; crate::MAX_TENDONS];
                    let mut previous = first.checked_sub(1).map(|k| {
                        let u = bending(k);
                        robot.write_servo_angles_u(&u, &mut before[..width]);
                        u
                    });
                    for i in 0..rows.len() / width.max(1) {
                        let (done, rest) = rows.split_at_mut(i * width);
                        let row = &mut rest[..width];
                        let u = bending(first + i);
                        robot.write_servo_angles_u(&u, row);
                        if let Some(pu) = &previous {
                            let pa = match i {
                                0 => &before[..width],
                                _ => &done[(i - 1) * width..],
                            };
                            steps = steps.max(Steps::between(pu, pa, &u, row));
                        }
                        previous = Some(u);
                    }
                    steps
                })
                .reduce(Steps::default, Steps::max);
            Ok(steps)
        }

        /// Servo angles at every point (paper eq. 8), the largest servo speed at `dt_s` (s)
        /// between points, checked against `speed_limit_deg_per_s` and the servo ranges.
        pub fn servo_schedule(
            &self,
            robot: &Robot<N>,
            dt_s: f64,
            speed_limit_deg_per_s: f64,
        ) -> ServoSchedule {
            let width = robot.n_tendons();
            let mut flat = std::vec![0.0; self.points.len() * width];
            let steps = self.servo_angles_into(robot, &mut flat).unwrap_or_default();
            let angles_deg: Vec<TendonValues> = flat
                .chunks_exact(width.max(1))
                .map(|row| row.iter().copied().collect())
                .collect();
            let out_of_range = angles_deg
                .iter()
                .find_map(|a| robot.check_servo_angles(a).err());
            let max_step = steps.max_servo_step_deg;
            ServoSchedule {
                angles_deg,
                dt_s,
                max_step_deg: max_step,
                max_speed_deg_per_s: max_step / dt_s,
                speed_limit_deg_per_s,
                out_of_range,
            }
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

        /// Solves every target (mm) independently from `q0` or the straight robot, in parallel
        /// on `threads` threads (all cores when `None`). Each result equals what
        /// [`solve`](Self::solve) returns for that target alone, whatever the thread count.
        pub fn solve_batch(
            &self,
            targets: &[Vector3<f64>],
            q0: Option<&Config<N>>,
            options: &IkOptions,
            threads: Option<usize>,
        ) -> Vec<IkResult<N>> {
            use rayon::prelude::*;
            on_threads(threads, || {
                targets
                    .par_iter()
                    .with_min_len(64)
                    .map(|p| self.solve(p, q0, options))
                    .collect()
            })
        }
    }

    /// Runs `f` on a rayon pool of `threads` threads (rayon's global pool when `None`), so
    /// that every parallel part of `f` uses that many. A count above the machine's cores is
    /// clamped to them (the answers do not depend on the count); pools are built once per
    /// count and kept, so at most one per core count. If one cannot be built, `f` runs on the
    /// global pool.
    pub fn on_threads<T: Send>(threads: Option<usize>, f: impl FnOnce() -> T + Send) -> T {
        use std::sync::{Arc, Mutex, OnceLock};
        /// The pools built so far, by thread count.
        type Pools = Mutex<Vec<(usize, Arc<rayon::ThreadPool>)>>;
        static POOLS: OnceLock<Pools> = OnceLock::new();
        // More threads than cores cannot help (the answers do not depend on the count), so the
        // count is clamped to the cores: the cache then holds at most one pool per core count.
        // Looked up once: on Linux it reads the cgroup quota files.
        static CORES: OnceLock<usize> = OnceLock::new();
        let cores =
            || *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, usize::from));
        let Some(t) = threads.map(|t| t.clamp(1, cores())) else {
            // On a worker of the global pool, like `install` below: the parallel parts of `f`
            // are then queued inside the pool instead of each being sent in from outside.
            return rayon::scope(|_| f());
        };
        let pool = {
            let mut pools = POOLS
                .get_or_init(Default::default)
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner);
            match pools.iter().find(|(n, _)| *n == t) {
                Some((_, p)) => Some(p.clone()),
                None => rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .ok()
                    .map(|p| {
                        let p = Arc::new(p);
                        pools.push((t, p.clone()));
                        p
                    }),
            }
        };
        match pool {
            Some(p) => p.install(f),
            None => rayon::scope(|_| f()),
        }
    }
}
