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

/// One hostile case: the command (`{in}` = the class folder, `{out}` = the output root) and
/// what its one error line must say.
struct Case {
    class: &'static str,
    args: &'static [&'static str],
    expect: &'static [&'static str],
}

const fn case(
    class: &'static str,
    args: &'static [&'static str],
    expect: &'static [&'static str],
) -> Case {
    Case {
        class,
        args,
        expect,
    }
}

const CASES: &[Case] = &[
    // Panics, once: byte slicing of multi-byte offsets, an unchecked resolution, a seed range's
    // capacity, the standalone battery's missing checks, an observation time of -1e300.
    case(
        "panics",
        &["run", "{in}/offset_multibyte.toml", "--out", "{out}"],
        &[
            "offset_multibyte.toml:5:",
            "time.start_utc",
            "cannot parse time stamp",
        ],
    ),
    case(
        "panics",
        &["run", "{in}/anchor_multibyte.toml", "--out", "{out}"],
        &["anchor_multibyte.toml:32:", "inputs.wind.anchor_utc"],
    ),
    case(
        "panics",
        &["run", "{in}/csv_time_multibyte.toml", "--out", "{out}"],
        &["csv_time_multibyte.csv:3:", "time_utc"],
    ),
    case(
        "panics",
        &["run", "{in}/noisy_resolution_zero.toml", "--out", "{out}"],
        &[
            "noisy_resolution_zero.toml:58:",
            "supervisor[1].forecast.noisy.resolution_s",
        ],
    ),
    case(
        "panics",
        &["sweep", "{in}/sweep_seed_max.toml", "--out", "{out}"],
        &["sweep_seed_max.toml:4:", "axes.seed.to"],
    ),
    case(
        "panics",
        &[
            "plant",
            "battery",
            "{in}/battery_inverted_ramps.toml",
            "{in}/requests.csv",
            "--out",
            "{out}/battery.csv",
        ],
        &["battery_inverted_ramps.toml:7:", "ramp_down_kw_per_s"],
    ),
    case(
        "panics",
        &[
            "decide",
            "../../../../../scenarios/tiny.toml",
            "-s",
            "rule",
            "--observation",
            "{in}/decide_t_huge.json",
        ],
        &["decide_t_huge.json:2:", "field `t_s`", "-1e300"],
    ),
    // Unbounded memory or time, refused before starting.
    case(
        "budget",
        &["sweep", "{in}/sweep_billion_seeds.toml", "--out", "{out}"],
        &["sweep_billion_seeds.toml:3:", "axes.seed", "number of runs"],
    ),
    case(
        "budget",
        &["sweep", "{in}/sweep_billion_grid.toml", "--out", "{out}"],
        &[
            "sweep_billion_grid.toml:4:",
            "axes.param",
            "1000000000 points",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/year_at_10ms.toml", "--out", "{out}"],
        &[
            "year_at_10ms.toml:6:",
            "time.duration_s / time.dt_s",
            "--allow-large",
        ],
    ),
    case(
        "budget",
        &[
            "run",
            "{in}/dispatch_period_below_dt.toml",
            "--out",
            "{out}",
        ],
        &[
            "dispatch_period_below_dt.toml:55:",
            "supervisor[1].dispatch.period_s",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/dispatch_huge_lp.toml", "--out", "{out}"],
        &[
            "dispatch_huge_lp.toml:53:",
            "supervisor[1].dispatch.horizon_s",
            "525600 periods",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/milp_horizon.toml", "--out", "{out}"],
        &[
            "milp_horizon.toml:60:",
            "supervisor[1].fo_switching.milp.horizon_s",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/every_step_wakes.toml", "--out", "{out}"],
        &[
            "every_step_wakes.toml:11:",
            "wind.n_turbines",
            "wind.wake.update",
        ],
    ),
    case(
        "budget",
        &["run", "{in}/dev_zero_table.toml", "--out", "{out}"],
        &["/dev/zero", "not a regular file"],
    ),
    case(
        "budget",
        &["compare", "{in}/figures_memory.toml", "--out", "{out}"],
        &["figures_memory.toml:6:", "memory", "--no-figures"],
    ),
    case(
        "budget",
        &[
            "forecast-study",
            "../../../../../scenarios/tiny.toml",
            "--seeds",
            "100000000",
            "--out",
            "{out}",
        ],
        &["--seeds", "[1, 1000]"],
    ),
    case(
        "budget",
        &[
            "sweep",
            "../../../../../scenarios/sweeps/paper_discharging_fo_grid.toml",
            "--jobs",
            "100000",
            "--out",
            "{out}",
        ],
        &["--jobs"],
    ),
    case(
        "budget",
        &["run", "/dev/zero", "--out", "{out}"],
        &["/dev/zero", "not a regular file"],
    ),
    case(
        "budget",
        &["run", "{in}/faults_many.toml", "--out", "{out}"],
        &["faults_many.toml:50:", "measurement_fault", "at most 1000"],
    ),
    // Garbage that was accepted.
    case(
        "garbage",
        &["run", "{in}/self_discharge_below_dt.toml", "--out", "{out}"],
        &[
            "self_discharge_below_dt.toml:28:",
            "battery.self_discharge_tau_s",
            "explicit Euler",
        ],
    ),
    case(
        "garbage",
        &["run", "{in}/hub_below_radius.toml", "--out", "{out}"],
        &[
            "hub_below_radius.toml:15:",
            "wind.hub_height_m",
            "rotor radius",
        ],
    ),
    case(
        "garbage",
        &["run", "{in}/demand_1e200.toml", "--out", "{out}"],
        &["demand_1e200.toml:43:", "demand.constant.power_kw"],
    ),
    case(
        "garbage",
        &["run", "{in}/capacity_1e300.toml", "--out", "{out}"],
        &["capacity_1e300.toml:18:", "solar.capacity_dc_kw"],
    ),
    case(
        "garbage",
        &["run", "{in}/subnormal_dt.toml", "--out", "{out}"],
        &["subnormal_dt.toml:7:", "time.dt_s", "5e-324"],
    ),
    case(
        "garbage",
        &["run", "{in}/forecast_spread.toml", "--out", "{out}"],
        &[
            "forecast_spread.toml:57:",
            "supervisor[1].forecast.noisy.spread_1h",
        ],
    ),
    case(
        "garbage",
        &["run", "{in}/forecast_correlation.toml", "--out", "{out}"],
        &[
            "forecast_correlation.toml:58:",
            "supervisor[1].forecast.noisy.correlation_time_s",
        ],
    ),
    case(
        "garbage",
        &["run", "{in}/psm3_month_huge.toml", "--out", "{out}"],
        &["psm3_month_huge.csv:5:", "field `Month`", "4294967302"],
    ),
    case(
        "garbage",
        &["run", "{in}/demand_file_scale.toml", "--out", "{out}"],
        &["demand_file_scale.toml:44:", "demand.file.scale"],
    ),
    case(
        "garbage",
        &[
            "plant",
            "wind",
            "{in}/wind_system_hub.toml",
            "../../../plant/cases_example.csv",
            "--out",
            "{out}/wind.csv",
        ],
        &["wind_system_hub.toml:4:", "hub_height_m"],
    ),
    // Names that would have been paths outside --out.
    case(
        "outside",
        &["run", "{in}/name_dotdot.toml", "--out", "{out}"],
        &["name_dotdot.toml:2:", "field `name`", "is not a name"],
    ),
    case(
        "outside",
        &["compare", "{in}/name_absolute.toml", "--out", "{out}"],
        &["name_absolute.toml:2:", "field `name`"],
    ),
    case(
        "outside",
        &["run", "{in}/supervisor_slash.toml", "--out", "{out}"],
        &["supervisor_slash.toml:48:", "supervisor[0].name"],
    ),
    case(
        "outside",
        &["sweep", "{in}/sweep_name.toml", "--out", "{out}"],
        &["sweep_name.toml:1:", "field `name`"],
    ),
    case(
        "outside",
        &["run", "{in}/name_backslash.toml", "--out", "{out}"],
        &["name_backslash.toml:2:", "field `name`"],
    ),
    case(
        "outside",
        &[
            "bless",
            "{in}/name_dot.toml",
            "--baselines",
            "{out}/baselines",
        ],
        &["name_dot.toml:2:", "field `name`"],
    ),
    case(
        "outside",
        &["plot", "{in}/tampered_report"],
        &["report.json:14:", "supervisors[1]", "is not a name"],
    ),
    // Names that split CSV rows and Markdown tables.
    case(
        "outputs",
        &["plot", "{in}/duplicate_report"],
        &["report.json:14:", "supervisors[1]", "listed twice"],
    ),
    case(
        "outputs",
        &["run", "{in}/name_newline.toml", "--out", "{out}"],
        &[
            "name_newline.toml:48:",
            "supervisor[0].name",
            "control character",
        ],
    ),
    case(
        "outputs",
        &["compare", "{in}/name_pipe.toml", "--out", "{out}"],
        &["name_pipe.toml:48:", "supervisor[0].name"],
    ),
    case(
        "outputs",
        &["run", "{in}/name_comma.toml", "--out", "{out}"],
        &["name_comma.toml:48:", "supervisor[0].name"],
    ),
    case(
        "outputs",
        &["run", "{in}/name_unicode.toml", "--out", "{out}"],
        &["name_unicode.toml:48:", "supervisor[0].name"],
    ),
    case(
        "outputs",
        &["run", "{in}/name_quote.toml", "--out", "{out}"],
        &["name_quote.toml:48:", "supervisor[0].name"],
    ),
    // Errors that named the wrong place, or none.
    case(
        "messages",
        &["sweep", "{in}/sweep_axis_value.toml", "--out", "{out}"],
        &[
            "sweep_axis_value.toml:7:",
            "axes.param[0].values",
            "value -5 of `fo.qr`",
        ],
    ),
    case(
        "messages",
        &[
            "sweep",
            "{in}/sweep_axis_combination.toml",
            "--out",
            "{out}",
        ],
        &[
            "sweep_axis_combination.toml:5:",
            "axes.param[0]",
            "dispatch.period_s = 100, dispatch.replan_every_s = 180",
        ],
    ),
    case(
        "messages",
        &["sweep", "{in}/sweep_axis_key.toml", "--out", "{out}"],
        &["sweep_axis_key.toml:6:", "axes.param[0].values", "nosuch"],
    ),
    case(
        "messages",
        &["sweep", "{in}/sweep_supervisor.toml", "--out", "{out}"],
        &["sweep_supervisor.toml:2:", "supervisors[1]", "nope"],
    ),
    case(
        "messages",
        &[
            "decide",
            "../../../../../scenarios/tiny.toml",
            "-s",
            "rule",
            "--observation",
            "{in}/obs_ok.json",
            "--state",
            "{in}/state_wrong_kind.json",
        ],
        &["state_wrong_kind.json:2:", "field `kind`", "`fo`"],
    ),
    case(
        "messages",
        &[
            "decide",
            "../../../../../scenarios/tiny.toml",
            "-s",
            "rule",
            "--observation",
            "{in}/obs_ok.json",
            "--state",
            "{in}/state_untagged.json",
        ],
        &["state_untagged.json", "field `kind`"],
    ),
    case(
        "messages",
        &[
            "decide",
            "../../../../../scenarios/paper_charging.toml",
            "-s",
            "fo",
            "--observation",
            "{in}/obs_ok.json",
            "--state",
            "{in}/state_out_of_range.json",
        ],
        &["state_out_of_range.json:4:", "u_kw[2]"],
    ),
    case(
        "messages",
        &[
            "decide",
            "../../../../../scenarios/tiny.toml",
            "-s",
            "rule",
            "--observation",
            "{in}/observation_soc.json",
        ],
        &["observation_soc.json:4:", "field `soc`"],
    ),
    case(
        "messages",
        &["run", "{in}/name_nul.toml", "--out", "{out}"],
        &[
            "name_nul.toml:48:",
            "supervisor[0].name",
            "control character",
        ],
    ),
    case(
        "messages",
        &["run", "{in}/rule_no_generation.toml", "--out", "{out}"],
        &[
            "rule_no_generation.toml:18:",
            "supervisor[0].rule_based",
            "needs wind or solar",
        ],
    ),
    case(
        "messages",
        &["run", "{in}/name_long.toml", "--out", "{out}"],
        &["name_long.toml:2:", "field `name`", "300 given"],
    ),
];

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
