//! The dense active-set QP and Clarabel agree on random feasible instances, degenerate ones
//! included (ties, duplicate rows, active equalities, zero-width boxes, dependent rows).

use hwb::qp::{ClarabelQp, DenseQp, N, Qp, QpSolver, QpStatus};
use hwb::rng::Rng;
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

fn unit(i: usize) -> [f64; N] {
    let mut a = [0.0; N];
    a[i] = 1.0;
    a
}

fn dot(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// A random instance that is feasible by construction (every row holds at `xf`).
fn instance(seed: u64) -> Qp {
    let mut r = Rng::new(seed);
    let scale = 10f64.powf(r.uniform_in(-1.0, 4.0));
    let xf: [f64; N] = std::array::from_fn(|_| scale * r.normal());
    let target: [f64; N] = std::array::from_fn(|i| xf[i] + 2.0 * scale * r.normal());
    let mut qp = Qp::new(target);
    let n_rows = (r.uniform() * 18.0) as usize;
    let mut rows: Vec<[f64; N]> = Vec::new();
    for _ in 0..n_rows {
        let kind = r.uniform();
        let a: [f64; N] = if kind < 0.35 {
            // FO-like: +-e_i
            let mut a = unit((r.uniform() * N as f64) as usize % N);
            if r.uniform() < 0.5 {
                a.iter_mut().for_each(|v| *v = -*v);
            }
            a
        } else if kind < 0.6 {
            // FO-like sums: +-(e_i + e_j)
            let i = (r.uniform() * N as f64) as usize % N;
            let j = (i + 1 + (r.uniform() * (N - 1) as f64) as usize % (N - 1)) % N;
            let s = if r.uniform() < 0.5 { 1.0 } else { -1.0 };
            let mut a = [0.0; N];
            a[i] = s;
            a[j] = s;
            a
        } else if kind < 0.7 && !rows.is_empty() {
            // A duplicate or a scaled copy of an earlier row (ties, dependence).
            let k = (r.uniform() * rows.len() as f64) as usize % rows.len();
            let f = if r.uniform() < 0.5 {
                1.0
            } else {
                r.uniform_in(0.5, 3.0)
            };
            rows[k].map(|v| v * f)
        } else {
            std::array::from_fn(|_| r.normal())
        };
        let slack = if r.uniform() < 0.35 {
            0.0
        } else {
            scale * r.uniform_in(0.0, 2.0)
        };
        qp.push_le(a, dot(&a, &xf) + slack);
        rows.push(a);
    }
    if r.uniform() < 0.25 {
        // A zero-width box on one variable.
        let i = (r.uniform() * N as f64) as usize % N;
        let a = unit(i);
        qp.push_le(a, xf[i]);
        qp.push_le(a.map(|v| -v), -xf[i]);
    }
    let n_eq = (r.uniform() * 3.0) as usize;
    for _ in 0..n_eq {
        let a: [f64; N] = if r.uniform() < 0.5 {
            unit((r.uniform() * N as f64) as usize % N)
        } else {
            let mut a = [0.0; N];
            a[3] = 1.0;
            a[4] = 1.0;
            a
        };
        qp.push_eq(a, dot(&a, &xf));
    }
    qp
}

fn check(seed: u64, clar: &mut ClarabelQp) -> Result<(), String> {
    let qp = instance(seed);
    let d = DenseQp::default().solve(&qp);
    if d.status != QpStatus::Solved {
        return Err(format!("seed {seed}: dense status {:?}", d.status));
    }
    let scale = 1.0 + qp.target.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let viol = qp.max_violation(&d.theta);
    if viol > 1e-9 * scale {
        return Err(format!("seed {seed}: dense infeasible by {viol}"));
    }
    let c = clar.solve(&qp);
    if c.status != QpStatus::Solved {
        return Err(format!("seed {seed}: clarabel status {:?}", c.status));
    }
    let norm = d.theta.iter().fold(1.0f64, |m, v| m.max(v.abs()));
    let dtheta = d
        .theta
        .iter()
        .zip(&c.theta)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    // The optimal value of the QP as both back ends pose it: 1/2 theta'theta - target'theta.
    let value = |t: &[f64; N]| 0.5 * dot(t, t) - dot(&qp.target, t);
    let (vd, vc) = (value(&d.theta), value(&c.theta));
    if dtheta > 1e-6 * norm || (vd - vc).abs() > 1e-6 * vd.abs().max(1.0) {
        return Err(format!(
            "seed {seed}: dense {:?} (value {vd}) vs clarabel {:?} (value {vc}); |dtheta| {dtheta}",
            d.theta, c.theta
        ));
    }
    // The dense optimum is exact: never worse than Clarabel's among feasible points.
    let (fd, fc) = (qp.objective(&d.theta), qp.objective(&c.theta));
    if fd > fc + 1e-9 * scale * scale && qp.max_violation(&c.theta) <= 1e-12 * scale {
        return Err(format!(
            "seed {seed}: dense distance {fd} above clarabel's {fc}"
        ));
    }
    Ok(())
}

proptest! {
    #![proptest_config(Config { cases: 10_000, rng_seed: RngSeed::Fixed(20261214), failure_persistence: None, ..Config::default() })]
    #[test]
    fn dense_and_clarabel_agree(seed in any::<u64>()) {
        let mut clar = ClarabelQp::default();
        if let Err(m) = check(seed, &mut clar) {
            prop_assert!(false, "{}", m);
        }
    }
}

#[test]
fn infeasible_instances_are_reported_by_both() {
    for seed in 0..200u64 {
        let mut qp = instance(seed);
        // x_0 <= -1 and x_0 >= 1 cannot both hold.
        qp.push_le(unit(0), -1.0);
        qp.push_le(unit(0).map(|v| -v), -1.0);
        assert_eq!(
            DenseQp::default().solve(&qp).status,
            QpStatus::Infeasible,
            "seed {seed}"
        );
        assert_eq!(
            ClarabelQp::default().solve(&qp).status,
            QpStatus::Infeasible,
            "seed {seed}"
        );
    }
}

#[test]
fn the_generator_covers_the_degenerate_cases() {
    let (mut with_eq, mut pinched, mut active2, mut dup) = (0, 0, 0, 0);
    for seed in 0..2000u64 {
        let qp = instance(seed);
        with_eq += usize::from(!qp.eq().is_empty());
        let rows = qp.ineq();
        pinched += usize::from(rows.iter().enumerate().any(|(i, r)| {
            rows[i + 1..]
                .iter()
                .any(|s| s.a.iter().zip(&r.a).all(|(x, y)| x + y == 0.0) && s.b + r.b == 0.0)
        }));
        dup += usize::from(
            rows.iter()
                .enumerate()
                .any(|(i, r)| rows[i + 1..].iter().any(|s| s.a == r.a)),
        );
        let d = DenseQp::default().solve(&qp);
        active2 += usize::from(d.active_ineq.count_ones() >= 2);
    }
    assert!(
        with_eq > 600 && pinched > 300 && dup > 300 && active2 > 400,
        "{with_eq} {pinched} {dup} {active2}"
    );
}
