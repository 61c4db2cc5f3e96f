//! Column alignment of runs of rows.
//!
//! A row is one line-level item split into cells (a state is kind, name, command,
//! attributes). The printer collects consecutive rows of one kind at one depth into a run;
//! a blank line, a block or a row of another kind ends it. A comment on a line of its own
//! between two rows of a run stays in the run (as the stdlib writes a note above one
//! transition of the table) and takes no part in the columns.
//! The run is then laid out in two passes: the widths of its columns, then the lines.
//!
//! As in gofmt's tabwriter, a column is as wide as its widest cell that is followed by
//! another cell on its line: a row's last cell is never padded, so one long last cell does
//! not push the others right. Empty cells are padded like any other (a transition without a
//! label lines up with labelled ones); a column empty in every row takes no room. Trailing
//! comments start two columns after the longest line of the run that has one.
//!
//! A guard cell (see `wrap`) that would take its row past the width is wrapped. Such a row
//! still aligns the cells before the guard; the columns from the guard on, and the comment
//! column, are computed from the rows that stay on one line. A row that fits on its own but
//! would not with those columns keeps single gaps from the guard on.
//!
//! Widths are counted in `char`s (`wrap::width_of`), so multibyte text in strings and
//! comments aligns by characters, not bytes.

use super::wrap::{self, Guard};

/// Spaces between a trailing comment and the longest line of its run.
pub(super) const COMMENT_GAP: usize = 2;

/// What a row is: rows align only with neighbouring rows of the same kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum RowKind {
    Category,
    Description,
    Activities,
    Requires,
    Lint,
    /// `param HEAD "label"`: the labels align.
    Param,
    Input,
    /// `rule NAME = BODY`: the `=` align.
    Rule,
    /// `node NAME INTERPOLATION { TYPES }`.
    Node,
    /// `SIDE = SOURCE ...`: the `=` align.
    MapSide,
    /// `KIND NAME COMMAND ATTRS`.
    State,
    /// `LABEL: KIND FROM -> TO  when GUARD  TAIL`.
    Transition,
}

impl RowKind {
    /// Spaces after column `k`: words of one clause are one apart, clauses two.
    fn gap(self, k: usize) -> usize {
        match (self, k) {
            (RowKind::Param, 0) => 2,
            (RowKind::Transition, 1 | 2) => 2,
            _ => 1,
        }
    }

    /// The column holding the cell that may wrap.
    fn wrap_column(self) -> Option<usize> {
        match self {
            RowKind::Transition => Some(2),
            RowKind::Rule => Some(1),
            _ => None,
        }
    }
}

/// A cell of a row.
#[derive(Debug, Clone)]
pub(super) enum Cell {
    Text(String),
    Guard(Guard),
}

impl Cell {
    fn text(&self) -> std::borrow::Cow<'_, str> {
        match self {
            Cell::Text(t) => t.as_str().into(),
            Cell::Guard(g) => g.text().into(),
        }
    }
}

/// One line-level item: its cells and the comments after it on its line; or a comment on
/// a line of its own between two items of the run.
#[derive(Debug, Clone)]
pub(super) struct Row {
    pub kind: RowKind,
    cells: Vec<Cell>,
    comment: Option<String>,
    /// A comment line inside the run: written as it is, taking no part in the columns.
    pub own_line: Option<String>,
}

impl Row {
    /// A row; empty cells at its end are dropped.
    pub fn new(kind: RowKind, mut cells: Vec<Cell>, comment: Option<String>) -> Row {
        while matches!(cells.last(), Some(Cell::Text(t)) if t.is_empty()) {
            cells.pop();
        }
        Row { kind, cells, comment, own_line: None }
    }

    /// A comment line between rows of a run.
    pub fn comment_line(kind: RowKind, text: String) -> Row {
        Row { kind, cells: Vec::new(), comment: None, own_line: Some(text) }
    }
}

/// A row prepared for layout: cell texts and widths, each counted once.
struct Prepared<'r> {
    row: &'r Row,
    texts: Vec<std::borrow::Cow<'r, str>>,
    widths: Vec<usize>,
    wrapped: bool,
    /// Single gaps from the wrap column on (the aligned columns would overflow).
    loose: bool,
}

/// Writes the rows of one run (all of one kind), each indented by `indent` spaces, lines
/// of wrappable rows kept within `width` where the words allow.
pub(super) fn layout(rows: &[Row], indent: usize, width: usize, out: &mut String) {
    let Some(kind) = rows.first().map(|r| r.kind) else { return };
    let mut prep: Vec<Prepared> = rows
        .iter()
        .map(|row| {
            let texts: Vec<_> = row.cells.iter().map(Cell::text).collect();
            let widths = texts.iter().map(|t| wrap::width_of(t)).collect();
            Prepared { row, texts, widths, wrapped: false, loose: false }
        })
        .collect();
    let ncols = prep.iter().map(|p| p.widths.len()).max().unwrap_or(0);
    let fixed = kind.wrap_column().unwrap_or(ncols).min(ncols);
    let mut cols = vec![0usize; ncols];
    // Pass 1a: the columns before the wrappable cell.
    for p in &prep {
        let last = p.widths.len().saturating_sub(1);
        for k in 0..last.min(fixed) {
            cols[k] = cols[k].max(p.widths[k]);
        }
    }
    let prefix = indent + (0..fixed).filter(|&k| cols[k] > 0).map(|k| cols[k] + kind.gap(k)).sum::<usize>();
    // Pass 1b: which rows wrap, then the columns after the wrappable cell from the others.
    if kind.wrap_column().is_some() {
        for p in prep.iter_mut() {
            p.wrapped = matches!(p.row.cells.get(fixed), Some(Cell::Guard(_))) && prefix + natural(kind, p, fixed) > width;
        }
        for p in prep.iter().filter(|p| !p.wrapped) {
            let last = p.widths.len().saturating_sub(1);
            for k in fixed..last {
                cols[k] = cols[k].max(p.widths[k]);
            }
        }
        for p in prep.iter_mut().filter(|p| !p.wrapped && p.widths.len() > fixed) {
            let aligned = prefix + aligned_from(kind, &cols, p, fixed);
            p.loose = aligned > width && prefix + natural(kind, p, fixed) <= width;
        }
    }
    // The comment column, from the rows on one line.
    let comment_col = prep
        .iter()
        .filter(|p| !p.wrapped && p.row.comment.is_some())
        .map(|p| line_width(kind, &cols, p, indent, fixed))
        .max()
        .map(|w| w + COMMENT_GAP);
    // Pass 2: the lines.
    for p in &prep {
        out.extend(std::iter::repeat_n(' ', indent));
        if let Some(text) = &p.row.own_line {
            out.push_str(text);
            out.push('\n');
            continue;
        }
        let mut col = indent;
        let n = p.texts.len();
        for k in 0..n {
            let last = k + 1 == n;
            if p.wrapped && k == fixed {
                if let Cell::Guard(g) = &p.row.cells[k] {
                    let tail: Vec<&str> = p.texts[k + 1..].iter().map(|t| t.as_ref()).filter(|t| !t.is_empty()).collect();
                    let tail = (!tail.is_empty()).then(|| tail.join(" "));
                    col = g.push_wrapped(out, col, indent, width, tail.as_deref());
                }
                break;
            }
            let skip = if p.loose && k >= fixed { p.widths[k] == 0 } else { !last && cols[k] == 0 };
            if skip {
                continue;
            }
            out.push_str(&p.texts[k]);
            col += p.widths[k];
            if last {
                break;
            }
            let pad = if p.loose && k >= fixed { 0 } else { cols[k] - p.widths[k] } + kind.gap(k);
            out.extend(std::iter::repeat_n(' ', pad));
            col += pad;
        }
        if let Some(c) = &p.row.comment {
            let at = match comment_col {
                Some(cc) if !p.wrapped => cc.max(col + COMMENT_GAP),
                _ => col + COMMENT_GAP,
            };
            out.extend(std::iter::repeat_n(' ', at - col));
            out.push_str(c);
        }
        while out.ends_with(' ') {
            out.pop();
        }
        out.push('\n');
    }
}

/// Width of the cells of `p` from column `from` on, single gaps between them, empty ones
/// left out.
fn natural(kind: RowKind, p: &Prepared, from: usize) -> usize {
    let mut w = 0;
    let mut prev = None;
    for k in from..p.widths.len() {
        if p.widths[k] == 0 {
            continue;
        }
        if let Some(pk) = prev {
            w += kind.gap(pk);
        }
        w += p.widths[k];
        prev = Some(k);
    }
    w
}

/// Width of the cells of `p` from column `from` on with the run's columns.
fn aligned_from(kind: RowKind, cols: &[usize], p: &Prepared, from: usize) -> usize {
    let n = p.widths.len();
    let mut w = 0;
    for k in from..n {
        if k + 1 == n {
            w += p.widths[k];
        } else if cols[k] > 0 {
            w += cols[k] + kind.gap(k);
        }
    }
    w
}

/// Width of the line of `p` (on one line), indentation included.
fn line_width(kind: RowKind, cols: &[usize], p: &Prepared, indent: usize, fixed: usize) -> usize {
    let n = p.widths.len();
    let mut w = indent;
    for k in 0..n.min(fixed) {
        if k + 1 == n {
            w += p.widths[k];
        } else if cols[k] > 0 {
            w += cols[k] + kind.gap(k);
        }
    }
    if n > fixed {
        w += if p.loose { natural(kind, p, fixed) } else { aligned_from(kind, cols, p, fixed) };
    }
    w
}
