//! Root cause first, for faults the checker and the lowering find (syntax-error roots are in
//! `check_classes.rs`): single plausible faults written into the stdlib's Insert each give
//! their cause first and at most one follow-on, marked as a consequence, and every use of one
//! missing declaration is a label of a single report.

use miette::Diagnostic as _;
use skillc::library::{Diag, Library};

/// The stdlib's Insert, renamed so that it is checked as the author's skill.
fn insert() -> String {
    include_str!("../stdlib_skills/insert.skill").replace("skill Insert", "skill Insert2")
}

fn diags_of(text: &str) -> Vec<Diag> {
    let mut lib = Library::with_stdlib();
    let id = lib.add_source("author.skill", text.as_bytes());
    let compiled = lib.compile();
    let mut out: Vec<_> = compiled.diagnostics.iter().filter(|d| d.source == id).cloned().collect();
    out.extend(compiled.check(&[id]));
    out
}

fn code(d: &Diag) -> String {
    d.error.code().map(|c| c.to_string()).unwrap_or_default().trim_start_matches("skillc::").to_string()
}

fn is_consequence(d: &Diag) -> bool {
    d.error.to_string().contains("(a consequence of `")
}

/// 1-based line of each label of `d`, in label order.
fn label_lines(d: &Diag, src: &str) -> Vec<usize> {
    d.error
        .labels()
        .into_iter()
        .flatten()
        .map(|l| src[..l.offset().min(src.len())].matches('\n').count() + 1)
        .collect()
}

fn mutate(from: &str, to: &str) -> String {
    let src = insert();
    assert!(src.contains(from), "the stdlib Insert no longer holds {from:?}");
    src.replacen(from, to, 1)
}

/// The Insert without the line that starts with `head` (after its indentation): the layout
/// of the rest of the line does not matter.
fn without_line(head: &str) -> String {
    let src = insert();
    let lines: Vec<&str> = src.split_inclusive('\n').collect();
    let at = lines.iter().position(|l| l.trim_start().starts_with(head));
    let Some(at) = at else { panic!("the stdlib Insert has no line starting with {head:?}") };
    let mut out: String = lines[..at].concat();
    // A guard wrapped onto continuation lines goes with its line.
    let mut next = at + 1;
    while lines.get(next).is_some_and(|l| l.trim_start().starts_with("and ") || l.trim_start().starts_with("or ")) {
        next += 1;
    }
    out.push_str(&lines[next..].concat());
    out
}

#[test]
fn the_unmutated_skill_is_clean() {
    let d = diags_of(&insert());
    assert!(d.is_empty(), "{d:#?}");
}

#[test]
fn a_missing_transition_gives_its_cause_then_one_consequence() {
    let cases = [
        // The precondition: nothing leaves `start`.
        ("T01:", "check::missing_precondition"),
        // The completion: `done` is never entered, and `descend` has no regular exit.
        ("T1C:", "check::missing_completion"),
        // One quality criterion: the success branch is cut off.
        ("TCS:", "check::quality_not_exhaustive"),
    ];
    for (line, root) in cases {
        let d = diags_of(&without_line(line));
        assert_eq!(code(&d[0]), root, "{d:#?}");
        let consequences: Vec<&Diag> = d.iter().filter(|d| is_consequence(d)).collect();
        assert_eq!(consequences.len(), 1, "one follow-on for {root}: {d:#?}");
        assert!(is_consequence(d.last().unwrap_or(&d[0])), "the consequence comes last: {d:#?}");
        assert!(d.len() <= 3, "{} diagnostics for one fault: {d:#?}", d.len());
        let cons = consequences[0].error.to_string();
        assert!(cons.contains(&format!("a consequence of `{}`", root.trim_start_matches("check::"))), "{cons}");
    }
}

#[test]
fn cut_off_states_are_one_report_after_the_dead_end() {
    // Without `ok -> release`, `ok` is a dead end and the three states behind it unreachable.
    let d = diags_of(&without_line("TS3:"));
    let codes: Vec<String> = d.iter().map(code).collect();
    assert_eq!(codes, ["check::no_path_to_goal", "check::unreachable_state"], "{d:#?}");
    let msg = d[1].error.to_string();
    assert!(msg.contains("states `release`, `retract` and `inserted` are unreachable"), "{msg}");
    assert_eq!(d[1].error.labels().into_iter().flatten().count(), 3);
}

#[test]
fn a_dim_the_node_does_not_supervise_is_reported_once_with_every_use() {
    let src = mutate("node approach linear { z: finiteChange;", "node approach linear {");
    let d = diags_of(&src);
    assert_eq!(d.len(), 1, "{d:#?}");
    assert_eq!(code(&d[0]), "check::controlled_not_supervised");
    // Four states control z and four conditions compare it: the first is the report, the
    // node's declaration and the seven other uses its labels.
    let lines = label_lines(&d[0], &src);
    assert_eq!(lines.len(), 9, "{lines:?}");
    let also = d[0].error.labels().into_iter().flatten().filter(|l| l.label() == Some("also used here")).count();
    assert_eq!(also, 7);
}

#[test]
fn an_unknown_name_is_reported_once_at_its_first_use() {
    // The node `bottom` removed: its map and three conditions name it.
    let src = without_line("node bottom ");
    let d = diags_of(&src);
    assert_eq!(d.iter().map(code).collect::<Vec<_>>(), ["lower::unknown_node"], "{d:#?}");
    let lines = label_lines(&d[0], &src);
    assert_eq!(lines.len(), 4, "{lines:?}");
    assert!(lines.windows(2).all(|w| w[0] < w[1]), "the first use leads: {lines:?}");

    // The parameter `retries` removed: the `input` line above the net is its first use,
    // though the net is lowered first.
    let src = without_line("param retries:");
    let d = diags_of(&src);
    assert_eq!(d.len(), 1, "{d:#?}");
    let first = src.lines().position(|l| l.trim_start().starts_with("input")).map_or(0, |i| i + 1);
    let retry = src.lines().position(|l| l.contains("max retries")).map_or(0, |i| i + 1);
    assert!(first > 0 && retry > first);
    assert_eq!(label_lines(&d[0], &src), [first, retry]);
}

#[test]
fn a_complete_state_declared_as_a_motion_is_one_cause() {
    let d = diags_of(&mutate("    complete done ", "    motion   done linearMotion controls approach.initial[z] "));
    assert_eq!(code(&d[0]), "check::missing_complete", "{d:#?}");
    assert_eq!(d.iter().filter(|d| is_consequence(d)).count(), 1, "{d:#?}");
    assert_eq!(d.len(), 2, "{d:#?}");
}

#[test]
fn grouped_reports_stay_linear_and_bounded_on_many_states() {
    // 3,000 states cut off behind one missing precondition: one cause, one consequence with
    // at most a bounded number of labels.
    let mut src = String::from("skill Big {\n  category assembly\n  net {\n    initial s\n");
    for i in 0..3000 {
        src.push_str(&format!("    goal g{i}\n"));
    }
    src.push_str("  }\n}\n");
    let d = diags_of(&src);
    assert!(d.iter().any(|d| code(d) == "check::missing_precondition"), "{d:#?}");
    for x in &d {
        assert!(x.error.labels().into_iter().flatten().count() <= 10, "{x:#?}");
        assert!(x.error.to_string().len() < 400, "{}", x.error);
    }
}
