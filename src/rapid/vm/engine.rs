//! `skillc run --engine rapid`: a linked program's emitted modules (or a user's modules on
//! disk) run in the reference interpreter on the simulator, and the run is reported as the
//! skill interpreter reports it: one [`SkillReport`] per step, the same table and exit
//! codes. What a step did is read from the module itself: each skill PROC's return is
//! recorded with `n_result`, `n_state` and `n_retry`, and the source map of the emission
//! names the skill, arm and goal state behind them.

use std::collections::HashMap;

use miette::Diagnostic;
use thiserror::Error;

use super::ast;
use super::error::VmError;
use super::parse::{parse_module, ParseError};
use super::sched::{self, Setup, SignalSpec, SignalUse, TaskSpec, UnitSpec};
use super::value::Value;
use super::world::{Port, TpMessage};
use crate::interp::{outcome_of, skill_report, RunReport, SkillReport, SkillResult, TraceRow};
use crate::program::Program;
use crate::cell::Cell;
use crate::controller::{Controller, UnitId};
use crate::rapid::adapt::{self, Setup as RapidSetup};
use crate::rapid::{AnalogForce, ArmTorqueModel, Emitted, ForceSource, JointSignal, Options, RapidError, SourceMap, Target};
use crate::sim::Simulator;
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion};

/// A module to run: its file name (for messages) and text.
#[derive(Debug, Clone)]
pub struct ModuleText {
    /// File or module name shown in diagnostics.
    pub file: String,
    /// The text.
    pub text: String,
}

/// Why the modules could not run at all.
#[derive(Debug, Error)]
pub enum EngineError {
    /// A module does not parse.
    #[error("{file}: {error}")]
    Parse {
        /// The file.
        file: String,
        /// The parse error.
        error: ParseError,
    },
    /// Loading or setting up failed.
    #[error(transparent)]
    Vm(#[from] VmError),
}

impl EngineError {
    fn inner(&self) -> &dyn Diagnostic {
        match self {
            EngineError::Parse { error, .. } => error,
            EngineError::Vm(e) => e,
        }
    }
}

impl Diagnostic for EngineError {
    fn code<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.inner().code()
    }
    fn help<'a>(&'a self) -> Option<Box<dyn std::fmt::Display + 'a>> {
        self.inner().help()
    }
    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        self.inner().labels()
    }
    fn severity(&self) -> Option<miette::Severity> {
        self.inner().severity()
    }
}

/// What a rapid-engine run produced.
#[derive(Debug, Clone)]
pub struct EngineReport {
    /// Per-step results, as the skill interpreter reports them.
    pub report: RunReport,
    /// The run-time error that stopped the run, with its place (skill, state and action
    /// from the source map).
    pub errors: Vec<VmError>,
    /// FlexPendant messages.
    pub messages: Vec<TpMessage>,
    /// Per cycle and arm while a skill runs, when asked for: the sample and the state the
    /// module is in (desired state and deviation are the interpreter's and stay empty).
    pub rows: Vec<TraceRow>,
}

/// Everything a run needs besides the controller.
#[derive(Debug, Clone)]
pub struct EngineInput<'a> {
    /// The linked program (for the step table).
    pub program: &'a Program,
    /// The emission of the program with the run's options: its source map names the skill
    /// PROCs and their states.
    pub reference: &'a Emitted,
    /// The modules to run: the motion module first, then background modules.
    pub modules: Vec<ModuleText>,
    /// Motion task name per mechanical unit.
    pub tasks: Vec<(String, String)>,
    /// The arms.
    pub units: Vec<UnitSpec>,
    /// The I/O signals.
    pub signals: Vec<SignalSpec>,
    /// Budget of controller time, s.
    pub max_time: f64,
    /// Record the trace rows.
    pub trace: bool,
}

/// Where the module's force comes from in a run.
#[derive(Debug, Clone, PartialEq)]
pub enum ForceWiring {
    /// The analog-input path, its inputs wired to each arm's simulated F/T sensor.
    Sensor,
    /// The torque-based path, its test signals reading the simulated motor torques, with
    /// weights from each arm's model at its start configuration.
    Estimated,
    /// What the user gave (`--force-inputs`, `--force-weights`).
    Given(ForceSource),
}

/// The emission and the binding of a run, before it runs.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The options the modules were emitted with.
    pub options: Options,
    /// The emitted modules and their source map.
    pub emitted: Emitted,
    /// Motion task per mechanical unit.
    pub tasks: Vec<(String, String)>,
    /// The arms.
    pub units: Vec<UnitSpec>,
    /// The I/O signals.
    pub signals: Vec<SignalSpec>,
}

impl Prepared {
    /// The emitted modules as texts to run.
    pub fn modules(&self) -> Vec<ModuleText> {
        let mut v = vec![ModuleText { file: format!("{}.mod", self.emitted.main.name), text: self.emitted.main.text.clone() }];
        if let Some(b) = &self.emitted.background {
            v.push(ModuleText { file: format!("{}.mod", b.name), text: b.text.clone() });
        }
        v
    }

    /// The run's input with `modules` (the emitted ones, or a user's).
    pub fn input<'a>(&'a self, program: &'a Program, modules: Vec<ModuleText>, max_time: f64) -> EngineInput<'a> {
        EngineInput { program, reference: &self.emitted, modules, tasks: self.tasks.clone(), units: self.units.clone(), signals: self.signals.clone(), max_time, trace: false }
    }
}

/// The analog inputs the engine wires to the simulated F/T sensor of `unit`.
pub fn analog_inputs(unit: &str) -> AnalogForce {
    AnalogForce { arm: unit.to_string(), signals: ["Fx", "Fy", "Fz", "Tx", "Ty", "Tz"].map(|a| format!("ai{a}_{unit}")), scale: 1.0 }
}

/// Offline weights (the pseudo-inverse of J^T over joints 1-6, eq. 10.8) of every arm with
/// a joint model, at its configuration now.
pub fn model_weights(sim: &Simulator) -> Vec<ArmTorqueModel> {
    let mut out = Vec::new();
    for (i, unit) in sim.units().iter().enumerate() {
        let Some(j) = sim.joint_arm(UnitId(i)) else { continue };
        let jac = j.chain().jacobian(&j.state().q);
        let joints: Vec<usize> = (0..6).collect();
        let cols: [Vec<f64>; 6] = std::array::from_fn(|k| joints.iter().map(|&c| jac[(k, c)]).collect());
        if let Some(weights) = crate::rapid::weights::weights_from_jacobian(&cols) {
            out.push(ArmTorqueModel {
                arm: unit.clone(),
                joints: joints.iter().map(|&c| JointSignal { axis: c as u8 + 1, total: 4002, model: 4003, viscous: 0.0, coulomb: 0.0 }).collect(),
                weights,
            });
        }
    }
    out
}

fn tool_iso(setup: &RapidSetup) -> Isometry3<f64> {
    let t = &setup.tool;
    let m = Matrix3::from_fn(|r, c| t.tcp_rot[r][c]);
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(m));
    Isometry3::from_parts(Translation3::new(t.tcp[0], t.tcp[1], t.tcp[2]), rot)
}

/// Emits `program` for a run on `sim` and binds the modules to it: tasks, arms (the tool
/// the simulator's TCP is), and the force signals of `force`.
pub fn prepare(program: &Program, cell: &Cell, setup: &RapidSetup, target: Target, force: ForceWiring, sim: &Simulator) -> Result<Prepared, Vec<RapidError>> {
    let force = match force {
        ForceWiring::Sensor => ForceSource::Analog(sim.units().iter().map(|u| analog_inputs(u)).collect()),
        ForceWiring::Estimated => ForceSource::Estimated(model_weights(sim)),
        ForceWiring::Given(f) => f,
    };
    let options = Options { target, force: force.clone(), ..Options::default() };
    let model = adapt::from_program(program, cell, setup);
    let emitted = crate::rapid::emit_program(&model, &options)?;
    let tool = tool_iso(setup);
    let units = program
        .arms
        .iter()
        .map(|a| UnitSpec { name: a.mec_unit.clone(), tool, arm_angle: cell.arm(&a.mec_unit).and_then(|c| c.arm_angle) })
        .collect();
    let tasks = program.arms.iter().filter(|a| !a.skills.is_empty()).map(|a| (a.mec_unit.clone(), setup.task(&a.mec_unit))).collect();
    let mut signals = Vec::new();
    if let ForceSource::Analog(inputs) = &force {
        for a in inputs {
            for (k, s) in a.signals.iter().enumerate() {
                signals.push(SignalSpec { name: s.clone(), kind: SignalUse::Force(a.arm.clone(), k) });
            }
        }
    }
    Ok(Prepared { options, emitted, tasks, units, signals })
}

/// The name of the background task(s): one per background module.
pub const BACKGROUND_TASK: &str = "T_SKC_FORCE";

/// Result codes of `n_result` (docs/rapid.md).
const RES_SUCCESS: f64 = 1.0;
const RES_FAILURE: f64 = 2.0;

struct SkillProc {
    arm: usize,
    skill: usize,
    /// State name by `n_state` value.
    states: HashMap<i64, String>,
}

/// Each skill PROC of the reference emission (by lowercase name) with its arm, skill and
/// the state names of its net's CASE numbers.
fn skill_procs(program: &Program, reference: &Emitted) -> HashMap<String, SkillProc> {
    let text = &reference.main.text;
    let module = &reference.main.name;
    let mut out = HashMap::new();
    let lines: Vec<&str> = text.lines().collect();
    let mut nets: HashMap<String, HashMap<i64, String>> = HashMap::new();
    // The n-th skill PROC of an arm with a label is the arm's n-th skill with that label
    // (two instances may share a label: an inserted Transfer #1 and the plan's Transfer #1).
    let mut seen: HashMap<(String, String), usize> = HashMap::new();
    let mut current_net: Option<String> = None;
    let map = reference.map.index();
    for (i, l) in lines.iter().enumerate() {
        let t = l.trim();
        if let Some(rest) = t.strip_prefix("PROC ") {
            let name = rest.split('(').next().unwrap_or("").trim().to_string();
            current_net = name.strip_prefix("q_").map(|n| n.to_ascii_lowercase());
            if let Some(base) = name.strip_prefix("r_") {
                if let Some(e) = map.lookup(module, i + 1) {
                    if let (Some(arm), Some(skill)) = (&e.origin.arm, &e.origin.skill) {
                        let n = seen.entry((arm.to_string(), skill.to_string())).or_insert(0);
                        *n += 1;
                        if let Some((a, k)) = nth_skill(program, arm, skill, *n) {
                            out.insert(base.to_ascii_lowercase(), SkillProc { arm: a, skill: k, states: HashMap::new() });
                        }
                    }
                }
            }
        } else if let (Some(net), Some(rest)) = (&current_net, t.strip_prefix("CASE ")) {
            if let Ok(n) = rest.trim_end_matches(':').trim().parse::<i64>() {
                // the state comment follows the CASE line; the map covers it
                if let Some(state) = map.lookup(module, i + 2).and_then(|e| e.origin.state.clone()) {
                    nets.entry(net.clone()).or_default().insert(n, state.to_string());
                }
            }
        }
    }
    for (base, p) in out.iter_mut() {
        if let Some(s) = nets.remove(base) {
            p.states = s;
        }
    }
    out.into_iter().map(|(k, v)| (format!("r_{k}"), v)).collect()
}

///
/// A part of a composite skill has a PROC of its own, labelled `Template.Part #n`: it
/// belongs to the skill `Template #n`, and its n-th PROC to the n-th such skill.
fn nth_skill(program: &Program, arm: &str, skill: &str, n: usize) -> Option<(usize, usize)> {
    let a = program.arms.iter().position(|x| x.mec_unit == arm)?;
    let (name, number) = skill.rsplit_once(" #")?;
    let template = name.split_once('.').map_or(name, |(t, _)| t);
    let k = program.arms[a].skills.iter().enumerate().filter(|(_, s)| s.template == template && s.number.to_string() == number).nth(n.checked_sub(1)?)?.0;
    Some((a, k))
}

/// Byte offset of a line and column in `text`.
fn offset(text: &str, line: u32, col: u32) -> usize {
    let mut off = 0;
    for (i, l) in text.split_inclusive('\n').enumerate() {
        if i + 1 == line as usize {
            return off + l.char_indices().nth(col.saturating_sub(1) as usize).map_or(l.len(), |(b, _)| b);
        }
        off += l.len();
    }
    text.len()
}

/// Fills in the span of every place of `e` from the module texts, and the skill, state
/// and action from the source map.
pub fn locate(e: &mut VmError, modules: &[(String, &str)], map: Option<&SourceMap>) {
    let mut first = None;
    for p in e.places_mut() {
        if let Some((_, text)) = modules.iter().find(|(m, _)| m.eq_ignore_ascii_case(&p.module)) {
            let start = offset(text, p.pos.line, p.pos.col);
            let end = text[start..].find('\n').map_or(text.len(), |n| start + n);
            p.span = crate::span::Span::new(start, end.max(start));
        }
        if let Some(entry) = map.and_then(|m| m.lookup(&p.module, p.pos.line as usize)) {
            let o = &entry.origin;
            let mut parts = Vec::new();
            if let Some(s) = &o.skill {
                parts.push(format!("skill {s}"));
            }
            if let Some(s) = &o.state {
                parts.push(format!("state {s}"));
            }
            if let Some(s) = &o.action {
                parts.push(format!("action {s}"));
            }
            if !parts.is_empty() {
                p.origin = Some(parts.join(", "));
            }
        }
        if first.is_none() {
            first = Some(p.span);
        }
    }
    let span = first.unwrap_or_default();
    match e {
        VmError::UnknownName { location, .. }
        | VmError::Unsupported { location, .. }
        | VmError::Semantic { location, .. }
        | VmError::Unhandled { location, .. }
        | VmError::Deadlock { location, .. }
        | VmError::TimeBudget { location, .. }
        | VmError::BusyLoop { location, .. }
        | VmError::Controller { location, .. } => *location = span,
        VmError::Setup { .. } => {}
    }
}

/// Parses and runs the modules of `input` on `ctl`.
pub fn run(input: &EngineInput, ctl: &mut dyn Port) -> Result<EngineReport, EngineError> {
    let mut modules: Vec<ast::Module> = Vec::new();
    for m in &input.modules {
        modules.push(parse_module(&m.text).map_err(|error| EngineError::Parse { file: m.file.clone(), error })?);
    }
    let texts: Vec<(String, &str)> = modules.iter().zip(&input.modules).map(|(m, t)| (m.name.text.clone(), t.text.as_str())).collect();
    let main_name = &input.reference.main.name;
    let main = modules.iter().position(|m| m.name.key == main_name.to_ascii_lowercase()).unwrap_or(0);
    let mut tasks = Vec::new();
    for (unit, task) in &input.tasks {
        tasks.push(TaskSpec { name: task.clone(), modules: vec![main], unit: Some(unit.clone()) });
    }
    let backgrounds: Vec<usize> = (0..modules.len()).filter(|i| *i != main).collect();
    for (k, b) in backgrounds.iter().enumerate() {
        let name = if k == 0 { BACKGROUND_TASK.to_string() } else { format!("{BACKGROUND_TASK}{}", k + 1) };
        tasks.push(TaskSpec { name, modules: vec![*b], unit: None });
    }
    let procs = skill_procs(input.program, input.reference);
    let setup = Setup {
        tasks,
        units: input.units.clone(),
        signals: input.signals.clone(),
        max_time: input.max_time,
        watch: procs.keys().cloned().collect(),
        watch_vars: vec!["n_result".into(), "n_state".into(), "n_retry".into()],
        trace: input.trace,
    };
    let mut out = sched::run(&setup, &modules, ctl).map_err(|mut e| {
        locate(&mut e, &texts, Some(&input.reference.map));
        EngineError::Vm(e)
    })?;
    let program = input.program;
    let mut reports: HashMap<(usize, usize), SkillReport> = HashMap::new();
    for r in &out.returns {
        let Some(p) = procs.get(&r.routine.to_ascii_lowercase()) else { continue };
        let num = |i: usize| r.vars.get(i).cloned().flatten().and_then(|v| v.num());
        let result = match num(0) {
            Some(RES_SUCCESS) => SkillResult::Success,
            Some(RES_FAILURE) => SkillResult::Failure,
            _ => SkillResult::Error,
        };
        let Some(mut rep) = skill_report(program, p.arm, p.skill, r.start, r.time, result) else { continue };
        // a goal only when the net reached one (as the interpreter reports it); an error
        // names the state it stopped in through its diagnostic
        if result != SkillResult::Error {
            rep.goal = num(1).and_then(|s| p.states.get(&(s as i64)).cloned());
        }
        rep.retries = match r.vars.get(2).cloned().flatten() {
            Some(Value::Arr(v)) => v.iter().filter_map(Value::num).sum::<f64>() as u32,
            _ => 0,
        };
        // The parts of a composite run one after the other, and the arm stops at the first
        // that is not a success: the skill's result and goal are the last part's, its
        // start the first part's, its retries those of every part.
        if let Some(before) = reports.get(&(p.arm, p.skill)) {
            rep.start = before.start;
            rep.retries += before.retries;
            rep.interrupts += before.interrupts;
        }
        reports.insert((p.arm, p.skill), rep);
    }
    let mut errors = Vec::new();
    if let Some(mut e) = out.error.take() {
        locate(&mut e, &texts, Some(&input.reference.map));
        // the skill the error stopped in, if it was in one
        if let Some(at) = e.place() {
            let base = at.routine.as_deref().map(|r| r.to_ascii_lowercase()).map(|r| r.strip_prefix("q_").map(|b| format!("r_{b}")).unwrap_or(r));
            if let Some((a, k)) = base.and_then(|b| procs.get(&b)).map(|p| (p.arm, p.skill)) {
                if let Some(mut rep) = skill_report(program, a, k, 0.0, out.time, SkillResult::Error) {
                    rep.start = out.returns.last().map_or(0.0, |r| r.time);
                    reports.entry((a, k)).or_insert(rep);
                }
            }
        }
        errors.push(e);
    }
    let mut skills = Vec::new();
    for r in &program.order {
        match reports.remove(&(r.arm, r.skill)).or_else(|| skill_report(program, r.arm, r.skill, 0.0, 0.0, SkillResult::NotRun)) {
            Some(x) => skills.push(x),
            None => continue,
        }
    }
    let outcome = outcome_of(&skills, !errors.is_empty());
    let report = RunReport { skills, total_time: out.time, cycles: out.cycles, errors: Vec::new(), outcome };
    let rows = with_goal_rows(program, trace_rows(program, &procs, &input.reference.map, &out.trace), &report.skills);
    Ok(EngineReport { report, errors, messages: out.messages, rows })
}

/// The trace with one more row after each skill's last: the goal state the skill's PROC
/// returned with (`n_state`), as the interpreter's trace ends a net on its goal. A goal
/// state has no lines of its own in the module, so without it a trace read back (by
/// `skillc report`, `--from-trace`) would show every net stopping short of its goal. One
/// pass over the rows: the extra rows are merged in, never inserted one by one.
fn with_goal_rows(program: &Program, rows: Vec<TraceRow>, skills: &[SkillReport]) -> Vec<TraceRow> {
    let goal_at = |arm: usize, skill: usize, name: &str| {
        let s = program.arms.get(arm)?.skills.get(skill)?;
        s.parts.iter().enumerate().rev().find_map(|(pi, part)| part.net.states.iter().position(|st| st.name == name).map(|si| (pi, si)))
    };
    let goals: HashMap<(usize, usize), (usize, usize)> =
        skills.iter().filter_map(|r| Some(((r.arm, r.skill), goal_at(r.arm, r.skill, r.goal.as_deref()?)?))).collect();
    if goals.is_empty() {
        return rows;
    }
    let mut last: HashMap<(usize, usize), usize> = HashMap::new();
    for (i, r) in rows.iter().enumerate() {
        last.insert((r.arm, r.skill), i);
    }
    let after: HashMap<usize, (usize, usize)> = last.into_iter().filter_map(|(k, i)| goals.get(&k).map(|g| (i, *g))).collect();
    let mut out = Vec::with_capacity(rows.len() + after.len());
    for (i, r) in rows.into_iter().enumerate() {
        let goal = after.get(&i).map(|&(part, state)| TraceRow { part, state, fired: None, ..r.clone() });
        out.push(r);
        out.extend(goal);
    }
    out
}

/// The trace rows of the cycles in which a motion task ran inside a skill's PROCs: the
/// skill from the routine, the state from the source map at the running line (the last
/// state entered while the line is outside every state, as between a skill PROC's lines).
fn trace_rows(program: &Program, procs: &HashMap<String, SkillProc>, map: &SourceMap, traced: &[sched::Traced]) -> Vec<TraceRow> {
    let mut rows = Vec::with_capacity(traced.len());
    let mut last: HashMap<usize, (usize, usize, usize, usize)> = HashMap::new();
    let map = map.index();
    for t in traced {
        let Some(routine) = t.routine.as_deref().map(str::to_ascii_lowercase) else { continue };
        let base = routine.strip_prefix("q_").map_or(routine.clone(), |b| format!("r_{b}"));
        let Some(p) = procs.get(&base) else { continue };
        let Some(skill) = program.arms.get(p.arm).and_then(|a| a.skills.get(p.skill)) else { continue };
        let state = map.lookup(&t.module, t.line as usize).and_then(|e| e.origin.state.clone());
        let at = state.and_then(|name| {
            skill.parts.iter().enumerate().find_map(|(pi, part)| part.net.states.iter().position(|s| s.name == *name).map(|si| (p.arm, p.skill, pi, si)))
        });
        let at = match at {
            Some(a) => {
                last.insert(t.task, a);
                a
            }
            None => match last.get(&t.task) {
                Some(a) if a.0 == p.arm && a.1 == p.skill => *a,
                _ => (p.arm, p.skill, 0, 0),
            },
        };
        rows.push(TraceRow {
            time: t.time,
            arm: at.0,
            skill: at.1,
            part: at.2,
            state: at.3,
            current: t.sample.state,
            desired: t.sample.state,
            deviation: 0,
            wrench_valid: t.sample.wrench_valid,
            fired: None,
        });
    }
    rows
}
