//! Choices of the plant models that scenario tables name (PVWatts module, QP back end).

use serde::{Deserialize, Serialize};

/// PVWatts module types.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ModuleType {
    /// Standard crystalline silicon (PVWatts 0).
    #[default]
    Standard,
    /// Premium (PVWatts 1).
    Premium,
    /// Thin film (PVWatts 2).
    ThinFilm,
}

/// Which back end to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// The exact dense active-set solver (fast default).
    #[default]
    Dense,
    /// Clarabel (interior point), updated in place.
    Clarabel,
}
