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
    x: &[f64],
    y: &[f32],
    x_scale: f64,
    y_scale: f64,
    x0: f64,
    x1: f64,
    columns: usize,
) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    let pt = |i: usize| (x[i] / x_scale, y[i] as f64 / y_scale);
    if n <= 2 * columns.max(1) {
        return (0..n).filter(|&i| y[i].is_finite()).map(pt).collect();
    }
    let mut out = Vec::with_capacity(2 * columns + 2);
    let width = (x1 - x0).max(f64::MIN_POSITIVE);
    // `floor((x / x_scale - x0) / width * columns)` clamped to the columns, as one multiply and
    // subtract per sample (with two divisions and a call to `floor` per sample, this loop was
    // 14 % of the figures' CPU): below 0 and NaN go to column 0, and above 0 truncation is the
    // floor. A sample within rounding of a column's edge may fall either side of it.
    let per_x = columns as f64 / (width * x_scale);
    let offset = x0 / width * columns as f64;
    let col_of = |i: usize| ((x[i] * per_x - offset).max(0.0) as i64).min(columns as i64 - 1);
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

/// `rgb` (8-bit RGB rows of `size` px) as PNG bytes. The Paeth filter on every row rather than
/// the image crate's adaptive choice (which tries all five per row): on a report's 25 figures
/// 60 ms against 154 ms of encoding, for files 9 % larger (8.2 against 7.6 MB).
pub fn encode_png(
    rgb: &[u8],
    size: (u32, u32),
) -> std::result::Result<Vec<u8>, png::EncodingError> {
    let mut out = Vec::with_capacity(rgb.len() / 8);
    let mut e = png::Encoder::new(&mut out, size.0, size.1);
    e.set_color(png::ColorType::Rgb);
    e.set_depth(png::BitDepth::Eight);
    e.set_compression(png::Compression::Fast);
    e.set_filter(png::FilterType::Paeth);
    e.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
    let mut w = e.write_header()?;
    w.write_image_data(rgb)?;
    // Explicitly, so an error writing the last chunk is not lost in the drop.
    w.finish()?;
    Ok(out)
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
        let tmp = crate::files::TempBeside::new(path, ".tmp")?;
        Ok(PngFile {
            path: path.to_path_buf(),
            tmp,
        })
    }

    /// Where the figure is drawn.
    pub fn tmp(&self) -> &Path {
        self.tmp.path()
    }

    /// Moves the finished drawing into place, or, on a thread drawing with its renames held
    /// ([`hold_renames`]), keeps it for the caller to move: the final path either way.
    pub fn commit(self) -> Result<PathBuf> {
        let path = self.path.clone();
        let held = HELD.with(|h| match h.borrow_mut().as_mut() {
            Some(v) => {
                v.push(self);
                None
            }
            None => Some(self),
        });
        if let Some(me) = held {
            me.tmp.persist(&me.path)?;
        }
        Ok(path)
    }
}

thread_local! {
    /// The drawings of this thread waiting to be moved into place, while renames are held.
    static HELD: std::cell::RefCell<Option<Vec<PngFile>>> = const { std::cell::RefCell::new(None) };
}

/// Runs `draw` on this thread with its figures' renames held, and returns them with its
/// outcome; [`commit_held`] moves them into place. Why: a rename waits for the file system's
/// journal, and while a day-long trace's fsync is in flight that is a third of a second, in
/// which a drawing thread drew nothing (`compare` draws while its last traces are synced).
pub fn hold_renames<T>(draw: impl FnOnce() -> T) -> (T, Vec<PngFile>) {
    let before = HELD.with(|h| h.borrow_mut().replace(Vec::new()));
    let out = draw();
    let held = HELD.with(|h| std::mem::replace(&mut *h.borrow_mut(), before));
    (out, held.unwrap_or_default())
}

/// Moves held drawings into place, in order; the first error (the rest are then removed).
pub fn commit_held(held: Vec<PngFile>) -> Result<()> {
    for f in held {
        f.tmp.persist(&f.path)?;
    }
    Ok(())
}

/// A polyline `width_px` wide, solid or dashed, drawn as the union of its round-capped
/// segments one pixel column at a time: per column the span the thick line covers, filled once,
/// its two ends anti-aliased by their coverage.
///
/// Why not plotters' wide paths: they fill every segment (and every dash) as a polygon,
/// allocating and sorting edges on every scan line; a day of noisy wind decimated to 2 800
/// points, segments up to the plot's height and ~50 000 dashes, took 55–90 ms per figure. The
/// spans here cost one interval per segment and column, then one fill per column. The union of
/// a column's spans is taken as one interval, which is exact for a line that moves forward in x
/// (every time series and CDF drawn here).
pub struct Stroke {
    points: Vec<(f64, f64)>,
    colour: RGBColor,
    width_px: u32,
    /// Dash and gap lengths along the line, px (`None`: solid).
    dash_px: Option<(f64, f64)>,
}

impl Stroke {
    /// The solid polyline through `points` (data coordinates) in `colour`, `width_px` wide.
    pub fn new(points: Vec<(f64, f64)>, colour: RGBColor, width_px: u32) -> Self {
        Stroke {
            points,
            colour,
            width_px,
            dash_px: None,
        }
    }

    /// The same line dashed: `on_px` drawn, `off_px` left out, along its length.
    pub fn dashed(mut self, on_px: f64, off_px: f64) -> Self {
        self.dash_px = Some((on_px.max(0.5), off_px.max(0.0)));
        self
    }
}

impl<'a> plotters::element::PointCollection<'a, (f64, f64)> for &'a Stroke {
    type Point = &'a (f64, f64);
    type IntoIter = &'a [(f64, f64)];
    fn point_iter(self) -> &'a [(f64, f64)] {
        &self.points
    }
}

/// A backend's drawing result.
type Drawn<DB> =
    std::result::Result<(), plotters_backend::DrawingErrorKind<<DB as DrawingBackend>::ErrorType>>;

impl<DB: DrawingBackend> plotters::element::Drawable<DB> for Stroke {
    fn draw<I: Iterator<Item = plotters_backend::BackendCoord>>(
        &self,
        pos: I,
        backend: &mut DB,
        _parent_dim: (u32, u32),
    ) -> Drawn<DB> {
        let pts: Vec<(f64, f64)> = pos.map(|(x, y)| (f64::from(x), f64::from(y))).collect();
        // Plotters' wide lines (2 px and more) cover one pixel more than their width (a blended
        // pixel on each side), which the legend's marks still show; an odd width on whole-pixel
        // points also keeps horizontal lines crisp rather than split over two half-covered rows.
        let r = match self.width_px {
            0 | 1 => 0.5,
            w => 0.5 * f64::from(w + 1),
        };
        let RGBColor(red, green, blue) = self.colour;
        let colour = plotters_backend::BackendColor {
            alpha: 1.0,
            rgb: (red, green, blue),
        };
        match self.dash_px {
            None => paint(backend, &pts, r, colour),
            Some((on, off)) => {
                let (w, h) = backend.get_size();
                let m = r + 1.0;
                let bounds = [-m, f64::from(w) + m, -m, f64::from(h) + m];
                let mut dash = Vec::new();
                for d in dashes(&pts, on, off, bounds, &mut dash) {
                    paint(backend, &dash[d], r, colour)?;
                }
                Ok(())
            }
        }
    }
}

/// Splits the polyline `pts` into dashes `on` long with gaps `off` (lengths along the line),
/// keeping only what lies inside `bounds` (`[x0, x1, y0, y1]`; the pattern still counts the
/// length outside, so a line leaving the image and coming back keeps its rhythm): their
/// points go into `out`, and the ranges of `out` returned are the dashes. Clipped first, so a
/// point far outside the image (a trace running past the report's duration, mapped to the
/// ends of `i32`) costs nothing rather than millions of dashes.
fn dashes(
    pts: &[(f64, f64)],
    on: f64,
    off: f64,
    bounds: [f64; 4],
    out: &mut Vec<(f64, f64)>,
) -> Vec<std::ops::Range<usize>> {
    let mut ranges = Vec::new();
    for (along, piece) in visible_pieces(pts, bounds) {
        dash_piece(&piece, on, off, along, out, &mut ranges);
    }
    ranges
}

/// The runs of `pts` inside `bounds`, each with its length along the line before it.
fn visible_pieces(pts: &[(f64, f64)], bounds: [f64; 4]) -> Vec<(f64, Vec<(f64, f64)>)> {
    let mut pieces = Vec::new();
    let mut cur: Option<(f64, Vec<(f64, f64)>)> = None;
    let mut along = 0.0;
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let at = |t: f64| (a.0 + t * (b.0 - a.0), a.1 + t * (b.1 - a.1));
        match clip(a, b, bounds) {
            None => pieces.extend(cur.take()),
            Some((t0, t1)) => {
                if t0 > 0.0 || cur.is_none() {
                    pieces.extend(cur.take());
                    cur = Some((along + t0 * len, vec![at(t0)]));
                }
                if let Some((_, p)) = cur.as_mut() {
                    p.push(at(t1));
                }
                if t1 < 1.0 {
                    pieces.extend(cur.take());
                }
            }
        }
        along += len;
    }
    pieces.extend(cur);
    pieces
}

/// The part `[t0, t1]` of the segment `a`–`b` inside `[x0, x1, y0, y1]` (Liang–Barsky).
fn clip(a: (f64, f64), b: (f64, f64), [x0, x1, y0, y1]: [f64; 4]) -> Option<(f64, f64)> {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0_f64, 1.0_f64);
    for (p, q) in [
        (-dx, a.0 - x0),
        (dx, x1 - a.0),
        (-dy, a.1 - y0),
        (dy, y1 - a.1),
    ] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    (t0 <= t1 && t0.is_finite() && t1.is_finite()).then_some((t0, t1))
}

/// [`dashes`] of one visible piece that starts `along` into the pattern.
fn dash_piece(
    pts: &[(f64, f64)],
    on: f64,
    off: f64,
    along: f64,
    out: &mut Vec<(f64, f64)>,
    ranges: &mut Vec<std::ops::Range<usize>>,
) {
    // Where along the pattern the walk stands: drawing, and the length left of the dash or gap.
    let pos = along.rem_euclid(on + off);
    let (mut left, mut drawing) = if pos < on {
        (on - pos, true)
    } else {
        (on + off - pos, false)
    };
    let mut start = out.len();
    if let (Some(&p), true) = (pts.first(), drawing) {
        out.push(p);
    }
    for w in pts.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b.0 - a.0).hypot(b.1 - a.1);
        let mut at = 0.0;
        while len - at > left {
            at += left;
            let f = at / len;
            let p = (a.0 + f * (b.0 - a.0), a.1 + f * (b.1 - a.1));
            if drawing {
                out.push(p);
                ranges.push(start..out.len());
                (left, drawing) = (off, false);
            } else {
                start = out.len();
                out.push(p);
                (left, drawing) = (on, true);
            }
        }
        left -= len - at;
        if drawing {
            out.push(b);
        }
    }
    if drawing && out.len() > start {
        ranges.push(start..out.len());
    }
}

/// Fills the polyline `pts` (pixel coordinates) thickened to radius `r` in `colour`: the
/// columns it covers, each from its span ([`column_spans`]).
fn paint<DB: DrawingBackend>(
    backend: &mut DB,
    pts: &[(f64, f64)],
    r: f64,
    colour: plotters_backend::BackendColor,
) -> Drawn<DB> {
    let (w, h) = backend.get_size();
    let (x_lo, x_hi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p.0), b.max(p.0))
        });
    let c0 = (x_lo - r).ceil().max(0.0);
    let c1 = (x_hi + r).floor().min(f64::from(w) - 1.0);
    if c0 > c1 {
        return Ok(());
    }
    let spans = column_spans(pts, r, c0, c1);
    let bottom = f64::from(h) - 1.0;
    // Pixel coordinates here are within the image (clamped above), so the casts are exact.
    let px = |v: f64| v as i32;
    for (i, &(lo, hi)) in spans.iter().enumerate() {
        if lo > hi || hi < -0.5 || lo > bottom + 0.5 {
            continue;
        }
        let (lo, hi) = (lo.max(-0.5), hi.min(bottom + 0.5));
        let x = px(c0) + i32::try_from(i).unwrap_or(i32::MAX);
        // Pixel y covers [y - 0.5, y + 0.5]: those wholly inside [lo, hi] are filled, the one
        // or two it ends in are blended by the part covered.
        let first = (lo + 0.5).ceil();
        let last = (hi - 0.5).floor();
        if first > last {
            let y = (lo + 0.5).floor();
            blend(backend, (x, px(y)), colour, (y + 0.5).min(hi) - lo)?;
            if hi > y + 0.5 {
                blend(backend, (x, px(y + 1.0)), colour, hi - (y + 0.5))?;
            }
            continue;
        }
        backend.draw_line((x, px(first)), (x, px(last)), &colour)?;
        blend(backend, (x, px(first - 1.0)), colour, first - 0.5 - lo)?;
        blend(backend, (x, px(last + 1.0)), colour, hi - (last + 0.5))?;
    }
    Ok(())
}

/// Draws `colour` at `p` over what is there, weighted by `cover` (nothing when ~0).
fn blend<DB: DrawingBackend>(
    backend: &mut DB,
    p: plotters_backend::BackendCoord,
    colour: plotters_backend::BackendColor,
    cover: f64,
) -> Drawn<DB> {
    if cover > 1.0 / 512.0 {
        backend.draw_pixel(
            p,
            plotters_backend::BackendColor {
                alpha: cover.min(1.0),
                ..colour
            },
        )?;
    }
    Ok(())
}

/// Per pixel column `c0..=c1` (centre at x = column; whole numbers), the `[lo, hi]` in y
/// covered by the polyline `pts` (pixel coordinates) thickened to radius `r` (round caps and
/// joins); `lo > hi` where nothing is covered.
pub fn column_spans(pts: &[(f64, f64)], r: f64, c0: f64, c1: f64) -> Vec<(f64, f64)> {
    let n = crate::num::floor_index(c1 - c0 + 1.0, 1 << 24);
    let mut spans = vec![(f64::INFINITY, f64::NEG_INFINITY); n];
    let mut add = |p0: (f64, f64), p1: (f64, f64)| {
        let mut c = (p0.0.min(p1.0) - r).ceil().max(c0);
        let end = (p0.0.max(p1.0) + r).floor().min(c1);
        let mut i = crate::num::floor_index(c - c0, n);
        while c <= end {
            if let (Some((lo, hi)), Some(s)) = (capsule_at(p0, p1, r, c), spans.get_mut(i)) {
                s.0 = s.0.min(lo);
                s.1 = s.1.max(hi);
            }
            c += 1.0;
            i += 1;
        }
    };
    match pts {
        [] => {}
        [p] => add(*p, *p),
        _ => {
            for w in pts.windows(2) {
                add(w[0], w[1]);
            }
        }
    }
    spans
}

/// The interval in y where the vertical line x = `c` meets the capsule of radius `r` around
/// the segment `p0`–`p1` (the points within `r` of it), if it does.
fn capsule_at(p0: (f64, f64), p1: (f64, f64), r: f64, c: f64) -> Option<(f64, f64)> {
    let mut out: Option<(f64, f64)> = None;
    let mut join = |lo: f64, hi: f64| {
        if lo <= hi {
            out = Some(out.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
        }
    };
    // The two round caps.
    for (x, y) in [p0, p1] {
        let d = c - x;
        if d.abs() <= r {
            let half = (r * r - d * d).sqrt();
            join(y - half, y + half);
        }
    }
    // The body: points whose projection falls on the segment, within r of its line.
    let (dx, dy) = (p1.0 - p0.0, p1.1 - p0.1);
    let len2 = dx * dx + dy * dy;
    if len2 > 0.0 {
        let len = len2.sqrt();
        let u = c - p0.0;
        // |u·dy − (y − y0)·dx| ≤ r·len
        let (mut lo, mut hi) = if dx != 0.0 {
            let a = p0.1 + (u * dy - r * len) / dx;
            let b = p0.1 + (u * dy + r * len) / dx;
            (a.min(b), a.max(b))
        } else if u.abs() <= r {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            return out;
        };
        // 0 ≤ u·dx + (y − y0)·dy ≤ len²
        if dy != 0.0 {
            let a = p0.1 - u * dx / dy;
            let b = p0.1 + (len2 - u * dx) / dy;
            lo = lo.max(a.min(b));
            hi = hi.min(a.max(b));
        } else if !(0.0..=len2).contains(&(u * dx)) {
            return out;
        }
        join(lo, hi);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::{column_spans, dashes};

    /// Distance from `p` to the segment `a`–`b`.
    fn dist(p: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let l2 = dx * dx + dy * dy;
        let t = if l2 > 0.0 {
            (((p.0 - a.0) * dx + (p.1 - a.1) * dy) / l2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p.0 - a.0 - t * dx).hypot(p.1 - a.1 - t * dy)
    }

    #[test]
    fn column_spans_are_the_points_within_the_radius_of_the_line() {
        // Against brute force: on each column, the y (on a 1/500 px grid) whose distance to
        // the nearest segment is at most r. Lines that move forward in x, with vertical runs,
        // repeated points, steep and flat segments, whole and fractional coordinates.
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for case in 0..16 {
            let r = [0.5, 1.0, 1.5, 2.0][case % 4];
            let mut x = 2.0 + rnd() * 3.0;
            let mut pts = Vec::new();
            for _ in 0..8 {
                let y = 10.0 + rnd() * 30.0;
                pts.push(if case % 3 == 0 {
                    (x.round(), y.round())
                } else {
                    (x, y)
                });
                // Sometimes the same column again (min/max decimation's vertical strokes).
                x += if rnd() < 0.3 { 0.0 } else { rnd() * 4.0 };
            }
            let spans = column_spans(&pts, r, 0.0, 60.0);
            for (c, &(lo, hi)) in spans.iter().enumerate() {
                let cx = c as f64;
                let inside: Vec<f64> = (0..25_000)
                    .map(|i| i as f64 / 500.0)
                    .filter(|&y| pts.windows(2).any(|w| dist((cx, y), w[0], w[1]) <= r))
                    .collect();
                match (inside.first(), inside.last()) {
                    (Some(&a), Some(&b)) => {
                        assert!(
                            (lo - a).abs() < 4e-3 && (hi - b).abs() < 4e-3,
                            "case {case}, column {c}: [{lo}, {hi}] vs [{a}, {b}] of {pts:?}"
                        );
                        // One interval: no gap inside.
                        assert!(inside.windows(2).all(|w| w[1] - w[0] < 3e-3));
                    }
                    _ => assert!(lo > hi, "case {case}, column {c}: [{lo}, {hi}] covered"),
                }
            }
        }
    }

    #[test]
    fn dashes_follow_the_line_in_the_pattern() {
        // A 3-4-5 zigzag: 100 px long, dashes of 10 with gaps of 6 -> 6 whole dashes, then 4 px.
        let pts = [(0.0, 0.0), (30.0, 40.0), (60.0, 0.0)];
        let mut out = Vec::new();
        let ranges = dashes(&pts, 10.0, 6.0, [-1e9, 1e9, -1e9, 1e9], &mut out);
        let len = |d: &[(f64, f64)]| {
            d.windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                .sum::<f64>()
        };
        let lengths: Vec<f64> = ranges.iter().map(|r| len(&out[r.clone()])).collect();
        assert_eq!(lengths.len(), 7, "{lengths:?}");
        for l in &lengths[..6] {
            assert!((l - 10.0).abs() < 1e-9, "{lengths:?}");
        }
        assert!((lengths[6] - 4.0).abs() < 1e-9, "{lengths:?}");
        // The dash across the corner (48..58 along the line) keeps the corner.
        assert!(out[ranges[3].clone()].contains(&(30.0, 40.0)));
        // A line out to the far end of i32 (a trace past the report's duration) is cut at the
        // image: a dozen dashes, not sixty million.
        let far = [(0.0, 5.0), (100.0, 5.0), (2.1e9, 5.0)];
        let mut o2 = Vec::new();
        let r2 = dashes(&far, 10.0, 6.0, [-3.0, 203.0, -3.0, 203.0], &mut o2);
        assert_eq!(r2.len(), 13, "{r2:?}");
        assert!(o2.iter().all(|p| p.0 <= 203.0));
        // Leaving the image (at y = 50, 195 along the line) and coming back (at 275) keeps the
        // rhythm: dashes start every 16 along the line, so at 288 (y = 37 on the way down) and
        // at 320 (the corner at y = 5).
        let out_and_back = [
            (0.0, 5.0),
            (150.0, 5.0),
            (150.0, 90.0),
            (150.0, 5.0),
            (300.0, 5.0),
        ];
        let mut o3 = Vec::new();
        let r3 = dashes(&out_and_back, 10.0, 6.0, [-3.0, 203.0, -3.0, 50.0], &mut o3);
        let starts: Vec<(f64, f64)> = r3.iter().map(|r| o3[r.start]).collect();
        let near = |p: (f64, f64)| starts.iter().any(|s| (s.0 - p.0).hypot(s.1 - p.1) < 1e-9);
        assert!(near((150.0, 37.0)) && near((150.0, 5.0)), "{starts:?}");
        // The dash cut by the re-entry starts at the edge, 3 into its 10.
        assert!(near((150.0, 50.0)), "{starts:?}");
        // Every point is on the line.
        for &(x, y) in &out {
            let on = [(pts[0], pts[1]), (pts[1], pts[2])]
                .iter()
                .any(|&(a, b)| super::tests::dist((x, y), a, b) < 1e-9);
            assert!(on, "({x}, {y})");
        }
    }
}
