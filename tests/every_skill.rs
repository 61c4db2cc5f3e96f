//! Every standard skill through every stage, as a user runs them: for each of the ten
//! skills of `stdlib_skills/`, its file checks clean; the example plan that uses it links
//! with it; `skillc run` ends in success with every step of that skill successful;
//! `emit-rapid` writes modules for both targets that rapidchecker accepts; and the emitted
//! modules, run in the RAPID reference interpreter on the same simulator (F/T sensor, the
//! module's analog-input force path), give the same per-step results (skill, arm, result,
//! goal) as the skill interpreter: every step, on robotware and under the Force Control
//! option.

#[path = "rapid_common/checker.rs"]
mod checker;

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

/// (skill, example plan, extra arguments). SearchRotationalContact runs inside BayonetMount
/// in the desk lamp; on its own it turns the dial of `tests/fixtures/every_skill/dial` to
/// its stop.
const MATRIX: &[(&str, &str, &[&str])] = &[
    ("PickUp", "examples/plc_io_module/plan.xml", &[]),
    ("Place", "examples/plc_io_module/plan.xml", &[]),
    ("Transfer", "examples/plc_io_module/plan.xml", &[]),
    ("Insert", "examples/plc_io_module/plan.xml", &[]),
    ("Snapfit", "examples/plc_io_module/plan.xml", &[]),
    ("PickUpAndInsert", "examples/plc_io_module/plan.xml", &["--prefer", "PickUpAndInsert"]),
    ("Screw", "examples/desk_lamp/plan.xml", &[]),
    ("BayonetMount", "examples/desk_lamp/plan.xml", &[]),
    ("SearchRotationalContact", "tests/fixtures/every_skill/dial/plan.xml", &[]),
    ("SpiralSearchInsert", "examples/peg_in_hole/plan.xml", &[]),
];

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn skillc(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_skillc")).current_dir(root()).args(args).output().expect("skillc runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

/// The example runs of the matrix: each (plan, arguments) once.
fn examples() -> Vec<(&'static str, &'static [&'static str])> {
    let mut v: Vec<(&str, &[&str])> = Vec::new();
    for (_, plan, args) in MATRIX {
        if !v.iter().any(|(p, a)| p == plan && a == args) {
            v.push((plan, args));
        }
    }
    v
}

/// Per step of a run's progress lines (`[ 40.592 s] step 20 TASK / SKILL / arm 1: RESULT in
/// 1.10 s`): the skill, the arm and the result with its goal.
fn steps(stdout: &str) -> BTreeMap<u32, (String, String, String)> {
    let mut out = BTreeMap::new();
    for line in stdout.lines() {
        let Some(rest) = line.split_once("] step ").map(|(_, r)| r) else { continue };
        let Some((head, result)) = rest.split_once(": ") else { continue };
        let result = result.rsplit_once(" in ").map_or(result, |(r, _)| r).to_string();
        let mut parts = head.split(" / ");
        let (Some(first), Some(skill), Some(arm)) = (parts.next(), parts.next(), parts.next()) else { continue };
        let Some(n) = first.split_whitespace().next().and_then(|n| n.parse().ok()) else { continue };
        out.insert(n, (skill.to_string(), arm.to_string(), result));
    }
    out
}

#[test]
fn the_matrix_covers_every_stdlib_skill() {
    let mut files: Vec<String> = std::fs::read_dir(root().join("stdlib_skills"))
        .expect("stdlib dir")
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".skill"))
        .collect();
    files.sort();
    assert_eq!(files.len(), 10, "{files:?}");
    let (code, out, err) = skillc(&["explain", "--list"]);
    assert_eq!(code, 0, "{err}");
    for f in &files {
        let text = std::fs::read_to_string(root().join("stdlib_skills").join(f)).expect("skill file");
        let name = text.lines().find_map(|l| l.strip_prefix("skill ")).and_then(|l| l.split([' ', '=']).next()).expect("a skill");
        assert!(MATRIX.iter().any(|(s, _, _)| *s == name), "{name} ({f}) has no row in the matrix");
    }
    assert!(!out.is_empty());
}

#[test]
fn every_stdlib_skill_checks_clean() {
    for entry in std::fs::read_dir(root().join("stdlib_skills")).expect("stdlib dir").filter_map(|e| e.ok()) {
        let path = entry.path();
        let (code, out, err) = skillc(&["check", path.to_str().expect("utf-8 path")]);
        assert_eq!(code, 0, "{}: {out}{err}", path.display());
        assert!(!err.contains('⚠') && !err.contains("warning"), "{}: {err}", path.display());
    }
}

#[test]
fn every_skill_links_and_runs_to_success_in_its_example() {
    for (plan, args) in examples() {
        let mut a = vec!["run", plan, "--force-source", "sensor"];
        a.extend_from_slice(args);
        let (code, out, err) = skillc(&a);
        assert_eq!(code, 0, "{plan} {args:?}: {out}{err}");
        let steps = steps(&out);
        for (skill, _, _) in MATRIX.iter().filter(|(_, p, x)| *p == plan && *x == args) {
            let runs: Vec<_> = steps.values().filter(|(s, _, _)| s.rsplit_once(' ').is_some_and(|(t, _)| t == *skill)).collect();
            assert!(!runs.is_empty(), "{plan} {args:?} runs no {skill}: {steps:?}");
            assert!(runs.iter().all(|(_, _, r)| r.starts_with("success")), "{skill} in {plan}: {runs:?}");
        }
        // The linked program names the skill too (link as its own stage).
        let mut l = vec!["link", plan];
        l.extend_from_slice(args);
        let (code, table, err) = skillc(&l);
        assert_eq!(code, 0, "{plan}: {err}");
        for (skill, _, _) in MATRIX.iter().filter(|(_, p, x)| *p == plan && *x == args) {
            assert!(table.lines().any(|row| row.split_whitespace().any(|w| w == *skill)), "link of {plan} has no {skill}:\n{table}");
        }
    }
}

#[test]
fn every_example_emits_rapid_that_rapidchecker_accepts_on_both_targets() {
    let dir = tempfile::tempdir().expect("tempdir");
    let mut modules = Vec::new();
    for (i, (plan, args)) in examples().into_iter().enumerate() {
        for target in ["robotware", "force-control"] {
            let out = dir.path().join(format!("{i}-{target}/"));
            let out_s = out.to_str().expect("utf-8").to_string();
            let mut a = vec!["emit-rapid", plan, "--target", target, "-o", &out_s];
            a.extend_from_slice(args);
            if target == "robotware" {
                // The F/T sensor's analog inputs of the plan's arms (docs/rapid.md).
                let inputs = if plan.contains("desk_lamp") { "tests/fixtures/every_skill/inputs_rob_1.json" } else { "tests/fixtures/rapid/inputs.json" };
                a.extend(["--force-inputs", inputs]);
            }
            let (code, _, err) = skillc(&a);
            assert_eq!(code, 0, "{plan} {target}: {err}");
            for e in std::fs::read_dir(&out).expect("modules").filter_map(|e| e.ok()) {
                let text = std::fs::read_to_string(e.path()).expect("module");
                modules.push((format!("{i}_{target}_{}", e.file_name().to_string_lossy().trim_end_matches(".mod")), text));
            }
        }
    }
    assert!(modules.len() >= 2 * examples().len(), "{} modules", modules.len());
    checker::check_all(&modules, 2).unwrap_or_else(|e| panic!("rapidchecker: {e}"));
}

#[test]
fn the_emitted_modules_run_to_the_same_results_as_the_interpreter() {
    for (plan, args) in examples() {
        let mut a = vec!["run", plan, "--force-source", "sensor"];
        a.extend_from_slice(args);
        let (code, out, err) = skillc(&a);
        assert_eq!(code, 0, "{plan}: {err}");
        let reference = steps(&out);
        assert!(!reference.is_empty());
        for target in ["robotware", "force-control"] {
            let mut r = a.clone();
            r.extend(["--engine", "rapid", "--target", target]);
            let (code, out, err) = skillc(&r);
            assert_eq!(code, 0, "{plan} on {target}: {out}{err}");
            assert_eq!(steps(&out), reference, "{plan} {args:?}: the RAPID engine ({target}) and the interpreter differ");
        }
    }
}

/// The emitted RAPID of the examples this matrix adds (the PLC I/O module's and the
/// peg-in-hole's are snapshotted by tests/rapid_plans.rs and tests/peg_in_hole.rs): the desk
/// lamp and the dial, both targets, every module written.
#[test]
fn emitted_rapid_of_the_turning_examples_is_snapshotted() {
    let dir = tempfile::tempdir().expect("tempdir");
    for (name, plan, inputs) in [
        ("desk_lamp", "examples/desk_lamp/plan.xml", "tests/fixtures/every_skill/inputs_rob_1.json"),
        ("dial", "tests/fixtures/every_skill/dial/plan.xml", "tests/fixtures/rapid/inputs.json"),
    ] {
        for target in ["robotware", "force-control"] {
            let out = dir.path().join(format!("{name}-{target}/"));
            let out_s = out.to_str().expect("utf-8").to_string();
            let mut a = vec!["emit-rapid", plan, "--target", target, "-o", &out_s];
            if target == "robotware" {
                a.extend(["--force-inputs", inputs]);
            }
            let (code, _, err) = skillc(&a);
            assert_eq!(code, 0, "{plan} {target}: {err}");
            let mut files: Vec<_> = std::fs::read_dir(&out).expect("modules").filter_map(|e| e.ok()).map(|e| e.path()).collect();
            files.sort();
            for f in files {
                let module = f.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                let text = std::fs::read_to_string(&f).expect("module");
                insta::assert_snapshot!(format!("{name}_{target}_{module}"), text);
            }
        }
    }
}
