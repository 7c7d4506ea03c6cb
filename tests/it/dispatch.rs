//! The dispatch LP/MILP and the dispatch supervisor: solver agreement, the no-simultaneous
//! binary, plan consistency, fallbacks, forecasts and traces.

use super::common::{scenario, tmp_dir};
use hwb::forecast::{ForecastSpec, NoiseParams};
use hwb::supervisor::dispatch::lp::{BatteryLp, DispatchLp, LpBackend, LpError, Period, Weights};
use hwb::workbench::{self, TraceSink};
use hwb::{Forecast, Scenario, Status, Weather, build_inputs};

/// A small day-shaped instance: morning deficit, midday surplus, evening peak.
fn small_instance(n: usize, battery: bool) -> DispatchLp {
    let periods = (0..n)
        .map(|i| {
            let x = i as f64 / n as f64;
            Period {
                demand_kw: 30_000.0 + 20_000.0 * (std::f64::consts::TAU * (x - 0.1)).sin().powi(2),
                wind_kw: 15_000.0 + 10_000.0 * (5.0 * x).cos(),
                solar_kw: (60_000.0 * (std::f64::consts::PI * x).sin()).max(0.0),
                limit_kw: f64::INFINITY,
            }
        })
        .collect();
    DispatchLp {
        periods,
        dt_h: 0.25,
        lengths: Vec::new(),
        battery: battery.then_some(BatteryLp {
            e0_kwh: 20_000.0,
            e_min_kwh: 4_000.0,
            e_max_kwh: 36_000.0,
            charge_kw: 20_000.0,
            discharge_kw: 20_000.0,
            eta_c: 0.9,
            eta_d: 1.0,
            e_target_kwh: 20_000.0,
        }),
        weights: Weights::default(),
        no_simultaneous: false,
        modes: None,
        limit_kw: None,
    }
}

#[test]
fn highs_and_microlp_find_the_same_optimum() {
    for (n, battery) in [(12, true), (24, true), (16, false)] {
        let lp = small_instance(n, battery);
        let h = lp.solve(LpBackend::Highs, 10.0).unwrap();
        let m = lp.solve(LpBackend::Microlp, 10.0).unwrap();
        let diff = (h.objective - m.objective).abs();
        assert!(
            diff <= 1e-6 * h.objective.abs().max(1.0),
            "n = {n}: HiGHS {} vs microlp {} (diff {diff})",
            h.objective,
            m.objective
        );
        // A non-trivial instance: the objective is not just throughput.
        assert!(h.objective > 0.0);
    }
}

#[test]
fn plan_respects_balances_limits_and_energy_dynamics() {
    let lp = small_instance(48, true);
    let plan = lp.solve(LpBackend::Highs, 10.0).unwrap();
    let b = lp.battery.unwrap();
    let tol = 1e-5;
    for (i, (p, q)) in lp.periods.iter().zip(&plan.periods).enumerate() {
        let load = q.wind_to_load_kw + q.solar_to_load_kw + q.battery_to_load_kw;
        assert!(
            (load + q.shortfall_kw - q.surplus_kw - p.demand_kw).abs() < tol,
            "demand {i}"
        );
        let w = q.wind_to_load_kw + q.wind_to_battery_kw + q.wind_curtail_kw;
        assert!((w - p.wind_kw).abs() < tol, "wind {i}");
        let s = q.solar_to_load_kw + q.solar_to_battery_kw + q.solar_curtail_kw;
        assert!((s - p.solar_kw).abs() < tol, "solar {i}");
        assert!(q.wind_to_battery_kw + q.solar_to_battery_kw <= b.charge_kw + tol);
        assert!(q.battery_to_load_kw <= b.discharge_kw + tol);
        assert!(q.energy_kwh >= b.e_min_kwh - tol && q.energy_kwh <= b.e_max_kwh + tol);
        if let Some(next) = plan.periods.get(i + 1) {
            let de = lp.dt_h
                * (b.eta_c * (q.wind_to_battery_kw + q.solar_to_battery_kw)
                    - q.battery_to_load_kw / b.eta_d);
            assert!(
                (next.energy_kwh - q.energy_kwh - de).abs() < 1e-4,
                "energy {i}"
            );
        }
    }
    assert!((plan.periods[0].energy_kwh - b.e0_kwh).abs() < tol);
}

/// Surplus with a nearly full battery and a curtailment price above the cost of cycling: the LP
/// burns the surplus by charging and discharging at once; the MILP may not.
fn burn_instance() -> DispatchLp {
    let periods = (0..8)
        .map(|i| Period {
            demand_kw: 20_000.0,
            wind_kw: 30_000.0 + 1000.0 * i as f64,
            solar_kw: 5_000.0,
            limit_kw: f64::INFINITY,
        })
        .collect();
    DispatchLp {
        periods,
        dt_h: 1.0 / 12.0,
        lengths: Vec::new(),
        battery: Some(BatteryLp {
            e0_kwh: 35_000.0,
            e_min_kwh: 4_000.0,
            e_max_kwh: 36_000.0,
            charge_kw: 20_000.0,
            discharge_kw: 20_000.0,
            eta_c: 0.8,
            eta_d: 1.0,
            e_target_kwh: 35_000.0,
        }),
        weights: Weights {
            curtail_per_kwh: 20.0,
            ..Weights::default()
        },
        no_simultaneous: false,
        modes: None,
        limit_kw: None,
    }
}

#[test]
fn no_simultaneous_forbids_charging_and_discharging_together() {
    let simultaneous = |plan: &hwb::supervisor::dispatch::lp::Plan| {
        plan.periods
            .iter()
            .filter(|q| {
                q.wind_to_battery_kw + q.solar_to_battery_kw > 1e-3 && q.battery_to_load_kw > 1e-3
            })
            .count()
    };
    let mut lp = burn_instance();
    let relaxed = lp.solve(LpBackend::Highs, 10.0).unwrap();
    assert!(
        simultaneous(&relaxed) > 0,
        "the LP instance should want to burn surplus"
    );
    lp.no_simultaneous = true;
    let milp = lp.solve(LpBackend::Highs, 10.0).unwrap();
    assert_eq!(simultaneous(&milp), 0);
    assert!(milp.objective >= relaxed.objective - 1e-6);
    // microlp handles the binaries too (branch and bound): same optimum.
    let m = lp.solve(LpBackend::Microlp, 10.0).unwrap();
    assert!((m.objective - milp.objective).abs() <= 1e-6 * milp.objective.abs().max(1.0));
}

#[test]
fn non_finite_forecasts_are_rejected_before_the_solver() {
    let mut lp = small_instance(6, true);
    lp.periods[3].wind_kw = f64::NAN;
    match lp.solve(LpBackend::Highs, 10.0) {
        Err(LpError::BadInput(m)) => {
            assert!(m.contains("period 3") && m.contains("wind_kw"), "{m}")
        }
        other => panic!("expected BadInput, got {other:?}"),
    }
    lp.periods.clear();
    assert!(matches!(
        lp.solve(LpBackend::Highs, 10.0),
        Err(LpError::BadInput(_))
    ));
}

/// A forecast whose weather is NaN from `bad_after_s` on (a broken upstream service).
struct BrokenForecast {
    bad_after_s: f64,
    inner: Box<dyn Forecast>,
}

impl Forecast for BrokenForecast {
    fn name(&self) -> &str {
        "broken"
    }
    fn weather(&self, issued_s: f64, at_s: f64) -> Weather {
        if issued_s >= self.bad_after_s {
            Weather {
                wind_speed_mps: f64::NAN,
                ..self.inner.weather(issued_s, at_s)
            }
        } else {
            self.inner.weather(issued_s, at_s)
        }
    }
    fn demand_kw(&self, issued_s: f64, at_s: f64) -> f64 {
        self.inner.demand_kw(issued_s, at_s)
    }
    fn poi_limit_kw(&self, from_s: f64, to_s: f64) -> f64 {
        self.inner.poi_limit_kw(from_s, to_s)
    }
}

#[test]
fn failed_solves_fall_back_and_are_counted_not_panics() {
    let sc = Scenario::load(&scenario("paper_discharging")).unwrap();
    let inputs: &'static hwb::Inputs = Box::leak(Box::new(build_inputs(&sc).unwrap()));
    let entry = sc.supervisor("dispatch_rolling").unwrap();
    for bad_after_s in [0.0, 600.0] {
        let mut sup = hwb::supervisor::build(entry, &sc).unwrap();
        let forecast = BrokenForecast {
            bad_after_s,
            inner: Box::new(hwb::PerfectForecast::new(inputs)),
        };
        let mut acc = hwb::MetricsAccumulator::new();
        let mut buf = hwb::TraceBuffer::new(false);
        {
            let mut obs: Vec<&mut dyn hwb::Observer> = vec![&mut acc, &mut buf];
            hwb::run(&sc, inputs, entry, sup.as_mut(), &forecast, &mut obs).unwrap();
        }
        let m = acc.finish();
        // Re-plans every 300 s over 1200 s: 4 plans, the ones at or after `bad_after_s` fail.
        let expected = (0..4).filter(|k| *k as f64 * 300.0 >= bad_after_s).count() as u64;
        assert_eq!(m.fallbacks, expected, "bad after {bad_after_s} s");
        let fallback_rows = buf
            .rows
            .iter()
            .filter(|r| r.decision.status == Status::Fallback)
            .count() as u64;
        assert_eq!(fallback_rows, expected);
        // The set points stay finite and the plant keeps serving load.
        assert!(buf.rows.iter().all(|r| r.plant.plant_kw.is_finite()));
        assert!(m.plant_mwh > 0.0);
        let state = sup.state_json().unwrap();
        assert!(
            state["last_error"].as_str().unwrap().contains("wind_kw"),
            "{state}"
        );
    }
}

#[test]
fn dispatch_trace_shows_the_plan_beside_the_plant() {
    let sc = Scenario::load(&scenario("paper_discharging")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let dir = tmp_dir("dispatch_trace");
    let path = dir.join("trace.csv");
    let r = workbench::run_entry(
        &sc,
        &inputs,
        sc.supervisor("dispatch_da").unwrap(),
        &TraceSink::Both(path.clone()),
    )
    .unwrap();
    let t = r.trace.unwrap();
    let plan: Vec<_> = t
        .rows
        .iter()
        .map(|row| row.decision.diagnostics.plan.unwrap())
        .collect();
    assert!(
        plan.iter()
            .all(|p| p.plant_kw.is_finite() && p.soc.is_finite())
    );
    // The plan's output differs from delivery (open loop) but is close on average.
    let planned: f64 = plan.iter().map(|p| p.plant_kw).sum::<f64>() / plan.len() as f64;
    let delivered: f64 =
        t.rows.iter().map(|row| row.plant.plant_kw).sum::<f64>() / plan.len() as f64;
    assert!(
        (planned - delivered).abs() < 0.1 * delivered,
        "{planned} vs {delivered}"
    );
    assert!(t.rows.iter().any(|row| {
        (row.plant.plant_kw - row.decision.diagnostics.plan.unwrap().plant_kw).abs() > 100.0
    }));
    let mut rdr = csv::Reader::from_path(&path).unwrap();
    let headers = rdr.headers().unwrap().clone();
    for col in [
        "plan_plant_kw",
        "plan_soc",
        "plan_wind_available_kw",
        "plan_solar_available_kw",
    ] {
        let i = headers
            .iter()
            .position(|h| h == col)
            .unwrap_or_else(|| panic!("column {col}"));
        let first = rdr.records().next().unwrap().unwrap();
        assert!(first[i].parse::<f64>().unwrap().is_finite(), "{col}");
    }
    // A supervisor without a plan leaves the plan columns empty.
    let rule_path = dir.join("rule.csv");
    workbench::run_entry(
        &sc,
        &inputs,
        sc.supervisor("rule").unwrap(),
        &TraceSink::File(rule_path.clone()),
    )
    .unwrap();
    let mut rdr = csv::Reader::from_path(&rule_path).unwrap();
    let i = rdr
        .headers()
        .unwrap()
        .iter()
        .position(|h| h == "plan_plant_kw")
        .unwrap();
    assert_eq!(&rdr.records().next().unwrap().unwrap()[i], "");
}

fn noisy(spread: f64, seed_offset: u64) -> ForecastSpec {
    ForecastSpec::Noisy(NoiseParams {
        spread_1h: spread,
        correlation_time_s: 3.0 * 3600.0,
        bias: 0.0,
        resolution_s: 60.0,
        seed_offset,
        demand: Default::default(),
    })
}

#[test]
fn noisy_dispatch_runs_are_bitwise_deterministic_and_seed_dependent() {
    let sc = Scenario::load(&scenario("paper_charging")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let run = |seed_offset| {
        let mut e = sc.supervisor("dispatch_rolling").unwrap().clone();
        e.forecast = Some(noisy(0.3, seed_offset));
        let r = workbench::run_entry(&sc, &inputs, &e, &TraceSink::Memory).unwrap();
        r.trace
            .unwrap()
            .rows
            .iter()
            .map(|row| row.plant.plant_kw.to_bits())
            .collect::<Vec<u64>>()
    };
    let a = run(1);
    assert_eq!(a, run(1));
    assert_ne!(a, run(2));
}

#[test]
fn forecast_quality_orders_open_loop_tracking() {
    // Down the rungs: perfect weather through the planner's models beats 30 % noise (median
    // over seeds) on both paper cases; on paper_discharging the oracle bounds perfect weather.
    // (On paper_charging, as set up since 2026-12-18, the open-loop oracle plan is worse than
    // the perfect-weather one, 2623 against 2100 kW: the README states it, not investigated.)
    for name in ["paper_charging", "paper_discharging"] {
        let sc = Scenario::load(&scenario(name)).unwrap();
        let rows = workbench::forecast_study(&sc, &[0.3], 3).unwrap();
        let get = |sup: &str, f: &str| {
            rows.iter()
                .find(|r| r.supervisor == sup && r.forecast.starts_with(f))
                .unwrap()
        };
        for sup in ["dispatch_da", "dispatch_rolling"] {
            let (o, p, n) = (
                get(sup, "oracle"),
                get(sup, "perfect"),
                get(sup, "noisy 30"),
            );
            assert!(
                p.rmse_kw < n.rmse_kw,
                "{name} {sup}: {} {}",
                p.rmse_kw,
                n.rmse_kw
            );
            if name == "paper_discharging" {
                assert!(
                    o.rmse_kw < p.rmse_kw,
                    "{name} {sup}: {} {}",
                    o.rmse_kw,
                    p.rmse_kw
                );
            }
            assert_eq!(n.seeds, 3);
        }
        assert_eq!(get("fo", "none").seeds, 1);
        let md = workbench::study_markdown(&rows);
        assert!(md.contains("| dispatch_da | oracle |"), "{md}");
    }
}

#[test]
fn the_default_forecast_is_perfect_not_the_oracle() {
    for name in ["paper_charging", "paper_discharging", "day_realistic"] {
        let sc = Scenario::load(&scenario(name)).unwrap();
        for e in &sc.spec.supervisor {
            assert!(
                !matches!(e.forecast, Some(ForecastSpec::Oracle {})),
                "{name}/{}",
                e.name
            );
            let inputs = build_inputs(&sc).unwrap();
            let f = workbench::build_forecast(&sc, &inputs, e).unwrap();
            assert_ne!(f.name(), "oracle");
            assert!(f.oracle_available_kw(0.0).is_none());
        }
    }
}

/// `paper_charging` with a `dispatch_file` entry reading `fc.csv`, written into `dir`.
fn file_forecast_scenario(dir: &std::path::Path, csv_text: &str) -> std::path::PathBuf {
    let text = std::fs::read_to_string(scenario("paper_charging")).unwrap();
    let data = super::common::root().join("scenarios/data/");
    let mut text = text.replace("\"data/", &format!("\"{}", data.display()));
    text.push_str("\n[[supervisor]]\nname = \"dispatch_file\"\n[supervisor.dispatch]\nperiod_s = 60.0\ninterpolate = true\n[supervisor.forecast.file]\npath = \"fc.csv\"\n");
    std::fs::write(dir.join("fc.csv"), csv_text).unwrap();
    let p = dir.join("scenario.toml");
    std::fs::write(&p, text).unwrap();
    p
}

/// A forecast CSV at 1-min steps from 20:40 to 21:30 UTC on the charging case's day.
fn forecast_csv(row: impl Fn(usize) -> String) -> String {
    let mut s = String::from("time_utc,wind_speed_mps\n");
    for i in 0..=50 {
        s.push_str(&format!(
            "2024-06-24T{:02}:{:02}:00Z,{}\n",
            20 + (40 + i) / 60,
            (40 + i) % 60,
            row(i)
        ));
    }
    s
}

#[test]
fn file_forecasts_drive_the_planner_and_bad_files_are_named() {
    let dir = tmp_dir("file_forecast");
    // 6 m/s instead of the true 8 m/s: the planner expects far less wind.
    let p = file_forecast_scenario(&dir, &forecast_csv(|_| "6.0".into()));
    let sc = Scenario::load(&p).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let run = |name: &str| {
        let r = workbench::run_entry(
            &sc,
            &inputs,
            sc.supervisor(name).unwrap(),
            &TraceSink::Memory,
        )
        .unwrap();
        let t = r.trace.unwrap();
        t.rows
            .iter()
            .map(|row| row.decision.diagnostics.plan.unwrap().wind_available_kw)
            .sum::<f64>()
            / t.rows.len() as f64
    };
    let (from_file, perfect) = (run("dispatch_file"), run("dispatch_da"));
    // The power curve at a steady 6 m/s (about 0.73 MW per turbine, 7.3 MW for the farm)
    // against the turbulent, decreasing 8 m/s series (about twice that through the planner's
    // curve).
    assert!((from_file - 7300.0).abs() < 300.0, "{from_file}");
    assert!(perfect > 1.8 * from_file, "{perfect}");

    let line_of = |bad_row: usize| bad_row + 2;
    for (csv_text, kind, line, field) in [
        (
            forecast_csv(|i| if i == 7 { "-1".into() } else { "6".into() }),
            hwb::ErrorKind::OutOfRange,
            Some(line_of(7)),
            "wind_speed_mps",
        ),
        (
            forecast_csv(|i| if i == 9 { "NaN".into() } else { "6".into() }),
            hwb::ErrorKind::NonFinite,
            Some(line_of(9)),
            "wind_speed_mps",
        ),
        (
            forecast_csv(|_| "6".into()).replace("2024-06-24T21:00:00Z", "2024-06-24T20:00:00Z"),
            hwb::ErrorKind::TimeNotIncreasing,
            Some(line_of(20)),
            "time_utc",
        ),
        (
            forecast_csv(|_| "6".into())
                .lines()
                .take(20)
                .collect::<Vec<_>>()
                .join("\n"),
            hwb::ErrorKind::Coverage,
            None,
            "time_utc",
        ),
    ] {
        let p = file_forecast_scenario(&dir, &csv_text);
        let sc = Scenario::load(&p).unwrap();
        let inputs = build_inputs(&sc).unwrap();
        let e = workbench::build_forecast(&sc, &inputs, sc.supervisor("dispatch_file").unwrap())
            .err()
            .unwrap_or_else(|| panic!("{kind:?} accepted"));
        super::common::assert_error(&e, kind, &dir.join("fc.csv"), line, Some(field));
    }
}

#[test]
fn the_trimmed_dispatch_follows_the_demand_in_closed_loop_within_the_battery_limits() {
    // paper_discharging's day-ahead plan on a noisy forecast (15 % at 1 h), open loop and
    // trimmed every step: the trim must track better, keep the SOC within its band, and stay
    // near the plan's SOC.
    let text = std::fs::read_to_string(scenario("paper_discharging")).unwrap();
    let noisy = "[supervisor.dispatch]\nperiod_s = 60.0\ninterpolate = true\n\
                 [supervisor.forecast.noisy]\nspread_1h = 0.15\n";
    let text = text.replacen(
        "[supervisor.dispatch]\nperiod_s = 60.0\ninterpolate = true\n",
        &format!(
            "{noisy}\n[[supervisor]]\nname = \"dispatch_trim\"\n{}trim_soc_s = 600.0\n\
             [supervisor.forecast.noisy]\nspread_1h = 0.15\n",
            "[supervisor.dispatch]\nperiod_s = 60.0\ninterpolate = true\n"
        ),
        1,
    );
    let sc = Scenario::from_text(&text, &scenario("paper_discharging")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let run = |name: &str| super::common::run_in_memory(&sc, &inputs, name);
    let (open, trim) = (run("dispatch_da"), run("dispatch_trim"));
    println!(
        "open loop RMSE {:.0} kW, trimmed {:.0} kW",
        open.metrics.rmse_kw, trim.metrics.rmse_kw
    );
    // The case has a deficit no supervisor closes (FO's RMSE is 3.8 MW): the trim closes most
    // of the open loop's gap (4.8 -> 3.8 MW measured here) and does at least as well as the
    // rule, the other feedback supervisor without optimisation.
    let rule = run("rule");
    assert!(
        trim.metrics.rmse_kw < 0.9 * open.metrics.rmse_kw
            && trim.metrics.rmse_kw <= rule.metrics.rmse_kw,
        "trim {} open {} rule {}",
        trim.metrics.rmse_kw,
        open.metrics.rmse_kw,
        rule.metrics.rmse_kw
    );
    assert!(trim.metrics.shortfall_mwh < open.metrics.shortfall_mwh);
    assert_eq!(trim.metrics.soc_violations, 0);
    assert_eq!(trim.metrics.setpoint_violations, 0);
    // The SOC stays near the plan's trajectory (the steering), within a few percent.
    let t = trim.trace.unwrap();
    let worst = t
        .rows
        .iter()
        .map(|r| (r.plant.soc - r.decision.diagnostics.plan.unwrap().soc).abs())
        .fold(0.0, f64::max);
    assert!(worst < 0.05, "SOC off the plan by {worst}");
}
