//! Figures and reports: every figure type renders to a non-blank PNG of the expected size; the
//! decimation keeps extremes; `hwb plot` redraws from saved traces; PJM scores reach the metrics.

use super::common::{root, scenario, tmp_dir};
use hwb::report::{self, Series, draw};
use hwb::workbench;
use hwb::{Scenario, build_inputs};
use std::collections::HashSet;
use std::path::Path;

/// Width, height and RGB pixels of a PNG file.
fn decode(path: &Path) -> (u32, u32, Vec<[u8; 3]>) {
    let dec = png::Decoder::new(std::fs::File::open(path).unwrap());
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    let channels = info.color_type.samples();
    assert!(
        channels >= 3,
        "{}: colour type {:?}",
        path.display(),
        info.color_type
    );
    let px = buf[..info.buffer_size()]
        .chunks(channels)
        .map(|c| [c[0], c[1], c[2]])
        .collect();
    (info.width, info.height, px)
}

/// Checks a rendered figure: size, enough distinct colours, drawn content and title text.
fn assert_figure(path: &Path, size: (u32, u32)) {
    let (w, h, px) = decode(path);
    assert_eq!((w, h), size, "{}", path.display());
    let colours: HashSet<[u8; 3]> = px.iter().copied().collect();
    assert!(
        colours.len() >= 12,
        "{}: only {} colours",
        path.display(),
        colours.len()
    );
    let non_white = px.iter().filter(|p| **p != [255, 255, 255]).count();
    assert!(
        non_white as f64 > 0.02 * px.len() as f64,
        "{}: nearly blank",
        path.display()
    );
    // Title text: dark anti-aliased glyph pixels in the top band.
    let band = (w * 56) as usize;
    let dark = px[..band]
        .iter()
        .filter(|p| p.iter().all(|&c| c < 90))
        .count();
    assert!(
        dark > 300,
        "{}: no title text ({dark} dark pixels)",
        path.display()
    );
    // Tick labels: dark pixels in the left label column below the title.
    let left = (60..h as usize - 80)
        .flat_map(|y| (0..240).map(move |x| (y, x)))
        .filter(|&(y, x)| px[y * w as usize + x].iter().all(|&c| c < 90))
        .count();
    assert!(left > 200, "{}: no axis text ({left})", path.display());
}

fn tiny_report(tag: &str) -> (super::common::TmpDir, Vec<report::Figure>) {
    let sc = Scenario::load(&scenario("paper_discharging")).unwrap();
    let dir = tmp_dir(tag);
    let mut results =
        workbench::run_many(&sc, &[], Some(&dir.join("traces")), false, true).unwrap();
    let series: Vec<Series> = results
        .iter_mut()
        .map(|r| r.series.take().unwrap())
        .collect();
    let rows: Vec<_> = results
        .iter()
        .map(|r| (r.supervisor.clone(), r.metrics.clone()))
        .collect();
    let meta = workbench::figure_meta(&sc);
    let figs = report::render(&dir, &meta, &series, &rows).unwrap();
    report::write_meta(
        &dir,
        &report::ReportMeta {
            figure: meta,
            header_md: workbench::summary_header(&sc),
            supervisors: rows.iter().map(|r| r.0.clone()).collect(),
            command: "test".into(),
        },
    )
    .unwrap();
    workbench::write_metrics(&dir, &sc, &results).unwrap();
    (dir, figs)
}

#[test]
fn every_figure_type_renders_a_non_blank_png() {
    let (dir, figs) = tiny_report("report_figs");
    // 6 supervisors x 4 + 5 comparisons.
    assert_eq!(figs.len(), 6 * 4 + 5);
    for kind in [
        "_outputs",
        "_solar",
        "_wind",
        "_battery",
        "compare_output",
        "compare_error.png",
        "compare_error_cdf",
        "compare_metrics",
        "compare_compute",
    ] {
        assert!(figs.iter().any(|f| f.file.contains(kind)), "{kind} missing");
    }
    for f in &figs {
        let size = if f.file.ends_with("compare_metrics.png") {
            (1600, 1000)
        } else {
            draw::SIZE
        };
        assert_figure(&dir.join(&f.file), size);
    }
    // No temporary files are left behind.
    for e in std::fs::read_dir(dir.join("figures")).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "{name}");
    }
}

#[test]
fn a_plant_without_wind_or_battery_skips_their_figures() {
    let sc = Scenario::load(&scenario("tiny")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let r = workbench::run_entry_with_series(
        &sc,
        &inputs,
        sc.supervisor("rule").unwrap(),
        &workbench::TraceSink::None,
        true,
    )
    .unwrap();
    let mut meta = workbench::figure_meta(&sc);
    meta.has_wind = false;
    meta.soc_limits = None;
    let dir = tmp_dir("report_partial");
    let figs = report::render(
        &dir,
        &meta,
        &[r.series.unwrap()],
        &[(r.supervisor.clone(), r.metrics.clone())],
    )
    .unwrap();
    assert!(
        figs.iter()
            .all(|f| !f.file.contains("_wind") && !f.file.contains("_battery"))
    );
    assert_eq!(figs.len(), 2 + 5);
}

#[test]
fn decimation_keeps_every_extreme_and_bounds_the_points() {
    let n = 200_000;
    let x: Vec<f64> = (0..n).map(|i| i as f64 * 0.03).collect();
    let mut y: Vec<f32> = (0..n).map(|i| (i as f32 * 0.001).sin()).collect();
    y[123_457] = 25.0; // a one-sample spike
    y[7] = -30.0;
    y[99] = f32::NAN;
    let end = x[n - 1];
    let pts = draw::minmax(&x, &y, 1.0, 1.0, 0.0, end, 1000);
    assert!(pts.len() <= 2000, "{}", pts.len());
    let max = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    let min = pts.iter().map(|p| p.1).fold(f64::MAX, f64::min);
    assert_eq!((max, min), (25.0, -30.0));
    assert!(
        pts.windows(2).all(|w| w[1].0 >= w[0].0),
        "points stay in time order"
    );
    assert!(pts.iter().all(|p| p.1.is_finite()));
}

#[test]
fn hwb_plot_redraws_from_saved_traces_and_names_what_is_missing() {
    let (dir, _) = tiny_report("report_replot");
    std::fs::remove_dir_all(dir.join("figures")).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hwb"))
        .current_dir(root())
        .args(["plot", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        o.status.success(),
        "{stdout}{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(stdout.contains("drew 29 figures"), "{stdout}");
    assert_figure(&dir.join("figures/compare_output.png"), draw::SIZE);
    let md = std::fs::read_to_string(dir.join("summary.md")).unwrap();
    assert!(
        md.contains(
            "![plant output of every supervisor over the demand](figures/compare_output.png)"
        ),
        "{md}"
    );
    assert!(
        md.contains("| fo_tuned |") && md.contains("PJM score"),
        "{md}"
    );
    // A missing trace is a clear error naming the file.
    std::fs::remove_file(dir.join("traces/fo.csv")).unwrap();
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_hwb"))
        .args(["plot", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success());
    assert!(
        stderr.contains("traces/fo.csv") && stderr.contains("no trace"),
        "{stderr}"
    );
}

#[test]
fn compare_reports_carry_pjm_scores() {
    let sc = Scenario::load(&scenario("paper_charging")).unwrap();
    let inputs = build_inputs(&sc).unwrap();
    let score = |name: &str| {
        let r = workbench::run_entry(
            &sc,
            &inputs,
            sc.supervisor(name).unwrap(),
            &workbench::TraceSink::None,
        )
        .unwrap();
        (
            r.metrics.pjm_score.unwrap(),
            r.metrics.pjm_precision.unwrap(),
        )
    };
    // FO tracks the demand closely; the rule-based supervisor much less so.
    let (fo, fo_p) = score("fo_tuned");
    let (rule, rule_p) = score("rule");
    assert!(fo > 0.9 && fo > rule, "fo {fo} rule {rule}");
    assert!(fo_p > rule_p);
    // Too short for one window plus its shift range: absent, not zero.
    let tiny = Scenario::load(&scenario("tiny")).unwrap();
    let ti = build_inputs(&tiny).unwrap();
    let r = workbench::run_entry(
        &tiny,
        &ti,
        tiny.supervisor("rule").unwrap(),
        &workbench::TraceSink::None,
    )
    .unwrap();
    assert!(r.metrics.pjm_score.is_none());
}

/// A year at 1 s passes 2^24 s, where f32 steps by 2 s: times half a second apart late in such
/// a trace must still read as increasing (they were held as f32 and the trace was refused), and
/// keep their values.
#[test]
fn late_trace_times_half_a_second_apart_read_back_exactly() {
    let dir = tmp_dir("late_times");
    let path = dir.join("rule.csv");
    let header = "t_s,plant_kw,wind_available_kw,wind_kw,solar_available_kw,solar_kw,battery_kw,soc,\
                  wind_speed_mps,dni_w_m2,aoi_deg,compute_us,demand_kw";
    let times: Vec<f64> = (0..6).map(|k| 31_000_000.0 + 0.5 * k as f64).collect();
    let mut text = format!("{header}\n");
    for t in &times {
        text.push_str(&format!("{t},1,2,1,3,1,0,0.5,8,100,,5,2\n"));
    }
    std::fs::write(&path, text).unwrap();
    let s = Series::read_trace(&path, "rule").expect("a late trace was refused");
    assert_eq!(s.t_s, times);
    assert_eq!(s.len(), 6);
}
