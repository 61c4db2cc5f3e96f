//! Straight runs of number assignments: consecutive statements `x := e` and `x{k} := e`
//! whose value has flat code (`flat`) and whose place is a num datum or an element at a
//! literal index. The background force task's routine is mostly such a run (six readings,
//! six rotated components); one statement at a time, each paid for the statement
//! dispatch, the cycle budget, a borrow of the shared persistents and the look-up of its
//! place. A run takes them in one loop.
//!
//! A run is what the statements one by one do: the same values in the same order (each
//! statement sees the ones before it), the same statement count against the cycle's
//! budget, and the task's position at the last statement done. Where a value has no flat
//! result or the place is not a num (see `flat`), the run stops before that statement,
//! which the block then runs the general way, with its error and handler if it raises.

use super::ast::Storage;
use super::code::{Data, Expr, PlaceRef, Step, Stmt, StmtKind};
use super::exec::{Frame, Task};
use super::flat::{self, Slot};
use super::value::Value;

/// Where a run's assignment stores its number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Store {
    /// The datum.
    pub slot: Slot,
    /// Element, 1-based; 0 for the datum itself.
    pub elem: u32,
}

/// The store of an assignment's place, when it is one a run takes: a datum that is not a
/// constant, or one of its elements at a whole literal index.
fn store_of(place: &PlaceRef, task_data: &[Data]) -> Option<Store> {
    let elem = match place.steps.as_slice() {
        [] => 0,
        [Step::Index(idx)] => match idx.as_slice() {
            [super::code::PExpr { e: Expr::Lit(Value::Num(k)), .. }] => u32::try_from(super::eval::whole_index(*k)?).ok()?,
            _ => return None,
        },
        _ => return None,
    };
    if elem == 0 && !place.steps.is_empty() {
        return None;
    }
    let slot = flat::slot_of(place.root)?;
    if slot.area == 1 && task_data.get(slot.index as usize).is_none_or(|d| d.storage == Storage::Const) {
        return None;
    }
    Some(Store { slot, elem })
}

/// The store of `s` when a run may take it.
fn runnable(s: &Stmt, task_data: &[Data]) -> Option<Store> {
    match &s.kind {
        StmtKind::Assign(place, value) if value.flat.as_deref().is_some_and(|c| !c.truth) => store_of(place, task_data),
        _ => None,
    }
}

/// Sets [`Stmt::run`] and [`Stmt::store`] in every block of `body`: at each statement the
/// length of the run that starts there (0 where none does: a run is two statements or
/// more).
pub fn mark(body: &mut [Stmt], task_data: &[Data]) {
    let mut next = 0u32;
    for s in body.iter_mut().rev() {
        s.store = runnable(s, task_data);
        next = if s.store.is_some() { next + 1 } else { 0 };
        s.run = next;
        match &mut s.kind {
            StmtKind::If(branches, otherwise) => {
                for (_, b) in branches.iter_mut() {
                    mark(b, task_data);
                }
                if let Some(b) = otherwise {
                    mark(b, task_data);
                }
            }
            StmtKind::For { body, .. } | StmtKind::While(_, body) => mark(body, task_data),
            StmtKind::Test(_, cases, default) => {
                for (_, b) in cases.iter_mut() {
                    mark(b, task_data);
                }
                if let Some(b) = default {
                    mark(b, task_data);
                }
            }
            _ => {}
        }
    }
    for s in body.iter_mut() {
        if s.run < 2 {
            s.run = 0;
        }
    }
}

impl<'w> Task<'w> {
    /// Runs the run `stmts` (every one with a store) as far as it goes; returns how many
    /// statements it completed. The caller has counted none of them against the budget,
    /// and leaves the rest to the statement-by-statement path.
    pub(super) fn run_straight(&mut self, f: &mut Frame, stmts: &[Stmt]) -> usize {
        let world = self.world.clone();
        let mut w = world.borrow_mut();
        let mut done = 0usize;
        for s in stmts {
            let (Some(store), StmtKind::Assign(_, value)) = (s.store, &s.kind) else { break };
            let Some(code) = value.flat.as_deref() else { break };
            let Some(n) = flat::eval(code, [&f.locals, &self.data, &w.pers], &w, self.index, self.at.0) else { break };
            let area: &mut [Value] = match store.slot.area {
                0 => &mut f.locals,
                1 => &mut self.data,
                _ => &mut w.pers,
            };
            let target = match area.get_mut(store.slot.index as usize) {
                Some(v) if store.elem == 0 => Some(v),
                Some(Value::Arr(a)) => a.get_mut(store.elem as usize - 1),
                _ => None,
            };
            match target {
                Some(Value::Num(x)) => *x = n,
                _ => break,
            }
            done += 1;
        }
        drop(w);
        if let Some(last) = done.checked_sub(1).map(|k| &stmts[k]) {
            self.statements += done as u64;
            self.at.1 = last.pos;
            self.here.set((f.routine, last.pos.line));
        }
        done
    }
}
