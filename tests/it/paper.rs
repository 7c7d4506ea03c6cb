//! The paper scenarios are set up as the paper states them, and the PJM score of a regulation
//! demand is taken about the generator's own base.

use super::common::{run_in_memory, scenario};
use hwb::metrics::pjm::BaseKind;
use hwb::workbench::{self, TraceSink};
use hwb::{Scenario, build_inputs};

/// Mean hub wind speed of consecutive blocks of `block_s` over the run, m/s.
fn block_means(name: &str, block_s: f64) -> (Vec<f64>, f64) {
    let sc = Scenario::load(&scenario(name)).unwrap();
    let x = build_inputs(&sc).unwrap();
    let per = (block_s / x.dt_s).round() as usize;
    let ws = &x.wind_speed_mps;
    let blocks = ws
        .chunks(per)
        .filter(|c| c.len() == per)
        .map(|c| c.iter().sum::<f64>() / per as f64)
        .collect();
    (blocks, ws.iter().sum::<f64>() / ws.len() as f64)
}

#[test]
fn the_charging_case_has_slowly_decreasing_wind() {
    // "slowly varying decrement of the wind speeds": every 10-min mean below the one before,
    // around the stated 8 m/s mean.
    for (name, blocks) in [("paper_charging", 3), ("paper_charging_1h", 6)] {
        let (m, mean) = block_means(name, 600.0);
        assert_eq!(m.len(), blocks, "{name}");
        assert!(m.windows(2).all(|w| w[1] < w[0]), "{name}: {m:?}");
        assert!((mean - 8.0).abs() <= 0.25, "{name}: {mean}");
        // Slowly: no 10-min step of more than the process's 2 m/s perturbation.
        assert!(m.windows(2).all(|w| w[0] - w[1] < 2.0), "{name}: {m:?}");
    }
}

#[test]
fn the_discharging_case_has_a_valley_or_a_peak() {
    let (m, mean) = block_means("paper_discharging", 300.0);
    assert_eq!(m.len(), 4);
    let turns = m
        .windows(3)
        .filter(|w| (w[1] - w[0]) * (w[2] - w[1]) < 0.0)
        .count();
    assert!(turns >= 1, "monotone: {m:?}");
    assert!((mean - 9.5).abs() <= 0.25, "{mean}");
}

fn pjm_base(sc: &Scenario, sup: &str) -> Option<BaseKind> {
    let inputs = build_inputs(sc).unwrap();
    let r =
        workbench::run_entry(sc, &inputs, sc.supervisor(sup).unwrap(), &TraceSink::None).unwrap();
    r.metrics.pjm_base
}

/// PJM's precision, written here from the Manual's definition as `docs/src/models-metrics.md`
/// states it and independently of `hwb::metrics::pjm`: 10-s bin means from the run's start
/// (a last partial bin dropped); per 5-min window (30 bins, scored when the data reach 5 min
/// past its end) `1 - mean|response - signal| / norm`, clipped to [0, 1], where `norm` is the
/// hour's mean |signal deviation| about `base` (or about the hour's mean when `None`); the mean
/// over a hour's windows, then over hours.
fn precision_by_hand(rows: &[(f64, f64, f64)], dt_s: f64, base: Option<f64>) -> f64 {
    // Bins by time (`floor(t / 10 s)`): the paper's 0.03-s step does not divide 10 s.
    let end_s = rows.last().map_or(0.0, |r| r.0) + dt_s;
    let n_bins = (end_s / 10.0 + 1e-9).floor() as usize;
    let mut sums = vec![(0.0, 0.0, 0usize); n_bins];
    for &(t, d, p) in rows {
        let k = (t / 10.0).floor() as usize;
        if k < n_bins {
            sums[k] = (sums[k].0 + d, sums[k].1 + p, sums[k].2 + 1);
        }
    }
    let bins: Vec<(f64, f64)> = sums
        .iter()
        .map(|&(d, p, c)| (d / c as f64, p / c as f64))
        .collect();
    let n = bins.len();
    let mut hours = Vec::new();
    for h0 in (0..n).step_by(360) {
        let h1 = (h0 + 360).min(n);
        let hour = &bins[h0..h1];
        let centre = base.unwrap_or(hour.iter().map(|b| b.0).sum::<f64>() / hour.len() as f64);
        let norm = hour.iter().map(|b| (b.0 - centre).abs()).sum::<f64>() / hour.len() as f64;
        let mut windows = Vec::new();
        let mut w0 = h0;
        while w0 + 30 <= h1 && w0 + 60 <= n {
            let err = bins[w0..w0 + 30]
                .iter()
                .map(|b| (b.1 - b.0).abs())
                .sum::<f64>()
                / 30.0;
            windows.push((1.0 - err / norm).clamp(0.0, 1.0));
            w0 += 30;
        }
        if !windows.is_empty() {
            hours.push(windows.iter().sum::<f64>() / windows.len() as f64);
        }
    }
    hours.iter().sum::<f64>() / hours.len() as f64
}

#[test]
fn the_run_scores_pjm_about_the_generators_base() {
    // Recomputed from the trace by hand: the run's precision is the one about the 50 MW base,
    // not the one about the hourly mean (which the same samples give otherwise).
    let sc = Scenario::load(&scenario("paper_charging")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let r = run_in_memory(&sc, &inputs, "rule");
    let rows: Vec<(f64, f64, f64)> = r
        .trace
        .as_ref()
        .unwrap()
        .rows
        .iter()
        .map(|x| (x.t_s, x.demand_kw, x.plant.plant_kw))
        .collect();
    let about_base = precision_by_hand(&rows, inputs.dt_s, Some(50_000.0));
    let about_mean = precision_by_hand(&rows, inputs.dt_s, None);
    let got = r.metrics.pjm_precision.unwrap();
    assert!(
        (got - about_base).abs() < 1e-9,
        "{got} vs {about_base} by hand"
    );
    assert!(
        (about_base - about_mean).abs() > 1e-3,
        "{about_base} {about_mean}"
    );
}

#[test]
fn the_pjm_base_is_the_generators_when_it_has_one() {
    // REG-A around 50 MW: scored about the generator's base.
    let path = scenario("paper_charging");
    let sc = Scenario::load(&path).unwrap();
    assert_eq!(pjm_base(&sc, "rule"), Some(BaseKind::Generator));
    // The same plant under a constant demand: no base but the hourly mean.
    let text = std::fs::read_to_string(&path).unwrap();
    let rega = "[demand.rega]\nbase_kw = 50000.0\nband_kw = 5000.0\n";
    assert!(text.contains(rega));
    let text = text.replace(rega, "[demand.constant]\npower_kw = 50000.0\n");
    let sc = Scenario::from_text(&text, &path).unwrap();
    assert_eq!(pjm_base(&sc, "rule"), Some(BaseKind::HourlyMean));
}
