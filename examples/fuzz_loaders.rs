//! A mutational fuzzer of the CLI's input paths that runs on stable Rust (`fuzz/` holds the
//! same targets for cargo-fuzz).
//!
//! `cargo run --release --example fuzz_loaders -- [--seconds 600] [--seed 1] [--out fuzz/found]`
//!
//! Each iteration takes a seed input — a shipped or malformed scenario, the head of a data
//! file, or a multi-part input of another path (a `hwb plant` system with its data file, a
//! scenario with an observation and a state for `hwb decide`, a sweep file, a time stamp) — and
//! applies 1–4 random mutations (byte flips, insertions, deletions, duplicated or swapped lines,
//! numbers replaced by NaN, inf, -1, 0, 1e308, huge integers, empty cells, multi-byte
//! characters) to one part, then pushes it through its path ([`hwb::fuzzing`]): for scenarios,
//! parsing and validation, input building, plant and supervisors, and for short ones a run.
//! Any error is fine; a panic is a finding: the input is saved under `--out` and counted.

use hwb::Scenario;
use hwb::rng::Rng;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A CSV seed and the scenario tail that reads it (written next to it as `input.csv`).
struct CsvSeed {
    name: &'static str,
    file: &'static str,
    lines: usize,
    tail: &'static str,
}

const START: &str = "2024-06-24T19:00:00Z";

const CSV_SEEDS: [CsvSeed; 5] = [
    CsvSeed {
        name: "hycon_wind",
        file: "scenarios/data/wind/hycon_wind_input.csv",
        lines: 400,
        tail: "[inputs.wind.hycon_csv]\npath = \"input.csv\"\nanchor_utc = \"2024-06-24T19:00:00Z\"\n[inputs.solar.constant]\nghi_w_m2 = 500.0\ndni_w_m2 = 400.0\ndhi_w_m2 = 100.0\nair_temp_c = 20.0\n[demand.constant]\npower_kw = 5000.0\n",
    },
    CsvSeed {
        name: "whoc_wind",
        file: "scenarios/data/wind/whoc_amr_standin_data.csv",
        lines: 400,
        tail: "[inputs.wind.whoc_csv]\npath = \"input.csv\"\n[inputs.solar.constant]\nghi_w_m2 = 500.0\ndni_w_m2 = 400.0\ndhi_w_m2 = 100.0\nair_temp_c = 20.0\n[demand.constant]\npower_kw = 5000.0\n",
    },
    CsvSeed {
        name: "srrl_solar",
        file: "scenarios/data/solar/Flatirons_solar_data_sunset_1min.csv",
        lines: 30,
        tail: "[inputs.wind.constant]\nspeed_mps = 8.0\ndirection_deg = 270.0\n[inputs.solar.srrl]\npath = \"input.csv\"\nanchor_utc = \"2024-06-24T19:00:00Z\"\n[demand.constant]\npower_kw = 5000.0\n",
    },
    CsvSeed {
        name: "psm3_solar",
        file: "scenarios/data/solar/test_read_psm3.csv",
        lines: 60,
        tail: "[inputs.wind.constant]\nspeed_mps = 8.0\ndirection_deg = 270.0\n[inputs.solar.psm3]\npath = \"input.csv\"\nanchor_utc = \"2024-06-24T19:00:00Z\"\n[demand.constant]\npower_kw = 5000.0\n",
    },
    CsvSeed {
        name: "demand_file",
        file: "scenarios/data/demand/hycon_plant_power_reference.csv",
        lines: 200,
        tail: "[inputs.wind.constant]\nspeed_mps = 8.0\ndirection_deg = 270.0\n[inputs.solar.constant]\nghi_w_m2 = 500.0\ndni_w_m2 = 400.0\ndhi_w_m2 = 100.0\nair_temp_c = 20.0\n[demand.file]\npath = \"input.csv\"\nanchor_utc = \"2024-06-24T19:00:00Z\"\n",
    },
];

/// The plant of the CSV templates (`tiny`'s), absolute turbine table.
fn plant_head(root: &Path) -> String {
    format!(
        "name = \"fuzz\"\n[time]\nstart_utc = \"{START}\"\nduration_s = 60.0\ndt_s = 1.0\nsupervisory_period_s = 1.0\n\
         [wind]\nn_turbines = 2\nturbine_table = {:?}\nrotor_diameter_m = 125.88\nhub_height_m = 90.0\n\
         [solar]\ncapacity_dc_kw = 5000.0\nlatitude_deg = 39.74\nlongitude_deg = -105.18\nelevation_m = 1829.0\n\
         [battery]\ncharge_rate_kw = 2000.0\ndischarge_rate_kw = 2000.0\nenergy_kwh = 4000.0\nsoc_initial = 0.5\nsoc_min = 0.1\nsoc_max = 0.9\n[inputs]\nmax_gap_s = 3600.0\n",
        root.join("scenarios/data/turbines/nrel_5MW.csv")
            .display()
            .to_string()
    )
}

const SUPERVISORS: &str = "[[supervisor]]\nname = \"rule\"\n[supervisor.rule_based]\n\
    [[supervisor]]\nname = \"fo\"\n[supervisor.fo]\nmode = \"charging\"\nqr = 0.3\nqb = 10.0\n\
    [[supervisor]]\nname = \"d\"\n[supervisor.dispatch]\nperiod_s = 30.0\n";

/// A multi-part seed of another CLI path: the selector byte of [`hwb::fuzzing::bytes`] and
/// its parts (only one is mutated per iteration).
struct CliSeed {
    label: &'static str,
    selector: u8,
    parts: Vec<String>,
}

/// The seeds of `hwb plant`, `hwb decide`, sweep files and time stamps, paths made absolute.
fn cli_seeds(root: &Path) -> Vec<CliSeed> {
    let read = |rel: &str| std::fs::read_to_string(root.join(rel)).expect("seed file");
    let abs = |rel: &str| format!("{:?}", root.join(rel).display().to_string());
    let wind_system = read("tests/data/plant/paper_wind.toml")
        .replace(
            "\"../../../scenarios/data/turbines/nrel_5MW.csv\"",
            &abs("scenarios/data/turbines/nrel_5MW.csv"),
        )
        .replace(
            "\"paper_layout.csv\"",
            &abs("tests/data/plant/paper_layout.csv"),
        );
    let weather = "time_utc,ghi_w_m2,dni_w_m2,dhi_w_m2,tdry_c,wspd_mps,pressure_mbar\n\
        2024-06-24T18:00:00Z,655.8,365.6,303.0,30.8,3.25,818\n\
        2024-06-24T18:01:00Z,700.1,420.0,300.2,30.9,3.1,818.1\n\
        2024-06-25T02:30:00Z,0,0,0,20.5,1.0,819\n\
        2024-06-25T02:31:00-07:00,-2,0,1,20.4,1.2,795\n"
        .to_string();
    let tiny = read("scenarios/tiny.toml").replace(
        "\"data/turbines/nrel_5MW.csv\"",
        &abs("scenarios/data/turbines/nrel_5MW.csv"),
    );
    let obs = read("tests/data/bad/hostile/messages/obs_ok.json");
    let rule_state = r#"{"kind": "rule_based", "supervisor": "rule", "state": {"filtered_wind_kw": 3000.0, "filtered_solar_kw": 900.0, "wind_reference_kw": 3100.0, "solar_reference_kw": 950.0, "started": true}}"#;
    let sweep = format!(
        "name = \"fuzz_sweep\"\nbase = {}\nsupervisors = [\"rule\"]\n[axes]\nseed = {{ from = 1, to = 3 }}\n\
         [[axes.param]]\nsupervisor = \"rule\"\nkey = \"rule_based.filter_alpha\"\nvalues = [0.1, 0.5]\n",
        abs("scenarios/tiny.toml")
    );
    let part = |v: &[&str]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    vec![
        CliSeed {
            label: "plant_wind",
            selector: 1,
            parts: vec![wind_system, read("tests/data/plant/cases_example.csv")],
        },
        CliSeed {
            label: "plant_solar",
            selector: 2,
            parts: vec![read("tests/data/plant/srrl_tracker.toml"), weather],
        },
        CliSeed {
            label: "plant_battery",
            selector: 3,
            parts: vec![
                read("tests/data/plant/paper_battery.toml")
                    + "ramp_up_kw_per_s = 50.0\nramp_down_kw_per_s = 50.0\nself_discharge_tau_s = 86400.0\n",
                read("tests/data/plant/requests_example.csv"),
            ],
        },
        CliSeed {
            label: "decide",
            selector: 4,
            parts: vec![tiny.clone(), obs.clone(), rule_state.to_string()],
        },
        CliSeed {
            label: "decide_no_state",
            selector: 4,
            parts: vec![tiny, obs, String::new()],
        },
        CliSeed {
            label: "sweep",
            selector: 5,
            parts: vec![sweep],
        },
        CliSeed {
            label: "time",
            selector: 6,
            parts: part(&["2024-06-24T19:00:00.250+05:30"]),
        },
        CliSeed {
            label: "clock",
            selector: 6,
            parts: part(&["23:59:58.5"]),
        },
    ]
}

const SPECIALS: [&str; 14] = [
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "99999999999999999999",
    "",
    "1e-320",
    "nan",
    "+0",
    "é",
    "\u{1F600}",
];

/// Applies 1–4 random mutations to `text`.
fn mutate(text: &str, r: &mut Rng) -> String {
    let mut b = text.as_bytes().to_vec();
    let k = 1 + (r.next_u64() % 4) as usize;
    for _ in 0..k {
        let n = b.len().max(1);
        match r.next_u64() % 7 {
            0 if !b.is_empty() => {
                let i = (r.next_u64() as usize) % b.len();
                b[i] ^= 1 << (r.next_u64() % 8);
            }
            1 => {
                let i = (r.next_u64() as usize) % n;
                let c = b",.-eE0123456789\n\"=[]#"[(r.next_u64() % 21) as usize];
                b.insert(i.min(b.len()), c);
            }
            2 if !b.is_empty() => {
                let i = (r.next_u64() as usize) % b.len();
                let len = 1 + (r.next_u64() as usize) % 40;
                b.drain(i..(i + len).min(b.len()));
            }
            3 | 4 => {
                // Replace a number with a special value.
                let s = String::from_utf8_lossy(&b).into_owned();
                let starts: Vec<usize> = s
                    .char_indices()
                    .filter(|(i, c)| {
                        c.is_ascii_digit()
                            && (*i == 0 || !s.as_bytes()[i - 1].is_ascii_alphanumeric())
                    })
                    .map(|(i, _)| i)
                    .collect();
                if let Some(&i) = starts.get((r.next_u64() as usize) % starts.len().max(1)) {
                    let j = s[i..]
                        .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                        .map_or(s.len(), |d| i + d);
                    let rep = SPECIALS[(r.next_u64() as usize) % SPECIALS.len()];
                    b = format!("{}{rep}{}", &s[..i], &s[j..]).into_bytes();
                }
            }
            5 => {
                // Duplicate or drop a line.
                let s = String::from_utf8_lossy(&b).into_owned();
                let mut lines: Vec<&str> = s.lines().collect();
                if !lines.is_empty() {
                    let i = (r.next_u64() as usize) % lines.len();
                    if r.next_u64() % 2 == 0 {
                        lines.insert(i, lines[i]);
                    } else {
                        lines.remove(i);
                    }
                }
                b = lines.join("\n").into_bytes();
            }
            _ => {
                // Swap two lines (time going backwards, reordered tables).
                let s = String::from_utf8_lossy(&b).into_owned();
                let mut lines: Vec<&str> = s.lines().collect();
                if lines.len() > 2 {
                    let i = (r.next_u64() as usize) % lines.len();
                    let j = (r.next_u64() as usize) % lines.len();
                    lines.swap(i, j);
                }
                b = lines.join("\n").into_bytes();
            }
        }
    }
    String::from_utf8_lossy(&b).into_owned()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |name: &str, default: &str| -> String {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
            .unwrap_or_else(|| default.to_string())
    };
    let seconds: u64 = arg("--seconds", "600").parse().expect("--seconds N");
    let seed: u64 = arg("--seed", "1").parse().expect("--seed N");
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let out = PathBuf::from(arg("--out", &root.join("fuzz/found").display().to_string()));
    std::fs::create_dir_all(&out).expect("output directory");
    // Scenario seeds: shipped and malformed scenarios, loaded from where they live.
    let mut scenario_seeds: Vec<(PathBuf, String)> = Vec::new();
    for dir in ["scenarios", "tests/data/bad/scenarios"] {
        for e in std::fs::read_dir(root.join(dir))
            .expect("seed directory")
            .flatten()
        {
            let p = e.path();
            if p.extension().is_some_and(|x| x == "toml") {
                // Short runs, so every mutant goes through input building, the plant and a run.
                let text: String = std::fs::read_to_string(&p)
                    .unwrap_or_default()
                    .lines()
                    .map(|l| {
                        if l.trim_start().starts_with("duration_s") {
                            "duration_s = 120.0"
                        } else {
                            l
                        }
                    })
                    .collect::<Vec<_>>()
                    .join("\n");
                scenario_seeds.push((p.clone(), text));
            }
        }
    }
    scenario_seeds.sort();
    let work = std::env::temp_dir().join(format!("hwb_fuzz_{}", std::process::id()));
    std::fs::create_dir_all(&work).expect("work directory");
    let head = plant_head(&root);
    let csv_seeds: Vec<(String, String)> = CSV_SEEDS
        .iter()
        .map(|s| {
            let text = std::fs::read_to_string(root.join(s.file)).expect("csv seed");
            (
                s.name.to_string(),
                text.lines().take(s.lines).collect::<Vec<_>>().join("\n"),
            )
        })
        .collect();
    // The unmutated CSV templates must load and run, or the fuzzer would only test parse errors.
    for (k, (name, csv)) in csv_seeds.iter().enumerate() {
        std::fs::write(work.join("input.csv"), csv).expect("write input");
        let text = format!("{head}{}{SUPERVISORS}", CSV_SEEDS[k].tail);
        let sc = Scenario::from_text(&text, &work.join("scenario.toml"))
            .unwrap_or_else(|e| panic!("template {name}: {e}"));
        hwb::build_inputs(&sc).unwrap_or_else(|e| panic!("template {name}: {e}"));
    }
    let deep = scenario_seeds
        .iter()
        .filter(|(p, t)| Scenario::from_text(t, p).is_ok_and(|sc| hwb::build_inputs(&sc).is_ok()))
        .count();
    eprintln!(
        "{} scenario seeds ({deep} build their inputs), {} CSV seeds",
        scenario_seeds.len(),
        csv_seeds.len()
    );
    let cli = cli_seeds(&root);
    eprintln!(
        "{} seeds of the plant, decide, sweep and time paths",
        cli.len()
    );
    // `--write-seeds DIR`: the multi-part seeds as cargo-fuzz corpus files (`cli_paths`).
    if let Some(dir) = args
        .iter()
        .position(|a| a == "--write-seeds")
        .and_then(|i| args.get(i + 1))
    {
        std::fs::create_dir_all(dir).expect("seed directory");
        for s in &cli {
            let mut bytes = vec![s.selector];
            bytes.extend_from_slice(s.parts.join(hwb::fuzzing::PART_SEPARATOR).as_bytes());
            std::fs::write(Path::new(dir).join(s.label), bytes).expect("write seed");
        }
        println!("wrote {} seeds to {dir}", cli.len());
        return;
    }
    // Quiet panics: they are caught, saved and counted.
    std::panic::set_hook(Box::new(|_| {}));
    let mut r = Rng::new(seed);
    let started = Instant::now();
    let (mut n, mut found) = (0u64, 0u64);
    while started.elapsed() < Duration::from_secs(seconds) {
        n += 1;
        let which = (r.next_u64() as usize) % (scenario_seeds.len() + CSV_SEEDS.len() + cli.len());
        if which >= scenario_seeds.len() + CSV_SEEDS.len() {
            let seed = &cli[which - scenario_seeds.len() - CSV_SEEDS.len()];
            let mut parts = seed.parts.clone();
            let k = (r.next_u64() as usize) % parts.len();
            parts[k] = mutate(&parts[k], &mut r);
            let mut bytes = vec![seed.selector];
            bytes.extend_from_slice(parts.join(hwb::fuzzing::PART_SEPARATOR).as_bytes());
            let scenarios = root.join("scenarios");
            let outcome =
                std::panic::catch_unwind(|| hwb::fuzzing::bytes(&bytes, &scenarios, &work));
            if outcome.is_err() {
                found += 1;
                let p = out.join(format!("{}_{n}.fuzz", seed.label));
                std::fs::write(&p, &bytes).expect("save");
                eprintln!(
                    "panic #{found} on iteration {n} ({}); saved {}",
                    seed.label,
                    p.display()
                );
            }
            continue;
        }
        let (label, scenario_text, csv, path) = if which < scenario_seeds.len() {
            let (p, t) = &scenario_seeds[which];
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                mutate(t, &mut r),
                None,
                p.clone(),
            )
        } else {
            let k = which - scenario_seeds.len();
            let csv = mutate(&csv_seeds[k].1, &mut r);
            // Sometimes the scenario around the file is mutated too.
            let mut text = format!("{head}{}{SUPERVISORS}", CSV_SEEDS[k].tail);
            if r.next_u64() % 4 == 0 {
                text = mutate(&text, &mut r);
            }
            (
                csv_seeds[k].0.clone(),
                text,
                Some(csv),
                work.join("scenario.toml"),
            )
        };
        if let Some(c) = &csv {
            std::fs::write(work.join("input.csv"), c).expect("write input");
        }
        let outcome = std::panic::catch_unwind(|| hwb::workbench::exercise(&scenario_text, &path));
        if outcome.is_err() {
            found += 1;
            let stem = format!("{label}_{n}");
            std::fs::write(out.join(format!("{stem}.toml")), &scenario_text).expect("save");
            if let Some(c) = &csv {
                std::fs::write(out.join(format!("{stem}.csv")), c).expect("save");
            }
            eprintln!(
                "panic #{found} on iteration {n} ({label}); saved {}",
                out.join(&stem).display()
            );
        }
        if n % 2000 == 0 {
            eprintln!(
                "{n} inputs, {found} panics, {:.0} s",
                started.elapsed().as_secs_f64()
            );
        }
    }
    let _ = std::fs::remove_dir_all(&work);
    println!(
        "fuzz_loaders: {n} inputs in {seconds} s, {found} panics (saved under {})",
        out.display()
    );
}
