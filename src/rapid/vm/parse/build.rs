//! Pest pairs of one module item to AST nodes. The grammar fixes the shape of every pair,
//! so a child that is not where the grammar puts it is a bug reported as a syntax error,
//! never a panic. Keyword pairs are only there for error messages and are skipped.
//!
//! Expressions arrive as flat operand-operator sequences and get RAPID's precedence by
//! precedence climbing ([`Builder::climb`], as pest's Pratt parser would, without its table
//! look-ups). Each built expression carries its tree depth, checked against
//! [`Limits::max_expr_depth`] as it grows, so no tree deeper than the limit is ever made
//! (dropping or walking one would recurse once per level).

use std::cell::Cell;
use std::iter::Peekable;

use pest::iterators::{Pair, Pairs};

use super::{ErrorKind, Limits, ParseError, Positions, Rule};
use crate::rapid::vm::ast::*;
use crate::span::Span;

/// Builds the AST of one item parsed from byte `base` of the text.
pub(super) struct Builder<'a> {
    /// Where the item's text starts: pair offsets are relative to it.
    pub base: usize,
    /// The module text (pairs hold the grammar's copy, which differs in strings and comments).
    pub text: &'a str,
    /// The text's line index.
    pub positions: &'a Positions,
    /// The depth bound of expressions.
    pub limits: Limits,
    /// The line of the last position looked up ([`Positions::pos_near`]).
    pub line: Cell<usize>,
}

type R<T> = Result<T, ParseError>;

/// An expression being built: its tree depth, and whether it is a comparison not in
/// parentheses (RAPID comparisons do not chain: `a < b < c` is an error).
struct Built {
    expr: Expr,
    depth: usize,
    bare_comparison: bool,
}

/// Keyword pairs, kept by the grammar for its error messages only.
fn is_keyword(r: Rule) -> bool {
    matches!(
        r,
        Rule::kw_local
            | Rule::kw_proc
            | Rule::kw_endproc
            | Rule::kw_func
            | Rule::kw_endfunc
            | Rule::kw_trap
            | Rule::kw_endtrap
            | Rule::kw_error
            | Rule::kw_if
            | Rule::kw_then
            | Rule::kw_elseif
            | Rule::kw_else
            | Rule::kw_endif
            | Rule::kw_for
            | Rule::kw_from
            | Rule::kw_to
            | Rule::kw_step
            | Rule::kw_do
            | Rule::kw_endfor
            | Rule::kw_while
            | Rule::kw_endwhile
            | Rule::kw_test
            | Rule::kw_case
            | Rule::kw_default
            | Rule::kw_endtest
            | Rule::kw_return
            | Rule::kw_raise
            | Rule::kw_retry
            | Rule::kw_trynext
            | Rule::kw_exit
    )
}

/// The children of `p` without keyword pairs.
fn parts<'i>(p: Pair<'i, Rule>) -> impl Iterator<Item = Pair<'i, Rule>> {
    p.into_inner().filter(|c| !is_keyword(c.as_rule()))
}

impl Builder<'_> {
    fn offset(&self, p: &Pair<'_, Rule>) -> usize {
        self.base + p.as_span().start()
    }

    fn span(&self, p: &Pair<'_, Rule>) -> Span {
        Span::new(self.base + p.as_span().start(), self.base + p.as_span().end())
    }

    /// Position of the first byte of `p`.
    pub fn pos(&self, p: &Pair<'_, Rule>) -> Pos {
        self.positions.pos_near(self.offset(p), &self.line)
    }

    /// A name pair as an [`Ident`].
    pub fn ident(&self, p: &Pair<'_, Rule>) -> Ident {
        Ident::new(p.as_str(), self.pos(p))
    }

    fn error(&self, kind: ErrorKind, p: &Pair<'_, Rule>, message: String, help: &str) -> ParseError {
        let span = self.span(p);
        ParseError { kind, message, help: help.to_string(), pos: self.positions.pos(span.start), span, label: "here".to_string() }
    }

    /// A child the grammar guarantees was not there: a grammar/builder mismatch.
    fn missing(&self, p: &Pair<'_, Rule>, what: &str) -> ParseError {
        self.error(ErrorKind::Syntax, p, format!("internal: {what} missing in {:?}", p.as_rule()), "this is a bug in skillc's RAPID parser")
    }

    fn next<'i>(&self, it: &mut impl Iterator<Item = Pair<'i, Rule>>, parent: &Pair<'_, Rule>, what: &str) -> R<Pair<'i, Rule>> {
        it.next().ok_or_else(|| self.missing(parent, what))
    }

    // ------------------------------------------------------------ declarations

    /// A data declaration; `in_routine` refuses what routine data cannot be.
    pub fn data_decl(&self, p: Pair<'_, Rule>, in_routine: bool) -> R<DataDecl> {
        let mut local = false;
        let mut storage = None;
        let mut idents = Vec::new();
        let mut dims = Vec::new();
        let mut init = None;
        for c in p.clone().into_inner() {
            match c.as_rule() {
                Rule::kw_local if in_routine => {
                    return Err(self.error(ErrorKind::Syntax, &c, "routine data cannot be LOCAL".to_string(), "LOCAL is for module data and routines; routine data is local to its routine already"))
                }
                Rule::kw_local => local = true,
                Rule::kw_const => storage = Some((Storage::Const, self.pos(&c))),
                Rule::kw_var => storage = Some((Storage::Var, self.pos(&c))),
                Rule::kw_pers | Rule::task_pers if in_routine => {
                    return Err(self.error(ErrorKind::Syntax, &c, "routine data cannot be persistent".to_string(), "declare PERS data at module level; routine data is VAR or CONST"))
                }
                Rule::kw_pers => storage = Some((Storage::Pers, self.pos(&c))),
                Rule::task_pers => storage = Some((Storage::TaskPers, self.pos(&c))),
                Rule::ident => idents.push(self.ident(&c)),
                Rule::dims => dims = c.into_inner().map(|e| self.expr(e)).collect::<R<_>>()?,
                Rule::init => init = Some(self.expr(self.next(&mut c.clone().into_inner(), &c, "value")?)?),
                _ => {}
            }
        }
        let (storage, pos) = storage.ok_or_else(|| self.missing(&p, "storage class"))?;
        let mut idents = idents.into_iter();
        let ty = idents.next().ok_or_else(|| self.missing(&p, "type"))?;
        let name = idents.next().ok_or_else(|| self.missing(&p, "name"))?;
        Ok(DataDecl { storage, local, ty, name, dims, init, pos })
    }

    /// A PROC, FUNC or TRAP.
    pub fn routine(&self, p: Pair<'_, Rule>) -> R<Routine> {
        let rule = p.as_rule();
        let mut local = false;
        let mut pos = None;
        let mut idents = Vec::new();
        let mut params = Vec::new();
        let mut locals = Vec::new();
        let mut body = Vec::new();
        let mut error = None;
        let mut error_numbers = Vec::new();
        let mut end_line = 0;
        for c in p.clone().into_inner() {
            match c.as_rule() {
                Rule::kw_local => local = true,
                Rule::kw_proc | Rule::kw_func | Rule::kw_trap => pos = Some(self.pos(&c)),
                Rule::kw_endproc | Rule::kw_endfunc | Rule::kw_endtrap => end_line = self.pos(&c).line,
                Rule::ident => idents.push(self.ident(&c)),
                Rule::params => params = self.params(c)?,
                Rule::data_decl => locals.push(self.data_decl(c, true)?),
                Rule::block => body = self.block(c)?,
                Rule::error_handler => {
                    for h in parts(c) {
                        match h.as_rule() {
                            Rule::error_numbers => error_numbers = h.into_inner().map(|e| self.expr(e)).collect::<R<_>>()?,
                            _ => error = Some(self.block(h)?),
                        }
                    }
                }
                _ => {}
            }
        }
        let pos = pos.ok_or_else(|| self.missing(&p, "routine keyword"))?;
        let mut idents = idents.into_iter();
        let kind = match rule {
            Rule::proc_decl => RoutineKind::Proc,
            Rule::func_decl => RoutineKind::Func(idents.next().ok_or_else(|| self.missing(&p, "type"))?),
            _ => RoutineKind::Trap,
        };
        let name = idents.next().ok_or_else(|| self.missing(&p, "name"))?;
        Ok(Routine { kind, local, name, params, locals, body, error, error_numbers, pos, end_line })
    }

    fn params(&self, p: Pair<'_, Rule>) -> R<Vec<ParamGroup>> {
        p.into_inner()
            .map(|g| {
                let optional = g.as_rule() == Rule::opt_params;
                let alternatives = g.into_inner().map(|a| self.param(a)).collect::<R<_>>()?;
                Ok(ParamGroup { optional, alternatives })
            })
            .collect()
    }

    fn param(&self, p: Pair<'_, Rule>) -> R<Param> {
        let mut mode = ParamMode::In;
        let mut idents = Vec::new();
        let mut array = false;
        for c in p.clone().into_inner() {
            match c.as_rule() {
                Rule::param_mode => {
                    mode = match c.into_inner().next().map(|k| k.as_rule()) {
                        Some(Rule::kw_var) => ParamMode::Var,
                        Some(Rule::kw_pers) => ParamMode::Pers,
                        _ => ParamMode::InOut,
                    }
                }
                Rule::ident => idents.push(self.ident(&c)),
                Rule::array_param => array = true,
                _ => {}
            }
        }
        let mut idents = idents.into_iter();
        let ty = idents.next().ok_or_else(|| self.missing(&p, "type"))?;
        let name = idents.next().ok_or_else(|| self.missing(&p, "name"))?;
        Ok(Param { mode, ty, name, array })
    }

    // ------------------------------------------------------------ statements

    fn block(&self, p: Pair<'_, Rule>) -> R<Vec<Stmt>> {
        let pairs = p.into_inner();
        let mut stmts = Vec::with_capacity(pairs.len());
        for s in pairs {
            stmts.push(self.stmt(s)?);
        }
        Ok(stmts)
    }

    fn stmt(&self, p: Pair<'_, Rule>) -> R<Stmt> {
        let pos = self.pos(&p);
        let kind = match p.as_rule() {
            Rule::if_stmt => self.if_stmt(p)?,
            Rule::for_stmt => {
                let mut it = parts(p.clone());
                let var = self.ident(&self.next(&mut it, &p, "loop variable")?);
                let from = self.expr(self.next(&mut it, &p, "start")?)?;
                let to = self.expr(self.next(&mut it, &p, "end")?)?;
                let mut rest = self.next(&mut it, &p, "body")?;
                let mut step = None;
                if rest.as_rule() == Rule::for_step {
                    step = Some(self.expr(self.next(&mut parts(rest.clone()), &rest, "step")?)?);
                    rest = self.next(&mut it, &p, "body")?;
                }
                StmtKind::For { var, from, to, step, body: self.block(rest)? }
            }
            Rule::while_stmt => {
                let mut it = parts(p.clone());
                let cond = self.expr(self.next(&mut it, &p, "condition")?)?;
                StmtKind::While { cond, body: self.block(self.next(&mut it, &p, "body")?)? }
            }
            Rule::test_stmt => {
                let mut it = parts(p.clone());
                let subject = self.expr(self.next(&mut it, &p, "subject")?)?;
                let mut cases = Vec::new();
                let mut default = None;
                for arm in it {
                    let mut values = Vec::new();
                    let mut block = Vec::new();
                    let is_case = arm.as_rule() == Rule::case_arm;
                    for c in parts(arm) {
                        match c.as_rule() {
                            Rule::block => block = self.block(c)?,
                            _ => values.push(self.expr(c)?),
                        }
                    }
                    if is_case {
                        cases.push((values, block));
                    } else {
                        default = Some(block);
                    }
                }
                StmtKind::Test { subject, cases, default }
            }
            Rule::return_stmt => StmtKind::Return(parts(p).next().map(|e| self.expr(e)).transpose()?),
            Rule::raise_stmt => StmtKind::Raise(parts(p).next().map(|e| self.expr(e)).transpose()?),
            Rule::retry_stmt => StmtKind::Retry,
            Rule::trynext_stmt => StmtKind::TryNext,
            Rule::exit_stmt => StmtKind::Exit,
            Rule::name_stmt => self.name_stmt(p)?,
            _ => return Err(self.missing(&p, "statement")),
        };
        Ok(Stmt { kind, pos })
    }

    fn if_stmt(&self, p: Pair<'_, Rule>) -> R<StmtKind> {
        let mut it = parts(p.clone());
        let cond = self.expr(self.next(&mut it, &p, "condition")?)?;
        let rest = self.next(&mut it, &p, "THEN or a statement")?;
        if rest.as_rule() != Rule::then_block {
            // Compact IF: one branch of one statement.
            return Ok(StmtKind::If { branches: vec![(cond, vec![self.stmt(rest)?])], otherwise: None });
        }
        let mut it = parts(rest.clone());
        let mut branches = vec![(cond, self.block(self.next(&mut it, &rest, "block")?)?)];
        let mut otherwise = None;
        for part in it {
            match part.as_rule() {
                Rule::elseif_part => {
                    let mut e = parts(part.clone());
                    let c = self.expr(self.next(&mut e, &part, "condition")?)?;
                    branches.push((c, self.block(self.next(&mut e, &part, "block")?)?));
                }
                _ => otherwise = Some(self.block(self.next(&mut parts(part.clone()), &part, "block")?)?),
            }
        }
        Ok(StmtKind::If { branches, otherwise })
    }

    fn name_stmt(&self, p: Pair<'_, Rule>) -> R<StmtKind> {
        let mut it = p.clone().into_inner();
        let first = self.next(&mut it, &p, "name")?;
        let name = self.ident(&first);
        let tail = self.next(&mut it, &p, "assignment or arguments")?;
        if tail.as_rule() == Rule::call_tail {
            return Ok(StmtKind::Call { name, args: self.args(tail)? });
        }
        // The target: the name with its components and indices, then `:=` and the value.
        let pos = name.pos;
        let mut target = Built { expr: Expr { kind: ExprKind::Name(name), pos }, depth: 1, bare_comparison: false };
        let mut value = None;
        for c in tail.into_inner() {
            match c.as_rule() {
                Rule::expr => value = Some(self.expr(c)?),
                _ => target = self.postfix(target, c)?,
            }
        }
        let value = value.ok_or_else(|| self.missing(&p, "value"))?;
        Ok(StmtKind::Assign { target: target.expr, value })
    }

    /// The arguments among the children of `p` (a call tail or a call's parentheses).
    fn args(&self, p: Pair<'_, Rule>) -> R<Vec<Arg>> {
        self.built_args(p).map(|(args, _)| args)
    }

    /// Arguments, and the greatest depth of their values.
    fn built_args(&self, p: Pair<'_, Rule>) -> R<(Vec<Arg>, usize)> {
        let pairs = p.into_inner();
        let mut args = Vec::with_capacity(pairs.len());
        let mut depth = 0;
        for a in pairs {
            let pos = self.pos(&a);
            // A required argument is its expression (`req_arg` is silent).
            if a.as_rule() != Rule::opt_arg {
                let v = self.expr_built(a)?;
                depth = depth.max(v.depth);
                args.push(Arg { kind: ArgKind::Required(v.expr), pos });
                continue;
            }
            let mut it = a.clone().into_inner();
            let name = self.ident(&self.next(&mut it, &a, "name")?);
            let value = it.next().map(|e| self.expr_built(e)).transpose()?;
            depth = depth.max(value.as_ref().map_or(0, |v| v.depth));
            args.push(Arg { kind: ArgKind::Optional { name, value: value.map(|v| v.expr) }, pos });
        }
        Ok((args, depth))
    }

    // ------------------------------------------------------------ expressions

    /// An `expr` pair as an [`Expr`].
    pub fn expr(&self, p: Pair<'_, Rule>) -> R<Expr> {
        self.expr_built(p).map(|b| b.expr)
    }

    fn expr_built(&self, p: Pair<'_, Rule>) -> R<Built> {
        self.climb(&p, &mut p.clone().into_inner().peekable(), 0)
    }

    /// The operands and operators from `pairs` that bind tighter than `rbp` (precedence
    /// climbing): a prefix operator takes what binds tighter than itself, an infix
    /// operator what binds tighter than itself on its right (all are left-associative).
    fn climb(&self, parent: &Pair<'_, Rule>, pairs: &mut Peekable<Pairs<'_, Rule>>, rbp: u8) -> R<Built> {
        let first = self.next(pairs, parent, "operand")?;
        let mut lhs = if first.as_rule() == Rule::prefix_op {
            let (un, prec) = match first.as_str().as_bytes()[0] {
                b'-' => (UnOp::Neg, PREC_SIGN),
                b'+' => (UnOp::Plus, PREC_SIGN),
                _ => (UnOp::Not, PREC_NOT),
            };
            let rhs = self.climb(parent, pairs, prec - 1)?;
            let depth = self.deeper(&first, rhs.depth)?;
            Built { expr: Expr { kind: ExprKind::Unary(un, Box::new(rhs.expr)), pos: self.pos(&first) }, depth, bare_comparison: false }
        } else {
            self.primary(first)?
        };
        loop {
            let (op, prec) = match pairs.peek() {
                None => return Ok(lhs),
                Some(op) if op.as_rule() == Rule::infix_op => {
                    let bin = binop(op.as_str());
                    (Some(bin), infix_prec(bin))
                }
                Some(_) => (None, PREC_POSTFIX),
            };
            if rbp >= prec {
                return Ok(lhs);
            }
            let Some(pair) = pairs.next() else { return Ok(lhs) };
            let Some(bin) = op else {
                lhs = self.postfix(lhs, pair)?;
                continue;
            };
            let rhs = self.climb(parent, pairs, prec)?;
            let comparison = prec == PREC_COMPARE;
            if comparison && (lhs.bare_comparison || rhs.bare_comparison) {
                return Err(self.error(
                    ErrorKind::Syntax,
                    &pair,
                    "comparisons do not chain".to_string(),
                    "a comparison's operands are not comparisons; join them with AND, or put one in parentheses",
                ));
            }
            let depth = self.deeper(&pair, lhs.depth.max(rhs.depth))?;
            let pos = lhs.expr.pos;
            lhs = Built { expr: Expr { kind: ExprKind::Binary(bin, Box::new(lhs.expr), Box::new(rhs.expr)), pos }, depth, bare_comparison: comparison };
        }
    }

    /// One more level over `depth`, refused past the limit.
    fn deeper(&self, at: &Pair<'_, Rule>, depth: usize) -> R<usize> {
        self.deeper_at(self.span(at), depth)
    }

    /// [`Builder::deeper`], for the construct at `span`.
    fn deeper_at(&self, span: Span, depth: usize) -> R<usize> {
        let d = depth + 1;
        if d > self.limits.max_expr_depth {
            return Err(ParseError {
                kind: ErrorKind::TooDeep,
                message: format!("expression nested deeper than {} levels", self.limits.max_expr_depth),
                help: "split the expression with a variable for a part of it".to_string(),
                pos: self.positions.pos(span.start),
                span,
                label: "here".to_string(),
            });
        }
        Ok(d)
    }

    fn postfix(&self, lhs: Built, op: Pair<'_, Rule>) -> R<Built> {
        let pos = lhs.expr.pos;
        // An assignment target has `component` and `index`; an operand `postfix`, either.
        let component = match op.as_rule() {
            Rule::component => true,
            Rule::index => false,
            _ => op.as_str().starts_with('.'),
        };
        match component {
            true => {
                let field = self.ident(&self.next(&mut op.clone().into_inner(), &op, "component")?);
                let depth = self.deeper(&op, lhs.depth)?;
                Ok(Built { expr: Expr { kind: ExprKind::Component(Box::new(lhs.expr), field), pos }, depth, bare_comparison: false })
            }
            false => {
                let mut depth = lhs.depth;
                let mut indices = Vec::new();
                for e in op.clone().into_inner() {
                    let b = self.expr_built(e)?;
                    depth = depth.max(b.depth);
                    indices.push(b.expr);
                }
                let depth = self.deeper(&op, depth)?;
                Ok(Built { expr: Expr { kind: ExprKind::Index(Box::new(lhs.expr), indices), pos }, depth, bare_comparison: false })
            }
        }
    }

    fn primary(&self, p: Pair<'_, Rule>) -> R<Built> {
        let pos = self.pos(&p);
        let leaf = |kind| Ok(Built { expr: Expr { kind, pos }, depth: 1, bare_comparison: false });
        match p.as_rule() {
            Rule::paren => {
                // No node of its own: the inner expression, placed at the `(`.
                let mut inner = self.expr_built(self.next(&mut p.clone().into_inner(), &p, "expression")?)?;
                inner.expr.pos = pos;
                inner.bare_comparison = false;
                Ok(inner)
            }
            Rule::aggregate => {
                let mut depth = 0;
                let mut items = Vec::new();
                for e in p.clone().into_inner() {
                    let b = self.expr_built(e)?;
                    depth = depth.max(b.depth);
                    items.push(b.expr);
                }
                let depth = self.deeper(&p, depth)?;
                Ok(Built { expr: Expr { kind: ExprKind::Aggregate(items), pos }, depth, bare_comparison: false })
            }
            Rule::num => match p.as_str().parse::<f64>() {
                Ok(n) if n.is_finite() => leaf(ExprKind::Num(n)),
                _ => Err(self.error(ErrorKind::Syntax, &p, format!("number `{}` out of range", p.as_str()), "RAPID numbers are finite")),
            },
            Rule::string => {
                let inner = p.into_inner().next().map(|s| s.as_span());
                leaf(ExprKind::Str(unescape(inner.and_then(|s| self.text.get(self.base + s.start()..self.base + s.end())).unwrap_or(""))))
            }
            Rule::kw_true => leaf(ExprKind::Bool(true)),
            Rule::kw_false => leaf(ExprKind::Bool(false)),
            Rule::named => {
                let mut it = p.clone().into_inner();
                let name = self.ident(&self.next(&mut it, &p, "name")?);
                match it.next() {
                    None => leaf(ExprKind::Name(name)),
                    Some(call) => {
                        // The call ends at its `)`; the pair goes on over the blanks after it.
                        let span = Span::new(self.offset(&p), self.base + call.as_span().end());
                        let (args, depth) = self.built_args(call)?;
                        let depth = self.deeper_at(span, depth)?;
                        Ok(Built { expr: Expr { kind: ExprKind::Call { name, args }, pos }, depth, bare_comparison: false })
                    }
                }
            }
            _ => Err(self.missing(&p, "operand")),
        }
    }
}

// Binding powers, loosest first: OR XOR, AND, NOT, comparisons, + -, * / DIV MOD, unary
// - +, then components and indices.
const PREC_OR: u8 = 10;
const PREC_AND: u8 = 20;
const PREC_NOT: u8 = 30;
const PREC_COMPARE: u8 = 40;
const PREC_ADD: u8 = 50;
const PREC_MUL: u8 = 60;
const PREC_SIGN: u8 = 70;
const PREC_POSTFIX: u8 = 80;

/// The operator an `infix_op` pair spells.
fn binop(op: &str) -> BinOp {
    match op.as_bytes() {
        b"<=" => BinOp::Le,
        b"<>" => BinOp::Ne,
        b"<" => BinOp::Lt,
        b">=" => BinOp::Ge,
        b">" => BinOp::Gt,
        b"=" => BinOp::Eq,
        b"+" => BinOp::Add,
        b"-" => BinOp::Sub,
        b"*" => BinOp::Mul,
        b"/" => BinOp::Div,
        [b'o' | b'O', ..] => BinOp::Or,
        [b'x' | b'X', ..] => BinOp::Xor,
        [b'a' | b'A', ..] => BinOp::And,
        [b'd' | b'D', ..] => BinOp::IntDiv,
        _ => BinOp::Mod,
    }
}

fn infix_prec(op: BinOp) -> u8 {
    match op {
        BinOp::Or | BinOp::Xor => PREC_OR,
        BinOp::And => PREC_AND,
        BinOp::Lt | BinOp::Le | BinOp::Eq | BinOp::Ne | BinOp::Ge | BinOp::Gt => PREC_COMPARE,
        BinOp::Add | BinOp::Sub => PREC_ADD,
        BinOp::Mul | BinOp::Div | BinOp::IntDiv | BinOp::Mod => PREC_MUL,
    }
}

/// The characters of a string literal's inside (the grammar has checked its escapes):
/// `""` is `"`, `\\` is `\`, `\hh` the character with code hh (RAPID strings are ISO 8859-1,
/// whose codes are the first 256 of Unicode).
pub fn unescape(raw: &str) -> String {
    let mut out = String::with_capacity(raw.len());
    let mut chars = raw.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' => {
                chars.next_if_eq(&'"');
                out.push('"');
            }
            '\\' if chars.next_if_eq(&'\\').is_some() => out.push('\\'),
            '\\' => {
                let hex: String = chars.by_ref().take(2).collect();
                match u8::from_str_radix(&hex, 16) {
                    Ok(code) => out.push(char::from(code)),
                    Err(_) => {
                        out.push('\\');
                        out.push_str(&hex);
                    }
                }
            }
            c => out.push(c),
        }
    }
    out
}
