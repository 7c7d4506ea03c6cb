//! Helpers shared by the integration tests.

use std::path::{Path, PathBuf};

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A file of the bad-input corpus.
pub fn bad(name: &str) -> PathBuf {
    root().join("tests/data/bad").join(name)
}

/// A shipped scenario file.
pub fn scenario(name: &str) -> PathBuf {
    root().join("scenarios").join(format!("{name}.toml"))
}

/// A test's temporary directory, removed with everything in it when dropped (every test run
/// left a few hundred MB of traces behind otherwise, until the disk filled).
pub struct TmpDir(PathBuf);

impl std::ops::Deref for TmpDir {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<Path> for TmpDir {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl AsRef<std::ffi::OsStr> for TmpDir {
    fn as_ref(&self) -> &std::ffi::OsStr {
        self.0.as_os_str()
    }
}

impl Drop for TmpDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A fresh temporary directory for one test.
pub fn tmp_dir(tag: &str) -> TmpDir {
    let d = std::env::temp_dir().join(format!("hwb_it_{tag}_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    TmpDir(d)
}

/// Asserts an error's kind, file, line and field, and that its message names them.
pub fn assert_error(
    e: &hwb::Error,
    kind: hwb::ErrorKind,
    file: &Path,
    line: Option<usize>,
    field: Option<&str>,
) {
    assert_eq!(e.kind, kind, "kind of {e}");
    assert_eq!(e.path.as_deref(), Some(file), "file of {e}");
    assert_eq!(e.line, line, "line of {e}");
    assert_eq!(e.field.as_deref(), field, "field of {e}");
    let text = e.to_string();
    assert!(
        text.contains(&file.display().to_string()),
        "message names the file: {text}"
    );
    if let Some(l) = line {
        assert!(
            text.contains(&format!(":{l}:")),
            "message names the line: {text}"
        );
    }
    if let Some(f) = field {
        assert!(text.contains(f), "message names the field: {text}");
    }
}

/// Runs supervisor `name` of `sc` on `inputs`, its trace kept in memory.
pub fn run_in_memory(
    sc: &hwb::Scenario,
    inputs: &hwb::Inputs,
    name: &str,
) -> hwb::workbench::RunResult {
    hwb::workbench::run_entry(
        sc,
        inputs,
        sc.supervisor(name).unwrap(),
        &hwb::workbench::TraceSink::Memory,
    )
    .unwrap()
}
