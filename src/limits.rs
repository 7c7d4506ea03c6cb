//! The declared range of every numeric input field, in one place.
//!
//! Every number a user can give the workbench — scenario and sweep keys, the standalone
//! system files of `hwb plant`, the observation and state of `hwb decide`, the command-line
//! options, and the columns of data files — has exactly one entry here: its dotted key, its
//! closed (or, for the lower end, open) interval and its unit. The documents are checked
//! against these tables *before* they are deserialized, so a value out of range is refused
//! before anything is sized from it, with the file, line and key named; the cross-field rules
//! (`soc_min < soc_max`, a period a multiple of `dt_s`, hub height above the rotor's radius, …)
//! stay with the validation of each format. `hwb ranges` prints these tables (the README's
//! "Declared ranges" section is that output).
//!
//! The ceilings are physical or practical, generous on purpose: 10 GW for a power, 100 GWh for
//! an energy, ten years for a time. Within them every model stays finite; beyond them a value
//! is a typo or an attack.
//!
//! Keys: `a.b` for tables, `a[]` for every element of an array (of tables or numbers), and
//! `a[][0]` for the first number of each pair in an array of pairs.
// Parsed numbers reach integers only through `crate::num`'s checked conversions.
#![deny(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_possible_wrap
)]

use crate::error::{Error, ErrorKind, Result, short};
use std::sync::atomic::{AtomicBool, Ordering};

/// Largest power anywhere in the workbench, kW (10 GW: beyond the largest plants built).
pub const POWER_MAX_KW: f64 = 1e7;
/// Largest energy, kWh (100 GWh).
pub const ENERGY_MAX_KWH: f64 = 1e8;
/// Longest time or duration, s (ten years).
pub const TIME_MAX_S: f64 = 3.2e8;
/// Largest seed or seed offset: integers up to 2^53 are exact in every format that carries
/// them (TOML, JSON, the CSV outputs).
pub const SEED_MAX: f64 = 9_007_199_254_740_992.0;
/// Longest string value, bytes (names, paths, descriptions, time stamps).
pub const STRING_MAX_BYTES: usize = 4096;

/// Default cap on the work of one command, in component-steps of `crate::budget` (about a
/// minute of one core).
pub const MAX_WORK: f64 = 2e9;
/// Default cap on the memory one command may hold, bytes (the resource budget's, see
/// `crate::budget`; the CSV reader bounds its tables by it too).
pub const MAX_MEMORY_BYTES: f64 = 2e9;

/// Whether `--allow-large` lifted the caps of this process.
static ALLOW_LARGE: AtomicBool = AtomicBool::new(false);

/// Lifts every cap of this process (the CLI's `--allow-large`); data files are then read up
/// to [`crate::files::DATA_MAX_BYTES_LARGE`].
pub fn set_allow_large(yes: bool) {
    ALLOW_LARGE.store(yes, Ordering::Relaxed);
    crate::files::set_data_cap(if yes {
        crate::files::DATA_MAX_BYTES_LARGE
    } else {
        crate::files::DATA_MAX_BYTES_DEFAULT
    });
}

/// Whether the caps are lifted.
pub fn allow_large() -> bool {
    ALLOW_LARGE.load(Ordering::Relaxed)
}

/// One declared range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limit {
    /// Dotted key (see the module documentation for array keys).
    pub key: &'static str,
    /// Lower end.
    pub lo: f64,
    /// Whether the lower end itself is excluded (`> lo` rather than `>= lo`).
    pub lo_open: bool,
    /// Upper end (included).
    pub hi: f64,
    /// Unit, for messages and the documentation (`-` when dimensionless).
    pub unit: &'static str,
}

/// `[lo, hi]`.
const fn c(key: &'static str, lo: f64, hi: f64, unit: &'static str) -> Limit {
    Limit {
        key,
        lo,
        lo_open: false,
        hi,
        unit,
    }
}

/// `(lo, hi]`.
const fn o(key: &'static str, lo: f64, hi: f64, unit: &'static str) -> Limit {
    Limit {
        key,
        lo,
        lo_open: true,
        hi,
        unit,
    }
}

impl Limit {
    /// Whether `v` lies in the range (NaN never does).
    pub fn contains(&self, v: f64) -> bool {
        let above = if self.lo_open {
            v > self.lo
        } else {
            v >= self.lo
        };
        above && v <= self.hi
    }

    /// The range as text: `(0, 3600] s`.
    pub fn describe(&self) -> String {
        let unit = if self.unit == "-" {
            String::new()
        } else {
            format!(" {}", self.unit)
        };
        format!(
            "{}{}, {}]{unit}",
            if self.lo_open { "(" } else { "[" },
            short(self.lo),
            short(self.hi)
        )
    }

    /// `v` if it lies in the range; an error naming `field` (the key as written, with real
    /// indices) otherwise.
    pub fn check(&self, field: &str, v: f64) -> Result<f64> {
        if self.contains(v) {
            return Ok(v);
        }
        let kind = if v.is_finite() {
            ErrorKind::OutOfRange
        } else {
            ErrorKind::NonFinite
        };
        Err(Error::new(
            kind,
            format!("must lie in {}, got {}", self.describe(), short(v)),
        )
        .with_field(field))
    }
}

/// The FO gains and models, shared by `[supervisor.fo]` and `[supervisor.fo_switching]`
/// (declared once, checked under both tables).
const FO_COMMON: &[Limit] = &[
    o("eta", 0.0, 1e3, "-"),
    o("beta", 0.0, 1e6, "1/s"),
    c("qr", 0.0, 1e6, "1/kW"),
    o("dt_s", 0.0, 86_400.0, "s"),
    c("rate_limits_kw_per_s[]", 0.0, 1e9, "kW/s"),
    o("energy_horizon_s", 0.0, TIME_MAX_S, "s"),
    c("albedo", 0.0, 1.0, "-"),
    c("solar_derate", 0.01, 1.0, "-"),
    c("wind_efficiency", 0.01, 1.0, "-"),
    c("qp.dense_max_iter", 1.0, 10_000.0, "-"),
    c("qp.clarabel_max_iter", 1.0, 10_000.0, "-"),
    c("qp.clarabel_tol", 1e-15, 1e-3, "-"),
    c("qp.clarabel_tol_ktratio", 1e-15, 1e-3, "-"),
    c("qp.clarabel_retry_tol", 1e-15, 1e-3, "-"),
    c("qp.clarabel_retry_tol_ktratio", 1e-15, 1e-3, "-"),
];

/// The planners' dispatch weights, shared by dispatch and the mode MILP.
const WEIGHTS: &[Limit] = &[
    c("weights.track_per_kwh", 0.0, 1e9, "1/kWh"),
    c("weights.throughput_per_kwh", 0.0, 1e9, "1/kWh"),
    c("weights.curtail_per_kwh", 0.0, 1e9, "1/kWh"),
    c("weights.terminal_per_kwh", 0.0, 1e9, "1/kWh"),
];

/// The planners' own models, shared by dispatch and the mode MILP.
const PLANNER_MODELS: &[Limit] = &[
    c("wind_efficiency", 0.01, 1.0, "-"),
    c("solar_derate", 0.01, 1.0, "-"),
    c("albedo", 0.0, 1.0, "-"),
];

/// The battery, shared by a scenario's `[battery]` and `hwb plant battery`.
const BATTERY: &[Limit] = &[
    o("charge_rate_kw", 0.0, POWER_MAX_KW, "kW"),
    o("discharge_rate_kw", 0.0, POWER_MAX_KW, "kW"),
    o("energy_kwh", 0.0, ENERGY_MAX_KWH, "kWh"),
    c("soc_initial", 0.0, 1.0, "-"),
    c("soc_min", 0.0, 1.0, "-"),
    c("soc_max", 0.0, 1.0, "-"),
    o("roundtrip_efficiency", 0.0, 1.0, "-"),
    o("ramp_up_kw_per_s", 0.0, 1e9, "kW/s"),
    o("ramp_down_kw_per_s", 0.0, 1e9, "kW/s"),
    o("self_discharge_tau_s", 0.0, 1e12, "s"),
];

/// The wake model and ambient flow, shared by `[wind.wake]` and `hwb plant wind`'s `[wake]`.
const WAKE: &[Limit] = &[
    o("window_s", 0.0, 86_400.0, "s"),
    c("speed_threshold_mps", 0.0, 10.0, "m/s"),
    c("direction_threshold_deg", 0.0, 180.0, "deg"),
    c("turbulence_intensity", 0.0, 1.0, "-"),
    c("shear_exponent", 0.0, 1.0, "-"),
    c("air_density_kg_m3", 0.5, 1.5, "kg/m3"),
    o("alpha", 0.0, 10.0, "-"),
    o("beta", 0.0, 1.0, "-"),
    c("ka", 0.0, 2.0, "-"),
    c("kb", 0.0, 0.5, "-"),
];

/// Keys of a scenario file that are not in a shared group.
const SCENARIO_OWN: &[Limit] = &[
    c("time.duration_s", 0.0, TIME_MAX_S, "s"),
    c("time.dt_s", 1e-3, 3600.0, "s"),
    c("time.supervisory_period_s", 1e-3, 86_400.0, "s"),
    c("time.seed", 0.0, SEED_MAX, "-"),
    c("wind.n_turbines", 1.0, 1000.0, "-"),
    o("wind.rotor_diameter_m", 0.0, 400.0, "m"),
    o("wind.hub_height_m", 0.0, 500.0, "m"),
    o("wind.filter_tau_s", 0.0, 3600.0, "s"),
    c("wind.layout_x_m[]", -1e5, 1e5, "m"),
    c("wind.layout_y_m[]", -1e5, 1e5, "m"),
    o("wind.rating_kw", 0.0, POWER_MAX_KW, "kW"),
    o("solar.capacity_dc_kw", 0.0, POWER_MAX_KW, "kW"),
    c("solar.dc_ac_ratio", 0.1, 10.0, "-"),
    c("solar.latitude_deg", -90.0, 90.0, "deg"),
    c("solar.longitude_deg", -180.0, 180.0, "deg"),
    c("solar.elevation_m", -500.0, 9000.0, "m"),
    c("solar.tilt_deg", 0.0, 90.0, "deg"),
    c("solar.azimuth_deg", 0.0, 360.0, "deg"),
    c("solar.gcr", 0.01, 0.99, "-"),
    c("solar.losses_pct", 0.0, 99.0, "%"),
    c("solar.inverter_efficiency_pct", 1.0, 100.0, "%"),
    c("solar.temp_coefficient_per_c", -0.05, 0.0, "1/degC"),
    c("solar.rotation_limit_deg", 0.0, 90.0, "deg"),
    c("solar.albedo", 0.0, 1.0, "-"),
    c("solar.pressure_mbar", 300.0, 1100.0, "mbar"),
    o("inputs.max_gap_s", 0.0, TIME_MAX_S, "s"),
    c("inputs.wind.synthetic.mean_mps", 0.0, 40.0, "m/s"),
    c("inputs.wind.synthetic.perturbation_mps", 0.0, 40.0, "m/s"),
    c(
        "inputs.wind.synthetic.perturbation_period_s",
        1.0,
        TIME_MAX_S,
        "s",
    ),
    c("inputs.wind.synthetic.jitter_fraction", 0.0, 0.5, "-"),
    c("inputs.wind.synthetic.sample_period_s", 0.5, 86_400.0, "s"),
    c("inputs.wind.synthetic.direction_deg", 0.0, 360.0, "deg"),
    c("inputs.wind.constant.speed_mps", 0.0, 70.0, "m/s"),
    c("inputs.wind.constant.direction_deg", 0.0, 360.0, "deg"),
    c("inputs.solar.srrl.utc_offset_override_h", -14.0, 14.0, "h"),
    c("inputs.solar.psm3.utc_offset_override_h", -14.0, 14.0, "h"),
    c(
        "inputs.solar.weather_csv.utc_offset_override_h",
        -14.0,
        14.0,
        "h",
    ),
    c("inputs.solar.constant.ghi_w_m2", 0.0, 1500.0, "W/m2"),
    c("inputs.solar.constant.dni_w_m2", 0.0, 1500.0, "W/m2"),
    c("inputs.solar.constant.dhi_w_m2", 0.0, 1500.0, "W/m2"),
    c("inputs.solar.constant.air_temp_c", -60.0, 60.0, "degC"),
    c("inputs.solar.constant.wind_speed_mps", 0.0, 70.0, "m/s"),
    c("demand.constant.power_kw", 0.0, POWER_MAX_KW, "kW"),
    c("demand.step.before_kw", 0.0, POWER_MAX_KW, "kW"),
    c("demand.step.after_kw", 0.0, POWER_MAX_KW, "kW"),
    c("demand.step.at_s", -TIME_MAX_S, TIME_MAX_S, "s"),
    c("demand.ramp.from_kw", 0.0, POWER_MAX_KW, "kW"),
    c("demand.ramp.to_kw", 0.0, POWER_MAX_KW, "kW"),
    c("demand.ramp.start_s", -TIME_MAX_S, TIME_MAX_S, "s"),
    c("demand.ramp.end_s", -TIME_MAX_S, TIME_MAX_S, "s"),
    c("demand.rega.base_kw", 0.0, POWER_MAX_KW, "kW"),
    c("demand.rega.band_kw", 0.0, POWER_MAX_KW, "kW"),
    c(
        "demand.rega.base_profile_kw[][0]",
        -TIME_MAX_S,
        TIME_MAX_S,
        "s",
    ),
    c("demand.rega.base_profile_kw[][1]", 0.0, POWER_MAX_KW, "kW"),
    c("demand.rega.bias", -1.0, 1.0, "-"),
    c("demand.rega.hold_s[]", 1.0, TIME_MAX_S, "s"),
    c("demand.rega.full_swing_s", 1.0, TIME_MAX_S, "s"),
    c("demand.rega.seed_offset", 0.0, SEED_MAX, "-"),
    c("demand.rega_file.day_index", 0.0, 10_000.0, "-"),
    c("demand.rega_file.base_kw", 0.0, POWER_MAX_KW, "kW"),
    c("demand.rega_file.band_kw", 0.0, POWER_MAX_KW, "kW"),
    o("demand.file.scale", 0.0, 1e6, "-"),
    c("measurement_fault[].from_s", 0.0, TIME_MAX_S, "s"),
    c("measurement_fault[].to_s", 0.0, TIME_MAX_S, "s"),
    c("budget.max_work", 1.0, 1e15, "-"),
    c("budget.max_trace_bytes", 0.0, 1e15, "B"),
    o("supervisor[].period_s", 0.0, 86_400.0, "s"),
    c("supervisor[].rule_based.soc_threshold", 0.0, 1.0, "-"),
    o("supervisor[].rule_based.filter_alpha", 0.0, 1.0, "-"),
    c("supervisor[].rule_based.saturation_fraction", 0.0, 1.0, "-"),
    c("supervisor[].fo.qb", 0.0, 1e9, "-"),
    c("supervisor[].fo.u0_kw[]", 0.0, POWER_MAX_KW, "kW"),
    c("supervisor[].fo_switching.qb_charging", 0.0, 1e9, "-"),
    c("supervisor[].fo_switching.qb_discharging", 0.0, 1e9, "-"),
    o(
        "supervisor[].fo_switching.select_every_s",
        0.0,
        86_400.0,
        "s",
    ),
    c(
        "supervisor[].fo_switching.switch_threshold_kw",
        0.0,
        POWER_MAX_KW,
        "kW",
    ),
    o(
        "supervisor[].fo_switching.milp.interval_s",
        0.0,
        86_400.0,
        "s",
    ),
    o(
        "supervisor[].fo_switching.milp.horizon_s",
        0.0,
        30.0 * 86_400.0,
        "s",
    ),
    o(
        "supervisor[].fo_switching.milp.replan_every_s",
        0.0,
        30.0 * 86_400.0,
        "s",
    ),
    c(
        "supervisor[].fo_switching.milp.dwell_intervals",
        1.0,
        10_000.0,
        "-",
    ),
    c(
        "supervisor[].fo_switching.milp.switch_penalty",
        0.0,
        1e9,
        "-",
    ),
    c("supervisor[].fo_switching.milp.mode_cost", 0.0, 1e9, "-"),
    c(
        "supervisor[].fo_switching.milp.stored_value_per_kwh",
        0.0,
        1e6,
        "1/kWh",
    ),
    c(
        "supervisor[].fo_switching.milp.samples_per_interval",
        1.0,
        1000.0,
        "-",
    ),
    c("supervisor[].fo_switching.milp.mip_gap", 0.0, 1.0, "-"),
    o(
        "supervisor[].fo_switching.milp.time_limit_s",
        0.0,
        3600.0,
        "s",
    ),
    c(
        "supervisor[].fo_switching.hysteresis.band_kw",
        0.0,
        POWER_MAX_KW,
        "kW",
    ),
    c(
        "supervisor[].fo_switching.hysteresis.soc_margin",
        0.0,
        0.5,
        "-",
    ),
    c(
        "supervisor[].fo_switching.hysteresis.min_dwell_s",
        0.0,
        TIME_MAX_S,
        "s",
    ),
    c(
        "supervisor[].fo_switching.hysteresis.filter_s",
        0.0,
        TIME_MAX_S,
        "s",
    ),
    c(
        "supervisor[].fo_switching.hysteresis.wind_efficiency",
        0.01,
        1.0,
        "-",
    ),
    o("supervisor[].dispatch.period_s", 0.0, 86_400.0, "s"),
    o("supervisor[].dispatch.replan_every_s", 0.0, TIME_MAX_S, "s"),
    o("supervisor[].dispatch.horizon_s", 0.0, TIME_MAX_S, "s"),
    c("supervisor[].dispatch.terminal_soc", 0.0, 1.0, "-"),
    c("supervisor[].dispatch.samples_per_period", 1.0, 1000.0, "-"),
    o("supervisor[].dispatch.time_limit_s", 0.0, 3600.0, "s"),
    c("supervisor[].forecast.noisy.spread_1h", 0.0, 3.0, "-"),
    o(
        "supervisor[].forecast.noisy.correlation_time_s",
        0.0,
        TIME_MAX_S,
        "s",
    ),
    c("supervisor[].forecast.noisy.bias", -2.0, 2.0, "-"),
    c(
        "supervisor[].forecast.noisy.resolution_s",
        1.0,
        86_400.0,
        "s",
    ),
    c(
        "supervisor[].forecast.noisy.seed_offset",
        0.0,
        SEED_MAX,
        "-",
    ),
];

/// Keys of a sweep file.
const SWEEP: &[Limit] = &[
    c("axes.seed[]", 0.0, SEED_MAX, "-"),
    c("axes.seed.from", 0.0, SEED_MAX, "-"),
    c("axes.seed.to", 0.0, SEED_MAX, "-"),
    c("axes.demand_seed[]", 0.0, SEED_MAX, "-"),
    c("axes.demand_seed.from", 0.0, SEED_MAX, "-"),
    c("axes.demand_seed.to", 0.0, SEED_MAX, "-"),
    c("axes.forecast_seed[]", 0.0, SEED_MAX, "-"),
    c("axes.forecast_seed.from", 0.0, SEED_MAX, "-"),
    c("axes.forecast_seed.to", 0.0, SEED_MAX, "-"),
    c("axes.forecast_spread[]", 0.0, 3.0, "-"),
    // A parameter value's own range is that of the scenario key it sets, checked when the
    // sweep is loaded; this bound only keeps the number finite.
    c("axes.param[].values[]", -1e15, 1e15, "-"),
];

/// Keys of `hwb plant solar`'s system file (PVWatts' names).
const PVWATTS: &[Limit] = &[
    o("system_capacity_kw", 0.0, POWER_MAX_KW, "kW"),
    c("dc_ac_ratio", 0.1, 10.0, "-"),
    c("inv_eff", 1.0, 100.0, "%"),
    c("losses", -5.0, 99.0, "%"),
    c("array_type", 0.0, 3.0, "-"),
    c("tilt", 0.0, 90.0, "deg"),
    c("azimuth", 0.0, 360.0, "deg"),
    c("gcr", 0.01, 0.99, "-"),
    c("module_type", 0.0, 2.0, "-"),
    c("rotlim", 0.0, 90.0, "deg"),
    c("albedo", 0.0, 1.0, "-"),
    c("lat", -90.0, 90.0, "deg"),
    c("lon", -180.0, 180.0, "deg"),
    c("elev", -500.0, 9000.0, "m"),
    c("pressure_mbar", 300.0, 1100.0, "mbar"),
];

/// Keys of `hwb plant wind`'s system file that are not `[wake]` keys.
const WIND_SYSTEM_OWN: &[Limit] = &[
    o("rotor_diameter_m", 0.0, 400.0, "m"),
    o("hub_height_m", 0.0, 500.0, "m"),
];

/// Fields of `hwb decide`'s observation.
const OBSERVATION: &[Limit] = &[
    c("t_s", 0.0, TIME_MAX_S, "s"),
    c("demand_kw", -POWER_MAX_KW, POWER_MAX_KW, "kW"),
    c("wind_kw", -POWER_MAX_KW, POWER_MAX_KW, "kW"),
    c("solar_kw", -POWER_MAX_KW, POWER_MAX_KW, "kW"),
    c("battery_kw", -POWER_MAX_KW, POWER_MAX_KW, "kW"),
    c("soc", 0.0, 1.0, "-"),
    c("wind_speed_mps", 0.0, 70.0, "m/s"),
    c("wind_dir_deg", 0.0, 360.0, "deg"),
    c("ghi_w_m2", 0.0, 1500.0, "W/m2"),
    c("dni_w_m2", 0.0, 1500.0, "W/m2"),
    c("dhi_w_m2", 0.0, 1500.0, "W/m2"),
    c("air_temp_c", -60.0, 60.0, "degC"),
];

/// Fields of a state file of `hwb decide` (`--state`), by supervisor kind.
const STATE: &[Limit] = &[
    c("fo.u_kw[]", 0.0, POWER_MAX_KW, "kW"),
    c(
        "rule_based.filtered_wind_kw",
        -POWER_MAX_KW,
        POWER_MAX_KW,
        "kW",
    ),
    c(
        "rule_based.filtered_solar_kw",
        -POWER_MAX_KW,
        POWER_MAX_KW,
        "kW",
    ),
    c(
        "rule_based.wind_reference_kw",
        -POWER_MAX_KW,
        POWER_MAX_KW,
        "kW",
    ),
    c(
        "rule_based.solar_reference_kw",
        -POWER_MAX_KW,
        POWER_MAX_KW,
        "kW",
    ),
];

/// Command-line options (the upper end of `--jobs` is the machine's cores, checked apart).
pub const CLI: &[Limit] = &[
    c("--jobs", 0.0, 1024.0, "-"),
    c("--seeds", 1.0, 1000.0, "-"),
    c("--spreads", 0.0, 3.0, "-"),
];

/// Wind speed in a data file, m/s.
pub const WIND_SPEED: Limit = c("wind_speed_mps", 0.0, 70.0, "m/s");
/// Wind direction in a data file, deg.
pub const WIND_DIR: Limit = c("wind_dir_deg", 0.0, 360.0, "deg");
/// Irradiance in a data file, W/m2: down to -30 is a sensor's night offset (clamped to 0 where
/// weather is read); below is refused. The solar constant bounds it above.
pub const IRRADIANCE: Limit = c("irradiance_w_m2", -30.0, 1500.0, "W/m2");
/// Air temperature in a data file, deg C.
pub const AIR_TEMP: Limit = c("air_temp_c", -60.0, 60.0, "degC");
/// Station pressure in a data file, mbar (the highest and lowest sites with weather stations).
pub const PRESSURE: Limit = c("pressure_mbar", 300.0, 1100.0, "mbar");
/// A demand in a data file (demand files before their `scale`, forecast files), kW.
pub const DEMAND: Limit = c("demand_kw", 0.0, POWER_MAX_KW, "kW");
/// A normalized regulation signal (published files round to 6 decimals, hence the 1e-9).
pub const REGULATION_SIGNAL: Limit = c("regulation_signal", -1.0 - 1e-9, 1.0 + 1e-9, "-");

/// Columns of data files, by the quantity they carry.
pub const COLUMNS: &[Limit] = &[
    WIND_SPEED,
    WIND_DIR,
    IRRADIANCE,
    AIR_TEMP,
    PRESSURE,
    DEMAND,
    REGULATION_SIGNAL,
    c("turbine_wind_speed_mps", 0.0, 100.0, "m/s"),
    c("turbine_power_kw", 0.0, 1e5, "kW"),
    c("thrust_coefficient", 0.0, 3.0, "-"),
    c("layout_m", -1e5, 1e5, "m"),
    c("turbulence_intensity", 0.001, 1.0, "-"),
    c("wind_shear", 0.0, 1.0, "-"),
    c("air_density_kg_m3", 0.5, 1.5, "kg/m3"),
    c("battery_request_dt_s", 1e-3, 86_400.0, "s"),
    c("battery_request_kw", -POWER_MAX_KW, POWER_MAX_KW, "kW"),
];

/// The limits of a document kind, with shared groups expanded under their prefixes.
fn table(kind: Doc) -> Vec<Limit> {
    // The expanded keys must outlive the call; they are built once per kind.
    fn leak(prefix: &str, group: &[Limit]) -> Vec<Limit> {
        group
            .iter()
            .map(|l| Limit {
                key: Box::leak(format!("{prefix}{}", l.key).into_boxed_str()),
                ..*l
            })
            .collect()
    }
    match kind {
        Doc::Scenario => {
            let mut v = SCENARIO_OWN.to_vec();
            v.extend(leak("battery.", BATTERY));
            v.extend(leak("wind.wake.", WAKE));
            v.extend(leak("supervisor[].fo.", FO_COMMON));
            v.extend(leak("supervisor[].fo_switching.", FO_COMMON));
            v.extend(leak("supervisor[].dispatch.", WEIGHTS));
            v.extend(leak("supervisor[].dispatch.", PLANNER_MODELS));
            v.extend(leak("supervisor[].fo_switching.milp.", WEIGHTS));
            v.extend(leak("supervisor[].fo_switching.milp.", PLANNER_MODELS));
            v
        }
        Doc::Sweep => SWEEP.to_vec(),
        Doc::PvWatts => PVWATTS.to_vec(),
        Doc::WindSystem => {
            let mut v = WIND_SYSTEM_OWN.to_vec();
            v.extend(leak("wake.", WAKE));
            v
        }
        Doc::Battery => BATTERY.to_vec(),
        Doc::Observation => OBSERVATION.to_vec(),
        Doc::State => STATE.to_vec(),
    }
}

/// The kinds of document whose fields are declared here.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Doc {
    /// A scenario file.
    Scenario,
    /// A sweep file.
    Sweep,
    /// `hwb plant solar`'s system file.
    PvWatts,
    /// `hwb plant wind`'s system file.
    WindSystem,
    /// `hwb plant battery`'s system file (the scenario's `[battery]` keys).
    Battery,
    /// `hwb decide`'s observation.
    Observation,
    /// `hwb decide`'s state, keyed by supervisor kind.
    State,
}

impl Doc {
    /// Every kind, in the order the documentation lists them.
    pub const ALL: [Doc; 7] = [
        Doc::Scenario,
        Doc::Sweep,
        Doc::WindSystem,
        Doc::PvWatts,
        Doc::Battery,
        Doc::Observation,
        Doc::State,
    ];

    /// A heading for the documentation.
    pub fn title(self) -> &'static str {
        match self {
            Doc::Scenario => "scenario files",
            Doc::Sweep => "sweep files",
            Doc::PvWatts => "`hwb plant solar` system files",
            Doc::WindSystem => "`hwb plant wind` system files",
            Doc::Battery => "`hwb plant battery` system files",
            Doc::Observation => "`hwb decide --observation`",
            Doc::State => "`hwb decide --state` (by supervisor kind)",
        }
    }

    /// The declared limits of this kind.
    pub fn limits(self) -> &'static [Limit] {
        use std::sync::OnceLock;
        static TABLES: [OnceLock<Vec<Limit>>; 7] = [const { OnceLock::new() }; 7];
        let i = Doc::ALL.iter().position(|d| *d == self).unwrap_or(0);
        TABLES[i].get_or_init(|| table(self))
    }

    /// The limit of normalized key `key`, if declared.
    pub fn find(self, key: &str) -> Option<&'static Limit> {
        self.limits().iter().find(|l| l.key == key)
    }
}

/// The limit of a data-file quantity (an entry of [`COLUMNS`]).
pub fn column(quantity: &str) -> &'static Limit {
    COLUMNS
        .iter()
        .find(|l| l.key == quantity)
        .unwrap_or(&UNBOUNDED)
}

/// The limit of a command-line option (an entry of [`CLI`]).
pub fn cli(option: &str) -> &'static Limit {
    CLI.iter().find(|l| l.key == option).unwrap_or(&UNBOUNDED)
}

/// What an undeclared quantity falls back to: finite values only.
static UNBOUNDED: Limit = c("value", f64::MIN, f64::MAX, "-");

/// A key as written (`supervisor[2].fo.eta`) and normalized (`supervisor[].fo.eta`).
#[derive(Debug, Clone, Default)]
struct KeyPath {
    real: String,
    norm: String,
    /// The normalized key with the last index kept (`demand.rega.base_profile_kw[][0]`).
    last_index: String,
}

impl KeyPath {
    fn key(&self, k: &str) -> KeyPath {
        let join = |p: &str| {
            if p.is_empty() {
                k.to_string()
            } else {
                format!("{p}.{k}")
            }
        };
        KeyPath {
            real: join(&self.real),
            norm: join(&self.norm),
            last_index: join(&self.norm),
        }
    }

    fn index(&self, i: usize) -> KeyPath {
        KeyPath {
            real: format!("{}[{i}]", self.real),
            norm: format!("{}[]", self.norm),
            last_index: format!("{}[{i}]", self.norm),
        }
    }
}

/// Checks a number at `path` against the declared table of `doc`. A key without a declared
/// range is left to the format's own parser (which refuses unknown keys); that every known
/// numeric key is declared is a test of this module.
fn check_number(doc: Doc, path: &KeyPath, v: f64) -> Result<()> {
    let limit = doc.find(&path.norm).or_else(|| doc.find(&path.last_index));
    match limit {
        Some(l) => l.check(&path.real, v).map(|_| ()),
        None if !v.is_finite() => Err(Error::new(
            ErrorKind::NonFinite,
            format!("must be finite, got {v}"),
        )
        .with_field(&path.real)),
        None => Ok(()),
    }
}

/// Checks a string value: bounded length, no control characters (a NUL in a path or name
/// otherwise surfaces as a raw I/O error far from its key).
pub fn check_string(field: &str, s: &str) -> Result<()> {
    if s.len() > STRING_MAX_BYTES {
        return Err(Error::invalid(
            field,
            format!(
                "is {} bytes long; at most {STRING_MAX_BYTES} are allowed",
                s.len()
            ),
        ));
    }
    if let Some(ch) = s.chars().find(|c| c.is_control() && *c != '\t') {
        return Err(Error::invalid(
            field,
            format!("contains the control character {:?}", ch),
        ));
    }
    Ok(())
}

fn walk_toml(doc: Doc, v: &toml::Value, path: &KeyPath) -> Result<()> {
    match v {
        toml::Value::Integer(i) => check_number(doc, path, *i as f64),
        toml::Value::Float(f) => check_number(doc, path, *f),
        toml::Value::String(s) => check_string(&path.real, s),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| walk_toml(doc, x, &path.index(i))),
        toml::Value::Table(t) => t.iter().try_for_each(|(k, x)| {
            check_string(&path.key("<key>").real, k)?;
            walk_toml(doc, x, &path.key(k))
        }),
        toml::Value::Boolean(_) | toml::Value::Datetime(_) => Ok(()),
    }
}

fn walk_json(doc: Doc, v: &serde_json::Value, path: &KeyPath) -> Result<()> {
    match v {
        serde_json::Value::Number(n) => check_number(doc, path, n.as_f64().unwrap_or(f64::NAN)),
        serde_json::Value::String(s) => check_string(&path.real, s),
        serde_json::Value::Array(a) => a
            .iter()
            .enumerate()
            .try_for_each(|(i, x)| walk_json(doc, x, &path.index(i))),
        serde_json::Value::Object(m) => m.iter().try_for_each(|(k, x)| {
            check_string(&path.key("<key>").real, k)?;
            walk_json(doc, x, &path.key(k))
        }),
        serde_json::Value::Bool(_) | serde_json::Value::Null => Ok(()),
    }
}

/// The root of a walk: keys are looked up under `norm_prefix` and reported under
/// `real_prefix` (empty: relative to the table being checked).
fn root(norm_prefix: &str, real_prefix: &str) -> KeyPath {
    KeyPath {
        real: real_prefix.to_string(),
        norm: norm_prefix.to_string(),
        last_index: norm_prefix.to_string(),
    }
}

/// Checks every number and string of a parsed TOML document of kind `doc` against the
/// declared ranges.
pub fn check_toml(doc: Doc, table: &toml::Table) -> Result<()> {
    check_toml_at(doc, table, "", "")
}

/// [`check_toml`] for a table found at `norm_prefix` (`supervisor[].fo`) of a document of
/// kind `doc`, its errors naming keys after `real_prefix`.
pub fn check_toml_at(
    doc: Doc,
    table: &toml::Table,
    norm_prefix: &str,
    real_prefix: &str,
) -> Result<()> {
    let r = root(norm_prefix, real_prefix);
    table.iter().try_for_each(|(k, x)| {
        check_string("<key>", k)?;
        walk_toml(doc, x, &r.key(k))
    })
}

/// Checks a value built in code (a parameter struct) against the ranges of the table it
/// would be read from, `norm_prefix` of `doc`; errors name keys relative to that table. The
/// value goes through TOML, which keeps NaN and infinities (JSON would turn them into null).
pub fn check_serialized<T: serde::Serialize>(doc: Doc, value: &T, norm_prefix: &str) -> Result<()> {
    let v = toml::Value::try_from(value)
        .map_err(|e| Error::internal(format!("cannot check {norm_prefix}: {e}")))?;
    match v {
        toml::Value::Table(t) => check_toml_at(doc, &t, norm_prefix, ""),
        other => walk_toml(doc, &other, &root(norm_prefix, "")),
    }
}

/// Checks a JSON document of kind `doc` (observation, state) against the declared ranges,
/// looked up under `norm_prefix`.
pub fn check_json(doc: Doc, value: &serde_json::Value, norm_prefix: &str) -> Result<()> {
    walk_json(doc, value, &root(norm_prefix, ""))
}

/// Every numeric leaf of `value` (a serialized, fully defaulted document) whose key has no
/// declared range: empty when the table covers the format (a test of every shipped file).
pub fn undeclared(doc: Doc, value: &serde_json::Value) -> Vec<String> {
    fn go(doc: Doc, v: &serde_json::Value, path: &KeyPath, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Number(_)
                if doc.find(&path.norm).is_none() && doc.find(&path.last_index).is_none() =>
            {
                out.push(path.norm.clone());
            }
            serde_json::Value::Array(a) => {
                for (i, x) in a.iter().enumerate() {
                    go(doc, x, &path.index(i), out);
                }
            }
            serde_json::Value::Object(m) => {
                for (k, x) in m {
                    go(doc, x, &path.key(k), out);
                }
            }
            _ => {}
        }
    }
    let mut out = Vec::new();
    go(doc, value, &KeyPath::default(), &mut out);
    out.sort();
    out.dedup();
    out
}

/// The declared ranges as Markdown (what `hwb ranges` prints and the README shows).
pub fn markdown() -> String {
    let mut s = String::new();
    for doc in Doc::ALL {
        s.push_str(&format!(
            "\n**{}**\n\n| key | range |\n|---|---|\n",
            doc.title()
        ));
        for l in doc.limits() {
            s.push_str(&format!("| `{}` | {} |\n", l.key, l.describe()));
        }
    }
    s.push_str("\n**data-file columns** (by quantity)\n\n| quantity | range |\n|---|---|\n");
    for l in COLUMNS {
        s.push_str(&format!("| `{}` | {} |\n", l.key, l.describe()));
    }
    s.push_str("\n**command-line options**\n\n| option | range |\n|---|---|\n");
    for l in CLI {
        s.push_str(&format!("| `{}` | {} |\n", l.key, l.describe()));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_key_is_declared_once() {
        for doc in Doc::ALL {
            let mut keys: Vec<&str> = doc.limits().iter().map(|l| l.key).collect();
            let n = keys.len();
            keys.sort();
            keys.dedup();
            assert_eq!(keys.len(), n, "{doc:?} declares a key twice");
            for l in doc.limits() {
                assert!(
                    l.lo <= l.hi && l.lo.is_finite() && l.hi.is_finite(),
                    "{l:?}"
                );
            }
        }
    }

    #[test]
    fn values_are_checked_with_real_indices() {
        let t: toml::Table = toml::from_str(
            "[[supervisor]]\nname = \"a\"\n[[supervisor]]\nname = \"b\"\n[supervisor.fo]\neta = -1\n",
        )
        .unwrap();
        let e = check_toml(Doc::Scenario, &t).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("supervisor[1].fo.eta"));
        assert_eq!(e.kind, ErrorKind::OutOfRange);
        let t: toml::Table = toml::from_str("[time]\ndt_s = nan\n").unwrap();
        let e = check_toml(Doc::Scenario, &t).unwrap_err();
        assert_eq!(
            (e.kind, e.field.as_deref()),
            (ErrorKind::NonFinite, Some("time.dt_s"))
        );
        let t: toml::Table =
            toml::from_str("[demand.rega]\nbase_profile_kw = [[0, 5], [10, -5]]\n").unwrap();
        let e = check_toml(Doc::Scenario, &t).unwrap_err();
        assert_eq!(
            e.field.as_deref(),
            Some("demand.rega.base_profile_kw[1][1]")
        );
        let t: toml::Table = toml::from_str("name = \"a\\u0000b\"\n").unwrap();
        assert!(check_toml(Doc::Scenario, &t).is_err());
        let t: toml::Table = toml::from_str("charge_rate_kw = 1e300\n").unwrap();
        let e = check_toml(Doc::Battery, &t).unwrap_err();
        assert_eq!(e.field.as_deref(), Some("charge_rate_kw"));
    }

    #[test]
    fn the_documentation_lists_every_kind() {
        let md = markdown();
        for doc in Doc::ALL {
            assert!(md.contains(doc.title()));
        }
        assert!(md.contains("| `time.dt_s` | [0.001, 3600] s |"), "{md}");
    }
}
