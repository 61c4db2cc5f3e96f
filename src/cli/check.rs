//! `skillc check FILE...`: parse, lower and check every skill of the given files.

use std::path::PathBuf;
use std::process::ExitCode;

use super::LibraryArgs;

/// Arguments of `skillc check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Skill files to check.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Library options.
    #[command(flatten)]
    pub lib: LibraryArgs,
}

/// Runs the command.
pub fn run(args: &Args) -> ExitCode {
    let (lib, ids, dir_ids) = match super::load(&args.lib, &args.files) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let compiled = lib.compile();
    // Diagnostics of the files and directories the user gave; the embedded library is
    // tested on its own, and a broken part shows up as an error at the composite using it.
    let mine: Vec<_> = ids.iter().chain(&dir_ids).copied().collect();
    let mut diags: Vec<_> = compiled.diagnostics.iter().filter(|d| mine.contains(&d.source)).cloned().collect();
    diags.extend(compiled.check_with(&ids, &args.lib.check_options()));
    diags.sort_by_key(|d| d.source);
    let (errors, _) = super::report(&lib, &diags, args.lib.format);
    ExitCode::from(u8::from(errors > 0))
}
