//! The scheduler: loads each task's modules, then runs every task once per controller
//! cycle in a fixed order (motion tasks, then background tasks), each until it waits, and
//! steps the controller. The order and the seeded controller make a run reproducible.
//! A run ends when every motion task has ended; background tasks, which loop for ever,
//! end with it. A deadlock (every motion task waiting at a rendezvous without timeout), a
//! statement budget per cycle and a budget of controller time keep a run from hanging.

use std::cell::RefCell;
use std::collections::{BTreeSet, HashMap};
use std::future::Future;
use std::pin::Pin;
use std::rc::Rc;
use std::task::{Context, Poll, Waker};

use nalgebra::Isometry3;

use super::ast::{self, Pos};
use super::code::{LoadError, Program};
use super::error::{Place, VmError, Waiting};
use super::exec::{Fault, Flow, Task};
use super::load::{self, Environment, PersTable};
use super::value::Value;
use super::world::{SignalKind, UnitState, Wake, World};

/// A task of the system: its name, modules and the arm it drives.
#[derive(Debug, Clone)]
pub struct TaskSpec {
    /// Task name (`T_ROB_R`).
    pub name: String,
    /// Indices into the module list of [`run`].
    pub modules: Vec<usize>,
    /// The mechanical unit a motion task drives; None for a background task.
    pub unit: Option<String>,
}

/// An arm as the module sees it.
#[derive(Debug, Clone)]
pub struct UnitSpec {
    /// Mechanical unit name (`ROB_R`), as the controller names it.
    pub name: String,
    /// The physical tool's frame on the flange: the controller's samples are this TCP.
    pub tool: Isometry3<f64>,
    /// The arm angle of a 7-axis arm, for robtargets read back.
    pub arm_angle: Option<f64>,
}

/// An I/O signal of the system.
#[derive(Debug, Clone)]
pub struct SignalSpec {
    /// The signal name.
    pub name: String,
    /// What it reads or drives (units by name).
    pub kind: SignalUse,
}

/// What a signal is bound to.
#[derive(Debug, Clone, PartialEq)]
pub enum SignalUse {
    /// Axis 0-5 (Fx..Tz) of an arm's F/T sensor, base frame.
    Force(String, usize),
    /// Opens (true) or closes the arm's gripper when set to 1.
    Gripper(String, bool),
    /// A plain digital signal.
    Digital,
}

/// A run's set-up.
#[derive(Debug, Clone)]
pub struct Setup {
    /// The tasks, motion tasks first.
    pub tasks: Vec<TaskSpec>,
    /// The arms.
    pub units: Vec<UnitSpec>,
    /// The I/O signals.
    pub signals: Vec<SignalSpec>,
    /// Budget of controller time, s.
    pub max_time: f64,
    /// Routines whose returns are recorded (any case).
    pub watch: Vec<String>,
    /// Task data whose values are recorded with each watched return and at the end.
    pub watch_vars: Vec<String>,
    /// Record every motion task's sample and position in every cycle.
    pub trace: bool,
}

/// One motion task in one cycle, for the trace.
#[derive(Debug, Clone, PartialEq)]
pub struct Traced {
    /// Controller time, s.
    pub time: f64,
    /// The task's index in [`Setup::tasks`].
    pub task: usize,
    /// The routine running (name as written), or None before the first statement.
    pub routine: Option<String>,
    /// The module of that routine.
    pub module: String,
    /// The line of the statement running.
    pub line: u32,
    /// The arm's sample in the base frame.
    pub sample: crate::controller::Sample,
}

/// A watched routine's return.
#[derive(Debug, Clone, PartialEq)]
pub struct Returned {
    /// The task.
    pub task: String,
    /// The routine, as written.
    pub routine: String,
    /// Controller time at the call, s.
    pub start: f64,
    /// Controller time at the return, s.
    pub time: f64,
    /// The watched variables (None where the task has no such data).
    pub vars: Vec<Option<Value>>,
}

/// How a task ended.
#[derive(Debug, Clone, PartialEq)]
pub struct TaskEnd {
    /// The task.
    pub name: String,
    /// True when its main routine returned, false for EXIT or Stop.
    pub returned: bool,
    /// Controller time at the end, s (None for a background task stopped with the run).
    pub time: Option<f64>,
    /// The watched variables at the end.
    pub vars: Vec<Option<Value>>,
}

/// What a run did.
#[derive(Debug, Clone, Default)]
pub struct Outcome {
    /// Watched returns in order.
    pub returns: Vec<Returned>,
    /// How each task ended.
    pub tasks: Vec<TaskEnd>,
    /// FlexPendant messages.
    pub messages: Vec<super::world::TpMessage>,
    /// Controller time at the end, s.
    pub time: f64,
    /// Controller cycles run.
    pub cycles: u64,
    /// The error that stopped the run, if one did.
    pub error: Option<VmError>,
    /// Per cycle and motion task, when [`Setup::trace`] asked for it.
    pub trace: Vec<Traced>,
}

type TaskFut<'a> = Pin<Box<dyn Future<Output = (Task<'a>, Result<Flow, Fault>)> + 'a>>;

/// A load error as a diagnostic.
pub fn load_error(e: LoadError, modules: &[&ast::Module], task: &str) -> VmError {
    let place = |m: u32, pos: Pos| Place { module: modules.get(m as usize).map(|x| x.name.text.clone()).unwrap_or_default(), pos, routine: None, task: Some(task.to_string()), span: Default::default(), origin: None };
    match e {
        LoadError::Unknown(i, m) => VmError::UnknownName { name: i.text.clone(), at: place(m, i.pos), location: Default::default() },
        LoadError::Unsupported(what, pos, m) => VmError::Unsupported { what, at: place(m, pos), location: Default::default() },
        LoadError::Semantic(message, hint, pos, m) => VmError::Semantic { message, hint, at: place(m, pos), location: Default::default() },
    }
}

/// Runs `modules` as `setup` says on `ctl`. Load errors come back as `Err`; a run-time
/// error ends the run and is in [`Outcome::error`], with what happened before it.
pub fn run(setup: &Setup, modules: &[ast::Module], ctl: &mut dyn super::world::Port) -> Result<Outcome, VmError> {
    let units: Vec<crate::controller::UnitId> = setup
        .units
        .iter()
        .map(|u| ctl.unit(&u.name).ok_or_else(|| VmError::Setup { message: format!("the controller has no mechanical unit `{}`", u.name), hint: "name the arms of the cell".into() }))
        .collect::<Result<_, _>>()?;
    let mut env = Environment::default();
    for (i, u) in setup.units.iter().enumerate() {
        env.units.insert(u.name.to_ascii_lowercase(), units[i].0 as u64);
    }
    let unit_by_name = |n: &str| setup.units.iter().position(|u| u.name.eq_ignore_ascii_case(n)).map(|i| units[i]);
    let mut signals = Vec::new();
    for (h, s) in setup.signals.iter().enumerate() {
        env.signals.insert(s.name.to_ascii_lowercase(), h as u64);
        let kind = match &s.kind {
            SignalUse::Force(u, a) => SignalKind::Force(unit_by_name(u).ok_or_else(|| VmError::Setup { message: format!("signal `{}` names unit `{u}`", s.name), hint: "name an arm of the cell".into() })?, *a),
            SignalUse::Gripper(u, o) => SignalKind::Gripper(unit_by_name(u).ok_or_else(|| VmError::Setup { message: format!("signal `{}` names unit `{u}`", s.name), hint: "name an arm of the cell".into() })?, *o),
            SignalUse::Digital => SignalKind::Digital,
        };
        signals.push((s.name.clone(), kind));
    }
    let mut pers = PersTable::default();
    let mut programs: HashMap<Vec<usize>, Rc<Program>> = HashMap::new();
    let mut progs = Vec::new();
    for t in &setup.tasks {
        if t.modules.iter().any(|m| *m >= modules.len()) || t.modules.is_empty() {
            return Err(VmError::Setup { message: format!("task `{}` has no module to run", t.name), hint: "give every task its modules".into() });
        }
        let prog = match programs.get(&t.modules) {
            // The same modules in another task: the same program, whose persistents are in
            // the shared table already (they are shared by name).
            Some(p) => p.clone(),
            None => {
                let ms: Vec<&ast::Module> = t.modules.iter().map(|m| &modules[*m]).collect();
                let p = Rc::new(load::load(&ms, &env, &mut pers).map_err(|e| load_error(e, &ms, &t.name))?);
                programs.insert(t.modules.clone(), p.clone());
                p
            }
        };
        if prog.routine("main").is_none() {
            return Err(VmError::Setup { message: format!("task `{}` has no PROC main", t.name), hint: "a task starts at its main routine".into() });
        }
        progs.push(prog);
    }
    let world = World {
        ctl,
        pers: Vec::new(),
        units: setup
            .units
            .iter()
            .enumerate()
            .map(|(i, u)| UnitState {
                id: units[i],
                task: setup.tasks.iter().position(|t| t.unit.as_deref().is_some_and(|n| n.eq_ignore_ascii_case(&u.name))),
                tool: u.tool,
                arm_angle: u.arm_angle,
                command: None,
                finished: Default::default(),
                tool_done: BTreeSet::new(),
                frame: Isometry3::identity(),
                spindle: Default::default(),
                wrench: Default::default(),
            })
            .collect(),
        tasks: setup.tasks.iter().map(|t| t.name.clone()).collect(),
        test_signals: Default::default(),
        signals,
        outputs: Default::default(),
        clocks: Default::default(),
        booked: Vec::new(),
        messages: Vec::new(),
        rendezvous: Default::default(),
        waits: vec![None; setup.tasks.len()],
        wake: vec![Wake::EveryCycle; setup.tasks.len()],
        sync_group: vec![None; setup.tasks.len()],
        cycle: 0,
        pers_set: BTreeSet::new(),
        returns: Vec::new(),
    };
    let world = Rc::new(RefCell::new(world));
    let mut outcome = Outcome::default();
    // Initial values: persistents once for the system, task data per task.
    let mut tasks = Vec::new();
    for (i, t) in setup.tasks.iter().enumerate() {
        let prog = progs[i].clone();
        let mut task = Task {
            name: t.name.clone(),
            index: i,
            prog: prog.clone(),
            data: prog.task_data.iter().map(|d| d.template.clone()).collect(),
            errno: 0,
            retries: 0,
            statements: 0,
            world: world.clone(),
            at: (0, Pos::default()),
            origin: (0, Pos::default()),
            message: String::new(),
            fc: Default::default(),
            watched: Rc::new(prog.routines.iter().map(|r| setup.watch.iter().any(|w| w.eq_ignore_ascii_case(&r.name))).collect()),
            watch_slots: Rc::new(setup.watch_vars.iter().map(|v| prog.task_index.get(&v.to_ascii_lowercase()).copied()).collect()),
            stmt_cycle: 0,
            here: Rc::new(std::cell::Cell::new((u32::MAX, 0))),
        };
        task.init_data(&mut pers).map_err(|e| *e)?;
        tasks.push(task);
    }
    world.borrow_mut().pers = pers.decls.iter().map(|d| d.template.clone()).collect();
    for t in tasks.iter_mut() {
        t.init_pers(&pers).map_err(|e| *e)?;
    }
    let motion: Vec<bool> = setup.tasks.iter().map(|t| t.unit.is_some()).collect();
    let heres: Vec<Rc<std::cell::Cell<(u32, u32)>>> = tasks.iter().map(|t| t.here.clone()).collect();
    let task_units: Vec<Option<crate::controller::UnitId>> =
        setup.tasks.iter().map(|t| t.unit.as_deref().and_then(|n| setup.units.iter().position(|u| u.name.eq_ignore_ascii_case(n))).map(|i| units[i])).collect();
    let mut futs: Vec<Option<TaskFut>> = tasks
        .into_iter()
        .map(|mut t| {
            let main = t.prog.routine("main").expect("checked above");
            let f: TaskFut = Box::pin(async move {
                let r = t.run_entry(main).await;
                (t, r)
            });
            Some(f)
        })
        .collect();
    let mut ends: Vec<Option<TaskEnd>> = vec![None; futs.len()];
    let mut cx = Context::from_waker(Waker::noop());
    let mut stuck_cycles = 0;
    loop {
        for (i, slot) in futs.iter_mut().enumerate() {
            let Some(fut) = slot.as_mut() else { continue };
            {
                let mut w = world.borrow_mut();
                if !w.due(i, super::instr::EPS_T) {
                    continue;
                }
                w.wake[i] = Wake::EveryCycle;
            }
            if let Poll::Ready((task, res)) = fut.as_mut().poll(&mut cx) {
                *slot = None;
                let time = world.borrow().time();
                let vars = task.watch_slots.iter().map(|s| s.map(|s| task.data[s as usize].clone())).collect();
                match res {
                    Ok(flow) => ends[i] = Some(TaskEnd { name: task.name.clone(), returned: flow != Flow::Exit, time: Some(time), vars }),
                    Err(Fault::Fatal(e)) => {
                        ends[i] = Some(TaskEnd { name: task.name.clone(), returned: false, time: Some(time), vars });
                        outcome.error = Some(*e);
                    }
                    Err(_) => unreachable!("run_entry turns every RAPID error into a fatal one"),
                }
            }
        }
        let done = futs.iter().enumerate().all(|(i, f)| f.is_none() || !motion[i]);
        if done || outcome.error.is_some() {
            break;
        }
        // every motion task at a rendezvous without timeout, twice in a row: a deadlock
        let w = world.borrow();
        let all_stuck = futs.iter().enumerate().filter(|(i, f)| f.is_some() && motion[*i]).all(|(i, _)| w.waits[i].as_ref().is_some_and(|x| x.rendezvous && !x.timeout));
        drop(w);
        stuck_cycles = if all_stuck { stuck_cycles + 1 } else { 0 };
        if stuck_cycles >= 2 {
            outcome.error = Some(VmError::Deadlock { waiting: waiting(&world, &futs, &progs, &setup.tasks, true, &motion), location: Default::default() });
            break;
        }
        if world.borrow().time() >= setup.max_time {
            outcome.error = Some(VmError::TimeBudget { seconds: setup.max_time, waiting: waiting(&world, &futs, &progs, &setup.tasks, false, &motion), location: Default::default() });
            break;
        }
        let stepped = world.borrow_mut().ctl.step();
        if let Err(e) = stepped {
            outcome.error = Some(VmError::Controller { message: e.to_string(), at: Place::default(), location: Default::default() });
            break;
        }
        world.borrow_mut().drain_events();
        world.borrow_mut().cycle += 1;
        outcome.cycles += 1;
        if setup.trace {
            let w = world.borrow();
            for (i, f) in futs.iter().enumerate() {
                let (Some(_), Some(unit)) = (f, task_units[i]) else { continue };
                let Some(sample) = w.ctl.sample(unit) else { continue };
                let (r, line) = heres[i].get();
                let routine = progs[i].routines.get(r as usize);
                let module = routine.and_then(|x| progs[i].modules.get(x.module as usize)).cloned().unwrap_or_default();
                outcome.trace.push(Traced { time: w.time(), task: i, routine: routine.map(|x| x.name.clone()), module, line, sample });
            }
        }
    }
    // tasks still running (background loops) end with the run
    for (i, slot) in futs.iter_mut().enumerate() {
        if let Some(f) = slot.take() {
            drop(f);
            ends[i] = Some(TaskEnd { name: setup.tasks[i].name.clone(), returned: false, time: None, vars: vec![None; setup.watch_vars.len()] });
        }
    }
    outcome.tasks = ends.into_iter().flatten().collect();
    let w = world.borrow();
    outcome.messages = w.messages.clone();
    outcome.returns = w.returns.clone();
    outcome.time = w.time();
    Ok(outcome)
}

fn waiting(world: &Rc<RefCell<World>>, futs: &[Option<TaskFut>], progs: &[Rc<Program>], tasks: &[TaskSpec], motion_only: bool, motion: &[bool]) -> Vec<Waiting> {
    let w = world.borrow();
    futs.iter()
        .enumerate()
        .filter(|(i, f)| f.is_some() && (!motion_only || motion[*i]))
        .map(|(i, _)| {
            let info = w.waits[i].clone();
            let (what, pos, routine) = match info {
                Some(x) => (x.what.into_owned(), x.pos, x.routine),
                None => ("running".into(), Pos::default(), 0),
            };
            let r = progs[i].routines.get(routine as usize);
            let module = r.and_then(|r| progs[i].modules.get(r.module as usize)).cloned().unwrap_or_default();
            Waiting { task: tasks[i].name.clone(), at: Place { module, pos, routine: r.map(|r| r.name.clone()), task: Some(tasks[i].name.clone()), span: Default::default(), origin: None }, what }
        })
        .collect()
}
