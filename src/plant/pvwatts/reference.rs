//! The reference PV chain: the first version's numerics, step by step as PVWatts' papers state
//! them (trigonometric Fresnel terms, golden-section maximum power, the sky-view integral by
//! inverse trigonometry), kept for the tests to check the fast chain against.

use super::{
    CecModule, DEG, KL_ARC, KL_GLASS, N_ARC, N_GLASS, PEREZ_EPS_BINS, PEREZ_F11, PEREZ_F12,
    PEREZ_F13, PEREZ_F21, PEREZ_F22, PEREZ_F23, PvRecord, PvWatts, PvWeather, cec_max_power,
    effective_pressure_mbar, extraterrestrial_normal_w_m2, through_cover,
};
use crate::solar::geometry::{Mount, Orientation};
use crate::solar::position::Topocentric;
use std::f64::consts::PI;

/// Fresnel transmittance through a layer (incidence `theta1` in deg, indices, extinction `k l`).
fn transmittance(theta1_deg: f64, n_cover: f64, n_in: f64, kl: f64) -> (f64, f64) {
    let t1 = theta1_deg * DEG;
    let t2 = (n_in / n_cover * t1.sin()).asin();
    let tr = 1.0
        - 0.5
            * (((t2 - t1).sin() / (t2 + t1).sin()).powi(2)
                + ((t2 - t1).tan() / (t2 + t1).tan()).powi(2));
    (tr * (-kl / t2.cos()).exp(), t2 / DEG)
}

/// [`through_cover`] with the trigonometric Fresnel terms of the first version (the reference).
pub fn through_cover_trig(aoi_deg: f64, tilt_deg: f64, beam: f64, sky: f64, gnd: f64) -> f64 {
    let theta = aoi_deg.clamp(1.0, 89.0);
    let (tc_n, th_n) = transmittance(1.0, N_ARC, 1.0, KL_ARC);
    let tau_norm = tc_n * transmittance(th_n, N_GLASS, 1.0, KL_GLASS).0;
    let (tc_b, th_b) = transmittance(theta, N_ARC, 1.0, KL_ARC);
    let tau_beam = tc_b * transmittance(th_b, N_GLASS, N_ARC, KL_GLASS).0;
    let th_sky = 59.7 - 0.1388 * tilt_deg + 0.001497 * tilt_deg * tilt_deg;
    let th_gnd = 90.0 - 0.5788 * tilt_deg + 0.002693 * tilt_deg * tilt_deg;
    let tau_sky = transmittance(th_sky, N_GLASS, 1.0, KL_GLASS).0;
    let tau_gnd = transmittance(th_gnd, N_GLASS, 1.0, KL_GLASS).0;
    let k = |t: f64| (t / tau_norm).min(1.0);
    (beam * k(tau_beam) + sky * k(tau_sky) + gnd * k(tau_gnd)).max(0.0)
}

/// De Soto's air-mass modifier (polycrystalline coefficients) with the elevation correction.
pub fn air_mass_modifier(zenith_deg: f64, elevation_m: f64) -> f64 {
    let z = zenith_deg.clamp(0.0, 86.0);
    let am = 1.0 / ((z * DEG).cos() + 0.5057 * (96.080 - z).powf(-1.634))
        * (-0.0001184 * elevation_m).exp();
    let a = [0.918093, 0.086257, -0.024459, 0.002816, -0.000126];
    let f = a[0] + am * (a[1] + am * (a[2] + am * (a[3] + am * a[4])));
    f.max(0.0)
}

/// Perez (1990) sky model: (beam, sky diffuse, ground-reflected) on the plane, W/m2.
pub fn perez(
    dni: f64,
    dhi: f64,
    albedo: f64,
    aoi_deg: f64,
    tilt_deg: f64,
    zenith_deg: f64,
) -> (f64, f64, f64) {
    let dn = dni.max(0.0);
    let df = dhi.max(0.0);
    let cos_inc = (aoi_deg * DEG).cos();
    let tilt = tilt_deg * DEG;
    let zen = zenith_deg * DEG;
    if !(0.0..=87.5).contains(&zenith_deg) {
        // Near the horizon: isotropic sky, no ground reflection.
        let beam = if cos_inc > 0.0 && zenith_deg < 90.0 {
            dn * cos_inc
        } else {
            0.0
        };
        return (beam, df * (1.0 + tilt.cos()) / 2.0, 0.0);
    }
    let cz = zen.cos();
    if df <= 0.0 {
        return (if cos_inc > 0.0 { dn * cos_inc } else { 0.0 }, 0.0, 0.0);
    }
    let zh = cz.max(0.087_155_7);
    let airmass = 1.0 / (cz + 0.15 * (93.9 - zenith_deg).powf(-1.253));
    let delta = df * airmass / 1367.0;
    let t = zenith_deg.powi(3);
    let b2 = 0.000_005_534;
    let eps = ((dn + df) / df + t * b2) / (1.0 + t * b2);
    let i = PEREZ_EPS_BINS.iter().position(|&b| eps <= b).unwrap_or(7);
    let f1 = (PEREZ_F11[i] + PEREZ_F12[i] * delta + PEREZ_F13[i] * zen).max(0.0);
    let f2 = PEREZ_F21[i] + PEREZ_F22[i] * delta + PEREZ_F23[i] * zen;
    let zc = cos_inc.max(0.0);
    let sky = df * (1.0 - f1) * (1.0 + tilt.cos()) / 2.0 + df * f1 * zc / zh + df * f2 * tilt.sin();
    let gnd = albedo * (dn * cz + df) * (1.0 - tilt.cos()) / 2.0;
    (dn * zc, sky, gnd)
}

/// [`sky_view_derate`] with the first version's trigonometry (the reference).
///
/// [`sky_view_derate`]: super::fast::sky_view_derate
pub(super) fn sky_view_derate_trig(tilt_deg: f64, gcr: f64) -> f64 {
    if tilt_deg == 0.0 {
        return 1.0;
    }
    let n = 250;
    let step = 1.0 / n as f64;
    let tilt = tilt_deg * DEG;
    let a_sky = PI + PI / (1.0 + tilt.tan().powi(2)).sqrt();
    let mut sum = 0.0;
    for k in 0..n {
        let arg = 1.0 / tilt.tan() - 1.0 / (gcr * tilt.sin() * (1.0 - k as f64 * step));
        let gamma = -PI / 2.0 + arg.atan();
        let ttg = (tilt + gamma).tan();
        let mut a = PI + PI / (1.0 + ttg * ttg).sqrt();
        if a.is_nan() {
            a = a_sky;
        } else if tilt + gamma > PI / 2.0 {
            a = 2.0 * PI - a;
        }
        sum += a / a_sky * step;
    }
    sum.min(1.0)
}

impl PvWatts {
    /// Orientation the PVWatts way: rotation limit and backtracking applied to the true-tracking
    /// angle.
    fn orient(&self, zen_deg: f64, az_deg: f64) -> (Orientation, f64) {
        let o = crate::solar::orient(&self.sys.mount, zen_deg, az_deg);
        // The true-tracking (unlimited, un-backtracked) rotation, for the shade fraction.
        let true_rot = match self.sys.mount {
            Mount::SingleAxis {
                axis_tilt_deg,
                axis_azimuth_deg,
                ..
            } => {
                let (z, a) = (zen_deg * DEG, az_deg * DEG);
                let (bt, ga) = (axis_tilt_deg * DEG, axis_azimuth_deg * DEG);
                let sx = z.sin() * a.sin();
                let sy = z.sin() * a.cos();
                let sz = z.cos();
                let sxp = sx * ga.cos() - sy * ga.sin();
                let szp = sx * ga.sin() * bt.sin() + sy * bt.sin() * ga.cos() + sz * bt.cos();
                sxp.atan2(szp) / DEG
            }
            Mount::Fixed { .. } => 0.0,
        };
        (o, true_rot)
    }

    /// The first version's evaluation, step by step as PVWatts' papers state it (the reference).
    pub(super) fn evaluate_reference(
        &self,
        topo: &Topocentric,
        day_of_year: f64,
        w: &PvWeather,
    ) -> PvRecord {
        let PvWeather {
            dni,
            dhi,
            tdry_c,
            wspd_mps,
            pressure_mbar,
        } = *w;
        let sys = &self.sys;
        let pressure = effective_pressure_mbar(pressure_mbar.unwrap_or(sys.pressure_mbar));
        let sun = topo.refracted(pressure, tdry_c);
        let mut rec = PvRecord {
            sun,
            tcell_c: tdry_c,
            ss_beam: 1.0,
            ss_sky: 1.0,
            ss_gnd: 1.0,
            ..Default::default()
        };
        if !sun.is_up() {
            return rec;
        }
        rec.sun_up = true;
        let zen = sun.apparent_zenith_deg.clamp(0.0, 180.0);
        let (o, true_rot) = self.orient(zen, sun.azimuth_deg);
        rec.orientation = o;
        let tilt = o.surface_tilt_deg;
        // Extraterrestrial horizontal irradiance (solar constant 1367, Duffie & Beckman 1.4.1a).
        let gon = extraterrestrial_normal_w_m2(day_of_year);
        let hextra = if zen < 90.0 {
            gon * (zen * DEG).cos()
        } else {
            0.0
        };
        if dni.max(0.0) * (zen * DEG).cos() > hextra {
            return rec;
        }
        let (mut beam, mut sky, mut gnd) = perez(dni, dhi, sys.albedo, o.aoi_deg, tilt, zen);
        if !sys.roof_mount {
            let gcr = sys.gcr;
            match sys.mount {
                Mount::SingleAxis {
                    backtrack: false, ..
                } => {
                    let r = o.rotation_deg * DEG;
                    let tt = (true_rot * DEG).tan();
                    let fs = ((gcr * r.cos() + gcr * r.sin() * tt - 1.0)
                        / (gcr * (r.sin() * tt + r.cos())))
                    .clamp(0.0, 1.0);
                    rec.ss_beam = 1.0 - fs;
                }
                Mount::Fixed { azimuth_deg, .. } => {
                    // Appelbaum & Bany: shadow height of the row in front, rows two modules high.
                    let az_eff = sun.azimuth_deg - azimuth_deg;
                    let a = self.module_length_m * self.row_height_modules;
                    let row_space = a / gcr;
                    let hs = if zen < 90.0 && tilt != 0.0 && az_eff.abs() < 90.0 {
                        let py = a
                            * ((tilt * DEG).cos()
                                + (az_eff * DEG).cos() * (tilt * DEG).sin()
                                    / ((90.0 - zen) * DEG).tan());
                        if py == 0.0 {
                            0.0
                        } else {
                            a * (1.0 - row_space / py)
                        }
                    } else {
                        0.0
                    };
                    rec.ss_beam = 1.0 - hs.clamp(0.0, a) / a;
                }
                _ => {}
            }
            beam *= rec.ss_beam;
            if sky + gnd >= 0.1 {
                rec.ss_sky = self.sky_derate(tilt);
                let alt = 90.0 - zen;
                let gbh = dni * (zen * DEG).cos();
                let (b, r) = (1.0, 1.0 / gcr);
                let f1 = sys.albedo * ((tilt / 2.0) * DEG).sin().powi(2);
                let y1 =
                    (r - b * ((180.0 - alt - tilt) * DEG).sin() / (alt * DEG).sin()).max(0.00001);
                let c = ((180.0 - tilt) * DEG).cos();
                let f2 = 0.5
                    * sys.albedo
                    * (1.0 + y1 / b - (y1 * y1 / (b * b) - 2.0 * y1 / b * c + 1.0).sqrt());
                let f3 = 0.5
                    * sys.albedo
                    * (1.0 + r / b - (r * r / (b * b) - 2.0 * r / b * c + 1.0).sqrt());
                let gr1 = f1 * (gbh + dhi);
                let nr = self.nrows;
                let reduced = (f1 + (nr - 1.0) * f2) / nr * gbh + (f1 + (nr - 1.0) * f3) / nr * dhi;
                if gr1 > 0.0 {
                    rec.ss_gnd = reduced / gr1;
                }
            }
            sky *= rec.ss_sky;
            gnd *= rec.ss_gnd;
        }
        let poa = beam + sky + gnd;
        rec.poa_w_m2 = poa;
        if poa <= 0.0 {
            return rec;
        }
        let cover = if self.reference {
            through_cover_trig(o.aoi_deg, tilt, beam, sky, gnd)
        } else {
            through_cover(o.aoi_deg, tilt, beam, sky, gnd)
        };
        if o.aoi_deg > 0.5 && o.aoi_deg < 89.5 {
            rec.tpoa_w_m2 = cover.min(poa);
        }
        let geff = cover * air_mass_modifier(zen, sys.site.elevation_m);
        // NOCT cell temperature.
        let m = &self.module;
        let eff_ref = m.imp * m.vmp / (1000.0 * m.area_m2);
        let noct = if sys.roof_mount { 49.0 } else { 45.0 };
        if geff > 0.0 {
            let w = (wspd_mps * 0.51).max(0.001);
            rec.tcell_c = tdry_c
                + geff / 800.0 * (noct - 20.0) * (1.0 - eff_ref / 0.9) * 9.5 / (5.7 + 3.8 * w);
        }
        let p_module = if geff >= 1.0 && self.reference {
            cec_max_power_golden(m, geff, rec.tcell_c)
        } else if geff >= 1.0 {
            cec_max_power(m, geff, rec.tcell_c)
        } else {
            0.0
        };
        let dc_w = p_module * sys.capacity_dc_kw * 1000.0 / (m.vmp * m.imp)
            * (1.0 - sys.losses_pct / 100.0);
        rec.dc_kw = dc_w / 1000.0;
        let paco = self.capacity_ac_kw() * 1000.0;
        let pdco = paco / (sys.inverter_efficiency_pct / 100.0);
        let pso = 0.004931 * paco;
        let ac = (paco / (pdco - pso) * (dc_w - pso)).min(paco).max(0.0);
        rec.ac_kw = ac / 1000.0;
        rec
    }
}

/// [`cec_max_power`] the first version's way: the maximum of `V I(V)` over `[0, Voc]` by
/// golden-section search, `I(V)` by Newton's method (the reference, ~15 times slower).
pub fn cec_max_power_golden(m: &CecModule, geff: f64, tcell_c: f64) -> f64 {
    const KB: f64 = 8.618e-5;
    let t = tcell_c + 273.15;
    let t_ref = 298.15;
    let mu = m.alpha_isc * (1.0 - m.adj / 100.0);
    let il = (geff / 1000.0 * (m.il_ref + mu * (t - t_ref))).max(0.0);
    let eg = 1.12 * (1.0 - 0.0002677 * (t - t_ref));
    let io = m.io_ref * (t / t_ref).powi(3) * (1.0 / KB * (1.12 / t_ref - eg / t)).exp();
    let a = m.a_ref * t / t_ref;
    let rsh = m.rsh_ref * 1000.0 / geff;
    let rs = m.rs;
    if il <= 0.0 {
        return 0.0;
    }
    // Open-circuit voltage: il - io (e^{V/a} - 1) - V/rsh = 0.
    let mut voc = a * (il / io + 1.0).ln();
    for _ in 0..50 {
        let e = (voc / a).exp();
        let f = il - io * (e - 1.0) - voc / rsh;
        let df = -io * e / a - 1.0 / rsh;
        let step = f / df;
        voc -= step;
        if step.abs() < 1e-12 * voc.abs().max(1.0) {
            break;
        }
    }
    let current = |v: f64, guess: f64| -> f64 {
        let mut i = guess;
        for _ in 0..50 {
            let e = ((v + i * rs) / a).exp();
            let f = il - io * (e - 1.0) - (v + i * rs) / rsh - i;
            let df = -io * e * rs / a - rs / rsh - 1.0;
            let step = f / df;
            i -= step;
            if step.abs() < 1e-13 * il {
                break;
            }
        }
        i
    };
    let gr = (5f64.sqrt() - 1.0) / 2.0;
    let (mut lo, mut hi) = (0.0, voc);
    let mut x1 = hi - gr * (hi - lo);
    let mut x2 = lo + gr * (hi - lo);
    let mut i1 = current(x1, il);
    let mut i2 = current(x2, i1);
    let (mut p1, mut p2) = (x1 * i1, x2 * i2);
    for _ in 0..80 {
        if hi - lo < 1e-10 * voc {
            break;
        }
        if p1 < p2 {
            lo = x1;
            x1 = x2;
            p1 = p2;
            i1 = i2;
            x2 = lo + gr * (hi - lo);
            i2 = current(x2, i1);
            p2 = x2 * i2;
        } else {
            hi = x2;
            x2 = x1;
            p2 = p1;
            i2 = i1;
            x1 = hi - gr * (hi - lo);
            i1 = current(x1, i2);
            p1 = x1 * i1;
        }
    }
    p1.max(p2).max(0.0)
}
