//! Criterion benchmarks of one supervisory step and of the plant step.
//!
//! The FO step is measured in the closed loop's own conditions: the paper's charging scenario
//! is simulated for 2 000 steps with the supervisor, recording the observations it saw; the
//! benchmark then replays those observations in a loop against a supervisor warmed up on them.
//! One iteration is one `Supervisor::step` (split, bounds, QP build, solve, Euler update).

use criterion::{Criterion, criterion_group, criterion_main};
use hwb::sim::observe;
use hwb::supervisor::{self, RunContext, Supervisor};
use hwb::{Observation, PerfectForecast, Plant, PlantSeries, Scenario, build_inputs};
use std::hint::black_box;
use std::path::Path;

fn scenario(name: &str) -> Scenario {
    Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("scenarios/{name}.toml")))
        .unwrap()
}

/// Closed-loop observations of supervisor `sup` of scenario `sc`, and the run context.
fn recorded(sc: &Scenario, sup: &str, n: usize) -> (Vec<Observation>, RunContext, hwb::Inputs) {
    let inputs = build_inputs(sc).unwrap();
    let series = PlantSeries::of(sc, &inputs).unwrap();
    let mut plant = Plant::new(sc, &inputs, &series).unwrap();
    let entry = sc.supervisor(sup).unwrap();
    let ctx = hwb::sim::context(sc, &inputs, entry, plant.info());
    let f = PerfectForecast::new(&inputs);
    let mut s = supervisor::build(entry, sc).unwrap();
    s.reset(&ctx, &f).unwrap();
    let mut obs = Vec::with_capacity(n);
    for k in 0..n {
        let o = observe(k, &inputs, plant.last());
        let d = s.step(&o, &f).unwrap();
        plant.step(k, &inputs, &series, &d.set_points.components());
        obs.push(o);
    }
    (obs, ctx, inputs)
}

fn bench_step(c: &mut Criterion, label: &str, scen: &str, sup: &str) {
    let sc = scenario(scen);
    let (obs, ctx, inputs) = recorded(&sc, sup, 2000);
    let f = PerfectForecast::new(&inputs);
    let mut s: Box<dyn Supervisor> = supervisor::build(sc.supervisor(sup).unwrap(), &sc).unwrap();
    s.reset(&ctx, &f).unwrap();
    for o in &obs {
        s.step(o, &f).unwrap();
    }
    let mut i = 0;
    c.bench_function(label, |b| {
        b.iter(|| {
            i = (i + 1) % obs.len();
            black_box(s.step(black_box(&obs[i]), &f).unwrap())
        })
    });
}

fn supervisors(c: &mut Criterion) {
    bench_step(c, "fo_step_dense", "paper_charging", "fo");
    bench_step(c, "fo_step_dense_discharging", "paper_discharging", "fo");
    bench_step(c, "fo_step_clarabel", "paper_discharging", "fo_clarabel");
    bench_step(c, "rule_step", "paper_charging", "rule");
}

/// A full closed-loop hour at the paper's 0.03 s (120 000 plant steps and FO decisions on the
/// dense back end, no trace): what `hwb run paper_charging_1h -s fo --no-trace` times.
fn closed_loop_hour(c: &mut Criterion) {
    let sc = scenario("paper_charging_1h");
    let inputs = build_inputs(&sc).unwrap();
    // The plant's weather-only series are derived once, as the inputs are built once: the loop
    // is what is timed.
    let series = PlantSeries::of(&sc, &inputs).unwrap();
    let entry = sc.supervisor("fo").unwrap();
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10);
    g.bench_function("paper_charging_1h_fo_dense_120000_steps", |b| {
        b.iter(|| {
            let sink = hwb::workbench::TraceSink::None;
            let r = hwb::workbench::run_entry_on(&sc, &inputs, &series, entry, &sink).unwrap();
            black_box(r.metrics.rmse_kw)
        })
    });
    g.finish();
}

criterion_group!(benches, supervisors, closed_loop_hour);
criterion_main!(benches);
