//! Servo angles along a solved trajectory: the steps between neighbouring points and the
//! servo speeds a schedule asks for (std only: it allocates per point).

use std::vec::Vec;

use crate::parallel::CHUNK_POINTS;
use crate::{Error, Robot, TendonValues, TrajectorySolution};

/// The largest changes between neighbouring points of a solved trajectory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Steps {
    /// Largest ‖Δuᵢ‖ of one segment's bending vector (rad).
    pub max_joint_step_rad: f64,
    /// Largest |Δγ| of one servo (deg).
    pub max_servo_step_deg: f64,
}

impl Steps {
    /// The steps from one point (bending vectors, servo angles) to the next.
    fn between<const N: usize>(
        u0: &crate::BendingVectors<N>,
        a0: &[f64],
        u1: &crate::BendingVectors<N>,
        a1: &[f64],
    ) -> Self {
        Self {
            max_joint_step_rad: u0
                .iter()
                .zip(u1)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max),
            max_servo_step_deg: a0
                .iter()
                .zip(a1)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max),
        }
    }

    /// The larger of each.
    fn max(self, other: Self) -> Self {
        Self {
            max_joint_step_rad: self.max_joint_step_rad.max(other.max_joint_step_rad),
            max_servo_step_deg: self.max_servo_step_deg.max(other.max_servo_step_deg),
        }
    }
}

/// Largest |Δγ| of one servo between neighbouring rows of `angles_deg` (deg, `width` angles
/// per row, row-major): 0 for fewer than two rows.
///
/// # Examples
/// ```
/// let rows = [90.0, 90.0, 92.5, 89.0, 91.0, 89.5];
/// assert_eq!(contikin::max_servo_step_deg(&rows, 2), 2.5);
/// ```
pub fn max_servo_step_deg(angles_deg: &[f64], width: usize) -> f64 {
    if width == 0 {
        return 0.0;
    }
    angles_deg
        .chunks_exact(width)
        .zip(angles_deg.chunks_exact(width).skip(1))
        .flat_map(|(a, b)| a.iter().zip(b).map(|(x, y)| (y - x).abs()))
        .fold(0.0, f64::max)
}

/// Servo angles along a solved trajectory and how fast they change.
#[derive(Clone, Debug, PartialEq)]
pub struct ServoSchedule {
    /// Servo angles (deg) per point, robot tendon order.
    pub angles_deg: Vec<TendonValues>,
    /// Time between points (s).
    pub dt_s: f64,
    /// Largest |Δγ| over neighbouring points and servos (deg).
    pub max_step_deg: f64,
    /// Largest |Δγ|/dt over neighbouring points and servos (deg/s).
    pub max_speed_deg_per_s: f64,
    /// The first servo (robot order) turned faster than its actuator's `speed_deg_per_s`.
    pub too_fast: Option<Error>,
    /// The first servo angle outside its range, if any.
    pub out_of_range: Option<Error>,
}

impl ServoSchedule {
    /// True when no servo must turn faster than its actuator can and none leaves its range.
    pub fn feasible(&self) -> bool {
        self.too_fast.is_none() && self.out_of_range.is_none()
    }
}

impl<const N: usize> TrajectorySolution<N> {
    /// Largest change of one segment's bending vector ‖Δuᵢ‖ between neighbouring points
    /// (rad): how far the robot's shape jumps (unlike Δφ, it is small near straight).
    pub fn max_joint_step_rad(&self, robot: &Robot<N>) -> f64 {
        let mut scratch = std::vec![0.0; self.points.len() * robot.n_tendons()];
        self.servo_angles_into(robot, &mut scratch)
            .map_or(0.0, |s| s.max_joint_step_rad)
    }

    /// Writes every point's servo angles (deg, unchecked, `n_tendons` per point, row-major)
    /// into `out`, and returns the largest steps between neighbours. Runs on rayon's pool
    /// in chunks of points; the result does not depend on the thread count.
    pub fn servo_angles_into(&self, robot: &Robot<N>, out: &mut [f64]) -> Result<Steps, Error> {
        use rayon::prelude::*;
        let width = robot.n_tendons();
        if out.len() != self.points.len() * width {
            return Err(Error::WrongLength {
                what: "servo angle output",
                expected: self.points.len() * width,
                found: out.len(),
            });
        }
        let bending = |k: usize| self.points[k].q.to_bending_vectors(robot.convention());
        let steps = out
            .par_chunks_mut((width * CHUNK_POINTS).max(1))
            .enumerate()
            .map(|(c, rows)| {
                let first = c * CHUNK_POINTS;
                let mut steps = Steps::default();
                // The point before the chunk, for the step across its start.
                let mut before = [0.0; crate::MAX_TENDONS];
                let mut previous = first.checked_sub(1).map(|k| {
                    let u = bending(k);
                    robot.write_servo_angles_u(&u, &mut before[..width]);
                    u
                });
                for i in 0..rows.len() / width.max(1) {
                    let (done, rest) = rows.split_at_mut(i * width);
                    let row = &mut rest[..width];
                    let u = bending(first + i);
                    robot.write_servo_angles_u(&u, row);
                    if let Some(pu) = &previous {
                        let pa = match i {
                            0 => &before[..width],
                            _ => &done[(i - 1) * width..],
                        };
                        steps = steps.max(Steps::between(pu, pa, &u, row));
                    }
                    previous = Some(u);
                }
                steps
            })
            .reduce(Steps::default, Steps::max);
        Ok(steps)
    }

    /// Servo angles at every point (paper eq. 8) with `dt_s` (s) between points, checked
    /// against every actuator's speed and range.
    pub fn servo_schedule(&self, robot: &Robot<N>, dt_s: f64) -> ServoSchedule {
        let width = robot.n_tendons();
        let mut flat = std::vec![0.0; self.points.len() * width];
        let steps = self.servo_angles_into(robot, &mut flat).unwrap_or_default();
        let angles_deg: Vec<TendonValues> = flat
            .chunks_exact(width.max(1))
            .map(|row| row.iter().copied().collect())
            .collect();
        let out_of_range = angles_deg
            .iter()
            .find_map(|a| robot.check_servo_angles(a).err());
        let too_fast = robot.tendons().enumerate().find_map(|(tendon, t)| {
            let largest = angles_deg
                .windows(2)
                .map(|w| (w[1][tendon] - w[0][tendon]).abs())
                .fold(0.0, f64::max);
            let speed_deg_per_s = largest / dt_s;
            let limit_deg_per_s = t.actuator.speed_deg_per_s;
            (speed_deg_per_s > limit_deg_per_s).then_some(Error::ServoTooFast {
                tendon,
                speed_deg_per_s,
                limit_deg_per_s,
            })
        });
        let max_step = steps.max_servo_step_deg;
        ServoSchedule {
            angles_deg,
            dt_s,
            max_step_deg: max_step,
            max_speed_deg_per_s: max_step / dt_s,
            too_fast,
            out_of_range,
        }
    }
}
