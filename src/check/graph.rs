//! The net as a graph: reachability from the initial state, paths to a goal, cycles through
//! bounded retries, retry bounds, the outcome of each goal.

use miette::LabeledSpan;

use super::{reach, CheckError, Cx};
use crate::ir::{StateKind, TransitionKind, Value};
use crate::dims::Quantity;

/// Runs the rules of this module.
pub(super) fn check(cx: &Cx, out: &mut Vec<CheckError>) {
    reachability(cx, out);
    cycles(cx, out);
    retry_bounds(cx, out);
    goal_outcomes(cx, out);
    unproductive(cx, out);
}

fn states_of(cx: &Cx, kind: StateKind) -> Vec<usize> {
    (0..cx.part.net.states.len()).filter(|&i| cx.kind(i) == Some(kind)).collect()
}

fn reachability(cx: &Cx, out: &mut Vec<CheckError>) {
    let states = &cx.part.net.states;
    let initials = states_of(cx, StateKind::Initial);
    let goals = states_of(cx, StateKind::Goal);
    let succ = cx.successors();
    let from_init = reach(&succ, initials.iter().copied());
    let to_goal = reach(&cx.predecessors(), goals.iter().copied());
    // Without an initial state (or goal) that rule already failed; don't flood.
    let unreachable: Vec<usize> = (0..states.len()).filter(|&i| !initials.is_empty() && !from_init[i]).collect();
    let mut dead_ends: Vec<usize> =
        (0..states.len()).filter(|&i| !goals.is_empty() && (initials.is_empty() || from_init[i]) && !to_goal[i]).collect();
    // The report leads with a state that has no exit at all, if one is among them: there the
    // transition is missing, the others merely lead to it.
    if let Some(k) = dead_ends.iter().position(|&i| succ.get(i).is_some_and(Vec::is_empty)) {
        dead_ends[..=k].rotate_right(1);
    }
    // A dead end first: the states behind a missing exit are cut off by it.
    if let Some((&first, rest)) = dead_ends.split_first() {
        out.push(CheckError::NoPathToGoal {
            states: state_list(cx, &dead_ends, ("", ""), ("", "")),
            location: states[first].name_span,
            also: rest.iter().take(MAX_LISTED_SPANS).map(|&i| states[i].name_span).collect(),
        });
    }
    if let Some((&first, rest)) = unreachable.split_first() {
        out.push(CheckError::UnreachableState {
            states: state_list(cx, &unreachable, ("state", "is"), ("states", "are")),
            location: states[first].name_span,
            also: rest.iter().take(MAX_LISTED_SPANS).map(|&i| states[i].name_span).collect(),
        });
    }
}

/// States named in a grouped diagnostic's text, and labelled in its snippet, at most.
const MAX_LISTED_SPANS: usize = 8;

/// `` state `a` is `` or `` states `a`, `b` and 3 more are ``, from the singular and plural
/// (noun, verb) pairs; empty words are left out.
fn state_list(cx: &Cx, ids: &[usize], one: (&str, &str), many: (&str, &str)) -> String {
    let (noun, verb) = if ids.len() == 1 { one } else { many };
    let mut names: Vec<String> = ids.iter().take(MAX_LISTED_SPANS).map(|&i| format!("`{}`", cx.state_name(i))).collect();
    if ids.len() > MAX_LISTED_SPANS {
        names.push(format!("{} more", ids.len() - MAX_LISTED_SPANS));
    }
    let list = match names.split_last() {
        Some((last, init)) if !init.is_empty() => format!("{} and {last}", init.join(", ")),
        _ => names.join(""),
    };
    [noun, list.as_str(), verb].iter().filter(|w| !w.is_empty()).copied().collect::<Vec<_>>().join(" ")
}

/// Strongly connected components (Kosaraju, iterative so deep nets cannot overflow the stack).
/// Returns the component index of every vertex.
pub(super) fn scc(adj: &[Vec<usize>]) -> Vec<usize> {
    let n = adj.len();
    let mut radj = vec![Vec::new(); n];
    for (u, vs) in adj.iter().enumerate() {
        for &v in vs {
            if v < n {
                radj[v].push(u);
            }
        }
    }
    let mut order = Vec::with_capacity(n);
    let mut seen = vec![false; n];
    for s in 0..n {
        if seen[s] {
            continue;
        }
        seen[s] = true;
        let mut stack = vec![(s, 0usize)];
        while let Some((u, i)) = stack.pop() {
            if let Some(&v) = adj[u].get(i) {
                stack.push((u, i + 1));
                if v < n && !seen[v] {
                    seen[v] = true;
                    stack.push((v, 0));
                }
            } else {
                order.push(u);
            }
        }
    }
    let mut comp = vec![usize::MAX; n];
    let mut c = 0;
    for &s in order.iter().rev() {
        if comp[s] != usize::MAX {
            continue;
        }
        comp[s] = c;
        let mut stack = vec![s];
        while let Some(u) = stack.pop() {
            for &v in &radj[u] {
                if comp[v] == usize::MAX {
                    comp[v] = c;
                    stack.push(v);
                }
            }
        }
        c += 1;
    }
    comp
}

fn cycles(cx: &Cx, out: &mut Vec<CheckError>) {
    let n = cx.part.net.states.len();
    let trans = &cx.part.net.transitions;
    // Retry transitions break cycles; an unbounded retry is reported on its own.
    let mut adj = vec![Vec::new(); n];
    for t in trans.iter().filter(|t| t.kind != TransitionKind::Retry && t.from < n && t.to < n) {
        adj[t.from].push(t.to);
    }
    let comp = scc(&adj);
    let mut size = vec![0usize; n];
    for &c in &comp {
        if let Some(s) = size.get_mut(c) {
            *s += 1;
        }
    }
    let mut reported = vec![false; n];
    for t in trans.iter().filter(|t| t.kind != TransitionKind::Retry && t.from < n && t.to < n) {
        let c = comp[t.from];
        if comp[t.to] != c || reported[c] || (size[c] < 2 && t.from != t.to) {
            continue;
        }
        reported[c] = true;
        let names: Vec<String> =
            (0..n).filter(|&s| comp[s] == c).map(|s| format!("`{}`", cx.state_name(s))).collect();
        let others = trans
            .iter()
            .filter(|o| o.kind != TransitionKind::Retry && o.from < n && o.to < n)
            .filter(|o| comp[o.from] == c && comp[o.to] == c && !std::ptr::eq(*o, t))
            .map(|o| LabeledSpan::new_with_span(Some("in the cycle".into()), o.span))
            .collect();
        out.push(CheckError::UnboundedCycle { states: names.join(", "), location: t.span, others });
    }
}

fn positive_whole(v: f64) -> bool {
    v.is_finite() && v >= 1.0 && v.fract() == 0.0
}

fn retry_bounds(cx: &Cx, out: &mut Vec<CheckError>) {
    for t in &cx.part.net.transitions {
        match (&t.max, t.kind == TransitionKind::Retry) {
            (None, true) => out.push(CheckError::RetryWithoutMax { location: t.span }),
            (Some(b), false) => out.push(CheckError::MaxOnNonRetry { location: b.span }),
            (Some(b), true) => {
                let reason = match &b.value {
                    Value::Literal { quantity: Some(q), .. } if *q != Quantity::Count => {
                        Some(format!("has unit {}, but is a count", q.unit()))
                    }
                    Value::Literal { value, .. } if !positive_whole(*value) => {
                        Some(format!("is {value}, not a positive whole number"))
                    }
                    Value::Literal { .. } => None,
                    Value::Param { param, .. } => match cx.part.params.get(*param) {
                        None => None,
                        Some(p) if p.quantity != Quantity::Count => {
                            Some(format!("`{}` is a {} parameter, not a count", p.name, p.quantity.param_type()))
                        }
                        Some(p) => match p.default {
                            None => Some(format!("`{}` has no default", p.name)),
                            Some(d) if !positive_whole(d) => {
                                Some(format!("`{}{}` defaults to {d}, not a positive whole number", cx.prefix(), p.name))
                            }
                            Some(_) => None,
                        },
                    },
                };
                // A default set by a composite's override is reported at the override.
                let at = match &b.value {
                    Value::Param { param, .. } => cx.part.params.get(*param).and_then(|p| p.overridden).unwrap_or(b.span),
                    Value::Literal { .. } => b.span,
                };
                if let Some(reason) = reason {
                    out.push(CheckError::InvalidRetryBound { reason, location: at });
                    continue;
                }
                let value = match &b.value {
                    Value::Literal { value, .. } => Some(*value),
                    Value::Param { param, .. } => cx.part.params.get(*param).and_then(|p| p.default),
                };
                let ceiling = cx.options.max_retries;
                if let Some(v) = value.filter(|v| *v > f64::from(ceiling)) {
                    let what = match &b.value {
                        Value::Param { param, .. } => format!("`{}{}` defaults to {v}", cx.prefix(), cx.part.params.get(*param).map_or("?", |p| p.name.as_str())),
                        Value::Literal { .. } => format!("{v}"),
                    };
                    out.push(CheckError::RetryBoundTooHigh { bound: what, ceiling, location: at });
                }
            }
            (None, false) => {}
        }
    }
}

/// For each goal: (a success state on a path to it, a failure state on a path to it).
fn outcomes(cx: &Cx) -> Vec<(usize, Option<usize>, Option<usize>)> {
    let initials = states_of(cx, StateKind::Initial);
    let from_init = reach(&cx.successors(), initials.iter().copied());
    let pred = cx.predecessors();
    states_of(cx, StateKind::Goal)
        .into_iter()
        .map(|g| {
            let back = reach(&pred, [g]);
            let on_path = |k| (0..back.len()).find(|&s| back[s] && from_init[s] && cx.kind(s) == Some(k));
            (g, on_path(StateKind::Success), on_path(StateKind::Failure))
        })
        .collect()
}

fn goal_outcomes(cx: &Cx, out: &mut Vec<CheckError>) {
    let has_outcomes = cx.part.net.states.iter().any(|s| matches!(s.kind, StateKind::Success | StateKind::Failure));
    if !has_outcomes {
        return;
    }
    let states = &cx.part.net.states;
    let from_init = reach(&cx.successors(), states_of(cx, StateKind::Initial));
    // An unreachable goal is reported as such; it has no outcome to speak of.
    for (g, succ, fail) in outcomes(cx).into_iter().filter(|(g, _, _)| from_init[*g]) {
        match (succ, fail) {
            (Some(s), Some(f)) => out.push(CheckError::GoalMixedOutcome {
                state: cx.state_name(g),
                location: states[g].name_span,
                success: states[s].name_span,
                failure: states[f].name_span,
            }),
            (None, None) => out.push(CheckError::GoalWithoutOutcome { state: cx.state_name(g), location: states[g].name_span }),
            _ => {}
        }
    }
}

/// True when some goal of the part is reached through a success state (or the net has no
/// quality check, so every goal counts as success).
pub(super) fn has_success_goal(cx: &Cx) -> bool {
    let has_outcomes = cx.part.net.states.iter().any(|s| matches!(s.kind, StateKind::Success | StateKind::Failure));
    let all = outcomes(cx);
    if !has_outcomes {
        return !all.is_empty();
    }
    all.iter().any(|(_, s, _)| s.is_some())
}

fn unproductive(cx: &Cx, out: &mut Vec<CheckError>) {
    let Some(&c) = states_of(cx, StateKind::Complete).first() else { return };
    let before = reach(&cx.predecessors(), [c]);
    let states = &cx.part.net.states;
    for (i, st) in states.iter().enumerate() {
        if st.unproductive && before[i] {
            out.push(CheckError::UnproductiveBeforeComplete {
                state: cx.state_name(i),
                location: st.name_span,
                complete: states[c].name_span,
            });
        }
    }
}
