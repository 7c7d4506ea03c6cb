//! The supervisors' own available-power models — FO's constraints and the planners' forecasts of
//! available power: the paper's approximations (§3.1), deliberately simpler than the plant. They
//! use only nameplate data and (measured or forecast) weather.
//!
//! - Wind (paper eqs. 18-20): a least-squares cubic fitted to the published power curve between
//!   cut-in and rated speed, evaluated at the *measured ambient* speed for every turbine (wakes
//!   ignored), times the turbine count.
//! - Solar (paper eqs. 22-23): `Pbar_s = I_T eta(T_air) A_pv` with the isotropic plane-of-array
//!   irradiance `I_T` of [`crate::solar::isotropic_poa_w_m2`] on the array's own orientation,
//!   `A_pv * eta_ref` from the DC rating (1 kW per kW_dc at 1000 W/m2), the temperature
//!   coefficient applied at a NOCT cell temperature, and a fixed derate for losses and inverter.

use crate::config::ArrayType;
use crate::plant::{SolarInfo, WindInfo};
use crate::solar::{self, Mount, Orientation, Site};

/// Default derate of the supervisors' solar model: PVWatts' 14.08 % system losses and 96 %
/// inverter efficiency lumped into one factor (serde default shared by FO and the planners).
pub fn default_solar_derate() -> f64 {
    (1.0 - 0.1408) * 0.96
}

/// Default ground albedo of the supervisors' irradiance model.
pub fn default_albedo() -> f64 {
    0.2
}

/// Serde default 1.0 (efficiencies that default to "no loss").
pub fn default_one() -> f64 {
    1.0
}

/// The range of a supervisor's model albedo (beside the model factors, declared with the
/// calibration files that fit them: `crate::limits::MODEL_FACTORS`).
pub const ALBEDO_RANGE: &[crate::limits::Limit] = &[crate::limits::c("albedo", 0.0, 1.0, "-")];

/// Cubic fit of a turbine power curve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CubicCurve {
    /// Coefficients `c0 + c1 v + c2 v^2 + c3 v^3`, kW.
    pub c: [f64; 4],
    /// Lowest speed with power, m/s.
    pub cut_in_mps: f64,
    /// Speed where the table first reaches rated power, m/s.
    pub rated_mps: f64,
    /// Highest speed with power, m/s.
    pub cut_out_mps: f64,
    /// Rated power, kW.
    pub rated_kw: f64,
}

impl CubicCurve {
    /// Least-squares cubic through the table points from cut-in to rated speed.
    #[allow(clippy::needless_range_loop)] // Gauss-Jordan reads best with indices
    pub fn fit(speed_mps: &[f64], power_kw: &[f64]) -> Self {
        let rated_kw = power_kw.iter().cloned().fold(0.0, f64::max);
        let first = power_kw.iter().position(|&p| p > 0.0).unwrap_or(0);
        let rated_i = power_kw
            .iter()
            .position(|&p| p >= rated_kw)
            .unwrap_or(power_kw.len() - 1);
        let last = power_kw
            .iter()
            .rposition(|&p| p > 0.0)
            .unwrap_or(power_kw.len() - 1);
        // Normal equations of the 4-parameter fit, solved by Gaussian elimination with
        // partial pivoting (speeds are O(10), so the 4x4 system is well enough conditioned).
        let mut m = [[0.0f64; 5]; 4];
        for i in first..=rated_i {
            let v = speed_mps[i];
            let pw = [1.0, v, v * v, v * v * v];
            for r in 0..4 {
                for c in 0..4 {
                    m[r][c] += pw[r] * pw[c];
                }
                m[r][4] += pw[r] * power_kw[i];
            }
        }
        for col in 0..4 {
            let piv = (col..4)
                .max_by(|&a, &b| m[a][col].abs().total_cmp(&m[b][col].abs()))
                .unwrap_or(col);
            m.swap(col, piv);
            let d = m[col][col];
            if d.abs() < 1e-300 {
                continue;
            }
            for r in 0..4 {
                if r != col {
                    let f = m[r][col] / d;
                    for c in col..5 {
                        m[r][c] -= f * m[col][c];
                    }
                }
            }
        }
        let c = std::array::from_fn(|i| {
            if m[i][i].abs() > 1e-300 {
                m[i][4] / m[i][i]
            } else {
                0.0
            }
        });
        CubicCurve {
            c,
            cut_in_mps: speed_mps[first],
            rated_mps: speed_mps[rated_i],
            cut_out_mps: speed_mps[last],
            rated_kw,
        }
    }

    /// The fitted available power of one turbine at `v`, kW.
    pub fn power_kw(&self, v: f64) -> f64 {
        if !(v >= self.cut_in_mps && v <= self.cut_out_mps) {
            return 0.0;
        }
        if v >= self.rated_mps {
            return self.rated_kw;
        }
        let c = &self.c;
        (c[0] + v * (c[1] + v * (c[2] + v * c[3]))).clamp(0.0, self.rated_kw)
    }
}

/// The wind model: `N_t * cubic(v_ambient)`, capped at the farm rating.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindModel {
    /// The turbine curve fit.
    pub curve: CubicCurve,
    /// Turbines.
    pub n_turbines: f64,
    /// Farm rating, kW.
    pub rating_kw: f64,
}

impl WindModel {
    /// From the farm's nameplate data.
    pub fn new(w: &WindInfo) -> Self {
        WindModel {
            curve: CubicCurve::fit(&w.curve_speed_mps, &w.curve_power_kw),
            n_turbines: w.n_turbines as f64,
            rating_kw: w.rating_kw,
        }
    }

    /// Available farm power at measured ambient speed `v`, kW.
    pub fn available_kw(&self, v: f64) -> f64 {
        (self.n_turbines * self.curve.power_kw(v)).min(self.rating_kw)
    }
}

/// The solar model of the paper.
#[derive(Debug, Clone)]
pub struct SolarModel {
    site: Site,
    /// The sun between minute knots (the plant's PV chain uses the same): a full ephemeris per
    /// step was a tenth of an FO run's time, and the interpolation is within 5e-10 deg of it.
    track: solar::position::SunTrack,
    /// The site's pressure for refraction, mbar.
    pressure_mbar: f64,
    /// Unix time of the last position taken from the track (NaN before the first).
    track_at: f64,
    mount: Mount,
    capacity_dc_kw: f64,
    capacity_ac_kw: f64,
    gamma_per_c: f64,
    derate: f64,
    albedo: f64,
    /// Time of the cached orientation, Unix s.
    cached_at: f64,
    orientation: Orientation,
    sun_up: bool,
}

/// How often the controller recomputes the sun's position, s (it moves 0.004 deg in 1 s).
pub const SUN_REFRESH_S: f64 = 1.0;

/// The mount of an array described by its nameplate data (PVWatts conventions: rotation limit
/// 45 deg for trackers).
pub fn mount_of(s: &SolarInfo) -> Mount {
    match s.array_type {
        ArrayType::FixedOpenRack | ArrayType::FixedRoofMount => Mount::Fixed {
            tilt_deg: s.tilt_deg,
            azimuth_deg: s.azimuth_deg,
        },
        ArrayType::SingleAxis | ArrayType::SingleAxisBacktracking => Mount::SingleAxis {
            axis_tilt_deg: s.tilt_deg,
            axis_azimuth_deg: s.azimuth_deg,
            max_rotation_deg: 45.0,
            backtrack: s.array_type == ArrayType::SingleAxisBacktracking,
            gcr: s.gcr,
        },
    }
}

impl SolarModel {
    /// From the farm's nameplate data; `derate` lumps system losses and the inverter.
    pub fn new(s: &SolarInfo, derate: f64, albedo: f64) -> Self {
        let site = Site {
            latitude_deg: s.latitude_deg,
            longitude_deg: s.longitude_deg,
            elevation_m: s.elevation_m,
        };
        SolarModel {
            site,
            track: solar::position::SunTrack::new(site),
            track_at: f64::NAN,
            pressure_mbar: solar::position::pressure_mbar(s.elevation_m),
            mount: mount_of(s),
            capacity_dc_kw: s.capacity_dc_kw,
            capacity_ac_kw: s.capacity_ac_kw,
            gamma_per_c: s.temp_coefficient_per_c,
            derate,
            albedo,
            cached_at: f64::NEG_INFINITY,
            orientation: Orientation::default(),
            sun_up: false,
        }
    }

    /// Available AC power at Unix time `unix_s` from measured irradiance and temperature, kW.
    pub fn available_kw(
        &mut self,
        unix_s: f64,
        dni: f64,
        dhi: f64,
        ghi: f64,
        air_temp_c: f64,
    ) -> f64 {
        if (unix_s - self.cached_at).abs() >= SUN_REFRESH_S {
            // The track pays four ephemerides for a jump of more than one knot (a planner's
            // samples far apart, its return to the present at a re-plan), so a call far from
            // the last one takes the ephemeris directly (one): the sequence of calls decides
            // which, so the bits are repeatable.
            let near = (unix_s - self.track_at).abs() <= 2.0 * solar::position::TRACK_KNOT_S;
            let topo = if near {
                self.track.at(unix_s)
            } else {
                solar::position::topocentric(unix_s, &self.site)
            };
            self.track_at = unix_s;
            let p = topo.refracted(self.pressure_mbar, air_temp_c);
            self.sun_up = p.apparent_zenith_deg < 90.0;
            self.orientation = solar::orient(&self.mount, p.apparent_zenith_deg, p.azimuth_deg);
            self.cached_at = unix_s;
        }
        let beam_dni = if self.sun_up { dni } else { 0.0 };
        let it = solar::isotropic_poa_w_m2(beam_dni, dhi, ghi, &self.orientation, self.albedo);
        let t_cell = air_temp_c + it / 800.0 * (45.0 - 20.0);
        let p = self.capacity_dc_kw * it / 1000.0
            * self.derate
            * (1.0 + self.gamma_per_c * (t_cell - 25.0));
        p.clamp(0.0, self.capacity_ac_kw)
    }

    /// The orientation last computed.
    pub fn orientation(&self) -> &Orientation {
        &self.orientation
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cubic_fit_of_the_nrel_5mw_curve() {
        let t = crate::plant::turbine::PowerTable::read(std::path::Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/scenarios/data/turbines/nrel_5MW.csv"
        )))
        .unwrap();
        let c = CubicCurve::fit(&t.wind_speed_mps, &t.power_kw);
        assert_eq!(
            (c.cut_in_mps, c.rated_mps, c.cut_out_mps),
            (3.0, 11.4, 25.0)
        );
        // Within 5 % of rating of the table everywhere (the fit is a model, not the table).
        for v in [4.0, 6.0, 8.0, 10.0, 11.0, 12.0, 20.0] {
            let err = (c.power_kw(v) - t.power_kw(v)).abs();
            assert!(
                err < 250.0,
                "v {v}: fit {} table {}",
                c.power_kw(v),
                t.power_kw(v)
            );
        }
        assert_eq!(c.power_kw(2.0), 0.0);
        assert_eq!(c.power_kw(26.0), 0.0);
    }
}

/// A planner's view of the plant's available power: the models above applied to forecast
/// weather (or, from the labelled oracle only, the plant's own availability), averaged per
/// period. Shared by the dispatch planner and the MILP mode selector.
#[derive(Debug, Clone)]
pub struct PlannerModels {
    t0_unix_s: f64,
    wind: Option<WindModel>,
    solar: Option<SolarModel>,
    wind_efficiency: f64,
}

impl PlannerModels {
    /// The models of `ctx`'s plant; `wind_efficiency` scales the wake-free wind model.
    pub fn new(
        ctx: &super::RunContext,
        solar_derate: f64,
        albedo: f64,
        wind_efficiency: f64,
    ) -> Self {
        PlannerModels {
            t0_unix_s: ctx.t0_unix_s,
            wind: ctx.plant.wind.as_ref().map(WindModel::new),
            solar: ctx
                .plant
                .solar
                .as_ref()
                .map(|s| SolarModel::new(s, solar_derate, albedo)),
            wind_efficiency,
        }
    }

    /// Available (wind, solar) power, kW, from weather `wx` at `t_s` after the start. A weather
    /// field that is not finite gives NaN wind, so a broken forecast fails the solve it feeds
    /// (the models would map a NaN speed to zero power).
    pub fn available_kw(&mut self, t_s: f64, wx: &crate::forecast::Weather) -> (f64, f64) {
        let fields = [
            wx.wind_speed_mps,
            wx.dni_w_m2,
            wx.dhi_w_m2,
            wx.ghi_w_m2,
            wx.air_temp_c,
        ];
        let w = if fields.iter().any(|v| !v.is_finite()) {
            f64::NAN
        } else {
            self.wind
                .as_ref()
                .map_or(0.0, |m| m.available_kw(wx.wind_speed_mps))
                * self.wind_efficiency
        };
        let unix = self.t0_unix_s + t_s;
        let s = self.solar.as_mut().map_or(0.0, |m| {
            m.available_kw(unix, wx.dni_w_m2, wx.dhi_w_m2, wx.ghi_w_m2, wx.air_temp_c)
        });
        (w, s)
    }

    /// `n` periods of `dt_s` from `t_s`: demand and available power forecast at `t_s`, each the
    /// mean of `samples` evenly spaced forecast samples, and the tightest dynamic export limit
    /// of the operator's schedule inside the period.
    pub fn periods(
        &mut self,
        t_s: f64,
        n: usize,
        dt_s: f64,
        samples: usize,
        forecast: &dyn crate::forecast::Forecast,
    ) -> Vec<crate::supervisor::dispatch::lp::Period> {
        let m = samples.max(1);
        (0..n)
            .map(|i| {
                let (mut d, mut w, mut s) = (0.0, 0.0, 0.0);
                for j in 0..m {
                    let at = t_s + (i as f64 + (j as f64 + 0.5) / m as f64) * dt_s;
                    d += forecast.demand_kw(t_s, at);
                    let (ow, os) = match forecast.oracle_available_kw(at) {
                        Some(v) => v,
                        None => self.available_kw(at, &forecast.weather(t_s, at)),
                    };
                    w += ow;
                    s += os;
                }
                let k = m as f64;
                let from = t_s + i as f64 * dt_s;
                crate::supervisor::dispatch::lp::Period {
                    demand_kw: d / k,
                    wind_kw: w / k,
                    solar_kw: s / k,
                    limit_kw: forecast.poi_limit_kw(from, from + dt_s),
                }
            })
            .collect()
    }
}
