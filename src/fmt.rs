//! `skillc fmt`: one canonical layout for skill files.
//!
//! The layout is printed from the AST: two spaces of indentation per block, one item per
//! line, single spaces around `->`, `=` and after `:` and `,`, `{ ... }` blocks of
//! assignments on one line, no column alignment (so a change to one line never re-indents
//! its neighbours). Words and literals are copied from the source as written (a number keeps
//! its digits), so only layout changes.
//!
//! The grammar treats comments as whitespace, so the AST holds none; they are recovered by a
//! lexical scan of the source (respecting string literals) and put back between the items
//! they were found between. A comment on the same line after an item stays there; a comment
//! inside an item (`param x /* c */ = 1 N`) moves to its own line before the item. At most
//! one blank line is kept between items.
//!
//! A file with syntax errors is refused, and the result is re-parsed and compared with the
//! input's AST (spans ignored) before it is returned, so formatting never changes meaning.

pub mod error;
#[cfg(test)]
mod tests;

use std::collections::HashMap;

use crate::ast::{self, Item, NetItem};
use crate::parse;
use crate::span::Span;

pub use error::FmtError;

/// Long explanations of the formatter's codes, for `skillc explain`.
pub const EXPLANATIONS: &[(&str, &str)] = error::EXPLANATIONS;

const INDENT: &str = "  ";

/// Formats a skill file. Refuses input with syntax errors.
pub fn format(src: &str) -> Result<String, FmtError> {
    let parsed = parse::parse(src);
    if let Some(first) = parsed.errors.first() {
        return Err(FmtError::Syntax {
            count: parsed.errors.len(),
            location: first.span(),
            errors: parsed.errors.clone(),
        });
    }
    let out = format_file(src, &parsed.file);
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

// ---------------------------------------------------------------- comments

/// A comment found in the source.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Comment {
    /// Where it is (for a line comment, up to but excluding the newline).
    pub span: Span,
    /// True for `/* ... */`.
    pub block: bool,
}

/// Every comment of `src`, in order. Strings are skipped so `"a // b"` holds no comment; an
/// unterminated block comment runs to the end.
pub fn comments(src: &str) -> Vec<Comment> {
    let b = src.as_bytes();
    let n = b.len();
    let mut out = Vec::new();
    let mut i = 0;
    while i < n {
        match b[i] {
            b'"' => {
                i += 1;
                while i < n && b[i] != b'"' && b[i] != b'\n' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i += 1;
            }
            b'/' if b.get(i + 1) == Some(&b'/') => {
                let start = i;
                while i < n && b[i] != b'\n' {
                    i += 1;
                }
                out.push(Comment { span: Span::new(start, i), block: false });
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                let start = i;
                i = match src.get(i + 2..).and_then(|s| s.find("*/")) {
                    Some(k) => i + 2 + k + 2,
                    None => n,
                };
                out.push(Comment { span: Span::new(start, i), block: true });
            }
            _ => i += 1,
        }
    }
    out
}

/// The text of every comment of `src` as the formatter prints it.
pub fn comment_texts(src: &str) -> Vec<String> {
    comments(src)
        .iter()
        .map(|c| {
            let t = src.get(c.span.start..c.span.end).unwrap_or("");
            if c.block {
                t.replace("\r\n", "\n")
            } else {
                t.trim_end().to_string()
            }
        })
        .collect()
}

/// The printer: output buffer plus the comments not yet emitted.
struct Printer<'s> {
    src: &'s str,
    comments: Vec<Comment>,
    /// Index of the first comment not yet emitted.
    next: usize,
    /// Comment start by comment end, for trimming spans backwards.
    start_of_end: HashMap<usize, usize>,
    out: String,
    depth: usize,
}

fn format_file(src: &str, file: &ast::File) -> String {
    let comments = comments(src);
    let start_of_end = comments.iter().map(|c| (c.span.end, c.span.start)).collect();
    let mut p = Printer { src, comments, next: 0, start_of_end, out: String::new(), depth: 0 };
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
            p.trailing(*prev_end);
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

    fn indent(&mut self) {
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
        if !self.out.is_empty() && !self.out.ends_with("\n\n") && !self.out.ends_with("{\n") {
            self.out.push('\n');
        }
    }

    /// The end of `s` without the whitespace and comments pest lets a rule swallow at its end.
    fn trim_end(&self, s: Span) -> usize {
        let b = self.src.as_bytes();
        let mut e = s.end.min(b.len());
        let mut budget = b.len() + 1;
        while e > s.start && budget > 0 {
            budget -= 1;
            if b[e - 1].is_ascii_whitespace() {
                e -= 1;
            } else if let Some(&st) = self.start_of_end.get(&e) {
                if st < s.start {
                    break;
                }
                e = st;
            } else {
                break;
            }
        }
        e
    }

    /// The start of the word that ends before `pos` (skipping whitespace and comments back):
    /// the keyword of an item whose AST span starts after it.
    fn keyword_start(&self, pos: usize) -> usize {
        let b = self.src.as_bytes();
        let mut e = pos.min(b.len());
        let mut budget = b.len() + 1;
        while e > 0 && budget > 0 {
            budget -= 1;
            if b[e - 1].is_ascii_whitespace() {
                e -= 1;
            } else if let Some(&st) = self.start_of_end.get(&e) {
                e = st;
            } else {
                break;
            }
        }
        while e > 0 && (b[e - 1].is_ascii_alphanumeric() || b[e - 1] == b'_') {
            e -= 1;
        }
        e
    }

    fn newlines_between(&self, a: usize, b: usize) -> usize {
        self.src.get(a.min(b)..b).map_or(0, |t| t.matches('\n').count())
    }

    fn push_comment(&mut self, c: &Comment) {
        let text = self.text(c.span);
        if c.block {
            self.out.push_str(&text.replace("\r\n", "\n"));
        } else {
            self.out.push_str(text.trim_end());
        }
    }

    /// Emits the comments before `to` on lines of their own at the current depth, keeping
    /// one blank line where the source had one or more. `blank_at_start` allows a blank line
    /// before the first comment; `closing` (before a `}` or the end) forbids one at the end.
    fn leading(&mut self, from: usize, to: usize, blank_at_start: bool, closing: bool) {
        let mut last = from;
        let mut first = true;
        while let Some(c) = self.comments.get(self.next).cloned() {
            if c.span.start >= to {
                break;
            }
            self.next += 1;
            let gap = self.newlines_between(last, c.span.start);
            if gap == 0 && !first && self.out.ends_with('\n') {
                // Comments on one line stay on one line.
                self.out.pop();
                self.out.push(' ');
                self.push_comment(&c);
                self.newline();
                last = c.span.end.max(last);
                continue;
            }
            if gap >= 2 && (blank_at_start || !first) {
                self.blank_line();
            }
            self.indent();
            self.push_comment(&c);
            self.newline();
            last = c.span.end.max(last);
            first = false;
        }
        if !closing && self.newlines_between(last, to) >= 2 && (blank_at_start || !first) {
            self.blank_line();
        }
    }

    /// Emits the comments before `end` not yet emitted (they sat inside an item) on lines of
    /// their own before it.
    fn hoist(&mut self, end: usize) {
        while let Some(c) = self.comments.get(self.next).cloned() {
            if c.span.start >= end {
                break;
            }
            self.next += 1;
            self.indent();
            self.push_comment(&c);
            self.newline();
        }
    }

    /// Ends the current line: the comments on the source line after `end` stay on it.
    fn trailing(&mut self, end: usize) {
        let line_end = self.src.get(end..).and_then(|t| t.find('\n')).map_or(self.src.len(), |k| end + k);
        while let Some(c) = self.comments.get(self.next).cloned() {
            if c.span.start >= line_end || c.span.start < end {
                break;
            }
            self.next += 1;
            self.out.push(' ');
            self.push_comment(&c);
        }
        self.newline();
    }

    /// Position of the `{` opening the block of an item starting at `from`, outside comments.
    fn open_brace(&self, from: usize, limit: usize) -> Option<usize> {
        let b = self.src.as_bytes();
        let mut i = from;
        let mut ci = self.comments.partition_point(|c| c.span.start < from);
        while i < limit.min(b.len()) {
            if let Some(c) = self.comments.get(ci) {
                if c.span.start == i {
                    i = c.span.end;
                    ci += 1;
                    continue;
                }
                if c.span.start < i {
                    ci += 1;
                    continue;
                }
            }
            if b[i] == b'{' {
                return Some(i);
            }
            i += 1;
        }
        None
    }

    /// Prints a line-level element: hoists its inner comments, prints its text, keeps its
    /// trailing comments.
    fn line(&mut self, span: Span, text: &str) {
        let end = self.trim_end(span);
        self.hoist(end);
        self.indent();
        self.out.push_str(text);
        self.trailing(end);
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

    // ------------------------------------------------------------ skills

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
            Item::Category(w) => self.line(span, &format!("category {}", w.text)),
            Item::Description(d) => {
                let t = format!("description {}", self.string(d));
                self.line(span, &t)
            }
            Item::Activities { names, .. } => {
                let t = format!("activities {}", join(names.iter().map(|w| w.text.as_str()), " "));
                self.line(span, &t)
            }
            Item::Requires { tools, sensors, .. } => {
                let mut t = String::from("requires");
                if let Some(l) = tools {
                    t.push_str(&format!(" tools({})", join(l.iter().map(|w| w.text.as_str()), ", ")));
                }
                if let Some(l) = sensors {
                    t.push_str(&format!(" sensors({})", join(l.iter().map(|w| w.text.as_str()), ", ")));
                }
                self.line(span, &t)
            }
            Item::Lint { level, codes, .. } => {
                let t = format!("{}({})", level.keyword(), join(codes.iter().map(|w| w.text.as_str()), ", "));
                self.line(span, &t)
            }
            Item::Param(p) => {
                let mut t = format!("param {}", p.name.text);
                if let Some(ty) = &p.ty {
                    t.push_str(": ");
                    t.push_str(&ty.text);
                }
                if let Some(q) = &p.default {
                    t.push_str(" = ");
                    t.push_str(&self.quantity(q));
                }
                if let Some(l) = &p.label {
                    t.push(' ');
                    t.push_str(self.string(l));
                }
                self.line(span, &t)
            }
            Item::Input { items, .. } => {
                let parts: Vec<String> = items
                    .iter()
                    .map(|i| match i {
                        ast::InputItem::Target { k, .. } => format!("target({k})"),
                        ast::InputItem::Param(w) => w.text.clone(),
                    })
                    .collect();
                self.line(span, &format!("input {}", parts.join(", ")))
            }
            Item::Trajectory { nodes, span } => {
                self.block(*span, "trajectory", nodes, |_, n| n.span, |p, n| p.node(n));
                self.trailing(self.trim_end(*span));
            }
            Item::Map(m) => {
                self.block(m.span, &format!("map {}", m.node.text), &m.sides, |_, s| s.span, |p, s| {
                    let t = p.map_side(s);
                    p.line(s.span, &t)
                });
                self.trailing(self.trim_end(m.span));
            }
            Item::Net { items, span } => {
                self.block(*span, "net", items, |_, i| net_span(i), |p, i| {
                    let t = p.net_item(i);
                    p.line(net_span(i), &t)
                });
                self.trailing(self.trim_end(*span));
            }
            Item::Rule(r) => {
                let body = match &r.body {
                    ast::RuleBody::Controls(c) => self.r21(c),
                    ast::RuleBody::Condition(c) => self.condition(c),
                };
                self.line(span, &format!("rule {} = {body}", r.name.text))
            }
        }
    }

    fn node(&mut self, n: &ast::NodeDecl) {
        let mut t = format!("node {}", n.name.text);
        if let Some(i) = &n.interpolation {
            t.push(' ');
            t.push_str(&i.text);
        }
        let types: Vec<String> = n
            .types
            .iter()
            .map(|ty| format!("{}: {}", join(ty.dims.iter().map(|w| w.text.as_str()), " "), ty.node_type.text))
            .collect();
        if types.is_empty() {
            t.push_str(" {}");
        } else {
            t.push_str(&format!(" {{ {} }}", types.join("; ")));
        }
        self.line(n.span, &t)
    }

    /// A string literal as written, quotes and escapes included. Scanned from its start, as
    /// the end of its span is not relied on for strings holding comment-like text.
    fn string(&self, l: &ast::StringLit) -> &'s str {
        let b = self.src.as_bytes();
        let mut i = l.span.start + 1;
        while i < b.len() && b[i] != b'"' && b[i] != b'\n' {
            i += if b[i] == b'\\' { 2 } else { 1 };
        }
        self.text(Span::new(l.span.start, (i + 1).min(b.len())))
    }

    fn quantity(&self, q: &ast::QuantityLit) -> String {
        let num_end = q.unit.as_ref().map_or(q.span.end, |u| u.span.start);
        let num = self.text(Span::new(q.span.start, num_end)).trim();
        match &q.unit {
            Some(u) => format!("{num} {}", u.text),
            None => num.to_string(),
        }
    }

    fn value(&self, v: &ast::Value) -> String {
        match v {
            ast::Value::Literal(q) => self.quantity(q),
            ast::Value::Name(w) => w.text.clone(),
        }
    }

    fn assigns(&self, a: &[ast::Assign]) -> String {
        if a.is_empty() {
            return "{}".to_string();
        }
        let parts: Vec<String> =
            a.iter().map(|x| format!("{} = {}", join(x.dims.iter().map(|w| w.text.as_str()), " "), self.value(&x.value))).collect();
        format!("{{ {} }}", parts.join("; "))
    }

    fn map_side(&self, s: &ast::MapSide) -> String {
        let mut t = format!("{} = ", s.side.text);
        match &s.source {
            ast::Source::Target { k, offset, .. } => {
                t.push_str(&format!("target({k})"));
                // An empty `+ offset {}` means nothing and is dropped (the AST is the same).
                if !offset.is_empty() {
                    t.push_str(" + offset ");
                    t.push_str(&self.assigns(offset));
                }
            }
            ast::Source::NodeState(r) => t.push_str(&state_ref(r)),
        }
        if !s.with.is_empty() {
            t.push_str(" with ");
            t.push_str(&self.assigns(&s.with));
        }
        if !s.tolerance.is_empty() {
            t.push_str(" tolerance ");
            t.push_str(&self.assigns(&s.tolerance));
        }
        t
    }

    fn select(&self, items: &[ast::SelectItem]) -> String {
        let parts: Vec<String> = items
            .iter()
            .map(|i| {
                let mut s = String::new();
                if i.negated {
                    s.push('!');
                }
                s.push_str(&i.name.text);
                if let Some(m) = &i.mode {
                    s.push_str(": ");
                    s.push_str(&m.text);
                }
                s
            })
            .collect();
        parts.join(", ")
    }

    fn r21(&self, c: &ast::R21Source) -> String {
        format!("{}[{}]", state_ref(&c.at), self.select(&c.select))
    }

    fn condition(&self, c: &ast::Condition) -> String {
        let quant = if c.any {
            "any "
        } else if self.text(c.span).starts_with("all") && c.select.first().is_none_or(|s| s.span.start != c.span.start) {
            "all "
        } else {
            ""
        };
        format!("{quant}{} {} {}", self.select(&c.select), c.op.text, state_ref(&c.at))
    }

    fn net_item(&self, i: &NetItem) -> String {
        match i {
            NetItem::State(s) => {
                let mut t = format!("{} {}", s.kind.text, s.name.text);
                if let Some(c) = &s.command {
                    t.push(' ');
                    t.push_str(&c.text);
                }
                for a in &s.attrs {
                    t.push(' ');
                    match a {
                        ast::StateAttr::Unproductive(_) => t.push_str("unproductive"),
                        ast::StateAttr::Interrupt(_) => t.push_str("interrupt"),
                        ast::StateAttr::On(w) => t.push_str(&format!("on {}", w.text)),
                        ast::StateAttr::Controls(c) => t.push_str(&format!("controls {}", self.r21(c))),
                        ast::StateAttr::Supervises(w) => t.push_str(&format!("supervises {}", w.text)),
                    }
                }
                t
            }
            NetItem::Transition(tr) => {
                let mut t = String::new();
                if let Some(l) = &tr.label {
                    t.push_str(&l.text);
                    t.push_str(": ");
                }
                if let Some(k) = &tr.kind {
                    t.push_str(&k.text);
                    t.push(' ');
                }
                t.push_str(&format!("{} -> {}", tr.from.text, tr.to.text));
                match &tr.guard {
                    Some(ast::Guard::ToolFinished(_)) => t.push_str(" when tool finished"),
                    Some(ast::Guard::MotionFinished(_)) => t.push_str(" when motion finished"),
                    Some(ast::Guard::Conditions(cs)) => {
                        let parts: Vec<String> = cs.iter().map(|c| self.condition(c)).collect();
                        t.push_str(" when ");
                        t.push_str(&parts.join(" and "));
                    }
                    None => {}
                }
                if let Some((v, _)) = &tr.max {
                    t.push_str(" max ");
                    t.push_str(&self.value(v));
                }
                if let Some((n, s)) = &tr.priority {
                    let written = self.text(*s).trim_start_matches("priority").trim();
                    let ok = written.parse::<f64>().is_ok_and(|w| w == *n);
                    t.push_str(" priority ");
                    t.push_str(&if ok { written.to_string() } else { n.to_string() });
                }
                t
            }
        }
    }
}

fn net_span(i: &NetItem) -> Span {
    match i {
        NetItem::State(s) => s.span,
        NetItem::Transition(t) => t.span,
    }
}

fn state_ref(r: &ast::NodeStateRef) -> String {
    format!("{}.{}", r.node.text, r.side.text)
}

fn join<'a>(it: impl Iterator<Item = &'a str>, sep: &str) -> String {
    it.collect::<Vec<_>>().join(sep)
}
