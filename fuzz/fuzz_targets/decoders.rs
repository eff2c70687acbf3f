#![no_main]
use libfuzzer_sys::fuzz_target;
use servo_link::{maestro, ssc32};

fuzz_target!(|data: &[u8]| {
    let _ = maestro::decode_position(data);
    let _ = maestro::decode_moving(data);
    let _ = maestro::decode_errors(data);
    let _ = ssc32::decode_moving(data);
    let n = data.first().map_or(0, |b| usize::from(*b));
    let _ = ssc32::decode_pulses(data, n);
});
