//! A text file written as it comes and put in place only when complete:
//! the long-trial outputs (row by row, fit by fit) that cannot be held in
//! memory and written at once with [`super::write_atomic`].

use std::io::Write as _;
use std::path::{Path, PathBuf};

use super::ReportError;

/// A text file under construction: the text goes to `path.partial-<pid>`
/// and [`StreamedFile::finish`] syncs it and renames it to `path`, so that
/// a reader never sees a half-written file under the final name. A file
/// dropped without `finish` leaves only its `.partial-<pid>`.
#[derive(Debug)]
pub struct StreamedFile {
    path: PathBuf,
    partial: PathBuf,
    out: std::io::BufWriter<std::fs::File>,
}

impl StreamedFile {
    /// Starts `path` (its parent folder created if needed).
    ///
    /// # Errors
    /// [`ReportError::Io`] naming `path`.
    pub fn create(path: &Path) -> Result<Self, ReportError> {
        let io = |source| ReportError::Io { path: path.to_owned(), source };
        if let Some(parent) = path.parent() {
            std::fs::create_dir_all(parent).map_err(io)?;
        }
        let mut partial = path.as_os_str().to_owned();
        partial.push(format!(".partial-{}", std::process::id()));
        let partial = PathBuf::from(partial);
        #[expect(
            clippy::disallowed_methods,
            reason = "the partial file of the atomic streamed writer, renamed into place by finish"
        )]
        let file = std::fs::File::create(&partial).map_err(io)?;
        Ok(Self { path: path.to_owned(), partial, out: std::io::BufWriter::new(file) })
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Appends `text`.
    ///
    /// # Errors
    /// [`ReportError::Io`] naming the final path.
    pub fn write_str(&mut self, text: &str) -> Result<(), ReportError> {
        self.out
            .write_all(text.as_bytes())
            .map_err(|source| ReportError::Io { path: self.path.clone(), source })
    }

    /// Flushes and syncs the file and renames it into place.
    ///
    /// # Errors
    /// [`ReportError::Io`] naming the final path.
    pub fn finish(self) -> Result<(), ReportError> {
        let io = |source| ReportError::Io { path: self.path.clone(), source };
        let file = self.out.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)?;
        std::fs::rename(&self.partial, &self.path).map_err(io)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_appears_under_its_name_only_when_finished() {
        let dir = std::env::temp_dir().join(format!("regen-leg-streamed-{}", std::process::id()));
        let path = dir.join("sub").join("rows.txt");
        let mut file = StreamedFile::create(&path).unwrap();
        file.write_str("a,b\n").unwrap();
        file.write_str("1,2\n").unwrap();
        assert!(!path.exists(), "a file under construction must not be visible");
        file.finish().unwrap();
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "a,b\n1,2\n");
        let left: Vec<_> = std::fs::read_dir(path.parent().unwrap()).unwrap().flatten().collect();
        assert_eq!(left.len(), 1, "no partial file is left: {left:?}");
        std::fs::remove_dir_all(dir).unwrap();
    }
}
