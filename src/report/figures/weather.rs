//! Figures of the downscaled weather's validation: measured against generated 1-min ramps, and
//! a measured day against a generated one.

use super::*;
use crate::downscale::fit::Validation;

/// Colours of the measured and generated curves of each validation day.
const PAIRS: [(RGBColor, RGBColor); 4] = [
    (RGBColor(20, 20, 20), RGBColor(200, 30, 30)),
    (RGBColor(30, 90, 200), RGBColor(240, 150, 20)),
    (RGBColor(20, 130, 60), RGBColor(150, 60, 200)),
    (RGBColor(110, 110, 110), RGBColor(0, 170, 190)),
];

/// Distribution of 1-min |ΔGHI|, measured and generated, for the first four out-of-sample
/// checks (each fitted on other days).
pub fn ramp_validation(path: &Path, all: &[Validation]) -> Result<PathBuf> {
    let floor = 0.1;
    let mut legend = Vec::new();
    let mut curves = Vec::new();
    let mut top: f64 = 10.0;
    for (v, (cm, cg)) in all.iter().zip(PAIRS) {
        for (label, ramps, c, mark) in [
            (
                format!("{} measured", v.label),
                &v.measured_ramps,
                cm,
                Mark::Line,
            ),
            (
                format!("generated (KS {:.3})", v.ks_1min),
                &v.generated_ramps,
                cg,
                Mark::Line,
            ),
        ] {
            let mut r = ramps.clone();
            r.sort_by(f64::total_cmp);
            top = top.max(r.last().copied().unwrap_or(0.0));
            curves.push((cdf_points(&r, floor), c));
            legend.push((label, c, mark));
        }
    }
    cdf_chart(
        path,
        "Downscaled irradiance — 1-min ramps, measured vs generated (each fitted on other days)",
        &legend,
        (floor, top * 1.5),
        (
            "|ΔGHI| over 1 min (W/m², log scale; below 0.1 drawn at 0.1)",
            "share of minutes with a smaller ramp (%)",
        ),
        &curves,
    )
}

/// A measured day against one generated realisation from its own 30-min means.
pub fn downscaled_day(path: &Path, v: &Validation) -> Result<PathBuf> {
    let err = plot_err(path);
    let (t, measured, generated) = &v.day;
    let t0 = t.first().copied().unwrap_or(0.0);
    let hours: Vec<f64> = t.iter().map(|x| (x - t0) / 3600.0).collect();
    let h_max = hours.last().copied().unwrap_or(1.0).max(1e-3);
    let top = measured
        .iter()
        .chain(generated)
        .fold(100.0, |a: f64, b| a.max(*b))
        * 1.1;
    let legend = vec![
        (format!("{} measured", v.label), PAIRS[0].0, Mark::Line),
        (
            "generated from its 30-min means".to_string(),
            PAIRS[0].1,
            Mark::Line,
        ),
    ];
    with_png(path, draw::SIZE, |root| {
        let plot = frame(
            root,
            "Downscaled irradiance — a measured day and a generated one",
            &legend,
        )?;
        let mut chart = ChartBuilder::on(&plot)
            .margin(16)
            .margin_right(40)
            .x_label_area_size(64)
            .y_label_area_size(96)
            .build_cartesian_2d(0.0..h_max, 0.0..top)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .x_desc(format!("hours from {}", crate::time::format_utc(t0)))
            .y_desc("GHI (W/m²)")
            .axis_desc_style(font(draw::DESC_PX))
            .label_style(font(draw::TICK_PX))
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(&err)?;
        for (ys, c, w) in [(measured, PAIRS[0].0, 2), (generated, PAIRS[0].1, 2)] {
            chart
                .draw_series(segs(
                    hours.iter().copied().zip(ys.iter().copied()),
                    c.stroke_width(w),
                ))
                .map_err(&err)?;
        }
        Ok(())
    })
}
