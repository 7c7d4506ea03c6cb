//! The irradiance downscaler (see the module above for the method).

use crate::error::{Error, ErrorKind, Result};
use crate::rng::Rng;
use crate::solar::clearsky::{erbs_diffuse_fraction, haurwitz_ghi_w_m2};
use crate::solar::{Site, position};
use serde::{Deserialize, Serialize};

/// Largest clear-sky index the generated GHI may reach (cloud enhancement).
pub const K_MAX: f64 = 1.5;
/// Spacing of the sun-position evaluations inside an interval, s (linear in between: the
/// cosine of the zenith is smooth to far below 1e-6 over a minute).
const SUN_STEP_S: f64 = 60.0;
/// Below this Haurwitz GHI at a stamp, W/m2, the file's clear sky is not used to scale the
/// shape (sunrise and sunset: the ratio of two small numbers).
const SCALE_MIN_W_M2: f64 = 20.0;
/// Most telegraph dwells planned in one interval (a dwell mean far below the step would
/// otherwise plan millions).
const MAX_FLIPS: usize = 100_000;
/// Iterations of the mean correction under the bounds.
const CORRECTION_ITERS: usize = 60;

/// The variability class of a 30-min interval, from the file's own clear-sky indices.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Class {
    /// Index near 1 and steady.
    Clear,
    /// Everything else: clouds passing.
    Broken,
    /// Index low and steady.
    Overcast,
}

impl Class {
    /// The class of an interval of index `k` between neighbours `prev` and `next`: clear when
    /// `k ≥ 0.9` and overcast when `k < 0.4`, each only if neither neighbour differs by 0.05
    /// or more; broken otherwise.
    pub fn of(prev: f64, k: f64, next: f64) -> Class {
        let steady = (k - prev).abs() < 0.05 && (next - k).abs() < 0.05;
        if steady && k >= 0.9 {
            Class::Clear
        } else if steady && k < 0.4 {
            Class::Overcast
        } else {
            Class::Broken
        }
    }
}

pub use crate::config::{ClassParams, IrradianceParams};

impl IrradianceParams {
    /// The process of class `c`.
    pub fn of(&self, c: Class) -> &ClassParams {
        match c {
            Class::Clear => &self.clear,
            Class::Broken => &self.broken,
            Class::Overcast => &self.overcast,
        }
    }
}

/// The 30-min irradiance of a file: stamps (interval centres, Unix s, uniformly spaced) and
/// GHI, DHI and NSRDB's clear-sky GHI, W/m2, with the air temperature for the refraction of
/// the sun position, deg C.
#[derive(Debug, Clone, PartialEq)]
pub struct NsrdbIrradiance {
    /// Interval centres, Unix s.
    pub t_unix_s: Vec<f64>,
    /// GHI, W/m2.
    pub ghi_w_m2: Vec<f64>,
    /// DHI, W/m2.
    pub dhi_w_m2: Vec<f64>,
    /// The file's clear-sky GHI, W/m2.
    pub clearsky_ghi_w_m2: Vec<f64>,
    /// The file's clear-sky DNI, W/m2 (the beam never exceeds it: enhancement is diffuse).
    pub clearsky_dni_w_m2: Vec<f64>,
    /// Air temperature, deg C.
    pub air_temp_c: Vec<f64>,
    /// The file and the line of each interval (for errors; empty when built in code).
    pub source: Option<(std::path::PathBuf, Vec<usize>)>,
}

impl NsrdbIrradiance {
    /// The spacing of the stamps, s (an error unless uniform and at least two).
    pub fn interval_s(&self) -> Result<f64> {
        uniform_spacing(&self.t_unix_s)
    }

    /// The irradiance columns of an NSRDB year ([`crate::data::read_nsrdb_year`]).
    pub fn from_series(s: &crate::data::TimeSeries) -> Result<Self> {
        use crate::data::{COL_AIR_TEMP, COL_CLEARSKY_DNI, COL_CLEARSKY_GHI, COL_DHI, COL_GHI};
        Ok(NsrdbIrradiance {
            t_unix_s: s.t_unix_s.clone(),
            ghi_w_m2: s.get(COL_GHI)?.to_vec(),
            dhi_w_m2: s.get(COL_DHI)?.to_vec(),
            clearsky_ghi_w_m2: s.get(COL_CLEARSKY_GHI)?.to_vec(),
            clearsky_dni_w_m2: s.get(COL_CLEARSKY_DNI)?.to_vec(),
            air_temp_c: s.get(COL_AIR_TEMP)?.to_vec(),
            source: Some((s.path.clone(), s.lines.clone())),
        })
    }

    /// Refuses a file whose GHI exceeds what the top of the atmosphere gives its interval at
    /// `site` (a wrong time zone, a wrong site, or a bad row): the error names its line.
    pub fn check_against_sun(&self, site: &Site) -> Result<()> {
        let interval_s = self.interval_s()?;
        const SUB: usize = 6;
        for j in 0..self.t_unix_s.len() {
            if self.ghi_w_m2[j] <= 20.0 {
                continue;
            }
            let toa: f64 = (0..SUB)
                .map(|q| {
                    let t = self.t_unix_s[j] + ((q as f64 + 0.5) / SUB as f64 - 0.5) * interval_s;
                    let p = position::sun_position(t, site, self.air_temp_c[j]);
                    let cz = p.apparent_zenith_deg.to_radians().cos().max(0.0);
                    position::extraterrestrial_w_m2(p.distance_au) * cz
                })
                .sum::<f64>()
                / SUB as f64;
            // Twilight diffuse and refraction leave a little light below a set sun.
            if self.ghi_w_m2[j] > 1.1 * toa + 20.0 {
                let mut e = Error::new(
                    ErrorKind::OutOfRange,
                    format!(
                        "GHI {} W/m2 exceeds the {:.0} W/m2 the top of the atmosphere gives this \
                         interval at {:.2} N {:.2} E: is the time zone or the site wrong?",
                        self.ghi_w_m2[j], toa, site.latitude_deg, site.longitude_deg
                    ),
                )
                .with_field("GHI");
                if let Some((path, lines)) = &self.source {
                    e = e.in_file(path);
                    if let Some(l) = lines.get(j) {
                        e = e.at_line(*l);
                    }
                }
                return Err(e);
            }
        }
        Ok(())
    }

    /// The clear-sky index of interval `j` (0 where the file's clear sky is 0).
    fn index(&self, j: usize) -> f64 {
        let cs = self.clearsky_ghi_w_m2[j];
        if cs > 0.0 {
            (self.ghi_w_m2[j] / cs).clamp(0.0, K_MAX)
        } else {
            0.0
        }
    }
}

/// One generated step: GHI, DNI, DHI and the clear-sky GHI it was bounded by, W/m2.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Irradiance {
    /// Global horizontal, W/m2.
    pub ghi_w_m2: f64,
    /// Direct normal, W/m2.
    pub dni_w_m2: f64,
    /// Diffuse horizontal, W/m2.
    pub dhi_w_m2: f64,
    /// Clear-sky GHI at the step, W/m2.
    pub clearsky_ghi_w_m2: f64,
    /// Extraterrestrial normal irradiance, W/m2.
    pub extraterrestrial_w_m2: f64,
}

/// The process state carried from step to step (and interval to interval).
#[derive(Debug, Clone, Copy)]
struct State {
    sunny: bool,
    u: f64,
    texture: f64,
}

/// The downscaled irradiance of a file on the grid `t0 + k dt`, generated an interval at a
/// time as the steps are asked for in order (memory: one interval's steps).
pub struct IrradianceDownscaler {
    src: NsrdbIrradiance,
    site: Site,
    params: IrradianceParams,
    interval_s: f64,
    t0_unix_s: f64,
    dt_s: f64,
    rng: Rng,
    /// Key of the per-interval variability levels: interval `j`'s level depends only on it and
    /// `j`, so a day's levels do not depend on where the run starts.
    level_key: u64,
    state: State,
    /// Interval of the block held, its first run step and its steps.
    block_j: Option<usize>,
    block_k0: usize,
    block: Vec<Irradiance>,
    /// Intervals whose mean needed the fallback (no feasible correction under the bounds).
    pub fallbacks: usize,
    /// One past the last run step (a block never holds steps beyond it).
    end_step: usize,
}

impl IrradianceDownscaler {
    /// The downscaler of `src` at `site` on the grid `t0_unix_s + k dt_s`, seeded by `rng`.
    pub fn new(
        src: NsrdbIrradiance,
        site: Site,
        params: IrradianceParams,
        t0_unix_s: f64,
        dt_s: f64,
        mut rng: Rng,
    ) -> Result<Self> {
        let level_key = rng.next_u64();
        let interval_s = src.interval_s()?;
        src.check_against_sun(&site)?;
        if !(dt_s > 0.0 && dt_s <= interval_s) {
            return Err(Error::invalid(
                "time.dt_s",
                format!(
                    "the plant step ({dt_s} s) must be positive and at most the weather file's \
                     interval ({interval_s} s)"
                ),
            ));
        }
        Ok(IrradianceDownscaler {
            src,
            site,
            params,
            interval_s,
            t0_unix_s,
            dt_s,
            rng,
            level_key,
            state: State {
                sunny: true,
                u: 1.0,
                texture: 0.0,
            },
            block_j: None,
            block_k0: 0,
            block: Vec::new(),
            fallbacks: 0,
            end_step: usize::MAX,
        })
    }

    /// Limits the blocks to a run of `n_steps` (an interval longer than the run holds only
    /// the run's steps).
    pub fn for_run(mut self, n_steps: usize) -> Self {
        self.end_step = n_steps;
        self
    }

    /// The first and last run steps the file covers (steps whose interval is in the file).
    pub fn covered_steps(&self) -> (f64, f64) {
        let n = self.src.t_unix_s.len();
        let start = self.src.t_unix_s[0] - self.interval_s / 2.0;
        let end = self.src.t_unix_s[n - 1] + self.interval_s / 2.0;
        (start, end)
    }

    /// The grid of the run against the file's intervals.
    fn grid(&self) -> super::Grid {
        super::Grid {
            first_centre_s: self.src.t_unix_s[0],
            interval_s: self.interval_s,
            t0_unix_s: self.t0_unix_s,
            dt_s: self.dt_s,
        }
    }

    /// The interval of run step `k` (`None` outside the file).
    fn interval_of(&self, k: usize) -> Option<usize> {
        self.grid().interval_of(k, self.src.t_unix_s.len())
    }

    /// The irradiance of run step `k`; steps are asked for in nondecreasing order (an earlier
    /// interval than the one held is regenerated only by a new downscaler).
    pub fn at(&mut self, k: usize) -> Result<Irradiance> {
        let j = self.interval_of(k).ok_or_else(|| {
            Error::invalid(
                "time",
                format!(
                    "step {k} (Unix {} s) lies outside the weather year",
                    self.t0_unix_s + k as f64 * self.dt_s
                ),
            )
        })?;
        if self.block_j != Some(j) {
            if self.block_j.is_some_and(|b| j < b) {
                return Err(Error::internal("the downscaler was asked to go back"));
            }
            self.generate(j);
        }
        self.block
            .get(k - self.block_k0)
            .copied()
            .ok_or_else(|| Error::internal("a step outside its interval's block"))
    }

    /// Cosine of the apparent zenith and the extraterrestrial irradiance at Unix `t`.
    fn sun(&self, t: f64, temp_c: f64) -> (f64, f64) {
        let p = position::sun_position(t, &self.site, temp_c);
        (
            p.apparent_zenith_deg.to_radians().cos(),
            position::extraterrestrial_w_m2(p.distance_au),
        )
    }

    /// The clear-sky scale at interval `j`'s stamp (file clear sky over Haurwitz).
    fn scale(&self, j: usize) -> f64 {
        let (cz, _) = self.sun(self.src.t_unix_s[j], self.src.air_temp_c[j]);
        let h = haurwitz_ghi_w_m2(cz);
        if h >= SCALE_MIN_W_M2 {
            (self.src.clearsky_ghi_w_m2[j] / h).clamp(0.5, 1.5)
        } else {
            1.0
        }
    }

    /// Interval `i`'s variability draw (standard normal), from the level key and `i` alone: the
    /// interval's swing is scaled by a lognormal of mean 1 (`spread`), its texture by one of
    /// median 1 (`texture_spread`), both from this draw.
    fn level_draw(&self, i: usize) -> f64 {
        let i = u64::try_from(i).unwrap_or(u64::MAX);
        Rng::new(self.level_key ^ i.wrapping_mul(0x9E37_79B9_7F4A_7C15)).normal()
    }

    /// Generates interval `j`'s steps into the block.
    fn generate(&mut self, j: usize) {
        let (k0, k1) = self.grid().steps_of(j);
        let k1 = k1.min(self.end_step.max(k0));
        let m = k1.saturating_sub(k0);
        let n = self.src.t_unix_s.len();
        let c = self.src.t_unix_s[j];
        let temp = self.src.air_temp_c[j];
        let (prev, next) = (j.saturating_sub(1), (j + 1).min(n - 1));
        let k_of = |i: usize| self.src.index(i);
        // Each interval's process, its swing grown with the file's jump around it.
        let class_at = |i: usize| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let mut p = *self.params.of(Class::of(k_of(a), k_of(i), k_of(b)));
            let jump = ((k_of(i) - k_of(a)).abs() + (k_of(b) - k_of(i)).abs()) / 2.0;
            let z = self.level_draw(i);
            let level = (p.spread * z - p.spread * p.spread / 2.0).exp();
            p.amplitude = ((p.amplitude + p.amplitude_per_jump * jump) * level).min(K_MAX);
            p.texture_sd = (p.texture_sd * (p.texture_spread * z).exp()).min(1.0);
            p
        };
        let p = class_at(j);
        // The swing and its centre move linearly between stamps like the base index, so a
        // change of class leaves no step at the boundary.
        let (pp, pn) = (class_at(prev), class_at(next));
        let (s_prev, s_j, s_next) = (self.scale(prev), self.scale(j), self.scale(next));
        // Sun positions every SUN_STEP_S over the interval, linear in between.
        let start = c - self.interval_s / 2.0;
        let n_sun = crate::num::floor_index((self.interval_s / SUN_STEP_S).ceil(), 1 << 20) + 1;
        let suns: Vec<(f64, f64)> = (0..=n_sun)
            .map(|q| self.sun(start + q as f64 * SUN_STEP_S, temp))
            .collect();
        let sun_at = |t: f64| {
            let x = ((t - start) / SUN_STEP_S).clamp(0.0, n_sun as f64);
            let q = crate::num::floor_index(x, n_sun - 1);
            let w = x - q as f64;
            (
                suns[q].0 + (suns[q + 1].0 - suns[q].0) * w,
                suns[q].1 + (suns[q + 1].1 - suns[q].1) * w,
            )
        };
        let lerp = |a: f64, b: f64, w: f64| a + (b - a) * w;
        let (a_edge, phi) = (
            1.0 - (-self.dt_s / p.edge_s.max(1e-9)).exp(),
            (-self.dt_s / p.texture_s.max(1e-9)).exp(),
        );
        let tex_kick = p.texture_sd * (1.0 - phi * phi).sqrt();
        let mut cs = Vec::with_capacity(m);
        let mut cosz = Vec::with_capacity(m);
        let mut e0 = Vec::with_capacity(m);
        let mut ghi = Vec::with_capacity(m);
        // The telegraph's flips over the interval, planned from exponential dwells and then
        // stretched so that its sunny time is exactly the class's share: the interval's mean
        // then needs only a small correction, whose smooth bump would otherwise add
        // minute-scale ramps that measured skies do not have.
        let flips = plan_flips(&mut self.rng, self.state.sunny, &p, m as f64 * self.dt_s);
        let mut next_flip = 0;
        for k in k0..k1 {
            let t = self.t0_unix_s + k as f64 * self.dt_s;
            let (cz, ext) = sun_at(t);
            // Scale and base index linear between the stamps around t.
            // A quantity given at the three stamps around t, linear between them.
            let around = |a: f64, b: f64, cc: f64| {
                if t < c {
                    lerp(a, b, 1.0 - (c - t) / self.interval_s)
                } else {
                    lerp(b, cc, (t - c) / self.interval_s)
                }
            };
            let s = around(s_prev, s_j, s_next);
            let kb = around(k_of(prev), k_of(j), k_of(next));
            let amp = around(pp.amplitude, p.amplitude, pn.amplitude);
            let centre = around(pp.sunny_fraction(), p.sunny_fraction(), pn.sunny_fraction());
            let clear = s * haurwitz_ghi_w_m2(cz);
            // The process, one plant step.
            let st = &mut self.state;
            let elapsed = (k - k0) as f64 * self.dt_s;
            while next_flip < flips.len() && flips[next_flip] <= elapsed {
                st.sunny = !st.sunny;
                next_flip += 1;
            }
            let target = if st.sunny { 1.0 } else { 0.0 };
            st.u += (target - st.u) * a_edge;
            st.texture = phi * st.texture + tex_kick * self.rng.normal();
            // A shadow leaves at least the diffuse light (30 % of the base index) and a sunny
            // spell at most the enhancement bound: the swing shrinks under a dim or bright base.
            let amp = amp
                .min(0.7 * kb / centre.max(0.05))
                .min((K_MAX - kb).max(0.0) / (1.0 - centre).max(0.05));
            // The texture is relative (a dim sky flickers less in absolute terms).
            let k = (kb + amp * (st.u - centre)) * (1.0 + st.texture);
            ghi.push((clear * k).clamp(0.0, K_MAX * clear));
            cs.push(clear);
            cosz.push(cz);
            e0.push(ext);
        }
        // Bounds: the enhancement limit and the top of the atmosphere.
        let caps: Vec<f64> = (0..m)
            .map(|i| (K_MAX * cs[i]).min(e0[i] * cosz[i].max(0.0)))
            .collect();
        for (g, c) in ghi.iter_mut().zip(&caps) {
            *g = g.min(*c);
        }
        if !correct_mean(&mut ghi, &caps, self.src.ghi_w_m2[j], |i| (0.0, caps[i])) {
            // No feasible correction under the bounds (twilight: the file has light where the
            // shape has almost none): the interval's mean spread on the shape, and the clear
            // sky reported raised to it.
            self.fallbacks += 1;
            spread(&mut ghi, &caps, self.src.ghi_w_m2[j]);
            for (c, g) in cs.iter_mut().zip(&ghi) {
                *c = c.max(*g);
            }
        }
        // Beam and diffuse: Erbs's fraction, corrected to the interval's DHI, DNI by closure.
        // The beam is at most the file's clear-sky DNI (linear between stamps): what the sky
        // gives beyond it (cloud enhancement) is diffuse, so DHI has that floor.
        let lo: Vec<f64> = (0..m)
            .map(|i| {
                let t = self.t0_unix_s + (k0 + i) as f64 * self.dt_s;
                let d = &self.src.clearsky_dni_w_m2;
                let cs_dni = if t < c {
                    lerp(d[prev], d[j], 1.0 - (c - t) / self.interval_s)
                } else {
                    lerp(d[j], d[next], (t - c) / self.interval_s)
                };
                if cosz[i] <= 0.05 {
                    ghi[i]
                } else {
                    (ghi[i] - cs_dni.min(e0[i]) * cosz[i]).clamp(0.0, ghi[i])
                }
            })
            .collect();
        let mut dhi: Vec<f64> = (0..m)
            .map(|i| {
                let e0h = e0[i] * cosz[i];
                let d = if cosz[i] <= 0.05 || e0h <= 0.0 {
                    ghi[i]
                } else {
                    ghi[i] * erbs_diffuse_fraction((ghi[i] / e0h).min(1.0))
                };
                d.clamp(lo[i], ghi[i])
            })
            .collect();
        let target_dhi = self.src.dhi_w_m2[j].min(self.src.ghi_w_m2[j]);
        if !correct_mean(&mut dhi, &ghi, target_dhi, |i| (lo[i], ghi[i])) {
            spread(&mut dhi, &ghi, target_dhi);
            for i in 0..m {
                dhi[i] = dhi[i].clamp(lo[i], ghi[i]);
            }
        }
        self.block.clear();
        for i in 0..m {
            let (g, mut d) = (ghi[i], dhi[i]);
            let mut b = if cosz[i] > 0.05 {
                ((g - d) / cosz[i]).max(0.0)
            } else {
                0.0
            };
            if b > e0[i] {
                b = e0[i];
                d = g - b * cosz[i];
            }
            if cosz[i] <= 0.05 {
                d = g;
            }
            self.block.push(Irradiance {
                ghi_w_m2: g,
                dni_w_m2: b,
                dhi_w_m2: d,
                clearsky_ghi_w_m2: cs[i],
                extraterrestrial_w_m2: e0[i],
            });
        }
        self.block_j = Some(j);
        self.block_k0 = k0;
    }
}

/// The flip times (s after the interval's first step) of the telegraph over `span_s`, from
/// its current state: dwells drawn from exponentials of the class's means, then sunny and
/// shaded dwells each scaled so that the sunny time is `sunny_fraction × span` (when the
/// span holds both; a single dwell longer than the span is left as drawn).
fn plan_flips(rng: &mut Rng, sunny_now: bool, p: &ClassParams, span_s: f64) -> Vec<f64> {
    let mut segments: Vec<(bool, f64)> = Vec::new();
    let (mut t, mut sunny) = (0.0, sunny_now);
    while t < span_s && segments.len() < MAX_FLIPS {
        let mean = if sunny {
            p.sunny_dwell_s
        } else {
            p.shaded_dwell_s
        };
        let d = -mean.max(1e-9) * (1.0 - rng.uniform()).ln();
        let d = d.min(span_s - t);
        segments.push((sunny, d));
        t += d;
        sunny = !sunny;
    }
    let total = |s: bool| {
        segments
            .iter()
            .filter(|x| x.0 == s)
            .map(|x| x.1)
            .sum::<f64>()
    };
    let (sun, shade) = (total(true), total(false));
    let share = p.sunny_fraction();
    let (fs, fh) = if sun > 0.0 && shade > 0.0 {
        (share * span_s / sun, (1.0 - share) * span_s / shade)
    } else {
        (1.0, 1.0)
    };
    let mut flips = Vec::with_capacity(segments.len());
    let mut at = 0.0;
    for (s, d) in &segments[..segments.len().saturating_sub(1)] {
        at += d * if *s { fs } else { fh };
        flips.push(at);
    }
    flips
}

/// The spacing of stamps `t`, s (an error unless there are two or more, uniformly spaced).
pub fn uniform_spacing(t: &[f64]) -> Result<f64> {
    if t.len() < 2 {
        return Err(Error::invalid(
            "time",
            "a downscaled year needs at least two intervals",
        ));
    }
    let d = t[1] - t[0];
    if let Some(i) = (1..t.len()).find(|&i| ((t[i] - t[i - 1]) - d).abs() > 1e-6) {
        return Err(Error::new(
            ErrorKind::InvalidValue,
            format!(
                "stamps must be uniformly spaced ({d} s), but interval {i} is {} s",
                t[i] - t[i - 1]
            ),
        ));
    }
    Ok(d)
}

/// Corrects `v` (element `i` bounded by `bounds(i)`) so that its mean is `target`,
/// adding `δ ref_i w_i` (raising) or `δ v_i w_i` (lowering) with `w` a `sin²` window over the
/// block (zero at both ends), iterated as the bounds clip; then, if needed, with a flat window. `false` when no correction under
/// the bounds reaches the target to 1e-9 relative.
pub(crate) fn correct_mean(
    v: &mut [f64],
    reference: &[f64],
    target: f64,
    bounds: impl Fn(usize) -> (f64, f64),
) -> bool {
    let m = v.len();
    if m == 0 {
        return true;
    }
    let tol = 1e-9 * target.abs().max(1e-6);
    let limits: Vec<(f64, f64)> = (0..m).map(bounds).collect();
    for flat in [false, true] {
        for _ in 0..CORRECTION_ITERS {
            let mean = v.iter().sum::<f64>() / m as f64;
            let err = target - mean;
            if err.abs() <= tol {
                return true;
            }
            // Weights of the elements that can still move in the direction needed.
            let w: Vec<f64> = (0..m)
                .map(|i| {
                    let win = if flat {
                        1.0
                    } else {
                        let x = std::f64::consts::PI * (i as f64 + 0.5) / m as f64;
                        x.sin().powi(2)
                    };
                    let room = if err > 0.0 {
                        limits[i].1 - v[i]
                    } else {
                        v[i] - limits[i].0
                    };
                    // Up in proportion to the reference (the clear sky), down in proportion to
                    // the value itself: lowering never flattens a dim stretch to zero.
                    let scale = if err > 0.0 { reference[i] } else { v[i] };
                    if room > 0.0 {
                        win * scale.max(0.0)
                    } else {
                        0.0
                    }
                })
                .collect();
            let sw = w.iter().sum::<f64>() / m as f64;
            if sw <= 0.0 {
                break;
            }
            let delta = err / sw;
            for i in 0..m {
                v[i] = (v[i] + delta * w[i]).clamp(limits[i].0, limits[i].1);
            }
        }
    }
    let mean = v.iter().sum::<f64>() / m as f64;
    (target - mean).abs() <= tol
}

/// Sets `v` to `target` spread in proportion to `shape` (uniformly where the shape is zero).
fn spread(v: &mut [f64], shape: &[f64], target: f64) {
    let m = v.len().max(1) as f64;
    let total: f64 = shape.iter().map(|s| s.max(0.0)).sum();
    for (x, s) in v.iter_mut().zip(shape) {
        *x = if total > 0.0 {
            target * m * s.max(0.0) / total
        } else {
            target
        };
    }
}
