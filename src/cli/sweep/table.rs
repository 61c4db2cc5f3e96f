//! The text form of a sweep summary: the headline figures, failures by step and cause,
//! retries by step, and the first failed runs with their drawn values.

use std::fmt::Write as _;

use skillc::program::text_table;
use skillc::sweep::Summary;

/// Failed runs shown with their values (the JSON lists all).
const SHOWN: usize = 10;

/// Width the drawn values of a failed run are wrapped at.
const WIDTH: usize = 96;

fn pct(v: f64) -> String {
    format!("{:.1} %", v * 100.0)
}

/// Renders `s`.
pub fn render(s: &Summary) -> String {
    let id = &s.sweep;
    let mut out = String::new();
    let scope = match s.shard {
        Some(sh) => format!(", shard {}/{} ({} of {} runs)", sh.index, sh.count, s.runs, id.runs),
        None => String::new(),
    };
    let _ = writeln!(out, "Sweep of {}: {} runs, seed {}, forces {}{scope}", id.plan, id.runs, id.seed, id.force_source);
    let specs: Vec<String> = id.vary.iter().map(|v| format!("--vary {v}")).chain(id.fault_rate.iter().map(|v| format!("--fault-rate {v}"))).chain(id.fault.iter().map(|v| format!("--fault {v}"))).collect();
    if !specs.is_empty() {
        let _ = writeln!(out, "Varied: {}", specs.join("  "));
    }
    if !s.complete {
        let gaps: Vec<String> = s.unfinished.iter().take(6).map(|[a, b]| if b - a == 1 { a.to_string() } else { format!("{a}..{}", b - 1) }).collect();
        let more = if s.unfinished.len() > 6 { ", ..." } else { "" };
        let _ = writeln!(out, "INCOMPLETE: {} of {} runs finished (not run: {}{more})", s.finished, s.runs, gaps.join(", "));
    }
    let r = &s.success;
    let _ = writeln!(out, "Success: {} of {} runs, {} (Wilson 95 %: {} to {})", r.successes, s.finished, pct(r.rate), pct(r.wilson95[0]), pct(r.wilson95[1]));
    let o = &s.outcomes;
    let _ = writeln!(out, "Outcomes: {} success, {} failure, {} error", o.success, o.failure, o.error);
    match &s.cycle_time {
        Some(c) => {
            let _ = writeln!(out, "Cycle time of the {} successful runs: p50 {:.2} s, p95 {:.2} s, max {:.2} s", c.runs, c.p50, c.p95, c.max);
        }
        None => out.push_str("Cycle time: no successful run\n"),
    }
    let rt = &s.retries;
    let _ = writeln!(out, "Retries: {} in {} runs (at most {} in one run)", rt.total, rt.runs_with_retries, rt.max_in_run);
    if !s.failures.is_empty() {
        out.push_str("\nFailures by step and cause:\n");
        let rows: Vec<[String; 8]> = s
            .failures
            .iter()
            .map(|c| {
                let f = &c.cause;
                [
                    f.step.map_or_else(|| "-".to_string(), |x| x.to_string()),
                    if f.skill.is_empty() { "(run)".to_string() } else { f.skill.clone() },
                    f.task.clone(),
                    f.state.clone(),
                    if f.transition.is_empty() { f.code.clone().unwrap_or_default() } else { f.transition.clone() },
                    f.goal.clone().unwrap_or_else(|| "-".into()),
                    f.result.clone(),
                    c.count.to_string(),
                ]
            })
            .collect();
        out.push_str(&text_table(["Step", "Skill", "Task", "State", "Transition", "Goal", "Result", "Runs"], &rows));
    }
    if !rt.per_step.is_empty() {
        out.push_str("\nRetries by step:\n");
        let rows: Vec<[String; 5]> = rt.per_step.iter().map(|x| [x.step.to_string(), x.skill.clone(), x.task.clone(), x.retries.to_string(), x.runs.to_string()]).collect();
        out.push_str(&text_table(["Step", "Skill", "Task", "Retries", "Runs"], &rows));
    }
    if !s.failed_runs.is_empty() {
        let n = s.failed_runs.len();
        let shown = if n > SHOWN { format!(" (first {SHOWN} of {n}; --format json or --runs-out lists all)") } else { String::new() };
        let _ = writeln!(out, "\nFailed runs{shown}:");
        for f in s.failed_runs.iter().take(SHOWN) {
            let why = match &f.failure {
                Some(c) if c.step.is_some() => format!(
                    "step {} {}: {} in `{}` by {}{}",
                    c.step.unwrap_or(0),
                    c.skill,
                    c.result,
                    c.state,
                    if c.transition.is_empty() { "?" } else { &c.transition },
                    c.goal.as_ref().map(|g| format!(" -> {g}")).unwrap_or_default()
                ),
                Some(c) => format!("{}: {}", c.result, c.message.as_deref().unwrap_or("")),
                None => "error".to_string(),
            };
            let _ = writeln!(out, "  run {} (seed {}): {why}", f.index, f.seed);
            // Faults not injected in the run say nothing about it here (the JSON has them).
            let vals: Vec<String> = f.vary.iter().filter(|(k, v)| !(k.starts_with("fault:") && **v == 0.0)).map(|(k, v)| if k.starts_with("fault:") { k.clone() } else { format!("{k}={v:.3}") }).collect();
            let mut line = String::new();
            for v in vals {
                if !line.is_empty() && line.len() + v.len() + 2 > WIDTH {
                    let _ = writeln!(out, "    {line}");
                    line.clear();
                }
                if !line.is_empty() {
                    line.push_str("  ");
                }
                line.push_str(&v);
            }
            if !line.is_empty() {
                let _ = writeln!(out, "    {line}");
            }
        }
    }
    out
}
