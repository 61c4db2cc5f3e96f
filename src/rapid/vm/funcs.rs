//! The built-in functions (technical reference manual, "Functions"): arithmetic and
//! trigonometry (degrees), frames and orientations (EulerZYX, OrientZYX, PoseMult, PoseInv,
//! Offs, RelTool), positions read back (CRobT, CJointT, CalcRobT), signals, test signals,
//! clocks and FCGetForce. Angles of the trigonometric functions and of EulerZYX/OrientZYX
//! are degrees.

use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::ast::Pos;
use super::builtins::{errno, Func};
use super::code::{Arg, Expr, PExpr, Root};
use super::eval::{iso_of, joint_target, joint_values, quat_of, with_iso, Args};
use super::exec::{Fault, Frame, Task};
use super::value::{self, Opaque, Value, POSE, ROBTARGET};

fn zyx(z: f64, y: f64, x: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_euler_angles(x.to_radians(), y.to_radians(), z.to_radians())
}

impl<'w> Task<'w> {
    fn arg_num(&mut self, f: &mut Frame, a: &Args, i: usize, pos: Pos) -> Result<f64, Fault> {
        let e = a.req(i).ok_or_else(|| self.fatal(pos, format!("argument {} is missing", i + 1), "pass every required argument"))?;
        self.num(f, e)
    }

    fn arg(&mut self, f: &mut Frame, a: &Args, i: usize, pos: Pos) -> Result<Value, Fault> {
        let e = a.req(i).ok_or_else(|| self.fatal(pos, format!("argument {} is missing", i + 1), "pass every required argument"))?;
        self.eval(f, e)
    }

    fn opt_value(&mut self, f: &mut Frame, a: &Args, name: &str) -> Result<Option<Value>, Fault> {
        match a.get(name) {
            Some(e) => Ok(Some(self.eval(f, e)?)),
            None => Ok(None),
        }
    }

    pub(super) fn func(&mut self, f: &mut Frame, func: Func, args: &[Arg], pos: Pos) -> Result<Value, Fault> {
        let a = Args::of(args);
        let deg = |v: f64| v.to_degrees();
        Ok(match func {
            Func::Abs => Value::Num(self.arg_num(f, &a, 0, pos)?.abs()),
            Func::Sqrt => {
                let v = self.arg_num(f, &a, 0, pos)?;
                if v < 0.0 {
                    return Err(self.raise(errno::ERR_ARGVALERR, pos, format!("Sqrt of {v}")));
                }
                Value::Num(v.sqrt())
            }
            Func::Sin => Value::Num(self.arg_num(f, &a, 0, pos)?.to_radians().sin()),
            Func::Cos => Value::Num(self.arg_num(f, &a, 0, pos)?.to_radians().cos()),
            Func::Tan => Value::Num(self.arg_num(f, &a, 0, pos)?.to_radians().tan()),
            Func::ASin | Func::ACos => {
                let v = self.arg_num(f, &a, 0, pos)?;
                if !(-1.0..=1.0).contains(&v) {
                    return Err(self.raise(errno::ERR_ARGVALERR, pos, format!("{func:?} of {v}")));
                }
                Value::Num(deg(if func == Func::ASin { v.asin() } else { v.acos() }))
            }
            Func::ATan => Value::Num(deg(self.arg_num(f, &a, 0, pos)?.atan())),
            Func::ATan2 => {
                let y = self.arg_num(f, &a, 0, pos)?;
                let x = self.arg_num(f, &a, 1, pos)?;
                Value::Num(deg(y.atan2(x)))
            }
            Func::Exp => Value::Num(self.arg_num(f, &a, 0, pos)?.exp()),
            Func::Pow => {
                let b = self.arg_num(f, &a, 0, pos)?;
                let e = self.arg_num(f, &a, 1, pos)?;
                Value::Num(b.powf(e))
            }
            Func::Round | Func::Trunc => {
                let v = self.arg_num(f, &a, 0, pos)?;
                let d = match self.opt_value(f, &a, "dec")? {
                    Some(Value::Num(d)) => d,
                    _ => 0.0,
                };
                let k = 10f64.powf(d);
                Value::Num(if func == Func::Round { (v * k).round() / k } else { (v * k).trunc() / k })
            }
            Func::EulerZYX => {
                let o = self.arg(f, &a, 0, pos)?;
                let q = value::nums(&o).filter(|q| q.len() == 4).ok_or_else(|| self.fatal(pos, "EulerZYX needs an orient", "pass an orient"))?;
                let (rx, ry, rz) = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3])).euler_angles();
                Value::Num(deg(if a.has("x") {
                    rx
                } else if a.has("y") {
                    ry
                } else if a.has("z") {
                    rz
                } else {
                    return Err(self.fatal(pos, "EulerZYX needs one of \\X, \\Y, \\Z", "say which angle"));
                }))
            }
            Func::OrientZYX => {
                let z = self.arg_num(f, &a, 0, pos)?;
                let y = self.arg_num(f, &a, 1, pos)?;
                let x = self.arg_num(f, &a, 2, pos)?;
                value::orient(quat_of(&zyx(z, y, x)))
            }
            Func::NOrient => {
                let o = self.arg(f, &a, 0, pos)?;
                let q = value::nums(&o).unwrap_or_default();
                let u = UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]));
                value::orient(quat_of(&u))
            }
            Func::Offs => {
                let p = self.arg(f, &a, 0, pos)?;
                let d = [self.arg_num(f, &a, 1, pos)?, self.arg_num(f, &a, 2, pos)?, self.arg_num(f, &a, 3, pos)?];
                let iso = iso_of(&p).ok_or_else(|| self.fatal(pos, "Offs needs a robtarget", "pass a robtarget"))?;
                let t = iso.translation.vector + Vector3::new(d[0], d[1], d[2]);
                with_iso(p, &Isometry3::from_parts(Translation3::from(t), iso.rotation))
            }
            Func::RelTool => {
                let p = self.arg(f, &a, 0, pos)?;
                let d = Vector3::new(self.arg_num(f, &a, 1, pos)?, self.arg_num(f, &a, 2, pos)?, self.arg_num(f, &a, 3, pos)?);
                let mut r = UnitQuaternion::identity();
                // \Rx, then \Ry, then \Rz about the tool's axes (RelTool, "Arguments").
                for k in ["rx", "ry", "rz"] {
                    if let Some(Value::Num(v)) = self.opt_value(f, &a, k)? {
                        let axis = match k {
                            "rx" => Vector3::x_axis(),
                            "ry" => Vector3::y_axis(),
                            _ => Vector3::z_axis(),
                        };
                        r *= UnitQuaternion::from_axis_angle(&axis, v.to_radians());
                    }
                }
                let iso = iso_of(&p).ok_or_else(|| self.fatal(pos, "RelTool needs a robtarget", "pass a robtarget"))?;
                let t = iso.translation.vector + iso.rotation * d;
                with_iso(p, &Isometry3::from_parts(Translation3::from(t), iso.rotation * r))
            }
            Func::PoseMult | Func::PoseInv | Func::PoseVect => {
                let p1 = self.arg(f, &a, 0, pos)?;
                let i1 = iso_of(&p1).ok_or_else(|| self.fatal(pos, "a pose is expected", "pass a pose"))?;
                match func {
                    Func::PoseInv => with_iso(Ty0::pose(), &i1.inverse()),
                    Func::PoseMult => {
                        let p2 = self.arg(f, &a, 1, pos)?;
                        let i2 = iso_of(&p2).ok_or_else(|| self.fatal(pos, "a pose is expected", "pass a pose"))?;
                        with_iso(Ty0::pose(), &(i1 * i2))
                    }
                    _ => {
                        let v = value::nums(&self.arg(f, &a, 1, pos)?).unwrap_or_default();
                        let p = i1 * nalgebra::Point3::new(v[0], v[1], v[2]);
                        value::pos([p.x, p.y, p.z])
                    }
                }
            }
            Func::VectMagn => {
                let v = value::nums(&self.arg(f, &a, 0, pos)?).unwrap_or_default();
                Value::Num(v.iter().map(|x| x * x).sum::<f64>().sqrt())
            }
            Func::NumToStr => {
                let v = self.arg_num(f, &a, 0, pos)?;
                let d = self.arg_num(f, &a, 1, pos)?.clamp(0.0, 16.0) as usize;
                Value::Str(format!("{v:.d$}").into())
            }
            Func::Present => {
                let Some(PExpr { e: Expr::Data(Root::Local(s)), .. }) = a.req(0) else {
                    return Err(self.fatal(pos, "Present needs an optional parameter", "pass the parameter's name"));
                };
                Value::Bool(f.present.get(*s as usize).copied().unwrap_or(false))
            }
            Func::Dim => {
                let v = self.arg(f, &a, 0, pos)?;
                let n = self.arg_num(f, &a, 1, pos)? as usize;
                let mut cur = &v;
                for _ in 1..n {
                    cur = match cur {
                        Value::Arr(e) if !e.is_empty() => &e[0],
                        _ => return Err(self.raise(errno::ERR_OUTOFBND, pos, "Dim of a dimension the array lacks")),
                    };
                }
                match cur {
                    Value::Arr(e) => Value::Num(e.len() as f64),
                    _ => return Err(self.raise(errno::ERR_OUTOFBND, pos, "Dim of a dimension the array lacks")),
                }
            }
            Func::GetTaskName => Value::Str(self.name.as_str().into()),
            Func::CRobT | Func::CPos => {
                let tool = self.opt_value(f, &a, "tool")?;
                let wobj = self.opt_value(f, &a, "wobj")?;
                let (tool, wobj) = (tool.unwrap_or_else(|| super::builtins::constant("tool0").expect("tool0")), wobj.unwrap_or_else(|| super::builtins::constant("wobj0").expect("wobj0")));
                let iso = self.tcp_in(&tool, &wobj, pos)?;
                let t = iso.translation.vector;
                if func == Func::CPos {
                    value::pos([t.x, t.y, t.z])
                } else {
                    let mut rt = ROBTARGET_DEFAULT.with(|d| d.clone());
                    rt = with_iso(rt, &iso);
                    self.with_arm_angle(rt)
                }
            }
            Func::CJointT => {
                let unit = match self.opt_value(f, &a, "taskname")? {
                    Some(Value::Str(t)) => self.world.borrow().unit_of_task(&t),
                    _ => self.world.borrow().task_unit(self.index),
                };
                let unit = unit.ok_or_else(|| self.fatal(pos, "CJointT in a task without a mechanical unit", "give \\TaskName of a motion task"))?;
                let q = self.world.borrow().joints_deg(unit).ok_or_else(|| self.fatal(pos, "the controller has no joint model for this arm", "use a cell with an arm model"))?;
                joint_target(&q)
            }
            Func::CalcRobT => {
                let jt = self.arg(f, &a, 0, pos)?;
                let tool = self.arg(f, &a, 1, pos)?;
                let wobj = self.opt_value(f, &a, "wobj")?.unwrap_or_else(|| super::builtins::constant("wobj0").expect("wobj0"));
                let q = joint_values(&jt).ok_or_else(|| self.fatal(pos, "CalcRobT needs a jointtarget", "pass a jointtarget"))?;
                let unit = self.world.borrow().task_unit(self.index).ok_or_else(|| self.fatal(pos, "CalcRobT in a task without a mechanical unit", "call it in a motion task"))?;
                let phys = self.world.borrow().forward(unit, &q).ok_or_else(|| self.fatal(pos, "the controller has no kinematics for this arm", "use a cell with an arm model"))?;
                let iso = self.world.borrow().convert(unit, &phys, &tool, &wobj).ok_or_else(|| self.fatal(pos, "a tool or work object that is not a frame", "check tooldata and wobjdata"))?;
                let rt = with_iso(ROBTARGET_DEFAULT.with(|d| d.clone()), &iso);
                self.with_arm_angle(rt)
            }
            Func::TestSignRead => {
                let ch = self.arg_num(f, &a, 0, pos)?;
                let v = self.world.borrow().test_signal(ch as i64);
                match v {
                    Some(v) => Value::Num(v),
                    None => return Err(self.raise(errno::ERR_NO_TESTSIGN, pos, format!("TestSignRead of channel {ch}, which no TestSignDefine defined"))),
                }
            }
            Func::AInput | Func::DInput | Func::DOutput => {
                let s = self.arg(f, &a, 0, pos)?;
                let Value::Opaque(Opaque::Signal, h) = s else {
                    return Err(self.fatal(pos, "a signal is expected", "pass a signal the controller defines"));
                };
                let v = self.world.borrow().signal(h);
                Value::Num(v)
            }
            Func::ClkRead => {
                let c = self.arg(f, &a, 0, pos)?;
                let Value::Opaque(Opaque::Clock, _) = c else {
                    return Err(self.fatal(pos, "ClkRead needs a clock", "pass a clock variable"));
                };
                let key = self.clock_key(f, a.req(0).expect("checked by arg"), pos)?;
                Value::Num(self.world.borrow().clock_read(key))
            }
            Func::FcGetForce => {
                let unit = self.world.borrow().task_unit(self.index).ok_or_else(|| self.fatal(pos, "FCGetForce in a task without a mechanical unit", "call it in a motion task"))?;
                let w = self.world.borrow().fc_force(unit);
                value::rec(&value::FCFORCEVECTOR, w.iter().map(|v| Value::Num(*v)).collect())
            }
        })
    }

    /// The identity of a clock datum: the task and the data name's slot.
    pub fn clock_key(&mut self, _f: &mut Frame, e: &PExpr, pos: Pos) -> Result<super::world::ClockKey, Fault> {
        use super::world::ClockKey;
        match &e.e {
            Expr::Data(Root::Task(s)) => Ok(ClockKey::Task(self.index, *s)),
            Expr::Data(Root::Pers(s)) => Ok(ClockKey::Pers(*s)),
            Expr::Data(Root::Local(s)) => Ok(ClockKey::Local(self.index, *s, self.at.0)),
            _ => Err(self.fatal(pos, "a clock must be a data name", "pass a clock variable")),
        }
    }

    /// The TCP of `tool` in `wobj` now.
    pub fn tcp_in(&mut self, tool: &Value, wobj: &Value, pos: Pos) -> Result<Isometry3<f64>, Fault> {
        let unit = self.world.borrow().task_unit(self.index).ok_or_else(|| self.fatal(pos, "a robot position in a task without a mechanical unit", "read positions in a motion task"))?;
        let phys = self.world.borrow().tcp_world(unit);
        self.world.borrow().convert(unit, &phys, tool, wobj).ok_or_else(|| self.fatal(pos, "a tool or work object that is not a frame", "check tooldata and wobjdata"))
    }

    fn with_arm_angle(&self, mut rt: Value) -> Value {
        let angle = self.world.borrow().task_unit(self.index).and_then(|u| self.world.borrow().arm_angle(u));
        if let (Value::Rec(_, f), Some(a)) = (&mut rt, angle) {
            if let Value::Rec(_, e) = &mut f[3] {
                e[0] = Value::Num(a);
            }
        }
        // every arm has a spindle axis b (src/rapid/vm/spindle.rs)
        let spindle = self.world.borrow().task_unit(self.index).map(|u| self.world.borrow().spindle_now(u));
        if let (Value::Rec(_, f), Some(s)) = (&mut rt, spindle) {
            if let Value::Rec(_, e) = &mut f[3] {
                e[1] = Value::Num(s);
            }
        }
        rt
    }
}

thread_local! {
    static ROBTARGET_DEFAULT: Value = {
        let mut v = super::value::Ty::Rec(&ROBTARGET).default_value();
        if let Value::Rec(_, f) = &mut v {
            f[1] = value::orient([1.0, 0.0, 0.0, 0.0]);
            if let Value::Rec(_, e) = &mut f[3] {
                for x in e.iter_mut() {
                    *x = Value::Num(9e9);
                }
            }
        }
        v
    };
}

struct Ty0;
impl Ty0 {
    fn pose() -> Value {
        super::value::Ty::Rec(&POSE).default_value()
    }
}
