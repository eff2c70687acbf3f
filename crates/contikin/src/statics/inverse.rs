//! Inverse statics: the tendon commands that put the loaded tip on a target, with every
//! tendon at or above a pretension.
//!
//! The tensions are parameterised per segment by a pull direction p (2 values): every tendon
//! at the pretension τ₀, plus a smoothed share for each tendon whose lever points within a
//! quarter turn of p ([`Rod::tensions_for`]); with 3 or 4 evenly spaced tendons that is the
//! least total tension for the moment it makes. Newton steps move the 2N pulls to put the tip
//! on the target (3 conditions), each iterate a converged forward solve of the statics (the
//! rod in equilibrium), the tip's Jacobian in the pulls reduced through the equilibrium,
//! G = P_p − P_w·J_w⁻¹·J_p (finite differences of the shot in the base wrench w and the pulls,
//! then Broyden's updates). The 2N − 3 remaining freedoms are resolved by the least change from
//! the start (Moore–Penrose steps, as the paper's eq. 12): the constant-curvature answer's
//! moments, or the previous point of a path. The commands are the shortenings of the solved
//! shape; [`Rod::solve_displacements`] of them gives the same rod.

use nalgebra::{Matrix3, SMatrix, SVector, Vector2, Vector3};

use super::newton::{halving_search, next_jacobian};
use super::shooting::{Differences, Path};
use super::{Loads, StaticsOptions, StaticsResult, StaticsStatus};
use crate::{
    Config, Coupling, Error, IkOptions, IkStatus, MAX_SEGMENTS, MAX_TENDONS, Robot, Rod,
    TendonValues,
};

/// The pulls of every segment (2 each), padded to the most segments a robot has.
const P: usize = 2 * MAX_SEGMENTS;

/// Damping of the least-change step, as a share of the reduced Jacobian's scale: keeps a step
/// finite where two pulls act alike.
const DAMPING: f64 = 1e-10;

/// The width (N) over which a tendon's extra pull rounds off to none
/// ([`Rod::tensions_for`]): an idle tendon carries at most w·ln 2 = 0.014 N above the
/// pretension.
const TENSION_SMOOTHING_N: f64 = 0.02;

/// The largest pretension (N) inverse statics takes: past it the rod is crushed by its
/// tendons (1e4 N gave NaN servo angles) and no tendon of this size holds it.
pub const MAX_PRETENSION_N: f64 = 1e3;

/// Settings of [`Rod::solve_inverse`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseStaticsOptions {
    /// Stop when the loaded tip is this close to the target (mm), within
    /// [`TOLERANCE_BAND_PER_REACH`](crate::TOLERANCE_BAND_PER_REACH) of the robot's reach.
    /// Default 1e-3.
    pub tolerance_mm: f64,
    /// Newton iterations at most. Default 60.
    pub max_iterations: u32,
    /// The least tension of every tendon (N), so that none goes slack, 0 to
    /// [`MAX_PRETENSION_N`]. Default 0.1.
    pub min_tension_n: f64,
    /// Also solve the constant-curvature answer's commands under the loads, to report how far
    /// that answer alone misses ([`InverseStaticsResult::cc_miss_mm`]): one more
    /// displacement-controlled solve. Default true.
    pub report_cc_miss: bool,
    /// The statics solver's own settings (steps, equilibrium tolerance).
    pub statics: StaticsOptions,
}

impl InverseStaticsOptions {
    /// Checks the options for a robot of reach `reach_mm` ([`Robot::reach_mm`]): the
    /// tolerance inside [`TOLERANCE_BAND_PER_REACH`](crate::TOLERANCE_BAND_PER_REACH) of it
    /// (the band inverse kinematics keeps: a looser "converged" would be centimetres off),
    /// the pretension within 0 to [`MAX_PRETENSION_N`], at least one iteration.
    ///
    /// # Examples
    /// ```
    /// use contikin::{InverseStaticsOptions, Robot};
    /// let reach = Robot::paper().reach_mm();
    /// assert!(InverseStaticsOptions::default().validate(reach).is_ok());
    /// let sloppy = InverseStaticsOptions { tolerance_mm: 1e9, ..Default::default() };
    /// assert!(sloppy.validate(reach).unwrap_err().to_string().contains("tolerance_mm"));
    /// ```
    pub fn validate(&self, reach_mm: f64) -> Result<(), Error> {
        let (lo, hi) = crate::TOLERANCE_BAND_PER_REACH;
        Error::check_options(&[
            (
                "tolerance_mm",
                self.tolerance_mm,
                lo * reach_mm,
                hi * reach_mm,
            ),
            ("min_tension_n", self.min_tension_n, 0.0, MAX_PRETENSION_N),
            ("max_iterations", f64::from(self.max_iterations), 1.0, 1e6),
        ])?;
        self.statics.validate()
    }
}

impl Default for InverseStaticsOptions {
    fn default() -> Self {
        Self {
            tolerance_mm: 1e-3,
            max_iterations: 60,
            min_tension_n: 0.1,
            report_cc_miss: true,
            statics: StaticsOptions::default(),
        }
    }
}

/// What [`Rod::solve_inverse`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct InverseStaticsResult<const N: usize> {
    /// The commanded tendon shortenings (mm, robot order, positive = pulled in): what the
    /// servos hold.
    pub tendon_displacements_mm: TendonValues,
    /// The statics at those commands: tip, tensions (each ≥ the pretension), shape.
    pub statics: StaticsResult,
    /// How far the loaded tip is from the target (mm).
    pub residual_mm: f64,
    /// The constant-curvature answer for the target (robot's convention): the start.
    pub cc_config: Config<N>,
    /// How far the constant-curvature answer's commands, held by displacement-controlled
    /// tendons under the same loads, put the tip from the target (mm): what the CC model alone
    /// would miss by. `None` unless [`InverseStaticsOptions::report_cc_miss`].
    pub cc_miss_mm: Option<f64>,
    /// True when the residual is within the tolerance and the statics converged.
    pub converged: bool,
    /// How the solve ended: `Converged` as `converged`; the forward statics' own status where
    /// that failed; `MaxIterations` when the iterations ran out; `Stalled` when no change of
    /// the commands brought the tip closer.
    pub status: StaticsStatus,
    /// Newton iterations.
    pub iterations: u32,
    /// The pulls and the reduced Jacobian at the answer: a warm start from it.
    warm: (SVector<f64, P>, Option<SMatrix<f64, 3, P>>),
}

/// Relative step of the inverse statics' converged-solve differences in the pulls, with
/// friction: large beside the forward solves' tolerance.
const FRICTION_PULL_STEP: f64 = 1e-4;

/// The share of the robot's reach by which the CC model may miss a target that the inverse
/// statics still solve for, from the CC model's nearest answer (a loaded rod reaches past the
/// CC workspace: forward statics under gravity put tips 2 µm to millimetres outside it).
const CC_MISS_SOLVED_FROM: f64 = 0.05;

/// The share of the loads a cold inverse solve's continuation adds at a time, each stage
/// from the last answer ([`Rod::inverse`]).
const LOAD_STAGE: f64 = 0.25;

/// The least share of the loads a failed continuation stage is retried with: 1/64.
const LEAST_LOAD_STAGE: f64 = 1.0 / 64.0;

impl<const N: usize> Rod<N> {
    /// The moment per newton of each tendon's pull on the straight rod (N·mm/N, body x and y):
    /// r × (−e₃) for its offset r.
    fn lever(&self, tendon: usize) -> Vector2<f64> {
        let r = self.tendons[tendon].offset;
        Vector2::new(-r.y, r.x)
    }

    /// Checks that every segment's tendons can make a moment in any direction (their pulls,
    /// seen from the axis, leave no gap of half a turn or more): what the tension rule needs.
    pub(super) fn check_spans(&self) -> Result<(), Error> {
        for k in 0..N {
            let mut angles: heapless::Vec<f64, MAX_TENDONS> = (0..self.n_tendons())
                .filter(|&i| self.tendons[i].last_segment == k)
                .map(|i| {
                    let a = self.lever(i);
                    libm::atan2(a.y, a.x)
                })
                .collect();
            angles.sort_unstable_by(f64::total_cmp);
            let widest = match (angles.first(), angles.last()) {
                (Some(first), Some(last)) => angles
                    .windows(2)
                    .map(|w| w[1] - w[0])
                    .fold(first + core::f64::consts::TAU - last, f64::max),
                _ => core::f64::consts::TAU,
            };
            if widest >= core::f64::consts::PI - 1e-9 {
                return Err(Error::Backbone {
                    segment: k,
                    reason: "inverse statics needs tendons that can bend the segment every way: \
                             at least 3 holes, no two neighbours half a turn or more apart",
                });
            }
        }
        Ok(())
    }

    /// The tensions (N, robot order) for the pull directions `pulls[k]` (N/mm, body x and y)
    /// of each segment k: every tendon of the segment at `min_tension_n`, plus
    /// w·ln(1 + exp(aᵢ·p/w)) for its lever aᵢ (mm): the tendons whose lever lies within a
    /// quarter turn of p pull, in proportion to how directly, smoothed over w
    /// ([`TENSION_SMOOTHING_N`]) so that Newton sees no kink. With 3 or 4 evenly spaced
    /// tendons at most the two that bracket the moment pull, which is the least total tension
    /// for that moment.
    fn tensions_for(&self, pulls: &[Vector2<f64>], min_tension_n: f64) -> [f64; MAX_TENDONS] {
        let w = TENSION_SMOOTHING_N;
        let mut tensions = [0.0; MAX_TENDONS];
        for (i, t) in tensions.iter_mut().enumerate().take(self.n_tendons()) {
            let x = self.lever(i).dot(&pulls[self.tendons[i].last_segment]) / w;
            let softplus = if x > 40.0 {
                x
            } else {
                libm::log1p(libm::exp(x))
            };
            *t = min_tension_n + w * softplus;
        }
        tensions
    }

    /// The pull p (N/mm) whose tensions ([`Rod::tensions_for`], up to the smoothing) make
    /// moment `moment` (N·mm) with segment `segment`'s tendons: the least-total-tension pair
    /// of pulls that brackets what the pretension leaves, σᵢ and σⱼ ≥ 0 (a 2 × 2 programme),
    /// then p from aᵢ·p = σᵢ, aⱼ·p = σⱼ. Zero when no pair brackets it.
    fn pull_for(&self, segment: usize, moment: &Vector2<f64>, min_tension_n: f64) -> Vector2<f64> {
        let group =
            || (0..self.n_tendons()).filter(move |&i| self.tendons[i].last_segment == segment);
        let rest = group().fold(*moment, |m, i| m - self.lever(i) * min_tension_n);
        let mut best: Option<(f64, Vector2<f64>)> = None;
        for i in group() {
            for j in group().filter(|&j| j > i) {
                let (a, b) = (self.lever(i), self.lever(j));
                let det = a.x * b.y - a.y * b.x;
                if det.abs() <= 1e-12 * a.norm_squared().max(b.norm_squared()) {
                    continue;
                }
                let si = (rest.x * b.y - rest.y * b.x) / det;
                let sj = (a.x * rest.y - a.y * rest.x) / det;
                if si >= 0.0 && sj >= 0.0 && best.is_none_or(|(total, _)| si + sj < total) {
                    // aᵢ·p = σᵢ, aⱼ·p = σⱼ.
                    let p = Vector2::new(si * b.y - sj * a.y, sj * a.x - si * b.x) / det;
                    best = Some((si + sj, p));
                }
            }
        }
        best.map_or_else(Vector2::zeros, |(_, p)| p)
    }

    /// The tendon commands (mm) that put the tip of the loaded rod on `target` (mm) with every
    /// tendon at or above the pretension, started from `start` (the answer for a nearby target,
    /// e.g. the previous point of a path) or from the constant-curvature answer of `robot`
    /// (the robot this rod was built from). A target the CC model cannot reach is an error; a
    /// target the loads keep the tip from is a result that is not converged, with its residual.
    ///
    /// # Examples
    /// ```
    /// use contikin::{InverseStaticsOptions, Loads, Robot, Rod};
    /// use nalgebra::Vector3;
    /// let robot = Robot::tdcr_modeling();
    /// let rod = Rod::from_robot(&robot)?;
    /// let loads = Loads { tip_force_n: Vector3::new(0.0, 0.0, -0.05), ..Loads::default() };
    /// let o = InverseStaticsOptions::default();
    /// let r = rod.solve_inverse(&robot, &Vector3::new(40.0, 30.0, 170.0), &loads, None, &o)?;
    /// assert!(r.converged && r.residual_mm < 1e-3);
    /// assert!(r.statics.tensions_n.iter().all(|&t| t >= 0.1 - 1e-12)); // the pretension
    /// assert!(r.cc_miss_mm.unwrap() > 1.0); // the CC answer alone misses by millimetres
    /// // The next point of a path, from this one.
    /// let next = rod.solve_inverse(&robot, &Vector3::new(41.0, 30.0, 170.0), &loads, Some(&r), &o)?;
    /// assert!(next.converged && next.iterations < r.iterations);
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn solve_inverse(
        &self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        loads: &Loads,
        start: Option<&InverseStaticsResult<N>>,
        options: &InverseStaticsOptions,
    ) -> Result<InverseStaticsResult<N>, Error> {
        options.validate(robot.reach_mm())?;
        self.check_spans()?;
        let map = robot.clone().with_coupling(Coupling::PassThrough);
        self.inverse(&map, target, loads, start, options)
    }

    /// [`solve_inverse`](Self::solve_inverse) with the options and the tendon spans checked,
    /// for `map`: the robot this rod was built from, with pass-through coupling. A cold solve
    /// that does not converge is tried again by load continuation: the target solved without
    /// the loads, then under a growing share of them, each stage from the last answer and a
    /// stage that fails retried halfway (the tdcr robot with 20 g segments under gravity: 6 of
    /// 10 reachable targets that stalled from the CC start, up to 99.6 mm off, converge that
    /// way; one more needed the halving once the turns' loads changed its path, 2026-12-18).
    pub(super) fn inverse(
        &self,
        map: &Robot<N>,
        target: &Vector3<f64>,
        loads: &Loads,
        start: Option<&InverseStaticsResult<N>>,
        options: &InverseStaticsOptions,
    ) -> Result<InverseStaticsResult<N>, Error> {
        let direct = self.inverse_once(map, target, loads, start, options)?;
        if direct.converged || start.is_some() || *loads == Loads::default() {
            return Ok(direct);
        }
        let mut iterations = direct.iterations;
        let mut last: Option<InverseStaticsResult<N>> = None;
        // The shares of the loads: none first, then up by LOAD_STAGE; a stage that fails is
        // tried again halfway from the last one that held, down to LEAST_LOAD_STAGE.
        let (mut done, mut stage) = (None::<f64>, LOAD_STAGE);
        loop {
            let share = done.map_or(0.0, |d| (d + stage).min(1.0));
            // A stage that fails (the target outside the unloaded workspace, say) leaves the
            // direct attempt's answer.
            let Ok(staged) =
                self.inverse_once(map, target, &loads.scaled(share), last.as_ref(), options)
            else {
                return Ok(direct);
            };
            iterations += staged.iterations;
            if staged.converged {
                last = Some(staged);
                done = Some(share);
                if share >= 1.0 {
                    break;
                }
                stage = (stage * 2.0).min(LOAD_STAGE);
            } else if done.is_some() && stage > LEAST_LOAD_STAGE {
                stage /= 2.0;
            } else {
                return Ok(InverseStaticsResult {
                    iterations,
                    ..direct
                });
            }
        }
        Ok(last.map_or(direct, |r| InverseStaticsResult { iterations, ..r }))
    }

    /// One inverse solve from `start` (or the CC answer), no continuation.
    fn inverse_once(
        &self,
        map: &Robot<N>,
        target: &Vector3<f64>,
        loads: &Loads,
        start: Option<&InverseStaticsResult<N>>,
        options: &InverseStaticsOptions,
    ) -> Result<InverseStaticsResult<N>, Error> {
        if let Some(index) = target.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFiniteInput {
                what: "target",
                index,
            });
        }
        self.check(&[0.0; MAX_TENDONS][..self.n_tendons()], loads)?;
        // The CC answer, from the previous point's along a path. A loaded rod reaches a little
        // past the CC workspace (bent past a bend limit by its weight, stretched): a target
        // the CC model misses by a few percent of the reach is solved from its nearest answer;
        // one farther out is out of reach.
        let cc = map.solve(target, start.map(|s| &s.cc_config), &IkOptions::default());
        let near = cc.status == IkStatus::Unreachable
            && cc.residual_mm <= CC_MISS_SOLVED_FROM * map.reach_mm();
        if cc.status != IkStatus::Converged && !near {
            return Err(Error::UnreachableTarget {
                residual_mm: cc.residual_mm,
            });
        }
        let u = cc.q.to_bending_vectors(map.convention());
        // The pulls (N/mm) as unknowns in N: times the largest lever (mm).
        let pull_scale = (0..self.n_tendons())
            .map(|i| self.lever(i).norm())
            .fold(0.0, f64::max);
        let cc_miss_mm = if options.report_cc_miss {
            let commands = map.tendon_displacements_u(&u);
            let open_loop = self.solve_displacements(&commands, loads, None, &options.statics)?;
            open_loop
                .converged()
                .then(|| (open_loop.tip_mm - target).norm())
        } else {
            None
        };
        let min_tension = options.min_tension_n;
        let pulls_of = |x: &SVector<f64, P>| -> [Vector2<f64>; N] {
            core::array::from_fn(|k| Vector2::new(x[2 * k], x[2 * k + 1]) / pull_scale)
        };
        let count = self.n_tendons();
        // With a friction history, each tendon's tension is its stick map's at what the pulls
        // give it: a tendon at its standstill moves the tip with the square of its tension's
        // change, so that in the pulls themselves Newton sees no slope there (as in
        // displacement control). Without friction, the pulls' tensions as they are.
        let stick = self.stick_map();
        let tensions_of = |x: &SVector<f64, P>| -> [f64; MAX_TENDONS] {
            let mut t = self.tensions_for(&pulls_of(x), min_tension);
            for (i, v) in t.iter_mut().enumerate().take(count) {
                *v = stick.tension(i, *v).max(min_tension);
            }
            t
        };
        let (mut pulls, mut g, from) = match start {
            Some(previous) => (previous.warm.0, previous.warm.1, Some(&previous.statics)),
            None => {
                // Each segment's moment EI·κ from its CC bend (curvature θ/L about the axis a
                // quarter turn from the bending direction), the tendons of the segments beyond
                // it making their share; a pull along a lever a makes about |a|²·p.
                let mut x = SVector::<f64, P>::zeros();
                let mut beyond = Vector2::zeros();
                for k in (0..N).rev() {
                    let s = &self.segments[k];
                    let bend = u[k] * (s.kbt.x / s.length_mm);
                    let total = Vector2::new(-bend.y, bend.x);
                    let own = total - beyond;
                    beyond = total;
                    let pull = self.pull_for(k, &own, min_tension) * pull_scale;
                    x[2 * k] = pull.x;
                    x[2 * k + 1] = pull.y;
                }
                (x, None, None)
            }
        };
        let tensions = tensions_of(&pulls);
        let mut statics = self.equilibrium(
            &tensions[..count],
            loads,
            from,
            &options.statics,
            Path::Direct,
        )?;
        let steps = options.statics.steps_per_segment.max(1);
        let mut iterations = 0;
        let mut error = statics.tip_mm - target;
        while statics.converged()
            && error.norm() > options.tolerance_mm
            && iterations < options.max_iterations
        {
            iterations += 1;
            let fresh = g.is_none();
            let friction = self.has_friction();
            let (reduced, differenced) = match g {
                Some(g) => (g, None),
                None if friction => {
                    // With friction, each column from a converged forward solve: a tendon at
                    // its standstill moves the tip with the square of its tension's change,
                    // which the coarse shots' linearised base-wrench compensation gets wrong
                    // (as in displacement control).
                    let mut j = SMatrix::<f64, 3, P>::zeros();
                    for c in 0..2 * N {
                        let h = FRICTION_PULL_STEP * (1.0 + pulls[c].abs());
                        let mut moved = pulls;
                        moved[c] += h;
                        let t = tensions_of(&moved);
                        let next = self.equilibrium(
                            &t[..count],
                            loads,
                            Some(&statics),
                            &options.statics,
                            Path::Warm,
                        )?;
                        if !next.converged() {
                            break;
                        }
                        j.set_column(c, &((next.tip_mm - statics.tip_mm) / h));
                    }
                    (j, None)
                }
                None => {
                    let r = self.reduced_jacobian(
                        &statics,
                        (&pulls, 2 * N),
                        loads,
                        (steps, Differences::Forward),
                        tensions_of,
                        |shot| super::rod::position(&shot.tip),
                    );
                    (r.jacobian, Some(r))
                }
            };
            // The least change of pulls that moves the linearised tip onto the target.
            let gram = reduced * reduced.transpose();
            let damped = gram + Matrix3::identity() * (DAMPING * gram.trace());
            let Some(y) = damped.cholesky().map(|c| c.solve(&-error)) else {
                break;
            };
            let step = reduced.transpose() * y;
            let accepted = halving_search(1.0, |t| {
                let trial = pulls + step * t;
                let trial_tensions = tensions_of(&trial);
                // A fresh Jacobian also says where the base wrench goes.
                let from = match &differenced {
                    Some(r) if !friction => {
                        self.predicted_start(&statics, r, &(step * t), &trial_tensions[..count])
                    }
                    _ => statics.clone(),
                };
                let next = match self.equilibrium(
                    &trial_tensions[..count],
                    loads,
                    Some(&from),
                    &options.statics,
                    Path::Warm,
                ) {
                    Ok(next) => next,
                    Err(e) => return Some(Err(e)),
                };
                let next_error = next.tip_mm - target;
                (next.converged() && next_error.norm_squared() < error.norm_squared())
                    .then_some(Ok((trial, next, next_error)))
            });
            match accepted {
                Some((_, Err(e))) => return Err(e),
                Some((_, Ok((trial, next, next_error)))) => {
                    let dp = trial - pulls;
                    let moved = next.tip_mm - statics.tip_mm;
                    let progress = (next_error.norm_squared(), error.norm_squared());
                    g = next_jacobian(&reduced, (&dp, &moved), fresh, progress);
                    pulls = trial;
                    statics = next;
                    error = next_error;
                }
                None if fresh => break,
                None => g = None,
            }
        }
        let residual_mm = error.norm();
        // The servos hold the commands: the answer is judged with the tendons' lengths held.
        if statics.converged() && residual_mm <= options.tolerance_mm {
            statics.stability = self.stability(&statics, loads, steps, true);
            if matches!(statics.stability, super::Stability::Unstable { .. }) {
                statics.status = StaticsStatus::Unstable;
            }
        }
        let converged = statics.converged() && residual_mm <= options.tolerance_mm;
        let status = if converged {
            StaticsStatus::Converged
        } else if !statics.converged() {
            statics.status
        } else if iterations >= options.max_iterations {
            StaticsStatus::MaxIterations
        } else {
            StaticsStatus::Stalled
        };
        Ok(InverseStaticsResult {
            status,
            tendon_displacements_mm: statics.tendon_displacements_mm.clone(),
            residual_mm,
            cc_config: cc.q,
            cc_miss_mm,
            converged,
            iterations,
            warm: (pulls, g),
            statics,
        })
    }
}
