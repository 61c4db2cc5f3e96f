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
mod build;
mod config;
pub mod contact;
pub mod error;
pub mod estimated;
pub mod fault;
pub mod gripper;
pub mod joints;
mod plan_check;
mod query;
pub mod scene;
pub mod sensor;
pub mod snapfit;
pub mod reach;
pub mod spiral;
mod step;
pub mod surface;
#[cfg(test)]
mod tests;
pub mod thread;
mod turning;
#[cfg(test)]
mod turning_tests;
mod world;

use std::collections::VecDeque;

use nalgebra::{Isometry3, Translation3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

pub use config::{ArmConfig, SimConfig};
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
