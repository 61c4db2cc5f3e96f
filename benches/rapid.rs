//! RAPID emission speed: the dual-arm example program, a 10,000-action program, and the
//! streamed emission (`rapid::emit_to`, what `skillc emit-rapid` runs) of a plan of 10,000
//! sibling Insert actions, linked against the standard library, into a sink.
//!
//! With `SKILLC_RAPID_CPU=N` set, the bench instead emits each plan of
//! `SKILLC_RAPID_CPU_SIZES` (default `1000,10000`) actions N times and prints the on-CPU
//! time per emission from `/proc/thread-self/schedstat`: on a machine shared with other
//! work, wall-clock medians move with the load, on-CPU time much less. That is the calling
//! thread's time: where the skill PROCs are written on the rayon pool (programs of 64
//! skills and more), it is the sequential part alone; `perf stat -e task-clock` gives all.

use criterion::{criterion_group, criterion_main, Criterion};

#[path = "../tests/rapid_common/fixtures.rs"]
mod fixtures;
#[path = "../tests/rapid_common/plans.rs"]
mod plans;

use skillc::rapid::model::{Coordination, RapidProgram, Step, SyncPoint};
use skillc::rapid::{emit_program, Options};

/// `n` actions split over two arms: Insert and Transfer alternating, a sync point every
/// ten skills.
fn large(n: usize) -> RapidProgram {
    let mut p = fixtures::dual_arm();
    p.syncs.clear();
    for a in &mut p.arms {
        a.steps.clear();
    }
    for i in 0..n {
        let arm = i % 2;
        let x = 300.0 + (i % 50) as f64;
        let inst = if i % 4 < 2 {
            fixtures::insert(&format!("task {}", i / 10), &format!("action {i}"), i / 2 + 1, fixtures::pose(x, 0.0, 150.0), fixtures::pose(x, 0.0, 100.0), 3)
        } else {
            fixtures::transfer(&format!("task {}", i / 10), &format!("action {i}"), i / 2 + 1, fixtures::pose(x, -50.0, 200.0), fixtures::pose(x, 0.0, 150.0))
        };
        p.arms[arm].steps.push(Step::Skill(inst));
        if i % 10 == 9 {
            let k = p.syncs.len();
            p.syncs.push(SyncPoint { label: format!("after {i}"), coordination: Coordination::None, arms: vec![] });
            p.arms[0].steps.push(Step::Sync(k));
            p.arms[1].steps.push(Step::Sync(k));
        }
    }
    p
}

/// (on-CPU ns, waiting-for-CPU ns) of this thread so far, where the kernel reports them.
fn schedstat() -> Option<(u64, u64)> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let mut it = s.split_whitespace().map(|v| v.parse::<u64>().ok());
    Some((it.next()??, it.next()??))
}

/// The `SKILLC_RAPID_CPU` mode: on-CPU time per emission, no criterion run.
fn cpu_times(runs: usize) {
    let sizes = std::env::var("SKILLC_RAPID_CPU_SIZES").unwrap_or_else(|_| "1000,10000".into());
    for n in sizes.split(',').filter_map(|v| v.trim().parse::<usize>().ok()) {
        let p = large(n);
        let opts = Options { force: fixtures::estimated(&p), ..Options::default() };
        let bytes = emit_program(&p, &opts).map(|e| e.main.text.len()).unwrap_or(0);
        let (Some((cpu0, wait0)), t0) = (schedstat(), std::time::Instant::now()) else {
            eprintln!("no /proc/thread-self/schedstat");
            return;
        };
        for _ in 0..runs {
            criterion::black_box(emit_program(&p, &opts).map(|e| e.main.text.len()).unwrap_or(0));
        }
        let wall = t0.elapsed().as_secs_f64() * 1e3 / runs as f64;
        let (cpu1, wait1) = schedstat().unwrap_or((cpu0, wait0));
        let per = |a: u64, b: u64| (b - a) as f64 / 1e6 / runs as f64;
        println!(
            "rapid_emit_large/{n}_actions: {:.1} ms on-CPU per emission, {:.1} ms wall, {:.1} ms waiting for a CPU ({runs} runs, main module {bytes} bytes)",
            per(cpu0, cpu1),
            wall,
            per(wait0, wait1)
        );
    }
}

/// The sibling plan linked and adapted for the emitter, as `skillc emit-rapid` does.
fn sibling_program(n: usize) -> RapidProgram {
    let plan = skillc::plan::read(&plans::sibling_inserts(n)).expect("the sibling plan reads");
    let compiled = skillc::library::Library::with_stdlib().compile();
    let templates: Vec<_> = compiled.skills.iter().filter_map(|s| s.template.clone()).collect();
    let cell = skillc::cell::Cell::default_dual_arm();
    let linked = skillc::link::link(&plan, &cell, &templates, &skillc::link::LinkOptions::default());
    let program = linked.program.expect("the sibling plan links");
    skillc::rapid::adapt::from_program(&program, &cell, &skillc::rapid::adapt::Setup::default())
}

fn bench(c: &mut Criterion) {
    if let Some(runs) = std::env::var("SKILLC_RAPID_CPU").ok().and_then(|v| v.parse::<usize>().ok()) {
        cpu_times(runs.max(1));
        return;
    }
    let small = fixtures::dual_arm();
    let opts = Options { force: fixtures::estimated(&small), ..Options::default() };
    c.bench_function("rapid_emit_dual_arm_example", |b| b.iter(|| emit_program(&small, &opts).map(|e| e.main.text.len())));
    let big = large(10_000);
    let opts = Options { force: fixtures::estimated(&big), ..Options::default() };
    let mut g = c.benchmark_group("rapid_emit_large");
    g.sample_size(10);
    g.bench_function("10000_actions", |b| b.iter(|| emit_program(&big, &opts).map(|e| e.main.text.len())));
    let mid = large(1_000);
    let opts = Options { force: fixtures::estimated(&mid), ..Options::default() };
    g.bench_function("1000_actions", |b| b.iter(|| emit_program(&mid, &opts).map(|e| e.main.text.len())));
    g.finish();
    // `cargo test --all-targets` runs benches once in debug; the big plan is for `cargo bench`.
    let n = if std::env::args().any(|a| a == "--bench") { 10_000 } else { 100 };
    let streamed = sibling_program(n);
    let opts = Options { force: fixtures::estimated(&streamed), ..Options::default() };
    let mut g = c.benchmark_group("rapid_emit_streamed");
    g.sample_size(10);
    g.bench_function(format!("{n}_sibling_inserts"), |b| b.iter(|| skillc::rapid::emit_to(&streamed, &opts, &mut std::io::sink()).map(|s| s.bytes).ok()));
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
