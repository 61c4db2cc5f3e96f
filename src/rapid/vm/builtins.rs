//! The built-in instructions, functions and constants of the subset, by name (technical
//! reference manual - RAPID Instructions, Functions and Data types). A call of any other
//! routine that the program does not define is a load error, never skipped.

use std::rc::Rc;

use super::value::{self, Opaque, Value, SPEEDDATA, TOOLDATA, WOBJDATA, ZONEDATA};

/// Built-in instructions (procedure calls).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Instr {
    MoveL,
    MoveJ,
    MoveAbsJ,
    SearchL,
    StopMove,
    StartMove,
    WaitTime,
    WaitUntil,
    WaitSyncTask,
    SyncMoveOn,
    SyncMoveOff,
    TestSignDefine,
    TestSignReset,
    SetDO,
    WaitDI,
    ClkReset,
    ClkStart,
    ClkStop,
    TPWrite,
    ErrWrite,
    BookErrNo,
    ResetRetryCount,
    ConfL,
    ConfJ,
    SingArea,
    Stop,
    GripIn,
    GripOut,
    GripInit,
    FcCalib,
    FcAct,
    FcDeact,
    FcRefForce,
    FcRefLine,
    FcRefSpiral,
    FcCondForce,
    FcRefStart,
    FcRefStop,
    FcCondWaitWhile,
    FcRefRot,
    FcCondTorque,
}

impl Instr {
    /// True for an instruction that can suspend its task until a later controller cycle: a
    /// move, a wait, a rendezvous, a gripper motion, and the Force Control instructions
    /// (whose references run over cycles). The others complete within the statement.
    pub fn waits(self) -> bool {
        use Instr::*;
        match self {
            MoveL | MoveJ | MoveAbsJ | SearchL | WaitTime | WaitUntil | WaitSyncTask | SyncMoveOn | SyncMoveOff | WaitDI | GripIn | GripOut => true,
            FcCalib | FcAct | FcDeact | FcRefForce | FcRefLine | FcRefSpiral | FcCondForce | FcRefStart | FcRefStop | FcCondWaitWhile | FcRefRot | FcCondTorque => true,
            StopMove | StartMove | TestSignDefine | TestSignReset | SetDO | ClkReset | ClkStart | ClkStop | TPWrite | ErrWrite | BookErrNo | ResetRetryCount | ConfL | ConfJ
            | SingArea | Stop | GripInit => false,
        }
    }

    /// The instruction called `key` (lowercase).
    pub fn named(key: &str) -> Option<Instr> {
        use Instr::*;
        Some(match key {
            "movel" => MoveL,
            "movej" => MoveJ,
            "moveabsj" => MoveAbsJ,
            "searchl" => SearchL,
            "stopmove" => StopMove,
            "startmove" => StartMove,
            "waittime" => WaitTime,
            "waituntil" => WaitUntil,
            "waitsynctask" => WaitSyncTask,
            "syncmoveon" => SyncMoveOn,
            "syncmoveoff" => SyncMoveOff,
            "testsigndefine" => TestSignDefine,
            "testsignreset" => TestSignReset,
            "setdo" => SetDO,
            "waitdi" => WaitDI,
            "clkreset" => ClkReset,
            "clkstart" => ClkStart,
            "clkstop" => ClkStop,
            "tpwrite" => TPWrite,
            "errwrite" => ErrWrite,
            "bookerrno" => BookErrNo,
            "resetretrycount" => ResetRetryCount,
            "confl" => ConfL,
            "confj" => ConfJ,
            "singarea" => SingArea,
            "stop" => Stop,
            "g_gripin" => GripIn,
            "g_gripout" => GripOut,
            "g_init" => GripInit,
            "fccalib" => FcCalib,
            "fcact" => FcAct,
            "fcdeact" => FcDeact,
            "fcrefforce" => FcRefForce,
            "fcrefline" => FcRefLine,
            "fcrefspiral" => FcRefSpiral,
            "fccondforce" => FcCondForce,
            "fcrefstart" => FcRefStart,
            "fcrefstop" => FcRefStop,
            "fccondwaitwhile" => FcCondWaitWhile,
            "fcrefrot" => FcRefRot,
            "fccondtorque" => FcCondTorque,
            _ => return None,
        })
    }
}

/// Built-in functions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[allow(missing_docs)]
pub enum Func {
    Abs,
    Sqrt,
    Sin,
    Cos,
    Tan,
    ASin,
    ACos,
    ATan,
    ATan2,
    Exp,
    Pow,
    Round,
    Trunc,
    EulerZYX,
    OrientZYX,
    NOrient,
    Offs,
    RelTool,
    PoseMult,
    PoseInv,
    PoseVect,
    CRobT,
    CJointT,
    CPos,
    CalcRobT,
    TestSignRead,
    AInput,
    DInput,
    DOutput,
    ClkRead,
    GetTaskName,
    NumToStr,
    Present,
    Dim,
    FcGetForce,
    VectMagn,
}

impl Func {
    /// The function called `key` (lowercase).
    pub fn named(key: &str) -> Option<Func> {
        use Func::*;
        Some(match key {
            "abs" => Abs,
            "sqrt" => Sqrt,
            "sin" => Sin,
            "cos" => Cos,
            "tan" => Tan,
            "asin" => ASin,
            "acos" => ACos,
            "atan" => ATan,
            "atan2" => ATan2,
            "exp" => Exp,
            "pow" => Pow,
            "round" => Round,
            "trunc" => Trunc,
            "eulerzyx" => EulerZYX,
            "orientzyx" => OrientZYX,
            "norient" => NOrient,
            "offs" => Offs,
            "reltool" => RelTool,
            "posemult" => PoseMult,
            "poseinv" => PoseInv,
            "posevect" => PoseVect,
            "crobt" => CRobT,
            "cjointt" => CJointT,
            "cpos" => CPos,
            "calcrobt" => CalcRobT,
            "testsignread" => TestSignRead,
            "ainput" => AInput,
            "dinput" => DInput,
            "doutput" => DOutput,
            "clkread" => ClkRead,
            "gettaskname" => GetTaskName,
            "numtostr" => NumToStr,
            "present" => Present,
            "dim" => Dim,
            "fcgetforce" => FcGetForce,
            "vectmagn" => VectMagn,
            _ => return None,
        })
    }
}

/// RAPID error numbers the interpreter raises (errnum constants). The values are this
/// interpreter's own: a module compares ERRNO with the constants, never with numbers.
pub mod errno {
    /// A search ended at its end point without a hit.
    pub const ERR_WHLSEARCH: i64 = 1001;
    /// The search signal was already set when the search started.
    pub const ERR_SIGSUPSEARCH: i64 = 1002;
    /// `WaitSyncTask` timed out.
    pub const ERR_WAITSYNCTASK: i64 = 1003;
    /// `SyncMoveOn` timed out.
    pub const ERR_SYNCMOVEON: i64 = 1004;
    /// `SyncMoveOff` timed out.
    pub const ERR_SYNCMOVEOFF: i64 = 1005;
    /// `WaitUntil \MaxTime` or `WaitDI \MaxTime` ran out without `\TimeFlag`.
    pub const ERR_WAIT_MAXTIME: i64 = 1006;
    /// Division by zero.
    pub const ERR_DIVZERO: i64 = 1007;
    /// The retry limit was exceeded.
    pub const ERR_EXCRTYMAX: i64 = 1008;
    /// An array index outside its dimension.
    pub const ERR_OUTOFBND: i64 = 1009;
    /// The motion was stopped by a collision (motion supervision).
    pub const ERR_COLL_STOP: i64 = 1010;
    /// An argument out of range for a function (ASin of 2, Sqrt of -1).
    pub const ERR_ARGVALERR: i64 = 1011;
    /// A RAISE with a number outside 1..90.
    pub const ERR_ILLRAISE: i64 = 1012;
    /// `FCCondWaitWhile` timed out (the Force Control option's condition timeout).
    pub const ERR_FC_CONDTIMEOUT: i64 = 1013;
    /// A TestSignRead of a channel that is not defined.
    pub const ERR_NO_TESTSIGN: i64 = 1014;
    /// The search persistent was already TRUE when the search started.
    pub const ERR_PERSSUPSEARCH: i64 = 1015;

    /// The constants by lowercase name.
    pub const NAMED: &[(&str, i64)] = &[
        ("err_whlsearch", ERR_WHLSEARCH),
        ("err_sigsupsearch", ERR_SIGSUPSEARCH),
        ("err_perssupsearch", ERR_PERSSUPSEARCH),
        ("err_waitsynctask", ERR_WAITSYNCTASK),
        ("err_syncmoveon", ERR_SYNCMOVEON),
        ("err_syncmoveoff", ERR_SYNCMOVEOFF),
        ("err_wait_maxtime", ERR_WAIT_MAXTIME),
        ("err_divzero", ERR_DIVZERO),
        ("err_excrtymax", ERR_EXCRTYMAX),
        ("err_outofbnd", ERR_OUTOFBND),
        ("err_coll_stop", ERR_COLL_STOP),
        ("err_argvalerr", ERR_ARGVALERR),
        ("err_illraise", ERR_ILLRAISE),
        ("err_fc_condtimeout", ERR_FC_CONDTIMEOUT),
        ("err_no_testsign", ERR_NO_TESTSIGN),
    ];

    /// The name of an error number, for messages.
    pub fn name(n: i64) -> String {
        NAMED.iter().find(|(_, v)| *v == n).map(|(k, _)| k.to_ascii_uppercase()).unwrap_or_else(|| format!("{n}"))
    }
}

fn nums(ty: &'static value::RecordType, v: &[f64]) -> Value {
    value::rec(ty, v.iter().map(|x| Value::Num(*x)).collect())
}

fn zone(finep: bool, tcp: f64, ori: f64) -> Value {
    value::rec(
        &ZONEDATA,
        vec![Value::Bool(finep), Value::Num(tcp), Value::Num(ori), Value::Num(ori), Value::Num(tcp / 10.0), Value::Num(ori), Value::Num(tcp / 10.0)],
    )
}

fn identity_pose() -> Value {
    value::rec(&value::POSE, vec![value::pos([0.0; 3]), value::orient([1.0, 0.0, 0.0, 0.0])])
}

/// The predefined data of the base system the subset uses (`fine`, `z10`, `v100`,
/// `tool0`, `wobj0`, `load0`, the FC direction constants), and the error constants.
pub fn constant(key: &str) -> Option<Value> {
    if let Some((_, n)) = errno::NAMED.iter().find(|(k, _)| *k == key) {
        return Some(Value::Num(*n as f64));
    }
    let speeds = [5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 80.0, 100.0, 150.0, 200.0, 300.0, 400.0, 500.0, 600.0, 800.0, 1000.0, 1500.0, 2000.0, 2500.0, 3000.0, 4000.0, 5000.0, 6000.0, 7000.0];
    if let Some(rest) = key.strip_prefix('v') {
        if let Ok(v) = rest.parse::<f64>() {
            if speeds.contains(&v) {
                return Some(nums(&SPEEDDATA, &[v, 500.0, 5000.0, 1000.0]));
            }
        }
    }
    if let Some(rest) = key.strip_prefix('z') {
        if let Ok(z) = rest.parse::<f64>() {
            if [0.0, 1.0, 5.0, 10.0, 15.0, 20.0, 30.0, 40.0, 50.0, 60.0, 80.0, 100.0, 150.0, 200.0].contains(&z) {
                return Some(zone(false, z.max(0.3), (z * 1.5).max(0.3)));
            }
        }
    }
    Some(match key {
        "fine" => zone(true, 0.0, 0.0),
        "vmax" => nums(&SPEEDDATA, &[5000.0, 500.0, 5000.0, 1000.0]),
        "load0" => value::rec(&value::LOADDATA, vec![Value::Num(0.0), value::pos([0.0; 3]), value::orient([1.0, 0.0, 0.0, 0.0]), Value::Num(0.0), Value::Num(0.0), Value::Num(0.0)]),
        "tool0" => value::rec(&TOOLDATA, vec![Value::Bool(true), identity_pose(), constant("load0")?]),
        "wobj0" => value::rec(&WOBJDATA, vec![Value::Bool(false), Value::Bool(true), Value::Str(Rc::from("")), identity_pose(), identity_pose()]),
        "fc_lin_x" => Value::Num(1.0),
        "fc_plane_xy" => Value::Num(1.0),
        "fc_plane_xz" => Value::Num(2.0),
        "fc_plane_yz" => Value::Num(3.0),
        "fc_lin_y" => Value::Num(2.0),
        "fc_lin_z" => Value::Num(3.0),
        "fc_rot_x" => Value::Num(1.0),
        "fc_rot_y" => Value::Num(2.0),
        "fc_rot_z" => Value::Num(3.0),
        "pi" => Value::Num(std::f64::consts::PI),
        _ => return None,
    })
}

/// True for a data type the run treats as a signal handle.
pub fn is_signal(v: &Value) -> bool {
    matches!(v, Value::Opaque(Opaque::Signal, _))
}
