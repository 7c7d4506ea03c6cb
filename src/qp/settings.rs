//! The settings of the QP back ends, as a supervisor's table names them (`backend = "dense"`,
//! `[supervisor.fo.qp]`): declared here, with the solvers that read them, so that every kind
//! embedding an FO (`fo`, `fo_switching`) shares one definition.

use serde::{Deserialize, Serialize};

/// Which QP back end an FO solves its projection with.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Backend {
    /// The exact dense active-set solver (fast default).
    #[default]
    Dense,
    /// Clarabel (interior point), updated in place.
    Clarabel,
}

/// Settings of FO's QP back ends (`[supervisor.fo.qp]`, `[supervisor.fo_switching.qp]`), each
/// defaulted in [`QpSettings::default`] and documented here, after Clarabel's own
/// `DefaultSettings`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(default, deny_unknown_fields)]
pub struct QpSettings {
    /// Iteration cap of the dense active-set back end, constraint additions plus drops
    /// (default 200; a 5-variable problem needs a handful).
    pub dense_max_iter: u32,
    /// Interior-point iteration cap of Clarabel (default 100).
    pub clarabel_max_iter: u32,
    /// Clarabel's absolute and relative gap and its feasibility tolerance, on the problem
    /// scaled to unit magnitude (default 1e-12, much tighter than Clarabel's 1e-8: an
    /// interior-point gap `g` leaves the set points off by about `sqrt(g)`, and the two back
    /// ends must agree to 1e-6).
    pub clarabel_tol: f64,
    /// Clarabel's KKT-ratio tolerance (default 1e-10).
    pub clarabel_tol_ktratio: f64,
    /// The gap and feasibility tolerance of the one retry after a numerical failure (default
    /// 1e-10).
    pub clarabel_retry_tol: f64,
    /// The KKT-ratio tolerance of that retry (default 1e-8).
    pub clarabel_retry_tol_ktratio: f64,
}

impl Default for QpSettings {
    fn default() -> Self {
        QpSettings {
            dense_max_iter: 200,
            clarabel_max_iter: 100,
            clarabel_tol: 1e-12,
            clarabel_tol_ktratio: 1e-10,
            clarabel_retry_tol: 1e-10,
            clarabel_retry_tol_ktratio: 1e-8,
        }
    }
}
