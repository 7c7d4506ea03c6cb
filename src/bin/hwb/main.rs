//! `hwb`: the workbench's command line.

use anyhow::{Context, Result, anyhow};
use clap::Parser;
use hwb::metrics::{self, Metrics};
use hwb::scenario::{self, Scenario};
use hwb::workbench::{self, RunResult};
use hwb::{Error, ErrorKind, baseline, files};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

/// `println!` that ends the program quietly when stdout is closed (e.g. piped into `head`),
/// instead of panicking.
macro_rules! outln {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if writeln!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit(0);
        }
    }};
}

/// `print!` with the same behaviour.
macro_rules! out {
    ($($t:tt)*) => {{
        use std::io::Write as _;
        if write!(std::io::stdout(), $($t)*).is_err() {
            std::process::exit(0);
        }
    }};
}

mod args;
use args::*;

fn emit(text: &str, out: Option<&Path>) -> Result<()> {
    match out {
        Some(p) => {
            files::confine_outputs_to(p.parent().unwrap_or(Path::new("."))).for_process();
            Ok(files::write_atomic(p, text.as_bytes())?)
        }
        None => {
            out!("{text}");
            Ok(())
        }
    }
}

fn main() -> ExitCode {
    files::install_signal_cleanup();
    let cli = Cli::parse();
    match dispatch(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}

/// Resolves a scenario argument: a path, a name in `scenarios/`, or a built-in name.
fn load_scenario(arg: Option<&str>) -> Result<Scenario> {
    let Some(a) = arg else {
        return Ok(Scenario::builtin_default()?);
    };
    let p = PathBuf::from(a);
    if p.exists() || a.ends_with(".toml") {
        return Ok(Scenario::load(&p)?);
    }
    let in_dir = Path::new("scenarios").join(format!("{a}.toml"));
    if in_dir.exists() {
        return Ok(Scenario::load(&in_dir)?);
    }
    if a == scenario::DEFAULT_SCENARIO {
        return Ok(Scenario::builtin_default()?);
    }
    Err(Error::new(
        ErrorKind::UnknownName,
        format!("no scenario `{a}` (not a file, not in scenarios/; `hwb scenarios` lists them)"),
    )
    .into())
}

fn scenario_files(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    Ok(v)
}

fn print_timing(results: &[RunResult]) {
    for r in results {
        for w in &r.outcome.warnings {
            eprintln!("warning: {w}");
        }
        outln!(
            "{}: {} steps ({} decisions) in {:.3} s wall, {:.0}x real time",
            r.supervisor,
            r.outcome.n_steps,
            r.outcome.n_decisions,
            r.outcome.wall_s,
            r.outcome.speedup
        );
    }
}

fn rows(results: &[RunResult]) -> Vec<(String, Metrics)> {
    results
        .iter()
        .map(|r| (r.supervisor.clone(), r.metrics.clone()))
        .collect()
}

/// Checks a command-line number against its declared range ([`hwb::limits::CLI`]).
fn cli_range(option: &str, v: f64) -> Result<()> {
    hwb::limits::cli(option).check(option, v)?;
    Ok(())
}

/// `out/<name>/<more...>`, each part a plain component and no symbolic link on the way; every
/// later write of the process is confined to `out`.
fn out_dir(out: &Path, parts: &[&str]) -> Result<PathBuf> {
    files::confine_outputs_to(out).for_process();
    Ok(files::under(out, parts)?)
}

/// A sweep's or benchmark's `--jobs` (checked) and `--shard i/n` (parsed).
fn jobs_and_shard(jobs: usize, shard: Option<&str>) -> Result<(usize, Option<(usize, usize)>)> {
    cli_range("--jobs", jobs as f64)?;
    let jobs = hwb::budget::check_jobs(jobs)?;
    let shard = shard.map(hwb::sweep::parse_shard).transpose()?;
    Ok((jobs, shard))
}

/// The output directory of a sweep or benchmark `name` under `out`: its shard's own when
/// sharded.
fn shard_dir(out: &Path, name: &str, shard: Option<(usize, usize)>) -> Result<PathBuf> {
    match shard {
        Some((i, n)) => out_dir(out, &[name, &format!("shard_{i}_of_{n}")]),
        None => out_dir(out, &[name]),
    }
}

fn dispatch(cli: Cli) -> Result<ExitCode> {
    hwb::supervisor::dispatch::lp::set_verbose(cli.verbose);
    hwb::budget::set_allow_large(cli.allow_large);
    // `run`, `compare` and `check` of more than a few simulated days show their progress.
    hwb::progress::set_run_progress(matches!(
        cli.cmd,
        Cmd::Run(_) | Cmd::Compare(_) | Cmd::Check(_)
    ));
    match cli.cmd {
        Cmd::Run(a) => cmd_run(a),
        Cmd::Compare(a) => cmd_compare(a),
        Cmd::Sweep(a) => cmd_sweep(a),
        Cmd::Benchmark(a) => cmd_benchmark(a),
        Cmd::BenchmarkMerge(a) => cmd_benchmark_merge(a),
        Cmd::Calibrate(a) => cmd_calibrate(a),
        Cmd::SweepMerge(a) => cmd_sweep_merge(a),
        Cmd::Plot(a) => cmd_plot(a),
        Cmd::Scenarios(a) => cmd_scenarios(a),
        Cmd::Decide(a) => cmd_decide(a),
        Cmd::Bless(a) => cmd_bless(a),
        Cmd::ForecastStudy(a) => cmd_forecast_study(a),
        Cmd::Plant(a) => cmd_plant(a),
        Cmd::Ranges => cmd_ranges(),
        Cmd::DownscaleCheck(a) => cmd_downscale_check(a),
        Cmd::Check(a) => cmd_check(a),
    }
}

/// `hwb run`.
fn cmd_run(
    RunArgs {
        scenario,
        supervisors,
        out,
        no_trace,
        trace_format,
    }: RunArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    let sc = load_scenario(scenario.as_deref())?;
    let dir = out_dir(&out, &[&sc.name, "run"])?;
    let trace_dir = (!no_trace).then(|| dir.join("traces"));
    let results = workbench::run_many_as(
        &sc,
        &supervisors,
        trace_dir.as_deref(),
        trace_format.into(),
        false,
        false,
    )?;
    workbench::write_metrics(&dir, &sc, &results)?;
    out!("{}", metrics::format_table(&rows(&results)));
    print_timing(&results);
    if workbench::streams_inputs(&sc) {
        outln!(
            "inputs streamed {} s of simulated time at a time, supervisors in lockstep",
            workbench::STREAM_SEGMENT_S
        );
    }
    let sim_s = sc.spec.time.duration_s * results.len() as f64;
    let wall = t.elapsed().as_secs_f64();
    outln!(
        "wrote {}; total {:.3} s wall for {:.0} s simulated per supervisor ({:.0}x real time overall)",
        dir.display(),
        wall,
        sc.spec.time.duration_s,
        sim_s / wall
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb compare`.
fn cmd_compare(
    CompareArgs {
        scenario,
        out,
        no_trace,
        no_figures,
        trace_format,
    }: CompareArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    let arg = scenario.clone();
    let sc = load_scenario(arg.as_deref())?;
    let dir = out_dir(&out, &[&sc.name])?;
    let command = match &scenario {
        Some(s) => format!("hwb compare {s}"),
        None => "hwb compare".to_string(),
    };
    let workbench::Comparison {
        results,
        figures: figs,
        draw_s,
    } = workbench::compare_as(
        &sc,
        &dir,
        no_trace,
        no_figures,
        &command,
        trace_format.into(),
    )?;
    out!("{}", metrics::format_table(&rows(&results)));
    print_timing(&results);
    if let Some(d) = draw_s {
        outln!("drew {} figures in {:.3} s wall", figs.len(), d);
    }
    let wall = t.elapsed().as_secs_f64();
    outln!(
        "wrote {}; total {:.3} s wall ({:.0}x real time over {} supervisors)",
        dir.display(),
        wall,
        sc.spec.time.duration_s * results.len() as f64 / wall,
        results.len()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb sweep`.
fn cmd_sweep(
    SweepArgs {
        file,
        jobs,
        shard,
        keep_traces,
        out,
        quiet,
    }: SweepArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    let (jobs, shard) = jobs_and_shard(jobs, shard.as_deref())?;
    let sweep = hwb::sweep::Sweep::load_shard(&file, shard)?;
    let dir = shard_dir(&out, &sweep.name, shard)?;
    let traces = keep_traces.then(|| dir.join("traces"));
    if let Some(d) = &traces {
        std::fs::create_dir_all(d).map_err(|e| hwb::Error::io(d, &e))?;
    }
    let opt = hwb::sweep::SweepOptions {
        jobs,
        shard,
        keep_traces: traces,
        progress: !quiet,
    };
    let results = hwb::sweep::execute(&sweep, &opt)?;
    let run_s = t.elapsed().as_secs_f64();
    let lines = hwb::sweep::summary::rows_text(&sweep, &results);
    hwb::sweep::write_outputs(&dir, &sweep, &lines, shard)?;
    if shard.is_none() {
        out!("{}", files::read_to_string(&dir.join("summary.md"))?);
    }
    let threads = jobs;
    outln!(
        "sweep {}: {} of {} runs on {threads} threads in {run_s:.2} s ({:.1} runs/s); total {:.2} s; wrote {}",
        sweep.name,
        results.len(),
        sweep.total_runs,
        results.len() as f64 / run_s.max(1e-9),
        t.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb benchmark`.
fn cmd_benchmark(
    BenchmarkArgs {
        file,
        jobs,
        shard,
        out,
        quiet,
    }: BenchmarkArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    let (jobs, shard) = jobs_and_shard(jobs, shard.as_deref())?;
    let bench = hwb::benchmark::Benchmark::load(&file, shard)?;
    let dir = shard_dir(&out, &bench.name, shard)?;
    let opt = hwb::sweep::SweepOptions {
        jobs,
        shard,
        keep_traces: None,
        progress: !quiet,
    };
    let results = hwb::sweep::execute(&bench.sweep, &opt)?;
    let run_s = t.elapsed().as_secs_f64();
    let lines = hwb::sweep::summary::rows_text(&bench.sweep, &results);
    hwb::benchmark::write_outputs(&dir, &bench, &lines, shard)?;
    if shard.is_none() {
        out!("{}", files::read_to_string(&dir.join("summary.md"))?);
    }
    outln!(
        "benchmark {}: {} of {} runs ({} test days) on {jobs} threads in {run_s:.2} s ({:.1} runs/s); total {:.2} s; wrote {}",
        bench.name,
        results.len(),
        bench.sweep.total_runs,
        bench.test.len(),
        results.len() as f64 / run_s.max(1e-9),
        t.elapsed().as_secs_f64(),
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb benchmark-merge`.
fn cmd_benchmark_merge(
    BenchmarkMergeArgs { file, shards, out }: BenchmarkMergeArgs,
) -> Result<ExitCode> {
    let bench = hwb::benchmark::Benchmark::load(&file, None)?;
    let dir = out_dir(&out, &[&bench.name])?;
    hwb::benchmark::merge(&dir, &bench, &shards)?;
    out!("{}", files::read_to_string(&dir.join("summary.md"))?);
    outln!(
        "merged {} shards ({} runs) into {}",
        shards.len(),
        bench.sweep.total_runs,
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb calibrate`.
fn cmd_calibrate(CalibrateArgs { file }: CalibrateArgs) -> Result<ExitCode> {
    let t = Instant::now();
    let (path, c) = hwb::benchmark::calibrate::calibrate(&file)?;
    for (k, v) in &c.factors {
        let ev = c.evidence.get(k).copied().unwrap_or([f64::NAN; 2]);
        outln!(
            "{k} = {v:.4} (measured {:.1} MWh, model at 1 {:.1} MWh)",
            ev[0],
            ev[1]
        );
    }
    outln!(
        "fitted on {} training days in {:.2} s; wrote {}",
        c.fitted_on.len(),
        t.elapsed().as_secs_f64(),
        path.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb sweep-merge`.
fn cmd_sweep_merge(SweepMergeArgs { file, shards, out }: SweepMergeArgs) -> Result<ExitCode> {
    let sweep = hwb::sweep::Sweep::load(&file)?;
    let dir = out_dir(&out, &[&sweep.name])?;
    hwb::sweep::merge(&dir, &sweep, &shards)?;
    out!("{}", files::read_to_string(&dir.join("summary.md"))?);
    outln!(
        "merged {} shards ({} runs) into {}",
        shards.len(),
        sweep.total_runs,
        dir.display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb plot`.
fn cmd_plot(PlotArgs { dir }: PlotArgs) -> Result<ExitCode> {
    files::confine_outputs_to(&dir).for_process();
    let (figs, wall) = hwb::report::replot(&dir)?;
    outln!(
        "drew {} figures in {:.3} s wall; wrote {}",
        figs.len(),
        wall,
        dir.join("summary.md").display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb scenarios`.
fn cmd_scenarios(ScenariosArgs { dir }: ScenariosArgs) -> Result<ExitCode> {
    let mut listed = false;
    if dir.is_dir() {
        for p in scenario_files(&dir)? {
            match Scenario::load(&p) {
                Ok(sc) => outln!("{:<24} {}", sc.name, sc.spec.description),
                Err(e) => outln!("{:<24} (invalid: {e})", p.display()),
            }
            listed = true;
        }
    }
    if !listed {
        let sc = Scenario::builtin_default()?;
        outln!("{:<24} {} (built in)", sc.name, sc.spec.description);
    }
    Ok(ExitCode::SUCCESS)
}

/// `hwb decide`.
fn cmd_decide(
    DecideArgs {
        scenario,
        supervisor,
        observation,
        state,
    }: DecideArgs,
) -> Result<ExitCode> {
    let sc = load_scenario(Some(&scenario))?;
    sc.supervisor(&supervisor)?;
    let obs_text = files::read_document(&observation)?;
    let obs = workbench::parse_observation(&sc, &obs_text).map_err(|e| e.in_file(&observation))?;
    let state = match state {
        Some(p) => {
            let t = files::read_document(&p)?;
            let v = workbench::parse_state(&sc, &supervisor, &t).map_err(|e| e.in_file(&p))?;
            Some((p, v))
        }
        None => None,
    };
    let out = hwb::workbench::decide(&sc, &supervisor, &obs, state.as_ref().map(|s| &s.1))
        .map_err(|e| match &state {
            // A state the supervisor refuses is the state file's fault.
            Some((p, _)) if e.field.as_deref().is_some_and(|f| f.starts_with("state")) => {
                e.in_file(p)
            }
            // A missing reference is the observation's.
            _ if e.field.as_deref() == Some("demand_kw") => e.in_file(&observation),
            _ => e,
        })?;
    outln!("{}", serde_json::to_string_pretty(&out)?);
    Ok(ExitCode::SUCCESS)
}

/// `hwb bless`.
fn cmd_bless(
    BlessArgs {
        scenarios,
        dir,
        baselines,
    }: BlessArgs,
) -> Result<ExitCode> {
    for sc in selected(&scenarios, &dir)? {
        let results = workbench::run_many(&sc, &[], None, false, false)?;
        let b = baseline::make(&sc, &rows(&results))?;
        let path = out_dir(&baselines, &[&format!("{}.json", sc.name)])?;
        baseline::write(&path, &b)?;
        outln!(
            "blessed {} ({} supervisors) -> {}",
            sc.name,
            results.len(),
            path.display()
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// `hwb forecast-study`.
fn cmd_forecast_study(
    ForecastStudyArgs {
        scenario,
        spreads,
        seeds,
        out,
    }: ForecastStudyArgs,
) -> Result<ExitCode> {
    let t = Instant::now();
    cli_range("--seeds", seeds as f64)?;
    for s in &spreads {
        cli_range("--spreads", *s)?;
    }
    let sc = load_scenario(Some(&scenario))?;
    let rows = workbench::forecast_study(&sc, &spreads, seeds)?;
    let md = workbench::study_markdown(&rows);
    out!("{md}");
    let csv = workbench::study_csv(&rows);
    let dir = out_dir(&out, &[&sc.name])?;
    files::write_atomic(&dir.join("forecast_study.csv"), csv.as_bytes())?;
    files::write_atomic(&dir.join("forecast_study.md"), md.as_bytes())?;
    outln!(
        "wrote {}/forecast_study.{{csv,md}} in {:.1} s",
        dir.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb plant`.
fn cmd_plant(PlantArgs { component }: PlantArgs) -> Result<ExitCode> {
    use hwb::plant::standalone as sa;
    let t = Instant::now();
    let (text, out, n) = match component {
        PlantCmd::Wind { system, cases, out } => {
            let r = sa::wind(&system, &cases)?;
            (sa::wind_csv(&r), out, r.len())
        }
        PlantCmd::Solar {
            system,
            weather,
            out,
        } => {
            let r = sa::solar(&system, &weather)?;
            (sa::solar_csv(&r), out, r.len())
        }
        PlantCmd::Battery {
            system,
            requests,
            out,
        } => {
            let r = sa::battery(&system, &requests)?;
            (sa::battery_csv(&r), out, r.len())
        }
    };
    emit(&text, out.as_deref())?;
    eprintln!(
        "{n} rows evaluated in {:.3} ms",
        t.elapsed().as_secs_f64() * 1e3
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb ranges`.
fn cmd_ranges() -> Result<ExitCode> {
    out!("{}", hwb::scenario::ranges_markdown());
    Ok(ExitCode::SUCCESS)
}

/// `hwb downscale-check`.
fn cmd_downscale_check(DownscaleCheckArgs { data, out }: DownscaleCheckArgs) -> Result<ExitCode> {
    let dir = out_dir(&out, &["downscale"])?;
    let checks = hwb::downscale::fit::checks(&data, 1.0, 5)?;
    let mut rows = Vec::new();
    for c in &checks {
        let v = &c.validation;
        outln!(
            "fitted on {} -> tested on {}: KS of 1-min ramps {:.3} ({} measured, {} generated), index variance measured {:.4} generated {:.4}; fitted on {:?} windows (clear, broken, overcast)",
            c.fitted_on,
            c.tested_on,
            v.ks_1min,
            v.measured_ramps.len(),
            v.generated_ramps.len(),
            v.measured_index_var,
            v.generated_index_var,
            c.fit.windows
        );
        rows.push(serde_json::json!({
            "fitted_on": c.fitted_on,
            "tested_on": c.tested_on,
            "ks_1min_ramps": v.ks_1min,
            "measured_index_variance": v.measured_index_var,
            "generated_index_variance": v.generated_index_var,
            "fitted_windows": c.fit.windows,
            "fitted_params": c.fit.params,
        }));
    }
    let vals: Vec<_> = checks.iter().map(|c| c.validation.clone()).collect();
    let a = hwb::report::figures::ramp_validation(&dir.join("ramps_1min.png"), &vals)?;
    // The day figure: the SRRL 2024 afternoon generated by the fit on the BSRN month.
    let day = checks
        .iter()
        .find(|c| c.tested_on.starts_with("SRRL") && c.fitted_on.starts_with("BSRN"))
        .map_or(&vals[0], |c| &c.validation);
    let b = hwb::report::figures::downscaled_day(&dir.join("day.png"), day)?;
    let json = serde_json::to_string_pretty(&serde_json::json!({
        "generated_at_dt_s": 1.0,
        "seeds": 5,
        "checks": rows
    }))
    .map_err(|e| hwb::Error::internal(e.to_string()))?;
    files::write_atomic(&dir.join("validation.json"), json.as_bytes())?;
    outln!(
        "wrote {}, {}, {}",
        a.display(),
        b.display(),
        dir.join("validation.json").display()
    );
    Ok(ExitCode::SUCCESS)
}

/// `hwb check`.
fn cmd_check(
    CheckArgs {
        scenarios,
        dir,
        baselines,
    }: CheckArgs,
) -> Result<ExitCode> {
    let mut failed = false;
    for sc in selected(&scenarios, &dir)? {
        let path = out_dir(&baselines, &[&format!("{}.json", sc.name)])?;
        let old = baseline::read(&path)?;
        let results = workbench::run_many(&sc, &[], None, false, false)?;
        let new = baseline::make(&sc, &rows(&results))?;
        let mism = baseline::compare(&old, &new);
        if old.scenario_hash != new.scenario_hash {
            outln!(
                "{}: scenario or data changed since blessing (hash {} -> {})",
                sc.name,
                old.scenario_hash,
                new.scenario_hash
            );
            failed = true;
        }
        if mism.is_empty() {
            outln!(
                "{}: {} supervisors match {}",
                sc.name,
                results.len(),
                path.display()
            );
        } else {
            failed = true;
            for m in mism {
                outln!("{}: {m}", sc.name);
            }
        }
    }
    Ok(if failed {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    })
}

fn selected(names: &[String], dir: &Path) -> Result<Vec<Scenario>> {
    if names.is_empty() {
        let files = scenario_files(dir)?;
        if files.is_empty() {
            return Err(anyhow!("no scenarios in {}", dir.display()));
        }
        files.iter().map(|p| Ok(Scenario::load(p)?)).collect()
    } else {
        names.iter().map(|n| load_scenario(Some(n))).collect()
    }
}
