//! Tidy checks on the code's shape, run as tests (`cargo test -p xtask`):
//!
//! - no Rust file over `MAX_FILE_LINES` lines;
//! - no function over `MAX_FUNCTION_LINES` lines outside `LONG_FUNCTIONS`;
//! - no type name defined public in two crates (a concept lives once);
//! - the facade `regen-leg` holds re-exports only;
//! - every library warns on `print_stdout`, and `clippy.toml` disallows the
//!   non-atomic file writers;
//! - the code and docs name no file that does not exist, and point no reader
//!   at the shared data folder's own files or at a machine's paths.

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;
    use std::path::{Path, PathBuf};

    /// Longest Rust file (lines).
    const MAX_FILE_LINES: usize = 800;

    /// Longest function (lines, signature to closing brace).
    const MAX_FUNCTION_LINES: usize = 150;

    /// Functions allowed over [`MAX_FUNCTION_LINES`], `(file, function, why)`.
    const LONG_FUNCTIONS: &[(&str, &str, &str)] = &[
        (
            "crates/studies/tests/bad_inputs/cases.rs",
            "corpus",
            "the bad-input corpus: one table of cases, one line each",
        ),
        (
            "crates/studies/src/chapter3/table.rs",
            "table",
            "the Chapter III tables: one row per printed thesis value",
        ),
        (
            "crates/studies/src/chapter5/study/tables.rs",
            "tables",
            "the Chapter V tables: one row per printed thesis value",
        ),
        (
            "crates/studies/examples/chapter5_physics.rs",
            "main",
            "an example read top to bottom, one printed block per loop variant",
        ),
    ];

    use super::super::{root, rust_files, workspace_rust_files};

    fn relative(path: &Path) -> String {
        path.strip_prefix(root()).unwrap_or(path).display().to_string()
    }

    /// A line with its string literals and `//` comment removed, so that
    /// braces inside them are not counted.
    fn code_of(line: &str) -> String {
        let mut out = String::new();
        let mut chars = line.chars().peekable();
        let mut in_string = false;
        while let Some(c) = chars.next() {
            if in_string {
                match c {
                    '\\' => {
                        chars.next();
                    }
                    '"' => in_string = false,
                    _ => {}
                }
                continue;
            }
            match c {
                '"' => in_string = true,
                '\'' => {
                    // A char literal ('{', '\''), not a lifetime ('a).
                    let rest: String = chars.clone().take(3).collect();
                    if rest.starts_with('\\') {
                        chars.next();
                        chars.next();
                        chars.next();
                    } else if rest.chars().nth(1) == Some('\'') {
                        chars.next();
                        chars.next();
                    }
                }
                '/' if chars.peek() == Some(&'/') => break,
                _ => out.push(c),
            }
        }
        out
    }

    /// The name of the function a line declares, if it does.
    fn declared_function(line: &str) -> Option<String> {
        let mut words = line.split_whitespace().peekable();
        while let Some(w) = words.next() {
            let qualifier = w.starts_with("pub")
                || matches!(w, "const" | "async" | "unsafe" | "extern" | "default")
                || w.starts_with('"');
            if w == "fn" {
                let name = words.next()?;
                let name: String =
                    name.chars().take_while(|c| c.is_alphanumeric() || *c == '_').collect();
                return (!name.is_empty()).then_some(name);
            }
            if !qualifier {
                return None;
            }
        }
        None
    }

    /// Every function of `text` with its length in lines: `(name, first
    /// line (1-based), lines)`.
    fn functions(text: &str) -> Vec<(String, usize, usize)> {
        let lines: Vec<&str> = text.lines().collect();
        let mut out = Vec::new();
        for (start, line) in lines.iter().enumerate() {
            let Some(name) = declared_function(line) else { continue };
            let mut depth = 0i64;
            let mut opened = false;
            for (k, l) in lines.iter().enumerate().skip(start) {
                let code = code_of(l);
                for c in code.chars() {
                    match c {
                        '{' => {
                            depth += 1;
                            opened = true;
                        }
                        '}' => depth -= 1,
                        _ => {}
                    }
                }
                if !opened && code.contains(';') {
                    break; // a declaration without a body
                }
                if opened && depth <= 0 {
                    out.push((name.clone(), start + 1, k - start + 1));
                    break;
                }
            }
        }
        out
    }

    #[test]
    fn the_function_scanner_measures_bodies() {
        let text = "fn a() {\n    let s = \"}\";\n    if x { y('{') }\n}\nfn b();\npub(crate) fn c<T>(t: T) -> T where T: Copy {\n    t\n}\n";
        assert_eq!(
            functions(text),
            vec![("a".to_owned(), 1, 4), ("c".to_owned(), 6, 3)],
            "braces in strings and char literals are not counted; a bodiless fn is skipped"
        );
    }

    #[test]
    fn no_file_is_longer_than_the_cap() {
        let long: Vec<String> = workspace_rust_files()
            .iter()
            .filter_map(|f| {
                let n = std::fs::read_to_string(f).ok()?.lines().count();
                (n > MAX_FILE_LINES).then(|| format!("{} ({n} lines)", relative(f)))
            })
            .collect();
        assert!(long.is_empty(), "files over {MAX_FILE_LINES} lines: {long:#?}");
    }

    #[test]
    fn no_function_is_longer_than_the_cap_outside_the_allow_list() {
        let mut long = Vec::new();
        let mut allowed_seen = Vec::new();
        for f in workspace_rust_files() {
            let text = std::fs::read_to_string(&f).unwrap_or_default();
            let rel = relative(&f);
            for (name, line, n) in functions(&text) {
                if n <= MAX_FUNCTION_LINES {
                    continue;
                }
                if LONG_FUNCTIONS.iter().any(|(file, fun, _)| *file == rel && *fun == name) {
                    allowed_seen.push((rel.clone(), name));
                } else {
                    long.push(format!("{rel}:{line} `{name}` ({n} lines)"));
                }
            }
        }
        assert!(long.is_empty(), "functions over {MAX_FUNCTION_LINES} lines: {long:#?}");
        let stale: Vec<_> = LONG_FUNCTIONS
            .iter()
            .filter(|(file, fun, _)| !allowed_seen.iter().any(|(f, n)| f == file && n == fun))
            .map(|(file, fun, _)| format!("{file} `{fun}`"))
            .collect();
        assert!(stale.is_empty(), "allow-list entries no longer long (remove them): {stale:#?}");
    }

    #[test]
    fn no_public_type_name_is_defined_in_two_crates() {
        let mut owners: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let crates = root().join("crates");
        for entry in std::fs::read_dir(&crates).expect("crates/").flatten() {
            let krate = entry.file_name().to_string_lossy().into_owned();
            let mut files = Vec::new();
            rust_files(&entry.path().join("src"), &mut files);
            let mut names: Vec<String> = files
                .iter()
                .filter(|f| f.file_name().is_none_or(|n| n != "tests.rs"))
                .flat_map(|f| {
                    let text = std::fs::read_to_string(f).unwrap_or_default();
                    text.lines()
                        .filter_map(|l| {
                            let rest = l.trim_start().strip_prefix("pub ")?;
                            let rest = ["struct ", "enum ", "trait ", "type "]
                                .iter()
                                .find_map(|k| rest.strip_prefix(k))?;
                            let name: String = rest
                                .chars()
                                .take_while(|c| c.is_alphanumeric() || *c == '_')
                                .collect();
                            Some(name)
                        })
                        .collect::<Vec<_>>()
                })
                .collect();
            names.sort();
            names.dedup();
            for n in names {
                owners.entry(n).or_default().push(krate.clone());
            }
        }
        let twice: Vec<String> = owners
            .into_iter()
            .filter(|(_, c)| c.len() > 1)
            .map(|(n, c)| format!("{n}: {}", c.join(", ")))
            .collect();
        assert!(twice.is_empty(), "public types defined in more than one crate: {twice:#?}");
    }

    #[test]
    fn the_facade_holds_re_exports_only() {
        let mut files = Vec::new();
        rust_files(&root().join("crates/regen-leg/src"), &mut files);
        assert!(!files.is_empty(), "the facade has sources");
        let mut other = Vec::new();
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap_or_default();
            let mut in_attribute = false;
            for (k, line) in text.lines().enumerate() {
                let t = line.trim();
                if in_attribute || t.starts_with("#![") {
                    in_attribute = !t.ends_with(']');
                    continue;
                }
                let allowed = t.is_empty()
                    || t.starts_with("//")
                    || t.starts_with("pub use ")
                    || t.starts_with("pub mod ") && t.ends_with('{')
                    || t == "}";
                if !allowed {
                    other.push(format!("{}:{}: {t}", relative(&f), k + 1));
                }
            }
        }
        assert!(other.is_empty(), "the facade holds more than re-exports: {other:#?}");
    }

    #[test]
    fn libraries_warn_on_stdout_and_clippy_disallows_plain_file_writes() {
        let missing: Vec<String> = std::fs::read_dir(root().join("crates"))
            .expect("crates/")
            .flatten()
            .map(|e| e.path().join("src").join("lib.rs"))
            .filter(|lib| lib.is_file())
            .filter(|lib| {
                let text = std::fs::read_to_string(lib).unwrap_or_default();
                !text.match_indices("#![warn(").any(|(k, _)| {
                    text[k..].split(")]").next().is_some_and(|a| a.contains("clippy::print_stdout"))
                })
            })
            .map(|lib| relative(&lib))
            .collect();
        assert!(
            missing.is_empty(),
            "libraries without `#![warn(clippy::print_stdout)]`: {missing:?}"
        );
        let clippy = std::fs::read_to_string(root().join("clippy.toml")).expect("clippy.toml");
        for method in ["std::fs::write", "std::fs::File::create"] {
            assert!(
                clippy.contains(&format!("path = \"{method}\"")),
                "clippy.toml must disallow {method}"
            );
        }
    }

    /// Text files a reader follows: the docs, the READMEs, the Rust sources
    /// and the CI script.
    fn reader_files() -> Vec<PathBuf> {
        let mut files = workspace_rust_files();
        let mut add_md = |dir: PathBuf| {
            if let Ok(entries) = std::fs::read_dir(dir) {
                files.extend(
                    entries
                        .flatten()
                        .map(|e| e.path())
                        .filter(|p| p.extension().is_some_and(|e| e == "md")),
                );
            }
        };
        add_md(root());
        add_md(root().join("docs"));
        for entry in std::fs::read_dir(root().join("crates")).expect("crates/").flatten() {
            add_md(entry.path());
        }
        files.push(root().join(".ci").join("run"));
        files
    }

    /// The repository paths (`crates/...`, `docs/...`, `fixtures/...`,
    /// `xtask/...`, `.ci/...`) a line names, without placeholders or globs.
    fn named_paths(line: &str) -> Vec<String> {
        let mut out = Vec::new();
        for start in ["crates/", "docs/", "fixtures/", "xtask/", ".ci/"] {
            let mut from = 0;
            while let Some(k) = line[from..].find(start) {
                let at = from + k;
                from = at + start.len();
                let before = line[..at].chars().next_back();
                if before.is_some_and(|c| c.is_alphanumeric() || matches!(c, '/' | '.' | '_' | '-'))
                {
                    continue;
                }
                let path: String = line[at..]
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || matches!(c, '/' | '.' | '_' | '-'))
                    .collect();
                let path = path.trim_end_matches(['.', '/', '-']).to_owned();
                let next = line[at + path.len()..].chars().next();
                if next.is_some_and(|c| matches!(c, '{' | '<' | '*'))
                    || path.ends_with("/")
                    || path.len() <= start.len()
                {
                    continue;
                }
                out.push(path);
            }
        }
        out
    }

    #[test]
    fn no_stale_file_reference_and_no_pointer_outside_the_repository() {
        let mut stale = Vec::new();
        let mut outside = Vec::new();
        // Built by concatenation so that this file does not name them itself.
        let forbidden = [
            format!("{}/{}", "..", "shared"),
            format!("{}-{}", "READING", "NOTES"),
            format!("/{}/", "work"),
        ];
        for f in reader_files() {
            let text = std::fs::read_to_string(&f).unwrap_or_default();
            for (k, line) in text.lines().enumerate() {
                for p in named_paths(line) {
                    if !root().join(&p).exists() {
                        stale.push(format!("{}:{}: {p}", relative(&f), k + 1));
                    }
                }
                for word in &forbidden {
                    if line.contains(word.as_str()) {
                        outside.push(format!("{}:{}: {word}", relative(&f), k + 1));
                    }
                }
            }
        }
        assert!(stale.is_empty(), "references to files that do not exist: {stale:#?}");
        assert!(
            outside.is_empty(),
            "pointers at files outside the repository (write what a reader needs in docs/): {outside:#?}"
        );
    }
}
