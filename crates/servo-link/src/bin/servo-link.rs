//! `servo-link`: simulate a board, send angles, query a board, or play a trajectory CSV.
//! Errors are one line on stderr (exit 1); bad arguments exit 2 with clap's message.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use clap::{Parser, Subcommand, ValueEnum};
use servo_link::maestro::{Framing, Model};
use servo_link::sim::{Fault, MaestroSim, Ssc32Sim, serve};
use servo_link::{Board, CalibrationFile, ChannelCalibration, ChannelMap, Protocol};

#[derive(Parser)]
#[command(
    name = "servo-link",
    version,
    about = "Servo boards for contikin: Pololu Maestro and Lynxmotion SSC-32"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Clone, Copy, ValueEnum)]
enum Kind {
    Maestro,
    Ssc32,
}

#[derive(Clone, Copy, ValueEnum)]
enum FaultKind {
    Silence,
    HalfReply,
    DropLastByte,
    Garbage,
    Close,
}

impl From<FaultKind> for Fault {
    fn from(k: FaultKind) -> Self {
        match k {
            FaultKind::Silence => Fault::Silence,
            FaultKind::HalfReply => Fault::HalfReply,
            FaultKind::DropLastByte => Fault::DropLastByte,
            FaultKind::Garbage => Fault::Garbage(0x55),
            FaultKind::Close => Fault::Closed,
        }
    }
}

#[derive(clap::Args)]
struct BoardArgs {
    /// Serial port (e.g. /dev/ttyACM0, or the path `servo-link simulate` prints).
    #[arg(long)]
    port: String,
    /// Board protocol.
    #[arg(long, value_enum)]
    protocol: Kind,
    /// Baud rate.
    #[arg(long, default_value_t = 115_200)]
    baud: u32,
    /// Calibration file (TOML: [[channels]] with channel, min_us, max_us, min_deg, max_deg,
    /// reversed, offset_deg). Default: tendon i on channel i, MG996R nominal (1000-2000 us
    /// over 0-180 deg).
    #[arg(long)]
    calibration: Option<String>,
    /// Maestro: send CRC-7 bytes (the board must have CRC enabled).
    #[arg(long)]
    crc: bool,
    /// Maestro: use the Pololu protocol with this device number instead of the Compact one.
    #[arg(long)]
    device: Option<u8>,
    /// Maestro: board model (micro6 takes no Set Multiple Targets).
    #[arg(long, default_value = "mini12")]
    model: String,
    /// Read timeout (ms).
    #[arg(long, default_value_t = 200)]
    timeout_ms: u64,
}

#[derive(Subcommand)]
enum Command {
    /// Serve a simulated board on a new pseudo-terminal; prints its path first, serves until Ctrl-C.
    Simulate {
        #[arg(long, value_enum)]
        protocol: Kind,
        /// Maestro: expect CRC-7 bytes.
        #[arg(long)]
        crc: bool,
        /// Maestro: device number for the Pololu protocol.
        #[arg(long, default_value_t = 12)]
        device: u8,
        /// Spoil replies: silence, half-reply, drop-last-byte, garbage, close.
        #[arg(long, value_enum)]
        fault: Option<FaultKind>,
        /// With --fault: spoil every N-th reply.
        #[arg(long, default_value_t = 1)]
        every: u32,
    },
    /// Move the servos to angles (deg), tendon order, comma-separated.
    Send {
        #[command(flatten)]
        board: BoardArgs,
        #[arg(
            long,
            value_delimiter = ',',
            allow_hyphen_values = true,
            required = true
        )]
        angles: Vec<f64>,
    },
    /// Print the pulse widths, angles, motion and errors the board reports.
    Query {
        #[command(flatten)]
        board: BoardArgs,
        /// Number of mapped channels when no calibration file is given.
        #[arg(long, default_value_t = 6)]
        channels: usize,
        /// One JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Send every row of a CSV (columns servo*_deg, as `contikin trajectory --csv` writes) every DT seconds.
    Play {
        #[command(flatten)]
        board: BoardArgs,
        #[arg(long)]
        csv: String,
        /// Seconds between rows.
        #[arg(long)]
        dt: f64,
        /// Wait at the end until the board reports no motion.
        #[arg(long)]
        wait: bool,
    },
}

type Fallible<T> = Result<T, String>;

fn model(name: &str) -> Fallible<Model> {
    match name {
        "micro6" => Ok(Model::Micro6),
        "mini12" => Ok(Model::Mini12),
        "mini18" => Ok(Model::Mini18),
        "mini24" => Ok(Model::Mini24),
        other => Err(format!(
            "unknown Maestro model '{other}' (micro6, mini12, mini18, mini24)"
        )),
    }
}

fn open(args: &BoardArgs, tendons: usize) -> Fallible<Board<Box<dyn serialport::SerialPort>>> {
    let map = match &args.calibration {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .map_err(|e| format!("cannot read calibration {path}: {e}"))?;
            let file: CalibrationFile = toml::from_str(&text)
                .map_err(|e| format!("calibration {path}: {}", e.message()))?;
            ChannelMap::from(file)
        }
        None => {
            ChannelMap::identity(tendons, ChannelCalibration::MG996R).map_err(|e| e.to_string())?
        }
    };
    let protocol = match args.protocol {
        Kind::Maestro => Protocol::Maestro {
            model: model(&args.model)?,
            framing: args
                .device
                .map_or(Framing::Compact, |device| Framing::Pololu { device }),
            crc: args.crc,
        },
        Kind::Ssc32 => Protocol::Ssc32 { move_time_ms: None },
    };
    let port = servo_link::link::open(&args.port, args.baud, args.timeout_ms)
        .map_err(|e| e.to_string())?;
    Board::new(port, protocol, map).map_err(|e| e.to_string())
}

fn read_csv(path: &str) -> Fallible<Vec<Vec<f64>>> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("cannot read {path}: {e}"))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or(format!("{path} is empty"))?
        .split(',')
        .map(str::trim)
        .collect();
    let servo: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("servo") && h.ends_with("_deg"))
        .map(|(i, _)| i)
        .collect();
    if servo.is_empty() {
        return Err(format!("{path}: no servo*_deg columns in the header"));
    }
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(row, line)| {
            let cells: Vec<&str> = line.split(',').collect();
            servo
                .iter()
                .map(|&i| {
                    cells
                        .get(i)
                        .and_then(|c| c.trim().parse::<f64>().ok())
                        .filter(|v| v.is_finite())
                        .ok_or(format!(
                            "{path}: row {}: column {} is not a number",
                            row + 2,
                            header[i]
                        ))
                })
                .collect()
        })
        .collect()
}

fn run(cli: Cli) -> Fallible<()> {
    match cli.command {
        Command::Simulate {
            protocol,
            crc,
            device,
            fault,
            every,
        } => {
            let (mut master, slave) = serialport::TTYPort::pair()
                .map_err(|e| format!("cannot create a pseudo-terminal: {e}"))?;
            let path =
                serialport::SerialPort::name(&slave).ok_or("the pseudo-terminal has no name")?;
            drop(slave);
            serialport::SerialPort::set_timeout(&mut master, Duration::from_millis(10))
                .map_err(|e| e.to_string())?;
            println!("{path}");
            let stop = Arc::new(AtomicBool::new(false));
            let flag = stop.clone();
            ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
                .map_err(|e| e.to_string())?;
            eprintln!(
                "serving a simulated {} board on {path}; Ctrl-C stops",
                match protocol {
                    Kind::Maestro => "Maestro",
                    Kind::Ssc32 => "SSC-32",
                }
            );
            let mut count = 0u32;
            let faults = move || {
                count += 1;
                fault
                    .filter(|_| count.is_multiple_of(every.max(1)))
                    .map(Fault::from)
            };
            let result = match protocol {
                Kind::Maestro => {
                    serve(MaestroSim::new(device, crc), &mut master, &stop, faults).map(|_| ())
                }
                Kind::Ssc32 => serve(Ssc32Sim::default(), &mut master, &stop, faults).map(|_| ()),
            };
            result.map_err(|e| e.to_string())
        }
        Command::Send { board, angles } => {
            let mut b = open(&board, angles.len())?;
            b.set_angles(&angles).map_err(|e| e.to_string())
        }
        Command::Query {
            board,
            channels,
            json,
        } => {
            let mut b = open(&board, channels)?;
            let pulses = b.pulses_us().map_err(|e| e.to_string())?;
            let angles = b.angles_deg().map_err(|e| e.to_string())?;
            let moving = b.moving().map_err(|e| e.to_string())?;
            let errors: Vec<&str> = b.errors().map_err(|e| e.to_string())?.names().collect();
            if json {
                let list = |v: &[f64]| {
                    v.iter()
                        .map(|x| format!("{x}"))
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let errs = errors
                    .iter()
                    .map(|e| format!("\"{e}\""))
                    .collect::<Vec<_>>()
                    .join(", ");
                println!(
                    "{{\"pulses_us\": [{}], \"angles_deg\": [{}], \"moving\": {moving}, \"errors\": [{errs}]}}",
                    list(&pulses),
                    list(&angles)
                );
            } else {
                for (i, (p, a)) in pulses.iter().zip(&angles).enumerate() {
                    println!("tendon {i}: {p:7.2} us = {a:7.2} deg");
                }
                println!("moving: {moving}");
                println!(
                    "errors: {}",
                    if errors.is_empty() {
                        "none".to_string()
                    } else {
                        errors.join(", ")
                    }
                );
            }
            Ok(())
        }
        Command::Play {
            board,
            csv,
            dt,
            wait,
        } => {
            if !(dt.is_finite() && dt > 0.0) {
                return Err(format!("--dt must be > 0 (s), got {dt}"));
            }
            let rows = read_csv(&csv)?;
            let mut b = open(&board, rows[0].len())?;
            let stop = Arc::new(AtomicBool::new(false));
            let flag = stop.clone();
            ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst))
                .map_err(|e| e.to_string())?;
            let report = b
                .play(&rows, Duration::from_secs_f64(dt), wait, &stop)
                .map_err(|e| e.to_string())?;
            if report.stopped {
                eprintln!(
                    "stopped after {} of {} rows; the board holds the last row sent",
                    report.sent,
                    rows.len()
                );
            } else {
                eprintln!("sent {} rows", report.sent);
            }
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    match run(Cli::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("servo-link: error: {message}");
            ExitCode::FAILURE
        }
    }
}
