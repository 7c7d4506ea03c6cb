//! Scenarios: TOML files parsed into a validated [`Scenario`], whose errors name file, line and
//! field; and the [`Inputs`] (weather and demand on the simulation grid) built from them.

mod inputs;
/// The scenario format's types (they live in [`crate::config`]).
pub mod spec {
    pub use crate::config::*;
}

pub use inputs::{DynamicLimit, InputStream, Inputs, build_inputs};

/// Simulated time an input window of a streamed run advances by, s.
pub const STREAM_SEGMENT_S: f64 = 86_400.0;
pub use crate::config::*;

use crate::error::{Error, ErrorKind, Result};
use crate::files;
use std::path::Path;

/// The scenario's top-level keys that hold one table (`supervisor` and `measurement_fault`
/// hold arrays of tables, checked with their kinds).
const TABLE_KEYS: &[&str] = &[
    "time", "wind", "solar", "battery", "plant", "inputs", "demand", "output", "budget",
];

/// Name of the built-in default scenario (used when no scenario is given).
pub const DEFAULT_SCENARIO: &str = "paper_charging";

/// The base point of a regulation-signal demand (`[demand.rega]`, `[demand.rega_file]`): the
/// demand is `base + band × signal`, and PJM scores the deviation from this base, not from an
/// hourly mean.
#[derive(Debug, Clone, PartialEq)]
pub struct RegulationBase {
    base_kw: f64,
    profile_t_s: Vec<f64>,
    profile_kw: Vec<f64>,
    period_s: Option<f64>,
}

impl RegulationBase {
    /// The base at `t_s` after the run's start, kW (the profile when there is one, repeated
    /// with its period or held at its ends; else the constant base).
    pub fn at(&self, t_s: f64) -> f64 {
        let (pt, pv) = (&self.profile_t_s, &self.profile_kw);
        if pt.is_empty() {
            return self.base_kw;
        }
        let tp = self.period_s.map_or(t_s, |p| t_s.rem_euclid(p));
        crate::interp::interp_table(pt, pv, tp, pv[0], pv[pv.len() - 1])
    }
}

impl Scenario {
    /// Loads a scenario file (or the embedded copy, for `<builtin>/...` paths).
    pub fn load(path: &Path) -> Result<Scenario> {
        let text = files::read_document(path)?;
        Self::from_text(&text, path)
    }

    /// The regulation base of the demand, when the demand is a regulation signal around one.
    pub fn regulation_base(&self) -> Option<RegulationBase> {
        match &self.spec.demand {
            DemandSpec::Rega {
                base_kw,
                base_profile_kw,
                profile_period_s,
                ..
            } => Some(RegulationBase {
                base_kw: *base_kw,
                profile_t_s: base_profile_kw.iter().map(|p| p[0]).collect(),
                profile_kw: base_profile_kw.iter().map(|p| p[1]).collect(),
                period_s: *profile_period_s,
            }),
            DemandSpec::RegaFile { base_kw, .. } => Some(RegulationBase {
                base_kw: *base_kw,
                profile_t_s: Vec::new(),
                profile_kw: Vec::new(),
                period_s: None,
            }),
            _ => None,
        }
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
        // serde would also build these structs from an array (`plant = [-1e9, true]`), which
        // the range check, walking tables, would not see: only tables are accepted.
        for key in TABLE_KEYS {
            if let Some(v) = doc.get(*key)
                && !v.is_table()
            {
                return Err(located(
                    Error::new(ErrorKind::WrongType, "must be a table").with_field(*key),
                ));
            }
        }
        crate::limits::check_toml(crate::supervisor::registry::scenario_ranges(), &doc)
            .map_err(located)?;
        let spec: ScenarioSpec = toml::from_str(text).map_err(|e| toml_error(&e, text, path))?;
        // Once more on the typed scenario, serialized back (every struct a table): a nested
        // struct written as an array (`[wind] wake = [...]`) reaches its declared ranges too.
        crate::limits::check_serialized(crate::supervisor::registry::scenario_ranges(), &spec, "")
            .map_err(located)?;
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
        let sc = Scenario {
            name,
            path: path.to_path_buf(),
            base_dir,
            text: text.to_string(),
            spec,
            t0_unix_s,
            n_steps,
        };
        sc.check_files()?;
        Ok(sc)
    }
}

/// Every declared range as Markdown (what `hwb ranges` prints and the book shows): scenario
/// files with every kind's table, the other documents, and the saved states by kind.
pub fn ranges_markdown() -> String {
    use crate::supervisor::registry;
    let states = registry::all_state_ranges();
    let mut docs = vec![("scenario files", registry::scenario_ranges())];
    docs.extend(
        crate::limits::Doc::ALL
            .iter()
            .map(|d| (d.title(), d.ranges())),
    );
    docs.push(("`hwb decide --state` (by supervisor kind)", &states));
    crate::limits::markdown(&docs)
}

/// Most `[[measurement_fault]]` entries of a scenario.
pub const MAX_FAULTS: usize = 1000;
/// Most points of a REG-A demand's `base_profile_kw`.
pub const MAX_PROFILE_POINTS: usize = 100_000;

fn validate(s: &ScenarioSpec) -> Result<(f64, usize)> {
    // Single-field ranges were checked against `crate::limits` before deserialization; what
    // follows are the rules that relate fields to each other.
    let t = &s.time;
    let t0 = parse_instant("time.start_utc", &t.start_utc)?;
    let n_steps = require_multiple("time.duration_s", t.duration_s, t.dt_s)?;
    if t.warmup_s >= t.duration_s {
        return Err(Error::invalid(
            "time.warmup_s",
            format!(
                "a warm-up of {} s leaves nothing of the {} s run to score",
                t.warmup_s, t.duration_s
            ),
        ));
    }
    if s.plant.enforce && s.plant.interconnect_limit_kw.is_none() && s.plant.dynamic_limit.is_none()
    {
        return Err(Error::invalid(
            "plant.enforce",
            "clips the export at the interconnect limit, but [plant] sets none \
             (interconnect_limit_kw or [plant.dynamic_limit])",
        ));
    }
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
        // Without a demand and a limit there is no reference: only some kinds run.
        if matches!(s.demand, DemandSpec::None)
            && s.plant.interconnect_limit_kw.is_none()
            && s.plant.dynamic_limit.is_none()
        {
            crate::supervisor::registry::require_reference(e)
                .map_err(|err| prefix_field(err, &format!("supervisor[{i}]")))?;
        }
        // The kind's own table and its rules: the supervisor registry's.
        crate::supervisor::registry::validate(e, s)
            .map_err(|err| prefix_field(err, &format!("supervisor[{i}]")))?;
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
        Some(WindInput::Constant { .. }) | Some(WindInput::NsrdbYear { .. }) | None => {}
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
        Some(SolarInput::Constant { .. }) | Some(SolarInput::NsrdbYear { .. }) | None => {}
    }
    Ok(())
}

fn validate_demand(d: &DemandSpec, duration_s: f64) -> Result<()> {
    match d {
        DemandSpec::None | DemandSpec::Constant { .. } | DemandSpec::Step { .. } => {}
        DemandSpec::Ramp { start_s, end_s, .. } => {
            if end_s <= start_s {
                return Err(Error::invalid("demand.ramp.end_s", "must be after start_s"));
            }
        }
        DemandSpec::Rega {
            base_profile_kw,
            profile_period_s,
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
            if profile_period_s.is_some() && base_profile_kw.is_empty() {
                return Err(Error::invalid(
                    "demand.rega.profile_period_s",
                    "repeats `base_profile_kw`, which is not given",
                ));
            }
            // A repeating profile covers one period; a held one the whole run.
            let span = profile_period_s.unwrap_or(duration_s);
            if let (Some(first), Some(last)) = (base_profile_kw.first(), base_profile_kw.last())
                && (first[0] > 0.0 || last[0] < span)
            {
                return Err(Error::invalid(
                    "demand.rega.base_profile_kw",
                    format!(
                        "must cover 0 to {span} s, covers {} to {}",
                        first[0], last[0]
                    ),
                ));
            }
            if let (Some(p), Some(last)) = (profile_period_s, base_profile_kw.last())
                && last[0] > *p
            {
                return Err(Error::invalid(
                    "demand.rega.base_profile_kw",
                    format!("ends at {} s, after its period of {p} s", last[0]),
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
            (ErrorKind::WrongType, Some("time.dt_s"), Some(5))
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
