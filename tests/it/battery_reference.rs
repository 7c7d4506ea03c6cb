//! The battery against Hercules 2.2 `BatterySimple`'s reference run (three cases, 153 rows),
//! to 1e-6 relative in power, reject and SOC.

use super::common::root;
use hwb::plant::battery::{Battery, BatteryParams};

fn params(case: &str) -> (BatteryParams, f64) {
    let base = BatteryParams {
        energy_kwh: 80_000.0,
        charge_rate_kw: 20_000.0,
        discharge_rate_kw: 20_000.0,
        soc_min: 0.1,
        soc_max: 0.9,
        soc_initial: 0.5,
        roundtrip_efficiency: 1.0,
        ramp_up_kw_per_s: f64::INFINITY,
        ramp_down_kw_per_s: f64::INFINITY,
        self_discharge_tau_s: f64::INFINITY,
        allow_grid_charging: false,
    };
    match case {
        "regression_simple" => (base, 0.5),
        "regression_usage_calc" => (
            BatteryParams {
                energy_kwh: 8_000.0,
                charge_rate_kw: 2_000.0,
                discharge_rate_kw: 2_000.0,
                soc_initial: 0.23,
                roundtrip_efficiency: 0.9,
                self_discharge_tau_s: 100.0,
                ..base
            },
            1.0,
        ),
        "sine_rte0.9" => (
            BatteryParams {
                roundtrip_efficiency: 0.9,
                ..base
            },
            600.0,
        ),
        other => panic!("unknown case {other}"),
    }
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(scale)
}

#[test]
fn reproduces_hercules_battery_simple() {
    let path = root().join("tests/data/reference/hercules_battery_simple.csv");
    let mut rdr = csv::Reader::from_path(&path).unwrap();
    let mut current: Option<(String, Battery, f64)> = None;
    let mut rows = 0;
    for rec in rdr.records() {
        let r = rec.unwrap();
        let case = r[0].to_string();
        let num = |i: usize| r[i].parse::<f64>().unwrap();
        if current.as_ref().is_none_or(|c| c.0 != case) {
            let (p, dt) = params(&case);
            current = Some((case.clone(), Battery::new(p), dt));
        }
        let (_, b, dt) = current.as_mut().unwrap();
        assert_eq!(num(3), *dt);
        // Hercules' component sign is + = charging; ours is + = discharging.
        let setpoint_charge = num(4);
        let local = num(5);
        let soc_before = num(6);
        assert!(
            close(b.soc(), soc_before, 1.0),
            "{case} step {}: soc before {} vs {}",
            &r[1],
            b.soc(),
            soc_before
        );
        let s = b.step(-setpoint_charge, local, *dt);
        let (p_ref, rej_ref, soc_ref) = (num(7), num(8), num(9));
        // Powers compare on the scale of the request (1 kW floor), SOC absolutely.
        let scale = setpoint_charge.abs().max(1.0);
        assert!(
            close(-s.power_kw, p_ref, scale),
            "{case} step {}: power {} vs {p_ref}",
            &r[1],
            -s.power_kw
        );
        assert!(
            close(-s.reject_kw, rej_ref, scale),
            "{case} step {}: reject {} vs {rej_ref}",
            &r[1],
            -s.reject_kw
        );
        assert!(
            close(s.soc, soc_ref, 1.0),
            "{case} step {}: soc {} vs {soc_ref}",
            &r[1],
            s.soc
        );
        assert!(
            close(b.stored_kwh(), num(10), 1.0),
            "{case} step {}: energy",
            &r[1]
        );
        rows += 1;
    }
    assert_eq!(rows, 153);
}
