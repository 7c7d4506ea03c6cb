//! The feedback-optimization supervisor shows the paper's behaviour on the paper scenarios.

use super::common::{root, scenario};
use hwb::workbench::{self, RunResult, TraceSink};
use hwb::{Row, Scenario, Status, build_inputs};

fn run(name: &str, sup: &str) -> (Scenario, RunResult) {
    let sc = Scenario::load(&scenario(name)).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let r = workbench::run_entry(
        &sc,
        &inputs,
        sc.supervisor(sup).unwrap(),
        &TraceSink::Memory,
    )
    .unwrap();
    (sc, r)
}

fn rows(r: &RunResult) -> &[Row] {
    &r.trace.as_ref().unwrap().rows
}

fn mean(v: impl Iterator<Item = f64>) -> f64 {
    let (s, n) = v.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    s / n.max(1) as f64
}

#[test]
fn charging_tracks_charges_and_follows_the_sun() {
    for sup in ["fo", "fo_tuned"] {
        let (sc, r) = run("paper_charging", sup);
        let rows = rows(&r);
        let b = sc.spec.battery.as_ref().unwrap();
        // Tracks the ~50 MW demand: after the first 30 s within 2 % at 97 % of the steps, and
        // within 1 % RMS. (The rest are the two cloud edges at 13:50 and 14:15 MST, when the sun
        // falls by 20-25 MW within a minute faster than FO releases the charging battery.)
        let after: Vec<&Row> = rows.iter().filter(|x| x.t_s > 30.0).collect();
        let outside = after
            .iter()
            .filter(|x| x.error_kw().abs() > 0.02 * x.demand_kw)
            .count();
        assert!(
            outside as f64 <= 0.03 * after.len() as f64,
            "{sup}: {outside} steps outside 2 %"
        );
        let rms =
            (after.iter().map(|x| x.error_kw().powi(2)).sum::<f64>() / after.len() as f64).sqrt();
        assert!(
            rms < 0.01 * r.metrics.mean_demand_kw,
            "{sup}: RMS error after 30 s {rms}"
        );
        assert!((45_000.0..56_000.0).contains(&r.metrics.mean_demand_kw));
        // The battery only charges, and SOC rises (by 0.3 MWh at least: the paper's Qb = 2
        // grows the charge at only eta*Qb = 1.9 kW/s, fo_tuned's Qb = 100 far faster).
        assert!(
            rows.iter().all(|x| x.plant.battery_kw <= 1e-6),
            "{sup}: battery discharged"
        );
        assert!(
            r.metrics.soc_final > b.soc_initial + 300.0 / b.energy_kwh,
            "{sup}: SOC {}",
            r.metrics.soc_final
        );
        // Solar carries most of the load while the irradiance is high.
        let sunny: Vec<&Row> = rows.iter().filter(|x| x.weather.dni_w_m2 > 600.0).collect();
        assert!(sunny.len() > 10_000);
        let solar = mean(sunny.iter().map(|x| x.decision.set_points.solar_to_load_kw));
        let wind = mean(sunny.iter().map(|x| x.decision.set_points.wind_to_load_kw));
        assert!(
            solar > 2.0 * wind,
            "{sup}: solar {solar} vs wind {wind} to load"
        );
        // Through the largest fall of solar availability (DNI ~900 -> ~200 W/m2 near 13:50 MST):
        // the solar set point follows the availability down, wind or the battery takes over, tracking
        // holds.
        let step = (60.0 / sc.dt_s()) as usize;
        let (drop, i0) = (0..rows.len() - step)
            .map(|i| {
                (
                    rows[i].plant.solar_available_kw - rows[i + step].plant.solar_available_kw,
                    i,
                )
            })
            .fold((0.0, 0), |a, b| if b.0 > a.0 { b } else { a });
        assert!(
            drop > 25_000.0,
            "{sup}: the scenario has its sudden fall ({drop})"
        );
        let cap = sc.spec.solar.as_ref().unwrap().capacity_dc_kw;
        let window = &rows[i0..(i0 + 2 * step).min(rows.len())];
        // The solar set point comes down with the sun, within FO's own model error of the
        // plant's availability (its isotropic model sees up to a few MW more in diffuse light),
        // and tracking holds through the fall.
        let sp_solar = |x: &Row| x.decision.set_points.components().solar_kw;
        let (s0, s1) = (sp_solar(&window[0]), sp_solar(window.last().unwrap()));
        let avail_end = window.last().unwrap().plant.solar_available_kw;
        assert!(
            s0 - s1 > 0.5 * (s0 - avail_end),
            "{sup}: solar set point {s0} -> {s1}, availability down to {avail_end}"
        );
        for x in window {
            assert!(
                sp_solar(x) <= x.plant.solar_available_kw + 0.05 * cap,
                "{sup} t {}: solar sp {} avail {}",
                x.t_s,
                sp_solar(x),
                x.plant.solar_available_kw
            );
        }
        // Tracking holds wherever wind and sun can still cover the demand; where they cannot
        // (a charging-mode battery does not discharge), the plant gives nearly all they have.
        let avail = |x: &Row| x.plant.wind_available_kw + x.plant.solar_available_kw;
        let (coverable, short): (Vec<&Row>, Vec<&Row>) =
            window.iter().partition(|x| avail(x) >= x.demand_kw);
        let held = coverable
            .iter()
            .filter(|x| x.error_kw().abs() <= 0.02 * x.demand_kw)
            .count();
        assert!(
            held as f64 >= 0.95 * coverable.len() as f64,
            "{sup}: tracking held at {held} of {} coverable steps",
            coverable.len()
        );
        for x in short {
            assert!(
                x.plant.plant_kw >= 0.9 * avail(x),
                "{sup} t {}: {} of {} available",
                x.t_s,
                x.plant.plant_kw,
                avail(x)
            );
        }
        let w0 = window[0].decision.set_points.components().wind_kw;
        let w1 = window
            .last()
            .unwrap()
            .decision
            .set_points
            .components()
            .wind_kw;
        // The loss is made up by raising the wind set point or releasing the battery's charge
        // (fo_tuned charges at 20 MW with the wind already near its availability; fo charges
        // little and raises the wind).
        let (b0, b1) = (
            window[0].plant.battery_kw,
            window.last().unwrap().plant.battery_kw,
        );
        assert!(
            (w1 - w0) + (b1 - b0) > 5_000.0,
            "{sup}: wind set point {w0} -> {w1}, battery {b0} -> {b1}"
        );
    }
}

#[test]
fn discharging_uses_wind_and_sun_before_the_battery() {
    for sup in ["fo", "fo_tuned"] {
        let (_, r) = run("paper_discharging", sup);
        let rows = rows(&r);
        assert!(
            rows.iter().all(|x| x.plant.battery_kw >= -1e-6),
            "{sup}: battery charged"
        );
        let max_b = rows.iter().map(|x| x.plant.battery_kw).fold(0.0, f64::max);
        assert!(
            max_b > 19_900.0,
            "{sup}: battery reaches its 20 MW limit ({max_b})"
        );
        assert!((74_000.0..81_000.0).contains(&r.metrics.mean_demand_kw));
        // While the battery gives all it can, wind and solar deliver (nearly) all they have.
        let at_limit: Vec<&Row> = rows
            .iter()
            .filter(|x| x.plant.battery_kw > 19_900.0)
            .collect();
        assert!(at_limit.len() > 1000);
        let used = mean(at_limit.iter().map(|x| x.plant.wind_kw + x.plant.solar_kw));
        let avail = mean(
            at_limit
                .iter()
                .map(|x| x.plant.wind_available_kw + x.plant.solar_available_kw),
        );
        assert!(used > 0.95 * avail, "{sup}: used {used} of {avail}");
        // And when wind and sun have spare power the battery backs off: over the longest
        // stretch with 10 MW to spare it falls by at least 5 MW (the gradient flow's pace,
        // eta*Qb, sets how fast; the direction is the behaviour).
        let spare = |x: &Row| {
            x.plant.wind_available_kw + x.plant.solar_available_kw > x.demand_kw + 10_000.0
        };
        let (mut best, mut start) = ((0, 0), None);
        for (i, x) in rows.iter().enumerate() {
            match (spare(x), start) {
                (true, None) => start = Some(i),
                (false, Some(s)) => {
                    if i - s > best.1 - best.0 {
                        best = (s, i);
                    }
                    start = None;
                }
                _ => {}
            }
        }
        if let Some(s) = start
            && rows.len() - s > best.1 - best.0
        {
            best = (s, rows.len());
        }
        assert!(
            best.1 - best.0 > 1000,
            "{sup}: no stretch with power to spare"
        );
        let (b0, b1) = (
            rows[best.0].plant.battery_kw,
            rows[best.1 - 1].plant.battery_kw,
        );
        assert!(
            b1 < b0 - 5_000.0,
            "{sup}: battery {b0} -> {b1} with power to spare"
        );
    }
}

#[test]
fn fo_beats_the_rules_and_stays_in_bounds() {
    for name in ["paper_charging", "paper_discharging"] {
        let sc = Scenario::load(&scenario(name)).unwrap();
        let results = workbench::run_many(&sc, &[], None, false, false).unwrap();
        let get = |n: &str| results.iter().find(|r| r.supervisor == n).unwrap();
        let rule = get("rule").metrics.rmse_kw;
        for fo in ["fo", "fo_tuned"] {
            let m = &get(fo).metrics;
            assert!(
                m.rmse_kw < rule,
                "{name}: {fo} RMSE {} vs rule {rule}",
                m.rmse_kw
            );
            assert_eq!(
                (m.setpoint_violations, m.soc_violations, m.fallbacks),
                (0, 0, 0),
                "{name} {fo}"
            );
        }
        // Every set point of every step lies in [0, rating] (checked by the runner per decision).
        for r in &results {
            assert_eq!(r.metrics.setpoint_violations, 0, "{name} {}", r.supervisor);
        }
    }
}

#[test]
fn back_ends_give_the_same_run() {
    let (_, dense) = run("paper_discharging", "fo");
    let (_, clar) = run("paper_discharging", "fo_clarabel");
    let (a, b) = (rows(&dense), rows(&clar));
    let mut worst = 0.0f64;
    for (x, y) in a.iter().zip(b) {
        let (u, v) = (
            x.decision.set_points.to_array(),
            y.decision.set_points.to_array(),
        );
        for i in 0..5 {
            worst = worst.max((u[i] - v[i]).abs() / u[i].abs().max(1000.0));
        }
        assert_eq!(x.decision.diagnostics.backend, "dense");
        assert_eq!(y.decision.diagnostics.backend, "clarabel");
    }
    assert!(worst < 1e-6, "set points differ by {worst} relative");
    assert!((dense.metrics.rmse_kw - clar.metrics.rmse_kw).abs() < 1e-6 * dense.metrics.rmse_kw);
}

#[test]
fn unstable_gains_are_warned_about_once() {
    let (_, r) = run("paper_charging", "fo");
    assert_eq!(r.outcome.warnings.len(), 1, "{:?}", r.outcome.warnings);
    let w = &r.outcome.warnings[0];
    assert!(w.contains("0.03 * 0.95 * 45 * 2 = 2.565"), "{w}");
    let (_, t) = run("paper_charging", "fo_tuned");
    assert!(t.outcome.warnings.is_empty(), "{:?}", t.outcome.warnings);
}

#[test]
fn infeasible_steps_fall_back_and_the_run_goes_on() {
    let p = root().join("tests/data/fo_fallback.toml");
    let sc = Scenario::load(&p).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let r = workbench::run_entry(
        &sc,
        &inputs,
        sc.supervisor("fo_rate_limited").unwrap(),
        &TraceSink::Memory,
    )
    .unwrap();
    let rows = &r.trace.as_ref().unwrap().rows;
    assert_eq!(rows.len(), inputs.n, "the run completes");
    assert!(
        r.metrics.fallbacks >= 1,
        "fallbacks {}",
        r.metrics.fallbacks
    );
    assert_eq!(rows[0].decision.status, Status::Fallback);
    assert_eq!(rows.last().unwrap().fallbacks_total, r.metrics.fallbacks);
    // The fallback clipped u onto the bounds: never above the rating, and later steps are normal.
    assert_eq!(r.metrics.setpoint_violations, 0);
    assert!(
        rows.iter()
            .skip(10)
            .any(|x| x.decided && x.decision.status == Status::Ok)
    );
}
