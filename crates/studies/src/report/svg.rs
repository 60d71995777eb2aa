//! Small SVG line plots ([`LinePlot`]) and grids of them ([`Figure`]), for
//! the figures of the chapter reproductions.

use std::fmt::Write as _;
use std::path::Path;

use super::{ReportError, write_atomic};

/// One line of a [`LinePlot`].
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (non-finite points break the line).
    pub y: Vec<f64>,
    /// Drawn dashed (e.g. a reference or the thesis' curve).
    pub dashed: bool,
}

pub(super) const PALETTE: [&str; 8] =
    ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"];

/// A small SVG line plot with axes, ticks, labels and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct LinePlot {
    /// Title above the plot.
    pub title: String,
    /// Label of the horizontal axis, with unit.
    pub x_label: String,
    /// Label of the vertical axis, with unit.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
}

impl LinePlot {
    /// An empty plot.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_owned(),
            x_label: x_label.to_owned(),
            y_label: y_label.to_owned(),
            series: Vec::new(),
        }
    }

    /// Adds a solid line.
    pub fn series(mut self, name: &str, x: &[f64], y: &[f64]) -> Self {
        self.series.push(Series {
            name: name.to_owned(),
            x: x.to_vec(),
            y: y.to_vec(),
            dashed: false,
        });
        self
    }

    /// Adds a dashed line.
    pub fn dashed_series(mut self, name: &str, x: &[f64], y: &[f64]) -> Self {
        self.series.push(Series {
            name: name.to_owned(),
            x: x.to_vec(),
            y: y.to_vec(),
            dashed: true,
        });
        self
    }

    /// The plot as a standalone SVG document (640 x 400).
    pub fn to_svg(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="640" height="400" viewBox="0 0 640 400" font-family="sans-serif" font-size="12">"#
        );
        out.push_str(r##"<rect width="640" height="400" fill="white"/>"##);
        self.draw(&mut out, 0.0, 0.0, 640.0, 400.0);
        out.push_str("</svg>\n");
        out
    }

    /// Writes the SVG atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_atomic(path, self.to_svg().as_bytes())
    }

    fn draw(&self, out: &mut String, ox: f64, oy: f64, width: f64, height: f64) {
        let (left, right, top, bottom) =
            (ox + 70.0, ox + width - 20.0, oy + 30.0, oy + height - 45.0);
        let finite = |v: &&f64| v.is_finite();
        let xs = self.series.iter().flat_map(|s| s.x.iter()).filter(finite);
        let ys = self.series.iter().flat_map(|s| s.y.iter()).filter(finite);
        let (x_min, x_max) = padded_range(xs.copied(), 0.0);
        let (y_min, y_max) = padded_range(ys.copied(), 0.05);
        let sx = |x: f64| left + (x - x_min) / (x_max - x_min) * (right - left);
        let sy = |y: f64| bottom - (y - y_min) / (y_max - y_min) * (bottom - top);
        draw_frame(
            out,
            (left, right, top, bottom),
            (x_min, x_max),
            (y_min, y_max),
            &self.title,
            oy,
        );
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            (left + right) / 2.0,
            oy + height - 10.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">{}</text>"#,
            ox + 18.0,
            (top + bottom) / 2.0,
            ox + 18.0,
            (top + bottom) / 2.0,
            escape(&self.y_label)
        );
        for (k, series) in self.series.iter().enumerate() {
            let color = PALETTE[k % PALETTE.len()];
            let dash = if series.dashed { r#" stroke-dasharray="6 4""# } else { "" };
            let mut path = String::new();
            let mut pen_down = false;
            for (&x, &y) in series.x.iter().zip(&series.y) {
                if x.is_finite() && y.is_finite() {
                    let _ = write!(
                        path,
                        "{}{:.2},{:.2} ",
                        if pen_down { "L" } else { "M" },
                        sx(x),
                        sy(y)
                    );
                    pen_down = true;
                } else {
                    pen_down = false;
                }
            }
            let _ = writeln!(
                out,
                r#"<path d="{}" fill="none" stroke="{color}" stroke-width="1.5"{dash}/>"#,
                path.trim_end()
            );
            let ly = top + 14.0 + 15.0 * k as f64;
            let _ = writeln!(
                out,
                r#"<line x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{color}" stroke-width="2"{dash}/><text x="{:.1}" y="{:.1}">{}</text>"#,
                right - 150.0,
                ly - 4.0,
                right - 130.0,
                ly - 4.0,
                right - 125.0,
                ly,
                escape(&series.name)
            );
        }
    }
}

/// Several [`LinePlot`]s in a grid, one SVG document (like the thesis'
/// multi-panel figures).
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// Panels, filled row by row.
    pub panels: Vec<LinePlot>,
    /// Panels per row (at least 1).
    pub columns: usize,
}

impl Figure {
    /// A figure with `columns` panels per row.
    pub fn new(columns: usize) -> Self {
        Self { panels: Vec::new(), columns: columns.max(1) }
    }

    /// Adds a panel.
    pub fn panel(mut self, plot: LinePlot) -> Self {
        self.panels.push(plot);
        self
    }

    /// The figure as one SVG document (640 x 400 per panel).
    pub fn to_svg(&self) -> String {
        let rows = self.panels.len().div_ceil(self.columns).max(1);
        let (w, h) = (640.0 * self.columns as f64, 400.0 * rows as f64);
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(out, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        for (k, panel) in self.panels.iter().enumerate() {
            let (row, col) = (k / self.columns, k % self.columns);
            panel.draw(&mut out, 640.0 * col as f64, 400.0 * row as f64, 640.0, 400.0);
        }
        out.push_str("</svg>\n");
        out
    }

    /// Writes the SVG atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_atomic(path, self.to_svg().as_bytes())
    }
}

/// A panel's title (above the box, at `oy + 18`), its box
/// `(left, right, top, bottom)` and grey grid lines at the ticks of the
/// data ranges, labelled below and to the left: what every plot panel
/// draws before its data.
pub(super) fn draw_frame(
    out: &mut String,
    (left, right, top, bottom): (f64, f64, f64, f64),
    (x_min, x_max): (f64, f64),
    (y_min, y_max): (f64, f64),
    title: &str,
    oy: f64,
) {
    let sx = |x: f64| left + (x - x_min) / (x_max - x_min) * (right - left);
    let sy = |y: f64| bottom - (y - y_min) / (y_max - y_min) * (bottom - top);
    let _ = writeln!(
        out,
        r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" font-size="14">{}</text>"#,
        (left + right) / 2.0,
        oy + 18.0,
        escape(title)
    );
    let _ = writeln!(
        out,
        r#"<rect x="{left:.1}" y="{top:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="black"/>"#,
        right - left,
        bottom - top
    );
    for tick in ticks(x_min, x_max) {
        let x = sx(tick);
        let _ = writeln!(
            out,
            r##"<line x1="{x:.1}" y1="{top:.1}" x2="{x:.1}" y2="{bottom:.1}" stroke="#ddd"/><text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"##,
            bottom + 15.0,
            format_tick(tick)
        );
    }
    for tick in ticks(y_min, y_max) {
        let y = sy(tick);
        let _ = writeln!(
            out,
            r##"<line x1="{left:.1}" y1="{y:.1}" x2="{right:.1}" y2="{y:.1}" stroke="#ddd"/><text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"##,
            left - 5.0,
            y + 4.0,
            format_tick(tick)
        );
    }
}

pub(super) fn padded_range(values: impl Iterator<Item = f64>, pad: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(1.0) {
        return (lo - 0.5, hi + 0.5);
    }
    let margin = pad * (hi - lo);
    (lo - margin, hi + margin)
}

/// "Nice" tick positions (1, 2, 5 x 10^k) covering `[lo, hi]`.
pub(super) fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let raw = (hi - lo) / 6.0;
    let magnitude = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

pub(super) fn format_tick(v: f64) -> String {
    if v.abs() < 1e-12 {
        "0".to_owned()
    } else if v.abs() >= 1e4 || v.abs() < 1e-3 {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.4}");
        s.trim_end_matches('0').trim_end_matches('.').to_owned()
    }
}

pub(super) fn escape(text: &str) -> String {
    text.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}
