//! A scenario's weather and demand tables (`[inputs]`, `[demand]`).

use super::plant::one;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// Weather inputs.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct InputsSpec {
    /// Wind resource; required when the plant has wind.
    pub wind: Option<WindInput>,
    /// Solar resource; required when the plant has solar.
    pub solar: Option<SolarInput>,
    /// Largest allowed gap between samples inside the run, s; default ten median spacings
    /// (at least 60 s).
    pub max_gap_s: Option<f64>,
    /// Tile the weather files' days over a longer run (day `d` of the run reads the file's
    /// day `d mod n`): for long-run and reliability tests, not a climate.
    #[serde(default)]
    pub repeat_daily: bool,
}

/// Where the wind comes from.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum WindInput {
    /// hycon/Hercules CSV `time_utc, wd_mean, ws_mean`.
    HyconCsv {
        /// File path, relative to the scenario.
        path: PathBuf,
        /// Shift the file so its first sample falls at this instant (ISO-8601).
        anchor_utc: Option<String>,
    },
    /// WHOC stand-in CSV `time, amr_wind_speed, amr_wind_direction` (time in s).
    WhocCsv {
        /// File path, relative to the scenario.
        path: PathBuf,
        /// Instant of `time = 0`; defaults to the scenario start.
        anchor_utc: Option<String>,
    },
    /// The paper's synthetic resource: a mean perturbed every `perturbation_period_s` by
    /// U(-perturbation, +perturbation), sampled every `sample_period_s` within +-`jitter_fraction`,
    /// spline-fitted.
    Synthetic {
        /// Mean hub-height speed, m/s.
        mean_mps: f64,
        /// Half-width of the uniform perturbation of the mean, m/s.
        #[serde(default = "default_perturb")]
        perturbation_mps: f64,
        /// Period of the mean's perturbation, s.
        #[serde(default = "default_perturb_period")]
        perturbation_period_s: f64,
        /// Relative half-width of the sample jitter.
        #[serde(default = "default_jitter")]
        jitter_fraction: f64,
        /// Spacing of the jittered samples the spline passes through, s.
        #[serde(default = "default_sample_period")]
        sample_period_s: f64,
        /// Constant wind direction, deg.
        direction_deg: f64,
        /// Added to the scenario seed for this wind (another draw with all else equal).
        #[serde(default)]
        seed_offset: u64,
    },
    /// Constant wind.
    Constant {
        /// Speed, m/s.
        speed_mps: f64,
        /// Direction, deg.
        direction_deg: f64,
    },
    /// The wind of a raw NSRDB year (PSM3 or PSM4 at 30 min), lifted to the hub height of
    /// `[wind]` and made turbulent (Kaimal) with a seeded direction meander.
    NsrdbYear {
        /// File path, relative to the scenario.
        path: PathBuf,
        /// Override of the file's `Time Zone`, h east of UTC.
        utc_offset_override_h: Option<f64>,
        /// Height of the file's wind speed, m (NSRDB: 2 m).
        #[serde(default = "two")]
        measurement_height_m: f64,
        /// Power-law shear exponent to the hub.
        #[serde(default = "default_alpha_wind")]
        shear_exponent: f64,
        /// Turbulence intensity at the hub.
        #[serde(default = "default_ti_wind")]
        turbulence_intensity: f64,
        /// Standard deviation of the direction meander, deg.
        #[serde(default = "default_meander_sd")]
        meander_sd_deg: f64,
        /// Time constant of the meander, s.
        #[serde(default = "default_meander_s")]
        meander_s: f64,
        /// Offset of the turbulence's seed stream from `time.seed`.
        #[serde(default)]
        seed_offset: u64,
    },
}

fn two() -> f64 {
    2.0
}
fn default_alpha_wind() -> f64 {
    0.143
}
fn default_ti_wind() -> f64 {
    0.1
}
fn default_meander_sd() -> f64 {
    5.0
}
fn default_meander_s() -> f64 {
    300.0
}

/// The variability process of one class of 30-min interval (`crate::downscale`):
/// `k = (k_base + amplitude (u − sunny share)) (1 + n)`, `u` the sunny/shaded telegraph
/// (exponential dwell times) smoothed with time constant `edge_s`, `n` a relative
/// Ornstein–Uhlenbeck texture.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ClassParams {
    /// Index swing between sunny and shaded.
    pub amplitude: f64,
    /// Swing added per unit of the interval's 30-min jump (the mean absolute change of the
    /// file's index to its two neighbours): a day whose half hours differ more has larger
    /// clouds passing.
    #[serde(default)]
    pub amplitude_per_jump: f64,
    /// Mean sunny dwell, s.
    pub sunny_dwell_s: f64,
    /// Mean shaded dwell, s.
    pub shaded_dwell_s: f64,
    /// Time constant of a cloud edge, s.
    pub edge_s: f64,
    /// Standard deviation of the texture, relative to the index.
    pub texture_sd: f64,
    /// Time constant of the texture, s.
    pub texture_s: f64,
    /// Standard deviation of the log of an interval's variability level: each interval's
    /// swing and texture are scaled by a seeded lognormal factor of mean 1 (measured half
    /// hours of one class and jump range from calm to stormy; 0 = every one alike).
    #[serde(default)]
    pub spread: f64,
    /// Standard deviation of the log of an interval's texture level (the same draw as the
    /// swing's: a calm half hour is calm in both); `texture_sd` is the median interval's.
    #[serde(default)]
    pub texture_spread: f64,
}

impl ClassParams {
    /// Long-run share of time sunny (what keeps the telegraph's mean at zero).
    pub fn sunny_fraction(&self) -> f64 {
        self.sunny_dwell_s / (self.sunny_dwell_s + self.shaded_dwell_s)
    }
}

/// The variability process of each class (`[inputs.solar.nsrdb_year.variability]`).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct IrradianceParams {
    /// Clear intervals.
    pub clear: ClassParams,
    /// Broken-cloud intervals.
    pub broken: ClassParams,
    /// Overcast intervals.
    pub overcast: ClassParams,
}

impl IrradianceParams {
    /// Starting values before any fit: a calm clear sky, broken clouds of minutes with 10-s
    /// edges, a grey overcast (what a class without measured windows keeps).
    pub fn unfitted() -> Self {
        IrradianceParams {
            clear: ClassParams {
                amplitude: 0.0,
                amplitude_per_jump: 0.0,
                sunny_dwell_s: 600.0,
                shaded_dwell_s: 600.0,
                edge_s: 10.0,
                texture_sd: 0.01,
                texture_s: 120.0,
                spread: 0.0,
                texture_spread: 0.0,
            },
            broken: ClassParams {
                amplitude: 0.5,
                amplitude_per_jump: 0.0,
                sunny_dwell_s: 300.0,
                shaded_dwell_s: 200.0,
                edge_s: 10.0,
                texture_sd: 0.03,
                texture_s: 60.0,
                spread: 0.0,
                texture_spread: 0.0,
            },
            overcast: ClassParams {
                amplitude: 0.1,
                amplitude_per_jump: 0.0,
                sunny_dwell_s: 120.0,
                shaded_dwell_s: 600.0,
                edge_s: 30.0,
                texture_sd: 0.04,
                texture_s: 120.0,
                spread: 0.0,
                texture_spread: 0.0,
            },
        }
    }
}

impl Default for IrradianceParams {
    /// The fit on every measured day pooled (`crate::downscale::fit::all_measured_days`: the
    /// BSRN Payerne month and the two SRRL days; 113 clear, 569 broken and 49 overcast
    /// windows). The edge time constants are the starting values (1-min data cannot resolve
    /// them).
    fn default() -> Self {
        IrradianceParams {
            clear: ClassParams {
                amplitude: 0.01668497811366842,
                amplitude_per_jump: 3.7492874061266237,
                sunny_dwell_s: 477.8181818181818,
                shaded_dwell_s: 374.2105263157895,
                edge_s: 10.0,
                texture_sd: 0.0019433795064302112,
                texture_s: 120.0,
                spread: 1.1560781987907591,
                texture_spread: 1.634379617776992,
            },
            broken: ClassParams {
                amplitude: 0.12601596126681036,
                amplitude_per_jump: 0.9004006861655361,
                sunny_dwell_s: 442.0,
                shaded_dwell_s: 461.40495867768595,
                edge_s: 10.0,
                texture_sd: 0.03589769320629274,
                texture_s: 120.0,
                spread: 0.926734437193123,
                texture_spread: 1.1998454348900465,
            },
            overcast: ClassParams {
                amplitude: 0.02576362227232079,
                amplitude_per_jump: 1.9011286148567874,
                sunny_dwell_s: 740.0,
                shaded_dwell_s: 562.5,
                edge_s: 30.0,
                texture_sd: 0.0252829482184189,
                texture_s: 120.0,
                spread: 0.910059805125117,
                texture_spread: 1.6274684164262387,
            },
        }
    }
}

fn default_perturb() -> f64 {
    2.0
}
fn default_perturb_period() -> f64 {
    600.0
}
fn default_jitter() -> f64 {
    0.05
}
fn default_sample_period() -> f64 {
    30.0
}

/// Where the irradiance and temperature come from.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SolarInput {
    /// NREL SRRL BMS export (columns found by name).
    Srrl {
        /// File path, relative to the scenario.
        path: PathBuf,
        /// Read the clock in this zone (h east of UTC) whatever the stamps say. The shipped
        /// SRRL file is stamped -06:00 but is MST: use -7.
        utc_offset_override_h: Option<f64>,
        /// Shift the file so its first sample falls at this instant (ISO-8601).
        anchor_utc: Option<String>,
    },
    /// A raw NSRDB year (PSM3 or PSM4 at 30 min) downscaled to the plant step with seeded,
    /// class-dependent variability (`crate::downscale`); the run's `[time]` picks the days.
    NsrdbYear {
        /// File path, relative to the scenario.
        path: PathBuf,
        /// Override of the file's `Time Zone`, h east of UTC.
        utc_offset_override_h: Option<f64>,
        /// Offset of the variability's seed stream from `time.seed`.
        #[serde(default)]
        seed_offset: u64,
        /// The variability process of each class of interval.
        #[serde(default)]
        variability: IrradianceParams,
    },
    /// Raw NSRDB PSM3 CSV (two metadata lines, then the header).
    Psm3 {
        /// File path, relative to the scenario.
        path: PathBuf,
        /// Override of the file's `Time Zone`, h east of UTC.
        utc_offset_override_h: Option<f64>,
        /// Shift the file so its first sample falls at this instant (ISO-8601).
        anchor_utc: Option<String>,
    },
    /// Any CSV with an ISO time column and named irradiance/temperature columns
    /// (defaults: pvlib's PSM3 export, time in the first column, `GHI, DNI, DHI, Temperature`).
    WeatherCsv {
        /// File path, relative to the scenario.
        path: PathBuf,
        /// Time column; default the first column.
        time_column: Option<String>,
        /// GHI column name.
        #[serde(default = "ghi_name")]
        ghi_column: String,
        /// DNI column name.
        #[serde(default = "dni_name")]
        dni_column: String,
        /// DHI column name.
        #[serde(default = "dhi_name")]
        dhi_column: String,
        /// Air temperature column name.
        #[serde(default = "temp_name")]
        air_temp_column: String,
        /// Wind speed column (for the cell temperature); absent means 1 m/s.
        wind_speed_column: Option<String>,
        /// Station pressure column, mbar (for the sun position's refraction); absent means
        /// the solar farm's `pressure_mbar`.
        pressure_column: Option<String>,
        /// Read the clock in this zone (h east of UTC) whatever the stamps say.
        utc_offset_override_h: Option<f64>,
        /// Shift the file so its first sample falls at this instant (ISO-8601).
        anchor_utc: Option<String>,
    },
    /// Constant irradiance and temperature.
    Constant {
        /// GHI, W/m2.
        ghi_w_m2: f64,
        /// DNI, W/m2.
        dni_w_m2: f64,
        /// DHI, W/m2.
        dhi_w_m2: f64,
        /// Air temperature, deg C.
        air_temp_c: f64,
        /// Wind speed at the array, m/s.
        #[serde(default = "one")]
        wind_speed_mps: f64,
    },
}

fn ghi_name() -> String {
    "GHI".into()
}
fn dni_name() -> String {
    "DNI".into()
}
fn dhi_name() -> String {
    "DHI".into()
}
fn temp_name() -> String {
    "Temperature".into()
}

/// The plant's power demand `P_r(t)`.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum DemandSpec {
    /// No reference (the scenario has no `[demand]`): the plant tracks its interconnect limit,
    /// or — without one — runs unlimited, as hycon does; the metrics that need a demand are
    /// omitted.
    #[default]
    None,
    /// Constant demand.
    Constant {
        /// Demand, kW.
        power_kw: f64,
    },
    /// A step at `at_s` (s after start).
    Step {
        /// Demand before the step, kW.
        before_kw: f64,
        /// Demand from the step on, kW.
        after_kw: f64,
        /// Time of the step, s after start.
        at_s: f64,
    },
    /// A linear ramp between two times.
    Ramp {
        /// Demand until `start_s`, kW.
        from_kw: f64,
        /// Demand from `end_s` on, kW.
        to_kw: f64,
        /// Ramp start, s after start.
        start_s: f64,
        /// Ramp end, s after start.
        end_s: f64,
    },
    /// Seeded REG-A-like regulation around a base: `base + band * s(t)`.
    Rega {
        /// Base demand, kW (ignored where `base_profile_kw` is given).
        base_kw: f64,
        /// Regulation band, kW.
        band_kw: f64,
        /// Optional piecewise-linear base `[[t_s, kW], ...]` (s after start) replacing `base_kw`.
        #[serde(default)]
        base_profile_kw: Vec<[f64; 2]>,
        /// Period of `base_profile_kw`, s: the profile repeats (time after start modulo the
        /// period; a daily profile over a year is 86400). Absent: held at its last value.
        profile_period_s: Option<f64>,
        /// Mean of the signal's targets in [-1, 1]; default drawn from the seed in [-0.25, 0.25]
        /// so the signal does not integrate to zero.
        bias: Option<f64>,
        /// Shortest and longest hold of a target, s.
        #[serde(default = "default_hold")]
        hold_s: [f64; 2],
        /// Full-scale slew limit: time to move from -1 to +1, s.
        #[serde(default = "default_slew")]
        full_swing_s: f64,
        /// Added to the scenario seed for this signal (to draw another signal with all else equal).
        #[serde(default)]
        seed_offset: u64,
    },
    /// A REG-A file (one column per day, `HH:MM:SS` rows at 2 s): `base + band * s(t)`.
    RegaFile {
        /// File path, relative to the scenario.
        path: PathBuf,
        /// Day column by header text.
        column: Option<String>,
        /// Day column by 0-based index (when `column` is absent); default 0.
        day_index: Option<usize>,
        /// Base demand, kW.
        base_kw: f64,
        /// Regulation band, kW.
        band_kw: f64,
        /// Midnight of the day the file describes (ISO-8601); default the scenario start's UTC day.
        day_start_utc: Option<String>,
    },
    /// A power time series from a CSV.
    File {
        /// File path, relative to the scenario.
        path: PathBuf,
        /// Time column name.
        #[serde(default = "time_utc_name")]
        time_column: String,
        /// Power column name.
        #[serde(default = "power_ref_name")]
        power_column: String,
        /// Times are ISO stamps (`iso`) or seconds after `anchor_utc` (`seconds`).
        #[serde(default)]
        time_format: FileTimeFormat,
        /// Instant of time 0 for `seconds`, or where the first ISO sample is moved to.
        anchor_utc: Option<String>,
        /// Multiplier applied to the values (e.g. 1000 for a file in MW).
        #[serde(default = "one")]
        scale: f64,
    },
}

fn default_hold() -> [f64; 2] {
    [60.0, 300.0]
}
fn default_slew() -> f64 {
    300.0
}
fn time_utc_name() -> String {
    "time_utc".into()
}
fn power_ref_name() -> String {
    "plant_power_reference".into()
}

/// How a demand file writes time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FileTimeFormat {
    /// ISO-8601 stamps.
    #[default]
    Iso,
    /// Seconds after `anchor_utc` (default the scenario start).
    Seconds,
}
