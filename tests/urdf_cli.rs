//! Cells whose arms are read from a URDF, as a user runs them: the YuMi cell drives the
//! example's joint models (its joint angles in the joint log are the YuMi's, not the
//! Panda's), and a bad arm description is a diagnostic in the URDF with a non-zero exit.

use std::path::Path;
use std::process::Command;

const ROOT: &str = env!("CARGO_MANIFEST_DIR");

fn skillc(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_skillc")).args(args).output().expect("skillc runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into_owned(), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn yumi_cell() -> serde_json::Value {
    let text = std::fs::read_to_string(Path::new(ROOT).join("cells/yumi.json")).expect("cells/yumi.json");
    serde_json::from_str(&text).expect("the YuMi cell is JSON")
}

/// Writes `cell` beside a copy of the URDF (so `../robots/yumi.urdf` resolves) and returns
/// the cell's path.
fn write_cell(dir: &Path, cell: &serde_json::Value) -> String {
    std::fs::create_dir_all(dir.join("cells")).unwrap();
    std::fs::create_dir_all(dir.join("robots")).unwrap();
    std::fs::copy(Path::new(ROOT).join("robots/yumi.urdf"), dir.join("robots/yumi.urdf")).unwrap();
    let path = dir.join("cells/cell.json");
    std::fs::write(&path, serde_json::to_string_pretty(cell).unwrap()).unwrap();
    path.display().to_string()
}

#[test]
fn the_yumi_cell_runs_the_example_on_the_yumi_joints() {
    let dir = tempfile::tempdir().unwrap();
    let plan = format!("{ROOT}/examples/plc_io_module/plan.xml");
    let cell = format!("{ROOT}/cells/yumi.json");
    let log = dir.path().join("joints.csv").display().to_string();
    let (code, out, err) = skillc(&["run", &plan, "--cell", &cell, "--force-source", "sensor", "--log-joints", &log]);
    assert_eq!(code, 0, "{err}");
    assert!(out.lines().any(|l| l.starts_with("33 ") && l.contains("success (snapped_in)")), "{out}");
    // The joint angles stay within the YuMi's limits (chain order: axes 1, 2, 7, 3, 4, 5, 6),
    // and reach where the Panda's limits would not: its joint 4 is always negative.
    let limits = [(-2.941, 2.941), (-2.505, 0.760), (-2.941, 2.941), (-2.156, 1.397), (-5.062, 5.062), (-1.536, 2.409), (-3.997, 3.997)];
    let text = std::fs::read_to_string(dir.path().join("joints.ROB_R.csv")).expect("the right arm's joint log");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let q = |k: usize| header.iter().position(|h| *h == format!("q{k}")).unwrap();
    let mut positive_q4 = false;
    for l in lines {
        let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
        for (k, (lo, hi)) in limits.iter().enumerate() {
            let a = v[q(k + 1)];
            assert!(*lo <= a && a <= *hi, "joint {} at {a} outside [{lo}, {hi}]", k + 1);
        }
        positive_q4 |= v[q(4)] > 0.0;
    }
    assert!(positive_q4, "the log looks like the Panda's");
}

#[test]
fn a_bad_arm_description_is_a_diagnostic_in_the_urdf() {
    let dir = tempfile::tempdir().unwrap();
    let plan = format!("{ROOT}/examples/plc_io_module/plan.xml");
    let mut cell = yumi_cell();
    cell["arms"][0]["tipLink"] = "yumi_link_7".into();
    let path = write_cell(dir.path(), &cell);
    let (code, _, err) = skillc(&["link", &plan, "--cell", &path]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("skillc::kinematics::unknown_link") && err.contains("did you mean `yumi_link_7_r`?"), "{err}");
    // Shown where the cell names it, at the right arm.
    let cell_text = std::fs::read_to_string(&path).unwrap();
    let line = cell_text.lines().position(|l| l.contains("\"yumi_link_7\"")).unwrap() + 1;
    assert!(err.contains(&format!("cell.json:{line}:")) && err.contains("arm ROB_R"), "{err}");
    // A joint order with a joint of the other arm.
    let mut cell = yumi_cell();
    cell["arms"][1]["jointOrder"][6] = "yumi_joint_6_r".into();
    let path = write_cell(dir.path(), &cell);
    let (code, _, err) = skillc(&["run", &plan, "--cell", &path, "--force-source", "sensor"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("skillc::kinematics::joint_order") && err.contains("`yumi_joint_6_r` is not a movable joint"), "{err}");
    // The stranger in the left arm's order is shown in the left arm's, not the right arm's
    // (where the same name is right); the joint it displaced is shown in the URDF.
    let cell_text = std::fs::read_to_string(&path).unwrap();
    let second = cell_text.match_indices("\"yumi_joint_6_r\"").map(|(o, _)| o).nth(1).unwrap();
    let line = cell_text[..second].lines().count();
    assert!(err.contains(&format!("cell.json:{line}:")), "line {line}: {err}");
    assert!(err.contains("joint `yumi_joint_6_l` of the chain is missing") && err.contains("yumi.urdf:"), "{err}");
    // No such file; a URDF without its links; a cell arm with a URDF but no tip link.
    let mut cell = yumi_cell();
    cell["arms"][0]["urdf"] = "../robots/none.urdf".into();
    let path = write_cell(dir.path(), &cell);
    let (code, _, err) = skillc(&["link", &plan, "--cell", &path]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("cannot read the URDF") && err.contains("none.urdf"), "{err}");
    // A URDF that does not parse, shared by both arms: one diagnostic, not one per arm.
    let path = write_cell(dir.path(), &yumi_cell());
    std::fs::write(dir.path().join("robots/yumi.urdf"), "<robot name=\"yumi\"><link name=").unwrap();
    let (code, _, err) = skillc(&["link", &plan, "--cell", &path]);
    assert_eq!(code, 1, "{err}");
    assert_eq!(err.matches("skillc::kinematics::urdf_syntax").count(), 1, "{err}");
    let mut cell = yumi_cell();
    cell["arms"][0].as_object_mut().unwrap().remove("tipLink");
    let path = write_cell(dir.path(), &cell);
    let (code, _, err) = skillc(&["link", &plan, "--cell", &path]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("skillc::cell::bad_value") && err.contains("tipLink"), "{err}");
}

#[test]
fn an_arm_driven_into_a_joint_limit_is_reported_at_the_action() {
    // The YuMi's body at the table top: the right arm cannot reach across for the first
    // latch; the diagnostic names the transfer, its state and the plan action it leads to.
    let dir = tempfile::tempdir().unwrap();
    let plan = format!("{ROOT}/examples/plc_io_module/plan.xml");
    let mut cell = yumi_cell();
    for arm in cell["arms"].as_array_mut().unwrap() {
        arm["base"][2] = 0.0.into();
    }
    let path = write_cell(dir.path(), &cell);
    let (code, out, err) = skillc(&["run", &plan, "--cell", &path, "--force-source", "sensor"]);
    assert_eq!(code, 1, "{out}\n{err}");
    assert!(err.contains("skillc::interp::controller") && err.contains("Transfer *11, state `move`") && err.contains("joint 2") && err.contains("beyond its limit"), "{err}");
    assert!(err.contains("plan.xml:311:7") && err.contains("Close left latch"), "{err}");
}
