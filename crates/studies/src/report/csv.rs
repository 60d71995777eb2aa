//! CSV tables with units in the header, numbers written so that they read
//! back exactly.

use std::fmt::Write as _;
use std::path::Path;

use super::{ReportError, StreamedFile, write_atomic};

/// A table of numeric columns written as CSV; headers carry the unit
/// (`knee_angle_rad`, `grf_vertical_N`).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CsvTable {
    headers: Vec<String>,
    columns: Vec<Vec<f64>>,
}

impl CsvTable {
    /// An empty table.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends a column.
    ///
    /// # Errors
    /// [`ReportError::ColumnLength`] if its length differs from the first
    /// column's.
    pub fn column(mut self, header: &str, values: &[f64]) -> Result<Self, ReportError> {
        if let Some(first) = self.columns.first()
            && first.len() != values.len()
        {
            return Err(ReportError::ColumnLength {
                column: header.to_owned(),
                expected: first.len(),
                found: values.len(),
            });
        }
        self.headers.push(header.to_owned());
        self.columns.push(values.to_vec());
        Ok(self)
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.columns.first().map_or(0, Vec::len)
    }

    /// The values of the column `header`, if the table has it.
    pub fn values(&self, header: &str) -> Option<&[f64]> {
        self.headers.iter().position(|h| h == header).map(|k| self.columns[k].as_slice())
    }

    /// The rows whose value in the column `header` satisfies `keep` (the
    /// table unchanged when it has no such column).
    #[must_use]
    pub fn rows_where(&self, header: &str, keep: impl Fn(f64) -> bool) -> Self {
        let Some(key) = self.values(header) else { return self.clone() };
        let rows: Vec<usize> = (0..key.len()).filter(|&k| keep(key[k])).collect();
        Self {
            headers: self.headers.clone(),
            columns: self.columns.iter().map(|c| rows.iter().map(|&k| c[k]).collect()).collect(),
        }
    }

    /// The CSV text: one header line, then one line per row; numbers in
    /// Rust's shortest round-trip form, so no precision is lost.
    pub fn to_csv_string(&self) -> String {
        let mut out = self.headers.join(",");
        out.push('\n');
        for row in 0..self.rows() {
            for (k, column) in self.columns.iter().enumerate() {
                if k > 0 {
                    out.push(',');
                }
                let _ = write!(out, "{}", column[row]);
            }
            out.push('\n');
        }
        out
    }

    /// Writes the CSV atomically.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn write(&self, path: &Path) -> Result<(), ReportError> {
        write_atomic(path, self.to_csv_string().as_bytes())
    }
}

impl CsvTable {
    /// The column headers, in order.
    pub fn headers(&self) -> &[String] {
        &self.headers
    }
}

/// A CSV file written row by row: the per-stride outputs of a run in one
/// file per kind (a fit's, a stride's time series one after the other),
/// each row led by text label columns that say which stride and which
/// series it belongs to. Only the current row is held. The file is written
/// to `path.partial-<pid>` and renamed into place by [`CsvRows::finish`].
#[derive(Debug)]
pub struct CsvRows {
    file: StreamedFile,
    labels: usize,
    headers: Vec<String>,
    rows: usize,
}

/// `text` as a CSV field: quoted (quotes doubled) when it holds a comma, a
/// quote or a line end.
fn csv_field(text: &str) -> std::borrow::Cow<'_, str> {
    if text.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", text.replace('"', "\"\"")).into()
    } else {
        text.into()
    }
}

impl CsvRows {
    /// Starts the file `path` with the header: `labels` (text columns)
    /// then `headers` (numeric columns).
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn create(path: &Path, labels: &[&str], headers: &[&str]) -> Result<Self, ReportError> {
        let mut rows = Self {
            file: StreamedFile::create(path)?,
            labels: labels.len(),
            headers: headers.iter().map(|h| (*h).to_owned()).collect(),
            rows: 0,
        };
        let line: Vec<std::borrow::Cow<'_, str>> =
            labels.iter().chain(headers).map(|h| csv_field(h)).collect();
        rows.line(&line.join(","))?;
        Ok(rows)
    }

    /// [`CsvRows::create`] with the numeric headers of `like`.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn create_like(path: &Path, labels: &[&str], like: &CsvTable) -> Result<Self, ReportError> {
        let headers: Vec<&str> = like.headers.iter().map(String::as_str).collect();
        Self::create(path, labels, &headers)
    }

    fn line(&mut self, text: &str) -> Result<(), ReportError> {
        self.file.write_str(text)?;
        self.file.write_str("\n")
    }

    /// Appends every row of `table`, led by `labels`; the table's headers
    /// must be the file's numeric headers.
    ///
    /// # Errors
    /// [`ReportError::ColumnLength`] for a label count or a header that
    /// differs from the file's (naming it); [`ReportError::Io`].
    pub fn append(&mut self, labels: &[&str], table: &CsvTable) -> Result<(), ReportError> {
        if labels.len() != self.labels {
            return Err(ReportError::ColumnLength {
                column: format!("labels of {}", self.file.path().display()),
                expected: self.labels,
                found: labels.len(),
            });
        }
        if let Some((k, h)) =
            table.headers.iter().enumerate().find(|(k, h)| self.headers.get(*k) != Some(h))
        {
            return Err(ReportError::ColumnLength {
                column: format!(
                    "{h} (column {} of {})",
                    self.labels + k + 1,
                    self.file.path().display()
                ),
                expected: self.headers.len(),
                found: table.headers.len(),
            });
        }
        if table.headers.len() != self.headers.len() {
            return Err(ReportError::ColumnLength {
                column: format!("columns of {}", self.file.path().display()),
                expected: self.headers.len(),
                found: table.headers.len(),
            });
        }
        let lead: Vec<std::borrow::Cow<'_, str>> = labels.iter().map(|l| csv_field(l)).collect();
        let lead = lead.join(",");
        let mut text = String::new();
        for row in 0..table.rows() {
            text.clear();
            text.push_str(&lead);
            for (k, column) in table.columns.iter().enumerate() {
                let separator = if k == 0 && lead.is_empty() { "" } else { "," };
                let _ = write!(text, "{separator}{}", column[row]);
            }
            self.line(&text)?;
            self.rows += 1;
        }
        Ok(())
    }

    /// Data rows written so far.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Flushes the file and renames it into place.
    ///
    /// # Errors
    /// [`ReportError::Io`].
    pub fn finish(self) -> Result<(), ReportError> {
        self.file.finish()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_without_labels_append_to_the_text_of_one_table() {
        let a =
            CsvTable::new().column("time_s", &[0.0, 0.01]).unwrap().column("q_rad", &[1.5, -2.0]);
        let b = CsvTable::new().column("time_s", &[0.02]).unwrap().column("q_rad", &[0.25]);
        let whole = CsvTable::new()
            .column("time_s", &[0.0, 0.01, 0.02])
            .unwrap()
            .column("q_rad", &[1.5, -2.0, 0.25])
            .unwrap();
        let dir = std::env::temp_dir().join(format!("regen-leg-csvrows-{}", std::process::id()));
        let path = dir.join("rows.csv");
        let (a, b) = (a.unwrap(), b.unwrap());
        let mut rows = CsvRows::create_like(&path, &[], &a).unwrap();
        rows.append(&[], &a).unwrap();
        rows.append(&[], &b).unwrap();
        assert_eq!(rows.rows(), 3);
        rows.finish().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), whole.to_csv_string());
        std::fs::remove_dir_all(dir).unwrap();
    }

    #[test]
    fn rows_where_keeps_the_rows_whose_key_passes() {
        let t = CsvTable::new()
            .column("time_s", &[0.0, 0.5, 1.0])
            .unwrap()
            .column("x_m", &[1.0, 2.0, 3.0])
            .unwrap();
        let kept = t.rows_where("time_s", |s| s >= 0.5);
        assert_eq!(kept.values("x_m"), Some(&[2.0, 3.0][..]));
        assert_eq!(t.rows_where("no such column", |_| false), t);
    }
}
