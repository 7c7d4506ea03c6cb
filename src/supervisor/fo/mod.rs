//! The seed paper's online feedback-optimization (FO) supervisor (§2.2, §3, §4; docs/src/models-fo.md).
//!
//! Inputs `u = (P_wdl, P_sdl, P_bdl, P_wdb, P_sdb)`, updated by forward Euler at the supervisory
//! step `dt`: `u(k+1) = u(k) + dt * eta * theta*`, where `theta*` projects the negative cost
//! gradient `-grad_y l(y)` (with `grad_u h = I`, paper eq. 17) onto the control-barrier-function
//! form of every constraint `g(u) <= 0`: `grad g . theta <= -beta g(u)`, the mode's equality in
//! the same form, and optional rate limits `|theta_i| <= r_i` (so `|du_i/dt| <= eta r_i`).
//!
//! Constraint rows, in this order (the bits of the `active_constraints` diagnostic):
//! - 0-4: `u_i >= 0`;
//! - 5: `P_wdl + P_wdb <= min(P_max_w, Pbar_w(v))`;
//! - 6: `P_sdl + P_sdb <= min(P_max_s, Pbar_s(I_T, T_air))`;
//! - 7: battery, paper eqs. 27-29 from the measured SOC, in this module's sign convention
//!   (energy leaves the battery when `P_bdl > 0`): discharging `P_bdl <= min((E - E_min)/dT,
//!   P_max_discharge)`, charging `P_wdb + P_sdb <= min((E_max - E)/dT, P_max_charge)`, with
//!   `E = SOC * C`, both bounds floored at 0. (The paper's lower bounds `max(c_l1, c_l2)` are
//!   negative in this convention and implied by `u >= 0`; its `c_h3 = P_avail`, the power
//!   available for charging, is implied by rows 5 and 6.)
//! - 8-17: rate limits, `theta_i <= r_i` then `-theta_i <= r_i` for each configured `i`;
//! - the equality: charging `P_bdl = 0`, discharging `P_wdb + P_sdb = 0`.
//!
//! Outputs: the plant measures totals, split in proportion to the set points
//! (`P_wl = P_w P_wdl / (P_wdl + P_wdb)`, all to the load when both are 0). The battery-to-load
//! output is the measured battery power plus the charge the split assigns to the battery,
//! `P_bl = P_b + P_wb + P_sb`, so that the tracking error `P_wl + P_sl + P_bl - P_r` is exactly
//! the measured plant error even when the battery does not absorb what it was sent.
//!
//! Fallback (status `Fallback`): when the QP is infeasible (rate limits can make it so) or
//! fails numerically, the set points are held and clipped onto the current bounds (mode
//! equality, non-negativity, then each coupled sum scaled down to its bound), and the run goes on.

mod kind;
mod params;

pub use kind::{DECISION_WORK_CLARABEL, DECISION_WORK_DENSE, KIND, decision_work, stable};
pub use params::{FO_GAIN_KEYS, FoGains, FoMode, FoParams, GAINS_RANGES, split_gains};

use super::models::{SolarModel, WindModel};
use super::{
    BatteryMode, Decision, Diagnostics, Observation, RunContext, SetPoints, Status, Supervisor,
};
use crate::error::{Error, Result};
use crate::forecast::Forecast;
use crate::qp::{self, Qp, QpSolver, QpStatus};
use std::time::Instant;

impl FoMode {
    /// The battery mode it represents.
    pub fn battery_mode(self) -> BatteryMode {
        match self {
            FoMode::Charging => BatteryMode::Charging,
            FoMode::Discharging => BatteryMode::Discharging,
            FoMode::Idle => BatteryMode::Idle,
        }
    }

    /// The FO mode of a battery mode.
    pub fn from_battery_mode(m: BatteryMode) -> Self {
        match m {
            BatteryMode::Charging => FoMode::Charging,
            BatteryMode::Discharging => FoMode::Discharging,
            BatteryMode::Idle => FoMode::Idle,
        }
    }

    /// Inputs on the load path that are free in this mode (for the stability check).
    pub fn load_inputs(self) -> usize {
        match self {
            FoMode::Charging | FoMode::Idle => 2,
            FoMode::Discharging => 3,
        }
    }
}

impl FoParams {
    /// Checks ranges; field names are relative to the parameter table.
    pub fn validate(&self) -> Result<()> {
        // Ceilings (in `crate::limits`): beyond them the gradients (kW-scale errors times the
        // gains) overflow or the update is meaningless, so such a value is a typo.
        crate::limits::check_serialized(&KIND.table_ranges(), self, "")
    }
}

/// What the FO supervisor knows of its plant and run.
#[derive(Debug, Clone)]
struct Plant {
    t0_unix_s: f64,
    wind: Option<WindModel>,
    solar: Option<SolarModel>,
    wind_max_kw: f64,
    solar_max_kw: f64,
    battery: Option<BatteryLimits>,
    /// Static export limit at the point of interconnection, kW (`[plant] interconnect_limit_kw`).
    static_limit_kw: Option<f64>,
    /// The limit in force at the current step (the static one, or lower by the observation's
    /// dynamic limit), kW.
    limit_kw: Option<f64>,
}

#[derive(Debug, Clone, Copy)]
struct BatteryLimits {
    energy_kwh: f64,
    e_min_kwh: f64,
    e_max_kwh: f64,
    charge_kw: f64,
    discharge_kw: f64,
}

/// Current bounds of the static problem, kW.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bounds {
    wind_kw: f64,
    solar_kw: f64,
    battery_kw: f64,
}

/// The FO supervisor.
pub struct Fo {
    name: String,
    p: FoParams,
    u: [f64; 5],
    started: bool,
    dt_s: f64,
    horizon_h: f64,
    plant: Option<Plant>,
    qp: Qp,
    solver: Box<dyn QpSolver + Send>,
    /// Builds the QP back end at reset instead of `p.backend` (tests inject faulty solvers).
    factory: Option<SolverFactory>,
    warnings: Vec<String>,
}

/// A constructor of QP back ends.
pub type SolverFactory = std::sync::Arc<dyn Fn() -> Box<dyn QpSolver + Send> + Send + Sync>;

impl Fo {
    /// A supervisor called `name`.
    pub fn new(name: &str, p: FoParams) -> Self {
        let solver = qp::solver(p.backend, &p.qp);
        Fo {
            name: name.to_string(),
            u: p.u0_kw.unwrap_or([0.0; 5]),
            started: false,
            dt_s: 0.0,
            horizon_h: 0.0,
            plant: None,
            qp: Qp::new([0.0; 5]),
            solver,
            factory: None,
            warnings: Vec::new(),
            p,
        }
    }

    /// A supervisor whose QP back end `factory` builds (fault-injection tests, custom solvers).
    pub fn with_solver(name: &str, p: FoParams, factory: SolverFactory) -> Self {
        let mut fo = Fo::new(name, p);
        fo.solver = factory();
        fo.factory = Some(factory);
        fo
    }

    /// Current set points `u`, kW.
    pub fn u(&self) -> [f64; 5] {
        self.u
    }

    /// The mode it runs in.
    pub fn mode(&self) -> FoMode {
        self.p.mode
    }

    /// Changes the mode (and its battery weight `qb`) from the next step on; the set points carry
    /// over, so the path the new mode forbids decays through its CBF equality (bumpless).
    pub fn set_mode(&mut self, mode: FoMode, qb: f64) {
        self.p.mode = mode;
        self.p.qb = qb;
    }

    /// Sets the battery-to-load input (`charge = false`) or the charging inputs to zero: the
    /// last residue of a decayed path when a switch completes.
    pub fn zero_battery_path(&mut self, charge: bool) {
        if charge {
            self.u[3] = 0.0;
            self.u[4] = 0.0;
        } else {
            self.u[2] = 0.0;
        }
    }

    fn bounds(&mut self, obs: &Observation) -> Bounds {
        let pl = self.plant.as_mut().expect("reset before step");
        let wind_kw = match &pl.wind {
            Some(w) => (self.p.wind_efficiency * w.available_kw(obs.weather.wind_speed_mps))
                .min(pl.wind_max_kw),
            None => 0.0,
        };
        let solar_kw = match pl.solar.as_mut() {
            Some(s) => s
                .available_kw(
                    pl.t0_unix_s + obs.t_s,
                    obs.weather.dni_w_m2,
                    obs.weather.dhi_w_m2,
                    obs.weather.ghi_w_m2,
                    obs.weather.air_temp_c,
                )
                .min(pl.solar_max_kw),
            None => 0.0,
        };
        let battery_kw = match pl.battery {
            Some(b) => {
                let e = obs.soc.clamp(0.0, 1.0) * b.energy_kwh;
                let v = match self.p.mode {
                    FoMode::Discharging => ((e - b.e_min_kwh) / self.horizon_h).min(b.discharge_kw),
                    FoMode::Charging => ((b.e_max_kwh - e) / self.horizon_h).min(b.charge_kw),
                    FoMode::Idle => 0.0,
                };
                v.max(0.0)
            }
            None => 0.0,
        };
        Bounds {
            wind_kw,
            solar_kw,
            battery_kw,
        }
    }

    /// Fills `self.qp` for the current `u`, measurements and bounds.
    fn build_qp(&mut self, obs: &Observation, bnd: &Bounds) {
        let u = self.u;
        let beta = self.p.beta;
        // Outputs split in proportion to the set points.
        let split = |total: f64, to_load: f64, to_batt: f64| {
            let s = to_load + to_batt;
            if s > 0.0 {
                (total * to_load / s, total * to_batt / s)
            } else {
                (total, 0.0)
            }
        };
        let (p_wl, p_wb) = split(obs.wind_kw, u[0], u[3]);
        let (p_sl, p_sb) = split(obs.solar_kw, u[1], u[4]);
        let p_bl = obs.battery_kw + p_wb + p_sb;
        // With an interconnect limit the target is min(demand, limit), and the load paths'
        // sum is kept below the limit by one more CBF row (below).
        let limit = self.plant.as_ref().and_then(|p| p.limit_kw);
        let target = limit.map_or(obs.demand_kw, |l| obs.demand_kw.min(l));
        let e = p_wl + p_sl + p_bl - target;
        let (qr, qb) = (self.p.qr, self.p.qb);
        let grad = match self.p.mode {
            FoMode::Charging => [qr * e, qr * e, qr * e, -qb, -qb],
            FoMode::Discharging => [qr * e, qr * e, qr * e + qb, 0.0, 0.0],
            FoMode::Idle => [qr * e, qr * e, qr * e, 0.0, 0.0],
        };
        self.qp.clear(grad.map(|g| -g));
        for (i, &ui) in u.iter().enumerate() {
            let mut a = [0.0; 5];
            a[i] = -1.0;
            self.qp.push_le(a, beta * ui);
        }
        self.qp.push_le(
            [1.0, 0.0, 0.0, 1.0, 0.0],
            -beta * (u[0] + u[3] - bnd.wind_kw),
        );
        self.qp.push_le(
            [0.0, 1.0, 0.0, 0.0, 1.0],
            -beta * (u[1] + u[4] - bnd.solar_kw),
        );
        match self.p.mode {
            FoMode::Discharging => {
                self.qp
                    .push_le([0.0, 0.0, 1.0, 0.0, 0.0], -beta * (u[2] - bnd.battery_kw));
                self.qp
                    .push_eq([0.0, 0.0, 0.0, 1.0, 1.0], -beta * (u[3] + u[4]));
            }
            FoMode::Charging => {
                self.qp.push_le(
                    [0.0, 0.0, 0.0, 1.0, 1.0],
                    -beta * (u[3] + u[4] - bnd.battery_kw),
                );
                self.qp.push_eq([0.0, 0.0, 1.0, 0.0, 0.0], -beta * u[2]);
            }
            FoMode::Idle => {
                self.qp.push_eq([0.0, 0.0, 1.0, 0.0, 0.0], -beta * u[2]);
                self.qp
                    .push_eq([0.0, 0.0, 0.0, 1.0, 1.0], -beta * (u[3] + u[4]));
            }
        }
        if let Some(l) = limit {
            // h = limit - (u_wl + u_sl + u_bl) >= 0, kept by h' >= -beta h.
            self.qp
                .push_le([1.0, 1.0, 1.0, 0.0, 0.0], beta * (l - (u[0] + u[1] + u[2])));
        }
        if let Some(r) = self.p.rate_limits_kw_per_s {
            for (i, &ri) in r.iter().enumerate() {
                if ri > 0.0 {
                    let mut a = [0.0; 5];
                    a[i] = 1.0;
                    self.qp.push_le(a, ri);
                    a[i] = -1.0;
                    self.qp.push_le(a, ri);
                }
            }
        }
    }

    /// Keeps `u` within the plant's ratings and its interconnect limit. The discrete CBF update
    /// can overshoot a bound when `dt*eta*beta > 1` (warned at start-up); this clamp, inactive
    /// otherwise, makes sure the set points never leave the ratings even then. It uses the ratings, not the current
    /// availability, so a path decaying after a mode change is not cut.
    fn clamp_to_ratings(&mut self) {
        let Some(pl) = self.plant.as_ref() else {
            return;
        };
        let (charge_max, discharge_max) = pl
            .battery
            .map_or((0.0, 0.0), |b| (b.charge_kw, b.discharge_kw));
        let u = &mut self.u;
        let scale = |u: &mut [f64; 5], i: usize, j: usize, cap: f64| {
            let s = u[i] + u[j];
            if s > cap {
                let f = if s > 0.0 { cap.max(0.0) / s } else { 0.0 };
                u[i] *= f;
                u[j] *= f;
            }
        };
        scale(u, 0, 3, pl.wind_max_kw);
        scale(u, 1, 4, pl.solar_max_kw);
        scale(u, 3, 4, charge_max);
        u[2] = u[2].min(discharge_max.max(0.0));
        // The interconnect limit, likewise: the load paths scaled back onto it (a step that
        // overshoots its CBF row, or a start above it), so the next row is never infeasible.
        super::cap_load_paths(u, pl.limit_kw);
    }

    /// The documented fallback: hold `u`, clipped onto the current static bounds.
    fn clip(&self, mut u: [f64; 5], b: &Bounds) -> [f64; 5] {
        match self.p.mode {
            FoMode::Charging => u[2] = 0.0,
            FoMode::Discharging => {
                u[3] = 0.0;
                u[4] = 0.0;
            }
            FoMode::Idle => {
                u[2] = 0.0;
                u[3] = 0.0;
                u[4] = 0.0;
            }
        }
        for v in u.iter_mut() {
            *v = if v.is_finite() { v.max(0.0) } else { 0.0 };
        }
        let scale_pair = |u: &mut [f64; 5], i: usize, j: usize, cap: f64| {
            let s = u[i] + u[j];
            if s > cap {
                let f = if s > 0.0 { cap / s } else { 0.0 };
                u[i] *= f;
                u[j] *= f;
            }
        };
        scale_pair(&mut u, 0, 3, b.wind_kw);
        scale_pair(&mut u, 1, 4, b.solar_kw);
        match self.p.mode {
            FoMode::Discharging => u[2] = u[2].min(b.battery_kw),
            FoMode::Charging => scale_pair(&mut u, 3, 4, b.battery_kw),
            FoMode::Idle => {}
        }
        u
    }
}

impl Supervisor for Fo {
    fn name(&self) -> &str {
        &self.name
    }

    fn lookahead_s(&self) -> Option<f64> {
        // Feedback only: no forecast.
        Some(0.0)
    }

    fn reset(&mut self, ctx: &RunContext, _forecast: &dyn Forecast) -> Result<()> {
        self.p.validate().map_err(|e| e.with_field("fo"))?;
        self.dt_s = self.p.dt_s.unwrap_or(ctx.period_s);
        self.horizon_h = self.p.energy_horizon_s.unwrap_or(self.dt_s) / 3600.0;
        let info = &ctx.plant;
        self.plant = Some(Plant {
            t0_unix_s: ctx.t0_unix_s,
            wind: info.wind.as_ref().map(WindModel::new),
            solar: info
                .solar
                .as_ref()
                .map(|s| SolarModel::new(s, self.p.solar_derate, self.p.albedo)),
            wind_max_kw: info.wind_rating_kw(),
            solar_max_kw: info.solar_rating_kw(),
            battery: info.battery.as_ref().map(|b| BatteryLimits {
                energy_kwh: b.energy_kwh,
                e_min_kwh: b.soc_min * b.energy_kwh,
                e_max_kwh: b.soc_max * b.energy_kwh,
                charge_kw: b.charge_rate_kw,
                discharge_kw: b.discharge_rate_kw,
            }),
            static_limit_kw: info.interconnect_limit_kw,
            limit_kw: info.interconnect_limit_kw,
        });
        self.u = self.p.u0_kw.unwrap_or([0.0; 5]);
        self.started = false;
        self.solver = match &self.factory {
            Some(f) => f(),
            None => qp::solver(self.p.backend, &self.p.qp),
        };
        self.warnings.clear();
        let n = self.p.mode.load_inputs();
        let k = self.dt_s * self.p.eta * self.p.qr * n as f64;
        if k >= 2.0 {
            self.warnings.push(format!(
                "supervisor `{}`: dt*eta*Qr*n_free = {} * {} * {} * {n} = {k:.3} >= 2: near the optimum the \
                 tracking error evolves as e(k+1) = (1 - {k:.3}) e(k), so it oscillates with growing amplitude \
                 until constraints stop it (lower Qr or dt, e.g. Qr < {:.3})",
                self.name,
                self.dt_s,
                self.p.eta,
                self.p.qr,
                2.0 / (self.dt_s * self.p.eta * n as f64)
            ));
        }
        let c = self.dt_s * self.p.eta * self.p.beta;
        if c > 1.0 {
            self.warnings.push(format!(
                "supervisor `{}`: dt*eta*beta = {c:.3} > 1: the discrete CBF update can overshoot a bound \
                 (lower beta or dt)",
                self.name
            ));
        }
        Ok(())
    }

    fn step(&mut self, obs: &Observation, _forecast: &dyn Forecast) -> Result<Decision> {
        if self.plant.is_none() {
            return Err(Error::internal(format!(
                "supervisor `{}` stepped before reset",
                self.name
            )));
        }
        if !self.started {
            self.started = true;
            if self.p.u0_kw.is_none() {
                self.u = [obs.wind_kw.max(0.0), obs.solar_kw.max(0.0), 0.0, 0.0, 0.0];
                if self.p.mode == FoMode::Discharging {
                    self.u[2] = obs.battery_kw.max(0.0);
                }
            }
        }
        if let Some(pl) = self.plant.as_mut() {
            pl.limit_kw = crate::plant::limit_in_force(
                pl.static_limit_kw,
                obs.interconnect_limit_kw.unwrap_or(f64::INFINITY),
            );
        }
        let bnd = self.bounds(obs);
        self.build_qp(obs, &bnd);
        let t = Instant::now();
        let sol = self.solver.solve(&self.qp);
        let solve_time_s = t.elapsed().as_secs_f64();
        // A solution is used only when it is finite and satisfies the constraints it was given:
        // a back end that reports success with garbage is treated as a failure.
        let scale = self
            .qp
            .ineq()
            .iter()
            .chain(self.qp.eq())
            .map(|r| r.b.abs())
            .fold(1.0, f64::max);
        let sane = sol.theta.iter().all(|v| v.is_finite())
            && self.qp.max_violation(&sol.theta) <= 1e-6 * scale;
        let status = if sol.status == QpStatus::Solved && sane {
            let k = self.dt_s * self.p.eta;
            for (ui, th) in self.u.iter_mut().zip(&sol.theta) {
                // The CBF keeps u_i >= 0 exactly in exact arithmetic; clear rounding residue.
                *ui = (*ui + k * th).max(0.0);
            }
            // A path the mode's equality holds at zero keeps rounding residue (1e-14 kW): clear
            // it, so charge and discharge set points are never positive together. A path still
            // decaying after a mode change is far above this and is left to its CBF.
            const RESIDUE_KW: f64 = 1e-6;
            let charge_residue = self.u[3] + self.u[4] < RESIDUE_KW;
            let discharge_residue = self.u[2] < RESIDUE_KW;
            if matches!(self.p.mode, FoMode::Discharging | FoMode::Idle) && charge_residue {
                self.u[3] = 0.0;
                self.u[4] = 0.0;
            }
            if matches!(self.p.mode, FoMode::Charging | FoMode::Idle) && discharge_residue {
                self.u[2] = 0.0;
            }
            self.clamp_to_ratings();
            Status::Ok
        } else {
            self.u = self.clip(self.u, &bnd);
            self.clamp_to_ratings();
            Status::Fallback
        };
        Ok(Decision {
            set_points: SetPoints::from_array(self.u),
            status,
            diagnostics: Diagnostics {
                mode: Some(self.p.mode.battery_mode()),
                iterations: sol.iterations,
                active_constraints: sol.active_ineq as u32,
                backend: self.solver.name(),
                solve_time_s,
                plan: None,
                mode_reason: "",
            },
        })
    }

    fn warnings(&self) -> Vec<String> {
        self.warnings.clone()
    }

    fn state_json(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({ "u_kw": self.u, "started": self.started }))
    }

    fn load_state_json(&mut self, state: &serde_json::Value) -> Result<()> {
        let u: [f64; 5] = serde_json::from_value(state["u_kw"].clone())
            .map_err(|e| Error::invalid("state.u_kw", format!("not five numbers: {e}")))?;
        self.u = u;
        self.started = state["started"].as_bool().unwrap_or(true);
        Ok(())
    }
}
