//! Fixed-width little-endian integers for postcard.
//!
//! postcard encodes `u16`/`i16`/`u32`/`i32` as (zigzag) varints of up to 3 or 5 bytes, which
//! would let a message outgrow a classic 8-byte CAN payload. These newtypes serialize through
//! `postcard::fixint::le`, which postcard writes as a `[u8; N]` array: always exactly `N`
//! bytes, little-endian. Their `MaxSize` is therefore that of `[u8; N]`, so
//! `#[derive(MaxSize)]` on a wire struct sums the true sizes.

use postcard::experimental::max_size::MaxSize;
use serde::{Deserialize, Serialize};

macro_rules! fixint_le {
    ($(#[$doc:meta] $name:ident($int:ty);)*) => {$(
        #[$doc]
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
        pub(crate) struct $name(#[serde(with = "postcard::fixint::le")] pub(crate) $int);

        impl MaxSize for $name {
            const POSTCARD_MAX_SIZE: usize =
                <[u8; core::mem::size_of::<$int>()] as MaxSize>::POSTCARD_MAX_SIZE;
        }
    )*};
}

fixint_le! {
    /// `u16`, 2 bytes little-endian.
    U16Le(u16);
    /// `i16`, 2 bytes little-endian two's complement.
    I16Le(i16);
    /// `u32`, 4 bytes little-endian.
    U32Le(u32);
    /// `i32`, 4 bytes little-endian two's complement.
    I32Le(i32);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixints_encode_to_their_width_little_endian() {
        let mut buf = [0u8; 8];
        let s = postcard::to_slice(&U16Le(0xABCD), &mut buf).map(|s| s.len());
        assert_eq!(s, Ok(2), "U16Le length: {s:?}");
        assert_eq!(buf[..2], [0xCD, 0xAB], "U16Le bytes: {buf:02X?}");
        let s = postcard::to_slice(&I16Le(-2), &mut buf).map(|s| s.len());
        assert_eq!(s, Ok(2), "I16Le length: {s:?}");
        assert_eq!(buf[..2], [0xFE, 0xFF], "I16Le bytes: {buf:02X?}");
        let s = postcard::to_slice(&U32Le(u32::MAX), &mut buf).map(|s| s.len());
        assert_eq!(s, Ok(4), "U32Le length: {s:?}");
        let s = postcard::to_slice(&I32Le(i32::MIN), &mut buf).map(|s| s.len());
        assert_eq!(s, Ok(4), "I32Le length: {s:?}");
        assert_eq!(buf[..4], [0, 0, 0, 0x80], "I32Le bytes: {buf:02X?}");
        assert_eq!(U16Le::POSTCARD_MAX_SIZE, 2);
        assert_eq!(I16Le::POSTCARD_MAX_SIZE, 2);
        assert_eq!(U32Le::POSTCARD_MAX_SIZE, 4);
        assert_eq!(I32Le::POSTCARD_MAX_SIZE, 4);
    }
}
