//! The motion module: declarations, one skill PROC and one net PROC per parametrized skill,
//! one sequence PROC per arm, and `main` dispatching on the task it runs in.
//!
//! A net PROC runs its states as a `TEST` on `n_state` inside a `FOR` loop with a step
//! budget (RAPID has no labels that the checker accepts, and no loop may be unbounded).
//! A retry transition raises `e_skc_retry`; the skill PROC's ERROR handler counts it
//! against the bound and `RETRY`s the net call, which resumes at the retry's target.

use std::sync::Arc;

use rayon::prelude::*;

use rustc_hash::FxHashMap;

use super::background;
use super::error::RapidError;
use super::force_control;
use super::format::{self, comment_text, num, string_literal, Digits, NumText};
use super::ident::{is_legal, LocalNamer, Namer, PartsPrefix};
use super::map::{MapEntry, Origin, SourceMap, Text};
use super::model::{ArmProgram, Coordination, RapidProgram, SkillInstance, State, Step, Transition};
use super::writer::Writer;
use super::{Emitted, Gripper, Module, Options, Target};
use crate::dims::{Dim, NDIMS};
use crate::ir::{Command, ControlMode, Event, Op, Quantifier, Side, StateKind, TransitionKind};
use crate::span::Span;

/// Result codes a skill leaves in `n_result` (and an arm in `n_skc_outcome`).
pub const RESULTS: &[(&str, i32, &str)] = &[
    ("c_res_success", 1, "reached a success goal"),
    ("c_res_failure", 2, "reached a failure goal"),
    ("c_res_retries", 3, "a retry bound was reached"),
    ("c_res_stuck", 4, "no transition could fire"),
    ("c_res_budget", 5, "the step budget ran out"),
    ("c_res_precondition", 6, "the precondition did not hold"),
    ("c_res_sync", 7, "the other arm did not arrive at a sync point"),
];

/// Idle polls allowed per idle-state visit (with the default 4 ms cycle, 10 s).
const IDLE_POLLS: usize = 2500;

/// Names shared by the motion module and the background module for one arm.
#[derive(Debug, Clone)]
pub struct ArmNames {
    /// Sequence PROC of the arm.
    pub sequence: String,
    /// PERS num{6}: contact wrench in the armed task frame.
    pub force: String,
    /// PERS num{6}: lower band limits.
    pub lo: String,
    /// PERS num{6}: upper band limits.
    pub hi: String,
    /// PERS num{9}: task-frame rotation, row-major.
    pub frame: String,
    /// PERS bool: a band is armed.
    pub armed: String,
    /// PERS bool: the wrench left the band.
    pub flag: String,
    /// Tool data.
    pub tool: String,
    /// Load data of the tool.
    pub load: String,
    /// Home pose (robtarget in the base frame).
    pub home: String,
    /// Background names: base-frame wrench, joint torques, joint speeds, previous and
    /// current joints, weight rows, friction, and the per-arm PROC.
    pub bg_base: String,
    /// External joint torques.
    pub bg_tau: String,
    /// Joint speeds.
    pub bg_dq: String,
    /// Previous joint values.
    pub bg_jp: String,
    /// Current joint values.
    pub bg_jn: String,
    /// Weight rows 1..6.
    pub bg_w: [String; 6],
    /// Viscous friction.
    pub bg_fv: String,
    /// Coulomb friction.
    pub bg_fc: String,
    /// The background PROC of the arm.
    pub bg_proc: String,
}

impl ArmNames {
    /// Allocates the names of arm `arm`.
    pub fn new(namer: &mut Namer, arm: &ArmProgram) -> Self {
        let a = arm.name.as_str();
        ArmNames {
            sequence: namer.name("r_arm_", &[a]),
            force: namer.name("n_force_", &[a]),
            lo: namer.name("n_lo_", &[a]),
            hi: namer.name("n_hi_", &[a]),
            frame: namer.name("n_frame_", &[a]),
            armed: namer.name("b_armed_", &[a]),
            flag: namer.name("b_force_", &[a]),
            tool: namer.name("t_", &[&arm.tool.name, a]),
            load: namer.name("l_", &[&arm.tool.name, a]),
            home: namer.name("p_home_", &[a]),
            bg_base: namer.name("n_fbase_", &[a]),
            bg_tau: namer.name("n_tau_", &[a]),
            bg_dq: namer.name("n_dq_", &[a]),
            bg_jp: namer.name("j_prev_", &[a]),
            bg_jn: namer.name("j_now_", &[a]),
            bg_w: [1, 2, 3, 4, 5, 6].map(|k| namer.name("c_w_", &[a, &k.to_string()])),
            bg_fv: namer.name("c_fv_", &[a]),
            bg_fc: namer.name("c_fc_", &[a]),
            bg_proc: namer.name("r_force_", &[a]),
        }
    }

    /// The PERS declarations the background task shares with the motion tasks.
    pub fn shared_decls(&self) -> Vec<String> {
        vec![
            format!("PERS num {}{{6}} := [0,0,0,0,0,0];", self.force),
            format!("PERS num {}{{6}} := [-9E+09,-9E+09,-9E+09,-9E+09,-9E+09,-9E+09];", self.lo),
            format!("PERS num {}{{6}} := [9E+09,9E+09,9E+09,9E+09,9E+09,9E+09];", self.hi),
            format!("PERS num {}{{9}} := [1,0,0,0,1,0,0,0,1];", self.frame),
            format!("PERS bool {} := FALSE;", self.armed),
            format!("PERS bool {} := FALSE;", self.flag),
        ]
    }
}

/// Fixed names the emitter writes itself.
const FIXED: &[&str] = &[
    "n_state", "n_result", "n_retry_edge", "n_retry", "n_step", "n_move_id", "p_cur", "p_hit",
    "fv_cur", "e_skc_retry", "n_skc_outcome", "s_skc_failed", "t_skc_arms", "c_cycle",
    "c_sync_timeout", "c_fc_timeout", "n_skc_moves", "b_skc_ended", "c_pad_budget", "v_skc_pad",
    "r_skc_pad", "n_pad", "n_k", "n_arm", "n_other", "b_others_ended", "f_skc_angdiff", "n_a",
    "n_b", "n_d",
];

/// What one skill PROC needs to know about where it runs.
struct InstCtx<'a> {
    arm: &'a ArmProgram,
    names: &'a ArmNames,
    inst: &'a SkillInstance,
    /// Display name `Skill #n`.
    label: String,
    /// Key parts for derived names.
    key: Arc<[String; 3]>,
    /// The key parts cleaned and hashed once for the instance's threshold constants.
    pre: PartsPrefix,
    wobj: String,
    frame_const: String,
    speed: String,
    coordinated: bool,
    /// 1-based number of the arm in the module's arm list (index of `n_skc_moves`).
    arm_number: usize,
}

/// The emitter's state: names, declarations and errors.
struct Emitter<'a> {
    prog: &'a RapidProgram,
    opts: &'a Options,
    namer: Names<'a>,
    errors: Vec<RapidError>,
    /// The module head: the fixed declarations, then those found while writing the PROCs
    /// (level 1).
    decls: Writer,
    /// wobjdata literal -> (wobj name, frame constant name).
    wobjs: FxHashMap<String, (String, String)>,
    /// Task frame (bit patterns) -> its wobjdata literal, so that each frame's quaternion is
    /// computed once.
    frame_literals: FxHashMap<[u64; 16], String>,
    /// Z-Y-X Euler angles (bit patterns) -> `orient` literal.
    orients: FxHashMap<[u64; 3], String>,
    speeds: FxHashMap<String, String>,
    /// Task frame (bit patterns) -> its names, and speed (bits) -> its name: the tables
    /// above asked once per frame and speed, not once per instance.
    frame_names: FxHashMap<[u64; 16], (String, String)>,
    speed_names: FxHashMap<u64, String>,
    max_retry_edges: usize,
    uses_force_pers: bool,
    /// A guard compares an orientation angle (so the module gets `f_skc_angdiff`).
    uses_angles: bool,
    /// Reused buffer for transition guards.
    guard_buf: String,
    /// The net being written has a `SearchL` (so its ERROR handler catches ERR_WHLSEARCH).
    searched: bool,
    /// Instance (by address, stable during one emission) -> name key, shared by every
    /// name of the instance.
    keys: Arc<FxHashMap<usize, Arc<[String; 3]>>>,
    /// Reused buffer for the `t<i>c<j>` part of threshold names.
    tag_buf: String,
    /// Arm names for the source map, by arm index (shared by every region of the arm).
    arm_texts: Vec<Text>,
}

/// How the skill PROCs of a module are written. Every schedule gives the same text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Schedule {
    /// In parallel when the program is large enough and more than one thread is available.
    Auto,
    /// One skill after another on the calling thread.
    Sequential,
    /// In parallel on the current rayon pool, whatever the program's size.
    Parallel,
}

/// Programs with fewer skill instances are written on one thread: handing out the work
/// costs more than it saves (the example has 33).
const PARALLEL_MIN: usize = 64;

thread_local! {
    /// Emissions on this thread whose parallel pass fell back to one thread.
    static FALLBACKS: std::cell::Cell<usize> = const { std::cell::Cell::new(0) };
}

/// How many emissions on the calling thread wrote their skill PROCs in parallel and then
/// fell back to one thread, because the parallel names could not be proven to be the
/// sequential ones. The module is the same either way; the count tells a test or benchmark
/// whether a large module really took the parallel path (a name shared between instances
/// would silently send every one down the fallback).
pub fn parallel_fallbacks() -> usize {
    FALLBACKS.with(std::cell::Cell::get)
}

/// Emits the motion module (and the background module where forces are needed).
pub fn emit(prog: &RapidProgram, opts: &Options) -> Result<Emitted, Vec<RapidError>> {
    emit_scheduled(prog, opts, Schedule::Auto)
}

/// [`emit`] with the skill PROCs written as `schedule` says.
pub fn emit_scheduled(prog: &RapidProgram, opts: &Options, schedule: Schedule) -> Result<Emitted, Vec<RapidError>> {
    let mut namer = Namer::new();
    for f in FIXED {
        namer.reserve(f);
    }
    for (r, _, _) in RESULTS {
        namer.reserve(r);
    }
    let mut e = Emitter::new(prog, opts, Names::Global(namer), Arc::default(), false);
    e.validate();
    if !e.errors.is_empty() {
        return Err(e.errors);
    }
    let out = e.module(schedule);
    if !e.errors.is_empty() {
        return Err(e.errors);
    }
    Ok(out)
}

/// Names for the emitter: the module's own namer, or (on a worker thread) one that reads it.
enum Names<'a> {
    Global(Namer),
    Local(LocalNamer<'a>),
}

impl Names<'_> {
    fn name(&mut self, prefix: &str, parts: &[&str]) -> String {
        self.name_ref(prefix, parts).to_string()
    }

    fn name_ref(&mut self, prefix: &str, parts: &[&str]) -> &str {
        match self {
            Names::Global(n) => n.name_ref(prefix, parts),
            Names::Local(n) => n.name_ref(prefix, parts),
        }
    }

    fn fresh_name_with(&mut self, prefix: &str, pre: &PartsPrefix, rest: &[&str]) -> &str {
        match self {
            Names::Global(n) => n.fresh_name_with(prefix, pre, rest),
            Names::Local(n) => n.fresh_name_with(prefix, pre, rest),
        }
    }
}

/// One skill instance in module order: its arm's index, itself, and whether it runs inside
/// a coordinated segment.
type Item<'p> = (usize, &'p SkillInstance, bool);

/// What the sequential pass decides for an instance before its PROCs are written in
/// parallel: its task frame and speed names, and the declarations of those it is the
/// first to use (they go before its own, as in the sequential module).
struct InstPre {
    wobj: String,
    frame_const: String,
    speed: String,
    decls: Option<Writer>,
}

/// The skill PROCs of a run of instances, written on one thread.
struct Chunk {
    decls: Writer,
    procs: Writer,
    errors: Vec<RapidError>,
    max_retry_edges: usize,
    uses_angles: bool,
}

/// About the names an instance takes: PROCs, targets, two per threshold (value and
/// tolerance) and the retry and band constants.
fn names_of(i: &SkillInstance) -> usize {
    4 + i.states.len() + 2 * i.transitions.iter().flat_map(|t| &t.conditions).map(|c| c.thresholds.len()).sum::<usize>()
}

fn indent_of(opts: &Options) -> usize {
    if opts.indent == 4 { 4 } else { 2 }
}

fn first_span(prog: &RapidProgram) -> Span {
    prog.arms
        .iter()
        .flat_map(|a| a.steps.iter())
        .find_map(|s| match s {
            Step::Skill(i) => Some(i.span),
            Step::Sync(_) => None,
        })
        .unwrap_or_default()
}

fn action_ref<'i>(inst: &'i SkillInstance, state: &State) -> &'i str {
    inst.actions.get(state.action).or(inst.actions.first()).map_or("", String::as_str)
}

fn action_of(inst: &SkillInstance, state: &State) -> String {
    inst.actions.get(state.action).or(inst.actions.first()).cloned().unwrap_or_default()
}

fn is_force_dim(d: Dim) -> bool {
    d.index() >= 6
}

impl<'a> Emitter<'a> {
    fn new(prog: &'a RapidProgram, opts: &'a Options, namer: Names<'a>, keys: Arc<FxHashMap<usize, Arc<[String; 3]>>>, uses_force_pers: bool) -> Self {
        Emitter {
            prog,
            opts,
            namer,
            errors: Vec::new(),
            decls: {
                let mut d = Writer::new(&opts.module, indent_of(opts));
                d.set_level(1);
                d
            },
            wobjs: FxHashMap::default(),
            frame_literals: FxHashMap::default(),
            orients: FxHashMap::default(),
            speeds: FxHashMap::default(),
            frame_names: FxHashMap::default(),
            speed_names: FxHashMap::default(),
            max_retry_edges: 0,
            uses_force_pers,
            uses_angles: false,
            guard_buf: String::new(),
            searched: false,
            keys,
            tag_buf: String::new(),
            arm_texts: prog.arms.iter().map(|a| Text::from(a.name.as_str())).collect(),
        }
    }

    // ------------------------------------------------------------------ validation

    fn validate(&mut self) {
        let span = first_span(self.prog);
        for arm in &self.prog.arms {
            for (name, what) in [(&arm.task, "task name"), (&arm.mech_unit, "mechanical unit")] {
                if !is_legal(name) {
                    self.errors.push(RapidError::BadConfigName { name: name.clone(), what, location: span });
                }
            }
            let mut nums: Vec<(String, f64)> = vec![("tool mass".into(), arm.tool.mass)];
            nums.extend(arm.tool.tcp.iter().chain(&arm.tool.cog).map(|v| ("tool frame".to_string(), *v)));
            nums.extend(arm.tool.tcp_rot.iter().flatten().map(|v| ("tool orientation".to_string(), *v)));
            nums.extend(arm.home.iter().map(|v| ("home joint".to_string(), *v)));
            nums.extend(arm.arm_angle.iter().map(|v| ("arm angle".to_string(), *v)));
            for (what, v) in nums {
                if !v.is_finite() {
                    self.errors.push(RapidError::NonFinite { skill: format!("arm {}", arm.name), action: String::new(), what, location: span });
                }
            }
            for step in &arm.steps {
                match step {
                    Step::Sync(i) if *i >= self.prog.syncs.len() => self.errors.push(RapidError::BadReference {
                        skill: format!("arm {}", arm.name),
                        what: format!("sync point {i} does not exist"),
                        location: span,
                    }),
                    Step::Sync(_) => {}
                    Step::Skill(inst) => self.validate_inst(inst),
                }
            }
        }
        if let Gripper::Signals { open, close, seconds } = &self.opts.gripper {
            for s in [open, close] {
                if !is_legal(s) {
                    self.errors.push(RapidError::BadConfigName { name: s.clone(), what: "gripper signal", location: span });
                }
            }
            if !seconds.is_finite() {
                self.errors.push(RapidError::NonFinite { skill: "gripper".into(), action: String::new(), what: "gripper time".into(), location: span });
            }
        }
        self.validate_syncs(span);
        if self.opts.target == Target::Robotware {
            background::validate(self.prog, self.opts, span, &mut self.errors);
        }
    }

    fn validate_syncs(&mut self, span: Span) {
        let prog = self.prog;
        let order = |a: usize| -> Vec<usize> {
            prog.arms[a].steps.iter().filter_map(|s| if let Step::Sync(i) = s { Some(*i) } else { None }).collect()
        };
        for a in 0..prog.arms.len() {
            for b in a + 1..prog.arms.len() {
                let shared = |i: &usize| {
                    prog.syncs.get(*i).is_some_and(|s| s.arms.is_empty() || (s.arms.contains(&a) && s.arms.contains(&b)))
                };
                let oa: Vec<usize> = order(a).into_iter().filter(shared).collect();
                let ob: Vec<usize> = order(b).into_iter().filter(shared).collect();
                if oa != ob {
                    self.errors.push(RapidError::SyncOrder { arm: prog.arms[b].name.clone(), other: prog.arms[a].name.clone(), location: span });
                }
            }
        }
    }

    fn validate_inst(&mut self, inst: &SkillInstance) {
        let label = format!("{} #{}", inst.skill, inst.number);
        let action = inst.actions.first().cloned().unwrap_or_default();
        let bad = |what: String, errors: &mut Vec<RapidError>| {
            errors.push(RapidError::NonFinite { skill: label.clone(), action: action.clone(), what, location: inst.span });
        };
        if !inst.speed.is_finite() || inst.speed <= 0.0 {
            bad("the speed".into(), &mut self.errors);
        }
        if inst.frame.iter().flatten().any(|v| !v.is_finite()) {
            bad("the task frame".into(), &mut self.errors);
        }
        for n in &inst.nodes {
            for (side, sv) in [("initial", &n.initial), ("final", &n.final_)] {
                for d in Dim::ALL {
                    let i = d.index();
                    if !sv.value[i].is_finite() || sv.tol[i].is_some_and(|t| !t.is_finite()) {
                        bad(format!("{} of node `{}` ({side})", d.name(), n.name), &mut self.errors);
                    }
                }
            }
        }
        let ns = inst.states.len();
        let nn = inst.nodes.len();
        let mut refs = Vec::new();
        for s in &inst.states {
            if s.control.as_ref().is_some_and(|c| c.node >= nn) {
                refs.push(format!("state `{}` is controlled by a missing node", s.name));
            }
        }
        for (i, t) in inst.transitions.iter().enumerate() {
            if t.from >= ns || t.to >= ns {
                refs.push(format!("transition {i} connects a missing state"));
            }
            if t.conditions.iter().flat_map(|c| &c.thresholds).any(|th| !th.value.is_finite() || !th.tolerance.is_finite()) {
                refs.push(format!("transition {i} has a threshold that is not a finite number"));
            }
        }
        if !inst.states.iter().any(|s| s.kind == StateKind::Initial) {
            refs.push("the net has no initial state".into());
        }
        for what in refs {
            self.errors.push(RapidError::BadReference { skill: label.clone(), what, location: inst.span });
        }
    }

    // ------------------------------------------------------------------ module

    fn module(&mut self, schedule: Schedule) -> Emitted {
        let prog = self.prog;
        let opts = self.opts;
        let indent = indent_of(opts);
        self.assign_keys();
        let expected: usize = prog.arms.iter().flat_map(|a| &a.steps).map(|s| match s {
            Step::Skill(i) => names_of(i),
            Step::Sync(_) => 0,
        }).sum();
        let (states, instances) = prog.arms.iter().flat_map(|a| &a.steps).fold((0usize, 0usize), |(s, n), st| match st {
            Step::Skill(i) => (s + i.states.len(), n + 1),
            Step::Sync(_) => (s, n),
        });
        let arm_names: Vec<ArmNames> = match &mut self.namer {
            Names::Global(n) => prog.arms.iter().map(|a| ArmNames::new(n, a)).collect(),
            Names::Local(_) => Vec::new(),
        };
        let needs_force = self.opts.target == Target::Robotware && program_uses_force(prog);
        self.uses_force_pers = needs_force;

        // The skill instances in module order, with whether each runs in a coordinated
        // segment.
        let mut items: Vec<Item<'a>> = Vec::with_capacity(instances);
        for (ai, arm) in prog.arms.iter().enumerate() {
            let mut coordinated = false;
            for step in &arm.steps {
                match step {
                    Step::Sync(i) => match prog.syncs.get(*i).map(|s| s.coordination) {
                        Some(Coordination::Start) => coordinated = true,
                        Some(Coordination::Stop) => coordinated = false,
                        _ => {}
                    },
                    Step::Skill(inst) => items.push((ai, inst, coordinated)),
                }
            }
        }
        let parallel = match schedule {
            Schedule::Sequential => false,
            Schedule::Parallel => true,
            Schedule::Auto => items.len() >= PARALLEL_MIN && rayon::current_num_threads() > 1,
        };
        if let Names::Global(n) = &mut self.namer {
            // Written in parallel, the module's own namer gives out only the arms', the
            // sequence's and the frames' names: most of them are the runs'.
            let own = if parallel { instances.saturating_mul(2).saturating_add(256) } else { expected };
            n.reserve_names(own.min(1 << 24));
        }

        // Room for the text up front (a state block is a few hundred bytes, a declaration
        // about a hundred): a module of tens of MB is then written without being copied
        // while its buffer grows. Pages that stay unused are never touched.
        let head_bytes = expected.saturating_mul(110).saturating_add(8192).min(1 << 30);
        let proc_bytes = states.saturating_mul(800).saturating_add(instances.saturating_mul(1200)).min(1 << 30);
        // The head of the module (everything before the PROCs) goes into one writer: the
        // fixed declarations first, then the constants the PROCs declare as they are written,
        // then the net's state variables (their size is known only after the PROCs). Written
        // sequentially, the head's buffer becomes the module text: it has room for the PROCs,
        // which are copied in once at the end (the smaller copy would be the head, but it
        // must come first and its constants are found while the PROCs are written).
        let head_cap = if parallel { 1 << 16 } else { head_bytes.saturating_add(proc_bytes) };
        let mut head = Writer::with_capacity(&opts.module, indent, head_cap);
        head.line_fmt(format_args!("MODULE {}", opts.module));
        head.set_level(1);
        self.declarations(&mut head, &arm_names, needs_force);
        self.decls = head;
        let mut procs = Writer::with_capacity(&opts.module, indent, if parallel { 1 << 16 } else { proc_bytes });
        procs.set_level(1);
        self.main_proc(&mut procs, &arm_names);
        for (ai, arm) in prog.arms.iter().enumerate() {
            self.arm_proc(&mut procs, arm, ai + 1, &arm_names[ai]);
        }
        if uses_coordination(prog) {
            pad_proc(&mut procs, prog.arms.len());
        }
        if parallel {
            if let Some(chunks) = self.parallel_skills(&items, &arm_names) {
                return self.assemble(procs, chunks, &arm_names, needs_force);
            }
        }
        procs.reserve_regions(states.saturating_add(instances.saturating_mul(3)).min(1 << 24));
        for &(ai, inst, coordinated) in &items {
            self.skill_procs(&mut procs, &prog.arms[ai], ai + 1, &arm_names[ai], inst, coordinated, None);
        }
        if self.uses_angles {
            angdiff_func(&mut procs);
        }

        let mut head = std::mem::replace(&mut self.decls, Writer::new(&opts.module, indent));
        self.state_declarations(&mut head);

        // Every line the writer counts ends in the one `\n` it wrote (line breaks inside a
        // line become spaces), so its line count is the text's.
        let head_lines = head.lines();
        let (mut text, mut entries) = head.finish();
        let (proc_text, proc_regions) = procs.finish();
        text.push_str(&proc_text);
        drop(proc_text);
        text.push_str("ENDMODULE\n");
        entries.reserve(proc_regions.len());
        for mut r in proc_regions {
            r.start_line += head_lines;
            r.end_line += head_lines;
            entries.push(r);
        }
        self.finish_module(text, entries, &arm_names, needs_force)
    }

    /// The background module and the source map around the motion module's text.
    fn finish_module(&self, text: String, entries: Vec<MapEntry>, arm_names: &[ArmNames], needs_force: bool) -> Emitted {
        let mut map = SourceMap { entries };
        let background = if needs_force {
            let (m, regions) = background::module(self.prog, self.opts, arm_names);
            map.entries.extend(regions);
            Some(m)
        } else {
            None
        };
        Emitted { main: Module { name: self.opts.module.clone(), text }, background, map }
    }

    /// The skill PROCs of `items` written in parallel, in runs of consecutive instances on
    /// the current rayon pool, each run into buffers of its own. `None` when the names the
    /// runs gave out on their own are not the sequential ones (see [`LocalNamer`]); the
    /// emitter's state is then as it was before, for the sequential pass.
    ///
    /// Only the task frames and speeds are decided here first, in module order: they are
    /// shared between instances and declared where first used. Everything else an instance
    /// writes depends on itself and the names given out before its PROCs.
    fn parallel_skills(&mut self, items: &[Item<'a>], arm_names: &[ArmNames]) -> Option<Vec<Chunk>> {
        let mark = match &self.namer {
            Names::Global(n) => n.mark(),
            Names::Local(_) => return None,
        };
        let opts = self.opts;
        let indent = indent_of(opts);
        let mut pres = Vec::with_capacity(items.len());
        let mut spare = Writer::new(&opts.module, indent);
        spare.set_level(1);
        for &(_, inst, _) in items {
            std::mem::swap(&mut self.decls, &mut spare);
            let (wobj, frame_const) = self.wobj_for(inst);
            let speed = self.speed_for(inst.speed);
            std::mem::swap(&mut self.decls, &mut spare);
            let decls = if spare.is_empty() {
                None
            } else {
                let mut fresh = Writer::new(&opts.module, indent);
                fresh.set_level(1);
                Some(std::mem::replace(&mut spare, fresh))
            };
            pres.push(InstPre { wobj, frame_const, speed, decls });
        }
        let run = (items.len() / (8 * rayon::current_num_threads().max(1))).clamp(8, 4096);
        let this: &Emitter<'a> = self;
        let Names::Global(base) = &this.namer else { return None };
        let chunks: Vec<(Names<'_>, Chunk)> = items
            .par_chunks(run)
            .zip(pres.par_chunks(run))
            .map(|(its, ps)| {
                let mut local = LocalNamer::new(base);
                let (names, states, n) = its.iter().fold((0usize, 0usize, 0usize), |(a, s, n), (_, i, _)| (a + names_of(i), s + i.states.len(), n + 1));
                local.reserve_names(names.min(1 << 24));
                let mut e = Emitter::new(this.prog, opts, Names::Local(local), Arc::clone(&this.keys), this.uses_force_pers);
                e.arm_texts.clone_from(&this.arm_texts);
                e.decls = Writer::with_capacity(&opts.module, indent, names.saturating_mul(110).min(1 << 30));
                e.decls.set_level(1);
                let mut procs = Writer::with_capacity(&opts.module, indent, states.saturating_mul(800).saturating_add(n.saturating_mul(1200)).min(1 << 30));
                procs.reserve_regions(states.saturating_add(n.saturating_mul(3)).min(1 << 24));
                procs.set_level(1);
                for (&(ai, inst, coordinated), pre) in its.iter().zip(ps) {
                    let (Some(arm), Some(names)) = (this.prog.arms.get(ai), arm_names.get(ai)) else { continue };
                    e.skill_procs(&mut procs, arm, ai + 1, names, inst, coordinated, Some(pre));
                }
                (e.namer, Chunk { decls: e.decls, procs, errors: e.errors, max_retry_edges: e.max_retry_edges, uses_angles: e.uses_angles })
            })
            .collect();
        let locals: Vec<&LocalNamer> = chunks.iter().filter_map(|(n, _)| if let Names::Local(n) = n { Some(n) } else { None }).collect();
        let same = locals.len() == chunks.len() && LocalNamer::all_distinct(&locals);
        drop(locals);
        let chunks: Vec<Chunk> = chunks.into_iter().map(|(_, c)| c).collect();
        if same {
            return Some(chunks);
        }
        drop(chunks);
        // Only the frames and speeds decided above were named since the mark, and nothing
        // else filled these tables.
        if let Names::Global(n) = &mut self.namer {
            n.rollback(mark);
        }
        self.wobjs.clear();
        self.frame_literals.clear();
        self.speeds.clear();
        self.frame_names.clear();
        self.speed_names.clear();
        FALLBACKS.with(|f| f.set(f.get() + 1));
        None
    }

    /// The module from the parallel runs: the head, each run's declarations, the state
    /// variables, the sequence PROCs, each run's PROCs; copied once into a buffer of the
    /// exact size, the runs' source-map regions moved down by the lines before them.
    fn assemble(&mut self, procs: Writer, chunks: Vec<Chunk>, arm_names: &[ArmNames], needs_force: bool) -> Emitted {
        let opts = self.opts;
        let indent = indent_of(opts);
        let mut decl_parts = Vec::with_capacity(chunks.len());
        let mut proc_parts = Vec::with_capacity(chunks.len());
        for c in chunks {
            self.errors.extend(c.errors);
            self.max_retry_edges = self.max_retry_edges.max(c.max_retry_edges);
            self.uses_angles |= c.uses_angles;
            decl_parts.push(c.decls);
            proc_parts.push(c.procs);
        }
        let head = std::mem::replace(&mut self.decls, Writer::new(&opts.module, indent));
        let mut state = Writer::new(&opts.module, indent);
        state.set_level(1);
        self.state_declarations(&mut state);
        let mut tail = Writer::new(&opts.module, indent);
        tail.set_level(1);
        if self.uses_angles {
            angdiff_func(&mut tail);
        }
        let parts: Vec<Writer> = std::iter::once(head).chain(decl_parts).chain([state, procs]).chain(proc_parts).chain([tail]).collect();
        let regions: usize = parts.iter().map(|p| p.regions.len()).sum();
        let mut entries = Vec::with_capacity(regions);
        let mut texts = Vec::with_capacity(parts.len() + 1);
        let mut lines = 0;
        for p in parts {
            let n = p.lines();
            let (t, rs) = p.finish();
            texts.push(t);
            entries.extend(rs.into_iter().map(|mut r| {
                r.start_line += lines;
                r.end_line += lines;
                r
            }));
            lines += n;
        }
        texts.push("ENDMODULE\n".to_string());
        let text = concat_parallel(&texts);
        drop(texts);
        self.finish_module(text, entries, arm_names, needs_force)
    }

    fn declarations(&mut self, w: &mut Writer, arm_names: &[ArmNames], needs_force: bool) {
        let prog = self.prog;
        let opts = self.opts;
        w.comment_fmt(format_args!("Generated by skillc from plan {}", comment_text(&prog.name)));
        w.comment_fmt(format_args!("Target: {}. Load this module in every motion task:", opts.target.name()));
        let tasks: Vec<&str> = prog.arms.iter().map(|a| a.task.as_str()).collect();
        w.comment(&tasks.join(", "));
        w.blank();
        w.comment("Results of a skill (n_result) and of an arm (n_skc_outcome)");
        for (name, v, _) in RESULTS {
            w.line_fmt(format_args!("CONST num {name} := {v};"));
        }
        w.line_fmt(format_args!("CONST num c_cycle := {};", num(opts.cycle)));
        if prog.arms.len() > 1 {
            w.line_fmt(format_args!("CONST num c_sync_timeout := {};", num(opts.sync_timeout)));
        }
        w.line("TASK PERS num n_skc_outcome := 0;");
        w.line("TASK PERS string s_skc_failed := \"\";");
        if prog.arms.len() > 1 {
            w.blank();
            w.comment("The motion tasks that meet at sync points");
            let list: Vec<String> = prog.arms.iter().map(|a| format!("[{}]", string_literal(&a.task))).collect();
            w.line_fmt(format_args!("PERS tasks t_skc_arms{{{}}} := [{}];", prog.arms.len(), list.join(",")));
            for (i, s) in prog.syncs.iter().enumerate() {
                w.comment_fmt(format_args!("sync {}: {}", i + 1, comment_text(&s.label)));
                w.line_fmt(format_args!("VAR syncident s_sync_{};", i + 1));
                if let Some(arms) = sync_subset(prog, i) {
                    let list: Vec<String> = arms.iter().filter_map(|a| prog.arms.get(*a)).map(|a| format!("[{}]", string_literal(&a.task))).collect();
                    w.line_fmt(format_args!("PERS tasks t_skc_sync_{}{{{}}} := [{}];", i + 1, list.len(), list.join(",")));
                }
            }
            if uses_coordination(prog) {
                let n = prog.arms.len();
                w.comment("Coordinated motion: the move ID each arm is at, and whether it has ended its part");
                w.line_fmt(format_args!("PERS num n_skc_moves{{{n}}} := [{}];", vec!["0"; n].join(",")));
                w.line_fmt(format_args!("PERS bool b_skc_ended{{{n}}} := [{}];", vec!["FALSE"; n].join(",")));
                let budget = (opts.sync_timeout / opts.cycle.max(1e-3)).ceil().clamp(1.0, 1e7);
                w.line_fmt(format_args!("CONST num c_pad_budget := {};", num(budget)));
                w.line("CONST speeddata v_skc_pad := [100,500,5000,1000];");
            }
        }
        if needs_force {
            w.blank();
            w.comment("Shared with the background force task");
            for n in arm_names {
                for d in n.shared_decls() {
                    w.line(&d);
                }
            }
        }
        for (ai, (arm, n)) in prog.arms.iter().zip(arm_names).enumerate() {
            w.blank();
            w.begin(Origin { arm: Some(self.arm_text(ai + 1, arm)), ..Origin::default() });
            w.comment_fmt(format_args!("Arm {} ({}, {})", comment_text(&arm.name), arm.task, arm.mech_unit));
            w.line_fmt(format_args!("TASK PERS tooldata {} := {};", n.tool, format::tooldata(&arm.tool)));
            if opts.target == Target::ForceControl {
                w.line_fmt(format_args!("CONST loaddata {} := {};", n.load, format::loaddata(&arm.tool)));
            }
            let h = &arm.home;
            let home = format::robtarget([h[0], h[1], h[2]], &format::euler_zyx(h[3], h[4], h[5]), arm.conf, arm.arm_angle);
            w.line_fmt(format_args!("CONST robtarget {} := {home};", n.home));
            w.end();
        }
        w.blank();
        w.comment("Task frames, speeds, targets and thresholds");
    }

    /// The declarations after the PROCs' constants: the state of the running net.
    fn state_declarations(&mut self, w: &mut Writer) {
        let opts = self.opts;
        w.blank();
        w.comment("State of the running net");
        w.line("VAR num n_state := 0;");
        w.line("VAR num n_result := 0;");
        w.line("VAR num n_retry_edge := 0;");
        let k = self.max_retry_edges.max(1);
        w.line_fmt(format_args!("VAR num n_retry{{{k}}} := [{}];", vec!["0"; k].join(",")));
        w.line("VAR num n_move_id := 0;");
        w.line("VAR robtarget p_cur;");
        w.line("VAR robtarget p_hit;");
        if opts.target == Target::ForceControl {
            w.line("VAR fcforcevector fv_cur;");
        }
        w.line("VAR errnum e_skc_retry := -1;");
        w.blank();
    }

    fn main_proc(&mut self, w: &mut Writer, arm_names: &[ArmNames]) {
        w.comment("Runs the skill sequence of the arm this task drives");
        w.open("PROC main()");
        w.line("BookErrNo e_skc_retry;");
        w.line("n_skc_outcome := 0;");
        w.line("s_skc_failed := \"\";");
        for (i, (arm, n)) in self.prog.arms.iter().zip(arm_names).enumerate() {
            let head = if i == 0 { "IF" } else { "ELSEIF" };
            let test = format!("{head} GetTaskName() = {} THEN", string_literal(&arm.task));
            if i == 0 {
                w.open(&test);
            } else {
                w.mid(&test);
            }
            w.line_fmt(format_args!("{};", n.sequence));
        }
        if self.prog.arms.is_empty() {
            w.line("TPWrite \"skillc: the plan has no work\";");
        } else {
            w.mid("ELSE");
            w.line("TPWrite \"skillc: no work for this task\";");
            w.close("ENDIF");
        }
        w.close("ENDPROC");
        w.blank();
    }

    fn arm_proc(&mut self, w: &mut Writer, arm: &ArmProgram, arm_number: usize, n: &ArmNames) {
        w.begin(Origin { arm: Some(self.arm_text(arm_number, arm)), ..Origin::default() });
        w.comment_fmt(format_args!("Skill sequence of arm {} (task {})", comment_text(&arm.name), arm.task));
        w.open_fmt(format_args!("PROC {}()", n.sequence));
        w.line("ConfL \\Off;");
        let mut any_sync = false;
        let mut any_coordination = false;
        // The SyncMoveOff of the coordinated segment a step is in, if any: a skill that fails
        // inside a segment still ends it, so the other arms are not left waiting at a move.
        let mut open_stop: Option<usize> = None;
        let mut msg = String::new();
        for (k, step) in arm.steps.iter().enumerate() {
            if let Step::Sync(i) = step {
                match self.prog.syncs.get(*i).map(|s| s.coordination) {
                    Some(Coordination::Start) => {
                        open_stop = arm.steps.get(k + 1..).unwrap_or(&[]).iter().find_map(|s| match s {
                            Step::Sync(j) if self.prog.syncs.get(*j).is_some_and(|p| p.coordination == Coordination::Stop) => Some(*j),
                            _ => None,
                        });
                    }
                    Some(Coordination::Stop) => open_stop = None,
                    _ => {}
                }
            }
            match step {
                Step::Sync(i) => {
                    let Some(sp) = self.prog.syncs.get(*i) else { continue };
                    any_sync = true;
                    w.comment_fmt(format_args!("sync {}: {}", i + 1, comment_text(&sp.label)));
                    let list = if sync_subset(self.prog, *i).is_some() { format!("t_skc_sync_{}", i + 1) } else { "t_skc_arms".to_string() };
                    match sp.coordination {
                        Coordination::None => w.line_fmt(format_args!("WaitSyncTask s_sync_{}, {list} \\TimeOut:=c_sync_timeout;", i + 1)),
                        Coordination::Start => {
                            any_coordination = true;
                            w.line("n_move_id := 0;");
                            w.line_fmt(format_args!("n_skc_moves{{{arm_number}}} := 0;"));
                            w.line_fmt(format_args!("b_skc_ended{{{arm_number}}} := FALSE;"));
                            w.line_fmt(format_args!("SyncMoveOn s_sync_{}, {list} \\TimeOut:=c_sync_timeout;", i + 1));
                        }
                        Coordination::Stop => {
                            w.line_fmt(format_args!("r_skc_pad {arm_number};"));
                            w.line_fmt(format_args!("SyncMoveOff s_sync_{} \\TimeOut:=c_sync_timeout;", i + 1));
                        }
                    }
                }
                Step::Skill(inst) => {
                    let proc_name = self.inst_proc_name(arm, inst);
                    let label = format!("{} #{}", inst.skill, inst.number);
                    w.begin(Origin {
                        arm: Some(self.arm_text(arm_number, arm)),
                        task: Some(Text::from(inst.task.as_str())),
                        action: inst.actions.first().map(|a| Text::from(a.as_str())),
                        skill: Some(Text::from(label.as_str())),
                        state: None,
                    });
                    // Pieces, not formatting: a large program has one such block per skill.
                    w.comment_parts(&["task ", &comment_text(&inst.task), ", skill ", &comment_text(&label)]);
                    w.line_parts(&[&proc_name, ";"]);
                    w.open("IF n_result <> c_res_success THEN");
                    w.line("n_skc_outcome := n_result;");
                    w.line_with(|out| {
                        out.push_str("s_skc_failed := ");
                        format::push_string_literal(out, &label);
                        out.push(';');
                    });
                    msg.clear();
                    msg.push_str("skillc: failed ");
                    msg.push_str(&label);
                    w.line_with(|out| {
                        out.push_str("TPWrite ");
                        format::push_string_literal(out, &msg);
                        out.push(';');
                    });
                    if let Some(stop) = open_stop {
                        w.line_fmt(format_args!("r_skc_pad {arm_number};"));
                        w.line_fmt(format_args!("SyncMoveOff s_sync_{} \\TimeOut:=c_sync_timeout;", stop + 1));
                    }
                    w.line("RETURN;");
                    w.close("ENDIF");
                    w.end();
                }
            }
        }
        w.line("n_skc_outcome := c_res_success;");
        if any_sync {
            w.mid("ERROR");
            if any_coordination {
                w.open("IF ERRNO = ERR_WAITSYNCTASK OR ERRNO = ERR_SYNCMOVEON OR ERRNO = ERR_SYNCMOVEOFF THEN");
            } else {
                w.open("IF ERRNO = ERR_WAITSYNCTASK THEN");
            }
            w.line("n_skc_outcome := c_res_sync;");
            w.line("RETURN;");
            w.close("ENDIF");
            w.line("RAISE;");
        }
        w.close("ENDPROC");
        w.end();
        w.blank();
    }

    /// The source-map text of arm number `arm_number` (1-based).
    fn arm_text(&self, arm_number: usize, arm: &ArmProgram) -> Text {
        arm_number.checked_sub(1).and_then(|i| self.arm_texts.get(i)).cloned().unwrap_or_else(|| Text::from(arm.name.as_str()))
    }

    /// Name key of an instance: skill, number, arm; a repeated (skill, number, arm), as an
    /// inserted Transfer numbered in its own series, gets the occurrence appended.
    fn inst_key(&self, arm: &ArmProgram, inst: &SkillInstance) -> Arc<[String; 3]> {
        let addr = inst as *const SkillInstance as usize;
        self.keys.get(&addr).cloned().unwrap_or_else(|| Arc::new([inst.skill.clone(), inst.number.to_string(), arm.name.clone()]))
    }

    fn assign_keys(&mut self) {
        let mut seen: FxHashMap<[String; 3], usize> = FxHashMap::default();
        let mut keys = FxHashMap::default();
        for arm in &self.prog.arms {
            for step in &arm.steps {
                let Step::Skill(inst) = step else { continue };
                let base = [inst.skill.clone(), inst.number.to_string(), arm.name.clone()];
                let n = seen.entry(base.clone()).or_insert(0);
                *n += 1;
                let key = if *n == 1 { base } else { [base[0].clone(), format!("{}_{}", base[1], n), base[2].clone()] };
                keys.insert(inst as *const SkillInstance as usize, Arc::new(key));
            }
        }
        self.keys = Arc::new(keys);
    }

    /// The skill PROC name of an instance, its net PROC named too (in that order, as
    /// [`Emitter::inst_names`] names them) but not copied out.
    fn inst_proc_name(&mut self, arm: &ArmProgram, inst: &SkillInstance) -> String {
        let k = self.inst_key(arm, inst);
        let parts = [k[0].as_str(), k[1].as_str(), k[2].as_str()];
        let r = self.namer.name("r_", &parts);
        self.namer.name_ref("q_", &parts);
        r
    }

    /// Skill PROC and net PROC names of an instance.
    fn inst_names(&mut self, arm: &ArmProgram, inst: &SkillInstance) -> (String, String) {
        let k = self.inst_key(arm, inst);
        let parts = [k[0].as_str(), k[1].as_str(), k[2].as_str()];
        (self.namer.name("r_", &parts), self.namer.name("q_", &parts))
    }

    fn cname(&mut self, key: &[String; 3], rest: &[&str]) -> String {
        let mut parts = [""; 8];
        let mut n = 0;
        for (slot, p) in parts.iter_mut().zip(key.iter().map(String::as_str).chain(rest.iter().copied())) {
            *slot = p;
            n += 1;
        }
        self.namer.name("c_", parts.get(..n).unwrap_or(&[]))
    }

    fn wobj_for(&mut self, inst: &SkillInstance) -> (String, String) {
        let bits: [u64; 16] = std::array::from_fn(|k| inst.frame[k / 4][k % 4].to_bits());
        if let Some(n) = self.frame_names.get(&bits) {
            return n.clone();
        }
        let n = self.new_wobj(inst, bits);
        self.frame_names.insert(bits, n.clone());
        n
    }

    /// [`Emitter::wobj_for`] of a frame not met before in these bits (another frame with
    /// the same literal may have been).
    fn new_wobj(&mut self, inst: &SkillInstance, bits: [u64; 16]) -> (String, String) {
        let lit = self.frame_literals.entry(bits).or_insert_with(|| format::wobjdata(&inst.frame)).clone();
        if let Some(n) = self.wobjs.get(&lit) {
            return n.clone();
        }
        // Frames are shared by every skill with the same task frame, so they are numbered,
        // not named after the task that happens to use them first.
        let ord = (self.wobjs.len() + 1).to_string();
        let w = self.namer.name("w_frame_", &[&ord]);
        let f = self.namer.name("c_frame_", &[&ord]);
        self.decls.comment_fmt(format_args!("task frame {ord}, first used by task {}", comment_text(&inst.task)));
        self.decls.line_fmt(format_args!("TASK PERS wobjdata {w} := {lit};"));
        let r = &inst.frame;
        let rot: Vec<String> = (0..3).flat_map(|i| (0..3).map(move |j| num(r[i][j]))).collect();
        self.decls.line_fmt(format_args!("CONST num {f}{{9}} := [{}];", rot.join(",")));
        self.wobjs.insert(lit, (w.clone(), f.clone()));
        (w, f)
    }

    fn speed_for(&mut self, v: f64) -> String {
        if let Some(n) = self.speed_names.get(&v.to_bits()) {
            return n.clone();
        }
        let n = self.new_speed(v);
        self.speed_names.insert(v.to_bits(), n.clone());
        n
    }

    /// [`Emitter::speed_for`] of a speed not met before in these bits.
    fn new_speed(&mut self, v: f64) -> String {
        let s = num(v);
        if let Some(n) = self.speeds.get(&s) {
            return n.clone();
        }
        let part = s.replace('.', "_");
        let name = self.namer.name("v_skc_", &[&part]);
        self.decls.line_fmt(format_args!("CONST speeddata {name} := {};", format::speeddata(v)));
        self.speeds.insert(s, name.clone());
        name
    }

    // ------------------------------------------------------------------ skills

    /// The skill PROC and net PROC of `inst`, and its declarations; `pre` holds its task
    /// frame and speed when they were decided beforehand (see [`Emitter::parallel_skills`]).
    #[allow(clippy::too_many_arguments)]
    fn skill_procs(&mut self, w: &mut Writer, arm: &ArmProgram, arm_number: usize, names: &ArmNames, inst: &SkillInstance, coordinated: bool, pre: Option<&InstPre>) {
        let (skill_proc, net_proc) = self.inst_names(arm, inst);
        let (wobj, frame_const, speed) = match pre {
            Some(p) => {
                if let Some(d) = &p.decls {
                    self.decls.append_ref(d);
                }
                (p.wobj.clone(), p.frame_const.clone(), p.speed.clone())
            }
            None => {
                let (wobj, frame_const) = self.wobj_for(inst);
                (wobj, frame_const, self.speed_for(inst.speed))
            }
        };
        let label = format!("{} #{}", inst.skill, inst.number);
        let key = self.inst_key(arm, inst);
        let pre = PartsPrefix::new(&[&key[0], &key[1], &key[2]]);
        let ctx = InstCtx { arm, names, inst, label: label.clone(), key, pre, wobj, frame_const, speed, coordinated, arm_number };
        self.decls.comment_fmt(format_args!("skill {} on arm {}", comment_text(&label), comment_text(&arm.name)));

        let retries: Vec<(usize, &Transition)> =
            inst.transitions.iter().enumerate().filter(|(_, t)| t.kind == TransitionKind::Retry).collect();
        self.max_retry_edges = self.max_retry_edges.max(retries.len());
        let mut retry_consts = Vec::new();
        for (edge, (ti, t)) in retries.iter().enumerate() {
            let c = self.cname(&ctx.key, &[&format!("t{ti}"), "max"]);
            // An unbounded retry cannot come out of the checker; bound it at 0 retries here.
            self.decls.line_fmt(format_args!("CONST num {c} := {};", t.max.unwrap_or(0)));
            retry_consts.push((edge + 1, *ti, c));
        }

        // Region texts made once per skill and shared by its regions.
        let arm_t = self.arm_text(arm_number, arm);
        let task_t = Text::from(inst.task.as_str());
        let label_t = Text::from(label.as_str());
        let acts_t: Vec<Text> = inst.actions.iter().map(|a| Text::from(a.as_str())).collect();
        let origin = Origin {
            arm: Some(arm_t.clone()),
            task: Some(task_t.clone()),
            action: acts_t.first().cloned(),
            skill: Some(label_t.clone()),
            state: None,
        };
        // Skill PROC: initialise, run the net, count retries.
        w.begin(origin.clone());
        w.comment_fmt(format_args!("task {}", comment_text(&inst.task)));
        let acts: Vec<std::borrow::Cow<'_, str>> = inst.actions.iter().map(|a| comment_text(a)).collect();
        w.comment_fmt(format_args!("actions {}", comment_text(&acts.join(", "))));
        w.comment_fmt(format_args!("skill {}, arm {}", comment_text(&label), comment_text(&arm.name)));
        w.open_fmt(format_args!("PROC {skill_proc}()"));
        w.line("n_result := 0;");
        for (edge, _, _) in &retry_consts {
            w.line_fmt(format_args!("n_retry{{{edge}}} := 0;"));
        }
        let initial = inst.states.iter().position(|s| s.kind == StateKind::Initial).unwrap_or(0);
        if self.uses_force_pers && skill_uses_force(inst) {
            // The background task reports forces in the frame the motion task set last.
            w.line_fmt(format_args!("{} := {};", names.frame, ctx.frame_const));
        }
        w.line_fmt(format_args!("n_state := {};", initial + 1));
        w.line_fmt(format_args!("{net_proc};"));
        if !retry_consts.is_empty() {
            w.mid("ERROR");
            w.open("IF ERRNO = e_skc_retry THEN");
            w.open("TEST n_retry_edge");
            for (edge, ti, c) in &retry_consts {
                let t = &inst.transitions[*ti];
                w.mid_fmt(format_args!("CASE {edge}:"));
                let from = inst.states.get(t.from).map_or("", |s| s.name.as_str());
                let to = inst.states.get(t.to).map_or("", |s| s.name.as_str());
                w.comment_fmt(format_args!("retry {} -> {}, at most {} times", comment_text(from), comment_text(to), t.max.unwrap_or(0)));
                w.open_fmt(format_args!("IF n_retry{{{edge}}} < {c} THEN"));
                w.line_fmt(format_args!("n_retry{{{edge}}} := n_retry{{{edge}}} + 1;"));
                w.line_parts(&["n_state := ", Digits::new(t.to as u64 + 1).as_str(), ";"]);
                w.line("ResetRetryCount;");
                w.line("RETRY;");
                w.close("ENDIF");
            }
            w.close("ENDTEST");
            w.line("n_result := c_res_retries;");
            w.line("RETURN;");
            w.close("ENDIF");
            w.line("RAISE;");
        }
        w.close("ENDPROC");
        w.end();
        w.blank();

        // Net PROC: the states.
        let budget = net_budget(inst);
        w.begin(origin);
        w.comment_fmt(format_args!("motion net of {}: {} states", comment_text(&label), inst.states.len()));
        w.open_fmt(format_args!("PROC {net_proc}()"));
        self.searched = false;
        w.open_fmt(format_args!("FOR n_step FROM 1 TO {budget} DO"));
        w.open("TEST n_state");
        for (si, state) in inst.states.iter().enumerate() {
            w.begin(Origin {
                arm: Some(arm_t.clone()),
                task: Some(task_t.clone()),
                action: Some(acts_t.get(state.action).or(acts_t.first()).cloned().unwrap_or_else(|| Text::from(""))),
                skill: Some(label_t.clone()),
                state: Some(Text::from(state.name.as_str())),
            });
            w.mid_parts(&["CASE ", Digits::new(si as u64 + 1).as_str(), ":"]);
            self.state_block(w, &ctx, si, state, &retry_consts);
            w.end();
        }
        w.mid("DEFAULT:");
        w.line("n_result := c_res_stuck;");
        w.close("ENDTEST");
        w.line("IF n_result <> 0 RETURN;");
        w.close("ENDFOR");
        w.line("n_result := c_res_budget;");
        if self.searched {
            w.mid("ERROR");
            w.comment("a search that reached its end point without the force flag");
            w.line("IF ERRNO = ERR_WHLSEARCH TRYNEXT;");
            w.line("RAISE;");
        }
        w.close("ENDPROC");
        w.end();
        w.blank();
    }

    fn state_block(&mut self, w: &mut Writer, ctx: &InstCtx, si: usize, state: &State, retry_consts: &[(usize, usize, String)]) {
        let inst = ctx.inst;
        let (sep, command) = match state.command {
            Some(c) => (" ", c.name()),
            None => ("", ""),
        };
        let marks = match (state.interrupt, state.unproductive) {
            (true, true) => ", interrupt, unproductive",
            (true, false) => ", interrupt",
            (false, true) => ", unproductive",
            _ => "",
        };
        w.comment_parts(&["state ", &comment_text(&state.name), " (", state.kind.name(), sep, command, marks, ")"]);
        w.comment_parts(&["action ", &comment_text(action_ref(inst, state))]);
        let exits = sorted_exits(inst, si);
        match state.kind {
            StateKind::Goal => {
                if goal_is_failure(inst, si) {
                    w.line("n_result := c_res_failure;");
                } else {
                    w.line("n_result := c_res_success;");
                }
                return;
            }
            StateKind::Motion | StateKind::Tool => self.command(w, ctx, state, &exits),
            _ => {}
        }
        // Values the guards read.
        let dims = exits.iter().flat_map(|(_, t)| t.conditions.iter()).fold(crate::dims::DimSet::EMPTY, |a, c| a.union(c.dims()));
        if dims.iter().any(|d| d.is_pose()) {
            w.line_parts(&["p_cur := CRobT(\\Tool:=", &ctx.names.tool, " \\WObj:=", &ctx.wobj, ");"]);
        }
        let fc_block = self.opts.target == Target::ForceControl
            && state.kind == StateKind::Motion
            && (force_band(inst, &exits).is_some()
                || state.control.as_ref().is_some_and(|c| c.modes[6..].iter().any(|m| *m == ControlMode::Force)));
        if self.opts.target == Target::ForceControl && dims.iter().any(is_force_dim) && !fc_block {
            w.line_fmt(format_args!("fv_cur := FCGetForce(\\Tool:={} \\WObj:={} \\ContactForce);", ctx.names.tool, ctx.wobj));
        }
        let fallback = match (state.kind, state.command) {
            (StateKind::Initial, _) => "n_result := c_res_precondition;",
            (StateKind::Motion, Some(Command::IdleState)) => "WaitTime c_cycle;",
            _ => "n_result := c_res_stuck;",
        };
        // Branches are written as their guards are made (names and constants are allocated
        // in exit order, as the module's declarations list them): an unconditional first exit
        // is its body alone, otherwise IF / ELSEIF / ELSE with the fallback when no exit is
        // unconditional.
        let mut guard = std::mem::take(&mut self.guard_buf);
        let mut opened = false;
        let mut closed_by_else = false;
        for (ti, t) in &exits {
            guard.clear();
            let conditional = self.guard(ctx, *ti, t, &mut guard);
            match (conditional, opened) {
                (false, false) => {}
                (true, false) => w.open_parts(&["IF ", &guard, " THEN"]),
                (true, true) => w.mid_parts(&["ELSEIF ", &guard, " THEN"]),
                (false, true) => {
                    w.mid("ELSE");
                    closed_by_else = true;
                }
            }
            opened |= conditional;
            let to = inst.states.get(t.to).map_or("", |s| s.name.as_str());
            w.comment_parts(&["-> ", &comment_text(to), " (", kind_name(t.kind), ")"]);
            if let Some((edge, _, _)) = retry_consts.iter().find(|(_, rti, _)| rti == ti) {
                w.line_fmt(format_args!("n_retry_edge := {edge};"));
                w.line("RAISE e_skc_retry;");
            } else {
                w.line_parts(&["n_state := ", Digits::new(t.to as u64 + 1).as_str(), ";"]);
            }
            if !conditional {
                break;
            }
        }
        self.guard_buf = guard;
        if exits.is_empty() {
            w.line(fallback);
        } else if opened {
            if !closed_by_else {
                w.mid("ELSE");
                w.line(fallback);
            }
            w.close("ENDIF");
        }
    }

    /// Writes the RAPID condition of a transition into `out`; false (nothing written) when
    /// it always fires once its state's command is done (primitive, tool finished, motion
    /// finished).
    fn guard(&mut self, ctx: &InstCtx, ti: usize, t: &Transition, out: &mut String) -> bool {
        if t.event != Event::Condition {
            return false;
        }
        let mut any = false;
        for (ci, c) in t.conditions.iter().enumerate() {
            let n = c.thresholds.len();
            if n == 0 {
                continue;
            }
            if any {
                out.push_str(" AND ");
            }
            any = true;
            let joiner = if c.quantifier == Quantifier::Any { " OR " } else { " AND " };
            if n > 1 {
                out.push('(');
            }
            // Each transition is guarded once (in its source state), and the instance key
            // is unique in the module, so a threshold's constant names are asked for once
            // when the condition compares each dimension once.
            let once = c.dims().len() == n;
            for (k, th) in c.thresholds.iter().enumerate() {
                if k > 0 {
                    out.push_str(joiner);
                }
                self.comparison(ctx, ti, ci, c.op, th, once, out);
            }
            if n > 1 {
                out.push(')');
            }
        }
        if !any {
            out.push_str("TRUE");
        }
        true
    }

    /// One threshold comparison, its constants declared. `once`: the constants' keys cannot
    /// come again, so their names need no entry in the namer's key table (most of a large
    /// module's names are these).
    #[allow(clippy::too_many_arguments)]
    fn comparison(&mut self, ctx: &InstCtx, ti: usize, ci: usize, op: Op, th: &super::model::Threshold, once: bool, out: &mut String) {
        let d = th.dim;
        self.tag_buf.clear();
        self.tag_buf.push('t');
        self.tag_buf.push_str(Digits::new(ti as u64).as_str());
        self.tag_buf.push('c');
        self.tag_buf.push_str(Digits::new(ci as u64).as_str());
        let tag = self.tag_buf.as_str();
        let [k0, k1, k2] = &*ctx.key;
        let name = if once { self.namer.fresh_name_with("c_", &ctx.pre, &[tag, d.name()]) } else { self.namer.name_ref("c_", &[k0, k1, k2, tag, d.name()]) };
        // Orientation angles compare on their difference wrapped to half a turn, as the
        // interpreter does: 179 and -179 degrees are 2 degrees apart, not 358.
        let angle = is_angle_dim(d);
        let value = if angle { wrap_degrees(th.value) } else { th.value };
        self.decls.line_parts(&["CONST num ", name, " := ", NumText::new(value).as_str(), ";"]);
        if angle {
            self.uses_angles = true;
            let abs = matches!(op, Op::Eq | Op::Ne);
            out.push_str(if abs { "Abs(f_skc_angdiff(" } else { "f_skc_angdiff(" });
            Self::current(self.opts.target, ctx, d, out);
            out.push_str(", ");
            out.push_str(name);
            out.push(')');
            if abs {
                let parts: [&str; 6] = [k0, k1, k2, tag, d.name(), "tol"];
                let tol = if once { self.namer.fresh_name_with("c_", &ctx.pre, &[tag, d.name(), "tol"]) } else { self.namer.name_ref("c_", &parts) };
                self.decls.line_parts(&["CONST num ", tol, " := ", NumText::new(th.tolerance).as_str(), ";"]);
                out.push_str(if op == Op::Eq { ") <= " } else { ") > " });
                out.push_str(tol);
            } else {
                out.push(' ');
                out.push_str(op.symbol());
                out.push_str(" 0");
            }
            return;
        }
        match op {
            Op::Eq | Op::Ne => {
                out.push_str("Abs(");
                Self::current(self.opts.target, ctx, d, out);
                out.push_str(" - ");
                out.push_str(name);
                let parts: [&str; 6] = [k0, k1, k2, tag, d.name(), "tol"];
                let tol = if once { self.namer.fresh_name_with("c_", &ctx.pre, &[tag, d.name(), "tol"]) } else { self.namer.name_ref("c_", &parts) };
                self.decls.line_parts(&["CONST num ", tol, " := ", NumText::new(th.tolerance).as_str(), ";"]);
                out.push_str(if op == Op::Eq { ") <= " } else { ") > " });
                out.push_str(tol);
            }
            op => {
                Self::current(self.opts.target, ctx, d, out);
                out.push(' ');
                out.push_str(op.symbol());
                out.push(' ');
                out.push_str(name);
            }
        }
    }

    fn current(target: Target, ctx: &InstCtx, d: Dim, out: &mut String) {
        let i = d.index();
        match i {
            0 => out.push_str("p_cur.trans.x"),
            1 => out.push_str("p_cur.trans.y"),
            2 => out.push_str("p_cur.trans.z"),
            3 => out.push_str("EulerZYX(\\X, p_cur.rot)"),
            4 => out.push_str("EulerZYX(\\Y, p_cur.rot)"),
            5 => out.push_str("EulerZYX(\\Z, p_cur.rot)"),
            _ => match target {
                Target::Robotware => {
                    out.push_str(&ctx.names.force);
                    out.push('{');
                    out.push_str(Digits::new((i - 5) as u64).as_str());
                    out.push('}');
                }
                Target::ForceControl => out.push_str(force_control::FIELDS.get(i - 6).copied().unwrap_or("0")),
            },
        }
    }

    // ------------------------------------------------------------------ commands

    fn unsupported(&mut self, ctx: &InstCtx, state: &State, what: String) {
        self.errors.push(RapidError::UnsupportedCommand {
            skill: ctx.label.clone(),
            state: state.name.clone(),
            action: action_of(ctx.inst, state),
            target: self.opts.target.name(),
            what,
            location: ctx.inst.span,
        });
    }

    fn command(&mut self, w: &mut Writer, ctx: &InstCtx, state: &State, exits: &[(usize, &Transition)]) {
        let Some(cmd) = state.command else {
            if state.kind == StateKind::Tool {
                self.unsupported(ctx, state, "a tool state without a gripper command".into());
            }
            return;
        };
        if state.kind == StateKind::Tool && !cmd.is_tool() {
            self.unsupported(ctx, state, format!("{} in a tool state", cmd.name()));
            return;
        }
        let band = force_band(ctx.inst, exits);
        let force_modes = state.control.as_ref().is_some_and(|c| c.modes[6..].iter().any(|m| *m == ControlMode::Force));
        let tool = ctx.names.tool.as_str();
        let wobj = ctx.wobj.as_str();
        let speed = ctx.speed.as_str();
        if ctx.coordinated && self.opts.target == Target::ForceControl && (band.is_some() || force_modes) {
            // The Force Control manual: FC cannot be activated in MultiMove coordinated mode.
            self.unsupported(ctx, state, format!("{} under force control inside coordinated motion", cmd.name()));
            return;
        }
        let id = if ctx.coordinated && !cmd.is_tool() && cmd != Command::IdleState {
            // Every arm of the segment publishes the ID of the move it is about to make, so
            // that an arm that has finished can match the others' remaining moves.
            w.line("n_move_id := n_move_id + 1;");
            w.line_parts(&["n_skc_moves{", Digits::new(ctx.arm_number as u64).as_str(), "} := n_move_id;"]);
            " \\ID:=n_move_id"
        } else {
            ""
        };
        match cmd {
            Command::OpenGripper | Command::CloseGripper => {
                let open = cmd == Command::OpenGripper;
                match &self.opts.gripper {
                    Gripper::SmartGripper => w.line(if open { "g_GripOut;" } else { "g_GripIn;" }),
                    Gripper::Signals { open: o, close: c, seconds } => {
                        let (on, off) = if open { (o, c) } else { (c, o) };
                        w.line_fmt(format_args!("SetDO {off}, 0;"));
                        w.line_fmt(format_args!("SetDO {on}, 1;"));
                        w.line_fmt(format_args!("WaitTime {};", num(*seconds)));
                    }
                }
            }
            Command::IdleState => w.line("WaitTime c_cycle;"),
            Command::HomeMotion => {
                if band.is_some() {
                    self.unsupported(ctx, state, "a home motion that ends on a force condition".into());
                }
                w.line_parts(&["MoveL ", &ctx.names.home, id, ", ", speed, ", fine, ", tool, " \\WObj:=wobj0;"]);
            }
            Command::LinearMotion | Command::OffsetMotion | Command::ToolOffsetMotion | Command::CollisionOffsetMotion | Command::ForceMotion => {
                let Some(ctl) = &state.control else {
                    self.unsupported(ctx, state, format!("{} without control values", cmd.name()));
                    return;
                };
                let Some(node) = ctx.inst.nodes.get(ctl.node) else { return };
                let sv = node.side(ctl.side);
                let other = node.side(match ctl.side {
                    Side::Initial => Side::Final,
                    Side::Final => Side::Initial,
                });
                if self.opts.target == Target::ForceControl && (band.is_some() || force_modes) {
                    let fc = force_control::FcMotion {
                        tool: &tool,
                        load: &ctx.names.load,
                        wobj: &wobj,
                        speed: ctx.inst.speed,
                        setpoint: sv,
                        other,
                        modes: &ctl.modes,
                        band: band.unwrap_or(([f64::NEG_INFINITY; 6], [f64::INFINITY; 6])),
                    };
                    match force_control::motion(w, &fc) {
                        Ok(()) => {}
                        Err(what) => self.unsupported(ctx, state, what),
                    }
                    return;
                }
                let mut band = band;
                let to = if force_modes {
                    // Position-controlled arms push instead: a search along each force-mode
                    // axis, in the direction of its setpoint, for at most `push_distance`,
                    // stopped when the force reaches the setpoint (or an exit's threshold).
                    let (lo, hi) = band.get_or_insert(([f64::NEG_INFINITY; 6], [f64::INFINITY; 6]));
                    let mut d = delta(sv, other, &ctl.modes);
                    for k in 0..6 {
                        if ctl.modes[6 + k] != ControlMode::Force {
                            continue;
                        }
                        let f = sv.value[6 + k];
                        if k >= 3 || f == 0.0 {
                            let what = if k >= 3 { "a torque setpoint" } else { "a zero force setpoint (no direction to push in)" };
                            self.unsupported(ctx, state, format!("{} with {what}", cmd.name()));
                            return;
                        }
                        d[k] += f.signum() * self.opts.push_distance;
                        if f < 0.0 {
                            lo[k] = lo[k].max(f);
                        } else {
                            hi[k] = hi[k].min(f);
                        }
                    }
                    if d[3..].iter().any(|v| v.abs() > 1e-9) {
                        self.unsupported(ctx, state, format!("{} with a rotation", cmd.name()));
                        return;
                    }
                    w.line_parts(&["p_cur := CRobT(\\Tool:=", tool, " \\WObj:=", wobj, ");"]);
                    offs(&d)
                } else {
                    match cmd {
                    Command::LinearMotion | Command::ForceMotion => {
                        let p = self.namer.name("p_", &[&ctx.key[0], &ctx.key[1], &ctx.key[2], &state.name]);
                        let (rx, ry, rz) = (sv.value[3], sv.value[4], sv.value[5]);
                        let orient = self
                            .orients
                            .entry([rx.to_bits(), ry.to_bits(), rz.to_bits()])
                            .or_insert_with(|| format::orient(format::quaternion(&format::euler_zyx(rx, ry, rz))));
                        let target = format::Robtarget { pos: [sv.value[0], sv.value[1], sv.value[2]], orient, conf: ctx.arm.conf, arm_angle: ctx.arm.arm_angle };
                        self.decls.line_with(|out| {
                            out.push_str("CONST robtarget ");
                            out.push_str(&p);
                            out.push_str(" := ");
                            target.push_to(out);
                            out.push(';');
                        });
                        p
                    }
                    Command::OffsetMotion | Command::CollisionOffsetMotion => {
                        let d = delta(sv, other, &ctl.modes);
                        if d[3..].iter().any(|v| v.abs() > 1e-9) {
                            self.unsupported(ctx, state, format!("{} with a rotation (Offs only translates)", cmd.name()));
                        }
                        w.line_parts(&["p_cur := CRobT(\\Tool:=", tool, " \\WObj:=", wobj, ");"]);
                        offs(&d)
                    }
                    _ => {
                        // Tool frame: rotate the task-frame offset into the tool orientation of
                        // the side the motion starts from.
                        let d = delta(sv, other, &ctl.modes);
                        let r = format::euler_zyx(other.value[3], other.value[4], other.value[5]);
                        let t: Vec<f64> = (0..3).map(|c| (0..3).map(|k| r[k][c] * d[k]).sum()).collect();
                        let mut rel = format!("RelTool(p_cur, {}, {}, {}", num(t[0]), num(t[1]), num(t[2]));
                        for (k, axis) in ["Rx", "Ry", "Rz"].iter().enumerate() {
                            if d[3 + k].abs() > 1e-9 {
                                rel.push_str(&format!(" \\{axis}:={}", num(d[3 + k])));
                            }
                        }
                        rel.push(')');
                        w.line_parts(&["p_cur := CRobT(\\Tool:=", tool, " \\WObj:=", wobj, ");"]);
                        rel
                    }
                    }
                };
                match band {
                    Some((lo, hi)) if self.opts.target == Target::Robotware => {
                        let n = ctx.names;
                        let lo_c = self.cname(&ctx.key, &[&state.name, "lo"]);
                        let hi_c = self.cname(&ctx.key, &[&state.name, "hi"]);
                        for (c, v) in [(&lo_c, &lo), (&hi_c, &hi)] {
                            self.decls.line_with(|out| {
                                out.push_str("CONST num ");
                                out.push_str(c);
                                out.push_str("{6} := [");
                                push_band_list(out, v);
                                out.push_str("];");
                            });
                        }
                        w.line_parts(&[&n.lo, " := ", &lo_c, ";"]);
                        w.line_parts(&[&n.hi, " := ", &hi_c, ";"]);
                        w.line_parts(&[&n.frame, " := ", &ctx.frame_const, ";"]);
                        w.line_parts(&[&n.flag, " := FALSE;"]);
                        w.line_parts(&[&n.armed, " := TRUE;"]);
                        self.searched = true;
                        w.line_parts(&["SearchL \\Stop, ", &n.flag, ", p_hit, ", &to, id, ", ", speed, ", ", tool, " \\WObj:=", wobj, ";"]);
                        w.line_parts(&[&n.armed, " := FALSE;"]);
                    }
                    _ => w.line_parts(&["MoveL ", &to, id, ", ", speed, ", fine, ", tool, " \\WObj:=", wobj, ";"]),
                }
            }
        }
    }
}

/// `texts` joined, copied into the result on all threads: the copy of a module of tens of
/// MB is mostly page faults of the fresh buffer, which then happen in parallel too.
fn concat_parallel(texts: &[String]) -> String {
    let total: usize = texts.iter().map(String::len).sum();
    let mut buf = vec![0u8; total];
    let mut dsts: Vec<&mut [u8]> = Vec::with_capacity(texts.len());
    let mut rest: &mut [u8] = &mut buf;
    for t in texts {
        // The lengths add up to the buffer's, so every split is in range.
        let Some((d, r)) = std::mem::take(&mut rest).split_at_mut_checked(t.len()) else { break };
        dsts.push(d);
        rest = r;
    }
    dsts.into_par_iter().zip(texts.par_iter()).for_each(|(d, t)| d.copy_from_slice(t.as_bytes()));
    // Joined UTF-8 texts are UTF-8, so the check (a fast pass over ASCII) cannot fail.
    String::from_utf8(buf).unwrap_or_else(|_| texts.concat())
}

/// The arms of sync point `i` when they are not all the program's arms.
fn sync_subset(prog: &RapidProgram, i: usize) -> Option<Vec<usize>> {
    let s = prog.syncs.get(i)?;
    let mut arms = s.arms.clone();
    arms.sort_unstable();
    arms.dedup();
    (!arms.is_empty() && arms.len() < prog.arms.len()).then_some(arms)
}

/// Exits of state `si` in evaluation order: by priority (none last), conditioned before
/// unconditioned, then as declared.
fn sorted_exits(inst: &SkillInstance, si: usize) -> Vec<(usize, &Transition)> {
    let mut v: Vec<(usize, &Transition)> = inst.transitions.iter().enumerate().filter(|(_, t)| t.from == si).collect();
    v.sort_by_key(|(i, t)| (t.priority.unwrap_or(u32::MAX), t.event != Event::Condition, *i));
    v
}

fn kind_name(k: TransitionKind) -> &'static str {
    match k {
        TransitionKind::Precondition => "precondition",
        TransitionKind::Interrupt => "interruption",
        TransitionKind::Retry => "retry",
        TransitionKind::Completion => "completion",
        TransitionKind::Quality => "quality",
        TransitionKind::Failure => "failure exit",
        TransitionKind::Plain => "transition",
    }
}


/// The band the wrench must leave for a force-terminated motion: per wrench dim (Fx..Tz)
/// the tightest lower and upper threshold of every exit that compares it with `<`, `<=`,
/// `>`, `>=`. `None` when no exit has such a threshold. The band only stops the motion;
/// the exits' own guards then decide which transition fires.
pub fn force_band(_inst: &SkillInstance, exits: &[(usize, &Transition)]) -> Option<([f64; 6], [f64; 6])> {
    let mut lo = [f64::NEG_INFINITY; 6];
    let mut hi = [f64::INFINITY; 6];
    let mut any = false;
    for (_, t) in exits.iter().filter(|(_, t)| t.event == Event::Condition) {
        for c in &t.conditions {
            for th in c.thresholds.iter().filter(|th| is_force_dim(th.dim)) {
                let k = th.dim.index() - 6;
                match c.op {
                    Op::Gt | Op::Ge => hi[k] = hi[k].min(th.value),
                    Op::Lt | Op::Le => lo[k] = lo[k].max(th.value),
                    Op::Eq | Op::Ne => continue,
                }
                any = true;
            }
        }
    }
    any.then_some((lo, hi))
}

/// The six band limits joined by `,` (an open side as `9E+09` or `-9E+09`).
fn push_band_list(out: &mut String, v: &[f64; 6]) {
    for (k, x) in v.iter().enumerate() {
        if k > 0 {
            out.push(',');
        }
        if x.is_finite() {
            out.push_str(NumText::new(*x).as_str());
        } else {
            out.push_str(if *x > 0.0 { "9E+09" } else { "-9E+09" });
        }
    }
}

/// `Offs(p_cur, dx, dy, dz)` of a translation.
fn offs(d: &[f64; 6]) -> String {
    let mut s = String::with_capacity(48);
    s.push_str("Offs(p_cur, ");
    s.push_str(NumText::new(d[0]).as_str());
    s.push_str(", ");
    s.push_str(NumText::new(d[1]).as_str());
    s.push_str(", ");
    s.push_str(NumText::new(d[2]).as_str());
    s.push(')');
    s
}

/// Setpoint minus the other side on position-controlled pose dims, zero elsewhere.
fn delta(sv: &super::model::StateVec, other: &super::model::StateVec, modes: &[ControlMode; NDIMS]) -> [f64; 6] {
    let mut d = [0.0; 6];
    for (i, slot) in d.iter_mut().enumerate() {
        if modes[i] == ControlMode::Position {
            *slot = sv.value[i] - other.value[i];
        }
    }
    d
}

/// Steps a net may take: every state once per pass, idle states polling, one pass per retry.
fn net_budget(inst: &SkillInstance) -> usize {
    let idle = inst.states.iter().filter(|s| s.command == Some(Command::IdleState)).count();
    let retries: usize = inst.transitions.iter().filter(|t| t.kind == TransitionKind::Retry).map(|t| t.max.unwrap_or(0) as usize).sum();
    (inst.states.len() + idle * IDLE_POLLS + 1).saturating_mul(retries + 1).min(1_000_000)
}

/// A goal reached from a failure state is a failure goal (the checker makes sure no goal is
/// reached through both).
fn goal_is_failure(inst: &SkillInstance, goal: usize) -> bool {
    let mut seen = vec![false; inst.states.len()];
    let mut stack = vec![goal];
    while let Some(s) = stack.pop() {
        if s >= seen.len() || seen[s] {
            continue;
        }
        seen[s] = true;
        if inst.states[s].kind == StateKind::Failure {
            return true;
        }
        if inst.states[s].kind == StateKind::Success {
            continue;
        }
        stack.extend(inst.transitions.iter().filter(|t| t.to == s).map(|t| t.from));
    }
    false
}

/// True when some transition of some skill compares a force or torque.
pub fn program_uses_force(prog: &RapidProgram) -> bool {
    prog.arms.iter().any(|a| arm_uses_force(a))
}

/// True when a transition of one of the arm's skills compares a force or torque.
pub fn arm_uses_force(arm: &ArmProgram) -> bool {
    arm.steps.iter().any(|s| match s {
        Step::Skill(i) => skill_uses_force(i),
        Step::Sync(_) => false,
    })
}

/// True when a transition of the skill compares a force or torque.
pub fn skill_uses_force(inst: &SkillInstance) -> bool {
    inst.transitions.iter().flat_map(|t| &t.conditions).any(|c| c.thresholds.iter().any(|t| is_force_dim(t.dim)))
}

/// True for the three orientation dimensions (Z-Y-X Euler angles, degrees).
fn is_angle_dim(d: Dim) -> bool {
    (3..6).contains(&d.index())
}

/// `a` in degrees wrapped to [-180, 180], the range `EulerZYX` returns, so that one
/// correction in `f_skc_angdiff` brings any difference back to half a turn.
pub(super) fn wrap_degrees(a: f64) -> f64 {
    if (-180.0..=180.0).contains(&a) || !a.is_finite() {
        return a;
    }
    let w = a.rem_euclid(360.0);
    if w > 180.0 { w - 360.0 } else { w }
}

/// `f_skc_angdiff a b`: `a - b` in degrees wrapped to (-180, 180] (one correction suffices:
/// both arguments are within [-180, 180]); -180 is kept, as in the interpreter.
fn angdiff_func(w: &mut Writer) {
    w.comment("Difference of two angles in degrees, wrapped to half a turn");
    w.open("FUNC num f_skc_angdiff(num n_a, num n_b)");
    w.line("VAR num n_d;");
    w.line("n_d := n_a - n_b;");
    w.open("IF n_d > 180 THEN");
    w.line("n_d := n_d - 360;");
    w.mid("ELSEIF n_d < -180 THEN");
    w.line("n_d := n_d + 360;");
    w.close("ENDIF");
    w.line("RETURN n_d;");
    w.close("ENDFUNC");
    w.blank();
}

/// True when some sync point starts coordinated motion.
pub fn uses_coordination(prog: &RapidProgram) -> bool {
    prog.syncs.iter().any(|s| s.coordination == Coordination::Start)
}

/// `r_skc_pad me`: before `SyncMoveOff`, an arm that has made all the moves of its part of a
/// coordinated segment makes a standstill move for every move ID another arm of the segment
/// is still to make (in synchronized mode every arm must execute the same move IDs, and the
/// nets decide at run time how many moves they make). Returns when every other arm has
/// ended its part and none is ahead; bounded by `c_pad_budget` rounds.
fn pad_proc(w: &mut Writer, n_arms: usize) {
    w.comment("Matches the other arms' remaining coordinated moves with standstill moves");
    w.open("PROC r_skc_pad(num n_arm)");
    w.line("VAR num n_other;");
    w.line("VAR bool b_others_ended;");
    w.line("b_skc_ended{n_arm} := TRUE;");
    w.open("FOR n_pad FROM 1 TO c_pad_budget DO");
    w.line("n_other := 0;");
    w.line("b_others_ended := TRUE;");
    w.open_fmt(format_args!("FOR n_k FROM 1 TO {n_arms} DO"));
    w.open("IF n_k <> n_arm THEN");
    w.line("IF n_skc_moves{n_k} > n_other n_other := n_skc_moves{n_k};");
    w.line("IF NOT b_skc_ended{n_k} b_others_ended := FALSE;");
    w.close("ENDIF");
    w.close("ENDFOR");
    w.open("IF n_other > n_move_id THEN");
    w.line("n_move_id := n_move_id + 1;");
    w.line("n_skc_moves{n_arm} := n_move_id;");
    w.line("p_cur := CRobT(\\Tool:=tool0 \\WObj:=wobj0);");
    w.line("MoveL p_cur \\ID:=n_move_id, v_skc_pad, fine, tool0 \\WObj:=wobj0;");
    w.mid("ELSEIF b_others_ended THEN");
    w.line("RETURN;");
    w.mid("ELSE");
    w.line("WaitTime c_cycle;");
    w.close("ENDIF");
    w.close("ENDFOR");
    w.close("ENDPROC");
    w.blank();
}
