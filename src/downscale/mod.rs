//! Downscaling a year of 30-min weather (an NSRDB file) to the plant step, seeded.
//!
//! Interpolated 30-min irradiance is far smoother than what a plant sees. The irradiance is
//! therefore built through the clear-sky index `k = GHI / GHI_clear`:
//!
//! - **Clear sky** at each step: Haurwitz's shape ([`crate::solar::clearsky`]) from the
//!   project's sun position, scaled so that it passes through the file's own (NSRDB) clear-sky
//!   GHI at each interval's stamp, the scale interpolated linearly between stamps (continuous).
//! - **Base index**: the file's 30-min index `k_j = GHI_j / GHI_clear_j`, interpolated linearly
//!   between stamps.
//! - **Variability**: a seeded process added to the index, by class of the interval (clear,
//!   broken, overcast, [`Class::of`]): a cloud-shadow telegraph (sunny/shaded with
//!   exponential dwell times, its edges smoothed with a first-order lag) plus an
//!   Ornstein–Uhlenbeck texture. Its state carries over interval boundaries, so the series is
//!   continuous; its parameters are [`IrradianceParams`].
//! - **Means and bounds**: each interval is generated as a block and corrected so that the mean
//!   of its steps equals the file's value (to 1e-9 relative) with a correction shaped as
//!   `sin²` over the interval (zero at both ends: no step at the boundary), iterated with the
//!   bounds `0 ≤ GHI ≤ min(1.5 GHI_clear, top of atmosphere)`.
//! - **Beam and diffuse**: Erbs's diffuse fraction of the generated GHI, corrected to the
//!   interval's mean DHI the same way, within `GHI − DNI_clear cos z ≤ DHI ≤ GHI` (the beam is
//!   at most the file's clear-sky beam: enhancement is diffuse; where that floor binds the DHI
//!   mean gives way), and DNI by closure `DNI = (GHI − DHI) / cos z`.
//!
//! An interval's value is taken as the mean over the interval *centred* on its stamp
//! (`[t_j − 15 min, t_j + 15 min)`): NSRDB's 30-min values are instantaneous satellite
//! estimates at the stamp (the file's zenith angle is the stamp's), the best estimate of that
//! centred mean.

pub mod fit;
pub mod irradiance;
pub mod wind;

pub use irradiance::{Class, ClassParams, IrradianceDownscaler, IrradianceParams, NsrdbIrradiance};
pub use wind::{NsrdbWind, WindDownscaler, WindParams};

/// The plant-step grid `t0 + k dt` against a file's intervals of `interval_s` centred on
/// uniformly spaced stamps from `first_centre_s`: which interval holds a step, and which
/// steps an interval holds — one rounding for both, so they always agree.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Grid {
    /// First stamp (interval centre), Unix s.
    pub first_centre_s: f64,
    /// Interval length, s.
    pub interval_s: f64,
    /// Run start, Unix s.
    pub t0_unix_s: f64,
    /// Plant step, s.
    pub dt_s: f64,
}

impl Grid {
    /// Position of run step `k` in intervals from the first interval's start.
    pub fn x(&self, k: usize) -> f64 {
        let t = self.t0_unix_s + k as f64 * self.dt_s;
        (t - (self.first_centre_s - self.interval_s / 2.0)) / self.interval_s
    }

    /// The interval of step `k` among `n` (`None` outside them).
    pub fn interval_of(&self, k: usize, n: usize) -> Option<usize> {
        let x = self.x(k);
        (x >= 0.0 && x < n as f64).then(|| crate::num::floor_index(x, n.saturating_sub(1)))
    }

    /// The steps of interval `j`: `first(j) .. first(j + 1)`.
    pub fn steps_of(&self, j: usize) -> (usize, usize) {
        (self.first(j), self.first(j + 1))
    }

    /// The first step at or after interval `j`'s start, found from an estimate and settled by
    /// [`Self::x`] itself.
    fn first(&self, j: usize) -> usize {
        let start = self.first_centre_s - self.interval_s / 2.0 + j as f64 * self.interval_s;
        let guess = crate::num::floor_index(
            ((start - self.t0_unix_s) / self.dt_s).ceil(),
            usize::MAX / 4,
        );
        let mut k = guess.saturating_sub(2);
        while self.x(k) < j as f64 {
            k += 1;
        }
        k
    }
}
