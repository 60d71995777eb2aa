//! Small SVG scatter plots ([`ScatterPlot`]) and grids of them
//! ([`ScatterFigure`]), for point sets such as the 2-D projections of a
//! Pareto front with single designs marked on them.

use std::fmt::Write as _;
use std::path::Path;

use super::svg::{PALETTE, draw_frame, escape, padded_range};
use super::{ReportError, write_atomic};

/// The symbol of a [`ScatterSeries`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Marker {
    /// A small filled dot (many points, such as a front).
    Dot,
    /// A larger hollow circle.
    Circle,
    /// A filled square.
    Square,
    /// A filled diamond.
    Diamond,
    /// A cross (x).
    Cross,
}

/// One set of points of a [`ScatterPlot`].
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterSeries {
    /// Legend text.
    pub name: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates; a point with a non-finite coordinate is not drawn.
    pub y: Vec<f64>,
    /// The symbol.
    pub marker: Marker,
    /// Also join the points in the given order by a line (a staircase or a
    /// curve through the points).
    pub joined: bool,
    /// Palette index of the colour; `None`: the series' position in the plot.
    pub color: Option<usize>,
}

impl ScatterSeries {
    /// Points drawn with `marker`, not joined.
    pub fn points(name: &str, x: &[f64], y: &[f64], marker: Marker) -> Self {
        Self {
            name: name.to_owned(),
            x: x.to_vec(),
            y: y.to_vec(),
            marker,
            joined: false,
            color: None,
        }
    }

    /// The same series in palette colour `index` (so that one kind of point
    /// has one colour in every panel of a figure).
    #[must_use]
    pub fn colored(self, index: usize) -> Self {
        Self { color: Some(index), ..self }
    }

    /// Points drawn with `marker` and joined in order by a line.
    pub fn joined(name: &str, x: &[f64], y: &[f64], marker: Marker) -> Self {
        Self { joined: true, ..Self::points(name, x, y, marker) }
    }
}

/// An SVG scatter plot with axes, ticks, labels and a legend.
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterPlot {
    /// Title above the plot.
    pub title: String,
    /// Label of the horizontal axis, with unit.
    pub x_label: String,
    /// Label of the vertical axis, with unit.
    pub y_label: String,
    /// The point sets, drawn in order (later ones on top).
    pub series: Vec<ScatterSeries>,
}

impl ScatterPlot {
    /// An empty plot.
    pub fn new(title: &str, x_label: &str, y_label: &str) -> Self {
        Self {
            title: title.to_owned(),
            x_label: x_label.to_owned(),
            y_label: y_label.to_owned(),
            series: Vec::new(),
        }
    }

    /// Adds a series.
    #[must_use]
    pub fn with(mut self, series: ScatterSeries) -> Self {
        self.series.push(series);
        self
    }

    /// The plot as a standalone SVG document (640 x 440).
    pub fn to_svg(&self) -> String {
        ScatterFigure { panels: vec![self.clone()], columns: 1 }.to_svg()
    }

    /// Writes the SVG atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_atomic(path, self.to_svg().as_bytes())
    }

    fn draw(&self, out: &mut String, ox: f64, oy: f64, width: f64, height: f64) {
        let legend_rows = self.series.len() as f64;
        let (left, right, top) = (ox + 75.0, ox + width - 20.0, oy + 30.0);
        let bottom = oy + height - 50.0 - 14.0 * legend_rows;
        let finite = |v: &&f64| v.is_finite();
        let shown = |s: &ScatterSeries| {
            s.x.iter()
                .zip(&s.y)
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .map(|(x, y)| (*x, *y))
                .collect::<Vec<_>>()
        };
        let xs: Vec<f64> =
            self.series.iter().flat_map(|s| shown(s).into_iter().map(|p| p.0)).collect();
        let ys: Vec<f64> =
            self.series.iter().flat_map(|s| shown(s).into_iter().map(|p| p.1)).collect();
        let (x_min, x_max) = padded_range(xs.iter().filter(finite).copied(), 0.05);
        let (y_min, y_max) = padded_range(ys.iter().filter(finite).copied(), 0.05);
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
            bottom + 32.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            out,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle" transform="rotate(-90 {:.1} {:.1})">{}</text>"#,
            ox + 16.0,
            (top + bottom) / 2.0,
            ox + 16.0,
            (top + bottom) / 2.0,
            escape(&self.y_label)
        );
        for (k, series) in self.series.iter().enumerate() {
            let color = PALETTE[series.color.unwrap_or(k) % PALETTE.len()];
            let points = shown(series);
            if series.joined && points.len() > 1 {
                let mut path = String::new();
                for (i, (x, y)) in points.iter().enumerate() {
                    let _ = write!(
                        path,
                        "{}{:.2},{:.2} ",
                        if i == 0 { "M" } else { "L" },
                        sx(*x),
                        sy(*y)
                    );
                }
                let _ = writeln!(
                    out,
                    r#"<path d="{}" fill="none" stroke="{color}" stroke-width="1.2"/>"#,
                    path.trim_end()
                );
            }
            for (x, y) in &points {
                marker(out, series.marker, sx(*x), sy(*y), color);
            }
            let ly = bottom + 48.0 + 14.0 * k as f64;
            marker(out, series.marker, left + 6.0, ly - 4.0, color);
            let _ = writeln!(
                out,
                r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
                left + 16.0,
                ly,
                escape(&series.name)
            );
        }
    }
}

/// One symbol centred at `(x, y)`.
fn marker(out: &mut String, m: Marker, x: f64, y: f64, color: &str) {
    let _ = match m {
        Marker::Dot => {
            writeln!(out, r#"<circle cx="{x:.2}" cy="{y:.2}" r="2" fill="{color}"/>"#)
        }
        Marker::Circle => writeln!(
            out,
            r#"<circle cx="{x:.2}" cy="{y:.2}" r="5" fill="none" stroke="{color}" stroke-width="1.8"/>"#
        ),
        Marker::Square => writeln!(
            out,
            r#"<rect x="{:.2}" y="{:.2}" width="8" height="8" fill="{color}" stroke="black" stroke-width="0.6"/>"#,
            x - 4.0,
            y - 4.0
        ),
        Marker::Diamond => writeln!(
            out,
            r#"<path d="M{x:.2},{:.2} L{:.2},{y:.2} L{x:.2},{:.2} L{:.2},{y:.2} Z" fill="{color}" stroke="black" stroke-width="0.6"/>"#,
            y - 6.0,
            x + 6.0,
            y + 6.0,
            x - 6.0
        ),
        Marker::Cross => writeln!(
            out,
            r#"<path d="M{:.2},{:.2} L{:.2},{:.2} M{:.2},{:.2} L{:.2},{:.2}" stroke="{color}" stroke-width="2"/>"#,
            x - 5.0,
            y - 5.0,
            x + 5.0,
            y + 5.0,
            x - 5.0,
            y + 5.0,
            x + 5.0,
            y - 5.0
        ),
    };
}

/// Several [`ScatterPlot`]s in a grid, one SVG document.
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterFigure {
    /// Panels, filled row by row.
    pub panels: Vec<ScatterPlot>,
    /// Panels per row (at least 1).
    pub columns: usize,
}

impl ScatterFigure {
    /// The figure as one SVG document (640 x 440 per panel, taller when a
    /// panel's legend is long).
    pub fn to_svg(&self) -> String {
        let columns = self.columns.max(1);
        let legend = self.panels.iter().map(|p| p.series.len()).max().unwrap_or(0) as f64;
        let panel_h = 440.0 + 14.0 * legend;
        let rows = self.panels.len().div_ceil(columns).max(1);
        let (w, h) = (640.0 * columns as f64, panel_h * rows as f64);
        let mut out = String::new();
        let _ = writeln!(
            out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(out, r#"<rect width="{w}" height="{h}" fill="white"/>"#);
        for (k, panel) in self.panels.iter().enumerate() {
            let (row, col) = (k / columns, k % columns);
            panel.draw(&mut out, 640.0 * col as f64, panel_h * row as f64, 640.0, panel_h);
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

#[cfg(test)]
mod tests {
    use super::*;

    /// Three finite points and one with a NaN ordinate: three dots drawn
    /// (plus one in the legend), the NaN point left out, a joined series
    /// gets one path through its two finite points.
    #[test]
    fn draws_only_finite_points() {
        let plot = ScatterPlot::new("t", "x (m)", "y (N)")
            .with(ScatterSeries::points(
                "front",
                &[0.0, 1.0, 2.0, 3.0],
                &[1.0, f64::NAN, 0.5, 0.25],
                Marker::Dot,
            ))
            .with(ScatterSeries::joined("line", &[0.0, 1.0], &[1.0, 2.0], Marker::Square));
        let svg = plot.to_svg();
        assert_eq!(svg.matches("<circle").count(), 3 + 1, "{svg}");
        assert_eq!(svg.matches("<path d=\"M").count(), 1, "{svg}");
        assert_eq!(svg.matches("<rect x=").count(), 1 + 2 + 1, "{svg}");
        assert!(svg.contains("x (m)") && svg.contains("y (N)"));
    }
}
