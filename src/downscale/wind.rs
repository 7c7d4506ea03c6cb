//! The wind downscaler: the file's 30-min speed lifted to hub height by a power law, seeded
//! turbulence of the Kaimal spectrum at a turbulence intensity, and a seeded direction meander;
//! interval means of speed and direction kept, continuous across interval boundaries.
//!
//! **Turbulence.** The IEC 61400-1 Kaimal spectrum of the longitudinal component,
//! `f S(f) / σ² = 4 f L/U / (1 + 6 f L/U)^(5/3)` with `L = 8.1 Λ`, `Λ = 0.7 min(z, 60 m)`,
//! is approximated by three Ornstein–Uhlenbeck processes with time constants
//! `c_i L / U` and variance shares `w_i` ([`KAIMAL_OU`]), fitted once by least squares on the
//! logarithm of the spectrum over four decades of `f L / U` (1e-3 to 10; largest error 8.5 %):
//! a spectral synthesis at 1 s over a year would need a transform of 31.5 M points, the three
//! filters need three numbers of state. `σ = TI · U` with `U` the interval's hub-height mean.
//! **Direction.** The interpolated direction (unwrapped) plus an Ornstein–Uhlenbeck meander of
//! standard deviation `meander_sd_deg` and time constant `meander_s`.

use super::irradiance::correct_mean;
use crate::error::{Error, Result};
use crate::rng::Rng;
use serde::{Deserialize, Serialize};

/// The three OU components of the Kaimal spectrum: (time constant in units of `L / U`,
/// share of the variance).
pub const KAIMAL_OU: [(f64, f64); 3] = [(2.780, 0.2278), (0.4999, 0.6174), (0.05529, 0.1548)];

/// How the wind is lifted and made turbulent (`[inputs.wind.nsrdb_year]`'s keys).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindParams {
    /// Height of the file's wind speed, m (NSRDB: 2 m above ground, from MERRA-2).
    pub measurement_height_m: f64,
    /// Hub height, m.
    pub hub_height_m: f64,
    /// Power-law shear exponent from the measurement height to the hub.
    pub shear_exponent: f64,
    /// Turbulence intensity at hub height.
    pub turbulence_intensity: f64,
    /// Standard deviation of the direction meander, deg.
    pub meander_sd_deg: f64,
    /// Time constant of the meander, s.
    pub meander_s: f64,
}

impl Default for WindParams {
    fn default() -> Self {
        WindParams {
            measurement_height_m: 2.0,
            hub_height_m: 90.0,
            shear_exponent: 0.143,
            turbulence_intensity: 0.1,
            meander_sd_deg: 5.0,
            meander_s: 300.0,
        }
    }
}

impl WindParams {
    /// The Kaimal length scale at hub height, m.
    pub fn kaimal_length_m(&self) -> f64 {
        8.1 * 0.7 * self.hub_height_m.min(60.0)
    }

    /// The factor from the file's speed to the hub's.
    pub fn lift(&self) -> f64 {
        (self.hub_height_m / self.measurement_height_m).powf(self.shear_exponent)
    }
}

/// The file's 30-min wind: stamps (interval centres, Unix s, uniform) with speed, m/s, and
/// direction (from), deg.
#[derive(Debug, Clone, PartialEq)]
pub struct NsrdbWind {
    /// Interval centres, Unix s.
    pub t_unix_s: Vec<f64>,
    /// Speed at the measurement height, m/s.
    pub speed_mps: Vec<f64>,
    /// Direction, deg.
    pub dir_deg: Vec<f64>,
}

impl NsrdbWind {
    /// The wind columns of an NSRDB year ([`crate::data::read_nsrdb_year`]).
    pub fn from_series(s: &crate::data::TimeSeries) -> Result<Self> {
        use crate::data::{COL_WIND_DIR, COL_WIND_SPEED};
        Ok(NsrdbWind {
            t_unix_s: s.t_unix_s.clone(),
            speed_mps: s.get(COL_WIND_SPEED)?.to_vec(),
            dir_deg: s.get(COL_WIND_DIR)?.to_vec(),
        })
    }
}

/// The downscaled wind of a file on the grid `t0 + k dt`, an interval at a time.
pub struct WindDownscaler {
    t_unix_s: Vec<f64>,
    /// Hub-height interval means, m/s.
    speed: Vec<f64>,
    /// Unwrapped interval directions, deg.
    dir: Vec<f64>,
    params: WindParams,
    interval_s: f64,
    t0_unix_s: f64,
    dt_s: f64,
    rng: Rng,
    ou: [f64; 3],
    meander: f64,
    block_j: Option<usize>,
    block_k0: usize,
    block: Vec<(f64, f64)>,
    end_step: usize,
}

impl WindDownscaler {
    /// The downscaler of `src` with `params` on the grid `t0_unix_s + k dt_s`, seeded by `rng`.
    pub fn new(
        src: &NsrdbWind,
        params: WindParams,
        t0_unix_s: f64,
        dt_s: f64,
        rng: Rng,
    ) -> Result<Self> {
        let probe = super::irradiance::uniform_spacing(&src.t_unix_s)?;
        if !(dt_s > 0.0 && dt_s <= probe) {
            return Err(Error::invalid(
                "time.dt_s",
                format!("the plant step ({dt_s} s) must be positive and at most {probe} s"),
            ));
        }
        let lift = params.lift();
        let most = crate::limits::WIND_SPEED.hi;
        if let Some(j) = src
            .speed_mps
            .iter()
            .position(|v| !(v * lift).is_finite() || v * lift > most)
        {
            return Err(Error::new(
                crate::error::ErrorKind::OutOfRange,
                format!(
                    "the hub-height speed {} m/s (the file's {} m/s lifted by {lift:.3}) of interval {j} exceeds {most} m/s",
                    src.speed_mps[j] * lift,
                    src.speed_mps[j]
                ),
            )
            .with_field("inputs.wind.nsrdb_year.shear_exponent"));
        }
        Ok(WindDownscaler {
            t_unix_s: src.t_unix_s.clone(),
            speed: src.speed_mps.iter().map(|v| v * lift).collect(),
            dir: crate::interp::unwrap_deg(&src.dir_deg),
            params,
            interval_s: probe,
            t0_unix_s,
            dt_s,
            rng,
            ou: [0.0; 3],
            meander: 0.0,
            block_j: None,
            block_k0: 0,
            block: Vec::new(),
            end_step: usize::MAX,
        })
    }

    /// Limits the blocks to a run of `n_steps`.
    pub fn for_run(mut self, n_steps: usize) -> Self {
        self.end_step = n_steps;
        self
    }

    fn grid(&self) -> super::Grid {
        super::Grid {
            first_centre_s: self.t_unix_s[0],
            interval_s: self.interval_s,
            t0_unix_s: self.t0_unix_s,
            dt_s: self.dt_s,
        }
    }

    /// Hub-height speed, m/s, and direction, deg in [0, 360), at run step `k` (steps in order).
    pub fn at(&mut self, k: usize) -> Result<(f64, f64)> {
        let j = self
            .grid()
            .interval_of(k, self.t_unix_s.len())
            .ok_or_else(|| {
                Error::invalid("time", format!("step {k} lies outside the weather year"))
            })?;
        if self.block_j != Some(j) {
            if self.block_j.is_some_and(|b| j < b) {
                return Err(Error::internal("the wind downscaler was asked to go back"));
            }
            self.generate(j);
        }
        self.block
            .get(k - self.block_k0)
            .copied()
            .ok_or_else(|| Error::internal("a step outside its interval's block"))
    }

    fn generate(&mut self, j: usize) {
        let (k0, k1) = self.grid().steps_of(j);
        let k1 = k1.min(self.end_step.max(k0));
        let n = self.t_unix_s.len();
        let (prev, next) = (j.saturating_sub(1), (j + 1).min(n - 1));
        let c = self.t_unix_s[j];
        let u_mean = self.speed[j].max(0.5);
        let sigma = self.params.turbulence_intensity * u_mean;
        let l_over_u = self.params.kaimal_length_m() / u_mean;
        let filters: Vec<(f64, f64)> = KAIMAL_OU
            .iter()
            .map(|(cc, w)| {
                let phi = (-self.dt_s / (cc * l_over_u)).exp();
                (phi, sigma * w.sqrt() * (1.0 - phi * phi).sqrt())
            })
            .collect();
        let mphi = (-self.dt_s / self.params.meander_s.max(1e-9)).exp();
        let mkick = self.params.meander_sd_deg * (1.0 - mphi * mphi).sqrt();
        let lerp = |a: f64, b: f64, w: f64| a + (b - a) * w;
        let mut speed = Vec::with_capacity(k1 - k0);
        let mut dir = Vec::with_capacity(k1 - k0);
        for k in k0..k1 {
            let t = self.t0_unix_s + k as f64 * self.dt_s;
            let (u, d) = if t < c {
                let w = 1.0 - (c - t) / self.interval_s;
                (
                    lerp(self.speed[prev], self.speed[j], w),
                    lerp(self.dir[prev], self.dir[j], w),
                )
            } else {
                let w = (t - c) / self.interval_s;
                (
                    lerp(self.speed[j], self.speed[next], w),
                    lerp(self.dir[j], self.dir[next], w),
                )
            };
            let mut turb = 0.0;
            for (state, (phi, kick)) in self.ou.iter_mut().zip(&filters) {
                *state = phi * *state + kick * self.rng.normal();
                turb += *state;
            }
            self.meander = mphi * self.meander + mkick * self.rng.normal();
            speed.push((u + turb).max(0.0));
            dir.push(d + self.meander);
        }
        let ones = vec![1.0; speed.len()];
        let cap_speed = crate::limits::WIND_SPEED.hi;
        if !correct_mean(&mut speed, &ones, self.speed[j], |_| (0.0, cap_speed)) {
            // Only a calm interval can fail (every step at 0): then it is calm.
            speed.iter_mut().for_each(|v| *v = self.speed[j].max(0.0));
        }
        // Direction: an additive sin² correction (angles have no bounds to respect).
        shift_mean(&mut dir, self.dir[j]);
        self.block = speed
            .into_iter()
            .zip(dir)
            .map(|(s, d)| (s, d.rem_euclid(360.0)))
            .collect();
        self.block_j = Some(j);
        self.block_k0 = k0;
    }
}

/// Adds `δ w_i` (`w` a `sin²` window, zero at both ends) so that the mean of `v` is `target`.
fn shift_mean(v: &mut [f64], target: f64) {
    let m = v.len();
    if m == 0 {
        return;
    }
    let w: Vec<f64> = (0..m)
        .map(|i| {
            (std::f64::consts::PI * (i as f64 + 0.5) / m as f64)
                .sin()
                .powi(2)
        })
        .collect();
    let sw: f64 = w.iter().sum();
    let err = target * m as f64 - v.iter().sum::<f64>();
    if sw > 0.0 {
        for (x, wi) in v.iter_mut().zip(&w) {
            *x += err * wi / sw;
        }
    }
}
