//! Benchmark figures: the daily RMSE of each supervisor on a shared day axis, the CDFs of the
//! daily RMSE, and the paired differences against the reference with their intervals.

use super::*;

/// Daily values of each supervisor (`(name, values in day order)`), one line with markers per
/// supervisor over the day index; NaN days are skipped.
pub fn daily_lines(
    path: &Path,
    title: &str,
    y_desc: &str,
    days: &[String],
    series: &[(String, Vec<f64>)],
) -> Result<PathBuf> {
    let err = plot_err(path);
    let all: Vec<f64> = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .filter(|v| v.is_finite())
        .collect();
    let hi = all.iter().copied().fold(1e-9, f64::max) * 1.1;
    let n = days.len().max(1);
    let legend: Vec<(String, RGBColor, Mark)> = series
        .iter()
        .enumerate()
        .map(|(i, (s, _))| (s.clone(), draw::supervisor_colour(i), Mark::Line))
        .collect();
    with_png(path, draw::SIZE, |root| {
        let plot = frame(root, title, &legend)?;
        let mut chart = ChartBuilder::on(&plot)
            .margin(16)
            .margin_right(40)
            .x_label_area_size(110)
            .y_label_area_size(96)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), 0.0..hi)
            .map_err(&err)?;
        let label = |x: &f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                days.get(crate::num::floor_index(i, n - 1))
                    .cloned()
                    .unwrap_or_default()
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .x_desc("test day")
            .y_desc(y_desc)
            .x_labels(n.min(30))
            .x_label_formatter(&label)
            .axis_desc_style(font(draw::DESC_PX))
            .label_style(font(draw::TICK_PX))
            // After `label_style`, which would reset it: dates upright do not fit.
            .x_label_style(font(draw::TICK_PX - 4).transform(FontTransform::Rotate90))
            .y_label_formatter(&tick)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(&err)?;
        for (i, (_, v)) in series.iter().enumerate() {
            let c = draw::supervisor_colour(i);
            let pts: Vec<(f64, f64)> = v
                .iter()
                .enumerate()
                .filter(|(_, y)| y.is_finite())
                .map(|(d, y)| (d as f64, *y))
                .collect();
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), c.stroke_width(2)))
                .map_err(&err)?;
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 4, c.filled())))
                .map_err(&err)?;
        }
        Ok(())
    })
}

/// The CDFs of each supervisor's daily values (log x axis).
pub fn daily_cdf(
    path: &Path,
    title: &str,
    x_desc: &str,
    series: &[(String, Vec<f64>)],
) -> Result<PathBuf> {
    let floor = series
        .iter()
        .flat_map(|s| s.1.iter().copied())
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold(f64::INFINITY, f64::min)
        .min(1e9)
        * 0.8;
    let floor = if floor.is_finite() && floor > 0.0 {
        floor
    } else {
        1.0
    };
    let mut top = floor * 10.0;
    let mut legend = Vec::new();
    let mut curves = Vec::new();
    for (i, (s, v)) in series.iter().enumerate() {
        let mut x: Vec<f64> = v.iter().copied().filter(|y| y.is_finite()).collect();
        x.sort_by(f64::total_cmp);
        top = top.max(x.last().copied().unwrap_or(0.0) * 1.2);
        let c = draw::supervisor_colour(i);
        curves.push((cdf_points(&x, floor), c));
        legend.push((s.clone(), c, Mark::Line));
    }
    cdf_chart(
        path,
        title,
        &legend,
        (floor, top),
        (x_desc, "share of test days with a smaller value (%)"),
        &curves,
    )
}
