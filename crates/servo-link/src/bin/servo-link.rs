//! `servo-link`: simulate a board, send angles, query a board, or play a trajectory CSV.
//! Errors are one line on stderr (exit 1); bad arguments exit 2 with clap's message.
//! Nothing is sent unless all of it is right: every angle of every row is checked first.

use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use clap::{Parser, Subcommand, ValueEnum};
use servo_link::sim::{Fault, MaestroSim, Ssc32Sim, serve};
use servo_link::text::G;
use servo_link::{Board, ChannelMap, Protocol, Timing, TrajectoryTable};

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
    /// Baud rate (bits per second).
    #[arg(long, default_value_t = 115_200, allow_negative_numbers = true)]
    baud: u32,
    /// Calibration file (TOML: [[channels]] with channel, min_us, max_us, min_deg, max_deg,
    /// reversed, offset_deg), in tendon order; its entries say how many channels are mapped.
    /// Default: --channels tendons on channels 0, 1, ..., MG996R nominal (1000-2000 us over
    /// 0-180 deg).
    #[arg(long)]
    calibration: Option<std::path::PathBuf>,
    /// Number of mapped channels (tendons) when no calibration file is given.
    #[arg(long, default_value_t = 6, allow_negative_numbers = true)]
    channels: usize,
    /// Maestro: send CRC-7 bytes (the board must have CRC enabled).
    #[arg(long)]
    crc: bool,
    /// Maestro: use the Pololu protocol with this device number (0-127) instead of the
    /// Compact one.
    #[arg(long, allow_negative_numbers = true)]
    device: Option<u8>,
    /// Maestro: board model: micro6, mini12, mini18 or mini24 (micro6 takes no Set Multiple
    /// Targets).
    #[arg(long, default_value = "mini12")]
    model: String,
    /// Read timeout (ms).
    #[arg(long, default_value_t = 200, allow_negative_numbers = true)]
    timeout_ms: u64,
}

#[derive(Subcommand)]
enum Command {
    /// Serve a simulated board on a new pseudo-terminal; prints its path first, serves until Ctrl-C.
    Simulate {
        /// Board protocol.
        #[arg(long, value_enum)]
        protocol: Kind,
        /// Maestro: expect CRC-7 bytes.
        #[arg(long)]
        crc: bool,
        /// Maestro: device number (0-127) for the Pololu protocol.
        #[arg(long, default_value_t = 12, allow_negative_numbers = true)]
        device: u8,
        /// Spoil replies: silence, half-reply, drop-last-byte, garbage, close.
        #[arg(long, value_enum)]
        fault: Option<FaultKind>,
        /// With --fault: spoil every N-th reply (N >= 1).
        #[arg(long, default_value_t = 1, allow_negative_numbers = true)]
        every: u32,
    },
    /// Move the servos to angles (deg), one per mapped channel in tendon order,
    /// comma-separated.
    Send {
        #[command(flatten)]
        board: BoardArgs,
        /// Servo angles (deg), exactly one per mapped channel.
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
        /// One JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Play a trajectory CSV as `contikin trajectory --csv` writes it: columns servo1_deg ...
    /// matched by name, sent at the t_s column's times (or every --dt seconds). The whole file
    /// is checked before the first row is sent.
    Play {
        #[command(flatten)]
        board: BoardArgs,
        /// The trajectory CSV.
        #[arg(long)]
        csv: std::path::PathBuf,
        /// Seconds between rows; overrides the t_s column (required when there is none).
        #[arg(long, allow_negative_numbers = true)]
        dt: Option<f64>,
        /// Wait at the end until the board reports no motion.
        #[arg(long)]
        wait: bool,
        /// Play rows whose status column is not "converged" (refused by default).
        #[arg(long)]
        allow_unconverged: bool,
    },
}

type Fallible<T> = Result<T, String>;

fn open(args: &BoardArgs) -> Fallible<Board<Box<dyn serialport::SerialPort>>> {
    let map =
        ChannelMap::load(args.calibration.as_deref(), args.channels).map_err(|e| e.to_string())?;
    let protocol = Protocol::from_names(
        match args.protocol {
            Kind::Maestro => "maestro",
            Kind::Ssc32 => "ssc32",
        },
        &args.model,
        args.crc,
        args.device,
    )
    .map_err(|e| e.to_string())?;
    if args.baud == 0 {
        return Err("--baud must be > 0 (bits per second)".into());
    }
    let port = servo_link::link::open(&args.port, args.baud, args.timeout_ms)
        .map_err(|e| e.to_string())?;
    Board::new(port, protocol, map).map_err(|e| e.to_string())
}

/// A flag raised by Ctrl-C.
fn ctrl_c_flag() -> Fallible<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::SeqCst)).map_err(|e| e.to_string())?;
    Ok(stop)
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
            let stop = ctrl_c_flag()?;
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
            let mut b = open(&board)?;
            b.set_angles(&angles).map_err(|e| e.to_string())
        }
        Command::Query { board, json } => {
            let mut b = open(&board)?;
            let pulses = b.pulses_us().map_err(|e| e.to_string())?;
            let angles = b.angles_deg().map_err(|e| e.to_string())?;
            let moving = b.moving().map_err(|e| e.to_string())?;
            let errors: Vec<&str> = b.errors().map_err(|e| e.to_string())?.names().collect();
            if json {
                let list = |v: &[f64]| {
                    v.iter()
                        .map(|x| {
                            if x.is_finite() {
                                format!("{x}")
                            } else {
                                "null".into()
                            }
                        })
                        .collect::<Vec<_>>()
                        .join(", ")
                };
                let errs = errors
                    .iter()
                    .map(|e| format!("\"{e}\""))
                    .collect::<Vec<_>>()
                    .join(", ");
                println!(
                    "{{\"pulses_us\": [{}], \"angles_deg\": [{}], \"moving\": {moving}, \"errors\": [{errs}], \"stale_bytes\": {}}}",
                    list(&pulses),
                    list(&angles),
                    b.stale_bytes()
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
            allow_unconverged,
        } => {
            if let Some(dt) = dt.filter(|dt| !(dt.is_finite() && *dt > 0.0)) {
                return Err(format!("--dt must be finite and > 0 (s), got {}", G(dt)));
            }
            // Everything is read and checked before the port is opened.
            let channels = ChannelMap::load(board.calibration.as_deref(), board.channels)
                .map_err(|e| e.to_string())?
                .channels
                .len();
            let table = TrajectoryTable::read(&csv, channels).map_err(|e| e.to_string())?;
            table
                .check_converged(allow_unconverged)
                .map_err(|e| format!("{e} (--allow-unconverged)"))?;
            let timing = match (dt, &table.times_s) {
                (Some(dt), _) => Timing::Every(dt),
                (None, Some(t)) => Timing::At(t.clone()),
                (None, None) => {
                    return Err(format!(
                        "{} has no t_s column: give --dt (s between rows)",
                        csv.display()
                    ));
                }
            };
            timing
                .times_s(table.angles_deg.len())
                .map_err(|e| e.to_string())?;
            let mut b = open(&board)?;
            let stop = ctrl_c_flag()?;
            let rows = table.angles_deg.len();
            let report = b
                .play(&table.angles_deg, &timing, wait, &mut || {
                    stop.load(Ordering::SeqCst)
                })
                .map_err(|e| e.to_string())?;
            if report.stopped {
                eprintln!(
                    "stopped after {} of {rows} rows; the board holds the last row sent",
                    report.sent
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
