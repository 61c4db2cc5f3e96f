use super::*;

fn config(base: Pose) -> JointModelConfig {
    JointModelConfig { unit: "ROB_R".into(), model: ArmModel::panda(), base, arm_seed: 1, payload: 0.0 }
}

fn down(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    pose_to_iso(&[x, y, z, 180.0, 0.0, 0.0])
}

fn margin(q: &JointVector, model: &ArmModel) -> f64 {
    (0..DOF).map(|i| (q[i] - model.limits[i][0]).min(model.limits[i][1] - q[i])).fold(f64::INFINITY, f64::min)
}

/// The example's targets (examples/plc_io_module/scene.toml lists them) from the bases
/// of the built-in cell: reached exactly, well inside the joint limits, far from
/// singular configurations.
#[test]
fn the_example_workspace_is_reachable_from_the_built_in_bases() {
    let right = [[300.0, -200.0, 250.0], [330.0, -260.0, 35.0], [390.0, -260.0, 110.0], [410.0, 0.0, 50.0], [430.0, 0.0, 110.0], [420.0, 0.0, 15.0], [420.0, 0.0, 150.0]];
    let left = [[300.0, 200.0, 250.0], [350.0, 250.0, 40.0], [420.0, 0.0, 40.0], [300.0, 320.0, 30.0], [480.0, 185.0, 36.0], [490.0, 185.0, 38.0], [480.0, 160.0, 22.0], [470.0, 185.0, 90.0]];
    let cell = crate::cell::Cell::default_dual_arm();
    for (unit, points) in [("ROB_R", &right[..]), ("ROB_L", &left[..])] {
        let base = cell.arm(unit).and_then(|a| a.base).expect("the built-in arms have bases");
        for p in points {
            let tcp = down(p[0], p[1], p[2]);
            let arm = JointArm::new(config(base), &tcp, 1).unwrap_or_else(|e| panic!("{unit} {p:?}: {e}"));
            let q = arm.state().q;
            let reached = arm.tcp();
            assert!((reached.translation.vector - tcp.translation.vector).norm() < 1e-3, "{unit} {p:?}");
            assert!(reached.rotation.angle_to(&tcp.rotation) < 1e-6);
            assert!(margin(&q, &arm.config.model) > 0.5, "{unit} {p:?}: {q:?}");
            let w = crate::estimate::estimator::manipulability(&arm.chain.jacobian(&q));
            assert!(w > 0.04, "{unit} {p:?}: manipulability {w}");
        }
    }
}

/// Following a straight 100 mm move at 100 mm/s: joint speeds are the backward
/// differences, the elbow does not wander, and at rest the joints stay at rest.
#[test]
fn tracking_is_smooth_and_rests_at_rest() {
    let base = [-200.0, -200.0, 0.0, 0.0, 0.0, 0.0];
    let mut arm = JointArm::new(config(base), &down(400.0, -100.0, 150.0), 1).expect("reachable");
    let dt = 0.004;
    let mut max_dq: f64 = 0.0;
    for k in 1..=250 {
        let tcp = down(400.0, -100.0, 150.0 - 0.4 * k as f64);
        let before = arm.state().q;
        arm.track(&tcp, dt).expect("reachable");
        let s = arm.state();
        assert!(((s.q - before) / dt - s.dq).norm() < 1e-9);
        assert!((arm.tcp().translation.vector - tcp.translation.vector).norm() < 1e-3);
        max_dq = max_dq.max(s.dq.amax());
    }
    // 100 mm/s at the TCP is well under 1 rad/s at any joint of a well-conditioned arm.
    assert!(max_dq < 0.6, "{max_dq}");
    let end = down(400.0, -100.0, 50.0);
    for _ in 0..50 {
        arm.track(&end, dt).expect("reachable");
    }
    assert!(arm.state().dq.amax() < 1e-3, "{:?}", arm.state().dq);
}

/// A misleading prediction (here a correction far beyond the joint limits) does not
/// make a solvable cycle fail: the cycle is solved again from the plain linear seed.
#[test]
fn a_misleading_prediction_falls_back_to_the_plain_seed() {
    let base = [-200.0, -200.0, 0.0, 0.0, 0.0, 0.0];
    let start = down(400.0, -100.0, 150.0);
    let mut plain = JointArm::new(config(base), &start, 1).expect("reachable");
    let mut misled = JointArm::new(config(base), &start, 1).expect("reachable");
    let dt = 0.004;
    for k in 1..=5 {
        let tcp = down(400.0, -100.0, 150.0 - 0.4 * k as f64);
        plain.track(&tcp, dt).expect("reachable");
        misled.track(&tcp, dt).expect("reachable");
    }
    let next = down(400.0, -100.0, 150.0 - 0.4 * 6.0);
    plain.correction = JointVector::zeros();
    plain.last_travel = 0.0;
    misled.correction = JointVector::repeat(3.0);
    misled.last_travel = 1e-9;
    plain.track(&next, dt).expect("reachable without a prediction");
    misled.track(&next, dt).expect("a bad prediction must not make the cycle fail");
    assert!((misled.tcp().translation.vector - next.translation.vector).norm() < 1e-3);
    assert!((misled.state().q - plain.state().q).norm() < 1e-6, "{:?} vs {:?}", misled.state().q, plain.state().q);
}

/// The angle-sum carry of sines and cosines agrees with fresh ones to rounding, over
/// the whole range of steps it is used for.
#[test]
fn carried_sines_and_cosines_match_fresh_ones() {
    for k in -40..=40 {
        let a = 0.1 * k as f64;
        for m in -16..=16 {
            let d = CARRY_ANGLE * m as f64 / 16.0;
            let (s, c) = sin_cos_carried(a.sin_cos(), d);
            let (s1, c1) = (a + d).sin_cos();
            assert!((s - s1).abs() < 1e-15 && (c - c1).abs() < 1e-15, "{a} {d}: {s} {s1} {c} {c1}");
        }
    }
}

/// Kinematics updated along a path of small steps (carried sines and cosines, with
/// fresh ones now and then, and a fresh evaluation after a large step) stay what a
/// fresh evaluation gives, to rounding.
#[test]
fn updated_kinematics_stay_the_fresh_ones() {
    let chain = ArmModel::panda().chain();
    let mut q = crate::estimate::report::ready_pose();
    let mut kin = Kinematics::at(&chain, &q);
    for k in 0..200 {
        let step = if k == 100 { 0.3 } else { 0.004 };
        q += JointVector::from_fn(|i, _| step * ((k * 7 + i * 3) as f64).sin());
        kin.update(&chain, &q);
        let fresh = Kinematics::at(&chain, &q);
        for (a, b) in kin.frames.iter().zip(&fresh.frames) {
            assert!((a.to_homogeneous() - b.to_homogeneous()).amax() < 1e-13, "{k}");
        }
        assert!((kin.pose.to_homogeneous() - fresh.pose.to_homogeneous()).amax() < 1e-13, "{k}");
        assert!((kin.jacobian - fresh.jacobian).amax() < 1e-13, "{k}");
    }
}

#[test]
fn unreachable_poses_are_failures_not_panics() {
    let base = [-200.0, -200.0, 0.0, 0.0, 0.0, 0.0];
    let far = JointArm::new(config(base), &down(2000.0, 0.0, 0.0), 1);
    assert!(matches!(far, Err(IkFailure::OutOfReach { residual_mm, .. }) if residual_mm > 500.0), "{far:?}");
    let nan = JointArm::new(config(base), &down(f64::NAN, 0.0, 0.0), 1);
    assert!(matches!(nan, Err(IkFailure::NotFinite)), "{nan:?}");
    // While tracking: the joints keep their angles and come to rest.
    let mut arm = JointArm::new(config(base), &down(400.0, -100.0, 150.0), 1).expect("reachable");
    let q = arm.state().q;
    let e = arm.track(&down(1500.0, -100.0, 150.0), 0.004);
    assert!(e.is_err());
    assert_eq!(arm.state().q, q);
    assert_eq!(arm.state().dq, JointVector::zeros());
    assert!(e.is_err_and(|e| !e.to_string().is_empty()));
}

/// The external wrench is the reaction on the arm in its base frame, and a payload
/// adds eq. 10.15's `-m g`.
#[test]
fn external_wrench_is_the_reaction_plus_the_payload() {
    let mut c = config([0.0, 0.0, 0.0, 0.0, 0.0, 90.0]);
    c.payload = 2.0;
    let arm = JointArm::new(c, &down(0.0, 450.0, 150.0), 1).expect("reachable");
    let w = arm.external_wrench(&[1.0, 0.0, -5.0, 0.0, 0.0, 0.0]);
    // The base is turned 90 deg about z: cell x is the base's -y.
    assert!((w[0] - 0.0).abs() < 1e-12 && (w[1] - 1.0).abs() < 1e-12, "{w:?}");
    assert!((w[2] - (5.0 - 2.0 * crate::estimate::GRAVITY)).abs() < 1e-12, "{w:?}");
}
