//! Node types against the R1 maps that feed them: a `finiteChange` dimension must be able to
//! change between its node's initial and final states, a `constant` one must be able to stay.
//! Both are decided from the sources alone, where they say for certain: the same target on
//! both sides (nothing changes), or two different targets for a constant (the plan gives two
//! independent values).

use super::{CheckError, Cx};
use crate::dims::Dim;
use crate::ir::{Assign, NodeType, R1Side, StateSource};

fn touches(assigns: &[Assign], d: Dim) -> bool {
    assigns.iter().any(|a| a.dims.contains(d))
}

/// The target a side's dim `d` is copied from unchanged, if any: a target with no offset on
/// `d` and no `with` value for it.
fn plain_target(side: &R1Side, d: Dim) -> Option<u8> {
    match &side.source {
        StateSource::Target { k, offset, .. } if !touches(offset, d) && !touches(&side.with, d) => Some(*k),
        _ => None,
    }
}

/// Runs the rules of this module.
pub(super) fn check(cx: &Cx, out: &mut Vec<CheckError>) {
    for rule in &cx.part.r1 {
        let (Some(initial), Some(final_)) = (&rule.initial, &rule.final_) else { continue };
        let Some(node) = cx.part.trajectory.get(rule.node) else { continue };
        let mut unchanged = Vec::new();
        let mut two_targets = Vec::new();
        for d in Dim::ALL {
            let ty = node.types.get(d.index()).copied().unwrap_or(NodeType::Unsupervised);
            match (ty, plain_target(initial, d), plain_target(final_, d)) {
                (NodeType::FiniteChange, Some(a), Some(b)) if a == b => unchanged.push(d),
                (NodeType::Constant, Some(a), Some(b)) if a != b => two_targets.push(d),
                _ => {}
            }
        }
        let names = |ds: &[Dim]| ds.iter().map(|d| d.name()).collect::<Vec<_>>().join(", ");
        if !unchanged.is_empty() {
            out.push(CheckError::FiniteChangeUnchanged {
                node: node.name.clone(),
                dims: names(&unchanged),
                location: final_.span,
                initial: initial.span,
            });
        }
        if !two_targets.is_empty() {
            out.push(CheckError::ConstantFromTwoTargets {
                node: node.name.clone(),
                dims: names(&two_targets),
                location: final_.span,
                initial: initial.span,
            });
        }
    }
}
