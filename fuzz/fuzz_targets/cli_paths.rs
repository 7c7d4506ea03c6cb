//! libFuzzer target: the CLI's input paths beyond scenario loading — `hwb plant wind|solar|
//! battery` (a system file and its data file), `hwb decide` (a scenario, an observation and a
//! state), sweep files and time stamps. The first byte picks the path, the parts are separated
//! by `\n%%\n` (see `hwb::fuzzing::bytes`). Seed corpus: `examples/fuzz_loaders.rs` writes
//! none; start from `fuzz/seeds/cli_paths/` (made by the README's command).
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let work = std::env::temp_dir().join(format!("hwb_cargo_fuzz_{}", std::process::id()));
    let _ = std::fs::create_dir_all(&work);
    hwb::fuzzing::bytes(data, &root.join("scenarios"), &work);
});
