//! End to end without hardware: angles → bytes → simulated board → queried positions, and
//! every injected fault gives its error, after which the driver recovers.

use servo_link::maestro::{Framing, Model};
use servo_link::sim::{Fault, MaestroSim, SimLink, SimulatedBoard, Ssc32Sim};
use servo_link::{Board, ChannelCalibration, ChannelMap, Error, Protocol, SettingKind};

const ANGLES: [f64; 6] = [83.33, 81.36, 105.31, 31.54, 84.78, 153.69]; // the paper's servo angles

fn maestro(model: Model, framing: Framing, crc: bool) -> Board<SimLink<MaestroSim>> {
    let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
    Board::new(
        SimLink::new(MaestroSim::new(12, crc)),
        Protocol::Maestro {
            model,
            framing,
            crc,
        },
        map,
    )
    .unwrap()
}

/// A Mini Maestro 12 in the Compact protocol on `link`, six MG996R channels.
fn compact_mini12(link: SimLink<MaestroSim>) -> Board<SimLink<MaestroSim>> {
    let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
    let protocol = Protocol::Maestro {
        model: Model::Mini12,
        framing: Framing::Compact,
        crc: false,
    };
    Board::new(link, protocol, map).unwrap()
}

#[test]
fn maestro_positions_equal_the_commanded_pulses() {
    for (model, framing, crc) in [
        (Model::Mini12, Framing::Compact, false),
        (Model::Micro6, Framing::Compact, true),
        (Model::Mini24, Framing::Pololu { device: 12 }, true),
    ] {
        let mut board = maestro(model, framing, crc);
        board.set_angles(&ANGLES).unwrap();
        let expected: Vec<f64> = ANGLES
            .iter()
            .map(|a| ((1000.0 + a / 180.0 * 1000.0) * 4.0).round() / 4.0)
            .collect();
        assert_eq!(
            board.pulses_us().unwrap(),
            expected,
            "{model:?} {framing:?} crc {crc}"
        );
        for (a, b) in board.angles_deg().unwrap().iter().zip(ANGLES) {
            assert!((a - b).abs() < 0.05);
        }
        assert!(board.errors().unwrap().is_empty());
        assert!(!board.moving().unwrap());
    }
}

#[test]
fn out_of_range_angles_send_nothing() {
    let mut board = maestro(Model::Mini12, Framing::Compact, false);
    let err = board
        .set_angles(&[90.0, 90.0, 90.0, 190.0, 90.0, 90.0])
        .unwrap_err();
    assert!(matches!(err, Error::AngleOutOfRange { channel: 3, .. }));
    assert!(board.into_link().written.is_empty());
}

#[test]
fn faults_give_typed_errors_and_the_next_command_recovers() {
    let mut board = maestro(Model::Mini12, Framing::Compact, false);
    board.retries = 0;
    board.set_angles(&[90.0; 6]).unwrap();
    let mut link = board.into_link();
    for (fault, expected) in [
        (
            Fault::Silence,
            Error::Timeout {
                expected: 2,
                got: 0,
            },
        ),
        (
            Fault::HalfReply,
            Error::ShortReply {
                expected: 2,
                got: 1,
            },
        ),
        (
            Fault::DropLastByte,
            Error::ShortReply {
                expected: 2,
                got: 1,
            },
        ),
    ] {
        link.faults.push_back(fault);
        let mut b = compact_mini12(link);
        b.retries = 0;
        assert_eq!(b.pulses_us().unwrap_err(), expected, "{fault:?}");
        // Resynchronised: the next query is answered correctly.
        assert_eq!(b.pulses_us().unwrap(), vec![1500.0; 6]);
        link = b.into_link();
    }
    // Garbage in front of a reply: more bytes arrive than the reply has, so the reply is
    // refused as garbage instead of decoded wrong; the next query is in step again.
    link.faults.push_back(Fault::Garbage(0x55));
    let mut b = compact_mini12(link);
    b.retries = 0;
    assert_eq!(b.pulses_us().unwrap_err(), Error::Garbage { byte: 0x55 });
    assert_eq!(b.pulses_us().unwrap(), vec![1500.0; 6]);
    // With retries (the default), the same fault is absorbed.
    b.retries = 2;
    let mut link = b.into_link();
    link.faults.push_back(Fault::Garbage(0x55));
    let mut b = compact_mini12(link);
    assert_eq!(b.pulses_us().unwrap(), vec![1500.0; 6]);
    // A vanished port.
    let mut link = b.into_link();
    link.faults.push_back(Fault::Closed);
    let mut b = compact_mini12(link);
    assert!(b.pulses_us().is_err());
    assert!(matches!(b.set_angles(&[90.0; 6]), Err(Error::Io { .. })));
}

#[test]
fn retries_cover_a_lost_reply() {
    let mut board = maestro(Model::Mini12, Framing::Compact, false);
    let mut link = board.into_link();
    link.faults.push_back(Fault::Silence);
    board = compact_mini12(link);
    assert_eq!(board.pulses_us().unwrap(), vec![1500.0; 6]);
}

#[test]
fn crc_mismatch_sets_the_board_crc_flag_and_is_not_executed() {
    use servo_link::crc7;
    use servo_link::sim::SimulatedBoard;
    let mut sim = MaestroSim::new(12, true);
    sim.feed(&[0x84, 0x00, 0x70, 0x2E, 0x00]); // wrong CRC (0x2B is right)
    assert_eq!(sim.targets[0], 6000);
    sim.feed(&[0x84, 0x00, 0x00, 0x3E, crc7(&[0x84, 0x00, 0x00, 0x3E])]);
    assert_eq!(sim.targets[0], 7936);
    let reply = sim.feed(&[0xA1, crc7(&[0xA1])]);
    let flags = servo_link::maestro::decode_errors(&reply).unwrap();
    assert_eq!(flags.names().collect::<Vec<_>>(), ["serial CRC error"]);
    // Reading cleared them.
    assert_eq!(sim.feed(&[0xA1, crc7(&[0xA1])]), [0, 0]);
}

#[test]
fn maestro_speed_ramps_positions() {
    use servo_link::sim::SimulatedBoard;
    let mut sim = MaestroSim::new(12, false);
    sim.feed(&[0x87, 0x00, 40, 0]); // speed 40 quarter-µs per 10 ms on channel 0
    sim.feed(&[0x84, 0x00, 0x00, 0x3E]); // target 7936 quarter-µs = 1984 µs
    assert_eq!(sim.feed(&[0x93]), [1]);
    sim.tick(100);
    assert_eq!(sim.feed(&[0x90, 0x00]), (6000u16 + 400).to_le_bytes());
    sim.tick(10_000);
    assert_eq!(sim.feed(&[0x93]), [0]);
}

#[test]
fn maestro_acceleration_ramps_the_speed() {
    use servo_link::sim::SimulatedBoard;
    let mut sim = MaestroSim::new(12, false);
    sim.feed(&[0x89, 0x01, 8, 0]); // acceleration 8 on channel 1, speed unlimited
    sim.feed(&[0x84, 0x01, 0x00, 0x3E]); // target 7936 quarter-µs
    assert_eq!(sim.positions[1], 6000, "a limited channel does not jump");
    sim.tick(80); // speed 8 quarter-µs per 10 ms after 80 ms: 64 moved in that tick
    assert_eq!(sim.positions[1], 6064);
    sim.tick(80); // speed 16: 128 more
    assert_eq!(sim.positions[1], 6192);
    sim.feed(&[0x87, 0x01, 20, 0]); // speed limit 20
    sim.tick(80); // speed min(24, 20) = 20: 160 more
    assert_eq!(sim.positions[1], 6352);
    sim.tick(100_000);
    assert_eq!(sim.positions[1], 7936);
    assert_eq!(sim.feed(&[0x93]), [0]);
}

#[test]
fn ssc32_end_to_end() {
    let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
    let mut board = Board::new(
        SimLink::new(Ssc32Sim::default()),
        Protocol::Ssc32 {
            move_time_ms: Some(1000),
        },
        map,
    )
    .unwrap();
    board.set_angles(&ANGLES).unwrap();
    assert!(board.moving().unwrap());
    let mut link = board.into_link();
    assert!(
        link.written
            .starts_with(b"#0P1463#1P1452#2P1585#3P1175#4P1471#5P1854T1000\r")
    );
    use servo_link::sim::SimulatedBoard;
    link.board.tick(1000);
    let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
    let mut board = Board::new(
        link,
        Protocol::Ssc32 {
            move_time_ms: Some(1000),
        },
        map,
    )
    .unwrap();
    assert!(!board.moving().unwrap());
    // QP reports pulse / 10, so positions come back to 10 µs.
    let pulses = board.pulses_us().unwrap();
    assert_eq!(pulses, vec![1460.0, 1450.0, 1580.0, 1170.0, 1470.0, 1850.0]);
    board.go_home().unwrap();
}

/// Speed and acceleration limits go out as the manual's Set Speed (0x87, channel, low 7 bits,
/// high 7 bits; 0.25 µs per 10 ms) and Set Acceleration (0x89; per 80 ms) bytes, through each
/// channel's calibration: the MG996R's 60° in 0.17 s on 1000–2000 µs over 0–180° is
/// 1961 µs/s = 78 units, and 3530 °/s² is 63 units; then one Get Errors confirms them. The
/// simulated board then ramps at that speed. A wrong count, or the SSC-32 (no such setting),
/// is refused before any byte is written.
#[test]
fn speed_limits_are_the_manuals_bytes_and_nothing_leaves_when_refused() {
    let mut board = compact_mini12(SimLink::new(MaestroSim::new(12, false)));
    let speed = 60.0 / 0.17;
    board.set_speed_limits(&[speed; 6]).unwrap();
    board.set_acceleration_limits(&[3530.0; 6]).unwrap();
    let mut expected = Vec::new();
    for c in 0..6u8 {
        expected.extend([0x87, c, 78, 0]);
    }
    expected.push(0xA1);
    for c in 0..6u8 {
        expected.extend([0x89, c, 63, 0]);
    }
    expected.push(0xA1);
    let mut link = board.into_link();
    assert_eq!(link.written, expected);
    // The ramp: 1500 -> 2000 us is 2000 quarter-us; 100 ms at 78 units per 10 ms (after the
    // acceleration has reached it) moves less than the whole way.
    link.written.clear();
    let mut board = compact_mini12(link);
    board.set_angles(&[180.0; 6]).unwrap();
    board.link_mut().board.tick(100);
    let moved = board.link_mut().board.positions[0] - 6000;
    assert!(
        moved > 0 && moved < 2000 && moved <= 780,
        "{moved} quarter-us in 100 ms"
    );
    let before = board.link_mut().written.len();
    let wrong_count = board.set_speed_limits(&[speed; 5]).unwrap_err();
    assert!(
        matches!(&wrong_count, Error::Setting { kind: SettingKind::Limits, message }
            if message.contains("expected 6 limits")),
        "{wrong_count}"
    );
    assert_eq!(
        board.link_mut().written.len(),
        before,
        "bytes sent for a refused setting"
    );
    let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
    let mut ssc = Board::new(
        SimLink::new(Ssc32Sim::default()),
        Protocol::Ssc32 { move_time_ms: None },
        map,
    )
    .unwrap();
    let not_maestro = ssc.set_speed_limits(&[speed; 6]).unwrap_err();
    assert!(
        matches!(&not_maestro, Error::Setting { kind: SettingKind::Limits, message }
            if message.contains("Maestro settings")),
        "{not_maestro}"
    );
    assert!(ssc.into_link().written.is_empty());
}

/// Names that name nothing are refused with their kind, so a caller can say which argument
/// was wrong without reading the message.
#[test]
fn unknown_protocol_and_model_names_are_refused_by_kind() {
    for (protocol, model, kind, text) in [
        (
            "maestro",
            "mini99",
            SettingKind::Model,
            "unknown Maestro model 'mini99'",
        ),
        (
            "ssc33",
            "mini12",
            SettingKind::Protocol,
            "unknown protocol 'ssc33'",
        ),
    ] {
        let e = Protocol::from_names(protocol, model, false, None).unwrap_err();
        assert!(
            matches!(&e, Error::Setting { kind: k, message } if *k == kind && message.starts_with(text)),
            "{e}"
        );
    }
    assert!(Protocol::from_names("maestro", "mini18", true, Some(12)).is_ok());
}
