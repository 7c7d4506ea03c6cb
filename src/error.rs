//! Typed errors that name the file, the line and the field at fault.
//!
//! Every user-facing failure of the library is an [`Error`]: a [`ErrorKind`] that tests can match
//! on exactly, plus the location (file, 1-based line, field or column name) and a human message.
//! `Display` renders `file:line: field `name`: message`, omitting the parts that do not apply.

use std::fmt;
use std::path::{Path, PathBuf};

/// What went wrong, independent of where; tests assert on this.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ErrorKind {
    /// A file or directory could not be read or written.
    Io,
    /// The TOML text is not valid TOML.
    TomlSyntax,
    /// A key the format does not know.
    UnknownKey,
    /// A required key is absent.
    MissingKey,
    /// A value has the wrong type (string for number, ...).
    WrongType,
    /// A value is of the right type but not allowed (negative capacity, min > max, ...).
    InvalidValue,
    /// A file has no data rows.
    Empty,
    /// A required CSV column is absent.
    MissingColumn,
    /// A CSV cell is not a number.
    NonNumeric,
    /// A CSV cell or computed value is NaN or infinite.
    NonFinite,
    /// A value lies outside its physical range.
    OutOfRange,
    /// Time stamps are not strictly increasing.
    TimeNotIncreasing,
    /// Two rows have the same time stamp.
    DuplicateTime,
    /// Consecutive time stamps are further apart than allowed.
    Gap,
    /// The data do not cover the simulated period.
    Coverage,
    /// A time stamp cannot be parsed.
    BadTimestamp,
    /// A CSV row has the wrong number of cells or is otherwise malformed.
    MalformedRow,
    /// A supervisor, scenario or other name is not known.
    UnknownName,
    /// A solver failed in a way the caller cannot fall back from.
    Solver,
    /// A broken internal invariant (a bug, reported rather than panicking).
    Internal,
}

/// An error with its location.
#[derive(Debug, Clone, PartialEq)]
pub struct Error {
    /// What went wrong.
    pub kind: ErrorKind,
    /// The file at fault, when there is one.
    pub path: Option<PathBuf>,
    /// The 1-based line in that file, when known.
    pub line: Option<usize>,
    /// The field, key or column at fault, when known.
    pub field: Option<String>,
    /// A human explanation.
    pub message: String,
}

/// Shorthand for results of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl Error {
    /// A new error of `kind` with a message and no location.
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        Error {
            kind,
            path: None,
            line: None,
            field: None,
            message: message.into(),
        }
    }

    /// Sets the file (keeps an already set one: the innermost location wins).
    pub fn in_file(mut self, path: impl AsRef<Path>) -> Self {
        if self.path.is_none() {
            self.path = Some(path.as_ref().to_path_buf());
        }
        self
    }

    /// Sets the 1-based line (keeps an already set one).
    pub fn at_line(mut self, line: usize) -> Self {
        if self.line.is_none() {
            self.line = Some(line);
        }
        self
    }

    /// Sets the field (keeps an already set one).
    pub fn with_field(mut self, field: impl Into<String>) -> Self {
        if self.field.is_none() {
            self.field = Some(field.into());
        }
        self
    }

    /// An I/O error on `path`.
    pub fn io(path: impl AsRef<Path>, err: &std::io::Error) -> Self {
        Error::new(ErrorKind::Io, err.to_string()).in_file(path)
    }

    /// An invalid value for `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Error::new(ErrorKind::InvalidValue, message).with_field(field)
    }

    /// A broken internal invariant.
    pub fn internal(message: impl Into<String>) -> Self {
        Error::new(ErrorKind::Internal, message)
    }
}

/// `s` with control characters escaped (`\n`, `\u{0}`), so that an error stays one line
/// whatever the input it quotes (a file name, a CSV header, a cell).
fn one_line(s: &str) -> std::borrow::Cow<'_, str> {
    if s.chars().any(char::is_control) {
        s.chars()
            .map(|c| {
                if c.is_control() {
                    c.escape_debug().to_string()
                } else {
                    c.to_string()
                }
            })
            .collect::<String>()
            .into()
    } else {
        s.into()
    }
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut wrote = false;
        if let Some(p) = &self.path {
            write!(f, "{}", one_line(&p.display().to_string()))?;
            if let Some(l) = self.line {
                write!(f, ":{l}")?;
            }
            wrote = true;
        } else if let Some(l) = self.line {
            write!(f, "line {l}")?;
            wrote = true;
        }
        if let Some(field) = &self.field {
            if wrote {
                write!(f, ": ")?;
            }
            write!(f, "field `{}`", one_line(field))?;
            wrote = true;
        }
        if wrote {
            write!(f, ": ")?;
        }
        write!(f, "{}", one_line(&self.message))
    }
}

impl std::error::Error for Error {}

/// The 1-based line of the last key of `field` (`a.b[2]` → `"b"`) in a JSON text.
pub fn json_line(text: &str, field: &str) -> Option<usize> {
    let key = field.rsplit('.').next().unwrap_or(field);
    json_line_of_key(text, key.split('[').next().unwrap_or(key))
}

/// The 1-based line of the first occurrence of `"key"` in a JSON text (for messages).
pub fn json_line_of_key(text: &str, key: &str) -> Option<usize> {
    let needle = format!("\"{key}\"");
    let pos = text.find(&needle)?;
    Some(text[..pos].matches('\n').count() + 1)
}

/// Rejects a non-finite value with an error naming `field`.
pub fn require_finite(field: &str, value: f64) -> Result<f64> {
    if value.is_finite() {
        Ok(value)
    } else {
        Err(
            Error::new(ErrorKind::NonFinite, format!("must be finite, got {value}"))
                .with_field(field),
        )
    }
}

/// Rejects a value that is not finite and strictly positive.
pub fn require_positive(field: &str, value: f64) -> Result<f64> {
    require_finite(field, value)?;
    if value > 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(field, format!("must be > 0, got {value}")))
    }
}

/// Rejects a value that is not finite and non-negative.
pub fn require_non_negative(field: &str, value: f64) -> Result<f64> {
    require_finite(field, value)?;
    if value >= 0.0 {
        Ok(value)
    } else {
        Err(Error::invalid(field, format!("must be >= 0, got {value}")))
    }
}

/// Rejects a value outside the closed interval `[lo, hi]`.
pub fn require_in(field: &str, value: f64, lo: f64, hi: f64) -> Result<f64> {
    require_finite(field, value)?;
    if (lo..=hi).contains(&value) {
        Ok(value)
    } else {
        Err(Error::invalid(
            field,
            format!(
                "must lie in [{}, {}], got {}",
                short(lo),
                short(hi),
                short(value)
            ),
        ))
    }
}

/// A number for a message: plain when moderate, in exponent form when huge or tiny.
pub fn short(v: f64) -> String {
    if v != 0.0 && !(1e-6..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn display_names_every_part() {
        let e = Error::new(ErrorKind::NonNumeric, "not a number: \"x\"")
            .in_file("a/b.csv")
            .at_line(7)
            .with_field("ws_mean");
        assert_eq!(
            e.to_string(),
            "a/b.csv:7: field `ws_mean`: not a number: \"x\""
        );
        let e = Error::invalid("dt_s", "must be > 0");
        assert_eq!(e.to_string(), "field `dt_s`: must be > 0");
    }

    #[test]
    fn messages_stay_on_one_line() {
        let e = Error::new(ErrorKind::MissingColumn, "no column `a\nb`").with_field("a\u{0}b");
        assert_eq!(e.to_string(), "field `a\\0b`: no column `a\\nb`");
    }

    #[test]
    fn innermost_location_wins() {
        let e = Error::new(ErrorKind::Io, "x")
            .in_file("inner")
            .in_file("outer")
            .at_line(2)
            .at_line(9);
        assert_eq!(e.path.as_deref(), Some(Path::new("inner")));
        assert_eq!(e.line, Some(2));
    }
}
