//! Displacement control: the servos command how far each tendon is pulled in, not its
//! tension. The tensions become unknowns beside the base wrench, one condition per tendon:
//! either taut (tension ≥ 0 and its path exactly as long as the command leaves it) or slack
//! (tension 0 and its path no longer). That complementarity is written as the
//! Fischer–Burmeister equation φ(τ, k·g) = τ + k·g − √(τ² + (k·g)²) = 0, with g the measured
//! minus the commanded shortening (mm) and k a tension per millimetre of the tendon's segment
//! (EI/(r²·L)), so that the quasi-Newton solver sees one smooth-enough square system. The
//! fast paths are active-set methods (which tendons are taut is guessed, the smooth system
//! solved, the guess corrected) on the combined system, started cold from the straight rod's
//! linear complementarity problem ([`super::linear`]) or warm from a nearby solution; a cold
//! start that fails goes on over converged forward solves in the taut tensions, and the
//! smoothed system and load continuation are the last fallback.

use nalgebra::{SMatrix, SVector, Vector6};

use super::linear::{StraightResponse, complementary_tensions};
use super::newton::{self, Outcome, halving_search, next_jacobian};
use super::shooting::{DIRECT_ITERATIONS, Differences, Path, Shot, jacobian_steps};
use super::{Loads, Stability, StaticsOptions, StaticsResult, StaticsStatus};
use crate::{Error, MAX_TENDONS, Rod};

/// Unknowns: the base wrench (6, scaled as the shooting scales it), then one tension per
/// tendon (N), padded to the most tendons a robot has.
const D: usize = 6 + MAX_TENDONS;

/// Relative step of [`Rod::converged_columns`]' differences in the stick map's unknowns:
/// large beside the forward solves' tolerance, small beside a stick band.
const STICK_COLUMN_STEP: f64 = 1e-4;

/// An active-set round is first solved to this many times the tolerance
/// ([`Rod::active_set`]): a round whose set proves wrong has no use for its last digits.
const LOOSE_ROUND: f64 = 1e4;

/// A set's violation (N) beyond this many loose tolerances is wrong for sure; below it, the
/// round is finished to the tolerance before its set is judged.
const SURE_VIOLATION: f64 = 10.0;

/// The most tendons whose sides [`Rod::reduced_active_set`] searches together (2^4 patterns).
const SIDE_SEARCH: usize = 4;

/// A tendon at zero tension within this many tolerances of its command can be taut in a
/// redundant pattern ([`Rod::spread_redundant_tensions`]).
const SPREAD_REACH: f64 = 100.0;

/// Newton steps at most that meet the commands again after a redundant pattern is spread.
const SPREAD_STEPS: usize = 4;

/// The sub-step counts a failed move with friction is retried in
/// ([`Rod::solve_displacements`]).
const FRICTION_SUBSTEPS: [usize; 1] = [4];

/// Displacement control's unknowns with friction: a tendon whose servo last moved one way
/// sticks when the next solve moves it the other: only a stretch near the servo slides, as
/// long as the tension's change Δ is large, so its shortening moves with Δ² and its
/// derivative at the standstill is zero (Newton cannot start there, and answers sit there:
/// the tendons whose servos did not move). That lasts until the whole tendon slides, at
/// Δ = b, its [`stick_band_n`](crate::TensionProfile::stick_band_n). On that side its unknown
/// v is τ_p + s·√(|v − τ_p|·b) up to the band and linear past it (τ_p the standstill
/// tension, s the stuck side), in which the shortening moves about linearly on both sides;
/// every other tendon's unknown is its tension.
pub(super) struct StickMap {
    /// Per tendon (robot order): (τ_p in N, the stuck side ±1, b in N), or none.
    at: [Option<(f64, f64, f64)>; MAX_TENDONS],
}

impl StickMap {
    /// Tendon `i`'s tension (N) at unknown `v`.
    pub(super) fn tension(&self, i: usize, v: f64) -> f64 {
        match self.at[i] {
            Some((tp, side, band)) if (v - tp) * side > 0.0 && (v - tp).abs() < band => {
                tp + side * libm::sqrt((v - tp).abs() * band)
            }
            _ => v,
        }
    }

    /// Tendon `i`'s unknown at `tension` (N): the inverse of [`tension`](Self::tension).
    fn unknown(&self, i: usize, tension: f64) -> f64 {
        match self.at[i] {
            Some((tp, side, band))
                if (tension - tp) * side > 0.0 && (tension - tp).abs() < band =>
            {
                tp + side * (tension - tp) * (tension - tp) / band
            }
            _ => tension,
        }
    }
}

/// The Fischer–Burmeister function: zero exactly when a ≥ 0, b ≥ 0 and a·b = 0.
fn fischer_burmeister(a: f64, b: f64) -> f64 {
    a + b - libm::hypot(a, b)
}

/// The most Newton iterations (of the inner tension solves, all told) the reduced active
/// set may spend before giving way to the combined system and continuation: it converges in
/// about 10 where it works (the 40 reference cases); a slack, buckled rod under a side load
/// spent 16 000 shots (1.1 s) there before failing, which the general solve then did in 250.
const FAST_PATH_ITERATIONS: u32 = 200;

impl<const N: usize> Rod<N> {
    /// Tension per millimetre of shortening (N/mm) of each tendon: EI/(r²·L) of the segment
    /// it ends in, what a tendon alone bending that segment needs (κ = τr/EI, δ = r·κ·L).
    pub(crate) fn tension_per_mm(&self, i: usize) -> f64 {
        let t = &self.tendons[i];
        let s = &self.segments[t.last_segment];
        s.kbt.x / (t.offset.norm_squared() * s.length_mm)
    }

    /// Tendon `i`'s gap in tension units (N): its measured minus its commanded shortening
    /// (mm), times its [`tension_per_mm`](Self::tension_per_mm); negative when it is
    /// stretched past its command.
    fn gap_n(&self, i: usize, shortening_mm: f64, command_mm: f64) -> f64 {
        (shortening_mm - command_mm) * self.tension_per_mm(i)
    }

    /// The force scale (N) of displacement control's conditions: the loads' plus each
    /// command's tension at [`tension_per_mm`](Self::tension_per_mm); the tolerance is a
    /// share of it.
    fn displacement_scale(&self, commands_mm: &[f64], loads: &Loads) -> f64 {
        let count = self.n_tendons();
        let pull: f64 = (0..count)
            .map(|i| commands_mm[i].abs() * self.tension_per_mm(i))
            .sum();
        self.load_scale(&[0.0; MAX_TENDONS][..count], loads) + pull
    }

    /// The unknowns' map of displacement control with friction ([`StickMap`]).
    pub(super) fn stick_map(&self) -> StickMap {
        StickMap {
            at: core::array::from_fn(|i| {
                let t = self.tendons.get(i)?;
                let h = t.history.as_ref()?;
                let (tp, band) = (h.servo_end_n(), h.stick_band_n());
                (t.friction_coefficient > 0.0 && band > 0.0 && tp > 0.0).then_some((
                    tp,
                    if h.pulled_last() { -1.0 } else { 1.0 },
                    band,
                ))
            }),
        }
    }

    /// The conditions at the unknowns `x` for `commands_mm`: the tip equilibrium (6) and
    /// each tendon's complementarity (N), with the rod integrated.
    fn displacement_residual(
        &self,
        x: &SVector<f64, D>,
        commands_mm: &[f64],
        loads: &Loads,
        steps: usize,
    ) -> (SVector<f64, D>, Shot) {
        let count = self.n_tendons();
        let wrench = Vector6::from_column_slice(&x.as_slice()[..6]);
        // Negative tensions are not physical: the rod is integrated with them clamped at 0,
        // while φ keeps the unknown itself (so that Newton sees which way to go).
        let map = self.stick_map();
        let mut tensions = [0.0; MAX_TENDONS];
        for (i, (t, v)) in tensions
            .iter_mut()
            .zip(&x.as_slice()[6..6 + count])
            .enumerate()
        {
            *t = map.tension(i, *v).max(0.0);
        }
        let shot = self.shoot(&wrench, &tensions[..count], loads, steps, |_, _| {});
        let shortening = self.shortenings(&shot);
        let mut r = SVector::<f64, D>::zeros();
        r.fixed_rows_mut::<6>(0).copy_from(&shot.residual);
        for i in 0..count {
            let gap = self.gap_n(i, shortening[i], commands_mm[i]);
            r[6 + i] = fischer_burmeister(x[6 + i], gap);
        }
        (r, shot)
    }

    /// Active-set Newton: guess which tendons are taut, solve the smooth square system in
    /// which those meet their commands exactly and the others carry nothing, then move every
    /// tendon that broke its side of the complementarity (a taut one pushing, a slack one
    /// stretched past its command) to the other set, and solve again from there. The usual
    /// case settles in one or two rounds of quadratic convergence; `None` when a round fails
    /// or the sets do not settle (the caller then falls back to the smoothed system).
    fn active_set(
        &self,
        commands_mm: &[f64],
        loads: &Loads,
        (start, straight): (&SVector<f64, D>, &StraightResponse),
        options: &StaticsOptions,
        tolerance: f64,
        spent: &mut u32,
    ) -> Option<Outcome<D, Shot>> {
        let count = self.n_tendons();
        // The taut sets tried, as bit masks: a proposed set seen before is not tried again.
        let mut tried = heapless::Vec::<u32, { 2 * MAX_TENDONS + 2 }>::new();
        let mask = |taut: &[bool; MAX_TENDONS]| {
            (0..count).fold(0u32, |m, i| m | (u32::from(taut[i]) << i))
        };
        let steps = options.steps_per_segment.max(1);
        let mut x = *start;
        let mut taut = [false; MAX_TENDONS];
        for (i, t) in taut.iter_mut().enumerate().take(count) {
            *t = x[6 + i] > 0.0;
        }
        let map = self.stick_map();
        let tension_of = |i: usize, v: f64| map.tension(i, v);
        let unknown_of = |i: usize, tension: f64| map.unknown(i, tension);
        // The tensions (N) the wrench of `x` is in equilibrium with.
        let mut balanced = [0.0; MAX_TENDONS];
        for (i, b) in balanced.iter_mut().enumerate().take(count) {
            *b = x[6 + i];
        }
        for _ in 0..2 * count + 2 {
            // Unknowns in order: the wrench, the taut tendons' tensions, then the slack ones
            // (pinned at 0 by their residual, so their Jacobian columns are never differenced).
            let order: heapless::Vec<usize, MAX_TENDONS> = (0..count)
                .filter(|&i| taut[i])
                .chain((0..count).filter(|&i| !taut[i]))
                .collect();
            let n_taut = order.iter().filter(|&&i| taut[i]).count();
            // The round starts at its tensions, the base wrench moved by their change of pull
            // at the base (exact there, whatever the shape: the tendons leave the base along
            // its axis).
            let mut y = SVector::<f64, D>::zeros();
            let mut starting = [0.0; MAX_TENDONS];
            for (p, &i) in order.iter().enumerate() {
                starting[i] = if taut[i] { x[6 + i].max(0.0) } else { 0.0 };
                y[6 + p] = if taut[i] {
                    unknown_of(i, starting[i])
                } else {
                    0.0
                };
            }
            let pull = self.straight_guess(&starting[..count], loads)
                - self.straight_guess(&balanced[..count], loads);
            y.fixed_rows_mut::<6>(0)
                .copy_from(&(x.fixed_rows::<6>(0) + pull));
            let eval = |y: &SVector<f64, D>, coarse: bool| {
                let wrench = Vector6::from_column_slice(&y.as_slice()[..6]);
                // A taut tendon's tension is not clamped here: where the set is wrong it goes
                // negative (a tendon would have to push), and that is how the round says so.
                let mut tensions = [0.0; MAX_TENDONS];
                for (p, &i) in order.iter().enumerate() {
                    tensions[i] = if taut[i] {
                        tension_of(i, y[6 + p])
                    } else {
                        0.0
                    };
                }
                let steps = if coarse { jacobian_steps(steps) } else { steps };
                let shot = self.shoot(&wrench, &tensions[..count], loads, steps, |_, _| {});
                let shortening = self.shortenings(&shot);
                let mut r = SVector::<f64, D>::zeros();
                r.fixed_rows_mut::<6>(0).copy_from(&shot.residual);
                for (p, &i) in order.iter().enumerate() {
                    r[6 + p] = if taut[i] {
                        self.gap_n(i, shortening[i], commands_mm[i])
                    } else {
                        y[6 + p]
                    };
                }
                (r, shot)
            };
            // With friction each taut tension is differenced toward the side its gap sends
            // it (down when pulled in too far): at a standstill the two sides' slopes differ
            // (pulled, the whole tendon slides; let out, only its servo end). On the 0.5 mm
            // cycle of tests/friction.rs at μ = 0.1 this took the releases from 13–42
            // iterations to 4–9 (2026-12-18); the rest is `reduced_active_set`'s.
            let friction = self.has_friction();
            let direction = |r: &SVector<f64, D>| {
                SVector::<f64, D>::from_fn(|i, _| {
                    match (friction && i >= 6 && i < 6 + n_taut, r[i] > 0.0) {
                        (false, _) => 0.0,
                        (true, true) => -1.0,
                        (true, false) => 1.0,
                    }
                })
            };
            let round = |start, tolerance| {
                newton::solve_directed(
                    start,
                    (6 + n_taut, direction),
                    options.max_iterations,
                    tolerance,
                    eval,
                )
            };
            // A round is first solved loosely: should its set prove wrong, the last digits
            // were wasted.
            let loose = if friction {
                tolerance
            } else {
                tolerance * LOOSE_ROUND
            };
            let mut run = round((y, None), loose);
            *spent += run.iterations;
            if run.status != StaticsStatus::Converged {
                // Once more from the straight rod in equilibrium with the taut set's
                // tensions: a round started where the last set left off can start too far.
                let mut tensions = [0.0; MAX_TENDONS];
                for (p, &i) in order.iter().enumerate() {
                    tensions[i] = tension_of(i, y[6 + p]);
                }
                let mut cold = y;
                cold.fixed_rows_mut::<6>(0)
                    .copy_from(&self.straight_guess(&tensions[..count], loads));
                run = round((cold, None), loose);
                *spent += run.iterations;
                if run.status != StaticsStatus::Converged {
                    return None;
                }
            }
            // The set's worst violation (N): a taut tendon's push, a slack one's stretch past
            // its command, in tension units. Where it is too small to be sure of at the loose
            // tolerance, the round is finished tightly on its set (from its Jacobian) first.
            let violation = |run: &Outcome<D, Shot>| {
                let shortening = self.shortenings(&run.payload);
                order
                    .iter()
                    .enumerate()
                    .map(|(p, &i)| {
                        if taut[i] {
                            -tension_of(i, run.x[6 + p])
                        } else {
                            -self.gap_n(i, shortening[i], commands_mm[i])
                        }
                    })
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            if loose > tolerance && violation(&run) <= SURE_VIOLATION * loose {
                let finish = round((run.x, run.jacobian.take()), tolerance);
                *spent += finish.iterations;
                if finish.status != StaticsStatus::Converged {
                    return None;
                }
                run = finish;
            }
            // Back to robot order, and the complementarity checked.
            let mut next = SVector::<f64, D>::zeros();
            next.fixed_rows_mut::<6>(0)
                .copy_from(&run.x.fixed_rows::<6>(0));
            for (p, &i) in order.iter().enumerate() {
                next[6 + i] = if taut[i] {
                    tension_of(i, run.x[6 + p])
                } else {
                    run.x[6 + p]
                };
            }
            let shortening = self.shortenings(&run.payload);
            balanced = core::array::from_fn(|i| if i < count { next[6 + i] } else { 0.0 });
            let settled = (0..count).all(|i| {
                if taut[i] {
                    next[6 + i] >= -tolerance
                } else {
                    self.gap_n(i, shortening[i], commands_mm[i]) >= -tolerance
                }
            });
            if !settled {
                // The next set, and its tensions, are those of the complementarity problem
                // posed on the rod linearised here (the measured shortenings, moved by the
                // straight rod's compliance). With the wrench moved by the pull (above), on
                // `contikin_benches::niti_three_segments` this took the median cold solve from
                // 20 ms to 6–8 ms and the slowest from 408 to 12–18 ms (2026-12-18).
                // Should it propose a set tried before (or fail): every taut tendon that would
                // push goes slack, and of the slack ones stretched past their commands only
                // the farthest becomes taut (adding them all at once made whole segments taut,
                // four of four tendons whose lengths the rod cannot all meet, and the next
                // round stalled).
                let _ = tried.push(mask(&taut));
                let proposed = local_complementary_tensions(
                    &straight.compliance,
                    (&next, &shortening),
                    commands_mm,
                    count,
                )
                .map(|t| (core::array::from_fn(|i| i < count && t[i] > 0.0), t))
                .filter(|(set, _)| !tried.contains(&mask(set)));
                if let Some((set, tensions)) = proposed {
                    taut = set;
                    for i in 0..count {
                        next[6 + i] = tensions[i];
                    }
                } else {
                    let mut farthest: Option<(usize, f64)> = None;
                    for i in 0..count {
                        let gap = self.gap_n(i, shortening[i], commands_mm[i]);
                        if taut[i] && next[6 + i] < -tolerance {
                            taut[i] = false;
                        } else if !taut[i] && gap < -tolerance && farthest.is_none_or(|f| gap < f.1)
                        {
                            farthest = Some((i, gap));
                        }
                    }
                    if let Some((i, _)) = farthest {
                        taut[i] = true;
                    }
                }
            }
            x = next;
            if settled {
                let mut residual = SVector::<f64, D>::zeros();
                residual
                    .fixed_rows_mut::<6>(0)
                    .copy_from(&run.payload.residual);
                for i in 0..count {
                    let gap = self.gap_n(i, shortening[i], commands_mm[i]);
                    residual[6 + i] = fischer_burmeister(x[6 + i].max(0.0), gap);
                    x[6 + i] = x[6 + i].max(0.0);
                }
                return Some(Outcome {
                    x,
                    residual,
                    payload: run.payload,
                    iterations: *spent,
                    jacobian: None,
                    status: StaticsStatus::Converged,
                });
            }
        }
        None
    }

    /// Displacement control over converged forward solves: the taut tendons' tensions are the
    /// unknowns, each iterate the rod in equilibrium with them (a warm-started tension solve),
    /// the condition each taut tendon's shortening meeting its command. Newton steps through
    /// the reduced compliance C = ds/dτ ([`Rod::reduced_jacobian`], then Broyden's updates),
    /// cut where a tension would cross zero (that tendon goes slack); once the taut ones meet
    /// their commands, a slack tendon stretched past its command becomes taut, and the run goes
    /// on. `None` when a forward solve fails or the sets do not settle: the caller then falls
    /// back to the smoothed combined system.
    ///
    /// With friction the unknowns are the [`StickMap`]'s (a tendon at its standstill moves
    /// its shortening about linearly in them), each one's slope differenced on the side its
    /// gap sends it, and `start` (the last answer) is where the first forward solve starts.
    fn reduced_active_set(
        &self,
        commands_mm: &[f64],
        loads: &Loads,
        (start_tensions, start): (&[f64], Option<&StaticsResult>),
        options: &StaticsOptions,
        tolerance: f64,
        spent: &mut u32,
    ) -> Option<StaticsResult> {
        let count = self.n_tendons();
        let steps = options.steps_per_segment.max(1);
        let map = self.stick_map();
        let friction = self.has_friction();
        // The tensions (N) of the unknowns `v`, robot order.
        let tensions_of = |v: &SVector<f64, MAX_TENDONS>| -> SVector<f64, MAX_TENDONS> {
            SVector::from_fn(|i, _| if i < count { map.tension(i, v[i]) } else { 0.0 })
        };
        let k: [f64; MAX_TENDONS] = core::array::from_fn(|i| {
            if i < count {
                self.tension_per_mm(i)
            } else {
                0.0
            }
        });
        // The unknowns: each tendon's tension, or with friction its stick map's unknown.
        let mut tensions = SVector::<f64, MAX_TENDONS>::zeros();
        for (i, (t, s)) in tensions.iter_mut().zip(start_tensions).enumerate() {
            *t = map.unknown(i, s.max(0.0));
        }
        let mut taut = [false; MAX_TENDONS];
        for i in 0..count {
            taut[i] = tensions[i] > 0.0;
        }
        let mut statics = self
            .equilibrium(
                &tensions_of(&tensions).as_slice()[..count],
                loads,
                start,
                options,
                Path::Direct,
            )
            .ok()?;
        *spent += statics.iterations;
        // The shortfall of each tendon, in tension units: the measured minus the commanded
        // shortening, times its tension per mm.
        let gaps = |r: &StaticsResult| -> SVector<f64, MAX_TENDONS> {
            SVector::from_fn(|i, _| {
                if i < count {
                    (r.tendon_displacements_mm[i] - commands_mm[i]) * k[i]
                } else {
                    0.0
                }
            })
        };
        let mut gap = gaps(&statics);
        let mut compliance: Option<SMatrix<f64, MAX_TENDONS, MAX_TENDONS>> = None;
        let mut flips = 0;
        for _ in 0..options.max_iterations {
            // A fast path that is not fast gives way to the general solve.
            if !statics.converged() || *spent > FAST_PATH_ITERATIONS {
                return None;
            }
            let worst_taut = (0..count)
                .filter(|&i| taut[i])
                .map(|i| gap[i].abs())
                .fold(0.0, f64::max);
            if worst_taut <= tolerance {
                // The taut ones meet their commands: any slack one stretched past its own?
                let mut any = false;
                for i in 0..count {
                    if !taut[i] && gap[i] < -tolerance {
                        taut[i] = true;
                        any = true;
                    }
                }
                if !any {
                    statics.iterations = *spent;
                    statics.residual_n = statics.residual_n.max(worst_taut);
                    return Some(statics);
                }
                flips += 1;
                if flips > 2 * count + 2 {
                    return None;
                }
                continue;
            }
            let fresh = compliance.is_none();
            let newton_step = |c: &SMatrix<f64, MAX_TENDONS, MAX_TENDONS>| {
                // Newton on the taut tendons: C_TT·Δτ_T = −gap_T (identity elsewhere).
                let mut system = SMatrix::<f64, MAX_TENDONS, MAX_TENDONS>::identity();
                let mut rhs = SVector::<f64, MAX_TENDONS>::zeros();
                for i in (0..count).filter(|&i| taut[i]) {
                    rhs[i] = -gap[i];
                    for j in (0..count).filter(|&j| taut[j]) {
                        system[(i, j)] = c[(i, j)];
                    }
                }
                system.lu().solve(&rhs)
            };
            let differenced_toward = |_: [bool; MAX_TENDONS]| {
                let differences = Differences::Forward;
                self.reduced_jacobian(
                    &statics,
                    (&tensions, count),
                    loads,
                    (steps, differences),
                    |v| {
                        core::array::from_fn(|i| {
                            if i < count {
                                map.tension(i, v[i]).max(0.0)
                            } else {
                                0.0
                            }
                        })
                    },
                    |shot| {
                        let s = self.shortenings(shot);
                        SVector::from_fn(|i, _| s[i] * k[i])
                    },
                )
            };
            let (c, differenced, full) = match compliance {
                Some(c) => (c, None, newton_step(&c)?),
                None if friction => {
                    // With friction, each column from converged forward solves, on the side
                    // the step takes that tension (first guessed from its gap: down for a
                    // tendon pulled in too far). A tendon at its standstill moves the
                    // shortenings with the square of its tension's change, and the coarse
                    // shots' linearised compensation by the base wrench errs by as much: 30
                    // times the slope. Where the step goes the other way for some tendons,
                    // their sides are searched (each column solved once): the first pattern
                    // whose step goes the way its columns were taken, else the one that goes
                    // against them least. Flipping them one guess at a time had circled two
                    // stuck tendons of a segment around their standstills.
                    let guess: [bool; MAX_TENDONS] = core::array::from_fn(|i| gap[i] > 0.0);
                    let mut cache = [[None; 2]; MAX_TENDONS];
                    let mut columns = |down: &[bool; MAX_TENDONS], spent: &mut u32| {
                        self.converged_columns(
                            (&tensions, &taut, down),
                            (&statics, &gap),
                            (loads, options),
                            (&tensions_of, &gaps),
                            &mut cache,
                            spent,
                        )
                    };
                    // The taut tendons the step moves against the side their column was
                    // taken on, and by how much in all.
                    let contrary =
                        |full: &SVector<f64, MAX_TENDONS>, down: &[bool; MAX_TENDONS], i: usize| {
                            taut[i] && full[i] != 0.0 && (full[i] < 0.0) != down[i]
                        };
                    let against = |full: &SVector<f64, MAX_TENDONS>, down: &[bool; MAX_TENDONS]| {
                        (0..count)
                            .filter(|&i| contrary(full, down, i))
                            .map(|i| full[i].abs())
                            .sum::<f64>()
                    };
                    let c = columns(&guess, spent)?;
                    let full = newton_step(&c)?;
                    let questioned: heapless::Vec<usize, SIDE_SEARCH> = (0..count)
                        .filter(|&i| contrary(&full, &guess, i))
                        .take(SIDE_SEARCH)
                        .collect();
                    let mut best = (against(&full, &guess), c, full);
                    for pattern in 1..(1_usize << questioned.len()) {
                        if best.0 == 0.0 {
                            break;
                        }
                        let mut down = guess;
                        for (bit, &i) in questioned.iter().enumerate() {
                            if pattern >> bit & 1 == 1 {
                                down[i] = !down[i];
                            }
                        }
                        let c = columns(&down, spent)?;
                        let Some(full) = newton_step(&c) else {
                            continue;
                        };
                        let off = against(&full, &down);
                        if off < best.0 {
                            best = (off, c, full);
                        }
                    }
                    (best.1, None, best.2)
                }
                None => {
                    let r = differenced_toward([false; MAX_TENDONS]);
                    let full = newton_step(&r.jacobian)?;
                    (r.jacobian, Some(r), full)
                }
            };
            // Cut the step where a taut tension would reach zero: that tendon goes slack.
            let mut reach = 1.0_f64;
            let mut blocking = None;
            for i in (0..count).filter(|&i| taut[i]) {
                if full[i] < 0.0 && tensions[i] + full[i] < 0.0 {
                    let share = tensions[i] / -full[i];
                    if share < reach {
                        reach = share;
                        blocking = Some(i);
                    }
                }
            }
            let current = (0..count)
                .filter(|&i| taut[i])
                .map(|i| gap[i] * gap[i])
                .sum::<f64>();
            let accepted = halving_search(reach, |t| {
                let mut trial = tensions + full * t;
                if let (true, Some(b)) = (t == reach, blocking) {
                    trial[b] = 0.0;
                }
                for v in trial.iter_mut() {
                    *v = v.max(0.0);
                }
                let step = trial - tensions;
                let trial_tensions = tensions_of(&trial);
                // With friction no prediction from the differences: a stuck tendon moves the base
                // wrench with its tension, not with the map's unknown (the prediction by the
                // tension change, inside the forward solve, is the one that holds).
                let from = match &differenced {
                    Some(r) if !friction => self.predicted_start(
                        &statics,
                        r,
                        &step,
                        &trial_tensions.as_slice()[..count],
                    ),
                    _ => statics.clone(),
                };
                // A failed solve ends the search (the whole solve fails below).
                let Ok(next) = self.equilibrium(
                    &trial_tensions.as_slice()[..count],
                    loads,
                    Some(&from),
                    options,
                    Path::Warm,
                ) else {
                    return Some(Err(()));
                };
                *spent += next.iterations;
                let next_gap = gaps(&next);
                let value = (0..count)
                    .filter(|&i| taut[i])
                    .map(|i| next_gap[i] * next_gap[i])
                    .sum::<f64>();
                // A step that sends a tendon slack is taken when it converged (the set changes,
                // so the measure does).
                (next.converged() && (value < current || (t == reach && blocking.is_some())))
                    .then_some(Ok((trial, next, next_gap, value)))
            });
            match accepted {
                Some((_, Err(()))) => return None,
                Some((t, Ok((trial, next, next_gap, value)))) => {
                    let dt = trial - tensions;
                    let moved = next_gap - gap;
                    compliance = next_jacobian(&c, (&dt, &moved), fresh, (value, current));
                    if let (true, Some(b)) = (t == reach, blocking) {
                        taut[b] = false;
                        flips += 1;
                        if flips > 2 * count + 2 {
                            return None;
                        }
                    }
                    tensions = trial;
                    statics = next;
                    gap = next_gap;
                }
                None if fresh => return None,
                None => compliance = None,
            }
        }
        None
    }

    /// Solves the statics for commanded tendon shortenings `displacements_mm` (mm, positive =
    /// pulled in, as the constant-curvature mapping counts them; robot order): the tensions
    /// are found with the shape, each tendon taut or slack. From `start` (a nearby solution)
    /// or from the straight rod at the tensions its linear response needs for the commands
    /// (the complementarity problem of the straight rod: which tendons are taut, and how
    /// hard); a cold solve that fails is retried by load continuation.
    ///
    /// # Examples
    /// ```
    /// use contikin::{Loads, Rod, StaticsOptions};
    /// let rod = Rod::tdcr_modeling();
    /// // Pull tendon 1 in by 2 mm and let the others out by 1 mm: they go slack.
    /// let r = rod.solve_displacements(&[2.0, -1.0, -1.0, 0.0, 0.0, 0.0], &Loads::default(), None, &StaticsOptions::default())?;
    /// assert!(r.converged());
    /// assert!(r.tensions_n[0] > 0.0 && r.tensions_n[1] == 0.0);
    /// assert!((r.tendon_displacements_mm[0] - 2.0).abs() < 1e-6);
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn solve_displacements(
        &self,
        displacements_mm: &[f64],
        loads: &Loads,
        start: Option<&StaticsResult>,
        options: &StaticsOptions,
    ) -> Result<StaticsResult, Error> {
        let mut result = self.held_equilibrium(displacements_mm, loads, start, options)?;
        // With friction, a move from a converged start that failed in one go is made in
        // equal sub-steps of the commands, each from the last one's history: Coulomb friction
        // does not care how fast, so a straight move in steps ends where it would in one.
        if !result.converged()
            && self.has_friction()
            && let Some(from) = start.filter(|s| {
                s.converged() && s.tendon_displacements_mm.len() == displacements_mm.len()
            })
        {
            let mut spent = result.iterations;
            for pieces in FRICTION_SUBSTEPS {
                let (stepped, iterations) =
                    self.in_substeps(displacements_mm, loads, from, options, pieces)?;
                spent += iterations;
                if let Some(mut r) = stepped {
                    r.iterations = spent;
                    result = r;
                    break;
                }
            }
        }
        if result.converged()
            && let Some(spread) =
                self.spread_redundant_tensions(&result, displacements_mm, loads, options)
        {
            result = spread;
        }
        if result.converged() {
            let steps = options.steps_per_segment.max(1);
            result.stability = self.stability(&result, loads, steps, true);
            if matches!(result.stability, Stability::Unstable { .. }) {
                result.status = StaticsStatus::Unstable;
            }
        }
        Ok(result)
    }

    /// Where tendons are redundant (four in a segment whose two bends and one stretch fix
    /// their lengths), their tensions can shift between opposite pairs without moving
    /// anything, and the solve ends wherever its path left them: often with a pair at zero
    /// tension exactly at its command, which the stability verdict then counts as slack
    /// (four tendons holding a column straight at half its critical load were judged
    /// unstable with the holes unturned, stable with them turned by 1e-3 rad). Here each such pattern of the `result` (through its taut
    /// tendons and those at zero tension within reach of their commands) is moved to where
    /// its least tension is largest, and the commands met again by Newton steps in the
    /// tensions that leave the patterns alone (the pseudo-inverse of their compliance), each
    /// a forward solve. `None` when there is nothing to spread, with friction, or when the
    /// steps do not meet the commands to the tolerance (the answer is then kept as it was).
    fn spread_redundant_tensions(
        &self,
        result: &StaticsResult,
        commands_mm: &[f64],
        loads: &Loads,
        options: &StaticsOptions,
    ) -> Option<StaticsResult> {
        let count = self.n_tendons();
        let tolerance = options.tolerance * self.displacement_scale(commands_mm, loads);
        let gap = |r: &StaticsResult, i: usize| {
            self.gap_n(i, r.tendon_displacements_mm[i], commands_mm[i])
        };
        let at_command = |i: usize| {
            result.tensions_n[i] == 0.0 && gap(result, i).abs() <= SPREAD_REACH * tolerance
        };
        if self.has_friction() || !(0..count).any(at_command) {
            return None;
        }
        let set: heapless::Vec<usize, MAX_TENDONS> = (0..count)
            .filter(|&i| result.tensions_n[i] > 0.0 || at_command(i))
            .collect();
        let steps = options.steps_per_segment.max(1);
        let mut tensions = SVector::<f64, MAX_TENDONS>::zeros();
        tensions.as_mut_slice()[..count].copy_from_slice(&result.tensions_n);
        let response = self.held_response(result, (&tensions, &set), loads, steps);
        let held = super::stability::HeldCompliance::new(&response, &set);
        // Each redundant pattern e: the shift α that makes min(τ + α·e) over its support
        // largest (where a rising and a falling tension meet).
        let mut spread = tensions;
        let mut moved = false;
        for e in held.redundant_patterns() {
            let largest = e.amax();
            let support: heapless::Vec<(usize, f64), MAX_TENDONS> = set
                .iter()
                .enumerate()
                .filter(|(a, _)| e[*a].abs() > 1e-6 * largest)
                .map(|(a, &i)| (i, e[a]))
                .collect();
            let least = |alpha: f64| {
                support
                    .iter()
                    .map(|&(i, c)| spread[i] + alpha * c)
                    .fold(f64::INFINITY, f64::min)
            };
            let mut best = (least(0.0), 0.0);
            for &(i, a) in support.iter().filter(|p| p.1 > 0.0) {
                for &(j, b) in support.iter().filter(|p| p.1 < 0.0) {
                    let alpha = (spread[j] - spread[i]) / (a - b);
                    if least(alpha) > best.0 {
                        best = (least(alpha), alpha);
                    }
                }
            }
            if best.1 != 0.0 {
                for &(i, c) in &support {
                    spread[i] += best.1 * c;
                }
                moved = true;
            }
        }
        if !moved || spread.iter().any(|t| *t < 0.0) {
            return None;
        }
        // Newton in the tensions, the patterns left where they are; each forward solve a
        // hundred times tighter than the tolerance asked of the gaps (its equilibrium's error
        // moves the shortenings by about as much as the gaps may be off).
        let tight = StaticsOptions {
            tolerance: (options.tolerance * 1e-2).max(1e-15),
            ..*options
        };
        let mut at = result.clone();
        let mut iterations = result.iterations;
        for _ in 0..SPREAD_STEPS {
            let next = self
                .equilibrium(
                    &spread.as_slice()[..count],
                    loads,
                    Some(&at),
                    &tight,
                    Path::Warm,
                )
                .ok()?;
            if !next.converged() {
                return None;
            }
            iterations += next.iterations;
            at = next;
            let gaps: SVector<f64, MAX_TENDONS> =
                SVector::from_fn(|a, _| set.get(a).map_or(0.0, |&i| gap(&at, i)));
            // The others stay slack: none stretched past its command.
            let slack_kept = (0..count)
                .filter(|i| !set.contains(i))
                .all(|i| gap(&at, i) >= -tolerance);
            if newton::largest(&gaps) <= tolerance && slack_kept {
                at.residual_n = at.residual_n.max(newton::largest(&gaps));
                at.iterations = iterations;
                return Some(at);
            }
            // Gaps in tension units back to millimetres, then the least-norm step.
            let shortfall = SVector::<f64, MAX_TENDONS>::from_fn(|a, _| {
                set.get(a)
                    .map_or(0.0, |&i| gaps[a] / self.tension_per_mm(i))
            });
            let step = held.solve_leaving_patterns(&shortfall);
            for (a, &i) in set.iter().enumerate() {
                spread[i] -= step[a];
            }
            if spread.iter().any(|t| *t < 0.0) {
                return None;
            }
        }
        None
    }

    /// The compliance C = d(gap)/dv of the taut tendons (`taut`) at the converged `statics`
    /// (unknowns `v`, gaps `gap`) by one converged forward solve per column, each from
    /// `statics`, stepped down where `down` says (up otherwise, and where a step down would
    /// cross zero); identity in the other columns. Each column is kept in `cache` by tendon
    /// and side, and solved only once. `None` when a solve fails.
    #[allow(clippy::type_complexity)]
    fn converged_columns(
        &self,
        (v, taut, down): (
            &SVector<f64, MAX_TENDONS>,
            &[bool; MAX_TENDONS],
            &[bool; MAX_TENDONS],
        ),
        (statics, gap): (&StaticsResult, &SVector<f64, MAX_TENDONS>),
        (loads, options): (&Loads, &StaticsOptions),
        (tensions_of, gaps): (
            &dyn Fn(&SVector<f64, MAX_TENDONS>) -> SVector<f64, MAX_TENDONS>,
            &dyn Fn(&StaticsResult) -> SVector<f64, MAX_TENDONS>,
        ),
        cache: &mut [[Option<SVector<f64, MAX_TENDONS>>; 2]; MAX_TENDONS],
        spent: &mut u32,
    ) -> Option<SMatrix<f64, MAX_TENDONS, MAX_TENDONS>> {
        let count = self.n_tendons();
        let mut c = SMatrix::<f64, MAX_TENDONS, MAX_TENDONS>::identity();
        let mut column = |j: usize, h: f64| -> Option<SVector<f64, MAX_TENDONS>> {
            let mut moved = *v;
            moved[j] += h;
            let next = self
                .equilibrium(
                    &tensions_of(&moved).as_slice()[..count],
                    loads,
                    Some(statics),
                    options,
                    Path::Warm,
                )
                .ok()?;
            *spent += next.iterations;
            next.converged().then(|| (gaps(&next) - gap) / h)
        };
        for j in (0..count).filter(|&j| taut[j]) {
            let size = STICK_COLUMN_STEP * (1.0 + v[j].abs());
            let stepped_down = down[j] && v[j] > 2.0 * size;
            let slot = &mut cache[j][usize::from(stepped_down)];
            if slot.is_none() {
                *slot = Some(column(j, if stepped_down { -size } else { size })?);
            }
            c.set_column(j, slot.as_ref()?);
        }
        Some(c)
    }

    /// The move from `from` to `displacements_mm` in `pieces` equal steps of the commands,
    /// each solved from the last with its friction history: the last answer, or `None` when a
    /// step fails; and the iterations spent.
    fn in_substeps(
        &self,
        displacements_mm: &[f64],
        loads: &Loads,
        from: &StaticsResult,
        options: &StaticsOptions,
        pieces: usize,
    ) -> Result<(Option<StaticsResult>, u32), Error> {
        let mut last = from.clone();
        let mut spent = 0;
        for j in 1..=pieces {
            let share = j as f64 / pieces as f64;
            let commands: heapless::Vec<f64, MAX_TENDONS> = from
                .tendon_displacements_mm
                .iter()
                .zip(displacements_mm)
                .map(|(a, b)| a + (b - a) * share)
                .collect();
            let next = self.with_history(&last).held_equilibrium(
                &commands,
                loads,
                Some(&last),
                options,
            )?;
            spent += next.iterations;
            if !next.converged() {
                return Ok((None, spent));
            }
            last = next;
        }
        Ok((Some(last), spent))
    }

    /// The equilibrium [`solve_displacements`](Self::solve_displacements) finds, not judged
    /// for stability.
    pub(super) fn held_equilibrium(
        &self,
        displacements_mm: &[f64],
        loads: &Loads,
        start: Option<&StaticsResult>,
        options: &StaticsOptions,
    ) -> Result<StaticsResult, Error> {
        options.validate()?;
        let count = self.n_tendons();
        if displacements_mm.len() != count {
            return Err(Error::WrongLength {
                what: "tendon displacements",
                expected: count,
                found: displacements_mm.len(),
            });
        }
        if let Some(index) = displacements_mm.iter().position(|d| !d.is_finite()) {
            return Err(Error::NonFiniteInput {
                what: "tendon displacements",
                index,
            });
        }
        self.check(&[0.0; MAX_TENDONS][..count], loads)?;
        let steps = options.steps_per_segment.max(1);
        // The cold start: the tensions and taut set of the straight rod's linear response
        // (or, should that fail, each tendon bending its segment alone).
        let straight = self.straight_response(loads);
        let linear = complementary_tensions(&straight, displacements_mm, count);
        let guess_tensions: heapless::Vec<f64, MAX_TENDONS> = (0..count)
            .map(|i| match &linear {
                Some(t) => t[i].max(0.0),
                None => (displacements_mm[i] * self.tension_per_mm(i)).max(0.0),
            })
            .collect();
        let map = self.stick_map();
        let cold = |tensions: &[f64], loads: &Loads| {
            let mut x = SVector::<f64, D>::zeros();
            x.fixed_rows_mut::<6>(0)
                .copy_from(&self.straight_guess(tensions, loads));
            for (k, t) in tensions.iter().enumerate() {
                x[6 + k] = map.unknown(k, *t);
            }
            x
        };
        let guess: (SVector<f64, D>, Option<SMatrix<f64, D, D>>) = match start {
            Some(r) if r.tensions_n.len() == count => {
                let mut x = SVector::<f64, D>::zeros();
                x.fixed_rows_mut::<6>(0)
                    .copy_from(&self.unknowns(&r.base_force_n, &r.base_moment_nmm));
                for (k, t) in r.tensions_n.iter().enumerate() {
                    x[6 + k] = map.unknown(k, *t);
                }
                (x, None)
            }
            _ => (cold(&guess_tensions, loads), None),
        };
        let scale = |commands: &[f64], loads: &Loads| self.displacement_scale(commands, loads);
        let solve = |start, commands: &[f64], loads: &Loads, iterations| {
            let tol = options.tolerance * scale(commands, loads);
            newton::solve(start, 6 + count, iterations, tol, |x, coarse| {
                let steps = if coarse { jacobian_steps(steps) } else { steps };
                self.displacement_residual(x, commands, loads, steps)
            })
        };
        let tolerance = options.tolerance * scale(displacements_mm, loads);
        // Cold and warm alike, the combined system's active set first: from the straight
        // rod's complementary tensions it usually settles in one or two rounds (on the 40
        // reference cases the median cold solve fell from 45 to 10 iterations, 2.5 to 0.62 ms;
        // statics bench, 2026-12-13). Should it fail cold, the converged forward solves in the
        // taut tensions; then the smoothed system and load continuation.
        // The iterations of fast paths that gave way count in the answer's too.
        let (mut fast_spent, mut reduced_spent) = (0, 0);
        // The active set works in tensions (mapping its own unknowns); the smoothed system
        // below in the stick map's unknowns.
        let mut start_tensions = guess.0;
        for k in 0..count {
            start_tensions[6 + k] = map.tension(k, guess.0[6 + k]);
        }
        let fast = self.active_set(
            displacements_mm,
            loads,
            (&start_tensions, &straight),
            options,
            tolerance,
            &mut fast_spent,
        );
        let from_fast = fast.is_some();
        // With a friction history, should the active set fail, the forward solves in the
        // stick map's unknowns, warm too: in the combined system a stuck tendon's servo
        // tension moves the tip conditions at a fixed base wrench directly (the base holds
        // its pull), which the map makes steep, so its Newton stalls on most first releases.
        let sticky = map.at.iter().any(Option::is_some);
        if fast.is_none() && (start.is_none() || sticky) {
            let from: heapless::Vec<f64, MAX_TENDONS> = match start {
                Some(r) if sticky && r.tensions_n.len() == count => r.tensions_n.clone(),
                _ => guess_tensions.clone(),
            };
            if let Some(mut r) = self.reduced_active_set(
                displacements_mm,
                loads,
                (&from, start.filter(|_| sticky)),
                options,
                tolerance,
                &mut reduced_spent,
            ) {
                r.iterations += fast_spent;
                return Ok(r);
            }
        }
        let given_way = if fast.is_none() {
            fast_spent + reduced_spent
        } else {
            0
        };
        let mut run = match fast {
            Some(run) => run,
            None => solve(
                guess,
                displacements_mm,
                loads,
                options.max_iterations.min(DIRECT_ITERATIONS),
            ),
        };
        if run.status != StaticsStatus::Converged {
            let straight = cold(&[0.0; MAX_TENDONS][..count], &Loads::default());
            run = newton::continuation(run, straight, |share, _, at| {
                let mut commands = [0.0; MAX_TENDONS];
                for (c, d) in commands.iter_mut().zip(displacements_mm) {
                    *c = d * share;
                }
                solve(
                    at,
                    &commands[..count],
                    &loads.scaled(share),
                    options.max_iterations,
                )
            });
        }
        let tensions: heapless::Vec<f64, MAX_TENDONS> = (0..count)
            .map(|k| {
                let v = run.x[6 + k];
                if from_fast { v } else { map.tension(k, v) }.max(0.0)
            })
            .collect();
        let wrench = Outcome {
            x: Vector6::from_column_slice(&run.x.as_slice()[..6]),
            residual: Vector6::from_column_slice(&run.residual.as_slice()[..6]),
            payload: run.payload,
            iterations: run.iterations,
            jacobian: None,
            status: run.status,
        };
        let mut result = self.result(wrench, &tensions);
        result.iterations += given_way;
        // The largest of every condition, the tendons' included.
        result.residual_n = newton::largest(&run.residual);
        if !result.residual_n.is_finite() {
            result.status = StaticsStatus::NonFinite;
        }
        Ok(result)
    }
}

/// The complementarity problem of displacement control on the rod linearised at an
/// equilibrium: the shortenings (mm) measured there, moved by the straight rod's `compliance`
/// (mm/N) with the tensions' change: s(τ) = s* + C·(τ − τ*), with τ* the `state`'s tensions
/// (unknowns 6.., robot order; a taut one may be negative). Its tensions (N), or `None` when
/// the complementarity solve fails.
fn local_complementary_tensions<const D: usize>(
    compliance: &SMatrix<f64, MAX_TENDONS, MAX_TENDONS>,
    (state, shortenings_mm): (&SVector<f64, D>, &[f64]),
    commands_mm: &[f64],
    count: usize,
) -> Option<SVector<f64, MAX_TENDONS>> {
    let tensions =
        SVector::<f64, MAX_TENDONS>::from_fn(|i, _| if i < count { state[6 + i] } else { 0.0 });
    let measured =
        SVector::<f64, MAX_TENDONS>::from_fn(
            |i, _| if i < count { shortenings_mm[i] } else { 0.0 },
        );
    let response = StraightResponse {
        compliance: *compliance,
        offset: measured - compliance * tensions,
    };
    complementary_tensions(&response, commands_mm, count)
}
