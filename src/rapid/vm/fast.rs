//! Numeric fast paths of the evaluator: the background force task evaluates some hundred
//! number and truth expressions every controller cycle (`n_force{1} := n_frame{1} *
//! n_fbase{1} + ...`, a band test over twelve comparisons), and the general evaluator
//! builds a `Value` per operand, a key list per indexed read or write, and argument lists
//! per built-in call. Here numbers stay `f64` and truth values `bool`; whatever is not a
//! number (or not a truth value) where one is expected takes the general path, which gives
//! the same value or raises the same error, so the fast paths change speed only.

use super::ast::{BinOp, Pos, UnOp};
use super::builtins::Func;
use super::code::{Arg, Expr, PlaceRef, Root, Step};
use super::exec::{Fault, Frame, Task};
use super::value::Value;

/// The sole positional argument of a built-in call, if that is all it has.
fn single(args: &[Arg]) -> Option<&Expr> {
    match args {
        [Arg { name: None, value: Some(v), .. }] => Some(&v.e),
        _ => None,
    }
}

impl<'w> Task<'w> {
    /// The handle of the signal an AInput argument names: a signal of the system (loaded
    /// as a constant) or signal data.
    fn signal_arg(&self, f: &Frame, e: &Expr) -> Option<u64> {
        let pick = |v: &Value| match v {
            Value::Opaque(super::value::Opaque::Signal, h) => Some(*h),
            _ => None,
        };
        match e {
            Expr::Lit(v) => pick(v),
            Expr::Data(root) => self.with_root(f, *root, pick),
            _ => None,
        }
    }

    /// Element `i` (1-based) of num array data, if it is one.
    fn elem(&self, f: &Frame, root: Root, i: usize) -> Option<f64> {
        self.with_root(f, root, |v| match v {
            Value::Arr(a) => a.get(i.wrapping_sub(1)).and_then(Value::num),
            _ => None,
        })
    }

    /// The value of an arithmetic expression over numbers, or None when a part of it is not
    /// a number read without side effects (a literal, data, an element, `Abs`, a test signal
    /// or analog input), an index is not whole, or a division is by zero: the caller then
    /// evaluates it the general way, which raises what is to be raised. Nothing here changes
    /// state, so evaluating again is safe.
    pub(super) fn try_num(&self, f: &Frame, e: &Expr) -> Option<f64> {
        use BinOp::*;
        match e {
            Expr::Lit(Value::Num(n)) => Some(*n),
            Expr::Data(root) => self.with_root(f, *root, Value::num),
            Expr::Elem(root, k) => self.elem(f, *root, *k as usize),
            Expr::Index(inner, idx) if idx.len() == 1 => {
                let Expr::Data(root) = **inner else { return None };
                let i = super::eval::whole_index(self.try_num(f, &idx[0])?)?;
                self.with_root(f, root, |v| match v {
                    Value::Arr(a) => a.get(i - 1).and_then(Value::num),
                    _ => None,
                })
            }
            Expr::Bin(op @ (Add | Sub | Mul | Div), a, b) => {
                let x = self.try_num(f, a)?;
                let y = self.try_num(f, b)?;
                match op {
                    Add => Some(x + y),
                    Sub => Some(x - y),
                    Mul => Some(x * y),
                    _ => (y != 0.0).then(|| x / y),
                }
            }
            Expr::Un(UnOp::Neg, a) => Some(-self.try_num(f, a)?),
            Expr::Builtin(Func::Abs, args) => Some(self.try_num(f, single(args)?)?.abs()),
            Expr::Builtin(Func::TestSignRead, args) => self.world.borrow().test_signal(self.try_num(f, single(args)?)? as i64),
            Expr::Builtin(Func::AInput, args) => Some(self.world.borrow().signal(self.signal_arg(f, single(args)?)?)),
            _ => None,
        }
    }

    /// Evaluates an expression where a num is required.
    pub(super) fn fnum(&mut self, f: &mut Frame, e: &Expr, pos: Pos) -> Result<f64, Fault> {
        use BinOp::*;
        match e {
            Expr::Lit(Value::Num(n)) => return Ok(*n),
            Expr::Data(root) => {
                if let Some(n) = self.with_root(f, *root, Value::num) {
                    return Ok(n);
                }
            }
            Expr::Elem(root, k) => {
                if let Some(n) = self.elem(f, *root, *k as usize) {
                    return Ok(n);
                }
            }
            Expr::Index(inner, idx) if idx.len() == 1 => {
                if let Expr::Data(root) = **inner {
                    let i = self.index(f, &idx[0], pos)?;
                    let got = self.with_root(f, root, |v| match v {
                        Value::Arr(a) => a.get(i.wrapping_sub(1)).and_then(Value::num),
                        _ => None,
                    });
                    if let Some(n) = got {
                        return Ok(n);
                    }
                }
            }
            // Division keeps the general path's ERR_DIVZERO.
            Expr::Bin(op @ (Add | Sub | Mul), a, b) => {
                let x = self.fnum(f, a, pos)?;
                let y = self.fnum(f, b, pos)?;
                return Ok(match op {
                    Add => x + y,
                    Sub => x - y,
                    _ => x * y,
                });
            }
            Expr::Bin(Div, a, b) => {
                let x = self.fnum(f, a, pos)?;
                let y = self.fnum(f, b, pos)?;
                if y != 0.0 {
                    return Ok(x / y);
                }
            }
            Expr::Un(UnOp::Neg, a) => return Ok(-self.fnum(f, a, pos)?),
            Expr::Builtin(Func::Abs, args) => {
                if let Some(a) = single(args) {
                    return Ok(self.fnum(f, a, pos)?.abs());
                }
            }
            Expr::Builtin(Func::TestSignRead, args) => {
                if let Some(a) = single(args) {
                    let ch = self.fnum(f, a, pos)?;
                    if let Some(v) = self.world.borrow().test_signal(ch as i64) {
                        return Ok(v);
                    }
                }
            }
            Expr::Builtin(Func::AInput, args) => {
                if let Some(h) = single(args).and_then(|a| self.signal_arg(f, a)) {
                    return Ok(self.world.borrow().signal(h));
                }
            }
            _ => {}
        }
        if let Expr::Builtin(func, args) = e {
            // Not through `ev`, which sends these built-ins here.
            let v = self.func(f, *func, args, pos)?;
            return v.num().ok_or_else(|| self.fatal(pos, format!("a num is expected here, not a {}", v.type_name()), "use a numeric expression"));
        }
        self.ev_num(f, e, pos)
    }

    /// Evaluates an expression where a bool is required.
    pub(super) fn fcond(&mut self, f: &mut Frame, e: &Expr, pos: Pos) -> Result<bool, Fault> {
        use BinOp::*;
        match e {
            Expr::Lit(Value::Bool(b)) => return Ok(*b),
            Expr::Data(root) => {
                if let Some(b) = self.with_root(f, *root, Value::bool) {
                    return Ok(b);
                }
            }
            // Both operands are evaluated, as RAPID does (no short circuit).
            Expr::Bin(op @ (And | Or | Xor), a, b) => {
                let x = self.fcond(f, a, pos)?;
                let y = self.fcond(f, b, pos)?;
                return Ok(match op {
                    And => x && y,
                    Or => x || y,
                    _ => x != y,
                });
            }
            Expr::Bin(op @ (Lt | Le | Gt | Ge), a, b) if numeric(a) && numeric(b) => {
                let x = self.fnum(f, a, pos)?;
                let y = self.fnum(f, b, pos)?;
                return Ok(match op {
                    Lt => x < y,
                    Le => x <= y,
                    Gt => x > y,
                    _ => x >= y,
                });
            }
            Expr::Un(UnOp::Not, a) => return Ok(!self.fcond(f, a, pos)?),
            _ => {}
        }
        let v = self.ev(f, e, pos)?;
        v.bool().ok_or_else(|| self.fatal(pos, format!("a bool is expected here, not a {}", v.type_name()), "use a condition"))
    }

    /// `x := v` and `x{k} := v` with a literal `k`, for a num `v` into a num VAR, PERS or
    /// parameter: written in place, true when done. Anything else (a CONST, an index out of
    /// bounds, another type) is left to [`Self::assign_num`] and the general assignment,
    /// which raise what is to be raised. The background task's every assignment is this.
    pub(super) fn store_num(&mut self, f: &mut Frame, place: &PlaceRef, v: f64) -> bool {
        let k = match place.steps.as_slice() {
            [] => 0,
            [Step::Index(idx)] => match idx.as_slice() {
                [super::code::PExpr { e: Expr::Lit(Value::Num(k)), .. }] => match super::eval::whole_index(*k) {
                    Some(k) => k,
                    None => return false,
                },
                _ => return false,
            },
            _ => return false,
        };
        let put = |slot: &mut Value| {
            let target = if k == 0 {
                Some(slot)
            } else {
                match slot {
                    Value::Arr(a) => a.get_mut(k - 1),
                    _ => None,
                }
            };
            match target {
                Some(Value::Num(x)) => {
                    *x = v;
                    true
                }
                _ => false,
            }
        };
        match place.root {
            Root::Local(s) => f.locals.get_mut(s as usize).is_some_and(put),
            Root::Task(s) => self.prog.task_data[s as usize].storage != super::ast::Storage::Const && self.data.get_mut(s as usize).is_some_and(put),
            Root::Pers(s) => self.world.borrow_mut().pers.get_mut(s as usize).is_some_and(put),
            Root::ErrNo => false,
        }
    }

    /// `x := v` and `x{i} := v` for a num `v` into a num: written in place without a key
    /// list. Returns `v` back when the place is not of that form (or the index or the data
    /// is not what the fast path handles), for the general assignment to handle, errors
    /// included.
    pub(super) fn assign_num(&mut self, f: &mut Frame, place: &PlaceRef, v: f64) -> Result<Option<f64>, Fault> {
        if matches!(place.root, Root::ErrNo) {
            return Ok(Some(v));
        }
        if let Root::Task(s) = place.root {
            if self.prog.task_data[s as usize].storage == super::ast::Storage::Const {
                return Ok(Some(v));
            }
        }
        let i = match place.steps.as_slice() {
            [] => None,
            [Step::Index(idx)] if idx.len() == 1 => Some(match &idx[0].e {
                Expr::Lit(Value::Num(k)) if super::eval::whole_index(*k).is_some() => *k as usize,
                e => self.index(f, e, idx[0].pos)?,
            }),
            _ => return Ok(Some(v)),
        };
        let write = |slot: &mut Value| {
            let target = match i {
                None => Some(slot),
                Some(i) => match slot {
                    Value::Arr(a) => a.get_mut(i.wrapping_sub(1)),
                    _ => None,
                },
            };
            match target {
                Some(t @ Value::Num(_)) => {
                    *t = Value::Num(v);
                    true
                }
                _ => false,
            }
        };
        let done = match place.root {
            Root::Local(s) => write(&mut f.locals[s as usize]),
            Root::Task(s) => write(&mut self.data[s as usize]),
            Root::Pers(s) => write(&mut self.world.borrow_mut().pers[s as usize]),
            Root::ErrNo => false,
        };
        Ok(if done { None } else { Some(v) })
    }
}

/// True for an expression whose value can only be a num when it is one at all: a literal,
/// data, an element, arithmetic and numeric built-ins (not a record operator's operands).
fn numeric(e: &Expr) -> bool {
    match e {
        Expr::Lit(v) => matches!(v, Value::Num(_)),
        Expr::Data(_) | Expr::Elem(..) | Expr::Index(..) | Expr::Comp(..) => true,
        Expr::Bin(BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div, a, b) => numeric(a) && numeric(b),
        Expr::Un(UnOp::Neg, a) => numeric(a),
        Expr::Builtin(Func::Abs | Func::TestSignRead | Func::AInput | Func::ClkRead, _) => true,
        _ => false,
    }
}
