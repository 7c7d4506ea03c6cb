//! Faults: QP and LP back ends that fail or return garbage every k-th call, non-finite sensor
//! readings injected mid-run, and a run that fails half-way — the supervisors fall back as
//! documented, runs complete, faults are counted, nothing non-finite reaches a set point, and no
//! output is left half-written.

use super::common::{scenario, tmp_dir};
use hwb::qp::{self, Qp, QpSolution, QpSolver, QpStatus};
use hwb::supervisor::dispatch::Dispatch;
use hwb::supervisor::dispatch::lp::{DispatchLp, LpBackend, LpError, LpSolverFn, Plan};
use hwb::supervisor::fo::Fo;
use hwb::supervisor::fo_switching::FoSwitching;
use hwb::supervisor::fo_switching::mode::Milp;
use hwb::{
    Forecast, MetricsAccumulator, Observer, PerfectForecast, Scenario, Status, Supervisor,
    TraceBuffer, build_inputs,
};
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A QP back end failing (or, with `garbage`, "succeeding" with a useless answer) every k-th call.
struct FaultyQp {
    inner: Box<dyn QpSolver + Send>,
    every: usize,
    calls: usize,
    garbage: bool,
}

impl QpSolver for FaultyQp {
    fn name(&self) -> &'static str {
        "faulty"
    }
    fn solve(&mut self, qp: &Qp) -> QpSolution {
        self.calls += 1;
        if self.calls % self.every != 0 {
            return self.inner.solve(qp);
        }
        if self.garbage {
            QpSolution {
                theta: [1e12, -1e12, f64::MAX, 3.0, 0.0],
                status: QpStatus::Solved,
                iterations: 1,
                active_ineq: 0,
            }
        } else {
            QpSolution {
                theta: [0.0; 5],
                status: QpStatus::Infeasible,
                iterations: 0,
                active_ineq: 0,
            }
        }
    }
}

/// Runs `sup` on entry `name` of `sc`, returning metrics and trace.
fn run(sc: &Scenario, name: &str, sup: &mut dyn Supervisor) -> (hwb::Metrics, TraceBuffer) {
    let inputs = build_inputs(sc).unwrap();
    let entry = sc.supervisor(name).unwrap();
    let f = PerfectForecast::new(&inputs);
    let mut acc = MetricsAccumulator::new();
    let mut buf = TraceBuffer::new(false);
    {
        let mut obs: Vec<&mut dyn Observer> = vec![&mut acc, &mut buf];
        hwb::run(sc, &inputs, entry, sup, &f as &dyn Forecast, &mut obs).unwrap();
    }
    (acc.finish(), buf)
}

fn assert_clean(t: &TraceBuffer, sc: &Scenario) {
    let b = sc.spec.battery.as_ref().unwrap();
    for row in &t.rows {
        let p = &row.plant;
        assert!(
            [p.plant_kw, p.wind_kw, p.solar_kw, p.battery_kw, p.soc]
                .iter()
                .all(|v| v.is_finite()),
            "t = {}",
            row.t_s
        );
        assert!(
            row.decision.set_points.is_finite() && row.within_bounds,
            "t = {}: {:?}",
            row.t_s,
            row.decision.set_points
        );
        assert!(p.soc >= b.soc_min - 1e-9 && p.soc <= b.soc_max + 1e-9);
    }
}

#[test]
fn fo_falls_back_when_its_qp_fails_or_returns_garbage() {
    let sc = Scenario::load(&scenario("paper_discharging")).unwrap();
    let p: hwb::supervisor::fo::FoParams = sc.supervisor("fo_tuned").unwrap().params().unwrap();
    let n = 40_000;
    // The fault-free run of the same supervisor, computed here, is what the faulty ones are
    // held to.
    let mut clean = Fo::new("fo_tuned", p.clone());
    let (m_clean, _) = run(&sc, "fo_tuned", &mut clean);
    assert_eq!(m_clean.fallbacks, 0);
    for (every, garbage) in [(7, false), (5, true)] {
        let factory: hwb::supervisor::fo::SolverFactory = Arc::new(move || {
            Box::new(FaultyQp {
                inner: qp::solver(qp::Backend::Dense, &Default::default()),
                every,
                calls: 0,
                garbage,
            }) as Box<dyn QpSolver + Send>
        });
        let mut fo = Fo::with_solver("fo_tuned", p.clone(), factory);
        let (m, t) = run(&sc, "fo_tuned", &mut fo);
        assert_eq!(
            m.fallbacks,
            (n / every) as u64,
            "every {every}, garbage {garbage}"
        );
        assert_eq!(
            t.rows
                .iter()
                .filter(|r| r.decision.status == Status::Fallback)
                .count(),
            n / every
        );
        assert_clean(&t, &sc);
        // Tracking survives a failure every few steps: within 20 % of the fault-free run.
        assert!(
            m.rmse_kw < 1.2 * m_clean.rmse_kw,
            "{} vs fault-free {}",
            m.rmse_kw,
            m_clean.rmse_kw
        );
    }
}

/// An LP "solver" that calls HiGHS but fails, or returns a plan with NaN, on every k-th call.
fn faulty_lp(every: usize, garbage: bool, calls: Arc<AtomicUsize>) -> LpSolverFn {
    Arc::new(
        move |lp: &DispatchLp, limit: f64| -> Result<Plan, LpError> {
            let k = calls.fetch_add(1, Ordering::SeqCst) + 1;
            let mut plan = lp.solve(LpBackend::Highs, limit)?;
            if k % every == 0 {
                if !garbage {
                    return Err(LpError::Solver("injected failure".into()));
                }
                plan.periods[0].battery_to_load_kw = f64::NAN;
            }
            Ok(plan)
        },
    )
}

#[test]
fn dispatch_falls_back_when_its_lp_fails_or_returns_garbage() {
    let sc = Scenario::load(&scenario("paper_discharging")).unwrap();
    let p: hwb::supervisor::dispatch::DispatchParams =
        sc.supervisor("dispatch_rolling").unwrap().params().unwrap();
    for garbage in [false, true] {
        let calls = Arc::new(AtomicUsize::new(0));
        let mut d = Dispatch::with_lp_solver(
            "dispatch_rolling",
            p.clone(),
            faulty_lp(2, garbage, calls.clone()),
        );
        let (m, t) = run(&sc, "dispatch_rolling", &mut d);
        // 4 plans over 20 min at 5-min re-plans; the 2nd and 4th fail and keep the previous plan.
        assert_eq!(calls.load(Ordering::SeqCst), 4);
        assert_eq!(m.fallbacks, 2, "garbage {garbage}");
        assert_clean(&t, &sc);
        let state = d.state_json().unwrap();
        assert!(
            state["last_error"].as_str().unwrap().contains(if garbage {
                "non-finite"
            } else {
                "injected"
            }),
            "{state}"
        );
    }
}

#[test]
fn the_mode_milp_falls_back_to_hysteresis_when_its_solver_fails() {
    let text = std::fs::read_to_string(scenario("day_switching"))
        .unwrap()
        .replace("duration_s = 86400.0", "duration_s = 3600.0");
    let sc = Scenario::from_text(&text, &scenario("day_switching")).unwrap();
    let p: hwb::supervisor::fo_switching::FoSwitchingParams = sc
        .supervisor("fo_switching_milp")
        .unwrap()
        .params()
        .unwrap();
    let calls = Arc::new(AtomicUsize::new(0));
    let milp = Milp::with_lp_solver(p.milp, p.hysteresis, faulty_lp(3, false, calls.clone()));
    let mut s = FoSwitching::with_selector("fo_switching_milp", p, Box::new(milp));
    let (m, t) = run(&sc, "fo_switching_milp", &mut s);
    // Every 3rd solve fails: the rule decides that minute and the next selection re-plans, so
    // each failure costs exactly one fallback selection.
    let n = calls.load(Ordering::SeqCst);
    assert!(n >= 12, "{n}");
    assert_eq!(m.fallbacks, (n / 3) as u64);
    assert_clean(&t, &sc);
}

#[test]
fn non_finite_measurements_are_contained_at_the_observation_boundary() {
    let faults = "\n[[measurement_fault]]\nfield = \"wind_speed_mps\"\nvalue = \"nan\"\nfrom_s = 100.0\nto_s = 110.0\n\
                  \n[[measurement_fault]]\nfield = \"demand_kw\"\nvalue = \"inf\"\nfrom_s = 200.0\nto_s = 205.0\n\
                  \n[[measurement_fault]]\nfield = \"soc\"\nvalue = \"-inf\"\nfrom_s = 300.0\nto_s = 301.0\n\
                  \n[[measurement_fault]]\nfield = \"dni_w_m2\"\nvalue = \"nan\"\nfrom_s = 0.0\nto_s = 1.0\n";
    let base = std::fs::read_to_string(scenario("paper_discharging")).unwrap();
    // The faults go before the first [[supervisor]] so they stay top-level tables.
    let i = base.find("[[supervisor]]").unwrap();
    let text = format!("{}{faults}\n{}", &base[..i], &base[i..]);
    let sc = Scenario::from_text(&text, &scenario("paper_discharging")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    for name in ["fo_tuned", "rule", "dispatch_rolling"] {
        let e = sc.supervisor(name).unwrap();
        let r =
            hwb::workbench::run_entry(&sc, &inputs, e, &hwb::workbench::TraceSink::Memory).unwrap();
        let t = r.trace.unwrap();
        // Faulty readings at decided steps: FO decides every 0.03 s, the rule every ~1 s.
        let decided_in = |a: f64, b: f64| {
            t.rows
                .iter()
                .filter(|row| row.decided && row.t_s + 1e-9 >= a && row.t_s + 1e-9 < b)
                .count() as u64
        };
        let expected = decided_in(100.0, 110.0)
            + decided_in(200.0, 205.0)
            + decided_in(300.0, 301.0)
            + decided_in(0.0, 1.0);
        assert!(expected > 0);
        assert_eq!(r.metrics.bad_measurements, expected, "{name}");
        assert_clean(&t, &sc);
    }
}

#[test]
fn the_sanitizer_holds_the_last_valid_value() {
    let sc = Scenario::load(&scenario("tiny")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let series = hwb::PlantSeries::of(&sc, &inputs).unwrap();
    let plant = hwb::Plant::new(&sc, &inputs, &series).unwrap();
    let ctx = hwb::sim::context(&sc, &inputs, &sc.spec.supervisor[0], plant.info());
    let mut s = hwb::sim::Sanitizer::new(&ctx);
    let mut first = hwb::Observation {
        soc: f64::NAN,
        demand_kw: 5000.0,
        weather: hwb::Weather {
            wind_speed_mps: 8.0,
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(s.clean(&mut first), 1);
    assert_eq!(first.soc, 0.1, "before any valid SOC: the lower limit");
    let mut ok = hwb::Observation {
        soc: 0.6,
        demand_kw: 6000.0,
        weather: hwb::Weather {
            wind_speed_mps: 9.0,
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(s.clean(&mut ok), 0);
    let mut bad = hwb::Observation {
        soc: 0.61,
        demand_kw: f64::INFINITY,
        weather: hwb::Weather {
            wind_speed_mps: f64::NAN,
            ..Default::default()
        },
        ..Default::default()
    };
    assert_eq!(s.clean(&mut bad), 2);
    assert_eq!(
        (bad.demand_kw, bad.weather.wind_speed_mps, bad.soc),
        (6000.0, 9.0, 0.61)
    );
}

/// A supervisor that fails at its 50th step.
struct Breaks(usize);

impl Supervisor for Breaks {
    fn name(&self) -> &str {
        "breaks"
    }
    fn reset(&mut self, _: &hwb::RunContext, _: &dyn Forecast) -> hwb::Result<()> {
        self.0 = 0;
        Ok(())
    }
    fn step(&mut self, _: &hwb::Observation, _: &dyn Forecast) -> hwb::Result<hwb::Decision> {
        self.0 += 1;
        if self.0 == 50 {
            return Err(hwb::Error::internal("the supervisor broke"));
        }
        Ok(hwb::Decision::default())
    }
}

#[test]
fn a_failed_run_leaves_the_existing_trace_untouched_and_no_temporary_file() {
    let sc = Scenario::load(&scenario("tiny")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let dir = tmp_dir("atomic_trace");
    let path = dir.join("rule.csv");
    std::fs::write(&path, "an earlier, complete trace\n").unwrap();
    let mut w = hwb::sim::CsvTraceWriter::new(&path, false);
    let f = PerfectForecast::new(&inputs);
    let e = {
        let mut obs: Vec<&mut dyn Observer> = vec![&mut w];
        hwb::run(
            &sc,
            &inputs,
            &sc.spec.supervisor[0],
            &mut Breaks(0),
            &f,
            &mut obs,
        )
        .unwrap_err()
    };
    drop(w);
    assert!(e.to_string().contains("broke"), "{e}");
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        "an earlier, complete trace\n"
    );
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names, ["rule.csv"], "{names:?}");
}

#[test]
fn fuzz_reproducers_are_errors_not_panics() {
    let dir = super::common::root().join("tests/data/fuzz");
    let mut n = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        n += 1;
        let text = std::fs::read_to_string(&p).unwrap();
        // Next to the shipped scenarios, as the fuzzer loaded it, so relative data paths resolve.
        let at = super::common::root().join("scenarios/fuzz_reproducer.toml");
        let outcome = std::panic::catch_unwind(|| {
            let sc = Scenario::from_text(&text, &at)?;
            let inputs = build_inputs(&sc)?;
            for e in &sc.spec.supervisor {
                hwb::workbench::run_entry(&sc, &inputs, e, &hwb::workbench::TraceSink::None)?;
            }
            Ok::<(), hwb::Error>(())
        });
        let result = outcome.unwrap_or_else(|_| panic!("{} panics", p.display()));
        // And the whole path the fuzzers exercise (streamed runs included).
        std::panic::catch_unwind(|| hwb::workbench::exercise(&text, &at))
            .unwrap_or_else(|_| panic!("{} panics in exercise", p.display()));
        let e = result.expect_err("the reproducer is invalid input");
        assert!(e.to_string().contains("qr"), "{}: {e}", p.display());
    }
    assert!(n >= 3);
}

#[test]
fn the_dense_qp_reports_non_finite_data_instead_of_panicking() {
    let mut q = Qp::new([f64::INFINITY, 0.0, 1.0, 0.0, 0.0]);
    q.push_le([1.0, 0.0, 0.0, 0.0, 0.0], 5.0);
    let sol = qp::solver(qp::Backend::Dense, &Default::default()).solve(&q);
    assert_eq!(sol.status, QpStatus::NumericalError);
    let mut q = Qp::new([1.0; 5]);
    q.push_le([f64::NAN, 0.0, 0.0, 0.0, 0.0], 5.0);
    assert_eq!(
        qp::solver(qp::Backend::Dense, &Default::default())
            .solve(&q)
            .status,
        QpStatus::NumericalError
    );
}

#[test]
fn repeat_daily_tiles_a_days_weather_over_a_longer_run() {
    let base = std::fs::read_to_string(scenario("paper_charging")).unwrap();
    // Inputs only: the supervisors' periods do not fit the coarse step.
    let base = &base[..base.find("[[supervisor]]").unwrap()];
    let text = base
        .replace(
            "start_utc = \"2024-06-24T20:55:00Z\"",
            "start_utc = \"2024-06-24T18:00:00Z\"",
        )
        .replace("duration_s = 1800.0", "duration_s = 259200.0")
        .replace("dt_s = 0.03 ", "dt_s = 600.0 ")
        .replace(
            "supervisory_period_s = 0.03",
            "supervisory_period_s = 600.0",
        )
        .replace(
            "[inputs.solar.srrl]",
            "[inputs]\nrepeat_daily = true\nmax_gap_s = 86400.0\n\n[inputs.solar.srrl]",
        );
    let sc = Scenario::from_text(&text, &scenario("paper_charging")).unwrap();
    assert_eq!(sc.n_steps, 432);
    let inputs = build_inputs(&sc).unwrap();
    let day = 144;
    for k in 0..day {
        assert_eq!(inputs.ghi_w_m2[k], inputs.ghi_w_m2[k + day], "step {k}");
        assert_eq!(inputs.dni_w_m2[k], inputs.dni_w_m2[k + 2 * day], "step {k}");
    }
    assert!(inputs.ghi_w_m2.iter().any(|g| *g > 100.0));
    // Without the option the same run is refused: the file covers one afternoon.
    let sc = Scenario::from_text(
        &text.replace("repeat_daily = true", "repeat_daily = false"),
        &scenario("paper_charging"),
    )
    .unwrap();
    assert!(build_inputs(&sc).is_err());
}
