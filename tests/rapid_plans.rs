//! `emit-rapid` on plans: the PLC I/O module example and every plan in
//! tests/fixtures/rapid, both targets: snapshots, rapidchecker, unique declarations; the
//! hostile-names plan emits the statements of its plain twin.

#[path = "rapid_common/checker.rs"]
mod checker;
#[path = "rapid_common/plans.rs"]
mod plans;

use skillc::rapid::{emit_program, Emitted, Options, Target};

fn emit(path: &str, target: Target) -> Emitted {
    let prog = plans::program(path);
    emit_program(&prog, &Options { target, force: plans::weights(), ..Options::default() }).unwrap_or_else(|e| panic!("{path}: {e:?}"))
}

fn assert_unique(name: &str, text: &str) {
    let decl = plans::declared(text);
    let mut seen = std::collections::HashSet::new();
    for d in &decl {
        assert!(seen.insert(d), "{name}: `{d}` declared twice");
    }
    assert!(decl.len() > 10, "{name}: {} declarations", decl.len());
}

/// Every guard on an orientation angle goes through `f_skc_angdiff` (a raw difference
/// of 180 and -180 degrees is a full turn), and the module declares the function once.
fn assert_angles_wrapped(name: &str, text: &str) {
    let mut guards = 0;
    for line in text.lines().filter(|l| l.trim_start().starts_with("IF ") || l.trim_start().starts_with("ELSEIF ")) {
        for (at, _) in line.match_indices("EulerZYX(") {
            guards += 1;
            assert!(line[..at].ends_with("f_skc_angdiff("), "{name}: unwrapped angle comparison in `{}`", line.trim());
        }
    }
    assert!(guards > 0, "{name}: no orientation guard to check");
    assert_eq!(text.matches("FUNC num f_skc_angdiff(num n_a, num n_b)").count(), 1, "{name}");
}

fn check_snapshot(label: &str, out: &Emitted, target: Target) {
    insta::assert_snapshot!(format!("{label}_{}", target.name()), out.main.text);
    if let Some(b) = &out.background {
        insta::assert_snapshot!(format!("{label}_{}_background", target.name()), b.text);
    }
}

#[test]
fn plc_io_module_example() {
    let mut modules = Vec::new();
    for target in [Target::Robotware, Target::ForceControl] {
        let out = emit("examples/plc_io_module/plan.xml", target);
        assert_unique("example", &out.main.text);
        // Both arms, ordered by sync points.
        assert!(out.main.text.contains("IF GetTaskName() = \"T_ROB_R\" THEN"));
        assert!(out.main.text.contains("ELSEIF GetTaskName() = \"T_ROB_L\" THEN"));
        assert!(out.main.text.contains("WaitSyncTask s_sync_1, t_skc_arms"));
        assert_eq!(out.background.is_some(), target == Target::Robotware);
        assert_angles_wrapped("example", &out.main.text);
        check_snapshot("plc_io_module", &out, target);
        modules.push((format!("example_{}", target.name()), out.main.text.clone()));
        if let Some(b) = out.background {
            modules.push((format!("example_{}_bg", target.name()), b.text));
        }
    }
    checker::check_all(&modules, 2).unwrap_or_else(|e| panic!("{e}"));
}

#[test]
fn fixture_plans() {
    let mut modules = Vec::new();
    insta::glob!("fixtures/rapid/*.xml", |path| {
        let rel = path.strip_prefix(plans::root()).expect("inside the repo").to_string_lossy().to_string();
        let label = path.file_stem().map(|s| s.to_string_lossy().to_string()).unwrap_or_default();
        for target in [Target::Robotware, Target::ForceControl] {
            let out = emit(&rel, target);
            assert_unique(&label, &out.main.text);
            check_snapshot(&label, &out, target);
            modules.push((format!("{label}_{}", target.name()), out.main.text.clone()));
            if let Some(b) = out.background {
                modules.push((format!("{label}_{}_bg", target.name()), b.text));
            }
        }
    });
    assert!(modules.len() >= 6, "{}", modules.len());
    checker::check_all(&modules, 2).unwrap_or_else(|e| panic!("{e}"));
}

/// Comments dropped, strings blanked, identifiers renamed by first appearance.
fn skeleton(text: &str) -> Vec<String> {
    let mut names: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
    let mut out = Vec::new();
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with('!') || t.is_empty() {
            continue;
        }
        let mut norm = String::new();
        let mut rest = t;
        while let Some(c) = rest.chars().next() {
            if c == '"' {
                let close = rest[1..].find('"').expect("string closed on its line");
                norm.push_str("\"S\"");
                rest = &rest[close + 2..];
            } else if c.is_ascii_alphabetic() || c == '_' {
                let end = rest.find(|x: char| !(x.is_ascii_alphanumeric() || x == '_')).unwrap_or(rest.len());
                let k = names.len();
                let id = *names.entry(rest[..end].to_ascii_lowercase()).or_insert(k);
                norm.push_str(&format!("#{id}"));
                rest = &rest[end..];
            } else {
                norm.push(c);
                rest = &rest[c.len_utf8()..];
            }
        }
        out.push(norm);
    }
    out
}

#[test]
fn hostile_plan_emits_only_what_its_plain_twin_emits() {
    for target in [Target::Robotware, Target::ForceControl] {
        let plain = emit("tests/fixtures/rapid/single_arm.xml", target);
        let evil = emit("tests/fixtures/rapid/hostile_names.xml", target);
        assert_eq!(skeleton(&plain.main.text), skeleton(&evil.main.text), "{target:?}");
        for line in evil.main.text.lines() {
            assert!(line.is_ascii(), "{line}");
            let code = line.split('!').next().unwrap_or("");
            let outside: String = code.split('"').step_by(2).collect::<Vec<_>>().join(" ");
            for word in outside.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
                assert!(!["v100", "tool0"].contains(&word), "plan text in code: {line}");
            }
            assert_ne!(code.trim(), "Stop;", "plan text in code: {line}");
        }
        // The 200-character action name is cut in comments and never an identifier.
        assert!(evil.main.text.contains("! actions LLLL"));
        assert!(!evil.main.text.contains(&"L".repeat(61)));
    }
}
