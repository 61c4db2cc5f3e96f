//! Text to [`ast::File`]. The pest grammar (grammar/skill.pest) parses one item at a time:
//! this module finds the blocks and items, calls the item rules, turns the pest pairs into
//! AST nodes with owned spans, and turns a failed item into a diagnostic before resuming
//! after it. A lexical pre-scan (comments, strings, brace matching) tells where a bad item
//! ends, so a typo costs one diagnostic and never hides errors in other items or skills.
//!
//! Nothing here recurses on the input's nesting, so deep or huge input cannot overflow the
//! stack; every loop advances by at least one byte per iteration.

mod blocks;
mod build;
pub mod error;
mod expected;
mod scan;
#[cfg(test)]
mod tests;

use std::collections::{BTreeSet, HashMap};

use pest::error::{ErrorVariant, InputLocation};
use pest::iterators::Pair;
use pest::Parser as _;

use crate::ast::{self, Word};
use crate::span::Span;
use crate::suggest::Hint;

pub use error::ParseError;
use build::*;
use expected::{fail_of, join_expected};
use scan::{blank_line_comments, is_ident_byte, scan, Scan};

/// The pest parser generated from grammar/skill.pest.
#[derive(pest_derive::Parser)]
#[grammar = "../grammar/skill.pest"]
pub struct SkillParser;

/// Long explanations of the parser's codes, for `skillc explain`.
pub const EXPLANATIONS: &[(&str, &str)] = error::EXPLANATIONS;

/// The keywords that start an item of a skill body.
pub const BODY_KEYWORDS: &[&str] = &[
    "category", "description", "activities", "requires", "allow", "deny", "param", "input",
    "trajectory", "map", "net", "rule",
];

/// The reserved words of the grammar (`keyword` in grammar/skill.pest): not usable as names.
pub const KEYWORDS: &[&str] = &[
    "skill", "category", "description", "activities", "requires", "tools", "sensors", "param",
    "input", "trajectory", "node", "map", "net", "rule", "initial", "final", "target", "previous",
    "offset", "with", "tolerance", "when", "max", "priority", "controls", "supervises",
    "unproductive", "interrupt", "on", "and", "any", "all", "tool", "finished", "motion",
    "complete", "success", "failure", "goal", "precondition", "retry", "completion", "quality",
    "true",
];

/// The result of parsing one file: the AST of everything that parsed, and every syntax error.
#[derive(Debug, Clone, PartialEq)]
pub struct Parsed {
    /// The skills that parsed (a skill with bad items keeps its good items).
    pub file: ast::File,
    /// All syntax errors, in source order.
    pub errors: Vec<ParseError>,
}

/// Decodes a file's bytes: the text (invalid sequences replaced by U+FFFD, which keeps every
/// byte offset before the first bad byte) and a [`ParseError::NotUtf8`] if there were any.
pub fn decode(bytes: &[u8]) -> (String, Option<ParseError>) {
    match std::str::from_utf8(bytes) {
        Ok(s) => (s.to_string(), None),
        Err(e) => {
            let at = e.valid_up_to();
            let len = e.error_len().unwrap_or(1);
            let text = String::from_utf8_lossy(bytes).into_owned();
            (text, Some(ParseError::NotUtf8 { location: Span::new(at, at + len.min(1)) }))
        }
    }
}

/// Parses bytes: [`decode`] then [`parse`]; a non-UTF-8 file gets its diagnostic first.
/// Returns the decoded text too, since diagnostics are rendered against it.
pub fn parse_bytes(bytes: &[u8]) -> (String, Parsed) {
    let (text, err) = decode(bytes);
    let mut parsed = parse(&text);
    if let Some(e) = err {
        parsed.errors.insert(0, e);
    }
    (text, parsed)
}

/// Parses a skill file, returning the AST of what parsed and every syntax error.
pub fn parse(src: &str) -> Parsed {
    let mut errors = Vec::new();
    let scan = scan(src, &mut errors);
    let blanked = blank_line_comments(src, &scan.line_comments);
    let mut p = Driver::from_scan(src, blanked.as_deref().unwrap_or(src), scan, errors);
    let skills = p.file();
    let mut errors = p.errors;
    errors.sort_by_key(|e| e.span().start);
    Parsed { file: ast::File { skills }, errors }
}

// ---------------------------------------------------------------- driver

/// Why an item did not parse: the absolute offset and what was expected there.
struct Fail {
    pos: usize,
    expected: BTreeSet<String>,
}

/// The kinds of block the driver walks item by item.
#[derive(Clone, Copy, PartialEq)]
enum Block {
    Body,
    Trajectory,
    Map,
    Net,
}

impl Block {
    fn name(self) -> &'static str {
        match self {
            Block::Body => "skill body",
            Block::Trajectory => "trajectory",
            Block::Map => "map",
            Block::Net => "net",
        }
    }

    fn item_rule(self) -> Rule {
        match self {
            Block::Body => Rule::body_item,
            Block::Trajectory => Rule::trajectory_item,
            Block::Map => Rule::map_item,
            Block::Net => Rule::net_item,
        }
    }

    fn line_rule(self) -> Rule {
        match self {
            Block::Body => Rule::body_line,
            Block::Trajectory => Rule::trajectory_line,
            Block::Map => Rule::map_line,
            Block::Net => Rule::net_line,
        }
    }

    /// Keywords an item of this block starts with (empty where items start with names).
    fn keywords(self) -> &'static [&'static str] {
        match self {
            Block::Body => BODY_KEYWORDS,
            Block::Trajectory => &["node"],
            Block::Map => &["initial", "final"],
            Block::Net => &[],
        }
    }
}

struct Driver<'s> {
    src: &'s str,
    /// The text the one-parse fast path reads: `src` with line comments blanked
    /// ([`blank_line_comments`]), or `src` itself. Diagnostics always come from `src`.
    fast_src: &'s str,
    scan: Scan,
    errors: Vec<ParseError>,
    /// Offsets of lexical errors (unterminated strings and comments); an item error at or
    /// after one of them on the same item is a consequence and not reported again.
    lexical: Vec<usize>,
    /// Try each skill in one parse before walking it item by item (off only in tests that
    /// compare the two).
    fast: bool,
    /// How many unclosed blocks were searched for a misclosed inner block.
    misclosed_searches: usize,
}

/// Serializes the parses that turn on pest's error detail: the switch is process-wide, and
/// only the (rare) parses that explain a failure pay for it. Shared with the RAPID module
/// parser (`rapid::vm::parse`), so one parser never turns the switch off under the other.
pub(crate) static DETAIL: std::sync::Mutex<()> = std::sync::Mutex::new(());

impl<'s> Driver<'s> {
    /// A driver whose fast path reads `src` itself, comments included: tests compare it with
    /// [`parse`].
    #[cfg(test)]
    fn new(src: &'s str) -> Self {
        let mut errors = Vec::new();
        let scan = scan(src, &mut errors);
        Driver::from_scan(src, src, scan, errors)
    }

    /// A driver over `src` after its pre-scan (and its lexical errors); `fast_src` is the
    /// same text as the fast path reads it.
    fn from_scan(src: &'s str, fast_src: &'s str, scan: Scan, errors: Vec<ParseError>) -> Self {
        let lexical = errors.iter().map(|e| e.span().start).collect();
        Driver { src, fast_src, scan, errors, lexical, fast: true, misclosed_searches: 0 }
    }

    fn bytes(&self) -> &'s [u8] {
        self.src.as_bytes()
    }

    /// Skips whitespace and comments from `i`, not past `limit`.
    fn skip(&self, mut i: usize, limit: usize) -> usize {
        let b = self.bytes();
        while i < limit {
            match b[i] {
                b' ' | b'\t' | b'\r' | b'\n' => i += 1,
                0xEF if b.get(i + 1) == Some(&0xBB) && b.get(i + 2) == Some(&0xBF) => i += 3,
                b'/' if b.get(i + 1) == Some(&b'/') => {
                    while i < limit && b[i] != b'\n' {
                        i += 1;
                    }
                }
                b'/' if b.get(i + 1) == Some(&b'*') => {
                    i = match self.src[i + 2..].find("*/") {
                        Some(k) => i + 2 + k + 2,
                        None => limit,
                    };
                }
                _ => break,
            }
        }
        i.min(limit)
    }

    fn line_end(&self, i: usize, limit: usize) -> usize {
        match self.src[i..limit].find('\n') {
            Some(k) => i + k,
            None => limit,
        }
    }

    /// The end of a bad item starting at `p`: the end of its line, or past the matching `}`
    /// of a block the line opens.
    fn bad_region_end(&self, p: usize, limit: usize) -> usize {
        let b = self.bytes();
        let mut end = self.line_end(p, limit);
        let mut k = p;
        while k < end {
            if b[k] == b'{' {
                if let Some(&c) = self.scan.close_of.get(&k) {
                    if c >= end {
                        end = (c + 1).min(limit);
                    }
                }
            }
            k += 1;
        }
        // A bad item never ends inside a block it does not open.
        if end == p {
            end = (p + 1).min(limit);
        }
        while end < limit && !self.src.is_char_boundary(end) {
            end += 1;
        }
        end
    }

    /// The word at `i` (ASCII identifier characters), possibly empty.
    fn word_at(&self, i: usize) -> &'s str {
        let b = self.bytes();
        let mut j = i;
        while j < b.len() && is_ident_byte(b[j]) {
            j += 1;
        }
        &self.src[i..j]
    }

    /// Describes the token at `pos` for a message.
    fn found_at(&self, pos: usize, limit: usize) -> (String, Span) {
        let w = self.word_at(pos);
        if !w.is_empty() {
            return (format!("`{w}`"), Span::new(pos, pos + w.len()));
        }
        if pos >= limit || pos >= self.src.len() {
            return ("end of block".to_string(), Span::new(pos, pos));
        }
        match self.src[pos..].chars().next() {
            Some('\n') | Some('\r') => ("end of line".to_string(), Span::new(pos, pos)),
            Some(c) => (format!("`{}`", c.escape_debug()), Span::new(pos, pos + c.len_utf8())),
            None => ("end of file".to_string(), Span::new(pos, pos)),
        }
    }

    /// Parses `rule` at the start of `src[p..end]`. A failure is only a failure; call
    /// [`Driver::explain`] to learn where and why.
    fn try_rule(&self, rule: Rule, p: usize, end: usize) -> Result<Pair<'s, Rule>, ()> {
        match SkillParser::parse(rule, &self.src[p..end]) {
            Ok(mut pairs) => pairs.next().ok_or(()),
            Err(_) => Err(()),
        }
    }

    /// Parses `rule` on `src[p..end]` again with pest's error detail (the literal tokens it
    /// expected) and says where it fails and what was expected there.
    fn explain(&self, rule: Rule, p: usize, end: usize) -> Fail {
        // A poisoned lock only means another parse panicked; the flag is still usable.
        let _guard = DETAIL.lock().unwrap_or_else(|e| e.into_inner());
        pest::set_error_detail(true);
        let result = SkillParser::parse(rule, &self.src[p..end]);
        pest::set_error_detail(false);
        match result {
            Ok(_) => Fail { pos: p, expected: BTreeSet::new() },
            Err(e) => fail_of(&e, p),
        }
    }

    fn unexpected(&mut self, fail: Fail, item: Span, limit: usize, block: Block) {
        if self.lexical.iter().any(|&l| l >= item.start && l <= item.end.max(fail.pos)) {
            return;
        }
        let (found, location) = self.found_at(fail.pos, limit);
        let expected = join_expected(&fail.expected);
        let word = self.word_at(fail.pos);
        let keywords: Vec<&str> = fail
            .expected
            .iter()
            .filter_map(|e| e.strip_prefix('`').and_then(|e| e.strip_suffix('`')))
            .filter(|e| e.chars().all(|c| c.is_ascii_alphabetic()))
            .collect();
        let before = self.src.get(fail.pos.saturating_sub(1)..(fail.pos + 1).min(self.src.len())).unwrap_or("");
        let hint = match crate::suggest::closest(word, keywords.iter().copied()) {
            _ if before == "=<" || before == "=>" => {
                let swapped: String = before.chars().rev().collect();
                let text = format!("comparisons are written `<=` and `>=`, not `{before}`");
                Hint::replace(text, Span::new(fail.pos - 1, fail.pos + 1), swapped)
            }
            Some(k) if !word.is_empty() => Hint::replace(format!("did you mean `{k}`?"), Span::new(fail.pos, fail.pos + word.len()), k),
            _ if KEYWORDS.contains(&word) && fail.expected.contains("a name") => {
                format!("`{word}` is a keyword and cannot be used as a name").into()
            }
            _ => format!("this {} item was skipped; parsing resumed after it", block.name()).into(),
        };
        self.errors.push(ParseError::UnexpectedToken { found, expected, hint, location, item });
    }

    // ------------------------------------------------------------ file level

    fn file(&mut self) -> Vec<ast::Skill> {
        let n = self.src.len();
        let mut skills: Vec<ast::Skill> = Vec::new();
        let mut file_lints = Vec::new();
        let mut p = self.skip(0, n);
        let mut guard = 0usize;
        while p < n {
            guard += 1;
            if guard > n + 1 {
                break;
            }
            // `allow(...)` / `deny(...)` outside every skill: for the whole file.
            if self.src[p..].starts_with("allow") || self.src[p..].starts_with("deny") {
                let end = self.line_end(p, n);
                if let Ok(pair) = self.try_rule(Rule::body_line, p, end) {
                    let lint = pair.into_inner().find(|x| x.as_rule() == Rule::lint).and_then(|x| self.body_item(x, p));
                    if let Some(ast::Item::Lint { level, codes, span, .. }) = lint {
                        file_lints.push(ast::Item::Lint { level, codes, span, file_level: true });
                        p = self.skip(end.max(p + 1), n);
                        continue;
                    }
                }
            }
            match self.try_rule(Rule::skill_head, p, n) {
                Ok(head) => {
                    let (skill, next) = self.skill(head, p);
                    skills.extend(skill);
                    p = self.skip(next.max(p + 1), n);
                }
                Err(()) => {
                    let next = self.next_skill_start(p + 1).unwrap_or(n);
                    let word = self.word_at(p);
                    if !word.is_empty() && word != "skill" {
                        let hint = crate::suggest::suggestion(word, &["skill"], "");
                        if hint.starts_with("did you mean") {
                            self.errors.push(ParseError::UnknownKeyword {
                                word: word.to_string(),
                                block: "top-level",
                                hint,
                                location: Span::new(p, p + word.len()),
                            });
                            p = self.skip(next, n);
                            continue;
                        }
                    }
                    let item = Span::new(p, self.line_end(p, next));
                    let fail = self.explain(Rule::head_line, p, item.end);
                    self.unexpected(fail, item, next, Block::Body);
                    if let Some(ParseError::UnexpectedToken { hint, .. }) = self.errors.last_mut() {
                        *hint = "a file holds `skill NAME { ... }` declarations; text up to the \
                                 next `skill` was skipped"
                            .into();
                    }
                    p = self.skip(next, n);
                }
            }
        }
        if skills.is_empty() && self.errors.is_empty() {
            self.errors.push(ParseError::EmptyFile { location: Span::new(0, 0) });
        }
        if !file_lints.is_empty() {
            for s in &mut skills {
                s.items.splice(0..0, file_lints.iter().cloned());
            }
        }
        skills
    }

    fn next_skill_start(&self, from: usize) -> Option<usize> {
        let i = self.scan.skill_starts.partition_point(|&s| s < from);
        self.scan.skill_starts.get(i).copied()
    }

    /// Parses the rest of a skill after its header; returns the skill and where parsing goes on.
    fn skill(&mut self, head: Pair<'s, Rule>, base: usize) -> (Option<ast::Skill>, usize) {
        let n = self.src.len();
        let head_end = span(&head, base).end;
        // The name, then each part with the hand-over state that follows it, if any.
        let mut name = None;
        let mut parts: Vec<Word> = Vec::new();
        let mut until: Vec<Option<Word>> = Vec::new();
        for x in head.into_inner() {
            match x.as_rule() {
                Rule::ident if name.is_none() => name = Some(word(&x, base)),
                Rule::ident => {
                    parts.push(word(&x, base));
                    until.push(None);
                }
                Rule::handover => {
                    if let (Some(slot), Some(state)) = (until.last_mut(), x.into_inner().find(|i| i.as_rule() == Rule::ident)) {
                        *slot = Some(word(&state, base));
                    }
                }
                _ => {}
            }
        }
        let Some(name) = name else {
            return (None, head_end);
        };
        let composite = self.src[base..head_end].contains('=');
        let q = self.skip(head_end, n);
        let mut skill = ast::Skill { name, parts, until, composite, items: Vec::new(), span: Span::new(base, head_end) };
        if composite && self.word_at(q) == "until" {
            // `A until` without a state: the head stopped before `until`.
            let (found, location) = self.found_at(self.skip(q + "until".len(), n), n);
            let next = self.next_skill_start(q + 1).unwrap_or(n);
            self.errors.push(ParseError::UnexpectedToken {
                found,
                expected: "a state name".to_string(),
                hint: "`PART until STATE` names the state of PART at which the next part takes over; \
                       this skill was skipped"
                    .into(),
                location,
                item: Span::new(q, q + "until".len()),
            });
            return (None, next);
        }
        if self.bytes().get(q) != Some(&b'{') {
            if composite {
                return (Some(skill), head_end);
            }
            let (found, location) = self.found_at(q, n);
            self.errors.push(ParseError::UnexpectedToken {
                found,
                expected: "`{`".to_string(),
                hint: "a primitive skill has a body: `skill NAME { ... }`".into(),
                location,
                item: skill.span,
            });
            return (Some(skill), head_end);
        }
        let (close, next) = self.block_limit(q);
        skill.span = Span::new(base, next);
        // Fast path: a well-formed skill parses in one go. Only a skill with an error is
        // walked item by item, which is what finds and reports every bad item.
        if let Some(items) = self.fast.then(|| self.whole_skill(base, close)).flatten() {
            skill.items = items;
            return (Some(skill), next);
        }
        skill.items = self.body(q + 1, close);
        (Some(skill), next)
    }

    /// The items of the skill declared at `base` whose body closes at `close`, when the whole
    /// declaration parses without error.
    fn whole_skill(&mut self, base: usize, close: usize) -> Option<Vec<ast::Item>> {
        if close >= self.src.len() || self.bytes().get(close) != Some(&b'}') {
            return None;
        }
        let pair = match SkillParser::parse(Rule::skill_decl, self.fast_src.get(base..close + 1)?) {
            Ok(mut pairs) => pairs.next()?,
            Err(_) => return None,
        };
        if base + pair.as_span().end() != close + 1 {
            return None;
        }
        let mut items = Vec::new();
        for x in pair.into_inner() {
            match x.as_rule() {
                Rule::skill_head => {}
                Rule::trajectory => {
                    let span = self::span(&x, base);
                    let nodes = x.into_inner().filter(|n| n.as_rule() == Rule::node_decl).map(|n| self.node_decl(n, base)).collect();
                    items.push(ast::Item::Trajectory { nodes, span });
                }
                Rule::r1_rule => {
                    let span = self::span(&x, base);
                    let mut node = None;
                    let mut sides = Vec::new();
                    for y in x.into_inner() {
                        match y.as_rule() {
                            Rule::map_head => node = y.into_inner().find(|i| i.as_rule() == Rule::ident).map(|i| word(&i, base)),
                            Rule::r1_side => sides.push(self.map_side(y, base)),
                            _ => {}
                        }
                    }
                    items.push(ast::Item::Map(ast::MapRule { node: node?, sides, span }));
                }
                Rule::net => {
                    let span = self::span(&x, base);
                    let net_items = x.into_inner().filter(|n| n.as_rule() != Rule::net_head).filter_map(|n| self.net_item(n, base)).collect();
                    items.push(ast::Item::Net { items: net_items, span });
                }
                _ => items.extend(self.body_item(x, base)),
            }
        }
        Some(items)
    }

}
