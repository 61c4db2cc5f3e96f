//! `skillc emit-rapid PLAN`: link the plan and write the program as ABB RAPID: the motion
//! module to stdout or `-o FILE` (or `-o DIR/` with the background module beside it),
//! `--background FILE`, and `--map FILE` (JSON source map). Every output is written to a
//! temporary file in its directory first and renamed only when all of them are ready, so
//! an error leaves nothing behind.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;

use skillc::cell::{self, Cell};
use skillc::rapid::adapt::{self, ArmSetup, Setup};
use skillc::rapid::{self, AnalogForce, ArmTorqueModel, ForceSource, Gripper, Options, Target};

use super::LibraryArgs;

/// The controller software to emit for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum TargetArg {
    /// Plain RobotWare with Multitasking: SearchL on flags of a background force task.
    #[default]
    Robotware,
    /// The Force Control option (FCAct, FCRefForce, FCCondForce, FCCondWaitWhile).
    ForceControl,
}

/// Gripper instructions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum GripperArg {
    /// YuMi SmartGripper: g_GripOut / g_GripIn.
    #[default]
    Smart,
    /// SetDO on `--grip-open` / `--grip-close`, then wait `--grip-time`.
    Signals,
}

/// Arguments of `skillc emit-rapid`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The assembly plan (assembly-tree XML).
    #[arg(value_name = "PLAN")]
    pub plan: PathBuf,
    /// The cell and skill preferences.
    #[command(flatten)]
    pub link: super::LinkArgs,
    /// Controller software.
    #[arg(long, value_enum, default_value_t = TargetArg::Robotware)]
    pub target: TargetArg,
    /// Write the motion module here; a directory (existing, or ending in `/`) gets
    /// `MODULE.mod` and the background module beside it.
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Write the background force module here (robotware target).
    #[arg(long, value_name = "FILE")]
    pub background: Option<PathBuf>,
    /// Write the JSON source map (module line ranges to task, action, skill, state) here.
    #[arg(long, value_name = "FILE")]
    pub map: Option<PathBuf>,
    /// Spaces per indentation level.
    #[arg(long, default_value_t = 2, value_parser = parse_indent)]
    pub indent: u8,
    /// RAPID task of a mechanical unit, `ROB_L=T_ROB_L` (repeatable; default `T_<unit>`).
    #[arg(long = "task", value_name = "UNIT=TASK")]
    pub tasks: Vec<String>,
    /// Arm angle (deg) of a 7-axis arm's robtargets, `ROB_L=-135` (repeatable); wins over
    /// the cell's `armAngle`.
    #[arg(long = "arm-angle", value_name = "UNIT=DEG")]
    pub arm_angles: Vec<String>,
    /// Gripper instructions.
    #[arg(long, value_enum, default_value_t = GripperArg::Smart)]
    pub gripper: GripperArg,
    /// Output that opens the gripper (`--gripper signals`).
    #[arg(long, value_name = "SIGNAL", default_value = "doGripOpen")]
    pub grip_open: String,
    /// Output that closes the gripper (`--gripper signals`).
    #[arg(long, value_name = "SIGNAL", default_value = "doGripClose")]
    pub grip_close: String,
    /// Seconds the jaws take (`--gripper signals`).
    #[arg(long, value_name = "SECONDS", default_value_t = 0.5)]
    pub grip_time: f64,
    /// Torque-estimation weights per arm (JSON list: arm, joints, weights), for cells that
    /// estimate forces from motor torques.
    #[arg(long, value_name = "FILE")]
    pub force_weights: Option<PathBuf>,
    /// Analog F/T inputs per arm (JSON list: arm, signals, scale), for cells with a sensor.
    #[arg(long, value_name = "FILE")]
    pub force_inputs: Option<PathBuf>,
    /// Name of the motion module.
    #[arg(long, default_value = "SkillcMain")]
    pub module: String,
    /// Program memory of the controller in bytes: a larger motion module is a warning
    /// (default: `rapid::PROGRAM_MEMORY`, 16 MiB, an assumption: see docs/rapid.md; 0: no check).
    #[arg(long, value_name = "BYTES", default_value_t = rapid::PROGRAM_MEMORY)]
    pub program_memory: usize,
    /// Library options.
    #[command(flatten)]
    pub lib: LibraryArgs,
}

fn parse_indent(s: &str) -> Result<u8, String> {
    match s {
        "2" => Ok(2),
        "4" => Ok(4),
        _ => Err("the indentation is 2 or 4 spaces".into()),
    }
}

fn usage(msg: String) -> ExitCode {
    errln!("error: {msg}");
    ExitCode::from(super::EXIT_USAGE)
}

fn pairs(items: &[String], what: &str) -> Result<Vec<(String, String)>, ExitCode> {
    items
        .iter()
        .map(|s| s.split_once('=').map(|(a, b)| (a.trim().to_string(), b.trim().to_string())).ok_or_else(|| usage(format!("{what} `{s}`: expected UNIT=VALUE"))))
        .collect()
}

fn json_file<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T, ExitCode> {
    let text = super::read_text(path)?;
    serde_json::from_str(&text).map_err(|e| usage(format!("`{}`: {e}", path.display())))
}

/// The emitter options from the arguments and the cell.
fn options(args: &Args, cell: &Cell) -> Result<Options, ExitCode> {
    let target = match args.target {
        TargetArg::Robotware => Target::Robotware,
        TargetArg::ForceControl => Target::ForceControl,
    };
    let gripper = match args.gripper {
        GripperArg::Smart => Gripper::SmartGripper,
        GripperArg::Signals => Gripper::Signals { open: args.grip_open.clone(), close: args.grip_close.clone(), seconds: args.grip_time },
    };
    let force = if let Some(p) = &args.force_inputs {
        ForceSource::Analog(json_file::<Vec<AnalogForce>>(p)?)
    } else if let Some(p) = &args.force_weights {
        ForceSource::Estimated(json_file::<Vec<ArmTorqueModel>>(p)?)
    } else {
        // Neither option: no force source the module can read. The emitter names the
        // first state of every arm that compares a force (skill, state, action) and the
        // help names both options. Weights of the built-in arm model are never a silent
        // default (`rapid::weights::arm_model_weights` computes them for callers that ask).
        match cell.force_source {
            cell::ForceSource::None => ForceSource::None,
            cell::ForceSource::Estimated => ForceSource::Unavailable(
                "the cell estimates forces from motor torques and neither --force-weights nor --force-inputs was given".into(),
            ),
            cell::ForceSource::FtSensor => {
                ForceSource::Unavailable("the cell's F/T sensor inputs were not given (--force-inputs)".into())
            }
        }
    };
    Ok(Options { target, indent: if args.indent == 4 { 4 } else { 2 }, gripper, force, module: args.module.clone(), program_memory: args.program_memory, ..Options::default() })
}

fn setup(args: &Args) -> Result<Setup, ExitCode> {
    let mut s = Setup::default();
    for (unit, task) in pairs(&args.tasks, "--task")? {
        s.arms.push(ArmSetup { mec_unit: unit, task, arm_angle: None });
    }
    for (unit, deg) in pairs(&args.arm_angles, "--arm-angle")? {
        let v: f64 = deg.parse().map_err(|_| usage(format!("--arm-angle {unit}={deg}: not a number")))?;
        match s.arms.iter_mut().find(|a| a.mec_unit == unit) {
            Some(a) => a.arm_angle = Some(v),
            None => s.arms.push(ArmSetup { task: format!("T_{unit}"), mec_unit: unit, arm_angle: Some(v) }),
        }
    }
    Ok(s)
}

/// Where each output goes.
struct Paths {
    main: Option<PathBuf>,
    background: Option<PathBuf>,
    map: Option<PathBuf>,
}

fn paths(args: &Args, main_name: &str, bg_name: &str) -> Paths {
    let dir = args.output.as_ref().filter(|p| p.is_dir() || p.as_os_str().to_string_lossy().ends_with('/'));
    match dir {
        Some(d) => Paths {
            main: Some(d.join(format!("{main_name}.mod"))),
            background: args.background.clone().or_else(|| Some(d.join(format!("{bg_name}.mod")))),
            map: args.map.clone(),
        },
        None => Paths { main: args.output.clone(), background: args.background.clone(), map: args.map.clone() },
    }
}

/// Writes every (path, text) to a temporary file beside it; the caller renames them all
/// once every output is ready.
fn write_temps<'p>(files: &'p [(PathBuf, String)], temps: &mut Vec<(tempfile::NamedTempFile, &'p Path)>) -> Result<(), ExitCode> {
    use std::io::Write as _;
    for (path, text) in files {
        let t = temp_in_dir(path).and_then(|mut f| f.write_all(text.as_bytes()).map(|_| f).map_err(|e| usage(format!("cannot write `{}`: {e}", path.display()))));
        temps.push((t?, path));
    }
    Ok(())
}

/// A temporary file beside `path`, its directory created if missing.
fn temp_in_dir(path: &Path) -> Result<tempfile::NamedTempFile, ExitCode> {
    let dir = path.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if let Err(e) = std::fs::create_dir_all(dir) {
        return Err(usage(format!("cannot create `{}`: {e}", dir.display())));
    }
    skillc::output::temp_for(path).map_err(|e| usage(format!("cannot write `{}`: {e}", path.display())))
}

/// Runs the command.
pub fn run(args: &Args) -> ExitCode {
    use std::io::Write as _;
    let format = args.lib.format;
    let super::LinkedPlan { cell, source, program } = match super::link_plan(&args.plan, &args.link, &args.lib) {
        Ok(l) => l,
        Err(code) => return code,
    };
    // The plan's text stays for diagnostics; its tree and the linked program are not
    // needed once the emitter's model is built.
    let super::PlanSource { file, text, plan } = source;
    drop(plan);
    let (opts, setup) = match (options(args, &cell), setup(args)) {
        (Ok(o), Ok(s)) => (o, s),
        (Err(c), _) | (_, Err(c)) => return c,
    };
    let model = adapt::into_model(program, &cell, &setup);
    let p = paths(args, &opts.module, &opts.background_module);
    // The motion module is written straight into its destination (a temporary file beside
    // it, or stdout) as the emitter assembles it; emission errors are found before the
    // first byte, and a failure leaves no file behind.
    let mut main_temp = None;
    let result = match &p.main {
        Some(path) => match temp_in_dir(path) {
            Ok(t) => {
                let mut w = std::io::BufWriter::with_capacity(1 << 20, t);
                let r = rapid::emit_to(&model, &opts, &mut w);
                let r = r.and_then(|s| w.flush().map(|_| s).map_err(rapid::EmitToError::Io));
                if let Ok(t) = w.into_inner() {
                    main_temp = Some((t, path.as_path()));
                }
                r
            }
            Err(code) => return code,
        },
        None => {
            let mut w = std::io::BufWriter::with_capacity(1 << 20, super::StdoutStream);
            rapid::emit_to(&model, &opts, &mut w).and_then(|s| w.flush().map(|_| s).map_err(rapid::EmitToError::Io))
        }
    };
    // The process ends soon: the emitter's model is not freed piece by piece (for a large
    // plan that is a tenth of the command's time).
    std::mem::forget(model);
    let out = match result {
        Ok(o) => o,
        Err(rapid::EmitToError::Rapid(errs)) => {
            super::report_errors(&errs, &file, &text, format);
            return ExitCode::from(1);
        }
        // A closed stdout ends the command quietly, as everywhere else.
        Err(rapid::EmitToError::Io(e)) if p.main.is_none() && e.kind() == std::io::ErrorKind::BrokenPipe => return ExitCode::SUCCESS,
        Err(rapid::EmitToError::Io(e)) => {
            let what = p.main.as_ref().map_or("stdout".to_string(), |m| format!("`{}`", m.display()));
            return usage(format!("cannot write {what}: {e}"));
        }
    };
    let mut files = Vec::new();
    if let (Some(path), Some(b)) = (&p.background, &out.background) {
        files.push((path.clone(), b.text.clone()));
    }
    if let Some(path) = &p.map {
        match serde_json::to_string_pretty(&out.map) {
            Ok(s) => files.push((path.clone(), s + "\n")),
            Err(e) => return usage(format!("cannot serialize the source map: {e}")),
        }
    }
    let mut temps: Vec<(tempfile::NamedTempFile, &Path)> = main_temp.into_iter().collect();
    if let Err(code) = write_temps(&files, &mut temps) {
        return code;
    }
    for (f, path) in temps {
        if let Err(e) = f.persist(path) {
            return usage(format!("cannot write `{}`: {}", path.display(), e.error));
        }
    }
    if !out.warnings.is_empty() {
        super::report_errors(&out.warnings, &file, &text, format);
    }
    if out.background.is_some() && p.background.is_none() {
        errln!("note: the program needs the background force module; write it with --background FILE or -o DIR/");
    }
    let _ = std::io::stdout().flush();
    ExitCode::SUCCESS
}
