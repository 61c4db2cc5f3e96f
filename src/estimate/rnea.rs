//! Recursive Newton-Euler inverse dynamics over the arm's joint frames (Craig, ch. 6),
//! with several mass models side by side in one pass: the simulated real arm and the
//! controller's model share the geometry and the outward motion.

use nalgebra::{Matrix3, Point3, Vector3};

use super::truth::dynamic_links;
use crate::kinematics::{ArmModel, Chain, JointVector, LinkInertial, Pose, Prismatic, Wrench, DOF};

/// Recursive Newton-Euler inverse dynamics in modified DH frames (Craig, ch. 6):
/// `H(q) ddq + C(q, dq) dq + tau_grav(q)` for the joint frames of `q`
/// ([`Chain::joint_frames`]) of `chain` (whose prismatic joints it takes from it), link mass properties from [`dynamic_links`] and gravity
/// vector `gravity` in base coordinates (pass zero for dynamics only).
pub fn inverse_dynamics(
    chain: &Chain,
    links: &[LinkInertial; DOF],
    frames: &[Pose; DOF],
    dq: &JointVector,
    ddq: &JointVector,
    gravity: &Vector3<f64>,
) -> JointVector {
    let geometry = LinkGeometry::from_frames(frames, chain.prismatic());
    let motion = LinkMotion::new(&geometry, dq, ddq, gravity);
    let [tau] = rnea_inward(&BodyLanes::of([&links.map(Body::from)]), &geometry, &motion);
    tau
}

/// The constant part of a modified DH row as the RNEA uses it: `cos`, `sin` of the
/// twist `alpha_{i-1}` and the origin of frame `i` in frame `i-1`,
/// `RotX(alpha) TransX(a) TransZ(d)` applied to zero: `(a, -sin(alpha) d, cos(alpha) d)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DhConstants {
    ca: f64,
    sa: f64,
    p: Vector3<f64>,
}

impl DhConstants {
    pub(crate) fn of(arm: &ArmModel) -> [DhConstants; DOF] {
        arm.joints.map(|j| {
            // The same twist values as `ArmModel::chain` uses for the frames.
            let (sa, ca) = j.alpha.sin_cos();
            DhConstants { ca, sa, p: Vector3::new(j.a, -sa * j.d, ca * j.d) }
        })
    }

    /// The origin of the frame in its parent's at joint value `q`; a prismatic joint
    /// (`prismatic`) slides it by `q` along its z axis, which is `(0, -sin(alpha),
    /// cos(alpha))` there.
    #[inline]
    fn origin(&self, q: f64, prismatic: bool) -> Vector3<f64> {
        if prismatic {
            self.p + Vector3::new(0.0, -self.sa * q, self.ca * q)
        } else {
            self.p
        }
    }
}

/// Mass properties of one link as the RNEA uses them: centre of mass as a vector and the
/// inertia tensor built once.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Body {
    mass: f64,
    com: Vector3<f64>,
    inertia: Matrix3<f64>,
}

impl From<LinkInertial> for Body {
    fn from(l: LinkInertial) -> Body {
        Body { mass: l.mass, com: Vector3::from(l.com), inertia: l.inertia_matrix() }
    }
}

/// One link frame in its parent's: `R = RotX(alpha) RotZ(theta)` as the four cosines
/// and sines, and the frame's origin `p` in the parent frame. Rotating a vector by `R`
/// or `R^T` this way costs eight products instead of nine, and the joint angle's cosine
/// and sine come from two dot products of the frames at hand.
#[derive(Debug, Clone, Copy)]
struct Link {
    c: f64,
    s: f64,
    ca: f64,
    sa: f64,
    p: Vector3<f64>,
}

impl Link {
    /// `R^T u`: a vector of the parent frame in this link's frame.
    #[inline(always)]
    fn to_child(&self, u: &Vector3<f64>) -> Vector3<f64> {
        let v1 = self.ca * u.y + self.sa * u.z;
        let v2 = self.ca * u.z - self.sa * u.y;
        Vector3::new(self.c * u.x + self.s * v1, self.c * v1 - self.s * u.x, v2)
    }

    /// `R u`, lane by lane: a vector of this link's frame in the parent frame.
    #[inline(always)]
    fn lanes_to_parent<const N: usize>(&self, u: &Lanes<N>) -> Lanes<N> {
        let v0: [f64; N] = std::array::from_fn(|k| self.c * u[0][k] - self.s * u[1][k]);
        let v1: [f64; N] = std::array::from_fn(|k| self.s * u[0][k] + self.c * u[1][k]);
        [v0, std::array::from_fn(|k| self.ca * v1[k] - self.sa * u[2][k]), std::array::from_fn(|k| self.sa * v1[k] + self.ca * u[2][k])]
    }
}

/// Each link frame in its parent's frame: what every RNEA pass at one configuration
/// shares.
pub(crate) struct LinkGeometry {
    links: [Link; DOF],
    /// Which joints slide instead of turning.
    prismatic: Prismatic,
}

impl LinkGeometry {
    /// From the chain's constant DH parts and the joint frames: `R_prev^T R_i` is
    /// `RotX(alpha) RotZ(theta)`, whose first row is `(cos theta, -sin theta, 0)`.
    #[inline]
    pub(crate) fn from_dh(rows: &[DhConstants; DOF], prismatic: Prismatic, frames: &[Pose; DOF], q: &JointVector) -> LinkGeometry {
        let mut prev = Vector3::x();
        let mut prev_is_base = true;
        let links = std::array::from_fn(|i| {
            let r = frames[i].rotation.matrix();
            let (x, y) = (r.column(0), r.column(1));
            let (c, s) = if prev_is_base { (x[0], -y[0]) } else { (prev.dot(&x), -prev.dot(&y)) };
            prev = x.into_owned();
            prev_is_base = false;
            let row = &rows[i];
            Link { c, s, ca: row.ca, sa: row.sa, p: row.origin(q[i], prismatic.at(i)) }
        });
        LinkGeometry { links, prismatic }
    }

    /// From the joint frames alone (of a modified DH chain): `R_prev^T R_i` and
    /// `R_prev^T (p_i - p_prev)`.
    pub(crate) fn from_frames(frames: &[Pose; DOF], prismatic: Prismatic) -> LinkGeometry {
        let mut rp = Matrix3::identity();
        let mut pp = Vector3::zeros();
        let links = std::array::from_fn(|i| {
            let ri = *frames[i].rotation.matrix();
            let pi = frames[i].translation.vector;
            let local = rp.transpose() * ri;
            let p = rp.transpose() * (pi - pp);
            rp = ri;
            pp = pi;
            Link { c: local[(0, 0)], s: -local[(0, 1)], ca: local[(2, 2)], sa: -local[(1, 2)], p }
        });
        LinkGeometry { links, prismatic }
    }
}

/// The outward pass: angular velocity, angular acceleration and linear acceleration
/// (gravity included as an upward acceleration of the base) of each link frame, in its
/// own frame. Independent of the masses, so passes for two mass models share it.
pub(crate) struct LinkMotion {
    w: [Vector3<f64>; DOF],
    dw: [Vector3<f64>; DOF],
    dv: [Vector3<f64>; DOF],
}

impl LinkMotion {
    #[inline]
    pub(crate) fn new(geometry: &LinkGeometry, dq: &JointVector, ddq: &JointVector, gravity: &Vector3<f64>) -> LinkMotion {
        let mut w = Vector3::zeros();
        let mut dw = Vector3::zeros();
        let mut dv = -gravity;
        let mut out = LinkMotion { w: [Vector3::zeros(); DOF], dw: [Vector3::zeros(); DOF], dv: [Vector3::zeros(); DOF] };
        for i in 0..DOF {
            let l = &geometry.links[i];
            let carried = dw.cross(&l.p) + w.cross(&w.cross(&l.p)) + dv;
            let u = l.to_child(&w);
            if geometry.prismatic.at(i) {
                // The joint slides along its own z axis: no rotation of its own, and the
                // Coriolis and sliding accelerations `2 w x (dq z) + ddq z` (Craig 6.50).
                w = u;
                dw = l.to_child(&dw);
                dv = l.to_child(&carried);
                dv.x += 2.0 * w.y * dq[i];
                dv.y -= 2.0 * w.x * dq[i];
                dv.z += ddq[i];
            } else {
                // The joint turns about its own z axis: `u x (dq z) = (u_y dq, -u_x dq, 0)`.
                let mut dw_new = l.to_child(&dw);
                dw_new.x += u.y * dq[i];
                dw_new.y -= u.x * dq[i];
                dw_new.z += ddq[i];
                w = Vector3::new(u.x, u.y, u.z + dq[i]);
                dw = dw_new;
                dv = l.to_child(&carried);
            }
            out.w[i] = w;
            out.dw[i] = dw;
            out.dv[i] = dv;
        }
        out
    }
}

/// A 3-vector of `N` mass models side by side (`[x, y, z]`, each with one lane per
/// model): the passes for the real arm and the controller's model go through the same
/// operations on different masses, so the compiler can do both lanes in one instruction.
type Lanes<const N: usize> = [[f64; N]; 3];

/// The mass properties of one link for `N` mass models, lane by lane.
#[derive(Debug, Clone, Copy)]
pub(crate) struct BodyLanes<const N: usize> {
    mass: [f64; N],
    com: Lanes<N>,
    /// Rows of the inertia tensor.
    inertia: [Lanes<N>; 3],
}

impl<const N: usize> BodyLanes<N> {
    pub(crate) fn of(bodies: [&[Body; DOF]; N]) -> [BodyLanes<N>; DOF] {
        std::array::from_fn(|i| BodyLanes {
            mass: bodies.map(|b| b[i].mass),
            com: std::array::from_fn(|r| bodies.map(|b| b[i].com[r])),
            inertia: std::array::from_fn(|r| std::array::from_fn(|c| bodies.map(|b| b[i].inertia[(r, c)]))),
        })
    }
}

#[inline(always)]
fn lanes<const N: usize>(f: impl Fn(usize, usize) -> f64) -> Lanes<N> {
    std::array::from_fn(|r| std::array::from_fn(|k| f(r, k)))
}

/// `a x b` for a vector `a` shared by the lanes.
#[inline(always)]
fn cross_shared<const N: usize>(a: &Vector3<f64>, b: &Lanes<N>) -> Lanes<N> {
    let [bx, by, bz] = b;
    [
        std::array::from_fn(|k| a.y * bz[k] - a.z * by[k]),
        std::array::from_fn(|k| a.z * bx[k] - a.x * bz[k]),
        std::array::from_fn(|k| a.x * by[k] - a.y * bx[k]),
    ]
}

/// `a x b` lane by lane.
#[inline(always)]
fn cross_lanes<const N: usize>(a: &Lanes<N>, b: &Lanes<N>) -> Lanes<N> {
    let ([ax, ay, az], [bx, by, bz]) = (a, b);
    [
        std::array::from_fn(|k| ay[k] * bz[k] - az[k] * by[k]),
        std::array::from_fn(|k| az[k] * bx[k] - ax[k] * bz[k]),
        std::array::from_fn(|k| ax[k] * by[k] - ay[k] * bx[k]),
    ]
}

/// `M v` for lane matrices `m` (rows) and a shared vector `v`.
#[inline(always)]
fn mat_shared<const N: usize>(m: &[Lanes<N>; 3], v: &Vector3<f64>) -> Lanes<N> {
    lanes(|r, k| m[r][0][k] * v.x + m[r][1][k] * v.y + m[r][2][k] * v.z)
}

/// The mass-dependent rest of an RNEA evaluation for `N` mass models at once (they share
/// the geometry and motion): link forces and moments, then the inward pass to joint
/// torques. Each lane is the same computation as a pass of its model alone.
#[inline]
pub(crate) fn rnea_inward<const N: usize>(bodies: &[BodyLanes<N>; DOF], geometry: &LinkGeometry, motion: &LinkMotion) -> [JointVector; N] {
    let mut f: Lanes<N> = [[0.0; N]; 3];
    let mut n: Lanes<N> = [[0.0; N]; 3];
    let mut tau = [JointVector::zeros(); N];
    for i in (0..DOF).rev() {
        let (w, dw, dv) = (&motion.w[i], &motion.dw[i], &motion.dv[i]);
        let b = &bodies[i];
        // F = m (dw x c + w x (w x c) + dv).
        let dwc = cross_shared(dw, &b.com);
        let wwc = cross_shared(w, &cross_shared(w, &b.com));
        let force: Lanes<N> = lanes(|r, k| b.mass[k] * (dwc[r][k] + wwc[r][k] + dv[r]));
        // N = I dw + w x (I w).
        let idw = mat_shared(&b.inertia, dw);
        let wiw = cross_shared(w, &mat_shared(&b.inertia, w));
        let cf = cross_lanes(&b.com, &force);
        if let Some(next) = geometry.links.get(i + 1) {
            let rf = next.lanes_to_parent(&f);
            let rn = next.lanes_to_parent(&n);
            let prf = cross_shared(&next.p, &rf);
            n = lanes(|r, k| idw[r][k] + wiw[r][k] + rn[r][k] + cf[r][k] + prf[r][k]);
            f = lanes(|r, k| rf[r][k] + force[r][k]);
        } else {
            n = lanes(|r, k| idw[r][k] + wiw[r][k] + cf[r][k]);
            f = force;
        }
        // A revolute joint carries the moment about its axis, a prismatic one the force.
        let along = if geometry.prismatic.at(i) { f[2] } else { n[2] };
        for (t, v) in tau.iter_mut().zip(along) {
            t[i] = v;
        }
    }
    tau
}

/// Gravity torques from point Jacobians of the link centres of mass,
/// `-sum_j J_cj^T m_j g`: an independent check of [`inverse_dynamics`].
pub fn gravity_by_jacobians(arm: &ArmModel, chain: &Chain, q: &JointVector, gravity: &Vector3<f64>) -> JointVector {
    let frames = chain.joint_frames(q);
    let links = dynamic_links(arm, chain);
    let mut tau = JointVector::zeros();
    for (k, l) in links.iter().enumerate() {
        let c = frames[k] * Point3::from(l.com);
        let j = chain.jacobian_at(&frames, &c.coords, k + 1);
        let f = Wrench::new(gravity.x, gravity.y, gravity.z, 0.0, 0.0, 0.0) * l.mass;
        tau -= j.transpose() * f;
    }
    tau
}
