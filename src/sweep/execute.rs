//! Executing a sweep (or one shard of it) on worker threads, with progress.

use super::*;

/// One run's result: the run and its deterministic metrics.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// The run.
    pub run: RunSpec,
    /// Its metrics.
    pub metrics: Metrics,
}

/// Options of a sweep execution.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Worker threads (0 = all cores).
    pub jobs: usize,
    /// `(i, n)`: run only the runs with `id % n == i`.
    pub shard: Option<(usize, usize)>,
    /// Write each run's trace under this directory.
    pub keep_traces: Option<PathBuf>,
    /// Show progress on stderr.
    pub progress: bool,
}

/// Runs `sweep` (or its shard) and returns the results in run order.
pub fn execute(sweep: &Sweep, opt: &SweepOptions) -> Result<Vec<RunResult>> {
    use rayon::prelude::*;
    let selected: Vec<&RunSpec> = sweep
        .runs
        .iter()
        .filter(|r| opt.shard.is_none_or(|(i, n)| r.id % n == i))
        .collect();
    // Runs sharing their inputs (seeds) are grouped, so a worker builds the inputs once.
    let mut groups: Vec<Vec<&RunSpec>> = Vec::new();
    let mut key_of: std::collections::BTreeMap<(Option<&str>, u64, Option<u64>), usize> =
        Default::default();
    for r in &selected {
        let k = (r.day.as_deref(), r.seed, r.demand_seed);
        let g = *key_of.entry(k).or_insert_with(|| {
            groups.push(Vec::new());
            groups.len() - 1
        });
        groups[g].push(r);
    }
    let progress =
        crate::progress::Progress::new(selected.len() as u64, sweep.label, "runs", opt.progress);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opt.jobs)
        .build()
        .map_err(|e| Error::internal(format!("thread pool: {e}")))?;
    let results: Vec<Result<Vec<RunResult>>> = pool.install(|| {
        groups
            .par_iter()
            .map(|g| {
                let group = || -> Result<Vec<RunResult>> {
                    let first = sweep.scenario_for(g[0])?;
                    // Long runs stream their inputs run by run (flat memory per worker); short ones
                    // share the group's inputs and the plant's series derived from them, built once
                    // (the axes vary days, seeds and supervisor keys only, so the plant is the group's).
                    let inputs = if workbench::streams_inputs(&first) {
                        None
                    } else {
                        let x = build_inputs(&first)?;
                        let tables = crate::plant::PlantTables::read(&first)?;
                        let s = crate::plant::PlantSeries::build(&first, &tables, &x)?;
                        Some((x, s))
                    };
                    let mut out = Vec::with_capacity(g.len());
                    for r in g {
                        let sc = sweep.scenario_for(r)?;
                        let entry = sc.supervisor(&r.supervisor)?;
                        let sink = match &opt.keep_traces {
                            Some(d) => TraceSink::File(
                                d.join(format!("run_{:05}_{}.csv", r.id, r.supervisor)),
                            ),
                            None => TraceSink::None,
                        };
                        let res = match &inputs {
                            Some((x, s)) => workbench::run_entry_on(&sc, x, s, entry, &sink)?,
                            None => workbench::run_entries(
                                &sc,
                                &[entry],
                                std::slice::from_ref(&sink),
                                false,
                                workbench::InputMode::Auto,
                            )?
                            .remove(0),
                        };
                        out.push(RunResult {
                            run: (*r).clone(),
                            metrics: res.metrics,
                        });
                        progress.inc(1);
                    }
                    Ok(out)
                };
                group().map_err(|e| sweep.run_error(e, g[0]))
            })
            .collect()
    });
    progress.finish();
    let mut all = Vec::with_capacity(selected.len());
    for r in results {
        all.extend(r?);
    }
    all.sort_by_key(|r| r.run.id);
    Ok(all)
}

/// Parses `i/n` (0 <= i < n).
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || Error::invalid("--shard", format!("`{s}` is not `i/n` with 0 <= i < n"));
    let (a, b) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        a.trim().parse().map_err(|_| bad())?,
        b.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}
