//! pest pairs to AST nodes with spans shifted to the file: body items, trajectory nodes,
//! map sides and net items, and the small helpers they share.

#[allow(clippy::wildcard_imports)]
use super::*;

impl<'s> Driver<'s> {
    pub(super) fn body_item(&mut self, pair: Pair<'s, Rule>, base: usize) -> Option<ast::Item> {
        let span = span(&pair, base);
        Some(match pair.as_rule() {
            Rule::category => ast::Item::Category(first_word(pair, base, Rule::word)?),
            Rule::description => {
                let s = pair.into_inner().find(|x| x.as_rule() == Rule::string)?;
                ast::Item::Description(string_lit(&s, base))
            }
            Rule::activities => ast::Item::Activities {
                names: pair.into_inner().filter(|x| x.as_rule() == Rule::ident).map(|x| word(&x, base)).collect(),
                span,
            },
            Rule::requires => {
                let mut tools = None;
                let mut sensors = None;
                for x in pair.into_inner() {
                    let list = || -> Vec<Word> {
                        x.clone()
                            .into_inner()
                            .filter(|l| l.as_rule() == Rule::ident_list)
                            .flat_map(|l| l.into_inner())
                            .filter(|i| i.as_rule() == Rule::ident)
                            .map(|i| word(&i, base))
                            .collect()
                    };
                    match x.as_rule() {
                        Rule::tools => tools.get_or_insert_with(Vec::new).extend(list()),
                        Rule::sensors => sensors.get_or_insert_with(Vec::new).extend(list()),
                        _ => {}
                    }
                }
                ast::Item::Requires { tools, sensors, span }
            }
            Rule::param_decl => {
                let mut name = None;
                let mut ty = None;
                let mut default = None;
                let mut label = None;
                for x in pair.into_inner() {
                    match x.as_rule() {
                        Rule::qualified => name = Some(word(&x, base)),
                        Rule::param_type => ty = Some(word(&x, base)),
                        Rule::quantity => default = Some(quantity(x, base)),
                        Rule::string => label = Some(string_lit(&x, base)),
                        _ => {}
                    }
                }
                ast::Item::Param(ast::ParamDecl { name: name?, ty, default, label, span })
            }
            Rule::input_mask => ast::Item::Input {
                items: pair
                    .into_inner()
                    .filter(|x| x.as_rule() == Rule::input_item)
                    .filter_map(|x| {
                        let inner = x.into_inner().next()?;
                        Some(match inner.as_rule() {
                            Rule::target_ref => {
                                let s = self::span(&inner, base);
                                ast::InputItem::Target { k: target_k(inner)?.0, span: s }
                            }
                            _ => ast::InputItem::Param(word(&inner, base)),
                        })
                    })
                    .collect(),
                span,
            },
            Rule::lint => {
                let mut inner = pair.into_inner();
                let level = match inner.next()?.as_rule() {
                    Rule::k_deny => ast::LintLevel::Deny,
                    _ => ast::LintLevel::Allow,
                };
                let codes = inner.filter(|x| x.as_rule() == Rule::lint_code).map(|x| word(&x, base)).collect();
                ast::Item::Lint { level, codes, span, file_level: false }
            }
            Rule::r2_rule => {
                let mut name = None;
                let mut body = None;
                for x in pair.into_inner() {
                    match x.as_rule() {
                        Rule::qualified => name = Some(word(&x, base)),
                        Rule::r2_source => body = Some(ast::RuleBody::Controls(r2_source(x, base)?)),
                        Rule::condition => body = Some(ast::RuleBody::Condition(condition(x, base)?)),
                        _ => {}
                    }
                }
                ast::Item::Rule(ast::RuleDecl { name: name?, body: body?, span })
            }
            _ => return None,
        })
    }

    pub(super) fn node_decl(&mut self, pair: Pair<'s, Rule>, base: usize) -> ast::NodeDecl {
        let span = span(&pair, base);
        let mut name = None;
        let mut interpolation = None;
        let mut types = Vec::new();
        for x in pair.into_inner() {
            match x.as_rule() {
                Rule::ident => name = Some(word(&x, base)),
                Rule::interpolation => interpolation = Some(word(&x, base)),
                Rule::node_types => {
                    let s = self::span(&x, base);
                    let mut dims = Vec::new();
                    let mut node_type = None;
                    for y in x.into_inner() {
                        match y.as_rule() {
                            Rule::dim_list => dims = dim_list(y, base),
                            Rule::node_type => node_type = Some(word(&y, base)),
                            _ => {}
                        }
                    }
                    if let Some(node_type) = node_type {
                        types.push(ast::NodeTypes { dims, node_type, span: s });
                    }
                }
                _ => {}
            }
        }
        let name = name.unwrap_or(Word { text: String::new(), span });
        ast::NodeDecl { name, interpolation, types, span }
    }

    pub(super) fn map_side(&mut self, pair: Pair<'s, Rule>, base: usize) -> ast::MapSide {
        let span = span(&pair, base);
        let mut side = Word { text: String::new(), span };
        let mut source = None;
        let mut with = Vec::new();
        let mut tolerance = Vec::new();
        for x in pair.into_inner() {
            match x.as_rule() {
                Rule::side => side = word(&x, base),
                Rule::r1_source => {
                    let s = self::span(&x, base);
                    let mut inner = x.into_inner();
                    if let Some(first) = inner.next() {
                        source = match first.as_rule() {
                            Rule::target_ref => {
                                let (k, k_span) = target_k(first).map_or((0.0, s), |(k, ks)| (k, shift(ks, base)));
                                let offset = inner
                                    .next()
                                    .map(|o| o.into_inner().filter(|b| b.as_rule() == Rule::assign_block).flat_map(|b| assigns(b, base)).collect())
                                    .unwrap_or_default();
                                Some(ast::Source::Target { k, k_span, offset, span: s })
                            }
                            _ => Some(ast::Source::NodeState(node_state_ref(&first, base))),
                        };
                    }
                }
                Rule::with_block => with.extend(x.into_inner().filter(|b| b.as_rule() == Rule::assign_block).flat_map(|b| assigns(b, base))),
                Rule::tolerance_block => tolerance.extend(x.into_inner().filter(|b| b.as_rule() == Rule::assign_block).flat_map(|b| assigns(b, base))),
                _ => {}
            }
        }
        let source = source.unwrap_or(ast::Source::Target { k: 0.0, k_span: span, offset: Vec::new(), span });
        ast::MapSide { side, source, with, tolerance, span }
    }

    pub(super) fn net_item(&mut self, pair: Pair<'s, Rule>, base: usize) -> Option<ast::NetItem> {
        let span = span(&pair, base);
        match pair.as_rule() {
            Rule::state_decl => {
                let mut kind = None;
                let mut name = None;
                let mut command = None;
                let mut attrs = Vec::new();
                let flat = pair.into_inner().flat_map(|x| {
                    if x.as_rule() == Rule::state_head {
                        x.into_inner().collect::<Vec<_>>()
                    } else {
                        vec![x]
                    }
                });
                for x in flat {
                    match x.as_rule() {
                        Rule::state_kind => kind = Some(word(&x, base)),
                        Rule::ident => name = Some(word(&x, base)),
                        Rule::command => command = Some(word(&x, base)),
                        Rule::unproductive => attrs.push(ast::StateAttr::Unproductive(self::span(&x, base))),
                        Rule::interrupt_mark => attrs.push(ast::StateAttr::Interrupt(self::span(&x, base))),
                        Rule::unit_attr => attrs.push(ast::StateAttr::On(first_word(x, base, Rule::ident)?)),
                        Rule::supervises => attrs.push(ast::StateAttr::Supervises(first_word(x, base, Rule::qualified)?)),
                        Rule::spiral_attr => {
                            let sp = self::span(&x, base);
                            let mut args = Vec::new();
                            for a in x.into_inner().filter(|a| a.as_rule() == Rule::spiral_arg) {
                                let mut it = a.into_inner();
                                let (Some(n), Some(v)) = (it.next(), it.next()) else { continue };
                                if let Some(v) = value(v, base) {
                                    args.push((word(&n, base), v));
                                }
                            }
                            attrs.push(ast::StateAttr::Spiral(ast::SpiralBlock { args, span: sp }));
                        }
                        Rule::controls => {
                            let src = x.into_inner().find(|y| y.as_rule() == Rule::r2_source)?;
                            attrs.push(ast::StateAttr::Controls(r2_source(src, base)?));
                        }
                        _ => {}
                    }
                }
                Some(ast::NetItem::State(ast::StateDecl { kind: kind?, name: name?, command, attrs, span }))
            }
            Rule::transition => {
                let mut label = None;
                let mut kind = None;
                let mut ends = Vec::new();
                let mut guard = None;
                let mut max = None;
                let mut priority = None;
                for x in pair.into_inner() {
                    match x.as_rule() {
                        Rule::label => label = Some(word(&x, base)),
                        Rule::transition_kind => kind = Some(word(&x, base)),
                        Rule::qualified => ends.push(word(&x, base)),
                        Rule::when_clause => {
                            let mut conds = Vec::new();
                            for g in x.into_inner() {
                                match g.as_rule() {
                                    Rule::tool_finished => guard = Some(ast::Guard::ToolFinished(self::span(&g, base))),
                                    Rule::motion_finished => guard = Some(ast::Guard::MotionFinished(self::span(&g, base))),
                                    Rule::condition => conds.extend(condition(g, base)),
                                    _ => {}
                                }
                            }
                            if guard.is_none() {
                                guard = Some(ast::Guard::Conditions(conds));
                            }
                        }
                        Rule::retry_bound => {
                            let s = self::span(&x, base);
                            let v = x.into_inner().find(|y| y.as_rule() == Rule::value)?;
                            max = Some((value(v, base)?, s));
                        }
                        Rule::priority => {
                            let s = self::span(&x, base);
                            let n = x.into_inner().find(|y| y.as_rule() == Rule::number)?;
                            priority = Some((n.as_str().parse::<f64>().ok()?, s));
                        }
                        _ => {}
                    }
                }
                let mut ends = ends.into_iter();
                let from = ends.next()?;
                let to = ends.next()?;
                Some(ast::NetItem::Transition(ast::Transition { label, kind, from, to, guard, max, priority, span }))
            }
            _ => None,
        }
    }
}

pub(super) fn shift(s: Span, base: usize) -> Span {
    Span::new(s.start + base, s.end + base)
}

/// The span of a pair without the whitespace and comments pest includes after a trailing
/// optional or repeated element.
pub(super) fn span(p: &Pair<'_, Rule>, base: usize) -> Span {
    Span::new(base + p.as_span().start(), base + pair_end(p))
}

/// The end of a pair's content (relative to the parsed input). Follows the chain of last
/// children, whose depth is bounded by the grammar (no rule is recursive).
pub(super) fn pair_end(p: &Pair<'_, Rule>) -> usize {
    let s = p.as_span();
    // A string is one token: `//` or `/*` inside it is text, not a comment.
    if matches!(p.as_rule(), Rule::string | Rule::string_body) {
        return s.end();
    }
    // Atomic rules skip nothing, so their span is their content; these never hold `/`
    // (which the scan below could take for a comment), unlike a unit (`mm/s`).
    if matches!(
        p.as_rule(),
        Rule::ident
            | Rule::word
            | Rule::qualified
            | Rule::number
            | Rule::side
            | Rule::ref_node
            | Rule::node_state_ref
            | Rule::state_kind
            | Rule::transition_kind
            | Rule::quantifier
            | Rule::operator
            | Rule::unproductive
    ) {
        return s.end();
    }
    let from = p.clone().into_inner().next_back().map_or(s.start(), |l| pair_end(&l));
    s.start() + content_end(p.as_str(), from.saturating_sub(s.start()))
}

/// The end of the last character of `text` that is not whitespace or a comment, looking
/// from `from` on (everything before `from` counts as content).
pub(super) fn content_end(text: &str, from: usize) -> usize {
    let b = text.as_bytes();
    let mut end = from.min(b.len());
    let mut i = end;
    while i < b.len() {
        match b[i] {
            b' ' | b'\t' | b'\r' | b'\n' => i += 1,
            b'/' if b.get(i + 1) == Some(&b'/') => {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            }
            b'/' if b.get(i + 1) == Some(&b'*') => {
                i = text[i + 2..].find("*/").map_or(b.len(), |k| i + 2 + k + 2);
            }
            0xEF if b.get(i + 1) == Some(&0xBB) && b.get(i + 2) == Some(&0xBF) => i += 3,
            _ => {
                // A literal token (punctuation): content.
                i += text[i..].chars().next().map_or(1, char::len_utf8);
                end = i;
            }
        }
    }
    end
}

pub(super) fn word(p: &Pair<'_, Rule>, base: usize) -> Word {
    Word { text: p.as_str().to_string(), span: span(p, base) }
}

pub(super) fn first_word(p: Pair<'_, Rule>, base: usize, rule: Rule) -> Option<Word> {
    p.into_inner().find(|x| x.as_rule() == rule).map(|x| word(&x, base))
}

pub(super) fn string_lit(p: &Pair<'_, Rule>, base: usize) -> ast::StringLit {
    let raw = p.as_str();
    let body = raw.strip_prefix('"').and_then(|s| s.strip_suffix('"')).unwrap_or(raw);
    let mut value = String::with_capacity(body.len());
    let mut chars = body.chars();
    while let Some(c) = chars.next() {
        if c == '\\' {
            match chars.next() {
                Some('n') => value.push('\n'),
                Some('t') => value.push('\t'),
                Some(other) => value.push(other),
                None => {}
            }
        } else {
            value.push(c);
        }
    }
    ast::StringLit { value, span: span(p, base) }
}

pub(super) fn quantity(p: Pair<'_, Rule>, base: usize) -> ast::QuantityLit {
    let s = span(&p, base);
    let mut value = 0.0;
    let mut unit = None;
    for x in p.into_inner() {
        match x.as_rule() {
            Rule::number => value = x.as_str().parse::<f64>().unwrap_or(f64::NAN),
            Rule::unit => unit = Some(word(&x, base)),
            _ => {}
        }
    }
    ast::QuantityLit { value, unit, span: s }
}

pub(super) fn value(p: Pair<'_, Rule>, base: usize) -> Option<ast::Value> {
    let x = p.into_inner().next()?;
    Some(match x.as_rule() {
        Rule::quantity => ast::Value::Literal(quantity(x, base)),
        _ => ast::Value::Name(word(&x, base)),
    })
}

/// `k` of `target(k)` and the span of the number (relative to the pair's input).
pub(super) fn target_k(p: Pair<'_, Rule>) -> Option<(f64, Span)> {
    let n = p.into_inner().find(|x| x.as_rule() == Rule::number)?;
    Some((n.as_str().parse::<f64>().ok()?, Span::from(n.as_span())))
}

pub(super) fn dim_list(p: Pair<'_, Rule>, base: usize) -> Vec<Word> {
    p.into_inner().filter(|x| x.as_rule() == Rule::dim).map(|x| word(&x, base)).collect()
}

pub(super) fn assigns(block: Pair<'_, Rule>, base: usize) -> Vec<ast::Assign> {
    block
        .into_inner()
        .filter(|a| a.as_rule() == Rule::assign)
        .filter_map(|a| {
            let s = span(&a, base);
            let mut dims = Vec::new();
            let mut val = None;
            for x in a.into_inner() {
                match x.as_rule() {
                    Rule::dim_list => dims = dim_list(x, base),
                    Rule::value => val = value(x, base),
                    _ => {}
                }
            }
            Some(ast::Assign { dims, value: val?, span: s })
        })
        .collect()
}

pub(super) fn node_state_ref(p: &Pair<'_, Rule>, base: usize) -> ast::NodeStateRef {
    let s = span(p, base);
    let text = p.as_str();
    // The grammar guarantees at least one dot.
    let (node, side) = text.rsplit_once('.').unwrap_or((text, ""));
    let node_end = s.start + node.len();
    ast::NodeStateRef {
        node: Word { text: node.to_string(), span: Span::new(s.start, node_end) },
        side: Word { text: side.to_string(), span: Span::new(node_end + 1, s.end) },
        span: s,
    }
}

pub(super) fn select_items(p: Pair<'_, Rule>, base: usize) -> Vec<ast::SelectItem> {
    p.into_inner()
        .filter(|x| matches!(x.as_rule(), Rule::select_item | Rule::select_item_bare))
        .filter_map(|x| {
            let s = span(&x, base);
            let mut negated = false;
            let mut name = None;
            let mut mode = None;
            for y in x.into_inner() {
                match y.as_rule() {
                    Rule::negation => negated = true,
                    Rule::select_word => name = Some(word(&y, base)),
                    Rule::control_mode => mode = Some(word(&y, base)),
                    _ => {}
                }
            }
            Some(ast::SelectItem { negated, name: name?, mode, span: s })
        })
        .collect()
}

pub(super) fn r2_source(p: Pair<'_, Rule>, base: usize) -> Option<ast::R21Source> {
    let s = span(&p, base);
    let mut at = None;
    let mut select = Vec::new();
    let mut select_span = s;
    for x in p.into_inner() {
        match x.as_rule() {
            Rule::node_state_ref => at = Some(node_state_ref(&x, base)),
            Rule::dim_select => {
                select_span = span(&x, base);
                select = select_items(x, base);
            }
            _ => {}
        }
    }
    Some(ast::R21Source { at: at?, select, select_span, span: s })
}

pub(super) fn condition(p: Pair<'_, Rule>, base: usize) -> Option<ast::Condition> {
    let s = span(&p, base);
    let mut any = false;
    let mut select = Vec::new();
    let mut select_span = s;
    let mut op = None;
    let mut at = None;
    for x in p.into_inner() {
        match x.as_rule() {
            Rule::quantifier => any = x.as_str() == "any",
            Rule::cond_dims => {
                select_span = span(&x, base);
                select = select_items(x, base);
            }
            Rule::operator => op = Some(word(&x, base)),
            Rule::node_state_ref => at = Some(node_state_ref(&x, base)),
            _ => {}
        }
    }
    Some(ast::Condition { any, select, select_span, op: op?, at: at?, span: s })
}
