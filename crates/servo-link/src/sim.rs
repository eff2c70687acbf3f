//! Simulated boards: they parse the real byte stream, keep targets, ramp positions, answer
//! queries and flag bad input, and an in-memory link that can inject faults.

use std::collections::VecDeque;
use std::io::{self, Read, Write};

use crate::crc7;
use crate::link::Transport;

/// A fault the simulated link injects into the next reply.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// Answer nothing (the driver times out).
    Silence,
    /// Answer only the first half of the reply.
    HalfReply,
    /// Drop the last byte of the reply.
    DropLastByte,
    /// Answer with this byte in front of the reply.
    Garbage(u8),
    /// The port vanishes: every later read and write fails.
    Closed,
}

impl Fault {
    /// Spoils `reply` as this fault does; true when the port is to close.
    pub fn apply(self, reply: &mut Vec<u8>) -> bool {
        match self {
            Self::Silence => reply.clear(),
            Self::HalfReply => reply.truncate(reply.len() / 2),
            Self::DropLastByte => {
                reply.pop();
            }
            Self::Garbage(b) => reply.insert(0, b),
            Self::Closed => {
                reply.clear();
                return true;
            }
        }
        false
    }
}

/// A board that turns request bytes into reply bytes.
pub trait SimulatedBoard {
    /// Takes bytes from the line and returns the bytes the board answers.
    fn feed(&mut self, bytes: &[u8]) -> Vec<u8>;
    /// Advances time by `ms`, moving servos towards their targets.
    fn tick(&mut self, ms: u32);
}

/// A simulated Maestro: Compact and Pololu framing, optional CRC, 24 channels.
#[derive(Clone, Debug)]
pub struct MaestroSim {
    /// Device number answered to in the Pololu protocol.
    pub device: u8,
    /// Expect a CRC-7 byte after each command.
    pub crc: bool,
    /// Targets (quarter-µs); 0 = off.
    pub targets: [u16; 24],
    /// Positions (quarter-µs), moving towards the targets.
    pub positions: [u16; 24],
    /// Speed limits (quarter-µs per 10 ms; 0 = unlimited).
    pub speeds: [u16; 24],
    /// Acceleration limits (quarter-µs per 10 ms per 80 ms; 0 = unlimited): a moving servo's
    /// speed grows by this much every 80 ms, up to its speed limit (deceleration is not
    /// modelled: it stops at the target).
    pub accelerations: [u16; 24],
    /// Current speed of each servo (quarter-µs per 10 ms).
    velocities: [f64; 24],
    /// The error register.
    pub errors: u16,
    /// Home targets (quarter-µs).
    pub home: [u16; 24],
    pending: Vec<u8>,
}

impl MaestroSim {
    /// A board with every channel at 1500 µs, home at 1500 µs.
    pub fn new(device: u8, crc: bool) -> Self {
        Self {
            device,
            crc,
            targets: [6000; 24],
            positions: [6000; 24],
            speeds: [0; 24],
            accelerations: [0; 24],
            velocities: [0.0; 24],
            errors: 0,
            home: [6000; 24],
            pending: Vec::new(),
        }
    }

    /// A new target: reached at once when the channel has neither speed nor acceleration
    /// limits, else approached by `tick`.
    fn set_target(&mut self, c: usize, target: u16) {
        self.targets[c] = target;
        if self.speeds[c] == 0 && self.accelerations[c] == 0 {
            self.positions[c] = target;
        }
    }

    /// Bytes of data that follow a command byte (without device prefix and CRC).
    fn data_len(code: u8, pending: &[u8]) -> Option<usize> {
        Some(match code {
            0x84 | 0x87 | 0x89 => 3,
            0x90 => 1,
            0x93 | 0xA1 | 0xA2 => 0,
            0x9F => 2 + 2 * usize::from(*pending.first()?),
            _ => return None,
        })
    }

    fn execute(&mut self, code: u8, data: &[u8]) -> Vec<u8> {
        let word = |i: usize| u16::from(data[i]) | (u16::from(data[i + 1]) << 7);
        let channel_ok = |c: u8| usize::from(c) < 24;
        match code {
            0x84 | 0x87 | 0x89 if !channel_ok(data[0]) => self.errors |= 1 << 4,
            0x84 => self.set_target(usize::from(data[0]), word(1)),
            0x87 => self.speeds[usize::from(data[0])] = word(1),
            0x89 => self.accelerations[usize::from(data[0])] = word(1),
            0x9F => {
                let (n, first) = (usize::from(data[0]), usize::from(data[1]));
                if first + n > 24 {
                    self.errors |= 1 << 4;
                } else {
                    for k in 0..n {
                        self.set_target(first + k, word(2 + 2 * k));
                    }
                }
            }
            0x90 if channel_ok(data[0]) => {
                return self.positions[usize::from(data[0])].to_le_bytes().to_vec();
            }
            0x90 => self.errors |= 1 << 4,
            0x93 => return vec![u8::from(self.targets != self.positions)],
            0xA1 => {
                let e = self.errors;
                self.errors = 0;
                return e.to_le_bytes().to_vec();
            }
            0xA2 => {
                self.targets = self.home;
                self.positions = self.home;
            }
            _ => self.errors |= 1 << 4,
        }
        Vec::new()
    }
}

impl MaestroSim {
    /// Sets the protocol-error flag, as the firmware does for a byte it cannot place.
    fn protocol_error(&mut self) {
        self.errors |= 1 << 4;
    }

    /// Takes the next complete command from the pending bytes, as the firmware parses the
    /// stream: bytes may arrive in any chunking; a data byte (MSB clear) where a command
    /// byte is due is dropped with a protocol error; a command byte (MSB set) in the middle
    /// of a command abandons the partial one (protocol error) and starts anew, so a
    /// corrupted or truncated command never swallows the ones after it. `None` when the
    /// pending bytes end inside a command (wait for more).
    fn next_packet(&mut self) -> Option<(usize, u8, Vec<u8>)> {
        loop {
            while let Some(&b) = self.pending.first() {
                if b & 0x80 != 0 {
                    break;
                }
                self.pending.remove(0);
                self.protocol_error();
            }
            let first = *self.pending.first()?;
            // A command byte after the first byte cuts the partial command short.
            if let Some(j) = self.pending[1..].iter().position(|b| b & 0x80 != 0) {
                let j = j + 1;
                let complete = self.packet_len(first).is_some_and(|n| n <= j);
                if !complete {
                    self.pending.drain(..j);
                    self.protocol_error();
                    continue;
                }
            }
            let total = match self.packet_len(first) {
                Some(n) => n,
                None if self.known_prefix(first) => return None,
                None => {
                    self.pending.remove(0);
                    self.protocol_error();
                    continue;
                }
            };
            if self.pending.len() < total {
                return None;
            }
            let header = if first == 0xAA { 3 } else { 1 };
            let code = if first == 0xAA {
                self.pending[2] | 0x80
            } else {
                first
            };
            let packet: Vec<u8> = self.pending.drain(..total).collect();
            return Some((header, code, packet));
        }
    }

    /// True while the pending bytes could still become a command starting with `first`
    /// (its length is not known yet).
    fn known_prefix(&self, first: u8) -> bool {
        let p = &self.pending;
        match first {
            0xAA => p.len() < 3 || (p.len() == 3 && p[2] | 0x80 == 0x9F),
            0x9F => p.len() < 2,
            _ => false,
        }
    }

    /// The whole length of the command that starts the pending bytes (header, data, CRC),
    /// when it is known; `None` when more bytes are needed to tell, or the command is unknown.
    fn packet_len(&self, first: u8) -> Option<usize> {
        let (header, code) = if first == 0xAA {
            (3, *self.pending.get(2)? | 0x80)
        } else {
            (1, first)
        };
        let n = Self::data_len(code, &self.pending[header.min(self.pending.len())..])?;
        Some(header + n + usize::from(self.crc))
    }
}

impl SimulatedBoard for MaestroSim {
    fn feed(&mut self, bytes: &[u8]) -> Vec<u8> {
        let mut reply = Vec::new();
        self.pending.extend_from_slice(bytes);
        while let Some((header, code, packet)) = self.next_packet() {
            let total = packet.len();
            if self.crc && crc7(&packet[..total - 1]) != packet[total - 1] {
                self.errors |= 1 << 3;
                continue;
            }
            if header == 3 && packet[1] != self.device {
                continue;
            }
            let data = &packet[header..total - usize::from(self.crc)];
            reply.extend(self.execute(code, data));
        }
        reply
    }

    fn tick(&mut self, ms: u32) {
        let ms = f64::from(ms);
        for c in 0..24 {
            let (p, t) = (f64::from(self.positions[c]), f64::from(self.targets[c]));
            if p == t {
                self.velocities[c] = 0.0;
                continue;
            }
            let limit = match self.speeds[c] {
                0 => f64::INFINITY,
                s => f64::from(s),
            };
            self.velocities[c] = match self.accelerations[c] {
                0 => limit,
                a => (self.velocities[c] + f64::from(a) * ms / 80.0).min(limit),
            };
            let step = (self.velocities[c] * ms / 10.0).floor();
            if (t - p).abs() <= step {
                self.positions[c] = self.targets[c];
                self.velocities[c] = 0.0;
            } else {
                self.positions[c] = (p + step.copysign(t - p)) as u16;
            }
        }
    }
}

/// A simulated SSC-32: group moves with time, `Q` and `QP` queries, 32 channels.
#[derive(Clone, Debug)]
pub struct Ssc32Sim {
    /// Targets (µs).
    pub targets: [u16; 32],
    /// Positions (µs).
    pub positions: [u16; 32],
    /// Time left of the current move (ms).
    pub remaining_ms: u32,
    line: Vec<u8>,
}

impl Default for Ssc32Sim {
    fn default() -> Self {
        Self {
            targets: [1500; 32],
            positions: [1500; 32],
            remaining_ms: 0,
            line: Vec::new(),
        }
    }
}

impl Ssc32Sim {
    fn run(&mut self, line: &str) -> Vec<u8> {
        if line == "Q" {
            return vec![if self.remaining_ms > 0 { b'+' } else { b'.' }];
        }
        if line.starts_with("QP") {
            return line
                .split("QP")
                .filter(|c| !c.is_empty())
                .filter_map(|c| c.parse::<usize>().ok())
                .filter(|&c| c < 32)
                .map(|c| (self.positions[c] / 10) as u8)
                .collect();
        }
        let mut time = None;
        let mut moves = Vec::new();
        for part in line.split('#').filter(|p| !p.is_empty()) {
            let (part, t) = match part.split_once('T') {
                Some((p, t)) => (p, t.parse::<u32>().ok()),
                None => (part, None),
            };
            time = time.or(t);
            let Some((ch, rest)) = part.split_once('P') else {
                continue;
            };
            let pulse = rest.split('S').next().and_then(|p| p.parse::<u16>().ok());
            if let (Ok(ch), Some(p)) = (ch.parse::<usize>(), pulse)
                && ch < 32
                && (500..=2500).contains(&p)
            {
                moves.push((ch, p));
            }
        }
        for (ch, p) in moves {
            self.targets[ch] = p;
        }
        self.remaining_ms = time.unwrap_or(0);
        if self.remaining_ms == 0 {
            self.positions = self.targets;
        }
        Vec::new()
    }
}

impl SimulatedBoard for Ssc32Sim {
    fn feed(&mut self, bytes: &[u8]) -> Vec<u8> {
        let mut reply = Vec::new();
        for &b in bytes {
            if b == b'\r' {
                let line = String::from_utf8_lossy(&core::mem::take(&mut self.line)).into_owned();
                reply.extend(self.run(&line));
            } else if self.line.len() < 4096 {
                self.line.push(b);
            }
        }
        reply
    }

    fn tick(&mut self, ms: u32) {
        if self.remaining_ms <= ms {
            self.remaining_ms = 0;
            self.positions = self.targets;
            return;
        }
        let left = f64::from(self.remaining_ms);
        for c in 0..32 {
            let (p, t) = (f64::from(self.positions[c]), f64::from(self.targets[c]));
            self.positions[c] = (p + (t - p) * f64::from(ms) / left).round() as u16;
        }
        self.remaining_ms -= ms;
    }
}

/// An in-memory link to a simulated board: what is written is fed to the board, its answer is
/// what reads return; an empty answer reads as a timeout. Faults apply to the next reply.
pub struct SimLink<B: SimulatedBoard> {
    /// The board.
    pub board: B,
    /// Faults to inject, one per reply, in order.
    pub faults: VecDeque<Fault>,
    /// Every byte written, for tests.
    pub written: Vec<u8>,
    inbox: VecDeque<u8>,
    closed: bool,
}

impl<B: SimulatedBoard> SimLink<B> {
    /// A link to `board` with no faults.
    pub fn new(board: B) -> Self {
        Self {
            board,
            faults: VecDeque::new(),
            written: Vec::new(),
            inbox: VecDeque::new(),
            closed: false,
        }
    }
}

fn closed() -> io::Error {
    io::Error::new(io::ErrorKind::BrokenPipe, "port closed")
}

impl<B: SimulatedBoard> Write for SimLink<B> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.closed {
            return Err(closed());
        }
        self.written.extend_from_slice(buf);
        let mut reply = self.board.feed(buf);
        if !reply.is_empty()
            && let Some(fault) = self.faults.pop_front()
        {
            self.closed = fault.apply(&mut reply);
        }
        self.inbox.extend(reply);
        Ok(buf.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

impl<B: SimulatedBoard> Read for SimLink<B> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        if self.closed {
            return Err(closed());
        }
        if self.inbox.is_empty() {
            return Err(io::Error::new(io::ErrorKind::TimedOut, "no reply"));
        }
        let n = buf.len().min(self.inbox.len());
        for (b, v) in buf.iter_mut().zip(self.inbox.drain(..n)) {
            *b = v;
        }
        Ok(n)
    }
}

impl<B: SimulatedBoard> Transport for SimLink<B> {
    fn clear_input(&mut self) -> io::Result<()> {
        if self.closed {
            return Err(closed());
        }
        self.inbox.clear();
        Ok(())
    }

    fn pending_input(&mut self) -> io::Result<usize> {
        Ok(self.inbox.len())
    }
}

/// Serves `board` on `port` (the master side of a pseudo-terminal, or any port) until `stop`
/// is raised: reads what arrives, answers, and advances the board's clock by the time that
/// passed. The port's read timeout sets how often `stop` is checked. `fault` is asked before
/// each reply and may spoil it; [`Fault::Closed`] ends serving (the port closes).
pub fn serve<B: SimulatedBoard, P: Read + Write>(
    mut board: B,
    port: &mut P,
    stop: &std::sync::atomic::AtomicBool,
    mut fault: impl FnMut() -> Option<Fault>,
) -> io::Result<B> {
    let mut buf = [0u8; 256];
    let mut last = std::time::Instant::now();
    while !stop.load(std::sync::atomic::Ordering::SeqCst) {
        let n = match port.read(&mut buf) {
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut
                        | io::ErrorKind::WouldBlock
                        | io::ErrorKind::Interrupted
                ) =>
            {
                0
            }
            // No client on the other side of a pseudo-terminal (yet, or any more): wait.
            Err(e) if is_hang_up(&e) => {
                std::thread::sleep(std::time::Duration::from_millis(5));
                0
            }
            Err(e) => return Err(e),
        };
        let elapsed = last.elapsed();
        if elapsed.as_millis() > 0 {
            board.tick(u32::try_from(elapsed.as_millis()).unwrap_or(u32::MAX));
            last = std::time::Instant::now();
        }
        if n > 0 {
            let mut reply = board.feed(&buf[..n]);
            if !reply.is_empty()
                && let Some(f) = fault()
                && f.apply(&mut reply)
            {
                return Ok(board);
            }
            if !reply.is_empty() {
                match port.write_all(&reply).and_then(|()| port.flush()) {
                    Err(e) if is_hang_up(&e) => {}
                    other => other?,
                }
            }
        }
    }
    Ok(board)
}

/// A pseudo-terminal whose other side is closed answers EIO or a broken pipe.
fn is_hang_up(e: &io::Error) -> bool {
    e.kind() == io::ErrorKind::BrokenPipe || e.raw_os_error() == Some(5)
}
