//! Blessed metrics per scenario x supervisor, and the comparison that catches a change which
//! silently alters results.
//!
//! A baseline file `baselines/<scenario>.json` records the workbench version, the scenario's
//! content hash (scenario text and every data file it reads) and, per supervisor, the
//! deterministic metrics of [`Metrics::deterministic`]. Compute times are never compared.
//! A metric matches when `|new - old| <= REL_TOL * max(|old|, 1)`.

use crate::error::{Error, ErrorKind, Result};
use crate::metrics::Metrics;
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::Path;

/// Relative tolerance of a baseline comparison (absolute below magnitude 1). Runs are
/// bit-deterministic on one machine; this leaves room only for libm differences across hosts.
pub const REL_TOL: f64 = 1e-6;

/// The contents of one baseline file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Baseline {
    /// Workbench version that blessed it.
    pub workbench_version: String,
    /// Scenario name.
    pub scenario: String,
    /// Content hash of the scenario and its data, hex.
    pub scenario_hash: String,
    /// The tolerance the file is meant to be compared with.
    pub rel_tol: f64,
    /// Supervisor -> metric -> value.
    pub supervisors: BTreeMap<String, BTreeMap<String, f64>>,
}

/// One metric that moved.
#[derive(Debug, Clone, PartialEq)]
pub struct Mismatch {
    /// Supervisor.
    pub supervisor: String,
    /// Metric.
    pub metric: String,
    /// Blessed value (NaN when absent).
    pub old: f64,
    /// New value (NaN when absent).
    pub new: f64,
}

impl std::fmt::Display for Mismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let rel = (self.new - self.old).abs() / self.old.abs().max(1.0);
        write!(
            f,
            "{} / {}: blessed {} now {} (relative change {:.3e}, tolerance {:.0e})",
            self.supervisor, self.metric, self.old, self.new, rel, REL_TOL
        )
    }
}

/// Builds the baseline of `results` for `sc`.
pub fn make(sc: &Scenario, results: &[(String, Metrics)]) -> Result<Baseline> {
    let mut supervisors = BTreeMap::new();
    for (name, m) in results {
        let vals: BTreeMap<String, f64> = m
            .deterministic()
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
        supervisors.insert(name.clone(), vals);
    }
    Ok(Baseline {
        workbench_version: crate::VERSION.to_string(),
        scenario: sc.name.clone(),
        scenario_hash: format!("{:016x}", sc.content_hash()?),
        rel_tol: REL_TOL,
        supervisors,
    })
}

/// Reads a baseline file.
pub fn read(path: &Path) -> Result<Baseline> {
    let text = crate::files::read_document(path)?;
    serde_json::from_str(&text).map_err(|e| {
        Error::new(ErrorKind::InvalidValue, format!("not a baseline file: {e}"))
            .in_file(path)
            .at_line(e.line())
    })
}

/// Writes a baseline file atomically.
pub fn write(path: &Path, b: &Baseline) -> Result<()> {
    let json = serde_json::to_string_pretty(b).map_err(|e| Error::internal(e.to_string()))?;
    crate::files::write_atomic(path, (json + "\n").as_bytes())
}

/// Compares new results against a baseline: every blessed supervisor and metric must be present
/// and within tolerance, and no new supervisor may appear unblessed.
pub fn compare(old: &Baseline, new: &Baseline) -> Vec<Mismatch> {
    let mut out = Vec::new();
    for (sup, metrics) in &old.supervisors {
        let Some(now) = new.supervisors.get(sup) else {
            out.push(Mismatch {
                supervisor: sup.clone(),
                metric: "(supervisor missing from the new run)".into(),
                old: 0.0,
                new: f64::NAN,
            });
            continue;
        };
        for (k, &v_old) in metrics {
            let v_new = now.get(k).copied().unwrap_or(f64::NAN);
            let ok = (v_new - v_old).abs() <= REL_TOL * v_old.abs().max(1.0);
            if !ok {
                out.push(Mismatch {
                    supervisor: sup.clone(),
                    metric: k.clone(),
                    old: v_old,
                    new: v_new,
                });
            }
        }
        // Both ways: a metric deleted from the baseline (by hand, or a truncated file) must not
        // pass for a match.
        for (k, &v_new) in now {
            if !metrics.contains_key(k) {
                out.push(Mismatch {
                    supervisor: sup.clone(),
                    metric: format!("{k} (not in the baseline)"),
                    old: f64::NAN,
                    new: v_new,
                });
            }
        }
    }
    for sup in new.supervisors.keys() {
        if !old.supervisors.contains_key(sup) {
            out.push(Mismatch {
                supervisor: sup.clone(),
                metric: "(supervisor not blessed)".into(),
                old: f64::NAN,
                new: 0.0,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b(v: f64) -> Baseline {
        let mut m = BTreeMap::new();
        m.insert("rmse_kw".to_string(), v);
        let mut s = BTreeMap::new();
        s.insert("rule".to_string(), m);
        Baseline {
            workbench_version: "x".into(),
            scenario: "s".into(),
            scenario_hash: "0".into(),
            rel_tol: REL_TOL,
            supervisors: s,
        }
    }

    #[test]
    fn tolerance_is_relative_above_one() {
        assert!(compare(&b(1000.0), &b(1000.0005)).is_empty());
        let m = compare(&b(1000.0), &b(1000.01));
        assert_eq!(m.len(), 1);
        assert!(m[0].to_string().contains("blessed 1000 now 1000.01"));
        assert_eq!(compare(&b(0.5), &b(0.5000021)).len(), 1);
    }
}
