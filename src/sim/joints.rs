//! The joint model of a simulated arm: the 7-DOF arm of the cell (the Franka Panda model
//! of [`crate::kinematics`]) mounted at a base pose in the cell frame follows the TCP pose
//! of the position controller by numerical inverse kinematics, and the "real" arm of
//! [`crate::estimate::truth`] turns joint motion and contact wrench into the motor torques
//! a controller would log (thesis 10.2, eq. 10.1).
//!
//! Inverse kinematics: damped least squares on the geometric Jacobian, seeded from the
//! previous joint angles, with a step in the Jacobian's null space towards the joint-limit
//! mid configuration once per cycle (the elbow of a 7-DOF arm is otherwise free to drift).
//! Iterations are bounded; a pose that cannot be reached within the joint limits is an
//! [`IkFailure`], never a panic. Joint speeds and accelerations are backward differences
//! of the angles, as the thesis controller computed them (11.4.1, step 2).

use nalgebra::{Isometry3, Matrix6, Rotation3, Translation3, UnitQuaternion, Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::controller::{pose_to_iso, Pose};
use crate::estimate::truth::{JointState, TruthModel};
use crate::estimate::JointSample;
use crate::kinematics::{ArmModel, Chain, Jacobian, JointVector, Pose as ArmPose, Wrench as ArmWrench, DOF};

/// Position tolerance of the IK solution, m (0.1 um: finite differences of the angles
/// must not see the solver's residual).
pub const IK_POSITION_TOLERANCE: f64 = 1e-7;
/// Orientation tolerance of the IK solution, rad.
pub const IK_ROTATION_TOLERANCE: f64 = 1e-7;
/// Newton iterations per control cycle.
pub const IK_ITERATIONS_PER_CYCLE: usize = 30;
/// Newton iterations of the first solve from the seed configuration.
pub const IK_ITERATIONS_INITIAL: usize = 500;
/// Gain of the null-space pull towards the mid configuration, per metre of TCP travel
/// (a radian of reorientation counts as 0.1 m). The pull acts only while the TCP moves,
/// so an arm at rest stays at rest, as a real controller holds its arm angle.
pub const NULL_SPACE_GAIN: f64 = 5.0;
/// Damping of the least-squares step, squared (m^2).
const DAMPING: f64 = 1e-6;
/// TCP travel per cycle (m, with 0.1 m per rad of rotation) below which the arm counts as
/// resting: ten times the solver's tolerance.
const REST_TRAVEL: f64 = 1e-6;
/// Largest task-space step of one iteration (m, rad): keeps the first solve from far away
/// inside the region where the linearization holds.
const MAX_STEP: f64 = 0.05;

/// The joint model of one arm, as configured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointModelConfig {
    /// Mechanical unit the model belongs to.
    pub unit: String,
    /// Kinematics, dynamics and limits of the arm.
    pub model: ArmModel,
    /// Pose of the arm's base in the cell frame: x y z (mm), rx ry rz (deg, Z-Y-X Euler).
    pub base: Pose,
    /// Identity of the simulated "real" arm (its mass and friction perturbations): the
    /// same arm for every run, whatever the run's noise seed.
    pub arm_seed: u64,
    /// A calibration mass at the TCP (kg): its weight loads the motors (thesis 10.3.3,
    /// eq. 10.15) but is no contact, so contact models and the F/T sensor do not see it.
    #[serde(default)]
    pub payload: f64,
}

/// Why a pose cannot be followed.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum IkFailure {
    /// The pose is out of the arm's reach: the solver's residual stayed this far off (mm).
    OutOfReach {
        /// Remaining position error, mm.
        residual_mm: f64,
        /// Remaining orientation error, deg.
        residual_deg: f64,
    },
    /// The solution would need joint `joint` (1-based) beyond its limit.
    JointLimit {
        /// The joint.
        joint: usize,
    },
    /// The pose or an angle is not a finite number.
    NotFinite,
}

impl std::fmt::Display for IkFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            IkFailure::OutOfReach { residual_mm, residual_deg } => {
                write!(f, "out of reach ({residual_mm:.2} mm, {residual_deg:.2} deg off after the solver's iterations)")
            }
            IkFailure::JointLimit { joint } => write!(f, "joint {joint} would have to go beyond its limit"),
            IkFailure::NotFinite => write!(f, "the pose is not finite"),
        }
    }
}

/// The rotation vector (axis times angle, rad) that turns `a` into `b`, base coordinates.
/// Computed through the quaternion with `atan2`: an `acos` of the matrix trace turns NaN
/// when rounding puts the trace a hair above 3.
fn rotation_error(a: &Rotation3<f64>, b: &Rotation3<f64>) -> Vector3<f64> {
    let q = UnitQuaternion::from_rotation_matrix(&(b * a.inverse()));
    let (mut v, mut w) = (q.imag(), q.w);
    if w < 0.0 {
        v = -v;
        w = -w;
    }
    let n = v.norm();
    if n < 1e-12 {
        return v * 2.0;
    }
    v * (2.0 * n.atan2(w) / n)
}

/// A joint configuration reaching `target` (arm base frame, m), found by damped least
/// squares from `seed`. Joint angles are kept inside the limits.
pub fn solve(chain: &Chain, model: &ArmModel, target: &ArmPose, seed: &JointVector, max_iterations: usize) -> Result<JointVector, IkFailure> {
    let mut kin = Kinematics::at(chain, seed);
    solve_from(chain, model, target, seed, &mut kin, true, max_iterations)
}

/// Seeds tried for the start pose after the Panda's "ready" configuration, when that one
/// does not converge (another arm's joints have other zero positions and limits).
const START_SEEDS: usize = 64;

/// The first solve of a run: from the Panda's "ready" configuration (the Panda always
/// starts there), else from the joint-limit midpoints, else from [`START_SEEDS`]
/// configurations spread over the limits (a fixed sequence, so every run of an arm starts
/// alike): the first that reaches the pose. Which one matters little: the caller then
/// settles the elbow in the null space, away from the limits.
fn start_configuration(chain: &Chain, model: &ArmModel, target: &ArmPose) -> Result<JointVector, IkFailure> {
    let first = solve(chain, model, target, &crate::estimate::report::ready_pose(), IK_ITERATIONS_INITIAL);
    let Err(failure) = first else { return first };
    let mut rng = <rand_pcg::Pcg64 as rand::SeedableRng>::seed_from_u64(0x5eed);
    for k in 0..=START_SEEDS {
        let seed = if k == 0 {
            model.mid_configuration()
        } else {
            JointVector::from_fn(|i, _| {
                let [lo, hi] = model.limits[i];
                lo + (hi - lo) * (0.1 + 0.8 * rand::RngExt::random::<f64>(&mut rng))
            })
        };
        if let Ok(q) = solve(chain, model, target, &seed, IK_ITERATIONS_INITIAL) {
            return Ok(q);
        }
    }
    Err(failure)
}

/// Largest change of every DH angle (rad) since the last evaluation for which
/// [`Kinematics::update`] carries the sines and cosines over by the angle-sum formula
/// instead of evaluating them afresh.
const CARRY_ANGLE: f64 = 1.0 / 64.0;
/// Carried evaluations between two fresh ones, so that the rounding of the angle-sum
/// formula (an ulp or two each time) cannot accumulate.
const CARRY_EVALUATIONS: u32 = 16;

/// `sin` and `cos` of `a + d` from `(sin a, cos a)`, for `|d| <= CARRY_ANGLE`: `sin d`
/// and `cos d - 1` by their Taylor series, whose first omitted terms are below 1e-21 there,
/// so the result is as accurate as a fresh `sin_cos` to an ulp or two.
#[inline]
fn sin_cos_carried((s0, c0): (f64, f64), d: f64) -> (f64, f64) {
    let d2 = d * d;
    let sd = d * (1.0 - d2 * (1.0 / 6.0) * (1.0 - d2 * (1.0 / 20.0) * (1.0 - d2 * (1.0 / 42.0))));
    let cm1 = -0.5 * d2 * (1.0 - d2 * (1.0 / 12.0) * (1.0 - d2 * (1.0 / 30.0) * (1.0 - d2 * (1.0 / 56.0))));
    (s0 + (s0 * cm1 + c0 * sd), c0 + (c0 * cm1 - s0 * sd))
}

/// Joint frames, TCP pose and TCP Jacobian at one configuration: what the solver, the
/// real arm's torques and the estimator all need at the solution.
#[derive(Debug, Clone, Copy)]
struct Kinematics {
    frames: [ArmPose; DOF],
    pose: ArmPose,
    jacobian: Jacobian,
    /// The DH angles of this evaluation with their `(sin, cos)`, which the next one
    /// starts from when it is close.
    angles: [f64; DOF],
    sin_cos: [(f64, f64); DOF],
    /// Evaluations since the last fresh `sin_cos`.
    carried: u32,
}

impl Kinematics {
    /// The same values as [`Chain::forward_and_jacobian`], with the frames kept.
    fn at(chain: &Chain, q: &JointVector) -> Kinematics {
        let angles: [f64; DOF] = std::array::from_fn(|i| chain.joint_angle(q, i));
        let sin_cos = angles.map(f64::sin_cos);
        let mut frames = [ArmPose::identity(); DOF];
        chain.frames_from_sin_cos(&sin_cos, q, &mut frames);
        let pose = chain.tcp_pose(&frames);
        let jacobian = chain.jacobian_at(&frames, &pose.translation.vector, DOF);
        Kinematics { frames, pose, jacobian, angles, sin_cos, carried: 0 }
    }

    /// The kinematics at `q`, in place (no copies of the frames and the Jacobian). The
    /// joint motion of one control cycle or one Newton step is small, so the sines and
    /// cosines mostly follow from the last evaluation's (see [`sin_cos_carried`]).
    fn update(&mut self, chain: &Chain, q: &JointVector) {
        let angles: [f64; DOF] = std::array::from_fn(|i| chain.joint_angle(q, i));
        let carry = self.carried < CARRY_EVALUATIONS && (0..DOF).all(|i| (angles[i] - self.angles[i]).abs() <= CARRY_ANGLE);
        for i in 0..DOF {
            self.sin_cos[i] = if carry { sin_cos_carried(self.sin_cos[i], angles[i] - self.angles[i]) } else { angles[i].sin_cos() };
        }
        self.angles = angles;
        self.carried = if carry { self.carried + 1 } else { 0 };
        chain.frames_from_sin_cos(&self.sin_cos, q, &mut self.frames);
        self.pose = chain.tcp_pose(&self.frames);
        chain.jacobian_at_into(&self.frames, &self.pose.translation.vector, DOF, &mut self.jacobian);
    }
}

/// [`solve`] working in `kin`, which holds the kinematics of `seed` already when `known`
/// (a resting arm then costs no forward kinematics at all), and on success holds those of
/// the solution, which the next cycle starts from.
fn solve_from(chain: &Chain, model: &ArmModel, target: &ArmPose, seed: &JointVector, kin: &mut Kinematics, known: bool, max_iterations: usize) -> Result<JointVector, IkFailure> {
    if !(target.translation.vector.iter().all(|v| v.is_finite()) && target.rotation.matrix().iter().all(|v| v.is_finite())) {
        return Err(IkFailure::NotFinite);
    }
    let mut q = *seed;
    let mut fresh = known;
    for _ in 0..max_iterations.max(1) {
        if !fresh {
            kin.update(chain, &q);
        }
        fresh = false;
        let ep = target.translation.vector - kin.pose.translation.vector;
        let er = rotation_error(&kin.pose.rotation, &target.rotation);
        let err = Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z);
        if ep.norm() < IK_POSITION_TOLERANCE && er.norm() < IK_ROTATION_TOLERANCE {
            return Ok(q);
        }
        let n = err.norm();
        let e = if n > MAX_STEP { err * (MAX_STEP / n) } else { err };
        let Some(dq) = dls_step(&kin.jacobian, &e) else { break };
        q += dq;
        clamp_to_limits(&mut q, model);
        if !q.iter().all(|v| v.is_finite()) {
            return Err(IkFailure::NotFinite);
        }
    }
    // Not converged: a joint pinned at its limit is the likely reason; otherwise the pose
    // is out of reach.
    kin.update(chain, &q);
    let ep = (target.translation.vector - kin.pose.translation.vector).norm();
    let er = rotation_error(&kin.pose.rotation, &target.rotation).norm();
    if ep < 10.0 * IK_POSITION_TOLERANCE && er < 10.0 * IK_ROTATION_TOLERANCE {
        return Ok(q);
    }
    // Far off, the arm is simply too short (stretched joints end up at limits as well).
    let near = ep < 0.05;
    if let Some(joint) = (0..DOF).filter(|_| near).find(|&i| {
        let [lo, hi] = model.limits[i];
        q[i] <= lo + 1e-9 || q[i] >= hi - 1e-9
    }) {
        return Err(IkFailure::JointLimit { joint: joint + 1 });
    }
    Err(IkFailure::OutOfReach { residual_mm: ep * 1e3, residual_deg: er.to_degrees() })
}

/// `J J^T + lambda^2 I`.
fn damped_gram(j: &Jacobian) -> Matrix6<f64> {
    let mut a = crate::kinematics::gram(j);
    for r in 0..6 {
        a[(r, r)] += DAMPING;
    }
    a
}

/// `J^T (J J^T + lambda^2 I)^-1 e`.
fn dls_step(j: &Jacobian, e: &Vector6<f64>) -> Option<JointVector> {
    let a = damped_gram(j);
    let y = a.cholesky()?.solve(e);
    Some(j.transpose() * y)
}

fn clamp_to_limits(q: &mut JointVector, model: &ArmModel) {
    for i in 0..DOF {
        let [lo, hi] = model.limits[i];
        q[i] = q[i].clamp(lo, hi);
    }
}

/// Gradient towards the mid configuration, weighted by each joint's range so that every
/// joint counts by how close it is to its limits.
fn limit_gradient(q: &JointVector, model: &ArmModel) -> JointVector {
    let mid = model.mid_configuration();
    JointVector::from_fn(|i, _| {
        let [lo, hi] = model.limits[i];
        let range = (hi - lo).max(1e-6);
        (mid[i] - q[i]) / (range * range) * 4.0
    })
}

/// Null-space step towards the mid configuration, weighted by each joint's range so
/// that every joint counts by how close it is to its limits.
fn null_space_step(j: &Jacobian, q: &JointVector, model: &ArmModel, amount: f64) -> JointVector {
    let grad = limit_gradient(q, model);
    let a = damped_gram(j);
    let proj = match a.cholesky() {
        Some(c) => grad - j.transpose() * c.solve(&(j * grad)),
        None => return JointVector::zeros(),
    };
    proj * amount
}

/// The null-space step of [`null_space_step`] plus the damped least-squares step of
/// [`dls_step`] towards task error `e`, both at the configuration of Jacobian `j`, with
/// one Cholesky factorization for the two. `None` when `J J^T + lambda^2 I` cannot be
/// factorized (not finite).
fn first_step(j: &Jacobian, q: &JointVector, e: &Vector6<f64>, model: &ArmModel, amount: f64) -> Option<JointVector> {
    let grad = limit_gradient(q, model);
    let a = damped_gram(j);
    let c = a.cholesky()?;
    // Both right-hand sides in one solve (column by column, as two solves would).
    let y = c.solve(&nalgebra::Matrix6x2::from_columns(&[j * grad, *e]));
    let jt = j.transpose();
    let null = (grad - jt * y.column(0)) * amount;
    let step = null + jt * y.column(1);
    step.iter().all(|v| v.is_finite()).then_some(step)
}

/// One simulated arm's joints: angles following the TCP, and the real arm's torques.
#[derive(Debug, Clone)]
pub struct JointArm {
    config: JointModelConfig,
    chain: Chain,
    base: Isometry3<f64>,
    base_inv: Isometry3<f64>,
    truth: TruthModel,
    state: JointState,
    /// Latest measured sample (compensation torques summed).
    sample: JointSample,
    /// Latest logged sample (compensation torques apart), when asked for.
    logged: Option<JointSample>,
    /// Kinematics at `state.q` when `kin_valid`, kept from the last solve so that neither
    /// the next cycle nor the torques and the estimator compute them again.
    kin: Kinematics,
    kin_valid: bool,
    /// What the Newton iterations added to the first (linear) step in the last moving
    /// cycle, and that cycle's TCP travel: the second-order part of the joint motion,
    /// which changes little from one cycle to the next, so that the next cycle's seed
    /// includes it and one check of the solution mostly suffices.
    correction: JointVector,
    last_travel: f64,
    /// The TCP pose (cell frame) the arm was last found resting on, with `state.q`
    /// unchanged since: the same pose again needs neither target nor error.
    resting_at: Option<Isometry3<f64>>,
    /// The payload's wrench (see [`JointArm::payload_wrench`]), constant.
    payload_wrench: ArmWrench,
}

/// The pose (cell frame, mm) of DH frame 0 of `model` mounted with its base frame at
/// `base`: the cell's base pose, then the model's mount ([`ArmModel::mount`]).
pub fn mounted(base: &Pose, model: &ArmModel) -> Isometry3<f64> {
    let at = pose_to_iso(base);
    if model.mount.is_identity() {
        return at;
    }
    let m = model.mount.pose();
    at * Isometry3::from_parts(Translation3::from(m.translation.vector * 1e3), UnitQuaternion::from_rotation_matrix(&m.rotation))
}

impl JointArm {
    /// The joint model of `config` with its arm at TCP pose `tcp` (cell frame, mm), the
    /// torque noise drawn from `noise_seed`. The first solve starts from the arm's "ready"
    /// configuration and then settles the elbow at its null-space optimum, so the run
    /// starts at rest.
    pub fn new(config: JointModelConfig, tcp: &Isometry3<f64>, noise_seed: u64) -> Result<JointArm, IkFailure> {
        let chain = config.model.chain();
        let base = mounted(&config.base, &config.model);
        let truth = TruthModel::new(config.model.clone(), config.arm_seed).with_noise_seed(noise_seed);
        let mut arm = JointArm {
            base,
            base_inv: base.inverse(),
            truth,
            state: JointState::default(),
            sample: JointSample {
                time: 0.0,
                q: JointVector::zeros(),
                dq: JointVector::zeros(),
                tau_mot: JointVector::zeros(),
                tau_ff: JointVector::zeros(),
                tau_grav: JointVector::zeros(),
            },
            logged: None,
            kin: Kinematics::at(&chain, &JointVector::zeros()),
            kin_valid: false,
            correction: JointVector::zeros(),
            last_travel: 0.0,
            resting_at: None,
            payload_wrench: ArmWrench::zeros(),
            chain,
            config,
        };
        arm.payload_wrench = arm.payload_wrench();
        let target = arm.to_arm(tcp);
        let mut q = start_configuration(&arm.chain, &arm.config.model, &target)?;
        // Settle the elbow: null-space steps with re-solves, bounded.
        for _ in 0..400 {
            let j = arm.chain.jacobian(&q);
            let step = null_space_step(&j, &q, &arm.config.model, 0.05);
            if step.norm() < 1e-9 {
                break;
            }
            let moved = q + step;
            q = solve(&arm.chain, &arm.config.model, &target, &moved, IK_ITERATIONS_PER_CYCLE)?;
        }
        arm.state.q = q;
        Ok(arm)
    }

    /// The kinematic chain of the arm model.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The configuration.
    pub fn config(&self) -> &JointModelConfig {
        &self.config
    }

    /// Joint angles, speeds and accelerations of the last cycle.
    pub fn state(&self) -> &JointState {
        &self.state
    }

    /// The last measured sample, with feed-forward and gravity compensation summed in
    /// `tau_ff` (see [`JointArm::measure`]).
    pub fn sample(&self) -> &JointSample {
        &self.sample
    }

    /// A TCP pose in the cell frame (mm) as a pose in the arm base frame (m).
    pub fn to_arm(&self, tcp: &Isometry3<f64>) -> ArmPose {
        let local = self.base_inv * tcp;
        let r = local.rotation.to_rotation_matrix();
        ArmPose::from_parts(Translation3::from(local.translation.vector * 1e-3), r)
    }

    /// The TCP pose of the current angles in the cell frame (mm).
    pub fn tcp(&self) -> Isometry3<f64> {
        let p = self.chain.forward(&self.state.q);
        let local = Isometry3::from_parts(
            Translation3::from(p.translation.vector * 1e3),
            UnitQuaternion::from_rotation_matrix(&p.rotation),
        );
        self.base * local
    }

    /// The TCP pose of joint angles `q` (rad) in the cell frame (mm): the forward
    /// kinematics a controller's CalcRobT computes.
    pub fn tcp_at(&self, q: &crate::kinematics::JointVector) -> Isometry3<f64> {
        let p = self.chain.forward(q);
        let local = Isometry3::from_parts(
            Translation3::from(p.translation.vector * 1e3),
            UnitQuaternion::from_rotation_matrix(&p.rotation),
        );
        self.base * local
    }

    /// A vector of the cell frame in the arm base frame.
    pub fn vector_to_arm(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.base_inv.rotation * v
    }

    /// A vector of the arm base frame in the cell frame.
    pub fn vector_to_cell(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.base.rotation * v
    }

    /// Follows the TCP to `tcp` (cell frame, mm) over one cycle of `dt` s: IK from the
    /// previous angles (after a null-space step in proportion to the TCP travel), then speeds and accelerations by backward
    /// differences. On failure the joints keep their last angles and come to rest.
    pub fn track(&mut self, tcp: &Isometry3<f64>, dt: f64) -> Result<(), IkFailure> {
        if self.kin_valid && self.resting_at.as_ref() == Some(tcp) {
            // Still at rest on the same pose: what the check below found last cycle.
            self.state.ddq = (JointVector::zeros() - self.state.dq) / dt;
            self.state.dq = JointVector::zeros();
            return Ok(());
        }
        self.resting_at = None;
        let target = self.to_arm(tcp);
        let q0 = self.state.q;
        if !self.kin_valid {
            self.kin.update(&self.chain, &q0);
        }
        let ep = target.translation.vector - self.kin.pose.translation.vector;
        let er = rotation_error(&self.kin.pose.rotation, &target.rotation);
        let travel = ep.norm() + 0.1 * er.norm();
        // Within the solver's own precision the TCP has not moved: no null-space step (it is
        // in proportion to the travel anyway), and the kinematics at hand seed the solver.
        // A moving arm takes the null-space step and the first Newton step together, both
        // from the kinematics at hand and one factorization of `J J^T + lambda^2 I`.
        // The seed adds last cycle's correction beyond the linear step, scaled with the
        // square of the travel (it is the second-order part); the solver's convergence
        // test is the same, so the solution is as accurate as without it.
        let (seed, known, linear) = if travel > REST_TRAVEL {
            let err = Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z);
            let n = err.norm();
            let e = if n > MAX_STEP { err * (MAX_STEP / n) } else { err };
            match first_step(&self.kin.jacobian, &q0, &e, &self.config.model, NULL_SPACE_GAIN * travel) {
                Some(step) => {
                    let linear = q0 + step;
                    let ratio = if self.last_travel > 0.0 { (travel / self.last_travel).min(2.0) } else { 0.0 };
                    let mut q = linear + self.correction * (ratio * ratio);
                    clamp_to_limits(&mut q, &self.config.model);
                    (q, false, Some(linear))
                }
                None => (q0, true, None),
            }
        } else if ep.norm() < IK_POSITION_TOLERANCE && er.norm() < IK_ROTATION_TOLERANCE {
            // At rest on the target: what the solver's first check would find.
            self.kin_valid = true;
            self.resting_at = Some(*tcp);
            self.correction = JointVector::zeros();
            self.last_travel = 0.0;
            self.state.ddq = (JointVector::zeros() - self.state.dq) / dt;
            self.state.dq = JointVector::zeros();
            return Ok(());
        } else {
            (q0, true, None)
        };
        let mut solved = solve_from(&self.chain, &self.config.model, &target, &seed, &mut self.kin, known, IK_ITERATIONS_PER_CYCLE);
        // The predicted correction can mislead the solver (after a cycle that pinned joints
        // at their limits, say); a cycle that fails from the prediction gets the seed it
        // would have had without one, so the predictor never turns a solvable cycle into
        // a failure.
        if let (Err(_), Some(linear)) = (&solved, linear) {
            let mut plain = linear;
            clamp_to_limits(&mut plain, &self.config.model);
            if plain != seed {
                solved = solve_from(&self.chain, &self.config.model, &target, &plain, &mut self.kin, false, IK_ITERATIONS_PER_CYCLE);
            }
        }
        self.kin_valid = solved.is_ok();
        match (&solved, linear) {
            (Ok(q), Some(linear)) if q.iter().all(|v| v.is_finite()) => {
                self.correction = q - linear;
                self.last_travel = travel;
            }
            _ => {
                self.correction = JointVector::zeros();
                self.last_travel = 0.0;
            }
        }
        match solved {
            Ok(q) => {
                let dq = (q - q0) / dt;
                self.state.ddq = (dq - self.state.dq) / dt;
                self.state.dq = dq;
                self.state.q = q;
                Ok(())
            }
            Err(e) => {
                self.state.ddq = -self.state.dq / dt;
                self.state.dq = JointVector::zeros();
                Err(e)
            }
        }
    }

    /// The TCP Jacobian (arm base frame) at the current joint angles, when the last solve
    /// left it at hand.
    pub fn jacobian(&self) -> Option<&Jacobian> {
        self.kin_valid.then_some(&self.kin.jacobian)
    }

    /// The wrench of the payload in the estimator's convention (eq. 10.15), arm base frame.
    fn payload_wrench(&self) -> ArmWrench {
        let g = self.vector_to_arm(&Vector3::new(0.0, 0.0, -self.config.payload * crate::estimate::GRAVITY));
        ArmWrench::new(g.x, g.y, g.z, 0.0, 0.0, 0.0)
    }

    /// The external wrench on the arm for a contact wrench the robot applies (cell frame),
    /// in the arm base frame and the estimator's convention: the environment's reaction
    /// (thesis eq. 10.2-10.3: `f` is the wrench acting on the robot), plus the payload.
    pub fn external_wrench(&self, applied: &[f64; 6]) -> ArmWrench {
        let f = self.vector_to_arm(&Vector3::new(-applied[0], -applied[1], -applied[2]));
        let t = self.vector_to_arm(&Vector3::new(-applied[3], -applied[4], -applied[5]));
        ArmWrench::new(f.x, f.y, f.z, t.x, t.y, t.z) + self.payload_wrench
    }

    /// Measures one control cycle at `time`: the real arm's motor torques for the current
    /// joint state and `external` (from [`JointArm::external_wrench`]) with the
    /// controller's feed-forward and gravity compensation. [`JointArm::sample`] then carries
    /// their sum in `tau_ff` (an estimator needs no more, and it costs one RNEA pass fewer,
    /// see [`TruthModel::sample_combined_at`]); with `log`, [`JointArm::logged`] is the same
    /// cycle with the two apart, as the joint log holds them.
    pub fn measure(&mut self, time: f64, external: &ArmWrench, log: bool) {
        if !self.kin_valid {
            self.kin.update(&self.chain, &self.state.q);
            self.kin_valid = true;
        }
        let (combined, split) = self.truth.sample_combined_at(time, &self.state, external, &self.kin.frames, &self.kin.jacobian, log);
        self.sample = combined;
        self.logged = split;
    }

    /// The last logged sample, with feed-forward and gravity compensation apart, when the
    /// last [`JointArm::measure`] asked for one.
    pub fn logged(&self) -> Option<&JointSample> {
        self.logged.as_ref()
    }
}

#[cfg(test)]
mod tests;
