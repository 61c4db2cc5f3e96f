//! Picture speed (issue 8): the SVG motion net of a stdlib skill and of the linked example
//! plan (both layout passes), the force plot of the example trace, and the HTML report of the
//! example plan from its recorded trace. Figures: BENCHMARKS.md, section "Pictures".

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};

use skillc::dims::Dim;
use skillc::graph;
use skillc::plot::{self, PlotOptions};
use skillc::report::{self, ReportInput};

#[path = "common/example.rs"]
mod common;
use common::example;

const TRACE: &str = include_str!("../tests/fixtures/pictures/plc_io_module.trace.csv");

fn bench(c: &mut Criterion) {
    let lib = skillc::library::Library::with_stdlib().compile();
    let insert = lib.get("Insert").cloned().expect("stdlib Insert");
    let program = example();

    let mut g = c.benchmark_group("pictures");
    g.bench_function("graph_svg_insert", |b| b.iter(|| graph::svg::render(&graph::from_template(black_box(&insert)), "g").len()));
    g.bench_function("graph_dot_plan", |b| b.iter(|| graph::dot::render(&graph::from_program(black_box(&program))).len()));
    g.sample_size(10);
    g.bench_function("graph_svg_plan", |b| b.iter(|| graph::svg::render(&graph::from_program(black_box(&program)), "g").len()));
    let options = PlotOptions { dims: vec![Dim::Fx, Dim::Fy, Dim::Fz, Dim::Z], ..PlotOptions::default() };
    g.bench_function("plot_example_trace", |b| b.iter(|| plot::plot(black_box(TRACE), Some(&program), &options).map(|s| s.len())));
    let mut trace = plot::parse_trace(TRACE).expect("fixture parses");
    plot::attach_tolerances(&mut trace, &program).expect("fixture belongs to the example");
    g.bench_function("report_example_trace", |b| {
        b.iter(|| report::render(&ReportInput { program: &program, trace: black_box(&trace), faults: Vec::new(), notes: Vec::new() }).len())
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
