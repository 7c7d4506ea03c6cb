//! Criterion benchmarks of writing a day-long trace (`day_realistic`, the rule-based
//! supervisor, 86 400 rows with the per-turbine columns): as CSV and as Parquet, each written
//! atomically to a temporary directory as a run writes it (and the Parquet file once more to
//! `/dev/shm` where there is one, to tell the encoding from the disk).

use criterion::{Criterion, criterion_group, criterion_main};
use hwb::workbench::{TraceSink, run_entry};
use hwb::{Scenario, build_inputs};
use std::path::Path;

fn traces(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/day_realistic.toml");
    let sc = Scenario::load(&path).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let r = run_entry(
        &sc,
        &inputs,
        sc.supervisor("rule").unwrap(),
        &TraceSink::Memory,
    )
    .unwrap();
    let t = r.trace.unwrap();
    assert_eq!(t.rows.len(), 86_400);
    let dir = tempfile::tempdir().unwrap();
    let mut g = c.benchmark_group("trace_day");
    g.sample_size(10);
    g.bench_function("csv_86400_rows", |b| {
        b.iter(|| t.write_csv(&dir.path().join("rule.csv")).unwrap())
    });
    g.bench_function("parquet_86400_rows", |b| {
        b.iter(|| t.write_parquet(&dir.path().join("rule.parquet")).unwrap())
    });
    // The same write to a memory file system (fsync returns at once): the encoding and the
    // copies without the disk (whose time for a file this size is a floor of its own).
    if let Ok(shm) = tempfile::tempdir_in("/dev/shm") {
        g.bench_function("parquet_86400_rows_tmpfs", |b| {
            b.iter(|| t.write_parquet(&shm.path().join("rule.parquet")).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, traces);
criterion_main!(benches);
