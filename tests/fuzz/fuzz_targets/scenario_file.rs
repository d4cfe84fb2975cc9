//! Scenario and plant parameter files: any text is parsed and validated without panicking
//! (relative paths resolve in an empty folder; an absolute wind or parameter file path is
//! only read).
#![no_main]

use libfuzzer_sys::fuzz_target;
use plant_emulator::{PlantParams, scenario::Scenario};
use std::{path::PathBuf, sync::OnceLock};

fn empty_dir() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let d = std::env::temp_dir().join(format!("resonance-fuzz-{}", std::process::id()));
        let _ = std::fs::create_dir_all(&d);
        d
    })
}

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(s) = Scenario::from_toml_str(text, empty_dir()) {
        assert!(s.validate().is_ok());
        let _ = s.windows();
    }
    let _ = PlantParams::from_toml_str(text);
});
