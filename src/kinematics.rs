//! Kinematics of a 7-DOF serial arm described by modified (Craig) Denavit-Hartenberg
//! parameters: forward kinematics to the tool centre point (TCP), the 6x7 geometric
//! Jacobian, and point Jacobians of link-fixed points (used for gravity and inertia in
//! the ground-truth torque model).
//!
//! Conventions: frame `i` is attached to link `i` with its z axis on joint `i`;
//! `T(i-1, i) = RotX(alpha_{i-1}) TransX(a_{i-1}) RotZ(theta_i + offset_i) TransZ(d_i)`.
//! The Jacobian maps joint speeds to `[v; omega]` of the TCP in base coordinates, so
//! `tau = J^T f` for a wrench `f = [F; M]` acting at the TCP in base coordinates (eq. 10.2).

pub mod error;
#[cfg(test)]
mod tests;
pub mod urdf;
#[cfg(test)]
mod urdf_tests;

pub use error::KinematicsError;
pub use urdf::{arm_from_urdf, UrdfArm, UrdfFile};

use nalgebra::{IsometryMatrix3, Matrix3, Rotation3, SMatrix, SVector, Translation3, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::span::Span;

/// Degrees of freedom of the arms this module models.
pub const DOF: usize = 7;

/// A vector with one entry per joint.
pub type JointVector = SVector<f64, DOF>;
/// A wrench `[Fx, Fy, Fz, Tx, Ty, Tz]` (N, N m) in base coordinates.
pub type Wrench = Vector6<f64>;
/// The 6x7 geometric Jacobian.
pub type Jacobian = SMatrix<f64, 6, DOF>;
/// A rigid transform (rotation matrix + translation), metres.
pub type Pose = IsometryMatrix3<f64>;

/// Long explanations of the kinematics codes, for `skillc explain`.
pub const EXPLANATIONS: &[(&str, &str)] = error::EXPLANATIONS;

/// One row of a modified DH table: the transform from frame `i-1` to frame `i`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DhJoint {
    /// `a_{i-1}`: distance along the previous x axis (m).
    pub a: f64,
    /// `d_i`: distance along the new z axis (m).
    pub d: f64,
    /// `alpha_{i-1}`: twist about the previous x axis (rad).
    pub alpha: f64,
    /// Constant added to the joint angle (rad).
    #[serde(default)]
    pub theta_offset: f64,
}

/// Which joints of a chain are prismatic, one bit per joint (bit `i` for joint `i + 1`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Prismatic(pub u8);

impl Prismatic {
    /// True when joint `i` (0-based) is prismatic.
    #[inline]
    pub fn at(self, i: usize) -> bool {
        i < 8 && self.0 & (1 << i) != 0
    }

    /// True when every joint is revolute.
    pub fn is_none(&self) -> bool {
        self.0 == 0
    }
}

/// Mass properties of one link in its own frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LinkInertial {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m).
    pub com: [f64; 3],
    /// Inertia about the centre of mass, `[ixx, ixy, ixz, iyy, iyz, izz]` (kg m^2).
    pub inertia: [f64; 6],
}

impl LinkInertial {
    /// The inertia tensor as a symmetric matrix.
    pub fn inertia_matrix(&self) -> Matrix3<f64> {
        let i = &self.inertia;
        Matrix3::new(i[0], i[1], i[2], i[1], i[3], i[4], i[2], i[4], i[5])
    }
}

/// A fixed transform given as translation (m) and roll-pitch-yaw (rad, applied x, y, z).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FixedFrame {
    /// Translation in the parent frame.
    pub xyz: [f64; 3],
    /// Roll, pitch, yaw about the parent's x, y, z axes.
    pub rpy: [f64; 3],
}

impl FixedFrame {
    /// No translation, no rotation.
    pub fn identity() -> FixedFrame {
        FixedFrame { xyz: [0.0; 3], rpy: [0.0; 3] }
    }

    /// True for the identity (exactly zero everywhere).
    pub fn is_identity(&self) -> bool {
        self.xyz.iter().chain(&self.rpy).all(|v| *v == 0.0)
    }

    /// As a rigid transform.
    pub fn pose(&self) -> Pose {
        let r = Rotation3::from_euler_angles(self.rpy[0], self.rpy[1], self.rpy[2]);
        Pose::from_parts(Translation3::new(self.xyz[0], self.xyz[1], self.xyz[2]), r)
    }
}

/// The published sigmoid friction model of one joint (Gaz et al., RA-L 2019):
/// `tau_f(v) = phi1 / (1 + exp(-phi2 (v + phi3))) - phi1 / (1 + exp(-phi2 phi3))`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SigmoidFriction {
    /// Amplitude (N m).
    pub phi1: f64,
    /// Steepness (s/rad).
    pub phi2: f64,
    /// Speed offset (rad/s).
    pub phi3: f64,
}

impl SigmoidFriction {
    /// Friction torque at joint speed `v`.
    pub fn torque(&self, v: f64) -> f64 {
        let s = |x: f64| self.phi1 / (1.0 + (-self.phi2 * x).exp());
        s(v + self.phi3) - s(self.phi3)
    }
}

/// A 7-DOF arm: kinematics, mass properties, limits and published friction. The serde
/// form is the arm section of a cell file (`cells/panda_arm.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmModel {
    /// Model name.
    pub name: String,
    /// Modified DH rows of the seven joints.
    pub joints: [DhJoint; DOF],
    /// The fixed flange frame after joint 7, as one more DH row.
    pub flange: DhJoint,
    /// The TCP in the flange frame.
    pub tool: FixedFrame,
    /// Joint limits `[min, max]` (rad).
    pub limits: [[f64; 2]; DOF],
    /// Mass properties of links 1..7.
    pub links: [LinkInertial; DOF],
    /// Mass properties of the tool (gripper) in the flange frame.
    pub tool_inertial: LinkInertial,
    /// Published friction of the real arm, when known.
    #[serde(default)]
    pub published_friction: Option<[SigmoidFriction; DOF]>,
    /// The pose of DH frame 0 in the arm's base frame: identity for a DH table that starts
    /// at the base (the Panda), the first joint's frame for an arm read from a URDF, whose
    /// shoulder may sit anywhere and tilted (the YuMi's do). Every chain evaluation is in
    /// DH frame 0; [`ArmModel::gravity`] is gravity there.
    #[serde(default = "FixedFrame::identity", skip_serializing_if = "FixedFrame::is_identity")]
    pub mount: FixedFrame,
    /// The joints that slide along their z axis instead of turning about it (their joint
    /// value is added to the row's `d`, in m); none for the Panda and the YuMi.
    #[serde(default, skip_serializing_if = "Prismatic::is_none")]
    pub prismatic: Prismatic,
    /// The controller's axis number of each joint along the chain (1-based), when they
    /// differ from the chain's order (the YuMi's: 1, 2, 7, 3, 4, 5, 6).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axis_numbers: Option<[u8; DOF]>,
}

impl ArmModel {
    /// The Franka Emika Panda with its hand: modified DH from Franka's documentation,
    /// link masses and inertias from `franka_description`, friction from Gaz et al. 2019.
    pub fn panda() -> ArmModel {
        use std::f64::consts::FRAC_PI_2 as H;
        use std::f64::consts::FRAC_PI_4;
        let j = |a: f64, d: f64, alpha: f64| DhJoint { a, d, alpha, theta_offset: 0.0 };
        let l = |mass: f64, com: [f64; 3], inertia: [f64; 6]| LinkInertial { mass, com, inertia };
        let f = |phi1: f64, phi2: f64, phi3: f64| SigmoidFriction { phi1, phi2, phi3 };
        ArmModel {
            name: "franka_panda".into(),
            joints: [
                j(0.0, 0.333, 0.0),
                j(0.0, 0.0, -H),
                j(0.0, 0.316, H),
                j(0.0825, 0.0, H),
                j(-0.0825, 0.384, -H),
                j(0.0, 0.0, H),
                j(0.088, 0.0, H),
            ],
            flange: j(0.0, 0.107, 0.0),
            tool: FixedFrame { xyz: [0.0, 0.0, 0.1034], rpy: [0.0, 0.0, -FRAC_PI_4] },
            limits: [
                [-2.8973, 2.8973],
                [-1.7628, 1.7628],
                [-2.8973, 2.8973],
                [-3.0718, -0.0698],
                [-2.8973, 2.8973],
                [-0.0175, 3.7525],
                [-2.8973, 2.8973],
            ],
            links: [
                l(4.970684, [0.003875, 0.002081, -0.04762], [0.70337, -0.000139, 0.006772, 0.70661, 0.019169, 0.009117]),
                l(0.646926, [-0.003141, -0.02872, 0.003495], [0.007962, -0.003925, 0.010254, 0.02811, 0.000704, 0.025995]),
                l(3.228604, [0.027518, 0.039252, -0.066502], [0.037242, -0.004761, -0.011396, 0.036155, -0.012805, 0.01083]),
                l(3.587895, [-0.05317, 0.104419, 0.027454], [0.025853, 0.007796, -0.001332, 0.019552, 0.008641, 0.028323]),
                l(1.225946, [-0.011953, 0.041065, -0.038437], [0.035549, -0.002117, -0.004037, 0.029474, 0.000229, 0.008627]),
                l(1.666555, [0.060149, -0.014117, -0.010517], [0.001964, 0.000109, -0.001158, 0.004354, 0.000341, 0.005433]),
                l(0.735522, [0.010517, -0.004252, 0.061597], [0.012516, -0.000428, -0.001196, 0.010027, -0.000741, 0.004815]),
            ],
            // Franka's default end-effector load for the hand.
            tool_inertial: l(0.73, [-0.01, 0.0, 0.03], [0.001, 0.0, 0.0, 0.0025, 0.0, 0.0017]),
            published_friction: Some([
                f(0.54615, 5.1181, 0.039533),
                f(0.87224, 9.0657, 0.025882),
                f(0.64068, 10.136, -0.04607),
                f(1.2794, 5.5903, 0.036194),
                f(0.83904, 8.3469, 0.026226),
                f(0.30301, 17.133, -0.021047),
                f(0.56489, 10.336, 0.0035526),
            ]),
            mount: FixedFrame::identity(),
            prismatic: Prismatic::default(),
            axis_numbers: None,
        }
    }

    /// Gravity (m/s^2) in DH frame 0, for an arm whose base frame has z up: the base's
    /// `(0, 0, -g)` turned into the mount frame ([`ArmModel::mount`]).
    pub fn gravity(&self) -> Vector3<f64> {
        let down = Vector3::new(0.0, 0.0, -crate::estimate::GRAVITY);
        if self.mount.is_identity() {
            return down;
        }
        self.mount.pose().rotation.inverse() * down
    }

    /// Parses an arm model from JSON and validates it; `location` spans point into `text`.
    pub fn from_json(text: &str) -> Result<ArmModel, Vec<KinematicsError>> {
        let arm: ArmModel = serde_json::from_str(text).map_err(|e| {
            let offset = crate::estimate::byte_offset(text, e.line(), e.column());
            vec![KinematicsError::Malformed {
                message: e.to_string(),
                location: Span::new(offset, (offset + 1).min(text.len())),
            }]
        })?;
        let problems = arm.validate();
        if problems.is_empty() {
            Ok(arm)
        } else {
            Err(problems)
        }
    }

    /// Every problem of the model: non-finite numbers, empty or inverted joint limits,
    /// negative masses. The spans are empty: the model may not come from a file.
    pub fn validate(&self) -> Vec<KinematicsError> {
        let mut out = Vec::new();
        let mut finite = |what: String, v: f64| {
            if !v.is_finite() {
                out.push(KinematicsError::NonFinite { what, location: Span::default() });
            }
        };
        for (i, j) in self.joints.iter().chain(std::iter::once(&self.flange)).enumerate() {
            for (n, v) in [("a", j.a), ("d", j.d), ("alpha", j.alpha), ("theta_offset", j.theta_offset)] {
                finite(format!("row {} {n}", i + 1), v);
            }
        }
        for (n, v) in self.tool.xyz.iter().chain(self.tool.rpy.iter()).enumerate() {
            finite(format!("tool component {}", n + 1), *v);
        }
        for (n, v) in self.mount.xyz.iter().chain(self.mount.rpy.iter()).enumerate() {
            finite(format!("mount component {}", n + 1), *v);
        }
        for (i, l) in self.links.iter().chain(std::iter::once(&self.tool_inertial)).enumerate() {
            for v in std::iter::once(&l.mass).chain(l.com.iter()).chain(l.inertia.iter()) {
                finite(format!("inertial of link {}", i + 1), *v);
            }
        }
        for (i, [lo, hi]) in self.limits.iter().enumerate() {
            finite(format!("joint {} limit", i + 1), *lo);
            finite(format!("joint {} limit", i + 1), *hi);
        }
        for (i, [lo, hi]) in self.limits.iter().enumerate() {
            if lo.is_finite() && hi.is_finite() && lo >= hi {
                out.push(KinematicsError::BadLimits { joint: i + 1, min: *lo, max: *hi, location: Span::default() });
            }
        }
        for (i, l) in self.links.iter().chain(std::iter::once(&self.tool_inertial)).enumerate() {
            if l.mass < 0.0 {
                out.push(KinematicsError::NegativeMass { link: i + 1, mass: l.mass, location: Span::default() });
            }
        }
        out
    }

    /// The precomputed chain used by every evaluation.
    pub fn chain(&self) -> Chain {
        let fixed = |j: &DhJoint| {
            let r = Rotation3::from_axis_angle(&Vector3::x_axis(), j.alpha);
            // RotX(alpha) TransX(a): the translation a along the old x axis is unaffected
            // by the rotation about that same axis.
            Pose::from_parts(Translation3::new(j.a, 0.0, 0.0), r)
        };
        let mut d = [0.0; DOF];
        let mut offset = [0.0; DOF];
        let mut twist = [[1.0, 0.0]; DOF];
        let mut a = [0.0; DOF];
        for (i, j) in self.joints.iter().enumerate() {
            d[i] = j.d;
            offset[i] = j.theta_offset;
            let (s, c) = j.alpha.sin_cos();
            twist[i] = [c, s];
            a[i] = j.a;
        }
        let flange = fixed(&self.flange)
            * Pose::from_parts(
                Translation3::new(0.0, 0.0, self.flange.d),
                Rotation3::from_axis_angle(&Vector3::z_axis(), self.flange.theta_offset),
            );
        Chain { d, offset, twist, a, prismatic: self.prismatic, flange_tool: flange * self.tool.pose(), flange }
    }

    /// Joint-limit midpoints: a well-conditioned default configuration.
    pub fn mid_configuration(&self) -> JointVector {
        JointVector::from_fn(|i, _| 0.5 * (self.limits[i][0] + self.limits[i][1]))
    }
}

/// The kinematic chain with the constant parts of each DH transform precomputed, so
/// that an evaluation costs seven `sin_cos` and fixed-size products, no allocation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Chain {
    d: [f64; DOF],
    /// `[cos, sin]` of each `alpha_{i-1}`, and each `a_{i-1}`: the constant part
    /// `RotX(alpha) TransX(a)` of a DH row, applied column-wise in [`Chain::joint_frames`].
    twist: [[f64; 2]; DOF],
    a: [f64; DOF],
    offset: [f64; DOF],
    prismatic: Prismatic,
    flange: Pose,
    flange_tool: Pose,
}

impl Chain {
    /// Poses of frames 1..7 in base coordinates (frame `i` has joint `i` on its z axis).
    pub fn joint_frames(&self, q: &JointVector) -> [Pose; DOF] {
        let mut out = [Pose::identity(); DOF];
        self.joint_frames_into(q, &mut out);
        out
    }

    /// [`Chain::joint_frames`] written into `out` (the same values): an iterative solver
    /// keeps its frames in place instead of moving a fresh array in every iteration.
    #[inline]
    pub fn joint_frames_into(&self, q: &JointVector, out: &mut [Pose; DOF]) {
        let mut sc = [(0.0, 0.0); DOF];
        for (i, v) in sc.iter_mut().enumerate() {
            *v = self.joint_angle(q, i).sin_cos();
        }
        self.frames_from_sin_cos(&sc, q, out);
    }

    /// The DH angle of joint `i` (0-based, `i < DOF`; panics otherwise) at `q`: the joint
    /// angle plus the row's offset (the offset alone for a prismatic joint).
    #[inline]
    pub fn joint_angle(&self, q: &JointVector, i: usize) -> f64 {
        if self.prismatic.at(i) {
            self.offset[i]
        } else {
            q[i] + self.offset[i]
        }
    }

    /// The DH distance `d` of joint `i` at `q`: the row's, plus the joint value for a
    /// prismatic joint.
    #[inline]
    pub fn joint_distance(&self, q: &JointVector, i: usize) -> f64 {
        if self.prismatic.at(i) {
            self.d[i] + q[i]
        } else {
            self.d[i]
        }
    }

    /// Which joints are prismatic.
    pub fn prismatic(&self) -> Prismatic {
        self.prismatic
    }

    /// [`Chain::joint_frames_into`] from the `(sin, cos)` of each DH angle
    /// ([`Chain::joint_angle`]), for a caller that has them at hand (`q` gives the
    /// prismatic joints' distances).
    #[inline]
    pub fn frames_from_sin_cos(&self, sc: &[(f64, f64); DOF], q: &JointVector, out: &mut [Pose; DOF]) {
        let mut rot = Matrix3::identity();
        let mut pos = Vector3::zeros();
        for i in 0..DOF {
            // T_i = T_{i-1} * RotX(alpha) * TransX(a) * RotZ(q) * TransZ(d), written out
            // column-wise: both rotations mix only two columns, so each costs four scaled
            // column sums instead of a 3x3 product, and TransX(a) moves along column 0.
            let (s, c) = sc[i];
            let [ca, sa] = self.twist[i];
            let (r0, r1, r2) = (rot.column(0).into_owned(), rot.column(1).into_owned(), rot.column(2).into_owned());
            pos += r0 * self.a[i];
            let a1 = r1 * ca + r2 * sa;
            let a2 = r2 * ca - r1 * sa;
            rot = Matrix3::from_columns(&[r0 * c + a1 * s, a1 * c - r0 * s, a2]);
            pos += a2 * self.joint_distance(q, i);
            out[i] = Pose::from_parts(Translation3::from(pos), Rotation3::from_matrix_unchecked(rot));
        }
    }

    /// The flange in frame 7.
    pub fn flange_in_last(&self) -> Pose {
        self.flange
    }

    /// Pose of the TCP, given the joint frames.
    pub fn tcp_pose(&self, frames: &[Pose; DOF]) -> Pose {
        frames[DOF - 1] * self.flange_tool
    }

    /// Pose of the flange, given the joint frames.
    pub fn flange_pose(&self, frames: &[Pose; DOF]) -> Pose {
        frames[DOF - 1] * self.flange
    }

    /// Pose of the TCP in base coordinates.
    pub fn forward(&self, q: &JointVector) -> Pose {
        self.joint_frames(q)[DOF - 1] * self.flange_tool
    }

    /// The TCP pose and the geometric Jacobian at the TCP.
    pub fn forward_and_jacobian(&self, q: &JointVector) -> (Pose, Jacobian) {
        let frames = self.joint_frames(q);
        let tcp = frames[DOF - 1] * self.flange_tool;
        (tcp, self.jacobian_at(&frames, &tcp.translation.vector, DOF))
    }

    /// The geometric Jacobian of a point `p` (base coordinates) rigidly attached to link
    /// `link` (1-based), as [`jacobian_at`], with a prismatic joint's column its axis
    /// `[z; 0]`.
    pub fn jacobian_at(&self, frames: &[Pose; DOF], p: &Vector3<f64>, link: usize) -> Jacobian {
        let mut j = Jacobian::zeros();
        self.jacobian_at_into(frames, p, link, &mut j);
        j
    }

    /// [`Chain::jacobian_at`] written into `j`.
    #[inline]
    pub fn jacobian_at_into(&self, frames: &[Pose; DOF], p: &Vector3<f64>, link: usize, j: &mut Jacobian) {
        jacobian_at_into(frames, p, link, j);
        if self.prismatic.is_none() {
            return;
        }
        for (i, f) in frames.iter().enumerate().take(link.min(DOF)) {
            if self.prismatic.at(i) {
                let z = f.rotation.matrix().column(2).into_owned();
                j.fixed_view_mut::<3, 1>(0, i).copy_from(&z);
                j.fixed_view_mut::<3, 1>(3, i).fill(0.0);
            }
        }
    }

    /// The geometric Jacobian at the TCP.
    pub fn jacobian(&self, q: &JointVector) -> Jacobian {
        self.forward_and_jacobian(q).1
    }
}

/// `J J^T` (the estimator and the joint model's IK form it every moving cycle), as the
/// sum of the columns' outer products: each entry is `sum_k J[r][k] J[c][k]` added up in
/// the order of `k` from zero, as a dot product would, while the six-long columns go
/// through the processor's vector registers.
#[inline]
pub fn gram(j: &Jacobian) -> nalgebra::Matrix6<f64> {
    let mut a = [[0.0f64; 6]; 6];
    for k in 0..DOF {
        let col: [f64; 6] = std::array::from_fn(|r| j[(r, k)]);
        for (c, out) in a.iter_mut().enumerate() {
            let s = col[c];
            for (o, x) in out.iter_mut().zip(&col) {
                *o += x * s;
            }
        }
    }
    nalgebra::Matrix6::from_fn(|r, c| a[c][r])
}

/// The geometric Jacobian of a point `p` (base coordinates) rigidly attached to link
/// `link` (1-based; joints after it do not move it), every joint revolute
/// ([`Chain::jacobian_at`] knows prismatic joints).
pub fn jacobian_at(frames: &[Pose; DOF], p: &Vector3<f64>, link: usize) -> Jacobian {
    let mut j = Jacobian::zeros();
    jacobian_at_into(frames, p, link, &mut j);
    j
}

/// [`jacobian_at`] written into `j` (the same values; columns of joints after `link` are
/// set to zero).
#[inline]
pub fn jacobian_at_into(frames: &[Pose; DOF], p: &Vector3<f64>, link: usize, j: &mut Jacobian) {
    if link < DOF {
        j.fill(0.0);
    }
    for (i, f) in frames.iter().enumerate().take(link.min(DOF)) {
        let z = f.rotation.matrix().column(2).into_owned();
        let v = z.cross(&(p - f.translation.vector));
        j.fixed_view_mut::<3, 1>(0, i).copy_from(&v);
        j.fixed_view_mut::<3, 1>(3, i).copy_from(&z);
    }
}

/// Small orientation change from `a` to `b` as a rotation vector in base coordinates,
/// the axial part of `R_b R_a^T` (exact to third order in the angle, and without the
/// `acos` round-off that an axis-angle conversion has at tiny angles). For numerical
/// differentiation.
pub fn rotation_difference(a: &Pose, b: &Pose) -> Vector3<f64> {
    let d = (b.rotation * a.rotation.inverse()).into_inner();
    0.5 * Vector3::new(d[(2, 1)] - d[(1, 2)], d[(0, 2)] - d[(2, 0)], d[(1, 0)] - d[(0, 1)])
}
