//! `skillc fmt`: one canonical layout for skill files.
//!
//! The layout is printed from the AST: two spaces of indentation per block, one item per
//! line, single spaces around `->`, `=` and after `:` and `,`, `{ ... }` blocks of
//! assignments on one line. Words and literals are copied from the source as written (a
//! number keeps its digits), so only layout changes.
//!
//! Tables are aligned as the standard library writes them, in the way of gofmt: alignment
//! holds within a run of consecutive lines of the same kind in one block, and a blank line,
//! a block or a line of another kind ends the run. A comment on a line of its own between
//! two rows stays in the run without taking part in its columns, as the stdlib puts a note
//! above one transition of its table. So an edit re-aligns only its own run, and a blank line
//! is how a user splits a table. In a run
//! (`align`):
//! - parameters: the labels start in one column, two spaces after the longest head
//!   (`param NAME: TYPE = DEFAULT UNIT`);
//! - states: the kind, name and command columns, one space apart, then the attributes;
//! - transitions: the labels (`T12:`), then `KIND FROM -> TO` as one column, the `when`
//!   guards two spaces after it and the `max`/`priority` tails two spaces after those;
//! - trajectory nodes (the names, the interpolation), map sides and rules (the `=`);
//! - trailing comments: two spaces after the longest line of the run that has one.
//!
//! A column is as wide as its widest cell that is followed by another on its line (a last
//! cell is never padded). A guard or rule condition that would take its line past the width
//! (`Options::width`, 100 by default) breaks before each `and`, then after the commas of a
//! dim list (`wrap`); no other line is broken, and no line breaks inside a word.
//!
//! The grammar treats comments as whitespace, so the AST holds none; they are recovered by a
//! lexical scan of the source (respecting string literals) and put back between the items
//! they were found between (`comments`). A comment on the same line after an item stays
//! there; a comment inside an item (`param x /* c */ = 1 N`) moves to its own line before the
//! item. At most one blank line is kept between items.
//!
//! A file with syntax errors is refused, and the result is re-parsed and compared with the
//! input's AST (spans ignored) before it is returned, so formatting never changes meaning.

mod align;
mod comments;
pub mod error;
mod items;
#[cfg(test)]
mod tests;
mod wrap;

use std::collections::HashMap;

use crate::ast::{self, Item};
use crate::parse;
use crate::span::Span;

use align::{Row, RowKind};
pub use comments::{comment_texts, comments, Comment};
pub use error::FmtError;
use items::{cell, join, net_span};

/// Long explanations of the formatter's codes, for `skillc explain`.
pub const EXPLANATIONS: &[(&str, &str)] = error::EXPLANATIONS;

const INDENT: &str = "  ";

/// The line width wrapping aims at when none is given.
pub const DEFAULT_WIDTH: usize = 100;

/// Layout settings.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Options {
    /// Lines with a guard or a rule condition longer than this many characters are wrapped.
    pub width: usize,
}

impl Default for Options {
    fn default() -> Self {
        Options { width: DEFAULT_WIDTH }
    }
}

/// Formats a skill file with the default options. Refuses input with syntax errors.
pub fn format(src: &str) -> Result<String, FmtError> {
    format_with(src, &Options::default())
}

/// Formats a skill file. Refuses input with syntax errors.
pub fn format_with(src: &str, options: &Options) -> Result<String, FmtError> {
    let parsed = parse::parse(src);
    if let Some(first) = parsed.errors.first() {
        return Err(FmtError::Syntax {
            count: parsed.errors.len(),
            location: first.span(),
            errors: parsed.errors.clone(),
        });
    }
    let out = format_file(src, &parsed.file, options);
    verify(src, &parsed.file, &out)?;
    Ok(out)
}

/// Checks that `out` parses to the same AST as `before` (spans ignored) and holds the same
/// comments as `src`, in the same order.
fn verify(src: &str, before: &ast::File, out: &str) -> Result<(), FmtError> {
    let after = parse::parse(out);
    let same_tree = after.errors.is_empty()
        && strip_spans(serde_json::to_value(before).ok()) == strip_spans(serde_json::to_value(&after.file).ok());
    if same_tree && comment_texts(src) == comment_texts(out) {
        Ok(())
    } else {
        Err(FmtError::Unstable { location: Span::new(0, 0) })
    }
}

/// A JSON value with every span field removed (`span`, `*_span`, and the spans held in
/// tuples next to values), for comparing trees that differ only in layout.
pub fn strip_spans(v: Option<serde_json::Value>) -> Option<serde_json::Value> {
    use serde_json::Value;
    fn is_span(v: &Value) -> bool {
        matches!(v, Value::Object(m) if m.len() == 2 && m.contains_key("start") && m.contains_key("end"))
    }
    fn go(v: Value) -> Value {
        match v {
            Value::Object(m) => Value::Object(
                m.into_iter()
                    .filter(|(k, v)| !(k == "span" || k.ends_with("_span") || k == "location" || is_span(v)))
                    .map(|(k, v)| (k, go(v)))
                    .collect(),
            ),
            Value::Array(a) => Value::Array(a.into_iter().filter(|x| !is_span(x)).map(go).collect()),
            other => other,
        }
    }
    v.map(go)
}

/// The printer: output buffer, the comments not yet emitted, and the run of rows not yet
/// laid out.
struct Printer<'s> {
    src: &'s str,
    comments: Vec<Comment>,
    /// Index of the first comment not yet emitted.
    next: usize,
    /// Comment start by comment end, for trimming spans backwards.
    start_of_end: HashMap<usize, usize>,
    out: String,
    depth: usize,
    width: usize,
    /// Consecutive rows of one kind, written by `flush`.
    run: Vec<Row>,
    /// The depth of the rows in `run`.
    run_depth: usize,
}

fn format_file(src: &str, file: &ast::File, options: &Options) -> String {
    let comments = comments(src);
    let start_of_end = comments.iter().map(|c| (c.span.end, c.span.start)).collect();
    let mut p = Printer {
        src,
        comments,
        next: 0,
        start_of_end,
        out: String::new(),
        depth: 0,
        width: options.width,
        run: Vec::new(),
        run_depth: 0,
    };
    let mut prev_end = 0;
    // File-level lints (copied into every skill by the parser), in source order among the
    // skills.
    let lints: Vec<&Item> = file.skills.first().map_or(Vec::new(), |s| s.items.iter().filter(|it| matches!(it, Item::Lint { file_level: true, .. })).collect());
    let mut next_lint = 0;
    let mut printed = 0;
    let mut print_lints_before = |p: &mut Printer, prev_end: &mut usize, before: usize, printed: &mut usize| {
        while let Some(l) = lints.get(next_lint).filter(|l| l.span().start < before) {
            if *printed > 0 {
                p.blank_line();
            }
            p.leading(*prev_end, l.span().start, false, false);
            p.item(l);
            *prev_end = l.span().end;
            next_lint += 1;
            *printed += 1;
        }
    };
    for skill in file.skills.iter() {
        print_lints_before(&mut p, &mut prev_end, skill.span.start, &mut printed);
        if printed > 0 {
            p.blank_line();
        }
        p.leading(prev_end, skill.span.start, false, false);
        p.skill(skill);
        prev_end = p.trim_end(skill.span);
        p.trailing(prev_end);
        printed += 1;
    }
    print_lints_before(&mut p, &mut prev_end, usize::MAX, &mut printed);
    // Comments after the last skill.
    p.leading(prev_end, src.len(), true, true);
    p.flush();
    let mut out = p.out;
    while out.ends_with("\n\n") {
        out.pop();
    }
    if out.is_empty() {
        return out;
    }
    if !out.ends_with('\n') {
        out.push('\n');
    }
    out
}

impl<'s> Printer<'s> {
    fn text(&self, s: Span) -> &'s str {
        self.src.get(s.start..s.end).unwrap_or("")
    }

    /// Starts a line that is not a row at the current depth (ending the run of rows).
    fn indent(&mut self) {
        self.flush();
        for _ in 0..self.depth {
            self.out.push_str(INDENT);
        }
    }

    fn newline(&mut self) {
        while self.out.ends_with(' ') {
            self.out.pop();
        }
        self.out.push('\n');
    }

    fn blank_line(&mut self) {
        self.flush();
        if !self.out.is_empty() && !self.out.ends_with("\n\n") && !self.out.ends_with("{\n") {
            self.out.push('\n');
        }
    }

    /// Adds a line-level item as a row of the current run: hoists the comments inside it,
    /// keeps its trailing comments with it. A row of another kind or depth ends the run.
    fn row(&mut self, span: Span, kind: RowKind, cells: Vec<align::Cell>) {
        let end = self.trim_end(span);
        self.hoist(end);
        let comment = self.trailing_comments(end);
        if self.run.first().is_some_and(|r| r.kind != kind) || self.run_depth != self.depth {
            self.flush();
        }
        self.run_depth = self.depth;
        self.run.push(Row::new(kind, cells, comment));
    }

    /// Lays out and writes the run of rows.
    fn flush(&mut self) {
        if self.run.is_empty() {
            return;
        }
        let run = std::mem::take(&mut self.run);
        align::layout(&run, self.run_depth * INDENT.len(), self.width, &mut self.out);
    }

    /// Prints a block: `head {`, the children (each printed by `child` after its leading
    /// comments), `}`. `span` covers head to `}`.
    fn block<T>(
        &mut self,
        span: Span,
        head: &str,
        children: &[T],
        child_span: impl Fn(&Self, &T) -> Span,
        mut child: impl FnMut(&mut Self, &T),
    ) {
        let close = self.trim_end(span).saturating_sub(1);
        let open = self.open_brace(span.start, close).unwrap_or(close);
        self.hoist(open);
        self.indent();
        self.out.push_str(head);
        let inner_comments = self.comments[self.next..].iter().any(|c| c.span.start > open && c.span.start < close);
        if children.is_empty() && !inner_comments {
            self.out.push_str(" {}");
            return;
        }
        self.out.push_str(" {");
        self.trailing(open + 1);
        self.depth += 1;
        let mut prev = open + 1;
        for (i, c) in children.iter().enumerate() {
            let s = child_span(self, c);
            self.leading(prev, s.start, i > 0, false);
            child(self, c);
            prev = self.trim_end(s).max(prev);
        }
        self.leading(prev, close, true, true);
        self.depth -= 1;
        self.indent();
        self.out.push('}');
    }

    fn skill(&mut self, s: &ast::Skill) {
        let mut head = format!("skill {}", s.name.text);
        if s.composite {
            let parts: Vec<String> = s
                .parts
                .iter()
                .enumerate()
                .map(|(i, w)| match s.until.get(i).and_then(Option::as_ref) {
                    Some(state) => format!("{} until {}", w.text, state.text),
                    None => w.text.clone(),
                })
                .collect();
            head.push_str(" = ");
            head.push_str(&parts.join(" + "));
        }
        let end = self.trim_end(s.span);
        let has_body = self.src.as_bytes().get(end.saturating_sub(1)) == Some(&b'}');
        if !has_body {
            // A composite without a body.
            self.hoist(end);
            self.indent();
            self.out.push_str(&head);
            return;
        }
        // File-level lints are copied into every skill; they are printed once, at the top level.
        let own: Vec<Item> = s.items.iter().filter(|it| !matches!(it, Item::Lint { file_level: true, .. })).cloned().collect();
        self.block(s.span, &head, &own, |p, it| p.item_span(it), |p, it| p.item(it));
    }

    fn item_span(&self, it: &Item) -> Span {
        match it {
            Item::Category(w) => Span::new(self.keyword_start(w.span.start), w.span.end),
            Item::Description(d) => Span::new(self.keyword_start(d.span.start), d.span.start + self.string(d).len()),
            other => other.span(),
        }
    }

    fn item(&mut self, it: &Item) {
        let span = self.item_span(it);
        match it {
            Item::Category(w) => self.row(span, RowKind::Category, vec![cell(format!("category {}", w.text))]),
            Item::Description(d) => {
                let t = format!("description {}", self.string(d));
                self.row(span, RowKind::Description, vec![cell(t)])
            }
            Item::Activities { names, .. } => {
                let t = format!("activities {}", join(names.iter().map(|w| w.text.as_str()), " "));
                self.row(span, RowKind::Activities, vec![cell(t)])
            }
            Item::Requires { tools, sensors, .. } => {
                let mut t = String::from("requires");
                if let Some(l) = tools {
                    t.push_str(&format!(" tools({})", join(l.iter().map(|w| w.text.as_str()), ", ")));
                }
                if let Some(l) = sensors {
                    t.push_str(&format!(" sensors({})", join(l.iter().map(|w| w.text.as_str()), ", ")));
                }
                self.row(span, RowKind::Requires, vec![cell(t)])
            }
            Item::Lint { level, codes, .. } => {
                let t = format!("{}({})", level.keyword(), join(codes.iter().map(|w| w.text.as_str()), ", "));
                self.row(span, RowKind::Lint, vec![cell(t)])
            }
            Item::Param(p) => {
                let cells = self.param_cells(p);
                self.row(span, RowKind::Param, cells)
            }
            Item::Input { items, .. } => {
                let parts: Vec<String> = items
                    .iter()
                    .map(|i| match i {
                        ast::InputItem::Target { k, .. } => format!("target({k})"),
                        ast::InputItem::Param(w) => w.text.clone(),
                    })
                    .collect();
                self.row(span, RowKind::Input, vec![cell(format!("input {}", parts.join(", ")))])
            }
            Item::Trajectory { nodes, span } => {
                self.block(*span, "trajectory", nodes, |_, n| n.span, |p, n| {
                    let cells = p.node_cells(n);
                    p.row(n.span, RowKind::Node, cells)
                });
                self.trailing(self.trim_end(*span));
            }
            Item::Map(m) => {
                self.block(m.span, &format!("map {}", m.node.text), &m.sides, |_, s| s.span, |p, s| {
                    let cells = p.map_side_cells(s);
                    p.row(s.span, RowKind::MapSide, cells)
                });
                self.trailing(self.trim_end(m.span));
            }
            Item::Net { items, span } => {
                self.block(*span, "net", items, |_, i| net_span(i), |p, i| match i {
                    ast::NetItem::State(s) => {
                        let cells = p.state_cells(s);
                        p.row(s.span, RowKind::State, cells)
                    }
                    ast::NetItem::Transition(t) => {
                        let cells = p.transition_cells(t);
                        p.row(t.span, RowKind::Transition, cells)
                    }
                });
                self.trailing(self.trim_end(*span));
            }
            Item::Rule(r) => {
                let cells = self.rule_cells(r);
                self.row(span, RowKind::Rule, cells)
            }
        }
    }
}
