//! libFuzzer target: arbitrary bytes as a scenario file next to the shipped ones (so its relative
//! data paths resolve), through parsing, validation, input building, the plant, and a short run.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/fuzz.toml");
    let Ok(sc) = hwb::Scenario::from_text(text, &path) else { return };
    if sc.n_steps > 20_000 {
        return;
    }
    let Ok(inputs) = hwb::build_inputs(&sc) else { return };
    if hwb::Plant::new(&sc, &inputs).is_err() {
        return;
    }
    for e in &sc.spec.supervisor {
        let _ = hwb::workbench::run_entry(&sc, &inputs, e, &hwb::workbench::TraceSink::None);
    }
    // The streamed path too: supervisors in lockstep on a window of the inputs.
    let entries: Vec<_> = sc.spec.supervisor.iter().collect();
    let sinks = vec![hwb::workbench::TraceSink::None; entries.len()];
    let _ = hwb::workbench::run_entries(
        &sc,
        &entries,
        &sinks,
        false,
        hwb::workbench::InputMode::Stream { segment_steps: 97 },
    );
});
