//! Shards: `--shard K/N` runs the K-th of N contiguous slices of a sweep's runs and writes a
//! shard file (the sweep's identity, its steps, the slice and the records of its runs);
//! [`merge`] checks that shard files come from one sweep and hold every run once, and gives
//! back the records of the whole sweep in index order.

use std::ops::Range;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

use super::error::SweepError;
use super::exec::RunRecord;
use super::{Identity, StepInfo};
use crate::span::Span;

/// The `format` of a shard file.
pub const FORMAT: &str = "skillc-sweep-shard/1";

/// Slice `index` of `count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Shard {
    /// 0-based slice.
    pub index: u64,
    /// Number of slices.
    pub count: u64,
}

impl FromStr for Shard {
    type Err = SweepError;

    /// Parses `K/N`.
    fn from_str(spec: &str) -> Result<Shard, SweepError> {
        let bad = |reason: &str| SweepError::InvalidShard { spec: spec.to_string(), reason: reason.to_string(), location: Span::new(0, spec.len()) };
        let (k, n) = spec.split_once('/').ok_or_else(|| bad("expected K/N"))?;
        let k: u64 = k.trim().parse().map_err(|_| bad("K is not a whole number"))?;
        let n: u64 = n.trim().parse().map_err(|_| bad("N is not a whole number"))?;
        if n == 0 {
            return Err(bad("N must be at least 1"));
        }
        if k >= n {
            return Err(bad("K must be below N (slices are counted from 0)"));
        }
        Ok(Shard { index: k, count: n })
    }
}

impl Shard {
    /// The run indices of this slice of `runs`: contiguous, the slices of one N disjoint
    /// and together 0..runs.
    pub fn slice(self, runs: u64) -> Range<u64> {
        let at = |k: u64| (u128::from(runs) * u128::from(k) / u128::from(self.count)) as u64;
        at(self.index)..at(self.index + 1)
    }
}

/// What `skillc sweep --shard K/N -o FILE` writes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardFile {
    /// [`FORMAT`].
    pub format: String,
    /// The sweep.
    pub sweep: Identity,
    /// The plan's steps.
    pub steps: Vec<StepInfo>,
    /// Which slice.
    pub shard: Shard,
    /// Its run indices, half-open.
    pub range: [u64; 2],
    /// False when the shard was interrupted before every run of its slice finished.
    pub complete: bool,
    /// The finished runs, by index.
    pub runs: Vec<RunRecord>,
}

impl ShardFile {
    /// Reads a shard file's text; `file` names it in the diagnostic.
    pub fn parse(file: &str, text: &str) -> Result<ShardFile, SweepError> {
        let bad = |reason: String| SweepError::ShardFile { file: file.to_string(), reason };
        let value: serde_json::Value = serde_json::from_str(text).map_err(|e| bad(format!("not JSON ({e})")))?;
        match value.get("format").and_then(|f| f.as_str()) {
            Some(FORMAT) => {}
            Some(other) => return Err(bad(format!("its format is `{other}`, this skillc reads `{FORMAT}`"))),
            None => return Err(bad("it has no `format` (a sweep summary is no shard)".into())),
        }
        let shard: ShardFile = serde_json::from_value(value).map_err(|e| bad(e.to_string()))?;
        let [lo, hi] = shard.range;
        if shard.shard.index >= shard.shard.count || shard.shard.slice(shard.sweep.runs) != (lo..hi) {
            return Err(bad(format!("its range {lo}..{hi} is not slice {}/{} of {} runs", shard.shard.index, shard.shard.count, shard.sweep.runs)));
        }
        if let Some(r) = shard.runs.iter().find(|r| !(lo..hi).contains(&r.index)) {
            return Err(bad(format!("run {} lies outside its range {lo}..{hi}", r.index)));
        }
        if shard.runs.windows(2).any(|w| w[0].index >= w[1].index) {
            return Err(bad("its runs are not in index order".into()));
        }
        Ok(shard)
    }
}

/// The first field in which `b` differs from `a`: (name, a's value, b's value).
fn difference(a: &Identity, b: &Identity) -> Option<(&'static str, String, String)> {
    let list = |v: &[String]| if v.is_empty() { "none".to_string() } else { v.join(", ") };
    let fields: [(&'static str, String, String); 14] = [
        ("plan", a.plan.clone(), b.plan.clone()),
        ("plan text", a.plan_hash.clone(), b.plan_hash.clone()),
        ("scene", a.scene.clone(), b.scene.clone()),
        ("scene text", a.scene_hash.clone(), b.scene_hash.clone()),
        ("cell", a.cell.clone(), b.cell.clone()),
        ("cell text", a.cell_hash.clone(), b.cell_hash.clone()),
        ("seed", a.seed.to_string(), b.seed.to_string()),
        ("number of runs", a.runs.to_string(), b.runs.to_string()),
        ("--vary", list(&a.vary), list(&b.vary)),
        ("--fault-rate", list(&a.fault_rate), list(&b.fault_rate)),
        ("--fault", list(&a.fault), list(&b.fault)),
        ("force source", a.force_source.clone(), b.force_source.clone()),
        ("settings", list(&a.settings), list(&b.settings)),
        ("skillc version", a.skillc.clone(), b.skillc.clone()),
    ];
    fields.into_iter().find(|(_, x, y)| x != y)
}

/// `0..3, 7, 9..12` for half-open ranges.
fn ranges(r: &[[u64; 2]]) -> String {
    const SHOWN: usize = 8;
    let mut parts: Vec<String> = r.iter().take(SHOWN).map(|[a, b]| if b - a == 1 { a.to_string() } else { format!("{a}..{}", b - 1) }).collect();
    if r.len() > SHOWN {
        parts.push(format!("and {} more ranges", r.len() - SHOWN));
    }
    parts.join(", ")
}

/// Merges shard files (name, contents): the identity and steps of the sweep and every run
/// in index order, or every reason they do not make one sweep.
pub fn merge(shards: &[(String, ShardFile)]) -> Result<(Identity, Vec<StepInfo>, Vec<RunRecord>), Vec<SweepError>> {
    let Some((first_name, first)) = shards.first() else {
        return Err(vec![SweepError::ShardCoverage { runs: 0, reason: "no shard given".into() }]);
    };
    let mut errs = Vec::new();
    for (name, s) in &shards[1..] {
        if let Some((field, ours, theirs)) = difference(&first.sweep, &s.sweep) {
            errs.push(SweepError::ShardMismatch { file: name.clone(), first: first_name.clone(), field, ours, theirs });
        } else if s.steps != first.steps {
            let field = "linked steps";
            errs.push(SweepError::ShardMismatch { file: name.clone(), first: first_name.clone(), field, ours: format!("{} steps", first.steps.len()), theirs: format!("{} steps", s.steps.len()) });
        }
    }
    if !errs.is_empty() {
        return Err(errs);
    }
    let runs = first.sweep.runs;
    // (index, shard, position in the shard), sorted: duplicates are neighbours.
    let mut order: Vec<(u64, usize, usize)> = Vec::new();
    for (k, (_, s)) in shards.iter().enumerate() {
        order.extend(s.runs.iter().enumerate().map(|(i, r)| (r.index, k, i)));
    }
    order.sort_unstable();
    if let Some(w) = order.windows(2).find(|w| w[0].0 == w[1].0) {
        let (a, b) = (&shards[w[0].1].0, &shards[w[1].1].0);
        let reason = if a == b { format!("run {} is in `{a}` twice (the file was given twice?)", w[0].0) } else { format!("run {} is in both `{a}` and `{b}`", w[0].0) };
        return Err(vec![SweepError::ShardCoverage { runs, reason }]);
    }
    let records: Vec<RunRecord> = order.into_iter().map(|(_, k, i)| shards[k].1.runs[i].clone()).collect();
    let missing = super::summary::gaps(0..runs, &records);
    if !missing.is_empty() {
        let incomplete: Vec<&str> = shards.iter().filter(|(_, s)| !s.complete).map(|(n, _)| n.as_str()).collect();
        let why = if incomplete.is_empty() { String::new() } else { format!(" (interrupted: {})", incomplete.iter().map(|n| format!("`{n}`")).collect::<Vec<_>>().join(", ")) };
        let count: u64 = missing.iter().map(|[a, b]| b - a).sum();
        return Err(vec![SweepError::ShardCoverage { runs, reason: format!("{count} runs missing: {}{why}", ranges(&missing)) }]);
    }
    Ok((first.sweep.clone(), first.steps.clone(), records))
}
