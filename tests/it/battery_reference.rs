//! The battery against Hercules 2.2 `BatterySimple`'s reference run (three cases, 153 rows),
//! to 1e-6 relative in power, reject and SOC, through `hwb plant battery`'s path.

use super::common::{root, tmp_dir};
use hwb::plant::standalone;
use std::fmt::Write as _;

/// The battery TOML of each reference case (the h_dicts of the reference JSON).
fn system(case: &str) -> &'static str {
    match case {
        "regression_simple" => {
            "charge_rate_kw = 20000.0\ndischarge_rate_kw = 20000.0\nenergy_kwh = 80000.0\nsoc_initial = 0.5\nsoc_min = 0.1\nsoc_max = 0.9\n"
        }
        "regression_usage_calc" => {
            "charge_rate_kw = 2000.0\ndischarge_rate_kw = 2000.0\nenergy_kwh = 8000.0\nsoc_initial = 0.23\nsoc_min = 0.1\nsoc_max = 0.9\nroundtrip_efficiency = 0.9\nself_discharge_tau_s = 100.0\n"
        }
        "sine_rte0.9" => {
            "charge_rate_kw = 20000.0\ndischarge_rate_kw = 20000.0\nenergy_kwh = 80000.0\nsoc_initial = 0.5\nsoc_min = 0.1\nsoc_max = 0.9\nroundtrip_efficiency = 0.9\n"
        }
        other => panic!("unknown case {other}"),
    }
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-6 * b.abs().max(scale)
}

#[test]
fn reproduces_hercules_battery_simple() {
    let mut rdr =
        csv::Reader::from_path(root().join("tests/data/reference/hercules_battery_simple.csv"))
            .unwrap();
    let mut cases: Vec<(String, Vec<csv::StringRecord>)> = Vec::new();
    for rec in rdr.records() {
        let r = rec.unwrap();
        match cases.last_mut() {
            Some((c, v)) if *c == r[0] => v.push(r),
            _ => cases.push((r[0].to_string(), vec![r])),
        }
    }
    let mut rows = 0;
    for (case, recs) in &cases {
        let dir = tmp_dir(&format!("battery_{case}"));
        std::fs::write(dir.join("battery.toml"), system(case)).unwrap();
        // Hercules' component sign is + = charging; the workbench's is + = discharging.
        let mut req = String::from("dt_s,power_setpoint_kw,local_generation_kw\n");
        for r in recs {
            let sp: f64 = r[4].parse().unwrap();
            writeln!(req, "{},{},{}", &r[3], -sp, &r[5]).unwrap();
        }
        std::fs::write(dir.join("requests.csv"), req).unwrap();
        let out =
            standalone::battery(&dir.join("battery.toml"), &dir.join("requests.csv")).unwrap();
        assert_eq!(out.len(), recs.len());
        for (r, s) in recs.iter().zip(&out) {
            let num = |i: usize| r[i].parse::<f64>().unwrap();
            let (p_ref, rej_ref, soc_ref) = (num(7), num(8), num(9));
            // Powers compare on the scale of the request (1 kW floor), SOC absolutely.
            let scale = num(4).abs().max(1.0);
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
            rows += 1;
        }
    }
    assert_eq!(rows, 153);
}
