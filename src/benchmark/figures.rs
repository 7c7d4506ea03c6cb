//! The benchmark's figures (drawn by `crate::report::figures`): daily RMSE per supervisor on
//! the shared day axis, its CDF, and the mean paired difference of each metric against the
//! reference with its interval.

use super::report::{Report, metrics};
use crate::error::Result;
use crate::report::draw;
use crate::report::figures::{self, BoxStats};
use std::path::{Path, PathBuf};

/// Draws the figures into `dir/figures/`.
pub fn draw(dir: &Path, r: &Report) -> Result<Vec<PathBuf>> {
    let fig = dir.join("figures");
    let mut out = vec![
        figures::daily_lines(
            &fig.join("daily_rmse.png"),
            &format!(
                "benchmark {} — daily tracking RMSE (mean over seeds)",
                r.benchmark
            ),
            "RMSE (kW)",
            &r.test_days,
            &r.daily_rmse_kw,
        )?,
        figures::daily_cdf(
            &fig.join("cdf_daily_rmse.png"),
            &format!("benchmark {} — distribution of the daily RMSE", r.benchmark),
            "daily RMSE (kW, log scale)",
            &r.daily_rmse_kw,
        )?,
    ];
    for (m, _) in metrics() {
        let mut boxes = Vec::new();
        let mut legend = Vec::new();
        for (i, (s, per)) in r.results.iter().enumerate() {
            let Some(ci) = per.get(m).and_then(|x| x.paired) else {
                continue;
            };
            // The box spans the interval, its line the estimate (no whiskers beyond it).
            boxes.push(BoxStats {
                label: s.clone(),
                colour: draw::supervisor_colour(i),
                q: [ci.lo, ci.lo, ci.estimate, ci.hi, ci.hi, ci.estimate],
                n: r.test_days.len(),
            });
            legend.push((s.clone(), draw::supervisor_colour(i)));
        }
        if boxes.is_empty() {
            continue;
        }
        out.push(figures::boxplot(
            &fig.join(format!("paired_{m}.png")),
            &format!(
                "benchmark {} — {m} minus {}'s, mean over test days and {:.0} % bootstrap interval",
                r.benchmark,
                r.reference,
                r.bootstrap.1 * 100.0
            ),
            &format!("Δ {m}"),
            &boxes,
            &legend,
            &format!(
                "box: the {:.0} % bootstrap interval over test days; line and dot: the mean paired difference",
                r.bootstrap.1 * 100.0
            ),
        )?);
    }
    Ok(out)
}
