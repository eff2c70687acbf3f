//! Rule 5: the byte stream is parsed as a stream, and replies are checked. Rule 1 at the
//! library level: a stream is checked whole before the first byte, rounding never leaves the
//! calibrated range.

use proptest::prelude::*;
use servo_link::maestro::{self, Command, Framing, Model};
use servo_link::sim::{Fault, MaestroSim, SimLink, SimulatedBoard};
use servo_link::{Board, ChannelCalibration, ChannelMap, Error, Protocol, Timing, crc7};

/// A command's bytes, whether it carries a CRC, and the targets it leaves (channel, quarter-µs).
type Golden = (Vec<u8>, bool, Vec<(usize, u16)>);

/// Every golden command of the protocol manuals with the target state it leaves.
fn golden() -> Vec<Golden> {
    vec![
        (vec![0x84, 0x02, 0x70, 0x2E], false, vec![(2, 6000)]),
        (
            vec![0x9F, 0x02, 0x03, 0x00, 0x00, 0x70, 0x2E],
            false,
            vec![(3, 0), (4, 6000)],
        ),
        (
            vec![0xAA, 0x0C, 0x04, 0x00, 0x70, 0x2E],
            false,
            vec![(0, 6000)],
        ),
        (
            vec![0x84, 0x00, 0x00, 0x3E, crc7(&[0x84, 0x00, 0x00, 0x3E])],
            true,
            vec![(0, 7936)],
        ),
        (
            {
                let mut v = vec![0xAA, 0x0C, 0x1F, 0x02, 0x05, 0x00, 0x3E, 0x10, 0x2F];
                v.push(crc7(&v));
                v
            },
            true,
            vec![(5, 7936), (6, 6032)],
        ),
    ]
}

#[test]
fn rule5_every_golden_command_split_at_every_byte_is_executed_once() {
    for (bytes, crc, expect) in golden() {
        for cut in 0..=bytes.len() {
            let mut sim = MaestroSim::new(12, crc);
            sim.targets = [1; 24];
            sim.feed(&bytes[..cut]);
            sim.feed(&bytes[cut..]);
            for &(ch, v) in &expect {
                assert_eq!(sim.targets[ch], v, "{bytes:02X?} split at {cut}");
            }
            assert_eq!(sim.errors, 0, "{bytes:02X?} split at {cut}: no error flag");
        }
        // One byte at a time.
        let mut sim = MaestroSim::new(12, crc);
        for b in &bytes {
            sim.feed(&[*b]);
        }
        for &(ch, v) in &expect {
            assert_eq!(sim.targets[ch], v);
        }
    }
}

#[test]
fn rule5_a_truncated_command_does_not_swallow_the_next_one() {
    let mut sim = MaestroSim::new(12, false);
    // Set Multiple Targets announcing 127 targets, then cut off by a real command.
    sim.feed(&[0x9F, 0x7F, 0x00, 0x10]);
    sim.feed(&[0x84, 0x01, 0x70, 0x2E]);
    assert_eq!(sim.targets[1], 6000);
    assert_eq!(sim.targets[0], 6000, "the partial command did nothing");
    assert_ne!(
        sim.errors & (1 << 4),
        0,
        "and was flagged as a protocol error"
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    /// Whatever noise came before, a complete command is executed (the parser resynchronises
    /// on the next command byte as the firmware does), in any chunking.
    #[test]
    fn rule5_after_any_noise_the_next_command_is_executed(
        noise in proptest::collection::vec(any::<u8>(), 0..40),
        cut in 0usize..4,
        target in 3968u16..8000,
    ) {
        let mut sim = MaestroSim::new(12, false);
        sim.feed(&noise);
        let cmd = maestro::encode(&Command::SetTarget { channel: 9, target_qus: target }, Framing::Compact, false).unwrap();
        sim.feed(&cmd[..cut]);
        sim.feed(&cmd[cut..]);
        prop_assert_eq!(sim.targets[9], target);
    }

    /// Rounding to the protocol's resolution never leaves [min_us, max_us], also for limits
    /// that are not whole microseconds.
    #[test]
    fn rule1_quantized_pulses_stay_inside_non_integer_limits(
        min_us in 600.0..1400.0f64,
        span in 1.0..1000.0f64,
        angle in 0.0..=180.0f64,
        reversed in any::<bool>(),
        ssc32 in any::<bool>(),
    ) {
        let c = ChannelCalibration { min_us, max_us: min_us + span, reversed, ..ChannelCalibration::MG996R };
        let step = if ssc32 { 1.0 } else { 0.25 };
        match c.pulse_us_quantized(0, angle, step) {
            Ok(us) => {
                prop_assert!(us >= c.min_us && us <= c.max_us, "{} not in [{}, {}]", us, c.min_us, c.max_us);
                prop_assert!(((us / step) - (us / step).round()).abs() < 1e-9);
                prop_assert!((us - c.pulse_us(0, angle).unwrap()).abs() <= step);
            }
            Err(e) => prop_assert!(matches!(e, Error::InvalidCalibration { .. }), "{e:?}"),
        }
    }
}

#[test]
fn rule1_rounding_at_a_fractional_limit_stays_inside() {
    let c = ChannelCalibration {
        min_us: 1000.4,
        ..ChannelCalibration::MG996R
    };
    assert_eq!(c.pulse_us_quantized(0, 0.0, 1.0).unwrap(), 1001.0);
    assert_eq!(c.pulse_us_quantized(0, 0.0, 0.25).unwrap(), 1000.5);
    // Through the SSC-32 encoder: the bytes say 1001, never 1000.
    let map = ChannelMap::identity(1, c).unwrap();
    let board = Board::new(
        SimLink::new(servo_link::sim::Ssc32Sim::default()),
        Protocol::Ssc32 { move_time_ms: None },
        map,
    )
    .unwrap();
    assert_eq!(board.encode_angles(&[0.0]).unwrap(), b"#0P1001\r");
}

fn mini12() -> Board<SimLink<MaestroSim>> {
    mini12_on(SimLink::new(MaestroSim::new(12, false)))
}

/// A Mini Maestro 12 (Compact protocol, six MG996R channels) on an existing link.
fn mini12_on(link: SimLink<MaestroSim>) -> Board<SimLink<MaestroSim>> {
    Board::new(
        link,
        Protocol::Maestro {
            model: Model::Mini12,
            framing: Framing::Compact,
            crc: false,
        },
        ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap(),
    )
    .unwrap()
}

#[test]
fn rule1_play_checks_every_row_before_the_first_byte() {
    let mut board = mini12();
    let rows = vec![
        vec![80.0; 6],
        vec![70.0; 6],
        vec![70.0, 70.0, 190.0, 70.0, 70.0, 70.0],
    ];
    let err = board
        .play(&rows, &Timing::Every(0.001), false, &mut || false)
        .unwrap_err();
    assert_eq!(
        err.to_string(),
        "row 2: channel 2: 190 deg is outside the calibrated range [0, 180] deg"
    );
    let short = vec![vec![80.0; 6], vec![80.0; 5]];
    assert!(matches!(
        board.play(&short, &Timing::Every(0.001), false, &mut || false),
        Err(Error::InRow { row: 1, .. })
    ));
    assert!(board.into_link().written.is_empty(), "nothing was sent");
}

#[test]
fn rule3_absurd_schedules_are_errors_not_panics() {
    let mut board = mini12();
    let rows = vec![vec![90.0; 6]; 2];
    for timing in [
        Timing::Every(1e20),
        Timing::Every(1e300),
        Timing::Every(-1.0),
        Timing::Every(f64::NAN),
        Timing::At(vec![0.0, f64::INFINITY]),
        Timing::At(vec![0.0]),
        Timing::At(vec![-1.0, 0.0]),
    ] {
        let err = board
            .play(&rows, &timing, false, &mut || false)
            .unwrap_err();
        assert!(matches!(err, Error::Timing(_)), "{timing:?}: {err:?}");
    }
    assert!(board.into_link().written.is_empty());
}

#[test]
fn rule5_stray_and_late_bytes_never_decode_to_a_position() {
    // A stray byte in front of a reply: the two bytes read would be 7189.25 µs.
    assert!(matches!(
        maestro::decode_position(&[0x55, 0x70]),
        Err(Error::Garbage { .. })
    ));
    let mut board = mini12();
    board.retries = 0;
    board.set_angles(&[90.0; 6]).unwrap();
    let mut link = board.into_link();
    link.faults.push_back(Fault::Garbage(0x55));
    let mut board = mini12_on(link);
    board.retries = 0;
    assert!(matches!(board.pulses_us(), Err(Error::Garbage { .. })));
    // An SSC-32 QP byte that stands for no pulse the board can make.
    assert!(matches!(
        servo_link::ssc32::decode_pulses(&[150, 251], 2),
        Err(Error::Garbage { byte: 251 })
    ));
    assert!(matches!(
        servo_link::ssc32::decode_pulses(&[150, 150, 150], 2),
        Err(Error::Garbage { .. })
    ));
}

#[test]
fn rule5_late_bytes_are_drained_and_counted() {
    let mut board = mini12();
    board.set_angles(&[90.0; 6]).unwrap();
    let mut link = board.into_link();
    // Two bytes arrive that nobody asked for (a late reply).
    std::io::Write::write_all(&mut link, &[0x90, 0x00]).unwrap();
    let mut board = mini12_on(link);
    assert_eq!(board.pulses_us().unwrap(), vec![1500.0; 6]);
    assert_eq!(board.stale_bytes(), 2);
}

#[test]
fn rule1_board_errors_after_a_command_are_reported() {
    let mut board = mini12();
    let mut link = board.into_link();
    link.board.errors = 1 << 4; // a protocol error left by a bad command
    board = mini12_on(link);
    let err = board.set_angles(&[90.0; 6]).unwrap_err();
    assert!(
        matches!(err, Error::BoardErrors { flags: 0x10, .. }),
        "{err:?}"
    );
    assert!(err.to_string().contains("serial protocol error"), "{err}");
}
