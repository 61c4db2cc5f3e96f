//! `skillc graph FILE`: the motion net of the skills in a skill file, or of every arm of a
//! linked plan (`*.xml`), as Graphviz DOT or as SVG laid out by skillc itself.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;

use skillc::graph::{self, NetGraph};

use super::{Format, LibraryArgs, EXIT_USAGE};

/// Output format of a picture.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum GraphFormat {
    /// Graphviz DOT.
    #[default]
    Dot,
    /// SVG, laid out by skillc.
    Svg,
}

/// Arguments of `skillc graph`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A skill file (`*.skill`) or a linked assembly plan (`*.xml`).
    #[arg(value_name = "FILE")]
    pub file: PathBuf,
    /// Only this skill of the file (default: every skill defined in it); for a plan, a step
    /// number, a skill (`Insert 1`) or a template name.
    #[arg(long, value_name = "NAME")]
    pub skill: Option<String>,
    /// Picture format.
    #[arg(long, value_enum, default_value_t = GraphFormat::Dot)]
    pub format: GraphFormat,
    /// The cell and skill preferences.
    #[command(flatten)]
    pub link: super::LinkArgs,
    /// Write to this file (atomically) instead of stdout.
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Extra directories of `*.skill` files to resolve composites against.
    #[arg(long = "skills", value_name = "DIR")]
    pub skills: Vec<PathBuf>,
}

impl Args {
    /// `--format` names the picture format here, so diagnostics are always human-readable.
    fn lib(&self) -> LibraryArgs {
        LibraryArgs { skills: self.skills.clone(), format: Format::Human, allow: Vec::new(), deny: Vec::new(), max_retries: skillc::check::DEFAULT_MAX_RETRIES }
    }
}

fn is_plan(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("xml"))
}

fn skill_graph(args: &Args) -> Result<NetGraph, ExitCode> {
    let (lib, ids, _) = super::load(&args.lib(), std::slice::from_ref(&args.file))?;
    let compiled = lib.compile();
    let (errors, _) = super::report(&lib, &compiled.diagnostics, Format::Human);
    if errors > 0 {
        return Err(ExitCode::from(1));
    }
    let mine: Vec<_> = compiled.skills.iter().filter(|s| ids.contains(&s.source)).collect();
    let chosen: Vec<_> = match &args.skill {
        // A stdlib skill may be named too, so `--skill Insert` works with any file.
        Some(name) => compiled.skills.iter().filter(|s| &s.name == name).collect(),
        None => mine,
    };
    if chosen.is_empty() {
        match &args.skill {
            Some(name) => {
                let known: Vec<&str> = compiled.skills.iter().map(|s| s.name.as_str()).collect();
                errln!("error: no skill `{name}`; known skills: {}", known.join(", "));
            }
            None => errln!("error: `{}` defines no skill", args.file.display()),
        }
        return Err(ExitCode::from(EXIT_USAGE));
    }
    let mut out: Option<NetGraph> = None;
    for s in chosen {
        let Some(t) = &s.template else {
            errln!("error: skill `{}` did not compile", s.name);
            return Err(ExitCode::from(1));
        };
        let g = graph::from_template(t);
        match &mut out {
            None => out = Some(g),
            Some(all) => {
                all.title = format!("{}, {}", all.title, g.title);
                all.clusters.extend(g.clusters);
                all.links.extend(g.links);
            }
        }
    }
    out.ok_or(ExitCode::from(EXIT_USAGE))
}

/// Runs the command.
pub fn run(args: &Args) -> ExitCode {
    let g = if is_plan(&args.file) {
        match super::link_plan(&args.file, &args.link, &args.lib()).map(|l| l.program) {
            Ok(p) => match &args.skill {
                None => graph::from_program(&p),
                Some(sel) => match graph::from_program_selected(&p, sel) {
                    Some(g) => g,
                    None => {
                        let steps: Vec<String> = p.ordered().enumerate().map(|(i, (_, s))| format!("{} `{} {}{}`", i + 1, s.template, if s.inserted { "*" } else { "" }, s.number)).collect();
                        eprintln!("error: no step of the plan is `{sel}`; `--skill` takes a step number, a skill (`Insert 1`) or a template name; the plan has steps {}", steps.join(", "));
                        return ExitCode::from(EXIT_USAGE);
                    }
                },
            },
            Err(code) => return code,
        }
    } else {
        match skill_graph(args) {
            Ok(g) => g,
            Err(code) => return code,
        }
    };
    let text = match args.format {
        GraphFormat::Dot => graph::dot::render(&g),
        GraphFormat::Svg => graph::svg::render(&g, "g"),
    };
    match super::write_output(args.output.as_deref(), text.trim_end()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(code) => code,
    }
}
