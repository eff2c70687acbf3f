//! Calibration: degrees to pulses, and nothing outside a channel's range is ever encoded.

use proptest::prelude::*;
use servo_link::maestro::{self, Command, Framing};
use servo_link::{ChannelCalibration, ChannelMap, Error};

fn calibration() -> impl Strategy<Value = ChannelCalibration> {
    (
        600.0..1400.0f64,
        1600.0..2400.0f64,
        -30.0..30.0f64,
        100.0..200.0f64,
        any::<bool>(),
        -10.0..10.0f64,
    )
        .prop_map(
            |(min_us, max_us, min_deg, span, reversed, offset_deg)| ChannelCalibration {
                min_us,
                max_us,
                min_deg,
                max_deg: min_deg + span,
                reversed,
                offset_deg,
            },
        )
}

proptest! {
    /// Whatever the angle, either it is refused or the bytes on the wire decode to a pulse
    /// inside the channel's calibrated pulse range.
    #[test]
    fn no_encoded_command_leaves_the_calibrated_range(c in calibration(), angle in -400.0..400.0f64, ch in 0u8..24) {
        match c.pulse_us(ch, angle) {
            Err(Error::AngleOutOfRange { channel, .. }) => {
                prop_assert_eq!(channel, ch);
                let a = angle + c.offset_deg;
                prop_assert!(a < c.min_deg || a > c.max_deg);
            }
            Err(other) => prop_assert!(false, "{other:?}"),
            Ok(us) => {
                let bytes = maestro::encode(&Command::SetTarget { channel: ch, target_qus: maestro::quarter_us(ch, us).unwrap() }, Framing::Compact, false).unwrap();
                let sent = f64::from(u16::from(bytes[2]) | (u16::from(bytes[3]) << 7)) / 4.0;
                prop_assert!(sent >= c.min_us - 0.125 && sent <= c.max_us + 0.125, "{sent}");
                prop_assert!((c.angle_deg(us) - angle).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn clamped_pulses_stay_inside(c in calibration(), angle in -1e6..1e6f64) {
        let us = c.pulse_us_clamped(0, angle).unwrap();
        prop_assert!(us >= c.min_us - 1e-9 && us <= c.max_us + 1e-9);
    }
}

#[test]
fn mg996r_default_is_the_nominal_range() {
    let c = ChannelCalibration::MG996R;
    assert_eq!(
        (
            c.pulse_us(0, 0.0).unwrap(),
            c.pulse_us(0, 90.0).unwrap(),
            c.pulse_us(0, 180.0).unwrap()
        ),
        (1000.0, 1500.0, 2000.0)
    );
    let r = ChannelCalibration {
        reversed: true,
        ..c
    };
    assert_eq!(r.pulse_us(0, 0.0).unwrap(), 2000.0);
    let err = c.pulse_us(4, 190.0).unwrap_err();
    assert_eq!(
        err.to_string(),
        "channel 4: 190 deg is outside the calibrated range [0, 180] deg"
    );
    assert!(c.pulse_us(4, f64::NAN).is_err());
}

#[test]
fn channel_maps_are_all_or_nothing_and_validated() {
    let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
    assert_eq!(map.pulses(&[90.0; 6]).unwrap()[5], (5, 1500.0));
    assert!(matches!(
        map.pulses(&[90.0, 90.0, 200.0, 90.0, 90.0, 90.0]),
        Err(Error::AngleOutOfRange { channel: 2, .. })
    ));
    assert_eq!(
        map.pulses(&[90.0; 5]),
        Err(Error::WrongCount {
            expected: 6,
            got: 5
        })
    );
    let twice = ChannelMap {
        channels: vec![
            (1, ChannelCalibration::MG996R),
            (1, ChannelCalibration::MG996R),
        ],
    };
    assert!(matches!(
        twice.validate(),
        Err(Error::InvalidCalibration { channel: 1, .. })
    ));
    let bad = ChannelCalibration {
        min_us: 2100.0,
        ..ChannelCalibration::MG996R
    };
    assert!(matches!(
        bad.validate(3),
        Err(Error::InvalidCalibration { channel: 3, .. })
    ));
}
