//! Benchmarks: calibration on training days only, paired reports, determinism across jobs and
//! shards, and refusals.

use super::common::{root, tmp_dir};
use hwb::benchmark::{self, Benchmark};
use hwb::sweep::{SweepOptions, summary};
use std::path::{Path, PathBuf};

/// A small benchmark in `dir`: the paper_plant_day base at 60-s steps with the rule, FO and
/// day-ahead dispatch; two 2017 training days, three 2023 test days, two seeds; the 2023
/// weather from `file_2023`.
fn small(dir: &Path, file_2023: &Path) -> PathBuf {
    let data = root().join("scenarios/data");
    let mut base =
        std::fs::read_to_string(root().join("scenarios/benchmarks/paper_plant_day.toml"))
            .unwrap()
            .replace("dt_s = 1.0", "dt_s = 60.0")
            .replace("supervisory_period_s = 1.0", "supervisory_period_s = 60.0")
            .replace("../data/", &format!("{}/", data.display()));
    // Keep three supervisors.
    let cut = base
        .find("[[supervisor]]\nname = \"fo_discharging\"")
        .unwrap();
    let da = base.find("[[supervisor]]\nname = \"dispatch_da\"").unwrap();
    let ro = base
        .find("[[supervisor]]\nname = \"dispatch_rolling\"")
        .unwrap();
    base = format!("{}{}", &base[..cut], &base[da..ro]);
    std::fs::write(dir.join("base.toml"), base).unwrap();
    let text = format!(
        "base = \"base.toml\"\nreference = \"rule\"\nseeds = [1, 2]\ncalibration = \"small.calibration.toml\"\n\n\
         [weather]\n2017 = {:?}\n2023 = {:?}\n\n[split]\ntrain = [\"2017-05-10\", \"2017-09-24\"]\n\
         test = [\"2023-03-10\", \"2023-06-24\", \"2023-10-10\"]\n",
        data.join("solar/test_read_psm3.csv").display().to_string(),
        file_2023.display().to_string()
    );
    let p = dir.join("small.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn run_into(b: &Benchmark, dir: &Path, jobs: usize, shard: Option<(usize, usize)>) {
    let opt = SweepOptions {
        jobs,
        shard,
        keep_traces: None,
        progress: false,
    };
    let results = hwb::sweep::execute(&b.sweep, &opt).unwrap();
    let lines = summary::rows_text(&b.sweep, &results);
    benchmark::write_outputs(dir, b, &lines, shard).unwrap();
}

fn read(p: PathBuf) -> String {
    std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The 2023 file with every test day's GHI, DNI, DHI halved and wind doubled (rows of those
/// dates), or — `train` — the same done to 2017's training days in a copy of the 2017 file.
fn poisoned(src: &Path, dest: &Path, dates: &[(u32, u32)]) {
    let text = std::fs::read_to_string(src).unwrap();
    let mut out = String::new();
    let mut header: Vec<String> = Vec::new();
    for (i, line) in text.lines().enumerate() {
        if i == 2 {
            header = line.split(',').map(str::to_string).collect();
        }
        let cells: Vec<&str> = line.split(',').collect();
        let hit = i > 2
            && dates.iter().any(|(m, d)| {
                cells.get(1) == Some(&m.to_string().as_str())
                    && cells.get(2) == Some(&d.to_string().as_str())
            });
        if hit {
            let changed: Vec<String> = cells
                .iter()
                .enumerate()
                .map(|(j, c)| match header[j].as_str() {
                    "GHI" | "DNI" | "DHI" => format!("{}", c.parse::<f64>().unwrap() * 0.5),
                    "Wind Speed" => format!("{}", c.parse::<f64>().unwrap() * 2.0),
                    _ => c.to_string(),
                })
                .collect();
            out.push_str(&changed.join(","));
        } else {
            out.push_str(line);
        }
        out.push('\n');
    }
    std::fs::write(dest, out).unwrap();
}

#[test]
fn calibration_reads_only_training_days_and_the_benchmark_refuses_test_day_factors() {
    let dir = tmp_dir("bench_cal");
    let clean = root().join("scenarios/data/solar/test_read_psm4.csv");
    let p = small(&dir, &clean);
    let (_, a) = benchmark::calibrate::calibrate(&p).unwrap();
    assert_eq!(a.fitted_on, ["2017-05-10", "2017-09-24"]);
    let (w, s) = (a.factors["wind_efficiency"], a.factors["solar_derate"]);
    assert!(
        (0.5..=1.0).contains(&w) && (0.5..=1.0).contains(&s),
        "{a:?}"
    );
    // Poisoning the test days' weather leaves the factors unchanged, bit for bit.
    let bad = dir.join("poisoned_2023.csv");
    poisoned(&clean, &bad, &[(3, 10), (6, 24), (10, 10)]);
    let p2 = small(&dir, &bad);
    let (_, b) = benchmark::calibrate::calibrate(&p2).unwrap();
    assert_eq!(a.factors, b.factors);
    // Poisoning a training day does change them (the check can fail).
    let bad17 = dir.join("poisoned_2017.csv");
    poisoned(
        &root().join("scenarios/data/solar/test_read_psm3.csv"),
        &bad17,
        &[(5, 10)],
    );
    let t = read(p.clone()).replace(
        &root()
            .join("scenarios/data/solar/test_read_psm3.csv")
            .display()
            .to_string(),
        &bad17.display().to_string(),
    );
    let p3 = dir.join("poisoned_train.toml");
    std::fs::write(
        &p3,
        t.replace("small.calibration.toml", "p3.calibration.toml"),
    )
    .unwrap();
    let (_, c) = benchmark::calibrate::calibrate(&p3).unwrap();
    assert_ne!(a.factors, c.factors);
    // A calibration fitted on a test day is refused, naming the file and line.
    let cal = dir.join("small.calibration.toml");
    let forged = read(cal.clone()).replace("\"2017-05-10\"", "\"2023-03-10\"");
    std::fs::write(&cal, forged).unwrap();
    let e = Benchmark::load(&p, None).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("calibration"), "{e}");
    assert!(e.to_string().contains("test day"), "{e}");
    assert!(e.line.is_some());
    // Repeated seeds or supervisors, an empty supervisor list, and a calibration made for
    // another benchmark are refused, each naming its field (found by an adversarial pass).
    std::fs::write(
        &cal,
        read(cal.clone()).replace("\"2023-03-10\"", "\"2017-05-10\""),
    )
    .unwrap();
    let good = read(p.clone());
    for (edit, field) in [
        (good.replace("seeds = [1, 2]", "seeds = [1, 1]"), "seeds[1]"),
        (
            good.replace("seeds = [1, 2]", "seeds = { from = 5, to = 1 }"),
            "seeds",
        ),
        (
            good.replace(
                "reference = \"rule\"",
                "reference = \"rule\"\nsupervisors = [\"rule\", \"rule\"]",
            ),
            "supervisors[1]",
        ),
        (
            good.replace(
                "reference = \"rule\"",
                "reference = \"rule\"\nsupervisors = []",
            ),
            "supervisors",
        ),
        // Errors of the runs the benchmark generates are told in the benchmark's own keys
        // and lines, not the generated sweep's (`axes.day`, `axes.seed`).
        (
            good.replace("\"2023-10-10\"]", "\"2023-10-10\", \"2025-01-05\"]"),
            "split.test",
        ),
        (
            good.replace("seeds = [1, 2]", "seeds = { from = 0, to = 100000000 }"),
            "split.test",
        ),
        // A directory where a file is expected is named at its key.
        (good.replace("base = \"base.toml\"", "base = \".\""), "base"),
        (
            good.replace(
                "calibration = \"small.calibration.toml\"",
                "calibration = \".\"",
            ),
            "calibration",
        ),
        (
            good.replace(
                &format!("2023 = {:?}", bad.display().to_string()),
                "2023 = \".\"",
            ),
            "weather.2023",
        ),
    ] {
        assert_ne!(edit, good, "the edit for {field} applies");
        std::fs::write(&p, &edit).unwrap();
        let e = Benchmark::load(&p, None).unwrap_err();
        assert_eq!(e.field.as_deref(), Some(field), "{e}");
        assert_eq!(e.path.as_deref(), Some(p.as_path()), "{e}");
        assert!(!e.to_string().contains("axes."), "{e}");
        let key = field.split('[').next().unwrap().rsplit('.').next().unwrap();
        let line = edit
            .lines()
            .position(|l| l.trim_start().starts_with(key))
            .map(|i| i + 1);
        assert_eq!(e.line, line, "{e}");
    }
    std::fs::write(&p, &good).unwrap();
    std::fs::write(
        &cal,
        read(cal.clone()).replace("benchmark = \"small\"", "benchmark = \"other\""),
    )
    .unwrap();
    let e = Benchmark::load(&p, None).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("calibration"), "{e}");
    assert!(e.to_string().contains("other"), "{e}");
    // A split whose days overlap is refused.
    let overlap = read(p.clone()).replace("\"2023-03-10\"", "\"2017-05-10\"");
    std::fs::write(&p, overlap).unwrap();
    let e = Benchmark::load(&p, None).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("split.test"), "{e}");
}

#[test]
fn benchmark_reports_paired_statistics_the_same_across_jobs_and_shards() {
    let dir = tmp_dir("bench_det");
    let p = small(
        &dir,
        &root().join("scenarios/data/solar/test_read_psm4.csv"),
    );
    benchmark::calibrate::calibrate(&p).unwrap();
    let b = Benchmark::load(&p, None).unwrap();
    assert_eq!(
        b.sweep.total_runs,
        3 * 2 * 3,
        "3 supervisors x 3 test days x 2 seeds"
    );
    let (one, two) = (dir.join("j1"), dir.join("j2"));
    run_into(&b, &one, 1, None);
    run_into(&b, &two, 2, None);
    for f in ["runs.csv", "benchmark.csv", "benchmark.json", "summary.md"] {
        assert_eq!(
            read(one.join(f)),
            read(two.join(f)),
            "{f} differs between 1 and 2 jobs"
        );
    }
    let (s0, s1) = (dir.join("s0"), dir.join("s1"));
    run_into(&b, &s0, 1, Some((0, 2)));
    run_into(&b, &s1, 2, Some((1, 2)));
    let merged = dir.join("merged");
    benchmark::merge(&merged, &b, &[s1, s0]).unwrap();
    for f in ["runs.csv", "benchmark.csv", "benchmark.json", "summary.md"] {
        assert_eq!(
            read(one.join(f)),
            read(merged.join(f)),
            "{f} differs after the merge"
        );
    }
    // The factors reached the planner: the runs' scenario has the calibrated values.
    let run = b
        .sweep
        .runs
        .iter()
        .find(|r| r.supervisor == "dispatch_da")
        .unwrap();
    let sc = b.sweep.scenario_for(run).unwrap();
    let table = sc
        .supervisor("dispatch_da")
        .unwrap()
        .kind_table()
        .unwrap()
        .clone();
    let cal = b.calibration.as_ref().unwrap().1.factors["wind_efficiency"];
    assert_eq!(
        table.get("wind_efficiency").and_then(|v| v.as_float()),
        Some(cal)
    );
    // The paired difference is the mean over days of the per-day mean difference, recomputed
    // here from runs.csv.
    let runs = read(one.join("runs.csv"));
    let lines: Vec<Vec<&str>> = runs.lines().map(|l| l.split(',').collect()).collect();
    let c = |n: &str| lines[0].iter().position(|h| *h == n).unwrap();
    let (cs, cd, cseed, cm) = (c("supervisor"), c("day"), c("seed"), c("rmse_kw"));
    let value = |sup: &str, day: &str, seed: &str| -> f64 {
        lines[1..]
            .iter()
            .find(|l| l[cs] == sup && l[cd] == day && l[cseed] == seed)
            .unwrap()[cm]
            .parse()
            .unwrap()
    };
    let mut per_day = Vec::new();
    for d in &b.test {
        let diffs: Vec<f64> = ["1", "2"]
            .iter()
            .map(|s| value("fo_charging", d, s) - value("rule", d, s))
            .collect();
        per_day.push((diffs[0] + diffs[1]) / 2.0);
    }
    let want = per_day.iter().sum::<f64>() / per_day.len() as f64;
    let json: serde_json::Value = serde_json::from_str(&read(one.join("benchmark.json"))).unwrap();
    let fo = json["results"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r[0] == "fo_charging")
        .unwrap();
    let got = fo[1]["rmse_kw"]["paired"]["estimate"].as_f64().unwrap();
    assert!(
        (got - want).abs() <= 1e-9 * want.abs().max(1.0),
        "{got} vs {want}"
    );
    let w = hwb::stats::wilcoxon(&per_day);
    assert_eq!(
        fo[1]["rmse_kw"]["wilcoxon"]["p_value"].as_f64().unwrap(),
        w.p_value
    );
    let md = read(one.join("summary.md"));
    assert!(
        md.contains("3 test days")
            && md.contains("2 seeds per day")
            && md.contains("hwb calibrate"),
        "{md}"
    );
    assert!(one.join("figures/daily_rmse.png").is_file());
}

#[test]
fn a_calibration_without_training_days_is_refused() {
    // `hwb calibrate` needs training days; a calibration key beside `train = []` can only
    // name factors set by hand, which must not be reported as fitted.
    let dir = tmp_dir("bench_no_train");
    let p = small(
        &dir,
        &root().join("scenarios/data/solar/test_read_psm4.csv"),
    );
    let text = read(p.clone()).replace("train = [\"2017-05-10\", \"2017-09-24\"]", "train = []");
    std::fs::write(&p, text).unwrap();
    std::fs::write(
        dir.join("small.calibration.toml"),
        "benchmark = \"small\"\nfitted_on = []\n[factors]\nsolar_derate = 0.5\n",
    )
    .unwrap();
    let e = Benchmark::load(&p, None).unwrap_err().to_string();
    assert!(
        e.contains("small.toml") && e.contains("calibration") && e.contains("no training day"),
        "{e}"
    );
}
