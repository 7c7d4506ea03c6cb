//! What the registry asks of the FO kind: its table's ranges, build, cost (the budget's
//! per-decision work of each QP back end) and search space with its stability limit.

use super::params::{GAINS_RANGES, RANGES, STATE_RANGES};
use super::{Fo, FoGains, FoMode, FoParams};
use crate::config::ScenarioSpec;
use crate::error::Result;
use crate::qp::{Backend, QpSettings};
use crate::supervisor::Supervisor;
use crate::supervisor::registry::{self, Dim, Kind, KindCost, KindParams, Scale, dim};

/// `[supervisor.fo]`.
pub static KIND: Kind = Kind {
    name: "fo",
    reads_forecasts: false,
    parse: registry::parse::<FoParams>,
    without_reference: None,
    example: "mode = \"charging\"\nqr = 0.3\nqb = 10.0\n",
    ranges: &[("", RANGES), ("", GAINS_RANGES)],
    state_ranges: STATE_RANGES,
    model_factors: &[
        ("wind_efficiency", "wind_efficiency"),
        ("solar_derate", "solar_derate"),
    ],
};

/// Work per decision of FO on the dense QP (0.25–0.5 µs), in the budget's component-steps.
pub const DECISION_WORK_DENSE: f64 = 20.0;
/// Work per decision of FO on Clarabel (≈ 27 µs).
pub const DECISION_WORK_CLARABEL: f64 = 1_000.0;

/// The work of one FO decision with `gains`, component-steps: the back end's declared cost at
/// its default iteration cap, scaled up with a larger cap (it may iterate that much more).
pub fn decision_work(gains: &FoGains) -> f64 {
    let d = QpSettings::default();
    let (work, cap, cap0) = match gains.backend {
        Backend::Clarabel => (
            DECISION_WORK_CLARABEL,
            gains.qp.clarabel_max_iter,
            d.clarabel_max_iter,
        ),
        Backend::Dense => (
            DECISION_WORK_DENSE,
            gains.qp.dense_max_iter,
            d.dense_max_iter,
        ),
    };
    work * (f64::from(cap) / f64::from(cap0)).max(1.0)
}

/// What a tuner may change in FO: the control and CBF gains and the two cost weights.
const SPACE: &[Dim] = &[
    dim("eta", 0.05, 1.0, Scale::Log),
    dim("beta", 0.01, 10.0, Scale::Log),
    dim("qr", 1e-4, 10.0, Scale::Log),
    dim("qb", 1e-3, 1e3, Scale::Log),
];

/// FO's discrete stability limits at Euler step `dt_s` with `n_free` free load-path inputs:
/// near the optimum the tracking error evolves as `e(k+1) = (1 - dt eta Qr n) e(k)`, which
/// oscillates with growing amplitude once `dt eta Qr n >= 2`; and `dt eta beta > 1` lets the
/// discrete CBF update overshoot a bound. (The same limits the supervisor warns of at reset.)
pub fn stable(
    dt_s: f64,
    eta: f64,
    qr: f64,
    beta: f64,
    n_free: usize,
) -> std::result::Result<(), String> {
    let k = dt_s * eta * qr * n_free as f64;
    if k >= 2.0 {
        return Err(format!(
            "dt*eta*Qr*n_free = {k:.3} >= 2 (unstable tracking)"
        ));
    }
    let c = dt_s * eta * beta;
    if c > 1.0 {
        return Err(format!("dt*eta*beta = {c:.3} > 1 (CBF overshoot)"));
    }
    Ok(())
}

impl KindParams for FoParams {
    fn validate(&self, _spec: &ScenarioSpec) -> Result<()> {
        FoParams::validate(self)
    }
    fn build(&self, name: &str) -> Box<dyn Supervisor> {
        Box::new(Fo::new(name, self.clone()))
    }
    fn cost(&self, _spec: &ScenarioSpec) -> KindCost {
        KindCost {
            decision_work: decision_work(&self.gains),
            lookahead_key: "backend",
            ..KindCost::default()
        }
    }
    fn search_space(&self) -> &'static [Dim] {
        SPACE
    }
    fn admits(&self, candidate: &[f64], period_s: f64) -> std::result::Result<(), String> {
        let [eta, beta, qr, _qb] = candidate else {
            return Err(format!(
                "{} values for {} dimensions",
                candidate.len(),
                SPACE.len()
            ));
        };
        let mode: FoMode = self.mode;
        stable(
            self.dt_s.unwrap_or(period_s),
            *eta,
            *qr,
            *beta,
            mode.load_inputs(),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_stability_limit_refuses_what_the_supervisor_warns_of() {
        let p: FoParams = toml::from_str(KIND.example).unwrap();
        // Charging: two free load inputs. dt 1 s, eta 0.95: Qr < 2 / 1.9 = 1.0526.
        assert!(p.admits(&[0.95, 0.5, 1.05, 10.0], 1.0).is_ok());
        let e = p.admits(&[0.95, 0.5, 1.06, 10.0], 1.0).unwrap_err();
        assert!(e.contains(">= 2"), "{e}");
        assert!(p.admits(&[0.95, 1.06, 0.3, 10.0], 1.0).is_err());
        assert!(p.admits(&[0.95, 0.5, 0.3], 1.0).is_err());
    }
}
