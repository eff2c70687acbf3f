//! How the tip moves with the tendon commands at a displacement-controlled equilibrium: the
//! load-aware Jacobian a tip controller steps with.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

use super::rod::position;
use super::shooting::Differences;
use super::{Loads, StaticsOptions, StaticsResult};
use crate::{MAX_TENDONS, Rod};

/// Quantities read from a shot: the tip position (3) and every tendon's shortening.
const Q: usize = 3 + MAX_TENDONS;

impl<const N: usize> Rod<N> {
    /// How the tip moves with the tendon displacements (mm per mm, robot order) at the
    /// displacement-controlled equilibrium `statics` (a converged
    /// [`solve_displacements`](Self::solve_displacements)): through the taut tendons'
    /// compliance, d tip/d s_T = (d tip/dτ_T)·(d s_T/dτ_T)⁻¹, both from one reduced Jacobian
    /// (central differences of coarse shots in the base wrench and the tensions, the rod kept
    /// in equilibrium: where every tendon is taut their compliance is ill-conditioned, and
    /// forward differences were 1 % off on such a case, these 4e-4; within 1.6e-3 over 256
    /// random cases, test). A
    /// slack tendon's column is what pulling it in does once its slack is taken up (the
    /// derivative at zero tension, one-sided): letting it out moves nothing, and neither
    /// does pulling it in by less than its slack.
    ///
    /// # Examples
    /// ```
    /// use contikin::{Loads, Rod, StaticsOptions};
    /// let rod = Rod::tdcr_modeling();
    /// let (loads, o) = (Loads::default(), StaticsOptions::default());
    /// let d = [1.0, -0.2, -0.3, 0.5, 0.1, -0.2];
    /// let at = rod.solve_displacements(&d, &loads, None, &o)?;
    /// let j = rod.displacement_jacobian(&at, &loads, &o);
    /// // Tendon 1 pulled in 0.01 mm further: the tip moves as the Jacobian says.
    /// let mut d2 = d;
    /// d2[0] += 0.01;
    /// let moved = rod.solve_displacements(&d2, &loads, Some(&at), &o)?.tip_mm - at.tip_mm;
    /// assert!((moved - j.column(0) * 0.01).norm() < 0.05 * moved.norm());
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn displacement_jacobian(
        &self,
        statics: &StaticsResult,
        loads: &Loads,
        options: &StaticsOptions,
    ) -> SMatrix<f64, 3, MAX_TENDONS> {
        self.linearize(statics, loads, options).jacobian
    }

    /// The [`Linearization`] at `statics` (its base wrench and tensions): the displacement
    /// Jacobian of [`displacement_jacobian`](Self::displacement_jacobian), and what moving
    /// the point along needs.
    pub fn linearize(
        &self,
        statics: &StaticsResult,
        loads: &Loads,
        options: &StaticsOptions,
    ) -> Linearization {
        self.linearize_by(statics, loads, options, Differences::Central)
    }

    /// [`linearize`](Self::linearize) by the given differences of the coarse shots: central
    /// for a Jacobian that is the answer, forward (half the shots) for one that only steers.
    pub(crate) fn linearize_by(
        &self,
        statics: &StaticsResult,
        loads: &Loads,
        options: &StaticsOptions,
        differences: Differences,
    ) -> Linearization {
        let count = self.n_tendons();
        let mut tensions = SVector::<f64, MAX_TENDONS>::zeros();
        for (t, s) in tensions.iter_mut().zip(&statics.tensions_n) {
            *t = s.max(0.0);
        }
        let r = self.reduced_jacobian::<Q, MAX_TENDONS>(
            statics,
            (&tensions, count),
            loads,
            (options.steps_per_segment.max(1), differences),
            |t| core::array::from_fn(|i| t[i].max(0.0)),
            |shot| {
                let p = position(&shot.tip);
                let s = self.shortenings(shot);
                SVector::from_fn(|i, _| if i < 3 { p[i] } else { s[i - 3] })
            },
        );
        let taut: heapless::Vec<bool, MAX_TENDONS> =
            (0..count).map(|i| statics.tensions_n[i] > 0.0).collect();
        let mut out = SMatrix::<f64, 3, MAX_TENDONS>::zeros();
        let mut by_set: Option<(usize, SMatrix<f64, 3, MAX_TENDONS>)> = None;
        for c in 0..count {
            // The tendons that hold their length: the taut ones, and this one once its slack
            // is taken up. Columns of the taut tendons share one set.
            let set: heapless::Vec<usize, MAX_TENDONS> =
                (0..count).filter(|&i| taut[i] || i == c).collect();
            let key = if taut[c] { usize::MAX } else { c };
            let per_shortening = match by_set {
                Some((k, m)) if k == key => m,
                _ => {
                    // C_SS (identity past the set) and Y_S: the tip per tension.
                    let mut compliance = SMatrix::<f64, MAX_TENDONS, MAX_TENDONS>::identity();
                    let mut tip = SMatrix::<f64, 3, MAX_TENDONS>::zeros();
                    for (a, &i) in set.iter().enumerate() {
                        for (b, &j) in set.iter().enumerate() {
                            compliance[(a, b)] = r.jacobian[(3 + i, j)];
                        }
                        for row in 0..3 {
                            tip[(row, a)] = r.jacobian[(row, i)];
                        }
                    }
                    let m = compliance
                        .try_inverse()
                        .map_or_else(SMatrix::zeros, |inverse| tip * inverse);
                    by_set = Some((key, m));
                    m
                }
            };
            let a = set.iter().position(|&i| i == c).expect("c is in its set");
            out.set_column(c, &per_shortening.column(a));
        }
        Linearization {
            point: statics.clone(),
            compliance: r
                .jacobian
                .fixed_view::<MAX_TENDONS, MAX_TENDONS>(3, 0)
                .into_owned(),
            wrench_follows: r.wrench_follows,
            jacobian: out,
            // A shot that failed (NaN) at a point predicted too far: unusable, say so.
            residual: match r.residual.amax() / self.load_scale(&statics.tensions_n, loads) {
                e if e.is_finite() && out.iter().all(|v| v.is_finite()) => e,
                _ => f64::INFINITY,
            },
            shortenings_mm: core::array::from_fn(|i| r.value[3 + i]),
        }
    }

    /// The tip's compliance (mm/N) at the displacement-controlled equilibrium `statics`: how
    /// the tip moves per newton of extra tip force (base frame, column k for force along
    /// axis k), every tendon holding its length (the taut ones' tensions follow; a slack one
    /// stays slack). C = Y_F − Y_T·S_T⁻¹·S_F from one reduced Jacobian in the tip force and
    /// the taut tensions (central differences of coarse shots, the rod kept in equilibrium):
    /// Y the tip and S the taut tendons' shortenings, per force and per tension. A straight
    /// cantilever's is L³/(3·EI) across and L/EA along (test, with finite differences of
    /// solves; 9e-6 off those on a bent two-segment robot). Not finite where the shots fail.
    ///
    /// # Examples
    /// ```
    /// use contikin::{Loads, Rod, StaticsOptions};
    /// let rod = Rod::tdcr_modeling();
    /// let (loads, o) = (Loads::default(), StaticsOptions::default());
    /// let d = [1.0, -0.2, -0.3, 0.5, 0.1, -0.2];
    /// let at = rod.solve_displacements(&d, &loads, None, &o)?;
    /// let c = rod.tip_compliance(&at, &loads, &o);
    /// // 0.01 N more along x: the tip moves as the compliance says.
    /// let mut pushed = loads;
    /// pushed.tip_force_n.x += 0.01;
    /// let moved = rod.solve_displacements(&d, &pushed, Some(&at), &o)?.tip_mm - at.tip_mm;
    /// assert!((moved - c.column(0) * 0.01).norm() < 0.02 * moved.norm());
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn tip_compliance(
        &self,
        statics: &StaticsResult,
        loads: &Loads,
        options: &StaticsOptions,
    ) -> Matrix3<f64> {
        let count = self.n_tendons();
        let taut: heapless::Vec<usize, MAX_TENDONS> = (0..count)
            .filter(|&i| statics.tensions_n[i] > 0.0)
            .collect();
        // Unknowns: the tip force (3), then the taut tensions.
        let mut extra = SVector::<f64, { 3 + MAX_TENDONS }>::zeros();
        extra.fixed_rows_mut::<3>(0).copy_from(&loads.tip_force_n);
        for (a, &i) in taut.iter().enumerate() {
            extra[3 + a] = statics.tensions_n[i];
        }
        let r = self.reduced_jacobian_in::<{ 3 + MAX_TENDONS }, { 3 + MAX_TENDONS }>(
            statics,
            (&extra, 3 + taut.len()),
            (options.steps_per_segment.max(1), Differences::Central),
            |e| {
                let mut tensions = [0.0; MAX_TENDONS];
                for (a, &i) in taut.iter().enumerate() {
                    tensions[i] = e[3 + a].max(0.0);
                }
                let mut l = *loads;
                l.tip_force_n = Vector3::new(e[0], e[1], e[2]);
                (tensions, l)
            },
            |shot| {
                let p = position(&shot.tip);
                let s = self.shortenings(shot);
                SVector::from_fn(|i, _| match i {
                    0..3 => p[i],
                    _ => taut.get(i - 3).map_or(0.0, |&t| s[t]),
                })
            },
        );
        let n = taut.len();
        let y_f: Matrix3<f64> = r.jacobian.fixed_view::<3, 3>(0, 0).into_owned();
        if n == 0 {
            return y_f;
        }
        // S_T (identity past the taut ones), S_F, Y_T.
        let mut s_t = SMatrix::<f64, MAX_TENDONS, MAX_TENDONS>::identity();
        let mut s_f = SMatrix::<f64, MAX_TENDONS, 3>::zeros();
        let mut y_t = SMatrix::<f64, 3, MAX_TENDONS>::zeros();
        for a in 0..n {
            for b in 0..n {
                s_t[(a, b)] = r.jacobian[(3 + a, 3 + b)];
            }
            for k in 0..3 {
                s_f[(a, k)] = r.jacobian[(3 + a, k)];
                y_t[(k, a)] = r.jacobian[(k, 3 + a)];
            }
        }
        match s_t.lu().solve(&s_f) {
            Some(follow) => y_f - y_t * follow,
            None => Matrix3::from_element(f64::NAN),
        }
    }

    /// The linearization after the tendon displacements moved by `change_mm` from `last`'s
    /// point, without a solve: the taut tendons' tensions moved through their compliance
    /// (Δτ_T = C_TT⁻¹·Δs_T, none below zero), the base wrench with them, and the rod
    /// linearized there (one reduced Jacobian, the cost of a fresh cycle of a tip
    /// controller). The point is an equilibrium only to first order: its
    /// [`residual`](Linearization::residual) says how far off; solve and
    /// [`linearize`](Self::linearize) when it grows.
    pub fn relinearize(
        &self,
        last: &Linearization,
        change_mm: &[f64],
        loads: &Loads,
        options: &StaticsOptions,
    ) -> Linearization {
        self.relinearize_by(last, change_mm, loads, options, Differences::Central)
    }

    /// [`relinearize`](Self::relinearize) by the given differences (as
    /// [`linearize_by`](Self::linearize_by)).
    pub(crate) fn relinearize_by(
        &self,
        last: &Linearization,
        change_mm: &[f64],
        loads: &Loads,
        options: &StaticsOptions,
        differences: Differences,
    ) -> Linearization {
        let count = self.n_tendons();
        let point = &last.point;
        let taut: heapless::Vec<usize, MAX_TENDONS> =
            (0..count).filter(|&i| point.tensions_n[i] > 0.0).collect();
        let mut c = SMatrix::<f64, MAX_TENDONS, MAX_TENDONS>::identity();
        let mut ds = SVector::<f64, MAX_TENDONS>::zeros();
        for (a, &i) in taut.iter().enumerate() {
            ds[a] = change_mm.get(i).copied().unwrap_or(0.0);
            for (b, &j) in taut.iter().enumerate() {
                c[(a, b)] = last.compliance[(i, j)];
            }
        }
        let ds_of = |i: usize| change_mm.get(i).copied().unwrap_or(0.0);
        let mut next = point.clone();
        if let Some(dt) = c.lu().solve(&ds) {
            let mut d_tension = SVector::<f64, MAX_TENDONS>::zeros();
            for (a, &i) in taut.iter().enumerate() {
                d_tension[i] = dt[a];
            }
            let dw = last.wrench_follows * d_tension;
            let (dn, dm) = self.wrench_of(&dw);
            next.base_force_n += dn;
            next.base_moment_nmm += dm;
            for &i in &taut {
                next.tensions_n[i] = (point.tensions_n[i] + d_tension[i]).max(0.0);
                next.tendon_displacements_mm[i] += ds_of(i);
            }
        }
        self.linearize_by(&next, loads, options, differences)
    }
}

/// A linearization of the displacement-controlled rod at a point (an equilibrium, or one
/// predicted from a nearby one): what a tip controller keeps between cycles.
#[derive(Clone, Debug)]
pub struct Linearization {
    /// The point: its base wrench and tensions (the rest as of the last solve).
    pub point: StaticsResult,
    /// d shortening / d tension (mm/N), every tendon as if taut, robot order.
    compliance: SMatrix<f64, MAX_TENDONS, MAX_TENDONS>,
    /// How the base wrench follows the tensions (shooting units per N).
    wrench_follows: SMatrix<f64, 6, MAX_TENDONS>,
    /// How the tip moves with the tendon displacements (mm per mm), as
    /// [`Rod::displacement_jacobian`].
    pub jacobian: SMatrix<f64, 3, MAX_TENDONS>,
    /// The tip equilibrium error of the point in the coarse shots, as a share of the load
    /// scale: what their discretization leaves at a solved equilibrium (about 1e-10 when it
    /// was solved with as many steps), more at a predicted one; infinite when the shots
    /// failed there (the Jacobian is then not to be used).
    pub residual: f64,
    /// Each tendon's shortening at the point as the coarse shot reads it (mm, robot order;
    /// past `n_tendons` zero): a slack tendon whose shortening falls below its command would
    /// be stretched, so is taut at the true equilibrium.
    pub shortenings_mm: [f64; MAX_TENDONS],
}
