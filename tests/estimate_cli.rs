//! `skillc calibrate` and `skillc estimate` on joint logs written by the simulated arm.

use std::path::Path;
use std::process::Command;

use skillc::estimate::log::write_log_file;
use skillc::estimate::report::{contact_episodes, ready_pose};
use skillc::estimate::truth::{simulate_run, Excitation, TruthModel};
use skillc::estimate::{load_wrench, JointLog};
use skillc::kinematics::Wrench;

fn skillc(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_skillc")).args(args).output().expect("skillc runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stdout).into(), String::from_utf8_lossy(&out.stderr).into())
}

fn write_logs(dir: &Path) {
    let mut truth = TruthModel::panda(3);
    let arm = truth.model.clone();
    let free = Excitation::random(&arm, &ready_pose(), 0.6, 4);
    let samples = simulate_run(&mut truth, &free, 1500, 0.004, |_, _| Wrench::zeros());
    write_log_file(&dir.join("free.csv"), &JointLog { samples, ..JointLog::default() }).unwrap();
    let load = load_wrench(&arm, 1.0);
    let calib = Excitation::random(&arm, &ready_pose(), 0.6, 5);
    let samples = simulate_run(&mut truth, &calib, 800, 0.004, |_, _| load);
    write_log_file(&dir.join("load.csv"), &JointLog { samples, ..JointLog::default() }).unwrap();
    let held = Excitation::random(&arm, &ready_pose(), 0.4, 6);
    let wrenches = contact_episodes(400, 0.004, 7);
    let samples = simulate_run(&mut truth, &held, 400, 0.004, |k, _| wrenches[k]);
    write_log_file(&dir.join("contact.csv"), &JointLog { samples, wrench: Some(wrenches), ..JointLog::default() }).unwrap();
}

#[test]
fn calibrate_then_estimate_then_report() {
    let dir = tempfile::tempdir().unwrap();
    write_logs(dir.path());
    let p = |n: &str| dir.path().join(n).display().to_string();
    let (code, _, err) = skillc(&["calibrate", "--free", &p("free.csv"), "--load", &p("load.csv"), "--mass", "1.0", "-o", &p("cal.json")]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("calibrated on 800 samples"), "{err}");
    let cal: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(p("cal.json")).unwrap()).unwrap();
    assert_eq!(cal["arm"], "franka_panda");
    assert_eq!(cal["weights"]["r_e"].as_array().unwrap().len(), 7);

    let (code, out, err) = skillc(&["estimate", &p("contact.csv"), "--calibration", &p("cal.json")]);
    assert_eq!(code, 0, "{err}");
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "time,Fx,Fy,Fz,Tx,Ty,Tz");
    assert_eq!(lines.len(), 401);
    assert!(lines[1..].iter().all(|l| l.split(',').count() == 7 && l.split(',').all(|v| v.parse::<f64>().is_ok_and(f64::is_finite))));

    let (code, out, err) = skillc(&["estimate", &p("contact.csv"), "--calibration", &p("cal.json"), "--report"]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("calibrated (10.9)") && out.contains("pseudo-inverse (10.8)") && out.contains("baseline / calibrated RMS"), "{out}");
}

#[test]
fn a_nan_in_a_log_is_reported_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    write_logs(dir.path());
    let free = dir.path().join("free.csv");
    let text = std::fs::read_to_string(&free).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut fields: Vec<String> = lines[41].split(',').map(String::from).collect();
    fields[9] = "NaN".into(); // dq2
    lines[41] = fields.join(",");
    std::fs::write(&free, lines.join("\n") + "\n").unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let (code, _, err) = skillc(&["calibrate", "--free", &p("free.csv"), "--load", &p("load.csv"), "--mass", "1"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("line 42, column `dq2`: value is not finite"), "{err}");
    assert!(err.contains("skillc::estimate::non_finite"), "{err}");
}

#[test]
fn a_free_run_moving_one_joint_one_way_names_that_joint() {
    let dir = tempfile::tempdir().unwrap();
    write_logs(dir.path());
    let free = dir.path().join("free.csv");
    let text = std::fs::read_to_string(&free).unwrap();
    let mut out = Vec::new();
    for (i, l) in text.lines().enumerate() {
        let mut f: Vec<String> = l.split(',').map(String::from).collect();
        if i > 0 {
            let v: f64 = f[8 + 3].parse().unwrap(); // dq4
            f[8 + 3] = (v.abs() + 0.01).to_string();
        }
        out.push(f.join(","));
    }
    std::fs::write(&free, out.join("\n") + "\n").unwrap();
    let p = |n: &str| dir.path().join(n).display().to_string();
    let (code, _, err) = skillc(&["calibrate", "--free", &p("free.csv"), "--load", &p("load.csv"), "--mass", "1"]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("joint 4: 0 samples with negative speed"), "{err}");
}
