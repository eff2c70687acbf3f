//! A quasi-Newton solver for the square systems of the statics (the 6 tip conditions in the
//! base wrench; with displacement control, also one condition per tendon in its tension):
//! the Jacobian by forward differences, then Broyden's rank-one updates after each step, a
//! backtracking line search on the squared residual, a fresh Jacobian when a step fails or an
//! updated one makes slow progress, and a stall when a fresh one fails too.

use nalgebra::{Const, DimMin, SMatrix, SVector};

use super::StaticsStatus;

/// Relative step of the forward differences: about the square root of the residual's
/// rounding (a shot's residual carries ~1e-14 of the load scale).
pub(crate) const FD_STEP: f64 = 1e-7;

/// Halvings of a step before the line search gives up on it.
pub(crate) const LINE_SEARCH_HALVINGS: usize = 12;

/// A step by an updated (not freshly differenced) Jacobian that leaves more than this share
/// of the squared residual (less than halves the residual) sends the next iteration back to
/// differences: far from the answer of a strongly bent rod, Broyden's updates can creep on for
/// dozens of iterations that one fresh Jacobian ends. On the tdcr-modeling reference cases this
/// took the mean cold solve from 1.9 to 0.9 ms with the continuation's predictor (bench,
/// 2026-12-13); warm starts along a ramp never trip it.
pub(crate) const SLOW_PROGRESS: f64 = 0.25;

/// The largest component's magnitude, infinite when any component is not finite: a NaN
/// never passes for a small residual (`amax` would drop it).
pub(crate) fn largest<const R: usize>(v: &SVector<f64, R>) -> f64 {
    v.iter()
        .try_fold(0.0_f64, |m, x| x.is_finite().then(|| m.max(x.abs())))
        .unwrap_or(f64::INFINITY)
}

/// A backtracking line search: `try_at(t)` for t = `first`, first/2, … (at most
/// [`LINE_SEARCH_HALVINGS`] tries); the first answer it accepts, with its t, or None when
/// every try failed.
pub(crate) fn halving_search<T>(
    first: f64,
    mut try_at: impl FnMut(f64) -> Option<T>,
) -> Option<(f64, T)> {
    let mut t = first;
    for _ in 0..LINE_SEARCH_HALVINGS {
        if let Some(found) = try_at(t) {
            return Some((t, found));
        }
        t *= 0.5;
    }
    None
}

/// The Jacobian for the next iteration after the step `dx` moved the residual by `dr`:
/// Broyden's rank-one update J + (Δr − J·Δx)·Δxᵀ/‖Δx‖² (the secant condition along the
/// step), or None (differences again) after a zero step, or when an updated (not `fresh`)
/// Jacobian's step made slow progress: its squared measure `after` above [`SLOW_PROGRESS`]
/// of `before`.
pub(crate) fn next_jacobian<const R: usize, const C: usize>(
    j: &SMatrix<f64, R, C>,
    (dx, dr): (&SVector<f64, C>, &SVector<f64, R>),
    fresh: bool,
    (after, before): (f64, f64),
) -> Option<SMatrix<f64, R, C>> {
    let norm = dx.norm_squared();
    let slow = !fresh && after > SLOW_PROGRESS * before;
    (norm > 0.0 && !slow).then(|| j + (dr - j * dx) * (dx.transpose() / norm))
}

/// Where a run ended: the unknowns, the residual there and what came with it (`S`, e.g. the
/// integrated rod), the iterations, the Jacobian it last used (for a warm start), and how it
/// ended.
pub(crate) struct Outcome<const D: usize, S> {
    pub x: SVector<f64, D>,
    pub residual: SVector<f64, D>,
    pub payload: S,
    pub iterations: u32,
    pub jacobian: Option<SMatrix<f64, D, D>>,
    pub status: StaticsStatus,
}

/// Solves `eval(x, false).0 = 0` from `start` until every component is within `tolerance`
/// or `max_iterations` have run. `eval(x, true)` is a cheaper, coarser evaluation of the same
/// residual, used only for the finite-difference Jacobian: the iteration needs its direction,
/// not its last digits, and Broyden's updates correct it with full evaluations. Only the first `active` unknowns move: the rest (padding of a
/// fixed-size system) keep an identity Jacobian and a zero residual. `start_jacobian`, from
/// a nearby solution, saves the first finite differences.
pub(crate) fn solve<const D: usize, S>(
    start: (SVector<f64, D>, Option<SMatrix<f64, D, D>>),
    active: usize,
    max_iterations: u32,
    tolerance: f64,
    eval: impl Fn(&SVector<f64, D>, bool) -> (SVector<f64, D>, S),
) -> Outcome<D, S>
where
    Const<D>: DimMin<Const<D>, Output = Const<D>>,
{
    solve_directed(
        start,
        (active, |_: &SVector<f64, D>| SVector::<f64, D>::zeros()),
        max_iterations,
        tolerance,
        eval,
    )
}

/// [`solve`] with each fresh Jacobian differenced toward `direction(residual)` (+1: forward,
/// −1: backward, 0: forward and smooth, per unknown) from the current residual: for a system
/// with kinks (friction's stick, where a tension has one slope pulled and another let out),
/// the slope of the side the step will take; a kinked unknown the step moves the other way is
/// differenced again from that side.
pub(crate) fn solve_directed<const D: usize, S>(
    (start, start_jacobian): (SVector<f64, D>, Option<SMatrix<f64, D, D>>),
    (active, direction): (usize, impl Fn(&SVector<f64, D>) -> SVector<f64, D>),
    max_iterations: u32,
    tolerance: f64,
    eval: impl Fn(&SVector<f64, D>, bool) -> (SVector<f64, D>, S),
) -> Outcome<D, S>
where
    Const<D>: DimMin<Const<D>, Output = Const<D>>,
{
    let mut x = start;
    let (mut residual, mut payload) = eval(&x, false);
    let mut iterations = 0;
    let mut j = start_jacobian;
    loop {
        let err = largest(&residual);
        let status = if !x.iter().all(|v| v.is_finite()) || !err.is_finite() {
            Some(StaticsStatus::NonFinite)
        } else if err <= tolerance {
            Some(StaticsStatus::Converged)
        } else if iterations >= max_iterations {
            Some(StaticsStatus::MaxIterations)
        } else {
            None
        };
        if let Some(status) = status {
            return Outcome {
                x,
                residual,
                payload,
                iterations,
                jacobian: j,
                status,
            };
        }
        iterations += 1;
        let fresh = j.is_none();
        let rhs: SVector<f64, D> = -residual;
        let solve_step = |jac: &SMatrix<f64, D, D>| {
            if active < D {
                solve_leading(jac, &rhs, active)
            } else {
                // The dimensions spelled out: inference picks the wrong ones for a generic D.
                jac.lu().solve::<Const<D>, Const<1>, _>(&rhs)
            }
        };
        let (jac, step) = match j {
            Some(j) => (j, solve_step(&j)),
            None => {
                // A kinked unknown (direction ±1) differenced on the side the step then
                // takes: where the step goes the other way, that column again from the other
                // side (twice at most).
                let mut sides = direction(&residual);
                let mut jac = differences_toward(&x, (active, &sides), &eval);
                let mut step = solve_step(&jac);
                for _ in 0..2 {
                    let Some(s) = step else { break };
                    let wrong: heapless::Vec<usize, D> = (0..active)
                        .filter(|&c| {
                            sides[c] != 0.0 && s[c] != 0.0 && (s[c] > 0.0) != (sides[c] > 0.0)
                        })
                        .collect();
                    if wrong.is_empty() {
                        break;
                    }
                    for &c in &wrong {
                        sides[c] = -sides[c];
                    }
                    let again = differences_toward(&x, (active, &sides), &eval);
                    for &c in &wrong {
                        jac.set_column(c, &again.column(c));
                    }
                    step = solve_step(&jac);
                }
                (jac, step)
            }
        };
        let current = residual.norm_squared();
        let accepted = step.and_then(|step| {
            halving_search(1.0, |t| {
                let trial = x + step * t;
                let (r, p) = eval(&trial, false);
                (r.norm_squared() < current).then_some((trial, r, p))
            })
        });
        match accepted {
            Some((_, (trial, r, p))) => {
                let dx = trial - x;
                let dr = r - residual;
                j = next_jacobian(&jac, (&dx, &dr), fresh, (r.norm_squared(), current));
                x = trial;
                residual = r;
                payload = p;
            }
            None if fresh => {
                return Outcome {
                    x,
                    residual,
                    payload,
                    iterations,
                    jacobian: None,
                    status: StaticsStatus::Stalled,
                };
            }
            // The updated Jacobian has drifted: differences again from here.
            None => j = None,
        }
    }
}

/// Solves `j·x = rhs` in its leading `active` unknowns by Gaussian elimination with partial
/// pivoting, the rest of `x` zero: the system of a padded solve, whose padding has an identity
/// Jacobian and a zero residual (Broyden's updates keep it so). A 12-unknown system padded to
/// 38 costs 0.6 k operations instead of the whole LU's 18 k. `None` when the block is
/// singular.
pub(crate) fn solve_leading<const D: usize>(
    j: &SMatrix<f64, D, D>,
    rhs: &SVector<f64, D>,
    active: usize,
) -> Option<SVector<f64, D>> {
    let n = active.min(D);
    let mut a = *j;
    let mut b = *rhs;
    for col in 0..n {
        let (pivot, size) = (col..n)
            .map(|r| (r, a[(r, col)].abs()))
            .fold((col, -1.0), |best, c| if c.1 > best.1 { c } else { best });
        if !(size > 0.0 && size.is_finite()) {
            return None;
        }
        if pivot != col {
            a.swap_rows(pivot, col);
            b.swap_rows(pivot, col);
        }
        let inv = 1.0 / a[(col, col)];
        for r in col + 1..n {
            let factor = a[(r, col)] * inv;
            if factor != 0.0 {
                for c in col..n {
                    a[(r, c)] -= factor * a[(col, c)];
                }
                b[r] -= factor * b[col];
            }
        }
    }
    let mut x = SVector::<f64, D>::zeros();
    for r in (0..n).rev() {
        let mut sum = b[r];
        for c in r + 1..n {
            sum -= a[(r, c)] * x[c];
        }
        x[r] = sum / a[(r, r)];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

/// The Jacobian at `x` by one-sided differences of the coarse evaluation in the first
/// `active` unknowns (one more evaluation each), forward unless `direction`'s entry for the
/// unknown is negative; in the rest identity for a square system, zero otherwise.
fn differences_toward<const D: usize, S, const R: usize>(
    x: &SVector<f64, D>,
    (active, direction): (usize, &SVector<f64, D>),
    eval: &impl Fn(&SVector<f64, D>, bool) -> (SVector<f64, R>, S),
) -> SMatrix<f64, R, D> {
    let at = eval(x, true).0;
    let mut j = SMatrix::<f64, R, D>::zeros();
    if R == D {
        j.fill_with_identity();
    }
    for c in 0..active {
        let h = FD_STEP * (1.0 + x[c].abs()) * if direction[c] < 0.0 { -1.0 } else { 1.0 };
        let mut xc = *x;
        xc[c] += h;
        j.set_column(c, &((eval(&xc, true).0 - at) / h));
    }
    j
}

/// The first load increment of a continuation, as a share of the full loads.
const CONTINUATION_FIRST_SHARE: f64 = 0.25;

/// A continuation gives up when its increment falls below this share of the loads.
const CONTINUATION_SMALLEST_SHARE: f64 = 1.0 / 256.0;

/// Load continuation after a failed `first` attempt: `stage(share, done, start)` solves the
/// problem with every load scaled by `share` (0 to 1) from `start`, the answer at share `done`
/// (so that the stage can predict the change); the shares grow from 0 to
/// 1, each stage started from the last solution; a failed stage is retried with half the
/// increment, a success lets the next one grow by half. Returns the full-load solution, or the
/// first attempt when the increment got too small (only a stage at the full loads is an
/// answer); either way with the iterations of every stage added.
pub(crate) fn continuation<const D: usize, S>(
    first: Outcome<D, S>,
    start: SVector<f64, D>,
    mut stage: impl FnMut(f64, f64, (SVector<f64, D>, Option<SMatrix<f64, D, D>>)) -> Outcome<D, S>,
) -> Outcome<D, S> {
    let mut at = (start, None);
    let mut iterations = first.iterations;
    let (mut done, mut increment) = (0.0_f64, CONTINUATION_FIRST_SHARE);
    while increment >= CONTINUATION_SMALLEST_SHARE {
        let share = (done + increment).min(1.0);
        let outcome = stage(share, done, at);
        iterations += outcome.iterations;
        if outcome.status != StaticsStatus::Converged {
            increment *= 0.5;
            continue;
        }
        if share >= 1.0 {
            return Outcome {
                iterations,
                ..outcome
            };
        }
        at = (outcome.x, outcome.jacobian);
        done = share;
        increment *= 1.5;
    }
    Outcome {
        iterations,
        ..first
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};

    /// The leading-block solve agrees with nalgebra's LU of the block alone, and declines a
    /// singular block.
    #[test]
    fn the_leading_block_solve_matches_lu_of_the_block() {
        let mut seed = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for active in [1, 5, 12, 20] {
            let mut j = SMatrix::<f64, 20, 20>::identity();
            let mut rhs = SVector::<f64, 20>::zeros();
            for r in 0..active {
                rhs[r] = next();
                for c in 0..active {
                    j[(r, c)] = next() + if r == c { 0.1 } else { 0.0 };
                }
            }
            let x = solve_leading(&j, &rhs, active).expect("regular");
            let full = j.lu().solve(&rhs).expect("regular");
            assert!((x - full).norm() <= 1e-9 * full.norm().max(1.0), "{active}");
        }
        let mut singular = SMatrix::<f64, 4, 4>::identity();
        singular[(1, 1)] = 0.0;
        assert!(solve_leading(&singular, &SVector::<f64, 4>::repeat(1.0), 2).is_none());
    }
}
