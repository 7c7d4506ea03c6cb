//! Drawing helpers: embedded fonts, palettes, the time axis, min/max decimation, atomic PNG files.

use crate::error::{Error, Result};
use plotters::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Figure size, px.
pub const SIZE: (u32, u32) = (1600, 900);
/// Font family name the figures use (the embedded DejaVu Sans).
pub const FONT: &str = "sans-serif";
/// Title size, px.
pub const TITLE_PX: u32 = 34;
/// Axis-description size, px.
pub const DESC_PX: u32 = 26;
/// Tick-label and legend size, px.
pub const TICK_PX: u32 = 22;

static FONTS: Once = Once::new();

/// Registers the embedded fonts once per process (no system font is needed).
pub fn register_fonts() {
    FONTS.call_once(|| {
        static REGULAR: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
        static BOLD: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans-Bold.ttf");
        // The bytes are valid fonts shipped with the source; failure would be a build defect.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, REGULAR);
        let _ = plotters::style::register_font(FONT, FontStyle::Bold, BOLD);
    });
}

/// Colour of the `i`-th supervisor of a scenario (the same in every figure of a report): a
/// colour-blind-safe qualitative palette (Okabe–Ito, then Tableau).
pub fn supervisor_colour(i: usize) -> RGBColor {
    const P: [(u8, u8, u8); 10] = [
        (0, 114, 178),
        (213, 94, 0),
        (0, 158, 115),
        (204, 121, 167),
        (230, 159, 0),
        (86, 180, 233),
        (120, 94, 240),
        (140, 86, 75),
        (127, 127, 127),
        (188, 189, 34),
    ];
    let (r, g, b) = P[i % P.len()];
    RGBColor(r, g, b)
}

/// Component colours of the per-supervisor figures.
pub mod component {
    use plotters::style::RGBColor;
    /// Demand.
    pub const DEMAND: RGBColor = RGBColor(0, 0, 0);
    /// Wind.
    pub const WIND: RGBColor = RGBColor(0, 114, 178);
    /// Solar.
    pub const SOLAR: RGBColor = RGBColor(230, 159, 0);
    /// Battery.
    pub const BATTERY: RGBColor = RGBColor(0, 158, 115);
    /// Secondary-axis quantities (weather).
    pub const WEATHER: RGBColor = RGBColor(120, 120, 120);
    /// A second weather quantity.
    pub const WEATHER2: RGBColor = RGBColor(204, 121, 167);
}

/// The time axis: seconds mapped to minutes or hours as fits the run.
#[derive(Debug, Clone)]
pub struct TimeAxis {
    /// Seconds per unit.
    pub unit_s: f64,
    /// Axis description.
    pub label: String,
    /// End of the axis, in units.
    pub end: f64,
    /// Tick labels to ask for (every 2 h on a day, every 2–5 min on the paper cases).
    pub ticks: usize,
    /// The warm-up at the start, in units (shaded; 0 without).
    pub warmup: f64,
}

impl TimeAxis {
    /// Minutes up to 3 h, hours up to 3 days, days beyond; `start_utc` names the origin.
    pub fn new(duration_s: f64, start_utc: &str) -> Self {
        let (unit_s, unit) = if duration_s <= 3.0 * 3600.0 {
            (60.0, "min")
        } else if duration_s <= 3.0 * 86_400.0 {
            (3600.0, "h")
        } else {
            (86_400.0, "d")
        };
        // 2024-06-24T20:55:00Z -> 2024-06-24 20:55 UTC
        let mut origin = start_utc.replacen('T', " ", 1);
        if let Some(z) = origin.strip_suffix('Z') {
            origin = format!("{} UTC", z.strip_suffix(":00").unwrap_or(z));
        }
        TimeAxis {
            unit_s,
            label: format!("time since {origin} ({unit})"),
            end: duration_s / unit_s,
            ticks: 13,
            warmup: 0.0,
        }
    }

    /// The axis with a warm-up of `warmup_s` shaded.
    pub fn with_warmup(mut self, warmup_s: f64) -> Self {
        self.warmup = warmup_s / self.unit_s;
        self
    }
}

/// Decimates `(x, y)` (x increasing) for drawing on `columns` pixel columns over `[x0, x1]`: per
/// column the minimum and the maximum, in the order they occur, so every spike stays visible
/// and the line stays continuous. NaN values break nothing: they are skipped.
pub fn minmax(
    x: &[f32],
    y: &[f32],
    x_scale: f64,
    y_scale: f64,
    x0: f64,
    x1: f64,
    columns: usize,
) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let pt = |i: usize| (x[i] as f64 / x_scale, y[i] as f64 / y_scale);
    if n <= 2 * columns.max(1) {
        return (0..n).filter(|&i| y[i].is_finite()).map(pt).collect();
    }
    let mut out = Vec::with_capacity(2 * columns + 2);
    let width = (x1 - x0).max(f64::MIN_POSITIVE);
    let col_of = |i: usize| {
        (((x[i] as f64 / x_scale - x0) / width * columns as f64).floor() as i64)
            .clamp(0, columns as i64 - 1)
    };
    let mut i = 0;
    while i < n {
        let c = col_of(i);
        let (mut lo, mut hi) = (usize::MAX, usize::MAX);
        while i < n && col_of(i) == c {
            if y[i].is_finite() {
                if lo == usize::MAX || y[i] < y[lo] {
                    lo = i;
                }
                if hi == usize::MAX || y[i] > y[hi] {
                    hi = i;
                }
            }
            i += 1;
        }
        if lo == usize::MAX {
            continue;
        }
        if lo == hi {
            out.push(pt(lo));
        } else if lo < hi {
            out.push(pt(lo));
            out.push(pt(hi));
        } else {
            out.push(pt(hi));
            out.push(pt(lo));
        }
    }
    out
}

/// Finite range of several series with a margin; `(0, 1)` when empty.
pub fn range(values: &[&[f32]], scale: f64, include_zero: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        for &x in v.iter() {
            if x.is_finite() {
                lo = lo.min(x as f64 / scale);
                hi = hi.max(x as f64 / scale);
            }
        }
    }
    if include_zero {
        lo = lo.min(0.0);
        hi = hi.max(0.0);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-9 {
        let pad = hi.abs().max(1.0) * 0.05;
        return (lo - pad, hi + pad);
    }
    let pad = 0.05 * (hi - lo);
    (
        if include_zero && lo >= 0.0 {
            lo
        } else {
            lo - pad
        },
        hi + pad,
    )
}

/// Maps a plotters error to the workbench's, naming the file.
pub fn plot_err<E: std::fmt::Debug>(path: &Path) -> impl Fn(E) -> Error + '_ {
    move |e| Error::internal(format!("drawing {}: {e:?}", path.display()))
}

/// A PNG drawn to a uniquely named temporary and renamed when complete, so a failed drawing
/// never leaves a truncated figure and two reports drawn into one folder at once never share a
/// temporary ([`crate::files::TempBeside`]).
pub struct PngFile {
    /// The final path.
    pub path: PathBuf,
    /// Where it is drawn (removed on drop unless committed).
    tmp: crate::files::TempBeside,
}

impl PngFile {
    /// A figure that will end at `path`.
    pub fn new(path: &Path) -> Result<Self> {
        // The image encoder picks the format from the extension, so the temporary keeps `.png`.
        let tmp = crate::files::TempBeside::new(path, ".tmp.png")?;
        Ok(PngFile {
            path: path.to_path_buf(),
            tmp,
        })
    }

    /// Where the figure is drawn.
    pub fn tmp(&self) -> &Path {
        self.tmp.path()
    }

    /// Moves the finished drawing into place.
    pub fn commit(self) -> Result<PathBuf> {
        self.tmp.persist(&self.path)?;
        Ok(self.path)
    }
}
