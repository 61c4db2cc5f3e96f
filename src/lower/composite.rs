//! Lowering a composite: its parts expanded from the library, hand-overs between them,
//! parameter overrides and inputs qualified by part.

#[allow(clippy::wildcard_imports)]
use super::*;

pub(super) fn lower_composite(
    skill: &ast::Skill,
    file: &str,
    lookups: &[PartLookup<'_>],
    cyclic: &[usize],
    library: &[&str],
) -> Lowered {
    let mut errors = Vec::new();
    let m = meta_items(skill, &mut errors);
    let mut parts: Vec<Part> = Vec::new();
    let mut activities: Vec<Spanned<String>> = Vec::new();
    let mut tools: Vec<Spanned<String>> = Vec::new();
    let mut sensors: Vec<Spanned<String>> = Vec::new();
    let mut input_mask: Vec<InputItem> = Vec::new();
    let mut category: Option<Spanned<String>> = None;
    for (k, w) in skill.parts.iter().enumerate() {
        if cyclic.contains(&k) || w.text == skill.name.text {
            errors.push(LowerError::CompositeCycle { name: skill.name.text.clone(), location: w.span });
            continue;
        }
        let tpl = match lookups.get(k).unwrap_or(&PartLookup::Unknown) {
            PartLookup::Found(t) => t,
            PartLookup::Failed(path) => {
                errors.push(LowerError::PartHasErrors {
                    name: w.text.clone(),
                    skill: skill.name.text.clone(),
                    where_: if path == file { String::new() } else { format!(" in {path}") },
                    location: w.span,
                });
                continue;
            }
            PartLookup::Cycle => {
                errors.push(LowerError::CompositeCycle { name: skill.name.text.clone(), location: w.span });
                continue;
            }
            PartLookup::Unknown => {
                errors.push(LowerError::UnknownSkill {
                    name: w.text.clone(),
                    hint: hint_for(&w.text, library, "the library is empty"),
                    location: w.span,
                });
                continue;
            }
        };
        let offset = activities.len();
        let first = parts.len();
        for mut part in tpl.parts.iter().cloned() {
            part.action += offset;
            parts.push(part);
        }
        // A composite component hands over from its last part, the one that ends its net.
        // The composite's last part has nothing to hand over to: cutting it would drop its
        // release and retract and end the skill holding the part.
        if let Some(Some(state)) = skill.until.get(k).filter(|_| k + 1 == skill.parts.len()) {
            errors.push(LowerError::HandoverOnLastPart { part: w.text.clone(), state: state.text.clone(), location: state.span });
        } else if let (Some(Some(state)), Some(last)) = (skill.until.get(k), parts.get_mut(first..).and_then(|p| p.last_mut())) {
            hand_over(last, state, &mut errors);
        }
        let here = |s: &Spanned<String>| Spanned { value: s.value.clone(), span: w.span };
        activities.extend(tpl.meta.activities.iter().map(here));
        tools.extend(tpl.meta.tools.iter().map(here));
        sensors.extend(tpl.meta.sensors.iter().map(here));
        if category.is_none() {
            category = tpl.meta.category.as_ref().map(here);
        }
        for it in &tpl.input_mask {
            let item = match it {
                InputItem::Target { k, .. } => InputItem::Target { k: *k, span: w.span },
                InputItem::Param { name, .. } if tpl.is_composite() => InputItem::Param { name: name.clone(), span: w.span },
                InputItem::Param { name, .. } => InputItem::Param { name: format!("{}.{}", tpl.name, name), span: w.span },
            };
            let dup = input_mask.iter().any(|x| match (x, &item) {
                (InputItem::Target { k: a, .. }, InputItem::Target { k: b, .. }) => a == b,
                (InputItem::Param { name: a, .. }, InputItem::Param { name: b, .. }) => a == b,
                _ => false,
            });
            if !dup {
                input_mask.push(item);
            }
        }
    }
    for item in &skill.items {
        match item {
            ast::Item::Trajectory { span, .. } | ast::Item::Net { span, .. } => {
                errors.push(LowerError::NotInComposite { item: item.keyword().to_string(), location: *span });
            }
            ast::Item::Map(m) => errors.push(LowerError::NotInComposite { item: "map".to_string(), location: m.span }),
            ast::Item::Rule(r) => errors.push(LowerError::NotInComposite { item: "rule".to_string(), location: r.span }),
            ast::Item::Param(d) => override_param(d, &mut parts, &mut errors),
            _ => {}
        }
    }
    if let Some((given, span)) = m.activities {
        // One activity drives every part from one action; otherwise the list renames the
        // parts' activities one for one, and must have as many.
        if given.len() == 1 {
            for p in &mut parts {
                p.action = 0;
            }
        } else if given.len() != activities.len() {
            errors.push(LowerError::ActivitiesMismatch {
                given: given.len(),
                expected: activities.iter().map(|a| a.value.as_str()).collect::<Vec<_>>().join(" "),
                count: activities.len(),
                location: span,
            });
        }
        activities = given.iter().map(spanned_word).collect();
    }
    if let Some(t) = m.tools {
        tools = t.into_iter().map(spanned_word).collect();
    }
    if let Some(s) = m.sensors {
        sensors = s.into_iter().map(spanned_word).collect();
    }
    if let Some((items, _)) = m.input {
        input_mask = composite_input(items, &parts, &mut errors);
    }
    let meta = Metadata {
        category: m.category.map(|(w, _)| spanned_word(w)).or(category),
        description: m.description.map(|(s, _)| Spanned { value: s.value.clone(), span: s.span }),
        activities,
        tools: dedup(tools),
        sensors: dedup(sensors),
        lints: m.lints,
    };
    let template = SkillTemplate {
        name: skill.name.text.clone(),
        name_span: skill.name.span,
        span: skill.span,
        file: file.to_string(),
        meta,
        parts,
        input_mask,
        composed_of: skill.parts.iter().map(|w| w.text.clone()).collect(),
    };
    Lowered { template: errors.is_empty().then_some(template), errors }
}

/// Name of the goal a hand-over adds (made unique within the part).
pub(super) const HANDOVER_GOAL: &str = "handover";

/// Cuts `part`'s net at the hand-over state `w` (`A until S`, docs/language.md, section
/// "Composites and hand-overs"): the transitions leaving the hand-over states go to a new goal
/// (reached only through success states, so it starts the next part), and the states that
/// were reached only through them are dropped with their transitions and R2 rules. At a complete state, the success states its quality
/// criteria lead to are the hand-over states, so the failure branch keeps its own path.
pub(super) fn hand_over(part: &mut Part, w: &ast::Word, errors: &mut Vec<LowerError>) {
    let n = part.net.states.len();
    let Some(s) = part.state(&w.text) else {
        let names: Vec<&str> = part.net.states.iter().map(|s| s.name.as_str()).collect();
        errors.push(LowerError::UnknownHandoverState {
            name: w.text.clone(),
            part: part.skill.clone(),
            hint: hint_for(&w.text, &names, "the part's net declares no states"),
            location: w.span,
        });
        return;
    };
    let kind_of = |i: StateId| part.net.states.get(i).map(|st| st.kind);
    let mut points: Vec<StateId> = Vec::new();
    match kind_of(s) {
        Some(StateKind::Success) => points.push(s),
        Some(StateKind::Complete) => {
            for t in part.net.transitions.iter().filter(|t| t.from == s && t.kind == TransitionKind::Quality) {
                if kind_of(t.to) == Some(StateKind::Success) && !points.contains(&t.to) {
                    points.push(t.to);
                }
            }
        }
        _ => {}
    }
    if points.is_empty() {
        let kind = kind_of(s).map_or("unknown", |k| k.name());
        let problem = if kind_of(s) == Some(StateKind::Complete) {
            format!("no quality criterion of `{}` leads to a success state", w.text)
        } else {
            let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
            format!("it is {article} {kind} state")
        };
        let ok: Vec<String> = part
            .net
            .states
            .iter()
            .filter(|st| matches!(st.kind, StateKind::Success | StateKind::Complete))
            .map(|st| st.name.clone())
            .collect();
        let hint = if ok.is_empty() {
            suggest::Hint::from(format!("`{}` has no success or complete state", part.skill))
        } else {
            let shown: Vec<String> = ok.iter().map(|n| format!("`{n}`")).collect();
            suggest::Hint { text: format!("`{}` has {}", part.skill, shown.join(", ")), replacements: ok, span: None }
        };
        errors.push(LowerError::HandoverNotSuccess { name: w.text.clone(), part: part.skill.clone(), problem, hint, location: w.span });
        return;
    }
    let before = reachable(part);
    let mut name = HANDOVER_GOAL.to_string();
    let mut k = 1usize;
    while part.state(&name).is_some() && k <= n + 1 {
        k += 1;
        name = format!("{HANDOVER_GOAL}_{k}");
    }
    // Declared where the (first) success state that hands over is.
    let Some(at) = points.first().and_then(|&p| part.net.states.get(p)) else { return };
    let goal = TemplateState {
        name,
        kind: StateKind::Goal,
        command: None,
        unproductive: false,
        interrupt: false,
        unit: None,
        supervises: None,
        spiral: None,
        span: at.span,
        name_span: at.name_span,
    };
    let g = part.net.states.len();
    part.net.states.push(goal);
    for t in &mut part.net.transitions {
        if points.contains(&t.from) {
            t.to = g;
        }
    }
    let after = reachable(part);
    // Keep what the initial state still reaches, and what it never reached (the checker
    // reports those in the part's own skill; dropping them here would hide nothing new).
    let keep: Vec<bool> = (0..part.net.states.len()).map(|i| after.get(i).copied().unwrap_or(false) || !before.get(i).copied().unwrap_or(false)).collect();
    let mut state_id: Vec<Option<StateId>> = vec![None; keep.len()];
    let mut kept = 0usize;
    for (i, &k) in keep.iter().enumerate() {
        if k {
            state_id[i] = Some(kept);
            kept += 1;
        }
    }
    let states = std::mem::take(&mut part.net.states);
    part.net.states = states.into_iter().zip(&keep).filter(|(_, &k)| k).map(|(st, _)| st).collect();
    let moved = |i: StateId| state_id.get(i).copied().flatten();
    let transitions = std::mem::take(&mut part.net.transitions);
    let mut trans_id: Vec<Option<usize>> = vec![None; transitions.len()];
    for (i, mut t) in transitions.into_iter().enumerate() {
        if let (Some(from), Some(to)) = (moved(t.from), moved(t.to)) {
            t.from = from;
            t.to = to;
            trans_id[i] = Some(part.net.transitions.len());
            part.net.transitions.push(t);
        }
    }
    part.r2_1.retain_mut(|r| match moved(r.state) {
        Some(id) => {
            r.state = id;
            true
        }
        None => false,
    });
    part.r2_2.retain_mut(|r| match trans_id.get(r.transition).copied().flatten() {
        Some(id) => {
            r.transition = id;
            true
        }
        None => false,
    });
}

/// Which states the initial states reach (a breadth-first walk, each state visited once).
pub(super) fn reachable(part: &Part) -> Vec<bool> {
    let n = part.net.states.len();
    let mut succ: Vec<Vec<StateId>> = vec![Vec::new(); n];
    for t in &part.net.transitions {
        if let Some(v) = succ.get_mut(t.from) {
            v.push(t.to);
        }
    }
    let mut seen = vec![false; n];
    let mut queue: Vec<StateId> = Vec::new();
    for (i, st) in part.net.states.iter().enumerate() {
        if st.kind == StateKind::Initial {
            seen[i] = true;
            queue.push(i);
        }
    }
    let mut next = 0;
    while let Some(&s) = queue.get(next) {
        next += 1;
        for &to in succ.get(s).map_or(&[][..], |v| v.as_slice()) {
            if let Some(v) = seen.get_mut(to) {
                if !*v {
                    *v = true;
                    queue.push(to);
                }
            }
        }
    }
    seen
}

/// Splits `Part.name`; reports an unqualified name.
pub(super) fn split_qualified<'a>(w: &'a ast::Word, parts: &[Part], errors: &mut Vec<LowerError>) -> Option<(&'a str, &'a str)> {
    match w.text.split_once('.') {
        Some(x) => Some(x),
        None => {
            let owners: Vec<String> = parts.iter().filter(|p| p.param(&w.text).is_some()).map(|p| format!("{}.{}", p.skill, w.text)).collect();
            let hint = if owners.is_empty() {
                suggest::Hint::from("prefix the parameter with the part it belongs to")
            } else {
                let shown: Vec<String> = owners.iter().map(|o| format!("`{o}`")).collect();
                suggest::Hint { text: format!("did you mean {}?", shown.join(" or ")), replacements: owners, span: None }
            };
            errors.push(LowerError::OverrideNeedsPart { name: w.text.clone(), hint, location: w.span });
            None
        }
    }
}

/// The parts named `part` and the id of parameter `param` in them; reports unknown names.
pub(super) fn find_param(w: &ast::Word, part: &str, param: &str, parts: &[Part], errors: &mut Vec<LowerError>) -> Vec<(usize, usize)> {
    let of_part: Vec<usize> = parts.iter().enumerate().filter(|(_, p)| p.skill == part).map(|(i, _)| i).collect();
    if of_part.is_empty() {
        let names: Vec<&str> = parts.iter().map(|p| p.skill.as_str()).collect();
        let part_span = Span::new(w.span.start, w.span.start + part.len());
        errors.push(LowerError::UnknownPart { name: part.to_string(), hint: hint_for(part, &names, ""), location: part_span });
        return Vec::new();
    }
    let hits: Vec<(usize, usize)> = of_part.iter().filter_map(|&i| parts[i].param(param).map(|p| (i, p))).collect();
    if hits.is_empty() {
        let names: Vec<&str> = of_part.iter().flat_map(|&i| parts[i].params.iter().map(|p| p.name.as_str())).collect();
        let param_span = Span::new(w.span.end - param.len(), w.span.end);
        errors.push(LowerError::UnknownParam {
            name: param.to_string(),
            hint: hint_for(param, &names, &format!("`{part}` has no parameters")),
            location: param_span,
            also: Vec::new(),
        });
    }
    hits
}

pub(super) fn override_param(d: &ast::ParamDecl, parts: &mut [Part], errors: &mut Vec<LowerError>) {
    let Some((part, param)) = split_qualified(&d.name, parts, errors) else { return };
    let hits = find_param(&d.name, part, param, parts, errors);
    let Some(&(pi, qi)) = hits.first() else { return };
    let quantity = parts[pi].params[qi].quantity;
    if let Some(ty) = &d.ty {
        match Quantity::from_param_type(&ty.text) {
            None => {
                errors.push(LowerError::UnknownParamType { name: ty.text.clone(), hint: hint_for(&ty.text, PARAM_TYPES, ""), location: ty.span });
                return;
            }
            Some(q) if q != quantity => {
                errors.push(LowerError::UnitMismatch {
                    found: format!("type `{}`", ty.text),
                    expected: quantity.param_type().to_string(),
                    hint: suggest::Hint::replace(
                        format!("`{}` is a {}; drop the type or write `{}`", d.name.text, quantity.param_type(), quantity.param_type()),
                        ty.span,
                        quantity.param_type(),
                    ),
                    location: ty.span,
                });
                return;
            }
            Some(_) => {}
        }
    }
    let Some(q) = &d.default else {
        errors.push(LowerError::OverrideNeedsValue { name: d.name.text.clone(), location: d.span });
        return;
    };
    let Some(v) = typed_default(q, quantity, errors) else { return };
    for (pi, qi) in hits {
        let p = &mut parts[pi].params[qi];
        p.default = Some(v);
        p.overridden = Some(d.span);
        if let Some(l) = &d.label {
            p.label = Some(l.value.clone());
        }
    }
}

pub(super) fn composite_input(items: &[ast::InputItem], parts: &[Part], errors: &mut Vec<LowerError>) -> Vec<InputItem> {
    let mut out = Vec::new();
    for it in items {
        match it {
            ast::InputItem::Target { k, span } => {
                if k.fract() == 0.0 && (1.0..=3.0).contains(k) {
                    out.push(InputItem::Target { k: *k as u8, span: *span });
                } else {
                    errors.push(LowerError::TargetOutOfRange { k: format!("{k}"), location: *span });
                }
            }
            ast::InputItem::Param(w) => {
                let Some((part, param)) = split_qualified(w, parts, errors) else { continue };
                if !find_param(w, part, param, parts, errors).is_empty() {
                    out.push(InputItem::Param { name: w.text.clone(), span: w.span });
                }
            }
        }
    }
    out
}
