//! Rendering and serializing diagnostics of every stage. Stages return their own
//! `thiserror` + `miette::Diagnostic` enums; this module only reads them through the
//! `miette::Diagnostic` trait, so the CLI and the language server show the same thing.

use miette::{Diagnostic, GraphicalReportHandler, GraphicalTheme, NamedSource, Severity};
use serde::Serialize;

/// A diagnostic flattened for `--format json` and the language server.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Flat {
    /// File the diagnostic is about.
    pub file: String,
    /// 1-based line of the primary label.
    pub line: usize,
    /// 1-based column (in characters) of the primary label.
    pub column: usize,
    /// End line of the primary label.
    pub end_line: usize,
    /// End column of the primary label.
    pub end_column: usize,
    /// Byte offset of the primary label.
    pub offset: usize,
    /// Byte length of the primary label.
    pub length: usize,
    /// `error`, `warning` or `advice`.
    pub severity: &'static str,
    /// Stable code, e.g. `skillc::check::unbounded_retry`.
    pub code: String,
    /// One-line message.
    pub message: String,
    /// The help line, when there is one.
    pub help: Option<String>,
    /// Secondary labels: (line, column, text).
    pub related: Vec<(usize, usize, String)>,
}

/// 1-based line and character column of a byte offset (clamped to the text).
pub fn line_col(src: &str, offset: usize) -> (usize, usize) {
    let mut off = offset.min(src.len());
    while !src.is_char_boundary(off) {
        off -= 1;
    }
    let before = &src[..off];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

/// Severity as a word.
pub fn severity_name(d: &dyn Diagnostic) -> &'static str {
    match d.severity().unwrap_or(Severity::Error) {
        Severity::Error => "error",
        Severity::Warning => "warning",
        Severity::Advice => "advice",
    }
}

/// True when the diagnostic is an error (the default severity).
pub fn is_error(d: &dyn Diagnostic) -> bool {
    matches!(d.severity().unwrap_or(Severity::Error), Severity::Error)
}

/// Flattens a diagnostic about `file` with text `src`.
pub fn flatten(d: &dyn Diagnostic, file: &str, src: &str) -> Flat {
    flatten_indexed(d, file, src, &LineIndex::new(src))
}

/// [`flatten`] with a line index of `src` built once for many diagnostics.
pub fn flatten_indexed(d: &dyn Diagnostic, file: &str, src: &str, index: &LineIndex) -> Flat {
    let line_col = |src: &str, offset: usize| index.line_col(src, offset);
    let labels: Vec<_> = d.labels().map(|l| l.collect()).unwrap_or_default();
    let primary = labels.iter().find(|l: &&miette::LabeledSpan| l.primary()).or(labels.first());
    let (offset, length) = primary.map_or((0, 0), |l| (l.offset(), l.len()));
    let (line, column) = line_col(src, offset);
    let (end_line, end_column) = line_col(src, offset + length);
    let related = labels
        .iter()
        .filter(|l| !std::ptr::eq(*l, primary.unwrap()))
        .map(|l| {
            let (ln, c) = line_col(src, l.offset());
            (ln, c, l.label().unwrap_or("").to_string())
        })
        .collect();
    Flat {
        file: file.to_string(),
        line,
        column,
        end_line,
        end_column,
        offset,
        length,
        severity: severity_name(d),
        code: d.code().map(|c| c.to_string()).unwrap_or_default(),
        message: d.to_string(),
        help: d.help().map(|h| h.to_string()),
        related,
    }
}

/// Renders a diagnostic against its source with the stable no-colour unicode theme, width 80:
/// the form snapshots store.
pub fn render(d: &dyn Diagnostic, file: &str, src: &str) -> String {
    render_indexed(d, file, src, &LineIndex::new(src))
}

/// Lines of the source kept above the first label and below the last one: more than the
/// one line of context the handler shows, so the snippet is the one the whole file gives.
const CONTEXT_LINES: usize = 3;

/// [`render`] with the line index of `src`, for many diagnostics on one text: each is
/// rendered against the lines around its labels only, so the work per diagnostic does not
/// grow with the file (a plan that draws a warning per action stays linear).
pub fn render_indexed(d: &dyn Diagnostic, file: &str, src: &str, index: &LineIndex) -> String {
    let points = label_points(d);
    // The lines around the labels; the whole text where related diagnostics bring labels
    // of their own, which are not mapped.
    let related = d.related().is_some_and(|mut r| r.next().is_some());
    let part = match (points.iter().min(), points.iter().max()) {
        (Some(&lo), Some(&hi)) if !related => {
            let first = index.line_of(LineIndex::floor(src, lo.min(src.len()))).0.saturating_sub(CONTEXT_LINES);
            let last = index.line_of(LineIndex::floor(src, hi.min(src.len()))).0 + CONTEXT_LINES;
            let base = index.starts[first];
            let end = index.starts.get(last + 1).map_or(src.len(), |&e| e);
            (first, base, end)
        }
        _ => (0, 0, src.len()),
    };
    render_part(d, file, src, part)
}

/// The start and end offsets of `d`'s labels.
fn label_points(d: &dyn Diagnostic) -> Vec<usize> {
    d.labels().map(|ls| ls.flat_map(|l| [l.offset(), l.offset() + l.len()]).collect()).unwrap_or_default()
}

/// Renders `d` against `src[base..end]`, which starts at line `first_line` (0-based) of
/// `src` and holds every label of `d`.
fn render_part(d: &dyn Diagnostic, file: &str, src: &str, (first_line, base, end): (usize, usize, usize)) -> String {
    struct WithSource<'a> {
        inner: &'a dyn Diagnostic,
        src: LineCounted,
        window: &'a Windowed,
        /// Source offset of the window's first byte.
        base: usize,
    }
    impl std::fmt::Debug for WithSource<'_> {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            std::fmt::Debug::fmt(self.inner, f)
        }
    }
    impl std::fmt::Display for WithSource<'_> {
        fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            std::fmt::Display::fmt(self.inner, f)
        }
    }
    impl std::error::Error for WithSource<'_> {}
    impl Diagnostic for WithSource<'_> {
        fn code<'b>(&'b self) -> Option<Box<dyn std::fmt::Display + 'b>> {
            self.inner.code()
        }
        fn severity(&self) -> Option<Severity> {
            self.inner.severity()
        }
        fn help<'b>(&'b self) -> Option<Box<dyn std::fmt::Display + 'b>> {
            self.inner.help()
        }
        fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
            let labels = self.inner.labels()?;
            Some(Box::new(labels.map(|l| {
                let start = self.window.map(l.offset().saturating_sub(self.base));
                let end = self.window.map((l.offset() + l.len()).saturating_sub(self.base)).max(start);
                let label = l.label().map(str::to_string);
                if l.primary() {
                    miette::LabeledSpan::new_primary_with_span(label, (start, end - start))
                } else {
                    miette::LabeledSpan::new_with_span(label, (start, end - start))
                }
            })))
        }
        fn source_code(&self) -> Option<&dyn miette::SourceCode> {
            Some(&self.src)
        }
        fn related<'b>(&'b self) -> Option<Box<dyn Iterator<Item = &'b dyn Diagnostic> + 'b>> {
            self.inner.related()
        }
    }
    // miette turns a label's column into a `format!` width, which Rust caps at 65,535, and
    // a snippet line of megabytes helps nobody: long lines are cut around the labels first.
    let part = src.get(base..end).unwrap_or(src);
    let points: Vec<usize> = label_points(d).iter().map(|p| p.saturating_sub(base)).collect();
    let window = Windowed::new(part, &points);
    let w = WithSource { inner: d, src: LineCounted(NamedSource::new(file, window.text.clone()), first_line), window: &window, base };
    let mut out = String::new();
    let handler = GraphicalReportHandler::new_themed(GraphicalTheme::unicode_nocolor())
        .with_width(80)
        .with_links(false);
    // Writing into a String cannot fail.
    let _ = handler.render_report(&mut out, &w);
    out
}

/// A source whose read spans report how many lines they hold.
///
/// miette's graphical handler joins the snippets of two labels when
/// `left.line() + left.line_count() >= right.line()`, but its `read_span` for text returns as
/// `line_count` the number of line breaks from the start of the file, so every pair of labels
/// was joined and a label 15 lines below another showed all the lines between them. With the
/// count of the lines actually read, labels whose context lines do not touch get their own
/// snippets and the lines between are left out.
///
/// The text may be a part of the file starting at a line start: `.1` is the number of lines
/// above it, added to the lines the snippets report.
struct LineCounted(NamedSource<String>, usize);

impl miette::SourceCode for LineCounted {
    fn read_span<'a>(
        &'a self,
        span: &miette::SourceSpan,
        before: usize,
        after: usize,
    ) -> Result<Box<dyn miette::SpanContents<'a> + 'a>, miette::MietteError> {
        let read = self.0.read_span(span, before, after)?;
        let data = read.data();
        let lines = data.iter().filter(|&&b| b == b'\n').count() + usize::from(data.last().is_some_and(|&b| b != b'\n'));
        Ok(Box::new(miette::MietteSpanContents::new_named(
            self.0.name().to_string(),
            data,
            *read.span(),
            read.line() + self.1,
            read.column(),
            lines,
        )))
    }
}

/// Lines longer than this (in bytes) are cut around the labels on them before rendering.
pub const MAX_SNIPPET_LINE: usize = 240;
/// Bytes kept before and after each label point on a cut line.
const KEEP_BEFORE: usize = 40;
const KEEP_AFTER: usize = 80;
/// The mark written where a line was cut.
const CUT: &str = "…";

/// The source as it is rendered: every line longer than [`MAX_SNIPPET_LINE`] cut to windows
/// around the label points on it (or its start), with [`CUT`] where text was left out; line
/// numbers are unchanged. `map` moves an offset of the source to the rendered text.
struct Windowed {
    text: String,
    /// Kept pieces of the source: (source start, source end, start in `text`), in order.
    pieces: Vec<(usize, usize, usize)>,
}

impl Windowed {
    fn new(src: &str, points: &[usize]) -> Windowed {
        let mut points: Vec<usize> = points.iter().map(|&p| p.min(src.len())).collect();
        points.sort_unstable();
        let mut w = Windowed { text: String::with_capacity(src.len().min(1 << 20)), pieces: Vec::new() };
        let mut line_start = 0;
        let mut next_point = 0;
        while line_start <= src.len() {
            let rest = src.get(line_start..).unwrap_or("");
            let line_end = rest.find('\n').map_or(src.len(), |i| line_start + i);
            let mut on_line = Vec::new();
            while next_point < points.len() && points[next_point] <= line_end {
                if points[next_point] >= line_start {
                    on_line.push(points[next_point]);
                }
                next_point += 1;
            }
            if line_end - line_start <= MAX_SNIPPET_LINE {
                w.keep(src, line_start, line_end);
            } else {
                if on_line.is_empty() {
                    on_line.push(line_start);
                }
                w.cut_line(src, line_start, line_end, &on_line);
            }
            if line_end >= src.len() {
                break;
            }
            w.keep(src, line_end, line_end + 1);
            line_start = line_end + 1;
        }
        w
    }

    /// Keeps `src[from..to]` as it is.
    fn keep(&mut self, src: &str, from: usize, to: usize) {
        if let Some(piece) = src.get(from..to) {
            self.pieces.push((from, to, self.text.len()));
            self.text.push_str(piece);
        }
    }

    /// Keeps windows of one long line around `points` (sorted, on the line).
    fn cut_line(&mut self, src: &str, start: usize, end: usize, points: &[usize]) {
        let floor = |mut i: usize| {
            while i > start && !src.is_char_boundary(i) {
                i -= 1;
            }
            i
        };
        let ceil = |mut i: usize| {
            while i < end && !src.is_char_boundary(i) {
                i += 1;
            }
            i
        };
        let mut windows: Vec<(usize, usize)> = Vec::new();
        // At most eight windows a line: a diagnostic has a handful of labels.
        for &p in points.iter().take(8) {
            let from = floor(p.saturating_sub(KEEP_BEFORE).max(start));
            let to = ceil((p + KEEP_AFTER).min(end));
            match windows.last_mut() {
                Some(last) if from <= last.1 => last.1 = last.1.max(to),
                _ => windows.push((from, to)),
            }
        }
        let mut at = start;
        for (from, to) in windows {
            if from > at {
                self.text.push_str(CUT);
            }
            self.keep(src, from, to);
            at = to;
        }
        if at < end {
            self.text.push_str(CUT);
        }
    }

    /// The offset in the rendered text of a source offset; offsets in a cut part move to
    /// the nearest kept text before them.
    fn map(&self, offset: usize) -> usize {
        let i = self.pieces.partition_point(|p| p.0 <= offset);
        match i.checked_sub(1).and_then(|i| self.pieces.get(i)) {
            Some(&(from, to, at)) => at + offset.min(to) - from,
            None => 0,
        }
    }
}

/// Bytes between two counting marks of a [`LineIndex`].
const MARK_EVERY: usize = 4096;

/// Line starts of one text and running character counts, for many offset-to-position
/// look-ups: one scan, then a binary search and a scan of at most [`MARK_EVERY`] bytes per
/// look-up, however long the line. Flattening thousands of diagnostics on a text (even on
/// one line of megabytes) stays linear in the text.
#[derive(Debug, Clone)]
pub struct LineIndex {
    starts: Vec<usize>,
    /// (byte offset on a character boundary, characters before it, UTF-16 units before it).
    marks: Vec<(usize, usize, usize)>,
}

impl LineIndex {
    /// Indexes `src`.
    pub fn new(src: &str) -> LineIndex {
        let mut starts = vec![0];
        starts.extend(memchr::memchr_iter(b'\n', src.as_bytes()).map(|i| i + 1));
        let mut marks = vec![(0, 0, 0)];
        let (mut chars, mut units, mut last) = (0, 0, 0);
        let mut at = MARK_EVERY;
        while at < src.len() {
            while !src.is_char_boundary(at) {
                at += 1;
            }
            let piece = src.get(last..at).unwrap_or("");
            chars += piece.chars().count();
            units += piece.chars().map(char::len_utf16).sum::<usize>();
            marks.push((at, chars, units));
            last = at;
            at += MARK_EVERY;
        }
        LineIndex { starts, marks }
    }

    fn floor(src: &str, offset: usize) -> usize {
        let mut off = offset.min(src.len());
        while !src.is_char_boundary(off) {
            off -= 1;
        }
        off
    }

    /// (characters, UTF-16 units) before byte `off` (a character boundary) of `src`.
    fn counts(&self, src: &str, off: usize) -> (usize, usize) {
        let i = self.marks.partition_point(|m| m.0 <= off).saturating_sub(1);
        let (at, chars, units) = self.marks.get(i).copied().unwrap_or((0, 0, 0));
        let piece = src.get(at..off).unwrap_or("");
        (chars + piece.chars().count(), units + piece.chars().map(char::len_utf16).sum::<usize>())
    }

    /// 0-based line and the byte offset its line starts at.
    fn line_of(&self, off: usize) -> (usize, usize) {
        let line = self.starts.partition_point(|&s| s <= off).saturating_sub(1);
        (line, self.starts.get(line).copied().unwrap_or(0))
    }

    /// The same as [`line_col`]: 1-based line and character column of a byte offset of
    /// `src` (the text indexed), clamped to the text.
    pub fn line_col(&self, src: &str, offset: usize) -> (usize, usize) {
        let off = Self::floor(src, offset);
        let (line, start) = self.line_of(off);
        (line + 1, self.counts(src, off).0 - self.counts(src, start).0 + 1)
    }

    /// 0-based line and UTF-16 column (the language server's positions) of a byte offset.
    pub fn line_utf16(&self, src: &str, offset: usize) -> (usize, usize) {
        let off = Self::floor(src, offset);
        let (line, start) = self.line_of(off);
        (line, self.counts(src, off).1 - self.counts(src, start).1)
    }

    /// The byte offset of 0-based `line` and UTF-16 column `units`; a column past the line's
    /// end is its end (before the newline), a line past the last the text's end.
    pub fn offset_utf16(&self, src: &str, line: usize, units: usize) -> usize {
        let Some(&start) = self.starts.get(line) else { return src.len() };
        let end = self.starts.get(line + 1).map_or(src.len(), |&s| s.saturating_sub(1)).max(start);
        let want = self.counts(src, start).1 + units;
        // The last mark at or before the wanted unit, inside the line.
        let i = self.marks.partition_point(|m| m.2 <= want).saturating_sub(1);
        let (mut at, _, mut have) = self.marks.get(i).copied().unwrap_or((0, 0, 0));
        if at < start {
            at = start;
            have = want - units;
        }
        for (i, c) in src.get(at..end).unwrap_or("").char_indices() {
            if have >= want {
                return at + i;
            }
            have += c.len_utf16();
        }
        end
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_characters() {
        let s = "ab\ncä d";
        let index = LineIndex::new(s);
        for off in 0..12 {
            assert_eq!(index.line_col(s, off), line_col(s, off), "offset {off}");
        }
        assert_eq!(line_col(s, 0), (1, 1));
        assert_eq!(line_col(s, 3), (2, 1));
        // 'ä' is two bytes; offset 6 is 'd' after "cä ".
        assert_eq!(line_col(s, 7), (2, 4));
        assert_eq!(line_col(s, 100), (2, 5));
    }

    #[test]
    fn line_index_agrees_past_its_marks() {
        // Lines and multi-byte characters straddling several marks.
        let s = format!("{}\n{}é\n{}🤖x\n", "a".repeat(9000), "ü".repeat(5000), "b".repeat(4095));
        let index = LineIndex::new(&s);
        for off in (0..s.len() + 2).step_by(97).chain([4095, 4096, 4097, 9000, 9001, s.len()]) {
            assert_eq!(index.line_col(&s, off), line_col(&s, off), "offset {off}");
        }
        // UTF-16 round trip: the emoji is two units.
        let at = s.find('🤖').unwrap_or(0);
        let (line, col) = index.line_utf16(&s, at + 4);
        assert_eq!((line, col), (2, 4097));
        assert_eq!(index.offset_utf16(&s, line, col), at + 4);
        assert_eq!(index.offset_utf16(&s, 0, 1_000_000), 9000);
        assert_eq!(index.offset_utf16(&s, 99, 0), s.len());
    }

    #[test]
    fn labels_past_column_65535_render_cut() {
        #[derive(Debug, thiserror::Error, miette::Diagnostic)]
        #[error("bad")]
        #[diagnostic(code(test::bad))]
        struct Bad {
            #[label("here")]
            at: crate::span::Span,
        }
        let src = format!("{}x{}\nnext", " ".repeat(70_000), " ".repeat(70_000));
        let d = Bad { at: crate::span::Span::new(70_000, 70_001) };
        let out = render(&d, "f", &src);
        assert!(out.contains("…") && out.contains("here") && out.contains('x'), "{out}");
        assert!(out.len() < 2_000, "{} bytes", out.len());
        // JSON keeps the exact column.
        assert_eq!(flatten(&d, "f", &src).column, 70_001);
    }

    #[derive(Debug, thiserror::Error, miette::Diagnostic)]
    #[error("two places")]
    #[diagnostic(code(test::two))]
    struct Two {
        #[label("first")]
        a: crate::span::Span,
        #[label("second")]
        b: crate::span::Span,
    }

    /// Source of `n` lines `line 1` .. `line n`, and the offset of line `k`'s start.
    fn numbered(n: usize) -> (String, impl Fn(usize) -> usize) {
        let src: String = (1..=n).map(|k| format!("line {k}\n")).collect();
        let starts: Vec<usize> = std::iter::once(0)
            .chain(src.match_indices('\n').map(|(i, _)| i + 1))
            .collect();
        (src, move |k| starts[k - 1])
    }

    #[test]
    fn lines_between_distant_labels_are_left_out() {
        let (src, at) = numbered(30);
        let d = Two { a: crate::span::Span::new(at(3), at(3) + 4), b: crate::span::Span::new(at(20), at(20) + 4) };
        let out = render(&d, "f", &src);
        // Each label with one line of context, in its own snippet.
        for k in [2, 3, 4, 19, 20, 21] {
            assert!(out.contains(&format!("line {k}\n")), "line {k} missing:\n{out}");
        }
        for k in (5..19).chain([1, 22]) {
            assert!(!out.contains(&format!("line {k}\n")), "line {k} shown:\n{out}");
        }
        assert_eq!(out.matches("╭─[f:").count(), 2, "{out}");
        assert!(out.contains("╭─[f:20:1]"), "{out}");
    }

    #[test]
    fn a_diagnostic_renders_from_the_lines_around_its_labels_as_from_the_whole_file() {
        // Labels at the file's first and last lines, close together and far apart, one on a
        // line longer than a snippet line: the same text as rendered against the whole file.
        let (src, _) = numbered(5000);
        let src = src.replace("line 4000\n", &format!("line 4000 {}\n", "y".repeat(1000)));
        let starts: Vec<usize> = std::iter::once(0).chain(src.match_indices('\n').map(|(i, _)| i + 1)).collect();
        let at = |k: usize| starts[k - 1];
        let total = src.len();
        let index = LineIndex::new(&src);
        for (a, b) in [(1, 2), (1, 5000), (2500, 2502), (2500, 2530), (3998, 4000), (4999, 5000), (4000, 4000)] {
            let d = Two { a: crate::span::Span::new(at(a), at(a) + 4), b: crate::span::Span::new(at(b) + 2, at(b) + 5) };
            let windowed = render_indexed(&d, "f", &src, &index);
            let whole = render_part(&d, "f", &src, (0, 0, total));
            assert_eq!(windowed, whole, "labels at lines {a} and {b}");
            assert!(windowed.contains(&format!("╭─[f:{a}:1]")), "{windowed}");
        }
        // the end of the text, without a final line break
        let short = src.trim_end();
        let d = Two { a: crate::span::Span::new(at(5000), at(5000) + 4), b: crate::span::Span::new(short.len(), short.len()) };
        assert_eq!(render_indexed(&d, "f", short, &LineIndex::new(short)), render_part(&d, "f", short, (0, 0, short.len())));
    }

    #[test]
    fn labels_whose_context_touches_share_a_snippet() {
        let (src, at) = numbered(10);
        let d = Two { a: crate::span::Span::new(at(3), at(3) + 4), b: crate::span::Span::new(at(5), at(5) + 4) };
        let out = render(&d, "f", &src);
        assert_eq!(out.matches("╭─[f:").count(), 1, "{out}");
        for k in 2..=6 {
            assert!(out.contains(&format!("line {k}\n")), "line {k} missing:\n{out}");
        }
    }
}
