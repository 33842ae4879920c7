//! Any text as a config file: parsing and validation return errors, never
//! panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        // The first line, if it looks like `k=v`, doubles as a --set override.
        let sets: Vec<String> = text.lines().take(1).filter(|l| l.contains('=')).map(String::from).collect();
        if let Ok(cfg) = skycell::config::Config::from_toml_with_overrides(text, &sets) {
            // Keep the scenario small enough to build quickly.
            if cfg.area.grid <= 64 && cfg.users.count <= 200 && cfg.users.positions.len() <= 200 {
                let _ = cfg.validate();
            }
        }
    }
});
