//! Clear-sky irradiance and the decomposition of GHI into its beam and diffuse parts.
//!
//! The downscaler needs a clear-sky *shape* within each 30-min interval, not a clear-sky
//! level: the level is the NSRDB file's own clear sky (from its aerosol and water-vapour
//! fields), and the model only says how it changes with the sun over the interval. Haurwitz's
//! model (GHI = 1098 cos z exp(-0.057 / cos z)) needs nothing but the zenith angle, which the
//! project computes (SPA); Ineichen–Perez would need a Linke turbidity climatology the workbench
//! does not ship, and its shape within half an hour differs from Haurwitz's by far less than
//! the level the file fixes. (Reno, Hansen & Stein 2012 rank Haurwitz best of the GHI-only
//! models.)

/// Haurwitz clear-sky GHI at the cosine of the zenith angle `cos_z`, W/m2 (0 with the sun down).
pub fn haurwitz_ghi_w_m2(cos_z: f64) -> f64 {
    if cos_z <= 1e-3 {
        return 0.0;
    }
    1098.0 * cos_z * (-0.057 / cos_z).exp()
}

/// Erbs, Klein & Duffie (1982) diffuse fraction of GHI at the clearness index `kt`
/// (GHI over the extraterrestrial horizontal irradiance).
pub fn erbs_diffuse_fraction(kt: f64) -> f64 {
    let kt = kt.max(0.0);
    if kt <= 0.22 {
        1.0 - 0.09 * kt
    } else if kt <= 0.8 {
        0.9511 - 0.1604 * kt + 4.388 * kt.powi(2) - 16.638 * kt.powi(3) + 12.336 * kt.powi(4)
    } else {
        0.165
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn haurwitz_and_erbs_match_their_papers() {
        // Overhead sun: 1098 exp(-0.057) = 1037.2 W/m2.
        assert!((haurwitz_ghi_w_m2(1.0) - 1037.17).abs() < 0.01);
        assert_eq!(haurwitz_ghi_w_m2(0.0), 0.0);
        // Erbs is continuous at its breakpoints.
        for kt in [0.22, 0.8] {
            let (a, b) = (
                erbs_diffuse_fraction(kt - 1e-9),
                erbs_diffuse_fraction(kt + 1e-9),
            );
            assert!((a - b).abs() < 2e-3, "{kt}: {a} {b}");
        }
    }
}
