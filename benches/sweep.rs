//! Sweep throughput: runs of the example plan per second through the sweep core (the plan
//! linked once, each run's seed and draw made, its simulator built and the program run), with
//! the ideal F/T sensor and with forces estimated from the motor torques, on one thread and
//! on every core. Linking and process start are not included; BENCHMARKS.md, section
//! "Sweeps", has the whole-process figures of `skillc sweep --runs 200`.

use std::sync::atomic::AtomicBool;

use criterion::{criterion_group, criterion_main, Criterion, Throughput};

use skillc::controller::{Controller as _, UnitId};
use skillc::interp::{self, RunOptions};
use skillc::sim::estimated::{nominal_calibration, EstimatedForce};
use skillc::sim::{Scene, SimConfig, Simulator};
use skillc::sweep::{self, spec::Context, FaultRate, Runner, SetupError, Vary};

#[path = "common/example.rs"]
mod common;
use common::example;

const SCENE: &str = include_str!("../examples/plc_io_module/scene.toml");

/// Runs per measured iteration.
const RUNS: u64 = 8;

fn sweeps(c: &mut Criterion) {
    let program = example();
    let scene = Scene::parse(SCENE).expect("scene");
    let cell = skillc::cell::Cell::default_dual_arm();
    // Nothing varied: every run is a whole successful run of the example, so the figure is
    // the cost of a run (a varied sweep whose runs fail early is cheaper per run). The
    // drawing itself is a few dozen random numbers per run.
    let vary: Vec<Vary> = Vec::new();
    let rates: Vec<FaultRate> = Vec::new();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    g.throughput(Throughput::Elements(RUNS));
    for estimated in [false, true] {
        let mut config = SimConfig { arms: interp::sim_arms(&program), ..SimConfig::default() }.with_scene(&scene);
        config.joints = SimConfig::joints_of(&cell).into_iter().filter(|j| config.arms.iter().any(|a| a.name == j.unit)).collect();
        // The estimators are made once, as `skillc sweep` does, and copied into each run.
        let base = Simulator::new(config.clone(), &scene).expect("simulator");
        let units = base.units().to_vec();
        let arms: Vec<_> = (0..units.len())
            .filter(|_| estimated)
            .map(|i| {
                let j = base.joint_arm(UnitId(i)).expect("joint model");
                let model = j.config().model.clone();
                // The cell's calibration, as `skillc sweep` uses it (nominal when there is none).
                let calibration = cell.arm(&units[i]).and_then(|a| a.calibration.as_ref()).and_then(|c| c.to_calibration()).unwrap_or_else(|| nominal_calibration(&model));
                (UnitId(i), calibration.estimator(&model).expect("estimator"), j.config().base)
            })
            .collect();
        let variation = sweep::resolve(&vary, &rates, &scene, &Context { cycle: config.cycle, latency: config.latency, units: &units }).expect("resolves");
        let runner = Runner::new(&program, RunOptions::default(), &scene, &config, &variation, 7);
        let make = |cfg: SimConfig, sc: &Scene| -> Result<Simulator, SetupError> {
            let mut sim = Simulator::new(cfg, sc).map_err(|e| SetupError { code: None, message: format!("{e:?}") })?;
            for (unit, est, base) in &arms {
                sim.set_force_source(*unit, Box::new(EstimatedForce::new(*est, base, 2))).map_err(|e| SetupError::of(&e))?;
            }
            Ok(sim)
        };
        let cancel = AtomicBool::new(false);
        let name = if estimated { "estimated" } else { "sensor" };
        let check = runner.execute(0..RUNS, &cancel, &|| {}, &make);
        assert!(check.iter().all(|r| r.outcome == sweep::Outcome::Success), "{name}: a run of the example failed: {:?}", check.iter().find(|r| r.outcome != sweep::Outcome::Success));
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("pool");
            g.bench_function(format!("{name}/{threads}_threads"), |b| b.iter(|| pool.install(|| runner.execute(0..RUNS, &cancel, &|| {}, &make))));
        }
    }
    g.finish();
}

criterion_group!(benches, sweeps);
criterion_main!(benches);
