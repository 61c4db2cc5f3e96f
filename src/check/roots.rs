//! Root cause first: one fault in a net often breaks several rules at once. A transition
//! left out makes a state unreachable and another a dead end; a node that does not supervise
//! a dim is reported at every state that controls or compares it. Such follow-ons are folded
//! into the diagnostic of their cause here, after every rule has run, so that the rules
//! themselves stay independent of each other.

use miette::Diagnostic;
use thiserror::Error;

use super::CheckError;
use crate::span::Span;

/// What a [`Consequence`] follows from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Cause {
    /// Another checker diagnostic of the same part: its code, without `skillc::check::`.
    Rule(String),
    /// A syntax error in the same skill, for which an item was skipped.
    Syntax,
}

/// A checker diagnostic that follows from another diagnostic of the same skill, shown once
/// and pointing back at its cause.
#[derive(Debug, Clone, Error)]
#[error("{inner} ({})", match &self.cause {
    Cause::Rule(code) => format!("a consequence of `{code}` above"),
    Cause::Syntax => "probably a consequence of the syntax error above".to_string(),
})]
pub struct Consequence {
    /// The follow-on diagnostic.
    pub inner: CheckError,
    /// What it follows from.
    pub cause: Cause,
    /// The cause's primary span.
    pub root: Span,
    /// Further follow-ons that are not shown.
    pub hidden: usize,
}

impl Diagnostic for Consequence {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.inner.code()
    }
    fn severity(&self) -> Option<miette::Severity> {
        self.inner.severity()
    }
    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        Some(Box::new(match &self.cause {
            Cause::Syntax => "fix the syntax error first: the item it skipped is missing from the net checked here, and further follow-on diagnostics are not shown".to_string(),
            Cause::Rule(code) => {
                let more = match self.hidden {
                    0 => String::new(),
                    1 => "; 1 more follow-on diagnostic is not shown".to_string(),
                    n => format!("; {n} more follow-on diagnostics are not shown"),
                };
                format!("fix `{code}` first: this follows from it{more}")
            }
        }))
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        let inner: Vec<miette::LabeledSpan> = self.inner.labels().into_iter().flatten().collect();
        // The cause is labelled unless it is one of the follow-on's own places.
        let shown = inner.iter().any(|l| l.offset() == self.root.start && l.len() == self.root.end - self.root.start);
        let name = match self.cause {
            Cause::Syntax => "the syntax error",
            Cause::Rule(_) => "the cause",
        };
        let root = (!shown).then(|| miette::LabeledSpan::new_with_span(Some(name.into()), self.root));
        Some(Box::new(inner.into_iter().chain(root)))
    }
}

/// The rules whose failure leaves the net without a piece it needs: what the reachability
/// and kind rules find after them is most likely their consequence.
fn is_root(e: &CheckError) -> bool {
    matches!(
        e,
        CheckError::MissingInitial { .. }
            | CheckError::MissingPrecondition { .. }
            | CheckError::MissingComplete { .. }
            | CheckError::MissingCompletion { .. }
            | CheckError::MissingGoal { .. }
            | CheckError::MissingMotionExit { .. }
            | CheckError::QualityNotExhaustive { .. }
    )
}

/// True if `e` follows from `root` when both are found in one part.
fn follows_from(e: &CheckError, root: &CheckError) -> bool {
    match e {
        CheckError::UnreachableState { .. } | CheckError::NoPathToGoal { .. } => true,
        // A complete state declared as another kind: its criteria then enter or leave a
        // state of the wrong kind.
        CheckError::CompletionNotIntoComplete { .. }
        | CheckError::QualityNotFromComplete { .. }
        | CheckError::CompleteEnteredWithoutCompletion { .. } => matches!(root, CheckError::MissingComplete { .. }),
        CheckError::PreconditionNotFromInitial { .. } => matches!(root, CheckError::MissingInitial { .. }),
        _ => false,
    }
}

fn primary(e: &CheckError) -> Span {
    e.labels()
        .and_then(|mut l| l.next())
        .map_or(Span::new(0, 0), |l| Span::new(l.offset(), l.offset() + l.len()))
}

/// Folds the follow-ons among one part's diagnostics into their causes and puts the causes
/// first; the rest keep the order the rules found them in.
pub(super) fn consolidate(out: &mut Vec<CheckError>) {
    merge_unsupervised(out);
    let Some(root_at) = out.iter().position(is_root) else {
        return;
    };
    let root = out[root_at].clone();
    let (follow, mut rest): (Vec<CheckError>, Vec<CheckError>) =
        std::mem::take(out).into_iter().partition(|e| !is_root(e) && follows_from(e, &root));
    // Causes first, in the order found.
    rest.sort_by_key(|e| !is_root(e));
    if let Some((first, more)) = follow.split_first() {
        let root_code = root.code().map(|c| c.to_string()).unwrap_or_default();
        rest.push(CheckError::Consequence(Box::new(Consequence {
            inner: first.clone(),
            cause: Cause::Rule(root_code.trim_start_matches("skillc::check::").to_string()),
            root: primary(&root),
            hidden: more.len(),
        })));
    }
    *out = rest;
}

/// One diagnostic per node and dims that the node does not supervise: every state that
/// controls those dims or compares them is a label of the first report. The fault is the
/// node's declaration (or the selection), once.
fn merge_unsupervised(out: &mut Vec<CheckError>) {
    let mut first: std::collections::HashMap<(String, String), usize> = std::collections::HashMap::new();
    let mut keep = vec![true; out.len()];
    for i in 0..out.len() {
        let (key, at) = match &out[i] {
            CheckError::ControlledNotSupervised { node, dims, location, .. }
            | CheckError::ConditionOnUnsupervised { node, dims, location, .. } => ((node.clone(), dims.clone()), *location),
            _ => continue,
        };
        match first.get(&key) {
            Some(&f) => {
                if let CheckError::ControlledNotSupervised { also, .. } | CheckError::ConditionOnUnsupervised { also, .. } = &mut out[f] {
                    if also.len() < MAX_ALSO {
                        also.push(at);
                    }
                }
                keep[i] = false;
            }
            None => {
                first.insert(key, i);
            }
        }
    }
    let mut k = keep.into_iter();
    out.retain(|_| k.next().unwrap_or(true));
}

/// Further places labelled on a merged report, at most.
const MAX_ALSO: usize = 8;
