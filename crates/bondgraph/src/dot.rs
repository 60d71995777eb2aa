//! Graphviz `dot` output of a graph and, optionally, its causality.
//!
//! Each bond is an edge `from -> to` with a half arrow (`lnormal`) at the
//! head; with a causality, the causal stroke (`tee`) is drawn at the end of
//! the element that *receives* the effort (Appendix A: "the effort variable
//! is input to the element on the same side as the stroke"). Storage in
//! derivative causality is drawn red, R elements with arbitrary causality
//! orange, and bonds on algebraic loops dashed.

use std::fmt::Write as _;

use crate::graph::ElementKind;
use crate::{BondGraph, CausalityReport};

fn escape(s: &str) -> String {
    s.replace('\\', "\\\\").replace('"', "\\\"")
}

impl BondGraph {
    /// The graph in Graphviz `dot` syntax (render with `dot -Tsvg`).
    ///
    /// # Example
    /// ```
    /// use bondgraph::{BondGraph, Constitutive, Source};
    /// let mut g = BondGraph::new();
    /// let se = g.add_se("V", Source::constant(1.0));
    /// let r = g.add_r("R", Constitutive::Linear(2.0))?;
    /// g.bond(se, r)?;
    /// let report = g.causality()?;
    /// let dot = g.to_dot(Some(&report));
    /// assert!(dot.starts_with("digraph"));
    /// assert!(dot.contains("teelnormal"));
    /// # Ok::<(), bondgraph::BondGraphError>(())
    /// ```
    pub fn to_dot(&self, causality: Option<&CausalityReport>) -> String {
        let mut out =
            String::from("digraph bondgraph {\n  rankdir=LR;\n  node [shape=plaintext];\n");
        for (i, el) in self.elements.iter().enumerate() {
            let label = match el.kind {
                ElementKind::Zero | ElementKind::One => el.kind.label().to_owned(),
                _ => format!("{}: {}", el.kind.label(), el.name),
            };
            let mut attrs = format!("label=\"{}\"", escape(&label));
            if let Some(c) = causality {
                let id = crate::ElementId(i);
                if c.derivative_storage.contains(&id) {
                    attrs.push_str(", fontcolor=red");
                } else if c.arbitrary_resistors.contains(&id) {
                    attrs.push_str(", fontcolor=orange");
                }
            }
            let _ = writeln!(out, "  n{i} [{attrs}];");
        }
        for (b, bond) in self.bonds.iter().enumerate() {
            let mut attrs = format!("label=\"{}\", arrowhead=lnormal", b);
            if let Some(c) = causality {
                let setter = c.effort_setter[b];
                // The stroke sits at the element receiving the effort.
                if setter == bond.from {
                    attrs = format!("label=\"{}\", dir=forward, arrowhead=teelnormal", b);
                } else {
                    attrs = format!("label=\"{}\", dir=both, arrowhead=lnormal, arrowtail=tee", b);
                }
                if c.algebraic_loops.iter().any(|l| l.bonds.iter().any(|x| x.0 == b)) {
                    attrs.push_str(", style=dashed");
                }
            }
            let _ = writeln!(out, "  n{} -> n{} [{attrs}];", bond.from.0, bond.to.0);
        }
        out.push_str("}\n");
        out
    }
}
