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
use super::pvwatts::{ModuleType, PvRecord, PvStream, PvSystem, PvWatts, PvWeather};
use super::turbine::PowerTable;
use super::wake::{WakeFarm, WakeResult};
use crate::config::{BatterySpec, WakeModelKind, WakeSpec};
use crate::data::CsvTable;
use crate::error::{Error, ErrorKind, Result};
use crate::limits::Doc;
use crate::solar::{Mount, Site};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Reads a system file: its declared ranges checked on the parsed document first
/// ([`crate::limits`]), then the typed structure; errors name the file, line and key.
fn load_toml<T: serde::de::DeserializeOwned>(path: &Path, doc: Doc) -> Result<T> {
    let text = crate::files::read_document(path)?;
    let at_span = |e: toml::de::Error, kind: ErrorKind| {
        let mut err = Error::new(kind, e.message().trim().to_string()).in_file(path);
        if let Some(span) = e.span() {
            err = err.at_line(text[..span.start.min(text.len())].matches('\n').count() + 1);
        }
        err
    };
    let table: toml::Table =
        toml::from_str(&text).map_err(|e| at_span(e, ErrorKind::TomlSyntax))?;
    crate::limits::check_toml(doc.ranges(), &table)
        .map_err(|e| crate::config::locate(e, &text, path))?;
    toml::from_str(&text).map_err(|e| at_span(e, ErrorKind::InvalidValue))
}

/// The numbers of column `name` of `t`, each within the declared range of `quantity`.
fn column_in(t: &CsvTable, name: &str, quantity: &str) -> Result<Vec<f64>> {
    let c = t.column(name)?;
    checked(t, c, quantity)
}

/// The numbers of column index `c` of `t`, each within the declared range of `quantity`.
fn checked(t: &CsvTable, c: usize, quantity: &str) -> Result<Vec<f64>> {
    let limit = crate::limits::column(quantity);
    let v = t.numbers(c)?;
    for (x, line) in v.iter().zip(t.lines()) {
        limit
            .check(&t.header[c], *x)
            .map_err(|e| e.in_file(&t.path).at_line(line))?;
    }
    Ok(v)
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
    let sys: WindSystem = load_toml(system, Doc::WindSystem)?;
    crate::plant::wind::require_rotor_clears_ground(
        "hub_height_m",
        sys.rotor_diameter_m,
        sys.hub_height_m,
    )
    .map_err(|e| {
        let line = crate::files::read_document(system)
            .ok()
            .and_then(|t| crate::config::line_of_key(&t, "hub_height_m"));
        let e = e.in_file(system);
        match line {
            Some(l) => e.at_line(l),
            None => e,
        }
    })?;
    let table = PowerTable::read(&resolve(system, &sys.turbine_table))?;
    let lay = CsvTable::read(&resolve(system, &sys.layout), 0)?;
    // The same bound on the farm's size as a scenario's `wind.n_turbines`.
    let max_turbines = crate::limits::scenario_base()
        .find("wind.n_turbines")
        .map_or(1000.0, |l| l.hi);
    if lay.len() as f64 > max_turbines {
        return Err(Error::new(
            ErrorKind::OutOfRange,
            format!(
                "{} turbines; a farm may have at most {max_turbines}",
                lay.len()
            ),
        )
        .in_file(&lay.path)
        .at_line(lay.line(0)));
    }
    let x = column_in(&lay, "x_m", "layout_m")?;
    let y = column_in(&lay, "y_m", "layout_m")?;
    let t = CsvTable::read(cases, 0)?;
    let ws = column_in(&t, "wind_speed_mps", "wind_speed_mps")?;
    let wd = column_in(&t, "wind_direction_deg", "wind_dir_deg")?;
    let opt = |name: &str| -> Result<Option<Vec<f64>>> {
        match t.column(name) {
            Ok(c) => checked(&t, c, name).map(Some),
            Err(_) => Ok(None),
        }
    };
    let (ti, shear, rho) = (
        opt("turbulence_intensity")?,
        opt("wind_shear")?,
        opt("air_density_kg_m3")?,
    );
    let free_stream = sys.wake.model == WakeModelKind::None;
    check_wind_cases(ws.len(), x.len(), !free_stream, cases)?;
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
        farm.params = base;
        if let Some(v) = &ti {
            farm.params.turbulence_intensity = v[i];
        }
        if let Some(v) = &shear {
            farm.params.shear_exponent = v[i];
        }
        if let Some(v) = &rho {
            farm.params.air_density_kg_m3 = v[i];
        }
        // `[wake] model = "none"`: every turbine in the free stream (as a scenario's plant).
        if free_stream {
            farm.evaluate_free_stream(ws[i], &mut res);
        } else {
            farm.evaluate(ws[i], wd[i], &mut res);
        }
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

/// Refuses `cases` rows of a farm of `turbines` beyond the resource caps: each waked case
/// evaluates every turbine pair on the rotor grid (≈ 3 × turbines² component-steps of the
/// budget's unit; 89 ms measured for 1000 turbines), and every case's per-turbine results are
/// kept (16 bytes each).
fn check_wind_cases(cases: usize, turbines: usize, waked: bool, file: &Path) -> Result<()> {
    if crate::limits::allow_large() {
        return Ok(());
    }
    let (c, t) = (cases as f64, turbines as f64);
    let work = c * if waked { 3.0 * t * t + t } else { t };
    let memory = c * t * 16.0;
    for (what, amount, cap) in [
        ("work (component-steps)", work, crate::limits::MAX_WORK),
        ("memory (bytes)", memory, crate::limits::MAX_MEMORY_BYTES),
    ] {
        if amount > cap {
            return Err(Error::new(
                ErrorKind::InvalidValue,
                format!(
                    "refused before starting: the {what} of {} cases × {turbines} turbines, {}, \
                     exceeds the budget of {}; split the cases file or raise the cap with \
                     `--allow-large`",
                    cases,
                    crate::error::short(amount.ceil()),
                    crate::error::short(cap)
                ),
            )
            .in_file(file));
        }
    }
    Ok(())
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
#[derive(Debug, Clone, Deserialize, serde::Serialize)]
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
        crate::limits::check_serialized(Doc::PvWatts.ranges(), self, "")?;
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

/// Evaluates the PV chain of `system` over the `weather` rows: (Unix time, record). A
/// `pressure_mbar` column, when the file has one, gives each row's pressure (used as PVWatts
/// does: only above 800 mbar; see [`crate::plant::pvwatts::effective_pressure_mbar`]).
pub fn solar(system: &Path, weather: &Path) -> Result<Vec<(f64, PvRecord)>> {
    let sys: SolarSystem = load_toml(system, Doc::PvWatts)?;
    let pv = PvWatts::new(sys.to_pv().map_err(|e| e.in_file(system))?);
    let t = CsvTable::read(weather, 0)?;
    let times =
        crate::data::parse_times(&t, t.column("time_utc")?, crate::data::TimeFormat::ISO_UTC)?;
    let ghi = column_in(&t, "ghi_w_m2", "irradiance_w_m2")?;
    let dni = column_in(&t, "dni_w_m2", "irradiance_w_m2")?;
    let dhi = column_in(&t, "dhi_w_m2", "irradiance_w_m2")?;
    let tdry = column_in(&t, "tdry_c", "air_temp_c")?;
    let wspd = column_in(&t, "wspd_mps", "wind_speed_mps")?;
    let pres = match t.column("pressure_mbar") {
        Ok(c) => Some(checked(&t, c, "pressure_mbar")?),
        Err(_) => None,
    };
    // The stream the runs use (the sun tracked between knots), so the validations check it.
    let _ = ghi;
    let mut stream = PvStream::new(pv);
    Ok((0..t.len())
        .map(|k| {
            let w = PvWeather {
                dni: dni[k],
                dhi: dhi[k],
                tdry_c: tdry[k],
                wspd_mps: wspd[k],
                pressure_mbar: pres.as_ref().map(|p| p[k]),
            };
            (times[k], stream.evaluate(times[k], &w))
        })
        .collect())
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

/// Applies the `requests` sequence to the battery of `system` (sign: + discharge). The system
/// gets exactly the checks of a scenario's `[battery]` table, and each request's step the
/// stability rule of the self-discharge.
pub fn battery(system: &Path, requests: &Path) -> Result<Vec<BatteryStep>> {
    let spec: BatterySpec = load_toml(system, Doc::Battery)?;
    spec.validate(None).map_err(|e| {
        let line = e.field.as_deref().and_then(|f| {
            crate::files::read_document(system)
                .ok()
                .and_then(|t| crate::config::line_of_key(&t, f))
        });
        let e = e.in_file(system);
        match line {
            Some(l) => e.at_line(l),
            None => e,
        }
    })?;
    let t = CsvTable::read(requests, 0)?;
    let dt = column_in(&t, "dt_s", "battery_request_dt_s")?;
    let p = column_in(&t, "power_setpoint_kw", "battery_request_kw")?;
    let g = column_in(&t, "local_generation_kw", "battery_request_kw")?;
    let lines = t.lines();
    if let Some(tau) = spec.self_discharge_tau_s {
        for (i, d) in dt.iter().enumerate() {
            crate::config::require_stable_self_discharge("dt_s", tau, *d)
                .map_err(|e| e.in_file(requests).at_line(lines[i]))?;
        }
    }
    let mut b = Battery::new(BatteryParams::from(&spec));
    Ok((0..dt.len())
        .map(|i| b.step(p[i], g[i].max(0.0), dt[i]))
        .collect())
}

/// CSV text of battery results.
pub fn battery_csv(steps: &[BatteryStep]) -> String {
    let mut s = String::from("step,power_kw,reject_kw,soc\n");
    for (i, r) in steps.iter().enumerate() {
        s.push_str(&format!("{i},{},{},{}\n", r.power_kw, r.reject_kw, r.soc));
    }
    s
}
