//! What a run reports: how each skill ended, with its plan data, and how the run ended
//! (its exit code and table).

#[allow(clippy::wildcard_imports)]
use super::*;

/// How a skill ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SkillResult {
    /// Reached a success goal (every part did).
    Success,
    /// Reached a failure goal (by its transitions, or on the error path).
    Failure,
    /// Ended on an error with no failure path left.
    Error,
    /// Stopped because another skill failed.
    Stopped,
    /// Never started.
    NotRun,
}

impl SkillResult {
    /// The word shown in reports.
    pub fn name(self) -> &'static str {
        match self {
            SkillResult::Success => "success",
            SkillResult::Failure => "failure",
            SkillResult::Error => "error",
            SkillResult::Stopped => "stopped",
            SkillResult::NotRun => "not run",
        }
    }
}

/// The report of one skill.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkillReport {
    /// Index into [`Program::arms`].
    pub arm: usize,
    /// Index into the arm's skills.
    pub skill: usize,
    /// Position in [`Program::order`].
    pub step: usize,
    /// Task name.
    pub task: String,
    /// Activities of the skill's actions (`(transfer)` for an inserted transfer).
    pub activities: Vec<String>,
    /// Arm number.
    pub arm_number: u32,
    /// TCP speed, mm/s.
    pub speed: f64,
    /// Template name.
    pub template: String,
    /// Parametrization number.
    pub number: u32,
    /// True for an inserted transfer.
    pub inserted: bool,
    /// Simulated start time, s.
    pub start: f64,
    /// Simulated end time, s.
    pub end: f64,
    /// Result.
    pub result: SkillResult,
    /// The goal state reached by the last part run (None when none was).
    pub goal: Option<String>,
    /// Interruption transitions fired.
    pub interrupts: u32,
    /// Retry transitions fired.
    pub retries: u32,
    /// The error that sent the skill down its error path, if one did (serialized as its
    /// message).
    #[serde(serialize_with = "ser_opt_error")]
    pub error: Option<InterpError>,
}

impl SkillReport {
    /// Simulated duration, s.
    pub fn duration(&self) -> f64 {
        (self.end - self.start).max(0.0)
    }

    /// The progress line of a finished skill: task, skill, arm, simulated time, result.
    pub fn progress_line(&self) -> String {
        let goal = self.goal.as_deref().map(|g| format!(" ({g})")).unwrap_or_default();
        let extra = match (self.interrupts, self.retries) {
            (0, 0) => String::new(),
            (i, r) => format!(", {i} interruption{}, {r} retr{}", if i == 1 { "" } else { "s" }, if r == 1 { "y" } else { "ies" }),
        };
        format!(
            "[{:>8.3} s] step {:>2} {} / {}{}{} / arm {}: {}{} in {:.2} s{}",
            self.end,
            self.step + 1,
            self.task,
            self.template,
            if self.inserted { " *" } else { " " },
            self.number,
            self.arm_number,
            self.result.name(),
            goal,
            self.duration(),
            extra
        )
    }
}

/// How the whole run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RunOutcome {
    /// Every skill reached a success goal.
    Success,
    /// A skill reached a failure goal.
    Failure,
    /// A skill ended on an error, or the run hit its budget.
    Error,
}

/// What a run produced.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunReport {
    /// One report per skill, in linking order ([`Program::order`]).
    pub skills: Vec<SkillReport>,
    /// Simulated time at the end, s.
    pub total_time: f64,
    /// Control cycles run.
    pub cycles: u64,
    /// Every error (also those attached to skills), in the order they happened (serialized
    /// as messages).
    #[serde(serialize_with = "ser_errors")]
    pub errors: Vec<InterpError>,
    /// The outcome.
    pub outcome: RunOutcome,
}

impl RunReport {
    /// The process exit status of `skillc run`: 0 success, 3 a failure goal, 1 errors.
    pub fn exit_code(&self) -> u8 {
        match self.outcome {
            RunOutcome::Success => 0,
            RunOutcome::Failure => 3,
            RunOutcome::Error => 1,
        }
    }

    /// The summary table (like thesis Table 12.1) with the simulated time of every step,
    /// the sum of the step times and the run time (arms overlap, so the run can be shorter).
    pub fn table(&self) -> String {
        let header = ["Step", "Task", "Activity", "Arm", "Speed", "Skill template", "Nr.", "Time", "Result"];
        let mut rows: Vec<[String; 9]> = Vec::new();
        let mut last_task = String::new();
        for s in &self.skills {
            let task = if s.task != last_task { s.task.clone() } else { String::new() };
            last_task = s.task.clone();
            let ran = !matches!(s.result, SkillResult::NotRun);
            rows.push([
                (s.step + 1).to_string(),
                task,
                s.activities.join(" + "),
                s.arm_number.to_string(),
                format!("{} mm/s", crate::program::num(s.speed)),
                s.template.clone(),
                format!("{}{}", if s.inserted { "*" } else { "" }, s.number),
                if ran { format!("{:.2} s", s.duration()) } else { "-".into() },
                match &s.goal {
                    Some(g) if ran => format!("{} ({g})", s.result.name()),
                    _ => s.result.name().to_string(),
                },
            ]);
        }
        let mut out = crate::program::text_table(header, &rows);
        let sum: f64 = self.skills.iter().filter(|s| s.result != SkillResult::NotRun).map(SkillReport::duration).sum();
        out.push_str(&format!("Sum of step times: {sum:.2} s\n"));
        out.push_str(&format!("Run time (simulated, arms in parallel): {:.2} s in {} cycles\n", self.total_time, self.cycles));
        out
    }
}

fn ser_opt_error<S: serde::Serializer>(e: &Option<InterpError>, s: S) -> Result<S::Ok, S::Error> {
    match e {
        Some(e) => s.serialize_some(&e.to_string()),
        None => s.serialize_none(),
    }
}

fn ser_errors<S: serde::Serializer>(e: &[InterpError], s: S) -> Result<S::Ok, S::Error> {
    s.collect_seq(e.iter().map(|x| x.to_string()))
}


/// The report of skill `skill_i` of arm `a` with its plan data filled in and nothing run
/// (no goal, interruptions or retries): what every engine starts a skill's report from.
pub fn skill_report(program: &Program, a: usize, skill_i: usize, start: f64, end: f64, result: SkillResult) -> Option<SkillReport> {
    let arm = program.arms.get(a)?;
    let s = arm.skills.get(skill_i)?;
    let activities = if s.inserted { vec!["(transfer)".to_string()] } else { s.actions.iter().map(|x| x.activity.clone()).collect() };
    Some(SkillReport {
        arm: a,
        skill: skill_i,
        step: s.step,
        task: program.tasks.get(s.task).map_or_else(String::new, |t| t.name.clone()),
        activities,
        arm_number: arm.number,
        speed: s.speed,
        template: s.template.clone(),
        number: s.number,
        inserted: s.inserted,
        start,
        end,
        result,
        goal: None,
        interrupts: 0,
        retries: 0,
        error: None,
    })
}

/// How a run ended, from its skill reports: an error (or a skill not run or stopped) wins
/// over a failure goal, which wins over success.
pub fn outcome_of(skills: &[SkillReport], errors: bool) -> RunOutcome {
    let any = |k: SkillResult| skills.iter().any(|s| s.result == k);
    if any(SkillResult::Error) || errors {
        RunOutcome::Error
    } else if any(SkillResult::Failure) {
        RunOutcome::Failure
    } else if any(SkillResult::NotRun) || any(SkillResult::Stopped) {
        RunOutcome::Error
    } else {
        RunOutcome::Success
    }
}
