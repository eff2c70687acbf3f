//! Encoders and decoders against the golden bytes of the manuals.

use servo_link::maestro::{self, Command, ErrorFlags, Framing, Model};
use servo_link::{Error, crc7, ssc32};

#[test]
fn maestro_compact_commands() {
    let enc = |c: &Command| maestro::encode(c, Framing::Compact, false).unwrap();
    assert_eq!(
        enc(&Command::SetTarget {
            channel: 2,
            target_qus: 6000
        }),
        [0x84, 0x02, 0x70, 0x2E]
    );
    assert_eq!(
        enc(&Command::SetMultipleTargets {
            first: 3,
            targets_qus: vec![0, 6000]
        }),
        [0x9F, 0x02, 0x03, 0x00, 0x00, 0x70, 0x2E]
    );
    assert_eq!(
        enc(&Command::SetSpeed {
            channel: 5,
            speed: 140
        }),
        [0x87, 0x05, 0x0C, 0x01]
    );
    assert_eq!(
        enc(&Command::SetAcceleration {
            channel: 1,
            acceleration: 4
        }),
        [0x89, 0x01, 0x04, 0x00]
    );
    assert_eq!(enc(&Command::GetPosition { channel: 7 }), [0x90, 0x07]);
    assert_eq!(enc(&Command::GetMovingState), [0x93]);
    assert_eq!(enc(&Command::GetErrors), [0xA1]);
    assert_eq!(enc(&Command::GoHome), [0xA2]);
}

#[test]
fn maestro_pololu_protocol_and_crc() {
    let set = Command::SetTarget {
        channel: 0,
        target_qus: 6000,
    };
    assert_eq!(
        maestro::encode(&set, Framing::Pololu { device: 12 }, false).unwrap(),
        [0xAA, 0x0C, 0x04, 0x00, 0x70, 0x2E]
    );
    assert_eq!(
        maestro::encode(&set, Framing::Compact, true).unwrap(),
        [0x84, 0x00, 0x70, 0x2E, 0x2B]
    );
    assert_eq!(
        maestro::encode(&set, Framing::Pololu { device: 12 }, true).unwrap(),
        [0xAA, 0x0C, 0x04, 0x00, 0x70, 0x2E, 0x22]
    );
    assert_eq!(crc7(&[]), 0);
}

#[test]
fn maestro_limits_are_refused() {
    assert!(matches!(
        maestro::encode(
            &Command::SetTarget {
                channel: 200,
                target_qus: 0
            },
            Framing::Compact,
            false
        ),
        Err(Error::BadChannel { .. })
    ));
    assert!(matches!(
        maestro::encode(
            &Command::SetTarget {
                channel: 0,
                target_qus: 0x4000
            },
            Framing::Compact,
            false
        ),
        Err(Error::PulseOutOfRange { .. })
    ));
    assert!(matches!(
        maestro::quarter_us(1, 5000.0),
        Err(Error::PulseOutOfRange { channel: 1, .. })
    ));
    assert_eq!(maestro::quarter_us(1, 1500.0).unwrap(), 6000);
}

/// Each refusal names what is wrong: the channel of a speed or acceleration (not channel 0),
/// and the count of a Set Multiple Targets (300 targets were "channel 255").
#[test]
fn maestro_errors_name_the_right_thing() {
    let enc = |c: &Command| maestro::encode(c, Framing::Compact, false).unwrap_err();
    assert_eq!(
        enc(&Command::SetSpeed {
            channel: 5,
            speed: 0x4000
        })
        .to_string(),
        "channel 5: speed 16384 is outside [0, 16383]"
    );
    assert!(matches!(
        enc(&Command::SetAcceleration {
            channel: 9,
            acceleration: 0x4000
        }),
        Error::LimitOutOfRange {
            channel: 9,
            what: "acceleration",
            ..
        }
    ));
    let many = Command::SetMultipleTargets {
        first: 0,
        targets_qus: vec![6000; 300],
    };
    assert_eq!(
        enc(&many).to_string(),
        "Set Multiple Targets from channel 0: 300 targets given, allowed 1..=128"
    );
    // (first channel, targets given, most allowed from there)
    for (first, count, max) in [(120, 0, 8), (120, 9, 8), (127, 2, 1)] {
        let targets_qus = vec![6000; count];
        let command = Command::SetMultipleTargets { first, targets_qus };
        assert_eq!(enc(&command), Error::TargetCount { first, count, max });
    }
    let exactly = Command::SetMultipleTargets {
        first: 120,
        targets_qus: vec![6000; 8],
    };
    assert_eq!(
        maestro::encode(&exactly, Framing::Compact, false).unwrap()[1],
        8
    );
}

#[test]
fn maestro_replies() {
    assert_eq!(maestro::decode_position(&[0x70, 0x17]).unwrap(), 0x1770);
    assert_eq!(
        maestro::decode_position(&[0x70]),
        Err(Error::ShortReply {
            expected: 2,
            got: 1
        })
    );
    assert!(maestro::decode_moving(&[1]).unwrap());
    assert_eq!(
        maestro::decode_moving(&[7]),
        Err(Error::Garbage { byte: 7 })
    );
    let flags = maestro::decode_errors(&[0b0001_1000, 0]).unwrap();
    assert_eq!(
        flags.names().collect::<Vec<_>>(),
        ["serial CRC error", "serial protocol error"]
    );
    assert!(ErrorFlags(0).is_empty());
}

#[test]
fn set_multiple_targets_only_where_the_model_has_it() {
    let t = [6000, 6400, 5600];
    assert_eq!(maestro::set_targets(Model::Mini12, 0, &t).unwrap().len(), 1);
    let micro = maestro::set_targets(Model::Micro6, 0, &t).unwrap();
    assert_eq!(
        micro,
        vec![
            Command::SetTarget {
                channel: 0,
                target_qus: 6000
            },
            Command::SetTarget {
                channel: 1,
                target_qus: 6400
            },
            Command::SetTarget {
                channel: 2,
                target_qus: 5600
            },
        ]
    );
    assert!(matches!(
        maestro::set_targets(Model::Micro6, 4, &t),
        Err(Error::BadChannel { channel: 6, max: 5 })
    ));
}

#[test]
fn ssc32_group_moves_and_queries() {
    let m = |channel, pulse_us| ssc32::Move {
        channel,
        pulse_us,
        speed_us_per_s: None,
    };
    assert_eq!(
        ssc32::group_move(&[m(0, 1500), m(1, 1600)], Some(1000)).unwrap(),
        b"#0P1500#1P1600T1000\r"
    );
    let fast = ssc32::Move {
        channel: 5,
        pulse_us: 1200,
        speed_us_per_s: Some(750),
    };
    assert_eq!(ssc32::group_move(&[fast], None).unwrap(), b"#5P1200S750\r");
    assert!(matches!(
        ssc32::group_move(&[m(0, 2600)], None),
        Err(Error::PulseOutOfRange { .. })
    ));
    assert!(matches!(
        ssc32::group_move(&[m(32, 1500)], None),
        Err(Error::BadChannel { .. })
    ));
    assert_eq!(ssc32::query_pulses(&[0, 12]).unwrap(), b"QP0QP12\r");
    assert_eq!(ssc32::decode_pulses(&[150, 200], 2).unwrap(), [1500, 2000]);
    assert!(!ssc32::decode_moving(b".").unwrap() && ssc32::decode_moving(b"+").unwrap());
    assert_eq!(
        ssc32::decode_moving(b"x"),
        Err(Error::Garbage { byte: b'x' })
    );
}
