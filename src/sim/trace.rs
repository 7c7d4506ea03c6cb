//! Trace recording: in memory ([`TraceBuffer`]) and streamed to CSV ([`CsvTraceWriter`]).

pub use super::schema::{Cell, TRACE_COLUMNS, for_each_cell, row_cells};
use super::{FileObserver, Observer, Row, RunInfo};
use crate::error::{Error, Result};
use crate::files::AtomicFile;
use crate::plant::Plant;
use std::io::Write;
use std::path::{Path, PathBuf};

/// Formats trace lines, reusing the previous line's digits: a number with the bits of the cell
/// above it (a held set point, a state of charge at rest, the weather between its samples) or
/// of the cell to its left (a turbine's output equal to its available power) or two to its
/// left (the same quantity of the turbine before) is copied, not formatted again. Nearly half
/// the cells of a day's trace repeat one of them. Lines are formatted straight into the
/// caller's buffer, which keeps the previous line where it was formatted (a line formatted
/// apart and then copied into the buffer cost every byte one more copy: `memmove` was 5.8 % of
/// `compare`'s CPU).
#[derive(Debug, Default)]
struct LineFormatter {
    /// Per cell of the line being formatted and of the previous one: the number's bits (`None`
    /// for other cells) and its byte range in the buffer.
    cur_cells: Vec<(Option<u64>, usize, usize)>,
    prev_cells: Vec<(Option<u64>, usize, usize)>,
}

impl LineFormatter {
    /// Appends number `v` to `out` as the line's next cell (after its comma).
    fn number(&mut self, out: &mut Vec<u8>, v: f64) {
        let bits = v.to_bits();
        let j = self.cur_cells.len();
        let start = out.len();
        // Two cells back is the same quantity of the turbine before: the turbines of a row
        // facing the same flow (the front row, all of them below cut-in) share their values.
        let same = |c: Option<&(Option<u64>, usize, usize)>| match c {
            Some(&(Some(b), s, e)) if b == bits => Some(s..e),
            _ => None,
        };
        let back = |n: usize| same(j.checked_sub(n).and_then(|i| self.cur_cells.get(i)));
        if let Some(r) = same(self.prev_cells.get(j))
            .or_else(|| back(1))
            .or_else(|| back(2))
        {
            out.extend_from_within(r);
        } else {
            super::csvfmt::push_f64(out, v);
        }
        self.cur_cells.push((Some(bits), start, out.len()));
    }

    /// Appends one trace line (fixed columns, then the turbines' pairs, then the newline) to
    /// `out`: the bytes of each cell's [`Cell::push_csv`]. `out` must hold the previous line
    /// this formatter appended where it put it (or [`Self::moved`] says where it went).
    fn line(&mut self, out: &mut Vec<u8>, r: &Row, available_kw: &[f64], power_kw: &[f64]) {
        std::mem::swap(&mut self.cur_cells, &mut self.prev_cells);
        self.cur_cells.clear();
        for (i, c) in row_cells(r).iter().enumerate() {
            if i > 0 {
                out.push(b',');
            }
            match *c {
                Cell::Num(v) => self.number(out, v),
                Cell::Finite(v) if v.is_finite() => self.number(out, v),
                c => {
                    let start = out.len();
                    c.push_csv(out);
                    self.cur_cells.push((None, start, out.len()));
                }
            }
        }
        for (a, p) in available_kw.iter().zip(power_kw) {
            out.push(b',');
            self.number(out, *a);
            out.push(b',');
            self.number(out, *p);
        }
        out.push(b'\n');
    }

    /// The buffer's first `by` bytes were taken out (written), moving the last line to the
    /// front: its cells follow it.
    fn moved(&mut self, by: usize) {
        for c in &mut self.cur_cells {
            c.1 -= by;
            c.2 -= by;
        }
    }
}

/// A trace column held as values: numbers (NaN where the CSV cell is empty) or text.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Numbers.
    Numbers(Vec<f64>),
    /// Labels or free text.
    Text(Vec<String>),
}

fn header(n_turbines: usize) -> String {
    let mut h = TRACE_COLUMNS.join(",");
    for i in 0..n_turbines {
        h.push_str(&format!(",t{i:03}_available_kw,t{i:03}_kw"));
    }
    h
}

/// The whole trace kept in memory (for metrics, figures and tests).
#[derive(Debug, Clone, Default)]
pub struct TraceBuffer {
    /// Rows, one per plant step.
    pub rows: Vec<Row>,
    /// Per-turbine available power, row-major `[step][turbine]`, when recorded.
    pub turbine_available_kw: Vec<f64>,
    /// Per-turbine power, row-major, when recorded.
    pub turbine_kw: Vec<f64>,
    /// Turbines per row in the two vectors above (0 when not recorded).
    pub n_turbines: usize,
    /// Whether to record per-turbine data.
    pub per_turbine: bool,
    /// The run's facts.
    pub info: Option<RunInfo>,
}

impl TraceBuffer {
    /// An empty buffer; `per_turbine` records the turbine arrays too.
    pub fn new(per_turbine: bool) -> Self {
        TraceBuffer {
            per_turbine,
            ..Default::default()
        }
    }

    /// Writes the buffer as CSV, atomically.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        let mut f = AtomicFile::create(path)?;
        let io = |e: std::io::Error| Error::io(path, &e);
        writeln!(f, "{}", header(self.n_turbines)).map_err(io)?;
        let n = self.n_turbines;
        let mut lines = LineFormatter::default();
        /// Bytes gathered before they are written (all but the last line, which the next one
        /// may copy from).
        const FLUSH_BYTES: usize = 1 << 20;
        let mut out = Vec::with_capacity(FLUSH_BYTES + (1 << 16));
        for (k, r) in self.rows.iter().enumerate() {
            let t = k * n..(k + 1) * n;
            let start = out.len();
            lines.line(
                &mut out,
                r,
                self.turbine_available_kw.get(t.clone()).unwrap_or(&[]),
                self.turbine_kw.get(t).unwrap_or(&[]),
            );
            if start >= FLUSH_BYTES {
                f.write_all(&out[..start]).map_err(io)?;
                out.drain(..start);
                lines.moved(start);
            }
        }
        f.write_all(&out).map_err(io)?;
        f.commit()
    }
}

impl TraceBuffer {
    /// The trace as columns named as the CSV's ([`TRACE_COLUMNS`], then the per-turbine
    /// columns when recorded): the same values, a column at a time.
    pub fn columns(&self) -> Vec<(String, Column)> {
        let n = self.rows.len();
        let mut cols: Vec<(String, Column)> = Vec::with_capacity(TRACE_COLUMNS.len());
        let first = self.rows.first().map(row_cells);
        for (i, name) in TRACE_COLUMNS.iter().enumerate() {
            let text = matches!(first.as_ref().map(|c| c[i]), Some(Cell::Text(_)));
            cols.push((
                (*name).to_string(),
                if text {
                    Column::Text(Vec::with_capacity(n))
                } else {
                    Column::Numbers(Vec::with_capacity(n))
                },
            ));
        }
        for r in &self.rows {
            for (i, c) in row_cells(r).iter().enumerate() {
                match (&mut cols[i].1, c) {
                    (Column::Text(v), Cell::Text(t)) => v.push((*t).to_string()),
                    (Column::Numbers(v), c) => v.push(c.number().unwrap_or(f64::NAN)),
                    (Column::Text(v), c) => v.push(c.to_string()),
                }
            }
        }
        for t in 0..self.n_turbines {
            let pick = |v: &[f64]| (0..n).map(|k| v[k * self.n_turbines + t]).collect();
            cols.push((
                format!("t{t:03}_available_kw"),
                Column::Numbers(pick(&self.turbine_available_kw)),
            ));
            cols.push((
                format!("t{t:03}_kw"),
                Column::Numbers(pick(&self.turbine_kw)),
            ));
        }
        cols
    }
}

impl Observer for TraceBuffer {
    fn on_start(&mut self, info: &RunInfo) -> Result<()> {
        self.rows = Vec::with_capacity(info.n_steps);
        self.n_turbines = if self.per_turbine { info.n_turbines } else { 0 };
        self.turbine_available_kw = Vec::with_capacity(info.n_steps * self.n_turbines);
        self.turbine_kw = Vec::with_capacity(info.n_steps * self.n_turbines);
        self.info = Some(info.clone());
        Ok(())
    }

    fn on_step(&mut self, row: &Row, plant: &Plant) -> Result<()> {
        self.rows.push(*row);
        if self.n_turbines > 0
            && let Some(w) = plant.wind.as_ref()
        {
            self.turbine_available_kw
                .extend_from_slice(w.turbine_available_kw());
            self.turbine_kw.extend_from_slice(w.turbine_power_kw());
        }
        Ok(())
    }
}

/// Streams the trace to a CSV file as the run goes (memory stays flat); the file appears under
/// its name only when the run finishes.
///
/// Rows are gathered in blocks of [`BLOCK_ROWS`], and each block is formatted by whichever
/// thread of the pool is free, then written in order. The run's own thread only gathers rows
/// while other threads have work; it formats a block itself once [`MAX_PENDING_BLOCKS`] wait
/// (so memory stays bounded when every thread is busy) and, at the end, helps with what is
/// left. Why: formatting is most of a traced run's cost (0.25 s of a day at 1 s), and a slow
/// planner's trace then no longer keeps one core busy while the other idles. Every block's
/// bytes are those of one formatter over the whole trace (a cell copied from the row above is
/// the text formatting gives).
pub struct CsvTraceWriter {
    path: PathBuf,
    per_turbine: bool,
    n_turbines: usize,
    /// The block being gathered.
    block: Block,
    /// Shared with the threads formatting and writing the blocks (from [`Observer::on_start`]).
    shared: Option<std::sync::Arc<Blocks>>,
}

/// Rows per block handed to another thread.
const BLOCK_ROWS: usize = 1024;
/// Blocks waiting (to be formatted, or written) beyond which the run's thread formats itself.
const MAX_PENDING_BLOCKS: usize = 12;

/// Rows of a trace and their turbines' values, as gathered.
#[derive(Default)]
struct Block {
    rows: Vec<Row>,
    available_kw: Vec<f64>,
    power_kw: Vec<f64>,
}

impl Block {
    /// The block's lines, `n` turbines each.
    fn format(&self, n: usize) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.rows.len() * (600 + 40 * n));
        let mut lines = LineFormatter::default();
        for (k, r) in self.rows.iter().enumerate() {
            let t = k * n..(k + 1) * n;
            lines.line(
                &mut out,
                r,
                self.available_kw.get(t.clone()).unwrap_or(&[]),
                self.power_kw.get(t).unwrap_or(&[]),
            );
        }
        out
    }
}

/// The blocks of one trace between its run and its file.
struct Blocks {
    state: std::sync::Mutex<BlockState>,
    /// Signalled when a block is written.
    written: std::sync::Condvar,
    path: PathBuf,
    n_turbines: usize,
}

#[derive(Default)]
struct BlockState {
    /// The file, until committed or abandoned.
    file: Option<AtomicFile>,
    /// Blocks not yet taken for formatting, with their numbers.
    queue: std::collections::VecDeque<(u64, Block)>,
    /// Blocks formatted but waiting for an earlier one.
    ready: std::collections::BTreeMap<u64, Vec<u8>>,
    /// Blocks being formatted.
    formatting: usize,
    /// Whether a task of the pool is working through the queue (one at most: it takes the
    /// blocks one after another, so none is left queued on the pool after the last block).
    task: bool,
    /// The next block number to submit, and to write.
    submitted: u64,
    next_write: u64,
    /// The first write error.
    error: Option<Error>,
}

impl Blocks {
    fn lock(&self) -> std::sync::MutexGuard<'_, BlockState> {
        self.state.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Formats the oldest block waiting, if any, and writes what is then in order; whether it
    /// found one. The pool's task (`task`) that finds none ends, under the same lock as the
    /// submit that would otherwise count on it.
    fn work_one(&self, task: bool) -> bool {
        let (id, block) = {
            let mut st = self.lock();
            let Some(b) = st.queue.pop_front() else {
                if task {
                    st.task = false;
                }
                return false;
            };
            st.formatting += 1;
            b
        };
        let bytes = block.format(self.n_turbines);
        drop(block);
        let mut st = self.lock();
        st.formatting -= 1;
        st.ready.insert(id, bytes);
        while let Some(bytes) = {
            let next = st.next_write;
            st.ready.remove(&next)
        } {
            st.next_write += 1;
            if st.error.is_none()
                && let Some(f) = st.file.as_mut()
                && let Err(e) = f.write_all(&bytes)
            {
                st.error = Some(Error::io(&self.path, &e));
            }
        }
        drop(st);
        self.written.notify_all();
        true
    }
}

impl CsvTraceWriter {
    /// A writer to `path`; `per_turbine` adds the turbine columns.
    pub fn new(path: &Path, per_turbine: bool) -> Self {
        CsvTraceWriter {
            path: path.to_path_buf(),
            per_turbine,
            n_turbines: 0,
            block: Block::default(),
            shared: None,
        }
    }

    /// Opens the file and writes the header, for `n_turbines` turbine column pairs.
    fn start(&mut self, n_turbines: usize) -> Result<()> {
        self.n_turbines = n_turbines;
        let mut f = AtomicFile::create(&self.path)?;
        writeln!(f, "{}", header(self.n_turbines)).map_err(|e| Error::io(&self.path, &e))?;
        self.shared = Some(std::sync::Arc::new(Blocks {
            state: std::sync::Mutex::new(BlockState {
                file: Some(f),
                ..Default::default()
            }),
            written: std::sync::Condvar::new(),
            path: self.path.clone(),
            n_turbines: self.n_turbines,
        }));
        Ok(())
    }

    /// Adds a row and its turbines' values (ignored without turbine columns).
    fn push(&mut self, row: &Row, available_kw: &[f64], power_kw: &[f64]) -> Result<()> {
        self.block.rows.push(*row);
        if self.n_turbines > 0 {
            self.block.available_kw.extend_from_slice(available_kw);
            self.block.power_kw.extend_from_slice(power_kw);
        }
        if self.block.rows.len() >= BLOCK_ROWS {
            self.submit()?;
        }
        Ok(())
    }

    /// Hands the gathered block on: to the pool, or formatted here when enough wait.
    fn submit(&mut self) -> Result<()> {
        let shared = self
            .shared
            .as_ref()
            .ok_or_else(|| Error::internal("trace writer not started"))?;
        let block = std::mem::take(&mut self.block);
        let pending = {
            let mut st = shared.lock();
            // The error stays: the file is never committed after one.
            if let Some(e) = &st.error {
                return Err(e.clone());
            }
            let id = st.submitted;
            st.submitted += 1;
            st.queue.push_back((id, block));
            st.submitted - st.next_write
        };
        if usize::try_from(pending).unwrap_or(usize::MAX) > MAX_PENDING_BLOCKS {
            shared.work_one(false);
        } else if !std::mem::replace(&mut shared.lock().task, true) {
            let s = shared.clone();
            rayon::spawn(move || while s.work_one(true) {});
        }
        Ok(())
    }
}

impl Observer for CsvTraceWriter {
    fn on_start(&mut self, info: &RunInfo) -> Result<()> {
        self.start(if self.per_turbine { info.n_turbines } else { 0 })
    }

    fn on_step(&mut self, row: &Row, plant: &Plant) -> Result<()> {
        match plant.wind.as_ref() {
            Some(w) if self.n_turbines > 0 => {
                self.push(row, w.turbine_available_kw(), w.turbine_power_kw())
            }
            _ => self.push(row, &[], &[]),
        }
    }

    /// Formats what is left and commits the file ([`FileObserver::finish_synced`], then the
    /// rename).
    fn on_finish(&mut self) -> Result<()> {
        self.finish_in_place()
    }
}

impl FileObserver for CsvTraceWriter {
    /// Formats what is left (helping the pool rather than waiting on it, so a thread of the
    /// pool can finish here too), waits for the blocks other threads are formatting, and
    /// syncs the file.
    fn finish_synced(&mut self) -> Result<Option<crate::files::SyncedFile>> {
        if self.shared.is_none() {
            return Ok(None);
        }
        if !self.block.rows.is_empty() {
            self.submit()?;
        }
        let Some(shared) = self.shared.take() else {
            return Ok(None);
        };
        while shared.work_one(false) {}
        let mut st = shared.lock();
        while st.formatting > 0 || !st.ready.is_empty() {
            st = shared.written.wait(st).unwrap_or_else(|p| p.into_inner());
        }
        // Taken out of the shared state either way: on an error the temporary goes now (not
        // when the pool's task lets go of the blocks), and the commit's fsync holds no lock.
        let file = st.file.take();
        let error = st.error.take();
        drop(st);
        if let Some(e) = error {
            drop(file);
            return Err(e);
        }
        match file {
            Some(f) => f.sync().map(Some),
            None => Err(Error::internal("trace file committed twice")),
        }
    }
}

impl Drop for CsvTraceWriter {
    /// A run that failed or was dropped unfinished: the blocks still waiting are discarded and
    /// the temporary removed now, not when the last thread holding the blocks lets go.
    fn drop(&mut self) {
        if let Some(shared) = self.shared.take() {
            let mut st = shared.lock();
            st.queue.clear();
            st.file = None;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::super::schema::CsvText;
    use super::{BLOCK_ROWS, CsvTraceWriter, MAX_PENDING_BLOCKS, TraceBuffer};
    use crate::sim::{Observer, Row};

    #[test]
    fn a_trace_written_in_blocks_by_the_pool_is_the_trace_one_formatter_writes() {
        // Far more blocks than may wait, a partial last block, two turbines whose values
        // repeat (above, left and two left) and change: formatted out of order by the pool
        // and by this thread, the file must be the bytes of one pass over the rows.
        let dir = tempfile::tempdir().unwrap();
        let n = (MAX_PENDING_BLOCKS + 20) * BLOCK_ROWS + 517;
        let mut want = TraceBuffer::new(true);
        want.n_turbines = 2;
        let mut w = CsvTraceWriter::new(&dir.path().join("blocks.csv"), true);
        w.start(2).unwrap();
        for k in 0..n {
            let mut r = Row {
                k,
                t_s: k as f64 * 0.03,
                ..Default::default()
            };
            r.plant.soc = 0.5 + (k / 7) as f64 * 1e-7;
            r.demand_kw = (k % 11) as f64 * 1234.5678;
            let a = [(k / 3) as f64 * 0.1, (k / 3) as f64 * 0.1];
            let p = [a[0].min(5.0), (k % 5) as f64];
            want.rows.push(r);
            want.turbine_available_kw.extend_from_slice(&a);
            want.turbine_kw.extend_from_slice(&p);
            w.push(&r, &a, &p).unwrap();
        }
        w.on_finish().unwrap();
        want.write_csv(&dir.path().join("one.csv")).unwrap();
        let got = std::fs::read(dir.path().join("blocks.csv")).unwrap();
        let one = std::fs::read(dir.path().join("one.csv")).unwrap();
        assert_eq!(got.iter().filter(|&&b| b == b'\n').count(), n + 1);
        assert!(got == one, "the block writer's file differs");
        // Nothing but the two files is left.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
    }

    #[test]
    fn a_block_writer_dropped_unfinished_leaves_no_file() {
        let dir = tempfile::tempdir().unwrap();
        let mut w = CsvTraceWriter::new(&dir.path().join("t.csv"), false);
        w.start(0).unwrap();
        for k in 0..5 * BLOCK_ROWS {
            let r = Row {
                k,
                ..Default::default()
            };
            w.push(&r, &[], &[]).unwrap();
        }
        drop(w);
        // Blocks still queued on the pool may run after the drop: they find no file.
        std::thread::sleep(std::time::Duration::from_millis(50));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn free_text_with_commas_stays_one_field() {
        let line = format!(
            "a,{},{},{},b\n",
            CsvText("deficit, battery empty"),
            CsvText("plain"),
            CsvText("say \"hi\"")
        );
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(line.as_bytes());
        let rec = rdr.records().next().unwrap().unwrap();
        assert_eq!(rec.len(), 5);
        assert_eq!(&rec[1], "deficit, battery empty");
        assert_eq!(&rec[2], "plain");
        assert_eq!(&rec[3], "say \"hi\"");
    }
}
