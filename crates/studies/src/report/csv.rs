//! CSV tables with units in the header, numbers written so that they read
//! back exactly.

use std::fmt::Write as _;
use std::path::Path;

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
