//! Clarabel as the reference QP back end, built once and updated in place.
//!
//! The problem `min ||theta - target||^2` is passed as `min 1/2 theta' I theta - target' theta`
//! with `A theta + s = b`, `s` in the zero cone (equalities, first) and the non-negative cone
//! (inequalities). As long as the rows' coefficients stay the same from one solve to the next
//! (they do within a feedback-optimization run: only right-hand sides and the target move), the
//! solver is kept and only `q` and `b` are overwritten (`update_q`, `update_b`, which need
//! presolve off and structural zeros kept); otherwise it is rebuilt.

use super::QpSettings;
use super::{N, Qp, QpSolution, QpSolver, QpStatus, Row, active_mask};
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Clarabel back end with in-place updates.
pub struct ClarabelQp {
    solver: Option<DefaultSolver<f64>>,
    /// Coefficients of the rows the current solver was built for (eq rows then ineq rows).
    built_for: Vec<[f64; N]>,
    n_eq: usize,
    q: Vec<f64>,
    b: Vec<f64>,
    /// The problem is solved in units of `scale` (projection commutes with scaling) so that
    /// Clarabel's absolute tolerances mean the same at any magnitude.
    scale: f64,
    /// Times the solver was (re)built.
    pub builds: u64,
    /// The settings (tolerances, iteration cap, the retry's tolerances).
    pub settings: QpSettings,
    /// Clarabel's settings used when (re)building.
    built_with: DefaultSettings<f64>,
    /// Clarabel's own status of the last solve (for diagnostics).
    pub last_status: SolverStatus,
}

impl Default for ClarabelQp {
    fn default() -> Self {
        ClarabelQp::new(QpSettings::default())
    }
}

impl ClarabelQp {
    /// A back end with `settings`.
    pub fn new(settings: QpSettings) -> Self {
        ClarabelQp {
            solver: None,
            built_for: Vec::new(),
            n_eq: 0,
            q: vec![0.0; N],
            b: Vec::new(),
            scale: 1.0,
            builds: 0,
            built_with: clarabel_settings(&settings, false),
            settings,
            last_status: SolverStatus::Unsolved,
        }
    }
}

impl std::fmt::Debug for ClarabelQp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClarabelQp")
            .field("builds", &self.builds)
            .finish()
    }
}

/// Clarabel's settings for `s` (the retry's tolerances when `retry`): presolve off and
/// structural zeros kept (so in-place updates are allowed), quiet.
pub fn clarabel_settings(s: &QpSettings, retry: bool) -> DefaultSettings<f64> {
    let (tol, kt) = if retry {
        (s.clarabel_retry_tol, s.clarabel_retry_tol_ktratio)
    } else {
        (s.clarabel_tol, s.clarabel_tol_ktratio)
    };
    DefaultSettings {
        verbose: false,
        presolve_enable: false,
        input_sparse_dropzeros: false,
        tol_gap_abs: tol,
        tol_gap_rel: tol,
        tol_feas: tol,
        tol_ktratio: kt,
        max_iter: s.clarabel_max_iter,
        ..DefaultSettings::default()
    }
}

impl ClarabelQp {
    fn same_structure(&self, qp: &Qp) -> bool {
        self.solver.is_some()
            && self.n_eq == qp.eq().len()
            && self.built_for.len() == qp.eq().len() + qp.ineq().len()
            && qp
                .eq()
                .iter()
                .chain(qp.ineq())
                .zip(&self.built_for)
                .all(|(r, a)| r.a == *a)
    }

    fn build(&mut self, qp: &Qp) -> bool {
        let rows: Vec<[f64; N]> = qp.eq().iter().chain(qp.ineq()).map(|r| r.a).collect();
        let m = rows.len();
        // Column-major CSC of A with every coefficient kept (zeros too) so the pattern never
        // depends on the values.
        let mut colptr = Vec::with_capacity(N + 1);
        let mut rowval = Vec::with_capacity(N * m);
        let mut nzval = Vec::with_capacity(N * m);
        colptr.push(0);
        for j in 0..N {
            for (i, r) in rows.iter().enumerate() {
                rowval.push(i);
                nzval.push(r[j]);
            }
            colptr.push(rowval.len());
        }
        let a = CscMatrix::new(m, N, colptr, rowval, nzval);
        let p = CscMatrix::identity(N);
        let mut cones = Vec::new();
        if !qp.eq().is_empty() {
            cones.push(SupportedConeT::ZeroConeT(qp.eq().len()));
        }
        if !qp.ineq().is_empty() {
            cones.push(SupportedConeT::NonnegativeConeT(qp.ineq().len()));
        }
        self.fill(qp);
        match DefaultSolver::new(&p, &self.q, &a, &self.b, &cones, self.built_with.clone()) {
            Ok(s) => {
                self.solver = Some(s);
                self.built_for = rows;
                self.n_eq = qp.eq().len();
                self.builds += 1;
                true
            }
            Err(_) => {
                self.solver = None;
                false
            }
        }
    }

    fn fill(&mut self, qp: &Qp) {
        let mut scale = 1.0f64;
        for v in qp
            .target
            .iter()
            .chain(qp.eq().iter().chain(qp.ineq()).map(|r| &r.b))
        {
            scale = scale.max(v.abs());
        }
        self.scale = scale;
        for (qi, t) in self.q.iter_mut().zip(&qp.target) {
            *qi = -t / scale;
        }
        self.b.clear();
        self.b
            .extend(qp.eq().iter().chain(qp.ineq()).map(|r| r.b / scale));
    }
}

/// Removes the degeneracies an interior-point method handles poorly while keeping the feasible
/// set: parallel inequalities merge into the tightest, inequalities parallel to an equality go
/// (they are implied, or the problem is infeasible), opposite inequalities that pinch to a
/// single value become an equality, repeated equalities go. Returns `None` when this proves the
/// problem infeasible. The kept rows' coefficients do not depend on the right-hand sides, so a
/// feedback-optimization run keeps one structure and Clarabel is updated in place.
pub fn reduce(qp: &Qp) -> Option<Qp> {
    let norm = |a: &[f64; N]| a.iter().map(|v| v * v).sum::<f64>().sqrt();
    let unit = |r: &Row| {
        let n = norm(&r.a);
        (r.a.map(|v| v / n), r.b / n)
    };
    let same = |x: &[f64; N], y: &[f64; N]| x.iter().zip(y).all(|(p, q)| (p - q).abs() <= 1e-12);
    let opposite =
        |x: &[f64; N], y: &[f64; N]| x.iter().zip(y).all(|(p, q)| (p + q).abs() <= 1e-12);
    let mut scale = 1.0f64;
    for r in qp.ineq().iter().chain(qp.eq()) {
        scale = scale.max(r.b.abs());
    }
    let tol = 1e-12 * scale;
    // Equalities, normalised and deduplicated.
    let mut eqs: Vec<([f64; N], f64)> = Vec::new();
    for r in qp.eq() {
        if norm(&r.a) == 0.0 {
            if r.b.abs() > tol {
                return None;
            }
            continue;
        }
        let (u, b) = unit(r);
        if let Some((_, b0)) = eqs.iter().find(|(e, _)| same(e, &u)) {
            if (b0 - b).abs() > tol {
                return None;
            }
        } else if let Some((_, b0)) = eqs.iter().find(|(e, _)| opposite(e, &u)) {
            if (b0 + b).abs() > tol {
                return None;
            }
        } else {
            eqs.push((u, b));
        }
    }
    // Inequalities: merge parallel ones, drop those implied by an equality.
    let mut ins: Vec<([f64; N], f64)> = Vec::new();
    'rows: for r in qp.ineq() {
        if norm(&r.a) == 0.0 {
            if r.b < -tol {
                return None;
            }
            continue;
        }
        let (u, b) = unit(r);
        for (e, f) in &eqs {
            if same(e, &u) {
                if *f > b + tol {
                    return None;
                }
                continue 'rows;
            }
            if opposite(e, &u) {
                if -*f > b + tol {
                    return None;
                }
                continue 'rows;
            }
        }
        if let Some(k) = ins.iter().position(|(v, _)| same(v, &u)) {
            ins[k].1 = ins[k].1.min(b);
        } else {
            ins.push((u, b));
        }
    }
    // Opposite pairs: an interval that is empty (infeasible) or a single value (an equality).
    let mut out = Qp::new(qp.target);
    let mut used = vec![false; ins.len()];
    for i in 0..ins.len() {
        if used[i] {
            continue;
        }
        if let Some(j) = (i + 1..ins.len()).find(|&j| !used[j] && opposite(&ins[i].0, &ins[j].0)) {
            let width = ins[i].1 + ins[j].1;
            if width < -tol {
                return None;
            }
            if width <= tol {
                used[i] = true;
                used[j] = true;
                eqs.push((ins[i].0, ins[i].1));
                continue;
            }
        }
    }
    for (e, f) in &eqs {
        out.push_eq(*e, *f);
    }
    for (k, (a, b)) in ins.iter().enumerate() {
        if !used[k] {
            out.push_le(*a, *b);
        }
    }
    Some(out)
}

impl QpSolver for ClarabelQp {
    fn name(&self) -> &'static str {
        "clarabel"
    }

    fn solve(&mut self, qp: &Qp) -> QpSolution {
        let failed = |status| QpSolution {
            theta: qp.target,
            status,
            iterations: 0,
            active_ineq: 0,
        };
        let original = qp;
        let Some(reduced) = reduce(qp) else {
            return failed(QpStatus::Infeasible);
        };
        let qp = &reduced;
        if qp.eq().is_empty() && qp.ineq().is_empty() {
            return QpSolution {
                theta: qp.target,
                status: QpStatus::Solved,
                iterations: 0,
                active_ineq: 0,
            };
        }
        if self.same_structure(qp) {
            self.fill(qp);
            let s = self.solver.as_mut().expect("checked by same_structure");
            if s.update_q(&self.q).is_err() || s.update_b(&self.b).is_err() {
                return failed(QpStatus::NumericalError);
            }
        } else if !self.build(qp) {
            return failed(QpStatus::NumericalError);
        }
        let s = self.solver.as_mut().expect("built above");
        s.solve();
        if matches!(
            s.solution.status,
            SolverStatus::NumericalError
                | SolverStatus::InsufficientProgress
                | SolverStatus::MaxIterations
        ) {
            // The tight tolerances are out of reach for this instance: retry once with the
            // relaxed ones (Clarabel's own defaults, tightened 100x), then restore.
            let tight = std::mem::replace(
                &mut self.built_with,
                clarabel_settings(&self.settings, true),
            );
            let rebuilt = self.build(qp);
            self.built_with = tight;
            if !rebuilt {
                return failed(QpStatus::NumericalError);
            }
            let s = self.solver.as_mut().expect("rebuilt");
            s.solve();
            // Force a rebuild with the tight settings next time.
            self.built_for.clear();
        }
        let s = self.solver.as_mut().expect("built above");
        let sol = &s.solution;
        self.last_status = sol.status;
        let status = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => QpStatus::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                QpStatus::Infeasible
            }
            SolverStatus::MaxIterations | SolverStatus::MaxTime => QpStatus::MaxIterations,
            _ => QpStatus::NumericalError,
        };
        let mut theta = [0.0; N];
        for (t, x) in theta.iter_mut().zip(&sol.x[..N]) {
            *t = x * self.scale;
        }
        let active_ineq = if status == QpStatus::Solved {
            active_mask(original, &theta)
        } else {
            0
        };
        QpSolution {
            theta,
            status,
            iterations: sol.iterations,
            active_ineq,
        }
    }
}
