//! Any bytes as a workload file (next to the shipped robots, so that
//! `robot = "robots/seed.toml"` resolves): an error or a workload, never a
//! panic. Data files (state and force tables) are refused by `NoDataFiles`;
//! the `state_reader` target covers what the core does with their contents.
#![no_main]

use libfuzzer_sys::fuzz_target;
use pardyn_core::files::NoDataFiles;
use pardyn_core::workload::Workload;

fuzz_target!(|data: &[u8]| {
    if let Ok(text) = std::str::from_utf8(data) {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../workloads/fuzz.toml");
        let _ = Workload::from_toml_str(text, &path, &NoDataFiles);
    }
});
