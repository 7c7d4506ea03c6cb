//! libFuzzer target: arbitrary bytes as a scenario file next to the shipped ones (so its relative
//! data paths resolve), through parsing, validation, input building, the plant, and a short run.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/fuzz.toml");
    hwb::workbench::exercise(text, &path);
});
