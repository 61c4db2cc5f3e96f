//! Plans linked with the standard library on the default cell, as `skillc emit-rapid` does.

#![allow(dead_code)]

use std::path::Path;

use skillc::cell::Cell;
use skillc::link::{self, LinkOptions};
use skillc::rapid::adapt::{self, Setup};
use skillc::rapid::{AnalogForce, ArmTorqueModel, ForceSource, RapidProgram};

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Links `path` (relative to the root) and adapts it for the emitter.
pub fn program(path: &str) -> RapidProgram {
    let text = std::fs::read_to_string(root().join(path)).expect("plan file");
    let plan = skillc::plan::read(&text).unwrap_or_else(|e| panic!("{path}: {e:?}"));
    let lib = skillc::library::Library::with_stdlib();
    let compiled = lib.compile();
    let templates: Vec<_> = compiled.skills.iter().filter_map(|s| s.template.clone()).collect();
    let cell = Cell::default_dual_arm();
    let linked = link::link(&plan, &cell, &templates, &LinkOptions::default());
    let program = linked.program.unwrap_or_else(|| panic!("{path}: {:?}", linked.diagnostics));
    let model = adapt::from_program(&program, &cell, &Setup::default());
    // `skillc emit-rapid` builds the model from a program it frees as it goes: the same model.
    assert!(adapt::into_model(program, &cell, &Setup::default()) == model, "{path}: into_model differs from from_program");
    model
}

/// The torque-estimation weights of the test fixtures.
pub fn weights() -> ForceSource {
    let text = std::fs::read_to_string(root().join("tests/fixtures/rapid/weights.json")).expect("weights");
    ForceSource::Estimated(serde_json::from_str::<Vec<ArmTorqueModel>>(&text).expect("weights json"))
}

/// The analog F/T inputs of the test fixtures (the `--force-inputs` JSON).
pub fn inputs() -> ForceSource {
    let text = std::fs::read_to_string(root().join("tests/fixtures/rapid/inputs.json")).expect("inputs");
    ForceSource::Analog(serde_json::from_str::<Vec<AnalogForce>>(&text).expect("inputs json"))
}

/// Names declared at module level (data and routines), lowercased, in order.
pub fn declared(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let t = line.trim_start();
        let words: Vec<&str> = t.split(|c: char| c.is_whitespace() || c == '(' || c == '{' || c == ';').filter(|w| !w.is_empty()).collect();
        let name = match words.as_slice() {
            ["PROC", n, ..] => Some(*n),
            ["TASK", "PERS" | "VAR" | "CONST", _, n, ..] => Some(*n),
            ["PERS" | "VAR" | "CONST", _, n, ..] if line.starts_with("  ") && !line.starts_with("    ") => Some(*n),
            _ => None,
        };
        if let Some(n) = name {
            out.push(n.to_ascii_lowercase());
        }
    }
    out
}

/// A plan of `n` Inserts of one part after each other (the large plan of the streaming
/// benchmark): every Insert after the first moves the part its predecessor let go of, which
/// the linker warns about (`open_gripper_handover`).
pub fn sibling_inserts(n: usize) -> String {
    let target = "<Target><PoseWrench>410 0 110 180 0 0 0 0 0 0 0 0</PoseWrench><Tolerance>1 1 1 2 2 2 5 5 5 0.5 0.5 0.5</Tolerance></Target>";
    let actions: String = (0..n)
        .map(|i| format!("<Action name=\"Insert {i}\" activity=\"Insert\" speed=\"50\" mecUnit=\"ROB_R\">{target}<Target><Offset trans=\"0 0 -60\"/></Target></Action>\n"))
        .collect();
    format!("<Assembly name=\"root\"><Part name=\"fixture\"/><Part name=\"p\">{actions}</Part></Assembly>\n")
}
