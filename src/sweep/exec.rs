//! Running a sweep's runs: each run draws its variation, gets a fresh simulator from the
//! caller, runs the program once linked, and becomes a [`RunRecord`]. Runs go in parallel
//! on rayon's pool and are collected by index, so the records are the same for any number
//! of threads.

use std::collections::BTreeMap;
use std::ops::Range;
use std::sync::atomic::{AtomicBool, Ordering};

use miette::Diagnostic;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::draw::{run_seed, Variation};
use crate::interp::{Fired, Interpreter, RunOptions, RunOutcome, SkillReport, SkillResult, TraceRow, TraceSink};
use crate::ir::StateKind;
use crate::program::Program;
use crate::sim::{Scene, SimConfig, Simulator};

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Outcome {
    /// Every skill reached a success goal.
    Success,
    /// A skill reached a failure goal.
    Failure,
    /// A skill ended on an error, the run hit its budget, or no simulator could be built.
    Error,
}

/// What made a run fail: the step and skill, the state it was in, the transition (or error
/// path) that decided it, and the goal it ended in.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Failure {
    /// 1-based step in the linking order (None when no skill failed: a budget or setup
    /// error).
    pub step: Option<usize>,
    /// Task name.
    pub task: String,
    /// Template and parametrization number (`Insert 2`).
    pub skill: String,
    /// The state the deciding transition left.
    pub state: String,
    /// The transition into the failure state (its label, or `from->to`), `!cause` for an
    /// error path (`!retry_bound`, `!timeout`), empty when nothing fired.
    pub transition: String,
    /// The goal the skill ended in (None on an error with no failure path).
    pub goal: Option<String>,
    /// `failure` or `error`.
    pub result: String,
    /// The code of the first run-time error, if there was one.
    pub code: Option<String>,
    /// Its message.
    pub message: Option<String>,
}

impl Failure {
    /// The part that says why, without the message (which holds times): what failures are
    /// grouped by.
    pub fn cause(&self) -> Failure {
        Failure { message: None, ..self.clone() }
    }
}

/// One run of a sweep: what a `--runs-out` line and a shard file hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunRecord {
    /// Index in the sweep, 0-based.
    pub index: u64,
    /// The run's seed ([`run_seed`]).
    pub seed: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// Simulated cycle time, s (to the end of the run, also when it failed).
    pub time: f64,
    /// Control cycles run.
    pub cycles: u64,
    /// Retry transitions fired, all skills.
    pub retries: u32,
    /// Retries by 1-based step (steps without retries left out).
    pub retries_by_step: BTreeMap<usize, u32>,
    /// Why it failed (None for a success).
    pub failure: Option<Failure>,
    /// The drawn values by key (see [`super::draw::Drawn::values`]).
    pub vary: BTreeMap<String, f64>,
}

/// Why no simulator could be built for a run (a drawn tilt past 45 degrees, say).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SetupError {
    /// The diagnostic code.
    pub code: Option<String>,
    /// The message.
    pub message: String,
}

impl SetupError {
    /// From any diagnostic.
    pub fn of(d: &dyn Diagnostic) -> SetupError {
        SetupError { code: d.code().map(|c| c.to_string()), message: d.to_string() }
    }
}

/// What the runs share: the program (linked once), its compiled nets, the base scene and
/// settings, and the variation.
pub struct Runner<'p> {
    program: &'p Program,
    interpreter: Interpreter<'p>,
    scene: &'p Scene,
    config: &'p SimConfig,
    variation: &'p Variation,
    seed: u64,
}

/// Keeps, per arm, the first event that decided how its current skill ends: a transition
/// into a failure state or an error path. Nothing else is kept, and no trace rows are
/// built.
struct Decider<'p> {
    program: &'p Program,
    /// Per arm: (skill, part, state left, what fired).
    first: Vec<Option<(usize, usize, usize, Fired)>>,
}

impl TraceSink for Decider<'_> {
    fn row(&mut self, _row: &TraceRow) {}
    fn wants_rows(&self) -> bool {
        false
    }
    fn fired(&mut self, arm: usize, at: (usize, usize, usize), fired: Fired) {
        let decisive = match fired {
            Fired::Error { .. } => true,
            Fired::Transition { index } => {
                let part = self.program.arms.get(arm).and_then(|a| a.skills.get(at.0)).and_then(|s| s.parts.get(at.1));
                let to = part.and_then(|p| p.net.transitions.get(index)).and_then(|t| part.and_then(|p| p.net.states.get(t.to)));
                to.is_some_and(|s| s.kind == StateKind::Failure)
            }
        };
        let Some(slot) = self.first.get_mut(arm) else { return };
        // A later skill of the arm starts afresh; within a skill the first event decides.
        if decisive && slot.is_none_or(|(skill, ..)| skill != at.0) {
            *slot = Some((at.0, at.1, at.2, fired));
        }
    }
}

impl<'p> Runner<'p> {
    /// Compiles the program's nets once for every run.
    pub fn new(program: &'p Program, options: RunOptions, scene: &'p Scene, config: &'p SimConfig, variation: &'p Variation, seed: u64) -> Runner<'p> {
        Runner { program, interpreter: Interpreter::new(program, options), scene, config, variation, seed }
    }

    /// Runs run `index`: draws its variation, builds its simulator with `make`, runs the
    /// program on it.
    pub fn run_one<F>(&self, index: u64, make: &F) -> RunRecord
    where
        F: Fn(SimConfig, &Scene) -> Result<Simulator, SetupError>,
    {
        let seed = run_seed(self.seed, index);
        let drawn = self.variation.draw(self.scene, self.config, seed);
        let mut record = RunRecord {
            index,
            seed,
            outcome: Outcome::Error,
            time: 0.0,
            cycles: 0,
            retries: 0,
            retries_by_step: BTreeMap::new(),
            failure: None,
            vary: drawn.values,
        };
        let setup = |code: Option<String>, message: String| Failure {
            step: None,
            task: String::new(),
            skill: String::new(),
            state: String::new(),
            transition: String::new(),
            goal: None,
            result: "error".into(),
            code,
            message: Some(message),
        };
        let mut sim = match make(drawn.config, &drawn.scene) {
            Ok(s) => s,
            Err(e) => {
                record.failure = Some(setup(e.code, e.message));
                return record;
            }
        };
        let mut sink = Decider { program: self.program, first: vec![None; self.program.arms.len()] };
        let report = match self.interpreter.run(&mut sim, &mut sink) {
            Ok(r) => r,
            Err(errs) => {
                let first = errs.first();
                record.failure = Some(setup(first.and_then(|e| e.code()).map(|c| c.to_string()), first.map_or_else(String::new, |e| e.to_string())));
                return record;
            }
        };
        record.time = report.total_time;
        record.cycles = report.cycles;
        for s in &report.skills {
            record.retries += s.retries;
            if s.retries > 0 {
                *record.retries_by_step.entry(s.step + 1).or_insert(0) += s.retries;
            }
        }
        record.outcome = match report.outcome {
            RunOutcome::Success => Outcome::Success,
            RunOutcome::Failure => Outcome::Failure,
            RunOutcome::Error => Outcome::Error,
        };
        if record.outcome != Outcome::Success {
            let failed = report.skills.iter().find(|s| matches!(s.result, SkillResult::Failure | SkillResult::Error));
            let first_error = report.errors.first();
            record.failure = Some(match failed {
                Some(s) => self.failure_of(s, &sink),
                None => setup(first_error.and_then(|e| e.code()).map(|c| c.to_string()), first_error.map_or_else(String::new, |e| e.to_string())),
            });
        }
        record
    }

    /// The failure record of skill report `s`, with what the sink saw decide it.
    fn failure_of(&self, s: &SkillReport, sink: &Decider<'_>) -> Failure {
        let decided = sink.first.get(s.arm).copied().flatten().filter(|d| d.0 == s.skill);
        let part = decided.and_then(|(skill, part, ..)| self.program.arms.get(s.arm)?.skills.get(skill)?.parts.get(part));
        let state_name = |i: usize| part.and_then(|p| p.net.states.get(i)).map_or_else(String::new, |st| st.name.clone());
        let (state, transition) = match decided {
            Some((_, _, state, Fired::Transition { index })) => {
                let t = part.and_then(|p| p.net.transitions.get(index));
                let label = t.map_or_else(String::new, |t| t.label.clone().unwrap_or_else(|| format!("{}->{}", state_name(t.from), state_name(t.to))));
                (state_name(state), label)
            }
            Some((_, _, state, Fired::Error { cause })) => (state_name(state), format!("!{}", cause.name())),
            None => (String::new(), String::new()),
        };
        Failure {
            step: Some(s.step + 1),
            task: s.task.clone(),
            skill: crate::interp::trace::skill_name_parts(&s.template, s.inserted, s.number),
            state,
            transition,
            goal: s.goal.clone(),
            result: s.result.name().to_string(),
            code: s.error.as_ref().and_then(|e| e.code()).map(|c| c.to_string()),
            message: s.error.as_ref().map(|e| e.to_string()),
        }
    }

    /// Runs `indices` in parallel on the current rayon pool. A run not yet started when
    /// `cancel` is set is skipped; `done` is called after each finished run. The records
    /// come back in index order.
    pub fn execute<F>(&self, indices: Range<u64>, cancel: &AtomicBool, done: &(dyn Fn() + Sync), make: &F) -> Vec<RunRecord>
    where
        F: Fn(SimConfig, &Scene) -> Result<Simulator, SetupError> + Sync,
    {
        // rayon's u64 ranges are not indexed (u64 may not fit usize): a list of indices is.
        let indices: Vec<u64> = indices.collect();
        let records: Vec<Option<RunRecord>> = indices
            .par_iter()
            // One run per task: runs take milliseconds, and a cancel must not wait for a
            // long batch to drain.
            .with_max_len(1)
            .map(|&i| {
                if cancel.load(Ordering::Relaxed) {
                    return None;
                }
                let r = self.run_one(i, make);
                done();
                Some(r)
            })
            .collect();
        records.into_iter().flatten().collect()
    }
}
