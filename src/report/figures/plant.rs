//! The per-supervisor figures: plant output, solar, wind and battery.

use super::*;

/// Per-supervisor figure 1: plant output and demand with the wind, solar and battery
/// contributions (the paper's "subsystem outputs").
pub fn outputs(path: &Path, meta: &FigureMeta, s: &Series) -> Result<PathBuf> {
    let err = plot_err(path);
    let ax = TimeAxis::new(meta.duration_s, &meta.start_utc).with_warmup(meta.warmup_s);
    with_png(path, draw::SIZE, |root| {
        let legend = vec![
            (s.reference_label(), DEMAND_RED, Mark::Dashed),
            ("plant output".to_string(), component::DEMAND, Mark::Line),
            ("wind".to_string(), component::WIND, Mark::Line),
            ("solar".to_string(), component::SOLAR, Mark::Line),
            (
                "battery (+ discharging)".to_string(),
                component::BATTERY,
                Mark::Line,
            ),
        ];
        let title = format!(
            "{} — {}: plant output and subsystem contributions",
            meta.scenario, s.supervisor
        );
        let plot = frame(root, &title, &legend)?;
        let y = range(
            &[
                &s.demand_kw,
                &s.plant_kw,
                &s.wind_kw,
                &s.solar_kw,
                &s.battery_kw,
            ],
            KW_PER_MW,
            true,
        );
        let mut chart = time_chart(&plot, path, &ax, y, "power (MW)", false, false)?;
        for (v, c) in [
            (&s.wind_kw, component::WIND),
            (&s.solar_kw, component::SOLAR),
            (&s.battery_kw, component::BATTERY),
        ] {
            chart
                .draw_series(segs(
                    decimated(s, v, &ax, KW_PER_MW),
                    line_style(c, Mark::Line),
                ))
                .map_err(&err)?;
        }
        chart
            .draw_series(segs(
                decimated(s, &s.plant_kw, &ax, KW_PER_MW),
                component::DEMAND.stroke_width(3),
            ))
            .map_err(&err)?;
        chart
            .draw_series(dashed(
                decimated(s, &s.demand_kw, &ax, KW_PER_MW),
                DEMAND_RED,
            ))
            .map_err(&err)?;
        Ok(())
    })
}

/// Per-supervisor figure 2: solar available vs delivered, with DNI and the angle of incidence
/// below on their own axes.
pub fn solar(path: &Path, meta: &FigureMeta, s: &Series) -> Result<PathBuf> {
    let err = plot_err(path);
    let ax = TimeAxis::new(meta.duration_s, &meta.start_utc).with_warmup(meta.warmup_s);
    with_png(path, draw::SIZE, |root| {
        let legend = vec![
            ("available".to_string(), component::SOLAR, Mark::Dashed),
            ("delivered".to_string(), component::SOLAR, Mark::Line),
            (
                "DNI (lower, left axis)".to_string(),
                component::WEATHER,
                Mark::Line,
            ),
            (
                "angle of incidence (lower, right axis)".to_string(),
                component::WEATHER2,
                Mark::Line,
            ),
        ];
        let plot = frame(
            root,
            &format!("{} — {}: solar farm", meta.scenario, s.supervisor),
            &legend,
        )?;
        let (upper, lower) = plot.split_vertically((plot.dim_in_pixel().1 as f64 * 0.6) as u32);
        let y = range(&[&s.solar_available_kw, &s.solar_kw], KW_PER_MW, true);
        let mut top = time_chart(&upper, path, &ax, y, "solar power (MW)", true, true)?;
        top.draw_series(segs(
            decimated(s, &s.solar_kw, &ax, KW_PER_MW),
            component::SOLAR.stroke_width(3),
        ))
        .map_err(&err)?;
        top.draw_series(dashed(
            decimated(s, &s.solar_available_kw, &ax, KW_PER_MW),
            RGBColor(150, 100, 0),
        ))
        .map_err(&err)?;
        let (_, dni_hi) = range(&[&s.dni_w_m2], 1.0, true);
        // The trace holds 0 while the sun is down: drawn as a gap, not as a perfect angle.
        let aoi: Vec<f32> = s
            .aoi_deg
            .iter()
            .zip(&s.solar_available_kw)
            .map(|(&a, &p)| {
                if a.is_finite() && a > 0.0 && a < 90.0 && p > 0.0 {
                    a
                } else {
                    f32::NAN
                }
            })
            .collect();
        let mut bottom = dual_time_chart(
            &lower,
            path,
            &ax,
            (0.0, dni_hi.max(1.0)),
            "DNI (W/m²)",
            (0.0, 90.0),
            "angle of incidence (°)",
        )?;
        bottom
            .draw_series(segs(
                decimated(s, &s.dni_w_m2, &ax, 1.0),
                component::WEATHER.stroke_width(2),
            ))
            .map_err(&err)?;
        // Night (no angle) breaks the line rather than joining across it.
        for seg in segments(&s.t_s, &aoi) {
            let pts = minmax(
                &s.t_s[seg.clone()],
                &aoi[seg],
                ax.unit_s,
                1.0,
                0.0,
                ax.end,
                COLUMNS,
            );
            bottom
                .draw_secondary_series(segs(pts, component::WEATHER2.stroke_width(2)))
                .map_err(&err)?;
        }
        Ok(())
    })
}

/// Index ranges of the finite runs of `v`.
fn segments(t: &[f64], v: &[f32]) -> Vec<std::ops::Range<usize>> {
    let n = t.len().min(v.len());
    let mut out = Vec::new();
    let mut start = None;
    for (i, x) in v.iter().enumerate().take(n) {
        match (x.is_finite(), start) {
            (true, None) => start = Some(i),
            (false, Some(s0)) => {
                out.push(s0..i);
                start = None;
            }
            _ => {}
        }
    }
    if let Some(s0) = start {
        out.push(s0..n);
    }
    out
}

/// Per-supervisor figure 3: wind available vs delivered, wind speed on the right axis.
pub fn wind(path: &Path, meta: &FigureMeta, s: &Series) -> Result<PathBuf> {
    let err = plot_err(path);
    let ax = TimeAxis::new(meta.duration_s, &meta.start_utc).with_warmup(meta.warmup_s);
    with_png(path, draw::SIZE, |root| {
        let legend = vec![
            ("available".to_string(), component::WIND, Mark::Dashed),
            ("delivered".to_string(), component::WIND, Mark::Line),
            (
                "ambient wind speed (right axis)".to_string(),
                component::WEATHER,
                Mark::Thin,
            ),
        ];
        let plot = frame(
            root,
            &format!("{} — {}: wind farm", meta.scenario, s.supervisor),
            &legend,
        )?;
        let y = range(&[&s.wind_available_kw, &s.wind_kw], KW_PER_MW, true);
        let v = range(&[&s.wind_speed_mps], 1.0, true);
        let mut chart = dual_time_chart(
            &plot,
            path,
            &ax,
            y,
            "wind power (MW)",
            v,
            "wind speed (m/s)",
        )?;
        chart
            .draw_secondary_series(segs(
                decimated(s, &s.wind_speed_mps, &ax, 1.0),
                component::WEATHER.stroke_width(1),
            ))
            .map_err(&err)?;
        chart
            .draw_series(segs(
                decimated(s, &s.wind_kw, &ax, KW_PER_MW),
                component::WIND.stroke_width(3),
            ))
            .map_err(&err)?;
        chart
            .draw_series(dashed(
                decimated(s, &s.wind_available_kw, &ax, KW_PER_MW),
                RGBColor(0, 60, 110),
            ))
            .map_err(&err)?;
        Ok(())
    })
}

/// Per-supervisor figure 4: battery power and SOC, with the SOC limits.
pub fn battery(path: &Path, meta: &FigureMeta, s: &Series) -> Result<PathBuf> {
    let err = plot_err(path);
    let ax = TimeAxis::new(meta.duration_s, &meta.start_utc).with_warmup(meta.warmup_s);
    let (lo, hi) = meta.soc_limits.unwrap_or((0.0, 1.0));
    with_png(path, draw::SIZE, |root| {
        let legend = vec![
            (
                "battery power (+ discharging, left axis)".to_string(),
                component::BATTERY,
                Mark::Line,
            ),
            (
                "SOC (right axis)".to_string(),
                component::DEMAND,
                Mark::Line,
            ),
            (
                format!("SOC limits {lo:.2}–{hi:.2}"),
                RGBColor(200, 0, 0),
                Mark::Dashed,
            ),
        ];
        let plot = frame(
            root,
            &format!("{} — {}: battery", meta.scenario, s.supervisor),
            &legend,
        )?;
        let y = range(&[&s.battery_kw], KW_PER_MW, true);
        let mut chart = dual_time_chart(
            &plot,
            path,
            &ax,
            y,
            "battery power (MW)",
            (0.0, 1.0),
            "state of charge",
        )?;
        chart
            .draw_series(segs(
                decimated(s, &s.battery_kw, &ax, KW_PER_MW),
                component::BATTERY.stroke_width(2),
            ))
            .map_err(&err)?;
        for limit in [lo, hi] {
            chart
                .draw_secondary_series(dashed(
                    vec![(0.0, limit), (ax.end, limit)],
                    RGBColor(200, 0, 0),
                ))
                .map_err(&err)?;
        }
        chart
            .draw_secondary_series(segs(
                decimated(s, &s.soc, &ax, 1.0),
                component::DEMAND.stroke_width(3),
            ))
            .map_err(&err)?;
        Ok(())
    })
}
