//! Linear passes over the raw module text that the grammar relies on: byte offsets to
//! line and column, the ASCII copy the grammar reads, and the nesting pre-scan that keeps
//! pest's recursion bounded.

use crate::rapid::vm::ast::Pos;

/// Byte offsets to 1-based line and character column in O(log n) per look-up, however long
/// a line is: line starts, and the offsets of UTF-8 continuation bytes (a column is the
/// bytes since the line start minus the continuation bytes among them). Every AST node asks
/// for its position, so a scan from the line start per node would be quadratic on one long
/// line.
#[derive(Debug, Clone)]
pub struct Positions {
    starts: Vec<usize>,
    continuation: Vec<usize>,
}

impl Positions {
    /// Indexes `text`.
    pub fn new(text: &str) -> Positions {
        let bytes = text.as_bytes();
        let mut starts = vec![0];
        starts.extend(memchr::memchr_iter(b'\n', bytes).map(|i| i + 1));
        let continuation = if text.is_ascii() {
            Vec::new()
        } else {
            bytes.iter().enumerate().filter(|(_, b)| (**b & 0xC0) == 0x80).map(|(i, _)| i).collect()
        };
        Positions { starts, continuation }
    }

    /// The position of byte `offset` (clamped to the text).
    pub fn pos(&self, offset: usize) -> Pos {
        self.pos_near(offset, &std::cell::Cell::new(0))
    }

    /// [`Positions::pos`], starting from the line in `hint` and leaving the found line
    /// there: a walk over the syntax tree asks for nearly ascending offsets, most on the
    /// line of the previous one or a few lines on, so it looks at a few line starts
    /// instead of searching them all.
    pub fn pos_near(&self, offset: usize, hint: &std::cell::Cell<usize>) -> Pos {
        let starts_after = |l: usize| self.starts.get(l + 1).is_none_or(|&s| s > offset);
        let mut line = hint.get().min(self.starts.len() - 1);
        if self.starts[line] > offset {
            line = self.starts.partition_point(|&s| s <= offset).saturating_sub(1);
        } else {
            let mut steps = 0;
            while !starts_after(line) {
                line += 1;
                steps += 1;
                if steps == 4 {
                    line = self.starts.partition_point(|&s| s <= offset).saturating_sub(1);
                    break;
                }
            }
        }
        hint.set(line);
        let start = self.starts.get(line).copied().unwrap_or(0);
        let before = |o: usize| self.continuation.partition_point(|&c| c < o);
        let chars = offset.saturating_sub(start) - (before(offset) - before(start));
        Pos { line: clamp(line + 1), col: clamp(chars + 1) }
    }
}

/// The text as the grammar reads it: the same bytes, but for the few that the grammar treats
/// alike. A tab becomes a blank; another control character (but for a line feed and a
/// carriage return) and every byte of a non-ASCII character become `#`, which no rule
/// accepts outside strings and comments and which strings and comments take like any other
/// character; the byte-order mark U+FEFF, a blank to the grammar, becomes three blanks. So
/// the grammar sees ASCII only and every parse goes as on the original text, at the same
/// byte offsets: it tells blanks by one character range and name characters by one Unicode
/// class (grammar/rapid.pest). Borrowed when nothing changes, as for emitted modules.
pub fn for_grammar(text: &str) -> std::borrow::Cow<'_, str> {
    let plain = |b: u8| b == b'\n' || b == b'\r' || (b' '..0x7F).contains(&b);
    // In blocks without an early exit, which the compiler turns into vector instructions.
    if text.as_bytes().chunks(64).all(|block| block.iter().fold(true, |all, &b| all & plain(b))) {
        return std::borrow::Cow::Borrowed(text);
    }
    let mut out = String::with_capacity(text.len());
    for c in text.chars() {
        match c {
            '\t' | '\u{FEFF}' => (0..c.len_utf8()).for_each(|_| out.push(' ')),
            c if c.is_ascii() && plain(c as u8) => out.push(c),
            c => (0..c.len_utf8()).for_each(|_| out.push('#')),
        }
    }
    std::borrow::Cow::Owned(out)
}

fn clamp(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// Where the nesting first goes past the limit: the byte offset of the token that opens
/// the level too many, and the depth it would reach.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TooDeep {
    /// Byte offset of the opening token.
    pub at: usize,
    /// Its length in bytes.
    pub len: usize,
}

/// Finds the first point where open brackets (`(`, `[`, `{`), open blocks (`IF ... THEN`,
/// `DO`, `TEST`) and the current run of prefix operators (`-`, `+`, `NOT` in a row) add up
/// to more than `max`, outside strings and comments.
///
/// Every recursive rule of grammar/rapid.pest goes through a bracket, a block or a prefix
/// operator (an operand after one), and the builder's precedence climbing recurses once
/// per prefix operator, so this bounds the parser's stack and the builder's. The count is lexical and errs high (a closer of the wrong kind still
/// closes; a compact `IF c stmt` opens nothing; a binary `-` starts a run): it never lets
/// through a text that nests deeper than `max` in the grammar. Strings end at a single
/// quote or at the end of the line, as in the grammar, so no bracket in a string counts.
pub fn nesting(text: &str, max: usize) -> Option<TooDeep> {
    let b = text.as_bytes();
    let mut i = 0;
    let mut brackets = 0usize;
    let mut blocks = 0usize;
    let mut run = 0usize;
    // An IF whose THEN has not come yet (ELSEIF's THEN opens nothing).
    let mut if_pending = false;
    while i < b.len() {
        let c = b[i];
        let (start, mut len) = (i, 1);
        let mut opens = false;
        let mut prefix = false;
        match c {
            b'!' => {
                i = memchr::memchr(b'\n', &b[i..]).map_or(b.len(), |n| i + n);
                continue;
            }
            b'"' => {
                i += 1;
                while i < b.len() {
                    match b[i] {
                        b'"' if b.get(i + 1) == Some(&b'"') => i += 2,
                        b'"' => {
                            i += 1;
                            break;
                        }
                        b'\n' => break,
                        _ => i += 1,
                    }
                }
                run = 0;
                continue;
            }
            b' ' | b'\t' | b'\r' | b'\n' => {
                i += 1;
                continue;
            }
            b'(' | b'[' | b'{' => {
                brackets += 1;
                opens = true;
            }
            b')' | b']' | b'}' => brackets = brackets.saturating_sub(1),
            b'-' | b'+' => prefix = true,
            b'0'..=b'9' => {
                // A number with its exponent, so the `+` of `9E+09` starts no run.
                let mut j = i + 1;
                while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'.' || b[j] == b'_') {
                    if matches!(b[j], b'e' | b'E') && matches!(b.get(j + 1), Some(b'+' | b'-')) {
                        j += 1;
                    }
                    j += 1;
                }
                len = j - i;
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                let mut j = i + 1;
                while j < b.len() && (b[j].is_ascii_alphanumeric() || b[j] == b'_') {
                    j += 1;
                }
                len = j - i;
                let word = &b[i..j];
                let is = |k: &str| word.eq_ignore_ascii_case(k.as_bytes());
                if is("IF") {
                    if_pending = true;
                } else if is("ELSEIF") {
                    if_pending = false;
                } else if is("THEN") {
                    if std::mem::take(&mut if_pending) {
                        blocks += 1;
                        opens = true;
                    }
                } else if is("DO") || is("TEST") {
                    blocks += 1;
                    opens = true;
                } else if is("ENDIF") || is("ENDFOR") || is("ENDWHILE") || is("ENDTEST") {
                    blocks = blocks.saturating_sub(1);
                } else if is("NOT") {
                    prefix = true;
                }
            }
            _ => {}
        }
        run = if prefix { run + 1 } else { 0 };
        if (opens || prefix) && brackets + blocks + run > max {
            return Some(TooDeep { at: start, len });
        }
        i = start + len;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn columns_count_characters_on_any_line() {
        let text = "ab\n\"é\" x\n\nz";
        let p = Positions::new(text);
        assert_eq!(p.pos(0), Pos { line: 1, col: 1 });
        assert_eq!(p.pos(3), Pos { line: 2, col: 1 });
        // `x` is byte 8 (é is two bytes) and character 5 of its line.
        assert_eq!(p.pos(text.find('x').unwrap_or(0)), Pos { line: 2, col: 5 });
        assert_eq!(p.pos(text.len() - 1), Pos { line: 4, col: 1 });
        assert_eq!(p.pos(text.len()), Pos { line: 4, col: 2 });
        // From any starting line, forwards and backwards, far and near.
        let hint = std::cell::Cell::new(0);
        for o in [0, 3, 8, 9, 10, text.len() - 1, text.len(), 2, 0, text.len(), 5] {
            assert_eq!(p.pos_near(o, &hint), p.pos(o), "offset {o}");
        }
    }

    #[test]
    fn the_grammar_reads_ascii_of_the_same_length() {
        assert!(matches!(for_grammar("MODULE m\r\n  ! x\n"), std::borrow::Cow::Borrowed(_)));
        let text = "a\tb\u{FEFF}\u{b}\"é€\"\u{7f}";
        let g = for_grammar(text);
        assert_eq!(g.len(), text.len());
        assert_eq!(g, "a b   #\"#####\"#");
    }

    #[test]
    fn nesting_counts_brackets_blocks_and_prefix_runs() {
        assert_eq!(nesting("((()))", 3), None);
        assert_eq!(nesting("(((())))", 3), Some(TooDeep { at: 3, len: 1 }));
        // Brackets in strings and comments do not count; `""` stays inside the string.
        assert_eq!(nesting("\"((((\"\"(\" ! ((((\n ()", 1), None);
        // THEN after ELSEIF, and a compact IF, open nothing.
        assert_eq!(nesting("IF a THEN ELSEIF b THEN ENDIF IF c x; IF d THEN ENDIF", 1), None);
        assert_eq!(nesting("IF a THEN FOR i FROM 1 TO 2 DO", 1), Some(TooDeep { at: 28, len: 2 }));
        assert_eq!(nesting("x := - - -1;", 2), Some(TooDeep { at: 9, len: 1 }));
        assert_eq!(nesting("x := NOT - 9E+09;", 2), None);
        assert_eq!(nesting("x := a - b - c;", 1), None);
    }
}
