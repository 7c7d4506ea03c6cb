//! The plant ("truth"): wind farm, solar farm and battery behind small interfaces, stepped at
//! the plant step. Supervisors never see this module's state, only measurements.

pub mod battery;
pub mod exogenous;
pub mod pvwatts;
pub mod solar;
// Reads user files: casts of parsed numbers are checked (as in the modules of `lib.rs`'s
// `reading_user_input!`).
#[deny(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_possible_wrap
)]
pub mod standalone;
pub mod turbine;
pub mod wake;
pub mod wind;

use crate::config::{ArrayType, Scenario};
use crate::error::Result;
use crate::window::Inputs;
use battery::{Battery, BatteryParams};
pub use exogenous::{PlantSeries, SeriesStream};
use serde::{Deserialize, Serialize};
use solar::SolarFarm;
use turbine::PowerTable;
use wind::WindFarm;

/// Per-component set points sent to the plant, kW (battery + = discharge).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ComponentSetPoints {
    /// Wind farm set point, kW.
    pub wind_kw: f64,
    /// Solar farm set point, kW.
    pub solar_kw: f64,
    /// Battery set point, kW (+ discharge, - charge).
    pub battery_kw: f64,
}

/// What one plant step produced.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlantStep {
    /// Wind available power, kW.
    pub wind_available_kw: f64,
    /// Wind power, kW.
    pub wind_kw: f64,
    /// Solar available AC power, kW.
    pub solar_available_kw: f64,
    /// Solar power, kW.
    pub solar_kw: f64,
    /// Battery power, kW (+ discharge).
    pub battery_kw: f64,
    /// Battery request not applied, kW.
    pub battery_reject_kw: f64,
    /// State of charge after the step (0 without a battery).
    pub soc: f64,
    /// Plant output = wind + solar + battery, kW.
    pub plant_kw: f64,
    /// Export above the interconnect limit, kW (after any clipping; 0 without a limit).
    pub poi_excess_kw: f64,
    /// The export limit in force during the step, kW (the lower of the static and the dynamic
    /// limit; `None` without either).
    pub poi_limit_kw: Option<f64>,
}

/// Nameplate facts of the wind farm that an operator (and a supervisor) knows.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WindInfo {
    /// Number of turbines.
    pub n_turbines: usize,
    /// Farm rating, kW.
    pub rating_kw: f64,
    /// Turbine rating, kW.
    pub turbine_rated_kw: f64,
    /// Published power curve: speeds, m/s.
    pub curve_speed_mps: Vec<f64>,
    /// Published power curve: power, kW.
    pub curve_power_kw: Vec<f64>,
    /// Rotor diameter, m.
    pub rotor_diameter_m: f64,
    /// Hub height, m.
    pub hub_height_m: f64,
}

/// Nameplate facts of the solar farm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolarInfo {
    /// AC capacity, kW.
    pub capacity_ac_kw: f64,
    /// DC capacity, kW.
    pub capacity_dc_kw: f64,
    /// Latitude, deg.
    pub latitude_deg: f64,
    /// Longitude, deg.
    pub longitude_deg: f64,
    /// Elevation, m.
    pub elevation_m: f64,
    /// Mounting.
    pub array_type: ArrayType,
    /// Tilt or axis tilt, deg.
    pub tilt_deg: f64,
    /// Azimuth or axis azimuth, deg.
    pub azimuth_deg: f64,
    /// Ground coverage ratio.
    pub gcr: f64,
    /// Power temperature coefficient, 1/deg C.
    pub temp_coefficient_per_c: f64,
}

/// Nameplate facts of the battery.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BatteryInfo {
    /// Maximum charging power, kW.
    pub charge_rate_kw: f64,
    /// Maximum discharging power, kW.
    pub discharge_rate_kw: f64,
    /// Deliverable energy, kWh.
    pub energy_kwh: f64,
    /// Minimum SOC.
    pub soc_min: f64,
    /// Maximum SOC.
    pub soc_max: f64,
    /// Round-trip efficiency.
    pub roundtrip_efficiency: f64,
    /// Ramp limit toward discharging, kW/s (infinite = none).
    pub ramp_up_kw_per_s: f64,
    /// Ramp limit toward charging, kW/s.
    pub ramp_down_kw_per_s: f64,
    /// Whether the battery may charge from the grid (beyond the plant's own generation).
    #[serde(default)]
    pub allow_grid_charging: bool,
}

/// Ratings and limits of the whole plant.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PlantInfo {
    /// Wind farm, if any.
    pub wind: Option<WindInfo>,
    /// Solar farm, if any.
    pub solar: Option<SolarInfo>,
    /// Battery, if any.
    pub battery: Option<BatteryInfo>,
    /// Export limit at the point of interconnection, kW (`[plant] interconnect_limit_kw`).
    #[serde(default)]
    pub interconnect_limit_kw: Option<f64>,
    /// Whether a time-varying limit (`[plant.dynamic_limit]`) applies as well: the limit in
    /// force then comes with each observation ([`crate::supervisor::Observation`]) and, for
    /// planners, from the forecast's schedule.
    #[serde(default)]
    pub dynamic_limit: bool,
}

impl PlantInfo {
    /// The export limit in force given the dynamic one `dynamic_kw` (`+inf` = none): the lower
    /// of it and the static limit, `None` when neither limits.
    pub fn limit_with(&self, dynamic_kw: f64) -> Option<f64> {
        limit_in_force(self.interconnect_limit_kw, dynamic_kw)
    }
}

/// The export limit in force: the lower of a static limit (`None`: none) and a dynamic one
/// (`+inf`: none); `None` when neither limits.
pub fn limit_in_force(static_kw: Option<f64>, dynamic_kw: f64) -> Option<f64> {
    let l = static_kw.unwrap_or(f64::INFINITY).min(dynamic_kw);
    l.is_finite().then_some(l)
}

impl PlantInfo {
    /// Wind rating, kW (0 without wind).
    pub fn wind_rating_kw(&self) -> f64 {
        self.wind.as_ref().map_or(0.0, |w| w.rating_kw)
    }
    /// Solar AC rating, kW (0 without solar).
    pub fn solar_rating_kw(&self) -> f64 {
        self.solar.as_ref().map_or(0.0, |s| s.capacity_ac_kw)
    }
    /// Battery charge rate, kW (0 without a battery).
    pub fn charge_rate_kw(&self) -> f64 {
        self.battery.as_ref().map_or(0.0, |b| b.charge_rate_kw)
    }
    /// Battery discharge rate, kW (0 without a battery).
    pub fn discharge_rate_kw(&self) -> f64 {
        self.battery.as_ref().map_or(0.0, |b| b.discharge_rate_kw)
    }
    /// Whether the component set points lie within the plant's ratings (to 1e-6 kW).
    pub fn within_bounds(&self, sp: &ComponentSetPoints) -> bool {
        let tol = 1e-6;
        sp.wind_kw.is_finite()
            && sp.solar_kw.is_finite()
            && sp.battery_kw.is_finite()
            && sp.wind_kw >= -tol
            && sp.wind_kw <= self.wind_rating_kw() + tol
            && sp.solar_kw >= -tol
            && sp.solar_kw <= self.solar_rating_kw() + tol
            && sp.battery_kw >= -self.charge_rate_kw() - tol
            && sp.battery_kw <= self.discharge_rate_kw() + tol
    }
}

/// The plant.
#[derive(Debug, Clone)]
pub struct Plant {
    /// Wind farm, if any.
    pub wind: Option<WindFarm>,
    /// Solar farm, if any.
    pub solar: Option<SolarFarm>,
    /// Battery, if any.
    pub battery: Option<Battery>,
    info: PlantInfo,
    last: PlantStep,
    density_factor: f64,
    /// Whether the export is clipped at the interconnect limit (`[plant] enforce`).
    enforce_limit: bool,
}

/// The plant's data tables, read from their files once per run and shared by everything that
/// models the plant in it (each supervisor's plant, the wake factors of its weather-only
/// series, the oracle forecast).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlantTables {
    /// The turbines' power and thrust table (`None` without wind).
    pub power: Option<PowerTable>,
}

impl PlantTables {
    /// Reads the tables `sc` names.
    pub fn read(sc: &Scenario) -> Result<Self> {
        Ok(PlantTables {
            power: match &sc.spec.wind {
                Some(w) => Some(PowerTable::read(&sc.resolve(&w.turbine_table))?),
                None => None,
            },
        })
    }

    /// The power table of a scenario with wind (an error names the gap otherwise).
    pub fn power(&self) -> Result<&PowerTable> {
        self.power
            .as_ref()
            .ok_or_else(|| crate::error::Error::internal("the plant's tables lack the power table"))
    }
}

impl Plant {
    /// Builds the plant of `sc` for the given inputs and the weather-only series derived from
    /// them (windows starting at the run's first step), reading its tables.
    pub fn new(sc: &Scenario, inputs: &Inputs, series: &PlantSeries) -> Result<Self> {
        Self::with_tables(sc, inputs, series, &PlantTables::read(sc)?)
    }

    /// [`Plant::new`] with the run's tables already read.
    pub fn with_tables(
        sc: &Scenario,
        inputs: &Inputs,
        series: &PlantSeries,
        tables: &PlantTables,
    ) -> Result<Self> {
        let dt = sc.dt_s();
        let s = &sc.spec;
        let mut info = PlantInfo {
            interconnect_limit_kw: s.plant.interconnect_limit_kw,
            dynamic_limit: s.plant.dynamic_limit.is_some(),
            ..PlantInfo::default()
        };
        let mut density_factor = 1.0;
        let wind = match &s.wind {
            Some(w) => {
                let table = tables.power()?;
                density_factor = wake::density_speed_factor(w.wake.air_density_kg_m3);
                let wake = series
                    .wake
                    .as_ref()
                    .filter(|w| !w.index.is_empty())
                    .ok_or_else(|| {
                        crate::error::Error::internal("the plant's series lack the wake factors")
                    })?;
                let mut farm = WindFarm::new(w, table.clone(), dt, 0.0);
                farm.start(
                    inputs.wind_speed_mps.first().copied().unwrap_or(0.0),
                    wake.at(0),
                    density_factor,
                );
                info.wind = Some(WindInfo {
                    n_turbines: w.n_turbines,
                    rating_kw: farm.rating_kw(),
                    turbine_rated_kw: table.rated_kw(),
                    curve_speed_mps: table.wind_speed_mps.clone(),
                    curve_power_kw: table.power_kw.clone(),
                    rotor_diameter_m: w.rotor_diameter_m,
                    hub_height_m: w.hub_height_m,
                });
                Some(farm)
            }
            None => None,
        };
        let solar = match &s.solar {
            Some(p) => {
                let farm = SolarFarm::new(p);
                info.solar = Some(SolarInfo {
                    capacity_ac_kw: farm.capacity_ac_kw(),
                    capacity_dc_kw: p.capacity_dc_kw,
                    latitude_deg: p.latitude_deg,
                    longitude_deg: p.longitude_deg,
                    elevation_m: p.elevation_m,
                    array_type: p.array_type,
                    tilt_deg: p.tilt_deg,
                    azimuth_deg: p.azimuth_deg,
                    gcr: p.gcr,
                    temp_coefficient_per_c: p.temp_coefficient_per_c,
                });
                Some(farm)
            }
            None => None,
        };
        let battery = s.battery.as_ref().map(|b| {
            let p = BatteryParams::from(b);
            info.battery = Some(BatteryInfo {
                charge_rate_kw: p.charge_rate_kw,
                discharge_rate_kw: p.discharge_rate_kw,
                energy_kwh: p.energy_kwh,
                soc_min: p.soc_min,
                soc_max: p.soc_max,
                roundtrip_efficiency: p.roundtrip_efficiency,
                ramp_up_kw_per_s: p.ramp_up_kw_per_s,
                ramp_down_kw_per_s: p.ramp_down_kw_per_s,
                allow_grid_charging: p.allow_grid_charging,
            });
            Battery::new(p)
        });
        let mut plant = Plant {
            wind,
            solar,
            battery,
            info,
            last: PlantStep::default(),
            density_factor,
            enforce_limit: s.plant.enforce,
        };
        plant.last = plant.initial_measurement(series);
        Ok(plant)
    }

    /// What the plant reports before its first step: generators uncurtailed, battery idle.
    fn initial_measurement(&self, series: &PlantSeries) -> PlantStep {
        let wind_kw = self.wind.as_ref().map_or(0.0, |w| w.power_kw());
        let solar_kw = series
            .pv
            .as_ref()
            .and_then(|p| p.available_kw.first().copied())
            .unwrap_or(0.0);
        let soc = self.battery.as_ref().map_or(0.0, |b| b.soc());
        PlantStep {
            wind_available_kw: wind_kw,
            wind_kw,
            solar_available_kw: solar_kw,
            solar_kw,
            battery_kw: 0.0,
            battery_reject_kw: 0.0,
            soc,
            plant_kw: wind_kw + solar_kw,
            poi_excess_kw: 0.0,
            poi_limit_kw: None,
        }
    }

    /// Ratings and limits.
    pub fn info(&self) -> &PlantInfo {
        &self.info
    }

    /// The most recent step's outputs (what is measured at the next supervisory step).
    pub fn last(&self) -> &PlantStep {
        &self.last
    }

    /// Advances run step `k` (held by the window `inputs` and the series derived from it)
    /// under set points `sp`.
    pub fn step(
        &mut self,
        k: usize,
        inputs: &Inputs,
        series: &PlantSeries,
        sp: &ComponentSetPoints,
    ) -> PlantStep {
        let dt = inputs.dt_s;
        let i = inputs.at(k);
        let j = series.at(k);
        let (wind_available_kw, wind_kw) = match (self.wind.as_mut(), series.wake.as_ref()) {
            (Some(w), Some(wake)) => {
                let s = w.step(
                    inputs.wind_speed_mps[i],
                    wake.at(j),
                    self.density_factor,
                    sp.wind_kw,
                );
                (s.available_kw, s.power_kw)
            }
            _ => (0.0, 0.0),
        };
        let (solar_available_kw, solar_kw) = match (self.solar.as_mut(), series.pv.as_ref()) {
            (Some(s), Some(pv)) => {
                let r = s.step(pv.available_kw[j], sp.solar_kw);
                (r.available_kw, r.power_kw)
            }
            _ => (0.0, 0.0),
        };
        let (battery_kw, battery_reject_kw, soc) = match self.battery.as_mut() {
            Some(b) => {
                let r = b.step(sp.battery_kw, wind_kw + solar_kw, dt);
                (r.power_kw, r.reject_kw, r.soc)
            }
            None => (0.0, 0.0, 0.0),
        };
        let mut out = PlantStep {
            wind_available_kw,
            wind_kw,
            solar_available_kw,
            solar_kw,
            battery_kw,
            battery_reject_kw,
            soc,
            plant_kw: wind_kw + solar_kw + battery_kw,
            poi_excess_kw: 0.0,
            poi_limit_kw: self.info.limit_with(inputs.poi_limit(i)),
        };
        if let Some(limit) = out.poi_limit_kw {
            let mut excess = out.plant_kw - limit;
            if excess > 0.0 && self.enforce_limit {
                // The clip at the point of interconnection cuts solar, then wind (the farms'
                // own states are untouched: it acts after them); a battery discharging above
                // the limit on its own has already moved its charge, so what is left stays
                // reported as excess.
                let cut_solar = excess.min(out.solar_kw);
                out.solar_kw -= cut_solar;
                excess -= cut_solar;
                let cut_wind = excess.min(out.wind_kw);
                out.wind_kw -= cut_wind;
                excess -= cut_wind;
                out.plant_kw = out.wind_kw + out.solar_kw + out.battery_kw;
            }
            out.poi_excess_kw = excess.max(0.0);
        }
        self.last = out;
        out
    }
}
