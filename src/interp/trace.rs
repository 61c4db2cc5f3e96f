//! The execution trace: one row per arm and control cycle while the arm runs a skill, and
//! its CSV form (`skillc run --trace FILE`).
//!
//! CSV columns: `time,arm,step,skill,part,state,` then the current state `x y z rx ry rz Fx
//! Fy Fz Tx Ty Tz`, the desired state `d_x ... d_Tz`, `deviation` (the dimensions outside
//! the tolerance tube, `|`-separated), `wrench_valid` (0 during a sensor dropout) and
//! `fired` (the label of the transition that fired this cycle, `from->to` when it has none,
//! or `!cause` when the interpreter took the error path). `arm` is the arm number, `step`
//! the 1-based position in the linking order, `skill` the template and its parametrization
//! number (`Insert 1`, `Transfer *3` for an inserted transfer).

use serde::{Deserialize, Serialize};

use super::SkillReport;
use crate::dims::{Dim, NDIMS};
use crate::program::Program;

/// Why the interpreter left a state without a transition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Cause {
    /// The state exceeded its time budget.
    Timeout,
    /// The state's motion ended and no transition fired.
    MotionEnded,
    /// A retry transition reached its bound.
    RetryBound,
    /// Force data was missing too long.
    SensorDropout,
}

impl Cause {
    /// The name used in traces.
    pub fn name(self) -> &'static str {
        match self {
            Cause::Timeout => "timeout",
            Cause::MotionEnded => "motion_ended",
            Cause::RetryBound => "retry_bound",
            Cause::SensorDropout => "sensor_dropout",
        }
    }
}

/// What happened at the end of a cycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum Fired {
    /// A transition fired: its index in the part's net.
    Transition {
        /// Index into [`crate::program::MotionNet::transitions`].
        index: usize,
    },
    /// The error path was taken.
    Error {
        /// Why.
        cause: Cause,
    },
}

/// One cycle of one arm.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TraceRow {
    /// Simulated (controller) time, s.
    pub time: f64,
    /// Index into [`Program::arms`].
    pub arm: usize,
    /// Index into the arm's skills.
    pub skill: usize,
    /// Index into the skill's parts.
    pub part: usize,
    /// Index of the active state (before the transition of this cycle).
    pub state: usize,
    /// Current state S_C.
    pub current: [f64; NDIMS],
    /// Desired state S_i.
    pub desired: [f64; NDIMS],
    /// Dimensions outside the tolerance tube (bit k for dimension k).
    pub deviation: u16,
    /// The sample's wrench was fresh.
    pub wrench_valid: bool,
    /// What fired.
    pub fired: Option<Fired>,
}

/// Receives the trace and the skill reports while a run goes on.
pub trait TraceSink {
    /// One cycle of one arm.
    fn row(&mut self, row: &TraceRow);
    /// False when the sink drops every row: the engine then does not build them. Asked once,
    /// when a run starts.
    fn wants_rows(&self) -> bool {
        true
    }
    /// A skill finished (reached a goal, or ended on an error).
    fn skill_finished(&mut self, _report: &SkillReport) {}
    /// A transition fired, or the error path was taken, on arm `arm` at `(skill, part,
    /// state)` (the state left). Called whether or not the sink wants rows: a sweep keeps
    /// only what decided how a skill ended, and building every row for that would cost
    /// each cycle.
    fn fired(&mut self, _arm: usize, _at: (usize, usize, usize), _fired: Fired) {}
}

/// Discards everything.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoTrace;

impl TraceSink for NoTrace {
    fn row(&mut self, _row: &TraceRow) {}
    fn wants_rows(&self) -> bool {
        false
    }
}

/// Keeps every row and report in memory.
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    /// The rows, in order.
    pub rows: Vec<TraceRow>,
    /// The skill reports, in the order the skills finished.
    pub finished: Vec<SkillReport>,
}

impl TraceSink for Recorder {
    fn row(&mut self, row: &TraceRow) {
        self.rows.push(*row);
    }
    fn skill_finished(&mut self, report: &SkillReport) {
        self.finished.push(report.clone());
    }
}

/// Names for a row, resolved against the program.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RowNames<'p> {
    /// Arm number.
    pub arm: u32,
    /// 1-based step.
    pub step: usize,
    /// Template and number, e.g. `Insert 1`.
    pub skill: String,
    /// Component skill name.
    pub part: &'p str,
    /// State name.
    pub state: &'p str,
    /// Fired transition label, `from->to`, or `!cause`; empty when nothing fired.
    pub fired: String,
}

/// Resolves the names of a row; `None` when the row does not belong to `program`.
pub fn names<'p>(program: &'p Program, row: &TraceRow) -> Option<RowNames<'p>> {
    let arm = program.arms.get(row.arm)?;
    let skill = arm.skills.get(row.skill)?;
    let part = skill.parts.get(row.part)?;
    let state = part.net.states.get(row.state)?;
    let fired = match row.fired {
        None => String::new(),
        Some(Fired::Error { cause }) => format!("!{}", cause.name()),
        Some(Fired::Transition { index }) => match part.net.transitions.get(index) {
            Some(t) => match &t.label {
                Some(l) => l.clone(),
                None => {
                    let n = |i: usize| part.net.states.get(i).map_or("?", |s| s.name.as_str());
                    format!("{}->{}", n(t.from), n(t.to))
                }
            },
            None => String::new(),
        },
    };
    Some(RowNames {
        arm: arm.number,
        step: skill.step + 1,
        skill: skill_name(skill),
        part: &part.skill,
        state: &state.name,
        fired,
    })
}

/// `Insert 1`, or `Transfer *3` for an inserted transfer.
pub fn skill_name(s: &crate::program::ParametrizedSkill) -> String {
    skill_name_parts(&s.template, s.inserted, s.number)
}

/// [`skill_name`] from its pieces.
pub fn skill_name_parts(template: &str, inserted: bool, number: u32) -> String {
    format!("{template} {}{number}", if inserted { "*" } else { "" })
}

/// The `deviation` column: dimension names joined by `|`.
pub fn deviation_names(mask: u16) -> String {
    let mut s = String::new();
    for d in Dim::ALL {
        if mask & (1 << d.index()) != 0 {
            if !s.is_empty() {
                s.push('|');
            }
            s.push_str(d.name());
        }
    }
    s
}

/// The CSV header line (without the newline).
pub fn csv_header() -> String {
    let mut h = String::from("time,arm,step,skill,part,state");
    for d in Dim::ALL {
        h.push(',');
        h.push_str(d.name());
    }
    for d in Dim::ALL {
        h.push_str(",d_");
        h.push_str(d.name());
    }
    h.push_str(",deviation,wrench_valid,fired");
    h
}

/// Quotes a CSV field when it needs it.
fn field(s: &str) -> std::borrow::Cow<'_, str> {
    if s.contains([',', '"', '\n']) {
        std::borrow::Cow::Owned(format!("\"{}\"", s.replace('"', "\"\"")))
    } else {
        std::borrow::Cow::Borrowed(s)
    }
}

/// Appends one row as a CSV line (numbers with 4 decimals; time with 3).
pub fn csv_line(program: &Program, row: &TraceRow, out: &mut String) {
    use std::fmt::Write as _;
    let Some(n) = names(program, row) else { return };
    crate::decimal::push_fixed(out, row.time, 3);
    let _ = write!(out, ",{},{},{},{},{}", n.arm, n.step, field(&n.skill), field(n.part), field(n.state));
    for v in row.current.iter().chain(row.desired.iter()) {
        out.push(',');
        // `+ 0.0` turns -0 into 0, so an exact zero never prints as "-0.0000".
        crate::decimal::push_fixed(out, v + 0.0, 4);
    }
    let _ = writeln!(out, ",{},{},{}", deviation_names(row.deviation), u8::from(row.wrench_valid), field(&n.fired));
}

/// The whole trace as CSV, header first.
pub fn to_csv(program: &Program, rows: &[TraceRow]) -> String {
    let mut out = String::with_capacity(rows.len() * 200 + 200);
    out.push_str(&csv_header());
    out.push('\n');
    for r in rows {
        csv_line(program, r, &mut out);
    }
    out
}
