//! Parser and writer for can-utils `candump -L` log lines (the format `canplayer` replays).
//!
//! ```text
//! (1700000000.123456) vcan0 110#0102030405060708     classic data frame, 11-bit id
//! (1700000000.123456) vcan0 12345678#01               29-bit id (8 hex digits)
//! (1700000000.123456) vcan0 110#R                     remote frame (optionally #R<dlc>)
//! (1700000000.123456) vcan0 110##10102030405060708   CAN FD: flags nibble, then data
//! ```
//!
//! [`parse_line`] reads a line, [`format_line`] writes one exactly as `candump -L` does
//! (seconds zero-padded to 10 digits, 6 microsecond digits, upper-case hex).
//!
//! Hand-written: the format is three space-separated fields and no crate on the registry
//! parses it without pulling in a SocketCAN stack.

use std::{fmt, string::String, vec::Vec};

use embedded_can::{ExtendedId, Frame, Id, StandardId};

/// The frame format of a log line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum FrameKind {
    /// A classic data frame.
    Data,
    /// A remote (RTR) frame with the requested length code, if the line gave one.
    Remote {
        /// The DLC after `R`, if present.
        dlc: Option<u8>,
    },
    /// A CAN FD frame with its flags nibble (bit 0 BRS, bit 1 ESI).
    Fd {
        /// The FD flags.
        flags: u8,
    },
}

/// One parsed log line.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogFrame {
    /// The timestamp exactly as logged, without the parentheses (seconds.microseconds).
    pub timestamp: String,
    /// The interface name (`vcan0`, `can1`, ...).
    pub interface: String,
    /// The identifier: 3 hex digits give a standard id, 8 hex digits an extended one.
    pub id: Id,
    /// Data frame, remote frame or FD frame.
    pub kind: FrameKind,
    /// The payload (empty for remote frames).
    pub data: Vec<u8>,
}

impl LogFrame {
    /// The identifier as raw number (11 or 29 bits).
    #[must_use]
    pub fn raw_id(&self) -> u32 {
        match self.id {
            Id::Standard(id) => u32::from(id.as_raw()),
            Id::Extended(id) => id.as_raw(),
        }
    }

    /// The identifier as candump prints it (3 or 8 upper-case hex digits).
    #[must_use]
    pub fn id_text(&self) -> String {
        match self.id {
            Id::Standard(id) => std::format!("{:03X}", id.as_raw()),
            Id::Extended(id) => std::format!("{:08X}", id.as_raw()),
        }
    }
}

/// Why a line is not a `candump -L` line.
#[derive(Debug, Clone, PartialEq, Eq)]
#[non_exhaustive]
pub enum ParseError {
    /// The line does not have the three fields `(timestamp) interface frame`.
    MissingField(&'static str),
    /// The timestamp is not `(digits.digits)`.
    BadTimestamp,
    /// The frame field has no `#`.
    MissingHash,
    /// The id is not 3 or 8 hex digits, or exceeds 11 / 29 bits.
    BadId,
    /// The payload is not an even number of hex digits.
    BadData,
    /// The payload is longer than 8 (classic) or 64 (FD) bytes.
    TooLong {
        /// Bytes in the line.
        len: usize,
        /// The limit of the frame format.
        max: usize,
    },
}

impl fmt::Display for ParseError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::MissingField(name) => write!(f, "missing field: {name}"),
            Self::BadTimestamp => write!(f, "timestamp is not (seconds.fraction)"),
            Self::MissingHash => write!(f, "frame has no '#'"),
            Self::BadId => write!(f, "id is not 3 (11-bit) or 8 (29-bit) hex digits"),
            Self::BadData => write!(f, "payload is not an even number of hex digits"),
            Self::TooLong { len, max } => write!(f, "payload of {len} bytes exceeds {max}"),
        }
    }
}

impl std::error::Error for ParseError {}

fn parse_hex_bytes(text: &str) -> Result<Vec<u8>, ParseError> {
    // candump -L never separates bytes; `.` separators (cansend syntax) are accepted too.
    let digits: Vec<u8> = text.bytes().filter(|&b| b != b'.').collect();
    if !digits.len().is_multiple_of(2) {
        return Err(ParseError::BadData);
    }
    digits
        .chunks_exact(2)
        .map(|pair| {
            let s = std::str::from_utf8(pair).map_err(|_| ParseError::BadData)?;
            u8::from_str_radix(s, 16).map_err(|_| ParseError::BadData)
        })
        .collect()
}

fn parse_id(text: &str) -> Result<Id, ParseError> {
    if !text.bytes().all(|b| b.is_ascii_hexdigit()) {
        return Err(ParseError::BadId);
    }
    let raw = u32::from_str_radix(text, 16).map_err(|_| ParseError::BadId)?;
    match text.len() {
        3 => u16::try_from(raw)
            .ok()
            .and_then(StandardId::new)
            .map(Id::Standard)
            .ok_or(ParseError::BadId),
        8 => ExtendedId::new(raw)
            .map(Id::Extended)
            .ok_or(ParseError::BadId),
        _ => Err(ParseError::BadId),
    }
}

fn valid_timestamp(ts: &str) -> bool {
    let mut parts = ts.splitn(2, '.');
    let secs = parts.next().unwrap_or("");
    let frac = parts.next().unwrap_or("");
    !secs.is_empty()
        && !frac.is_empty()
        && secs.bytes().all(|b| b.is_ascii_digit())
        && frac.bytes().all(|b| b.is_ascii_digit())
}

/// Parse one `candump -L` line (surrounding white space is ignored).
///
/// # Errors
/// [`ParseError`] naming what is wrong.
///
/// ```
/// use protocol::candump::{FrameKind, parse_line};
/// let f = parse_line("(1700000000.123456) vcan0 110#0102030405060708").unwrap();
/// assert_eq!((f.interface.as_str(), f.raw_id(), f.kind), ("vcan0", 0x110, FrameKind::Data));
/// assert_eq!(f.data, [1, 2, 3, 4, 5, 6, 7, 8]);
/// ```
pub fn parse_line(line: &str) -> Result<LogFrame, ParseError> {
    let mut fields = line.split_whitespace();
    let ts = fields.next().ok_or(ParseError::MissingField("timestamp"))?;
    let interface = fields.next().ok_or(ParseError::MissingField("interface"))?;
    let frame = fields.next().ok_or(ParseError::MissingField("frame"))?;
    let timestamp = ts
        .strip_prefix('(')
        .and_then(|t| t.strip_suffix(')'))
        .filter(|t| valid_timestamp(t))
        .ok_or(ParseError::BadTimestamp)?;
    let (id_text, rest) = frame.split_once('#').ok_or(ParseError::MissingHash)?;
    let id = parse_id(id_text)?;
    let (kind, data) = if let Some(fd) = rest.strip_prefix('#') {
        let mut chars = fd.chars();
        let flags = chars
            .next()
            .and_then(|c| c.to_digit(16))
            .and_then(|d| u8::try_from(d).ok())
            .ok_or(ParseError::BadData)?;
        let data = parse_hex_bytes(chars.as_str())?;
        if data.len() > 64 {
            return Err(ParseError::TooLong {
                len: data.len(),
                max: 64,
            });
        }
        (FrameKind::Fd { flags }, data)
    } else if let Some(r) = rest.strip_prefix('R') {
        let dlc = match r {
            "" => None,
            d => Some(
                d.parse::<u8>()
                    .ok()
                    .filter(|&d| d <= 8)
                    .ok_or(ParseError::BadData)?,
            ),
        };
        (FrameKind::Remote { dlc }, Vec::new())
    } else {
        // `_<dlc>` suffix: a raw DLC 9..=15 of an 8-byte classic frame (len8_dlc); ignored.
        let payload = match rest.split_once('_') {
            Some((p, dlc)) if dlc.len() == 1 && dlc.bytes().all(|b| b.is_ascii_hexdigit()) => p,
            Some(_) => return Err(ParseError::BadData),
            None => rest,
        };
        let data = parse_hex_bytes(payload)?;
        if data.len() > 8 {
            return Err(ParseError::TooLong {
                len: data.len(),
                max: 8,
            });
        }
        (FrameKind::Data, data)
    };
    Ok(LogFrame {
        timestamp: String::from(timestamp),
        interface: String::from(interface),
        id,
        kind,
        data,
    })
}

/// One `candump -L` line (without newline) for a classic `frame` seen on `interface` at
/// `timestamp_us` microseconds since the Unix epoch, formatted as can-utils does:
/// `(%010u.%06u) IFACE ID#DATA`, the id as 3 (standard) or 8 (extended) upper-case hex
/// digits, a remote frame as `ID#R` followed by its length when it is not 0.
/// [`parse_line`] reads it back.
///
/// ```
/// use embedded_can::{Frame as _, StandardId};
/// use protocol::{ClassicFrame, candump::{format_line, parse_line}};
/// let f = ClassicFrame::new(StandardId::new(0x110).unwrap(), &[0x01, 0xAB]).unwrap();
/// let line = format_line(1_700_000_000_123_456, "vcan0", &f);
/// assert_eq!(line, "(1700000000.123456) vcan0 110#01AB");
/// assert_eq!(parse_line(&line).unwrap().data, [0x01, 0xAB]);
/// ```
#[must_use]
pub fn format_line<F: Frame>(timestamp_us: u64, interface: &str, frame: &F) -> String {
    use std::fmt::Write as _;
    let mut line = std::format!(
        "({:010}.{:06}) {interface} ",
        timestamp_us / 1_000_000,
        timestamp_us % 1_000_000
    );
    // Writing to a String cannot fail.
    let _ = match frame.id() {
        Id::Standard(id) => write!(line, "{:03X}#", id.as_raw()),
        Id::Extended(id) => write!(line, "{:08X}#", id.as_raw()),
    };
    if frame.is_remote_frame() {
        line.push('R');
        if frame.dlc() > 0 {
            let _ = write!(line, "{}", frame.dlc());
        }
    } else {
        for b in frame.data() {
            let _ = write!(line, "{b:02X}");
        }
    }
    line
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ClassicFrame;

    #[test]
    fn written_lines_parse_back_to_the_same_frame() {
        let std_id = StandardId::new(0x7FF).unwrap_or(StandardId::ZERO);
        let ext_id = ExtendedId::new(0x1234_5678).unwrap_or(ExtendedId::ZERO);
        let cases = [
            (ClassicFrame::new(std_id, &[]), FrameKind::Data),
            (
                ClassicFrame::new(std_id, &[0, 0xFF, 0x10, 7, 8, 9, 10, 11]),
                FrameKind::Data,
            ),
            (ClassicFrame::new(ext_id, &[0xA5]), FrameKind::Data),
            (
                ClassicFrame::new_remote(std_id, 3),
                FrameKind::Remote { dlc: Some(3) },
            ),
            (
                ClassicFrame::new_remote(ext_id, 0),
                FrameKind::Remote { dlc: None },
            ),
        ];
        for (i, (frame, kind)) in cases.into_iter().enumerate() {
            let frame = frame.unwrap_or_else(|| panic!("case {i}: frame not built"));
            let line = format_line(12_000_001 + i as u64, "can1", &frame);
            let back = parse_line(&line).unwrap_or_else(|e| panic!("{line}: {e}"));
            assert_eq!(
                back.timestamp,
                std::format!("0000000012.00000{}", 1 + i),
                "{line}"
            );
            assert_eq!(back.interface, "can1", "{line}");
            assert_eq!(back.id, frame.id(), "{line}");
            assert_eq!(back.kind, kind, "{line}");
            assert_eq!(back.data, frame.data(), "{line}");
        }
    }

    #[test]
    fn hex_is_upper_case_and_ids_are_padded() {
        let f = ClassicFrame::new(
            StandardId::new(0x01A).unwrap_or(StandardId::ZERO),
            &[0xbe, 0xef],
        );
        let f = f.unwrap_or_else(|| panic!("frame"));
        assert_eq!(
            format_line(0, "vcan0", &f),
            "(0000000000.000000) vcan0 01A#BEEF"
        );
    }
}
