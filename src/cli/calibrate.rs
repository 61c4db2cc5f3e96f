//! `skillc calibrate`: thesis 10.4 steps 2 and 4 from two joint logs: friction from a
//! free-motion run, then R_e/R_F from a run with a known mass at the TCP. `--cell FILE
//! --unit ARM` stores the result as that arm's calibration in a cell file (docs/cell.md),
//! which `skillc run --cell FILE` then estimates forces with.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::ValueEnum;

use skillc::cell::{ArmCalibration, Cell};
use skillc::diagnostic;
use skillc::estimate::{calibrate, identify, load_wrench, Calibration, CalibrationOptions, IdentificationOptions, KnownLoadRun, RfStructure};
use skillc::span::Span;

use super::estimate::{load_arm, read_log_file, render_all};

/// How `R_F` is parametrized.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Structure {
    /// One variance for the forces, one for the torques (default).
    Isotropic,
    /// Six independent entries (eq. 10.16 as written).
    Diagonal,
}

/// Arguments of `skillc calibrate`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Joint log of a run without external load (CSV).
    #[arg(long, value_name = "CSV")]
    pub free: PathBuf,
    /// Joint log of a contact-free run with the calibration mass at the TCP (CSV).
    #[arg(long, value_name = "CSV")]
    pub load: PathBuf,
    /// The calibration mass (kg).
    #[arg(long, value_name = "KG")]
    pub mass: f64,
    /// Arm model (JSON, as cells/panda_arm.json); the built-in Panda by default.
    #[arg(long, value_name = "JSON")]
    pub arm: Option<PathBuf>,
    /// Parametrization of R_F.
    #[arg(long, value_enum, default_value_t = Structure::Isotropic)]
    pub structure: Structure,
    /// Fit torques too (M = I, eq. 10.16) instead of forces only (M of remark B.3).
    #[arg(long)]
    pub all_components: bool,
    /// Calibrate a constant R_e (the thesis form) instead of the speed-dependent
    /// R_e(dq) that trusts a joint's torque less near its standstill.
    #[arg(long)]
    pub constant_r_e: bool,
    /// Write the calibration (JSON) here, atomically; stdout by default (unless --cell).
    #[arg(short, long, value_name = "PATH")]
    pub output: Option<PathBuf>,
    /// Store the calibration in this cell file, on the arm `--unit`: the file is read (the
    /// built-in cell when it does not exist yet) and rewritten atomically.
    #[arg(long, value_name = "CELL.json")]
    pub cell: Option<PathBuf>,
    /// With --cell: the arm (mechanical unit) the logs were recorded on; needed when the
    /// cell has more than one arm.
    #[arg(long, value_name = "UNIT", requires = "cell")]
    pub unit: Option<String>,
}

/// Runs the command.
pub fn run(args: &Args) -> ExitCode {
    match calibrate_cmd(args) {
        Ok(code) | Err(code) => code,
    }
}

fn calibrate_cmd(args: &Args) -> Result<ExitCode, ExitCode> {
    if !(args.mass.is_finite() && args.mass > 0.0) {
        errln!("error: --mass must be a positive number of kg, got {}", args.mass);
        return Err(ExitCode::from(super::EXIT_USAGE));
    }
    // Read the cell first: a bad cell or unit should fail before the calibration runs.
    let cell = match &args.cell {
        Some(path) => Some(read_cell(path, args.unit.as_deref())?),
        None => None,
    };
    // The arm model: `--arm`, else the cell arm's own (its URDF), else the Panda.
    let arm = match (&args.arm, &cell) {
        (None, Some((c, unit))) => c.arm(unit).map_or_else(skillc::kinematics::ArmModel::panda, skillc::cell::Arm::joint_model),
        _ => load_arm(args.arm.as_deref())?,
    };
    let (free_text, free) = read_log_file(&args.free)?;
    let (load_text, load) = read_log_file(&args.load)?;
    let whole = |t: &str| Span::new(0, t.find('\n').unwrap_or(t.len()));
    let friction = identify(&free.samples, &IdentificationOptions::default(), whole(&free_text))
        .map_err(|e| render_all(&e, &args.free, &free_text))?;
    let opts = CalibrationOptions {
        structure: match args.structure {
            Structure::Isotropic => RfStructure::Isotropic,
            Structure::Diagonal => RfStructure::Diagonal,
        },
        m: if args.all_components { [1.0; 6] } else { CalibrationOptions::default().m },
        speed: if args.constant_r_e { None } else { CalibrationOptions::default().speed },
        ..CalibrationOptions::default()
    };
    let wrench = load_wrench(&arm, args.mass);
    let fit = calibrate(&arm, &friction, &[KnownLoadRun { samples: &load.samples, wrench }], &opts)
        .map_err(|e| render_all(&e, &args.load, &load_text))?;
    errln!(
        "calibrated on {} samples ({} singular skipped): RMS force error {:.3} N -> {:.3} N in {} iterations",
        fit.samples, fit.skipped_singular, fit.rms_initial, fit.rms_final, fit.iterations
    );
    match (&fit.constant, &fit.speed) {
        (Some(c), Some(_)) => errln!("speed-dependent R_e kept: {:.3} N with a constant R_e", c.rms_final),
        (Some(_), None) => errln!("constant R_e kept: a speed-dependent R_e did not lower the error"),
        _ => {}
    }
    let cal = Calibration { arm: arm.name.clone(), friction, weights: fit.weights, speed: fit.speed, fit: Some(fit) };
    let json = serde_json::to_string_pretty(&cal).map_err(|e| {
        errln!("error: cannot serialize the calibration: {e}");
        ExitCode::from(super::EXIT_USAGE)
    })?;
    if let (Some(path), Some((mut cell, unit))) = (&args.cell, cell) {
        if let Some(a) = cell.arms.iter_mut().find(|a| a.mec_unit == unit) {
            a.calibration = Some(ArmCalibration::from_calibration(&cal, args.mass));
        }
        let text = serde_json::to_string_pretty(&cell).map_err(|e| {
            errln!("error: cannot serialize the cell: {e}");
            ExitCode::from(super::EXIT_USAGE)
        })?;
        super::write_output(Some(path), &text)?;
        errln!("calibration of {unit} written to `{}`", path.display());
        if args.output.is_none() {
            return Ok(ExitCode::SUCCESS);
        }
    }
    super::write_output(args.output.as_deref().map(Path::new), &json)?;
    Ok(ExitCode::SUCCESS)
}

/// The cell to store the calibration in (the built-in one when `path` does not exist) and
/// the arm it is for.
fn read_cell(path: &Path, unit: Option<&str>) -> Result<(Cell, String), ExitCode> {
    let cell = if path.exists() {
        let text = std::fs::read_to_string(path).map_err(|e| {
            errln!("error: cannot read `{}`: {e}", path.display());
            ExitCode::from(super::EXIT_USAGE)
        })?;
        let mut cell = Cell::from_json(&text).map_err(|errs| {
            for e in &errs {
                err!("{}", diagnostic::render(e, &path.display().to_string(), &text));
            }
            ExitCode::from(1)
        })?;
        super::read_arm_models(&mut cell, path, &text, super::Format::default())?;
        cell
    } else {
        Cell::default_dual_arm()
    };
    let names: Vec<&str> = cell.arms.iter().map(|a| a.mec_unit.as_str()).collect();
    let unit = match (unit, names.as_slice()) {
        (Some(u), _) if names.contains(&u) => u.to_string(),
        (None, [only]) => (*only).to_string(),
        (Some(u), _) => {
            errln!("error: the cell has no arm `{u}` (arms: {})", names.join(", "));
            return Err(ExitCode::from(super::EXIT_USAGE));
        }
        (None, _) => {
            errln!("error: the cell has {} arms ({}): say which one the logs are from with --unit", names.len(), names.join(", "));
            return Err(ExitCode::from(super::EXIT_USAGE));
        }
    };
    if cell.arm(&unit).is_some_and(|a| a.dof as usize != skillc::kinematics::DOF) {
        errln!("error: arm `{unit}` has {} degrees of freedom; the estimator models 7-DOF arms", cell.arm(&unit).map_or(0, |a| a.dof));
        return Err(ExitCode::from(1));
    }
    Ok((cell, unit))
}
