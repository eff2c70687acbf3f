//! Every constructor error path of the robot description, and loading from TOML and JSON.

#![allow(clippy::needless_range_loop)]

use contikin::{Actuator, Convention, Coupling, Error, Robot, RobotDescription, Segment};

const DEG: f64 = std::f64::consts::PI / 180.0;

fn holes() -> [f64; 3] {
    [90.0 * DEG, 210.0 * DEG, 330.0 * DEG]
}

fn segment() -> Segment {
    Robot::paper().segments()[0].clone()
}

fn robot_with(s: Segment) -> Result<Robot<2>, Error> {
    Robot::new([segment(), s], Convention::Paper, Coupling::Uncoupled)
}

#[test]
fn non_positive_or_non_finite_lengths_and_radii_are_rejected() {
    for bad in [0.0, 1e-320, -1.0, f64::NAN, f64::INFINITY, 1.1e9] {
        let err = Segment::new(bad, 22.0, 1.0, &holes(), Actuator::paper()).unwrap_err();
        assert!(
            matches!(
                err,
                Error::NotPositive {
                    field: "length_mm",
                    ..
                }
            ),
            "{err:?}"
        );
        let err = Segment::new(155.0, bad, 1.0, &holes(), Actuator::paper()).unwrap_err();
        assert!(
            matches!(
                err,
                Error::NotPositive {
                    field: "tendon_radius_mm",
                    ..
                }
            ),
            "{err:?}"
        );
        let slow = Actuator {
            speed_deg_per_s: bad,
            ..Actuator::paper()
        };
        let err = Segment::new(155.0, 22.0, 1.0, &holes(), slow).unwrap_err();
        assert!(
            matches!(
                err,
                Error::NotPositive {
                    field: "speed_deg_per_s",
                    ..
                }
            ),
            "{err:?}"
        );
        let actuator = Actuator {
            pulley_radius_mm: bad,
            ..Actuator::paper()
        };
        let err = Segment::new(155.0, 22.0, 1.0, &holes(), actuator).unwrap_err();
        assert!(
            matches!(
                err,
                Error::NotPositive {
                    field: "pulley_radius_mm",
                    ..
                }
            ),
            "{err:?}"
        );
    }
    // The error names the segment it is in.
    let mut s = segment();
    s.length_mm = -3.0;
    let err = robot_with(s).unwrap_err();
    assert_eq!(
        err,
        Error::NotPositive {
            segment: 1,
            field: "length_mm",
            value: -3.0
        }
    );
    assert_eq!(
        err.to_string(),
        "segment 1: length_mm must be finite, within [1e-06, 1e+09], got -3"
    );
}

#[test]
fn bend_limit_must_be_in_zero_to_pi() {
    for bad in [0.0, -0.1, 3.2, f64::NAN] {
        let err = Segment::new(155.0, 22.0, bad, &holes(), Actuator::paper()).unwrap_err();
        assert!(
            matches!(err, Error::BendLimit { segment: 0, .. }),
            "{err:?}"
        );
    }
    assert!(
        Segment::new(
            155.0,
            22.0,
            std::f64::consts::PI,
            &holes(),
            Actuator::paper()
        )
        .is_ok()
    );
}

#[test]
fn tendon_counts_and_hole_layouts_are_checked() {
    let err = Segment::new(155.0, 22.0, 1.0, &holes()[..2], Actuator::paper()).unwrap_err();
    assert_eq!(
        err,
        Error::TendonCount {
            segment: 0,
            count: 2,
            max: 8
        }
    );
    let nine = [0.0, 0.7, 1.4, 2.1, 2.8, 3.5, 4.2, 4.9, 5.6];
    let err = Segment::new(155.0, 22.0, 1.0, &nine, Actuator::paper()).unwrap_err();
    assert_eq!(
        err,
        Error::TendonCount {
            segment: 0,
            count: 9,
            max: 8
        }
    );
    // All in one half circle: cannot bend towards the other half.
    let err = Segment::new(155.0, 22.0, 1.0, &[0.0, 0.5, 1.0], Actuator::paper()).unwrap_err();
    assert_eq!(err, Error::DegenerateHoles { segment: 0 });
    // Two holes at the same angle.
    let err = Segment::new(155.0, 22.0, 1.0, &[0.0, 0.0, 2.0, 4.0], Actuator::paper()).unwrap_err();
    assert_eq!(err, Error::DegenerateHoles { segment: 0 });
    let err = Segment::new(155.0, 22.0, 1.0, &[0.0, f64::NAN, 4.0], Actuator::paper()).unwrap_err();
    assert!(matches!(
        err,
        Error::NotFinite {
            field: "hole_angle_rad",
            ..
        }
    ));
    // Four holes, distal holes offset from the proximal ones: fine.
    assert!(
        Segment::new(
            155.0,
            22.0,
            1.0,
            &[0.3, 1.87, 3.44, 5.01],
            Actuator::paper()
        )
        .is_ok()
    );
}

#[test]
fn servo_ranges_are_checked() {
    let cases = [
        Actuator {
            min_deg: 100.0,
            max_deg: 80.0,
            ..Actuator::paper()
        },
        Actuator {
            min_deg: 100.0,
            max_deg: 180.0,
            ..Actuator::paper()
        },
        Actuator {
            max_deg: f64::INFINITY,
            ..Actuator::paper()
        },
    ];
    for a in cases {
        let err = Segment::new(155.0, 22.0, 1.0, &holes(), a).unwrap_err();
        assert!(
            matches!(
                err,
                Error::ServoRange {
                    segment: 0,
                    tendon: 0,
                    ..
                }
            ),
            "{err:?}"
        );
    }
    let a = Actuator {
        neutral_deg: f64::NAN,
        ..Actuator::paper()
    };
    let err = Segment::new(155.0, 22.0, 1.0, &holes(), a).unwrap_err();
    assert!(matches!(
        err,
        Error::NotFinite {
            field: "neutral_deg",
            ..
        }
    ));
}

#[test]
fn segment_counts_are_checked() {
    let none = Robot::<0>::new([], Convention::Paper, Coupling::Uncoupled).unwrap_err();
    assert_eq!(none, Error::SegmentsOutOfRange { found: 0, max: 4 });
    assert_eq!(none.to_string(), "a robot has 1 to 4 segments, got 0");
    let mut eight = segment();
    eight.tendons = (0..8)
        .map(|k| contikin::Tendon {
            stiffness_n: None,
            max_tension_n: None,
            friction_coefficient: 0.0,
            hole_angle_rad: k as f64 * 0.785,
            actuator: Actuator::paper(),
        })
        .collect();
    // Four segments of eight tendons is the most there is, and it is a valid robot.
    let most = core::array::from_fn::<_, 4, _>(|_| eight.clone());
    assert_eq!(
        Robot::new(most, Convention::Paper, Coupling::Uncoupled)
            .unwrap()
            .n_tendons(),
        contikin::MAX_TENDONS
    );
    let too_many = core::array::from_fn::<_, 5, _>(|_| eight.clone());
    assert_eq!(
        Robot::new(too_many, Convention::Paper, Coupling::Uncoupled).unwrap_err(),
        Error::SegmentsOutOfRange { found: 5, max: 4 }
    );
    // A file with five segments is refused by the same limit.
    let five = serde_json::json!({ "segments": vec![serde_json::to_value(segment()).unwrap(); 5] });
    let err = serde_json::from_value::<RobotDescription>(five).unwrap_err();
    assert_eq!(err.to_string(), "a robot has 1 to 4 segments, got 5");
    let err = serde_json::from_str::<RobotDescription>(r#"{"segments": []}"#).unwrap_err();
    assert!(
        err.to_string()
            .starts_with("a robot has 1 to 4 segments, got 0"),
        "{err}"
    );
    let description: RobotDescription = Robot::paper().into();
    assert_eq!(
        Robot::<3>::try_from(description).unwrap_err(),
        Error::SegmentCount {
            expected: 3,
            found: 2
        }
    );
}

#[test]
fn paper_robot_round_trips_through_json_and_toml() {
    let robot = Robot::paper();
    let json = serde_json::to_string(&robot).unwrap();
    assert_eq!(serde_json::from_str::<Robot<2>>(&json).unwrap(), robot);
    let toml_text = toml::to_string(&robot).unwrap();
    assert_eq!(toml::from_str::<Robot<2>>(&toml_text).unwrap(), robot);
    assert!(toml_text.contains("convention = \"paper\""), "{toml_text}");
}

/// A hand-written file may give a segment's holes alone (`hole_angles_rad`) with one
/// actuator, the segment's or the robot's `[actuator]`: it reads as the full form, and
/// files are written that short where they can be (the paper's robot: 25 lines, with one
/// actuator table instead of one per tendon).
#[test]
fn robot_files_take_the_hole_angle_shorthand_and_are_written_short() {
    let paper = Robot::paper();
    let holes: Vec<f64> = paper.segments()[0]
        .tendons
        .iter()
        .map(|t| t.hole_angle_rad)
        .collect();
    let segment = format!(
        "[[segments]]\nlength_mm = 155.0\ntendon_radius_mm = 22.0\nbend_limit_rad = {:?}\nmass_g = {:?}\nhole_angles_rad = {holes:?}\n",
        paper.segments()[0].bend_limit_rad,
        paper.segments()[0].mass_g
    );
    let shorthand = format!(
        "[actuator]\npulley_radius_mm = 25.5\nneutral_deg = 90.0\nmin_deg = 0.0\nmax_deg = 180.0\n\n{segment}\n{segment}"
    );
    let robot: Robot<2> = toml::from_str(&shorthand).unwrap();
    assert_eq!(robot, paper);
    let written = toml::to_string(&Robot::paper()).unwrap();
    assert!(written.lines().count() <= 25, "{written}");
    assert!(!written.contains("tendons"), "{written}");
    assert_eq!(
        toml::from_str::<Robot<2>>(&written).unwrap(),
        Robot::paper()
    );
    // A segment whose tendons differ keeps its list; the others stay short, each with its
    // own actuator when they differ from one another.
    let mut d = RobotDescription::from(Robot::paper());
    d.segments[0].tendons[1].max_tension_n = Some(20.0);
    d.segments[1]
        .tendons
        .iter_mut()
        .for_each(|t| t.actuator.pulley_radius_mm = 20.0);
    d.backbone = Some(contikin::BackboneDescription::ASSUMED_PAPER_SPRING);
    let text = toml::to_string(&d).unwrap();
    assert_eq!(
        toml::from_str::<RobotDescription>(&text).unwrap(),
        d,
        "{text}"
    );
    let json = serde_json::to_string(&d).unwrap();
    assert_eq!(serde_json::from_str::<RobotDescription>(&json).unwrap(), d);
    assert!(
        text.contains("tendons") && text.contains("hole_angles_rad"),
        "{text}"
    );
}

#[test]
fn rule2_a_shorthand_that_does_not_say_one_thing_is_refused() {
    let segment = |extra: &str| {
        format!("{{\"length_mm\": 100, \"tendon_radius_mm\": 8, \"bend_limit_rad\": 1, {extra}}}")
    };
    let actuator = r#"{"pulley_radius_mm": 10, "neutral_deg": 90, "min_deg": 0, "max_deg": 180}"#;
    let holes = r#""hole_angles_rad": [0, 2, 4]"#;
    let tendons = format!(
        r#""tendons": [{{"hole_angle_rad": 0, "actuator": {actuator}}}, {{"hole_angle_rad": 2, "actuator": {actuator}}}, {{"hole_angle_rad": 4, "actuator": {actuator}}}]"#
    );
    let read = |robot_wide: &str, seg: String| {
        serde_json::from_str::<RobotDescription>(&format!(r#"{{{robot_wide}"segments": [{seg}]}}"#))
            .map_err(|e| e.to_string())
    };
    let wide = format!(r#""actuator": {actuator}, "#);
    // Each form alone, and the shorthand with the segment's own actuator, read alike.
    let full = read("", segment(&tendons)).unwrap();
    assert_eq!(read(&wide, segment(holes)).unwrap(), full);
    assert_eq!(
        read("", segment(&format!(r#"{holes}, "actuator": {actuator}"#))).unwrap(),
        full
    );
    for (robot_wide, seg, message) in [
        (
            "",
            segment(holes),
            "segment 0: 'hole_angles_rad' needs an 'actuator'",
        ),
        (
            wide.as_str(),
            segment(&format!("{holes}, {tendons}")),
            "segment 0: give either 'hole_angles_rad'",
        ),
        (
            "",
            segment(&format!(r#"{tendons}, "actuator": {actuator}"#)),
            "segment 0: a segment's 'actuator' goes with 'hole_angles_rad'",
        ),
        (
            wide.as_str(),
            segment(&tendons),
            "[actuator] is for segments given by 'hole_angles_rad'",
        ),
        (
            "",
            segment(r#""hole_angles_rad": [0, 1, 2, 3, 4, 5, 6, 7, 8]"#),
            "invalid length 9, expected a list of at most 8",
        ),
        (
            "",
            segment(r#""hole_angle_rad": [0, 1, 2]"#),
            "unknown field `hole_angle_rad`",
        ),
    ] {
        let e = read(robot_wide, seg).unwrap_err();
        assert!(e.contains(message), "{e}");
    }
}

#[test]
fn loading_validates() {
    let mut description: RobotDescription = Robot::paper().into();
    description.segments[1].length_mm = -5.0;
    let json = serde_json::to_string(&description).unwrap();
    let err = serde_json::from_str::<Robot<2>>(&json)
        .unwrap_err()
        .to_string();
    assert!(err.contains("segment 1: length_mm"), "{err}");
    // Defaults for convention, coupling and direction; the file says what it needs.
    let text = r#"
        [[segments]]
        length_mm = 100.0
        tendon_radius_mm = 10.0
        bend_limit_rad = 1.0
        tendons = [
          { hole_angle_rad = 0.0, actuator = { pulley_radius_mm = 10.0, neutral_deg = 90.0, min_deg = 0.0, max_deg = 180.0 } },
          { hole_angle_rad = 2.0944, actuator = { pulley_radius_mm = 10.0, neutral_deg = 90.0, min_deg = 0.0, max_deg = 180.0 } },
          { hole_angle_rad = 4.1888, actuator = { pulley_radius_mm = 10.0, neutral_deg = 90.0, min_deg = 0.0, max_deg = 180.0, direction = "reversed" } },
        ]
    "#;
    let robot: Robot<1> = toml::from_str(text).unwrap();
    assert_eq!(robot.convention(), Convention::Paper);
    assert_eq!(
        robot.segments()[0].tendons[2].actuator.direction,
        contikin::ServoDirection::Reversed
    );
}

mod rule4 {
    //! Rule 4: a finite input gives a finite answer or a clear error.
    use contikin::{Config, Error, MAX_ANGLE_RAD, Robot};
    use proptest::prelude::*;

    fn angle() -> impl Strategy<Value = f64> {
        prop_oneof![
            -MAX_ANGLE_RAD..=MAX_ANGLE_RAD,
            Just(MAX_ANGLE_RAD),
            Just(-MAX_ANGLE_RAD),
            -4.0..4.0f64,
        ]
    }

    proptest! {
        /// Every configuration `from_flat` accepts has finite forward maps, and a fitted
        /// configuration is either within the bound or an error.
        #[test]
        fn rule4_accepted_configurations_have_finite_forward_maps(
            flat in proptest::array::uniform4(angle()),
        ) {
            let robot = Robot::paper();
            let q = Config::<2>::from_flat(&flat).unwrap();
            prop_assert!(robot.tip_position(&q).iter().all(|v| v.is_finite()));
            prop_assert!(robot.tip_pose(&q).to_homogeneous().iter().all(|v| v.is_finite()));
            let j = robot.jacobian(&q);
            prop_assert!((0..3).all(|r| (0..4).all(|c| j.get(r, c).is_finite())));
            let dl = robot.tendon_displacements_mm(&q);
            prop_assert!(dl.iter().all(|v| v.is_finite()));
            prop_assert!(robot.backbone(&q, 5).all(|p| p.iter().all(|v| v.is_finite())));
            match robot.config_from_tendon_displacements(&dl) {
                Ok(fit) => prop_assert!(fit.config.check_angles("fit").is_ok()),
                Err(e) => prop_assert!(matches!(e, Error::AngleTooLarge { .. }), "{e}"),
            }
        }

        /// Beyond the bound, or not finite, is an error naming the value's place.
        #[test]
        fn rule4_angles_beyond_the_bound_are_refused(
            index in 0usize..4,
            value in prop_oneof![
                (1.0f64..300.0).prop_map(|e| 10f64.powf(e) * MAX_ANGLE_RAD.signum()),
                Just(f64::NAN),
                Just(f64::NEG_INFINITY),
            ],
        ) {
            let mut flat = [0.1; 4];
            flat[index] = if value.is_finite() { MAX_ANGLE_RAD * (1.0 + value) } else { value };
            let err = Config::<2>::from_flat(&flat).unwrap_err();
            let named = match err {
                Error::AngleTooLarge { index: i, .. } | Error::NonFiniteInput { index: i, .. } => i,
                other => return Err(TestCaseError::fail(format!("{other:?}"))),
            };
            prop_assert_eq!(named, index);
        }
    }

    #[test]
    fn rule4_huge_tendon_or_servo_inputs_are_errors() {
        let robot = Robot::paper();
        let err = robot
            .config_from_tendon_displacements(&[1e300; 6])
            .unwrap_err();
        assert!(matches!(err, Error::AngleTooLarge { .. }), "{err:?}");
        let mut angles = [90.0; 6];
        angles[5] = -1e9;
        assert_eq!(
            robot.config_from_servo_angles(&angles).unwrap_err(),
            Error::ServoOutOfRange {
                tendon: 5,
                angle_deg: -1e9,
                min_deg: 0.0,
                max_deg: 180.0
            }
        );
    }
}

/// The names `as_str`/`FromStr` use are the ones serde writes into robot files.
#[test]
fn setting_names_are_the_file_names() {
    use contikin::ServoDirection;
    use std::str::FromStr;
    fn check<T>(all: &[T])
    where
        T: Copy + PartialEq + std::fmt::Debug + serde::Serialize + FromStr<Err = Error>,
        T: std::fmt::Display,
    {
        for &v in all {
            let json = serde_json::to_string(&v).unwrap();
            assert_eq!(json, format!("\"{v}\""));
            assert_eq!(T::from_str(&v.to_string()), Ok(v));
        }
    }
    check(&[Convention::Paper, Convention::TorsionFree]);
    check(&[Coupling::Uncoupled, Coupling::PassThrough]);
    check(&[ServoDirection::Normal, ServoDirection::Reversed]);
    assert_eq!(Convention::NAMES, ["paper", "torsion-free"]);
    let err = "papre".parse::<Convention>().unwrap_err();
    assert_eq!(
        err.to_string(),
        "convention: expected 'paper' or 'torsion-free'"
    );
}
