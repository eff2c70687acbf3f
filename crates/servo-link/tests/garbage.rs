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
