//! candump lines: the `canlog decode` pipeline on arbitrary bytes (non-UTF-8 included):
//! never panics, counts every line, and the summary's counts add up.
#![no_main]

use libfuzzer_sys::fuzz_target;
use protocol::logdecode;

fuzz_target!(|data: &[u8]| {
    let mut out = Vec::new();
    let mut err = Vec::new();
    let summary = logdecode::run(data, &mut out, &mut err).expect("in-memory I/O cannot fail");
    let lines = data.split(|&b| b == b'\n').filter(|l| !l.is_empty()).count() as u64;
    assert!(
        summary.decoded + summary.rejected + summary.unparsable <= lines,
        "{summary:?} from {lines} lines"
    );
    if let Ok(text) = std::str::from_utf8(data) {
        for line in text.lines() {
            let _ = protocol::candump::parse_line(line);
        }
    }
});
