//! Rendezvous between tasks (WaitSyncTask, SyncMoveOn/SyncMoveOff and the `\ID` of
//! synchronized moves, MultiMove application manual) and the Force Control option's
//! instructions.
//!
//! A rendezvous is identified by the syncident variable's name, which must be the same in
//! every task (WaitSyncTask, "Arguments"). In synchronized mode every task of the group
//! must reach the move with the same `\ID` before any of them starts it, and the moves end
//! together.

use nalgebra::{Isometry3, Vector3};

use super::ast::Pos;
use super::builtins::errno;
use super::code::{Expr, PExpr, Root};
use super::eval::{tool_frame, wobj_frame, Args};
use super::exec::{next_cycle, Fault, Frame, Task};
use super::value::Value;
use super::builtins::Instr;
use super::world::WaitInfo;
use crate::controller::{RobotCommand, Setpoint};
use crate::ir::ControlMode;

/// Force Control state of a task between FCAct and FCDeact.
#[derive(Debug, Clone, Default)]
pub struct FcState {
    /// The force control frame (work object) in the base frame, when active.
    pub frame: Option<Isometry3<f64>>,
    /// Force references per axis (Fx, Fy, Fz, Tx, Ty, Tz), N and Nm.
    pub force: [Option<f64>; 6],
    /// A line reference: axis 0-2, distance (mm), speed (mm/s).
    pub line: Option<(usize, f64, f64)>,
    /// A spiral reference in the force frame's xy plane: radius (mm), speed (mm/s),
    /// revolutions.
    pub spiral: Option<(f64, f64, f64)>,
    /// The band (min, max per axis x, y, z) and the timeout, s.
    pub band: Option<([f64; 3], [f64; 3], f64)>,
    /// The command of the started reference.
    pub started: Option<crate::controller::CommandId>,
    /// The torque band (min, max per axis x, y, z) and the timeout, s (FCCondTorque).
    pub torque: Option<([f64; 3], [f64; 3], f64)>,
    /// A rotation reference (FCRefRot).
    pub rot: Option<super::fc_turn::RotRef>,
    /// The started reference motion, steered each cycle while a rotation runs.
    pub reference: Option<super::fc_turn::Started>,
}

impl<'w> Task<'w> {
    fn sync_name(&self, e: &PExpr) -> Result<String, Fault> {
        match &e.e {
            Expr::Data(Root::Task(s)) => Ok(self.prog.task_data[*s as usize].name.to_ascii_lowercase()),
            Expr::Data(Root::Pers(s)) => Ok(format!("pers{s}")),
            _ => Err(self.fatal(e.pos, "a syncident must be a variable", "pass a VAR syncident")),
        }
    }

    fn task_list(&mut self, f: &mut Frame, e: &PExpr) -> Result<Vec<usize>, Fault> {
        let v = self.eval(f, e)?;
        let Value::Arr(items) = v else {
            return Err(self.fatal(e.pos, "a task list must be an array of tasks", "pass a PERS tasks array"));
        };
        let mut out = Vec::new();
        for it in items.iter() {
            let name = match it {
                Value::Rec(_, fl) => match &fl[0] {
                    Value::Str(s) => s.clone(),
                    _ => return Err(self.fatal(e.pos, "a tasks record without a task name", "write [\"T_ROB_R\"]")),
                },
                _ => return Err(self.fatal(e.pos, "a task list must hold tasks records", "write [[\"T_ROB_R\"],[\"T_ROB_L\"]]")),
            };
            let idx = self.world.borrow().tasks.iter().position(|t| t.eq_ignore_ascii_case(&name));
            match idx {
                Some(i) => out.push(i),
                None => return Err(self.fatal(e.pos, format!("task `{name}` in the task list does not exist"), "list the motion tasks the system has")),
            }
        }
        if !out.contains(&self.index) {
            return Err(self.fatal(e.pos, format!("the task list does not hold the task `{}` itself", self.name), "list every task of the rendezvous, this one too"));
        }
        Ok(out)
    }

    async fn meet(&mut self, key: String, members: Vec<usize>, timeout: Option<f64>, err: i64, what: &str, pos: Pos) -> Result<(), Fault> {
        let gen = self.world.borrow_mut().arrive(&key, self.index, &members);
        let start = self.world.borrow().time();
        {
            let names: Vec<String> = members.iter().map(|m| self.world.borrow().tasks[*m].clone()).collect();
            self.world.borrow_mut().waits[self.index] = Some(WaitInfo { what: format!("{what} with {}", names.join(", ")).into(), pos, routine: self.at.0, rendezvous: true, timeout: timeout.is_some() });
        }
        while !self.world.borrow().released(&key, self.index, gen) {
            if let Some(t) = timeout {
                if self.world.borrow().time() - start + 1e-9 >= t {
                    self.world.borrow_mut().leave(&key, self.index);
                    self.world.borrow_mut().waits[self.index] = None;
                    return Err(self.raise(err, pos, format!("{what}: the other tasks did not arrive within {t} s")));
                }
            }
            next_cycle().await;
        }
        self.world.borrow_mut().waits[self.index] = None;
        Ok(())
    }

    /// WaitSyncTask, SyncMoveOn, SyncMoveOff.
    pub async fn rendezvous(&mut self, f: &mut Frame, i: Instr, a: &Args<'_>, pos: Pos) -> Result<(), Fault> {
        let id = a.req(0).ok_or_else(|| self.fatal(pos, "the syncident argument is missing", "pass the sync point"))?;
        let name = self.sync_name(id)?;
        let timeout = match a.get("timeout") {
            Some(e) => Some(self.num(f, e)?),
            None => None,
        };
        match i {
            Instr::WaitSyncTask => {
                let list = a.req(1).ok_or_else(|| self.fatal(pos, "the task list argument is missing", "pass the tasks array"))?;
                let members = self.task_list(f, list)?;
                self.meet(format!("wait:{name}"), members, timeout, errno::ERR_WAITSYNCTASK, "WaitSyncTask", pos).await
            }
            Instr::SyncMoveOn => {
                let list = a.req(1).ok_or_else(|| self.fatal(pos, "the task list argument is missing", "pass the tasks array"))?;
                let members = self.task_list(f, list)?;
                if self.world.borrow().sync_group[self.index].is_some() {
                    return Err(self.fatal(pos, "SyncMoveOn while already in synchronized movement", "end it with SyncMoveOff first"));
                }
                self.meet(format!("on:{name}"), members.clone(), timeout, errno::ERR_SYNCMOVEON, "SyncMoveOn", pos).await?;
                self.world.borrow_mut().sync_group[self.index] = Some(members);
                Ok(())
            }
            _ => {
                let members = self.world.borrow().sync_group[self.index].clone().ok_or_else(|| self.fatal(pos, "SyncMoveOff outside synchronized movement", "call SyncMoveOn first"))?;
                self.meet(format!("off:{name}"), members, timeout, errno::ERR_SYNCMOVEOFF, "SyncMoveOff", pos).await?;
                self.world.borrow_mut().sync_group[self.index] = None;
                Ok(())
            }
        }
    }

    /// Before a move: in synchronized mode, wait until every task of the group has reached
    /// its move with the same `\ID`.
    pub async fn sync_move_id(&mut self, id: Option<f64>, pos: Pos) -> Result<(), Fault> {
        let group = self.world.borrow().sync_group[self.index].clone();
        match (group, id) {
            (Some(g), Some(id)) => self.meet(format!("id:{id}:{g:?}"), g, None, errno::ERR_SYNCMOVEON, &format!("the synchronized move \\ID:={id}"), pos).await,
            (Some(_), None) => Err(self.fatal(pos, "a move without \\ID in synchronized movement", "give every move between SyncMoveOn and SyncMoveOff an \\ID")),
            (None, _) => Ok(()),
        }
    }

    /// After a move: in synchronized mode, the moves of the group end together.
    pub async fn sync_move_done(&mut self, id: Option<f64>, pos: Pos) -> Result<(), Fault> {
        let group = self.world.borrow().sync_group[self.index].clone();
        match (group, id) {
            (Some(g), Some(id)) => self.meet(format!("end:{id}:{g:?}"), g, None, errno::ERR_SYNCMOVEOFF, &format!("the end of the synchronized move \\ID:={id}"), pos).await,
            _ => Ok(()),
        }
    }

    /// The Force Control option's instructions (the calls docs/rapid.md lists): FCAct sets
    /// the force frame to the work object, FCRefForce/FCRefLine the references,
    /// FCCondForce the band, FCRefStart starts a force-controlled motion on the
    /// controller, FCCondWaitWhile waits while the force stays inside the band (the
    /// timeout raises ERR_FC_CONDTIMEOUT), FCRefStop holds, FCDeact ends.
    pub async fn force_control(&mut self, f: &mut Frame, i: Instr, a: &Args<'_>, pos: Pos) -> Result<(), Fault> {
        let opt = |t: &mut Task<'w>, f: &mut Frame, k: &str| -> Result<Option<f64>, Fault> {
            match a.get(k) {
                Some(e) => Ok(Some(t.num(f, e)?)),
                None => Ok(None),
            }
        };
        match i {
            Instr::FcCalib => {}
            Instr::FcAct => {
                let tool = match a.req(0) {
                    Some(e) => self.eval(f, e)?,
                    None => return Err(self.fatal(pos, "FCAct needs the tool", "pass the tool")),
                };
                let wobj = match a.get("wobj") {
                    Some(e) => self.eval(f, e)?,
                    None => super::builtins::constant("wobj0").expect("wobj0"),
                };
                let _ = tool_frame(&tool).ok_or_else(|| self.fatal(pos, "FCAct: the tool is not a tooldata", "pass a tooldata"))?;
                let frame = wobj_frame(&wobj).ok_or_else(|| self.fatal(pos, "FCAct: the work object is not a wobjdata", "pass a wobjdata"))?;
                self.fc = FcState { frame: Some(frame), ..FcState::default() };
            }
            Instr::FcRefForce => {
                for (k, name) in ["fx", "fy", "fz", "tx", "ty", "tz"].iter().enumerate() {
                    self.fc.force[k] = opt(self, f, name)?;
                }
            }
            Instr::FcRefLine => {
                let dir = self.num(f, a.req(0).ok_or_else(|| self.fatal(pos, "FCRefLine needs a direction", "FC_LIN_X, FC_LIN_Y or FC_LIN_Z"))?)?;
                let dist = self.num(f, a.req(1).ok_or_else(|| self.fatal(pos, "FCRefLine needs a distance", "pass mm"))?)?;
                let speed = self.num(f, a.req(2).ok_or_else(|| self.fatal(pos, "FCRefLine needs a speed", "pass mm/s"))?)?;
                if !(1.0..=3.0).contains(&dir) {
                    return Err(self.fatal(pos, format!("FCRefLine direction {dir}"), "FC_LIN_X, FC_LIN_Y or FC_LIN_Z"));
                }
                self.fc.line = Some((dir as usize - 1, dist, speed));
            }
            Instr::FcRefSpiral => {
                self.fc.spiral = Some(self.fc_ref_spiral(f, a, pos)?);
            }
            Instr::FcCondForce => {
                let mut lo = [f64::NEG_INFINITY; 3];
                let mut hi = [f64::INFINITY; 3];
                for (k, (mn, mx)) in [("xmin", "xmax"), ("ymin", "ymax"), ("zmin", "zmax")].iter().enumerate() {
                    if let Some(v) = opt(self, f, mn)? {
                        lo[k] = v;
                    }
                    if let Some(v) = opt(self, f, mx)? {
                        hi[k] = v;
                    }
                }
                let t = self.num(f, a.req(0).ok_or_else(|| self.fatal(pos, "FCCondForce needs a timeout", "pass the timeout in s"))?)?;
                self.fc.band = Some((lo, hi, t));
            }
            Instr::FcRefRot => self.fc.rot = Some(self.fc_ref_rot(f, a, pos)?),
            Instr::FcCondTorque => self.fc.torque = Some(self.fc_cond_torque(f, a, pos)?),
            Instr::FcRefStart => {
                let frame = self.fc.frame.ok_or_else(|| self.fatal(pos, "FCRefStart without FCAct", "activate force control first"))?;
                let u = self.world.borrow().task_unit(self.index).ok_or_else(|| self.fatal(pos, "force control in a task without a mechanical unit", "use a motion task"))?;
                let here = frame.inverse() * self.world.borrow().tcp_world(u);
                let (rx, ry, rz) = here.rotation.euler_angles();
                let t = here.translation.vector;
                let mut value = [t.x, t.y, t.z, rx.to_degrees(), ry.to_degrees(), rz.to_degrees()];
                let mut mode = [ControlMode::Position; 6];
                let mut speed = 20.0;
                if let Some((axis, d, v)) = self.fc.line {
                    value[axis] += d;
                    speed = v;
                }
                for k in 0..6 {
                    if let Some(fv) = self.fc.force[k] {
                        value[k] = fv;
                        mode[k] = ControlMode::Force;
                    }
                }
                let unit = self.world.borrow().units[u].id;
                self.world.borrow_mut().set_frame(u, frame).map_err(|m| self.fatal(pos, m, "check the work object"))?;
                let cmd = match self.fc.spiral {
                    Some(sp) => super::spiral::command(sp, Setpoint { value, mode }),
                    None => RobotCommand::ForceControl { setpoint: Setpoint { value, mode }, speed },
                };
                let id = self.command(unit, cmd, pos)?;
                self.fc.started = Some(id);
                let at = self.world.borrow().time();
                self.fc.reference = Some(super::fc_turn::Started { setpoint: Setpoint { value, mode }, speed, at, rot0: here.rotation });
            }
            Instr::FcCondWaitWhile => {
                let (lo, hi, t) = super::fc_turn::conditions(self.fc.band, self.fc.torque).ok_or_else(|| self.fatal(pos, "FCCondWaitWhile without FCCondForce or FCCondTorque", "set a condition first"))?;
                let u = self.world.borrow().task_unit(self.index).ok_or_else(|| self.fatal(pos, "force control in a task without a mechanical unit", "use a motion task"))?;
                let start = self.world.borrow().time();
                self.world.borrow_mut().waits[self.index] = Some(WaitInfo { what: "FCCondWaitWhile".into(), pos, routine: self.at.0, rendezvous: false, timeout: true });
                loop {
                    next_cycle().await;
                    self.fc_steer(u, pos)?;
                    let w = self.world.borrow();
                    let fr = self.fc.frame.unwrap_or_else(Isometry3::identity);
                    let b = w.fc_force(u);
                    let fv = fr.rotation.inverse() * Vector3::new(b[0], b[1], b[2]);
                    let tv = fr.rotation.inverse() * Vector3::new(b[3], b[4], b[5]);
                    let inside = (0..3).all(|k| fv[k] >= lo[k] && fv[k] <= hi[k] && tv[k] >= lo[3 + k] && tv[k] <= hi[3 + k]);
                    let elapsed = w.time() - start;
                    drop(w);
                    if !inside {
                        break;
                    }
                    if elapsed + 1e-9 >= t {
                        self.world.borrow_mut().waits[self.index] = None;
                        return Err(self.raise(errno::ERR_FC_CONDTIMEOUT, pos, format!("FCCondWaitWhile: the force and torque stayed inside their bands for {t} s")));
                    }
                }
                self.world.borrow_mut().waits[self.index] = None;
            }
            Instr::FcRefStop => {
                let u = self.world.borrow().task_unit(self.index).ok_or_else(|| self.fatal(pos, "force control in a task without a mechanical unit", "use a motion task"))?;
                let unit = self.world.borrow().units[u].id;
                self.command(unit, RobotCommand::Idle, pos)?;
                // the started reference ends (superseded) when the arm holds
                if let Some(started) = self.fc.started {
                    while !self.world.borrow().units[u].finished.contains_key(&started) {
                        next_cycle().await;
                    }
                }
            }
            _ => {
                let u = self.world.borrow().task_unit(self.index);
                if let Some(u) = u {
                    self.world.borrow_mut().set_frame(u, Isometry3::identity()).map_err(|m| self.fatal(pos, m, "check the work object"))?;
                }
                self.fc = FcState::default();
            }
        }
        Ok(())
    }
}
