//! The example plan under both engines on the same simulator with the F/T sensor: the
//! skill interpreter, and the emitted RAPID in the reference interpreter (emission, parse,
//! load and run, as `skillc run --engine rapid` does after linking), and
//! `example_whole_process`: `skillc run` itself under each engine. Target: the RAPID engine
//! within 3x of the interpreter, whole process. Figures: BENCHMARKS.md, "RAPID reference
//! interpreter".
//!
//! `rapid_parse/example_module` parses the example's emitted motion module (the sensor
//! wiring, as `skillc run --engine rapid --force-source sensor` emits it) with the reference
//! interpreter's parser. With `SKILLC_PARSE_RUNS=N` set, the bench instead parses it N times
//! and exits, for counting instructions (`valgrind --tool=callgrind
//! --toggle-collect='skillc::rapid::vm::parse::parse_module*'`); figures: BENCHMARKS.md,
//! "RAPID parse".

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};

use skillc::cell::Cell;
use skillc::interp::{self, NoTrace, RunOptions, RunOutcome};
use skillc::program::Program;
use skillc::rapid::adapt::Setup as RapidSetup;
use skillc::rapid::vm::engine::{self, ForceWiring};
use skillc::rapid::vm::parse::parse_module;
use skillc::rapid::Target;
use skillc::sim::{Scene, SimConfig, Simulator};

#[path = "common/example.rs"]
mod common;
use common::example;

const SCENE: &str = include_str!("../examples/plc_io_module/scene.toml");

fn sim(p: &Program, scene: &Scene) -> Simulator {
    let config = SimConfig { arms: interp::sim_arms(p), ..SimConfig::default() }.with_scene(scene);
    Simulator::new(config, scene).expect("simulator")
}

fn run_interp(p: &Program, scene: &Scene) -> RunOutcome {
    let mut s = sim(p, scene);
    interp::run(p, &mut s, &RunOptions::default(), &mut NoTrace).expect("run").outcome
}

fn run_rapid(p: &Program, scene: &Scene, cell: &Cell) -> RunOutcome {
    let mut s = sim(p, scene);
    let prepared = engine::prepare(p, cell, &RapidSetup::default(), Target::Robotware, ForceWiring::Sensor, &s).expect("emits");
    let modules = prepared.modules();
    engine::run(&prepared.input(p, modules, 600.0), &mut s).expect("runs").report.outcome
}

fn engines(c: &mut Criterion) {
    let p = example();
    let scene = Scene::parse(SCENE).expect("scene");
    let cell = Cell::default_dual_arm();
    assert_eq!(run_interp(&p, &scene), run_rapid(&p, &scene, &cell), "both engines end the example alike");
    let mut g = c.benchmark_group("example_engines");
    g.sample_size(20);
    g.bench_function("interp_sensor", |b| b.iter(|| run_interp(black_box(&p), &scene)));
    g.bench_function("rapid_sensor", |b| b.iter(|| run_rapid(black_box(&p), &scene, &cell)));
    g.finish();
}

/// The target's own terms: `skillc run` of the example as a user runs it, whole process
/// (start-up, reading the library and the plan, linking, the run and its table), under
/// each engine.
fn whole_process(c: &mut Criterion) {
    let plan = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/plc_io_module/plan.xml");
    let run = |extra: &[&str]| {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_skillc")).args(["run", plan, "--force-source", "sensor"]).args(extra).output().expect("skillc runs");
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        String::from_utf8_lossy(&out.stdout).matches("success").count()
    };
    assert_eq!(run(&[]), run(&["--engine", "rapid"]), "both engines end as many steps in success");
    let mut g = c.benchmark_group("example_whole_process");
    g.sample_size(20);
    g.bench_function("interp_sensor", |b| b.iter(|| run(&[])));
    g.bench_function("rapid_sensor", |b| b.iter(|| run(&["--engine", "rapid"])));
    g.finish();
}

/// The example's motion module as the rapid engine emits it with the F/T sensor.
fn example_module() -> String {
    let p = example();
    let scene = Scene::parse(SCENE).expect("scene");
    let s = sim(&p, &scene);
    let prepared = engine::prepare(&p, &Cell::default_dual_arm(), &RapidSetup::default(), Target::Robotware, ForceWiring::Sensor, &s).expect("emits");
    prepared.emitted.main.text
}

fn parse(c: &mut Criterion) {
    let text = example_module();
    if let Some(runs) = std::env::var("SKILLC_PARSE_RUNS").ok().and_then(|v| v.parse::<usize>().ok()) {
        for _ in 0..runs {
            black_box(parse_module(black_box(&text)).expect("the example module parses"));
        }
        eprintln!("parsed the {} byte module {runs} times", text.len());
        std::process::exit(0);
    }
    let mut g = c.benchmark_group("rapid_parse");
    g.bench_function("example_module", |b| b.iter(|| parse_module(black_box(&text)).expect("the example module parses")));
    g.finish();
}

criterion_group!(benches, parse, engines, whole_process);
criterion_main!(benches);
