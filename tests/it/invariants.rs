//! Invariants by property test over random plants, inputs and supervisor parameters: SOC within
//! its limits, battery power within its power (and, away from the energy limits, ramp) limits,
//! set points finite and within the ratings, no NaN or inf in a trace.

use super::common::root;
use hwb::workbench::{self, TraceSink};
use hwb::{Scenario, build_inputs};
use proptest::prelude::*;

#[derive(Debug, Clone)]
struct Case {
    wind: Option<(u32, f64, bool)>,
    solar: Option<(f64, [f64; 4])>,
    battery: (f64, f64, f64, f64, f64, f64, f64, Option<f64>, bool),
    demand: u8,
    demand_kw: (f64, f64),
    supervisor: u8,
    gains: (f64, f64, f64, f64, bool),
    seed: u64,
}

fn case() -> impl Strategy<Value = Case> {
    (
        prop::option::of((1u32..4, 0.0f64..25.0, any::<bool>())),
        prop::option::of((
            1000.0f64..20000.0,
            [0.0f64..1000.0, 0.0..900.0, 0.0..300.0, -10.0..40.0],
        )),
        (
            500.0f64..8000.0,
            200.0f64..4000.0,
            200.0f64..4000.0,
            0.0f64..0.3,
            0.7f64..1.0,
            0.0f64..1.0,
            0.7f64..1.0,
        ),
        (prop::option::of(10.0f64..2000.0), any::<bool>()),
        (0u8..3, 0.0f64..30000.0, 0.0f64..30000.0),
        (
            // Every kind the registry knows, so a new one is covered without editing this test.
            0u8..hwb::supervisor::KINDS.len() as u8,
            (
                0.01f64..2.0,
                0.0f64..100.0,
                0.1f64..2.0,
                0.5f64..1.0,
                any::<bool>(),
            ),
        ),
        0u64..1000,
    )
        .prop_filter("a plant needs a generator", |(w, s, ..)| {
            w.is_some() || s.is_some()
        })
        .prop_map(
            |(wind, solar, b, (ramp, grid), (demand, d0, d1), (supervisor, gains), seed)| Case {
                wind,
                solar,
                battery: (b.0, b.1, b.2, b.3, b.4, b.5, b.6, ramp, grid),
                demand,
                demand_kw: (d0, d1),
                supervisor,
                gains,
                seed,
            },
        )
}

fn scenario_text(c: &Case) -> String {
    let table = root().join("scenarios/data/turbines/nrel_5MW.csv");
    let mut s = format!(
        "name = \"prop\"\n[time]\nstart_utc = \"2024-06-24T18:00:00Z\"\nduration_s = 300.0\ndt_s = 1.0\nsupervisory_period_s = 1.0\nseed = {}\n",
        c.seed
    );
    if let Some((n, _, _)) = c.wind {
        s += &format!(
            "[wind]\nn_turbines = {n}\nturbine_table = {:?}\nrotor_diameter_m = 125.88\nhub_height_m = 90.0\n",
            table.display().to_string()
        );
    }
    if let Some((cap, _)) = c.solar {
        s += &format!(
            "[solar]\ncapacity_dc_kw = {cap}\nlatitude_deg = 39.74\nlongitude_deg = -105.18\nelevation_m = 1829.0\n"
        );
    }
    let (e, ch, dis, lo, hi, init, rt, ramp, grid) = c.battery;
    let init = lo + (hi - lo) * init;
    s += &format!(
        "[battery]\ncharge_rate_kw = {ch}\ndischarge_rate_kw = {dis}\nenergy_kwh = {e}\nsoc_initial = {init}\nsoc_min = {lo}\nsoc_max = {hi}\nroundtrip_efficiency = {rt}\nallow_grid_charging = {grid}\n"
    );
    if let Some(r) = ramp {
        s += &format!("ramp_up_kw_per_s = {r}\nramp_down_kw_per_s = {r}\n");
    }
    if let Some((_, v, synthetic)) = c.wind {
        if synthetic {
            let mean = v.max(3.0);
            s += &format!(
                "[inputs.wind.synthetic]\nmean_mps = {mean}\nperturbation_mps = {}\ndirection_deg = 250.0\n",
                0.25 * mean
            );
        } else {
            s += &format!("[inputs.wind.constant]\nspeed_mps = {v}\ndirection_deg = 250.0\n");
        }
    }
    if let Some((_, [g, dn, dh, t])) = c.solar {
        s += &format!(
            "[inputs.solar.constant]\nghi_w_m2 = {g}\ndni_w_m2 = {dn}\ndhi_w_m2 = {dh}\nair_temp_c = {t}\n"
        );
    }
    let (d0, d1) = c.demand_kw;
    s += &match c.demand {
        0 => format!("[demand.step]\nbefore_kw = {d0}\nafter_kw = {d1}\nat_s = 150.0\n"),
        1 => {
            format!("[demand.ramp]\nfrom_kw = {d0}\nto_kw = {d1}\nstart_s = 30.0\nend_s = 270.0\n")
        }
        _ => format!(
            "[demand.rega]\nbase_kw = {}\nband_kw = {}\n",
            d0.max(d1),
            0.2 * d0.max(d1)
        ),
    };
    let (qr, qb, beta, eta, charging) = c.gains;
    let kind = &hwb::supervisor::KINDS[usize::from(c.supervisor)];
    s += &match kind.name {
        // FO and dispatch with drawn gains and options; every other kind with its example.
        "fo" => format!(
            "[[supervisor]]\nname = \"s\"\n[supervisor.fo]\nmode = \"{}\"\nqr = {qr}\nqb = {qb}\nbeta = {beta}\neta = {eta}\n",
            if charging { "charging" } else { "discharging" }
        ),
        "dispatch" => format!(
            "[[supervisor]]\nname = \"s\"\n[supervisor.dispatch]\nperiod_s = 60.0\ninterpolate = {charging}\n{}",
            if beta > 1.0 {
                "replan_every_s = 120.0\n"
            } else {
                ""
            }
        ),
        name => format!(
            "[[supervisor]]\nname = \"s\"\n[supervisor.{name}]\n{}",
            kind.example
        ),
    };
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]
    #[test]
    fn every_run_keeps_its_invariants(c in case()) {
        let text = scenario_text(&c);
        let sc = Scenario::from_text(&text, &root().join("tests/prop.toml")).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        let inputs = build_inputs(&sc).unwrap();
        let r = workbench::run_entry(&sc, &inputs, &sc.spec.supervisor[0], &TraceSink::Memory).map_err(|e| TestCaseError::fail(format!("{e}\n{text}")))?;
        let t = r.trace.unwrap();
        let b = sc.spec.battery.as_ref().unwrap();
        let info = t.info.as_ref().unwrap();
        let mut prev: Option<&hwb::Row> = None;
        for row in &t.rows {
            let p = &row.plant;
            let vals = [p.plant_kw, p.wind_kw, p.solar_kw, p.battery_kw, p.soc, p.wind_available_kw, p.solar_available_kw, p.battery_reject_kw, row.demand_kw];
            prop_assert!(vals.iter().all(|v| v.is_finite()), "non-finite at t = {}: {p:?}", row.t_s);
            prop_assert!(row.decision.set_points.is_finite());
            prop_assert!(row.within_bounds, "set points outside the ratings at t = {}: {:?}", row.t_s, row.decision.set_points);
            prop_assert!(p.soc >= b.soc_min - 1e-9 && p.soc <= b.soc_max + 1e-9, "SOC {} at t = {}", p.soc, row.t_s);
            prop_assert!(p.battery_kw <= b.discharge_rate_kw + 1e-6 && -p.battery_kw <= b.charge_rate_kw + 1e-6);
            if let (Some(q), Some(ramp)) = (prev, b.ramp_up_kw_per_s) {
                // Away from the energy limits and from the generation cap on charging, the ramp
                // limit holds (where they conflict, energy and rate win by design).
                let margin = 0.02;
                let free = p.soc > b.soc_min + margin && p.soc < b.soc_max - margin
                    && q.plant.soc > b.soc_min + margin && q.plant.soc < b.soc_max - margin
                    && -p.battery_kw < 0.9 * (p.wind_kw + p.solar_kw) && -q.plant.battery_kw < 0.9 * (q.plant.wind_kw + q.plant.solar_kw);
                if free && !b.allow_grid_charging {
                    let dp = (p.battery_kw - q.plant.battery_kw).abs();
                    prop_assert!(dp <= ramp * info.dt_s + 1e-6, "ramp {dp} > {ramp} at t = {}", row.t_s);
                }
            }
            prev = Some(row);
        }
        prop_assert_eq!(r.metrics.soc_violations, 0);
        prop_assert_eq!(r.metrics.setpoint_violations, 0);
    }
}
