//! The exported `DISCON` symbol: pointers in, one [`Discon`] behind a mutex, panics caught.

use crate::{Discon, DisconError, swap::record};
use std::{
    ffi::{CStr, c_char, c_int},
    panic::{AssertUnwindSafe, catch_unwind},
    sync::{Mutex, PoisonError},
};

/// The library's one controller instance (a DISCON library has no handle argument: hosts
/// load one copy per turbine).
static INSTANCE: Mutex<Discon> = Mutex::new(Discon::new());

/// Largest `avcMSG` this library writes, bytes (OpenFAST passes `ErrMsgSz + 1` = 1025).
const MSG_MAX: usize = 4096;

/// The Bladed-style controller entry point, as OpenFAST's ServoDyn and ROSCO's
/// `ControllerInterface` call it: `DISCON(avrSWAP, aviFAIL, accINFILE, avcOUTNAME, avcMSG)`.
///
/// `aviFAIL` is set to 0 on success and to -1 on error, with the message (NUL-terminated, at
/// most avrSWAP(49) bytes with the NUL) in `avcMSG`. A panic is caught here and reported the
/// same way. `avcOUTNAME` is not used (this library writes no files).
///
/// # Safety
/// `avr_swap` points to at least [`record::MAX_USED`] floats (every Bladed host passes more),
/// `avi_fail` to an `int`, `acc_infile` to a NUL-terminated string or at least avrSWAP(50)
/// bytes, and `avc_msg` to at least avrSWAP(49) writable bytes; all valid for the call.
/// Null `avr_swap` or `avi_fail` make the call do nothing; a null `avc_msg` gets no message.
#[allow(non_snake_case)]
#[unsafe(no_mangle)]
pub unsafe extern "C" fn DISCON(
    avr_swap: *mut f32,
    avi_fail: *mut c_int,
    acc_infile: *const c_char,
    _avc_outname: *const c_char,
    avc_msg: *mut c_char,
) {
    if avr_swap.is_null() || avi_fail.is_null() {
        return;
    }
    // SAFETY: non-null and at least MAX_USED floats long, valid for the call (caller contract).
    let swap = unsafe { std::slice::from_raw_parts_mut(avr_swap, record::MAX_USED) };
    let msg_len = msg_capacity(swap[record::MSG_LEN - 1]);
    let infile_len = swap[record::INFILE_LEN - 1];
    let result = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: caller contract on `acc_infile`.
        let infile = unsafe { read_infile(acc_infile, infile_len) };
        let mut instance = INSTANCE.lock().unwrap_or_else(PoisonError::into_inner);
        instance.call(swap, &infile)
    }))
    .unwrap_or_else(|panic| {
        let what = panic
            .downcast_ref::<&str>()
            .map(|s| (*s).to_owned())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown payload".to_owned());
        Err(DisconError::Panic(what))
    });
    let (fail, message) = match result {
        Ok(()) => (0, String::new()),
        Err(e) => (-1, e.to_string()),
    };
    // SAFETY: non-null `int` (checked above, caller contract).
    unsafe { *avi_fail = fail };
    if !avc_msg.is_null() && msg_len > 0 {
        // SAFETY: `avc_msg` has at least `msg_len` writable bytes (caller contract).
        let out = unsafe { std::slice::from_raw_parts_mut(avc_msg.cast::<u8>(), msg_len) };
        write_message(out, &message);
    }
}

/// The `avcMSG` size avrSWAP(49) gives, clamped to 0..=[`MSG_MAX`].
fn msg_capacity(record_49: f32) -> usize {
    if record_49.is_finite() && record_49 >= 1.0 {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = record_49 as usize;
        n.min(MSG_MAX)
    } else {
        0
    }
}

/// `accINFILE` as text: up to the NUL or avrSWAP(50) bytes, whichever comes first (OpenFAST
/// counts the NUL in avrSWAP(50), ROSCO's Python client does not). Non-UTF-8 bytes become
/// U+FFFD and the path then fails to open, naming them.
///
/// # Safety
/// `p` is null, or NUL-terminated, or valid for `len` bytes.
unsafe fn read_infile(p: *const c_char, len: f32) -> String {
    if p.is_null() {
        return String::new();
    }
    let bytes: &[u8] = if len.is_finite() && len >= 1.0 {
        #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
        let n = (len as usize).min(MSG_MAX);
        // SAFETY: valid for `n` bytes (caller contract); stops at the first NUL below.
        let all = unsafe { std::slice::from_raw_parts(p.cast::<u8>(), n) };
        let end = all.iter().position(|&b| b == 0).unwrap_or(all.len());
        &all[..end]
    } else {
        // SAFETY: NUL-terminated (caller contract) when no length is given.
        unsafe { CStr::from_ptr(p) }.to_bytes()
    };
    String::from_utf8_lossy(bytes).into_owned()
}

/// Writes `message` NUL-terminated into `out`, cut at a character boundary if too long.
fn write_message(out: &mut [u8], message: &str) {
    let Some(room) = out.len().checked_sub(1) else {
        return;
    };
    let mut end = message.len().min(room);
    while !message.is_char_boundary(end) {
        end -= 1;
    }
    out[..end].copy_from_slice(&message.as_bytes()[..end]);
    out[end] = 0;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn message_is_cut_and_terminated() {
        let mut out = [0xffu8; 6];
        write_message(&mut out, "avrSWAP(20)");
        assert_eq!(&out, b"avrSW\0");
        let mut out = [0xffu8; 3];
        write_message(&mut out, "é€");
        assert_eq!(&out[..3], b"\xc3\xa9\0", "cut at a character boundary");
    }

    #[test]
    fn msg_capacity_clamps() {
        assert_eq!(msg_capacity(f32::NAN), 0);
        assert_eq!(msg_capacity(0.0), 0);
        assert_eq!(msg_capacity(1025.0), 1025);
        assert_eq!(msg_capacity(1e9), MSG_MAX);
    }
}
