//! Text read line by line from a file, with the rules of every reader
//! ([`super`]): a UTF-8 byte-order mark dropped, LF, CRLF or a lone CR as
//! line end, and the first byte that is not UTF-8 an error naming its byte
//! offset (from 0) and line (from 1). Only the current line is held in
//! memory, so a file of any length can be read.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};

use crate::error::{GaitDataError, Result};

/// The UTF-8 byte-order mark.
const BOM: [u8; 3] = [0xEF, 0xBB, 0xBF];

/// One line of a [`TextLines`] reader.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Line<'a> {
    /// 1-based line number.
    pub number: usize,
    /// The text, without its line end.
    pub text: &'a str,
    /// Whether a line end followed (false only for a last line the file
    /// ends inside).
    pub terminated: bool,
}

/// A file's lines, read one at a time ([`TextLines::next_line`]).
#[derive(Debug)]
pub struct TextLines<R> {
    reader: R,
    path: PathBuf,
    /// Bytes of the current line (without its line end).
    bytes: Vec<u8>,
    /// The current line as text.
    text: String,
    /// Line number of the last line given (0 before the first).
    number: usize,
    /// Byte offset of the start of the line being read.
    line_start: u64,
    /// Bytes consumed from the file.
    consumed: u64,
    /// A CR ended the last line: a LF right after it belongs to that line end.
    after_cr: bool,
    /// The file starts with a UTF-16 byte-order mark.
    utf16: bool,
    /// Whether a line end followed the last line given.
    terminated: bool,
}

impl TextLines<BufReader<std::fs::File>> {
    /// Opens `path` for reading line by line.
    ///
    /// # Errors
    /// [`GaitDataError::Io`].
    pub fn open(path: &Path) -> Result<Self> {
        let file = std::fs::File::open(path)
            .map_err(|source| GaitDataError::Io { path: path.to_owned(), source })?;
        Ok(Self::new(BufReader::with_capacity(1 << 16, file), path))
    }
}

impl<R: BufRead> TextLines<R> {
    /// Lines of `reader`; `path` names it in errors.
    pub fn new(reader: R, path: &Path) -> Self {
        Self {
            reader,
            path: path.to_owned(),
            bytes: Vec::new(),
            text: String::new(),
            number: 0,
            line_start: 0,
            consumed: 0,
            after_cr: false,
            utf16: false,
            terminated: true,
        }
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The next line, or `None` at the end of the file (a final line end
    /// gives no empty last line).
    ///
    /// # Errors
    /// [`GaitDataError::Io`]; [`GaitDataError::Encoding`] at the first byte
    /// of the line that is not UTF-8 (offset from the start of the file).
    pub fn next_line(&mut self) -> Result<Option<Line<'_>>> {
        self.bytes.clear();
        self.line_start = self.consumed;
        let terminated = loop {
            let buf = match self.reader.fill_buf() {
                Ok(b) => b,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(source) => return Err(GaitDataError::Io { path: self.path.clone(), source }),
            };
            if buf.is_empty() {
                if self.bytes.is_empty() {
                    return Ok(None);
                }
                break false;
            }
            if self.after_cr {
                self.after_cr = false;
                if buf[0] == b'\n' {
                    self.reader.consume(1);
                    self.consumed += 1;
                    self.line_start = self.consumed;
                    continue;
                }
            }
            match buf.iter().position(|&b| b == b'\n' || b == b'\r') {
                Some(i) => {
                    self.after_cr = buf[i] == b'\r';
                    self.bytes.extend_from_slice(&buf[..i]);
                    self.reader.consume(i + 1);
                    self.consumed += i as u64 + 1;
                    break true;
                }
                None => {
                    let n = buf.len();
                    self.bytes.extend_from_slice(buf);
                    self.reader.consume(n);
                    self.consumed += n as u64;
                }
            }
        };
        self.number += 1;
        self.terminated = terminated;
        let mut skip = 0;
        if self.number == 1 {
            self.utf16 =
                self.bytes.starts_with(&[0xFF, 0xFE]) || self.bytes.starts_with(&[0xFE, 0xFF]);
            if self.bytes.starts_with(&BOM) {
                skip = BOM.len();
            }
        }
        match std::str::from_utf8(&self.bytes[skip..]) {
            Ok(s) => {
                self.text.clear();
                self.text.push_str(s);
            }
            Err(e) => {
                let at = skip + e.valid_up_to();
                let reason = if self.utf16 {
                    "the file is UTF-16; save it as UTF-8".to_owned()
                } else {
                    format!("byte 0x{:02X} is not UTF-8; save the file as UTF-8", self.bytes[at])
                };
                return Err(GaitDataError::Encoding {
                    path: self.path.clone(),
                    byte_offset: (self.line_start + at as u64) as usize,
                    line: self.number,
                    reason,
                });
            }
        }
        Ok(Some(Line { number: self.number, text: &self.text, terminated }))
    }

    /// The first byte that is not UTF-8 in the rest of the file, as the
    /// [`GaitDataError::Encoding`] of [`TextLines::next_line`]; `None` when
    /// the rest is text. A reader whose header makes no sense asks this
    /// before saying so: a binary file is named as one.
    ///
    /// # Errors
    /// [`GaitDataError::Io`].
    pub fn encoding_error_in_rest(&mut self) -> Result<Option<GaitDataError>> {
        loop {
            match self.next_line() {
                Ok(Some(_)) => {}
                Ok(None) => return Ok(None),
                Err(e @ GaitDataError::Encoding { .. }) => return Ok(Some(e)),
                Err(e) => return Err(e),
            }
        }
    }

    /// The next line that is not blank (only spaces and tabs), or `None`.
    ///
    /// # Errors
    /// Those of [`TextLines::next_line`].
    pub fn next_non_blank(&mut self) -> Result<Option<Line<'_>>> {
        loop {
            match self.next_line()? {
                None => return Ok(None),
                Some(l) if l.text.trim().is_empty() => {}
                Some(_) => break,
            }
        }
        Ok(Some(Line { number: self.number, text: &self.text, terminated: self.terminated }))
    }
}

/// Every line of `bytes` through [`TextLines`] with a 3-byte buffer, so
/// that line ends fall across buffer edges.
#[cfg(test)]
fn all_lines(bytes: &[u8]) -> Result<Vec<(usize, String, bool)>> {
    let mut lines = TextLines::new(std::io::BufReader::with_capacity(3, bytes), Path::new("f.txt"));
    let mut out = Vec::new();
    while let Some(l) = lines.next_line()? {
        out.push((l.number, l.text.to_owned(), l.terminated));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn texts(bytes: &[u8]) -> Vec<(usize, String, bool)> {
        all_lines(bytes).expect("valid text")
    }

    #[test]
    fn line_ends_lf_crlf_lone_cr_across_buffer_edges() {
        // A 3-byte buffer splits CRLF pairs and lines across reads.
        let got = texts(b"ab\r\ncd\ref\ngh");
        assert_eq!(
            got,
            vec![
                (1, "ab".into(), true),
                (2, "cd".into(), true),
                (3, "ef".into(), true),
                (4, "gh".into(), false)
            ]
        );
        let got = texts(b"a\r\r\nb\n");
        assert_eq!(got, vec![(1, "a".into(), true), (2, "".into(), true), (3, "b".into(), true)]);
        assert!(texts(b"").is_empty());
        assert_eq!(texts(b"\n"), vec![(1, "".into(), true)]);
    }

    #[test]
    fn bom_dropped_and_encoding_errors_name_offset_and_line() {
        assert_eq!(texts(b"\xEF\xBB\xBFx\n"), vec![(1, "x".into(), true)]);
        let e = all_lines(b"ab\ncd\r\xE9x").unwrap_err();
        assert!(matches!(e, GaitDataError::Encoding { byte_offset: 6, line: 3, .. }), "{e}");
        let e = all_lines(b"\xEF\xBB\xBFa\xFF\n").unwrap_err();
        assert!(matches!(e, GaitDataError::Encoding { byte_offset: 4, line: 1, .. }), "{e}");
        let e = all_lines(&[0xFF, 0xFE, b'a', 0]).unwrap_err();
        assert!(e.to_string().contains("UTF-16"), "{e}");
    }

    #[test]
    fn encoding_error_in_the_rest_of_the_file() {
        let mut lines = TextLines::new(&b"a\nb\n\x80c\n"[..], Path::new("f"));
        assert!(lines.next_line().unwrap().is_some());
        let e = lines.encoding_error_in_rest().unwrap().expect("byte 4 is not UTF-8");
        assert!(matches!(e, GaitDataError::Encoding { byte_offset: 4, line: 3, .. }), "{e}");
        let mut lines = TextLines::new(&b"a\nb\n"[..], Path::new("f"));
        assert!(lines.encoding_error_in_rest().unwrap().is_none());
    }

    #[test]
    fn non_blank_lines_keep_numbers_and_the_cut_end() {
        let mut lines = TextLines::new(&b"\n  \nx\n\ny"[..], Path::new("f"));
        let a =
            lines.next_non_blank().unwrap().map(|l| (l.number, l.text.to_owned(), l.terminated));
        assert_eq!(a, Some((3, "x".into(), true)));
        let b =
            lines.next_non_blank().unwrap().map(|l| (l.number, l.text.to_owned(), l.terminated));
        assert_eq!(b, Some((5, "y".into(), false)));
        assert!(lines.next_non_blank().unwrap().is_none());
    }
}
