//! Standalone evaluation of one plant component from files (`hwb plant ...`), so users can
//! check a model against their own tools. The validation tests go through these same functions.
//!
//! Formats (paths inside a system file are relative to it):
//! - **wind**: system TOML `turbine_table`, `rotor_diameter_m`, `hub_height_m`, `layout` (CSV
//!   with columns `x_m, y_m`), optional `[wake]` table (the scenario's `[wind.wake]` keys); cases
//!   CSV `wind_speed_mps, wind_direction_deg` and optional per-row `turbulence_intensity`,
//!   `wind_shear`, `air_density_kg_m3`. Output: per case the farm power, the no-wake farm power
//!   and each turbine's power and rotor-average speed.
//! - **solar**: system TOML with PVWatts' names (`system_capacity_kw`, `dc_ac_ratio`, `inv_eff`,
//!   `losses`, `array_type` 0-3, `tilt`, `azimuth`, `gcr`, `module_type` 0-2, `rotlim`, `albedo`,
//!   `lat`, `lon`, `elev`, optional `pressure_mbar`); weather CSV `time_utc` (ISO-8601 with offset),
//!   `ghi_w_m2, dni_w_m2, dhi_w_m2, tdry_c, wspd_mps`. Output: AC, DC, POA, AOI, ... per row.
//! - **battery**: system TOML with the scenario's `[battery]` keys; requests CSV `dt_s,
//!   power_setpoint_kw` (+ discharge) and `local_generation_kw`. Output: applied power, reject, SOC.

use super::battery::{Battery, BatteryParams, BatteryStep};
use super::pvwatts::{ModuleType, PvRecord, PvSystem, PvWatts};
use super::turbine::PowerTable;
use super::wake::{WakeFarm, WakeResult};
use crate::data::{CsvTable, parse_number};
use crate::error::{Error, ErrorKind, Result, require_in, require_positive};
use crate::scenario::{BatterySpec, WakeSpec};
use crate::solar::{Mount, Site};
use serde::Deserialize;
use std::path::{Path, PathBuf};

fn load_toml<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = crate::files::read_to_string(path)?;
    toml::from_str(&text).map_err(|e| {
        let mut err =
            Error::new(ErrorKind::InvalidValue, e.message().trim().to_string()).in_file(path);
        if let Some(span) = e.span() {
            err = err.at_line(text[..span.start.min(text.len())].matches('\n').count() + 1);
        }
        err
    })
}

fn resolve(base: &Path, rel: &Path) -> PathBuf {
    if rel.is_absolute() {
        rel.to_path_buf()
    } else {
        base.parent()
            .map_or_else(|| rel.to_path_buf(), |d| d.join(rel))
    }
}

/// A wind farm for standalone evaluation.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindSystem {
    /// Turbine power/thrust table CSV.
    pub turbine_table: PathBuf,
    /// Rotor diameter, m.
    pub rotor_diameter_m: f64,
    /// Hub height, m.
    pub hub_height_m: f64,
    /// Layout CSV (`x_m, y_m`).
    pub layout: PathBuf,
    /// Wake model and ambient flow.
    #[serde(default)]
    pub wake: WakeSpec,
}

/// One evaluated wind case.
#[derive(Debug, Clone, PartialEq)]
pub struct WindCase {
    /// Direction, deg.
    pub wind_direction_deg: f64,
    /// Free-stream hub speed, m/s.
    pub wind_speed_mps: f64,
    /// Farm power, kW.
    pub farm_power_kw: f64,
    /// Farm power without wakes, kW.
    pub farm_power_nowake_kw: f64,
    /// Per-turbine power, kW.
    pub turbine_power_kw: Vec<f64>,
    /// Per-turbine rotor-average speed, m/s.
    pub turbine_speed_mps: Vec<f64>,
}

/// Evaluates the wind farm of `system` over the `cases` table.
pub fn wind(system: &Path, cases: &Path) -> Result<Vec<WindCase>> {
    let sys: WindSystem = load_toml(system)?;
    require_positive("rotor_diameter_m", sys.rotor_diameter_m).map_err(|e| e.in_file(system))?;
    require_positive("hub_height_m", sys.hub_height_m).map_err(|e| e.in_file(system))?;
    let table = PowerTable::read(&resolve(system, &sys.turbine_table))?;
    let lay = CsvTable::read(&resolve(system, &sys.layout), 0)?;
    let x = lay.numbers(lay.column("x_m")?)?;
    let y = lay.numbers(lay.column("y_m")?)?;
    let t = CsvTable::read(cases, 0)?;
    let ws = t.numbers(t.column("wind_speed_mps")?)?;
    let wd = t.numbers(t.column("wind_direction_deg")?)?;
    let opt = |name: &str| -> Result<Option<Vec<f64>>> {
        match t.column(name) {
            Ok(c) => t.numbers(c).map(Some),
            Err(_) => Ok(None),
        }
    };
    let (ti, shear, rho) = (
        opt("turbulence_intensity")?,
        opt("wind_shear")?,
        opt("air_density_kg_m3")?,
    );
    let lines = t.lines();
    let mut farm = WakeFarm::new(
        x,
        y,
        sys.rotor_diameter_m,
        sys.hub_height_m,
        table,
        sys.wake.params(),
    );
    let base = farm.params;
    let mut res = WakeResult::default();
    let mut out = Vec::with_capacity(ws.len());
    for i in 0..ws.len() {
        let at = |e: Error| e.in_file(cases).at_line(lines[i]);
        require_in("wind_speed_mps", ws[i], 0.0, 70.0).map_err(at)?;
        require_in("wind_direction_deg", wd[i], 0.0, 360.0).map_err(at)?;
        farm.params = base;
        if let Some(v) = &ti {
            farm.params.turbulence_intensity =
                require_in("turbulence_intensity", v[i], 0.001, 1.0).map_err(at)?;
        }
        if let Some(v) = &shear {
            farm.params.shear_exponent = require_in("wind_shear", v[i], 0.0, 1.0).map_err(at)?;
        }
        if let Some(v) = &rho {
            farm.params.air_density_kg_m3 =
                require_in("air_density_kg_m3", v[i], 0.5, 1.5).map_err(at)?;
        }
        farm.evaluate(ws[i], wd[i], &mut res);
        out.push(WindCase {
            wind_direction_deg: wd[i],
            wind_speed_mps: ws[i],
            farm_power_kw: res.power_kw.iter().sum(),
            farm_power_nowake_kw: farm.n() as f64 * farm.no_wake_power_kw(ws[i]),
            turbine_power_kw: res.power_kw.clone(),
            turbine_speed_mps: res.rotor_speed_mps.clone(),
        });
    }
    Ok(out)
}

/// CSV text of wind results.
pub fn wind_csv(cases: &[WindCase]) -> String {
    let n = cases.first().map_or(0, |c| c.turbine_power_kw.len());
    let mut s =
        String::from("wind_direction_deg,wind_speed_mps,farm_power_kw,farm_power_nowake_kw");
    for i in 0..n {
        s.push_str(&format!(",turbine_{i:03}_kw"));
    }
    for i in 0..n {
        s.push_str(&format!(",turbine_{i:03}_speed_mps"));
    }
    s.push('\n');
    for c in cases {
        s.push_str(&format!(
            "{},{},{},{}",
            c.wind_direction_deg, c.wind_speed_mps, c.farm_power_kw, c.farm_power_nowake_kw
        ));
        for v in c.turbine_power_kw.iter().chain(&c.turbine_speed_mps) {
            s.push_str(&format!(",{v}"));
        }
        s.push('\n');
    }
    s
}

/// A PVWatts-style system description (PVWatts' own input names).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SolarSystem {
    /// DC capacity, kW.
    pub system_capacity_kw: f64,
    /// DC/AC ratio.
    #[serde(default = "one")]
    pub dc_ac_ratio: f64,
    /// Inverter efficiency, %.
    #[serde(default = "inv")]
    pub inv_eff: f64,
    /// DC losses, %.
    #[serde(default = "losses")]
    pub losses: f64,
    /// 0 fixed open rack, 1 fixed roof mount, 2 one-axis, 3 one-axis backtracking.
    pub array_type: u8,
    /// Tilt or axis tilt, deg.
    #[serde(default)]
    pub tilt: f64,
    /// Azimuth or axis azimuth, deg.
    #[serde(default = "south")]
    pub azimuth: f64,
    /// Ground coverage ratio.
    #[serde(default = "gcr")]
    pub gcr: f64,
    /// 0 standard, 1 premium, 2 thin film.
    #[serde(default)]
    pub module_type: u8,
    /// Tracker rotation limit, deg.
    #[serde(default = "rotlim")]
    pub rotlim: f64,
    /// Albedo.
    #[serde(default = "albedo")]
    pub albedo: f64,
    /// Latitude, deg.
    pub lat: f64,
    /// Longitude, deg.
    pub lon: f64,
    /// Elevation, m.
    #[serde(default)]
    pub elev: f64,
    /// Refraction pressure, mbar.
    #[serde(default = "pressure")]
    pub pressure_mbar: f64,
}

fn one() -> f64 {
    1.0
}
fn inv() -> f64 {
    96.0
}
fn losses() -> f64 {
    14.0757
}
fn south() -> f64 {
    180.0
}
fn gcr() -> f64 {
    0.4
}
fn rotlim() -> f64 {
    45.0
}
fn albedo() -> f64 {
    0.2
}
fn pressure() -> f64 {
    1013.25
}

impl SolarSystem {
    /// The chain's system, validated (errors name the field).
    pub fn to_pv(&self) -> Result<PvSystem> {
        require_positive("system_capacity_kw", self.system_capacity_kw)?;
        require_positive("dc_ac_ratio", self.dc_ac_ratio)?;
        require_in("inv_eff", self.inv_eff, 1.0, 100.0)?;
        require_in("losses", self.losses, -5.0, 99.0)?;
        require_in("gcr", self.gcr, 0.01, 0.99)?;
        require_in("lat", self.lat, -90.0, 90.0)?;
        require_in("lon", self.lon, -180.0, 180.0)?;
        let module_type = match self.module_type {
            0 => ModuleType::Standard,
            1 => ModuleType::Premium,
            2 => ModuleType::ThinFilm,
            m => {
                return Err(Error::invalid(
                    "module_type",
                    format!("must be 0, 1 or 2, got {m}"),
                ));
            }
        };
        let mount = match self.array_type {
            0 | 1 => Mount::Fixed {
                tilt_deg: self.tilt,
                azimuth_deg: self.azimuth,
            },
            2 | 3 => Mount::SingleAxis {
                axis_tilt_deg: self.tilt,
                axis_azimuth_deg: self.azimuth,
                max_rotation_deg: self.rotlim,
                backtrack: self.array_type == 3,
                gcr: self.gcr,
            },
            a => {
                return Err(Error::invalid(
                    "array_type",
                    format!("must be 0-3 (2-axis is not modelled), got {a}"),
                ));
            }
        };
        Ok(PvSystem {
            site: Site {
                latitude_deg: self.lat,
                longitude_deg: self.lon,
                elevation_m: self.elev,
            },
            capacity_dc_kw: self.system_capacity_kw,
            dc_ac_ratio: self.dc_ac_ratio,
            inverter_efficiency_pct: self.inv_eff,
            losses_pct: self.losses,
            mount,
            roof_mount: self.array_type == 1,
            gcr: self.gcr,
            module_type,
            albedo: self.albedo,
            pressure_mbar: self.pressure_mbar,
        })
    }
}

/// Evaluates the PV chain of `system` over the `weather` rows: (Unix time, record).
pub fn solar(system: &Path, weather: &Path) -> Result<Vec<(f64, PvRecord)>> {
    let sys: SolarSystem = load_toml(system)?;
    let pv = PvWatts::new(sys.to_pv().map_err(|e| e.in_file(system))?);
    let t = CsvTable::read(weather, 0)?;
    let times =
        crate::data::parse_times(&t, t.column("time_utc")?, crate::data::TimeFormat::ISO_UTC)?;
    let cols: Vec<usize> = ["ghi_w_m2", "dni_w_m2", "dhi_w_m2", "tdry_c", "wspd_mps"]
        .iter()
        .map(|c| t.column(c))
        .collect::<Result<_>>()?;
    let mut out = Vec::with_capacity(t.rows.len());
    for (k, (line, cells)) in t.rows.iter().enumerate() {
        let v: Vec<f64> = cols
            .iter()
            .map(|&c| parse_number(&cells[c], weather, *line, &t.header[c]))
            .collect::<Result<_>>()?;
        for (j, name) in [(0, "ghi_w_m2"), (1, "dni_w_m2"), (2, "dhi_w_m2")] {
            require_in(name, v[j], -30.0, 1500.0).map_err(|e| e.in_file(weather).at_line(*line))?;
        }
        out.push((
            times[k],
            pv.evaluate(times[k], v[0], v[1], v[2], v[3], v[4]),
        ));
    }
    Ok(out)
}

/// CSV text of solar results.
pub fn solar_csv(rows: &[(f64, PvRecord)]) -> String {
    let mut s = String::from(
        "time_utc,ac_kw,dc_kw,poa_w_m2,tpoa_w_m2,tcell_c,aoi_deg,sun_up,apparent_zenith_deg,azimuth_deg,rotation_deg,surface_tilt_deg,ss_beam_factor,ss_sky_diffuse_factor,ss_gnd_diffuse_factor\n",
    );
    for (t, r) in rows {
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            crate::time::format_utc(*t),
            r.ac_kw,
            r.dc_kw,
            r.poa_w_m2,
            r.tpoa_w_m2,
            r.tcell_c,
            r.orientation.aoi_deg,
            u8::from(r.sun_up),
            r.sun.apparent_zenith_deg,
            r.sun.azimuth_deg,
            r.orientation.rotation_deg,
            r.orientation.surface_tilt_deg,
            r.ss_beam,
            r.ss_sky,
            r.ss_gnd
        ));
    }
    s
}

/// Applies the `requests` sequence to the battery of `system` (sign: + discharge).
pub fn battery(system: &Path, requests: &Path) -> Result<Vec<BatteryStep>> {
    let spec: BatterySpec = load_toml(system)?;
    // The same checks as a scenario's [battery] table.
    let check = || -> Result<()> {
        require_positive("charge_rate_kw", spec.charge_rate_kw)?;
        require_positive("discharge_rate_kw", spec.discharge_rate_kw)?;
        require_positive("energy_kwh", spec.energy_kwh)?;
        require_in("soc_min", spec.soc_min, 0.0, 1.0)?;
        require_in("soc_max", spec.soc_max, spec.soc_min, 1.0)?;
        require_in("soc_initial", spec.soc_initial, spec.soc_min, spec.soc_max)?;
        require_in("roundtrip_efficiency", spec.roundtrip_efficiency, 1e-6, 1.0)?;
        Ok(())
    };
    check().map_err(|e| e.in_file(system))?;
    let mut b = Battery::new(BatteryParams::from(&spec));
    let t = CsvTable::read(requests, 0)?;
    let dt = t.numbers(t.column("dt_s")?)?;
    let p = t.numbers(t.column("power_setpoint_kw")?)?;
    let g = t.numbers(t.column("local_generation_kw")?)?;
    let lines = t.lines();
    let mut out = Vec::with_capacity(dt.len());
    for i in 0..dt.len() {
        require_positive("dt_s", dt[i]).map_err(|e| e.in_file(requests).at_line(lines[i]))?;
        out.push(b.step(p[i], g[i].max(0.0), dt[i]));
    }
    Ok(out)
}

/// CSV text of battery results.
pub fn battery_csv(steps: &[BatteryStep]) -> String {
    let mut s = String::from("step,power_kw,reject_kw,soc\n");
    for (i, r) in steps.iter().enumerate() {
        s.push_str(&format!("{i},{},{},{}\n", r.power_kw, r.reject_kw, r.soc));
    }
    s
}
