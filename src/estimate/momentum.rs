//! The model terms of the generalized-momentum observer in one O(n) pass over the joint
//! frames: the generalized momentum `p = M(q) dq`, the Coriolis term `C(q, dq)^T dq`
//! and the gravity torques `g(q)`, without forming `M`, `C` or its derivative.
//!
//! Why no `M` and no `Mdot`: with the kinetic energy `T = 1/2 dq^T M(q) dq`,
//! `(C^T dq)_k = sum_ij c_ikj dq_i dq_j` with the Christoffel symbols
//! `c_ikj = 1/2 (dM_kj/dq_i + dM_ij/dq_k - dM_ik/dq_j)`, and the first and third terms
//! cancel in the symmetric sum, so `C^T dq = dT/dq` (the `dL/dq` of Lagrange's equation
//! `dp/dt = tau + dT/dq - dV/dq`). Turning joint `k` by `d` with the speeds held moves
//! the links `k..n` rigidly about axis `z_k` through `o_k`, and they then see the
//! velocity of body `k` rotated by `-d`; so
//! `dT/dq_k = -(z_k x v(o_k)) . P_k - (z_k x w_k) . L_k`, with `P_k`, `L_k` the linear
//! momentum and the angular momentum about `o_k` of links `k..n`, `v(o_k)` the speed of
//! the point `o_k` and `w_k` the angular velocity of link `k` (its own joint adds nothing
//! to either cross product). And `p_k = z_k . L_k`, `g_k = -z_k . ((S_k - m_k o_k) x g)`
//! with `m_k`, `S_k` the mass and first moment of links `k..n`. One outward pass
//! (velocities) and one inward pass (sums), about 400 flops for 7 joints, against seven
//! RNEA passes for `M` (CRBA would be about half of that) and a finite difference for
//! `Mdot` that lags a cycle. The tests check every term against
//! [`super::rnea::inverse_dynamics`].
//!
//! Mass properties come from [`super::truth::dynamic_links`] of the controller's model,
//! the same ones its feed-forward and gravity compensation use.

use nalgebra::{Matrix3, Vector3};

use super::truth::dynamic_links;
use crate::kinematics::{ArmModel, Chain, JointVector, Pose, Prismatic, DOF};

/// One link's mass properties in its own frame, as the pass uses them.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Body {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

/// The controller's mass model of an arm, for [`MomentumModel::terms`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MomentumModel {
    bodies: [Body; DOF],
    gravity: Vector3<f64>,
    prismatic: Prismatic,
}

/// `p = M(q) dq`, `C(q, dq)^T dq` and `g(q)` at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MomentumTerms {
    /// Generalized momentum `M(q) dq` (N m s).
    pub p: JointVector,
    /// `C(q, dq)^T dq` (N m).
    pub coriolis_t: JointVector,
    /// Gravity torques `g(q)` (N m), as the motors must supply them.
    pub gravity: JointVector,
}

impl MomentumModel {
    /// The mass model of `arm` (links with the tool added to link 7) on its chain.
    pub fn new(arm: &ArmModel, chain: &Chain) -> MomentumModel {
        let links = dynamic_links(arm, chain);
        MomentumModel {
            bodies: links.map(|l| Body { mass: l.mass, com: Vector3::from(l.com), inertia: l.inertia_matrix() }),
            gravity: arm.gravity(),
            prismatic: chain.prismatic(),
        }
    }

    /// The same model under another gravity vector (base frame, m/s^2; zero for
    /// dynamics alone).
    pub fn with_gravity(mut self, gravity: Vector3<f64>) -> MomentumModel {
        self.gravity = gravity;
        self
    }

    /// The three terms at joint frames `frames` ([`Chain::joint_frames`]: joint `i` turns
    /// about the z axis of frame `i`, link `i` is fixed in it) and joint speeds `dq`.
    #[inline]
    pub fn terms(&self, frames: &[Pose; DOF], dq: &JointVector) -> MomentumTerms {
        // Outward: angular velocity of each link, speed of each joint origin (as a point
        // of the link before it) and of each centre of mass.
        let mut w_prev = Vector3::zeros();
        let mut v_prev = Vector3::zeros();
        let mut o_prev = Vector3::zeros();
        let mut z = [Vector3::zeros(); DOF];
        let mut o = [Vector3::zeros(); DOF];
        let mut w_before = [Vector3::zeros(); DOF];
        let mut v_o = [Vector3::zeros(); DOF];
        let mut c = [Vector3::zeros(); DOF];
        let mut lin = [Vector3::zeros(); DOF];
        let mut ang = [Vector3::zeros(); DOF];
        for i in 0..DOF {
            let r = frames[i].rotation.matrix();
            let oi = frames[i].translation.vector;
            let zi = r.column(2).into_owned();
            let vo = v_prev + w_prev.cross(&(oi - o_prev));
            let slides = self.prismatic.at(i);
            // A revolute joint adds its turn to the link's angular velocity, a prismatic
            // one its slide to the velocity of every point of the link.
            let (wi, vi) = if slides { (w_prev, vo + zi * dq[i]) } else { (w_prev + zi * dq[i], vo) };
            let b = &self.bodies[i];
            let ci = oi + r * b.com;
            let vc = vi + wi.cross(&(ci - oi));
            z[i] = zi;
            o[i] = oi;
            w_before[i] = w_prev;
            v_o[i] = vo;
            c[i] = ci;
            lin[i] = vc * b.mass;
            // Angular momentum about the centre of mass: R I R^T w.
            ang[i] = r * (b.inertia * (r.transpose() * wi));
            w_prev = wi;
            v_prev = vi;
            o_prev = oi;
        }
        // Inward: momentum, angular momentum about the base origin, mass and first
        // moment of links k..n.
        let mut p_sum = Vector3::zeros();
        let mut h_sum = Vector3::zeros();
        let mut m_sum = 0.0;
        let mut s_sum = Vector3::zeros();
        let mut out = MomentumTerms { p: JointVector::zeros(), coriolis_t: JointVector::zeros(), gravity: JointVector::zeros() };
        for k in (0..DOF).rev() {
            let m = self.bodies[k].mass;
            p_sum += lin[k];
            h_sum += ang[k] + c[k].cross(&lin[k]);
            m_sum += m;
            s_sum += c[k] * m;
            let zk = &z[k];
            if self.prismatic.at(k) {
                // Sliding joint k by `d` moves links k..n rigidly along `z_k`, where the
                // carrier's velocity field differs by `w_{k-1} x z_k d`: `dT/dq_k =
                // (w_{k-1} x z_k) . P_k`; its momentum is `z_k . P_k`, its gravity force
                // `-m z_k . g`.
                out.p[k] = zk.dot(&p_sum);
                out.coriolis_t[k] = w_before[k].cross(zk).dot(&p_sum);
                out.gravity[k] = -m_sum * zk.dot(&self.gravity);
                continue;
            }
            let l_o = h_sum - o[k].cross(&p_sum);
            out.p[k] = zk.dot(&l_o);
            out.coriolis_t[k] = -zk.cross(&v_o[k]).dot(&p_sum) - zk.cross(&w_before[k]).dot(&l_o);
            out.gravity[k] = -zk.dot(&(s_sum - o[k] * m_sum).cross(&self.gravity));
        }
        out
    }
}
