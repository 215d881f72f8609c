//! Any bytes as a workload file (next to the shipped robots, so that
//! `robot = "robots/seed.toml"` resolves): an error or a workload, never a
//! panic.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../workloads/fuzz.toml");
        let _ = pardyn::workload::Workload::from_toml_str(text, &path, &pardyn::io::TableFiles);
    }
});
