//! CSV tables with units in the header, numbers written so that they read
//! back exactly.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::{ReportError, write_atomic};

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
    path: PathBuf,
    partial: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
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
        let io = |source| ReportError::Io { path: path.to_owned(), source };
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        let mut partial = path.as_os_str().to_owned();
        partial.push(format!(".partial-{}", std::process::id()));
        let partial = PathBuf::from(partial);
        let file = std::fs::File::create(&partial).map_err(io)?;
        let mut rows = Self {
            path: path.to_owned(),
            partial,
            out: std::io::BufWriter::new(file),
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
        use std::io::Write as _;
        writeln!(self.out, "{text}")
            .map_err(|source| ReportError::Io { path: self.path.clone(), source })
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
                column: format!("labels of {}", self.path.display()),
                expected: self.labels,
                found: labels.len(),
            });
        }
        if let Some((k, h)) =
            table.headers.iter().enumerate().find(|(k, h)| self.headers.get(*k) != Some(h))
        {
            return Err(ReportError::ColumnLength {
                column: format!("{h} (column {} of {})", self.labels + k + 1, self.path.display()),
                expected: self.headers.len(),
                found: table.headers.len(),
            });
        }
        if table.headers.len() != self.headers.len() {
            return Err(ReportError::ColumnLength {
                column: format!("columns of {}", self.path.display()),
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
            for column in &table.columns {
                let _ = write!(text, ",{}", column[row]);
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
        let io = |source| ReportError::Io { path: self.path.clone(), source };
        let file = self.out.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)?;
        std::fs::rename(&self.partial, &self.path).map_err(io)
    }
}
