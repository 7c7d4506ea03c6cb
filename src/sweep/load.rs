//! Reading a sweep file, in four steps: [`parse`] (the file, its declared ranges, its base
//! scenario), [`check`] (the axes against the base), [`plan`] and [`cost`] (the runs counted,
//! every parameter point applied and the budget checked before any run is listed) and
//! [`expand`] (the shard's runs, each decoded from its number).

use super::{
    Applied, Block, MAX_GRID_POINTS, MAX_SWEEP_RUNS, ParamAxis, RunSpec, SeedList, Sweep,
    SweepSpec, apply, decode, fnv, grid_points, is_planner, start_of_day,
};
use crate::error::{Error, Result};
use crate::scenario::Scenario;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A sweep file read, with its base scenario.
pub(super) struct Parsed<'p> {
    text: String,
    path: &'p Path,
    spec: SweepSpec,
    name: String,
    base_path: PathBuf,
    base_text: String,
    base: Scenario,
    weather: BTreeMap<String, PathBuf>,
}

impl Parsed<'_> {
    /// `e` placed in the sweep file (its line and field).
    fn located(&self, e: Error) -> Error {
        crate::scenario::locate(e, &self.text, self.path)
    }

    /// What [`apply`] applies runs to.
    fn applied(&self) -> Applied<'_> {
        Applied {
            base_text: &self.base_text,
            base_path: &self.base_path,
            sweep_path: self.path,
            weather: &self.weather,
            model_factors: &self.spec.model_factors,
        }
    }
}

/// The axes, checked against the base: the supervisors, the days and each axis's count.
pub(super) struct Checked {
    sups: Vec<String>,
    days: Vec<String>,
    n_days: f64,
    n_seeds: f64,
    n_dseeds: f64,
    n_fseeds: f64,
    n_spreads: f64,
}

/// The runs planned: one block per supervisor, the sweep's run count and the shard's.
pub(super) struct Planned {
    blocks: Vec<Block>,
    total: f64,
    in_shard: f64,
    shards: f64,
}

/// Reads the sweep file `text` (from `path`), checks its declared ranges and loads its base.
pub(super) fn parse<'p>(text: &str, path: &'p Path) -> Result<Parsed<'p>> {
    let text = text.to_string();
    let located = |e: Error| crate::scenario::locate(e, &text, path);
    let doc: toml::Table =
        toml::from_str(&text).map_err(|e| crate::scenario::toml_error(&e, &text, path))?;
    crate::limits::check_toml(crate::limits::Doc::Sweep.ranges(), &doc).map_err(located)?;
    let spec: SweepSpec =
        toml::from_str(&text).map_err(|e| crate::scenario::toml_error(&e, &text, path))?;
    let name = match &spec.name {
        Some(n) => n.clone(),
        None => path
            .file_stem()
            .map_or(String::new(), |s| s.to_string_lossy().into_owned()),
    };
    crate::scenario::require_identifier("name", &name).map_err(located)?;
    let dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
    let base_path = dir.join(&spec.base);
    if let Some(why) = crate::files::not_a_file(&base_path) {
        return Err(located(Error::invalid("base", why)));
    }
    let base_text = crate::files::read_document(&base_path)?;
    let base = Scenario::from_text(&base_text, &base_path)?;
    let weather: std::collections::BTreeMap<String, PathBuf> = spec
        .weather
        .iter()
        .map(|(y, p)| (y.clone(), dir.join(p)))
        .collect();
    Ok(Parsed {
        text,
        path,
        spec,
        name,
        base_path,
        base_text,
        base,
        weather,
    })
}

/// Checks the supervisors, the weather files, the model factors and every axis against the base.
pub(super) fn check(p: &Parsed) -> Result<Checked> {
    let (spec, base, weather) = (&p.spec, &p.base, &p.weather);
    let located = |e: Error| p.located(e);
    let bad = |field: &str, msg: String| located(Error::invalid(field, msg));
    let sups: Vec<String> = if spec.supervisors.is_empty() {
        base.spec
            .supervisor
            .iter()
            .map(|e| e.name.clone())
            .collect()
    } else {
        spec.supervisors.clone()
    };
    for (i, s) in sups.iter().enumerate() {
        base.supervisor(s).map_err(|_| {
            bad(
                &format!("supervisors[{i}]"),
                format!("the base scenario has no supervisor `{s}`"),
            )
        })?;
    }
    for (y, p) in weather {
        if y.len() != 4 || !y.bytes().all(|c| c.is_ascii_digit()) {
            return Err(bad(
                &format!("weather.{y}"),
                "a key must be a year (YYYY)".into(),
            ));
        }
        if let Some(why) = crate::files::not_a_file(p) {
            return Err(bad(&format!("weather.{y}"), why));
        }
    }
    for k in spec.model_factors.keys() {
        if !crate::supervisor::registry::MODEL_FACTORS.contains(&k.as_str()) {
            return Err(bad(
                &format!("model_factors.{k}"),
                format!(
                    "not a model factor; expected one of {:?}",
                    crate::supervisor::registry::MODEL_FACTORS
                ),
            ));
        }
    }
    let a = &spec.axes;
    let days = match &a.day {
        Some(d) => d.expand("axes.day").map_err(located)?,
        None => Vec::new(),
    };
    // Each day must make a valid run start (the weather's coverage is checked per run).
    for (i, d) in days.iter().enumerate() {
        start_of_day(base.t0_unix_s, d)
            .map_err(|m| located(Error::invalid("axes.day", format!("day {i} ({d}): {m}"))))?;
    }
    if !weather.is_empty()
        && let Some((i, d)) = days
            .iter()
            .enumerate()
            .find(|(_, d)| !weather.contains_key(d.get(..4).unwrap_or("")))
    {
        return Err(bad(
            "axes.day",
            format!("day {i} ({d}): no weather file for its year in [weather]"),
        ));
    }
    let n_days = if a.day.is_some() {
        days.len() as f64
    } else {
        1.0
    };
    // Counts first: nothing is listed until the expansion is known to fit the budget.
    let n_seeds = a.seed.as_ref().map_or(1.0, SeedList::count);
    let n_dseeds = a.demand_seed.as_ref().map_or(1.0, SeedList::count);
    let n_fseeds = a.forecast_seed.as_ref().map_or(1.0, SeedList::count);
    let n_spreads = a.forecast_spread.as_ref().map_or(1.0, |v| v.len() as f64);
    for (field, n) in [
        ("axes.day", n_days),
        ("axes.seed", n_seeds),
        ("axes.demand_seed", n_dseeds),
        ("axes.forecast_seed", n_fseeds),
        ("axes.forecast_spread", n_spreads),
    ] {
        if n == 0.0 {
            return Err(bad(field, "no values".into()));
        }
    }
    if a.demand_seed.is_some()
        && !matches!(base.spec.demand, crate::scenario::DemandSpec::Rega { .. })
    {
        return Err(bad(
            "axes.demand_seed",
            "the base scenario's demand is not `rega`".into(),
        ));
    }
    for (j, p) in a.param.iter().enumerate() {
        if !sups.contains(&p.supervisor) {
            return Err(bad(
                &format!("axes.param[{j}].supervisor"),
                format!(
                    "no supervisor `{}` among the sweep's supervisors",
                    p.supervisor
                ),
            ));
        }
        if p.values.is_empty() {
            return Err(bad(
                &format!("axes.param[{j}].values"),
                format!("`{}`: no values", p.key),
            ));
        }
    }
    Ok(Checked {
        sups,
        days,
        n_days,
        n_seeds,
        n_dseeds,
        n_fseeds,
        n_spreads,
    })
}

/// Counts the runs, supervisor by supervisor, and checks the first budget (the run count,
/// their start-up and the checking of every parameter point) before anything is listed.
pub(super) fn plan(p: &Parsed, c: &Checked, shard: Option<(usize, usize)>) -> Result<Planned> {
    let (spec, base, base_text, text, path) = (&p.spec, &p.base, &p.base_text, &p.text, p.path);
    let located = |e: Error| p.located(e);
    let bad = |field: &str, msg: String| located(Error::invalid(field, msg));
    let a = &spec.axes;
    let (sups, n_days, n_seeds, n_dseeds, n_fseeds, n_spreads) = (
        &c.sups,
        c.n_days,
        c.n_seeds,
        c.n_dseeds,
        c.n_fseeds,
        c.n_spreads,
    );
    // Runs are numbered supervisor by supervisor, and within one by seed, demand seed,
    // forecast seed, spread and parameter point (innermost); each supervisor is a block.
    let count = |x: f64, field: &str| -> Result<usize> {
        crate::num::round_usize(field, x, MAX_SWEEP_RUNS).map_err(located)
    };
    let (nday, ns, nd) = (
        count(n_days, "axes.day")?,
        count(n_seeds, "axes.seed")?,
        count(n_dseeds, "axes.demand_seed")?,
    );
    let mut blocks: Vec<Block> = Vec::new();
    let mut total = 0.0;
    for s in sups {
        let planner = is_planner(base.supervisor(s)?);
        let axes: Vec<ParamAxis> = a
            .param
            .iter()
            .filter(|p| &p.supervisor == s)
            .cloned()
            .collect();
        let n_points: f64 = axes.iter().map(|p| p.values.len() as f64).product();
        let (nf, nx) = if planner {
            (
                count(n_fseeds, "axes.forecast_seed")?,
                count(n_spreads, "axes.forecast_spread")?,
            )
        } else {
            (1, 1)
        };
        total += n_days * n_seeds * n_dseeds * nf as f64 * nx as f64 * n_points;
        if n_points > MAX_GRID_POINTS as f64 && !crate::budget::allow_large() {
            return Err(bad(
                "axes.param",
                format!(
                    "the parameter grid of supervisor `{s}` has {} points; each is checked \
                     before the sweep starts, at most {MAX_GRID_POINTS} (or --allow-large)",
                    crate::error::short(n_points)
                ),
            ));
        }
        blocks.push(Block {
            supervisor: s.clone(),
            planner,
            dims: [nday, ns, nd, nf, nx, 0],
            axes,
            points: Vec::new(),
            offset: 0,
        });
    }
    let shards = shard.map_or(1.0, |(_, n)| n as f64);
    let in_shard = (total / shards).ceil();
    let mut estimate = crate::budget::Estimate::default();
    estimate.runs = in_shard;
    // The axes the file gives (the refusal points at the first).
    let present: Vec<&str> = [
        ("axes.day", a.day.is_some()),
        ("axes.seed", a.seed.is_some()),
        ("axes.demand_seed", a.demand_seed.is_some()),
        ("axes.forecast_seed", a.forecast_seed.is_some()),
        ("axes.forecast_spread", a.forecast_spread.is_some()),
        ("axes.param", !a.param.is_empty()),
    ]
    .iter()
    .filter(|(_, p)| *p)
    .map(|(k, _)| *k)
    .collect();
    estimate.runs_keys = if present.is_empty() {
        "supervisors".into()
    } else {
        format!("{} (their product)", present.join(", "))
    };
    // The run count, the runs' start-up and the checking of every point first (nothing is
    // listed or probed yet), then every parameter point applied, checked and costed as it
    // will run.
    let points: f64 = blocks
        .iter()
        .map(|b| {
            b.axes
                .iter()
                .map(|p| p.values.len() as f64)
                .product::<f64>()
        })
        .sum();
    estimate.add_work(
        in_shard * crate::budget::RUN_START,
        format!("starting {} runs", crate::error::short(in_shard)),
        "axes (the number of runs)",
    );
    estimate.add_work(
        points * base_text.len() as f64 * crate::budget::PROBE_BYTE_WORK,
        format!(
            "checking {} parameter points on a base of {} bytes",
            points,
            base_text.len()
        ),
        "axes.param, base",
    );
    crate::budget::check(&estimate, crate::budget::Caps::of(base), path)
        .map_err(|e| crate::scenario::locate(e, text, path))?;
    Ok(Planned {
        blocks,
        total,
        in_shard,
        shards,
    })
}

/// Applies every parameter point (each distinct value alone, then each point of the grid) and
/// checks the budget of the runs as they will run; returns the run count.
pub(super) fn cost(p: &Parsed, c: &Checked, pl: &mut Planned) -> Result<usize> {
    let (spec, base, base_path, text, path) = (&p.spec, &p.base, &p.base_path, &p.text, p.path);
    let located = |e: Error| p.located(e);
    let count = |x: f64, field: &str| -> Result<usize> {
        crate::num::round_usize(field, x, MAX_SWEEP_RUNS).map_err(located)
    };
    let ctx = p.applied();
    let a = &spec.axes;
    let days = &c.days;
    let (blocks, total, in_shard, shards) = (&mut pl.blocks, pl.total, pl.in_shard, pl.shards);
    let mut estimate = crate::budget::Estimate::default();
    let total = count(total, "axes")?;
    // Every distinct value of a parameter axis must make a valid scenario, named here in
    // the sweep file rather than in the base scenario when its run starts.
    for (j, p) in a.param.iter().enumerate() {
        let mut seen: Vec<f64> = Vec::new();
        for v in &p.values {
            if seen.contains(v) {
                continue;
            }
            seen.push(*v);
            let probe = RunSpec {
                id: 0,
                supervisor: p.supervisor.clone(),
                day: None,
                seed: base.spec.time.seed,
                demand_seed: None,
                forecast_seed: None,
                forecast_spread: None,
                params: vec![(p.key.clone(), *v)],
            };
            apply(&ctx, &probe).map_err(|e| {
                located(
                    Error::new(
                        e.kind,
                        format!(
                            "value {} of `{}` for supervisor `{}`: {}{}",
                            crate::error::short(*v),
                            p.key,
                            p.supervisor,
                            e.field
                                .map(|f| format!("field `{f}`: "))
                                .unwrap_or_default(),
                            e.message
                        ),
                    )
                    .with_field(format!("axes.param[{j}].values")),
                )
            })?;
        }
    }
    let first_seed = |l: &Option<SeedList>| l.as_ref().map(|l| l.nth(0));
    let mut offset = 0;
    for blk in blocks.iter_mut() {
        blk.offset = offset;
        blk.points = grid_points(&blk.axes);
        blk.dims[5] = blk.points.len();
        offset += blk.dims.iter().product::<usize>();
        let per_point = (blk.dims[..5].iter().product::<usize>() as f64 / shards).ceil();
        let j = a
            .param
            .iter()
            .position(|p| p.supervisor == blk.supervisor)
            .unwrap_or(0);
        for pt in &blk.points {
            let probe = RunSpec {
                id: 0,
                supervisor: blk.supervisor.clone(),
                day: days.first().cloned(),
                seed: base.spec.time.seed,
                demand_seed: first_seed(&a.demand_seed),
                forecast_seed: None,
                forecast_spread: None,
                params: pt.clone(),
            }
            .with_forecast(blk, a, 0, 0);
            let sc = apply(&ctx, &probe).map_err(|e| {
                let what: Vec<String> = pt
                    .iter()
                    .map(|(k, v)| format!("{k} = {}", crate::error::short(*v)))
                    .collect();
                let (point, field) = if what.is_empty() {
                    (String::from("the runs"), "supervisors".to_string())
                } else {
                    (
                        format!("the point {}", what.join(", ")),
                        format!("axes.param[{j}]"),
                    )
                };
                located(
                    Error::new(
                        e.kind,
                        format!(
                            "{point} of supervisor `{}` (base {}): {}{}",
                            blk.supervisor,
                            base_path.display(),
                            e.field
                                .map(|f| format!("field `{f}`: "))
                                .unwrap_or_default(),
                            e.message
                        ),
                    )
                    .with_field(field),
                )
            })?;
            let entry = sc.supervisor(&blk.supervisor)?;
            let one = crate::budget::estimate_run(
                &sc,
                &[entry],
                crate::budget::Outputs {
                    traces: false,
                    figures: false,
                    in_memory: false,
                },
            );
            estimate = estimate.then(one.times(
                per_point,
                &format!("runs of `{}` at one parameter point", blk.supervisor),
            ));
        }
    }
    estimate.runs = in_shard;
    crate::budget::check(&estimate, crate::budget::Caps::of(base), path)
        .map_err(|e| crate::scenario::locate(e, text, path))?;
    Ok(total)
}

/// The sweep with only the runs of `shard`, each decoded from its number.
pub(super) fn expand(
    p: Parsed,
    c: Checked,
    pl: &Planned,
    total: usize,
    shard: Option<(usize, usize)>,
) -> Sweep {
    let Parsed {
        text,
        path,
        spec,
        name,
        base_path,
        base_text,
        base,
        weather,
    } = p;
    let (a, days, blocks) = (&spec.axes, c.days, &pl.blocks);
    // Only this shard's runs are listed, each decoded from its number.
    let (first, step) = shard.unwrap_or((0, 1));
    let mut runs = Vec::new();
    let mut id = first;
    while id < total {
        runs.push(decode(id, blocks, a, &days, base.spec.time.seed));
        id = id.saturating_add(step);
    }
    let hash = fnv(
        base_text.as_bytes(),
        fnv(text.as_bytes(), 0xcbf29ce484222325),
    );
    Sweep {
        name,
        path: path.to_path_buf(),
        spec,
        base_text,
        base_path,
        base,
        runs,
        total_runs: total,
        days,
        weather: weather.clone(),
        hash,
        label: "sweep",
        user_text: text.clone(),
    }
}
