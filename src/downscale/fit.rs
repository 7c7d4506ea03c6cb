//! Fitting the variability process to measured high-resolution irradiance, and checking the
//! fitted process against measurements it was not fitted on.
//!
//! The measurements reachable here are 1-min GHI: the BSRN Payerne month (June 2016, whole
//! W/m2) and NREL SRRL, Golden CO (the Hercules 2024-06-24 afternoon and the MIDC 2018-10-14
//! day). The Hercules "1-s" SRRL file is those 1-min values linearly interpolated (its second
//! differences vanish except every 60 s), so no sub-minute statistic can be fitted or
//! validated from it; the cloud-edge time constant stays the declared default and is reported
//! as not fitted.
//!
//! Method: the clear-sky index of each minute against Haurwitz at the site; 30-min windows
//! centred on the half hours, classed from their mean index and their neighbours'
//! ([`super::Class::of`], the same rule the generator applies to the NSRDB file); per class:
//! - the swing of a window, twice the index's standard deviation in it (what a half-sunny
//!   telegraph needs for the window's variance), as a line in the window's 30-min jump, with
//!   the log spread of the windows about that line;
//! - the dwells: runs above and below the window's mid level, with a hysteresis of a quarter
//!   of its 5–95 % range, so wiggles are not counted as cloud edges;
//! - the texture: the robust (median absolute deviation) variance of the index's increments
//!   relative to its level, away from the edges, at one and five samples, giving an
//!   Ornstein–Uhlenbeck level and time constant (at most 120 s: slower variation is the base
//!   index's and the telegraph's); `texture_sd` is the median window's, `texture_spread` the
//!   log spread of the windows' levels.

use super::irradiance::{
    Class, ClassParams, IrradianceDownscaler, IrradianceParams, NsrdbIrradiance,
};
use crate::error::{Error, Result};
use crate::rng::Rng;
use crate::solar::clearsky::haurwitz_ghi_w_m2;
use crate::solar::{Site, position};

/// Smallest clear-sky GHI of a minute used in fits and ramps, W/m2 (low sun: the index is the
/// ratio of small numbers).
pub const MIN_CLEAR_W_M2: f64 = 150.0;

/// A measured day: Unix times of the minutes (uniform) and their GHI, W/m2, at `site`.
#[derive(Debug, Clone)]
pub struct Measured {
    /// What it is (for reports).
    pub label: String,
    /// Unix s.
    pub t_unix_s: Vec<f64>,
    /// GHI, W/m2.
    pub ghi_w_m2: Vec<f64>,
    /// The site.
    pub site: Site,
    /// The resolution the file records GHI at, W/m2 (BSRN: whole W/m2), if coarser than
    /// its decimals suggest: generated minutes are rounded to it before they are compared,
    /// as the instrument's record would be.
    pub resolution_w_m2: Option<f64>,
}

impl Measured {
    /// Haurwitz clear-sky GHI of each sample, W/m2.
    pub fn clear_sky(&self) -> Vec<f64> {
        self.t_unix_s
            .iter()
            .map(|t| {
                let p = position::sun_position(*t, &self.site, 15.0);
                haurwitz_ghi_w_m2(p.apparent_zenith_deg.to_radians().cos())
            })
            .collect()
    }

    /// The sample spacing, s (uniform, at most a minute: the statistics are of minutes).
    pub fn step_s(&self) -> Result<f64> {
        let dt = super::irradiance::uniform_spacing(&self.t_unix_s)
            .map_err(|e| Error::invalid("time", format!("{}: {}", self.label, e.message)))?;
        if dt > 60.0 {
            return Err(Error::invalid(
                "time",
                format!(
                    "{}: samples {dt} s apart; the fit needs at most 60 s",
                    self.label
                ),
            ));
        }
        Ok(dt)
    }

    /// The 30-min centred means of the day as a file the downscaler reads (GHI, a clear sky of
    /// Haurwitz's means, DHI half the GHI — only GHI is compared), for whole windows with the
    /// sun up throughout.
    pub fn as_half_hours(&self) -> Result<NsrdbIrradiance> {
        let dt = self.step_s()?;
        let per = crate::num::floor_index((1800.0 / dt).round(), 1 << 20).max(1);
        let cs = self.clear_sky();
        // Windows aligned on the half hours: the first sample at hh:45 or hh:15.
        let first = (0..self.t_unix_s.len())
            .find(|&i| (self.t_unix_s[i] - 900.0).rem_euclid(1800.0) < dt / 2.0)
            .ok_or_else(|| Error::invalid("time", "no half-hour window in the measurements"))?;
        let mut out = NsrdbIrradiance {
            t_unix_s: Vec::new(),
            ghi_w_m2: Vec::new(),
            dhi_w_m2: Vec::new(),
            clearsky_ghi_w_m2: Vec::new(),
            clearsky_dni_w_m2: Vec::new(),
            air_temp_c: Vec::new(),
            source: None,
        };
        let mut i = first;
        while i + per <= self.t_unix_s.len() {
            let g = self.ghi_w_m2[i..i + per].iter().sum::<f64>() / per as f64;
            let c = cs[i..i + per].iter().sum::<f64>() / per as f64;
            out.t_unix_s.push(self.t_unix_s[i] + 900.0);
            out.ghi_w_m2.push(g);
            out.dhi_w_m2.push(g / 2.0);
            out.clearsky_ghi_w_m2.push(c.max(g));
            // Only GHI is compared: the beam is left unbounded but by the atmosphere's top.
            out.clearsky_dni_w_m2
                .push(crate::solar::position::extraterrestrial_w_m2(0.983));
            out.air_temp_c.push(15.0);
            i += per;
        }
        if out.t_unix_s.len() < 2 {
            return Err(Error::invalid(
                "time",
                format!(
                    "{}: fewer than two whole half hours of measurements",
                    self.label
                ),
            ));
        }
        Ok(out)
    }
}

/// Per-class statistics gathered from measured windows.
#[derive(Debug, Clone, Default)]
struct Gathered {
    windows: usize,
    swing: Vec<f64>,
    jump: Vec<f64>,
    above_runs_s: Vec<f64>,
    below_runs_s: Vec<f64>,
    /// Robust variance of the relative index increments at lag 1 and at [`TEXTURE_LAG`].
    texture_var_1: Vec<f64>,
    texture_var_l: Vec<f64>,
}

/// The longer lag (in samples) of the texture's increments: two lags give its level and time
/// constant.
const TEXTURE_LAG: usize = 5;
/// The swing of a window is between its `SWING_Q`-th and `(100 - SWING_Q)`-th percentiles (a
/// wide pair: a window mostly sunny with a few shadows still has their depth).
const SWING_Q: usize = 5;
/// Longest time constant of the texture, s (slower variation is the base index's and the
/// telegraph's, and a slow texture would move the interval's mean).
const TEXTURE_MAX_S: f64 = 120.0;

/// The standard deviation of `ln(v^power)` over the positive values of `v` (0 with fewer than
/// three).
fn log_sd(v: &[f64], power: f64) -> f64 {
    let l: Vec<f64> = v
        .iter()
        .filter(|x| **x > 0.0)
        .map(|x| power * x.ln())
        .collect();
    if l.len() < 3 {
        return 0.0;
    }
    let m = l.iter().sum::<f64>() / l.len() as f64;
    (l.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (l.len() - 1) as f64).sqrt()
}

/// The median absolute deviation from the median (0 when empty).
fn median_abs_deviation(v: &[f64]) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    let med = |x: &mut Vec<f64>| {
        x.sort_by(f64::total_cmp);
        x[x.len() / 2]
    };
    let mut a = v.to_vec();
    let m = med(&mut a);
    let mut d: Vec<f64> = v.iter().map(|x| (x - m).abs()).collect();
    med(&mut d)
}

/// The Ornstein–Uhlenbeck process (standard deviation, time constant in s) whose increments
/// over `dt` and `lag × dt` have variances `v1` and `vl` (`None` without variability).
fn ou_from_increments(v1: f64, vl: f64, dt: f64, lag: usize) -> Option<(f64, f64)> {
    if !(v1 > 0.0 && vl.is_finite()) {
        return None;
    }
    let l = lag as f64;
    // Var(lag) / Var(1) = (1 - e^{-l a}) / (1 - e^{-a}), a = dt / tau: l at a -> 0 (a random
    // walk), 1 at a -> inf (white); bisection on a in log space.
    let ratio = (vl / v1).clamp(1.0 + 1e-9, l - 1e-9);
    let f = |a: f64| (1.0 - (-l * a).exp()) / (1.0 - (-a).exp());
    let (mut lo, mut hi) = (1e-6f64.ln(), 50f64.ln());
    for _ in 0..100 {
        let mid = (lo + hi) / 2.0;
        if f(mid.exp()) > ratio {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    // Slower than TEXTURE_MAX_S is the base index's and the telegraph's share of the variance
    // (the texture's level is then set by the short increments alone).
    let a = ((lo + hi) / 2.0).exp().max(dt / TEXTURE_MAX_S);
    let sd = (v1 / (2.0 * (1.0 - (-a).exp()))).sqrt();
    Some((sd, dt / a))
}

/// What a fit found: the parameters and, per class, how many 30-min windows informed them.
#[derive(Debug, Clone, PartialEq)]
pub struct Fit {
    /// The fitted parameters (classes without windows keep `start`'s).
    pub params: IrradianceParams,
    /// Windows of each class (clear, broken, overcast).
    pub windows: [usize; 3],
}

/// Fits the variability of each class to measured days, starting from `start` (kept where a
/// class has no window, and for the edge time constant, which 1-min data cannot resolve).
pub fn fit(days: &[Measured], start: &IrradianceParams) -> Result<Fit> {
    let mut g: [Gathered; 3] = Default::default();
    for day in days {
        let dt = day.step_s()?;
        let half = day.as_half_hours()?;
        let cs = day.clear_sky();
        let idx = |j: usize| half.ghi_w_m2[j] / half.clearsky_ghi_w_m2[j].max(1e-9);
        for j in 1..half.t_unix_s.len().saturating_sub(1) {
            let start_t = half.t_unix_s[j] - 900.0;
            let i0 = day
                .t_unix_s
                .iter()
                .position(|t| (t - start_t).abs() < dt / 2.0);
            let Some(i0) = i0 else { continue };
            let per = crate::num::floor_index((1800.0 / dt).round(), 1 << 20).max(10);
            if i0 + per > day.t_unix_s.len() || cs[i0..i0 + per].iter().any(|c| *c < MIN_CLEAR_W_M2)
            {
                continue;
            }
            let k: Vec<f64> = (i0..i0 + per).map(|i| day.ghi_w_m2[i] / cs[i]).collect();
            let class = Class::of(idx(j - 1), idx(j), idx(j + 1));
            let slot = &mut g[class as usize];
            slot.windows += 1;
            let mut sorted = k.clone();
            sorted.sort_by(f64::total_cmp);
            let (q10, q90) = (
                sorted[per * SWING_Q / 100],
                sorted[per * (100 - SWING_Q) / 100],
            );
            // The swing whose telegraph (about half sunny) has the window's variance: twice its
            // standard deviation (the percentiles below only place the dwells' threshold).
            let km = k.iter().sum::<f64>() / per as f64;
            let sd = (k.iter().map(|v| (v - km).powi(2)).sum::<f64>() / per as f64).sqrt();
            slot.swing.push(2.0 * sd);
            slot.jump
                .push(((idx(j) - idx(j - 1)).abs() + (idx(j + 1) - idx(j)).abs()) / 2.0);
            // Dwells: runs above / below the mid level, with a hysteresis of a quarter of the
            // swing so that the texture's wiggles across the mid level are not counted as
            // cloud edges.
            let mid = (q10 + q90) / 2.0;
            let band = (q90 - q10) / 4.0;
            let mut above = k[0] > mid;
            let mut run_start = 0;
            // Samples next to an edge (its increments belong to the telegraph, not the texture).
            let mut near_edge = vec![false; per];
            for (i, v) in k.iter().enumerate().skip(1) {
                let flip = if above {
                    *v < mid - band
                } else {
                    *v > mid + band
                };
                if flip {
                    for e in near_edge
                        .iter_mut()
                        .take((i + 2).min(per))
                        .skip(i.saturating_sub(2))
                    {
                        *e = true;
                    }
                    // Runs cut by the window's edges are not dwells.
                    if run_start > 0 {
                        let len = (i - run_start) as f64 * dt;
                        if above {
                            slot.above_runs_s.push(len);
                        } else {
                            slot.below_runs_s.push(len);
                        }
                    }
                    above = !above;
                    run_start = i;
                }
            }
            // The texture from robust increments of the index relative to its level, away from
            // the edges (and the median absolute deviation ignores what edges remain).
            let level = (k.iter().sum::<f64>() / per as f64).max(0.05);
            for (lag, out) in [
                (1, &mut slot.texture_var_1),
                (TEXTURE_LAG, &mut slot.texture_var_l),
            ] {
                let inc: Vec<f64> = (lag..per)
                    .filter(|&i| !near_edge[i - lag..=i].iter().any(|e| *e))
                    .map(|i| (k[i] - k[i - lag]) / level)
                    .collect();
                if inc.len() < 4 {
                    continue;
                }
                let sd = 1.4826 * median_abs_deviation(&inc);
                out.push(sd * sd);
            }
        }
    }
    let mean = |v: &[f64]| (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64);
    let median = |v: &[f64]| {
        (!v.is_empty()).then(|| {
            let mut s = v.to_vec();
            s.sort_by(f64::total_cmp);
            s[s.len() / 2]
        })
    };
    let step = days.first().map_or(Ok(60.0), Measured::step_s)?;
    let fitted = |slot: &Gathered, base: &ClassParams| -> ClassParams {
        if slot.windows == 0 {
            return *base;
        }
        let texture = ou_from_increments(
            median(&slot.texture_var_1).unwrap_or(0.0),
            median(&slot.texture_var_l).unwrap_or(0.0),
            step,
            TEXTURE_LAG,
        );
        // swing = amplitude + amplitude_per_jump * jump, least squares, both non-negative.
        let (a, c) = line_fit(&slot.jump, &slot.swing).unwrap_or((base.amplitude, 0.0));
        // The spread of the windows about that line, in logs (a swing below 0.01 counted as
        // 0.01: a calm window is calm, not infinitely so).
        let ratios: Vec<f64> = slot
            .swing
            .iter()
            .zip(&slot.jump)
            .map(|(s, j)| s.max(0.01) / (a + c * j).max(0.01))
            .collect();
        let spread = if ratios.len() >= 3 {
            log_sd(&ratios, 1.0)
        } else {
            base.spread
        };
        ClassParams {
            amplitude: a.clamp(0.0, 1.5),
            amplitude_per_jump: c.clamp(0.0, 20.0),
            sunny_dwell_s: mean(&slot.above_runs_s).unwrap_or(base.sunny_dwell_s),
            shaded_dwell_s: mean(&slot.below_runs_s).unwrap_or(base.shaded_dwell_s),
            edge_s: base.edge_s,
            texture_sd: texture.map_or(0.0, |t| t.0).clamp(0.0, 1.0),
            texture_s: texture.map_or(base.texture_s, |t| t.1.clamp(step, 3600.0)),
            spread: spread.clamp(0.0, 3.0),
            texture_spread: log_sd(&slot.texture_var_1, 0.5).clamp(0.0, 3.0),
        }
    };
    Ok(Fit {
        params: IrradianceParams {
            clear: fitted(&g[0], &start.clear),
            broken: fitted(&g[1], &start.broken),
            overcast: fitted(&g[2], &start.overcast),
        },
        windows: [g[0].windows, g[1].windows, g[2].windows],
    })
}

/// The two-sample Kolmogorov–Smirnov distance: the largest gap between the empirical CDFs.
pub fn ks_distance(a: &[f64], b: &[f64]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return 1.0;
    }
    let (mut a, mut b) = (a.to_vec(), b.to_vec());
    a.sort_by(f64::total_cmp);
    b.sort_by(f64::total_cmp);
    let (mut i, mut j, mut d): (usize, usize, f64) = (0, 0, 0.0);
    while i < a.len() && j < b.len() {
        let x = a[i].min(b[j]);
        while i < a.len() && a[i] <= x {
            i += 1;
        }
        while j < b.len() && b[j] <= x {
            j += 1;
        }
        d = d.max((i as f64 / a.len() as f64 - j as f64 / b.len() as f64).abs());
    }
    d
}

/// Measured against generated: the day's 1-min ramps |ΔGHI| (W/m2 per min, minutes with the
/// clear sky above [`MIN_CLEAR_W_M2`]) and the variance of the clear-sky index per 30-min
/// window, with the generated series averaged to the measurement's minutes.
#[derive(Debug, Clone)]
pub struct Validation {
    /// The measured day.
    pub label: String,
    /// Measured 1-min ramps, W/m2.
    pub measured_ramps: Vec<f64>,
    /// Generated 1-min ramps, W/m2 (all seeds).
    pub generated_ramps: Vec<f64>,
    /// KS distance of the two.
    pub ks_1min: f64,
    /// Mean variance of the index per window, measured.
    pub measured_index_var: f64,
    /// The same, generated.
    pub generated_index_var: f64,
    /// The measured GHI and one generated realisation at the measurement's times, W/m2.
    pub day: (Vec<f64>, Vec<f64>, Vec<f64>),
}

/// Generates `day` from its own 30-min means with `params` (at `dt_s`, `seeds` realisations)
/// and compares the 1-min statistics with the measurement.
pub fn validate(
    day: &Measured,
    params: &IrradianceParams,
    dt_s: f64,
    seeds: u64,
) -> Result<Validation> {
    let half = day.as_half_hours()?;
    let step = day.step_s()?;
    let cs = day.clear_sky();
    // The measured minutes inside the half hours the generator covers.
    let (t_first, t_last) = (
        half.t_unix_s[0] - 900.0,
        half.t_unix_s[half.t_unix_s.len() - 1] + 900.0,
    );
    let inside: Vec<usize> = (0..day.t_unix_s.len())
        .filter(|&i| day.t_unix_s[i] >= t_first && day.t_unix_s[i] + step <= t_last)
        .collect();
    let measured: Vec<f64> = inside.iter().map(|&i| day.ghi_w_m2[i]).collect();
    let cs_in: Vec<f64> = inside.iter().map(|&i| cs[i]).collect();
    let mut generated_ramps = Vec::new();
    let mut gen_var = 0.0;
    let mut first_realisation = Vec::new();
    for seed in 0..seeds {
        let mut d = IrradianceDownscaler::new(
            half.clone(),
            day.site,
            *params,
            t_first,
            dt_s,
            Rng::substream(seed, "weather.validation"),
        )?;
        let sub = crate::num::floor_index((step / dt_s).round(), 1 << 20).max(1);
        let mut g = Vec::with_capacity(inside.len());
        for &i in &inside {
            // The minute's mean, as the measurement is.
            let k0 = crate::num::floor_index(
                ((day.t_unix_s[i] - t_first) / dt_s).round(),
                usize::MAX / 4,
            );
            let mut s = 0.0;
            for k in k0..k0 + sub {
                s += d.at(k)?.ghi_w_m2;
            }
            g.push(s / sub as f64);
        }
        if let Some(r) = day.resolution_w_m2.filter(|r| *r > 0.0) {
            g.iter_mut().for_each(|x| *x = (*x / r).round() * r);
        }
        generated_ramps.extend(minute_ramps(&g, &cs_in));
        gen_var += index_var_of(&g, &cs_in, step);
        if seed == 0 {
            first_realisation = g;
        }
    }
    let measured_ramps = minute_ramps(&measured, &cs_in);
    Ok(Validation {
        label: day.label.clone(),
        ks_1min: ks_distance(&measured_ramps, &generated_ramps),
        measured_index_var: index_var_of(&measured, &cs_in, step),
        generated_index_var: gen_var / seeds.max(1) as f64,
        measured_ramps,
        generated_ramps,
        day: (
            inside.iter().map(|&i| day.t_unix_s[i]).collect(),
            measured,
            first_realisation,
        ),
    })
}

/// |ΔGHI| between successive samples of `g` where the clear sky `cs` is at least
/// [`MIN_CLEAR_W_M2`] at both.
fn minute_ramps(g: &[f64], cs: &[f64]) -> Vec<f64> {
    (1..g.len())
        .filter(|&i| cs[i] >= MIN_CLEAR_W_M2 && cs[i - 1] >= MIN_CLEAR_W_M2)
        .map(|i| (g[i] - g[i - 1]).abs())
        .collect()
}

/// Mean variance of the clear-sky index over 30-min blocks of `g` (clear sky `cs`, spacing
/// `step` s), blocks with a low sun left out.
fn index_var_of(g: &[f64], cs: &[f64], step: f64) -> f64 {
    let per = crate::num::floor_index((1800.0 / step).round(), 1 << 20).max(1);
    let v: Vec<f64> = g
        .chunks(per)
        .zip(cs.chunks(per))
        .filter(|(_, c)| c.len() == per && c.iter().all(|x| *x >= MIN_CLEAR_W_M2))
        .map(|(gw, cw)| {
            let k: Vec<f64> = gw.iter().zip(cw).map(|(a, b)| a / b).collect();
            let m = k.iter().sum::<f64>() / k.len() as f64;
            k.iter().map(|x| (x - m).powi(2)).sum::<f64>() / k.len() as f64
        })
        .collect();
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Least-squares `y = a + c x` with `a, c ≥ 0` (a negative intercept is refitted through the
/// origin, a negative slope as the mean); `None` without data.
fn line_fit(x: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    let n = x.len().min(y.len());
    if n == 0 {
        return None;
    }
    let nf = n as f64;
    let (mx, my) = (x.iter().sum::<f64>() / nf, y.iter().sum::<f64>() / nf);
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    if n < 3 || sxx <= 0.0 {
        return Some((my, 0.0));
    }
    let c = sxy / sxx;
    let a = my - c * mx;
    if c < 0.0 {
        return Some((my, 0.0));
    }
    if a < 0.0 {
        let sx2: f64 = x.iter().map(|v| v * v).sum();
        let sxy0: f64 = x.iter().zip(y).map(|(a, b)| a * b).sum();
        return Some((0.0, if sx2 > 0.0 { sxy0 / sx2 } else { 0.0 }));
    }
    Some((a, c))
}

/// The measured SRRL minutes shipped in `dir` (`scenarios/data/solar`): the Hercules
/// 2024-06-24 afternoon (read as MST) and the MIDC 2018-10-14 day.
pub fn srrl_days(dir: &std::path::Path) -> Result<Vec<Measured>> {
    use crate::data::{self, COL_GHI};
    let site = Site {
        latitude_deg: 39.742,
        longitude_deg: -105.18,
        elevation_m: 1829.0,
    };
    let f = data::read_weather_csv(
        &dir.join("Flatirons_solar_data_sunset_1min.csv"),
        &data::WeatherColumns::srrl(),
        Some(-7.0),
    )?;
    let m = data::read_midc(&dir.join("midc_20181014.txt"), "Global PSP")?;
    Ok(vec![
        Measured {
            label: "SRRL 2024-06-24".into(),
            t_unix_s: f.t_unix_s.clone(),
            ghi_w_m2: f.get(COL_GHI)?.to_vec(),
            site,
            resolution_w_m2: None,
        },
        Measured {
            label: "MIDC SRRL 2018-10-14".into(),
            t_unix_s: m.t_unix_s.clone(),
            ghi_w_m2: m.get(COL_GHI)?.to_vec(),
            site,
            resolution_w_m2: None,
        },
    ])
}

/// Leave-one-day-out: for each day, the fit on the others (from [`IrradianceParams::unfitted`])
/// and its validation on that day at `dt_s` over `seeds` realisations.
pub fn leave_one_day_out(
    days: &[Measured],
    dt_s: f64,
    seeds: u64,
) -> Result<Vec<(Fit, Validation)>> {
    (0..days.len())
        .map(|test| {
            let train: Vec<Measured> = days
                .iter()
                .enumerate()
                .filter(|(i, _)| *i != test)
                .map(|(_, d)| d.clone())
                .collect();
            let f = fit(&train, &IrradianceParams::unfitted())?;
            let v = validate(&days[test], &f.params, dt_s, seeds)?;
            Ok((f, v))
        })
        .collect()
}

/// The days of a BSRN month (`bsrn-lr0100-pay0616.dat`, Payerne, June 2016) whose GHI is
/// complete while the sun is up, each as a measured day of 1-min means.
pub fn bsrn_days(path: &std::path::Path) -> Result<Vec<Measured>> {
    let m = crate::data::read_bsrn_lr0100(path)?;
    let site = Site {
        latitude_deg: m.latitude_deg,
        longitude_deg: m.longitude_deg,
        elevation_m: m.elevation_m,
    };
    let mut out = Vec::new();
    for (d, chunk) in m.t_unix_s.chunks(1440).enumerate() {
        let i0 = d * 1440;
        let ghi = &m.ghi_w_m2[i0..i0 + chunk.len()];
        let day = Measured {
            label: format!(
                "BSRN Payerne {}",
                crate::time::format_utc(chunk[0]).get(..10).unwrap_or("")
            ),
            t_unix_s: chunk.to_vec(),
            ghi_w_m2: ghi.to_vec(),
            site,
            // LR0100 records whole W/m2.
            resolution_w_m2: Some(1.0),
        };
        let cs = day.clear_sky();
        if chunk.len() == 1440 && ghi.iter().zip(&cs).all(|(g, c)| g.is_finite() || *c <= 0.0) {
            // Night minutes without data are dark.
            let mut day = day;
            day.ghi_w_m2.iter_mut().for_each(|g| {
                if !g.is_finite() {
                    *g = 0.0;
                }
            });
            out.push(day);
        }
    }
    Ok(out)
}

/// [`validate`] over several days, their ramps pooled and their index variances averaged.
pub fn validate_days(
    days: &[Measured],
    params: &IrradianceParams,
    dt_s: f64,
    seeds: u64,
) -> Result<Validation> {
    let mut all: Option<Validation> = None;
    let mut n = 0.0;
    for d in days {
        let v = validate(d, params, dt_s, seeds)?;
        n += 1.0;
        all = Some(match all {
            None => v,
            Some(mut a) => {
                a.measured_ramps.extend(v.measured_ramps);
                a.generated_ramps.extend(v.generated_ramps);
                a.measured_index_var += v.measured_index_var;
                a.generated_index_var += v.generated_index_var;
                a
            }
        });
    }
    let mut v = all.ok_or_else(|| Error::invalid("days", "no day to validate on"))?;
    v.measured_index_var /= n;
    v.generated_index_var /= n;
    v.ks_1min = ks_distance(&v.measured_ramps, &v.generated_ramps);
    v.label = format!("{} days from {}", days.len(), days[0].label);
    Ok(v)
}

/// The measured days the shipped variability is fitted on: the complete days of the BSRN
/// Payerne month and the two SRRL days, from `dir` (`scenarios/data/solar`).
pub fn all_measured_days(dir: &std::path::Path) -> Result<Vec<Measured>> {
    let mut days = bsrn_days(&dir.join(BSRN_FILE))?;
    days.extend(srrl_days(dir)?);
    Ok(days)
}

/// The BSRN month shipped in `scenarios/data/solar`.
pub const BSRN_FILE: &str = "bsrn-lr0100-pay0616.dat";

/// One out-of-sample check: what the process was fitted on, what it was tested on, the fit and
/// the comparison.
#[derive(Debug, Clone)]
pub struct Check {
    /// The training days.
    pub fitted_on: String,
    /// The test days.
    pub tested_on: String,
    /// The fit (on the training days only).
    pub fit: Fit,
    /// The comparison on the test days.
    pub validation: Validation,
}

/// The out-of-sample checks of the variability fit, each fitted from
/// [`IrradianceParams::unfitted`] on its training days only and generated at `dt_s` over
/// `seeds` realisations: the BSRN month split in halves (each way), the whole month tested on
/// the two SRRL days (another site and climate), and the SRRL days leave-one-out.
pub fn checks(dir: &std::path::Path, dt_s: f64, seeds: u64) -> Result<Vec<Check>> {
    let month = bsrn_days(&dir.join(BSRN_FILE))?;
    let srrl = srrl_days(dir)?;
    if month.len() < 4 {
        return Err(Error::invalid(
            "data",
            format!(
                "{BSRN_FILE}: {} complete days; at least 4 needed",
                month.len()
            ),
        ));
    }
    let span = |d: &[Measured]| {
        let date = |m: &Measured| {
            crate::time::format_utc(m.t_unix_s[0])
                .get(..10)
                .unwrap_or("")
                .to_string()
        };
        format!(
            "BSRN Payerne {}..{} ({} days)",
            date(&d[0]),
            date(&d[d.len() - 1]),
            d.len()
        )
    };
    let half = month.len() / 2;
    let (a, b) = month.split_at(half);
    let mut out = Vec::new();
    for (train, test) in [(a, b), (b, a)] {
        let fit = fit(train, &IrradianceParams::unfitted())?;
        let validation = validate_days(test, &fit.params, dt_s, seeds)?;
        out.push(Check {
            fitted_on: span(train),
            tested_on: span(test),
            fit,
            validation,
        });
    }
    let whole = fit(&month, &IrradianceParams::unfitted())?;
    for day in &srrl {
        out.push(Check {
            fitted_on: span(&month),
            tested_on: day.label.clone(),
            fit: whole.clone(),
            validation: validate(day, &whole.params, dt_s, seeds)?,
        });
    }
    for (fit, validation) in leave_one_day_out(&srrl, dt_s, seeds)? {
        let other = srrl
            .iter()
            .find(|d| d.label != validation.label)
            .map_or(String::new(), |d| d.label.clone());
        out.push(Check {
            fitted_on: other,
            tested_on: validation.label.clone(),
            fit,
            validation,
        });
    }
    Ok(out)
}
