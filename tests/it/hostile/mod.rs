//! Hostile inputs, by class (`tests/data/bad/hostile/<class>/`): each is refused with one error
//! line naming the file, the line and the field, within 20 s and 2 GB (the CLI runs under
//! `prlimit --as` and a wall-clock limit), and writes nothing — no output, no temporary — outside
//! its `--out`, which stays empty. Then the cases that need a live file system: non-regular
//! destinations, concurrent writers, interrupted and killed runs.

use super::common::root;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Wall-clock limit of one refused command.
const LIMIT: Duration = Duration::from_secs(20);
/// Address-space limit of one refused command, bytes.
const MEMORY: u64 = 2 << 30;

fn hostile(rel: &str) -> PathBuf {
    root().join("tests/data/bad/hostile").join(rel)
}

/// What a command gave.
struct Outcome {
    code: Option<i32>,
    stdout: String,
    stderr: String,
    wall: Duration,
}

/// Runs `hwb args` in `cwd` under the memory limit, killing it past [`LIMIT`].
fn run_limited(cwd: &Path, args: &[String]) -> Outcome {
    let t = Instant::now();
    let mut child = Command::new("prlimit")
        .arg(format!("--as={MEMORY}"))
        .arg("--")
        .arg(env!("CARGO_BIN_EXE_hwb"))
        .args(args)
        .current_dir(cwd)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("prlimit (util-linux) runs the CLI");
    loop {
        if child.try_wait().unwrap().is_some() {
            break;
        }
        if t.elapsed() > LIMIT {
            let _ = child.kill();
            let o = child.wait_with_output().unwrap();
            panic!(
                "hwb {args:?} ran past {LIMIT:?}: {}",
                String::from_utf8_lossy(&o.stderr)
            );
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let o = child.wait_with_output().unwrap();
    Outcome {
        code: o.status.code(),
        stdout: String::from_utf8_lossy(&o.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&o.stderr).into_owned(),
        wall: t.elapsed(),
    }
}

/// Every file under `dir`, relative.
fn files_under(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out.sort();
    out
}

mod cases;
mod fs;
use cases::CASES;

#[test]
fn hostile_inputs_are_refused_quickly_with_file_line_and_field() {
    let mut per_class = std::collections::BTreeMap::<&str, usize>::new();
    for c in CASES {
        *per_class.entry(c.class).or_default() += 1;
        let dir = hostile(c.class);
        let scratch = tempfile::tempdir().unwrap();
        let out = scratch.path().join("out");
        let args: Vec<String> = c
            .args
            .iter()
            .map(|a| {
                a.replace("{in}", &dir.to_string_lossy())
                    .replace("{out}", &out.to_string_lossy())
            })
            .collect();
        // Relative paths in the table are relative to the class folder.
        let o = run_limited(&dir, &args);
        let line = o.stderr.trim_end();
        assert_eq!(
            o.code,
            Some(1),
            "hwb {args:?} must fail with an error, got {:?}\n{}",
            o.code,
            o.stderr
        );
        assert!(
            line.starts_with("error: ") && line.lines().count() == 1,
            "one error line from hwb {args:?}:\n{}",
            o.stderr
        );
        assert!(!o.stderr.contains("panicked"), "{}", o.stderr);
        for want in c.expect {
            assert!(
                line.contains(want),
                "hwb {args:?}: `{want}` missing from: {line}"
            );
        }
        assert!(
            o.wall < Duration::from_secs(5),
            "hwb {args:?} took {:?} to refuse",
            o.wall
        );
        // Nothing was written: not under --out, not beside it.
        assert_eq!(
            files_under(scratch.path()),
            Vec::<PathBuf>::new(),
            "hwb {args:?} wrote files"
        );
        let _ = o.stdout;
    }
    for class in [
        "panics", "budget", "garbage", "outside", "outputs", "messages",
    ] {
        assert!(
            per_class.get(class).copied().unwrap_or(0) >= 5,
            "class {class} needs at least five cases"
        );
    }
    // Nothing landed where the names pointed.
    assert!(!Path::new("/tmp/hwb_escape").exists());
}
