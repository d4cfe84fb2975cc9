//! Bus load of classic CAN frames: bits on the wire per frame, with the worst-case
//! bit-stuffing bound, over the bit rate and the elapsed time.
//!
//! # Bits of one classic frame (ISO 11898-1)
//!
//! An 11-bit-id data frame with `n` data bytes has `47 + 8n` bits: SOF 1, id 11, RTR 1,
//! IDE 1, r0 1, DLC 4, data `8n`, CRC 15, CRC delimiter 1, ACK slot 1, ACK delimiter 1,
//! EOF 7, intermission 3. Of these, the `34 + 8n` bits from SOF to the end of the CRC are
//! stuffed: after five equal bits the transmitter inserts a complementary one, and as a
//! stuff bit can itself start the next run of five, at most `⌊(34 + 8n − 1) / 4⌋` stuff
//! bits are added (Davis, Burns, Bril, Lukkien, "Controller Area Network (CAN) schedulability
//! analysis: refuted, revisited and revised", Real-Time Systems 35, 2007, eq. 1). A 29-bit id
//! adds 20 bits (SRR, IDE, 18 id bits) to both counts: `67 + 8n` and `⌊(54 + 8n − 1) / 4⌋`.
//! Remote frames carry no data field (`n = 0`).
//!
//! | frame | bits, no stuffing | worst-case stuff bits | bound |
//! |---|---|---|---|
//! | 11-bit id, 8 bytes | 111 | 24 | 135 |
//! | 11-bit id, 0 bytes | 47 | 8 | 55 |
//! | 29-bit id, 8 bytes | 131 | 29 | 160 |
//!
//! The load is `Σ bits / (bit rate · elapsed time)`: an upper bound, since real payloads
//! rarely need every stuff bit.
//!
//! ```
//! use embedded_can::{Frame as _, StandardId};
//! use can_transport::bus_load::{BusLoad, frame_bits};
//! use protocol::ClassicFrame;
//! let f = ClassicFrame::new(StandardId::new(0x110).unwrap(), &[0; 8]).unwrap();
//! assert_eq!(frame_bits(&f), 135);
//! let mut load = BusLoad::new(1_000_000);
//! for _ in 0..2000 {
//!     load.add(&f); // two 8-byte frames per millisecond for one second
//! }
//! assert!((load.percent(1.0) - 27.0).abs() < 1e-9);
//! ```

use embedded_can::Frame;

/// Bits on the wire of `frame` with the worst-case stuffing bound (see the module docs).
pub fn frame_bits<F: Frame>(frame: &F) -> u64 {
    let n = if frame.is_remote_frame() {
        0
    } else {
        frame.data().len() as u64
    };
    let (fixed, stuffed) = if frame.is_extended() {
        (67, 54)
    } else {
        (47, 34)
    };
    fixed + 8 * n + (stuffed + 8 * n - 1) / 4
}

/// Accumulated bus traffic at a bit rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BusLoad {
    bitrate_bit_s: u32,
    bits: u64,
    frames: u64,
}

impl BusLoad {
    /// No traffic yet, at `bitrate_bit_s` (at least 1 bit/s).
    pub fn new(bitrate_bit_s: u32) -> Self {
        Self {
            bitrate_bit_s: bitrate_bit_s.max(1),
            bits: 0,
            frames: 0,
        }
    }

    /// Count one frame seen on the bus.
    pub fn add<F: Frame>(&mut self, frame: &F) {
        self.bits += frame_bits(frame);
        self.frames += 1;
    }

    /// Bits counted.
    pub fn bits(&self) -> u64 {
        self.bits
    }

    /// Frames counted.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// The bit rate, bit/s.
    pub fn bitrate_bit_s(&self) -> u32 {
        self.bitrate_bit_s
    }

    /// Load over `elapsed_s` seconds, percent of the bit rate (0 for a zero or negative span).
    pub fn percent(&self, elapsed_s: f64) -> f64 {
        if elapsed_s > 0.0 {
            100.0 * self.bits as f64 / (f64::from(self.bitrate_bit_s) * elapsed_s)
        } else {
            0.0
        }
    }
}
