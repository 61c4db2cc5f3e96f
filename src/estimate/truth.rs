//! Ground-truth joint torques for the simulator: what the motors of a real arm would
//! measure, `tau_mot = J^T f_ext + friction + dynamics + gravity + noise`, from a model
//! that deliberately differs from the estimator's. The "real" arm has perturbed link
//! masses and centres of mass (the controller's feed-forward and gravity compensation
//! use the published ones), and its friction is Stribeck friction with load-dependent
//! Coulomb level (thesis 14 names both as what the simple model of eq. 10.10 misses).
//! All randomness comes from one seed.

use nalgebra::{Matrix3, Point3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_distr::{Distribution, StandardNormal};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};

use super::rnea::{rnea_inward, Body, BodyLanes, DhConstants, LinkGeometry, LinkMotion};
pub use super::rnea::{gravity_by_jacobians, inverse_dynamics};
use super::JointSample;
use crate::kinematics::{ArmModel, Chain, Jacobian, JointVector, LinkInertial, Pose, Wrench, DOF};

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
    #[inline]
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
    /// The chain's constant DH parts, for the RNEA's link transforms.
    dh: [DhConstants; DOF],
    /// Gravity in DH frame 0 ([`ArmModel::gravity`]).
    gravity: Vector3<f64>,
    model_bodies: [Body; DOF],
    /// The controller's model alone and (real arm, model) side by side, for the RNEA.
    model_lanes: [BodyLanes<1>; DOF],
    pair_lanes: [BodyLanes<2>; DOF],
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
        let model_bodies = dynamic_links(&model, &chain).map(Body::from);
        let real_bodies = dynamic_links(&real, &chain).map(Body::from);
        TruthModel {
            dh: DhConstants::of(&model),
            gravity: model.gravity(),
            model,
            real,
            friction,
            noise_std: [0.02; DOF],
            chain,
            model_lanes: BodyLanes::of([&model_bodies]),
            pair_lanes: BodyLanes::of([&real_bodies, &model_bodies]),
            model_bodies,
            rng,
            last: None,
        }
    }

    /// Replaces the real arm's mass properties (kinematics must be the model's), e.g.
    /// with the model itself to take model-mass errors out of an error analysis.
    pub fn set_real(&mut self, real: ArmModel) {
        self.pair_lanes = BodyLanes::of([&dynamic_links(&real, &self.chain).map(Body::from), &self.model_bodies]);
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
            let j = self.chain.jacobian_at(&frames, &tcp.translation.vector, DOF);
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
        let g = self.gravity;
        let geometry = LinkGeometry::from_dh(&self.dh, self.chain.prismatic(), frames, &state.q);
        let moving = LinkMotion::new(&geometry, &state.dq, &state.ddq, &g);
        // The real arm's pass and, for the estimator, the model's with the same motion
        // (feed-forward and gravity compensation in one) side by side.
        let [rigid_true, model] = rnea_inward(&self.pair_lanes, &geometry, &moving);
        let combined = combined.then_some(model);
        // Free motion: `J^T 0` is zero, and adding it changes nothing.
        let load = if f_ext.iter().all(|v| *v == 0.0) { rigid_true } else { rigid_true + jacobian.transpose() * f_ext };
        let split = split.then(|| {
            let zero = JointVector::zeros();
            let dynamics = LinkMotion::new(&geometry, &state.dq, &state.ddq, &Vector3::zeros());
            let [tau_ff] = rnea_inward(&self.model_lanes, &geometry, &dynamics);
            let still = LinkMotion::new(&geometry, &zero, &zero, &g);
            let [tau_grav] = rnea_inward(&self.model_lanes, &geometry, &still);
            (tau_ff, tau_grav)
        });
        let mut tau = load;
        for ((t, f), v) in tau.iter_mut().zip(&self.friction).zip(state.dq.iter()) {
            *t += f.torque(*v, *t);
        }
        self.last = Some(Noiseless { state: *state, f_ext: *f_ext, friction: self.friction, tau, split, combined });
    }

    /// The last noise-free part with fresh measurement noise, feed-forward and gravity
    /// compensation apart (zero where they were not computed).
    fn split_sample(&mut self, time: f64) -> JointSample {
        let Some(base) = self.last.as_ref() else {
            // Every caller computes the noise-free part first.
            return JointSample { time, q: JointVector::zeros(), dq: JointVector::zeros(), tau_mot: JointVector::zeros(), tau_ff: JointVector::zeros(), tau_grav: JointVector::zeros() };
        };
        let rng = &mut self.rng;
        // `StandardNormal` is what `Normal::new(0, 1)` samples (the same draws), without
        // the `0 + 1 x`.
        let tau_mot = JointVector::from_fn(|i, _| {
            let n: f64 = StandardNormal.sample(rng);
            base.tau[i] + n * self.noise_std[i]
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
