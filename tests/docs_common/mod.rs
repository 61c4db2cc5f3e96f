//! Runs the code blocks of a documentation page (`tests/docs_examples.rs`).
//!
//! Each page gets a sandbox: a temporary copy of the parts of the repository its commands
//! read (examples, grammar, cells, the standard library, the test fixtures). Its blocks run
//! in page order in that directory, so a block may write a file (`file=PATH`) that later
//! commands use, and a command may write files that later commands read.

pub mod blocks;
pub mod console;
pub mod validate;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

pub use blocks::Block;

/// The repository root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// What the repository copies into a sandbox: everything a documented command reads.
const SANDBOX_DIRS: &[&str] = &["examples", "grammar", "cells", "robots", "stdlib_skills", "tests/fixtures/rapid", "docs"];

/// What running a page's blocks found.
#[derive(Debug, Default)]
pub struct Outcome {
    /// One entry per failed block or command: `page:line: message`.
    pub failures: Vec<String>,
    /// Blocks marked `norun`: `page:line` and the reason given.
    pub norun: Vec<(String, String)>,
    /// `text` blocks (figures and listings): `page:line`.
    pub figures: Vec<String>,
    /// Blocks run or validated, by kind.
    pub ran: BTreeMap<String, usize>,
    /// Commands run.
    pub commands: usize,
}

fn copy_dir(from: &Path, to: &Path) -> std::io::Result<()> {
    std::fs::create_dir_all(to)?;
    for e in std::fs::read_dir(from)? {
        let e = e?;
        let target = to.join(e.file_name());
        if e.file_type()?.is_dir() {
            copy_dir(&e.path(), &target)?;
        } else {
            std::fs::copy(e.path(), &target)?;
        }
    }
    Ok(())
}

/// A fresh sandbox with the repository's inputs.
pub fn sandbox() -> tempfile::TempDir {
    let dir = tempfile::tempdir().expect("a temporary directory");
    for d in SANDBOX_DIRS {
        copy_dir(&root().join(d), &dir.path().join(d)).unwrap_or_else(|e| panic!("copying {d}: {e}"));
    }
    dir
}

/// Runs every block of the page at `page` (relative to the repository root).
pub fn run_page(page: &str) -> Outcome {
    let text = std::fs::read_to_string(root().join(page)).unwrap_or_else(|e| panic!("{page}: {e}"));
    let dir = sandbox();
    run_text(page, &text, dir.path())
}

/// A path of a `file=` attribute: relative, inside the sandbox.
fn sandbox_path(dir: &Path, rel: &str) -> Result<PathBuf, String> {
    let p = Path::new(rel);
    if rel.is_empty() || p.is_absolute() || p.components().any(|c| matches!(c, std::path::Component::ParentDir)) {
        return Err(format!("`file={rel}` must be a relative path inside the repository"));
    }
    Ok(dir.join(p))
}

/// Runs the blocks of `text` (the page `page`) in the sandbox `dir`.
pub fn run_text(page: &str, text: &str, dir: &Path) -> Outcome {
    let mut out = Outcome::default();
    let blocks = match blocks::blocks(page, text) {
        Ok(b) => b,
        Err(e) => {
            out.failures.push(e);
            return out;
        }
    };
    // The last text written to each `file=` path, to compare with the repository's file.
    let mut written: BTreeMap<String, (usize, String)> = BTreeMap::new();
    for b in &blocks {
        if let Some(reason) = b.attr("norun") {
            if reason.trim().is_empty() {
                out.failures.push(format!("{}: `norun` needs a reason: norun=\"why\"", b.at()));
            }
            out.norun.push((b.at(), reason.to_string()));
            continue;
        }
        let file = match b.attr("file").map(|f| sandbox_path(dir, f)) {
            Some(Ok(p)) => {
                let write = p.parent().map_or(Ok(()), std::fs::create_dir_all).and_then(|_| std::fs::write(&p, &b.body));
                if let Err(e) = write {
                    out.failures.push(format!("{}: writing {}: {e}", b.at(), p.display()));
                    continue;
                }
                written.insert(b.attr("file").unwrap_or_default().to_string(), (b.line, b.body.clone()));
                Some(p)
            }
            Some(Err(e)) => {
                out.failures.push(format!("{}: {e}", b.at()));
                continue;
            }
            None => None,
        };
        let result = match b.kind.as_str() {
            "console" => {
                run_console(b, dir, &mut out);
                Ok(())
            }
            "skill" if b.attr("broken").is_some() => {
                if file.is_none() {
                    Err("a `broken` skill block needs `file=PATH` for the commands that show its diagnostics".to_string())
                } else {
                    Ok(())
                }
            }
            "skill" => validate::skill(b.attr("file").unwrap_or("example.skill"), &b.body),
            "json" if b.attr("cell").is_some() => validate::cell(&b.body),
            "json" if b.attr("force-inputs").is_some() => validate::force_inputs(&b.body),
            "json" if b.attr("force-weights").is_some() => validate::force_weights(&b.body),
            "json" => Err("a json block says what it is (`json cell`, `json force-inputs`, `json force-weights`)".into()),
            "toml" => validate::scene(&b.body),
            "xml" => {
                let path = file.clone().unwrap_or_else(|| dir.join(format!(".docs-block-{}.xml", b.line)));
                let w = if file.is_none() { std::fs::write(&path, &b.body).map_err(|e| e.to_string()) } else { Ok(()) };
                w.and_then(|_| validate::plan(&path, &dir.join("grammar/assembly-tree.xsd"), &b.body))
            }
            "text" => {
                out.figures.push(b.at());
                Ok(())
            }
            "" => Err("a code block needs a kind (console, skill, json cell, xml, toml, text) or norun=\"why\"".into()),
            k => Err(format!("`{k}` blocks are not run by the docs test: mark the block norun=\"why\"")),
        };
        match result {
            Ok(()) => *out.ran.entry(b.kind.clone()).or_default() += 1,
            Err(e) => out.failures.push(format!("{}: {e}", b.at())),
        }
    }
    // A page that shows a repository file shows it as it is.
    for (rel, (line, body)) in &written {
        let repo = root().join(rel);
        if let Ok(actual) = std::fs::read_to_string(&repo) {
            if &actual != body {
                out.failures.push(format!("{page}:{line}: the block differs from the repository's `{rel}` (the last block writing it must equal it)"));
            }
        }
    }
    out
}

fn run_console(b: &Block, dir: &Path, out: &mut Outcome) {
    let steps = match console::parse(&b.body, b.line + 1) {
        Ok(s) => s,
        Err(e) => {
            out.failures.push(format!("{}: {e}", b.at()));
            return;
        }
    };
    for step in &steps {
        out.commands += 1;
        let shown = step.argv.join(" ");
        let result = console::run(&step.argv, dir).and_then(|ran| console::check(step, &ran));
        if let Err(e) = result {
            out.failures.push(format!("{} (command on line {}): `{shown}`: {e}", b.at(), step.line));
        }
    }
}
