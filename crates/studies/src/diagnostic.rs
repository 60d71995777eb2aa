//! Diagnostics: what a study found doubtful or left out, carried in its
//! report (and so in `summary.json`) and printed on stderr, so that a run
//! that looks fine but is not says so.

use serde::Serialize;

/// How serious a diagnostic is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Severity {
    /// Worth knowing; the result stands.
    Note,
    /// The result is computed but may mislead (read the message).
    Warning,
    /// Part of the study was left out (a stride, a fit); the rest stands.
    Excluded,
}

/// One finding of a study.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Diagnostic {
    /// How serious it is.
    pub severity: Severity,
    /// A stable machine-readable code (`stride_excluded_gap`, `fsm_stuck`).
    pub code: &'static str,
    /// What was found, for a person: names the stride, marker, file or option.
    pub message: String,
}

impl Diagnostic {
    /// A diagnostic of `severity` with a `code` and a message.
    pub fn new(severity: Severity, code: &'static str, message: impl Into<String>) -> Self {
        Self { severity, code, message: message.into() }
    }
}

impl std::fmt::Display for Diagnostic {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let tag = match self.severity {
            Severity::Note => "note",
            Severity::Warning => "warning",
            Severity::Excluded => "excluded",
        };
        write!(f, "{tag} [{}]: {}", self.code, self.message)
    }
}

/// Prints each diagnostic on stderr, prefixed by the study's name.
pub fn print_all(study: &str, diagnostics: &[Diagnostic]) {
    for d in diagnostics {
        eprintln!("{study}: {d}");
    }
}
