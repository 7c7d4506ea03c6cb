//! The scenario file format: serde structs mirroring the TOML, with `deny_unknown_fields`.
//! (Part of `crate::config`, which depends on nothing above `error` and `limits`.)
//!
//! Variants are chosen by sub-table name (`[demand.rega]`, `[inputs.wind.hycon_csv]`,
//! `[supervisor.rule_based]`) rather than by a `kind = ...` key: the TOML parser then keeps the
//! position of every key, so an error names the exact line and field.

use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// A whole scenario file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioSpec {
    /// Scenario name; defaults to the file stem.
    pub name: Option<String>,
    /// One-line description shown by `hwb scenarios`.
    #[serde(default)]
    pub description: String,
    /// Timing of the run.
    pub time: TimeSpec,
    /// Wind farm; absent means no wind.
    pub wind: Option<WindSpec>,
    /// Solar farm; absent means no solar.
    pub solar: Option<SolarSpec>,
    /// Battery; absent means no battery.
    pub battery: Option<BatterySpec>,
    /// Weather inputs.
    #[serde(default)]
    pub inputs: InputsSpec,
    /// The plant's power demand (reference).
    pub demand: DemandSpec,
    /// Supervisors to run, each on the same plant, weather and demand.
    #[serde(default)]
    pub supervisor: Vec<SupervisorEntry>,
    /// Output options.
    #[serde(default)]
    pub output: OutputSpec,
    /// Sensor faults injected into the supervisors' measurements (`[[measurement_fault]]`),
    /// for robustness studies; the plant itself is not affected.
    #[serde(default)]
    pub measurement_fault: Vec<MeasurementFault>,
    /// Overrides of the resource budget's caps ([`crate::budget`]).
    #[serde(default)]
    pub budget: BudgetSpec,
}

/// The scenario's own caps of the resource budget (`[budget]`); absent keys keep the defaults
/// of [`crate::budget`].
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BudgetSpec {
    /// Largest work, component-steps (default [`crate::budget::MAX_WORK`]).
    pub max_work: Option<f64>,
    /// Largest trace output, bytes (default [`crate::budget::MAX_TRACE_BYTES`]).
    pub max_trace_bytes: Option<f64>,
}

/// A measured quantity a supervisor sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MeasuredField {
    /// Demand, kW.
    DemandKw,
    /// Wind farm output, kW.
    WindKw,
    /// Solar farm output, kW.
    SolarKw,
    /// Battery power, kW.
    BatteryKw,
    /// State of charge.
    Soc,
    /// Wind speed, m/s.
    WindSpeedMps,
    /// Wind direction, deg.
    WindDirDeg,
    /// GHI, W/m2.
    GhiWM2,
    /// DNI, W/m2.
    DniWM2,
    /// DHI, W/m2.
    DhiWM2,
    /// Air temperature, deg C.
    AirTempC,
}

/// What a faulty sensor reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, Serialize)]
pub enum FaultValue {
    /// Not a number.
    #[serde(rename = "nan")]
    Nan,
    /// +infinity.
    #[serde(rename = "inf")]
    Inf,
    /// -infinity.
    #[serde(rename = "-inf")]
    NegInf,
}

impl FaultValue {
    /// The value.
    pub fn value(self) -> f64 {
        match self {
            FaultValue::Nan => f64::NAN,
            FaultValue::Inf => f64::INFINITY,
            FaultValue::NegInf => f64::NEG_INFINITY,
        }
    }
}

/// One injected sensor fault: `field` reads `value` from `from_s` to `to_s` (s after start).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MeasurementFault {
    /// The measurement.
    pub field: MeasuredField,
    /// What it reads.
    pub value: FaultValue,
    /// Start, s after the run's start.
    pub from_s: f64,
    /// End (exclusive), s.
    pub to_s: f64,
}

/// Timing.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// Start of the run, ISO-8601 with offset (e.g. `2024-06-24T18:40:00Z`).
    pub start_utc: String,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// Plant step, s.
    pub dt_s: f64,
    /// Supervisory period, s: an integer multiple of `dt_s`; set points are held in between.
    pub supervisory_period_s: f64,
    /// Master seed of every random input of the run (wind, demand, forecast error).
    #[serde(default = "default_seed")]
    pub seed: u64,
}

fn default_seed() -> u64 {
    1
}

/// How the farm's set point is shared among turbines.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Distribution {
    /// In proportion to each turbine's available power (meets the farm set point when possible).
    #[default]
    Proportional,
    /// Equal shares (hycon's `WindFarmPowerDistributingController`).
    Equal,
}

/// Wind farm.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WindSpec {
    /// Number of turbines.
    pub n_turbines: usize,
    /// Turbine power table CSV: `wind_speed_mps, power_kw[, thrust_coefficient]`.
    pub turbine_table: PathBuf,
    /// Rotor diameter, m.
    pub rotor_diameter_m: f64,
    /// Hub height, m.
    pub hub_height_m: f64,
    /// First-order time constant of power increases, s (Hercules' filter model; 12 s).
    #[serde(default = "default_filter_tau")]
    pub filter_tau_s: f64,
    /// Turbine x coordinates (east), m; one per turbine, or empty for a single row.
    #[serde(default)]
    pub layout_x_m: Vec<f64>,
    /// Turbine y coordinates (north), m.
    #[serde(default)]
    pub layout_y_m: Vec<f64>,
    /// Farm rating, kW; defaults to turbines x the table's maximum power.
    pub rating_kw: Option<f64>,
    /// How the farm set point is shared among turbines.
    #[serde(default)]
    pub distribution: Distribution,
    /// Wake model, ambient flow and evaluation cadence.
    #[serde(default)]
    pub wake: WakeSpec,
}

fn default_filter_tau() -> f64 {
    12.0
}

/// Which wake model the plant uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WakeModelKind {
    /// Gaussian velocity deficit (FLORIS's default at zero yaw).
    #[default]
    Gauss,
    /// No wakes: every turbine sees the free stream.
    None,
}

/// When the wake field is re-evaluated (the per-turbine filter always runs every step).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WakeUpdate {
    /// At every plant step, with the instantaneous wind.
    EveryStep,
    /// Every `window_s`, with the window's mean speed and circular-mean direction (Hercules).
    Window,
    /// Whenever the instantaneous speed or direction has moved by more than the thresholds.
    #[default]
    Threshold,
}

/// Wake model and ambient flow of the wind farm (`[wind.wake]`).
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct WakeSpec {
    /// Model.
    #[serde(default)]
    pub model: WakeModelKind,
    /// Evaluation cadence.
    #[serde(default)]
    pub update: WakeUpdate,
    /// Window of `update = "window"`, s.
    #[serde(default = "default_window")]
    pub window_s: f64,
    /// Speed change that triggers `update = "threshold"`, m/s.
    #[serde(default = "default_speed_threshold")]
    pub speed_threshold_mps: f64,
    /// Direction change that triggers `update = "threshold"`, deg.
    #[serde(default = "default_dir_threshold")]
    pub direction_threshold_deg: f64,
    /// Ambient turbulence intensity (fraction).
    #[serde(default = "default_ti")]
    pub turbulence_intensity: f64,
    /// Power-law shear exponent (reference height = hub height).
    #[serde(default = "default_shear")]
    pub shear_exponent: f64,
    /// Air density, kg/m3.
    #[serde(default = "default_rho")]
    pub air_density_kg_m3: f64,
    /// Gaussian model constants (FLORIS defaults): near-wake `alpha`.
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Near-wake `beta`.
    #[serde(default = "default_beta")]
    pub beta: f64,
    /// Expansion slope `ka`.
    #[serde(default = "default_ka")]
    pub ka: f64,
    /// Expansion offset `kb`.
    #[serde(default = "default_kb")]
    pub kb: f64,
}

fn default_window() -> f64 {
    300.0
}
fn default_speed_threshold() -> f64 {
    0.1
}
fn default_dir_threshold() -> f64 {
    1.0
}
fn default_ti() -> f64 {
    0.06
}
fn default_shear() -> f64 {
    0.12
}
fn default_rho() -> f64 {
    1.225
}
fn default_alpha() -> f64 {
    0.58
}
fn default_beta() -> f64 {
    0.077
}
fn default_ka() -> f64 {
    0.38
}
fn default_kb() -> f64 {
    0.004
}

impl Default for WakeSpec {
    fn default() -> Self {
        WakeSpec {
            model: WakeModelKind::Gauss,
            update: WakeUpdate::Threshold,
            window_s: default_window(),
            speed_threshold_mps: default_speed_threshold(),
            direction_threshold_deg: default_dir_threshold(),
            turbulence_intensity: default_ti(),
            shear_exponent: default_shear(),
            air_density_kg_m3: default_rho(),
            alpha: default_alpha(),
            beta: default_beta(),
            ka: default_ka(),
            kb: default_kb(),
        }
    }
}

/// PV array mounting (PVWatts `array_type` names).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ArrayType {
    /// Fixed, open rack (PVWatts 0).
    FixedOpenRack,
    /// Fixed, roof mount (PVWatts 1).
    FixedRoofMount,
    /// One-axis tracker without backtracking (PVWatts 2).
    #[default]
    SingleAxis,
    /// One-axis tracker with backtracking (PVWatts 3).
    SingleAxisBacktracking,
}

/// Which solar model the plant uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum SolarModelKind {
    /// The PVWatts v8 chain (`crate::plant::pvwatts`).
    #[default]
    Pvwatts,
    /// Horizontal irradiance times a temperature-corrected efficiency (no geometry).
    Simple,
}

/// Solar farm.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SolarSpec {
    /// DC capacity at STC, kW.
    pub capacity_dc_kw: f64,
    /// DC/AC ratio; AC capacity = DC / ratio.
    #[serde(default = "one")]
    pub dc_ac_ratio: f64,
    /// Site latitude, deg north.
    pub latitude_deg: f64,
    /// Site longitude, deg east.
    pub longitude_deg: f64,
    /// Site elevation, m.
    #[serde(default)]
    pub elevation_m: f64,
    /// Mounting.
    #[serde(default)]
    pub array_type: ArrayType,
    /// Tilt (fixed) or axis tilt (tracker), deg.
    #[serde(default)]
    pub tilt_deg: f64,
    /// Azimuth (fixed) or axis azimuth (tracker), deg clockwise from north.
    #[serde(default = "default_azimuth")]
    pub azimuth_deg: f64,
    /// Ground coverage ratio.
    #[serde(default = "default_gcr")]
    pub gcr: f64,
    /// System losses, % (PVWatts default 14.08).
    #[serde(default = "default_losses")]
    pub losses_pct: f64,
    /// Nominal inverter efficiency, %.
    #[serde(default = "default_inv_eff")]
    pub inverter_efficiency_pct: f64,
    /// Power temperature coefficient, 1/deg C, of the `simple` model and of the supervisors'
    /// own models (PVWatts' module model has its own; standard module -0.0037).
    #[serde(default = "default_gamma")]
    pub temp_coefficient_per_c: f64,
    /// Model fidelity.
    #[serde(default)]
    pub model: SolarModelKind,
    /// PVWatts module type.
    #[serde(default)]
    pub module_type: super::ModuleType,
    /// Tracker rotation limit, deg.
    #[serde(default = "default_rotlim")]
    pub rotation_limit_deg: f64,
    /// Ground albedo.
    #[serde(default = "default_albedo_pv")]
    pub albedo: f64,
    /// Pressure of the refraction correction, mbar (PVWatts uses 1013.25 when the weather has none).
    #[serde(default = "default_pressure")]
    pub pressure_mbar: f64,
}

fn default_rotlim() -> f64 {
    45.0
}
fn default_albedo_pv() -> f64 {
    0.2
}
fn default_pressure() -> f64 {
    1013.25
}

fn one() -> f64 {
    1.0
}
fn default_azimuth() -> f64 {
    180.0
}
fn default_gcr() -> f64 {
    0.4
}
fn default_losses() -> f64 {
    14.0757
}
fn default_inv_eff() -> f64 {
    96.0
}
fn default_gamma() -> f64 {
    -0.0037
}

/// Battery (Hercules `BatterySimple` semantics).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BatterySpec {
    /// Maximum charging power, kW.
    pub charge_rate_kw: f64,
    /// Maximum discharging power, kW.
    pub discharge_rate_kw: f64,
    /// Deliverable energy capacity, kWh.
    pub energy_kwh: f64,
    /// Initial state of charge, 0..1.
    pub soc_initial: f64,
    /// Minimum state of charge, 0..1.
    #[serde(default)]
    pub soc_min: f64,
    /// Maximum state of charge, 0..1.
    #[serde(default = "one")]
    pub soc_max: f64,
    /// Round-trip efficiency, 0..1; charge and discharge each get its square root.
    #[serde(default = "one")]
    pub roundtrip_efficiency: f64,
    /// Limit on increases of output power (toward discharging), kW/s; absent = none.
    pub ramp_up_kw_per_s: Option<f64>,
    /// Limit on decreases of output power (toward charging), kW/s; absent = none.
    pub ramp_down_kw_per_s: Option<f64>,
    /// Self-discharge time constant, s; absent = none.
    pub self_discharge_tau_s: Option<f64>,
    /// May the battery charge from the grid (more than local generation)?
    #[serde(default)]
    pub allow_grid_charging: bool,
}

impl BatterySpec {
    /// Checks the battery: the declared ranges ([`crate::limits`], for values built in code)
    /// and the rules between fields; `dt_s` is the step the battery will be advanced by, when
    /// known. Field names are relative to the `[battery]` table.
    pub fn validate(&self, dt_s: Option<f64>) -> crate::Result<()> {
        use crate::error::Error;
        crate::limits::check_serialized(crate::limits::Doc::Battery, self, "")?;
        if self.soc_min >= self.soc_max {
            return Err(Error::invalid(
                "soc_min",
                format!(
                    "soc_min = {} must be below soc_max = {}",
                    self.soc_min, self.soc_max
                ),
            ));
        }
        if self.soc_initial < self.soc_min || self.soc_initial > self.soc_max {
            return Err(Error::invalid(
                "soc_initial",
                format!(
                    "{} lies outside [soc_min, soc_max] = [{}, {}]",
                    self.soc_initial, self.soc_min, self.soc_max
                ),
            ));
        }
        if let (Some(tau), Some(dt)) = (self.self_discharge_tau_s, dt_s) {
            require_stable_self_discharge("self_discharge_tau_s", tau, dt)?;
        }
        Ok(())
    }
}

/// Self-discharge is integrated by explicit Euler (as Hercules' `BatterySimple`): the stored
/// energy is multiplied by `1 - dt/tau` each step, which is stable only for `tau >= dt` (below,
/// the factor turns negative and the state of charge oscillates and diverges).
pub fn require_stable_self_discharge(field: &str, tau_s: f64, dt_s: f64) -> crate::Result<()> {
    if tau_s < dt_s {
        return Err(crate::error::Error::invalid(
            field,
            format!(
                "self_discharge_tau_s = {} s is shorter than the step dt_s = {} s: explicit \
                 Euler needs tau >= dt (the energy would change sign every step)",
                crate::error::short(tau_s),
                crate::error::short(dt_s)
            ),
        ));
    }
    Ok(())
}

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
    },
    /// Constant wind.
    Constant {
        /// Speed, m/s.
        speed_mps: f64,
        /// Direction, deg.
        direction_deg: f64,
    },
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
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum DemandSpec {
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

/// One supervisor of the scenario: a name, an optional period and forecast, and its kind table
/// (`[supervisor.fo]`, …) kept as written. Which kinds exist, what their tables hold and how they
/// are built is the supervisor registry's business (`crate::supervisor::registry`): this layer
/// knows no kind, so adding one touches its own file and the registry only.
#[derive(Debug, Clone, PartialEq)]
pub struct SupervisorEntry {
    /// Name used in outputs (`--supervisor NAME`).
    pub name: String,
    /// Supervisory period override, s (a multiple of `dt_s`).
    pub period_s: Option<f64>,
    /// The forecast the supervisor is given (planners); default perfect.
    pub forecast: Option<super::ForecastSpec>,
    /// The entry's other keys: its kind table by name (exactly one in a valid scenario).
    pub kinds: std::collections::BTreeMap<String, toml::Value>,
}

impl SupervisorEntry {
    /// The name of the entry's kind table (`rule_based`, `fo`, …), when it has exactly one.
    pub fn kind_name(&self) -> &str {
        match self.kinds.len() {
            1 => self.kinds.keys().next().map_or("none", String::as_str),
            _ => "none",
        }
    }

    /// The kind table, when the entry has exactly one and it is a table.
    pub fn kind_table(&self) -> Option<&toml::Table> {
        match self.kinds.len() {
            1 => self.kinds.values().next().and_then(toml::Value::as_table),
            _ => None,
        }
    }

    /// The kind table read as `T`; errors name the key inside the table (`fo.qr`, `fo.milp.x`).
    pub fn params<T: serde::de::DeserializeOwned>(&self) -> crate::Result<T> {
        let table = self.kind_table().cloned().unwrap_or_default();
        toml::Value::Table(table)
            .try_into()
            .map_err(|e: toml::de::Error| super::value_error(&e, self.kind_name()))
    }
}

impl<'de> Deserialize<'de> for SupervisorEntry {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = SupervisorEntry;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a [[supervisor]] table")
            }
            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut m: A,
            ) -> Result<Self::Value, A::Error> {
                let (mut name, mut period_s, mut forecast) = (None, None, None);
                let mut kinds = std::collections::BTreeMap::new();
                while let Some(k) = m.next_key::<String>()? {
                    match k.as_str() {
                        "name" => name = Some(m.next_value::<String>()?),
                        "period_s" => period_s = Some(m.next_value::<f64>()?),
                        "forecast" => forecast = Some(m.next_value::<super::ForecastSpec>()?),
                        _ => {
                            let v = m.next_value::<toml::Value>()?;
                            kinds.insert(k, v);
                        }
                    }
                }
                Ok(SupervisorEntry {
                    name: name.ok_or_else(|| serde::de::Error::missing_field("name"))?,
                    period_s,
                    forecast,
                    kinds,
                })
            }
        }
        d.deserialize_map(V)
    }
}

impl Serialize for SupervisorEntry {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeMap;
        let mut m = s.serialize_map(None)?;
        m.serialize_entry("name", &self.name)?;
        if let Some(p) = self.period_s {
            m.serialize_entry("period_s", &p)?;
        }
        for (k, v) in &self.kinds {
            m.serialize_entry(k, v)?;
        }
        if let Some(f) = &self.forecast {
            m.serialize_entry("forecast", f)?;
        }
        m.end()
    }
}

/// Output options.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Write per-turbine available power and output columns into the trace (default true).
    #[serde(default = "yes")]
    pub per_turbine: bool,
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec { per_turbine: true }
    }
}

fn yes() -> bool {
    true
}
