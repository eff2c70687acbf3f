//! The `servo-link` binary and a simulator process for the command-line tests.
#![allow(dead_code)] // each test file uses part of it

use contikin::nalgebra::Vector3;
use contikin::{Config, Robot};
use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Output, Stdio};

/// The `servo-link` binary of this build.
pub fn servo_link() -> Command {
    Command::new(env!("CARGO_BIN_EXE_servo-link"))
}

/// A `servo-link simulate` process, killed on drop.
pub struct Sim {
    child: Child,
    pub port: String,
    protocol: &'static str,
}

impl Sim {
    pub fn new(protocol: &'static str) -> Self {
        let mut child = servo_link()
            .args(["simulate", "--protocol", protocol])
            .stdout(Stdio::piped())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let mut first = String::new();
        BufReader::new(child.stdout.take().unwrap())
            .read_line(&mut first)
            .unwrap();
        Self {
            child,
            port: first.trim().to_string(),
            protocol,
        }
    }

    /// Runs a subcommand against this board, speaking `protocol`.
    pub fn run_as(&self, protocol: &str, args: &[&str]) -> Output {
        servo_link()
            .args(args)
            .args(["--port", &self.port, "--protocol", protocol])
            .output()
            .unwrap()
    }

    pub fn run(&self, args: &[&str]) -> Output {
        self.run_as(self.protocol, args)
    }

    /// The pulse widths (µs) the board holds, from `query --json`.
    pub fn pulses(&self) -> String {
        let out = self.run(&["query", "--json"]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let start = text.find("\"pulses_us\": [").unwrap() + 14;
        text[start..start + text[start..].find(']').unwrap()].to_string()
    }
}

impl Drop for Sim {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// The four reach targets across the paper robot's workspace (mm) of the closed-loop tests,
/// as the CC tips of four configurations.
pub fn reach_targets() -> Vec<Vector3<f64>> {
    let model = Robot::paper();
    [
        [1.0, 0.6, 2.0, 0.5],
        [2.5, 0.9, 0.3, 0.4],
        [4.0, 0.4, 5.0, 0.8],
        [5.5, 0.7, 1.5, 0.6],
    ]
    .iter()
    .map(|q| model.tip_position(&Config::<2>::from_flat(q).expect("a valid configuration")))
    .collect()
}
