//! With one real board: `SERVO_LINK_PORT=/dev/ttyACM0 SERVO_LINK_PROTOCOL=maestro cargo test -p
//! servo-link --test hardware -- --ignored`. Moves channel 0 to 1500 µs and reads it back;
//! nothing else. Always compiled (so it cannot rot), and always ignored unless asked for by
//! name: `make test` builds with every feature, so a feature gate would run it there.

use servo_link::maestro::{Framing, Model};
use servo_link::{Board, ChannelCalibration, ChannelMap, Protocol};

#[test]
#[ignore = "needs a real board on SERVO_LINK_PORT (run with -- --ignored)"]
fn one_channel_goes_to_the_middle_and_reports_it() {
    let port = std::env::var("SERVO_LINK_PORT").expect("SERVO_LINK_PORT");
    let protocol = match std::env::var("SERVO_LINK_PROTOCOL").as_deref() {
        Ok("ssc32") => Protocol::Ssc32 {
            move_time_ms: Some(500),
        },
        _ => Protocol::Maestro {
            model: Model::Micro6,
            framing: Framing::Compact,
            crc: false,
        },
    };
    let link = servo_link::link::open(&port, 115_200, 200).unwrap();
    let mut board = Board::new(
        link,
        protocol,
        ChannelMap::identity(1, ChannelCalibration::MG996R).unwrap(),
    )
    .unwrap();
    board.set_angles(&[90.0]).unwrap();
    std::thread::sleep(std::time::Duration::from_millis(800));
    let pulse = board.pulses_us().unwrap()[0];
    assert!((pulse - 1500.0).abs() <= 10.0, "{pulse}");
}
