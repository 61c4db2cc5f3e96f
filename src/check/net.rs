//! State and transition types: the thesis multiplicities (7.3.2), commands per state type,
//! and which events may leave which states.

use super::{CheckError, Cx};
use crate::ir::{Event, StateKind, TransitionKind};

/// Runs the rules of this module.
pub(super) fn check(cx: &Cx, out: &mut Vec<CheckError>) {
    multiplicities(cx, out);
    commands(cx, out);
    events(cx, out);
    interrupt_marks(cx, out);
}

fn of_kind(cx: &Cx, kind: StateKind) -> Vec<usize> {
    cx.part.net.states.iter().enumerate().filter(|(_, s)| s.kind == kind).map(|(i, _)| i).collect()
}

fn multiplicities(cx: &Cx, out: &mut Vec<CheckError>) {
    let states = &cx.part.net.states;
    let trans = &cx.part.net.transitions;
    let loc = cx.skill.name_span;

    // Initial state and precondition.
    let initials = of_kind(cx, StateKind::Initial);
    match initials.split_first() {
        None => out.push(CheckError::MissingInitial { part: cx.part_name(), location: loc }),
        Some((&first, rest)) => {
            for &s in rest {
                out.push(CheckError::MultipleInitial {
                    state: cx.state_name(s),
                    location: states[s].name_span,
                    first: states[first].name_span,
                });
            }
        }
    }
    let first_initial = initials.first().copied();
    let preconds: Vec<usize> =
        (0..trans.len()).filter(|&i| trans[i].kind == TransitionKind::Precondition).collect();
    if let (Some(init), true) = (first_initial, preconds.is_empty()) {
        out.push(CheckError::MissingPrecondition { state: cx.state_name(init), location: states[init].name_span });
    }
    if let Some((&first, rest)) = preconds.split_first() {
        for &t in rest {
            out.push(CheckError::MultiplePrecondition { location: trans[t].span, first: trans[first].span });
        }
    }
    for &t in &preconds {
        let tr = &trans[t];
        if cx.kind(tr.from).is_some_and(|k| k != StateKind::Initial) {
            out.push(CheckError::PreconditionNotFromInitial {
                state: cx.state_name(tr.from),
                location: tr.from_span,
                initial: first_initial.map(|i| states[i].name_span),
            });
        }
    }
    for tr in trans {
        if tr.kind != TransitionKind::Precondition && cx.kind(tr.from) == Some(StateKind::Initial) {
            out.push(CheckError::InitialExitNotPrecondition {
                state: cx.state_name(tr.from),
                location: tr.span,
                initial: states[tr.from].name_span,
            });
        }
    }

    // Complete state and completion criterion.
    let completes = of_kind(cx, StateKind::Complete);
    match completes.split_first() {
        None => out.push(CheckError::MissingComplete { part: cx.part_name(), location: loc }),
        Some((&first, rest)) => {
            for &s in rest {
                out.push(CheckError::MultipleComplete {
                    state: cx.state_name(s),
                    location: states[s].name_span,
                    first: states[first].name_span,
                });
            }
        }
    }
    for tr in trans {
        if tr.kind == TransitionKind::Completion && cx.kind(tr.to).is_some_and(|k| k != StateKind::Complete) {
            out.push(CheckError::CompletionNotIntoComplete { state: cx.state_name(tr.to), location: tr.to_span });
        }
    }
    for &c in &completes {
        let comps: Vec<usize> = (0..trans.len())
            .filter(|&i| trans[i].to == c && trans[i].kind == TransitionKind::Completion)
            .collect();
        match comps.split_first() {
            None => out.push(CheckError::MissingCompletion { state: cx.state_name(c), location: states[c].name_span }),
            Some((&first, rest)) => {
                for &t in rest {
                    out.push(CheckError::MultipleCompletion { location: trans[t].span, first: trans[first].span });
                }
            }
        }
        for tr in trans.iter().filter(|t| t.to == c && t.kind != TransitionKind::Completion) {
            out.push(CheckError::CompleteEnteredWithoutCompletion {
                state: cx.state_name(c),
                location: tr.span,
                complete: states[c].name_span,
            });
        }
    }

    // Goals, quality criteria, outcomes.
    if of_kind(cx, StateKind::Goal).is_empty() {
        out.push(CheckError::MissingGoal { part: cx.part_name(), location: loc });
    }
    for tr in trans {
        let (Some(from), Some(to)) = (cx.kind(tr.from), cx.kind(tr.to)) else { continue };
        if tr.kind == TransitionKind::Quality {
            if from != StateKind::Complete {
                out.push(CheckError::QualityNotFromComplete { state: cx.state_name(tr.from), location: tr.from_span });
            }
            if !matches!(to, StateKind::Success | StateKind::Failure) {
                out.push(CheckError::QualityNotIntoOutcome { state: cx.state_name(tr.to), location: tr.to_span });
            }
        } else if tr.kind == TransitionKind::Failure {
            // A failure exit ends a motion or tool state in a failure outcome; from the
            // complete state, the quality criteria decide (thesis 7.3.2).
            let problem = if !matches!(from, StateKind::Motion | StateKind::Tool) {
                Some(format!("leaves the {} state `{}`; only motion and tool states have failure exits", from.name(), cx.state_name(tr.from)))
            } else if to != StateKind::Failure {
                Some(format!("enters the {} state `{}`, not a failure state", to.name(), cx.state_name(tr.to)))
            } else {
                None
            };
            if let Some(problem) = problem {
                out.push(CheckError::FailureExitMisplaced { problem, location: tr.span });
            }
        } else if matches!(to, StateKind::Success | StateKind::Failure) {
            out.push(CheckError::OutcomeNotFromQuality {
                kind: to.name(),
                state: cx.state_name(tr.to),
                location: tr.span,
                outcome: states[tr.to].name_span,
            });
        }
        if from == StateKind::Goal {
            out.push(CheckError::GoalHasExit {
                state: cx.state_name(tr.from),
                location: tr.span,
                goal: states[tr.from].name_span,
            });
        }
    }
}

fn commands(cx: &Cx, out: &mut Vec<CheckError>) {
    for (i, st) in cx.part.net.states.iter().enumerate() {
        let problem = match (st.kind, st.command) {
            (StateKind::Motion, None) => Some("has no motion command".to_string()),
            (StateKind::Motion, Some(c)) if c.is_tool() => Some(format!("runs the tool command `{}`", c.name())),
            (StateKind::Tool, None) => Some("has no tool command".to_string()),
            (StateKind::Tool, Some(c)) if !c.is_tool() => Some(format!("runs the motion command `{}`", c.name())),
            (StateKind::Motion | StateKind::Tool, Some(_)) => None,
            (_, Some(c)) => Some(format!("runs the command `{}`, but takes none", c.name())),
            (_, None) => None,
        };
        if let Some(problem) = problem {
            out.push(CheckError::CommandMismatch { kind: st.kind.name(), state: cx.state_name(i), problem, location: st.span });
        }
    }
}

/// Name of an event in messages.
pub(super) fn event_name(e: Event) -> &'static str {
    match e {
        Event::Primitive => "primitive",
        Event::ToolFinished => "tool-finished",
        Event::MotionFinished => "motion-finished",
        Event::Condition => "conditioned",
    }
}

fn events(cx: &Cx, out: &mut Vec<CheckError>) {
    for tr in &cx.part.net.transitions {
        let Some(st) = cx.state(tr.from) else { continue };
        match (st.kind, tr.event) {
            (StateKind::Tool, Event::Condition | Event::MotionFinished) => out.push(CheckError::ToolExitNotFinished {
                state: cx.state_name(tr.from),
                event: event_name(tr.event),
                location: tr.span,
                declared: st.name_span,
            }),
            (k, Event::ToolFinished) if k != StateKind::Tool => out.push(CheckError::ToolFinishedOutsideTool {
                state: cx.state_name(tr.from),
                location: tr.span,
                declared: st.name_span,
            }),
            (k, Event::MotionFinished) if k != StateKind::Motion => out.push(CheckError::MotionFinishedOutsideMotion {
                state: cx.state_name(tr.from),
                location: tr.span,
                declared: st.name_span,
            }),
            _ => {}
        }
    }
}

fn interrupt_marks(cx: &Cx, out: &mut Vec<CheckError>) {
    let mut entered = vec![false; cx.part.net.states.len()];
    for t in cx.part.net.transitions.iter().filter(|t| t.kind == TransitionKind::Interrupt) {
        if let Some(e) = entered.get_mut(t.to) {
            *e = true;
        }
    }
    for (i, st) in cx.part.net.states.iter().enumerate() {
        if st.interrupt && !entered[i] {
            out.push(CheckError::InterruptNotEntered { state: cx.state_name(i), location: st.name_span });
        }
    }
}
