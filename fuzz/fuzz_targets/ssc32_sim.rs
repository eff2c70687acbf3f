#![no_main]
use libfuzzer_sys::fuzz_target;
use servo_link::sim::{SimulatedBoard, Ssc32Sim};

fuzz_target!(|data: &[u8]| {
    let mut sim = Ssc32Sim::default();
    for chunk in data.chunks(11) {
        let _ = sim.feed(chunk);
        sim.tick(u32::from(chunk[0]) * 10);
    }
});
