//! Fixed-point values as file numbers, exactly.
//!
//! # Why this representation
//!
//! The controller's configuration holds `fixed` values (`I16F16`, `I32F32`); the file holds
//! TOML numbers in physical units. Both directions round to nearest ([`fixed`]'s `from_num`), so
//! a value survives `Config -> file -> Config` when the number written converts back to the same
//! bits. [`narrow_to_file`] / [`wide_to_file`] write, in this order of preference:
//!
//! 1. the shortest decimal that `fixed` prints for the value (`2.24`, not `2.239990234375`),
//!    **checked** to convert back to the same bits through `f64`;
//! 2. else the exact `f64` of the value (always exact for `I16F16`: 32 significant bits fit the
//!    53 of an `f64`; exact for `I32F32` up to 53 significant bits);
//! 3. else (an `I32F32` with more than 53 significant bits, outside any range the controller
//!    validates today) a TOML *string* holding the exact decimal, parsed by `fixed` itself.
//!
//! The choice is made and verified when the file is written, so exactness does not depend on
//! the TOML writer: `toml` prints an `f64` as its shortest round-trip decimal.

use crate::ConfigFileError;
use fixed::types::{I16F16, I32F32};
use serde::{Deserialize, Serialize};

/// A wide (`I32F32`) value in the file: a number, or in the rare case an `f64` cannot carry it
/// exactly, a decimal string.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum WideNumber {
    /// A TOML float or integer.
    Number(f64),
    /// An exact decimal, for a value with more than 53 significant bits.
    Decimal(String),
}

/// The number written for an `I16F16` value (see the module docs).
#[must_use]
pub fn narrow_to_file(x: I16F16) -> f64 {
    let short: Option<f64> = x.to_string().parse().ok();
    match short {
        Some(v) if I16F16::checked_from_num(v) == Some(x) => v,
        _ => x.to_num::<f64>(),
    }
}

/// The `I16F16` value of a file number, rounded to the nearest 2⁻¹⁶.
///
/// # Errors
/// [`ConfigFileError::Value`] naming `field` when the number is not finite or outside
/// ±32768.
pub fn narrow_from_file(v: f64, field: &'static str) -> Result<I16F16, ConfigFileError> {
    I16F16::checked_from_num(v).ok_or_else(|| ConfigFileError::Value {
        field,
        reason: format!("{v} is not a finite number in [-32768, 32768) (Q16.16)"),
    })
}

/// The number written for an `I32F32` value (see the module docs).
#[must_use]
pub fn wide_to_file(x: I32F32) -> WideNumber {
    let text = x.to_string();
    if let Ok(v) = text.parse::<f64>()
        && I32F32::checked_from_num(v) == Some(x)
    {
        return WideNumber::Number(v);
    }
    let exact = x.to_num::<f64>();
    if I32F32::checked_from_num(exact) == Some(x) {
        WideNumber::Number(exact)
    } else {
        WideNumber::Decimal(text)
    }
}

/// The `I32F32` value of a file number (rounded to the nearest 2⁻³²) or decimal string
/// (parsed by `fixed`, rounded to nearest).
///
/// # Errors
/// [`ConfigFileError::Value`] naming `field` when the number is not finite, outside ±2³¹ or
/// the string is not a decimal number.
pub fn wide_from_file(v: &WideNumber, field: &'static str) -> Result<I32F32, ConfigFileError> {
    let parsed = match v {
        WideNumber::Number(f) => I32F32::checked_from_num(*f),
        WideNumber::Decimal(s) => s.trim().parse::<I32F32>().ok(),
    };
    parsed.ok_or_else(|| ConfigFileError::Value {
        field,
        reason: match v {
            WideNumber::Number(f) => {
                format!("{f} is not a finite number in [-2147483648, 2147483648) (Q32.32)")
            }
            WideNumber::Decimal(s) => format!("{s:?} is not a decimal number in Q32.32 range"),
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn narrow_values_round_trip_and_read_short() {
        for bits in [
            0,
            1,
            -1,
            146_800,
            i32::MAX,
            i32::MIN,
            0x0003_3333,
            -0x7fff_0001,
        ] {
            let x = I16F16::from_bits(bits);
            let back = narrow_from_file(narrow_to_file(x), "f").unwrap();
            assert_eq!(back, x, "bits {bits:#x} came back as {:#x}", back.to_bits());
        }
        let lit = I16F16::from_num(2.24);
        assert_eq!(narrow_to_file(lit).to_string(), "2.24");
    }

    #[test]
    fn wide_values_round_trip_including_beyond_f64() {
        for bits in [
            0,
            1,
            -1,
            i64::MAX,
            i64::MIN,
            0x1234_5678_9abc_def1,
            30_000 << 32,
        ] {
            let x = I32F32::from_bits(bits);
            let file = wide_to_file(x);
            let back = wide_from_file(&file, "f").unwrap();
            assert_eq!(
                back,
                x,
                "bits {bits:#x} via {file:?} came back as {:#x}",
                back.to_bits()
            );
        }
        // 63 significant bits: an f64 cannot hold it, so the file gets the decimal string.
        let wide = I32F32::from_bits(0x1234_5678_9abc_def1);
        assert!(
            matches!(wide_to_file(wide), WideNumber::Decimal(_)),
            "{:?}",
            wide_to_file(wide)
        );
        assert_eq!(
            wide_to_file(I32F32::from_num(30_000)),
            WideNumber::Number(30_000.0)
        );
    }

    #[test]
    fn bad_numbers_name_the_field() {
        let e = narrow_from_file(f64::NAN, "vic.zeta").unwrap_err();
        assert!(e.to_string().contains("vic.zeta"), "{e}");
        let e = narrow_from_file(40_000.0, "vic.zeta").unwrap_err();
        assert!(e.to_string().contains("40000"), "{e}");
        let e = wide_from_file(&WideNumber::Decimal("abc".into()), "torque.x").unwrap_err();
        assert!(e.to_string().contains("torque.x"), "{e}");
    }
}
