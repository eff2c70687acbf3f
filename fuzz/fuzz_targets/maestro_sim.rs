#![no_main]
use libfuzzer_sys::fuzz_target;
use servo_link::sim::{MaestroSim, SimulatedBoard};

fuzz_target!(|data: &[u8]| {
    let crc = data.first().is_some_and(|b| b & 1 == 1);
    let mut sim = MaestroSim::new(12, crc);
    for chunk in data.chunks(7) {
        let _ = sim.feed(chunk);
        sim.tick(u32::from(chunk[0]));
    }
});
