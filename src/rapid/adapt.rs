//! The linked [`Program`] as the emitter's [`RapidProgram`]: arms with skills become motion
//! tasks, each component of a parametrized skill one net, the program's cross-arm orderings
//! sync points placed after the earlier skill and before the later one.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::model::{self, ArmProgram, Control, Coordination, Node, RapidProgram, SkillInstance, State, StateVec, Step, SyncPoint, ToolSpec, Transition};
use crate::cell::Cell;
use crate::dims::NDIMS;
use crate::ir::ControlMode;
use crate::program::{NetState, ParametrizedSkill, Program, SkillRef, TaskInfo, TrajectoryState};
use crate::span::Span;

/// What the cell file does not say about the RAPID side of each arm.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmSetup {
    /// Mechanical unit the setup is for.
    pub mec_unit: String,
    /// RAPID motion task.
    pub task: String,
    /// Arm angle (deg) written into robtargets of a 7-axis arm; overrides the cell's
    /// `armAngle` (`--arm-angle`).
    pub arm_angle: Option<f64>,
}

/// RAPID-side setup of the cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Setup {
    /// Per arm; arms not listed run in task `T_<mec_unit>`.
    pub arms: Vec<ArmSetup>,
    /// The tool on every arm.
    pub tool: ToolSpec,
}

impl Default for Setup {
    fn default() -> Self {
        Setup {
            arms: Vec::new(),
            // YuMi SmartGripper (servo fingers): TCP between the fingers.
            tool: ToolSpec {
                name: "gripper".into(),
                tcp: [0.0, 0.0, 136.0],
                tcp_rot: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
                mass: 0.23,
                cog: [8.2, 11.7, 52.0],
            },
        }
    }
}

impl Setup {
    /// The task of `mec_unit`: as configured, else `T_` + the unit (ROB_L -> T_ROB_L).
    pub fn task(&self, mec_unit: &str) -> String {
        self.arms.iter().find(|a| a.mec_unit == mec_unit).map_or_else(|| format!("T_{mec_unit}"), |a| a.task.clone())
    }

    fn arm_angle(&self, mec_unit: &str) -> Option<f64> {
        self.arms.iter().find(|a| a.mec_unit == mec_unit).and_then(|a| a.arm_angle)
    }
}

fn matrix(m: &[f64; 16]) -> [[f64; 4]; 4] {
    [[m[0], m[1], m[2], m[3]], [m[4], m[5], m[6], m[7]], [m[8], m[9], m[10], m[11]], [m[12], m[13], m[14], m[15]]]
}

fn state_vec(s: &TrajectoryState) -> StateVec {
    let mut tol = [None; NDIMS];
    for (t, v) in tol.iter_mut().zip(s.tolerance.iter()) {
        *t = Some(*v);
    }
    StateVec { value: s.value, tol }
}

fn state(s: &NetState, action: usize) -> State {
    let control = s.control.as_ref().map(|c| {
        let mut modes = [ControlMode::Unused; NDIMS];
        for (i, sp) in c.setpoint.iter().enumerate() {
            match sp.mode {
                ControlMode::Position => modes[i] = ControlMode::Position,
                // A force-mode axis controls the force along (or torque about) it.
                ControlMode::Force => modes[6 + i] = ControlMode::Force,
                ControlMode::Unused => {}
            }
        }
        Control { node: c.node, side: c.side, modes }
    });
    State {
        name: s.name.clone(),
        kind: s.kind,
        command: s.command,
        unproductive: s.unproductive,
        interrupt: s.interrupt,
        control,
        action,
        spiral: s.spiral,
    }
}

fn label(s: &ParametrizedSkill) -> String {
    format!("{} #{}", s.template, s.number)
}

fn instances(tasks: &[TaskInfo], s: &ParametrizedSkill) -> Vec<SkillInstance> {
    let task = tasks.get(s.task).map_or_else(String::new, |t| t.name.clone());
    let actions: Vec<String> =
        if s.actions.is_empty() { vec!["inserted transfer".to_string()] } else { s.actions.iter().map(|a| a.name.clone()).collect() };
    let n_parts = s.parts.len();
    s.parts
        .iter()
        .enumerate()
        .map(|(pi, part)| {
            // One action per part when the counts match (PickUp Transfer Insert), else the
            // first action drives them all.
            let action = if actions.len() == n_parts { pi } else { 0 };
            let nodes = part
                .trajectory
                .iter()
                .map(|n| Node { name: n.name.clone(), initial: state_vec(&n.initial), final_: state_vec(&n.final_) })
                .collect();
            let transitions = part
                .net
                .transitions
                .iter()
                .map(|t| Transition {
                    label: t.label.clone(),
                    kind: t.kind,
                    from: t.from,
                    to: t.to,
                    event: t.event,
                    conditions: t
                        .conditions
                        .iter()
                        .map(|c| model::Condition {
                            quantifier: c.quantifier,
                            op: c.op,
                            thresholds: c.dims.iter().map(|d| model::Threshold { dim: d.dim, value: d.value, tolerance: d.tolerance }).collect(),
                        })
                        .collect(),
                    max: t.max_retries,
                    priority: t.priority,
                })
                .collect();
            SkillInstance {
                task: task.clone(),
                actions: actions.clone(),
                skill: if n_parts > 1 { format!("{}.{}", s.template, part.skill) } else { s.template.clone() },
                number: s.number as usize,
                speed: s.speed,
                frame: matrix(&s.task_frame),
                nodes,
                states: part.net.states.iter().map(|st| state(st, action)).collect(),
                transitions,
                // Emission diagnostics point at the plan action the instance carries out.
                span: s.actions.get(action).map_or_else(Span::default, |a| a.span),
            }
        })
        .collect()
}

/// The emitter's view of `program` for `cell` and `setup`.
pub fn from_program(program: &Program, cell: &Cell, setup: &Setup) -> RapidProgram {
    let (mut model, places) = layout(program, cell, setup);
    for (ai, a) in program.arms.iter().enumerate() {
        places.fill(&mut model, ai, a.skills.iter().enumerate().map(|(si, s)| (si, instances(&program.tasks, s))));
    }
    model
}

/// [`from_program`] of a program that is no longer needed: each parametrized skill is freed
/// as soon as its instances are built, so a large program and its model are never both in
/// memory in full.
pub fn into_model(mut program: Program, cell: &Cell, setup: &Setup) -> RapidProgram {
    let (mut model, places) = layout(&program, cell, setup);
    let Program { arms: program_arms, tasks, .. } = &mut program;
    for (ai, a) in program_arms.iter_mut().enumerate() {
        let skills = std::mem::take(&mut a.skills);
        places.fill(&mut model, ai, skills.into_iter().enumerate().map(|(si, s)| (si, instances(tasks, &s))));
    }
    model
}

/// Where the sync points go in each arm's sequence, and the arms' places in the model.
struct Places {
    index: Vec<Option<usize>>,
    waits: HashMap<SkillRef, Vec<usize>>,
    signals: HashMap<SkillRef, Vec<usize>>,
    starts: HashMap<SkillRef, Vec<usize>>,
    stops: HashMap<SkillRef, Vec<usize>>,
}

impl Places {
    /// The steps of program arm `ai` from its skills' instances, in order, with the sync
    /// points around them.
    fn fill(&self, model: &mut RapidProgram, ai: usize, skills: impl Iterator<Item = (usize, Vec<SkillInstance>)>) {
        let Some(mi) = self.index.get(ai).copied().flatten() else { return };
        let none: Vec<usize> = Vec::new();
        let mut steps = Vec::new();
        for (si, instances) in skills {
            let here = SkillRef { arm: ai, skill: si };
            steps.extend(self.waits.get(&here).unwrap_or(&none).iter().map(|k| Step::Sync(*k)));
            steps.extend(self.starts.get(&here).unwrap_or(&none).iter().map(|k| Step::Sync(*k)));
            steps.extend(instances.into_iter().map(Step::Skill));
            steps.extend(self.stops.get(&here).unwrap_or(&none).iter().map(|k| Step::Sync(*k)));
            steps.extend(self.signals.get(&here).unwrap_or(&none).iter().map(|k| Step::Sync(*k)));
        }
        if let Some(arm) = model.arms.get_mut(mi) {
            arm.steps = steps;
        }
    }
}

/// The model's arms (without steps) and sync points, and where the sync points go.
fn layout(program: &Program, cell: &Cell, setup: &Setup) -> (RapidProgram, Places) {
    // Arms with work, in the program's order; old index -> new index.
    let mut index = vec![None; program.arms.len()];
    let mut arms = Vec::new();
    for (i, a) in program.arms.iter().enumerate() {
        if a.skills.is_empty() {
            continue;
        }
        index[i] = Some(arms.len());
        let cell_arm = cell.arm(&a.mec_unit);
        let dof = cell_arm.map_or(6, |c| c.dof).min(u32::from(u8::MAX)) as u8;
        // The command line wins over the cell's configured arm angle.
        let arm_angle = setup.arm_angle(&a.mec_unit).or_else(|| cell_arm.and_then(|c| c.arm_angle));
        arms.push(ArmProgram {
            name: a.mec_unit.clone(),
            task: setup.task(&a.mec_unit),
            mech_unit: a.mec_unit.clone(),
            dof,
            arm_angle: if dof == 7 { arm_angle } else { None },
            conf: if dof == 7 { [0, 0, 0, 4] } else { [0, 0, 0, 0] },
            home: a.home,
            tool: setup.tool.clone(),
            steps: Vec::new(),
        });
    }
    // Cross-arm orderings only; an arm's own order is its sequence.
    let mapped = |r: SkillRef| index.get(r.arm).copied().flatten();
    let syncs: Vec<&crate::program::SyncPoint> =
        program.sync.iter().filter(|s| s.before.arm != s.after.arm && mapped(s.before).is_some() && mapped(s.after).is_some()).collect();
    let name_of = |r: SkillRef| program.skill(r).map_or_else(String::new, label);
    let mut points: Vec<SyncPoint> = syncs
        .iter()
        .map(|s| SyncPoint {
            label: format!("{} before {}", name_of(s.before), name_of(s.after)),
            coordination: Coordination::None,
            arms: vec![mapped(s.before).unwrap_or(0), mapped(s.after).unwrap_or(0)],
        })
        .collect();
    // Where each sync point goes: before the skill that waits, after the one waited for.
    // Looked up per skill, so placing them is linear in skills plus sync points.
    let mut waits: HashMap<SkillRef, Vec<usize>> = HashMap::new();
    let mut signals: HashMap<SkillRef, Vec<usize>> = HashMap::new();
    for (k, s) in syncs.iter().enumerate() {
        waits.entry(s.after).or_default().push(k);
        signals.entry(s.before).or_default().push(k);
    }
    // A coordinated segment starts after the waits of its first skills (the arms are ordered
    // first, then synchronized) and ends right after its last skills.
    let mut starts: HashMap<SkillRef, Vec<usize>> = HashMap::new();
    let mut stops: HashMap<SkillRef, Vec<usize>> = HashMap::new();
    for seg in &program.coordinated {
        let spans: Vec<_> = seg.arms.iter().filter(|s| mapped(SkillRef { arm: s.arm, skill: s.first }).is_some()).collect();
        if spans.len() < 2 {
            continue;
        }
        let mut arms_of: Vec<usize> = spans.iter().filter_map(|s| index.get(s.arm).copied().flatten()).collect();
        arms_of.sort_unstable();
        let task = program.tasks.get(seg.task).map_or("", |t| t.name.as_str());
        let k = points.len();
        points.push(SyncPoint { label: format!("coordinated motion of task {task} starts"), coordination: Coordination::Start, arms: arms_of.clone() });
        points.push(SyncPoint { label: format!("coordinated motion of task {task} ends"), coordination: Coordination::Stop, arms: arms_of });
        for s in spans {
            starts.entry(SkillRef { arm: s.arm, skill: s.first }).or_default().push(k);
            stops.entry(SkillRef { arm: s.arm, skill: s.last }).or_default().push(k + 1);
        }
    }
    (RapidProgram { name: program.application.clone(), arms, syncs: points }, Places { index, waits, signals, starts, stops })
}
