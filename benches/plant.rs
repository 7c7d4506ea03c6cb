//! Criterion benchmarks of the plant models: one wake evaluation of the paper's 10-turbine farm,
//! one step of each component (wind farm with its turbine filter, battery), one whole plant
//! step, and the PV chain precomputed for a day at 1 s (the solar farm's per-step work is then a
//! lookup and a saturation).

use criterion::{Criterion, criterion_group, criterion_main};
use hwb::plant::exogenous;
use hwb::plant::turbine::PowerTable;
use hwb::plant::wake::{WakeFarm, WakeParams, WakeResult};
use hwb::{ComponentSetPoints, Plant, PlantSeries, Scenario, build_inputs};
use std::hint::black_box;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn wake(c: &mut Criterion) {
    let table = PowerTable::read(&root().join("scenarios/data/turbines/nrel_5MW.csv")).unwrap();
    let s = 629.4;
    let mut farm = WakeFarm::new(
        vec![0.0, 0.0, 0.0, 0.0, s, s, s, 2.0 * s, 2.0 * s, 2.0 * s],
        vec![0.0, s, 2.0 * s, 3.0 * s, 0.0, s, 2.0 * s, 0.0, s, 2.0 * s],
        125.88,
        90.0,
        table,
        WakeParams::default(),
    );
    let mut out = WakeResult::default();
    c.bench_function("wake_eval_10_turbines_270deg", |b| {
        b.iter(|| {
            farm.evaluate(black_box(8.0), black_box(270.0), &mut out);
            black_box(out.power_kw[9])
        })
    });
    c.bench_function("wake_eval_10_turbines_164deg", |b| {
        b.iter(|| {
            farm.evaluate(black_box(8.0), black_box(164.88), &mut out);
            black_box(out.power_kw[9])
        })
    });
    // The first version's evaluation (same bits), for the before/after of one sitting.
    for (name, wd) in [
        ("wake_eval_10_turbines_270deg_reference", 270.0),
        ("wake_eval_10_turbines_164deg_reference", 164.88),
    ] {
        c.bench_function(name, |b| {
            b.iter(|| {
                farm.evaluate_reference(black_box(8.0), black_box(wd), &mut out);
                black_box(out.power_kw[9])
            })
        });
    }
}

fn plant_step(c: &mut Criterion) {
    let sc = Scenario::load(&root().join("scenarios/paper_charging.toml")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let series = PlantSeries::of(&sc, &inputs).unwrap();
    let mut p = Plant::new(&sc, &inputs, &series).unwrap();
    let sp = ComponentSetPoints {
        wind_kw: 12_000.0,
        solar_kw: 40_000.0,
        battery_kw: -2_000.0,
    };
    let mut k = 0;
    c.bench_function("plant_step_paper", |b| {
        b.iter(|| {
            k = (k + 1) % inputs.n;
            black_box(p.step(k, &inputs, &series, black_box(&sp)))
        })
    });
}

fn components(c: &mut Criterion) {
    let sc = Scenario::load(&root().join("scenarios/paper_charging.toml")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let series = PlantSeries::of(&sc, &inputs).unwrap();
    let p = Plant::new(&sc, &inputs, &series).unwrap();
    let mut farm = p.wind.clone().unwrap();
    let factors = vec![0.9; farm.n_turbines()];
    let mut k = 0usize;
    c.bench_function("wind_farm_step_10_turbines", |b| {
        b.iter(|| {
            k = (k + 1) % 600;
            // A set point moving up and down exercises both branches of the turbine filter.
            let sp = if k < 300 { 10_000.0 } else { 30_000.0 };
            black_box(farm.step(black_box(8.0), &factors, 1.0, sp))
        })
    });
    let mut battery = p.battery.clone().unwrap();
    let mut j = 0usize;
    c.bench_function("battery_step", |b| {
        b.iter(|| {
            j = (j + 1) % 1000;
            let request = if j < 500 { -15_000.0 } else { 15_000.0 };
            black_box(battery.step(black_box(request), 40_000.0, 0.03))
        })
    });
}

fn solar_day(c: &mut Criterion) {
    let sc = Scenario::load(&root().join("scenarios/day_realistic.toml")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let spec = sc.spec.solar.as_ref().unwrap();
    let mut g = c.benchmark_group("solar_precompute");
    g.sample_size(10);
    g.bench_function("pvwatts_day_at_1s_86400_steps", |b| {
        b.iter(|| black_box(exogenous::pv_series(spec, &inputs).available_kw.len()))
    });
    g.finish();
}

criterion_group!(benches, wake, components, plant_step, solar_day);
criterion_main!(benches);
