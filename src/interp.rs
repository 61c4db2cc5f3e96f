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

pub mod error;
pub mod supervise;
#[cfg(test)]
mod tests;
pub mod trace;
mod waited;

pub use error::{InterpError, EXPLANATIONS};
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

/// How a skill ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SkillResult {
    /// Reached a success goal (every part did).
    Success,
    /// Reached a failure goal (by its transitions, or on the error path).
    Failure,
    /// Ended on an error with no failure path left.
    Error,
    /// Stopped because another skill failed.
    Stopped,
    /// Never started.
    NotRun,
}

impl SkillResult {
    /// The word shown in reports.
    pub fn name(self) -> &'static str {
        match self {
            SkillResult::Success => "success",
            SkillResult::Failure => "failure",
            SkillResult::Error => "error",
            SkillResult::Stopped => "stopped",
            SkillResult::NotRun => "not run",
        }
    }
}

/// The report of one skill.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkillReport {
    /// Index into [`Program::arms`].
    pub arm: usize,
    /// Index into the arm's skills.
    pub skill: usize,
    /// Position in [`Program::order`].
    pub step: usize,
    /// Task name.
    pub task: String,
    /// Activities of the skill's actions (`(transfer)` for an inserted transfer).
    pub activities: Vec<String>,
    /// Arm number.
    pub arm_number: u32,
    /// TCP speed, mm/s.
    pub speed: f64,
    /// Template name.
    pub template: String,
    /// Parametrization number.
    pub number: u32,
    /// True for an inserted transfer.
    pub inserted: bool,
    /// Simulated start time, s.
    pub start: f64,
    /// Simulated end time, s.
    pub end: f64,
    /// Result.
    pub result: SkillResult,
    /// The goal state reached by the last part run (None when none was).
    pub goal: Option<String>,
    /// Interruption transitions fired.
    pub interrupts: u32,
    /// Retry transitions fired.
    pub retries: u32,
    /// The error that sent the skill down its error path, if one did (serialized as its
    /// message).
    #[serde(serialize_with = "ser_opt_error")]
    pub error: Option<InterpError>,
}

impl SkillReport {
    /// Simulated duration, s.
    pub fn duration(&self) -> f64 {
        (self.end - self.start).max(0.0)
    }

    /// The progress line of a finished skill: task, skill, arm, simulated time, result.
    pub fn progress_line(&self) -> String {
        let goal = self.goal.as_deref().map(|g| format!(" ({g})")).unwrap_or_default();
        let extra = match (self.interrupts, self.retries) {
            (0, 0) => String::new(),
            (i, r) => format!(", {i} interruption{}, {r} retr{}", if i == 1 { "" } else { "s" }, if r == 1 { "y" } else { "ies" }),
        };
        format!(
            "[{:>8.3} s] step {:>2} {} / {}{}{} / arm {}: {}{} in {:.2} s{}",
            self.end,
            self.step + 1,
            self.task,
            self.template,
            if self.inserted { " *" } else { " " },
            self.number,
            self.arm_number,
            self.result.name(),
            goal,
            self.duration(),
            extra
        )
    }
}

/// How the whole run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunOutcome {
    /// Every skill reached a success goal.
    Success,
    /// A skill reached a failure goal.
    Failure,
    /// A skill ended on an error, or the run hit its budget.
    Error,
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    /// One report per skill, in linking order ([`Program::order`]).
    pub skills: Vec<SkillReport>,
    /// Simulated time at the end, s.
    pub total_time: f64,
    /// Control cycles run.
    pub cycles: u64,
    /// Every error (also those attached to skills), in the order they happened (serialized
    /// as messages).
    #[serde(serialize_with = "ser_errors")]
    pub errors: Vec<InterpError>,
    /// The outcome.
    pub outcome: RunOutcome,
}

impl RunReport {
    /// The process exit status of `skillc run`: 0 success, 3 a failure goal, 1 errors.
    pub fn exit_code(&self) -> u8 {
        match self.outcome {
            RunOutcome::Success => 0,
            RunOutcome::Failure => 3,
            RunOutcome::Error => 1,
        }
    }

    /// The summary table (like thesis Table 12.1) with the simulated time of every step,
    /// the sum of the step times and the run time (arms overlap, so the run can be shorter).
    pub fn table(&self) -> String {
        let header = ["Step", "Task", "Activity", "Arm", "Speed", "Skill template", "Nr.", "Time", "Result"];
        let mut rows: Vec<[String; 9]> = Vec::new();
        let mut last_task = String::new();
        for s in &self.skills {
            let task = if s.task != last_task { s.task.clone() } else { String::new() };
            last_task = s.task.clone();
            let ran = !matches!(s.result, SkillResult::NotRun);
            rows.push([
                (s.step + 1).to_string(),
                task,
                s.activities.join(" + "),
                s.arm_number.to_string(),
                format!("{} mm/s", crate::program::num(s.speed)),
                s.template.clone(),
                format!("{}{}", if s.inserted { "*" } else { "" }, s.number),
                if ran { format!("{:.2} s", s.duration()) } else { "-".into() },
                match &s.goal {
                    Some(g) if ran => format!("{} ({g})", s.result.name()),
                    _ => s.result.name().to_string(),
                },
            ]);
        }
        let mut out = crate::program::text_table(header, &rows);
        let sum: f64 = self.skills.iter().filter(|s| s.result != SkillResult::NotRun).map(SkillReport::duration).sum();
        out.push_str(&format!("Sum of step times: {sum:.2} s\n"));
        out.push_str(&format!("Run time (simulated, arms in parallel): {:.2} s in {} cycles\n", self.total_time, self.cycles));
        out
    }
}

fn ser_opt_error<S: serde::Serializer>(e: &Option<InterpError>, s: S) -> Result<S::Ok, S::Error> {
    match e {
        Some(e) => s.serialize_some(&e.to_string()),
        None => s.serialize_none(),
    }
}

fn ser_errors<S: serde::Serializer>(e: &[InterpError], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(e.iter().map(|x| x.to_string()))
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

/// The robot command for entering a motion or tool state, and the nominal duration of the
/// motion (s, 0 when unknown).
fn command_for(st: &NetState, programmed: &mut Pose, home: &Pose, speed: f64, opts: &RunOptions) -> Option<(RobotCommand, f64)> {
    let cmd = st.command?;
    let goal = |programmed: &Pose| {
        let mut g = *programmed;
        if let Some(c) = &st.control {
            for (i, sp) in c.setpoint.iter().enumerate() {
                if sp.mode == ControlMode::Position {
                    if let Some(x) = g.get_mut(i) {
                        *x = sp.value;
                    }
                }
            }
        }
        g
    };
    let nominal = |from: &Pose, to: &Pose| {
        let d = ((to[0] - from[0]).powi(2) + (to[1] - from[1]).powi(2) + (to[2] - from[2]).powi(2)).sqrt();
        if speed > 0.0 {
            d / speed
        } else {
            0.0
        }
    };
    Some(match cmd {
        Command::LinearMotion | Command::OffsetMotion | Command::ToolOffsetMotion => {
            let g = goal(programmed);
            let t = nominal(programmed, &g);
            *programmed = g;
            (RobotCommand::MoveLinear { target: g, speed }, t)
        }
        Command::CollisionOffsetMotion => {
            let g = goal(programmed);
            let mut offset = [0.0; 6];
            for (o, (a, b)) in offset.iter_mut().zip(g.iter().zip(programmed.iter())) {
                *o = a - b;
            }
            let t = nominal(programmed, &g);
            *programmed = g;
            let c = RobotCommand::MoveUntilContact {
                offset,
                frame: OffsetFrame::Task,
                speed,
                force_limit: opts.collision_force,
                retract: opts.collision_retract,
            };
            (c, t)
        }
        Command::HomeMotion => {
            let t = nominal(programmed, home);
            *programmed = *home;
            (RobotCommand::Home { speed }, t)
        }
        Command::IdleState => (RobotCommand::Idle, 0.0),
        Command::ForceMotion => {
            let mut value = *programmed;
            let mut mode = [ControlMode::Unused; 6];
            if let Some(c) = &st.control {
                for (i, sp) in c.setpoint.iter().enumerate() {
                    if let (Some(v), Some(m)) = (value.get_mut(i), mode.get_mut(i)) {
                        *m = sp.mode;
                        if sp.mode != ControlMode::Unused {
                            *v = sp.value;
                        }
                    }
                }
            }
            for (i, m) in mode.iter().enumerate() {
                if *m == ControlMode::Position {
                    if let (Some(p), Some(v)) = (programmed.get_mut(i), value.get(i)) {
                        *p = *v;
                    }
                }
            }
            (RobotCommand::ForceControl { setpoint: Setpoint { value, mode }, speed }, 0.0)
        }
        Command::SpiralMotion => {
            let sp = st.spiral?;
            let mut value = *programmed;
            let mut mode = [ControlMode::Unused; 6];
            if let Some(c) = &st.control {
                for (i, s) in c.setpoint.iter().enumerate().skip(2) {
                    if let (Some(v), Some(m)) = (value.get_mut(i), mode.get_mut(i)) {
                        *m = s.mode;
                        if s.mode != ControlMode::Unused {
                            *v = s.value;
                        }
                    }
                }
            }
            let t = crate::sim::spiral::SpiralPath { pitch: sp.pitch, radius: sp.radius }.duration(sp.passes, speed);
            let c = RobotCommand::Spiral { setpoint: Setpoint { value, mode }, pitch: sp.pitch, radius: sp.radius, passes: sp.passes, speed };
            (c, t)
        }
        Command::OpenGripper => (RobotCommand::OpenGripper, 0.0),
        Command::CloseGripper => (RobotCommand::CloseGripper, 0.0),
    })
}

/// A row-major 4x4 matrix as an isometry (the rotation re-orthonormalized).
pub fn matrix_to_iso(m: &Matrix) -> Isometry3<f64> {
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r));
    Isometry3::from_parts(Translation3::new(m[3], m[7], m[11]), q)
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

    /// Enters state `to` of arm `a`'s active part and executes its action.
    fn enter(&mut self, a: usize, to: usize, now: f64) {
        let program = self.it.program;
        let Some(arm) = self.arms.get(a) else { return };
        let Some(act) = arm.active.as_ref() else { return };
        let (skill_i, part_i) = (act.skill, act.part);
        let Some(skill) = program.arms.get(a).and_then(|x| x.skills.get(skill_i)) else { return };
        let Some(st) = skill.parts.get(part_i).and_then(|p| p.net.states.get(to)) else { return };
        let home = program.arms.get(a).map_or([0.0; 6], |x| x.home);
        let sample_pose = self.ctl.sample(arm.unit).map(|s| s.pose());
        if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
            act.state = to;
            act.entered = now;
            act.budget = self.it.options.state_timeout;
            act.command = None;
            act.motion_end = None;
            act.tool_done = false;
            act.dropout_since = None;
            act.lo = [f64::INFINITY; crate::dims::NDIMS];
            act.hi = [f64::NEG_INFINITY; crate::dims::NDIMS];
        }
        match st.kind {
            StateKind::Success => self.set_outcome(a, true),
            StateKind::Failure => self.set_outcome(a, false),
            StateKind::Goal => {
                self.goal(a, &st.name, now);
                return;
            }
            _ => {}
        }
        if !matches!(st.kind, StateKind::Motion | StateKind::Tool) {
            return;
        }
        if st.kind == StateKind::Tool {
            // Tool actions happen at rest: a gripper must not open while the arm still
            // pushes on (Insert's descent after the completion criterion) or moves.
            self.command(a, RobotCommand::Idle);
        }
        let Some(arm) = self.arms.get_mut(a) else { return };
        if let Some(p) = sample_pose {
            for i in 0..6 {
                if arm.force_axes & (1 << i) != 0 {
                    if let (Some(x), Some(v)) = (arm.programmed.get_mut(i), p.get(i)) {
                        *x = *v;
                    }
                }
            }
        }
        let Some((cmd, nominal)) = command_for(st, &mut arm.programmed, &home, skill.speed, &self.it.options) else { return };
        arm.force_axes = 0;
        if let RobotCommand::ForceControl { setpoint, .. } | RobotCommand::Spiral { setpoint, .. } = &cmd {
            for (i, m) in setpoint.mode.iter().enumerate() {
                if *m == ControlMode::Force {
                    arm.force_axes |= 1 << i;
                }
            }
        }
        if matches!(cmd, RobotCommand::Spiral { .. }) {
            // The spiral ends where the search stopped: x and y are measured, like force axes.
            arm.force_axes |= 0b11;
        }
        if matches!(cmd, RobotCommand::ForceControl { .. }) {
            // A force motion ends where the contact let it go, in its force axes and in the
            // position axes it was left on early (a turn stopped by its bayonet): the next
            // motion starts from the measured pose in every axis.
            arm.force_axes = 0b11_1111;
        }
        // The tare rule (docs/language.md, "Taring the force reading"): a motion whose
        // exits compare forces or torques, after one whose exits did not, zeroes the
        // reading first. After a force-supervised motion the tool may still touch (a
        // back-off before a retry), and a tare there would zero the contact itself.
        let supervised = st.kind == StateKind::Motion
            && self.it.compiled.get(a).and_then(|s| s.get(skill_i)).and_then(|p| p.get(part_i)).is_some_and(|cp| cp.force_supervised(to));
        let tare = supervised && !arm.supervised_last;
        arm.supervised_last = supervised;
        let unit = arm.unit;
        if tare {
            if let Err(err) = self.ctl.tare(unit) {
                let e = InterpError::Controller { skill: self.skill_label(a, skill_i), source: err, location: Span::default() };
                self.end_skill(a, SkillResult::Error, Some(e));
                return;
            }
        }
        let id = self.command(a, cmd);
        if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
            act.command = id;
            act.budget = self.it.options.state_timeout + 2.0 * nominal;
        }
    }

    fn set_outcome(&mut self, a: usize, ok: bool) {
        if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
            act.outcome = Some(ok);
        }
    }

    /// A goal of the active part was reached.
    fn goal(&mut self, a: usize, name: &str, now: f64) {
        let program = self.it.program;
        let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) else { return };
        act.goal = Some(name.to_string());
        let failed = act.outcome == Some(false);
        let nparts = program.arms.get(a).and_then(|x| x.skills.get(act.skill)).map_or(0, |s| s.parts.len());
        if failed {
            self.end_skill(a, SkillResult::Failure, None);
        } else if act.part + 1 < nparts {
            // A hand-over: the part's last motion ends here, and the next part starts from
            // rest (a descent left running past Insert's `ok` would push on into the next
            // part's start).
            self.command(a, RobotCommand::Idle);
            let Some(act) = self.arms.get(a).and_then(|x| x.active.as_ref()) else { return };
            let (skill, part, start) = (act.skill, act.part + 1, act.skill_start);
            let (i, r) = (act.interrupts, act.retry_count);
            let mut next = self.new_active(a, skill, part, start, now);
            next.interrupts = i;
            next.retry_count = r;
            if let Some(arm) = self.arms.get_mut(a) {
                arm.active = Some(next);
            }
        } else {
            self.end_skill(a, SkillResult::Success, None);
        }
    }

    /// The error path: stop the arm and enter the failure state, or end the skill.
    fn error_path(&mut self, a: usize, cause: Cause, exhausted: Option<usize>, waited: String, now: f64) {
        let it = self.it;
        let Some(act) = self.arms.get(a).and_then(|x| x.active.as_ref()) else { return };
        let (skill_i, part_i, state_i) = (act.skill, act.part, act.state);
        let failure = it.compiled.get(a).and_then(|s| s.get(skill_i)).and_then(|p| p.get(part_i)).and_then(|c| c.failure);
        // A precondition that never holds means the net never started: nothing to recover.
        let started = it.compiled.get(a).and_then(|s| s.get(skill_i)).and_then(|p| p.get(part_i)).and_then(|c| c.states.get(state_i)).is_some_and(|s| s.kind != StateKind::Initial);
        let recover = started && !act.recovering && failure.is_some_and(|f| f != state_i);
        let part = it.program.arms.get(a).and_then(|x| x.skills.get(skill_i)).and_then(|s| s.parts.get(part_i));
        let name = |i: usize| part.and_then(|p| p.net.states.get(i)).map_or("?".to_string(), |s| s.name.clone());
        let recovery = match failure {
            Some(f) if recover => format!("the arm stopped and the net took its failure path through `{}`", name(f)),
            _ => "no failure path is left: the arm stopped and the run ends".to_string(),
        };
        let mut label = self.skill_label(a, skill_i);
        if part.is_some_and(|_| it.program.arms.get(a).and_then(|x| x.skills.get(skill_i)).is_some_and(|s| s.parts.len() > 1)) {
            label = format!("{label} ({})", part.map_or("", |p| p.skill.as_str()));
        }
        let state = name(state_i);
        // The plan action the state's part carries out (a composite's parts follow its
        // actions in order; an inserted transfer has none).
        let loc = it
            .program
            .arms
            .get(a)
            .and_then(|x| x.skills.get(skill_i))
            .and_then(|s| s.actions.get(part_i).or(s.actions.first()))
            .map_or_else(Span::default, |ac| ac.span);
        let err = match cause {
            Cause::Timeout => InterpError::StateTimeout { skill: label, state, budget: act.budget, time: now, recovery, waited: waited_for(&waited), location: loc },
            Cause::MotionEnded => {
                let outcome = match act.motion_end.map(|x| x.1) {
                    Some(MotionOutcome::Collision) => "collision",
                    Some(MotionOutcome::ProtectiveStop) => "protective stop",
                    _ => "goal reached",
                };
                InterpError::MotionEnded { skill: label, state, outcome: outcome.into(), time: now, recovery, waited: waited_for(&waited), location: loc }
            }
            Cause::RetryBound => {
                let t = exhausted.and_then(|i| part.and_then(|p| p.net.transitions.get(i)));
                let transition = t.map_or("?".to_string(), |t| t.label.clone().unwrap_or_else(|| format!("{}->{}", name(t.from), name(t.to))));
                InterpError::RetryBound { skill: label, transition, max: t.and_then(|t| t.max_retries).unwrap_or(0), time: now, recovery, location: loc }
            }
            Cause::SensorDropout => {
                let duration = act.dropout_since.map_or(0.0, |t0| now - t0);
                InterpError::SensorDropout { skill: label, state, duration, time: now, recovery, location: loc }
            }
        };
        self.errors.push(err.clone());
        self.command(a, RobotCommand::Idle);
        match failure {
            Some(f) if recover => {
                if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
                    act.recovering = true;
                    act.error = Some(err);
                }
                self.enter(a, f, now);
            }
            _ => self.end_skill(a, SkillResult::Error, Some(err)),
        }
    }

    fn report(&self, a: usize, skill_i: usize, start: f64, end: f64, result: SkillResult) -> Option<SkillReport> {
        skill_report(self.program(), a, skill_i, start, end, result)
    }

    /// Ends the active skill of arm `a`.
    fn end_skill(&mut self, a: usize, result: SkillResult, error: Option<InterpError>) {
        let now = self.ctl.time();
        let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.take()) else { return };
        if let Some(arm) = self.arms.get_mut(a) {
            arm.next = act.skill + 1;
        }
        let Some(mut rep) = self.report(a, act.skill, act.skill_start, now, result) else { return };
        rep.goal = act.goal;
        rep.interrupts = act.interrupts;
        rep.retries = act.retry_count;
        rep.error = error.or(act.error);
        if result != SkillResult::Success {
            self.stop = true;
        }
        self.trace.skill_finished(&rep);
        if let Some(slot) = self.reports.get_mut(a).and_then(|v| v.get_mut(act.skill)) {
            *slot = Some(rep);
        }
    }

    /// Stops every arm that still runs a skill.
    fn stop_all(&mut self) {
        for a in 0..self.arms.len() {
            if self.arms.get(a).is_some_and(|x| x.active.is_some()) {
                if let Some(unit) = self.arms.get(a).map(|x| x.unit) {
                    let _ = self.ctl.command(unit, RobotCommand::Idle);
                }
                self.end_skill(a, SkillResult::Stopped, None);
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

/// The report of skill `skill_i` of arm `a` with its plan data filled in and nothing run
/// (no goal, interruptions or retries): what every engine starts a skill's report from.
pub fn skill_report(program: &Program, a: usize, skill_i: usize, start: f64, end: f64, result: SkillResult) -> Option<SkillReport> {
    let arm = program.arms.get(a)?;
    let s = arm.skills.get(skill_i)?;
    let activities = if s.inserted { vec!["(transfer)".to_string()] } else { s.actions.iter().map(|x| x.activity.clone()).collect() };
    Some(SkillReport {
        arm: a,
        skill: skill_i,
        step: s.step,
        task: program.tasks.get(s.task).map_or_else(String::new, |t| t.name.clone()),
        activities,
        arm_number: arm.number,
        speed: s.speed,
        template: s.template.clone(),
        number: s.number,
        inserted: s.inserted,
        start,
        end,
        result,
        goal: None,
        interrupts: 0,
        retries: 0,
        error: None,
    })
}

/// How a run ended, from its skill reports: an error (or a skill not run or stopped) wins
/// over a failure goal, which wins over success.
pub fn outcome_of(skills: &[SkillReport], errors: bool) -> RunOutcome {
    let any = |k: SkillResult| skills.iter().any(|s| s.result == k);
    if any(SkillResult::Error) || errors {
        RunOutcome::Error
    } else if any(SkillResult::Failure) {
        RunOutcome::Failure
    } else if any(SkillResult::NotRun) || any(SkillResult::Stopped) {
        RunOutcome::Error
    } else {
        RunOutcome::Success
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
