//! Graphviz DOT output of a [`NetGraph`]: every id and label quoted and escaped, clusters as
//! `subgraph cluster_*` (nested per arm for a program).

use std::fmt::Write as _;

use super::{Cluster, Edge, NetGraph, Node};
use crate::ir::{StateKind, TransitionKind};

/// A DOT double-quoted string: `"` and `\` escaped, newlines as `\n` (centred lines).
pub fn quote(s: &str) -> String {
    let mut out = String::with_capacity(s.len() + 2);
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => {}
            c => out.push(c),
        }
    }
    out.push('"');
    out
}

/// Shape, fill colour and extra style of a state type, shared with the SVG renderer so both
/// pictures use the same legend.
pub fn state_look(kind: StateKind) -> (&'static str, &'static str) {
    match kind {
        StateKind::Initial => ("circle", "#e0e0e0"),
        StateKind::Motion => ("box", "#cfe2ff"),
        StateKind::Tool => ("box", "#ffe0b2"),
        StateKind::Complete => ("octagon", "#fff59d"),
        StateKind::Success => ("ellipse", "#c8e6c9"),
        StateKind::Failure => ("ellipse", "#ffcdd2"),
        StateKind::Goal => ("doublecircle", "#e0e0e0"),
    }
}

/// Line colour of a transition kind.
pub fn edge_color(kind: Option<TransitionKind>) -> &'static str {
    match kind {
        Some(TransitionKind::Interrupt) => "#c62828",
        Some(TransitionKind::Retry) => "#ef6c00",
        Some(TransitionKind::Quality) => "#2e7d32",
        Some(TransitionKind::Completion) => "#6a1b9a",
        Some(TransitionKind::Precondition) => "#455a64",
        Some(TransitionKind::Failure) => "#ad1457",
        Some(TransitionKind::Plain) => "#000000",
        None => "#9e9e9e",
    }
}

/// Colour of a cross-arm sync edge.
pub const SYNC: &str = "#00838f";

/// Colour of the path a run took.
pub const VISITED: &str = "#1565c0";

/// The text inside a state: name, command, markers.
pub fn node_text(n: &Node) -> String {
    let mut lines = vec![n.name.clone()];
    if let Some(c) = n.command {
        lines.push(c.name().to_string());
    }
    if n.unproductive {
        lines.push("[unproductive]".to_string());
    }
    if n.interrupt {
        lines.push("[interrupt]".to_string());
    }
    lines.join("\n")
}

fn node(out: &mut String, n: &Node, indent: &str) {
    let (shape, fill) = state_look(n.kind);
    let mut style = vec!["filled"];
    if n.kind == StateKind::Motion {
        style.push("rounded");
    }
    if n.unproductive {
        style.push("dashed");
    }
    let color = if n.visited { VISITED } else if n.interrupt { "#c62828" } else { "#000000" };
    let pen = if n.visited || n.interrupt { 3 } else { 1 };
    let _ = writeln!(
        out,
        "{indent}{} [label={}, shape={shape}, style={}, fillcolor={}, color={}, penwidth={pen}, class={}];",
        quote(&n.id),
        quote(&node_text(n)),
        quote(&style.join(",")),
        quote(fill),
        quote(color),
        quote(n.kind.name()),
    );
}

fn edge(out: &mut String, e: &Edge, indent: &str) {
    let color = if e.visited { VISITED } else { edge_color(e.kind) };
    let mut attrs = vec![format!("label={}", quote(&e.caption())), format!("color={}", quote(color))];
    if e.visited {
        attrs.push("penwidth=3".to_string());
    }
    match e.kind {
        Some(TransitionKind::Retry) => attrs.push("style=\"dashed\"".to_string()),
        None => attrs.push("style=\"dotted\"".to_string()),
        _ => {}
    }
    let _ = writeln!(out, "{indent}{} -> {} [{}];", quote(&e.from), quote(&e.to), attrs.join(", "));
}

fn cluster(out: &mut String, c: &Cluster, indent: &str) {
    let _ = writeln!(out, "{indent}subgraph {} {{", quote(&format!("cluster_{}", c.id)));
    let inner = format!("{indent}  ");
    let _ = writeln!(out, "{inner}label={};", quote(&c.label));
    for n in &c.states {
        node(out, n, &inner);
    }
    for e in &c.edges {
        edge(out, e, &inner);
    }
    let _ = writeln!(out, "{indent}}}");
}

/// The graph in DOT.
pub fn render(g: &NetGraph) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "digraph {} {{", quote(&g.title));
    out.push_str("  graph [rankdir=TB, fontname=\"sans-serif\"];\n");
    out.push_str("  node [fontname=\"sans-serif\", fontsize=11];\n");
    out.push_str("  edge [fontname=\"sans-serif\", fontsize=9];\n");
    let mut i = 0;
    let mut groups = 0;
    while i < g.clusters.len() {
        let Some(c) = g.clusters.get(i) else { break };
        match &c.group {
            None => {
                cluster(&mut out, c, "  ");
                i += 1;
            }
            Some(group) => {
                let _ = writeln!(out, "  subgraph {} {{", quote(&format!("cluster_group{groups}")));
                let _ = writeln!(out, "    label={};", quote(group));
                groups += 1;
                while let Some(c) = g.clusters.get(i).filter(|c| c.group.as_ref() == Some(group)) {
                    cluster(&mut out, c, "    ");
                    i += 1;
                }
                out.push_str("  }\n");
            }
        }
    }
    for e in &g.links {
        edge(&mut out, e, "  ");
    }
    for e in &g.syncs {
        // A sync orders two arms; it must not pull the arms' columns into one rank order.
        let _ = writeln!(out, "  {} -> {} [label=\"sync\", color={}, style=\"dashed\", constraint=false];", quote(&e.from), quote(&e.to), quote(SYNC));
    }
    out.push_str("}\n");
    out
}
