//! Traces as Parquet (`--trace-format parquet`): the CSV's columns, in its order and with its
//! values, in a columnar file that pandas, polars and Arrow read directly. Numbers are DOUBLE
//! (nullable where the CSV cell can be empty), counts and flags INT64, labels UTF-8 strings
//! (null where the CSV cell is empty), so `pandas.read_parquet` and `pandas.read_csv` give the
//! same frame. Uncompressed, plain-encoded numbers (the fastest to write; dictionary encoding
//! only for the labels, which repeat), row groups of [`ROW_GROUP_ROWS`] so memory stays flat;
//! written under a temporary name and renamed into place when the run finishes.

use super::trace::{Cell, TRACE_COLUMNS, row_cells};
use super::{Observer, RunInfo};
use crate::error::{Error, ErrorKind, Result};
use crate::files::AtomicFile;
use crate::plant::Plant;
use parquet::basic::{Compression, Encoding};
use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::{EnabledStatistics, WriterProperties};
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::ColumnPath;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Rows per row group: 16 384 rows of ~70 columns is ~9 MB buffered.
pub const ROW_GROUP_ROWS: usize = 16_384;

/// How a trace column is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A number always present.
    Num,
    /// A number that may be absent (an empty CSV cell).
    OptNum,
    /// A count or flag.
    Int,
    /// A label or free text (null when empty).
    Text,
}

/// The kind of each of [`TRACE_COLUMNS`], in order (checked against [`row_cells`] by a test).
pub const KINDS: [Kind; TRACE_COLUMNS.len()] = {
    use Kind::{Int, Num, OptNum, Text};
    [
        Num, OptNum, Num, OptNum, // t_s, demand_kw, plant_kw, error_kw
        Num, Num, Num, Num, Num, Num, // weather
        Num, Num, // poa_w_m2, aoi_deg
        Num, Num, Num, Num, Num, Num, // wind and solar: available, set point, output
        Num, Num, Num, Num, Num, Num,    // battery (3), soc, curtailment, poi_excess
        OptNum, // poi_limit_kw
        Num, Num, Num, Num, Num, // the five set-point paths
        Int, Text, Text, Text, // decided, status, mode, mode_reason
        Int, Int, Text, // iterations, active_constraints, backend
        OptNum, OptNum, // solve_time_us, compute_us
        Int, Int, Int, // within_bounds, fallbacks_total, bad_measurements
        OptNum, OptNum, OptNum, OptNum, // plan
    ]
};

/// Whether `cell` is a value a column of `kind` holds.
pub fn fits(kind: Kind, cell: &Cell) -> bool {
    matches!(
        (kind, cell),
        (Kind::Num, Cell::Num(_))
            | (Kind::OptNum, Cell::Num(_) | Cell::Finite(_) | Cell::Blank)
            | (Kind::Int, Cell::Int(_))
            | (Kind::Text, Cell::Text(_))
    )
}

/// The bits marking an absent number in the row buffer (a NaN no computation produces: the
/// payload is not the canonical quiet NaN), so a genuine NaN stays a value.
const ABSENT: u64 = 0x7ff8_0000_dead_beef;

/// Where a schema column's values are buffered.
#[derive(Debug, Clone, Copy)]
enum Slot {
    /// Position `j` in a row of the numeric buffer; `optional` when cells can be absent.
    Num { j: usize, optional: bool },
    /// Position `j` in a row of the integer buffer.
    Int { j: usize },
    /// Text column `j`.
    Text { j: usize },
}

fn parquet_err(path: &Path, e: parquet::errors::ParquetError) -> Error {
    Error::new(ErrorKind::Io, format!("writing Parquet: {e}")).in_file(path)
}

/// The schema's text: one field per column, named as the CSV header names it.
fn schema_text(n_turbines: usize) -> String {
    let mut s = String::from("message trace {\n");
    for (name, kind) in TRACE_COLUMNS.iter().zip(KINDS) {
        s.push_str(match kind {
            Kind::Num => "  required double ",
            Kind::OptNum => "  optional double ",
            Kind::Int => "  required int64 ",
            Kind::Text => "  optional binary ",
        });
        s.push_str(name);
        s.push_str(if kind == Kind::Text {
            " (STRING);\n"
        } else {
            ";\n"
        });
    }
    for i in 0..n_turbines {
        s.push_str(&format!(
            "  required double t{i:03}_available_kw;\n  required double t{i:03}_kw;\n"
        ));
    }
    s.push('}');
    s
}

/// Streams the trace to a Parquet file as the run goes; the file appears under its name only
/// when the run finishes.
pub struct ParquetTraceWriter {
    path: PathBuf,
    per_turbine: bool,
    n_turbines: usize,
    writer: Option<SerializedFileWriter<AtomicFile>>,
    /// The schema's columns in order, and where each is buffered.
    slots: Vec<Slot>,
    /// Number columns (the fixed numeric ones, then the turbines'), absent cells as [`ABSENT`].
    nums: Vec<Vec<f64>>,
    /// Count and flag columns.
    ints: Vec<Vec<i64>>,
    /// Labels per text column, with a definition level per row (1 present, 0 null).
    texts: Vec<(Vec<ByteArray>, Vec<i16>)>,
    rows: usize,
}

impl ParquetTraceWriter {
    /// A writer to `path`; `per_turbine` adds the turbine columns.
    pub fn new(path: &Path, per_turbine: bool) -> Self {
        ParquetTraceWriter {
            path: path.to_path_buf(),
            per_turbine,
            n_turbines: 0,
            writer: None,
            slots: Vec::new(),
            nums: Vec::new(),
            ints: Vec::new(),
            texts: Vec::new(),
            rows: 0,
        }
    }

    /// Writes the buffered rows as one row group.
    fn flush(&mut self) -> Result<()> {
        if self.rows == 0 {
            return Ok(());
        }
        let path = self.path.clone();
        let err = |e| parquet_err(&path, e);
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| Error::internal("Parquet trace writer not started"))?;
        let mut rg = w.next_row_group().map_err(err)?;
        let n = self.rows;
        let (num_cols, int_cols) = (&self.nums, &self.ints);
        let (mut vals, mut defs) = (Vec::with_capacity(n), Vec::with_capacity(n));
        for slot in &self.slots {
            let Some(mut col) = rg.next_column().map_err(err)? else {
                return Err(Error::internal("Parquet schema and columns disagree"));
            };
            match *slot {
                Slot::Num { j, optional } => {
                    let column = &num_cols[j][..];
                    if optional {
                        vals.clear();
                        defs.clear();
                        for &x in column {
                            if x.to_bits() == ABSENT {
                                defs.push(0);
                            } else {
                                defs.push(1);
                                vals.push(x);
                            }
                        }
                        col.typed::<DoubleType>()
                            .write_batch(&vals, Some(&defs), None)
                            .map_err(err)?;
                    } else {
                        col.typed::<DoubleType>()
                            .write_batch(column, None, None)
                            .map_err(err)?;
                    }
                }
                Slot::Int { j } => {
                    col.typed::<Int64Type>()
                        .write_batch(&int_cols[j], None, None)
                        .map_err(err)?;
                }
                Slot::Text { j } => {
                    let (v, d) = &self.texts[j];
                    col.typed::<ByteArrayType>()
                        .write_batch(v, Some(d), None)
                        .map_err(err)?;
                }
            }
            col.close().map_err(err)?;
        }
        rg.close().map_err(err)?;
        self.nums.iter_mut().for_each(Vec::clear);
        self.ints.iter_mut().for_each(Vec::clear);
        for (v, d) in &mut self.texts {
            v.clear();
            d.clear();
        }
        self.rows = 0;
        Ok(())
    }
}

impl ParquetTraceWriter {
    /// Appends one row with its turbines' available and output power (NaN where absent).
    fn push_row(&mut self, row: &super::Row, available_kw: &[f64], power_kw: &[f64]) -> Result<()> {
        let cells = row_cells(row);
        let (mut num, mut int, mut text) = (0, 0, 0);
        for (c, kind) in cells.iter().zip(KINDS) {
            match (kind, *c) {
                (Kind::Num | Kind::OptNum, cell) => {
                    let v = match cell {
                        Cell::Num(v) => v,
                        Cell::Finite(v) if v.is_finite() => v,
                        _ => f64::from_bits(ABSENT),
                    };
                    self.nums[num].push(v);
                    num += 1;
                }
                (Kind::Int, cell) => {
                    // Counts stay far below 2^63.
                    let i = match cell {
                        Cell::Int(i) => i64::try_from(i).unwrap_or(i64::MAX),
                        _ => 0,
                    };
                    self.ints[int].push(i);
                    int += 1;
                }
                (Kind::Text, cell) => {
                    let (v, d) = &mut self.texts[text];
                    text += 1;
                    match cell {
                        Cell::Text(t) if !t.is_empty() => {
                            // Labels repeat: the last one's bytes are shared (a reference
                            // count), not copied.
                            match v.last() {
                                Some(last) if last.data() == t.as_bytes() => v.push(last.clone()),
                                _ => v.push(ByteArray::from(t)),
                            }
                            d.push(1);
                        }
                        _ => d.push(0),
                    }
                }
            }
        }
        for t in 0..self.n_turbines {
            self.nums[num + 2 * t].push(available_kw.get(t).copied().unwrap_or(f64::NAN));
            self.nums[num + 2 * t + 1].push(power_kw.get(t).copied().unwrap_or(f64::NAN));
        }
        self.rows += 1;
        if self.rows == ROW_GROUP_ROWS {
            self.flush()?;
        }
        Ok(())
    }
}

impl super::TraceBuffer {
    /// Writes the buffer as Parquet, atomically (the file a streamed run writes).
    pub fn write_parquet(&self, path: &Path) -> Result<()> {
        let info = self
            .info
            .as_ref()
            .ok_or_else(|| Error::internal("the trace buffer has no run information"))?;
        let mut w = ParquetTraceWriter::new(path, self.n_turbines > 0);
        let mut info = info.clone();
        info.n_turbines = self.n_turbines;
        w.on_start(&info)?;
        let n = self.n_turbines;
        for (k, r) in self.rows.iter().enumerate() {
            w.push_row(
                r,
                self.turbine_available_kw
                    .get(k * n..(k + 1) * n)
                    .unwrap_or(&[]),
                self.turbine_kw.get(k * n..(k + 1) * n).unwrap_or(&[]),
            )?;
        }
        w.on_finish()
    }
}

impl Observer for ParquetTraceWriter {
    fn on_start(&mut self, info: &RunInfo) -> Result<()> {
        self.n_turbines = if self.per_turbine { info.n_turbines } else { 0 };
        let schema = parquet::schema::parser::parse_message_type(&schema_text(self.n_turbines))
            .map_err(|e| parquet_err(&self.path, e))?;
        let mut props = WriterProperties::builder()
            .set_compression(Compression::UNCOMPRESSED)
            .set_dictionary_enabled(false)
            .set_encoding(Encoding::PLAIN)
            // Page statistics and level histograms cost a third of the writing time and the
            // traces are read whole, not filtered by value ranges.
            .set_statistics_enabled(EnabledStatistics::None)
            .set_created_by(format!("hwb {}", env!("CARGO_PKG_VERSION")));
        for (name, kind) in TRACE_COLUMNS.iter().zip(KINDS) {
            if kind == Kind::Text {
                props = props.set_column_dictionary_enabled(ColumnPath::from(*name), true);
            }
        }
        let file = AtomicFile::create(&self.path)?;
        self.writer = Some(
            SerializedFileWriter::new(file, Arc::new(schema), Arc::new(props.build()))
                .map_err(|e| parquet_err(&self.path, e))?,
        );
        self.slots.clear();
        let (mut num, mut int, mut text) = (0, 0, 0);
        for kind in KINDS {
            self.slots.push(match kind {
                Kind::Num | Kind::OptNum => {
                    num += 1;
                    Slot::Num {
                        j: num - 1,
                        optional: kind == Kind::OptNum,
                    }
                }
                Kind::Int => {
                    int += 1;
                    Slot::Int { j: int - 1 }
                }
                Kind::Text => {
                    text += 1;
                    Slot::Text { j: text - 1 }
                }
            });
        }
        for _ in 0..2 * self.n_turbines {
            num += 1;
            self.slots.push(Slot::Num {
                j: num - 1,
                optional: false,
            });
        }
        self.nums = (0..num)
            .map(|_| Vec::with_capacity(ROW_GROUP_ROWS))
            .collect();
        self.ints = (0..int)
            .map(|_| Vec::with_capacity(ROW_GROUP_ROWS))
            .collect();
        self.texts = (0..text)
            .map(|_| (Vec::new(), Vec::with_capacity(ROW_GROUP_ROWS)))
            .collect();
        self.rows = 0;
        Ok(())
    }

    fn on_step(&mut self, row: &super::Row, plant: &Plant) -> Result<()> {
        match plant.wind.as_ref() {
            Some(w) => self.push_row(row, w.turbine_available_kw(), w.turbine_power_kw()),
            None => self.push_row(row, &[], &[]),
        }
    }

    /// Writes the last row group and the footer and commits the file
    /// ([`super::FileObserver::finish_synced`], then the rename).
    fn on_finish(&mut self) -> Result<()> {
        use super::FileObserver;
        self.finish_in_place()
    }
}

impl super::FileObserver for ParquetTraceWriter {
    /// Writes the last row group and the footer, and syncs the file.
    fn finish_synced(&mut self) -> Result<Option<crate::files::SyncedFile>> {
        if self.writer.is_none() {
            return Ok(None);
        }
        self.flush()?;
        match self.writer.take() {
            Some(w) => w
                .into_inner()
                .map_err(|e| parquet_err(&self.path, e))?
                .sync()
                .map(Some),
            None => Ok(None),
        }
    }
}

/// Rows a Parquet file declares, and its size in bytes (for the re-plot budget).
pub fn parquet_counts(path: &Path) -> Result<(usize, usize)> {
    use parquet::file::reader::FileReader;
    let reader = open(path)?;
    let rows = usize::try_from(reader.metadata().file_metadata().num_rows().max(0))
        .map_err(|_| Error::new(ErrorKind::Io, "row count out of range").in_file(path))?;
    let bytes = std::fs::metadata(path)
        .map_err(|e| Error::io(path, &e))?
        .len();
    Ok((usize::try_from(bytes).unwrap_or(usize::MAX), rows))
}

fn open(path: &Path) -> Result<parquet::file::reader::SerializedFileReader<std::fs::File>> {
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, &e))?;
    parquet::file::reader::SerializedFileReader::new(f).map_err(|e| {
        Error::new(ErrorKind::Io, format!("not a readable Parquet file: {e}")).in_file(path)
    })
}

/// The numeric columns `names` of a Parquet trace, NaN where a value is null; an absent column
/// is `None`.
pub fn read_numbers(path: &Path, names: &[&str]) -> Result<Vec<Option<Vec<f64>>>> {
    use parquet::column::reader::{ColumnReader, get_typed_column_reader};
    use parquet::file::reader::FileReader;
    let reader = open(path)?;
    let bad = |m: String| Error::new(ErrorKind::Io, m).in_file(path);
    let schema = reader.metadata().file_metadata().schema_descr_ptr();
    let index: Vec<Option<usize>> = names
        .iter()
        .map(|n| (0..schema.num_columns()).find(|&i| schema.column(i).name() == *n))
        .collect();
    let mut out: Vec<Option<Vec<f64>>> = index.iter().map(|i| i.map(|_| Vec::new())).collect();
    // The file's row count is what the re-plot budget checked; a row group declaring more than
    // the rows left of it is refused before anything is sized by it.
    let file_rows = usize::try_from(reader.metadata().file_metadata().num_rows())
        .map_err(|_| bad("the file declares a negative row count".into()))?;
    let mut rows_read = 0usize;
    for g in 0..reader.num_row_groups() {
        let rg = reader
            .get_row_group(g)
            .map_err(|e| bad(format!("row group {g}: {e}")))?;
        let n = usize::try_from(rg.metadata().num_rows())
            .ok()
            .filter(|&n| n <= file_rows - rows_read)
            .ok_or_else(|| {
                bad(format!(
                    "row group {g} declares {} rows, more than the {} the file has left",
                    rg.metadata().num_rows(),
                    file_rows - rows_read
                ))
            })?;
        rows_read += n;
        for (slot, i) in out.iter_mut().zip(&index) {
            let (Some(v), Some(i)) = (slot.as_mut(), *i) else {
                continue;
            };
            let name = schema.column(i).name().to_string();
            let col = rg
                .get_column_reader(i)
                .map_err(|e| bad(format!("column {name}: {e}")))?;
            let optional = schema.column(i).max_def_level() > 0;
            let (mut vals, mut defs) = (Vec::with_capacity(n), Vec::with_capacity(n));
            match col {
                ColumnReader::DoubleColumnReader(_) => {
                    let mut r = get_typed_column_reader::<DoubleType>(col);
                    r.read_records(n, Some(&mut defs), None, &mut vals)
                        .map_err(|e| bad(format!("column {name}: {e}")))?;
                }
                ColumnReader::Int64ColumnReader(_) => {
                    let mut r = get_typed_column_reader::<Int64Type>(col);
                    let mut ints = Vec::with_capacity(n);
                    r.read_records(n, Some(&mut defs), None, &mut ints)
                        .map_err(|e| bad(format!("column {name}: {e}")))?;
                    // Trace counts are far below 2^53, where f64 holds every integer exactly.
                    const EXACT: i64 = 1 << 53;
                    if let Some(x) = ints.iter().find(|x| x.unsigned_abs() > EXACT as u64) {
                        return Err(bad(format!("column {name}: {x} is beyond 2^53")));
                    }
                    vals = ints.into_iter().map(|x| x as f64).collect();
                }
                _ => return Err(bad(format!("column {name} is not numeric"))),
            }
            if optional {
                let mut it = vals.into_iter();
                for d in defs.iter().take(n) {
                    v.push(if *d > 0 {
                        it.next().unwrap_or(f64::NAN)
                    } else {
                        f64::NAN
                    });
                }
            } else {
                v.extend(vals.into_iter().take(n));
            }
        }
    }
    Ok(out)
}
