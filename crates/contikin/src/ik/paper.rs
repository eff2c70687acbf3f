//! The paper's solver, eq. (12), as published.

use nalgebra::Vector3;

use super::linalg::{finite3, gram_pseudo_solve};
use crate::{Config, IkResult, IkStatus, PaperOptions, Robot};

impl<const N: usize> Robot<N> {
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
