//! Whole runs: limits and determinism (the bookkeeping is in `accounting.rs`).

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

#[test]
fn the_columnar_trace_holds_the_csv_trace_cell_for_cell() {
    // The Python package hands traces over as columns; they must be the CSV's values.
    let (_, r) = run_trace("paper_discharging", "dispatch_rolling");
    let buf = r.trace.as_ref().unwrap();
    let dir = super::common::tmp_dir("columns");
    let path = dir.join("t.csv");
    buf.write_csv(&path).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    let cols = buf.columns();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    assert_eq!(
        head,
        cols.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>()
    );
    // Every 997th row (the mode reason, quoted when it holds a comma, is compared as text).
    for (k, line) in text.lines().skip(1).enumerate().step_by(997) {
        let mut cells = Vec::new();
        let mut rest = line;
        while !rest.is_empty() || cells.len() < head.len() {
            if let Some(q) = rest.strip_prefix('"') {
                let end = q.find("\",").map_or(q.len() - 1, |i| i);
                cells.push(q[..end].to_string());
                rest = q.get(end + 2..).unwrap_or("");
            } else {
                let end = rest.find(',').unwrap_or(rest.len());
                cells.push(rest[..end].to_string());
                rest = rest.get(end + 1..).unwrap_or("");
            }
            if cells.len() >= head.len() {
                break;
            }
        }
        for ((name, col), cell) in cols.iter().zip(&cells) {
            match col {
                hwb::sim::Column::Numbers(v) => {
                    let want = if cell.is_empty() {
                        f64::NAN
                    } else {
                        cell.parse().unwrap()
                    };
                    assert!(
                        v[k].to_bits() == want.to_bits() || (v[k].is_nan() && want.is_nan()),
                        "row {k} {name}: {} vs {cell}",
                        v[k]
                    );
                }
                hwb::sim::Column::Text(v) => assert_eq!(&v[k], cell, "row {k} {name}"),
            }
        }
    }
}
