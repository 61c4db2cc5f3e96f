//! A serial arm read from a URDF (with the `urdf-rs` crate) into this module's modified-DH
//! model: the revolute and prismatic joints between a base link and a tip link, fixed joints merged into their
//! neighbours, each joint's frame turned so its axis is z and its x on the common normal
//! to the next axis (Craig's convention), the links' inertials moved into those frames.
//!
//! Why convert instead of evaluating the URDF's transforms directly: every evaluation of
//! the chain, the RNEA and the momentum observer is written for modified DH rows (a
//! rotation about x and one about z per joint, four column sums each); any serial chain of
//! revolute joints has such rows once the base frame is allowed a general pose, which
//! [`ArmModel::mount`] is. The tests evaluate the file's own transforms, independently of
//! this conversion, and compare.
//!
//! urdf-rs keeps no positions, so the elements are located for diagnostics in one pass of
//! quick-xml over the same text.

use std::collections::HashMap;

use nalgebra::{Matrix3, Rotation3, Translation3, Vector3};

use super::{ArmModel, DhJoint, FixedFrame, KinematicsError, LinkInertial, Pose, Prismatic, DOF};
use crate::span::Span;

/// Which part of a URDF is the arm.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfArm {
    /// The link the arm is mounted on (its pose is the cell's `base`).
    pub base_link: String,
    /// The last link of the arm; the tool frame is given in it.
    pub tip_link: String,
    /// The chain's movable joints in the controller's axis order (ABB numbers the YuMi's
    /// arm-angle joint 7, though it is third along the chain), when given: every name must
    /// be a joint of the chain, each once.
    pub joint_order: Option<Vec<String>>,
    /// The TCP in the tip link's frame.
    pub tool: FixedFrame,
    /// Mass properties of the tool in the tip link's frame (zero mass when absent).
    pub tool_inertial: Option<LinkInertial>,
}

/// Where each `<link>` and `<joint>` element is, by name, and whether a link has an
/// `<inertial>`.
#[derive(Default)]
struct Elements {
    links: HashMap<String, (Span, bool)>,
    joints: HashMap<String, Span>,
    robot: Span,
}

fn locate(text: &str) -> Elements {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(text);
    let mut out = Elements::default();
    let mut open_link: Option<String> = None;
    loop {
        let start = reader.buffer_position() as usize;
        let event = match reader.read_event() {
            Ok(Event::Eof) | Err(_) => break,
            Ok(e) => e,
        };
        let end = reader.buffer_position() as usize;
        let span = Span::new(start, end);
        let name_of = |e: &quick_xml::events::BytesStart| {
            e.attributes().flatten().find(|a| a.key.as_ref() == b"name").map(|a| String::from_utf8_lossy(&a.value).into_owned())
        };
        match event {
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"robot" => out.robot = span,
            Event::Start(e) if e.name().as_ref() == b"link" && open_link.is_none() => {
                if let Some(n) = name_of(&e) {
                    out.links.insert(n.clone(), (span, false));
                    open_link = Some(n);
                }
            }
            Event::Empty(e) if e.name().as_ref() == b"link" && open_link.is_none() => {
                if let Some(n) = name_of(&e) {
                    out.links.insert(n, (span, false));
                }
            }
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"inertial" => {
                if let Some((_, has)) = open_link.as_ref().and_then(|n| out.links.get_mut(n)) {
                    *has = true;
                }
            }
            Event::End(e) if e.name().as_ref() == b"link" => open_link = None,
            Event::Start(e) | Event::Empty(e) if e.name().as_ref() == b"joint" && open_link.is_none() => {
                // `<joint>` also appears inside transmissions and Gazebo tags, without a
                // `name`-bearing `type`; only the first element of each name counts.
                if e.attributes().flatten().any(|a| a.key.as_ref() == b"type") {
                    if let Some(n) = name_of(&e) {
                        out.joints.entry(n).or_insert(span);
                    }
                }
            }
            _ => {}
        }
    }
    out
}

fn pose_of(p: &urdf_rs::Pose) -> Pose {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Pose::from_parts(Translation3::new(x, y, z), Rotation3::from_euler_angles(r, pi, ya))
}

fn frame_of(p: &Pose) -> FixedFrame {
    let (r, pi, y) = p.rotation.euler_angles();
    let t = p.translation.vector;
    FixedFrame { xyz: [t.x, t.y, t.z], rpy: [r, pi, y] }
}

/// A frame from its axes and origin (columns x, y = z x x, z).
fn frame(x: Vector3<f64>, z: Vector3<f64>, origin: Vector3<f64>) -> Pose {
    let y = z.cross(&x);
    Pose::from_parts(Translation3::from(origin), Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[x, y, z])))
}

/// A unit vector perpendicular to `z`: `hint` with its part along `z` removed, or, when
/// that leaves too little, the base axis least aligned with `z` treated the same way.
fn perpendicular(z: &Vector3<f64>, hint: &Vector3<f64>) -> Vector3<f64> {
    let p = hint - z * z.dot(hint);
    if p.norm() > 1e-6 {
        return p.normalize();
    }
    let axis = [Vector3::x(), Vector3::y(), Vector3::z()].into_iter().min_by(|a, b| a.dot(z).abs().total_cmp(&b.dot(z).abs())).unwrap_or(Vector3::x());
    (axis - z * z.dot(&axis)).normalize()
}

/// The link inertial of `link` (its `<inertial>`, in the link frame) as mass, centre of mass
/// and inertia about it, all in `to` coordinates, where `link_pose` is the link frame's pose
/// in the same coordinates as `to`.
fn inertial_in(inertial: &urdf_rs::Inertial, link_pose: &Pose, to: &Pose) -> (f64, Vector3<f64>, Matrix3<f64>) {
    let i = &inertial.inertia;
    let local = Matrix3::new(i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz);
    let at = to.inverse() * link_pose * pose_of(&inertial.origin);
    let r = at.rotation.matrix();
    (inertial.mass.value, at.translation.vector, r * local * r.transpose())
}

/// Sums rigidly joined bodies (mass, centre of mass, inertia about it, one frame) into one.
fn combine(bodies: &[(f64, Vector3<f64>, Matrix3<f64>)]) -> LinkInertial {
    let mass: f64 = bodies.iter().map(|b| b.0).sum();
    let com = if mass > 0.0 { bodies.iter().map(|b| b.1 * b.0).sum::<Vector3<f64>>() / mass } else { Vector3::zeros() };
    let mut inertia = Matrix3::zeros();
    for (m, c, i) in bodies {
        // Parallel axes: each body's inertia moved from its own centre of mass to the sum's.
        let d = c - com;
        inertia += i + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * *m;
    }
    LinkInertial { mass, com: [com.x, com.y, com.z], inertia: [inertia[(0, 0)], inertia[(0, 1)], inertia[(0, 2)], inertia[(1, 1)], inertia[(1, 2)], inertia[(2, 2)]] }
}

/// One movable joint of the chain at zero joint angles, in base link coordinates.
struct Axis<'r> {
    joint: &'r urdf_rs::Joint,
    /// The joint frame's pose.
    pose: Pose,
    /// The axis (unit), through `pose`'s origin.
    z: Vector3<f64>,
    /// True for a prismatic joint (it slides along `z`).
    prismatic: bool,
}

/// Reads the arm `spec` names out of the URDF `text`: a 7-joint serial chain of revolute and
/// prismatic joints from `base_link` to `tip_link`. Every problem is a diagnostic with a span in
/// `text`.
pub fn arm_from_urdf(text: &str, spec: &UrdfArm) -> Result<ArmModel, Vec<KinematicsError>> {
    UrdfFile::parse(text)?.arm(spec)
}

/// A URDF read once, for every arm a cell takes from it (the YuMi's two).
pub struct UrdfFile {
    robot: urdf_rs::Robot,
    at: Elements,
}

impl UrdfFile {
    /// Parses `text` (urdf-rs) and locates its elements.
    pub fn parse(text: &str) -> Result<UrdfFile, Vec<KinematicsError>> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| vec![KinematicsError::UrdfSyntax { message: e.to_string(), location: Span::new(0, text.len().min(1)) }])?;
        Ok(UrdfFile { robot, at: locate(text) })
    }

    /// The arm `spec` names, as [`arm_from_urdf`] reads it.
    pub fn arm(&self, spec: &UrdfArm) -> Result<ArmModel, Vec<KinematicsError>> {
        arm_of(&self.robot, &self.at, spec)
    }
}

fn arm_of(robot: &urdf_rs::Robot, at: &Elements, spec: &UrdfArm) -> Result<ArmModel, Vec<KinematicsError>> {
    let link_names: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let missing = |name: &str, role: &str| KinematicsError::UnknownLink {
        name: name.to_string(),
        role: role.to_string(),
        help: crate::suggest::hint(name, &link_names, "the URDF has no links"),
        location: at.robot,
    };
    let mut errors = Vec::new();
    for (name, role) in [(&spec.base_link, "base link"), (&spec.tip_link, "tip link")] {
        if !link_names.contains(&name.as_str()) {
            errors.push(missing(name, role));
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let link_span = |name: &str| at.links.get(name).map_or(at.robot, |(s, _)| *s);
    let joint_span = |name: &str| at.joints.get(name).copied().unwrap_or(at.robot);
    // Walk from the tip to the base: a serial chain has one parent joint per link on it.
    let mut parents: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for j in &robot.joints {
        parents.entry(j.child.link.as_str()).or_default().push(j);
    }
    let mut path = Vec::new();
    let mut link = spec.tip_link.as_str();
    while link != spec.base_link {
        let up = parents.get(link).map(Vec::as_slice).unwrap_or_default();
        let joint = match up {
            [j] => *j,
            [] => {
                let why = format!("link `{link}` has no parent joint, so `{}` is not between the tip and the base", spec.base_link);
                return Err(vec![KinematicsError::NotSerial { problem: why, location: link_span(link) }]);
            }
            [a, b, ..] => {
                let why = format!("link `{link}` is the child of two joints, `{}` and `{}`", a.name, b.name);
                return Err(vec![KinematicsError::NotSerial { problem: why, location: joint_span(&b.name) }]);
            }
        };
        if path.len() > robot.joints.len() {
            let why = format!("the joints above `{}` form a loop", spec.tip_link);
            return Err(vec![KinematicsError::NotSerial { problem: why, location: joint_span(&joint.name) }]);
        }
        path.push(joint);
        link = joint.parent.link.as_str();
    }
    path.reverse();
    // Zero joint angles: the pose of every joint frame and link frame in base coordinates.
    let mut pose = Pose::identity();
    let mut axes: Vec<Axis> = Vec::new();
    let mut link_poses: Vec<(&str, Pose, usize)> = Vec::new();
    for j in &path {
        pose *= pose_of(&j.origin);
        match j.joint_type {
            urdf_rs::JointType::Fixed => {}
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Prismatic => {
                let a = Vector3::from(j.axis.xyz.0);
                if !(a.norm() > 1e-9) || a.iter().any(|v| !v.is_finite()) {
                    errors.push(KinematicsError::UrdfValue { what: format!("the axis of joint `{}`", j.name), problem: "is zero or not finite".into(), location: joint_span(&j.name) });
                    continue;
                }
                axes.push(Axis { joint: j, pose, z: pose.rotation * a.normalize(), prismatic: j.joint_type == urdf_rs::JointType::Prismatic });
            }
            ref other => errors.push(KinematicsError::UnsupportedJoint {
                joint: j.name.clone(),
                kind: format!("{other:?}").to_lowercase(),
                location: joint_span(&j.name),
            }),
        }
        // The link hangs on the movable joint before it (none: it is the base's).
        link_poses.push((j.child.link.as_str(), pose, axes.len()));
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    if axes.len() != DOF {
        let names: Vec<String> = axes.iter().map(|a| format!("`{}`", a.joint.name)).collect();
        return Err(vec![KinematicsError::JointCount { found: axes.len(), joints: names.join(", "), location: link_span(&spec.tip_link) }]);
    }
    let tip = pose;
    // DH frame i: z on axis i, x along the common normal to axis i+1, origin where that
    // normal meets axis i (for parallel axes: where the previous normal did).
    let mut dh = Vec::with_capacity(DOF);
    let mut prev_hit: Option<Vector3<f64>> = None;
    for i in 0..DOF {
        let (p1, u) = (axes[i].pose.translation.vector, axes[i].z);
        let start = prev_hit.unwrap_or(p1);
        // Where the previous normal met this axis is on it; start from there.
        let start = p1 + u * u.dot(&(start - p1));
        let (origin, x) = if let Some(next) = axes.get(i + 1) {
            let (p2, v) = (next.pose.translation.vector, next.z);
            let b = u.dot(&v);
            let w0 = p1 - p2;
            let (d, e) = (u.dot(&w0), v.dot(&w0));
            let den = 1.0 - b * b;
            if den > 1e-10 {
                let s = (b * e - d) / den;
                let t = (e - b * d) / den;
                let (c1, c2) = (p1 + u * s, p2 + v * t);
                let gap = c2 - c1;
                let x = if gap.norm() > 1e-9 { gap.normalize() } else { u.cross(&v).normalize() };
                (c1, x)
            } else {
                let off = p2 - start;
                (start, perpendicular(&u, &(off - u * u.dot(&off))))
            }
        } else {
            let hint = tip.rotation * Vector3::x();
            (p1 + u * u.dot(&(tip.translation.vector - p1)), perpendicular(&u, &hint))
        };
        let f = frame(x, u, origin);
        prev_hit = axes.get(i + 1).map(|n| {
            let (p2, v) = (n.pose.translation.vector, n.z);
            // The point of axis i+1 on this frame's x line (x meets it by construction).
            let a = (p2 - origin).dot(&x) - (p2 - origin).dot(&v) * v.dot(&x);
            origin + x * a
        });
        dh.push(f);
    }
    let mount = dh[0];
    let mut joints = [DhJoint { a: 0.0, d: 0.0, alpha: 0.0, theta_offset: 0.0 }; DOF];
    for i in 1..DOF {
        let (p, c) = (&dh[i - 1], &dh[i]);
        let (xp, zp) = (p.rotation * Vector3::x(), p.rotation * Vector3::z());
        let (xc, zc) = (c.rotation * Vector3::x(), c.rotation * Vector3::z());
        let o = c.translation.vector - p.translation.vector;
        joints[i] = DhJoint {
            a: o.dot(&xp),
            d: o.dot(&zc),
            alpha: zp.cross(&zc).dot(&xp).atan2(zp.dot(&zc)),
            theta_offset: xp.cross(&xc).dot(&zc).atan2(xp.dot(&xc)),
        };
    }
    let limits = std::array::from_fn(|i| [axes[i].joint.limit.lower, axes[i].joint.limit.upper]);
    for (i, [lo, hi]) in limits.iter().enumerate() {
        if !(lo < hi) {
            let name = &axes[i].joint.name;
            errors.push(KinematicsError::BadLimits { joint: i + 1, min: *lo, max: *hi, location: joint_span(name) });
        }
    }
    // Link i: the child of movable joint i and the links fixed to it, up to the tip.
    let by_name: HashMap<&str, &urdf_rs::Link> = robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    let mut links = [LinkInertial { mass: 0.0, com: [0.0; 3], inertia: [0.0; 6] }; DOF];
    for (i, slot) in links.iter_mut().enumerate() {
        let members: Vec<&(&str, Pose, usize)> = link_poses.iter().filter(|(_, _, k)| *k == i + 1).collect();
        let with_inertial: Vec<_> = members.iter().filter(|(n, _, _)| at.links.get(*n).is_some_and(|(_, has)| *has)).collect();
        if with_inertial.is_empty() {
            let name = members.first().map_or(spec.tip_link.as_str(), |m| m.0);
            errors.push(KinematicsError::MissingInertial { link: name.to_string(), joint: axes[i].joint.name.clone(), location: link_span(name) });
            continue;
        }
        let bodies: Vec<_> = with_inertial.iter().filter_map(|(n, p, _)| by_name.get(n).map(|l| inertial_in(&l.inertial, p, &dh[i]))).collect();
        if let Some(bad) = bodies.iter().zip(&with_inertial).find(|(b, _)| b.0 < 0.0 || !b.0.is_finite()) {
            let name = bad.1 .0;
            errors.push(KinematicsError::UrdfValue { what: format!("the mass of link `{name}`"), problem: format!("is {}", bad.0 .0), location: link_span(name) });
            continue;
        }
        *slot = combine(&bodies);
    }
    if let Some(order) = &spec.joint_order {
        let chain: Vec<&str> = axes.iter().map(|a| a.joint.name.as_str()).collect();
        for name in order {
            if !chain.contains(&name.as_str()) {
                errors.push(KinematicsError::JointOrder { problem: format!("`{name}` is not a movable joint between the base and the tip"), name: Some(name.clone()), help: crate::suggest::hint(name, &chain, ""), location: at.robot });
            }
        }
        for name in &chain {
            let n = order.iter().filter(|o| o == name).count();
            if n != 1 {
                let problem = if n == 0 { format!("joint `{name}` of the chain is missing") } else { format!("joint `{name}` is named {n} times") };
                let twice = (n > 1).then(|| name.to_string());
                errors.push(KinematicsError::JointOrder { problem, name: twice, help: "name each of the chain's seven movable joints once, in the controller's axis order".into(), location: joint_span(name) });
            }
        }
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let prismatic = Prismatic(axes.iter().enumerate().fold(0u8, |m, (i, a)| if a.prismatic { m | 1 << i } else { m }));
    let tool = dh[DOF - 1].inverse() * tip * spec.tool.pose();
    let tool_inertial = match spec.tool_inertial {
        Some(t) => {
            // Given in the tip frame; the model keeps the tool in the flange (here: DH frame 7).
            let r = (dh[DOF - 1].inverse() * tip).rotation.into_inner();
            let c = dh[DOF - 1].inverse() * tip * nalgebra::Point3::from(t.com);
            combine(&[(t.mass, c.coords, r * t.inertia_matrix() * r.transpose())])
        }
        None => LinkInertial { mass: 0.0, com: [0.0; 3], inertia: [0.0; 6] },
    };
    let order = spec.joint_order.as_ref().map(|o| std::array::from_fn(|i| o.iter().position(|n| *n == axes[i].joint.name).map_or(i as u8 + 1, |p| p as u8 + 1)));
    let arm = ArmModel {
        name: format!("{}:{}", robot.name, spec.tip_link),
        joints,
        flange: DhJoint { a: 0.0, d: 0.0, alpha: 0.0, theta_offset: 0.0 },
        tool: frame_of(&tool),
        limits,
        links,
        tool_inertial,
        published_friction: None,
        mount: frame_of(&mount),
        prismatic,
        axis_numbers: order,
    };
    let problems = arm.validate();
    if problems.is_empty() {
        Ok(arm)
    } else {
        Err(problems)
    }
}
