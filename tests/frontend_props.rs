//! Arbitrary input never panics or hangs the front end: random bytes, and random soups of
//! the language's own tokens (which get much deeper into the grammar than random bytes).

use proptest::prelude::*;
use skillc::library::Library;

/// Runs parse, lower and check over one source; returns the number of diagnostics.
fn front_end(bytes: &[u8]) -> usize {
    let mut lib = Library::new();
    let id = lib.add_source("p.skill", bytes);
    let compiled = lib.compile();
    let checked = compiled.check(&[id]);
    // Rendering and flattening must not panic either (a sample: rendering is linear in the
    // source per diagnostic).
    let src = lib.source(id).expect("source");
    for d in compiled.diagnostics.iter().chain(&checked).take(20) {
        let _ = skillc::diagnostic::render(&d.error, &src.path, &src.text);
        let _ = skillc::diagnostic::flatten(&d.error, &src.path, &src.text);
    }
    compiled.diagnostics.len() + checked.len()
}

const TOKENS: &[&str] = &[
    "skill", "S", "T", "=", "+", "{", "}", "(", ")", "[", "]", ":", ";", ",", ".", "->", "!",
    "category", "description", "activities", "requires", "tools", "sensors", "param", "input",
    "trajectory", "node", "map", "net", "rule", "initial", "final", "target", "previous",
    "offset", "with", "tolerance", "when", "max", "priority", "controls", "supervises",
    "unproductive", "interrupt", "on", "and", "any", "all", "tool", "finished", "motion",
    "complete", "success", "failure", "goal", "precondition", "retry", "completion", "quality",
    "force", "count", "length", "linear", "spline", "z", "F", "pos", "Fy", "finiteChange",
    "zero", "constant", "unsupervised", "linearMotion", "openGripper", "a", "b", "a.final",
    "b.initial", "previous.final", "1", "3", "-5", "0.8", "N", "mm", "ms", "Nn", "\"text\"",
    "\"", "//", "/*", "*/", "\n", " ", "<", "<=", "=", ">=", ">", "target(1)", "x", "\u{e9}",
];

fn soup() -> impl Strategy<Value = String> {
    prop::collection::vec(prop::sample::select(TOKENS), 0..200).prop_map(|v| v.join(" "))
}

/// A valid skill with some of its tokens replaced, to reach the lowering and checker.
fn mutated() -> impl Strategy<Value = String> {
    let base: Vec<&'static str> = include_str!("../stdlib_skills/insert.skill").split(' ').collect();
    let n = base.len();
    prop::collection::vec((0..n, prop::sample::select(TOKENS)), 0..6).prop_map(move |edits| {
        let mut words: Vec<&str> = base.clone();
        for (i, t) in edits {
            words[i] = t;
        }
        words.join(" ")
    })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 256, .. ProptestConfig::default() })]

    #[test]
    fn random_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        // Every input either parses into skills or yields a diagnostic (an empty file does).
        let n = front_end(&bytes);
        prop_assert!(n > 0 || bytes.windows(5).any(|w| w == b"skill"));
    }

    #[test]
    fn token_soups_never_panic(src in soup()) {
        front_end(src.as_bytes());
    }

    #[test]
    fn mutated_skills_never_panic(src in mutated()) {
        front_end(src.as_bytes());
    }
}

#[test]
fn huge_and_deep_inputs_finish() {
    let deep = "skill A { net { ".to_string() + &"{[(".repeat(20_000);
    assert!(front_end(deep.as_bytes()) > 0);
    let long_line = format!("skill A {{ description \"{}\" }}", "x".repeat(100_000));
    // It parses and lowers; the checker reports the missing initial, complete and goal states.
    assert_eq!(front_end(long_line.as_bytes()), 3);
    let many = "skill A { parm x }\n".repeat(2_000);
    // One bad item per skill, every skill after the first is a duplicate, and of the
    // checker's findings in each (no initial, complete or goal state) the first is kept as a
    // consequence of the bad item.
    assert_eq!(front_end(many.as_bytes()), 2 * 2_000 - 1 + 2_000);
}
