//! The runner: a fixed plant step, a supervisory period that is a multiple of it (set points
//! held in between), and observers that receive every step.
//!
//! Timing convention: at a supervisory step `k` the supervisor sees the plant outputs of step
//! `k - 1` (the initial, uncurtailed state at `k = 0`) with the weather and demand at `t_k`; the
//! plant then advances step `k` under the new set points, and row `k` of the trace records what
//! it delivered over `[t_k, t_k + dt)`. Energies integrate rows as held over their step.

pub mod trace;

use crate::error::{Error, Result};
use crate::forecast::Forecast;
use crate::plant::{Plant, PlantInfo, PlantStep};
use crate::scenario::{Inputs, Scenario, SupervisorEntry};
use crate::supervisor::{Decision, Observation, RunContext, Status, Supervisor};
use std::time::Instant;

pub use trace::{CsvTraceWriter, TRACE_COLUMNS, TraceBuffer};

/// Everything recorded about one plant step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Row {
    /// Step index.
    pub k: usize,
    /// Time, s after start.
    pub t_s: f64,
    /// Demand, kW.
    pub demand_kw: f64,
    /// Free-stream wind speed, m/s.
    pub wind_speed_mps: f64,
    /// Wind direction, deg.
    pub wind_dir_deg: f64,
    /// GHI, W/m2.
    pub ghi_w_m2: f64,
    /// DNI, W/m2.
    pub dni_w_m2: f64,
    /// DHI, W/m2.
    pub dhi_w_m2: f64,
    /// Air temperature, deg C.
    pub air_temp_c: f64,
    /// Plane-of-array irradiance of the PV chain, W/m2 (0 without solar).
    pub poa_w_m2: f64,
    /// Angle of incidence on the PV modules, deg (0 while the sun is down or without solar).
    pub aoi_deg: f64,
    /// Plant outputs of the step.
    pub plant: PlantStep,
    /// Whether the supervisor decided at this step.
    pub decided: bool,
    /// The decision in force (set points, status, diagnostics of the latest decision).
    pub decision: Decision,
    /// Supervisor wall time for this step's decision, s (NaN when it did not decide).
    pub compute_s: f64,
    /// Whether the component set points lie within the plant's ratings.
    pub within_bounds: bool,
    /// Fallback decisions so far.
    pub fallbacks_total: u64,
    /// Measurements the supervisor was given that were not finite and were replaced by their
    /// last valid value at this step ([`Sanitizer`]).
    pub bad_measurements: u32,
}

impl Row {
    /// Plant output minus demand, kW.
    pub fn error_kw(&self) -> f64 {
        self.plant.plant_kw - self.demand_kw
    }

    /// Available but unused wind and solar power, kW.
    pub fn curtailment_kw(&self) -> f64 {
        (self.plant.wind_available_kw - self.plant.wind_kw).max(0.0)
            + (self.plant.solar_available_kw - self.plant.solar_kw).max(0.0)
    }
}

/// Facts about a run given to observers at its start.
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// Scenario name.
    pub scenario: String,
    /// Supervisor name.
    pub supervisor: String,
    /// Number of plant steps.
    pub n_steps: usize,
    /// Plant step, s.
    pub dt_s: f64,
    /// Supervisory period, s.
    pub period_s: f64,
    /// Plant ratings and limits.
    pub plant: PlantInfo,
    /// Number of turbines (0 without wind).
    pub n_turbines: usize,
}

/// Receives every step of a run (trace writers, metric accumulators, figure data).
pub trait Observer {
    /// Called once before the first step.
    fn on_start(&mut self, _info: &RunInfo) -> Result<()> {
        Ok(())
    }
    /// Called after every plant step, with the plant for per-turbine detail.
    fn on_step(&mut self, row: &Row, plant: &Plant) -> Result<()>;
    /// Called once after the last step.
    fn on_finish(&mut self) -> Result<()> {
        Ok(())
    }
}

/// What the runner reports besides what observers collected.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutcome {
    /// The supervisor's configuration warnings.
    pub warnings: Vec<String>,
    /// Plant steps simulated.
    pub n_steps: usize,
    /// Supervisory decisions taken.
    pub n_decisions: usize,
    /// Wall time of the loop, s.
    pub wall_s: f64,
    /// Simulated seconds per wall second.
    pub speedup: f64,
}

/// What supervisor `entry` of `sc` is told about its run (plant facts, times, its period).
pub fn context(
    sc: &Scenario,
    inputs: &Inputs,
    entry: &SupervisorEntry,
    plant: &crate::plant::PlantInfo,
) -> RunContext {
    let dt = inputs.dt_s;
    RunContext {
        plant: plant.clone(),
        t0_unix_s: inputs.t0_unix_s,
        duration_s: inputs.n as f64 * dt,
        dt_s: dt,
        period_s: sc.period_steps(entry).max(1) as f64 * dt,
    }
}

/// Runs one supervisor over the scenario's inputs (all of them in `inputs`).
pub fn run(
    sc: &Scenario,
    inputs: &Inputs,
    entry: &SupervisorEntry,
    sup: &mut dyn Supervisor,
    forecast: &dyn Forecast,
    observers: &mut [&mut dyn Observer],
) -> Result<RunOutcome> {
    let mut s = Stepper::start(sc, inputs, entry, sup, forecast, observers)?;
    s.advance(sc, inputs, entry, sup, forecast, observers, inputs.n)?;
    s.finish(observers)
}

/// One supervisor's run in progress, advanced window by window (a run whose inputs stream holds
/// only a window of them; see [`crate::scenario::InputStream`]). Each call passes the same
/// scenario, entry, supervisor and observers; the forecast may be rebuilt on each window.
pub struct Stepper {
    plant: Plant,
    ctx: RunContext,
    period_steps: usize,
    warnings: Vec<String>,
    decision: Decision,
    components: crate::plant::ComponentSetPoints,
    within: bool,
    n_decisions: usize,
    fallbacks: u64,
    sanitizer: Sanitizer,
    k: usize,
    n: usize,
    wall_s: f64,
}

impl Stepper {
    /// Builds the plant, resets the supervisor and starts the observers; `inputs` must hold the
    /// run's first step.
    pub fn start(
        sc: &Scenario,
        inputs: &Inputs,
        entry: &SupervisorEntry,
        sup: &mut dyn Supervisor,
        forecast: &dyn Forecast,
        observers: &mut [&mut dyn Observer],
    ) -> Result<Self> {
        let started = Instant::now();
        let plant = Plant::new(sc, inputs)?;
        let period_steps = sc.period_steps(entry).max(1);
        let ctx = context(sc, inputs, entry, plant.info());
        let info = RunInfo {
            scenario: sc.name.clone(),
            supervisor: entry.name.clone(),
            n_steps: inputs.n,
            dt_s: inputs.dt_s,
            period_s: ctx.period_s,
            plant: ctx.plant.clone(),
            n_turbines: ctx.plant.wind.as_ref().map_or(0, |w| w.n_turbines),
        };
        sup.reset(&ctx, forecast)
            .map_err(|e| e.with_field(format!("supervisor `{}`", entry.name)))?;
        let warnings = sup.warnings();
        for o in observers.iter_mut() {
            o.on_start(&info)?;
        }
        let decision = Decision::default();
        Ok(Stepper {
            plant,
            sanitizer: Sanitizer::new(&ctx),
            ctx,
            period_steps,
            warnings,
            components: decision.set_points.components(),
            decision,
            within: true,
            n_decisions: 0,
            fallbacks: 0,
            k: 0,
            n: inputs.n,
            wall_s: started.elapsed().as_secs_f64(),
        })
    }

    /// The next step to simulate.
    pub fn next_step(&self) -> usize {
        self.k
    }

    /// Simulates the steps up to (not including) `upto`, all held by `inputs`.
    #[allow(clippy::too_many_arguments)]
    pub fn advance(
        &mut self,
        sc: &Scenario,
        inputs: &Inputs,
        entry: &SupervisorEntry,
        sup: &mut dyn Supervisor,
        forecast: &dyn Forecast,
        observers: &mut [&mut dyn Observer],
        upto: usize,
    ) -> Result<()> {
        let started = Instant::now();
        let faults = &sc.spec.measurement_fault;
        let upto = upto.min(self.n);
        // The loop works on locals (written back below): the observers' calls through `dyn`
        // would otherwise make the compiler reload every field of `self` each step.
        let period_steps = self.period_steps;
        let (mut decision, mut components, mut within) =
            (self.decision, self.components, self.within);
        let (mut n_decisions, mut fallbacks) = (self.n_decisions, self.fallbacks);
        let plant = &mut self.plant;
        let sanitizer = &mut self.sanitizer;
        let bounds = &self.ctx.plant;
        for k in self.k..upto {
            let i = inputs.at(k);
            let decided = k % period_steps == 0;
            let mut compute_s = f64::NAN;
            let mut bad_measurements = 0;
            if decided {
                let mut obs = observe(k, inputs, plant.last());
                inject_faults(&mut obs, faults);
                bad_measurements = sanitizer.clean(&mut obs);
                let t = Instant::now();
                decision = sup.step(&obs, forecast)?;
                compute_s = t.elapsed().as_secs_f64();
                n_decisions += 1;
                if decision.status == Status::Fallback {
                    fallbacks += 1;
                }
                if !decision.set_points.is_finite() {
                    return Err(Error::internal(format!(
                        "supervisor `{}` returned non-finite set points at t = {} s: {:?}",
                        entry.name,
                        inputs.t_s(k),
                        decision.set_points
                    )));
                }
                components = decision.set_points.components();
                within = bounds.within_bounds(&components);
            }
            let out = plant.step(k, inputs, &components);
            let row = Row {
                k,
                t_s: inputs.t_s(k),
                demand_kw: inputs.demand_kw[i],
                wind_speed_mps: inputs.wind_speed_mps[i],
                wind_dir_deg: inputs.wind_dir_deg[i],
                ghi_w_m2: inputs.ghi_w_m2[i],
                dni_w_m2: inputs.dni_w_m2[i],
                dhi_w_m2: inputs.dhi_w_m2[i],
                air_temp_c: inputs.air_temp_c[i],
                poa_w_m2: inputs.pv.as_ref().map_or(0.0, |p| p.poa_w_m2[i]),
                aoi_deg: inputs.pv.as_ref().map_or(0.0, |p| p.aoi_deg[i]),
                plant: out,
                decided,
                decision,
                compute_s,
                within_bounds: within,
                fallbacks_total: fallbacks,
                bad_measurements,
            };
            for o in observers.iter_mut() {
                o.on_step(&row, plant)?;
            }
        }
        (self.decision, self.components, self.within) = (decision, components, within);
        (self.n_decisions, self.fallbacks) = (n_decisions, fallbacks);
        self.k = self.k.max(upto);
        self.wall_s += started.elapsed().as_secs_f64();
        Ok(())
    }

    /// Finishes the observers; the loop's timing.
    pub fn finish(self, observers: &mut [&mut dyn Observer]) -> Result<RunOutcome> {
        let started = Instant::now();
        for o in observers.iter_mut() {
            o.on_finish()?;
        }
        let wall_s = self.wall_s + started.elapsed().as_secs_f64();
        Ok(RunOutcome {
            warnings: self.warnings,
            n_steps: self.n,
            n_decisions: self.n_decisions,
            wall_s,
            speedup: self.n as f64 * self.ctx.dt_s / wall_s.max(1e-12),
        })
    }
}

/// Sets the measurements of the faults active at `obs.t_s`.
pub fn inject_faults(obs: &mut Observation, faults: &[crate::scenario::MeasurementFault]) {
    for f in faults {
        if obs.t_s + 1e-9 >= f.from_s && obs.t_s + 1e-9 < f.to_s {
            *field_mut(obs, f.field) = f.value.value();
        }
    }
}

fn field_mut(obs: &mut Observation, f: crate::scenario::MeasuredField) -> &mut f64 {
    use crate::scenario::MeasuredField as M;
    match f {
        M::DemandKw => &mut obs.demand_kw,
        M::WindKw => &mut obs.wind_kw,
        M::SolarKw => &mut obs.solar_kw,
        M::BatteryKw => &mut obs.battery_kw,
        M::Soc => &mut obs.soc,
        M::WindSpeedMps => &mut obs.wind_speed_mps,
        M::WindDirDeg => &mut obs.wind_dir_deg,
        M::GhiWM2 => &mut obs.ghi_w_m2,
        M::DniWM2 => &mut obs.dni_w_m2,
        M::DhiWM2 => &mut obs.dhi_w_m2,
        M::AirTempC => &mut obs.air_temp_c,
    }
}

/// The observation boundary's policy for non-finite measurements (a failed sensor, a NaN from
/// a data feed): each such field is replaced by its last valid value — before any valid value,
/// by a neutral one (0 for powers and irradiance, the lower SOC limit — so an unknown SOC never
/// licenses a discharge — 270 deg, 20 deg C) — and
/// counted in the trace (`bad_measurements`) and the metrics. Supervisors never see NaN or inf.
#[derive(Debug, Clone)]
pub struct Sanitizer {
    last: Observation,
}

impl Sanitizer {
    /// A sanitizer for a run of `ctx`.
    pub fn new(ctx: &RunContext) -> Self {
        Sanitizer {
            last: Observation {
                soc: ctx.plant.battery.as_ref().map_or(0.0, |b| b.soc_min),
                wind_dir_deg: 270.0,
                air_temp_c: 20.0,
                ..Default::default()
            },
        }
    }

    /// Replaces the non-finite fields of `obs`; returns how many there were.
    pub fn clean(&mut self, obs: &mut Observation) -> u32 {
        use crate::scenario::MeasuredField as M;
        let mut bad = 0;
        for f in [
            M::DemandKw,
            M::WindKw,
            M::SolarKw,
            M::BatteryKw,
            M::Soc,
            M::WindSpeedMps,
            M::WindDirDeg,
            M::GhiWM2,
            M::DniWM2,
            M::DhiWM2,
            M::AirTempC,
        ] {
            let v = *field_mut(obs, f);
            if v.is_finite() {
                *field_mut(&mut self.last, f) = v;
            } else {
                *field_mut(obs, f) = *field_mut(&mut self.last, f);
                bad += 1;
            }
        }
        bad
    }
}

/// The measurements available at step `k`: last plant outputs, current weather and demand.
pub fn observe(k: usize, inputs: &Inputs, last: &PlantStep) -> Observation {
    let i = inputs.at(k);
    Observation {
        t_s: inputs.t_s(k),
        demand_kw: inputs.demand_kw[i],
        wind_kw: last.wind_kw,
        solar_kw: last.solar_kw,
        battery_kw: last.battery_kw,
        soc: last.soc,
        wind_speed_mps: inputs.wind_speed_mps[i],
        wind_dir_deg: inputs.wind_dir_deg[i],
        ghi_w_m2: inputs.ghi_w_m2[i],
        dni_w_m2: inputs.dni_w_m2[i],
        dhi_w_m2: inputs.dhi_w_m2[i],
        air_temp_c: inputs.air_temp_c[i],
    }
}
