//! Statement execution of one task: blocks, loops, TEST, calls with their parameters, and
//! error recovery as the RAPID kernel manual describes it ("Error recovery"): an error
//! raised by a statement runs the ERROR handler of the routine that contains the
//! statement, right there, and the handler decides: `RETRY` runs the statement again,
//! `TRYNEXT` goes on with the next one, `RETURN` leaves the routine, `RAISE` (without a
//! number) hands the error to the caller's handler. Errors inside a handler go to the
//! system error handler, which stops the task.
//!
//! Execution is `async` so that an instruction that waits (a move, WaitTime,
//! WaitSyncTask) suspends the task until the scheduler's next controller cycle; recursion
//! goes through boxed futures.

use std::cell::RefCell;
use std::future::Future;
use std::pin::Pin;
use std::rc::Rc;
use std::task::{Context, Poll, Waker};

use super::ast::Pos;
use super::builtins::errno;
use super::code::{PExpr, Program, Stmt};
use super::error::{Place, VmError};
use super::value::Value;
use super::world::World;

/// Statements a task may run within one controller cycle before it counts as a loop that
/// never waits.
pub const STATEMENTS_PER_CYCLE: u64 = 2_000_000;

/// The retry limit of a task: the system parameter "No Of Retry" (default 4); past it
/// RETRY raises ERR_EXCRTYMAX, which no handler can take (ResetRetryCount resets it).
pub const MAX_RETRIES: u32 = 4;

/// A routine's locals.
#[derive(Debug, Clone)]
pub struct Frame {
    /// Values by slot.
    pub locals: Vec<Value>,
    /// Which parameters were passed, by slot (parameters take the first slots).
    pub present: Vec<bool>,
    /// The routine.
    pub routine: u32,
}

/// Why a statement did not complete normally.
#[derive(Debug, Clone)]
pub enum Fault {
    /// A RAPID error at a statement: the routine's handler gets it.
    Raise {
        /// The error number.
        errno: i64,
        /// What happened.
        message: String,
        /// Where it was raised.
        pos: Pos,
    },
    /// An error a handler passed on with RAISE: it skips the rest of the routine and is
    /// raised again at the call in the caller.
    Propagate {
        /// The error number.
        errno: i64,
        /// The original message.
        message: String,
        /// Where it was first raised.
        pos: Pos,
        /// The routine it was first raised in.
        routine: u32,
    },
    /// The task stops.
    Fatal(Box<VmError>),
}

/// How a block ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Flow {
    /// Went on to its end.
    Normal,
    /// `RETURN`.
    Return(Option<Value>),
    /// `EXIT`: program execution ends.
    Exit,
    /// `RETRY` (in a handler).
    Retry,
    /// `TRYNEXT` (in a handler).
    TryNext,
}

/// How a block goes on after an ERROR handler.
enum Resume {
    /// RETRY: the statement runs again.
    Again,
    /// TRYNEXT: the next statement.
    Next,
    /// The block ends with this.
    Leave(Result<Flow, Fault>),
}

/// A boxed future of a task's execution.
pub type Fut<'a, T> = Pin<Box<dyn Future<Output = Result<T, Fault>> + 'a>>;

/// One RAPID task.
pub struct Task<'w> {
    /// Task name (`T_ROB_R`).
    pub name: String,
    /// Index in the scheduler.
    pub index: usize,
    /// The loaded program.
    pub prog: Rc<Program>,
    /// Task data by slot.
    pub data: Vec<Value>,
    /// `ERRNO`.
    pub errno: i64,
    /// RETRYs since the last ResetRetryCount.
    pub retries: u32,
    /// Statements run in the current cycle.
    pub statements: u64,
    /// The shared world (controller, persistents, rendezvous).
    pub world: Rc<RefCell<World<'w>>>,
    /// The routine running now and the statement, for messages.
    pub at: (u32, Pos),
    /// Where the last RAPID error was raised (routine, position): an error that no
    /// handler takes is reported there, not at the call in `main`.
    pub origin: (u32, Pos),
    /// The message of the error being handled, for RAISE without a number.
    pub message: String,
    /// Force Control state between FCAct and FCDeact.
    pub fc: super::sync::FcState,
    /// Per routine: record its returns.
    pub watched: Rc<Vec<bool>>,
    /// Task data slots of the watched variables.
    pub watch_slots: Rc<Vec<Option<u32>>>,
    /// The cycle `statements` counts in.
    pub stmt_cycle: u64,
    /// The routine and line of the statement running now, read by the scheduler for the
    /// trace.
    pub here: Rc<std::cell::Cell<(u32, u32)>>,
}

/// Yields once to the scheduler: the task continues at the next controller cycle.
pub struct NextCycle(bool);

impl Future for NextCycle {
    type Output = ();
    fn poll(mut self: Pin<&mut Self>, _: &mut Context<'_>) -> Poll<()> {
        if self.0 {
            Poll::Ready(())
        } else {
            self.0 = true;
            Poll::Pending
        }
    }
}

/// The next controller cycle.
pub fn next_cycle() -> NextCycle {
    NextCycle(false)
}

impl<'w> Task<'w> {
    /// The place of `pos` in the routine running now.
    pub fn place(&self, pos: Pos) -> Place {
        let r = &self.prog.routines[self.at.0 as usize];
        let module = self.prog.modules.get(r.module as usize).cloned().unwrap_or_default();
        Place { module, pos, routine: Some(r.name.clone()), task: Some(self.name.clone()), span: Default::default(), origin: None }
    }

    /// A fatal error at `pos`.
    pub fn fatal(&self, pos: Pos, message: impl Into<String>, hint: impl Into<String>) -> Fault {
        Fault::Fatal(Box::new(VmError::Semantic { message: message.into(), hint: hint.into(), at: self.place(pos), location: Default::default() }))
    }

    /// A RAPID error at `pos`.
    pub fn raise(&mut self, errno: i64, pos: Pos, message: impl Into<String>) -> Fault {
        self.origin = (self.at.0, pos);
        let message = message.into();
        self.message = message.clone();
        Fault::Raise { errno, message, pos }
    }

    /// Runs `main` (or `entry`) to its end.
    pub async fn run_entry(&mut self, entry: u32) -> Result<Flow, Fault> {
        let flow = self.call(entry, Vec::new(), Pos::default()).await;
        match flow {
            Ok(v) => Ok(if v.exit { Flow::Exit } else { Flow::Normal }),
            Err(Fault::Raise { errno: e, message, pos }) | Err(Fault::Propagate { errno: e, message, pos, .. }) => Err(self.unhandled(e, message, pos)),
            Err(f) => Err(f),
        }
    }

    fn unhandled(&mut self, e: i64, message: String, _pos: Pos) -> Fault {
        let here = self.at;
        self.at.0 = self.origin.0;
        let at = self.place(self.origin.1);
        self.at = here;
        Fault::Fatal(Box::new(VmError::Unhandled { errno_name: errno::name(e), message, at, location: Default::default() }))
    }

    /// Calls routine `r` with `args` (already bound values for its parameters by slot).
    pub fn call<'a>(&'a mut self, r: u32, bound: Vec<(u32, Value)>, call_pos: Pos) -> Pin<Box<dyn Future<Output = Result<CallResult, Fault>> + 'a>> {
        Box::pin(async move {
            let prog = self.prog.clone();
            let routine = &prog.routines[r as usize];
            let (mut frame, caller, start) = self.enter(r, bound)?;
            let out = self.block(&mut frame, &routine.body, true).await;
            self.leave(r, caller, start, out, frame, call_pos)
        })
    }

    /// [`Self::call`] of a routine that cannot wait ([`super::code::Routine::waits`]):
    /// run to its end at once, without a future.
    pub fn call_now(&mut self, r: u32, bound: Vec<(u32, Value)>, call_pos: Pos) -> Result<CallResult, Fault> {
        let prog = self.prog.clone();
        let routine = &prog.routines[r as usize];
        let (mut frame, caller, start) = self.enter(r, bound)?;
        let out = self.block_now(&mut frame, &routine.body, true);
        self.leave(r, caller, start, out, frame, call_pos)
    }

    /// The start of a call: the routine's frame with the bound parameters and initialized
    /// routine data; returns the frame, the caller's place and the start time.
    fn enter(&mut self, r: u32, bound: Vec<(u32, Value)>) -> Result<(Frame, (u32, Pos), f64), Fault> {
        let prog = self.prog.clone();
        let routine = &prog.routines[r as usize];
        // parameters take the first slots, and only they can be present or not
        let mut frame = Frame { locals: routine.locals.clone(), present: vec![false; routine.params.len()], routine: r };
        for (slot, v) in bound {
            frame.present[slot as usize] = true;
            frame.locals[slot as usize] = v;
        }
        let caller = self.at;
        self.at = (r, routine.pos);
        let start = if self.watched[r as usize] { self.world.borrow().time() } else { 0.0 };
        for (slot, init) in &routine.local_inits {
            let v = self.eval(&mut frame, init)?;
            let tpl = frame.locals[*slot as usize].clone();
            frame.locals[*slot as usize] = v.shaped_like(&tpl).map_err(|e| self.fatal(init.pos, e.0, "give the routine data an initial value of its type"))?;
        }
        Ok((frame, caller, start))
    }

    /// The end of a call: how the body ended becomes the call's result; a watched
    /// routine's return is recorded.
    fn leave(&mut self, r: u32, caller: (u32, Pos), start: f64, out: Result<Flow, Fault>, frame: Frame, call_pos: Pos) -> Result<CallResult, Fault> {
        let prog = self.prog.clone();
        let routine = &prog.routines[r as usize];
        self.at = caller;
        let (ret, exit) = match out {
            Ok(Flow::Return(v)) => (v, false),
            Ok(Flow::Exit) => (None, true),
            Ok(_) => (None, false),
            // raised again at the call, in the caller (RAISE in a handler, or no handler)
            Err(Fault::Propagate { errno: e, message, .. }) | Err(Fault::Raise { errno: e, message, .. }) => return Err(Fault::Raise { errno: e, message, pos: call_pos }),
            Err(f) => return Err(f),
        };
        if self.watched[r as usize] {
            let time = self.world.borrow().time();
            let vars = self.watch_slots.iter().map(|s| s.map(|s| self.data[s as usize].clone())).collect();
            self.world.borrow_mut().returns.push(super::sched::Returned { task: self.name.clone(), routine: routine.name.clone(), start, time, vars });
        }
        if routine.returns.is_some() && ret.is_none() && !exit {
            return Err(self.fatal(routine.pos, format!("function `{}` ended without RETURN of a value", routine.name), "end every path of a FUNC with RETURN value"));
        }
        Ok(CallResult { value: ret, locals: frame.locals, exit })
    }

    /// Runs a block; `handled` is false inside an ERROR handler (errors there stop the task).
    /// Statements that cannot wait run at once ([`Self::stmt_now`]); the others as futures.
    pub fn block<'a>(&'a mut self, f: &'a mut Frame, stmts: &'a [Stmt], handled: bool) -> Fut<'a, Flow> {
        Box::pin(async move {
            let mut k = 0;
            while let Some(s) = stmts.get(k) {
                if s.run > 0 && self.straight(f, stmts, &mut k) {
                    continue;
                }
                k += 1;
                loop {
                    self.begin(f, s)?;
                    let r = if s.waits { self.stmt(f, s, handled).await } else { self.stmt_now(f, s, handled) };
                    let (e, message, pos) = match r {
                        Ok(Flow::Normal) => break,
                        Ok(other) => return Ok(other),
                        Err(Fault::Raise { errno, message, pos }) if handled => (errno, message, pos),
                        Err(other) => return Err(other),
                    };
                    let (prog, message) = self.to_handler(f, e, message, pos)?;
                    let handler = prog.routines[f.routine as usize].error.as_deref().unwrap_or_default();
                    let out = self.block(f, handler, false).await;
                    match self.after_handler(f, s, e, message, pos, out) {
                        Resume::Again => continue,
                        Resume::Next => break,
                        Resume::Leave(r) => return r,
                    }
                }
            }
            Ok(Flow::Normal)
        })
    }

    /// [`Self::block`] for a block of statements none of which waits, and in a routine
    /// whose handler does not wait (see `waits`): run at once.
    pub fn block_now(&mut self, f: &mut Frame, stmts: &[Stmt], handled: bool) -> Result<Flow, Fault> {
        let mut k = 0;
        while let Some(s) = stmts.get(k) {
            if s.run > 0 && self.straight(f, stmts, &mut k) {
                continue;
            }
            k += 1;
            loop {
                self.begin(f, s)?;
                let (e, message, pos) = match self.stmt_now(f, s, handled) {
                    Ok(Flow::Normal) => break,
                    Ok(other) => return Ok(other),
                    Err(Fault::Raise { errno, message, pos }) if handled => (errno, message, pos),
                    Err(other) => return Err(other),
                };
                let (prog, message) = self.to_handler(f, e, message, pos)?;
                let handler = prog.routines[f.routine as usize].error.as_deref().unwrap_or_default();
                let out = self.block_now(f, handler, false);
                match self.after_handler(f, s, e, message, pos, out) {
                    Resume::Again => continue,
                    Resume::Next => break,
                    Resume::Leave(r) => return r,
                }
            }
        }
        Ok(Flow::Normal)
    }

    /// The straight run that starts at statement `k` of `stmts` ([`Stmt::run`], `runs`),
    /// when there is one and the cycle's budget has room for all of it: true when it
    /// completed statements, and `k` is then the first it did not.
    fn straight(&mut self, f: &mut Frame, stmts: &[Stmt], k: &mut usize) -> bool {
        let n = stmts[*k].run as usize;
        if n == 0 || self.statements + n as u64 > STATEMENTS_PER_CYCLE {
            return false;
        }
        let done = self.run_straight(f, &stmts[*k..(*k + n).min(stmts.len())]);
        *k += done;
        done > 0
    }

    /// Error `e` of a statement of the routine of `f` goes to the routine's ERROR handler,
    /// with ERRNO set: the program that holds the handler, and the message back. Without a
    /// handler the error goes to the caller (`Err`).
    fn to_handler(&mut self, f: &Frame, e: i64, message: String, pos: Pos) -> Result<(Rc<Program>, String), Fault> {
        let prog = self.prog.clone();
        if prog.routines[f.routine as usize].error.is_none() {
            return Err(Fault::Propagate { errno: e, message, pos, routine: f.routine });
        }
        self.errno = e;
        self.message = message.clone();
        Ok((prog, message))
    }

    /// Counts statement `s` against the budget of one cycle and records where the task is.
    fn begin(&mut self, f: &Frame, s: &Stmt) -> Result<(), Fault> {
        self.statements += 1;
        if self.statements > STATEMENTS_PER_CYCLE {
            let cycle = self.world.borrow().cycle;
            if cycle == self.stmt_cycle {
                return Err(Fault::Fatal(Box::new(VmError::BusyLoop { count: self.statements, at: self.place(s.pos), location: Default::default() })));
            }
            self.stmt_cycle = cycle;
            self.statements = 1;
        }
        self.at.1 = s.pos;
        self.here.set((f.routine, s.pos.line));
        Ok(())
    }

    /// What the block does after the ERROR handler ran for error `e` of statement `s`.
    fn after_handler(&mut self, f: &Frame, s: &Stmt, e: i64, message: String, pos: Pos, out: Result<Flow, Fault>) -> Resume {
        match out {
            Ok(Flow::Retry) => {
                self.retries += 1;
                if self.retries > MAX_RETRIES {
                    self.origin = (f.routine, s.pos);
                    return Resume::Leave(Err(self.unhandled(errno::ERR_EXCRTYMAX, format!("more than {MAX_RETRIES} RETRYs without ResetRetryCount (after: {message})"), s.pos)));
                }
                Resume::Again
            }
            Ok(Flow::TryNext) => Resume::Next,
            Ok(Flow::Return(v)) => Resume::Leave(Ok(Flow::Return(v))),
            Ok(Flow::Exit) => Resume::Leave(Ok(Flow::Exit)),
            // the end of the handler: the error is passed on, as RAISE would
            Ok(Flow::Normal) => Resume::Leave(Err(Fault::Propagate { errno: e, message, pos, routine: f.routine })),
            Err(Fault::Propagate { errno: e2, message: m2, pos: p2, .. }) => Resume::Leave(Err(Fault::Propagate { errno: e2, message: m2, pos: p2, routine: f.routine })),
            Err(Fault::Raise { errno: e2, message: m2, pos: p2 }) => Resume::Leave(Err(self.unhandled(e2, format!("{m2} (inside an ERROR handler)"), p2))),
            Err(fatal) => Resume::Leave(Err(fatal)),
        }
    }

}

impl<'w> Task<'w> {
    /// Initial values of the task data (VAR, CONST, TASK PERS), in declaration order.
    pub fn init_data(&mut self, _pers: &mut super::load::PersTable) -> Result<(), Box<VmError>> {
        let prog = self.prog.clone();
        let mut frame = Frame { locals: Vec::new(), present: Vec::new(), routine: 0 };
        for (slot, d) in prog.task_data.iter().enumerate() {
            if let Some(init) = &d.init {
                let v = self.init_value(&mut frame, init, &d.template)?;
                self.data[slot] = v;
            }
        }
        Ok(())
    }

    /// Initial values of the persistents this task declares that no task set before.
    pub fn init_pers(&mut self, pers: &super::load::PersTable) -> Result<(), Box<VmError>> {
        let mut frame = Frame { locals: Vec::new(), present: Vec::new(), routine: 0 };
        for (key, _) in self.prog.clone().pers.iter() {
            let slot = pers.index[key] as usize;
            let d = &pers.decls[slot];
            if d.module as usize >= self.prog.modules.len() || self.world.borrow().pers_set.contains(&slot) {
                continue;
            }
            if let Some(init) = &d.init {
                let v = self.init_value(&mut frame, init, &d.template)?;
                let mut w = self.world.borrow_mut();
                w.pers[slot] = v;
                w.pers_set.insert(slot);
            }
        }
        Ok(())
    }

    fn init_value(&mut self, frame: &mut Frame, init: &PExpr, tpl: &Value) -> Result<Value, Box<VmError>> {
        let v = match self.eval(frame, init) {
            Ok(v) => v,
            Err(Fault::Fatal(e)) => return Err(e),
            Err(Fault::Raise { message, pos, .. }) | Err(Fault::Propagate { message, pos, .. }) => {
                return Err(Box::new(VmError::Semantic { message, hint: "give the data a constant initial value".into(), at: self.place(pos), location: Default::default() }))
            }
        };
        v.shaped_like(tpl).map_err(|e| Box::new(VmError::Semantic { message: format!("initial value: {}", e.0), hint: "give the data an initial value of its type".into(), at: self.place(init.pos), location: Default::default() }))
    }
}

/// What a call returned.
pub struct CallResult {
    /// A FUNC's value.
    pub value: Option<Value>,
    /// The locals at the end (for by-reference parameters).
    pub locals: Vec<Value>,
    /// The routine ended with EXIT.
    pub exit: bool,
}

/// The place an argument expression names, when it is a data name with components.
pub fn expr_place(e: &super::code::Expr, pos: Pos) -> Option<super::code::PlaceRef> {
    use super::code::{Expr, PlaceRef, Step};
    let mut steps = Vec::new();
    let mut cur = e;
    loop {
        match cur {
            Expr::Data(root) => {
                steps.reverse();
                return Some(PlaceRef { root: *root, steps, pos });
            }
            Expr::Elem(root, k) => {
                steps.push(Step::Index(vec![PExpr { e: Expr::Lit(super::value::Value::Num(f64::from(*k))), pos, flat: None }]));
                steps.reverse();
                return Some(PlaceRef { root: *root, steps, pos });
            }
            Expr::Comp(inner, c) => {
                steps.push(Step::Comp(c.clone()));
                cur = inner;
            }
            Expr::Index(inner, idx) => {
                steps.push(Step::Index(idx.iter().map(|i| PExpr { e: i.clone(), pos, flat: None }).collect()));
                cur = inner;
            }
            _ => return None,
        }
    }
}

/// Runs a future that must not wait (a FUNC body) to its end.
pub fn run_now<T>(fut: Pin<&mut dyn Future<Output = T>>) -> Option<T> {
    let mut cx = Context::from_waker(Waker::noop());
    match fut.poll(&mut cx) {
        Poll::Ready(v) => Some(v),
        Poll::Pending => None,
    }
}
