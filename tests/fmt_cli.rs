//! `skillc fmt` and `skillc lsp` as a user runs them; every shipped skill file in canonical
//! form.

use std::io::Write as _;
use std::process::{Command, Stdio};

fn skillc(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_skillc")).args(args).output().expect("skillc runs")
}

const MESSY: &str = "skill A{category  assembly // c\n net{initial s   goal g\n s->g}}\n";

#[test]
fn check_lists_files_that_would_change_and_changes_nothing() {
    let dir = tempfile::tempdir().expect("tempdir");
    let messy = dir.path().join("messy.skill");
    let clean = dir.path().join("clean.skill");
    std::fs::write(&messy, MESSY).expect("write");
    let formatted = skillc::fmt::format(MESSY).expect("formats");
    std::fs::write(&clean, &formatted).expect("write");
    let out = skillc(&["fmt", "--check", messy.to_str().unwrap_or(""), clean.to_str().unwrap_or("")]);
    assert_eq!(out.status.code(), Some(1));
    let listed = String::from_utf8_lossy(&out.stdout);
    assert!(listed.contains("messy.skill") && !listed.contains("clean.skill"), "{listed}");
    assert_eq!(std::fs::read_to_string(&messy).expect("read"), MESSY);
    // Without --check the file is rewritten, after which --check is clean.
    let out = skillc(&["fmt", messy.to_str().unwrap_or("")]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read_to_string(&messy).expect("read"), formatted);
    let out = skillc(&["fmt", "--check", messy.to_str().unwrap_or("")]);
    assert_eq!(out.status.code(), Some(0));
    assert!(out.stdout.is_empty());
}

#[test]
fn refuses_to_write_a_file_it_cannot_parse() {
    let dir = tempfile::tempdir().expect("tempdir");
    let bad = dir.path().join("bad.skill");
    let text = "skill A {\n  category\n   net { initial s }\n}\n";
    std::fs::write(&bad, text).expect("write");
    let out = skillc(&["fmt", bad.to_str().unwrap_or("")]);
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("skillc::fmt::syntax_errors"), "{err}");
    assert_eq!(std::fs::read_to_string(&bad).expect("read"), text);
    let out = skillc(&["fmt", dir.path().join("missing.skill").to_str().unwrap_or("")]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn lsp_over_stdio_answers_and_exits() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_skillc"))
        .arg("lsp")
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .expect("skillc lsp starts");
    let frame = |body: &str| format!("Content-Length: {}\r\n\r\n{body}", body.len());
    let mut input = String::new();
    input.push_str(&frame(r#"{"jsonrpc":"2.0","id":1,"method":"initialize","params":{"capabilities":{}}}"#));
    input.push_str(&frame("this is not json"));
    input.push_str(&frame(r#"{"jsonrpc":"2.0","id":2,"method":"shutdown"}"#));
    input.push_str(&frame(r#"{"jsonrpc":"2.0","method":"exit"}"#));
    child.stdin.take().expect("stdin").write_all(input.as_bytes()).expect("write");
    let out = child.wait_with_output().expect("exits");
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("\"documentFormattingProvider\":true"), "{text}");
    assert!(text.contains("-32700"), "{text}");
    assert!(text.contains("\"id\":2"), "{text}");
}

/// Every skill file the project ships: the stdlib and whatever `examples/` holds.
fn shipped_skill_files() -> Vec<std::path::PathBuf> {
    fn walk(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else { return };
        for e in entries.flatten() {
            let path = e.path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|x| x == "skill") {
                out.push(path);
            }
        }
    }
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = Vec::new();
    walk(&root.join("stdlib_skills"), &mut files);
    walk(&root.join("examples"), &mut files);
    files.sort();
    files
}

/// CI fails here when a shipped skill file drifts from the canonical layout.
#[test]
fn shipped_skill_files_are_formatted() {
    let files = shipped_skill_files();
    assert!(files.len() >= 9, "the stdlib is missing: {files:?}");
    let mut args = vec!["fmt".to_string(), "--check".to_string()];
    args.extend(files.iter().map(|p| p.display().to_string()));
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = skillc(&args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "not in canonical form (run `skillc fmt` on them):\n{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn width_option_wraps_and_is_checked() {
    let dir = tempfile::tempdir().expect("tempdir");
    let file = dir.path().join("insert.skill");
    let stdlib = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("stdlib_skills/insert.skill");
    std::fs::copy(&stdlib, &file).expect("copy");
    let path = file.to_str().unwrap_or("");
    // At 60 columns the insert net's guards no longer fit.
    let out = skillc(&["fmt", "--check", "--width", "60", path]);
    assert_eq!(out.status.code(), Some(1));
    let out = skillc(&["fmt", "--width", "60", path]);
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let text = std::fs::read_to_string(&file).expect("read");
    let net = &text[text.find("  net {").unwrap_or(0)..];
    let transitions = net.lines().filter(|l| l.contains(" -> "));
    assert!(transitions.clone().all(|l| l.chars().count() <= 60), "{text}");
    assert!(net.lines().any(|l| l.trim_start().starts_with("and F = approach.initial")), "{text}");
    assert_eq!(skillc(&["fmt", "--check", "--width", "60", path]).status.code(), Some(0));
    // The default width puts it back.
    assert_eq!(skillc(&["fmt", "--check", path]).status.code(), Some(1));
    let out = skillc(&["fmt", path]);
    assert_eq!(out.status.code(), Some(0));
    assert_eq!(std::fs::read_to_string(&file).expect("read"), std::fs::read_to_string(&stdlib).expect("read"));
    // A width of 0 is a usage error.
    assert_eq!(skillc(&["fmt", "--width", "0", path]).status.code(), Some(2));
}
