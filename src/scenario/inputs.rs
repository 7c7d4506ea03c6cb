//! Weather and demand on the simulation grid, built once per scenario and shared by every
//! supervisor's run (so all supervisors see bit-identical inputs).

use super::{DemandSpec, FileTimeFormat, Scenario, SolarInput, WindInput, parse_instant};
use crate::data::{
    self, COL_AIR_TEMP, COL_DHI, COL_DNI, COL_GHI, COL_POWER, COL_SIGNAL, TimeSeries,
};
use crate::error::{Error, Result};
use crate::interp::{CubicSpline, interp_table};
use crate::rng::Rng;

/// Inputs sampled at every plant step `t_k = t0 + k*dt`, `k = 0..n`.
#[derive(Debug, Clone, PartialEq)]
pub struct Inputs {
    /// Number of plant steps.
    pub n: usize,
    /// Plant step, s.
    pub dt_s: f64,
    /// Start, Unix s.
    pub t0_unix_s: f64,
    /// Free-stream hub-height wind speed, m/s.
    pub wind_speed_mps: Vec<f64>,
    /// Wind direction (from), deg.
    pub wind_dir_deg: Vec<f64>,
    /// Global horizontal irradiance, W/m2.
    pub ghi_w_m2: Vec<f64>,
    /// Direct normal irradiance, W/m2.
    pub dni_w_m2: Vec<f64>,
    /// Diffuse horizontal irradiance, W/m2.
    pub dhi_w_m2: Vec<f64>,
    /// Air temperature, deg C.
    pub air_temp_c: Vec<f64>,
    /// Wind speed at the PV array (cell temperature), m/s.
    pub array_wind_mps: Vec<f64>,
    /// Power demand, kW.
    pub demand_kw: Vec<f64>,
    /// The solar farm's availability (weather-only; computed once).
    pub pv: Option<crate::plant::exogenous::PvSeries>,
    /// The wind farm's wake factors (weather-only; computed once).
    pub wake: Option<crate::plant::exogenous::WakeSeries>,
}

impl Inputs {
    /// Time of step `k`, s after start.
    pub fn t_s(&self, k: usize) -> f64 {
        k as f64 * self.dt_s
    }
}

/// Builds the inputs of `sc`: reads files, generates seeded signals, resamples onto the grid.
pub fn build_inputs(sc: &Scenario) -> Result<Inputs> {
    let n = sc.n_steps;
    let dt = sc.dt_s();
    let t0 = sc.t0_unix_s;
    let t_last = t0 + (n.saturating_sub(1)) as f64 * dt;
    let seed = sc.spec.time.seed;
    let max_gap = sc.spec.inputs.max_gap_s;
    let locate = |e: Error| super::locate(e, &sc.text, &sc.path);

    let (wind_speed_mps, wind_dir_deg) = match &sc.spec.inputs.wind {
        None => (vec![0.0; n], vec![270.0; n]),
        Some(WindInput::Constant {
            speed_mps,
            direction_deg,
        }) => (vec![*speed_mps; n], vec![*direction_deg; n]),
        Some(WindInput::Synthetic {
            mean_mps,
            perturbation_mps,
            perturbation_period_s,
            jitter_fraction,
            sample_period_s,
            direction_deg,
        }) => {
            let mut rng = Rng::substream(seed, "wind.synthetic");
            let ws = synthetic_wind(
                &mut rng,
                *mean_mps,
                *perturbation_mps,
                *perturbation_period_s,
                *jitter_fraction,
                *sample_period_s,
                dt,
                n,
            );
            (ws, vec![*direction_deg; n])
        }
        Some(WindInput::HyconCsv { path, anchor_utc }) => {
            let mut s = data::read_wind_hycon(&sc.resolve(path))?;
            anchor(
                &mut s,
                anchor_utc.as_deref(),
                "inputs.wind.hycon_csv.anchor_utc",
            )
            .map_err(locate)?;
            wind_on_grid(&s, t0, t_last, dt, n, max_gap, sc.spec.inputs.repeat_daily)?
        }
        Some(WindInput::WhocCsv { path, anchor_utc }) => {
            let a = match anchor_utc {
                Some(a) => parse_instant("inputs.wind.whoc_csv.anchor_utc", a).map_err(locate)?,
                None => t0,
            };
            let s = data::read_wind_whoc(&sc.resolve(path), a)?;
            wind_on_grid(&s, t0, t_last, dt, n, max_gap, sc.spec.inputs.repeat_daily)?
        }
    };

    // A weather file: moved to its anchor, then onto the grid.
    let solar_file =
        |mut s: TimeSeries, anchor_utc: &Option<String>, field: &str| -> Result<[Vec<f64>; 5]> {
            anchor(&mut s, anchor_utc.as_deref(), field).map_err(locate)?;
            weather_on_grid(&s, t0, t_last, dt, n, max_gap, sc.spec.inputs.repeat_daily)
        };
    let weather = match &sc.spec.inputs.solar {
        None => None,
        Some(SolarInput::Constant {
            ghi_w_m2,
            dni_w_m2,
            dhi_w_m2,
            air_temp_c,
            wind_speed_mps,
        }) => Some([
            vec![*ghi_w_m2; n],
            vec![*dni_w_m2; n],
            vec![*dhi_w_m2; n],
            vec![*air_temp_c; n],
            vec![*wind_speed_mps; n],
        ]),
        Some(SolarInput::Srrl {
            path,
            utc_offset_override_h,
            anchor_utc,
        }) => {
            let s = data::read_weather_csv(
                &sc.resolve(path),
                &data::WeatherColumns::srrl(),
                *utc_offset_override_h,
            )?;
            Some(solar_file(s, anchor_utc, "inputs.solar.srrl.anchor_utc")?)
        }
        Some(SolarInput::Psm3 {
            path,
            utc_offset_override_h,
            anchor_utc,
        }) => {
            let (s, _) = data::read_psm3(&sc.resolve(path), *utc_offset_override_h)?;
            Some(solar_file(s, anchor_utc, "inputs.solar.psm3.anchor_utc")?)
        }
        Some(SolarInput::WeatherCsv {
            path,
            time_column,
            ghi_column,
            dni_column,
            dhi_column,
            air_temp_column,
            wind_speed_column,
            utc_offset_override_h,
            anchor_utc,
        }) => {
            let cols = data::WeatherColumns {
                time: time_column.clone(),
                by_substring: false,
                ghi: ghi_column.clone(),
                dni: dni_column.clone(),
                dhi: dhi_column.clone(),
                air_temp: air_temp_column.clone(),
                wind: wind_speed_column.clone(),
            };
            let s = data::read_weather_csv(&sc.resolve(path), &cols, *utc_offset_override_h)?;
            Some(solar_file(
                s,
                anchor_utc,
                "inputs.solar.weather_csv.anchor_utc",
            )?)
        }
    };
    let [ghi_w_m2, dni_w_m2, dhi_w_m2, air_temp_c, array_wind_mps] = weather.unwrap_or_else(|| {
        [
            vec![0.0; n],
            vec![0.0; n],
            vec![0.0; n],
            vec![20.0; n],
            vec![1.0; n],
        ]
    });

    let demand_kw = build_demand(sc, n, dt, t0, t_last, max_gap)?;

    let mut inputs = Inputs {
        n,
        dt_s: dt,
        t0_unix_s: t0,
        wind_speed_mps,
        wind_dir_deg,
        ghi_w_m2,
        dni_w_m2,
        dhi_w_m2,
        air_temp_c,
        array_wind_mps,
        demand_kw,
        pv: None,
        wake: None,
    };
    crate::plant::exogenous::compute(sc, &mut inputs)?;
    Ok(inputs)
}

fn anchor(s: &mut TimeSeries, anchor_utc: Option<&str>, field: &str) -> Result<()> {
    if let Some(a) = anchor_utc {
        let at = parse_instant(field, a)?;
        let shift = at - s.t_unix_s[0];
        for t in s.t_unix_s.iter_mut() {
            *t += shift;
        }
    }
    Ok(())
}

fn wind_on_grid(
    s: &TimeSeries,
    t0: f64,
    t_last: f64,
    dt: f64,
    n: usize,
    max_gap: Option<f64>,
    repeat_daily: bool,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let s = tiled_if(s, t_last, repeat_daily);
    let s = s.as_ref();
    s.check_window(t0, t_last, max_gap)?;
    Ok((
        s.resample(data::COL_WIND_SPEED, t0, dt, n)?,
        s.resample_angle_deg(data::COL_WIND_DIR, t0, dt, n)?,
    ))
}

/// `s`, tiled by whole days up to `t_last` when `repeat_daily`.
fn tiled_if(s: &TimeSeries, t_last: f64, repeat_daily: bool) -> std::borrow::Cow<'_, TimeSeries> {
    if repeat_daily {
        std::borrow::Cow::Owned(tile_daily(s, t_last))
    } else {
        std::borrow::Cow::Borrowed(s)
    }
}

/// Tiles `s` by whole days until it covers `t_last` (`[inputs] repeat_daily`).
fn tile_daily(s: &TimeSeries, t_last: f64) -> TimeSeries {
    const DAY: f64 = 86_400.0;
    let (Some(&first), Some(&last)) = (s.t_unix_s.first(), s.t_unix_s.last()) else {
        return s.clone();
    };
    let span = last - first;
    let step = if s.t_unix_s.len() > 1 {
        span / (s.t_unix_s.len() - 1) as f64
    } else {
        DAY
    };
    // The period: the whole days the file spans, counting its last sample's interval.
    let period = ((span + step) / DAY).ceil().max(1.0) * DAY;
    let mut out = s.clone();
    let mut k = 1.0;
    while out.t_unix_s.last().copied().unwrap_or(f64::INFINITY) < t_last {
        for i in 0..s.t_unix_s.len() {
            let t = s.t_unix_s[i] + k * period;
            if t > *out.t_unix_s.last().unwrap_or(&f64::NEG_INFINITY) {
                out.t_unix_s.push(t);
                out.lines.push(s.lines[i]);
                for (c, src) in out.columns.iter_mut().zip(&s.columns) {
                    c.1.push(src.1[i]);
                }
            }
        }
        k += 1.0;
    }
    out
}

fn weather_on_grid(
    s: &TimeSeries,
    t0: f64,
    t_last: f64,
    dt: f64,
    n: usize,
    max_gap: Option<f64>,
    repeat_daily: bool,
) -> Result<[Vec<f64>; 5]> {
    let s = tiled_if(s, t_last, repeat_daily);
    let s = s.as_ref();
    s.check_window(t0, t_last, max_gap)?;
    // Without a wind column the array sees 1 m/s (documented default of the cell temperature).
    let wind = if s.has(data::COL_ARRAY_WIND) {
        s.resample(data::COL_ARRAY_WIND, t0, dt, n)?
    } else {
        vec![1.0; n]
    };
    Ok([
        s.resample(COL_GHI, t0, dt, n)?,
        s.resample(COL_DNI, t0, dt, n)?,
        s.resample(COL_DHI, t0, dt, n)?,
        s.resample(COL_AIR_TEMP, t0, dt, n)?,
        wind,
    ])
}

/// The paper's synthetic wind: the mean perturbed every `period` by U(-a, a) (knots, linearly
/// joined), sampled every `sample` s with relative jitter U(-j, j), and a natural cubic spline
/// through the samples evaluated on the grid. Clamped at 0.
#[allow(clippy::too_many_arguments)]
fn synthetic_wind(
    rng: &mut Rng,
    mean: f64,
    a: f64,
    period: f64,
    j: f64,
    sample: f64,
    dt: f64,
    n: usize,
) -> Vec<f64> {
    let duration = n as f64 * dt;
    // Knots and samples extend one spacing beyond both ends so the spline has no end effects
    // inside the run.
    let n_knots = (duration / period).ceil() as usize + 3;
    let knot_t: Vec<f64> = (0..n_knots).map(|i| (i as f64 - 1.0) * period).collect();
    let knot_v: Vec<f64> = (0..n_knots).map(|_| mean + rng.uniform_in(-a, a)).collect();
    let n_samp = (duration / sample).ceil() as usize + 3;
    let st: Vec<f64> = (0..n_samp).map(|i| (i as f64 - 1.0) * sample).collect();
    let sv: Vec<f64> = st
        .iter()
        .map(|&t| {
            let level = interp_table(&knot_t, &knot_v, t, knot_v[0], knot_v[n_knots - 1]);
            level * (1.0 + rng.uniform_in(-j, j))
        })
        .collect();
    let spline = CubicSpline::natural(&st, &sv);
    (0..n)
        .map(|k| spline.eval(k as f64 * dt).max(0.0))
        .collect()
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
    let n = (duration_s / REGA_STEP_S).ceil() as usize + 2;
    let mut g = RegaGen::new(rng, bias, hold, full_swing_s);
    (0..n).map(|_| g.next_sample()).collect()
}

/// Internal step of the REG-A-like signal, s.
const REGA_STEP_S: f64 = 2.0;

/// The REG-A-like signal, one 2-s sample at a time (so a year-long demand needs no 2-s array).
struct RegaGen<'a> {
    rng: &'a mut Rng,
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

impl<'a> RegaGen<'a> {
    fn new(rng: &'a mut Rng, bias: f64, hold: [f64; 2], full_swing_s: f64) -> Self {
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

/// The REG-A-like signal of `duration_s` linearly interpolated onto `n` steps of `dt` — the same
/// values as resampling [`rega_like`], generated as it goes.
fn rega_on_grid(
    rng: &mut Rng,
    duration_s: f64,
    bias: f64,
    hold: [f64; 2],
    full_swing_s: f64,
    dt: f64,
    n: usize,
) -> Vec<f64> {
    let total = (duration_s / REGA_STEP_S).ceil() as usize + 2;
    let mut g = RegaGen::new(rng, bias, hold, full_swing_s);
    let (mut a, mut b) = (g.next_sample(), g.next_sample());
    let mut j = 0usize; // index of `a`
    let mut out = Vec::with_capacity(n);
    for k in 0..n {
        let t = k as f64 * dt;
        // As resample_linear: the last sample pair at or before t, never past the signal's end.
        while j + 2 < total && b.0 <= t {
            a = b;
            b = g.next_sample();
            j += 1;
        }
        let w = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
        out.push(a.1 + (b.1 - a.1) * w);
    }
    out
}

fn build_demand(
    sc: &Scenario,
    n: usize,
    dt: f64,
    t0: f64,
    t_last: f64,
    max_gap: Option<f64>,
) -> Result<Vec<f64>> {
    let duration = sc.spec.time.duration_s;
    let locate = |e: Error| super::locate(e, &sc.text, &sc.path);
    let grid = |f: &dyn Fn(f64) -> f64| (0..n).map(|k| f(k as f64 * dt)).collect::<Vec<f64>>();
    Ok(match &sc.spec.demand {
        DemandSpec::Constant { power_kw } => vec![*power_kw; n],
        DemandSpec::Step {
            before_kw,
            after_kw,
            at_s,
        } => grid(&|t| if t < *at_s { *before_kw } else { *after_kw }),
        DemandSpec::Ramp {
            from_kw,
            to_kw,
            start_s,
            end_s,
        } => grid(&|t| {
            let w = ((t - start_s) / (end_s - start_s)).clamp(0.0, 1.0);
            from_kw + (to_kw - from_kw) * w
        }),
        DemandSpec::Rega {
            base_kw,
            band_kw,
            base_profile_kw,
            bias,
            hold_s,
            full_swing_s,
            seed_offset,
        } => {
            let mut rng =
                Rng::substream(sc.spec.time.seed.wrapping_add(*seed_offset), "demand.rega");
            let b = match bias {
                Some(b) => *b,
                None => rng.uniform_in(-0.25, 0.25),
            };
            let s = rega_on_grid(&mut rng, duration, b, *hold_s, *full_swing_s, dt, n);
            let pt: Vec<f64> = base_profile_kw.iter().map(|p| p[0]).collect();
            let pv: Vec<f64> = base_profile_kw.iter().map(|p| p[1]).collect();
            (0..n)
                .map(|k| {
                    let t = k as f64 * dt;
                    let base = if pt.is_empty() {
                        *base_kw
                    } else {
                        interp_table(&pt, &pv, t, pv[0], pv[pv.len() - 1])
                    };
                    (base + band_kw * s[k]).max(0.0)
                })
                .collect()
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
            let s = data::read_rega(&sc.resolve(path), &col, day0)?;
            s.check_window(t0, t_last, max_gap)?;
            s.resample(COL_SIGNAL, t0, dt, n)?
                .into_iter()
                .map(|x| (base_kw + band_kw * x).max(0.0))
                .collect()
        }
        DemandSpec::File {
            path,
            time_column,
            power_column,
            time_format,
            anchor_utc,
            scale,
        } => {
            let anchor_t = match anchor_utc {
                Some(a) => Some(parse_instant("demand.file.anchor_utc", a).map_err(locate)?),
                None => None,
            };
            let fmt = match time_format {
                FileTimeFormat::Iso => data::TimeFormat::ISO_UTC,
                FileTimeFormat::Seconds => data::TimeFormat::SecondsFrom {
                    t0_unix_s: anchor_t.unwrap_or(t0),
                },
            };
            let range = data::Range::hard(0.0, 1e9);
            let mut s =
                data::read_power_csv(&sc.resolve(path), time_column, power_column, fmt, range)?;
            if let (FileTimeFormat::Iso, Some(a)) = (time_format, anchor_t) {
                let shift = a - s.t_unix_s[0];
                s.t_unix_s.iter_mut().for_each(|t| *t += shift);
            }
            s.check_window(t0, t_last, max_gap)?;
            s.resample(COL_POWER, t0, dt, n)?
                .into_iter()
                .map(|x| x * scale)
                .collect()
        }
    })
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

    #[test]
    fn synthetic_wind_stays_near_its_mean() {
        let mut rng = Rng::new(9);
        let ws = synthetic_wind(&mut rng, 8.0, 2.0, 600.0, 0.05, 30.0, 1.0, 3600);
        let mean = ws.iter().sum::<f64>() / ws.len() as f64;
        assert!((mean - 8.0).abs() < 2.0);
        assert!(ws.iter().all(|v| *v > 4.0 && *v < 12.0));
    }
}
