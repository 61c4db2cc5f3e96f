//! How good the estimate is, against ground truth: RMS and peak force error of the
//! calibrated estimator and of the pseudo-inverse baseline on held-out contact data,
//! the delay between a contact step and its detection at force thresholds, and the
//! whole chapter 10 procedure (10.4 steps 1-4) on the simulated arm.

use nalgebra::Vector3;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::calibrate::{calibrate, free_motion_r_e, load_wrench, CalibrationOptions, CalibrationResult, KnownLoadRun, RfStructure, SpeedFit};
use super::friction::{identify, FrictionModel, IdentificationOptions};
use super::truth::{simulate_run, Excitation, TruthModel};
use super::{EstimateError, Estimator, JointSample, Method};
use crate::kinematics::{JointVector, Wrench};
use crate::span::Span;

/// Force error statistics of one estimator over a data set (forces only, N).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ErrorStats {
    /// `sqrt(mean |F_hat - F|^2)` over samples.
    pub rms: f64,
    /// `max |F_hat - F|`.
    pub peak: f64,
    /// RMS error per axis `x, y, z`.
    pub rms_axis: [f64; 3],
    /// Samples evaluated.
    pub samples: usize,
}

/// Calibrated estimator against the pseudo-inverse baseline on the same data.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Comparison {
    /// The calibrated estimator (eq. 10.9).
    pub calibrated: ErrorStats,
    /// The pseudo-inverse baseline (eq. 10.8), same friction compensation.
    pub baseline: ErrorStats,
    /// `baseline.rms / calibrated.rms`.
    pub rms_ratio: f64,
}

/// Force error statistics of `est` over `samples` with true wrenches `truth`. The first
/// estimation error (singularity, bad input) is returned with the sample's index.
pub fn error_stats(est: &Estimator, samples: &[JointSample], truth: &[Wrench]) -> Result<ErrorStats, (usize, EstimateError)> {
    let mut sum = 0.0;
    let mut sum_axis = Vector3::zeros();
    let mut peak: f64 = 0.0;
    for (k, (s, f)) in samples.iter().zip(truth).enumerate() {
        let e = est.estimate(s).map_err(|e| (k, e))? - f;
        let ef = Vector3::new(e[0], e[1], e[2]);
        sum += ef.norm_squared();
        sum_axis += ef.component_mul(&ef);
        peak = peak.max(ef.norm());
    }
    let n = samples.len().min(truth.len()).max(1) as f64;
    Ok(ErrorStats {
        rms: (sum / n).sqrt(),
        peak,
        rms_axis: [(sum_axis.x / n).sqrt(), (sum_axis.y / n).sqrt(), (sum_axis.z / n).sqrt()],
        samples: samples.len().min(truth.len()),
    })
}

/// Compares a calibrated estimator with the baseline on held-out data.
pub fn compare(calibrated: &Estimator, baseline: &Estimator, samples: &[JointSample], truth: &[Wrench]) -> Result<Comparison, (usize, EstimateError)> {
    let c = error_stats(calibrated, samples, truth)?;
    let b = error_stats(baseline, samples, truth)?;
    Ok(Comparison { calibrated: c, baseline: b, rms_ratio: b.rms / c.rms.max(f64::MIN_POSITIVE) })
}

/// Detection of a contact step at one threshold.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Detection {
    /// The threshold (N) on the force component along the step.
    pub threshold: f64,
    /// Cycles from the step to the first estimate at or beyond the threshold, `None`
    /// if it is never reached.
    pub delay_cycles: Option<usize>,
    /// Cycles before the step in which the threshold was already crossed.
    pub false_alarms: usize,
}

/// For a run whose true wrench steps at cycle `step_at` along unit direction `axis`
/// (base coordinates), the detection delay and false alarms for each threshold, on the
/// force component `axis . F_hat` (the skill conditions compare such components).
pub fn detection(est: &Estimator, samples: &[JointSample], step_at: usize, axis: &Vector3<f64>, thresholds: &[f64]) -> Result<Vec<Detection>, (usize, EstimateError)> {
    let mut along = Vec::with_capacity(samples.len());
    for (k, s) in samples.iter().enumerate() {
        let f = est.estimate(s).map_err(|e| (k, e))?;
        along.push(axis.dot(&Vector3::new(f[0], f[1], f[2])));
    }
    Ok(thresholds
        .iter()
        .map(|&threshold| Detection {
            threshold,
            delay_cycles: along.iter().skip(step_at).position(|v| *v >= threshold),
            false_alarms: along.iter().take(step_at).filter(|v| **v >= threshold).count(),
        })
        .collect())
}

/// The simulated setup of the chapter 10 procedure.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Scenario {
    /// Seed of the real arm, trajectories, contacts and noise.
    pub seed: u64,
    /// Control cycle (s).
    pub dt: f64,
    /// Cycles of the free-motion run (step 1).
    pub free_cycles: usize,
    /// Cycles of the calibration-load run (step 3).
    pub calibration_cycles: usize,
    /// Calibration mass at the TCP (kg).
    pub load_mass: f64,
    /// Cycles of held-out contact data.
    pub heldout_cycles: usize,
    /// Cycles of the contact-step run; the 1 N step comes at the middle.
    pub step_cycles: usize,
    /// Height of the contact step (N), along +z (a surface pushing the tool up).
    pub step_force: f64,
    /// L-BFGS iteration budget of the calibration.
    pub max_iterations: u64,
    /// Parametrization of `R_F` in the calibration.
    pub structure: RfStructure,
    /// Also calibrate on the free-motion run, as a run with the known wrench zero.
    pub calibrate_on_free_run: bool,
    /// Friction identification settings.
    pub identification: IdentificationOptions,
    /// Weighting `M` of eq. B.4.
    pub m: [f64; 6],
    /// Amplitude (rad) of the held-out trajectory.
    pub heldout_amplitude: f64,
    /// Start `R_e` at the residual variances of the free-motion run ([`free_motion_r_e`])
    /// instead of a constant.
    #[serde(default)]
    pub r_e_from_free_run: bool,
    /// Fit `R_e` in the calibration (else it stays at its start).
    #[serde(default = "yes")]
    pub fit_r_e: bool,
    /// Fit a speed-dependent `R_e(dq)` (`None`: the constant `R_e` of the thesis).
    #[serde(default)]
    pub speed: Option<SpeedFit>,
}

fn yes() -> bool {
    true
}

impl Default for Scenario {
    fn default() -> Self {
        Scenario {
            seed: 7,
            dt: 0.004,
            free_cycles: 10_000,
            calibration_cycles: 10_000,
            load_mass: 1.0,
            heldout_cycles: 5_000,
            step_cycles: 500,
            step_force: 1.0,
            max_iterations: 200,
            structure: RfStructure::Isotropic,
            calibrate_on_free_run: false,
            identification: IdentificationOptions::default(),
            m: CalibrationOptions::default().m,
            heldout_amplitude: 0.4,
            r_e_from_free_run: true,
            fit_r_e: true,
            speed: CalibrationOptions::default().speed,
        }
    }
}

/// Everything the procedure found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProcedureReport {
    /// The scenario run.
    pub scenario: Scenario,
    /// Identified friction (step 2).
    pub friction: FrictionModel,
    /// Calibration outcome (step 4).
    pub calibration: CalibrationResult,
    /// Held-out contact data: calibrated vs baseline.
    pub heldout: Comparison,
    /// Contact step detection per threshold, calibrated estimator.
    pub detection_calibrated: Vec<Detection>,
    /// Contact step detection per threshold, baseline.
    pub detection_baseline: Vec<Detection>,
    /// Held-out comparison of the constant-`R_e` fit, when a speed-dependent one was
    /// tried.
    #[serde(default)]
    pub heldout_constant: Option<Comparison>,
    /// Contact step detection of the constant-`R_e` fit, when a speed-dependent one
    /// was tried.
    #[serde(default)]
    pub detection_constant: Option<Vec<Detection>>,
}

/// Centre of the simulated runs: the Panda's "ready" pose, gripper pointing down.
pub fn ready_pose() -> JointVector {
    use std::f64::consts::{FRAC_PI_2, FRAC_PI_4};
    JointVector::from_column_slice(&[0.0, -FRAC_PI_4, 0.0, -3.0 * FRAC_PI_4, 0.0, FRAC_PI_2, FRAC_PI_4])
}

/// Piecewise-constant contact wrenches for held-out data: episodes of 0.1-0.5 s, half of
/// them in contact: a mostly vertical force of 2-15 N with up to 2 N lateral, acting at
/// a contact point up to 5 mm beside and 30 mm below the TCP (a held part touching a
/// surface), so the torque is the contact point's moment; the rest free.
pub fn contact_episodes(n: usize, dt: f64, seed: u64) -> Vec<Wrench> {
    let mut rng = Pcg64::seed_from_u64(seed);
    let mut out = Vec::with_capacity(n);
    while out.len() < n {
        let len = ((rng.random_range(0.1..0.5) / dt) as usize).max(1);
        let f = if rng.random_bool(0.5) {
            let force = Vector3::new(rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0), rng.random_range(2.0..15.0));
            let r = Vector3::new(rng.random_range(-0.005..0.005), rng.random_range(-0.005..0.005), -rng.random_range(0.0..0.03));
            let m = r.cross(&force);
            Wrench::new(force.x, force.y, force.z, m.x, m.y, m.z)
        } else {
            Wrench::zeros()
        };
        out.extend(std::iter::repeat_n(f, len.min(n - out.len())));
    }
    out
}

/// Thesis 10.4 steps 1-4 on the simulated real arm `truth`: a free-motion run and friction
/// identification, then a calibration-load run and the weight calibration. Trajectories
/// around [`ready_pose`], drawn from the scenario's seed.
pub fn calibrate_simulated(truth: &mut TruthModel, scenario: &Scenario) -> Result<(FrictionModel, CalibrationResult), Vec<EstimateError>> {
    let seed = scenario.seed;
    let arm = truth.model.clone();
    let centre = ready_pose();
    let dt = scenario.dt;

    // Step 1-2: free motion, friction identification.
    let free = Excitation::random(&arm, &centre, 0.6, seed.wrapping_add(1));
    let free_run = simulate_run(truth, &free, scenario.free_cycles, dt, |_, _| Wrench::zeros());
    let friction = identify(&free_run, &scenario.identification, Span::default())?;

    // Step 3-4: calibration load, weight calibration.
    let calib = Excitation::random(&arm, &centre, 0.6, seed.wrapping_add(2));
    let load = load_wrench(&arm, scenario.load_mass);
    let calib_run = simulate_run(truth, &calib, scenario.calibration_cycles, dt, |_, _| load);
    let mut opts = CalibrationOptions {
        max_iterations: scenario.max_iterations,
        structure: scenario.structure,
        m: scenario.m,
        fit_r_e: scenario.fit_r_e,
        speed: scenario.speed,
        ..CalibrationOptions::default()
    };
    if scenario.r_e_from_free_run {
        opts.initial.r_e = free_motion_r_e(&friction, &free_run).ok_or_else(|| {
            vec![EstimateError::Calibration { reason: "the free-motion residuals have no usable variance".into(), location: Span::default() }]
        })?;
    }
    let mut runs = vec![KnownLoadRun { samples: &calib_run, wrench: load }];
    if scenario.calibrate_on_free_run {
        runs.push(KnownLoadRun { samples: &free_run, wrench: Wrench::zeros() });
    }
    let calibration = calibrate(&arm, &friction, &runs, &opts)?;

    Ok((friction, calibration))
}

/// Runs thesis 10.4 steps 1-4 on the simulated Panda, then evaluates on held-out
/// contact data and a contact step, with detection at `thresholds` (N).
pub fn run_procedure(scenario: &Scenario, thresholds: &[f64]) -> Result<ProcedureReport, Vec<EstimateError>> {
    run_procedure_with(TruthModel::panda(scenario.seed), scenario, thresholds)
}

/// [`run_procedure`] on a given real arm (for error analyses that switch single error
/// sources of the truth model off).
pub fn run_procedure_with(mut truth: TruthModel, scenario: &Scenario, thresholds: &[f64]) -> Result<ProcedureReport, Vec<EstimateError>> {
    let at = |(k, e): (usize, EstimateError)| {
        vec![match e {
            EstimateError::Singular { manipulability, threshold, .. } => EstimateError::Singular { manipulability, threshold, location: Span::new(k, k) },
            other => other,
        }]
    };
    let seed = scenario.seed;
    let arm = truth.model.clone();
    let centre = ready_pose();
    let dt = scenario.dt;
    let (friction, calibration) = calibrate_simulated(&mut truth, scenario)?;

    let method = match calibration.speed {
        Some(s) => Method::SpeedWeighted(calibration.weights, s),
        None => Method::Weighted(calibration.weights),
    };
    let calibrated = Estimator::new(&arm, friction, method)?;
    let constant = calibration.constant.map(|c| Estimator::new(&arm, friction, Method::Weighted(c.weights))).transpose()?;
    let baseline = Estimator::new(&arm, friction, Method::PseudoInverse)?;

    // Held-out contact data on a third trajectory.
    let held = Excitation::random(&arm, &centre, scenario.heldout_amplitude, seed.wrapping_add(3));
    let wrenches = contact_episodes(scenario.heldout_cycles, dt, seed.wrapping_add(4));
    let held_run = simulate_run(&mut truth, &held, scenario.heldout_cycles, dt, |k, _| wrenches.get(k).copied().unwrap_or_else(Wrench::zeros));
    let heldout = compare(&calibrated, &baseline, &held_run, &wrenches).map_err(at)?;
    let heldout_constant = constant.as_ref().map(|c| compare(c, &baseline, &held_run, &wrenches)).transpose().map_err(at)?;

    // Contact step during a slow guarded approach (joints at 0.02-0.1 rad/s, no reversal).
    let slow = Excitation::linear(&centre, 0.02, 0.1, seed.wrapping_add(5));
    let step_at = scenario.step_cycles / 2;
    let step = Wrench::new(0.0, 0.0, scenario.step_force, 0.0, 0.0, 0.0);
    let step_run = simulate_run(&mut truth, &slow, scenario.step_cycles, dt, |k, _| if k >= step_at { step } else { Wrench::zeros() });
    let z = Vector3::z();
    let detection_calibrated = detection(&calibrated, &step_run, step_at, &z, thresholds).map_err(at)?;
    let detection_baseline = detection(&baseline, &step_run, step_at, &z, thresholds).map_err(at)?;
    let detection_constant = constant.as_ref().map(|c| detection(c, &step_run, step_at, &z, thresholds)).transpose().map_err(at)?;
    Ok(ProcedureReport { scenario: *scenario, friction, calibration, heldout, detection_calibrated, detection_baseline, heldout_constant, detection_constant })
}
