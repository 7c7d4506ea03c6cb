//! A supervisor stepped from observations, its state kept in memory between steps: `hwb
//! decide`'s semantics for a caller that owns the loop (the Python package, a co-simulation
//! such as Hercules).

use super::decide::{DecideOutput, prepare_observation};
use super::*;

/// One supervisor of a scenario, reset once and stepped by its caller. A feedback supervisor
/// reads no forecast, so it holds only the first step's inputs; a planner holds the run's
/// inputs (its forecasts are those of the scenario's weather and demand).
pub struct Stepper {
    sc: Scenario,
    name: String,
    sup: Box<dyn supervisor::Supervisor>,
    ctx: supervisor::RunContext,
    window: Inputs,
    series: PlantSeries,
    forecasts: ForecastBuilder,
    limit: Option<crate::scenario::DynamicLimit>,
    /// Time of the last step taken, s (steps go forward: a supervisor's filters and plans
    /// assume it).
    last_t_s: Option<f64>,
}

impl Stepper {
    /// Supervisor `name` of `sc`, built and reset.
    pub fn new(sc: &Scenario, name: &str) -> Result<Self> {
        let entry = sc.supervisor(name)?;
        let sup = supervisor::build(entry, sc)?;
        let tables = PlantTables::read(sc)?;
        let look = sup.lookahead_s();
        let mut stream = crate::scenario::InputStream::new(sc)?;
        let mut window = stream.window();
        if look.is_none_or(|l| l > 0.0) {
            // A planner reads ahead: the whole run, budgeted as a run.
            let e = crate::budget::estimate_run(sc, &[entry], crate::budget::Outputs::default());
            crate::budget::check(&e, crate::budget::Caps::of(sc), &sc.path)
                .map_err(|e| crate::scenario::locate(e, &sc.text, &sc.path))?;
            stream.fill(&mut window, sc.n_steps)?;
        } else {
            stream.fill(&mut window, 1)?;
        }
        let mut derive = SeriesStream::new(sc, &tables)?;
        let mut series = derive.window();
        derive.fill(&window, &mut series);
        let plant = crate::plant::Plant::with_tables(sc, &window, &series, &tables)?;
        let ctx = sim::RunSpec::new(sc, &window, entry).context(plant.info());
        let mut s = Stepper {
            sc: sc.clone(),
            name: name.to_string(),
            sup,
            ctx,
            forecasts: ForecastBuilder::new(sc, entry, &tables),
            window,
            series,
            limit: crate::scenario::DynamicLimit::of(sc)?,
            last_t_s: None,
        };
        s.reset()?;
        Ok(s)
    }

    /// The supervisor's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Resets the supervisor to the start of its run (planners solve their horizon again).
    pub fn reset(&mut self) -> Result<()> {
        self.last_t_s = None;
        let forecast = self.forecasts.build(&self.sc, &self.window, &self.series)?;
        self.sup.reset(&self.ctx, forecast.as_ref())
    }

    /// One supervisory step on `obs` (`hwb decide`'s semantics: a missing dynamic limit from
    /// the scenario's schedule, a missing demand as no reference).
    pub fn step(&mut self, obs: &supervisor::Observation) -> Result<DecideOutput> {
        let d = self.step_decision(obs)?;
        Ok(DecideOutput {
            decision: d,
            components: d.set_points.components(),
            state: self.state_json(),
        })
    }

    /// [`Stepper::step`] without the state's JSON (a co-simulation loop's fast path: the state
    /// is not serialized at every step).
    pub fn step_decision(&mut self, obs: &supervisor::Observation) -> Result<supervisor::Decision> {
        if let Some(last) = self.last_t_s
            && obs.t_s < last
        {
            return Err(Error::invalid(
                "t_s",
                format!(
                    "{} s is before the last step's {last} s: steps go forward (reset() to start over)",
                    obs.t_s
                ),
            ));
        }
        let obs = prepare_observation(self.limit.as_ref(), self.sup.as_ref(), &self.ctx, obs)?;
        let forecast = self.forecasts.build(&self.sc, &self.window, &self.series)?;
        let d = self.sup.step(&obs, forecast.as_ref())?;
        drop(forecast);
        self.last_t_s = Some(obs.t_s);
        check_misses(&self.window, &self.name)?;
        Ok(d)
    }

    /// The supervisor's state in `hwb decide`'s tagged form (`None` for a stateless one).
    pub fn state_json(&self) -> Option<serde_json::Value> {
        let kind = self.sc.supervisor(&self.name).ok()?.kind_name();
        self.sup
            .state_json()
            .map(|s| serde_json::json!({ "kind": kind, "supervisor": self.name, "state": s }))
    }

    /// Loads a state printed by `hwb decide` or [`Stepper::state_json`] (JSON text), checked
    /// as `--state` is.
    pub fn load_state(&mut self, text: &str) -> Result<()> {
        let inner = super::parse_state(&self.sc, &self.name, text)?;
        self.sup.load_state_json(&inner)
    }
}
