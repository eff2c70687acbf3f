//! The simulators served on a real pseudo-terminal, driven through `serialport` as a real
//! board would be. These tests take a lock so that they never run in parallel.
#![cfg(unix)]

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use serialport::{SerialPort, TTYPort};
use servo_link::maestro::{Framing, Model};
use servo_link::sim::{MaestroSim, SimulatedBoard, Ssc32Sim, serve};
use servo_link::{Board, ChannelCalibration, ChannelMap, Error, Protocol, Timing};

static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// Serves `board` on a fresh pseudo-terminal pair and runs `f` with the other side.
fn on_pty<B: SimulatedBoard + Send + 'static>(board: B, f: impl FnOnce(TTYPort)) -> B {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (mut master, mut slave) = TTYPort::pair().expect("a pseudo-terminal pair");
    master.set_timeout(Duration::from_millis(5)).unwrap();
    slave.set_timeout(Duration::from_millis(200)).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let server =
        std::thread::spawn(move || serve(board, &mut master, &flag, || None).expect("serving"));
    f(slave);
    stop.store(true, Ordering::SeqCst);
    server.join().expect("server thread")
}

const ANGLES: [f64; 6] = [83.33, 81.36, 105.31, 31.54, 84.78, 153.69];

#[test]
fn maestro_over_a_pseudo_terminal() {
    let sim = on_pty(MaestroSim::new(12, true), |port| {
        let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
        let protocol = Protocol::Maestro {
            model: Model::Mini12,
            framing: Framing::Pololu { device: 12 },
            crc: true,
        };
        let mut board = Board::new(port, protocol, map).unwrap();
        board.set_angles(&ANGLES).unwrap();
        let expected: Vec<f64> = ANGLES
            .iter()
            .map(|a| ((1000.0 + a / 180.0 * 1000.0) * 4.0).round() / 4.0)
            .collect();
        assert_eq!(board.pulses_us().unwrap(), expected);
        assert!(board.errors().unwrap().is_empty());
    });
    assert_eq!(
        sim.targets[5],
        ((1000.0 + 153.69 / 180.0 * 1000.0) * 4.0_f64).round() as u16
    );
}

#[test]
fn ssc32_over_a_pseudo_terminal_with_a_stream() {
    on_pty(Ssc32Sim::default(), |port| {
        let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
        let mut board = Board::new(
            port,
            Protocol::Ssc32 {
                move_time_ms: Some(20),
            },
            map,
        )
        .unwrap();
        let rows: Vec<Vec<f64>> = (0..5).map(|k| vec![80.0 + k as f64; 6]).collect();
        let report = board
            .play(&rows, &Timing::Every(0.02), true, &mut || false)
            .unwrap();
        assert_eq!((report.sent, report.stopped), (5, false));
        let pulses = board.pulses_us().unwrap();
        assert_eq!(pulses, vec![1460.0; 6]); // 84° = 1467 µs sent; QP reports 146 tens of µs
    });
}

#[test]
fn a_stop_request_ends_the_stream_before_the_next_row() {
    on_pty(Ssc32Sim::default(), |port| {
        let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
        let mut board = Board::new(port, Protocol::Ssc32 { move_time_ms: None }, map).unwrap();
        let report = board
            .play(&[vec![90.0; 6]], &Timing::Every(0.01), false, &mut || true)
            .unwrap();
        assert_eq!((report.sent, report.stopped), (0, true));
    });
}

#[test]
fn a_silent_board_times_out_instead_of_hanging() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (_master, mut slave) = TTYPort::pair().unwrap();
    slave.set_timeout(Duration::from_millis(50)).unwrap();
    let map = ChannelMap::identity(6, ChannelCalibration::MG996R).unwrap();
    let protocol = Protocol::Maestro {
        model: Model::Mini12,
        framing: Framing::Compact,
        crc: false,
    };
    let mut board = Board::new(slave, protocol, map).unwrap();
    board.retries = 1;
    let start = std::time::Instant::now();
    assert_eq!(
        board.moving().unwrap_err(),
        Error::Timeout {
            expected: 1,
            got: 0
        }
    );
    assert!(start.elapsed() < Duration::from_secs(2));
}

#[test]
fn faults_injected_by_the_served_simulator() {
    let _guard = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (mut master, mut slave) = TTYPort::pair().unwrap();
    master.set_timeout(Duration::from_millis(5)).unwrap();
    slave.set_timeout(Duration::from_millis(100)).unwrap();
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let mut faults = vec![
        servo_link::sim::Fault::HalfReply,
        servo_link::sim::Fault::Silence,
    ]
    .into_iter();
    let server = std::thread::spawn(move || {
        serve(MaestroSim::new(12, false), &mut master, &flag, move || {
            faults.next()
        })
        .unwrap()
    });
    let protocol = Protocol::Maestro {
        model: Model::Mini12,
        framing: Framing::Compact,
        crc: false,
    };
    let mut board = Board::new(
        slave,
        protocol,
        ChannelMap::identity(1, ChannelCalibration::MG996R).unwrap(),
    )
    .unwrap();
    board.retries = 0;
    assert_eq!(
        board.pulses_us().unwrap_err(),
        Error::ShortReply {
            expected: 2,
            got: 1
        }
    );
    assert_eq!(
        board.pulses_us().unwrap_err(),
        Error::Timeout {
            expected: 2,
            got: 0
        }
    );
    assert_eq!(board.pulses_us().unwrap(), vec![1500.0]);
    stop.store(true, Ordering::SeqCst);
    server.join().unwrap();
}
