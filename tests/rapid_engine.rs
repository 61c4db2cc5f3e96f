//! The two engines agree: the example plan run by the skill interpreter and, emitted as
//! RAPID, by the reference interpreter, on the same simulator (seed, scene, faults), with
//! the F/T sensor (the module's analog-input force path). Per step they must report the
//! same skill, arm, result, goal state and retries used; the times may differ by the
//! cycles a RAPID statement sequence takes (a state check per cycle in the interpreter,
//! straight-line code between moves in the module), so they are not compared.
//!
//! And the reference interpreter is no rubber stamp: editing the emitted module (a
//! threshold, a RETRY, a WaitSyncTask) changes what it reports.

use skillc::cell::Cell;
use skillc::interp::{self, Recorder, RunOptions, SkillResult};
use skillc::program::Program;
use skillc::rapid::adapt::Setup as RapidSetup;
use skillc::rapid::vm::engine::{self, EngineReport, ForceWiring, ModuleText};
use skillc::rapid::Target;
use skillc::sim::{Fault, Scene, SimConfig, Simulator};

const PLAN: &str = include_str!("../examples/plc_io_module/plan.xml");
const SCENE: &str = include_str!("../examples/plc_io_module/scene.toml");

fn program() -> Program {
    let lib = skillc::library::Library::with_stdlib().compile();
    let templates: Vec<_> = lib.skills.iter().filter_map(|s| s.template.clone()).collect();
    let plan = skillc::plan::read(PLAN).expect("plan");
    skillc::link::link(&plan, &Cell::default_dual_arm(), &templates, &Default::default()).program.expect("links")
}

fn sim(program: &Program, seed: u64, faults: &[Fault], start_offset: Option<[f64; 3]>) -> Simulator {
    let scene = Scene::parse(SCENE).expect("scene");
    let mut config = SimConfig { arms: interp::sim_arms(program), ..SimConfig::default() }.with_scene(&scene);
    config.seed = seed;
    config.faults = faults.to_vec();
    if let Some(d) = start_offset {
        for a in &mut config.arms {
            for k in 0..3 {
                a.start[k] += d[k];
            }
        }
    }
    Simulator::new(config, &scene).expect("simulator")
}

/// What both engines must agree on, per step.
#[derive(Debug, Clone, PartialEq)]
struct Step {
    skill: String,
    arm: u32,
    result: SkillResult,
    goal: Option<String>,
    retries: u32,
}

fn steps(skills: &[interp::SkillReport]) -> Vec<Step> {
    skills
        .iter()
        .map(|s| Step { skill: format!("{}{}{}", s.template, if s.inserted { " *" } else { " " }, s.number), arm: s.arm_number, result: s.result, goal: s.goal.clone(), retries: s.retries })
        .collect()
}

fn interp_steps(program: &Program, seed: u64, faults: &[Fault], start: Option<[f64; 3]>) -> Vec<Step> {
    let mut s = sim(program, seed, faults, start);
    let rep = interp::run(program, &mut s, &RunOptions::default(), &mut Recorder::default()).expect("runs");
    steps(&rep.skills)
}

fn rapid_run(program: &Program, seed: u64, faults: &[Fault], start: Option<[f64; 3]>, edit: Option<&dyn Fn(&str) -> String>) -> EngineReport {
    let mut s = sim(program, seed, faults, start);
    let prepared = engine::prepare(program, &Cell::default_dual_arm(), &RapidSetup::default(), Target::Robotware, ForceWiring::Sensor, &s).expect("emits");
    let mut modules: Vec<ModuleText> = prepared.modules();
    if let Some(f) = edit {
        modules[0].text = f(&modules[0].text);
    }
    engine::run(&prepared.input(program, modules, 600.0), &mut s).expect("loads")
}

fn rapid_steps(program: &Program, seed: u64, faults: &[Fault], start: Option<[f64; 3]>) -> Vec<Step> {
    let rep = rapid_run(program, seed, faults, start, None);
    assert!(rep.errors.is_empty(), "seed {seed}, faults {faults:?}: {:?}", rep.errors);
    steps(&rep.report.skills)
}

fn agree(name: &str, faults: &[Fault], start: Option<[f64; 3]>) {
    let program = program();
    for seed in 1..=5 {
        let a = interp_steps(&program, seed, faults, start);
        let b = rapid_steps(&program, seed, faults, start);
        assert_eq!(a.len(), b.len());
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x, y, "{name}, seed {seed}: the engines disagree (interp left, rapid right)");
        }
    }
}

#[test]
fn nominal() {
    agree("nominal", &[], None);
}

#[test]
fn missing_part() {
    agree("missing_part:PCB3", &[Fault::MissingPart { part: "PCB3".into() }], None);
}

#[test]
fn tilted_part() {
    agree("tilted_part:PCB2:-12", &[Fault::TiltedPart { part: "PCB2".into(), tilt: [-12.0, 0.0] }], None);
}

#[test]
fn stiff_latch() {
    agree("stiff_latch x3", &[Fault::StiffLatch { latch: "LGC latch left".into(), factor: 3.0 }], None);
    agree("stiff_latch x30", &[Fault::StiffLatch { latch: "LGC latch left".into(), factor: 30.0 }], None);
}

#[test]
fn noise_spikes() {
    agree("noise_spikes:5:3", &[Fault::NoiseSpikes { unit: None, rate: 5.0, magnitude: 3.0 }], None);
}

#[test]
fn dropout() {
    agree("sensor_dropout:20:0.5", &[Fault::SensorDropout { unit: None, from: 20.0, duration: 0.5 }], None);
}

#[test]
fn latency() {
    // Link latency is between a PC and the controller; the module runs on the controller,
    // so the rapid engine's run has none and must still agree with the delayed interpreter.
    let program = program();
    for seed in 1..=5 {
        let scene = Scene::parse(SCENE).expect("scene");
        let mut config = SimConfig { arms: interp::sim_arms(&program), ..SimConfig::default() }.with_scene(&scene);
        config.seed = seed;
        config.latency = config.latency_cycles(0.025);
        let mut delayed = Simulator::new(config, &scene).expect("simulator");
        let rep = interp::run(&program, &mut delayed, &RunOptions::default(), &mut Recorder::default()).expect("runs");
        assert_eq!(steps(&rep.skills), rapid_steps(&program, seed, &[], None), "latency 25 ms, seed {seed}");
    }
}

#[test]
fn start_away_from_home() {
    agree("start 40 mm off home", &[], Some([0.0, 20.0, 40.0]));
}

fn result_of(rep: &EngineReport, template: &str, number: u32) -> SkillResult {
    rep.report.skills.iter().find(|s| s.template == template && s.number == number && !s.inserted).map(|s| s.result).expect("the step")
}

#[test]
fn editing_the_module_changes_the_outcome() {
    let program = program();
    let tilted = [Fault::TiltedPart { part: "PCB2".into(), tilt: [-12.0, 0.0] }];
    let base = rapid_run(&program, 1, &tilted, None, None);
    let retries = base.report.skills.iter().find(|s| s.template == "Insert" && s.number == 2).map(|s| s.retries).expect("Insert 2");
    assert!(retries > 0, "the tilted part takes retries");
    // Without the RETRY, the first interruption of Insert 2 ends the skill.
    let no_retry = rapid_run(&program, 1, &tilted, None, Some(&|t: &str| t.replacen("          RETRY;\n", "          RETURN;\n", 2)));
    let r = no_retry.report.skills.iter().find(|s| s.template == "Insert" && s.number == 2).expect("Insert 2");
    assert_eq!(r.result, SkillResult::Error, "without RETRY the net stops at its first retry");
    // The retry is counted when the net takes its retry transition, before the RETRY that
    // is now a RETURN: one, where the unedited module takes three.
    assert_eq!(r.retries, 1, "{} retries without RETRY, {retries} with", r.retries);
    assert!(r.retries < retries);
    // A completion threshold of 5 N on Insert 1 (it completes at 0.8 N): the search never stops on it.
    let nominal = rapid_run(&program, 1, &[], None, None);
    assert_eq!(result_of(&nominal, "Insert", 1), SkillResult::Success);
    let high = rapid_run(&program, 1, &[], None, Some(&|t: &str| t.replace("c_Insert_1_ROB_R_descend_hi{6} := [1,0.8,1,", "c_Insert_1_ROB_R_descend_hi{6} := [9,5,9,")));
    assert_ne!(result_of(&high, "Insert", 1), SkillResult::Success, "a changed threshold changes the outcome");
    // Without the first WaitSyncTask of ROB_R, the right arm starts Insert PCB1 before the
    // housing is placed, and the left arm waits at a sync point the right arm never reaches.
    let no_sync = rapid_run(&program, 1, &[], None, Some(&|t: &str| {
        let i = t.find("    WaitSyncTask s_sync_1,").expect("the first sync");
        let j = i + t[i..].find('\n').expect("line end") + 1;
        format!("{}{}", &t[..i], &t[j..])
    }));
    assert!(no_sync.report.outcome != nominal.report.outcome || !no_sync.errors.is_empty(), "dropping a WaitSyncTask changes the run: {:?}", no_sync.report.outcome);
}
