//! A validated scenario as data: the parsed specification with where it came from, and the
//! questions every layer asks of it (paths resolved against its folder, its step, a
//! supervisor's period). Loading and validation live in `crate::scenario`.

use super::{
    DemandSpec, ForecastSpec, MAX_STEPS, ScenarioSpec, SolarInput, SupervisorEntry, WindInput,
};
use crate::error::{Error, ErrorKind, Result};
use std::path::{Path, PathBuf};

/// A parsed and validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Scenario name.
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// The directory relative paths are resolved against.
    pub base_dir: PathBuf,
    /// The file's text (kept for locating keys and for hashing).
    pub text: String,
    /// The parsed specification.
    pub spec: ScenarioSpec,
    /// Start of the run, Unix s.
    pub t0_unix_s: f64,
    /// Number of plant steps.
    pub n_steps: usize,
}

impl Scenario {
    /// Resolves a path written in the scenario against the scenario's directory.
    pub fn resolve(&self, rel: &Path) -> PathBuf {
        if rel.is_absolute() {
            rel.to_path_buf()
        } else {
            self.base_dir.join(rel)
        }
    }

    /// Plant step, s.
    pub fn dt_s(&self) -> f64 {
        self.spec.time.dt_s
    }

    /// Plant steps per supervisory period of `entry` (its override, or the scenario's).
    pub fn period_steps(&self, entry: &SupervisorEntry) -> usize {
        let p = entry
            .period_s
            .unwrap_or(self.spec.time.supervisory_period_s);
        // A whole multiple of dt_s, checked at validation; at least one step.
        crate::num::round_usize("period_s", p / self.spec.time.dt_s, MAX_STEPS)
            .unwrap_or(1)
            .max(1)
    }

    /// The supervisor entry called `name`.
    pub fn supervisor(&self, name: &str) -> Result<&SupervisorEntry> {
        self.spec
            .supervisor
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self
                    .spec
                    .supervisor
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect();
                Error::new(
                    ErrorKind::UnknownName,
                    format!(
                        "no supervisor `{name}` in scenario `{}` (it has: {})",
                        self.name,
                        names.join(", ")
                    ),
                )
                .in_file(&self.path)
            })
    }

    /// A stable 64-bit hash (FNV-1a) of the scenario text and every data file it reads, so
    /// blessed baselines can tell whether they were made from the same inputs.
    pub fn content_hash(&self) -> Result<u64> {
        let mut h = Fnv::new();
        h.write(self.text.as_bytes());
        for p in self.referenced_files() {
            h.write(crate::files::read_to_string(&p)?.as_bytes());
        }
        Ok(h.finish())
    }

    /// Every data file the scenario names, resolved.
    pub fn referenced_files(&self) -> Vec<PathBuf> {
        let s = &self.spec;
        let mut out = Vec::new();
        if let Some(w) = &s.wind {
            out.push(self.resolve(&w.turbine_table));
        }
        match &s.inputs.wind {
            Some(WindInput::HyconCsv { path, .. }) | Some(WindInput::WhocCsv { path, .. }) => {
                out.push(self.resolve(path))
            }
            _ => {}
        }
        match &s.inputs.solar {
            Some(SolarInput::Srrl { path, .. })
            | Some(SolarInput::Psm3 { path, .. })
            | Some(SolarInput::WeatherCsv { path, .. }) => out.push(self.resolve(path)),
            _ => {}
        }
        match &s.demand {
            DemandSpec::RegaFile { path, .. } | DemandSpec::File { path, .. } => {
                out.push(self.resolve(path))
            }
            _ => {}
        }
        if let Some(d) = &s.plant.dynamic_limit {
            out.push(self.resolve(&d.path));
        }
        for e in &s.supervisor {
            if let Some(ForecastSpec::File { path }) = &e.forecast {
                out.push(self.resolve(path));
            }
        }
        out
    }
}

/// FNV-1a, 64 bit.
#[derive(Debug, Clone)]
pub struct Fnv(u64);

impl Fnv {
    /// A fresh hasher.
    pub fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= *b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01B3);
        }
    }
    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv {
    fn default() -> Self {
        Self::new()
    }
}
