//! Execution speed (issue 4): one supervision step (desired state, tolerance tube,
//! transition evaluation) of the Insert and Transfer nets; the whole example plan on the
//! simulator (target: at least 1000x faster than real time on one core), in free joints with
//! the ideal F/T sensor and as `skillc run` does it by default (the built-in cell's joint
//! models, forces estimated from the motor torques); and runs of 10, 20 and 40
//! back-and-forth transfers, to show the cost is linear in simulated time.
//! Figures: BENCHMARKS.md, section "Execution".

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};

use skillc::interp::{self, supervise::StepInput, CompiledPart, NoTrace, RunOptions};
use skillc::program::{ArmProgram, ParametrizedSkill, Program, SkillRef};
use skillc::controller::{Controller, UnitId};
use skillc::sim::estimated::{nominal_calibration, EstimatedForce};
use skillc::sim::{Scene, SimConfig, Simulator};

#[path = "common/example.rs"]
mod common;
use common::example;

const SCENE: &str = include_str!("../examples/plc_io_module/scene.toml");

fn find<'p>(p: &'p Program, template: &str, number: u32) -> &'p ParametrizedSkill {
    p.arms.iter().flat_map(|a| &a.skills).find(|s| s.template == template && s.number == number && !s.inserted).expect("skill in the example")
}

fn step(c: &mut Criterion) {
    let p = example();
    let mut g = c.benchmark_group("supervision_step");
    // Insert, state `descend`, half way down: no transition fires (the worst case: every
    // guard is evaluated), tolerance check on z and F.
    let insert = &find(&p, "Insert", 1).parts[0];
    let cp = CompiledPart::new(insert);
    let descend = insert.net.states.iter().position(|s| s.name == "descend").expect("descend");
    let mut cur = insert.trajectory[0].initial.value;
    cur[2] -= 25.0;
    cur[7] = 0.05;
    let input = StepInput { wrench_valid: true, tool_finished: false, motion_finished: false };
    let retries = vec![0u32; insert.net.transitions.len()];
    g.bench_function("insert_descend", |b| b.iter(|| cp.step(black_box(descend), black_box(&cur), black_box(input), black_box(&retries))));
    // The same state at the contact peak: T12 evaluated and fails, T1C fires.
    let mut peak = cur;
    peak[7] = 0.85;
    g.bench_function("insert_descend_contact", |b| b.iter(|| cp.step(black_box(descend), black_box(&peak), black_box(input), black_box(&retries))));
    // Transfer, state `move`: six pose dimensions interpolated and checked.
    let transfer = &find(&p, "Transfer", 1).parts[0];
    let ct = CompiledPart::new(transfer);
    let mv = transfer.net.states.iter().position(|s| s.name == "move").expect("move");
    let mut mid = transfer.trajectory[0].initial.value;
    for k in 0..6 {
        mid[k] = 0.5 * (transfer.trajectory[0].initial.value[k] + transfer.trajectory[0].final_.value[k]);
    }
    let r2 = vec![0u32; transfer.net.transitions.len()];
    g.bench_function("transfer_move", |b| b.iter(|| ct.step(black_box(mv), black_box(&mid), black_box(input), black_box(&r2))));
    g.finish();
}

fn simulate(p: &Program, scene: &Scene) -> f64 {
    let config = SimConfig { arms: interp::sim_arms(p), ..SimConfig::default() }.with_scene(scene);
    let mut sim = Simulator::new(config, scene).expect("simulator");
    let rep = interp::run(p, &mut sim, &RunOptions::default(), &mut NoTrace).expect("run");
    assert_eq!(rep.outcome, interp::RunOutcome::Success);
    rep.total_time
}

/// The example as `skillc run` runs it by default: the built-in cell's arms with their
/// joint models (IK, the real arm's motor torques), every arm's force estimated from its
/// motor torques with the cell's calibration (or the nominal one) and the default 2-cycle
/// filter. Linking is not included.
fn simulate_estimated(p: &Program, scene: &Scene, cell: &skillc::cell::Cell) -> f64 {
    let mut config = SimConfig { arms: interp::sim_arms(p), ..SimConfig::default() }.with_scene(scene);
    config.joints = SimConfig::joints_of(cell).into_iter().filter(|j| config.arms.iter().any(|a| a.name == j.unit)).collect();
    let mut sim = Simulator::new(config, scene).expect("simulator");
    for i in 0..sim.units().len() {
        let unit = UnitId(i);
        let joints = sim.joint_arm(unit).expect("the built-in arms have joint models");
        let (model, base) = (joints.config().model.clone(), joints.config().base);
        let name = joints.config().unit.clone();
        let calibration = cell
            .arm(&name)
            .and_then(|a| a.calibration.as_ref())
            .and_then(|c| c.to_calibration())
            .unwrap_or_else(|| nominal_calibration(&model));
        let estimator = calibration.estimator(&model).expect("estimator");
        sim.set_force_source(unit, Box::new(EstimatedForce::new(estimator, &base, 2))).expect("force source");
    }
    let rep = interp::run(p, &mut sim, &RunOptions::default(), &mut NoTrace).expect("run");
    assert_eq!(rep.outcome, interp::RunOutcome::Success);
    rep.total_time
}

fn whole_example(c: &mut Criterion) {
    let p = example();
    let scene = Scene::parse(SCENE).expect("scene");
    let cell = skillc::cell::Cell::default_dual_arm();
    let simulated = simulate(&p, &scene);
    let mut g = c.benchmark_group("example_run");
    g.sample_size(20);
    // Throughput in simulated milliseconds: criterion's "elements/s" divided by 1000 is the
    // real-time factor.
    g.throughput(Throughput::Elements((simulated * 1000.0) as u64));
    g.bench_function("plc_io_module", |b| b.iter(|| simulate(black_box(&p), &scene)));
    let simulated = simulate_estimated(&p, &scene, &cell);
    g.throughput(Throughput::Elements((simulated * 1000.0) as u64));
    g.bench_function("plc_io_module_estimated", |b| b.iter(|| simulate_estimated(black_box(&p), &scene, &cell)));
    g.finish();
}

/// `n` transfers back and forth between the two poses of the example's Transfer 1, on the
/// left arm, in free space.
fn shuttle(p: &Program, n: usize) -> Program {
    let there = find(p, "Transfer", 1).clone();
    let mut back = there.clone();
    for part in &mut back.parts {
        for node in &mut part.trajectory {
            std::mem::swap(&mut node.initial, &mut node.final_);
        }
        for st in &mut part.net.states {
            if let Some(c) = &mut st.control {
                for (k, sp) in c.setpoint.iter_mut().enumerate() {
                    sp.value = part.trajectory[0].final_.value[k];
                }
            }
        }
        // Conditions keep their side; the values come from the swapped node.
        for t in &mut part.net.transitions {
            for c in &mut t.conditions {
                for th in &mut c.dims {
                    let node = &part.trajectory[c.node];
                    th.value = node.side(c.side).value[th.dim.index()];
                    th.tolerance = node.side(c.side).tolerance[th.dim.index()];
                }
            }
        }
    }
    let skills: Vec<ParametrizedSkill> = (0..n)
        .map(|i| {
            let mut s = if i % 2 == 0 { there.clone() } else { back.clone() };
            s.step = i;
            s
        })
        .collect();
    let home = there.parts[0].trajectory[0].initial.pose();
    let arm = p.arms.iter().position(|a| a.mec_unit == there.mec_unit).expect("arm");
    let mut arms: Vec<ArmProgram> = p.arms.iter().map(|a| ArmProgram { skills: vec![], ..a.clone() }).collect();
    arms[arm] = ArmProgram { home, skills, ..arms[arm].clone() };
    Program { arms, order: (0..n).map(|skill| SkillRef { arm, skill }).collect(), sync: vec![], ..p.clone() }
}

fn linear(c: &mut Criterion) {
    let p = example();
    let scene = Scene::default();
    let mut g = c.benchmark_group("transfers");
    g.sample_size(20);
    for n in [10usize, 20, 40] {
        let prog = shuttle(&p, n);
        let simulated = simulate(&prog, &scene);
        g.throughput(Throughput::Elements((simulated * 1000.0) as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &prog, |b, prog| b.iter(|| simulate(prog, &scene)));
    }
    g.finish();
}

criterion_group!(benches, step, whole_example, linear);
criterion_main!(benches);
