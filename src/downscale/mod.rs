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
//!   bounds `0 ≤ GHI ≤ 1.5 GHI_clear`.
//! - **Beam and diffuse**: Erbs's diffuse fraction of the generated GHI, corrected to the
//!   interval's mean DHI the same way (`0 ≤ DHI ≤ GHI`), and DNI by closure
//!   `DNI = (GHI − DHI) / cos z`, at most the extraterrestrial irradiance (the diffuse part
//!   takes the rest where that bound binds).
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
