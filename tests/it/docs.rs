//! Every `hwb …` command the README and the book show is run, in the order its chapter shows
//! it, so none can drift from the binary: in a scratch folder holding copies of `scenarios/`
//! and `baselines/` (so `bless` and `calibrate` write nothing of the repository's) and the
//! repository's `tests/` data, with the chapter's ```json block as `obs.json` and the state a
//! `decide` printed as `state.json`. Commands whose full run is minutes long run bounded, as
//! [`bounded`] says; each must exit 0.

use super::common::root;
use std::path::Path;
use std::process::Command;

/// A command shown in a document.
struct Shown {
    file: String,
    line: usize,
    args: Vec<String>,
}

/// The `hwb` commands of every fenced block (``` or ~~~) of `text`, with their 1-based lines:
/// `hwb …`, `./target/release/hwb …` or `/usr/bin/time -v hwb …`. The Slurm job scripts'
/// lines (`$SWEEP` and the like, in `docs/src/sweeps.md` only) are left to `make slurm-test`,
/// which submits those very scripts (`tests/it/setup.rs` holds the book's blocks to them); any
/// other `hwb` in a fenced line is a form this test does not know, and fails it.
fn commands(file: &str, text: &str) -> Vec<Shown> {
    let mut out = Vec::new();
    // Inside a fence, and whether it holds shell lines (not Python, TOML or JSON).
    let (mut fenced, mut shell) = (false, false);
    for (i, l) in text.lines().enumerate() {
        let t = l.trim();
        if t.starts_with("```") || t.starts_with("~~~") {
            fenced = !fenced;
            let info = t.trim_start_matches(['`', '~']).trim();
            shell = ["", "sh", "bash", "shell", "console", "text"].contains(&info);
            continue;
        }
        if !fenced || !shell || t.starts_with('#') {
            continue;
        }
        let words: Vec<&str> = t.split_whitespace().collect();
        let Some(at) = words
            .iter()
            .position(|w| *w == "hwb" || w.ends_with("/hwb"))
        else {
            continue;
        };
        if t.contains('$') {
            assert!(
                file == "docs/src/sweeps.md",
                "{file}:{}: a templated hwb command outside the Slurm scripts: {t}",
                i + 1
            );
            continue;
        }
        let prefix = &words[..at];
        assert!(
            prefix.is_empty() || prefix == ["/usr/bin/time", "-v"],
            "{file}:{}: an hwb command in a form the test does not run: {t}",
            i + 1
        );
        out.push(Shown {
            file: file.to_string(),
            line: i + 1,
            args: words[at + 1..].iter().map(|w| w.to_string()).collect(),
        });
    }
    out
}

/// The bounded form of a command whose full run takes minutes (a benchmark: one shard of its
/// day × seed runs; a year: its scratch copy cut to two days), or the command itself.
fn bounded(args: &[String], scratch: &Path) -> Vec<String> {
    let mut a = args.to_vec();
    // An output folder outside the repository (`--out /tmp/year`) goes into the scratch folder.
    for k in 1..a.len() {
        if a[k - 1] == "--out" && Path::new(&a[k]).is_absolute() {
            a[k] = scratch.join("out").display().to_string();
        }
    }
    if a.first().is_some_and(|c| c == "benchmark") && !a.iter().any(|x| x == "--shard") {
        a.extend(["--shard".into(), "0/64".into()]);
    }
    for x in a.iter().skip(1) {
        let p = if x.starts_with("long/") {
            scratch.join("scenarios").join(format!("{x}.toml"))
        } else {
            scratch.join(x)
        };
        if p.starts_with(scratch.join("scenarios/long")) && p.is_file() {
            let text = std::fs::read_to_string(&p).unwrap();
            std::fs::write(
                &p,
                text.replace("duration_s = 31536000.0", "duration_s = 172800.0"),
            )
            .unwrap();
        }
    }
    a
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let p = e.unwrap().path();
        let dest = to.join(p.file_name().unwrap());
        if p.is_dir() {
            copy_dir(&p, &dest);
        } else {
            std::fs::copy(&p, &dest).unwrap();
        }
    }
}

/// The first ```json block of `text`.
fn json_block(text: &str) -> Option<String> {
    let a = text.find("```json\n")? + "```json\n".len();
    Some(text[a..a + text[a..].find("```")?].to_string())
}

#[test]
fn every_command_the_readme_and_the_book_show_runs() {
    let mut docs = vec![root().join("README.md")];
    let mut chapters: Vec<_> = std::fs::read_dir(root().join("docs/src"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "md"))
        .collect();
    chapters.sort();
    docs.extend(chapters);
    let mut ran = 0;
    for doc in &docs {
        let text = std::fs::read_to_string(doc).unwrap();
        let name = doc.strip_prefix(root()).unwrap().display().to_string();
        let shown = commands(&name, &text);
        if shown.is_empty() {
            continue;
        }
        // One scratch folder per chapter: its commands build on each other (`compare`, then
        // `plot` of its report).
        let scratch = tempfile::tempdir().unwrap();
        let s = scratch.path();
        copy_dir(&root().join("scenarios"), &s.join("scenarios"));
        copy_dir(&root().join("baselines"), &s.join("baselines"));
        std::os::unix::fs::symlink(root().join("tests"), s.join("tests")).unwrap();
        if let Some(j) = json_block(&text) {
            std::fs::write(s.join("obs.json"), j).unwrap();
        }
        for c in &shown {
            let args = bounded(&c.args, s);
            let o = Command::new(env!("CARGO_BIN_EXE_hwb"))
                .args(&args)
                .current_dir(s)
                .output()
                .unwrap();
            assert!(
                o.status.success(),
                "{}:{}: `hwb {}` failed: {}",
                c.file,
                c.line,
                c.args.join(" "),
                String::from_utf8_lossy(&o.stderr)
            );
            if args.first().is_some_and(|a| a == "decide") {
                // The state it printed, for a `decide --state state.json` shown after it.
                let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
                if let Some(st) = v.get("state") {
                    std::fs::write(s.join("state.json"), st.to_string()).unwrap();
                }
            }
            ran += 1;
        }
    }
    assert!(ran >= 40, "the documents show {ran} hwb commands");
}

#[test]
fn the_scan_finds_commands_in_fenced_blocks_only() {
    let text = "hwb run x\n```sh\nhwb run tiny --no-trace\n# hwb not this\n```\n`hwb compare`\n";
    let c = commands("t.md", text);
    assert_eq!(c.len(), 1);
    assert_eq!(
        (c[0].line, c[0].args.join(" ")),
        (3, "run tiny --no-trace".into())
    );
}
