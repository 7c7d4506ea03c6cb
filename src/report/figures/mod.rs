//! The report's figures: the paper's per-supervisor set and the comparisons across supervisors.
//!
//! Every figure has a bold title, a legend strip of its own above the plot (so no legend covers
//! data), axis descriptions with units, and the time axis in minutes or hours. Long series are
//! decimated to min/max per pixel column ([`super::draw::minmax`]), never subsampled.

use super::draw::{self, PngFile, TimeAxis, component, minmax, plot_err, range};
use super::series::Series;
use crate::error::Result;
use crate::metrics::Metrics;
use plotters::chart::DualCoordChartContext;
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

mod benchmark;
mod compare;
mod plant;
mod weather;
pub use benchmark::*;
pub use compare::*;
pub use plant::*;
pub use weather::*;

/// What the figures need to know about the scenario.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FigureMeta {
    /// Scenario name.
    pub scenario: String,
    /// Start, ISO-8601.
    pub start_utc: String,
    /// Simulated duration, s.
    pub duration_s: f64,
    /// SOC limits, when there is a battery.
    pub soc_limits: Option<(f64, f64)>,
    /// Whether the plant has a wind farm.
    pub has_wind: bool,
    /// Whether the plant has a solar farm.
    pub has_solar: bool,
    /// The warm-up the metrics skip, s (shaded; reports from before it have none).
    #[serde(default)]
    pub warmup_s: f64,
}

/// How a legend entry is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mark {
    Line,
    Dashed,
    Thin,
}

const KW_PER_MW: f64 = 1000.0;
/// Demand over the black plant output in the per-supervisor figure: both stay visible where
/// they coincide.
const DEMAND_RED: RGBColor = RGBColor(200, 30, 30);

/// Axis tick label with as few decimals as the value needs (0, 2.5, 0.25, ...).
fn tick(v: &f64) -> String {
    let v = *v;
    for d in 0..4 {
        let s = format!("{v:.d$}");
        if let Ok(back) = s.parse::<f64>()
            && (back - v).abs() <= 1e-9 * v.abs().max(1.0)
        {
            return if s == "-0" { "0".into() } else { s };
        }
    }
    format!("{v:.3}")
}
/// Drawing columns for decimation: about the plot width in pixels.
const COLUMNS: usize = 1400;

fn font(px: u32) -> FontDesc<'static> {
    (draw::FONT, px).into_font()
}

/// The figure frame: white page, title, a centred legend strip; returns the plot area.
fn frame<'a>(
    root: &DrawingArea<BitMapBackend<'a>, Shift>,
    title: &str,
    legend: &[(String, RGBColor, Mark)],
) -> Result<DrawingArea<BitMapBackend<'a>, Shift>> {
    let e = |x: DrawingAreaErrorKind<_>| crate::error::Error::internal(format!("drawing: {x:?}"));
    root.fill(&WHITE).map_err(e)?;
    let root = root.margin(12, 0, 0, 0);
    // A title wider than the figure is set smaller until it fits (down to the tick size),
    // rather than cut at both edges.
    let room = root.dim_in_pixel().0.saturating_sub(32);
    let mut title_px = draw::TITLE_PX;
    while title_px > draw::TICK_PX
        && root
            .estimate_text_size(
                title,
                &TextStyle::from(font(title_px).style(FontStyle::Bold)),
            )
            .is_ok_and(|s| s.0 > room)
    {
        title_px -= 1;
    }
    let titled = root
        .titled(title, font(title_px).style(FontStyle::Bold))
        .map_err(e)?;
    // Entries on centred lines, wrapped when they do not fit the width.
    let f = font(draw::TICK_PX);
    let w = titled.dim_in_pixel().0;
    let widths: Vec<u32> = legend
        .iter()
        .map(|(l, _, _)| {
            titled
                .estimate_text_size(l, &TextStyle::from(f.clone()))
                .map_or(10 * l.len() as u32, |s| s.0)
                + 56
        })
        .collect();
    let mut lines: Vec<Vec<usize>> = vec![Vec::new()];
    let mut used = 0;
    for (i, wd) in widths.iter().enumerate() {
        let line = lines.last_mut().expect("one line");
        if !line.is_empty() && used + wd > w.saturating_sub(40) {
            lines.push(vec![i]);
            used = *wd;
        } else {
            line.push(i);
            used += wd;
        }
    }
    const LINE_PX: u32 = 36;
    let (strip, plot) = titled.split_vertically(LINE_PX * lines.len() as u32 + 10);
    for (row, line) in lines.iter().enumerate() {
        let total: u32 = line.iter().map(|&i| widths[i]).sum();
        let mut x = (w.saturating_sub(total) / 2) as i32;
        let y = (LINE_PX * row as u32 + LINE_PX / 2 + 4) as i32;
        for &i in line {
            let (label, colour, mark) = &legend[i];
            let style = match mark {
                Mark::Thin => colour.stroke_width(2),
                _ => colour.stroke_width(4),
            };
            match mark {
                Mark::Dashed => {
                    for k in 0..3 {
                        let x0 = x + k * 12;
                        strip
                            .draw(&PathElement::new(vec![(x0, y), (x0 + 7, y)], style))
                            .map_err(e)?;
                    }
                }
                _ => strip
                    .draw(&PathElement::new(vec![(x, y), (x + 34, y)], style))
                    .map_err(e)?,
            }
            strip
                .draw(&Text::new(label.clone(), (x + 42, y - 11), f.clone()))
                .map_err(e)?;
            x += widths[i] as i32;
        }
    }
    Ok(plot)
}

/// A polyline drawn as a [`draw::Stroke`] (plotters joins wide polylines with miters, which
/// shoot far out of the plot at the sharp reversals min/max decimation produces, and fills each
/// wide segment as a polygon, which is slow).
fn segs<I: IntoIterator<Item = (f64, f64)>>(points: I, style: ShapeStyle) -> [draw::Stroke; 1] {
    let c = style.color.to_rgba();
    [draw::Stroke::new(
        points.into_iter().collect(),
        RGBColor(c.0, c.1, c.2),
        style.stroke_width,
    )]
}

fn line_style(c: RGBColor, mark: Mark) -> ShapeStyle {
    match mark {
        Mark::Thin => c.stroke_width(1),
        _ => c.stroke_width(2),
    }
}

/// Type of a drawing area of the figures.
type Area<'b> = DrawingArea<BitMapBackend<'b>, Shift>;
/// A chart with time on x and one y axis.
type TimeChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
/// A chart with time on x and a second y axis on the right.
type DualChart<'a, 'b> = DualCoordChartContext<
    'a,
    BitMapBackend<'b>,
    Cartesian2d<RangedCoordf64, RangedCoordf64>,
    Cartesian2d<RangedCoordf64, RangedCoordf64>,
>;

/// Draws a figure of `size` px into `path` through `body`: fonts registered, the PNG written
/// under a temporary name and moved into place only when complete.
fn with_png(
    path: &Path,
    size: (u32, u32),
    body: impl FnOnce(&Area) -> Result<()>,
) -> Result<PathBuf> {
    draw::register_fonts();
    let png = PngFile::new(path)?;
    let mut rgb = vec![255u8; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        body(&root)?;
        root.present().map_err(plot_err(path))?;
    }
    let bytes = draw::encode_png(&rgb, size).map_err(plot_err(path))?;
    std::fs::write(png.tmp(), bytes).map_err(|e| crate::error::Error::io(png.tmp(), &e))?;
    png.commit()
}

/// A time chart on `area`: y range and description, the x description unless `bare_x`, and a
/// right gutter as wide as a secondary axis when `gutter` (so stacked panels line up).
fn time_chart<'a, 'b>(
    area: &'a Area<'b>,
    path: &Path,
    ax: &TimeAxis,
    (y0, y1): (f64, f64),
    y_desc: &str,
    bare_x: bool,
    gutter: bool,
) -> Result<TimeChart<'a, 'b>> {
    let err = plot_err(path);
    let mut chart = ChartBuilder::on(area)
        .margin(16)
        .margin_right(if gutter { 40 + 96 } else { 40 })
        .x_label_area_size(if bare_x { 30 } else { 64 })
        .y_label_area_size(96)
        .build_cartesian_2d(0.0..ax.end, y0..y1)
        .map_err(&err)?;
    let mut mesh = chart.configure_mesh();
    if !bare_x {
        mesh.x_desc(ax.label.as_str());
    }
    mesh.x_labels(ax.ticks)
        .y_desc(y_desc)
        .axis_desc_style(font(draw::DESC_PX))
        .label_style(font(draw::TICK_PX))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(&err)?;
    shade_warmup(&mut chart, ax, (y0, y1), path)?;
    Ok(chart)
}

/// Shades the warm-up (not scored) at the start of a time chart.
fn shade_warmup<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    ax: &TimeAxis,
    (y0, y1): (f64, f64),
    path: &Path,
) -> Result<()> {
    if ax.warmup > 0.0 {
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(0.0, y0), (ax.warmup.min(ax.end), y1)],
                RGBColor(215, 215, 215).mix(0.45).filled(),
            )))
            .map_err(plot_err(path))?;
    }
    Ok(())
}

/// A time chart with a secondary y axis on the right.
fn dual_time_chart<'a, 'b>(
    area: &'a Area<'b>,
    path: &Path,
    ax: &TimeAxis,
    (y0, y1): (f64, f64),
    y_desc: &str,
    (z0, z1): (f64, f64),
    z_desc: &str,
) -> Result<DualChart<'a, 'b>> {
    let err = plot_err(path);
    let mut chart = ChartBuilder::on(area)
        .margin(16)
        .margin_right(40)
        .x_label_area_size(64)
        .y_label_area_size(96)
        .right_y_label_area_size(96)
        .build_cartesian_2d(0.0..ax.end, y0..y1)
        .map_err(&err)?
        .set_secondary_coord(0.0..ax.end, z0..z1);
    chart
        .configure_mesh()
        .x_desc(ax.label.as_str())
        .x_labels(ax.ticks)
        .y_desc(y_desc)
        .axis_desc_style(font(draw::DESC_PX))
        .label_style(font(draw::TICK_PX))
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(&err)?;
    chart
        .configure_secondary_axes()
        .y_desc(z_desc)
        .axis_desc_style(font(draw::DESC_PX))
        .label_style(font(draw::TICK_PX))
        .y_label_formatter(&tick)
        .draw()
        .map_err(&err)?;
    shade_warmup(&mut chart, ax, (y0, y1), path)?;
    Ok(chart)
}

/// `v` over time, decimated for drawing, scaled by `scale`.
fn decimated(s: &Series, v: &[f32], ax: &TimeAxis, scale: f64) -> Vec<(f64, f64)> {
    minmax(&s.t_s, v, ax.unit_s, scale, 0.0, ax.end, COLUMNS)
}

/// A dashed line, 2 px wide: dashes of 10 px, gaps of 6 px along it.
fn dashed(points: Vec<(f64, f64)>, c: RGBColor) -> [draw::Stroke; 1] {
    [draw::Stroke::new(points, c, 2).dashed(10.0, 6.0)]
}
