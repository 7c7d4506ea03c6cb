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
        self.referenced_keyed()
            .into_iter()
            .map(|(_, p)| p)
            .collect()
    }

    /// Every data file the scenario names, resolved, with the key that names it
    /// (`inputs.solar.srrl.path`).
    pub fn referenced_keyed(&self) -> Vec<(String, PathBuf)> {
        let s = &self.spec;
        let mut out = Vec::new();
        let mut push = |key: String, p: &std::path::Path| out.push((key, self.resolve(p)));
        if let Some(w) = &s.wind {
            push("wind.turbine_table".into(), &w.turbine_table);
        }
        match &s.inputs.wind {
            Some(WindInput::HyconCsv { path, .. }) => {
                push("inputs.wind.hycon_csv.path".into(), path)
            }
            Some(WindInput::WhocCsv { path, .. }) => push("inputs.wind.whoc_csv.path".into(), path),
            Some(WindInput::NsrdbYear { path, .. }) => {
                push("inputs.wind.nsrdb_year.path".into(), path)
            }
            _ => {}
        }
        match &s.inputs.solar {
            Some(SolarInput::Srrl { path, .. }) => push("inputs.solar.srrl.path".into(), path),
            Some(SolarInput::Psm3 { path, .. }) => push("inputs.solar.psm3.path".into(), path),
            Some(SolarInput::WeatherCsv { path, .. }) => {
                push("inputs.solar.weather_csv.path".into(), path)
            }
            Some(SolarInput::NsrdbYear { path, .. }) => {
                push("inputs.solar.nsrdb_year.path".into(), path)
            }
            _ => {}
        }
        match &s.demand {
            DemandSpec::RegaFile { path, .. } => push("demand.rega_file.path".into(), path),
            DemandSpec::File { path, .. } => push("demand.file.path".into(), path),
            _ => {}
        }
        if let Some(d) = &s.plant.dynamic_limit {
            push("plant.dynamic_limit.path".into(), &d.path);
        }
        for (i, e) in s.supervisor.iter().enumerate() {
            if let Some(ForecastSpec::File { path }) = &e.forecast {
                push(format!("supervisor[{i}].forecast.file.path"), path);
            }
        }
        out
    }

    /// Refuses a data file the scenario names that is missing, a directory or not a regular
    /// file, at the key that names it (its line in the scenario), before anything reads it.
    pub fn check_files(&self) -> Result<()> {
        for (key, p) in self.referenced_keyed() {
            if let Some(why) = crate::files::not_a_file(&p) {
                return Err(super::locate(
                    Error::new(crate::error::ErrorKind::Io, why).with_field(key),
                    &self.text,
                    &self.path,
                ));
            }
        }
        Ok(())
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
