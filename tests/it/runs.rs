//! Whole runs: energy balance, battery bookkeeping, limits, determinism.

use super::common::scenario;
use hwb::workbench::{self, TraceSink};
use hwb::{Scenario, build_inputs};

fn run_trace(name: &str, sup: &str) -> (Scenario, hwb::workbench::RunResult) {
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

#[test]
fn energy_balance_closes() {
    for name in ["tiny", "paper_charging", "day_realistic"] {
        let (sc, r) = run_trace(name, "rule");
        let t = r.trace.as_ref().unwrap();
        let dt = sc.dt_s();
        let (mut plant, mut wind, mut solar, mut charge, mut discharge) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for row in &t.rows {
            let p = &row.plant;
            // Per step: plant = wind + solar + battery (+ discharge).
            let rel = (p.plant_kw - (p.wind_kw + p.solar_kw + p.battery_kw)).abs()
                / p.plant_kw.abs().max(1.0);
            assert!(rel < 1e-12, "{name} step {}: {rel}", row.k);
            plant += p.plant_kw * dt;
            wind += p.wind_kw * dt;
            solar += p.solar_kw * dt;
            charge += (-p.battery_kw).max(0.0) * dt;
            discharge += p.battery_kw.max(0.0) * dt;
        }
        let balance = wind + solar - charge + discharge;
        assert!(
            (plant - balance).abs() <= 1e-9 * plant.abs(),
            "{name}: {plant} vs {balance}"
        );
        // The metrics' energies are the same integrals.
        let m = &r.metrics;
        assert!((m.plant_mwh - plant / 3.6e6).abs() <= 1e-9 * m.plant_mwh.abs());
        assert!(
            (m.battery_charge_mwh - charge / 3.6e6).abs()
                <= 1e-9 * m.battery_charge_mwh.abs().max(1e-9)
        );
    }
}

#[test]
fn battery_energy_bookkeeping_matches_efficiencies() {
    // Stored-energy change = eta * charge - discharge / eta (no self-discharge in day_realistic).
    let (sc, r) = run_trace("day_realistic", "rule");
    let b = sc.spec.battery.as_ref().unwrap();
    let eta = b.roundtrip_efficiency.sqrt();
    let internal = b.energy_kwh / eta;
    let m = &r.metrics;
    let stored_change_kwh = (m.soc_final - b.soc_initial) * internal;
    let expect = 1000.0 * (eta * m.battery_charge_mwh - m.battery_discharge_mwh / eta);
    assert!(
        (stored_change_kwh - expect).abs() < 1e-6 * internal,
        "{stored_change_kwh} vs {expect}"
    );
    assert!(m.battery_throughput_mwh > 1.0, "the battery is used");
}

#[test]
fn limits_hold_and_runs_are_deterministic() {
    for name in [
        "tiny",
        "paper_charging",
        "paper_discharging",
        "day_realistic",
    ] {
        let (sc, r1) = run_trace(name, "rule");
        let m = &r1.metrics;
        assert_eq!(m.soc_violations, 0, "{name}");
        assert_eq!(m.setpoint_violations, 0, "{name}");
        let b = sc.spec.battery.as_ref().unwrap();
        let t = r1.trace.as_ref().unwrap();
        for row in &t.rows {
            let p = &row.plant;
            assert!(
                p.battery_kw <= b.discharge_rate_kw + 1e-9
                    && -p.battery_kw <= b.charge_rate_kw + 1e-9
            );
            // Wind follows its set point at once downward; it may exceed the instantaneous
            // available power while its filter decays after a lull (Hercules' filter model).
            let c = row.decision.set_points.components();
            assert!(
                p.wind_kw <= c.wind_kw.max(0.0) + 1e-6,
                "{name} step {}",
                row.k
            );
            assert!(p.solar_kw <= p.solar_available_kw + 1e-9);
        }
        let (_, r2) = run_trace(name, "rule");
        let a: Vec<f64> = t.rows.iter().map(|r| r.plant.plant_kw).collect();
        let b2: Vec<f64> = r2
            .trace
            .unwrap()
            .rows
            .iter()
            .map(|r| r.plant.plant_kw)
            .collect();
        assert!(a == b2, "{name}: runs differ");
    }
}

#[test]
fn supervisors_see_the_same_inputs() {
    let sc = Scenario::load(&scenario("paper_charging")).unwrap();
    let a = build_inputs(&sc).unwrap();
    let b = build_inputs(&sc).unwrap();
    assert_eq!(a, b);
    // The seed moves the synthetic wind and the demand.
    let mut sc2 = sc.clone();
    sc2.spec.time.seed += 1;
    let c = build_inputs(&sc2).unwrap();
    assert_ne!(a.wind_speed_mps, c.wind_speed_mps);
    assert_ne!(a.demand_kw, c.demand_kw);
    assert_eq!(a.ghi_w_m2, c.ghi_w_m2);
}
