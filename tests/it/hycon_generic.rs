//! hycon 0.8's Generic supervisor (`[supervisor.rule_based] variant = "generic"`): golden
//! single-step records generated with hycon 0.8 from PyPI (`tests/data/hycon08/generate.py`,
//! provenance in `records.json`) through `hwb decide`, and hand-computed branches.

use super::common::root;
use hwb::Scenario;
use hwb::workbench::{decide, parse_observation};

/// The records' plant (3 × NREL 5 MW, 20 MW PV, 10 MW / 20 MWh battery) with a limit, grid
/// charging and a curtailment order.
fn scenario(limit: Option<f64>, grid: bool, order: Option<&str>) -> Scenario {
    let plant = limit.map_or(String::new(), |l| {
        format!("[plant]\ninterconnect_limit_kw = {l:?}\n\n")
    });
    let order = order.map_or(String::new(), |o| format!("curtailment_order = {o}\n"));
    let text = format!(
        r#"name = "generic"
[time]
start_utc = "2024-06-24T19:00:00Z"
duration_s = 60.0
dt_s = 1.0
supervisory_period_s = 1.0
seed = 1

{plant}[wind]
n_turbines = 3
turbine_table = "data/turbines/nrel_5MW.csv"
rotor_diameter_m = 125.88
hub_height_m = 90.0

[solar]
capacity_dc_kw = 20000.0
dc_ac_ratio = 1.0
latitude_deg = 39.7442
longitude_deg = -105.1778
elevation_m = 1829.0

[battery]
charge_rate_kw = 10000.0
discharge_rate_kw = 10000.0
energy_kwh = 20000.0
soc_initial = 0.5
soc_min = 0.1
soc_max = 0.9
allow_grid_charging = {grid}

[inputs.wind.constant]
speed_mps = 9.0
direction_deg = 270.0

[inputs.solar.constant]
ghi_w_m2 = 800.0
dni_w_m2 = 700.0
dhi_w_m2 = 100.0
air_temp_c = 25.0

[demand.constant]
power_kw = 10000.0

[[supervisor]]
name = "generic"
[supervisor.rule_based]
variant = "generic"
{order}"#
    );
    Scenario::from_text(&text, &root().join("scenarios/generic.toml")).unwrap()
}

/// The weather fields of an observation (the Generic rules read none of them).
const WEATHER: &str = "\"wind_speed_mps\": 9.0, \"wind_dir_deg\": 270.0, \"ghi_w_m2\": 800.0, \
                       \"dni_w_m2\": 700.0, \"dhi_w_m2\": 100.0, \"air_temp_c\": 25.0";

/// An observation's JSON at t = 0 (demand left out when `None`).
fn obs_json(demand: Option<f64>, w: f64, s: f64, b: f64, soc: f64) -> String {
    let demand = demand.map_or(String::new(), |d| format!("\"demand_kw\": {d:?}, "));
    format!(
        "{{\"t_s\": 0.0, {demand}\"wind_kw\": {w:?}, \"solar_kw\": {s:?}, \"battery_kw\": {b:?}, \
         \"soc\": {soc:?}, {WEATHER}}}"
    )
}

/// One `hwb decide` step of `obs_json`'s observation; returns the wind, solar and battery set
/// points.
fn step(sc: &Scenario, demand: Option<f64>, w: f64, s: f64, b: f64, soc: f64) -> [f64; 3] {
    let obs = parse_observation(sc, &obs_json(demand, w, s, b, soc)).unwrap();
    let out = decide(sc, "generic", &obs, None).unwrap();
    let c = out.components;
    [c.wind_kw, c.solar_kw, c.battery_kw]
}

#[test]
fn generic_matches_hycon_0_8_on_its_golden_records() {
    let text = std::fs::read_to_string(root().join("tests/data/hycon08/records.json")).unwrap();
    let doc: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(doc["provenance"]["hycon"], "0.8");
    let records = doc["records"].as_array().unwrap();
    assert!(records.len() >= 20);
    let (mut binding, mut no_reference) = (0, 0);
    for (i, r) in records.iter().enumerate() {
        let f = |k: &str| r[k].as_f64();
        let limit = f("interconnect_limit_kw");
        let order = match r["curtailment_order"].as_str().unwrap() {
            "default" => None,
            // hycon's [0, 1, 2]: wind curtailed first, so brought in last.
            "wind_first" => Some(r#"["wind", "solar", "battery"]"#),
            o => panic!("order {o}"),
        };
        let sc = scenario(limit, r["allow_grid_charging"].as_bool().unwrap(), order);
        let demand = f("demand_kw");
        let got = step(
            &sc,
            demand,
            f("wind_kw").unwrap(),
            f("solar_kw").unwrap(),
            f("battery_kw").unwrap(),
            f("soc").unwrap(),
        );
        // hycon's set points after hwb's documented rating clip (null = +inf).
        let h = &r["hycon"];
        let v = |k: &str| h[k].as_f64().unwrap_or(f64::INFINITY);
        let want = [
            v("wind_setpoint_kw").clamp(0.0, 15_000.0),
            v("solar_setpoint_kw").clamp(0.0, 20_000.0),
            v("battery_setpoint_kw").clamp(-10_000.0, 10_000.0),
        ];
        for k in 0..3 {
            assert!(
                (got[k] - want[k]).abs() <= 1.0,
                "record {i}: component {k}: hwb {} vs hycon {} ({r})",
                got[k],
                want[k]
            );
        }
        // The same limit given as the observation's dynamic one (hycon's
        // `dynamic_interconnect_limit`) on a plant without a static limit: the same set points,
        // as hycon's reference is min(limit, dynamic limit, demand).
        if let Some(l) = limit {
            let sc = scenario(None, r["allow_grid_charging"].as_bool().unwrap(), order);
            let text = obs_json(
                demand,
                f("wind_kw").unwrap(),
                f("solar_kw").unwrap(),
                f("battery_kw").unwrap(),
                f("soc").unwrap(),
            );
            let text = format!(
                "{}, \"interconnect_limit_kw\": {l:?}}}",
                text.trim_end_matches('}')
            );
            let o = parse_observation(&sc, &text).unwrap();
            let c = decide(&sc, "generic", &o, None).unwrap().components;
            assert_eq!(
                [c.wind_kw, c.solar_kw, c.battery_kw],
                got,
                "record {i} (dynamic)"
            );
        }
        if limit.is_some_and(|l| demand.is_none_or(|d| d > l)) {
            binding += 1;
        }
        if demand.is_none() {
            no_reference += 1;
        }
    }
    assert!(
        binding >= 5 && no_reference >= 3,
        "{binding} {no_reference}"
    );
}

#[test]
fn generic_branches_by_hand() {
    // No limit, no grid charging, SOC mid-range: A = 10 MW; R = 20 MW. Wind 8 MW measured gets
    // R + A = 30 MW; solar gets 30 - 8 = 22 -> its 20 MW rating; the battery R - (8 + 6) = 6 MW.
    let sc = scenario(None, false, None);
    assert_eq!(
        step(&sc, Some(20_000.0), 8000.0, 6000.0, 0.0, 0.5),
        [15_000.0, 20_000.0, 6000.0]
    );
    // SOC within 0.01 of its maximum: A = 0, so wind gets R = 20 MW (its 15 MW rating).
    let [w, s, b] = step(&sc, Some(12_000.0), 8000.0, 6000.0, 0.0, 0.895);
    assert_eq!((w, s, b), (12_000.0, 4000.0, -2000.0));
    // The same at SOC 0.88 (0.02 below): A = 10 MW again.
    let [w, _, _] = step(&sc, Some(12_000.0), 8000.0, 6000.0, 0.0, 0.88);
    assert_eq!(w, 15_000.0);
    // The limit binds: R = min(9 MW limit, 20 MW demand) = 9 MW; the battery gets
    // 9 - (8 + 6) = -5 MW (charging), which local generation (14 MW) covers.
    let sc = scenario(Some(9000.0), false, None);
    assert_eq!(
        step(&sc, Some(20_000.0), 8000.0, 6000.0, 0.0, 0.5)[2],
        -5000.0
    );
    // Without grid charging a charge beyond local generation is cut to it: R = 0.5 MW, export
    // 1 + 1 = 2 MW, -1.5 MW asked, local generation 2 MW: -1.5. With R = 0 and no generation,
    // nothing: the battery's lower bound is -0.
    let sc = scenario(Some(500.0), false, None);
    assert_eq!(
        step(&sc, Some(20_000.0), 1000.0, 1000.0, 0.0, 0.5)[2],
        -1500.0
    );
    let sc = scenario(None, false, None);
    assert_eq!(step(&sc, Some(0.0), 0.0, 0.0, 0.0, 0.5)[2], 0.0);
    // A reference below zero (the plant should import 5 MW), 3 MW generated: with grid
    // charging the battery is asked -5 - 3 = -8 MW; without, only the local 3 MW.
    let sc = scenario(None, true, None);
    assert_eq!(
        step(&sc, Some(-5000.0), 2000.0, 1000.0, 0.0, 0.5)[2],
        -8000.0
    );
    let sc = scenario(None, false, None);
    assert_eq!(
        step(&sc, Some(-5000.0), 2000.0, 1000.0, 0.0, 0.5)[2],
        -3000.0
    );
    // No reference and no limit: everything at its rating, the battery discharging fully.
    assert_eq!(
        step(&sc, None, 8000.0, 6000.0, 0.0, 0.5),
        [15_000.0, 20_000.0, 10_000.0]
    );
    // No reference with a limit: R is the limit.
    let sc = scenario(Some(9000.0), false, None);
    assert_eq!(
        step(&sc, None, 8000.0, 6000.0, 0.0, 0.5),
        step(&sc, Some(9000.0), 8000.0, 6000.0, 0.0, 0.5)
    );
    // Curtailment order: wind curtailed first is brought in last, after solar and battery.
    // R = 9 MW, A = 10 MW: battery first gets R - 0 = 9 MW; solar R + A - (battery 0) = 19;
    // wind R + A - (0 + 6) = 13.
    let sc = scenario(Some(9000.0), false, Some(r#"["wind", "solar", "battery"]"#));
    assert_eq!(
        step(&sc, Some(20_000.0), 8000.0, 6000.0, 0.0, 0.5),
        [13_000.0, 19_000.0, 9000.0]
    );
}

#[test]
fn other_supervisors_need_a_reference_and_generic_settings_are_generic_only() {
    // Without demand and limit, the baseline rule is refused with the field named.
    let text = std::fs::read_to_string(root().join("scenarios/tiny.toml")).unwrap();
    let sc = Scenario::from_text(&text, &root().join("scenarios/tiny.toml")).unwrap();
    let obs = parse_observation(&sc, &obs_json(None, 1.0, 1.0, 0.0, 0.5)).unwrap();
    let e = decide(&sc, "rule", &obs, None).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("demand_kw"), "{e}");
    // With a limit it tracks the limit.
    let limited = text.replace(
        "[wind]",
        "[plant]\ninterconnect_limit_kw = 3000.0\n\n[wind]",
    );
    let sc = Scenario::from_text(&limited, &root().join("scenarios/tiny.toml")).unwrap();
    let a = decide(&sc, "rule", &obs, None).unwrap().components;
    let mut with = obs;
    with.demand_kw = 3000.0;
    assert_eq!(a, decide(&sc, "rule", &with, None).unwrap().components);
    // Refused, each naming its field with a line (found by an adversarial pass): a Generic-only
    // key on the baseline rules, even at its default value; `[plant]` written as an array
    // (serde would build the struct from it, past the range check); a curtailment order naming
    // a component the plant lacks.
    let path = root().join("scenarios/tiny.toml");
    for (bad, field) in [
        (
            text.replace(
                "filter_init = \"first_measurement\"",
                "filter_init = \"first_measurement\"\nproportional_gain = 1.0",
            ),
            "proportional_gain",
        ),
        (format!("plant = [-1e9, true]\n{text}"), "plant"),
        // A baseline-only key on the Generic rules.
        (
            text.replace(
                "filter_init = \"first_measurement\"",
                "variant = \"generic\"\nsoc_threshold = 0.5",
            ),
            "soc_threshold",
        ),
        // A nested struct as an array reaches its ranges too (the review's example).
        (
            text.replacen(
                "[wind]\n",
                "[wind]\nwake = [\"gauss\", \"window\", -5.0]\n",
                1,
            ),
            "wind.wake.window_s",
        ),
    ] {
        let e = Scenario::from_text(&bad, &path).unwrap_err();
        assert!(e.line.is_some(), "{e}");
        assert!(
            e.field.as_deref().is_some_and(|f| f.ends_with(field)),
            "{e}"
        );
    }
    let no_solar = text.replace(
        "filter_init = \"first_measurement\"",
        "variant = \"generic\"\ncurtailment_order = [\"battery\", \"solar\", \"wind\"]",
    );
    let (cut, end) = (
        no_solar.find("[solar]").unwrap(),
        no_solar.find("[battery]").unwrap(),
    );
    let (cut2, end2) = (
        no_solar.find("[inputs.solar.constant]").unwrap(),
        no_solar.find("[demand.step]").unwrap(),
    );
    let no_solar = format!(
        "{}{}{}{}",
        &no_solar[..cut],
        &no_solar[end..cut2],
        "",
        &no_solar[end2..]
    );
    let e = Scenario::from_text(&no_solar, &path).unwrap_err();
    assert!(
        e.field
            .as_deref()
            .is_some_and(|f| f.ends_with("curtailment_order[1]")),
        "{e}"
    );
    // An observation key that is not a field (a typo of demand_kw) is refused at its line; a
    // null demand is no reference, as the key left out; a demand that is not a number is
    // refused at its line.
    let sc = scenario(None, false, None);
    let typo = format!(
        "{{\"t_s\": 0.0,\n\"demand_KW\": 5.0, \"wind_kw\": 1.0, \"solar_kw\": 1.0, \
         \"battery_kw\": 0.0, \"soc\": 0.5, {WEATHER}}}"
    );
    let e = parse_observation(&sc, &typo).unwrap_err();
    assert_eq!(
        (e.field.as_deref(), e.line),
        (Some("demand_KW"), Some(2)),
        "{e}"
    );
    let null = typo.replace("\"demand_KW\": 5.0", "\"demand_kw\": null");
    assert_eq!(
        parse_observation(&sc, &null).unwrap().demand_kw,
        f64::INFINITY
    );
    // A key given twice is refused (serde_json would keep the last silently).
    let twice = typo.replace("\"demand_KW\": 5.0", "\"soc\": 0.9");
    let e = parse_observation(&sc, &twice).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("soc"), "{e}");
    assert!(e.line.is_some(), "{e}");
    let string = typo.replace("\"demand_KW\": 5.0", "\"demand_kw\": \"5\"");
    let e = parse_observation(&sc, &string).unwrap_err();
    assert_eq!(
        (e.field.as_deref(), e.line),
        (Some("demand_kw"), Some(2)),
        "{e}"
    );
}

#[test]
fn a_state_saved_from_another_supervisor_is_refused() {
    let path = root().join("scenarios/tiny.toml");
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[[supervisor]]\nname = \"rule2\"\n[supervisor.rule_based]\nsoc_threshold = 0.5\n";
    let sc = Scenario::from_text(&text, &path).unwrap();
    let obs = parse_observation(&sc, &obs_json(Some(5000.0), 1.0, 1.0, 0.0, 0.5)).unwrap();
    let state = decide(&sc, "rule", &obs, None).unwrap().state.unwrap();
    let saved = serde_json::to_string_pretty(&state).unwrap();
    assert!(hwb::workbench::parse_state(&sc, "rule", &saved).is_ok());
    let e = hwb::workbench::parse_state(&sc, "rule2", &saved).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("supervisor"), "{e}");
    assert!(e.line.is_some(), "{e}");
}
