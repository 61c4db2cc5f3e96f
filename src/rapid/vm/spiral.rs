//! `FCRefSpiral` (Force Control option): a spiral reference movement in a plane of the force
//! control frame, `FCRefSpiral PlaneDir, Radius, Speed, NoOfRev;` with the plane
//! `FC_PLANE_XY` (the only one the interpreter runs), the largest radius in mm, the speed
//! along the path in mm/s and the number of revolutions from the centre to that radius
//! (docs/rapid-vm.md). `FCRefStart` then runs it as the simulator's spiral motion
//! ([`crate::sim::spiral`]) from where the arm stands, the force references held.

use super::ast::Pos;
use super::eval::Args;
use super::exec::{Fault, Frame, Task};
use crate::controller::{RobotCommand, Setpoint};

impl Task<'_> {
    /// Reads the arguments of `FCRefSpiral`: (radius, speed, revolutions).
    pub fn fc_ref_spiral(&mut self, f: &mut Frame, a: &Args<'_>, pos: Pos) -> Result<(f64, f64, f64), Fault> {
        let mut arg = |t: &mut Self, k: usize, what: &str, hint: &str| -> Result<f64, Fault> {
            let e = a.req(k).ok_or_else(|| t.fatal(pos, format!("FCRefSpiral needs {what}"), hint.to_string()))?;
            t.num(f, e)
        };
        let plane = arg(self, 0, "a plane", "FC_PLANE_XY")?;
        let radius = arg(self, 1, "a radius", "pass mm")?;
        let speed = arg(self, 2, "a speed", "pass mm/s")?;
        let revs = arg(self, 3, "a number of revolutions", "pass the revolutions out to the radius")?;
        if plane != 1.0 {
            return Err(self.fatal(pos, format!("FCRefSpiral plane {plane}"), "the interpreter runs spirals in FC_PLANE_XY"));
        }
        if !(radius.is_finite() && radius > 0.0 && speed.is_finite() && speed > 0.0 && revs.is_finite() && revs >= 1.0) {
            return Err(self.fatal(pos, format!("FCRefSpiral radius {radius}, speed {speed}, revolutions {revs}"), "radius and speed > 0, at least one revolution"));
        }
        Ok((radius, speed, revs))
    }
}

/// The controller command of a started spiral reference: one pass out to the radius, the
/// radius growing by radius / revolutions per turn.
pub fn command((radius, speed, revs): (f64, f64, f64), setpoint: Setpoint) -> RobotCommand {
    RobotCommand::Spiral { setpoint, pitch: radius / revs, radius, passes: 1, speed }
}
