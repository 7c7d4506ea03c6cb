//! Plant quantities that depend only on the weather, computed once per scenario on the grid and
//! shared by every supervisor's run: the PV chain's available AC power (with POA irradiance and
//! angle of incidence for the trace) and the wake field's per-turbine speed factors at the
//! configured cadence. (The weather is known ahead, so nothing here depends on control.)

use super::pvwatts::{PvSystem, PvWatts};
use super::solar::SolarFarm;
use super::turbine::PowerTable;
use super::wake::{WakeFarm, WakeResult};
use crate::error::Result;
use crate::scenario::{
    ArrayType, Inputs, Scenario, SolarModelKind, SolarSpec, WakeModelKind, WakeUpdate, WindSpec,
};
use crate::solar::{Mount, Site};

/// The solar farm's availability on the grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PvSeries {
    /// Available AC power, kW.
    pub available_kw: Vec<f64>,
    /// Plane-of-array irradiance, W/m2.
    pub poa_w_m2: Vec<f64>,
    /// Angle of incidence, deg (0 while the sun is down).
    pub aoi_deg: Vec<f64>,
}

/// Per-turbine rotor speed factors (rotor-average speed / free-stream hub speed) from the wake
/// evaluations, and which evaluation applies at each step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WakeSeries {
    /// Factors of each evaluation, one per turbine.
    pub factors: Vec<Vec<f64>>,
    /// Index into `factors` for every step.
    pub index: Vec<u32>,
}

impl WakeSeries {
    /// The factors in force at step `k`.
    pub fn at(&self, k: usize) -> &[f64] {
        &self.factors[self.index[k] as usize]
    }

    /// Number of wake evaluations made.
    pub fn evaluations(&self) -> usize {
        self.factors.len()
    }
}

/// The PVWatts system of a scenario's solar farm.
pub fn pv_system(spec: &SolarSpec) -> PvSystem {
    let mount = match spec.array_type {
        ArrayType::FixedOpenRack | ArrayType::FixedRoofMount => Mount::Fixed {
            tilt_deg: spec.tilt_deg,
            azimuth_deg: spec.azimuth_deg,
        },
        ArrayType::SingleAxis | ArrayType::SingleAxisBacktracking => Mount::SingleAxis {
            axis_tilt_deg: spec.tilt_deg,
            axis_azimuth_deg: spec.azimuth_deg,
            max_rotation_deg: spec.rotation_limit_deg,
            backtrack: spec.array_type == ArrayType::SingleAxisBacktracking,
            gcr: spec.gcr,
        },
    };
    PvSystem {
        site: Site {
            latitude_deg: spec.latitude_deg,
            longitude_deg: spec.longitude_deg,
            elevation_m: spec.elevation_m,
        },
        capacity_dc_kw: spec.capacity_dc_kw,
        dc_ac_ratio: spec.dc_ac_ratio,
        inverter_efficiency_pct: spec.inverter_efficiency_pct,
        losses_pct: spec.losses_pct,
        mount,
        roof_mount: spec.array_type == ArrayType::FixedRoofMount,
        gcr: spec.gcr,
        module_type: spec.module_type,
        albedo: spec.albedo,
        pressure_mbar: spec.pressure_mbar,
    }
}

/// The solar farm's availability at every step of `inputs`.
pub fn pv_series(spec: &SolarSpec, inputs: &Inputs) -> PvSeries {
    let n = inputs.n;
    let mut out = PvSeries {
        available_kw: Vec::with_capacity(n),
        poa_w_m2: Vec::with_capacity(n),
        aoi_deg: Vec::with_capacity(n),
    };
    match spec.model {
        SolarModelKind::Pvwatts => {
            let pv = PvWatts::new(pv_system(spec));
            for k in 0..n {
                let r = pv.evaluate(
                    inputs.t0_unix_s + inputs.t_s(k),
                    inputs.ghi_w_m2[k],
                    inputs.dni_w_m2[k],
                    inputs.dhi_w_m2[k],
                    inputs.air_temp_c[k],
                    inputs.array_wind_mps[k],
                );
                out.available_kw.push(r.ac_kw);
                out.poa_w_m2.push(r.poa_w_m2);
                out.aoi_deg
                    .push(if r.sun_up { r.orientation.aoi_deg } else { 0.0 });
            }
        }
        SolarModelKind::Simple => {
            let farm = SolarFarm::new(spec);
            for k in 0..n {
                out.available_kw
                    .push(farm.available_kw(inputs.ghi_w_m2[k], inputs.air_temp_c[k]));
                out.poa_w_m2.push(inputs.ghi_w_m2[k]);
                out.aoi_deg.push(0.0);
            }
        }
    }
    out
}

/// A wake farm for a scenario's wind farm (its layout, or the default row).
pub fn wake_farm(spec: &WindSpec, table: PowerTable) -> WakeFarm {
    let n = spec.n_turbines;
    let (x, y) = if spec.layout_x_m.is_empty() {
        let d = 5.0 * spec.rotor_diameter_m;
        (vec![0.0; n], (0..n).map(|i| i as f64 * d).collect())
    } else {
        (spec.layout_x_m.clone(), spec.layout_y_m.clone())
    };
    WakeFarm::new(
        x,
        y,
        spec.rotor_diameter_m,
        spec.hub_height_m,
        table,
        spec.wake.params(),
    )
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// The wake factors at every step of `inputs`, evaluated at the scenario's cadence.
pub fn wake_series(spec: &WindSpec, table: PowerTable, inputs: &Inputs) -> WakeSeries {
    let n = inputs.n;
    let nt = spec.n_turbines;
    let w = &spec.wake;
    if w.model == WakeModelKind::None {
        // Free stream, with the same rotor averaging under shear as the wake model.
        let farm = wake_farm(spec, table);
        let f = rotor_shear_factor(&farm);
        return WakeSeries {
            factors: vec![vec![f; nt]],
            index: vec![0; n],
        };
    }
    let mut farm = wake_farm(spec, table);
    let mut res = WakeResult::default();
    let mut out = WakeSeries {
        factors: Vec::new(),
        index: Vec::with_capacity(n),
    };
    let mut eval = |farm: &mut WakeFarm, ws: f64, wd: f64, out: &mut WakeSeries| {
        farm.evaluate(ws, wd, &mut res);
        let f: Vec<f64> = if ws > 0.1 {
            res.rotor_speed_mps.iter().map(|v| v / ws).collect()
        } else {
            vec![rotor_shear_factor(farm); nt]
        };
        out.factors.push(f);
    };
    let ws = &inputs.wind_speed_mps;
    let wd = &inputs.wind_dir_deg;
    match w.update {
        WakeUpdate::EveryStep => {
            for k in 0..n {
                eval(&mut farm, ws[k], wd[k], &mut out);
                out.index.push(k as u32);
            }
        }
        WakeUpdate::Window => {
            let m = ((w.window_s / inputs.dt_s).round() as usize).max(1);
            for k in 0..n {
                if k % m == 0 {
                    let lo = (k + 1).saturating_sub(m);
                    let len = (k + 1 - lo) as f64;
                    let mean_ws = ws[lo..=k].iter().sum::<f64>() / len;
                    let (s, c) = wd[lo..=k].iter().fold((0.0, 0.0), |(s, c), d| {
                        (s + d.to_radians().sin(), c + d.to_radians().cos())
                    });
                    let mean_wd = s.atan2(c).to_degrees().rem_euclid(360.0);
                    eval(&mut farm, mean_ws, mean_wd, &mut out);
                }
                out.index.push((out.factors.len() - 1) as u32);
            }
        }
        WakeUpdate::Threshold => {
            let (mut last_ws, mut last_wd) = (f64::NAN, f64::NAN);
            for k in 0..n {
                if k == 0
                    || (ws[k] - last_ws).abs() > w.speed_threshold_mps
                    || angle_diff(wd[k], last_wd) > w.direction_threshold_deg
                {
                    eval(&mut farm, ws[k], wd[k], &mut out);
                    last_ws = ws[k];
                    last_wd = wd[k];
                }
                out.index.push((out.factors.len() - 1) as u32);
            }
        }
    }
    out
}

/// Rotor-average speed over hub speed of an unwaked rotor under the shear profile.
fn rotor_shear_factor(farm: &WakeFarm) -> f64 {
    let d = farm.rotor_diameter_m;
    let hh = farm.hub_height_m;
    let mut s3 = 0.0;
    for o in [-d / 4.0, 0.0, d / 4.0] {
        s3 += 3.0 * ((hh + o) / hh).powf(3.0 * farm.params.shear_exponent);
    }
    (s3 / 9.0).cbrt()
}

/// Computes the weather-only plant quantities of `sc` into `inputs`.
pub fn compute(sc: &Scenario, inputs: &mut Inputs) -> Result<()> {
    if let Some(s) = &sc.spec.solar {
        inputs.pv = Some(pv_series(s, inputs));
    }
    if let Some(w) = &sc.spec.wind {
        let table = PowerTable::read(&sc.resolve(&w.turbine_table))?;
        inputs.wake = Some(wake_series(w, table, inputs));
    }
    Ok(())
}

/// The wind farm's available power at every step as the plant computes it (wakes, filter
/// excluded), kW: what only the oracle forecast may hand a planner.
pub fn wind_available_series(sc: &Scenario, inputs: &Inputs) -> Result<Vec<f64>> {
    let (Some(w), Some(wake)) = (&sc.spec.wind, &inputs.wake) else {
        return Ok(vec![0.0; inputs.n]);
    };
    let table = PowerTable::read(&sc.resolve(&w.turbine_table))?;
    let rating = w
        .rating_kw
        .unwrap_or(w.n_turbines as f64 * table.rated_kw());
    let rho = (w.wake.air_density_kg_m3 / 1.225).cbrt();
    Ok((0..inputs.n)
        .map(|k| {
            let u = inputs.wind_speed_mps[k];
            let total: f64 = wake.at(k).iter().map(|f| table.power_kw(u * f * rho)).sum();
            total.min(rating)
        })
        .collect())
}
