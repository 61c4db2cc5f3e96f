//! `skillc plot TRACE.csv -o FILE.svg`: current and desired state of chosen dimensions over
//! time (or over a position dimension with `--vs`), the tolerance band and the transitions
//! fired. With `--plan` the band is the plan's tolerance and the trace is checked against the
//! plan. Nothing is written when there is an error.

use std::path::PathBuf;
use std::process::ExitCode;

use miette::Diagnostic;

use skillc::plot::{self, PlotError, PlotOptions};

use super::{link_plan, read_text, report_file};
use super::{Format, LibraryArgs, EXIT_USAGE};

/// Arguments of `skillc plot`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A trace written by `skillc run --trace`.
    #[arg(value_name = "TRACE")]
    pub trace: PathBuf,
    /// Dimensions to plot, one panel each (names or groups, comma separated).
    #[arg(long, value_name = "DIMS", default_value = "Fx,Fy,Fz,z")]
    pub dims: String,
    /// Only the rows of this skill: a step number, `Insert 1`, or a template name.
    #[arg(long, value_name = "N")]
    pub skill: Option<String>,
    /// Plot over this dimension of the current state instead of time (force over position).
    #[arg(long, value_name = "DIM")]
    pub vs: Option<String>,
    /// The plan the trace was run from: the band is its tolerance, and rows are checked.
    #[arg(long, value_name = "PLAN")]
    pub plan: Option<PathBuf>,
    /// The cell and skill preferences.
    #[command(flatten)]
    pub link: super::LinkArgs,
    /// Write the SVG here (atomically); default stdout.
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Library options.
    #[command(flatten)]
    pub lib: LibraryArgs,
}

fn fail(errs: &[PlotError], file: &str, text: &str, format: Format) -> ExitCode {
    let d: Vec<&dyn Diagnostic> = errs.iter().map(|e| e as &dyn Diagnostic).collect();
    report_file(&d, file, text, format);
    ExitCode::from(1)
}

/// Runs the command.
pub fn run(args: &Args) -> ExitCode {
    let format = args.lib.format;
    let file = args.trace.display().to_string();
    // Both options are checked before either is reported, so all their problems show at once.
    let dims = plot::parse_dims(&args.dims);
    let vs = match &args.vs {
        None => Ok(None),
        Some(name) => skillc::dims::Dim::ALL.into_iter().find(|d| d.name() == name.trim()).map(Some).ok_or_else(|| plot::unknown_dim(name)),
    };
    let (dims, vs) = match (dims, vs) {
        (Ok(d), Ok(v)) => (d, v),
        (dims, vs) => {
            if let Err(e) = &dims {
                fail(e, "--dims", &args.dims, format);
            }
            if let Err(e) = &vs {
                fail(std::slice::from_ref(e), "--vs", args.vs.as_deref().unwrap_or(""), format);
            }
            return ExitCode::from(1);
        }
    };
    let text = match read_text(&args.trace) {
        Ok(t) => t,
        Err(code) => return code,
    };
    let program = match &args.plan {
        None => None,
        Some(p) => match link_plan(p, &args.link, &args.lib).map(|l| l.program) {
            Ok(p) => Some(p),
            Err(code) => return code,
        },
    };
    let title = match &args.skill {
        Some(s) => format!("{} — {s}", args.trace.file_name().map_or(file.clone(), |f| f.to_string_lossy().into_owned())),
        None => args.trace.file_name().map_or(file.clone(), |f| f.to_string_lossy().into_owned()),
    };
    let options = PlotOptions { dims, vs, skill: args.skill.clone(), title, id_prefix: "p".into() };
    let svg = match plot::plot(&text, program.as_ref(), &options) {
        Ok(s) => s,
        Err(errs) => return fail(&errs, &file, &text, format),
    };
    match super::write_output(args.output.as_deref(), svg.trim_end()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(_) => ExitCode::from(EXIT_USAGE),
    }
}
