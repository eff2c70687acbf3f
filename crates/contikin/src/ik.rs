//! Inverse kinematics: the paper's Newton–Raphson with the Moore–Penrose pseudoinverse
//! (eq. 12), faithful, and a robust default solver.
//!
//! The robust solver works in bending vectors u = θ·(cos φ, sin φ), where the position map is
//! smooth through the straight pose and each bend limit is the disk ‖uᵢ‖ ≤ θmax: damped least
//! squares through the 3 × 3 system (J·Jᵀ + λI)·y = e, Δu = Jᵀ·y, with λ = μ·‖e‖²
//! (Levenberg–Marquardt with the Yamashita–Fukushima damping, quadratic near a solution), a
//! step limit, exact projection onto the bend limits, stall detection, and seeded restarts.

use core::f64::consts::TAU;

use nalgebra::{ComplexField, Matrix3, SymmetricEigen, Vector2, Vector3};
use rand_xoshiro::SplitMix64;
use rand_xoshiro::rand_core::SeedableRng;

use crate::sampling::uniform;
use crate::{BendingVectors, Config, Jacobian, Robot};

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
            seed: 0x636f_6e74_696b_696e,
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

/// How one attempt of the robust solver ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum AttemptEnd {
    Converged,
    Stalled,
    OutOfIterations,
}

/// The robot at u: the tip (mm) there and, once needed, the bending-vector Jacobian (mm/rad).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Linearization<const N: usize> {
    pub(crate) u: BendingVectors<N>,
    pub(crate) tip: Vector3<f64>,
    pub(crate) jacobian: Option<Jacobian<N>>,
}

/// One attempt's outcome: where it ended, linearized, so a warm start can reuse the Jacobian.
#[derive(Clone, Copy, Debug)]
struct Attempt<const N: usize> {
    at: Linearization<N>,
    error_mm: f64,
    iterations: u32,
    end: AttemptEnd,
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
    /// λ = 1e-9·trace(J·Jᵀ) keeps a rank-deficient J invertible.
    pub(crate) fn new(robot: &Robot<N>, at: &Linearization<N>) -> Option<Self> {
        let jacobian = match at.jacobian {
            Some(j) => j,
            None => robot.jacobian_u(&at.u),
        };
        let gram = jacobian.gram();
        let factor = (gram + Matrix3::identity() * (1e-9 * gram.trace())).cholesky()?;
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

/// The damped-least-squares step `Jᵀ·(J·Jᵀ + (λ + floor)·I)⁻¹·e` in bending vectors (rad) for
/// the task-space error `e` (mm); the floor, 1e-12·trace(J·Jᵀ), keeps a rank-deficient J
/// solvable. None when the system is singular to working precision.
fn damped_step<const N: usize>(
    j: &Jacobian<N>,
    e: &Vector3<f64>,
    damping: f64,
) -> Option<BendingVectors<N>> {
    let gram = j.gram();
    let a = gram + Matrix3::identity() * (damping + 1e-12 * gram.trace());
    let y = solve_symmetric3(&a, e)?;
    Some(j.0.map(|b| b.transpose() * y))
}

/// Solves the symmetric positive definite 3 × 3 system `a·y = e` by the adjugate (one
/// division); None when `a` is not positive definite to working precision.
fn solve_symmetric3(a: &Matrix3<f64>, e: &Vector3<f64>) -> Option<Vector3<f64>> {
    let (a00, a01, a02, a11, a12, a22) = (
        a[(0, 0)],
        a[(0, 1)],
        a[(0, 2)],
        a[(1, 1)],
        a[(1, 2)],
        a[(2, 2)],
    );
    let c00 = a11 * a22 - a12 * a12;
    let c01 = a02 * a12 - a01 * a22;
    let c02 = a01 * a12 - a02 * a11;
    let c11 = a00 * a22 - a02 * a02;
    let c12 = a01 * a02 - a00 * a12;
    let c22 = a00 * a11 - a01 * a01;
    let det = a00 * c00 + a01 * c01 + a02 * c02;
    if !(det > 0.0 && det.is_finite()) {
        return None;
    }
    let inv = 1.0 / det;
    Some(Vector3::new(
        (c00 * e.x + c01 * e.y + c02 * e.z) * inv,
        (c01 * e.x + c11 * e.y + c12 * e.z) * inv,
        (c02 * e.x + c12 * e.y + c22 * e.z) * inv,
    ))
}

fn finite3(v: &Vector3<f64>) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Moore–Penrose pseudoinverse applied to e: `J⁺·e = Jᵀ·(J·Jᵀ)⁺·e`, with (J·Jᵀ)⁺ from its
/// symmetric eigendecomposition, eigenvalues below 1e-12 of the largest treated as zero.
fn gram_pseudo_solve(gram: Matrix3<f64>, e: &Vector3<f64>) -> Vector3<f64> {
    let eig = SymmetricEigen::new(gram);
    let largest = eig.eigenvalues.iter().fold(0.0_f64, |m, &v| m.max(v.abs()));
    let cutoff = largest * 1e-12;
    let mut y = Vector3::zeros();
    for k in 0..3 {
        let lambda = eig.eigenvalues[k];
        if lambda > cutoff {
            let v = eig.eigenvectors.column(k);
            y += v * (v.dot(e) / lambda);
        }
    }
    y
}

impl<const N: usize> Robot<N> {
    /// Projects each bending vector onto its segment's bend-limit disk ‖u‖ ≤ θmax (exact).
    pub(crate) fn project(&self, u: &mut BendingVectors<N>) {
        for (u, s) in u.iter_mut().zip(self.segments()) {
            let squared = u.norm_squared();
            if squared > s.bend_limit_rad * s.bend_limit_rad {
                *u *= s.bend_limit_rad / squared.sqrt();
                // Rounding may leave ‖u‖ an ulp above the limit: θ must not exceed it.
                while u.norm() > s.bend_limit_rad {
                    *u *= 1.0 - f64::EPSILON;
                }
            }
        }
    }

    /// Sum of the segment lengths (mm): no point farther from the base is reachable.
    pub fn reach_mm(&self) -> f64 {
        self.segments().iter().map(|s| s.length_mm).sum()
    }

    /// The robot linearized at u (projected onto the bend limits first).
    pub(crate) fn linearize(&self, mut u: BendingVectors<N>) -> Linearization<N> {
        self.project(&mut u);
        let (tip, jacobian) = self.tip_position_and_jacobian_u(&u);
        Linearization {
            u,
            tip,
            jacobian: Some(jacobian),
        }
    }

    /// The robot at u (projected onto the bend limits first), Jacobian left for later.
    pub(crate) fn evaluate(&self, mut u: BendingVectors<N>) -> Linearization<N> {
        self.project(&mut u);
        Linearization {
            u,
            tip: self.tip_position_u(&u),
            jacobian: None,
        }
    }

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
                if u.norm_squared() >= limit * limit * (1.0 - 1e-12) && u.dot(s) > 0.0 {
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
            // Near a solution the error squares each step (curvature scale ~ 10 mm here).
            let next = if err * err < 10.0 * o.tolerance_mm {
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
                mu = (mu * (1.0 / 3.0)).max(1e-12);
            } else {
                mu *= 4.0;
                if mu > 1e12 {
                    break AttemptEnd::Stalled;
                }
            }
            // Less than 10 % progress over 10 iterations: a local minimum, not a solution.
            if iterations % 10 == 0 {
                if err > 0.9 * checkpoint {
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

    fn non_finite_result(&self, target: &Vector3<f64>, q: Config<N>) -> IkResult<N> {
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

    /// The paper's solver, eq. (12), faithfully: `X ← X + J⁺(X)·(p − f(X))` in (φ, θ) of the
    /// robot's convention, from the caller's start `q0`, until ‖p − f(X)‖ < ε or N iterations.
    /// No limits, no damping, no restarts: kept for reproduction and comparison. Its known
    /// weakness: J loses rank where a θ is 0, so from the straight robot it often diverges.
    ///
    /// # Examples
    /// ```
    /// use contikin::{Config, IkStatus, PaperOptions, Robot};
    /// let robot = Robot::paper();
    /// let target = nalgebra::Vector3::new(100.0, -100.0, 230.0);
    /// let q0 = Config::<2>::from_flat(&[5.8, 0.3, 5.8, 1.4])?;
    /// let r = robot.solve_paper(&target, &q0, &PaperOptions::default());
    /// assert_eq!(r.status, IkStatus::Converged);
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn solve_paper(
        &self,
        target: &Vector3<f64>,
        q0: &Config<N>,
        options: &PaperOptions,
    ) -> IkResult<N> {
        if !finite3(target) || !q0.is_finite() {
            return self.non_finite_result(
                target,
                if q0.is_finite() {
                    *q0
                } else {
                    Config::straight()
                },
            );
        }
        let mut x = *q0;
        let mut e = target - self.tip_position(&x);
        let mut err = e.norm();
        let mut iterations = 0;
        let mut status = IkStatus::MaxIterations;
        while iterations < options.max_iterations {
            if err < options.tolerance_mm {
                status = IkStatus::Converged;
                break;
            }
            let j = self.jacobian(&x);
            let y = gram_pseudo_solve(j.gram(), &e);
            let mut next = x;
            for (b, block) in next.0.iter_mut().zip(&j.0) {
                let d = block.transpose() * y;
                b.phi += d.x;
                b.theta += d.y;
            }
            iterations += 1;
            let next_e = target - self.tip_position(&next);
            let next_err = next_e.norm();
            if !next.is_finite() || !next_err.is_finite() {
                status = IkStatus::Diverged;
                break;
            }
            x = next;
            e = next_e;
            err = next_err;
        }
        if status == IkStatus::MaxIterations && err < options.tolerance_mm {
            status = IkStatus::Converged;
        }
        if status == IkStatus::Converged && self.check_limits(&x).is_err() {
            status = IkStatus::OutsideLimits;
        }
        IkResult {
            q: x.wrapped(),
            status,
            iterations,
            restarts: 0,
            residual_mm: err,
        }
    }
}
