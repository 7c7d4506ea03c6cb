//! Time-series inputs: a CSV table with line numbers, validated time series, and resampling
//! onto the simulation grid.
//!
//! Every problem is an [`Error`] naming the file, the 1-based line of the file and the column.

mod readers;

pub use readers::*;

use crate::error::{Error, ErrorKind, Result};
use std::path::{Path, PathBuf};

/// A CSV file read into memory: its header and its data rows, each with its line number.
///
/// The cells of every row are kept in one buffer with their end offsets (4 bytes a cell and 8
/// a row on top of the text; trailing empty cells beyond the header are not kept), not as a
/// record per row: a 200 MB wind file peaked at 1.1 GB of resident memory as records (5.7× its
/// size), and the per-row allocations were most of it. What a file will take is bounded
/// before anything is stored (rows and commas counted), and refused beyond the memory budget.
#[derive(Debug, Clone)]
pub struct CsvTable {
    /// The file the table came from.
    pub path: PathBuf,
    /// Column names (trimmed).
    pub header: Vec<String>,
    /// 1-based line of the header row.
    pub header_line: usize,
    /// Every data cell's text, trimmed, one after the other.
    cells: String,
    /// End offset in `cells` of each cell.
    ends: Vec<u32>,
    /// Per data row: its 1-based line in the file and the index of its first cell.
    rows: Vec<(u32, u32)>,
}

/// One data row of a [`CsvTable`]: its cells by index (`row[2]`) or in order.
#[derive(Debug, Clone, Copy)]
pub struct CsvRow<'a> {
    table: &'a CsvTable,
    first: usize,
    end: usize,
}

impl<'a> CsvRow<'a> {
    /// Cells in the row.
    pub fn len(&self) -> usize {
        self.end - self.first
    }

    /// Whether the row has no cells.
    pub fn is_empty(&self) -> bool {
        self.end == self.first
    }

    /// Cell `i` (the empty string beyond the row's end).
    pub fn get(&self, i: usize) -> &'a str {
        if i >= self.len() {
            return "";
        }
        let k = self.first + i;
        // Offsets below 2^32 by construction, so they fit a usize.
        let at = |j: usize| self.table.ends[j] as usize;
        let start = if k == 0 { 0 } else { at(k - 1) };
        &self.table.cells[start..at(k)]
    }

    /// The cells in order.
    pub fn iter(&self) -> impl Iterator<Item = &'a str> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }
}

impl std::ops::Index<usize> for CsvRow<'_> {
    type Output = str;
    fn index(&self, i: usize) -> &str {
        self.get(i)
    }
}

impl CsvTable {
    /// Reads `path`, skipping `skip_lines` lines before the header row.
    pub fn read(path: &Path, skip_lines: usize) -> Result<Self> {
        let text = crate::files::read_to_string(path)?;
        Self::parse(&text, path, skip_lines)
    }

    /// Parses CSV text as if read from `path`.
    pub fn parse(text: &str, path: &Path, skip_lines: usize) -> Result<Self> {
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .flexible(true)
            .trim(csv::Trim::All)
            .from_reader(text.as_bytes());
        // Line numbers come from byte offsets (the csv crate's own line count skips blank
        // lines), counted forward as records arrive: no index of every newline is kept.
        let bytes = text.as_bytes();
        let mut lines = LineCounter::default();
        let mut header: Option<Vec<String>> = None;
        let mut header_line = 1;
        let mut table = CsvTable {
            path: path.to_path_buf(),
            header: Vec::new(),
            header_line: 1,
            cells: String::new(),
            ends: Vec::new(),
            rows: Vec::new(),
        };
        let mut seen = 0usize;
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map(|p| lines.line_of(bytes, p.byte()));
                let mut err = Error::new(ErrorKind::MalformedRow, format!("unreadable CSV: {e}"))
                    .in_file(path);
                if let Some(l) = line {
                    err = err.at_line(l);
                }
                err
            })?;
            let line = rec
                .position()
                .map(|p| lines.line_of(bytes, p.byte()))
                .unwrap_or(0);
            seen += 1;
            if seen <= skip_lines {
                continue;
            }
            if header.is_none() {
                let h: Vec<String> = rec.iter().map(str::to_string).collect();
                // What the table will hold, bounded before anything is stored: at most one
                // row per remaining line, `ncol` cells a row (4-byte offsets), the text, and the
                // numbers readers take from it.
                let ncol = h.len().max(1);
                let rest = bytes.get(line_start(bytes, &rec)..).unwrap_or_default();
                let max_rows = rest.iter().filter(|&&c| c == b'\n').count() + 1;
                let commas = rest.iter().filter(|&&c| c == b',').count();
                let max_cells = (commas + max_rows).min(max_rows.saturating_mul(ncol));
                let estimate = table_bytes(rest.len(), max_rows, commas, ncol);
                if estimate > crate::limits::MAX_MEMORY_BYTES && !crate::limits::allow_large() {
                    return Err(Error::new(
                        ErrorKind::InvalidValue,
                        format!(
                            "holds up to {} rows of {ncol} columns: about {} bytes once parsed, \
                             above the memory budget of {} (`--allow-large` lifts it)",
                            max_rows,
                            crate::error::short(estimate.round()),
                            crate::error::short(crate::limits::MAX_MEMORY_BYTES)
                        ),
                    )
                    .in_file(path));
                }
                table.rows.reserve_exact(max_rows);
                table.ends.reserve_exact(max_cells);
                header = Some(h);
                header_line = line;
                continue;
            }
            // Blank lines are skipped by the csv crate; a row of only empty cells is skipped too.
            if rec.iter().all(|c| c.is_empty()) {
                continue;
            }
            let ncol = header.as_ref().map_or(0, Vec::len);
            // Trailing empty cells beyond the header are tolerated (NSRDB files have them) and
            // not stored; a row with fewer cells, or with more that are not empty, is malformed.
            let used = (0..rec.len())
                .rev()
                .find(|&i| !rec[i].is_empty())
                .map_or(0, |i| i + 1);
            if rec.len() < ncol || used > ncol {
                return Err(Error::new(
                    ErrorKind::MalformedRow,
                    format!("row has {} cells, header has {ncol}", rec.len()),
                )
                .in_file(path)
                .at_line(line));
            }
            let too_big = || {
                Error::new(
                    ErrorKind::InvalidValue,
                    "has more than 2^32 cells or bytes of cells; split it",
                )
                .in_file(path)
                .at_line(line)
            };
            let line32 = u32::try_from(line).map_err(|_| too_big())?;
            let first = u32::try_from(table.ends.len()).map_err(|_| too_big())?;
            table.rows.push((line32, first));
            for c in rec.iter().take(ncol) {
                table.cells.push_str(c);
                table
                    .ends
                    .push(u32::try_from(table.cells.len()).map_err(|_| too_big())?);
            }
        }
        let header = header.ok_or_else(|| {
            Error::new(ErrorKind::Empty, "file is empty (no header row)").in_file(path)
        })?;
        if table.rows.is_empty() {
            return Err(
                Error::new(ErrorKind::Empty, "file has a header but no data rows").in_file(path),
            );
        }
        table.header = header;
        table.header_line = header_line;
        table.cells.shrink_to_fit();
        table.ends.shrink_to_fit();
        table.rows.shrink_to_fit();
        Ok(table)
    }

    /// Data rows.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether there are no data rows (never, for a parsed table).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Data row `i`.
    pub fn row(&self, i: usize) -> CsvRow<'_> {
        let first = self.rows[i].1 as usize;
        let end = self
            .rows
            .get(i + 1)
            .map_or(self.ends.len(), |r| r.1 as usize);
        CsvRow {
            table: self,
            first,
            end,
        }
    }

    /// The 1-based file line of data row `i`.
    pub fn line(&self, i: usize) -> usize {
        self.rows[i].0 as usize
    }

    /// Every data row with its 1-based file line.
    pub fn iter(&self) -> impl Iterator<Item = (usize, CsvRow<'_>)> + '_ {
        (0..self.rows.len()).map(|i| (self.line(i), self.row(i)))
    }

    /// Index of the column named exactly `name`; a name the header gives twice is refused
    /// (which of the two is meant?).
    pub fn column(&self, name: &str) -> Result<usize> {
        let mut at = self.header.iter().enumerate().filter(|(_, h)| *h == name);
        let first = at
            .next()
            .map(|(i, _)| i)
            .ok_or_else(|| self.missing(name))?;
        if let Some((second, _)) = at.next() {
            return Err(Error::new(
                ErrorKind::InvalidValue,
                format!(
                    "the header names column `{name}` twice (columns {} and {}: which is meant?)",
                    first + 1,
                    second + 1
                ),
            )
            .in_file(&self.path)
            .at_line(self.header_line)
            .with_field(name));
        }
        Ok(first)
    }

    /// Whether a column is named exactly `name`.
    pub fn has_column(&self, name: &str) -> bool {
        self.header.iter().any(|h| h == name)
    }

    /// Index of the first column whose name contains `needle` (case-insensitive).
    pub fn column_containing(&self, needle: &str) -> Result<usize> {
        let n = needle.to_lowercase();
        self.header
            .iter()
            .position(|h| h.to_lowercase().contains(&n))
            .ok_or_else(|| self.missing(needle))
    }

    fn missing(&self, name: &str) -> Error {
        Error::new(
            ErrorKind::MissingColumn,
            format!("no column `{name}` (columns: {})", self.header.join(", ")),
        )
        .in_file(&self.path)
        .at_line(self.header_line)
        .with_field(name)
    }

    /// The cells of column `col` parsed as finite numbers.
    pub fn numbers(&self, col: usize) -> Result<Vec<f64>> {
        self.iter()
            .map(|(line, cells)| parse_number(cells.get(col), &self.path, line, &self.header[col]))
            .collect()
    }

    /// The cell of column `col` on every row.
    pub fn strings(&self, col: usize) -> Vec<&str> {
        self.iter().map(|(_, c)| c.get(col)).collect()
    }

    /// The file line of every data row.
    pub fn lines(&self) -> Vec<usize> {
        self.rows.iter().map(|(l, _)| *l as usize).collect()
    }

    /// The bytes the table holds (for budgets).
    pub fn heap_bytes(&self) -> usize {
        self.cells.capacity() + 4 * self.ends.capacity() + 8 * self.rows.capacity()
    }
}

/// An upper bound of the memory a table of a file of `bytes` (with `rows` lines, `commas`
/// commas and `ncol` header columns) takes while parsed and read: the file's text and the
/// cells' copy, 4 bytes a cell, 8 a row, and up to four numeric columns and the times.
pub fn table_bytes(bytes: usize, rows: usize, commas: usize, ncol: usize) -> f64 {
    let cells = (commas + rows).min(rows.saturating_mul(ncol.max(1)));
    2.0 * bytes as f64 + cells as f64 * 4.0 + rows as f64 * (8.0 + 8.0 * ncol.clamp(1, 4) as f64)
}

/// Counts, without reading `path` into memory, its bytes, lines, commas and the columns of its
/// first line (for [`table_bytes`] before a file is parsed).
pub fn scan_counts(path: &Path) -> Result<(usize, usize, usize, usize)> {
    use std::io::Read;
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, &e))?;
    let mut r = std::io::BufReader::with_capacity(1 << 16, f);
    let mut buf = vec![0u8; 1 << 16];
    let (mut bytes, mut lines, mut commas, mut first_commas) = (0usize, 1usize, 0usize, None);
    loop {
        let n = r.read(&mut buf).map_err(|e| Error::io(path, &e))?;
        if n == 0 {
            break;
        }
        for &c in &buf[..n] {
            match c {
                b'\n' => {
                    first_commas.get_or_insert(commas);
                    lines += 1;
                }
                b',' => commas += 1,
                _ => {}
            }
        }
        bytes += n;
    }
    let ncol = first_commas.unwrap_or(commas) + 1;
    Ok((bytes, lines, commas, ncol))
}

/// The byte offset where record `rec` starts (0 when the reader does not say).
fn line_start(_bytes: &[u8], rec: &csv::StringRecord) -> usize {
    rec.position()
        .map_or(0, |p| usize::try_from(p.byte()).unwrap_or(usize::MAX))
}

/// The 1-based line of byte offsets met in increasing order (newlines counted incrementally).
#[derive(Debug, Default)]
struct LineCounter {
    /// Offset up to which newlines have been counted.
    pos: usize,
    /// Newlines before `pos`.
    newlines: usize,
}

impl LineCounter {
    /// The line of the record starting at `byte` (a record's reported offset can sit on the
    /// blank lines before it: those are skipped first).
    fn line_of(&mut self, bytes: &[u8], byte: u64) -> usize {
        let mut b = usize::try_from(byte).unwrap_or(usize::MAX).min(bytes.len());
        while b < bytes.len() && (bytes[b] == b'\n' || bytes[b] == b'\r') {
            b += 1;
        }
        if b < self.pos {
            *self = LineCounter::default();
        }
        self.newlines += bytes[self.pos..b].iter().filter(|&&c| c == b'\n').count();
        self.pos = b;
        self.newlines + 1
    }
}

/// Parses one cell as a finite `f64`, with an error naming file, line and column.
pub fn parse_number(cell: &str, path: &Path, line: usize, field: &str) -> Result<f64> {
    let loc = |e: Error| e.in_file(path).at_line(line).with_field(field);
    // A hostile cell is quoted by its first characters only.
    const SHOWN_CHARS: usize = 40;
    let shown = || {
        let c = cell.trim();
        match c.char_indices().nth(SHOWN_CHARS) {
            Some((i, _)) => format!("{:?}… ({} bytes)", &c[..i], c.len()),
            None => format!("{c:?}"),
        }
    };
    let v: f64 = cell.trim().parse().map_err(|_| {
        loc(Error::new(
            ErrorKind::NonNumeric,
            format!("not a number: {}", shown()),
        ))
    })?;
    if !v.is_finite() {
        return Err(loc(Error::new(
            ErrorKind::NonFinite,
            format!(
                "value {} is not a finite number (beyond ±1.8e308, or inf/NaN)",
                shown()
            ),
        )));
    }
    Ok(v)
}

/// A validated time series: strictly increasing Unix times with named columns.
#[derive(Debug, Clone)]
pub struct TimeSeries {
    /// The file the series came from.
    pub path: PathBuf,
    /// Name of the file's time column (for error messages).
    pub time_name: String,
    /// Sample times, Unix seconds, strictly increasing.
    pub t_unix_s: Vec<f64>,
    /// File line of each sample.
    pub lines: Vec<usize>,
    /// Named columns, one value per sample.
    pub columns: Vec<(String, Vec<f64>)>,
}

/// A physical range that a column's values must respect.
#[derive(Debug, Clone, Copy)]
pub struct Range {
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// Values in `[clamp_below, min)` are set to `min` instead of rejected (sensor offsets at
    /// night make irradiance slightly negative); `None` rejects everything below `min`.
    pub clamp_below: Option<f64>,
}

impl Range {
    /// A hard range with no clamping.
    pub const fn hard(min: f64, max: f64) -> Self {
        Range {
            min,
            max,
            clamp_below: None,
        }
    }
}

impl Range {
    /// The hard range of a declared data-file quantity ([`crate::limits`]).
    pub const fn of(l: &crate::limits::Limit) -> Self {
        Range::hard(l.lo, l.hi)
    }
}

/// Physical range of wind speed, m/s.
pub const WIND_SPEED_RANGE: Range = Range::of(&crate::limits::WIND_SPEED);
/// Range of wind direction, degrees.
pub const WIND_DIR_RANGE: Range = Range::of(&crate::limits::WIND_DIR);
/// Physical range of irradiance, W/m2: the solar constant bounds it; the small negatives of
/// [`crate::limits::IRRADIANCE`] are clamped to 0.
pub const IRRADIANCE_RANGE: Range = Range {
    min: 0.0,
    max: crate::limits::IRRADIANCE.hi,
    clamp_below: Some(crate::limits::IRRADIANCE.lo),
};
/// Physical range of air temperature, deg C.
pub const AIR_TEMP_RANGE: Range = Range::of(&crate::limits::AIR_TEMP);
/// Range of station pressure, mbar.
pub const PRESSURE_RANGE: Range = Range::of(&crate::limits::PRESSURE);

impl TimeSeries {
    /// Builds a series, checking times and each column's range.
    pub fn new(
        path: &Path,
        time_name: &str,
        t_unix_s: Vec<f64>,
        lines: Vec<usize>,
        columns: Vec<(String, Vec<f64>, Range)>,
    ) -> Result<Self> {
        for i in 1..t_unix_s.len() {
            let loc = |e: Error| e.in_file(path).at_line(lines[i]).with_field(time_name);
            if t_unix_s[i] == t_unix_s[i - 1] {
                return Err(loc(Error::new(
                    ErrorKind::DuplicateTime,
                    format!("time stamp repeats the one on line {}", lines[i - 1]),
                )));
            }
            if t_unix_s[i] < t_unix_s[i - 1] {
                return Err(loc(Error::new(
                    ErrorKind::TimeNotIncreasing,
                    format!("time goes backwards from line {} to this one", lines[i - 1]),
                )));
            }
        }
        let mut out = Vec::with_capacity(columns.len());
        for (name, mut v, r) in columns {
            for (i, x) in v.iter_mut().enumerate() {
                if *x < r.min
                    && let Some(floor) = r.clamp_below
                    && *x >= floor
                {
                    *x = r.min;
                    continue;
                }
                if *x < r.min || *x > r.max {
                    return Err(Error::new(
                        ErrorKind::OutOfRange,
                        format!(
                            "value {x} outside the physical range [{}, {}]",
                            r.min, r.max
                        ),
                    )
                    .in_file(path)
                    .at_line(lines[i])
                    .with_field(name.clone()));
                }
            }
            out.push((name, v));
        }
        Ok(TimeSeries {
            path: path.to_path_buf(),
            time_name: time_name.to_string(),
            t_unix_s,
            lines,
            columns: out,
        })
    }

    /// Whether the series has a column called `name`.
    pub fn has(&self, name: &str) -> bool {
        self.columns.iter().any(|(n, _)| n == name)
    }

    /// The values of a column by name.
    pub fn get(&self, name: &str) -> Result<&[f64]> {
        self.columns
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_slice())
            .ok_or_else(|| {
                Error::internal(format!("series has no column {name}")).in_file(&self.path)
            })
    }

    /// Median spacing of the samples, s.
    pub fn median_step_s(&self) -> f64 {
        let mut d: Vec<f64> = self.t_unix_s.windows(2).map(|w| w[1] - w[0]).collect();
        if d.is_empty() {
            return 0.0;
        }
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    }

    /// Checks that `[t0, t1]` is covered and has no gap longer than `max_gap_s` inside it.
    ///
    /// With `max_gap_s = None` the limit is ten median sample spacings (at least 60 s): a hole
    /// much longer than the file's own resolution is a hole, whatever that resolution is.
    pub fn check_window(&self, t0: f64, t1: f64, max_gap_s: Option<f64>) -> Result<()> {
        let n = self.t_unix_s.len();
        let (first, last) = (self.t_unix_s[0], self.t_unix_s[n - 1]);
        // Half a microsecond of slack absorbs f64 rounding of the grid times.
        let eps = 5e-7;
        if t0 < first - eps || t1 > last + eps {
            return Err(Error::new(
                ErrorKind::Coverage,
                format!(
                    "data cover {} to {} but the run needs {} to {}",
                    crate::time::format_utc(first),
                    crate::time::format_utc(last),
                    crate::time::format_utc(t0),
                    crate::time::format_utc(t1)
                ),
            )
            .in_file(&self.path)
            .with_field(self.time_name.clone()));
        }
        let limit = max_gap_s.unwrap_or_else(|| (10.0 * self.median_step_s()).max(60.0));
        for i in 1..n {
            let (a, b) = (self.t_unix_s[i - 1], self.t_unix_s[i]);
            // Only intervals reaching into the open window matter.
            if b <= t0 || a >= t1 {
                continue;
            }
            if b - a > limit + eps {
                return Err(Error::new(
                    ErrorKind::Gap,
                    format!(
                        "gap of {} s after line {} exceeds the limit of {limit} s",
                        b - a,
                        self.lines[i - 1]
                    ),
                )
                .in_file(&self.path)
                .at_line(self.lines[i])
                .with_field(self.time_name.clone()));
            }
        }
        Ok(())
    }

    /// Column `name` resampled by linear interpolation onto `t0 + k*dt`, `k = 0..n`.
    pub fn resample(&self, name: &str, t0: f64, dt: f64, n: usize) -> Result<Vec<f64>> {
        let ys = self.get(name)?;
        Ok(crate::interp::resample_linear(
            &self.t_unix_s,
            ys,
            t0,
            dt,
            n,
        ))
    }

    /// Wind direction resampled along the shorter arc (so 359 -> 1 deg passes through 0).
    pub fn resample_angle_deg(&self, name: &str, t0: f64, dt: f64, n: usize) -> Result<Vec<f64>> {
        let unwrapped = crate::interp::unwrap_deg(self.get(name)?);
        let r = crate::interp::resample_linear(&self.t_unix_s, &unwrapped, t0, dt, n);
        Ok(r.into_iter().map(|a| a.rem_euclid(360.0)).collect())
    }
}

#[cfg(test)]
mod table_budget_tests {
    use super::*;

    #[test]
    fn a_comma_file_is_bounded_before_it_is_stored() {
        // 256 MB of `1,2` rows with 997 empty cells each: at most two cells a row are kept.
        let rows = 256_000_000 / 1002;
        let e = table_bytes(256_000_000, rows, rows * 998, 2);
        assert!(e < 1.0e9, "{e}");
        // 256 MB of one-byte rows: a row each, refused by the 2 GB budget.
        let e = table_bytes(256_000_000, 128_000_000, 0, 1);
        assert!(e > crate::limits::MAX_MEMORY_BYTES, "{e}");
    }

    #[test]
    fn trailing_empty_cells_are_not_stored() {
        let t = CsvTable::parse("a,b\n1,2,,,,\n3,4\n", Path::new("t.csv"), 0).unwrap();
        assert_eq!(t.row(0).len(), 2);
        assert_eq!(t.numbers(1).unwrap(), vec![2.0, 4.0]);
        let e = CsvTable::parse("a,b\n1,2,,5\n", Path::new("t.csv"), 0).unwrap_err();
        assert_eq!((e.kind, e.line), (ErrorKind::MalformedRow, Some(2)));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> PathBuf {
        PathBuf::from("t.csv")
    }

    #[test]
    fn table_keeps_line_numbers() {
        let t = CsvTable::parse("a,b\n1,2\n\n3,4\n", &p(), 0).unwrap();
        assert_eq!(t.lines(), vec![2, 4]);
        assert_eq!(t.numbers(1).unwrap(), vec![2.0, 4.0]);
    }

    #[test]
    fn table_errors_name_line_and_field() {
        let t = CsvTable::parse("a,b\n1,2\n3,x\n", &p(), 0).unwrap();
        let e = t.numbers(1).unwrap_err();
        assert_eq!(
            (e.kind, e.line, e.field.as_deref()),
            (ErrorKind::NonNumeric, Some(3), Some("b"))
        );
        let t = CsvTable::parse("a,b\n1,NaN\n", &p(), 0).unwrap();
        assert_eq!(t.numbers(1).unwrap_err().kind, ErrorKind::NonFinite);
        let e = CsvTable::parse("a,b\n1,2,3\n", &p(), 0).unwrap_err();
        assert_eq!((e.kind, e.line), (ErrorKind::MalformedRow, Some(2)));
        assert_eq!(
            CsvTable::parse("", &p(), 0).unwrap_err().kind,
            ErrorKind::Empty
        );
        assert_eq!(
            CsvTable::parse("a,b\n", &p(), 0).unwrap_err().kind,
            ErrorKind::Empty
        );
        let e = t.column("c").unwrap_err();
        assert_eq!(
            (e.kind, e.field.as_deref()),
            (ErrorKind::MissingColumn, Some("c"))
        );
    }

    #[test]
    fn series_checks_time_and_range() {
        let mk = |t: Vec<f64>, v: Vec<f64>| {
            let lines = (2..2 + t.len()).collect();
            TimeSeries::new(
                &p(),
                "time",
                t,
                lines,
                vec![("ghi".into(), v, IRRADIANCE_RANGE)],
            )
        };
        assert_eq!(
            mk(vec![0.0, 1.0, 1.0], vec![0.0; 3]).unwrap_err().kind,
            ErrorKind::DuplicateTime
        );
        let e = mk(vec![0.0, 2.0, 1.0], vec![0.0; 3]).unwrap_err();
        assert_eq!((e.kind, e.line), (ErrorKind::TimeNotIncreasing, Some(4)));
        let e = mk(vec![0.0, 1.0], vec![0.0, 2000.0]).unwrap_err();
        assert_eq!(
            (e.kind, e.line, e.field.as_deref()),
            (ErrorKind::OutOfRange, Some(3), Some("ghi"))
        );
        let s = mk(vec![0.0, 1.0], vec![-2.0, 5.0]).unwrap();
        assert_eq!(s.get("ghi").unwrap(), &[0.0, 5.0]);
        let s = mk(vec![0.0, 1.0, 2.0, 300.0], vec![0.0; 4]).unwrap();
        assert_eq!(s.check_window(0.0, 2.0, None), Ok(()));
        assert_eq!(
            s.check_window(0.0, 3.0, None).unwrap_err().kind,
            ErrorKind::Gap
        );
        assert_eq!(
            s.check_window(0.0, 301.0, Some(1e9)).unwrap_err().kind,
            ErrorKind::Coverage
        );
    }

    #[test]
    fn angles_resample_along_the_short_arc() {
        let s = TimeSeries::new(
            &p(),
            "time",
            vec![0.0, 2.0],
            vec![2, 3],
            vec![("wd".into(), vec![350.0, 10.0], WIND_DIR_RANGE)],
        )
        .unwrap();
        let r = s.resample_angle_deg("wd", 0.0, 1.0, 3).unwrap();
        assert!((r[1] - 0.0).abs() < 1e-12 || (r[1] - 360.0).abs() < 1e-12);
        assert!((r[2] - 10.0).abs() < 1e-12);
    }
}
