//! Ground-truth joint torques for the simulator: what the motors of a real arm would
//! measure, `tau_mot = J^T f_ext + friction + dynamics + gravity + noise`, from a model
//! that deliberately differs from the estimator's. The "real" arm has perturbed link
//! masses and centres of mass (the controller's feed-forward and gravity compensation
//! use the published ones), and its friction is Stribeck friction with load-dependent
//! Coulomb level (thesis 14 names both as what the simple model of eq. 10.10 misses).
//! All randomness comes from one seed.

use nalgebra::{Matrix3, Point3, Rotation3, Translation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, Normal};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::{JointSample, GRAVITY};
use crate::kinematics::{jacobian_at, ArmModel, Chain, Jacobian, JointVector, LinkInertial, Pose, Wrench, DOF};

/// Stribeck friction of one joint with load dependence:
/// `tau = (c(v) + mu |tau_load| + (s - c) exp(-(v/vs)^2)) tanh(v/eps) + b v`
/// with `c(v)` the Coulomb level of the speed's sign.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StribeckJoint {
    /// Coulomb level for positive speed (N m).
    pub coulomb_pos: f64,
    /// Coulomb level for negative speed (N m, magnitude).
    pub coulomb_neg: f64,
    /// Static (breakaway) level over Coulomb level.
    pub static_ratio: f64,
    /// Stribeck speed (rad/s).
    pub stribeck_speed: f64,
    /// Viscous coefficient (N m s/rad).
    pub viscous: f64,
    /// Extra Coulomb friction per N m of transmitted load torque.
    pub load_coeff: f64,
    /// Smoothing speed of the sign change (rad/s).
    pub smoothing: f64,
}

impl StribeckJoint {
    /// Friction torque at speed `v` under transmitted load torque `load`.
    pub fn torque(&self, v: f64, load: f64) -> f64 {
        let c = if v >= 0.0 { self.coulomb_pos } else { self.coulomb_neg } + self.load_coeff * load.abs();
        let s = self.static_ratio * c;
        let bump = (s - c) * (-(v / self.stribeck_speed).powi(2)).exp();
        (c + bump) * (v / self.smoothing).tanh() + self.viscous * v
    }
}

/// Joint angles, speeds and accelerations at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct JointState {
    /// Angles (rad).
    pub q: JointVector,
    /// Speeds (rad/s).
    pub dq: JointVector,
    /// Accelerations (rad/s^2).
    pub ddq: JointVector,
}

/// The simulated real arm and its controller's model of it.
#[derive(Debug, Clone)]
pub struct TruthModel {
    /// The controller's model (published parameters): feed-forward and gravity
    /// compensation are computed from it.
    pub model: ArmModel,
    /// The "real" arm: the model with perturbed masses and centres of mass.
    pub real: ArmModel,
    /// Real friction per joint.
    pub friction: [StribeckJoint; DOF],
    /// Standard deviation of the motor-torque measurement noise per joint (N m).
    pub noise_std: [f64; DOF],
    chain: Chain,
    model_links: [LinkInertial; DOF],
    real_links: [LinkInertial; DOF],
    model_inertia: [Matrix3<f64>; DOF],
    real_inertia: [Matrix3<f64>; DOF],
    rng: Pcg64,
    /// The noise-free part of the last sample, reused while the arm rests.
    last: Option<Noiseless>,
}

/// Everything in a sample but the measurement noise, with what it was computed from: an
/// arm at rest under an unchanged contact has exactly the same torques every cycle, so a
/// sample whose inputs equal these exactly reuses them (bit-identical, no RNEA).
#[derive(Debug, Clone, Copy)]
struct Noiseless {
    state: JointState,
    f_ext: Wrench,
    friction: [StribeckJoint; DOF],
    /// Rigid-body torques, contact and friction: `tau_mot` before the noise.
    tau: JointVector,
    /// The controller's feed-forward and gravity compensation, apart.
    split: Option<(JointVector, JointVector)>,
    /// Their sum, from one RNEA pass with gravity.
    combined: Option<JointVector>,
}

impl TruthModel {
    /// A real Panda derived from the published model with seed `seed`: link masses off
    /// by up to about 5 %, centres of mass by a few mm, Stribeck friction around the
    /// published Coulomb levels (Gaz et al.) with viscous and load-dependent parts, and
    /// 0.02 N m torque noise.
    pub fn panda(seed: u64) -> TruthModel {
        TruthModel::new(ArmModel::panda(), seed)
    }

    /// A real arm derived from `model` with seed `seed`.
    pub fn new(model: ArmModel, seed: u64) -> TruthModel {
        let mut rng = Pcg64::seed_from_u64(seed);
        let mut real = model.clone();
        for l in real.links.iter_mut().chain(std::iter::once(&mut real.tool_inertial)) {
            l.mass *= 1.0 + rng.random_range(-0.05..0.05);
            for c in l.com.iter_mut() {
                *c += rng.random_range(-0.004..0.004);
            }
        }
        let viscous = [0.35, 0.35, 0.3, 0.3, 0.15, 0.12, 0.1];
        let friction: [StribeckJoint; DOF] = std::array::from_fn(|i| {
            let (pos, neg) = match &model.published_friction {
                Some(f) => {
                    let f = f[i];
                    let c0 = f.phi1 / (1.0 + (-f.phi2 * f.phi3).exp());
                    (f.phi1 - c0, c0)
                }
                None => (0.4, 0.4),
            };
            StribeckJoint {
                coulomb_pos: pos * (1.0 + rng.random_range(-0.1..0.1)),
                coulomb_neg: neg * (1.0 + rng.random_range(-0.1..0.1)),
                static_ratio: 1.3 + rng.random_range(0.0..0.3),
                stribeck_speed: 0.03 + rng.random_range(0.0..0.04),
                viscous: viscous[i] * (1.0 + rng.random_range(-0.2..0.2)),
                load_coeff: 0.01 + rng.random_range(0.0..0.01),
                smoothing: 0.002,
            }
        });
        let chain = model.chain();
        let model_links = dynamic_links(&model, &chain);
        let real_links = dynamic_links(&real, &chain);
        TruthModel {
            model,
            real,
            friction,
            noise_std: [0.02; DOF],
            chain,
            model_inertia: model_links.map(|l| l.inertia_matrix()),
            real_inertia: real_links.map(|l| l.inertia_matrix()),
            model_links,
            real_links,
            rng,
            last: None,
        }
    }

    /// Replaces the real arm's mass properties (kinematics must be the model's), e.g.
    /// with the model itself to take model-mass errors out of an error analysis.
    pub fn set_real(&mut self, real: ArmModel) {
        self.real_links = dynamic_links(&real, &self.chain);
        self.real_inertia = self.real_links.map(|l| l.inertia_matrix());
        self.real = real;
        self.last = None;
    }

    /// The kinematic chain (shared by model and real arm: kinematics are exact).
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// One logged control cycle at `time`: true motor torques for the state and the
    /// external wrench `f_ext` at the TCP (base coordinates), with the controller's
    /// feed-forward and gravity compensation from its model.
    pub fn sample(&mut self, time: f64, state: &JointState, f_ext: &Wrench) -> JointSample {
        if !self.resting(state, f_ext, true, false) {
            let frames = self.chain.joint_frames(&state.q);
            let tcp = self.chain.tcp_pose(&frames);
            let j = jacobian_at(&frames, &tcp.translation.vector, DOF);
            self.noiseless(state, f_ext, &frames, &j, true, false);
        }
        self.split_sample(time)
    }

    /// [`TruthModel::sample`] for a caller that has the joint frames
    /// ([`Chain::joint_frames`]) and the TCP Jacobian of `state.q` on this model's chain
    /// already, e.g. from inverse kinematics: the same sample without computing them again.
    pub fn sample_at(&mut self, time: f64, state: &JointState, f_ext: &Wrench, frames: &[Pose; DOF], jacobian: &Jacobian) -> JointSample {
        if !self.resting(state, f_ext, true, false) {
            self.noiseless(state, f_ext, frames, jacobian, true, false);
        }
        self.split_sample(time)
    }

    /// One cycle for an estimator, which uses the controller's torques only as the sum
    /// `tau_ff + tau_grav`: the sample carries that sum in `tau_ff` (and zero in
    /// `tau_grav`), from one RNEA pass of the model with gravity that shares the real
    /// arm's outward pass. With `split`, also the same cycle (same noise) with the two
    /// apart, as [`TruthModel::sample_at`] gives them, for a joint log. Frames and Jacobian
    /// as for [`TruthModel::sample_at`].
    pub fn sample_combined_at(
        &mut self,
        time: f64,
        state: &JointState,
        f_ext: &Wrench,
        frames: &[Pose; DOF],
        jacobian: &Jacobian,
        split: bool,
    ) -> (JointSample, Option<JointSample>) {
        if !self.resting(state, f_ext, split, true) {
            self.noiseless(state, f_ext, frames, jacobian, split, true);
        }
        let apart = self.split_sample(time);
        let combined = JointSample { tau_ff: self.last.as_ref().and_then(|l| l.combined).unwrap_or_default(), tau_grav: JointVector::zeros(), ..apart };
        (combined, split.then_some(apart))
    }

    /// The last sample's noise-free part when it holds for these inputs (they are exactly
    /// the same, and so is the friction, whose fields are public) and has the parts asked for.
    fn resting(&self, state: &JointState, f_ext: &Wrench, split: bool, combined: bool) -> bool {
        self.last.as_ref().is_some_and(|l| {
            l.state == *state
                && l.f_ext == *f_ext
                && l.friction == self.friction
                && (!split || l.split.is_some())
                && (!combined || l.combined.is_some())
        })
    }

    /// Computes the noise-free part of a sample: RNEA of the real arm with gravity, the
    /// contact through `J^T`, friction, and the controller's torques from its model, apart
    /// (dynamics and gravity, as the controller computes them) and/or as one sum. The
    /// passes share the link transforms and the outward motion.
    fn noiseless(&mut self, state: &JointState, f_ext: &Wrench, frames: &[Pose; DOF], jacobian: &Jacobian, split: bool, combined: bool) {
        let zero = JointVector::zeros();
        let g = Vector3::new(0.0, 0.0, -GRAVITY);
        let geometry = LinkGeometry::new(frames);
        let moving = LinkMotion::new(&geometry, &state.dq, &state.ddq);
        let dv = accelerations(&geometry, &moving, &g);
        let rigid_true = rnea_inward(&self.real_links, &self.real_inertia, &geometry, &moving, &dv);
        let tau_ext = jacobian.transpose() * f_ext;
        let split = split.then(|| {
            let tau_ff = rnea_pass(&self.model_links, &self.model_inertia, &geometry, &moving, &Vector3::zeros());
            let still = LinkMotion::new(&geometry, &zero, &zero);
            let tau_grav = rnea_pass(&self.model_links, &self.model_inertia, &geometry, &still, &g);
            (tau_ff, tau_grav)
        });
        let combined = combined.then(|| rnea_inward(&self.model_links, &self.model_inertia, &geometry, &moving, &dv));
        let load = rigid_true + tau_ext;
        let tau = JointVector::from_fn(|i, _| load[i] + self.friction[i].torque(state.dq[i], load[i]));
        self.last = Some(Noiseless { state: *state, f_ext: *f_ext, friction: self.friction, tau, split, combined });
    }

    /// The last noise-free part with fresh measurement noise, feed-forward and gravity
    /// compensation apart (zero where they were not computed).
    fn split_sample(&mut self, time: f64) -> JointSample {
        let Some(base) = self.last.as_ref() else {
            // Every caller computes the noise-free part first.
            return JointSample { time, q: JointVector::zeros(), dq: JointVector::zeros(), tau_mot: JointVector::zeros(), tau_ff: JointVector::zeros(), tau_grav: JointVector::zeros() };
        };
        let noise = Normal::new(0.0, 1.0).ok();
        let rng = &mut self.rng;
        let tau_mot = JointVector::from_fn(|i, _| {
            let n = noise.map_or(0.0, |d| d.sample(rng)) * self.noise_std[i];
            base.tau[i] + n
        });
        let (tau_ff, tau_grav) = base.split.unwrap_or_default();
        JointSample { time, q: base.state.q, dq: base.state.dq, tau_mot, tau_ff, tau_grav }
    }
}

/// The links' mass properties with the tool rigidly added to link 7 (in frame 7).
pub fn dynamic_links(arm: &ArmModel, chain: &Chain) -> [LinkInertial; DOF] {
    let mut links = arm.links;
    links[DOF - 1] = link7_with_tool(arm, chain);
    links
}

fn link7_with_tool(arm: &ArmModel, chain: &Chain) -> LinkInertial {
    let l = arm.links[DOF - 1];
    let t = arm.tool_inertial;
    let flange_in_7: Pose = chain.flange_in_last();
    let ct = flange_in_7 * Point3::from(t.com);
    let it = flange_in_7.rotation.matrix() * t.inertia_matrix() * flange_in_7.rotation.matrix().transpose();
    let m = l.mass + t.mass;
    let cl = Vector3::from(l.com);
    let c = if m > 0.0 { (cl * l.mass + ct.coords * t.mass) / m } else { cl };
    let shift = |mass: f64, r: Vector3<f64>| mass * (Matrix3::identity() * r.dot(&r) - r * r.transpose());
    let i = l.inertia_matrix() + shift(l.mass, cl - c) + it + shift(t.mass, ct.coords - c);
    LinkInertial { mass: m, com: [c.x, c.y, c.z], inertia: [i[(0, 0)], i[(0, 1)], i[(0, 2)], i[(1, 1)], i[(1, 2)], i[(2, 2)]] }
}

/// Recursive Newton-Euler inverse dynamics in modified DH frames (Craig, ch. 6):
/// `H(q) ddq + C(q, dq) dq + tau_grav(q)` for the joint frames of `q`
/// ([`Chain::joint_frames`]), link mass properties from [`dynamic_links`] and gravity
/// vector `gravity` in base coordinates (pass zero for dynamics only).
pub fn inverse_dynamics(
    links: &[LinkInertial; DOF],
    frames: &[Pose; DOF],
    dq: &JointVector,
    ddq: &JointVector,
    gravity: &Vector3<f64>,
) -> JointVector {
    let geometry = LinkGeometry::new(frames);
    let motion = LinkMotion::new(&geometry, dq, ddq);
    rnea_pass(links, &links.map(|l| l.inertia_matrix()), &geometry, &motion, gravity)
}

/// Each link frame in its parent's frame, and the inverse rotation: what every RNEA
/// pass at one configuration shares.
struct LinkGeometry {
    local: [Pose; DOF],
    rt: [Rotation3<f64>; DOF],
}

impl LinkGeometry {
    fn new(frames: &[Pose; DOF]) -> LinkGeometry {
        let mut local = [Pose::identity(); DOF];
        let mut rt = [Rotation3::identity(); DOF];
        let mut rp = Matrix3::identity();
        let mut pp = Vector3::zeros();
        for i in 0..DOF {
            // `prev^-1 * frame_i` written out: `R_prev^T R_i` and `R_prev^T (p_i - p_prev)`.
            let ri = frames[i].rotation.matrix();
            let pi = frames[i].translation.vector;
            let rl = Matrix3::from_fn(|r, c| rp[(0, r)] * ri[(0, c)] + rp[(1, r)] * ri[(1, c)] + rp[(2, r)] * ri[(2, c)]);
            let d = pi - pp;
            let p = Vector3::from_fn(|r, _| rp[(0, r)] * d[0] + rp[(1, r)] * d[1] + rp[(2, r)] * d[2]);
            local[i] = Pose::from_parts(Translation3::from(p), Rotation3::from_matrix_unchecked(rl));
            rt[i] = Rotation3::from_matrix_unchecked(rl.transpose());
            rp = *ri;
            pp = pi;
        }
        LinkGeometry { local, rt }
    }
}

/// The outward pass's angular velocities and accelerations of each link (own frame), and
/// the part of each link's linear acceleration that comes from the parent's rotation:
/// independent of masses and gravity, so passes with the same joint motion share them.
struct LinkMotion {
    w: [Vector3<f64>; DOF],
    dw: [Vector3<f64>; DOF],
    /// `dw_{i-1} x p_i + w_{i-1} x (w_{i-1} x p_i)`: the linear acceleration of frame `i`
    /// is `R_i^T (this + dv_{i-1})`.
    carried: [Vector3<f64>; DOF],
}

impl LinkMotion {
    fn new(geometry: &LinkGeometry, dq: &JointVector, ddq: &JointVector) -> LinkMotion {
        let z = Vector3::z();
        let mut w = Vector3::zeros();
        let mut dw = Vector3::zeros();
        let mut out = LinkMotion { w: [Vector3::zeros(); DOF], dw: [Vector3::zeros(); DOF], carried: [Vector3::zeros(); DOF] };
        for i in 0..DOF {
            let rt = &geometry.rt[i];
            let p = geometry.local[i].translation.vector;
            let w_new = rt * w + dq[i] * z;
            let dw_new = rt * dw + (rt * w).cross(&(dq[i] * z)) + ddq[i] * z;
            out.carried[i] = dw.cross(&p) + w.cross(&w.cross(&p));
            w = w_new;
            dw = dw_new;
            out.w[i] = w;
            out.dw[i] = dw;
        }
        out
    }
}

/// One RNEA evaluation for link masses `links` (inertia tensors `inertia`) given the
/// shared geometry and motion: the linear accelerations with gravity, then the inward
/// force and moment pass.
fn rnea_pass(
    links: &[LinkInertial; DOF],
    inertia: &[Matrix3<f64>; DOF],
    geometry: &LinkGeometry,
    motion: &LinkMotion,
    gravity: &Vector3<f64>,
) -> JointVector {
    rnea_inward(links, inertia, geometry, motion, &accelerations(geometry, motion, gravity))
}

/// The linear acceleration of each link frame (own frame), gravity included as an
/// upward acceleration of the base: independent of the masses.
fn accelerations(geometry: &LinkGeometry, motion: &LinkMotion, gravity: &Vector3<f64>) -> [Vector3<f64>; DOF] {
    let mut dv = -gravity;
    let mut out = [Vector3::zeros(); DOF];
    for i in 0..DOF {
        dv = geometry.rt[i] * (motion.carried[i] + dv);
        out[i] = dv;
    }
    out
}

/// The mass-dependent rest of an RNEA evaluation: link forces and moments from the
/// motion and the frame accelerations `dv`, then the inward pass to joint torques.
fn rnea_inward(
    links: &[LinkInertial; DOF],
    inertia: &[Matrix3<f64>; DOF],
    geometry: &LinkGeometry,
    motion: &LinkMotion,
    dv: &[Vector3<f64>; DOF],
) -> JointVector {
    let z = Vector3::z();
    let mut force = [Vector3::zeros(); DOF];
    let mut moment = [Vector3::zeros(); DOF];
    for i in 0..DOF {
        let (w, dw) = (&motion.w[i], &motion.dw[i]);
        let c = Vector3::from(links[i].com);
        let dvc = dw.cross(&c) + w.cross(&w.cross(&c)) + dv[i];
        force[i] = links[i].mass * dvc;
        moment[i] = inertia[i] * dw + w.cross(&(inertia[i] * w));
    }
    // Inward pass.
    let mut f = Vector3::zeros();
    let mut n = Vector3::zeros();
    let mut tau = JointVector::zeros();
    for i in (0..DOF).rev() {
        let (rf, rn, p) = if i + 1 < DOF {
            let t = geometry.local[i + 1];
            (t.rotation * f, t.rotation * n, t.translation.vector)
        } else {
            (Vector3::zeros(), Vector3::zeros(), Vector3::zeros())
        };
        let c = Vector3::from(links[i].com);
        let f_new = rf + force[i];
        n = moment[i] + rn + c.cross(&force[i]) + p.cross(&rf);
        f = f_new;
        tau[i] = n.dot(&z);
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
        let j = jacobian_at(&frames, &c.coords, k + 1);
        let f = Wrench::new(gravity.x, gravity.y, gravity.z, 0.0, 0.0, 0.0) * l.mass;
        tau -= j.transpose() * f;
    }
    tau
}

/// A smooth multi-sine joint trajectory around a configuration, inside the joint
/// limits: the free-motion and calibration runs of thesis 10.4.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Excitation {
    /// Centre configuration (rad).
    pub centre: [f64; DOF],
    /// Per joint: (amplitude rad, angular frequency rad/s, phase rad) of each harmonic.
    pub harmonics: Vec<[(f64, f64, f64); DOF]>,
    /// Constant joint speed added to the harmonics (rad/s).
    #[serde(default)]
    pub velocity: [f64; DOF],
}

impl Excitation {
    /// A random trajectory around `centre`: three harmonics per joint whose amplitudes
    /// add up to at most `amplitude` (rad), and at most 90 % of the distance from
    /// `centre` to the nearer joint limit of `arm`, so it never leaves the limits.
    pub fn random(arm: &ArmModel, centre: &JointVector, amplitude: f64, seed: u64) -> Excitation {
        let mut rng = Pcg64::seed_from_u64(seed);
        let harmonics = (0..3)
            .map(|k| {
                std::array::from_fn(|i| {
                    let [lo, hi] = arm.limits[i];
                    let room = (centre[i] - lo).min(hi - centre[i]).max(0.0);
                    let a = (amplitude.min(0.9 * room) / 3.0) * rng.random_range(0.5..1.0);
                    let w = (k as f64 + 1.0) * rng.random_range(0.8..1.6);
                    (a, w, rng.random_range(0.0..std::f64::consts::TAU))
                })
            })
            .collect();
        Excitation { centre: std::array::from_fn(|i| centre[i]), harmonics, velocity: [0.0; DOF] }
    }

    /// Constant joint speeds from `centre`: a guarded approach motion, with every joint
    /// moving one way at a random speed of `min_speed..max_speed` rad/s.
    pub fn linear(centre: &JointVector, min_speed: f64, max_speed: f64, seed: u64) -> Excitation {
        let mut rng = Pcg64::seed_from_u64(seed);
        let lo = min_speed.min(max_speed);
        let hi = max_speed.max(min_speed);
        let velocity = std::array::from_fn(|_| {
            let v = if hi > lo { rng.random_range(lo..hi) } else { lo };
            if rng.random_bool(0.5) { v } else { -v }
        });
        Excitation { centre: std::array::from_fn(|i| centre[i]), harmonics: Vec::new(), velocity }
    }

    /// Angles, speeds and accelerations at time `t`.
    pub fn state(&self, t: f64) -> JointState {
        let v = JointVector::from(self.velocity);
        let mut s = JointState { q: JointVector::from(self.centre) + v * t, dq: v, ..JointState::default() };
        for h in &self.harmonics {
            for (i, (a, w, p)) in h.iter().enumerate() {
                let (sn, cs) = (w * t + p).sin_cos();
                s.q[i] += a * sn;
                s.dq[i] += a * w * cs;
                s.ddq[i] -= a * w * w * sn;
            }
        }
        s
    }
}

/// Simulates a run of `n` cycles of `dt` seconds along `traj` with the wrench `wrench(k)`
/// at cycle `k`; returns the samples.
pub fn simulate_run(
    truth: &mut TruthModel,
    traj: &Excitation,
    n: usize,
    dt: f64,
    mut wrench: impl FnMut(usize, &JointState) -> Wrench,
) -> Vec<JointSample> {
    (0..n)
        .map(|k| {
            let t = k as f64 * dt;
            let s = traj.state(t);
            let f = wrench(k, &s);
            truth.sample(t, &s, &f)
        })
        .collect()
}

impl TruthModel {
    /// The same real arm with its torque-measurement noise drawn from `seed`: the arm's
    /// identity (its perturbed masses and friction) stays that of the construction seed, so
    /// that a calibration holds for every run of the arm whatever the run's noise seed.
    pub fn with_noise_seed(mut self, seed: u64) -> TruthModel {
        self.rng = Pcg64::seed_from_u64(seed);
        self
    }
}
