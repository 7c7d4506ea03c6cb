//! Sweeps: expansion, determinism across job counts, shards merged to the same bytes, errors.

use super::common::{root, scenario, tmp_dir};
use hwb::sweep::{self, Sweep, SweepOptions, summary};
use std::path::{Path, PathBuf};

/// A small sweep of paper_discharging: 3 seeds, FO over a 2-value Qr grid, rolling dispatch on
/// two forecast spreads, the rule-based supervisor: 3x2 + 3x2 + 3 = 15 runs.
fn small_sweep(dir: &Path) -> PathBuf {
    let text = format!(
        "base = {:?}\nsupervisors = [\"fo_tuned\", \"dispatch_rolling\", \"rule\"]\n\n[axes]\nseed = [1, 2, 3]\nforecast_spread = [0.05, 0.3]\n\n[[axes.param]]\nsupervisor = \"fo_tuned\"\nkey = \"fo.qr\"\nvalues = [5.0, 15.0]\n",
        scenario("paper_discharging").display().to_string()
    );
    let p = dir.join("small.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run_into(sweep: &Sweep, dir: &Path, jobs: usize, shard: Option<(usize, usize)>) {
    let opt = SweepOptions {
        jobs,
        shard,
        keep_traces: None,
        progress: false,
    };
    let results = sweep::execute(sweep, &opt).unwrap();
    let lines = summary::rows_text(sweep, &results);
    hwb::sweep::write_outputs(dir, sweep, &lines, shard).unwrap();
}

fn read(p: PathBuf) -> Vec<u8> {
    std::fs::read(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[test]
fn expansion_collapses_forecast_axes_for_supervisors_without_forecasts() {
    let dir = tmp_dir("sweep_expand");
    let s = Sweep::load(&small_sweep(&dir)).unwrap();
    assert_eq!(s.runs.len(), 15);
    let count = |sup: &str| s.runs.iter().filter(|r| r.supervisor == sup).count();
    assert_eq!(
        (count("fo_tuned"), count("dispatch_rolling"), count("rule")),
        (6, 6, 3)
    );
    assert!(
        s.runs
            .iter()
            .filter(|r| r.supervisor != "dispatch_rolling")
            .all(|r| r.forecast_spread.is_none())
    );
    assert!(s.runs.iter().enumerate().all(|(i, r)| r.id == i));
    // The run's scenario carries its seed, parameters and forecast.
    let r = s
        .runs
        .iter()
        .find(|r| r.supervisor == "fo_tuned" && r.seed == 2 && r.params[0].1 == 15.0)
        .unwrap();
    let sc = s.scenario_for(r).unwrap();
    assert_eq!(sc.spec.time.seed, 2);
    assert_eq!(sc.spec.supervisor.len(), 1);
    let fo: hwb::supervisor::fo::FoParams = sc.spec.supervisor[0].params().unwrap();
    assert_eq!(fo.qr, 15.0);
    let d = s
        .runs
        .iter()
        .find(|r| r.supervisor == "dispatch_rolling" && r.forecast_spread == Some(0.3))
        .unwrap();
    let sc = s.scenario_for(d).unwrap();
    assert!(
        matches!(sc.spec.supervisor[0].forecast, Some(hwb::forecast::ForecastSpec::Noisy(p)) if p.spread_1h == 0.3)
    );
}

#[test]
fn results_do_not_depend_on_jobs_and_shards_merge_to_the_same_bytes() {
    let dir = tmp_dir("sweep_det");
    let s = Sweep::load(&small_sweep(&dir)).unwrap();
    let (one, two) = (dir.join("jobs1"), dir.join("jobs2"));
    run_into(&s, &one, 1, None);
    run_into(&s, &two, 2, None);
    let files = [
        "runs.csv",
        "summary.csv",
        "summary.md",
        "figures/box_rmse.png",
        "figures/box_shortfall.png",
    ];
    for f in files {
        assert_eq!(
            read(one.join(f)),
            read(two.join(f)),
            "{f} differs between 1 and 2 jobs"
        );
    }
    let runs = String::from_utf8(read(one.join("runs.csv"))).unwrap();
    assert_eq!(runs.lines().count(), 16, "header + 15 runs");
    // Two shards (run on different job counts), merged.
    let (a, b) = (dir.join("shard0"), dir.join("shard1"));
    run_into(&s, &a, 1, Some((0, 2)));
    run_into(&s, &b, 2, Some((1, 2)));
    assert!(!a.join("summary.md").exists(), "shards write no summary");
    let merged = dir.join("merged");
    hwb::sweep::merge(&merged, &s, &[b.clone(), a.clone()]).unwrap();
    for f in files {
        assert_eq!(
            read(one.join(f)),
            read(merged.join(f)),
            "{f} differs after the merge"
        );
    }
    // Missing, duplicated and foreign shards are refused.
    let e = hwb::sweep::merge(&dir.join("m2"), &s, std::slice::from_ref(&a)).unwrap_err();
    assert!(e.to_string().contains("missing"), "{e}");
    let e = hwb::sweep::merge(&dir.join("m3"), &s, &[a.clone(), a.clone(), b.clone()]).unwrap_err();
    assert!(e.to_string().contains("twice"), "{e}");
    // Tampered rows are refused with their file, line and field: an impossible metric, and a
    // row whose description is not the run the sweep file makes of its id.
    let runs_a = std::fs::read_to_string(a.join("runs.csv")).unwrap();
    let header: Vec<&str> = runs_a.lines().next().unwrap().split(',').collect();
    let rmse = header.iter().position(|c| *c == "rmse_kw").unwrap();
    for (bad, want) in [("1e400", "rmse_kw"), ("-5", "rmse_kw"), ("x", "rmse_kw")] {
        let t = dir.join(format!("tampered_{}", bad.len()));
        std::fs::create_dir_all(&t).unwrap();
        std::fs::copy(a.join("sweep.json"), t.join("sweep.json")).unwrap();
        let mut lines: Vec<String> = runs_a.lines().map(str::to_string).collect();
        let mut cells: Vec<String> = lines[1].split(',').map(str::to_string).collect();
        cells[rmse] = bad.to_string();
        lines[1] = cells.join(",");
        std::fs::write(t.join("runs.csv"), lines.join("\n") + "\n").unwrap();
        let e = hwb::sweep::merge(&dir.join("m5"), &s, &[t.clone(), b.clone()]).unwrap_err();
        assert_eq!(e.line, Some(2), "{e}");
        assert_eq!(e.field.as_deref(), Some(want), "{e}");
    }
    let t = dir.join("tampered_identity");
    std::fs::create_dir_all(&t).unwrap();
    std::fs::copy(a.join("sweep.json"), t.join("sweep.json")).unwrap();
    let mut lines: Vec<String> = runs_a.lines().map(str::to_string).collect();
    let mut cells: Vec<String> = lines[1].split(',').map(str::to_string).collect();
    cells[1] = "ghost".into();
    lines[1] = cells.join(",");
    std::fs::write(t.join("runs.csv"), lines.join("\n") + "\n").unwrap();
    let e = hwb::sweep::merge(&dir.join("m6"), &s, &[t, b.clone()]).unwrap_err();
    assert!(e.to_string().contains("ghost"), "{e}");
    let other_path = dir.join("other.toml");
    std::fs::write(
        &other_path,
        std::fs::read_to_string(small_sweep(&dir))
            .unwrap()
            .replace("[1, 2, 3]", "[1, 2, 4]"),
    )
    .unwrap();
    let other = Sweep::load(&other_path).unwrap();
    let e = hwb::sweep::merge(&dir.join("m4"), &other, &[a, b]).unwrap_err();
    assert!(e.to_string().contains("another sweep"), "{e}");
}

#[test]
fn the_summary_orders_groups_and_gives_quantiles() {
    let st = summary::stats(&[4.0, 1.0, 3.0, 2.0, f64::NAN]);
    assert_eq!((st.n, st.mean, st.median), (4, 2.5, 2.5));
    assert!(
        (st.p5 - 1.15).abs() < 1e-12 && (st.p95 - 3.85).abs() < 1e-12,
        "{st:?}"
    );
    let dir = tmp_dir("sweep_summary");
    let s = Sweep::load(&small_sweep(&dir)).unwrap();
    run_into(&s, &dir.join("out"), 2, None);
    let csv = String::from_utf8(read(dir.join("out/summary.csv"))).unwrap();
    let groups: Vec<String> = csv
        .lines()
        .skip(1)
        .filter(|l| l.contains(",rmse_kw,"))
        .map(|l| l.split(',').take(3).collect::<Vec<_>>().join(","))
        .collect();
    assert_eq!(
        groups,
        [
            "fo_tuned,all,",
            "fo_tuned,param:fo_tuned:fo.qr,5",
            "fo_tuned,param:fo_tuned:fo.qr,15",
            "dispatch_rolling,all,",
            "dispatch_rolling,forecast_spread,0.05",
            "dispatch_rolling,forecast_spread,0.3",
            "rule,all,",
        ]
    );
}

#[test]
fn sweep_files_are_checked_with_file_line_and_field() {
    let dir = tmp_dir("sweep_bad");
    let good = std::fs::read_to_string(small_sweep(&dir)).unwrap();
    let cases = [
        (
            good.replace("seed = [1, 2, 3]", "seed = [1, 2, 3]\nseeds = [4]"),
            "seeds",
        ),
        (good.replace("\"rule\"]", "\"nobody\"]"), "nobody"),
        (good.replace("key = \"fo.qr\"", "key = \"nope.qr\""), "nope"),
        (
            good.replace("[0.05, 0.3]", "[0.05, -1.0]"),
            "forecast_spread",
        ),
    ];
    for (i, (text, needle)) in cases.iter().enumerate() {
        let p = dir.join(format!("bad{i}.toml"));
        std::fs::write(&p, text).unwrap();
        let e = match Sweep::load(&p) {
            Err(e) => e,
            // A bad parameter key shows when the run's scenario is built.
            Ok(s) => s
                .runs
                .iter()
                .find_map(|r| s.scenario_for(r).err())
                .expect("accepted"),
        };
        let msg = e.to_string();
        assert!(
            msg.contains(needle) && msg.contains(&p.display().to_string()),
            "case {i}: {msg}"
        );
    }
    assert!(sweep::parse_shard("2/2").is_err() && sweep::parse_shard("x").is_err());
    assert_eq!(sweep::parse_shard("1/4").unwrap(), (1, 4));
}

#[test]
fn the_cli_prints_plain_progress_off_a_terminal_and_keeps_traces_when_asked() {
    let dir = tmp_dir("sweep_cli");
    let file = small_sweep(&dir);
    let out = dir.join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hwb"))
        .current_dir(root())
        .args([
            "sweep",
            file.to_str().unwrap(),
            "--jobs",
            "2",
            "--keep-traces",
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr),
    );
    assert!(o.status.success(), "{stdout}{stderr}");
    assert!(stderr.contains("sweep: 15/15 runs (100 %)"), "{stderr}");
    assert!(stdout.contains("15 of 15 runs on 2 threads"), "{stdout}");
    let traces = std::fs::read_dir(out.join("small/traces")).unwrap().count();
    assert_eq!(traces, 15);
}

/// A one-day base on the NSRDB 2017 year (60-s steps, rule only) and a sweep over days.
fn day_sweep(dir: &Path, days: &str) -> PathBuf {
    let base = std::fs::read_to_string(root().join("scenarios/long/year_2017.toml"))
        .unwrap()
        .replace("duration_s = 31536000.0", "duration_s = 86400.0")
        .replace("dt_s = 1.0", "dt_s = 60.0")
        .replace("supervisory_period_s = 1.0", "supervisory_period_s = 60.0")
        .replace(
            "../data/",
            &format!("{}/", root().join("scenarios/data").display()),
        );
    let bp = dir.join("day_base.toml");
    std::fs::write(&bp, base).unwrap();
    let text = format!(
        "base = {:?}\n\n[axes]\nday = {days}\nseed = [1, 2]\n",
        bp.display().to_string()
    );
    let p = dir.join("days.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_day_axis_runs_each_day_of_the_weather_year_and_shards_to_the_same_bytes() {
    let dir = tmp_dir("sweep_days");
    let s = Sweep::load(&day_sweep(
        &dir,
        r#"["2017-06-21", "2017-03-01..2017-03-02", "2017-12-31"]"#,
    ))
    .unwrap();
    assert_eq!(
        s.days,
        ["2017-06-21", "2017-03-01", "2017-03-02", "2017-12-31"]
    );
    assert_eq!(s.total_runs, 8, "4 days x 2 seeds x 1 supervisor");
    // Each run starts on its day at the base's clock (06:45 UTC, 23:45 local the day before).
    let sc = s.scenario_for(&s.runs[2]).unwrap();
    assert_eq!(s.runs[2].day.as_deref(), Some("2017-03-01"));
    assert_eq!(sc.spec.time.start_utc, "2017-03-01T06:45:00Z");
    let (one, two) = (dir.join("jobs1"), dir.join("jobs2"));
    run_into(&s, &one, 1, None);
    run_into(&s, &two, 2, None);
    let runs = String::from_utf8(read(one.join("runs.csv"))).unwrap();
    assert_eq!(runs, String::from_utf8(read(two.join("runs.csv"))).unwrap());
    let (a, b) = (dir.join("s0"), dir.join("s1"));
    run_into(&s, &a, 2, Some((0, 3)));
    run_into(&s, &b, 1, Some((1, 3)));
    let c = dir.join("s2");
    run_into(&s, &c, 1, Some((2, 3)));
    let merged = dir.join("merged");
    hwb::sweep::merge(&merged, &s, &[c, a, b]).unwrap();
    assert_eq!(
        runs,
        String::from_utf8(read(merged.join("runs.csv"))).unwrap()
    );
    // The day column, and days whose weather differs give different results (June against
    // March: the demand profile is the same, the sun is not).
    let lines: Vec<&str> = runs.lines().collect();
    assert!(
        lines[0].starts_with("id,supervisor,day,seed,"),
        "{}",
        lines[0]
    );
    let rmse_col = lines[0]
        .split(',')
        .position(|c| c == "curtailment_mwh")
        .unwrap();
    let cell = |i: usize, c: usize| lines[i].split(',').nth(c).unwrap().to_string();
    assert_eq!(cell(1, 2), "2017-06-21");
    assert_ne!(cell(1, rmse_col), cell(3, rmse_col));
}

#[test]
fn day_axes_are_checked_before_anything_runs() {
    let dir = tmp_dir("sweep_days_bad");
    for (days, field) in [
        (r#"["2017-06-21", "2017-02-30"]"#, "axes.day[1]"),
        (r#"["2017-06-21", "2017-06-20..2017-06-22"]"#, "axes.day[1]"),
        (r#""1800-01-01..2200-12-31""#, "axes.day"),
        (r#"["2017-07-01..2017-06-01"]"#, "axes.day[0]"),
    ] {
        let e = Sweep::load(&day_sweep(&dir, days)).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(field), "{days}: {e}");
        assert!(e.line.is_some(), "{days}: {e}");
    }
    // A directory where a file is expected (base, a weather year) is named at its key.
    let good = std::fs::read_to_string(day_sweep(&dir, r#"["2017-06-21"]"#)).unwrap();
    let p = dir.join("days.toml");
    let base_line = good.lines().next().unwrap().to_string();
    for (text, field, line) in [
        (good.replace(&base_line, "base = \".\""), "base", 1),
        (
            format!("{good}\n[weather]\n2017 = \".\"\n"),
            "weather.2017",
            good.lines().count() + 3,
        ),
    ] {
        std::fs::write(&p, text).unwrap();
        let e = Sweep::load(&p).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(field), "{e}");
        assert_eq!(e.line, Some(line), "{e}");
        assert!(e.to_string().contains("directory"), "{e}");
    }
    // A day the weather year does not cover is refused when its run builds its inputs, in the
    // sweep file's terms (not the base's `time.start_utc`, which the day replaced): the day
    // axis when the base's own weather is used, the year's weather file when one is named.
    let p = day_sweep(&dir, r#"["2018-02-01"]"#);
    let s = Sweep::load(&p).unwrap();
    let e = hwb::sweep::execute(&s, &SweepOptions::default()).unwrap_err();
    assert_eq!(
        (e.field.as_deref(), e.path.as_deref(), e.line),
        (Some("axes.day"), Some(p.as_path()), Some(4)),
        "{e}"
    );
    assert!(e.to_string().contains("2018-02-01"), "{e}");
    let text = std::fs::read_to_string(&p).unwrap();
    let psm3 = root().join("scenarios/data/solar/test_read_psm3.csv");
    std::fs::write(
        &p,
        format!(
            "{text}\n[weather]\n2018 = {:?}\n",
            psm3.display().to_string()
        ),
    )
    .unwrap();
    let s = Sweep::load(&p).unwrap();
    let e = hwb::sweep::execute(&s, &SweepOptions::default()).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("weather.2018"), "{e}");
    assert_eq!(e.line, Some(text.lines().count() + 3), "{e}");
}
