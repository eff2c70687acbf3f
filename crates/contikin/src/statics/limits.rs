//! The tendons' rated loads enforced on servo commands: the tensions a command will cause,
//! found by displacement-controlled statics (the servos hold the tendons' lengths), checked
//! before the command is sent.

use super::{Loads, StaticsOptions, StaticsResult};
use crate::{Error, Robot, Rod};

/// Checks servo commands against the tendons' rated loads ([`Tendon::max_tension_n`]) of a
/// robot, under the loads it is told, warm-started from the last command it checked.
///
/// A command is refused when a tendon would be over its limit ([`Error::OverTension`]), and
/// also when the statics find no stable equilibrium there ([`Error::ModelFailed`]): a tension
/// that cannot be predicted is not known to be safe.
///
/// # Examples
/// ```
/// use contikin::{Loads, Robot, RobotDescription, TensionGuard};
/// let mut d = RobotDescription::from(Robot::tdcr_modeling());
/// for t in d.segments.iter_mut().flat_map(|s| s.tendons.iter_mut()) {
///     t.max_tension_n = Some(10.0);
/// }
/// let robot = Robot::<2>::try_from(d)?;
/// let mut guard = TensionGuard::new(&robot, Loads::default())?.expect("the robot has limits");
/// let neutral = [90.0; 6];
/// assert!(guard.check(&neutral).is_ok());
/// // Tendon 0 pulled in 0.5 mm past the others on this axially stiff rod: kilonewtons.
/// let mut hard = neutral;
/// hard[0] += 1.2; // deg, on a 25.5 mm pulley
/// assert!(matches!(guard.check(&hard), Err(contikin::Error::OverTension { tendon: 0, .. })));
/// // Without limits there is nothing to check.
/// assert!(TensionGuard::new(&Robot::tdcr_modeling(), Loads::default())?.is_none());
/// # Ok::<(), contikin::Error>(())
/// ```
///
/// [`Tendon::max_tension_n`]: crate::Tendon::max_tension_n
#[derive(Clone, Debug)]
pub struct TensionGuard<const N: usize> {
    robot: Robot<N>,
    rod: Rod<N>,
    loads: Loads,
    /// The last command's equilibrium: the next check's warm start.
    last: Option<StaticsResult>,
}

impl<const N: usize> TensionGuard<N> {
    /// The guard of `robot` under `loads`; `None` when no tendon has a rated load. A robot
    /// with limits but no backbone is an error (the statics cannot predict its tensions).
    pub fn new(robot: &Robot<N>, loads: Loads) -> Result<Option<Self>, Error> {
        if !robot.has_tension_limits() {
            return Ok(None);
        }
        let rod = Rod::from_robot(robot).map_err(|e| match e {
            Error::Backbone { segment, .. } => Error::Backbone {
                segment,
                reason: crate::robot::TENSION_LIMITS_NEED_A_BACKBONE,
            },
            e => e,
        })?;
        Ok(Some(Self {
            robot: robot.clone(),
            rod,
            loads,
            last: None,
        }))
    }

    /// The loads it checks under.
    pub fn loads(&self) -> &Loads {
        &self.loads
    }

    /// Checks servo angles (deg, robot order; each inside its range): the equilibrium there
    /// when every tendon is within its limit, else why not.
    pub fn check(&mut self, servo_angles_deg: &[f64]) -> Result<&StaticsResult, Error> {
        let d = self
            .robot
            .tendon_displacements_from_servo_angles(servo_angles_deg)?;
        let options = StaticsOptions::default();
        // With friction, from the last checked command's tendon history: the tensions depend
        // on the way the servos came.
        let with_history;
        let rod = match &self.last {
            Some(last) if self.rod.has_friction() => {
                with_history = self.rod.with_history(last);
                &with_history
            }
            _ => &self.rod,
        };
        let mut r = rod.solve_displacements(&d, &self.loads, self.last.as_ref(), &options)?;
        if !r.converged() && self.last.is_some() {
            // A warm start from far away can fail where a cold one does not.
            r = rod.solve_displacements(&d, &self.loads, None, &options)?;
        }
        if !r.converged() {
            return Err(Error::ModelFailed {
                model: "tension check (statics)",
                reason: crate::model::statics_failure(r.status),
            });
        }
        // Each tendon's largest tension along it (with friction, inside a let-out one).
        self.robot.check_tensions(&r.largest_tensions_n())?;
        Ok(self.last.insert(r))
    }
}
