//! The robust solver, [`Robot::solve`]. It works in bending vectors u = θ·(cos φ, sin φ), where the position map is
//! smooth through the straight pose and each bend limit is the disk ‖uᵢ‖ ≤ θmax: damped least
//! squares through the 3 × 3 system (J·Jᵀ + λI)·y = e, Δu = Jᵀ·y, with λ = μ·‖e‖²
//! (Levenberg–Marquardt with the Yamashita–Fukushima damping, quadratic near a solution), a
//! step limit, exact projection onto the bend limits, stall detection, and seeded restarts.

use core::f64::consts::TAU;

#[cfg(not(feature = "std"))]
use nalgebra::ComplexField; // float maths (libm) without std
use nalgebra::{Vector2, Vector3};
use rand_xoshiro::SplitMix64;
use rand_xoshiro::rand_core::SeedableRng;

use super::linalg::{damped_step, finite3};
use crate::kinematics::Linearization;
use crate::sampling::uniform;
use crate::{BendingVectors, Config, IkOptions, IkResult, IkStatus, Robot};

/// μ after an accepted step: μ·1/3 (towards Gauss–Newton, quadratic near a solution).
const MU_DECREASE: f64 = 1.0 / 3.0;
/// μ after a rejected step: μ·4 (towards gradient descent with a shorter step).
const MU_INCREASE: f64 = 4.0;
/// μ never falls below this (the step stays defined where J·Jᵀ is singular).
const MU_MIN: f64 = 1e-12;
/// Above this μ the steps are too short to matter: the attempt has stalled.
const MU_MAX: f64 = 1e12;
/// Iterations between progress checks.
const STALL_WINDOW: u32 = 10;
/// An attempt whose error did not fall below this share of the last check's has stalled
/// (less than 10 % progress in [`STALL_WINDOW`] iterations): a local minimum, not a solution.
const STALL_RATIO: f64 = 0.9;
/// A bending vector within this share of θmax² of its limit counts as on the limit.
const ON_LIMIT: f64 = 1e-12;
/// ℓ in the near-solution test `err² < ℓ·tolerance` (mm): Newton's next error is about
/// err²/ℓ with ℓ the tip's curvature scale, about 10 mm on the paper's robot. The test only
/// decides whether a trial's Jacobian is computed at once or on the next iteration: it
/// changes the speed, never the answer.
const NEAR_SOLUTION_SCALE_MM: f64 = 10.0;

/// How one attempt of the robust solver ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum AttemptEnd {
    Converged,
    Stalled,
    OutOfIterations,
}

/// One attempt's outcome: where it ended, linearized, so a warm start can reuse the Jacobian.
#[derive(Clone, Copy, Debug)]
struct Attempt<const N: usize> {
    at: Linearization<N>,
    error_mm: f64,
    iterations: u32,
    end: AttemptEnd,
}

impl<const N: usize> Robot<N> {
    /// One damped-least-squares attempt from `start`. A trial point is linearized at once
    /// (most trials are accepted), except when the error is already so small that the trial
    /// will most likely meet the tolerance: then only its tip is computed.
    fn attempt(&self, target: &Vector3<f64>, start: Linearization<N>, o: &IkOptions) -> Attempt<N> {
        let mut at = start;
        let mut e = target - at.tip;
        let mut err = e.norm();
        let mut mu = o.damping;
        let mut checkpoint = err;
        let mut iterations = 0;
        let end = loop {
            if err < o.tolerance_mm {
                break AttemptEnd::Converged;
            }
            if iterations == o.max_iterations {
                break AttemptEnd::OutOfIterations;
            }
            iterations += 1;
            let j = match at.jacobian {
                Some(j) => j,
                None => *at.jacobian.insert(self.jacobian_u(&at.u)),
            };
            let damping = mu * err * err;
            let Some(mut step) = damped_step(&j, &e, damping) else {
                break AttemptEnd::Stalled;
            };
            // A segment on its bend limit that the step pushes outward is held on the limit
            // circle: its columns lose their radial part, so it can only slide along it (the
            // projection would otherwise undo the step and the attempt stall there).
            let mut held = j;
            let mut holding = false;
            for ((b, u), (s, segment)) in held
                .0
                .iter_mut()
                .zip(&at.u)
                .zip(step.iter().zip(self.segments()))
            {
                let limit = segment.bend_limit_rad;
                if u.norm_squared() >= limit * limit * (1.0 - ON_LIMIT) && u.dot(s) > 0.0 {
                    let n = u / u.norm();
                    *b -= (*b * n) * n.transpose();
                    holding = true;
                }
            }
            if holding {
                match damped_step(&held, &e, damping) {
                    Some(s) => step = s,
                    None => break AttemptEnd::Stalled,
                }
            }
            let largest = step.iter().fold(0.0_f64, |m, s| m.max(s.norm_squared()));
            if largest > o.max_step_rad * o.max_step_rad {
                let scale = o.max_step_rad / largest.sqrt();
                step.iter_mut().for_each(|s| *s *= scale);
            }
            let mut trial = at.u;
            trial.iter_mut().zip(&step).for_each(|(t, s)| *t += s);
            // Near a solution the error squares each step: the trial will most likely meet the
            // tolerance, so its Jacobian is left for later.
            let next = if err * err < NEAR_SOLUTION_SCALE_MM * o.tolerance_mm {
                self.evaluate(trial)
            } else {
                self.linearize(trial)
            };
            let next_e = target - next.tip;
            let next_err = next_e.norm();
            if next_err < err {
                at = next;
                e = next_e;
                err = next_err;
                mu = (mu * MU_DECREASE).max(MU_MIN);
            } else {
                mu *= MU_INCREASE;
                if mu > MU_MAX {
                    break AttemptEnd::Stalled;
                }
            }
            // Too little progress over a window: a local minimum, not a solution.
            if iterations % STALL_WINDOW == 0 {
                if err > STALL_RATIO * checkpoint {
                    break AttemptEnd::Stalled;
                }
                checkpoint = err;
            }
        };
        Attempt {
            at,
            error_mm: err,
            iterations,
            end,
        }
    }

    /// A start for restart `r`: every bending vector uniform in its bend-limit disk, from a
    /// generator seeded by (seed, r) only.
    fn restart_start(&self, seed: u64, r: u32) -> BendingVectors<N> {
        let mut rng =
            SplitMix64::seed_from_u64(seed ^ (u64::from(r)).wrapping_mul(0x9e37_79b9_7f4a_7c15));
        let mut unit = move || uniform(&mut rng);
        core::array::from_fn(|i| {
            let radius = self.segments()[i].bend_limit_rad * unit().sqrt();
            let (s, c) = (TAU * unit()).sin_cos();
            Vector2::new(radius * c, radius * s)
        })
    }

    /// The robust solver from a linearized start, then from seeded restarts: the result, and
    /// where the best attempt ended (linearized, for the next warm start).
    pub(crate) fn solve_from(
        &self,
        target: &Vector3<f64>,
        start: Linearization<N>,
        o: &IkOptions,
    ) -> (IkResult<N>, Linearization<N>) {
        let mut best = self.attempt(target, start, o);
        let mut iterations = best.iterations;
        let mut restarts = 0;
        let beyond_reach = target.norm() > self.reach_mm() + o.tolerance_mm;
        while best.end != AttemptEnd::Converged && restarts < o.max_restarts && !beyond_reach {
            restarts += 1;
            // First restart from the straight robot (the most reliable cold start), unless the
            // attempt began there; then from seeded random starts.
            let from_straight = restarts == 1 && start.u.iter().any(|u| *u != Vector2::zeros());
            let start = if from_straight {
                self.linearize([Vector2::zeros(); N])
            } else {
                self.linearize(self.restart_start(o.seed, restarts))
            };
            let next = self.attempt(target, start, o);
            iterations += next.iterations;
            if next.end == AttemptEnd::Converged || next.error_mm < best.error_mm {
                best = next;
            }
        }
        let status = match best.end {
            AttemptEnd::Converged => IkStatus::Converged,
            _ if beyond_reach => IkStatus::Unreachable,
            AttemptEnd::Stalled => IkStatus::Unreachable,
            AttemptEnd::OutOfIterations => IkStatus::MaxIterations,
        };
        let result = IkResult {
            q: Config::from_bending_vectors(&best.at.u, self.convention()),
            status,
            iterations,
            restarts,
            residual_mm: best.error_mm,
        };
        (result, best.at)
    }

    /// Robust inverse kinematics: a configuration inside the bend limits whose tip is within
    /// `options.tolerance_mm` of `target` (mm), started from `q0` (robot convention) or from the
    /// straight robot. Never panics; the status says what happened.
    ///
    /// # Examples
    /// ```
    /// use contikin::{IkOptions, IkStatus, Robot};
    /// use nalgebra::Vector3;
    /// let robot = Robot::paper();
    /// let target = Vector3::new(100.0, -100.0, 230.0);
    /// let r = robot.solve(&target, None, &IkOptions::default());
    /// assert_eq!(r.status, IkStatus::Converged);
    /// assert!((robot.tip_position(&r.q) - target).norm() < 1e-6);
    /// // (60, −40, 240) mm lies outside the workspace of the bend-limited robot.
    /// let far = robot.solve(&Vector3::new(60.0, -40.0, 240.0), None, &IkOptions::default());
    /// assert_eq!(far.status, IkStatus::Unreachable);
    /// ```
    pub fn solve(
        &self,
        target: &Vector3<f64>,
        q0: Option<&Config<N>>,
        options: &IkOptions,
    ) -> IkResult<N> {
        let start = q0.copied().unwrap_or_default();
        if !finite3(target) || !start.is_finite() {
            return self.non_finite_result(
                target,
                if start.is_finite() {
                    start
                } else {
                    Config::straight()
                },
            );
        }
        let u0 = start.to_bending_vectors(self.convention());
        self.solve_from(target, self.linearize(u0), options).0
    }
}
