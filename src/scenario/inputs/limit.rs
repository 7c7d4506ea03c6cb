//! The dynamic export limit at the point of interconnection (`[plant.dynamic_limit]`): a grid
//! operator's schedule read from a file, stepped with the run.

use super::{FileColumns, Samples};
use crate::data::{self, COL_POWER};
use crate::error::{Error, ErrorKind, Result};
use crate::scenario::{LimitInterpolation, Scenario};

/// The limit in force per step: the lower of the static limit and the file's.
pub(super) struct LimitGen {
    f: FileColumns,
    col: usize,
    hold: bool,
    static_kw: f64,
}

impl LimitGen {
    /// The dynamic limit of `sc` for a run from Unix `t0` to `t_last`, if it has one.
    pub(super) fn of(
        sc: &Scenario,
        t0: f64,
        t_last: f64,
        max_gap: Option<f64>,
    ) -> Result<Option<Self>> {
        let Some(d) = &sc.spec.plant.dynamic_limit else {
            return Ok(None);
        };
        let s = super::demand::read_timed_csv(
            sc,
            "plant.dynamic_limit",
            &d.path,
            &d.time_column,
            &d.limit_column,
            (d.time_format, d.anchor_utc.as_deref()),
            data::Range::of(&crate::limits::POI_LIMIT),
            t0,
        )?;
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
            s.check_window(t0, t_last, max_gap)?;
        }
        let samples = Samples::new(s, false);
        Ok(Some(LimitGen {
            col: samples.column(COL_POWER)?,
            f: FileColumns {
                samples,
                cursor: Default::default(),
            },
            hold,
            static_kw: sc.spec.plant.interconnect_limit_kw.unwrap_or(f64::INFINITY),
        }))
    }

    /// The limit in force at Unix `t_unix`, steps taken in order, kW.
    #[inline]
    pub(super) fn next(&mut self, t_unix: f64) -> f64 {
        let at = self.f.seek(t_unix);
        let ys = &self.f.samples.s.columns[self.col].1;
        let v = match (self.hold, at) {
            (true, Some((j, w))) => {
                // The last stamp at or before t (the cursor stops at the last pair; a weight
                // of 1 is the pair's later stamp reached).
                if w >= 1.0 && self.f.samples.s.t_unix_s[j + 1] <= t_unix {
                    ys[j + 1]
                } else {
                    ys[j]
                }
            }
            _ => self.f.value(ys, at),
        };
        v.min(self.static_kw)
    }
}

/// The dynamic export limit of `sc` in force at `t_s` s after the run's start (with the static
/// one folded in), kW; `None` when the scenario has no dynamic limit. For one decision
/// (`hwb decide`) without generating the run's inputs up to it.
pub fn dynamic_limit_at(sc: &Scenario, t_s: f64) -> Result<Option<f64>> {
    let n = sc.n_steps;
    let t0 = sc.t0_unix_s;
    let t_last = t0 + (n.saturating_sub(1)) as f64 * sc.dt_s();
    Ok(LimitGen::of(sc, t0, t_last, sc.spec.inputs.max_gap_s)?.map(|mut g| g.next(t0 + t_s)))
}
