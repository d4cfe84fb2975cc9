//! Controller configuration files (`controller-node --config`): any text is parsed and
//! validated without panicking; a file that is accepted builds its coefficients, and writing
//! it back gives a file that parses to the same configuration.
#![no_main]

use controller_config::ConfigFile;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(config) = ConfigFile::parse(text) {
        assert!(config.try_build().is_ok(), "accepted but does not build: {config:?}");
        let again = ConfigFile::from_config(&config).to_toml_string();
        let back = ConfigFile::parse(&again).expect("a written file parses");
        assert_eq!(back, config, "round trip");
    }
});
