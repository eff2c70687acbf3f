//! The `servo-link` command under the hardening rules: nothing is sent unless all of it is
//! right (rule 1), a typo in a file is an error (rule 2), no input panics (rule 3). Each
//! case runs the real binary against its own simulator on a pseudo-terminal and checks what
//! the board then holds.
#![cfg(all(unix, feature = "cli"))]

mod common;

use std::path::PathBuf;
use std::process::Output;

use common::Sim;

/// Fails with exit 1 and one line on stderr containing `needle`.
fn refused(out: &Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(err.contains(needle), "expected '{needle}' in: {err}");
    assert!(!err.contains("panicked"), "{err}");
}

fn file(name: &str, text: &[u8]) -> PathBuf {
    let path = std::env::temp_dir().join(format!("servo-link-rules-{}-{name}", std::process::id()));
    std::fs::write(&path, text).unwrap();
    path
}

fn play(sim: &Sim, csv: &std::path::Path, extra: &[&str]) -> Output {
    let mut args = vec!["play", "--csv", csv.to_str().unwrap()];
    args.extend_from_slice(extra);
    sim.run(&args)
}

const HEADER: &str = "t_s,x_mm,y_mm,z_mm,status,residual_mm,q0_rad,q1_rad,q2_rad,q3_rad,servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg";

#[test]
fn rule1_play_maps_columns_by_header_name() {
    let sim = Sim::new("maestro");
    // A UTF-8 byte-order mark and a reversed servo column order: still channel k = servo(k+1).
    let bom = file(
        "bom.csv",
        b"\xEF\xBB\xBFt_s,servo6_deg,servo5_deg,servo4_deg,servo3_deg,servo2_deg,servo1_deg\n0,60,50,40,30,20,10\n0.01,65,55,45,35,25,15\n",
    );
    let out = play(&sim, &bom, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // 15° = 1083.33 µs → 1083.25 (quarter-µs), 25° = 1138.89 → 1139, … 65° = 1361.11 → 1361
    assert_eq!(sim.pulses(), "1083.25, 1139, 1194.5, 1250, 1305.5, 1361");
    let _ = std::fs::remove_file(bom);
}

#[test]
fn rule1_wrong_columns_are_refused_and_nothing_is_sent() {
    let sim = Sim::new("maestro");
    let before = sim.pulses();
    for (name, text, needle) in [
        (
            "five.csv",
            "servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg\n1,2,3,4,5\n",
            "missing column servo6_deg",
        ),
        (
            "seven.csv",
            "servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg,servo7_deg\n1,2,3,4,5,6,7\n",
            "column 'servo7_deg': 6 channels are mapped",
        ),
        (
            "twice.csv",
            "servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg,servo2_deg\n1,2,3,4,5,6,7\n",
            "column 'servo2_deg' appears twice",
        ),
        (
            "unknown.csv",
            "servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg,z_m\n1,2,3,4,5,6,7\n",
            "unknown column 'z_m'",
        ),
        ("header_only.csv", HEADER, "no data rows"),
        ("empty.csv", "", "empty"),
        (
            "short_row.csv",
            "servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg\n1,2,3\n",
            "line 2: 3 fields, the header has 6",
        ),
        (
            "nan.csv",
            "servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg\n1,2,3,4,5,NaN\n",
            "column servo6_deg: 'NaN' is not a finite number",
        ),
    ] {
        let csv = file(name, text.as_bytes());
        refused(&play(&sim, &csv, &["--dt", "0.01"]), needle);
        let _ = std::fs::remove_file(csv);
    }
    assert_eq!(sim.pulses(), before, "nothing may reach the board");
}

#[test]
fn rule1_the_whole_file_is_checked_before_the_first_byte() {
    let sim = Sim::new("ssc32");
    let before = sim.pulses();
    // Rows 0 and 1 are fine, row 2 leaves the range: nothing at all is sent.
    let csv = file(
        "row3.csv",
        format!("{HEADER}\n0,0,0,0,converged,0,0,0,0,0,80,80,80,80,80,80\n0.01,0,0,0,converged,0,0,0,0,0,70,70,70,70,70,70\n0.02,0,0,0,converged,0,0,0,0,0,70,70,190,70,70,70\n").as_bytes(),
    );
    refused(
        &play(&sim, &csv, &[]),
        "row 2: channel 2: 190 deg is outside the calibrated range [0, 180] deg",
    );
    assert_eq!(sim.pulses(), before);
    let _ = std::fs::remove_file(csv);
}

#[test]
fn rule1_unconverged_rows_are_played_only_when_allowed() {
    let sim = Sim::new("ssc32");
    let before = sim.pulses();
    let csv = file(
        "unconverged.csv",
        format!("{HEADER}\n0,0,0,0,converged,0,0,0,0,0,80,80,80,80,80,80\n0.01,0,0,0,unreachable,3.2,0,0,0,0,70,70,70,70,70,70\n").as_bytes(),
    );
    refused(
        &play(&sim, &csv, &[]),
        "1 of 2 rows did not converge (rows 1)",
    );
    assert_eq!(sim.pulses(), before);
    let out = play(&sim, &csv, &["--allow-unconverged"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(sim.pulses(), "1380, 1380, 1380, 1380, 1380, 1380"); // 70° = 1388.9 µs, QP: tens
    let _ = std::fs::remove_file(csv);
}

#[test]
fn rule1_send_takes_exactly_one_angle_per_mapped_channel() {
    let sim = Sim::new("maestro");
    let before = sim.pulses();
    refused(
        &sim.run(&["send", "--angles", "10,20,30"]),
        "expected 6 angles (one per mapped channel), got 3",
    );
    refused(
        &sim.run(&["send", "--angles", "10,20,30,40,50,60,70"]),
        "expected 6 angles (one per mapped channel), got 7",
    );
    assert_eq!(sim.pulses(), before);
    // With three mapped channels, three angles are right.
    let out = sim.run(&["send", "--angles", "0,90,180", "--channels", "3"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn rule1_a_board_that_does_not_confirm_is_an_error() {
    // SSC-32 text to a Maestro: the Maestro flags protocol errors and never answers "Q".
    let maestro = Sim::new("maestro");
    refused(
        &maestro.run_as("ssc32", &["send", "--angles", "90,90,90,90,90,90"]),
        "no confirmation from the board",
    );
    // Maestro bytes to an SSC-32: it never answers Get Errors.
    let ssc32 = Sim::new("ssc32");
    refused(
        &ssc32.run_as("maestro", &["send", "--angles", "90,90,90,90,90,90"]),
        "no confirmation from the board",
    );
}

#[test]
fn rule1_play_times_come_from_t_s_and_dt_is_checked() {
    let sim = Sim::new("maestro");
    let csv = file(
        "times.csv",
        b"t_s,servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg\n0,90,90,90,90,90,90\n0.3,90,90,90,90,90,90\n",
    );
    let start = std::time::Instant::now();
    let out = play(&sim, &csv, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        start.elapsed().as_secs_f64() >= 0.3,
        "the t_s column sets the schedule"
    );
    for dt in ["-1", "0", "nan", "inf", "1e20"] {
        let out = play(&sim, &csv, &["--dt", dt]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "--dt {dt}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(
            err.contains("--dt must be finite and > 0")
                || err.contains("longer than the 86400 s allowed"),
            "{err}"
        );
    }
    let back = file(
        "backwards.csv",
        b"t_s,servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg\n0.5,90,90,90,90,90,90\n0.1,90,90,90,90,90,90\n",
    );
    refused(
        &play(&sim, &back, &[]),
        "t_s: row 1: 0.1 s is before the row above it (0.5 s)",
    );
    let untimed = file(
        "untimed.csv",
        b"servo1_deg,servo2_deg,servo3_deg,servo4_deg,servo5_deg,servo6_deg\n90,90,90,90,90,90\n",
    );
    refused(&play(&sim, &untimed, &[]), "has no t_s column: give --dt");
    for f in [csv, back, untimed] {
        let _ = std::fs::remove_file(f);
    }
}

#[test]
fn rule2_a_typo_in_a_calibration_file_is_an_error() {
    let sim = Sim::new("maestro");
    for (key, nearest) in [("revresed = true", "reversed"), ("min_dge = 60", "min_deg")] {
        let cal = file(
            "typo.toml",
            format!("[[channels]]\nchannel = 0\n{key}\n").as_bytes(),
        );
        refused(
            &sim.run(&[
                "send",
                "--angles",
                "90",
                "--calibration",
                cal.to_str().unwrap(),
            ]),
            &format!("did you mean `{nearest}`?"),
        );
        let _ = std::fs::remove_file(cal);
    }
    let cal = file("ok.toml", b"[[channels]]\nchannel = 0\nreversed = true\n");
    let out = sim.run(&[
        "send",
        "--angles",
        "0",
        "--calibration",
        cal.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_file(cal);
}
