//! Rendering diagnostics: human-readable with source snippets on stderr, or flattened to
//! JSON (inside the command's JSON envelope under `--format json`).

use miette::Diagnostic;

use skillc::diagnostic;
use skillc::library::{Diag, Library, SourceId};

use super::{apply_cli_lints, envelope_diagnostics, Format};

/// At most this many diagnostics are rendered with source snippets (rendering reads the
/// source from its start, so thousands of them would take long); all are counted, and
/// `--format json` lists all.
pub const MAX_RENDERED: usize = 200;

/// Prints diagnostics in `format`; returns (errors, warnings).
pub fn report(lib: &Library, diags: &[Diag], format: Format) -> (usize, usize) {
    let mut errors = 0;
    let mut warnings = 0;
    let mut flat = Vec::new();
    let mut rendered = 0;
    // One line index per source: flattening each diagnostic from the text's start would be
    // quadratic in a file with many of them.
    let mut indexes: std::collections::HashMap<SourceId, diagnostic::LineIndex> = std::collections::HashMap::new();
    let linted: Vec<Diag> = diags.iter().filter_map(apply_cli_lints).collect();
    for d in &linted {
        let Some(src) = lib.source(d.source) else { continue };
        if diagnostic::is_error(&d.error) {
            errors += 1;
        } else {
            warnings += 1;
        }
        match format {
            Format::Human if rendered < MAX_RENDERED => {
                rendered += 1;
                let index = indexes.entry(d.source).or_insert_with(|| diagnostic::LineIndex::new(&src.text));
                err!("{}", diagnostic::render_indexed(&d.error, &src.path, &src.text, index));
            }
            Format::Human => {}
            Format::Json => {
                let index = indexes.entry(d.source).or_insert_with(|| diagnostic::LineIndex::new(&src.text));
                flat.push(diagnostic::flatten_indexed(&d.error, &src.path, &src.text, index));
            }
        }
    }
    match format {
        Format::Human => {
            if errors + warnings > rendered {
                errln!("... {} more not shown (`--format json` lists all)", errors + warnings - rendered);
            }
            if errors + warnings > 0 {
                errln!("{}", summary(errors, warnings));
            }
        }
        Format::Json if envelope_diagnostics(&mut flat) => {}
        Format::Json => match serde_json::to_string_pretty(&flat) {
            Ok(s) => outln!("{s}"),
            Err(e) => errln!("error: cannot serialize diagnostics: {e}"),
        },
    }
    (errors, warnings)
}

fn summary(errors: usize, warnings: usize) -> String {
    let plural = |n: usize, w: &str| format!("{n} {w}{}", if n == 1 { "" } else { "s" });
    match (errors, warnings) {
        (0, w) => plural(w, "warning"),
        (e, 0) => plural(e, "error"),
        (e, w) => format!("{}, {}", plural(e, "error"), plural(w, "warning")),
    }
}

/// Warnings of one code rendered in full per file in the human format; the rest are counted.
pub const WARNINGS_SHOWN_PER_CODE: usize = 10;

/// Prints diagnostics about one file (a plan, cell, scene or trace) in `format`; returns
/// the number of errors.
pub fn report_file(diags: &[&dyn Diagnostic], file: &str, text: &str, format: Format) -> usize {
    let errors = diags.iter().filter(|d| diagnostic::is_error(**d)).count();
    match format {
        Format::Human => {
            let index = diagnostic::LineIndex::new(text);
            // A plan that repeats one mistake thousands of times (a generated plan, say)
            // gets the first few of each warning in full and a count of the rest; errors
            // are all shown, and `--format json` lists every warning too.
            let mut shown: std::collections::HashMap<String, usize> = std::collections::HashMap::new();
            for d in diags {
                if !diagnostic::is_error(*d) {
                    let n = shown.entry(d.code().map(|c| c.to_string()).unwrap_or_default()).or_default();
                    *n += 1;
                    if *n > WARNINGS_SHOWN_PER_CODE {
                        continue;
                    }
                }
                err!("{}", diagnostic::render_indexed(*d, file, text, &index));
            }
            let mut hidden: Vec<(String, usize)> = shown.into_iter().filter(|(_, n)| *n > WARNINGS_SHOWN_PER_CODE).collect();
            hidden.sort();
            for (code, n) in hidden {
                let code = if code.is_empty() { String::new() } else { format!(" `{code}`") };
                errln!("note: {} more{code} {} in `{file}` not shown (`--format json` lists every one)", n - WARNINGS_SHOWN_PER_CODE, if n - WARNINGS_SHOWN_PER_CODE == 1 { "warning" } else { "warnings" });
            }
        }
        Format::Json => {
            let index = diagnostic::LineIndex::new(text);
            let mut flat: Vec<_> = diags.iter().map(|d| diagnostic::flatten_indexed(*d, file, text, &index)).collect();
            if !envelope_diagnostics(&mut flat) {
                match serde_json::to_string_pretty(&flat) {
                    Ok(s) => outln!("{s}"),
                    Err(e) => errln!("error: cannot serialize diagnostics: {e}"),
                }
            }
        }
    }
    errors
}

/// [`report_file`] for a slice of one concrete diagnostic type.
pub fn report_errors<E: Diagnostic>(errs: &[E], file: &str, text: &str, format: Format) -> usize {
    let d: Vec<&dyn Diagnostic> = errs.iter().map(|e| e as &dyn Diagnostic).collect();
    report_file(&d, file, text, format)
}

