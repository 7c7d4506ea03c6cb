//! Reading input files, from disk or from the copies embedded in the binary, and writing
//! output files atomically.
//!
//! The built-in default scenario must run from any working directory, so its TOML and the data
//! files it names are compiled into the binary. Their paths start with [`BUILTIN_ROOT`]; every
//! reader goes through [`read_to_string`] or [`read_document`], which serve those paths from
//! memory and read everything else with a size cap (so `/dev/zero` or a runaway file is an
//! error, not an exhausted machine).
//!
//! Writers go through [`AtomicFile`]: a uniquely named temporary beside the destination
//! (`.<name>.<pid>.<random>.tmp`), renamed over it when complete. Temporaries are removed when a
//! write fails, when the process is interrupted (SIGINT, SIGTERM: [`install_signal_cleanup`]),
//! and — for a process that was killed outright — by the next writer into the same directory,
//! which removes temporaries whose process no longer exists. Concurrent writers of one output
//! folder never share a temporary, and each file appears whole (the last rename wins). A
//! destination that exists but is not a regular file (a symlink, FIFO or device) is never
//! replaced.

use crate::error::{Error, ErrorKind, Result};
use std::collections::HashSet;
use std::io::{Read, Write};
use std::path::{Component, Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

/// Path prefix of files embedded in the binary.
pub const BUILTIN_ROOT: &str = "<builtin>";

/// Largest document (scenario, sweep, system, observation, state, report metadata), bytes.
pub const DOCUMENT_MAX_BYTES: u64 = 4 << 20;
/// Default largest data file (CSV inputs, traces read back), bytes; `--allow-large` raises it.
pub const DATA_MAX_BYTES_DEFAULT: u64 = 256 << 20;
/// Largest data file with `--allow-large`, bytes.
pub const DATA_MAX_BYTES_LARGE: u64 = 16 << 30;

static DATA_MAX_BYTES: AtomicU64 = AtomicU64::new(DATA_MAX_BYTES_DEFAULT);

/// Sets the data-file cap of this process (the CLI's `--allow-large`).
pub fn set_data_cap(bytes: u64) {
    DATA_MAX_BYTES.store(bytes, Ordering::Relaxed);
}

/// The data-file cap of this process, bytes.
pub fn data_cap() -> u64 {
    DATA_MAX_BYTES.load(Ordering::Relaxed)
}

/// Scenario files and the data they need, embedded for the built-in scenarios.
const EMBEDDED: &[(&str, &str)] = &[
    (
        "scenarios/paper_charging.toml",
        include_str!("../scenarios/paper_charging.toml"),
    ),
    (
        "scenarios/data/turbines/nrel_5MW.csv",
        include_str!("../scenarios/data/turbines/nrel_5MW.csv"),
    ),
    (
        "scenarios/data/solar/Flatirons_solar_data_sunset_1min.csv",
        include_str!("../scenarios/data/solar/Flatirons_solar_data_sunset_1min.csv"),
    ),
];

/// The embedded path of a repository-relative path such as `scenarios/x.toml`.
pub fn builtin_path(rel: &str) -> PathBuf {
    Path::new(BUILTIN_ROOT).join(rel)
}

fn embedded(path: &Path) -> Option<&'static str> {
    let rel = path.strip_prefix(BUILTIN_ROOT).ok()?;
    // Normalise `a/./b` and `a/x/../b` so relative references inside embedded scenarios work.
    let mut parts: Vec<&str> = Vec::new();
    for c in rel.components() {
        match c {
            Component::Normal(s) => parts.push(s.to_str()?),
            Component::ParentDir => {
                parts.pop()?;
            }
            _ => {}
        }
    }
    let key = parts.join("/");
    EMBEDDED.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
}

/// Reads at most `cap` bytes of text from `path`; an error naming the file when it is longer,
/// a directory, or not UTF-8.
/// Why `path` cannot be read as an input file (missing, a directory, a FIFO, socket or
/// device), or `None` when it is a regular file (or a link to one, or an embedded file): for
/// the document that names it to report at its own key and line.
pub fn not_a_file(path: &Path) -> Option<String> {
    if path.starts_with(BUILTIN_ROOT) {
        return embedded(path)
            .is_none()
            .then(|| format!("no embedded file {}", path.display()));
    }
    match std::fs::metadata(path) {
        Err(_) => Some(format!("no file {}", path.display())),
        Ok(m) if m.is_dir() => Some(format!("{} is a directory, not a file", path.display())),
        Ok(m) if !m.is_file() => Some(format!(
            "{} is not a regular file (a FIFO, socket or device)",
            path.display()
        )),
        Ok(_) => None,
    }
}

fn read_capped(path: &Path, cap: u64, raise: &str) -> Result<String> {
    if path.starts_with(BUILTIN_ROOT) {
        return embedded(path)
            .map(str::to_string)
            .ok_or_else(|| Error::new(ErrorKind::Io, "no such embedded file").in_file(path));
    }
    // Only regular files (or links to them) are read: opening a FIFO blocks until a writer
    // comes, and a device such as /dev/zero never ends.
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, &e))?;
    if meta.is_dir() {
        return Err(Error::new(ErrorKind::Io, "is a directory, not a file").in_file(path));
    }
    if !meta.is_file() {
        return Err(Error::new(
            ErrorKind::Io,
            "is not a regular file (a FIFO, socket or device); inputs are read from files",
        )
        .in_file(path));
    }
    let f = std::fs::File::open(path).map_err(|e| Error::io(path, &e))?;
    let too_long = || {
        Error::new(
            ErrorKind::InvalidValue,
            format!("is longer than the cap of {cap} bytes{raise}"),
        )
        .in_file(path)
    };
    // The length is checked before reading, and the read itself is capped (the file may grow).
    if meta.len() > cap {
        return Err(too_long());
    }
    let mut bytes = Vec::new();
    f.take(cap.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(|e| Error::io(path, &e))?;
    if u64::try_from(bytes.len()).map_or(true, |l| l > cap) {
        return Err(too_long());
    }
    String::from_utf8(bytes).map_err(|e| {
        Error::new(
            ErrorKind::InvalidValue,
            format!(
                "is not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
        .in_file(path)
    })
}

/// Reads a whole data file (CSV inputs, traces), capped at [`data_cap`] bytes.
pub fn read_to_string(path: &Path) -> Result<String> {
    read_capped(
        path,
        data_cap(),
        " (`--allow-large` raises it for data files)",
    )
}

/// Reads a document (TOML or JSON), capped at [`DOCUMENT_MAX_BYTES`].
pub fn read_document(path: &Path) -> Result<String> {
    read_capped(path, DOCUMENT_MAX_BYTES, " for a document")
}

/// `root` joined with `parts`, each a single plain path component (no separator, not `.` or
/// `..`, not empty), and checked not to pass through a symbolic link below `root`: the path
/// every output under `--out` is built with, so nothing is written outside it.
pub fn under(root: &Path, parts: &[&str]) -> Result<PathBuf> {
    let mut p = root.to_path_buf();
    for part in parts {
        let mut comps = Path::new(part).components();
        let plain = matches!(comps.next(), Some(Component::Normal(_))) && comps.next().is_none();
        if !plain || part.contains(['/', '\\', '\0']) {
            return Err(Error::invalid(
                "name",
                format!("{part:?} cannot be a file name under {}", root.display()),
            ));
        }
        p.push(part);
        if let Ok(m) = std::fs::symlink_metadata(&p)
            && m.file_type().is_symlink()
        {
            return Err(Error::new(
                ErrorKind::Io,
                "is a symbolic link; outputs are not written through links",
            )
            .in_file(&p));
        }
    }
    Ok(p)
}

/// The folders this process may write under (the CLI registers `--out`, `--baselines`, the
/// folder of `hwb plant --out FILE`); empty = unconfined (the library used directly).
static OUTPUT_ROOTS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// An absolute, lexically normalized form of `p` (`.` and `..` resolved without following
/// links), so that a path's place under a root can be decided from its components.
fn absolute(p: &Path) -> PathBuf {
    let joined = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// Confines writes to folders under `root` (and any other root registered) while the returned
/// guard lives: a destination elsewhere, or reached through a symbolic link below its root, is
/// refused. The guard removes its root when dropped, so a library caller's roots (the Python
/// `compare`, once per call) do not accumulate; the CLI keeps its roots for the process
/// ([`OutputRoot::for_process`]).
pub fn confine_outputs_to(root: &Path) -> OutputRoot {
    register(&OUTPUT_ROOTS, root)
}

/// `root` added to `roots`, with the guard that takes it out again.
fn register(roots: &'static Mutex<Vec<PathBuf>>, root: &Path) -> OutputRoot {
    let root = absolute(root);
    let mut g = roots.lock().unwrap_or_else(|p| p.into_inner());
    g.push(root.clone());
    OutputRoot {
        roots,
        root: Some(root),
    }
}

/// A registered output root ([`confine_outputs_to`]); dropping it unregisters the root.
#[must_use = "the root is unregistered when the guard is dropped"]
#[derive(Debug)]
pub struct OutputRoot {
    roots: &'static Mutex<Vec<PathBuf>>,
    root: Option<PathBuf>,
}

impl OutputRoot {
    /// Keeps the root registered until the process ends (the CLI: one command per process).
    pub fn for_process(mut self) {
        self.root = None;
    }
}

impl Drop for OutputRoot {
    fn drop(&mut self) {
        if let Some(root) = self.root.take() {
            let mut g = self.roots.lock().unwrap_or_else(|p| p.into_inner());
            if let Some(i) = g.iter().position(|r| *r == root) {
                g.remove(i);
            }
        }
    }
}

/// Refuses `dest` when outputs are confined and it is not under a root, or when a folder
/// between its root and it is a symbolic link (which would carry the write elsewhere).
fn require_confined(dest: &Path) -> Result<()> {
    let roots = OUTPUT_ROOTS
        .lock()
        .unwrap_or_else(|p| p.into_inner())
        .clone();
    if roots.is_empty() {
        return Ok(());
    }
    let d = absolute(dest);
    let Some(root) = roots
        .iter()
        .filter(|r| d.starts_with(r))
        .max_by_key(|r| r.components().count())
    else {
        return Err(Error::new(
            ErrorKind::Io,
            "is outside the output folder (--out); refusing to write it",
        )
        .in_file(dest));
    };
    let mut p = root.clone();
    let rel = d.strip_prefix(root).unwrap_or(Path::new(""));
    let n = rel.components().count();
    for (i, c) in rel.components().enumerate() {
        p.push(c);
        if i + 1 == n {
            break; // the file itself: checked by `require_replaceable`
        }
        if let Ok(m) = std::fs::symlink_metadata(&p)
            && m.file_type().is_symlink()
        {
            return Err(Error::new(
                ErrorKind::Io,
                "is a symbolic link inside the output folder; outputs are not written through links",
            )
            .in_file(&p));
        }
    }
    Ok(())
}

/// Refuses to replace `dest` when it exists and is not a regular file.
fn require_replaceable(dest: &Path) -> Result<()> {
    match std::fs::symlink_metadata(dest) {
        Ok(m) if !m.file_type().is_file() => {
            let what = if m.file_type().is_symlink() {
                "a symbolic link"
            } else if m.is_dir() {
                "a directory"
            } else {
                "not a regular file (a FIFO, socket or device)"
            };
            Err(Error::new(
                ErrorKind::Io,
                format!("exists and is {what}; refusing to replace it"),
            )
            .in_file(dest))
        }
        _ => Ok(()),
    }
}

/// Temporaries of this process not yet renamed or removed (for the signal handler).
static LIVE_TEMPS: Mutex<Option<HashSet<PathBuf>>> = Mutex::new(None);
/// Directories already swept of dead processes' temporaries.
static SWEPT: Mutex<Option<HashSet<PathBuf>>> = Mutex::new(None);

fn live(f: impl FnOnce(&mut HashSet<PathBuf>)) {
    let mut g = LIVE_TEMPS.lock().unwrap_or_else(|p| p.into_inner());
    f(g.get_or_insert_with(HashSet::new));
}

/// Removes every temporary this process has open and exits with 130 on SIGINT or SIGTERM, so
/// an interrupted run leaves no `.tmp` file behind. Called once by the CLI.
pub fn install_signal_cleanup() {
    let _ = ctrlc::set_handler(|| {
        // The lock is held to the exit: other threads go on running meanwhile, and one that
        // creates a temporary (under the same lock) would otherwise leave it behind.
        let mut g = LIVE_TEMPS.lock().unwrap_or_else(|p| p.into_inner());
        if remove_all(g.get_or_insert_with(HashSet::new)) {
            eprintln!(
                "interrupted: temporaries removed, nothing half-written left behind; files \
                 already put in place stay, so the report may mix this run's and an earlier \
                 one's: run it again for a consistent report"
            );
        } else {
            eprintln!("interrupted: the temporaries named above could not be removed");
        }
        std::process::exit(130);
    });
}

/// Removes the temporaries of this process (what the signal handler does).
pub fn remove_live_temporaries() {
    live(|s| {
        remove_all(s);
    });
}

/// Removes the temporaries of `live` and forgets them; whether all went (each one that could
/// not be removed is named on stderr).
fn remove_all(live: &mut HashSet<PathBuf>) -> bool {
    let mut all = true;
    for p in live.drain() {
        if let Err(e) = std::fs::remove_file(&p)
            && e.kind() != std::io::ErrorKind::NotFound
        {
            warn_left(&p, e.kind());
            all = false;
        }
    }
    all
}

/// Names on stderr a temporary that could not be removed (never panics: stderr may be a closed
/// pipe, and this runs in drops).
fn warn_left(path: &Path, kind: std::io::ErrorKind) {
    use std::io::Write as _;
    let _ = writeln!(
        std::io::stderr(),
        "warning: could not remove the temporary {}: {} (delete it by hand)",
        path.display(),
        std::io::Error::from(kind)
    );
}

/// The process id in a temporary's name `.<name>.<pid>.<random>.tmp` (or `.tmp.png`, what
/// figures' temporaries ended in while plotters encoded them from the file's extension).
fn temp_pid(name: &str) -> Option<u32> {
    let rest = name.strip_prefix('.')?;
    let stem = rest
        .strip_suffix(".tmp")
        .or_else(|| rest.strip_suffix(".tmp.png"))?;
    let mut parts = stem.rsplitn(3, '.');
    let _random = parts.next()?;
    parts.next()?.parse().ok()
}

/// Removes, once per directory and process, temporaries left by processes that no longer
/// exist (a run killed with SIGKILL cannot clean up after itself). Only where `/proc` tells.
fn sweep_dead_temporaries(dir: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    {
        let mut g = SWEPT.lock().unwrap_or_else(|p| p.into_inner());
        if !g.get_or_insert_with(HashSet::new).insert(dir.to_path_buf()) {
            return;
        }
    }
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name();
        let Some(pid) = name.to_str().and_then(temp_pid) else {
            continue;
        };
        let regular = e.file_type().is_ok_and(|t| t.is_file());
        if regular && pid != std::process::id() && !Path::new(&format!("/proc/{pid}")).exists() {
            let _ = std::fs::remove_file(e.path());
        }
    }
}

/// A uniquely named temporary beside `dest` (its directory created), registered for cleanup.
pub struct TempBeside {
    path: Option<tempfile::TempPath>,
    file: Option<std::fs::File>,
}

impl TempBeside {
    /// Creates the temporary for `dest`; `suffix` ends its name (`.tmp`).
    pub fn new(dest: &Path, suffix: &str) -> Result<Self> {
        require_confined(dest)?;
        require_replaceable(dest)?;
        let dir = match dest.parent().filter(|d| !d.as_os_str().is_empty()) {
            Some(d) => d.to_path_buf(),
            None => PathBuf::from("."),
        };
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, &e))?;
        sweep_dead_temporaries(&dir);
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        // Mode 0666 before the umask, as any file the shell would create (a temporary's usual
        // 0600 would leak into the output); an existing destination keeps its own mode.
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(dest).map_or(0o666, |m| m.permissions().mode() & 0o7777);
        // Created and registered under the live set's lock: the signal handler takes it too, so
        // an interrupt either finds the temporary registered or stops the process before it
        // exists (a file created between the handler's sweep and its exit was left behind).
        let (file, path) = {
            let mut g = LIVE_TEMPS.lock().unwrap_or_else(|p| p.into_inner());
            let (file, path) = tempfile::Builder::new()
                .prefix(&format!(".{name}.{}.", std::process::id()))
                .suffix(suffix)
                .rand_bytes(8)
                .permissions(std::fs::Permissions::from_mode(mode))
                .tempfile_in(&dir)
                .map_err(|e| Error::io(&dir, &e))?
                .into_parts();
            g.get_or_insert_with(HashSet::new)
                .insert(path.to_path_buf());
            (file, path)
        };
        if std::fs::metadata(dest).is_ok() {
            // The umask applied at creation; an existing file's mode is restored exactly.
            let _ = file.set_permissions(std::fs::Permissions::from_mode(mode));
        }
        Ok(TempBeside {
            path: Some(path),
            file: Some(file),
        })
    }

    /// The temporary's path.
    pub fn path(&self) -> &Path {
        self.path.as_deref().unwrap_or(Path::new(""))
    }

    /// The open file (once).
    fn take_file(&mut self) -> Option<std::fs::File> {
        self.file.take()
    }

    /// Renames the temporary to `dest` (refusing a destination that is not a regular file).
    pub fn persist(mut self, dest: &Path) -> Result<()> {
        require_replaceable(dest)?;
        let Some(p) = self.path.take() else {
            return Err(Error::internal("temporary persisted twice"));
        };
        let key = p.to_path_buf();
        match p.persist(dest) {
            Ok(_) => {
                live(|s| {
                    s.remove(&key);
                });
                Ok(())
            }
            Err(e) => {
                // Back in `self`, whose drop at the return removes it (or names it when it
                // cannot: the folder made read-only during the run fails the rename first).
                self.path = Some(e.path);
                Err(Error::io(dest, &e.error))
            }
        }
    }
}

impl Drop for TempBeside {
    /// Removes the temporary; one that cannot be removed (its folder made read-only while the
    /// run went on) is named on stderr rather than left behind in silence.
    fn drop(&mut self) {
        if let Some(p) = self.path.take() {
            let key = p.to_path_buf();
            if let Err(e) = p.close()
                && e.kind() != std::io::ErrorKind::NotFound
            {
                warn_left(&key, e.kind());
            }
            live(|s| {
                s.remove(&key);
            });
        }
    }
}

/// Writes `bytes` to `path` atomically: into a temporary file beside it, then renamed over it,
/// so a failed or interrupted run never leaves a truncated file that looks complete.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let mut w = AtomicFile::create(path)?;
    w.write_all(bytes).map_err(|e| Error::io(path, &e))?;
    w.commit()
}

/// A file being written under a temporary name; [`AtomicFile::commit`] renames it into place,
/// dropping it without commit removes the temporary.
pub struct AtomicFile {
    tmp: TempBeside,
    dest: PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
    /// Bytes handed to the file so far, how many of them were already sent to the disk, and
    /// how many of those had their cache let go.
    written: u64,
    sent: u64,
    dropped: u64,
}

/// Bytes a file gathers before its writeback is started ([`Hint::Writeback`]).
const WRITEBACK_CHUNK: u64 = 8 << 20;

/// What [`hint`] tells the kernel about a range of a file being written.
#[derive(Debug, Clone, Copy)]
enum Hint {
    /// Start writing the range to the disk without waiting for it (it can block briefly when
    /// the device's queue is full), so a large file's final fsync (in [`AtomicFile::sync`])
    /// waits only for its tail rather than for the whole file: five day-long traces spent
    /// 0.5 s in fsync after the runs ended.
    Writeback,
    /// The range (to the end when its length is 0) will not be read again: the pages of it
    /// already on the disk are let go now (those still being written stay, until the call
    /// after the fsync). Why: a written file's cache is otherwise torn down when the file is
    /// next replaced, inside the rename, at ~0.5 ms a megabyte: 0.1–0.3 s at the end of a
    /// `compare` that replaces five day-long traces, while here it is done a chunk at a time
    /// as the run computes.
    DropCache,
}

/// Gives the kernel `what` for the `len` bytes of `f` from `offset`. A hint only: an error
/// here shows again at the fsync, which is checked.
#[cfg(target_os = "linux")]
fn hint(f: &std::fs::File, offset: u64, len: u64, what: Hint) {
    use std::os::fd::AsRawFd;
    let (Ok(offset), Ok(len)) = (
        libc::off64_t::try_from(offset),
        libc::off64_t::try_from(len),
    ) else {
        return;
    };
    // SAFETY: the descriptor belongs to `f`, borrowed and open for the call; neither call reads
    // memory of this process.
    unsafe {
        match what {
            Hint::Writeback => {
                libc::sync_file_range(f.as_raw_fd(), offset, len, libc::SYNC_FILE_RANGE_WRITE);
            }
            Hint::DropCache => {
                libc::posix_fadvise(f.as_raw_fd(), offset, len, libc::POSIX_FADV_DONTNEED);
            }
        }
    }
}

/// Elsewhere the final fsync writes the whole file, and the cache is the system's business.
#[cfg(not(target_os = "linux"))]
fn hint(_f: &std::fs::File, _offset: u64, _len: u64, _what: Hint) {}

impl AtomicFile {
    /// Creates the temporary file (and the destination's directory).
    pub fn create(dest: &Path) -> Result<Self> {
        let mut tmp = TempBeside::new(dest, ".tmp")?;
        let f = tmp
            .take_file()
            .ok_or_else(|| Error::internal("temporary without a file"))?;
        Ok(AtomicFile {
            tmp,
            dest: dest.to_path_buf(),
            file: Some(std::io::BufWriter::with_capacity(1 << 16, f)),
            written: 0,
            sent: 0,
            dropped: 0,
        })
    }

    /// Flushes, syncs and renames the temporary file to its destination.
    pub fn commit(self) -> Result<()> {
        self.sync()?.persist()
    }

    /// Flushes and syncs the temporary file, leaving it under its temporary name: the slow
    /// half of [`Self::commit`] (the fsync waits on the disk), which a caller can run early and
    /// rename later (a run's trace is synced when the run ends, and renamed only if every run
    /// of its group finished).
    pub fn sync(mut self) -> Result<SyncedFile> {
        let f = self
            .file
            .take()
            .ok_or_else(|| Error::internal("AtomicFile committed twice"))?;
        let f = f
            .into_inner()
            .map_err(|e| Error::io(&self.dest, e.error()))?;
        f.sync_all().map_err(|e| Error::io(&self.dest, &e))?;
        if self.sent > 0 {
            // A large file (its writeback was started early): all of it is clean now, the
            // pages an earlier hint found still being written included.
            hint(&f, 0, 0, Hint::DropCache);
        }
        drop(f);
        let AtomicFile { tmp, dest, .. } = self;
        Ok(SyncedFile { tmp, dest })
    }
}

/// A whole, synced temporary waiting to be renamed into place ([`AtomicFile::sync`]); dropped
/// without [`SyncedFile::persist`], the temporary is removed.
pub struct SyncedFile {
    tmp: TempBeside,
    dest: PathBuf,
}

impl SyncedFile {
    /// Renames the temporary to its destination.
    pub fn persist(self) -> Result<()> {
        self.tmp.persist(&self.dest)
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let Some(f) = self.file.as_mut() else {
            return Err(std::io::Error::other("file already committed"));
        };
        let n = f.write(buf)?;
        self.written += n as u64;
        // What the buffer has passed to the file (the rest is still in the buffer).
        let in_file = self.written - f.buffer().len() as u64;
        if in_file - self.sent >= WRITEBACK_CHUNK {
            // The chunk sent last time has had a chunk's writing to reach the disk. (Only a
            // range that is not empty: a length of 0 would mean the whole file.)
            if self.sent > self.dropped {
                hint(
                    f.get_ref(),
                    self.dropped,
                    self.sent - self.dropped,
                    Hint::DropCache,
                );
            }
            self.dropped = self.sent;
            hint(f.get_ref(), self.sent, in_file - self.sent, Hint::Writeback);
            self.sent = in_file;
        }
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self.file.as_mut() {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_output_root_goes_with_its_guard() {
        // A registry of the test's own: registering in the process's would confine the other
        // tests' writes while it runs.
        static ROOTS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
        let count = || ROOTS.lock().unwrap().len();
        for _ in 0..3 {
            let _a = register(&ROOTS, Path::new("/tmp/hwb_guard_a"));
            let b = register(&ROOTS, Path::new("/tmp/hwb_guard_a"));
            assert_eq!(count(), 2);
            drop(b);
            // The same root registered twice stays until its last guard goes.
            assert_eq!(count(), 1);
        }
        assert_eq!(count(), 0, "roots accumulated");
        register(&ROOTS, Path::new("/tmp/hwb_guard_b")).for_process();
        assert_eq!(count(), 1, "a process root stays");
    }

    #[test]
    fn embedded_files_resolve_with_dot_dot() {
        let p = builtin_path("scenarios/./data/../data/turbines/nrel_5MW.csv");
        assert!(read_to_string(&p).unwrap().starts_with("wind_speed_mps"));
        let e = read_to_string(&builtin_path("scenarios/nope.csv")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Io);
    }

    /// A temporary that cannot be removed (here a directory with a file in it stands where it
    /// was) is named and forgotten, not a panic: the drop goes on, the interrupt handler then
    /// has nothing left to try.
    #[test]
    fn a_temporary_that_cannot_be_removed_is_forgotten_without_a_panic() {
        let dir = tempfile::tempdir().unwrap();
        let dest = dir.path().join("out.csv");
        let t = TempBeside::new(&dest, ".tmp").unwrap();
        let tmp = t.path().to_path_buf();
        std::fs::remove_file(&tmp).unwrap();
        std::fs::create_dir(&tmp).unwrap();
        std::fs::write(tmp.join("x"), b"x").unwrap();
        drop(t);
        assert!(tmp.is_dir(), "the stand-in is still there");
        let held = LIVE_TEMPS
            .lock()
            .map(|g| g.as_ref().is_some_and(|s| s.contains(&tmp)))
            .unwrap_or(false);
        assert!(!held, "the temporary is no longer registered");
        std::fs::remove_dir_all(&tmp).unwrap();
    }

    #[test]
    fn atomic_write_leaves_no_temporary() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.txt");
        write_atomic(&p, b"hello").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "hello");
        {
            let mut w = AtomicFile::create(&p).unwrap();
            w.write_all(b"half").unwrap();
            // dropped without commit: the old file stays, the temporary goes
        }
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "hello");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn outputs_get_the_usual_mode() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.txt");
        write_atomic(&p, b"x").unwrap();
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        // 0666 masked by whatever umask the test runs under: at least the owner's rw, and not
        // the temporary's 0600 unless the umask says so.
        assert_eq!(mode & 0o600, 0o600);
        std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o640)).unwrap();
        write_atomic(&p, b"y").unwrap();
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o640, "an existing file keeps its mode");
    }

    #[test]
    fn temporaries_are_unique_and_name_their_process() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        let a = TempBeside::new(&p, ".tmp").unwrap();
        let b = TempBeside::new(&p, ".tmp").unwrap();
        assert_ne!(a.path(), b.path());
        let name = a.path().file_name().unwrap().to_str().unwrap().to_string();
        assert_eq!(temp_pid(&name), Some(std::process::id()));
        drop((a, b));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0);
    }

    #[test]
    fn a_dead_process_temporary_is_swept() {
        let dir = tempfile::tempdir().unwrap();
        // No process has this id (beyond the kernel's pid_max).
        let stale = dir.path().join(".a.csv.4194399999.AbCdEfGh.tmp");
        std::fs::write(&stale, "half").unwrap();
        write_atomic(&dir.path().join("b.csv"), b"x").unwrap();
        assert!(!stale.exists() || !Path::new("/proc/self").exists());
    }

    #[test]
    fn non_regular_destinations_are_not_replaced() {
        let dir = tempfile::tempdir().unwrap();
        let target = dir.path().join("target.txt");
        std::fs::write(&target, "keep").unwrap();
        let link = dir.path().join("link.txt");
        std::os::unix::fs::symlink(&target, &link).unwrap();
        let e = write_atomic(&link, b"x").unwrap_err();
        assert!(e.message.contains("symbolic link"), "{e}");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
        let sub = dir.path().join("sub");
        std::fs::create_dir(&sub).unwrap();
        assert!(write_atomic(&sub, b"x").is_err());
        assert!(sub.is_dir());
    }

    #[test]
    fn reads_are_capped() {
        let e = read_document(Path::new("/dev/zero")).unwrap_err();
        assert!(e.message.contains("not a regular file"), "{e}");
        let dir = tempfile::tempdir().unwrap();
        let e = read_to_string(dir.path()).unwrap_err();
        assert!(e.message.contains("directory"), "{e}");
    }

    #[test]
    fn outputs_stay_under_the_root() {
        let dir = tempfile::tempdir().unwrap();
        assert!(under(dir.path(), &["a", "b.csv"]).is_ok());
        for bad in ["..", ".", "/tmp/x", "../x", "a/b", ""] {
            assert!(under(dir.path(), &[bad]).is_err(), "{bad}");
        }
        std::os::unix::fs::symlink("/tmp", dir.path().join("l")).unwrap();
        assert!(under(dir.path(), &["l", "x"]).is_err());
    }
}
