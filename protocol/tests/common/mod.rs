//! Shared test helpers: the frame type and a seeded generator.

#![allow(dead_code)]

/// The crate's plain frame; the tests reach it only through the generic `embedded_can::Frame` API.
pub use protocol::ClassicFrame as TestFrame;

/// SplitMix64 (Steele, Lea, Flood 2014): a seeded, deterministic generator for the no-panic
/// sweep. Hand-written because it is six lines and keeps the million-frame loop free of any
/// RNG crate's API churn.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform-ish in `0..n` (n small; the modulo bias is irrelevant here).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }
}
