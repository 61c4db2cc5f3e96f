//! A sweep's records reduced to what an engineer reads: the success rate with its Wilson
//! 95 % interval, failures by step and cause, retries, the cycle-time distribution and the
//! variation of every failed run. A pure function of the records in index order, so the
//! unsharded and the merged sweep give the same summary.

use std::collections::BTreeMap;
use std::ops::Range;

use serde::Serialize;

use super::exec::{Failure, Outcome, RunRecord};
use super::shard::Shard;
use super::{Identity, StepInfo};

/// The two-sided 95 % quantile of the standard normal.
const Z95: f64 = 1.959_963_984_540_054;

/// The summary of a sweep (or of one shard's slice).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// The sweep.
    pub sweep: Identity,
    /// The slice, when this summarizes one shard.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub shard: Option<Shard>,
    /// True when every run in scope finished (false after an interrupt).
    pub complete: bool,
    /// Runs in scope: the sweep's, or the shard's slice.
    pub runs: u64,
    /// Runs that finished.
    pub finished: u64,
    /// Runs in scope that did not finish, as half-open index ranges.
    pub unfinished: Vec<[u64; 2]>,
    /// Successful runs among the finished ones.
    pub success: Rate,
    /// Finished runs by outcome.
    pub outcomes: Outcomes,
    /// Failed runs grouped by cause, by step and then most frequent first.
    pub failures: Vec<CauseCount>,
    /// Retry transitions fired.
    pub retries: Retries,
    /// Cycle time of the successful runs (None when there is none).
    pub cycle_time: Option<CycleTime>,
    /// Every failed run with its cause and drawn values, by index.
    pub failed_runs: Vec<FailedRun>,
    /// The plan's steps.
    pub steps: Vec<StepInfo>,
}

/// A success rate with its Wilson score interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Rate {
    /// Successes.
    pub successes: u64,
    /// Successes / finished runs (0 when none finished).
    pub rate: f64,
    /// The Wilson score 95 % interval.
    pub wilson95: [f64; 2],
}

/// Finished runs by outcome.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Default)]
pub struct Outcomes {
    /// Every skill succeeded.
    pub success: u64,
    /// A skill reached a failure goal.
    pub failure: u64,
    /// An error ended the run.
    pub error: u64,
}

/// Failed runs with one cause.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CauseCount {
    /// The cause (without the message).
    #[serde(flatten)]
    pub cause: Failure,
    /// How many runs.
    pub count: u64,
    /// Their indices.
    pub runs: Vec<u64>,
}

/// Retries fired over the sweep.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Default)]
pub struct Retries {
    /// All of them.
    pub total: u64,
    /// Runs with at least one.
    pub runs_with_retries: u64,
    /// The most in one run.
    pub max_in_run: u32,
    /// By step (steps that had any).
    pub per_step: Vec<StepRetries>,
}

/// Retries of one step.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct StepRetries {
    /// 1-based step.
    pub step: usize,
    /// Task.
    pub task: String,
    /// Skill.
    pub skill: String,
    /// Retries over all runs.
    pub retries: u64,
    /// Runs in which the step retried.
    pub runs: u64,
}

/// The cycle-time distribution (nearest-rank percentiles), s.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleTime {
    /// Runs it is taken over.
    pub runs: u64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Longest.
    pub max: f64,
    /// Mean.
    pub mean: f64,
}

/// A failed run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FailedRun {
    /// Index.
    pub index: u64,
    /// Seed.
    pub seed: u64,
    /// Outcome.
    pub outcome: Outcome,
    /// Cause, with the message.
    pub failure: Option<Failure>,
    /// The drawn values.
    pub vary: BTreeMap<String, f64>,
}

/// The Wilson score interval of `k` successes in `n` trials at the 95 % level; [0, 1]
/// when `n` is 0.
pub fn wilson(k: u64, n: u64) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let z2 = Z95 * Z95;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // At k = 0 and k = n the interval ends exactly at 0 and 1; rounding would put it an
    // ulp inside.
    let lo = if k == 0.0 { 0.0 } else { (centre - half).max(0.0) };
    let hi = if k == n { 1.0 } else { (centre + half).min(1.0) };
    [lo, hi]
}

/// The nearest-rank `q`-quantile of sorted, non-empty `v`.
fn quantile(v: &[f64], q: f64) -> f64 {
    let rank = (q * v.len() as f64).ceil() as usize;
    v[rank.clamp(1, v.len()) - 1]
}

/// Summarizes `records` (sorted by index, each once) of the runs in `scope`.
pub fn summarize(sweep: &Identity, steps: &[StepInfo], scope: Range<u64>, records: &[RunRecord], shard: Option<Shard>) -> Summary {
    let runs = scope.end.saturating_sub(scope.start);
    let finished = records.len() as u64;
    let mut outcomes = Outcomes::default();
    let mut causes: BTreeMap<Failure, Vec<u64>> = BTreeMap::new();
    let mut step_retries: BTreeMap<usize, (u64, u64)> = BTreeMap::new();
    let mut retries = Retries::default();
    let mut times = Vec::new();
    let mut failed_runs = Vec::new();
    for r in records {
        match r.outcome {
            Outcome::Success => {
                outcomes.success += 1;
                times.push(r.time);
            }
            Outcome::Failure => outcomes.failure += 1,
            Outcome::Error => outcomes.error += 1,
        }
        if r.outcome != Outcome::Success {
            let cause = r.failure.as_ref().map(Failure::cause).unwrap_or_else(|| Failure {
                step: None,
                task: String::new(),
                skill: String::new(),
                state: String::new(),
                transition: String::new(),
                goal: None,
                result: "error".into(),
                code: None,
                message: None,
            });
            causes.entry(cause).or_default().push(r.index);
            failed_runs.push(FailedRun { index: r.index, seed: r.seed, outcome: r.outcome, failure: r.failure.clone(), vary: r.vary.clone() });
        }
        retries.total += u64::from(r.retries);
        retries.max_in_run = retries.max_in_run.max(r.retries);
        if r.retries > 0 {
            retries.runs_with_retries += 1;
        }
        for (step, n) in &r.retries_by_step {
            let e = step_retries.entry(*step).or_insert((0, 0));
            e.0 += u64::from(*n);
            e.1 += 1;
        }
    }
    let step_info = |s: usize| steps.iter().find(|x| x.step == s);
    retries.per_step = step_retries
        .into_iter()
        .map(|(step, (n, runs))| StepRetries {
            step,
            task: step_info(step).map_or_else(String::new, |x| x.task.clone()),
            skill: step_info(step).map_or_else(String::new, |x| x.skill.clone()),
            retries: n,
            runs,
        })
        .collect();
    let mut failures: Vec<CauseCount> = causes.into_iter().map(|(cause, runs)| CauseCount { count: runs.len() as u64, cause, runs }).collect();
    // By step (run-level errors with no step last), most frequent first within a step; the
    // sort is stable, so ties keep the cause order of the map.
    failures.sort_by_key(|a| (a.cause.step.is_none(), a.cause.step, std::cmp::Reverse(a.count)));
    times.sort_by(f64::total_cmp);
    let cycle_time = (!times.is_empty()).then(|| CycleTime {
        runs: times.len() as u64,
        p50: quantile(&times, 0.5),
        p95: quantile(&times, 0.95),
        max: times[times.len() - 1],
        mean: times.iter().sum::<f64>() / times.len() as f64,
    });
    let rate = if finished == 0 { 0.0 } else { outcomes.success as f64 / finished as f64 };
    Summary {
        sweep: sweep.clone(),
        shard,
        complete: finished == runs,
        runs,
        finished,
        unfinished: gaps(scope, records),
        success: Rate { successes: outcomes.success, rate, wilson95: wilson(outcomes.success, finished) },
        outcomes,
        failures,
        retries,
        cycle_time,
        failed_runs,
        steps: steps.to_vec(),
    }
}

/// The half-open ranges of `scope` that no record covers.
pub fn gaps(scope: Range<u64>, records: &[RunRecord]) -> Vec<[u64; 2]> {
    let mut out = Vec::new();
    let mut next = scope.start;
    for r in records {
        if r.index > next {
            out.push([next, r.index]);
        }
        next = next.max(r.index + 1);
    }
    if next < scope.end {
        out.push([next, scope.end]);
    }
    out
}
