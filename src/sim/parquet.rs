//! Traces as Parquet (`--trace-format parquet`): the CSV's columns, in its order and with its
//! values, in a columnar file that pandas, polars and Arrow read directly. Numbers are DOUBLE
//! (nullable where the CSV cell can be empty), counts and flags INT64, labels UTF-8 strings
//! (null where the CSV cell is empty), so `pandas.read_parquet` and `pandas.read_csv` give the
//! same frame. Uncompressed; numbers plain-encoded (the fastest to encode: a dictionary that falls
//! back to plain where values vary made a day's file 20–29 % smaller but cost 10–15 ms more to
//! encode, and the write was no faster on this project's disk), counts and flags delta-encoded,
//! labels in a dictionary; row groups
//! of [`ROW_GROUP_ROWS`] so memory stays flat; written under a temporary name and renamed into
//! place when the run finishes.

use super::schema::Cell;
pub use super::schema::{Kind, fits};
use super::schema::{TRACE, for_each_cell};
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
    for &super::schema::ColumnDef { name, kind, .. } in TRACE {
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
    /// Number columns (the fixed numeric ones, then the turbines'), column-major: column `j`'s
    /// rows from `j * ROW_GROUP_ROWS`; absent cells as [`ABSENT`].
    nums: Vec<f64>,
    /// Count and flag columns, laid out as `nums`.
    ints: Vec<i64>,
    /// The last rows' numbers and counts, row-major (`STAGE_ROWS` rows of `n_nums` and
    /// `n_ints`), moved into `nums` and `ints` a block at a time.
    stage_nums: Vec<f64>,
    /// The staged rows' counts and flags (`STAGE_ROWS` rows of `n_ints`).
    stage_ints: Vec<i64>,
    n_nums: usize,
    n_ints: usize,
    /// Rows in the stage.
    staged: usize,
    /// Per text column, the labels it has met (their bytes shared by every row naming them).
    labels: Vec<Vec<(&'static str, ByteArray)>>,
    /// Per text column and row (laid out as `nums`), the index of its label in `labels`, or
    /// [`NO_LABEL`] for an empty cell (a null).
    codes: Vec<u16>,
    rows: usize,
}

/// Rows gathered row-major before they are turned into columns. Why: a row stored straight
/// into the columns touches one page per column (66), more than the processor's first-level
/// address cache holds, and the turn from rows to columns was half of a day's Parquet writing
/// (46 of 91 ms); a block of rows turned at once touches each column's page once.
const STAGE_ROWS: usize = 64;

/// The label index of an empty text cell.
const NO_LABEL: u16 = u16::MAX;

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
            stage_nums: Vec::new(),
            stage_ints: Vec::new(),
            n_nums: 0,
            n_ints: 0,
            staged: 0,
            labels: Vec::new(),
            codes: Vec::new(),
            rows: 0,
        }
    }

    /// Writes the buffered rows as one row group.
    fn flush(&mut self) -> Result<()> {
        if self.rows == 0 {
            return Ok(());
        }
        self.settle();
        let path = self.path.clone();
        let err = |e| parquet_err(&path, e);
        let w = self
            .writer
            .as_mut()
            .ok_or_else(|| Error::internal("Parquet trace writer not started"))?;
        let n = self.rows;
        let mut rg = w.next_row_group().map_err(err)?;
        let (mut vals, mut defs) = (Vec::with_capacity(n), Vec::with_capacity(n));
        let mut texts: Vec<ByteArray> = Vec::with_capacity(n);
        for slot in &self.slots {
            let Some(mut col) = rg.next_column().map_err(err)? else {
                return Err(Error::internal("Parquet schema and columns disagree"));
            };
            match *slot {
                Slot::Num { j, optional } => {
                    let values = column(&self.nums, j, n);
                    if optional {
                        vals.clear();
                        defs.clear();
                        for &x in values {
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
                            .write_batch(values, None, None)
                            .map_err(err)?;
                    }
                }
                Slot::Int { j } => {
                    col.typed::<Int64Type>()
                        .write_batch(column(&self.ints, j, n), None, None)
                        .map_err(err)?;
                }
                Slot::Text { j } => {
                    texts.clear();
                    defs.clear();
                    let labels = &self.labels[j];
                    for &c in column(&self.codes, j, n) {
                        match labels.get(usize::from(c)) {
                            Some((_, bytes)) => {
                                texts.push(bytes.clone());
                                defs.push(1);
                            }
                            None => defs.push(0),
                        }
                    }
                    col.typed::<ByteArrayType>()
                        .write_batch(&texts, Some(&defs), None)
                        .map_err(err)?;
                }
            }
            col.close().map_err(err)?;
        }
        rg.close().map_err(err)?;
        self.rows = 0;
        Ok(())
    }
}

impl ParquetTraceWriter {
    /// Appends one row with its turbines' available and output power (NaN where absent).
    fn push_row(&mut self, row: &super::Row, available_kw: &[f64], power_kw: &[f64]) -> Result<()> {
        if self.rows >= ROW_GROUP_ROWS {
            // Only after a failed write of the full group, which ends the run.
            return Err(Error::internal("Parquet row group full: its write failed"));
        }
        let k = self.rows;
        let (base_num, base_int) = (self.staged * self.n_nums, self.staged * self.n_ints);
        let nums = &mut self.stage_nums[base_num..base_num + self.n_nums];
        let ints = &mut self.stage_ints[base_int..base_int + self.n_ints];
        let (codes, labels) = (&mut self.codes, &mut self.labels);
        let (mut num, mut int, mut text) = (0, 0, 0);
        let mut failed = None;
        // Each cell goes to its variant's buffer ([`TRACE`]'s kinds agree, checked by a test).
        for_each_cell(row, |c| {
            let v = match c {
                Cell::Num(v) => v,
                Cell::Finite(v) if v.is_finite() => v,
                Cell::Finite(_) | Cell::Blank => f64::from_bits(ABSENT),
                Cell::Int(i) => {
                    if let Some(to) = ints.get_mut(int) {
                        // Counts stay far below 2^63.
                        *to = i64::try_from(i).unwrap_or(i64::MAX);
                    }
                    int += 1;
                    return;
                }
                Cell::Text(t) => {
                    if let Err(e) = put_label(codes, labels, text, k, t) {
                        failed = Some(e);
                    }
                    text += 1;
                    return;
                }
            };
            if let Some(to) = nums.get_mut(num) {
                *to = v;
            }
            num += 1;
        });
        if let Some(e) = failed {
            return Err(e);
        }
        // The cells' variants and the schema's kinds agree (a test checks it); a row that does
        // not fill them exactly would shift every later column.
        let fixed = self.n_nums.checked_sub(2 * self.n_turbines);
        if fixed != Some(num) || int != self.n_ints || text != self.labels.len() {
            return Err(Error::internal(
                "a trace row does not fit the Parquet schema",
            ));
        }
        let num = fixed.unwrap_or(0);
        let turbines = &mut self.stage_nums[base_num + num..base_num + self.n_nums];
        for (t, pair) in turbines.chunks_exact_mut(2).enumerate() {
            pair[0] = available_kw.get(t).copied().unwrap_or(f64::NAN);
            pair[1] = power_kw.get(t).copied().unwrap_or(f64::NAN);
        }
        self.rows += 1;
        self.staged += 1;
        if self.staged == STAGE_ROWS {
            self.settle();
        }
        if self.rows == ROW_GROUP_ROWS {
            self.flush()?;
        }
        Ok(())
    }
}

impl ParquetTraceWriter {
    /// Moves the staged rows into the column-major buffers.
    fn settle(&mut self) {
        let (n, first) = (self.staged, self.rows - self.staged);
        transpose(&mut self.nums, &self.stage_nums, self.n_nums, first, n);
        transpose(&mut self.ints, &self.stage_ints, self.n_ints, first, n);
        self.staged = 0;
    }
}

/// Copies the first `n` rows of `stage` (row-major, `width` values a row) into `columns`
/// (column-major, [`ROW_GROUP_ROWS`] a column) from row `first`.
fn transpose<T: Copy>(columns: &mut [T], stage: &[T], width: usize, first: usize, n: usize) {
    for (j, column) in columns.chunks_exact_mut(ROW_GROUP_ROWS).enumerate() {
        let rows = stage.chunks_exact(width.max(1)).take(n);
        for (to, row) in column[first..first + n].iter_mut().zip(rows) {
            *to = row[j];
        }
    }
}

/// The first `n` rows of column `j` of a column-major buffer.
fn column<T>(buf: &[T], j: usize, n: usize) -> &[T] {
    &buf[j * ROW_GROUP_ROWS..j * ROW_GROUP_ROWS + n]
}

/// Stores row `k`'s label `t` of text column `text` as its index in the column's labels. Kept
/// out of line: four cells a row take it, and inlined it made the per-cell closure too large to
/// be inlined itself (it was then called through a jump table for every cell).
#[inline(never)]
fn put_label(
    codes: &mut [u16],
    labels: &mut [Vec<(&'static str, ByteArray)>],
    text: usize,
    k: usize,
    t: &'static str,
) -> Result<()> {
    let at = text * ROW_GROUP_ROWS + k;
    let previous = match k {
        0 => NO_LABEL,
        _ => codes.get(at - 1).copied().unwrap_or(NO_LABEL),
    };
    let code = match (t.is_empty(), labels.get_mut(text)) {
        (true, _) => NO_LABEL,
        (false, Some(l)) => label_code(l, previous, t)?,
        (false, None) => return Err(Error::internal("trace text columns")),
    };
    let to = codes
        .get_mut(at)
        .ok_or_else(|| Error::internal("trace text columns"))?;
    *to = code;
    Ok(())
}

/// The index of label `t` among `labels` (added when new); `previous` is the row above's,
/// which a label usually repeats, so it is tried first, by address (the labels are static).
fn label_code(
    labels: &mut Vec<(&'static str, ByteArray)>,
    previous: u16,
    t: &'static str,
) -> Result<u16> {
    if let Some((l, _)) = labels.get(usize::from(previous))
        && std::ptr::eq(*l, t)
    {
        return Ok(previous);
    }
    if let Some(i) = labels.iter().position(|(l, _)| *l == t) {
        return u16::try_from(i).map_err(|_| Error::internal("label index"));
    }
    let i = u16::try_from(labels.len())
        .ok()
        .filter(|&i| i < NO_LABEL)
        .ok_or_else(|| Error::internal("more trace labels than a Parquet writer indexes"))?;
    labels.push((t, ByteArray::from(t)));
    Ok(i)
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
            // A row group's column in one batch (the default batches of 1 024 values grew the
            // encoder's buffer, copying it, and checked the page size after each).
            .set_write_batch_size(ROW_GROUP_ROWS)
            .set_created_by(format!("hwb {}", env!("CARGO_PKG_VERSION")));
        for &super::schema::ColumnDef { name, kind, .. } in TRACE {
            if kind == Kind::Text {
                props = props.set_column_dictionary_enabled(ColumnPath::from(name), true);
            }
            if kind == Kind::Int {
                // Counts and flags barely change: delta-encoded they take a few bytes a page
                // instead of 8 a row (a day's file 39.4 -> 35.3 MB, less to copy and to sync).
                props = props
                    .set_column_encoding(ColumnPath::from(name), Encoding::DELTA_BINARY_PACKED);
            }
        }
        let file = AtomicFile::create(&self.path)?;
        self.writer = Some(
            SerializedFileWriter::new(file, Arc::new(schema), Arc::new(props.build()))
                .map_err(|e| parquet_err(&self.path, e))?,
        );
        self.slots.clear();
        let (mut num, mut int, mut text) = (0, 0, 0);
        for kind in TRACE.iter().map(|c| c.kind) {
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
        self.nums = vec![0.0; num * ROW_GROUP_ROWS];
        self.ints = vec![0; int * ROW_GROUP_ROWS];
        self.stage_nums = vec![0.0; num * STAGE_ROWS];
        self.stage_ints = vec![0; int * STAGE_ROWS];
        (self.n_nums, self.n_ints, self.staged) = (num, int, 0);
        self.codes = vec![NO_LABEL; text * ROW_GROUP_ROWS];
        self.labels = vec![Vec::new(); text];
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
            // A value present must be a finite number, as the CSV reader requires of a cell
            // (only a null stands for "no value"): pages carry no checksum, so damage to a
            // page can read back as NaN or inf.
            if let Some(x) = vals.iter().find(|x| !x.is_finite()) {
                return Err(bad(format!(
                    "column {name}, row group {g}: value {x:e} is not a finite number"
                ))
                .with_field(&name));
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
