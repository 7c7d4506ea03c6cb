//! The offline dispatch baseline: an LP (or MILP) schedule solved from forecasts, once for the
//! whole run (day-ahead) or every `replan_every_s` from the latest measured SOC and fresh
//! forecasts (rolling horizon), and played open loop — the plant saturates it.
//!
//! The planner forecasts available power from forecast weather with its own simplified models
//! ([`crate::supervisor::models`], the approximations FO uses), averaged over
//! `samples_per_period` instants of each period; only the clearly labelled oracle forecast hands
//! it the plant's own availability. It counts battery energy in deliverable kWh (SOC x capacity):
//! a kWh charged stores the round-trip efficiency, a kWh discharged removes one — the accounting
//! of the plant's battery.
//!
//! With `trim_soc_s` the plan is trimmed in real time every supervisory step ([`trim`]): the
//! feedback rung that separates the value of feedback from the value of FO's optimisation.
//!
//! Between period boundaries the schedule is held, or linearly interpolated between period
//! centres (`interpolate = true`). A generator the plan does not curtail is sent its rating
//! (`uncap_uncurtailed`, default off), so the plant delivers what the weather gives rather than
//! the forecast's average; a curtailed one is sent the planned power. Diagnostics: `active_constraints` bit 1 = re-planned at this
//! step, 2 = the solver stopped at its time or node limit, 4 = at its MIP gap; `mode` = charging or
//! discharging as the period's plan says. Fallback (status `Fallback`, counted): when a solve
//! fails, the previous plan is kept if there is one; otherwise set points follow the forecast
//! availability to the load and the battery covers the forecast deficit within its limits.

mod kind;
pub mod lp;
mod params;

pub use kind::{
    KIND, LP_BYTES_PER_PERIOD, LP_LINEAR_PERIODS, LP_PERIOD_WORK, MILP_PERIOD_WORK,
    MILP_REFERENCE_PERIODS,
};
pub use params::{DispatchParams, WEIGHTS_RANGES, Weights};

use super::models::PlannerModels;
use super::{
    BatteryMode, Decision, Diagnostics, Observation, PlanPoint, RunContext, SetPoints, Status,
    Supervisor,
};
use crate::error::{Error, Result};
use crate::forecast::Forecast;
use lp::{BatteryLp, DispatchLp, LpBackend, LpStatus, Period, Plan, PlanPeriod};

impl DispatchParams {
    /// Checks ranges; field names relative to the table.
    pub fn validate(&self) -> Result<()> {
        crate::limits::check_serialized(&KIND.table_ranges(), self, "")?;
        if let Some(r) = self.replan_every_s {
            let k = (r / self.period_s).round();
            if k < 1.0 || (k * self.period_s - r).abs() > 1e-9 * r {
                return Err(Error::invalid(
                    "replan_every_s",
                    format!("{r} s is not a multiple of period_s = {} s", self.period_s),
                ));
            }
        }
        Ok(())
    }

    /// The rules against the plant step `dt_s`: a dispatch period shorter than a step would
    /// plan what the plant cannot resolve (and size the LP from a typo).
    pub fn validate_against(&self, dt_s: f64) -> Result<()> {
        if self.period_s < dt_s {
            return Err(Error::invalid(
                "period_s",
                format!(
                    "{} s is shorter than the plant step dt_s = {dt_s} s",
                    self.period_s
                ),
            ));
        }
        Ok(())
    }
}

/// The dispatch supervisor.
pub struct Dispatch {
    name: String,
    p: DispatchParams,
    ctx: Option<RunContext>,
    models: Option<PlannerModels>,
    plan: Option<Plan>,
    /// Forecast availability of each planned period (wind, solar), kW.
    plan_avail: Vec<(f64, f64)>,
    plan_start_s: f64,
    next_replan_s: f64,
    target_soc: Option<f64>,
    fallbacks: u64,
    /// The previous plan's set points and availability at the last re-plan (interpolation start).
    anchor: Option<(PlanPeriod, (f64, f64))>,
    /// Why the last failed solve failed.
    last_error: Option<String>,
    /// Replaces HiGHS when set.
    lp_solver: Option<lp::LpSolverFn>,
}

impl Dispatch {
    /// A supervisor called `name`.
    pub fn new(name: &str, p: DispatchParams) -> Self {
        Dispatch {
            name: name.to_string(),
            p,
            ctx: None,
            models: None,
            plan: None,
            plan_avail: Vec::new(),
            plan_start_s: 0.0,
            next_replan_s: 0.0,
            target_soc: None,
            fallbacks: 0,
            anchor: None,
            last_error: None,
            lp_solver: None,
        }
    }

    /// A supervisor whose plans `solver` computes instead of HiGHS (fault injection, other solvers).
    pub fn with_lp_solver(name: &str, p: DispatchParams, solver: lp::LpSolverFn) -> Self {
        let mut d = Dispatch::new(name, p);
        d.lp_solver = Some(solver);
        d
    }

    /// The current plan.
    pub fn plan(&self) -> Option<&Plan> {
        self.plan.as_ref()
    }

    /// Forecast periods from `t_s` over the horizon: demand and available power.
    fn forecast_periods(&mut self, t_s: f64, forecast: &dyn Forecast) -> Vec<Period> {
        let ctx = self.ctx.as_ref().expect("reset before step");
        let end = ctx.duration_s;
        let horizon_end = self.p.horizon_s.map_or(end, |h| (t_s + h).min(end));
        let dt = self.p.period_s;
        let n = (((horizon_end - t_s) / dt).ceil() as usize).max(1);
        let models = self.models.as_mut().expect("reset before step");
        models.periods(t_s, n, dt, self.p.samples_per_period, forecast)
    }

    fn battery_lp(&self, soc: f64) -> Option<BatteryLp> {
        let b = self.ctx.as_ref()?.plant.battery.as_ref()?;
        Some(BatteryLp::from_info(b, soc, self.target_soc.unwrap_or(soc)))
    }

    /// The greedy fallback plan: forecast availability to the load, the battery on the deficit.
    fn greedy(&self, periods: &[Period], soc: f64) -> Plan {
        let b = self.battery_lp(soc);
        let mut e = b.map_or(0.0, |b| b.e0_kwh);
        let dt_h = self.p.period_s / 3600.0;
        let ctx = self.ctx.as_ref().expect("reset before step");
        let (wind_rating, solar_rating) = (ctx.plant.wind_rating_kw(), ctx.plant.solar_rating_kw());
        let plan = periods
            .iter()
            .map(|p| {
                // An unusable forecast value: assume the rating (the plant saturates set points
                // at what is really there) and no demand rather than propagate NaN.
                let finite = |v: f64, or: f64| if v.is_finite() { v.max(0.0) } else { or };
                // The greedy plan tracks min(demand, limit) like the LP.
                let limit = ctx.plant.limit_with(p.limit_kw).unwrap_or(f64::INFINITY);
                let p = Period {
                    demand_kw: finite(p.demand_kw, 0.0).min(limit),
                    wind_kw: finite(p.wind_kw, wind_rating),
                    solar_kw: finite(p.solar_kw, solar_rating),
                    limit_kw: p.limit_kw,
                };
                let generation = p.wind_kw + p.solar_kw;
                let (wl, sl) = if generation > p.demand_kw && generation > 0.0 {
                    let f = p.demand_kw / generation;
                    (p.wind_kw * f, p.solar_kw * f)
                } else {
                    (p.wind_kw, p.solar_kw)
                };
                let deficit = (p.demand_kw - wl - sl).max(0.0);
                let bl = b.map_or(0.0, |b| {
                    deficit
                        .min(b.discharge_kw)
                        .min(((e - b.e_min_kwh) / dt_h).max(0.0))
                });
                let e_start = e;
                e -= bl * dt_h;
                PlanPeriod {
                    wind_to_load_kw: wl,
                    solar_to_load_kw: sl,
                    battery_to_load_kw: bl,
                    shortfall_kw: (deficit - bl).max(0.0),
                    energy_kwh: e_start,
                    ..Default::default()
                }
            })
            .collect();
        Plan {
            periods: plan,
            objective: f64::NAN,
            status: LpStatus::Optimal,
            solve_time_s: 0.0,
        }
    }

    /// The dispatch problem this supervisor would solve at `t_s` with SOC `soc` (after
    /// [`Supervisor::reset`]; the terminal target is the first plan's SOC unless configured).
    pub fn problem(&mut self, t_s: f64, soc: f64, forecast: &dyn Forecast) -> DispatchLp {
        let periods = self.forecast_periods(t_s, forecast);
        let battery = {
            let saved = self.target_soc;
            self.target_soc = Some(saved.or(self.p.terminal_soc).unwrap_or(soc));
            let b = self.battery_lp(soc);
            self.target_soc = saved;
            b
        };
        DispatchLp {
            periods,
            dt_h: self.p.period_s / 3600.0,
            lengths: Vec::new(),
            battery,
            weights: self.p.weights,
            no_simultaneous: self.p.no_simultaneous,
            modes: None,
            limit_kw: self
                .ctx
                .as_ref()
                .and_then(|c| c.plant.interconnect_limit_kw),
        }
    }

    fn replan(&mut self, obs: &Observation, forecast: &dyn Forecast) -> (bool, Status, f64) {
        if self.target_soc.is_none() {
            self.target_soc = Some(self.p.terminal_soc.unwrap_or(obs.soc));
        }
        let problem = self.problem(obs.t_s, obs.soc, forecast);
        let periods = problem.periods.clone();
        let t = std::time::Instant::now();
        let result = match &self.lp_solver {
            Some(f) => f(&problem, self.p.time_limit_s),
            None => problem.solve(LpBackend::Highs, self.p.time_limit_s),
        }
        .and_then(|plan| {
            if plan.is_sane(&problem) {
                Ok(plan)
            } else {
                Err(lp::LpError::Solver(
                    "the solver returned a plan with missing or non-finite values".into(),
                ))
            }
        });
        let solve_s = t.elapsed().as_secs_f64();
        let status = match result {
            Ok(plan) => {
                // Keep the old schedule's value now so interpolation starts from it, not with a
                // step to the new plan's first period.
                self.anchor = self.plan.as_ref().map(|_| self.schedule_at(obs.t_s));
                self.plan = Some(plan);
                self.plan_avail = periods.iter().map(|p| (p.wind_kw, p.solar_kw)).collect();
                self.plan_start_s = obs.t_s;
                Status::Ok
            }
            Err(e) => {
                self.fallbacks += 1;
                self.last_error = Some(format!("t = {} s: {e}", obs.t_s));
                if self.plan.is_none() {
                    self.plan = Some(self.greedy(&periods, obs.soc));
                    self.plan_avail = periods.iter().map(|p| (p.wind_kw, p.solar_kw)).collect();
                    self.plan_start_s = obs.t_s;
                }
                Status::Fallback
            }
        };
        (true, status, solve_s)
    }

    /// The plan's set points at time `t_s`.
    fn schedule_at(&self, t_s: f64) -> (PlanPeriod, (f64, f64)) {
        let plan = self.plan.as_ref().expect("planned before use");
        let n = plan.periods.len();
        let dt = self.p.period_s;
        let x = ((t_s - self.plan_start_s) / dt).max(0.0);
        let i = (x.floor() as usize).min(n - 1);
        if !self.p.interpolate || n == 1 {
            return (plan.periods[i], self.plan_avail[i]);
        }
        // Between the centres of periods j and j+1.
        let c = x - 0.5;
        let j = (c.floor().max(0.0) as usize).min(n - 1);
        let k = (j + 1).min(n - 1);
        let w = if c < 0.0 {
            0.0
        } else {
            (c - j as f64).clamp(0.0, 1.0)
        };
        let (a, b) = (plan.periods[j], plan.periods[k]);
        let l = |u: f64, v: f64| u + (v - u) * w;
        let p = PlanPeriod {
            wind_to_load_kw: l(a.wind_to_load_kw, b.wind_to_load_kw),
            solar_to_load_kw: l(a.solar_to_load_kw, b.solar_to_load_kw),
            battery_to_load_kw: l(a.battery_to_load_kw, b.battery_to_load_kw),
            wind_to_battery_kw: l(a.wind_to_battery_kw, b.wind_to_battery_kw),
            solar_to_battery_kw: l(a.solar_to_battery_kw, b.solar_to_battery_kw),
            energy_kwh: l(a.energy_kwh, b.energy_kwh),
            ..a
        };
        let (fa, fb) = (self.plan_avail[j], self.plan_avail[k]);
        if c < 0.0
            && let Some((ap, aa)) = self.anchor
        {
            // First half period after a re-plan: from the previous schedule to this period's centre.
            let w = x / 0.5;
            let l = |u: f64, v: f64| u + (v - u) * w;
            let b = plan.periods[0];
            let q = PlanPeriod {
                wind_to_load_kw: l(ap.wind_to_load_kw, b.wind_to_load_kw),
                solar_to_load_kw: l(ap.solar_to_load_kw, b.solar_to_load_kw),
                battery_to_load_kw: l(ap.battery_to_load_kw, b.battery_to_load_kw),
                wind_to_battery_kw: l(ap.wind_to_battery_kw, b.wind_to_battery_kw),
                solar_to_battery_kw: l(ap.solar_to_battery_kw, b.solar_to_battery_kw),
                energy_kwh: l(ap.energy_kwh, b.energy_kwh),
                ..b
            };
            return (q, (l(aa.0, fa.0), l(aa.1, fa.1)));
        }
        (p, (l(fa.0, fb.0), l(fa.1, fb.1)))
    }
}

impl Supervisor for Dispatch {
    fn name(&self) -> &str {
        &self.name
    }

    fn lookahead_s(&self) -> Option<f64> {
        // A rolling plan reads one horizon (plus its last period's samples); a day-ahead plan
        // reads to the run's end.
        self.p.horizon_s.map(|h| h + self.p.period_s)
    }

    fn reset(&mut self, ctx: &RunContext, _forecast: &dyn Forecast) -> Result<()> {
        self.p.validate().map_err(|e| e.with_field("dispatch"))?;
        self.models = Some(PlannerModels::new(
            ctx,
            self.p.solar_derate,
            self.p.albedo,
            self.p.wind_efficiency,
        ));
        self.ctx = Some(ctx.clone());
        self.plan = None;
        self.plan_avail.clear();
        self.next_replan_s = 0.0;
        self.target_soc = None;
        self.fallbacks = 0;
        self.anchor = None;
        self.last_error = None;
        Ok(())
    }

    fn step(&mut self, obs: &Observation, forecast: &dyn Forecast) -> Result<Decision> {
        if self.ctx.is_none() {
            return Err(Error::internal(format!(
                "supervisor `{}` stepped before reset",
                self.name
            )));
        }
        let mut bits = 0;
        let mut status = Status::Ok;
        let mut solve_time_s = 0.0;
        let due = match self.p.replan_every_s {
            None => self.plan.is_none(),
            Some(_) => self.plan.is_none() || obs.t_s + 1e-9 >= self.next_replan_s,
        };
        if due {
            let (_, st, s) = self.replan(obs, forecast);
            bits |= 1;
            status = st;
            solve_time_s = s;
            if let Some(r) = self.p.replan_every_s {
                self.next_replan_s = obs.t_s + r;
            }
            if let Some(plan) = &self.plan {
                match plan.status {
                    LpStatus::TimeLimit => bits |= 2,
                    LpStatus::GapLimit => bits |= 4,
                    LpStatus::Optimal => {}
                }
            }
        }
        let (pp, avail) = self.schedule_at(obs.t_s);
        let mut sp = SetPoints {
            wind_to_load_kw: pp.wind_to_load_kw,
            solar_to_load_kw: pp.solar_to_load_kw,
            battery_to_load_kw: pp.battery_to_load_kw,
            wind_to_battery_kw: pp.wind_to_battery_kw,
            solar_to_battery_kw: pp.solar_to_battery_kw,
        };
        // The limit in force, and — the operator's schedule being published ahead — any lower
        // one that starts before this decision's set points are next replaced.
        let limit = {
            let ctx = self.ctx.as_ref().expect("reset");
            let ahead = forecast.poi_limit_kw(obs.t_s, obs.t_s + ctx.period_s);
            ctx.plant.limit_with(
                obs.interconnect_limit_kw
                    .unwrap_or(f64::INFINITY)
                    .min(ahead),
            )
        };
        if self.p.uncap_uncurtailed {
            let ctx = self.ctx.as_ref().expect("reset");
            let uncurtailed = |curtail: f64, forecast: f64| curtail <= (0.005 * forecast).max(10.0);
            // Uncapped up to the rating, and, under a limit, to what the other load paths
            // leave of it.
            let room = |others: f64| limit.map_or(f64::INFINITY, |l| (l - others).max(0.0));
            if uncurtailed(pp.wind_curtail_kw, avail.0) {
                sp.wind_to_load_kw = (ctx.plant.wind_rating_kw() - sp.wind_to_battery_kw)
                    .max(0.0)
                    .min(room(sp.solar_to_load_kw + sp.battery_to_load_kw));
            }
            if uncurtailed(pp.solar_curtail_kw, avail.1) {
                sp.solar_to_load_kw = (ctx.plant.solar_rating_kw() - sp.solar_to_battery_kw)
                    .max(0.0)
                    .min(room(sp.wind_to_load_kw + sp.battery_to_load_kw));
            }
        }
        if let Some(tau) = self.p.trim_soc_s {
            let ctx = self.ctx.as_ref().expect("reset");
            let cap = ctx.plant.battery.as_ref().map_or(1.0, |b| b.energy_kwh);
            // Availability now, from the planner's models of the measured weather.
            let now = self
                .models
                .as_mut()
                .map_or(avail, |m| m.available_kw(obs.t_s, &obs.weather));
            sp = trim(&sp, obs, ctx, now, pp.energy_kwh / cap, tau);
        }
        // The plan respects the limit per period, but its interpolation across a period where
        // the limit steps down, the uncapping and the trim may not: the limit in force now
        // bounds what is sent.
        let sp = sp.capped_export(limit);
        let charge = pp.wind_to_battery_kw + pp.solar_to_battery_kw;
        let mode = if charge > pp.battery_to_load_kw + 1e-6 {
            BatteryMode::Charging
        } else if pp.battery_to_load_kw > 1e-6 {
            BatteryMode::Discharging
        } else {
            BatteryMode::Idle
        };
        let cap = self
            .ctx
            .as_ref()
            .and_then(|c| c.plant.battery.as_ref())
            .map_or(1.0, |b| b.energy_kwh);
        Ok(Decision {
            set_points: sp,
            status,
            diagnostics: Diagnostics {
                mode: Some(mode),
                iterations: 0,
                active_constraints: bits,
                backend: "highs",
                solve_time_s,
                plan: Some(PlanPoint {
                    plant_kw: pp.plant_kw(),
                    soc: pp.energy_kwh / cap,
                    wind_available_kw: avail.0,
                    solar_available_kw: avail.1,
                }),
                mode_reason: "",
            },
        })
    }

    fn state_json(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({
            "fallbacks": self.fallbacks,
            "plan_start_s": self.plan_start_s,
            "last_error": self.last_error,
        }))
    }
}

/// The real-time trim of plan set points `sp` at observation `obs`, from the measured
/// deviation of the plant's output from the demand: the battery's command is its measured power
/// plus that deviation plus a correction steering the SOC toward the plan's `soc_plan` at time
/// constant `tau_s`, within its power and SOC limits and charging from the plant's own
/// generation only. What the battery cannot absorb goes to the generation: a surplus is
/// curtailed from the measured generation; in a deficit the generators are sent what closes it,
/// at least the plan's set points; both shared by the availability `avail_kw` the planner's
/// models give from the measured weather.
fn trim(
    sp: &SetPoints,
    obs: &Observation,
    ctx: &RunContext,
    avail_kw: (f64, f64),
    soc_plan: f64,
    tau_s: f64,
) -> SetPoints {
    // With an interconnect limit the trim closes the gap to min(demand, limit in force).
    let demand = obs.target_kw(&ctx.plant).max(0.0);
    let g_meas = (obs.wind_kw + obs.solar_kw).max(0.0);
    let error = demand - (g_meas + obs.battery_kw);
    let (dis_max, chg_max, b_soc) = match &ctx.plant.battery {
        Some(b) => {
            let period_h = ctx.period_s.max(1e-9) / 3600.0;
            let room_dis = ((obs.soc - b.soc_min) * b.energy_kwh / period_h).max(0.0);
            let room_chg = ((b.soc_max - obs.soc) * b.energy_kwh
                / (period_h * b.roundtrip_efficiency.max(1e-9)))
            .max(0.0);
            (
                b.discharge_rate_kw.min(room_dis),
                b.charge_rate_kw.min(room_chg),
                (obs.soc - soc_plan) * b.energy_kwh / (tau_s / 3600.0),
            )
        }
        None => (0.0, 0.0, 0.0),
    };
    let b = (obs.battery_kw + error + b_soc).clamp(-chg_max.min(g_meas), dis_max.min(demand));
    let charge = (-b).max(0.0);
    // The generation the demand and the charge need, given the battery's discharge.
    let need = demand - b.max(0.0) + charge;
    // Wind and solar share the generation and the charge in proportion to their modelled
    // availability (not to their measured output, which a curtailment would lock).
    let ok = |x: f64| if x.is_finite() { x.max(0.0) } else { 0.0 };
    let (fw, fs) = (ok(avail_kw.0), ok(avail_kw.1));
    let w_share = if fw + fs > 0.0 {
        fw / (fw + fs)
    } else if g_meas > 0.0 {
        obs.wind_kw.max(0.0) / g_meas
    } else {
        0.5
    };
    let (cw, cs) = (charge * w_share, charge * (1.0 - w_share));
    let g = need.max(charge);
    let (mut gw, mut gs) = (g * w_share, g * (1.0 - w_share));
    if need > g_meas {
        // A deficit: at least the plan's set points, and a generator whose share exceeds what
        // the model gives it passes the rest to the other.
        gw = gw.max(sp.wind_to_load_kw + sp.wind_to_battery_kw);
        gs = gs.max(sp.solar_to_load_kw + sp.solar_to_battery_kw);
        let (xw, xs) = ((gw - fw).max(0.0), (gs - fs).max(0.0));
        gw = (gw + xs).min(ctx.plant.wind_rating_kw());
        gs = (gs + xw).min(ctx.plant.solar_rating_kw());
    }
    SetPoints {
        wind_to_load_kw: (gw - cw).max(0.0),
        solar_to_load_kw: (gs - cs).max(0.0),
        battery_to_load_kw: b.max(0.0),
        wind_to_battery_kw: cw,
        solar_to_battery_kw: cs,
    }
}
