//! The lexical pre-scan: brace matching, skill starts and line comments, found in one
//! linear pass outside strings and comments.

#[allow(clippy::wildcard_imports)]
use super::*;

/// Facts about the raw text, found in one linear pass.
pub(super) struct Scan {
    /// Offset of each `{` (outside strings and comments) to its matching `}`.
    pub(super) close_of: HashMap<usize, usize>,
    /// Offsets of the word `skill` at the start of a line or outside every brace: where a
    /// skill declaration may start, for resynchronisation.
    pub(super) skill_starts: Vec<usize>,
    /// Line comments (from `//` to the end of the line, newline excluded) that
    /// [`blank_line_comments`] may turn into spaces.
    pub(super) line_comments: Vec<(usize, usize)>,
}

/// A copy of `src` with the given line comments replaced by spaces (same length, so every
/// offset stays), or None when there are none.
///
/// Pest's implicit skipping re-reads a comment character by character every time a rule
/// backtracks over it (a state line with a trailing comment is read as a transition first,
/// then once per state attribute tried); spaces cost a fraction of that. The copy parses
/// exactly like the original: a line comment is skipped as a whole wherever a comment may
/// stand, and where explicit spaces are matched instead (`activities`, a quantity's unit, a
/// state head) what must follow them fails on the comment's `/` just as on the newline that
/// ends the blanked comment. The one rule that reads `/` itself, a unit (`mm/s`), only does
/// so right after a letter or `/`, so comments that follow one are left as they are.
pub(super) fn blank_line_comments(src: &str, comments: &[(usize, usize)]) -> Option<String> {
    if comments.is_empty() {
        return None;
    }
    let mut bytes = src.as_bytes().to_vec();
    for &(start, end) in comments {
        if let Some(b) = bytes.get_mut(start..end) {
            b.fill(b' ');
        }
    }
    // A comment starts at an ASCII `/` and ends before a newline or at the end, so only
    // whole characters were replaced; the check is a formality.
    String::from_utf8(bytes).ok()
}

pub(super) fn is_ident_byte(b: u8) -> bool {
    b.is_ascii_alphanumeric() || b == b'_'
}

pub(super) fn scan(src: &str, errors: &mut Vec<ParseError>) -> Scan {
    let b = src.as_bytes();
    let n = b.len();
    let mut close_of = HashMap::new();
    let mut skill_starts = Vec::new();
    let mut line_comments = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    let mut line_start = true;
    let mut i = 0;
    while i < n {
        match b[i] {
            b'\n' => {
                line_start = true;
                i += 1;
            }
            b' ' | b'\t' | b'\r' => i += 1,
            b'/' if b.get(i + 1) == Some(&b'/') => {
                let start = i;
                while i < n && b[i] != b'\n' {
                    i += 1;
                }
                if !(start > 0 && (b[start - 1].is_ascii_alphabetic() || b[start - 1] == b'/')) {
                    line_comments.push((start, i));
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => match src[i + 2..].find("*/") {
                Some(k) => {
                    i = i + 2 + k + 2;
                    line_start = false;
                }
                None => {
                    errors.push(ParseError::UnterminatedComment { location: Span::new(i, i + 2) });
                    i = n;
                }
            },
            b'"' => {
                let mut j = i + 1;
                loop {
                    if j >= n || b[j] == b'\n' {
                        let end = if j > 0 && b.get(j - 1) == Some(&b'\r') { j - 1 } else { j };
                        errors.push(ParseError::UnterminatedString { location: Span::new(i, end.max(i + 1)) });
                        break;
                    }
                    match b[j] {
                        b'\\' => j += 2,
                        b'"' => {
                            j += 1;
                            break;
                        }
                        _ => j += 1,
                    }
                }
                i = j.min(n);
                line_start = false;
            }
            b'{' => {
                stack.push(i);
                i += 1;
                line_start = false;
            }
            b'}' => {
                if let Some(o) = stack.pop() {
                    close_of.insert(o, i);
                }
                i += 1;
                line_start = false;
            }
            c if is_ident_byte(c) => {
                let start = i;
                while i < n && is_ident_byte(b[i]) {
                    i += 1;
                }
                if &src[start..i] == "skill" && (line_start || stack.is_empty()) {
                    skill_starts.push(start);
                }
                line_start = false;
            }
            _ => {
                i += 1;
                line_start = false;
            }
        }
    }
    Scan { close_of, skill_starts, line_comments }
}
