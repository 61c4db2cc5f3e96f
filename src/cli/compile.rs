//! `skillc compile FILE --emit ir|ast`: compile one file and print the skills as JSON.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::ValueEnum;

use super::LibraryArgs;

/// What `compile` prints.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Emit {
    /// The lowered `SkillTemplate`s (composites expanded).
    Ir,
    /// The syntax tree.
    Ast,
}

/// Arguments of `skillc compile`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The skill file.
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// What to print.
    #[arg(long, value_enum, default_value_t = Emit::Ir)]
    pub emit: Emit,
    /// Only this skill of the file.
    #[arg(long, value_name = "NAME")]
    pub skill: Option<String>,
    /// Write the JSON to this file (atomically) instead of stdout.
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Library options.
    #[command(flatten)]
    pub lib: LibraryArgs,
}

/// Runs the command.
pub fn run(args: &Args) -> ExitCode {
    let (lib, ids, dir_ids) = match super::load(&args.lib, std::slice::from_ref(&args.file)) {
        Ok(x) => x,
        Err(code) => return code,
    };
    let Some(&id) = ids.first() else { return ExitCode::from(super::EXIT_USAGE) };
    let compiled = lib.compile();
    let mine: Vec<_> = ids.iter().chain(&dir_ids).copied().collect();
    let mut diags: Vec<_> = compiled.diagnostics.iter().filter(|d| mine.contains(&d.source)).cloned().collect();
    if args.emit == Emit::Ir {
        diags.extend(compiled.check_with(&ids, &args.lib.check_options()));
    }
    let (errors, _) = super::report(&lib, &diags, args.lib.format);
    if errors > 0 {
        return ExitCode::from(1);
    }
    let wanted = |name: &str| args.skill.as_deref().is_none_or(|s| s == name);
    let json = match args.emit {
        Emit::Ir => {
            let skills: Vec<_> = compiled
                .skills
                .iter()
                .filter(|s| s.source == id && wanted(&s.name))
                .filter_map(|s| s.template.as_ref())
                .collect();
            if skills.is_empty() {
                return no_such_skill(args);
            }
            serde_json::to_string_pretty(&skills)
        }
        Emit::Ast => {
            let Some(src) = lib.source(id) else { return ExitCode::from(super::EXIT_USAGE) };
            let skills: Vec<_> = src.ast.skills.iter().filter(|s| wanted(&s.name.text)).collect();
            if skills.is_empty() {
                return no_such_skill(args);
            }
            serde_json::to_string_pretty(&skills)
        }
    };
    match json {
        Ok(text) => match super::write_output(args.output.as_deref(), &text) {
            Ok(()) => ExitCode::SUCCESS,
            Err(code) => code,
        },
        Err(e) => {
            errln!("error: cannot serialize: {e}");
            ExitCode::from(super::EXIT_USAGE)
        }
    }
}

fn no_such_skill(args: &Args) -> ExitCode {
    match &args.skill {
        Some(s) => errln!("error: `{}` defines no skill `{s}`", args.file.display()),
        None => errln!("error: `{}` defines no skill", args.file.display()),
    }
    ExitCode::from(super::EXIT_USAGE)
}
