//! The comparison figures across supervisors, and the sweeps' box plots and heat maps.

use super::*;

/// Legend entries, one line per supervisor in its colour.
fn supervisor_legend(all: &[Coloured]) -> Vec<(String, RGBColor, Mark)> {
    all.iter()
        .map(|(s, c)| (s.supervisor.clone(), *c, Mark::Line))
        .collect()
}

/// A supervisor's series with its report colour.
pub type Coloured<'a> = (&'a Series, RGBColor);

/// Comparison figure 5: every supervisor's plant output over the demand.
pub fn compare_output(path: &Path, meta: &FigureMeta, all: &[Coloured]) -> Result<PathBuf> {
    let err = plot_err(path);
    let ax = TimeAxis::new(meta.duration_s, &meta.start_utc).with_warmup(meta.warmup_s);
    with_png(path, draw::SIZE, |root| {
        let label = all
            .first()
            .map_or("demand".into(), |(s, _)| s.reference_label());
        let mut legend = vec![(label, component::DEMAND, Mark::Dashed)];
        legend.extend(supervisor_legend(all));
        let plot = frame(
            root,
            &format!("{} — plant output of every supervisor", meta.scenario),
            &legend,
        )?;
        let mut vals: Vec<&[f32]> = all.iter().map(|(s, _)| s.plant_kw.as_slice()).collect();
        if let Some((s, _)) = all.first() {
            vals.push(&s.demand_kw);
        }
        let mut chart = time_chart(
            &plot,
            path,
            &ax,
            range(&vals, KW_PER_MW, false),
            "power (MW)",
            false,
            false,
        )?;
        for (s, c) in all {
            chart
                .draw_series(segs(
                    decimated(s, &s.plant_kw, &ax, KW_PER_MW),
                    c.stroke_width(2),
                ))
                .map_err(&err)?;
        }
        if let Some((s, _)) = all.first() {
            chart
                .draw_series(dashed(
                    decimated(s, &s.demand_kw, &ax, KW_PER_MW),
                    component::DEMAND,
                ))
                .map_err(&err)?;
        }
        Ok(())
    })
}

/// Comparison figure 6: tracking error (plant − demand) over time.
pub fn compare_error(path: &Path, meta: &FigureMeta, all: &[Coloured]) -> Result<PathBuf> {
    let err = plot_err(path);
    let ax = TimeAxis::new(meta.duration_s, &meta.start_utc).with_warmup(meta.warmup_s);
    with_png(path, draw::SIZE, |root| {
        let plot = frame(
            root,
            &format!("{} — tracking error (plant output − demand)", meta.scenario),
            &supervisor_legend(all),
        )?;
        let errors: Vec<Vec<f32>> = all
            .iter()
            .map(|(s, _)| (0..s.len()).map(|i| s.error_kw(i)).collect())
            .collect();
        let refs: Vec<&[f32]> = errors.iter().map(|v| v.as_slice()).collect();
        let mut chart = time_chart(
            &plot,
            path,
            &ax,
            range(&refs, KW_PER_MW, true),
            "tracking error (MW)",
            false,
            false,
        )?;
        chart
            .draw_series(segs(vec![(0.0, 0.0), (ax.end, 0.0)], BLACK.stroke_width(1)))
            .map_err(&err)?;
        for ((s, c), e) in all.iter().zip(&errors) {
            chart
                .draw_series(segs(decimated(s, e, &ax, KW_PER_MW), c.stroke_width(2)))
                .map_err(&err)?;
        }
        Ok(())
    })
}

/// Points of the empirical CDF of sorted `v` (2 000 quantiles and the extremes: exact at the
/// resolution drawn), values below `floor` drawn at `floor`, shares in %.
pub(super) fn cdf_points(v: &[f64], floor: f64) -> Vec<(f64, f64)> {
    let n = v.len();
    if n == 0 {
        return Vec::new();
    }
    let k = 2000.min(n);
    let mut pts = vec![(v[0].max(floor), 0.0)];
    pts.extend((0..=k).map(|j| {
        let idx = ((n - 1) * j) / k;
        (v[idx].max(floor), 100.0 * (idx + 1) as f64 / n as f64)
    }));
    pts
}

/// A distribution chart: log x from `floor` to `top`, share in % on y, one CDF per supervisor.
pub(super) fn cdf_chart(
    path: &Path,
    title: &str,
    legend: &[(String, RGBColor, Mark)],
    (floor, top): (f64, f64),
    (x_desc, y_desc): (&str, &str),
    curves: &[(Vec<(f64, f64)>, RGBColor)],
) -> Result<PathBuf> {
    let err = plot_err(path);
    with_png(path, draw::SIZE, |root| {
        let plot = frame(root, title, legend)?;
        let mut chart = ChartBuilder::on(&plot)
            .margin(16)
            .margin_right(40)
            .x_label_area_size(64)
            .y_label_area_size(96)
            .build_cartesian_2d((floor..top).log_scale(), 0.0..100.0)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .x_desc(x_desc)
            .y_desc(y_desc)
            .axis_desc_style(font(draw::DESC_PX))
            .label_style(font(draw::TICK_PX))
            .x_label_formatter(&|v| format_log_tick(*v))
            .y_label_formatter(&tick)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(&err)?;
        for (pts, c) in curves {
            chart
                .draw_series(segs(pts.iter().copied(), c.stroke_width(3)))
                .map_err(&err)?;
        }
        Ok(())
    })
}

/// Comparison figure 7: distribution of |tracking error| (empirical CDF, log axis).
pub fn error_cdf(path: &Path, meta: &FigureMeta, all: &[Coloured]) -> Result<PathBuf> {
    // Below 1 kW an error is drawn at 1 kW (the axis floor).
    let floor_mw = 1e-3;
    let curves: Vec<(Vec<(f64, f64)>, RGBColor)> = all
        .iter()
        .map(|(s, c)| {
            let mut e: Vec<f64> = (0..s.len())
                .map(|i| (s.error_kw(i) as f64).abs() / KW_PER_MW)
                .filter(|v| v.is_finite())
                .collect();
            e.sort_by(f64::total_cmp);
            (cdf_points(&e, floor_mw), *c)
        })
        .collect();
    let hi = curves
        .iter()
        .flat_map(|c| c.0.iter())
        .map(|p| p.0)
        .fold(floor_mw * 10.0, f64::max)
        * 1.5;
    cdf_chart(
        path,
        &format!("{} — distribution of the tracking error", meta.scenario),
        &supervisor_legend(all),
        (floor_mw, hi),
        (
            "|plant output − demand| (MW, log scale; below 1 kW drawn at 1 kW)",
            "share of time with a smaller error (%)",
        ),
        &curves,
    )
}

/// Tick label of a log axis: no trailing zeros, no exponent for ordinary magnitudes.
fn format_log_tick(v: f64) -> String {
    if v >= 1.0 {
        format!("{v:.0}")
    } else {
        let s = format!("{v:.6}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    }
}

/// Comparison figure 8: RMSE, shortfall, curtailment and battery cycles, one bar per supervisor.
pub fn metrics_bars(
    path: &Path,
    meta: &FigureMeta,
    rows: &[(String, &Metrics, RGBColor)],
) -> Result<PathBuf> {
    let err = plot_err(path);
    with_png(path, (1600, 1000), |root| {
        let legend: Vec<_> = rows
            .iter()
            .map(|(n, _, c)| (n.clone(), *c, Mark::Line))
            .collect();
        let plot = frame(
            root,
            &format!("{} — metrics of every supervisor", meta.scenario),
            &legend,
        )?;
        let panels = plot.split_evenly((2, 2));
        type Get = fn(&Metrics) -> f64;
        let specs: [(&str, Get); 4] = [
            ("tracking RMSE (MW)", |m| m.rmse_kw / KW_PER_MW),
            ("shortfall (MWh)", |m| m.shortfall_mwh),
            ("curtailment (MWh)", |m| m.curtailment_mwh),
            ("battery equivalent full cycles", |m| m.battery_cycles),
        ];
        let n = rows.len();
        let names: Vec<String> = rows.iter().map(|(n, _, _)| n.clone()).collect();
        for (area, (label, get)) in panels.iter().zip(specs) {
            let vals: Vec<f64> = rows.iter().map(|(_, m, _)| get(m)).collect();
            let vmax = vals
                .iter()
                .cloned()
                .filter(|v| v.is_finite())
                .fold(0.0, f64::max);
            let xmax = if vmax > 0.0 { vmax * 1.25 } else { 1.0 };
            let mut chart = ChartBuilder::on(area)
                .caption(label, font(draw::DESC_PX))
                .margin(18)
                .x_label_area_size(44)
                .y_label_area_size(230)
                .build_cartesian_2d(0.0..xmax, (0..n.saturating_sub(1)).into_segmented())
                .map_err(&err)?;
            chart
                .configure_mesh()
                .disable_y_mesh()
                .label_style(font(draw::TICK_PX))
                .y_labels(n)
                .y_label_formatter(&|seg| match seg {
                    SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
                    _ => String::new(),
                })
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(&err)?;
            chart
                .draw_series(
                    Histogram::horizontal(&chart)
                        .style_func(|seg, _| {
                            let i = match seg {
                                SegmentValue::Exact(i) | SegmentValue::CenterOf(i) => *i,
                                SegmentValue::Last => 0,
                            };
                            rows.get(i).map_or(BLACK, |r| r.2).filled()
                        })
                        .margin(10)
                        .data(
                            vals.iter()
                                .enumerate()
                                .map(|(i, v)| (i, if v.is_finite() { *v } else { 0.0 })),
                        ),
                )
                .map_err(&err)?;
            chart
                .draw_series(vals.iter().enumerate().map(|(i, v)| {
                    Text::new(
                        format_value(*v),
                        (v.max(0.0) + 0.01 * xmax, SegmentValue::CenterOf(i)),
                        font(draw::TICK_PX),
                    )
                }))
                .map_err(&err)?;
        }
        Ok(())
    })
}

/// A bar's value label with 3–4 significant digits.
fn format_value(v: f64) -> String {
    if !v.is_finite() {
        "–".into()
    } else if v == 0.0 {
        "0".into()
    } else if v.abs() >= 100.0 {
        format!("{v:.0}")
    } else if v.abs() >= 10.0 {
        format!("{v:.1}")
    } else if v.abs() >= 1.0 {
        format!("{v:.2}")
    } else if v.abs() >= 0.01 {
        format!("{v:.3}")
    } else {
        format!("{v:.5}")
    }
}

/// Comparison figure 9: supervisor compute time per decision — its distribution on a log axis
/// (every decision counts; the right end of a curve is the slowest decision).
pub fn compute(path: &Path, meta: &FigureMeta, all: &[Coloured]) -> Result<PathBuf> {
    let sorted: Vec<Vec<f64>> = all
        .iter()
        .map(|(s, _)| {
            let mut v: Vec<f64> = s
                .compute_us
                .iter()
                .filter(|x| x.is_finite())
                .map(|&x| x as f64)
                .collect();
            v.sort_by(f64::total_cmp);
            v
        })
        .collect();
    // The timer resolves tens of ns; a zero reading is drawn at the axis floor.
    let positive = sorted.iter().flatten().filter(|&&x| x > 0.0);
    let lo = positive.clone().cloned().fold(f64::INFINITY, f64::min);
    let hi = positive.cloned().fold(0.0f64, f64::max);
    let (lo, hi) = if lo.is_finite() {
        (lo, hi)
    } else {
        (0.01, 1.0)
    };
    let floor = lo / 2.0;
    let top = (hi * 2.0).max(floor * 10.0);
    let legend: Vec<_> = all
        .iter()
        .zip(&sorted)
        .map(|((s, c), v)| {
            let q = |p: f64| {
                v.get(((v.len().max(1) - 1) as f64 * p).round() as usize)
                    .copied()
                    .unwrap_or(f64::NAN)
            };
            (
                format!(
                    "{} (median {}, p99 {}, max {})",
                    s.supervisor,
                    format_us(q(0.5)),
                    format_us(q(0.99)),
                    format_us(q(1.0))
                ),
                *c,
                Mark::Line,
            )
        })
        .collect();
    let curves: Vec<(Vec<(f64, f64)>, RGBColor)> = all
        .iter()
        .zip(&sorted)
        .map(|((_, c), v)| (cdf_points(v, floor), *c))
        .collect();
    cdf_chart(
        path,
        &format!("{} — supervisor compute time per decision", meta.scenario),
        &legend,
        (floor, top),
        (
            "compute time per decision (µs, log scale)",
            "share of decisions taking less (%)",
        ),
        &curves,
    )
}

fn format_us(v: f64) -> String {
    if !v.is_finite() {
        "–".into()
    } else if v >= 1000.0 {
        format!("{:.1} ms", v / 1000.0)
    } else if v >= 1.0 {
        format!("{v:.1} µs")
    } else {
        format!("{:.0} ns", v * 1000.0)
    }
}

/// One box of a box plot: whiskers at p5 and p95, box p25–p75, median line, mean marker (a sweep's;
/// other uses say what their quantities are).
#[derive(Debug, Clone)]
pub struct BoxStats {
    /// Label (supervisor).
    pub label: String,
    /// Colour.
    pub colour: RGBColor,
    /// p5, p25, median, p75, p95, mean.
    pub q: [f64; 6],
    /// Runs.
    pub n: usize,
}

/// A box plot of one metric across supervisors (sweeps).
/// `legend` names the colours (supervisors); each box's `label` is its axis label;
/// `legend_note` (the x description) says what the box, line and whiskers are.
pub fn boxplot(
    path: &Path,
    title: &str,
    y_desc: &str,
    boxes: &[BoxStats],
    legend: &[(String, RGBColor)],
    legend_note: &str,
) -> Result<PathBuf> {
    let err = plot_err(path);
    with_png(path, draw::SIZE, |root| {
        let legend: Vec<_> = legend
            .iter()
            .map(|(l, c)| (l.clone(), *c, Mark::Line))
            .collect();
        let plot = frame(root, title, &legend)?;
        let vals: Vec<f64> = boxes
            .iter()
            .flat_map(|b| b.q)
            .filter(|v| v.is_finite())
            .collect();
        // Zero is always on the axis (a paired difference is read against it); room is added
        // above the top and below a negative bottom (a bottom at zero stays the axis).
        let lo = vals.iter().copied().fold(f64::INFINITY, f64::min).min(0.0);
        let hi = vals
            .iter()
            .copied()
            .fold(f64::NEG_INFINITY, f64::max)
            .max(0.0);
        let (lo, hi) = if hi.is_finite() && lo.is_finite() && hi > lo {
            let pad = 0.08 * (hi - lo);
            (if lo < 0.0 { lo - pad } else { lo }, hi + pad)
        } else {
            (0.0, 1.0)
        };
        let n = boxes.len();
        // Labels wider than a box's slot (long supervisor names, many boxes) go on two rows,
        // alternating, instead of running into each other.
        let slot_px =
            plot.dim_in_pixel().0.saturating_sub(166) / u32::try_from(n.max(1)).unwrap_or(1);
        let label_style = TextStyle::from(font(draw::TICK_PX));
        let stagger = boxes.iter().any(|b| {
            plot.estimate_text_size(&b.label, &label_style)
                .is_ok_and(|s| s.0 + 12 > slot_px)
        });
        let names: Vec<String> = if stagger {
            vec![String::new(); n]
        } else {
            boxes.iter().map(|b| b.label.clone()).collect()
        };
        let mut chart = ChartBuilder::on(&plot)
            .margin(16)
            .margin_right(40)
            .x_label_area_size(if stagger { 100 } else { 64 })
            .y_label_area_size(110)
            .build_cartesian_2d(-0.5..(n as f64 - 0.5), lo..hi)
            .map_err(&err)?;
        if stagger {
            use plotters::style::text_anchor::{HPos, Pos, VPos};
            let centred = label_style.pos(Pos::new(HPos::Center, VPos::Top));
            // Two rows give each label two slots, and no more than twice its distance to the
            // figure's edge (the outer boxes' labels are centred near it); a label wider still
            // is cut, marked "…".
            let width = root.dim_in_pixel().0;
            for (i, b) in boxes.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(i as f64, lo));
                let row = i32::from(i % 2 == 1);
                let to_edge = u32::try_from(px)
                    .unwrap_or(0)
                    .min(width.saturating_sub(u32::try_from(px).unwrap_or(0)));
                let room = (2 * slot_px).min(2 * to_edge).saturating_sub(12);
                let mut label = b.label.clone();
                while label.chars().count() > 2
                    && plot
                        .estimate_text_size(&label, &label_style)
                        .is_ok_and(|s| s.0 > room)
                {
                    if label.ends_with('…') {
                        label.pop();
                    }
                    label.pop();
                    label.push('…');
                }
                root.draw(&Text::new(label, (px, py + 8 + 30 * row), centred.clone()))
                    .map_err(|e| crate::error::Error::internal(format!("drawing: {e:?}")))?;
            }
        }
        chart
            .configure_mesh()
            .disable_x_mesh()
            .x_labels(n.max(1))
            .x_label_formatter(&|x| {
                let i = x.round();
                if (x - i).abs() < 1e-6 && i >= 0.0 {
                    names.get(i as usize).cloned().unwrap_or_default()
                } else {
                    String::new()
                }
            })
            .x_desc(legend_note)
            .y_desc(y_desc)
            .axis_desc_style(font(draw::DESC_PX))
            .label_style(font(draw::TICK_PX))
            .y_label_formatter(&tick)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(&err)?;
        if lo < 0.0 {
            chart
                .draw_series(std::iter::once(PathElement::new(
                    vec![(-0.5, 0.0), (n as f64 - 0.5, 0.0)],
                    RGBColor(90, 90, 90).stroke_width(2),
                )))
                .map_err(&err)?;
        }
        for (i, b) in boxes.iter().enumerate() {
            let x = i as f64;
            let [p5, p25, med, p75, p95, mean] = b.q;
            if !med.is_finite() {
                continue;
            }
            let w = 0.3;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x - w, p25), (x + w, p75)],
                    b.colour.mix(0.35).filled(),
                )))
                .map_err(&err)?;
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x - w, p25), (x + w, p75)],
                    b.colour.stroke_width(2),
                )))
                .map_err(&err)?;
            for seg in [
                vec![(x - w, med), (x + w, med)],
                vec![(x, p75), (x, p95)],
                vec![(x, p5), (x, p25)],
                vec![(x - w / 2.0, p95), (x + w / 2.0, p95)],
                vec![(x - w / 2.0, p5), (x + w / 2.0, p5)],
            ] {
                chart
                    .draw_series(std::iter::once(PathElement::new(
                        seg,
                        BLACK.stroke_width(2),
                    )))
                    .map_err(&err)?;
            }
            chart
                .draw_series(std::iter::once(Circle::new((x, mean), 6, BLACK.filled())))
                .map_err(&err)?;
        }
        Ok(())
    })
}

/// A heat map of `values[iy][ix]` over two parameter grids, each cell labelled with its value.
pub fn heatmap(
    path: &Path,
    title: &str,
    (x_key, xs): (&str, &[f64]),
    (y_key, ys): (&str, &[f64]),
    values: &[Vec<f64>],
    value_desc: &str,
) -> Result<PathBuf> {
    let err = plot_err(path);
    let finite: Vec<f64> = values
        .iter()
        .flatten()
        .copied()
        .filter(|v| v.is_finite())
        .collect();
    let vmin = finite.iter().copied().fold(f64::INFINITY, f64::min);
    let vmax = finite.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    // Low (good) values light, high values dark: a sequential blue ramp.
    let colour = |v: f64| {
        if !v.is_finite() {
            return RGBColor(220, 220, 220);
        }
        let t = if vmax > vmin {
            (v - vmin) / (vmax - vmin)
        } else {
            0.0
        };
        let lerp = |a: f64, b: f64| (a + (b - a) * t).round() as u8;
        RGBColor(lerp(239.0, 8.0), lerp(243.0, 48.0), lerp(255.0, 107.0))
    };
    with_png(path, draw::SIZE, |root| {
        let legend = vec![(
            format!(
                "{value_desc}: light {} … dark {}",
                format_value(vmin),
                format_value(vmax)
            ),
            RGBColor(8, 48, 107),
            Mark::Line,
        )];
        let plot = frame(root, title, &legend)?;
        let (nx, ny) = (xs.len(), ys.len());
        let mut chart = ChartBuilder::on(&plot)
            .margin(16)
            .margin_right(40)
            .x_label_area_size(64)
            .y_label_area_size(110)
            .build_cartesian_2d(-0.5..(nx as f64 - 0.5), -0.5..(ny as f64 - 0.5))
            .map_err(&err)?;
        let label_at = |vals: &[f64], x: f64| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                vals.get(i as usize).map_or(String::new(), tick)
            } else {
                String::new()
            }
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(nx.max(1))
            .y_labels(ny.max(1))
            .x_label_formatter(&|x| label_at(xs, *x))
            .y_label_formatter(&|y| label_at(ys, *y))
            .x_desc(x_key)
            .y_desc(y_key)
            .axis_desc_style(font(draw::DESC_PX))
            .label_style(font(draw::TICK_PX))
            .draw()
            .map_err(&err)?;
        for (iy, row) in values.iter().enumerate() {
            for (ix, v) in row.iter().enumerate() {
                let (x, y) = (ix as f64, iy as f64);
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x - 0.5, y - 0.5), (x + 0.5, y + 0.5)],
                        colour(*v).filled(),
                    )))
                    .map_err(&err)?;
                let dark = vmax > vmin && (v - vmin) / (vmax - vmin) > 0.5;
                let text_colour = if dark { WHITE } else { BLACK };
                chart
                    .draw_series(std::iter::once(Text::new(
                        format_value(*v),
                        (x - 0.15, y + 0.05),
                        font(draw::TICK_PX).color(&text_colour),
                    )))
                    .map_err(&err)?;
            }
        }
        Ok(())
    })
}
