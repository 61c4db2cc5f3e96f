//! Comments: found by a lexical scan of the source (the grammar treats them as whitespace,
//! so the AST holds none) and put back between the items they were found between.

use super::align::{Row, COMMENT_GAP};
use super::Printer;
use crate::span::Span;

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

impl<'s> Printer<'s> {
    /// The end of `s` without the whitespace and comments pest lets a rule swallow at its end.
    pub(super) fn trim_end(&self, s: Span) -> usize {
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
    pub(super) fn keyword_start(&self, pos: usize) -> usize {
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

    fn comment_text(&self, c: &Comment) -> String {
        let text = self.text(c.span);
        if c.block {
            text.replace("\r\n", "\n")
        } else {
            text.trim_end().to_string()
        }
    }

    /// Emits the comments before `to` on lines of their own at the current depth, keeping
    /// one blank line where the source had one or more. `blank_at_start` allows a blank line
    /// before the first comment; `closing` (before a `}` or the end) forbids one at the end.
    pub(super) fn leading(&mut self, from: usize, to: usize, blank_at_start: bool, closing: bool) {
        let mut last = from;
        let mut first = true;
        while let Some(c) = self.comments.get(self.next).cloned() {
            if c.span.start >= to {
                break;
            }
            self.next += 1;
            let gap = self.newlines_between(last, c.span.start);
            let text = self.comment_text(&c);
            // Inside a run of rows, with no blank line before it, a comment line stays in
            // the run: the rows around it keep one set of columns.
            let in_run = self.run.last().filter(|_| self.run_depth == self.depth && (gap < 2 || !(blank_at_start || !first)));
            if let Some(kind) = in_run.map(|r| r.kind) {
                match self.run.last_mut().and_then(|r| r.own_line.as_mut()).filter(|_| gap == 0 && !first) {
                    // Comments on one line stay on one line.
                    Some(prev) => {
                        prev.push(' ');
                        prev.push_str(&text);
                    }
                    None => self.run.push(Row::comment_line(kind, text)),
                }
                last = c.span.end.max(last);
                first = false;
                continue;
            }
            if gap == 0 && !first && self.out.ends_with('\n') {
                // Comments on one line stay on one line.
                self.out.pop();
                self.out.push(' ');
                self.out.push_str(&text);
                self.newline();
                last = c.span.end.max(last);
                continue;
            }
            if gap >= 2 && (blank_at_start || !first) {
                self.blank_line();
            }
            self.indent();
            self.out.push_str(&text);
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
    pub(super) fn hoist(&mut self, end: usize) {
        while let Some(c) = self.comments.get(self.next).cloned() {
            if c.span.start >= end {
                break;
            }
            self.next += 1;
            let text = self.comment_text(&c);
            // Inside a run, as a comment line of the run (as `leading` does), so that
            // formatting the output again, where it is a comment line, gives the same.
            if let Some(kind) = self.run.last().filter(|_| self.run_depth == self.depth).map(|r| r.kind) {
                self.run.push(Row::comment_line(kind, text));
                continue;
            }
            self.indent();
            self.out.push_str(&text);
            self.newline();
        }
    }

    /// The comments on the source line after `end`, joined by spaces, taken out of the
    /// comments still to emit.
    pub(super) fn trailing_comments(&mut self, end: usize) -> Option<String> {
        let line_end = self.src.get(end..).and_then(|t| t.find('\n')).map_or(self.src.len(), |k| end + k);
        let mut text: Option<String> = None;
        while let Some(c) = self.comments.get(self.next).cloned() {
            if c.span.start >= line_end || c.span.start < end {
                break;
            }
            self.next += 1;
            let t = self.comment_text(&c);
            match &mut text {
                Some(s) => {
                    s.push(' ');
                    s.push_str(&t);
                }
                None => text = Some(t),
            }
        }
        text
    }

    /// Ends a line that is not a row (a block's `{` or `}` line): the comments on the source
    /// line after `end` stay on it.
    pub(super) fn trailing(&mut self, end: usize) {
        debug_assert!(self.run.is_empty(), "rows pending at the end of a block line");
        if let Some(t) = self.trailing_comments(end) {
            self.out.extend(std::iter::repeat_n(' ', COMMENT_GAP));
            self.out.push_str(&t);
        }
        self.newline();
    }

    /// Position of the `{` opening the block of an item starting at `from`, outside comments.
    pub(super) fn open_brace(&self, from: usize, limit: usize) -> Option<usize> {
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
}
