//! Guards that hold when their state is entered. A motion that drives a node to its final
//! state starts from the node's initial state (thesis 7.2: S_I is where the motion begins),
//! so a completion or interrupt of that motion whose conditions already hold for S_I, with
//! the parameters at their defaults, fires in the first cycle: the motion never runs. This
//! is an operator swapped or a sign flipped, and decidable where the values are: numbers
//! from `with` values and parameter defaults, or the same source on both sides of a
//! comparison (where `=`, `<=` and `>=` hold and `<`, `>` and `!=` do not).

use super::{CheckError, Cx};
use crate::dims::Dim;
use crate::ir::{Event, NodeId, Op, Quantifier, Side, StateKind, StateSource, TransitionKind, Value};

/// A dim's value on a node side, as far as the template and the defaults say.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Known {
    /// A number (a `with` literal or parameter default).
    Number(f64),
    /// Copied unchanged from target `k` of the action.
    Target(u8),
}

/// The value of `d` on `node.side`, following `previous` and node references (at most
/// one step per node, so a cycle of sources ends).
fn value_of(cx: &Cx, mut node: NodeId, mut side: Side, d: Dim) -> Option<Known> {
    for _ in 0..=cx.part.trajectory.len() {
        let rule = cx.r1_of.get(node)?.first().and_then(|&i| cx.part.r1.get(i))?;
        let s = match side {
            Side::Initial => rule.initial.as_ref()?,
            Side::Final => rule.final_.as_ref()?,
        };
        if let Some(a) = s.with.iter().find(|a| a.dims.contains(d)) {
            return match &a.value {
                Value::Literal { value, .. } => Some(Known::Number(*value)),
                Value::Param { param, .. } => cx.part.params.get(*param)?.default.map(Known::Number),
            };
        }
        match &s.source {
            StateSource::Target { k, offset, .. } => return (!offset.iter().any(|a| a.dims.contains(d))).then_some(Known::Target(*k)),
            StateSource::Previous { .. } => {
                node = node.checked_sub(1)?;
                side = Side::Final;
            }
            StateSource::Node { node: n, side: sd, .. } => {
                node = *n;
                side = *sd;
            }
        }
    }
    None
}

/// Whether `entry op threshold` holds, where it is decided.
fn holds(op: Op, entry: Known, threshold: Known) -> Option<bool> {
    match (entry, threshold) {
        (Known::Number(e), Known::Number(t)) => match op {
            Op::Lt => Some(e < t),
            Op::Le => Some(e <= t),
            Op::Ge => Some(e >= t),
            Op::Gt => Some(e > t),
            // Inside or outside the band depends on the tolerance; decided at equality only.
            Op::Eq => (e == t).then_some(true),
            Op::Ne => (e == t).then_some(false),
        },
        (Known::Target(a), Known::Target(b)) if a == b => Some(matches!(op, Op::Le | Op::Eq | Op::Ge)),
        _ => None,
    }
}

/// Runs the rule of this module.
pub(super) fn check(cx: &Cx, out: &mut Vec<CheckError>) {
    for (s, st) in cx.part.net.states.iter().enumerate() {
        if st.kind != StateKind::Motion {
            continue;
        }
        // The node this motion drives to its final state.
        let Some(node) = cx.r21_of.get(s).and_then(|r| r.iter().filter_map(|&i| cx.part.r2_1.get(i)).find(|r| r.side == Side::Final)).map(|r| r.node)
        else {
            continue;
        };
        for (t, tr) in cx.part.net.transitions.iter().enumerate() {
            if tr.from != s || tr.event != Event::Condition || !matches!(tr.kind, TransitionKind::Completion | TransitionKind::Interrupt) {
                continue;
            }
            let rules: Vec<_> = cx.r22_of.get(t).map(|r| r.iter().filter_map(|&i| cx.part.r2_2.get(i)).collect()).unwrap_or_default();
            if rules.is_empty() {
                continue;
            }
            let mut all_hold = true;
            for rule in &rules {
                for c in &rule.conditions {
                    let per_dim: Vec<Option<bool>> = c
                        .select
                        .dims
                        .iter()
                        .map(|d| match (value_of(cx, node, Side::Initial, d), value_of(cx, rule.node, rule.side, d)) {
                            (Some(e), Some(th)) => holds(c.op, e, th),
                            _ => None,
                        })
                        .collect();
                    let decided = match c.quantifier {
                        Quantifier::All => per_dim.iter().all(|h| *h == Some(true)),
                        Quantifier::Any => per_dim.iter().any(|h| *h == Some(true)),
                    };
                    all_hold &= decided && !per_dim.is_empty();
                }
            }
            if all_hold {
                out.push(CheckError::GuardHoldsOnEntry {
                    transition: tr.label.clone().unwrap_or_else(|| format!("{} -> {}", cx.state_name(tr.from), cx.state_name(tr.to))),
                    state: cx.state_name(s),
                    node: cx.part.trajectory.get(node).map_or_else(String::new, |n| n.name.clone()),
                    location: tr.span,
                    entered: st.name_span,
                });
            }
        }
    }
}
