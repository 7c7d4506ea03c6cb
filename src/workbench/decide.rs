//! `hwb decide`: one supervisory decision from a measured observation and a saved state.

use super::*;

/// What `hwb decide` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct DecideOutput {
    /// The decision.
    pub decision: crate::supervisor::Decision,
    /// The per-component set points that follow from it.
    pub components: crate::plant::ComponentSetPoints,
    /// The supervisor's state after the step, tagged with its kind and supervisor
    /// (`{"kind": "fo", "supervisor": "fo", "state": {...}}`; feed back with `--state`).
    pub state: Option<serde_json::Value>,
}

/// Locates an error of a JSON document `text` at the line of its field's last key.
fn locate_json(e: Error, text: &str) -> Error {
    let key = e
        .field
        .as_deref()
        .map(|f| f.rsplit('.').next().unwrap_or(f))
        .map(|k| k.split('[').next().unwrap_or(k).to_string());
    match key.and_then(|k| crate::error::json_line_of_key(text, &k)) {
        Some(l) => e.at_line(l),
        None => e,
    }
}

/// The first key an object's text names twice (serde_json keeps the last silently), with the
/// text's own order: `None` when every key is unique or the text is not an object.
fn duplicate_key(text: &str) -> Option<String> {
    struct Keys;
    impl<'de> serde::de::Visitor<'de> for Keys {
        type Value = Option<String>;
        fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
            f.write_str("an object")
        }
        fn visit_map<A: serde::de::MapAccess<'de>>(
            self,
            mut m: A,
        ) -> Result<Self::Value, A::Error> {
            let mut seen = std::collections::HashSet::new();
            let mut dup = None;
            while let Some(k) = m.next_key::<String>()? {
                m.next_value::<serde::de::IgnoredAny>()?;
                if dup.is_none() && !seen.insert(k.clone()) {
                    dup = Some(k);
                }
            }
            Ok(dup)
        }
    }
    let mut de = serde_json::Deserializer::from_str(text);
    serde::Deserializer::deserialize_map(&mut de, Keys)
        .ok()
        .flatten()
}

/// Parses `hwb decide`'s observation: JSON, every field within its declared range
/// ([`crate::limits`]) and `t_s` within the run of `sc`. Errors name the line and field (the
/// caller adds the file).
pub fn parse_observation(sc: &Scenario, text: &str) -> Result<crate::supervisor::Observation> {
    let mut v: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        Error::new(ErrorKind::InvalidValue, format!("not JSON: {e}")).at_line(e.line())
    })?;
    // Every key must be a field, and every field a number: a typo (`demand_KW`) would
    // otherwise silently mean "no demand", and serde's type errors carry no line.
    let known = serde_json::to_value(crate::supervisor::Observation {
        demand_kw: 0.0,
        ..Default::default()
    })
    .map_err(|e| Error::internal(e.to_string()))?;
    let known = known.as_object().cloned().unwrap_or_default();
    if let Some(k) = duplicate_key(text) {
        return Err(locate_json(
            Error::invalid(k.clone(), "is given twice (which value is meant?)"),
            text,
        ));
    }
    let Some(obj) = v.as_object_mut() else {
        return Err(Error::new(ErrorKind::WrongType, "an observation is a JSON object").at_line(1));
    };
    // `"demand_kw": null` is no reference, and `"interconnect_limit_kw": null` no dynamic
    // limit, as the key left out.
    for k in ["demand_kw", "interconnect_limit_kw"] {
        if obj.get(k).is_some_and(|d| d.is_null()) {
            obj.remove(k);
        }
    }
    for (k, x) in obj.iter() {
        let e = if !known.contains_key(k) {
            Some(Error::invalid(
                k.clone(),
                format!(
                    "not an observation field; expected {:?}",
                    known.keys().collect::<Vec<_>>()
                ),
            ))
        } else if !x.is_number() {
            Some(Error::new(ErrorKind::WrongType, format!("{x} is not a number")).with_field(k))
        } else {
            None
        };
        if let Some(e) = e {
            return Err(locate_json(e, text));
        }
    }
    // Every other field is a measurement the step needs: named when missing.
    if let Some(k) = known.keys().find(|k| {
        !matches!(k.as_str(), "demand_kw" | "interconnect_limit_kw") && !obj.contains_key(*k)
    }) {
        return Err(Error::new(
            ErrorKind::MissingKey,
            "a measurement the step needs is missing",
        )
        .with_field(k.clone()));
    }
    crate::limits::check_json(crate::limits::Doc::Observation.ranges(), &v, "")
        .map_err(|e| locate_json(e, text))?;
    let obs: crate::supervisor::Observation = serde_json::from_value(v)
        .map_err(|e| Error::new(ErrorKind::InvalidValue, format!("not an observation: {e}")))?;
    if obs.t_s > sc.spec.time.duration_s {
        return Err(locate_json(
            Error::invalid(
                "t_s",
                format!(
                    "{} s is past the run's end ({} s)",
                    obs.t_s, sc.spec.time.duration_s
                ),
            ),
            text,
        ));
    }
    Ok(obs)
}

/// The observation a supervisor steps on: the dynamic limit, when the observation leaves it
/// out, from the scenario's schedule `limit` at `t_s`; no demand: the reference is the
/// interconnect limit in force, as hycon's — with neither, only a supervisor that runs without
/// a reference can decide.
pub(super) fn prepare_observation(
    limit: Option<&crate::scenario::DynamicLimit>,
    sup: &dyn crate::supervisor::Supervisor,
    ctx: &crate::supervisor::RunContext,
    obs: &crate::supervisor::Observation,
) -> Result<crate::supervisor::Observation> {
    let mut obs = *obs;
    if obs.interconnect_limit_kw.is_none() {
        obs.interconnect_limit_kw = limit.map(|l| l.at_s(obs.t_s));
    }
    if !obs.demand_kw.is_finite() && !sup.runs_without_reference() {
        match obs.limit_kw(&ctx.plant) {
            Some(limit) => obs.demand_kw = limit,
            None => {
                return Err(Error::new(
                    ErrorKind::MissingKey,
                    format!(
                        "no demand_kw, and neither the observation nor the scenario has an \
                         interconnect limit: `{}` needs a reference ({})",
                        sup.name(),
                        crate::supervisor::registry::without_reference_hint()
                    ),
                )
                .with_field("demand_kw"));
            }
        }
    }
    Ok(obs)
}

/// Parses a `--state` file for supervisor `name` of `sc`: the tagged form `hwb decide`
/// prints, of the same kind as the supervisor, its fields within their declared ranges. Returns
/// the inner state. Errors name the line and field (the caller adds the file).
pub fn parse_state(sc: &Scenario, name: &str, text: &str) -> Result<serde_json::Value> {
    let entry = sc.supervisor(name)?;
    let v: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        Error::new(ErrorKind::InvalidValue, format!("not JSON: {e}")).at_line(e.line())
    })?;
    let kind = v.get("kind").and_then(|k| k.as_str()).ok_or_else(|| {
        Error::new(
            ErrorKind::MissingKey,
            "not a state printed by `hwb decide` (no `kind`)",
        )
        .with_field("kind")
    })?;
    if kind != entry.kind_name() {
        return Err(locate_json(
            Error::invalid(
                "kind",
                format!(
                    "a state of a `{kind}` supervisor, but `{name}` is `{}`",
                    entry.kind_name()
                ),
            ),
            text,
        ));
    }
    // A state saved from another supervisor (of the same kind but other settings) is refused.
    if let Some(saved) = v.get("supervisor").and_then(|s| s.as_str())
        && saved != name
    {
        return Err(locate_json(
            Error::invalid(
                "supervisor",
                format!("a state of supervisor `{saved}`, not of `{name}`"),
            ),
            text,
        ));
    }
    let inner = v
        .get("state")
        .cloned()
        .ok_or_else(|| Error::new(ErrorKind::MissingKey, "no `state`").with_field("state"))?;
    crate::limits::check_json(&crate::supervisor::registry::state_ranges(kind), &inner, "")
        .map_err(|e| locate_json(e, text))?;
    Ok(inner)
}

/// One supervisory step of supervisor `name` of `sc` from an observation and optional state.
pub fn decide(
    sc: &Scenario,
    name: &str,
    obs: &crate::supervisor::Observation,
    state: Option<&serde_json::Value>,
) -> Result<DecideOutput> {
    let entry = sc.supervisor(name)?;
    let mut sup = supervisor::build(entry, sc)?;
    // Only the inputs the step can read are generated, and a window of them held: the first
    // step (the plant's initial state), then — for a supervisor that reads forecasts — the run
    // up to the observation's time plus its look-ahead, streamed (so one decision late in a
    // year-long scenario needs neither a year of inputs in memory nor, for feedback, its time).
    let tables = PlantTables::read(sc)?;
    let mut stream = crate::scenario::InputStream::new(sc)?;
    let mut window = stream.window();
    stream.fill(&mut window, 1)?;
    let mut derive = SeriesStream::new(sc, &tables)?;
    let mut plant_series = derive.window();
    derive.fill(&window, &mut plant_series);
    let plant = crate::plant::Plant::with_tables(sc, &window, &plant_series, &tables)?;
    let ctx = sim::RunSpec::new(sc, &window, entry).context(plant.info());
    let n = sc.n_steps;
    let k_obs = crate::num::floor_index(obs.t_s / sc.dt_s(), n.saturating_sub(1));
    let look = sup.lookahead_s();
    if look.is_none_or(|l| l > 0.0) {
        // A planner's decision late in a run generates the run up to it: budget that.
        let mut e = crate::budget::estimate_run(sc, &[entry], crate::budget::Outputs::default());
        let share = (k_obs as f64 + 1.0) / n.max(1) as f64;
        e = e.times(share, "the share of the run up to t_s");
        crate::budget::check(&e, crate::budget::Caps::of(sc), &sc.path)
            .map_err(|e| crate::scenario::locate(e, &sc.text, &sc.path))?;
    }
    // A feedback supervisor reads no forecast: the first step is all it needs.
    if look.is_none_or(|l| l > 0.0) {
        let target = k_obs.saturating_add(ahead_steps(sc, entry, look)).min(n);
        let seg = segment_steps(sc);
        while window.end() < target {
            let next = (window.end() + seg).min(target);
            stream.fill(&mut window, next)?;
            derive.fill(&window, &mut plant_series);
            window.drop_before(next.min(k_obs));
            plant_series.drop_to(window.k0);
        }
    }
    let forecast = ForecastBuilder::new(sc, entry, &tables).build(sc, &window, &plant_series)?;
    sup.reset(&ctx, forecast.as_ref())?;
    if let Some(s) = state {
        sup.load_state_json(s)?;
    }
    let limit = crate::scenario::DynamicLimit::of(sc)?;
    let obs = prepare_observation(limit.as_ref(), sup.as_ref(), &ctx, obs)?;
    let d = sup.step(&obs, forecast.as_ref())?;
    check_misses(&window, name)?;
    Ok(DecideOutput {
        decision: d,
        components: d.set_points.components(),
        state: sup.state_json().map(
            |s| serde_json::json!({ "kind": entry.kind_name(), "supervisor": name, "state": s }),
        ),
    })
}
