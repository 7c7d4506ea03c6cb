//! Bookkeeping that can fail: the battery's stored energy against the power it exchanged (with
//! every limit hit), the metrics recomputed from written trace CSVs independently of
//! `src/metrics`, and the delivered energy against the demand and the signed error.
//!
//! The battery semantics checked are Hercules 2.2 `BatterySimple`'s, as documented in
//! `tests/data/reference/README.md`: internal capacity = `energy_kwh / sqrt(eta_rt)`, SOC =
//! stored / internal, charging stores `sqrt(eta_rt) * P`, discharging draws `P / sqrt(eta_rt)`,
//! self-discharge `E / tau` by explicit Euler on the energy before the step.

use super::common::{root, scenario, tmp_dir};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::Path;

/// Relative agreement to `tol` (absolute below magnitude 1).
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * a.abs().max(b.abs()).max(1.0)
}

/// The stored-energy step of the documented semantics, kWh.
fn stored_step(e_kwh: f64, power_kw: f64, eta: f64, tau_s: f64, dt_s: f64) -> f64 {
    let (charge, discharge) = ((-power_kw).max(0.0), power_kw.max(0.0));
    e_kwh + (eta * charge - discharge / eta - e_kwh / (tau_s / 3600.0)) * dt_s / 3600.0
}

#[test]
fn battery_stored_energy_follows_its_power_with_every_limit_hit() {
    // A request sequence that drives the battery into every limit: the charge and discharge
    // rates, the ramp limits, both SOC limits, the local-generation cap on charging, with
    // self-discharge throughout and steps of different lengths.
    let dir = tmp_dir("accounting_battery");
    let system = dir.join("battery.toml");
    let (rate, energy, rt, tau, ramp): (f64, f64, f64, f64, f64) =
        (500.0, 60.0, 0.81, 20_000.0, 40.0);
    std::fs::write(
        &system,
        format!(
            "charge_rate_kw = {rate}\ndischarge_rate_kw = {rate}\nenergy_kwh = {energy}\n\
             soc_initial = 0.5\nsoc_min = 0.1\nsoc_max = 0.9\nroundtrip_efficiency = {rt}\n\
             ramp_up_kw_per_s = {ramp}\nramp_down_kw_per_s = {ramp}\nself_discharge_tau_s = {tau}\n"
        ),
    )
    .unwrap();
    let mut req = String::from("dt_s,power_setpoint_kw,local_generation_kw\n");
    let mut rows: Vec<(f64, f64, f64)> = Vec::new();
    for k in 0..2400 {
        let dt = [1.0, 2.0, 0.5][k % 3];
        let (p, g) = match k / 300 {
            0 => (-2.0 * rate, 5.0 * rate), // charge beyond the rate, to SOC max
            1 => (2.0 * rate, 0.0),         // discharge beyond the rate, to SOC min
            2 => (if k % 2 == 0 { -rate } else { rate }, 5.0 * rate), // ramp-bound flips
            3 => (-2.0 * rate, 0.3 * rate), // charging capped by local generation
            4 => (0.0, 0.0),                // self-discharge only
            5 => (-rate, 5.0 * rate),
            6 => (1.5 * rate, 0.0),
            _ => (-0.25 * rate, 5.0 * rate),
        };
        rows.push((dt, p, g));
        writeln!(req, "{dt},{p},{g}").unwrap();
    }
    let requests = dir.join("requests.csv");
    std::fs::write(&requests, req).unwrap();
    let out = hwb::plant::standalone::battery(&system, &requests).unwrap();
    let eta = rt.sqrt();
    let internal = energy / eta;
    let mut e = 0.5 * internal;
    let (mut hit_rate, mut hit_ramp, mut hit_max, mut hit_min, mut hit_gen) =
        (false, false, false, false, false);
    let mut prev = 0.0;
    for ((dt, p_req, g), s) in rows.iter().zip(&out) {
        let expect = stored_step(e, s.power_kw, eta, tau, *dt);
        let got = s.soc * internal;
        assert!(
            close(got, expect, 1e-9),
            "stored {got} kWh, the power says {expect}"
        );
        e = got;
        hit_rate |= (s.power_kw.abs() - rate).abs() < 1e-9;
        hit_ramp |=
            (s.power_kw - prev).abs() > 1.0 && ((s.power_kw - prev).abs() - ramp * dt).abs() < 1e-9;
        // At a SOC limit the energy bound binds; self-discharge then moves the SOC by
        // E / tau * dt (below 1e-4 here) within the step.
        hit_max |= (s.soc - 0.9).abs() < 1e-4;
        hit_min |= (s.soc - 0.1).abs() < 1e-4;
        hit_gen |= *p_req < -*g && (-s.power_kw - g).abs() < 1e-9;
        prev = s.power_kw;
    }
    assert!(
        hit_rate && hit_ramp && hit_max && hit_min && hit_gen,
        "limits hit: rate {hit_rate}, ramp {hit_ramp}, max {hit_max}, min {hit_min}, \
         generation {hit_gen}"
    );
}

/// One trace CSV: column name -> values.
fn read_trace(path: &Path) -> HashMap<String, Vec<f64>> {
    let mut rdr = csv::Reader::from_path(path).unwrap();
    let hdr: Vec<String> = rdr.headers().unwrap().iter().map(str::to_string).collect();
    let mut cols: HashMap<String, Vec<f64>> = HashMap::new();
    for r in rdr.records() {
        let r = r.unwrap();
        for (h, c) in hdr.iter().zip(r.iter()) {
            if let Ok(v) = c.parse::<f64>() {
                cols.entry(h.clone()).or_default().push(v);
            }
        }
    }
    cols
}

#[test]
fn metrics_are_recomputed_from_the_written_traces() {
    // Every supervisor of two scenarios (both battery modes, planners, FO, the rule), through
    // the CLI as a user runs it; the metrics recomputed here from each trace CSV alone.
    for name in ["paper_charging", "tiny"] {
        let sc = hwb::Scenario::load(&scenario(name)).unwrap();
        let out = tmp_dir(&format!("accounting_{name}"));
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_hwb"))
            .args(["run", scenario(name).to_str().unwrap(), "--out"])
            .arg(&out)
            .current_dir(root())
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let dir = out.join(name).join("run");
        let m: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap())
                .unwrap();
        let dt = sc.dt_s();
        let capacity = sc.spec.battery.as_ref().unwrap().energy_kwh;
        for e in &sc.spec.supervisor {
            let t = read_trace(&dir.join("traces").join(format!("{}.csv", e.name)));
            let (d, p) = (&t["demand_kw"], &t["plant_kw"]);
            let n = d.len() as f64;
            let err: Vec<f64> = p.iter().zip(d).map(|(p, d)| p - d).collect();
            let rmse = (err.iter().map(|x| x * x).sum::<f64>() / n).sqrt();
            let mae = err.iter().map(|x| x.abs()).sum::<f64>() / n;
            let max_abs = err.iter().fold(0.0_f64, |m, x| m.max(x.abs()));
            let within = err
                .iter()
                .zip(d)
                .filter(|(e, d)| e.abs() <= 0.02 * d.abs())
                .count() as f64
                / n;
            let to_mwh = dt / 3.6e6;
            let shortfall = err.iter().map(|x| (-x).max(0.0)).sum::<f64>() * to_mwh;
            let surplus = err.iter().map(|x| x.max(0.0)).sum::<f64>() * to_mwh;
            let curt = |avail: &str, used: &str| {
                t[avail]
                    .iter()
                    .zip(&t[used])
                    .map(|(a, u)| (a - u).max(0.0))
                    .sum::<f64>()
                    * to_mwh
            };
            let curtailment =
                curt("wind_available_kw", "wind_kw") + curt("solar_available_kw", "solar_kw");
            let throughput = t["battery_kw"].iter().map(|b| b.abs()).sum::<f64>() * to_mwh;
            let cycles = throughput * 1000.0 / (2.0 * capacity);
            let got = &m["supervisors"][&e.name];
            for (k, want) in [
                ("rmse_kw", rmse),
                ("mae_kw", mae),
                ("max_abs_error_kw", max_abs),
                ("within_2pct_share", within),
                ("shortfall_mwh", shortfall),
                ("surplus_mwh", surplus),
                ("curtailment_mwh", curtailment),
                ("battery_throughput_mwh", throughput),
                ("battery_cycles", cycles),
            ] {
                let v = got[k].as_f64().unwrap();
                assert!(
                    close(v, want, 1e-9),
                    "{name}/{}: {k} = {v} in metrics.json, {want} from the trace",
                    e.name
                );
            }
            // The delivered energy is the demand plus the signed error, in the metrics too.
            let plant = got["plant_mwh"].as_f64().unwrap();
            let demand = got["demand_mwh"].as_f64().unwrap();
            assert!(
                close(plant, demand + surplus - shortfall, 1e-9),
                "{name}/{}: plant {plant} MWh vs demand {demand} + surplus - shortfall",
                e.name
            );
        }
    }
}

#[test]
fn closed_loop_battery_bookkeeping_holds_step_by_step() {
    // The plant's battery in the closed loop, from the trace alone: each step's SOC change is
    // what its power explains (no self-discharge configured here).
    let sc = hwb::Scenario::load(&scenario("day_realistic")).unwrap();
    let b = sc.spec.battery.clone().unwrap();
    let inputs = hwb::build_inputs(&sc).unwrap();
    let r = hwb::workbench::run_entry(
        &sc,
        &inputs,
        sc.supervisor("rule").unwrap(),
        &hwb::workbench::TraceSink::Memory,
    )
    .unwrap();
    let eta = b.roundtrip_efficiency.sqrt();
    let internal = b.energy_kwh / eta;
    let tau = b.self_discharge_tau_s.unwrap_or(f64::INFINITY);
    let mut e = b.soc_initial * internal;
    let mut moved = 0.0;
    for row in &r.trace.unwrap().rows {
        let expect = stored_step(e, row.plant.battery_kw, eta, tau, sc.dt_s());
        let got = row.plant.soc * internal;
        assert!(
            close(got, expect, 1e-9),
            "step {}: {got} vs {expect}",
            row.k
        );
        moved += (got - e).abs();
        e = got;
    }
    assert!(
        moved > 0.1 * internal,
        "the battery is used ({moved} kWh moved)"
    );
}
