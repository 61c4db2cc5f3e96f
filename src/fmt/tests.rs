//! Snapshots of formatted files, idempotence, the property that formatting changes neither
//! the compiled skills nor the comments, aligned tables, wrapping and hostile input.

use proptest::prelude::*;

use super::*;
use crate::library::{stdlib_files, Library};

/// The lowered skills of `text` (as a user file next to the stdlib), spans removed.
fn ir_of(text: &str) -> Option<serde_json::Value> {
    let mut lib = Library::with_stdlib();
    let id = lib.add_source("input.skill", text.as_bytes());
    let compiled = lib.compile();
    let skills: Vec<_> = compiled.skills.iter().filter(|s| s.source == id).map(|s| &s.template).collect();
    strip_spans(serde_json::to_value(skills).ok())
}

fn check_formatted(src: &str) -> String {
    let once = format(src).unwrap_or_else(|e| panic!("format failed: {e:?}"));
    let twice = format(&once).unwrap_or_else(|e| panic!("format of formatted failed: {e:?}"));
    assert_eq!(once, twice, "formatting is not idempotent");
    assert_eq!(ir_of(src), ir_of(&once), "formatting changed the compiled skills");
    assert_eq!(comment_texts(src), comment_texts(&once), "formatting lost or reordered comments");
    once
}

#[test]
fn stdlib_snapshots() {
    insta::glob!(env!("CARGO_MANIFEST_DIR"), "stdlib_skills/*.skill", |path| {
        let src = std::fs::read_to_string(path).unwrap_or_default();
        insta::assert_snapshot!(check_formatted(&src));
    });
}

#[test]
fn messy_fixture_snapshots() {
    insta::glob!(env!("CARGO_MANIFEST_DIR"), "tests/fixtures/fmt/*.skill", |path| {
        let src = std::fs::read_to_string(path).unwrap_or_default();
        insta::assert_snapshot!(check_formatted(&src));
    });
}

#[test]
fn refuses_syntax_errors() {
    let src = "skill A {\n  category\n  net { initial s }\n}\n";
    match format(src) {
        Err(FmtError::Syntax { count, errors, .. }) => {
            assert_eq!(count, errors.len());
            assert!(count >= 1);
        }
        other => panic!("expected a syntax error, got {other:?}"),
    }
}

#[test]
fn comments_in_strings_are_not_comments() {
    let cs = comment_texts("skill A { description \"a // b /* c */\" // real\n}");
    assert_eq!(cs, vec!["// real".to_string()]);
}

#[test]
fn crlf_input_gets_lf_output() {
    let out = format("skill A {\r\n  category x // c\r\n  net { initial s }\r\n}\r\n").expect("formats");
    assert_eq!(out, "skill A {\n  category x  // c\n  net {\n    initial s\n  }\n}\n");
}

#[test]
fn keeps_number_spelling() {
    let out = format("skill A { param f: force = 1.50N  param n: count = 3 }").expect("formats");
    assert!(out.contains("param f: force = 1.50 N\n"), "{out}");
    assert!(out.contains("param n: count = 3\n"), "{out}");
}

/// Rewrites the layout of `src` from `choices`: horizontal whitespace runs get other widths,
/// line breaks get other indentation, blank lines and new comments. Only whitespace outside
/// strings and comments is touched, and a line break stays a line break, so the meaning
/// is the same.
fn mutate(src: &str, choices: &[u8]) -> String {
    let mut pick = {
        let mut i = 0usize;
        move |n: u8| {
            let c = choices.get(i % choices.len().max(1)).copied().unwrap_or(0);
            i += 1;
            if n == 0 { 0 } else { c % n }
        }
    };
    let b = src.as_bytes();
    let mut out = String::new();
    let mut i = 0;
    let mut marker = 0;
    while i < b.len() {
        let c = b[i];
        if c == b'"' || (c == b'/' && matches!(b.get(i + 1), Some(b'/') | Some(b'*'))) {
            // Copy strings and comments verbatim.
            let start = i;
            if c == b'"' {
                i += 1;
                while i < b.len() && b[i] != b'"' {
                    i += if b[i] == b'\\' { 2 } else { 1 };
                }
                i = (i + 1).min(b.len());
            } else if b[i + 1] == b'/' {
                while i < b.len() && b[i] != b'\n' {
                    i += 1;
                }
            } else {
                i = src[i + 2..].find("*/").map_or(b.len(), |k| i + 2 + k + 2);
            }
            out.push_str(&src[start..i]);
            continue;
        }
        if c == b' ' || c == b'\t' || c == b'\n' {
            let start = i;
            while i < b.len() && matches!(b[i], b' ' | b'\t' | b'\n') {
                i += 1;
            }
            let run = &src[start..i];
            if run.contains('\n') {
                if pick(3) == 0 {
                    marker += 1;
                    out.push_str(&format!(" // m{marker}"));
                }
                for _ in 0..=pick(3) {
                    out.push('\n');
                }
                if pick(4) == 0 {
                    marker += 1;
                    out.push_str(&format!("/* b{marker} */\n"));
                }
                for _ in 0..pick(6) {
                    out.push(if pick(2) == 0 { ' ' } else { '\t' });
                }
            } else {
                for _ in 0..=pick(3) {
                    out.push(if pick(3) == 0 { '\t' } else { ' ' });
                }
            }
            continue;
        }
        let ch = src[i..].chars().next().unwrap_or(' ');
        out.push(ch);
        i += ch.len_utf8();
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn formatting_keeps_ir_and_comments(file in 0..stdlib_files().len(), choices in proptest::collection::vec(any::<u8>(), 16..200)) {
        let (_, text) = stdlib_files()[file];
        let messy = mutate(text, &choices);
        prop_assert!(parse::parse(&messy).errors.is_empty(), "mutation broke the file:\n{}", messy);
        let once = format(&messy).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
        prop_assert_eq!(ir_of(&messy), ir_of(text));
        prop_assert_eq!(ir_of(&once), ir_of(text));
        prop_assert_eq!(comment_texts(&once), comment_texts(&messy));
        let twice = format(&once).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
        prop_assert_eq!(&twice, &once);
        // Formatting the messy file gives the words of formatting the clean one, in the same
        // order, up to the comments the mutation added. (Its layout may differ: the blank
        // lines and comment lines the mutation added end runs of aligned rows.)
        let clean = format(text).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
        let words = |s: &str| -> Vec<String> {
            s.lines()
                .filter(|l| !l.trim_start().starts_with("/* b"))
                .map(|l| match l.find(" // m") { Some(k) => &l[..k], None => l })
                .flat_map(str::split_whitespace)
                .map(str::to_string)
                .collect()
        };
        prop_assert_eq!(words(&once), words(&clean));
        // Every width gives a file of the same meaning that formats to itself.
        let narrow = format_with(&messy, &Options { width: 40 }).map_err(|e| TestCaseError::fail(format!("{e:?}")))?;
        prop_assert_eq!(ir_of(&narrow), ir_of(text));
        prop_assert_eq!(format_with(&narrow, &Options { width: 40 }).ok(), Some(narrow.clone()));
    }
}

// ---------------------------------------------------------------- aligned tables

/// The char column where `pat` starts on the line of `out` holding `marker`.
fn col(out: &str, marker: &str, pat: &str) -> usize {
    let line = out.lines().find(|l| l.contains(marker)).unwrap_or_else(|| panic!("no line with {marker:?} in\n{out}"));
    let byte = line.find(pat).unwrap_or_else(|| panic!("no {pat:?} in {line:?}"));
    line[..byte].chars().count()
}

fn net_of(body: &str) -> String {
    format!("skill A {{\n  net {{\n{body}\n  }}\n}}\n")
}

#[test]
fn consecutive_params_align_their_labels() {
    let out = check_formatted(
        "skill A {\n  param f: force = 1 N \"Force\"\n param retries: count = 3    \"Retries\"\n\tparam x \"X\"\n  param y: force = 2 N\n}\n",
    );
    let expected = "skill A {\n  param f: force = 1 N      \"Force\"\n  param retries: count = 3  \"Retries\"\n  param x                   \"X\"\n  param y: force = 2 N\n}\n";
    assert_eq!(out, expected);
}

#[test]
fn a_blank_line_or_another_kind_ends_a_run_a_comment_line_does_not() {
    let src = "skill A {\n  param a \"A\"\n  param long_name \"L\"\n\n  param b \"B\"\n  param bb_long \"BB\"\n  // own line\n  param c \"C\"\n  input a\n  param d \"D\"\n}\n";
    let out = check_formatted(src);
    assert_eq!(col(&out, "\"A\"", "\""), col(&out, "\"L\"", "\""));
    assert_eq!(col(&out, "\"B\"", "\""), col(&out, "\"BB\"", "\""));
    assert_ne!(col(&out, "\"A\"", "\""), col(&out, "\"B\"", "\""), "{out}");
    // The comment line stays between its rows, which keep the run's columns.
    assert_eq!(col(&out, "\"C\"", "\""), col(&out, "\"BB\"", "\""), "{out}");
    assert!(out.contains("  param bb_long  \"BB\"\n  // own line\n  param c        \"C\"\n  input a\n  param d  \"D\"\n"), "{out}");
}

#[test]
fn comment_lines_inside_a_transition_table_keep_its_columns() {
    let src = net_of("    T01: precondition s -> a when z = n.initial\n    // why T12 wins\n    // second line\n    T12:  interrupt a -> b  when any F > n.final priority 1\n");
    let out = check_formatted(&src);
    assert_eq!(col(&out, "T01:", "when"), col(&out, "T12:", "when"), "{out}");
    assert!(out.contains("    // why T12 wins\n    // second line\n"), "{out}");
    // Comments on one line after a comment line stay on it.
    let src = net_of("    T01: precondition s -> a when z = n.initial\n    /* a */   // b\n    T12: interrupt a -> b when any F > n.final\n");
    let out = check_formatted(&src);
    assert!(out.contains("\n    /* a */ // b\n    T12:"), "{out}");
}

#[test]
fn states_align_kind_name_and_command() {
    let out = check_formatted(&net_of(
        "initial start\nmotion descend offsetMotion controls a.final[z]\ntool release openGripper unproductive\ngoal done",
    ));
    let expected = net_of(concat!(
        "    initial start\n",
        "    motion  descend offsetMotion controls a.final[z]\n",
        "    tool    release openGripper  unproductive\n",
        "    goal    done",
    ));
    assert_eq!(out, expected);
}

#[test]
fn transitions_align_labels_guards_and_tails() {
    let out = check_formatted(&net_of(
        "T1: precondition start -> a when z = n.initial\na -> b when z = n.final priority 1\nT10: b -> c when any F > n.final max 3\nc -> d",
    ));
    let expected = net_of(concat!(
        "    T1:  precondition start -> a  when z = n.initial\n",
        "         a -> b                   when z = n.final      priority 1\n",
        "    T10: b -> c                   when any F > n.final  max 3\n",
        "         c -> d",
    ));
    assert_eq!(out, expected);
}

#[test]
fn trailing_comments_align_counting_chars() {
    let src = "skill A {\n  param a: force = 1 N \"Käse ü\" // c1\n  param bb \"x\" /* c2 */\n  param ccc \"日本語\" // c3 ü\n}\n";
    let out = check_formatted(src);
    let c1 = col(&out, "c1", "//");
    assert_eq!(c1, col(&out, "c2", "/*"), "{out}");
    assert_eq!(c1, col(&out, "c3", "//"), "{out}");
    // Two spaces after the longest line, in chars (the bytes differ).
    let longest = out.lines().filter(|l| l.contains("param")).map(|l| l[..l.find("//").or(l.find("/*")).unwrap_or(l.len())].trim_end().chars().count()).max();
    assert_eq!(Some(c1), longest.map(|w| w + 2), "{out}");
}

#[test]
fn map_sides_and_nodes_align() {
    let src = "skill A {\n  trajectory {\n    node approach linear { z: finiteChange }\n    node b linear { z: constant }\n  }\n  map approach {\n    initial = target(1)\n    final = target(2)\n  }\n}\n";
    let out = check_formatted(src);
    assert!(out.contains("    node approach linear { z: finiteChange }\n    node b        linear { z: constant }\n"), "{out}");
    assert!(out.contains("    initial = target(1)\n    final   = target(2)\n"), "{out}");
}

// ---------------------------------------------------------------- wrapping

const LONG_GUARD: &str =
    "T1: precondition start -> descend when z = approach.initial and F = approach.initial and Fx, Fy, Fz <= bottom.final max retries";

#[test]
fn a_long_guard_wraps_at_the_default_width() {
    let out = check_formatted(&net_of(LONG_GUARD));
    let expected = net_of(concat!(
        "    T1: precondition start -> descend  when z = approach.initial\n",
        "                                        and F = approach.initial\n",
        "                                        and Fx, Fy, Fz <= bottom.final  max retries",
    ));
    assert_eq!(out, expected);
    assert!(out.lines().all(|l| l.chars().count() <= DEFAULT_WIDTH));
    // A line that fits is not wrapped.
    let short = check_formatted(&net_of("a -> b when z = n.initial and F = n.initial"));
    assert!(short.contains("    a -> b  when z = n.initial and F = n.initial\n"), "{short}");
}

#[test]
fn a_long_guard_wraps_at_width_60() {
    let out = format_with(&net_of(LONG_GUARD), &Options { width: 60 }).expect("formats");
    let expected = net_of(concat!(
        "    T1: precondition start -> descend\n",
        "        when z = approach.initial\n",
        "         and F = approach.initial\n",
        "         and Fx, Fy, Fz <= bottom.final  max retries",
    ));
    assert_eq!(out, expected);
    assert_eq!(format_with(&out, &Options { width: 60 }).ok(), Some(out.clone()));
    assert_eq!(ir_of(&out), ir_of(&net_of(LONG_GUARD)));
}

#[test]
fn a_long_dim_list_wraps_after_its_commas() {
    let src = net_of("a -> b when any x, y, z, rx, ry, rz, Fx, Fy, Fz, Tx, Ty, Tz > n.final");
    let out = format_with(&src, &Options { width: 40 }).expect("formats");
    let expected = net_of(concat!(
        "    a -> b  when any x, y, z, rx, ry,\n",
        "                     rz, Fx, Fy, Fz, Tx,\n",
        "                     Ty, Tz > n.final",
    ));
    assert_eq!(out, expected);
    assert_eq!(ir_of(&out), ir_of(&src));
}

#[test]
fn a_rule_condition_wraps_like_a_guard() {
    let src = "skill A {\n  rule T12 = any x, y, z, rx, ry, rz > approach.final\n  rule T2 = all F <= n.final\n}\n";
    let out = format_with(src, &Options { width: 40 }).expect("formats");
    assert!(out.contains("  rule T12 = any x, y, z, rx, ry,\n                 rz > approach.final\n"), "{out}");
    assert_eq!(format_with(&out, &Options { width: 40 }).ok(), Some(out.clone()));
    let wide = check_formatted(src);
    assert!(wide.contains("  rule T12 = any x, y, z, rx, ry, rz > approach.final\n  rule T2  = all F <= n.final\n"), "{wide}");
}

#[test]
fn a_word_longer_than_the_width_stays_on_its_line() {
    let long = "s".repeat(150);
    let src = net_of(&format!("a -> {long} when z = n.initial and F = n.initial"));
    let out = check_formatted(&src);
    // The head is past the width: the guard starts a line of its own.
    assert!(out.contains(&format!("    a -> {long}\n        when z = n.initial and F = n.initial\n")), "{out}");
    let word = format!("x{}", "y".repeat(120));
    let src = net_of(&format!("a -> b when {word} = n.initial"));
    let out = format_with(&src, &Options { width: 20 }).expect("formats");
    assert!(out.lines().any(|l| l.trim_start() == format!("when {word} = n.initial")), "{out}");
    assert_eq!(format_with(&out, &Options { width: 20 }).ok(), Some(out.clone()));
}

#[test]
fn stdlib_and_fixtures_are_idempotent_at_every_width() {
    let fixtures = std::fs::read_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/tests/fixtures/fmt")).expect("fixtures");
    let mut texts: Vec<String> = stdlib_files().iter().map(|(_, t)| t.to_string()).collect();
    texts.extend(fixtures.filter_map(|e| std::fs::read_to_string(e.ok()?.path()).ok()));
    for text in &texts {
        for width in [1, 20, 40, 60, 80, 100, 1000] {
            let options = Options { width };
            let once = format_with(text, &options).unwrap_or_else(|e| panic!("width {width}: {e:?}"));
            assert_eq!(format_with(&once, &options).ok().as_ref(), Some(&once), "width {width} not idempotent:\n{once}");
            assert_eq!(ir_of(&once), ir_of(text), "width {width} changed the skills");
            assert_eq!(comment_texts(&once), comment_texts(text));
        }
    }
}

#[test]
fn stdlib_is_in_canonical_form() {
    for (name, text) in stdlib_files() {
        assert_eq!(format(text).ok().as_deref(), Some(*text), "{name} is not formatted (run `skillc fmt stdlib_skills/*.skill`)");
    }
}

// ---------------------------------------------------------------- hostile input

#[test]
fn a_guard_of_100k_chars_wraps_into_short_lines() {
    let conds: Vec<String> = (0..5000).map(|i| format!("x{i} = n.initial")).collect();
    let line = format!("a -> b when {}", conds.join(" and "));
    assert!(line.len() > 100_000);
    let out = check_formatted(&net_of(&line));
    assert!(out.lines().all(|l| l.chars().count() <= DEFAULT_WIDTH), "a line is over the width");
    assert_eq!(out.lines().filter(|l| l.trim_start().starts_with("and x")).count(), 4999);
}

#[test]
fn long_strings_and_comments_stay_whole() {
    let label = format!("\"{}\"", "é".repeat(100_000));
    let comment = format!("// {}", "ü".repeat(100_000));
    let src = format!("skill A {{\n  param a {label} {comment}\n  param bb \"b\" // c\n  description {label}\n}}\n");
    let out = check_formatted(&src);
    assert!(out.contains(&format!("  param a   {label}  {comment}\n")), "the label or comment was split");
    // The comment column is two after the longest line, counted in chars.
    assert_eq!(col(&out, "// c", "// c"), 2 + 8 + 2 + 100_002 + 2);
    assert!(out.contains(&format!("  description {label}\n")));
}

#[test]
fn thousands_of_params_align_in_linear_time() {
    let n = 20_000;
    let src: String = std::iter::once("skill A {\n".to_string())
        .chain((0..n).map(|i| format!("param p{i}: force = {i} N \"label {i}\" // c{i}\n")))
        .chain(std::iter::once("}\n".to_string()))
        .collect();
    let started = std::time::Instant::now();
    let out = format(&src).expect("formats");
    let elapsed = started.elapsed();
    let label_col = col(&out, "\"label 0\"", "\"");
    let comment_col = col(&out, "// c0", "//");
    for (i, line) in out.lines().filter(|l| l.contains("param")).enumerate().step_by(997) {
        assert_eq!(line.find('"'), Some(label_col), "label of line {i}");
        assert_eq!(line.find("//"), Some(comment_col), "comment of line {i}");
    }
    // "param p19999: force = 19999 N" is the longest head.
    assert_eq!(label_col, 2 + 29 + 2);
    // Generous: linear work on 20k lines takes well under a second; quadratic alignment
    // (every line against every other) would take minutes.
    assert!(elapsed.as_secs() < 30, "took {elapsed:?}");
}
