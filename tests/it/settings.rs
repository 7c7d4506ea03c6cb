//! FO's QP settings (`[supervisor.fo.qp]`): read, checked, located in errors, passed to the
//! back ends, and costed by the budget.

use super::common::{assert_error, scenario};
use hwb::{ErrorKind, Scenario};

/// `paper_discharging` cut to 30 s, with `qp` (a table body) under the `fo_clarabel` entry.
fn with_qp(qp: &str) -> (String, std::path::PathBuf) {
    let path = scenario("paper_discharging");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("duration_s = 1200.0", "duration_s = 30.0")
        .replacen(
            "backend = \"clarabel\"\n",
            &format!("backend = \"clarabel\"\n[supervisor.fo.qp]\n{qp}"),
            1,
        );
    (text, path)
}

fn metrics(text: &str, path: &std::path::Path) -> hwb::Metrics {
    let sc = Scenario::from_text(text, path).unwrap();
    let r =
        hwb::workbench::run_many(&sc, &["fo_clarabel".to_string()], None, false, false).unwrap();
    r[0].metrics.clone()
}

#[test]
fn qp_settings_reach_the_back_end() {
    let (default_text, path) = with_qp("");
    let (same_text, _) = with_qp("clarabel_max_iter = 100\nclarabel_tol = 1e-12\n");
    let (starved_text, _) = with_qp("clarabel_max_iter = 1\n");
    let base = metrics(&default_text, &path);
    // The defaults written out are the defaults (every metric but the compute times).
    let same = metrics(&same_text, &path);
    assert_eq!(
        (
            same.rmse_kw,
            same.max_abs_error_kw,
            same.soc_final,
            same.fallbacks
        ),
        (
            base.rmse_kw,
            base.max_abs_error_kw,
            base.soc_final,
            base.fallbacks
        )
    );
    // One interior-point iteration cannot solve the projection: the supervisor falls back.
    let starved = metrics(&starved_text, &path);
    assert_eq!(base.fallbacks, 0);
    assert!(
        starved.fallbacks > 0,
        "one Clarabel iteration solved every step: {starved:?}"
    );
}

#[test]
fn qp_settings_are_checked_and_located() {
    let (text, path) = with_qp("clarabel_tolerance = 1e-9\n");
    let line = text
        .lines()
        .position(|l| l.starts_with("clarabel_tolerance"))
        .unwrap()
        + 1;
    let e = Scenario::from_text(&text, &path).unwrap_err();
    assert_error(
        &e,
        ErrorKind::UnknownKey,
        &path,
        Some(line),
        Some("supervisor[3].fo.qp.clarabel_tolerance"),
    );
    let (text, _) = with_qp("clarabel_tol = 0.5\n");
    let e = Scenario::from_text(&text, &path).unwrap_err();
    assert_eq!(e.field.as_deref(), Some("supervisor[3].fo.qp.clarabel_tol"));
    assert!(e.to_string().contains("[1e-15, 0.001]"), "{e}");
    let (text, _) = with_qp("dense_max_iter = 0\n");
    let e = Scenario::from_text(&text, &path).unwrap_err();
    assert_eq!(
        e.field.as_deref(),
        Some("supervisor[3].fo.qp.dense_max_iter")
    );
}

#[test]
fn a_larger_iteration_cap_is_budgeted() {
    let (base_text, path) = with_qp("");
    let (big_text, _) = with_qp("clarabel_max_iter = 10000\n");
    let work = |text: &str| {
        let sc = Scenario::from_text(text, &path).unwrap();
        let entry = sc.supervisor("fo_clarabel").unwrap();
        hwb::budget::estimate_run(&sc, &[entry], hwb::budget::Outputs::default()).work()
    };
    let (a, b) = (work(&base_text), work(&big_text));
    // 1000 decisions, each costed 100 times its default-cap work; nothing else changes.
    let extra = 99.0 * 1000.0 * hwb::supervisor::fo::DECISION_WORK_CLARABEL;
    assert!(
        ((b - a) - extra).abs() <= 1e-9 * extra,
        "a 100x iteration cap adds {} to the budget, not {extra}",
        b - a
    );
}
