#![no_main]
//! The file parsers on arbitrary bytes: trajectory CSVs (any channel count) and calibration
//! TOML. Neither may panic; a table that parses has one finite row per data line, each as
//! wide as the channel count.
use libfuzzer_sys::fuzz_target;
use servo_link::{CalibrationFile, TrajectoryTable};

fuzz_target!(|data: &[u8]| {
    let channels = data.first().map_or(1, |b| usize::from(*b % 12) + 1);
    if let Ok(t) = TrajectoryTable::parse(data, channels) {
        assert!(t.angles_deg.iter().all(|r| r.len() == channels && r.iter().all(|v| v.is_finite())));
    }
    if let Ok(text) = std::str::from_utf8(data) {
        let _ = CalibrationFile::from_toml(text);
    }
});
