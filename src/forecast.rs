//! What planners may know about the future: forecasts of the weather and of the demand.
//!
//! A forecast never exposes the plant's internal state (wakes, the PV chain, the true
//! available power); planners turn forecast *weather* into available power with their own
//! simplified models.

use crate::scenario::Inputs;
use serde::{Deserialize, Serialize};

/// Weather at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Weather {
    /// Free-stream wind speed, m/s.
    pub wind_speed_mps: f64,
    /// Wind direction, deg.
    pub wind_dir_deg: f64,
    /// Global horizontal irradiance, W/m2.
    pub ghi_w_m2: f64,
    /// Direct normal irradiance, W/m2.
    pub dni_w_m2: f64,
    /// Diffuse horizontal irradiance, W/m2.
    pub dhi_w_m2: f64,
    /// Air temperature, deg C.
    pub air_temp_c: f64,
}

/// A source of forecasts. Times are seconds after the run's start.
pub trait Forecast {
    /// Short name for traces (`perfect`, `persistence`, ...).
    fn name(&self) -> &str;
    /// The weather forecast issued at `issued_s` for time `at_s` (>= `issued_s`).
    fn weather(&self, issued_s: f64, at_s: f64) -> Weather;
    /// The demand forecast issued at `issued_s` for time `at_s`, kW.
    fn demand_kw(&self, issued_s: f64, at_s: f64) -> f64;
}

/// The true weather and demand (the resource, not the plant's response to it).
#[derive(Debug, Clone, Copy)]
pub struct PerfectForecast<'a> {
    inputs: &'a Inputs,
}

impl<'a> PerfectForecast<'a> {
    /// A perfect forecast of `inputs`.
    pub fn new(inputs: &'a Inputs) -> Self {
        PerfectForecast { inputs }
    }

    fn index(&self, at_s: f64) -> (usize, usize, f64) {
        let n = self.inputs.n;
        let x = (at_s / self.inputs.dt_s).clamp(0.0, (n - 1) as f64);
        let i = x.floor() as usize;
        let j = (i + 1).min(n - 1);
        (i, j, x - i as f64)
    }
}

fn lerp(v: &[f64], i: usize, j: usize, w: f64) -> f64 {
    v[i] + (v[j] - v[i]) * w
}

impl Forecast for PerfectForecast<'_> {
    fn name(&self) -> &str {
        "perfect"
    }

    fn weather(&self, _issued_s: f64, at_s: f64) -> Weather {
        let (i, j, w) = self.index(at_s);
        let x = self.inputs;
        Weather {
            wind_speed_mps: lerp(&x.wind_speed_mps, i, j, w),
            // Direction is taken at the nearer sample rather than interpolated across 360.
            wind_dir_deg: if w < 0.5 {
                x.wind_dir_deg[i]
            } else {
                x.wind_dir_deg[j]
            },
            ghi_w_m2: lerp(&x.ghi_w_m2, i, j, w),
            dni_w_m2: lerp(&x.dni_w_m2, i, j, w),
            dhi_w_m2: lerp(&x.dhi_w_m2, i, j, w),
            air_temp_c: lerp(&x.air_temp_c, i, j, w),
        }
    }

    fn demand_kw(&self, _issued_s: f64, at_s: f64) -> f64 {
        let (i, j, w) = self.index(at_s);
        lerp(&self.inputs.demand_kw, i, j, w)
    }
}
