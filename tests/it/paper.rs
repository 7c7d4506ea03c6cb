//! The paper scenarios are set up as the paper states them, and the PJM score of a regulation
//! demand is taken about the generator's own base.

use super::common::{run_in_memory, scenario};
use hwb::metrics::pjm::{BaseKind, PjmBins};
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

#[test]
fn the_run_scores_pjm_about_the_generators_base() {
    // Recomputed from the trace: the run's score is the one about the 50 MW base, not the one
    // about the hourly mean (which the same samples give otherwise).
    let sc = Scenario::load(&scenario("paper_charging")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let r = run_in_memory(&sc, &inputs, "rule");
    let rows = &r.trace.as_ref().unwrap().rows;
    let (mut about_base, mut about_mean) = (PjmBins::default(), PjmBins::default());
    for x in rows {
        about_base.push(x.t_s, x.demand_kw, x.plant.plant_kw, Some(50_000.0));
        about_mean.push(x.t_s, x.demand_kw, x.plant.plant_kw, None);
    }
    let end = r.metrics.duration_s;
    let (b, m) = (
        about_base.score(end).unwrap(),
        about_mean.score(end).unwrap(),
    );
    assert_eq!(r.metrics.pjm_score, Some(b.score));
    assert_eq!(r.metrics.pjm_precision, Some(b.precision));
    assert_ne!(b.precision, m.precision);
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
