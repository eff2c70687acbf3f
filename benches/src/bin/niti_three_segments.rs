//! Displacement-controlled statics of a new user's robot, cold, under gravity
//! ([`contikin_benches::niti_three_segments`]: three NiTi segments, four tendons each, a
//! 50 g tool), on 24 in-range commands: each solve's time, status and iterations, then the
//! median and the slowest. The figures in benches/RESULTS.md; the criterion benchmark of the
//! same solves is `statics/cold_niti_three_segments_24_commands`.
//!
//! `cargo run --release -p contikin-benches --bin niti_three_segments`

use contikin::StaticsOptions;

fn main() -> Result<(), contikin::Error> {
    let (rod, loads, commands) = contikin_benches::niti_three_segments();
    let mut times_ms = Vec::new();
    for (k, d) in commands.iter().enumerate() {
        let start = std::time::Instant::now();
        let r = rod.solve_displacements(d, &loads, None, &StaticsOptions::default())?;
        let ms = start.elapsed().as_secs_f64() * 1e3;
        times_ms.push(ms);
        println!(
            "{k:2}: {ms:8.2} ms  {:<14} {:4} iterations  tip z {:6.1} mm",
            r.status.as_str(),
            r.iterations,
            r.tip_mm.z
        );
    }
    times_ms.sort_by(f64::total_cmp);
    let middle = times_ms.len() / 2;
    println!(
        "median {:.1} ms, slowest {:.1} ms",
        (times_ms[middle - 1] + times_ms[middle]) / 2.0,
        times_ms[times_ms.len() - 1]
    );
    Ok(())
}
