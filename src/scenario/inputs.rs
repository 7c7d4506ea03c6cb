//! Weather and demand on the simulation grid, built once per scenario and shared by every
//! supervisor's run (so all supervisors see bit-identical inputs).

use super::{DemandSpec, FileTimeFormat, Scenario, SolarInput, WindInput, parse_instant};
use crate::data::{
    self, COL_AIR_TEMP, COL_DHI, COL_DNI, COL_GHI, COL_POWER, COL_SIGNAL, TimeSeries,
};
use crate::error::{Error, Result};
#[cfg(test)]
use crate::interp::CubicSpline;
use crate::interp::interp_table;
use crate::rng::Rng;
pub use crate::window::Inputs;

/// Builds the inputs of `sc` for the whole run: reads files, generates seeded signals,
/// resamples onto the grid.
pub fn build_inputs(sc: &Scenario) -> Result<Inputs> {
    let mut stream = InputStream::new(sc)?;
    let mut x = stream.window();
    stream.fill(&mut x, sc.n_steps);
    Ok(x)
}

/// The inputs of a scenario generated step by step, so a long run can hold a window of them
/// (bounded memory) and still see exactly the values of a run that built them all at once:
/// every generator's state (random streams, file cursors, wake cadence) moves forward only.
pub struct InputStream {
    n: usize,
    dt_s: f64,
    t0_unix_s: f64,
    next: usize,
    wind: WindGen,
    weather: WeatherGen,
    demand: DemandGen,
    pv: Option<crate::plant::exogenous::PvChain>,
    wake: Option<crate::plant::exogenous::WakeStream>,
}

/// A file's samples, optionally repeated by whole days (`[inputs] repeat_daily`) without
/// materializing the copies: sample `j` of the repeated series is sample `i` of the file in
/// copy `c`, at the file's time plus `c` periods.
struct Samples {
    s: TimeSeries,
    /// The period, s, and how many leading samples the later copies skip (those that would
    /// not come after the previous copy's last sample).
    periodic: Option<(f64, usize)>,
}

impl Samples {
    fn new(s: TimeSeries, repeat_daily: bool) -> Self {
        const DAY: f64 = 86_400.0;
        let m = s.t_unix_s.len();
        let periodic = (repeat_daily && m > 0).then(|| {
            let (first, last) = (s.t_unix_s[0], s.t_unix_s[m - 1]);
            let span = last - first;
            // The whole days the file spans (a file from 00:00 to 24:00 spans one; its last
            // sample then coincides with the next copy's first, which is skipped).
            let period = (span / DAY - 1e-9).ceil().max(1.0) * DAY;
            let skip = s
                .t_unix_s
                .iter()
                .take_while(|&&t| t + period <= last)
                .count();
            (period, skip)
        });
        Samples { s, periodic }
    }

    fn len(&self) -> usize {
        match self.periodic {
            Some(_) => usize::MAX,
            None => self.s.t_unix_s.len(),
        }
    }

    /// (copy, file sample) of sample `j`.
    #[inline]
    fn locate(&self, j: usize) -> (usize, usize) {
        let m = self.s.t_unix_s.len();
        match self.periodic {
            Some((_, skip)) if j >= m => {
                let per = m - skip;
                let r = j - m;
                (1 + r / per, skip + r % per)
            }
            _ => (0, j),
        }
    }

    #[inline]
    fn t(&self, j: usize) -> f64 {
        let (c, i) = self.locate(j);
        match self.periodic {
            Some((period, _)) if c > 0 => self.s.t_unix_s[i] + c as f64 * period,
            _ => self.s.t_unix_s[i],
        }
    }

    /// Checks that the run `[t0, t1]` is covered with no gap over the limit (for a repeated
    /// file: every gap of the file and the one where a copy joins the next).
    fn check(&self, t0: f64, t1: f64, max_gap: Option<f64>) -> Result<()> {
        let s = &self.s;
        let Some((period, skip)) = self.periodic else {
            return s.check_window(t0, t1, max_gap);
        };
        let m = s.t_unix_s.len();
        let last = s.t_unix_s[m - 1];
        if t1 <= last {
            return s.check_window(t0, t1, max_gap);
        }
        s.check_window(t0, last, max_gap)?;
        s.check_window(s.t_unix_s[0], last, max_gap)?;
        let limit = max_gap.unwrap_or_else(|| (10.0 * s.median_step_s()).max(60.0));
        let wrap = s.t_unix_s[skip] + period - last;
        if wrap > limit + 5e-7 {
            return Err(Error::new(
                crate::error::ErrorKind::Gap,
                format!(
                    "gap of {wrap} s where the repeated day joins the next (after line {}) exceeds the limit of {limit} s",
                    s.lines[m - 1]
                ),
            )
            .in_file(&s.path)
            .at_line(s.lines[m - 1])
            .with_field(s.time_name.clone()));
        }
        Ok(())
    }

    fn column(&self, name: &str) -> Result<usize> {
        self.s.get(name)?;
        Ok(self
            .s
            .columns
            .iter()
            .position(|(n, _)| n == name)
            .expect("checked by get"))
    }
}

/// A resampled file column: linear in time; angles along the shorter arc.
struct FileColumns {
    samples: Samples,
    cursor: crate::interp::Cursor,
}

impl FileColumns {
    /// Moves to Unix time `t`; the sample pair and weight for [`Self::value`].
    #[inline]
    fn seek(&mut self, t: f64) -> Option<(usize, f64)> {
        let samples = &self.samples;
        self.cursor.seek(samples.len(), |j| samples.t(j), t)
    }

    /// Column `ys` (one value per file sample) at the pair `at` from [`Self::seek`].
    #[inline]
    fn value(&self, ys: &[f64], at: Option<(usize, f64)>) -> f64 {
        match at {
            None => ys[0],
            Some((j, w)) => {
                let (a, b) = (self.samples.locate(j).1, self.samples.locate(j + 1).1);
                ys[a] + (ys[b] - ys[a]) * w
            }
        }
    }

    /// Direction at `at`: `unwrapped` (the file's directions unwrapped along the file) within a
    /// copy; the shorter arc between the raw values where one copy joins the next.
    #[inline]
    fn angle(&self, raw: &[f64], unwrapped: &[f64], at: Option<(usize, f64)>) -> f64 {
        match at {
            None => unwrapped[0].rem_euclid(360.0),
            Some((j, w)) => {
                let ((ca, a), (cb, b)) = (self.samples.locate(j), self.samples.locate(j + 1));
                if ca == cb {
                    (unwrapped[a] + (unwrapped[b] - unwrapped[a]) * w).rem_euclid(360.0)
                } else {
                    let mut d = (raw[b] - raw[a]).rem_euclid(360.0);
                    if d > 180.0 {
                        d -= 360.0;
                    }
                    (raw[a] + d * w).rem_euclid(360.0)
                }
            }
        }
    }
}

enum WindGen {
    Constant(f64, f64),
    Synthetic(Box<SyntheticWind>, f64),
    File {
        f: FileColumns,
        speed: usize,
        dir: usize,
        unwrapped: Vec<f64>,
    },
}

enum WeatherGen {
    Constant([f64; 5]),
    File {
        f: FileColumns,
        cols: [usize; 4],
        array_wind: Option<usize>,
        pressure: Option<usize>,
    },
}

enum DemandMap {
    Rega { base_kw: f64, band_kw: f64 },
    Scale(f64),
}

enum DemandGen {
    Constant(f64),
    Step(f64, f64, f64),
    Ramp(f64, f64, f64, f64),
    Rega {
        g: RegaGen,
        pair: ((f64, f64), (f64, f64)),
        j: usize,
        total: usize,
        profile: (Vec<f64>, Vec<f64>),
        base_kw: f64,
        band_kw: f64,
    },
    File {
        f: FileColumns,
        col: usize,
        map: DemandMap,
    },
}

impl InputStream {
    /// Reads the files of `sc`, checks they cover the run, seeds the generators.
    pub fn new(sc: &Scenario) -> Result<Self> {
        Self::with_tables(sc, &crate::plant::PlantTables::read(sc)?)
    }

    /// [`InputStream::new`] with the plant's tables already read (the wake factors use the
    /// turbines' thrust table).
    pub fn with_tables(sc: &Scenario, tables: &crate::plant::PlantTables) -> Result<Self> {
        let n = sc.n_steps;
        let dt = sc.dt_s();
        let t0 = sc.t0_unix_s;
        let t_last = t0 + (n.saturating_sub(1)) as f64 * dt;
        let seed = sc.spec.time.seed;
        let max_gap = sc.spec.inputs.max_gap_s;
        let repeat = sc.spec.inputs.repeat_daily;
        let locate = |e: Error| super::locate(e, &sc.text, &sc.path);
        let file = |s: TimeSeries| -> Result<FileColumns> {
            let samples = Samples::new(s, repeat);
            samples.check(t0, t_last, max_gap)?;
            Ok(FileColumns {
                samples,
                cursor: Default::default(),
            })
        };
        let wind_file = |s: TimeSeries| -> Result<WindGen> {
            let f = file(s)?;
            let speed = f.samples.column(data::COL_WIND_SPEED)?;
            let dir = f.samples.column(data::COL_WIND_DIR)?;
            let unwrapped = crate::interp::unwrap_deg(&f.samples.s.columns[dir].1);
            Ok(WindGen::File {
                f,
                speed,
                dir,
                unwrapped,
            })
        };
        let wind = match &sc.spec.inputs.wind {
            None => WindGen::Constant(0.0, 270.0),
            Some(WindInput::Constant {
                speed_mps,
                direction_deg,
            }) => WindGen::Constant(*speed_mps, *direction_deg),
            Some(WindInput::Synthetic {
                mean_mps,
                perturbation_mps,
                perturbation_period_s,
                jitter_fraction,
                sample_period_s,
                direction_deg,
            }) => {
                let rng = Rng::substream(seed, "wind.synthetic");
                let w = SyntheticWind::new(
                    rng,
                    *mean_mps,
                    *perturbation_mps,
                    *perturbation_period_s,
                    *jitter_fraction,
                    *sample_period_s,
                    n as f64 * dt,
                );
                WindGen::Synthetic(Box::new(w), *direction_deg)
            }
            Some(WindInput::HyconCsv { path, anchor_utc }) => {
                let mut s = data::read_wind_hycon(&sc.resolve(path))?;
                anchor(
                    &mut s,
                    anchor_utc.as_deref(),
                    "inputs.wind.hycon_csv.anchor_utc",
                )
                .map_err(locate)?;
                wind_file(s)?
            }
            Some(WindInput::WhocCsv { path, anchor_utc }) => {
                let a = match anchor_utc {
                    Some(a) => {
                        parse_instant("inputs.wind.whoc_csv.anchor_utc", a).map_err(locate)?
                    }
                    None => t0,
                };
                wind_file(data::read_wind_whoc(&sc.resolve(path), a)?)?
            }
        };

        // A weather file: moved to its anchor, then resampled as the run goes.
        let solar_file =
            |mut s: TimeSeries, anchor_utc: &Option<String>, field: &str| -> Result<WeatherGen> {
                anchor(&mut s, anchor_utc.as_deref(), field).map_err(locate)?;
                let f = file(s)?;
                let cols = [
                    f.samples.column(COL_GHI)?,
                    f.samples.column(COL_DNI)?,
                    f.samples.column(COL_DHI)?,
                    f.samples.column(COL_AIR_TEMP)?,
                ];
                // Without a wind column the array sees 1 m/s (documented default of the cell
                // temperature).
                let array_wind = if f.samples.s.has(data::COL_ARRAY_WIND) {
                    Some(f.samples.column(data::COL_ARRAY_WIND)?)
                } else {
                    None
                };
                // A per-row pressure, where the file has one, feeds the PV chain's sun position.
                let pressure = if f.samples.s.has(data::COL_PRESSURE) {
                    Some(f.samples.column(data::COL_PRESSURE)?)
                } else {
                    None
                };
                Ok(WeatherGen::File {
                    f,
                    cols,
                    array_wind,
                    pressure,
                })
            };
        let weather = match &sc.spec.inputs.solar {
            None => WeatherGen::Constant([0.0, 0.0, 0.0, 20.0, 1.0]),
            Some(SolarInput::Constant {
                ghi_w_m2,
                dni_w_m2,
                dhi_w_m2,
                air_temp_c,
                wind_speed_mps,
            }) => WeatherGen::Constant([
                *ghi_w_m2,
                *dni_w_m2,
                *dhi_w_m2,
                *air_temp_c,
                *wind_speed_mps,
            ]),
            Some(SolarInput::Srrl {
                path,
                utc_offset_override_h,
                anchor_utc,
            }) => {
                let s = data::read_weather_csv(
                    &sc.resolve(path),
                    &data::WeatherColumns::srrl(),
                    *utc_offset_override_h,
                )?;
                solar_file(s, anchor_utc, "inputs.solar.srrl.anchor_utc")?
            }
            Some(SolarInput::Psm3 {
                path,
                utc_offset_override_h,
                anchor_utc,
            }) => {
                let (s, _) = data::read_psm3(&sc.resolve(path), *utc_offset_override_h)?;
                solar_file(s, anchor_utc, "inputs.solar.psm3.anchor_utc")?
            }
            Some(SolarInput::WeatherCsv {
                path,
                time_column,
                ghi_column,
                dni_column,
                dhi_column,
                air_temp_column,
                wind_speed_column,
                pressure_column,
                utc_offset_override_h,
                anchor_utc,
            }) => {
                let cols = data::WeatherColumns {
                    time: time_column.clone(),
                    by_substring: false,
                    ghi: ghi_column.clone(),
                    dni: dni_column.clone(),
                    dhi: dhi_column.clone(),
                    air_temp: air_temp_column.clone(),
                    wind: wind_speed_column.clone(),
                    pressure: pressure_column.clone(),
                };
                let s = data::read_weather_csv(&sc.resolve(path), &cols, *utc_offset_override_h)?;
                solar_file(s, anchor_utc, "inputs.solar.weather_csv.anchor_utc")?
            }
        };

        let demand = demand_gen(sc, t0, t_last, max_gap)?;

        let pv = sc
            .spec
            .solar
            .as_ref()
            .map(crate::plant::exogenous::PvChain::new);
        let wake = match &sc.spec.wind {
            Some(w) => Some(crate::plant::exogenous::WakeStream::new(
                w,
                tables.power()?.clone(),
                dt,
            )),
            None => None,
        };
        Ok(InputStream {
            n,
            dt_s: dt,
            t0_unix_s: t0,
            next: 0,
            wind,
            weather,
            demand,
            pv,
            wake,
        })
    }

    /// An empty window for [`Self::fill`], at the stream's next step.
    pub fn window(&self) -> Inputs {
        let mut x = Inputs::empty(self.n, self.dt_s, self.t0_unix_s);
        x.k0 = self.next;
        x.pv = self.pv.as_ref().map(|_| Default::default());
        x.wake = self.wake.as_ref().map(|_| Default::default());
        x
    }

    /// Steps generated so far.
    pub fn generated(&self) -> usize {
        self.next
    }

    /// Appends the steps up to (not including) run step `upto` (at most the run's end) to `x`,
    /// which must end where the stream stands.
    pub fn fill(&mut self, x: &mut Inputs, upto: usize) {
        debug_assert_eq!(x.end(), self.next, "window and stream out of step");
        let upto = upto.min(self.n);
        let (dt, t0) = (self.dt_s, self.t0_unix_s);
        for k in self.next..upto {
            let t = k as f64 * dt;
            let t_unix = t0 + k as f64 * dt;
            let (ws, wd) = match &mut self.wind {
                WindGen::Constant(s, d) => (*s, *d),
                WindGen::Synthetic(w, d) => (w.at(t).max(0.0), *d),
                WindGen::File {
                    f,
                    speed,
                    dir,
                    unwrapped,
                } => {
                    let at = f.seek(t_unix);
                    let cols = &f.samples.s.columns;
                    (
                        f.value(&cols[*speed].1, at),
                        f.angle(&cols[*dir].1, unwrapped, at),
                    )
                }
            };
            let (w, pressure) = match &mut self.weather {
                WeatherGen::Constant(c) => (*c, None),
                WeatherGen::File {
                    f,
                    cols,
                    array_wind,
                    pressure,
                } => {
                    let at = f.seek(t_unix);
                    let c = &f.samples.s.columns;
                    (
                        [
                            f.value(&c[cols[0]].1, at),
                            f.value(&c[cols[1]].1, at),
                            f.value(&c[cols[2]].1, at),
                            f.value(&c[cols[3]].1, at),
                            array_wind.map_or(1.0, |a| f.value(&c[a].1, at)),
                        ],
                        pressure.map(|p| f.value(&c[p].1, at)),
                    )
                }
            };
            let d = self.demand.next(t, t_unix);
            x.wind_speed_mps.push(ws);
            x.wind_dir_deg.push(wd);
            x.ghi_w_m2.push(w[0]);
            x.dni_w_m2.push(w[1]);
            x.dhi_w_m2.push(w[2]);
            x.air_temp_c.push(w[3]);
            x.array_wind_mps.push(w[4]);
            x.demand_kw.push(d);
            if let (Some(chain), Some(out)) = (self.pv.as_ref(), x.pv.as_mut()) {
                chain.push(t_unix, w, pressure, out);
            }
            if let (Some(wake), Some(out)) = (self.wake.as_mut(), x.wake.as_mut()) {
                wake.push(ws, wd, out);
            }
        }
        self.next = self.next.max(upto);
    }
}

fn anchor(s: &mut TimeSeries, anchor_utc: Option<&str>, field: &str) -> Result<()> {
    if let Some(a) = anchor_utc {
        let at = parse_instant(field, a)?;
        let shift = at - s.t_unix_s[0];
        for t in s.t_unix_s.iter_mut() {
            *t += shift;
        }
    }
    Ok(())
}

/// The paper's synthetic wind, all at once (the reference [`SyntheticWind`] streams): the mean perturbed every `period` by U(-a, a) (knots, linearly
/// joined), sampled every `sample` s with relative jitter U(-j, j), and a natural cubic spline
/// through the samples, to be evaluated on the grid and clamped at 0. (The spline is global, so
/// a streamed run keeps its knots: one per sample period, not per step.)
#[cfg(test)]
fn synthetic_wind(
    rng: &mut Rng,
    mean: f64,
    a: f64,
    period: f64,
    j: f64,
    sample: f64,
    duration: f64,
) -> CubicSpline {
    // Knots and samples extend one spacing beyond both ends so the spline has no end effects
    // inside the run.
    let n_knots = count(duration / period) + 3;
    let knot_t: Vec<f64> = (0..n_knots).map(|i| (i as f64 - 1.0) * period).collect();
    let knot_v: Vec<f64> = (0..n_knots).map(|_| mean + rng.uniform_in(-a, a)).collect();
    let n_samp = count(duration / sample) + 3;
    let st: Vec<f64> = (0..n_samp).map(|i| (i as f64 - 1.0) * sample).collect();
    let sv: Vec<f64> = st
        .iter()
        .map(|&t| {
            let level = interp_table(&knot_t, &knot_v, t, knot_v[0], knot_v[n_knots - 1]);
            level * (1.0 + rng.uniform_in(-j, j))
        })
        .collect();
    CubicSpline::natural(&st, &sv)
}

/// The paper's synthetic wind, streamed: the mean perturbed every `period` by U(-a, a) (knots,
/// linearly joined), sampled every `sample` s with relative jitter U(-j, j), and a natural
/// cubic spline through the samples (knots and samples extend one spacing beyond both ends so
/// the spline has no end effects inside the run). The spline's second derivatives are solved
/// in blocks of [`Self::BLOCK`] samples, each with [`Self::OVERLAP`] samples either side —
/// the influence of a sample decays by 2 - sqrt(3) per sample, so the overlap's truncation is
/// below 1e-36 relative — and a run of at most one block is the global spline exactly. Memory
/// is a few blocks whatever the run's length; values are the same however the run is windowed.
struct SyntheticWind {
    mean: f64,
    a: f64,
    period: f64,
    jitter: f64,
    sample: f64,
    n_knots: usize,
    n_samp: usize,
    knot_rng: Rng,
    jit_rng: Rng,
    /// Knot values drawn so far, from index `knot_off`; the first one kept for the left end.
    knots: std::collections::VecDeque<f64>,
    knot_off: usize,
    first_knot: f64,
    /// First knot index with a time after the last level asked for.
    knot_cursor: usize,
    /// Sample values from index `y_off`.
    ys: std::collections::VecDeque<f64>,
    y_off: usize,
    /// Second derivatives from index `m_off`.
    m: std::collections::VecDeque<f64>,
    m_off: usize,
    /// First sample index with a time after the last time asked for.
    cursor: usize,
}

impl SyntheticWind {
    /// Samples per solved block.
    const BLOCK: usize = 4096;
    /// Samples either side of a block in its solve.
    const OVERLAP: usize = 64;

    #[allow(clippy::too_many_arguments)]
    fn new(
        rng: Rng,
        mean: f64,
        a: f64,
        period: f64,
        jitter: f64,
        sample: f64,
        duration: f64,
    ) -> Self {
        let n_knots = count(duration / period) + 3;
        let n_samp = count(duration / sample) + 3;
        // The knots take the stream's first n_knots draws, the jitters the ones after.
        let mut jit_rng = rng.clone();
        for _ in 0..n_knots {
            jit_rng.uniform();
        }
        let mut w = SyntheticWind {
            mean,
            a,
            period,
            jitter,
            sample,
            n_knots,
            n_samp,
            knot_rng: rng,
            jit_rng,
            knots: Default::default(),
            knot_off: 0,
            first_knot: 0.0,
            knot_cursor: 0,
            ys: Default::default(),
            y_off: 0,
            m: Default::default(),
            m_off: 0,
            cursor: 0,
        };
        w.draw_knot();
        w.first_knot = w.knots[0];
        w
    }

    fn knot_t(&self, k: usize) -> f64 {
        (k as f64 - 1.0) * self.period
    }

    fn sample_t(&self, i: usize) -> f64 {
        (i as f64 - 1.0) * self.sample
    }

    fn draw_knot(&mut self) {
        let v = self.mean + self.knot_rng.uniform_in(-self.a, self.a);
        self.knots.push_back(v);
    }

    fn knot(&mut self, k: usize) -> f64 {
        while self.knot_off + self.knots.len() <= k {
            self.draw_knot();
        }
        self.knots[k - self.knot_off]
    }

    /// The perturbed level at `t` (increasing between calls), as `interp_table` over the knots
    /// with the end values outside them.
    fn level(&mut self, t: f64) -> f64 {
        let n = self.n_knots;
        if t < self.knot_t(0) {
            return self.first_knot;
        }
        if t > self.knot_t(n - 1) {
            return self.knot(n - 1);
        }
        while self.knot_cursor < n && self.knot_t(self.knot_cursor) <= t {
            self.knot_cursor += 1;
        }
        let i = self.knot_cursor;
        if i == 0 {
            return self.first_knot;
        }
        if i >= n {
            return self.knot(n - 1);
        }
        let (x0, x1) = (self.knot_t(i - 1), self.knot_t(i));
        let (y0, y1) = (self.knot(i - 1), self.knot(i));
        // Knots before the pair in use are not needed again.
        while self.knot_off + 1 < i && self.knots.len() > 2 {
            self.knots.pop_front();
            self.knot_off += 1;
        }
        y0 + (y1 - y0) * (t - x0) / (x1 - x0)
    }

    /// Generates sample values up to index `upto` (exclusive).
    fn fill_samples(&mut self, upto: usize) {
        while self.y_off + self.ys.len() < upto.min(self.n_samp) {
            let i = self.y_off + self.ys.len();
            let t = self.sample_t(i);
            let level = self.level(t);
            let v = level * (1.0 + self.jit_rng.uniform_in(-self.jitter, self.jitter));
            self.ys.push_back(v);
        }
    }

    /// Solves the second derivatives of the next block.
    fn solve_next_block(&mut self) {
        let c0 = self.m_off + self.m.len();
        let c1 = (c0 + Self::BLOCK).min(self.n_samp);
        let lo = c0.saturating_sub(Self::OVERLAP);
        let hi = (c1 + Self::OVERLAP).min(self.n_samp);
        self.fill_samples(hi);
        let xs: Vec<f64> = (lo..hi).map(|i| self.sample_t(i)).collect();
        let ys: Vec<f64> = (lo..hi).map(|i| self.ys[i - self.y_off]).collect();
        let m = crate::interp::natural_second_derivatives(&xs, &ys);
        self.m.extend(&m[c0 - lo..c1 - lo]);
    }

    /// The spline at `t` (increasing between calls).
    fn at(&mut self, t: f64) -> f64 {
        let n = self.n_samp;
        if t <= self.sample_t(0) {
            // Only before the first sample (t < 0), before anything was let go.
            self.fill_samples(1);
            return self.ys[0];
        }
        if t >= self.sample_t(n - 1) {
            self.fill_samples(n);
            return self.ys[n - 1 - self.y_off];
        }
        while self.cursor < n && self.sample_t(self.cursor) <= t {
            self.cursor += 1;
        }
        let i = self.cursor.clamp(1, n - 1);
        while self.m_off + self.m.len() <= i {
            self.solve_next_block();
        }
        self.fill_samples(i + 1);
        // What is before the pair in use (and before the next block's overlap) is let go.
        let keep_y = (i - 1).min((self.m_off + self.m.len()).saturating_sub(Self::OVERLAP));
        while self.y_off < keep_y && self.ys.len() > 2 * Self::BLOCK {
            self.ys.pop_front();
            self.y_off += 1;
        }
        while self.m_off + 1 < i && self.m.len() > 2 * Self::BLOCK {
            self.m.pop_front();
            self.m_off += 1;
        }
        crate::interp::spline_piece(
            (self.sample_t(i - 1), self.sample_t(i)),
            (self.ys[i - 1 - self.y_off], self.ys[i - self.y_off]),
            (self.m[i - 1 - self.m_off], self.m[i - self.m_off]),
            t,
        )
    }
}

/// REG-A-like regulation signal in [-1, 1] at 2-s resolution over `[0, duration_s]`.
///
/// Real REG-A is an AGC signal: it holds a target for minutes and slews toward the next at a
/// limited rate, and over a day it need not integrate to zero. So: targets drawn around `bias`
/// (spread 0.6, clipped), each held U(hold) s; the signal approaches its target with a 20-s
/// time constant, slewing at most `2 / full_swing_s` per second; a small AR(1) texture
/// (sigma 0.02, 30 s) is added; the result is clipped to [-1, 1].
#[cfg(test)]
pub fn rega_like(
    rng: &mut Rng,
    duration_s: f64,
    bias: f64,
    hold: [f64; 2],
    full_swing_s: f64,
) -> Vec<(f64, f64)> {
    let n = count(duration_s / REGA_STEP_S) + 2;
    let mut g = RegaGen::new(rng.clone(), bias, hold, full_swing_s);
    (0..n).map(|_| g.next_sample()).collect()
}

/// A sample count `ceil(x)` from declared (bounded) durations and periods.
fn count(x: f64) -> usize {
    crate::num::floor_index(x.ceil(), crate::scenario::MAX_STEPS)
}

/// Internal step of the REG-A-like signal, s.
const REGA_STEP_S: f64 = 2.0;

/// The REG-A-like signal, one 2-s sample at a time (so a year-long demand needs no 2-s array).
struct RegaGen {
    rng: Rng,
    bias: f64,
    hold: [f64; 2],
    max_slew: f64,
    k_track: f64,
    phi: f64,
    tex_sigma: f64,
    i: usize,
    s: f64,
    target: f64,
    next_switch: f64,
    texture: f64,
}

impl RegaGen {
    fn new(rng: Rng, bias: f64, hold: [f64; 2], full_swing_s: f64) -> Self {
        let step = REGA_STEP_S;
        let phi = (-step / 30.0f64).exp();
        RegaGen {
            rng,
            bias,
            hold,
            max_slew: 2.0 / full_swing_s * step,
            k_track: 1.0 - (-step / 20.0f64).exp(),
            phi,
            tex_sigma: 0.02 * (1.0 - phi * phi).sqrt(),
            i: 0,
            s: bias,
            target: bias,
            next_switch: 0.0,
            texture: 0.0,
        }
    }

    fn next_sample(&mut self) -> (f64, f64) {
        let t = self.i as f64 * REGA_STEP_S;
        if t >= self.next_switch {
            self.target = (self.bias + 0.6 * self.rng.normal()).clamp(-1.0, 1.0);
            self.next_switch = t + self
                .rng
                .uniform_in(self.hold[0], self.hold[1].max(self.hold[0] + 1e-9));
        }
        self.s += (self.k_track * (self.target - self.s)).clamp(-self.max_slew, self.max_slew);
        self.texture = self.phi * self.texture + self.tex_sigma * self.rng.normal();
        self.i += 1;
        (t, (self.s + self.texture).clamp(-1.0, 1.0))
    }
}

impl DemandGen {
    /// The demand at `t` s after start (Unix `t_unix`), steps taken in order.
    #[inline]
    fn next(&mut self, t: f64, t_unix: f64) -> f64 {
        match self {
            DemandGen::Constant(p) => *p,
            DemandGen::Step(before, after, at) => {
                if t < *at {
                    *before
                } else {
                    *after
                }
            }
            DemandGen::Ramp(from, to, start, end) => {
                let w = ((t - *start) / (*end - *start)).clamp(0.0, 1.0);
                *from + (*to - *from) * w
            }
            DemandGen::Rega {
                g,
                pair,
                j,
                total,
                profile,
                base_kw,
                band_kw,
            } => {
                // The 2-s signal linearly interpolated as resample_linear would: the last
                // sample pair at or before t, never past the signal's end.
                while *j + 2 < *total && pair.1.0 <= t {
                    pair.0 = pair.1;
                    pair.1 = g.next_sample();
                    *j += 1;
                }
                let (a, b) = *pair;
                let w = ((t - a.0) / (b.0 - a.0)).clamp(0.0, 1.0);
                let sig = a.1 + (b.1 - a.1) * w;
                let (pt, pv) = profile;
                let base = if pt.is_empty() {
                    *base_kw
                } else {
                    interp_table(pt, pv, t, pv[0], pv[pv.len() - 1])
                };
                (base + *band_kw * sig).max(0.0)
            }
            DemandGen::File { f, col, map } => {
                let at = f.seek(t_unix);
                let x = f.value(&f.samples.s.columns[*col].1, at);
                match map {
                    DemandMap::Rega { base_kw, band_kw } => (*base_kw + *band_kw * x).max(0.0),
                    DemandMap::Scale(s) => x * *s,
                }
            }
        }
    }
}

fn demand_gen(sc: &Scenario, t0: f64, t_last: f64, max_gap: Option<f64>) -> Result<DemandGen> {
    // Demand files are not repeated with the weather.
    let file = |s: TimeSeries| -> Result<FileColumns> {
        s.check_window(t0, t_last, max_gap)?;
        Ok(FileColumns {
            samples: Samples::new(s, false),
            cursor: Default::default(),
        })
    };
    let duration = sc.spec.time.duration_s;
    let locate = |e: Error| super::locate(e, &sc.text, &sc.path);
    Ok(match &sc.spec.demand {
        DemandSpec::Constant { power_kw } => DemandGen::Constant(*power_kw),
        DemandSpec::Step {
            before_kw,
            after_kw,
            at_s,
        } => DemandGen::Step(*before_kw, *after_kw, *at_s),
        DemandSpec::Ramp {
            from_kw,
            to_kw,
            start_s,
            end_s,
        } => DemandGen::Ramp(*from_kw, *to_kw, *start_s, *end_s),
        DemandSpec::Rega {
            base_kw,
            band_kw,
            base_profile_kw,
            bias,
            hold_s,
            full_swing_s,
            seed_offset,
        } => {
            let mut rng =
                Rng::substream(sc.spec.time.seed.wrapping_add(*seed_offset), "demand.rega");
            let b = match bias {
                Some(b) => *b,
                None => rng.uniform_in(-0.25, 0.25),
            };
            let total = count(duration / REGA_STEP_S) + 2;
            let mut g = RegaGen::new(rng, b, *hold_s, *full_swing_s);
            let pair = (g.next_sample(), g.next_sample());
            DemandGen::Rega {
                g,
                pair,
                j: 0,
                total,
                profile: (
                    base_profile_kw.iter().map(|p| p[0]).collect(),
                    base_profile_kw.iter().map(|p| p[1]).collect(),
                ),
                base_kw: *base_kw,
                band_kw: *band_kw,
            }
        }
        DemandSpec::RegaFile {
            path,
            column,
            day_index,
            base_kw,
            band_kw,
            day_start_utc,
        } => {
            let day0 = match day_start_utc {
                Some(d) => parse_instant("demand.rega_file.day_start_utc", d).map_err(locate)?,
                None => (t0 / 86_400.0).floor() * 86_400.0,
            };
            let col = match column {
                Some(c) => data::RegaColumn::Name(c.clone()),
                None => data::RegaColumn::Index(day_index.unwrap_or(0)),
            };
            let f = file(data::read_rega(&sc.resolve(path), &col, day0)?)?;
            DemandGen::File {
                col: f.samples.column(COL_SIGNAL)?,
                f,
                map: DemandMap::Rega {
                    base_kw: *base_kw,
                    band_kw: *band_kw,
                },
            }
        }
        DemandSpec::File {
            path,
            time_column,
            power_column,
            time_format,
            anchor_utc,
            scale,
        } => {
            let anchor_t = match anchor_utc {
                Some(a) => Some(parse_instant("demand.file.anchor_utc", a).map_err(locate)?),
                None => None,
            };
            let fmt = match time_format {
                FileTimeFormat::Iso => data::TimeFormat::ISO_UTC,
                FileTimeFormat::Seconds => data::TimeFormat::SecondsFrom {
                    t0_unix_s: anchor_t.unwrap_or(t0),
                },
            };
            let range = data::Range::of(&crate::limits::DEMAND);
            let mut s =
                data::read_power_csv(&sc.resolve(path), time_column, power_column, fmt, range)?;
            // The scaled demand must stay a power the plant models can carry.
            let peak = s.columns[0].1.iter().fold(0.0_f64, |m, v| m.max(*v));
            if peak * scale > crate::limits::POWER_MAX_KW {
                return Err(locate(Error::invalid(
                    "demand.file.scale",
                    format!(
                        "scales the file's peak of {} to {} kW, above the ceiling of {} kW",
                        crate::error::short(peak),
                        crate::error::short(peak * scale),
                        crate::error::short(crate::limits::POWER_MAX_KW)
                    ),
                )));
            }
            if let (FileTimeFormat::Iso, Some(a)) = (time_format, anchor_t) {
                let shift = a - s.t_unix_s[0];
                s.t_unix_s.iter_mut().for_each(|t| *t += shift);
            }
            let f = file(s)?;
            DemandGen::File {
                col: f.samples.column(COL_POWER)?,
                f,
                map: DemandMap::Scale(*scale),
            }
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rega_like_is_bounded_slow_and_biased() {
        let mut rng = Rng::new(3);
        let sig = rega_like(&mut rng, 4.0 * 3600.0, 0.2, [60.0, 300.0], 300.0);
        assert!(sig.iter().all(|p| (-1.0..=1.0).contains(&p.1)));
        let mean = sig.iter().map(|p| p.1).sum::<f64>() / sig.len() as f64;
        assert!(mean.abs() > 0.02, "mean {mean}");
        // Minutes-scale: the 2-s increments are small against the range.
        let max_jump = sig
            .windows(2)
            .map(|w| (w[1].1 - w[0].1).abs())
            .fold(0.0, f64::max);
        assert!(max_jump < 0.1, "max 2-s jump {max_jump}");
        let mut rng2 = Rng::new(3);
        assert_eq!(
            sig,
            rega_like(&mut rng2, 4.0 * 3600.0, 0.2, [60.0, 300.0], 300.0)
        );
    }

    #[test]
    fn streamed_synthetic_wind_is_the_global_spline() {
        // One block: bit for bit; five days (four blocks): to rounding.
        for (days, exact) in [(0.5, true), (5.0, false)] {
            let duration = days * 86_400.0;
            let mut r1 = Rng::new(21);
            let reference = synthetic_wind(&mut r1, 8.0, 2.0, 600.0, 0.05, 30.0, duration);
            let mut w = SyntheticWind::new(Rng::new(21), 8.0, 2.0, 600.0, 0.05, 30.0, duration);
            let mut worst: f64 = 0.0;
            let mut t = 0.0;
            while t <= duration {
                let (a, b) = (reference.eval(t), w.at(t));
                if exact {
                    assert_eq!(a.to_bits(), b.to_bits(), "t = {t}");
                }
                worst = worst.max((a - b).abs() / a.abs().max(1.0));
                t += 7.0;
            }
            assert!(worst < 1e-13, "{days} days: {worst}");
            assert!(
                w.ys.len() <= 3 * SyntheticWind::BLOCK,
                "{} samples held",
                w.ys.len()
            );
            assert!(w.m.len() <= 3 * SyntheticWind::BLOCK);
        }
    }

    #[test]
    fn synthetic_wind_stays_near_its_mean() {
        let mut rng = Rng::new(9);
        let sp = synthetic_wind(&mut rng, 8.0, 2.0, 600.0, 0.05, 30.0, 3600.0);
        let ws: Vec<f64> = (0..3600).map(|k| sp.eval(k as f64).max(0.0)).collect();
        let mean = ws.iter().sum::<f64>() / ws.len() as f64;
        assert!((mean - 8.0).abs() < 2.0);
        assert!(ws.iter().all(|v| *v > 4.0 && *v < 12.0));
    }
}
