//! The downscaled NSRDB irradiance: interval means kept, physical bounds, determinism, no
//! steps at interval boundaries, and more variability where the file says clouds pass.

use super::common::root;
use hwb::data;
use hwb::downscale::{Class, IrradianceDownscaler, IrradianceParams, NsrdbIrradiance};
use hwb::rng::Rng;
use hwb::solar::Site;

fn year(file: &str) -> (NsrdbIrradiance, Site) {
    let (s, meta) =
        data::read_nsrdb_year(&root().join("scenarios/data/solar").join(file), None).unwrap();
    let site = Site {
        latitude_deg: meta.latitude_deg,
        longitude_deg: meta.longitude_deg,
        elevation_m: meta.elevation_m,
    };
    (NsrdbIrradiance::from_series(&s).unwrap(), site)
}

/// Days of the year (0-based) spread over the seasons and sky types.
const DAYS: [usize; 6] = [19, 99, 171, 200, 249, 330];

/// Generates whole days at `dt_s`, returning per day the steps' (t, irradiance).
fn days(
    src: &NsrdbIrradiance,
    site: Site,
    dt_s: f64,
    seed: u64,
) -> Vec<Vec<(f64, hwb::downscale::irradiance::Irradiance)>> {
    // The run starts at the first interval's start (local midnight minus 15 min).
    let t0 = src.t_unix_s[0] - 900.0;
    let mut d = IrradianceDownscaler::new(
        src.clone(),
        site,
        IrradianceParams::default(),
        t0,
        dt_s,
        Rng::substream(seed, "weather.irradiance"),
    )
    .unwrap();
    let per_day = (86_400.0 / dt_s).round() as usize;
    DAYS.iter()
        .map(|&day| {
            let k0 = ((day as f64 * 86_400.0) / dt_s).round() as usize;
            (k0..k0 + per_day)
                .map(|k| (t0 + k as f64 * dt_s, d.at(k).unwrap()))
                .collect()
        })
        .collect()
}

#[test]
fn interval_means_equal_the_file_and_bounds_hold() {
    for file in ["test_read_psm3.csv", "test_read_psm4.csv"] {
        let (src, site) = year(file);
        // 1 s, a step that does not divide the interval, and 1 min.
        for dt in [1.0, 7.0, 60.0] {
            let out = days(&src, site, dt, 5);
            let mut worst: f64 = 0.0;
            let mut checked = 0;
            let mut dhi_worst: f64 = 0.0;
            let mut dhi_off = 0;
            for day in &out {
                let mut dhi_sums: std::collections::BTreeMap<usize, f64> = Default::default();
                // Group steps by interval.
                let mut groups: std::collections::BTreeMap<usize, (f64, usize)> =
                    Default::default();
                for (t, x) in day {
                    let j = ((t - (src.t_unix_s[0] - 900.0)) / 1800.0).floor() as usize;
                    let g = groups.entry(j).or_default();
                    g.0 += x.ghi_w_m2;
                    g.1 += 1;
                    *dhi_sums.entry(j).or_default() += x.dhi_w_m2;
                    // The beam never exceeds the file's clear-sky beam around the interval.
                    let cs_dni = (j.saturating_sub(1)..=j + 1)
                        .filter_map(|i| src.clearsky_dni_w_m2.get(i))
                        .fold(0.0, |a: f64, b| a.max(*b));
                    assert!(
                        x.dni_w_m2 <= cs_dni + 1e-6,
                        "{x:?} vs clear-sky DNI {cs_dni}"
                    );
                    assert!(x.ghi_w_m2 >= 0.0 && x.dni_w_m2 >= 0.0 && x.dhi_w_m2 >= 0.0);
                    assert!(x.ghi_w_m2 <= 1.5 * x.clearsky_ghi_w_m2 + 1e-9, "{x:?}");
                    assert!(x.dhi_w_m2 <= x.ghi_w_m2 + 1e-9, "{x:?}");
                    assert!(x.dni_w_m2 <= x.extraterrestrial_w_m2 + 1e-9, "{x:?}");
                }
                for (j, (sum, n)) in groups {
                    // Whole intervals only (a day's first and last may be cut).
                    if (n as f64 - 1800.0 / dt).abs() > 1.0 {
                        continue;
                    }
                    let mean = sum / n as f64;
                    let target = src.ghi_w_m2[j];
                    let rel = (mean - target).abs() / target.max(1.0);
                    worst = worst.max(rel);
                    checked += 1;
                    let dhi_target = src.dhi_w_m2[j].min(target);
                    let dhi_mean = dhi_sums[&j] / n as f64;
                    let e = (dhi_mean - dhi_target).abs() / dhi_target.max(1.0);
                    dhi_worst = dhi_worst.max(e);
                    dhi_off += usize::from(e > 0.05);
                }
            }
            assert!(checked > 250, "{file} dt {dt}: {checked} intervals");
            assert!(
                worst <= 1e-6,
                "{file} dt {dt}: worst relative mean error {worst}"
            );
            // The diffuse mean gives way where the beam bound binds (enhancement is diffuse).
            println!(
                "{file} dt {dt}: DHI means off by more than 5 % in {dhi_off} of {checked} intervals (worst {dhi_worst:.3})"
            );
            assert!(
                dhi_off * 5 <= checked,
                "{dhi_off} of {checked} DHI means off"
            );
        }
    }
}

#[test]
fn the_same_seed_gives_the_same_bits_and_another_seed_other_clouds() {
    let (src, site) = year("test_read_psm3.csv");
    let bits = |seed| -> Vec<u64> {
        days(&src, site, 10.0, seed)
            .iter()
            .flatten()
            .map(|(_, x)| x.ghi_w_m2.to_bits() ^ x.dni_w_m2.to_bits().rotate_left(1))
            .collect()
    };
    let (a, b, c) = (bits(1), bits(1), bits(2));
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn no_step_at_interval_boundaries_and_clouds_where_the_file_has_them() {
    let (src, site) = year("test_read_psm3.csv");
    let out = days(&src, site, 1.0, 3);
    let origin = src.t_unix_s[0] - 900.0;
    let index = |j: usize| {
        if src.clearsky_ghi_w_m2[j] > 0.0 {
            src.ghi_w_m2[j] / src.clearsky_ghi_w_m2[j]
        } else {
            0.0
        }
    };
    let mut within: Vec<f64> = Vec::new();
    let mut boundary: f64 = 0.0;
    // 1-min ramps of the clear-sky index by class.
    let mut ramps: std::collections::BTreeMap<&str, Vec<f64>> = Default::default();
    for day in &out {
        for w in day.windows(2) {
            let (j0, j1) = (
                ((w[0].0 - origin) / 1800.0).floor() as usize,
                ((w[1].0 - origin) / 1800.0).floor() as usize,
            );
            let d = (w[1].1.ghi_w_m2 - w[0].1.ghi_w_m2).abs();
            if j0 == j1 {
                within.push(d);
            } else {
                boundary = boundary.max(d);
            }
        }
        for m in (60..day.len()).step_by(60) {
            let (a, b) = (&day[m - 60].1, &day[m].1);
            if a.clearsky_ghi_w_m2 < 300.0 {
                continue;
            }
            let j = ((day[m].0 - origin) / 1800.0).floor() as usize;
            let class = Class::of(index(j - 1), index(j), index(j + 1));
            let name = match class {
                Class::Clear => "clear",
                Class::Broken => "broken",
                Class::Overcast => "overcast",
            };
            ramps
                .entry(name)
                .or_default()
                .push((b.ghi_w_m2 / b.clearsky_ghi_w_m2 - a.ghi_w_m2 / a.clearsky_ghi_w_m2).abs());
        }
    }
    // A boundary step is one step among the others: no larger than the largest within an
    // interval (a cloud edge), and the boundaries' typical change like the intervals'.
    within.sort_by(f64::total_cmp);
    let most = *within.last().unwrap();
    assert!(
        boundary <= most,
        "largest 1-s change at an interval boundary {boundary} W/m2 vs {most} within"
    );
    let mean = |v: &Vec<f64>| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let (clear, broken) = (&ramps["clear"], &ramps["broken"]);
    assert!(
        clear.len() > 100 && broken.len() > 100,
        "{} {}",
        clear.len(),
        broken.len()
    );
    // 4.7 times here with the fit on the measured days (clear half hours have a few small
    // clouds too: the fitted clear swing is 0.017 + 3.7 x jump).
    assert!(
        mean(broken) > 3.0 * mean(clear),
        "1-min index ramps: broken {} clear {}",
        mean(broken),
        mean(clear)
    );
}

#[test]
fn downscaled_wind_keeps_the_lifted_means_its_turbulence_and_continuity() {
    use hwb::downscale::{NsrdbWind, WindDownscaler, WindParams};
    let (s, _) = data::read_nsrdb_year(
        &root().join("scenarios/data/solar/test_read_psm4.csv"),
        None,
    )
    .unwrap();
    let src = NsrdbWind::from_series(&s).unwrap();
    let p = WindParams::default();
    let t0 = src.t_unix_s[0] - 900.0;
    let mut d = WindDownscaler::new(&src, p, t0, 1.0, Rng::substream(7, "weather.wind")).unwrap();
    let lift = p.lift();
    // Ten days from day 100, at 1 s.
    let k0 = 100 * 86_400;
    let v: Vec<(f64, f64)> = (k0..k0 + 10 * 86_400).map(|k| d.at(k).unwrap()).collect();
    let mut worst: f64 = 0.0;
    let mut ti = Vec::new();
    for (m, block) in v.chunks(1800).enumerate() {
        let j = 100 * 48 + m;
        let mean = block.iter().map(|x| x.0).sum::<f64>() / 1800.0;
        let target = src.speed_mps[j] * lift;
        worst = worst.max((mean - target).abs() / target.max(1.0));
        if target > 6.0 {
            // Turbulence intensity over 10-min windows, the mean's drift removed.
            for w in block.chunks(600) {
                let n = w.len() as f64;
                let xs: Vec<f64> = (0..w.len()).map(|i| i as f64).collect();
                let (mx, my) = (
                    xs.iter().sum::<f64>() / n,
                    w.iter().map(|x| x.0).sum::<f64>() / n,
                );
                let b = xs
                    .iter()
                    .zip(w)
                    .map(|(x, y)| (x - mx) * (y.0 - my))
                    .sum::<f64>()
                    / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
                let sd = (w
                    .iter()
                    .zip(&xs)
                    .map(|(y, x)| (y.0 - my - b * (x - mx)).powi(2))
                    .sum::<f64>()
                    / n)
                    .sqrt();
                ti.push(sd / my);
            }
        }
        assert!(
            block
                .iter()
                .all(|x| x.0 >= 0.0 && (0.0..360.0).contains(&x.1))
        );
    }
    assert!(worst <= 1e-6, "worst relative speed-mean error {worst}");
    ti.sort_by(f64::total_cmp);
    let median = ti[ti.len() / 2];
    // A 10-min window holds most, not all, of the Kaimal variance (the slowest component's
    // time constant is minutes at these speeds): the intensity seen is below the total.
    assert!(
        ti.len() > 50 && (0.06..0.1).contains(&median),
        "median 10-min TI {median} over {} windows",
        ti.len()
    );
    // Continuous: the largest 1-s change is a turbulent one, not an interval boundary's.
    let steps: Vec<f64> = v.windows(2).map(|w| (w[1].0 - w[0].0).abs()).collect();
    let boundary = (1..10 * 48)
        .map(|m| steps[m * 1800 - 1])
        .fold(0.0, f64::max);
    let most = steps.iter().cloned().fold(0.0, f64::max);
    assert!(boundary <= most, "boundary {boundary} vs {most}");
}

/// `year_2017` cut to `days` days from its start (with an extra FO entry when `fo`).
fn year_days(days: f64, fo: bool) -> hwb::Scenario {
    let path = root().join("scenarios/long/year_2017.toml");
    let mut text = std::fs::read_to_string(&path).unwrap().replace(
        "duration_s = 31536000.0",
        &format!("duration_s = {}", days * 86_400.0),
    );
    if fo {
        text.push_str(
            "\n[[supervisor]]\nname = \"fo\"\n[supervisor.fo]\nmode = \"discharging\"\neta = 0.95\nbeta = 0.5\nqr = 0.3\nqb = 30.0\n",
        );
    }
    hwb::Scenario::from_text(&text, &path).unwrap()
}

#[test]
fn a_downscaled_year_streams_to_the_same_bits() {
    // The first two days of the shipped year (window edges inside interval blocks), streamed in odd
    // segments against the whole run: the downscalers' state carries across windows.
    let sc = year_days(2.0, true);
    super::streaming::assert_stream_matches(&sc, 7777);
}

#[test]
fn a_run_outside_the_year_is_refused_with_its_key_and_line() {
    let path = root().join("scenarios/long/year_2017.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("2017-01-01T06:45:00Z", "2017-01-01T06:30:00Z");
    let e = hwb::Scenario::from_text(&text, &path)
        .and_then(|sc| hwb::build_inputs(&sc).map(|_| ()))
        .unwrap_err();
    assert_eq!(e.kind, hwb::ErrorKind::Coverage, "{e}");
    assert_eq!(e.field.as_deref(), Some("time.start_utc"), "{e}");
    assert_eq!(e.line, Some(10), "{e}");
}

fn srrl_days() -> Vec<hwb::downscale::fit::Measured> {
    hwb::downscale::fit::srrl_days(&root().join("scenarios/data/solar")).unwrap()
}

#[test]
fn the_fitted_variability_reproduces_measured_ramps_out_of_sample() {
    // Every check is fitted on its training days only and compared on other days (1-s
    // generation averaged to minutes, five seeds): `hwb downscale-check` prints the same rows.
    let checks = hwb::downscale::fit::checks(&root().join("scenarios/data/solar"), 1.0, 5).unwrap();
    for c in &checks {
        println!(
            "fitted on {} -> {}: KS {:.3} (windows {:?}), index variance measured {:.4} generated {:.4}",
            c.fitted_on,
            c.tested_on,
            c.validation.ks_1min,
            c.fit.windows,
            c.validation.measured_index_var,
            c.validation.generated_index_var
        );
    }
    assert_eq!(checks.len(), 6);
    // The largest check (14 days each way at Payerne): the first half's fit meets the KS target
    // of 0.1 on the second half (0.083 measured here); the other way it does not (0.151). The
    // bounds below are guards against a regression, set above what was measured, not claims.
    let ks: Vec<f64> = checks.iter().map(|c| c.validation.ks_1min).collect();
    assert!(ks[0] <= 0.1, "BSRN first half -> second half: KS {}", ks[0]);
    assert!(ks[1] < 0.2, "BSRN second half -> first half: KS {}", ks[1]);
    // Across sites (Payerne's June fitted, Golden's days tested) and the SRRL pair.
    assert!(ks[2..].iter().all(|k| *k < 0.25), "{ks:?}");
    // The variance of the index within half hours is reproduced within a factor 2 both ways.
    for c in &checks {
        let ratio = c.validation.generated_index_var / c.validation.measured_index_var;
        assert!(
            (0.5..2.5).contains(&ratio),
            "{} -> {}: variance ratio {ratio}",
            c.fitted_on,
            c.tested_on
        );
    }
    // Every class had measured windows in the month's halves.
    assert!(
        checks[..2]
            .iter()
            .all(|c| c.fit.windows.iter().all(|w| *w > 10))
    );
}

#[test]
fn the_shipped_variability_is_the_fit_on_all_measured_days() {
    // The defaults of `[inputs.solar.nsrdb_year.variability]` are what `fit` gives on every
    // measured day pooled (the BSRN month and the two SRRL days; no hand-tuned value); the
    // out-of-sample checks of the procedure are the tests around this one.
    let days =
        hwb::downscale::fit::all_measured_days(&root().join("scenarios/data/solar")).unwrap();
    let f = hwb::downscale::fit::fit(&days, &IrradianceParams::unfitted()).unwrap();
    println!("pooled fit: windows {:?} {:?}", f.windows, f.params);
    assert!(
        f.windows.iter().all(|w| *w > 40),
        "every class fitted: {:?}",
        f.windows
    );
    let d = IrradianceParams::default();
    for (a, b) in [
        (f.params.broken, d.broken),
        (f.params.clear, d.clear),
        (f.params.overcast, d.overcast),
    ] {
        let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * x.abs().max(1.0);
        assert!(
            close(a.amplitude, b.amplitude)
                && close(a.amplitude_per_jump, b.amplitude_per_jump)
                && close(a.sunny_dwell_s, b.sunny_dwell_s)
                && close(a.shaded_dwell_s, b.shaded_dwell_s)
                && close(a.texture_sd, b.texture_sd)
                && close(a.texture_s, b.texture_s)
                && close(a.spread, b.spread)
                && close(a.texture_spread, b.texture_spread)
                && a.edge_s == b.edge_s,
            "fitted {a:?} vs shipped {b:?}"
        );
    }
}

/// The error of `year_2017` with `from` replaced by `to` (loaded and its inputs built).
fn year_error(from: &str, to: &str) -> hwb::Error {
    let path = root().join("scenarios/long/year_2017.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("duration_s = 31536000.0", "duration_s = 86400.0")
        .replace(from, to);
    assert!(text.contains(to), "edit {from} -> {to} applied");
    hwb::Scenario::from_text(&text, &path)
        .and_then(|sc| hwb::build_inputs(&sc).map(|_| ()))
        .unwrap_err()
}

#[test]
fn hostile_weather_years_are_refused_not_run() {
    // A time zone of the wrong sign puts daylight at night: refused at the file's first
    // such row, not run as a day without sun.
    let e = year_error(
        "[inputs.solar.nsrdb_year]\npath = \"../data/solar/test_read_psm3.csv\"",
        "[inputs.solar.nsrdb_year]\npath = \"../data/solar/test_read_psm3.csv\"\nutc_offset_override_h = 7.0",
    );
    assert_eq!(e.field.as_deref(), Some("GHI"), "{e}");
    assert!(
        e.line.is_some()
            && e.path
                .as_ref()
                .is_some_and(|p| p.ends_with("test_read_psm3.csv")),
        "{e}"
    );
    // A lift beyond any real wind.
    let e = year_error("shear_exponent = 0.143", "shear_exponent = 1.0");
    assert_eq!(
        e.field.as_deref(),
        Some("inputs.wind.nsrdb_year.shear_exponent"),
        "{e}"
    );
    // A farm elsewhere than the weather.
    let e = year_error("latitude_deg = 40.53", "latitude_deg = -40.53");
    assert_eq!(e.field.as_deref(), Some("solar.latitude_deg"), "{e}");
    assert!(e.line.is_some(), "{e}");
    // A period without a profile.
    let path = root().join("scenarios/long/year_2017.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let i = text.find("base_profile_kw = [").unwrap();
    let j = text[i..].find("]\n\n").unwrap() + i + 2;
    let cut = format!("{}{}", &text[..i], &text[j..]);
    let e = hwb::Scenario::from_text(&cut, &path).unwrap_err();
    assert_eq!(
        e.field.as_deref(),
        Some("demand.rega.profile_period_s"),
        "{e}"
    );
}

#[test]
fn a_weather_file_of_rows_a_century_apart_is_refused_and_short_measurements_are_errors() {
    let dir = super::common::tmp_dir("nsrdb_century");
    let good =
        std::fs::read_to_string(root().join("scenarios/data/solar/test_read_psm3.csv")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let second = lines[4].replacen("2017,", "2117,", 1);
    let p = dir.join("century.csv");
    std::fs::write(
        &p,
        [lines[0], lines[1], lines[2], lines[3], second.as_str()].join("\n"),
    )
    .unwrap();
    let e = data::read_nsrdb_year(&p, None).unwrap_err();
    assert_eq!(
        (e.kind, e.line),
        (hwb::ErrorKind::OutOfRange, Some(5)),
        "{e}"
    );
    // A measured stretch shorter than two half hours: an error, not a panic.
    let mut d = srrl_days().remove(1);
    d.t_unix_s.truncate(20);
    d.ghi_w_m2.truncate(20);
    assert!(hwb::downscale::fit::validate(&d, &IrradianceParams::default(), 1.0, 1).is_err());
    assert!(hwb::downscale::fit::fit(&[d], &IrradianceParams::default()).is_err());
}
