//! Battery-mode selection: the mode MILP's constraints, `fo_switching` on `day_switching` against
//! FO in fixed modes, the MILP's fallback to the hysteresis rule, and the scenario keys.

use super::common::scenario;
use hwb::supervisor::BatteryMode;
use hwb::supervisor::dispatch::lp::{
    BatteryLp, DispatchLp, LpBackend, ModeSpec, Period, Plan, Weights,
};
use hwb::workbench::{self, TraceSink};
use hwb::{Scenario, Status, build_inputs};

/// Surplus and deficit alternating every `flip` periods, so a free plan would switch often.
fn alternating(n: usize, flip: usize, modes: ModeSpec) -> DispatchLp {
    let periods = (0..n)
        .map(|i| Period {
            demand_kw: 40_000.0,
            wind_kw: if (i / flip) % 2 == 0 {
                55_000.0
            } else {
                25_000.0
            },
            solar_kw: 0.0,
            limit_kw: f64::INFINITY,
        })
        .collect();
    DispatchLp {
        periods,
        dt_h: 1.0 / 60.0,
        lengths: Vec::new(),
        battery: Some(BatteryLp {
            e0_kwh: 40_000.0,
            e_min_kwh: 8_000.0,
            e_max_kwh: 72_000.0,
            charge_kw: 20_000.0,
            discharge_kw: 20_000.0,
            eta_c: 0.9,
            eta_d: 1.0,
            e_target_kwh: 72_000.0,
        }),
        weights: Weights {
            terminal_per_kwh: 10.0,
            ..Weights::default()
        },
        no_simultaneous: false,
        modes: Some(modes),
        limit_kw: None,
    }
}

fn spec(previous: BatteryMode, carry: usize, dwell: usize, switch_penalty: f64) -> ModeSpec {
    ModeSpec {
        previous,
        carry,
        dwell,
        switch_penalty,
        mode_cost: 0.01,
        mip_gap: 1e-6,
        binary_periods: usize::MAX,
    }
}

/// Runs of equal modes: (mode, length).
fn runs(modes: &[BatteryMode]) -> Vec<(BatteryMode, usize)> {
    let mut out: Vec<(BatteryMode, usize)> = Vec::new();
    for &m in modes {
        match out.last_mut() {
            Some((l, k)) if *l == m => *k += 1,
            _ => out.push((m, 1)),
        }
    }
    out
}

/// Every run of `modes` but the last (cut by the horizon) lasts the dwell; the first also
/// counts the periods before the horizon, so it is checked through the carry.
fn assert_dwell_and_carry(
    modes: &[BatteryMode],
    dwell: usize,
    carry: usize,
    previous: BatteryMode,
) {
    let r = runs(modes);
    for (i, (m, k)) in r.iter().enumerate() {
        if i > 0 && i + 1 < r.len() {
            assert!(
                *k >= dwell,
                "dwell {dwell}: run {i} of {m:?} lasts {k}: {r:?}"
            );
        }
    }
    assert!(
        modes[..carry].iter().all(|m| *m == previous),
        "carry {carry}: {modes:?}"
    );
}

fn modes_of(p: &Plan) -> Vec<BatteryMode> {
    p.periods.iter().map(|q| q.mode.unwrap()).collect()
}

#[test]
fn mode_milp_respects_dwell_carry_and_exclusive_modes() {
    for (dwell, carry, previous) in [
        (4, 0, BatteryMode::Idle),
        (6, 3, BatteryMode::Discharging),
        (1, 0, BatteryMode::Charging),
    ] {
        let lp = alternating(40, 3, spec(previous, carry, dwell, 0.0));
        let plan = lp.solve(LpBackend::Highs, 10.0).unwrap();
        let modes = modes_of(&plan);
        assert_dwell_and_carry(&modes, dwell, carry, previous);
        for q in &plan.periods {
            let charge = q.wind_to_battery_kw + q.solar_to_battery_kw;
            assert!(
                !(charge > 1e-6 && q.battery_to_load_kw > 1e-6),
                "simultaneous: {q:?}"
            );
            match q.mode.unwrap() {
                BatteryMode::Charging => assert!(q.battery_to_load_kw < 1e-6),
                BatteryMode::Discharging => assert!(charge < 1e-6),
                BatteryMode::Idle => assert!(charge < 1e-6 && q.battery_to_load_kw < 1e-6),
            }
        }
    }
}

#[test]
fn dwell_and_switching_penalty_reduce_switches() {
    let switches = |dwell, penalty| {
        let plan = alternating(40, 3, spec(BatteryMode::Idle, 0, dwell, penalty))
            .solve(LpBackend::Highs, 10.0)
            .unwrap();
        runs(&modes_of(&plan)).len() - 1
    };
    let free = switches(1, 0.0);
    assert!(free >= 10, "the instance alternates: {free} switches");
    assert!(switches(5, 0.0) < free);
    assert!(switches(1, 1e6) <= 1);
}

#[test]
fn mode_milp_agrees_between_highs_and_microlp() {
    let lp = alternating(12, 2, spec(BatteryMode::Charging, 1, 3, 500.0));
    let h = lp.solve(LpBackend::Highs, 10.0).unwrap();
    let m = lp.solve(LpBackend::Microlp, 10.0).unwrap();
    assert!(
        (h.objective - m.objective).abs() <= 1e-6 * h.objective.abs().max(1.0),
        "{} vs {}",
        h.objective,
        m.objective
    );
}

#[test]
fn fo_switching_beats_fixed_modes_on_day_switching() {
    let sc = Scenario::load(&scenario("day_switching")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let run = |name: &str| super::common::run_in_memory(&sc, &inputs, name);
    let milp = run("fo_switching_milp");
    let hyst = run("fo_switching_hysteresis");
    for fixed in ["fo_charging", "fo_discharging"] {
        let f = run(fixed);
        assert!(
            milp.metrics.rmse_kw < f.metrics.rmse_kw,
            "{fixed}: {} vs {}",
            milp.metrics.rmse_kw,
            f.metrics.rmse_kw
        );
        assert!(
            milp.metrics.shortfall_mwh < f.metrics.shortfall_mwh,
            "{fixed}"
        );
    }
    // With the selectors' wind model calibrated (as shipped), MILP-switched FO tracks better
    // than the hysteresis selector and the hycon rule-based supervisor on this day (RMSE 3 %
    // below the rule's). Its shortfall is within 1 % of the rule's: the MILP's discrete
    // decisions move it by 2 % when the PV availability changes by 5e-8 (the fast PV chain of
    // issue 19), so the 1.7 % margin it had before is not a result this one day supports.
    let rule = run("rule");
    for other in [&hyst, &rule] {
        assert!(
            milp.metrics.rmse_kw < other.metrics.rmse_kw
                && milp.metrics.shortfall_mwh < 1.01 * other.metrics.shortfall_mwh,
            "{}: {} kW / {} MWh vs {} kW / {} MWh",
            other.supervisor,
            milp.metrics.rmse_kw,
            milp.metrics.shortfall_mwh,
            other.metrics.rmse_kw,
            other.metrics.shortfall_mwh
        );
    }
    let b = sc.spec.battery.as_ref().unwrap();
    for r in [&milp, &hyst] {
        let m = &r.metrics;
        assert_eq!(m.soc_violations, 0);
        assert!(m.soc_min >= b.soc_min - 1e-9 && m.soc_max <= b.soc_max + 1e-9);
        assert!(
            m.mode_switches >= 4,
            "{}: the day needs switching ({})",
            r.supervisor,
            m.mode_switches
        );
        let rows = &r.trace.as_ref().unwrap().rows;
        // Never charging and discharging at once.
        for row in rows {
            let sp = &row.decision.set_points;
            let charge = sp.wind_to_battery_kw + sp.solar_to_battery_kw;
            assert!(
                !(charge > 0.0 && sp.battery_to_load_kw > 0.0),
                "{} t = {}: {sp:?}",
                r.supervisor,
                row.t_s
            );
        }
        // Every mode but the last lasts the 5-min dwell.
        let mut since = 0.0;
        let mut current = rows[0].decision.diagnostics.mode;
        for row in rows {
            let m = row.decision.diagnostics.mode;
            if m != current {
                if since > 0.0 {
                    assert!(
                        row.t_s - since >= 300.0 - 1e-9,
                        "{}: {current:?} from {since} to {}",
                        r.supervisor,
                        row.t_s
                    );
                }
                since = row.t_s;
                current = m;
            }
        }
        // Switches are explained in the trace, and the bumpless transition is visible.
        let reasons: std::collections::HashSet<&str> = rows
            .iter()
            .map(|row| row.decision.diagnostics.mode_reason)
            .collect();
        assert!(
            reasons.contains("switching: outgoing path decaying"),
            "{reasons:?}"
        );
    }
    let reasons: std::collections::HashSet<&str> = milp
        .trace
        .as_ref()
        .unwrap()
        .rows
        .iter()
        .map(|row| row.decision.diagnostics.mode_reason)
        .collect();
    assert!(
        reasons.contains("milp: switch") && reasons.contains("milp: hold"),
        "{reasons:?}"
    );
    assert_eq!(milp.metrics.fallbacks, 0);
    // The MILP's plan (output, SOC) is in the trace beside what the plant did.
    let planned = milp
        .trace
        .as_ref()
        .unwrap()
        .rows
        .iter()
        .filter_map(|row| row.decision.diagnostics.plan)
        .collect::<Vec<_>>();
    assert_eq!(planned.len(), milp.metrics.n_steps as usize);
    assert!(planned.iter().all(|p| (0.0..=1.0).contains(&p.soc)));
    assert!(
        hyst.trace
            .as_ref()
            .unwrap()
            .rows
            .iter()
            .all(|row| row.decision.diagnostics.plan.is_none())
    );
}

#[test]
fn a_failing_milp_falls_back_to_hysteresis_and_is_counted() {
    let text = std::fs::read_to_string(scenario("day_switching"))
        .unwrap()
        .replace("duration_s = 86400.0", "duration_s = 3600.0");
    let sc = Scenario::from_text(&text, &scenario("day_switching")).unwrap();
    assert_eq!(sc.spec.time.duration_s, 3600.0);
    let inputs = build_inputs(&sc).unwrap();
    let mut entry = sc.supervisor("fo_switching_milp").unwrap().clone();
    // The MILP's time limit cut to nothing, in the entry's own table.
    entry
        .kinds
        .get_mut("fo_switching")
        .and_then(|t| t.get_mut("milp"))
        .and_then(|t| t.as_table_mut())
        .unwrap()
        .insert("time_limit_s".into(), toml::Value::Float(1e-7));
    let r = workbench::run_entry(&sc, &inputs, &entry, &TraceSink::Memory).unwrap();
    // One selection per minute, every one by the rule.
    assert_eq!(r.metrics.fallbacks, 60, "{:?}", r.metrics);
    let rows = &r.trace.unwrap().rows;
    let fallback_rows: Vec<_> = rows
        .iter()
        .filter(|row| row.decision.status == Status::Fallback)
        .collect();
    assert_eq!(fallback_rows.len(), 60);
    assert!(
        fallback_rows.iter().all(|row| row
            .decision
            .diagnostics
            .mode_reason
            .starts_with("fallback"))
    );
    assert!(r.metrics.plant_mwh > 0.0 && r.metrics.soc_violations == 0);
}

#[test]
fn fo_switching_keys_are_checked_with_their_line() {
    let text = std::fs::read_to_string(scenario("day_switching")).unwrap();
    let bad = text.replacen(
        "[supervisor.fo_switching.milp]\n",
        "[supervisor.fo_switching.milp]\ndwell_intervalz = 3\n",
        1,
    );
    let path = scenario("day_switching");
    let e = Scenario::from_text(&bad, &path).expect_err("unknown key accepted");
    assert_eq!(e.kind, hwb::ErrorKind::UnknownKey, "{e}");
    assert!(
        e.to_string().contains("dwell_intervalz") && e.line.is_some(),
        "{e}"
    );
    let bad = text.replacen(
        "[supervisor.fo_switching.milp]\n",
        "[supervisor.fo_switching.milp]\nreplan_every_s = 90.0\n",
        1,
    );
    let e = Scenario::from_text(&bad, &path).expect_err("non-multiple re-plan accepted");
    assert!(e.to_string().contains("replan_every_s"), "{e}");
}

/// Mode runs in base periods: each period's mode repeated over its length.
fn base_modes(lp: &DispatchLp, plan: &Plan) -> Vec<BatteryMode> {
    let mut out = Vec::new();
    for (i, p) in plan.periods.iter().enumerate() {
        let len = lp.lengths.get(i).copied().unwrap_or(1);
        out.extend(std::iter::repeat_n(p.mode.unwrap(), len as usize));
    }
    out
}

#[test]
fn a_non_uniform_horizon_keeps_dwell_and_carry_in_base_periods() {
    // Near periods of one base period, then long ones of 3 and 5, so that modes entered near the
    // boundary must carry into the long periods; all modes binary here.
    for (dwell, carry, previous, flip) in [
        (4, 0, BatteryMode::Idle, 2),
        (6, 3, BatteryMode::Discharging, 3),
        (3, 2, BatteryMode::Charging, 1),
        (5, 0, BatteryMode::Charging, 4),
    ] {
        let mut lp = alternating(20, flip, spec(previous, carry, dwell, 50.0));
        lp.lengths = [vec![1; 8], vec![3; 4], vec![5; 8]].concat();
        let plan = lp.solve(LpBackend::Highs, 10.0).unwrap();
        let modes = base_modes(&lp, &plan);
        assert_eq!(modes.len(), 8 + 12 + 40);
        assert_dwell_and_carry(&modes, dwell, carry, previous);
        // Long periods hold their energy balance over their whole length.
        for (i, w) in plan.periods.windows(2).enumerate() {
            let h = lp.period_h(i);
            let q = &w[0];
            let de =
                h * (0.9 * (q.wind_to_battery_kw + q.solar_to_battery_kw) - q.battery_to_load_kw);
            assert!(
                (w[1].energy_kwh - w[0].energy_kwh - de).abs() < 1e-6 * 72_000.0,
                "period {i}"
            );
        }
    }
    // Lengths that do not match the periods are refused.
    let mut lp = alternating(4, 1, spec(BatteryMode::Idle, 0, 1, 0.0));
    lp.lengths = vec![1, 2];
    assert!(lp.solve(LpBackend::Highs, 10.0).is_err());
    lp.lengths = vec![1, 0, 1, 1];
    assert!(lp.solve(LpBackend::Highs, 10.0).is_err());
}

#[test]
fn pooled_generation_loses_nothing_against_the_dispatch_milp() {
    // Without switching costs, dwell or mode cost, the mode MILP (wind and solar pooled, charge
    // and discharge binaries) and the dispatch MILP with one no-simultaneous binary per period
    // (wind and solar apart) describe the same plans: their optima must agree.
    for (n, flip, solar_share) in [(12, 2, 0.0), (16, 3, 0.4), (10, 1, 1.0)] {
        let mut lp = alternating(n, flip, spec(BatteryMode::Idle, 0, 1, 0.0));
        for (i, p) in lp.periods.iter_mut().enumerate() {
            let total = p.wind_kw;
            p.solar_kw = total * solar_share * (0.5 + 0.5 * ((i % 3) as f64) / 2.0);
            p.wind_kw = total - p.solar_kw;
        }
        lp.weights.curtail_per_kwh = 0.3;
        if let Some(m) = &mut lp.modes {
            m.mode_cost = 0.0;
        }
        let modes = lp.solve(LpBackend::Highs, 10.0).unwrap();
        let mut plain = lp.clone();
        plain.modes = None;
        plain.no_simultaneous = true;
        let dispatch = plain.solve(LpBackend::Highs, 10.0).unwrap();
        // Each solved to a 1e-6 gap.
        assert!(
            (modes.objective - dispatch.objective).abs() <= 2.5e-6 * dispatch.objective.abs(),
            "{n} periods: {} vs {}",
            modes.objective,
            dispatch.objective
        );
        // The split back: each source's flows within its own availability.
        for (q, p) in modes.periods.iter().zip(&lp.periods) {
            let w = q.wind_to_load_kw + q.wind_to_battery_kw + q.wind_curtail_kw;
            let s = q.solar_to_load_kw + q.solar_to_battery_kw + q.solar_curtail_kw;
            assert!((w - p.wind_kw).abs() < 1e-6 * 55_000.0 && (s - p.solar_kw).abs() < 1e-3);
        }
    }
}

#[test]
fn the_mode_selector_plans_near_minutes_and_far_blocks() {
    let sc = Scenario::load(&scenario("day_switching")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let series = hwb::PlantSeries::of(&sc, &inputs).unwrap();
    let plant = hwb::Plant::new(&sc, &inputs, &series).unwrap();
    let entry = sc.supervisor("fo_switching_milp").unwrap();
    let ctx = hwb::sim::context(&sc, &inputs, entry, plant.info());
    let p: hwb::supervisor::fo_switching::FoSwitchingParams = entry.params().unwrap();
    let f = hwb::PerfectForecast::new(&inputs);
    let mut m = hwb::supervisor::fo_switching::mode::Milp::new(p.milp, p.hysteresis);
    use hwb::supervisor::fo_switching::mode::ModeSelector;
    m.reset(&ctx).unwrap();
    // Mid-day: 5 min re-plan + 5 min dwell at one minute, then 5-min blocks to the hour.
    let lp = m
        .problem(36_000.0, 0.5, &f, BatteryMode::Idle, 0.0)
        .unwrap();
    assert_eq!(lp.lengths, [vec![1; 10], vec![5; 10]].concat());
    assert_eq!(lp.modes.unwrap().binary_periods, 10);
    // A far block's forecast is the mean of its minutes.
    let mut uniform = p.milp;
    uniform.near_s = Some(uniform.horizon_s);
    let mut u = hwb::supervisor::fo_switching::mode::Milp::new(uniform, p.hysteresis);
    u.reset(&ctx).unwrap();
    let fine = u
        .problem(36_000.0, 0.5, &f, BatteryMode::Idle, 0.0)
        .unwrap();
    assert_eq!(fine.lengths, vec![1; 60]);
    for (k, q) in lp.periods[10..].iter().enumerate() {
        let run = &fine.periods[10 + 5 * k..15 + 5 * k];
        let mean = run.iter().map(|p| p.wind_kw + p.solar_kw).sum::<f64>() / 5.0;
        assert!(
            (q.wind_kw + q.solar_kw - mean).abs() < 1e-9 * mean.max(1.0),
            "block {k}"
        );
    }
    // 37 minutes before the end: 10 minutes, five blocks and a 2-minute remainder.
    let lp = m
        .problem(86_400.0 - 37.0 * 60.0, 0.5, &f, BatteryMode::Idle, 0.0)
        .unwrap();
    assert_eq!(lp.lengths, [vec![1; 10], vec![5; 5], vec![2]].concat());
    // A far interval that is not a multiple of the interval, or a near part shorter than the
    // re-plan period, is refused naming the key.
    for (key, text) in [
        ("far_interval_s", "far_interval_s = 90.0"),
        ("near_s", "near_s = 240.0"),
    ] {
        let t = std::fs::read_to_string(scenario("day_switching"))
            .unwrap()
            .replace(
                "[supervisor.fo_switching.milp]\n",
                &format!("[supervisor.fo_switching.milp]\n{text}\n"),
            );
        let e = Scenario::from_text(&t, &scenario("day_switching"))
            .and_then(|sc| {
                let inputs = build_inputs(&sc)?;
                workbench::run_entry(
                    &sc,
                    &inputs,
                    sc.supervisor("fo_switching_milp").unwrap(),
                    &TraceSink::None,
                )
                .map(|_| ())
            })
            .unwrap_err();
        assert!(
            e.field.as_deref().is_some_and(|f| f.ends_with(key)),
            "{key}: {e:?}"
        );
    }
}

/// `day_switching` with `lines` at the top of its MILP table, cut to `duration_s`.
fn milp_text(lines: &str, duration_s: f64) -> String {
    std::fs::read_to_string(scenario("day_switching"))
        .unwrap()
        .replace(
            "duration_s = 86400.0",
            &format!("duration_s = {duration_s:?}"),
        )
        .replace(
            "[supervisor.fo_switching.milp]\n",
            &format!("[supervisor.fo_switching.milp]\n{lines}\n"),
        )
}

fn milp_variant(lines: &str, duration_s: f64) -> Scenario {
    Scenario::from_text(&milp_text(lines, duration_s), &scenario("day_switching")).unwrap()
}

#[test]
fn milp_periods_accepted_as_multiples_behave_as_those_multiples() {
    // Intervals that do not divide 5 minutes still get far periods (of at least 5 minutes),
    // for either selector, without a key the user never wrote.
    for lines in [
        "interval_s = 120.0\nreplan_every_s = 600.0",
        "interval_s = 900.0\nreplan_every_s = 900.0\nhorizon_s = 7200.0",
    ] {
        let sc = milp_variant(lines, 3600.0);
        let p: hwb::supervisor::fo_switching::FoSwitchingParams = sc
            .supervisor("fo_switching_milp")
            .unwrap()
            .params()
            .unwrap();
        let far_s = p.milp.far_intervals() as f64 * p.milp.interval_s;
        assert!(
            far_s >= 300.0 && far_s - p.milp.interval_s < 300.0,
            "{lines}: {far_s} s"
        );
    }
    // A near part between multiples would be rounded silently: refused.
    let e = Scenario::from_text(
        &milp_text("near_s = 359.0", 600.0),
        &scenario("day_switching"),
    )
    .unwrap_err();
    assert_eq!(
        (e.field.as_deref(), e.line),
        (Some("supervisor[3].fo_switching.milp.near_s"), Some(96)),
        "{e:?}"
    );
    // One a hair short of the re-plan period is that period: five binary intervals (it lost
    // one to the relaxed far part, whose rounded mode the selector then used).
    let sc = milp_variant("near_s = 299.9999998", 3600.0);
    let inputs = build_inputs(&sc).unwrap();
    let series = hwb::PlantSeries::of(&sc, &inputs).unwrap();
    let plant = hwb::Plant::new(&sc, &inputs, &series).unwrap();
    let entry = sc.supervisor("fo_switching_milp").unwrap();
    let ctx = hwb::sim::context(&sc, &inputs, entry, plant.info());
    let p: hwb::supervisor::fo_switching::FoSwitchingParams = entry.params().unwrap();
    let mut m = hwb::supervisor::fo_switching::mode::Milp::new(p.milp, p.hysteresis);
    use hwb::supervisor::fo_switching::mode::ModeSelector;
    m.reset(&ctx).unwrap();
    let f = hwb::PerfectForecast::new(&inputs);
    let lp = m.problem(0.0, 0.5, &f, BatteryMode::Idle, 0.0).unwrap();
    assert_eq!(lp.modes.unwrap().binary_periods, 5);
    assert_eq!(lp.lengths[..6], [1, 1, 1, 1, 1, 5]);
    // A re-plan period within rounding of 5 minutes re-plans every 5 minutes (it re-planned
    // every 6, the first selection after 300.0000001 s, using a far period's mode in between).
    let sc = milp_variant("replan_every_s = 300.0000001", 1300.0);
    let p: hwb::supervisor::fo_switching::FoSwitchingParams = sc
        .supervisor("fo_switching_milp")
        .unwrap()
        .params()
        .unwrap();
    let calls = std::sync::Arc::new(std::sync::atomic::AtomicUsize::new(0));
    let counted = calls.clone();
    let solver: hwb::supervisor::dispatch::lp::LpSolverFn =
        std::sync::Arc::new(move |lp: &DispatchLp, tl: f64| {
            counted.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            lp.solve(LpBackend::Highs, tl)
        });
    let milp =
        hwb::supervisor::fo_switching::mode::Milp::with_lp_solver(p.milp, p.hysteresis, solver);
    let mut s = hwb::supervisor::fo_switching::FoSwitching::with_selector("x", p, Box::new(milp));
    let inputs = build_inputs(&sc).unwrap();
    let f = hwb::PerfectForecast::new(&inputs);
    let mut acc = hwb::MetricsAccumulator::new();
    {
        let mut obs: Vec<&mut dyn hwb::Observer> = vec![&mut acc];
        hwb::run(
            &sc,
            &inputs,
            sc.supervisor("fo_switching_milp").unwrap(),
            &mut s,
            &f as &dyn hwb::Forecast,
            &mut obs,
        )
        .unwrap();
    }
    // At 0, 300, 600, 900 and 1200 s.
    assert_eq!(calls.load(std::sync::atomic::Ordering::SeqCst), 5);
}

#[test]
fn the_budget_counts_the_far_periods_not_one_binary_per_interval() {
    let check = |lines: &str| {
        let sc = milp_variant(lines, 3600.0);
        let entry = sc.supervisor("fo_switching_milp").unwrap();
        let e = hwb::budget::estimate_run(&sc, &[entry], hwb::budget::Outputs::default());
        hwb::budget::check(&e, hwb::budget::Caps::of(&sc), &scenario("day_switching"))
    };
    // A long horizon of one-second intervals: 65 binary intervals and 7 far periods per solve.
    let big = "interval_s = 1.0\nhorizon_s = 2000.0\nreplan_every_s = 60.0\nfar_interval_s = 300.0";
    assert!(check(big).is_ok(), "{:?}", check(big));
    // The same horizon all binary is the size that is refused, naming near_s among the keys.
    let all = format!("{big}\nnear_s = 2000.0");
    let e = check(&all).unwrap_err();
    assert!(e.message.contains("milp.near_s"), "{e}");
}

#[test]
fn the_mode_milps_slack_bounds_keep_a_negative_target_feasible() {
    // DispatchLp is public and takes any finite demand: a target below zero is met by surplus
    // alone, beyond what generation and discharge could deliver.
    let mut lp = alternating(6, 2, spec(BatteryMode::Idle, 0, 1, 0.0));
    for p in &mut lp.periods {
        p.demand_kw = -200_000.0;
    }
    let plan = lp.solve(LpBackend::Highs, 10.0).unwrap();
    assert!(
        plan.periods
            .iter()
            .all(|q| q.surplus_kw >= 200_000.0 - 1e-6)
    );
}

/// Each period's length in base periods (one each when `lp.lengths` is empty).
fn lengths_of(lp: &DispatchLp) -> Vec<usize> {
    (0..lp.periods.len())
        .map(|i| lp.lengths.get(i).map_or(1, |&l| l as usize))
        .collect()
}

/// Whether `seq` (periods of `len` base periods) keeps the carry (the periods starting within
/// the first `carry` base periods in `previous`) and the dwell (a mode entered at a period, also
/// at the first from `previous`, stays on in every period starting less than `dwell` base
/// periods after it), as the module states them.
fn keeps_dwell_and_carry(
    seq: &[BatteryMode],
    len: &[usize],
    dwell: usize,
    carry: usize,
    previous: BatteryMode,
) -> bool {
    let start: Vec<usize> = len
        .iter()
        .scan(0, |s, &l| {
            *s += l;
            Some(*s - l)
        })
        .collect();
    let n = seq.len();
    (0..n).all(|p| start[p] >= carry || seq[p] == previous)
        && (0..n).all(|q| {
            let before = if q == 0 { previous } else { seq[q - 1] };
            seq[q] == before || (q..n).all(|p| start[p] >= start[q] + dwell || seq[p] == seq[q])
        })
}

/// The cost of the best plan that follows the mode sequence `seq`: an LP written here from the
/// module's equations (wind and solar pooled), independently of `DispatchLp`'s code, plus the
/// sequence's mode and switching costs.
fn fixed_mode_cost(lp: &DispatchLp, seq: &[BatteryMode]) -> f64 {
    use good_lp::{Expression, ProblemVariables, Solution, SolverModel, variable};
    let (b, m, w) = (lp.battery.unwrap(), lp.modes.unwrap(), lp.weights);
    let len = lengths_of(lp);
    let mut vars = ProblemVariables::new();
    let mut obj = Expression::from(0.0);
    let mut rows = Vec::new();
    let mut e = vars.add(variable().min(b.e0_kwh).max(b.e0_kwh));
    for ((p, &mode), &l) in lp.periods.iter().zip(seq).zip(&len) {
        let h = lp.dt_h * l as f64;
        let [to_load, discharge, charge, curtail, short, surplus] =
            [(); 6].map(|_| vars.add(variable().min(0.0)));
        let next = vars.add(variable().min(b.e_min_kwh).max(b.e_max_kwh));
        rows.push((to_load + discharge + short - surplus).eq(p.demand_kw));
        rows.push((to_load + charge + curtail).eq(p.wind_kw + p.solar_kw));
        rows.push(Expression::from(charge).leq(b.charge_kw));
        rows.push(Expression::from(discharge).leq(b.discharge_kw));
        rows.push((next - e - (b.eta_c * h) * charge + (h / b.eta_d) * discharge).eq(0.0));
        if mode != BatteryMode::Charging {
            rows.push(Expression::from(charge).eq(0.0));
        }
        if mode != BatteryMode::Discharging {
            rows.push(Expression::from(discharge).eq(0.0));
        }
        obj += (w.track_per_kwh * h) * (short + surplus)
            + (w.throughput_per_kwh * h) * (charge + discharge)
            + (w.curtail_per_kwh * h) * curtail;
        e = next;
    }
    let deficit = vars.add(variable().min(0.0));
    rows.push((e + deficit).geq(b.e_target_kwh));
    obj += w.terminal_per_kwh * deficit;
    let mut model = vars
        .minimise(obj.clone())
        .using(good_lp::solvers::highs::highs);
    model.set_verbose(false);
    for r in rows {
        model.add_constraint(r);
    }
    let sol = model.solve().expect("a fixed-mode plan is always feasible");
    let switches = (0..seq.len())
        .filter(|&q| seq[q] != if q == 0 { m.previous } else { seq[q - 1] })
        .count();
    let active: usize = seq
        .iter()
        .zip(&len)
        .filter(|(x, _)| **x != BatteryMode::Idle)
        .map(|(_, l)| l)
        .sum();
    sol.eval(&obj) + m.switch_penalty * switches as f64 + m.mode_cost * active as f64
}

#[test]
fn the_mode_milp_finds_the_optimum_an_exhaustive_enumeration_finds() {
    // Every mode sequence of a short horizon that keeps the dwell and the carry, each priced by
    // its own LP: the cheapest must be what the MILP (solved to a 1e-6 gap) reports, and the
    // MILP's own modes must price at its objective. Uniform horizons, and non-uniform ones whose
    // dwell and carry count base periods across long periods (all modes binary here).
    use BatteryMode::{Charging, Discharging, Idle};
    for (n, flip, previous, carry, dwell, penalty, lengths) in [
        (6, 2, Idle, 0, 2, 50.0, vec![]),
        (6, 1, Charging, 1, 3, 20.0, vec![]),
        (7, 3, Discharging, 2, 2, 100.0, vec![]),
        (6, 1, Idle, 0, 1, 0.0, vec![]),
        (7, 2, Charging, 0, 4, 5.0, vec![]),
        (7, 2, Idle, 0, 4, 30.0, vec![1, 1, 1, 3, 3, 5, 5]),
        (6, 1, Discharging, 3, 6, 10.0, vec![1, 1, 2, 3, 5, 5]),
        (7, 1, Charging, 2, 3, 40.0, vec![1, 2, 1, 2, 4, 4, 4]),
    ] {
        let mut lp = alternating(n, flip, spec(previous, carry, dwell, penalty));
        lp.lengths = lengths;
        let len = lengths_of(&lp);
        let milp = lp.solve(LpBackend::Highs, 10.0).unwrap();
        let mut best = (f64::INFINITY, Vec::new());
        let mut feasible = 0;
        for code in 0..3usize.pow(n as u32) {
            let seq: Vec<BatteryMode> = (0..n)
                .map(|p| [Charging, Discharging, Idle][code / 3usize.pow(p as u32) % 3])
                .collect();
            if !keeps_dwell_and_carry(&seq, &len, dwell, carry, previous) {
                continue;
            }
            feasible += 1;
            let c = fixed_mode_cost(&lp, &seq);
            if c < best.0 {
                best = (c, seq);
            }
        }
        let case = format!(
            "n {n}, flip {flip}, {previous:?}, carry {carry}, dwell {dwell}, lengths {len:?}"
        );
        assert!(feasible > n, "{case}: only {feasible} sequences");
        let tol = 2e-6 * best.0.abs().max(1.0);
        assert!(
            (milp.objective - best.0).abs() <= tol,
            "{case}: MILP {} against the enumeration's {} ({:?})",
            milp.objective,
            best.0,
            best.1
        );
        let own = modes_of(&milp);
        assert!(
            keeps_dwell_and_carry(&own, &len, dwell, carry, previous),
            "{case}: {own:?}"
        );
        assert!(
            (fixed_mode_cost(&lp, &own) - milp.objective).abs() <= tol,
            "{case}: the MILP's modes {own:?} price at {}, not {}",
            fixed_mode_cost(&lp, &own),
            milp.objective
        );
    }
}
