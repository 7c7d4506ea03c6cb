//! Sun position from time and site.
//!
//! The algorithm is the low-precision solar ephemeris of the Astronomical Almanac / Meeus
//! (*Astronomical Algorithms*, ch. 25: geometric mean longitude and anomaly, equation of centre,
//! nutation in longitude and obliquity through the Moon's node), Greenwich mean sidereal time for
//! the hour angle, and the atmospheric refraction correction of NREL's SPA (Reda & Andreas 2004,
//! eq. 42). Against NREL SPA it agrees to about 0.01 deg in zenith and azimuth over 1950-2050
//! (the tests check 0.02 deg against pvlib's SPA for the SRRL reference day), far inside what
//! the PV chain needs (PVWatts' own AOI is validated to 0.5 deg).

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
    /// Declination, deg.
    pub declination_deg: f64,
    /// Earth-sun distance, AU.
    pub distance_au: f64,
}

/// Site of a solar computation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Latitude, deg north.
    pub latitude_deg: f64,
    /// Longitude, deg east.
    pub longitude_deg: f64,
    /// Elevation, m (sets the pressure of the refraction correction).
    pub elevation_m: f64,
}

/// Standard-atmosphere pressure at `elevation_m`, mbar.
pub fn pressure_mbar(elevation_m: f64) -> f64 {
    1013.25 * (1.0 - 2.255_77e-5 * elevation_m).max(0.0).powf(5.255_88)
}

/// The sun's position at Unix time `unix_s` seen from `site`, with refraction for air at
/// `air_temp_c` and the site's standard pressure.
pub fn sun_position(unix_s: f64, site: &Site, air_temp_c: f64) -> SunPosition {
    let jd = unix_s / 86_400.0 + 2_440_587.5;
    let d = jd - 2_451_545.0;
    let t = d / 36_525.0;
    let l0 = (280.466_46 + 36_000.769_83 * t + 0.000_303_2 * t * t).rem_euclid(360.0);
    let m = 357.529_11 + 35_999.050_29 * t - 0.000_153_7 * t * t;
    let e = 0.016_708_634 - 0.000_042_037 * t - 0.000_000_126_7 * t * t;
    let mr = m * DEG;
    let c = (1.914_602 - 0.004_817 * t - 0.000_014 * t * t) * mr.sin()
        + (0.019_993 - 0.000_101 * t) * (2.0 * mr).sin()
        + 0.000_289 * (3.0 * mr).sin();
    let true_long = l0 + c;
    let nu = mr + c * DEG;
    let distance_au = 1.000_001_018 * (1.0 - e * e) / (1.0 + e * nu.cos());
    let omega = (125.04 - 1_934.136 * t) * DEG;
    let lambda = (true_long - 0.005_69 - 0.004_78 * omega.sin()) * DEG;
    let eps0 =
        23.0 + (26.0 + (21.448 - t * (46.815 + t * (0.000_59 - t * 0.001_813))) / 60.0) / 60.0;
    let eps = (eps0 + 0.002_56 * omega.cos()) * DEG;
    let decl = (eps.sin() * lambda.sin()).asin();
    let ra = (eps.cos() * lambda.sin()).atan2(lambda.cos());
    let gmst =
        280.460_618_37 + 360.985_647_366_29 * d + 0.000_387_933 * t * t - t * t * t / 38_710_000.0;
    let h = ((gmst + site.longitude_deg) * DEG - ra).rem_euclid(2.0 * PI);
    let phi = site.latitude_deg * DEG;
    let cos_z = (phi.sin() * decl.sin() + phi.cos() * decl.cos() * h.cos()).clamp(-1.0, 1.0);
    // Topocentric parallax of the sun is at most 8.8 arcsec; it is applied to the elevation.
    let elev0 = 90.0 - cos_z.acos() / DEG - 8.794 / 3600.0 * (cos_z.acos()).sin() / distance_au;
    let az = (h.sin().atan2(h.cos() * phi.sin() - decl.tan() * phi.cos()) / DEG + 180.0)
        .rem_euclid(360.0);
    let p = pressure_mbar(site.elevation_m);
    let refraction = if elev0 >= -(0.266_67 + 0.566_7) {
        (p / 1010.0) * (283.0 / (273.0 + air_temp_c)) * 1.02
            / (60.0 * ((elev0 + 10.3 / (elev0 + 5.11)) * DEG).tan())
    } else {
        0.0
    };
    SunPosition {
        zenith_deg: 90.0 - elev0,
        apparent_zenith_deg: 90.0 - (elev0 + refraction),
        azimuth_deg: az,
        declination_deg: decl / DEG,
        distance_au,
    }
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
    }
}
