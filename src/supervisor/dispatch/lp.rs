//! The dispatch LP/MILP over a horizon of periods, built with good_lp and solved with HiGHS (or,
//! for cross-checks, good_lp's pure-Rust `microlp`).
//!
//! Per period `p` (average powers in kW over its length, `dt_h` hours unless `lengths` says):
//! `wl + sl + bl + short - surplus = demand`, `wl + wb + wc = wind`, `sl + sb + sc = solar`
//! (with an interconnect limit: `min(demand, limit)` and `wl + sl + bl <= limit`)
//! (`wc, sc` curtailment), charge `wb + sb <= charge_max`, discharge `bl <= discharge_max`, and
//! the battery's energy `E(p+1) = E(p) + dt_h (eta_c (wb + sb) - bl / eta_d)` within
//! `[E_min, E_max]`, with a soft terminal target `E(P) + deficit >= E_target`. Minimised:
//! `dt_h * sum(w_track (short + surplus) + w_throughput (wb + sb + bl) + w_curtail (wc + sc))
//! + w_terminal deficit`. With `no_simultaneous`, a binary per period forbids charging and
//! discharging in the same period (`wb + sb <= charge_max z`, `bl <= discharge_max (1 - z)`).
//!
//! With [`ModeSpec`] (the mode selector's MILP) each period gets two binaries, charge `c` and
//! discharge `d` with `c + d <= 1` (neither = idle): `wb + sb <= charge_max c`, `bl <=
//! discharge_max d` (big-M with the power limits as M), a start indicator per mode (charge,
//! discharge, idle `1 - c - d`) `y(p) >= m(p) - m(p-1)` priced at `switch_penalty` (the mode
//! before the horizon given; every switch starts one mode), a small `mode_cost` on `c + d` so a
//! period without battery flow is idle, minimum dwell — a mode entered at `p` stays on for
//! `dwell` periods: `sum(y(q), q in p-dwell+1..=p) <= m(p)` — and the first `carry` periods held
//! in the current mode (the part of its dwell still owed from before the horizon). The mode MILP
//! pools wind and solar into one generation (exact: they cost the same), may have periods of
//! several base periods (`lengths`; dwell and carry count base periods) and relaxes the modes
//! beyond `binary_periods` to [0, 1]; every column is bounded, and HiGHS starts from holding the
//! mode in force.
//!
//! HiGHS runs with one thread ([`HIGHS_THREADS`]) for the whole process: it fixes its thread
//! count at the first solve, and one thread is deterministic. A MILP also stops at
//! [`MIP_MAX_NODES`] branch-and-bound nodes: a work limit that gives the same incumbent on any
//! machine and load, where the wall-clock `time_limit_s` (kept as a safety net) would not — a
//! benchmark run on a loaded machine once gave the mode selector other results in 4 of 72 runs.
//! Its output is silent unless [`set_verbose`] was called.

pub use super::Weights;
use crate::supervisor::BatteryMode;
use good_lp::{
    Expression, ProblemVariables, ResolutionError, Solution, SolutionStatus, SolverModel, Variable,
    variable,
};
use std::sync::atomic::{AtomicBool, Ordering};

/// Threads HiGHS uses, for every solve of the process.
pub const HIGHS_THREADS: u32 = 1;
/// Branch-and-bound nodes a MILP solve may explore (the deterministic work limit).
pub const MIP_MAX_NODES: i32 = 2000;

static VERBOSE: AtomicBool = AtomicBool::new(false);

/// Makes HiGHS print its log (the CLI's `--verbose`).
pub fn set_verbose(on: bool) {
    VERBOSE.store(on, Ordering::Relaxed);
}

/// One period's forecast.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Period {
    /// Demand, kW.
    pub demand_kw: f64,
    /// Available wind power, kW.
    pub wind_kw: f64,
    /// Available solar power, kW.
    pub solar_kw: f64,
    /// The lowest dynamic export limit over the period, kW (`+inf`: none; the problem's
    /// static `limit_kw` applies regardless).
    pub limit_kw: f64,
}

/// The battery as the planner models it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatteryLp {
    /// Energy at the start of the horizon, kWh.
    pub e0_kwh: f64,
    /// Lowest energy, kWh.
    pub e_min_kwh: f64,
    /// Highest energy, kWh.
    pub e_max_kwh: f64,
    /// Charge power limit, kW.
    pub charge_kw: f64,
    /// Discharge power limit, kW.
    pub discharge_kw: f64,
    /// Energy stored per kWh charged.
    pub eta_c: f64,
    /// kWh delivered per kWh of stored energy.
    pub eta_d: f64,
    /// Terminal energy target, kWh.
    pub e_target_kwh: f64,
}

impl BatteryLp {
    /// The planner's model of battery `b` at `soc` with terminal target `target_soc` (both
    /// clamped to its limits): the round-trip efficiency on the way in, none on the way out.
    pub fn from_info(b: &crate::plant::BatteryInfo, soc: f64, target_soc: f64) -> Self {
        let c = b.energy_kwh;
        BatteryLp {
            e0_kwh: soc.clamp(b.soc_min, b.soc_max) * c,
            e_min_kwh: b.soc_min * c,
            e_max_kwh: b.soc_max * c,
            charge_kw: b.charge_rate_kw,
            discharge_kw: b.discharge_rate_kw,
            eta_c: b.roundtrip_efficiency,
            eta_d: 1.0,
            e_target_kwh: target_soc.clamp(b.soc_min, b.soc_max) * c,
        }
    }
}

/// A dispatch problem.
#[derive(Debug, Clone, PartialEq)]
pub struct DispatchLp {
    /// Periods.
    pub periods: Vec<Period>,
    /// Length of one base period, h.
    pub dt_h: f64,
    /// Each period's length in base periods (empty: every period is one base period). A
    /// non-uniform horizon (short periods near, long ones far) keeps a long look-ahead with few
    /// variables; the mode selector's dwell and carry count base periods.
    pub lengths: Vec<u32>,
    /// Battery, if any.
    pub battery: Option<BatteryLp>,
    /// Weights.
    pub weights: Weights,
    /// One binary per period against simultaneous charge and discharge.
    pub no_simultaneous: bool,
    /// Battery modes as binaries (the mode selector's MILP); supersedes `no_simultaneous`.
    pub modes: Option<ModeSpec>,
    /// Export limit at the point of interconnection, kW: `wl + sl + bl <= limit` per period,
    /// and the demand tracked is `min(demand, limit)`.
    pub limit_kw: Option<f64>,
}

/// The mode-selection part of the MILP.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ModeSpec {
    /// The mode in force before the first period.
    pub previous: BatteryMode,
    /// Periods at the start that must stay in `previous` (dwell still owed).
    pub carry: usize,
    /// Minimum periods a mode lasts once entered (1 = no constraint).
    pub dwell: usize,
    /// Cost of one change of the charge or discharge binary, per change (objective units, as
    /// the per-kWh weights times kWh).
    pub switch_penalty: f64,
    /// Cost per period of being in a non-idle mode (breaks ties towards idle).
    pub mode_cost: f64,
    /// Relative MIP gap at which HiGHS may stop (only the first periods' modes are used).
    pub mip_gap: f64,
    /// Periods whose modes are binary (`usize::MAX`: all); later periods' mode variables are
    /// relaxed to [0, 1], so the far horizon values stored energy without branching on modes
    /// no re-plan will use.
    pub binary_periods: usize,
}

/// One period of a plan, kW.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PlanPeriod {
    /// Wind to load.
    pub wind_to_load_kw: f64,
    /// Solar to load.
    pub solar_to_load_kw: f64,
    /// Battery to load.
    pub battery_to_load_kw: f64,
    /// Wind to battery.
    pub wind_to_battery_kw: f64,
    /// Solar to battery.
    pub solar_to_battery_kw: f64,
    /// Wind curtailed.
    pub wind_curtail_kw: f64,
    /// Solar curtailed.
    pub solar_curtail_kw: f64,
    /// Shortfall slack.
    pub shortfall_kw: f64,
    /// Surplus slack.
    pub surplus_kw: f64,
    /// Battery energy at the period's start, kWh.
    pub energy_kwh: f64,
    /// The period's battery mode, when modes were planned.
    pub mode: Option<BatteryMode>,
}

impl PlanPeriod {
    /// Planned plant output, kW.
    pub fn plant_kw(&self) -> f64 {
        self.wind_to_load_kw + self.solar_to_load_kw + self.battery_to_load_kw
    }
}

/// How the solve ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LpStatus {
    /// Proven optimal.
    Optimal,
    /// A feasible point when the time limit stopped the solver.
    TimeLimit,
    /// Stopped at the MIP gap tolerance.
    GapLimit,
}

/// A solved plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Periods.
    pub periods: Vec<PlanPeriod>,
    /// Objective value.
    pub objective: f64,
    /// Status.
    pub status: LpStatus,
    /// Solver wall time, s.
    pub solve_time_s: f64,
}

/// A replacement for [`DispatchLp::solve`] (fault-injection tests, other solvers): problem
/// and time limit in, plan or error out.
pub type LpSolverFn =
    std::sync::Arc<dyn Fn(&DispatchLp, f64) -> Result<Plan, LpError> + Send + Sync>;

impl Plan {
    /// Whether the plan has one finite period per period of `problem` (a solver that reports
    /// success with garbage fails this).
    pub fn is_sane(&self, problem: &DispatchLp) -> bool {
        self.periods.len() == problem.periods.len()
            && self.periods.iter().all(|p| {
                [
                    p.wind_to_load_kw,
                    p.solar_to_load_kw,
                    p.battery_to_load_kw,
                    p.wind_to_battery_kw,
                    p.solar_to_battery_kw,
                    p.energy_kwh,
                ]
                .iter()
                .all(|v| v.is_finite() && *v >= -1e-6)
            })
    }
}

/// Which LP solver to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LpBackend {
    /// HiGHS (compiled from source by the highs-sys crate).
    Highs,
    /// good_lp's pure-Rust simplex (small problems and cross-checks).
    Microlp,
}

/// Why a solve failed.
#[derive(Debug, Clone, PartialEq)]
pub enum LpError {
    /// No feasible plan.
    Infeasible,
    /// The objective is unbounded (a modelling bug).
    Unbounded,
    /// The solver failed.
    Solver(String),
    /// A forecast or limit was not a finite number (checked before calling the solver, which
    /// would otherwise be handed NaN bounds).
    BadInput(String),
}

impl std::fmt::Display for LpError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LpError::Infeasible => write!(f, "infeasible"),
            LpError::Unbounded => write!(f, "unbounded"),
            LpError::Solver(m) => write!(f, "solver error: {m}"),
            LpError::BadInput(m) => write!(f, "bad input: {m}"),
        }
    }
}

/// One period's variables. With pooled generation (the mode MILP) the wind variables carry wind
/// and solar together and the solar ones are absent.
struct Vars {
    wl: Variable,
    sl: Option<Variable>,
    bl: Variable,
    wb: Variable,
    sb: Option<Variable>,
    wc: Variable,
    sc: Option<Variable>,
    short: Variable,
    surplus: Variable,
    z: Option<Variable>,
    /// Charge and discharge mode binaries.
    cd: Option<(Variable, Variable)>,
}

impl DispatchLp {
    /// Length of period `i`, h.
    pub fn period_h(&self, i: usize) -> f64 {
        self.dt_h * f64::from(self.lengths.get(i).copied().unwrap_or(1))
    }

    /// Where each period starts, in base periods from the horizon's start.
    pub fn starts(&self) -> Vec<u64> {
        let mut at = 0u64;
        (0..self.periods.len())
            .map(|i| {
                let s = at;
                at += u64::from(self.lengths.get(i).copied().unwrap_or(1));
                s
            })
            .collect()
    }

    fn check(&self) -> Result<(), LpError> {
        if self.periods.is_empty() {
            return Err(LpError::BadInput("no periods".into()));
        }
        if !(self.dt_h.is_finite() && self.dt_h > 0.0) {
            return Err(LpError::BadInput(format!("period length {} h", self.dt_h)));
        }
        if !self.lengths.is_empty()
            && (self.lengths.len() != self.periods.len() || self.lengths.contains(&0))
        {
            return Err(LpError::BadInput(format!(
                "{} period lengths for {} periods (each at least 1)",
                self.lengths.len(),
                self.periods.len()
            )));
        }
        for (i, p) in self.periods.iter().enumerate() {
            for (n, v) in [
                ("demand_kw", p.demand_kw),
                ("wind_kw", p.wind_kw),
                ("solar_kw", p.solar_kw),
            ] {
                if !v.is_finite() {
                    return Err(LpError::BadInput(format!("period {i}: {n} = {v}")));
                }
            }
        }
        if let Some(b) = self.battery {
            let all = [
                b.e0_kwh,
                b.e_min_kwh,
                b.e_max_kwh,
                b.charge_kw,
                b.discharge_kw,
                b.eta_c,
                b.eta_d,
                b.e_target_kwh,
            ];
            if all.iter().any(|v| !v.is_finite()) || b.eta_d <= 0.0 || b.e_min_kwh > b.e_max_kwh {
                return Err(LpError::BadInput(format!("battery {b:?}")));
            }
        }
        Ok(())
    }

    /// Solves the problem with `backend` (time limit in s for HiGHS).
    pub fn solve(&self, backend: LpBackend, time_limit_s: f64) -> Result<Plan, LpError> {
        let t0 = std::time::Instant::now();
        self.check()?;
        let mut vars = ProblemVariables::new();
        let b = self.battery;
        let (cmax, dmax) = b.map_or((0.0, 0.0), |b| {
            (b.charge_kw.max(0.0), b.discharge_kw.max(0.0))
        });
        // Wind and solar cost the same everywhere, so the mode MILP pools them: an exact
        // projection (any pooled flow splits back into feasible wind and solar flows of the same
        // cost) with a third fewer variables and rows. The dispatch LP keeps them apart, since
        // its supervisor sends each its own set point.
        let pooled = self.modes.is_some();
        let mut pv = Vec::with_capacity(self.periods.len());
        for p in &self.periods {
            let (wa, sa) = if pooled {
                (p.wind_kw.max(0.0) + p.solar_kw.max(0.0), 0.0)
            } else {
                (p.wind_kw.max(0.0), p.solar_kw.max(0.0))
            };
            // The shortfall is at most the tracked demand.
            let tracked = p
                .demand_kw
                .min(self.limit_kw.unwrap_or(f64::INFINITY))
                .min(p.limit_kw);
            let slack_max = (tracked.max(0.0),);
            // The columns in the first version's order: the dispatch LP has alternative optima
            // (which of wind or solar to curtail), and HiGHS' choice among them follows it.
            let mut add = |max: f64| vars.add(variable().min(0.0).max(max));
            let solar =
                |add: &mut dyn FnMut(f64) -> Variable, max: f64| (!pooled).then(|| add(max));
            pv.push(Vars {
                wl: add(wa),
                sl: solar(&mut add, sa),
                bl: add(dmax),
                wb: add(wa.min(cmax)),
                sb: solar(&mut add, sa.min(cmax)),
                wc: add(wa),
                sc: solar(&mut add, sa),
                short: vars.add(variable().min(0.0).max(if pooled {
                    slack_max.0
                } else {
                    f64::INFINITY
                })),
                surplus: vars.add(variable().min(0.0).max(if pooled {
                    // A negative target must be met by surplus alone.
                    wa + sa + dmax + (-tracked).max(0.0)
                } else {
                    f64::INFINITY
                })),
                z: (self.no_simultaneous && self.modes.is_none() && b.is_some())
                    .then(|| vars.add(variable().binary())),
                cd: self.modes.filter(|_| b.is_some()).map(|m| {
                    // Beyond `binary_periods` the modes are relaxed to [0, 1].
                    if pv.len() < m.binary_periods {
                        (vars.add(variable().binary()), vars.add(variable().binary()))
                    } else {
                        (
                            vars.add(variable().min(0.0).max(1.0)),
                            vars.add(variable().min(0.0).max(1.0)),
                        )
                    }
                }),
            });
        }
        // Energy states at period starts and the end, and the terminal deficit.
        let energy: Vec<Variable> = match b {
            Some(b) => (0..=self.periods.len())
                .map(|i| {
                    if i == 0 {
                        vars.add(variable().min(b.e0_kwh).max(b.e0_kwh))
                    } else {
                        vars.add(variable().min(b.e_min_kwh).max(b.e_max_kwh))
                    }
                })
                .collect(),
            None => Vec::new(),
        };
        // In the mode MILP every column is bounded (slacks by what they can at most measure, with
        // no effect on any plan): HiGHS computes the analytic centre of the LP at every root,
        // and on an unbounded polyhedron IPX spent its 200 iterations looking for one.
        let deficit = vars.add(variable().min(0.0).max(match (pooled, b) {
            (true, Some(b)) => (b.e_target_kwh - b.e_min_kwh).max(0.0),
            _ => f64::INFINITY,
        }));
        let w = self.weights;
        let mut obj = Expression::from(0.0);
        for (i, v) in pv.iter().enumerate() {
            let h = self.period_h(i);
            obj += (w.track_per_kwh * h) * (v.short + v.surplus);
            obj += (w.throughput_per_kwh * h) * (v.wb + opt(v.sb) + v.bl);
            obj += (w.curtail_per_kwh * h) * (v.wc + opt(v.sc));
        }
        obj += w.terminal_per_kwh * deficit;
        let mut constraints = Vec::with_capacity(self.periods.len() * 6 + 2);
        for (i, (p, v)) in self.periods.iter().zip(&pv).enumerate() {
            let h = self.period_h(i);
            let limit = self.limit_kw.unwrap_or(f64::INFINITY).min(p.limit_kw);
            let target = p.demand_kw.min(limit);
            let out = v.wl + opt(v.sl) + v.bl;
            constraints.push((out.clone() + v.short - v.surplus).eq(target));
            if limit.is_finite() {
                constraints.push(out.leq(limit));
            }
            let charge = v.wb + opt(v.sb);
            if pooled {
                constraints.push((v.wl + v.wb + v.wc).eq(p.wind_kw.max(0.0) + p.solar_kw.max(0.0)));
            } else {
                constraints.push((v.wl + v.wb + v.wc).eq(p.wind_kw.max(0.0)));
                constraints.push((opt(v.sl) + opt(v.sb) + opt(v.sc)).eq(p.solar_kw.max(0.0)));
            }
            if let Some(bb) = b {
                constraints.push(charge.clone().leq(cmax));
                constraints.push(
                    (energy[i + 1] - energy[i] - (bb.eta_c * h) * charge.clone()
                        + (h / bb.eta_d) * v.bl)
                        .eq(0.0),
                );
                if let Some(z) = v.z {
                    constraints.push((charge - cmax * z).leq(0.0));
                    constraints.push((v.bl + dmax * z).leq(dmax));
                }
            } else {
                constraints.push((charge + v.bl).eq(0.0));
            }
        }
        if let Some(bb) = b {
            constraints.push((energy[self.periods.len()] + deficit).geq(bb.e_target_kwh));
        }
        if let (Some(m), Some(_)) = (self.modes, b) {
            add_modes(
                &mut vars,
                &pv,
                &m,
                (&self.starts(), &self.lengths),
                (cmax, dmax),
                &mut obj,
                &mut constraints,
            );
        }
        let mip = self.no_simultaneous || self.modes.is_some();
        let unsolved = vars.minimise(obj.clone());
        let map_err = |e: ResolutionError| match e {
            ResolutionError::Infeasible => LpError::Infeasible,
            ResolutionError::Unbounded => LpError::Unbounded,
            other => LpError::Solver(other.to_string()),
        };
        let (periods, objective, status) = match backend {
            LpBackend::Highs => {
                let verbose = VERBOSE.load(Ordering::Relaxed);
                let mut m = unsolved
                    .using(good_lp::solvers::highs::highs)
                    .set_threads(HIGHS_THREADS)
                    .set_time_limit(time_limit_s)
                    .set_option("output_flag", verbose)
                    .set_option("random_seed", 1);
                if mip {
                    m = m
                        .set_option("mip_rel_gap", self.modes.map_or(1e-6, |s| s.mip_gap))
                        .set_option("mip_max_nodes", MIP_MAX_NODES);
                }
                if self.modes.is_some() {
                    // Measured on the mode MILP (a few dozen binaries, solved at the root or in
                    // a few nodes): presolve, the feasibility jump and the sub-MIP heuristics
                    // (RINS, RENS, root reduced cost) cost more than the solve they speed up
                    // (README, Performance, round 2).
                    for opt in [
                        "mip_heuristic_run_feasibility_jump",
                        "mip_heuristic_run_rins",
                        "mip_heuristic_run_rens",
                        "mip_heuristic_run_root_reduced_cost",
                    ] {
                        m = m.set_option(opt, false);
                    }
                    m = m.set_option("presolve", "off");
                    if let Some(spec) = self.modes {
                        // Start from holding the mode in force over the whole horizon: always
                        // feasible (it keeps the carry and any dwell), and what most re-plans
                        // decide. HiGHS completes it with one LP, and when the root's bound meets
                        // it the solve ends there.
                        use good_lp::WithInitialSolution;
                        let (x, y) = match spec.previous {
                            BatteryMode::Charging => (1.0, 0.0),
                            BatteryMode::Discharging => (0.0, 1.0),
                            BatteryMode::Idle => (0.0, 0.0),
                        };
                        let start: Vec<(Variable, f64)> = pv
                            .iter()
                            .filter_map(|v| v.cd)
                            .flat_map(|(c, d)| [(c, x), (d, y)])
                            .collect();
                        m = m.with_initial_solution(start);
                    }
                }
                m.set_verbose(verbose);
                for c in constraints {
                    m.add_constraint(c);
                }
                let sol = m.solve().map_err(map_err)?;
                extract(&sol, &pv, &self.periods, &energy, &obj)
            }
            LpBackend::Microlp => {
                let mut m = unsolved.using(good_lp::solvers::microlp::microlp);
                for c in constraints {
                    m.add_constraint(c);
                }
                let sol = m.solve().map_err(map_err)?;
                extract(&sol, &pv, &self.periods, &energy, &obj)
            }
        };
        Ok(Plan {
            periods,
            objective,
            status,
            solve_time_s: t0.elapsed().as_secs_f64(),
        })
    }
}

/// Adds the mode binaries' coupling, switching, dwell and carry constraints (see the module).
/// Dwell uses the start-up formulation of minimum up times (Rajan & Takriti 2005): a start
/// variable `y(m, p) >= m(p) - m(p-1)` per mode, and `sum(y(m, q)) <= m(p)` over the periods `q`
/// that start less than `dwell` base periods before `p` does (on a uniform horizon `q in
/// p-dwell+1..=p`), whose LP relaxation is much tighter than pairwise "stay on" rows; a switch
/// starts exactly one mode, so the switching cost is `switch_penalty * sum(y)`. `starts` and
/// `lengths` place the periods in base periods (`lengths` empty: one each).
fn add_modes(
    vars: &mut ProblemVariables,
    pv: &[Vars],
    m: &ModeSpec,
    (starts, lengths): (&[u64], &[u32]),
    (cmax, dmax): (f64, f64),
    obj: &mut Expression,
    constraints: &mut Vec<good_lp::Constraint>,
) {
    let prev_ind = match m.previous {
        BatteryMode::Charging => [1.0, 0.0, 0.0],
        BatteryMode::Discharging => [0.0, 1.0, 0.0],
        BatteryMode::Idle => [0.0, 0.0, 1.0],
    };
    let cd: Vec<(Variable, Variable)> = pv.iter().filter_map(|v| v.cd).collect();
    let n = cd.len();
    // Indicator of mode k (0 charge, 1 discharge, 2 idle) at period p.
    let ind = |k: usize, p: usize| -> Expression {
        match k {
            0 => Expression::from(cd[p].0),
            1 => Expression::from(cd[p].1),
            _ => 1.0 - cd[p].0 - cd[p].1,
        }
    };
    for (i, (v, &(c, d))) in pv.iter().zip(&cd).enumerate() {
        let charge = v.wb + opt(v.sb);
        constraints.push((charge - cmax * c).leq(0.0));
        constraints.push((v.bl - dmax * d).leq(0.0));
        constraints.push((c + d).leq(1.0));
        let len = f64::from(lengths.get(i).copied().unwrap_or(1));
        *obj += (m.mode_cost * len) * (c + d);
    }
    let dwell = m.dwell.max(1) as u64;
    for (k, &was) in prev_ind.iter().enumerate() {
        let ys: Vec<Variable> = (0..n)
            .map(|_| vars.add(variable().min(0.0).max(1.0)))
            .collect();
        // The first period that starts within `dwell` base periods of period p's start.
        let mut first = 0;
        for p in 0..n {
            let before = if p == 0 {
                Expression::from(was)
            } else {
                ind(k, p - 1)
            };
            constraints.push((ys[p] - ind(k, p) + before).geq(0.0));
            *obj += m.switch_penalty * ys[p];
            if dwell > 1 {
                while starts[first] + dwell <= starts[p] {
                    first += 1;
                }
                let recent: Expression = ys[first..=p].iter().copied().sum();
                constraints.push((recent - ind(k, p)).leq(0.0));
            }
        }
    }
    let held = prev_ind.iter().position(|&x| x == 1.0).unwrap_or(2);
    let carry = m.carry as u64;
    for p in (0..n).take_while(|&p| starts[p] < carry) {
        constraints.push(ind(held, p).geq(1.0));
    }
}

/// A variable that may be absent (pooled solar) as an expression: itself, or 0.
fn opt(x: Option<Variable>) -> Expression {
    x.map_or_else(|| Expression::from(0.0), Expression::from)
}

fn extract<S: Solution>(
    sol: &S,
    pv: &[Vars],
    forecast: &[Period],
    energy: &[Variable],
    obj: &Expression,
) -> (Vec<PlanPeriod>, f64, LpStatus) {
    let status = match sol.status() {
        SolutionStatus::Optimal => LpStatus::Optimal,
        SolutionStatus::TimeLimit => LpStatus::TimeLimit,
        SolutionStatus::GapLimit => LpStatus::GapLimit,
    };
    let val = |v: Variable| sol.value(v);
    let periods = pv
        .iter()
        .zip(forecast)
        .enumerate()
        .map(|(i, (v, p))| {
            // Pooled generation splits back in proportion to the two availabilities.
            let (wa, sa) = (p.wind_kw.max(0.0), p.solar_kw.max(0.0));
            let wind_share = if wa + sa > 0.0 { wa / (wa + sa) } else { 1.0 };
            let split = |w: Variable, s: Option<Variable>| match s {
                Some(s) => (val(w).max(0.0), val(s).max(0.0)),
                None => {
                    let x = val(w).max(0.0);
                    (x * wind_share, x * (1.0 - wind_share))
                }
            };
            let (wl, sl) = split(v.wl, v.sl);
            let (wb, sb) = split(v.wb, v.sb);
            let (wc, sc) = split(v.wc, v.sc);
            PlanPeriod {
                wind_to_load_kw: wl,
                solar_to_load_kw: sl,
                battery_to_load_kw: val(v.bl).max(0.0),
                wind_to_battery_kw: wb,
                solar_to_battery_kw: sb,
                wind_curtail_kw: wc,
                solar_curtail_kw: sc,
                shortfall_kw: val(v.short).max(0.0),
                surplus_kw: val(v.surplus).max(0.0),
                energy_kwh: energy.get(i).map_or(0.0, |e| val(*e)),
                mode: v.cd.map(|(c, d)| {
                    if val(c) > 0.5 {
                        BatteryMode::Charging
                    } else if val(d) > 0.5 {
                        BatteryMode::Discharging
                    } else {
                        BatteryMode::Idle
                    }
                }),
            }
        })
        .collect();
    (periods, obj.eval_with(sol), status)
}
