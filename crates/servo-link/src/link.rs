//! The byte link to a board, and the exchange of one command with bounded retries.

use std::io::{self, Read, Write};

use crate::{Error, Result};

/// A link to a board: bytes out, bytes in with a deadline (the read timeout), and a way to
/// drop stale input so that every exchange starts in sync.
pub trait Transport: Read + Write {
    /// Discards whatever has arrived and not been read.
    fn clear_input(&mut self) -> io::Result<()>;

    /// Bytes that have arrived and not been read yet.
    fn pending_input(&mut self) -> io::Result<usize>;
}

impl Transport for Box<dyn serialport::SerialPort> {
    fn clear_input(&mut self) -> io::Result<()> {
        self.clear(serialport::ClearBuffer::Input)
            .map_err(io::Error::from)
    }

    fn pending_input(&mut self) -> io::Result<usize> {
        Ok(self.bytes_to_read().map_err(io::Error::from)? as usize)
    }
}

#[cfg(unix)]
impl Transport for serialport::TTYPort {
    fn clear_input(&mut self) -> io::Result<()> {
        serialport::SerialPort::clear(self, serialport::ClearBuffer::Input).map_err(io::Error::from)
    }

    fn pending_input(&mut self) -> io::Result<usize> {
        Ok(serialport::SerialPort::bytes_to_read(self).map_err(io::Error::from)? as usize)
    }
}

/// Opens a serial port with a read timeout (ms): 8 data bits, no parity, 1 stop bit.
pub fn open(path: &str, baud: u32, timeout_ms: u64) -> Result<Box<dyn serialport::SerialPort>> {
    serialport::new(path, baud)
        .timeout(std::time::Duration::from_millis(timeout_ms))
        .open()
        .map_err(|e| Error::Io {
            kind: io::Error::from(e.clone()).kind(),
            message: format!("{path}: {e}"),
        })
}

/// Sends `request` and reads exactly `reply_len` bytes. A timeout, a short reply or a port
/// error is an error; the input is cleared first so a late reply to an earlier command cannot
/// be mistaken for this one. Retries `retries` more times when `repeat_safe`.
pub fn exchange<T: Transport>(
    link: &mut T,
    request: &[u8],
    reply_len: usize,
    repeat_safe: bool,
    retries: u32,
) -> Result<Vec<u8>> {
    let attempts = if repeat_safe { retries + 1 } else { 1 };
    let mut last = Error::Timeout {
        expected: reply_len,
        got: 0,
    };
    for _ in 0..attempts {
        match exchange_once(link, request, reply_len) {
            Ok(reply) => return Ok(reply),
            Err(e @ Error::Io { kind, .. })
                if !matches!(kind, io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock) =>
            {
                return Err(e);
            }
            Err(e) => last = e,
        }
    }
    Err(last)
}

fn exchange_once<T: Transport>(link: &mut T, request: &[u8], reply_len: usize) -> Result<Vec<u8>> {
    link.clear_input()?;
    link.write_all(request)?;
    link.flush()?;
    let mut reply = vec![0; reply_len];
    let mut got = 0;
    while got < reply_len {
        match link.read(&mut reply[got..]) {
            Ok(0) => {
                return Err(Error::ShortReply {
                    expected: reply_len,
                    got,
                });
            }
            Ok(n) => got += n,
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock
                ) =>
            {
                return Err(if got == 0 {
                    Error::Timeout {
                        expected: reply_len,
                        got,
                    }
                } else {
                    Error::ShortReply {
                        expected: reply_len,
                        got,
                    }
                });
            }
            Err(e) if e.kind() == io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e.into()),
        }
    }
    // More than the reply arrived: the line is out of step (noise, or a late answer), so the
    // bytes read cannot be trusted.
    if reply_len > 0 && link.pending_input()? > 0 {
        return Err(Error::Garbage { byte: reply[0] });
    }
    Ok(reply)
}
