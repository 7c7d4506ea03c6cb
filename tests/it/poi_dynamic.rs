//! The time-varying export limit (`[plant.dynamic_limit]`, hycon's
//! `dynamic_interconnect_limit`): read as a schedule, folded with the static limit, carried by
//! each observation, planned around by the planners, respected by every supervisor.

use super::common::{assert_error, root, run_in_memory, scenario, tmp_dir};
use hwb::workbench::{decide, parse_observation};
use hwb::{ErrorKind, Scenario};
use std::path::Path;

/// `tiny` (2 turbines, 5 MW PV, 120 s at 0.5 s from 19:00:00Z, demand 6 -> 9 MW at 60 s) with
/// a static limit and a dynamic one from `file` (`extra` lines added to its table).
fn tiny_with(static_kw: Option<f64>, file: &Path, extra: &str) -> Result<Scenario, hwb::Error> {
    let path = root().join("scenarios/tiny.toml");
    let tiny = std::fs::read_to_string(&path).unwrap();
    let limit = static_kw.map_or(String::new(), |l| {
        format!("interconnect_limit_kw = {l:?}\n")
    });
    let plant = format!(
        "[plant]\n{limit}[plant.dynamic_limit]\npath = {:?}\n{extra}\n",
        file.display().to_string()
    );
    Scenario::from_text(
        &tiny.replacen("[wind]\n", &format!("{plant}[wind]\n"), 1),
        &path,
    )
}

const SCHEDULE: &str = "time_utc,interconnect_limit_kw\n\
                        2024-06-24T18:59:00Z,8000\n\
                        2024-06-24T19:00:30Z,5000\n\
                        2024-06-24T19:01:00Z,7000\n";

#[test]
fn the_schedule_holds_each_value_from_its_stamp_and_folds_in_the_static_limit() {
    let dir = tmp_dir("dynlimit_hold");
    let f = dir.join("limit.csv");
    std::fs::write(&f, SCHEDULE).unwrap();
    // Hold (default): before 30 s the file says 8 MW, the static 6 MW binds; from 30 s 5 MW;
    // from 60 s the file's 7 MW, the static 6 MW again.
    let sc = tiny_with(Some(6000.0), &f, "").unwrap();
    let x = hwb::build_inputs(&sc).unwrap();
    let at = |t: f64| x.poi_limit_kw[(t / 0.5) as usize];
    assert_eq!(
        (at(0.0), at(29.5), at(30.0), at(59.5), at(60.0), at(119.5)),
        (6000.0, 6000.0, 5000.0, 5000.0, 6000.0, 6000.0)
    );
    // Without a static limit the file's own values.
    let sc = tiny_with(None, &f, "").unwrap();
    let x = hwb::build_inputs(&sc).unwrap();
    assert_eq!(
        (x.poi_limit_kw[0], x.poi_limit_kw[240 - 1]),
        (8000.0, 7000.0)
    );
    // Planners read the tightest limit inside a period: [20, 40) s holds the 5 MW order.
    assert_eq!(x.poi_limit_min(20.0, 40.0), 5000.0);
    assert_eq!(x.poi_limit_min(0.0, 30.0), 8000.0);
    assert_eq!(x.poi_limit_min(60.0, 120.0), 7000.0);
    // Linear: the file must then cover the run (it ends at 60 s of 120): refused at its time
    // column, naming the file; covered, the limit runs linearly between the stamps.
    let e =
        hwb::build_inputs(&tiny_with(None, &f, "interpolation = \"linear\"").unwrap()).unwrap_err();
    assert_eq!(e.kind, ErrorKind::Coverage, "{e}");
    assert_eq!(e.path.as_deref(), Some(f.as_path()), "{e}");
    assert_eq!(e.field.as_deref(), Some("time_utc"), "{e}");
    std::fs::write(&f, format!("{SCHEDULE}2024-06-24T19:03:00Z,7000\n")).unwrap();
    let x = hwb::build_inputs(&tiny_with(None, &f, "interpolation = \"linear\"").unwrap()).unwrap();
    // 15 s is 75 of the 90 s from 8 MW (-60 s) to 5 MW (30 s): 8000 - 3000 * 75 / 90 = 5500.
    assert!(
        (x.poi_limit_kw[30] - 5500.0).abs() < 1e-9,
        "{}",
        x.poi_limit_kw[30]
    );
    // 40 s: a third of the way from 5 MW to 7 MW.
    assert!((x.poi_limit_kw[80] - 5000.0 - 2000.0 / 3.0).abs() < 1e-9);
    // Seconds after an anchor: the same schedule written as offsets from 18:59:00Z.
    std::fs::write(&f, "t,limit\n0,8000\n90,5000\n120,7000\n").unwrap();
    let sc = tiny_with(
        Some(6000.0),
        &f,
        "time_column = \"t\"\nlimit_column = \"limit\"\ntime_format = \"seconds\"\nanchor_utc = \"2024-06-24T18:59:00Z\"",
    )
    .unwrap();
    let x = hwb::build_inputs(&sc).unwrap();
    assert_eq!(
        (x.poi_limit_kw[59], x.poi_limit_kw[60], x.poi_limit_kw[120]),
        (6000.0, 5000.0, 6000.0)
    );
}

#[test]
fn a_bad_schedule_is_refused_at_its_file_line_and_field() {
    let dir = tmp_dir("dynlimit_bad");
    let f = dir.join("limit.csv");
    // Beginning after the run's start: no limit would be in force before it.
    std::fs::write(
        &f,
        "time_utc,interconnect_limit_kw\n2024-06-24T19:00:10Z,5000\n",
    )
    .unwrap();
    let e = hwb::build_inputs(&tiny_with(None, &f, "").unwrap()).unwrap_err();
    assert_error(&e, ErrorKind::Coverage, &f, Some(2), Some("time_utc"));
    // A negative limit, a value past the ceiling, a NaN, a repeated stamp.
    for (row, kind) in [
        ("-1", ErrorKind::OutOfRange),
        ("2e7", ErrorKind::OutOfRange),
        ("NaN", ErrorKind::NonFinite),
    ] {
        std::fs::write(
            &f,
            format!("time_utc,interconnect_limit_kw\n2024-06-24T18:00:00Z,5000\n2024-06-24T19:00:00Z,{row}\n"),
        )
        .unwrap();
        let e = hwb::build_inputs(&tiny_with(None, &f, "").unwrap()).unwrap_err();
        assert_error(&e, kind, &f, Some(3), Some("interconnect_limit_kw"));
    }
    std::fs::write(
        &f,
        "time_utc,interconnect_limit_kw\n2024-06-24T18:00:00Z,5000\n2024-06-24T18:00:00Z,4000\n",
    )
    .unwrap();
    let e = hwb::build_inputs(&tiny_with(None, &f, "").unwrap()).unwrap_err();
    assert_error(&e, ErrorKind::DuplicateTime, &f, Some(3), Some("time_utc"));
    // A column the file does not have, named.
    let e = hwb::build_inputs(&tiny_with(None, &f, "limit_column = \"mw\"").unwrap()).unwrap_err();
    assert_eq!(e.kind, ErrorKind::MissingColumn, "{e}");
    assert!(e.to_string().contains("mw"), "{e}");
    // An unknown key or an unknown interpolation in the table: refused at its line.
    let tiny = root().join("scenarios/tiny.toml");
    for extra in ["interpolate = \"linear\"", "interpolation = \"cubic\""] {
        let e = tiny_with(None, &f, extra).unwrap_err();
        assert_eq!(e.path.as_deref(), Some(tiny.as_path()), "{e}");
        assert!(e.line.is_some(), "{e}");
    }
}

/// Per supervisor from the trace: the largest export above the limit in force, kW, the time
/// above it, s, and the time above it by more than 1 % of it, s.
fn excess_profile(r: &hwb::workbench::RunResult, dt_s: f64) -> (f64, f64, f64) {
    let rows = &r.trace.as_ref().unwrap().rows;
    let (mut worst, mut above, mut above_1pct) = (0.0_f64, 0.0, 0.0);
    for x in rows {
        let limit = x.plant.poi_limit_kw.unwrap();
        let over = x.plant.plant_kw - limit;
        assert!((x.plant.poi_excess_kw - over.max(0.0)).abs() < 1e-6);
        worst = worst.max(over);
        if over > 1e-6 {
            above += dt_s;
        }
        if over > 0.01 * limit {
            above_1pct += dt_s;
        }
    }
    (worst, above, above_1pct)
}

#[test]
fn every_supervisor_follows_an_operators_curtailment_order() {
    // The shipped scenario: a 45 MW static limit, an order to 32 MW at 8 min, 38 MW at 18 min,
    // released at 25 min, with ~60-110 MW of wind and sun: an unaware plant would export
    // ~60 MW above the limit (far more than 10 MWh over the half hour).
    let sc = Scenario::load(&scenario("poi_limit")).unwrap();
    let inputs = hwb::build_inputs(&sc).unwrap();
    let at = |t: f64| inputs.poi_limit_kw[(t / 0.03).round() as usize];
    assert_eq!(
        (at(0.0), at(479.97), at(480.0), at(1080.0), at(1500.0)),
        (45_000.0, 45_000.0, 32_000.0, 38_000.0, 45_000.0)
    );
    let mut kinds = std::collections::BTreeSet::new();
    for e in &sc.spec.supervisor {
        kinds.insert(e.kind_name());
        let r = run_in_memory(&sc, &inputs, &e.name);
        let excess = r.metrics.poi_excess_mwh.unwrap();
        let (worst, above, above_1pct) = excess_profile(&r, 0.03);
        // hycon 0.6's Baseline rules know no limit (hwb caps their reference; their filter and
        // curtail branch overshoot it, as with a static limit). hycon 0.8's Generic rules act
        // on the last period's measurements: each fall of the limit leaves one period (1 s)
        // of overshoot, and while the sun rises they stay a few kW above it most of the time
        // (measured: 13 MW for 0.15 s at the order, ~1,590 s above by 44 kW on average, 7 s
        // by more than 1 %). The others: start-up only.
        let (bound_mwh, bound_s, bound_1pct_s) = match e.name.as_str() {
            "rule" => (1.0, f64::INFINITY, f64::INFINITY),
            "rule_generic" => (0.05, f64::INFINITY, 10.0),
            _ => (0.002, 1.0, 1.0),
        };
        assert!(
            excess < bound_mwh && above <= bound_s && above_1pct <= bound_1pct_s,
            "{}: {excess} MWh above the limit, worst {worst} kW, {above} s above it, \
             {above_1pct} s by more than 1 %",
            e.name
        );
        // Tracking is scored against min(demand, limit in force): far below the ~12 MW an
        // error against the unreachable demand would be.
        if e.name != "rule" {
            assert!(
                r.metrics.rmse_kw < 3000.0,
                "{}: {}",
                e.name,
                r.metrics.rmse_kw
            );
        }
    }
    for k in ["rule_based", "fo", "fo_switching", "dispatch"] {
        assert!(kinds.contains(k), "{k} not in {kinds:?}");
    }
}

#[test]
fn decide_takes_the_limit_from_the_observation_or_the_schedule() {
    let sc = Scenario::load(&scenario("poi_limit")).unwrap();
    let weather = "\"wind_speed_mps\": 8.0, \"wind_dir_deg\": 164.88, \"ghi_w_m2\": 1000.0, \
                   \"dni_w_m2\": 900.0, \"dhi_w_m2\": 100.0, \"air_temp_c\": 30.0";
    let obs = |t: f64, limit: &str| {
        format!(
            "{{\"t_s\": {t:?}, \"demand_kw\": 50000.0, \"wind_kw\": 25000.0, \"solar_kw\": 15000.0, \
             \"battery_kw\": 0.0, \"soc\": 0.5, {weather}{limit}}}"
        )
    };
    let battery = |text: &str| {
        let o = parse_observation(&sc, text).unwrap();
        decide(&sc, "rule_generic", &o, None)
            .unwrap()
            .components
            .battery_kw
    };
    // At 10 min the schedule orders 32 MW: R = 32 MW, so the battery is asked 32 - 40 = -8 MW.
    assert_eq!(battery(&obs(600.0, "")), -8000.0);
    // Before the order the static 45 MW: R = 45 MW, the battery 45 - 40 = +5 MW.
    assert_eq!(battery(&obs(60.0, "")), 5000.0);
    // An observation's own dynamic limit is the one in force (hycon's
    // `dynamic_interconnect_limit`), still under the static limit.
    assert_eq!(
        battery(&obs(60.0, ", \"interconnect_limit_kw\": 36000.0")),
        -4000.0
    );
    assert_eq!(
        battery(&obs(60.0, ", \"interconnect_limit_kw\": 90000.0")),
        5000.0
    );
    assert_eq!(
        battery(&obs(600.0, ", \"interconnect_limit_kw\": null")),
        -8000.0
    );
    // A negative limit is refused at its line and field.
    let e = parse_observation(&sc, &obs(60.0, ",\n\"interconnect_limit_kw\": -5.0")).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("interconnect_limit_kw"), "{e}");
    assert_eq!(e.line, Some(2), "{e}");
    // Every kind decides under it: FO's, dispatch's and the selectors' load paths stay within
    // the order.
    // (The rules' set points are component references that leave the battery to absorb the
    // generators' headroom: their load paths are no export bound, checked above instead.)
    for e in sc
        .spec
        .supervisor
        .iter()
        .filter(|e| e.kind_name() != "rule_based")
    {
        let o = parse_observation(&sc, &obs(600.0, "")).unwrap();
        let sp = decide(&sc, &e.name, &o, None).unwrap().decision.set_points;
        let load = sp.wind_to_load_kw + sp.solar_to_load_kw + sp.battery_to_load_kw;
        assert!(load <= 32_000.0 + 1e-6, "{}: {load}", e.name);
    }
}

#[test]
fn the_dispatch_lp_keeps_each_period_under_its_own_limit() {
    use hwb::supervisor::dispatch::lp::{BatteryLp, DispatchLp, LpBackend, Period, Weights};
    // 40 MW demand, 50 MW of wind; the second period's order is 30 MW, so 20 MW must be stored
    // or curtailed there, 10 MW in the others (a 45 MW static limit is not binding on 40).
    let periods: Vec<Period> = [f64::INFINITY, 30_000.0, 60_000.0]
        .iter()
        .map(|&l| Period {
            demand_kw: 40_000.0,
            wind_kw: 50_000.0,
            solar_kw: 0.0,
            limit_kw: l,
        })
        .collect();
    let lp = DispatchLp {
        periods,
        dt_h: 0.25,
        lengths: Vec::new(),
        battery: Some(BatteryLp {
            e0_kwh: 40_000.0,
            e_min_kwh: 8_000.0,
            e_max_kwh: 72_000.0,
            e_target_kwh: 40_000.0,
            charge_kw: 20_000.0,
            discharge_kw: 20_000.0,
            eta_c: 1.0,
            eta_d: 1.0,
        }),
        weights: Weights::default(),
        no_simultaneous: true,
        modes: None,
        limit_kw: Some(45_000.0),
    };
    let plan = lp.solve(LpBackend::Highs, 10.0).unwrap();
    let load: Vec<f64> = plan
        .periods
        .iter()
        .map(|p| p.wind_to_load_kw + p.solar_to_load_kw + p.battery_to_load_kw)
        .collect();
    assert!((load[0] - 40_000.0).abs() < 1e-3, "{load:?}");
    assert!((load[1] - 30_000.0).abs() < 1e-3, "{load:?}");
    assert!((load[2] - 40_000.0).abs() < 1e-3, "{load:?}");
}

/// Runs `hwb` with `args`; returns (success, stdout, stderr).
fn hwb_cli(args: &[&str]) -> (bool, String, String) {
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hwb"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn a_run_without_demand_under_a_schedule_reports_no_tracking_and_counts_its_runs() {
    // tiny without [demand], the Generic rules, the schedule as the only limit: the limit is
    // the reference; the trace keeps no demand, the tables print dashes, not NaN, and a sweep
    // counts its runs and reports the export above the limit.
    let dir = tmp_dir("dynlimit_nodemand");
    let f = dir.join("limit.csv");
    std::fs::write(&f, SCHEDULE).unwrap();
    let tiny = std::fs::read_to_string(root().join("scenarios/tiny.toml")).unwrap();
    let cut = tiny.find("[demand.step]").unwrap();
    let end = tiny.find("[[supervisor]]").unwrap();
    let text = format!("{}{}", &tiny[..cut], &tiny[end..])
        .replace(
            "filter_init = \"first_measurement\"",
            "variant = \"generic\"",
        )
        .replace("name = \"tiny\"", "name = \"nodemand\"")
        .replace(
            "\"data/",
            &format!("\"{}/", root().join("scenarios/data").display()),
        )
        .replacen(
            "[wind]\n",
            &format!(
                "[plant.dynamic_limit]\npath = {:?}\n\n[wind]\n",
                f.display().to_string()
            ),
            1,
        );
    let file = dir.join("nodemand.toml");
    std::fs::write(&file, &text).unwrap();
    let out = dir.join("out");
    let (ok, _, err) = hwb_cli(&[
        "compare",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let trace = std::fs::read_to_string(out.join("nodemand/traces/rule.csv")).unwrap();
    let head: Vec<&str> = trace.lines().next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    for row in trace.lines().skip(1).take(100) {
        let cells: Vec<&str> = row.split(',').collect();
        assert_eq!(cells[col("demand_kw")], "", "{row}");
        // The error is against the limit in force, the reference.
        let (p, l, e): (f64, f64, f64) = (
            cells[col("plant_kw")].parse().unwrap(),
            cells[col("poi_limit_kw")].parse().unwrap(),
            cells[col("error_kw")].parse().unwrap(),
        );
        assert!((e - (p - l)).abs() < 1e-6, "{row}");
    }
    let md = std::fs::read_to_string(out.join("nodemand/summary.md")).unwrap();
    assert!(!md.contains("NaN") && !md.contains("inf"), "{md}");
    assert!(md.contains("the run has no demand"), "{md}");
    // A sweep over two seeds: two runs, the POI columns filled.
    let sweep = dir.join("sw.toml");
    std::fs::write(
        &sweep,
        format!(
            "base = {:?}\n\n[axes]\nseed = {{ from = 1, to = 2 }}\n",
            file.display().to_string()
        ),
    )
    .unwrap();
    let (ok, _, err) = hwb_cli(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(ok, "{err}");
    let sdir = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .find(|p| p.join("runs.csv").exists())
        .unwrap();
    let runs = std::fs::read_to_string(sdir.join("runs.csv")).unwrap();
    let head: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    let c = head.iter().position(|h| *h == "poi_excess_mwh").unwrap();
    assert_eq!(runs.lines().count(), 3, "{runs}");
    for row in runs.lines().skip(1) {
        assert!(
            row.split(',').nth(c).unwrap().parse::<f64>().is_ok(),
            "{row}"
        );
    }
    let md = std::fs::read_to_string(sdir.join("summary.md")).unwrap();
    assert!(md.contains("| rule | all |  | 2 |"), "{md}");
    assert!(md.contains("POI excess MWh") && !md.contains("NaN"), "{md}");
}

#[test]
fn hostile_schedules_and_plant_tables_are_refused_where_they_are_written() {
    let dir = tmp_dir("dynlimit_hostile");
    let f = dir.join("limit.csv");
    // A column named twice: which is meant?
    std::fs::write(
        &f,
        "time_utc,interconnect_limit_kw,interconnect_limit_kw\n2024-06-24T18:00:00Z,5000,9000\n",
    )
    .unwrap();
    let e = hwb::build_inputs(&tiny_with(None, &f, "").unwrap()).unwrap_err();
    assert_error(
        &e,
        ErrorKind::InvalidValue,
        &f,
        Some(1),
        Some("interconnect_limit_kw"),
    );
    assert!(e.to_string().contains("twice"), "{e}");
    // Seconds that leave the years an ISO stamp may carry.
    std::fs::write(&f, "t,interconnect_limit_kw\n-1e15,5000\n").unwrap();
    let e = hwb::build_inputs(
        &tiny_with(None, &f, "time_column = \"t\"\ntime_format = \"seconds\"").unwrap(),
    )
    .unwrap_err();
    assert_error(&e, ErrorKind::BadTimestamp, &f, Some(2), Some("t"));
    // A huge cell is quoted by its start only.
    std::fs::write(
        &f,
        format!(
            "time_utc,interconnect_limit_kw\n2024-06-24T18:00:00Z,{}\n",
            "3".repeat(100_000)
        ),
    )
    .unwrap();
    let e = hwb::build_inputs(&tiny_with(None, &f, "").unwrap()).unwrap_err();
    assert!(e.to_string().len() < 1000, "{} bytes", e.to_string().len());
    // A missing file or a directory is named at the key that names it, with its line.
    let tiny = root().join("scenarios/tiny.toml");
    for p in [dir.join("nope.csv"), dir.clone()] {
        let e = tiny_with(None, &p, "").unwrap_err();
        assert_eq!(e.kind, ErrorKind::Io, "{e}");
        assert_eq!(e.path.as_deref(), Some(tiny.as_path()), "{e}");
        assert_eq!(e.field.as_deref(), Some("plant.dynamic_limit.path"), "{e}");
        assert!(e.line.is_some(), "{e}");
    }
    // A clip with nothing to clip at.
    let text = std::fs::read_to_string(&tiny).unwrap().replacen(
        "[wind]\n",
        "[plant]\nenforce = true\n\n[wind]\n",
        1,
    );
    let e = Scenario::from_text(&text, &tiny).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("plant.enforce"), "{e}");
    // An order to export nothing: shares of a zero reference are absent, not 0 %.
    std::fs::write(
        &f,
        "time_utc,interconnect_limit_kw\n2024-06-24T18:00:00Z,0\n",
    )
    .unwrap();
    let sc = tiny_with(None, &f, "").unwrap();
    let x = hwb::build_inputs(&sc).unwrap();
    let r = run_in_memory(&sc, &x, "rule");
    assert!(
        r.metrics.rmse_kw.is_finite() && r.metrics.rmse_pct.is_nan(),
        "{:?}",
        r.metrics
    );
}
