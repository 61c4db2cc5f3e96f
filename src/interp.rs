//! The interpreter: runs a linked [`Program`] on a [`Controller`] (thesis 7.2.4, 7.3.2 and
//! 11.4.4).
//!
//! Every arm runs its skill net in order; a skill starts once the previous skill of its arm
//! has finished and every skill its [`Program::sync`] points wait for has succeeded. Within a
//! skill, each part's motion net runs from its initial state to a goal. Per control cycle
//! and active arm the interpreter reads the arm's sample (the current 12-D state), runs the
//! supervision step of [`supervise`] (desired state, tolerance tube, active transitions in
//! priority order) and fires at most one transition. Entering a state issues its robot
//! command with its control values; tool states wait for the tool-finished event; complete,
//! success and failure states are left by their transitions in the next cycle; a goal hands
//! over to the next part or skill.
//!
//! Command semantics: position axes of a setpoint are absolute task-frame values; the axes a
//! state does not control keep the arm's *programmed* pose (the goal of its last motion, as
//! RAPID's `Offs(CRobT(), ...)` does), so a motion left early within its tolerance does not
//! carry its error into the next one. `offsetMotion` and `toolOffsetMotion` therefore go to
//! the controller as linear moves to the resolved goal; `collisionOffsetMotion` as a move
//! until contact by the offset from the programmed pose. Leaving a motion state does not
//! stop its motion: it goes on until the next motion command replaces it (a
//! position-controlled push through a snap-fit latch keeps going while the quality criteria
//! are evaluated). Entering a tool state stops the arm first: tool actions happen at rest,
//! so a gripper never opens while the arm still pushes on a contact; so does a composite's
//! hand-over, so the next part starts from rest. After a force motion the programmed pose
//! is the measured one in every axis (the contact decided where it ended). rz is unwrapped
//! along trajectory nodes (a five-turn drive interpolates five turns) and compared modulo
//! 360 in conditions. A `failure` exit is reported with the peaks of what the state's other
//! exits compared ([`InterpError::FailureExit`]).
//!
//! Error paths (a run never hangs): a state active longer than its budget, a motion that
//! ended with no transition firing within the settle time, a retry whose bound is used up,
//! or a force dropout longer than the limit in a state whose exits compare forces stop the arm and
//! enter the part's failure state, whose own transitions retract and reach a failure goal.
//! Without a failure state, or when that path fails too, the skill ends with an error. Any
//! failure or error ends the run (the other arms stop); a cycle budget bounds the whole run.
//!
//! The supervision step allocates nothing; the trace goes to a [`TraceSink`].

mod command;
pub mod error;
mod report;
mod states;
pub mod supervise;
#[cfg(test)]
mod tests;
pub mod trace;
mod waited;

pub use error::{InterpError, EXPLANATIONS};
pub use report::{outcome_of, skill_report, RunOutcome, RunReport, SkillReport, SkillResult};
pub use command::matrix_to_iso;
pub use supervise::CompiledPart;
pub use trace::{Cause, Fired, NoTrace, Recorder, TraceRow, TraceSink};

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

use crate::controller::{iso_to_pose, pose_to_iso, CommandId, Controller, ControllerEvent, MotionOutcome, OffsetFrame, Pose, RobotCommand, Sample, Setpoint, UnitId};
use crate::ir::{Command, ControlMode, StateKind, TransitionKind};
use crate::plan::Matrix;
use crate::program::{NetState, Program};
use crate::span::Span;
use supervise::{StepInput, StepOutput};

/// Settings of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunOptions {
    /// Base time budget of every state, s; motion states add twice their nominal duration.
    pub state_timeout: f64,
    /// How long after its motion ended a motion state may still be left by a transition, s.
    pub settle: f64,
    /// Longest force dropout tolerated in a force-supervised state, s.
    pub dropout_limit: f64,
    /// Cycle budget of the whole run.
    pub max_cycles: u64,
    /// Force limit of `collisionOffsetMotion`, N.
    pub collision_force: f64,
    /// First-aid retraction of `collisionOffsetMotion`, mm.
    pub collision_retract: f64,
}

impl Default for RunOptions {
    fn default() -> Self {
        RunOptions {
            state_timeout: 10.0,
            settle: 0.2,
            dropout_limit: 0.1,
            // One simulated hour at the 4 ms cycle.
            max_cycles: 900_000,
            collision_force: 20.0,
            collision_retract: 2.0,
        }
    }
}

/// The simulator arms for `program`: one per arm, named by its mechanical unit, starting
/// at its home pose (a scene's `[[arm]]` tables may override them).
pub fn sim_arms(program: &Program) -> Vec<crate::sim::ArmConfig> {
    program
        .arms
        .iter()
        .map(|a| crate::sim::ArmConfig {
            name: a.mec_unit.clone(),
            home: a.home,
            start: a.home,
            limits: Default::default(),
            gripper: Default::default(),
        })
        .collect()
}

/// The active part run of an arm.
#[derive(Debug, Clone)]
struct Active {
    skill: usize,
    part: usize,
    state: usize,
    skill_start: f64,
    entered: f64,
    budget: f64,
    command: Option<CommandId>,
    motion_end: Option<(f64, MotionOutcome)>,
    tool_done: bool,
    retries: Vec<u32>,
    outcome: Option<bool>,
    recovering: bool,
    dropout_since: Option<f64>,
    interrupts: u32,
    retry_count: u32,
    error: Option<InterpError>,
    goal: Option<String>,
    /// Extremes of every dim since the state was entered (valid force readings only), for
    /// the report of a failure exit.
    lo: [f64; crate::dims::NDIMS],
    hi: [f64; crate::dims::NDIMS],
}

#[derive(Debug, Clone)]
struct ArmRun {
    unit: UnitId,
    next: usize,
    active: Option<Active>,
    programmed: Pose,
    /// Axes whose programmed value is the measured one: every axis after a force motion.
    force_axes: u8,
    frame: Isometry3<f64>,
    /// The move to the home pose before the first skill (None before it is issued, and
    /// when the arm already stood there), and whether it has ended.
    homing: Option<CommandId>,
    homed: bool,
    /// Whether the arm's last motion state had a transition with a force or torque
    /// condition: the next force-supervised motion tares the reading only when it did not.
    supervised_last: bool,
}

/// The interpreter for one program: compiled nets and run-time state. Most users call
/// [`run`]; the type exists so benchmarks and tools can reuse the compiled nets.
#[derive(Debug, Clone)]
pub struct Interpreter<'p> {
    program: &'p Program,
    /// Compiled parts: arm -> skill -> part.
    pub compiled: Vec<Vec<Vec<CompiledPart>>>,
    options: RunOptions,
}

/// How far from its home pose an arm may stand at the start and begin its first skill
/// without moving home first (mm, and degrees per Euler angle).
pub const HOME_TOLERANCE_MM: f64 = 0.1;
/// See [`HOME_TOLERANCE_MM`].
pub const HOME_TOLERANCE_DEG: f64 = 0.1;

/// Runs `program` on `controller` until every skill has finished, one fails, or the cycle
/// budget is used up. Setup problems (an arm the controller does not have, a net without
/// initial state) are returned as `Err` before anything moves.
pub fn run<C: Controller>(program: &Program, controller: &mut C, options: &RunOptions, trace: &mut dyn TraceSink) -> Result<RunReport, Vec<InterpError>> {
    Interpreter::new(program, options.clone()).run(controller, trace)
}

/// The trace row of arm `arm` at `(skill, part, state)` in a cycle with this sample and step.
#[inline]
fn trace_row(time: f64, arm: usize, at: (usize, usize, usize), sample: &Sample, out: &StepOutput, fired: Option<Fired>) -> TraceRow {
    TraceRow {
        time,
        arm,
        skill: at.0,
        part: at.1,
        state: at.2,
        current: sample.state,
        desired: out.desired,
        deviation: out.deviation,
        wrench_valid: sample.wrench_valid,
        fired,
    }
}

struct Engine<'a, 'p, C: Controller> {
    it: &'a Interpreter<'p>,
    ctl: &'a mut C,
    arms: Vec<ArmRun>,
    reports: Vec<Vec<Option<SkillReport>>>,
    errors: Vec<InterpError>,
    stop: bool,
    trace: &'a mut dyn TraceSink,
    /// The sink keeps rows ([`TraceSink::wants_rows`]); otherwise none are built.
    rows: bool,
}

impl<'p> Interpreter<'p> {
    /// Compiles the nets of `program`.
    pub fn new(program: &'p Program, options: RunOptions) -> Interpreter<'p> {
        let compiled = program
            .arms
            .iter()
            .map(|a| a.skills.iter().map(|s| s.parts.iter().map(CompiledPart::new).collect()).collect())
            .collect();
        Interpreter { program, compiled, options }
    }

    /// Runs the program (see [`run`]).
    pub fn run<C: Controller>(&self, controller: &mut C, trace: &mut dyn TraceSink) -> Result<RunReport, Vec<InterpError>> {
        let mut setup = Vec::new();
        let mut arms = Vec::with_capacity(self.program.arms.len());
        for a in &self.program.arms {
            match controller.unit(&a.mec_unit) {
                Some(unit) => {
                    let programmed = controller.sample(unit).map(|s| s.pose()).unwrap_or(a.home);
                    arms.push(ArmRun { unit, next: 0, active: None, programmed, force_axes: 0, frame: Isometry3::identity(), homing: None, homed: false, supervised_last: false });
                }
                None if a.skills.is_empty() => {
                    arms.push(ArmRun { unit: UnitId(usize::MAX), next: 0, active: None, programmed: a.home, force_axes: 0, frame: Isometry3::identity(), homing: None, homed: true, supervised_last: false });
                }
                None => setup.push(InterpError::UnknownUnit { unit: a.mec_unit.clone(), arm: a.number, location: Span::default() }),
            }
            for s in &a.skills {
                if s.parts.iter().any(|p| !p.net.states.iter().any(|st| st.kind == StateKind::Initial)) {
                    setup.push(InterpError::NoInitialState { skill: trace::skill_name(s), location: Span::default() });
                }
            }
        }
        if !setup.is_empty() {
            return Err(setup);
        }
        let reports = self.program.arms.iter().map(|a| vec![None; a.skills.len()]).collect();
        let rows = trace.wants_rows();
        let mut e = Engine { it: self, ctl: controller, arms, reports, errors: Vec::new(), stop: false, trace, rows };
        let cycles = e.run_loop();
        Ok(e.finish(cycles))
    }
}

impl<C: Controller> Engine<'_, '_, C> {
    fn program(&self) -> &Program {
        self.it.program
    }

    fn skill_label(&self, arm: usize, skill: usize) -> String {
        self.program().arms.get(arm).and_then(|a| a.skills.get(skill)).map(trace::skill_name).unwrap_or_default()
    }

    /// The skill (with its state) and the plan action an error of the controller's step is
    /// about: the active skill of the arm an unreachable pose names; nothing for the rest.
    fn step_error_site(&self, err: &crate::controller::ControllerError) -> (String, Span) {
        let crate::controller::ControllerError::Unreachable { unit, .. } = err else { return (String::new(), Span::default()) };
        let Some(a) = self.program().arms.iter().position(|p| p.mec_unit == *unit) else { return (String::new(), Span::default()) };
        let Some(act) = self.arms.get(a).and_then(|x| x.active.as_ref()) else { return (String::new(), Span::default()) };
        let skill = self.program().arms.get(a).and_then(|p| p.skills.get(act.skill));
        let state = skill.and_then(|s| s.parts.get(act.part)).and_then(|p| p.net.states.get(act.state)).map_or("?", |s| s.name.as_str());
        // A transfer the linker inserted has no action of its own: it leads to the next
        // skill's, so that action is where the plan commands the pose.
        let later = self.program().arms.get(a).map_or(&[][..], |p| p.skills.get(act.skill + 1..).unwrap_or_default());
        let location = skill
            .and_then(|s| s.actions.get(act.part).or(s.actions.first()))
            .or_else(|| later.iter().find_map(|s| s.actions.first()))
            .map_or_else(Span::default, |ac| ac.span);
        (format!("{}, state `{state}`", self.skill_label(a, act.skill)), location)
    }

    fn run_loop(&mut self) -> u64 {
        let mut cycles: u64 = 0;
        loop {
            while let Some(ev) = self.ctl.poll_event() {
                self.route(&ev);
            }
            for a in 0..self.arms.len() {
                if self.stop {
                    break;
                }
                self.try_start(a);
                self.cycle_arm(a);
            }
            if self.stop {
                self.stop_all();
                break;
            }
            let busy = self.arms.iter().enumerate().any(|(i, a)| a.active.is_some() || self.program().arms.get(i).is_some_and(|p| a.next < p.skills.len()));
            if !busy {
                break;
            }
            if cycles >= self.it.options.max_cycles {
                self.errors.push(InterpError::StepBudget { cycles, time: self.ctl.time(), location: Span::default() });
                self.stop_all();
                break;
            }
            if let Err(err) = self.ctl.step() {
                let (skill, location) = self.step_error_site(&err);
                self.errors.push(InterpError::Controller { skill, source: err, location });
                self.stop_all();
                break;
            }
            cycles += 1;
        }
        cycles
    }

    fn route(&mut self, ev: &ControllerEvent) {
        let Some(arm) = self.arms.iter_mut().find(|a| a.unit == ev.unit()) else { return };
        if arm.homing.is_some_and(|c| c == ev.command()) {
            arm.homing = None;
            arm.homed = true;
            return;
        }
        let Some(act) = arm.active.as_mut() else { return };
        if act.command != Some(ev.command()) {
            return;
        }
        match ev {
            ControllerEvent::MotionFinished { outcome: MotionOutcome::Superseded, .. } => {}
            ControllerEvent::MotionFinished { outcome, time, .. } => act.motion_end = Some((*time, *outcome)),
            ControllerEvent::ToolFinished { .. } => act.tool_done = true,
        }
    }

    /// Starts the arm's next skill when its predecessors are done.
    fn try_start(&mut self, a: usize) {
        let Some(arm) = self.arms.get(a) else { return };
        if arm.active.is_some() {
            return;
        }
        let next = arm.next;
        let program = self.it.program;
        let Some(skill) = program.arms.get(a).and_then(|p| p.skills.get(next)) else { return };
        if !arm.homed {
            // An arm that does not stand at its home pose (the first skill's start pose)
            // moves there first, as the emitted RAPID does, at the first skill's speed.
            if arm.homing.is_none() {
                let home = program.arms.get(a).map_or(arm.programmed, |p| p.home);
                let here = self.ctl.sample(arm.unit).map(|s| s.pose()).unwrap_or(home);
                let off = (0..3).map(|k| (here[k] - home[k]).powi(2)).sum::<f64>().sqrt() > HOME_TOLERANCE_MM
                    || (3..6).any(|k| supervise::diff(k, here[k], home[k]).abs() > HOME_TOLERANCE_DEG);
                let unit = arm.unit;
                if !off {
                    if let Some(arm) = self.arms.get_mut(a) {
                        arm.homed = true;
                    }
                } else {
                    match self.ctl.command(unit, RobotCommand::Home { speed: skill.speed.max(1.0) }) {
                        Ok(id) => {
                            if let Some(arm) = self.arms.get_mut(a) {
                                arm.homing = Some(id);
                                arm.programmed = home;
                            }
                        }
                        Err(err) => {
                            self.errors.push(InterpError::Controller { skill: trace::skill_name(skill), source: err, location: Span::default() });
                            self.stop = true;
                        }
                    }
                    return;
                }
            } else {
                return;
            }
        }
        let r = crate::program::SkillRef { arm: a, skill: next };
        let ready = program.waits_for(r).all(|b| {
            self.reports.get(b.arm).and_then(|v| v.get(b.skill)).and_then(|x| x.as_ref()).is_some_and(|x| x.result == SkillResult::Success)
        });
        if !ready {
            return;
        }
        let frame = matrix_to_iso(&skill.task_frame);
        let now = self.ctl.time();
        let Some(arm) = self.arms.get_mut(a) else { return };
        if frame != arm.frame {
            // Re-express the programmed pose in the new frame.
            let base = arm.frame * pose_to_iso(&arm.programmed);
            arm.programmed = iso_to_pose(&(frame.inverse() * base));
            arm.frame = frame;
            if let Err(err) = self.ctl.set_task_frame(arm.unit, frame) {
                self.errors.push(InterpError::Controller { skill: trace::skill_name(skill), source: err, location: Span::default() });
                self.stop = true;
                return;
            }
        }
        let act = self.new_active(a, next, 0, now, now);
        if let Some(arm) = self.arms.get_mut(a) {
            arm.active = Some(act);
        }
    }

    fn new_active(&self, a: usize, skill: usize, part: usize, skill_start: f64, now: f64) -> Active {
        let cp = self.it.compiled.get(a).and_then(|s| s.get(skill)).and_then(|p| p.get(part));
        let ntrans = self.program().arms.get(a).and_then(|x| x.skills.get(skill)).and_then(|s| s.parts.get(part)).map_or(0, |p| p.net.transitions.len());
        Active {
            skill,
            part,
            state: cp.and_then(|c| c.initial).unwrap_or(0),
            skill_start,
            entered: now,
            budget: self.it.options.state_timeout,
            command: None,
            motion_end: None,
            tool_done: false,
            retries: vec![0; ntrans],
            outcome: None,
            recovering: false,
            dropout_since: None,
            interrupts: 0,
            retry_count: 0,
            error: None,
            goal: None,
            lo: [f64::INFINITY; crate::dims::NDIMS],
            hi: [f64::NEG_INFINITY; crate::dims::NDIMS],
        }
    }

    /// One supervision cycle of arm `a`.
    fn cycle_arm(&mut self, a: usize) {
        let it = self.it;
        let unit = self.arms.get(a).map(|x| x.unit);
        if let Some(sample) = unit.and_then(|u| self.ctl.sample(u)) {
            if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
                // Poses always, wrenches while the reading is valid (a held reading is no peak).
                let dims = if sample.wrench_valid { crate::dims::NDIMS } else { 6 };
                for k in 0..dims {
                    if let (Some(l), Some(h), Some(v)) = (act.lo.get_mut(k), act.hi.get_mut(k), sample.state.get(k)) {
                        *l = l.min(*v);
                        *h = h.max(*v);
                    }
                }
            }
        }
        let Some(arm) = self.arms.get(a) else { return };
        let Some(act) = arm.active.as_ref() else { return };
        let Some(sample) = self.ctl.sample(arm.unit) else { return };
        let Some(cp) = it.compiled.get(a).and_then(|s| s.get(act.skill)).and_then(|p| p.get(act.part)) else { return };
        let now = self.ctl.time();
        let input = StepInput { wrench_valid: sample.wrench_valid, tool_finished: act.tool_done, motion_finished: act.motion_end.is_some() };
        let out = cp.step(act.state, &sample.state, input, &act.retries);
        let at = (act.skill, act.part, act.state);
        if let Some(ti) = out.fired {
            let Some(t) = cp.transitions.get(ti).copied() else { return };
            let fired = Fired::Transition { index: t.index };
            if self.rows {
                self.trace.row(&trace_row(now, a, at, &sample, &out, Some(fired)));
            }
            self.trace.fired(a, at, fired);
            if t.kind == TransitionKind::Failure {
                self.report_failure_exit(a, at, &t, now);
            }
            self.fire(a, &t, now);
            return;
        }
        // No transition: the error conditions, most specific first.
        let st = cp.states.get(act.state).copied();
        // A dropout matters where the exits depend on forces; elsewhere (a retraction whose
        // node also has force bounds) it only suspends the wrench part of the tube.
        let forces = st.is_some_and(|s| cp.transitions.get(s.start as usize..s.end as usize).unwrap_or(&[]).iter().any(|t| t.wrench));
        let dropout_since = if sample.wrench_valid { None } else { Some(act.dropout_since.unwrap_or(now)) };
        let cause = if out.exhausted.is_some() {
            Some(Cause::RetryBound)
        } else if forces && dropout_since.is_some_and(|t0| now - t0 > it.options.dropout_limit) {
            Some(Cause::SensorDropout)
        } else if act.motion_end.is_some_and(|(t, _)| now - t >= it.options.settle) {
            Some(Cause::MotionEnded)
        } else if now - act.entered > act.budget {
            Some(Cause::Timeout)
        } else {
            None
        };
        if let Some(arm) = self.arms.get_mut(a) {
            if let Some(act) = arm.active.as_mut() {
                act.dropout_since = dropout_since;
            }
        }
        if let Some(c) = cause {
            if self.rows {
                self.trace.row(&trace_row(now, a, at, &sample, &out, Some(Fired::Error { cause: c })));
            }
            self.trace.fired(a, at, Fired::Error { cause: c });
            let exhausted = out.exhausted.and_then(|i| cp.transitions.get(i)).map(|t| t.index);
            let waited = match c {
                Cause::Timeout | Cause::MotionEnded => {
                    let part = it.program.arms.get(a).and_then(|x| x.skills.get(at.0)).and_then(|s| s.parts.get(at.1));
                    waited::describe(cp, part, at.2, &sample.state)
                }
                _ => String::new(),
            };
            self.error_path(a, c, exhausted, waited, now);
            return;
        }
        if self.rows {
            self.trace.row(&trace_row(now, a, at, &sample, &out, None));
        }
    }

    /// Records why a `failure` exit fired: the exits it left behind with their thresholds
    /// and the peak readings of the state ([`InterpError::FailureExit`]).
    fn report_failure_exit(&mut self, a: usize, at: (usize, usize, usize), t: &supervise::CTransition, now: f64) {
        let it = self.it;
        let Some(act) = self.arms.get(a).and_then(|x| x.active.as_ref()) else { return };
        let Some(cp) = it.compiled.get(a).and_then(|s| s.get(at.0)).and_then(|p| p.get(at.1)) else { return };
        let skill = it.program.arms.get(a).and_then(|x| x.skills.get(at.0));
        let part = skill.and_then(|s| s.parts.get(at.1));
        let name = |i: usize| part.and_then(|p| p.net.states.get(i)).map_or("?".to_string(), |s| s.name.clone());
        let waited = waited::describe_peaks(cp, part, at.2, t.index, &act.lo, &act.hi);
        let mut label = self.skill_label(a, at.0);
        if skill.is_some_and(|s| s.parts.len() > 1) {
            label = format!("{label} ({})", part.map_or("", |p| p.skill.as_str()));
        }
        let location = skill.and_then(|s| s.actions.get(at.1).or(s.actions.first())).map_or_else(Span::default, |ac| ac.span);
        let err = InterpError::FailureExit { skill: label, state: name(at.2), to: name(t.to), time: now, waited, location };
        self.errors.push(err.clone());
        if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
            act.error = Some(err);
        }
    }

    /// Fires transition `t` of arm `a`'s active part.
    fn fire(&mut self, a: usize, t: &supervise::CTransition, now: f64) {
        let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) else { return };
        if let Some(c) = act.retries.get_mut(t.index) {
            *c += 1;
        }
        match t.kind {
            TransitionKind::Retry => act.retry_count += 1,
            TransitionKind::Interrupt => act.interrupts += 1,
            _ => {}
        }
        let to = t.to;
        self.enter(a, to, now);
    }

    /// Issues a command to arm `a`; a refusal ends the skill with an error.
    fn command(&mut self, a: usize, cmd: RobotCommand) -> Option<CommandId> {
        let unit = self.arms.get(a)?.unit;
        match self.ctl.command(unit, cmd) {
            Ok(id) => Some(id),
            Err(err) => {
                let skill = self.arms.get(a).and_then(|x| x.active.as_ref()).map(|x| self.skill_label(a, x.skill)).unwrap_or_default();
                let e = InterpError::Controller { skill, source: err, location: Span::default() };
                self.end_skill(a, SkillResult::Error, Some(e));
                None
            }
        }
    }

    fn finish(self, cycles: u64) -> RunReport {
        let program = self.program();
        let mut skills = Vec::with_capacity(program.order.len());
        for r in &program.order {
            let rep = self.reports.get(r.arm).and_then(|v| v.get(r.skill)).cloned().flatten();
            match rep.or_else(|| self.report(r.arm, r.skill, 0.0, 0.0, SkillResult::NotRun)) {
                Some(x) => skills.push(x),
                None => continue,
            }
        }
        let budget = self.errors.iter().any(|e| matches!(e, InterpError::StepBudget { .. } | InterpError::Controller { .. }));
        let outcome = outcome_of(&skills, budget);
        RunReport { skills, total_time: self.ctl.time(), cycles, errors: self.errors, outcome }
    }
}

/// The ` It waited for ...` sentence of a run-time diagnostic, empty when there was nothing.
fn waited_for(waited: &str) -> String {
    if waited.is_empty() {
        String::new()
    } else {
        format!(". It waited for {waited}")
    }
}
