//! The tables: one entry per numeric key of every document kind, and the data-file columns.

use super::{ENERGY_MAX_KWH, Limit, POWER_MAX_KW, SEED_MAX, TIME_MAX_S, c, o};

/// The model factors a planner turns a forecast into power with: set in the planners' tables,
/// in a sweep's `[model_factors]` and fitted into a calibration file's `factors`.
pub const MODEL_FACTORS: &[Limit] = &[
    c("wind_efficiency", 0.01, 1.0, "-"),
    c("solar_derate", 0.01, 1.0, "-"),
];

/// The battery, shared by a scenario's `[battery]` and `hwb plant battery`.
pub(super) const BATTERY: &[Limit] = &[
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
pub(super) const WAKE: &[Limit] = &[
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
pub(super) const SCENARIO_OWN: &[Limit] = &[
    o("time.duration_s", 0.0, TIME_MAX_S, "s"),
    c("time.dt_s", 1e-3, 3600.0, "s"),
    c("time.supervisory_period_s", 1e-3, 86_400.0, "s"),
    c("time.seed", 0.0, SEED_MAX, "-"),
    c("time.warmup_s", 0.0, TIME_MAX_S, "s"),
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
    c("inputs.wind.synthetic.seed_offset", 0.0, SEED_MAX, "-"),
    c("inputs.wind.constant.speed_mps", 0.0, 70.0, "m/s"),
    c("inputs.wind.constant.direction_deg", 0.0, 360.0, "deg"),
    c("inputs.solar.srrl.utc_offset_override_h", -14.0, 14.0, "h"),
    c("inputs.solar.psm3.utc_offset_override_h", -14.0, 14.0, "h"),
    c(
        "inputs.solar.nsrdb_year.utc_offset_override_h",
        -14.0,
        14.0,
        "h",
    ),
    c("inputs.solar.nsrdb_year.seed_offset", 0.0, SEED_MAX, "-"),
    c(
        "inputs.wind.nsrdb_year.utc_offset_override_h",
        -14.0,
        14.0,
        "h",
    ),
    o(
        "inputs.wind.nsrdb_year.measurement_height_m",
        0.0,
        300.0,
        "m",
    ),
    c("inputs.wind.nsrdb_year.shear_exponent", 0.0, 1.0, "-"),
    c("inputs.wind.nsrdb_year.turbulence_intensity", 0.0, 1.0, "-"),
    c("inputs.wind.nsrdb_year.meander_sd_deg", 0.0, 90.0, "deg"),
    o("inputs.wind.nsrdb_year.meander_s", 0.0, 86_400.0, "s"),
    c("inputs.wind.nsrdb_year.seed_offset", 0.0, SEED_MAX, "-"),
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
    o("demand.rega.profile_period_s", 0.0, TIME_MAX_S, "s"),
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
    o("plant.interconnect_limit_kw", 0.0, POWER_MAX_KW, "kW"),
    c("budget.max_work", 1.0, 1e15, "-"),
    c("budget.max_trace_bytes", 0.0, 1e15, "B"),
    o("supervisor[].period_s", 0.0, 86_400.0, "s"),
];

/// A `[[supervisor]]` entry's `forecast` table (the planners').
pub(super) const FORECAST: &[Limit] = &[
    c("noisy.spread_1h", 0.0, 3.0, "-"),
    o("noisy.correlation_time_s", 0.0, TIME_MAX_S, "s"),
    c("noisy.bias", -2.0, 2.0, "-"),
    c("noisy.resolution_s", 1.0, 86_400.0, "s"),
    c("noisy.seed_offset", 0.0, SEED_MAX, "-"),
];

/// Keys of a sweep file.
pub(super) const SWEEP: &[Limit] = &[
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

/// Keys of a benchmark file.
pub(super) const BENCHMARK: &[Limit] = &[
    c("seeds[]", 0.0, SEED_MAX, "-"),
    c("seeds.from", 0.0, SEED_MAX, "-"),
    c("seeds.to", 0.0, SEED_MAX, "-"),
    c("bootstrap_resamples", 2000.0, 1e7, "-"),
    c("confidence", 0.5, 0.999, "-"),
];

/// Keys of a calibration file (`hwb calibrate`'s output).
pub(super) const CALIBRATION: &[Limit] = &[
    c("evidence.wind_efficiency[]", 0.0, 1e12, "MWh"),
    c("evidence.solar_derate[]", 0.0, 1e12, "MWh"),
];

/// Keys of `hwb plant solar`'s system file (PVWatts' names).
pub(super) const PVWATTS: &[Limit] = &[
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
pub(super) const WIND_SYSTEM_OWN: &[Limit] = &[
    o("rotor_diameter_m", 0.0, 400.0, "m"),
    o("hub_height_m", 0.0, 500.0, "m"),
];

/// Fields of `hwb decide`'s observation.
pub(super) const OBSERVATION: &[Limit] = &[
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
    c("interconnect_limit_kw", 0.0, POWER_MAX_KW, "kW"),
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
/// An export limit at the point of interconnection in a data file (`[plant.dynamic_limit]`),
/// kW: 0 is an operator's order to export nothing.
pub const POI_LIMIT: Limit = c("interconnect_limit_kw", 0.0, POWER_MAX_KW, "kW");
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
    POI_LIMIT,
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

/// The variability process of one class of interval, shared by the three classes of
/// `[inputs.solar.nsrdb_year.variability]`.
pub(super) const VARIABILITY_CLASS: &[Limit] = &[
    c("amplitude", 0.0, 1.5, "-"),
    c("amplitude_per_jump", 0.0, 20.0, "-"),
    o("sunny_dwell_s", 0.0, 86_400.0, "s"),
    o("shaded_dwell_s", 0.0, 86_400.0, "s"),
    o("edge_s", 0.0, 3_600.0, "s"),
    c("texture_sd", 0.0, 1.0, "-"),
    o("texture_s", 0.0, 86_400.0, "s"),
    c("spread", 0.0, 3.0, "-"),
    c("texture_spread", 0.0, 3.0, "-"),
];
