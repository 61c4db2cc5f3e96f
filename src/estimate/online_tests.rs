//! Tests of the online methods: the momentum terms against the RNEA, the observer's
//! first-order response and its zero residual in free motion, independence of the
//! controller's acceleration terms, the Kalman filter's fixed point (eq. 10.9), the tare.

use nalgebra::Vector3;

use super::estimator::{weighted, Method, Weights};
use super::kalman::WrenchKalman;
use super::momentum::MomentumModel;
use super::observer::MomentumObserver;
use super::online::{run, EstimationMethod, Online, OnlineEstimator, OnlineOptions};
use super::report::ready_pose;
use super::rnea::inverse_dynamics;
use super::truth::{dynamic_links, JointState, StribeckJoint, TruthModel};
use super::{Calibration, Estimator, FrictionModel, JointSample, GRAVITY};
use crate::kinematics::{ArmModel, JointVector, Wrench, DOF};

const DT: f64 = 0.004;

/// A real arm equal to the controller's model, without friction and noise.
fn exact_truth() -> TruthModel {
    let mut t = TruthModel::panda(3);
    let m = t.model.clone();
    t.set_real(m);
    t.noise_std = [0.0; DOF];
    t.friction = [StribeckJoint { coulomb_pos: 0.0, coulomb_neg: 0.0, static_ratio: 1.0, stribeck_speed: 1.0, viscous: 0.0, load_coeff: 0.0, smoothing: 1.0 }; DOF];
    t
}

fn calibration(weights: Weights) -> Calibration {
    Calibration { arm: "franka_panda".into(), friction: FrictionModel::default(), weights, speed: None, fit: None }
}

fn weights() -> Weights {
    Weights { r_e: [0.01, 0.02, 0.01, 0.03, 0.01, 0.02, 0.01], r_f: [1.0, 2.0, 1.5, 0.01, 0.02, 0.01] }
}

/// Joint states along a smooth path, with speeds and accelerations as backward
/// differences of the angles, as the simulator's joint model makes them.
fn backward_states(n: usize) -> Vec<JointState> {
    let c = ready_pose();
    let q_at = |k: usize| {
        let t = k as f64 * DT;
        JointVector::from_fn(|i, _| c[i] + 0.3 * (1.3 * t + i as f64).sin() * (0.7 + 0.1 * i as f64))
    };
    let mut out: Vec<JointState> = Vec::with_capacity(n);
    let mut dq_prev = JointVector::zeros();
    for k in 0..n {
        let q = q_at(k);
        let dq = if k == 0 { JointVector::zeros() } else { (q - q_at(k - 1)) / DT };
        let ddq = if k == 0 { JointVector::zeros() } else { (dq - dq_prev) / DT };
        dq_prev = dq;
        out.push(JointState { q, dq, ddq });
    }
    out
}

#[test]
fn momentum_terms_match_the_rnea() {
    momentum_terms_match_the_rnea_on(&ArmModel::panda());
}

#[test]
fn momentum_terms_match_the_rnea_with_a_prismatic_joint() {
    // The Panda with its third joint sliding along its axis (joint value in m) and its
    // fifth too: both joint kinds of the RNEA and the momentum pass, side by side.
    let mut arm = ArmModel::panda();
    arm.prismatic = crate::kinematics::Prismatic(0b0001_0100);
    momentum_terms_match_the_rnea_on(&arm);
}

fn momentum_terms_match_the_rnea_on(arm: &ArmModel) {
    let arm = arm.clone();
    let chain = arm.chain();
    let links = dynamic_links(&arm, &chain);
    let model = MomentumModel::new(&arm, &chain);
    let g = Vector3::new(0.0, 0.0, -GRAVITY);
    let zero = JointVector::zeros();
    let q = ready_pose() + JointVector::from_fn(|i, _| 0.1 * (i as f64 + 1.0).sin());
    let dq = JointVector::from_fn(|i, _| 0.4 * (2.0 * i as f64 + 0.5).cos());
    let frames = chain.joint_frames(&q);
    let t = model.terms(&frames, &dq);
    // p = M dq: the RNEA with dq as the acceleration, at rest, without gravity.
    let p = inverse_dynamics(&chain, &links, &frames, &zero, &dq, &Vector3::zeros());
    assert!((t.p - p).norm() < 1e-12 * (1.0 + p.norm()), "p {} vs {}", t.p, p);
    let grav = inverse_dynamics(&chain, &links, &frames, &zero, &zero, &g);
    assert!((t.gravity - grav).norm() < 1e-10 * (1.0 + grav.norm()), "g {} vs {}", t.gravity, grav);
    // C^T dq = Mdot dq - C dq, Mdot dq by a central difference along dq.
    let h = 1e-6;
    let m_dq = |q: JointVector| inverse_dynamics(&chain, &links, &chain.joint_frames(&q), &zero, &dq, &Vector3::zeros());
    let mdot_dq = (m_dq(q + dq * h) - m_dq(q - dq * h)) / (2.0 * h);
    let c_dq = inverse_dynamics(&chain, &links, &frames, &dq, &zero, &Vector3::zeros());
    let ct = mdot_dq - c_dq;
    assert!((t.coriolis_t - ct).norm() < 1e-6 * (1.0 + ct.norm()), "C^T dq {} vs {}", t.coriolis_t, ct);
    assert!(ct.norm() > 1e-3, "the test speed gives a Coriolis term");
    // And C^T dq = dT/dq (kinetic energy gradient), by central differences per joint.
    let energy = |q: JointVector| 0.5 * dq.dot(&model.terms(&chain.joint_frames(&q), &dq).p);
    for k in 0..DOF {
        let e = JointVector::from_fn(|i, _| if i == k { h } else { 0.0 });
        let d = (energy(q + e) - energy(q - e)) / (2.0 * h);
        assert!((t.coriolis_t[k] - d).abs() < 1e-6, "dT/dq_{k}: {} vs {d}", t.coriolis_t[k]);
    }
}

#[test]
fn the_observer_follows_a_constant_contact_torque_as_a_first_order_lag() {
    let arm = ArmModel::panda();
    let mut truth = exact_truth();
    let options = OnlineOptions::default();
    let mut obs = MomentumObserver::new(&arm, &calibration(weights()), &options).unwrap();
    let at = JointState { q: ready_pose(), ..JointState::default() };
    let f = Wrench::new(1.0, -2.0, 5.0, 0.1, 0.0, -0.05);
    let step_at = 20;
    let a = (-options.observer_bandwidth * DT).exp();
    let j = arm.chain().jacobian(&at.q);
    let tau = j.transpose() * f;
    for k in 0..300 {
        let s = truth.sample(k as f64 * DT, &at, &if k >= step_at { f } else { Wrench::zeros() });
        obs.step(&s).unwrap();
        let r = obs.residual();
        if k < step_at {
            assert!(r.norm() < 1e-9, "no contact, no residual: {r}");
        } else {
            // The sampled step response of dr/dt = K_O (tau - r).
            let n = k - step_at + 1;
            let want = tau * (1.0 - a.powi(n));
            assert!((r - want).norm() < 1e-9 * tau.norm(), "cycle {k}: {r} vs {want}");
        }
    }
    // 63 % of the step one time constant after it (to the cycle).
    assert!((1.0 - a.powi((1.0 / (options.observer_bandwidth * DT)).round() as i32) - 0.632).abs() < 0.1);
    // At the end the wrench is eq. 10.9 of the contact torque.
    let s = truth.sample(300.0 * DT, &at, &f);
    let got = obs.step(&s).unwrap();
    let want = weighted(&j, &weights().r_f.into(), &weights().r_e.into(), &tau).unwrap();
    assert!((got - want).norm() < 1e-6, "{got} vs {want}");
}

#[test]
fn the_observer_has_no_residual_in_free_motion_with_the_exact_model() {
    let arm = ArmModel::panda();
    let mut truth = exact_truth();
    let mut obs = MomentumObserver::new(&arm, &calibration(weights()), &OnlineOptions::default()).unwrap();
    let states = backward_states(1000);
    let mut worst: f64 = 0.0;
    let mut speed: f64 = 0.0;
    for (k, st) in states.iter().enumerate() {
        let s = truth.sample(k as f64 * DT, st, &Wrench::zeros());
        let w = obs.step(&s).unwrap();
        // The path starts with a jump of the speeds from rest (75 rad/s^2 for a cycle);
        // the backward rule is exact for the `M ddq` part of it, and the rest of the
        // start-up, `Mdot dq` against its difference over the cycle, is first order in
        // dt and has died out after 50 cycles.
        if k >= 50 {
            worst = worst.max(w.fixed_rows::<3>(0).norm());
        }
        speed = speed.max(st.dq.amax());
    }
    assert!(speed > 0.2, "the arm moves: {speed} rad/s");
    assert!(worst < 0.01, "free-motion force {worst} N");
}

#[test]
fn the_observer_and_the_filter_read_no_acceleration() {
    // The samples carry no ddq; the controller's feed-forward (which does) is ignored:
    // the same angles, speeds and motor torques give the same estimate whatever tau_ff
    // and tau_grav say.
    let arm = ArmModel::panda();
    let mut truth = TruthModel::panda(5);
    let states = backward_states(200);
    let samples: Vec<JointSample> = states.iter().enumerate().map(|(k, st)| truth.sample(k as f64 * DT, st, &Wrench::new(0.0, 0.0, 3.0, 0.0, 0.0, 0.0))).collect();
    let scrambled: Vec<JointSample> = samples.iter().map(|s| JointSample { tau_ff: s.tau_ff * -3.0 + JointVector::repeat(7.0), tau_grav: JointVector::repeat(-11.0), ..*s }).collect();
    for method in [EstimationMethod::MomentumObserver, EstimationMethod::Kalman] {
        let make = || Online::new(method, &arm, &calibration(weights()), &OnlineOptions::default()).unwrap();
        let a = run(&mut make(), &samples).unwrap();
        let b = run(&mut make(), &scrambled).unwrap();
        assert_eq!(a, b, "{method:?}");
    }
}

#[test]
fn the_kalman_fixed_point_for_a_constant_jacobian_is_eq_10_9() {
    let arm = ArmModel::panda();
    let mut truth = exact_truth();
    let w = weights();
    let mut kf = WrenchKalman::new(&arm, &calibration(w), &OnlineOptions::default()).unwrap();
    let at = JointState { q: ready_pose(), ..JointState::default() };
    let f = Wrench::new(2.0, 1.0, -6.0, 0.2, -0.1, 0.05);
    let mut got = Wrench::zeros();
    for k in 0..4000 {
        got = kf.step(&truth.sample(k as f64 * DT, &at, &f)).unwrap();
    }
    let j = arm.chain().jacobian(&at.q);
    let tau = j.transpose() * f;
    let want = weighted(&j, &w.r_f.into(), &w.r_e.into(), &tau).unwrap();
    assert!((got - want).norm() < 1e-6 * want.norm(), "{got} vs eq. 10.9 {want}");
    // With the weights of eq. 10.9 that are not the truth, the fixed point is not the
    // true wrench: the filter is eq. 10.9 averaged, not another estimator.
    assert!((got - f).norm() > 1e-3);
}

#[test]
fn the_kalman_filter_refuses_weights_it_cannot_invert() {
    let arm = ArmModel::panda();
    let mut w = weights();
    w.r_e[2] = 0.0;
    let e = WrenchKalman::new(&arm, &calibration(w), &OnlineOptions::default()).unwrap_err();
    assert!(e.iter().any(|e| e.to_string().contains("R_e[3]")), "{e:?}");
}

#[test]
fn a_tare_removes_a_constant_bias_at_rest() {
    // The real arm's masses differ from the model's: at rest the estimate has a
    // pose-dependent bias of the size the reviewers saw. After a tare at rest every
    // method reads below 0.1 N there, and a contact after it reads its true size.
    let arm = ArmModel::panda();
    let cal = crate::sim::estimated::nominal_calibration(&arm);
    for (method, _) in EstimationMethod::ALL {
        let mut truth = TruthModel::panda(11);
        let mut est = Online::new(method, &arm, &cal, &OnlineOptions::default()).unwrap();
        // An untared twin on the same samples.
        let mut twin = est.clone();
        let at = JointState { q: ready_pose(), ..JointState::default() };
        let mut t = 0.0;
        let mut sample = |f: &Wrench| {
            t += DT;
            truth.sample(t, &at, f)
        };
        let mut before = Wrench::zeros();
        for _ in 0..200 {
            let s = sample(&Wrench::zeros());
            before = est.step(&s).unwrap();
            twin.step(&s).unwrap();
        }
        est.tare();
        // The bias is the mean at rest; the per-sample methods keep their noise about it.
        let mut mean = Wrench::zeros();
        for _ in 0..200 {
            let s = sample(&Wrench::zeros());
            mean += est.step(&s).unwrap() / 200.0;
            twin.step(&s).unwrap();
        }
        let bias = mean.fixed_rows::<3>(0).norm();
        assert!(bias < 0.1, "{method:?}: {bias} N after the tare (before {:.3} N)", before.fixed_rows::<3>(0).norm());
        assert!(before.fixed_rows::<3>(0).norm() > 0.2, "{method:?}: the model's mass error gives a bias at rest");
        // In contact the tared estimate is the untared one less a constant.
        let push = Wrench::new(0.0, 0.0, 5.0, 0.0, 0.0, 0.0);
        let mut offsets = Vec::new();
        for _ in 0..300 {
            let s = sample(&push);
            offsets.push(twin.step(&s).unwrap() - est.step(&s).unwrap());
        }
        assert!(offsets.windows(2).all(|w| (w[0] - w[1]).norm() < 1e-9), "{method:?}: the tare is a constant offset");
        assert!((twin.step(&sample(&push)).unwrap() - offsets[0])[2] > 2.5, "{method:?}: the contact reads after the tare");
        est.reset();
        let again = est.step(&sample(&Wrench::zeros())).unwrap();
        assert!(again.fixed_rows::<3>(0).norm() < 5.0);
    }
}

#[test]
fn every_method_is_built_from_the_same_inputs_and_steps_a_run() {
    let arm = ArmModel::panda();
    let mut truth = TruthModel::panda(2);
    let states = backward_states(100);
    let samples: Vec<JointSample> = states.iter().enumerate().map(|(k, st)| truth.sample(k as f64 * DT, st, &Wrench::zeros())).collect();
    for (method, name) in EstimationMethod::ALL {
        assert_eq!(EstimationMethod::from_name(name), Some(method));
        assert_eq!(method.name(), name);
        let mut est = Online::new(method, &arm, &calibration(weights()), &OnlineOptions::default()).unwrap();
        let out = run(&mut est, &samples).unwrap();
        assert_eq!(out.len(), samples.len());
        assert!(out.iter().all(|w| w.iter().all(|v| v.is_finite())));
    }
    // The per-sample methods are the chapter's estimators unchanged.
    let plain = Estimator::new(&arm, FrictionModel::default(), Method::Weighted(weights())).unwrap();
    let mut wrapped = Online::new(EstimationMethod::Weighted, &arm, &calibration(weights()), &OnlineOptions::default()).unwrap();
    for s in &samples {
        assert_eq!(wrapped.step(s).unwrap(), plain.estimate(s).unwrap());
    }
}

#[test]
fn samples_out_of_order_and_bad_options_are_diagnosed() {
    let arm = ArmModel::panda();
    let mut truth = exact_truth();
    let at = JointState { q: ready_pose(), ..JointState::default() };
    let mut obs = Online::new(EstimationMethod::MomentumObserver, &arm, &calibration(weights()), &OnlineOptions::default()).unwrap();
    obs.step(&truth.sample(1.0, &at, &Wrench::zeros())).unwrap();
    let e = obs.step(&truth.sample(1.0, &at, &Wrench::zeros())).unwrap_err();
    assert!(matches!(e, super::EstimateError::TimeOrder { .. }), "{e:?}");
    let bad = OnlineOptions { observer_bandwidth: -1.0, ..OnlineOptions::default() };
    let e = Online::new(EstimationMethod::MomentumObserver, &arm, &calibration(weights()), &bad).unwrap_err();
    assert!(e.iter().any(|e| e.to_string().contains("observerBandwidth")), "{e:?}");
    let mut nan = truth.sample(2.0, &at, &Wrench::zeros());
    nan.tau_mot[3] = f64::NAN;
    assert!(obs.step(&nan).is_err());
}
