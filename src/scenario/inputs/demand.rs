//! Demand generators: constant, step, ramp, a REG-A-like regulation signal and files.

use super::{FileColumns, Samples, count};
use crate::data::{self, COL_POWER, COL_SIGNAL, TimeSeries};
use crate::error::{Error, Result};
use crate::rng::Rng;
use crate::scenario::{DemandSpec, FileTimeFormat, Scenario, parse_instant};

/// How a demand file's column maps to kW.
pub(super) enum DemandMap {
    Rega { base_kw: f64, band_kw: f64 },
    Scale(f64),
}

/// The demand generator of a run, stepped in order.
pub(super) enum DemandGen {
    Constant(f64),
    Step(f64, f64, f64),
    Ramp(f64, f64, f64, f64),
    Rega {
        g: RegaGen,
        pair: ((f64, f64), (f64, f64)),
        j: usize,
        total: usize,
        base: crate::scenario::RegulationBase,
        band_kw: f64,
    },
    File {
        f: FileColumns,
        col: usize,
        map: DemandMap,
    },
}

/// REG-A-like regulation signal in [-1, 1] at 2-s resolution over `[0, duration_s]`.
///
/// Real REG-A is an AGC signal: it holds a target for minutes and slews toward the next at a
/// limited rate, and over a day it need not integrate to zero. So: targets drawn around `bias`
/// (spread 0.6, clipped), each held U(hold) s; the signal approaches its target with a 20-s
/// time constant, slewing at most `2 / full_swing_s` per second; a small AR(1) texture
/// (sigma 0.02, 30 s) is added; the result is clipped to [-1, 1].
#[cfg(test)]
pub fn rega_like(
    rng: &mut Rng,
    duration_s: f64,
    bias: f64,
    hold: [f64; 2],
    full_swing_s: f64,
) -> Vec<(f64, f64)> {
    let n = count(duration_s / REGA_STEP_S) + 2;
    let mut g = RegaGen::new(rng.clone(), bias, hold, full_swing_s);
    (0..n).map(|_| g.next_sample()).collect()
}

/// Internal step of the REG-A-like signal, s.
const REGA_STEP_S: f64 = 2.0;

/// The REG-A-like signal, one 2-s sample at a time (so a year-long demand needs no 2-s array).
pub(super) struct RegaGen {
    rng: Rng,
    bias: f64,
    hold: [f64; 2],
    max_slew: f64,
    k_track: f64,
    phi: f64,
    tex_sigma: f64,
    i: usize,
    s: f64,
    target: f64,
    next_switch: f64,
    texture: f64,
}

impl RegaGen {
    fn new(rng: Rng, bias: f64, hold: [f64; 2], full_swing_s: f64) -> Self {
        let step = REGA_STEP_S;
        let phi = (-step / 30.0f64).exp();
        RegaGen {
            rng,
            bias,
            hold,
            max_slew: 2.0 / full_swing_s * step,
            k_track: 1.0 - (-step / 20.0f64).exp(),
            phi,
            tex_sigma: 0.02 * (1.0 - phi * phi).sqrt(),
            i: 0,
            s: bias,
            target: bias,
            next_switch: 0.0,
            texture: 0.0,
        }
    }

    fn next_sample(&mut self) -> (f64, f64) {
        let t = self.i as f64 * REGA_STEP_S;
        if t >= self.next_switch {
            self.target = (self.bias + 0.6 * self.rng.normal()).clamp(-1.0, 1.0);
            self.next_switch = t + self
                .rng
                .uniform_in(self.hold[0], self.hold[1].max(self.hold[0] + 1e-9));
        }
        self.s += (self.k_track * (self.target - self.s)).clamp(-self.max_slew, self.max_slew);
        self.texture = self.phi * self.texture + self.tex_sigma * self.rng.normal();
        self.i += 1;
        (t, (self.s + self.texture).clamp(-1.0, 1.0))
    }
}

impl DemandGen {
    /// The demand at `t` s after start (Unix `t_unix`), steps taken in order.
    #[inline]
    pub(super) fn next(&mut self, t: f64, t_unix: f64) -> f64 {
        match self {
            DemandGen::Constant(p) => *p,
            DemandGen::Step(before, after, at) => {
                if t < *at {
                    *before
                } else {
                    *after
                }
            }
            DemandGen::Ramp(from, to, start, end) => {
                let w = ((t - *start) / (*end - *start)).clamp(0.0, 1.0);
                *from + (*to - *from) * w
            }
            DemandGen::Rega {
                g,
                pair,
                j,
                total,
                base,
                band_kw,
            } => {
                // The 2-s signal linearly interpolated as resample_linear would: the last
                // sample pair at or before t, never past the signal's end.
                while *j + 2 < *total && pair.1.0 <= t {
                    pair.0 = pair.1;
                    pair.1 = g.next_sample();
                    *j += 1;
                }
                let (a, b) = *pair;
                let w = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
                let sig = a.1 + (b.1 - a.1) * w;
                (base.at(t) + *band_kw * sig).max(0.0)
            }
            DemandGen::File { f, col, map } => {
                let at = f.seek(t_unix);
                let x = f.value(&f.samples.s.columns[*col].1, at);
                match map {
                    DemandMap::Rega { base_kw, band_kw } => (*base_kw + *band_kw * x).max(0.0),
                    DemandMap::Scale(s) => x * *s,
                }
            }
        }
    }
}

/// The demand generator of `sc` for a run from Unix `t0` to `t_last`.
pub(super) fn demand_gen(
    sc: &Scenario,
    t0: f64,
    t_last: f64,
    max_gap: Option<f64>,
) -> Result<DemandGen> {
    // Demand files are not repeated with the weather.
    let file = |s: TimeSeries| -> Result<FileColumns> {
        s.check_window(t0, t_last, max_gap)?;
        Ok(FileColumns {
            samples: Samples::new(s, false),
            cursor: Default::default(),
        })
    };
    let duration = sc.spec.time.duration_s;
    let locate = |e: Error| crate::scenario::locate(e, &sc.text, &sc.path);
    Ok(match &sc.spec.demand {
        // No reference: the limit, or unlimited (only the Generic rules run then).
        DemandSpec::None => {
            DemandGen::Constant(sc.spec.plant.interconnect_limit_kw.unwrap_or(f64::INFINITY))
        }
        DemandSpec::Constant { power_kw } => DemandGen::Constant(*power_kw),
        DemandSpec::Step {
            before_kw,
            after_kw,
            at_s,
        } => DemandGen::Step(*before_kw, *after_kw, *at_s),
        DemandSpec::Ramp {
            from_kw,
            to_kw,
            start_s,
            end_s,
        } => DemandGen::Ramp(*from_kw, *to_kw, *start_s, *end_s),
        DemandSpec::Rega {
            band_kw,
            bias,
            hold_s,
            full_swing_s,
            seed_offset,
            ..
        } => {
            let mut rng =
                Rng::substream(sc.spec.time.seed.wrapping_add(*seed_offset), "demand.rega");
            let b = match bias {
                Some(b) => *b,
                None => rng.uniform_in(-0.25, 0.25),
            };
            let total = count(duration / REGA_STEP_S) + 2;
            let mut g = RegaGen::new(rng, b, *hold_s, *full_swing_s);
            let pair = (g.next_sample(), g.next_sample());
            DemandGen::Rega {
                g,
                pair,
                j: 0,
                total,
                base: sc
                    .regulation_base()
                    .ok_or_else(|| Error::internal("a REG-A demand has a regulation base"))?,
                band_kw: *band_kw,
            }
        }
        DemandSpec::RegaFile {
            path,
            column,
            day_index,
            base_kw,
            band_kw,
            day_start_utc,
        } => {
            let day0 = match day_start_utc {
                Some(d) => parse_instant("demand.rega_file.day_start_utc", d).map_err(locate)?,
                None => (t0 / 86_400.0).floor() * 86_400.0,
            };
            let col = match column {
                Some(c) => data::RegaColumn::Name(c.clone()),
                None => data::RegaColumn::Index(day_index.unwrap_or(0)),
            };
            let f = file(data::read_rega(&sc.resolve(path), &col, day0)?)?;
            DemandGen::File {
                col: f.samples.column(COL_SIGNAL)?,
                f,
                map: DemandMap::Rega {
                    base_kw: *base_kw,
                    band_kw: *band_kw,
                },
            }
        }
        DemandSpec::File {
            path,
            time_column,
            power_column,
            time_format,
            anchor_utc,
            scale,
        } => {
            let csv = TimedCsv {
                prefix: "demand.file",
                path,
                time_column,
                value_column: power_column,
                time_format: *time_format,
                anchor_utc: anchor_utc.as_deref(),
            };
            let s = read_timed_csv(sc, csv, data::Range::of(&crate::limits::DEMAND), t0)?;
            // The scaled demand must stay a power the plant models can carry.
            let peak = s.columns[0].1.iter().fold(0.0_f64, |m, v| m.max(*v));
            if peak * scale > crate::limits::POWER_MAX_KW {
                return Err(locate(Error::invalid(
                    "demand.file.scale",
                    format!(
                        "scales the file's peak of {} to {} kW, above the ceiling of {} kW",
                        crate::error::short(peak),
                        crate::error::short(peak * scale),
                        crate::error::short(crate::limits::POWER_MAX_KW)
                    ),
                )));
            }
            let f = file(s)?;
            DemandGen::File {
                col: f.samples.column(COL_POWER)?,
                f,
                map: DemandMap::Scale(*scale),
            }
        }
    })
}

/// A timed CSV's file and columns, as a scenario table names them.
pub(super) struct TimedCsv<'a> {
    /// The table's key prefix, for errors (`demand.file`).
    pub(super) prefix: &'a str,
    /// The file, relative to the scenario.
    pub(super) path: &'a std::path::Path,
    /// The time column's name.
    pub(super) time_column: &'a str,
    /// The value column's name.
    pub(super) value_column: &'a str,
    /// How the time column reads.
    pub(super) time_format: FileTimeFormat,
    /// Where the file's first stamp is moved (ISO-8601), if anywhere.
    pub(super) anchor_utc: Option<&'a str>,
}

/// A CSV of one kW column against time (`[demand.file]`, `[plant.dynamic_limit]`, whose keys
/// `prefix` names): ISO stamps, moved so the first falls at `anchor_utc` if given, or seconds
/// after `anchor_utc` (default the run's start `t0`).
pub(super) fn read_timed_csv(
    sc: &Scenario,
    file: TimedCsv<'_>,
    range: data::Range,
    t0: f64,
) -> Result<TimeSeries> {
    let TimedCsv {
        prefix,
        path,
        time_column,
        value_column,
        time_format,
        anchor_utc,
    } = file;
    let anchor_t = match anchor_utc {
        Some(a) => Some(
            parse_instant(&format!("{prefix}.anchor_utc"), a)
                .map_err(|e| crate::scenario::locate(e, &sc.text, &sc.path))?,
        ),
        None => None,
    };
    let fmt = match time_format {
        FileTimeFormat::Iso => data::TimeFormat::ISO_UTC,
        FileTimeFormat::Seconds => data::TimeFormat::SecondsFrom {
            t0_unix_s: anchor_t.unwrap_or(t0),
        },
    };
    let mut s = data::read_power_csv(&sc.resolve(path), time_column, value_column, fmt, range)?;
    if let (FileTimeFormat::Iso, Some(a)) = (time_format, anchor_t) {
        let shift = a - s.t_unix_s[0];
        s.t_unix_s.iter_mut().for_each(|t| *t += shift);
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rega_like_is_bounded_slow_and_biased() {
        let mut rng = Rng::new(3);
        let sig = rega_like(&mut rng, 4.0 * 3600.0, 0.2, [60.0, 300.0], 300.0);
        assert!(sig.iter().all(|p| (-1.0..=1.0).contains(&p.1)));
        let mean = sig.iter().map(|p| p.1).sum::<f64>() / sig.len() as f64;
        assert!(mean.abs() > 0.02, "mean {mean}");
        // Minutes-scale: the 2-s increments are small against the range.
        let max_jump = sig
            .windows(2)
            .map(|w| (w[1].1 - w[0].1).abs())
            .fold(0.0, f64::max);
        assert!(max_jump < 0.1, "max 2-s jump {max_jump}");
        let mut rng2 = Rng::new(3);
        assert_eq!(
            sig,
            rega_like(&mut rng2, 4.0 * 3600.0, 0.2, [60.0, 300.0], 300.0)
        );
    }
}
