//! The skill PROCs written in parallel give the module, background module and source map
//! the sequential emitter gives, byte for byte, on one thread and on many: on the example
//! plan, the fixture plans, a large generated program, and one whose names collide (which
//! the parallel pass cannot name on its own).

#[path = "rapid_common/fixtures.rs"]
mod fixtures;
#[path = "rapid_common/plans.rs"]
mod plans;

use skillc::rapid::emit::{emit_scheduled, parallel_fallbacks, Schedule};
use skillc::rapid::model::{Coordination, RapidProgram, Step, SyncPoint};
use skillc::rapid::{Emitted, Options, Target};

/// `n` actions split over two arms: Insert and Transfer alternating, a sync point every
/// ten skills (the shape of the emission bench); with `coordinated`, every second sync point
/// starts or stops coordinated motion.
fn large(n: usize, coordinated: bool) -> RapidProgram {
    let mut p = fixtures::dual_arm();
    p.syncs.clear();
    for a in &mut p.arms {
        a.steps.clear();
    }
    for i in 0..n {
        let x = 300.0 + (i % 50) as f64;
        let inst = if i % 4 < 2 {
            fixtures::insert(&format!("task {}", i / 10), &format!("action {i}"), i / 2 + 1, fixtures::pose(x, 0.0, 150.0), fixtures::pose(x, 0.0, 100.0), 3)
        } else {
            fixtures::transfer(&format!("task {}", i / 10), &format!("action {i}"), i / 2 + 1, fixtures::pose(x, -50.0, 200.0), fixtures::pose(x, 0.0, 150.0))
        };
        p.arms[i % 2].steps.push(Step::Skill(inst));
        if i % 10 == 9 {
            let k = p.syncs.len();
            let coordination = match k % 3 {
                1 if coordinated => Coordination::Start,
                2 if coordinated => Coordination::Stop,
                _ => Coordination::None,
            };
            p.syncs.push(SyncPoint { label: format!("after {i}"), coordination, arms: vec![] });
            p.arms[0].steps.push(Step::Sync(k));
            p.arms[1].steps.push(Step::Sync(k));
        }
    }
    p
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool")
}

/// The sequential module, then the parallel one on one thread, on three and on the default
/// pool: all equal. Also gives how many of the parallel emissions fell back to one thread.
fn assert_same(name: &str, prog: &RapidProgram, opts: &Options) -> (Emitted, usize) {
    let seq = emit_scheduled(prog, opts, Schedule::Sequential).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    let mut fallbacks = 0;
    for threads in [1, 3] {
        let (par, fell) = pool(threads).install(|| {
            let before = parallel_fallbacks();
            let par = emit_scheduled(prog, opts, Schedule::Parallel);
            (par, parallel_fallbacks() - before)
        });
        let par = par.unwrap_or_else(|e| panic!("{name}: {e:?}"));
        fallbacks += fell;
        assert_eq!(par.main.text, seq.main.text, "{name}: main module, {threads} threads");
        assert_eq!(par.background, seq.background, "{name}: background module, {threads} threads");
        assert_eq!(par.map, seq.map, "{name}: source map, {threads} threads");
        // Streamed: a large module's PROCs go through the spill file on more than one
        // thread, and come out where the sequential module has them.
        let mut out = Vec::new();
        let streamed = pool(threads).install(|| skillc::rapid::emit_to(prog, opts, &mut out)).unwrap_or_else(|e| panic!("{name}: {e:?}"));
        assert!(out == seq.main.text.as_bytes(), "{name}: streamed main module, {threads} threads");
        assert_eq!(streamed.bytes, seq.main.text.len(), "{name}: streamed bytes, {threads} threads");
        assert_eq!(streamed.background, seq.background, "{name}: streamed background module, {threads} threads");
        assert_eq!(streamed.map, seq.map, "{name}: streamed source map, {threads} threads");
    }
    let before = parallel_fallbacks();
    let auto = emit_scheduled(prog, opts, Schedule::Parallel).unwrap_or_else(|e| panic!("{name}: {e:?}"));
    fallbacks += parallel_fallbacks() - before;
    assert_eq!(auto, seq, "{name}: default pool");
    assert_eq!(emit_scheduled(prog, opts, Schedule::Auto).ok().as_ref(), Some(&seq), "{name}: automatic schedule");
    (seq, fallbacks)
}

/// Every name the module declares, lowercased (RAPID ignores case).
fn assert_unique(name: &str, text: &str) {
    let decl = plans::declared(text);
    let mut seen = std::collections::HashSet::new();
    for d in &decl {
        assert!(seen.insert(d.to_ascii_lowercase()), "{name}: `{d}` declared twice");
    }
}

#[test]
fn example_plan_is_the_same_in_parallel() {
    for target in [Target::Robotware, Target::ForceControl] {
        for plan in ["examples/plc_io_module/plan.xml", "tests/fixtures/rapid/hostile_names.xml", "tests/fixtures/rapid/coordinated.xml"] {
            let prog = plans::program(plan);
            let opts = Options { target, force: plans::weights(), ..Options::default() };
            let (out, _) = assert_same(plan, &prog, &opts);
            assert!(out.main.text.lines().count() > 100, "{plan}");
        }
    }
}

#[test]
fn large_program_is_the_same_in_parallel() {
    for (target, indent, coordinated) in [(Target::Robotware, 2, true), (Target::ForceControl, 4, false)] {
        let prog = large(600, coordinated);
        let opts = Options { target, indent, force: fixtures::estimated(&prog), ..Options::default() };
        let (out, fallbacks) = assert_same("large", &prog, &opts);
        // The parallel path really ran: no emission fell back to one thread.
        assert_eq!(fallbacks, 0, "large: parallel emissions that fell back");
        assert_unique("large", &out.main.text);
        // Regions of the last skill's states point at its lines.
        let last = out.map.entries.iter().filter(|e| *e.module == *opts.module).last().expect("regions");
        let lines: Vec<&str> = out.main.text.lines().collect();
        assert!(last.end_line <= lines.len() && last.start_line <= last.end_line);
        assert!(lines[last.start_line - 1].trim_start().starts_with("CASE "), "{}", lines[last.start_line - 1]);
    }
}

#[test]
fn colliding_names_are_the_sequential_ones() {
    // Skill names that clean to the same identifier part: their constants' first names are
    // equal, so one of each pair needs a hashed name, decided in module order.
    let mut prog = large(200, false);
    for (k, step) in prog.arms.iter_mut().flat_map(|a| a.steps.iter_mut()).enumerate() {
        if let Step::Skill(inst) = step {
            inst.skill = if k % 2 == 0 { "Ins ert".into() } else { "Ins_ert".into() };
            inst.number = 1 + k / 4;
        }
    }
    let opts = Options { force: fixtures::estimated(&prog), ..Options::default() };
    let (out, fallbacks) = assert_same("colliding", &prog, &opts);
    // These names cannot be proven in parallel: every parallel emission fell back.
    assert_eq!(fallbacks, 3, "colliding: parallel emissions that fell back");
    assert_unique("colliding", &out.main.text);
}
