//! Wrapping of conditions longer than the line width.
//!
//! A guard (`when C1 and C2 ...`) or a rule's condition (`= C`) is the only cell of a row
//! that may break. When the row does not fit, every `and` starts a continuation line, right
//! aligned under `when` so the conditions start in one column:
//!
//! ```text
//! T21: retry back_off -> descend  when z = approach.initial
//!                                  and F = approach.initial  max retries
//! ```
//!
//! A condition that still does not fit breaks after the commas of its dim list, its
//! continuation lines starting under its first dim. The `max`/`priority` tail follows the
//! last condition, or gets a line of its own when it does not fit there. A line never breaks
//! inside a word, so a single word longer than the width stays on its line, over the width.
//! A guard that would start past half the width starts a line of its own instead, two
//! levels deeper than its row, so the conditions keep room (and it breaks further only if
//! it does not fit there):
//!
//! ```text
//! T12: interrupt descend -> back_off
//!     when any F > approach.final  priority 1
//! ```
//!
//! Widths are counted in `char`s: words are ASCII and comments or strings never sit inside
//! a guard, and the crate has no display-width table (`unicode-width` is not a dependency).

/// One condition, split at the points where it may break (after each `,` of its dims).
#[derive(Debug, Clone)]
pub(super) struct Clause {
    /// The text between break points: `any Fx,` `Fz > bottom.final`.
    pub pieces: Vec<String>,
    /// Chars before the first dim (`any ` is 4): continuation lines of this condition start
    /// that far right of its start.
    pub hang: usize,
}

/// A guard or a rule's condition: a lead word and the conditions joined by `and`.
#[derive(Debug, Clone)]
pub(super) struct Guard {
    /// `when` or `=`.
    pub lead: &'static str,
    /// The conditions, at least one.
    pub clauses: Vec<Clause>,
}

/// Width of `s` in columns (chars; see the module doc).
pub(super) fn width_of(s: &str) -> usize {
    s.chars().count()
}

impl Guard {
    /// The guard on one line.
    pub fn text(&self) -> String {
        let mut t = String::from(self.lead);
        for (i, c) in self.clauses.iter().enumerate() {
            t.push_str(if i == 0 { " " } else { " and " });
            for (j, p) in c.pieces.iter().enumerate() {
                if j > 0 {
                    t.push(' ');
                }
                t.push_str(p);
            }
        }
        t
    }

    /// Writes the guard of a row too long for one line, starting at column `col` of the
    /// last line of `out`, followed by `tail` (the `max`/`priority` words) if any, broken
    /// as the module doc says. `indent` is the row's indentation. Returns the column where
    /// the last line ends.
    pub fn push_wrapped(&self, out: &mut String, col: usize, indent: usize, width: usize, tail: Option<&str>) -> usize {
        // A guard starting past half the width starts a line of its own, two levels in.
        let col = if col > width / 2 {
            new_line(out, indent + 4);
            indent + 4
        } else {
            col
        };
        let tail_width = tail.map_or(0, |t| 2 + width_of(t));
        let text = self.text();
        if col + width_of(&text) + tail_width <= width {
            // It fits on the line of its own.
            out.push_str(&text);
            if let Some(t) = tail {
                out.push_str("  ");
                out.push_str(t);
            }
            return col + width_of(&text) + tail_width;
        }
        // Where `and` starts: under `when`, right aligned.
        let and_col = (col + width_of(self.lead)).saturating_sub(3);
        out.push_str(self.lead);
        let mut cur = col + width_of(self.lead);
        for (i, c) in self.clauses.iter().enumerate() {
            if i == 0 {
                out.push(' ');
                cur += 1;
            } else {
                new_line(out, and_col);
                out.push_str("and ");
                cur = and_col + 4;
            }
            let start = cur;
            for (j, p) in c.pieces.iter().enumerate() {
                let w = width_of(p);
                if j > 0 {
                    if cur + 1 + w <= width {
                        out.push(' ');
                        cur += 1;
                    } else {
                        cur = start + c.hang;
                        new_line(out, cur);
                    }
                }
                out.push_str(p);
                cur += w;
            }
        }
        if let Some(t) = tail {
            let w = width_of(t);
            if cur + 2 + w <= width {
                out.push_str("  ");
                cur += 2;
            } else {
                cur = and_col;
                new_line(out, cur);
            }
            out.push_str(t);
            cur += w;
        }
        cur
    }
}

/// Ends the line of `out` (without trailing spaces) and starts the next at column `col`.
pub(super) fn new_line(out: &mut String, col: usize) {
    while out.ends_with(' ') {
        out.pop();
    }
    out.push('\n');
    out.extend(std::iter::repeat_n(' ', col));
}
