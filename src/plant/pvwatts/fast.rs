//! The fast PV chain, the one a run evaluates: the reference's equations with each
//! trigonometric function computed once per record (angles carried as cosines and sines),
//! the Fresnel terms without inverse trigonometry, the maximum power by Newton's method along
//! the diode voltage, the system's constants derived once and the tables built once.

use super::{
    CecModule, DEG, KL_ARC, KL_GLASS, N_ARC, N_GLASS, PEREZ_EPS_BINS, PEREZ_F11, PEREZ_F12,
    PEREZ_F13, PEREZ_F21, PEREZ_F22, PEREZ_F23, PvRecord, PvSystem, PvWatts, PvWeather,
    effective_pressure_mbar,
};
use crate::solar::geometry::{Mount, Orientation};
use crate::solar::position::Topocentric;
use std::f64::consts::PI;

/// The reference's `transmittance` from the sine and cosine of the incidence angle, without inverse
/// trigonometry (the refraction angle's sine is Snell's law, its cosine the Pythagorean
/// identity, and the Fresnel terms come from the angle-sum formulas): `(tau, sin t2, cos t2)`.
fn transmittance_sc(s1: f64, c1: f64, n_cover: f64, n_in: f64, kl: f64) -> (f64, f64, f64) {
    let s2 = n_in / n_cover * s1;
    let c2 = (1.0 - s2 * s2).sqrt();
    let (sd, ss) = (s2 * c1 - c2 * s1, s2 * c1 + c2 * s1);
    let (cd, cs) = (c2 * c1 + s2 * s1, c2 * c1 - s2 * s1);
    let r_s = sd / ss;
    let r_p = r_s * cs / cd;
    let tr = 1.0 - 0.5 * (r_s * r_s + r_p * r_p);
    let x = -kl / c2;
    let absorbed = if x.abs() <= 0.02 {
        exp_small(x)
    } else {
        x.exp()
    };
    (tr * absorbed, s2, c2)
}

/// Transmittance of a diffuse component at the equivalent incidence `theta_deg` through glass.
fn diffuse_tau(theta_deg: f64) -> f64 {
    let (s, c) = (theta_deg * DEG).sin_cos();
    transmittance_sc(s, c, N_GLASS, 1.0, KL_GLASS).0
}

/// Transmittance of the cover (coating, then glass) at normal incidence (PVWatts' 1 deg).
fn tau_normal() -> f64 {
    static TAU: std::sync::OnceLock<f64> = std::sync::OnceLock::new();
    *TAU.get_or_init(|| {
        let (s, c) = (1.0 * DEG).sin_cos();
        let (tc, s2, c2) = transmittance_sc(s, c, N_ARC, 1.0, KL_ARC);
        tc * transmittance_sc(s2, c2, N_GLASS, 1.0, KL_GLASS).0
    })
}

/// Irradiance reaching the cells through an anti-reflective glass cover (De Soto 2006), W/m2.
pub fn through_cover(aoi_deg: f64, tilt_deg: f64, beam: f64, sky: f64, gnd: f64) -> f64 {
    let theta = aoi_deg.clamp(1.0, 89.0);
    let tau_norm = tau_normal();
    let (s, c) = (theta * DEG).sin_cos();
    let (tc_b, s2, c2) = transmittance_sc(s, c, N_ARC, 1.0, KL_ARC);
    let tau_beam = tc_b * transmittance_sc(s2, c2, N_GLASS, N_ARC, KL_GLASS).0;
    let th_sky = 59.7 - 0.1388 * tilt_deg + 0.001497 * tilt_deg * tilt_deg;
    let th_gnd = 90.0 - 0.5788 * tilt_deg + 0.002693 * tilt_deg * tilt_deg;
    let k = |t: f64| (t / tau_norm).min(1.0);
    // Skipped components cost no transmittance (both are zero when the sun is behind the rows).
    let mut out = beam * k(tau_beam);
    if sky != 0.0 {
        out += sky * k(diffuse_tau(th_sky));
    }
    if gnd != 0.0 {
        out += gnd * k(diffuse_tau(th_gnd));
    }
    out.max(0.0)
}

/// Share of the sky dome a row still sees at surface tilt `tilt_deg` between rows of ground
/// coverage `gcr`, averaged over the row's height (isotropic sky).
pub(super) fn sky_view_derate(tilt_deg: f64, gcr: f64) -> f64 {
    if tilt_deg == 0.0 {
        return 1.0;
    }
    let n = 250;
    let step = 1.0 / n as f64;
    let tilt = tilt_deg * DEG;
    let (t, st) = (tilt.tan(), tilt.sin());
    let a_sky = PI + PI / (1.0 + t * t).sqrt();
    let mut sum = 0.0;
    for k in 0..n {
        let arg = 1.0 / t - 1.0 / (gcr * st * (1.0 - k as f64 * step));
        // tan(tilt + gamma) with gamma = atan(arg) - pi/2 is -cot(tilt + atan(arg)), which the
        // tangent-sum identity gives without trigonometry; tilt + gamma never exceeds pi/2.
        let ttg = -(1.0 - t * arg) / (t + arg);
        let mut a = PI + PI / (1.0 + ttg * ttg).sqrt();
        if a.is_nan() {
            a = a_sky;
        }
        sum += a / a_sky * step;
    }
    sum.min(1.0)
}

/// The sky-diffuse derate table of ground coverage `gcr` (0.1 deg steps over 0..=90 deg),
/// computed once per process and ratio: a sweep builds the same plant thousands of times.
pub(super) fn sky_table(gcr: f64) -> std::sync::Arc<Vec<f64>> {
    use std::sync::{Arc, Mutex, OnceLock};
    /// The tables built so far, keyed by the ratio's bits.
    type Tables = Vec<(u64, Arc<Vec<f64>>)>;
    static TABLES: OnceLock<Mutex<Tables>> = OnceLock::new();
    let tables = TABLES.get_or_init(Default::default);
    let build = || {
        Arc::new(
            (0..=900)
                .map(|i| sky_view_derate(i as f64 / 10.0, gcr))
                .collect(),
        )
    };
    let Ok(mut held) = tables.lock() else {
        return build();
    };
    if let Some((_, t)) = held.iter().find(|(k, _)| *k == gcr.to_bits()) {
        return t.clone();
    }
    let t: Arc<Vec<f64>> = build();
    // A few ratios per process in practice; the cap keeps a hostile sweep from growing it.
    if held.len() < 64 {
        held.push((gcr.to_bits(), t.clone()));
    }
    t
}

/// The single-diode parameters of a CEC module at operating conditions (De Soto's translation):
/// light current, saturation current, modified ideality factor, shunt and series resistance.
fn cec_operating(m: &CecModule, geff: f64, tcell_c: f64) -> (f64, f64, f64, f64, f64) {
    const KB: f64 = 8.618e-5;
    let t = tcell_c + 273.15;
    let t_ref = 298.15;
    let mu = m.alpha_isc * (1.0 - m.adj / 100.0);
    let il = (geff / 1000.0 * (m.il_ref + mu * (t - t_ref))).max(0.0);
    let eg = 1.12 * (1.0 - 0.0002677 * (t - t_ref));
    let io = m.io_ref * (t / t_ref).powi(3) * (1.0 / KB * (1.12 / t_ref - eg / t)).exp();
    let a = m.a_ref * t / t_ref;
    let rsh = m.rsh_ref * 1000.0 / geff;
    (il, io, a, rsh, m.rs)
}

/// Maximum power of a CEC module at effective irradiance `geff` (W/m2) and cell temperature
/// `tcell_c`, W: De Soto's translation of the five parameters to operating conditions, then the
/// stationary point of the power along the curve parameterised by the diode voltage
/// `x = V + I rs`, where current and voltage are explicit (`I = il - io (e^{x/a} - 1) - x/rsh`,
/// `V = x - I rs`), so each Newton step on `dP/dx = 0` costs one exponential and no inner solve.
/// The power is unimodal in `x` (V is increasing in x, P unimodal in V) and the root is
/// bracketed by `x = 0` (`dP/dx > 0`) and `x = a ln(il/io + 1)`, past open circuit
/// (`dP/dx < 0`); a Newton step leaving the bracket bisects instead. It converges to the
/// maximum the reference [`cec_max_power_golden`] approaches (the test holds them within 1e-9).
///
/// [`cec_max_power_golden`]: super::cec_max_power_golden
pub fn cec_max_power(m: &CecModule, geff: f64, tcell_c: f64) -> f64 {
    let (il, io, a, rsh, rs) = cec_operating(m, geff, tcell_c);
    if il <= 0.0 || !(io > 0.0 && a > 0.0 && rsh > 0.0) {
        return 0.0;
    }
    // dP/dx and d2P/dx2 at x, with the power.
    let eval = |x: f64| -> (f64, f64, f64) {
        let e = (x / a).exp();
        let i = il - io * (e - 1.0) - x / rsh;
        let di = -io * e / a - 1.0 / rsh;
        let d2i = -io * e / (a * a);
        let v = x - i * rs;
        let dv = 1.0 - rs * di;
        let d2v = -rs * d2i;
        (dv * i + v * di, d2v * i + 2.0 * dv * di + v * d2i, v * i)
    };
    let (mut lo, mut hi) = (0.0, a * (il / io + 1.0).ln());
    // The ideal diode's maximum-power voltage as the first guess.
    let mut x = (hi - a * (1.0 + hi / a).ln()).clamp(lo, hi);
    let mut p = 0.0;
    for _ in 0..100 {
        let (d1, d2, pw) = eval(x);
        if d1 > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        let step = -d1 / d2;
        if d2 < 0.0 && (step.abs() <= 1e-5 * x.abs().max(a)) {
            // Close enough that the quadratic model's maximum is the power at the stationary
            // point to third order in the step (relative error ~1e-15 at a step of 1e-5 x; the
            // test finds 2e-13 against the golden-section search, that search's own tolerance),
            // with no further exponential.
            p = pw - 0.5 * d1 * d1 / d2;
            break;
        }
        p = pw;
        let newton = x + step;
        x = if d2 < 0.0 && newton > lo && newton < hi {
            newton
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= 1e-15 * hi {
            break;
        }
    }
    p.max(0.0)
}

/// Constants of the fast evaluation, derived once from the system.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(super) struct FastConsts {
    /// Fixed mount: the plane's normal (east, north, up), and cos/sin of its tilt and azimuth.
    fixed_normal: [f64; 3],
    fixed_tilt_cs: (f64, f64),
    fixed_az_cs: (f64, f64),
    /// Fixed mount: diffuse transmittances (sky, ground), constant with the tilt.
    fixed_diffuse_tau: (f64, f64),
    /// Tracker: cos/sin of the axis azimuth and tilt, and the rotation frame (normal at zero
    /// rotation, and the side vector it turns towards).
    axis_az_cs: (f64, f64),
    axis_tilt_cs: (f64, f64),
    n0: [f64; 3],
    side: [f64; 3],
    /// Air-mass modifier's elevation factor `exp(-0.0001184 h)`.
    am_elevation: f64,
    /// NOCT model: reference efficiency and NOCT.
    eff_ref: f64,
    noct_c: f64,
    /// Inverter: AC rating, DC rating and self-consumption, W.
    paco_w: f64,
    pdco_w: f64,
    pso_w: f64,
}

impl FastConsts {
    /// The constants of `sys` with its module `m`.
    pub(super) fn new(sys: &PvSystem, m: &CecModule) -> Self {
        let mut c = FastConsts {
            am_elevation: (-0.0001184 * sys.site.elevation_m).exp(),
            eff_ref: m.imp * m.vmp / (1000.0 * m.area_m2),
            noct_c: if sys.roof_mount { 49.0 } else { 45.0 },
            paco_w: sys.capacity_dc_kw / sys.dc_ac_ratio * 1000.0,
            ..Default::default()
        };
        c.pdco_w = c.paco_w / (sys.inverter_efficiency_pct / 100.0);
        c.pso_w = 0.004931 * c.paco_w;
        match sys.mount {
            Mount::Fixed {
                tilt_deg,
                azimuth_deg,
            } => {
                let (sb, cb) = (tilt_deg * DEG).sin_cos();
                let (sg, cg) = (azimuth_deg * DEG).sin_cos();
                c.fixed_normal = [sb * sg, sb * cg, cb];
                c.fixed_tilt_cs = (cb, sb);
                c.fixed_az_cs = (cg, sg);
                c.fixed_diffuse_tau = diffuse_taus(tilt_deg);
            }
            Mount::SingleAxis {
                axis_tilt_deg,
                axis_azimuth_deg,
                ..
            } => {
                let (sbt, cbt) = (axis_tilt_deg * DEG).sin_cos();
                let (sga, cga) = (axis_azimuth_deg * DEG).sin_cos();
                c.axis_az_cs = (cga, sga);
                c.axis_tilt_cs = (cbt, sbt);
                let axis = [sga * cbt, cga * cbt, sbt];
                c.n0 = [-sbt * sga, -sbt * cga, cbt];
                c.side = [
                    axis[1] * c.n0[2] - axis[2] * c.n0[1],
                    axis[2] * c.n0[0] - axis[0] * c.n0[2],
                    axis[0] * c.n0[1] - axis[1] * c.n0[0],
                ];
            }
        }
        c
    }
}

/// The equivalent-angle transmittances of sky and ground diffuse at surface tilt `tilt_deg`.
fn diffuse_taus(tilt_deg: f64) -> (f64, f64) {
    let th_sky = 59.7 - 0.1388 * tilt_deg + 0.001497 * tilt_deg * tilt_deg;
    let th_gnd = 90.0 - 0.5788 * tilt_deg + 0.002693 * tilt_deg * tilt_deg;
    (diffuse_tau(th_sky), diffuse_tau(th_gnd))
}

/// `exp(x)` for `|x| <= 0.02` (the cover's absorption terms) by its Taylor polynomial to
/// degree 7: the remainder is below `x^8 / 40320 < 7e-19`, under one unit in the last place.
#[inline]
fn exp_small(x: f64) -> f64 {
    debug_assert!(x.abs() <= 0.02, "{x}");
    1.0 + x
        * (1.0
            + x * (0.5
                + x * (1.0 / 6.0
                    + x * (1.0 / 24.0 + x * (1.0 / 120.0 + x * (1.0 / 720.0 + x / 5040.0))))))
}

impl PvWatts {
    /// [`Self::evaluate_sun`] with the extraterrestrial normal irradiance `gon` known (a stream
    /// caches it per day): the same equations as the reference evaluation, each trigonometric
    /// function computed once per record (angles carried as their cosines and sines, which the
    /// angle-sum identities combine) and the system's constants derived once.
    /// Without `FULL` the surface azimuth (an output only) is not computed.
    pub(super) fn evaluate_fast<const FULL: bool>(
        &self,
        topo: &Topocentric,
        gon: f64,
        w: &PvWeather,
    ) -> PvRecord {
        let sys = &self.sys;
        let k = &self.fast;
        let PvWeather {
            dni,
            dhi,
            tdry_c,
            wspd_mps,
            pressure_mbar,
        } = *w;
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
        let (sz, cz) = (zen * DEG).sin_cos();
        let (sa, ca) = (sun.azimuth_deg * DEG).sin_cos();
        let s = [sz * sa, sz * ca, cz];
        // Orientation: the plane's normal, its tilt's cosine and sine, and for the tracker's
        // shade fraction the tangent of the true-tracking rotation.
        let (o, n, tan_true_rot) = match sys.mount {
            Mount::Fixed {
                tilt_deg,
                azimuth_deg,
            } => {
                let n = k.fixed_normal;
                let c = (n[0] * s[0] + n[1] * s[1] + n[2] * s[2]).clamp(-1.0, 1.0);
                let o = Orientation {
                    rotation_deg: 0.0,
                    surface_tilt_deg: tilt_deg,
                    surface_azimuth_deg: azimuth_deg,
                    aoi_deg: c.acos() / DEG,
                    cos_aoi: c,
                };
                (o, n, 0.0)
            }
            Mount::SingleAxis {
                max_rotation_deg,
                backtrack,
                gcr,
                ..
            } => {
                let (cga, sga) = k.axis_az_cs;
                let (cbt, sbt) = k.axis_tilt_cs;
                // Sun in the axis frame: sin and cos of (azimuth - axis azimuth) by angle sums.
                let x = sz * (sa * cga - ca * sga);
                let y = sz * (ca * cga + sa * sga) * sbt + cz * cbt;
                let mut r = x.atan2(y);
                let tan_true = x / y;
                if backtrack {
                    // x and y are components of a unit vector: no overflow for hypot to avoid.
                    let h = (x * x + y * y).sqrt();
                    let cos_r = if h > 0.0 { y / h } else { 1.0 };
                    let t = cos_r.abs() / gcr;
                    if t < 1.0 {
                        r -= r.signum() * t.clamp(-1.0, 1.0).acos();
                    }
                }
                let lim = max_rotation_deg * DEG;
                r = r.clamp(-lim, lim);
                let (sr, cr) = r.sin_cos();
                let n = [
                    k.n0[0] * cr + k.side[0] * sr,
                    k.n0[1] * cr + k.side[1] * sr,
                    k.n0[2] * cr + k.side[2] * sr,
                ];
                let tilt = n[2].clamp(-1.0, 1.0).acos() / DEG;
                let saz = if !FULL {
                    0.0
                } else if n[0].abs() < 1e-15 && n[1].abs() < 1e-15 {
                    180.0
                } else {
                    (n[0].atan2(n[1]) / DEG).rem_euclid(360.0)
                };
                let c = (n[0] * s[0] + n[1] * s[1] + n[2] * s[2]).clamp(-1.0, 1.0);
                let o = Orientation {
                    rotation_deg: r / DEG,
                    surface_tilt_deg: tilt,
                    surface_azimuth_deg: saz,
                    aoi_deg: c.acos() / DEG,
                    cos_aoi: c,
                };
                (o, n, tan_true)
            }
        };
        rec.orientation = o;
        let tilt = o.surface_tilt_deg;
        let (ct, st) = match sys.mount {
            Mount::Fixed { .. } => k.fixed_tilt_cs,
            Mount::SingleAxis { .. } => {
                let ct = n[2].clamp(-1.0, 1.0);
                (ct, (1.0 - ct * ct).max(0.0).sqrt())
            }
        };
        let hextra = if zen < 90.0 { gon * cz } else { 0.0 };
        if dni.max(0.0) * cz > hextra {
            return rec;
        }
        let (mut beam, mut sky, mut gnd) =
            perez_cs(dni, dhi, sys.albedo, o.cos_aoi, (ct, st), zen, cz);
        if !sys.roof_mount {
            let gcr = sys.gcr;
            match sys.mount {
                Mount::SingleAxis {
                    backtrack: false, ..
                } => {
                    let r = o.rotation_deg * DEG;
                    let (sr, cr) = r.sin_cos();
                    let tt = tan_true_rot;
                    let fs =
                        ((gcr * cr + gcr * sr * tt - 1.0) / (gcr * (sr * tt + cr))).clamp(0.0, 1.0);
                    rec.ss_beam = 1.0 - fs;
                }
                Mount::Fixed { azimuth_deg, .. } => {
                    let az_eff = sun.azimuth_deg - azimuth_deg;
                    let a = self.module_length_m * self.row_height_modules;
                    let row_space = a / gcr;
                    let hs = if zen < 90.0 && tilt != 0.0 && az_eff.abs() < 90.0 {
                        // cos(az_eff) by the angle-difference identity; 1/tan(90 - zen) = sz/cz.
                        let (cg, sg) = k.fixed_az_cs;
                        let cos_eff = ca * cg + sa * sg;
                        let py = a * (ct + cos_eff * st * sz / cz);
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
                let gbh = dni * cz;
                let (b, r) = (1.0, 1.0 / gcr);
                // sin^2(tilt/2) = (1 - cos tilt)/2; sin(180 - alt - tilt) = sin(alt + tilt) with
                // alt = 90 - zen, so = cz ct + sz st; sin(alt) = cz; cos(180 - tilt) = -ct.
                let f1 = sys.albedo * (1.0 - ct) / 2.0;
                let y1 = (r - b * (cz * ct + sz * st) / cz).max(0.00001);
                let c = -ct;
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
        let taus = match sys.mount {
            Mount::Fixed { .. } => k.fixed_diffuse_tau,
            Mount::SingleAxis { .. } => diffuse_taus_interpolated(tilt),
        };
        let cover = cover_cs(o.aoi_deg, o.cos_aoi, beam, sky, gnd, taus);
        if o.aoi_deg > 0.5 && o.aoi_deg < 89.5 {
            rec.tpoa_w_m2 = cover.min(poa);
        }
        // De Soto's air-mass modifier, cos z reused unless the zenith is clamped at 86 deg.
        let z = zen.clamp(0.0, 86.0);
        let cos_z = if z == zen { cz } else { (z * DEG).cos() };
        let am = 1.0 / (cos_z + 0.5057 * (96.080 - z).powf(-1.634)) * k.am_elevation;
        let am_a = [0.918093, 0.086257, -0.024459, 0.002816, -0.000126];
        let amm =
            (am_a[0] + am * (am_a[1] + am * (am_a[2] + am * (am_a[3] + am * am_a[4])))).max(0.0);
        let geff = cover * amm;
        let m = &self.module;
        if geff > 0.0 {
            let wv = (wspd_mps * 0.51).max(0.001);
            rec.tcell_c = tdry_c
                + geff / 800.0 * (k.noct_c - 20.0) * (1.0 - k.eff_ref / 0.9) * 9.5
                    / (5.7 + 3.8 * wv);
        }
        let p_module = if geff >= 1.0 {
            cec_max_power(m, geff, rec.tcell_c)
        } else {
            0.0
        };
        let dc_w = p_module * sys.capacity_dc_kw * 1000.0 / (m.vmp * m.imp)
            * (1.0 - sys.losses_pct / 100.0);
        rec.dc_kw = dc_w / 1000.0;
        let ac = (k.paco_w / (k.pdco_w - k.pso_w) * (dc_w - k.pso_w))
            .min(k.paco_w)
            .max(0.0);
        rec.ac_kw = ac / 1000.0;
        rec
    }
}

/// Spacing of the diffuse-transmittance table over the surface tilt, deg.
const DIFFUSE_TABLE_STEP_DEG: f64 = 0.1;

/// [`diffuse_taus`] at every [`DIFFUSE_TABLE_STEP_DEG`] of tilt over 0..=180 deg, with a knot
/// on each side for the interpolation.
fn diffuse_table() -> &'static [(f64, f64)] {
    static TABLE: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
    TABLE.get_or_init(|| {
        (-1..=1801)
            .map(|i| diffuse_taus(f64::from(i) * DIFFUSE_TABLE_STEP_DEG))
            .collect()
    })
}

/// [`diffuse_taus`] by four-point Lagrange interpolation in [`diffuse_table`]: a tracker's tilt
/// changes every record, and the two transmittances are smooth in it (the error of cubic
/// interpolation falls as `h^4`: at 0.1 deg the test finds them within 2e-10 of the direct
/// values over 0..180 deg, where 0.25 deg gave 4e-9). Outside 0..=180 deg: direct.
fn diffuse_taus_interpolated(tilt_deg: f64) -> (f64, f64) {
    let x = tilt_deg / DIFFUSE_TABLE_STEP_DEG;
    if !(0.0..1800.0).contains(&x) {
        return diffuse_taus(tilt_deg);
    }
    let j = x.floor();
    let s = x - j;
    // Knot j of the grid is entry j + 1 of the table (one knot below zero).
    let base = j as usize;
    let t = &diffuse_table()[base..base + 4];
    let w = [
        -s * (s - 1.0) * (s - 2.0) / 6.0,
        (s + 1.0) * (s - 1.0) * (s - 2.0) / 2.0,
        -(s + 1.0) * s * (s - 2.0) / 2.0,
        (s + 1.0) * s * (s - 1.0) / 6.0,
    ];
    let mut out = (0.0, 0.0);
    for (k, wk) in t.iter().zip(w) {
        out.0 += wk * k.0;
        out.1 += wk * k.1;
    }
    out
}

/// The diffuse transmittances at `tilt_deg`, interpolated (for tests of the interpolation).
pub fn diffuse_transmittances(tilt_deg: f64, interpolated: bool) -> (f64, f64) {
    if interpolated {
        diffuse_taus_interpolated(tilt_deg)
    } else {
        diffuse_taus(tilt_deg)
    }
}

/// [`through_cover`] from the angle of incidence's cosine and the diffuse transmittances
/// `(sky, ground)` already known.
fn cover_cs(aoi_deg: f64, cos_aoi: f64, beam: f64, sky: f64, gnd: f64, taus: (f64, f64)) -> f64 {
    // The clamp to [1, 89] deg, on the angle as the reference applies it.
    let (s, c) = if aoi_deg < 1.0 {
        (1.0 * DEG).sin_cos()
    } else if aoi_deg > 89.0 {
        (89.0 * DEG).sin_cos()
    } else {
        ((1.0 - cos_aoi * cos_aoi).max(0.0).sqrt(), cos_aoi)
    };
    let tau_norm = tau_normal();
    let (tc_b, s2, c2) = transmittance_sc(s, c, N_ARC, 1.0, KL_ARC);
    let tau_beam = tc_b * transmittance_sc(s2, c2, N_GLASS, N_ARC, KL_GLASS).0;
    let kf = |t: f64| (t / tau_norm).min(1.0);
    let mut out = beam * kf(tau_beam);
    if sky != 0.0 {
        out += sky * kf(taus.0);
    }
    if gnd != 0.0 {
        out += gnd * kf(taus.1);
    }
    out.max(0.0)
}

/// [`perez`] with the angle of incidence's cosine, the tilt's cosine and sine and the zenith's
/// cosine given.
///
/// [`perez`]: super::perez
fn perez_cs(
    dni: f64,
    dhi: f64,
    albedo: f64,
    cos_inc: f64,
    (ct, st): (f64, f64),
    zenith_deg: f64,
    cz: f64,
) -> (f64, f64, f64) {
    let dn = dni.max(0.0);
    let df = dhi.max(0.0);
    if !(0.0..=87.5).contains(&zenith_deg) {
        let beam = if cos_inc > 0.0 && zenith_deg < 90.0 {
            dn * cos_inc
        } else {
            0.0
        };
        return (beam, df * (1.0 + ct) / 2.0, 0.0);
    }
    if df <= 0.0 {
        return (if cos_inc > 0.0 { dn * cos_inc } else { 0.0 }, 0.0, 0.0);
    }
    let zen = zenith_deg * DEG;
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
    let sky = df * (1.0 - f1) * (1.0 + ct) / 2.0 + df * f1 * zc / zh + df * f2 * st;
    let gnd = albedo * (dn * cz + df) * (1.0 - ct) / 2.0;
    (dn * zc, sky, gnd)
}

#[cfg(test)]
mod tests {
    use super::super::ModuleType;
    use super::*;

    #[test]
    fn cec_module_makes_its_rating_at_stc() {
        let m = ModuleType::Standard.module();
        // At 1000 W/m2 and 25 C the model gives the data sheet's Vmp * Imp (322.6 W) closely.
        let p = cec_max_power(&m, 1000.0, 25.0);
        assert!((p - m.vmp * m.imp).abs() / (m.vmp * m.imp) < 0.002, "{p}");
        // Hotter cells make less power.
        assert!(cec_max_power(&m, 1000.0, 50.0) < p);
    }

    #[test]
    fn cover_transmits_less_at_grazing_incidence() {
        let normal = through_cover(0.0, 0.0, 1000.0, 0.0, 0.0);
        assert!((normal - 1000.0).abs() < 1.0);
        assert!(through_cover(75.0, 0.0, 1000.0, 0.0, 0.0) < 0.9 * normal);
    }
}
