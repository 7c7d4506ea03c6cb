//! Sweep figures: box plots of RMSE and shortfall per supervisor, and for a supervisor with a
//! two-parameter grid a heat map of its median RMSE over the grid.

use super::Sweep;
use super::summary::{Row, groups, stats};
use crate::error::Result;
use crate::report::draw;
use crate::report::figures::{self, BoxStats};
use std::path::{Path, PathBuf};

/// Draws the sweep's figures into `dir/figures/`.
pub fn draw(dir: &Path, sweep: &Sweep, header: &[String], rows: &[Row]) -> Result<Vec<PathBuf>> {
    let fig_dir = dir.join("figures");
    let gs = groups(header, rows);
    let sups: Vec<String> = gs
        .iter()
        .filter(|((_, a, _), _)| a == "all")
        .map(|((s, _, _), _)| s.clone())
        .collect();
    let mut out = Vec::new();
    for (metric, desc, file) in [
        ("rmse_kw", "tracking RMSE (kW)", "box_rmse.png"),
        ("shortfall_mwh", "shortfall (MWh)", "box_shortfall.png"),
    ] {
        // The boxes are drawn from the summary's groups: the metric must be one it collects.
        let metric = crate::metrics::defs::require(metric, |d| d.summary, "the box plots")?;
        // One box per supervisor, or per forecast spread for a supervisor swept over spreads.
        let mut boxes: Vec<BoxStats> = Vec::new();
        let mut legend = Vec::new();
        for (i, sup) in sups.iter().enumerate() {
            let by_spread: Vec<_> = gs
                .iter()
                .filter(|((s, a, _), _)| s == sup && a == "forecast_spread")
                .collect();
            let chosen: Vec<_> = if by_spread.is_empty() {
                gs.iter()
                    .filter(|((s, a, _), _)| s == sup && a == "all")
                    .collect()
            } else {
                by_spread
            };
            let runs: usize = chosen
                .iter()
                .map(|(_, ms)| ms.get(metric).map_or(0, Vec::len))
                .sum();
            let what = if chosen.len() > 1 {
                ", a box per forecast spread"
            } else {
                ""
            };
            legend.push((
                format!("{sup} ({runs} runs{what})"),
                draw::supervisor_colour(i),
            ));
            for ((s, a, v), ms) in chosen {
                let st = stats(ms.get(metric).map_or(&[][..], |v| v.as_slice()));
                boxes.push(BoxStats {
                    label: if a == "all" {
                        s.clone()
                    } else {
                        format!("spread {v}")
                    },
                    colour: draw::supervisor_colour(i),
                    q: [st.p5, st.p25, st.median, st.p75, st.p95, st.mean],
                    n: st.n,
                });
            }
        }
        let title = format!("sweep {} — {desc} over runs", sweep.name);
        out.push(figures::boxplot(
            &fig_dir.join(file),
            &title,
            desc,
            &boxes,
            &legend,
            "box p25–p75, line median, whiskers p5–p95, dot mean",
        )?);
    }
    // Heat maps for supervisors swept over exactly two parameters.
    let col = |name: &str| header.iter().position(|h| h == name);
    for s in &sups {
        let keys: Vec<&super::ParamAxis> = sweep
            .spec
            .axes
            .param
            .iter()
            .filter(|p| &p.supervisor == s)
            .collect();
        if keys.len() != 2 {
            continue;
        }
        let (kx, ky) = (keys[0], keys[1]);
        let (cx, cy, cr) = (
            col(&format!("param:{s}:{}", kx.key)),
            col(&format!("param:{s}:{}", ky.key)),
            col(crate::metrics::defs::require("rmse_kw", |d| d.runs, "the heat maps")?),
        );
        let (Some(cx), Some(cy), Some(cr)) = (cx, cy, cr) else {
            continue;
        };
        let values: Vec<Vec<f64>> = ky
            .values
            .iter()
            .map(|vy| {
                kx.values
                    .iter()
                    .map(|vx| {
                        let cell: Vec<f64> = rows
                            .iter()
                            .filter(|r| {
                                &r.cells[1] == s
                                    && r.cells[cx].parse::<f64>().ok() == Some(*vx)
                                    && r.cells[cy].parse::<f64>().ok() == Some(*vy)
                            })
                            .filter_map(|r| r.cells[cr].parse::<f64>().ok())
                            .collect();
                        stats(&cell).median
                    })
                    .collect()
            })
            .collect();
        let title = format!(
            "sweep {} — {s}: median RMSE over the {} × {} grid",
            sweep.name, kx.key, ky.key
        );
        let file = fig_dir.join(format!(
            "heat_{}.png",
            s.replace(
                |c: char| !c.is_ascii_alphanumeric() && c != '_' && c != '-',
                "_"
            )
        ));
        out.push(figures::heatmap(
            &file,
            &title,
            (&kx.key, &kx.values),
            (&ky.key, &ky.values),
            &values,
            "median RMSE kW",
        )?);
    }
    Ok(out)
}
