//! `fo_switching`: FO whose battery mode follows a mode selector ([`mode`]) — the paper's
//! future work. Every `select_every_s` the selector names the mode; FO's cost and equality
//! constraints follow it with a bumpless switch: the path the new mode forbids is driven to zero
//! through its CBF equality (FO runs in `idle`, both battery equalities, until that path is below
//! `switch_threshold_kw`), then its last residue is zeroed and the new mode starts from there.
//! So the charging and the battery-to-load set points are never positive together. The trace
//! shows the selected mode and the reason of each selection (`mode_reason`).

mod kind;
pub mod mode;
mod mode_params;
mod params;

pub use kind::{KIND, MILP_INTERVAL_WORK};
pub use params::{FoSwitchingParams, SelectorKind};

use crate::error::{Error, Result};
use crate::forecast::Forecast;
use crate::supervisor::fo::{Fo, FoMode, FoParams};
use crate::supervisor::{BatteryMode, Decision, Observation, RunContext, Status, Supervisor};
use mode::{Hysteresis, Milp, ModeSelector};

impl FoSwitchingParams {
    /// Checks ranges; field names relative to the table.
    pub fn validate(&self) -> Result<()> {
        crate::limits::check_serialized(&KIND.table_ranges(), self, "")?;
        self.milp.validate()?;
        self.hysteresis.validate()
    }

    fn qb(&self, mode: FoMode) -> f64 {
        match mode {
            FoMode::Charging => self.qb_charging,
            FoMode::Discharging => self.qb_discharging,
            FoMode::Idle => 0.0,
        }
    }

    /// The FO parameters in `mode`.
    pub fn fo_params(&self, mode: FoMode) -> FoParams {
        FoParams {
            mode,
            qb: self.qb(mode),
            u0_kw: None,
            gains: self.gains.clone(),
        }
    }
}

/// "Since" time of the initial state, s: long enough ago that no dwell is owed.
const NO_DWELL_OWED_S: f64 = -1e9;

/// The `fo_switching` supervisor.
pub struct FoSwitching {
    name: String,
    p: FoSwitchingParams,
    fo: Fo,
    selector: Box<dyn ModeSelector>,
    select_every_s: f64,
    next_select_s: f64,
    /// Whether `reset` has given it a plant (a step before is an error).
    ready: bool,
    selected: BatteryMode,
    since_s: f64,
    reason: &'static str,
    switches: u64,
    fallbacks: u64,
}

impl FoSwitching {
    /// A supervisor called `name`.
    pub fn new(name: &str, p: FoSwitchingParams) -> Self {
        let selector: Box<dyn ModeSelector> = match p.selector {
            SelectorKind::Milp => Box::new(Milp::new(p.milp, p.hysteresis)),
            SelectorKind::Hysteresis => Box::new(Hysteresis::new(p.hysteresis)),
        };
        FoSwitching {
            name: name.to_string(),
            fo: Fo::new(name, p.fo_params(FoMode::Idle)),
            selector,
            select_every_s: 60.0,
            next_select_s: 0.0,
            ready: false,
            selected: BatteryMode::Idle,
            since_s: NO_DWELL_OWED_S,
            reason: "",
            switches: 0,
            fallbacks: 0,
            p,
        }
    }

    /// A supervisor driven by `selector` instead of the one its parameters name (custom or
    /// fault-injecting selectors).
    pub fn with_selector(
        name: &str,
        p: FoSwitchingParams,
        selector: Box<dyn ModeSelector>,
    ) -> Self {
        let mut s = FoSwitching::new(name, p);
        s.selector = selector;
        s
    }

    /// The FO mode to run now towards the selected mode (idle while the outgoing path decays).
    fn effective_mode(&mut self) -> (FoMode, bool) {
        let target = FoMode::from_battery_mode(self.selected);
        let u = self.fo.u();
        let thr = self.p.switch_threshold_kw;
        let charge_path = u[3] + u[4];
        let discharge_path = u[2];
        match target {
            FoMode::Charging if discharge_path > thr => (FoMode::Idle, true),
            FoMode::Discharging if charge_path > thr => (FoMode::Idle, true),
            _ => {
                // The residue below the threshold of the path the mode forbids is cleared.
                match target {
                    FoMode::Charging => self.fo.zero_battery_path(false),
                    FoMode::Discharging => self.fo.zero_battery_path(true),
                    FoMode::Idle => {}
                }
                (target, false)
            }
        }
    }
}

impl Supervisor for FoSwitching {
    fn name(&self) -> &str {
        &self.name
    }

    fn lookahead_s(&self) -> Option<f64> {
        // FO reads measurements only; the selector may plan ahead.
        self.selector.lookahead_s()
    }

    fn reset(&mut self, ctx: &RunContext, forecast: &dyn Forecast) -> Result<()> {
        self.p
            .validate()
            .map_err(|e| e.with_field("fo_switching"))?;
        self.fo = Fo::new(&self.name, self.p.fo_params(FoMode::Idle));
        self.fo.reset(ctx, forecast)?;
        self.selector
            .reset(ctx)
            .map_err(|e| e.with_field("fo_switching"))?;
        let every = self.p.select_every_s.unwrap_or(match self.p.selector {
            SelectorKind::Milp => self.p.milp.interval_s,
            SelectorKind::Hysteresis => 60.0,
        });
        self.select_every_s = every.max(ctx.period_s);
        self.next_select_s = 0.0;
        self.selected = BatteryMode::Idle;
        // No dwell is owed by the initial idle state: the first selection is free.
        self.since_s = NO_DWELL_OWED_S;
        self.reason = "";
        self.switches = 0;
        self.fallbacks = 0;
        self.ready = true;
        Ok(())
    }

    fn step(&mut self, obs: &Observation, forecast: &dyn Forecast) -> Result<Decision> {
        if !self.ready {
            return Err(Error::internal(format!(
                "supervisor `{}` stepped before reset",
                self.name
            )));
        }
        let mut status = Status::Ok;
        let mut solve_s = 0.0;
        if obs.t_s + 1e-9 >= self.next_select_s {
            self.next_select_s = obs.t_s + self.select_every_s;
            let sel = self
                .selector
                .select(obs, forecast, self.selected, self.since_s);
            if sel.mode != self.selected {
                self.selected = sel.mode;
                self.since_s = obs.t_s;
                self.switches += 1;
            }
            self.reason = sel.reason;
            if sel.status == Status::Fallback {
                status = Status::Fallback;
                self.fallbacks += 1;
            }
            solve_s = sel.solve_time_s;
        }
        let (mode, switching) = self.effective_mode();
        if mode != self.fo.mode() {
            self.fo.set_mode(mode, self.p.qb(mode));
        }
        let mut d = self.fo.step(obs, forecast)?;
        if d.status == Status::Fallback {
            status = Status::Fallback;
        }
        d.status = status;
        d.diagnostics.mode = Some(self.selected);
        d.diagnostics.mode_reason = if switching {
            "switching: outgoing path decaying"
        } else {
            self.reason
        };
        d.diagnostics.solve_time_s += solve_s;
        d.diagnostics.plan = self.selector.plan_point(obs.t_s);
        if !d.set_points.is_finite() {
            return Err(Error::internal(format!(
                "supervisor `{}` produced non-finite set points",
                self.name
            )));
        }
        Ok(d)
    }

    fn warnings(&self) -> Vec<String> {
        self.fo.warnings()
    }

    fn state_json(&self) -> Option<serde_json::Value> {
        Some(serde_json::json!({
            "selected": self.selected,
            "since_s": self.since_s,
            "switches": self.switches,
            "selector_fallbacks": self.fallbacks,
            "fo": self.fo.state_json(),
        }))
    }
}
