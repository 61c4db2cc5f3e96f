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

mod declare;
mod motion;
mod names;
mod parallel;
mod sequence;
mod skill;
mod spill;
pub(in crate::rapid) mod turn;
mod spiral;
mod validate;

pub use motion::{arm_uses_force, force_band, program_uses_force, skill_uses_force};
pub use names::ArmNames;
pub use sequence::uses_coordination;
#[cfg(test)]
pub(super) use skill::wrap_degrees;
use sequence::{end_procs, pad_proc, sync_subset};
use skill::angdiff_func;
use names::Names;
use parallel::InstPre;
use spill::Spill;

/// Result codes a skill leaves in `n_result` (and an arm in `n_skc_outcome`).
pub const RESULTS: &[(&str, i32, &str)] = &[
    ("c_res_success", 1, "reached a success goal"),
    ("c_res_failure", 2, "reached a failure goal"),
    ("c_res_retries", 3, "a retry bound was reached"),
    ("c_res_stuck", 4, "no transition could fire"),
    ("c_res_budget", 5, "the step budget ran out"),
    ("c_res_precondition", 6, "the precondition did not hold"),
    ("c_res_sync", 7, "the other arm did not arrive at a sync point"),
    ("c_res_stopped", 8, "another arm ended the run (this arm stopped between skills or at a sync point)"),
    ("c_res_force", 9, "the background force task did not re-arm the force flag in time"),
];

/// Idle polls allowed per idle-state visit (with the default 4 ms cycle, 10 s).
const IDLE_POLLS: usize = 2500;

/// Fixed names the emitter writes itself.
const FIXED: &[&str] = &[
    "n_state", "n_result", "n_retry_edge", "n_retry", "n_step", "n_move_id", "p_cur", "p_hit",
    "fv_cur", "e_skc_retry", "n_skc_outcome", "s_skc_failed", "t_skc_arms", "c_cycle",
    "c_sync_timeout", "c_fc_timeout", "n_skc_moves", "b_skc_ended", "c_pad_budget", "v_skc_pad",
    "r_skc_pad", "n_pad", "n_k", "n_arm", "n_other", "b_others_ended", "f_skc_angdiff", "n_a",
    "n_b", "n_d", "v_skc_start", "c_rearm_timeout", "b_skc_late", "b_skc_req", "b_skc_stop",
    "c_sync_poll", "c_sync_polls", "n_skc_polls", "s_skc_start", "s_skc_end", "r_skc_note",
    "r_skc_end", "n_code", "s_skill", "p_skc_from", "p_skc_goal", "n_skc_k", "c_skc_feed_gain",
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
    /// The state being written ended its motion with a SearchL on the force flag.
    search_now: bool,
    /// The instance being written turns rz with its tool's spindle (`turn::uses_spindle`).
    spindle: bool,
    /// The stepped spindle motion's variables are declared.
    spin_steps_declared: bool,
    /// The net being written has a spiral pass that ends on the FCCondWaitWhile timeout
    /// (so its ERROR handler catches ERR_FC_CONDTIMEOUT).
    fc_timeout: bool,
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
    let p = pieces(prog, opts, schedule, None)?;
    let mut texts = Vec::with_capacity(p.main.len());
    for piece in p.main {
        match piece {
            Piece::Text(t) => texts.push(t),
            // Nothing spills without a spill file, which only `emit_to` gives.
            Piece::Spilled(_) => {}
        }
    }
    let text = parallel::concat_parallel(&texts);
    drop(texts);
    Ok(Emitted { main: Module { name: opts.module.clone(), text }, background: p.background, map: p.map, warnings: p.warnings })
}

/// Why [`emit_to`] wrote nothing, or stopped.
#[derive(Debug)]
pub enum EmitToError {
    /// The program cannot be emitted; nothing was written.
    Rapid(Vec<RapidError>),
    /// Writing the motion module failed.
    Io(std::io::Error),
}

/// What [`emit_to`] gives back besides the motion module it wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct Streamed {
    /// Name of the motion module.
    pub name: String,
    /// Bytes of the motion module written.
    pub bytes: usize,
    /// The background force module, when the program needs one.
    pub background: Option<Module>,
    /// The source map of both modules.
    pub map: SourceMap,
    /// Warnings about the modules (a motion module past the controller's program memory).
    pub warnings: Vec<RapidError>,
}

/// Emits the motion module into `out`, piece by piece as it was assembled (never joined into
/// one string), and returns the rest. A large module's skill PROCs wait in an anonymous
/// temporary file while the declarations before them are completed (docs/rapid.md), so its
/// text is never in memory as a whole. Errors are found before anything is written.
pub fn emit_to(prog: &RapidProgram, opts: &Options, out: &mut dyn std::io::Write) -> Result<Streamed, EmitToError> {
    // Only the parallel runs spill; a module written on one thread needs no file.
    let instances = prog.arms.iter().flat_map(|a| &a.steps).filter(|s| matches!(s, Step::Skill(_))).count();
    let mut spill = if parallel_for(Schedule::Auto, instances) { Some(Spill::new().map_err(EmitToError::Io)?) } else { None };
    let p = pieces(prog, opts, Schedule::Auto, spill.as_mut()).map_err(EmitToError::Rapid)?;
    let mut bytes = 0;
    for part in p.main {
        match part {
            Piece::Text(t) => {
                out.write_all(t.as_bytes()).map_err(EmitToError::Io)?;
                bytes += t.len();
                // Each piece is freed once written.
                drop(t);
            }
            Piece::Spilled(_) => {
                if let Some(s) = spill.take() {
                    bytes += usize::try_from(s.len()).unwrap_or(usize::MAX);
                    s.copy_to(out).map_err(EmitToError::Io)?;
                }
            }
        }
    }
    Ok(Streamed { name: opts.module.clone(), bytes, background: p.background, map: p.map, warnings: p.warnings })
}

/// One piece of the motion module's text.
pub(super) enum Piece {
    /// Text in memory.
    Text(String),
    /// The text of the spill file (this many bytes), which goes here.
    Spilled(u64),
}

impl Piece {
    fn len(&self) -> usize {
        match self {
            Piece::Text(t) => t.len(),
            Piece::Spilled(n) => usize::try_from(*n).unwrap_or(usize::MAX),
        }
    }
}

/// The emitted modules with the motion module's text in pieces, in module order.
pub(super) struct Pieces {
    main: Vec<Piece>,
    background: Option<Module>,
    map: SourceMap,
    warnings: Vec<RapidError>,
}

/// A motion module larger than the controller's program memory (`opts.program_memory`) as
/// a warning with its size.
fn memory_warning(main: &[Piece], opts: &Options, prog: &RapidProgram) -> Vec<RapidError> {
    let bytes: usize = main.iter().map(Piece::len).sum();
    if opts.program_memory == 0 || bytes <= opts.program_memory {
        return Vec::new();
    }
    let instances = prog.arms.iter().flat_map(|a| &a.steps).filter(|s| matches!(s, Step::Skill(_))).count();
    vec![RapidError::ProgramMemory { module: opts.module.clone(), bytes, limit: opts.program_memory, instances, location: first_span(prog) }]
}

fn pieces(prog: &RapidProgram, opts: &Options, schedule: Schedule, spill: Option<&mut Spill>) -> Result<Pieces, Vec<RapidError>> {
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
    let mut out = e.module(schedule, spill);
    if !e.errors.is_empty() {
        return Err(e.errors);
    }
    out.warnings = memory_warning(&out.main, opts, prog);
    Ok(out)
}

/// Whether `schedule` writes the PROCs of a program of `instances` skill instances in
/// parallel runs (on the current rayon pool).
fn parallel_for(schedule: Schedule, instances: usize) -> bool {
    match schedule {
        Schedule::Sequential => false,
        Schedule::Parallel => true,
        Schedule::Auto => instances >= PARALLEL_MIN && rayon::current_num_threads() > 1,
    }
}

/// One skill instance in module order: its arm's index, itself, and whether it runs inside
/// a coordinated segment.
type Item<'p> = (usize, &'p SkillInstance, bool);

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
            search_now: false,
            spindle: false,
            spin_steps_declared: false,
            fc_timeout: false,
            keys,
            tag_buf: String::new(),
            arm_texts: prog.arms.iter().map(|a| Text::from(a.name.as_str())).collect(),
        }
    }

    fn module(&mut self, schedule: Schedule, spill: Option<&mut Spill>) -> Pieces {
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
        let parallel = parallel_for(schedule, items.len());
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
        end_procs(&mut procs, prog.arms.len() > 1);
        if parallel {
            if let Some((chunks, spilled)) = self.parallel_skills(&items, &arm_names, spill) {
                return self.assemble(procs, chunks, spilled, &arm_names, needs_force);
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
        let (text, mut entries) = head.finish();
        let (proc_text, proc_regions) = procs.finish();
        let parts = vec![Piece::Text(text), Piece::Text(proc_text), Piece::Text("ENDMODULE\n".to_string())];
        entries.reserve(proc_regions.len());
        for mut r in proc_regions {
            r.start_line += head_lines;
            r.end_line += head_lines;
            entries.push(r);
        }
        self.finish_module(parts, entries, &arm_names, needs_force)
    }

    /// The background module and the source map around the motion module's text.
    fn finish_module(&self, main: Vec<Piece>, entries: Vec<MapEntry>, arm_names: &[ArmNames], needs_force: bool) -> Pieces {
        let mut map = SourceMap { entries };
        let background = if needs_force {
            let (m, regions) = background::module(self.prog, self.opts, arm_names);
            map.entries.extend(regions);
            Some(m)
        } else {
            None
        };
        Pieces { main, background, map, warnings: Vec::new() }
    }
}
