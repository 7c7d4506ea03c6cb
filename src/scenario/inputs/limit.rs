//! The dynamic export limit at the point of interconnection (`[plant.dynamic_limit]`): a grid
//! operator's schedule read from a file.

use crate::data;
use crate::error::{Error, ErrorKind, Result};
use crate::scenario::{LimitInterpolation, Scenario};

/// A scenario's dynamic limit: the schedule's samples, read once, looked up at any instant (the
/// lower of it and the static limit).
#[derive(Debug, Clone)]
pub struct DynamicLimit {
    t_unix_s: Vec<f64>,
    limit_kw: Vec<f64>,
    hold: bool,
    static_kw: f64,
    t0_unix_s: f64,
}

impl DynamicLimit {
    /// The dynamic limit of `sc`, if it has one, checked to cover its run (a schedule held
    /// from its stamps must begin by the run's start; a linear one must cover the run).
    pub fn of(sc: &Scenario) -> Result<Option<Self>> {
        let Some(d) = &sc.spec.plant.dynamic_limit else {
            return Ok(None);
        };
        let t0 = sc.t0_unix_s;
        let t_last = t0 + (sc.n_steps.saturating_sub(1)) as f64 * sc.dt_s();
        let file = super::demand::TimedCsv {
            prefix: "plant.dynamic_limit",
            path: &d.path,
            time_column: &d.time_column,
            value_column: &d.limit_column,
            time_format: d.time_format,
            anchor_utc: d.anchor_utc.as_deref(),
        };
        let range = data::Range::of(&crate::limits::POI_LIMIT);
        let mut s = super::demand::read_timed_csv(sc, file, range, t0)?;
        let hold = d.interpolation == LimitInterpolation::Hold;
        if hold {
            // A schedule: each value is in force from its stamp on, so it only has to begin by
            // the run's start; gaps are the schedule's own (a limit held for hours).
            let first = s.t_unix_s[0];
            if first > t0 + 5e-7 {
                return Err(Error::new(
                    ErrorKind::Coverage,
                    format!(
                        "the limit's schedule begins at {}, after the run's start at {} (no limit \
                         would be in force before it)",
                        crate::time::format_utc(first),
                        crate::time::format_utc(t0)
                    ),
                )
                .in_file(&s.path)
                .at_line(s.lines[0])
                .with_field(s.time_name.clone()));
            }
        } else {
            s.check_window(t0, t_last, sc.spec.inputs.max_gap_s)?;
        }
        let limit_kw = std::mem::take(&mut s.columns[0].1);
        Ok(Some(DynamicLimit {
            t_unix_s: s.t_unix_s,
            limit_kw,
            hold,
            static_kw: sc.spec.plant.interconnect_limit_kw.unwrap_or(f64::INFINITY),
            t0_unix_s: t0,
        }))
    }

    /// The limit in force at Unix time `t_unix` (the lower of the schedule's and the static
    /// limit), kW.
    pub fn at_unix(&self, t_unix: f64) -> f64 {
        let (t, v) = (&self.t_unix_s, &self.limit_kw);
        // Samples at or before t (the file's times strictly increase).
        let i = t.partition_point(|&x| x <= t_unix);
        let x = if i == 0 {
            v[0]
        } else if self.hold || i == t.len() {
            v[i - 1]
        } else {
            let w = (t_unix - t[i - 1]) / (t[i] - t[i - 1]);
            v[i - 1] + (v[i] - v[i - 1]) * w
        };
        x.min(self.static_kw)
    }

    /// The limit in force `t_s` s after the run's start, kW.
    pub fn at_s(&self, t_s: f64) -> f64 {
        self.at_unix(self.t0_unix_s + t_s)
    }
}
