//! Malformed scenarios: every error names the file, the line and the field; shipped scenarios load.

use super::common::{assert_error, root};
use hwb::ErrorKind as K;
use hwb::Scenario;

fn bad_scenario(name: &str) -> std::path::PathBuf {
    root().join("tests/data/bad/scenarios").join(name)
}

/// Loads the scenario and builds its inputs and plant (where file problems surface).
fn load_all(p: &std::path::Path) -> hwb::Result<()> {
    let sc = Scenario::load(p)?;
    let inputs = hwb::build_inputs(&sc)?;
    let series = hwb::PlantSeries::of(&sc, &inputs)?;
    hwb::Plant::new(&sc, &inputs, &series)?;
    for e in &sc.spec.supervisor {
        hwb::supervisor::build(e, &sc)?;
    }
    Ok(())
}

#[test]
fn malformed_scenarios_are_located() {
    let cases: &[(&str, K, Option<usize>, Option<&str>)] = &[
        (
            "unknown_key.toml",
            K::UnknownKey,
            Some(27),
            Some("battery.capacity_kwh"),
        ),
        (
            "missing_key.toml",
            K::MissingKey,
            Some(5),
            Some("time.dt_s"),
        ),
        (
            "wrong_type.toml",
            K::WrongType,
            Some(7),
            Some("time.duration_s"),
        ),
        (
            "negative_capacity.toml",
            K::OutOfRange,
            Some(27),
            Some("battery.energy_kwh"),
        ),
        (
            "zero_capacity.toml",
            K::OutOfRange,
            Some(19),
            Some("solar.capacity_dc_kw"),
        ),
        (
            "soc_min_above_max.toml",
            K::InvalidValue,
            Some(29),
            Some("battery.soc_min"),
        ),
        (
            "soc_initial_outside.toml",
            K::InvalidValue,
            Some(28),
            Some("battery.soc_initial"),
        ),
        ("dt_zero.toml", K::OutOfRange, Some(8), Some("time.dt_s")),
        (
            "dt_negative.toml",
            K::OutOfRange,
            Some(8),
            Some("time.dt_s"),
        ),
        (
            "period_not_multiple.toml",
            K::InvalidValue,
            Some(9),
            Some("time.supervisory_period_s"),
        ),
        (
            "duration_not_multiple.toml",
            K::InvalidValue,
            Some(7),
            Some("time.duration_s"),
        ),
        (
            "unknown_supervisor_kind.toml",
            K::UnknownKey,
            Some(50),
            Some("supervisor[0].fuzzy_logic"),
        ),
        (
            "supervisor_without_kind.toml",
            K::MissingKey,
            Some(49),
            Some("supervisor[0].name"),
        ),
        (
            "duplicate_supervisor.toml",
            K::InvalidValue,
            Some(54),
            Some("supervisor[1].name"),
        ),
        (
            "unknown_demand_kind.toml",
            K::UnknownKey,
            Some(43),
            Some("demand"),
        ),
        (
            "bad_start_time.toml",
            K::BadTimestamp,
            Some(6),
            Some("time.start_utc"),
        ),
        ("toml_syntax.toml", K::TomlSyntax, Some(24), Some("battery")),
        ("empty.toml", K::MissingKey, Some(1), Some("time")),
        (
            "rule_bad_alpha.toml",
            K::OutOfRange,
            Some(52),
            Some("supervisor[0].rule_based.filter_alpha"),
        ),
        (
            "layout_length.toml",
            K::InvalidValue,
            Some(17),
            Some("wind.layout_x_m"),
        ),
        (
            "fault_unknown_field.toml",
            K::UnknownKey,
            Some(54),
            Some("measurement_fault[0].field"),
        ),
        (
            "fault_bad_window.toml",
            K::InvalidValue,
            Some(57),
            Some("measurement_fault[0].to_s"),
        ),
        (
            "fo_switching_zero_dwell.toml",
            K::OutOfRange,
            Some(60),
            Some("supervisor[1].fo_switching.milp.dwell_intervals"),
        ),
        (
            "dispatch_replan_not_multiple.toml",
            K::InvalidValue,
            Some(57),
            Some("supervisor[1].dispatch.replan_every_s"),
        ),
    ];
    for (file, kind, line, field) in cases {
        let p = bad_scenario(file);
        let e = match Scenario::load(&p) {
            Ok(_) => panic!("{file} was accepted"),
            Err(e) => e,
        };
        assert_error(&e, *kind, &p, *line, *field);
    }
}

#[test]
fn data_problems_surface_when_inputs_are_built() {
    let dir = root().join("tests/data/bad/scenarios");
    let e = load_all(&bad_scenario("duration_not_covered.toml")).unwrap_err();
    assert_error(
        &e,
        K::Coverage,
        &dir.join("short_wind.csv"),
        None,
        Some("time_utc"),
    );
    assert!(e.message.contains("2024-06-24T19:01:59.500Z"), "{e}");
    let e = load_all(&bad_scenario("wind_gap.toml")).unwrap_err();
    assert_error(
        &e,
        K::Gap,
        &dir.join("gappy_wind.csv"),
        Some(62),
        Some("time_utc"),
    );
    let e = load_all(&bad_scenario("missing_turbine_table.toml")).unwrap_err();
    assert_eq!(e.kind, K::Io);
    assert!(e.to_string().contains("nrel_7MW.csv"), "{e}");
}

#[test]
fn shipped_scenarios_load_and_build() {
    let mut n = 0;
    for entry in std::fs::read_dir(root().join("scenarios")).unwrap() {
        let p = entry.unwrap().path();
        if p.extension().is_some_and(|x| x == "toml") {
            load_all(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
            n += 1;
        }
    }
    assert!(n >= 4);
    // The built-in default works from anywhere.
    let sc = Scenario::builtin_default().unwrap();
    assert_eq!(sc.name, hwb::scenario::DEFAULT_SCENARIO);
    hwb::build_inputs(&sc).unwrap();
}

/// Every numeric key of every scenario the repository ships or tests with (every default
/// filled in) has a declared range: a key added without one would go unchecked.
#[test]
fn every_numeric_key_has_a_declared_range() {
    let mut dirs = vec![
        super::common::root().join("scenarios"),
        super::common::root().join("scenarios/long"),
        super::common::root().join("tests/data/plant"),
    ];
    for class in [
        "panics", "budget", "garbage", "outside", "outputs", "messages",
    ] {
        dirs.push(
            super::common::root()
                .join("tests/data/bad/hostile")
                .join(class),
        );
    }
    let mut checked = 0;
    for d in dirs {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_none_or(|x| x != "toml") {
                continue;
            }
            let Ok(sc) = hwb::Scenario::load(&p) else {
                continue;
            };
            let v = serde_json::to_value(&sc.spec).unwrap();
            let missing = hwb::limits::undeclared(hwb::supervisor::registry::scenario_ranges(), &v);
            assert!(
                missing.is_empty(),
                "{}: undeclared {missing:?}",
                p.display()
            );
            // Each kind's table with every default filled in, against the kind's own ranges.
            for e in &sc.spec.supervisor {
                let kind = hwb::supervisor::registry::kind(e).unwrap();
                let table = hwb::supervisor::registry::params(e).unwrap().serialized();
                let missing = hwb::limits::undeclared(&kind.table_ranges(), &table);
                assert!(
                    missing.is_empty(),
                    "{} `{}`: undeclared {missing:?}",
                    p.display(),
                    e.name
                );
            }
            checked += 1;
        }
    }
    assert!(checked >= 10, "{checked} scenarios checked");
    // The other documents: an observation, and the states `hwb decide` prints.
    let obs = serde_json::to_value(hwb::Observation::default()).unwrap();
    assert!(hwb::limits::undeclared(hwb::limits::Doc::Observation.ranges(), &obs).is_empty());
    let states = hwb::supervisor::registry::all_state_ranges();
    let rule = serde_json::json!({ "rule_based": hwb::supervisor::rule::RuleState::default() });
    assert!(hwb::limits::undeclared(&states, &rule).is_empty());
    let fo = serde_json::json!({ "fo": { "u_kw": [0.0, 0.0, 0.0, 0.0, 0.0] } });
    assert!(hwb::limits::undeclared(&states, &fo).is_empty());
}
