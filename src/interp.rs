//! Interpolation: piecewise-linear tables and natural cubic splines.

/// Linear interpolation in a table with strictly increasing `xs`; outside the table returns
/// `left` / `right` (as `numpy.interp(..., left, right)`).
pub fn interp_table(xs: &[f64], ys: &[f64], x: f64, left: f64, right: f64) -> f64 {
    // partition_point gives the first index with xs[i] > x.
    interp_at(xs, ys, x, (left, right), |xs| {
        xs.partition_point(|&v| v <= x)
    })
}

/// [`interp_table`] with the search started from `hint` (the index it found last), which it
/// updates: a turbine's speed moves little between steps, so the interval is found in a step
/// or two rather than by a binary search over the table. The same interval, so the same bits.
pub fn interp_table_from(
    xs: &[f64],
    ys: &[f64],
    x: f64,
    (left, right): (f64, f64),
    hint: &mut usize,
) -> f64 {
    interp_at(xs, ys, x, (left, right), |xs| {
        // The first index with xs[i] > x, as partition_point finds it (xs strictly increasing).
        let n = xs.len();
        let mut i = (*hint).min(n);
        while i < n && xs[i] <= x {
            i += 1;
        }
        while i > 0 && xs[i - 1] > x {
            i -= 1;
        }
        *hint = i;
        i
    })
}

/// The interpolation both searches share: `find` returns the first index of `xs` (cut to the
/// table's length) whose value exceeds `x`, called only for `x` inside the table.
fn interp_at(
    xs: &[f64],
    ys: &[f64],
    x: f64,
    (left, right): (f64, f64),
    find: impl FnOnce(&[f64]) -> usize,
) -> f64 {
    debug_assert_eq!(xs.len(), ys.len());
    let n = xs.len().min(ys.len());
    if n == 0 || x.is_nan() {
        return f64::NAN;
    }
    if x < xs[0] {
        return left;
    }
    if x > xs[n - 1] {
        return right;
    }
    let i = find(&xs[..n]);
    if i == 0 {
        return ys[0];
    }
    if i >= n {
        return ys[n - 1];
    }
    let (x0, x1, y0, y1) = (xs[i - 1], xs[i], ys[i - 1], ys[i]);
    y0 + (y1 - y0) * (x - x0) / (x1 - x0)
}

/// Resamples `(ts, ys)` onto the regular grid `t0 + k*dt`, `k = 0..n`, by linear interpolation.
///
/// The caller has checked that the grid lies inside `[ts[0], ts[last]]`; a grid time exactly at a
/// sample returns that sample. Runs in O(len + n).
pub fn resample_linear(ts: &[f64], ys: &[f64], t0: f64, dt: f64, n: usize) -> Vec<f64> {
    let mut c = Cursor::default();
    (0..n)
        .map(|k| {
            let t = t0 + k as f64 * dt;
            match c.seek(ts.len(), |i| ts[i], t) {
                None => ys[0],
                Some((j, w)) => ys[j] + (ys[j + 1] - ys[j]) * w,
            }
        })
        .collect()
}

/// A forward-only position in sorted sample times, for linear interpolation at increasing
/// query times (so an input stream resamples a file in O(1) per step without a grid array).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Cursor {
    j: usize,
}

impl Cursor {
    /// Moves to the last sample pair `(j, j + 1)` starting at or before `t` (never past the
    /// last pair) of `len` samples with times `time(i)`; returns `j` and the weight of `j + 1`
    /// (clamped to `[0, 1]`), or `None` for a single sample.
    pub fn seek(
        &mut self,
        len: usize,
        time: impl Fn(usize) -> f64,
        t: f64,
    ) -> Option<(usize, f64)> {
        let last = len.saturating_sub(1);
        while self.j + 1 < last && time(self.j + 1) <= t {
            self.j += 1;
        }
        if len == 1 {
            return None;
        }
        let (ta, tb) = (time(self.j), time(self.j + 1));
        Some((self.j, ((t - ta) / (tb - ta)).clamp(0.0, 1.0)))
    }
}

/// Directions (deg) unwrapped along the series, each step the shorter arc (so 359 -> 1 deg
/// interpolates through 0).
pub fn unwrap_deg(ys: &[f64]) -> Vec<f64> {
    let mut out = Vec::with_capacity(ys.len());
    let mut prev: f64 = 0.0;
    for (i, &y) in ys.iter().enumerate() {
        if i == 0 {
            prev = y;
        } else {
            let mut d = y - prev.rem_euclid(360.0);
            if d > 180.0 {
                d -= 360.0;
            } else if d < -180.0 {
                d += 360.0;
            }
            prev += d;
        }
        out.push(prev);
    }
    out
}

/// Natural cubic spline through `(xs, ys)` (strictly increasing `xs`, at least 2 points).
#[derive(Debug, Clone)]
pub struct CubicSpline {
    xs: Vec<f64>,
    ys: Vec<f64>,
    m: Vec<f64>, // second derivatives at the knots
}

impl CubicSpline {
    /// Builds the spline with zero second derivative at both ends.
    pub fn natural(xs: &[f64], ys: &[f64]) -> Self {
        let n = xs.len();
        assert!(n >= 2 && ys.len() == n, "spline needs >= 2 matching points");
        CubicSpline {
            m: natural_second_derivatives(xs, ys),
            xs: xs.to_vec(),
            ys: ys.to_vec(),
        }
    }

    /// Value at `x` (clamped to the end values outside the knots).
    pub fn eval(&self, x: f64) -> f64 {
        let n = self.xs.len();
        if x <= self.xs[0] {
            return self.ys[0];
        }
        if x >= self.xs[n - 1] {
            return self.ys[n - 1];
        }
        let i = self.xs.partition_point(|&v| v <= x).clamp(1, n - 1);
        spline_piece(
            (self.xs[i - 1], self.xs[i]),
            (self.ys[i - 1], self.ys[i]),
            (self.m[i - 1], self.m[i]),
            x,
        )
    }
}

/// The second derivatives of the natural cubic spline through `(xs, ys)` (zero at both ends;
/// Thomas algorithm on the tridiagonal system of the interior ones).
pub fn natural_second_derivatives(xs: &[f64], ys: &[f64]) -> Vec<f64> {
    let n = xs.len();
    let mut m = vec![0.0; n];
    if n > 2 {
        let mut c_prime = vec![0.0; n];
        let mut d_prime = vec![0.0; n];
        for i in 1..n - 1 {
            let h0 = xs[i] - xs[i - 1];
            let h1 = xs[i + 1] - xs[i];
            let a = h0 / 6.0;
            let b = (h0 + h1) / 3.0;
            let c = h1 / 6.0;
            let d = (ys[i + 1] - ys[i]) / h1 - (ys[i] - ys[i - 1]) / h0;
            let denom = b - a * c_prime[i - 1];
            c_prime[i] = c / denom;
            d_prime[i] = (d - a * d_prime[i - 1]) / denom;
        }
        for i in (1..n - 1).rev() {
            m[i] = d_prime[i] - c_prime[i] * m[i + 1];
        }
    }
    m
}

/// The cubic piece between knots `x = (x0, x1)` with values `y` and second derivatives `m`, at `t`.
#[inline]
pub fn spline_piece(x: (f64, f64), y: (f64, f64), m: (f64, f64), t: f64) -> f64 {
    let h = x.1 - x.0;
    let a = (x.1 - t) / h;
    let b = (t - x.0) / h;
    a * y.0 + b * y.1 + ((a * a * a - a) * m.0 + (b * b * b - b) * m.1) * h * h / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hinted_search_gives_the_bits_of_the_binary_search() {
        let mut s: u64 = 0x853c_49e6_748f_ea9b;
        let mut next = || {
            s ^= s << 13;
            s ^= s >> 7;
            s ^= s << 17;
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for n in [1usize, 2, 3, 7, 55] {
            let mut xs = vec![next() * 3.0];
            for _ in 1..n {
                let last = xs[xs.len() - 1];
                xs.push(last + 0.01 + next());
            }
            let ys: Vec<f64> = (0..n).map(|_| next() * 5000.0 - 100.0).collect();
            let span = xs[n - 1] - xs[0] + 2.0;
            let mut hint = 0;
            let mut specials = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.0, 0.0];
            specials.extend(xs.iter().copied());
            for k in 0..20_000 {
                let x = match k % 4 {
                    // A slow walk (the turbine's case), jumps, knots and hostile values.
                    0 | 1 => xs[0] - 1.0 + span * (0.5 + 0.5 * (k as f64 / 3000.0).sin()),
                    2 => xs[0] - 1.0 + span * next(),
                    _ => specials[k / 4 % specials.len()],
                };
                if k % 997 == 0 {
                    hint = (next() * 80.0) as usize;
                }
                let a = interp_table(&xs, &ys, x, -7.0, 9.0);
                let b = interp_table_from(&xs, &ys, x, (-7.0, 9.0), &mut hint);
                assert_eq!(a.to_bits(), b.to_bits(), "n {n} x {x}");
            }
        }
    }

    #[test]
    fn table_matches_numpy_interp() {
        let xs = [0.0, 1.0, 3.0];
        let ys = [0.0, 10.0, 30.0];
        assert_eq!(interp_table(&xs, &ys, 2.0, -1.0, -2.0), 20.0);
        assert_eq!(interp_table(&xs, &ys, -0.1, -1.0, -2.0), -1.0);
        assert_eq!(interp_table(&xs, &ys, 3.1, -1.0, -2.0), -2.0);
        assert_eq!(interp_table(&xs, &ys, 3.0, -1.0, -2.0), 30.0);
        assert_eq!(interp_table(&xs, &ys, 1.0, -1.0, -2.0), 10.0);
    }

    #[test]
    fn resample_hits_samples_and_midpoints() {
        let ts = [0.0, 2.0, 4.0];
        let ys = [0.0, 2.0, 0.0];
        let r = resample_linear(&ts, &ys, 0.0, 1.0, 5);
        assert_eq!(r, vec![0.0, 1.0, 2.0, 1.0, 0.0]);
    }

    #[test]
    fn spline_reproduces_lines_and_knots() {
        let xs = [0.0, 1.0, 2.5, 4.0];
        let ys: Vec<f64> = xs.iter().map(|x| 3.0 * x - 1.0).collect();
        let s = CubicSpline::natural(&xs, &ys);
        for x in [0.3, 1.7, 3.9] {
            assert!((s.eval(x) - (3.0 * x - 1.0)).abs() < 1e-12);
        }
        let ys2 = [1.0, -2.0, 5.0, 0.5];
        let s2 = CubicSpline::natural(&xs, &ys2);
        for (x, y) in xs.iter().zip(ys2) {
            assert!((s2.eval(*x) - y).abs() < 1e-12);
        }
    }
}
