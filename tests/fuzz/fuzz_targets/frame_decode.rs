//! Frame decode: any identifier (standard or extended, remote or data) and any payload of
//! 0..=64 bytes. Decoding never panics; a frame that decodes re-encodes to the same bytes;
//! the stateful counter check of each stream never panics either.
#![no_main]

use embedded_can::{ExtendedId, Id, StandardId};
use libfuzzer_sys::fuzz_target;
use protocol::{AliveCounterCheck, decode};

fuzz_target!(|data: &[u8]| {
    let Some((&head, rest)) = data.split_first() else {
        return;
    };
    let Some((id_bytes, payload)) = rest.split_first_chunk::<4>() else {
        return;
    };
    let raw = u32::from_le_bytes(*id_bytes);
    let id = if head & 1 == 0 {
        match StandardId::new((raw & 0x7FF) as u16) {
            Some(s) => Id::Standard(s),
            None => return,
        }
    } else {
        match ExtendedId::new(raw & 0x1FFF_FFFF) {
            Some(e) => Id::Extended(e),
            None => return,
        }
    };
    let payload = &payload[..payload.len().min(64)];
    if let Ok(msg) = decode(id, payload) {
        let mut buf = [0u8; 8];
        let (mid, len) = msg.encode(&mut buf);
        assert_eq!(mid.id(), id, "{msg:?}");
        assert_eq!(&buf[..len], payload, "{msg:?}");
        let mut check = AliveCounterCheck::for_kind(mid.kind());
        let c = msg.counter();
        let _ = check.check(c.value);
        let _ = check.check(c.value.wrapping_add(head >> 1));
    }
});
