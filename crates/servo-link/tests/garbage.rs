//! Every reply decoder and both simulators on arbitrary bytes: no input may panic or hang
//! them (the stable-toolchain twin of the cargo-fuzz targets in `fuzz/`).

use proptest::prelude::*;
use servo_link::sim::{MaestroSim, SimulatedBoard, Ssc32Sim};
use servo_link::{maestro, ssc32};

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn decoders_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..64), n in 0usize..40) {
        let _ = maestro::decode_position(&bytes);
        let _ = maestro::decode_moving(&bytes);
        let _ = maestro::decode_errors(&bytes);
        let _ = ssc32::decode_moving(&bytes);
        let _ = ssc32::decode_pulses(&bytes, n);
    }

    #[test]
    fn simulators_never_panic(chunks in proptest::collection::vec(proptest::collection::vec(any::<u8>(), 0..32), 0..16), crc in any::<bool>(), ms in 0u32..5000) {
        let mut m = MaestroSim::new(12, crc);
        let mut s = Ssc32Sim::default();
        for c in &chunks {
            let reply = m.feed(c);
            prop_assert!(reply.len() <= 2 * c.len() + 2);
            let _ = s.feed(c);
            m.tick(ms);
            s.tick(ms);
        }
    }

    #[test]
    fn ascii_noise_to_the_ssc32(text in "[#PQST0-9\\r]{0,80}") {
        let mut s = Ssc32Sim::default();
        let _ = s.feed(text.as_bytes());
        prop_assert!(s.targets.iter().all(|t| (500..=2500).contains(t)));
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// The file parsers on arbitrary bytes and on near-valid tables (the stable twin of the
    /// `files` fuzz target): no panic, and whatever parses is whole and finite.
    #[test]
    fn file_parsers_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..200), channels in 1usize..8) {
        if let Ok(t) = servo_link::TrajectoryTable::parse(&bytes, channels) {
            prop_assert!(t.angles_deg.iter().all(|r| r.len() == channels && r.iter().all(|v| v.is_finite())));
        }
        let _ = servo_link::CalibrationFile::from_toml(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn near_valid_tables_never_panic(text in "(t_s|servo[0-9]_deg|status|x_mm|q0_rad)(,(t_s|servo[0-9]_deg|status|x_mm|q0_rad)){0,7}\n([0-9.eE+-]{0,6}(,[0-9.eE+a-z-]{0,6}){0,8}\n){0,4}") {
        if let Ok(t) = servo_link::TrajectoryTable::parse(text.as_bytes(), 3) {
            prop_assert!(t.angles_deg.iter().all(|r| r.len() == 3 && r.iter().all(|v| v.is_finite())));
        }
    }
}
