//! Battery-mode selectors: which mode (charge, discharge, idle) FO should run in for the coming
//! period(s) — the paper's future work, as a MILP over a receding horizon and as a hysteresis
//! rule to compare it with.

pub use super::mode_params::{HYSTERESIS_RANGES, HysteresisParams, MILP_GROUPS, MilpParams};
use crate::error::{Error, Result};
use crate::forecast::Forecast;
use crate::supervisor::dispatch::lp::{BatteryLp, DispatchLp, LpBackend, ModeSpec, Weights};
use crate::supervisor::models::PlannerModels;
use crate::supervisor::{BatteryMode, Observation, PlanPoint, RunContext, Status};

/// One selection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Selection {
    /// The mode for the coming period.
    pub mode: BatteryMode,
    /// Why (a short label for the trace).
    pub reason: &'static str,
    /// `Fallback` when the MILP failed and the hysteresis rule decided.
    pub status: Status,
    /// Solver time, s (0 without a solve).
    pub solve_time_s: f64,
}

/// Chooses the battery mode from measurements and forecasts.
pub trait ModeSelector: Send {
    /// Short name (`milp`, `hysteresis`).
    fn name(&self) -> &'static str;
    /// Prepares for a run.
    fn reset(&mut self, ctx: &RunContext) -> Result<()>;
    /// The mode from `obs.t_s` on, given the mode in force (`current`) and when it began.
    fn select(
        &mut self,
        obs: &Observation,
        forecast: &dyn Forecast,
        current: BatteryMode,
        since_s: f64,
    ) -> Selection;
    /// The plan at `t_s` (planned output, SOC and forecast availability), for the trace.
    fn plan_point(&self, _t_s: f64) -> Option<PlanPoint> {
        None
    }
    /// How far ahead it reads the forecast, s (`None`: to the run's end).
    fn lookahead_s(&self) -> Option<f64> {
        None
    }
}

impl HysteresisParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<()> {
        let ranges = crate::limits::Ranges::of(&[("", HYSTERESIS_RANGES)]);
        crate::limits::check_serialized(&ranges, self, "").map_err(|e| prefix(e, "hysteresis"))
    }
}

/// The hysteresis rule: surplus or deficit of the available generation (the FO's own models at
/// the measured weather) against the measured demand, filtered, with a dead band, SOC limits and
/// a minimum dwell.
pub struct Hysteresis {
    p: HysteresisParams,
    models: Option<PlannerModels>,
    soc: (f64, f64),
    surplus_kw: Option<f64>,
    last_t_s: f64,
    /// Static export limit at the point of interconnection, kW (infinite without one; an
    /// observation's dynamic limit may lower it).
    limit_kw: f64,
}

impl Hysteresis {
    /// A selector with parameters `p`.
    pub fn new(p: HysteresisParams) -> Self {
        Hysteresis {
            p,
            models: None,
            soc: (0.0, 1.0),
            surplus_kw: None,
            last_t_s: 0.0,
            limit_kw: f64::INFINITY,
        }
    }

    /// The filtered surplus, updated with `obs`.
    fn surplus(&mut self, obs: &Observation) -> f64 {
        let wx = obs.weather;
        let (w, s) = self
            .models
            .as_mut()
            .map_or((0.0, 0.0), |m| m.available_kw(obs.t_s, &wx));
        // Generation the limit does not let out is surplus too (it can only be stored).
        let limit = self
            .limit_kw
            .min(obs.interconnect_limit_kw.unwrap_or(f64::INFINITY));
        let raw = w.max(0.0) + s.max(0.0) - obs.demand_kw.min(limit);
        let raw = if raw.is_finite() { raw } else { 0.0 };
        let x = match self.surplus_kw {
            None => raw,
            Some(prev) => {
                let dt = (obs.t_s - self.last_t_s).max(0.0);
                let a = if self.p.filter_s > 0.0 {
                    1.0 - (-dt / self.p.filter_s).exp()
                } else {
                    1.0
                };
                prev + a * (raw - prev)
            }
        };
        self.surplus_kw = Some(x);
        self.last_t_s = obs.t_s;
        x
    }
}

impl ModeSelector for Hysteresis {
    fn name(&self) -> &'static str {
        "hysteresis"
    }

    fn lookahead_s(&self) -> Option<f64> {
        // Measurements only.
        Some(0.0)
    }

    fn reset(&mut self, ctx: &RunContext) -> Result<()> {
        self.p.validate()?;
        self.models = Some(PlannerModels::new(
            ctx,
            crate::supervisor::models::default_solar_derate(),
            crate::supervisor::models::default_albedo(),
            self.p.wind_efficiency,
        ));
        self.soc = ctx
            .plant
            .battery
            .as_ref()
            .map_or((0.0, 1.0), |b| (b.soc_min, b.soc_max));
        self.surplus_kw = None;
        self.last_t_s = 0.0;
        self.limit_kw = ctx.plant.interconnect_limit_kw.unwrap_or(f64::INFINITY);
        Ok(())
    }

    fn select(
        &mut self,
        obs: &Observation,
        _forecast: &dyn Forecast,
        current: BatteryMode,
        since_s: f64,
    ) -> Selection {
        let x = self.surplus(obs);
        let (lo, hi) = self.soc;
        let m = self.p.soc_margin;
        let (want, reason) = if x > self.p.band_kw {
            if obs.soc < hi - m {
                (BatteryMode::Charging, "surplus")
            } else {
                (BatteryMode::Idle, "surplus, battery full")
            }
        } else if x < -self.p.band_kw {
            if obs.soc > lo + m {
                (BatteryMode::Discharging, "deficit")
            } else {
                (BatteryMode::Idle, "deficit, battery empty")
            }
        } else {
            (current, "dead band")
        };
        let (mode, reason) = if want != current && obs.t_s - since_s + 1e-9 < self.p.min_dwell_s {
            (current, "dwell")
        } else {
            (want, reason)
        };
        Selection {
            mode,
            reason,
            status: Status::Ok,
            solve_time_s: 0.0,
        }
    }
}

impl MilpParams {
    /// Checks ranges.
    pub fn validate(&self) -> Result<()> {
        let ranges = crate::limits::Ranges::of(super::mode_params::MILP_GROUPS);
        crate::limits::check_serialized(&ranges, self, "").map_err(|e| prefix(e, "milp"))?;
        // Each of these is a whole number of intervals; the counts, not the seconds, are used
        // from here on, so a value accepted as a multiple behaves as that multiple.
        let multiple = |key: &str, v: f64| -> Result<f64> {
            let k = (v / self.interval_s).round();
            if k < 1.0 || (k * self.interval_s - v).abs() > 1e-9 * v {
                return Err(Error::invalid(
                    key,
                    format!(
                        "{v} s is not a multiple of interval_s = {} s",
                        self.interval_s
                    ),
                ));
            }
            Ok(k)
        };
        let replan = multiple("milp.replan_every_s", self.replan_every_s)?;
        if let Some(far) = self.far_interval_s {
            multiple("milp.far_interval_s", far)?;
        }
        if let Some(near_s) = self.near_s
            && multiple("milp.near_s", near_s)? < replan
        {
            return Err(Error::invalid(
                "milp.near_s",
                format!(
                    "{near_s} s is shorter than replan_every_s = {} s, whose modes are used",
                    self.replan_every_s
                ),
            ));
        }
        if self.horizon_s < self.replan_every_s {
            return Err(Error::invalid(
                "milp.horizon_s",
                "shorter than replan_every_s",
            ));
        }
        Ok(())
    }

    /// Intervals between re-plans (after [`MilpParams::validate`]: a whole number).
    pub fn replan_intervals(&self) -> usize {
        // Saturating: validated to be a multiple of the interval, and at most 30 days of them.
        (self.replan_every_s / self.interval_s).round().max(1.0) as usize
    }

    /// Intervals planned with binary modes: `near_s`, by default the re-plan period plus the
    /// dwell.
    pub fn near_intervals(&self) -> usize {
        match self.near_s {
            Some(near_s) => (near_s / self.interval_s).round().max(1.0) as usize,
            None => self.replan_intervals().saturating_add(self.dwell_intervals),
        }
    }

    /// Intervals in one far period (by default the fewest that last 300 s).
    pub fn far_intervals(&self) -> usize {
        match self.far_interval_s {
            Some(far) => (far / self.interval_s).round().max(1.0) as usize,
            None => (300.0 / self.interval_s - 1e-9).ceil().max(1.0) as usize,
        }
    }

    /// The rules against the plant step `dt_s`: intervals no shorter than a step, and a
    /// horizon of at most [`MAX_MILP_INTERVALS`] intervals (two binaries each).
    pub fn validate_against(&self, dt_s: f64) -> Result<()> {
        if self.interval_s < dt_s {
            return Err(Error::invalid(
                "milp.interval_s",
                format!(
                    "{} s is shorter than the plant step dt_s = {dt_s} s",
                    self.interval_s
                ),
            ));
        }
        let n = self.horizon_s / self.interval_s;
        if n > MAX_MILP_INTERVALS as f64 {
            return Err(Error::invalid(
                "milp.horizon_s",
                format!(
                    "{} s of {} s intervals is {} intervals; the mode MILP allows at most \
                     {MAX_MILP_INTERVALS} (lengthen interval_s or shorten horizon_s)",
                    self.horizon_s,
                    self.interval_s,
                    crate::error::short(n.ceil())
                ),
            ));
        }
        Ok(())
    }
}

/// Most intervals of one mode-MILP horizon: each carries two binaries, and branch and bound
/// beyond a few thousand is no longer a receding-horizon controller.
pub const MAX_MILP_INTERVALS: usize = 2000;

/// Names a field of a sub-table (`milp.x`) the way the supervisor's table sees it.
fn prefix(mut e: Error, table: &str) -> Error {
    if let Some(f) = e.field.take() {
        e.field = Some(if f.starts_with(&format!("{table}.")) {
            f
        } else {
            format!("{table}.{f}")
        });
    }
    e
}

/// The MILP selector: a receding-horizon mode plan (see [`crate::supervisor::dispatch::lp`] with
/// [`ModeSpec`]), re-planned every `replan_every_s` from the measured SOC; a failed or timed-out
/// solve falls back to the hysteresis rule for that period (reported as `Fallback`).
pub struct Milp {
    p: MilpParams,
    models: Option<PlannerModels>,
    battery: Option<crate::plant::BatteryInfo>,
    /// Export limit at the point of interconnection, kW.
    limit_kw: Option<f64>,
    end_s: f64,
    /// Modes of the current plan per interval, and when it starts.
    plan: Vec<BatteryMode>,
    /// The plan's output, SOC and forecast availability per interval.
    points: Vec<PlanPoint>,
    plan_start_s: f64,
    next_replan_s: f64,
    fallback: Hysteresis,
    /// Failed solves so far.
    pub failures: u64,
    /// Why the last failed solve failed.
    pub last_error: Option<String>,
    /// Replaces HiGHS when set.
    lp_solver: Option<crate::supervisor::dispatch::lp::LpSolverFn>,
}

impl Milp {
    /// A selector with parameters `p`, falling back to `fallback`.
    pub fn new(p: MilpParams, fallback: HysteresisParams) -> Self {
        Milp {
            p,
            models: None,
            battery: None,
            limit_kw: None,
            end_s: 0.0,
            plan: Vec::new(),
            points: Vec::new(),
            plan_start_s: 0.0,
            next_replan_s: 0.0,
            fallback: Hysteresis::new(fallback),
            failures: 0,
            last_error: None,
            lp_solver: None,
        }
    }

    /// A selector whose MILPs `solver` solves instead of HiGHS (fault injection).
    pub fn with_lp_solver(
        p: MilpParams,
        fallback: HysteresisParams,
        solver: crate::supervisor::dispatch::lp::LpSolverFn,
    ) -> Self {
        let mut m = Milp::new(p, fallback);
        m.lp_solver = Some(solver);
        m
    }

    /// The MILP this selector solves at `t_s` with SOC `soc`, in mode `current` since `since_s`.
    pub fn problem(
        &mut self,
        t_s: f64,
        soc: f64,
        forecast: &dyn Forecast,
        current: BatteryMode,
        since_s: f64,
    ) -> Option<DispatchLp> {
        let b = self.battery.as_ref()?;
        let dt = self.p.interval_s;
        let n = (((self.end_s - t_s).min(self.p.horizon_s) / dt).ceil() as usize).max(1);
        let fine = self
            .models
            .as_mut()?
            .periods(t_s, n, dt, self.p.samples_per_interval, forecast);
        let lengths = self.lengths(n);
        let near = lengths
            .iter()
            .take_while(|&&l| l == 1)
            .count()
            .min(self.p.near_intervals());
        let periods = pool_periods(&fine, &lengths);
        let elapsed = ((t_s - since_s) / dt + 1e-9).floor().max(0.0) as usize;
        Some(DispatchLp {
            periods,
            dt_h: dt / 3600.0,
            lengths,
            // Target full: each kWh short of it at the horizon's end costs `stored_value_per_kwh`.
            battery: Some(BatteryLp::from_info(b, soc, b.soc_max)),
            weights: Weights {
                terminal_per_kwh: self.p.stored_value_per_kwh,
                ..self.p.weights
            },
            no_simultaneous: false,
            modes: Some(ModeSpec {
                previous: current,
                carry: self.p.dwell_intervals.saturating_sub(elapsed),
                dwell: self.p.dwell_intervals,
                switch_penalty: self.p.switch_penalty,
                mode_cost: self.p.mode_cost,
                mip_gap: self.p.mip_gap,
                // The near part's modes are decided; the far part's only value energy.
                binary_periods: near,
            }),
            limit_kw: self.limit_kw,
        })
    }
}

/// The mean forecast of each run of `lengths` consecutive periods of `fine` (the lowest limit).
fn pool_periods(
    fine: &[crate::supervisor::dispatch::lp::Period],
    lengths: &[u32],
) -> Vec<crate::supervisor::dispatch::lp::Period> {
    let mut at = 0;
    lengths
        .iter()
        .map(|&len| {
            let run = &fine[at..(at + len as usize).min(fine.len())];
            at += len as usize;
            let k = run.len().max(1) as f64;
            crate::supervisor::dispatch::lp::Period {
                demand_kw: run.iter().map(|p| p.demand_kw).sum::<f64>() / k,
                wind_kw: run.iter().map(|p| p.wind_kw).sum::<f64>() / k,
                solar_kw: run.iter().map(|p| p.solar_kw).sum::<f64>() / k,
                limit_kw: run.iter().map(|p| p.limit_kw).fold(f64::INFINITY, f64::min),
            }
        })
        .collect()
}

impl Milp {
    /// Period lengths in intervals for a horizon of `n` intervals: one each over `near_s`, then
    /// `far_interval_s` each (the last one shorter where the horizon ends).
    fn lengths(&self, n: usize) -> Vec<u32> {
        let near = self.p.near_intervals().min(n);
        let far = self.p.far_intervals();
        let mut out = vec![1u32; near];
        let mut left = n - near;
        while left > 0 {
            let len = far.min(left);
            out.push(len as u32);
            left -= len;
        }
        out
    }
}

impl ModeSelector for Milp {
    fn name(&self) -> &'static str {
        "milp"
    }

    fn lookahead_s(&self) -> Option<f64> {
        Some(self.p.horizon_s + self.p.interval_s)
    }

    fn plan_point(&self, t_s: f64) -> Option<PlanPoint> {
        if self.points.is_empty() {
            return None;
        }
        let k = (((t_s - self.plan_start_s) / self.p.interval_s) + 1e-9)
            .floor()
            .max(0.0) as usize;
        self.points.get(k.min(self.points.len() - 1)).copied()
    }

    fn reset(&mut self, ctx: &RunContext) -> Result<()> {
        self.p.validate()?;
        self.models = Some(PlannerModels::new(
            ctx,
            self.p.solar_derate,
            self.p.albedo,
            self.p.wind_efficiency,
        ));
        self.battery = ctx.plant.battery.clone();
        self.limit_kw = ctx.plant.interconnect_limit_kw;
        self.end_s = ctx.duration_s;
        self.plan.clear();
        self.points.clear();
        self.plan_start_s = 0.0;
        self.next_replan_s = 0.0;
        self.failures = 0;
        self.last_error = None;
        self.fallback.reset(ctx)
    }

    fn select(
        &mut self,
        obs: &Observation,
        forecast: &dyn Forecast,
        current: BatteryMode,
        since_s: f64,
    ) -> Selection {
        // The fallback's filter follows the measurements every period, so it is warm when needed.
        let rule = self.fallback.select(obs, forecast, current, since_s);
        if self.battery.is_none() {
            return Selection {
                mode: BatteryMode::Idle,
                reason: "no battery",
                ..rule
            };
        }
        let mut solve_time_s = 0.0;
        if self.plan.is_empty() || obs.t_s + 1e-9 >= self.next_replan_s {
            self.next_replan_s = obs.t_s + self.p.replan_intervals() as f64 * self.p.interval_s;
            let t = std::time::Instant::now();
            let lp = self.problem(obs.t_s, obs.soc, forecast, current, since_s);
            let avail: Vec<(f64, f64)> = lp.as_ref().map_or(Vec::new(), |lp| {
                lp.periods.iter().map(|p| (p.wind_kw, p.solar_kw)).collect()
            });
            let lengths: Vec<u32> = lp.as_ref().map_or(Vec::new(), |lp| {
                (0..lp.periods.len())
                    .map(|i| lp.lengths.get(i).copied().unwrap_or(1))
                    .collect()
            });
            let result = lp.ok_or_else(|| "no battery".to_string()).and_then(|lp| {
                match &self.lp_solver {
                    Some(f) => f(&lp, self.p.time_limit_s),
                    None => lp.solve(LpBackend::Highs, self.p.time_limit_s),
                }
                .and_then(|plan| {
                    if plan.is_sane(&lp) && plan.periods.iter().all(|p| p.mode.is_some()) {
                        Ok(plan)
                    } else {
                        Err(crate::supervisor::dispatch::lp::LpError::Solver(
                            "the solver returned a plan with missing or non-finite values".into(),
                        ))
                    }
                })
                .map_err(|e| e.to_string())
            });
            solve_time_s = t.elapsed().as_secs_f64();
            match result {
                Ok(plan)
                    if plan.status == crate::supervisor::dispatch::lp::LpStatus::Optimal
                        || plan.status == crate::supervisor::dispatch::lp::LpStatus::GapLimit =>
                {
                    // One entry per interval: a far period repeats over its intervals.
                    let cap = self.battery.as_ref().map_or(1.0, |b| b.energy_kwh);
                    self.plan.clear();
                    self.points.clear();
                    for ((p, a), &len) in plan.periods.iter().zip(&avail).zip(&lengths) {
                        for _ in 0..len {
                            self.plan.push(p.mode.unwrap_or(BatteryMode::Idle));
                            self.points.push(PlanPoint {
                                plant_kw: p.plant_kw(),
                                soc: p.energy_kwh / cap,
                                wind_available_kw: a.0,
                                solar_available_kw: a.1,
                            });
                        }
                    }
                    self.plan_start_s = obs.t_s;
                }
                other => {
                    self.failures += 1;
                    self.last_error = Some(match other {
                        Ok(_) => format!(
                            "t = {} s: the node limit ({}) or the time limit ({} s) was reached",
                            obs.t_s,
                            crate::supervisor::dispatch::lp::MIP_MAX_NODES,
                            self.p.time_limit_s
                        ),
                        Err(e) => format!("t = {} s: {e}", obs.t_s),
                    });
                    // The rule decides this period; the next selection re-plans (plan empty).
                    self.plan.clear();
                    self.points.clear();
                    self.plan_start_s = obs.t_s;
                    return Selection {
                        status: Status::Fallback,
                        reason: "fallback: hysteresis",
                        solve_time_s,
                        ..rule
                    };
                }
            }
        }
        if self.plan.is_empty() {
            return Selection {
                status: Status::Fallback,
                reason: "fallback: hysteresis",
                ..rule
            };
        }
        let k = (((obs.t_s - self.plan_start_s) / self.p.interval_s) + 1e-9)
            .floor()
            .max(0.0) as usize;
        let mode = self.plan[k.min(self.plan.len() - 1)];
        let reason = if mode == current {
            "milp: hold"
        } else {
            "milp: switch"
        };
        Selection {
            mode,
            reason,
            status: Status::Ok,
            solve_time_s,
        }
    }
}
