//! Where the blocks of a skill end (their `}` by the pre-scan, or where a missing one
//! would have been), and the items of a block parsed one by one with recovery.

#[allow(clippy::wildcard_imports)]
use super::*;

impl<'s> Driver<'s> {
    /// The `}` closing the block opened at `open`, and the offset after the block. A block
    /// without its `}` ends where the next skill starts (or at the end of the file).
    pub(super) fn block_limit(&mut self, open: usize) -> (usize, usize) {
        let n = self.src.len();
        let next_skill = self.next_skill_start(open + 1);
        match self.scan.close_of.get(&open) {
            Some(&c) if next_skill.is_none_or(|s| c < s) => (c, c + 1),
            _ => {
                let until = next_skill.unwrap_or(n);
                let what = if until == n { "the end of the file".to_string() } else { "the next `skill`".to_string() };
                let (inner, closer) = self.misclosed_inner(open, until).unzip();
                self.errors.push(ParseError::UnclosedBrace { until: what, location: Span::new(open, open + 1), inner, closer });
                (until, until)
            }
        }
    }

    /// For a block opened at `open` and never closed: the first block nested in it (before
    /// `until`) whose `}` is indented less than the line that opened it. That `}` was
    /// written for an outer block, so the nested block is the one missing its own `}`.
    /// Looked for in the first few unclosed blocks only (it scans every brace).
    pub(super) fn misclosed_inner(&mut self, open: usize, until: usize) -> Option<(Span, Span)> {
        if self.misclosed_searches >= 8 {
            return None;
        }
        self.misclosed_searches += 1;
        let indent = |at: usize| {
            let start = self.src.get(..at).and_then(|t| t.rfind('\n')).map_or(0, |i| i + 1);
            self.src.get(start..at).map_or(0, |l| l.len() - l.trim_start_matches([' ', '\t']).len())
        };
        self.scan
            .close_of
            .iter()
            .filter(|(&o, &c)| o > open && o < until && c < until.max(self.src.len()) && indent(c) < indent(o))
            .min_by_key(|(&o, _)| o)
            .map(|(&o, &c)| (Span::new(o, o + 1), Span::new(c, c + 1)))
    }

    /// The `}` of a nested block, which must lie within `limit`.
    pub(super) fn inner_block_limit(&mut self, open: usize, limit: usize) -> (usize, usize) {
        match self.scan.close_of.get(&open) {
            Some(&c) if c < limit => (c, c + 1),
            _ => {
                self.errors.push(ParseError::UnclosedBrace {
                    until: "the end of the enclosing block".to_string(),
                    location: Span::new(open, open + 1),
                    inner: None,
                    closer: None,
                });
                (limit, limit)
            }
        }
    }

    /// Walks the items of a block `src[start..limit]`; `item` builds one item from its pair
    /// (or, for items that open blocks, takes over and returns where it ended).
    pub(super) fn items<T>(
        &mut self,
        block: Block,
        start: usize,
        limit: usize,
        mut opener: impl FnMut(&mut Self, &'s str, usize, usize) -> Option<(Option<T>, usize)>,
        mut build: impl FnMut(&mut Self, Pair<'s, Rule>, usize) -> Option<T>,
    ) -> Vec<T> {
        let mut out: Vec<T> = Vec::new();
        // Start and end of the last item that parsed, and whether it is the last in `out`.
        let mut last: Option<(usize, usize, bool)> = None;
        let mut p = self.skip(start, limit);
        while p < limit {
            let w = self.word_at(p);
            if let Some((item, end)) = opener(self, w, p, limit) {
                let pushed = item.is_some();
                out.extend(item);
                last = Some((p, end, pushed));
                p = self.skip(end.max(p + 1), limit);
                continue;
            }
            match self.try_rule(block.item_rule(), p, limit) {
                Ok(pair) => {
                    let end = span(&pair, p).end;
                    let item = build(self, pair, p);
                    let pushed = item.is_some();
                    out.extend(item);
                    last = Some((p, end, pushed));
                    p = self.skip(end.max(p + 1), limit);
                }
                Err(_) => {
                    let end = self.bad_region_end(p, limit);
                    // Junk after an item on the same line: the item itself is wrong (`param x
                    // force = 1 N`), so report it as a whole.
                    if let Some((ls, le, pushed)) = last {
                        if !self.src[le..p].contains('\n') {
                            if pushed {
                                out.pop();
                            }
                            let fail = self.explain(block.line_rule(), ls, end);
                            self.unexpected(fail, Span::new(ls, end), limit, block);
                            last = None;
                            p = self.skip(end, limit);
                            continue;
                        }
                    }
                    let kws = block.keywords();
                    let word = self.word_at(p);
                    let next_is_name = self.src[p + word.len()..end].trim_start().starts_with(|c: char| c.is_ascii_alphabetic() || c == '{');
                    let near = crate::suggest::closest(word, kws.iter().copied()).is_some();
                    if !word.is_empty() && !kws.is_empty() && !kws.contains(&word) && (next_is_name || near) {
                        let hint = crate::suggest::suggestion(word, kws, "");
                        self.errors.push(ParseError::UnknownKeyword {
                            word: word.to_string(),
                            block: block.name(),
                            hint,
                            location: Span::new(p, p + word.len()),
                        });
                    } else {
                        let fail = self.explain(block.line_rule(), p, end);
                        self.unexpected(fail, Span::new(p, end), limit, block);
                    }
                    last = None;
                    p = self.skip(end, limit);
                }
            }
        }
        out
    }

    pub(super) fn body(&mut self, start: usize, limit: usize) -> Vec<ast::Item> {
        self.items(
            Block::Body,
            start,
            limit,
            |d, w, p, limit| match w {
                "trajectory" => Some(d.trajectory(p, limit)),
                "map" => Some(d.map(p, limit)),
                "net" => Some(d.net(p, limit)),
                _ => None,
            },
            |d, pair, base| d.body_item(pair, base),
        )
    }

    /// Parses a block head (`trajectory`, `map NAME`, `net`) and finds its `{`. On failure
    /// reports it and returns where to resume.
    pub(super) fn block_head(&mut self, rule: Rule, p: usize, limit: usize) -> Result<(Pair<'s, Rule>, usize), usize> {
        match self.try_rule(rule, p, limit) {
            Ok(pair) => {
                let end = span(&pair, p).end;
                let q = self.skip(end, limit);
                if self.bytes().get(q) == Some(&b'{') && q < limit {
                    Ok((pair, q))
                } else {
                    let (found, location) = self.found_at(q, limit);
                    self.errors.push(ParseError::UnexpectedToken {
                        found,
                        expected: "`{`".to_string(),
                        hint: format!("`{}` opens a block: `{} {{ ... }}`", self.word_at(p), self.src[p..end].trim()).into(),
                        location,
                        item: Span::new(p, end),
                    });
                    Err(self.bad_region_end(p, limit))
                }
            }
            Err(()) => {
                let end = self.bad_region_end(p, limit);
                let fail = self.explain(rule, p, limit);
                self.unexpected(fail, Span::new(p, end), limit, Block::Body);
                Err(end)
            }
        }
    }

    pub(super) fn trajectory(&mut self, p: usize, limit: usize) -> (Option<ast::Item>, usize) {
        let q = match self.block_head(Rule::trajectory_head, p, limit) {
            Ok((_, q)) => q,
            Err(end) => return (None, end),
        };
        let (close, next) = self.inner_block_limit(q, limit);
        let nodes = self.items(Block::Trajectory, q + 1, close, |_, _, _, _| None, |d, pair, base| Some(d.node_decl(pair, base)));
        (Some(ast::Item::Trajectory { nodes, span: Span::new(p, next) }), next)
    }

    pub(super) fn map(&mut self, p: usize, limit: usize) -> (Option<ast::Item>, usize) {
        let (head, q) = match self.block_head(Rule::map_head, p, limit) {
            Ok(x) => x,
            Err(end) => return (None, end),
        };
        let Some(node) = head.into_inner().find(|x| x.as_rule() == Rule::ident).map(|x| word(&x, p)) else {
            return (None, q + 1);
        };
        let (close, next) = self.inner_block_limit(q, limit);
        let sides = self.items(Block::Map, q + 1, close, |_, _, _, _| None, |d, pair, base| Some(d.map_side(pair, base)));
        (Some(ast::Item::Map(ast::MapRule { node, sides, span: Span::new(p, next) })), next)
    }

    pub(super) fn net(&mut self, p: usize, limit: usize) -> (Option<ast::Item>, usize) {
        let q = match self.block_head(Rule::net_head, p, limit) {
            Ok((_, q)) => q,
            Err(end) => return (None, end),
        };
        let (close, next) = self.inner_block_limit(q, limit);
        let items = self.items(Block::Net, q + 1, close, |_, _, _, _| None, |d, pair, base| d.net_item(pair, base));
        (Some(ast::Item::Net { items, span: Span::new(p, next) }), next)
    }

}
