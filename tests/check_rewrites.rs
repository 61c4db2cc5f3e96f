//! Equivalent rewrites never change the diagnostics: a state renamed everywhere, comments
//! added, parameter declarations reordered. Run over every checker fixture (each breaks one
//! rule, so there are diagnostics to keep) and the stdlib skills (which have none); the
//! codes, counted, must stay the same.

use std::collections::BTreeMap;
use std::path::Path;

use proptest::prelude::*;
use skillc::library::Library;

/// The diagnostic codes of `text`, counted.
fn codes(text: &str) -> BTreeMap<String, usize> {
    let mut lib = Library::with_stdlib();
    let id = lib.add_source("rewrite.skill", text.as_bytes());
    let compiled = lib.compile();
    let mut out = BTreeMap::new();
    let all = compiled.diagnostics.iter().filter(|d| d.source == id).cloned().chain(compiled.check(&[id]));
    for d in all {
        *out.entry(miette::Diagnostic::code(&d.error).map(|c| c.to_string()).unwrap_or_default()).or_insert(0) += 1;
    }
    out
}

/// The state names of the skills `text` defines.
fn states(text: &str) -> Vec<String> {
    let mut lib = Library::new();
    let id = lib.add_source("rewrite.skill", text.as_bytes());
    let compiled = lib.compile();
    let mut names: Vec<String> = compiled
        .skills
        .iter()
        .filter(|s| s.source == id)
        .filter_map(|s| s.template.as_ref())
        .flat_map(|t| t.parts.iter().flat_map(|p| p.net.states.iter().map(|s| s.name.clone())))
        .collect();
    names.sort();
    names.dedup();
    names
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// `from` replaced by `to` where it is a whole word.
fn rename(text: &str, from: &str, to: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    let mut prev: Option<char> = None;
    while let Some(i) = rest.find(from) {
        let before = rest[..i].chars().next_back().or(prev);
        let after = rest[i + from.len()..].chars().next();
        out.push_str(&rest[..i]);
        if before.is_some_and(is_ident) || after.is_some_and(is_ident) {
            out.push_str(from);
        } else {
            out.push_str(to);
        }
        prev = from.chars().next_back();
        rest = &rest[i + from.len()..];
    }
    out.push_str(rest);
    out
}

/// A trailing comment on every `every`-th line that has none and no string.
fn comment(text: &str, every: usize) -> String {
    text.lines()
        .enumerate()
        .map(|(i, l)| if i % every == 0 && !l.contains("//") && !l.contains('"') && !l.contains("/*") && !l.trim().is_empty() { format!("{l} // note {i}") } else { l.to_string() })
        .collect::<Vec<_>>()
        .join("\n")
        + "\n"
}

/// The `k`-th pair of adjacent `param` lines swapped.
fn swap_params(text: &str, k: usize) -> String {
    let mut lines: Vec<&str> = text.lines().collect();
    let pairs: Vec<usize> = (1..lines.len()).filter(|&i| lines[i - 1].trim_start().starts_with("param ") && lines[i].trim_start().starts_with("param ")).collect();
    if let Some(&i) = pairs.get(k % pairs.len().max(1)) {
        lines.swap(i - 1, i);
    }
    lines.join("\n") + "\n"
}

fn sources() -> Vec<(String, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for dir in ["tests/fixtures/check", "stdlib_skills"] {
        let mut files: Vec<_> = std::fs::read_dir(root.join(dir)).expect("a fixture directory").flatten().map(|e| e.path()).collect();
        files.sort();
        for f in files {
            let text = std::fs::read_to_string(&f).expect("readable");
            // Stdlib skills are renamed, so they do not shadow the library's own.
            let text = if dir == "stdlib_skills" { text.replace("skill ", "skill My") } else { text };
            out.push((f.display().to_string(), text));
        }
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    #[test]
    fn equivalent_rewrites_keep_the_diagnostics(file in any::<prop::sample::Index>(), state in any::<prop::sample::Index>(), every in 1usize..6, swap in 0usize..8) {
        let all = sources();
        let (name, text) = &all[file.index(all.len())];
        let before = codes(text);
        let names = states(text);
        let renamed = match names.get(state.index(names.len().max(1))) {
            Some(s) => rename(text, s, &format!("{s}_renamed")),
            None => text.clone(),
        };
        prop_assert_eq!(&codes(&renamed), &before, "{}: renaming a state", name);
        let commented = comment(&renamed, every);
        prop_assert_eq!(&codes(&commented), &before, "{}: adding comments", name);
        let swapped = swap_params(&commented, swap);
        prop_assert_eq!(&codes(&swapped), &before, "{}: reordering parameters", name);
    }
}

#[test]
fn the_rewrites_do_rewrite() {
    let text = "skill S {\n  param a: force = 1 N\n  param b: force = 2 N\n  net { initial start }\n}\n";
    assert!(rename(text, "start", "begin").contains("initial begin"));
    assert_eq!(rename("started start", "start", "x"), "started x");
    assert!(comment(text, 1).contains("// note 1"));
    let swapped = swap_params(text, 0);
    assert!(swapped.find("param b") < swapped.find("param a"), "{swapped}");
}
