//! Criterion benchmarks of the dispatch planner: the 24-h problem of `day_realistic` at 5-min
//! periods (288 periods, perfect weather through the planner's models, battery at 50 % SOC)
//! solved by HiGHS as an LP and as the `no_simultaneous` MILP. One iteration builds the good_lp
//! model and solves it, as one re-plan of the supervisor does. The mode selector's MILP (60
//! one-minute intervals with mode binaries, dwell and switching) is measured at three times of
//! `day_switching`.

use criterion::{Criterion, criterion_group, criterion_main};
use hwb::supervisor::dispatch::Dispatch;
use hwb::supervisor::dispatch::lp::{DispatchLp, LpBackend};
use hwb::supervisor::fo_switching::mode::{Milp, ModeSelector};
use hwb::supervisor::{BatteryMode, Supervisor};
use hwb::{PerfectForecast, Plant, PlantSeries, Scenario, build_inputs};
use std::hint::black_box;
use std::path::Path;

/// The day-ahead problem of `day_realistic`'s `dispatch_da` entry.
fn day_problem() -> DispatchLp {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/day_realistic.toml");
    let sc = Scenario::load(&path).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let series = PlantSeries::of(&sc, &inputs).unwrap();
    let plant = Plant::new(&sc, &inputs, &series).unwrap();
    let entry = sc.supervisor("dispatch_da").unwrap();
    let ctx = hwb::sim::context(&sc, &inputs, entry, plant.info());
    let f = PerfectForecast::new(&inputs);
    let mut d = Dispatch::new("bench", entry.params().unwrap());
    d.reset(&ctx, &f).unwrap();
    d.problem(0.0, 0.5, &f)
}

/// The mode-selection MILP of `day_switching`'s `fo_switching_milp` entry at `t_s` (an hour:
/// ten one-minute intervals with binary modes, then ten 5-min periods with relaxed ones; dwell 5),
/// battery at 50 % SOC, charging since the start. `uniform`: sixty one-minute intervals, all
/// binary (the first version's horizon, `near_s = horizon_s`).
fn mode_problem(t_s: f64, uniform: bool) -> DispatchLp {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/day_switching.toml");
    let sc = Scenario::load(&path).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let series = PlantSeries::of(&sc, &inputs).unwrap();
    let plant = Plant::new(&sc, &inputs, &series).unwrap();
    let entry = sc.supervisor("fo_switching_milp").unwrap();
    let ctx = hwb::sim::context(&sc, &inputs, entry, plant.info());
    let mut p: hwb::supervisor::fo_switching::FoSwitchingParams = entry.params().unwrap();
    if uniform {
        p.milp.near_s = Some(p.milp.horizon_s);
    }
    let mut m = Milp::new(p.milp, p.hysteresis);
    m.reset(&ctx).unwrap();
    let f = PerfectForecast::new(&inputs);
    m.problem(t_s, 0.5, &f, BatteryMode::Charging, 0.0).unwrap()
}

fn dispatch(c: &mut Criterion) {
    let lp = day_problem();
    assert_eq!(lp.periods.len(), 288);
    let mut milp = lp.clone();
    milp.no_simultaneous = true;
    c.bench_function("dispatch LP 288 periods (HiGHS)", |b| {
        b.iter(|| black_box(lp.solve(LpBackend::Highs, 10.0).unwrap().objective))
    });
    c.bench_function("dispatch MILP 288 periods (HiGHS)", |b| {
        b.iter(|| black_box(milp.solve(LpBackend::Highs, 10.0).unwrap().objective))
    });
    // Mode-selector re-plans at three times of day: night deficit, sunny surplus, evening peak.
    for (label, t_s) in [("02h", 7200.0), ("09h", 32400.0), ("18h", 64800.0)] {
        let lp = mode_problem(t_s, false);
        assert_eq!(lp.periods.len(), 20);
        c.bench_function(&format!("mode MILP re-plan at {label} (HiGHS)"), |b| {
            b.iter(|| black_box(lp.solve(LpBackend::Highs, 10.0).unwrap().objective))
        });
        let lp = mode_problem(t_s, true);
        assert_eq!(lp.periods.len(), 60);
        c.bench_function(
            &format!("mode MILP re-plan 60 uniform intervals at {label} (HiGHS)"),
            |b| b.iter(|| black_box(lp.solve(LpBackend::Highs, 10.0).unwrap().objective)),
        );
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(30);
    targets = dispatch
}
criterion_main!(benches);
