//! Scratch: iteration counts on the dense Fig. 8 line.
use contikin::nalgebra::Vector3;
use contikin::{Robot, Solver};
fn main() {
    let robot = Robot::paper();
    let line: Vec<_> = contikin::line(
        Vector3::new(201.0, 139.0, 104.0),
        Vector3::new(228.0, -68.0, 104.0),
        10_000,
    )
    .unwrap()
    .collect();
    let sol = robot.solve_trajectory(line.iter().copied(), None, Solver::default());
    let mut hist = [0usize; 10];
    for r in &sol.points {
        hist[(r.iterations as usize).min(9)] += 1;
    }
    println!("iterations histogram {hist:?}");
    let res: Vec<f64> = sol.points.iter().map(|r| r.residual_mm).collect();
    println!("max residual {:e}", res.iter().cloned().fold(0.0, f64::max));
}
