//! Paired statistics of a benchmark: a seeded bootstrap confidence interval of a mean paired
//! difference over days (seeds resampled within days), and the Wilcoxon signed-rank test of
//! the per-day differences.
//!
//! Conventions follow SciPy 1.17's (`scipy.stats.wilcoxon`, defaults) so the p-values can be
//! checked against it: zero differences are dropped (`zero_method = "wilcox"`); the p-value is
//! exact (the distribution of the rank sum over the 2^n sign patterns, by counting, mid-ranks
//! for ties) for at most 50 differences without ties or zeros, or at most 13 with them; and
//! otherwise from the normal approximation with the tie correction of the variance and no
//! continuity correction; two-sided (`tests/data/stats/` holds SciPy's values).

use crate::rng::Rng;

/// A bootstrap confidence interval of a mean.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Interval {
    /// The statistic on the data (the mean over days of the per-day mean).
    pub estimate: f64,
    /// Lower bound.
    pub lo: f64,
    /// Upper bound.
    pub hi: f64,
}

/// The mean over days of each day's mean (days with no value are skipped).
pub fn mean_of_day_means(by_day: &[Vec<f64>]) -> f64 {
    let means: Vec<f64> = by_day
        .iter()
        .filter(|d| !d.is_empty())
        .map(|d| d.iter().sum::<f64>() / d.len() as f64)
        .collect();
    if means.is_empty() {
        f64::NAN
    } else {
        means.iter().sum::<f64>() / means.len() as f64
    }
}

/// The percentile bootstrap interval at `level` (e.g. 0.95) of [`mean_of_day_means`]:
/// `resamples` times, the days are drawn with replacement and, within each drawn day, its
/// values (one per seed) with replacement. Seeded: the same inputs and seed give the same
/// bits. Quantiles interpolate linearly between order statistics (as NumPy's default).
pub fn bootstrap_ci(by_day: &[Vec<f64>], resamples: usize, level: f64, seed: u64) -> Interval {
    let days: Vec<&Vec<f64>> = by_day.iter().filter(|d| !d.is_empty()).collect();
    let estimate = mean_of_day_means(by_day);
    if days.is_empty() || resamples == 0 {
        return Interval {
            estimate,
            lo: f64::NAN,
            hi: f64::NAN,
        };
    }
    let mut rng = Rng::substream(seed, "stats.bootstrap");
    let n = days.len();
    let mut stats = Vec::with_capacity(resamples);
    for _ in 0..resamples {
        let mut total = 0.0;
        for _ in 0..n {
            let d = days[pick(&mut rng, n)];
            let mut s = 0.0;
            for _ in 0..d.len() {
                s += d[pick(&mut rng, d.len())];
            }
            total += s / d.len() as f64;
        }
        stats.push(total / n as f64);
    }
    stats.sort_by(f64::total_cmp);
    let a = (1.0 - level.clamp(0.0, 1.0)) / 2.0;
    Interval {
        estimate,
        lo: quantile_sorted(&stats, a),
        hi: quantile_sorted(&stats, 1.0 - a),
    }
}

/// A uniform index below `n` (`n ≥ 1`), without modulo bias worth counting at these sizes
/// (53-bit uniform times `n`).
fn pick(rng: &mut Rng, n: usize) -> usize {
    let i = crate::num::floor_index(rng.uniform() * n as f64, n.saturating_sub(1));
    i.min(n.saturating_sub(1))
}

/// Quantile `q` of sorted `v`, linear between order statistics (Hyndman & Fan type 7).
pub fn quantile_sorted(v: &[f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let h = (v.len() - 1) as f64 * q.clamp(0.0, 1.0);
    let i = crate::num::floor_index(h, v.len() - 1);
    let j = (i + 1).min(v.len() - 1);
    v[i] + (h - i as f64) * (v[j] - v[i])
}

/// The Wilcoxon signed-rank test of `d` (paired differences): the statistic (the smaller of
/// the positive and negative rank sums, as SciPy reports it two-sided), the number of non-zero
/// differences, and the two-sided p-value (`NaN` with no non-zero difference).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Wilcoxon {
    /// min(W+, W-).
    pub statistic: f64,
    /// Non-zero differences.
    pub n: usize,
    /// Two-sided p-value.
    pub p_value: f64,
    /// Whether the p-value is exact (else the normal approximation).
    pub exact: bool,
}

/// Most differences the exact null distribution is counted for (SciPy's limit).
const EXACT_MAX_N: usize = 50;
/// Most differences with ties or zeros whose sign permutations are counted (SciPy's limit).
const PERMUTATION_MAX_N: usize = 13;

/// See [`Wilcoxon`].
pub fn wilcoxon(d: &[f64]) -> Wilcoxon {
    let mut nz: Vec<f64> = d
        .iter()
        .copied()
        .filter(|x| *x != 0.0 && x.is_finite())
        .collect();
    let n = nz.len();
    if n == 0 {
        return Wilcoxon {
            statistic: 0.0,
            n: 0,
            p_value: f64::NAN,
            exact: false,
        };
    }
    nz.sort_by(|a, b| a.abs().total_cmp(&b.abs()));
    // Mid-ranks of |d|, and the tie groups' sizes.
    let mut ranks = vec![0.0; n];
    let mut ties: Vec<usize> = Vec::new();
    let mut i = 0;
    while i < n {
        let mut j = i + 1;
        while j < n && nz[j].abs() == nz[i].abs() {
            j += 1;
        }
        let r = (i + j + 1) as f64 / 2.0;
        ranks[i..j].iter_mut().for_each(|x| *x = r);
        if j - i > 1 {
            ties.push(j - i);
        }
        i = j;
    }
    let w_plus: f64 = nz
        .iter()
        .zip(&ranks)
        .filter(|(x, _)| **x > 0.0)
        .map(|(_, r)| r)
        .sum();
    let total = (n * (n + 1)) as f64 / 2.0;
    let w_minus = total - w_plus;
    let statistic = w_plus.min(w_minus);
    // SciPy 1.17's `method = "auto"`: exact when at most 50 differences (zeros counted) and
    // neither ties nor zeros; with ties or zeros, the permutation distribution over the signs
    // (deterministic, mid-ranks) when at most 13; otherwise the normal approximation.
    let has_zeros = n < d.len();
    let exact =
        d.len() <= EXACT_MAX_N && ((ties.is_empty() && !has_zeros) || d.len() <= PERMUTATION_MAX_N);
    if exact {
        // The permutation distribution of W+ over the signs of these ranks: counts of subsets
        // by their sum, in doubled ranks (mid-ranks are halves, so doubled they are integers).
        let twice: Vec<usize> = ranks
            .iter()
            .map(|r| crate::num::floor_index((2.0 * r).round(), 2 * n * n + 2))
            .collect();
        let max: usize = twice.iter().sum();
        let mut counts = vec![0.0f64; max + 1];
        counts[0] = 1.0;
        let mut reach = 0;
        for &k in &twice {
            reach += k;
            for s in (k..=reach).rev() {
                counts[s] += counts[s - k];
            }
        }
        let all = 2f64.powi(i32::try_from(n).unwrap_or(i32::MAX));
        let w = crate::num::floor_index((2.0 * statistic).round(), max);
        let tail: f64 = counts[..=w].iter().sum::<f64>() / all;
        return Wilcoxon {
            statistic,
            n,
            p_value: (2.0 * tail).min(1.0),
            exact: true,
        };
    }
    let nf = n as f64;
    let mean = nf * (nf + 1.0) / 4.0;
    let tie_term: f64 = ties.iter().map(|t| (t * t * t - t) as f64).sum::<f64>() / 48.0;
    let var = nf * (nf + 1.0) * (2.0 * nf + 1.0) / 24.0 - tie_term;
    let z = if var > 0.0 {
        (statistic - mean) / var.sqrt()
    } else {
        0.0
    };
    Wilcoxon {
        statistic,
        n,
        p_value: (2.0 * normal_cdf(-z.abs())).min(1.0),
        exact: false,
    }
}

/// The standard normal CDF (through the complementary error function).
pub fn normal_cdf(x: f64) -> f64 {
    0.5 * erfc(-x / std::f64::consts::SQRT_2)
}

/// The complementary error function, to about 1e-15 relative (W. J. Cody's rational
/// approximations are long; this uses the continued fraction for large |x| and the Taylor
/// series of erf for small |x|, which converge quickly in their ranges).
pub fn erfc(x: f64) -> f64 {
    if x.is_nan() {
        return f64::NAN;
    }
    if x < 0.0 {
        return 2.0 - erfc(-x);
    }
    if x < 2.0 {
        // erf(x) = 2/sqrt(pi) * sum (-1)^n x^(2n+1) / (n! (2n+1))
        let mut term = x;
        let mut sum = x;
        let x2 = x * x;
        // Below 2 the terms fall below 1e-17 of the sum within 60 terms.
        for k in 1..80 {
            let n = f64::from(k);
            term *= -x2 / n;
            let add = term / (2.0 * n + 1.0);
            sum += add;
            if add.abs() <= 1e-17 * sum.abs() {
                break;
            }
        }
        return 1.0 - 2.0 / std::f64::consts::PI.sqrt() * sum;
    }
    // Lentz's continued fraction: erfc(x) = exp(-x^2)/sqrt(pi) * 1/(x + 1/2/(x + 1/(x + 3/2/(x + ...
    let tiny = 1e-300;
    let mut f = x;
    let mut c = x;
    let mut dd = 0.0;
    for k in 1..500 {
        let a = k as f64 / 2.0;
        dd = x + a * dd;
        dd = if dd.abs() < tiny { tiny } else { dd };
        c = x + a / c;
        c = if c.abs() < tiny { tiny } else { c };
        dd = 1.0 / dd;
        let delta = c * dd;
        f *= delta;
        if (delta - 1.0).abs() < 1e-16 {
            break;
        }
    }
    (-x * x).exp() / std::f64::consts::PI.sqrt() / f
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn erfc_matches_known_values() {
        // Abramowitz & Stegun table 7.1 / high-precision values.
        for (x, v) in [
            (0.0, 1.0),
            (0.5, 0.479_500_122_186_953_5),
            (1.0, 0.157_299_207_050_285_13),
            (1.96 / std::f64::consts::SQRT_2, 0.049_995_790_296_440_94),
            (2.0, 0.004_677_734_981_047_266),
            (3.0, 2.209_049_699_858_544e-5),
            (5.0, 1.537_459_794_428_034_8e-12),
        ] {
            assert!(
                (erfc(x) - v).abs() <= 1e-13 * v.max(1e-300) + 1e-16,
                "erfc({x}) = {} vs {v}",
                erfc(x)
            );
        }
        assert!((erfc(-1.0) - (2.0 - 0.157_299_207_050_285_13)).abs() < 1e-14);
    }

    #[test]
    fn wilcoxon_by_hand() {
        // d = 1, 2, -3, 4, 5: ranks 1..5, W+ = 12, W- = 3; exact: P(W+ <= 3) over 32 subsets
        // of {1..5}: sums 0,1,2,3,3 ({}, {1}, {2}, {3}, {1,2}) = 5/32, two-sided 10/32.
        let w = wilcoxon(&[1.0, 2.0, -3.0, 4.0, 5.0]);
        assert_eq!(w.statistic, 3.0);
        assert!(w.exact);
        assert!((w.p_value - 10.0 / 32.0).abs() < 1e-15, "{w:?}");
        // All positive, n = 6: P = 2 / 64.
        let w = wilcoxon(&[0.5, 1.0, 1.5, 2.0, 2.5, 3.0]);
        assert!((w.p_value - 2.0 / 64.0).abs() < 1e-15);
        // Zeros are dropped.
        assert_eq!(
            wilcoxon(&[0.0, 1.0, 2.0, -3.0, 4.0, 5.0, 0.0]),
            wilcoxon(&[1.0, 2.0, -3.0, 4.0, 5.0])
        );
        // Ties, exact over the mid-ranks: d = 1, 1, 1, -2, 3, 4 has ranks 2, 2, 2, 4, 5, 6 and
        // W- = 4; subsets of the ranks summing to at most 4: {}, three {2}, three {2, 2}, {4}
        // = 8 of 64, two-sided 0.25.
        let w = wilcoxon(&[1.0, 1.0, 1.0, -2.0, 3.0, 4.0]);
        assert!(w.exact);
        assert!((w.p_value - 0.25).abs() < 1e-15, "{w:?}");
        // Normal approximation beyond 50: 60 differences of +1 .. +60 with the signs of the
        // first ten flipped: W- = 55, mean 915, var 60*61*121/24 = 18452.5, no ties.
        let d: Vec<f64> = (1..=60)
            .map(|k| if k <= 10 { -f64::from(k) } else { f64::from(k) })
            .collect();
        let w = wilcoxon(&d);
        assert!(!w.exact);
        assert_eq!(w.statistic, 55.0);
        let z: f64 = (55.0 - 915.0) / 18_452.5f64.sqrt();
        assert!((w.p_value - 2.0 * normal_cdf(z)).abs() < 1e-15);
        assert!(wilcoxon(&[0.0, 0.0]).p_value.is_nan());
    }

    #[test]
    fn bootstrap_is_seeded_and_brackets_the_estimate() {
        let by_day = vec![vec![1.0, 1.2, 0.8], vec![2.0, 2.1, 1.9], vec![0.5], vec![]];
        let a = bootstrap_ci(&by_day, 2000, 0.95, 7);
        let b = bootstrap_ci(&by_day, 2000, 0.95, 7);
        assert_eq!(a, b);
        assert!((a.estimate - (1.0 + 2.0 + 0.5) / 3.0).abs() < 1e-15);
        assert!(a.lo < a.estimate && a.estimate < a.hi, "{a:?}");
        // Bounded by the smallest and largest possible resampled means.
        assert!(a.lo >= 0.5 && a.hi <= 2.1);
        // Identical days: a degenerate interval.
        let c = bootstrap_ci(&[vec![3.0, 3.0], vec![3.0]], 500, 0.95, 1);
        assert_eq!((c.lo, c.hi), (3.0, 3.0));
        assert_eq!(quantile_sorted(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
    }
}
