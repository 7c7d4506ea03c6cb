//! Scenarios: TOML files parsed into a validated [`Scenario`], whose errors name file, line and
//! field; and the [`Inputs`] (weather and demand on the simulation grid) built from them.

mod inputs;
pub mod spec;

pub use inputs::{InputStream, Inputs, build_inputs};
pub use spec::*;

use crate::error::{Error, ErrorKind, Result, require_finite, require_in, require_positive};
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
        let text = files::read_to_string(path)?;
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
        let spec: ScenarioSpec = toml::from_str(text).map_err(|e| toml_error(&e, text, path))?;
        let base_dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        let name = spec.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "scenario".into())
        });
        let located = |e: Error| locate(e, text, path);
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
        (p / self.spec.time.dt_s).round() as usize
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

/// Checks that `value` is a positive integer multiple of `dt` (to 1e-9 relative).
fn require_multiple(field: &str, value: f64, dt: f64) -> Result<usize> {
    require_positive(field, value)?;
    let k = (value / dt).round();
    if k < 1.0 || (k * dt - value).abs() > 1e-9 * value.max(dt) {
        return Err(Error::invalid(
            field,
            format!("{value} s is not a whole multiple of dt_s = {dt} s"),
        ));
    }
    Ok(k as usize)
}

fn validate(s: &ScenarioSpec) -> Result<(f64, usize)> {
    let t = &s.time;
    let t0 = parse_instant("time.start_utc", &t.start_utc)?;
    require_positive("time.dt_s", t.dt_s)?;
    require_positive("time.duration_s", t.duration_s)?;
    let n_steps = require_multiple("time.duration_s", t.duration_s, t.dt_s)?;
    for (i, f) in s.measurement_fault.iter().enumerate() {
        let field = format!("measurement_fault[{i}].from_s");
        if !(f.from_s.is_finite() && f.to_s.is_finite() && f.from_s >= 0.0 && f.to_s > f.from_s) {
            return Err(Error::invalid(
                field,
                format!("need 0 <= from_s < to_s, got {} .. {}", f.from_s, f.to_s),
            ));
        }
    }
    require_multiple("time.supervisory_period_s", t.supervisory_period_s, t.dt_s)?;
    if n_steps > 200_000_000 {
        return Err(Error::invalid(
            "time.duration_s",
            format!("{n_steps} steps is more than 2e8"),
        ));
    }

    if let Some(w) = &s.wind {
        if w.n_turbines == 0 {
            return Err(Error::invalid("wind.n_turbines", "must be at least 1"));
        }
        require_positive("wind.rotor_diameter_m", w.rotor_diameter_m)?;
        require_positive("wind.hub_height_m", w.hub_height_m)?;
        require_positive("wind.filter_tau_s", w.filter_tau_s)?;
        if let Some(r) = w.rating_kw {
            require_positive("wind.rating_kw", r)?;
        }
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
            for x in v.iter() {
                require_finite(name, *x)?;
            }
        }
        if w.layout_x_m.len() != w.layout_y_m.len() {
            return Err(Error::invalid(
                "wind.layout_y_m",
                "layout_x_m and layout_y_m must both be given",
            ));
        }
        if s.inputs.wind.is_none() {
            return Err(Error::new(
                ErrorKind::MissingKey,
                "the plant has wind but no [inputs.wind.*] table",
            )
            .with_field("inputs.wind"));
        }
    }
    if let Some(p) = &s.solar {
        require_positive("solar.capacity_dc_kw", p.capacity_dc_kw)?;
        require_positive("solar.dc_ac_ratio", p.dc_ac_ratio)?;
        require_in("solar.latitude_deg", p.latitude_deg, -90.0, 90.0)?;
        require_in("solar.longitude_deg", p.longitude_deg, -180.0, 180.0)?;
        require_in("solar.elevation_m", p.elevation_m, -500.0, 9000.0)?;
        require_in("solar.tilt_deg", p.tilt_deg, 0.0, 90.0)?;
        require_in("solar.azimuth_deg", p.azimuth_deg, 0.0, 360.0)?;
        require_in("solar.gcr", p.gcr, 0.01, 0.99)?;
        require_in("solar.losses_pct", p.losses_pct, 0.0, 99.0)?;
        require_in(
            "solar.inverter_efficiency_pct",
            p.inverter_efficiency_pct,
            1.0,
            100.0,
        )?;
        require_in(
            "solar.temp_coefficient_per_c",
            p.temp_coefficient_per_c,
            -0.05,
            0.0,
        )?;
        if s.inputs.solar.is_none() {
            return Err(Error::new(
                ErrorKind::MissingKey,
                "the plant has solar but no [inputs.solar.*] table",
            )
            .with_field("inputs.solar"));
        }
    }
    if let Some(b) = &s.battery {
        require_positive("battery.charge_rate_kw", b.charge_rate_kw)?;
        require_positive("battery.discharge_rate_kw", b.discharge_rate_kw)?;
        require_positive("battery.energy_kwh", b.energy_kwh)?;
        require_in("battery.soc_min", b.soc_min, 0.0, 1.0)?;
        require_in("battery.soc_max", b.soc_max, 0.0, 1.0)?;
        if b.soc_min >= b.soc_max {
            return Err(Error::invalid(
                "battery.soc_min",
                format!(
                    "soc_min = {} must be below soc_max = {}",
                    b.soc_min, b.soc_max
                ),
            ));
        }
        require_finite("battery.soc_initial", b.soc_initial)?;
        if b.soc_initial < b.soc_min || b.soc_initial > b.soc_max {
            return Err(Error::invalid(
                "battery.soc_initial",
                format!(
                    "{} lies outside [soc_min, soc_max] = [{}, {}]",
                    b.soc_initial, b.soc_min, b.soc_max
                ),
            ));
        }
        if b.roundtrip_efficiency <= 0.0
            || b.roundtrip_efficiency > 1.0
            || !b.roundtrip_efficiency.is_finite()
        {
            return Err(Error::invalid(
                "battery.roundtrip_efficiency",
                format!("must lie in (0, 1], got {}", b.roundtrip_efficiency),
            ));
        }
        for (n, v) in [
            ("battery.ramp_up_kw_per_s", b.ramp_up_kw_per_s),
            ("battery.ramp_down_kw_per_s", b.ramp_down_kw_per_s),
            ("battery.self_discharge_tau_s", b.self_discharge_tau_s),
        ] {
            if let Some(v) = v {
                require_positive(n, v)?;
            }
        }
    }
    if let Some(g) = s.inputs.max_gap_s {
        require_positive("inputs.max_gap_s", g)?;
    }
    validate_wind_input(s)?;
    validate_solar_input(s)?;
    validate_demand(&s.demand, t.duration_s)?;

    let mut names = std::collections::HashSet::new();
    for (i, e) in s.supervisor.iter().enumerate() {
        let f = |k: &str| format!("supervisor[{i}].{k}");
        if e.name.trim().is_empty() || e.name.contains(['/', '\\', ',', '"']) {
            return Err(Error::invalid(
                f("name"),
                format!("{:?} is not a usable name", e.name),
            ));
        }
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
        }
        if let Some(p) = &e.fo {
            p.validate().map_err(|err| prefix_field(err, &f("fo")))?;
        }
        if let Some(p) = &e.dispatch {
            p.validate()
                .map_err(|err| prefix_field(err, &f("dispatch")))?;
        }
        if let Some(p) = &e.fo_switching {
            p.validate()
                .map_err(|err| prefix_field(err, &f("fo_switching")))?;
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
            perturbation_period_s,
            jitter_fraction,
            sample_period_s,
            direction_deg,
        }) => {
            let p = "inputs.wind.synthetic";
            require_in(&format!("{p}.mean_mps"), *mean_mps, 0.0, 40.0)?;
            require_in(
                &format!("{p}.perturbation_mps"),
                *perturbation_mps,
                0.0,
                *mean_mps,
            )?;
            require_positive(
                &format!("{p}.perturbation_period_s"),
                *perturbation_period_s,
            )?;
            require_in(&format!("{p}.jitter_fraction"), *jitter_fraction, 0.0, 0.5)?;
            require_positive(&format!("{p}.sample_period_s"), *sample_period_s)?;
            require_in(&format!("{p}.direction_deg"), *direction_deg, 0.0, 360.0)?;
        }
        Some(WindInput::Constant {
            speed_mps,
            direction_deg,
        }) => {
            require_in("inputs.wind.constant.speed_mps", *speed_mps, 0.0, 70.0)?;
            require_in(
                "inputs.wind.constant.direction_deg",
                *direction_deg,
                0.0,
                360.0,
            )?;
        }
        None => {}
    }
    Ok(())
}

fn validate_solar_input(s: &ScenarioSpec) -> Result<()> {
    match &s.inputs.solar {
        Some(SolarInput::Srrl {
            utc_offset_override_h,
            anchor_utc,
            ..
        })
        | Some(SolarInput::Psm3 {
            utc_offset_override_h,
            anchor_utc,
            ..
        })
        | Some(SolarInput::WeatherCsv {
            utc_offset_override_h,
            anchor_utc,
            ..
        }) => {
            if let Some(h) = utc_offset_override_h {
                require_in("inputs.solar.utc_offset_override_h", *h, -14.0, 14.0)?;
            }
            if let Some(a) = anchor_utc {
                parse_instant("inputs.solar.anchor_utc", a)?;
            }
        }
        Some(SolarInput::Constant {
            ghi_w_m2,
            dni_w_m2,
            dhi_w_m2,
            air_temp_c,
            wind_speed_mps,
        }) => {
            require_in(
                "inputs.solar.constant.wind_speed_mps",
                *wind_speed_mps,
                0.0,
                70.0,
            )?;
            let p = "inputs.solar.constant";
            require_in(&format!("{p}.ghi_w_m2"), *ghi_w_m2, 0.0, 1500.0)?;
            require_in(&format!("{p}.dni_w_m2"), *dni_w_m2, 0.0, 1500.0)?;
            require_in(&format!("{p}.dhi_w_m2"), *dhi_w_m2, 0.0, 1500.0)?;
            require_in(&format!("{p}.air_temp_c"), *air_temp_c, -60.0, 60.0)?;
        }
        None => {}
    }
    Ok(())
}

fn validate_demand(d: &DemandSpec, duration_s: f64) -> Result<()> {
    let nn = crate::error::require_non_negative;
    match d {
        DemandSpec::Constant { power_kw } => {
            nn("demand.constant.power_kw", *power_kw)?;
        }
        DemandSpec::Step {
            before_kw,
            after_kw,
            at_s,
        } => {
            nn("demand.step.before_kw", *before_kw)?;
            nn("demand.step.after_kw", *after_kw)?;
            require_finite("demand.step.at_s", *at_s)?;
        }
        DemandSpec::Ramp {
            from_kw,
            to_kw,
            start_s,
            end_s,
        } => {
            nn("demand.ramp.from_kw", *from_kw)?;
            nn("demand.ramp.to_kw", *to_kw)?;
            require_finite("demand.ramp.start_s", *start_s)?;
            require_finite("demand.ramp.end_s", *end_s)?;
            if end_s <= start_s {
                return Err(Error::invalid("demand.ramp.end_s", "must be after start_s"));
            }
        }
        DemandSpec::Rega {
            base_kw,
            band_kw,
            base_profile_kw,
            bias,
            hold_s,
            full_swing_s,
            ..
        } => {
            nn("demand.rega.base_kw", *base_kw)?;
            nn("demand.rega.band_kw", *band_kw)?;
            if let Some(b) = bias {
                require_in("demand.rega.bias", *b, -1.0, 1.0)?;
            }
            require_positive("demand.rega.hold_s", hold_s[0])?;
            if hold_s[1] < hold_s[0] || !hold_s[1].is_finite() {
                return Err(Error::invalid(
                    "demand.rega.hold_s",
                    "needs [shortest, longest] with shortest <= longest",
                ));
            }
            require_positive("demand.rega.full_swing_s", *full_swing_s)?;
            for (i, p) in base_profile_kw.iter().enumerate() {
                require_finite("demand.rega.base_profile_kw", p[0])?;
                nn("demand.rega.base_profile_kw", p[1])?;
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
        DemandSpec::RegaFile {
            base_kw,
            band_kw,
            day_start_utc,
            ..
        } => {
            nn("demand.rega_file.base_kw", *base_kw)?;
            nn("demand.rega_file.band_kw", *band_kw)?;
            if let Some(d) = day_start_utc {
                parse_instant("demand.rega_file.day_start_utc", d)?;
            }
        }
        DemandSpec::File {
            anchor_utc, scale, ..
        } => {
            require_positive("demand.file.scale", *scale)?;
            if let Some(a) = anchor_utc {
                parse_instant("demand.file.anchor_utc", a)?;
            }
        }
    }
    Ok(())
}

/// Converts a TOML parse/deserialize error into an [`Error`] with line and field.
fn toml_error(e: &toml::de::Error, text: &str, path: &Path) -> Error {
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
        let quoted = msg
            .split('`')
            .nth(1)
            .filter(|_| matches!(kind, ErrorKind::UnknownKey | ErrorKind::MissingKey))
            .map(str::to_string);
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

/// Fills in the line of an error whose field is a dotted path like `supervisor[1].rule_based.x`.
fn locate(mut e: Error, text: &str, path: &Path) -> Error {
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
