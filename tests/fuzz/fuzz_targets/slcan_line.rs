//! SLCAN (LAWICEL) byte streams, as the firmware's UART and the host's serial bus read them:
//! the line decoder never panics on any bytes, every bad line is a typed error, and every line
//! it accepts re-encodes to bytes that decode to the same line.
#![no_main]

use libfuzzer_sys::fuzz_target;
use protocol::slcan::{Decoder, LINE_BUF_LEN, encode};

fuzz_target!(|data: &[u8]| {
    let mut decoder = Decoder::new();
    for &byte in data {
        let Some(Ok(line)) = decoder.push(byte) else {
            continue;
        };
        let mut buf = [0u8; LINE_BUF_LEN];
        let n = encode(&line, &mut buf);
        let mut again = Decoder::new();
        let decoded: Vec<_> = buf[..n].iter().filter_map(|&b| again.push(b)).collect();
        assert_eq!(decoded, [Ok(line)], "{:?}", &buf[..n]);
    }
});
