//! The runner: a fixed plant step, a supervisory period that is a multiple of it (set points
//! held in between), and observers that receive every step.
//!
//! Timing convention: at a supervisory step `k` the supervisor sees the plant outputs of step
//! `k - 1` (the initial, uncurtailed state at `k = 0`) with the weather and demand at `t_k`; the
//! plant then advances step `k` under the new set points, and row `k` of the trace records what
//! it delivered over `[t_k, t_k + dt)`. Energies integrate rows as held over their step.

pub mod csvfmt;
pub mod parquet;
pub mod schema;
pub mod trace;

use crate::error::{Error, Result};
use crate::forecast::Forecast;
use crate::plant::{Plant, PlantInfo, PlantSeries, PlantStep, PlantTables};
use crate::scenario::{Inputs, Scenario, SupervisorEntry};
use crate::supervisor::{Decision, Observation, RunContext, Status, Supervisor};
use std::time::Instant;

pub use trace::{Cell, Column, CsvTraceWriter, TRACE_COLUMNS, TraceBuffer, row_cells};

/// Everything recorded about one plant step.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Row {
    /// Step index.
    pub k: usize,
    /// Time, s after start.
    pub t_s: f64,
    /// Demand, kW.
    pub demand_kw: f64,
    /// Weather at the step (the inputs' truth, not what the supervisor measured).
    pub weather: crate::window::Weather,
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
    /// The reference the plant tracks, kW: the demand, or the export limit in force where that
    /// is lower (what every supervisor is asked to deliver, as hycon's `min(limit, reference)`).
    #[inline]
    pub fn reference_kw(&self) -> f64 {
        match self.plant.poi_limit_kw {
            Some(l) => self.demand_kw.min(l),
            None => self.demand_kw,
        }
    }

    /// Plant output minus the reference ([`Row::reference_kw`]), kW.
    pub fn error_kw(&self) -> f64 {
        self.plant.plant_kw - self.reference_kw()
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
    /// Steps of warm-up the metrics skip (`[time] warmup_s`, rounded up to whole steps).
    pub warmup_steps: usize,
    /// The demand's regulation base, when it is a regulation signal around one (PJM scores
    /// the deviation from it).
    pub regulation_base: Option<crate::scenario::RegulationBase>,
    /// Whether the scenario has a demand (without one the tracking metrics are omitted).
    pub has_reference: bool,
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

/// An observer writing a file, whose finish comes in two halves: [`Self::finish_synced`]
/// writes the rest and syncs it under its temporary name (the half that waits on the disk), and
/// the caller renames it into place when it chooses. Its [`Observer::on_finish`] does both.
pub trait FileObserver: Observer + Send {
    /// Writes what is left and syncs the file, not yet in place (`None` when never started).
    fn finish_synced(&mut self) -> Result<Option<crate::files::SyncedFile>>;

    /// Both halves: [`Self::finish_synced`], then the rename (what `on_finish` does).
    fn finish_in_place(&mut self) -> Result<()> {
        match self.finish_synced()? {
            Some(f) => f.persist(),
            None => Ok(()),
        }
    }
}

impl<T: Observer + ?Sized> Observer for &mut T {
    fn on_start(&mut self, info: &RunInfo) -> Result<()> {
        (**self).on_start(info)
    }
    fn on_step(&mut self, row: &Row, plant: &Plant) -> Result<()> {
        (**self).on_step(row, plant)
    }
    fn on_finish(&mut self) -> Result<()> {
        (**self).on_finish()
    }
}

/// Several observers, each told everything in turn.
impl Observer for [&mut dyn Observer] {
    fn on_start(&mut self, info: &RunInfo) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.on_start(info))
    }
    fn on_step(&mut self, row: &Row, plant: &Plant) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.on_step(row, plant))
    }
    fn on_finish(&mut self) -> Result<()> {
        self.iter_mut().try_for_each(|o| o.on_finish())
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

/// The facts of one supervisor's run fixed before it starts, computed once: its grid, its
/// supervisory period in plant steps and the measurement faults injected into what it sees.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Scenario name.
    pub scenario: String,
    /// Supervisor name.
    pub supervisor: String,
    /// Plant steps of the run.
    pub n_steps: usize,
    /// Plant step, s.
    pub dt_s: f64,
    /// Start of the run, Unix s.
    pub t0_unix_s: f64,
    /// Plant steps per supervisory period (at least 1).
    pub period_steps: usize,
    /// Measurement faults (`[[measurement_fault]]`).
    pub faults: Vec<crate::scenario::MeasurementFault>,
    /// Steps of warm-up the metrics skip.
    pub warmup_steps: usize,
    /// The demand's regulation base ([`RunInfo::regulation_base`]).
    pub regulation_base: Option<crate::scenario::RegulationBase>,
    /// Whether the scenario has a demand ([`RunInfo::has_reference`]).
    pub has_reference: bool,
}

impl RunSpec {
    /// The run of supervisor `entry` of `sc` on the grid of `inputs`.
    pub fn new(sc: &Scenario, inputs: &Inputs, entry: &SupervisorEntry) -> Self {
        RunSpec {
            scenario: sc.name.clone(),
            supervisor: entry.name.clone(),
            n_steps: inputs.n,
            dt_s: inputs.dt_s,
            t0_unix_s: inputs.t0_unix_s,
            period_steps: sc.period_steps(entry),
            faults: sc.spec.measurement_fault.clone(),
            warmup_steps: crate::num::floor_index(
                (sc.spec.time.warmup_s / inputs.dt_s - 1e-9).ceil().max(0.0),
                inputs.n,
            ),
            regulation_base: sc.regulation_base(),
            has_reference: !matches!(sc.spec.demand, crate::scenario::DemandSpec::None),
        }
    }

    /// Supervisory period, s.
    pub fn period_s(&self) -> f64 {
        self.period_steps as f64 * self.dt_s
    }

    /// What the supervisor is told about its run, on a plant of `plant`.
    pub fn context(&self, plant: &PlantInfo) -> RunContext {
        RunContext {
            plant: plant.clone(),
            t0_unix_s: self.t0_unix_s,
            duration_s: self.n_steps as f64 * self.dt_s,
            dt_s: self.dt_s,
            period_s: self.period_s(),
        }
    }

    /// What the observers are told at the start, on a plant of `plant`.
    pub fn info(&self, plant: &PlantInfo) -> RunInfo {
        RunInfo {
            scenario: self.scenario.clone(),
            supervisor: self.supervisor.clone(),
            n_steps: self.n_steps,
            dt_s: self.dt_s,
            period_s: self.period_s(),
            plant: plant.clone(),
            n_turbines: plant.wind.as_ref().map_or(0, |w| w.n_turbines),
            warmup_steps: self.warmup_steps,
            regulation_base: self.regulation_base.clone(),
            has_reference: self.has_reference,
        }
    }
}

/// What supervisor `entry` of `sc` is told about its run on `inputs` (plant facts, times, its
/// period).
pub fn context(
    sc: &Scenario,
    inputs: &Inputs,
    entry: &SupervisorEntry,
    plant: &crate::plant::PlantInfo,
) -> RunContext {
    RunSpec::new(sc, inputs, entry).context(plant)
}

/// Runs one supervisor over the scenario's inputs (all of them in `inputs`; the plant derives
/// its weather-only series from them).
pub fn run(
    sc: &Scenario,
    inputs: &Inputs,
    entry: &SupervisorEntry,
    sup: &mut dyn Supervisor,
    forecast: &dyn Forecast,
    observers: &mut [&mut dyn Observer],
) -> Result<RunOutcome> {
    let tables = PlantTables::read(sc)?;
    let series = PlantSeries::build(sc, &tables, inputs)?;
    let plant = Plant::with_tables(sc, inputs, &series, &tables)?;
    let spec = RunSpec::new(sc, inputs, entry);
    let mut s = Stepper::start(spec, plant, Box::new(sup), observers, forecast)?;
    s.advance(inputs, &series, forecast, inputs.n)?;
    Ok(s.finish()?.0)
}

/// One supervisor's run in progress: it owns its plant, its supervisor and its observers (`O`,
/// one observer or a fan-out of several), and is advanced window by window — a run whose inputs
/// stream holds only a window of them ([`crate::scenario::InputStream`]) passes each window
/// with the plant's series derived from it and the forecast built on it.
pub struct Stepper<'s, O: Observer> {
    spec: RunSpec,
    plant: Plant,
    supervisor: Box<dyn Supervisor + 's>,
    observers: O,
    ctx: RunContext,
    warnings: Vec<String>,
    decision: Decision,
    components: crate::plant::ComponentSetPoints,
    within: bool,
    n_decisions: usize,
    fallbacks: u64,
    sanitizer: Sanitizer,
    k: usize,
    wall_s: f64,
}

impl<'s, O: Observer> Stepper<'s, O> {
    /// Resets the supervisor on `forecast` (built on a window holding the run's first step) and
    /// starts the observers.
    pub fn start(
        spec: RunSpec,
        plant: Plant,
        mut supervisor: Box<dyn Supervisor + 's>,
        mut observers: O,
        forecast: &dyn Forecast,
    ) -> Result<Self> {
        let started = Instant::now();
        let ctx = spec.context(plant.info());
        supervisor
            .reset(&ctx, forecast)
            .map_err(|e| e.with_field(format!("supervisor `{}`", spec.supervisor)))?;
        let warnings = supervisor.warnings();
        observers.on_start(&spec.info(plant.info()))?;
        let decision = Decision::default();
        Ok(Stepper {
            plant,
            supervisor,
            observers,
            sanitizer: Sanitizer {
                no_reference: !spec.has_reference,
                ..Sanitizer::new(&ctx)
            },
            ctx,
            spec,
            warnings,
            components: decision.set_points.components(),
            decision,
            within: true,
            n_decisions: 0,
            fallbacks: 0,
            k: 0,
            wall_s: started.elapsed().as_secs_f64(),
        })
    }

    /// The next step to simulate.
    pub fn next_step(&self) -> usize {
        self.k
    }

    /// The run's fixed facts.
    pub fn spec(&self) -> &RunSpec {
        &self.spec
    }

    /// Whether every step of the run has been taken.
    pub fn is_done(&self) -> bool {
        self.k >= self.spec.n_steps
    }

    /// The observers, between steps.
    pub fn observers_mut(&mut self) -> &mut O {
        &mut self.observers
    }

    /// Simulates the steps up to (not including) `upto`, all held by the window `inputs` and
    /// the plant's `series` derived from it, with the forecast built on it.
    pub fn advance(
        &mut self,
        inputs: &Inputs,
        series: &PlantSeries,
        forecast: &dyn Forecast,
        upto: usize,
    ) -> Result<()> {
        let started = Instant::now();
        let faults = &self.spec.faults;
        let upto = upto.min(self.spec.n_steps);
        // The loop works on locals (written back below): the supervisor's and observers' calls
        // would otherwise make the compiler reload every field of `self` each step.
        let period_steps = self.spec.period_steps;
        let (mut decision, mut components, mut within) =
            (self.decision, self.components, self.within);
        let (mut n_decisions, mut fallbacks) = (self.n_decisions, self.fallbacks);
        let plant = &mut self.plant;
        let sup = self.supervisor.as_mut();
        let observers = &mut self.observers;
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
                        self.spec.supervisor,
                        inputs.t_s(k),
                        decision.set_points
                    )));
                }
                components = decision.set_points.components();
                within = bounds.within_bounds(&components);
            }
            let out = plant.step(k, inputs, series, &components);
            let pv = series.pv.as_ref().map(|p| (p, series.at(k)));
            let row = Row {
                k,
                t_s: inputs.t_s(k),
                // Without a demand the trace keeps none (the reference is the limit in force,
                // `Row::reference_kw`).
                demand_kw: if self.spec.has_reference {
                    inputs.demand_kw[i]
                } else {
                    f64::INFINITY
                },
                weather: inputs.weather(i),
                poa_w_m2: pv.map_or(0.0, |(p, j)| p.poa_w_m2[j]),
                aoi_deg: pv.map_or(0.0, |(p, j)| p.aoi_deg[j]),
                plant: out,
                decided,
                decision,
                compute_s,
                within_bounds: within,
                fallbacks_total: fallbacks,
                bad_measurements,
            };
            observers.on_step(&row, plant)?;
        }
        (self.decision, self.components, self.within) = (decision, components, within);
        (self.n_decisions, self.fallbacks) = (n_decisions, fallbacks);
        self.k = self.k.max(upto);
        self.wall_s += started.elapsed().as_secs_f64();
        Ok(())
    }

    /// Finishes the observers; the loop's timing and the observers, handed back.
    pub fn finish(mut self) -> Result<(RunOutcome, O)> {
        let started = Instant::now();
        self.observers.on_finish()?;
        let wall_s = self.wall_s + started.elapsed().as_secs_f64();
        let n = self.spec.n_steps;
        Ok((
            RunOutcome {
                warnings: self.warnings,
                n_steps: n,
                n_decisions: self.n_decisions,
                wall_s,
                speedup: n as f64 * self.spec.dt_s / wall_s.max(1e-12),
            },
            self.observers,
        ))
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
        M::WindSpeedMps => &mut obs.weather.wind_speed_mps,
        M::WindDirDeg => &mut obs.weather.wind_dir_deg,
        M::GhiWM2 => &mut obs.weather.ghi_w_m2,
        M::DniWM2 => &mut obs.weather.dni_w_m2,
        M::DhiWM2 => &mut obs.weather.dhi_w_m2,
        M::AirTempC => &mut obs.weather.air_temp_c,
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
    /// The run has no demand: its +inf demand is no reference, not a bad sample.
    no_reference: bool,
}

impl Sanitizer {
    /// A sanitizer for a run of `ctx`.
    pub fn new(ctx: &RunContext) -> Self {
        Sanitizer {
            last: Observation {
                soc: ctx.plant.battery.as_ref().map_or(0.0, |b| b.soc_min),
                weather: crate::window::Weather {
                    wind_dir_deg: 270.0,
                    air_temp_c: 20.0,
                    ..Default::default()
                },
                ..Default::default()
            },
            no_reference: false,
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
            let unlimited = self.no_reference && f == M::DemandKw && v == f64::INFINITY;
            if v.is_finite() || unlimited {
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
        weather: inputs.weather(i),
        interconnect_limit_kw: inputs.poi_limit_kw.get(i).copied(),
    }
}
