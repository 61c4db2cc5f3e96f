//! Lowering a primitive skill's motion net: its states, transitions and rules.

#[allow(clippy::wildcard_imports)]
use super::*;

impl Prim<'_> {
    pub(super) fn net(&mut self, items: &[ast::NetItem]) {
        // States first: transitions may name states declared after them.
        for it in items {
            if let ast::NetItem::State(s) = it {
                self.state(s);
            }
        }
        for it in items {
            if let ast::NetItem::State(s) = it {
                // Only the first declaration of a name was kept.
                let id = self.index.states.get(&s.name.text).copied().filter(|&i| self.states.get(i).is_some_and(|x| x.name_span == s.name.span));
                for a in &s.attrs {
                    if let ast::StateAttr::Controls(src) = a {
                        self.r21(id, src, src.span);
                    }
                }
            }
        }
        for it in items {
            if let ast::NetItem::Transition(t) = it {
                self.transition(t);
            }
        }
    }

    pub(super) fn state(&mut self, s: &ast::StateDecl) {
        // `ok release` (a transition without its `->`) reads as a declaration of `release`
        // with kind `ok`: when the kind is no kind but a state's name, say so instead of
        // reporting `release` declared twice.
        if lookup(STATE_KINDS, &s.kind.text).is_none() && self.index.states.contains_key(&s.kind.text) {
            self.errors.push(LowerError::MissingArrow {
                from: s.kind.text.clone(),
                to: s.name.text.clone(),
                location: s.span,
                between: Span::new(s.kind.span.end, s.name.span.start),
            });
            return;
        }
        if let Some(first) = self.index.states.get(&s.name.text).and_then(|&i| self.states.get(i)) {
            self.errors.push(LowerError::DuplicateState { name: s.name.text.clone(), location: s.name.span, first: first.name_span });
            return;
        }
        let kind = lookup(STATE_KINDS, &s.kind.text);
        if kind.is_none() {
            let hint = hint_for(&s.kind.text, &names_of(STATE_KINDS), "");
            self.errors.push(LowerError::UnknownStateKind { name: s.kind.text.clone(), hint, location: s.kind.span });
        }
        let command = s.command.as_ref().and_then(|w| {
            let c = Command::from_name(&w.text);
            if c.is_none() {
                let names: Vec<&str> = Command::ALL.iter().map(|c| c.name()).collect();
                self.errors.push(LowerError::UnknownCommand { name: w.text.clone(), hint: hint_for(&w.text, &names, ""), location: w.span });
            }
            c
        });
        let mut st = TemplateState {
            name: s.name.text.clone(),
            kind: kind.unwrap_or(StateKind::Motion),
            command,
            unproductive: false,
            interrupt: false,
            unit: None,
            supervises: None,
            spiral: None,
            span: s.span,
            name_span: s.name.span,
        };
        for a in &s.attrs {
            match a {
                ast::StateAttr::Unproductive(_) => st.unproductive = true,
                ast::StateAttr::Interrupt(_) => st.interrupt = true,
                ast::StateAttr::On(w) => st.unit = Some(spanned_word(w)),
                ast::StateAttr::Supervises(w) => {
                    if let Some(n) = self.node_id(w) {
                        st.supervises = Some(Spanned { value: n, span: w.span });
                    }
                }
                ast::StateAttr::Controls(_) => {}
                ast::StateAttr::Spiral(b) => {
                    let args = b
                        .args
                        .iter()
                        .filter_map(|(n, v)| Some(crate::ir::SpiralArg { name: spanned_word(n), value: self.value(v)? }))
                        .collect();
                    st.spiral = Some(crate::ir::SpiralArgs { args, span: b.span });
                }
            }
        }
        self.index.states.insert(st.name.clone(), self.states.len());
        self.states.push(st);
    }

    pub(super) fn transition(&mut self, t: &ast::Transition) {
        if let Some(l) = &t.label {
            if let Some(first) = self.index.labels.get(&l.text).and_then(|&i| self.transitions.get(i)) {
                self.errors.push(LowerError::DuplicateLabel { name: l.text.clone(), location: l.span, first: first.span });
            }
        }
        let kind = match &t.kind {
            None => Some(TransitionKind::Plain),
            Some(w) => {
                let k = lookup(TRANSITION_KINDS, &w.text);
                if k.is_none() {
                    let hint = hint_for(&w.text, &names_of(TRANSITION_KINDS), "");
                    self.errors.push(LowerError::UnknownTransitionKind { name: w.text.clone(), hint, location: w.span });
                }
                k
            }
        };
        let from = self.state_id(&t.from);
        let to = self.state_id(&t.to);
        let max = t.max.as_ref().and_then(|(v, span)| Some(RetryBound { value: self.value(v)?, span: *span }));
        let priority = t.priority.and_then(|(n, span)| {
            if n.fract() == 0.0 && (0.0..=u32::MAX as f64).contains(&n) {
                Some(n as u32)
            } else {
                self.errors.push(LowerError::BadPriority { value: format!("{n}"), location: span });
                None
            }
        });
        let id = self.transitions.len();
        let rules_before = self.r2_2.len();
        let event = match &t.guard {
            None => Event::Primitive,
            Some(ast::Guard::ToolFinished(_)) => Event::ToolFinished,
            Some(ast::Guard::MotionFinished(_)) => Event::MotionFinished,
            Some(ast::Guard::Conditions(c)) => {
                self.r22(id, c, t.span);
                Event::Condition
            }
        };
        let (Some(kind), Some(from), Some(to)) = (kind, from, to) else {
            // Keep the R2.2 rules consistent with the transitions that exist: this
            // transition's rules are the ones just added.
            self.r2_2.truncate(rules_before);
            return;
        };
        if let Some(l) = &t.label {
            self.index.labels.entry(l.text.clone()).or_insert(self.transitions.len());
        }
        self.transitions.push(TemplateTransition {
            label: t.label.as_ref().map(|l| l.text.clone()),
            kind,
            from,
            to,
            event,
            max,
            priority,
            span: t.span,
            from_span: t.from.span,
            to_span: t.to.span,
        });
    }

    pub(super) fn rule(&mut self, r: &ast::RuleDecl) {
        let is_state = self.index.states.get(&r.name.text).copied();
        let is_label = self.index.labels.get(&r.name.text).copied();
        match &r.body {
            ast::RuleBody::Controls(src) => {
                if is_state.is_none() && is_label.is_some() {
                    self.errors.push(LowerError::WrongRuleForm {
                        name: r.name.text.clone(),
                        problem: "names a transition, but gives control values".to_string(),
                        hint: format!("a transition's rule is a condition: `rule {} = DIMS OP NODE.SIDE`", r.name.text).into(),
                        location: r.span,
                    });
                    return;
                }
                let state = self.state_id(&r.name);
                self.r21(state, src, r.span);
            }
            ast::RuleBody::Condition(c) => {
                if is_label.is_none() && is_state.is_some() {
                    self.errors.push(LowerError::WrongRuleForm {
                        name: r.name.text.clone(),
                        problem: "names a state, but gives a condition".to_string(),
                        hint: format!("a state's rule gives control values: `rule {} = NODE.SIDE[DIMS]`", r.name.text).into(),
                        location: r.span,
                    });
                    return;
                }
                let Some(t) = is_label else {
                    let labels: Vec<&str> = self.transitions.iter().filter_map(|t| t.label.as_deref()).collect();
                    let hint = hint_for(&r.name.text, &labels, "no transition has a label; write `LABEL: FROM -> TO`");
                    self.errors.push(LowerError::UnknownLabel { name: r.name.text.clone(), hint, location: r.name.span });
                    return;
                };
                if self.r22(t, std::slice::from_ref(c), r.span) {
                    if let Some(tr) = self.transitions.get_mut(t) {
                        if tr.event == Event::Primitive {
                            tr.event = Event::Condition;
                        }
                    }
                }
            }
        }
    }
}
