//! Entry points for the fuzzers (`examples/fuzz_loaders.rs` on stable Rust, `fuzz/` for
//! cargo-fuzz): each pushes untrusted text through one of the CLI's paths. Errors are expected
//! and ignored; only a panic (or an abort) is a finding.
//!
//! Paths: scenario loading and short runs ([`crate::workbench::exercise`]); the standalone
//! plant components of `hwb plant` ([`plant`]); one supervisory decision from an observation
//! and a state ([`decide`]); sweep files, expanded and, when small, run ([`sweep`]); time
//! stamps ([`time`]). [`bytes`] dispatches raw fuzzer input to them.

use crate::scenario::Scenario;
use std::path::Path;

/// Which standalone component of `hwb plant`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Component {
    /// `hwb plant wind SYSTEM CASES`.
    Wind,
    /// `hwb plant solar SYSTEM WEATHER`.
    Solar,
    /// `hwb plant battery SYSTEM REQUESTS`.
    Battery,
}

/// `hwb plant <component>` on a system file and a data file written into `work` (the system's
/// relative paths resolve there; `layout.csv` and `turbines.csv` may be written beside it).
pub fn plant(component: Component, system: &str, data: &str, work: &Path) {
    let sys = work.join("system.toml");
    let csv = work.join("data.csv");
    if std::fs::write(&sys, system).is_err() || std::fs::write(&csv, data).is_err() {
        return;
    }
    use crate::plant::standalone as sa;
    match component {
        Component::Wind => {
            if let Ok(r) = sa::wind(&sys, &csv) {
                let _ = sa::wind_csv(&r);
            }
        }
        Component::Solar => {
            if let Ok(r) = sa::solar(&sys, &csv) {
                let _ = sa::solar_csv(&r);
            }
        }
        Component::Battery => {
            if let Ok(r) = sa::battery(&sys, &csv) {
                let _ = sa::battery_csv(&r);
            }
        }
    }
}

/// `hwb decide` on a scenario text (read as if from `path`), for each of its supervisors, with
/// an observation and optionally a state (both JSON texts).
pub fn decide(scenario: &str, path: &Path, observation: &str, state: Option<&str>) {
    let Ok(sc) = Scenario::from_text(scenario, path) else {
        return;
    };
    if sc.n_steps > 200_000 {
        return;
    }
    let Ok(obs) = crate::workbench::parse_observation(&sc, observation) else {
        return;
    };
    for e in &sc.spec.supervisor {
        let st = match state {
            Some(t) => match crate::workbench::parse_state(&sc, &e.name, t) {
                Ok(v) => Some(v),
                Err(_) => continue,
            },
            None => None,
        };
        let _ = crate::workbench::decide(&sc, &e.name, &obs, st.as_ref());
    }
}

/// A sweep file (written into `work` as `sweep.toml`; its `base` is resolved from there):
/// loaded, every shard split, and run when it is small (at most 8 runs of at most 5 000 steps).
pub fn sweep(text: &str, work: &Path) {
    let path = work.join("sweep.toml");
    if std::fs::write(&path, text).is_err() {
        return;
    }
    let Ok(s) = crate::sweep::Sweep::load(&path) else {
        return;
    };
    for n in [2, 3] {
        for i in 0..n {
            let _ = crate::sweep::Sweep::load_shard(&path, Some((i, n)));
        }
    }
    if s.runs.len() <= 8 && s.base.n_steps <= 5_000 {
        let opt = crate::sweep::SweepOptions {
            jobs: 1,
            ..Default::default()
        };
        if let Ok(results) = crate::sweep::execute(&s, &opt) {
            let _ = crate::sweep::summary::rows_text(&s, &results);
        }
    }
}

/// A time stamp through the ISO-8601 and clock parsers, and their formatting.
pub fn time(text: &str) {
    for (default, over) in [(0.0, None), (-7.0 * 3600.0, Some(3600.0))] {
        if let Ok(p) = crate::time::parse_iso8601(text, default, over) {
            let _ = crate::time::format_utc(p.unix_s);
            let _ = crate::time::day_of_year(p.unix_s);
        }
    }
    let _ = crate::time::parse_clock(text);
}

/// Separates the parts of a multi-part fuzzer input.
pub const PART_SEPARATOR: &str = "\n%%\n";

/// Raw fuzzer bytes: the first byte picks the path, the rest (UTF-8) is split at
/// [`PART_SEPARATOR`] into its texts. `scenario_dir` anchors scenario texts (so shipped
/// relative data paths resolve); `work` is a scratch directory.
pub fn bytes(data: &[u8], scenario_dir: &Path, work: &Path) {
    let Some((&sel, rest)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let mut parts = text.split(PART_SEPARATOR);
    let mut next = || parts.next().unwrap_or("");
    let anchor = scenario_dir.join("fuzz.toml");
    match sel % 7 {
        0 => crate::workbench::exercise(text, &anchor),
        1 => plant(Component::Wind, next(), next(), work),
        2 => plant(Component::Solar, next(), next(), work),
        3 => plant(Component::Battery, next(), next(), work),
        4 => {
            let (sc, obs, st) = (next(), next(), next());
            decide(sc, &anchor, obs, (!st.is_empty()).then_some(st));
        }
        5 => sweep(text, work),
        _ => time(text),
    }
}
