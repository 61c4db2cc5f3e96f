//! Unit tests of the sweep core: seeds, spec parsing and resolution, draws, the summary's
//! statistics, shard slices and merging, the report page.

use std::collections::BTreeMap;

use super::draw::Item;
use super::exec::{Failure, Outcome, RunRecord};
use super::html;
use super::shard::{merge, Shard, ShardFile, FORMAT};
use super::spec::{resolve, Context, FaultRate, Target, Vary, VaryKind};
use super::summary::{gaps, summarize, wilson};
use super::{run_seed, Identity, StepInfo, SweepError};
use crate::sim::{Fault, Scene, SimConfig};

const SCENE: &str = include_str!("../../examples/plc_io_module/scene.toml");

fn scene() -> Scene {
    Scene::parse(SCENE).expect("the example scene reads")
}

fn units() -> Vec<String> {
    vec!["ROB_R".to_string(), "ROB_L".to_string()]
}

fn ctx(units: &[String]) -> Context<'_> {
    Context { cycle: 0.004, latency: 0, units }
}

fn vary(s: &str) -> Vary {
    s.parse().unwrap_or_else(|e| panic!("{s}: {e}"))
}

fn rate(s: &str) -> FaultRate {
    s.parse().unwrap_or_else(|e| panic!("{s}: {e}"))
}

#[test]
fn run_seeds_are_a_pure_function_of_seed_and_index() {
    assert_eq!(run_seed(7, 0), run_seed(7, 0));
    // SplitMix64 from state 7: the first output, pinned so a change of the derivation (which
    // would change every published sweep) cannot go unnoticed.
    assert_eq!(run_seed(7, 0), 7191089600892374487);
    let seeds: std::collections::HashSet<u64> = (0..10_000).map(|i| run_seed(7, i)).collect();
    assert_eq!(seeds.len(), 10_000);
    assert_ne!(run_seed(7, 1), run_seed(8, 1));
}

#[test]
fn vary_specs_parse_with_their_spreads() {
    let v = vary("pose:PCB2:0.5:1");
    assert_eq!(v.target, Some(Target::Name("PCB2".into())));
    assert_eq!(v.kind, VaryKind::Pose { sigma_mm: 0.5, sigma_deg: 1.0 });
    assert_eq!(vary("pose:*:0.2").kind, VaryKind::Pose { sigma_mm: 0.2, sigma_deg: 0.0 });
    assert_eq!(vary("pose:*:0.2").target, Some(Target::All));
    assert_eq!(vary("fixture:PCB tray 1:0.3").target, Some(Target::Name("PCB tray 1".into())));
    assert_eq!(vary("noise:0.5").kind, VaryKind::Noise { sigma: 0.5 });
    assert_eq!(vary("noise:0.5").target, None);
    assert_eq!(vary("latency:20").kind, VaryKind::Latency { max_ms: 20.0 });
}

#[test]
fn bad_vary_specs_say_what_is_wrong() {
    let err = |s: &str| s.parse::<Vary>().err().unwrap_or_else(|| panic!("{s} parsed"));
    match err("pos:PCB2:0.5") {
        SweepError::InvalidSpec { help, location, .. } => {
            assert!(help.starts_with("did you mean `pose`?"), "{help}");
            assert_eq!((location.start, location.end), (0, 3));
        }
        e => panic!("{e:?}"),
    }
    match err("pose:PCB2:-0.5") {
        SweepError::InvalidValue { what, value, location, .. } => {
            assert_eq!((what, value.as_str()), ("sigma (mm)", "-0.5"));
            assert_eq!((location.start, location.end), (10, 14));
        }
        e => panic!("{e:?}"),
    }
    assert!(matches!(err("pose:PCB2:inf"), SweepError::InvalidValue { .. }));
    assert!(matches!(err("pose:PCB2:abc"), SweepError::InvalidSpec { reason, .. } if reason.contains("is not a number")));
    assert!(matches!(err("pose:PCB2"), SweepError::InvalidSpec { reason, .. } if reason == "missing fields"));
    assert!(matches!(err("noise:1:2"), SweepError::InvalidSpec { reason, .. } if reason == "too many fields"));
    assert!(matches!(err("latch::0.1"), SweepError::InvalidSpec { reason, .. } if reason.contains("missing the name")));
}

#[test]
fn fault_rates_parse_with_their_probability() {
    let r = rate("missing_part:0.01");
    assert_eq!((r.target.clone(), r.p), (Some(Target::All), 0.01));
    let r = rate("tilted_part:PCB2:-8:0.05");
    assert_eq!(r.fault, Fault::TiltedPart { part: "PCB2".into(), tilt: [-8.0, 0.0] });
    assert_eq!(r.target, Some(Target::Name("PCB2".into())));
    let r = rate("latency:25:0.2");
    assert_eq!((r.fault.clone(), r.target.clone()), (Fault::Latency { cycles: 25, from: 0.0 }, None));
    let err = |s: &str| s.parse::<FaultRate>().err().unwrap_or_else(|| panic!("{s} parsed"));
    assert!(matches!(err("missing_part:PCB3:1.5"), SweepError::InvalidValue { expected: "a number from 0 to 1", .. }));
    assert!(matches!(err("missing_part:PCB3:-0.1"), SweepError::InvalidValue { .. }));
    assert!(matches!(err("missing_part"), SweepError::InvalidSpec { reason, .. } if reason == "missing the probability"));
    assert!(matches!(err("misng_part:0.1"), SweepError::InvalidSpec { help, .. } if help.starts_with("did you mean `missing_part`?")));
    assert!(matches!(err("stiff_latch:*:-3:0.1"), SweepError::InvalidSpec { reason, .. } if reason.contains("positive")));
}

#[test]
fn resolution_expands_stars_and_suggests_names() {
    let sc = scene();
    let u = units();
    let v = resolve(&[vary("pose:*:0.5:1"), vary("friction:PCB slot 2:0.05"), vary("latency:20")], &[rate("missing_part:0.01")], &sc, &ctx(&u)).expect("resolves");
    let poses = v.items.iter().filter(|i| matches!(i, Item::Pose { .. })).count();
    assert_eq!(poses, sc.parts.len());
    assert!(v.items.iter().any(|i| matches!(i, Item::SlotFriction { slot: 1, .. })));
    assert!(v.items.iter().any(|i| matches!(i, Item::Latency { max_cycles: 5, .. })));
    let faults: Vec<&str> = v.items.iter().filter_map(|i| if let Item::Fault { key, .. } = i { Some(key.as_str()) } else { None }).collect();
    assert_eq!(faults.len(), sc.parts.len());
    assert!(faults.contains(&"fault:missing_part:PCB3"), "{faults:?}");

    let errs = resolve(&[vary("pose:PCB22:0.5"), vary("latch:LGC latch lft:0.1")], &[rate("stiff_latch:Cover latchs:3:0.1")], &sc, &ctx(&u)).expect_err("unknown names");
    assert_eq!(errs.len(), 3);
    match &errs[0] {
        SweepError::UnknownName { kind, name, help, location, .. } => {
            assert_eq!((*kind, name.as_str()), ("part", "PCB22"));
            assert!(help.contains("did you mean `PCB2`?"), "{help}");
            assert_eq!((location.start, location.end), (5, 10));
        }
        e => panic!("{e:?}"),
    }
    assert!(matches!(&errs[1], SweepError::UnknownName { help, .. } if help.contains("`LGC latch left`")));
    assert!(matches!(&errs[2], SweepError::UnknownName { kind: "latch", help, .. } if help.contains("`Cover latches`")));
    // Nothing close: the names there are.
    let errs = resolve(&[vary("slot:zzzz:1")], &[], &sc, &ctx(&u)).expect_err("unknown slot");
    assert!(matches!(&errs[0], SweepError::UnknownName { help, .. } if help.contains("the scene has `PCB slot 1`")));
    let errs = resolve(&[], &[rate("noise_spikes:5:3:ROB_X:0.5")], &sc, &ctx(&u)).expect_err("unknown arm");
    assert!(matches!(&errs[0], SweepError::UnknownName { kind: "arm", .. }));
    let errs = resolve(&[vary("latency:100000")], &[], &sc, &ctx(&u)).expect_err("latency past the limit");
    assert!(matches!(&errs[0], SweepError::InvalidValue { .. }));
}

#[test]
fn draws_are_reproducible_and_applied() {
    let sc = scene();
    let u = units();
    let v = resolve(&[vary("pose:PCB2:0.5:1"), vary("latch:*:0.2"), vary("noise:0.3"), vary("latency:40")], &[rate("missing_part:PCB3:1"), rate("missing_part:PCB1:0")], &sc, &ctx(&u)).expect("resolves");
    let config = SimConfig { latency: 2, ..SimConfig::default() };
    let a = v.draw(&sc, &config, 42);
    let b = v.draw(&sc, &config, 42);
    assert_eq!(a.values, b.values);
    assert_ne!(a.values, v.draw(&sc, &config, 43).values);
    assert_eq!(a.config.seed, 42);
    let pcb2 = sc.parts.iter().position(|p| p.name.get_ref() == "PCB2").expect("PCB2");
    let dx = a.values["pose:PCB2:x"];
    assert_eq!(a.scene.parts[pcb2].position[0], sc.parts[pcb2].position[0] + dx);
    assert_eq!(a.scene.parts[pcb2].tilt[0], sc.parts[pcb2].tilt[0] + a.values["pose:PCB2:tilt_x"]);
    assert_eq!(a.scene.parts[pcb2].position[2], sc.parts[pcb2].position[2], "z stays");
    let f = a.values["latch:LGC latch left:stiffness"];
    assert!(f > 0.0 && (a.scene.latches[0].e - sc.latches[0].e * f).abs() < 1e-9);
    assert_eq!(a.config.force_noise, config.force_noise * a.values["noise:factor"]);
    let extra = a.values["latency:ms"];
    assert_eq!(f64::from(a.config.latency - 2) * 4.0, extra);
    assert!((0.0..=40.0).contains(&extra));
    // p = 1 always, p = 0 never.
    for seed in 0..50 {
        let d = v.draw(&sc, &config, seed);
        assert_eq!(d.values["fault:missing_part:PCB3"], 1.0);
        assert_eq!(d.values["fault:missing_part:PCB1"], 0.0);
        assert!(d.config.faults.contains(&Fault::MissingPart { part: "PCB3".into() }));
        assert!(!d.config.faults.contains(&Fault::MissingPart { part: "PCB1".into() }));
    }
}

#[test]
fn wilson_interval_matches_the_formula() {
    let [lo, hi] = wilson(0, 10);
    assert_eq!(lo, 0.0);
    assert!((hi - 0.277_533).abs() < 1e-5, "{hi}");
    let [lo, hi] = wilson(10, 10);
    assert!((lo - 0.722_467).abs() < 1e-5 && hi == 1.0, "{lo} {hi}");
    let [lo, hi] = wilson(94, 100);
    assert!((lo - 0.875_2).abs() < 1e-3 && (hi - 0.972_2).abs() < 1e-3, "{lo} {hi}");
    assert_eq!(wilson(0, 0), [0.0, 1.0]);
}

fn identity() -> Identity {
    Identity {
        plan: "plan.xml".into(),
        plan_hash: super::hash("plan"),
        scene: "scene.toml".into(),
        scene_hash: super::hash("scene"),
        cell: "built-in".into(),
        cell_hash: String::new(),
        seed: 1,
        runs: 6,
        vary: vec!["pose:PCB2:0.5".into()],
        fault_rate: Vec::new(),
        fault: Vec::new(),
        force_source: "sensor".into(),
        settings: vec!["cycle=0.004".into()],
        skillc: "0.1.0".into(),
    }
}

fn failure(step: usize, transition: &str, message: &str) -> Failure {
    Failure {
        step: Some(step),
        task: "Insert PCB2".into(),
        skill: "Insert 2".into(),
        state: "descend".into(),
        transition: transition.into(),
        goal: Some("not_inserted".into()),
        result: "failure".into(),
        code: None,
        message: Some(message.into()),
    }
}

fn record(index: u64, outcome: Outcome, time: f64, failure: Option<Failure>) -> RunRecord {
    let mut vary = BTreeMap::new();
    vary.insert("pose:PCB2:x".to_string(), index as f64 * 0.1 - 0.25);
    vary.insert("fault:missing_part:PCB3".to_string(), if index == 5 { 1.0 } else { 0.0 });
    let mut retries_by_step = BTreeMap::new();
    if index == 2 {
        retries_by_step.insert(12, 2);
    }
    RunRecord { index, seed: run_seed(1, index), outcome, time, cycles: (time / 0.004) as u64, retries: retries_by_step.values().sum(), retries_by_step, failure, vary }
}

fn records() -> Vec<RunRecord> {
    vec![
        record(0, Outcome::Success, 48.0, None),
        record(1, Outcome::Failure, 20.0, Some(failure(12, "TCF", "at 20 s"))),
        record(2, Outcome::Success, 49.0, None),
        record(3, Outcome::Failure, 21.0, Some(failure(12, "TCF", "at 21 s"))),
        record(4, Outcome::Success, 47.0, None),
        record(5, Outcome::Error, 30.0, Some(failure(8, "!timeout", "at 30 s"))),
    ]
}

fn steps() -> Vec<StepInfo> {
    vec![StepInfo { step: 12, task: "Insert PCB2".into(), skill: "Insert 2".into(), arm: 1 }]
}

#[test]
fn summary_groups_failures_and_takes_percentiles() {
    let s = summarize(&identity(), &steps(), 0..6, &records(), None);
    assert!(s.complete);
    assert_eq!((s.success.successes, s.finished), (3, 6));
    assert_eq!(s.success.rate, 0.5);
    assert_eq!(s.success.wilson95, wilson(3, 6));
    assert_eq!((s.outcomes.success, s.outcomes.failure, s.outcomes.error), (3, 2, 1));
    // By step, then most frequent; messages (which hold times) do not split causes.
    assert_eq!(s.failures.len(), 2);
    assert_eq!((s.failures[0].cause.step, s.failures[0].count, s.failures[0].runs.clone()), (Some(8), 1, vec![5]));
    assert_eq!((s.failures[1].cause.transition.as_str(), s.failures[1].count, s.failures[1].runs.clone()), ("TCF", 2, vec![1, 3]));
    assert_eq!(s.failures[1].cause.message, None);
    let c = s.cycle_time.expect("successes");
    assert_eq!((c.runs, c.p50, c.p95, c.max, c.mean), (3, 48.0, 49.0, 49.0, 48.0));
    assert_eq!((s.retries.total, s.retries.runs_with_retries, s.retries.max_in_run), (2, 1, 2));
    assert_eq!(s.retries.per_step[0].skill, "Insert 2");
    assert_eq!(s.failed_runs.iter().map(|f| f.index).collect::<Vec<_>>(), vec![1, 3, 5]);
    assert_eq!(s.failed_runs[0].failure.as_ref().and_then(|f| f.message.as_deref()), Some("at 20 s"));

    let partial: Vec<RunRecord> = records().into_iter().filter(|r| r.index != 2 && r.index != 3).collect();
    let s = summarize(&identity(), &steps(), 0..6, &partial, None);
    assert!(!s.complete);
    assert_eq!(s.unfinished, vec![[2, 4]]);
    assert_eq!(gaps(0..10, &partial), vec![[2, 4], [6, 10]]);
}

#[test]
fn shard_slices_are_disjoint_and_cover_the_runs() {
    for runs in [0u64, 1, 5, 8, 100, 101] {
        for n in 1..=7u64 {
            let mut next = 0;
            for k in 0..n {
                let r = Shard { index: k, count: n }.slice(runs);
                assert_eq!(r.start, next, "{runs} runs, {k}/{n}");
                next = r.end;
            }
            assert_eq!(next, runs);
        }
    }
    assert_eq!("2/4".parse::<Shard>().ok(), Some(Shard { index: 2, count: 4 }));
    for bad in ["4/4", "1/0", "a/2", "3", "-1/2"] {
        assert!(matches!(bad.parse::<Shard>(), Err(SweepError::InvalidShard { .. })), "{bad}");
    }
}

fn shard_file(k: u64, n: u64, runs: &[RunRecord]) -> ShardFile {
    let r = Shard { index: k, count: n }.slice(6);
    ShardFile {
        format: FORMAT.into(),
        sweep: identity(),
        steps: steps(),
        shard: Shard { index: k, count: n },
        range: [r.start, r.end],
        complete: true,
        runs: runs.iter().filter(|x| r.contains(&x.index)).cloned().collect(),
    }
}

#[test]
fn shard_files_read_back_exactly_and_merge_into_the_whole() {
    let all = records();
    let files: Vec<(String, ShardFile)> = (0..3).rev().map(|k| (format!("s{k}.json"), shard_file(k, 3, &all))).collect();
    // Written and read back: the same records to the last bit (serde_json's float_roundtrip).
    let mut odd = all.clone();
    odd[0].time = 47.752_000_000_000_01;
    odd[0].vary.insert("x".into(), 0.1 + 0.2);
    {
        use rand::{RngExt, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        for i in 0..2000 {
            let v: f64 = rng.random::<f64>() * 10f64.powi(i % 12 - 6);
            odd[1].vary.insert(format!("v{i}"), v);
        }
    }
    let text = serde_json::to_string_pretty(&shard_file(0, 1, &odd)).expect("serializes");
    assert_eq!(ShardFile::parse("a.json", &text).expect("reads").runs, odd);

    let (id, st, merged) = merge(&files).expect("merges");
    assert_eq!((id, st), (identity(), steps()));
    assert_eq!(merged, all);

    let mut other = files.clone();
    other[1].1.sweep.vary = vec!["pose:PCB2:0.6".into()];
    match merge(&other).expect_err("another sweep").as_slice() {
        [SweepError::ShardMismatch { field, file, ours, theirs, .. }] => {
            assert_eq!((*field, file.as_str(), ours.as_str(), theirs.as_str()), ("--vary", "s1.json", "pose:PCB2:0.5", "pose:PCB2:0.6"));
        }
        e => panic!("{e:?}"),
    }
    let mut other = files.clone();
    other[2].1.sweep.plan_hash = super::hash("another plan");
    assert!(matches!(merge(&other).expect_err("another plan").as_slice(), [SweepError::ShardMismatch { field: "plan text", .. }]));
    let missing = merge(&files[..2]).expect_err("a shard missing");
    assert!(matches!(missing.as_slice(), [SweepError::ShardCoverage { reason, .. }] if reason == "2 runs missing: 0..1"), "{missing:?}");
    let mut twice = files.clone();
    twice.push(files[0].clone());
    assert!(matches!(merge(&twice).expect_err("twice").as_slice(), [SweepError::ShardCoverage { reason, .. }] if reason.contains("twice")));
    let mut cut = files.clone();
    cut[0].1.runs.pop();
    cut[0].1.complete = false;
    assert!(matches!(merge(&cut).expect_err("interrupted").as_slice(), [SweepError::ShardCoverage { reason, .. }] if reason.contains("interrupted: `s2.json`")));
}

#[test]
fn shard_file_problems_are_named() {
    let bad = |text: &str| match ShardFile::parse("x.json", text) {
        Err(SweepError::ShardFile { reason, .. }) => reason,
        other => panic!("{other:?}"),
    };
    assert!(bad("{").starts_with("not JSON"));
    assert!(bad("{\"complete\": true}").contains("no `format`"));
    assert!(bad("{\"format\": \"skillc-sweep-shard/0\"}").contains("this skillc reads"));
    let mut f = shard_file(1, 3, &records());
    f.range = [0, 6];
    assert!(bad(&serde_json::to_string(&f).unwrap_or_default()).contains("is not slice 1/3"));
    let mut f = shard_file(1, 3, &records());
    f.runs.push(records()[0].clone());
    assert!(bad(&serde_json::to_string(&f).unwrap_or_default()).contains("outside its range"));
}

#[test]
fn the_report_page_has_one_chart_per_quantity_and_the_causes() {
    let all = records();
    let s = summarize(&identity(), &steps(), 0..6, &all, None);
    let page = html::render(&s, &all);
    assert!(page.starts_with("<!DOCTYPE html>"));
    assert_eq!(page.matches("<figure class=\"quantity\">").count(), 2);
    assert!(page.contains("id=\"causes\""));
    assert_eq!(page.matches("<rect class=\"cause\"").count(), 2);
    assert!(page.contains("→ not_inserted"));
    assert!(page.contains("Success: <b>50.0 %</b>"));
    // The fault key has two bins (injected or not), the offset ten.
    let b = html::bins(&all, "fault:missing_part:PCB3");
    assert_eq!(b.iter().map(|x| (x.runs, x.successes)).collect::<Vec<_>>(), vec![(5, 3), (1, 0)]);
    let b = html::bins(&all, "pose:PCB2:x");
    assert_eq!(b.len(), html::BINS);
    assert_eq!(b.iter().map(|x| x.runs).sum::<u64>(), 6);
    // Names are escaped.
    let mut odd = all.clone();
    odd[0].vary.insert("pose:<b>&:x".into(), 1.0);
    assert!(html::render(&s, &odd).contains("pose:&lt;b&gt;&amp;:x"));
}
