//! A PVWatts-v8-class photovoltaic chain, parameterised as PVWatts is.
//!
//! Per weather record (instantaneous, as SSC treats minute-stamped data):
//! 1. sun position ([`crate::solar::position`]); the sun is up when its true elevation exceeds
//!    -0.8333 deg (SPA's sunrise criterion);
//! 2. orientation: fixed, or a one-axis tracker at its true-tracking rotation (limit `rotlim`,
//!    45 deg), backtracked on flat ground (array type 3) when `|cos R| < gcr`;
//! 3. plane-of-array irradiance by the Perez (1990) model from DNI and DHI, with ground reflection
//!    `albedo (DNI cos z + DHI) (1 - cos tilt)/2` (isotropic sky near the horizon, z > 87.5 deg);
//!    the beam is zeroed when `DNI cos z` exceeds the extraterrestrial horizontal irradiance;
//! 4. self-shading of regular rows (fixed open rack and trackers): the beam fraction shaded by the
//!    next row (non-backtracking trackers; fixed racks by Appelbaum & Bany's geometry), the sky
//!    diffuse blocked by neighbouring rows (view-factor integral, a function of tilt and gcr) and
//!    the reduced ground-reflected view (Deline's `F1, F2, F3` over the array's rows);
//! 5. transmission through the cover (De Soto 2006 with an anti-reflective coating; sky and ground
//!    diffuse at Brandemuehl & Beckman's equivalent angles) and De Soto's air-mass modifier;
//! 6. cell temperature by the NOCT model (NOCT 45 deg C, 49 roof mount; wind factor 0.51);
//! 7. DC power of the CEC six-parameter single-diode model at its maximum power point for the
//!    module of the chosen type, scaled to the DC rating, times `1 - losses`;
//! 8. AC power by the Sandia inverter model with PVWatts' settings (`Pdco = Paco / eta_nom`,
//!    `Pso = 0.4931 % Paco`, no voltage terms) and clipping at the AC rating.
//!
//! The equations are those of the cited papers as PVWatts v8 (NREL SSC `cmod_pvwattsv8`) combines
//! them; the tests compare this chain with PySAM's output for the SRRL day.
//!
//! The chain is held twice, with one set of types: `fast.rs` evaluates it (the default), and
//! `reference.rs` keeps the first version's numerics, step by step as the papers state them,
//! for the tests to check the fast chain against. This file holds the shared types and constants,
//! the construction of the chain and its public entry points, which dispatch to one or the other.

mod fast;
mod reference;

pub use fast::{cec_max_power, diffuse_transmittances, through_cover};
pub use reference::{air_mass_modifier, cec_max_power_golden, perez, through_cover_trig};

pub use crate::config::ModuleType;
use crate::solar::geometry::{Mount, Orientation};
use crate::solar::position::{Site, SunPosition, SunTrack, Topocentric, topocentric};
use fast::FastConsts;
use std::f64::consts::PI;

const DEG: f64 = PI / 180.0;

/// Parameters of a CEC single-diode module (reference conditions 1000 W/m2, 25 deg C).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CecModule {
    /// Area, m2.
    pub area_m2: f64,
    /// Maximum-power voltage, V.
    pub vmp: f64,
    /// Maximum-power current, A.
    pub imp: f64,
    /// Short-circuit current temperature coefficient, A/K.
    pub alpha_isc: f64,
    /// Modified ideality factor at reference, V.
    pub a_ref: f64,
    /// Light current at reference, A.
    pub il_ref: f64,
    /// Saturation current at reference, A.
    pub io_ref: f64,
    /// Series resistance, ohm.
    pub rs: f64,
    /// Shunt resistance at reference, ohm.
    pub rsh_ref: f64,
    /// Temperature-coefficient adjustment, %.
    pub adj: f64,
    /// Module efficiency used for the array geometry.
    pub stc_eff: f64,
}

impl ModuleType {
    /// PVWatts v8's representative module for the type (its CEC database parameters).
    pub fn module(self) -> CecModule {
        match self {
            // Canadian Solar CS1H-320MS.
            ModuleType::Standard => CecModule {
                area_m2: 1.6864,
                vmp: 35.8,
                imp: 9.01,
                alpha_isc: 0.004755,
                a_ref: 1.65916,
                il_ref: 9.51393,
                io_ref: 4.37813e-11,
                rs: 0.269953,
                rsh_ref: 654.059,
                adj: 5.79586,
                stc_eff: 0.19,
            },
            // SunPower SPR-E20-327.
            ModuleType::Premium => CecModule {
                area_m2: 1.6297,
                vmp: 54.7,
                imp: 5.98,
                alpha_isc: 0.0026,
                a_ref: 2.45326,
                il_ref: 6.4704,
                io_ref: 2.01784e-11,
                rs: 0.421231,
                rsh_ref: 261.723,
                adj: 9.56482,
                stc_eff: 0.21,
            },
            // First Solar FS-6435A.
            ModuleType::ThinFilm => CecModule {
                area_m2: 2.4751,
                vmp: 183.6,
                imp: 2.37,
                alpha_isc: 0.00102,
                a_ref: 7.97293,
                il_ref: 2.55475,
                io_ref: 2.69243e-12,
                rs: 4.60991,
                rsh_ref: 2476.95,
                adj: -2.49865,
                stc_eff: 0.18,
            },
        }
    }
}

/// A PVWatts system description.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PvSystem {
    /// Site.
    pub site: Site,
    /// DC rating, kW.
    pub capacity_dc_kw: f64,
    /// DC/AC ratio.
    pub dc_ac_ratio: f64,
    /// Nominal inverter efficiency, %.
    pub inverter_efficiency_pct: f64,
    /// DC system losses, %.
    pub losses_pct: f64,
    /// Mounting.
    pub mount: Mount,
    /// Roof mount (NOCT 49 deg C, no self-shading).
    pub roof_mount: bool,
    /// Ground coverage ratio.
    pub gcr: f64,
    /// Module type.
    pub module_type: ModuleType,
    /// Ground albedo.
    pub albedo: f64,
    /// Pressure used for refraction, mbar (PVWatts uses 1013.25 when the weather has none).
    pub pressure_mbar: f64,
}

/// One record's results.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PvRecord {
    /// Sun above the horizon.
    pub sun_up: bool,
    /// Sun position.
    pub sun: SunPosition,
    /// Orientation and angle of incidence.
    pub orientation: Orientation,
    /// Plane-of-array irradiance (beam + sky + ground, after self-shading), W/m2.
    pub poa_w_m2: f64,
    /// Transmitted POA (after the cover), W/m2.
    pub tpoa_w_m2: f64,
    /// Cell temperature, deg C.
    pub tcell_c: f64,
    /// DC power after losses, kW.
    pub dc_kw: f64,
    /// AC power, kW.
    pub ac_kw: f64,
    /// Self-shading factor of the beam (1 = none).
    pub ss_beam: f64,
    /// Self-shading factor of sky diffuse.
    pub ss_sky: f64,
    /// Self-shading factor of ground diffuse.
    pub ss_gnd: f64,
}

/// One record's weather, as the chain reads it (PVWatts runs in DNI + DHI mode: no GHI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PvWeather {
    /// Direct normal irradiance, W/m2.
    pub dni: f64,
    /// Diffuse horizontal irradiance, W/m2.
    pub dhi: f64,
    /// Air temperature, deg C.
    pub tdry_c: f64,
    /// Wind speed at the array, m/s.
    pub wspd_mps: f64,
    /// The record's pressure, mbar, when the weather has one.
    pub pressure_mbar: Option<f64>,
}

/// The chain evaluated along a stream of records at a fine step: the sun from a [`SunTrack`]
/// and the day of year cached per UTC day (the two per-record costs that depend on time only).
#[derive(Debug, Clone)]
pub struct PvStream {
    /// The chain.
    pub chain: PvWatts,
    track: SunTrack,
    /// UTC day (`floor(t / 86400)`), its day of year and extraterrestrial normal irradiance
    /// (W/m2); NaN before the first record.
    day: (f64, f64, f64),
}

impl PvStream {
    /// A stream of `chain`.
    pub fn new(chain: PvWatts) -> Self {
        PvStream {
            track: chain.sun_track(),
            chain,
            day: (f64::NAN, 0.0, 0.0),
        }
    }

    /// The available AC power (kW), POA irradiance (W/m2) and angle of incidence (deg, 0 while
    /// the sun is down) at Unix time `unix_s`: what a run keeps of [`Self::evaluate`], equal to
    /// it bit for bit, with night records and the surface azimuth skipped.
    pub fn available(&mut self, unix_s: f64, w: &PvWeather) -> (f64, f64, f64) {
        let topo = if self.chain.reference {
            self.track.at(unix_s)
        } else {
            match self.track.at_unless_night(unix_s) {
                Some(topo) => topo,
                None => return (0.0, 0.0, 0.0),
            }
        };
        let r = self.evaluate_as::<false>(unix_s, &topo, w);
        let aoi = if r.sun_up { r.orientation.aoi_deg } else { 0.0 };
        (r.ac_kw, r.poa_w_m2, aoi)
    }

    /// Evaluates the record at Unix time `unix_s`.
    pub fn evaluate(&mut self, unix_s: f64, w: &PvWeather) -> PvRecord {
        let topo = self.track.at(unix_s);
        self.evaluate_as::<true>(unix_s, &topo, w)
    }

    /// [`Self::evaluate`]; without `FULL`, the surface azimuth is left at 0.
    fn evaluate_as<const FULL: bool>(
        &mut self,
        unix_s: f64,
        topo: &Topocentric,
        w: &PvWeather,
    ) -> PvRecord {
        let day = (unix_s / 86_400.0).floor();
        if day != self.day.0 {
            let doy = day_of_year(unix_s);
            self.day = (day, doy, extraterrestrial_normal_w_m2(doy));
        }
        if self.chain.reference {
            self.chain.evaluate_reference(topo, self.day.1, w)
        } else {
            self.chain.evaluate_fast::<FULL>(topo, self.day.2, w)
        }
    }
}

/// The chain with its precomputed constants.
#[derive(Debug, Clone)]
pub struct PvWatts {
    sys: PvSystem,
    /// The site as SSC's irradiance processor takes it: a negative elevation is replaced by 0.
    site: Site,
    module: CecModule,
    nrows: f64,
    /// Fixed racks: rows two modules high; trackers one.
    row_height_modules: f64,
    module_length_m: f64,
    /// Sky-diffuse derate against surface tilt, 0.1 deg steps over 0..90.
    sky_table: std::sync::Arc<Vec<f64>>,
    /// The first version's numerics (golden-section maximum power, trigonometric Fresnel
    /// transmittance), kept as the reference the fast ones are checked against.
    reference: bool,
    fast: FastConsts,
}

/// The cover's optics, shared by both chains: refractive index and extinction times thickness
/// (`k l`) of the glass and of its anti-reflective coating.
const N_GLASS: f64 = 1.526;
const KL_GLASS: f64 = 4.0 * 0.002;
const N_ARC: f64 = 1.3;
const KL_ARC: f64 = 4.0 * 0.002 * 0.01;

/// Perez (1990) coefficients per sky-clearness bin, and the bins' upper bounds.
const PEREZ_F11: [f64; 8] = [
    -0.0083117, 0.1299457, 0.3296958, 0.5682053, 0.8730280, 1.1326077, 1.0601591, 0.6777470,
];
const PEREZ_F12: [f64; 8] = [
    0.5877285, 0.6825954, 0.4868735, 0.1874525, -0.3920403, -1.2367284, -1.5999137, -0.3272588,
];
const PEREZ_F13: [f64; 8] = [
    -0.0620636, -0.1513752, -0.2210958, -0.2951290, -0.3616149, -0.4118494, -0.3589221, -0.2504286,
];
const PEREZ_F21: [f64; 8] = [
    -0.0596012, -0.0189325, 0.0554140, 0.1088631, 0.2255647, 0.2877813, 0.2642124, 0.1561313,
];
const PEREZ_F22: [f64; 8] = [
    0.0721249, 0.0659650, -0.0639588, -0.1519229, -0.4620442, -0.8230357, -1.1272340, -1.3765031,
];
const PEREZ_F23: [f64; 8] = [
    -0.0220216, -0.0288748, -0.0260542, -0.0139754, 0.0012448, 0.0558651, 0.1310694, 0.2506212,
];
const PEREZ_EPS_BINS: [f64; 7] = [1.065, 1.23, 1.5, 1.95, 2.8, 4.5, 6.2];

impl PvWatts {
    /// The chain for `sys`, with its constant tables.
    pub fn new(sys: PvSystem) -> Self {
        let module = sys.module_type.module();
        // PVWatts' assumed layout: 300 W modules of aspect ratio 1.7, a square field of rows.
        let dc_w = sys.capacity_dc_kw * 1000.0;
        let n_modules = (dc_w / 300.0).ceil().max(1.0);
        let tracker = matches!(sys.mount, Mount::SingleAxis { .. });
        let row_height_modules = if tracker { 1.0 } else { 2.0 };
        let nrows = (n_modules / row_height_modules).sqrt().ceil();
        let area = 300.0 / module.stc_eff / 1000.0;
        let width = (area / 1.7).sqrt();
        let sky_table = fast::sky_table(sys.gcr);
        let site = Site {
            elevation_m: sys.site.elevation_m.max(0.0),
            ..sys.site
        };
        PvWatts {
            sys,
            site,
            module,
            nrows,
            row_height_modules,
            module_length_m: 1.7 * width,
            sky_table,
            reference: false,
            fast: FastConsts::new(&sys, &module),
        }
    }

    /// The chain with the first version's numerics (see [`through_cover_trig`] and
    /// [`cec_max_power_golden`]): the reference the fast chain is tested against.
    pub fn reference(sys: PvSystem) -> Self {
        let fast = PvWatts::new(sys);
        PvWatts {
            reference: true,
            sky_table: std::sync::Arc::new(
                (0..=900)
                    .map(|i| reference::sky_view_derate_trig(i as f64 / 10.0, sys.gcr))
                    .collect(),
            ),
            ..fast
        }
    }

    /// The system.
    pub fn system(&self) -> &PvSystem {
        &self.sys
    }

    /// AC rating, kW.
    pub fn capacity_ac_kw(&self) -> f64 {
        self.sys.capacity_dc_kw / self.sys.dc_ac_ratio
    }

    /// The sky-diffuse derate at surface tilt `tilt_deg`, linear between the table's steps.
    fn sky_derate(&self, tilt_deg: f64) -> f64 {
        let x = (tilt_deg.clamp(0.0, 90.0)) * 10.0;
        let i = (x.floor() as usize).min(899);
        let w = x - i as f64;
        self.sky_table[i] * (1.0 - w) + self.sky_table[i + 1] * w
    }

    /// Evaluates one instantaneous weather record.
    pub fn evaluate(
        &self,
        unix_s: f64,
        ghi: f64,
        dni: f64,
        dhi: f64,
        tdry_c: f64,
        wspd_mps: f64,
    ) -> PvRecord {
        let _ = ghi; // PVWatts runs in DNI + DHI mode: GHI is not used.
        let weather = PvWeather {
            dni,
            dhi,
            tdry_c,
            wspd_mps,
            pressure_mbar: None,
        };
        self.evaluate_at_pressure(unix_s, &weather)
    }

    /// [`Self::evaluate`] of the record `w`, with its own pressure, mbar, when it has one (else
    /// the system's `pressure_mbar`); either is used as SSC's irradiance processor uses a
    /// record's pressure ([`effective_pressure_mbar`]).
    pub fn evaluate_at_pressure(&self, unix_s: f64, w: &PvWeather) -> PvRecord {
        self.evaluate_sun(&topocentric(unix_s, &self.site), day_of_year(unix_s), w)
    }

    /// A sun track for this chain's site (the chain's own [`PvStream`] uses one).
    pub fn sun_track(&self) -> SunTrack {
        SunTrack::new(self.site)
    }

    /// Evaluates one record with the sun's unrefracted position `topo` and the UTC day of year
    /// `day_of_year` given (from a [`SunTrack`] and a per-day cache when a stream is evaluated
    /// at a fine step).
    pub fn evaluate_sun(&self, topo: &Topocentric, day_of_year: f64, w: &PvWeather) -> PvRecord {
        if self.reference {
            self.evaluate_reference(topo, day_of_year, w)
        } else {
            self.evaluate_fast::<true>(topo, extraterrestrial_normal_w_m2(day_of_year), w)
        }
    }
}

/// The pressure SSC's irradiance processor (PVWatts v8, `irrad::set_optional`) uses for the
/// refraction correction: a weather record's pressure only when it is above 800 mbar, else the
/// standard 1013.25 mbar. At high sites (the shipped PSM3 one, 2168 m, ~778 mbar) PVWatts thus
/// ignores the file's value; the chain here does the same so that it matches PVWatts.
pub fn effective_pressure_mbar(p: f64) -> f64 {
    if p > 800.0 { p } else { 1013.25 }
}

/// Extraterrestrial normal irradiance on UTC day of year `doy`, W/m2 (solar constant 1367,
/// Duffie & Beckman 1.4.1a).
fn extraterrestrial_normal_w_m2(doy: f64) -> f64 {
    1367.0 * (1.0 + 0.033 * (360.0 / 365.0 * doy * DEG).cos())
}

fn day_of_year(unix_s: f64) -> f64 {
    crate::time::day_of_year(unix_s)
}
