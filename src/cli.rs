//! The command line: subcommands, loading skill files, and rendering diagnostics (human to
//! stderr, `--format json` to stdout). The only place that prints.
//!
//! Exit status: 0 clean or warnings only, 1 errors, 2 usage or I/O failure.

/// Writes to stdout (`false`) or stderr (`true`). A closed pipe (`skillc explain --list |
/// head -1`) ends the process quietly instead of panicking as `println!` would; the reader
/// has gone, so nothing more is worth printing.
pub(crate) fn write_stream(to_stderr: bool, args: std::fmt::Arguments<'_>) {
    use std::io::Write as _;
    if !to_stderr {
        if let Ok(mut env) = ENVELOPE.lock() {
            if let Some(env) = env.as_mut() {
                let _ = env.output.write_fmt(args);
                return;
            }
        }
    }
    let result = if to_stderr {
        std::io::stderr().lock().write_fmt(args)
    } else {
        std::io::stdout().lock().write_fmt(args)
    };
    if let Err(e) = result {
        let code = if e.kind() == std::io::ErrorKind::BrokenPipe { 0 } else { i32::from(EXIT_USAGE) };
        std::process::exit(code);
    }
}

/// Bytes for stdout through the same path as [`write_stream`] (held in the JSON envelope
/// under `--format json`; a closed stdout ends the process quietly), for output written in
/// pieces such as a streamed RAPID module.
pub(crate) struct StdoutStream;

impl std::io::Write for StdoutStream {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if let Ok(mut env) = ENVELOPE.lock() {
            if let Some(env) = env.as_mut() {
                env.output.extend_from_slice(buf);
                return Ok(buf.len());
            }
        }
        if let Err(e) = std::io::stdout().lock().write_all(buf) {
            let code = if e.kind() == std::io::ErrorKind::BrokenPipe { 0 } else { i32::from(EXIT_USAGE) };
            std::process::exit(code);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> std::io::Result<()> {
        // Flushing the envelope is a no-op: it is printed when the command ends.
        let _ = std::io::stdout().lock().flush();
        Ok(())
    }
}

/// Under `--format json`, a command's diagnostics and what it writes to stdout, held until
/// it ends and then printed as one JSON document (`{"diagnostics": [...], "output": ...}`),
/// so a tool reading stdout parses exactly one value. `skillc check`, whose output is its
/// diagnostics, prints the bare array instead.
struct Envelope {
    diagnostics: Vec<diagnostic::Flat>,
    output: Vec<u8>,
}

static ENVELOPE: std::sync::Mutex<Option<Envelope>> = std::sync::Mutex::new(None);

/// Adds flattened diagnostics to the envelope; false when there is none (print them).
fn envelope_diagnostics(flat: &mut Vec<diagnostic::Flat>) -> bool {
    match ENVELOPE.lock() {
        Ok(mut env) => match env.as_mut() {
            Some(env) => {
                env.diagnostics.append(flat);
                true
            }
            None => false,
        },
        Err(_) => false,
    }
}

/// Runs `f` inside an envelope and prints it: the output as JSON when it is one JSON value
/// (`link --emit json`), as a string otherwise (a table, a RAPID module), `null` when empty.
fn enveloped(f: impl FnOnce() -> ExitCode) -> ExitCode {
    if let Ok(mut env) = ENVELOPE.lock() {
        *env = Some(Envelope { diagnostics: Vec::new(), output: Vec::new() });
    }
    let code = f();
    let Some(env) = ENVELOPE.lock().ok().and_then(|mut e| e.take()) else { return code };
    let text = String::from_utf8_lossy(&env.output);
    let output = if text.trim().is_empty() {
        serde_json::Value::Null
    } else {
        serde_json::from_str(&text).unwrap_or_else(|_| serde_json::Value::String(text.into_owned()))
    };
    let doc = serde_json::json!({ "diagnostics": env.diagnostics, "output": output });
    match serde_json::to_string_pretty(&doc) {
        Ok(s) => write_stream(false, format_args!("{s}\n")),
        Err(e) => write_stream(true, format_args!("error: cannot serialize the output: {e}\n")),
    }
    code
}

/// `print!` that exits quietly on a closed stdout.
macro_rules! out {
    ($($t:tt)*) => { $crate::cli::write_stream(false, format_args!($($t)*)) };
}
/// `println!` that exits quietly on a closed stdout.
macro_rules! outln {
    () => { $crate::cli::write_stream(false, format_args!("\n")) };
    ($($t:tt)*) => { $crate::cli::write_stream(false, format_args!("{}\n", format_args!($($t)*))) };
}
/// `eprint!` that exits quietly on a closed stderr.
macro_rules! err {
    ($($t:tt)*) => { $crate::cli::write_stream(true, format_args!($($t)*)) };
}
/// `eprintln!` that exits quietly on a closed stderr.
macro_rules! errln {
    ($($t:tt)*) => { $crate::cli::write_stream(true, format_args!("{}\n", format_args!($($t)*))) };
}

mod calibrate;
mod check;
mod diagnostics;
mod compile;
mod emit_rapid;
mod estimate;
mod estimate_report;
mod explain;
mod link;
mod fmt;
mod graph;
mod plot;
mod report;
mod lsp;
mod run;
mod run_rapid;
mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

use std::path::Path;

use miette::Diagnostic;

use skillc::cell::Cell;
use skillc::diagnostic;
use skillc::ir::SkillTemplate;
use skillc::library::{Diag, Library, SourceId};
use skillc::link::{Linked, LinkOptions};
use skillc::plan::{self, Plan};
use skillc::program::Program;

pub use diagnostics::{report, report_errors, report_file};

/// skillc: force-supervised robot assembly skills, checked before anything moves.
#[derive(Debug, Parser)]
#[command(name = "skillc", version, about)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Parse, lower and check skill files; report every diagnostic.
    Check(check::Args),
    /// Compile skill files and print an intermediate form as JSON.
    Compile(compile::Args),
    /// Print the long explanation of a diagnostic code.
    Explain(explain::Args),
    /// Link a plan and write it as ABB RAPID modules.
    EmitRapid(emit_rapid::Args),
    /// Link an assembly plan against the skill library and a cell into a program.
    Link(link::Args),
    /// Identify friction and calibrate the force estimator's weights from joint logs.
    Calibrate(calibrate::Args),
    /// Estimate contact forces from a joint log, or report their accuracy.
    Estimate(estimate::Args),
    /// Rewrite skill files in the canonical layout (`--check`: only list those that differ).
    Fmt(fmt::Args),
    /// Run the language server on stdin/stdout.
    Lsp(lsp::Args),
    /// Draw motion nets of a skill file or a linked plan (DOT or SVG).
    Graph(graph::Args),
    /// Plot a run trace: current and desired state, tolerance band, transitions (SVG).
    Plot(plot::Args),
    /// Write a self-contained HTML report of a run: summary, nets with the path taken, plots.
    Report(report::ReportArgs),
    /// Link a plan and execute it on the simulated controller.
    Run(run::Args),
    /// Run a plan many times with varied poses, stiffness, friction, noise, latency and
    /// faults; the success rate, failures by cause, retries and cycle times (`merge` joins
    /// shards).
    Sweep(sweep::Args),
}

/// How diagnostics are printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum Format {
    /// Rendered with source snippets, to stderr.
    #[default]
    Human,
    /// A JSON array of flat diagnostics, to stdout.
    Json,
}

/// Options shared by the commands that read skills.
#[derive(Debug, Clone, clap::Args)]
pub struct LibraryArgs {
    /// Extra directories of `*.skill` files to resolve composites against.
    #[arg(long = "skills", value_name = "DIR")]
    pub skills: Vec<PathBuf>,
    /// Diagnostic output format.
    #[arg(long, value_enum, default_value_t = Format::Human)]
    pub format: Format,
    /// Do not report this checker warning (`CODE` or `skillc::check::CODE`; repeatable).
    #[arg(long = "allow", value_name = "CODE")]
    pub allow: Vec<String>,
    /// Report this checker warning as an error; `warnings` for all of them (repeatable).
    #[arg(long = "deny", value_name = "CODE|warnings")]
    pub deny: Vec<String>,
    /// The largest retry bound accepted (`max N`, or a count parameter's default).
    #[arg(long, value_name = "N", default_value_t = skillc::check::DEFAULT_MAX_RETRIES)]
    pub max_retries: u32,
}

impl LibraryArgs {
    /// The checker's settings from the command line.
    pub fn check_options(&self) -> skillc::check::Options {
        skillc::check::Options { max_retries: self.max_retries }
    }
}

/// The command line's `--allow` and `--deny`, as full codes.
#[derive(Debug, Default)]
struct CliLints {
    allow: Vec<String>,
    deny: Vec<String>,
    deny_warnings: bool,
}

static CLI_LINTS: std::sync::OnceLock<CliLints> = std::sync::OnceLock::new();

/// Reads `--allow` and `--deny`; an unknown code is a usage error.
fn set_cli_lints(args: &LibraryArgs) -> Result<(), String> {
    let full = |c: &str| -> Result<String, String> {
        let code = if c.contains("::") { c.to_string() } else { format!("skillc::check::{c}") };
        if skillc::check::EXPLANATIONS.iter().any(|(k, _)| *k == code) {
            Ok(code)
        } else {
            Err(format!("`{c}` is not a checker diagnostic code (`skillc explain --list` lists them)"))
        }
    };
    let mut lints = CliLints::default();
    for c in &args.allow {
        lints.allow.push(full(c)?);
    }
    for c in &args.deny {
        if c == "warnings" {
            lints.deny_warnings = true;
        } else {
            lints.deny.push(full(c)?);
        }
    }
    let _ = CLI_LINTS.set(lints);
    Ok(())
}

/// The command line's lints applied to one diagnostic: an allowed warning dropped, a denied
/// one made an error.
fn apply_cli_lints(d: &Diag) -> Option<Diag> {
    let Some(l) = CLI_LINTS.get() else { return Some(d.clone()) };
    if diagnostic::is_error(&d.error) {
        return Some(d.clone());
    }
    let code = d.error.code().map(|c| c.to_string()).unwrap_or_default();
    if l.allow.contains(&code) {
        return None;
    }
    if l.deny_warnings || l.deny.contains(&code) {
        let by = if l.deny.contains(&code) { format!("`--deny {code}`") } else { "`--deny warnings`".to_string() };
        let error = skillc::library::FrontendError::Denied(Box::new(skillc::library::Denied { inner: Box::new(d.error.clone()), by }));
        return Some(Diag { source: d.source, error });
    }
    Some(d.clone())
}

/// Options shared by the commands that link a plan: the cell to link against and the
/// skill preferences.
#[derive(Debug, Clone, clap::Args)]
pub struct LinkArgs {
    /// The robot cell (JSON, docs/cell.md); default: the built-in dual 7-DOF arm.
    #[arg(long, value_name = "FILE")]
    pub cell: Option<PathBuf>,
    /// Prefer this skill where several fit (repeatable; wins over the plan's choice).
    #[arg(long, value_name = "SKILL")]
    pub prefer: Vec<String>,
}

/// Exit code for usage or I/O failures.
pub const EXIT_USAGE: u8 = 2;

/// Runs the command line.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    let lib_args = match &cli.command {
        Command::Check(a) => Some(&a.lib),
        Command::Compile(a) => Some(&a.lib),
        Command::EmitRapid(a) => Some(&a.lib),
        Command::Link(a) => Some(&a.lib),
        Command::Plot(a) => Some(&a.lib),
        Command::Run(a) => Some(&a.lib),
        Command::Report(a) => Some(&a.run.lib),
        Command::Sweep(a) if a.command.is_none() => Some(&a.lib),
        _ => None,
    };
    if let Some(a) = lib_args {
        if let Err(msg) = set_cli_lints(a) {
            write_stream(true, format_args!("error: {msg}\n"));
            return ExitCode::from(EXIT_USAGE);
        }
    }
    let json = match &cli.command {
        Command::Compile(a) => a.lib.format,
        Command::EmitRapid(a) => a.lib.format,
        Command::Link(a) => a.lib.format,
        Command::Plot(a) => a.lib.format,
        Command::Run(a) => a.lib.format,
        Command::Report(a) => a.run.lib.format,
        Command::Sweep(a) => sweep::format(a),
        Command::Estimate(a) => a.format,
        _ => Format::Human,
    } == Format::Json;
    if json {
        return enveloped(move || dispatch(cli.command));
    }
    dispatch(cli.command)
}

fn dispatch(command: Command) -> ExitCode {
    match command {
        Command::Check(a) => check::run(&a),
        Command::Compile(a) => compile::run(&a),
        Command::Explain(a) => explain::run(&a),
        Command::EmitRapid(a) => emit_rapid::run(&a),
        Command::Link(a) => link::run(&a),
        Command::Calibrate(a) => calibrate::run(&a),
        Command::Estimate(a) => estimate::run(&a),
        Command::Fmt(a) => fmt::run(&a),
        Command::Lsp(a) => lsp::run(&a),
        Command::Graph(a) => graph::run(&a),
        Command::Plot(a) => plot::run(&a),
        Command::Report(a) => report::run(&a),
        Command::Run(a) => run::run(&a),
        Command::Sweep(a) => sweep::run(&a),
    }
}

/// The standard library plus `--skills` directories plus `files`; returns the library and
/// the ids of `files`. A file or directory that cannot be read is reported (naming the path)
/// and gives `Err` with the exit code.
pub fn load(args: &LibraryArgs, files: &[PathBuf]) -> Result<(Library, Vec<SourceId>, Vec<SourceId>), ExitCode> {
    let mut lib = Library::with_stdlib();
    let mut failed = false;
    let mut dir_ids = Vec::new();
    for d in &args.skills {
        match lib.add_dir(d) {
            Ok(ids) => dir_ids.extend(ids),
            Err(e) => {
                errln!("error: cannot read skill directory `{}`: {e}", d.display());
                failed = true;
            }
        }
    }
    let mut ids = Vec::new();
    for f in files {
        if f.is_dir() {
            errln!("error: `{}` is a directory; pass it with `--skills` or give its files", f.display());
            failed = true;
            continue;
        }
        match lib.add_file(f) {
            Ok(id) => ids.push(id),
            Err(e) => {
                errln!("error: cannot read `{}`: {e}", f.display());
                failed = true;
            }
        }
    }
    if failed {
        return Err(ExitCode::from(EXIT_USAGE));
    }
    Ok((lib, ids, dir_ids))
}

/// Writes `text` to `path` atomically (a temporary file in the target directory, renamed),
/// or to stdout when `path` is None.
pub fn write_output(path: Option<&std::path::Path>, text: &str) -> Result<(), ExitCode> {
    use std::io::Write as _;
    let Some(path) = path else {
        outln!("{text}");
        return Ok(());
    };
    let result = skillc::output::temp_for(path).and_then(|mut f| {
        f.write_all(text.as_bytes())?;
        f.write_all(b"\n")?;
        f.persist(path).map(|_| ()).map_err(|e| e.error)
    });
    result.map_err(|e| {
        errln!("error: cannot write `{}`: {e}", path.display());
        ExitCode::from(EXIT_USAGE)
    })
}

/// Reads a file as text (invalid UTF-8 replaced, so the reader reports it at its place);
/// an unreadable file is reported naming the path.
pub fn read_text(path: &Path) -> Result<String, ExitCode> {
    std::fs::read(path).map(|b| String::from_utf8_lossy(&b).into_owned()).map_err(|e| {
        errln!("error: cannot read `{}`: {e}", path.display());
        ExitCode::from(EXIT_USAGE)
    })
}

/// The checked skill templates: the standard library plus `--skills` directories. Library
/// diagnostics are printed; any error stops here, since linking against a broken skill
/// would only produce confusing follow-on errors.
pub fn templates(args: &LibraryArgs) -> Result<Vec<SkillTemplate>, ExitCode> {
    let (lib, _, dir_ids) = load(args, &[])?;
    let compiled = lib.compile();
    let mut diags = compiled.diagnostics.clone();
    diags.extend(compiled.check_with(&dir_ids, &args.check_options()));
    let (errors, _) = report(&lib, &diags, args.format);
    if errors > 0 {
        return Err(ExitCode::from(1));
    }
    Ok(compiled.skills.iter().filter_map(|s| s.template.clone()).collect())
}

/// The cell of `--cell FILE`, or the built-in dual 7-DOF arm.
pub fn load_cell(path: Option<&Path>, format: Format) -> Result<Cell, ExitCode> {
    let Some(path) = path else { return Ok(Cell::default_dual_arm()) };
    let text = read_text(path)?;
    let mut cell = Cell::from_json(&text).map_err(|errs| {
        report_errors(&errs, &path.display().to_string(), &text, format);
        ExitCode::from(1)
    })?;
    read_arm_models(&mut cell, path, &text, format)?;
    Ok(cell)
}

/// Reads the joint models of the arms of the cell file at `path` (its text `text`) that
/// name a URDF ([`Cell::read_urdf_models`]), reporting every problem against its file.
pub fn read_arm_models(cell: &mut Cell, path: &Path, text: &str, format: Format) -> Result<(), ExitCode> {
    cell.read_urdf_models(path.parent().unwrap_or(Path::new(".")), text).map_err(|problems| {
        for p in problems {
            let file = p.path.display().to_string();
            match p.unreadable {
                Some(why) => errln!("error: arm {}: cannot read the URDF `{file}`: {why}", p.arm),
                None => {
                    report_errors(&p.in_cell, &path.display().to_string(), text, format);
                    report_errors(&p.errors, &file, &p.text, format);
                    errln!("note: arm {}'s joint model is read from `{file}` (`urdf` in the cell)", p.arm);
                }
            }
        }
        ExitCode::from(1)
    })
}

/// The cell for a plan: `--cell FILE`, else `cell.json` beside the plan when there is one
/// (as `scene.toml` is found), else the built-in cell.
pub fn load_plan_cell(path: Option<&Path>, plan: &Path, format: Format) -> Result<Cell, ExitCode> {
    let beside = plan.parent().unwrap_or(Path::new(".")).join("cell.json");
    match path {
        Some(p) => load_cell(Some(p), format),
        None if beside.is_file() => load_cell(Some(&beside), format),
        None => load_cell(None, format),
    }
}

/// A plan read from a file, with its text kept so later stages can point into it.
pub struct PlanSource {
    /// The path as given, for diagnostics.
    pub file: String,
    /// The XML text.
    pub text: String,
    /// The typed assembly tree.
    pub plan: Plan,
}

/// Reads and validates a plan; reader diagnostics are printed.
pub fn read_plan(path: &Path, format: Format) -> Result<PlanSource, ExitCode> {
    let file = path.display().to_string();
    let text = read_text(path)?;
    match plan::read(&text) {
        Ok(plan) => Ok(PlanSource { file, text, plan }),
        Err(errs) => {
            report_errors(&errs, &file, &text, format);
            Err(ExitCode::from(1))
        }
    }
}

/// Links a plan source against the templates and the cell; prints the link diagnostics
/// (warnings included) and returns the whole result, so `link --explain` can show why.
pub fn link_source(src: &PlanSource, cell: &Cell, templates: &[SkillTemplate], prefer: &[String], format: Format) -> Linked {
    let linked = skillc::link::link(&src.plan, cell, templates, &LinkOptions { prefer: prefer.to_vec() });
    if !linked.diagnostics.is_empty() {
        report_errors(&linked.diagnostics, &src.file, &src.text, format);
    }
    linked
}

/// What the commands that start from a plan share: the checked library, the cell, the plan,
/// and the linked program.
pub struct LinkedPlan {
    /// The cell the plan was linked for.
    pub cell: Cell,
    /// The plan and its text.
    pub source: PlanSource,
    /// The linked program.
    pub program: Program,
}

/// Library, cell, plan and link in one: everything printed, the program or the exit code.
pub fn link_plan(plan: &Path, link: &LinkArgs, lib: &LibraryArgs) -> Result<LinkedPlan, ExitCode> {
    let templates = templates(lib)?;
    let cell = load_plan_cell(link.cell.as_deref(), plan, lib.format)?;
    let source = read_plan(plan, lib.format)?;
    let linked = link_source(&source, &cell, &templates, &link.prefer, lib.format);
    let program = linked.program.ok_or(ExitCode::from(1))?;
    Ok(LinkedPlan { cell, source, program })
}
