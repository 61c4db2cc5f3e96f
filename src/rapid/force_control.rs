//! The `--target force-control` motions: a force-terminated or force-controlled motion
//! becomes an `FCAct` ... `FCDeact` block (Force Control option). The reference moves along
//! at most one task-frame axis (`FCRefLine`); forces in force-mode dims are `FCRefForce`
//! references; the exits' thresholds become the `FCCondForce` band that
//! `FCCondWaitWhile` waits inside.

use super::format::num;
use super::model::StateVec;
use super::writer::Writer;
use crate::dims::NDIMS;
use crate::ir::ControlMode;

/// The fields of `fv_cur` (an `fcforcevector`) for Fx Fy Fz Tx Ty Tz.
pub const FIELDS: [&str; 6] = ["fv_cur.xforce", "fv_cur.yforce", "fv_cur.zforce", "fv_cur.xtorque", "fv_cur.ytorque", "fv_cur.ztorque"];

/// One force-controlled motion.
#[derive(Debug)]
pub struct FcMotion<'a> {
    /// Tool data name.
    pub tool: &'a str,
    /// Load data name (for `FCCalib`).
    pub load: &'a str,
    /// Work object (task frame) name.
    pub wobj: &'a str,
    /// Speed along the reference line (mm/s).
    pub speed: f64,
    /// The setpoint side of the controlling node.
    pub setpoint: &'a StateVec,
    /// The other side (where the motion starts).
    pub other: &'a StateVec,
    /// Control mode per dim.
    pub modes: &'a [ControlMode; NDIMS],
    /// Wrench band (Fx..Tz) the motion runs inside; infinite where unbounded.
    pub band: ([f64; 6], [f64; 6]),
    /// Peak rate of a turn (deg/s, `Options::turn_speed`).
    pub turn_speed: f64,
}

fn limit(v: f64) -> String {
    if v.is_finite() {
        num(v)
    } else if v > 0.0 {
        "9E+09".into()
    } else {
        "-9E+09".into()
    }
}

/// Writes the FC block, or says what the option cannot express.
pub fn motion(w: &mut Writer, m: &FcMotion) -> Result<(), String> {
    let (lo, hi) = m.band;
    if (9..12).any(|i| m.modes[i] == ControlMode::Force) {
        return Err("a torque setpoint".into());
    }
    let mut line_axis = None;
    let turn = super::emit::turn::FcTurn::of(&super::emit::turn::turn_of(m.setpoint, m.other, m.modes), m.turn_speed)?;
    for i in 0..3 {
        if m.modes[i] != ControlMode::Position {
            continue;
        }
        let d = m.setpoint.value[i] - m.other.value[i];
        if d.abs() <= 1e-9 {
            continue;
        }
        if line_axis.is_some() {
            return Err("a force-controlled motion along more than one task-frame axis".into());
        }
        line_axis = Some((i, d));
    }
    // With a turn the wait ends with it (a quarter period of FCRefRot); a line beside the
    // turn is stretched or the turn slowed, so that both end at the same time. The times
    // are planned on the template's distance (from the node's start to its setpoint).
    let line_time = line_axis.map(|(_, d): (usize, f64)| d.abs() / m.speed.max(1e-6));
    let (timeout, line_speed, turn) = match (line_time, turn) {
        (Some(lt), Some(t)) => {
            let dur = lt.max(t.duration());
            let dist = line_axis.map_or(0.0, |(_, d)| d.abs());
            (dur, dist / dur.max(1e-6), Some(super::emit::turn::FcTurn { period: 4.0 * dur, ..t }))
        }
        (None, Some(t)) => (t.duration(), m.speed, Some(t)),
        (Some(lt), None) => (lt * 1.5 + 2.0, m.speed, None),
        (None, None) => (10.0, m.speed, None),
    };
    // A position setpoint is an absolute task-frame value (as `p_cur.trans.z := 38;` on
    // RobotWare), and the motion before may have ended elsewhere than its template's end
    // (a descent stopped by the first contact): the line runs from where the arm is, so
    // its distance is measured when the block starts, not planned.
    if line_axis.is_some() {
        w.line_fmt(format_args!("p_cur := CRobT(\\Tool:={} \\WObj:={});", m.tool, m.wobj));
    }
    w.line_fmt(format_args!("FCCalib {};", m.load));
    w.line_fmt(format_args!("FCAct {} \\WObj:={};", m.tool, m.wobj));
    let refs: Vec<String> = (6..9)
        .filter(|i| m.modes[*i] == ControlMode::Force)
        .map(|i| format!("\\F{}:={}", ["x", "y", "z"][i - 6], num(m.setpoint.value[i])))
        .collect();
    if !refs.is_empty() {
        w.line_fmt(format_args!("FCRefForce {};", refs.join(" ")));
    }
    if let Some((i, _)) = line_axis {
        let axis = ["x", "y", "z"][i];
        w.line_fmt(format_args!("FCRefLine FC_LIN_{}, {} - p_cur.trans.{axis}, {};", axis.to_ascii_uppercase(), num(m.setpoint.value[i]), num(line_speed)));
    }
    if let Some(t) = &turn {
        t.write(w);
    }
    let conds: Vec<String> = (0..3)
        .map(|k| {
            let a = ["X", "Y", "Z"][k];
            format!("\\{a}Min:={} \\{a}Max:={}", limit(lo[k]), limit(hi[k]))
        })
        .collect();
    w.line_fmt(format_args!("FCCondForce {}, {};", conds.join(" "), num(timeout.min(1e6))));
    super::emit::turn::write_torque_condition(w, &lo, &hi, timeout);
    w.line("FCRefStart;");
    w.line("FCCondWaitWhile;");
    // The force that left the band, read before the stop: once the arm holds, the contact
    // relaxes (and the sensor's noise is drawn anew), and a reading taken then can fall back
    // inside the threshold that ended the wait, so the exit it stands for would not fire.
    w.line_fmt(format_args!("fv_cur := FCGetForce(\\Tool:={} \\WObj:={} \\ContactForce);", m.tool, m.wobj));
    w.line("FCRefStop;");
    w.line("FCDeact;");
    Ok(())
}
