//! Scenarios: TOML files parsed into a validated [`Scenario`], whose errors name file, line and
//! field; and the [`Inputs`] (weather and demand on the simulation grid) built from them.
// Parsed numbers reach integers only through `crate::num`'s checked conversions.
#![deny(
    clippy::cast_possible_truncation,
    clippy::cast_sign_loss,
    clippy::cast_possible_wrap
)]

mod inputs;
/// The scenario format's types (they live in [`crate::config`]).
pub mod spec {
    pub use crate::config::*;
}

pub use inputs::{InputStream, Inputs, build_inputs};

/// Simulated time an input window of a streamed run advances by, s.
pub const STREAM_SEGMENT_S: f64 = 86_400.0;
pub use crate::config::*;

use crate::error::{Error, ErrorKind, Result, require_positive};
use crate::files;
use std::path::{Path, PathBuf};

/// Name of the built-in default scenario (used when no scenario is given).
pub const DEFAULT_SCENARIO: &str = "paper_charging";

/// A parsed and validated scenario.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Scenario name.
    pub name: String,
    /// The file it came from.
    pub path: PathBuf,
    /// The directory relative paths are resolved against.
    pub base_dir: PathBuf,
    /// The file's text (kept for locating keys and for hashing).
    pub text: String,
    /// The parsed specification.
    pub spec: ScenarioSpec,
    /// Start of the run, Unix s.
    pub t0_unix_s: f64,
    /// Number of plant steps.
    pub n_steps: usize,
}

impl Scenario {
    /// Loads a scenario file (or the embedded copy, for `<builtin>/...` paths).
    pub fn load(path: &Path) -> Result<Scenario> {
        let text = files::read_document(path)?;
        Self::from_text(&text, path)
    }

    /// The built-in default scenario, independent of the working directory.
    pub fn builtin_default() -> Result<Scenario> {
        Self::load(&files::builtin_path(&format!(
            "scenarios/{DEFAULT_SCENARIO}.toml"
        )))
    }

    /// Parses and validates scenario text as if read from `path`.
    pub fn from_text(text: &str, path: &Path) -> Result<Scenario> {
        let located = |e: Error| locate(e, text, path);
        // Ranges first, on the parsed document: a value out of range is refused before the
        // typed scenario (and anything sized from it) exists.
        let doc: toml::Table = toml::from_str(text).map_err(|e| toml_error(&e, text, path))?;
        crate::limits::check_toml(crate::limits::Doc::Scenario, &doc).map_err(located)?;
        let spec: ScenarioSpec = toml::from_str(text).map_err(|e| toml_error(&e, text, path))?;
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let name = match &spec.name {
            Some(n) => {
                require_identifier("name", n).map_err(located)?;
                n.clone()
            }
            None => {
                let stem = path
                    .file_stem()
                    .map(|s| s.to_string_lossy().into_owned())
                    .unwrap_or_default();
                require_identifier("name", &stem).map_err(|e| {
                    let mut e = e.in_file(path);
                    e.message = format!(
                        "the file name's stem is the scenario's name, and {}; give `name = ...`",
                        e.message
                    );
                    e
                })?;
                stem
            }
        };
        let (t0_unix_s, n_steps) = validate(&spec).map_err(located)?;
        Ok(Scenario {
            name,
            path: path.to_path_buf(),
            base_dir,
            text: text.to_string(),
            spec,
            t0_unix_s,
            n_steps,
        })
    }

    /// Resolves a path written in the scenario against the scenario's directory.
    pub fn resolve(&self, rel: &Path) -> PathBuf {
        if rel.is_absolute() {
            rel.to_path_buf()
        } else {
            self.base_dir.join(rel)
        }
    }

    /// Plant step, s.
    pub fn dt_s(&self) -> f64 {
        self.spec.time.dt_s
    }

    /// Plant steps per supervisory period of `entry` (its override, or the scenario's).
    pub fn period_steps(&self, entry: &SupervisorEntry) -> usize {
        let p = entry
            .period_s
            .unwrap_or(self.spec.time.supervisory_period_s);
        // A whole multiple of dt_s, checked at validation.
        crate::num::round_usize("period_s", p / self.spec.time.dt_s, MAX_STEPS).unwrap_or(1)
    }

    /// The supervisor entry called `name`.
    pub fn supervisor(&self, name: &str) -> Result<&SupervisorEntry> {
        self.spec
            .supervisor
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| {
                let names: Vec<&str> = self
                    .spec
                    .supervisor
                    .iter()
                    .map(|s| s.name.as_str())
                    .collect();
                Error::new(
                    ErrorKind::UnknownName,
                    format!(
                        "no supervisor `{name}` in scenario `{}` (it has: {})",
                        self.name,
                        names.join(", ")
                    ),
                )
                .in_file(&self.path)
            })
    }

    /// A stable 64-bit hash (FNV-1a) of the scenario text and every data file it reads, so
    /// blessed baselines can tell whether they were made from the same inputs.
    pub fn content_hash(&self) -> Result<u64> {
        let mut h = Fnv::new();
        h.write(self.text.as_bytes());
        for p in self.referenced_files() {
            h.write(files::read_to_string(&p)?.as_bytes());
        }
        Ok(h.finish())
    }

    /// Every data file the scenario names, resolved.
    pub fn referenced_files(&self) -> Vec<PathBuf> {
        let s = &self.spec;
        let mut out = Vec::new();
        if let Some(w) = &s.wind {
            out.push(self.resolve(&w.turbine_table));
        }
        match &s.inputs.wind {
            Some(WindInput::HyconCsv { path, .. }) | Some(WindInput::WhocCsv { path, .. }) => {
                out.push(self.resolve(path))
            }
            _ => {}
        }
        match &s.inputs.solar {
            Some(SolarInput::Srrl { path, .. })
            | Some(SolarInput::Psm3 { path, .. })
            | Some(SolarInput::WeatherCsv { path, .. }) => out.push(self.resolve(path)),
            _ => {}
        }
        match &s.demand {
            DemandSpec::RegaFile { path, .. } | DemandSpec::File { path, .. } => {
                out.push(self.resolve(path))
            }
            _ => {}
        }
        for e in &s.supervisor {
            if let Some(crate::forecast::ForecastSpec::File { path }) = &e.forecast {
                out.push(self.resolve(path));
            }
        }
        out
    }
}

/// FNV-1a, 64 bit.
#[derive(Debug, Clone)]
pub struct Fnv(u64);

impl Fnv {
    /// A fresh hasher.
    pub fn new() -> Self {
        Fnv(0xcbf2_9ce4_8422_2325)
    }
    /// Feeds bytes.
    pub fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= *b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01B3);
        }
    }
    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Default for Fnv {
    fn default() -> Self {
        Self::new()
    }
}

/// Parses an ISO-8601 instant named `field`.
pub fn parse_instant(field: &str, text: &str) -> Result<f64> {
    crate::time::parse_iso8601(text, 0.0, None)
        .map(|p| p.unix_s)
        .map_err(|m| Error::new(ErrorKind::BadTimestamp, m).with_field(field))
}

/// Most plant steps a run may have whatever its budget (2^40: indices stay exact in `f64`).
pub const MAX_STEPS: usize = 1 << 40;

/// Checks that `value` is a positive integer multiple of `dt` (to 1e-9 relative); the multiple.
pub fn require_multiple(field: &str, value: f64, dt: f64) -> Result<usize> {
    require_positive(field, value)?;
    let k = crate::num::round_usize(field, value / dt, MAX_STEPS)?;
    if k < 1 || (k as f64 * dt - value).abs() > 1e-9 * value.max(dt) {
        return Err(Error::invalid(
            field,
            format!("{value} s is not a whole multiple of dt_s = {dt} s"),
        ));
    }
    Ok(k)
}

/// Most `[[measurement_fault]]` entries of a scenario.
pub const MAX_FAULTS: usize = 1000;
/// Most points of a REG-A demand's `base_profile_kw`.
pub const MAX_PROFILE_POINTS: usize = 100_000;

/// Longest name of a scenario, sweep or supervisor, bytes.
pub const NAME_MAX_BYTES: usize = 64;

/// Checks that `name` is an identifier: an ASCII letter, then letters, digits, `_` or `-`, at
/// most [`NAME_MAX_BYTES`] bytes. Names become file and directory names under `--out` and
/// cells of CSV and Markdown tables, so nothing else is allowed in them.
pub fn require_identifier(field: &str, name: &str) -> Result<()> {
    let ok_first = name.chars().next().is_some_and(|c| c.is_ascii_alphabetic());
    let ok_rest = name
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok_first && ok_rest && name.len() <= NAME_MAX_BYTES {
        return Ok(());
    }
    let shown: String = name.chars().take(40).collect();
    let more = if name.chars().count() > 40 { "…" } else { "" };
    Err(Error::invalid(
        field,
        format!(
            "{shown:?}{more} is not a name: use an ASCII letter, then letters, digits, `_` or \
             `-`, at most {NAME_MAX_BYTES} bytes ({} given)",
            name.len()
        ),
    ))
}

fn validate(s: &ScenarioSpec) -> Result<(f64, usize)> {
    // Single-field ranges were checked against `crate::limits` before deserialization; what
    // follows are the rules that relate fields to each other.
    let t = &s.time;
    let t0 = parse_instant("time.start_utc", &t.start_utc)?;
    let n_steps = require_multiple("time.duration_s", t.duration_s, t.dt_s)?;
    if s.measurement_fault.len() > MAX_FAULTS {
        return Err(Error::invalid(
            "measurement_fault",
            format!(
                "{} faults; at most {MAX_FAULTS} (each is checked at every decision)",
                s.measurement_fault.len()
            ),
        ));
    }
    if let DemandSpec::Rega {
        base_profile_kw, ..
    } = &s.demand
        && base_profile_kw.len() > MAX_PROFILE_POINTS
    {
        return Err(Error::invalid(
            "demand.rega.base_profile_kw",
            format!(
                "{} points; at most {MAX_PROFILE_POINTS}",
                base_profile_kw.len()
            ),
        ));
    }
    for (i, f) in s.measurement_fault.iter().enumerate() {
        if f.to_s <= f.from_s {
            return Err(Error::invalid(
                format!("measurement_fault[{i}].to_s"),
                format!("need from_s < to_s, got {} .. {}", f.from_s, f.to_s),
            ));
        }
    }
    require_multiple("time.supervisory_period_s", t.supervisory_period_s, t.dt_s)?;

    if let Some(w) = &s.wind {
        for (name, v) in [
            ("wind.layout_x_m", &w.layout_x_m),
            ("wind.layout_y_m", &w.layout_y_m),
        ] {
            if !v.is_empty() && v.len() != w.n_turbines {
                return Err(Error::invalid(
                    name,
                    format!("has {} entries for {} turbines", v.len(), w.n_turbines),
                ));
            }
        }
        if w.layout_x_m.len() != w.layout_y_m.len() {
            return Err(Error::invalid(
                "wind.layout_y_m",
                "layout_x_m and layout_y_m must both be given",
            ));
        }
        crate::plant::wind::require_rotor_clears_ground(
            "wind.hub_height_m",
            w.rotor_diameter_m,
            w.hub_height_m,
        )?;
        if s.inputs.wind.is_none() {
            return Err(Error::new(
                ErrorKind::MissingKey,
                "the plant has wind but no [inputs.wind.*] table",
            )
            .with_field("inputs.wind"));
        }
    }
    if s.solar.is_some() && s.inputs.solar.is_none() {
        return Err(Error::new(
            ErrorKind::MissingKey,
            "the plant has solar but no [inputs.solar.*] table",
        )
        .with_field("inputs.solar"));
    }
    if let Some(b) = &s.battery {
        b.validate(Some(t.dt_s))
            .map_err(|e| prefix_field(e, "battery"))?;
    }
    validate_wind_input(s)?;
    validate_solar_input(s)?;
    validate_demand(&s.demand, t.duration_s)?;

    let mut names = std::collections::HashSet::new();
    for (i, e) in s.supervisor.iter().enumerate() {
        let f = |k: &str| format!("supervisor[{i}].{k}");
        require_identifier(&f("name"), &e.name)?;
        if !names.insert(e.name.clone()) {
            return Err(Error::invalid(
                f("name"),
                format!("supervisor name `{}` is used twice", e.name),
            ));
        }
        if let Some(p) = e.period_s {
            require_multiple(&f("period_s"), p, t.dt_s)?;
        }
        let kinds = [
            e.rule_based.is_some(),
            e.fo.is_some(),
            e.dispatch.is_some(),
            e.fo_switching.is_some(),
        ];
        let n = kinds.iter().filter(|k| **k).count();
        if n != 1 {
            return Err(Error::new(
                ErrorKind::MissingKey,
                format!(
                    "supervisor `{}` needs exactly one kind table ([supervisor.rule_based], [supervisor.fo], [supervisor.dispatch] or [supervisor.fo_switching]), found {n}",
                    e.name
                ),
            )
            .with_field(f("name")));
        }
        if let Some(r) = &e.rule_based {
            r.validate()
                .map_err(|err| prefix_field(err, &f("rule_based")))?;
            if s.wind.is_none() && s.solar.is_none() {
                return Err(Error::invalid(
                    f("rule_based"),
                    "the rule-based supervisor needs wind or solar (hycon requires one)",
                ));
            }
        }
        if let Some(p) = &e.fo {
            p.validate().map_err(|err| prefix_field(err, &f("fo")))?;
        }
        if let Some(p) = &e.dispatch {
            p.validate()
                .map_err(|err| prefix_field(err, &f("dispatch")))?;
            p.validate_against(t.dt_s)
                .map_err(|err| prefix_field(err, &f("dispatch")))?;
        }
        if let Some(p) = &e.fo_switching {
            p.validate()
                .map_err(|err| prefix_field(err, &f("fo_switching")))?;
            p.milp
                .validate_against(t.dt_s)
                .map_err(|err| prefix_field(err, &f("fo_switching")))?;
        }
        if let Some(fc) = &e.forecast {
            fc.validate()
                .map_err(|err| prefix_field(err, &f("forecast")))?;
        }
    }
    Ok((t0, n_steps))
}

fn prefix_field(mut e: Error, prefix: &str) -> Error {
    e.field = Some(match e.field.take() {
        Some(f) => format!("{prefix}.{f}"),
        None => prefix.to_string(),
    });
    e
}

fn validate_wind_input(s: &ScenarioSpec) -> Result<()> {
    match &s.inputs.wind {
        Some(WindInput::HyconCsv { anchor_utc, .. })
        | Some(WindInput::WhocCsv { anchor_utc, .. }) => {
            if let Some(a) = anchor_utc {
                parse_instant("inputs.wind.anchor_utc", a)?;
            }
        }
        Some(WindInput::Synthetic {
            mean_mps,
            perturbation_mps,
            ..
        }) => {
            if perturbation_mps > mean_mps {
                return Err(Error::invalid(
                    "inputs.wind.synthetic.perturbation_mps",
                    format!("{perturbation_mps} m/s exceeds the mean of {mean_mps} m/s"),
                ));
            }
        }
        Some(WindInput::Constant { .. }) | None => {}
    }
    Ok(())
}

fn validate_solar_input(s: &ScenarioSpec) -> Result<()> {
    match &s.inputs.solar {
        Some(SolarInput::Srrl { anchor_utc, .. })
        | Some(SolarInput::Psm3 { anchor_utc, .. })
        | Some(SolarInput::WeatherCsv { anchor_utc, .. }) => {
            if let Some(a) = anchor_utc {
                parse_instant("inputs.solar.anchor_utc", a)?;
            }
        }
        Some(SolarInput::Constant { .. }) | None => {}
    }
    Ok(())
}

fn validate_demand(d: &DemandSpec, duration_s: f64) -> Result<()> {
    match d {
        DemandSpec::Constant { .. } | DemandSpec::Step { .. } => {}
        DemandSpec::Ramp { start_s, end_s, .. } => {
            if end_s <= start_s {
                return Err(Error::invalid("demand.ramp.end_s", "must be after start_s"));
            }
        }
        DemandSpec::Rega {
            base_profile_kw,
            hold_s,
            ..
        } => {
            if hold_s[1] < hold_s[0] {
                return Err(Error::invalid(
                    "demand.rega.hold_s",
                    "needs [shortest, longest] with shortest <= longest",
                ));
            }
            for (i, p) in base_profile_kw.iter().enumerate() {
                if i > 0 && p[0] <= base_profile_kw[i - 1][0] {
                    return Err(Error::invalid(
                        "demand.rega.base_profile_kw",
                        format!("times must increase (entry {i})"),
                    ));
                }
            }
            if let (Some(first), Some(last)) = (base_profile_kw.first(), base_profile_kw.last())
                && (first[0] > 0.0 || last[0] < duration_s)
            {
                return Err(Error::invalid(
                    "demand.rega.base_profile_kw",
                    format!(
                        "must cover 0 to {duration_s} s, covers {} to {}",
                        first[0], last[0]
                    ),
                ));
            }
        }
        DemandSpec::RegaFile { day_start_utc, .. } => {
            if let Some(d) = day_start_utc {
                parse_instant("demand.rega_file.day_start_utc", d)?;
            }
        }
        DemandSpec::File { anchor_utc, .. } => {
            if let Some(a) = anchor_utc {
                parse_instant("demand.file.anchor_utc", a)?;
            }
        }
    }
    Ok(())
}

/// Converts a TOML parse/deserialize error into an [`Error`] with line and field.
pub(crate) fn toml_error(e: &toml::de::Error, text: &str, path: &Path) -> Error {
    let msg = e.message().trim().to_string();
    let syntax = toml::de::DeTable::parse(text).is_err();
    let kind = if syntax {
        ErrorKind::TomlSyntax
    } else if msg.starts_with("unknown field")
        || msg.starts_with("unexpected keys")
        || msg.starts_with("unknown variant")
    {
        ErrorKind::UnknownKey
    } else if msg.starts_with("missing field") {
        ErrorKind::MissingKey
    } else if msg.starts_with("invalid type") {
        ErrorKind::WrongType
    } else {
        ErrorKind::InvalidValue
    };
    let mut err = Error::new(kind, msg.clone()).in_file(path);
    if let Some(span) = e.span() {
        let line = text[..span.start.min(text.len())].matches('\n').count() + 1;
        err = err.at_line(line);
        // Name the field: from the message when it quotes one, else the key the span sits on.
        let variant = msg.starts_with("unknown variant");
        let quoted = msg
            .split('`')
            .nth(1)
            .filter(|_| matches!(kind, ErrorKind::UnknownKey | ErrorKind::MissingKey))
            .filter(|_| !variant)
            .map(str::to_string);
        // An unknown variant names the value, not the key: the field is the key it was given
        // to (`supervisor[1].fo.mode`, or `demand` for a `[demand.sine]` table).
        let quoted = quoted.or_else(|| variant.then(|| dotted_key_at(text, span.start)).flatten());
        let unexpected = msg
            .strip_prefix("unexpected keys in table: ")
            .and_then(|r| r.split(',').next())
            .map(|s| s.trim().to_string());
        let field = quoted
            .or(unexpected)
            .or_else(|| key_on_line(text, span.start));
        if let Some(f) = field {
            err = err.with_field(f);
        }
    }
    err
}

/// The dotted key (`supervisor[1].fo.mode`) of the `key = value` line containing byte `pos`,
/// from the table header above it (arrays of tables get their index); on a header line, the
/// header's parent table (the key whose variant the header names).
fn dotted_key_at(text: &str, pos: usize) -> Option<String> {
    let pos = (0..=pos.min(text.len()))
        .rev()
        .find(|&i| text.is_char_boundary(i))?;
    let before = &text[..pos];
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[pos..].find('\n').map_or(text.len(), |i| pos + i);
    let line = text[line_start..line_end].trim();
    let header_of = |l: &str| -> Option<String> {
        let l = l.trim();
        l.starts_with('[')
            .then(|| l.trim_matches(|c| c == '[' || c == ']').trim().to_string())
    };
    // The table this line belongs to, with array indices counted up to it.
    let index_path = |header: &str, upto: &str| -> String {
        let mut out = Vec::new();
        let mut prefix = String::new();
        for seg in header.split('.') {
            let seg = seg.trim();
            if !prefix.is_empty() {
                prefix.push('.');
            }
            prefix.push_str(seg);
            let arrays = upto
                .lines()
                .filter(|l| l.trim() == format!("[[{prefix}]]"))
                .count();
            out.push(if arrays > 0 {
                format!("{seg}[{}]", arrays - 1)
            } else {
                seg.to_string()
            });
        }
        out.join(".")
    };
    if let Some(h) = header_of(line) {
        let parent = h.rsplit_once('.').map(|(p, _)| p.to_string())?;
        return Some(index_path(&parent, before));
    }
    let (key, _) = line.split_once('=')?;
    let key = key.trim().trim_matches('"');
    let header = before[..line_start].lines().rev().find_map(header_of);
    Some(match header {
        Some(h) => format!("{}.{key}", index_path(&h, &before[..line_start])),
        None => key.to_string(),
    })
}

/// The key of `key = value` on the line containing byte `pos`, or the table name of a header.
fn key_on_line(text: &str, pos: usize) -> Option<String> {
    let pos = pos.min(text.len());
    let start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    let end = text[pos..].find('\n').map_or(text.len(), |i| pos + i);
    let line = text[start..end].trim();
    if let Some(h) = line.strip_prefix('[') {
        return Some(h.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    }
    let (k, _) = line.split_once('=')?;
    Some(k.trim().trim_matches('"').to_string())
}

/// Places an error in the TOML document `text` read from `path`: the file (unless it names
/// another), and the line of its field's dotted key (`supervisor[1].rule_based.x`) unless it
/// has one.
pub fn locate(mut e: Error, text: &str, path: &Path) -> Error {
    e = e.in_file(path);
    if e.line.is_some() {
        return e;
    }
    if let Some(f) = e.field.clone()
        && let Some(line) = line_of_key(text, &f)
    {
        e = e.at_line(line);
    }
    e
}

/// 1-based line of the key at dotted path `field` (`a.b[2].c`); the nearest enclosing key
/// when the exact key is absent (a missing key is reported at its table).
pub fn line_of_key(text: &str, field: &str) -> Option<usize> {
    let doc = toml::de::DeTable::parse(text).ok()?;
    let mut segs: Vec<(String, Option<usize>)> = Vec::new();
    for part in field.split('.') {
        if let Some((k, rest)) = part.split_once('[') {
            let idx = rest.trim_end_matches(']').parse().ok();
            segs.push((k.to_string(), idx));
        } else {
            segs.push((part.to_string(), None));
        }
    }
    let line_at = |pos: usize| text[..pos.min(text.len())].matches('\n').count() + 1;
    let mut table = doc.get_ref();
    let mut best: Option<usize> = None;
    for (key, idx) in segs {
        let Some((k, v)) = table
            .iter()
            .find(|(k, _)| k.get_ref().as_ref() == key.as_str())
        else {
            return best;
        };
        best = Some(line_at(k.span().start));
        let mut value = v;
        if let Some(i) = idx {
            let Some(el) = value.get_ref().as_array().and_then(|a| a.get(i)) else {
                return best;
            };
            value = el;
            best = Some(line_at(value.span().start));
        }
        match value.get_ref().as_table() {
            Some(t) => table = t,
            None => return best,
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIN: &str = r#"
[time]
start_utc = "2024-06-24T18:00:00Z"
duration_s = 60
dt_s = 1
supervisory_period_s = 1

[demand.constant]
power_kw = 1000
"#;

    fn load(text: &str) -> Result<Scenario> {
        Scenario::from_text(text, Path::new("s.toml"))
    }

    #[test]
    fn minimal_scenario_loads() {
        let s = load(MIN).unwrap();
        assert_eq!(s.n_steps, 60);
        assert_eq!(s.name, "s");
    }

    #[test]
    fn unknown_key_names_line_and_field() {
        let t = MIN.replace("power_kw = 1000", "power_kw = 1000\npowr_kw = 3");
        let e = load(&t).unwrap_err();
        assert_eq!(e.kind, ErrorKind::UnknownKey);
        assert_eq!(e.field.as_deref(), Some("powr_kw"));
        assert_eq!(e.line, Some(10));
    }

    #[test]
    fn wrong_type_names_the_key() {
        let e = load(&MIN.replace("dt_s = 1", "dt_s = \"one\"")).unwrap_err();
        assert_eq!(
            (e.kind, e.field.as_deref(), e.line),
            (ErrorKind::WrongType, Some("dt_s"), Some(5))
        );
    }

    #[test]
    fn semantic_errors_are_located() {
        let e = load(&MIN.replace("supervisory_period_s = 1", "supervisory_period_s = 1.5"))
            .unwrap_err();
        assert_eq!(e.kind, ErrorKind::InvalidValue);
        assert_eq!(e.field.as_deref(), Some("time.supervisory_period_s"));
        assert_eq!(e.line, Some(6));
        let e = load(&MIN.replace("dt_s = 1", "dt_s = -1")).unwrap_err();
        assert_eq!((e.field.as_deref(), e.line), (Some("time.dt_s"), Some(5)));
    }

    #[test]
    fn key_lines_through_arrays() {
        let t = "a = 1\n[[s]]\nname = \"x\"\n[[s]]\nname = \"y\"\n[s.r]\nq = 2\n";
        assert_eq!(line_of_key(t, "s[1].r.q"), Some(7));
        assert_eq!(line_of_key(t, "s[1].r.missing"), Some(6));
        assert_eq!(line_of_key(t, "a"), Some(1));
    }
}
