//! SLCAN (LAWICEL ASCII) over a byte stream as a [`Bus`]: a USB-CAN adapter on a serial
//! device (CANable, USBtin, Lawicel CANUSB: `/dev/ttyACM0`, `COM3`), or a firmware image under
//! QEMU whose UART is a Unix or TCP socket.
//!
//! Frames travel as [`protocol::slcan`] lines (`t1108…\r`); the codec is the `no_std` one the
//! firmware uses. [`SlcanBus::open`] connects, closes the channel, sets 1 Mbit/s and opens it
//! (`C\r`, `S8\r`, `O\r`); dropping the bus closes the channel (`C\r`). An adapter's answers
//! (`\r`, `z\r`, the BELL) are consumed and counted ([`SlcanBus::answers`]), never handed out
//! as frames; a line that is not valid SLCAN is returned once as [`SlcanBusError::Line`]
//! (the caller counts it) and the stream goes on with the next line.
//!
//! Targets ([`Target::parse`], the part after `slcan:` of `--can`):
//!
//! | target | stream |
//! |---|---|
//! | `tcp:HOST:PORT` | TCP (any OS), e.g. QEMU `-serial tcp::PORT,server=on` |
//! | `unix:PATH` | Unix socket (Unix only), e.g. QEMU `-serial unix:PATH,server=on` |
//! | `PATH` or `PATH@BAUD` | a serial device (`serialport`, any OS; default 115 200 baud, which USB CDC adapters ignore); on Unix a `PATH` that is a socket is connected as one |
//!
//! Like a real bus it is broadcast between two nodes: every frame sent reaches the other side,
//! the sender never hears itself.

use super::Bus;
use protocol::{
    ClassicFrame,
    slcan::{self, Bitrate, Decoder, LINE_BUF_LEN, Line, SlcanError},
};
use std::{
    collections::VecDeque,
    io::{self, Read, Write},
    net::TcpStream,
    time::{Duration, Instant},
};

/// Why an SLCAN operation failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SlcanBusError {
    /// The target text is not one of the forms of [`Target::parse`].
    #[error("slcan target {target:?}: {reason}")]
    BadTarget {
        /// The text given.
        target: String,
        /// What is wrong with it.
        reason: &'static str,
    },
    /// The stream could not be opened.
    #[error("opening slcan target {target}: {source}")]
    Open {
        /// The target.
        target: String,
        /// The OS error.
        source: io::Error,
    },
    /// A received line is not valid SLCAN (dropped; the next line is read normally).
    #[error(transparent)]
    Line(#[from] SlcanError),
    /// The other side did not answer the set-up commands (`C`, `S8`, `O`) in time.
    #[error(
        "slcan target {target}: no answer to C, S8, O within {waited:?} (not an SLCAN adapter?)"
    )]
    NoAnswer {
        /// The target.
        target: String,
        /// How long it waited.
        waited: Duration,
    },
    /// The other side closed the stream.
    #[error("slcan stream closed by the other side")]
    Closed,
    /// Another I/O error of the stream.
    #[error("slcan stream: {0}")]
    Io(#[from] io::Error),
}

impl embedded_can::Error for SlcanBusError {
    fn kind(&self) -> embedded_can::ErrorKind {
        embedded_can::ErrorKind::Other
    }
}

/// Where the SLCAN byte stream is.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Target {
    /// A TCP endpoint, `HOST:PORT`.
    Tcp(String),
    /// A Unix socket path.
    Unix(std::path::PathBuf),
    /// A serial device and its baud rate.
    Serial {
        /// The device (`/dev/ttyACM0`, `COM3`).
        path: String,
        /// Baud rate, bit/s.
        baud: u32,
    },
}

/// The default baud rate of a serial device (USB CDC adapters ignore it).
pub const DEFAULT_BAUD: u32 = 115_200;

impl Target {
    /// Parses `tcp:HOST:PORT`, `unix:PATH`, `PATH` or `PATH@BAUD` (see the module docs).
    ///
    /// # Errors
    /// [`SlcanBusError::BadTarget`] for an empty text, a TCP target without port, `unix:` on a
    /// system without Unix sockets or a baud rate that is not a positive integer.
    pub fn parse(text: &str) -> Result<Self, SlcanBusError> {
        let bad = |reason| SlcanBusError::BadTarget {
            target: text.to_string(),
            reason,
        };
        if let Some(addr) = text.strip_prefix("tcp:") {
            return match addr.rsplit_once(':') {
                Some((_, port)) if port.parse::<u16>().is_ok() => Ok(Self::Tcp(addr.to_string())),
                _ => Err(bad("expected tcp:HOST:PORT")),
            };
        }
        if let Some(path) = text.strip_prefix("unix:") {
            if !cfg!(unix) {
                return Err(bad("Unix sockets need a Unix system; use tcp:HOST:PORT"));
            }
            if path.is_empty() {
                return Err(bad("expected unix:PATH"));
            }
            return Ok(Self::Unix(path.into()));
        }
        let (path, baud) = match text.rsplit_once('@') {
            Some((path, baud)) => (
                path,
                baud.parse::<u32>()
                    .ok()
                    .filter(|&b| b > 0)
                    .ok_or_else(|| bad("the baud rate after @ must be a positive integer"))?,
            ),
            None => (text, DEFAULT_BAUD),
        };
        if path.is_empty() {
            return Err(bad("expected tcp:HOST:PORT, unix:PATH or a serial device"));
        }
        #[cfg(unix)]
        {
            use std::os::unix::fs::FileTypeExt;
            if std::fs::metadata(path).is_ok_and(|m| m.file_type().is_socket()) {
                return Ok(Self::Unix(path.into()));
            }
        }
        Ok(Self::Serial {
            path: path.to_string(),
            baud,
        })
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Tcp(addr) => write!(f, "tcp:{addr}"),
            Self::Unix(path) => write!(f, "unix:{}", path.display()),
            Self::Serial { path, baud } => write!(f, "{path}@{baud}"),
        }
    }
}

/// A byte stream with reads that wait at most a given time.
pub trait ByteStream: Read + Write + Send {
    /// Reads what is available into `buf`, waiting up to `timeout` for the first byte
    /// (zero: do not wait). `Ok(0)` when nothing arrived in time.
    ///
    /// # Errors
    /// [`SlcanBusError::Closed`] at the end of the stream, [`SlcanBusError::Io`] otherwise.
    fn read_within(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, SlcanBusError>;
}

/// A socket's read with a timeout: non-blocking for zero, else a blocking read with
/// `SO_RCVTIMEO`. `set` switches the socket's mode and timeout.
fn socket_read(
    stream: &mut impl Read,
    buf: &mut [u8],
    timeout: Duration,
    set: &mut dyn FnMut(Option<Duration>) -> io::Result<()>,
) -> Result<usize, SlcanBusError> {
    set(if timeout.is_zero() {
        None
    } else {
        Some(timeout)
    })?;
    match stream.read(buf) {
        Ok(0) => Err(SlcanBusError::Closed),
        Ok(n) => Ok(n),
        Err(e)
            if matches!(
                e.kind(),
                io::ErrorKind::WouldBlock | io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
            ) =>
        {
            Ok(0)
        }
        Err(e) => Err(SlcanBusError::Io(e)),
    }
}

/// The mode a socket was last set to (saves two system calls per read when it is unchanged).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum SocketMode {
    Unset,
    NonBlocking,
    Timeout(Duration),
}

/// A TCP or Unix socket with its current read mode.
#[derive(Debug)]
struct Socket<S> {
    stream: S,
    mode: SocketMode,
}

macro_rules! socket_stream {
    ($t:ty) => {
        impl Read for Socket<$t> {
            fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
                self.stream.read(buf)
            }
        }
        impl Write for Socket<$t> {
            fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
                // Writes block (a line is short; a full peer buffer waits, it does not fail).
                if self.mode == SocketMode::NonBlocking {
                    self.stream.set_nonblocking(false)?;
                    self.mode = SocketMode::Unset;
                }
                self.stream.write(buf)
            }
            fn flush(&mut self) -> io::Result<()> {
                self.stream.flush()
            }
        }
        impl ByteStream for Socket<$t> {
            fn read_within(
                &mut self,
                buf: &mut [u8],
                timeout: Duration,
            ) -> Result<usize, SlcanBusError> {
                let Self { stream, mode } = self;
                let mut set = |t: Option<Duration>| -> io::Result<()> {
                    let want = t.map_or(SocketMode::NonBlocking, SocketMode::Timeout);
                    if *mode != want {
                        stream.set_nonblocking(t.is_none())?;
                        if t.is_some() {
                            stream.set_read_timeout(t)?;
                        }
                        *mode = want;
                    }
                    Ok(())
                };
                let mut s = &*stream;
                socket_read(&mut s, buf, timeout, &mut set)
            }
        }
    };
}

socket_stream!(TcpStream);
#[cfg(unix)]
socket_stream!(std::os::unix::net::UnixStream);

/// A serial device (`serialport`).
struct Serial(Box<dyn serialport::SerialPort>);

impl Read for Serial {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        self.0.read(buf)
    }
}

impl Write for Serial {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.0.flush()
    }
}

impl ByteStream for Serial {
    fn read_within(&mut self, buf: &mut [u8], timeout: Duration) -> Result<usize, SlcanBusError> {
        if timeout.is_zero() {
            let pending = self
                .0
                .bytes_to_read()
                .map_err(|e| SlcanBusError::Io(e.into()))?;
            if pending == 0 {
                return Ok(0);
            }
        }
        self.0
            .set_timeout(timeout.max(Duration::from_micros(1)))
            .map_err(|e| SlcanBusError::Io(e.into()))?;
        match self.0.read(buf) {
            Ok(n) => Ok(n),
            Err(e)
                if matches!(
                    e.kind(),
                    io::ErrorKind::TimedOut | io::ErrorKind::Interrupted
                ) =>
            {
                Ok(0)
            }
            Err(e) => Err(SlcanBusError::Io(e)),
        }
    }
}

/// Answers of the adapter seen so far (none of them is a frame).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Answers {
    /// `\r`: a command accepted.
    pub ok: u64,
    /// `z` / `Z`: a transmitted frame acknowledged.
    pub transmitted: u64,
    /// BELL: a command refused.
    pub refused: u64,
    /// Other lines that are valid SLCAN but not frames (commands echoed, status).
    pub other: u64,
}

/// An SLCAN endpoint over a byte stream.
pub struct SlcanBus {
    stream: Box<dyn ByteStream>,
    target: String,
    decoder: Decoder,
    pending: VecDeque<Result<ClassicFrame, SlcanError>>,
    answers: Answers,
}

impl std::fmt::Debug for SlcanBus {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SlcanBus")
            .field("target", &self.target)
            .field("answers", &self.answers)
            .finish_non_exhaustive()
    }
}

impl SlcanBus {
    /// Connects to `target` (retrying for up to `connect_timeout` while it does not exist or
    /// refuses: a QEMU that is still starting), then closes the channel, sets 1 Mbit/s and
    /// opens it.
    ///
    /// # Errors
    /// [`SlcanBusError::Open`] when the stream cannot be opened in time,
    /// [`SlcanBusError::Io`] when the set-up lines cannot be written.
    pub fn open(target: &Target, connect_timeout: Duration) -> Result<Self, SlcanBusError> {
        let deadline = Instant::now() + connect_timeout;
        let stream = loop {
            match Self::connect(target) {
                Ok(s) => break s,
                Err(source)
                    if Instant::now() < deadline
                        && matches!(
                            source.kind(),
                            io::ErrorKind::NotFound | io::ErrorKind::ConnectionRefused
                        ) =>
                {
                    std::thread::sleep(Duration::from_millis(20));
                }
                Err(source) => {
                    return Err(SlcanBusError::Open {
                        target: target.to_string(),
                        source,
                    });
                }
            }
        };
        let left = deadline.saturating_duration_since(Instant::now());
        Self::over(
            stream,
            &target.to_string(),
            left.max(Duration::from_secs(1)),
        )
    }

    /// An endpoint over an already open stream (tests, custom transports): sends the set-up
    /// lines like [`SlcanBus::open`] and waits up to `answer_timeout` for the three answers
    /// (`\r` or BELL each), so the other side is known to be up before the first frame (a
    /// firmware image still booting would otherwise answer the first measurement late).
    ///
    /// # Errors
    /// [`SlcanBusError::Io`] when the set-up lines cannot be written,
    /// [`SlcanBusError::NoAnswer`] when the answers do not come in time.
    pub fn over(
        stream: Box<dyn ByteStream>,
        name: &str,
        answer_timeout: Duration,
    ) -> Result<Self, SlcanBusError> {
        let mut bus = Self {
            stream,
            target: name.to_string(),
            decoder: Decoder::new(),
            pending: VecDeque::new(),
            answers: Answers::default(),
        };
        let setup = [Line::Close, Line::Bitrate(Bitrate::MBIT_1), Line::Open];
        for line in &setup {
            bus.write_line(line)?;
        }
        let deadline = Instant::now() + answer_timeout;
        let answered = |a: Answers| a.ok + a.refused >= setup.len() as u64;
        while !answered(bus.answers) {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() {
                return Err(SlcanBusError::NoAnswer {
                    target: name.to_string(),
                    waited: answer_timeout,
                });
            }
            bus.fill(left)?;
        }
        Ok(bus)
    }

    fn connect(target: &Target) -> io::Result<Box<dyn ByteStream>> {
        Ok(match target {
            Target::Tcp(addr) => {
                let stream = TcpStream::connect(addr)?;
                // One short line per frame: send it now, not after Nagle's delay.
                stream.set_nodelay(true)?;
                Box::new(Socket {
                    stream,
                    mode: SocketMode::Unset,
                })
            }
            #[cfg(unix)]
            Target::Unix(path) => Box::new(Socket {
                stream: std::os::unix::net::UnixStream::connect(path)?,
                mode: SocketMode::Unset,
            }),
            #[cfg(not(unix))]
            Target::Unix(_) => return Err(io::Error::from(io::ErrorKind::Unsupported)),
            Target::Serial { path, baud } => Box::new(Serial(
                serialport::new(path, *baud)
                    .timeout(Duration::from_millis(10))
                    .open()
                    .map_err(io::Error::from)?,
            )),
        })
    }

    /// The target's name.
    pub fn target(&self) -> &str {
        &self.target
    }

    /// The adapter's answers so far.
    pub fn answers(&self) -> Answers {
        self.answers
    }

    fn write_line(&mut self, line: &Line) -> Result<(), SlcanBusError> {
        let mut buf = [0u8; LINE_BUF_LEN];
        let n = slcan::encode(line, &mut buf);
        self.stream.write_all(buf.get(..n).unwrap_or(&[]))?;
        Ok(())
    }

    /// Reads once (waiting up to `timeout`) and decodes what arrived into `pending`.
    fn fill(&mut self, timeout: Duration) -> Result<(), SlcanBusError> {
        let mut buf = [0u8; 512];
        let n = self.stream.read_within(&mut buf, timeout)?;
        for &byte in buf.get(..n).unwrap_or(&[]) {
            match self.decoder.push(byte) {
                None => {}
                Some(Ok(Line::Frame(f) | Line::TimedFrame { frame: f, .. })) => {
                    self.pending.push_back(Ok(f));
                }
                Some(Ok(Line::Ok)) => self.answers.ok += 1,
                Some(Ok(Line::Transmitted(_))) => self.answers.transmitted += 1,
                Some(Ok(Line::Refused)) => self.answers.refused += 1,
                Some(Ok(_)) => self.answers.other += 1,
                Some(Err(e)) => self.pending.push_back(Err(e)),
            }
        }
        Ok(())
    }

    fn pop(&mut self) -> Option<Result<Option<ClassicFrame>, SlcanBusError>> {
        self.pending
            .pop_front()
            .map(|r| r.map(Some).map_err(SlcanBusError::Line))
    }
}

impl Bus for SlcanBus {
    type Frame = ClassicFrame;
    type Error = SlcanBusError;

    fn send(&mut self, frame: &ClassicFrame) -> Result<(), SlcanBusError> {
        self.write_line(&Line::Frame(*frame))
    }

    fn try_receive(&mut self) -> Result<Option<ClassicFrame>, SlcanBusError> {
        if let Some(r) = self.pop() {
            return r;
        }
        self.fill(Duration::ZERO)?;
        self.pop().unwrap_or(Ok(None))
    }

    fn receive_timeout(
        &mut self,
        timeout: Duration,
    ) -> Result<Option<ClassicFrame>, SlcanBusError> {
        let deadline = Instant::now().checked_add(timeout);
        loop {
            if let Some(r) = self.pop() {
                return r;
            }
            let left = deadline.map_or(Duration::from_secs(3600), |d| {
                d.saturating_duration_since(Instant::now())
            });
            if left.is_zero() {
                return self.try_receive();
            }
            self.fill(left)?;
        }
    }
}

/// How long dropping a bus waits for the answer to its closing `C`.
const CLOSE_ANSWER_TIMEOUT: Duration = Duration::from_secs(2);

impl Drop for SlcanBus {
    fn drop(&mut self) {
        // Best effort: the channel closes with the stream anyway. The answer to `C` is waited
        // for (up to CLOSE_ANSWER_TIMEOUT) so the other side has read the line before the
        // stream goes: a QEMU UART whose socket closes under an unsent answer stalls.
        let before = self.answers.ok + self.answers.refused;
        if self.write_line(&Line::Close).is_err() || self.stream.flush().is_err() {
            return;
        }
        let deadline = Instant::now() + CLOSE_ANSWER_TIMEOUT;
        while self.answers.ok + self.answers.refused == before {
            let left = deadline.saturating_duration_since(Instant::now());
            if left.is_zero() || self.fill(left).is_err() {
                return;
            }
        }
    }
}
