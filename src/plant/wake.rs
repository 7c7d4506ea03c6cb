//! Steady Gaussian wake model of a wind farm, as FLORIS's default reduces to at zero yaw.
//!
//! Velocity deficit of Bastankhah & Porté-Agel (2014) with the near-wake treatment of Niayifar &
//! Porté-Agel (2016) (a linear blend from the rotor to the onset of the far wake `x0`), wake
//! expansion `k = ka TI + kb`, added turbulence of Crespo & Hernández (1996) weighted by the
//! fraction of the downstream rotor inside the wake, sum-of-squares superposition of deficits,
//! power-law shear, and rotor averaging over a 3 x 3 grid of points at +-D/4 (cube-root of the
//! mean cube). Turbines are solved from upstream to downstream in the frame aligned with the
//! wind. Parameters default to FLORIS 4's (`alpha 0.58, beta 0.077, ka 0.38, kb 0.004`; added
//! turbulence `0.5 a^0.8 TI^0.1 (dx/D)^-0.32`, within 2 D across and 15 D downstream).
//!
//! As in FLORIS, each grid point carries its own turbulence intensity, and the wake a turbine
//! sheds onto point `(p, q)` of any rotor uses the intensity at the shedding turbine's own point
//! `(p, q)`. Thrust is taken from the table at the rotor-average speed; power at the rotor-average
//! speed scaled by `(rho / 1.225)^(1/3)`. Curtailed turbines are assumed to shed the wake of their
//! available operating point (set points do not feed back into the wake).

// Grid-point loops index several parallel arrays (offsets, wake, turbulence) by (p, q).
#![allow(clippy::needless_range_loop)]

use super::turbine::PowerTable;
use serde::{Deserialize, Serialize};

/// Points per rotor side.
const G: usize = 3;

/// Parameters of the wake model and of the ambient flow.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WakeParams {
    /// Near-wake length parameter `alpha`.
    #[serde(default = "d_alpha")]
    pub alpha: f64,
    /// Near-wake length parameter `beta`.
    #[serde(default = "d_beta")]
    pub beta: f64,
    /// Wake expansion slope on turbulence, `ka`.
    #[serde(default = "d_ka")]
    pub ka: f64,
    /// Wake expansion offset, `kb`.
    #[serde(default = "d_kb")]
    pub kb: f64,
    /// Crespo-Hernández constant.
    #[serde(default = "d_ch_constant")]
    pub ch_constant: f64,
    /// Crespo-Hernández exponent on axial induction.
    #[serde(default = "d_ch_ai")]
    pub ch_ai: f64,
    /// Crespo-Hernández exponent on ambient turbulence.
    #[serde(default = "d_ch_initial")]
    pub ch_initial: f64,
    /// Crespo-Hernández exponent on downstream distance.
    #[serde(default = "d_ch_downstream")]
    pub ch_downstream: f64,
    /// Ambient turbulence intensity (fraction).
    #[serde(default = "d_ti")]
    pub turbulence_intensity: f64,
    /// Power-law wind shear exponent (reference height = hub height).
    #[serde(default = "d_shear")]
    pub shear_exponent: f64,
    /// Air density, kg/m3 (the power table is for 1.225).
    #[serde(default = "d_rho")]
    pub air_density_kg_m3: f64,
}

fn d_alpha() -> f64 {
    0.58
}
fn d_beta() -> f64 {
    0.077
}
fn d_ka() -> f64 {
    0.38
}
fn d_kb() -> f64 {
    0.004
}
fn d_ch_constant() -> f64 {
    0.5
}
fn d_ch_ai() -> f64 {
    0.8
}
fn d_ch_initial() -> f64 {
    0.1
}
fn d_ch_downstream() -> f64 {
    -0.32
}
fn d_ti() -> f64 {
    0.06
}
fn d_shear() -> f64 {
    0.12
}
fn d_rho() -> f64 {
    1.225
}

impl Default for WakeParams {
    fn default() -> Self {
        WakeParams {
            alpha: d_alpha(),
            beta: d_beta(),
            ka: d_ka(),
            kb: d_kb(),
            ch_constant: d_ch_constant(),
            ch_ai: d_ch_ai(),
            ch_initial: d_ch_initial(),
            ch_downstream: d_ch_downstream(),
            turbulence_intensity: d_ti(),
            shear_exponent: d_shear(),
            air_density_kg_m3: d_rho(),
        }
    }
}

/// Cube-root mean cube of the speeds on a rotor grid (free stream per row minus the deficit).
fn rotor_average(u0: &[f64; G], w: &[[f64; G]; G]) -> f64 {
    let mut s3 = 0.0;
    for row in w {
        for (q, wv) in row.iter().enumerate() {
            let u = u0[q] - wv;
            s3 += u * u * u;
        }
    }
    (s3 / (G * G) as f64).cbrt()
}

/// A farm's geometry and turbine for wake evaluation.
#[derive(Debug, Clone)]
pub struct WakeFarm {
    /// Turbine x (east), m.
    pub x_m: Vec<f64>,
    /// Turbine y (north), m.
    pub y_m: Vec<f64>,
    /// Rotor diameter, m.
    pub rotor_diameter_m: f64,
    /// Hub height, m.
    pub hub_height_m: f64,
    /// Power and thrust table.
    pub table: PowerTable,
    /// Model parameters.
    pub params: WakeParams,
    // Scratch space (no allocation per evaluation).
    order: Vec<usize>,
    xr: Vec<f64>,
    yr: Vec<f64>,
    wake: Vec<[[f64; G]; G]>,
    ti: Vec<[[f64; G]; G]>,
    /// Powers that depend on the farm's parameters and geometry only, kept between
    /// evaluations (see [`Memo`]).
    memo: Memo,
}

/// What [`WakeFarm::evaluate`] keeps between evaluations: values that depend on the farm's
/// parameters (or, per turbine pair, on its geometry in the wind frame) and not on the flow,
/// each with the bits of what it was computed from, so a value is reused only for the same
/// inputs and gives the bits computing it again would. Why: `powf` was a tenth of an
/// evaluation, and a day of WHOC wind evaluates 56 275 times from one direction.
#[derive(Debug, Clone, Default)]
struct Memo {
    /// The shear factors `((hh + o) / hh)^alpha` of the grid rows, for (`d`, `hh`, `alpha`).
    shear: Option<([u64; 3], [f64; G])>,
    /// `ti0^ch_initial`, for (`ti0`, `ch_initial`).
    ti_initial: Option<([u64; 2], f64)>,
    /// Per turbine pair (`i * n + j`), `(dx / d)^ch_downstream` for the bits of `dx`, valid for
    /// (`d`, `ch_downstream`) in `pair_key`.
    pair_decay: Vec<(u64, f64)>,
    pair_key: [u64; 2],
}

/// Result of one evaluation, per turbine in input order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WakeResult {
    /// Rotor-average (cube-root mean cube) speed, m/s, before the density correction.
    pub rotor_speed_mps: Vec<f64>,
    /// Power, kW.
    pub power_kw: Vec<f64>,
}

impl WakeFarm {
    /// A farm at the given coordinates.
    pub fn new(
        x_m: Vec<f64>,
        y_m: Vec<f64>,
        rotor_diameter_m: f64,
        hub_height_m: f64,
        table: PowerTable,
        params: WakeParams,
    ) -> Self {
        let n = x_m.len();
        WakeFarm {
            order: (0..n).collect(),
            xr: vec![0.0; n],
            yr: vec![0.0; n],
            wake: vec![[[0.0; G]; G]; n],
            ti: vec![[[0.0; G]; G]; n],
            memo: Memo::default(),
            x_m,
            y_m,
            rotor_diameter_m,
            hub_height_m,
            table,
            params,
        }
    }

    /// Number of turbines.
    pub fn n(&self) -> usize {
        self.x_m.len()
    }

    /// Power scale of the density correction on speed, `(rho / 1.225)^(1/3)`.
    pub fn density_factor(&self) -> f64 {
        density_speed_factor(self.params.air_density_kg_m3)
    }

    /// Power of one turbine at rotor-average speed `v`, kW.
    pub fn power_at(&self, rotor_speed_mps: f64) -> f64 {
        self.table.power_kw(rotor_speed_mps * self.density_factor())
    }

    /// The common start of an evaluation: sizes `out`, rotates the farm into the wind frame and
    /// orders it, clears the wake and turbulence grids; `None` (with `out` zeroed) in calm or
    /// NaN wind. Returns the turbine count, the grid offsets and the free stream per row (shear,
    /// its factors from the [`Memo`] when `memo`; the reference computes them afresh, so a test
    /// comparing the two also checks the memo).
    fn prepare(
        &mut self,
        ws: f64,
        wd_deg: f64,
        out: &mut WakeResult,
        memo: bool,
    ) -> Option<(usize, [f64; G], [f64; G])> {
        let n = self.n();
        out.rotor_speed_mps.resize(n, 0.0);
        out.power_kw.resize(n, 0.0);
        // Also catches NaN.
        if ws.is_nan() || ws <= 1e-6 {
            out.rotor_speed_mps.fill(0.0);
            out.power_kw.fill(0.0);
            return None;
        }
        let d = self.rotor_diameter_m;
        let hh = self.hub_height_m;
        let p = self.params;
        // Rotate into the wind frame (wind toward +x) about the centre of the bounding box.
        let (xmin, xmax) = self
            .x_m
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
                (a.0.min(v), a.1.max(v))
            });
        let (ymin, ymax) = self
            .y_m
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |a, &v| {
                (a.0.min(v), a.1.max(v))
            });
        let (xc, yc) = ((xmin + xmax) / 2.0, (ymin + ymax) / 2.0);
        let th = (wd_deg - 270.0).rem_euclid(360.0).to_radians();
        let (s, c) = th.sin_cos();
        for i in 0..n {
            let (dx, dy) = (self.x_m[i] - xc, self.y_m[i] - yc);
            self.xr[i] = dx * c - dy * s + xc;
            self.yr[i] = dx * s + dy * c + yc;
        }
        self.order.clear();
        self.order.extend(0..n);
        let xr = &self.xr;
        self.order.sort_by(|&a, &b| xr[a].total_cmp(&xr[b]));
        // Grid offsets and the free stream at each point (shear).
        let offs = [-d / 4.0, 0.0, d / 4.0];
        let key = [d.to_bits(), hh.to_bits(), p.shear_exponent.to_bits()];
        let shear = match self.memo.shear {
            Some((k, f)) if k == key && memo => f,
            _ if !memo => offs.map(|o| ((hh + o) / hh).powf(p.shear_exponent)),
            _ => {
                let f = offs.map(|o| ((hh + o) / hh).powf(p.shear_exponent));
                self.memo.shear = Some((key, f));
                f
            }
        };
        let mut u0 = [0.0; G];
        for q in 0..G {
            u0[q] = ws * shear[q];
        }
        let ti0 = p.turbulence_intensity;
        for k in 0..n {
            self.wake[k] = [[0.0; G]; G];
            self.ti[k] = [[ti0; G]; G];
        }
        Some((n, offs, u0))
    }

    /// Each turbine's rotor-average speed and power from the accumulated wake grid.
    fn finish(&self, u0: &[f64; G], out: &mut WakeResult) {
        let rho_f = self.density_factor();
        for k in 0..self.n() {
            let v = rotor_average(u0, &self.wake[k]);
            out.rotor_speed_mps[k] = v;
            out.power_kw[k] = self.table.power_kw(v * rho_f);
        }
    }

    /// FLORIS' thrust coefficient at rotor-average speed `v`: the table, 0.0001 outside it,
    /// clipped below 1.
    fn thrust_at(&self, v: f64) -> f64 {
        crate::interp::interp_table(
            &self.table.wind_speed_mps,
            &self.table.thrust_coefficient,
            v,
            0.0001,
            0.0001,
        )
        .clamp(0.0001, 0.9999)
    }

    /// Raises downstream turbine `j`'s turbulence by the wake of a rotor at lateral `y_i`,
    /// `dx` upstream: `scale` (the overlap times the upstream rotor's base) decays with distance,
    /// on the grid rows within two diameters of its axis.
    fn add_turbulence(&mut self, j: usize, y_i: f64, offs: &[f64; G], scale: f64, dx: f64) {
        let (d, p) = (self.rotor_diameter_m, self.params);
        self.add_turbulence_decayed(j, y_i, offs, scale * (dx / d).powf(p.ch_downstream));
    }

    /// [`Self::add_turbulence`] with the decayed intensity `added` given.
    fn add_turbulence_decayed(&mut self, j: usize, y_i: f64, offs: &[f64; G], added: f64) {
        let d = self.rotor_diameter_m;
        let ti0 = self.params.turbulence_intensity;
        for pp in 0..G {
            if (y_i - (self.yr[j] + offs[pp])).abs() < 2.0 * d {
                let combined = (added * added + ti0 * ti0).sqrt();
                for q in 0..G {
                    let t = &mut self.ti[j][pp][q];
                    *t = t.max(combined);
                }
            }
        }
    }

    /// Rotor-average speeds and powers for free-stream hub speed `ws` from direction `wd_deg`.
    pub fn evaluate(&mut self, ws: f64, wd_deg: f64, out: &mut WakeResult) {
        if self.evaluate_speeds(ws, wd_deg, out) {
            let rho_f = self.density_factor();
            for (p, &v) in out.power_kw.iter_mut().zip(&out.rotor_speed_mps) {
                *p = self.table.power_kw(v * rho_f);
            }
        }
    }

    /// [`Self::evaluate`] without the powers (`out.power_kw` is left as it was, zeroed in calm
    /// or NaN wind): the rotor speeds are all the wake factors need. Whether the wakes were
    /// evaluated (false in calm or NaN wind).
    pub fn evaluate_speeds(&mut self, ws: f64, wd_deg: f64, out: &mut WakeResult) -> bool {
        let Some((n, offs, u0)) = self.prepare(ws, wd_deg, out, true) else {
            return false;
        };
        let d = self.rotor_diameter_m;
        let p = self.params;
        let ti0 = p.turbulence_intensity;
        let key = [ti0.to_bits(), p.ch_initial.to_bits()];
        let ti_initial = match self.memo.ti_initial {
            Some((k, v)) if k == key => v,
            _ => {
                let v = ti0.powf(p.ch_initial);
                self.memo.ti_initial = Some((key, v));
                v
            }
        };
        let key = [d.to_bits(), p.ch_downstream.to_bits()];
        if self.memo.pair_key != key || self.memo.pair_decay.len() != n * n {
            self.memo.pair_key = key;
            self.memo.pair_decay.clear();
            // A NaN's bits never match a `dx`, which is finite: every pair starts unknown.
            self.memo
                .pair_decay
                .resize(n * n, (f64::NAN.to_bits(), 0.0));
        }
        let rotor_avg = |w: &[[f64; G]; G]| rotor_average(&u0, w);
        for oi in 0..n {
            let i = self.order[oi];
            // Final here: only rotors upstream in the order (all done) add to this grid, so
            // this is the rotor speed the evaluation returns.
            let v_i = rotor_avg(&self.wake[i]);
            out.rotor_speed_mps[i] = v_i;
            let ct = self.thrust_at(v_i);
            let sq = (1.0 - ct).sqrt();
            let a_i = 0.5 * (1.0 - sq);
            let (x_i, y_i) = (self.xr[i], self.yr[i]);
            let ti_i = self.ti[i];
            let wat_base = p.ch_constant * a_i.powf(p.ch_ai) * ti_initial;
            // The wake's start, initial width and expansion per point of this rotor's grid
            // depend on it alone, not on the turbine downstream: computed once here, with the
            // same expressions, so the bits are those of computing them per pair.
            let mut x0_at = [[0.0; G]; G];
            let mut k_at = [[0.0; G]; G];
            let mut sigma0_at = [0.0; G];
            for q in 0..G {
                let u_init = u0[q];
                let ur = u_init * ct / (2.0 * (1.0 - sq));
                let u_0 = u_init * sq;
                sigma0_at[q] = 0.5 * d * (ur / (u_init + u_0)).sqrt();
                for pp in 0..G {
                    let ti = ti_i[pp][q];
                    x0_at[pp][q] = x_i
                        + d * (1.0 + sq)
                            / (std::f64::consts::SQRT_2
                                * (4.0 * p.alpha * ti + 2.0 * p.beta * (1.0 - sq)));
                    k_at[pp][q] = p.ka * ti + p.kb;
                }
            }
            let ct_root = (ct / 2.0).sqrt();
            for oj in oi + 1..n {
                let j = self.order[oj];
                let x = self.xr[j];
                let dx = x - x_i;
                if dx <= 0.1 {
                    // Same plane or upstream within rounding: no wake (FLORIS's 0.1 m guard).
                    continue;
                }
                let mut affected = 0usize;
                // The velocity-deficit scale depends on the width only; where neighbouring
                // points share a width (a rotor with uniform turbulence), its square root is
                // reused.
                let mut last_cc: [(u64, f64); G] = [(u64::MAX, 0.0); G];
                for pp in 0..G {
                    let yv = self.yr[j] + offs[pp];
                    let dy = yv - y_i;
                    for q in 0..G {
                        let u_init = u0[q];
                        let dz = offs[q];
                        let x0 = x0_at[pp][q];
                        let sigma0 = sigma0_at[q];
                        let (sy, sz) = if x < x0 {
                            let up = (x - x_i) / (x0 - x_i);
                            let down = (x0 - x) / (x0 - x_i);
                            let near = down * 0.501 * d * ct_root + up * sigma0;
                            (near, near)
                        } else {
                            let far = k_at[pp][q] * (x - x0) + sigma0;
                            (far, far)
                        };
                        let r = dy * dy / (2.0 * sy * sy) + dz * dz / (2.0 * sz * sz);
                        let w = &mut self.wake[j][pp][q];
                        // Points the Gaussian leaves unchanged are skipped with the bits the
                        // full expression gives: beyond r = 745.2 `exp(-r)` is exactly 0 (and
                        // `hypot(w, 0) = w`); beyond r = 40 the deficit is below u e^-40, which
                        // `hypot` cannot add to a w above u 4.6e-9 (a ratio under 2^-30 rounds
                        // away); and `hypot(0, d) = d` needs no call.
                        if r > 745.2 || (r > 40.0 && *w >= u_init * 4.6e-9) {
                            continue;
                        }
                        let cc = if last_cc[q].0 == sy.to_bits() {
                            last_cc[q].1
                        } else {
                            let cc = 1.0
                                - (1.0 - ct / (8.0 * sy * sz / (d * d)))
                                    .clamp(0.0, 1.0)
                                    .sqrt();
                            last_cc[q] = (sy.to_bits(), cc);
                            cc
                        };
                        let deficit = cc * (-r).exp() * u_init;
                        if deficit > 0.05 {
                            affected += 1;
                        }
                        *w = if *w == 0.0 {
                            deficit.abs()
                        } else {
                            w.hypot(deficit)
                        };
                    }
                }
                if affected > 0 && dx <= 15.0 * d {
                    let overlap = affected as f64 / (G * G) as f64;
                    let memo = &mut self.memo.pair_decay[i * n + j];
                    if memo.0 != dx.to_bits() {
                        *memo = (dx.to_bits(), (dx / d).powf(p.ch_downstream));
                    }
                    let decay = memo.1;
                    self.add_turbulence_decayed(j, y_i, &offs, overlap * wat_base * decay);
                }
            }
        }
        true
    }

    /// [`WakeFarm::evaluate`] as first written, every term per grid point and downstream
    /// turbine: kept so a test can hold the evaluation to it bit for bit.
    #[doc(hidden)]
    pub fn evaluate_reference(&mut self, ws: f64, wd_deg: f64, out: &mut WakeResult) {
        let Some((n, offs, u0)) = self.prepare(ws, wd_deg, out, false) else {
            return;
        };
        let d = self.rotor_diameter_m;
        let p = self.params;
        let ti0 = p.turbulence_intensity;
        let rotor_avg = |w: &[[f64; G]; G]| rotor_average(&u0, w);
        for oi in 0..n {
            let i = self.order[oi];
            let v_i = rotor_avg(&self.wake[i]);
            let ct = self.thrust_at(v_i);
            let sq = (1.0 - ct).sqrt();
            let a_i = 0.5 * (1.0 - sq);
            let (x_i, y_i) = (self.xr[i], self.yr[i]);
            let ti_i = self.ti[i];
            let wat_base = p.ch_constant * a_i.powf(p.ch_ai) * ti0.powf(p.ch_initial);
            for oj in oi + 1..n {
                let j = self.order[oj];
                let x = self.xr[j];
                let dx = x - x_i;
                if dx <= 0.1 {
                    // Same plane or upstream within rounding: no wake (FLORIS's 0.1 m guard).
                    continue;
                }
                let mut affected = 0usize;
                for pp in 0..G {
                    let yv = self.yr[j] + offs[pp];
                    let dy = yv - y_i;
                    for q in 0..G {
                        let u_init = u0[q];
                        let dz = offs[q];
                        let ti = ti_i[pp][q];
                        let x0 = x_i
                            + d * (1.0 + sq)
                                / (std::f64::consts::SQRT_2
                                    * (4.0 * p.alpha * ti + 2.0 * p.beta * (1.0 - sq)));
                        let ur = u_init * ct / (2.0 * (1.0 - sq));
                        let u_0 = u_init * sq;
                        let sigma0 = 0.5 * d * (ur / (u_init + u_0)).sqrt();
                        let (sy, sz) = if x < x0 {
                            let up = (x - x_i) / (x0 - x_i);
                            let down = (x0 - x) / (x0 - x_i);
                            let near = down * 0.501 * d * (ct / 2.0).sqrt() + up * sigma0;
                            (near, near)
                        } else {
                            let k = p.ka * ti + p.kb;
                            let far = k * (x - x0) + sigma0;
                            (far, far)
                        };
                        let r = dy * dy / (2.0 * sy * sy) + dz * dz / (2.0 * sz * sz);
                        let cc = 1.0
                            - (1.0 - ct / (8.0 * sy * sz / (d * d)))
                                .clamp(0.0, 1.0)
                                .sqrt();
                        let deficit = cc * (-r).exp() * u_init;
                        if deficit > 0.05 {
                            affected += 1;
                        }
                        let w = &mut self.wake[j][pp][q];
                        *w = w.hypot(deficit);
                    }
                }
                if affected > 0 && dx <= 15.0 * d {
                    let overlap = affected as f64 / (G * G) as f64;
                    self.add_turbulence(j, y_i, &offs, overlap * wat_base, dx);
                }
            }
        }
        self.finish(&u0, out);
    }

    /// Rotor-average speed of an isolated turbine in free-stream hub speed `ws` (the rotor
    /// grid under shear, as in the wake model), m/s.
    pub fn no_wake_rotor_speed_mps(&self, ws: f64) -> f64 {
        let d = self.rotor_diameter_m;
        let hh = self.hub_height_m;
        let offs = [-d / 4.0, 0.0, d / 4.0];
        let mut s3 = 0.0;
        for _ in 0..G {
            for o in offs {
                let u = ws * ((hh + o) / hh).powf(self.params.shear_exponent);
                s3 += u * u * u;
            }
        }
        (s3 / (G * G) as f64).cbrt()
    }

    /// Power of an isolated turbine in the same inflow (FLORIS `run_no_wake`), kW.
    pub fn no_wake_power_kw(&self, ws: f64) -> f64 {
        self.power_at(self.no_wake_rotor_speed_mps(ws))
    }

    /// Every turbine in the free stream (`[wake] model = "none"`): the same rotor averaging
    /// under shear as [`Self::evaluate`], no deficits.
    pub fn evaluate_free_stream(&self, ws: f64, out: &mut WakeResult) {
        let n = self.n();
        let (v, p) = if ws.is_nan() || ws <= 1e-6 {
            (0.0, 0.0)
        } else {
            let v = self.no_wake_rotor_speed_mps(ws);
            (v, self.power_at(v))
        };
        out.rotor_speed_mps.clear();
        out.rotor_speed_mps.resize(n, v);
        out.power_kw.clear();
        out.power_kw.resize(n, p);
    }
}

impl crate::config::WakeSpec {
    /// The wake model's parameters.
    pub fn params(&self) -> WakeParams {
        WakeParams {
            alpha: self.alpha,
            beta: self.beta,
            ka: self.ka,
            kb: self.kb,
            turbulence_intensity: self.turbulence_intensity,
            shear_exponent: self.shear_exponent,
            air_density_kg_m3: self.air_density_kg_m3,
            ..Default::default()
        }
    }
}

/// Air density the turbines' power tables are given for, kg/m3.
pub const TABLE_AIR_DENSITY_KG_M3: f64 = 1.225;

/// The factor on wind speed that corrects a power table for air density `rho_kg_m3`,
/// `(rho / 1.225)^(1/3)` (equal power at equal `rho * v^3`).
pub fn density_speed_factor(rho_kg_m3: f64) -> f64 {
    (rho_kg_m3 / TABLE_AIR_DENSITY_KG_M3).cbrt()
}
