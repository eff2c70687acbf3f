//! The `servo-link` command against its own simulator on a pseudo-terminal.
#![cfg(all(unix, feature = "cli"))]

mod common;

use common::{Sim, servo_link};

#[test]
fn simulate_send_query_play() {
    for protocol in ["maestro", "ssc32"] {
        let sim = Sim::new(protocol);
        let run = |args: &[&str]| sim.run(args);

        let sent = run(&["send", "--angles", "0,45,90,135,180,90"]);
        assert!(
            sent.status.success(),
            "{}",
            String::from_utf8_lossy(&sent.stderr)
        );
        let q = run(&["query", "--json"]);
        assert!(q.status.success(), "{}", String::from_utf8_lossy(&q.stderr));
        let text = String::from_utf8(q.stdout).unwrap();
        assert!(
            text.contains("\"pulses_us\": [1000, 1250, 1500, 1750, 2000, 1500]"),
            "{text}"
        );

        let csv =
            std::env::temp_dir().join(format!("servo-link-{protocol}-{}.csv", std::process::id()));
        std::fs::write(&csv, "t_s,servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg\n0,90,90,90,90,90,90\n0.05,80,80,80,80,80,100\n").unwrap();
        let played = run(&[
            "play",
            "--csv",
            csv.to_str().unwrap(),
            "--dt",
            "0.05",
            "--wait",
        ]);
        assert!(
            played.status.success(),
            "{}",
            String::from_utf8_lossy(&played.stderr)
        );
        let q = String::from_utf8(run(&["query", "--json"]).stdout).unwrap();
        let expected = if protocol == "maestro" {
            "[1444.5, 1444.5, 1444.5, 1444.5, 1444.5, 1555.5]"
        } else {
            "[1440, 1440, 1440, 1440, 1440, 1550]"
        };
        assert!(q.contains(expected), "{q}");

        let bad = run(&["send", "--angles", "90,500,90,90,90,90"]);
        assert_eq!(bad.status.code(), Some(1));
        let err = String::from_utf8(bad.stderr).unwrap();
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("channel 1: 500 deg is outside the calibrated range"),
            "{err}"
        );
        drop(sim);
        let _ = std::fs::remove_file(csv);
    }
}

#[test]
fn bad_arguments_exit_2() {
    let out = servo_link()
        .args(["send", "--protocol", "maestro"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let out = servo_link()
        .args([
            "play",
            "--port",
            "/dev/null",
            "--protocol",
            "ssc32",
            "--csv",
            "/nonexistent.csv",
            "--dt",
            "0.1",
        ])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("cannot read /nonexistent.csv"));
}
