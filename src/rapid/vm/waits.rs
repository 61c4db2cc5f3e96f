//! Which routines and statements can suspend their task. A statement that cannot runs to
//! its end within the cycle, so the executor runs it directly instead of as a boxed
//! future (`exec`): the background force task, every statement of which completes at
//! once, then costs no allocation per block. The analysis runs once when a program is
//! loaded and is linear in its size: waiting routines are found from the waiting
//! instructions and handed to their callers through a work list.

use super::code::{Routine, Stmt, StmtKind};

/// Sets [`Routine::waits`] and [`Stmt::waits`] throughout `routines`.
///
/// A routine waits when its body or handler holds a waiting instruction
/// ([`super::builtins::Instr::waits`]) or a call of a waiting routine. A statement waits
/// when it holds one; a compound statement (IF, FOR, WHILE, TEST) also counts as waiting
/// in a routine whose handler waits, because an error in a block run at once must be
/// handed to the handler by the directly running block, which cannot wait. FUNC calls in
/// expressions never wait (a FUNC that waits is a run-time error).
pub fn mark(routines: &mut [Routine]) {
    let n = routines.len();
    let mut waits = vec![false; n];
    let mut callers: Vec<Vec<usize>> = vec![Vec::new(); n];
    for (i, r) in routines.iter().enumerate() {
        let mut direct = false;
        let mut visit = |s: &Stmt| match &s.kind {
            StmtKind::Builtin(ins, _) if ins.waits() => direct = true,
            StmtKind::User(c, _) => {
                if let Some(list) = callers.get_mut(*c as usize) {
                    list.push(i);
                }
            }
            _ => {}
        };
        walk(&r.body, &mut visit);
        if let Some(h) = &r.error {
            walk(h, &mut visit);
        }
        waits[i] = direct;
    }
    let mut work: Vec<usize> = (0..n).filter(|&i| waits[i]).collect();
    while let Some(c) = work.pop() {
        for &p in &callers[c] {
            if !waits[p] {
                waits[p] = true;
                work.push(p);
            }
        }
    }
    for (i, r) in routines.iter_mut().enumerate() {
        r.waits = waits[i];
        let handler_waits = match &mut r.error {
            Some(h) => mark_block(h, &waits, false),
            None => false,
        };
        mark_block(&mut r.body, &waits, handler_waits);
    }
}

/// Visits every statement of `b`, nested ones included.
fn walk(b: &[Stmt], visit: &mut impl FnMut(&Stmt)) {
    for s in b {
        visit(s);
        for inner in blocks(&s.kind) {
            walk(inner, visit);
        }
    }
}

/// The blocks a statement holds.
fn blocks(k: &StmtKind) -> Vec<&[Stmt]> {
    match k {
        StmtKind::If(branches, otherwise) => branches.iter().map(|(_, b)| b.as_slice()).chain(otherwise.as_deref()).collect(),
        StmtKind::For { body, .. } | StmtKind::While(_, body) => vec![body.as_slice()],
        StmtKind::Test(_, cases, default) => cases.iter().map(|(_, b)| b.as_slice()).chain(default.as_deref()).collect(),
        _ => Vec::new(),
    }
}

/// Marks the statements of `b`; true when one of them holds a wait.
fn mark_block(b: &mut [Stmt], waits: &[bool], handler_waits: bool) -> bool {
    let mut any = false;
    for s in b {
        any |= mark_stmt(s, waits, handler_waits);
    }
    any
}

fn mark_stmt(s: &mut Stmt, waits: &[bool], handler_waits: bool) -> bool {
    let (inner, compound) = match &mut s.kind {
        StmtKind::If(branches, otherwise) => {
            let mut any = false;
            for (_, b) in branches.iter_mut() {
                any |= mark_block(b, waits, handler_waits);
            }
            if let Some(b) = otherwise {
                any |= mark_block(b, waits, handler_waits);
            }
            (any, true)
        }
        StmtKind::For { body, .. } | StmtKind::While(_, body) => (mark_block(body, waits, handler_waits), true),
        StmtKind::Test(_, cases, default) => {
            let mut any = false;
            for (_, b) in cases.iter_mut() {
                any |= mark_block(b, waits, handler_waits);
            }
            if let Some(b) = default {
                any |= mark_block(b, waits, handler_waits);
            }
            (any, true)
        }
        StmtKind::Builtin(i, _) => (i.waits(), false),
        StmtKind::User(r, _) => (waits.get(*r as usize).copied().unwrap_or(true), false),
        _ => (false, false),
    };
    s.waits = inner || (compound && handler_waits);
    inner
}
