//! The [`Supervisor`] trait every controller implements, and what crosses it: an
//! [`Observation`] (measurements only) in, a [`Decision`] (set points in the paper's five-way
//! split, a status and diagnostics) out.

pub mod models;
pub mod registry;

/// Declares each kind's folder as a module and lists its `KIND` in [`KINDS`], so a kind is its
/// folder and one line here (the list lives here, not in the registry, so that the kinds, which
/// read the registry, and the list of them are not a file cycle).
macro_rules! kinds {
    ($($(#[$attr:meta])* $kind:ident),* $(,)?) => {
        $( $(#[$attr])* pub mod $kind; )*
        /// Every supervisor kind, in the order errors and listings name them.
        pub static KINDS: &[&registry::Kind] = &[ $( $(#[$attr])* &$kind::KIND ),* ];
    };
}

kinds! {
    rule,
    fo,
    dispatch,
    hold,
    fo_switching,
    // A kind of the unit tests only: the proof that a kind is its folder and this one line.
    #[cfg(test)]
    probe,
}

use crate::config::{Scenario, SupervisorEntry};
use crate::error::{Error, Result};
use crate::forecast::Forecast;
use crate::plant::{ComponentSetPoints, PlantInfo};
use serde::{Deserialize, Serialize};

/// Set points in the paper's five-way split, kW, all >= 0.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SetPoints {
    /// Wind to load, `P_wdl`.
    pub wind_to_load_kw: f64,
    /// Solar to load, `P_sdl`.
    pub solar_to_load_kw: f64,
    /// Battery to load (discharge), `P_bdl`.
    pub battery_to_load_kw: f64,
    /// Wind to battery (charge), `P_wdb`.
    pub wind_to_battery_kw: f64,
    /// Solar to battery (charge), `P_sdb`.
    pub solar_to_battery_kw: f64,
}

impl SetPoints {
    /// As an array in the paper's order `(P_wdl, P_sdl, P_bdl, P_wdb, P_sdb)`.
    pub fn to_array(&self) -> [f64; 5] {
        [
            self.wind_to_load_kw,
            self.solar_to_load_kw,
            self.battery_to_load_kw,
            self.wind_to_battery_kw,
            self.solar_to_battery_kw,
        ]
    }

    /// From an array in the paper's order.
    pub fn from_array(u: [f64; 5]) -> Self {
        SetPoints {
            wind_to_load_kw: u[0],
            solar_to_load_kw: u[1],
            battery_to_load_kw: u[2],
            wind_to_battery_kw: u[3],
            solar_to_battery_kw: u[4],
        }
    }

    /// These set points with the load paths scaled back together onto `limit_kw` (the export
    /// limit in force) when their sum is above it; the charging paths are left as they are.
    pub fn capped_export(self, limit_kw: Option<f64>) -> Self {
        let mut u = self.to_array();
        cap_load_paths(&mut u, limit_kw);
        Self::from_array(u)
    }

    /// The per-component set points: wind = `P_wdl + P_wdb`, solar = `P_sdl + P_sdb`,
    /// battery = `P_bdl - (P_wdb + P_sdb)` (+ discharge).
    pub fn components(&self) -> ComponentSetPoints {
        ComponentSetPoints {
            wind_kw: self.wind_to_load_kw + self.wind_to_battery_kw,
            solar_kw: self.solar_to_load_kw + self.solar_to_battery_kw,
            battery_kw: self.battery_to_load_kw
                - (self.wind_to_battery_kw + self.solar_to_battery_kw),
        }
    }

    /// A split of per-component set points (all generator set points >= 0).
    ///
    /// Discharge goes to `P_bdl`. A charge is drawn from wind and solar in proportion to their
    /// set points and capped at their sum: the split has no grid-to-battery path, so charging
    /// beyond local generation cannot be expressed (the plant would refuse it anyway unless
    /// grid charging is allowed).
    pub fn from_components(c: &ComponentSetPoints) -> Self {
        let w = c.wind_kw.max(0.0);
        let s = c.solar_kw.max(0.0);
        if c.battery_kw >= 0.0 {
            return SetPoints {
                wind_to_load_kw: w,
                solar_to_load_kw: s,
                battery_to_load_kw: c.battery_kw,
                wind_to_battery_kw: 0.0,
                solar_to_battery_kw: 0.0,
            };
        }
        let gen_kw = w + s;
        let charge = (-c.battery_kw).min(gen_kw);
        let (wb, sb) = if gen_kw > 0.0 {
            (charge * w / gen_kw, charge * s / gen_kw)
        } else {
            (0.0, 0.0)
        };
        SetPoints {
            wind_to_load_kw: w - wb,
            solar_to_load_kw: s - sb,
            battery_to_load_kw: 0.0,
            wind_to_battery_kw: wb,
            solar_to_battery_kw: sb,
        }
    }

    /// [`Self::from_components`] without the cap: a charge beyond the wind and solar set points
    /// is kept, its remainder drawn from the bus as a negative `P_bdl` — power the battery takes
    /// from the plant's measured generation beyond those set points or, with grid charging, from
    /// the grid; the plant's own limits still apply. For rules (hycon's) whose battery reference
    /// is not bounded by the generators' references.
    pub fn from_components_uncapped(c: &ComponentSetPoints) -> Self {
        let mut sp = Self::from_components(c);
        let bus = c.battery_kw + sp.wind_to_battery_kw + sp.solar_to_battery_kw;
        if bus < 0.0 {
            sp.battery_to_load_kw = bus;
        }
        sp
    }

    /// True when every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.to_array().iter().all(|v| v.is_finite())
    }
}

/// The battery mode of a mode-aware supervisor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BatteryMode {
    /// Charging: `P_bdl = 0`.
    Charging,
    /// Discharging: `P_wdb + P_sdb = 0`.
    Discharging,
    /// Idle: battery set points all zero.
    Idle,
}

impl BatteryMode {
    /// Short label for traces.
    pub fn label(self) -> &'static str {
        match self {
            BatteryMode::Charging => "charging",
            BatteryMode::Discharging => "discharging",
            BatteryMode::Idle => "idle",
        }
    }
}

/// How a supervisory step went.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// Normal.
    #[default]
    Ok,
    /// Worked, with reduced quality (e.g. a solver hit its iteration limit but the answer is usable).
    Degraded,
    /// The normal computation failed; the documented fallback was applied.
    Fallback,
}

impl Status {
    /// Short label for traces.
    pub fn label(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Degraded => "degraded",
            Status::Fallback => "fallback",
        }
    }
}

/// A planner's schedule at the current instant, recorded beside what the plant delivered.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct PlanPoint {
    /// Planned plant output, kW.
    pub plant_kw: f64,
    /// Planned state of charge.
    pub soc: f64,
    /// Wind power the plan expected to be available, kW.
    pub wind_available_kw: f64,
    /// Solar power the plan expected to be available, kW.
    pub solar_available_kw: f64,
}

/// Small typed diagnostics of one supervisory step, recorded in the trace.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Diagnostics {
    /// Battery mode, for mode-aware supervisors.
    pub mode: Option<BatteryMode>,
    /// Solver iterations (0 when there is no solver).
    pub iterations: u32,
    /// Bit mask of active constraints (supervisor-specific meaning, documented there).
    pub active_constraints: u32,
    /// Solver back end, or "" when none.
    #[serde(skip_deserializing)]
    pub backend: &'static str,
    /// Time spent in the solver, s (the runner measures the whole step separately).
    pub solve_time_s: f64,
    /// The planned schedule at this instant, for planners.
    pub plan: Option<PlanPoint>,
    /// Why the mode is what it is (mode-switching supervisors), or "".
    #[serde(skip_deserializing)]
    pub mode_reason: &'static str,
}

/// A supervisor's answer for one period.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Decision {
    /// Set points to hold until the next period.
    pub set_points: SetPoints,
    /// Outcome.
    pub status: Status,
    /// Diagnostics.
    pub diagnostics: Diagnostics,
}

/// Scales the load paths `u[0..3]` (paper order) back together onto `limit_kw` when their sum
/// is above it, so the export they command stays within the limit in force.
pub fn cap_load_paths(u: &mut [f64; 5], limit_kw: Option<f64>) {
    let Some(l) = limit_kw else {
        return;
    };
    let s = u[0] + u[1] + u[2];
    if s > l {
        let f = if s > 0.0 { l.max(0.0) / s } else { 0.0 };
        for x in &mut u[..3] {
            *x *= f;
        }
    }
}

/// The demand of an observation that has none: no reference.
fn no_reference() -> f64 {
    f64::INFINITY
}

/// Measurements at a supervisory step: what a plant controller can see.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Observation {
    /// Time, s after the run's start.
    pub t_s: f64,
    /// Demand (plant power reference), kW; `+∞` when there is none (an observation without
    /// `demand_kw`: the reference is then the interconnect limit, or unlimited).
    #[serde(default = "no_reference")]
    pub demand_kw: f64,
    /// Measured wind farm power, kW.
    pub wind_kw: f64,
    /// Measured solar farm power, kW.
    pub solar_kw: f64,
    /// Measured battery power, kW (+ discharge).
    pub battery_kw: f64,
    /// Measured state of charge, 0..1.
    pub soc: f64,
    /// Measured weather (ambient wind speed and direction, irradiance, air temperature); its
    /// fields sit at the top level of the JSON form.
    #[serde(flatten)]
    pub weather: crate::window::Weather,
    /// The dynamic export limit in force, kW (hycon's `dynamic_interconnect_limit`: a grid
    /// operator's order); `None` when there is none. The static `[plant]` limit applies
    /// regardless: the limit in force is [`Observation::limit_kw`].
    #[serde(default)]
    pub interconnect_limit_kw: Option<f64>,
}

impl Observation {
    /// The export limit in force for a plant of `info`: the lower of its static limit and this
    /// observation's dynamic one; `None` when neither limits.
    pub fn limit_kw(&self, info: &PlantInfo) -> Option<f64> {
        info.limit_with(self.interconnect_limit_kw.unwrap_or(f64::INFINITY))
    }

    /// The plant's reference under the limit in force: `min(demand, limit)` (`+inf` when
    /// neither bounds it).
    pub fn target_kw(&self, info: &PlantInfo) -> f64 {
        self.limit_kw(info)
            .map_or(self.demand_kw, |l| self.demand_kw.min(l))
    }
}

/// What a supervisor knows about its run, given once at reset.
#[derive(Debug, Clone)]
pub struct RunContext {
    /// Plant ratings and limits.
    pub plant: PlantInfo,
    /// Start of the run, Unix s.
    pub t0_unix_s: f64,
    /// Run length, s.
    pub duration_s: f64,
    /// Plant step, s.
    pub dt_s: f64,
    /// This supervisor's period, s.
    pub period_s: f64,
}

/// A supervisory controller.
pub trait Supervisor: Send {
    /// The supervisor's name (from the scenario).
    fn name(&self) -> &str;
    /// Whether it can run without a reference (no demand and no interconnect limit), as
    /// hycon's Generic rules do; the others need one.
    fn runs_without_reference(&self) -> bool {
        false
    }
    /// Once per run, before the first step: planners solve their horizon here.
    fn reset(&mut self, ctx: &RunContext, forecast: &dyn Forecast) -> Result<()>;
    /// One supervisory period: measurements in, set points out. `Err` is for broken
    /// configuration or invariants; numerical trouble is a [`Status::Fallback`].
    fn step(&mut self, obs: &Observation, forecast: &dyn Forecast) -> Result<Decision>;
    /// Warnings about the configuration found at reset (e.g. gains that make the discrete
    /// iteration oscillate), shown to the user once per run.
    fn warnings(&self) -> Vec<String> {
        Vec::new()
    }
    /// How far past the current time the supervisor reads its forecast, s (`None`: up to the
    /// run's end). A run that streams its inputs keeps at least this much of them ahead.
    fn lookahead_s(&self) -> Option<f64> {
        None
    }
    /// The supervisor's internal state as JSON (for `hwb decide` and debugging); default none.
    fn state_json(&self) -> Option<serde_json::Value> {
        None
    }
    /// Restores state saved by [`Supervisor::state_json`].
    fn load_state_json(&mut self, _state: &serde_json::Value) -> Result<()> {
        Err(Error::invalid(
            "state",
            format!("supervisor `{}` has no restorable state", self.name()),
        ))
    }
}

/// A supervisor borrowed for a run (the runner owns a boxed supervisor; a caller keeping its own
/// lends it).
impl<T: Supervisor + ?Sized> Supervisor for &mut T {
    fn name(&self) -> &str {
        (**self).name()
    }
    fn reset(&mut self, ctx: &RunContext, forecast: &dyn Forecast) -> Result<()> {
        (**self).reset(ctx, forecast)
    }
    fn step(&mut self, obs: &Observation, forecast: &dyn Forecast) -> Result<Decision> {
        (**self).step(obs, forecast)
    }
    fn warnings(&self) -> Vec<String> {
        (**self).warnings()
    }
    fn lookahead_s(&self) -> Option<f64> {
        (**self).lookahead_s()
    }
    fn state_json(&self) -> Option<serde_json::Value> {
        (**self).state_json()
    }
    fn load_state_json(&mut self, state: &serde_json::Value) -> Result<()> {
        (**self).load_state_json(state)
    }
}

/// Builds the supervisor described by `entry` (see [`registry`]).
pub fn build(entry: &SupervisorEntry, _scenario: &Scenario) -> Result<Box<dyn Supervisor>> {
    registry::build(entry)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_round_trips_components() {
        for c in [
            ComponentSetPoints {
                wind_kw: 10.0,
                solar_kw: 30.0,
                battery_kw: 5.0,
            },
            ComponentSetPoints {
                wind_kw: 10.0,
                solar_kw: 30.0,
                battery_kw: -8.0,
            },
            ComponentSetPoints {
                wind_kw: 0.0,
                solar_kw: 30.0,
                battery_kw: -8.0,
            },
        ] {
            let s = SetPoints::from_components(&c);
            assert!(s.to_array().iter().all(|v| *v >= 0.0));
            let back = s.components();
            assert!((back.wind_kw - c.wind_kw).abs() < 1e-12);
            assert!((back.solar_kw - c.solar_kw).abs() < 1e-12);
            assert!((back.battery_kw - c.battery_kw).abs() < 1e-12);
        }
        // Charge beyond generation is capped.
        let s = SetPoints::from_components(&ComponentSetPoints {
            wind_kw: 1.0,
            solar_kw: 1.0,
            battery_kw: -5.0,
        });
        assert_eq!(s.components().battery_kw, -2.0);
    }
}
