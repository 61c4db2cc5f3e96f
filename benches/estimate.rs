//! Force estimation speed: one online estimate (FK + Jacobian + eq. 10.9 with calibrated
//! matrices) and the calibration of R_e/R_F on 10,000 samples. Before the benches it
//! runs the whole chapter 10 procedure on the simulated Panda once and prints the
//! accuracy figures recorded in BENCHMARKS.md.

use std::hint::black_box;
use std::time::Instant;

use criterion::{criterion_group, criterion_main, Criterion};

use skillc::estimate::report::{ready_pose, run_procedure, Scenario};
use skillc::estimate::truth::{simulate_run, Excitation, TruthModel};
use skillc::estimate::{calibrate, RfStructure, identify, load_wrench, CalibrationOptions, CalibrationResult, Estimator, IdentificationOptions, KnownLoadRun, Method, SpeedFit, SpeedProfile};
use skillc::kinematics::Wrench;
use skillc::span::Span;

const SEED: u64 = 7;

fn figures() {
    figures_for(Scenario { seed: SEED, ..Scenario::default() });
}

fn analysis() {
    use skillc::estimate::report::{compare, contact_episodes, run_procedure_with};
    let scenario = Scenario { seed: SEED, ..Scenario::default() };
    let base = || TruthModel::panda(SEED);
    let variants: Vec<(&str, TruthModel)> = vec![
        ("full truth", base()),
        ("no noise", { let mut t = base(); t.noise_std = [0.0; 7]; t }),
        ("exact masses", { let mut t = base(); let m = t.model.clone(); t.set_real(m); t }),
        ("no load-dependent friction", { let mut t = base(); for f in t.friction.iter_mut() { f.load_coeff = 0.0; } t }),
        ("no Stribeck", { let mut t = base(); for f in t.friction.iter_mut() { f.static_ratio = 1.0; } t }),
        ("friction = eq. 10.10", { let mut t = base(); for f in t.friction.iter_mut() { f.static_ratio = 1.0; f.load_coeff = 0.0; } t }),
        ("exact masses, friction = eq. 10.10, no noise", {
            let mut t = base();
            let m = t.model.clone();
            t.set_real(m);
            t.noise_std = [0.0; 7];
            for f in t.friction.iter_mut() { f.static_ratio = 1.0; f.load_coeff = 0.0; }
            t
        }),
    ];
    for (name, truth) in variants {
        match run_procedure_with(truth, &scenario, &[0.8, 1.0]) {
            Ok(r) => eprintln!(
                "{name:45} calibrated {:.3} N, baseline {:.3} N, ratio {:.2}; r_e {:?} r_f {:?}",
                r.heldout.calibrated.rms, r.heldout.baseline.rms, r.heldout.rms_ratio,
                r.calibration.weights.r_e.map(|v| (v * 1e4).round() / 1e4), r.calibration.weights.r_f.map(|v| (v * 1e4).round() / 1e4)
            ),
            Err(e) => eprintln!("{name}: {e:?}"),
        }
    }
    let fit = IdentificationOptions { fit_min_speed: 0.05, ..IdentificationOptions::default() };
    let d = Scenario { seed: SEED, ..Scenario::default() };
    let plain = IdentificationOptions { load_dependent: false, ..IdentificationOptions::default() };
    let sf = SpeedFit::default();
    let scenarios: Vec<(&str, Scenario)> = vec![
        ("default", d),
        ("constant R_e (thesis form)", Scenario { speed: None, ..d }),
        ("speed term: Gaussian profile", Scenario { speed: Some(SpeedFit { profile: SpeedProfile::Gaussian, ..sf }), ..d }),
        ("speed term: a speed scale per joint", Scenario { speed: Some(SpeedFit { shared_speed: false, ..sf }), ..d }),
        ("speed term: Gaussian, per joint", Scenario { speed: Some(SpeedFit { profile: SpeedProfile::Gaussian, shared_speed: false, ..sf }), ..d }),
        ("thesis eq. 10.10 friction, R_e start 0.01", Scenario { identification: plain, r_e_from_free_run: false, ..d }),
        ("thesis eq. 10.10 friction", Scenario { identification: plain, ..d }),
        ("load-dependent, R_e start 0.01", Scenario { r_e_from_free_run: false, ..d }),
        ("R_e held at free-run variance, R_F fitted", Scenario { fit_r_e: false, ..d }),
        ("diagonal R_F (literal eq. 10.16)", Scenario { structure: RfStructure::Diagonal, ..d }),
        ("+ free run as a zero-wrench run", Scenario { calibrate_on_free_run: true, ..d }),
        ("friction fit above 0.05 rad/s", Scenario { identification: fit, ..d }),
        ("M = I", Scenario { m: [1.0; 6], ..d }),
        ("held-out amplitude 0.15 rad", Scenario { heldout_amplitude: 0.15, ..d }),
    ];
    for (name, sc) in scenarios {
        match skillc::estimate::report::run_procedure(&sc, &[0.8, 1.0]) {
            Ok(r) => eprintln!(
                "{name:45} calibrated {:.3} N ({:?}), baseline {:.3} N, ratio {:.2}; constant R_e {:?}; det {:?}/{:?}; r_e {:?} r_f {:?} speed {:?}",
                r.heldout.calibrated.rms, r.heldout.calibrated.rms_axis.map(|v| (v * 1e3).round() / 1e3), r.heldout.baseline.rms, r.heldout.rms_ratio,
                r.heldout_constant.map(|c| (c.calibrated.rms, c.rms_ratio)),
                r.detection_calibrated.iter().map(|d| d.delay_cycles).collect::<Vec<_>>(),
                r.detection_calibrated.iter().map(|d| d.false_alarms).collect::<Vec<_>>(),
                r.calibration.weights.r_e.map(|v| (v * 1e4).round() / 1e4), r.calibration.weights.r_f.map(|v| (v * 1e4).round() / 1e4),
                r.calibration.speed
            ),
            Err(e) => eprintln!("{name}: {e:?}"),
        }
    }
    // The same runs as run_procedure, to look at the residuals.
    let mut truth = TruthModel::panda(SEED);
    let arm = truth.model.clone();
    let centre = ready_pose();
    let dt = scenario.dt;
    let free = Excitation::random(&arm, &centre, 0.6, SEED + 1);
    let free_run = simulate_run(&mut truth, &free, scenario.free_cycles, dt, |_, _| Wrench::zeros());
    let friction = identify(&free_run, &scenario.identification, Span::default()).expect("identification");
    let calib = Excitation::random(&arm, &centre, 0.6, SEED + 2);
    let load = load_wrench(&arm, scenario.load_mass);
    let calib_run = simulate_run(&mut truth, &calib, scenario.calibration_cycles, dt, |_, _| load);
    let held = Excitation::random(&arm, &centre, scenario.heldout_amplitude, SEED + 3);
    let wrenches = contact_episodes(scenario.heldout_cycles, dt, SEED + 4);
    let held_run = simulate_run(&mut truth, &held, scenario.heldout_cycles, dt, |k, _| wrenches[k]);
    let chain = arm.chain();
    let stats = |name: &str, samples: &[skillc::estimate::JointSample], f: &dyn Fn(usize) -> Wrench| {
        let mut mean = [0.0; 7];
        let mut sq = [0.0; 7];
        for (k, s) in samples.iter().enumerate() {
            let e = s.tau_tilde() - friction.compensation(s) - chain.jacobian(&s.q).transpose() * f(k);
            for i in 0..7 {
                mean[i] += e[i] / samples.len() as f64;
                sq[i] += e[i] * e[i] / samples.len() as f64;
            }
        }
        eprintln!("{name:10} residual e per joint: mean {:?}", mean.map(|v| (v * 1e3).round() / 1e3));
        eprintln!("{:10}                        rms  {:?}", "", sq.map(|v: f64| (v.sqrt() * 1e3).round() / 1e3));
    };
    stats("free", &free_run, &|_| Wrench::zeros());
    stats("calib", &calib_run, &|_| load);
    stats("held-out", &held_run, &|k| wrenches[k]);
    // The calibration from several starting points: is the optimum local?
    let baseline0 = Estimator::new(&arm, friction, Method::PseudoInverse).expect("baseline");
    let starts: Vec<(&str, [f64; 7], [f64; 6])> = vec![
        ("r_e 0.01", [0.01; 7], [1.0; 6]),
        ("r_e 0.001", [0.001; 7], [1.0; 6]),
        ("r_e 0.1", [0.1; 7], [1.0; 6]),
        ("r_e 1", [1.0; 7], [1.0; 6]),
        ("r_e free-run var", skillc::estimate::free_motion_r_e(&friction, &free_run).expect("variance"), [1.0; 6]),
        ("r_e 0.01, r_f torque 0.01", [0.01; 7], [1.0, 1.0, 1.0, 0.01, 0.01, 0.01]),
    ];
    for (name, r_e, r_f) in starts {
        for iters in [200] {
            let opts = CalibrationOptions { initial: skillc::estimate::Weights { r_e, r_f }, max_iterations: iters, starts: 1, ..CalibrationOptions::default() };
            let fit = calibrate(&arm, &friction, &[KnownLoadRun { samples: &calib_run, wrench: load }], &opts).expect("calibration");
            let est = Estimator::new(&arm, friction, method(&fit)).expect("estimator");
            let c = compare(&est, &baseline0, &held_run, &wrenches).expect("compare");
            eprintln!(
                "start {name:26} iters {iters:4}: calib rms {:.4} -> {:.4} ({} it), held-out {:.3} ratio {:.2}; r_e {:?} r_f {:?}",
                fit.rms_initial, fit.rms_final, fit.iterations, c.calibrated.rms, c.rms_ratio,
                fit.weights.r_e.map(|v| (v * 1e5).round() / 1e5), fit.weights.r_f.map(|v| (v * 1e5).round() / 1e5)
            );
        }
    }
    // Oracle: weights fitted on the held-out data itself, one run per contact episode.
    let mut runs = Vec::new();
    let mut start = 0;
    for k in 1..=wrenches.len() {
        if k == wrenches.len() || wrenches[k] != wrenches[start] {
            runs.push(KnownLoadRun { samples: &held_run[start..k], wrench: wrenches[start] });
            start = k;
        }
    }
    let baseline = Estimator::new(&arm, friction, Method::PseudoInverse).expect("baseline");
    for speed in [None, CalibrationOptions::default().speed] {
        for structure in [RfStructure::Isotropic, RfStructure::Diagonal] {
            for m in [[1.0, 1.0, 1.0, 0.0, 0.0, 0.0], [1.0; 6]] {
                let opts = CalibrationOptions { structure, m, speed, ..CalibrationOptions::default() };
                let fit = calibrate(&arm, &friction, &runs, &opts).expect("oracle");
                let est = Estimator::new(&arm, friction, method(&fit)).expect("estimator");
                let c = compare(&est, &baseline, &held_run, &wrenches).expect("compare");
                eprintln!(
                    "oracle speed term {} {structure:?} M {m:?}: calibrated {:.3} N baseline {:.3} N ratio {:.2}; r_e {:?} r_f {:?}",
                    fit.speed.is_some(), c.calibrated.rms, c.baseline.rms, c.rms_ratio, fit.weights.r_e.map(|v| (v * 1e4).round() / 1e4), fit.weights.r_f.map(|v| (v * 1e4).round() / 1e4)
                );
            }
        }
    }
}

/// The estimation method a calibration result describes.
fn method(fit: &CalibrationResult) -> Method {
    match fit.speed {
        Some(s) => Method::SpeedWeighted(fit.weights, s),
        None => Method::Weighted(fit.weights),
    }
}

fn figures_for(scenario: Scenario) {
    let started = Instant::now();
    match run_procedure(&scenario, &[0.8, 1.0]) {
        Ok(r) => {
            eprintln!("chapter 10 procedure, {:.1} s", started.elapsed().as_secs_f64());
            eprintln!("{}", serde_json::to_string(&r.scenario).unwrap_or_default());
            eprintln!("calibration: {}", serde_json::to_string(&r.calibration).unwrap_or_default());
            eprintln!("held-out: {}", serde_json::to_string(&r.heldout).unwrap_or_default());
            eprintln!("detection calibrated: {}", serde_json::to_string(&r.detection_calibrated).unwrap_or_default());
            eprintln!("detection baseline: {}", serde_json::to_string(&r.detection_baseline).unwrap_or_default());
            eprintln!("held-out, constant R_e: {}", serde_json::to_string(&r.heldout_constant).unwrap_or_default());
            eprintln!("detection, constant R_e: {}", serde_json::to_string(&r.detection_constant).unwrap_or_default());
        }
        Err(e) => eprintln!("procedure failed: {e:?}"),
    }
}

/// True under `cargo bench`; `cargo test --all-targets` runs this binary without
/// `--bench`, unoptimized, where only a smoke run on small data makes sense.
fn bench_mode() -> bool {
    std::env::args().any(|a| a == "--bench")
}

fn bench(c: &mut Criterion) {
    let full = bench_mode();
    if full && std::env::var_os("ESTIMATE_ANALYSIS").is_some() {
        analysis();
    }
    if full {
        figures();
    }
    let (n_free, n) = if full { (10_000, 10_000) } else { (2_500, 300) };
    let mut truth = TruthModel::panda(SEED);
    let arm = truth.model.clone();
    let free = Excitation::random(&arm, &ready_pose(), 0.6, SEED + 1);
    let free_run = simulate_run(&mut truth, &free, n_free, 0.004, |_, _| Wrench::zeros());
    let friction = identify(&free_run, &IdentificationOptions::default(), Span::default()).expect("identification");
    let load = load_wrench(&arm, 1.0);
    let calib = Excitation::random(&arm, &ready_pose(), 0.6, SEED + 2);
    let calib_run = simulate_run(&mut truth, &calib, n, 0.004, |_, _| load);
    let runs = [KnownLoadRun { samples: &calib_run, wrench: load }];
    let result = calibrate(&arm, &friction, &runs, &CalibrationOptions::default()).expect("calibration");
    let est = Estimator::new(&arm, friction, method(&result)).expect("estimator");
    let constant = Estimator::new(&arm, friction, Method::Weighted(result.constant.map_or(result.weights, |c| c.weights))).expect("estimator");

    // Instruction counts: `ESTIMATE_COUNT=N valgrind --tool=callgrind <bench binary>`
    // (without --bench: small setup) and read the inclusive cost of `run_estimates`.
    if let Some(n) = std::env::var("ESTIMATE_COUNT").ok().and_then(|v| v.parse::<usize>().ok()) {
        // `ESTIMATE_FORM=constant`: the constant-R_e estimator instead.
        let e = if std::env::var("ESTIMATE_FORM").is_ok_and(|v| v == "constant") { &constant } else { &est };
        black_box(run_estimates(e, &calib_run, n));
        return;
    }
    // On-CPU time per estimate from the scheduler's accounting, which stays meaningful
    // when the machine is shared and wall-clock samples include preemption.
    for (name, e) in [("speed-dependent R_e", &est), ("constant R_e", &constant)] {
        if let (true, Some(t0), n) = (full, on_cpu_ns(), 200_000) {
            for i in 0..n {
                black_box(e.estimate(black_box(&calib_run[i % calib_run.len()])).ok());
            }
            if let Some(t1) = on_cpu_ns() {
                eprintln!("on-CPU time per estimate, {name}: {:.0} ns over {n} estimates", (t1 - t0) as f64 / n as f64);
            }
        }
    }
    let mut k = 0;
    c.bench_function("estimate: FK + Jacobian + eq. 10.9", |b| {
        b.iter(|| {
            k = (k + 1) % calib_run.len();
            black_box(est.estimate(black_box(&calib_run[k])))
        })
    });
    c.bench_function("estimate: FK + Jacobian + eq. 10.9, constant R_e", |b| {
        b.iter(|| {
            k = (k + 1) % calib_run.len();
            black_box(constant.estimate(black_box(&calib_run[k])))
        })
    });
    online(c, &arm, &skillc::estimate::Calibration { arm: arm.name.clone(), friction, weights: result.weights, speed: result.speed, fit: None }, &calib_run, full);
    let mut g = c.benchmark_group("calibration");
    g.sample_size(10);
    g.bench_function("calibrate R_e, R_F on 10,000 samples", |b| {
        b.iter(|| black_box(calibrate(&arm, &friction, &runs, &CalibrationOptions::default())))
    });
    g.finish();
}

/// One `step` of each online method (eq. 10.8 and 10.9 per sample, the momentum observer,
/// the Kalman filter) on moving samples of the calibration run, renumbered in time so the
/// filters see one cycle after another; with `ONLINE_ACCURACY` set under `--bench`, the
/// accuracy of each method against the pseudo-inverse first.
fn online(c: &mut Criterion, arm: &skillc::kinematics::ArmModel, cal: &skillc::estimate::Calibration, samples: &[skillc::estimate::JointSample], full: bool) {
    use skillc::estimate::{EstimationMethod, Online, OnlineEstimator, OnlineOptions};
    if full && std::env::var_os("ONLINE_ACCURACY").is_some() {
        accuracy(arm, cal);
    }
    for (method, name) in EstimationMethod::ALL {
        let mut est = Online::new(method, arm, cal, &OnlineOptions::default()).expect("online estimator");
        let mut k = 0usize;
        c.bench_function(&format!("online step: {name}"), |b| {
            b.iter(|| {
                k += 1;
                let mut s = samples[k % samples.len()];
                s.time = k as f64 * 0.004;
                black_box(est.step(black_box(&s)).ok())
            })
        });
    }
}

/// RMS force error in contact and in free motion, and the detection delay at 0.8 N of a
/// 2 N contact ramped up over 5 cycles during a slow approach (cycles behind the true
/// force crossing 0.8 N; p95 over 20 approaches), for each method.
fn accuracy(arm: &skillc::kinematics::ArmModel, cal: &skillc::estimate::Calibration) {
    use nalgebra::Vector3;
    use skillc::estimate::report::contact_episodes;
    use skillc::estimate::{online::run, EstimationMethod, Online, OnlineEstimator, OnlineOptions};
    let dt = 0.004;
    let mut truth = TruthModel::panda(SEED);
    let held = Excitation::random(arm, &ready_pose(), 0.4, SEED + 3);
    let wrenches = contact_episodes(5_000, dt, SEED + 4);
    let held_run = simulate_run(&mut truth, &held, 5_000, dt, |k, _| wrenches[k]);
    for (method, name) in EstimationMethod::ALL {
        let mut est = Online::new(method, arm, cal, &OnlineOptions::default()).expect("online estimator");
        let out = run(&mut est, &held_run).expect("run");
        let (mut c2, mut nc, mut f2, mut nf) = (0.0, 0, 0.0, 0);
        for (f, w) in out.iter().zip(&wrenches) {
            let e = (f - w).fixed_rows::<3>(0).norm_squared();
            if w.iter().any(|v| *v != 0.0) { c2 += e; nc += 1 } else { f2 += e; nf += 1 }
        }
        let mut delays = Vec::new();
        for run_i in 0..20u64 {
            let slow = Excitation::linear(&ready_pose(), 0.02, 0.1, SEED + 100 + run_i);
            let mut t2 = TruthModel::panda(SEED + 200 + run_i);
            let at = 150;
            let ramp = |k: usize| Wrench::new(0.0, 0.0, 2.0 * ((k as f64 - at as f64) / 5.0).clamp(0.0, 1.0), 0.0, 0.0, 0.0);
            let samples = simulate_run(&mut t2, &slow, 300, dt, |k, _| ramp(k));
            // Tared at rest before the approach, as the interpreter does.
            let mut e = Online::new(method, arm, cal, &OnlineOptions::default()).expect("online estimator");
            let mut crossed = None;
            for (k, s) in samples.iter().enumerate() {
                if k == at - 10 { e.tare(); }
                let f = e.step(s).expect("step");
                if k >= at && crossed.is_none() && Vector3::z().dot(&f.fixed_rows::<3>(0).into_owned()) >= 0.8 { crossed = Some(k); }
            }
            let truth_cross = (at..).find(|k| ramp(*k)[2] >= 0.8).unwrap_or(at);
            delays.push(crossed.map_or(f64::INFINITY, |k| (k as f64) - truth_cross as f64));
        }
        delays.sort_by(f64::total_cmp);
        let p95 = delays[(0.95 * (delays.len() - 1) as f64).round() as usize];
        eprintln!("{name:17} rms contact {:.3} N, rms free {:.3} N, detection at 0.8 N: median {} p95 {} cycles", (c2 / nc.max(1) as f64).sqrt(), (f2 / nf.max(1) as f64).sqrt(), delays[delays.len() / 2], p95);
    }
}

/// `n` estimates over `samples` in turn; not inlined, so that a profiler shows its cost.
#[inline(never)]
fn run_estimates(est: &Estimator, samples: &[skillc::estimate::JointSample], n: usize) -> f64 {
    estimates(est, samples, n)
}

#[inline(always)]
fn estimates(est: &Estimator, samples: &[skillc::estimate::JointSample], n: usize) -> f64 {
    let mut sum = 0.0;
    for i in 0..n {
        if let Ok(f) = est.estimate(black_box(&samples[i % samples.len()])) {
            sum += f[2];
        }
    }
    sum
}

/// This thread's on-CPU time (ns), from /proc/thread-self/schedstat (Linux).
fn on_cpu_ns() -> Option<u64> {
    std::fs::read_to_string("/proc/thread-self/schedstat").ok()?.split_whitespace().next()?.parse().ok()
}

criterion_group!(benches, bench);
criterion_main!(benches);
