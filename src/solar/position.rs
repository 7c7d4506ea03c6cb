//! Sun position from time and site, to NREL-SPA-class accuracy.
//!
//! The ephemeris is SG2 (Blanc & Wald 2012, "The SG2 algorithm for a fast and accurate
//! computation of the position of the Sun for multi-decadal time period", Solar Energy 86):
//! heliocentric longitude, radius vector, nutation in longitude and true obliquity as short
//! trigonometric fits of VSOP87/IAU series (published coefficients below), accurate to about
//! 0.003 deg over 1980-2030. The rest follows NREL's SPA (Reda & Andreas 2004): aberration,
//! apparent sidereal time, topocentric parallax and the refraction correction (its eq. 42, with
//! pressure and temperature). The tests hold it to 0.01 deg against pvlib's NREL-SPA over the
//! SRRL reference day (it agrees to about 0.003 deg).

use std::f64::consts::PI;

const DEG: f64 = PI / 180.0;

/// Sun position at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct SunPosition {
    /// Topocentric zenith angle without refraction, deg.
    pub zenith_deg: f64,
    /// Apparent zenith angle (with refraction), deg.
    pub apparent_zenith_deg: f64,
    /// Azimuth, deg clockwise from north.
    pub azimuth_deg: f64,
    /// Topocentric declination, deg.
    pub declination_deg: f64,
    /// Earth-sun distance, AU.
    pub distance_au: f64,
}

impl SunPosition {
    /// Whether the sun is above the horizon in the sense of sunrise and sunset (its upper limb
    /// with standard refraction: true elevation above -0.8333 deg, SPA's `h0'`).
    pub fn is_up(&self) -> bool {
        90.0 - self.zenith_deg > -0.8333
    }
}

/// Site of a solar computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Latitude, deg north.
    pub latitude_deg: f64,
    /// Longitude, deg east.
    pub longitude_deg: f64,
    /// Elevation, m (parallax; and pressure when none is given).
    pub elevation_m: f64,
}

/// Standard-atmosphere pressure at `elevation_m`, mbar.
pub fn pressure_mbar(elevation_m: f64) -> f64 {
    1013.25 * (1.0 - 2.255_77e-5 * elevation_m).max(0.0).powf(5.255_88)
}

/// TT - UT1, s, for a (fractional) year: the Espenak & Meeus polynomials of NASA's eclipse
/// pages for 1961-2050, a constant 69 s outside.
pub fn delta_t_s(year: f64) -> f64 {
    if (1961.0..1986.0).contains(&year) {
        let t = year - 1975.0;
        45.45 + 1.067 * t - t * t / 260.0 - t * t * t / 718.0
    } else if (1986.0..2005.0).contains(&year) {
        let t = year - 2000.0;
        63.86 + 0.3345 * t - 0.060374 * t * t
            + 0.0017275 * t.powi(3)
            + 0.000651814 * t.powi(4)
            + 0.00002373599 * t.powi(5)
    } else if (2005.0..=2050.0).contains(&year) {
        let t = year - 2000.0;
        62.92 + 0.32217 * t + 0.005589 * t * t
    } else {
        69.0
    }
}

/// SG2 heliocentric-longitude terms: (frequency 1/day, amplitude rad, phase rad).
const SG2_L: [(f64, f64, f64); 10] = [
    (1.0 / 365.261278, 3.401508e-2, 1.600780),
    (1.0 / 182.632412, 3.486440e-4, 1.662976),
    (1.0 / 29.530634, 3.136227e-5, -1.195905),
    (1.0 / 399.529850, 3.578979e-5, -1.042052),
    (1.0 / 291.956812, 2.676185e-5, 2.012613),
    (1.0 / 583.598201, 2.333925e-5, -2.867714),
    (1.0 / 4652.629372, 1.221214e-5, 1.225038),
    (1.0 / 1450.236684, 1.217941e-5, -0.828601),
    (1.0 / 199.459709, 1.343914e-5, -3.108253),
    (1.0 / 365.355291, 8.499475e-4, -2.353709),
];

/// The sun's position at Unix time `unix_s` seen from `site`, refraction computed for
/// `pressure_mbar` and `air_temp_c`.
pub fn sun_position_p(
    unix_s: f64,
    site: &Site,
    pressure_mbar: f64,
    air_temp_c: f64,
) -> SunPosition {
    topocentric(unix_s, site).refracted(pressure_mbar, air_temp_c)
}

/// The sun seen from a site before refraction: what depends on time and place only (the
/// weather's pressure and temperature enter through [`Topocentric::refracted`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Topocentric {
    /// Topocentric elevation without refraction, deg.
    pub elevation_deg: f64,
    /// Azimuth, deg clockwise from north.
    pub azimuth_deg: f64,
    /// Topocentric declination, deg.
    pub declination_deg: f64,
    /// Earth-sun distance, AU.
    pub distance_au: f64,
}

impl Topocentric {
    /// The position with SPA's refraction correction (its eq. 42) for `pressure_mbar` and
    /// `air_temp_c`.
    pub fn refracted(&self, pressure_mbar: f64, air_temp_c: f64) -> SunPosition {
        let e0 = self.elevation_deg;
        let refraction = if e0 >= -(0.266_67 + 0.566_7) {
            (pressure_mbar / 1010.0) * (283.0 / (273.0 + air_temp_c)) * 1.02
                / (60.0 * ((e0 + 10.3 / (e0 + 5.11)) * DEG).tan())
        } else {
            0.0
        };
        SunPosition {
            zenith_deg: 90.0 - e0,
            apparent_zenith_deg: 90.0 - (e0 + refraction),
            azimuth_deg: self.azimuth_deg,
            declination_deg: self.declination_deg,
            distance_au: self.distance_au,
        }
    }
}

/// The sun's unrefracted position at Unix time `unix_s` seen from `site` (SG2 ephemeris, SPA's
/// aberration, sidereal time and parallax).
pub fn topocentric(unix_s: f64, site: &Site) -> Topocentric {
    let jd_ut = unix_s / 86_400.0 + 2_440_587.5;
    let year = 1970.0 + unix_s / (365.2425 * 86_400.0);
    let jd_tt = jd_ut + delta_t_s(year) / 86_400.0;
    // SG2 time variables: days since 1980-01-01 00:00 (TT and UT).
    let jt = jd_tt - 2_444_239.5;
    let tau = 2.0 * PI;
    let mut l = jt / 58.130101 + 1.742145;
    for (f, rho, phi) in SG2_L {
        l += rho * (tau * f * jt - phi).cos();
    }
    let r = 1.000140 + 0.016704 * (tau * jt / 365.254902 + 3.091159).cos();
    let dpsi = 8.329092e-5 * (tau * jt / 6791.164405 + 2.052757).cos();
    let eps =
        -6.216374e-9 * jt + 4.091383e-1 + 4.456183e-5 * (tau * jt / 6791.164405 - 2.660352).cos();
    // Aberration: -20.4898 arcsec / R.
    let aberr = -20.4898 / 3600.0 * DEG / r;
    let lambda = l + PI + dpsi + aberr;
    let (sl, cl) = lambda.sin_cos();
    let alpha = (sl * eps.cos()).atan2(cl);
    let delta = (sl * eps.sin()).asin();
    // Apparent sidereal time at Greenwich (IAU 1982 mean + equation of the equinoxes).
    let d = jd_ut - 2_451_545.0;
    let t = d / 36_525.0;
    let gmst = 280.460_618_37 + 360.985_647_366_29 * d + t * t * (0.000_387_933 - t / 38_710_000.0);
    let nu = gmst * DEG + dpsi * eps.cos();
    let h = nu + site.longitude_deg * DEG - alpha;
    // Topocentric correction (SPA 3.12): parallax of 8.794 arcsec / R.
    let phi = site.latitude_deg * DEG;
    let xi = 8.794 / 3600.0 * DEG / r;
    let u = (0.996_647_19 * phi.tan()).atan();
    let x = u.cos() + site.elevation_m / 6_378_140.0 * phi.cos();
    let y = 0.996_647_19 * u.sin() + site.elevation_m / 6_378_140.0 * phi.sin();
    let d_alpha = (-x * xi.sin() * h.sin()).atan2(delta.cos() - x * xi.sin() * h.cos());
    let delta_p =
        ((delta.sin() - y * xi.sin()) * d_alpha.cos()).atan2(delta.cos() - x * xi.sin() * h.cos());
    let h_p = h - d_alpha;
    let e0 = (phi.sin() * delta_p.sin() + phi.cos() * delta_p.cos() * h_p.cos()).asin() / DEG;
    let az_astro = h_p
        .sin()
        .atan2(h_p.cos() * phi.sin() - delta_p.tan() * phi.cos())
        / DEG;
    Topocentric {
        elevation_deg: e0,
        azimuth_deg: (az_astro + 180.0).rem_euclid(360.0),
        declination_deg: delta_p / DEG,
        distance_au: r,
    }
}

/// Spacing of the knots [`SunTrack`] interpolates between, s.
pub const TRACK_KNOT_S: f64 = 60.0;

/// The unrefracted sun position at a fine time step, interpolated between full ephemeris
/// evaluations on knots every [`TRACK_KNOT_S`] of absolute (Unix) time: four-point Lagrange
/// interpolation of the sun's unit vector (east, north, up), its declination and distance.
///
/// Why the vector: it is smooth everywhere (an angle wraps at north and turns fast near the
/// zenith). Why it is accurate: inside the middle interval the error of cubic interpolation is
/// at most `(9/16) / 24 * h^4 * M4` with `M4` the largest fourth derivative; the vector turns
/// with the earth (`omega = 7.29e-5 rad/s`), so `M4 <= omega^4` and at `h = 60 s` the bound is
/// `8.5e-12 rad` (5e-10 deg); the year-long test holds it to 1e-6 deg. Knots sit on absolute
/// time, so a stream cut into windows or shards, or started elsewhere, interpolates the same
/// knots and gives the same bits. Where the knots straddle a jump of [`delta_t_s`] (its
/// polynomial pieces meet at 1961, 1986, 2005 and 2050) the ephemeris is evaluated directly.
#[derive(Debug, Clone)]
pub struct SunTrack {
    site: Site,
    /// Index (`floor(t / h)`) of the knot `knots[1]`, NaN before the first use.
    base: f64,
    /// Knots `base - 1 ..= base + 2`: sun vector (3), declination, distance.
    knots: [[f64; 5]; 4],
    /// Whether the four knots straddle a jump of `delta_t_s`.
    straddles: bool,
}

/// The position of an interpolated sun vector, declination and distance.
fn angles(v: &[f64; 5]) -> Topocentric {
    Topocentric {
        // The horizontal part of a unit vector: no overflow for hypot to guard against.
        elevation_deg: v[2].atan2((v[0] * v[0] + v[1] * v[1]).sqrt()) / DEG,
        azimuth_deg: (v[0].atan2(v[1]) / DEG).rem_euclid(360.0),
        declination_deg: v[3],
        distance_au: v[4],
    }
}

fn knot(unix_s: f64, site: &Site) -> [f64; 5] {
    let p = topocentric(unix_s, site);
    let (se, ce) = (p.elevation_deg * DEG).sin_cos();
    let (sa, ca) = (p.azimuth_deg * DEG).sin_cos();
    [sa * ce, ca * ce, se, p.declination_deg, p.distance_au]
}

/// Which polynomial piece of [`delta_t_s`] applies at Unix time `unix_s`.
fn delta_t_piece(unix_s: f64) -> u8 {
    let year = 1970.0 + unix_s / (365.2425 * 86_400.0);
    match year {
        y if y < 1961.0 => 0,
        y if y < 1986.0 => 1,
        y if y < 2005.0 => 2,
        y if y <= 2050.0 => 3,
        _ => 4,
    }
}

impl SunTrack {
    /// A track for `site`.
    pub fn new(site: Site) -> Self {
        SunTrack {
            site,
            base: f64::NAN,
            knots: [[0.0; 5]; 4],
            straddles: false,
        }
    }

    /// [`Self::at`], or `None` where the sun is certainly below SPA's sunrise criterion (its
    /// unrefracted elevation more than 0.005 deg under -0.8333 deg, a margin far above the
    /// interpolation's error): a night record needs no angles.
    pub fn at_unless_night(&mut self, unix_s: f64) -> Option<Topocentric> {
        // sin(-0.8383 deg).
        const SIN_NIGHT: f64 = -0.014_630_573;
        match self.vector(unix_s) {
            Some(v) if v[2] < SIN_NIGHT => None,
            Some(v) => Some(angles(&v)),
            None => Some(topocentric(unix_s, &self.site)),
        }
    }

    /// The unrefracted position at Unix time `unix_s` (knots are computed as time reaches them;
    /// time may go either way, at the cost of fresh knots).
    pub fn at(&mut self, unix_s: f64) -> Topocentric {
        match self.vector(unix_s) {
            Some(v) => angles(&v),
            None => topocentric(unix_s, &self.site),
        }
    }

    /// The interpolated sun vector, declination and distance at `unix_s` (`None` where the
    /// ephemeris is to be evaluated directly).
    fn vector(&mut self, unix_s: f64) -> Option<[f64; 5]> {
        if !unix_s.is_finite() {
            return None;
        }
        let j = (unix_s / TRACK_KNOT_S).floor();
        if j != self.base {
            if j == self.base + 1.0 {
                self.knots.rotate_left(1);
                self.knots[3] = knot((j + 2.0) * TRACK_KNOT_S, &self.site);
            } else {
                for (i, k) in self.knots.iter_mut().enumerate() {
                    *k = knot((j - 1.0 + i as f64) * TRACK_KNOT_S, &self.site);
                }
            }
            self.base = j;
            self.straddles =
                delta_t_piece((j - 1.0) * TRACK_KNOT_S) != delta_t_piece((j + 2.0) * TRACK_KNOT_S);
        }
        if self.straddles {
            return None;
        }
        let s = (unix_s - j * TRACK_KNOT_S) / TRACK_KNOT_S;
        // Lagrange weights of the knots at -1, 0, 1, 2 for the position s in [0, 1).
        let w = [
            -s * (s - 1.0) * (s - 2.0) / 6.0,
            (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0,
            -(s + 1.0) * s * (s - 2.0) / 2.0,
            (s + 1.0) * s * (s - 1.0) / 6.0,
        ];
        let mut v = [0.0; 5];
        for (k, wk) in self.knots.iter().zip(w) {
            for (vi, ki) in v.iter_mut().zip(k) {
                *vi += wk * ki;
            }
        }
        Some(v)
    }
}

/// [`sun_position_p`] with the standard-atmosphere pressure of the site's elevation.
pub fn sun_position(unix_s: f64, site: &Site, air_temp_c: f64) -> SunPosition {
    sun_position_p(unix_s, site, pressure_mbar(site.elevation_m), air_temp_c)
}

/// Extraterrestrial normal irradiance, W/m2 (solar constant 1361 W/m2 over the distance squared).
pub fn extraterrestrial_w_m2(distance_au: f64) -> f64 {
    1361.0 / (distance_au * distance_au)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn golden_summer_noon_is_high() {
        // 2024-06-24 19:05 UTC ~ solar noon at 105.18 W: zenith ~ latitude - declination.
        let site = Site {
            latitude_deg: 39.7442,
            longitude_deg: -105.1778,
            elevation_m: 1829.0,
        };
        let s = sun_position(1_719_255_900.0, &site, 20.0);
        assert!((s.declination_deg - 23.4).abs() < 0.1, "{s:?}");
        assert!((s.zenith_deg - (39.7442 - 23.4)).abs() < 0.5, "{s:?}");
        assert!((s.azimuth_deg - 180.0).abs() < 5.0, "{s:?}");
        assert!(s.apparent_zenith_deg < s.zenith_deg);
        assert!(s.is_up());
    }

    #[test]
    fn spa_paper_example() {
        // Reda & Andreas (2004), Table A5.1: 2003-10-17 12:30:30 at -7 h, 39.742476 N,
        // -105.1786 E, 1830.14 m, 820 mbar, 11 C, dT 67 s: zenith 50.11162, azimuth 194.34024.
        let site = Site {
            latitude_deg: 39.742476,
            longitude_deg: -105.1786,
            elevation_m: 1830.14,
        };
        let unix = crate::time::unix_from_civil(2003, 10, 17, 12, 30, 30.0, -7.0 * 3600.0).unwrap();
        let s = sun_position_p(unix, &site, 820.0, 11.0);
        assert!((s.apparent_zenith_deg - 50.11162).abs() < 0.005, "{s:?}");
        assert!((s.azimuth_deg - 194.34024).abs() < 0.005, "{s:?}");
    }
}
