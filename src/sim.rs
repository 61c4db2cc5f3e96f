//! The simulated controller, the built-in [`Controller`]: position-controlled arms stepped
//! together (MultiMove-style), grippers, contact models for insertion (eq. 8.1), snap-fits
//! (eq. 8.2-8.6), fixtures and walls, a seeded F/T sensor behind a [`ForceSource`] hook,
//! link latency and injectable [`Fault`]s. Arms with a joint model ([`joints`]) follow the
//! TCP by inverse kinematics and log the motor torques of a simulated real arm, from which
//! an [`estimated::EstimatedForce`] source estimates the contact forces (thesis ch. 10).
//!
//! Build one from a [`SimConfig`] (the cell's arms and the settings) and a [`Scene`] (where
//! the parts and features are), then drive it through the [`Controller`] trait.

pub mod arm;
pub mod bayonet;
pub mod contact;
pub mod error;
pub mod estimated;
pub mod fault;
pub mod gripper;
pub mod joints;
mod plan_check;
pub mod scene;
pub mod sensor;
pub mod snapfit;
pub mod reach;
pub mod spiral;
pub mod surface;
#[cfg(test)]
mod tests;
pub mod thread;
mod turning;
#[cfg(test)]
mod turning_tests;

use std::collections::VecDeque;

use nalgebra::{Isometry3, Translation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use error::SimError;
pub use estimated::EstimatedForce;
pub use fault::Fault;
pub use joints::{IkFailure, JointArm, JointModelConfig};
pub use scene::Scene;
pub use sensor::{FtSensor, ForceInput, ForceSource};
pub use turning::{heading, BayonetInfo, ThreadInfo};

use crate::controller::{
    self, pose_to_iso, wrench_in_frame, CommandId, Controller, ControllerError, ControllerEvent, MotionOutcome,
    OffsetFrame, Pose, RobotCommand, Sample, UnitId, Wrench,
};
use crate::estimate::{JointLog, JointSample};
use crate::kinematics::Wrench as ArmWrench;
use arm::{Activity, Arm, ArmLimits, ForceMove, LinearMove};
use contact::{slot_axis, spring_damper, AxisContact, AxisGeometry, ContactState, SlotParams, Wall};
use gripper::{Gripper, GripperConfig, GripperStep};
use snapfit::LatchParams;

/// Long explanations of the simulator's codes, for `skillc explain`.
pub const EXPLANATIONS: &[(&str, &str)] = error::EXPLANATIONS;

/// The largest link latency accepted, cycles (40 s at 4 ms).
pub const MAX_LATENCY_CYCLES: u32 = 10_000;

/// The most joint-log samples kept per arm (an hour of simulated time at 4 ms); later
/// cycles are not logged.
pub const MAX_LOG_SAMPLES: usize = 900_000;

/// One arm of the simulated cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmConfig {
    /// Mechanical unit name.
    pub name: String,
    /// Home pose, base frame.
    pub home: Pose,
    /// Pose at the start of the run, base frame.
    pub start: Pose,
    /// Motion limits.
    pub limits: ArmLimits,
    /// Gripper timing.
    pub gripper: GripperConfig,
}

/// Simulator settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// Control cycle, s (default 0.004, the ABB EGM cycle).
    pub cycle: f64,
    /// Link latency each way, cycles (default 0; the thesis measured 10-100 ms).
    pub latency: u32,
    /// Seed of every random number the simulator draws.
    pub seed: u64,
    /// Standard deviation of the F/T force noise, N.
    pub force_noise: f64,
    /// Standard deviation of the F/T torque noise, Nm.
    pub torque_noise: f64,
    /// The arms, in unit order.
    pub arms: Vec<ArmConfig>,
    /// Faults given outside the scene (the command line); scene faults are added to these.
    pub faults: Vec<Fault>,
    /// Joint models of the arms that have one (by unit name).
    #[serde(default)]
    pub joints: Vec<JointModelConfig>,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            cycle: 0.004,
            latency: 0,
            seed: 0,
            force_noise: 0.02,
            torque_noise: 0.002,
            arms: SimConfig::default_arms(),
            faults: Vec::new(),
            joints: Vec::new(),
        }
    }
}

impl SimConfig {
    /// The arms of the built-in cell ([`crate::cell::Cell::default_dual_arm`]).
    pub fn default_arms() -> Vec<ArmConfig> {
        SimConfig::arms_of(&crate::cell::Cell::default_dual_arm())
    }

    /// Simulator arms for a cell: its mechanical units in order, starting at their home
    /// poses, with default limits and grippers.
    pub fn arms_of(cell: &crate::cell::Cell) -> Vec<ArmConfig> {
        cell.arms
            .iter()
            .map(|a| ArmConfig {
                name: a.mec_unit.clone(),
                home: a.home,
                start: a.home,
                limits: ArmLimits::default(),
                gripper: GripperConfig::default(),
            })
            .collect()
    }

    /// Joint models of a cell's arms: every 7-DOF arm with a `base` pose gets its model
    /// (read from its URDF, else the built-in Franka Panda) mounted there. The simulated real arm's identity is its arm
    /// number, so a calibration of the cell holds for every run.
    pub fn joints_of(cell: &crate::cell::Cell) -> Vec<JointModelConfig> {
        cell.arms
            .iter()
            .filter(|a| a.dof as usize == crate::kinematics::DOF)
            .filter_map(|a| {
                Some(JointModelConfig {
                    unit: a.mec_unit.clone(),
                    model: a.joint_model(),
                    base: a.base?,
                    arm_seed: u64::from(a.number),
                    payload: 0.0,
                })
            })
            .collect()
    }

    /// The default settings for a cell's arms.
    pub fn for_cell(cell: &crate::cell::Cell) -> SimConfig {
        SimConfig { arms: SimConfig::arms_of(cell), ..SimConfig::default() }
    }

    /// The latency in cycles closest to `seconds` at this cycle.
    pub fn latency_cycles(&self, seconds: f64) -> u32 {
        let c = (seconds / self.cycle).round();
        if c.is_finite() && c > 0.0 {
            (c as u32).min(MAX_LATENCY_CYCLES)
        } else {
            0
        }
    }

    /// Applies the scene's `[sim]` settings and `[[arm]]` overrides (arms not in the cell
    /// are added).
    pub fn with_scene(mut self, scene: &Scene) -> SimConfig {
        if let Some(c) = scene.sim.cycle {
            self.cycle = c;
        }
        if let Some(l) = scene.sim.latency {
            self.latency = l;
        }
        if let Some(s) = scene.sim.seed {
            self.seed = s;
        }
        if let Some(n) = scene.sim.force_noise {
            self.force_noise = n;
        }
        if let Some(n) = scene.sim.torque_noise {
            self.torque_noise = n;
        }
        for a in &scene.arms {
            let cfg = ArmConfig {
                name: a.name.get_ref().clone(),
                home: a.home,
                start: a.start.unwrap_or(a.home),
                limits: a.limits,
                gripper: a.gripper,
            };
            match self.arms.iter_mut().find(|x| x.name == cfg.name) {
                Some(x) => *x = cfg,
                None => self.arms.push(cfg),
            }
        }
        self
    }

    fn validate(&self) -> Vec<SimError> {
        let mut errs = Vec::new();
        if !(self.cycle.is_finite() && self.cycle > 0.0 && self.cycle <= 1.0) {
            errs.push(SimError::InvalidSetting { what: "cycle", value: self.cycle.to_string(), location: Default::default() });
        }
        if self.latency > MAX_LATENCY_CYCLES {
            errs.push(SimError::InvalidSetting { what: "latency", value: self.latency.to_string(), location: Default::default() });
        }
        for (what, v) in [("force_noise", self.force_noise), ("torque_noise", self.torque_noise)] {
            if !(v.is_finite() && v >= 0.0) {
                errs.push(SimError::InvalidSetting { what, value: v.to_string(), location: Default::default() });
            }
        }
        if self.arms.is_empty() {
            errs.push(SimError::InvalidSetting { what: "arms", value: "none".into(), location: Default::default() });
        }
        for a in &self.arms {
            if a.home.iter().chain(a.start.iter()).any(|v| !v.is_finite()) {
                errs.push(SimError::InvalidSetting { what: "arm pose", value: a.name.clone(), location: Default::default() });
            }
        }
        for (k, j) in self.joints.iter().enumerate() {
            if !self.arms.iter().any(|a| a.name == j.unit) || self.joints[..k].iter().any(|o| o.unit == j.unit) {
                errs.push(SimError::InvalidSetting { what: "joint model arm", value: j.unit.clone(), location: Default::default() });
            }
            if j.base.iter().any(|v| !v.is_finite()) {
                errs.push(SimError::InvalidSetting { what: "arm base", value: j.unit.clone(), location: Default::default() });
            }
            if !(j.payload.is_finite() && j.payload >= 0.0) {
                errs.push(SimError::InvalidSetting { what: "payload", value: j.payload.to_string(), location: Default::default() });
            }
            if let Some(e) = j.model.validate().first() {
                errs.push(SimError::InvalidSetting { what: "arm model", value: format!("{}: {e}", j.unit), location: Default::default() });
            }
        }
        errs
    }
}

/// A part at run time.
#[derive(Debug, Clone, PartialEq)]
struct PartRt {
    name: String,
    size: [f64; 3],
    /// Bottom centre: base frame, or relative to the parent part's bottom centre.
    pos: Vector3<f64>,
    parent: Option<usize>,
    grasp: Vector3<f64>,
    /// Tilt in the gripper about x and y, degrees (scene + faults).
    tilt: [f64; 2],
    held_by: Option<usize>,
    /// Bottom centre minus TCP while held.
    hold_offset: Vector3<f64>,
    present: bool,
    jam: Option<Jam>,
    /// The surface hole (slot index) the part has dropped into, while its bottom is below
    /// the mouth.
    in_hole: Option<usize>,
    /// TCP heading (degrees about base z) when the part was grasped: the part's own
    /// orientation is the TCP's heading minus this.
    hold_heading: f64,
}

/// The fields of a held part the contact models read.
#[derive(Debug, Clone, Copy)]
struct HeldPart {
    hold_offset: Vector3<f64>,
    size: [f64; 3],
    tilt: [f64; 2],
    jam: Option<Jam>,
    in_hole: Option<usize>,
}

/// A part stuck in a slot.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Jam {
    slot: usize,
    depth: f64,
    axial: f64,
    lateral: [f64; 2],
}

/// A feature placed in the world or on a part.
#[derive(Debug, Clone, PartialEq)]
struct Placed {
    name: String,
    pos: Vector3<f64>,
    parent: Option<usize>,
}

#[derive(Debug, Clone, PartialEq)]
struct FixtureRt {
    at: Placed,
    /// Part indices the surface carries; empty for any.
    carries: Vec<usize>,
    radius: f64,
    stiffness: f64,
    damping: f64,
}

#[derive(Debug, Clone, PartialEq)]
struct SlotRt {
    at: Placed,
    opening: [f64; 2],
    params: SlotParams,
    /// For the hole of a surface: its diameter and chamfer (mm). A peg enters only once its
    /// axis is captured ([`surface::captured`]); beside it the surface carries the peg.
    capture: Option<(f64, f64)>,
}

/// A plane surface with holes at run time; its holes are slots `holes`.
#[derive(Debug, Clone, PartialEq)]
struct SurfaceRt {
    at: Placed,
    size: [f64; 2],
    params: surface::SurfaceParams,
    holes: std::ops::Range<usize>,
}

#[derive(Debug, Clone, PartialEq)]
struct LatchRt {
    at: Placed,
    radius: f64,
    params: LatchParams,
    seat: f64,
    seat_stiffness: f64,
    snapped: bool,
}

/// What the contact models found for one arm in the last step (for traces and tests).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactInfo {
    /// Insertion contact state of the held part (None outside slots).
    pub slot_state: ContactState,
    /// The slot the held part is in (index in scene order, see [`Simulator::slot_name`]).
    pub slot: Option<usize>,
    /// Depth of the held part's bottom below the slot mouth, mm.
    pub depth: f64,
    /// True when the part or the pusher touches a bottom, fixture surface or seat.
    pub ground: bool,
    /// The latch being pushed (index in scene order, see [`Simulator::latch_name`]) and its
    /// travel, mm.
    pub latch: Option<(usize, f64)>,
    /// The true contact wrench, base frame (before the sensor).
    pub wrench: Wrench,
}

impl Default for ContactInfo {
    fn default() -> Self {
        ContactInfo { slot_state: ContactState::None, slot: None, depth: 0.0, ground: false, latch: None, wrench: [0.0; 6] }
    }
}

/// Something travelling over the link.
#[derive(Debug, Clone, PartialEq)]
enum Packet {
    Sample(Sample),
    Event(ControllerEvent),
}

/// Per-arm run-time state besides the arm itself.
struct ArmRt {
    arm: Arm,
    gripper: Gripper,
    source: Box<dyn ForceSource>,
    contact: ContactInfo,
    /// Last sensor reading (task frame) that was valid, for dropouts.
    last_wrench: Wrench,
    /// Last measured force in the task frame, for force control.
    measured: [f64; 6],
    /// The joint model, when the arm has one.
    joints: Option<JointArm>,
    /// Joint log (sample and true external wrench per cycle), when recording.
    log: Option<Vec<(JointSample, ArmWrench)>>,
    /// The last task-frame pose with the TCP and task frame it was computed for: an arm at
    /// rest needs no new Euler angles.
    pose_cache: Option<(Isometry3<f64>, Isometry3<f64>, Pose)>,
}

impl ArmRt {
    /// [`Arm::task_pose`], from the cache while neither the TCP nor the task frame moved.
    fn task_pose(&mut self) -> Pose {
        match self.pose_cache {
            // rz is unwrapped against the arm's count of turns, which the cache does not see.
            Some((tcp, frame, mut pose)) if tcp == self.arm.tcp && frame == self.arm.task_frame => {
                pose[5] = arm::unwrap_near(pose[5], self.arm.rz);
                pose
            }
            _ => {
                let pose = self.arm.task_pose();
                self.pose_cache = Some((self.arm.tcp, self.arm.task_frame, pose));
                pose
            }
        }
    }
}

/// The simulated controller.
pub struct Simulator {
    config: SimConfig,
    units: Vec<String>,
    arms: Vec<ArmRt>,
    parts: Vec<PartRt>,
    fixtures: Vec<FixtureRt>,
    slots: Vec<SlotRt>,
    latches: Vec<LatchRt>,
    walls: Vec<Wall>,
    surfaces: Vec<SurfaceRt>,
    /// Threads, bayonets and rotational stops (`turning.rs`).
    turning: turning::Turning,
    faults: Vec<Fault>,
    cycle: u64,
    /// Tares asked for so far (all arms).
    tares: u64,
    next_command: u64,
    /// Commands waiting for the downlink: (step at which they apply, unit, id, command).
    downlink: VecDeque<(u64, usize, CommandId, RobotCommand)>,
    /// Samples and events waiting for the uplink: (step at which they arrive, packet).
    uplink: VecDeque<(u64, Packet)>,
    last_delivery: u64,
    latest: Vec<Option<Sample>>,
    events: VecDeque<ControllerEvent>,
    fault_rng: ChaCha8Rng,
}

impl std::fmt::Debug for Simulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulator").field("units", &self.units).field("time", &self.time()).finish_non_exhaustive()
    }
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::new(a[0], a[1], a[2])
}

impl Simulator {
    /// Builds a simulator for `scene` with `config` (whose faults are joined by the scene's).
    /// Returns every problem found in either.
    pub fn new(config: SimConfig, scene: &Scene) -> Result<Simulator, Vec<SimError>> {
        let mut errs = config.validate();
        errs.extend(scene.validate());
        let part_index = |n: &str| scene.parts.iter().position(|p| p.name.get_ref() == n);
        let fixture_index = |n: &str| scene.fixtures.iter().position(|p| p.name.get_ref() == n);
        let latch_names: Vec<&str> = scene.latches.iter().map(|l| l.name.get_ref().as_str()).collect();
        let part_names: Vec<&str> = scene.parts.iter().map(|l| l.name.get_ref().as_str()).collect();
        let units: Vec<String> = config.arms.iter().map(|a| a.name.clone()).collect();
        let mut faults = config.faults.clone();
        faults.extend(scene.faults.iter().map(|f| f.get_ref().clone()));
        for f in &config.faults {
            let bad = |reason: String| SimError::InvalidFault { spec: f.kind().to_string(), reason, location: Default::default() };
            match f {
                Fault::TiltedPart { part, .. } | Fault::MissingPart { part } if part_index(part).is_none() => {
                    errs.push(bad(format!("no part `{part}`{}", scene::did_you_mean_or_list(part, &part_names))));
                }
                Fault::StiffLatch { latch, .. } if !latch_names.contains(&latch.as_str()) => {
                    errs.push(bad(format!("no latch `{latch}`{}", scene::did_you_mean_or_list(latch, &latch_names))));
                }
                Fault::HoleOffset { hole, .. } if scene.hole(hole).is_none() => {
                    errs.push(bad(format!("no hole `{hole}`{}", scene::did_you_mean_or_list(hole, &scene.hole_names()))));
                }
                _ => {}
            }
        }
        errs.extend(turning::Turning::fault_errors(scene, &config.faults));
        for f in &faults {
            if let Fault::NoiseSpikes { unit: Some(u), .. } | Fault::SensorDropout { unit: Some(u), .. } = f {
                if !units.contains(u) {
                    let names: Vec<&str> = units.iter().map(String::as_str).collect();
                    errs.push(SimError::InvalidFault {
                        spec: f.kind().to_string(),
                        reason: format!("no arm `{u}`{}", scene::did_you_mean_or_list(u, &names)),
                        location: Default::default(),
                    });
                }
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }

        let mut parts: Vec<PartRt> = scene
            .parts
            .iter()
            .map(|p| PartRt {
                name: p.name.get_ref().clone(),
                size: p.size,
                pos: v3(p.position),
                parent: None,
                grasp: p.grasp.map(v3).unwrap_or(Vector3::new(0.0, 0.0, p.size[2])),
                tilt: p.tilt,
                held_by: None,
                hold_offset: Vector3::zeros(),
                present: true,
                jam: None,
                in_hole: None,
                hold_heading: 0.0,
            })
            .collect();
        let placed = |name: &toml::Spanned<String>, pos: [f64; 3], on: &Option<toml::Spanned<String>>| Placed {
            name: name.get_ref().clone(),
            pos: v3(pos),
            parent: on.as_ref().and_then(|o| part_index(o.get_ref())),
        };
        let fixtures: Vec<FixtureRt> = scene
            .fixtures
            .iter()
            .map(|f| FixtureRt {
                at: placed(&f.name, f.position, &f.on),
                carries: f.parts.iter().filter_map(|p| part_index(p.get_ref())).collect(),
                radius: f.radius,
                stiffness: f.stiffness,
                damping: f.damping,
            })
            .collect();
        // A part on a fixture sits on its surface (and rides with the fixture's part).
        for (i, p) in scene.parts.iter().enumerate() {
            if let Some(fi) = p.on.as_ref().and_then(|o| fixture_index(o.get_ref())) {
                if let (Some(fx), Some(part)) = (fixtures.get(fi), parts.get_mut(i)) {
                    part.pos += fx.at.pos;
                    part.parent = fx.at.parent;
                }
            }
        }
        let slots = scene
            .slots
            .iter()
            .map(|s| SlotRt {
                at: placed(&s.name, s.position, &s.on),
                opening: s.opening,
                params: SlotParams {
                    depth: s.depth,
                    mu: s.friction,
                    wall_stiffness: s.wall_stiffness,
                    grasp_stiffness: s.grasp_stiffness,
                    ground_stiffness: s.ground_stiffness,
                    jam_stiffness: s.jam_stiffness,
                    damping: s.damping,
                    push_limit: s.push_limit,
                },
                capture: None,
            })
            .collect::<Vec<_>>();
        let (slots, surfaces) = surface_slots(scene, slots, &part_index);
        let mut latches: Vec<LatchRt> = scene
            .latches
            .iter()
            .map(|l| {
                let params = l.params();
                LatchRt {
                    at: placed(&l.name, l.position, &l.on),
                    radius: l.radius,
                    params,
                    seat: l.seat.unwrap_or(params.travel() + 0.5),
                    seat_stiffness: l.seat_stiffness,
                    snapped: false,
                }
            })
            .collect();
        let turning = turning::Turning::new(scene, &faults, &part_index, &placed);
        let walls = scene
            .walls
            .iter()
            .map(|w| {
                let n = v3(w.normal).normalize();
                Wall { point: w.point, normal: [n.x, n.y, n.z], stiffness: w.stiffness, damping: w.damping }
            })
            .collect();
        let mut slots = slots;
        for f in &faults {
            match f {
                Fault::HoleOffset { hole, offset } => {
                    if let Some(s) = slots.iter_mut().find(|s| s.capture.is_some() && &s.at.name == hole) {
                        s.at.pos.x += offset[0];
                        s.at.pos.y += offset[1];
                    }
                }
                Fault::TiltedPart { part, tilt } => {
                    if let Some(p) = parts.iter_mut().find(|p| &p.name == part) {
                        p.tilt[0] += tilt[0];
                        p.tilt[1] += tilt[1];
                    }
                }
                Fault::MissingPart { part } => {
                    if let Some(p) = parts.iter_mut().find(|p| &p.name == part) {
                        p.present = false;
                    }
                }
                Fault::StiffLatch { latch, factor } => {
                    if let Some(l) = latches.iter_mut().find(|l| &l.at.name == latch) {
                        l.params.e *= factor;
                    }
                }
                _ => {}
            }
        }
        let mut joint_arms = Vec::with_capacity(config.arms.len());
        for (i, a) in config.arms.iter().enumerate() {
            let Some(jc) = config.joints.iter().find(|j| j.unit == a.name) else {
                joint_arms.push(None);
                continue;
            };
            let noise_seed = config.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(i as u64 + 1);
            match JointArm::new(jc.clone(), &pose_to_iso(&a.start), noise_seed) {
                Ok(j) => joint_arms.push(Some(j)),
                Err(reason) => errs.push(SimError::Unreachable {
                    arm: a.name.clone(),
                    pose: format_pose(&a.start),
                    reason: reason.to_string(),
                    location: Default::default(),
                }),
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        let arms = config
            .arms
            .iter()
            .zip(joint_arms)
            .enumerate()
            .map(|(i, (a, joints))| ArmRt {
                arm: Arm {
                    name: a.name.clone(),
                    tcp: pose_to_iso(&a.start),
                    velocity: Vector3::zeros(),
                    home: pose_to_iso(&a.home),
                    task_frame: Isometry3::identity(),
                    limits: a.limits,
                    activity: Activity::Hold,
                    command: None,
                    rz: a.start[5],
                },
                gripper: Gripper::new(a.gripper),
                source: Box::new(FtSensor::new(
                    config.seed.wrapping_add(i as u64 + 1),
                    config.force_noise,
                    config.torque_noise,
                )),
                contact: ContactInfo::default(),
                last_wrench: [0.0; 6],
                measured: [0.0; 6],
                joints,
                log: None,
                pose_cache: None,
            })
            .collect::<Vec<_>>();
        let n = arms.len();
        let mut sim = Simulator {
            fault_rng: ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed_fa17),
            config,
            units,
            arms,
            parts,
            fixtures,
            slots,
            latches,
            walls,
            surfaces,
            turning,
            faults,
            cycle: 0,
            tares: 0,
            next_command: 1,
            downlink: VecDeque::new(),
            uplink: VecDeque::new(),
            last_delivery: 0,
            latest: vec![None; n],
            events: VecDeque::new(),
        };
        // Samples exist from time zero, so the interpreter can read the start state.
        for i in 0..n {
            let s = sim.make_sample(i, [0.0; 6], true);
            sim.latest[i] = Some(s);
        }
        Ok(sim)
    }

    /// Replaces the force source of an arm (e.g. an estimator from motor torques). A
    /// source that reads joint samples needs an arm with a joint model.
    pub fn set_force_source(&mut self, unit: UnitId, source: Box<dyn ForceSource>) -> Result<(), SimError> {
        let name = self.units.get(unit.0).cloned().unwrap_or_else(|| format!("#{}", unit.0));
        let a = self.arms.get_mut(unit.0).ok_or(SimError::NoJointModel { arm: name.clone(), location: Default::default() })?;
        if source.needs_joints() && a.joints.is_none() {
            return Err(SimError::NoJointModel { arm: name, location: Default::default() });
        }
        a.source = source;
        Ok(())
    }

    /// Tares the interpreter asked for so far, all arms together.
    pub fn tares(&self) -> u64 {
        self.tares
    }

    /// The joint model of an arm, when it has one.
    pub fn joint_arm(&self, unit: UnitId) -> Option<&JointArm> {
        self.arms.get(unit.0).and_then(|a| a.joints.as_ref())
    }

    /// Starts recording the joint log of every arm with a joint model (from the next
    /// cycle; at most [`MAX_LOG_SAMPLES`] per arm).
    pub fn record_joints(&mut self) {
        for a in &mut self.arms {
            if a.joints.is_some() && a.log.is_none() {
                a.log = Some(Vec::new());
            }
        }
    }

    /// The joint log of an arm recorded since [`Simulator::record_joints`]: the samples
    /// and the true external wrench on the arm per cycle (arm base frame, the estimator's
    /// convention), in the format `skillc calibrate` reads.
    pub fn joint_log(&self, unit: UnitId) -> Option<JointLog> {
        let log = self.arms.get(unit.0)?.log.as_ref()?;
        Some(JointLog {
            samples: log.iter().map(|(s, _)| *s).collect(),
            wrench: Some(log.iter().map(|(_, w)| *w).collect()),
            ..JointLog::default()
        })
    }

    /// The settings the simulator runs with.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// The faults in effect (command line and scene).
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Number of completed steps.
    pub fn cycles(&self) -> u64 {
        self.cycle
    }

    /// What the contact models found for an arm in the last step.
    pub fn contact(&self, unit: UnitId) -> Option<&ContactInfo> {
        self.arms.get(unit.0).map(|a| &a.contact)
    }

    /// The true TCP pose of an arm in its task frame (not delayed by the link).
    pub fn tcp_pose(&self, unit: UnitId) -> Option<Pose> {
        self.arms.get(unit.0).map(|a| a.arm.task_pose())
    }

    /// The part an arm holds.
    pub fn held_part(&self, unit: UnitId) -> Option<&str> {
        let a = self.arms.get(unit.0)?;
        a.gripper.holding.and_then(|i| self.parts.get(i)).map(|p| p.name.as_str())
    }

    /// The bottom centre of a part in the base frame (None for unknown or missing parts).
    pub fn part_position(&self, name: &str) -> Option<[f64; 3]> {
        let i = self.parts.iter().position(|p| p.name == name)?;
        if !self.parts.get(i)?.present {
            return None;
        }
        let p = self.part_world(i);
        Some([p.x, p.y, p.z])
    }

    /// The name of slot `i` (scene order).
    pub fn slot_name(&self, i: usize) -> Option<&str> {
        self.slots.get(i).map(|s| s.at.name.as_str())
    }

    /// The name of latch `i` (scene order).
    pub fn latch_name(&self, i: usize) -> Option<&str> {
        self.latches.get(i).map(|l| l.at.name.as_str())
    }

    /// True when the part is jammed in a slot.
    pub fn part_jammed(&self, name: &str) -> bool {
        self.parts.iter().any(|p| p.name == name && p.jam.is_some())
    }

    /// True when the latch has snapped.
    pub fn latch_snapped(&self, name: &str) -> Option<bool> {
        self.latches.iter().find(|l| l.at.name == name).map(|l| l.snapped)
    }

    /// Effective link latency now, cycles.
    fn latency_now(&self) -> u64 {
        let t = self.time();
        let extra: u64 = self
            .faults
            .iter()
            .map(|f| match f {
                Fault::Latency { cycles, from } if t + 1e-12 >= *from => u64::from(*cycles),
                _ => 0,
            })
            .sum();
        u64::from(self.config.latency) + extra
    }

    /// World bottom centre of part `i`, following the parent chain (bounded by the number
    /// of parts, so a malformed chain cannot loop).
    fn part_world(&self, i: usize) -> Vector3<f64> {
        let mut pos = Vector3::zeros();
        let mut cur = Some(i);
        for _ in 0..=self.parts.len() {
            let Some(c) = cur else { break };
            let Some(p) = self.parts.get(c) else { break };
            if let Some(arm) = p.held_by.and_then(|a| self.arms.get(a)) {
                return pos + arm.arm.tcp.translation.vector + p.hold_offset;
            }
            pos += p.pos;
            cur = p.parent;
        }
        pos
    }

    fn placed_world(&self, at: &Placed) -> Vector3<f64> {
        match at.parent {
            Some(p) => self.part_world(p) + at.pos,
            None => at.pos,
        }
    }

    /// True when the feature's part exists and is not held (features on a held part, or on
    /// a missing one, take no contacts).
    fn placed_active(&self, at: &Placed) -> bool {
        match at.parent.and_then(|p| self.parts.get(p)) {
            Some(p) => p.present && p.held_by.is_none() && !self.ancestor_held(at.parent),
            None => true,
        }
    }

    /// True when fixture `f` can carry part `p`: active, not on `p` or a part riding on it,
    /// and `p` is one of the parts it takes.
    fn fixture_takes(&self, f: &FixtureRt, p: usize) -> bool {
        self.placed_active(&f.at)
            && f.at.parent != Some(p)
            && !self.is_ancestor(p, f.at.parent)
            && (f.carries.is_empty() || f.carries.contains(&p))
    }

    fn ancestor_held(&self, start: Option<usize>) -> bool {
        let mut cur = start;
        for _ in 0..=self.parts.len() {
            let Some(p) = cur.and_then(|c| self.parts.get(c)) else { return false };
            if p.held_by.is_some() {
                return true;
            }
            cur = p.parent;
        }
        false
    }

    fn is_ancestor(&self, ancestor: usize, of: Option<usize>) -> bool {
        let mut cur = of;
        for _ in 0..=self.parts.len() {
            match cur {
                Some(c) if c == ancestor => return true,
                Some(c) => cur = self.parts.get(c).and_then(|p| p.parent),
                None => return false,
            }
        }
        false
    }

    fn validate_command(cmd: &RobotCommand) -> Result<(), ControllerError> {
        let bad = |what: &str, v: f64| ControllerError::InvalidCommand {
            command: format!("{cmd:?}").split([' ', '{']).next().unwrap_or("").to_string(),
            what: what.to_string(),
            value: v.to_string(),
            location: Default::default(),
        };
        let speed_ok = |s: f64| s.is_finite() && s > 0.0;
        let all_finite = |v: &[f64]| v.iter().copied().find(|x| !x.is_finite());
        match cmd {
            RobotCommand::Idle | RobotCommand::OpenGripper | RobotCommand::CloseGripper => Ok(()),
            RobotCommand::Home { speed } => {
                if speed_ok(*speed) { Ok(()) } else { Err(bad("speed", *speed)) }
            }
            RobotCommand::MoveLinear { target: p, speed }
            | RobotCommand::MoveOffset { offset: p, speed, .. } => {
                if let Some(x) = all_finite(p) {
                    return Err(bad("pose", x));
                }
                if speed_ok(*speed) { Ok(()) } else { Err(bad("speed", *speed)) }
            }
            RobotCommand::MoveUntilContact { offset, speed, force_limit, retract, .. } => {
                if let Some(x) = all_finite(offset) {
                    return Err(bad("offset", x));
                }
                if !speed_ok(*speed) {
                    return Err(bad("speed", *speed));
                }
                if !speed_ok(*force_limit) {
                    return Err(bad("force limit", *force_limit));
                }
                if !(retract.is_finite() && *retract >= 0.0) {
                    return Err(bad("retraction", *retract));
                }
                Ok(())
            }
            RobotCommand::ForceControl { setpoint, speed } => {
                if let Some(x) = all_finite(&setpoint.value) {
                    return Err(bad("setpoint", x));
                }
                if speed_ok(*speed) { Ok(()) } else { Err(bad("speed", *speed)) }
            }
            RobotCommand::Spiral { setpoint, pitch, radius, passes, speed } => {
                if let Some(x) = all_finite(&setpoint.value) {
                    return Err(bad("setpoint", x));
                }
                if !speed_ok(*pitch) {
                    return Err(bad("pitch", *pitch));
                }
                if !(radius.is_finite() && radius >= pitch) {
                    return Err(bad("radius", *radius));
                }
                if *passes == 0 || *passes > crate::program::MAX_SPIRAL_PASSES {
                    return Err(bad("passes", f64::from(*passes)));
                }
                if speed_ok(*speed) { Ok(()) } else { Err(bad("speed", *speed)) }
            }
        }
    }

    fn emit(&mut self, e: ControllerEvent) {
        let at = (self.cycle + self.latency_now()).max(self.last_delivery);
        self.last_delivery = at;
        self.uplink.push_back((at, Packet::Event(e)));
    }

    /// Starts a command on arm `i`.
    fn start(&mut self, i: usize, id: CommandId, cmd: RobotCommand) {
        let time = self.time();
        if cmd.is_tool() {
            let Some(a) = self.arms.get_mut(i) else { return };
            a.gripper.cancel();
            a.gripper.start(matches!(cmd, RobotCommand::CloseGripper), id);
            return;
        }
        let Some(a) = self.arms.get_mut(i) else { return };
        let old = a.arm.command.take();
        let was_moving = !matches!(a.arm.activity, Activity::Hold);
        let tcp = a.arm.tcp;
        let task = a.arm.task_frame;
        let limits = a.arm.limits;
        a.arm.activity = match cmd {
            RobotCommand::Idle => Activity::Hold,
            RobotCommand::Home { speed } => {
                Activity::Linear { motion: LinearMove::new(tcp, a.arm.home, speed, &limits), until_contact: None }
            }
            // rz goals are unwrapped: whole turns beyond the shortest way are turned too.
            RobotCommand::MoveLinear { target, speed } => {
                Activity::Linear { motion: a.arm.move_to(task * pose_to_iso(&target), target[5], speed), until_contact: None }
            }
            RobotCommand::MoveOffset { offset, frame, speed } => {
                Activity::Linear { motion: offset_move(&a.arm, &offset, frame, speed), until_contact: None }
            }
            RobotCommand::MoveUntilContact { offset, frame, speed, force_limit, retract } => Activity::Linear {
                motion: offset_move(&a.arm, &offset, frame, speed),
                until_contact: Some((force_limit, retract, speed)),
            },
            RobotCommand::ForceControl { setpoint, speed } => Activity::Force(ForceMove { setpoint, speed, settled: 0 }),
            RobotCommand::Spiral { setpoint, pitch, radius, passes, speed } => {
                let here = (task.inverse() * tcp).translation.vector;
                let path = spiral::SpiralPath { pitch, radius };
                Activity::Spiral(spiral::SpiralMove::new(path, nalgebra::Vector2::new(here.x, here.y), passes, speed, setpoint))
            }
            RobotCommand::OpenGripper | RobotCommand::CloseGripper => Activity::Hold,
        };
        a.arm.command = if matches!(cmd, RobotCommand::Idle) { None } else { Some(id) };
        if let (Some(old), true) = (old, was_moving) {
            self.emit(ControllerEvent::MotionFinished {
                unit: UnitId(i),
                command: old,
                outcome: MotionOutcome::Superseded,
                time,
            });
        }
    }

    /// Closes the gripper of arm `i` on the nearest part within reach.
    fn grasp(&mut self, i: usize) -> Option<usize> {
        let tcp = self.arms.get(i)?.arm.tcp.translation.vector;
        let tol = self.arms.get(i)?.gripper.config.grasp_tolerance;
        let best = (0..self.parts.len())
            .filter(|&p| self.parts.get(p).is_some_and(|q| q.present && q.held_by.is_none()))
            .map(|p| {
                let g = self.part_world(p) + self.parts.get(p).map(|q| q.grasp).unwrap_or_default();
                (p, (g - tcp).norm())
            })
            .filter(|(_, d)| *d <= tol)
            .min_by(|a, b| a.1.total_cmp(&b.1))?
            .0;
        let world = self.part_world(best);
        let hold_heading = self.arms.get(i).map_or(0.0, |a| turning::heading(&a.arm.tcp));
        self.turning_grasped(best);
        let part = self.parts.get_mut(best)?;
        part.parent = None;
        part.pos = world;
        part.jam = None;
        part.in_hole = None;
        part.held_by = Some(i);
        part.hold_offset = world - tcp;
        part.hold_heading = hold_heading;
        Some(best)
    }

    /// Releases part `p`: into the bottom of the slot it is in, onto the fixture below it,
    /// or (with nothing below) it stays where it was let go.
    fn release(&mut self, p: usize) {
        let world = self.part_world(p);
        let Some(part) = self.parts.get(p) else { return };
        let size = part.size;
        let jam = part.jam;
        // A thread's or bayonet's part rests on it first.
        let mut rest: Option<(Vector3<f64>, Option<usize>)> = self.turning_rest(p, world);
        if let (Some(j), None) = (jam, rest) {
            if let Some(s) = self.slots.get(j.slot) {
                let mouth = self.placed_world(&s.at);
                let bottom = Vector3::new(world.x, world.y, mouth.z - j.depth);
                rest = Some((bottom, s.at.parent));
            }
        }
        if rest.is_none() {
            for s in &self.slots {
                if !self.placed_active(&s.at) || s.at.parent == Some(p) || self.is_ancestor(p, s.at.parent) {
                    continue;
                }
                let mouth = self.placed_world(&s.at);
                let rel = world - mouth;
                if rel.z < 0.0 && rel.x.abs() <= 0.5 * (s.opening[0] + size[0]) && rel.y.abs() <= 0.5 * (s.opening[1] + size[1]) {
                    // Guided by the walls, the part drops to the bottom, centred.
                    rest = Some((Vector3::new(mouth.x, mouth.y, mouth.z - s.params.depth), s.at.parent));
                    break;
                }
            }
        }
        if rest.is_none() {
            // The highest surface under the part within 10 mm of its bottom takes it.
            let mut best: Option<(f64, Option<usize>)> = None;
            for f in &self.fixtures {
                if !self.fixture_takes(f, p) {
                    continue;
                }
                let surf = self.placed_world(&f.at);
                let rel = world - surf;
                if (rel.x * rel.x + rel.y * rel.y).sqrt() <= f.radius
                    && rel.z > -10.0
                    && rel.z < 10.0
                    && best.is_none_or(|(z, _)| surf.z > z)
                {
                    best = Some((surf.z, f.at.parent));
                }
            }
            rest = best.map(|(z, parent)| (Vector3::new(world.x, world.y, z), parent));
        }
        let (pos, parent) = rest.unwrap_or((world, None));
        let parent_world = parent.map(|q| self.part_world(q)).unwrap_or_default();
        if let Some(part) = self.parts.get_mut(p) {
            part.held_by = None;
            part.parent = parent;
            part.pos = pos - parent_world;
        }
    }

    /// Contact wrench (base frame, robot applied) and what produced it, for arm `i`.
    fn contacts(&mut self, i: usize) -> (Wrench, ContactInfo) {
        let mut info = ContactInfo::default();
        let mut f = Vector3::zeros();
        let Some(a) = self.arms.get(i) else { return ([0.0; 6], info) };
        let tcp = a.arm.tcp.translation.vector;
        let vel = a.arm.velocity;
        let holding = a.gripper.holding.filter(|&h| self.parts.get(h).is_some_and(|p| p.present));
        let mut new_jam: Option<(usize, Option<Jam>)> = None;
        let mut hole_now: Option<usize> = None;
        if let Some(h) = holding {
            // Copy what the contact models need; the part itself is updated at the end.
            let part = self.parts.get(h).map(|p| HeldPart { hold_offset: p.hold_offset, size: p.size, tilt: p.tilt, jam: p.jam, in_hole: p.in_hole });
            if let Some(part) = part {
                let bottom = tcp + part.hold_offset;
                // The geometric test first (it rejects most features, and both tests are
                // pure), then whether the feature takes contacts at all.
                for (si, s) in self.slots.iter().enumerate() {
                    let mouth = self.placed_world(&s.at);
                    let rel = bottom - mouth;
                    let depth = -rel.z;
                    let inside = depth > 0.0
                        && depth < s.params.depth + part.size[2]
                        && rel.x.abs() < 0.5 * (s.opening[0] + part.size[0])
                        && rel.y.abs() < 0.5 * (s.opening[1] + part.size[1]);
                    if !inside || !self.placed_active(&s.at) || self.is_ancestor(h, s.at.parent) {
                        continue;
                    }
                    if let Some((diameter, chamfer)) = s.capture {
                        // A surface's hole takes the peg once its axis is captured; until
                        // then the surface around the hole carries it.
                        if part.in_hole != Some(si) && !surface::captured([rel.x, rel.y], diameter, [part.size[0], part.size[1]], chamfer) {
                            continue;
                        }
                        hole_now = Some(si);
                    }
                    info.slot = Some(si);
                    info.depth = depth;
                    if let Some(j) = part.jam.filter(|j| j.slot == si) {
                        let excess = depth - j.depth;
                        if excess >= -0.05 {
                            // Stuck: the arm compresses the grasp; the wedge forces grow
                            // in proportion with the push.
                            let axial = j.axial - s.params.jam_stiffness * excess.max(0.0);
                            let scale = if j.axial.abs() > 1e-9 { axial / j.axial } else { 1.0 };
                            f += Vector3::new(j.lateral[0] * scale, j.lateral[1] * scale, axial);
                            info.slot_state = ContactState::Jammed;
                            break;
                        }
                        new_jam = Some((h, None));
                    }
                    let over = depth - s.params.depth;
                    let ground = spring_damper(over, -vel.z, s.params.ground_stiffness, s.params.damping);
                    let inserting = vel.z <= 1e-9;
                    let tx = part.tilt[1].to_radians(); // about y leans the top towards +x
                    let ty = -part.tilt[0].to_radians(); // about x leans the top towards -y
                    let gx = AxisGeometry { part_width: part.size[0], opening: s.opening[0], offset: rel.x, tilt: tx };
                    let gy = AxisGeometry { part_width: part.size[1], opening: s.opening[1], offset: rel.y, tilt: ty };
                    let cx: AxisContact = slot_axis(&gx, depth, ground, inserting, &s.params);
                    let cy: AxisContact = slot_axis(&gy, depth, ground, inserting, &s.params);
                    // Both axes carry the bottom reaction in their axial force; count it once.
                    let fz = cx.axial + cy.axial + ground * ty.cos();
                    f += Vector3::new(cx.lateral, cy.lateral, fz);
                    info.slot_state = cx.state.max(cy.state);
                    info.ground |= ground > 0.0;
                    if info.slot_state == ContactState::Jammed {
                        new_jam = Some((h, Some(Jam { slot: si, depth, axial: fz, lateral: [cx.lateral, cy.lateral] })));
                    }
                    break;
                }
                for fx in &self.fixtures {
                    let surf = self.placed_world(&fx.at);
                    let rel = bottom - surf;
                    if (rel.x * rel.x + rel.y * rel.y).sqrt() <= fx.radius && rel.z < 0.0 && rel.z > -part.size[2] && self.fixture_takes(fx, h) {
                        let g = spring_damper(-rel.z, -vel.z, fx.stiffness, fx.damping);
                        f.z -= g;
                        info.ground |= g > 0.0;
                    }
                }
                for w in &self.walls {
                    let wf = w.force([bottom.x, bottom.y, bottom.z], [vel.x, vel.y, vel.z]);
                    f += v3(wf);
                }
                for s in &self.surfaces {
                    if hole_now.is_some_and(|si| s.holes.contains(&si)) || !self.placed_active(&s.at) || self.is_ancestor(h, s.at.parent) {
                        continue;
                    }
                    let rel = bottom - self.placed_world(&s.at);
                    if surface::over([rel.x, rel.y, rel.z], s.size, [part.size[0], part.size[1]], part.size[2]) {
                        let sf = surface::surface_force(-rel.z, [vel.x, vel.y, vel.z], &s.params);
                        f += v3(sf);
                        info.ground |= sf[2] < 0.0;
                    }
                }
            }
        }
        // The pusher (the TCP) on latches.
        let mut snapped = Vec::new();
        for (li, l) in self.latches.iter().enumerate() {
            let top = self.placed_world(&l.at);
            let rel = tcp - top;
            if (rel.x * rel.x + rel.y * rel.y).sqrt() > l.radius || rel.z >= 0.0 || !self.placed_active(&l.at) {
                continue;
            }
            let z = -rel.z;
            let mut push = 0.0;
            if !l.snapped {
                if z > l.params.travel() {
                    snapped.push(li);
                } else {
                    push += l.params.force(z);
                }
            }
            if z > l.seat {
                push += spring_damper(z - l.seat, -vel.z, l.seat_stiffness, 0.0);
                info.ground = true;
            }
            f.z -= push;
            info.latch = Some((li, z));
        }
        for li in snapped {
            if let Some(l) = self.latches.get_mut(li) {
                l.snapped = true;
            }
        }
        if holding.is_none() {
            for w in &self.walls {
                f += v3(w.force([tcp.x, tcp.y, tcp.z], [vel.x, vel.y, vel.z]));
            }
        }
        if let Some((h, jam)) = new_jam {
            if let Some(p) = self.parts.get_mut(h) {
                p.jam = jam;
            }
        }
        if let Some(p) = holding.and_then(|h| self.parts.get_mut(h)) {
            p.in_hole = hole_now;
        }
        let held = holding.and_then(|h| self.parts.get(h).map(|p| (h, p.hold_offset, p.tilt, p.hold_heading)));
        let (turn_force, tz) = self.turning_contacts(i, held);
        f += turn_force;
        let w = [f.x, f.y, f.z, 0.0, 0.0, tz];
        info.wrench = w;
        (w, info)
    }

    /// Builds the sample of arm `i` from a sensor reading (base frame).
    fn make_sample(&mut self, i: usize, reading: Wrench, valid: bool) -> Sample {
        let mut state = [0.0; 12];
        if let Some(a) = self.arms.get_mut(i) {
            let pose = a.task_pose();
            let w = wrench_in_frame(&a.arm.task_frame, &reading);
            state[..6].copy_from_slice(&pose);
            state[6..].copy_from_slice(&w);
        }
        let moving = self.arms.get(i).is_some_and(|a| !matches!(a.arm.activity, Activity::Hold));
        Sample { time: self.time(), unit: UnitId(i), state, wrench_valid: valid, moving }
    }

    /// The sensor reading of arm `i` after faults: spikes are added, a dropout holds the last
    /// valid reading.
    fn apply_sensor_faults(&mut self, i: usize, reading: Option<Wrench>) -> (Wrench, bool) {
        let source_valid = reading.is_some();
        let mut w = reading.unwrap_or_default();
        let t = self.time();
        let dt = self.config.cycle;
        let unit: &str = self.units.get(i).map(String::as_str).unwrap_or("");
        let applies = |u: &Option<String>| u.as_deref().is_none_or(|u| u == unit);
        let mut dropout = !source_valid;
        for f in &self.faults {
            match f {
                Fault::NoiseSpikes { unit: u, rate, magnitude } if applies(u) => {
                    let p = (rate * dt).min(1.0);
                    if self.fault_rng.random::<f64>() < p {
                        let d = Vector3::new(
                            self.fault_rng.random::<f64>() - 0.5,
                            self.fault_rng.random::<f64>() - 0.5,
                            self.fault_rng.random::<f64>() - 0.5,
                        );
                        let d = if d.norm() > 1e-9 { d.normalize() } else { Vector3::z() };
                        w[0] += magnitude * d.x;
                        w[1] += magnitude * d.y;
                        w[2] += magnitude * d.z;
                    }
                }
                // Cycle times are multiples of a float step: compare with a margin.
                Fault::SensorDropout { unit: u, from, duration }
                    if applies(u) && t + 1e-9 >= *from && t + 1e-9 < from + duration =>
                {
                    dropout = true;
                }
                _ => {}
            }
        }
        if dropout {
            let held = self.arms.get(i).map(|a| a.last_wrench).unwrap_or_default();
            (held, false)
        } else {
            if let Some(a) = self.arms.get_mut(i) {
                a.last_wrench = w;
            }
            (w, true)
        }
    }
}

impl Controller for Simulator {
    fn units(&self) -> &[String] {
        &self.units
    }

    fn cycle(&self) -> f64 {
        self.config.cycle
    }

    fn time(&self) -> f64 {
        self.cycle as f64 * self.config.cycle
    }

    fn set_task_frame(&mut self, unit: UnitId, frame: Isometry3<f64>) -> Result<(), ControllerError> {
        let finite = frame.translation.vector.iter().chain(frame.rotation.coords.iter()).all(|v| v.is_finite());
        let a = self.arms.get_mut(unit.0).ok_or(ControllerError::UnknownUnit { unit: unit.0, location: Default::default() })?;
        if !finite {
            return Err(ControllerError::InvalidFrame { unit: unit.0, location: Default::default() });
        }
        a.arm.set_task_frame(frame);
        Ok(())
    }

    fn tare(&mut self, unit: UnitId) -> Result<(), ControllerError> {
        let a = self.arms.get_mut(unit.0).ok_or(ControllerError::UnknownUnit { unit: unit.0, location: Default::default() })?;
        // The readings so far are of cycles before the next command starts (commands
        // start after the link latency): the tare sees the arm at rest.
        a.source.tare();
        self.tares += 1;
        Ok(())
    }

    fn command(&mut self, unit: UnitId, command: RobotCommand) -> Result<CommandId, ControllerError> {
        if unit.0 >= self.arms.len() {
            return Err(ControllerError::UnknownUnit { unit: unit.0, location: Default::default() });
        }
        Simulator::validate_command(&command)?;
        let id = CommandId(self.next_command);
        self.next_command += 1;
        let at = self.cycle + 1 + self.latency_now();
        self.downlink.push_back((at, unit.0, id, command));
        Ok(id)
    }

    fn step(&mut self) -> Result<(), ControllerError> {
        let mut unreachable: Option<ControllerError> = None;
        self.cycle += 1;
        let dt = self.config.cycle;
        let time = self.time();
        // Commands whose downlink delay has passed start now, in issue order.
        while self.downlink.front().is_some_and(|(at, ..)| *at <= self.cycle) {
            if let Some((_, i, id, cmd)) = self.downlink.pop_front() {
                self.start(i, id, cmd);
            }
        }
        for i in 0..self.arms.len() {
            // Gripper.
            let gstep = self.arms.get_mut(i).map(|a| a.gripper.step(dt)).unwrap_or(GripperStep::Busy);
            match gstep {
                GripperStep::Busy => {}
                GripperStep::Closed(id) => {
                    let got = match self.arms.get(i).and_then(|a| a.gripper.holding) {
                        Some(h) => Some(h),
                        None => self.grasp(i),
                    };
                    if let Some(a) = self.arms.get_mut(i) {
                        a.gripper.holding = got;
                    }
                    let holding = got.and_then(|h| self.parts.get(h)).map(|p| p.name.clone());
                    self.emit(ControllerEvent::ToolFinished { unit: UnitId(i), command: id, closed: true, holding, time });
                }
                GripperStep::Opened(id) => {
                    if let Some(h) = self.arms.get_mut(i).and_then(|a| a.gripper.holding.take()) {
                        self.release(h);
                    }
                    self.emit(ControllerEvent::ToolFinished { unit: UnitId(i), command: id, closed: false, holding: None, time });
                }
            }
            // Motion.
            let reached = match self.arms.get_mut(i) {
                Some(a) => {
                    let m = a.measured;
                    a.arm.advance(dt, &m)
                }
                None => false,
            };
            // Joints follow the TCP; a pose they cannot reach stops the arm where it was.
            if let Some(a) = self.arms.get_mut(i) {
                if let Some(j) = a.joints.as_mut() {
                    if let Err(reason) = j.track(&a.arm.tcp, dt) {
                        let wanted = controller::iso_to_pose(&a.arm.tcp);
                        a.arm.tcp = j.tcp();
                        a.arm.velocity = Vector3::zeros();
                        a.arm.activity = Activity::Hold;
                        a.arm.command = None;
                        if unreachable.is_none() {
                            unreachable = Some(ControllerError::Unreachable {
                                unit: a.arm.name.clone(),
                                pose: format_pose(&wanted),
                                reason: reason.to_string(),
                                time,
                                location: Default::default(),
                            });
                        }
                    }
                }
            }
            let (wrench, info) = self.contacts(i);
            let fmag = (wrench[0] * wrench[0] + wrench[1] * wrench[1] + wrench[2] * wrench[2]).sqrt();
            let mut finished: Option<(CommandId, MotionOutcome)> = None;
            if let Some(a) = self.arms.get_mut(i) {
                let cmd = a.arm.command;
                let moving = !matches!(a.arm.activity, Activity::Hold);
                // Motion supervision stops a motion that pushes harder than the limit; one
                // that relieves the contact (a retraction) may go on.
                let before = a.contact.wrench;
                let fmag_before = (before[0] * before[0] + before[1] * before[1] + before[2] * before[2]).sqrt();
                a.contact = info;
                if moving && fmag > a.arm.limits.protective_force && fmag >= fmag_before {
                    a.arm.activity = Activity::Hold;
                    finished = cmd.map(|c| (c, MotionOutcome::ProtectiveStop));
                } else {
                    let mut next: Option<Activity> = None;
                    match &a.arm.activity {
                        Activity::Linear { motion, until_contact: Some((limit, retract, speed)) } if fmag > *limit => {
                            // First-aid retraction back along the path (thesis 11.4.1).
                            let here = a.arm.tcp;
                            let back = motion.from.translation.vector - here.translation.vector;
                            let dist = back.norm().min(*retract);
                            let goal = if back.norm() > 1e-9 {
                                Isometry3::from_parts(
                                    Translation3::from(here.translation.vector + back.normalize() * dist),
                                    here.rotation,
                                )
                            } else {
                                here
                            };
                            next = Some(Activity::Retract(LinearMove::new(here, goal, *speed, &a.arm.limits)));
                        }
                        Activity::Retract(_) if reached => {
                            next = Some(Activity::Hold);
                            finished = cmd.map(|c| (c, MotionOutcome::Collision));
                        }
                        Activity::Linear { .. } | Activity::Force(_) | Activity::Spiral(_) if reached => {
                            next = Some(Activity::Hold);
                            finished = cmd.map(|c| (c, MotionOutcome::Reached));
                        }
                        _ => {}
                    }
                    if let Some(n) = next {
                        a.arm.activity = n;
                    }
                }
                if finished.is_some() {
                    a.arm.command = None;
                }
            }
            if let Some((command, outcome)) = finished {
                self.emit(ControllerEvent::MotionFinished { unit: UnitId(i), command, outcome, time });
            }
            // Sensing: the joint sample of the real arm, then the force source.
            let reading = match self.arms.get_mut(i) {
                Some(a) => {
                    // The real arm's torques (a full RNEA) are only worth computing for a
                    // source that estimates from them or for the joint log; the F/T sensor
                    // reads the wrench directly, and tracking alone already checks reach.
                    let wants_torques = a.log.is_some() || a.source.needs_joints();
                    let logging = a.log.as_ref().is_some_and(|l| l.len() < MAX_LOG_SAMPLES);
                    let external = match a.joints.as_mut().filter(|_| wants_torques) {
                        Some(j) => {
                            let external = j.external_wrench(&wrench);
                            j.measure(time, &external, logging);
                            Some(external)
                        }
                        None => None,
                    };
                    let measured = a.joints.as_ref().filter(|_| external.is_some());
                    if let (Some(log), Some(apart), Some(external)) = (a.log.as_mut().filter(|_| logging), measured.and_then(|j| j.logged()), external) {
                        log.push((*apart, external));
                    }
                    let input = ForceInput {
                        time,
                        unit: UnitId(i),
                        tcp: a.arm.tcp,
                        velocity: [a.arm.velocity.x, a.arm.velocity.y, a.arm.velocity.z],
                        contact: wrench,
                        joints: measured.map(|j| j.sample()),
                        jacobian: measured.and_then(|j| j.jacobian().map(|jac| (j.chain(), jac))),
                    };
                    a.source.measure(&input)
                }
                None => Some(wrench),
            };
            let (reading, valid) = self.apply_sensor_faults(i, reading);
            let sample = self.make_sample(i, reading, valid);
            if let Some(a) = self.arms.get_mut(i) {
                a.measured = [sample.state[6], sample.state[7], sample.state[8], sample.state[9], sample.state[10], sample.state[11]];
            }
            let at = (self.cycle + self.latency_now()).max(self.last_delivery);
            self.last_delivery = at;
            self.uplink.push_back((at, Packet::Sample(sample)));
        }
        // Deliver what has arrived.
        while self.uplink.front().is_some_and(|(at, _)| *at <= self.cycle) {
            match self.uplink.pop_front() {
                Some((_, Packet::Sample(s))) => {
                    if let Some(slot) = self.latest.get_mut(s.unit.0) {
                        *slot = Some(s);
                    }
                }
                Some((_, Packet::Event(e))) => self.events.push_back(e),
                None => break,
            }
        }
        match unreachable {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn sample(&self, unit: UnitId) -> Option<Sample> {
        self.latest.get(unit.0).copied().flatten()
    }

    fn poll_event(&mut self) -> Option<ControllerEvent> {
        self.events.pop_front()
    }
}

/// The goal of an offset motion from TCP pose `tcp` (base frame): a task-frame offset
/// translates along the task axes and rotates about them at the TCP, a tool-frame offset is
/// RAPID's `RelTool`.
pub fn offset_goal(tcp: &Isometry3<f64>, task: &Isometry3<f64>, offset: &Pose, frame: OffsetFrame) -> Isometry3<f64> {
    let off = pose_to_iso(offset);
    match frame {
        OffsetFrame::Tool => tcp * off,
        OffsetFrame::Task => Isometry3::from_parts(
            Translation3::from(tcp.translation.vector + task.rotation * off.translation.vector),
            task.rotation * off.rotation * task.rotation.inverse() * tcp.rotation,
        ),
    }
}

/// The move of an offset motion: a task-frame offset turns by its rz as written (whole turns
/// included), a tool-frame offset the shortest way.
fn offset_move(arm: &Arm, offset: &Pose, frame: OffsetFrame, speed: f64) -> LinearMove {
    let goal = offset_goal(&arm.tcp, &arm.task_frame, offset, frame);
    match frame {
        OffsetFrame::Task => arm.move_to(goal, arm.rz + offset[5], speed),
        OffsetFrame::Tool => LinearMove::new(arm.tcp, goal, speed, &arm.limits),
    }
}

/// A pose as `x y z rx ry rz` text (mm, deg) for diagnostics.
fn format_pose(p: &Pose) -> String {
    format!("[{:.1}, {:.1}, {:.1}, {:.1}, {:.1}, {:.1}]", p[0], p[1], p[2], p[3], p[4], p[5])
}

/// The scene's surfaces at run time, their holes appended to `slots` as slots with a capture
/// region (the slot model of eq. 8.1 inside the hole, opening = diameter along x and y).
fn surface_slots(scene: &Scene, mut slots: Vec<SlotRt>, part_index: &dyn Fn(&str) -> Option<usize>) -> (Vec<SlotRt>, Vec<SurfaceRt>) {
    let mut surfaces = Vec::with_capacity(scene.surfaces.len());
    for s in &scene.surfaces {
        let parent = s.on.as_ref().and_then(|o| part_index(o.get_ref()));
        let first = slots.len();
        for h in &s.holes {
            slots.push(SlotRt {
                at: Placed {
                    name: h.name.get_ref().clone(),
                    pos: Vector3::new(s.position[0] + h.position[0], s.position[1] + h.position[1], s.position[2]),
                    parent,
                },
                opening: [h.diameter, h.diameter],
                params: SlotParams {
                    depth: h.depth,
                    mu: h.friction,
                    wall_stiffness: h.wall_stiffness,
                    grasp_stiffness: h.grasp_stiffness,
                    ground_stiffness: h.ground_stiffness,
                    jam_stiffness: h.jam_stiffness,
                    damping: s.damping,
                    push_limit: h.push_limit,
                },
                capture: Some((h.diameter, h.chamfer)),
            });
        }
        surfaces.push(SurfaceRt {
            at: Placed { name: s.name.get_ref().clone(), pos: v3(s.position), parent },
            size: s.size,
            params: surface::SurfaceParams { stiffness: s.stiffness, damping: s.damping, mu: s.friction },
            holes: first..slots.len(),
        });
    }
    (slots, surfaces)
}
