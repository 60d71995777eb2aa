//! `tidy`: repository checks run as tests (`cargo test -p xtask`).
//!
//! - every Rust file starts with a `//!` module doc;
//! - `docs/ARCHITECTURE.md` has a `### <crate>` section for every crate;
//! - the dependency invariants of `docs/ARCHITECTURE.md` hold: `evo-opt` and
//!   `ode` depend on no workspace crate, `bondgraph` only on `ode`, and
//!   `contact` not on `hiprobot-dynamics`;
//! - the code's shape and references ([`code`]).

mod code;

/// The project's root folder.
#[cfg(test)]
fn root() -> std::path::PathBuf {
    crate::project_root()
}

/// Every `.rs` file under `dir`, `target` folders skipped, appended to `out`.
#[cfg(test)]
fn rust_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else { return };
    for entry in entries.flatten() {
        let path = entry.path();
        if path.is_dir() {
            if path.file_name().is_some_and(|n| n == "target") {
                continue;
            }
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every `.rs` file of the workspace (`crates/` and `xtask/`), sorted.
#[cfg(test)]
fn workspace_rust_files() -> Vec<std::path::PathBuf> {
    let mut files = Vec::new();
    rust_files(&root().join("crates"), &mut files);
    rust_files(&root().join("xtask"), &mut files);
    files.sort();
    files
}

#[cfg(test)]
mod tests {

    use super::{root, workspace_rust_files};

    fn crate_dirs() -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(root().join("crates"))
            .expect("crates/ exists")
            .flatten()
            .filter(|e| e.path().join("Cargo.toml").is_file())
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    /// The workspace crates named in a manifest's `[dependencies]` table.
    fn workspace_deps(krate: &str) -> Vec<String> {
        let manifest =
            std::fs::read_to_string(root().join("crates").join(krate).join("Cargo.toml"))
                .expect("manifest readable");
        let crates = crate_dirs();
        let mut in_deps = false;
        let mut deps = Vec::new();
        for line in manifest.lines() {
            let line = line.trim();
            if line.starts_with('[') {
                in_deps = line == "[dependencies]";
                continue;
            }
            if !in_deps {
                continue;
            }
            let name = line.split(['.', '=', ' ']).next().unwrap_or("");
            if crates.iter().any(|c| c == name) {
                deps.push(name.to_owned());
            }
        }
        deps
    }

    #[test]
    fn every_rust_file_starts_with_a_module_doc() {
        let missing: Vec<String> = workspace_rust_files()
            .iter()
            .filter(|f| {
                let text = std::fs::read_to_string(f).unwrap_or_default();
                !text.trim_start().starts_with("//!")
            })
            .map(|f| f.display().to_string())
            .collect();
        assert!(missing.is_empty(), "files without a `//!` module doc: {missing:#?}");
    }

    #[test]
    fn architecture_doc_has_a_section_per_crate() {
        let doc = std::fs::read_to_string(root().join("docs").join("ARCHITECTURE.md"))
            .expect("docs/ARCHITECTURE.md readable");
        let missing: Vec<String> = crate_dirs()
            .into_iter()
            .filter(|c| !doc.lines().any(|l| l.trim() == format!("### `{c}`")))
            .collect();
        assert!(missing.is_empty(), "docs/ARCHITECTURE.md lacks `### `crate`` for {missing:?}");
    }

    #[test]
    fn dependency_invariants_hold() {
        assert_eq!(
            workspace_deps("evo-opt"),
            Vec::<String>::new(),
            "evo-opt knows nothing of legs"
        );
        assert_eq!(workspace_deps("ode"), Vec::<String>::new(), "ode is a leaf");
        assert_eq!(
            workspace_deps("leg-geometry"),
            Vec::<String>::new(),
            "leg-geometry is the shared vocabulary, a leaf"
        );
        assert_eq!(workspace_deps("bondgraph"), vec!["ode".to_owned()], "bondgraph needs only ode");
        assert!(
            !workspace_deps("contact").iter().any(|d| d == "hiprobot-dynamics"),
            "contact takes point kinematics in, it must not depend on the robot"
        );
    }
}
