//! The statements of a task: each kind (assignment, call, built-in instruction, IF, FOR,
//! WHILE, TEST, RETURN, RAISE, RETRY, TRYNEXT, EXIT) as a future for the statements that
//! may wait and directly for those that cannot (`waits`), and the binding of a call's
//! arguments to the routine's parameters (by value, and by reference as value-result).

use super::ast::Pos;
use super::builtins::errno;
use super::code::{Arg, PExpr, PlaceRef, Stmt, StmtKind};
use super::exec::{expr_place, Fault, Flow, Frame, Task};
use super::value::Value;

impl<'w> Task<'w> {
    pub(super) async fn stmt(&mut self, f: &mut Frame, s: &Stmt, handled: bool) -> Result<Flow, Fault> {
        match &s.kind {
            StmtKind::User(r, args) => {
                let r = *r;
                let (bound, back) = self.bind(f, r, args, s.pos)?;
                let res = self.call(r, bound, s.pos).await?;
                self.copy_back(f, back, &res.locals)?;
                if res.exit {
                    return Ok(Flow::Exit);
                }
            }
            StmtKind::Builtin(i, args) => return self.instr(f, *i, args, s.pos).await.map(|exit| if exit { Flow::Exit } else { Flow::Normal }),
            StmtKind::If(branches, otherwise) => {
                if let Some(b) = self.if_branch(f, branches, otherwise)? {
                    return self.block(f, b, handled).await;
                }
            }
            StmtKind::For { slot, from, to, step, body } => {
                let (mut i, b, st) = self.for_range(f, from, to, step, s.pos)?;
                while (st > 0.0 && i <= b) || (st < 0.0 && i >= b) {
                    f.locals[*slot as usize] = Value::Num(i);
                    match self.block(f, body, handled).await? {
                        Flow::Normal => {}
                        other => return Ok(other),
                    }
                    i += st;
                }
            }
            StmtKind::While(c, body) => {
                while self.cond(f, c)? {
                    match self.block(f, body, handled).await? {
                        Flow::Normal => {}
                        other => return Ok(other),
                    }
                }
            }
            StmtKind::Test(subject, cases, default) => {
                if let Some(b) = self.test_branch(f, subject, cases, default)? {
                    return self.block(f, b, handled).await;
                }
            }
            _ => return self.stmt_now(f, s, handled),
        }
        Ok(Flow::Normal)
    }

    /// Runs a statement that does not wait ([`Stmt::waits`] false), or one of the simple
    /// statements, to its end.
    pub(super) fn stmt_now(&mut self, f: &mut Frame, s: &Stmt, handled: bool) -> Result<Flow, Fault> {
        match &s.kind {
            StmtKind::Assign(place, value) => {
                // a number from flat code goes to its place without a `Value` in between
                if let Some(code) = value.flat.as_deref().filter(|c| !c.truth) {
                    if let Some(n) = self.run_flat(f, code) {
                        if self.store_num(f, place, n) {
                            return Ok(Flow::Normal);
                        }
                        if let Some(n) = self.assign_num(f, place, n)? {
                            self.assign(f, place, Value::Num(n))?;
                        }
                        return Ok(Flow::Normal);
                    }
                }
                let v = self.eval(f, value)?;
                match v {
                    Value::Num(n) => {
                        if let Some(n) = self.assign_num(f, place, n)? {
                            self.assign(f, place, Value::Num(n))?;
                        }
                    }
                    v => self.assign(f, place, v)?,
                }
            }
            StmtKind::User(r, args) => {
                let r = *r;
                let (bound, back) = self.bind(f, r, args, s.pos)?;
                let res = self.call_now(r, bound, s.pos)?;
                self.copy_back(f, back, &res.locals)?;
                if res.exit {
                    return Ok(Flow::Exit);
                }
            }
            StmtKind::Builtin(i, args) => return self.instr_now(f, *i, args, s.pos).map(|exit| if exit { Flow::Exit } else { Flow::Normal }),
            StmtKind::If(branches, otherwise) => {
                if let Some(b) = self.if_branch(f, branches, otherwise)? {
                    return self.block_now(f, b, handled);
                }
            }
            StmtKind::For { slot, from, to, step, body } => {
                let (mut i, b, st) = self.for_range(f, from, to, step, s.pos)?;
                while (st > 0.0 && i <= b) || (st < 0.0 && i >= b) {
                    f.locals[*slot as usize] = Value::Num(i);
                    match self.block_now(f, body, handled)? {
                        Flow::Normal => {}
                        other => return Ok(other),
                    }
                    i += st;
                }
            }
            StmtKind::While(c, body) => {
                while self.cond(f, c)? {
                    match self.block_now(f, body, handled)? {
                        Flow::Normal => {}
                        other => return Ok(other),
                    }
                }
            }
            StmtKind::Test(subject, cases, default) => {
                if let Some(b) = self.test_branch(f, subject, cases, default)? {
                    return self.block_now(f, b, handled);
                }
            }
            StmtKind::Return(v) => {
                let v = match v {
                    Some(e) => Some(self.eval(f, e)?),
                    None => None,
                };
                return Ok(Flow::Return(v));
            }
            StmtKind::Raise(Some(e)) => {
                let n = self.num(f, e)?;
                let n = n as i64;
                // RAISE takes the numbers 1-90 and booked ones (BookErrNo); others are ERR_ILLRAISE.
                let booked = self.world.borrow().is_booked(n);
                if !(1..=90).contains(&n) && !booked {
                    return Err(self.raise(errno::ERR_ILLRAISE, s.pos, format!("RAISE {n}: not an error number 1-90 or a booked one")));
                }
                return Err(self.raise(n, s.pos, format!("RAISE {}", self.world.borrow().errno_label(n))));
            }
            StmtKind::Raise(None) => {
                if handled {
                    return Err(self.fatal(s.pos, "RAISE without an error number outside an ERROR handler", "give the error number, `RAISE e_name;`"));
                }
                return Err(Fault::Propagate { errno: self.errno, message: self.message.clone(), pos: s.pos, routine: f.routine });
            }
            StmtKind::Retry | StmtKind::TryNext if handled => return Err(self.fatal(s.pos, "RETRY or TRYNEXT outside an ERROR handler", "use them in the routine's ERROR handler")),
            StmtKind::Retry => return Ok(Flow::Retry),
            StmtKind::TryNext => return Ok(Flow::TryNext),
            StmtKind::Exit => return Ok(Flow::Exit),
        }
        Ok(Flow::Normal)
    }

    /// The block an IF runs, if any: the first branch whose condition holds, else the ELSE.
    fn if_branch<'s>(&mut self, f: &mut Frame, branches: &'s [(PExpr, Vec<Stmt>)], otherwise: &'s Option<Vec<Stmt>>) -> Result<Option<&'s [Stmt]>, Fault> {
        for (c, b) in branches {
            if self.cond(f, c)? {
                return Ok(Some(b));
            }
        }
        Ok(otherwise.as_deref())
    }

    /// A FOR loop's first value, last value and step (without STEP: 1, or -1 counting down).
    fn for_range(&mut self, f: &mut Frame, from: &PExpr, to: &PExpr, step: &Option<PExpr>, pos: Pos) -> Result<(f64, f64, f64), Fault> {
        let a = self.num(f, from)?;
        let b = self.num(f, to)?;
        let st = match step {
            Some(e) => self.num(f, e)?,
            None if a > b => -1.0,
            None => 1.0,
        };
        if st == 0.0 {
            return Err(self.fatal(pos, "FOR with STEP 0", "give a STEP other than 0"));
        }
        Ok((a, b, st))
    }

    /// The block a TEST runs, if any: the first case with a value equal to the subject's,
    /// else the DEFAULT.
    fn test_branch<'s>(&mut self, f: &mut Frame, subject: &PExpr, cases: &'s [(Vec<PExpr>, Vec<Stmt>)], default: &'s Option<Vec<Stmt>>) -> Result<Option<&'s [Stmt]>, Fault> {
        let v = self.eval(f, subject)?;
        for (vals, b) in cases {
            for c in vals {
                if self.eval(f, c)? == v {
                    return Ok(Some(b));
                }
            }
        }
        Ok(default.as_deref())
    }

    /// Binds the arguments of a call of routine `r`: values by parameter slot, and the
    /// by-reference parameters to copy back (value-result: the same as reference passing
    /// unless one datum is passed twice, which the emitter never does).
    pub fn bind(&mut self, f: &mut Frame, r: u32, args: &[Arg], pos: Pos) -> Result<(Vec<(u32, Value)>, Vec<(u32, PlaceRef)>), Fault> {
        let prog = self.prog.clone();
        let routine = &prog.routines[r as usize];
        let mut bound = Vec::new();
        let mut back = Vec::new();
        let required: Vec<_> = routine.params.iter().filter(|p| !p.optional).collect();
        let mut ri = 0;
        for a in args {
            let p = match &a.name {
                None => {
                    let p = required.get(ri).copied().ok_or_else(|| self.fatal(a.pos, format!("too many arguments for `{}`", routine.name), "pass one argument per parameter"))?;
                    ri += 1;
                    p
                }
                Some(n) => routine.params.iter().find(|p| p.optional && *p.key == **n).ok_or_else(|| self.fatal(a.pos, format!("`{}` has no optional parameter `{n}`", routine.name), "check the parameter list"))?,
            };
            let v = match &a.value {
                Some(e) => self.eval(f, e)?,
                None => Value::Bool(true),
            };
            let v = v.shaped_like(&routine.locals[p.slot as usize]).map_err(|e| self.fatal(a.pos, format!("argument `{}` of `{}`: {}", p.key, routine.name, e.0), "pass a value of the parameter's type"))?;
            if p.by_ref {
                if let Some(PExpr { e, pos, .. }) = &a.value {
                    back.push((p.slot, expr_place(e, *pos).ok_or_else(|| self.fatal(a.pos, format!("argument `{}` of `{}` must be a data name (it is passed by reference)", p.key, routine.name), "pass a variable"))?));
                }
            }
            bound.push((p.slot, v));
        }
        if ri < required.len() {
            return Err(self.fatal(pos, format!("`{}` needs {} arguments, got {ri}", routine.name, required.len()), "pass every required argument"));
        }
        Ok((bound, back))
    }

    fn copy_back(&mut self, f: &mut Frame, back: Vec<(u32, PlaceRef)>, locals: &[Value]) -> Result<(), Fault> {
        for (slot, place) in back {
            self.assign(f, &place, locals[slot as usize].clone())?;
        }
        Ok(())
    }
}
