//! Charts as PNG and SVG beside their CSV (plotters, headless, with an embedded DejaVu Sans font:
//! no system font libraries needed).

use crate::error::{BimixError, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");
static REGISTER: Once = Once::new();

pub(crate) fn register() {
    REGISTER.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// A data series: points with an optional error bar (half-width).
#[derive(Clone, Debug)]
pub struct Series {
    pub name: String,
    pub points: Vec<(f64, f64, f64)>,
    /// Draw connecting lines (else markers only).
    pub line: bool,
    /// Hollow markers (e.g. reference data) instead of filled.
    pub hollow: bool,
}

#[derive(Clone, Debug, Default)]
pub struct Chart {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Curves drawn as lines without markers (a model or a fit sampled finely), in the legend
    /// as a line segment.
    pub curves: Vec<Series>,
    /// Horizontal reference lines (y, label).
    pub hlines: Vec<(f64, String)>,
    /// Vertical reference lines (x, label).
    pub vlines: Vec<(f64, String)>,
    /// Log scale on x.
    pub log_x: bool,
    /// Log scale on y (non-positive values are left out).
    pub log_y: bool,
    /// Text beside points (x, y, text).
    pub labels: Vec<(f64, f64, String)>,
    /// Where the legend goes (default: middle right).
    pub legend_at: LegendAt,
    /// Fixed x range (else from the data), and a number of x ticks (else plotters' choice).
    pub x_range: Option<(f64, f64)>,
    pub x_ticks: Option<usize>,
    /// Fixed y range (else from the data, the lines and some padding).
    pub y_range: Option<(f64, f64)>,
    /// Error bars along x instead of y (a point's third component is then an x half-width).
    pub x_errors: bool,
    /// Bars from a low to a high value instead of y +- half-width: `ranges[k][i]` for point i of
    /// series k (a median with its range over rounds is not symmetric). Series without an entry
    /// (or an empty one) keep their half-widths.
    pub ranges: Vec<Vec<(f64, f64)>>,
    /// A key beside the plot, one line each (for crowded charts whose point labels are short
    /// keys, e.g. "7" for "7  dt 0.3"): the image widens by [`KEY_WIDTH`].
    pub key: Vec<String>,
}

/// Width of the key panel, pixels.
pub const KEY_WIDTH: u32 = 300;
/// Height of a line in the key panel, pixels.
const KEY_LINE: i32 = 15;

#[derive(Clone, Copy)]
enum LegendMark {
    Line,
    Filled,
    Hollow,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LegendAt {
    #[default]
    MiddleRight,
    UpperLeft,
    UpperRight,
    LowerLeft,
    LowerRight,
    /// The corner (or the middle right) where the legend box covers the fewest points, bars
    /// and labels.
    Auto,
}

impl LegendAt {
    fn position(self) -> SeriesLabelPosition {
        match self {
            LegendAt::MiddleRight => SeriesLabelPosition::MiddleRight,
            LegendAt::UpperLeft => SeriesLabelPosition::UpperLeft,
            LegendAt::UpperRight => SeriesLabelPosition::UpperRight,
            LegendAt::LowerLeft => SeriesLabelPosition::LowerLeft,
            LegendAt::LowerRight => SeriesLabelPosition::LowerRight,
            LegendAt::Auto => SeriesLabelPosition::MiddleRight,
        }
    }
}

/// Dash patterns (on, off in pixels) of the vertical reference lines, in turn.
const VLINE_DASHES: [(i32, i32); 2] = [(6, 4), (2, 3)];

/// Twelve distinguishable colours (the first eight are matplotlib's "tab10" order, as before);
/// series beyond them repeat with hollow markers.
const COLORS: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(0, 0, 128),
    RGBColor(127, 127, 127),
    RGBColor(0, 128, 128),
];

/// A value's offset along an axis of `len` pixels from `lo` to `hi` (log or linear).
fn to_px(v: f64, lo: f64, hi: f64, log: bool, len: f64) -> f64 {
    if log {
        (v.ln() - lo.ln()) / (hi.ln() - lo.ln()) * len
    } else {
        (v - lo) / (hi - lo) * len
    }
}

/// The colour of series `k`, and whether its markers are hollow (asked, or past the palette).
fn series_style(s: &Series, k: usize) -> (RGBColor, bool) {
    (COLORS[k % COLORS.len()], s.hollow || k >= COLORS.len())
}

/// A tick label: short, in scientific notation outside [1e-3, 1e5).
fn tick(v: f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        "0".into()
    } else if !(1e-3..1e5).contains(&a) {
        format!("{v:.0e}")
    } else {
        let t = format!("{v:.4}");
        let t = t.trim_end_matches('0').trim_end_matches('.');
        t.to_string()
    }
}

/// Something drawn on any plotters backend and saved as PNG and SVG: a chart, or a picture of an
/// assembly (`report::render`).
pub(crate) trait Drawing {
    /// What the error messages call it ("chart", "picture").
    const KIND: &'static str;
    fn size(&self) -> (u32, u32);
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static;
}

/// Write `stem.png` and `stem.svg` (each atomically: drawn to a temporary name, then renamed).
pub(crate) fn save_drawing<T: Drawing>(d: &T, stem: &Path) -> Result<()> {
    register();
    // Appended, not `with_extension`: a stem like `trace_3d_alpha1.4_p50` has a dot of its own.
    let with = |ext: &str| {
        let mut name = stem.as_os_str().to_owned();
        name.push(ext);
        std::path::PathBuf::from(name)
    };
    let (png, svg) = (with(".png"), with(".svg"));
    if let Some(dir) = stem.parent() {
        std::fs::create_dir_all(dir).map_err(|e| BimixError::io(dir, e))?;
    }
    let err = |path: &Path| {
        let what = format!("{} {}", T::KIND, path.display());
        move |e: String| BimixError::Input { what, detail: e }
    };
    let tmp_png = with(".tmp.png"); // the encoder picks the format from the extension
    d.draw(BitMapBackend::new(&tmp_png, d.size()).into_drawing_area()).map_err(err(&png))?;
    std::fs::rename(&tmp_png, &png).map_err(|e| BimixError::io(&png, e))?;
    let mut text = String::new();
    d.draw(SVGBackend::with_string(&mut text, d.size()).into_drawing_area()).map_err(err(&svg))?;
    crate::atomic::write_atomic(&svg, text.as_bytes())
}

impl Chart {
    fn bounds(&self) -> (f64, f64, f64, f64) {
        // The bars widen the range along their own axis.
        let (ex, ey) = if self.x_errors { (1.0, 0.0) } else { (0.0, 1.0) };
        let points = || self.series.iter().chain(&self.curves).flat_map(|s| s.points.iter());
        let mut xs: Vec<f64> = points().flat_map(|p| [p.0 - ex * p.2, p.0 + ex * p.2]).collect();
        let mut ys: Vec<f64> = points().flat_map(|p| [p.1 - ey * p.2, p.1 + ey * p.2]).collect();
        ys.extend(self.ranges.iter().flatten().flat_map(|&(lo, hi)| [lo, hi]));
        xs.extend(self.vlines.iter().map(|v| v.0));
        ys.extend(self.hlines.iter().map(|h| h.0));
        let xs: Vec<f64> = xs.into_iter().filter(|v| v.is_finite()).collect();
        let ys: Vec<f64> = ys.into_iter().filter(|v| v.is_finite()).collect();
        let (x0, x1) = (xs.iter().cloned().fold(f64::INFINITY, f64::min), xs.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
        let (y0, y1) = (ys.iter().cloned().fold(f64::INFINITY, f64::min), ys.iter().cloned().fold(f64::NEG_INFINITY, f64::max));
        let (x0, x1) = if x0.is_finite() { (x0, x1) } else { (0.0, 1.0) };
        let (y0, y1) = if y0.is_finite() { (y0, y1) } else { (0.0, 1.0) };
        // Log axes: pad by a factor and span at least a decade, so that ticks exist.
        // The lower end goes down to a power of ten: the log axis labels every 1-2-..-9 step from the
        // first full decade on, so a range starting mid-decade would leave its first part unlabelled.
        let log_span = |lo: f64, hi: f64| {
            let (lo, hi) = (lo / 1.3, hi * 1.3);
            let (lo, hi) = if hi / lo >= 10.0 {
                (lo, hi)
            } else {
                let g = (lo * hi).sqrt();
                (g / 10f64.sqrt(), g * 10f64.sqrt())
            };
            (10f64.powf(lo.log10().floor()), hi)
        };
        let (x0, x1) = if self.log_x {
            let pos: Vec<f64> = xs.iter().cloned().filter(|v| *v > 0.0).collect();
            let lo = pos.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = pos.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            if lo.is_finite() { log_span(lo, hi) } else { (1e-3, 1.0) }
        } else {
            let px = 0.04 * (x1 - x0).max(1e-12);
            (x0 - px, x1 + px)
        };
        if self.log_y {
            let pos: Vec<f64> = ys.iter().cloned().filter(|v| *v > 0.0).collect();
            let lo = pos.iter().cloned().fold(f64::INFINITY, f64::min);
            let hi = pos.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
            let (lo, hi) = if lo.is_finite() { log_span(lo, hi) } else { (1e-3, 1.0) };
            return (x0, x1, lo, hi);
        }
        let py = 0.08 * (y1 - y0).max(1e-9);
        (x0, x1, y0 - py, y1 + py)
    }

    fn draw_chart<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (x0, x1, y0, y1) = self.bounds();
        // A given range with a non-finite or empty span falls back to the data's: plotters' tick
        // search never ends on an infinite one (a one-seed cross-check's interval is (-inf, inf)).
        let usable = |r: &(f64, f64)| r.0.is_finite() && r.1.is_finite() && r.1 > r.0;
        let (x0, x1) = self.x_range.filter(usable).unwrap_or((x0, x1));
        let (y0, y1) = self.y_range.filter(usable).unwrap_or((y0, y1));
        // A tick within round-off of zero is zero (not "-1e-17").
        let (xspan, yspan) = ((x1 - x0).abs(), (y1 - y0).abs());
        let snap = |v: f64, span: f64| if v.abs() < 1e-9 * span { 0.0 } else { v };
        let mut b = ChartBuilder::on(&root);
        b.caption(&self.title, ("sans-serif", 22)).margin(14).x_label_area_size(44).y_label_area_size(60);
        macro_rules! body {
            ($chart:expr) => {{
                let mut chart = $chart;
                let mut mesh = chart.configure_mesh();
                if let Some(n) = self.x_ticks {
                    mesh.x_labels(n);
                }
                mesh
                    .light_line_style(RGBColor(238, 238, 238))
                    .x_label_formatter(&|v| tick(snap(*v, xspan)))
                    .y_label_formatter(&|v| tick(snap(*v, yspan)))
                    .x_desc(self.x_label.as_str())
                    .y_desc(self.y_label.as_str())
                    .label_style(("sans-serif", 14))
                    .draw()
                    .map_err(|e| e.to_string())?;
                let grey = RGBColor(120, 120, 120);
                let dark = RGBColor(70, 70, 70);
                for (y, label) in &self.hlines {
                    let drawn = chart.draw_series(LineSeries::new(vec![(x0, *y), (x1, *y)], dark.stroke_width(2))).map_err(|e| e.to_string())?;
                    // An unlabelled line (a zero line) stays out of the legend.
                    if !label.is_empty() {
                        drawn.label(label.clone()).legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], dark.stroke_width(2)));
                    }
                }
                // Each vertical line its own dash (long, then short, ...), the legend's sample
                // drawn with it: two lines of one style (the paper's PL and PS) are told apart.
                for (k, (x, label)) in self.vlines.iter().enumerate() {
                    let (on, off) = VLINE_DASHES[k % VLINE_DASHES.len()];
                    chart
                        .draw_series(DashedLineSeries::new(vec![(*x, y0), (*x, y1)], on as u32, off as u32, grey.stroke_width(1)))
                        .map_err(|e| e.to_string())?
                        .label(label.clone())
                        .legend(move |(x, y)| {
                            // Four dashes of the pattern, cut at the sample's 18 px.
                            let dash = |j: i32| {
                                let a = (j * (on + off)).min(18);
                                PathElement::new(vec![(a, 0), ((a + on).min(18), 0)], grey)
                            };
                            EmptyElement::at((x, y)) + dash(0) + dash(1) + dash(2) + dash(3)
                        });
                }
                for (k, s) in self.curves.iter().enumerate() {
                    // Curves take the palette from its end, so that they do not repeat the first series' colours.
                    let c = COLORS[COLORS.len() - 1 - k % COLORS.len()];
                    let pts: Vec<(f64, f64)> = s.points.iter().filter(|p| !self.log_y || p.1 > 0.0).map(|p| (p.0, p.1)).collect();
                    let style = if s.hollow { c.stroke_width(1) } else { c.stroke_width(2) };
                    chart
                        .draw_series(LineSeries::new(pts, style))
                        .map_err(|e| e.to_string())?
                        .label(s.name.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 18, y)], style));
                }
                for (k, s) in self.series.iter().enumerate() {
                    let (c, hollow) = series_style(s, k);
                    let pts: Vec<(f64, f64)> =
                        s.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite() && (!self.log_y || p.1 > 0.0)).map(|p| (p.0, p.1)).collect();
                    if s.line {
                        chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2))).map_err(|e| e.to_string())?;
                    }
                    for p in s.points.iter().filter(|p| self.x_errors && p.2 > 0.0 && p.2.is_finite() && p.1.is_finite() && !self.log_x) {
                        let h = 0.01 * yspan;
                        for seg in [vec![(p.0 - p.2, p.1), (p.0 + p.2, p.1)], vec![(p.0 - p.2, p.1 - h), (p.0 - p.2, p.1 + h)], vec![(p.0 + p.2, p.1 - h), (p.0 + p.2, p.1 + h)]] {
                            chart.draw_series(LineSeries::new(seg, c.stroke_width(1))).map_err(|e| e.to_string())?;
                        }
                    }
                    let ranges = self.ranges.get(k).filter(|r| !r.is_empty());
                    for (i, p) in s.points.iter().enumerate().filter(|_| !self.x_errors) {
                        let (low, high) = match ranges.and_then(|r| r.get(i)) {
                            Some(&(lo, hi)) => (lo.min(p.1), hi.max(p.1)),
                            None => (p.1 - p.2, p.1 + p.2),
                        };
                        // A bar without a finite end is drawn to the frame.
                        let (low, high) = (low.max(y0), high.min(y1));
                        if high > low && p.0.is_finite() && p.1.is_finite() && (!self.log_y || p.1 > 0.0) {
                            // On a log axis a bar reaching below a third of its value is cut there.
                            let lo = if self.log_y { low.max(p.1 / 3.0) } else { low };
                            chart
                                .draw_series(LineSeries::new(vec![(p.0, lo), (p.0, high)], c.stroke_width(1)))
                                .map_err(|e| e.to_string())?;
                            // Caps, on a linear x axis (a log axis has no constant width).
                            if !self.log_x {
                                let w = 0.006 * xspan;
                                for yb in [lo, high] {
                                    chart
                                        .draw_series(LineSeries::new(vec![(p.0 - w, yb), (p.0 + w, yb)], c.stroke_width(1)))
                                        .map_err(|e| e.to_string())?;
                                }
                            }
                        }
                    }
                    let style = if hollow { c.stroke_width(2) } else { c.filled() };
                    let drawn = chart.draw_series(pts.iter().map(|&(x, y)| Circle::new((x, y), 4, style))).map_err(|e| e.to_string())?;
                    // A series with nothing to draw (e.g. a quantity one code lacks) stays out of the legend.
                    if !pts.is_empty() {
                        drawn.label(s.name.clone()).legend(move |(x, y)| Circle::new((x + 9, y), 4, style));
                    }
                }
                for (x, y, text) in self.placed_labels(x0, x1, y0, y1) {
                    chart
                        .draw_series(std::iter::once(Text::new(text, (x, y), ("sans-serif", 11).into_font().color(&RGBColor(60, 60, 60)))))
                        .map_err(|e| e.to_string())?;
                }
                // With a key panel the legend goes there, under the key (`draw`).
                if self.key.is_empty() {
                    chart
                        .configure_series_labels()
                        .position(self.legend_place(x0, x1, y0, y1).position())
                        .background_style(WHITE.mix(0.85))
                        .border_style(BLACK)
                        .label_font(("sans-serif", 13))
                        .draw()
                        .map_err(|e| e.to_string())?;
                }
            }};
        }
        match (self.log_x, self.log_y) {
            (true, true) => body!(b.build_cartesian_2d((x0.max(1e-12)..x1).log_scale(), (y0..y1).log_scale()).map_err(|e| e.to_string())?),
            (true, false) => body!(b.build_cartesian_2d((x0.max(1e-12)..x1).log_scale(), y0..y1).map_err(|e| e.to_string())?),
            (false, true) => body!(b.build_cartesian_2d(x0..x1, (y0..y1).log_scale()).map_err(|e| e.to_string())?),
            (false, false) => body!(b.build_cartesian_2d(x0..x1, y0..y1).map_err(|e| e.to_string())?),
        }
        root.present().map_err(|e| e.to_string())?;
        Ok(())
    }

    /// The point labels moved apart so that none covers another: in the plot's approximate pixel
    /// space (a 900 x 620 image), each label tries its own height, then one and two text lines
    /// above and below, and joins a neighbour it would still cover ("a / b") as a last resort.
    fn placed_labels(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> Vec<(f64, f64, String)> {
        let (pw, ph) = self.plot_px();
        const LINE: f64 = 13.0;
        let from = |p: f64, lo: f64, hi: f64, log: bool, len: f64| if log { (lo.ln() + p / len * (hi.ln() - lo.ln())).exp() } else { lo + p / len * (hi - lo) };
        let mut boxes: Vec<(f64, f64, f64, String, f64, f64)> = vec![]; // px, py (top), width, text, x, y
        let mut order: Vec<&(f64, f64, String)> = self.labels.iter().filter(|l| !(self.log_y && l.1 <= 0.0) && !(self.log_x && l.0 <= 0.0)).collect();
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (x, y, text) in order {
            let px = to_px(*x, x0, x1, self.log_x, pw) + 6.0;
            let py = ph - to_px(*y, y0, y1, self.log_y, ph);
            let w = 6.2 * text.chars().count() as f64;
            // A few pixels of air between labels: "5" beside "9.5" must not read as "59.5".
            const AIR: f64 = 4.0;
            let hits = |qy: f64, bs: &[(f64, f64, f64, String, f64, f64)]| bs.iter().position(|b| px < b.0 + b.2 + AIR && b.0 < px + w + AIR && qy < b.1 + LINE && b.1 < qy + LINE);
            match [0.0, -LINE, LINE, -2.0 * LINE, 2.0 * LINE].iter().map(|d| py + d).find(|&qy| hits(qy, &boxes).is_none()) {
                Some(qy) => boxes.push((px, qy, w, text.clone(), *x, from(ph - qy, y0, y1, self.log_y, ph))),
                None => {
                    let k = hits(py, &boxes).expect("a collision");
                    boxes[k].3 = format!("{} / {text}", boxes[k].3);
                    boxes[k].2 += w + 18.0;
                }
            }
        }
        boxes.into_iter().map(|b| (b.4, b.5, b.3)).collect()
    }

    /// The plot area in pixels, roughly (the image less the caption, margins and axis labels).
    fn plot_px(&self) -> (f64, f64) {
        (800.0, self.size().1 as f64 - 100.0)
    }

    /// Legend entries (name, colour, filled) in the order plotters draws them; for the key panel.
    fn legend_entries(&self) -> Vec<(String, RGBColor, LegendMark)> {
        let dark = RGBColor(70, 70, 70);
        let mut out: Vec<(String, RGBColor, LegendMark)> = self.hlines.iter().filter(|h| !h.1.is_empty()).map(|h| (h.1.clone(), dark, LegendMark::Line)).collect();
        out.extend(self.vlines.iter().map(|v| (v.1.clone(), RGBColor(120, 120, 120), LegendMark::Line)));
        out.extend(self.curves.iter().enumerate().map(|(k, c)| (c.name.clone(), COLORS[COLORS.len() - 1 - k % COLORS.len()], LegendMark::Line)));
        out.extend(
            self.series
                .iter()
                .enumerate()
                .filter(|(_, s)| s.points.iter().any(|p| !self.log_y || p.1 > 0.0))
                .map(|(k, s)| {
                    let (c, hollow) = series_style(s, k);
                    (s.name.clone(), c, if hollow { LegendMark::Hollow } else { LegendMark::Filled })
                }),
        );
        out
    }

    /// [`LegendAt::Auto`] resolved: in the plot's approximate pixel space (as the labels), the
    /// place whose legend-sized box holds the fewest points, error-bar ends and labels (first
    /// of the equals in the order lower right, upper right, lower left, upper left, middle right).
    fn legend_place(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> LegendAt {
        if self.legend_at != LegendAt::Auto {
            return self.legend_at;
        }
        let (pw, ph) = self.plot_px();
        let names: Vec<String> = self.legend_entries().into_iter().map(|e| e.0).collect();
        let (bw, bh) = (40.0 + 7.5 * names.iter().map(|n| n.chars().count()).max().unwrap_or(0) as f64, 12.0 + 17.0 * names.len() as f64);
        let mut marks: Vec<(f64, f64)> = vec![];
        let drawable = |x: f64, y: f64| x.is_finite() && y.is_finite() && !(self.log_x && x <= 0.0) && !(self.log_y && y <= 0.0);
        for p in self.series.iter().chain(&self.curves).flat_map(|s| s.points.iter()) {
            for y in [p.1, p.1 + p.2, p.1 - p.2, p.1 + 0.5 * p.2, p.1 - 0.5 * p.2] {
                if drawable(p.0, y) {
                    marks.push((to_px(p.0, x0, x1, self.log_x, pw), to_px(y, y0, y1, self.log_y, ph)));
                }
            }
        }
        marks.extend(self.labels.iter().filter(|l| drawable(l.0, l.1)).map(|l| (to_px(l.0, x0, x1, self.log_x, pw) + 10.0, to_px(l.1, y0, y1, self.log_y, ph))));
        let boxes = [
            (LegendAt::LowerRight, (pw - bw, 0.0)),
            (LegendAt::UpperRight, (pw - bw, ph - bh)),
            (LegendAt::LowerLeft, (0.0, 0.0)),
            (LegendAt::UpperLeft, (0.0, ph - bh)),
            (LegendAt::MiddleRight, (pw - bw, 0.5 * (ph - bh))),
        ];
        let covered = |(bx, by): (f64, f64)| marks.iter().filter(|m| m.0 >= bx && m.0 <= bx + bw && m.1 >= by && m.1 <= by + bh).count();
        boxes.iter().min_by_key(|b| covered(b.1)).map(|b| b.0).unwrap_or(LegendAt::MiddleRight)
    }

    /// Write `stem.png` and `stem.svg` (each atomically: drawn to a temporary name, then renamed).
    pub fn save(&self, stem: &Path) -> Result<()> {
        save_drawing(self, stem)
    }
}

impl Drawing for Chart {
    const KIND: &'static str = "chart";
    fn size(&self) -> (u32, u32) {
        if self.key.is_empty() {
            return (900, 620);
        }
        // The key, a blank line, then the legend; the chart grows as tall as they need.
        let lines = self.key.len() + 1 + self.legend_entries().len();
        (900 + KEY_WIDTH, 620.max(60 + KEY_LINE as u32 * lines as u32))
    }
    fn draw<DB: DrawingBackend>(&self, root: DrawingArea<DB, Shift>) -> std::result::Result<(), String>
    where
        DB::ErrorType: 'static,
    {
        if self.key.is_empty() {
            return self.draw_chart(root);
        }
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (plot, key) = root.split_horizontally(900);
        self.draw_chart(plot)?;
        // The key, one line each from below the title, then the legend.
        let style = ("sans-serif", 12).into_font().color(&RGBColor(40, 40, 40));
        let top = 50;
        for (k, line) in self.key.iter().enumerate() {
            key.draw(&Text::new(line.clone(), (4, top + KEY_LINE * k as i32), style.clone())).map_err(|e| e.to_string())?;
        }
        let top = top + KEY_LINE * (self.key.len() as i32 + 1);
        for (k, (name, c, mark)) in self.legend_entries().into_iter().enumerate() {
            let y = top + KEY_LINE * k as i32;
            let mid = y + 6;
            match mark {
                LegendMark::Line => key.draw(&PathElement::new(vec![(6, mid), (24, mid)], c.stroke_width(2))),
                LegendMark::Filled => key.draw(&Circle::new((15, mid), 4, c.filled())),
                LegendMark::Hollow => key.draw(&Circle::new((15, mid), 4, c.stroke_width(2))),
            }
            .map_err(|e| e.to_string())?;
            key.draw(&Text::new(name, (32, y), style.clone())).map_err(|e| e.to_string())?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Infinite and NaN values (a one-seed interval, a missing reading) are left out or drawn to
    /// the frame, and the chart is written in bounded time (it used to spin in plotters' ticks).
    #[test]
    fn non_finite_values_and_ranges_draw_in_bounded_time() {
        let dir = tempfile::tempdir().unwrap();
        let stem = dir.path().join("nonfinite");
        let chart = Chart {
            series: vec![Series {
                name: "difference".into(),
                points: vec![(0.0, 0.01, f64::INFINITY), (50.0, f64::NAN, 0.0), (f64::INFINITY, 1.0, 0.0), (100.0, -0.02, 0.005)],
                line: false,
                hollow: false,
            }],
            ranges: vec![vec![(f64::NEG_INFINITY, f64::INFINITY), (0.0, 1.0), (0.0, 1.0), (-0.03, -0.01)]],
            hlines: vec![(0.005, "+0.005".into()), (-0.005, "-0.005".into())],
            y_range: Some((f64::NEG_INFINITY, f64::INFINITY)),
            x_range: Some((f64::NAN, 100.0)),
            ..Default::default()
        };
        let (tx, rx) = std::sync::mpsc::channel();
        let s = stem.clone();
        std::thread::spawn(move || tx.send(chart.save(&s).map_err(|e| e.to_string())).unwrap());
        let r = rx.recv_timeout(std::time::Duration::from_secs(60)).expect("the chart was not written within 60 s");
        r.unwrap();
        assert!(stem.with_extension("png").exists() && stem.with_extension("svg").exists());
    }

    /// A median with its range: the bar spans low..high (not y +- a half-width), the axis holds
    /// it, and the chart draws on a log x axis.
    #[test]
    fn ranges_set_the_bars_and_the_axis() {
        let series = vec![Series { name: "median".into(), points: vec![(1e3, 10.0, 0.0), (1e4, 12.0, 0.0)], line: true, hollow: false }];
        let plain = Chart { series: series.clone(), log_x: true, ..Default::default() };
        let (_, _, lo, hi) = plain.bounds();
        assert!(lo > 9.0 && hi < 13.0, "{lo} {hi}");
        let ranged = Chart { series, ranges: vec![vec![(9.5, 30.0), (11.0, 12.5)]], log_x: true, ..Default::default() };
        let (_, _, lo, hi) = ranged.bounds();
        assert!(lo < 9.5 && hi > 30.0 && hi < 33.0, "{lo} {hi}");
        let dir = tempfile::tempdir().unwrap();
        ranged.save(&dir.path().join("ranged")).unwrap();
        assert!(dir.path().join("ranged.png").exists() && dir.path().join("ranged.svg").exists());
    }
}
