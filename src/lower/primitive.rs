//! Lowering a primitive skill: its parameters, trajectory nodes, maps (R1), inputs and
//! selections, conditions and the R2 rules.

#[allow(clippy::wildcard_imports)]
use super::*;

pub(super) fn lower_primitive(skill: &ast::Skill, file: &str) -> Lowered {
    let mut p = Prim {
        skill,
        errors: Vec::new(),
        params: Vec::new(),
        failed_params: Vec::new(),
        nodes: Vec::new(),
        states: Vec::new(),
        transitions: Vec::new(),
        r1: Vec::new(),
        r2_1: Vec::new(),
        r2_2: Vec::new(),
        index: Index::default(),
    };
    let m = meta_items(skill, &mut p.errors);
    for item in &skill.items {
        if let ast::Item::Param(d) = item {
            p.param(d);
        }
    }
    let mut trajectory: Option<(&Vec<ast::NodeDecl>, Span)> = None;
    let mut net: Option<(&Vec<ast::NetItem>, Span)> = None;
    for item in &skill.items {
        match item {
            ast::Item::Trajectory { nodes, span } => once(&mut trajectory, nodes, *span, "trajectory", &skill.name.text, &mut p.errors),
            ast::Item::Net { items, span } => once(&mut net, items, *span, "net", &skill.name.text, &mut p.errors),
            _ => {}
        }
    }
    if let Some((nodes, _)) = trajectory {
        for n in nodes {
            p.node(n);
        }
    }
    for item in &skill.items {
        if let ast::Item::Map(m) = item {
            p.map(m);
        }
    }
    if let Some((items, _)) = net {
        p.net(items);
    }
    for item in &skill.items {
        if let ast::Item::Rule(r) = item {
            p.rule(r);
        }
    }
    let input_mask = m.input.map(|(items, _)| p.input(items)).unwrap_or_default();
    let meta = Metadata {
        category: m.category.map(|(w, _)| spanned_word(w)),
        description: m.description.map(|(s, _)| Spanned { value: s.value.clone(), span: s.span }),
        activities: m.activities.map(|(a, _)| a.iter().map(spanned_word).collect()).unwrap_or_default(),
        tools: dedup(m.tools.unwrap_or_default().into_iter().map(spanned_word)),
        sensors: dedup(m.sensors.unwrap_or_default().into_iter().map(spanned_word)),
        lints: m.lints,
    };
    let template = SkillTemplate {
        name: skill.name.text.clone(),
        name_span: skill.name.span,
        span: skill.span,
        file: file.to_string(),
        meta,
        parts: vec![Part {
            skill: skill.name.text.clone(),
            action: 0,
            params: p.params,
            trajectory: p.nodes,
            r1: p.r1,
            net: NetTemplate { states: p.states, transitions: p.transitions },
            r2_1: p.r2_1,
            r2_2: p.r2_2,
        }],
        input_mask,
        composed_of: Vec::new(),
    };
    let mut errors = p.errors;
    // An unknown name is reported at its first use in the text (a net is lowered before
    // the `input` line that may mention the same name above it), the others as its labels.
    for e in &mut errors {
        if let LowerError::UnknownNode { location, also, .. }
        | LowerError::UnknownState { location, also, .. }
        | LowerError::UnknownParam { location, also, .. } = e
        {
            if let Some(first) = also.iter_mut().min_by_key(|s| s.start).filter(|s| s.start < location.start) {
                std::mem::swap(first, location);
            }
            also.sort_by_key(|s| s.start);
        }
    }
    Lowered { template: errors.is_empty().then_some(template), errors }
}

impl Prim<'_> {
    pub(super) fn param(&mut self, d: &ast::ParamDecl) {
        let before = self.errors.len();
        self.param_inner(d);
        if self.errors.len() > before && self.params.iter().all(|p| p.name != d.name.text) {
            self.failed_params.push(d.name.text.clone());
            self.index.failed_params.insert(d.name.text.clone());
        }
    }

    pub(super) fn param_inner(&mut self, d: &ast::ParamDecl) {
        let name = &d.name.text;
        if name.contains('.') {
            self.errors.push(LowerError::QualifiedInPrimitive {
                name: name.clone(),
                skill: self.skill.name.text.clone(),
                location: d.name.span,
            });
            return;
        }
        if let Some(first) = self.index.params.get(name).and_then(|&i| self.params.get(i)) {
            self.errors.push(LowerError::DuplicateParam { name: name.clone(), location: d.name.span, first: first.span });
            return;
        }
        let Some(ty) = &d.ty else {
            self.errors.push(LowerError::MissingParamType { name: name.clone(), location: d.name.span });
            return;
        };
        let Some(quantity) = Quantity::from_param_type(&ty.text) else {
            self.errors.push(LowerError::UnknownParamType {
                name: ty.text.clone(),
                hint: hint_for(&ty.text, PARAM_TYPES, ""),
                location: ty.span,
            });
            return;
        };
        let default = match &d.default {
            Some(q) => match typed_default(q, quantity, &mut self.errors) {
                Some(v) => Some(v),
                None => return,
            },
            None => None,
        };
        self.index.params.insert(name.clone(), self.params.len());
        self.params.push(Param {
            name: name.clone(),
            quantity,
            default,
            label: d.label.as_ref().map(|l| l.value.clone()),
            span: d.span,
            overridden: None,
        });
    }

    pub(super) fn node(&mut self, n: &ast::NodeDecl) {
        if let Some(first) = self.index.nodes.get(&n.name.text).and_then(|&i| self.nodes.get(i)) {
            self.errors.push(LowerError::DuplicateNode { name: n.name.text.clone(), location: n.name.span, first: first.name_span });
            return;
        }
        let interpolation = match &n.interpolation {
            None => Interpolation::Linear,
            Some(w) => lookup(INTERPOLATIONS, &w.text).unwrap_or_else(|| {
                self.errors.push(LowerError::UnknownInterpolation {
                    name: w.text.clone(),
                    hint: hint_for(&w.text, &names_of(INTERPOLATIONS), ""),
                    location: w.span,
                });
                Interpolation::Linear
            }),
        };
        let mut types = [NodeType::Unsupervised; crate::dims::NDIMS];
        let mut assigned: [Option<Span>; crate::dims::NDIMS] = [None; crate::dims::NDIMS];
        for entry in &n.types {
            let t = NodeType::from_name(&entry.node_type.text);
            if t.is_none() {
                self.errors.push(LowerError::UnknownNodeType {
                    name: entry.node_type.text.clone(),
                    hint: hint_for(&entry.node_type.text, NODE_TYPES, ""),
                    location: entry.node_type.span,
                });
            }
            for w in &entry.dims {
                let Some(set) = self.dims_of(w) else { continue };
                for d in set.iter() {
                    if let Some(first) = assigned[d.index()] {
                        self.errors.push(LowerError::DuplicateDim {
                            name: d.name().to_string(),
                            node: n.name.text.clone(),
                            location: w.span,
                            first,
                        });
                        continue;
                    }
                    assigned[d.index()] = Some(w.span);
                    if let Some(t) = t {
                        types[d.index()] = t;
                    }
                }
            }
        }
        self.index.nodes.insert(n.name.text.clone(), self.nodes.len());
        self.nodes.push(TemplateNode { name: n.name.text.clone(), interpolation, types, span: n.span, name_span: n.name.span });
    }

    /// The dims named by a dim or group word; reports an unknown one.
    pub(super) fn dims_of(&mut self, w: &ast::Word) -> Option<DimSet> {
        let set = DimSet::from_name(&w.text);
        if set.is_none() {
            self.errors.push(LowerError::UnknownDim { name: w.text.clone(), hint: hint_for(&w.text, DIM_WORDS, ""), location: w.span });
        }
        set
    }

    /// True if `w` names an unknown name already reported; then its span joins that report
    /// (up to [`error::MAX_ALSO`] of them). Otherwise notes that the error about to be
    /// pushed is the name's report.
    pub(super) fn seen_unknown(&mut self, kind: Unknown, w: &ast::Word) -> bool {
        let next = self.errors.len();
        match self.index.unknown.entry((kind, w.text.clone())) {
            std::collections::hash_map::Entry::Occupied(e) => {
                if let Some(
                    LowerError::UnknownNode { also, .. } | LowerError::UnknownState { also, .. } | LowerError::UnknownParam { also, .. },
                ) = self.errors.get_mut(*e.get())
                {
                    if also.len() < error::MAX_ALSO {
                        also.push(w.span);
                    }
                }
                true
            }
            std::collections::hash_map::Entry::Vacant(e) => {
                e.insert(next);
                false
            }
        }
    }

    pub(super) fn node_id(&mut self, w: &ast::Word) -> Option<usize> {
        let found = self.index.nodes.get(&w.text).copied();
        if found.is_none() && !self.seen_unknown(Unknown::Node, w) {
            let names: Vec<&str> = self.nodes.iter().map(|n| n.name.as_str()).collect();
            let hint = hint_for(&w.text, &names, "the skill declares no trajectory nodes");
            self.errors.push(LowerError::UnknownNode { name: w.text.clone(), hint, location: w.span, also: Vec::new() });
        }
        found
    }

    pub(super) fn state_id(&mut self, w: &ast::Word) -> Option<usize> {
        let found = self.index.states.get(&w.text).copied();
        if found.is_none() && !self.seen_unknown(Unknown::State, w) {
            let names: Vec<&str> = self.states.iter().map(|s| s.name.as_str()).collect();
            let hint = hint_for(&w.text, &names, "the net declares no states");
            self.errors.push(LowerError::UnknownState { name: w.text.clone(), hint, location: w.span, also: Vec::new() });
        }
        found
    }

    pub(super) fn param_id(&mut self, w: &ast::Word) -> Option<usize> {
        let found = self.index.params.get(&w.text).copied();
        if found.is_none() && !self.index.failed_params.contains(&w.text) && !self.seen_unknown(Unknown::Param, w) {
            let names: Vec<&str> = self.params.iter().map(|p| p.name.as_str()).chain(self.failed_params.iter().map(|s| s.as_str())).collect();
            let hint = hint_for(&w.text, &names, "the skill declares no parameters; write a literal with its unit");
            self.errors.push(LowerError::UnknownParam { name: w.text.clone(), hint, location: w.span, also: Vec::new() });
        }
        found
    }

    pub(super) fn side(&mut self, w: &ast::Word) -> Option<Side> {
        match w.text.as_str() {
            "initial" => Some(Side::Initial),
            "final" => Some(Side::Final),
            _ => {
                self.errors.push(LowerError::UnknownSide {
                    name: w.text.clone(),
                    hint: hint_for(&w.text, &["initial", "final"], ""),
                    location: w.span,
                });
                None
            }
        }
    }

    pub(super) fn value(&mut self, v: &ast::Value) -> Option<Value> {
        match v {
            ast::Value::Literal(q) => {
                let (value, quantity) = literal(q, &mut self.errors)?;
                Some(Value::Literal { value, quantity, span: q.span })
            }
            ast::Value::Name(w) => Some(Value::Param { param: self.param_id(w)?, span: w.span }),
        }
    }

    pub(super) fn assigns(&mut self, list: &[ast::Assign]) -> Vec<Assign> {
        let mut out = Vec::new();
        for a in list {
            let mut dims = DimSet::EMPTY;
            let mut ok = true;
            for w in &a.dims {
                match self.dims_of(w) {
                    Some(s) => dims = dims.union(s),
                    None => ok = false,
                }
            }
            let value = self.value(&a.value);
            if let (true, Some(value)) = (ok, value) {
                out.push(Assign { dims, value, span: a.span });
            }
        }
        out
    }

    pub(super) fn map(&mut self, m: &ast::MapRule) {
        let Some(node) = self.node_id(&m.node) else {
            // Still resolve the sides so their own errors show.
            for s in &m.sides {
                let _ = self.assigns(&s.with);
                let _ = self.assigns(&s.tolerance);
            }
            return;
        };
        let mut initial: Option<R1Side> = None;
        let mut final_: Option<R1Side> = None;
        for s in &m.sides {
            let Some(side) = self.side(&s.side) else { continue };
            let source = self.source(&s.source, node);
            let with = self.assigns(&s.with);
            let tolerance = self.assigns(&s.tolerance);
            let slot = match side {
                Side::Initial => &mut initial,
                Side::Final => &mut final_,
            };
            if let Some(first) = slot {
                self.errors.push(LowerError::DuplicateSide {
                    name: s.side.text.clone(),
                    node: m.node.text.clone(),
                    location: s.span,
                    first: first.span,
                });
                continue;
            }
            if let Some(source) = source {
                *slot = Some(R1Side { source, with, tolerance, span: s.span });
            }
        }
        self.r1.push(R1Rule { node, initial, final_, span: m.span });
    }

    pub(super) fn source(&mut self, s: &ast::Source, node: usize) -> Option<StateSource> {
        match s {
            ast::Source::Target { k, k_span, offset, span } => {
                let offset = self.assigns(offset);
                let k = self.target_k(*k, *k_span)?;
                Some(StateSource::Target { k, offset, span: *span })
            }
            ast::Source::NodeState(r) => {
                let side = self.side(&r.side)?;
                if r.node.text == "previous" {
                    if node == 0 {
                        self.errors.push(LowerError::NoPreviousNode { node: self.nodes[0].name.clone(), location: r.node.span });
                        return None;
                    }
                    return Some(match side {
                        Side::Final => StateSource::Previous { span: r.span },
                        Side::Initial => StateSource::Node { node: node - 1, side, span: r.span },
                    });
                }
                let other = self.node_id(&r.node)?;
                Some(StateSource::Node { node: other, side, span: r.span })
            }
        }
    }

    pub(super) fn target_k(&mut self, k: f64, span: Span) -> Option<u8> {
        if k.fract() == 0.0 && (1.0..=3.0).contains(&k) {
            Some(k as u8)
        } else {
            self.errors.push(LowerError::TargetOutOfRange { k: format!("{k}"), location: span });
            None
        }
    }

    pub(super) fn input(&mut self, items: &[ast::InputItem]) -> Vec<InputItem> {
        let mut out = Vec::new();
        for it in items {
            match it {
                ast::InputItem::Target { k, span } => {
                    if let Some(k) = self.target_k(*k, *span) {
                        out.push(InputItem::Target { k, span: *span });
                    }
                }
                ast::InputItem::Param(w) => {
                    if self.param_id(w).is_some() {
                        out.push(InputItem::Param { name: w.text.clone(), span: w.span });
                    }
                }
            }
        }
        out
    }

    /// Resolves a selection against `node` (None when the node did not resolve: node-type
    /// items then select nothing).
    pub(super) fn select(&mut self, items: &[ast::SelectItem], span: Span, node: Option<usize>, modes: bool) -> Option<(DimSelect, [ControlMode; crate::dims::NDIMS])> {
        let mut out_items = Vec::new();
        let mut dims = DimSet::EMPTY;
        let mut mode_of = [ControlMode::Unused; crate::dims::NDIMS];
        let mut ok = true;
        for it in items {
            let mode = match &it.mode {
                None => None,
                Some(w) => match lookup(CONTROL_MODES, &w.text) {
                    Some(m) => Some(m),
                    None => {
                        self.errors.push(LowerError::UnknownControlMode {
                            name: w.text.clone(),
                            hint: hint_for(&w.text, &names_of(CONTROL_MODES), ""),
                            location: w.span,
                        });
                        ok = false;
                        None
                    }
                },
            };
            let (set, item) = if let Some(s) = DimSet::from_name(&it.name.text) {
                let set = if it.negated { DimSet::ALL.minus(s) } else { s };
                (set, SelectItem::Dims { dims: s, negated: it.negated, mode, span: it.span })
            } else if let Some(t) = NodeType::from_name(&it.name.text) {
                let set = node
                    .and_then(|n| self.nodes.get(n))
                    .map_or(DimSet::EMPTY, |n| n.of_type_where(|x| (x == t) != it.negated));
                (set, SelectItem::OfType { node_type: t, negated: it.negated, mode, span: it.span })
            } else {
                let mut cands: Vec<&str> = DIM_WORDS.to_vec();
                cands.extend_from_slice(NODE_TYPES);
                self.errors.push(LowerError::UnknownDim {
                    name: it.name.text.clone(),
                    hint: hint_for(&it.name.text, &cands, ""),
                    location: it.name.span,
                });
                ok = false;
                continue;
            };
            if modes {
                for d in set.iter() {
                    mode_of[d.index()] = mode.unwrap_or(if d.is_pose() { ControlMode::Position } else { ControlMode::Force });
                }
            }
            dims = dims.union(set);
            out_items.push(item);
        }
        ok.then_some((DimSelect { items: out_items, dims, span }, mode_of))
    }

    pub(super) fn r21(&mut self, state: Option<usize>, src: &ast::R21Source, span: Span) {
        let node = self.node_id(&src.at.node);
        let side = self.side(&src.at.side);
        let sel = self.select(&src.select, src.select_span, node, true);
        if let (Some(state), Some(node), Some(side), Some((select, modes))) = (state, node, side, sel) {
            self.r2_1.push(R21Rule { state, node, side, select, modes, span });
        }
    }

    pub(super) fn condition(&mut self, c: &ast::Condition) -> Option<(usize, Side, ConditionTemplate)> {
        let node = self.node_id(&c.at.node);
        let side = self.side(&c.at.side);
        let sel = self.select(&c.select, c.select_span, node, false);
        let op = match c.op.text.as_str() {
            "<" => Op::Lt,
            "<=" => Op::Le,
            "=" => Op::Eq,
            "!=" => Op::Ne,
            ">=" => Op::Ge,
            ">" => Op::Gt,
            _ => return None,
        };
        let (node, side, (select, _)) = (node?, side?, sel?);
        let quantifier = if c.any { Quantifier::Any } else { Quantifier::All };
        Some((node, side, ConditionTemplate { quantifier, select, op, span: c.span }))
    }

    /// Groups conditions by the node side they compare with: one R2.2 rule per group.
    pub(super) fn r22(&mut self, transition: usize, conds: &[ast::Condition], span: Span) -> bool {
        let mut groups: Vec<R22Rule> = Vec::new();
        let mut ok = true;
        for c in conds {
            match self.condition(c) {
                Some((node, side, ct)) => match groups.iter_mut().find(|g| g.node == node && g.side == side) {
                    Some(g) => {
                        g.span = g.span.join(c.span);
                        g.conditions.push(ct);
                    }
                    None => groups.push(R22Rule { transition, node, side, conditions: vec![ct], span: if conds.len() == 1 { span } else { c.span } }),
                },
                None => ok = false,
            }
        }
        self.r2_2.extend(groups);
        ok
    }

}
