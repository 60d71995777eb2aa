//! Two SVG figures [`crate::report`] does not draw: a heat map of a matrix
//! (missing cells crossed) and a bar chart with interval whiskers.

use std::fmt::Write as _;
use std::path::Path;

use crate::report::{ReportError, write_atomic};

fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// A matrix drawn as coloured cells (white for the lowest value, dark blue
/// for the highest), each cell labelled with its value; `None` cells are
/// grey with an `x`.
#[derive(Debug, Clone, PartialEq)]
pub struct HeatMap {
    /// Figure title.
    pub title: String,
    /// Label of the rows (left).
    pub row_label: String,
    /// Label of the columns (top).
    pub column_label: String,
    /// Names of the rows.
    pub rows: Vec<String>,
    /// Names of the columns.
    pub columns: Vec<String>,
    /// `values[r][c]`; `None` is a missing (for example infeasible) cell.
    pub values: Vec<Vec<Option<f64>>>,
}

impl HeatMap {
    /// The SVG document.
    #[must_use]
    pub fn to_svg(&self) -> String {
        let (cell_w, cell_h, left, top) = (78.0, 30.0, 130.0, 90.0);
        let width = left + cell_w * self.columns.len() as f64 + 20.0;
        let height = top + cell_h * self.rows.len() as f64 + 30.0;
        let finite = self.values.iter().flatten().flatten().copied().filter(|v| v.is_finite());
        let (lo, hi) =
            finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" font-family=\"sans-serif\" font-size=\"11\">"
        );
        let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"14\">{}</text>",
            width / 2.0,
            escape(&self.title)
        );
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"40\" text-anchor=\"middle\">{}</text>",
            left + cell_w * self.columns.len() as f64 / 2.0,
            escape(&self.column_label)
        );
        let _ = writeln!(s, "<text x=\"8\" y=\"{}\">{}</text>", top - 8.0, escape(&self.row_label));
        for (c, name) in self.columns.iter().enumerate() {
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>",
                left + cell_w * (c as f64 + 0.5),
                top - 8.0,
                escape(name)
            );
        }
        for (r, name) in self.rows.iter().enumerate() {
            let y = top + cell_h * r as f64;
            let _ = writeln!(
                s,
                "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>",
                left - 6.0,
                y + cell_h * 0.65,
                escape(name)
            );
            for c in 0..self.columns.len() {
                let x = left + cell_w * c as f64;
                let v = self.values.get(r).and_then(|row| row.get(c)).copied().flatten();
                match v {
                    Some(v) if v.is_finite() => {
                        let t = if hi > lo { (v - lo) / (hi - lo) } else { 1.0 };
                        let shade = |from: f64, to: f64| (from + t * (to - from)).round() as u8;
                        let (red, green, blue) =
                            (shade(255.0, 8.0), shade(255.0, 48.0), shade(255.0, 107.0));
                        let text = if t > 0.55 { "white" } else { "black" };
                        let _ = writeln!(
                            s,
                            "<rect x=\"{x}\" y=\"{y}\" width=\"{cell_w}\" height=\"{cell_h}\" fill=\"rgb({red},{green},{blue})\" stroke=\"#888\"/><text x=\"{}\" y=\"{}\" text-anchor=\"middle\" fill=\"{text}\">{v:.4}</text>",
                            x + cell_w / 2.0,
                            y + cell_h * 0.65
                        );
                    }
                    _ => {
                        let _ = writeln!(
                            s,
                            "<rect x=\"{x}\" y=\"{y}\" width=\"{cell_w}\" height=\"{cell_h}\" fill=\"#ccc\" stroke=\"#888\"/><text x=\"{}\" y=\"{}\" text-anchor=\"middle\">x</text>",
                            x + cell_w / 2.0,
                            y + cell_h * 0.65
                        );
                    }
                }
            }
        }
        s.push_str("</svg>\n");
        s
    }

    /// Writes the SVG atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`] naming the file.
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_atomic(path, self.to_svg().as_bytes())
    }
}

/// One bar with an optional interval `[low, high]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Bar {
    /// Category label.
    pub label: String,
    /// Bar height.
    pub value: f64,
    /// Interval drawn as a whisker (non-finite ends are not drawn).
    pub interval: Option<[f64; 2]>,
}

/// Groups of bars side by side per category (for example `S_i` and `S_Ti`
/// per variable), with interval whiskers.
#[derive(Debug, Clone, PartialEq)]
pub struct BarChart {
    /// Figure title.
    pub title: String,
    /// Y axis label.
    pub y_label: String,
    /// Series names (legend), one per bar of a group.
    pub series: Vec<String>,
    /// `groups[g][s]`: bar of series `s` in group `g`.
    pub groups: Vec<Vec<Bar>>,
}

impl BarChart {
    /// The SVG document.
    #[must_use]
    pub fn to_svg(&self) -> String {
        const COLOURS: [&str; 4] = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728"];
        let (left, top, plot_h, group_w) = (60.0, 50.0, 260.0, 90.0);
        let width = left + group_w * self.groups.len().max(1) as f64 + 20.0;
        let height = top + plot_h + 110.0;
        let values = self.groups.iter().flatten().flat_map(|b| {
            let iv = b.interval.unwrap_or([b.value, b.value]);
            [b.value, iv[0], iv[1]]
        });
        let (mut lo, mut hi) = values
            .filter(|v| v.is_finite())
            .fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
        if hi <= lo {
            hi = lo + 1.0;
        }
        let pad = 0.05 * (hi - lo);
        lo = if lo < 0.0 { lo - pad } else { lo };
        hi += pad;
        let y_of = |v: f64| top + plot_h * (hi - v.clamp(lo, hi)) / (hi - lo);
        let mut s = String::new();
        let _ = writeln!(
            s,
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{width}\" height=\"{height}\" font-family=\"sans-serif\" font-size=\"11\">"
        );
        let _ = writeln!(s, "<rect width=\"100%\" height=\"100%\" fill=\"white\"/>");
        let _ = writeln!(
            s,
            "<text x=\"{}\" y=\"18\" text-anchor=\"middle\" font-size=\"14\">{}</text>",
            width / 2.0,
            escape(&self.title)
        );
        let _ = writeln!(
            s,
            "<text x=\"14\" y=\"{}\" transform=\"rotate(-90 14 {})\" text-anchor=\"middle\">{}</text>",
            top + plot_h / 2.0,
            top + plot_h / 2.0,
            escape(&self.y_label)
        );
        for k in 0..=4 {
            let v = lo + (hi - lo) * f64::from(k) / 4.0;
            let y = y_of(v);
            let _ = writeln!(
                s,
                "<line x1=\"{left}\" x2=\"{}\" y1=\"{y}\" y2=\"{y}\" stroke=\"#eee\"/><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{v:.3}</text>",
                width - 20.0,
                left - 4.0,
                y + 4.0
            );
        }
        let y0 = y_of(0.0);
        let _ = writeln!(
            s,
            "<line x1=\"{left}\" x2=\"{}\" y1=\"{y0}\" y2=\"{y0}\" stroke=\"black\"/>",
            width - 20.0
        );
        let n_series = self.series.len().max(1) as f64;
        let bar_w = (group_w - 20.0) / n_series;
        for (g, group) in self.groups.iter().enumerate() {
            let gx = left + group_w * g as f64 + 10.0;
            if let Some(first) = group.first() {
                let _ = writeln!(
                    s,
                    "<text x=\"{}\" y=\"{}\" transform=\"rotate(40 {} {})\">{}</text>",
                    gx + 5.0,
                    top + plot_h + 14.0,
                    gx + 5.0,
                    top + plot_h + 14.0,
                    escape(&first.label)
                );
            }
            for (k, bar) in group.iter().enumerate() {
                let x = gx + bar_w * k as f64;
                let colour = COLOURS[k % COLOURS.len()];
                if bar.value.is_finite() {
                    let (ya, yb) = (y_of(bar.value).min(y0), y_of(bar.value).max(y0));
                    let _ = writeln!(
                        s,
                        "<rect x=\"{x}\" y=\"{ya}\" width=\"{}\" height=\"{}\" fill=\"{colour}\"/>",
                        bar_w - 2.0,
                        (yb - ya).max(0.5)
                    );
                }
                if let Some([a, b]) = bar.interval.filter(|[a, b]| a.is_finite() && b.is_finite()) {
                    let xc = x + (bar_w - 2.0) / 2.0;
                    let (ya, yb) = (y_of(a), y_of(b));
                    let _ = writeln!(
                        s,
                        "<line x1=\"{xc}\" x2=\"{xc}\" y1=\"{ya}\" y2=\"{yb}\" stroke=\"black\"/><line x1=\"{}\" x2=\"{}\" y1=\"{ya}\" y2=\"{ya}\" stroke=\"black\"/><line x1=\"{}\" x2=\"{}\" y1=\"{yb}\" y2=\"{yb}\" stroke=\"black\"/>",
                        xc - 3.0,
                        xc + 3.0,
                        xc - 3.0,
                        xc + 3.0
                    );
                }
            }
        }
        for (k, name) in self.series.iter().enumerate() {
            let x = left + 10.0 + 140.0 * k as f64;
            let _ = writeln!(
                s,
                "<rect x=\"{x}\" y=\"30\" width=\"10\" height=\"10\" fill=\"{}\"/><text x=\"{}\" y=\"39\">{}</text>",
                COLOURS[k % COLOURS.len()],
                x + 14.0,
                escape(name)
            );
        }
        s.push_str("</svg>\n");
        s
    }

    /// Writes the SVG atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`] naming the file.
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_atomic(path, self.to_svg().as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn heat_map_marks_missing_cells_and_prints_values() {
        let map = HeatMap {
            title: "t".into(),
            row_label: "design on".into(),
            column_label: "evaluated on".into(),
            rows: vec!["a".into(), "b".into()],
            columns: vec!["a".into(), "b".into()],
            values: vec![vec![Some(0.25), None], vec![Some(0.5), Some(0.125)]],
        };
        let svg = map.to_svg();
        assert_eq!(svg.matches("<rect x=").count(), 4);
        assert_eq!(svg.matches(">x</text>").count(), 1);
        assert!(svg.contains(">0.2500<") && svg.contains(">0.1250<"));
    }

    #[test]
    fn bar_chart_draws_one_bar_and_whisker_per_entry() {
        let bar = |v: f64| Bar { label: "x0".into(), value: v, interval: Some([v - 0.1, v + 0.1]) };
        let chart = BarChart {
            title: "Sobol".into(),
            y_label: "index".into(),
            series: vec!["S1".into(), "ST".into()],
            groups: vec![vec![bar(0.3), bar(0.5)], vec![bar(0.0), bar(0.2)]],
        };
        let svg = chart.to_svg();
        // 4 bars + 2 legend squares (the background rect has no x).
        assert_eq!(svg.matches("<rect x=").count(), 6);
        assert_eq!(svg.matches("stroke=\"black\"/>").count(), 1 + 4 * 3);
    }
}
