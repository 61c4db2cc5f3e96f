//! What a [`Simulator`] tells about itself and its world between cycles (joint models and
//! logs, contacts, parts, slots, latches), and its force sources replaced.

#[allow(clippy::wildcard_imports)]
use super::*;

impl Simulator {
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
}
