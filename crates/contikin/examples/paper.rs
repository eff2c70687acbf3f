//! Reproduces the paper's results on its robot and prints them as tables:
//! `cargo run --release -p contikin --example paper`.

use contikin::nalgebra::Vector3;
use contikin::{Config, IkOptions, IkResult, PaperOptions, Robot, Solver};

fn flat(q: &Config<2>) -> [f64; 4] {
    let mut out = [0.0; 4];
    q.write_flat(&mut out).expect("four values");
    out
}

fn row(robot: &Robot<2>, label: &str, target: &Vector3<f64>, r: &IkResult<2>) {
    let q = flat(&r.q);
    let servo = robot.servo_angles_unchecked_deg(&r.q);
    let servo: Vec<String> = servo.iter().map(|g| format!("{g:6.1}")).collect();
    println!(
        "{label:<14} ({:6.1}, {:6.1}, {:6.1})  {:<15} {:>4} it  {:9.2e} mm  q = ({:.4}, {:.4}, {:.4}, {:.4})  servo deg [{}]",
        target.x,
        target.y,
        target.z,
        r.status.as_str(),
        r.iterations,
        r.residual_mm,
        q[0],
        q[1],
        q[2],
        q[3],
        servo.join(" ")
    );
}

fn main() {
    let robot = Robot::paper();
    let robust = IkOptions::default();
    println!("contikin: the robot of 'Design and Inverse Kinematics of Continuum Robots'");
    println!(
        "two 155 mm segments, tendons 22 mm from the axis, pulleys 25.5 mm, theta in [0, 90] deg\n"
    );

    println!("Paper's q = (5.8336, 0.3105, 5.7595, 1.4306):");
    let q_paper = Config::<2>::from_flat(&[5.8336, 0.3105, 5.7595, 1.4306]).expect("finite");
    let tip = robot.tip_position(&q_paper);
    println!(
        "  tip = ({:.4}, {:.4}, {:.4}) mm (paper's target (100, -100, 230) mm)",
        tip.x, tip.y, tip.z
    );
    let servo = robot
        .servo_angles_deg(&q_paper)
        .expect("inside the servo range");
    let rounded: Vec<String> = servo.iter().map(|g| format!("{:.0}", g)).collect();
    println!(
        "  servo angles = [{}] deg (paper: [83 81 105 32 85 154])\n",
        rounded.join(" ")
    );

    println!("Inverse kinematics of the paper's target:");
    let target = Vector3::new(100.0, -100.0, 230.0);
    row(
        &robot,
        "robust",
        &target,
        &robot.solve(&target, None, &robust),
    );
    row(
        &robot,
        "paper, warm",
        &target,
        &robot.solve_paper(&target, &q_paper, &PaperOptions::default()),
    );
    row(
        &robot,
        "paper, straight",
        &target,
        &robot.solve_paper(&target, &Config::straight(), &PaperOptions::default()),
    );

    println!(
        "\nFig. 8 line A(201, 139, 104) -> B(228, -68, 104) mm, t = 0, 0.2, ..., 1 s (warm-started):"
    );
    let line = contikin::line(
        Vector3::new(201.0, 139.0, 104.0),
        Vector3::new(228.0, -68.0, 104.0),
        6,
    )
    .expect("finite ends");
    let targets: Vec<_> = line.collect();
    let solution = robot.solve_trajectory(targets.iter().copied(), None, Solver::default());
    for (k, (t, r)) in targets.iter().zip(&solution.points).enumerate() {
        row(&robot, &format!("t = {:.1} s", 0.2 * k as f64), t, r);
    }
    let schedule = solution.servo_schedule(&robot, 0.2);
    println!(
        "  largest joint step {:.3} rad, largest servo speed {:.0} deg/s (MG996R ~{:.0} deg/s): {}",
        solution.max_joint_step_rad(&robot),
        schedule.max_speed_deg_per_s,
        contikin::MG996R_SPEED_DEG_PER_S,
        if schedule.feasible() {
            "feasible"
        } else {
            "too fast for the servos"
        }
    );

    println!("\nCircle r = 140 mm about (0, 0, 250) mm, 8 of 2000 points shown:");
    let circle: Vec<_> = contikin::circle(Vector3::new(0.0, 0.0, 250.0), 140.0, Vector3::z(), 2000)
        .expect("valid circle")
        .collect();
    let solution = robot.solve_trajectory(circle.iter().copied(), None, Solver::default());
    for k in (0..2000).step_by(250) {
        row(
            &robot,
            &format!("point {k}"),
            &circle[k],
            &solution.points[k],
        );
    }
    println!(
        "  {} of {} points converged, largest joint step {:.4} rad",
        solution.points.iter().filter(|r| r.converged()).count(),
        circle.len(),
        solution.max_joint_step_rad(&robot)
    );

    println!("\nTargets outside the workspace are reported, not faked:");
    for t in [
        Vector3::new(60.0, -40.0, 240.0),
        Vector3::new(0.0, 0.0, 400.0),
    ] {
        row(&robot, "robust", &t, &robot.solve(&t, None, &robust));
    }
}
