//! Flat code for the number and truth expressions a task evaluates every controller cycle:
//! the background force task's sums (`n_force{1} := n_frame{1} * n_fbase{1} + ...`), its
//! analog or test-signal readings and its band test over twelve comparisons. The tree
//! walk of `eval` and `fast` pays a call, a match and a `Result` per node; here an
//! expression compiled when the program is loaded runs as a list of stack operations,
//! with one borrow of the shared persistents for the whole expression.
//!
//! The code gives the value the general evaluator gives, or nothing: a datum that is not
//! of the type the operation needs, an element out of bounds, a division by zero or a
//! test signal that no TestSignDefine defined yields `None`, and the caller evaluates the
//! expression the general way, which raises what is to be raised. Nothing here has side
//! effects, and the operations run in the tree's order (RAPID evaluates both operands of
//! every operator), so the numbers are the same to the last bit. The commonest shapes are
//! fused into single steps (two elements and their operator; an element product added to,
//! or an element comparison ORed with, what is below on the stack): the same arithmetic
//! in the same order, with fewer dispatches.

use super::ast::{BinOp, UnOp};
use super::builtins::Func;
use super::code::{Arg, Expr, Root};
use super::exec::{Frame, Task};
use super::value::{Opaque, Value};
use super::world::{ClockKey, World};

/// Deepest operand stack a compiled expression may need; deeper ones are not compiled.
const MAX_STACK: usize = 16;

/// One stack operation. Truth values are 1.0 and 0.0 on the stack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Op {
    /// Push a number (or a truth value as 1 or 0).
    Const(f64),
    /// Push a num datum.
    Num(Slot),
    /// Push element `k` (1-based) of num array data.
    NumElem(Slot, u32),
    /// Push a bool datum.
    Bool(Slot),
    /// Push element `k` (1-based) of bool array data.
    BoolElem(Slot, u32),
    /// Push `AInput` of the system signal with this handle.
    AInput(u64),
    /// Push `TestSignRead` of this channel.
    TestSign(i64),
    /// Push `ClkRead` of the clock datum (the background task reads its cycle time so).
    ClkRead(Slot),
    /// Arithmetic on the top two.
    Add,
    /// `a - b`.
    Sub,
    /// `a * b`.
    Mul,
    /// `a / b`, no code for a zero divisor.
    Div,
    /// `-a`.
    Neg,
    /// `Abs(a)`.
    Abs,
    /// Comparisons of the top two numbers.
    Lt,
    /// `<=`.
    Le,
    /// `>`.
    Gt,
    /// `>=`.
    Ge,
    /// `x{i} OP y{j}` of two num elements in one step: the products of the background
    /// task's frame rotation and the comparisons of its band test.
    Elems(Slot, u32, Slot, u32, Pair),
    /// `AInput(signal) * c`: the scaled analog reading.
    AInputTimes(u64, f64),
    /// `a + x{i} * y{j}` with `a` on the stack: the sums of the frame rotation's rows.
    AddElems(Slot, u32, Slot, u32),
    /// `a OR x{i} CMP y{j}` with `a` on the stack: the band test's chain of comparisons.
    OrElems(Slot, u32, Slot, u32, Pair),
    /// Logic on the top two truth values.
    And,
    /// `OR`.
    Or,
    /// `XOR`.
    Xor,
    /// `NOT a`.
    Not,
}

/// Where a datum of the code is: its area (0 the routine's locals, 1 the task data, 2 the
/// shared persistents) and its slot there, so that a read indexes an array of the three
/// areas instead of matching on the kind of root.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Slot {
    /// 0 locals, 1 task data, 2 persistents.
    pub area: u8,
    /// The slot in the area.
    pub index: u32,
}

/// The slot of a data root the code reads (None for ERRNO, which the code does not read).
pub(super) fn slot_of(r: Root) -> Option<Slot> {
    Some(match r {
        Root::Local(s) => Slot { area: 0, index: s },
        Root::Task(s) => Slot { area: 1, index: s },
        Root::Pers(s) => Slot { area: 2, index: s },
        Root::ErrNo => return None,
    })
}

/// The operator of [`Op::Elems`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Pair {
    /// `a * b`.
    Mul,
    /// `a < b`.
    Lt,
    /// `a <= b`.
    Le,
    /// `a > b`.
    Gt,
    /// `a >= b`.
    Ge,
}

/// A compiled expression.
#[derive(Debug, Clone, PartialEq)]
pub struct Code {
    /// The operations in order.
    pub ops: Box<[Op]>,
    /// The result is a truth value (else a number).
    pub truth: bool,
}

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Num,
    Truth,
}

/// Compiles `e`, when it is an arithmetic or truth expression over literals, data,
/// elements at literal indices, `Abs`, `AInput` of a system signal, `TestSignRead` of a
/// literal channel and `ClkRead` of clock data (a bare datum or literal is not worth it:
/// the general path reads it in one step).
pub fn compile(e: &Expr) -> Option<Code> {
    if matches!(e, Expr::Lit(_) | Expr::Data(_)) {
        return None;
    }
    let mut ops = Vec::new();
    let truth = match kind_of(e)? {
        Kind::Truth => true,
        Kind::Num => false,
    };
    let want = if truth { Kind::Truth } else { Kind::Num };
    let depth = emit(e, want, &mut ops)?;
    (depth <= MAX_STACK).then(|| Code { ops: ops.into_boxed_slice(), truth })
}

/// The kind an expression has when its operator decides it (None for a bare datum).
fn kind_of(e: &Expr) -> Option<Kind> {
    match e {
        Expr::Lit(Value::Num(_)) | Expr::Elem(..) => Some(Kind::Num),
        Expr::Lit(Value::Bool(_)) => Some(Kind::Truth),
        Expr::Bin(BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div, ..) | Expr::Un(UnOp::Neg, _) => Some(Kind::Num),
        Expr::Builtin(Func::Abs | Func::AInput | Func::TestSignRead | Func::ClkRead, _) => Some(Kind::Num),
        Expr::Bin(BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::And | BinOp::Or | BinOp::Xor, ..) | Expr::Un(UnOp::Not, _) => Some(Kind::Truth),
        _ => None,
    }
}

/// Appends the operations of `e` as a value of kind `want`; returns the stack depth it
/// needs, or None when `e` is outside what the code covers.
fn emit(e: &Expr, want: Kind, ops: &mut Vec<Op>) -> Option<usize> {
    let leaf = |op: Op, ops: &mut Vec<Op>| {
        ops.push(op);
        Some(1)
    };
    match (e, want) {
        (Expr::Lit(Value::Num(n)), Kind::Num) => leaf(Op::Const(*n), ops),
        (Expr::Lit(Value::Bool(b)), Kind::Truth) => leaf(Op::Const(if *b { 1.0 } else { 0.0 }), ops),
        (Expr::Data(r), Kind::Num) => leaf(Op::Num(slot_of(*r)?), ops),
        (Expr::Data(r), Kind::Truth) => leaf(Op::Bool(slot_of(*r)?), ops),
        (Expr::Elem(r, k), Kind::Num) => leaf(Op::NumElem(slot_of(*r)?, *k), ops),
        (Expr::Elem(r, k), Kind::Truth) => leaf(Op::BoolElem(slot_of(*r)?, *k), ops),
        (Expr::Builtin(Func::AInput, args), Kind::Num) => match single(args)? {
            Expr::Lit(Value::Opaque(Opaque::Signal, h)) => leaf(Op::AInput(*h), ops),
            _ => None,
        },
        (Expr::Builtin(Func::TestSignRead, args), Kind::Num) => match single(args)? {
            Expr::Lit(Value::Num(ch)) if ch.fract() == 0.0 && ch.abs() < 1e9 => leaf(Op::TestSign(*ch as i64), ops),
            _ => None,
        },
        (Expr::Builtin(Func::ClkRead, args), Kind::Num) => match single(args)? {
            Expr::Data(r) => leaf(Op::ClkRead(slot_of(*r)?), ops),
            _ => None,
        },
        (Expr::Builtin(Func::Abs, args), Kind::Num) => {
            let d = emit(single(args)?, Kind::Num, ops)?;
            ops.push(Op::Abs);
            Some(d)
        }
        (Expr::Un(UnOp::Neg, a), Kind::Num) => {
            let d = emit(a, Kind::Num, ops)?;
            ops.push(Op::Neg);
            Some(d)
        }
        (Expr::Un(UnOp::Not, a), Kind::Truth) => {
            let d = emit(a, Kind::Truth, ops)?;
            ops.push(Op::Not);
            Some(d)
        }
        (Expr::Bin(op, a, b), _) => {
            let (operands, op, result) = match op {
                BinOp::Add => (Kind::Num, Op::Add, Kind::Num),
                BinOp::Sub => (Kind::Num, Op::Sub, Kind::Num),
                BinOp::Mul => (Kind::Num, Op::Mul, Kind::Num),
                BinOp::Div => (Kind::Num, Op::Div, Kind::Num),
                BinOp::Lt => (Kind::Num, Op::Lt, Kind::Truth),
                BinOp::Le => (Kind::Num, Op::Le, Kind::Truth),
                BinOp::Gt => (Kind::Num, Op::Gt, Kind::Truth),
                BinOp::Ge => (Kind::Num, Op::Ge, Kind::Truth),
                BinOp::And => (Kind::Truth, Op::And, Kind::Truth),
                BinOp::Or => (Kind::Truth, Op::Or, Kind::Truth),
                BinOp::Xor => (Kind::Truth, Op::Xor, Kind::Truth),
                _ => return None,
            };
            if result != want {
                return None;
            }
            let start = ops.len();
            let da = emit(a, operands, ops)?;
            let mid = ops.len();
            let db = emit(b, operands, ops)?;
            // two leaves and the operator in one step where the pattern is that common
            if mid == start + 1 && ops.len() == mid + 1 {
                let pair = match op {
                    Op::Mul => Some(Pair::Mul),
                    Op::Lt => Some(Pair::Lt),
                    Op::Le => Some(Pair::Le),
                    Op::Gt => Some(Pair::Gt),
                    Op::Ge => Some(Pair::Ge),
                    _ => None,
                };
                let fused = match (ops[start], ops[mid], pair) {
                    (Op::NumElem(r, i), Op::NumElem(q, j), Some(p)) => Some(Op::Elems(r, i, q, j, p)),
                    (Op::AInput(h), Op::Const(c), Some(Pair::Mul)) => Some(Op::AInputTimes(h, c)),
                    _ => None,
                };
                if let Some(f) = fused {
                    ops.truncate(start);
                    ops.push(f);
                    return Some(1);
                }
            }
            // an element product added, or an element comparison ORed, to what is below
            if ops.len() == mid + 1 {
                let fused = match (ops[mid], op) {
                    (Op::Elems(r, i, q, j, Pair::Mul), Op::Add) => Some(Op::AddElems(r, i, q, j)),
                    (Op::Elems(r, i, q, j, p), Op::Or) if p != Pair::Mul => Some(Op::OrElems(r, i, q, j, p)),
                    _ => None,
                };
                if let Some(f) = fused {
                    ops[mid] = f;
                    return Some(da);
                }
            }
            ops.push(op);
            Some(da.max(db + 1))
        }
        _ => None,
    }
}

/// The sole positional argument of a built-in call, if that is all it has.
fn single(args: &[Arg]) -> Option<&Expr> {
    match args {
        [Arg { name: None, value: Some(v), .. }] => Some(&v.e),
        _ => None,
    }
}

impl<'w> Task<'w> {
    /// Runs compiled code: the number (a truth value as 1 or 0), or None where the general
    /// evaluator must decide (see the module comment).
    pub(super) fn run_flat(&self, f: &Frame, code: &Code) -> Option<f64> {
        let w = self.world.borrow();
        eval(code, [&f.locals, &self.data, &w.pers], &w, self.index, self.at.0)
    }
}

/// [`Task::run_flat`] on the data areas `areas` (locals, task data, persistents) of task
/// `task` running routine `routine` (for its clocks).
pub(super) fn eval(code: &Code, areas: [&[Value]; 3], w: &World, task: usize, routine: u32) -> Option<f64> {
    let slot = |r: Slot| -> Option<&Value> { areas[usize::from(r.area)].get(r.index as usize) };
    let elem = |r: Slot, k: u32| match slot(r) {
        Some(Value::Arr(a)) => match a.get((k as usize).wrapping_sub(1)) {
            Some(Value::Num(n)) => Some(*n),
            _ => None,
        },
        _ => None,
    };
    let mut st = [0.0f64; MAX_STACK];
    let mut sp = 0usize;
    for op in code.ops.iter() {
        let pushed = match *op {
            Op::Const(n) => n,
            Op::NumElem(r, k) => match slot(r) {
                Some(Value::Arr(a)) => match a.get((k as usize).wrapping_sub(1)) {
                    Some(Value::Num(n)) => *n,
                    _ => return None,
                },
                _ => return None,
            },
            Op::Num(r) => match slot(r) {
                Some(Value::Num(n)) => *n,
                _ => return None,
            },
            Op::Bool(r) => match slot(r) {
                Some(Value::Bool(b)) => f64::from(u8::from(*b)),
                _ => return None,
            },
            Op::BoolElem(r, k) => match slot(r) {
                Some(Value::Arr(a)) => match a.get((k as usize).wrapping_sub(1)) {
                    Some(Value::Bool(b)) => f64::from(u8::from(*b)),
                    _ => return None,
                },
                _ => return None,
            },
            Op::Elems(r, i, q, j, pair) => {
                let (a, b) = (elem(r, i)?, elem(q, j)?);
                compare(pair, a, b)
            }
            Op::AddElems(r, i, q, j) => {
                let (a, b) = (elem(r, i)?, elem(q, j)?);
                st[sp - 1] += a * b;
                continue;
            }
            Op::OrElems(r, i, q, j, pair) => {
                let (a, b) = (elem(r, i)?, elem(q, j)?);
                let c = compare(pair, a, b);
                let t = |c: bool| f64::from(u8::from(c));
                st[sp - 1] = t(st[sp - 1] != 0.0 || c != 0.0);
                continue;
            }
            Op::AInput(h) => w.signal(h),
            Op::AInputTimes(h, c) => w.signal(h) * c,
            Op::TestSign(ch) => w.test_signal(ch)?,
            Op::ClkRead(r) => {
                // the general path's type check, then the same clock key as `clock_key`
                let Some(Value::Opaque(Opaque::Clock, _)) = slot(r) else { return None };
                let key = match r.area {
                    0 => ClockKey::Local(task, r.index, routine),
                    1 => ClockKey::Task(task, r.index),
                    _ => ClockKey::Pers(r.index),
                };
                w.clock_read(key)
            }
            Op::Neg => {
                st[sp - 1] = -st[sp - 1];
                continue;
            }
            Op::Abs => {
                st[sp - 1] = st[sp - 1].abs();
                continue;
            }
            Op::Not => {
                st[sp - 1] = 1.0 - st[sp - 1];
                continue;
            }
            binary => {
                sp -= 1;
                let (a, b) = (st[sp - 1], st[sp]);
                let t = |c: bool| f64::from(u8::from(c));
                st[sp - 1] = match binary {
                    Op::Add => a + b,
                    Op::Sub => a - b,
                    Op::Mul => a * b,
                    Op::Div if b != 0.0 => a / b,
                    Op::Div => return None,
                    Op::Lt => t(a < b),
                    Op::Le => t(a <= b),
                    Op::Gt => t(a > b),
                    Op::Ge => t(a >= b),
                    Op::And => t(a != 0.0 && b != 0.0),
                    Op::Or => t(a != 0.0 || b != 0.0),
                    _ => t((a != 0.0) != (b != 0.0)),
                };
                continue;
            }
        };
        st[sp] = pushed;
        sp += 1;
    }
    (sp == 1).then_some(st[0])
}

/// `a OP b` of [`Op::Elems`]: the product, or the comparison as 1 or 0.
fn compare(pair: Pair, a: f64, b: f64) -> f64 {
    let t = |c: bool| f64::from(u8::from(c));
    match pair {
        Pair::Mul => a * b,
        Pair::Lt => t(a < b),
        Pair::Le => t(a <= b),
        Pair::Gt => t(a > b),
        Pair::Ge => t(a >= b),
    }
}
