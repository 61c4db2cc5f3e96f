//! `skillc emit-rapid` as a process: outputs, source map, and nothing written on error.

use std::path::Path;
use std::process::Command;

#[path = "rapid_common/plans.rs"]
mod plans;

fn skillc() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_skillc"));
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

const PLAN: &str = "tests/fixtures/rapid/single_arm.xml";
const WEIGHTS: &str = "tests/fixtures/rapid/weights.json";

#[test]
fn writes_both_modules_and_the_map_into_a_directory() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = format!("{}/", dir.path().display());
    let map = dir.path().join("map.json");
    let status = skillc()
        .args(["emit-rapid", PLAN, "--force-weights", WEIGHTS, "-o", &out, "--map"])
        .arg(&map)
        .output()
        .expect("runs");
    assert!(status.status.success(), "{}", String::from_utf8_lossy(&status.stderr));
    let main = std::fs::read_to_string(dir.path().join("SkillcMain.mod")).expect("main module");
    let bg = std::fs::read_to_string(dir.path().join("SkillcForce.mod")).expect("background module");
    assert!(main.starts_with("MODULE SkillcMain\n") && bg.starts_with("MODULE SkillcForce\n"));
    let map: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&map).expect("map")).expect("json");
    let entries = map["entries"].as_array().expect("entries");
    // Every state block of the Insert net is mapped, with its action.
    let descend = entries.iter().find(|e| e["state"] == "descend" && e["skill"] == "Insert #1").expect("descend mapped");
    assert_eq!(descend["action"], "Insert PCB into housing");
    assert_eq!(descend["module"], "SkillcMain");
    let start = descend["start_line"].as_u64().expect("line") as usize;
    assert!(main.lines().nth(start - 1).is_some_and(|l| l.trim_start().starts_with("CASE ")));
    assert!(entries.iter().any(|e| e["module"] == "SkillcForce"));
}

#[test]
fn stdout_gets_the_motion_module_and_a_note_about_the_background() {
    let out = skillc().args(["emit-rapid", PLAN, "--force-weights", WEIGHTS, "--target", "robotware"]).output().expect("runs");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.starts_with("MODULE SkillcMain\n") && text.ends_with("ENDMODULE\n"));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--background"));
    let fc = skillc().args(["emit-rapid", PLAN, "--target", "force-control", "--indent", "4"]).output().expect("runs");
    assert!(fc.status.success(), "{}", String::from_utf8_lossy(&fc.stderr));
    let text = String::from_utf8_lossy(&fc.stdout);
    assert!(text.contains("\n    PROC main()\n        BookErrNo e_skc_retry;\n"), "{text}");
    assert!(text.contains("FCCondWaitWhile;"));
}

#[test]
fn an_error_names_skill_state_and_action_and_writes_nothing() {
    let dir = tempfile::tempdir().expect("temp dir");
    let main = dir.path().join("MAIN.mod");
    let map = dir.path().join("map.json");
    std::fs::write(&main, "old").expect("seed file");
    // A cell with a wrist F/T sensor whose analog inputs are not given.
    let cell = dir.path().join("cell.json");
    let builtin = skillc::cell::Cell::default_dual_arm();
    let mut v = serde_json::to_value(&builtin).expect("cell json");
    v["forceSource"] = serde_json::json!("ftSensor");
    std::fs::write(&cell, serde_json::to_string(&v).expect("json")).expect("cell file");
    let out = skillc()
        .args(["emit-rapid", PLAN, "--cell"])
        .arg(&cell)
        .arg("-o")
        .arg(&main)
        .arg("--map")
        .arg(&map)
        .output()
        .expect("runs");
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("skillc::rapid::no_force_source"), "{err}");
    assert!(err.contains("Insert #1") && err.contains("descend") && err.contains("Insert PCB into housing"), "{err}");
    assert!(err.contains("--force-inputs"), "{err}");
    assert_eq!(std::fs::read_to_string(&main).expect("still there"), "old");
    assert!(!map.exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").filter_map(|e| e.ok()).collect();
    assert_eq!(leftovers.len(), 2, "temporary files left: {leftovers:?}");
    assert!(Path::new(&main).exists());
}

#[test]
fn bad_options_are_usage_errors() {
    let out = skillc().args(["emit-rapid", PLAN, "--indent", "3"]).output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
    let out = skillc().args(["emit-rapid", PLAN, "--task", "ROB_R"]).output().expect("runs");
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("UNIT=VALUE"));
}

#[test]
fn without_force_options_a_force_plan_is_an_error_naming_both_options() {
    // The built-in cell estimates forces from motor torques. Without --force-weights or
    // --force-inputs nothing says how, so the module is not written (weights of the
    // built-in arm model at one pose are not a silent default).
    let dir = tempfile::tempdir().expect("temp dir");
    let out_dir = format!("{}/", dir.path().display());
    let out = skillc().args(["emit-rapid", PLAN, "-o", &out_dir]).output().expect("runs");
    assert_eq!(out.status.code(), Some(1), "{}", String::from_utf8_lossy(&out.stderr));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("skillc::rapid::no_force_source"), "{err}");
    assert!(err.contains("Insert #1") && err.contains("descend") && err.contains("Insert PCB into housing"), "{err}");
    assert!(err.contains("--force-weights") && err.contains("--force-inputs"), "{err}");
    assert!(!dir.path().join("SkillcMain.mod").exists() && !dir.path().join("SkillcForce.mod").exists());
    // With the fixture weights it emits.
    let ok = skillc().args(["emit-rapid", PLAN, "--force-weights", WEIGHTS, "-o", &out_dir]).output().expect("runs");
    assert_eq!(ok.status.code(), Some(0), "{}", String::from_utf8_lossy(&ok.stderr));
}

#[test]
fn a_module_past_the_program_memory_is_a_warning_with_its_size() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = format!("{}/", dir.path().display());
    // Within the default (16 MiB): no warning.
    let quiet = skillc().args(["emit-rapid", PLAN, "--force-weights", WEIGHTS, "-o", &out]).output().expect("runs");
    assert!(quiet.status.success());
    assert!(!String::from_utf8_lossy(&quiet.stderr).contains("program_memory"));
    let size = std::fs::metadata(dir.path().join("SkillcMain.mod")).expect("main module").len();
    // One byte less program memory than the module needs: the module is still written, the
    // warning gives its size, the bound and what to do, and the command succeeds.
    let limit = (size - 1).to_string();
    let loud = skillc().args(["emit-rapid", PLAN, "--force-weights", WEIGHTS, "-o", &out, "--program-memory", &limit]).output().expect("runs");
    let stderr = String::from_utf8_lossy(&loud.stderr);
    assert!(loud.status.success(), "{stderr}");
    assert!(stderr.contains("skillc::rapid::program_memory"), "{stderr}");
    assert!(stderr.contains(&format!("is {size} bytes")) && stderr.contains(&format!("the {limit} bytes")), "{stderr}");
    assert!(stderr.contains("split the plan"), "{stderr}");
    assert_eq!(std::fs::metadata(dir.path().join("SkillcMain.mod")).expect("still written").len(), size);
    // Exactly the module's size fits.
    let fits = skillc().args(["emit-rapid", PLAN, "--force-weights", WEIGHTS, "-o", &out, "--program-memory", &size.to_string()]).output().expect("runs");
    assert!(!String::from_utf8_lossy(&fits.stderr).contains("program_memory"));
    // As JSON, the warning is a diagnostic with its code and severity.
    let json = skillc().args(["emit-rapid", PLAN, "--force-weights", WEIGHTS, "-o", &out, "--program-memory", &limit, "--format", "json"]).output().expect("runs");
    let text = String::from_utf8_lossy(&json.stdout);
    assert!(text.contains("skillc::rapid::program_memory") && text.contains("warning"), "{text}");
}

#[test]
fn a_large_module_streams_through_a_temporary_file_and_a_missing_tmpdir_writes_nothing() {
    // 100 Inserts of one part: more than the 64 instances from which the skill PROCs go
    // through a temporary file (docs/rapid.md).
    let dir = tempfile::tempdir().expect("temp dir");
    let plan = dir.path().join("large.xml");
    std::fs::write(&plan, plans::sibling_inserts(100)).expect("plan");
    let run = |tmpdir: &Path, out: &Path| {
        skillc()
            .env("TMPDIR", tmpdir)
            // Two threads: the PROCs are written in parallel runs, the path that spills.
            .env("RAYON_NUM_THREADS", "2")
            .args(["emit-rapid", "--force-weights", WEIGHTS, "-o"])
            .arg(out)
            .arg(&plan)
            .output()
            .expect("runs")
    };
    let good = dir.path().join("good/");
    let ok = run(dir.path(), &good);
    assert!(ok.status.success(), "{}", String::from_utf8_lossy(&ok.stderr));
    let main = std::fs::read_to_string(good.join("SkillcMain.mod")).expect("main module");
    assert!(main.starts_with("MODULE SkillcMain\n") && main.ends_with("ENDMODULE\n"));
    // Every skill's PROCs are there once, after every declaration.
    assert_eq!(main.matches("  PROC r_Insert_").count(), 100);
    let last_decl = main.rfind("\n  CONST ").expect("declarations");
    let first_proc = main.find("\n  PROC ").expect("PROCs");
    assert!(last_decl < first_proc, "a declaration after the first PROC");
    // Without a usable TMPDIR: an error that says so, and no module.
    let bad = dir.path().join("bad/");
    std::fs::create_dir_all(&bad).expect("dir");
    let failed = run(&dir.path().join("no such dir"), &bad);
    assert!(!failed.status.success());
    let err = String::from_utf8_lossy(&failed.stderr);
    assert!(err.contains("the temporary file for the skill PROCs in"), "{err}");
    assert!(!bad.join("SkillcMain.mod").exists() && !bad.join("SkillcForce.mod").exists());
}
