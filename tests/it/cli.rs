//! The command line on the tiny scenario, and its error behaviour.

use super::common::{bad, root, scenario, tmp_dir};
use std::process::Command;

fn hwb() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_hwb"));
    c.current_dir(root());
    c
}

#[test]
fn run_writes_trace_and_metrics() {
    let out = tmp_dir("cli_run");
    let o = hwb()
        .args([
            "run",
            scenario("tiny").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        stdout.contains("RMSE kW") && stdout.contains("rule"),
        "{stdout}"
    );
    assert!(stdout.contains("real time"), "timing printed: {stdout}");
    let dir = out.join("tiny/run");
    let trace = std::fs::read_to_string(dir.join("traces/rule.csv")).unwrap();
    let lines: Vec<&str> = trace.lines().collect();
    assert_eq!(lines.len(), 241, "header + 240 steps");
    assert!(lines[0].starts_with("t_s,demand_kw,plant_kw,error_kw"));
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert!(m["supervisors"]["rule"]["rmse_kw"].as_f64().unwrap() > 0.0);
    assert!(
        std::fs::read_to_string(dir.join("metrics.csv"))
            .unwrap()
            .starts_with("supervisor,")
    );
    // No temporary files left behind.
    for e in std::fs::read_dir(&dir).unwrap() {
        let n = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!n.starts_with('.'), "leftover {n}");
    }
}

#[test]
fn compare_writes_a_summary() {
    let out = tmp_dir("cli_compare");
    let o = hwb()
        .args([
            "compare",
            "tiny",
            "--out",
            out.to_str().unwrap(),
            "--no-trace",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(out.join("tiny/summary.md")).unwrap();
    assert!(
        md.contains("| rule |") && md.contains("hwb compare tiny"),
        "{md}"
    );
    assert!(!out.join("tiny/traces").exists());
}

#[test]
fn decide_prints_a_decision() {
    let dir = tmp_dir("cli_decide");
    let obs = dir.join("obs.json");
    std::fs::write(
        &obs,
        r#"{"t_s": 0, "demand_kw": 9000, "wind_kw": 4000, "solar_kw": 3000, "battery_kw": 0, "soc": 0.5,
            "wind_speed_mps": 9, "wind_dir_deg": 270, "ghi_w_m2": 800, "dni_w_m2": 700, "dhi_w_m2": 100, "air_temp_c": 25}"#,
    )
    .unwrap();
    let o = hwb()
        .args([
            "decide",
            "tiny",
            "--supervisor",
            "rule",
            "--observation",
            obs.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // Deficit of 2 MW while not discharging, SOC low: K = (7 - (9 + 2))/2 = -2 MW.
    assert_eq!(v["components"]["wind_kw"].as_f64().unwrap(), 6000.0);
    assert_eq!(v["components"]["battery_kw"].as_f64().unwrap(), 2000.0);
    // Feeding the state back continues from it.
    let st = dir.join("state.json");
    std::fs::write(&st, v["state"].to_string()).unwrap();
    let o2 = hwb()
        .args([
            "decide",
            "tiny",
            "-s",
            "rule",
            "--observation",
            obs.to_str().unwrap(),
            "--state",
            st.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert!(o2.status.success());
    let v2: serde_json::Value = serde_json::from_slice(&o2.stdout).unwrap();
    // Wind was asked for 6 MW and gave 4: saturated, keeps 6 MW.
    assert_eq!(v2["components"]["wind_kw"].as_f64().unwrap(), 6000.0);
    assert_eq!(
        v2["decision"]["diagnostics"]["active_constraints"]
            .as_u64()
            .unwrap()
            & 2,
        2
    );
}

#[test]
fn bad_input_exits_non_zero_with_a_located_message() {
    let p = root().join("tests/data/bad/scenarios/negative_capacity.toml");
    let o = hwb()
        .args(["run", p.to_str().unwrap(), "--no-trace"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        err.contains("negative_capacity.toml:27: field `battery.energy_kwh`"),
        "{err}"
    );
    assert!(
        !err.contains("panicked") && !err.contains("backtrace"),
        "{err}"
    );
    let o = hwb().args(["run", "no_such_scenario"]).output().unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no scenario `no_such_scenario`"));
    let o = hwb()
        .args(["run", "tiny", "--supervisor", "nope", "--no-trace"])
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("no supervisor `nope`"));
    let _ = bad("x");
}

#[test]
fn the_book_lists_the_declared_ranges() {
    let readme = std::fs::read_to_string(root().join("docs/src/ranges.md")).unwrap();
    let (a, b) = (
        readme.find("<!-- ranges:begin -->").unwrap(),
        readme.find("<!-- ranges:end -->").unwrap(),
    );
    let listed = readme[a + "<!-- ranges:begin -->".len()..b].trim();
    assert_eq!(
        listed,
        hwb::scenario::ranges_markdown().trim(),
        "docs/src/ranges.md differs from `hwb ranges`: paste its output between the markers"
    );
}
