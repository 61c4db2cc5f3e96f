//! Every example in docs/ runs: each ```skill block of a docs/*.md page checks without
//! errors or warnings next to the standard library, and the JSON blocks of docs/cell.md
//! read as cells.

use std::path::Path;

use skillc::library::Library;

/// The fenced blocks of `text` whose info string is `lang`.
fn blocks<'a>(text: &'a str, lang: &str) -> Vec<&'a str> {
    let fence = format!("```{lang}\n");
    let mut out = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find(&fence) {
        let body = &rest[i + fence.len()..];
        let Some(end) = body.find("```") else { break };
        out.push(&body[..end]);
        rest = &body[end + 3..];
    }
    out
}

#[test]
fn every_skill_example_checks_clean() {
    let docs = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs");
    let mut seen = 0;
    let mut pages: Vec<_> = std::fs::read_dir(&docs).expect("docs/").flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|e| e == "md")).collect();
    pages.sort();
    for page in pages {
        let text = std::fs::read_to_string(&page).expect("a page");
        for (k, block) in blocks(&text, "skill").into_iter().enumerate() {
            let mut lib = Library::with_stdlib();
            let id = lib.add_source(&format!("{}#{k}", page.display()), block.as_bytes());
            let compiled = lib.compile();
            let mut diags: Vec<_> = compiled.diagnostics.iter().filter(|d| d.source == id).cloned().collect();
            diags.extend(compiled.check(&[id]));
            let rendered: Vec<String> = diags.iter().map(|d| skillc::diagnostic::render(&d.error, "example.skill", block)).collect();
            assert!(diags.is_empty(), "{} example {k}:\n{}", page.display(), rendered.join("\n"));
            assert!(compiled.skills.iter().any(|s| s.source == id && s.template.is_some()), "{} example {k} defines a skill", page.display());
            seen += 1;
        }
    }
    assert!(seen >= 2, "only {seen} skill examples in docs/");
}

#[test]
fn the_cell_examples_read() {
    let text = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/cell.md")).expect("docs/cell.md");
    let cells = blocks(&text, "json");
    assert!(!cells.is_empty());
    for (k, c) in cells.iter().enumerate() {
        if let Err(e) = skillc::cell::Cell::from_json(c) {
            panic!("docs/cell.md example {k}: {e:?}");
        }
    }
}
