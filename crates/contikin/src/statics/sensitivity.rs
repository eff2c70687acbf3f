//! How the tip moves with the tendon commands at a displacement-controlled equilibrium: the
//! load-aware Jacobian a tip controller steps with.

use nalgebra::{SMatrix, SVector};

use super::rod::position;
use super::{Loads, StaticsOptions, StaticsResult};
use crate::{MAX_TENDONS, Rod};

/// Quantities read from a shot: the tip position (3) and every tendon's shortening.
const Q: usize = 3 + MAX_TENDONS;

impl<const N: usize> Rod<N> {
    /// How the tip moves with the tendon displacements (mm per mm, robot order) at the
    /// displacement-controlled equilibrium `statics` (a converged
    /// [`solve_displacements`](Self::solve_displacements)): through the taut tendons'
    /// compliance, d tip/d s_T = (d tip/dτ_T)·(d s_T/dτ_T)⁻¹, both from one reduced Jacobian
    /// (coarse shots in the base wrench and the tensions, the rod kept in equilibrium). A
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
        let count = self.n_tendons();
        let mut tensions = SVector::<f64, MAX_TENDONS>::zeros();
        for (t, s) in tensions.iter_mut().zip(&statics.tensions_n) {
            *t = s.max(0.0);
        }
        let r = self.reduced_jacobian::<Q, MAX_TENDONS>(
            statics,
            (&tensions, count),
            loads,
            options.steps_per_segment.max(1),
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
        out
    }
}
