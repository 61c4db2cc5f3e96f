//! The robot command a motion or tool state sends when it is entered: setpoints resolved
//! against the programmed pose, offsets, speeds and the motion's nominal duration.

#[allow(clippy::wildcard_imports)]
use super::*;

/// The robot command for entering a motion or tool state, and the nominal duration of the
/// motion (s, 0 when unknown).
pub(super) fn command_for(st: &NetState, programmed: &mut Pose, home: &Pose, speed: f64, opts: &RunOptions) -> Option<(RobotCommand, f64)> {
    let cmd = st.command?;
    let goal = |programmed: &Pose| {
        let mut g = *programmed;
        if let Some(c) = &st.control {
            for (i, sp) in c.setpoint.iter().enumerate() {
                if sp.mode == ControlMode::Position {
                    if let Some(x) = g.get_mut(i) {
                        *x = sp.value;
                    }
                }
            }
        }
        g
    };
    let nominal = |from: &Pose, to: &Pose| {
        let d = ((to[0] - from[0]).powi(2) + (to[1] - from[1]).powi(2) + (to[2] - from[2]).powi(2)).sqrt();
        if speed > 0.0 {
            d / speed
        } else {
            0.0
        }
    };
    Some(match cmd {
        Command::LinearMotion | Command::OffsetMotion | Command::ToolOffsetMotion => {
            let g = goal(programmed);
            let t = nominal(programmed, &g);
            *programmed = g;
            (RobotCommand::MoveLinear { target: g, speed }, t)
        }
        Command::CollisionOffsetMotion => {
            let g = goal(programmed);
            let mut offset = [0.0; 6];
            for (o, (a, b)) in offset.iter_mut().zip(g.iter().zip(programmed.iter())) {
                *o = a - b;
            }
            let t = nominal(programmed, &g);
            *programmed = g;
            let c = RobotCommand::MoveUntilContact {
                offset,
                frame: OffsetFrame::Task,
                speed,
                force_limit: opts.collision_force,
                retract: opts.collision_retract,
            };
            (c, t)
        }
        Command::HomeMotion => {
            let t = nominal(programmed, home);
            *programmed = *home;
            (RobotCommand::Home { speed }, t)
        }
        Command::IdleState => (RobotCommand::Idle, 0.0),
        Command::ForceMotion => {
            let mut value = *programmed;
            let mut mode = [ControlMode::Unused; 6];
            if let Some(c) = &st.control {
                for (i, sp) in c.setpoint.iter().enumerate() {
                    if let (Some(v), Some(m)) = (value.get_mut(i), mode.get_mut(i)) {
                        *m = sp.mode;
                        if sp.mode != ControlMode::Unused {
                            *v = sp.value;
                        }
                    }
                }
            }
            for (i, m) in mode.iter().enumerate() {
                if *m == ControlMode::Position {
                    if let (Some(p), Some(v)) = (programmed.get_mut(i), value.get(i)) {
                        *p = *v;
                    }
                }
            }
            (RobotCommand::ForceControl { setpoint: Setpoint { value, mode }, speed }, 0.0)
        }
        Command::SpiralMotion => {
            let sp = st.spiral?;
            let mut value = *programmed;
            let mut mode = [ControlMode::Unused; 6];
            if let Some(c) = &st.control {
                for (i, s) in c.setpoint.iter().enumerate().skip(2) {
                    if let (Some(v), Some(m)) = (value.get_mut(i), mode.get_mut(i)) {
                        *m = s.mode;
                        if s.mode != ControlMode::Unused {
                            *v = s.value;
                        }
                    }
                }
            }
            let t = crate::sim::spiral::SpiralPath { pitch: sp.pitch, radius: sp.radius }.duration(sp.passes, speed);
            let c = RobotCommand::Spiral { setpoint: Setpoint { value, mode }, pitch: sp.pitch, radius: sp.radius, passes: sp.passes, speed };
            (c, t)
        }
        Command::OpenGripper => (RobotCommand::OpenGripper, 0.0),
        Command::CloseGripper => (RobotCommand::CloseGripper, 0.0),
    })
}

/// A row-major 4x4 matrix as an isometry (the rotation re-orthonormalized).
pub fn matrix_to_iso(m: &Matrix) -> Isometry3<f64> {
    let r = Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix(&r));
    Isometry3::from_parts(Translation3::new(m[3], m[7], m[11]), q)
}
