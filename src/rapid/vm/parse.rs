//! RAPID module text to [`ast::Module`], with the reference interpreter's own grammar
//! (grammar/rapid.pest), never the emitter's model.
//!
//! The driver checks the size, runs the nesting pre-scan ([`scan::nesting`]), parses the
//! `MODULE` head, then the module items (a run of up to 64 data declarations, a routine,
//! `ENDMODULE`) from where the last ones ended, and builds their AST ([`build`]) before the
//! next parse. Pest's token queue so holds one routine, not the module; nothing recurses
//! deeper than the nesting limit; positions come from a line index, each in O(log n) (or a
//! few steps from the previous one). Parse time is linear in the text
//! (`tests/fuzz_regressions.rs` holds it to that). Pest reads the text as
//! [`scan::for_grammar`] gives it; messages quote the text itself.
//!
//! The first problem ends the parse: the interpreter refuses a module that does not parse,
//! so a list of errors would buy nothing. A failed parse is explained from where pest
//! stopped: RAPID constructs outside the subset are named there ("unsupported: GOTO"),
//! anything else is a syntax error saying what was expected.

mod build;
pub mod error;
mod scan;
#[cfg(test)]
mod tests;

use std::collections::BTreeSet;

use pest::error::{ErrorVariant, InputLocation};
use pest::iterators::Pair;
use pest::Parser as _;

use crate::rapid::vm::ast;
use crate::span::Span;

pub use error::{ErrorKind, ParseError, EXPLANATIONS};
pub use scan::Positions;

/// The pest parser generated from grammar/rapid.pest.
#[derive(pest_derive::Parser)]
#[grammar = "../grammar/rapid.pest"]
pub struct RapidParser;

/// Longest module text read, in bytes (128 MiB).
pub const MAX_SIZE: usize = 128 << 20;
/// Deepest nesting of brackets, blocks and prefix-operator runs (see [`scan::nesting`]).
pub const MAX_NESTING: usize = 64;
/// Deepest expression tree, in operators, calls, aggregates, components and indices.
pub const MAX_EXPR_DEPTH: usize = 256;

/// The parser's resource bounds (docs/limits.md); [`parse_module`] uses the defaults.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Longest text, in bytes; longer texts are refused before parsing.
    pub max_size: usize,
    /// Deepest nesting of brackets, blocks (`IF ... THEN`, `FOR`, `WHILE`, `TEST`) and runs of
    /// prefix operators together; bounds the parser's recursion.
    pub max_nesting: usize,
    /// Deepest expression tree; bounds the recursion of whatever walks the AST (a left-deep
    /// `a + b + c ...` nests no bracket but one node per operator).
    pub max_expr_depth: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits { max_size: MAX_SIZE, max_nesting: MAX_NESTING, max_expr_depth: MAX_EXPR_DEPTH }
    }
}

/// Parses one module text with the default [`Limits`].
pub fn parse_module(text: &str) -> Result<ast::Module, ParseError> {
    parse_module_with(text, Limits::default())
}

/// Parses one module text within `limits`.
pub fn parse_module_with(text: &str, limits: Limits) -> Result<ast::Module, ParseError> {
    if text.len() > limits.max_size {
        return Err(ParseError {
            kind: ErrorKind::TooLarge,
            message: format!("the module text is {} bytes; at most {} are read", text.len(), limits.max_size),
            help: "split the program into smaller modules".to_string(),
            pos: ast::Pos { line: 1, col: 1 },
            span: Span::new(0, 0),
            label: "this module".to_string(),
        });
    }
    let positions = Positions::new(text);
    let grammar = scan::for_grammar(text);
    let driver = Driver { text, grammar: &grammar, positions: &positions, limits };
    if let Some(deep) = scan::nesting(text, limits.max_nesting) {
        return Err(driver.error(
            ErrorKind::TooDeep,
            Span::new(deep.at, deep.at + deep.len),
            format!("nested deeper than {} levels", limits.max_nesting),
            "brackets, IF/FOR/WHILE/TEST blocks and runs of prefix operators nest at most this deep together; move inner parts into a routine or a variable",
            "one level too many",
        ));
    }
    driver.module()
}

/// One parse: the text, as the grammar reads it ([`scan::for_grammar`]), its line index,
/// the limits.
struct Driver<'a> {
    text: &'a str,
    grammar: &'a str,
    positions: &'a Positions,
    limits: Limits,
}

impl<'a> Driver<'a> {
    fn module(&self) -> Result<ast::Module, ParseError> {
        let head = self.parse(Rule::module_head, 0)?;
        let b = self.builder(0);
        let mut inner = head.clone().into_inner().filter(|p| p.as_rule() != Rule::kw_module);
        let name = inner.next().map(|p| b.ident(&p)).unwrap_or_else(|| ast::Ident::new("", ast::Pos::default()));
        let attributes = inner
            .next()
            .map(|attrs| attrs.into_inner().map(|a| a.as_str().to_ascii_lowercase()).collect())
            .unwrap_or_default();
        let mut module = ast::Module { name, attributes, data: Vec::new(), routines: Vec::new() };
        let mut at = head.as_span().end();
        loop {
            // A run of data declarations comes in one parse; where `module_items` fails,
            // `module_item` (the same first item) explains why.
            let src = self.grammar.get(at..).unwrap_or("");
            let items = match RapidParser::parse(Rule::module_items, src) {
                Ok(items) => items,
                Err(_) => return Err(self.parse(Rule::module_item, at).err().unwrap_or_else(|| self.syntax(at, BTreeSet::new()))),
            };
            let b = self.builder(at);
            let mut end = at;
            for item in items {
                match item.as_rule() {
                    Rule::module_end => return Ok(module),
                    Rule::data_decl => module.data.push(b.data_decl(item.clone(), false)?),
                    _ => module.routines.push(b.routine(item.clone())?),
                }
                end = at + item.as_span().end();
            }
            // Every item holds at least its keyword, so this always moves on.
            at = end.max(at + 1);
        }
    }

    fn builder(&self, base: usize) -> build::Builder<'a> {
        build::Builder { base, text: self.text, positions: self.positions, limits: self.limits, line: std::cell::Cell::new(0) }
    }

    /// Parses `rule` on the text from `base`: its first pair (offsets relative to `base`).
    fn parse(&self, rule: Rule, base: usize) -> Result<Pair<'a, Rule>, ParseError> {
        let src = self.grammar.get(base..).unwrap_or("");
        match RapidParser::parse(rule, src) {
            Ok(mut pairs) => pairs.next().ok_or_else(|| self.syntax(base, BTreeSet::new())),
            Err(e) => Err(self.explain(rule, base, &e)),
        }
    }

    fn error(&self, kind: ErrorKind, span: Span, message: String, help: &str, label: &str) -> ParseError {
        ParseError { kind, message, help: help.to_string(), pos: self.positions.pos(span.start), span, label: label.to_string() }
    }

    /// The diagnostic for a failed parse of `rule` from `base`.
    fn explain(&self, rule: Rule, base: usize, e: &pest::error::Error<Rule>) -> ParseError {
        let epos = base
            + match e.location {
                InputLocation::Pos(p) => p,
                InputLocation::Span((s, _)) => s,
            };
        let positives = match &e.variant {
            ErrorVariant::ParsingError { positives, .. } => positives.clone(),
            // Pest's own stack guard: the pre-scan should have stopped this text first.
            ErrorVariant::CustomError { message } => {
                return self.error(
                    ErrorKind::TooDeep,
                    Span::new(epos, epos),
                    format!("nested too deep for the parser ({message})"),
                    "nest brackets and blocks less deeply",
                    "here",
                )
            }
        };
        if let Some(u) = self.unsupported(epos) {
            return u;
        }
        let mut expected: BTreeSet<&'static str> = positives.iter().filter_map(|r| describe(*r)).collect();
        // After an operand one rule tries both `.name` and `{index}`.
        if positives.contains(&Rule::postfix) {
            expected.insert("`{`");
        }
        // Pest names the rules that failed; with error detail it also knows the furthest
        // literal it tried (`;`, `:=`, `)`), which is often the better answer.
        let (apos, tokens) = self.literal_attempts(rule, base);
        if apos > epos && !tokens.is_empty() {
            if let Some(u) = self.unsupported(apos) {
                return u;
            }
            return self.syntax(apos, tokens);
        }
        if apos == epos {
            expected.extend(tokens);
        }
        self.syntax(epos, expected)
    }

    /// Re-parses with pest's error detail on: the position of the furthest literal token
    /// tried and the punctuation expected there.
    fn literal_attempts(&self, rule: Rule, base: usize) -> (usize, BTreeSet<&'static str>) {
        let src = self.grammar.get(base..).unwrap_or("");
        // A poisoned lock only means another parse panicked; the flag is still usable.
        let _guard = crate::parse::DETAIL.lock().unwrap_or_else(|e| e.into_inner());
        pest::set_error_detail(true);
        let result = RapidParser::parse(rule, src);
        pest::set_error_detail(false);
        let Some(attempts) = result.err().and_then(|e| e.parse_attempts()) else { return (0, BTreeSet::new()) };
        let tokens = attempts.expected_tokens().iter().filter_map(|t| PUNCT.iter().copied().find(|p| p[1..p.len() - 1] == t.to_string())).collect();
        (base + attempts.max_position, tokens)
    }

    /// A syntax error at `at`: what was expected there and what was found.
    fn syntax(&self, at: usize, mut expected: BTreeSet<&'static str>) -> ParseError {
        // Postfix forms fit after nearly any operand; they only add noise beside the real
        // alternatives.
        if expected.iter().any(|e| !NOISE.contains(e)) {
            expected.retain(|e| !NOISE.contains(e));
        }
        // Where a statement may stand, a name is the start of one.
        if expected.contains("a statement") {
            expected.remove("a name");
        }
        let (found, span) = self.found(at);
        let list = join(&expected);
        let word = self.text.get(span.start..span.end).unwrap_or("");
        let closes = span.is_empty() || (word.len() > 3 && word.get(..3).is_some_and(|p| p.eq_ignore_ascii_case("END")) && is_reserved(word));
        let help = if expected.contains("a name") && is_reserved(word) {
            format!("`{word}` is a reserved word of RAPID and cannot be used as a name")
        } else if let Some(end) = expected.iter().filter(|_| closes).find_map(|e| BLOCK_ENDS.iter().find(|(k, _)| k == e)) {
            format!("{} (a block left open before this point?)", end.1)
        } else {
            "the reference interpreter reads the RAPID subset that skillc emits (grammar/rapid.pest)".to_string()
        };
        self.error(ErrorKind::Syntax, span, format!("expected {list}, found {found}"), &help, &format!("expected {list}"))
    }

    /// What stands at `at`, for "found ...", and its span.
    fn found(&self, at: usize) -> (String, Span) {
        let rest = self.text.get(at..).unwrap_or("");
        let word_len = rest.bytes().take_while(|b| b.is_ascii_alphanumeric() || *b == b'_').count();
        if word_len > 0 {
            let word = &rest[..word_len.min(40)];
            return (format!("`{word}`"), Span::new(at, at + word_len));
        }
        match rest.chars().next() {
            None => ("end of file".to_string(), Span::new(at, at)),
            Some('\n' | '\r') => ("end of line".to_string(), Span::new(at, at)),
            Some(c) => (format!("`{}`", c.escape_debug()), Span::new(at, at + c.len_utf8())),
        }
    }

    /// RAPID outside the subset, named where the parse stopped at `at`.
    fn unsupported(&self, at: usize) -> Option<ParseError> {
        let b = self.text.as_bytes();
        let rest = self.text.get(at..)?;
        let word_len = rest.bytes().take_while(|b| b.is_ascii_alphanumeric() || *b == b'_').count();
        let word = &rest[..word_len];
        let named = |what: &str, start: usize, len: usize| {
            Some(self.error(
                ErrorKind::Unsupported,
                Span::new(start, start + len),
                format!("unsupported: {what}"),
                "the reference interpreter implements the RAPID that skillc emits; this construct is refused rather than skipped",
                "not in the subset",
            ))
        };
        if let Some((_, what)) = UNSUPPORTED_WORDS.iter().find(|(k, _)| word.eq_ignore_ascii_case(k)) {
            return named(what, at, word_len);
        }
        if rest.starts_with("%%%") {
            return named("RW5 file header (`%%%`)", at, 3);
        }
        if rest.starts_with('%') {
            return named("late binding (`%\"name\"%`)", at, 1);
        }
        if rest.starts_with('?') {
            return named("conditional argument (`\\Name?parameter`)", at, 1);
        }
        if rest.starts_with('"') {
            return self.bad_string(at);
        }
        // `name:` first on its line: a label (`CASE x:` has a keyword first).
        if rest.starts_with(':') && !rest.starts_with(":=") {
            let before = self.text.get(..at)?.trim_end_matches([' ', '\t']);
            let name_len = before.bytes().rev().take_while(|b| b.is_ascii_alphanumeric() || *b == b'_').count();
            let start = before.len() - name_len;
            let line_start = before[..start].trim_end_matches([' ', '\t']);
            let first_on_line = line_start.is_empty() || line_start.ends_with('\n');
            let name = &before[start..];
            if name_len > 0 && first_on_line && b.get(start).is_some_and(u8::is_ascii_alphabetic) && !is_reserved(name) {
                return named("label (GOTO targets)", start, name_len);
            }
        }
        None
    }

    /// A string literal at `at` that does not parse: unterminated, or a bad escape.
    fn bad_string(&self, at: usize) -> Option<ParseError> {
        let b = self.text.as_bytes();
        let mut i = at + 1;
        loop {
            match b.get(i) {
                None | Some(b'\n' | b'\r') => {
                    return Some(self.error(
                        ErrorKind::Syntax,
                        Span::new(at, i),
                        "unterminated string".to_string(),
                        "close the string with `\"` on the same line; write `\"\"` for a quote inside it",
                        "this string is never closed",
                    ))
                }
                Some(b'"') if b.get(i + 1) == Some(&b'"') => i += 2,
                Some(b'"') => return None,
                Some(b'\\') if b.get(i + 1) == Some(&b'\\') => i += 2,
                Some(b'\\') if b.get(i + 1).is_some_and(u8::is_ascii_hexdigit) && b.get(i + 2).is_some_and(u8::is_ascii_hexdigit) => i += 3,
                Some(b'\\') => {
                    return Some(self.error(
                        ErrorKind::Syntax,
                        Span::new(i, i + 1),
                        "invalid escape in a string".to_string(),
                        "a backslash in a string is written `\\\\`; `\\hh` is the character with hex code hh",
                        "a lone backslash",
                    ))
                }
                Some(_) => i += 1,
            }
        }
    }
}

/// RAPID words that start constructs outside the subset.
const UNSUPPORTED_WORDS: &[(&str, &str)] = &[
    ("GOTO", "GOTO"),
    ("CONNECT", "CONNECT (interrupt connection)"),
    ("WITH", "CONNECT ... WITH (interrupt connection)"),
    ("UNDO", "UNDO handler"),
    ("BACKWARD", "BACKWARD handler"),
    ("RECORD", "RECORD declaration"),
    ("ENDRECORD", "RECORD declaration"),
    ("ALIAS", "ALIAS declaration"),
];

/// Punctuation worth naming in "expected" lists, as it is shown.
const PUNCT: &[&str] = &["`;`", "`,`", "`:=`", "`:`", "`(`", "`)`", "`[`", "`]`", "`{`", "`}`", "`|`", "`\\`", "`\"`"];

/// Descriptions dropped when anything else is expected too.
const NOISE: &[&str] = &["`.`", "`{`", "`(`", "an operator", "an optional argument `\\Name`"];

/// "Expected" entries that close a block, and what to say about them.
const BLOCK_ENDS: &[(&str, &str)] = &[
    ("`ENDIF`", "an `IF ... THEN` block ends with `ENDIF`"),
    ("`ENDFOR`", "a `FOR` loop ends with `ENDFOR`"),
    ("`ENDWHILE`", "a `WHILE` loop ends with `ENDWHILE`"),
    ("`ENDTEST`", "a `TEST` ends with `ENDTEST`"),
    ("`ENDPROC`", "a `PROC` ends with `ENDPROC`"),
    ("`ENDFUNC`", "a `FUNC` ends with `ENDFUNC`"),
    ("`ENDTRAP`", "a `TRAP` ends with `ENDTRAP`"),
    ("`ENDMODULE`", "a module ends with `ENDMODULE`"),
];

/// True for a reserved word of the RAPID kernel (in any case).
pub fn is_reserved(word: &str) -> bool {
    crate::rapid::ident::RESERVED.iter().any(|r| r.eq_ignore_ascii_case(word))
}

fn join(set: &BTreeSet<&'static str>) -> String {
    // Names and words first, punctuation after, each group in a fixed order.
    let mut v: Vec<&str> = set.iter().copied().collect();
    v.sort_by_key(|s| (s.starts_with('`'), s.to_string()));
    match v.as_slice() {
        [] => "something else".to_string(),
        [one] => one.to_string(),
        [rest @ .., last] => format!("{} or {last}", rest.join(", ")),
    }
}

/// A reader's name for what a rule matches (`postfix` is also a `{`, see [`Driver::explain`]).
fn describe(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::EOI => "end of file",
        Rule::ident | Rule::named => "a name",
        Rule::kw_module | Rule::module_head => "`MODULE`",
        Rule::module_end | Rule::kw_endmodule => "`ENDMODULE`",
        Rule::module_attrs => "`(`",
        Rule::module_attr => "a module attribute (`SYSMODULE`, `NOVIEW`, `NOSTEPIN`, `VIEWONLY`, `READONLY`)",
        Rule::data_decl | Rule::kw_local | Rule::kw_const | Rule::kw_var | Rule::kw_pers | Rule::task_pers | Rule::kw_task => "a data declaration",
        Rule::proc_decl | Rule::func_decl | Rule::trap_decl | Rule::kw_proc | Rule::kw_func | Rule::kw_trap => "a routine",
        Rule::params | Rule::req_param | Rule::opt_params | Rule::param => "a parameter",
        Rule::param_mode => "`VAR`, `PERS` or `INOUT`",
        Rule::array_param => "`{*}`",
        Rule::kw_inout => "`INOUT`",
        Rule::kw_endproc => "`ENDPROC`",
        Rule::kw_endfunc => "`ENDFUNC`",
        Rule::kw_endtrap => "`ENDTRAP`",
        Rule::error_handler | Rule::kw_error => "`ERROR`",
        Rule::error_numbers => "`(`",
        Rule::if_stmt | Rule::for_stmt | Rule::while_stmt | Rule::test_stmt | Rule::return_stmt | Rule::raise_stmt => "a statement",
        Rule::retry_stmt | Rule::trynext_stmt | Rule::exit_stmt | Rule::name_stmt | Rule::block => "a statement",
        // The keywords that start a statement.
        Rule::kw_if | Rule::kw_for | Rule::kw_while | Rule::kw_test | Rule::kw_return | Rule::kw_raise => "a statement",
        Rule::kw_retry | Rule::kw_trynext | Rule::kw_exit | Rule::stmt_keyword | Rule::simple_keyword => "a statement",
        Rule::then_block | Rule::kw_then => "`THEN`",
        Rule::elseif_part | Rule::kw_elseif => "`ELSEIF`",
        Rule::else_part | Rule::kw_else => "`ELSE`",
        Rule::kw_endif => "`ENDIF`",
        Rule::kw_from => "`FROM`",
        Rule::kw_to => "`TO`",
        Rule::for_step | Rule::kw_step => "`STEP`",
        Rule::kw_do => "`DO`",
        Rule::kw_endfor => "`ENDFOR`",
        Rule::kw_endwhile => "`ENDWHILE`",
        Rule::case_arm | Rule::kw_case => "`CASE`",
        Rule::default_arm | Rule::kw_default => "`DEFAULT`",
        Rule::kw_endtest => "`ENDTEST`",
        Rule::assign_tail => "`:=`",
        Rule::call_tail => "an argument",
        Rule::opt_arg => "an optional argument `\\Name`",
        Rule::expr | Rule::init | Rule::dims => "an expression",
        Rule::prefix_op | Rule::paren | Rule::aggregate | Rule::num | Rule::string => "an expression",
        Rule::kw_true | Rule::kw_false => "an expression",
        Rule::str_inner => "a string",
        Rule::infix_op => "an operator",
        Rule::component => "`.`",
        Rule::index => "`{`",
        Rule::postfix => "`.`",
        Rule::call_args => "`(`",
        _ => return None,
    })
}
