//! Parquet traces (`--trace-format parquet`): the CSV's columns and values, read back by the
//! workbench (`hwb plot`), refused cleanly when damaged.

use super::common::{root, tmp_dir};
use hwb::sim::Column;
use hwb::sim::parquet::read_numbers;
use hwb::sim::schema::{Kind, TRACE, fits};
use hwb::sim::{TRACE_COLUMNS, row_cells};
use hwb::workbench::{TraceSink, run_entry};
use hwb::{Scenario, build_inputs};

/// `a` and `b` hold the same numbers, bit for bit (NaN matching NaN).
fn same_bits(a: &[f64], b: &[f64]) -> bool {
    a.len() == b.len()
        && a.iter()
            .zip(b)
            .all(|(x, y)| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()))
}

/// The names of the numeric columns among `cols`.
fn numeric_names(cols: &[(String, Column)]) -> Vec<&str> {
    cols.iter()
        .filter(|(_, c)| matches!(c, Column::Numbers(_)))
        .map(|(n, _)| n.as_str())
        .collect()
}

/// The runs of three supervisors of `paper_discharging` (FO deciding every step with its
/// diagnostics, rolling dispatch with plans and blanks between decisions, the rule; per-turbine
/// columns on), each streaming its trace to `dir/<name>.<ext>` and keeping it in memory.
/// Three runs' traces in `ext`, with the directory holding them (removed when dropped).
type Traced = Vec<(String, std::path::PathBuf, hwb::sim::TraceBuffer)>;

fn traced_runs(tag: &str, ext: &str) -> (super::common::TmpDir, Traced) {
    let sc = Scenario::load(&root().join("scenarios/paper_discharging.toml")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let dir = tmp_dir(tag);
    let runs = ["fo_tuned", "dispatch_rolling", "rule"]
        .iter()
        .map(|name| {
            let path = dir.join(format!("{name}.{ext}"));
            let e = sc.supervisor(name).unwrap();
            let r = run_entry(&sc, &inputs, e, &TraceSink::Both(path.clone())).unwrap();
            (name.to_string(), path, r.trace.unwrap())
        })
        .collect();
    (dir, runs)
}

#[test]
fn a_streamed_parquet_trace_holds_the_runs_values_and_types() {
    let (_dir, runs) = traced_runs("parquet_roundtrip", "parquet");
    let dir = runs[0].1.parent().unwrap().to_path_buf();
    for (name, path, t) in &runs {
        // Every cell fits its column's declared kind.
        for row in &t.rows {
            for (i, c) in row_cells(row).iter().enumerate() {
                assert!(
                    fits(TRACE[i].kind, c),
                    "{name}: {} holds {c:?}",
                    TRACE_COLUMNS[i]
                );
            }
        }
        let cols = t.columns();
        let numeric = numeric_names(&cols);
        assert!(numeric.len() > 40, "{}", numeric.len());
        let read = read_numbers(path, &numeric).unwrap();
        for ((n, c), back) in cols
            .iter()
            .filter(|(_, c)| matches!(c, Column::Numbers(_)))
            .zip(&read)
        {
            let Column::Numbers(v) = c else {
                unreachable!()
            };
            let back = back
                .as_ref()
                .unwrap_or_else(|| panic!("{name}: no column {n}"));
            assert!(same_bits(v, back), "{name}: column {n} differs");
        }
        // The buffer written afterwards is the same file's content.
        let again = dir.join(format!("{name}_buffer.parquet"));
        t.write_parquet(&again).unwrap();
        let read2 = read_numbers(&again, &numeric).unwrap();
        for (a, b) in read.iter().zip(&read2) {
            assert!(same_bits(a.as_ref().unwrap(), b.as_ref().unwrap()));
        }
    }
    // No temporary is left beside the traces.
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| !n.ends_with(".parquet"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
    assert!(TRACE.iter().filter(|c| c.kind == Kind::Text).count() == 4);
}

#[test]
fn plot_reads_parquet_traces_as_it_reads_csv_ones() {
    let sc = Scenario::load(&root().join("scenarios/paper_charging_1h.toml")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let e = sc.supervisor("fo").unwrap();
    let dir = tmp_dir("parquet_plot");
    let r = run_entry(&sc, &inputs, e, &TraceSink::Memory).unwrap();
    let t = r.trace.unwrap();
    t.write_csv(&dir.join("fo.csv")).unwrap();
    t.write_parquet(&dir.join("fo.parquet")).unwrap();
    let a = hwb::report::Series::read_trace(&dir.join("fo.csv"), "fo").unwrap();
    let b = hwb::report::Series::read_trace(&dir.join("fo.parquet"), "fo").unwrap();
    assert_eq!(format!("{a:?}"), format!("{b:?}"));
}

#[test]
fn damaged_parquet_traces_are_refused_with_the_file_named() {
    let sc = Scenario::load(&root().join("scenarios/tiny.toml")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let e = &sc.spec.supervisor[0];
    let dir = tmp_dir("parquet_damaged");
    let good = dir.join("good.parquet");
    let r = run_entry(&sc, &inputs, e, &TraceSink::Memory).unwrap();
    r.trace.unwrap().write_parquet(&good).unwrap();
    let bytes = std::fs::read(&good).unwrap();
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty", Vec::new()),
        ("truncated", bytes[..bytes.len() / 2].to_vec()),
        ("no_footer", bytes[..bytes.len() - 8].to_vec()),
        ("garbage", b"PAR1 not really a parquet file PAR1".to_vec()),
        ("flipped", {
            let mut b = bytes.clone();
            let mid = b.len() / 3;
            for x in &mut b[mid..mid + 64] {
                *x ^= 0x5a;
            }
            b
        }),
        ("csv", b"t_s,plant_kw\n0,1\n".to_vec()),
    ];
    for (tag, data) in cases {
        let p = dir.join(format!("{tag}.parquet"));
        std::fs::write(&p, data).unwrap();
        let out = std::panic::catch_unwind(|| hwb::report::Series::read_trace(&p, "x"));
        let res = out.unwrap_or_else(|_| panic!("{tag}: panicked"));
        if let Err(e) = res {
            assert!(
                e.to_string().contains(&format!("{tag}.parquet")),
                "{tag}: {e}"
            );
        } else {
            // A flip inside plain-encoded values may leave a readable file: that is data, not
            // damage the format can see.
            assert_eq!(tag, "flipped");
        }
    }
}

#[test]
fn the_fast_csv_writer_writes_the_bytes_display_writes() {
    // The CSV writer formats without `core::fmt`; every line must be what the cells' `Display`
    // (the first version's writer) gives, turbines included.
    let (_dir, runs) = traced_runs("csv_fast", "csv");
    for (name, path, t) in runs {
        let text = std::fs::read_to_string(&path).unwrap();
        let mut lines = text.lines();
        lines.next();
        let n = t.n_turbines;
        assert!(n > 0, "{name}: no turbine columns");
        for (k, row) in t.rows.iter().enumerate() {
            let mut want: Vec<String> = row_cells(row).iter().map(|c| c.to_string()).collect();
            for i in 0..n {
                want.push(t.turbine_available_kw[k * n + i].to_string());
                want.push(t.turbine_kw[k * n + i].to_string());
            }
            assert_eq!(lines.next().unwrap(), want.join(","), "{name}: row {k}");
        }
        assert!(lines.next().is_none());
    }
}

#[test]
fn a_row_group_declaring_more_rows_than_its_file_is_refused_not_allocated() {
    // Written by pyarrow from a real trace, then the row group's row count in the footer set to
    // 2^62 and 2^33 (the file's own count left at 240): sized by it, the reader panicked with a
    // capacity overflow or aborted on a 64 GB allocation.
    for f in ["row_group_rows_2e62.parquet", "row_group_rows_2e33.parquet"] {
        let p = root().join("tests/data/bad/parquet").join(f);
        let e = hwb::report::Series::read_trace(&p, "rule")
            .unwrap_err()
            .to_string();
        assert!(e.contains(f) && e.contains("row group 0 declares"), "{e}");
    }
}

/// The text columns of a Parquet trace, `None` where a cell is null.
fn read_texts(path: &std::path::Path) -> Vec<(String, Vec<Option<String>>)> {
    use parquet::column::reader::get_typed_column_reader;
    use parquet::data_type::ByteArrayType;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    let reader = SerializedFileReader::new(std::fs::File::open(path).unwrap()).unwrap();
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let text: Vec<usize> = (0..schema.num_columns())
        .filter(|&i| schema.column(i).physical_type() == parquet::basic::Type::BYTE_ARRAY)
        .collect();
    let mut out: Vec<(String, Vec<Option<String>>)> = text
        .iter()
        .map(|&i| (schema.column(i).name().to_string(), Vec::new()))
        .collect();
    for g in 0..reader.num_row_groups() {
        let rg = reader.get_row_group(g).unwrap();
        let n = usize::try_from(rg.metadata().num_rows()).unwrap();
        for (&i, (_, col)) in text.iter().zip(&mut out) {
            let mut r = get_typed_column_reader::<ByteArrayType>(rg.get_column_reader(i).unwrap());
            let (mut vals, mut defs) = (Vec::new(), Vec::new());
            r.read_records(n, Some(&mut defs), None, &mut vals).unwrap();
            let mut it = vals.iter();
            for d in defs {
                col.push((d > 0).then(|| it.next().unwrap().as_utf8().unwrap().to_string()));
            }
        }
    }
    out
}

#[test]
fn parquet_traces_of_any_length_hold_every_cell() {
    // The writer gathers rows in blocks of 64 and row groups of 16 384: lengths on both sides of
    // each boundary, from a run with plans, blanks between decisions and labels.
    let (_dir, runs) = traced_runs("parquet_lengths", "parquet");
    let (_, _, full) = runs.iter().find(|r| r.0 == "dispatch_rolling").unwrap();
    let dir = tmp_dir("parquet_lengths_cut");
    let nt = full.n_turbines;
    assert!(nt > 0 && full.rows.len() > 16_384 + 200);
    for n in [
        1,
        63,
        64,
        65,
        127,
        16_383,
        16_384,
        16_385,
        16_384 + 64 + 7,
        32_768 + 1,
    ] {
        let t = hwb::sim::TraceBuffer {
            rows: full.rows[..n].to_vec(),
            turbine_available_kw: full.turbine_available_kw[..n * nt].to_vec(),
            turbine_kw: full.turbine_kw[..n * nt].to_vec(),
            n_turbines: nt,
            per_turbine: full.per_turbine,
            info: full.info.clone(),
        };
        let path = dir.join(format!("cut_{n}.parquet"));
        t.write_parquet(&path).unwrap();
        let cols = t.columns();
        let numeric = numeric_names(&cols);
        let read = read_numbers(&path, &numeric).unwrap();
        let mut read = read.into_iter();
        let texts = read_texts(&path);
        let mut texts = texts.into_iter();
        for (name, col) in &cols {
            match col {
                Column::Numbers(v) => {
                    let back = read.next().unwrap().unwrap();
                    assert!(same_bits(v, &back), "{n} rows: column {name} differs");
                }
                Column::Text(v) => {
                    let (back_name, back) = texts.next().unwrap();
                    assert_eq!(&back_name, name);
                    let want: Vec<Option<String>> = v
                        .iter()
                        .map(|s| (!s.is_empty()).then(|| s.clone()))
                        .collect();
                    assert_eq!(back, want, "{n} rows: column {name} differs");
                }
            }
        }
        assert!(texts.next().is_none());
    }
}

#[test]
fn a_parquet_trace_holding_nan_or_inf_is_refused_as_a_csv_one_is() {
    // Pages carry no checksum: damage can read back as NaN or inf, which the CSV reader refuses
    // in a cell; the Parquet reader refuses it too, naming the file and the column.
    let sc = Scenario::load(&root().join("scenarios/tiny.toml")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let r = run_entry(&sc, &inputs, &sc.spec.supervisor[0], &TraceSink::Memory).unwrap();
    let good = r.trace.unwrap();
    let dir = tmp_dir("parquet_nonfinite");
    for (tag, x) in [("nan", f64::NAN), ("inf", f64::INFINITY), ("huge", 1e39)] {
        let mut t = good.clone();
        t.rows[7].plant.plant_kw = x;
        let p = dir.join(format!("{tag}.parquet"));
        t.write_parquet(&p).unwrap();
        let e = hwb::report::Series::read_trace(&p, "x")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(&format!("{tag}.parquet")) && e.contains("plant_kw"),
            "{tag}: {e}"
        );
    }
    let p = dir.join("good.parquet");
    good.write_parquet(&p).unwrap();
    assert!(hwb::report::Series::read_trace(&p, "x").is_ok());
}
