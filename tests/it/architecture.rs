//! The source's structure: no import cycle between the top-level modules of `src/` or between
//! its files, and the configuration layer a leaf (it reads nothing above `error`, `files`,
//! `limits`, `num` and `time`). Paths are read from the code (comments and unit-test modules
//! left out): `crate::a::b` names the deepest module file it reaches, `super::x` a sibling.

use super::common::root;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Every `.rs` file under `src/` with its module path (`plant/wake.rs` -> `["plant", "wake"]`).
fn modules() -> BTreeMap<PathBuf, Vec<String>> {
    let mut out = BTreeMap::new();
    let mut stack = vec![root().join("src")];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                // `src/bin/` is the CLI, a crate of its own on top of the library.
                if p != root().join("src/bin") {
                    stack.push(p);
                }
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(root().join("src")).unwrap();
                let mut segs: Vec<String> = rel
                    .with_extension("")
                    .components()
                    .map(|c| c.as_os_str().to_string_lossy().into_owned())
                    .collect();
                if segs.last().is_some_and(|s| s == "mod") {
                    segs.pop();
                }
                if segs == ["lib"] {
                    segs.clear();
                }
                out.insert(p, segs);
            }
        }
    }
    out
}

/// The code of a file without comments and its unit-test module.
fn code(path: &Path) -> String {
    let s = std::fs::read_to_string(path).unwrap();
    let s = match s.find("#[cfg(test)]\nmod tests") {
        Some(i) => &s[..i],
        None => &s[..],
    };
    s.lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The module paths a piece of code names after `prefix` (`crate::` or `super::`).
fn paths_after<'a>(code: &'a str, prefix: &str) -> Vec<Vec<&'a str>> {
    let mut out = Vec::new();
    let mut rest = code;
    while let Some(i) = rest.find(prefix) {
        let before = rest[..i].chars().last();
        rest = &rest[i + prefix.len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue; // e.g. `mycrate::`
        }
        let end = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
            .unwrap_or(rest.len());
        out.push(rest[..end].split("::").filter(|s| !s.is_empty()).collect());
    }
    out
}

/// File-level and top-level-module dependency graphs.
fn graphs() -> (
    BTreeMap<PathBuf, BTreeSet<PathBuf>>,
    BTreeMap<String, BTreeSet<String>>,
) {
    let mods = modules();
    let by_path: BTreeMap<&Vec<String>, &PathBuf> = mods.iter().map(|(p, m)| (m, p)).collect();
    let resolve = |segs: &[&str]| -> Option<PathBuf> {
        (1..=segs.len()).rev().find_map(|k| {
            let key: Vec<String> = segs[..k].iter().map(|s| s.to_string()).collect();
            by_path.get(&key).map(|p| (*p).clone())
        })
    };
    let mut files: BTreeMap<PathBuf, BTreeSet<PathBuf>> = BTreeMap::new();
    let mut tops: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
    for (p, m) in &mods {
        let c = code(p);
        let mut targets = Vec::new();
        for segs in paths_after(&c, "crate::") {
            if let Some(t) = resolve(&segs) {
                targets.push(t);
            }
        }
        let parent: Vec<&str> = m
            .iter()
            .map(String::as_str)
            .take(m.len().saturating_sub(1))
            .collect();
        for segs in paths_after(&c, "super::") {
            let mut full = parent.clone();
            full.extend(segs);
            if let Some(t) = resolve(&full) {
                targets.push(t);
            }
        }
        for t in targets {
            if &t == p {
                continue;
            }
            let (a, b) = (m.first(), mods[&t].first());
            if let (Some(a), Some(b)) = (a, b)
                && a != b
            {
                tops.entry(a.clone()).or_default().insert(b.clone());
            }
            files.entry(p.clone()).or_default().insert(t);
        }
    }
    (files, tops)
}

/// A cycle of `g`, if it has one (depth-first search).
fn cycle<T: Ord + Clone>(g: &BTreeMap<T, BTreeSet<T>>) -> Option<Vec<T>> {
    fn visit<T: Ord + Clone>(
        n: &T,
        g: &BTreeMap<T, BTreeSet<T>>,
        state: &mut BTreeMap<T, u8>,
        stack: &mut Vec<T>,
    ) -> Option<Vec<T>> {
        state.insert(n.clone(), 1);
        stack.push(n.clone());
        for m in g.get(n).into_iter().flatten() {
            match state.get(m).copied().unwrap_or(0) {
                1 => {
                    let i = stack.iter().position(|x| x == m).unwrap_or(0);
                    let mut c = stack[i..].to_vec();
                    c.push(m.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(m, g, state, stack) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        stack.pop();
        state.insert(n.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for n in g.keys() {
        if state.get(n).copied().unwrap_or(0) == 0
            && let Some(c) = visit(n, g, &mut state, &mut Vec::new())
        {
            return Some(c);
        }
    }
    None
}

#[test]
fn no_import_cycle_between_modules_or_files() {
    let (files, tops) = graphs();
    assert!(tops.len() > 10, "the scan found the modules: {tops:?}");
    if let Some(c) = cycle(&tops) {
        panic!("top-level modules import each other in a cycle: {c:?}");
    }
    // A module's `mod.rs` and its own children are one unit; other file pairs may not cycle.
    let same_unit = |a: &PathBuf, b: &PathBuf| {
        let (pa, pb) = (a.parent().unwrap(), b.parent().unwrap());
        (a.ends_with("mod.rs") && pb.starts_with(pa))
            || (b.ends_with("mod.rs") && pa.starts_with(pb))
    };
    let pruned: BTreeMap<PathBuf, BTreeSet<PathBuf>> = files
        .iter()
        .map(|(a, ts)| {
            (
                a.clone(),
                ts.iter().filter(|b| !same_unit(a, b)).cloned().collect(),
            )
        })
        .collect();
    if let Some(c) = cycle(&pruned) {
        panic!("files import each other in a cycle: {c:?}");
    }
}

#[test]
fn the_configuration_is_a_leaf() {
    let (_, tops) = graphs();
    let allowed: BTreeSet<&str> = ["error", "files", "limits", "num", "time"].into();
    let config = tops.get("config").cloned().unwrap_or_default();
    let beyond: Vec<&String> = config
        .iter()
        .filter(|m| !allowed.contains(m.as_str()))
        .collect();
    assert!(
        beyond.is_empty(),
        "src/config reads {beyond:?}: it may read only {allowed:?}"
    );
    // The window of inputs is plain data too.
    let window = tops.get("window").cloned().unwrap_or_default();
    assert!(
        window.iter().all(|m| m == "num"),
        "src/window reads {window:?}"
    );
}

#[test]
fn the_inputs_are_weather_and_demand_the_plant_derives_its_own_series() {
    // The scenario's input generation reads no plant model: the PV chain and the wake factors
    // are the plant's (`plant::exogenous`), derived from the weather the inputs hold.
    let (files, _) = graphs();
    let src = root().join("src");
    let mut seen = 0;
    for (file, deps) in &files {
        if file.starts_with(src.join("scenario/inputs")) || file == &src.join("window.rs") {
            seen += 1;
            let plant: Vec<&PathBuf> = deps
                .iter()
                .filter(|d| d.starts_with(src.join("plant")))
                .collect();
            assert!(plant.is_empty(), "{} reads {plant:?}", file.display());
        }
    }
    assert!(seen >= 3, "the scan found the input files ({seen})");
}

#[test]
fn the_books_floors_are_the_imports_and_none_runs_back_up() {
    let book = std::fs::read_to_string(root().join("docs/src/architecture.md")).unwrap();
    let (a, b) = (
        book.find("<!-- floors:begin -->").unwrap(),
        book.find("<!-- floors:end -->").unwrap(),
    );
    let mut floor: BTreeMap<String, usize> = BTreeMap::new();
    for line in book[a..b].lines().filter(|l| l.starts_with("| ")) {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        let Ok(n) = cells[1].parse::<usize>() else {
            continue; // the header
        };
        for m in cells[2].split_whitespace() {
            floor.insert(m.trim_matches('`').to_string(), n);
        }
    }
    let (_, tops) = graphs();
    let modules: BTreeSet<String> = modules()
        .values()
        .filter_map(|m| m.first().cloned())
        .collect();
    let listed: BTreeSet<String> = floor.keys().cloned().collect();
    assert_eq!(
        listed, modules,
        "architecture.md's floors list every top-level module once"
    );
    for (from, tos) in &tops {
        for to in tos {
            assert!(
                floor[to] < floor[from],
                "{from} (floor {}) imports {to} (floor {}): an arrow back up, or the book's floors are stale",
                floor[from],
                floor[to]
            );
        }
    }
}
