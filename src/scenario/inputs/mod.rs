//! Weather and demand on the simulation grid, built once per scenario and shared by every
//! supervisor's run (so all supervisors see bit-identical inputs).

use super::{Scenario, SolarInput, WindInput, parse_instant};
use crate::data::{self, COL_AIR_TEMP, COL_DHI, COL_DNI, COL_GHI, TimeSeries};
use crate::error::{Error, Result};
use crate::rng::Rng;

mod demand;
mod limit;
mod wind;
pub use crate::window::Inputs;
use demand::{DemandGen, demand_gen};
pub use limit::DynamicLimit;
use wind::SyntheticWind;

/// Builds the inputs of `sc` for the whole run: reads files, generates seeded signals,
/// resamples onto the grid.
pub fn build_inputs(sc: &Scenario) -> Result<Inputs> {
    let mut stream = InputStream::new(sc)?;
    let mut x = stream.window();
    stream.fill(&mut x, sc.n_steps)?;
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
    limit: Option<DynamicLimit>,
    /// The run has no demand: the reference is the limit in force.
    no_demand: bool,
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
    /// An NSRDB year's wind, downscaled (turbulence and meander) at each step.
    Downscaled(Box<crate::downscale::WindDownscaler>),
}

enum WeatherGen {
    Constant([f64; 5]),
    File {
        f: FileColumns,
        cols: [usize; 4],
        array_wind: Option<usize>,
        pressure: Option<usize>,
        /// The irradiance downscaled from the file's 30-min values (NSRDB years): it replaces
        /// the interpolated GHI, DNI and DHI.
        irradiance: Option<Box<crate::downscale::IrradianceDownscaler>>,
    },
}

impl InputStream {
    /// Reads the files of `sc`, checks they cover the run, seeds the generators.
    pub fn new(sc: &Scenario) -> Result<Self> {
        let n = sc.n_steps;
        let dt = sc.dt_s();
        let t0 = sc.t0_unix_s;
        let t_last = t0 + (n.saturating_sub(1)) as f64 * dt;
        let seed = sc.spec.time.seed;
        let max_gap = sc.spec.inputs.max_gap_s;
        let repeat = sc.spec.inputs.repeat_daily;
        let locate = |e: Error| super::locate(e, &sc.text, &sc.path);
        // A file of samples must hold the run between its first and last; an NSRDB year's
        // values are the means of the intervals centred on its stamps (`crate::downscale`), so
        // it covers half an interval beyond each end.
        let file = |s: TimeSeries, centred: bool| -> Result<FileColumns> {
            if centred {
                let half = crate::downscale::irradiance::uniform_spacing(&s.t_unix_s)
                    .map_err(|e| e.in_file(&s.path))?
                    / 2.0;
                let (first, last) = (
                    s.t_unix_s[0] - half,
                    s.t_unix_s[s.t_unix_s.len() - 1] + half,
                );
                if t0 < first || t_last >= last {
                    return Err(locate(Error::new(
                        crate::error::ErrorKind::Coverage,
                        format!(
                            "the run ({} to {}) is not inside the year's intervals ({} to {}) of {}",
                            crate::time::format_utc(t0),
                            crate::time::format_utc(t_last),
                            crate::time::format_utc(first),
                            crate::time::format_utc(last),
                            s.path.display()
                        ),
                    )
                    .with_field("time.start_utc")));
                }
                return Ok(FileColumns {
                    samples: Samples::new(s, false),
                    cursor: Default::default(),
                });
            }
            let samples = Samples::new(s, repeat);
            samples.check(t0, t_last, max_gap)?;
            Ok(FileColumns {
                samples,
                cursor: Default::default(),
            })
        };
        let wind_file = |s: TimeSeries| -> Result<WindGen> {
            let f = file(s, false)?;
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
                seed_offset,
            }) => {
                let rng = Rng::substream(seed.wrapping_add(*seed_offset), "wind.synthetic");
                let shape = wind::WindShape {
                    mean: *mean_mps,
                    a: *perturbation_mps,
                    period: *perturbation_period_s,
                    jitter: *jitter_fraction,
                    sample: *sample_period_s,
                };
                let w = SyntheticWind::new(rng, shape, n as f64 * dt);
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
            Some(WindInput::NsrdbYear {
                path,
                utc_offset_override_h,
                measurement_height_m,
                shear_exponent,
                turbulence_intensity,
                meander_sd_deg,
                meander_s,
                seed_offset,
            }) => {
                let (s, _) = data::read_nsrdb_year(&sc.resolve(path), *utc_offset_override_h)?;
                // The run must lie in the file's intervals.
                file(s.clone(), true)?;
                let params = crate::downscale::WindParams {
                    measurement_height_m: *measurement_height_m,
                    hub_height_m: sc.spec.wind.as_ref().map_or(90.0, |w| w.hub_height_m),
                    shear_exponent: *shear_exponent,
                    turbulence_intensity: *turbulence_intensity,
                    meander_sd_deg: *meander_sd_deg,
                    meander_s: *meander_s,
                };
                let rng = Rng::substream(seed.wrapping_add(*seed_offset), "weather.wind");
                let src = crate::downscale::NsrdbWind::from_series(&s)?;
                WindGen::Downscaled(Box::new(
                    crate::downscale::WindDownscaler::new(&src, params, t0, dt, rng)
                        .map_err(locate)?
                        .for_run(n),
                ))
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
        let solar_file = |mut s: TimeSeries,
                          anchor_utc: &Option<String>,
                          field: &str,
                          centred: bool|
         -> Result<WeatherGen> {
            anchor(&mut s, anchor_utc.as_deref(), field).map_err(locate)?;
            let f = file(s, centred)?;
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
                irradiance: None,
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
                solar_file(s, anchor_utc, "inputs.solar.srrl.anchor_utc", false)?
            }
            Some(SolarInput::NsrdbYear {
                path,
                utc_offset_override_h,
                seed_offset,
                variability,
            }) => {
                let (s, meta) = data::read_nsrdb_year(&sc.resolve(path), *utc_offset_override_h)?;
                let src = crate::downscale::NsrdbIrradiance::from_series(&s)?;
                let site = crate::solar::Site {
                    latitude_deg: meta.latitude_deg,
                    longitude_deg: meta.longitude_deg,
                    elevation_m: meta.elevation_m,
                };
                // The PV chain models the farm of `[solar]`: the file must describe its site.
                if let Some(farm) = &sc.spec.solar
                    && ((farm.latitude_deg - site.latitude_deg).abs() > 0.5
                        || (farm.longitude_deg - site.longitude_deg).abs() > 0.5)
                {
                    return Err(locate(Error::invalid(
                        "solar.latitude_deg",
                        format!(
                            "the solar farm ({}, {}) is not at the weather year's site ({}, {}) of {}",
                            farm.latitude_deg,
                            farm.longitude_deg,
                            site.latitude_deg,
                            site.longitude_deg,
                            path.display()
                        ),
                    )));
                }
                let rng = Rng::substream(seed.wrapping_add(*seed_offset), "weather.irradiance");
                let d = crate::downscale::IrradianceDownscaler::new(
                    src,
                    site,
                    *variability,
                    t0,
                    dt,
                    rng,
                )
                .map_err(locate)?
                .for_run(n);
                let mut g = solar_file(s, &None, "inputs.solar.nsrdb_year", true)?;
                if let WeatherGen::File { irradiance, .. } = &mut g {
                    *irradiance = Some(Box::new(d));
                }
                g
            }
            Some(SolarInput::Psm3 {
                path,
                utc_offset_override_h,
                anchor_utc,
            }) => {
                let (s, _) = data::read_psm3(&sc.resolve(path), *utc_offset_override_h)?;
                solar_file(s, anchor_utc, "inputs.solar.psm3.anchor_utc", false)?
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
                solar_file(s, anchor_utc, "inputs.solar.weather_csv.anchor_utc", false)?
            }
        };

        let demand = demand_gen(sc, t0, t_last, max_gap)?;
        let limit = DynamicLimit::of(sc)?;

        Ok(InputStream {
            n,
            dt_s: dt,
            t0_unix_s: t0,
            next: 0,
            wind,
            weather,
            demand,
            limit,
            no_demand: matches!(sc.spec.demand, crate::scenario::DemandSpec::None),
        })
    }

    /// An empty window for [`Self::fill`], at the stream's next step.
    pub fn window(&self) -> Inputs {
        let mut x = Inputs::empty(self.n, self.dt_s, self.t0_unix_s);
        x.k0 = self.next;
        x
    }

    /// Steps generated so far.
    pub fn generated(&self) -> usize {
        self.next
    }

    /// Appends the steps up to (not including) run step `upto` (at most the run's end) to `x`,
    /// which must end where the stream stands.
    pub fn fill(&mut self, x: &mut Inputs, upto: usize) -> Result<()> {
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
                // Inside the file by the check at construction; an error is a broken
                // invariant, reported as such.
                WindGen::Downscaled(d) => d.at(k)?,
            };
            let (w, pressure) = match &mut self.weather {
                WeatherGen::Constant(c) => (*c, None),
                WeatherGen::File {
                    f,
                    cols,
                    array_wind,
                    pressure,
                    irradiance,
                } => {
                    let at = f.seek(t_unix);
                    let c = &f.samples.s.columns;
                    let mut w = [
                        f.value(&c[cols[0]].1, at),
                        f.value(&c[cols[1]].1, at),
                        f.value(&c[cols[2]].1, at),
                        f.value(&c[cols[3]].1, at),
                        array_wind.map_or(1.0, |a| f.value(&c[a].1, at)),
                    ];
                    if let Some(d) = irradiance {
                        let x = d.at(k)?;
                        (w[0], w[1], w[2]) = (x.ghi_w_m2, x.dni_w_m2, x.dhi_w_m2);
                    }
                    (w, pressure.map(|p| f.value(&c[p].1, at)))
                }
            };
            let mut d = self.demand.next(t, t_unix);
            if let Some(l) = &self.limit {
                let l = l.at_unix(t_unix);
                x.poi_limit_kw.push(l);
                if self.no_demand {
                    d = d.min(l);
                }
            }
            x.wind_speed_mps.push(ws);
            x.wind_dir_deg.push(wd);
            x.ghi_w_m2.push(w[0]);
            x.dni_w_m2.push(w[1]);
            x.dhi_w_m2.push(w[2]);
            x.air_temp_c.push(w[3]);
            x.array_wind_mps.push(w[4]);
            x.demand_kw.push(d);
            if let Some(p) = pressure {
                x.pressure_mbar.push(p);
            }
        }
        self.next = self.next.max(upto);
        Ok(())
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

/// A sample count `ceil(x)` from declared (bounded) durations and periods.
fn count(x: f64) -> usize {
    crate::num::floor_index(x.ceil(), crate::scenario::MAX_STEPS)
}
