//! Elastic stability of a statics answer (Till & Rucker, "Elastic stability of Cosserat rods
//! and parallel continuum robots", IEEE T-RO 33(3), 2017).
//!
//! The rod is clamped at its base and loaded at its tip by dead loads; an equilibrium is
//! stable when no point of the rod is conjugate to the base: no s in (0, L] at which a
//! perturbation of the base wrench (δn₀, δm₀) ≠ 0 leaves the internal wrench at s unchanged,
//! i.e. where J(s) = ∂(n, m)(s)/∂(n₀, m₀) is singular (J(0) = I). For a straight column under a
//! tip load P, J's bending block is cos(ks), k = √(P/EI): singular first at kL = π/2, Euler's
//! load π²EI/(4L²) of a cantilever.
//!
//! A round rod bends alike in two planes: two of J's eigenvalues then cross zero together and
//! det J only touches zero (cos²). The check therefore follows the eigenvalues of
//! M(s) = J(s)·J(0)⁻¹ along the rod: a conjugate point is where a real one passes through zero
//! (a complex pair turning past the imaginary axis is not one). J is found by finite
//! differences of six shots in the base wrench, integrated in lockstep with the answer's own.
//! The wrench compared is the one the rod and its tendons carry together across each cut: a
//! tip there would be held by it were the tendons tied there.
//!
//! Under tension control that is the verdict: each conjugate point adds one to the Morse index
//! (the count of the energy's falling directions), and the answer is stable when there is
//! none. Under displacement control the taut tendons' lengths are held, which can only
//! stabilise: the held answer's index is the free one's less the count of negative
//! eigenvalues of P = ∂(shortenings)/∂(tensions) of its taut tendons through the equilibrium
//! (the inertia of the bordered Hessian), so it is stable when the two counts agree.

use nalgebra::{Matrix6, SMatrix, SVector, Vector6};

use super::shooting::{
    Differences, FINE_TURN_RAD, MOST_REFINEMENT, MOST_STEPS, REFINE_ABOVE_RAD, jacobian_steps,
};
use super::{Loads, Rod, StaticsResult};
use crate::MAX_TENDONS;

/// Whether an equilibrium is stable ([`StaticsResult::stability`]).
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Stability {
    /// No falling direction: the rod stays if nudged.
    Stable,
    /// The energy falls along some perturbation: the rod would leave this shape if nudged.
    /// The first conjugate point is `conjugate_at_mm` from the base.
    Unstable {
        /// Arc length (mm) of the first point conjugate to the base.
        conjugate_at_mm: f64,
    },
    /// Not judged: the solve did not converge, or the perturbed rods left finite numbers.
    NotChecked,
}

impl Stability {
    /// Its name: `"stable"`, `"unstable"`, `"not-checked"`.
    pub fn as_str(self) -> &'static str {
        match self {
            Stability::Stable => "stable",
            Stability::Unstable { .. } => "unstable",
            Stability::NotChecked => "not-checked",
        }
    }
}

/// An eigenvalue of M(s) whose imaginary part is below this (relative) is real: a round rod's
/// double eigenvalue splits by about the square root of the differences' error.
const REAL_EIGENVALUE: f64 = 1e-6;

/// Most QR sweeps of the Schur decomposition behind M's eigenvalues (a 6 × 6 one settles in
/// tens).
const SCHUR_ITERATIONS: usize = 500;

/// The Schur decomposition's second, looser convergence tolerance (see [`Rod::conjugate_points`]):
/// far below [`REAL_EIGENVALUE`], so the eigenvalues' classification is unchanged.
const SCHUR_FALLBACK_TOLERANCE: f64 = 1e-12;

/// An eigenvalue of the taut tendons' compliance within this share of its largest, along a
/// tension pattern that moves the tip by less than [`REDUNDANT_TIP`] of what the tensions move
/// it by, is the tendons' redundancy, not a direction of the energy: four tendons of a segment
/// (two bends and one stretch fix their lengths) whose tensions shift between opposite pairs
/// and move nothing. Measured (2026-12-18, central differences): such patterns within 1.1e-7
/// of the largest, of either sign, moving the tip by under 1e-6 (four tendons around a column,
/// 90 cases); the smallest eigenvalue that was not one, 6e-6, moving the tip by 1e-3 (the
/// robot of `contikin_benches::niti_three_segments`).
const REDUNDANT_EIGENVALUE: f64 = 1e-6;

/// The tip's share of [`REDUNDANT_EIGENVALUE`]'s test.
const REDUNDANT_TIP: f64 = 1e-4;

/// Relative step of the base-wrench differences behind J(s).
const STABILITY_FD_STEP: f64 = 1e-6;

impl<const N: usize> Rod<N> {
    /// The conjugate points of the answer with base unknowns `x` (force in N, moment per
    /// total length in N) under fixed tensions: how many there are, counted with multiplicity
    /// (the Morse index), the arc length (mm) of the first, and false when no verdict could be
    /// made (J not finite or its eigenvalues not found somewhere along the rod).
    pub(super) fn conjugate_points(
        &self,
        x: &Vector6<f64>,
        tensions_n: &[f64],
        loads: &Loads,
        steps: usize,
    ) -> (u32, Option<f64>, bool) {
        let h = STABILITY_FD_STEP * (1.0 + x.amax());
        let xs: [Vector6<f64>; 7] = core::array::from_fn(|i| {
            let mut xi = *x;
            if i > 0 {
                xi[i - 1] += h;
            }
            xi
        });
        // First on the coarse integration the solver's own Jacobians use (a quarter of the
        // steps, at least four a segment): no conjugate point there, on a rod that turns less
        // than REFINE_ABOVE_RAD a coarse step, is the verdict (most answers: a third of the
        // cost). Any conjugate point is found again, and placed, as finely as the answer was
        // integrated.
        let coarse = jacobian_steps(steps);
        if coarse < steps {
            let (count, _, judged, turn) = self.scan(&xs, h, tensions_n, loads, coarse);
            if judged && count == 0 && turn <= REFINE_ABOVE_RAD {
                return (0, None, true);
            }
        }
        // As finely as the answer was integrated: a rod whose frame turns far in a step is
        // scanned again with the refined steps its solve took.
        let (count, first, judged, turn) = self.scan(&xs, h, tensions_n, loads, steps);
        if turn <= REFINE_ABOVE_RAD {
            return (count, first, judged);
        }
        let factor = if turn.is_finite() {
            (libm::ceil(turn / FINE_TURN_RAD) as usize).clamp(2, MOST_REFINEMENT)
        } else {
            MOST_REFINEMENT
        };
        let (count, first, judged, _) =
            self.scan(&xs, h, tensions_n, loads, (steps * factor).min(MOST_STEPS));
        (count, first, judged)
    }

    /// [`conjugate_points`](Self::conjugate_points) at `steps` per segment from the answer's
    /// unknowns and their six perturbations by `h` (`xs`), and the most the answer's frame
    /// turned in a step (rad).
    fn scan(
        &self,
        xs: &[Vector6<f64>; 7],
        h: f64,
        tensions_n: &[f64],
        loads: &Loads,
        steps: usize,
    ) -> (u32, Option<f64>, bool, f64) {
        let length = self.length_mm();
        let mut first = None;
        let mut judged = true;
        let mut count = 0;
        let mut falling = (0_i64, 0_i64);
        let mut at_base: Option<Matrix6<f64>> = None;
        let n_tendons = self.n_tendons();
        let shots = self.shoot_together(xs, tensions_n, loads, steps, |s, k, ys, local| {
            let carried = |i: usize| {
                let (n, m) = self.carried_wrench(k, &ys[i], &local(i)[..n_tendons]);
                let m = m / length;
                Vector6::new(n.x, n.y, n.z, m.x, m.y, m.z)
            };
            let base = carried(0);
            let j = Matrix6::from_fn(|r, c| (carried(c + 1)[r] - base[r]) / h);
            // Relative to the base, where the tendons' pull already turns with the strains:
            // M(s) = J(s)·J(0)⁻¹ starts at I and is singular where J(s) is.
            let Some(start) = at_base else {
                at_base = j.try_inverse();
                return;
            };
            // M's eigenvalues in the left half-plane: the real ones and the complex ones. A
            // real eigenvalue through zero is a conjugate point (two for a round rod's two
            // planes); a complex pair crossing the imaginary axis (M turning like a rotation,
            // |λ| near 1) or landing on the real axis is not: the change of the real count not
            // made up by the complex one.
            let (mut real, mut complex) = (0_i64, 0_i64);
            let m = j * start;
            // Within ½ of I (Frobenius) every eigenvalue is within ½ of 1: none to count, and
            // no eigen-decomposition to pay for.
            if (m - Matrix6::identity()).norm() >= 0.5 {
                // A matrix the differences left non-finite, or whose Schur form settles
                // neither at machine precision nor at SCHUR_FALLBACK_TOLERANCE, is no
                // verdict (a straight round rod held by four symmetric tendons, the holes
                // turned by 1e-9 rad: repeated eigenvalues, the first did not settle).
                let Some(schur) = m
                    .iter()
                    .all(|v| v.is_finite())
                    .then(|| {
                        nalgebra::Schur::try_new(m, f64::EPSILON, SCHUR_ITERATIONS).or_else(|| {
                            nalgebra::Schur::try_new(m, SCHUR_FALLBACK_TOLERANCE, SCHUR_ITERATIONS)
                        })
                    })
                    .flatten()
                else {
                    judged = false;
                    return;
                };
                for e in schur.complex_eigenvalues().iter() {
                    if e.re <= 0.0 {
                        if e.im.abs() <= REAL_EIGENVALUE * (1.0 + e.re.abs()) {
                            real += 1;
                        } else {
                            complex += 1;
                        }
                    }
                }
            }
            let (real_before, complex_before) = falling;
            if real != real_before {
                let crossed = ((real - real_before) + (complex - complex_before)).unsigned_abs();
                if crossed > 0 {
                    count += crossed as u32;
                    first = first.or(Some(s));
                }
            }
            falling = (real, complex);
        });
        (count, first, judged, shots[0].max_turn_rad)
    }

    /// The stability of the converged `result` at its tensions, under `loads`: under fixed
    /// tensions when `held` is false, else with its taut tendons' lengths held (displacement
    /// control).
    pub(super) fn stability(
        &self,
        result: &StaticsResult,
        loads: &Loads,
        steps: usize,
        held: bool,
    ) -> Stability {
        let x = self.unknowns(&result.base_force_n, &result.base_moment_nmm);
        let (index, first, judged) = self.conjugate_points(&x, &result.tensions_n, loads, steps);
        if !judged {
            return Stability::NotChecked;
        }
        let Some(conjugate_at_mm) = first.filter(|_| index > 0) else {
            return Stability::Stable;
        };
        let count = self.n_tendons();
        let taut: heapless::Vec<usize, MAX_TENDONS> =
            (0..count).filter(|&i| result.tensions_n[i] > 0.0).collect();
        if held && !taut.is_empty() {
            let mut tensions = SVector::<f64, MAX_TENDONS>::zeros();
            tensions.as_mut_slice()[..count].copy_from_slice(&result.tensions_n);
            let response = self.held_response(result, (&tensions, &taut), loads, steps);
            if HeldCompliance::new(&response, &taut).negative_count() == index {
                return Stability::Stable;
            }
        }
        Stability::Unstable { conjugate_at_mm }
    }
}

/// How the taut tendons' shortenings (mm) and the tip position (mm) move with every tendon's
/// tension (N) through an equilibrium: rows 0..MAX_TENDONS the shortenings, the last three the
/// tip; one column per tendon.
pub(super) type HeldResponse = SMatrix<f64, { MAX_TENDONS + 3 }, MAX_TENDONS>;

impl<const N: usize> Rod<N> {
    /// The [`HeldResponse`] at the converged `result` with `tensions` (robot order, padded),
    /// its columns those of the tendons `set` (robot order; the rest zero): one reduced
    /// Jacobian, central differences of the coarse shot (forward ones left a redundant
    /// pattern's eigenvalue at up to 2e-7 of the largest, either sign: too near the smallest
    /// real ones, 6e-6).
    pub(super) fn held_response(
        &self,
        result: &StaticsResult,
        (tensions, set): (&SVector<f64, MAX_TENDONS>, &[usize]),
        loads: &Loads,
        steps: usize,
    ) -> HeldResponse {
        // The set's tensions are the unknowns, gathered first; the others stay as they are.
        let mut gathered = SVector::<f64, MAX_TENDONS>::zeros();
        for (p, &i) in set.iter().enumerate() {
            gathered[p] = tensions[i];
        }
        let reduced = self.reduced_jacobian(
            result,
            (&gathered, set.len()),
            loads,
            (steps, Differences::Central),
            |e| {
                let mut t: [f64; MAX_TENDONS] = core::array::from_fn(|i| tensions[i].max(0.0));
                for (p, &i) in set.iter().enumerate() {
                    t[i] = e[p].max(0.0);
                }
                t
            },
            |shot| {
                let s = self.shortenings(shot);
                let tip = super::rod::position(&shot.tip);
                SVector::<f64, { MAX_TENDONS + 3 }>::from_fn(|i, _| {
                    if i < MAX_TENDONS {
                        s[i]
                    } else {
                        tip[i - MAX_TENDONS]
                    }
                })
            },
        );
        let mut response = HeldResponse::zeros();
        for (p, &i) in set.iter().enumerate() {
            response.set_column(i, &reduced.jacobian.column(p));
        }
        response
    }
}

/// The compliance P = ∂(shortenings)/∂(tensions) of a set of tendons held at their lengths
/// (its symmetric part, in the set's order, padded with the identity), its eigen-decomposition,
/// and which eigenvectors are the tendons' redundancy ([`REDUNDANT_EIGENVALUE`]).
pub(super) struct HeldCompliance {
    eigen: nalgebra::SymmetricEigen<f64, nalgebra::Const<MAX_TENDONS>>,
    redundant: [bool; MAX_TENDONS],
    size: usize,
}

impl HeldCompliance {
    /// The held compliance of the tendons `set` (robot order) from `response`.
    pub(super) fn new(response: &HeldResponse, set: &[usize]) -> Self {
        let mut p = SMatrix::<f64, MAX_TENDONS, MAX_TENDONS>::zeros();
        let mut tip = SMatrix::<f64, 3, MAX_TENDONS>::zeros();
        for (a, &i) in set.iter().enumerate() {
            for (b, &j) in set.iter().enumerate() {
                p[(a, b)] = response[(i, j)];
            }
            for r in 0..3 {
                tip[(r, a)] = response[(MAX_TENDONS + r, i)];
            }
        }
        // Symmetric in exact arithmetic (a conservative system): its symmetric part, padded
        // with the identity.
        let mut p = (p + p.transpose()) * 0.5;
        let largest = p.norm();
        for a in set.len()..MAX_TENDONS {
            p[(a, a)] = 1.0;
        }
        let eigen = p.symmetric_eigen();
        let moves = tip.norm();
        let redundant = core::array::from_fn(|k| {
            let on_set = eigen.eigenvectors.column(k).rows(0, set.len()).norm() > 0.5;
            on_set
                && eigen.eigenvalues[k].abs() <= REDUNDANT_EIGENVALUE * largest
                && (tip * eigen.eigenvectors.column(k)).norm() <= REDUNDANT_TIP * moves
        });
        Self {
            eigen,
            redundant,
            size: set.len(),
        }
    }

    /// The count of P's negative eigenvalues, the redundancy not counted (it has no sign).
    pub(super) fn negative_count(&self) -> u32 {
        (0..MAX_TENDONS)
            .filter(|&k| {
                !self.redundant[k]
                    && self.eigen.eigenvalues[k].partial_cmp(&0.0)
                        != Some(core::cmp::Ordering::Greater)
            })
            .count() as u32
    }

    /// The redundant patterns: tension changes (set order) that move nothing.
    pub(super) fn redundant_patterns(
        &self,
    ) -> impl Iterator<Item = SVector<f64, MAX_TENDONS>> + '_ {
        (0..MAX_TENDONS)
            .filter(|&k| self.redundant[k])
            .map(|k| self.eigen.eigenvectors.column(k).into_owned())
    }

    /// The least-norm tension change (N, set order) that shortens the set's tendons by
    /// `shortfall` (mm): P's pseudo-inverse, the redundant patterns left out.
    pub(super) fn solve_leaving_patterns(
        &self,
        shortfall: &SVector<f64, MAX_TENDONS>,
    ) -> SVector<f64, MAX_TENDONS> {
        let mut step = SVector::<f64, MAX_TENDONS>::zeros();
        for k in (0..MAX_TENDONS).filter(|&k| !self.redundant[k]) {
            let v = self.eigen.eigenvectors.column(k);
            let value = self.eigen.eigenvalues[k];
            if value != 0.0 && v.rows(0, self.size).norm() > 0.5 {
                step += v * (v.dot(shortfall) / value);
            }
        }
        step
    }
}
