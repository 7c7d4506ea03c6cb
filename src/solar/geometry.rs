//! Array orientation: fixed tilt and one-axis trackers (with and without backtracking), and the
//! angle of incidence.
//!
//! Vectors are East-North-Up. A tracker rotates by `R` about its axis (azimuth `axis_azimuth`,
//! tilted up by `axis_tilt` toward that azimuth); `R > 0` turns the modules toward the west of
//! a south-pointing axis. The ideal rotation is Marion & Dobos (2013, NREL/TP-6A20-58891) eq. 7;
//! backtracking on flat ground follows Lorenzo et al. (2011): when the ideal rotation would
//! shade the next row, turn back by `acos(cos(R_ideal) / gcr)`.

use std::f64::consts::PI;

const DEG: f64 = PI / 180.0;

/// How the modules are mounted.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mount {
    /// Fixed tilt and azimuth (deg; azimuth clockwise from north).
    Fixed {
        /// Tilt from horizontal, deg.
        tilt_deg: f64,
        /// Azimuth the modules face, deg.
        azimuth_deg: f64,
    },
    /// One-axis tracker.
    SingleAxis {
        /// Axis tilt, deg.
        axis_tilt_deg: f64,
        /// Axis azimuth, deg.
        axis_azimuth_deg: f64,
        /// Largest rotation either way, deg (PVWatts: 45).
        max_rotation_deg: f64,
        /// Backtrack to avoid row-to-row shading.
        backtrack: bool,
        /// Ground coverage ratio (module width / row pitch).
        gcr: f64,
    },
}

/// Orientation of the modules and the angle of incidence at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Orientation {
    /// Tracker rotation, deg (0 for fixed mounts).
    pub rotation_deg: f64,
    /// Surface tilt from horizontal, deg.
    pub surface_tilt_deg: f64,
    /// Surface azimuth, deg.
    pub surface_azimuth_deg: f64,
    /// Angle of incidence of the beam on the modules, deg (90+ when the sun is behind).
    pub aoi_deg: f64,
    /// Cosine of the angle of incidence (may be negative).
    pub cos_aoi: f64,
}

/// Unit vector toward the sun (East, North, Up).
pub fn sun_vector(zenith_deg: f64, azimuth_deg: f64) -> [f64; 3] {
    let (z, a) = (zenith_deg * DEG, azimuth_deg * DEG);
    [z.sin() * a.sin(), z.sin() * a.cos(), z.cos()]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn surface_from_normal(n: [f64; 3]) -> (f64, f64) {
    let tilt = n[2].clamp(-1.0, 1.0).acos() / DEG;
    let az = if n[0].abs() < 1e-15 && n[1].abs() < 1e-15 {
        180.0
    } else {
        (n[0].atan2(n[1]) / DEG).rem_euclid(360.0)
    };
    (tilt, az)
}

/// Orientation of `mount` for the sun at (`zenith_deg`, `azimuth_deg`).
pub fn orient(mount: &Mount, zenith_deg: f64, azimuth_deg: f64) -> Orientation {
    let s = sun_vector(zenith_deg, azimuth_deg);
    match *mount {
        Mount::Fixed {
            tilt_deg,
            azimuth_deg: gamma,
        } => {
            let (b, g) = (tilt_deg * DEG, gamma * DEG);
            let n = [b.sin() * g.sin(), b.sin() * g.cos(), b.cos()];
            let c = dot(n, s).clamp(-1.0, 1.0);
            Orientation {
                rotation_deg: 0.0,
                surface_tilt_deg: tilt_deg,
                surface_azimuth_deg: gamma,
                aoi_deg: c.acos() / DEG,
                cos_aoi: c,
            }
        }
        Mount::SingleAxis {
            axis_tilt_deg,
            axis_azimuth_deg,
            max_rotation_deg,
            backtrack,
            gcr,
        } => {
            let (bt, ga) = (axis_tilt_deg * DEG, axis_azimuth_deg * DEG);
            let (z, az) = (zenith_deg * DEG, azimuth_deg * DEG);
            // Marion & Dobos eq. 7: the rotation that puts the sun in the plane of the normal.
            let x = z.sin() * (az - ga).sin();
            let y = z.sin() * (az - ga).cos() * bt.sin() + z.cos() * bt.cos();
            // Beyond +-90 deg (sun at or below the horizon of the axis plane) the limit below
            // keeps the modules turned toward the sun's side, as PVWatts does.
            let mut r = x.atan2(y);
            if backtrack {
                // Lorenzo et al. (2011): shading starts when cos(R) < gcr.
                let t = r.cos().abs() / gcr;
                if t < 1.0 {
                    r -= r.signum() * t.clamp(-1.0, 1.0).acos();
                }
            }
            let lim = max_rotation_deg * DEG;
            r = r.clamp(-lim, lim);
            let axis = [ga.sin() * bt.cos(), ga.cos() * bt.cos(), bt.sin()];
            let n0 = [-bt.sin() * ga.sin(), -bt.sin() * ga.cos(), bt.cos()];
            let side = cross(axis, n0);
            let n = [
                n0[0] * r.cos() + side[0] * r.sin(),
                n0[1] * r.cos() + side[1] * r.sin(),
                n0[2] * r.cos() + side[2] * r.sin(),
            ];
            let (tilt, saz) = surface_from_normal(n);
            let c = dot(n, s).clamp(-1.0, 1.0);
            Orientation {
                rotation_deg: r / DEG,
                surface_tilt_deg: tilt,
                surface_azimuth_deg: saz,
                aoi_deg: c.acos() / DEG,
                cos_aoi: c,
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tracker(backtrack: bool) -> Mount {
        Mount::SingleAxis {
            axis_tilt_deg: 0.0,
            axis_azimuth_deg: 180.0,
            max_rotation_deg: 45.0,
            backtrack,
            gcr: 0.4,
        }
    }

    #[test]
    fn tracker_faces_the_sun_within_its_limits() {
        // Sun due west at 30 deg zenith: rotate 30 deg west, AOI 0.
        let o = orient(&tracker(false), 30.0, 270.0);
        assert!((o.rotation_deg - 30.0).abs() < 1e-9, "{o:?}");
        assert!(o.aoi_deg.abs() < 1e-6);
        assert!((o.surface_azimuth_deg - 270.0).abs() < 1e-9);
        // Morning sun low in the east: clipped at -45 deg.
        let o = orient(&tracker(false), 80.0, 90.0);
        assert!((o.rotation_deg + 45.0).abs() < 1e-9);
        assert!((o.aoi_deg - 35.0).abs() < 1e-9);
        // Sun due south (noon): flat.
        let o = orient(&tracker(false), 20.0, 180.0);
        assert!(o.rotation_deg.abs() < 1e-9 && (o.aoi_deg - 20.0).abs() < 1e-9);
    }

    #[test]
    fn backtracking_turns_back_at_low_sun() {
        let ideal = orient(&tracker(false), 70.0, 90.0);
        let bt = orient(&tracker(true), 70.0, 90.0);
        assert!(bt.rotation_deg.abs() < ideal.rotation_deg.abs());
        // With no shading (high sun) they agree.
        let a = orient(&tracker(false), 20.0, 100.0);
        let b = orient(&tracker(true), 20.0, 100.0);
        assert!((a.rotation_deg - b.rotation_deg).abs() < 1e-12);
    }

    #[test]
    fn fixed_south_tilt() {
        let m = Mount::Fixed {
            tilt_deg: 40.0,
            azimuth_deg: 180.0,
        };
        let o = orient(&m, 40.0, 180.0);
        assert!(o.aoi_deg.abs() < 1e-6);
    }
}
