//! The URDF reader against evaluations that do not go through its DH conversion: the
//! file's own transforms composed joint by joint, and the Panda's DH table written out as a
//! URDF and read back.

use nalgebra::{Point3, Rotation3, Translation3, Unit, Vector3};

use super::*;
use crate::estimate::truth::{dynamic_links, inverse_dynamics};

const YUMI: &str = include_str!("../../robots/yumi.urdf");

fn yumi_right() -> UrdfArm {
    UrdfArm { base_link: "yumi_body".into(), tip_link: "yumi_link_7_r".into(), joint_order: None, tool: FixedFrame::identity(), tool_inertial: None }
}

fn urdf_pose(p: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Pose::from_parts(Translation3::new(x, y, z), Rotation3::from_euler_angles(r, pi, ya))
}

/// The chain from `base` to `tip` of the file, each joint with its angle from `q` in chain
/// order, composed as the URDF specification defines it: the frame of every link visited
/// and its inertial, in base coordinates.
fn direct(text: &str, base: &str, tip: &str, q: &JointVector) -> (Pose, Vec<(f64, Vector3<f64>)>) {
    let robot = urdf_rs::read_from_string(text).unwrap();
    let mut path = Vec::new();
    let mut link = tip.to_string();
    while link != base {
        let j = robot.joints.iter().find(|j| j.child.link == link).unwrap();
        path.push(j);
        link = j.parent.link.clone();
    }
    path.reverse();
    let mut pose = Pose::identity();
    let mut k = 0;
    let mut masses = Vec::new();
    for j in path {
        pose *= urdf_pose(&j.origin);
        let axis = Unit::new_normalize(Vector3::from(j.axis.xyz.0));
        if j.joint_type == urdf_rs::JointType::Revolute {
            pose *= Pose::from_parts(Translation3::identity(), Rotation3::from_axis_angle(&axis, q[k]));
            k += 1;
        } else if j.joint_type == urdf_rs::JointType::Prismatic {
            pose *= Pose::from_parts(Translation3::from(axis.into_inner() * q[k]), Rotation3::identity());
            k += 1;
        }
        let l = robot.links.iter().find(|l| l.name == j.child.link).unwrap();
        let c = pose * urdf_pose(&l.inertial.origin) * Point3::origin();
        masses.push((l.inertial.mass.value, c.coords));
    }
    (pose, masses)
}

/// The converted arm's TCP at `q` is the file's own transforms' (to 1e-12 m and rad).
fn assert_pose_is_the_files(text: &str, base: &str, tip: &str, arm: &ArmModel, q: &JointVector) {
    let ours = arm.mount.pose() * arm.chain().forward(q);
    let (theirs, _) = direct(text, base, tip, q);
    let dp = (ours.translation.vector - theirs.translation.vector).norm();
    let dr = rotation_difference(&ours, &theirs).norm();
    assert!(dp < 1e-12 && dr < 1e-12, "{tip} at {q:?}: {dp} m, {dr} rad");
}

/// The RNEA's gravity torques on the converted arm at `q` are the central difference of
/// the potential energy of the file's links, placed by the file's own transforms (1e-6).
fn assert_gravity_is_the_energy_slope(text: &str, base: &str, tip: &str, arm: &ArmModel, q: &JointVector) {
    let chain = arm.chain();
    let energy = |q: &JointVector| -> f64 {
        let (_, masses) = direct(text, base, tip, q);
        masses.iter().map(|(m, c)| m * crate::estimate::GRAVITY * c.z).sum()
    };
    let z = JointVector::zeros();
    let tau = inverse_dynamics(&chain, &dynamic_links(arm, &chain), &chain.joint_frames(q), &z, &z, &arm.gravity());
    for i in 0..DOF {
        let h = 1e-6;
        let (mut up, mut down) = (*q, *q);
        up[i] += h;
        down[i] -= h;
        let slope = (energy(&up) - energy(&down)) / (2.0 * h);
        assert!((tau[i] - slope).abs() < 1e-6, "joint {} at {q:?}: RNEA {} against dV/dq {slope}", i + 1, tau[i]);
    }
}

fn configs() -> Vec<JointVector> {
    vec![
        JointVector::zeros(),
        JointVector::from_column_slice(&[0.3, -0.5, 0.4, -1.0, 0.6, 1.1, -0.4]),
        JointVector::from_column_slice(&[-1.2, 0.5, -0.7, 0.8, -1.9, 0.4, 2.3]),
        JointVector::from_column_slice(&[2.5, -2.0, 2.0, -1.9, 2.5, 1.5, -2.5]),
    ]
}

#[test]
fn the_yumi_chain_equals_the_files_own_transforms() {
    for (tip, base) in [("yumi_link_7_r", "yumi_body"), ("yumi_link_7_l", "yumi_body")] {
        let spec = UrdfArm { tip_link: tip.into(), base_link: base.into(), ..yumi_right() };
        let arm = arm_from_urdf(YUMI, &spec).unwrap();
        for q in configs() {
            assert_pose_is_the_files(YUMI, base, tip, &arm, &q);
        }
        // Limits in chain order: the YuMi's third joint along the chain is ABB axis 7.
        assert_eq!(arm.limits[2], [-2.94087978961, 2.94087978961]);
        assert_eq!(arm.limits[3], [-2.15548162621, 1.3962634016]);
    }
}

#[test]
fn the_yumi_gravity_torques_are_the_slope_of_its_potential_energy() {
    // The RNEA on the converted model (inertials moved into the DH frames, gravity turned
    // into the tilted shoulder's frame) against a central difference of the potential
    // energy of the file's links, placed by the file's own transforms.
    let arm = arm_from_urdf(YUMI, &yumi_right()).unwrap();
    for q in configs() {
        assert_gravity_is_the_energy_slope(YUMI, "yumi_body", "yumi_link_7_r", &arm, &q);
    }
}

/// The Panda's DH table as a URDF: one link per frame, inertials in the link frames, the
/// flange and hand as fixed joints.
fn panda_urdf() -> String {
    let arm = ArmModel::panda();
    let inertial = |l: &LinkInertial| {
        let [ixx, ixy, ixz, iyy, iyz, izz] = l.inertia;
        let [x, y, z] = l.com;
        format!(r#"<inertial><origin xyz="{x} {y} {z}" rpy="0 0 0"/><mass value="{}"/><inertia ixx="{ixx}" ixy="{ixy}" ixz="{ixz}" iyy="{iyy}" iyz="{iyz}" izz="{izz}"/></inertial>"#, l.mass)
    };
    let mut s = String::from("<robot name=\"panda\">\n<link name=\"base\"/>\n");
    let mut parent = "base".to_string();
    for (i, j) in arm.joints.iter().enumerate() {
        let (sa, ca) = j.alpha.sin_cos();
        let name = format!("link{}", i + 1);
        let [lo, hi] = arm.limits[i];
        // RotX(alpha) TransX(a) RotZ(theta) TransZ(d) = origin (a, -sin(alpha) d, cos(alpha) d), rpy (alpha, 0, 0), then the joint about z.
        s += &format!(
            "<joint name=\"j{}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"{name}\"/><origin xyz=\"{} {} {}\" rpy=\"{} 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"{lo}\" upper=\"{hi}\" effort=\"87\" velocity=\"2.1\"/></joint>\n<link name=\"{name}\">{}</link>\n",
            i + 1,
            j.a,
            -sa * j.d,
            ca * j.d,
            j.alpha,
            inertial(&arm.links[i])
        );
        parent = name;
    }
    let f = &arm.flange;
    s += &format!("<joint name=\"flange\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"flange\"/><origin xyz=\"{} 0 {}\" rpy=\"{} 0 0\"/></joint>\n<link name=\"flange\"/>\n", f.a, f.d, f.alpha);
    s += "</robot>\n";
    s
}

#[test]
fn the_panda_written_as_a_urdf_reads_back_as_the_same_arm() {
    let panda = ArmModel::panda();
    let spec = UrdfArm { base_link: "base".into(), tip_link: "flange".into(), joint_order: None, tool: panda.tool, tool_inertial: Some(panda.tool_inertial) };
    let arm = arm_from_urdf(&panda_urdf(), &spec).unwrap();
    let (a, b) = (arm.chain(), panda.chain());
    let mount = arm.mount.pose();
    for q in configs() {
        let (pa, pb) = (mount * a.forward(&q), b.forward(&q));
        assert!((pa.translation.vector - pb.translation.vector).norm() < 1e-12, "{q:?}");
        assert!(rotation_difference(&pa, &pb).norm() < 1e-12, "{q:?}");
        // Dynamics too: the inertials moved into the reader's DH frames give the same
        // torques (motion and gravity together).
        let dq = JointVector::from_fn(|i, _| 0.3 - 0.1 * i as f64);
        let ddq = JointVector::from_fn(|i, _| 0.5 * (i as f64) - 1.0);
        let ta = inverse_dynamics(&a, &dynamic_links(&arm, &a), &a.joint_frames(&q), &dq, &ddq, &arm.gravity());
        let tb = inverse_dynamics(&b, &dynamic_links(&panda, &b), &b.joint_frames(&q), &dq, &ddq, &panda.gravity());
        assert!((ta - tb).abs().max() < 1e-9, "{q:?}: {ta:?} against {tb:?}");
    }
    assert_eq!(arm.limits, panda.limits);
}

fn codes(text: &str, spec: &UrdfArm) -> Vec<String> {
    let e = arm_from_urdf(text, spec).unwrap_err();
    e.iter().map(|d| miette::Diagnostic::code(d).unwrap().to_string()).collect()
}

#[test]
fn bad_urdfs_are_diagnosed_at_the_element() {
    // A misspelt tip link: did you mean.
    let e = arm_from_urdf(YUMI, &UrdfArm { tip_link: "yumi_link_7_rr".into(), ..yumi_right() }).unwrap_err();
    assert!(matches!(&e[..], [KinematicsError::UnknownLink { help, .. }] if help.contains("yumi_link_7_r")), "{e:?}");
    // Base below the tip's branch: not a serial chain between them.
    let e = arm_from_urdf(YUMI, &UrdfArm { base_link: "yumi_link_1_l".into(), ..yumi_right() }).unwrap_err();
    assert!(matches!(&e[..], [KinematicsError::NotSerial { .. }]), "{e:?}");
    // Too few joints: the tip one link up.
    assert_eq!(codes(YUMI, &UrdfArm { tip_link: "yumi_link_6_r".into(), ..yumi_right() }), ["skillc::kinematics::joint_count"]);
    // A continuous joint, and a link without an inertial, each named and located.
    let continuous = YUMI.replacen(r#"<joint name="yumi_joint_4_r" type="revolute">"#, r#"<joint name="yumi_joint_4_r" type="continuous">"#, 1);
    let e = arm_from_urdf(&continuous, &yumi_right()).unwrap_err();
    let [KinematicsError::UnsupportedJoint { joint, location, .. }] = &e[..] else { panic!("{e:?}") };
    assert_eq!(joint, "yumi_joint_4_r");
    assert!(continuous[location.start..location.end].contains("yumi_joint_4_r"));
    let start = YUMI.find(r#"<link name="yumi_link_5_r">"#).unwrap();
    let end = start + YUMI[start..].find("</inertial>").unwrap() + "</inertial>".len();
    let from = start + YUMI[start..].find("<inertial>").unwrap();
    let bare = format!("{}{}", &YUMI[..from], &YUMI[end..]);
    let e = arm_from_urdf(&bare, &yumi_right()).unwrap_err();
    let [KinematicsError::MissingInertial { link, location, .. }] = &e[..] else { panic!("{e:?}") };
    assert_eq!(link, "yumi_link_5_r");
    assert!(bare[location.start..location.end].starts_with(r#"<link name="yumi_link_5_r">"#));
    // A joint order that misses one and names another twice.
    let mut order: Vec<String> = ["1", "2", "3", "4", "5", "6", "6"].iter().map(|n| format!("yumi_joint_{n}_r")).collect();
    let e = arm_from_urdf(YUMI, &UrdfArm { joint_order: Some(order.clone()), ..yumi_right() }).unwrap_err();
    assert_eq!(e.len(), 2, "{e:?}");
    order[6] = "yumi_joint_7_r".into();
    let arm = arm_from_urdf(YUMI, &UrdfArm { joint_order: Some(order), ..yumi_right() }).unwrap();
    assert_eq!(arm.axis_numbers, Some([1, 2, 7, 3, 4, 5, 6]));
    // Not XML at all.
    assert_eq!(codes("<robot", &yumi_right()), ["skillc::kinematics::urdf_syntax"]);
}

#[test]
fn a_prismatic_joint_reads_slides_and_weighs_as_the_file_says() {
    // The Panda's URDF with its first joint a linear axis (a 7-axis arm on a rail would be
    // the same), along a tilted axis so the DH conversion has work to do.
    let text = panda_urdf().replacen(
        r#"<joint name="j1" type="revolute"><parent link="base"/><child link="link1"/><origin xyz="0 -0 0.333" rpy="0 0 0"/><axis xyz="0 0 1"/><limit lower="-2.8973" upper="2.8973""#,
        r#"<joint name="j1" type="prismatic"><parent link="base"/><child link="link1"/><origin xyz="0.1 0 0.333" rpy="0 0 0"/><axis xyz="1 0 0.2"/><limit lower="-0.5" upper="0.5""#,
        1,
    );
    assert!(text.contains(r#"type="prismatic""#), "the rail replaced the first joint");
    let arm = arm_from_urdf(&text, &UrdfArm { base_link: "base".into(), tip_link: "flange".into(), joint_order: None, tool: FixedFrame::identity(), tool_inertial: None }).unwrap();
    assert_eq!(arm.prismatic, Prismatic(1));
    let chain = arm.chain();
    for mut q in configs() {
        q[0] = 0.3 * q[0].sin();
        assert_pose_is_the_files(&text, "base", "flange", &arm, &q);
        // The Jacobian's first column is the rail's axis (in DH frame 0), no rotation.
        let j = chain.jacobian(&q);
        let h = 1e-6;
        let (mut up, mut down) = (q, q);
        up[0] += h;
        down[0] -= h;
        let v = (chain.forward(&up).translation.vector - chain.forward(&down).translation.vector) / (2.0 * h);
        assert!((j.fixed_view::<3, 1>(0, 0) - v).norm() < 1e-8 && j.fixed_view::<3, 1>(3, 0).norm() == 0.0, "{j}");
        // Gravity on the rail is the slope of the potential energy along it.
        assert_gravity_is_the_energy_slope(&text, "base", "flange", &arm, &q);
    }
}

#[test]
fn parallel_and_collinear_axes_convert_exactly() {
    // A UR-like arm: three parallel shoulder-elbow-wrist axes, then two collinear ones
    // (a wrist roll on the forearm's axis), with offsets in every direction and a tilted
    // origin, where the common normal is not unique.
    let joints = [
        ("0 0 0.15", "0 0 0", "0 0 1"),
        ("0 0.12 0.05", "1.5707963 0 0", "0 0 1"),
        ("-0.42 0 0.02", "0 0 0", "0 0 1"),
        ("-0.39 0 -0.11", "0 0 0.3", "0 0 1"),
        ("0 0 0.09", "0 0 0", "0 0 1"),
        ("0 0.1 0", "-1.5707963 0 0", "0 0 1"),
        ("0 0 0.08", "0.2 -0.1 0", "0 0 -1"),
    ];
    let inertial = r#"<inertial><origin xyz="0.01 0.02 0.03" rpy="0.1 0.2 0.3"/><mass value="1.5"/><inertia ixx="0.01" ixy="0.001" ixz="0" iyy="0.02" iyz="0.002" izz="0.015"/></inertial>"#;
    let mut text = String::from("<robot name=\"ur\"><link name=\"l0\"/>");
    for (i, (xyz, rpy, axis)) in joints.iter().enumerate() {
        text += &format!(
            r#"<joint name="j{n}" type="revolute"><parent link="l{i}"/><child link="l{n}"/><origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint><link name="l{n}">{inertial}</link>"#,
            n = i + 1
        );
    }
    text += "</robot>";
    let arm = arm_from_urdf(&text, &UrdfArm { base_link: "l0".into(), tip_link: "l7".into(), joint_order: None, tool: FixedFrame::identity(), tool_inertial: None }).unwrap();
    for q in configs() {
        assert_pose_is_the_files(&text, "l0", "l7", &arm, &q);
        assert_gravity_is_the_energy_slope(&text, "l0", "l7", &arm, &q);
    }
}
