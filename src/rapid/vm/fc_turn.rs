//! The Force Control option's turning and torque instructions: `FCRefRot` (a rotational
//! oscillation about one force-frame axis) and `FCCondTorque` (a torque band), and what
//! they add to `FCRefStart` and `FCCondWaitWhile` (src/rapid/vm/sync.rs).
//!
//! - `FCRefRot Axis, Amplitude, Period;` (Application manual - Force control, RAPID
//!   reference): after `FCRefStart`, the tool turns about `Axis` (FC_ROT_X/Y/Z, an axis of
//!   the force control frame) by `Amplitude * sin(2 pi t / Period)` degrees from where it
//!   stood. The interpreter steers the simulated arm along it: every controller cycle the
//!   force-controlled motion is commanded again with the orientation of the reference at
//!   that time (the position axes, forces and speed unchanged), so the simulated arm
//!   follows the reference as fast as its rotation limit allows.
//! - `FCCondTorque \XMin \XMax \YMin \YMax \ZMin \ZMax, TimeOut;`: the torque condition, of
//!   the form of `FCCondForce`. `FCCondWaitWhile` waits while every condition set up holds:
//!   the force inside its band and the torque inside its own, in force-frame axes; the
//!   first to fail ends the wait. Its timeout is the shortest of the conditions'.

use nalgebra::{Unit, UnitQuaternion, Vector3};

use super::ast::Pos;
use super::eval::Args;
use super::exec::{Fault, Frame, Task};
use crate::controller::{RobotCommand, Setpoint};

/// A rotation reference: axis 0-2 of the force frame, amplitude (deg), period (s).
pub type RotRef = (usize, f64, f64);

/// The started reference motion, for steering a rotation reference each cycle.
#[derive(Debug, Clone, Copy)]
pub struct Started {
    /// The force-controlled motion as first commanded (force frame).
    pub setpoint: Setpoint,
    /// Its speed, mm/s.
    pub speed: f64,
    /// Controller time of FCRefStart, s.
    pub at: f64,
    /// The tool's orientation in the force frame at FCRefStart.
    pub rot0: UnitQuaternion<f64>,
}

/// Every condition of `FCCondWaitWhile`: per wrench dim (Fx..Tz) its band, and the
/// shortest timeout; `None` when neither FCCondForce nor FCCondTorque was given.
pub fn conditions(force: Option<([f64; 3], [f64; 3], f64)>, torque: Option<([f64; 3], [f64; 3], f64)>) -> Option<([f64; 6], [f64; 6], f64)> {
    if force.is_none() && torque.is_none() {
        return None;
    }
    let mut lo = [f64::NEG_INFINITY; 6];
    let mut hi = [f64::INFINITY; 6];
    let mut t = f64::INFINITY;
    for (off, c) in [(0, force), (3, torque)] {
        if let Some((l, h, timeout)) = c {
            lo[off..off + 3].copy_from_slice(&l);
            hi[off..off + 3].copy_from_slice(&h);
            t = t.min(timeout);
        }
    }
    Some((lo, hi, t))
}

/// The rotation reference's orientation after `t` seconds: the start orientation turned
/// about the force-frame axis by `amplitude * sin(2 pi t / period)`.
pub fn orientation(rot: RotRef, rot0: &UnitQuaternion<f64>, t: f64) -> UnitQuaternion<f64> {
    let (axis, amplitude, period) = rot;
    let angle = if period > 0.0 { amplitude * (2.0 * std::f64::consts::PI * t / period).sin() } else { 0.0 };
    let a = match axis {
        0 => Vector3::x(),
        1 => Vector3::y(),
        _ => Vector3::z(),
    };
    UnitQuaternion::from_axis_angle(&Unit::new_normalize(a), angle.to_radians()) * rot0
}

impl<'w> Task<'w> {
    /// `FCRefRot Axis, Amplitude, Period;`
    pub fn fc_ref_rot(&mut self, f: &mut Frame, a: &Args<'_>, pos: Pos) -> Result<RotRef, Fault> {
        let mut arg = |k: usize, what: &str, help: &str| -> Result<f64, Fault> {
            let e = a.req(k).ok_or_else(|| self.fatal(pos, format!("FCRefRot needs {what}"), help))?;
            self.num(f, e)
        };
        let axis = arg(0, "an axis", "FC_ROT_X, FC_ROT_Y or FC_ROT_Z")?;
        let amplitude = arg(1, "an amplitude", "pass degrees")?;
        let period = arg(2, "a period", "pass seconds")?;
        if !(1.0..=3.0).contains(&axis) || axis.fract() != 0.0 {
            return Err(self.fatal(pos, format!("FCRefRot axis {axis}"), "FC_ROT_X, FC_ROT_Y or FC_ROT_Z"));
        }
        if !(period.is_finite() && period > 0.0 && amplitude.is_finite()) {
            return Err(self.fatal(pos, format!("FCRefRot amplitude {amplitude}, period {period}"), "a finite amplitude and a positive period"));
        }
        Ok((axis as usize - 1, amplitude, period))
    }

    /// `FCCondTorque \XMin .. \ZMax, TimeOut;`: the band and the timeout.
    pub fn fc_cond_torque(&mut self, f: &mut Frame, a: &Args<'_>, pos: Pos) -> Result<([f64; 3], [f64; 3], f64), Fault> {
        let mut lo = [f64::NEG_INFINITY; 3];
        let mut hi = [f64::INFINITY; 3];
        for (k, (mn, mx)) in [("xmin", "xmax"), ("ymin", "ymax"), ("zmin", "zmax")].iter().enumerate() {
            if let Some(e) = a.get(mn) {
                lo[k] = self.num(f, e)?;
            }
            if let Some(e) = a.get(mx) {
                hi[k] = self.num(f, e)?;
            }
        }
        let e = a.req(0).ok_or_else(|| self.fatal(pos, "FCCondTorque needs a timeout", "pass the timeout in s"))?;
        let t = self.num(f, e)?;
        Ok((lo, hi, t))
    }

    /// One cycle of a started rotation reference: the motion commanded again with the
    /// reference's orientation now.
    pub fn fc_steer(&mut self, u: usize, pos: Pos) -> Result<(), Fault> {
        let (Some(rot), Some(s)) = (self.fc.rot, self.fc.reference) else { return Ok(()) };
        let now = self.world.borrow().time();
        let q = orientation(rot, &s.rot0, now - s.at);
        let (rx, ry, rz) = q.euler_angles();
        let mut setpoint = s.setpoint;
        setpoint.value[3] = rx.to_degrees();
        setpoint.value[4] = ry.to_degrees();
        setpoint.value[5] = rz.to_degrees();
        let unit = self.world.borrow().units[u].id;
        let id = self.command(unit, RobotCommand::ForceControl { setpoint, speed: s.speed }, pos)?;
        self.fc.started = Some(id);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_first_quarter_period_turns_from_the_start_to_the_amplitude() {
        let rot0 = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0);
        let rot = (2, 60.0, 8.0);
        let at = |t: f64| {
            let q = orientation(rot, &rot0, t);
            rot0.rotation_to(&q).angle().to_degrees() * rot0.rotation_to(&q).axis().map_or(1.0, |a| a.z.signum())
        };
        assert!(at(0.0).abs() < 1e-9);
        assert!((at(2.0) - 60.0).abs() < 1e-9, "{}", at(2.0));
        // sin(pi/4) of the amplitude after an eighth of the period, and monotone before.
        assert!((at(1.0) - 60.0 * std::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9);
        let mut last = -1.0;
        for k in 0..=20 {
            let v = at(k as f64 * 0.1);
            assert!(v > last, "monotone in the first quarter: {v} after {last}");
            last = v;
        }
        // The way back: after half a period the tool is at its start angle again.
        assert!(at(4.0).abs() < 1e-6);
    }

    #[test]
    fn every_condition_bounds_the_wait_and_the_shortest_timeout_ends_it() {
        let force = ([-1.0, -2.0, -3.0], [1.0, 2.0, 3.0], 5.0);
        let torque = ([f64::NEG_INFINITY; 3], [0.1, 0.2, 0.3], 2.0);
        let (lo, hi, t) = conditions(Some(force), Some(torque)).expect("conditions");
        assert_eq!(lo[..3], [-1.0, -2.0, -3.0]);
        assert_eq!(hi[3..], [0.1, 0.2, 0.3]);
        assert!(lo[5].is_infinite());
        assert_eq!(t, 2.0);
        let (lo, hi, t) = conditions(None, Some(torque)).expect("a torque condition alone");
        assert!(lo[2].is_infinite() && hi[2].is_infinite());
        assert_eq!(t, 2.0);
        assert!(conditions(None, None).is_none());
    }
}
