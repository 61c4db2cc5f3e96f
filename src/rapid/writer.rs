//! A small builder for one RAPID module: fixed indentation (2 or 4 spaces), LF line
//! endings, one statement per line, and line numbers for the source map.
//!
//! Source-map regions are recorded in the order they begin, which is the order the map
//! lists them in (outermost first), so nothing is sorted at the end.

use std::fmt::{self, Write as _};

use super::map::{MapEntry, Origin, Text};

/// Writes the lines of one module.
#[derive(Debug)]
pub struct Writer {
    indent: usize,
    level: usize,
    out: String,
    /// Bytes handed out by [`Writer::drain_text`] (lines and regions stay counted).
    drained: usize,
    lines: usize,
    /// Source-map regions opened and not yet closed: their indices in `regions`.
    open: Vec<usize>,
    /// Regions in the order they were opened; an open one has its end line still to come.
    pub regions: Vec<MapEntry>,
    module: Text,
}

impl Writer {
    /// A writer for module `module` with `indent` spaces per level.
    pub fn new(module: &str, indent: usize) -> Self {
        Writer::with_capacity(module, indent, 0)
    }

    /// A writer whose buffer has room for `bytes` bytes of text from the start, so that a
    /// large module is not copied again and again while its buffer grows.
    pub fn with_capacity(module: &str, indent: usize, bytes: usize) -> Self {
        Writer {
            indent,
            level: 0,
            out: String::with_capacity(bytes),
            drained: 0,
            lines: 0,
            open: Vec::new(),
            regions: Vec::new(),
            module: Text::from(module),
        }
    }

    /// Makes room for about `n` more source-map regions.
    pub fn reserve_regions(&mut self, n: usize) {
        self.regions.reserve(n);
    }

    /// Hands the text written so far to `take` and frees it; the line count and the
    /// source-map regions stay as they were, so the writer's later lines and regions are
    /// numbered as if the text were still there.
    pub fn drain_text(&mut self, take: impl FnOnce(&str)) {
        take(&self.out);
        self.drained += self.out.len();
        self.out = String::new();
    }

    /// Gives back the buffer's room beyond the text written (a writer that is kept after
    /// an estimate of its size was generous).
    pub fn shrink(&mut self) {
        self.out.shrink_to_fit();
        self.regions.shrink_to_fit();
    }

    /// Bytes handed out by [`Writer::drain_text`].
    pub fn drained(&self) -> usize {
        self.drained
    }

    /// Bytes written since the last [`Writer::drain_text`].
    pub fn len(&self) -> usize {
        self.out.len()
    }

    /// True when nothing has been written.
    pub fn is_empty(&self) -> bool {
        self.out.is_empty()
    }

    /// Sets the indentation level (the number of enclosing blocks).
    pub fn set_level(&mut self, level: usize) {
        self.level = level;
    }

    /// Lines written so far.
    pub fn lines(&self) -> usize {
        self.lines
    }

    /// The 1-based number of the next line written.
    pub fn next_line(&self) -> usize {
        self.lines + 1
    }

    /// One line at the current level. The emitter only passes text without line breaks;
    /// any that slipped through are turned into spaces so a line stays one statement.
    pub fn line(&mut self, text: &str) {
        self.pad();
        let start = self.out.len();
        self.out.push_str(text);
        self.end_line(start);
    }

    /// [`Writer::line`] with the text formatted straight into the module buffer (no
    /// intermediate `String` per line).
    pub fn line_fmt(&mut self, args: fmt::Arguments) {
        self.pad();
        let start = self.out.len();
        // Formatting into a String cannot fail.
        let _ = self.out.write_fmt(args);
        self.end_line(start);
    }

    /// A line made of `parts` pushed one after another: the hot lines of a large module are
    /// written this way, without the formatting machinery.
    ///
    /// The parts are emitter-made text, identifiers and plan text that went through
    /// [`super::format::comment_text`] or [`super::format::string_literal`], none of which
    /// can hold a line break, so the line is not searched for one (that search was a tenth
    /// of the emission time when every line had it).
    pub fn line_parts(&mut self, parts: &[&str]) {
        self.pad();
        let start = self.out.len();
        for p in parts {
            self.out.push_str(p);
        }
        self.end_clean_line(start);
    }

    /// A line written by `build` straight into the module buffer, under the contract of
    /// [`Writer::line_parts`] (no plan text that was not made safe).
    pub fn line_with(&mut self, build: impl FnOnce(&mut String)) {
        self.pad();
        let start = self.out.len();
        build(&mut self.out);
        self.end_clean_line(start);
    }

    /// [`Writer::open`] of [`Writer::line_parts`].
    pub fn open_parts(&mut self, parts: &[&str]) {
        self.line_parts(parts);
        self.level += 1;
    }

    /// [`Writer::mid`] of [`Writer::line_parts`].
    pub fn mid_parts(&mut self, parts: &[&str]) {
        self.level = self.level.saturating_sub(1);
        self.line_parts(parts);
        self.level += 1;
    }

    /// A comment line of `parts` (already sanitized), under the contract of
    /// [`Writer::line_parts`].
    pub fn comment_parts(&mut self, parts: &[&str]) {
        self.pad();
        let start = self.out.len();
        self.out.push_str("! ");
        for p in parts {
            self.out.push_str(p);
        }
        self.end_clean_line(start);
    }

    fn pad(&mut self) {
        // Pushed from a constant slice, not char by char: nearly every line is indented.
        const SPACES: &str = "                                                                ";
        let mut n = self.level * self.indent;
        while n > 0 {
            let k = n.min(SPACES.len());
            self.out.push_str(SPACES.get(..k).unwrap_or(""));
            n -= k;
        }
    }

    /// Ends the line begun at byte `start`: line breaks in it become spaces (both are ASCII,
    /// so replacing them in place keeps the text valid UTF-8 and the same length).
    fn end_line(&mut self, start: usize) {
        if let Some(tail) = self.out.get(start..) {
            if memchr::memchr2(b'\n', b'\r', tail.as_bytes()).is_some() {
                let clean = tail.replace(['\n', '\r'], " ");
                self.out.truncate(start);
                self.out.push_str(&clean);
            }
        }
        self.out.push('\n');
        self.lines += 1;
    }

    /// Ends a line begun at byte `start` whose text cannot hold a line break (see
    /// [`Writer::line_parts`]); debug builds, which run the tests, check that it does not.
    fn end_clean_line(&mut self, start: usize) {
        debug_assert!(
            self.out.get(start..).is_some_and(|t| !t.contains(['\n', '\r'])),
            "a line break in emitter-made text"
        );
        self.out.push('\n');
        self.lines += 1;
    }

    /// A line, then one level deeper.
    pub fn open(&mut self, text: &str) {
        self.line(text);
        self.level += 1;
    }

    /// [`Writer::open`] with formatted text.
    pub fn open_fmt(&mut self, args: fmt::Arguments) {
        self.line_fmt(args);
        self.level += 1;
    }

    /// One level up, then a line.
    pub fn close(&mut self, text: &str) {
        self.level = self.level.saturating_sub(1);
        self.line(text);
    }

    /// A line one level up that keeps the level (`ELSE`, `CASE 1:`, `ERROR`).
    pub fn mid(&mut self, text: &str) {
        self.level = self.level.saturating_sub(1);
        self.line(text);
        self.level += 1;
    }

    /// [`Writer::mid`] with formatted text.
    pub fn mid_fmt(&mut self, args: fmt::Arguments) {
        self.level = self.level.saturating_sub(1);
        self.line_fmt(args);
        self.level += 1;
    }

    /// An empty line (no indentation, so no trailing spaces).
    pub fn blank(&mut self) {
        self.out.push('\n');
        self.lines += 1;
    }

    /// A comment line; `text` must already be sanitized.
    pub fn comment(&mut self, text: &str) {
        self.pad();
        let start = self.out.len();
        self.out.push_str("! ");
        self.out.push_str(text);
        self.end_line(start);
    }

    /// [`Writer::comment`] with formatted text (already sanitized).
    pub fn comment_fmt(&mut self, args: fmt::Arguments) {
        self.pad();
        let start = self.out.len();
        self.out.push_str("! ");
        // Formatting into a String cannot fail.
        let _ = self.out.write_fmt(args);
        self.end_line(start);
    }

    /// Appends the lines of `other` (written at the same indentation) with no source-map
    /// regions of their own.
    pub fn append(&mut self, other: Writer) {
        self.out.push_str(&other.out);
        self.lines += other.lines;
    }

    /// [`Writer::append`] of a writer that is kept.
    pub fn append_ref(&mut self, other: &Writer) {
        self.out.push_str(&other.out);
        self.lines += other.lines;
    }

    /// Starts a source-map region at the next line.
    pub fn begin(&mut self, origin: Origin) {
        let start = self.next_line();
        self.open.push(self.regions.len());
        self.regions.push(MapEntry { module: self.module.clone(), start_line: start, end_line: start, origin });
    }

    /// Ends the innermost region at the last line written.
    pub fn end(&mut self) {
        if let Some(i) = self.open.pop() {
            if let Some(r) = self.regions.get_mut(i) {
                r.end_line = self.lines;
            }
        }
    }

    /// The text written, with every region closed. Regions are in the order they began:
    /// by first line, and an enclosing region before the regions inside it.
    pub fn finish(mut self) -> (String, Vec<MapEntry>) {
        while !self.open.is_empty() {
            self.end();
        }
        (self.out, self.regions)
    }
}
