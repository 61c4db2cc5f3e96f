//! The cell: the robot a plan runs on. It drives skill selection step 2 (thesis 11.3.3:
//! tools and sensors per arm) and tells later stages which mechanical units exist and where
//! forces come from.
//!
//! A cell file is JSON (read with serde_json, unknown fields rejected); the format is
//! documented in `docs/cell.md`. [`Cell::default_dual_arm`] is the built-in cell: the
//! thesis robot (12.1.1), two identical 7-DOF arms, ROB_R = arm 1 (right) and ROB_L = arm 2
//! (left), an open/close gripper on each, joint position sensing only, and contact forces
//! estimated from motor torques (chapter 10) instead of an F/T sensor.
//!
//! A 7-DOF arm with a `base` pose has a joint model in the simulator (the Franka Panda of
//! [`crate::kinematics`], mounted at that pose), and may carry the force-estimation
//! calibration `skillc calibrate` wrote for it ([`ArmCalibration`]).

pub mod error;

pub use error::{CellError, EXPLANATIONS};

use serde::{Deserialize, Serialize};

use crate::estimate::friction::JointFriction;
use crate::estimate::online::{EstimationMethod, OnlineOptions};
use crate::estimate::{Calibration, FrictionModel, SpeedWeights, Weights};
use crate::kinematics::DOF;
use crate::span::Span;

/// Where contact forces come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum ForceSource {
    /// A wrist force/torque sensor.
    FtSensor,
    /// Estimated from joint torques (thesis chapter 10).
    Estimated,
    /// No force information at all.
    None,
}

/// One arm (mechanical unit).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
pub struct Arm {
    /// Mechanical unit name, as plans write it in `mecUnit` (RAPID: ROB_R, ROB_L).
    pub mec_unit: String,
    /// Arm number as the thesis tables show it (Table 12.1: 1 = right, 2 = left).
    pub number: u32,
    /// Free-text label.
    #[serde(default)]
    pub label: String,
    /// Degrees of freedom.
    pub dof: u32,
    /// Tools mounted on the arm (`gripper`, `suctionGripper`, `screwdriver`, `padding`).
    #[serde(default)]
    pub tools: Vec<String>,
    /// Sensors of the arm (`position`, `force`, `torque`, `vision`). Force and torque are
    /// also available wherever the cell's force source is not `none`.
    #[serde(default)]
    pub sensors: Vec<String>,
    /// Home pose x y z rx ry rz (mm, deg) in the robot base frame: where the arm starts.
    pub home: [f64; 6],
    /// TCP speed of transfers the linker inserts, mm/s.
    #[serde(default = "default_transfer_speed")]
    pub transfer_speed: f64,
    /// True when the controller can force-control this arm (setpoints in force mode).
    #[serde(default)]
    pub force_control: bool,
    /// Pose of the arm's base in the cell frame, x y z rx ry rz (mm, deg, Z-Y-X Euler):
    /// where the simulator mounts the arm's joint model (7-DOF arms).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<[f64; 6]>,
    /// Arm angle (deg) of a 7-DOF arm: the redundancy parameter an ABB 7-axis arm (IRB
    /// 14000) reads from the first external axis (`eax_a`) of every robtarget. It must match
    /// the arm angle of the configuration the targets were taught in.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub arm_angle: Option<f64>,
    /// Force-estimation calibration of this arm (thesis 10.4 steps 2 and 4).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub calibration: Option<ArmCalibration>,
    /// The URDF the arm's joint model is read from, relative to the cell file (without
    /// it, a 7-DOF arm with a `base` is the built-in Franka Panda).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<String>,
    /// The URDF link the arm is mounted on; its pose in the cell is `base`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base_link: Option<String>,
    /// The URDF link at the end of the arm; `tool` is given in its frame.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tip_link: Option<String>,
    /// The chain's joints in the controller's axis order (optional).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_order: Option<Vec<String>>,
    /// The TCP in the tip link's frame, x y z rx ry rz (mm, deg, Z-Y-X Euler as `base`);
    /// default: the tip link's origin.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub tool: Option<[f64; 6]>,
    /// The joint model read from `urdf` (by [`Cell::read_urdf_models`]); not part of the
    /// file.
    #[serde(skip)]
    pub model: Option<crate::kinematics::ArmModel>,
}

impl Arm {
    /// Which part of its URDF the arm is, when it names one: the base and tip links, the
    /// joint order and the tool (mm and degrees turned into m and rad).
    pub fn urdf_arm(&self) -> Option<crate::kinematics::UrdfArm> {
        self.urdf.as_ref()?;
        let [x, y, z, rx, ry, rz] = self.tool.unwrap_or([0.0; 6]);
        // Z-Y-X Euler (yaw rz, pitch ry, roll rx) is the URDF's rpy order.
        let tool = crate::kinematics::FixedFrame { xyz: [x * 1e-3, y * 1e-3, z * 1e-3], rpy: [rx.to_radians(), ry.to_radians(), rz.to_radians()] };
        Some(crate::kinematics::UrdfArm {
            base_link: self.base_link.clone().unwrap_or_default(),
            tip_link: self.tip_link.clone().unwrap_or_default(),
            joint_order: self.joint_order.clone(),
            tool,
            tool_inertial: None,
        })
    }

    /// The arm's joint model: the one read from its URDF, else the built-in Panda.
    pub fn joint_model(&self) -> crate::kinematics::ArmModel {
        self.model.clone().unwrap_or_else(crate::kinematics::ArmModel::panda)
    }
}

/// The force-estimation calibration of one arm, as `skillc calibrate --cell` writes it:
/// friction compensation identified from a free-motion run (eq. 10.10-10.14) and the
/// diagonals of `R_e`, `R_F` calibrated with a known load (eq. 10.15-10.16).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
pub struct ArmCalibration {
    /// Name of the arm model it was identified on (`franka_panda`).
    pub model: String,
    /// Friction per joint: Coulomb and viscous coefficients for positive and negative speed.
    pub friction: Vec<JointFriction>,
    /// Joint speeds at or below this (rad/s) get no friction compensation.
    pub deadband: f64,
    /// Diagonal of `R_e`, one entry per joint (N^2 m^2).
    pub r_e: Vec<f64>,
    /// Diagonal of `R_F`, `Fx Fy Fz Tx Ty Tz` (N^2, N^2 m^2).
    pub r_f: Vec<f64>,
    /// Speed dependence of `R_e` (`R_e,i + b_i w(dq_i / speed_i)`); absent in cells
    /// written before it, which keep the constant `R_e`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub r_e_speed: Option<SpeedWeights>,
    /// How the calibration went, when known.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fit: Option<CalibrationFit>,
    /// Estimation method: `weighted` (eq. 10.9 per sample, the default), `pseudoInverse`
    /// (eq. 10.8), `momentumObserver` or `kalman` ([`EstimationMethod`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub method: Option<String>,
    /// Bandwidth `K_O` of the momentum observer (1/s); default
    /// [`crate::estimate::online::DEFAULT_OBSERVER_BANDWIDTH`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub observer_bandwidth: Option<f64>,
    /// Wrench diffusion time `T_F` of the Kalman filter (s); default
    /// [`crate::estimate::online::DEFAULT_DIFFUSION_TIME`].
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diffusion_time: Option<f64>,
}

/// Figures of a calibration run, for the record.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
pub struct CalibrationFit {
    /// The calibration mass (kg).
    pub mass: f64,
    /// Samples of the calibration-load run used.
    pub samples: usize,
    /// RMS force error on that run at the initial weights (N).
    pub rms_initial: f64,
    /// RMS force error on that run at the calibrated weights (N).
    pub rms_final: f64,
}

impl ArmCalibration {
    /// The cell form of an estimator calibration.
    pub fn from_calibration(c: &Calibration, mass: f64) -> ArmCalibration {
        ArmCalibration {
            model: c.arm.clone(),
            friction: c.friction.joints.to_vec(),
            deadband: c.friction.deadband,
            r_e: c.weights.r_e.to_vec(),
            r_f: c.weights.r_f.to_vec(),
            r_e_speed: c.speed,
            fit: c.fit.map(|f| CalibrationFit { mass, samples: f.samples, rms_initial: f.rms_initial, rms_final: f.rms_final }),
            method: None,
            observer_bandwidth: None,
            diffusion_time: None,
        }
    }

    /// The estimation method (`weighted` when none is given; a validated cell names a
    /// known one).
    pub fn method(&self) -> EstimationMethod {
        self.method.as_deref().and_then(EstimationMethod::from_name).unwrap_or_default()
    }

    /// The online options for a control cycle of `cycle` s: the cell's observer
    /// bandwidth and diffusion time, or the defaults.
    pub fn online_options(&self, cycle: f64) -> OnlineOptions {
        let d = OnlineOptions::default();
        OnlineOptions { cycle, observer_bandwidth: self.observer_bandwidth.unwrap_or(d.observer_bandwidth), diffusion_time: self.diffusion_time.unwrap_or(d.diffusion_time), ..d }
    }

    /// The estimator calibration; `None` when the joint counts do not fit a 7-DOF arm
    /// (a validated cell never has that).
    pub fn to_calibration(&self) -> Option<Calibration> {
        let joints: [JointFriction; DOF] = self.friction.clone().try_into().ok()?;
        let r_e: [f64; DOF] = self.r_e.clone().try_into().ok()?;
        let r_f: [f64; 6] = self.r_f.clone().try_into().ok()?;
        Some(Calibration {
            arm: self.model.clone(),
            friction: FrictionModel { joints, deadband: self.deadband },
            weights: Weights { r_e, r_f },
            speed: self.r_e_speed,
            fit: None,
        })
    }

    /// Every problem: joint counts other than the arm's, numbers that are not finite,
    /// negative or all-zero weights.
    fn problems(&self, dof: u32) -> Vec<(&'static str, String, String)> {
        let mut out: Vec<(&'static str, String, String)> = Vec::new();
        if let Some(m) = &self.method {
            if EstimationMethod::from_name(m).is_none() {
                let names: Vec<&str> = EstimationMethod::ALL.iter().map(|(_, n)| *n).collect();
                out.push(("calibration.method", format!("unknown estimation method `{m}`"), crate::suggest::hint(m, &names, "weighted")));
            }
        }
        for (field, value, hint) in [
            ("calibration.observerBandwidth", self.observer_bandwidth, "the momentum observer's bandwidth K_O in 1/s, e.g. 125"),
            ("calibration.diffusionTime", self.diffusion_time, "the Kalman filter's wrench diffusion time T_F in s, e.g. 2"),
        ] {
            if value.is_some_and(|v| !(v.is_finite() && v > 0.0)) {
                out.push((field, format!("{} is not a positive number", value.unwrap_or_default()), hint.into()));
            }
        }
        let mut out = Problems(out);
        let dof = dof as usize;
        if dof != DOF {
            out.push(("calibration", format!("a calibration needs a {DOF}-DOF arm, this one has {dof}"), "only 7-DOF arms have a joint model to estimate forces with"));
        }
        if self.friction.len() != dof {
            out.push(("calibration.friction", format!("{} joints, the arm has {dof}", self.friction.len()), "one friction entry per joint"));
        }
        if self.r_e.len() != dof {
            out.push(("calibration.rE", format!("{} entries, the arm has {dof} joints", self.r_e.len()), "one R_e entry per joint"));
        }
        if self.r_f.len() != 6 {
            out.push(("calibration.rF", format!("{} entries", self.r_f.len()), "six R_F entries: Fx Fy Fz Tx Ty Tz"));
        }
        let coefficients = self.friction.iter().flat_map(|j| [j.positive.coulomb, j.positive.viscous, j.negative.coulomb, j.negative.viscous]);
        if !coefficients.chain(std::iter::once(self.deadband)).all(f64::is_finite) || self.deadband < 0.0 {
            out.push(("calibration.friction", "a coefficient or the deadband is not a finite number (deadband >= 0)".into(), "finite friction coefficients, as skillc calibrate writes them"));
        }
        if !self.r_e.iter().chain(&self.r_f).all(|v| v.is_finite() && *v >= 0.0) {
            out.push(("calibration.weights", "a weight is negative or not finite".into(), "R_e and R_F are variances: finite and non-negative"));
        } else if self.r_f.iter().all(|v| *v == 0.0) {
            out.push(("calibration.rF", "all entries are zero".into(), "with R_F = 0 eq. 10.9 estimates no force at all"));
        }
        if self.r_e_speed.is_some_and(|s| !s.validate().is_empty()) {
            out.push(("calibration.rESpeed", "a speed term b is negative or a speed scale is not positive".into(), "b >= 0 (N^2 m^2) and speed > 0 (rad/s), finite"));
        }
        out.0
    }
}

/// The problems of a calibration, each with a field, the problem and a hint.
struct Problems(Vec<(&'static str, String, String)>);

impl Problems {
    fn push(&mut self, (field, problem, hint): (&'static str, String, &str)) {
        self.0.push((field, problem, hint.to_string()));
    }
}

fn default_transfer_speed() -> f64 {
    400.0
}

/// The robot cell.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, rename_all = "camelCase")]
pub struct Cell {
    /// Name of the cell.
    pub name: String,
    /// The arms.
    pub arms: Vec<Arm>,
    /// Where contact forces come from.
    pub force_source: ForceSource,
}

/// Force-estimation calibrations of the built-in cell's arms, by mechanical unit: thesis
/// 10.4 steps 1-4 run on the simulated arms with `examples/calibration/plan.xml` (the
/// commands are in docs/cell.md).
const DEFAULT_CALIBRATIONS: &str = include_str!("../cells/dual_arm_calibration.json");

/// The shipped calibration of a built-in arm.
fn default_calibration(unit: &str) -> Option<ArmCalibration> {
    let all: std::collections::BTreeMap<String, ArmCalibration> = serde_json::from_str(DEFAULT_CALIBRATIONS).ok()?;
    all.get(unit).cloned()
}

/// Sensors a cell may list.
pub const SENSORS: &[&str] = &["position", "force", "torque", "vision"];
/// Tools a cell may list.
pub const TOOLS: &[&str] = &["gripper", "suctionGripper", "screwdriver", "padding"];

impl Cell {
    /// The built-in cell: the thesis's dual 7-DOF arm robot.
    pub fn default_dual_arm() -> Cell {
        // Arm angles: the right arm's elbow out to the right, the left arm's mirrored
        // (+135 and -135 degrees, as axis 7 of the two arms of an IRB 14000 stands in its
        // synchronization position).
        let arm = |mec: &str, number, label: &str, y: f64, arm_angle: f64| Arm {
            mec_unit: mec.into(),
            number,
            label: label.into(),
            dof: 7,
            tools: vec!["gripper".into()],
            sensors: vec!["position".into()],
            home: [300.0, y, 250.0, 180.0, 0.0, 0.0],
            transfer_speed: 400.0,
            force_control: false,
            base: Some([-200.0, y, 0.0, 0.0, 0.0, 0.0]),
            arm_angle: Some(arm_angle),
            calibration: default_calibration(mec),
            urdf: None,
            base_link: None,
            tip_link: None,
            joint_order: None,
            tool: None,
            model: None,
        };
        Cell {
            name: "ABB dual-arm concept robot (thesis 9.1, 12.1.1)".into(),
            arms: vec![arm("ROB_R", 1, "arm 1 (right)", -200.0, 135.0), arm("ROB_L", 2, "arm 2 (left)", 200.0, -135.0)],
            force_source: ForceSource::Estimated,
        }
    }

    /// Reads and validates a cell file. Returns every problem found.
    pub fn from_json(src: &str) -> Result<Cell, Vec<CellError>> {
        let cell: Cell = serde_json::from_str(src).map_err(|e| {
            let off = offset_of(src, e.line(), e.column());
            vec![CellError::Syntax { message: e.to_string(), location: Span::new(off, (off + 1).min(src.len())) }]
        })?;
        let errors = cell.validate(src);
        if errors.is_empty() {
            Ok(cell)
        } else {
            Err(errors)
        }
    }

    fn validate(&self, src: &str) -> Vec<CellError> {
        let mut errors = Vec::new();
        if self.arms.is_empty() {
            errors.push(CellError::NoArms { location: Span::new(0, 0) });
        }
        // serde_json keeps no positions; diagnostics point at the arm's name in the text,
        // found in one pass over the text's strings (a search per arm would cost arms
        // times text).
        let strings = quoted_strings(src);
        let mut seen = std::collections::HashSet::new();
        for (i, arm) in self.arms.iter().enumerate() {
            let at = find_quoted(&strings, &arm.mec_unit, i);
            let bad = |field: &str, problem: String, help: &str| CellError::BadValue {
                arm: arm.mec_unit.clone(),
                field: field.into(),
                problem,
                help: help.into(),
                location: at,
            };
            if !seen.insert(arm.mec_unit.as_str()) {
                errors.push(CellError::DuplicateArm { name: arm.mec_unit.clone(), location: at });
            }
            if arm.dof == 0 || arm.dof > 12 {
                errors.push(bad("dof", format!("{} degrees of freedom", arm.dof), "between 1 and 12"));
            }
            if arm.home.iter().any(|v| !v.is_finite()) {
                errors.push(bad("home", "not finite".into(), "six finite numbers x y z rx ry rz"));
            }
            if !(arm.transfer_speed.is_finite() && arm.transfer_speed > 0.0) {
                errors.push(bad("transferSpeed", format!("{}", arm.transfer_speed), "a positive speed in mm/s"));
            }
            for t in &arm.tools {
                if !TOOLS.contains(&t.as_str()) {
                    errors.push(bad("tools", format!("unknown tool `{t}`"), "tools: gripper, suctionGripper, screwdriver, padding"));
                }
            }
            for s in &arm.sensors {
                if !SENSORS.contains(&s.as_str()) {
                    errors.push(bad("sensors", format!("unknown sensor `{s}`"), "sensors: position, force, torque, vision"));
                }
            }
            if arm.base.is_some_and(|b| b.iter().any(|v| !v.is_finite())) {
                errors.push(bad("base", "not finite".into(), "six finite numbers x y z rx ry rz"));
            }
            if let Some(a) = arm.arm_angle {
                if arm.dof != 7 {
                    errors.push(bad("armAngle", format!("an arm angle on an arm with {} degrees of freedom", arm.dof), "only a 7-DOF arm has an arm angle"));
                } else if !(-180.0..=180.0).contains(&a) {
                    errors.push(bad("armAngle", format!("{a} degrees"), "an angle in degrees within [-180, 180]"));
                }
            }
            if let Some(c) = &arm.calibration {
                for (field, problem, help) in c.problems(arm.dof) {
                    errors.push(bad(field, problem, &help));
                }
            }
            if arm.urdf.is_some() {
                if arm.dof as usize != crate::kinematics::DOF {
                    errors.push(bad("urdf", format!("a URDF on an arm with {} degrees of freedom", arm.dof), "the joint model read from a URDF has 7 joints: give the arm `\"dof\": 7`"));
                }
                for (field, v) in [("baseLink", &arm.base_link), ("tipLink", &arm.tip_link)] {
                    if v.as_deref().is_none_or(str::is_empty) {
                        errors.push(bad(field, "missing".into(), "an arm with `urdf` names the URDF links its chain runs between: `baseLink` and `tipLink`"));
                    }
                }
                if arm.base.is_none() {
                    errors.push(bad("base", "missing".into(), "an arm with `urdf` is mounted with its base link at `base` (x y z rx ry rz, mm and deg)"));
                }
            } else {
                for (field, set) in [("baseLink", arm.base_link.is_some()), ("tipLink", arm.tip_link.is_some()), ("jointOrder", arm.joint_order.is_some()), ("tool", arm.tool.is_some())] {
                    if set {
                        errors.push(bad(field, "without `urdf`".into(), "these fields say which part of the arm's URDF is the arm; name the file with `urdf`"));
                    }
                }
            }
            if arm.tool.is_some_and(|t| t.iter().any(|v| !v.is_finite())) {
                errors.push(bad("tool", "not finite".into(), "six finite numbers x y z rx ry rz"));
            }
        }
        errors
    }

    /// Reads the joint model of every arm that names a `urdf` (relative to `dir`, the cell
    /// file's folder) into [`Arm::model`]. Every arm is tried; the problems come back per
    /// file, with the file's text for rendering.
    /// `src` is the cell file's text: a problem with a value the cell gives (a link or
    /// joint name) is located there ([`UrdfProblem::in_cell`]).
    pub fn read_urdf_models(&mut self, dir: &std::path::Path, src: &str) -> Result<(), Vec<UrdfProblem>> {
        let mut problems = Vec::new();
        let strings = quoted_strings(src);
        let arm_spans = arm_spans(src);
        // Each file is read and parsed once, however many arms it describes; a file that
        // cannot be read or parsed is reported once.
        let mut files: std::collections::HashMap<std::path::PathBuf, (String, Option<crate::kinematics::UrdfFile>)> = std::collections::HashMap::new();
        for (i, arm) in self.arms.iter_mut().enumerate() {
            let (Some(file), Some(spec)) = (arm.urdf.clone(), arm.urdf_arm()) else { continue };
            let path = dir.join(&file);
            if !files.contains_key(&path) {
                let text = match std::fs::read_to_string(&path) {
                    Ok(t) => t,
                    Err(e) => {
                        problems.push(UrdfProblem { arm: arm.mec_unit.clone(), path: path.clone(), text: String::new(), errors: Vec::new(), in_cell: Vec::new(), unreadable: Some(e.to_string()) });
                        files.insert(path, (String::new(), None));
                        continue;
                    }
                };
                let parsed = match crate::kinematics::UrdfFile::parse(&text) {
                    Ok(f) => Some(f),
                    Err(errors) => {
                        problems.push(UrdfProblem { arm: arm.mec_unit.clone(), path: path.clone(), text: text.clone(), errors, in_cell: Vec::new(), unreadable: None });
                        None
                    }
                };
                files.insert(path.clone(), (text, parsed));
            }
            let Some((text, Some(urdf))) = files.get(&path) else { continue };
            match urdf.arm(&spec) {
                Ok(model) => arm.model = Some(model),
                Err(errors) => {
                    // The arm's own values are the ones inside its object in the file.
                    let within = arm_spans.get(i).copied().unwrap_or(Span::new(0, src.len()));
                    let (in_cell, errors): (Vec<_>, Vec<_>) = errors.into_iter().partition(|e| e.cell_value().is_some());
                    let in_cell = in_cell
                        .into_iter()
                        .map(|e| {
                            let value = e.cell_value().unwrap_or_default().to_string();
                            let hits = strings.get(value.as_str()).map_or(&[][..], Vec::as_slice);
                            let inside = hits.iter().find(|&&o| within.start <= o && o < within.end).or(hits.first());
                            e.at(inside.map_or(within, |&o| Span::new(o, o + value.len() + 2)))
                        })
                        .collect();
                    problems.push(UrdfProblem { arm: arm.mec_unit.clone(), path, text: text.clone(), errors, in_cell, unreadable: None });
                }
            }
        }
        if problems.is_empty() {
            Ok(())
        } else {
            Err(problems)
        }
    }

    /// The arm called `mec_unit`.
    pub fn arm(&self, mec_unit: &str) -> Option<&Arm> {
        self.arms.iter().find(|a| a.mec_unit == mec_unit)
    }

    /// True when `arm` offers `sensor`, counting the force source for force and torque.
    pub fn has_sensor(&self, arm: &Arm, sensor: &str) -> bool {
        arm.sensors.iter().any(|s| s == sensor)
            || (matches!(sensor, "force" | "torque") && self.force_source != ForceSource::None)
    }

    /// True when `arm` carries `tool`.
    pub fn has_tool(&self, arm: &Arm, tool: &str) -> bool {
        arm.tools.iter().any(|t| t == tool)
    }
}

/// An arm's URDF that did not give a joint model.
#[derive(Debug)]
pub struct UrdfProblem {
    /// The arm's mechanical unit.
    pub arm: String,
    /// The file, as resolved.
    pub path: std::path::PathBuf,
    /// Its text (empty when it could not be read), which the diagnostics' spans point into.
    pub text: String,
    /// What is wrong with the file's arm, located in the URDF.
    pub errors: Vec<crate::kinematics::KinematicsError>,
    /// What is wrong with the names the cell gives for it (links, joint order), located
    /// in the cell file.
    pub in_cell: Vec<crate::kinematics::KinematicsError>,
    /// Why the file could not be read, when it could not.
    pub unreadable: Option<String>,
}

/// Where each arm's object is in the cell file's text, in order (empty when the text does
/// not parse that far, which [`Cell::from_json`] has refused before).
fn arm_spans(src: &str) -> Vec<Span> {
    #[derive(Deserialize)]
    struct Arms<'a> {
        #[serde(borrow, default)]
        arms: Vec<&'a serde_json::value::RawValue>,
    }
    let Ok(parsed) = serde_json::from_str::<Arms>(src) else { return Vec::new() };
    parsed
        .arms
        .iter()
        .map(|raw| {
            // The raw value borrows from `src`: its offset is the distance between the two.
            let start = (raw.get().as_ptr() as usize).saturating_sub(src.as_ptr() as usize).min(src.len());
            Span::new(start, (start + raw.get().len()).min(src.len()))
        })
        .collect()
}

/// Byte offset of a 1-based line and column.
fn offset_of(src: &str, line: usize, column: usize) -> usize {
    let mut off = 0;
    for (i, l) in src.split_inclusive('\n').enumerate() {
        if i + 1 == line {
            return (off + column.saturating_sub(1)).min(src.len());
        }
        off += l.len();
    }
    src.len()
}

/// The span of the `nth`-arm occurrence of `"name"` in the text (best effort).
/// Every JSON string of `src` by its raw content (between the quotes, escapes as written),
/// with the offsets of its opening quotes in text order.
fn quoted_strings(src: &str) -> std::collections::HashMap<&str, Vec<usize>> {
    let mut strings: std::collections::HashMap<&str, Vec<usize>> = std::collections::HashMap::new();
    let bytes = src.as_bytes();
    let mut i = 0;
    while let Some(open) = memchr::memchr(b'"', bytes.get(i..).unwrap_or(&[])).map(|o| i + o) {
        let mut j = open + 1;
        while j < bytes.len() && bytes[j] != b'"' {
            j += if bytes[j] == b'\\' { 2 } else { 1 };
        }
        if let Some(content) = src.get(open + 1..j.min(bytes.len())) {
            strings.entry(content).or_default().push(open);
        }
        i = j + 1;
    }
    strings
}

/// The span of the `nth` occurrence of the string `name` (the last one when there are fewer).
fn find_quoted(strings: &std::collections::HashMap<&str, Vec<usize>>, name: &str, nth: usize) -> Span {
    let hits = strings.get(name).map_or(&[][..], Vec::as_slice);
    hits.get(nth.min(hits.len().saturating_sub(1))).map_or(Span::new(0, 0), |&i| Span::new(i, i + name.len() + 2))
}

#[cfg(test)]
mod tests;
