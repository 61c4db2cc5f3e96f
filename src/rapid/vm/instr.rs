//! The built-in instructions: motion (MoveL, MoveJ, MoveAbsJ, SearchL) on the controller,
//! waits and rendezvous (WaitTime, WaitUntil, WaitSyncTask, SyncMoveOn/Off), test signals,
//! I/O, clocks, the FlexPendant, error-number booking and the SmartGripper calls. Each
//! waiting instruction suspends the task until a later controller cycle; none waits
//! without the timeout the module gives it (a rendezvous without one is bounded by the
//! scheduler's deadlock check and run-time budget).

use nalgebra::Isometry3;

use super::ast::Pos;
use super::builtins::{constant, errno, Instr};
use super::code::{Arg, Expr, PExpr, Root};
use super::eval::{iso_of, joint_values, with_iso, Args};
use super::exec::{expr_place, next_cycle, Fault, Frame, Task};
use super::value::{Opaque, Value};
use super::world::{SignalKind, TestSignal, WaitInfo, Wake};
use crate::controller::{CommandId, MotionOutcome, RobotCommand, UnitId};

/// Time within which a point counts as reached by time (floating-point slack on cycles).
pub(super) const EPS_T: f64 = 1e-9;

impl<'w> Task<'w> {
    fn waiting(&self, what: impl Into<std::borrow::Cow<'static, str>>, pos: Pos, rendezvous: bool, timeout: bool) {
        self.world.borrow_mut().waits[self.index] = Some(WaitInfo { what: what.into(), pos, routine: self.at.0, rendezvous, timeout });
    }

    /// Until when the scheduler may leave this task alone: set just before the task gives
    /// the processor back ([`Wake`]).
    fn wake(&self, w: Wake) {
        self.world.borrow_mut().wake[self.index] = w;
    }

    fn done_waiting(&self) {
        self.world.borrow_mut().waits[self.index] = None;
    }

    fn my_unit(&self, pos: Pos) -> Result<usize, Fault> {
        self.world.borrow().task_unit(self.index).ok_or_else(|| self.fatal(pos, "a motion instruction in a task that drives no mechanical unit", "run motion instructions in a motion task"))
    }

    fn req<'a>(&self, a: &Args<'a>, i: usize, what: &str, pos: Pos) -> Result<&'a PExpr, Fault> {
        a.req(i).ok_or_else(|| self.fatal(pos, format!("argument {} ({what}) is missing", i + 1), "pass every required argument"))
    }

    fn opt_or(&mut self, f: &mut Frame, a: &Args, name: &str, default: &str) -> Result<Value, Fault> {
        match a.get(name) {
            Some(e) => self.eval(f, e),
            None => Ok(constant(default).expect("built-in constant")),
        }
    }

    /// Runs instruction `i`; true when it ends program execution (Stop, EXIT-like). The
    /// motions, searches, rendezvous and Force Control blocks are boxed futures of their
    /// own (one allocation per motion), so that this future, and every block future that
    /// holds it, stays small: the background task's loop allocates one block per cycle,
    /// and a future past the allocator's small sizes would cost far more there.
    pub async fn instr(&mut self, f: &mut Frame, i: Instr, args: &[Arg], pos: Pos) -> Result<bool, Fault> {
        let a = Args::of(args);
        match i {
            Instr::MoveL | Instr::MoveJ => {
                let to = self.eval(f, self.req(&a, 0, "ToPoint", pos)?)?;
                let speed = self.eval(f, self.req(&a, 1, "Speed", pos)?)?;
                let zone = self.eval(f, self.req(&a, 2, "Zone", pos)?)?;
                let tool = self.eval(f, self.req(&a, 3, "Tool", pos)?)?;
                let wobj = self.opt_or(f, &a, "wobj", "wobj0")?;
                let target = iso_of(&to).ok_or_else(|| self.fatal(pos, "ToPoint is not a robtarget", "pass a robtarget"))?;
                let id = match a.get("id") {
                    Some(e) => Some(self.num(f, e)?),
                    None => None,
                };
                let u = self.my_unit(pos)?;
                let goal = self.world.borrow().physical_goal(u, &target, &tool, &wobj).ok_or_else(|| self.fatal(pos, "a tool or work object that is not a frame", "check tooldata and wobjdata"))?;
                Box::pin(self.sync_move_id(id, pos)).await?;
                let outcome = Box::pin(self.move_to(u, goal, super::spindle::spindle_of(&to), tcp_speed(&speed), &zone, pos)).await?;
                Box::pin(self.sync_move_done(id, pos)).await?;
                self.motion_outcome(outcome, pos)?;
            }
            Instr::MoveAbsJ => {
                let jt = self.eval(f, self.req(&a, 0, "ToJointPos", pos)?)?;
                let speed = self.eval(f, self.req(&a, 1, "Speed", pos)?)?;
                let zone = self.eval(f, self.req(&a, 2, "Zone", pos)?)?;
                let q = joint_values(&jt).ok_or_else(|| self.fatal(pos, "ToJointPos is not a jointtarget", "pass a jointtarget"))?;
                let u = self.my_unit(pos)?;
                let goal = self.world.borrow().forward(u, &q).ok_or_else(|| self.fatal(pos, "MoveAbsJ needs the arm's kinematics", "use a cell with an arm model"))?;
                // The simulated arm moves its TCP on a line to the joint target's pose (the
                // joints follow by inverse kinematics): the end pose is the same as an
                // axis-interpolated move's, the path between is not.
                let outcome = Box::pin(self.move_to(u, goal, None, tcp_speed(&speed), &zone, pos)).await?;
                self.motion_outcome(outcome, pos)?;
            }
            Instr::SearchL => return Box::pin(self.search(f, &a, pos)).await.map(|_| false),
            Instr::WaitTime => {
                let t = self.num(f, self.req(&a, 0, "Time", pos)?)?;
                if t < 0.0 {
                    return Err(self.fatal(pos, format!("WaitTime {t}"), "wait a time of 0 or more"));
                }
                let end = self.world.borrow().time() + t;
                self.waiting("WaitTime", pos, false, true);
                // WaitTime 0 still lets the other tasks run (it yields once).
                self.wake(Wake::At(end));
                next_cycle().await;
                while self.world.borrow().time() + EPS_T < end {
                    self.wake(Wake::At(end));
                    next_cycle().await;
                }
                self.done_waiting();
            }
            Instr::WaitUntil => {
                let cond = self.req(&a, 0, "Cond", pos)?;
                let max = match a.get("maxtime") {
                    Some(e) => Some(self.num(f, e)?),
                    None => None,
                };
                // WaitUntil polls its condition every 100 ms unless \PollRate says
                // otherwise (at least 0.04 s): a controller does not check it every cycle.
                let rate = match a.get("pollrate") {
                    Some(e) => self.num(f, e)?.max(0.04),
                    None => 0.1,
                };
                let start = self.world.borrow().time();
                let mut next_poll = start;
                self.waiting("WaitUntil", pos, false, max.is_some());
                loop {
                    let now = self.world.borrow().time();
                    if now + EPS_T >= next_poll {
                        if self.cond(f, cond)? {
                            break;
                        }
                        next_poll = now + rate;
                    }
                    if let Some(m) = max {
                        if now - start + EPS_T >= m {
                            self.done_waiting();
                            if let Some(flag) = a.get("timeflag") {
                                let place = expr_place(&flag.e, flag.pos).ok_or_else(|| self.fatal(pos, "\\TimeFlag must be a bool variable", "pass a VAR bool"))?;
                                self.assign(f, &place, Value::Bool(true))?;
                                return Ok(false);
                            }
                            return Err(self.raise(errno::ERR_WAIT_MAXTIME, pos, format!("WaitUntil: the condition did not hold within \\MaxTime {m} s")));
                        }
                    }
                    next_cycle().await;
                }
                if let Some(flag) = a.get("timeflag") {
                    let place = expr_place(&flag.e, flag.pos).ok_or_else(|| self.fatal(pos, "\\TimeFlag must be a bool variable", "pass a VAR bool"))?;
                    self.assign(f, &place, Value::Bool(false))?;
                }
                self.done_waiting();
            }
            Instr::WaitSyncTask | Instr::SyncMoveOn | Instr::SyncMoveOff => Box::pin(self.rendezvous(f, i, &a, pos)).await?,
            Instr::WaitDI => {
                let s = self.eval(f, self.req(&a, 0, "Signal", pos)?)?;
                let v = self.num(f, self.req(&a, 1, "Value", pos)?)?;
                let Value::Opaque(Opaque::Signal, h) = s else {
                    return Err(self.fatal(pos, "WaitDI needs a digital input", "pass a signal the controller defines"));
                };
                let max = match a.get("maxtime") {
                    Some(e) => Some(self.num(f, e)?),
                    None => None,
                };
                let start = self.world.borrow().time();
                self.waiting("WaitDI", pos, false, max.is_some());
                while self.world.borrow().signal(h) != v {
                    if max.is_some_and(|m| self.world.borrow().time() - start + EPS_T >= m) {
                        self.done_waiting();
                        return Err(self.raise(errno::ERR_WAIT_MAXTIME, pos, "WaitDI: the input did not take the value within \\MaxTime"));
                    }
                    next_cycle().await;
                }
                self.done_waiting();
            }
            Instr::GripIn | Instr::GripOut => {
                let u = self.my_unit(pos)?;
                let unit = self.world.borrow().units[u].id;
                let cmd = if i == Instr::GripIn { RobotCommand::CloseGripper } else { RobotCommand::OpenGripper };
                let id = self.command(unit, cmd, pos)?;
                self.waiting(if i == Instr::GripIn { "g_GripIn" } else { "g_GripOut" }, pos, false, true);
                while !self.world.borrow().units[u].tool_done.contains(&id) {
                    self.wake(Wake::ToolDone(u, id));
                    next_cycle().await;
                }
                self.done_waiting();
            }
            Instr::FcCalib | Instr::FcAct | Instr::FcDeact | Instr::FcRefForce | Instr::FcRefLine | Instr::FcRefSpiral | Instr::FcCondForce | Instr::FcRefStart | Instr::FcRefStop | Instr::FcCondWaitWhile | Instr::FcRefRot | Instr::FcCondTorque => {
                return Box::pin(self.force_control(f, i, &a, pos)).await.map(|_| false);
            }
            _ => return self.instr_now(f, i, args, pos),
        }
        Ok(false)
    }

    /// Runs instruction `i` that does not wait ([`Instr::waits`] false) to its end; true
    /// when it ends program execution (Stop).
    pub fn instr_now(&mut self, f: &mut Frame, i: Instr, args: &[Arg], pos: Pos) -> Result<bool, Fault> {
        let a = Args::of(args);
        match i {
            Instr::StopMove | Instr::StartMove => {}
            Instr::TestSignDefine => {
                let ch = self.num(f, self.req(&a, 0, "Channel", pos)?)? as i64;
                let id = self.num(f, self.req(&a, 1, "SignalId", pos)?)? as i64;
                let unit = self.eval(f, self.req(&a, 2, "MechUnit", pos)?)?;
                let axis = self.num(f, self.req(&a, 3, "Axis", pos)?)?;
                let Value::Opaque(Opaque::MecUnit, u) = unit else {
                    return Err(self.fatal(pos, "TestSignDefine needs a mechanical unit", "pass a unit the controller has (ROB_R)"));
                };
                if !(1..=12).contains(&ch) {
                    return Err(self.fatal(pos, format!("test-signal channel {ch} (channels are 1-12)"), "use channels 1 to 12"));
                }
                if id != 4002 && id != 4003 {
                    return Err(self.fatal(pos, format!("test signal id {id}"), "the interpreter reads 4002 (motor torque) and 4003 (model torque)"));
                }
                if !(1.0..=7.0).contains(&axis) {
                    return Err(self.fatal(pos, format!("axis {axis}"), "axes are 1-7"));
                }
                self.world.borrow_mut().test_signals.insert(ch, TestSignal { id, unit: UnitId(u as usize), axis: axis as usize });
            }
            Instr::TestSignReset => self.world.borrow_mut().test_signals.clear(),
            Instr::SetDO => {
                let s = self.eval(f, self.req(&a, 0, "Signal", pos)?)?;
                let v = self.num(f, self.req(&a, 1, "Value", pos)?)?;
                let Value::Opaque(Opaque::Signal, h) = s else {
                    return Err(self.fatal(pos, "SetDO needs a digital output", "pass a signal the controller defines"));
                };
                let kind = {
                    let mut w = self.world.borrow_mut();
                    w.outputs.insert(h, v);
                    w.signals.get(h as usize).map(|s| s.1.clone())
                };
                if let (Some(SignalKind::Gripper(unit, open)), true) = (kind, v != 0.0) {
                    let cmd = if open { RobotCommand::OpenGripper } else { RobotCommand::CloseGripper };
                    // the jaws move on their own; the module waits for them with WaitTime
                    self.command(unit, cmd, pos)?;
                }
            }
            Instr::ClkReset | Instr::ClkStart | Instr::ClkStop => {
                let e = self.req(&a, 0, "Clock", pos)?;
                let key = self.clock_key(f, e, pos)?;
                let mut w = self.world.borrow_mut();
                let now = w.time();
                let c = w.clocks.entry(key).or_insert((None, 0.0));
                match i {
                    Instr::ClkReset => *c = (None, 0.0),
                    Instr::ClkStart => {
                        if c.0.is_none() {
                            c.0 = Some(now);
                        }
                    }
                    _ => {
                        if let Some(s) = c.0.take() {
                            c.1 += now - s;
                        }
                    }
                }
            }
            Instr::TPWrite | Instr::ErrWrite => {
                let mut text = String::new();
                for e in a.reqs() {
                    match self.eval(f, e)? {
                        Value::Str(s) => text.push_str(&s),
                        Value::Num(n) => text.push_str(&format!("{n}")),
                        other => text.push_str(other.type_name()),
                    }
                }
                for (n, v) in a.opts() {
                    if let Some(v) = v {
                        let _ = n;
                        if let Value::Num(x) = self.eval(f, v)? {
                            text.push_str(&format!("{x}"));
                        }
                    }
                }
                let mut w = self.world.borrow_mut();
                let time = w.time();
                let task = self.name.clone();
                w.messages.push(super::world::TpMessage { time, task, text });
            }
            Instr::BookErrNo => {
                let e = self.req(&a, 0, "ErrorName", pos)?;
                let place = expr_place(&e.e, e.pos).ok_or_else(|| self.fatal(pos, "BookErrNo needs an errnum variable", "pass a VAR errnum"))?;
                let name = match &e.e {
                    Expr::Data(Root::Task(s)) => self.prog.task_data[*s as usize].name.clone(),
                    _ => "booked error".into(),
                };
                let n = {
                    let mut w = self.world.borrow_mut();
                    // the same variable name gets the same number in every task
                    match w.booked.iter().find(|(_, s)| s.eq_ignore_ascii_case(&name)) {
                        Some((n, _)) => *n,
                        None => {
                            let n = 2000 + w.booked.len() as i64;
                            w.booked.push((n, name));
                            n
                        }
                    }
                };
                self.assign(f, &place, Value::Num(n as f64))?;
            }
            Instr::ResetRetryCount => self.retries = 0,
            Instr::ConfL | Instr::ConfJ | Instr::SingArea => {}
            Instr::Stop => {
                self.done_waiting();
                return Ok(true);
            }
            Instr::GripInit => {}
            Instr::MoveL | Instr::MoveJ | Instr::MoveAbsJ | Instr::SearchL | Instr::WaitTime | Instr::WaitUntil | Instr::WaitSyncTask | Instr::SyncMoveOn | Instr::SyncMoveOff | Instr::WaitDI | Instr::GripIn | Instr::GripOut
            | Instr::FcCalib | Instr::FcAct | Instr::FcDeact | Instr::FcRefForce | Instr::FcRefLine | Instr::FcRefSpiral | Instr::FcCondForce | Instr::FcRefStart | Instr::FcRefStop | Instr::FcCondWaitWhile | Instr::FcRefRot | Instr::FcCondTorque => {
                // `Instr::waits` sends these to `instr`; reaching here is a fault of the loader
                return Err(self.fatal(pos, format!("{i:?} can wait and was run as an instruction that completes at once"), "report this module to the skillc developers"));
            }
        }
        Ok(false)
    }

    /// Issues a controller command.
    pub fn command(&mut self, unit: UnitId, cmd: RobotCommand, pos: Pos) -> Result<CommandId, Fault> {
        let r = self.world.borrow_mut().ctl.command(unit, cmd);
        r.map_err(|e| Fault::Fatal(Box::new(super::error::VmError::Controller { message: e.to_string(), at: self.place(pos), location: Default::default() })))
    }

    /// Moves arm `u`'s physical TCP to `goal` (base frame) and waits as the zone says: a
    /// fine point until the motion has ended, a zone until the TCP is within the zone.
    /// `spindle`: the angle the spindle turns to on the way (src/rapid/vm/spindle.rs).
    pub async fn move_to(&mut self, u: usize, goal: Isometry3<f64>, spindle: Option<f64>, speed: f64, zone: &Value, pos: Pos) -> Result<MotionOutcome, Fault> {
        let unit = self.world.borrow().units[u].id;
        let target = self.command_pose(u, &goal, spindle, pos)?;
        let id = self.command(unit, RobotCommand::MoveLinear { target, speed }, pos)?;
        self.world.borrow_mut().units[u].command = Some(id);
        let (fine, radius) = match zone {
            Value::Rec(_, z) => (z[0].bool().unwrap_or(true), z[1].num().unwrap_or(0.0)),
            _ => (true, 0.0),
        };
        self.waiting("a move", pos, false, true);
        loop {
            if fine {
                // nothing but the end of the motion ends the wait
                self.wake(Wake::Finished(u, id));
            }
            next_cycle().await;
            let w = self.world.borrow();
            if let Some(o) = w.units[u].finished.get(&id) {
                let o = *o;
                drop(w);
                self.world.borrow_mut().spindle_stopped(u);
                self.done_waiting();
                return Ok(o);
            }
            if !fine {
                let d = (w.tcp_world(u).translation.vector - goal.translation.vector).norm();
                if d <= radius {
                    drop(w);
                    self.done_waiting();
                    return Ok(MotionOutcome::Reached);
                }
            }
        }
    }

    fn motion_outcome(&mut self, o: MotionOutcome, pos: Pos) -> Result<(), Fault> {
        match o {
            MotionOutcome::Reached | MotionOutcome::Superseded => Ok(()),
            MotionOutcome::Collision | MotionOutcome::ProtectiveStop => {
                Err(self.raise(errno::ERR_COLL_STOP, pos, "the motion supervision stopped the arm (contact force over the protective limit)"))
            }
        }
    }

    /// `SearchL [\Stop|\PStop|\SStop|\Sup], Signal, SearchPoint, ToPoint, Speed, Tool
    /// [\WObj]` on a PERS bool or a digital input (technical reference manual, SearchL):
    /// the signal already set at the start raises ERR_SIGSUPSEARCH; `\Stop` (and `\PStop`,
    /// `\SStop`) stops the arm at the first rising edge and stores the position in
    /// SearchPoint; `\Sup` goes on to ToPoint and raises ERR_WHLSEARCH on a second hit;
    /// no hit by ToPoint raises ERR_WHLSEARCH.
    async fn search(&mut self, f: &mut Frame, a: &Args<'_>, pos: Pos) -> Result<(), Fault> {
        let sup = a.has("sup");
        let signal = self.req(a, 0, "Signal", pos)?;
        let point = self.req(a, 1, "SearchPoint", pos)?;
        let to = self.eval(f, self.req(a, 2, "ToPoint", pos)?)?;
        let speed = self.eval(f, self.req(a, 3, "Speed", pos)?)?;
        let tool = self.eval(f, self.req(a, 4, "Tool", pos)?)?;
        let wobj = self.opt_or(f, a, "wobj", "wobj0")?;
        let place = expr_place(&point.e, point.pos).ok_or_else(|| self.fatal(point.pos, "SearchPoint must be a robtarget variable", "pass a VAR robtarget"))?;
        let target = iso_of(&to).ok_or_else(|| self.fatal(pos, "ToPoint is not a robtarget", "pass a robtarget"))?;
        let u = self.my_unit(pos)?;
        let goal = self.world.borrow().physical_goal(u, &target, &tool, &wobj).ok_or_else(|| self.fatal(pos, "a tool or work object that is not a frame", "check tooldata and wobjdata"))?;
        if self.signal_high(f, signal)? {
            // a persistent already TRUE is ERR_PERSSUPSEARCH, a signal already set ERR_SIGSUPSEARCH
            return Err(if matches!(signal.e, Expr::Data(_)) && !matches!(self.eval(f, signal)?, Value::Opaque(..)) {
                self.raise(errno::ERR_PERSSUPSEARCH, pos, "SearchL: the search persistent was already TRUE when the search started")
            } else {
                self.raise(errno::ERR_SIGSUPSEARCH, pos, "SearchL: the search signal was already set when the search started")
            });
        }
        let id = match a.get("id") {
            Some(e) => Some(self.num(f, e)?),
            None => None,
        };
        self.sync_move_id(id, pos).await?;
        let unit = self.world.borrow().units[u].id;
        let target = self.command_pose(u, &goal, super::spindle::spindle_of(&to), pos)?;
        let cmd = self.command(unit, RobotCommand::MoveLinear { target, speed: tcp_speed(&speed) }, pos)?;
        self.world.borrow_mut().units[u].command = Some(cmd);
        self.waiting("SearchL", pos, false, true);
        let mut hits = 0;
        let mut last = false;
        loop {
            next_cycle().await;
            let high = self.signal_high(f, signal)?;
            if high && !last {
                hits += 1;
                if hits == 1 {
                    let tcp = self.tcp_in(&tool, &wobj, pos)?;
                    let rt = with_iso(to.clone(), &tcp);
                    self.assign(f, &place, rt)?;
                }
                if !sup {
                    // stop as fast as possible: hold the current pose; the controller ends
                    // the search motion (superseded) when the arm holds
                    self.command(unit, RobotCommand::Idle, pos)?;
                    while !self.world.borrow().units[u].finished.contains_key(&cmd) {
                        next_cycle().await;
                    }
                    self.world.borrow_mut().spindle_stopped(u);
                    self.done_waiting();
                    self.sync_move_done(id, pos).await?;
                    return Ok(());
                }
            }
            last = high;
            let done = self.world.borrow().units[u].finished.get(&cmd).copied();
            if let Some(o) = done {
                self.world.borrow_mut().spindle_stopped(u);
                self.done_waiting();
                self.sync_move_done(id, pos).await?;
                self.motion_outcome(o, pos)?;
                return match hits {
                    1 if sup => Ok(()),
                    0 => Err(self.raise(errno::ERR_WHLSEARCH, pos, "SearchL reached its end point without a search hit")),
                    _ => Err(self.raise(errno::ERR_WHLSEARCH, pos, format!("SearchL \\Sup: {hits} search hits"))),
                };
            }
        }
    }

    fn signal_high(&mut self, f: &mut Frame, e: &PExpr) -> Result<bool, Fault> {
        match self.eval(f, e)? {
            Value::Bool(b) => Ok(b),
            Value::Opaque(Opaque::Signal, h) => Ok(self.world.borrow().signal(h) != 0.0),
            other => Err(self.fatal(e.pos, format!("a search signal must be a bool or a digital input, not a {}", other.type_name()), "pass a PERS bool or a signaldi")),
        }
    }
}

/// The TCP speed of a speeddata value, mm/s.
fn tcp_speed(v: &Value) -> f64 {
    match v {
        Value::Rec(_, s) => s[0].num().unwrap_or(100.0),
        _ => 100.0,
    }
}
