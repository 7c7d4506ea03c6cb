//! The plant's tables of a scenario (`[wind]` with its `[wind.wake]`, `[solar]`, `[battery]`)
//! and the model choices they name (the PVWatts module).

use super::Distribution;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// PVWatts module types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModuleType {
    /// Standard crystalline silicon (PVWatts 0).
    #[default]
    Standard,
    /// Premium (PVWatts 1).
    Premium,
    /// Thin film (PVWatts 2).
    ThinFilm,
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

pub(super) fn one() -> f64 {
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
    pub fn validate(&self, dt_s: Option<f64>) -> crate::error::Result<()> {
        use crate::error::Error;
        crate::limits::check_serialized(crate::limits::Doc::Battery.ranges(), self, "")?;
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
pub fn require_stable_self_discharge(
    field: &str,
    tau_s: f64,
    dt_s: f64,
) -> crate::error::Result<()> {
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
