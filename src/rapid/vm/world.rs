//! What the tasks share: the controller (moves become motion commands, test signals read
//! the motor torques, analog inputs the F/T sensor), the persistents, I/O signals,
//! clocks, the FlexPendant log, and the rendezvous of WaitSyncTask and SyncMoveOn.
//! Everything is in the robot's base (world) frame; the controller's task frame stays the
//! base frame, and work objects and tools are applied here.

use std::collections::BTreeSet;

use nalgebra::{Isometry3, UnitQuaternion};

use super::ast::Pos;
use super::eval::{tool_frame, wobj_frame};
use super::value::Value;
use crate::controller::{pose_to_iso, CommandId, Controller, ControllerEvent, MotionOutcome, UnitId};
use crate::estimate::JointSample;

/// A controller the interpreter can run a module on: the [`Controller`] interface plus
/// what a module reads on the controller itself (joints and motor torques).
pub trait Port: Controller {
    /// The latest joint sample of an arm (angles, speeds, motor torques), if it has a
    /// joint model.
    fn joint_sample(&self, unit: UnitId) -> Option<JointSample>;
    /// The TCP (base frame, mm) of joint angles `q` (rad), if the arm has kinematics.
    fn forward(&self, unit: UnitId, q: &[f64]) -> Option<Isometry3<f64>>;
}

impl Port for crate::sim::Simulator {
    fn joint_sample(&self, unit: UnitId) -> Option<JointSample> {
        self.joint_arm(unit).map(|j| j.sample().clone())
    }

    fn forward(&self, unit: UnitId, q: &[f64]) -> Option<Isometry3<f64>> {
        let j = self.joint_arm(unit)?;
        if q.len() < crate::kinematics::DOF {
            return None;
        }
        let v = crate::kinematics::JointVector::from_fn(|i, _| q[i]);
        Some(j.tcp_at(&v))
    }
}

/// What a test-signal channel reads (TestSignDefine).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TestSignal {
    /// The signal id: 4002 the total motor torque, 4003 the model (feed-forward and
    /// gravity) torque of the controller.
    pub id: i64,
    /// The arm.
    pub unit: UnitId,
    /// The axis, 1-based.
    pub axis: usize,
}

/// An I/O signal the controller defines.
#[derive(Debug, Clone, PartialEq)]
pub enum SignalKind {
    /// An analog input reading one axis (0-5: Fx..Tz, base frame) of an arm's F/T sensor.
    Force(UnitId, usize),
    /// A digital output that opens (true) or closes (false) an arm's gripper when set to 1.
    Gripper(UnitId, bool),
    /// A plain digital signal.
    Digital,
}

/// When a waiting task is next worth running: the scheduler leaves a task alone in the
/// cycles before, since running it then would only find its wait not over. A task sets
/// it just before it gives the processor back, the scheduler clears it when it runs the
/// task, so it never outlives the wait that set it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Wake {
    /// In every cycle (what the task waits for may change at any time).
    EveryCycle,
    /// Once the controller time plus the wait's slack reaches this (WaitTime).
    At(f64),
    /// Once arm `.0` has finished command `.1` (a move to a fine point).
    Finished(usize, crate::controller::CommandId),
    /// Once the gripper of arm `.0` has finished command `.1`.
    ToolDone(usize, crate::controller::CommandId),
}

/// What a task waits for, for deadlock reports.
#[derive(Debug, Clone, PartialEq)]
pub struct WaitInfo {
    /// Description (borrowed for the waits of every cycle: a WaitTime of the background
    /// task must not format a message per cycle that only a deadlock report reads).
    pub what: std::borrow::Cow<'static, str>,
    /// The instruction.
    pub pos: Pos,
    /// The routine.
    pub routine: u32,
    /// A rendezvous (it cannot end by time alone unless it has a timeout).
    pub rendezvous: bool,
    /// The wait has a timeout.
    pub timeout: bool,
}

/// A rendezvous point (WaitSyncTask, SyncMoveOn/Off, a synchronized move ID).
#[derive(Debug, Clone, Default)]
pub struct Rendezvous {
    /// Tasks that have arrived and wait.
    pub arrived: BTreeSet<usize>,
    /// Completed generations per task: a task waits until its generation is released.
    pub released: rustc_hash::FxHashMap<usize, u64>,
}

/// Per-arm state of the binding.
#[derive(Debug, Clone)]
pub struct UnitState {
    /// Controller unit.
    pub id: UnitId,
    /// The motion task driving it.
    pub task: Option<usize>,
    /// The physical tool's frame on the flange: the controller reports this TCP.
    pub tool: Isometry3<f64>,
    /// The arm angle of a 7-axis arm, for robtargets read back.
    pub arm_angle: Option<f64>,
    /// The command executing, if any.
    pub command: Option<CommandId>,
    /// Commands that ended, with how.
    pub finished: rustc_hash::FxHashMap<CommandId, MotionOutcome>,
    /// Gripper commands that ended.
    pub tool_done: BTreeSet<CommandId>,
    /// The controller's task frame for this arm (base frame except under force control,
    /// whose references are in the work object).
    pub frame: Isometry3<f64>,
    /// The spindle (additional axis b) of the arm's tool.
    pub spindle: super::spindle::Spindle,
    /// [`World::base_wrench`] of the latest sample, once read: the background task reads
    /// six axes of it every cycle. A sample changes only when the controller steps, and
    /// the rotation only with the frame, so both clear it.
    pub wrench: std::cell::Cell<Option<[f64; 6]>>,
}

/// A message written to the FlexPendant.
#[derive(Debug, Clone, PartialEq)]
pub struct TpMessage {
    /// Controller time, s.
    pub time: f64,
    /// The task.
    pub task: String,
    /// The text.
    pub text: String,
}

/// The identity of a clock datum (`ClkStart k`), by where the data lives: a task's data
/// slot, a shared persistent, or a routine local of a task (a local clock is a new datum per
/// routine).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ClockKey {
    /// Task index and task data slot.
    Task(usize, u32),
    /// Shared persistent slot.
    Pers(u32),
    /// Task index, local slot and routine.
    Local(usize, u32, u32),
}

/// The shared world of one run.
pub struct World<'c> {
    /// The controller.
    pub ctl: &'c mut dyn Port,
    /// Shared persistents by slot.
    pub pers: Vec<Value>,
    /// Arms.
    pub units: Vec<UnitState>,
    /// Task names by index.
    pub tasks: Vec<String>,
    /// Test-signal channels 1-12, one set for the whole controller (TestSignDefine in
    /// any task redefines a channel for all of them).
    pub test_signals: rustc_hash::FxHashMap<i64, TestSignal>,
    /// Signals by handle.
    pub signals: Vec<(String, SignalKind)>,
    /// Digital output values by handle.
    pub outputs: rustc_hash::FxHashMap<u64, f64>,
    /// Clocks: running since (time), accumulated seconds.
    pub clocks: rustc_hash::FxHashMap<ClockKey, (Option<f64>, f64)>,
    /// Booked error numbers and their variable names.
    pub booked: Vec<(i64, String)>,
    /// FlexPendant messages.
    pub messages: Vec<TpMessage>,
    /// Rendezvous by key.
    pub rendezvous: rustc_hash::FxHashMap<String, Rendezvous>,
    /// What each task waits for now.
    pub waits: Vec<Option<WaitInfo>>,
    /// When each task is next worth running.
    pub wake: Vec<Wake>,
    /// The tasks in synchronized movement, per task: the group (task indices).
    pub sync_group: Vec<Option<Vec<usize>>>,
    /// Controller cycles stepped so far.
    pub cycle: u64,
    /// Persistent slots that have their initial value.
    pub pers_set: BTreeSet<usize>,
    /// Returns of watched routines, in order.
    pub returns: Vec<super::sched::Returned>,
}

impl<'c> World<'c> {
    /// Task `i` is worth running in this cycle ([`Wake`]); `slack` is the time slack of
    /// the waits by time.
    pub fn due(&self, i: usize, slack: f64) -> bool {
        match self.wake[i] {
            Wake::EveryCycle => true,
            // the negation of the wait's own test, so a NaN end is due as the wait would end
            Wake::At(t) => !(self.time() + slack < t),
            Wake::Finished(u, id) => self.units[u].finished.contains_key(&id),
            Wake::ToolDone(u, id) => self.units[u].tool_done.contains(&id),
        }
    }

    /// Controller time, s.
    pub fn time(&self) -> f64 {
        self.ctl.time()
    }

    /// True when `n` was booked with BookErrNo.
    pub fn is_booked(&self, n: i64) -> bool {
        self.booked.iter().any(|(b, _)| *b == n)
    }

    /// A booked error's variable name, or the number.
    pub fn errno_label(&self, n: i64) -> String {
        self.booked.iter().find(|(b, _)| *b == n).map(|(_, s)| s.clone()).unwrap_or_else(|| super::builtins::errno::name(n))
    }

    /// The arm a task drives.
    pub fn task_unit(&self, task: usize) -> Option<usize> {
        self.units.iter().position(|u| u.task == Some(task))
    }

    /// The arm the task called `name` drives.
    pub fn unit_of_task(&self, name: &str) -> Option<usize> {
        let t = self.tasks.iter().position(|n| n.eq_ignore_ascii_case(name))?;
        self.task_unit(t)
    }

    /// The physical TCP of arm `u` in the base frame, from its latest sample.
    pub fn tcp_world(&self, u: usize) -> Isometry3<f64> {
        match self.ctl.sample(self.units[u].id) {
            Some(s) => {
                // the tool frame: the simulated TCP less the spindle's turn about z
                let mut p = s.pose();
                p[5] -= self.spindle_now(u);
                self.units[u].frame * pose_to_iso(&p)
            }
            None => self.units[u].frame,
        }
    }

    /// The arm angle of arm `u`.
    pub fn arm_angle(&self, u: usize) -> Option<f64> {
        self.units[u].arm_angle
    }

    /// The physical TCP `phys` expressed as the TCP of `tool` in `wobj`.
    pub fn convert(&self, u: usize, phys: &Isometry3<f64>, tool: &Value, wobj: &Value) -> Option<Isometry3<f64>> {
        let flange = phys * self.units[u].tool.inverse();
        let tcp = flange * tool_frame(tool)?;
        Some(wobj_frame(wobj)?.inverse() * tcp)
    }

    /// The physical TCP (base frame) that puts `tool` at `target` in `wobj`.
    pub fn physical_goal(&self, u: usize, target: &Isometry3<f64>, tool: &Value, wobj: &Value) -> Option<Isometry3<f64>> {
        let tcp_world = wobj_frame(wobj)? * target;
        let flange = tcp_world * tool_frame(tool)?.inverse();
        Some(flange * self.units[u].tool)
    }

    /// Joint angles of arm `u` in degrees.
    pub fn joints_deg(&self, u: usize) -> Option<Vec<f64>> {
        self.ctl.joint_sample(self.units[u].id).map(|s| s.q.iter().map(|q| q.to_degrees()).collect())
    }

    /// The TCP of joint angles `q` (degrees) of arm `u`.
    pub fn forward(&self, u: usize, q: &[f64]) -> Option<Isometry3<f64>> {
        let rad: Vec<f64> = q.iter().map(|v| v.to_radians()).collect();
        self.ctl.forward(self.units[u].id, &rad)
    }

    /// A test-signal channel of a task.
    pub fn test_signal(&self, ch: i64) -> Option<f64> {
        let t = self.test_signals.get(&ch)?;
        let s = self.ctl.joint_sample(t.unit)?;
        let i = t.axis.checked_sub(1)?;
        if i >= s.q.len() {
            return Some(0.0);
        }
        Some(match t.id {
            4002 => s.tau_mot[i],
            4003 => s.tau_ff[i] + s.tau_grav[i],
            _ => 0.0,
        })
    }

    /// The value of a signal: an analog force input reads the arm's F/T sensor (base
    /// frame), a digital output its last value.
    pub fn signal(&self, h: u64) -> f64 {
        match self.signals.get(h as usize).map(|s| &s.1) {
            Some(SignalKind::Force(unit, axis)) => match self.units.iter().position(|u| u.id == *unit) {
                Some(u) => self.base_wrench(u)[(*axis).min(5)],
                None => 0.0,
            },
            _ => self.outputs.get(&h).copied().unwrap_or(0.0),
        }
    }

    /// The contact force of arm `u` in the base frame (FCGetForce).
    pub fn fc_force(&self, u: usize) -> [f64; 6] {
        self.base_wrench(u)
    }

    /// The latest wrench of arm `u` in base-frame axes (samples are in the task frame).
    pub fn base_wrench(&self, u: usize) -> [f64; 6] {
        let unit = &self.units[u];
        if let Some(w) = unit.wrench.get() {
            return w;
        }
        let Some(s) = self.ctl.sample(unit.id) else { return [0.0; 6] };
        let w = s.wrench();
        let r = unit.frame.rotation;
        let f = r * nalgebra::Vector3::new(w[0], w[1], w[2]);
        let t = r * nalgebra::Vector3::new(w[3], w[4], w[5]);
        let w = [f.x, f.y, f.z, t.x, t.y, t.z];
        unit.wrench.set(Some(w));
        w
    }

    /// Sets arm `u`'s controller task frame.
    pub fn set_frame(&mut self, u: usize, frame: Isometry3<f64>) -> Result<(), String> {
        let id = self.units[u].id;
        self.ctl.set_task_frame(id, frame).map_err(|e| e.to_string())?;
        self.units[u].frame = frame;
        self.units[u].wrench.set(None);
        Ok(())
    }

    /// Seconds on a clock.
    pub fn clock_read(&self, key: ClockKey) -> f64 {
        match self.clocks.get(&key) {
            Some((Some(since), acc)) => acc + (self.time() - since),
            Some((None, acc)) => *acc,
            None => 0.0,
        }
    }

    /// After a controller step: drains the controller's events into the arms' finished
    /// sets and forgets the wrenches read from the samples before it.
    pub fn drain_events(&mut self) {
        for u in &self.units {
            u.wrench.set(None);
        }
        while let Some(e) = self.ctl.poll_event() {
            let unit = e.unit();
            let Some(u) = self.units.iter_mut().find(|u| u.id == unit) else { continue };
            match e {
                ControllerEvent::MotionFinished { command, outcome, .. } => {
                    u.finished.insert(command, outcome);
                    if u.command == Some(command) {
                        u.command = None;
                    }
                }
                ControllerEvent::ToolFinished { command, .. } => {
                    u.tool_done.insert(command);
                }
            }
        }
    }

    /// Arrives at rendezvous `key` for `members`; true when every member has arrived (the
    /// rendezvous is released for all of them). Call [`World::released`] while waiting.
    pub fn arrive(&mut self, key: &str, task: usize, members: &[usize]) -> u64 {
        let r = self.rendezvous.entry(key.to_string()).or_default();
        let gen = r.released.get(&task).copied().unwrap_or(0);
        r.arrived.insert(task);
        if members.iter().all(|m| r.arrived.contains(m)) {
            for m in members {
                r.arrived.remove(m);
                *r.released.entry(*m).or_insert(0) += 1;
            }
        }
        gen
    }

    /// True when `task`'s arrival at `key` (made at generation `gen`) has been released.
    pub fn released(&self, key: &str, task: usize, gen: u64) -> bool {
        self.rendezvous.get(key).and_then(|r| r.released.get(&task)).is_some_and(|g| *g > gen)
    }

    /// Leaves a rendezvous without it completing (a timeout).
    pub fn leave(&mut self, key: &str, task: usize) {
        if let Some(r) = self.rendezvous.get_mut(key) {
            r.arrived.remove(&task);
        }
    }

    /// The rotation of a frame as a quaternion, for messages.
    pub fn rot(r: &UnitQuaternion<f64>) -> [f64; 4] {
        [r.w, r.i, r.j, r.k]
    }
}
