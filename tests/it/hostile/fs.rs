//! The hostile cases that need a live file system: non-regular destinations, concurrent
//! writers, interrupted and killed runs, links, FIFOs and modes.

use super::{Outcome, files_under, hostile, run_limited};
use crate::it::common::root;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_broken_file_does_not_stop_the_scenario_listing() {
    let dir = hostile("panics/scenarios_dir");
    let o = run_limited(
        &root(),
        &[
            "scenarios".into(),
            "--dir".into(),
            dir.to_string_lossy().into(),
        ],
    );
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(o.stdout.contains("good "), "{}", o.stdout);
    assert!(
        o.stdout.contains("broken.toml") && o.stdout.contains("(invalid:"),
        "{}",
        o.stdout
    );
}

/// `hwb plant battery` on the shipped example, output to `out`.
fn plant_battery(out: &Path) -> Outcome {
    let d = root().join("tests/data/plant");
    run_limited(
        &root(),
        &[
            "plant".into(),
            "battery".into(),
            d.join("paper_battery.toml").to_string_lossy().into(),
            d.join("requests_example.csv").to_string_lossy().into(),
            "--out".into(),
            out.to_string_lossy().into(),
        ],
    )
}

#[test]
fn non_regular_destinations_are_never_replaced() {
    let scratch = tempfile::tempdir().unwrap();
    let target = scratch.path().join("target.txt");
    std::fs::write(&target, "keep").unwrap();
    let link = scratch.path().join("link.csv");
    std::os::unix::fs::symlink(&target, &link).unwrap();
    let o = plant_battery(&link);
    assert_eq!(o.code, Some(1));
    assert!(o.stderr.contains("symbolic link"), "{}", o.stderr);
    assert_eq!(std::fs::read_to_string(&target).unwrap(), "keep");
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );

    let fifo = scratch.path().join("fifo.csv");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let o = plant_battery(&fifo);
    assert_eq!(o.code, Some(1));
    assert!(o.stderr.contains("FIFO"), "{}", o.stderr);
    use std::os::unix::fs::FileTypeExt;
    assert!(
        std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo()
    );

    let o = plant_battery(Path::new("/dev/null"));
    assert_eq!(o.code, Some(1));
    assert!(o.stderr.contains("/dev/null"), "{}", o.stderr);
    assert!(
        std::fs::symlink_metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // The directories the figures go into are no links either.
    let out = scratch.path().join("out");
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink(scratch.path(), out.join("tiny")).unwrap();
    let o = run_limited(
        &root(),
        &[
            "run".into(),
            "scenarios/tiny.toml".into(),
            "--out".into(),
            out.to_string_lossy().into(),
        ],
    );
    assert_eq!(o.code, Some(1), "{}", o.stdout);
    assert!(o.stderr.contains("symbolic link"), "{}", o.stderr);
    assert!(!scratch.path().join("run").exists());
}

/// Every temporary (`.name.pid.random.tmp[.png]`) under `dir`.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    files_under(dir)
        .into_iter()
        .filter(|p| p.to_string_lossy().contains(".tmp"))
        .collect()
}

#[test]
fn concurrent_compares_into_one_folder_leave_whole_files() {
    let scratch = tempfile::tempdir().unwrap();
    let out = scratch.path().join("out");
    let spawn = || {
        Command::new(env!("CARGO_BIN_EXE_hwb"))
            .args(["compare", "scenarios/tiny.toml", "--out"])
            .arg(&out)
            .current_dir(root())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let children: Vec<_> = (0..3).map(|_| spawn()).collect();
    for c in children {
        let o = c.wait_with_output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    let dir = out.join("tiny");
    assert_eq!(temporaries(&dir), Vec::<PathBuf>::new());
    let mut pngs = 0;
    for p in files_under(&dir.join("figures")) {
        let f = std::fs::File::open(dir.join("figures").join(&p)).unwrap();
        let mut r = png::Decoder::new(std::io::BufReader::new(f))
            .read_info()
            .unwrap_or_else(|e| panic!("{} is not a whole PNG: {e}", p.display()));
        let mut buf = vec![0; r.output_buffer_size()];
        r.next_frame(&mut buf)
            .unwrap_or_else(|e| panic!("{} is not a whole PNG: {e}", p.display()));
        pngs += 1;
    }
    assert!(pngs >= 5, "{pngs} figures");
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("metrics.json")).unwrap()).unwrap();
    assert!(m["supervisors"]["rule"]["rmse_kw"].is_number());
}

#[test]
fn an_interrupted_run_leaves_no_temporary_and_a_killed_one_is_swept() {
    let scratch = tempfile::tempdir().unwrap();
    let out = scratch.path().join("out");
    for signal in ["-INT", "-TERM"] {
        let child = Command::new(env!("CARGO_BIN_EXE_hwb"))
            .args(["run", "scenarios/day_realistic.toml", "-s", "rule", "--out"])
            .arg(&out)
            .current_dir(root())
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let trace_dir = out.join("day_realistic/run/traces");
        // Wait until the trace is being written, then interrupt.
        let t = Instant::now();
        while temporaries(&trace_dir).is_empty() && t.elapsed() < Duration::from_secs(10) {
            std::thread::sleep(Duration::from_millis(5));
        }
        assert!(
            Command::new("kill")
                .args([signal, &child.id().to_string()])
                .status()
                .unwrap()
                .success()
        );
        let o = child.wait_with_output().unwrap();
        assert_eq!(
            o.status.code(),
            Some(130),
            "{}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert_eq!(
            temporaries(&out),
            Vec::<PathBuf>::new(),
            "after kill {signal}"
        );
    }
    // A temporary of a process that no longer exists (killed with SIGKILL) is removed by the
    // next writer into its folder.
    let traces = out.join("tiny/run/traces");
    std::fs::create_dir_all(&traces).unwrap();
    let stale = traces.join(".rule.csv.4194399999.AbCdEfGh.tmp");
    std::fs::write(&stale, "half a trace").unwrap();
    let o = run_limited(
        &root(),
        &[
            "run".into(),
            "scenarios/tiny.toml".into(),
            "--out".into(),
            out.to_string_lossy().into(),
        ],
    );
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(!stale.exists(), "stale temporary left");
}

#[test]
fn a_fifo_is_refused_rather_than_waited_on() {
    let scratch = tempfile::tempdir().unwrap();
    let fifo = scratch.path().join("scenario.toml");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let o = run_limited(
        scratch.path(),
        &[
            "run".into(),
            fifo.to_string_lossy().into(),
            "--out".into(),
            "out".into(),
        ],
    );
    assert_eq!(o.code, Some(1), "{}", o.stderr);
    assert!(o.stderr.contains("not a regular file"), "{}", o.stderr);
    // A folder listing with a FIFO in it lists the FIFO as invalid and goes on.
    let o = run_limited(
        &root(),
        &[
            "scenarios".into(),
            "--dir".into(),
            scratch.path().to_string_lossy().into(),
        ],
    );
    assert_eq!(o.code, Some(0), "{}", o.stderr);
    assert!(o.stdout.contains("not a regular file"), "{}", o.stdout);
}

#[test]
fn a_linked_folder_inside_out_is_not_written_through() {
    let scratch = tempfile::tempdir().unwrap();
    let elsewhere = scratch.path().join("elsewhere");
    let out = scratch.path().join("out");
    std::fs::create_dir_all(out.join("tiny/run")).unwrap();
    std::fs::create_dir_all(&elsewhere).unwrap();
    std::os::unix::fs::symlink(&elsewhere, out.join("tiny/run/traces")).unwrap();
    let o = run_limited(
        &root(),
        &[
            "run".into(),
            "scenarios/tiny.toml".into(),
            "--out".into(),
            out.to_string_lossy().into(),
        ],
    );
    assert_eq!(o.code, Some(1), "{}", o.stdout);
    assert!(o.stderr.contains("symbolic link"), "{}", o.stderr);
    assert_eq!(files_under(&elsewhere), Vec::<PathBuf>::new());
}

#[test]
fn outputs_get_the_mode_the_umask_gives() {
    use std::os::unix::fs::PermissionsExt;
    let scratch = tempfile::tempdir().unwrap();
    let out = scratch.path().join("out");
    let status = Command::new("sh")
        .arg("-c")
        .arg(format!(
            "umask 022 && exec {} run scenarios/tiny.toml --out {} > /dev/null",
            env!("CARGO_BIN_EXE_hwb"),
            out.display()
        ))
        .current_dir(root())
        .status()
        .unwrap();
    assert!(status.success());
    for f in ["tiny/run/metrics.json", "tiny/run/traces/rule.csv"] {
        let mode = std::fs::metadata(out.join(f)).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644, "{f}: {mode:o}");
    }
}
