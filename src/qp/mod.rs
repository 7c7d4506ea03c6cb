//! The small QP of feedback optimization and its two back ends.
//!
//! Every FO step solves a Euclidean projection: `min ||theta - target||^2` subject to linear
//! inequalities `a . theta <= b` and equalities `a . theta = b`, in five variables. Two back ends
//! sit behind [`QpSolver`]:
//! - [`DenseQp`]: an exact dual active-set method (Goldfarb & Idnani 1983) specialised to the
//!   identity Hessian, on the stack, no allocation — the fast default;
//! - [`ClarabelQp`]: the interior-point solver Clarabel, built once and updated in place
//!   (`update_q`, `update_b`, presolve off) while the constraint structure stays the same — the
//!   general reference.

mod clarabel_backend;
mod dense;
mod settings;

pub use clarabel_backend::{ClarabelQp, clarabel_settings};
pub use dense::DenseQp;
pub use settings::{Backend, QpSettings};

/// Number of variables.
pub const N: usize = 5;
/// Capacity for inequality rows.
pub const MAX_INEQ: usize = 32;
/// Capacity for equality rows.
pub const MAX_EQ: usize = 5;

/// One linear row `a . theta <= b` (or `= b` for an equality).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Row {
    /// Coefficients.
    pub a: [f64; N],
    /// Right-hand side.
    pub b: f64,
}

/// A projection QP with fixed-capacity storage (no heap in the control loop).
#[derive(Debug, Clone, PartialEq)]
pub struct Qp {
    /// The point to project: minimise `||theta - target||^2`.
    pub target: [f64; N],
    ineq: [Row; MAX_INEQ],
    n_ineq: usize,
    eq: [Row; MAX_EQ],
    n_eq: usize,
}

impl Qp {
    /// An unconstrained problem.
    pub fn new(target: [f64; N]) -> Self {
        Qp {
            target,
            ineq: [Row::default(); MAX_INEQ],
            n_ineq: 0,
            eq: [Row::default(); MAX_EQ],
            n_eq: 0,
        }
    }

    /// Removes all rows, keeping the capacity.
    pub fn clear(&mut self, target: [f64; N]) {
        self.target = target;
        self.n_ineq = 0;
        self.n_eq = 0;
    }

    /// Adds `a . theta <= b`; returns its index. Panics beyond [`MAX_INEQ`] rows (a bug).
    pub fn push_le(&mut self, a: [f64; N], b: f64) -> usize {
        assert!(self.n_ineq < MAX_INEQ, "too many QP inequality rows");
        self.ineq[self.n_ineq] = Row { a, b };
        self.n_ineq += 1;
        self.n_ineq - 1
    }

    /// Adds `a . theta = b`; returns its index.
    pub fn push_eq(&mut self, a: [f64; N], b: f64) -> usize {
        assert!(self.n_eq < MAX_EQ, "too many QP equality rows");
        self.eq[self.n_eq] = Row { a, b };
        self.n_eq += 1;
        self.n_eq - 1
    }

    /// The inequality rows.
    pub fn ineq(&self) -> &[Row] {
        &self.ineq[..self.n_ineq]
    }

    /// The equality rows.
    pub fn eq(&self) -> &[Row] {
        &self.eq[..self.n_eq]
    }

    /// The objective `||theta - target||^2`.
    pub fn objective(&self, theta: &[f64; N]) -> f64 {
        theta
            .iter()
            .zip(&self.target)
            .map(|(t, c)| (t - c) * (t - c))
            .sum()
    }

    /// Largest constraint violation of `theta` (0 when feasible).
    pub fn max_violation(&self, theta: &[f64; N]) -> f64 {
        let v = |r: &Row| r.a.iter().zip(theta).map(|(a, t)| a * t).sum::<f64>() - r.b;
        let vi = self
            .ineq()
            .iter()
            .map(|r| v(r).max(0.0))
            .fold(0.0, f64::max);
        let ve = self.eq().iter().map(|r| v(r).abs()).fold(0.0, f64::max);
        vi.max(ve)
    }
}

/// Outcome of a QP solve.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QpStatus {
    /// Optimal to the back end's tolerance.
    Solved,
    /// No point satisfies the constraints.
    Infeasible,
    /// The iteration limit was reached.
    MaxIterations,
    /// The back end failed numerically.
    NumericalError,
}

/// A QP solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSolution {
    /// The minimiser (meaningful only when `status == Solved`).
    pub theta: [f64; N],
    /// Outcome.
    pub status: QpStatus,
    /// Iterations used.
    pub iterations: u32,
    /// Bit `i` set when inequality row `i` is active at the solution.
    pub active_ineq: u64,
}

/// A QP back end.
pub trait QpSolver {
    /// Short name for traces.
    fn name(&self) -> &'static str;
    /// Solves `qp`.
    fn solve(&mut self, qp: &Qp) -> QpSolution;
}

/// A boxed solver for `backend` with `settings`.
pub fn solver(backend: Backend, settings: &QpSettings) -> Box<dyn QpSolver + Send> {
    match backend {
        Backend::Dense => Box::new(DenseQp {
            max_iter: settings.dense_max_iter,
        }),
        Backend::Clarabel => Box::new(ClarabelQp::new(*settings)),
    }
}

/// Which inequality rows are active at `theta` (within a tolerance relative to the row scale).
pub fn active_mask(qp: &Qp, theta: &[f64; N]) -> u64 {
    let scale = 1.0
        + theta
            .iter()
            .chain(&qp.target)
            .fold(0.0f64, |m, v| m.max(v.abs()));
    let mut mask = 0u64;
    for (i, r) in qp.ineq().iter().enumerate() {
        let v: f64 = r.a.iter().zip(theta).map(|(a, t)| a * t).sum::<f64>() - r.b;
        if v.abs() <= 1e-7 * (scale + r.b.abs()) && i < 64 {
            mask |= 1 << i;
        }
    }
    mask
}
