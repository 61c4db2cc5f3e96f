//! The bundled example plan, linked against the standard library and the built-in cell:
//! the input of the benches that run or draw the example.

use skillc::program::Program;

/// The example plan's XML.
pub const PLAN: &str = include_str!("../../examples/plc_io_module/plan.xml");

/// The example plan, linked.
pub fn example() -> Program {
    let lib = skillc::library::Library::with_stdlib().compile();
    let templates: Vec<_> = lib.skills.iter().filter_map(|s| s.template.clone()).collect();
    let plan = skillc::plan::read(PLAN).expect("example plan reads");
    let linked = skillc::link::link(&plan, &skillc::cell::Cell::default_dual_arm(), &templates, &Default::default());
    linked.program.expect("example plan links")
}
