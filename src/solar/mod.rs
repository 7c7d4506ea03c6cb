//! Solar geometry shared by the plant's PV model and the supervisors' own estimates:
//! sun position, array orientation and angle of incidence, and transposition to the plane
//! of the array. (Astronomy and geometry, not plant state: a controller may compute them.)

pub mod clearsky;
pub mod geometry;
pub mod position;

pub use geometry::{Mount, Orientation, orient};
pub use position::{Site, SunPosition, sun_position};

/// The paper's irradiance model (Deshmukh & Deshmukh 2008; Liu & Jordan's isotropic sky):
/// `I_T = I_b R_b + I_d R_d + (I_b + I_d) R_r` with beam on the horizontal `I_b = DNI cos z`,
/// `R_b = cos(AOI) / cos z`, `R_d = (1 + cos tilt) / 2`, `R_r = albedo (1 - cos tilt) / 2`
/// and `I_b + I_d = GHI`. Returns W/m2 on the array plane.
pub fn isotropic_poa_w_m2(
    dni_w_m2: f64,
    dhi_w_m2: f64,
    ghi_w_m2: f64,
    o: &Orientation,
    albedo: f64,
) -> f64 {
    let cos_tilt = (o.surface_tilt_deg.to_radians()).cos();
    let beam = dni_w_m2.max(0.0) * o.cos_aoi.max(0.0);
    let sky = dhi_w_m2.max(0.0) * (1.0 + cos_tilt) / 2.0;
    let ground = ghi_w_m2.max(0.0) * albedo * (1.0 - cos_tilt) / 2.0;
    beam + sky + ground
}
