//! The simulator's configuration: the cell's arms, their joint models, the control cycle,
//! noise, latency and faults, and the scene's settings on top.

#[allow(clippy::wildcard_imports)]
use super::*;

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

    pub(super) fn validate(&self) -> Vec<SimError> {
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
