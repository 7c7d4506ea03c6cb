//! Plant quantities that depend only on the weather, derived by the plant from the inputs'
//! weather once per scenario on the grid and shared by every supervisor's run: the PV chain's
//! available AC power (with POA irradiance and angle of incidence for the trace) and the wake
//! field's per-turbine speed factors at the configured cadence. (The weather is known ahead,
//! so nothing here depends on control.) [`SeriesStream`] follows a streamed input window step
//! for step, so a windowed run sees exactly the series of a run computed at once.

use super::pvwatts::{PvStream, PvSystem, PvWatts, PvWeather};
use super::solar::SolarFarm;
use super::turbine::PowerTable;
use super::wake::{WakeFarm, WakeResult};
use crate::config::{
    ArrayType, Scenario, SolarModelKind, SolarSpec, WakeModelKind, WakeUpdate, WindSpec,
};
use crate::error::Result;
use crate::solar::{Mount, Site};
use crate::window::Inputs;

/// The plant's weather-only series on a window of the grid: the run steps
/// `k0 .. k0 + len()`, aligned with the [`Inputs`] window they were derived from.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PlantSeries {
    /// Run step of the first element.
    pub k0: usize,
    /// The solar farm's availability (`None` without solar).
    pub pv: Option<PvSeries>,
    /// The wind farm's wake factors (`None` without wind).
    pub wake: Option<WakeSeries>,
    len: usize,
}

impl PlantSeries {
    /// The series of `sc` over the whole window `inputs` (one-off uses; runs stream them).
    pub fn build(sc: &Scenario, tables: &super::PlantTables, inputs: &Inputs) -> Result<Self> {
        let mut stream = SeriesStream::new(sc, tables)?;
        let mut out = stream.window();
        out.k0 = inputs.k0;
        stream.next = inputs.k0;
        stream.fill(inputs, &mut out);
        Ok(out)
    }

    /// [`Self::build`], reading the plant's tables.
    pub fn of(sc: &Scenario, inputs: &Inputs) -> Result<Self> {
        Self::build(sc, &super::PlantTables::read(sc)?, inputs)
    }

    /// Steps held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no step is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// One past the last run step held.
    pub fn end(&self) -> usize {
        self.k0 + self.len
    }

    /// Position of run step `k` in the window.
    #[inline]
    pub fn at(&self, k: usize) -> usize {
        debug_assert!(
            k >= self.k0 && k < self.end(),
            "step {k} outside the series"
        );
        k - self.k0
    }

    /// Drops the steps before run step `k0` (the window's new start, see [`Inputs::drop_before`]).
    pub fn drop_to(&mut self, k0: usize) {
        let d = k0.saturating_sub(self.k0).min(self.len);
        if d == 0 {
            return;
        }
        if let Some(pv) = self.pv.as_mut() {
            pv.drop_front(d);
        }
        if let Some(w) = self.wake.as_mut() {
            w.drop_front(d);
        }
        self.k0 += d;
        self.len -= d;
    }
}

/// The plant's weather-only series of a scenario, derived step by step from the input windows
/// as they are generated (every state — the wake cadence, its averaging window — moves forward
/// only).
pub struct SeriesStream {
    pv: Option<PvChain>,
    wake: Option<WakeStream>,
    next: usize,
}

impl SeriesStream {
    /// The stream of `sc`'s plant (the wake factors use the turbines' thrust table).
    pub fn new(sc: &Scenario, tables: &super::PlantTables) -> Result<Self> {
        let pv = sc.spec.solar.as_ref().map(PvChain::new);
        let wake = match &sc.spec.wind {
            Some(w) => Some(WakeStream::new(w, tables.power()?.clone(), sc.dt_s())),
            None => None,
        };
        Ok(SeriesStream { pv, wake, next: 0 })
    }

    /// An empty window for [`Self::fill`], at the stream's next step.
    pub fn window(&self) -> PlantSeries {
        PlantSeries {
            k0: self.next,
            pv: self.pv.as_ref().map(|_| PvSeries::default()),
            wake: self.wake.as_ref().map(|_| WakeSeries::default()),
            len: 0,
        }
    }

    /// Appends to `out` (which ends where the stream stands) the steps of `inputs` not derived
    /// yet: up to the window's end.
    pub fn fill(&mut self, inputs: &Inputs, out: &mut PlantSeries) {
        debug_assert_eq!(out.end(), self.next, "series and stream out of step");
        debug_assert!(
            self.next >= inputs.k0,
            "inputs dropped before they were derived"
        );
        if let (Some(chain), Some(pv)) = (self.pv.as_mut(), out.pv.as_mut()) {
            chain.extend(inputs, self.next, inputs.end(), pv);
        }
        if let (Some(stream), Some(wake)) = (self.wake.as_mut(), out.wake.as_mut())
            && self.next < inputs.end()
        {
            let (i0, i1) = (inputs.at(self.next), inputs.at(inputs.end() - 1) + 1);
            stream.extend(
                &inputs.wind_speed_mps[i0..i1],
                &inputs.wind_dir_deg[i0..i1],
                wake,
            );
        }
        out.len += inputs.end().saturating_sub(self.next);
        self.next = self.next.max(inputs.end());
    }
}

/// The solar farm's availability on the grid.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PvSeries {
    /// Available AC power, kW.
    pub available_kw: Vec<f64>,
    /// Plane-of-array irradiance, W/m2.
    pub poa_w_m2: Vec<f64>,
    /// Angle of incidence, deg (0 while the sun is down).
    pub aoi_deg: Vec<f64>,
}

/// Per-turbine rotor speed factors (rotor-average speed / free-stream hub speed) from the wake
/// evaluations, and which evaluation applies at each step.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WakeSeries {
    /// Factors of each evaluation, one per turbine.
    pub factors: Vec<Vec<f64>>,
    /// Index into `factors` for every step.
    pub index: Vec<u32>,
}

impl WakeSeries {
    /// The factors in force at the `i`-th step held.
    pub fn at(&self, i: usize) -> &[f64] {
        &self.factors[self.index[i] as usize]
    }

    /// Number of wake evaluations made.
    pub fn evaluations(&self) -> usize {
        self.factors.len()
    }
}

impl PvSeries {
    /// Drops the first `d` steps.
    pub fn drop_front(&mut self, d: usize) {
        self.available_kw.drain(..d);
        self.poa_w_m2.drain(..d);
        self.aoi_deg.drain(..d);
    }
}

impl WakeSeries {
    /// Drops the first `d` steps and the evaluations no remaining step refers to.
    pub fn drop_front(&mut self, d: usize) {
        self.index.drain(..d);
        let first = self
            .index
            .first()
            .map_or(self.factors.len().saturating_sub(1), |&i| i as usize);
        if first > 0 {
            self.factors.drain(..first);
            let shift = first as u32;
            self.index.iter_mut().for_each(|i| *i -= shift);
        }
    }
}

/// The PVWatts system of a scenario's solar farm.
pub fn pv_system(spec: &SolarSpec) -> PvSystem {
    let mount = match spec.array_type {
        ArrayType::FixedOpenRack | ArrayType::FixedRoofMount => Mount::Fixed {
            tilt_deg: spec.tilt_deg,
            azimuth_deg: spec.azimuth_deg,
        },
        ArrayType::SingleAxis | ArrayType::SingleAxisBacktracking => Mount::SingleAxis {
            axis_tilt_deg: spec.tilt_deg,
            axis_azimuth_deg: spec.azimuth_deg,
            max_rotation_deg: spec.rotation_limit_deg,
            backtrack: spec.array_type == ArrayType::SingleAxisBacktracking,
            gcr: spec.gcr,
        },
    };
    PvSystem {
        site: Site {
            latitude_deg: spec.latitude_deg,
            longitude_deg: spec.longitude_deg,
            elevation_m: spec.elevation_m,
        },
        capacity_dc_kw: spec.capacity_dc_kw,
        dc_ac_ratio: spec.dc_ac_ratio,
        inverter_efficiency_pct: spec.inverter_efficiency_pct,
        losses_pct: spec.losses_pct,
        mount,
        roof_mount: spec.array_type == ArrayType::FixedRoofMount,
        gcr: spec.gcr,
        module_type: spec.module_type,
        albedo: spec.albedo,
        pressure_mbar: spec.pressure_mbar,
    }
}

/// The solar farm's availability model, evaluated one step at a time.
pub enum PvChain {
    /// The PVWatts chain.
    Pvwatts(Box<PvStream>),
    /// The simple GHI-proportional model.
    Simple(SolarFarm),
}

impl PvChain {
    /// The chain of `spec`.
    pub fn new(spec: &SolarSpec) -> Self {
        match spec.model {
            SolarModelKind::Pvwatts => {
                PvChain::Pvwatts(Box::new(PvStream::new(PvWatts::new(pv_system(spec)))))
            }
            SolarModelKind::Simple => PvChain::Simple(SolarFarm::new(spec)),
        }
    }

    /// Appends the availability at the run steps `from..to` of the window `inputs` (with the
    /// window's per-row pressure where it has one). The PVWatts chain evaluates long spans in
    /// parallel chunks: a record depends only on its own time and weather (the sun track's knots
    /// sit on absolute time, the day cache is exact), so the chunks give the bits of one pass.
    pub fn extend(&mut self, inputs: &Inputs, from: usize, to: usize, out: &mut PvSeries) {
        self.extend_with(inputs, from, to, true, out);
    }

    /// [`Self::extend`], with the window's per-row pressure or (`pressure` false) without.
    fn extend_with(
        &mut self,
        inputs: &Inputs,
        from: usize,
        to: usize,
        pressure: bool,
        out: &mut PvSeries,
    ) {
        use rayon::prelude::*;
        /// Records per parallel chunk: large enough that a chunk's fresh sun knots (four) and
        /// its scheduling are noise against its ~1 ms of work (a daytime record takes ~0.4 µs).
        const CHUNK: usize = 4096;
        let record = |k: usize| {
            let i = inputs.at(k);
            (
                inputs.t0_unix_s + k as f64 * inputs.dt_s,
                pv_weather(inputs, i),
                inputs.pressure_mbar.get(i).copied().filter(|_| pressure),
            )
        };
        let n = to.saturating_sub(from);
        match self {
            PvChain::Pvwatts(stream) if n >= 2 * CHUNK => {
                // Written in place: each chunk fills its own slices of the three columns.
                let start = out.available_kw.len();
                out.available_kw.resize(start + n, 0.0);
                out.poa_w_m2.resize(start + n, 0.0);
                out.aoi_deg.resize(start + n, 0.0);
                out.available_kw[start..]
                    .par_chunks_mut(CHUNK)
                    .zip(out.poa_w_m2[start..].par_chunks_mut(CHUNK))
                    .zip(out.aoi_deg[start..].par_chunks_mut(CHUNK))
                    .enumerate()
                    .for_each(|(c, ((ac, poa), aoi))| {
                        let mut local = stream.clone();
                        let k0 = from + c * CHUNK;
                        for j in 0..ac.len() {
                            let (t, w, p) = record(k0 + j);
                            (ac[j], poa[j], aoi[j]) = local.available(t, &pv_weather_of(w, p));
                        }
                    });
            }
            _ => {
                for k in from..to {
                    let (t, w, p) = record(k);
                    self.push(t, w, p, out);
                }
            }
        }
    }

    /// Appends the availability at Unix time `t_unix_s` under the weather `w` (GHI, DNI, DHI,
    /// air temperature, wind at the array) and, when the weather has one, its pressure (mbar)
    /// to `out`.
    pub fn push(
        &mut self,
        t_unix_s: f64,
        w: [f64; 5],
        pressure_mbar: Option<f64>,
        out: &mut PvSeries,
    ) {
        let [ghi_w_m2, _, _, air_temp_c, _] = w;
        match self {
            PvChain::Pvwatts(pv) => {
                let (ac_kw, poa_w_m2, aoi_deg) =
                    pv.available(t_unix_s, &pv_weather_of(w, pressure_mbar));
                out.available_kw.push(ac_kw);
                out.poa_w_m2.push(poa_w_m2);
                out.aoi_deg.push(aoi_deg);
            }
            PvChain::Simple(farm) => {
                out.available_kw
                    .push(farm.available_kw(ghi_w_m2, air_temp_c));
                out.poa_w_m2.push(ghi_w_m2);
                out.aoi_deg.push(0.0);
            }
        }
    }
}

/// The solar farm's availability at every step of `inputs`, at the farm's own pressure (the
/// benchmark of the chain; runs evaluate it as their inputs stream, with a weather file's
/// per-row pressure where it has one).
pub fn pv_series(spec: &SolarSpec, inputs: &Inputs) -> PvSeries {
    let mut chain = PvChain::new(spec);
    let mut out = PvSeries::default();
    // The farm's own pressure: the window's per-row pressure is not used here.
    chain.extend_with(inputs, inputs.k0, inputs.end(), false, &mut out);
    out
}

/// The chain's weather record from the window's `[GHI, DNI, DHI, air temperature, array wind]`
/// and pressure (PVWatts reads no GHI).
fn pv_weather_of(w: [f64; 5], pressure_mbar: Option<f64>) -> PvWeather {
    let [_, dni, dhi, tdry_c, wspd_mps] = w;
    PvWeather {
        dni,
        dhi,
        tdry_c,
        wspd_mps,
        pressure_mbar,
    }
}

/// What the PV chain reads at window position `i`: GHI, DNI, DHI, air temperature, array wind.
fn pv_weather(inputs: &Inputs, i: usize) -> [f64; 5] {
    [
        inputs.ghi_w_m2[i],
        inputs.dni_w_m2[i],
        inputs.dhi_w_m2[i],
        inputs.air_temp_c[i],
        inputs.array_wind_mps[i],
    ]
}

/// A wake farm for a scenario's wind farm (its layout, or the default row).
pub fn wake_farm(spec: &WindSpec, table: PowerTable) -> WakeFarm {
    let n = spec.n_turbines;
    let (x, y) = if spec.layout_x_m.is_empty() {
        let d = 5.0 * spec.rotor_diameter_m;
        (vec![0.0; n], (0..n).map(|i| i as f64 * d).collect())
    } else {
        (spec.layout_x_m.clone(), spec.layout_y_m.clone())
    };
    WakeFarm::new(
        x,
        y,
        spec.rotor_diameter_m,
        spec.hub_height_m,
        table,
        spec.wake.params(),
    )
}

fn angle_diff(a: f64, b: f64) -> f64 {
    let d = (a - b).rem_euclid(360.0);
    d.min(360.0 - d)
}

/// The wake factors, one step at a time, evaluated at the scenario's cadence (the state the
/// cadence needs — last evaluated flow, the averaging window — is carried between steps, so a
/// stream of windows gives the same factors as one pass over the run).
pub struct WakeStream {
    farm: WakeFarm,
    res: WakeResult,
    nt: usize,
    model: WakeModelKind,
    update: WakeUpdate,
    window_steps: usize,
    speed_threshold_mps: f64,
    direction_threshold_deg: f64,
    k: usize,
    history: std::collections::VecDeque<(f64, f64)>,
    last: (f64, f64),
}

impl WakeStream {
    /// The stream of wind farm `spec` on a grid of `dt_s`.
    pub fn new(spec: &WindSpec, table: PowerTable, dt_s: f64) -> Self {
        let w = &spec.wake;
        WakeStream {
            farm: wake_farm(spec, table),
            res: WakeResult::default(),
            nt: spec.n_turbines,
            model: w.model,
            update: w.update,
            window_steps: ((w.window_s / dt_s).round() as usize).max(1),
            speed_threshold_mps: w.speed_threshold_mps,
            direction_threshold_deg: w.direction_threshold_deg,
            k: 0,
            history: std::collections::VecDeque::new(),
            last: (f64::NAN, f64::NAN),
        }
    }

    fn eval(&mut self, ws: f64, wd: f64, out: &mut WakeSeries) {
        out.factors
            .push(factors(&mut self.farm, &mut self.res, self.nt, ws, wd));
    }

    /// Appends the factors of the steps with free-stream speeds `ws` and directions `wd` to
    /// `out`: first the cadence decides which steps evaluate and with what flow (it depends on
    /// the flows only, not on the results), then those evaluations run in parallel chunks; each
    /// is a function of its flow alone, so the factors are the bits of [`Self::push`] step by
    /// step.
    pub fn extend(&mut self, ws: &[f64], wd: &[f64], out: &mut WakeSeries) {
        use rayon::prelude::*;
        /// Evaluations per parallel chunk (~12 µs each).
        const CHUNK: usize = 256;
        let mut flows: Vec<(f64, f64)> = Vec::new();
        let mut held = out.factors.len();
        for (&s, &d) in ws.iter().zip(wd) {
            match self.cadence(s, d) {
                Cadence::Evaluate(a, b) => {
                    flows.push((a, b));
                    held += 1;
                }
                Cadence::Free => {
                    out.factors
                        .push(vec![rotor_shear_factor(&self.farm); self.nt]);
                    held += 1;
                }
                Cadence::Hold => {}
            }
            // The free-stream entry is pushed at once; evaluations are appended below, in
            // order after it (it only happens at the first step, before any evaluation).
            out.index.push((held - 1) as u32);
        }
        if flows.len() < 2 * CHUNK {
            for (a, b) in flows {
                self.eval(a, b, out);
            }
            return;
        }
        let nt = self.nt;
        let farm = &self.farm;
        let parts: Vec<Vec<Vec<f64>>> = flows
            .par_chunks(CHUNK)
            .map(|c| {
                let (mut f, mut r) = (farm.clone(), WakeResult::default());
                c.iter()
                    .map(|&(a, b)| factors(&mut f, &mut r, nt, a, b))
                    .collect()
            })
            .collect();
        out.factors.extend(parts.into_iter().flatten());
    }

    /// What the cadence does at the next step (free-stream speed `ws`, direction `wd`).
    fn cadence(&mut self, ws: f64, wd: f64) -> Cadence {
        let k = self.k;
        self.k += 1;
        if self.model == WakeModelKind::None {
            // Free stream, with the same rotor averaging under shear as the wake model.
            return if k == 0 { Cadence::Free } else { Cadence::Hold };
        }
        match self.update {
            WakeUpdate::EveryStep => Cadence::Evaluate(ws, wd),
            WakeUpdate::Window => {
                let m = self.window_steps;
                self.history.push_back((ws, wd));
                if self.history.len() > m {
                    self.history.pop_front();
                }
                if k % m == 0 {
                    let len = self.history.len() as f64;
                    let mean_ws = self.history.iter().map(|h| h.0).sum::<f64>() / len;
                    let (s, c) = self.history.iter().fold((0.0, 0.0), |(s, c), h| {
                        (s + h.1.to_radians().sin(), c + h.1.to_radians().cos())
                    });
                    let mean_wd = s.atan2(c).to_degrees().rem_euclid(360.0);
                    Cadence::Evaluate(mean_ws, mean_wd)
                } else {
                    Cadence::Hold
                }
            }
            WakeUpdate::Threshold => {
                let (last_ws, last_wd) = self.last;
                if k == 0
                    || (ws - last_ws).abs() > self.speed_threshold_mps
                    || angle_diff(wd, last_wd) > self.direction_threshold_deg
                {
                    self.last = (ws, wd);
                    Cadence::Evaluate(ws, wd)
                } else {
                    Cadence::Hold
                }
            }
        }
    }

    /// Appends the factors of the next step (free-stream speed `ws`, direction `wd`) to `out`.
    pub fn push(&mut self, ws: f64, wd: f64, out: &mut WakeSeries) {
        match self.cadence(ws, wd) {
            Cadence::Evaluate(a, b) => self.eval(a, b, out),
            Cadence::Free => out
                .factors
                .push(vec![rotor_shear_factor(&self.farm); self.nt]),
            Cadence::Hold => {}
        }
        out.index.push((out.factors.len() - 1) as u32);
    }
}

/// What the wake cadence does at a step.
enum Cadence {
    /// Evaluate the wakes at this flow (speed, direction).
    Evaluate(f64, f64),
    /// The free-stream factors (no wake model; first step only).
    Free,
    /// Keep the factors in force.
    Hold,
}

/// The per-turbine speed factors of one evaluation at free-stream speed `ws`, direction `wd`.
fn factors(farm: &mut WakeFarm, res: &mut WakeResult, nt: usize, ws: f64, wd: f64) -> Vec<f64> {
    // The speeds only: the factors need no power lookup.
    farm.evaluate_speeds(ws, wd, res);
    if ws > 0.1 {
        res.rotor_speed_mps.iter().map(|v| v / ws).collect()
    } else {
        vec![rotor_shear_factor(farm); nt]
    }
}

/// Rotor-average speed over hub speed of an unwaked rotor under the shear profile.
fn rotor_shear_factor(farm: &WakeFarm) -> f64 {
    let d = farm.rotor_diameter_m;
    let hh = farm.hub_height_m;
    let mut s3 = 0.0;
    for o in [-d / 4.0, 0.0, d / 4.0] {
        s3 += 3.0 * ((hh + o) / hh).powf(3.0 * farm.params.shear_exponent);
    }
    (s3 / 9.0).cbrt()
}

/// The wind farm's available power at every step of the window `inputs` as the plant computes
/// it (wakes, filter excluded), kW, with the farm's power table (`None` without wind): what only
/// the oracle forecast may hand a planner.
pub fn wind_available_with(
    sc: &Scenario,
    table: Option<&PowerTable>,
    inputs: &Inputs,
    series: &PlantSeries,
) -> Vec<f64> {
    let (Some(w), Some(wake), Some(table)) = (&sc.spec.wind, &series.wake, table) else {
        return vec![0.0; inputs.len()];
    };
    let rating = super::wind::farm_rating_kw(w, table);
    let rho = super::wake::density_speed_factor(w.wake.air_density_kg_m3);
    (0..inputs.len())
        .map(|i| {
            let u = inputs.wind_speed_mps[i];
            let total: f64 = wake.at(i).iter().map(|f| table.power_kw(u * f * rho)).sum();
            total.min(rating)
        })
        .collect()
}
