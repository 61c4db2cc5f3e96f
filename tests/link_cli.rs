//! `skillc link` as a process, against the real standard library.

use std::process::Command;

use skillc::program::Program;

#[path = "rapid_common/plans.rs"]
mod plans;

const EXAMPLE: &str = "examples/plc_io_module/plan.xml";

fn skillc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skillc")).args(args).output().expect("runs")
}

fn stdout(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Table 12.1: (task or "", activity, arm, speed, template, nr) of the rows that are not
/// inserted transfers.
const TABLE_12_1: &[(&str, u32, &str, &str, &str)] = &[
    ("PickUp", 2, "100 mm/s", "PickUp", "1"),
    ("Transfer", 2, "400 mm/s", "Transfer", "1"),
    ("Place", 2, "100 mm/s", "Place", "1"),
    ("PickUp", 1, "100 mm/s", "PickUp", "2"),
    ("Insert", 1, "50 mm/s", "Insert", "1"),
    ("PickUp", 1, "100 mm/s", "PickUp", "3"),
    ("Insert", 1, "50 mm/s", "Insert", "2"),
    ("PickUp", 1, "100 mm/s", "PickUp", "4"),
    ("Insert", 1, "50 mm/s", "Insert", "3"),
    ("PickUp", 2, "100 mm/s", "PickUp", "5"),
    ("Place", 2, "100 mm/s", "Place", "2"),
    ("PickUp", 2, "100 mm/s", "PickUp", "6"),
    ("Transfer", 2, "400 mm/s", "Transfer", "2"),
    ("Place", 2, "100 mm/s", "Place", "3"),
    ("Snap", 1, "50 mm/s", "Snapfit", "1"),
    ("Snap", 1, "50 mm/s", "Snapfit", "2"),
    ("PickUp", 1, "100 mm/s", "PickUp", "7"),
    ("Transfer", 1, "100 mm/s", "Transfer", "3"),
    ("Place", 1, "100 mm/s", "Place", "4"),
    ("Snap", 1, "50 mm/s", "Snapfit", "3"),
];

#[test]
fn example_table_matches_table_12_1() {
    let out = skillc(&["link", EXAMPLE]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = stdout(&out);
    // Split at two or more spaces: the columns.
    let rows: Vec<Vec<String>> = text
        .lines()
        .skip(2)
        .filter(|l| !l.starts_with('*'))
        .map(|l| l.split("  ").map(str::trim).filter(|c| !c.is_empty()).map(String::from).collect())
        .collect();
    let plan_rows: Vec<(String, u32, String, String, String)> = rows
        .iter()
        .filter(|r| !r.iter().any(|c| c == "(transfer)"))
        .map(|r| {
            let n = r.len();
            (r[n - 5].clone(), r[n - 4].parse().unwrap(), r[n - 3].clone(), r[n - 2].clone(), r[n - 1].clone())
        })
        .collect();
    let expected: Vec<_> = TABLE_12_1.iter().map(|(a, arm, v, k, n)| (a.to_string(), *arm, v.to_string(), k.to_string(), n.to_string())).collect();
    assert_eq!(plan_rows, expected);
    for task in ["Provide Housing", "Insert PCB1", "Insert PCB2", "Insert PCB3", "Install Light Guide", "Install Light Guide Cover", "Install Cover"] {
        assert_eq!(text.matches(&format!("  {task}  ")).count(), 1, "task {task} once");
    }
    insta::assert_snapshot!("link_example_table_stdlib", text);
}

#[test]
fn prefer_pickup_and_insert() {
    let out = skillc(&["link", EXAMPLE, "--prefer", "PickUpAndInsert"]);
    assert!(out.status.success());
    let text = stdout(&out);
    for n in 1..=3 {
        assert!(text.lines().any(|l| l.contains("PickUp ") && l.trim_end().ends_with(&format!("PickUpAndInsert  {n}"))), "{text}");
    }
    assert_eq!(text.matches("(cont.)").count(), 3);
}

#[test]
fn json_program_is_written_atomically_and_parses() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("program.json");
    let out = skillc(&["link", EXAMPLE, "--emit", "json", "-o", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(out.stdout.is_empty());
    let p: Program = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    assert_eq!(p.tasks.len(), 7);
    assert_eq!(p.arms.iter().map(|a| a.mec_unit.as_str()).collect::<Vec<_>>(), ["ROB_R", "ROB_L"]);
    assert_eq!(p.ordered().filter(|(_, s)| !s.inserted).map(|(_, s)| s.actions.len()).sum::<usize>(), 20);
}

#[test]
fn errors_exit_1_and_leave_the_output_alone() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("program.json");
    std::fs::write(&path, "keep").unwrap();
    for plan in ["tests/fixtures/link/ambiguous.xml", "tests/fixtures/plan/doctype_entity_expansion.xml", "tests/fixtures/plan/malformed.xml"] {
        let out = skillc(&["link", plan, "--emit", "json", "-o", path.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(1), "{plan}");
        assert!(String::from_utf8_lossy(&out.stderr).contains("skillc::"), "{plan}");
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "keep");
    }
    let out = skillc(&["link", "no/such/plan.xml"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn cell_files() {
    let dir = tempfile::tempdir().unwrap();
    let good = dir.path().join("cell.json");
    let doc = std::fs::read_to_string("docs/cell.md").unwrap();
    let json = doc.split("```json cell\n").nth(1).and_then(|s| s.split("```").next()).unwrap();
    std::fs::write(&good, json.replace("\"tools\": [\"gripper\"]", "\"tools\": []")).unwrap();
    // Without grippers nothing that grips can be selected.
    let out = skillc(&["link", EXAMPLE, "--cell", good.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("skillc::link::missing_resource"));
    std::fs::write(&good, json).unwrap();
    assert!(skillc(&["link", EXAMPLE, "--cell", good.to_str().unwrap()]).status.success());
    let bad = dir.path().join("bad.json");
    std::fs::write(&bad, r#"{"name": "x", "arms": [], "forceSource": "laser"}"#).unwrap();
    let out = skillc(&["link", EXAMPLE, "--cell", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stderr).contains("skillc::cell::syntax"));
}

#[test]
fn explain_reports_every_action() {
    let out = skillc(&["link", EXAMPLE, "--explain"]);
    assert!(out.status.success());
    let text = stdout(&out);
    assert!(text.contains("+ PickUp: fits PickUp; chosen in the plan (skill attribute)"));
    assert!(text.contains("- PickUpAndInsert: fits PickUp Insert, but another skill was chosen"));
    assert_eq!(text.lines().filter(|l| !l.starts_with(' ') && l.contains(" at /Assembly")).count(), 20);
}

#[test]
fn a_warning_repeated_many_times_is_shown_ten_times_and_counted() {
    let dir = tempfile::tempdir().expect("temp dir");
    let plan = dir.path().join("siblings.xml");
    std::fs::write(&plan, plans::sibling_inserts(15)).expect("plan written");
    let plan = plan.to_str().expect("utf-8 path");
    let human = skillc(&["link", plan]);
    assert!(human.status.success(), "warnings only: {}", String::from_utf8_lossy(&human.stderr));
    let err = String::from_utf8_lossy(&human.stderr);
    // 14 warnings (every Insert after the first): the first ten in full, in plan order.
    let shown: Vec<&str> = err.lines().filter(|l| l.contains("moves p with the gripper open")).collect();
    assert_eq!(shown.len(), 10, "{err}");
    // (Named by skill instance: Insert #2 is the second action.)
    assert!(shown[0].contains("Insert 2 moves p") && shown[9].contains("Insert 11 moves p"), "{err}");
    assert!(!err.contains("Insert 12 moves p"), "{err}");
    assert!(err.contains("note: 4 more `skillc::link::open_gripper_handover` warnings in"), "{err}");
    // The JSON diagnostics list every one.
    let json = skillc(&["link", plan, "--format", "json"]);
    let out = stdout(&json);
    assert_eq!(out.matches("\"skillc::link::open_gripper_handover\"").count(), 14, "{out}");
}
