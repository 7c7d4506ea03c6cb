//! Plant models against the public tools' reference outputs (`tests/data/reference/`), through
//! the same standalone path as `hwb plant ...` (files in the documented formats).

use super::common::{root, tmp_dir};
use hwb::plant::standalone;
use std::fmt::Write as _;
use std::path::Path;

fn reference(file: &str) -> std::path::PathBuf {
    root().join("tests/data/reference").join(file)
}

/// Every row of a FLORIS reference file through `standalone::wind`: farm power within 1 % (>= 5
/// m/s) or 0.5 % of rating (below), every turbine within 2 % of its rating; returns the worst
/// farm and turbine errors.
fn check_floris(
    system: &Path,
    file: &Path,
    n_turbines: usize,
    rows_expected: usize,
    tag: &str,
) -> (f64, f64) {
    let mut rdr = csv::Reader::from_path(file).unwrap();
    let hdr = rdr.headers().unwrap().clone();
    let records: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    let col = |n: &str| hdr.iter().position(|c| c == n);
    // Write the cases in the standalone format (with per-row ambient columns when present).
    let dir = tmp_dir(tag);
    let cases = dir.join("cases.csv");
    let (c_wd, c_ws) = (
        col("wind_direction_deg").unwrap(),
        col("wind_speed_mps").unwrap(),
    );
    let extra: Vec<(usize, &str)> = [
        ("turbulence_intensity", "turbulence_intensity"),
        ("wind_shear", "wind_shear"),
        ("air_density_kg_m3", "air_density_kg_m3"),
    ]
    .iter()
    .filter_map(|(src, dst)| col(src).map(|c| (c, *dst)))
    .collect();
    let mut text = String::from("wind_speed_mps,wind_direction_deg");
    for (_, d) in &extra {
        text.push_str(&format!(",{d}"));
    }
    text.push('\n');
    for r in &records {
        write!(text, "{},{}", &r[c_ws], &r[c_wd]).unwrap();
        for (c, _) in &extra {
            write!(text, ",{}", &r[*c]).unwrap();
        }
        text.push('\n');
    }
    std::fs::write(&cases, text).unwrap();
    let out = standalone::wind(system, &cases).unwrap();
    assert_eq!(out.len(), rows_expected);
    let c_farm = col("farm_power_kw").unwrap();
    let c_t0 = col("turbine_000_kw").unwrap();
    let c_nowake = col("farm_power_nowake_kw");
    let (mut worst_farm, mut worst_turbine) = (0.0f64, 0.0f64);
    for (r, o) in records.iter().zip(&out) {
        let f = |i: usize| r[i].parse::<f64>().unwrap();
        let (ws, farm_ref) = (f(c_ws), f(c_farm));
        let rating = 5000.0 * n_turbines as f64;
        let err = (o.farm_power_kw - farm_ref).abs();
        let rel = if ws >= 5.0 {
            err / farm_ref
        } else {
            err / rating
        };
        assert!(
            rel <= if ws >= 5.0 { 0.01 } else { 0.005 },
            "{tag} wd {} ws {ws}: farm {:.1} vs {farm_ref:.1}",
            &r[c_wd],
            o.farm_power_kw
        );
        worst_farm = worst_farm.max(rel);
        for t in 0..n_turbines {
            let e = (o.turbine_power_kw[t] - f(c_t0 + t)).abs() / 5000.0;
            assert!(e <= 0.02, "{tag} wd {} ws {ws} turbine {t}", &r[c_wd]);
            worst_turbine = worst_turbine.max(e);
        }
        if let Some(c) = c_nowake {
            assert!((o.farm_power_nowake_kw - f(c)).abs() <= 1e-6 * f(c).max(1.0));
        }
    }
    (worst_farm, worst_turbine)
}

#[test]
fn wakes_match_floris_gauss() {
    let sys = root().join("tests/data/plant/paper_wind.toml");
    let (f, t) = check_floris(
        &sys,
        &reference("floris_paper_layout_gauss_no_gch_extras.csv"),
        10,
        90,
        "floris_gauss",
    );
    eprintln!(
        "FLORIS gauss (no GCH extras): worst farm {:.4} %, worst turbine {:.4} % of rating",
        100.0 * f,
        100.0 * t
    );
}

#[test]
fn wakes_match_floris_gch_default() {
    let sys = root().join("tests/data/plant/paper_wind.toml");
    let (f, t) = check_floris(
        &sys,
        &reference("floris_paper_layout.csv"),
        10,
        90,
        "floris_gch",
    );
    eprintln!(
        "FLORIS default GCH: worst farm {:.4} %, worst turbine {:.4} % of rating",
        100.0 * f,
        100.0 * t
    );
}

/// The same model on layouts, directions and ambient conditions it was not written against.
#[test]
fn wakes_match_floris_on_other_layouts() {
    let layouts: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(reference("floris_other_layouts.json")).unwrap(),
    )
    .unwrap();
    let mut rdr = csv::Reader::from_path(reference("floris_other_layouts.csv")).unwrap();
    let hdr = rdr.headers().unwrap().clone();
    let records: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    let mut total = 0;
    for (name, lay) in layouts.as_object().unwrap() {
        let dir = tmp_dir(&format!("floris_{name}"));
        let xs: Vec<f64> = serde_json::from_value(lay["layout_x_m"].clone()).unwrap();
        let ys: Vec<f64> = serde_json::from_value(lay["layout_y_m"].clone()).unwrap();
        let mut layout = String::from("x_m,y_m\n");
        for (x, y) in xs.iter().zip(&ys) {
            writeln!(layout, "{x},{y}").unwrap();
        }
        std::fs::write(dir.join("layout.csv"), layout).unwrap();
        let table = root().join("scenarios/data/turbines/nrel_5MW.csv");
        std::fs::write(
            dir.join("wind.toml"),
            format!("turbine_table = {:?}\nrotor_diameter_m = 125.88\nhub_height_m = 90.0\nlayout = \"layout.csv\"\n", table.display().to_string()),
        )
        .unwrap();
        // The rows of this layout, as their own reference file.
        let mine: Vec<&csv::StringRecord> =
            records.iter().filter(|r| &r[0] == name.as_str()).collect();
        let mut w = csv::Writer::from_path(dir.join("reference.csv")).unwrap();
        w.write_record(&hdr).unwrap();
        for r in &mine {
            w.write_record(*r).unwrap();
        }
        w.flush().unwrap();
        let (f, _) = check_floris(
            &dir.join("wind.toml"),
            &dir.join("reference.csv"),
            xs.len(),
            mine.len(),
            name,
        );
        eprintln!("FLORIS {name}: worst farm error {:.4} %", 100.0 * f);
        total += mine.len();
    }
    assert_eq!(total, 57);
}

/// Against PySAM PVWatts v8 for the SRRL day (both tracker types, both clock readings): daily AC
/// energy within 1 %, per-minute RMSE within 1.5 % of AC capacity, AOI within 0.5 deg while the
/// sun is up; and the sun's geometric position within 0.01 deg of pvlib's NREL SPA.
#[test]
fn solar_chain_matches_pvwatts_v8() {
    let mut rdr = csv::Reader::from_path(reference("pvwatts_srrl_2024-06-24.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let (c_case, c_type, c_utc) = (col("case"), col("array_type"), col("time_utc_used"));
    let (c_ac, c_aoi, c_sunup, c_poa) =
        (col("ac_kw"), col("aoi_deg"), col("sunup"), col("poa_w_m2"));
    let (c_z, c_az) = (col("pvlib_zenith_deg"), col("pvlib_azimuth_deg"));
    let mut cases: std::collections::BTreeMap<String, Vec<csv::StringRecord>> = Default::default();
    for r in rdr.records() {
        let r = r.unwrap();
        cases.entry(r[c_case].to_string()).or_default().push(r);
    }
    assert_eq!(cases.len(), 4);
    let base = std::fs::read_to_string(root().join("tests/data/plant/srrl_tracker.toml")).unwrap();
    for (case, rows) in &cases {
        let dir = tmp_dir(&format!("pvwatts_{case}"));
        let sys = dir.join("system.toml");
        std::fs::write(
            &sys,
            base.replace(
                "array_type = 2",
                &format!("array_type = {}", &rows[0][c_type]),
            ),
        )
        .unwrap();
        let mut weather = String::from("time_utc,ghi_w_m2,dni_w_m2,dhi_w_m2,tdry_c,wspd_mps\n");
        for r in rows {
            let g = |n: &str| r[col(n)].to_string();
            writeln!(
                weather,
                "{},{},{},{},{},{}",
                &r[c_utc],
                g("ghi_w_m2"),
                g("dni_w_m2"),
                g("dhi_w_m2"),
                g("tdry_c"),
                g("wspd_mps")
            )
            .unwrap();
        }
        std::fs::write(dir.join("weather.csv"), weather).unwrap();
        let out = standalone::solar(&sys, &dir.join("weather.csv")).unwrap();
        assert_eq!(out.len(), rows.len());
        let (mut e_ref, mut e, mut se) = (0.0, 0.0, 0.0);
        let (mut worst_aoi, mut worst_sun) = (0.0f64, 0.0f64);
        for (r, (_, o)) in rows.iter().zip(&out) {
            let f = |c: usize| r[c].parse::<f64>().unwrap();
            let ac_ref = f(c_ac);
            e_ref += ac_ref / 60.0;
            e += o.ac_kw / 60.0;
            se += (o.ac_kw - ac_ref).powi(2);
            if f(c_sunup) > 0.0 && f(c_poa) > 0.0 {
                let d = (o.orientation.aoi_deg - f(c_aoi)).abs();
                worst_aoi = worst_aoi.max(d);
                assert!(
                    d <= 0.5,
                    "{case} {}: AOI {} vs {}",
                    &r[c_utc],
                    o.orientation.aoi_deg,
                    f(c_aoi)
                );
            }
            // Refraction depends on the pressure and temperature each tool assumes; the
            // geometric (unrefracted) zenith and the azimuth do not.
            if f(c_z) < 90.0 {
                worst_sun = worst_sun
                    .max((o.sun.zenith_deg - f(c_z)).abs())
                    .max((o.sun.azimuth_deg - f(c_az)).abs());
            }
        }
        let rmse = (se / rows.len() as f64).sqrt();
        eprintln!(
            "{case}: AC {:.3} MWh vs {:.3} ({:+.3} %), RMSE {:.1} kW ({:.3} % of AC), worst AOI {worst_aoi:.3} deg, worst sun {worst_sun:.4} deg",
            e / 1000.0,
            e_ref / 1000.0,
            100.0 * (e - e_ref) / e_ref,
            rmse,
            100.0 * rmse / 100_000.0
        );
        assert!(
            (e - e_ref).abs() <= 0.01 * e_ref,
            "{case}: energy {e} vs {e_ref}"
        );
        assert!(rmse <= 0.015 * 100_000.0, "{case}: RMSE {rmse}");
        assert!(
            worst_sun <= 0.01,
            "{case}: sun position off by {worst_sun} deg"
        );
    }
}

/// A weather file's pressure, against PySAM PVWatts v8 given the same pressure
/// (`tests/data/reference/pvwatts_pressure.csv`, made by `make_pvwatts_pressure.py`): used per
/// row above 800 mbar, ignored at or below it as SSC's irradiance processor does. Near sunset a
/// 818-mbar pressure moves the refraction, and so the angle of incidence, by up to 0.1 deg
/// against 1013.25 mbar: the chain must follow the pressure PySAM was given.
#[test]
fn solar_chain_uses_the_weather_pressure_as_pvwatts_does() {
    let mut rdr = csv::Reader::from_path(reference("pvwatts_pressure.csv")).unwrap();
    let h = rdr.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let mut cases: std::collections::BTreeMap<String, Vec<csv::StringRecord>> = Default::default();
    for r in rdr.records() {
        let r = r.unwrap();
        cases.entry(r[col("case")].to_string()).or_default().push(r);
    }
    assert_eq!(cases.len(), 4);
    let base = std::fs::read_to_string(root().join("tests/data/plant/srrl_tracker.toml")).unwrap();
    // Our chain on one case's weather, with its pressure column when `with_pressure`.
    let ours = |case: &str, with_pressure: bool| {
        let rows = &cases[case];
        let f = |r: &csv::StringRecord, n: &str| r[col(n)].to_string();
        let dir = tmp_dir(&format!("pvwatts_p_{case}_{with_pressure}"));
        let sys = dir.join("system.toml");
        let r0 = &rows[0];
        let text = base
            .replace("lat = 39.7442", &format!("lat = {}", f(r0, "lat")))
            .replace("lon = -105.1778", &format!("lon = {}", f(r0, "lon")))
            .replace("elev = 1829.0", &format!("elev = {}", f(r0, "elev")));
        std::fs::write(&sys, text).unwrap();
        let pres = with_pressure && !f(r0, "pressure_mbar").is_empty();
        let mut weather = String::from("time_utc,ghi_w_m2,dni_w_m2,dhi_w_m2,tdry_c,wspd_mps");
        weather.push_str(if pres { ",pressure_mbar\n" } else { "\n" });
        for r in rows {
            write!(
                weather,
                "{},{},{},{},{},{}",
                f(r, "time_utc"),
                f(r, "ghi_w_m2"),
                f(r, "dni_w_m2"),
                f(r, "dhi_w_m2"),
                f(r, "tdry_c"),
                f(r, "wspd_mps")
            )
            .unwrap();
            if pres {
                write!(weather, ",{}", f(r, "pressure_mbar")).unwrap();
            }
            weather.push('\n');
        }
        std::fs::write(dir.join("weather.csv"), weather).unwrap();
        standalone::solar(&sys, &dir.join("weather.csv")).unwrap()
    };
    let num = |r: &csv::StringRecord, n: &str| r[col(n)].parse::<f64>().unwrap();
    for case in ["srrl_p818", "srrl_p790", "srrl_nopres", "psm3_2017-06-21"] {
        let rows = &cases[case];
        let out = ours(case, true);
        let (mut worst_aoi, mut se) = (0.0f64, 0.0);
        for (r, (_, o)) in rows.iter().zip(&out) {
            se += (o.ac_kw - num(r, "ac_kw")).powi(2);
            if num(r, "sunup") > 0.0 && num(r, "poa_w_m2") > 0.0 {
                worst_aoi = worst_aoi.max((o.orientation.aoi_deg - num(r, "aoi_deg")).abs());
            }
        }
        let rmse = (se / rows.len() as f64).sqrt();
        eprintln!("{case}: worst AOI {worst_aoi:.4} deg, AC RMSE {rmse:.2} kW");
        assert!(worst_aoi <= 0.05, "{case}: AOI off by {worst_aoi} deg");
        assert!(rmse <= 0.015 * 100_000.0, "{case}: RMSE {rmse}");
    }
    // Where the given pressure matters, the chain follows it: closer to PySAM at that pressure
    // than to PySAM at the default.
    let (p818, none) = (&cases["srrl_p818"], &cases["srrl_nopres"]);
    let out = ours("srrl_p818", true);
    let mut sensitive = 0;
    for ((a, b), (_, o)) in p818.iter().zip(none).zip(&out) {
        let (ref_p, ref_d) = (num(a, "aoi_deg"), num(b, "aoi_deg"));
        if num(a, "sunup") > 0.0 && (ref_p - ref_d).abs() > 0.05 {
            sensitive += 1;
            let o = o.orientation.aoi_deg;
            assert!(
                (o - ref_p).abs() < (o - ref_d).abs(),
                "{}: AOI {o} nearer the 1013-mbar {ref_d} than the given-pressure {ref_p}",
                &a[col("time_utc")]
            );
        }
    }
    assert!(
        sensitive >= 3,
        "{sensitive} rows where the pressure matters"
    );
    // At or below 800 mbar the file's pressure is ignored: bit for bit the default.
    for case in ["srrl_p790", "psm3_2017-06-21"] {
        let (with, without) = (ours(case, true), ours(case, false));
        assert_eq!(with, without, "{case}");
    }
}

/// `[wake] model = "none"` in `hwb plant wind`: every turbine in the free stream, as FLORIS's
/// `run_no_wake` (the reference's `farm_power_nowake_kw`, ten times one isolated turbine).
#[test]
fn model_none_matches_floris_no_wake() {
    let sys = root().join("tests/data/plant/paper_wind_nowake.toml");
    let file = reference("floris_paper_layout.csv");
    let mut rdr = csv::Reader::from_path(&file).unwrap();
    let hdr = rdr.headers().unwrap().clone();
    let col = |n: &str| hdr.iter().position(|c| c == n).unwrap();
    let records: Vec<csv::StringRecord> = rdr.records().map(|r| r.unwrap()).collect();
    let dir = tmp_dir("floris_nowake");
    let mut text = String::from("wind_speed_mps,wind_direction_deg\n");
    for r in &records {
        writeln!(
            text,
            "{},{}",
            &r[col("wind_speed_mps")],
            &r[col("wind_direction_deg")]
        )
        .unwrap();
    }
    std::fs::write(dir.join("cases.csv"), text).unwrap();
    let out = standalone::wind(&sys, &dir.join("cases.csv")).unwrap();
    let mut waked_rows = 0;
    for (r, o) in records.iter().zip(&out) {
        let nowake: f64 = r[col("farm_power_nowake_kw")].parse().unwrap();
        let waked: f64 = r[col("farm_power_kw")].parse().unwrap();
        assert!(
            (o.farm_power_kw - nowake).abs() <= 1e-6 * nowake.max(1.0),
            "{:?}: {} vs FLORIS no-wake {nowake}",
            (&r[0], &r[1]),
            o.farm_power_kw
        );
        for p in &o.turbine_power_kw {
            assert!((p - nowake / 10.0).abs() <= 1e-6 * nowake.max(1.0));
        }
        if nowake - waked > 0.01 * nowake {
            waked_rows += 1;
        }
    }
    // The reference has wakes in most rows: the model really was switched off.
    assert!(waked_rows > 30, "{waked_rows}");
}
