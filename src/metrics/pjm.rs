//! The PJM regulation performance score (PJM Manual 12 §4.5.6, as summarised in docs/src/models-metrics.md):
//! accuracy, delay and precision over 5-minute windows of 10-s samples, averaged per hour.
//!
//! Choices the Manual leaves open, made here:
//! - **Samples**: the demand (the "signal") and the plant output (the "response") are averaged
//!   over consecutive 10-s bins from the run's start (`floor(t / 10 s)`); a last incomplete bin is
//!   dropped. Bin averages rather than instantaneous samples, so a step period that does not
//!   divide 10 s (the paper's 0.03 s) gives no aliasing.
//! - **Regulation signal**: PJM scores the deviation from a base point that is not itself scored.
//!   The workbench's demand is a total. When its generator has a base (a REG-A signal around
//!   `base_kw` or a base profile, [`crate::scenario::RegulationBase`]) that base is the base
//!   point, as for a real regulating resource; otherwise (constant, step, ramp or file demand)
//!   the base point is taken as the hourly mean of the demand ([`BaseKind`] says which). The
//!   base is subtracted from signal and response alike; precision is normalised by the hour's
//!   mean |deviation|, the Manual's "hourly average regulation signal".
//! - **Windows**: 5 min = 30 samples, aligned with the run's start; hours are consecutive
//!   blocks of 12 windows from the start. A window is scored only when the data reach 5 min past
//!   its end (every shift can be tried), so the last 5 min of a run serve only as delayed
//!   response; an incomplete last hour is scored on the windows it has.
//! - **Accuracy and delay**: for shifts `delta` of 0…5 min in 10-s steps (only shifts whose
//!   shifted window lies inside the data), accuracy = Pearson correlation of the window's signal
//!   with the response `delta` later, negative or undefined (constant series) counted as 0;
//!   delay = `|(delta − 5 min) / 5 min|`; the `delta` maximising accuracy + delay is kept (the
//!   smallest on ties).
//! - **Precision**: `1 − mean|response − signal| / mean|signal|` over the window without shift,
//!   signal deviations normalised by the hour's mean |deviation|, clipped to [0, 1]; when the
//!   hour's signal has no deviation at all precision is 1 for an exact response, else 0.
//! - **Score**: per window the mean of the three; per hour the mean over its windows; the run's
//!   score and components the mean over hours; an hour passes at ≥ 0.75.

/// Seconds per sample.
pub const SAMPLE_S: f64 = 10.0;
/// Samples per 5-minute window (and the largest shift).
pub const WINDOW_SAMPLES: usize = 30;
/// Samples per hour.
pub const HOUR_SAMPLES: usize = 360;
/// The passing hourly score.
pub const PASS_SCORE: f64 = 0.75;

/// Where the base point of the regulation signal came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BaseKind {
    /// The demand generator's own base (REG-A `base_kw` or base profile).
    Generator,
    /// The hourly mean of the demand (the generator has no base).
    HourlyMean,
}

/// A run's PJM performance score.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PjmScore {
    /// Mean accuracy score over hours.
    pub accuracy: f64,
    /// Mean delay score over hours.
    pub delay: f64,
    /// Mean precision score over hours.
    pub precision: f64,
    /// Mean composite score over hours.
    pub score: f64,
    /// Hours scored (the last may be partial).
    pub hours: usize,
    /// 5-minute windows scored.
    pub windows: usize,
    /// Share of hours scoring at least [`PASS_SCORE`].
    pub pass_share: f64,
}

/// Accumulates 10-s bin averages of signal and response from a stream of steps, scoring each
/// hour as soon as its 5-min shift range is in (so memory holds about an hour of bins, whatever
/// the run's length).
#[derive(Debug, Clone, Default)]
pub struct PjmBins {
    signal: Vec<f64>,
    response: Vec<f64>,
    /// Bin averages of the generator's base (empty when the base is the hourly mean).
    base: Vec<f64>,
    sum_s: f64,
    sum_r: f64,
    sum_b: f64,
    /// Whether the steps carry the generator's base (fixed by the first step).
    has_base: bool,
    count: usize,
    bin: usize,
    /// Steps per bin, when the bin was complete (the first complete count fixes it).
    full: usize,
    /// Hours scored so far.
    hours: HourSums,
}

/// Running sums over scored hours (in hour order, as the batch score sums them).
#[derive(Debug, Clone, Copy)]
struct HourSums {
    acc: f64,
    del: f64,
    pre: f64,
    score: f64,
    hours: usize,
    windows: usize,
    passed: usize,
}

impl Default for HourSums {
    fn default() -> Self {
        // -0.0 is the identity of f64 addition, as `Iterator::sum` starts from it.
        HourSums {
            acc: -0.0,
            del: -0.0,
            pre: -0.0,
            score: -0.0,
            hours: 0,
            windows: 0,
            passed: 0,
        }
    }
}

impl HourSums {
    fn add(&mut self, h: (f64, f64, f64), windows: usize) {
        self.acc += h.0;
        self.del += h.1;
        self.pre += h.2;
        let s = (h.0 + h.1 + h.2) / 3.0;
        self.score += s;
        self.hours += 1;
        self.windows += windows;
        self.passed += usize::from(s >= PASS_SCORE);
    }

    fn score(&self) -> PjmScore {
        let nh = self.hours as f64;
        PjmScore {
            accuracy: self.acc / nh,
            delay: self.del / nh,
            precision: self.pre / nh,
            score: self.score / nh,
            hours: self.hours,
            windows: self.windows,
            pass_share: self.passed as f64 / nh,
        }
    }
}

impl PjmBins {
    /// Adds one step at time `t_s` after the start (steps in increasing time), with the
    /// generator's base point at that step when it has one (every step of a run alike).
    pub fn push(&mut self, t_s: f64, signal: f64, response: f64, base: Option<f64>) {
        let b = (t_s / SAMPLE_S + 1e-9).floor().max(0.0) as usize;
        if b != self.bin && self.count > 0 {
            self.close();
        }
        self.bin = b;
        self.sum_s += signal;
        self.sum_r += response;
        if let Some(x) = base {
            self.has_base = true;
            self.sum_b += x;
        }
        self.count += 1;
    }

    /// Where the base point came from.
    pub fn base_kind(&self) -> BaseKind {
        if self.has_base {
            BaseKind::Generator
        } else {
            BaseKind::HourlyMean
        }
    }

    fn close(&mut self) {
        let k = self.count as f64;
        self.signal.push(self.sum_s / k);
        self.response.push(self.sum_r / k);
        if self.has_base {
            self.base.push(self.sum_b / k);
        }
        self.full = self.full.max(self.count);
        self.sum_s = 0.0;
        self.sum_r = 0.0;
        self.sum_b = 0.0;
        self.count = 0;
        // A complete hour and its shift range: score it and let its bins go.
        if self.signal.len() >= HOUR_SAMPLES + WINDOW_SAMPLES {
            let n = self.signal.len();
            let base = self.has_base.then_some(&self.base[..]);
            let (h, k) = hour(&self.signal, &self.response, base, 0, n);
            self.hours.add(h, k);
            self.signal.drain(..HOUR_SAMPLES);
            self.response.drain(..HOUR_SAMPLES);
            if self.has_base {
                self.base.drain(..HOUR_SAMPLES);
            }
        }
    }

    /// The run's score, counting the last bin when `end_s` completes it (`None` below 10 min
    /// of data).
    pub fn score(&self, end_s: f64) -> Option<PjmScore> {
        let (s, r, b) = self.samples(end_s);
        let mut sums = self.hours;
        if sums.hours == 0 && s.len().min(r.len()) < 2 * WINDOW_SAMPLES {
            return None;
        }
        rest(&s, &r, self.has_base.then_some(&b[..]), &mut sums);
        Some(sums.score())
    }

    /// The samples not yet scored (signal, response, base), with the last bin when `end_s`
    /// completes it.
    fn samples(&self, end_s: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let (mut s, mut r, mut b) = (
            self.signal.clone(),
            self.response.clone(),
            self.base.clone(),
        );
        let last_complete = ((self.bin + 1) as f64 * SAMPLE_S) <= end_s + 1e-9;
        if self.count > 0 && last_complete {
            let k = self.count as f64;
            s.push(self.sum_s / k);
            r.push(self.sum_r / k);
            if self.has_base {
                b.push(self.sum_b / k);
            }
        }
        (s, r, b)
    }
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Pearson correlation; 0 when either series is constant.
fn correlation(a: &[f64], b: &[f64]) -> f64 {
    let (ma, mb) = (mean(a), mean(b));
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        let (dx, dy) = (x - ma, y - mb);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    // Relative threshold: a series constant up to rounding has no defined correlation.
    let scale = (ma.abs() + mb.abs()).max(1.0);
    let tiny = 1e-24 * scale * scale * a.len() as f64;
    if saa <= tiny || sbb <= tiny {
        0.0
    } else {
        sab / (saa * sbb).sqrt()
    }
}

/// The score of 10-s samples `signal` and `response` (same length) with the hourly mean as the
/// base point; `None` when the data are shorter than 10 min (one window and its 5-min shift
/// range).
pub fn score(signal: &[f64], response: &[f64]) -> Option<PjmScore> {
    score_about(signal, response, None)
}

/// [`score`] with the base point of each sample given (`Some`, the generator's base) or the
/// hourly mean (`None`).
pub fn score_about(signal: &[f64], response: &[f64], base: Option<&[f64]>) -> Option<PjmScore> {
    let n = signal.len().min(response.len());
    if n < 2 * WINDOW_SAMPLES || base.is_some_and(|b| b.len() < n) {
        return None;
    }
    let mut sums = HourSums::default();
    rest(signal, response, base, &mut sums);
    Some(sums.score())
}

/// Scores the hours of `signal`/`response` from the start into `sums` (an incomplete last hour
/// on the windows it has).
fn rest(signal: &[f64], response: &[f64], base: Option<&[f64]>, sums: &mut HourSums) {
    let n = signal.len().min(response.len());
    let mut h0 = 0;
    while h0 + 2 * WINDOW_SAMPLES <= n {
        let (h, k) = hour(signal, response, base, h0, n);
        sums.add(h, k);
        h0 += HOUR_SAMPLES;
    }
}

/// Mean accuracy, delay and precision of the hour starting at sample `h0` of `n`, and its
/// windows scored; deviations from `base` per sample when given, else from the hour's mean.
fn hour(
    signal: &[f64],
    response: &[f64],
    base: Option<&[f64]>,
    h0: usize,
    n: usize,
) -> ((f64, f64, f64), usize) {
    let h1 = (h0 + HOUR_SAMPLES).min(n);
    // A time-varying base is subtracted before correlating (a constant one would not change
    // the correlation, so the hourly-mean path correlates the totals as they are).
    let devs = base.map(|b| {
        let d = |x: &[f64]| -> Vec<f64> { (h0..n).map(|i| x[i] - b[i]).collect() };
        (d(signal), d(response))
    });
    let (sig_all, resp_all, off) = match &devs {
        Some((s, r)) => (&s[..], &r[..], h0),
        None => (signal, response, 0),
    };
    let norm = match &devs {
        Some((s, _)) => mean(&s[..h1 - h0].iter().map(|d| d.abs()).collect::<Vec<_>>()),
        None => {
            let m = mean(&signal[h0..h1]);
            mean(
                &signal[h0..h1]
                    .iter()
                    .map(|s| (s - m).abs())
                    .collect::<Vec<_>>(),
            )
        }
    };
    // The scale of the totals, for the "no deviation at all" thresholds.
    let scale = mean(&signal[h0..h1]).abs().max(1.0);
    let (mut acc, mut del, mut pre, mut k) = (0.0, 0.0, 0.0, 0);
    let mut w0 = h0;
    while w0 + WINDOW_SAMPLES <= h1 && w0 + 2 * WINDOW_SAMPLES <= n {
        let sig = &sig_all[w0 - off..w0 - off + WINDOW_SAMPLES];
        let mut best = (f64::NEG_INFINITY, 0.0, 0.0);
        for d in 0..=WINDOW_SAMPLES {
            let r = &resp_all[w0 - off + d..w0 - off + d + WINDOW_SAMPLES];
            let a = correlation(sig, r).max(0.0);
            let dl = ((d as f64 - WINDOW_SAMPLES as f64) / WINDOW_SAMPLES as f64).abs();
            if a + dl > best.0 + 1e-12 {
                best = (a + dl, a, dl);
            }
        }
        let err = mean(
            &(w0..w0 + WINDOW_SAMPLES)
                .map(|i| (response[i] - signal[i]).abs())
                .collect::<Vec<_>>(),
        );
        let p = if norm > 1e-12 * scale {
            (1.0 - err / norm).clamp(0.0, 1.0)
        } else if err <= 1e-9 * scale {
            1.0
        } else {
            0.0
        };
        acc += best.1;
        del += best.2;
        pre += p;
        k += 1;
        w0 += WINDOW_SAMPLES;
    }
    let k_f = k as f64;
    ((acc / k_f, del / k_f, pre / k_f), k)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;

    /// A regulation-like signal around 50 MW: 10-s samples, lightly smoothed noise, so its
    /// correlation with itself shifted by a minute or more is small.
    fn signal(n: usize, seed: u64) -> Vec<f64> {
        let mut r = Rng::new(seed);
        let mut x = 0.0;
        (0..n)
            .map(|_| {
                x = 0.3 * x + r.normal();
                50_000.0 + 5_000.0 * x
            })
            .collect()
    }

    #[test]
    fn a_perfect_response_scores_one() {
        let s = signal(2 * HOUR_SAMPLES + WINDOW_SAMPLES, 1);
        let p = score(&s, &s).unwrap();
        assert!((p.accuracy - 1.0).abs() < 1e-12, "{p:?}");
        assert_eq!(p.delay, 1.0);
        assert_eq!(p.precision, 1.0);
        assert!((p.score - 1.0).abs() < 1e-12);
        assert_eq!((p.hours, p.windows, p.pass_share), (2, 24, 1.0));
    }

    #[test]
    fn a_two_minute_delay_scores_delay_0_6_with_full_accuracy() {
        // One hour of windows and the 5 min after it.
        let n = HOUR_SAMPLES + WINDOW_SAMPLES;
        let s = signal(n, 2);
        // response(t) = signal(t - 2 min), the first sample held before the start.
        let resp: Vec<f64> = (0..n).map(|i| s[i.saturating_sub(12)]).collect();
        let p = score(&s, &resp).unwrap();
        assert_eq!((p.hours, p.windows), (1, 12));
        assert!(p.accuracy > 0.999, "{p:?}");
        assert!((p.delay - 0.6).abs() < 1e-12, "{p:?}");
        // Precision of a late response is poor: it is scored without the shift.
        assert!(p.precision < 0.3, "{p:?}");
    }

    #[test]
    fn a_constant_response_scores_low() {
        let s = signal(HOUR_SAMPLES + WINDOW_SAMPLES, 3);
        let resp = vec![50_000.0; s.len()];
        let p = score(&s, &resp).unwrap();
        assert_eq!(p.accuracy, 0.0);
        assert!(p.precision < 0.1, "{p:?}");
        assert!(p.score < 0.5 && p.pass_share == 0.0, "{p:?}");
    }

    #[test]
    fn bins_average_steps_that_do_not_divide_ten_seconds() {
        let mut b = PjmBins::default();
        let dt = 0.03;
        let n = (65.0 / dt) as usize;
        for k in 0..n {
            let t = k as f64 * dt;
            b.push(t, t, 2.0 * t, None);
        }
        let (s, r, _) = b.samples(n as f64 * dt);
        assert_eq!(s.len(), 6, "the partial bin at 60-65 s is dropped");
        for (i, (x, y)) in s.iter().zip(&r).enumerate() {
            let mid = 10.0 * i as f64 + 5.0;
            assert!((x - mid).abs() < 0.02, "{i}: {x}");
            assert!((y - 2.0 * x).abs() < 1e-9);
        }
        assert!(score(&s, &r).is_none(), "shorter than 10 min");
    }

    #[test]
    fn a_biased_signal_is_scored_about_the_generators_base() {
        // A whole hour 1 MW above a 50 MW base, answered 0.5 MW above it: about the base the
        // precision is 1 - 0.5/1 = 0.5; about the hourly mean the signal has no deviation and
        // the response is off, so precision is 0. Both constant: accuracy 0.
        let n = HOUR_SAMPLES + WINDOW_SAMPLES;
        let s = vec![51_000.0; n];
        let r = vec![50_500.0; n];
        let base = vec![50_000.0; n];
        let about_base = score_about(&s, &r, Some(&base)).unwrap();
        assert!((about_base.precision - 0.5).abs() < 1e-12, "{about_base:?}");
        assert_eq!(about_base.accuracy, 0.0);
        let about_mean = score(&s, &r).unwrap();
        assert_eq!(about_mean.precision, 0.0);
    }

    #[test]
    fn a_moving_base_is_removed_before_correlating() {
        // The base ramps 20 MW over the hour (1.5 MW per window); the regulation itself is
        // noise of about 0.5 MW. A response that follows the base but not the regulation must
        // not score the ramp's correlation.
        let n = HOUR_SAMPLES + WINDOW_SAMPLES;
        let base: Vec<f64> = (0..n).map(|i| 40_000.0 + 50.0 * i as f64).collect();
        let reg = signal(n, 5);
        let s: Vec<f64> = (0..n)
            .map(|i| base[i] + 0.1 * (reg[i] - 50_000.0))
            .collect();
        let follows_base = score_about(&s, &base, Some(&base)).unwrap();
        assert!(follows_base.accuracy < 0.3, "{follows_base:?}");
        let exact = score_about(&s, &s, Some(&base)).unwrap();
        assert!((exact.accuracy - 1.0).abs() < 1e-12 && exact.precision == 1.0);
        // About the hourly mean the ramp dominates: the same response looks accurate.
        assert!(score(&s, &base).unwrap().accuracy > 0.5);
    }

    #[test]
    fn streamed_hours_about_a_base_score_as_the_batch() {
        let n = 2 * HOUR_SAMPLES + HOUR_SAMPLES / 3;
        let s = signal(n, 6);
        let base: Vec<f64> = (0..n).map(|i| 49_000.0 + 3.0 * i as f64).collect();
        let resp: Vec<f64> = (0..n)
            .map(|i| 0.8 * s[i.saturating_sub(4)] + 9000.0)
            .collect();
        let mut b = PjmBins::default();
        for i in 0..n {
            b.push(i as f64 * SAMPLE_S, s[i], resp[i], Some(base[i]));
        }
        assert_eq!(b.base_kind(), BaseKind::Generator);
        let streamed = b.score(n as f64 * SAMPLE_S).unwrap();
        assert_eq!(streamed, score_about(&s, &resp, Some(&base)).unwrap());
        assert_ne!(streamed, score(&s, &resp).unwrap());
    }

    #[test]
    fn streamed_hours_score_as_the_batch() {
        // 5.5 h of 10-s samples: five hours scored on the way, the rest at the end.
        let n = 5 * HOUR_SAMPLES + HOUR_SAMPLES / 2;
        let s = signal(n, 4);
        let resp: Vec<f64> = (0..n)
            .map(|i| 0.9 * s[i.saturating_sub(7)] + 3000.0)
            .collect();
        let mut b = PjmBins::default();
        for i in 0..n {
            b.push(i as f64 * SAMPLE_S, s[i], resp[i], None);
        }
        assert!(
            b.signal.len() < HOUR_SAMPLES + WINDOW_SAMPLES,
            "bins are let go"
        );
        let streamed = b.score(n as f64 * SAMPLE_S).unwrap();
        assert_eq!(streamed, score(&s, &resp).unwrap());
        assert_eq!(streamed.hours, 6);
    }
}
