//! Reading input files, from disk or from the copies embedded in the binary, and writing
//! output files atomically.
//!
//! The built-in default scenario must run from any working directory, so its TOML and the data
//! files it names are compiled into the binary. Their paths start with [`BUILTIN_ROOT`]; every
//! reader goes through [`read_to_string`], which serves those paths from memory.

use crate::error::{Error, ErrorKind, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Path prefix of files embedded in the binary.
pub const BUILTIN_ROOT: &str = "<builtin>";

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
            std::path::Component::Normal(s) => parts.push(s.to_str()?),
            std::path::Component::ParentDir => {
                parts.pop()?;
            }
            _ => {}
        }
    }
    let key = parts.join("/");
    EMBEDDED.iter().find(|(k, _)| *k == key).map(|(_, v)| *v)
}

/// Reads a whole text file (or its embedded copy), with an error naming the path.
pub fn read_to_string(path: &Path) -> Result<String> {
    if path.starts_with(BUILTIN_ROOT) {
        return embedded(path)
            .map(str::to_string)
            .ok_or_else(|| Error::new(ErrorKind::Io, "no such embedded file").in_file(path));
    }
    std::fs::read_to_string(path).map_err(|e| Error::io(path, &e))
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
    tmp: PathBuf,
    dest: PathBuf,
    file: Option<std::io::BufWriter<std::fs::File>>,
}

impl AtomicFile {
    /// Creates the temporary file (and the destination's directory).
    pub fn create(dest: &Path) -> Result<Self> {
        if let Some(dir) = dest.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| Error::io(dir, &e))?;
        }
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let tmp = dest.with_file_name(format!(".{name}.tmp{}", std::process::id()));
        let f = std::fs::File::create(&tmp).map_err(|e| Error::io(&tmp, &e))?;
        Ok(AtomicFile {
            tmp,
            dest: dest.to_path_buf(),
            file: Some(std::io::BufWriter::with_capacity(1 << 16, f)),
        })
    }

    /// Flushes, syncs and renames the temporary file to its destination.
    pub fn commit(mut self) -> Result<()> {
        let f = self
            .file
            .take()
            .ok_or_else(|| Error::internal("AtomicFile committed twice"))?;
        let f = f
            .into_inner()
            .map_err(|e| Error::io(&self.dest, e.error()))?;
        f.sync_all().map_err(|e| Error::io(&self.dest, &e))?;
        drop(f);
        std::fs::rename(&self.tmp, &self.dest).map_err(|e| Error::io(&self.dest, &e))
    }
}

impl Write for AtomicFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match self.file.as_mut() {
            Some(f) => f.write(buf),
            None => Err(std::io::Error::other("file already committed")),
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        match self.file.as_mut() {
            Some(f) => f.flush(),
            None => Ok(()),
        }
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if self.file.take().is_some() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn embedded_files_resolve_with_dot_dot() {
        let p = builtin_path("scenarios/./data/../data/turbines/nrel_5MW.csv");
        assert!(read_to_string(&p).unwrap().starts_with("wind_speed_mps"));
        let e = read_to_string(&builtin_path("scenarios/nope.csv")).unwrap_err();
        assert_eq!(e.kind, ErrorKind::Io);
    }

    #[test]
    fn atomic_write_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("hwb_atomic_{}", std::process::id()));
        let p = dir.join("x.txt");
        write_atomic(&p, b"hello").unwrap();
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "hello");
        {
            let mut w = AtomicFile::create(&p).unwrap();
            w.write_all(b"half").unwrap();
            // dropped without commit: the old file stays, the temporary goes
        }
        assert_eq!(std::fs::read_to_string(&p).unwrap(), "hello");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
