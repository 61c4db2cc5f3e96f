//! Expression evaluation: operators (RAPID kernel, "Expressions"), data access by path and
//! assignment; the built-in functions are in `funcs`. Orientations are quaternions
//! `[q1, q2, q3, q4]` with q1 the scalar part.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion};

use super::ast::{BinOp, Pos, UnOp};
use super::builtins::{errno, Func};
use super::code::{Arg, Expr, PExpr, PlaceRef, Root, Step};
use super::exec::{run_now, Fault, Frame, Task};
use super::value::{self, Value, JOINTTARGET, ROBJOINT};

/// A step of a data path with its indices evaluated.
enum Key<'a> {
    Comp(&'a str),
    Index(Vec<usize>),
}

/// The required and optional arguments of a built-in call: a view of the call's argument
/// list, without a list of its own (built-ins run every cycle in the background task, and
/// most take one or two arguments).
pub struct Args<'a> {
    args: &'a [Arg],
}

impl<'a> Args<'a> {
    /// Views `args`.
    pub fn of(args: &'a [Arg]) -> Args<'a> {
        Args { args }
    }

    /// The required arguments in order (a required argument without a value cannot be
    /// written, so each has one).
    pub fn reqs(&self) -> impl Iterator<Item = &'a PExpr> + 'a {
        self.args.iter().filter(|a| a.name.is_none()).filter_map(|a| a.value.as_ref())
    }

    /// Required argument `i` (0-based).
    pub fn req(&self, i: usize) -> Option<&'a PExpr> {
        self.reqs().nth(i)
    }

    /// The optional arguments: lowercase name and value (None for a switch).
    pub fn opts(&self) -> impl Iterator<Item = (&'a str, Option<&'a PExpr>)> + 'a {
        self.args.iter().filter_map(|a| a.name.as_deref().map(|n| (n, a.value.as_ref())))
    }

    /// True when the switch or optional argument `name` was given.
    pub fn has(&self, name: &str) -> bool {
        self.opts().any(|(n, _)| n == name)
    }

    /// The value expression of optional argument `name`.
    pub fn get(&self, name: &str) -> Option<&'a PExpr> {
        self.opts().find(|(n, _)| *n == name).and_then(|(_, v)| v)
    }
}

/// `n` as a 1-based array index, when it is a whole number from 1 to 1e9 (compared through
/// an integer: `fract` is a library call on this target, and indices are read every cycle).
pub fn whole_index(n: f64) -> Option<usize> {
    if (1.0..=1.0e9).contains(&n) {
        let i = n as usize;
        if i as f64 == n {
            return Some(i);
        }
    }
    None
}

/// A pose value as an isometry (mm, quaternion normalised).
pub fn iso_of(v: &Value) -> Option<Isometry3<f64>> {
    let t = value::nums(value::field(v, 0)?)?;
    let q = value::nums(value::field(v, 1)?)?;
    let quat = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
    Some(Isometry3::from_parts(Translation3::new(t[0], t[1], t[2]), quat))
}

/// The `[q1..q4]` of a rotation.
pub fn quat_of(r: &UnitQuaternion<f64>) -> [f64; 4] {
    [r.w, r.i, r.j, r.k]
}

/// Replaces the trans and rot of a robtarget or pose value by `iso`.
pub fn with_iso(mut v: Value, iso: &Isometry3<f64>) -> Value {
    if let Value::Rec(_, f) = &mut v {
        let t = iso.translation.vector;
        f[0] = value::pos([t.x, t.y, t.z]);
        f[1] = value::orient(quat_of(&iso.rotation));
    }
    v
}

/// A frame `uframe * oframe` of a wobjdata value.
pub fn wobj_frame(w: &Value) -> Option<Isometry3<f64>> {
    Some(iso_of(value::field(w, 3)?)? * iso_of(value::field(w, 4)?)?)
}

/// The tool frame of a tooldata value.
pub fn tool_frame(t: &Value) -> Option<Isometry3<f64>> {
    iso_of(value::field(t, 1)?)
}


impl<'w> Task<'w> {
    /// Evaluates an expression.
    pub fn eval(&mut self, f: &mut Frame, e: &PExpr) -> Result<Value, Fault> {
        if let Some(code) = &e.flat {
            if let Some(v) = self.run_flat(f, code) {
                return Ok(if code.truth { Value::Bool(v != 0.0) } else { Value::Num(v) });
            }
        }
        self.ev(f, &e.e, e.pos)
    }

    /// Evaluates to a number.
    pub fn num(&mut self, f: &mut Frame, e: &PExpr) -> Result<f64, Fault> {
        if let Some(code) = e.flat.as_deref().filter(|c| !c.truth) {
            if let Some(v) = self.run_flat(f, code) {
                return Ok(v);
            }
        }
        self.fnum(f, &e.e, e.pos)
    }

    /// Evaluates to a truth value.
    pub fn cond(&mut self, f: &mut Frame, e: &PExpr) -> Result<bool, Fault> {
        if let Some(code) = e.flat.as_deref().filter(|c| c.truth) {
            if let Some(v) = self.run_flat(f, code) {
                return Ok(v != 0.0);
            }
        }
        self.fcond(f, &e.e, e.pos)
    }

    pub(super) fn ev_num(&mut self, f: &mut Frame, e: &Expr, pos: Pos) -> Result<f64, Fault> {
        let v = self.ev(f, e, pos)?;
        v.num().ok_or_else(|| self.fatal(pos, format!("a num is expected here, not a {}", v.type_name()), "use a numeric expression"))
    }

    pub(super) fn ev(&mut self, f: &mut Frame, e: &Expr, pos: Pos) -> Result<Value, Fault> {
        // Arithmetic over numbers without a Value per operand (see `fast`).
        if let Expr::Bin(BinOp::Add | BinOp::Sub | BinOp::Mul | BinOp::Div, ..) = e {
            if let Some(n) = self.try_num(f, e) {
                return Ok(Value::Num(n));
            }
        }
        self.ev_general(f, e, pos)
    }

    /// [`Self::ev`] without the arithmetic fast path at the top, so that an expression it
    /// could not take is evaluated once more at most, not once per level.
    fn ev_general(&mut self, f: &mut Frame, e: &Expr, pos: Pos) -> Result<Value, Fault> {
        Ok(match e {
            Expr::Lit(v) => v.clone(),
            Expr::Data(root) => self.read(f, *root, &[], pos)?,
            // `a{i}` and `a.b.c` on a data name, the background task's every statement:
            // no key list, one look-up.
            Expr::Index(inner, idx) if idx.len() == 1 && matches!(**inner, Expr::Data(_)) => {
                let Expr::Data(root) = **inner else { unreachable!("matched above") };
                let i = self.index(f, &idx[0], pos)?;
                let got = self.with_root(f, root, |v| match v {
                    Value::Arr(e) => e.get(i - 1).cloned().ok_or(true),
                    _ => Err(false),
                });
                match got {
                    Ok(v) => v,
                    // out of bounds or not an array: the general path raises the error
                    Err(_) => return self.read(f, root, &[Key::Index(vec![i])], pos),
                }
            }
            Expr::Elem(root, k) => {
                let i = *k as usize;
                let got = self.with_root(f, *root, |v| match v {
                    Value::Arr(e) => e.get(i - 1).cloned().ok_or(true),
                    _ => Err(false),
                });
                match got {
                    Ok(v) => v,
                    Err(_) => return self.read(f, *root, &[Key::Index(vec![i])], pos),
                }
            }
            Expr::Comp(..) | Expr::Index(..) => {
                let mut keys = Vec::new();
                let root = self.path(f, e, pos, &mut keys)?;
                keys.reverse();
                self.read(f, root, &keys, pos)?
            }
            Expr::Agg(items) => Value::Agg(items.iter().map(|i| self.ev(f, i, pos)).collect::<Result<_, _>>()?),
            Expr::Un(op, inner) => {
                let v = self.ev(f, inner, pos)?;
                match (op, v) {
                    (UnOp::Neg, Value::Num(n)) => Value::Num(-n),
                    (UnOp::Plus, Value::Num(n)) => Value::Num(n),
                    (UnOp::Not, Value::Bool(b)) => Value::Bool(!b),
                    (UnOp::Neg, v) if matches!(v, Value::Rec(r, _) if std::ptr::eq(r, &value::POS)) => {
                        let n = value::nums(&v).unwrap_or_default();
                        value::pos([-n[0], -n[1], -n[2]])
                    }
                    (_, v) => return Err(self.fatal(pos, format!("operator {op:?} on a {}", v.type_name()), "check the operand's type")),
                }
            }
            Expr::Bin(op, a, b) => {
                // AND and OR evaluate both operands in RAPID (no short circuit), which only
                // matters for side effects a condition of the subset cannot have.
                let x = self.ev_general(f, a, pos)?;
                let y = self.ev_general(f, b, pos)?;
                self.binary(*op, x, y, pos)?
            }
            Expr::User(r, args) => {
                let (bound, _) = self.bind(f, *r, args, pos)?;
                let mut fut = self.call(*r, bound, pos);
                match run_now(fut.as_mut()) {
                    Some(res) => {
                        drop(fut);
                        res?.value.ok_or_else(|| self.fatal(pos, "a PROC called as a function", "call a FUNC in an expression"))?
                    }
                    None => {
                        drop(fut);
                        return Err(self.fatal(pos, "a FUNC that waits (a move or a wait inside a function)", "functions must not wait; use a PROC"));
                    }
                }
            }
            // The force task's readings: no argument lists (see `fast`).
            Expr::Builtin(Func::Abs | Func::TestSignRead | Func::AInput, _) => Value::Num(self.fnum(f, e, pos)?),
            Expr::Builtin(func, args) => self.func(f, *func, args, pos)?,
        })
    }

    /// Walks `Comp`/`Index` down to the data root, pushing keys outermost last.
    fn path<'e>(&mut self, f: &mut Frame, e: &'e Expr, pos: Pos, keys: &mut Vec<Key<'e>>) -> Result<Root, Fault> {
        match e {
            Expr::Data(r) => Ok(*r),
            Expr::Elem(r, k) => {
                keys.push(Key::Index(vec![*k as usize]));
                Ok(*r)
            }
            Expr::Comp(inner, c) => {
                keys.push(Key::Comp(c));
                self.path(f, inner, pos, keys)
            }
            Expr::Index(inner, idx) => {
                let mut is = Vec::with_capacity(idx.len());
                for i in idx {
                    is.push(self.index(f, i, pos)?);
                }
                keys.push(Key::Index(is));
                self.path(f, inner, pos, keys)
            }
            _ => Err(self.fatal(pos, "a component or element of a value that is not data", "take components of data names only")),
        }
    }

    pub(super) fn index(&mut self, f: &mut Frame, i: &Expr, pos: Pos) -> Result<usize, Fault> {
        let n = self.fnum(f, i, pos)?;
        match whole_index(n) {
            Some(i) => Ok(i),
            None => Err(self.raise(errno::ERR_OUTOFBND, pos, format!("array index {n} is not a whole number from 1"))),
        }
    }

    /// Runs `k` on the value of a data root, borrowing the shared persistents only for a
    /// PERS.
    pub(super) fn with_root<R>(&self, f: &Frame, root: Root, k: impl FnOnce(&Value) -> R) -> R {
        match root {
            Root::Local(s) => k(&f.locals[s as usize]),
            Root::Task(s) => k(&self.data[s as usize]),
            Root::Pers(s) => k(&self.world.borrow().pers[s as usize]),
            Root::ErrNo => k(&Value::Num(self.errno as f64)),
        }
    }

    fn read(&mut self, f: &Frame, root: Root, keys: &[Key], pos: Pos) -> Result<Value, Fault> {
        if keys.is_empty() {
            return Ok(self.with_root(f, root, Value::clone));
        }
        let world = self.world.clone();
        let w = world.borrow();
        let errno_value;
        let base: &Value = match root {
            Root::Local(s) => &f.locals[s as usize],
            Root::Task(s) => &self.data[s as usize],
            Root::Pers(s) => &w.pers[s as usize],
            Root::ErrNo => {
                errno_value = Value::Num(self.errno as f64);
                &errno_value
            }
        };
        let mut cur = base;
        for k in keys {
            cur = match walk(cur, k) {
                Ok(v) => v,
                Err(msg) => {
                    drop(w);
                    return Err(self.walk_error(pos, msg));
                }
            };
        }
        Ok(cur.clone())
    }

    fn walk_error(&mut self, pos: Pos, msg: WalkError) -> Fault {
        match msg {
            WalkError::Bound(m) => self.raise(errno::ERR_OUTOFBND, pos, m),
            WalkError::Shape(m) => self.fatal(pos, m, "check the data's type"),
        }
    }

    /// Assigns `v` to `place`, shaped like what is there.
    pub fn assign(&mut self, f: &mut Frame, place: &PlaceRef, v: Value) -> Result<(), Fault> {
        let mut keys = Vec::with_capacity(place.steps.len());
        for s in &place.steps {
            keys.push(match s {
                Step::Comp(c) => Key::Comp(c),
                Step::Index(idx) => {
                    let mut is = Vec::with_capacity(idx.len());
                    for i in idx {
                        is.push(self.index(f, &i.e, i.pos)?);
                    }
                    Key::Index(is)
                }
            });
        }
        let pos = place.pos;
        if let Root::Task(s) = place.root {
            if self.prog.task_data[s as usize].storage == super::ast::Storage::Const {
                return Err(self.fatal(pos, format!("assignment to the constant `{}`", self.prog.task_data[s as usize].name), "declare it VAR or PERS"));
            }
        }
        let world = self.world.clone();
        let mut w = world.borrow_mut();
        let mut errno_value = Value::Num(0.0);
        let base: &mut Value = match place.root {
            Root::Local(s) => &mut f.locals[s as usize],
            Root::Task(s) => &mut self.data[s as usize],
            Root::Pers(s) => &mut w.pers[s as usize],
            Root::ErrNo => &mut errno_value,
        };
        let mut cur = base;
        for k in &keys {
            cur = match walk_mut(cur, k) {
                Ok(v) => v,
                Err(m) => {
                    drop(w);
                    return Err(self.walk_error(pos, m));
                }
            };
        }
        match v.shaped_like(cur) {
            Ok(v) => *cur = v,
            Err(e) => {
                drop(w);
                return Err(self.fatal(pos, format!("assignment of {}", e.0), "assign a value of the data's type"));
            }
        }
        drop(w);
        if place.root == Root::ErrNo {
            return Err(self.fatal(pos, "assignment to ERRNO", "ERRNO is read-only"));
        }
        Ok(())
    }

    fn binary(&mut self, op: BinOp, x: Value, y: Value, pos: Pos) -> Result<Value, Fault> {
        use BinOp::*;
        Ok(match (op, &x, &y) {
            (Eq, _, _) => Value::Bool(eq(&x, &y)),
            (Ne, _, _) => Value::Bool(!eq(&x, &y)),
            (And, Value::Bool(a), Value::Bool(b)) => Value::Bool(*a && *b),
            (Or, Value::Bool(a), Value::Bool(b)) => Value::Bool(*a || *b),
            (Xor, Value::Bool(a), Value::Bool(b)) => Value::Bool(*a != *b),
            (Add, Value::Str(a), Value::Str(b)) => Value::Str(format!("{a}{b}").into()),
            (_, Value::Num(a), Value::Num(b)) => {
                let (a, b) = (*a, *b);
                match op {
                    Lt => Value::Bool(a < b),
                    Le => Value::Bool(a <= b),
                    Gt => Value::Bool(a > b),
                    Ge => Value::Bool(a >= b),
                    Add => Value::Num(a + b),
                    Sub => Value::Num(a - b),
                    Mul => Value::Num(a * b),
                    Div | IntDiv | Mod if b == 0.0 => return Err(self.raise(errno::ERR_DIVZERO, pos, "division by zero")),
                    Div => Value::Num(a / b),
                    IntDiv => Value::Num((a / b).trunc()),
                    Mod => Value::Num(a.trunc() % b.trunc()),
                    _ => return Err(self.fatal(pos, format!("{op:?} on two nums"), "check the operator")),
                }
            }
            (Add | Sub, Value::Rec(r, _), Value::Rec(s, _)) if std::ptr::eq(*r, &value::POS) && std::ptr::eq(*s, &value::POS) => {
                let (a, b) = (value::nums(&x).unwrap_or_default(), value::nums(&y).unwrap_or_default());
                let k = if op == Add { 1.0 } else { -1.0 };
                value::pos([a[0] + k * b[0], a[1] + k * b[1], a[2] + k * b[2]])
            }
            (Mul, Value::Rec(r, _), Value::Num(k)) if std::ptr::eq(*r, &value::POS) => {
                let a = value::nums(&x).unwrap_or_default();
                value::pos([a[0] * k, a[1] * k, a[2] * k])
            }
            (Mul, Value::Rec(r, _), Value::Rec(s, _)) if std::ptr::eq(*r, &value::ORIENT) && std::ptr::eq(*s, &value::ORIENT) => {
                let (a, b) = (value::nums(&x).unwrap_or_default(), value::nums(&y).unwrap_or_default());
                let q = Quaternion::new(a[0], a[1], a[2], a[3]) * Quaternion::new(b[0], b[1], b[2], b[3]);
                value::orient([q.w, q.i, q.j, q.k])
            }
            _ => return Err(self.fatal(pos, format!("operator {op:?} on a {} and a {}", x.type_name(), y.type_name()), "check the operands' types")),
        })
    }

}


/// A jointtarget of joint angles (degrees); a seventh angle goes to `eax_a`.
pub fn joint_target(q: &[f64]) -> Value {
    let mut v = super::value::Ty::Rec(&JOINTTARGET).default_value();
    if let Value::Rec(_, f) = &mut v {
        f[0] = value::rec(&ROBJOINT, (0..6).map(|i| Value::Num(q.get(i).copied().unwrap_or(0.0))).collect());
        if let Value::Rec(_, e) = &mut f[1] {
            for (i, x) in e.iter_mut().enumerate() {
                *x = Value::Num(if i == 0 { q.get(6).copied().unwrap_or(9e9) } else { 9e9 });
            }
        }
    }
    v
}

/// The joint angles (degrees) of a jointtarget; `eax_a` as a seventh when it is set.
pub fn joint_values(v: &Value) -> Option<Vec<f64>> {
    let mut q = value::nums(value::field(v, 0)?)?;
    let e = value::nums(value::field(v, 1)?)?;
    if e[0] < 8.9e9 {
        q.push(e[0]);
    }
    Some(q)
}

enum WalkError {
    Bound(String),
    Shape(String),
}

fn walk<'v>(v: &'v Value, k: &Key) -> Result<&'v Value, WalkError> {
    match (v, k) {
        (Value::Rec(r, f), Key::Comp(c)) => r.field(c).map(|i| &f[i]).ok_or_else(|| WalkError::Shape(format!("a {} has no component `{c}`", r.name))),
        (Value::Arr(_), Key::Index(is)) => {
            let mut cur = v;
            for i in is {
                cur = match cur {
                    Value::Arr(e) => e.get(i - 1).ok_or_else(|| WalkError::Bound(format!("index {i} outside 1..{}", e.len())))?,
                    _ => return Err(WalkError::Shape("more indices than the array has dimensions".into())),
                };
            }
            Ok(cur)
        }
        (other, Key::Comp(c)) => Err(WalkError::Shape(format!("component `{c}` of a {}", other.type_name()))),
        (other, Key::Index(_)) => Err(WalkError::Shape(format!("an index of a {}, which is not an array", other.type_name()))),
    }
}

fn walk_mut<'v>(v: &'v mut Value, k: &Key) -> Result<&'v mut Value, WalkError> {
    match (v, k) {
        (Value::Rec(r, f), Key::Comp(c)) => match r.field(c) {
            Some(i) => Ok(&mut f[i]),
            None => Err(WalkError::Shape(format!("a {} has no component `{c}`", r.name))),
        },
        (v @ Value::Arr(_), Key::Index(is)) => {
            let mut cur = v;
            for i in is {
                cur = match cur {
                    Value::Arr(e) => {
                        let n = e.len();
                        e.get_mut(i - 1).ok_or_else(|| WalkError::Bound(format!("index {i} outside 1..{n}")))?
                    }
                    _ => return Err(WalkError::Shape("more indices than the array has dimensions".into())),
                };
            }
            Ok(cur)
        }
        (other, Key::Comp(c)) => Err(WalkError::Shape(format!("component `{c}` of a {}", other.type_name()))),
        (other, Key::Index(_)) => Err(WalkError::Shape(format!("an index of a {}, which is not an array", other.type_name()))),
    }
}

/// RAPID `=`: numbers equal, records and arrays equal element by element.
fn eq(a: &Value, b: &Value) -> bool {
    match (a, b) {
        (Value::Num(x), Value::Num(y)) => x == y,
        (Value::Bool(x), Value::Bool(y)) => x == y,
        (Value::Str(x), Value::Str(y)) => x == y,
        (Value::Rec(_, x) | Value::Arr(x) | Value::Agg(x), Value::Rec(_, y) | Value::Arr(y) | Value::Agg(y)) => x.len() == y.len() && x.iter().zip(y.iter()).all(|(p, q)| eq(p, q)),
        _ => false,
    }
}
