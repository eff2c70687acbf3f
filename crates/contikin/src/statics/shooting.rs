//! The boundary-value problem by shooting: guess the force and moment at the base, integrate
//! the rod to the tip (Butcher's order-6 Runge–Kutta, fixed steps, the tendon loads handed over
//! at each segment end), and correct the guess by Newton steps until the tip is in equilibrium
//! with its tendons and the tip load.

use nalgebra::{Matrix3, Matrix6, SMatrix, SVector, Vector3, Vector6};

use super::friction::FrictionState;
use super::rod::{Rod, State, base_state, curvature, position, reorthonormalize, rotation};
use super::stability::Stability;
use super::{Loads, integrator, newton};
use crate::{Error, MAX_TENDONS, TendonFlags, TendonValues};

/// Runge–Kutta steps per segment of the shots behind a finite-difference Jacobian: a quarter
/// of the solve's (at least 4), whose error in the Jacobian costs an iteration at most.
pub(super) fn jacobian_steps(steps: usize) -> usize {
    (steps / 4).max(4).min(steps)
}

/// Equal steps of the loads in the last continuation of an unstable answer
/// ([`Rod::solve`]): small enough to stay on a branch.
const SMALL_LOAD_STEPS: u32 = 40;

/// Newton iterations of the direct attempt at the full loads before continuation takes over.
pub(super) const DIRECT_ITERATIONS: u32 = 12;

/// Settings of the statics solver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StaticsOptions {
    /// Runge–Kutta steps per segment (of the order-6 method, 7 derivatives each). Default 12:
    /// on the 40 reference cases of the tdcr-modeling robot (tensions up to 5 N, tip forces up
    /// to 0.5 N) the tip moves by at most 1.2e-4 mm from 12 to 256 steps, 2.1e-3 mm from 8
    /// (see the accuracy tests).
    pub steps_per_segment: usize,
    /// Stop when every force residual at the tip is below this share of the load scale
    /// (1 N + the tensions + the tip force + the tip moment per length + the weight).
    /// Default 1e-10.
    pub tolerance: f64,
    /// Newton iterations at most (per continuation stage). Default 50.
    pub max_iterations: u32,
}

impl StaticsOptions {
    /// Checks the options: 1 to 100 000 steps per segment, a tolerance from 1e-15 (about
    /// the rounding of a load scale's sum) to 1e-4 (0.1 mN per newton of load: looser would
    /// call a rod in equilibrium that is not), at least one iteration.
    ///
    /// # Examples
    /// ```
    /// use contikin::StaticsOptions;
    /// assert!(StaticsOptions::default().validate().is_ok());
    /// let sloppy = StaticsOptions { tolerance: 0.1, ..Default::default() };
    /// assert!(sloppy.validate().unwrap_err().to_string().starts_with("tolerance"));
    /// ```
    pub fn validate(&self) -> Result<(), Error> {
        Error::check_options(&[
            (
                "steps_per_segment",
                self.steps_per_segment as f64,
                1.0,
                MAX_STEPS_PER_SEGMENT as f64,
            ),
            ("tolerance", self.tolerance, 1e-15, 1e-4),
            ("max_iterations", f64::from(self.max_iterations), 1.0, 1e6),
        ])
    }
}

/// The most Runge–Kutta steps per segment [`StaticsOptions::validate`] takes.
pub const MAX_STEPS_PER_SEGMENT: usize = 100_000;

impl Default for StaticsOptions {
    fn default() -> Self {
        Self {
            steps_per_segment: 12,
            tolerance: 1e-10,
            max_iterations: 50,
        }
    }
}

/// How a statics solve ended.
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StaticsStatus {
    /// The tip is in equilibrium to the tolerance.
    Converged,
    /// The iterations ran out first (the result is the best found).
    MaxIterations,
    /// No Newton step reduced the residual, also after load continuation.
    Stalled,
    /// The integration left finite numbers (the loads or commands are beyond what the rod's
    /// equations can carry, e.g. a bend of many turns): no answer.
    NonFinite,
    /// An equilibrium to the tolerance, but an unstable one ([`StaticsResult::stability`]
    /// says where): the rod would not stay there, so it is no answer. Load continuation found
    /// no stable one either.
    Unstable,
}

impl StaticsStatus {
    /// `"converged"`, `"max-iterations"`, `"stalled"`, `"non-finite"` or `"unstable"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Converged => "converged",
            Self::MaxIterations => "max-iterations",
            Self::Stalled => "stalled",
            Self::NonFinite => "non-finite",
            Self::Unstable => "unstable",
        }
    }
}

/// The way [`Rod::equilibrium`] goes to the full loads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Path {
    /// Newton at the full loads first; should it fail, the continuations below.
    Direct,
    /// Tendons and loads grown together from the unloaded rod; should that fail, the next.
    Together,
    /// The tendons alone first, then the other loads grown from there.
    AfterTendons,
    /// Newton from the warm start only, no continuation: the trial step of an outer
    /// iteration (displacement control's tensions, inverse statics' pulls), whose failure
    /// means the step was too far, which the caller shortens. (Continuation from the
    /// unloaded rod for every failed trial made one slack, buckled case take 5.6 s.)
    Warm,
}

/// What a statics solve found.
#[derive(Clone, Debug, PartialEq)]
pub struct StaticsResult {
    /// Tip position (mm, base frame).
    pub tip_mm: Vector3<f64>,
    /// Tip rotation (body → base).
    pub tip_rotation: Matrix3<f64>,
    /// Internal force at the base (N, base frame): the shooting unknown.
    pub base_force_n: Vector3<f64>,
    /// Internal moment at the base (N·mm, base frame): the shooting unknown.
    pub base_moment_nmm: Vector3<f64>,
    /// Each tendon's tension (N), robot order: the input under tension control, the answer
    /// under displacement control (0 for a slack tendon).
    pub tensions_n: TendonValues,
    /// Which tendons carry more than their rated load ([`Tendon::max_tension_n`]), robot
    /// order: an equilibrium the robot must not be sent to. All false without limits.
    ///
    /// [`Tendon::max_tension_n`]: crate::Tendon::max_tension_n
    pub over_limit: TendonFlags,
    /// Each tendon's length change, its straight length minus its unstretched length (its
    /// path, less the stretch of a compliant tendon): how far its servo pulled it in (mm,
    /// positive = shortened, as in the constant-curvature mapping), robot order.
    pub tendon_displacements_mm: TendonValues,
    /// How the solve ended.
    pub status: StaticsStatus,
    /// Whether the equilibrium is stable (Till & Rucker 2017), judged for every converged
    /// answer: under fixed tensions for [`Rod::solve`], with the taut tendons' lengths held
    /// for [`Rod::solve_displacements`] and inverse statics. An unstable one has status
    /// [`StaticsStatus::Unstable`].
    pub stability: Stability,
    /// Largest tip equilibrium error, force (N) or moment per total length (N·mm/mm).
    pub residual_n: f64,
    /// Newton iterations, over every continuation stage and every fast path tried first
    /// (also one that gave way).
    pub iterations: u32,
    /// The shooting Jacobian at the answer (tip residual per base wrench, in the solver's
    /// scaling), kept so that a warm start from this result needs no finite differences.
    pub shooting_jacobian: Option<Matrix6<f64>>,
    /// What the warm starts that led here learned about how the base wrench moves with the
    /// tensions: the predictor of the next warm start. `None` after a cold solve (the next one
    /// then predicts by the straight rod's response).
    pub warm_start: Option<WarmStart>,
    /// With tendon friction: each tendon's tension profile (the history of the next solve,
    /// [`Rod::with_history`]), its tension where it is tied and its wrap angle. `None` for a
    /// rod without friction, whose tendons carry `tensions_n` all along.
    pub friction: Option<FrictionState>,
}

/// How the base wrench (solver scaling: force in N, moment per total length in N) moves with
/// the tendon tensions along a path, learned by Broyden's secant updates from one warm start to
/// the next; [`Rod::solve`] predicts its start by it.
#[derive(Clone, Debug, PartialEq)]
pub struct WarmStart {
    /// The wrench's change per newton of each tendon (robot order).
    pub wrench_per_tension: SMatrix<f64, 6, MAX_TENDONS>,
    /// How the slope changed over the last step, per newton of it: a next step Δτ adds
    /// `curvature · (last_step_n · Δτ)` to the prediction, a second-order term along the path
    /// (zero until two steps have been learned).
    pub curvature: Vector6<f64>,
    /// The last step's change of the tensions (N, robot order).
    pub last_step_n: SVector<f64, MAX_TENDONS>,
}

impl StaticsResult {
    /// True when the status is [`StaticsStatus::Converged`].
    pub fn converged(&self) -> bool {
        self.status == StaticsStatus::Converged
    }

    /// The largest tension (N) anywhere along each tendon, robot order: what
    /// [`over_limit`](Self::over_limit) compares with the rated loads. `tensions_n` without
    /// friction; with it, more where a let-out tendon holds tension inside.
    pub fn largest_tensions_n(&self) -> TendonValues {
        match &self.friction {
            Some(f) => f.largest_tensions_n.clone(),
            None => self.tensions_n.clone(),
        }
    }
}

/// A converged answer whose integration turned the backbone's frame by more than this in one
/// step (rad) is solved again with steps of at most [`FINE_TURN_RAD`]: one Runge–Kutta step
/// across several radians leaves R far from a rotation (a 0.5 mm NiTi rod under 500 N·mm of
/// twist turns 3.7 rad a step at 12 steps a segment). The 40 reference cases turn less than
/// 0.27 rad a step at 12 steps a segment.
pub(super) const REFINE_ABOVE_RAD: f64 = 1.0;

/// The most a step of the refined integration turns the frame (rad): a 0.5 mm NiTi rod
/// twisted 14 turns by 1000 N·mm then ends within 3e-6 rad per rad of the closed-form helix.
pub(super) const FINE_TURN_RAD: f64 = 0.4;

/// The most a refinement multiplies the steps by.
pub(super) const MOST_REFINEMENT: usize = 64;

/// No refinement past this many steps a segment.
pub(super) const MOST_STEPS: usize = 768;

/// A failed solve is retried finer only when its last shot turned less than this a step
/// (rad): beyond it the iterate is far from any answer, not merely coarsely integrated.
const RETRY_BELOW_RAD: f64 = 8.0;

/// The state with every tendon's wrap angle (rad) after it: what the integration with
/// friction carries.
type Extended = SVector<f64, { super::rod::STATE + MAX_TENDONS }>;

/// The most pieces a step with friction is split into: one per reversal crossed, of at
/// most [`MAX_TENDONS`] tendons with [`MAX_REVERSALS`](super::MAX_REVERSALS) each.
const MOST_SPLITS: usize = MAX_TENDONS * super::MAX_REVERSALS + 1;

/// Regula falsi steps placing a reversal inside a step ([`Rod::friction_step`]), and the wrap
/// angle (rad) within which it is placed.
const CROSSING_REFINEMENTS: usize = 8;
const CROSSING_TOLERANCE_RAD: f64 = 1e-12;

/// The state and unstretched tendon lengths a split step was integrated to.
type Crossed = (Extended, [f64; MAX_TENDONS]);

/// A quasi-Newton run on the base wrench, with the rod integrated at its end.
pub(super) type Newton = newton::Outcome<6, Shot>;

/// The end of one integration from the base.
pub(super) struct Shot {
    pub tip: State,
    /// Tip equilibrium error: force (N) and moment / total length (N).
    pub residual: Vector6<f64>,
    /// Each tendon's unstretched length over its path (mm): the path less its stretch.
    pub unstretched_mm: [f64; MAX_TENDONS],
    /// Each tendon's tension where it is tied (N): `tensions_n` without friction.
    pub distal_tensions_n: [f64; MAX_TENDONS],
    /// Each tendon's wrap angle where it is tied (rad); integrated only with friction (0
    /// without).
    pub wrap_rad: [f64; MAX_TENDONS],
    /// The most one integration step turned the backbone's frame (rad).
    pub max_turn_rad: f64,
}

impl<const N: usize> Rod<N> {
    /// The shooting unknowns of a base wrench: the force (N) and the moment per the rod's
    /// length (N), so that all six are of one scale.
    pub(crate) fn unknowns(
        &self,
        force_n: &Vector3<f64>,
        moment_nmm: &Vector3<f64>,
    ) -> Vector6<f64> {
        let m = moment_nmm / self.length_mm();
        Vector6::new(force_n.x, force_n.y, force_n.z, m.x, m.y, m.z)
    }

    /// The base wrench of the shooting unknowns `x` ([`unknowns`](Self::unknowns)): force (N)
    /// and moment (N·mm).
    pub(crate) fn wrench_of(&self, x: &Vector6<f64>) -> (Vector3<f64>, Vector3<f64>) {
        let n = x.fixed_rows::<3>(0).into_owned();
        let m = x.fixed_rows::<3>(3).into_owned() * self.length_mm();
        (n, m)
    }

    /// Integrates from the base wrench `unknowns` = (n(0) in N, m(0)/ℓ in N, ℓ the total
    /// length), calling `visit(s, state)` at the base and after every step.
    pub(super) fn shoot(
        &self,
        unknowns: &Vector6<f64>,
        tensions_n: &[f64],
        loads: &Loads,
        steps: usize,
        mut visit: impl FnMut(f64, &State),
    ) -> Shot {
        let [shot] = self.shoot_together(&[*unknowns], tensions_n, loads, steps, |s, _, y, _| {
            visit(s, &y[0]);
        });
        shot
    }

    /// Integrates K rods from their base wrenches `unknowns` (as [`shoot`](Self::shoot)) in
    /// lockstep, calling `visit(s, segment, states, tensions)` at the base and after every
    /// step with every rod's state there and `tensions(i)`, rod i's tendon tensions there (N,
    /// each point's own with friction; found only when asked): what the stability check
    /// compares point by point.
    pub(super) fn shoot_together<const K: usize>(
        &self,
        unknowns: &[Vector6<f64>; K],
        tensions_n: &[f64],
        loads: &Loads,
        steps: usize,
        mut visit: impl FnMut(f64, usize, &[State; K], &dyn Fn(usize) -> [f64; MAX_TENDONS]),
    ) -> [Shot; K] {
        if self.has_friction() {
            return self.shoot_with_friction(unknowns, tensions_n, loads, steps, visit);
        }
        let mut tensions = [0.0; MAX_TENDONS];
        for (t, v) in tensions.iter_mut().zip(tensions_n) {
            *t = *v;
        }
        let everywhere = |_: usize| tensions;
        let scale = self.length_mm();
        let mut ys = [base_state(); K];
        for (y, x) in ys.iter_mut().zip(unknowns) {
            let (n0, m0) = self.wrench_of(x);
            self.set_wrench(0, y, &n0, &m0);
        }
        let mut paths = [[0.0; MAX_TENDONS]; K];
        let mut s = 0.0;
        let mut max_turn_rad = [0.0_f64; K];
        let mut residuals = [Vector6::zeros(); K];
        visit(s, 0, &ys, &everywhere);
        for (k, segment) in self.segments.iter().enumerate() {
            let weight = loads.weight_n(segment.mass_per_mm);
            for span in segment.spans(steps) {
                let h = span.step_mm;
                for _ in 0..span.steps {
                    for ((y, path), most) in ys.iter_mut().zip(&mut paths).zip(&mut max_turn_rad) {
                        // How far this step turns the frame: a solve whose answer turned it
                        // more than REFINE_ABOVE_RAD in a step is solved again finer.
                        let turn = curvature(y).norm() * h;
                        *most = if turn.is_finite() {
                            most.max(turn)
                        } else {
                            f64::INFINITY
                        };
                        integrator::step(
                            &integrator::BUTCHER_6,
                            y,
                            path,
                            self.n_tendons(),
                            h,
                            |at| self.derivative(k, at, tensions_n, &weight),
                        );
                    }
                    s += h;
                    visit(s, k, &ys, &everywhere);
                }
                // At a point mass the internal force jumps by its weight.
                for y in ys.iter_mut() {
                    reorthonormalize(y);
                    if let Some(mass_g) = span.mass_at_end_g {
                        let (n, m) = self.wrench(k, y);
                        self.across_disk(
                            y,
                            |y| *y,
                            (n - loads.weight_n(mass_g), m),
                            (tensions_n, |i| self.tendons[i].last_segment >= k),
                            |y, n, m| self.set_wrench(k, y, n, m),
                        );
                    }
                }
            }
            let on_end_disk_g = segment.mass_on_end_disk_g();
            for (y, residual) in ys.iter_mut().zip(&mut residuals) {
                let (force, moment) = self.end_loads(k, y, tensions_n);
                // The end's point mass weighs on the backbone point: a force, no moment.
                let force = force + loads.weight_n(on_end_disk_g);
                let (n, m) = self.wrench(k, y);
                if k + 1 < N {
                    // The disk carries the tendons tied to it: the internal wrench jumps by
                    // their pull, and the next segment's strains follow from it with its own
                    // stiffness.
                    self.across_disk(
                        y,
                        |y| *y,
                        (n - force, m - moment),
                        (tensions_n, |i| self.tendons[i].last_segment > k),
                        |y, n, m| self.set_wrench(k + 1, y, n, m),
                    );
                } else {
                    let f = n - force - loads.tip_force_n;
                    let l = (m - moment - loads.tip_moment_nmm) / scale;
                    *residual = Vector6::new(f.x, f.y, f.z, l.x, l.y, l.z);
                }
            }
        }
        core::array::from_fn(|i| {
            let mut unstretched_mm = [0.0; MAX_TENDONS];
            for (((u, t), path), tau) in unstretched_mm
                .iter_mut()
                .zip(&self.tendons)
                .zip(&paths[i])
                .zip(&tensions)
            {
                *u = path / (1.0 + tau * t.compliance_per_n);
            }
            Shot {
                tip: ys[i],
                residual: residuals[i],
                unstretched_mm,
                distal_tensions_n: tensions,
                wrap_rad: [0.0; MAX_TENDONS],
                max_turn_rad: max_turn_rad[i],
            }
        })
    }

    /// One integration step of length `h` (mm) with friction along segment `segment`, from
    /// `x` (state and wrap angles), adding to each tendon's `unstretched` length (mm). Each
    /// tendon's tension comes from the stretch `pieces` of its profile it is on; a step in
    /// which some tendon's wrap angle passes the end of its stretch (a reversal, where the
    /// tension's slope flips) is split where the first one does (found on the integrated
    /// step to 1e-12 rad) and goes on with that tendon on its next stretch. So no step
    /// samples both sides of a kink, and the shot stays a continuous function of the base
    /// wrench (evaluating each point's own stretch instead made it jump by 3e-3 N as a stage
    /// crossed a reversal, which stalled Newton).
    fn friction_step(
        &self,
        segment: usize,
        x: &mut Extended,
        unstretched: &mut [f64; MAX_TENDONS],
        (profiles, pieces): (&[super::TensionProfile], &mut [usize; MAX_TENDONS]),
        h: f64,
        weight: &Vector3<f64>,
    ) {
        let state = super::rod::STATE;
        let n_tendons = self.n_tendons();
        let mut remaining = h;
        for _ in 0..MOST_SPLITS {
            let (start, start_lengths) = (*x, *unstretched);
            let frozen = *pieces;
            let advance = |x: &mut Extended, lengths: &mut [f64; MAX_TENDONS], h: f64| {
                integrator::step_staged(
                    &integrator::BUTCHER_6,
                    x,
                    lengths,
                    n_tendons,
                    h,
                    |_, at| {
                        let y = State::from_fn(|i, _| at[i]);
                        let psi: [f64; MAX_TENDONS] = core::array::from_fn(|i| at[state + i]);
                        let d = self.derivative_with_friction(
                            segment,
                            &y,
                            &psi,
                            (profiles, &frozen),
                            weight,
                        );
                        let mut out = Extended::zeros();
                        out.fixed_rows_mut::<{ super::rod::STATE }>(0)
                            .copy_from(&d.state);
                        for j in 0..n_tendons {
                            out[state + j] = d.turning_rates[j];
                        }
                        (out, d.unstretched_rates)
                    },
                );
            };
            advance(x, unstretched, remaining);
            // Where tendon j's wrap angle reaches `end` in this step, as a share of it: linear
            // in the step first, then by regula falsi on the integrated step. Placed only
            // linearly, two tendons reaching their reversals in one step (a symmetric pair)
            // were split where whichever came first said, and the shot jumped by 1e-4 mm of
            // shortening as their order swapped, which stalled displacement control.
            // The share, and the state integrated to it when the search integrated there
            // (the split then takes it rather than integrating again).
            let crossing = |j: usize, end: f64, to: f64| -> (f64, Option<Crossed>) {
                let from = start[state + j];
                if to <= from || from >= end {
                    return (0.0, None);
                }
                let (mut lo, mut below) = (0.0, from - end);
                let (mut hi, mut above) = (1.0, to - end);
                let mut share = ((end - from) / (to - from)).clamp(0.0, 1.0);
                // The Illinois variant: an end kept twice has its miss halved, so that the
                // bracket closes from both sides (about three steps here).
                let mut kept = 0_i8;
                for _ in 0..CROSSING_REFINEMENTS {
                    let (mut y, mut lengths) = (start, start_lengths);
                    advance(&mut y, &mut lengths, remaining * share);
                    let miss = y[state + j] - end;
                    if miss.abs() <= CROSSING_TOLERANCE_RAD {
                        return (share, Some((y, lengths)));
                    }
                    if miss < 0.0 {
                        (lo, below) = (share, miss);
                        if kept < 0 {
                            above *= 0.5;
                        }
                        kept = -1;
                    } else {
                        (hi, above) = (share, miss);
                        if kept > 0 {
                            below *= 0.5;
                        }
                        kept = 1;
                    }
                    share = if above > below {
                        (lo - below * (hi - lo) / (above - below)).clamp(lo, hi)
                    } else {
                        0.5 * (lo + hi)
                    };
                }
                (share, None)
            };
            // The first reversal passed in this step, as a share of it.
            let mut first: Option<(f64, usize, Option<Crossed>)> = None;
            for (j, profile) in profiles.iter().enumerate().take(n_tendons) {
                let Some(end) = profile.piece_end(frozen[j]) else {
                    continue;
                };
                let to = x[state + j];
                if to >= end {
                    let (share, reached) = crossing(j, end, to);
                    if first.as_ref().is_none_or(|(s, _, _)| share < *s) {
                        first = Some((share, j, reached));
                    }
                }
            }
            let Some((share, j, reached)) = first else {
                return;
            };
            if share < 1.0 {
                match reached {
                    Some((y, lengths)) => (*x, *unstretched) = (y, lengths),
                    None => {
                        *x = start;
                        *unstretched = start_lengths;
                        if share > 0.0 {
                            advance(x, unstretched, remaining * share);
                        }
                    }
                }
            }
            pieces[j] += 1;
            remaining *= 1.0 - share;
            if remaining <= 0.0 {
                return;
            }
        }
    }

    /// [`shoot_together`](Self::shoot_together) with friction: each tendon's wrap angle ψ
    /// integrated with the state (its tension at each point from its profile at ψ), and its
    /// unstretched length from its varying tension.
    fn shoot_with_friction<const K: usize>(
        &self,
        unknowns: &[Vector6<f64>; K],
        tensions_n: &[f64],
        loads: &Loads,
        steps: usize,
        mut visit: impl FnMut(f64, usize, &[State; K], &dyn Fn(usize) -> [f64; MAX_TENDONS]),
    ) -> [Shot; K] {
        let split = |x: &Extended| {
            let y = State::from_fn(|i, _| x[i]);
            let psi: [f64; MAX_TENDONS] = core::array::from_fn(|i| x[super::rod::STATE + i]);
            (y, psi)
        };
        let profiles = self.profiles(tensions_n);
        let n_tendons = self.n_tendons();
        let scale = self.length_mm();
        let mut xs = [Extended::zeros(); K];
        for (x, w) in xs.iter_mut().zip(unknowns) {
            let mut y = base_state();
            let (n0, m0) = self.wrench_of(w);
            self.set_wrench(0, &mut y, &n0, &m0);
            x.fixed_rows_mut::<{ super::rod::STATE }>(0).copy_from(&y);
        }
        let local_at = |x: &Extended, segment: usize| -> [f64; MAX_TENDONS] {
            let (_, psi) = split(x);
            core::array::from_fn(|i| match (self.tendons.get(i), profiles.get(i)) {
                (Some(t), Some(p)) if t.last_segment >= segment => p.tension_n(psi[i]),
                _ => 0.0,
            })
        };
        let states =
            |xs: &[Extended; K]| -> [State; K] { core::array::from_fn(|i| split(&xs[i]).0) };
        // The stretch of its profile each tendon is on (they start at the servo end).
        let mut pieces = [[0_usize; MAX_TENDONS]; K];
        let mut unstretched = [[0.0; MAX_TENDONS]; K];
        let mut distal = [[0.0; MAX_TENDONS]; K];
        let mut wrap = [[0.0; MAX_TENDONS]; K];
        let mut s = 0.0;
        let mut max_turn_rad = [0.0_f64; K];
        let mut residuals = [Vector6::zeros(); K];
        visit(s, 0, &states(&xs), &|i| local_at(&xs[i], 0));
        for (k, segment) in self.segments.iter().enumerate() {
            let weight = loads.weight_n(segment.mass_per_mm);
            for span in segment.spans(steps) {
                let h = span.step_mm;
                for _ in 0..span.steps {
                    for (i, x) in xs.iter_mut().enumerate() {
                        let turn = curvature(&split(x).0).norm() * h;
                        max_turn_rad[i] = if turn.is_finite() {
                            max_turn_rad[i].max(turn)
                        } else {
                            f64::INFINITY
                        };
                        self.friction_step(
                            k,
                            x,
                            &mut unstretched[i],
                            (&profiles, &mut pieces[i]),
                            h,
                            &weight,
                        );
                    }
                    s += h;
                    visit(s, k, &states(&xs), &|i| local_at(&xs[i], k));
                }
                for x in xs.iter_mut() {
                    let (mut y, _) = split(x);
                    reorthonormalize(&mut y);
                    if let Some(mass_g) = span.mass_at_end_g {
                        let (n, m) = self.wrench(k, &y);
                        let local = local_at(x, k);
                        self.across_disk(
                            &mut y,
                            |y| *y,
                            (n - loads.weight_n(mass_g), m),
                            (&local[..n_tendons], |i| self.tendons[i].last_segment >= k),
                            |y, n, m| self.set_wrench(k, y, n, m),
                        );
                    }
                    x.fixed_rows_mut::<{ super::rod::STATE }>(0).copy_from(&y);
                }
            }
            let on_end_disk_g = segment.mass_on_end_disk_g();
            for (i, x) in xs.iter_mut().enumerate() {
                let (mut y, psi) = split(x);
                let local = local_at(x, k);
                for (j, t) in self.tendons.iter().enumerate() {
                    if t.last_segment == k {
                        distal[i][j] = local[j];
                        wrap[i][j] = psi[j];
                    }
                }
                let (force, moment) = self.end_loads(k, &y, &local[..n_tendons]);
                let force = force + loads.weight_n(on_end_disk_g);
                let (n, m) = self.wrench(k, &y);
                if k + 1 < N {
                    self.across_disk(
                        &mut y,
                        |y| *y,
                        (n - force, m - moment),
                        (&local[..n_tendons], |i| self.tendons[i].last_segment > k),
                        |y, n, m| self.set_wrench(k + 1, y, n, m),
                    );
                    x.fixed_rows_mut::<{ super::rod::STATE }>(0).copy_from(&y);
                } else {
                    let f = n - force - loads.tip_force_n;
                    let l = (m - moment - loads.tip_moment_nmm) / scale;
                    residuals[i] = Vector6::new(f.x, f.y, f.z, l.x, l.y, l.z);
                }
            }
        }
        core::array::from_fn(|i| Shot {
            tip: split(&xs[i]).0,
            residual: residuals[i],
            unstretched_mm: unstretched[i],
            distal_tensions_n: distal[i],
            wrap_rad: wrap[i],
            max_turn_rad: max_turn_rad[i],
        })
    }

    /// The base wrench of the straight rod in equilibrium with `tensions_n` and `loads`
    /// (every tendon pulling along the axis, the weight and tip load at their straight
    /// positions): the cold start, as unknowns.
    pub(crate) fn straight_guess(&self, tensions_n: &[f64], loads: &Loads) -> Vector6<f64> {
        let length = self.length_mm();
        let mut n = loads.tip_force_n;
        let tip = Vector3::new(0.0, 0.0, length);
        let mut m = loads.tip_moment_nmm + tip.cross(&loads.tip_force_n);
        let mut start = 0.0;
        for segment in &self.segments {
            let weight = loads.weight_n(segment.mass_per_mm * segment.length_mm);
            let middle = Vector3::new(0.0, 0.0, start + segment.length_mm / 2.0);
            n += weight;
            m += middle.cross(&weight);
            start += segment.length_mm;
            let point = loads.weight_n(segment.end_mass_g);
            n += point;
            m += Vector3::new(0.0, 0.0, start).cross(&point);
            for &(at, mass_g) in segment.masses() {
                let point = loads.weight_n(mass_g);
                n += point;
                m += Vector3::new(0.0, 0.0, start - segment.length_mm + at).cross(&point);
            }
        }
        for (t, &tau) in self.tendons.iter().zip(tensions_n) {
            let pull = Vector3::new(0.0, 0.0, -tau);
            n += pull;
            m += t.offset.cross(&pull);
        }
        self.unknowns(&n, &m)
    }

    /// The load scale (N) the tolerance is relative to.
    pub(crate) fn load_scale(&self, tensions_n: &[f64], loads: &Loads) -> f64 {
        let mass_g: f64 = self
            .segments
            .iter()
            .map(super::rod::RodSegment::mass_g)
            .sum();
        let weight = loads.weight_n(mass_g).norm();
        1.0 + tensions_n.iter().sum::<f64>()
            + loads.tip_force_n.norm()
            + loads.tip_moment_nmm.norm() / self.length_mm()
            + weight
    }

    /// Checks the inputs of a solve.
    pub(crate) fn check(&self, tensions_n: &[f64], loads: &Loads) -> Result<(), Error> {
        if tensions_n.len() != self.n_tendons() {
            return Err(Error::WrongLength {
                what: "tendon tensions",
                expected: self.n_tendons(),
                found: tensions_n.len(),
            });
        }
        if let Some(index) = tensions_n
            .iter()
            .position(|t| !(t.is_finite() && *t >= 0.0))
        {
            return Err(Error::PathInput {
                what: "tendon tensions",
                reason: "a tendon can only pull: tensions must be finite and >= 0 N",
                value: tensions_n[index],
            });
        }
        let all = loads
            .tip_force_n
            .iter()
            .chain(&loads.tip_moment_nmm)
            .chain(&loads.gravity_mps2);
        if let Some(index) = all.clone().position(|v| !v.is_finite()) {
            return Err(Error::NonFiniteInput {
                what: "loads (tip force, tip moment, gravity)",
                index,
            });
        }
        Ok(())
    }

    /// Quasi-Newton ([`newton::solve`]) on the base wrench from `start` (unknowns, and a
    /// Jacobian from a nearby solution).
    fn newton(
        &self,
        start: (Vector6<f64>, Option<Matrix6<f64>>),
        tensions_n: &[f64],
        loads: &Loads,
        options: &StaticsOptions,
        tolerance_n: f64,
    ) -> Newton {
        let steps = options.steps_per_segment.max(1);
        newton::solve(
            start,
            6,
            options.max_iterations,
            tolerance_n,
            |x, coarse| {
                let steps = if coarse { jacobian_steps(steps) } else { steps };
                let shot = self.shoot(x, tensions_n, loads, steps, |_, _| {});
                (shot.residual, shot)
            },
        )
    }

    /// Solves the statics for tendon `tensions_n` (N, robot order) and `loads`, from
    /// `start` (the base wrench of a nearby solution, e.g. the previous point of a path) or
    /// from the straight rod (a warm start also reuses its shooting Jacobian). When a cold
    /// solve fails, the loads are applied in growing stages, each started from the last. Inputs that are not finite, negative tensions or a wrong
    /// count are errors; a solve that does not converge is a result whose status says so.
    ///
    /// # Examples
    /// ```
    /// use contikin::{Backbone, Loads, Robot, Rod, StaticsOptions, Stiffness};
    /// let backbone = Backbone { stiffness: Stiffness::round_rod(60e3, 0.3, 0.5)?, mass_g: 0.0 };
    /// let rod = Rod::new(&Robot::paper(), [backbone; 2])?;
    /// let r = rod.solve(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], &Loads::default(), None, &StaticsOptions::default())?;
    /// assert!(r.converged());
    /// // Pulling the tendon at 90° bends the robot towards +y.
    /// assert!(r.tip_mm.y > 10.0);
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn solve(
        &self,
        tensions_n: &[f64],
        loads: &Loads,
        start: Option<&StaticsResult>,
        options: &StaticsOptions,
    ) -> Result<StaticsResult, Error> {
        let steps = options.steps_per_segment.max(1);
        let mut result = self.equilibrium(tensions_n, loads, start, options, Path::Direct)?;
        if !result.converged() {
            return Ok(result);
        }
        result.stability = self.stability(&result, loads, steps, false);
        if !matches!(result.stability, Stability::Unstable { .. }) {
            return Ok(result);
        }
        // The direct attempt found an unstable branch: the stable one by load continuation
        // from the unloaded rod, everything grown together, else the tendons first and the
        // other loads after (few iterations a stage: a stable branch followed by small stages
        // converges in a handful, and a rod far past its buckling load should fail fast).
        let brief = StaticsOptions {
            max_iterations: options.max_iterations.min(DIRECT_ITERATIONS),
            ..*options
        };
        for path in [Path::Together, Path::AfterTendons] {
            if path == Path::AfterTendons && *loads == Loads::default() {
                break;
            }
            let mut staged = self.equilibrium(tensions_n, loads, None, &brief, path)?;
            if staged.converged() {
                staged.stability = self.stability(&staged, loads, steps, false);
                if staged.stability == Stability::Stable {
                    staged.iterations += result.iterations;
                    return Ok(staged);
                }
            }
        }
        // Last, the tendons alone and then the loads in small warm steps, which follow the
        // tendons' stable branch where the coarser continuations' steps jumped to another (a
        // proptest case: 4.6, 3.2 and 0.74 N with a 0.47 N side force, whose stable answer is
        // curled over, the tip at z = −52 mm).
        if *loads != Loads::default()
            && let Some(mut staged) = self.loads_in_small_steps(tensions_n, loads, &brief)?
        {
            staged.stability = self.stability(&staged, loads, steps, false);
            if staged.stability == Stability::Stable {
                staged.iterations += result.iterations;
                return Ok(staged);
            }
        }
        result.status = StaticsStatus::Unstable;
        Ok(result)
    }

    /// The equilibrium at `tensions_n` under `loads` reached from the tendons' own (no other
    /// load) by [`SMALL_LOAD_STEPS`] equal steps of the loads, each Newton from the last; None
    /// when a step fails.
    fn loads_in_small_steps(
        &self,
        tensions_n: &[f64],
        loads: &Loads,
        options: &StaticsOptions,
    ) -> Result<Option<StaticsResult>, Error> {
        let mut last =
            self.equilibrium(tensions_n, &Loads::default(), None, options, Path::Direct)?;
        let mut iterations = last.iterations;
        for k in 1..=SMALL_LOAD_STEPS {
            if !last.converged() {
                return Ok(None);
            }
            let share = k as f64 / SMALL_LOAD_STEPS as f64;
            let next = self.equilibrium(
                tensions_n,
                &loads.scaled(share),
                Some(&last),
                options,
                Path::Warm,
            )?;
            iterations += next.iterations;
            last = next;
        }
        last.iterations = iterations;
        Ok(last.converged().then_some(last))
    }

    /// The equilibrium at `tensions_n` under `loads` as [`solve`](Self::solve) finds it, not
    /// judged for stability: from `start` or cold, directly first when `direct` (else by load
    /// continuation alone). The inner solves of displacement control and inverse statics,
    /// whose answers are judged as a whole.
    pub(super) fn equilibrium(
        &self,
        tensions_n: &[f64],
        loads: &Loads,
        start: Option<&StaticsResult>,
        options: &StaticsOptions,
        path: Path,
    ) -> Result<StaticsResult, Error> {
        options.validate()?;
        self.check(tensions_n, loads)?;
        let tolerance_n = options.tolerance * self.load_scale(tensions_n, loads);
        // A warm start: where it was, how the wrench moves with the tensions, and the change
        // of the tensions since.
        let mut warm = None;
        let guess = match start {
            Some(r)
                if r.base_force_n
                    .iter()
                    .chain(&r.base_moment_nmm)
                    .all(|v| v.is_finite()) =>
            {
                let from = self.unknowns(&r.base_force_n, &r.base_moment_nmm);
                let mut x = from;
                // The tensions' own change carried over as the path so far taught (secant
                // updates of the wrench per tension, and their last change), or else as the
                // straight rod feels it (the base reacts to each tendon's pull almost exactly
                // so): the warm start then starts nearer than the old answer.
                if r.tensions_n.len() == tensions_n.len() {
                    let change = SVector::<f64, MAX_TENDONS>::from_fn(|i, _| {
                        tensions_n.get(i).map_or(0.0, |t| t - r.tensions_n[i])
                    });
                    let learned = r.warm_start.is_some();
                    let model = r.warm_start.clone().unwrap_or_else(|| WarmStart {
                        wrench_per_tension: self.straight_wrench_per_tension(),
                        curvature: Vector6::zeros(),
                        last_step_n: SVector::zeros(),
                    });
                    x += model.wrench_per_tension * change
                        + model.curvature * model.last_step_n.dot(&change);
                    warm = Some((from, model, change, learned));
                }
                (x, r.shooting_jacobian)
            }
            _ => (self.straight_guess(tensions_n, loads), None),
        };
        // Newton converges in a handful of iterations or not soon: past that, continuation
        // is the faster way.
        let first = StaticsOptions {
            max_iterations: if matches!(path, Path::Direct | Path::Warm) {
                options.max_iterations.min(DIRECT_ITERATIONS)
            } else {
                0
            },
            ..*options
        };
        let mut result = self.newton(guess, tensions_n, loads, &first, tolerance_n);
        let warm_only = path == Path::Warm && start.is_some();
        if result.status != StaticsStatus::Converged && !warm_only && path != Path::AfterTendons {
            // Load continuation from the unloaded straight rod. Only a stage at the full loads
            // is an answer, so a failure leaves the first attempt's result.
            let count = self.n_tendons();
            let unloaded = self.straight_guess(&[0.0; MAX_TENDONS][..count], &Loads::default());
            // Each stage starts from the last one's answer moved by the straight rod's response
            // to the loads added since (linear in them): the tensions' pull, mostly.
            let full = self.straight_guess(tensions_n, loads);
            result = newton::continuation(result, unloaded, |share, done, (x, j)| {
                let mut staged_tensions = [0.0; MAX_TENDONS];
                for (s, t) in staged_tensions.iter_mut().zip(tensions_n) {
                    *s = t * share;
                }
                let taus = &staged_tensions[..count];
                let staged = loads.scaled(share);
                let tol = options.tolerance * self.load_scale(taus, &staged);
                let predicted = x + full * (share - done);
                self.newton((predicted, j), taus, &staged, options, tol)
            });
        }
        if result.status != StaticsStatus::Converged
            && start.is_none()
            && *loads != Loads::default()
        {
            // Cold, the other path to the same answer: the tendons alone first, then the other
            // loads grown from there (a warm start that fails is a step too far, which its
            // caller shortens). A rod the tendons curl past 180° can take a tip force
            // that way where growing everything together fails (a proptest case: 5, 3.4 and
            // 1.8 N with 0.29 N at the tip).
            let alone =
                self.equilibrium(tensions_n, &Loads::default(), None, options, Path::Direct)?;
            if alone.converged() {
                let from = self.unknowns(&alone.base_force_n, &alone.base_moment_nmm);
                let count = self.n_tendons();
                let by_loads = self.straight_guess(&[0.0; MAX_TENDONS][..count], loads)
                    - self.straight_guess(&[0.0; MAX_TENDONS][..count], &Loads::default());
                result = newton::continuation(result, from, |share, done, (x, j)| {
                    let staged = loads.scaled(share);
                    let tol = options.tolerance * self.load_scale(tensions_n, &staged);
                    let predicted = x + by_loads * (share - done);
                    self.newton((predicted, j), tensions_n, &staged, options, tol)
                });
            }
        }
        // An answer integrated too coarsely for how far its frame turns: solved again with
        // finer steps from where it is (a couple of iterations), or honestly not converged.
        // A failed one is judged by its Jacobian's coarser integration (a quarter of the
        // steps), whose differences steer the iteration.
        let steps = options.steps_per_segment.max(1);
        let turn = result.payload.max_turn_rad;
        let judged = match result.status {
            StaticsStatus::Converged => turn,
            _ => turn * steps as f64 / jacobian_steps(steps) as f64,
        };
        if judged > REFINE_ABOVE_RAD && options.steps_per_segment < MOST_STEPS {
            let factor = if judged.is_finite() {
                (libm::ceil(judged / FINE_TURN_RAD) as usize).clamp(2, MOST_REFINEMENT)
            } else {
                MOST_REFINEMENT
            };
            let fine = StaticsOptions {
                steps_per_segment: (options.steps_per_segment.max(1) * factor).min(MOST_STEPS),
                ..*options
            };
            let iterations = result.iterations;
            if result.status == StaticsStatus::Converged {
                result = self.newton((result.x, None), tensions_n, loads, &fine, tolerance_n);
                result.iterations += iterations;
            } else if turn <= RETRY_BELOW_RAD {
                // A failed solve whose last shot turned that far may have failed for the
                // coarse integration alone: Newton once more from the straight rod, finer (no
                // continuation: a failure stays about as cheap as it was).
                let fine_first = StaticsOptions {
                    max_iterations: options.max_iterations.min(DIRECT_ITERATIONS),
                    ..fine
                };
                let guess = self.straight_guess(tensions_n, loads);
                let again = self.newton((guess, None), tensions_n, loads, &fine_first, tolerance_n);
                if again.status == StaticsStatus::Converged {
                    result = again;
                }
                result.iterations += iterations;
            }
        }
        let mut result = self.result(result, tensions_n);
        if let Some((from, model, change, learned)) = warm {
            let norm = change.norm_squared();
            let moved = self.unknowns(&result.base_force_n, &result.base_moment_nmm) - from;
            result.warm_start = Some(if result.converged() && norm > 0.0 {
                // Broyden's secant condition on the slope along this step; its correction
                // per newton is the change of the slope along it, which only means something
                // when the slope before was a secant too.
                let correction = (moved - model.wrench_per_tension * change) / norm;
                WarmStart {
                    wrench_per_tension: model.wrench_per_tension + correction * change.transpose(),
                    curvature: if learned {
                        correction
                    } else {
                        Vector6::zeros()
                    },
                    last_step_n: change,
                }
            } else {
                model
            });
        }
        Ok(result)
    }

    /// The straight rod's base wrench per newton of each tendon (solver scaling): each
    /// tendon pulls the base along −z at its offset (the linear part of
    /// [`straight_guess`](Self::straight_guess)).
    fn straight_wrench_per_tension(&self) -> SMatrix<f64, 6, MAX_TENDONS> {
        let length = self.length_mm();
        let mut out = SMatrix::<f64, 6, MAX_TENDONS>::zeros();
        for (i, t) in self.tendons.iter().enumerate() {
            let pull = Vector3::new(0.0, 0.0, -1.0);
            let m = t.offset.cross(&pull) / length;
            out.set_column(i, &Vector6::new(pull.x, pull.y, pull.z, m.x, m.y, m.z));
        }
        out
    }

    /// Each tendon's shortening (mm, positive = pulled in) in an integrated rod: its straight
    /// length minus its unstretched length (its path, less the stretch τ/EA of a compliant
    /// tendon): what its servo must have pulled in.
    pub(super) fn shortenings(&self, shot: &Shot) -> [f64; MAX_TENDONS] {
        let mut out = [0.0; MAX_TENDONS];
        for ((o, t), unstretched) in out.iter_mut().zip(&self.tendons).zip(&shot.unstretched_mm) {
            *o = t.straight_mm - unstretched;
        }
        out
    }

    /// The public result of a run at `tensions_n`.
    pub(super) fn result(&self, run: Newton, tensions_n: &[f64]) -> StaticsResult {
        let Newton {
            x,
            payload: shot,
            iterations,
            jacobian,
            status,
            ..
        } = run;
        let (base_force_n, base_moment_nmm) = self.wrench_of(&x);
        let tendon_displacements_mm: TendonValues = self.shortenings(&shot)[..self.n_tendons()]
            .iter()
            .copied()
            .collect();
        let residual_n = newton::largest(&shot.residual);
        let tip_mm = position(&shot.tip);
        let tip_rotation = rotation(&shot.tip);
        // A converged answer is a finite one: the tip, its rotation, the base wrench and the
        // tendons' lengths (a NaN anywhere is never handed back as converged).
        let finite = residual_n.is_finite()
            && tip_mm
                .iter()
                .chain(tip_rotation.iter())
                .chain(base_force_n.iter())
                .chain(base_moment_nmm.iter())
                .chain(tendon_displacements_mm.iter())
                .chain(tensions_n.iter())
                .all(|v: &f64| v.is_finite());
        let status = if finite {
            status
        } else {
            StaticsStatus::NonFinite
        };
        let friction = self.has_friction().then(|| {
            let n = self.n_tendons();
            let profiles: heapless::Vec<_, MAX_TENDONS> = self
                .profiles(tensions_n)
                .into_iter()
                .zip(&shot.wrap_rad)
                .map(|(p, &wrap)| p.with_wrap(wrap))
                .collect();
            FrictionState {
                largest_tensions_n: profiles.iter().map(|p| p.largest_n(p.wrap_rad())).collect(),
                profiles,
                distal_tensions_n: shot.distal_tensions_n[..n].iter().copied().collect(),
                wrap_angles_rad: shot.wrap_rad[..n].iter().copied().collect(),
            }
        });
        // A tendon's rated load is checked where it is pulled hardest: with friction, let out,
        // that is inside it, not at the servo ([`StaticsResult::largest_tensions_n`]).
        let largest: TendonValues = match &friction {
            Some(f) => f.largest_tensions_n.clone(),
            None => tensions_n.iter().copied().collect(),
        };
        StaticsResult {
            tip_mm,
            tip_rotation,
            base_force_n,
            base_moment_nmm,
            tendon_displacements_mm,
            status,
            stability: Stability::NotChecked,
            residual_n,
            iterations,
            shooting_jacobian: jacobian,
            warm_start: None,
            over_limit: self
                .tendons
                .iter()
                .zip(largest.iter())
                .map(|(t, &tension)| crate::robot::over_rating(tension, t.max_tension_n))
                .collect(),
            tensions_n: tensions_n.iter().copied().collect(),
            friction,
        }
    }

    /// Backbone points of a solution: calls `visit(s, p)` with the arc length s (mm) and the
    /// position p (mm, base frame) at the base and after every integration step (`steps`
    /// per segment), for the base wrench of `result`.
    pub fn backbone(
        &self,
        tensions_n: &[f64],
        loads: &Loads,
        result: &StaticsResult,
        steps_per_segment: usize,
        mut visit: impl FnMut(f64, Vector3<f64>),
    ) -> Result<(), Error> {
        self.check(tensions_n, loads)?;
        let x = self.unknowns(&result.base_force_n, &result.base_moment_nmm);
        self.shoot(&x, tensions_n, loads, steps_per_segment.max(1), |s, y| {
            visit(s, position(y))
        });
        Ok(())
    }
}

/// How Q quantities of the shot respond to E extra unknowns that set the tensions, with the
/// rod held in equilibrium (its base wrench following): the reduced Jacobian of the outer
/// iterations of inverse statics and of displacement control.
pub(super) struct Reduced<const Q: usize, const E: usize> {
    /// d(quantities)/d(extra) through the equilibrium: G = Y_e − Y_w·J_w⁻¹·J_e.
    pub jacobian: SMatrix<f64, Q, E>,
    /// How the base wrench follows the extra unknowns: −J_w⁻¹·J_e (shooting units).
    pub wrench_follows: SMatrix<f64, 6, E>,
    /// The shooting Jacobian J_w at the equilibrium.
    pub shooting: Matrix6<f64>,
    /// The tip equilibrium error of the coarse shot at the point.
    pub residual: Vector6<f64>,
    /// The quantities the coarse shot at the point reads.
    pub value: SVector<f64, Q>,
}

/// How a [`Reduced`] Jacobian differences the coarse shot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Differences {
    /// Forward differences, one shot a column: enough for the direction of an iteration.
    Forward,
    /// Central differences, two shots a column: for a Jacobian that is itself the answer. With
    /// every tendon of both segments taut, the tendons' compliance is ill-conditioned (its
    /// common mode only compresses the rod), and the truncation error of forward differences
    /// then reaches 1 % of the tip's displacement Jacobian; central ones were 4e-4 there.
    Central,
}

/// Relative step of the central differences: about the cube root of a shot's rounding.
const CENTRAL_STEP: f64 = 1e-5;

/// One column of differences of `at` (a shot's residual and quantities after moving one
/// unknown, now at `x`, by the argument), `base` being `at(0)`. A `nonnegative` unknown (a
/// tension, clamped at 0 in the shot) too near 0 for a step back is differenced one-sided to
/// the same order: (−3f(0) + 4f(h) − f(2h))/2h, the derivative of a slack tendon as it is
/// pulled.
fn difference<const Q: usize>(
    kind: Differences,
    (x, nonnegative): (f64, bool),
    base: &(Vector6<f64>, SVector<f64, Q>),
    at: impl Fn(f64) -> (Vector6<f64>, SVector<f64, Q>),
) -> (Vector6<f64>, SVector<f64, Q>) {
    match kind {
        Differences::Forward => {
            let h = newton::FD_STEP * (1.0 + x.abs());
            let (r, y) = at(h);
            ((r - base.0) / h, (y - base.1) / h)
        }
        Differences::Central => {
            let h = CENTRAL_STEP * (1.0 + x.abs());
            if nonnegative && x < h {
                let ((r1, y1), (r2, y2)) = (at(h), at(2.0 * h));
                (
                    (r1 * 4.0 - r2 - base.0 * 3.0) / (2.0 * h),
                    (y1 * 4.0 - y2 - base.1 * 3.0) / (2.0 * h),
                )
            } else {
                let ((r, y), (r2, y2)) = (at(h), at(-h));
                ((r - r2) / (2.0 * h), (y - y2) / (2.0 * h))
            }
        }
    }
}

impl<const N: usize> Rod<N> {
    /// The [`Reduced`] Jacobian at the equilibrium `statics`, by `differences` of the coarse
    /// shot in the base wrench and in the first `active` of the `extra` unknowns (`tensions`
    /// maps them to the tendons' tensions, `quantities` reads the shot).
    pub(super) fn reduced_jacobian<const Q: usize, const E: usize>(
        &self,
        statics: &StaticsResult,
        extra: (&SVector<f64, E>, usize),
        loads: &Loads,
        steps: (usize, Differences),
        tensions: impl Fn(&SVector<f64, E>) -> [f64; MAX_TENDONS],
        quantities: impl Fn(&Shot) -> SVector<f64, Q>,
    ) -> Reduced<Q, E> {
        self.reduced_jacobian_in(statics, extra, steps, |e| (tensions(e), *loads), quantities)
    }

    /// [`reduced_jacobian`](Self::reduced_jacobian) in extra unknowns that may move the
    /// loads too (`inputs` maps them to the tensions and the loads).
    pub(super) fn reduced_jacobian_in<const Q: usize, const E: usize>(
        &self,
        statics: &StaticsResult,
        (extra, active): (&SVector<f64, E>, usize),
        (steps, differences): (usize, Differences),
        inputs: impl Fn(&SVector<f64, E>) -> ([f64; MAX_TENDONS], Loads),
        quantities: impl Fn(&Shot) -> SVector<f64, Q>,
    ) -> Reduced<Q, E> {
        let wrench = self.unknowns(&statics.base_force_n, &statics.base_moment_nmm);
        let count = self.n_tendons();
        let coarse = jacobian_steps(steps);
        let eval = |w: &Vector6<f64>, e: &SVector<f64, E>| {
            let (tensions, loads) = inputs(e);
            let shot = self.shoot(w, &tensions[..count], &loads, coarse, |_, _| {});
            (shot.residual, quantities(&shot))
        };
        let base = eval(&wrench, extra);
        let mut j_w = Matrix6::zeros();
        let mut y_w = SMatrix::<f64, Q, 6>::zeros();
        for c in 0..6 {
            let (r, y) = difference(differences, (wrench[c], false), &base, |h| {
                let mut w = wrench;
                w[c] += h;
                eval(&w, extra)
            });
            j_w.set_column(c, &r);
            y_w.set_column(c, &y);
        }
        let mut j_e = SMatrix::<f64, 6, E>::zeros();
        let mut y_e = SMatrix::<f64, Q, E>::zeros();
        for c in 0..active {
            let (r, y) = difference(differences, (extra[c], true), &base, |h| {
                let mut e = *extra;
                e[c] += h;
                eval(&wrench, &e)
            });
            j_e.set_column(c, &r);
            y_e.set_column(c, &y);
        }
        let wrench_follows = j_w
            .lu()
            .solve(&-j_e)
            .unwrap_or_else(SMatrix::<f64, 6, E>::zeros);
        Reduced {
            jacobian: y_e + y_w * wrench_follows,
            wrench_follows,
            shooting: j_w,
            residual: base.0,
            value: base.1,
        }
    }

    /// `statics` as the start of a forward solve at `tensions_n` after the outer unknowns
    /// moved by `step`: the base wrench moved as [`Reduced::wrench_follows`] predicts, and the
    /// shooting Jacobian just differenced.
    pub(super) fn predicted_start<const Q: usize, const E: usize>(
        &self,
        statics: &StaticsResult,
        reduced: &Reduced<Q, E>,
        step: &SVector<f64, E>,
        tensions_n: &[f64],
    ) -> StaticsResult {
        let w = reduced.wrench_follows * step;
        let mut from = statics.clone();
        let (dn, dm) = self.wrench_of(&w);
        from.base_force_n += dn;
        from.base_moment_nmm += dm;
        from.tensions_n = tensions_n.iter().copied().collect();
        from.shooting_jacobian = Some(reduced.shooting);
        from
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(16))]

        /// The tip's Jacobian in the tensions through the equilibrium (coarse forward
        /// differences of the shot, reduced), which the outer iterations of displacement
        /// control and inverse statics step with, against central differences of converged forward
        /// solves at the full step count: measured within 3.0e-4 of the Jacobian's size over 16
        /// cases (the coarse integration's share), asserted within 1e-2.
        #[test]
        fn the_reduced_jacobian_matches_central_differences_of_forward_solves(
            taus in proptest::array::uniform6(0.0..3.0f64),
            fx in -0.2..0.2f64,
            fy in -0.2..0.2f64,
        ) {
            let rod = Rod::tdcr_modeling();
            let loads = Loads { tip_force_n: Vector3::new(fx, fy, 0.0), ..Loads::default() };
            let options = StaticsOptions::default();
            let at = rod.solve(&taus, &loads, None, &options).unwrap();
            prop_assume!(at.converged());
            let extra = SVector::<f64, 6>::from_column_slice(&taus);
            let reduced = rod.reduced_jacobian(
                &at,
                (&extra, 6),
                &loads,
                (options.steps_per_segment, Differences::Forward),
                |t| core::array::from_fn(|i| if i < 6 { t[i] } else { 0.0 }),
                |shot| super::super::rod::position(&shot.tip),
            );
            let h = 1e-4;
            let mut central = SMatrix::<f64, 3, 6>::zeros();
            for c in 0..6 {
                let (mut up, mut down) = (taus, taus);
                up[c] += h;
                down[c] = (down[c] - h).max(0.0);
                let a = rod.solve(&up, &loads, Some(&at), &options).unwrap();
                let b = rod.solve(&down, &loads, Some(&at), &options).unwrap();
                prop_assume!(a.converged() && b.converged());
                central.set_column(c, &((a.tip_mm - b.tip_mm) / (up[c] - down[c])));
            }
            let error = (reduced.jacobian - central).norm() / central.norm();
            prop_assert!(error < 1e-2, "relative error {error:e}\n{}\n{}", reduced.jacobian, central);
        }
    }
}
