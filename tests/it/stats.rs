//! The paired statistics against values computed once with SciPy (`tests/data/stats/`: the
//! script, its output, and the versions it ran with).

use super::common::root;
use hwb::stats::{bootstrap_ci, wilcoxon};

fn reference() -> serde_json::Value {
    let text =
        std::fs::read_to_string(root().join("tests/data/stats/scipy_reference.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn floats(v: &serde_json::Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

#[test]
fn wilcoxon_matches_scipy_exact_and_approximate() {
    let r = reference();
    let cases = r["wilcoxon"].as_array().unwrap();
    assert!(cases.len() >= 8);
    for c in cases {
        let d = floats(&c["d"]);
        let w = wilcoxon(&d);
        let (stat, p) = (
            c["statistic"].as_f64().unwrap(),
            c["p_value"].as_f64().unwrap(),
        );
        assert_eq!(w.statistic, stat, "n = {}", d.len());
        assert!(
            (w.p_value - p).abs() <= 1e-12 * p.max(1e-300) + 1e-15,
            "n = {}: hwb {} scipy {p} (exact: {})",
            d.len(),
            w.p_value,
            w.exact
        );
    }
}

#[test]
fn bootstrap_matches_scipy_percentile_interval_within_monte_carlo_error() {
    let r = reference();
    for c in r["bootstrap_percentile_95"].as_array().unwrap() {
        let x = floats(&c["x"]);
        // One value per day: the within-day resampling is the identity, so this is the plain
        // percentile bootstrap of the mean that SciPy computes.
        let by_day: Vec<Vec<f64>> = x.iter().map(|v| vec![*v]).collect();
        let ci = bootstrap_ci(&by_day, 50_000, 0.95, 11);
        let (lo, hi) = (c["lo"].as_f64().unwrap(), c["hi"].as_f64().unwrap());
        let width = hi - lo;
        // Monte Carlo error of a 2.5 % quantile with 50 000 resamples is ~0.5 % of the width.
        assert!((ci.lo - lo).abs() < 0.02 * width, "lo {} vs {lo}", ci.lo);
        assert!((ci.hi - hi).abs() < 0.02 * width, "hi {} vs {hi}", ci.hi);
    }
}

#[test]
fn bootstrap_of_two_single_days_by_hand() {
    // Two days, one value each (a = 0, b = 1): the resampled mean is 0 (1/4), 0.5 (1/2) or
    // 1 (1/4), so the 2.5 % and 97.5 % quantiles are 0 and 1.
    let ci = bootstrap_ci(&[vec![0.0], vec![1.0]], 4000, 0.95, 3);
    assert_eq!((ci.lo, ci.hi, ci.estimate), (0.0, 1.0, 0.5));
    // Seeds within days are resampled: one day with values 0 and 1 spreads like the above.
    let ci = bootstrap_ci(&[vec![0.0, 1.0]], 4000, 0.95, 3);
    assert_eq!((ci.lo, ci.hi), (0.0, 1.0));
}
