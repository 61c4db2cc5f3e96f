//! Diagnostics of arm-model loading and validation.

use miette::Diagnostic;
use thiserror::Error;

use crate::span::Span;

/// A problem with an arm model (a cell file's arm section).
#[derive(Debug, Clone, PartialEq, Error, Diagnostic)]
pub enum KinematicsError {
    /// The JSON does not parse into an arm model.
    #[error("arm model does not parse: {message}")]
    #[diagnostic(code(skillc::kinematics::malformed), help("compare with cells/panda_arm.json, which has every field"))]
    Malformed {
        /// The parser's message.
        message: String,
        /// Where the parser stopped.
        #[label("here")]
        location: Span,
    },
    /// A number is NaN or infinite.
    #[error("arm model: {what} is not a finite number")]
    #[diagnostic(code(skillc::kinematics::non_finite), help("every length, angle, mass and limit must be a finite number"))]
    NonFinite {
        /// Which value.
        what: String,
        /// Where it is, when known.
        #[label("this value")]
        location: Span,
    },
    /// A joint's lower limit is not below its upper limit.
    #[error("joint {joint}: limit min {min} is not below max {max}")]
    #[diagnostic(code(skillc::kinematics::bad_limits), help("write limits as [min, max] in radians with min < max"))]
    BadLimits {
        /// 1-based joint number.
        joint: usize,
        /// Given minimum.
        min: f64,
        /// Given maximum.
        max: f64,
        /// Where the limits are, when known.
        #[label("these limits")]
        location: Span,
    },
    /// A link has negative mass.
    #[error("link {link} has negative mass {mass} kg")]
    #[diagnostic(code(skillc::kinematics::negative_mass), help("masses are in kg and at least 0"))]
    NegativeMass {
        /// 1-based link number (8 is the tool).
        link: usize,
        /// Given mass.
        mass: f64,
        /// Where the mass is, when known.
        #[label("this mass")]
        location: Span,
    },
    /// The URDF does not parse.
    #[error("the URDF does not parse: {message}")]
    #[diagnostic(code(skillc::kinematics::urdf_syntax), help("a URDF is XML with a <robot> root holding <link> and <joint> elements (robots/yumi.urdf is one)"))]
    UrdfSyntax {
        /// The parser's message.
        message: String,
        /// The start of the file (the parser keeps no position).
        #[label("in this file")]
        location: Span,
    },
    /// The cell names a base or tip link the URDF does not have.
    #[error("the URDF has no link `{name}` (the arm's {role})")]
    #[diagnostic(code(skillc::kinematics::unknown_link))]
    UnknownLink {
        /// The name given.
        name: String,
        /// `base link` or `tip link`.
        role: String,
        /// "did you mean" or the links there are.
        #[help]
        help: String,
        /// The name in the cell file (the robot element, for a caller without one).
        #[label("no such link in the URDF")]
        location: Span,
    },
    /// The links from the tip to the base are not a serial chain.
    #[error("not a serial chain: {problem}")]
    #[diagnostic(code(skillc::kinematics::not_serial), help("the arm is the chain of joints from the base link down to the tip link: each link on it must be the child of exactly one joint, and the base link must be above the tip"))]
    NotSerial {
        /// What breaks the chain.
        problem: String,
        /// The element where it breaks.
        #[label("here")]
        location: Span,
    },
    /// A joint on the chain is neither revolute, prismatic nor fixed.
    #[error("joint `{joint}` is {kind}: the arm's joints must be revolute or prismatic (or fixed, merged into their links)")]
    #[diagnostic(code(skillc::kinematics::unsupported_joint), help("a continuous joint is a revolute joint without limits: give it type=\"revolute\" and its <limit>; a planar, floating or spherical joint has no joint model here"))]
    UnsupportedJoint {
        /// The joint's name.
        joint: String,
        /// Its type.
        kind: String,
        /// The joint element.
        #[label("this joint")]
        location: Span,
    },
    /// The chain does not have seven movable joints.
    #[error("the chain from the base to the tip has {found} movable joints ({joints}), the joint model needs 7")]
    #[diagnostic(code(skillc::kinematics::joint_count), help("choose the base and tip links of one 7-axis arm (for the YuMi: yumi_body and yumi_link_7_r or yumi_link_7_l)"))]
    JointCount {
        /// How many there are.
        found: usize,
        /// Their names.
        joints: String,
        /// The tip link.
        #[label("tip link")]
        location: Span,
    },
    /// A moving link has no mass properties.
    #[error("link `{link}`, moved by joint `{joint}`, has no <inertial>")]
    #[diagnostic(code(skillc::kinematics::missing_inertial), help("the simulated arm's torques and the force estimate need each moving link's mass, centre of mass and inertia: add an <inertial> with <origin>, <mass> and <inertia>"))]
    MissingInertial {
        /// The link.
        link: String,
        /// The joint that moves it.
        joint: String,
        /// The link element.
        #[label("no <inertial> in this link")]
        location: Span,
    },
    /// A value of the URDF is unusable.
    #[error("{what} {problem}")]
    #[diagnostic(code(skillc::kinematics::urdf_value), help("axes must be non-zero and every number finite; masses are at least 0"))]
    UrdfValue {
        /// Which value.
        what: String,
        /// What is wrong with it.
        problem: String,
        /// The element.
        #[label("here")]
        location: Span,
    },
    /// The cell's joint order does not name the chain's joints.
    #[error("joint order: {problem}")]
    #[diagnostic(code(skillc::kinematics::joint_order))]
    JointOrder {
        /// What is wrong.
        problem: String,
        /// The name in the cell's `jointOrder` it is about, when it is one there.
        name: Option<String>,
        /// "did you mean" or what to do.
        #[help]
        help: String,
        /// The element concerned.
        #[label("here")]
        location: Span,
    },
}

impl KinematicsError {
    /// The value of the cell file this error is about, when it is one (a link or joint
    /// name the cell gives), so that it can be shown there instead of in the URDF.
    pub fn cell_value(&self) -> Option<&str> {
        match self {
            KinematicsError::UnknownLink { name, .. } => Some(name),
            KinematicsError::JointOrder { name: Some(n), .. } => Some(n),
            _ => None,
        }
    }

    /// The same error located at `span` (in another file).
    pub fn at(mut self, span: Span) -> KinematicsError {
        match &mut self {
            KinematicsError::Malformed { location, .. }
            | KinematicsError::NonFinite { location, .. }
            | KinematicsError::BadLimits { location, .. }
            | KinematicsError::NegativeMass { location, .. }
            | KinematicsError::UrdfSyntax { location, .. }
            | KinematicsError::UnknownLink { location, .. }
            | KinematicsError::NotSerial { location, .. }
            | KinematicsError::UnsupportedJoint { location, .. }
            | KinematicsError::JointCount { location, .. }
            | KinematicsError::MissingInertial { location, .. }
            | KinematicsError::UrdfValue { location, .. }
            | KinematicsError::JointOrder { location, .. } => *location = span,
        }
        self
    }
}

/// Long explanations, for `skillc explain`.
pub const EXPLANATIONS: &[(&str, &str)] = &[
    ("skillc::kinematics::malformed", "The arm section of a cell file is JSON with the fields of cells/panda_arm.json: seven modified-DH rows, the flange row, the tool frame, joint limits and link mass properties."),
    ("skillc::kinematics::non_finite", "Forward kinematics and the Jacobian are evaluated every control cycle; a NaN or infinite parameter would silently poison every estimated force, so it is rejected when the model is loaded."),
    ("skillc::kinematics::bad_limits", "Joint limits bound the configurations the simulator and the calibration trajectories visit; an empty range leaves no configuration."),
    ("skillc::kinematics::negative_mass", "Link masses enter the gravity and inertia torques of the simulated arm; a negative mass is physically meaningless."),
    ("skillc::kinematics::urdf_syntax", "A cell arm with `urdf` is read from a URDF file (the ROS robot description format) with the urdf-rs crate; the file must be well-formed URDF XML."),
    ("skillc::kinematics::unknown_link", "The arm is the chain between the cell's `baseLink` and `tipLink`; both must be links of the URDF."),
    ("skillc::kinematics::not_serial", "skillc models an arm as a serial chain: from the tip link up to the base link, every link is the child of exactly one joint. A tree (two arms on one body) is fine as long as base and tip pick one branch."),
    ("skillc::kinematics::unsupported_joint", "Joints on the chain must be revolute or prismatic (they become the arm's axes) or fixed (merged into the neighbouring link). Continuous joints need limits for the simulator's inverse kinematics, so they must be written as revolute with a <limit>."),
    ("skillc::kinematics::joint_count", "The joint model, the force estimator and the RAPID emission are written for 7-axis arms (the thesis robot, the YuMi, the Panda)."),
    ("skillc::kinematics::missing_inertial", "The simulated real arm computes motor torques from link masses and the estimator subtracts the model's gravity and dynamics; a moving link without an <inertial> would silently weigh nothing."),
    ("skillc::kinematics::urdf_value", "A zero joint axis has no direction, and a NaN or infinite number would poison every evaluation of the chain."),
    ("skillc::kinematics::joint_order", "`jointOrder` lists the chain's movable joints in the controller's axis order (ABB numbers the YuMi's arm-angle joint 7, though it is the third along the chain); each joint of the chain must appear exactly once."),
];
