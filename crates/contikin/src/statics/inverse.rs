//! Inverse statics: the tendon commands that put the loaded tip on a target.
//!
//! The commands are parameterised as the constant-curvature model parameterises them: a bend
//! per segment (bending vectors u, rad), mapped to tendon shortenings by the robot's tendon
//! map with pass-through tendons (as the rod routes them). Each iteration solves the
//! displacement-controlled statics (warm-started) and corrects u by a damped least-squares
//! step through an approximate Jacobian of the loaded tip: the constant-curvature one at the
//! start, then Broyden-updated from the measured moves. The redundancy (2N bends for a 3-D
//! target) is resolved as the CC solver resolves it: the least change from the CC answer.

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::{Loads, StaticsOptions, StaticsResult};
use crate::{
    BendingVectors, Config, Coupling, Error, IkOptions, IkStatus, Robot, Rod, TendonValues,
};

/// Settings of [`Rod::solve_inverse`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseStaticsOptions {
    /// Stop when the loaded tip is this close to the target (mm). Default 1e-3.
    pub tolerance_mm: f64,
    /// Statics solves at most. Default 30.
    pub max_iterations: u32,
    /// The statics solver's own settings.
    pub statics: StaticsOptions,
}

impl Default for InverseStaticsOptions {
    fn default() -> Self {
        Self {
            tolerance_mm: 1e-3,
            max_iterations: 30,
            statics: StaticsOptions::default(),
        }
    }
}

/// What [`Rod::solve_inverse`] found.
#[derive(Clone, Debug, PartialEq)]
pub struct InverseStaticsResult<const N: usize> {
    /// The commanded bend (robot's convention) whose tendon map gives the commands.
    pub config: Config<N>,
    /// The commanded tendon shortenings (mm, robot order): what the servos hold.
    pub tendon_displacements_mm: TendonValues,
    /// The statics at those commands: tip, tensions, shape.
    pub statics: StaticsResult,
    /// How far the loaded tip is from the target (mm).
    pub residual_mm: f64,
    /// How far the constant-curvature answer's commands put the loaded tip from the target
    /// (mm): what the CC model alone would miss by.
    pub cc_miss_mm: f64,
    /// True when the residual is within the tolerance and the statics converged.
    pub converged: bool,
    /// Statics solves used.
    pub iterations: u32,
}

impl<const N: usize> Rod<N> {
    /// The tendon commands (mm) that put the tip of the loaded rod on `target` (mm), started
    /// from the constant-curvature answer of `robot` (the robot this rod was built from).
    /// An unreachable target for the CC model is an error; a target the loads keep the tip
    /// from is a result that is not converged, with its residual.
    ///
    /// # Examples
    /// ```
    /// use contikin::{InverseStaticsOptions, Loads, Robot, Rod};
    /// use nalgebra::Vector3;
    /// let robot = Robot::tdcr_modeling();
    /// let rod = Rod::from_robot(&robot)?;
    /// let loads = Loads { tip_force_n: Vector3::new(0.0, 0.0, -0.05), ..Loads::default() };
    /// let r = rod.solve_inverse(&robot, &Vector3::new(40.0, 30.0, 170.0), &loads, &InverseStaticsOptions::default())?;
    /// assert!(r.converged && r.residual_mm < 1e-3);
    /// assert!(r.cc_miss_mm > 1.0); // the CC answer alone misses by millimetres
    /// # Ok::<(), contikin::Error>(())
    /// ```
    pub fn solve_inverse(
        &self,
        robot: &Robot<N>,
        target: &Vector3<f64>,
        loads: &Loads,
        options: &InverseStaticsOptions,
    ) -> Result<InverseStaticsResult<N>, Error> {
        if let Some(index) = target.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFiniteInput {
                what: "target",
                index,
            });
        }
        let map = robot.clone().with_coupling(Coupling::PassThrough);
        let cc = map.solve(target, None, &IkOptions::default());
        if cc.status != IkStatus::Converged {
            return Err(Error::UnreachableTarget {
                residual_mm: cc.residual_mm,
            });
        }
        let mut u = cc.q.to_bending_vectors(map.convention());
        let mut commands = map.tendon_displacements_u(&u);
        let mut statics = self.solve_displacements(&commands, loads, None, &options.statics)?;
        let cc_miss_mm = (statics.tip_mm - target).norm();
        // The approximate Jacobian of the loaded tip in u: the CC one to start with.
        let cc_jacobian = map.jacobian_u(&u);
        let mut j = SMatrix::<f64, 3, 8>::zeros();
        for (k, block) in cc_jacobian.0.iter().enumerate() {
            j.fixed_view_mut::<3, 2>(0, 2 * k).copy_from(block);
        }
        let mut iterations = 1;
        let mut error = target - statics.tip_mm;
        while error.norm() > options.tolerance_mm && iterations < options.max_iterations {
            // Damped least squares: Δu = Jᵀ(JJᵀ + λI)⁻¹e, λ small against JJᵀ (the columns
            // past 2N stay zero: the Broyden steps never move them).
            let gram = j * j.transpose();
            let damped = gram + Matrix3::identity() * (1e-9 * gram.trace());
            let Some(y) = damped.cholesky().map(|c| c.solve(&error)) else {
                break;
            };
            let du = j.transpose() * y;
            let mut next: BendingVectors<N> = u;
            for (k, v) in next.iter_mut().enumerate() {
                v.x += du[2 * k];
                v.y += du[2 * k + 1];
            }
            map.project(&mut next);
            let next_commands = map.tendon_displacements_u(&next);
            let next_statics =
                self.solve_displacements(&next_commands, loads, Some(&statics), &options.statics)?;
            iterations += 1;
            if !next_statics.converged() {
                break;
            }
            // Broyden: the measured tip move along the step taken.
            let mut step = SMatrix::<f64, 8, 1>::zeros();
            for k in 0..N {
                step[2 * k] = next[k].x - u[k].x;
                step[2 * k + 1] = next[k].y - u[k].y;
            }
            let moved = next_statics.tip_mm - statics.tip_mm;
            let norm = step.norm_squared();
            if norm > 0.0 {
                j += (moved - j * step) * (step.transpose() / norm);
            }
            u = next;
            commands = next_commands;
            statics = next_statics;
            error = target - statics.tip_mm;
        }
        let residual_mm = error.norm();
        Ok(InverseStaticsResult {
            config: Config::from_bending_vectors(&u, robot.convention()),
            tendon_displacements_mm: commands,
            converged: residual_mm <= options.tolerance_mm && statics.converged(),
            statics,
            residual_mm,
            cc_miss_mm,
            iterations,
        })
    }
}
