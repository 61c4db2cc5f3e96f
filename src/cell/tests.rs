use super::*;

#[test]
fn default_cell_is_the_thesis_robot() {
    let c = Cell::default_dual_arm();
    assert_eq!(c.arms.len(), 2);
    let r = c.arm("ROB_R").unwrap();
    assert_eq!((r.number, r.dof), (1, 7));
    assert_eq!(c.arm("ROB_L").unwrap().number, 2);
    assert!(c.has_tool(r, "gripper"));
    assert!(c.has_sensor(r, "position"));
    // No F/T sensor, but estimated forces count as a force sensor.
    assert!(!r.sensors.iter().any(|s| s == "force"));
    assert!(c.has_sensor(r, "force"));
    assert!(!c.has_sensor(r, "vision"));
}

#[test]
fn default_cell_round_trips_through_json() {
    let c = Cell::default_dual_arm();
    let text = serde_json::to_string_pretty(&c).unwrap();
    assert_eq!(Cell::from_json(&text).unwrap(), c);
}

#[test]
fn bad_cells_are_diagnosed() {
    let e = Cell::from_json(r#"{"name":"x","arms":[],"forceSource":"estimated","colour":1}"#).unwrap_err();
    assert!(matches!(&e[0], CellError::Syntax { message, .. } if message.contains("colour")), "{e:?}");
    let e = Cell::from_json(r#"{"name":"x","arms":[],"forceSource":"none"}"#).unwrap_err();
    assert!(matches!(e[0], CellError::NoArms { .. }));
    let arm = r#"{"mecUnit":"A","number":1,"dof":0,"tools":["hammer"],"home":[0,0,0,0,0,0]}"#;
    let e = Cell::from_json(&format!(r#"{{"name":"x","arms":[{arm},{arm}],"forceSource":"none"}}"#)).unwrap_err();
    let codes: Vec<_> = e.iter().map(|d| miette::Diagnostic::code(d).unwrap().to_string()).collect();
    assert_eq!(codes, ["skillc::cell::bad_value", "skillc::cell::bad_value", "skillc::cell::duplicate_arm", "skillc::cell::bad_value", "skillc::cell::bad_value"]);
}

#[test]
fn arm_angles_belong_to_7_dof_arms_and_are_angles() {
    let cell = |dof: u32, angle: &str| format!(r#"{{"name":"x","arms":[{{"mecUnit":"A","number":1,"dof":{dof},"home":[0,0,0,0,0,0],"armAngle":{angle}}}],"forceSource":"none"}}"#);
    assert_eq!(Cell::from_json(&cell(7, "-135")).unwrap().arms[0].arm_angle, Some(-135.0));
    for bad in [cell(6, "10"), cell(7, "200")] {
        let e = Cell::from_json(&bad).unwrap_err();
        assert!(matches!(&e[..], [CellError::BadValue { field, .. }] if field == "armAngle"), "{e:?}");
    }
    let built_in = Cell::default_dual_arm();
    assert_eq!(built_in.arms.iter().map(|a| a.arm_angle).collect::<Vec<_>>(), [Some(135.0), Some(-135.0)]);
}

#[test]
fn the_documented_default_is_the_built_in_cell() {
    let doc = include_str!("../../docs/cell.md");
    let json = doc.split("```json cell\n").nth(1).and_then(|s| s.split("```").next()).unwrap();
    // The document leaves out the calibrations, which cells/dual_arm_calibration.json holds.
    let mut built_in = Cell::default_dual_arm();
    for a in &mut built_in.arms {
        assert!(a.calibration.take().is_some_and(|c| c.to_calibration().is_some()), "{} has no shipped calibration", a.mec_unit);
    }
    assert_eq!(Cell::from_json(json).unwrap(), built_in);
}

fn calibrated_cell() -> Cell {
    let mut c = Cell::default_dual_arm();
    c.arms[1].calibration = None;
    let model = crate::kinematics::ArmModel::panda();
    let nominal = crate::sim::estimated::nominal_calibration(&model);
    c.arms[0].calibration = Some(ArmCalibration::from_calibration(&nominal, 1.0));
    c
}

#[test]
fn a_calibration_round_trips_and_converts_back() {
    let c = calibrated_cell();
    let text = serde_json::to_string_pretty(&c).unwrap();
    assert!(text.contains("\"rE\"") && text.contains("\"deadband\""), "{text}");
    let back = Cell::from_json(&text).unwrap();
    assert_eq!(back.arms[1], c.arms[1]);
    let cal = back.arms[0].calibration.as_ref().and_then(ArmCalibration::to_calibration).unwrap();
    let nominal = crate::sim::estimated::nominal_calibration(&crate::kinematics::ArmModel::panda());
    // serde_json's float printing round-trips to the last bit or one below it.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * a.abs().max(1.0);
    for (a, b) in cal.friction.joints.iter().zip(&nominal.friction.joints) {
        for (x, y) in [(a.positive, b.positive), (a.negative, b.negative)] {
            assert!(close(x.coulomb, y.coulomb) && close(x.viscous, y.viscous), "{x:?} {y:?}");
        }
    }
    assert_eq!(cal.weights, nominal.weights);
}

#[test]
fn bad_calibrations_are_diagnosed() {
    let problems = |edit: &dyn Fn(&mut serde_json::Value)| -> Vec<String> {
        let mut v = serde_json::to_value(calibrated_cell()).unwrap();
        edit(&mut v);
        match Cell::from_json(&serde_json::to_string_pretty(&v).unwrap()) {
            Ok(_) => Vec::new(),
            Err(e) => e.iter().map(|d| d.to_string()).collect(),
        }
    };
    let six = problems(&|v| {
        v["arms"][0]["calibration"]["friction"].as_array_mut().unwrap().pop();
        v["arms"][0]["calibration"]["rE"].as_array_mut().unwrap().pop();
    });
    assert_eq!(six.len(), 2, "{six:?}");
    assert!(six[0].contains("`calibration.friction` of arm `ROB_R`: 6 joints, the arm has 7"), "{six:?}");
    assert!(six[1].contains("`calibration.rE`"), "{six:?}");
    let negative = problems(&|v| v["arms"][0]["calibration"]["rF"][2] = serde_json::json!(-1.0));
    assert!(negative.iter().any(|m| m.contains("negative or not finite")), "{negative:?}");
    let zero = problems(&|v| v["arms"][0]["calibration"]["rF"] = serde_json::json!([0, 0, 0, 0, 0, 0]));
    assert!(zero.iter().any(|m| m.contains("all entries are zero")), "{zero:?}");
    let method = problems(&|v| v["arms"][0]["calibration"]["method"] = serde_json::json!("kalmann"));
    assert_eq!(method.len(), 1, "{method:?}");
    assert!(method[0].contains("`calibration.method` of arm `ROB_R`: unknown estimation method `kalmann`"), "{method:?}");
    let bandwidth = problems(&|v| v["arms"][0]["calibration"]["observerBandwidth"] = serde_json::json!(-5.0));
    assert!(bandwidth.iter().any(|m| m.contains("observerBandwidth")), "{bandwidth:?}");
    let dof = problems(&|v| v["arms"][0]["dof"] = serde_json::json!(6));
    assert!(dof.iter().any(|m| m.contains("needs a 7-DOF arm")), "{dof:?}");
    // JSON has no NaN: the reader stops at it.
    let text = serde_json::to_string_pretty(&calibrated_cell()).unwrap().replacen("\"deadband\": 0.001", "\"deadband\": NaN", 1);
    let e = Cell::from_json(&text).unwrap_err();
    assert!(matches!(&e[0], CellError::Syntax { location, .. } if text[location.start..].starts_with('N')), "{e:?}");
}

#[test]
fn the_estimation_method_is_read_and_a_misspelt_one_gets_a_hint() {
    let with = |edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v = serde_json::to_value(calibrated_cell()).unwrap();
        edit(&mut v);
        Cell::from_json(&serde_json::to_string_pretty(&v).unwrap())
    };
    let plain = with(&|_| {}).unwrap();
    assert_eq!(plain.arms[0].calibration.as_ref().unwrap().method(), EstimationMethod::Weighted, "weighted by default");
    for (m, name) in EstimationMethod::ALL {
        let c = with(&|v| v["arms"][0]["calibration"]["method"] = serde_json::json!(name)).unwrap();
        assert_eq!(c.arms[0].calibration.as_ref().unwrap().method(), m);
    }
    let c = with(&|v| {
        v["arms"][0]["calibration"]["method"] = serde_json::json!("momentumObserver");
        v["arms"][0]["calibration"]["observerBandwidth"] = serde_json::json!(80.0);
    })
    .unwrap();
    let o = c.arms[0].calibration.as_ref().unwrap().online_options(0.004);
    assert_eq!((o.cycle, o.observer_bandwidth), (0.004, 80.0));
    let e = with(&|v| v["arms"][0]["calibration"]["method"] = serde_json::json!("kalmann")).unwrap_err();
    assert!(matches!(&e[0], CellError::BadValue { field, help, .. } if field == "calibration.method" && help.contains("did you mean `kalman`?")), "{e:?}");
    assert_eq!(miette::Diagnostic::code(&e[0]).map(|c| c.to_string()), Some("skillc::cell::bad_value".into()));
    let e = with(&|v| v["arms"][0]["calibration"]["method"] = serde_json::json!("magic")).unwrap_err();
    assert!(matches!(&e[0], CellError::BadValue { help, .. } if help.contains("`weighted`") && help.contains("`kalman`")), "{e:?}");
}

#[test]
fn no_force_source_means_no_force_sensor() {
    let mut c = Cell::default_dual_arm();
    c.force_source = ForceSource::None;
    assert!(!c.has_sensor(&c.arms[0], "force"));
}

#[test]
fn urdf_arms_name_their_links_and_base() {
    let arm = |extra: &str, dof: u32| format!(r#"{{"name":"x","forceSource":"none","arms":[{{"mecUnit":"A","number":1,"dof":{dof},"home":[0,0,0,0,0,0]{extra}}}]}}"#);
    let fields = |text: &str| -> Vec<String> {
        Cell::from_json(text).err().unwrap_or_default().iter().filter_map(|e| match e {
            CellError::BadValue { field, .. } => Some(field.clone()),
            _ => None,
        }).collect()
    };
    let good = r#","urdf":"r.urdf","baseLink":"b","tipLink":"t","base":[0,0,0,0,0,0],"tool":[0,0,136,0,0,0]"#;
    let c = Cell::from_json(&arm(good, 7)).unwrap();
    let spec = c.arms[0].urdf_arm().unwrap();
    assert_eq!((spec.base_link.as_str(), spec.tip_link.as_str()), ("b", "t"));
    assert!((spec.tool.xyz[2] - 0.136).abs() < 1e-15, "the tool is read in mm: {:?}", spec.tool);
    // No model until the URDF is read: the built-in Panda stands in.
    assert_eq!(c.arms[0].joint_model().name, "franka_panda");
    assert_eq!(fields(&arm(r#","urdf":"r.urdf""#, 7)), ["baseLink", "tipLink", "base"]);
    assert_eq!(fields(&arm(good, 6)), ["urdf"]);
    assert_eq!(fields(&arm(r#","tipLink":"t","jointOrder":["a"]"#, 7)), ["tipLink", "jointOrder"]);
    assert_eq!(fields(&arm(r#","urdf":"r.urdf","baseLink":"b","tipLink":"t","base":[0,0,0,0,0,0],"tool":[0,0,1e999,0,0,0]"#, 7)), Vec::<String>::new(), "JSON has no infinity: a syntax error, not a bad value");
}
