//! Goldfarb-Idnani dual active-set method for `min ||x - x0||^2` under linear constraints.
//!
//! With the identity Hessian the method needs no factorisation of the Hessian: starting from the
//! unconstrained minimiser `x0`, it repeatedly picks the most violated constraint, moves along
//! its normal projected onto the null space of the active normals (a primal step) while keeping
//! the multipliers of the active set non-negative (dropping a constraint whose multiplier would
//! turn negative: a partial step), until every constraint holds. Each full step strictly raises
//! the dual objective, so it terminates in finitely many steps; the active normals stay linearly
//! independent, so at most `N` are active and the small Gram systems are solved by Cholesky.
//! Equalities are added first and never dropped. A constraint that cannot be added (its normal
//! lies in the span of active ones and no multiplier can be released) proves infeasibility.

// Index loops mirror the textbook algorithms (Cholesky, substitution) more legibly than iterators.
#![allow(clippy::needless_range_loop)]

use super::{N, Qp, QpSolution, QpSolver, QpStatus};

/// The exact dense solver (allocation-free).
#[derive(Debug, Clone, Copy)]
pub struct DenseQp {
    /// Iteration cap (constraint additions plus drops).
    pub max_iter: u32,
}

impl Default for DenseQp {
    fn default() -> Self {
        DenseQp {
            max_iter: super::QpSettings::default().dense_max_iter,
        }
    }
}

#[inline]
fn dot(a: &[f64; N], b: &[f64; N]) -> f64 {
    let mut s = 0.0;
    for i in 0..N {
        s += a[i] * b[i];
    }
    s
}

/// The working set: normals `c` (constraint `c . x >= d`), multipliers, and whether equality.
struct Active {
    c: [[f64; N]; N],
    d: [f64; N],
    id: [usize; N],
    is_eq: [bool; N],
    k: usize,
}

impl Active {
    /// `r = (N^T N)^{-1} N^T v` and `z = v - N r` for the current active normals.
    fn project(&self, v: &[f64; N], r: &mut [f64; N], z: &mut [f64; N]) -> bool {
        let k = self.k;
        if k == 0 {
            *z = *v;
            return true;
        }
        // Gram matrix and right-hand side.
        let mut g = [[0.0; N]; N];
        let mut rhs = [0.0; N];
        for i in 0..k {
            for j in 0..=i {
                g[i][j] = dot(&self.c[i], &self.c[j]);
            }
            rhs[i] = dot(&self.c[i], v);
        }
        // Cholesky in place (lower triangle).
        for j in 0..k {
            let mut s = g[j][j];
            for p in 0..j {
                s -= g[j][p] * g[j][p];
            }
            if s <= 1e-300 {
                return false;
            }
            let ljj = s.sqrt();
            g[j][j] = ljj;
            for i in j + 1..k {
                let mut t = g[i][j];
                for p in 0..j {
                    t -= g[i][p] * g[j][p];
                }
                g[i][j] = t / ljj;
            }
        }
        // Forward and back substitution.
        let mut y = [0.0; N];
        for i in 0..k {
            let mut t = rhs[i];
            for p in 0..i {
                t -= g[i][p] * y[p];
            }
            y[i] = t / g[i][i];
        }
        for i in (0..k).rev() {
            let mut t = y[i];
            for p in i + 1..k {
                t -= g[p][i] * r[p];
            }
            r[i] = t / g[i][i];
        }
        *z = *v;
        for i in 0..k {
            for (zj, cj) in z.iter_mut().zip(&self.c[i]) {
                *zj -= r[i] * cj;
            }
        }
        true
    }

    fn remove(&mut self, i: usize, lam: &mut [f64; N + 1]) {
        if self.k == 0 || i >= self.k {
            return;
        }
        for j in i..self.k - 1 {
            self.c[j] = self.c[j + 1];
            self.d[j] = self.d[j + 1];
            self.id[j] = self.id[j + 1];
            self.is_eq[j] = self.is_eq[j + 1];
            lam[j] = lam[j + 1];
        }
        // The entry being added sits at index k in `lam`; keep it there.
        lam[self.k - 1] = lam[self.k];
        self.k -= 1;
    }
}

/// A constraint being added: `c . x >= d` (or `=` when `is_eq`), the `id`-th of the QP.
struct Candidate {
    c: [f64; N],
    d: f64,
    id: usize,
    is_eq: bool,
}

enum Add {
    Added,
    Skipped,
    Infeasible,
    Numerical,
}

impl DenseQp {
    /// Adds constraint `cand` to the active set, moving `x`.
    fn add(
        &self,
        (x, act, lam): (&mut [f64; N], &mut Active, &mut [f64; N + 1]),
        cand: Candidate,
        tol: f64,
        iters: &mut u32,
    ) -> Add {
        let Candidate {
            mut c,
            mut d,
            id,
            is_eq,
        } = cand;
        let mut s = dot(&c, x) - d;
        if is_eq && s > 0.0 {
            // An equality can be approached from either side: orient it so it is "violated".
            c.iter_mut().for_each(|v| *v = -*v);
            d = -d;
            s = -s;
        }
        let cc = dot(&c, &c);
        if cc == 0.0 {
            return if s >= -tol {
                Add::Skipped
            } else {
                Add::Infeasible
            };
        }
        lam[act.k] = 0.0;
        let mut r = [0.0; N];
        let mut z = [0.0; N];
        loop {
            *iters += 1;
            if *iters > self.max_iter {
                return Add::Numerical;
            }
            if !act.project(&c, &mut r, &mut z) {
                return Add::Numerical;
            }
            let zz = dot(&z, &c);
            let t2 = if zz > 1e-13 * cc {
                -s / zz
            } else {
                f64::INFINITY
            };
            let mut t1 = f64::INFINITY;
            let mut drop = usize::MAX;
            for i in 0..act.k {
                if !act.is_eq[i] && r[i] > 1e-13 {
                    let ratio = lam[i] / r[i];
                    if ratio < t1 {
                        t1 = ratio;
                        drop = i;
                    }
                }
            }
            if t2.is_infinite() {
                if s >= -tol {
                    // Dependent on the active set and already satisfied.
                    return Add::Skipped;
                }
                if t1.is_infinite() {
                    return Add::Infeasible;
                }
                // Dual-only step: release the blocking constraint and try again.
                for i in 0..act.k {
                    lam[i] -= t1 * r[i];
                }
                lam[act.k] += t1;
                act.remove(drop, lam);
                continue;
            }
            let t = t1.min(t2);
            for j in 0..N {
                x[j] += t * z[j];
            }
            for i in 0..act.k {
                lam[i] -= t * r[i];
            }
            lam[act.k] += t;
            s = dot(&c, x) - d;
            if t2 <= t1 {
                let k = act.k;
                act.c[k] = c;
                act.d[k] = d;
                act.id[k] = id;
                act.is_eq[k] = is_eq;
                act.k += 1;
                return Add::Added;
            }
            act.remove(drop, lam);
        }
    }
}

impl QpSolver for DenseQp {
    fn name(&self) -> &'static str {
        "dense"
    }

    fn solve(&mut self, qp: &Qp) -> QpSolution {
        // Non-finite data (an overflowing gain, a NaN measurement) has no meaningful answer.
        let finite = qp.target.iter().all(|v| v.is_finite())
            && qp
                .ineq()
                .iter()
                .chain(qp.eq())
                .all(|r| r.b.is_finite() && r.a.iter().all(|a| a.is_finite()));
        if !finite {
            return QpSolution {
                theta: [0.0; N],
                status: QpStatus::NumericalError,
                iterations: 0,
                active_ineq: 0,
            };
        }
        let mut x = qp.target;
        let mut scale = 1.0f64;
        for v in qp.target.iter() {
            scale = scale.max(v.abs());
        }
        for r in qp.ineq().iter().chain(qp.eq()) {
            scale = scale.max(r.b.abs());
        }
        let tol = 1e-11 * scale;
        let mut act = Active {
            c: [[0.0; N]; N],
            d: [0.0; N],
            id: [0; N],
            is_eq: [false; N],
            k: 0,
        };
        let mut lam = [0.0; N + 1];
        let mut iters = 0u32;
        let fail = |theta: [f64; N], status, iterations| QpSolution {
            theta,
            status,
            iterations,
            active_ineq: 0,
        };
        let n_ineq = qp.ineq().len();
        for (j, e) in qp.eq().iter().enumerate() {
            if act.k == N {
                // A full active set pins x; the remaining equalities must already hold.
                if (dot(&e.a, &x) - e.b).abs() > tol * 10.0 {
                    return fail(x, QpStatus::Infeasible, iters);
                }
                continue;
            }
            let cand = Candidate {
                c: e.a,
                d: e.b,
                id: n_ineq + j,
                is_eq: true,
            };
            match self.add((&mut x, &mut act, &mut lam), cand, tol, &mut iters) {
                Add::Added | Add::Skipped => {}
                Add::Infeasible => return fail(x, QpStatus::Infeasible, iters),
                Add::Numerical => return fail(x, QpStatus::NumericalError, iters),
            }
        }
        loop {
            // Most violated inequality, scaled by its normal's length; ties go to the lowest index.
            let mut worst = -tol;
            let mut p = usize::MAX;
            for (i, row) in qp.ineq().iter().enumerate() {
                let norm = dot(&row.a, &row.a).sqrt();
                if norm == 0.0 {
                    if row.b < -tol {
                        return fail(x, QpStatus::Infeasible, iters);
                    }
                    continue;
                }
                let viol = (row.b - dot(&row.a, &x)) / norm;
                if viol < worst {
                    worst = viol;
                    p = i;
                }
            }
            if p == usize::MAX {
                break;
            }
            let row = qp.ineq()[p];
            let c = [-row.a[0], -row.a[1], -row.a[2], -row.a[3], -row.a[4]];
            let cand = Candidate {
                c,
                d: -row.b,
                id: p,
                is_eq: false,
            };
            match self.add((&mut x, &mut act, &mut lam), cand, tol, &mut iters) {
                Add::Added => {}
                // Dependent but satisfied cannot happen for a violated row; treat as numerical.
                Add::Skipped => return fail(x, QpStatus::NumericalError, iters),
                Add::Infeasible => return fail(x, QpStatus::Infeasible, iters),
                Add::Numerical => {
                    let status = if iters > self.max_iter {
                        QpStatus::MaxIterations
                    } else {
                        QpStatus::NumericalError
                    };
                    return fail(x, status, iters);
                }
            }
        }
        let mut active_ineq = 0u64;
        for i in 0..act.k {
            if !act.is_eq[i] && act.id[i] < 64 {
                active_ineq |= 1 << act.id[i];
            }
        }
        QpSolution {
            theta: x,
            status: QpStatus::Solved,
            iterations: iters,
            active_ineq,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unconstrained_returns_the_target() {
        let qp = Qp::new([1.0, -2.0, 3.0, 0.0, 5.0]);
        let s = DenseQp::default().solve(&qp);
        assert_eq!(s.status, QpStatus::Solved);
        assert_eq!(s.theta, qp.target);
    }

    #[test]
    fn projects_onto_a_halfspace_and_a_box() {
        // x0 + x1 <= 1 from (2, 2): projection (0.5, 0.5).
        let mut qp = Qp::new([2.0, 2.0, 0.0, 0.0, 0.0]);
        qp.push_le([1.0, 1.0, 0.0, 0.0, 0.0], 1.0);
        let s = DenseQp::default().solve(&qp);
        assert!((s.theta[0] - 0.5).abs() < 1e-12 && (s.theta[1] - 0.5).abs() < 1e-12);
        assert_eq!(s.active_ineq, 1);
        // Add x0 >= 0.8: (0.8, 0.2).
        qp.push_le([-1.0, 0.0, 0.0, 0.0, 0.0], -0.8);
        let s = DenseQp::default().solve(&qp);
        assert!(
            (s.theta[0] - 0.8).abs() < 1e-12 && (s.theta[1] - 0.2).abs() < 1e-12,
            "{s:?}"
        );
    }

    #[test]
    fn equality_and_zero_width_box() {
        let mut qp = Qp::new([3.0, 0.0, 0.0, 0.0, 0.0]);
        qp.push_eq([0.0, 0.0, 0.0, 1.0, 1.0], 2.0);
        qp.push_le([1.0, 0.0, 0.0, 0.0, 0.0], 1.0);
        qp.push_le([-1.0, 0.0, 0.0, 0.0, 0.0], -1.0);
        let s = DenseQp::default().solve(&qp);
        assert_eq!(s.status, QpStatus::Solved);
        assert!((s.theta[0] - 1.0).abs() < 1e-12);
        assert!((s.theta[3] - 1.0).abs() < 1e-12 && (s.theta[4] - 1.0).abs() < 1e-12);
    }

    #[test]
    fn detects_infeasibility() {
        let mut qp = Qp::new([0.0; N]);
        qp.push_le([1.0, 0.0, 0.0, 0.0, 0.0], -1.0);
        qp.push_le([-1.0, 0.0, 0.0, 0.0, 0.0], -1.0);
        assert_eq!(DenseQp::default().solve(&qp).status, QpStatus::Infeasible);
        let mut qp = Qp::new([0.0; N]);
        qp.push_eq([1.0, 1.0, 0.0, 0.0, 0.0], 1.0);
        qp.push_eq([2.0, 2.0, 0.0, 0.0, 0.0], 3.0);
        assert_eq!(DenseQp::default().solve(&qp).status, QpStatus::Infeasible);
    }
}
