//! Working with TOML documents: turning parse errors into errors that name the line and the
//! key, finding a dotted key's line, and the checks every format shares (names, instants,
//! whole multiples of the step).

use crate::error::{Error, ErrorKind, Result, require_positive};
use std::path::Path;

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

/// Converts a TOML parse/deserialize error into an [`Error`] with line and field.
pub fn toml_error(e: &toml::de::Error, text: &str, path: &Path) -> Error {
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
    } else if msg.starts_with("invalid type") || msg.starts_with("wanted ") {
        ErrorKind::WrongType
    } else {
        ErrorKind::InvalidValue
    };
    // toml's own words for a choice given as a number or array ("wanted string or table")
    // name no choice; say what is wanted.
    let msg = if msg.starts_with("wanted string or table") {
        "must be one of its named choices, as a quoted string".to_string()
    } else {
        msg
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
        // A quoted key with its table's path: an unknown key is on its own line, a missing
        // one belongs to the table whose header the span sits on.
        let quoted = quoted.map(|q| {
            let path = match kind {
                ErrorKind::UnknownKey if !variant => dotted_key_at(text, span.start)
                    .filter(|d| d == &q || d.ends_with(&format!(".{q}"))),
                ErrorKind::MissingKey => key_path_at(text, span.start, true)
                    .filter(|_| line_is_header(text, span.start))
                    .map(|t| format!("{t}.{q}")),
                _ => None,
            };
            path.unwrap_or(q)
        });
        let unexpected = msg
            .strip_prefix("unexpected keys in table: ")
            .and_then(|r| r.split(',').next())
            .map(|s| s.trim().to_string());
        // Otherwise the key the span sits on, with its table's path (`plant.dynamic_limit.x`,
        // not a bare `x` that several tables may have).
        let field = quoted
            .or(unexpected)
            .or_else(|| dotted_key_at(text, span.start))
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
    key_path_at(text, pos, false)
}

/// [`dotted_key_at`], where on a header line `header_itself` gives the header's own path
/// (`supervisor[1].fo`: the table a missing key belongs to) rather than its parent's.
fn key_path_at(text: &str, pos: usize, header_itself: bool) -> Option<String> {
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
        if header_itself {
            return Some(index_path(&h, &text[..line_end]));
        }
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

/// Whether the line containing byte `pos` is a table header.
fn line_is_header(text: &str, pos: usize) -> bool {
    let pos = pos.min(text.len());
    let start = text[..pos].rfind('\n').map_or(0, |i| i + 1);
    text[start..].trim_start().starts_with('[')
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

/// An error of reading a TOML value (a kind table) as a type, with the key it names: an
/// unknown or missing field, or a wrong type or variant `in `a.b``; `table` is prefixed to it.
pub fn value_error(e: &toml::de::Error, table: &str) -> Error {
    let shown = e.to_string();
    // The message's first line (a nested table's own reader may have appended its `in` path,
    // read from `shown` below).
    let msg = e
        .message()
        .trim()
        .lines()
        .next()
        .unwrap_or("")
        .trim()
        .to_string();
    let quoted = msg.split('`').nth(1).map(str::to_string);
    let at_path = || {
        shown
            .lines()
            .find_map(|l| l.trim().strip_prefix("in `"))
            .map(|l| l.trim_end_matches('`').to_string())
    };
    // A key quoted by the message sits in the table at `in` (`milp`, `qp`), if any.
    let inside = |k: Option<String>| {
        k.map(|k| match at_path() {
            Some(p) if !p.is_empty() => format!("{p}.{k}"),
            _ => k,
        })
    };
    let (kind, key) = if msg.starts_with("unknown field") {
        (ErrorKind::UnknownKey, inside(quoted))
    } else if msg.starts_with("missing field") {
        (ErrorKind::MissingKey, inside(quoted))
    } else if msg.starts_with("invalid type") {
        (ErrorKind::WrongType, at_path())
    } else if msg.starts_with("unknown variant") {
        (ErrorKind::UnknownKey, at_path())
    } else {
        (ErrorKind::InvalidValue, at_path())
    };
    let field = match key {
        Some(k) => format!("{table}.{k}"),
        None => table.to_string(),
    };
    Error::new(kind, msg).with_field(field)
}
