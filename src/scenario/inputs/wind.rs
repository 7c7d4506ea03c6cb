//! The paper's synthetic wind: a seeded, streamed natural cubic spline.

use super::count;
#[cfg(test)]
use crate::interp::{CubicSpline, interp_table};
use crate::rng::Rng;

/// The paper's synthetic wind, all at once (the reference [`SyntheticWind`] streams): the mean perturbed every `period` by U(-a, a) (knots, linearly
/// joined), sampled every `sample` s with relative jitter U(-j, j), and a natural cubic spline
/// through the samples, to be evaluated on the grid and clamped at 0. (The spline is global, so
/// a streamed run keeps its knots: one per sample period, not per step.)
#[cfg(test)]
fn synthetic_wind(
    rng: &mut Rng,
    mean: f64,
    a: f64,
    period: f64,
    j: f64,
    sample: f64,
    duration: f64,
) -> CubicSpline {
    // Knots and samples extend one spacing beyond both ends so the spline has no end effects
    // inside the run.
    let n_knots = count(duration / period) + 3;
    let knot_t: Vec<f64> = (0..n_knots).map(|i| (i as f64 - 1.0) * period).collect();
    let knot_v: Vec<f64> = (0..n_knots).map(|_| mean + rng.uniform_in(-a, a)).collect();
    let n_samp = count(duration / sample) + 3;
    let st: Vec<f64> = (0..n_samp).map(|i| (i as f64 - 1.0) * sample).collect();
    let sv: Vec<f64> = st
        .iter()
        .map(|&t| {
            let level = interp_table(&knot_t, &knot_v, t, knot_v[0], knot_v[n_knots - 1]);
            level * (1.0 + rng.uniform_in(-j, j))
        })
        .collect();
    CubicSpline::natural(&st, &sv)
}

/// The paper's synthetic wind, streamed: the mean perturbed every `period` by U(-a, a) (knots,
/// linearly joined), sampled every `sample` s with relative jitter U(-j, j), and a natural
/// cubic spline through the samples (knots and samples extend one spacing beyond both ends so
/// the spline has no end effects inside the run). The spline's second derivatives are solved
/// in blocks of [`Self::BLOCK`] samples, each with [`Self::OVERLAP`] samples either side —
/// the influence of a sample decays by 2 - sqrt(3) per sample, so the overlap's truncation is
/// below 1e-36 relative — and a run of at most one block is the global spline exactly. Memory
/// is a few blocks whatever the run's length; values are the same however the run is windowed.
/// The synthetic wind's shape (`[inputs.wind.synthetic]`'s numbers).
#[derive(Debug, Clone, Copy)]
pub(super) struct WindShape {
    /// Mean speed, m/s.
    pub(super) mean: f64,
    /// Perturbation amplitude, m/s.
    pub(super) a: f64,
    /// Knot spacing, s.
    pub(super) period: f64,
    /// Jitter of the knots' times, as a fraction of the period.
    pub(super) jitter: f64,
    /// Sample period, s.
    pub(super) sample: f64,
}

pub(super) struct SyntheticWind {
    mean: f64,
    a: f64,
    period: f64,
    jitter: f64,
    sample: f64,
    n_knots: usize,
    n_samp: usize,
    knot_rng: Rng,
    jit_rng: Rng,
    /// Knot values drawn so far, from index `knot_off`; the first one kept for the left end.
    knots: std::collections::VecDeque<f64>,
    knot_off: usize,
    first_knot: f64,
    /// First knot index with a time after the last level asked for.
    knot_cursor: usize,
    /// Sample values from index `y_off`.
    ys: std::collections::VecDeque<f64>,
    y_off: usize,
    /// Second derivatives from index `m_off`.
    m: std::collections::VecDeque<f64>,
    m_off: usize,
    /// First sample index with a time after the last time asked for.
    cursor: usize,
}

impl SyntheticWind {
    /// Samples per solved block.
    const BLOCK: usize = 4096;
    /// Samples either side of a block in its solve.
    const OVERLAP: usize = 64;

    pub(super) fn new(rng: Rng, shape: WindShape, duration: f64) -> Self {
        let WindShape {
            mean,
            a,
            period,
            jitter,
            sample,
        } = shape;
        let n_knots = count(duration / period) + 3;
        let n_samp = count(duration / sample) + 3;
        // The knots take the stream's first n_knots draws, the jitters the ones after.
        let mut jit_rng = rng.clone();
        for _ in 0..n_knots {
            jit_rng.uniform();
        }
        let mut w = SyntheticWind {
            mean,
            a,
            period,
            jitter,
            sample,
            n_knots,
            n_samp,
            knot_rng: rng,
            jit_rng,
            knots: Default::default(),
            knot_off: 0,
            first_knot: 0.0,
            knot_cursor: 0,
            ys: Default::default(),
            y_off: 0,
            m: Default::default(),
            m_off: 0,
            cursor: 0,
        };
        w.draw_knot();
        w.first_knot = w.knots[0];
        w
    }

    fn knot_t(&self, k: usize) -> f64 {
        (k as f64 - 1.0) * self.period
    }

    fn sample_t(&self, i: usize) -> f64 {
        (i as f64 - 1.0) * self.sample
    }

    fn draw_knot(&mut self) {
        let v = self.mean + self.knot_rng.uniform_in(-self.a, self.a);
        self.knots.push_back(v);
    }

    fn knot(&mut self, k: usize) -> f64 {
        while self.knot_off + self.knots.len() <= k {
            self.draw_knot();
        }
        self.knots[k - self.knot_off]
    }

    /// The perturbed level at `t` (increasing between calls), as `interp_table` over the knots
    /// with the end values outside them.
    fn level(&mut self, t: f64) -> f64 {
        let n = self.n_knots;
        if t < self.knot_t(0) {
            return self.first_knot;
        }
        if t > self.knot_t(n - 1) {
            return self.knot(n - 1);
        }
        while self.knot_cursor < n && self.knot_t(self.knot_cursor) <= t {
            self.knot_cursor += 1;
        }
        let i = self.knot_cursor;
        if i == 0 {
            return self.first_knot;
        }
        if i >= n {
            return self.knot(n - 1);
        }
        let (x0, x1) = (self.knot_t(i - 1), self.knot_t(i));
        let (y0, y1) = (self.knot(i - 1), self.knot(i));
        // Knots before the pair in use are not needed again.
        while self.knot_off + 1 < i && self.knots.len() > 2 {
            self.knots.pop_front();
            self.knot_off += 1;
        }
        y0 + (y1 - y0) * (t - x0) / (x1 - x0)
    }

    /// Generates sample values up to index `upto` (exclusive).
    fn fill_samples(&mut self, upto: usize) {
        while self.y_off + self.ys.len() < upto.min(self.n_samp) {
            let i = self.y_off + self.ys.len();
            let t = self.sample_t(i);
            let level = self.level(t);
            let v = level * (1.0 + self.jit_rng.uniform_in(-self.jitter, self.jitter));
            self.ys.push_back(v);
        }
    }

    /// Solves the second derivatives of the next block.
    fn solve_next_block(&mut self) {
        let c0 = self.m_off + self.m.len();
        let c1 = (c0 + Self::BLOCK).min(self.n_samp);
        let lo = c0.saturating_sub(Self::OVERLAP);
        let hi = (c1 + Self::OVERLAP).min(self.n_samp);
        self.fill_samples(hi);
        let xs: Vec<f64> = (lo..hi).map(|i| self.sample_t(i)).collect();
        let ys: Vec<f64> = (lo..hi).map(|i| self.ys[i - self.y_off]).collect();
        let m = crate::interp::natural_second_derivatives(&xs, &ys);
        self.m.extend(&m[c0 - lo..c1 - lo]);
    }

    /// The spline at `t` (increasing between calls).
    pub(super) fn at(&mut self, t: f64) -> f64 {
        let n = self.n_samp;
        if t <= self.sample_t(0) {
            // Only before the first sample (t < 0), before anything was let go.
            self.fill_samples(1);
            return self.ys[0];
        }
        if t >= self.sample_t(n - 1) {
            self.fill_samples(n);
            return self.ys[n - 1 - self.y_off];
        }
        while self.cursor < n && self.sample_t(self.cursor) <= t {
            self.cursor += 1;
        }
        let i = self.cursor.clamp(1, n - 1);
        while self.m_off + self.m.len() <= i {
            self.solve_next_block();
        }
        self.fill_samples(i + 1);
        // What is before the pair in use (and before the next block's overlap) is let go.
        let keep_y = (i - 1).min((self.m_off + self.m.len()).saturating_sub(Self::OVERLAP));
        while self.y_off < keep_y && self.ys.len() > 2 * Self::BLOCK {
            self.ys.pop_front();
            self.y_off += 1;
        }
        while self.m_off + 1 < i && self.m.len() > 2 * Self::BLOCK {
            self.m.pop_front();
            self.m_off += 1;
        }
        crate::interp::spline_piece(
            (self.sample_t(i - 1), self.sample_t(i)),
            (self.ys[i - 1 - self.y_off], self.ys[i - self.y_off]),
            (self.m[i - 1 - self.m_off], self.m[i - self.m_off]),
            t,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streamed_synthetic_wind_is_the_global_spline() {
        // One block: bit for bit; five days (four blocks): to rounding.
        for (days, exact) in [(0.5, true), (5.0, false)] {
            let duration = days * 86_400.0;
            let mut r1 = Rng::new(21);
            let reference = synthetic_wind(&mut r1, 8.0, 2.0, 600.0, 0.05, 30.0, duration);
            let mut w = SyntheticWind::new(
                Rng::new(21),
                WindShape {
                    mean: 8.0,
                    a: 2.0,
                    period: 600.0,
                    jitter: 0.05,
                    sample: 30.0,
                },
                duration,
            );
            let mut worst: f64 = 0.0;
            let mut t = 0.0;
            while t <= duration {
                let (a, b) = (reference.eval(t), w.at(t));
                if exact {
                    assert_eq!(a.to_bits(), b.to_bits(), "t = {t}");
                }
                worst = worst.max((a - b).abs() / a.abs().max(1.0));
                t += 7.0;
            }
            assert!(worst < 1e-13, "{days} days: {worst}");
            assert!(
                w.ys.len() <= 3 * SyntheticWind::BLOCK,
                "{} samples held",
                w.ys.len()
            );
            assert!(w.m.len() <= 3 * SyntheticWind::BLOCK);
        }
    }

    #[test]
    fn synthetic_wind_stays_near_its_mean() {
        let mut rng = Rng::new(9);
        let sp = synthetic_wind(&mut rng, 8.0, 2.0, 600.0, 0.05, 30.0, 3600.0);
        let ws: Vec<f64> = (0..3600).map(|k| sp.eval(k as f64).max(0.0)).collect();
        let mean = ws.iter().sum::<f64>() / ws.len() as f64;
        assert!((mean - 8.0).abs() < 2.0);
        assert!(ws.iter().all(|v| *v > 4.0 && *v < 12.0));
    }
}
