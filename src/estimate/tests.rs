use nalgebra::{Vector3, Vector6};
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;

use super::calibrate::{free_motion_r_e, Problem, RfStructure, Row, SpeedStart};
use super::estimator::{manipulability, pseudo_inverse, weighted, woodbury};
use super::friction::{Branch, JointFriction};
use super::report::{detection, ready_pose, run_procedure, Scenario};
use super::truth::{gravity_by_jacobians, inverse_dynamics, Excitation, StribeckJoint, TruthModel};
use super::*;
use crate::kinematics::{jacobian_at, ArmModel, Jacobian, JointVector, Wrench, DOF};
use crate::span::Span;

fn random_config(rng: &mut Pcg64) -> JointVector {
    let arm = ArmModel::panda();
    JointVector::from_fn(|i, _| {
        let [lo, hi] = arm.limits[i];
        lo + (hi - lo) * rng.random_range(0.15..0.85)
    })
}

fn jacobian(q: &JointVector) -> Jacobian {
    ArmModel::panda().chain().jacobian(q)
}

/// The calibration cost's analytic gradient agrees with central differences at a
/// parameter point away from the start.
fn assert_gradient_is_numeric(p: &Problem, what: &str) {
    let theta: Vec<f64> = (0..p.dimension()).map(|k| 0.3 * ((k as f64) * 1.7).sin()).collect();
    let (_, grad) = p.evaluate(&theta);
    for k in 0..theta.len() {
        let h = 1e-6;
        let mut tp = theta.clone();
        let mut tm = theta.clone();
        tp[k] += h;
        tm[k] -= h;
        let numeric = (p.evaluate(&tp).0 - p.evaluate(&tm).0) / (2.0 * h);
        assert!((numeric - grad[k]).abs() < 1e-6 * (1.0 + numeric.abs()), "{what} param {k}: {numeric} vs {}", grad[k]);
    }
}

fn sample_at(q: JointVector, dq: JointVector, tau_mot: JointVector) -> JointSample {
    JointSample { time: 0.0, q, dq, tau_mot, tau_ff: JointVector::zeros(), tau_grav: JointVector::zeros() }
}

#[test]
fn weighted_estimate_converges_to_pseudo_inverse_as_r_e_vanishes() {
    // Remark B.1: R_F = I, R_e -> 0 gives eq. 10.8.
    let q = ready_pose();
    let j = jacobian(&q);
    let tau = JointVector::from_column_slice(&[0.3, -1.2, 0.4, 2.0, -0.1, 0.5, 0.05]);
    let pinv = pseudo_inverse(&j, &tau).unwrap();
    // Independent pseudo-inverse: nalgebra's SVD-based one of J^T.
    let svd_pinv = j.transpose().pseudo_inverse(1e-12).unwrap() * tau;
    assert!((pinv - svd_pinv).norm() < 1e-9 * svd_pinv.norm().max(1.0));
    let mut previous = f64::INFINITY;
    for eps in [1e-2, 1e-4, 1e-6, 1e-8] {
        let f = weighted(&j, &Vector6::repeat(1.0), &JointVector::repeat(eps), &tau).unwrap();
        let d = (f - pinv).norm();
        assert!(d < previous, "not converging at eps {eps}: {d}");
        previous = d;
    }
    assert!(previous < 1e-5 * pinv.norm(), "{previous}");
}

#[test]
fn woodbury_form_agrees_with_eq_10_9() {
    let mut rng = Pcg64::seed_from_u64(11);
    for _ in 0..20 {
        let q = random_config(&mut rng);
        let j = jacobian(&q);
        let r_f = Vector6::from_fn(|_, _| rng.random_range(0.01..10.0));
        let r_e = JointVector::from_fn(|_, _| rng.random_range(0.001..1.0));
        let tau = JointVector::from_fn(|_, _| rng.random_range(-3.0..3.0));
        let a = weighted(&j, &r_f, &r_e, &tau).unwrap();
        let b = woodbury(&j, &r_f, &r_e, &tau).unwrap();
        assert!((a - b).norm() < 1e-9 * a.norm().max(1.0), "{a:?} vs {b:?}");
    }
    // B.3 needs invertible weights; eq. 10.9 does not.
    let j = jacobian(&ready_pose());
    let tau = JointVector::repeat(0.1);
    let r_f = Vector6::new(1.0, 1.0, 1.0, 0.0, 0.0, 0.0);
    assert!(woodbury(&j, &r_f, &JointVector::repeat(0.1), &tau).is_err());
    assert!(weighted(&j, &r_f, &JointVector::repeat(0.1), &tau).is_ok());
}

#[test]
fn scaling_both_weights_leaves_the_estimate_unchanged() {
    let j = jacobian(&ready_pose());
    let w = Weights { r_e: [0.02, 0.05, 0.01, 0.03, 0.2, 0.1, 0.4], r_f: [1.0, 2.0, 3.0, 0.1, 0.2, 0.3] };
    let tau = JointVector::from_column_slice(&[0.1, 0.5, -0.2, 1.0, 0.0, 0.3, -0.1]);
    let est = |w: &Weights| weighted(&j, &Vector6::from(w.r_f), &JointVector::from(w.r_e), &tau).unwrap();
    let a = est(&w);
    for k in [1e-3, 7.0, 1e4] {
        assert!((est(&w.scaled(k)) - a).norm() < 1e-9 * a.norm());
    }
}

#[test]
fn weighted_estimate_recovers_a_wrench_without_disturbance() {
    // With no disturbance, a large R_F relative to R_e reproduces the applied wrench.
    let q = ready_pose();
    let j = jacobian(&q);
    let f = Wrench::new(1.0, -2.0, 5.0, 0.1, -0.2, 0.05);
    let tau = j.transpose() * f;
    let est = weighted(&j, &Vector6::repeat(1e3), &JointVector::repeat(1e-6), &tau).unwrap();
    assert!((est - f).norm() < 1e-6, "{est:?}");
}

#[test]
fn singular_configuration_is_an_error_not_a_nan() {
    let arm = ArmModel::panda();
    // All zeros: joints 1, 3, 5 and 7 axes align, the Jacobian loses rank.
    let q = JointVector::zeros();
    assert!(manipulability(&jacobian(&q)) < 1e-9);
    for method in [Method::PseudoInverse, Method::Weighted(CalibrationOptions::default().initial)] {
        let est = Estimator::new(&arm, FrictionModel::default(), method).unwrap();
        let r = est.estimate(&sample_at(q, JointVector::zeros(), JointVector::repeat(1.0)));
        assert!(matches!(r, Err(EstimateError::Singular { .. })), "{r:?}");
    }
}

#[test]
fn non_finite_input_is_an_error() {
    let arm = ArmModel::panda();
    let est = Estimator::new(&arm, FrictionModel::default(), Method::PseudoInverse).unwrap();
    let mut tau = JointVector::zeros();
    tau[3] = f64::NAN;
    let r = est.estimate(&sample_at(ready_pose(), JointVector::zeros(), tau));
    assert!(matches!(r, Err(EstimateError::NonFiniteInput { what: "tau_mot", .. })), "{r:?}");
}

#[test]
fn negative_weights_are_rejected() {
    let mut w = CalibrationOptions::default().initial;
    w.r_e[2] = -1.0;
    w.r_f[0] = f64::NAN;
    let errs = Estimator::new(&ArmModel::panda(), FrictionModel::default(), Method::Weighted(w)).unwrap_err();
    assert_eq!(errs.len(), 2);
    assert!(matches!(&errs[0], EstimateError::BadWeight { what, .. } if what == "R_e[3]"));
    assert!(matches!(&errs[1], EstimateError::BadWeight { what, .. } if what == "R_F[1]"));
}

/// Samples of a free-motion run whose friction is exactly eq. 10.10 with `truth`.
fn friction_run(truth: &[JointFriction; DOF], n: usize, noise: f64, seed: u64) -> Vec<JointSample> {
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            let dq = JointVector::from_fn(|_, _| rng.random_range(-1.5..1.5));
            let tau = JointVector::from_fn(|i, _| {
                let b = if dq[i] > 0.0 { truth[i].positive } else { truth[i].negative };
                b.coulomb + b.viscous * dq[i] + noise * rng.random_range(-1.0..1.0)
            });
            sample_at(ready_pose(), dq, tau)
        })
        .collect()
}

#[test]
fn identification_recovers_the_generating_coefficients() {
    let truth: [JointFriction; DOF] = std::array::from_fn(|i| {
        let k = i as f64;
        JointFriction {
            positive: Branch { coulomb: 0.3 + 0.1 * k, viscous: 0.2 + 0.05 * k, load: 0.0 },
            negative: Branch { coulomb: -(0.25 + 0.08 * k), viscous: 0.15 + 0.04 * k, load: 0.0 },
        }
    });
    let exact = identify(&friction_run(&truth, 400, 0.0, 1), &IdentificationOptions::default(), Span::default()).unwrap();
    let noisy = identify(&friction_run(&truth, 4000, 0.02, 2), &IdentificationOptions::default(), Span::default()).unwrap();
    for i in 0..DOF {
        for (got, want) in [(exact.joints[i].positive, truth[i].positive), (exact.joints[i].negative, truth[i].negative)] {
            assert!((got.coulomb - want.coulomb).abs() < 1e-10 && (got.viscous - want.viscous).abs() < 1e-10);
        }
        for (got, want) in [(noisy.joints[i].positive, truth[i].positive), (noisy.joints[i].negative, truth[i].negative)] {
            assert!((got.coulomb - want.coulomb).abs() < 5e-3, "joint {i}: {got:?} vs {want:?}");
            assert!((got.viscous - want.viscous).abs() < 5e-3, "joint {i}: {got:?} vs {want:?}");
        }
    }
    // The compensation evaluates the identified branches.
    let dq = JointVector::from_column_slice(&[0.5, -0.5, 0.0, 1.0, -1.0, 0.0005, 0.2]);
    let t = exact.torque(&dq);
    assert!((t[0] - (0.3 + 0.2 * 0.5)).abs() < 1e-9);
    assert!((t[1] - (-(0.25 + 0.08) + (0.15 + 0.04) * -0.5)).abs() < 1e-9);
    assert_eq!(t[2], 0.0);
    assert_eq!(t[5], 0.0, "inside the deadband");
}

#[test]
fn identification_names_the_joint_with_too_few_samples_of_one_sign() {
    let truth = [JointFriction::default(); DOF];
    let mut run = friction_run(&truth, 300, 0.0, 3);
    for s in run.iter_mut() {
        s.dq[4] = s.dq[4].abs() + 0.01; // joint 5 only ever moves forward
    }
    let errs = identify(&run, &IdentificationOptions::default(), Span::new(0, 9)).unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert_eq!(errs[0], EstimateError::TooFewSamples { joint: 5, sign: "negative", found: 0, needed: 20, location: Span::new(0, 9) });
    let msg = errs[0].to_string();
    assert_eq!(msg, "joint 5: 0 samples with negative speed, identification needs at least 20");
}

#[test]
fn identification_rejects_a_single_speed() {
    let truth = [JointFriction::default(); DOF];
    let mut run = friction_run(&truth, 300, 0.0, 4);
    for s in run.iter_mut() {
        s.dq[0] = if s.dq[0] > 0.0 { 0.5 } else { -0.5 };
    }
    let errs = identify(&run, &IdentificationOptions::default(), Span::default()).unwrap_err();
    assert_eq!(errs.len(), 2, "{errs:?}");
    assert!(errs.iter().all(|e| matches!(e, EstimateError::DegenerateSpeeds { joint: 1, .. })));
}

#[test]
fn calibration_gradient_matches_finite_differences() {
    let mut rng = Pcg64::seed_from_u64(5);
    let rows: Vec<(Jacobian, JointVector, Wrench)> = (0..30)
        .map(|_| {
            let q = random_config(&mut rng);
            let j = jacobian(&q);
            let f = Wrench::new(0.0, 0.0, -9.81, 0.0, 0.0, 0.0);
            let tau = j.transpose() * f + JointVector::from_fn(|_, _| rng.random_range(-0.3..0.3));
            (j, tau, f)
        })
        .collect();
    for (structure, fixed) in [(RfStructure::Diagonal, Some(2)), (RfStructure::Isotropic, Some(2)), (RfStructure::Isotropic, None), (RfStructure::Diagonal, None)] {
    let p = Problem::with_r_e(rows.iter().map(|r| Row::new(r.0, r.1, r.2)).collect(), [1.0, 1.0, 1.0, 0.2, 0.2, 0.2], &CalibrationOptions::default().initial, structure, fixed, 1e-3);
    let groups = if structure == RfStructure::Diagonal { 6 } else { 2 };
    assert_eq!(p.dimension(), if fixed.is_some() { DOF + groups - 1 } else { groups });
    assert_gradient_is_numeric(&p, &format!("{structure:?}"));
    }
}

#[test]
fn calibration_errors_are_clear() {
    let arm = ArmModel::panda();
    let f = FrictionModel::default();
    let none = calibrate(&arm, &f, &[], &CalibrationOptions::default()).unwrap_err();
    assert!(matches!(&none[0], EstimateError::Calibration { reason, .. } if reason.contains("no usable")));
    let samples = vec![sample_at(ready_pose(), JointVector::zeros(), JointVector::zeros()); 5];
    let torque_only = Wrench::new(0.0, 0.0, 0.0, 1.0, 0.0, 0.0);
    let zero = calibrate(&arm, &f, &[KnownLoadRun { samples: &samples, wrench: torque_only }], &CalibrationOptions::default()).unwrap_err();
    assert!(matches!(&zero[0], EstimateError::Calibration { reason, .. } if reason.contains("zero in every weighted")));
}

#[test]
fn inverse_dynamics_gravity_matches_point_jacobians() {
    let arm = ArmModel::panda();
    let chain = arm.chain();
    let g = Vector3::new(0.0, 0.0, -GRAVITY);
    let mut rng = Pcg64::seed_from_u64(6);
    for _ in 0..5 {
        let q = random_config(&mut rng);
        let z = JointVector::zeros();
        let a = inverse_dynamics(&chain, &truth::dynamic_links(&arm, &chain), &chain.joint_frames(&q), &z, &z, &g);
        let b = gravity_by_jacobians(&arm, &chain, &q, &g);
        assert!((a - b).norm() < 1e-9, "{a:?} vs {b:?}");
    }
}

#[test]
fn inverse_dynamics_inertia_matches_the_jacobian_mass_matrix() {
    // H(q) = sum m J_v^T J_v + J_w^T R I R^T J_w; RNEA with dq = 0, g = 0 gives H ddq.
    let mut arm = ArmModel::panda();
    arm.tool_inertial.mass = 0.0;
    arm.tool_inertial.inertia = [0.0; 6];
    let chain = arm.chain();
    let q = ready_pose();
    let frames = chain.joint_frames(&q);
    let mut h = nalgebra::SMatrix::<f64, DOF, DOF>::zeros();
    for (k, l) in arm.links.iter().enumerate() {
        let c = frames[k] * nalgebra::Point3::from(l.com);
        let j = jacobian_at(&frames, &c.coords, k + 1);
        let jv = j.fixed_rows::<3>(0).into_owned();
        let jw = j.fixed_rows::<3>(3).into_owned();
        let r = frames[k].rotation.matrix();
        h += l.mass * jv.transpose() * jv + jw.transpose() * (r * l.inertia_matrix() * r.transpose()) * jw;
    }
    let ddq = JointVector::from_column_slice(&[0.5, -1.0, 0.3, 0.8, -0.2, 1.1, -0.7]);
    let z = JointVector::zeros();
    let tau = inverse_dynamics(&chain, &truth::dynamic_links(&arm, &chain), &frames, &z, &ddq, &Vector3::zeros());
    assert!((tau - h * ddq).norm() < 1e-9, "{tau:?} vs {:?}", h * ddq);
}

#[test]
fn truth_is_reproducible_from_its_seed_and_differs_across_seeds() {
    let state = truth::JointState { q: ready_pose(), dq: JointVector::repeat(0.2), ddq: JointVector::repeat(0.1) };
    let f = Wrench::new(0.0, 0.0, 3.0, 0.0, 0.0, 0.0);
    let a = TruthModel::panda(42).sample(0.0, &state, &f);
    let b = TruthModel::panda(42).sample(0.0, &state, &f);
    let c = TruthModel::panda(43).sample(0.0, &state, &f);
    assert_eq!(a, b);
    assert_ne!(a.tau_mot, c.tau_mot);
    // The controller's compensation does not depend on the seed: it uses the model.
    assert_eq!(a.tau_grav, c.tau_grav);
}

#[test]
fn stribeck_friction_is_harder_than_the_estimators_model() {
    let j = StribeckJoint { coulomb_pos: 0.5, coulomb_neg: 0.4, static_ratio: 1.5, stribeck_speed: 0.05, viscous: 0.2, load_coeff: 0.01, smoothing: 0.002 };
    // Breakaway above Coulomb at low speed, Coulomb + viscous at high speed.
    assert!((j.torque(0.02, 0.0) - 0.5).abs() > 0.1);
    assert!((j.torque(1.0, 0.0) - (0.5 + 0.2)).abs() < 1e-6);
    assert!((j.torque(-1.0, 0.0) - (-0.4 - 0.2)).abs() < 1e-6);
    // Load dependence.
    assert!((j.torque(1.0, 20.0) - j.torque(1.0, 0.0) - 0.2).abs() < 1e-6);
}

#[test]
fn excitation_derivatives_are_consistent() {
    let arm = ArmModel::panda();
    let e = Excitation::random(&arm, &ready_pose(), 0.6, 9);
    let h = 1e-5;
    for t in [0.0, 1.3, 7.9] {
        let (a, b, s) = (e.state(t - h), e.state(t + h), e.state(t));
        assert!(((b.q - a.q) / (2.0 * h) - s.dq).norm() < 1e-6);
        assert!(((b.dq - a.dq) / (2.0 * h) - s.ddq).norm() < 1e-5);
    }
    // Inside the limits over a long run, even from a centre close to a limit.
    let mut near = ready_pose();
    near[3] = -0.2;
    for e in [e, Excitation::random(&arm, &near, 1.0, 10)] {
        for k in 0..20_000 {
            let s = e.state(k as f64 * 0.004);
            for i in 0..DOF {
                assert!(s.q[i] > arm.limits[i][0] && s.q[i] < arm.limits[i][1], "joint {} at {}", i + 1, s.q[i]);
            }
        }
    }
}

#[test]
fn detection_counts_delay_and_false_alarms() {
    // Exact torques of a step along z, no friction: the baseline sees it at once.
    let arm = ArmModel::panda();
    let j = jacobian(&ready_pose());
    let est = Estimator::new(&arm, FrictionModel::default(), Method::PseudoInverse).unwrap();
    let samples: Vec<JointSample> = (0..20)
        .map(|k| {
            let fz = if k >= 10 { 1.0 } else if k == 3 { 0.9 } else { 0.0 };
            let tau = j.transpose() * Wrench::new(0.0, 0.0, fz, 0.0, 0.0, 0.0);
            sample_at(ready_pose(), JointVector::zeros(), tau)
        })
        .collect();
    let d = detection(&est, &samples, 10, &Vector3::z(), &[0.8, 1.0 - 1e-9, 1.5]).unwrap();
    assert_eq!(d[0].delay_cycles, Some(0));
    assert_eq!(d[0].false_alarms, 1);
    assert_eq!(d[1].delay_cycles, Some(0));
    assert_eq!(d[1].false_alarms, 0);
    assert_eq!(d[2].delay_cycles, None);
}

#[test]
fn calibrated_estimator_beats_the_pseudo_inverse_on_held_out_contacts() {
    // The chapter 10 procedure end to end on the simulated Panda, small enough for a
    // debug-build test. The target is 2x; on this truth model the full-size run
    // (benches/estimate.rs, BENCHMARKS.md) reaches it with the speed-dependent R_e
    // (1.71x with a constant R_e). At this size (1,500 calibration samples) the fit is
    // much weaker, so only "better than the baseline" is asserted here.
    let scenario = Scenario { free_cycles: 2500, calibration_cycles: 1500, heldout_cycles: 1500, step_cycles: 200, max_iterations: 60, ..Scenario::default() };
    let r = run_procedure(&scenario, &[0.8]).unwrap();
    assert!(r.calibration.rms_final < 0.8 * r.calibration.rms_initial, "{:?}", r.calibration);
    assert!(r.heldout.rms_ratio >= 1.05, "calibrated {:?} vs baseline {:?}", r.heldout.calibrated, r.heldout.baseline);
    assert!(r.heldout.calibrated.peak < r.heldout.baseline.peak);
}

#[test]
fn a_free_diagonal_r_f_learns_that_lateral_forces_are_zero() {
    // A calibration mass loads the TCP only vertically, so the literal eq. 10.16 drives
    // the lateral force variances far below the vertical one; the isotropic default
    // cannot.
    let mut truth = TruthModel::panda(21);
    let arm = truth.model.clone();
    let traj = Excitation::random(&arm, &ready_pose(), 0.6, 22);
    let load = load_wrench(&arm, 1.0);
    let run = truth::simulate_run(&mut truth, &traj, 600, 0.004, |_, _| load);
    let free = truth::simulate_run(&mut truth, &Excitation::random(&arm, &ready_pose(), 0.6, 23), 1500, 0.004, |_, _| Wrench::zeros());
    let friction = identify(&free, &IdentificationOptions::default(), Span::default()).unwrap();
    let runs = [KnownLoadRun { samples: &run, wrench: load }];
    let opts = CalibrationOptions { max_iterations: 40, ..CalibrationOptions::default() };
    let diagonal = calibrate(&arm, &friction, &runs, &CalibrationOptions { structure: RfStructure::Diagonal, ..opts }).unwrap();
    let isotropic = calibrate(&arm, &friction, &runs, &opts).unwrap();
    let w = diagonal.weights.r_f;
    assert!(w[0].min(w[1]) < 0.1 * w[2], "{w:?}");
    let w = isotropic.weights.r_f;
    assert!(w[0] == w[1] && w[1] == w[2] && w[3] == w[4] && w[4] == w[5], "{w:?}");
}

#[test]
fn log_round_trips() {
    let arm = ArmModel::panda();
    let mut truth = TruthModel::panda(1);
    let traj = Excitation::random(&arm, &ready_pose(), 0.3, 2);
    let samples = truth::simulate_run(&mut truth, &traj, 5, 0.004, |k, _| Wrench::new(0.0, 0.0, k as f64, 0.0, 0.0, 0.0));
    let log = JointLog { wrench: Some((0..5).map(|k| Wrench::new(0.0, 0.0, k as f64, 0.0, 0.0, 0.0)).collect()), samples, ..JointLog::default() };
    let mut buf = Vec::new();
    write_log(&mut buf, &log).unwrap();
    let back = read_log(buf.as_slice()).unwrap();
    assert_eq!(back.samples, log.samples);
    assert_eq!(back.wrench, log.wrench);
    assert_eq!(back.lines, vec![2, 3, 4, 5, 6]);
}

fn csv_text(rows: usize, edit: impl Fn(&mut Vec<String>, &mut Vec<Vec<String>>)) -> String {
    let mut header = log::header(false);
    let mut body: Vec<Vec<String>> = (0..rows).map(|k| header.iter().enumerate().map(|(c, _)| format!("{}", (k * 100 + c) as f64 * 0.001)).collect()).collect();
    edit(&mut header, &mut body);
    let mut s = header.join(",") + "\n";
    for r in body {
        s += &(r.join(",") + "\n");
    }
    s
}

#[test]
fn log_reports_missing_columns() {
    let text = csv_text(2, |h, b| {
        let i = h.iter().position(|c| c == "tau_ff3").unwrap();
        h.remove(i);
        for r in b.iter_mut() {
            r.remove(i);
        }
    });
    let errs = read_log(text.as_bytes()).unwrap_err();
    assert_eq!(errs.len(), 1, "{errs:?}");
    assert!(matches!(&errs[0], EstimateError::MissingColumn { column, .. } if column == "tau_ff3"));
}

#[test]
fn log_reports_nan_and_bad_numbers_with_their_line() {
    let text = csv_text(4, |h, b| {
        let c = h.iter().position(|c| c == "dq2").unwrap();
        b[1][c] = "NaN".into();
        b[3][0] = "1.2.3".into();
    });
    let errs = read_log(text.as_bytes()).unwrap_err();
    assert_eq!(errs.len(), 2, "{errs:?}");
    assert!(matches!(&errs[0], EstimateError::NonFinite { line: 3, column, .. } if column == "dq2"));
    assert!(matches!(&errs[1], EstimateError::BadNumber { line: 5, column, value, .. } if column == "time" && value == "1.2.3"));
    // The span covers the offending row.
    if let EstimateError::NonFinite { location, .. } = &errs[0] {
        let row = &text[location.start..location.end];
        assert!(row.contains("NaN") && !row.contains('\n'), "{row}");
    }
}

#[test]
fn log_reports_mismatched_joint_counts_and_short_rows() {
    let six = log::header(false).into_iter().filter(|c| !c.ends_with('7')).collect::<Vec<_>>().join(",") + "\n";
    let errs = read_log(six.as_bytes()).unwrap_err();
    assert_eq!(errs.len(), 5, "{errs:?}");
    assert!(errs.iter().all(|e| matches!(e, EstimateError::JointCount { found: 6, expected: 7, .. })));
    let short = csv_text(3, |_, b| {
        b[2].pop();
    });
    let errs = read_log(short.as_bytes()).unwrap_err();
    assert!(matches!(errs[..], [EstimateError::RowLength { line: 4, found: 35, expected: 36, .. }]), "{errs:?}");
    let empty = log::header(false).join(",") + "\n";
    assert!(matches!(read_log(empty.as_bytes()).unwrap_err()[..], [EstimateError::EmptyLog { .. }]));
}

#[test]
fn every_code_has_an_explanation() {
    for (code, text) in EXPLANATIONS.iter().chain(crate::kinematics::EXPLANATIONS) {
        assert!(code.starts_with("skillc::estimate::") || code.starts_with("skillc::kinematics::"));
        assert!(text.len() > 20);
    }
    assert_eq!(EXPLANATIONS.len(), 16);
}


#[test]
fn estimator_uses_the_woodbury_form_only_for_invertible_weights() {
    // Strictly positive weights go through B.3, a zero entry through eq. 10.9; both
    // must give eq. 10.9's value.
    let arm = ArmModel::panda();
    let q = ready_pose();
    let j = jacobian(&q);
    let tau = JointVector::from_column_slice(&[0.3, -1.2, 0.4, 2.0, -0.1, 0.5, 0.05]);
    for w in [
        Weights { r_e: [0.02, 0.05, 0.01, 0.03, 0.2, 0.1, 0.4], r_f: [1.0, 2.0, 3.0, 0.1, 0.2, 0.3] },
        Weights { r_e: [0.02, 0.0, 0.01, 0.03, 0.2, 0.1, 0.4], r_f: [1.0, 2.0, 3.0, 0.0, 0.0, 0.0] },
    ] {
        let est = Estimator::new(&arm, FrictionModel::default(), Method::Weighted(w)).unwrap();
        let got = est.estimate(&sample_at(q, JointVector::zeros(), tau)).unwrap();
        let want = weighted(&j, &Vector6::from(w.r_f), &JointVector::from(w.r_e), &tau).unwrap();
        assert!((got - want).norm() < 1e-9 * want.norm().max(1.0), "{got:?} vs {want:?}");
    }
}

#[test]
fn free_motion_r_e_is_the_residual_variance_per_joint() {
    // tau_bar = e with a known spread per joint: uniform on [-a, a] has variance a^2/3.
    let mut rng = Pcg64::seed_from_u64(8);
    let spread = [0.1, 0.5, 0.2, 1.0, 0.05, 0.3, 0.02];
    let run: Vec<JointSample> = (0..20_000)
        .map(|_| {
            let e = JointVector::from_fn(|i, _| spread[i] * rng.random_range(-1.0..1.0));
            sample_at(ready_pose(), JointVector::zeros(), e)
        })
        .collect();
    let r_e = free_motion_r_e(&FrictionModel::default(), &run).unwrap();
    for i in 0..DOF {
        let want = spread[i] * spread[i] / 3.0;
        assert!((r_e[i] - want).abs() < 0.05 * want, "joint {}: {} vs {want}", i + 1, r_e[i]);
    }
    assert_eq!(free_motion_r_e(&FrictionModel::default(), &[]), None);
    let mut bad = run[0];
    bad.tau_mot[2] = f64::INFINITY;
    assert_eq!(free_motion_r_e(&FrictionModel::default(), &[bad]), None);
}

#[test]
fn calibration_can_hold_r_e_and_fit_every_r_f_group() {
    let mut truth = TruthModel::panda(31);
    let arm = truth.model.clone();
    let load = load_wrench(&arm, 1.0);
    let run = truth::simulate_run(&mut truth, &Excitation::random(&arm, &ready_pose(), 0.6, 32), 400, 0.004, |_, _| load);
    let free = truth::simulate_run(&mut truth, &Excitation::random(&arm, &ready_pose(), 0.6, 33), 1500, 0.004, |_, _| Wrench::zeros());
    let friction = identify(&free, &IdentificationOptions::default(), Span::default()).unwrap();
    let mut opts = CalibrationOptions { max_iterations: 40, fit_r_e: false, ..CalibrationOptions::default() };
    opts.initial.r_e = free_motion_r_e(&friction, &free).unwrap();
    let fit = calibrate(&arm, &friction, &[KnownLoadRun { samples: &run, wrench: load }], &opts).unwrap();
    assert_eq!(fit.weights.r_e, opts.initial.r_e);
    assert_ne!(fit.weights.r_f[0], opts.initial.r_f[0], "the force group is fitted");
    assert!(fit.rms_final < fit.rms_initial, "{fit:?}");
}

#[test]
fn load_dependent_identification_recovers_the_load_term() {
    // Friction c + b dq + l |tau_ff + tau_grav| on a free run whose gravity load varies.
    let mut rng = Pcg64::seed_from_u64(12);
    let coeff = |i: usize, positive: bool| {
        let k = i as f64;
        if positive { Branch { coulomb: 0.3 + 0.1 * k, viscous: 0.2, load: 0.01 + 0.002 * k } } else { Branch { coulomb: -0.25, viscous: 0.15 + 0.01 * k, load: -0.015 } }
    };
    let run: Vec<JointSample> = (0..3000)
        .map(|_| {
            // Outside the deadband, where the model compensates.
            let dq = JointVector::from_fn(|_, _| rng.random_range(0.01..1.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 });
            let grav = JointVector::from_fn(|_, _| rng.random_range(-30.0..30.0));
            let fric = JointVector::from_fn(|i, _| {
                let b = coeff(i, dq[i] > 0.0);
                b.coulomb + b.viscous * dq[i] + b.load * grav[i].abs()
            });
            JointSample { time: 0.0, q: ready_pose(), dq, tau_mot: grav + fric, tau_ff: JointVector::zeros(), tau_grav: grav }
        })
        .collect();
    let opts = IdentificationOptions { load_dependent: true, ..IdentificationOptions::default() };
    let model = identify(&run, &opts, Span::default()).unwrap();
    assert!(model.is_load_dependent());
    for i in 0..DOF {
        for (got, want) in [(model.joints[i].positive, coeff(i, true)), (model.joints[i].negative, coeff(i, false))] {
            assert!((got.coulomb - want.coulomb).abs() < 1e-9 && (got.viscous - want.viscous).abs() < 1e-9 && (got.load - want.load).abs() < 1e-9, "joint {i}: {got:?} vs {want:?}");
        }
    }
    // The compensation removes the friction exactly; the plain model cannot.
    let plain = identify(&run, &IdentificationOptions { load_dependent: false, ..opts }, Span::default()).unwrap();
    assert!(!plain.is_load_dependent());
    let worst = |m: &FrictionModel| run.iter().map(|s| (s.tau_tilde() - m.compensation(s)).amax()).fold(0.0, f64::max);
    assert!(worst(&model) < 1e-9, "{}", worst(&model));
    assert!(worst(&plain) > 0.1, "{}", worst(&plain));
}

fn random_speed_weights(rng: &mut Pcg64, profile: SpeedProfile) -> SpeedWeights {
    SpeedWeights {
        b: std::array::from_fn(|_| rng.random_range(0.0..0.5)),
        speed: std::array::from_fn(|_| rng.random_range(0.005..0.2)),
        profile,
    }
}

#[test]
fn speed_dependent_r_e_is_diagonal_psd_and_largest_at_standstill() {
    let mut rng = Pcg64::seed_from_u64(41);
    for profile in [SpeedProfile::Lorentzian, SpeedProfile::Gaussian] {
        for _ in 0..50 {
            let s = random_speed_weights(&mut rng, profile);
            let r_e = JointVector::from_fn(|_, _| rng.random_range(0.0..0.1));
            let standstill = s.r_e_at(&r_e, &JointVector::zeros());
            for i in 0..DOF {
                assert!((standstill[i] - (r_e[i] + s.b[i])).abs() < 1e-15, "w(0) = 1");
            }
            let dq = JointVector::from_fn(|_, _| rng.random_range(-2.0..2.0));
            let at = s.r_e_at(&r_e, &dq);
            let faster = s.r_e_at(&r_e, &(dq * 2.0));
            for i in 0..DOF {
                // Between the sliding variance and the standstill variance, falling with |dq|.
                assert!(at[i] >= r_e[i] && at[i] <= standstill[i], "joint {i}: {} not in [{}, {}]", at[i], r_e[i], standstill[i]);
                assert!(faster[i] <= at[i]);
                // Symmetric in the speed's sign.
                assert_eq!(s.r_e_at(&r_e, &(-dq))[i], at[i]);
            }
        }
        // Far from standstill the speed term vanishes.
        let s = SpeedWeights { b: [1.0; DOF], speed: [0.01; DOF], profile };
        let r = s.r_e_at(&JointVector::repeat(0.02), &JointVector::repeat(100.0));
        assert!(r.iter().all(|v| (v - 0.02).abs() < 1e-7), "{r:?}");
    }
}

#[test]
fn zero_b_reproduces_the_constant_estimator_exactly() {
    let arm = ArmModel::panda();
    let mut rng = Pcg64::seed_from_u64(42);
    let friction = FrictionModel { joints: [JointFriction { positive: Branch { coulomb: 0.3, viscous: 0.1, load: 0.0 }, negative: Branch { coulomb: -0.3, viscous: 0.1, load: 0.0 } }; DOF], deadband: 1e-3 };
    for w in [
        Weights { r_e: [0.02, 0.05, 0.01, 0.03, 0.2, 0.1, 0.4], r_f: [1.0, 1.0, 1.0, 0.1, 0.1, 0.1] },
        Weights { r_e: [0.02, 0.0, 0.01, 0.03, 0.2, 0.1, 0.4], r_f: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0] },
    ] {
        let constant = Estimator::new(&arm, friction, Method::Weighted(w)).unwrap();
        let speed = Estimator::new(&arm, friction, Method::SpeedWeighted(w, SpeedWeights { b: [0.0; DOF], speed: [0.03; DOF], profile: SpeedProfile::Lorentzian })).unwrap();
        assert!(!speed.is_speed_dependent());
        for _ in 0..50 {
            let s = sample_at(random_config(&mut rng), JointVector::from_fn(|_, _| rng.random_range(-0.2..0.2)), JointVector::from_fn(|_, _| rng.random_range(-3.0..3.0)));
            // Bit for bit, errors (a near-singular random pose) included.
            assert_eq!(format!("{:?}", speed.estimate(&s)), format!("{:?}", constant.estimate(&s)));
        }
    }
    // The same through a calibration file: no `speed`, or all b zero.
    let text = serde_json::to_string(&Calibration { arm: "franka_panda".into(), friction, weights: CalibrationOptions::default().initial, speed: None, fit: None }).unwrap();
    assert!(!text.contains("speed"), "an absent speed term is not written: {text}");
    let cal = Calibration::from_json(&text).unwrap();
    assert_eq!(cal.method(), Method::Weighted(cal.weights));
}

#[test]
fn speed_dependent_estimate_is_eq_10_9_with_the_samples_r_e() {
    // Per sample the estimate is eq. 10.9 with R_e(dq): the Woodbury path (B.3, all
    // weights positive) and the 7x7 path (a zero R_e entry, b > 0 there) both agree
    // with it, and R_F = I, R_e(dq) -> 0 still gives the pseudo-inverse (remark B.1).
    let arm = ArmModel::panda();
    let mut rng = Pcg64::seed_from_u64(43);
    for profile in [SpeedProfile::Lorentzian, SpeedProfile::Gaussian] {
        for w in [
            Weights { r_e: [0.02, 0.05, 0.01, 0.03, 0.2, 0.1, 0.4], r_f: [1.0, 2.0, 3.0, 0.1, 0.2, 0.3] },
            Weights { r_e: [0.02, 0.0, 0.01, 0.03, 0.2, 0.1, 0.4], r_f: [1.0, 2.0, 3.0, 0.0, 0.0, 0.0] },
        ] {
            let s = random_speed_weights(&mut rng, profile);
            let est = Estimator::new(&arm, FrictionModel::default(), Method::SpeedWeighted(w, s)).unwrap();
            assert!(est.is_speed_dependent());
            for _ in 0..30 {
                let q = random_config(&mut rng);
                let dq = JointVector::from_fn(|_, _| rng.random_range(-0.3..0.3));
                let tau = JointVector::from_fn(|_, _| rng.random_range(-3.0..3.0));
                let r_e = s.r_e_at(&JointVector::from(w.r_e), &dq);
                assert!((est.r_e_at(&dq) - r_e).amax() < 1e-12);
                let want = weighted(&jacobian(&q), &Vector6::from(w.r_f), &r_e, &tau).unwrap();
                let got = est.estimate(&sample_at(q, dq, tau)).unwrap();
                assert!((got - want).norm() < 1e-9 * want.norm().max(1.0), "{got:?} vs {want:?}");
                // Speed matters: the constant-R_e estimate differs.
                let constant = weighted(&jacobian(&q), &Vector6::from(w.r_f), &JointVector::from(w.r_e), &tau).unwrap();
                assert!((constant - want).norm() > 1e-9);
            }
        }
    }
    let q = ready_pose();
    let tau = JointVector::from_column_slice(&[0.3, -1.2, 0.4, 2.0, -0.1, 0.5, 0.05]);
    // Remark B.1 needs R_e(dq) proportional to I: equal speed magnitudes (signs mixed).
    let dq = JointVector::from_column_slice(&[0.02, -0.02, 0.02, 0.02, -0.02, -0.02, 0.02]);
    let pinv = pseudo_inverse(&jacobian(&q), &tau).unwrap();
    let mut previous = f64::INFINITY;
    for eps in [1e-2, 1e-4, 1e-6, 1e-8] {
        let s = SpeedWeights { b: [3.0 * eps; DOF], speed: [0.03; DOF], profile: SpeedProfile::Lorentzian };
        let est = Estimator::new(&arm, FrictionModel::default(), Method::SpeedWeighted(Weights { r_e: [eps; DOF], r_f: [1.0; 6] }, s)).unwrap();
        let d = (est.estimate(&sample_at(q, dq, tau)).unwrap() - pinv).norm();
        assert!(d < previous, "not converging at eps {eps}: {d}");
        previous = d;
    }
    assert!(previous < 1e-5 * pinv.norm(), "{previous}");
}

#[test]
fn bad_speed_terms_are_rejected() {
    let w = CalibrationOptions::default().initial;
    let mut s = SpeedWeights::none();
    s.b[1] = -0.1;
    s.speed[4] = 0.0;
    let errs = Estimator::new(&ArmModel::panda(), FrictionModel::default(), Method::SpeedWeighted(w, s)).unwrap_err();
    assert_eq!(errs.len(), 2, "{errs:?}");
    assert!(matches!(&errs[0], EstimateError::BadWeight { what, .. } if what == "R_e speed term b[2]"));
    assert!(matches!(&errs[1], EstimateError::BadWeight { what, .. } if what == "R_e speed scale[5]"));
    let cal = Calibration { arm: "franka_panda".into(), friction: FrictionModel::default(), weights: w, speed: Some(s), fit: None };
    let errs = Calibration::from_json(&serde_json::to_string(&cal).unwrap()).unwrap_err();
    assert_eq!(errs.len(), 2, "{errs:?}");
}

#[test]
fn calibration_gradient_with_a_speed_term_matches_finite_differences() {
    let mut rng = Pcg64::seed_from_u64(44);
    let rows: Vec<(Jacobian, JointVector, Wrench, JointVector)> = (0..30)
        .map(|_| {
            let q = random_config(&mut rng);
            let j = jacobian(&q);
            let f = Wrench::new(0.0, 0.0, -9.81, 0.0, 0.0, 0.0);
            let dq = JointVector::from_fn(|_, _| rng.random_range(-0.15..0.15));
            // Larger disturbances near standstill, as with Stribeck friction.
            let tau = j.transpose() * f + JointVector::from_fn(|i, _| rng.random_range(-0.1..0.1) * (1.0 + 3.0 * (-(dq[i] / 0.03).powi(2)).exp()));
            (j, tau, f, dq)
        })
        .collect();
    for profile in [SpeedProfile::Lorentzian, SpeedProfile::Gaussian] {
        for (shared_speed, fixed) in [(true, Some(2)), (false, Some(2)), (true, None)] {
            let start = SpeedStart { b: JointVector::repeat(0.02), speed: JointVector::repeat(0.04), profile, shared_speed };
            let p = Problem::with_r_e(rows.iter().map(|r| Row::at(r.0, r.1, r.2, r.3)).collect(), [1.0, 1.0, 1.0, 0.2, 0.2, 0.2], &CalibrationOptions::default().initial, RfStructure::Isotropic, fixed, 1e-3).with_speed(start);
            let constant_part = if fixed.is_some() { DOF + 1 } else { 2 };
            assert_eq!(p.dimension(), constant_part + DOF + if shared_speed { 1 } else { DOF });
            assert_gradient_is_numeric(&p, &format!("{profile:?} shared {shared_speed}"));
        }
    }
    // With b = 0 the speed-term cost is the constant cost.
    let plain = Problem::with_r_e(rows.iter().map(|r| Row::at(r.0, r.1, r.2, r.3)).collect(), [1.0; 6], &CalibrationOptions::default().initial, RfStructure::Isotropic, Some(2), 0.0);
    let (r_e, r_f) = plain.weights(&[]);
    let zero = (JointVector::zeros(), JointVector::repeat(0.04), SpeedProfile::Lorentzian);
    assert_eq!(plain.data_cost(&r_e, &r_f).unwrap().0, plain.data_cost_at(&r_e, &r_f, Some(zero)).unwrap().cost);
}

#[test]
fn calibration_on_stribeck_friction_finds_a_positive_speed_term_that_beats_constant_r_e() {
    // The real arm's friction rises to its static level near standstill, which eq.
    // 10.10 does not follow: the fitted b is positive, the speed-dependent fit has the
    // lower calibration error, and it is also better on a held-out contact run.
    let mut truth = TruthModel::panda(51);
    let arm = truth.model.clone();
    let free = truth::simulate_run(&mut truth, &Excitation::random(&arm, &ready_pose(), 0.6, 52), 2500, 0.004, |_, _| Wrench::zeros());
    let friction = identify(&free, &IdentificationOptions::default(), Span::default()).unwrap();
    let load = load_wrench(&arm, 1.0);
    let run = truth::simulate_run(&mut truth, &Excitation::random(&arm, &ready_pose(), 0.6, 53), 3000, 0.004, |_, _| load);
    let mut opts = CalibrationOptions { max_iterations: 100, ..CalibrationOptions::default() };
    opts.initial.r_e = free_motion_r_e(&friction, &free).unwrap();
    let fit = calibrate(&arm, &friction, &[KnownLoadRun { samples: &run, wrench: load }], &opts).unwrap();
    let (Some(speed), Some(constant)) = (fit.speed, fit.constant) else { panic!("no speed term kept: {fit:?}") };
    assert!(speed.b.iter().all(|b| *b > 0.0) && speed.b.iter().sum::<f64>() > fit.weights.r_e.iter().sum::<f64>(), "{speed:?} vs {:?}", fit.weights);
    assert!(fit.rms_final < 0.95 * constant.rms_final, "{} vs {}", fit.rms_final, constant.rms_final);
    let wrenches = super::report::contact_episodes(1500, 0.004, 54);
    let held = truth::simulate_run(&mut truth, &Excitation::random(&arm, &ready_pose(), 0.4, 55), 1500, 0.004, |k, _| wrenches[k]);
    let with_speed = Estimator::new(&arm, friction, Method::SpeedWeighted(fit.weights, speed)).unwrap();
    let without = Estimator::new(&arm, friction, Method::Weighted(constant.weights)).unwrap();
    let a = super::report::error_stats(&with_speed, &held, &wrenches).unwrap();
    let b = super::report::error_stats(&without, &held, &wrenches).unwrap();
    assert!(a.rms < 0.95 * b.rms, "speed-dependent {a:?} vs constant {b:?}");
    // Without Stribeck friction (static = Coulomb level) near-standstill samples are
    // not worse, and the speed term buys little.
    let mut plain = TruthModel::panda(51);
    for f in plain.friction.iter_mut() {
        f.static_ratio = 1.0;
    }
    let free = truth::simulate_run(&mut plain, &Excitation::random(&arm, &ready_pose(), 0.6, 52), 2500, 0.004, |_, _| Wrench::zeros());
    let friction = identify(&free, &IdentificationOptions::default(), Span::default()).unwrap();
    let run = truth::simulate_run(&mut plain, &Excitation::random(&arm, &ready_pose(), 0.6, 53), 3000, 0.004, |_, _| load);
    opts.initial.r_e = free_motion_r_e(&friction, &free).unwrap();
    let flat = calibrate(&arm, &friction, &[KnownLoadRun { samples: &run, wrench: load }], &opts).unwrap();
    let gain = |f: &CalibrationResult| f.constant.map_or(1.0, |c| f.rms_final / c.rms_final);
    assert!(gain(&flat) > gain(&fit), "Stribeck {} vs none {}", gain(&fit), gain(&flat));
}

#[test]
fn the_truths_link_transforms_from_the_dh_rows_agree_with_the_frames() {
    // The real arm's torques take each link transform from the chain's DH constants and
    // two dot products of the frames; `inverse_dynamics` takes it from the frames alone.
    let arm = ArmModel::panda();
    let chain = arm.chain();
    let links = truth::dynamic_links(&arm, &chain);
    let g = Vector3::new(0.0, 0.0, -GRAVITY);
    let mut rng = Pcg64::seed_from_u64(61);
    let mut t = TruthModel::new(arm.clone(), 3);
    t.noise_std = [0.0; DOF];
    for _ in 0..20 {
        let q = random_config(&mut rng);
        let state = truth::JointState {
            q,
            dq: JointVector::from_fn(|_, _| rng.random_range(-1.0..1.0)),
            ddq: JointVector::from_fn(|_, _| rng.random_range(-3.0..3.0)),
        };
        let frames = chain.joint_frames(&q);
        let s = t.sample(0.0, &state, &Wrench::zeros());
        let ff = inverse_dynamics(&chain, &links, &frames, &state.dq, &state.ddq, &Vector3::zeros());
        let grav = inverse_dynamics(&chain, &links, &frames, &JointVector::zeros(), &JointVector::zeros(), &g);
        assert!((s.tau_ff - ff).amax() < 1e-9 * (1.0 + ff.amax()), "{:?} vs {ff:?}", s.tau_ff);
        assert!((s.tau_grav - grav).amax() < 1e-9 * (1.0 + grav.amax()), "{:?} vs {grav:?}", s.tau_grav);
        // The estimator's sum from the shared pass is the same sum.
        let j = chain.jacobian(&q);
        let (combined, apart) = t.sample_combined_at(0.0, &state, &Wrench::zeros(), &frames, &j, true);
        let apart = apart.unwrap();
        assert!((combined.tau_ff - (apart.tau_ff + apart.tau_grav)).amax() < 1e-9 * (1.0 + combined.tau_ff.amax()));
        assert_eq!(combined.tau_mot, apart.tau_mot);
    }
}

#[test]
fn a_clearance_is_proven_and_skips_only_checks_that_pass() {
    // Along random walks, some ending at the singular all-zero pose: every Jacobian a
    // clearance covers has at least twice the threshold's manipulability, and the
    // estimate with clearances is bit for bit the estimate with the check every time,
    // errors included.
    let arm = ArmModel::panda();
    let chain = arm.chain();
    let mut rng = Pcg64::seed_from_u64(62);
    let w = CalibrationOptions::default().initial;
    let speed = SpeedWeights { b: [0.05; DOF], speed: [0.05; DOF], profile: SpeedProfile::Lorentzian };
    let (mut easy_covered, mut easy_steps) = (0, 0);
    let methods = [Method::Weighted(w), Method::SpeedWeighted(w, speed), Method::PseudoInverse];
    for walk in 0..9 {
        let threshold = [1e-3, 2e-2, 5e-2][walk / 3];
        let est = Estimator::new(&arm, FrictionModel::default(), methods[walk % 3]).unwrap().with_min_manipulability(threshold);
        let mut clearance = None;
        let start = random_config(&mut rng);
        let step = JointVector::from_fn(|_, _| rng.random_range(-0.001..0.001));
        let n = 400;
        for k in 0..n {
            // The last third of every other walk heads to the singular pose.
            let singular = walk % 2 == 0 && k > 2 * n / 3;
            let q = if singular { start * (1.0 - (k - 2 * n / 3) as f64 / (n / 3) as f64) } else { start + step * k as f64 };
            let j = chain.jacobian(&q);
            let dq = step / 0.004;
            let tau = JointVector::from_fn(|_, _| rng.random_range(-2.0..2.0));
            let covered = clearance.as_ref().is_some_and(|c: &super::estimator::Clearance| c.covers(&j, threshold));
            if covered {
                assert!(manipulability(&j) >= 2.0 * threshold, "walk {walk} step {k}");
            }
            if walk < 2 && !singular {
                easy_steps += 1;
                easy_covered += usize::from(covered);
            }
            let want = est.estimate_with_jacobian_at(&j, &tau, &dq);
            let got = est.estimate_with_clearance(&j, &tau, &dq, &mut clearance);
            assert_eq!(format!("{got:?}"), format!("{want:?}"), "walk {walk} step {k}");
        }
    }
    // Clearances are found and used (the bound is conservative: on these random walks,
    // with about 0.001 rad per joint and step, about one check in five is skipped; on
    // the example run's slower motion nearly all are).
    assert!(easy_covered > easy_steps / 10, "{easy_covered} of {easy_steps}");
    // A non-finite Jacobian is never covered.
    let j = chain.jacobian(&ready_pose());
    let est = Estimator::new(&arm, FrictionModel::default(), Method::Weighted(w)).unwrap();
    let mut clearance = None;
    assert!(est.estimate_with_clearance(&j, &JointVector::repeat(0.1), &JointVector::zeros(), &mut clearance).is_ok());
    let c = clearance.expect("a clearance at the ready pose");
    assert!(c.covers(&j, est.min_manipulability()));
    let mut bad = j;
    bad[(2, 3)] = f64::NAN;
    assert!(!c.covers(&bad, est.min_manipulability()));
    assert!(!c.covers(&j, 2.0 * est.min_manipulability()), "another threshold");
    // Near a singular pose with a threshold tiny enough that the check still passes, the
    // check's rounding could exceed the factor-2 margin: no clearance is offered there.
    let near = chain.jacobian(&JointVector::repeat(1e-7));
    let tiny = Estimator::new(&arm, FrictionModel::default(), Method::Weighted(w)).unwrap().with_min_manipulability(1e-300);
    let mut clearance = None;
    assert!(tiny.estimate_with_clearance(&near, &JointVector::repeat(0.1), &JointVector::zeros(), &mut clearance).is_ok());
    assert!(clearance.is_none(), "an ill-conditioned Jacobian gets no clearance");
}
