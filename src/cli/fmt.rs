//! `skillc fmt [--check] [--width N] FILE...`: rewrite skill files in the canonical layout.

use std::path::PathBuf;
use std::process::ExitCode;

use skillc::diagnostic;
use skillc::fmt::FmtError;

/// Arguments of `skillc fmt`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Skill files to format in place.
    #[arg(required = true, value_name = "FILE")]
    pub files: Vec<PathBuf>,
    /// Change nothing; list the files that would change and exit 1 if there are any.
    #[arg(long)]
    pub check: bool,
    /// Wrap guards and rule conditions longer than this many characters.
    #[arg(long, value_name = "N", default_value_t = skillc::fmt::DEFAULT_WIDTH as u32, value_parser = clap::value_parser!(u32).range(1..))]
    pub width: u32,
}

/// Runs the command: 0 when every file is formatted (or, with `--check`, already was), 1
/// when a file would change or cannot be parsed, 2 on I/O failure.
pub fn run(args: &Args) -> ExitCode {
    let options = skillc::fmt::Options { width: args.width as usize };
    let mut failed = false;
    let mut io_failed = false;
    for path in &args.files {
        let bytes = match std::fs::read(path) {
            Ok(b) => b,
            Err(e) => {
                errln!("error: cannot read `{}`: {e}", path.display());
                io_failed = true;
                continue;
            }
        };
        let name = path.display().to_string();
        let (text, not_utf8) = skillc::parse::decode(&bytes);
        let result = match not_utf8 {
            Some(e) => Err(FmtError::Syntax { count: 1, location: e.span(), errors: vec![e] }),
            None => skillc::fmt::format_with(&text, &options),
        };
        let formatted = match result {
            Ok(f) => f,
            Err(e) => {
                err!("{}", diagnostic::render(&e, &name, &text));
                failed = true;
                continue;
            }
        };
        if formatted == text {
            continue;
        }
        if args.check {
            outln!("{name}");
            failed = true;
            continue;
        }
        if write_atomic(path, &formatted).is_err() {
            io_failed = true;
        }
    }
    if io_failed {
        ExitCode::from(super::EXIT_USAGE)
    } else {
        ExitCode::from(u8::from(failed))
    }
}

/// Replaces `path` by `text` through a temporary file in the same directory.
fn write_atomic(path: &std::path::Path, text: &str) -> Result<(), ()> {
    use std::io::Write as _;
    let result = skillc::output::temp_for(path).and_then(|mut f| {
        f.write_all(text.as_bytes())?;
        f.persist(path).map(|_| ()).map_err(|e| e.error)
    });
    result.map_err(|e| errln!("error: cannot write `{}`: {e}", path.display()))
}
