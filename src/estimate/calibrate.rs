//! Calibration of the diagonal weighting matrices `R_e`, `R_F` from runs with a known
//! load at the TCP (eq. 10.15-10.16, with the force-only weighting `M` of remark B.3),
//! by L-BFGS from the `argmin` crate on an analytic gradient.
//!
//! Positive semi-definiteness is kept by the parametrization `R = R0 exp(theta)`.
//! Scaling `R_e` and `R_F` together does not change eq. 10.9, so the cost is flat along
//! that direction; the scale is fixed by holding the `R_F` entry of the most loaded
//! (weighted) component at its initial value. A small ridge on `theta` keeps entries
//! that the data does not determine near their initial values instead of drifting.
//!
//! A calibration mass only ever loads the TCP vertically (eq. 10.15). With a free
//! diagonal `R_F` the fit then learns "lateral forces are zero" and drives `R_F,x`,
//! `R_F,y` to zero, so the calibrated estimator no longer sees lateral contacts. The
//! default [`RfStructure::Isotropic`] therefore shares one variance between the three
//! forces and one between the three torques (a prior that does not prefer a contact
//! direction in the base frame); [`RfStructure::Diagonal`] is the literal eq. 10.16.
//!
//! The speed-dependent `R_e(dq) = R_e + b w(dq / v)` ([`SpeedWeights`]) is fitted by
//! the same cost on the same run, after the constant fit and starting from it: `b` and
//! `v` are log-parameters too (so `b >= 0`, `v > 0`), and the per-row `R_e` only adds
//! the chain rule through `w`. It is kept only if it lowers the calibration cost, so
//! the default calibration is never worse on its own data than the thesis form.

use std::cell::RefCell;
use std::rc::Rc;

use argmin::core::{CostFunction, Executor, Gradient, State};
use argmin::solver::linesearch::MoreThuenteLineSearch;
use argmin::solver::quasinewton::LBFGS;
use nalgebra::{Cholesky, SMatrix, Vector6};
use serde::{Deserialize, Serialize};

use super::estimator::{manipulability, SpeedProfile, SpeedWeights, DEFAULT_MIN_MANIPULABILITY};
use super::{EstimateError, FrictionModel, JointSample, Weights};
use crate::kinematics::{ArmModel, Jacobian, JointVector, Wrench, DOF};
use crate::span::Span;

/// The wrench of a calibration mass at the TCP of `arm` (eq. 10.15: `[0, 0, -m g, 0, 0,
/// 0]` for an arm whose DH frame 0 is upright), in DH frame 0 coordinates, where the
/// estimator's wrenches are.
pub fn load_wrench(arm: &ArmModel, mass_kg: f64) -> Wrench {
    let f = arm.gravity() * mass_kg;
    Wrench::new(f.x, f.y, f.z, 0.0, 0.0, 0.0)
}

/// A contact-free run with a known constant wrench at the TCP.
#[derive(Debug, Clone, Copy)]
pub struct KnownLoadRun<'a> {
    /// The run's samples.
    pub samples: &'a [JointSample],
    /// The defined wrench (eq. 10.15: `[0, 0, -m g, 0, 0, 0]`).
    pub wrench: Wrench,
}

/// Which diagonal entries of `R_F` the calibration fits independently.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum RfStructure {
    /// Six independent entries (eq. 10.16 as written).
    Diagonal,
    /// One entry shared by `Fx, Fy, Fz`, one by `Tx, Ty, Tz`.
    Isotropic,
}

impl RfStructure {
    /// Group of each `R_F` component, and the number of groups.
    fn groups(self) -> ([usize; 6], usize) {
        match self {
            RfStructure::Diagonal => ([0, 1, 2, 3, 4, 5], 6),
            RfStructure::Isotropic => ([0, 0, 0, 1, 1, 1], 2),
        }
    }
}

/// Settings of the calibration.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CalibrationOptions {
    /// Diagonal of the weighting `M` of eq. B.4; the default `diag(1,1,1,0,0,0)` fits
    /// forces only. `[1; 6]` is the original eq. 10.16.
    pub m: [f64; 6],
    /// Starting weights; also the values the ridge pulls undetermined entries to.
    pub initial: Weights,
    /// Which `R_F` entries are fitted independently.
    pub structure: RfStructure,
    /// Ridge on the log-parameters, relative to the initial cost.
    pub ridge: f64,
    /// L-BFGS iteration budget.
    pub max_iterations: u64,
    /// Samples below this manipulability are left out.
    pub min_manipulability: f64,
    /// Fit `R_e` too. When false, `R_e` stays at `initial.r_e` (e.g. the residual
    /// variances of a free-motion run, [`free_motion_r_e`]), which fixes the scale, and
    /// every `R_F` group is fitted.
    #[serde(default = "yes")]
    pub fit_r_e: bool,
    /// L-BFGS starts: the first from `initial`, each further one with `R_e` 10x smaller;
    /// the fit with the lowest cost is kept.
    #[serde(default = "two")]
    pub starts: u32,
    /// Fit a speed-dependent `R_e(dq)` too ([`SpeedWeights`]), starting from the best
    /// constant fit; kept only if it lowers the calibration cost. `None` is the thesis
    /// form (constant `R_e`).
    #[serde(default)]
    pub speed: Option<SpeedFit>,
}

/// How the speed term of `R_e` is fitted.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SpeedFit {
    /// Shape of the fall-off with speed.
    pub profile: SpeedProfile,
    /// One speed scale for all joints (else one per joint).
    pub shared_speed: bool,
    /// Starting speed scale (rad/s).
    pub speed: f64,
    /// Starting `b` as a multiple of the constant fit's `R_e`. (On the simulated arm
    /// starts at 1 and 10 reach the same optimum, 0.1 the same or a slightly worse one,
    /// so there is one start.)
    pub b_ratio: f64,
}

impl Default for SpeedFit {
    fn default() -> Self {
        SpeedFit { profile: SpeedProfile::Lorentzian, shared_speed: true, speed: 0.05, b_ratio: 1.0 }
    }
}

/// The constant-`R_e` fit, kept beside a speed-dependent one for comparison.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ConstantFit {
    /// The calibrated constant `R_e`, `R_F` diagonals.
    pub weights: Weights,
    /// RMS of the `M`-weighted wrench error on the calibration data.
    pub rms_final: f64,
}

fn two() -> u32 {
    2
}

fn yes() -> bool {
    true
}

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            m: [1.0, 1.0, 1.0, 0.0, 0.0, 0.0],
            initial: Weights { r_e: [0.01; DOF], r_f: [1.0; 6] },
            structure: RfStructure::Isotropic,
            ridge: 1e-5,
            max_iterations: 200,
            min_manipulability: DEFAULT_MIN_MANIPULABILITY,
            fit_r_e: true,
            starts: 2,
            speed: Some(SpeedFit::default()),
        }
    }
}

/// The calibrated weights and how the fit went.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CalibrationResult {
    /// The calibrated `R_e`, `R_F` diagonals (with a speed term: `R_e` in sliding).
    pub weights: Weights,
    /// The calibrated speed term of `R_e`, when it was fitted and lowered the cost.
    #[serde(default)]
    pub speed: Option<SpeedWeights>,
    /// The best constant-`R_e` fit, when a speed term was tried.
    #[serde(default)]
    pub constant: Option<ConstantFit>,
    /// RMS of the `M`-weighted wrench error at the initial weights.
    pub rms_initial: f64,
    /// RMS of the `M`-weighted wrench error at the calibrated weights.
    pub rms_final: f64,
    /// L-BFGS iterations used, over all starts.
    pub iterations: u64,
    /// Samples used.
    pub samples: usize,
    /// Samples left out as (near) singular.
    pub skipped_singular: usize,
    /// Index (0-5) of an `R_F` entry held fixed (with its group) to fix the scale.
    pub fixed_component: usize,
}

/// One precomputed calibration sample: Jacobian and residual torque (eq. 10.16c), and
/// the joint speeds for a speed-dependent `R_e`.
pub(super) struct Row {
    j: Jacobian,
    tau: JointVector,
    f: Wrench,
    dq: JointVector,
}

/// Where the fit of the speed term of `R_e` starts, and how it is parametrized.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SpeedStart {
    /// Starting `b` (strictly positive: fitted as `b0 exp(theta)`).
    pub b: JointVector,
    /// Starting speed scales.
    pub speed: JointVector,
    /// Shape of the fall-off.
    pub profile: SpeedProfile,
    /// One speed scale for all joints instead of one per joint.
    pub shared_speed: bool,
}

pub(super) struct Problem {
    rows: Rc<Vec<Row>>,
    m: Vector6<f64>,
    r_e0: JointVector,
    r_f0: Vector6<f64>,
    /// `R_F` component -> group; the fixed group has no parameter.
    group: [usize; 6],
    groups: usize,
    /// The `R_F` group held fixed (`usize::MAX` when `R_e` is not fitted).
    fixed: usize,
    /// Parameters of `R_e`: `DOF`, or 0 when `R_e` is held.
    e_params: usize,
    /// The speed term's start, when it is fitted: `DOF` parameters for `b`, then one
    /// or `DOF` for the speed scales, after those of `R_e` and `R_F`.
    speed: Option<SpeedStart>,
    ridge: f64,
    scale: f64,
    cache: RefCell<Option<(Vec<f64>, f64, Vec<f64>)>>,
}

impl Row {
    #[cfg(test)]
    pub(super) fn new(j: Jacobian, tau: JointVector, f: Wrench) -> Row {
        Row { j, tau, f, dq: JointVector::zeros() }
    }

    /// A row at joint speeds `dq`.
    pub(super) fn at(j: Jacobian, tau: JointVector, f: Wrench, dq: JointVector) -> Row {
        Row { j, tau, f, dq }
    }
}

impl Problem {
    /// `fixed: Some(k)` holds the group of `R_F` component k at its initial value (the
    /// scale is fixed there, since scaling R_e and R_F together changes nothing); `None`
    /// holds `R_e` at its initial value and fits every `R_F` group.
    pub(super) fn with_r_e(rows: Vec<Row>, m: [f64; 6], initial: &Weights, structure: RfStructure, fixed: Option<usize>, ridge: f64) -> Problem {
        let (group, groups) = structure.groups();
        Problem {
            rows: Rc::new(rows),
            m: Vector6::from(m),
            r_e0: JointVector::from(initial.r_e),
            r_f0: Vector6::from(initial.r_f),
            group,
            groups,
            fixed: fixed.map_or(usize::MAX, |f| group[f.min(5)]),
            e_params: if fixed.is_some() { DOF } else { 0 },
            speed: None,
            ridge,
            scale: 1.0,
            cache: RefCell::new(None),
        }
    }

    /// The same problem with the speed term of `R_e` fitted too, from `start`.
    #[cfg(test)]
    pub(super) fn with_speed(mut self, start: SpeedStart) -> Problem {
        self.speed = Some(start);
        self
    }

    /// Index of the first speed-term parameter.
    fn speed_offset(&self) -> usize {
        self.e_params + self.groups - usize::from(self.fixed < self.groups)
    }

    /// Parameter index of joint `i`'s speed scale, given a speed term.
    fn speed_scale_index(&self, shared: bool, i: usize) -> usize {
        self.speed_offset() + DOF + if shared { 0 } else { i }
    }

    /// The speed term at `theta` (`b`, speed scales), when it is fitted.
    pub(super) fn speed_weights(&self, theta: &[f64]) -> Option<(JointVector, JointVector, SpeedProfile)> {
        let s = self.speed?;
        let at = |k: usize| theta.get(k).copied().unwrap_or(0.0).exp();
        let o = self.speed_offset();
        let b = JointVector::from_fn(|i, _| s.b[i] * at(o + i));
        let v = JointVector::from_fn(|i, _| s.speed[i] * at(self.speed_scale_index(s.shared_speed, i)));
        Some((b, v, s.profile))
    }

    pub(super) fn weights(&self, theta: &[f64]) -> (JointVector, Vector6<f64>) {
        let r_e = JointVector::from_fn(|i, _| match i < self.e_params {
            true => self.r_e0[i] * theta.get(i).copied().unwrap_or(0.0).exp(),
            false => self.r_e0[i],
        });
        let r_f = Vector6::from_fn(|j, _| match self.f_index(j) {
            Some(k) => self.r_f0[j] * theta.get(k).copied().unwrap_or(0.0).exp(),
            None => self.r_f0[j],
        });
        (r_e, r_f)
    }

    /// Number of parameters.
    pub(super) fn dimension(&self) -> usize {
        self.speed_offset() + self.speed.map_or(0, |s| DOF + if s.shared_speed { 1 } else { DOF })
    }

    /// Parameter index of `R_F[j]`, `None` for the fixed group.
    fn f_index(&self, j: usize) -> Option<usize> {
        let g = self.group[j];
        match g.cmp(&self.fixed) {
            std::cmp::Ordering::Less => Some(self.e_params + g),
            std::cmp::Ordering::Equal => None,
            std::cmp::Ordering::Greater => Some(self.e_params + g - 1),
        }
    }

    /// Mean weighted squared error and its gradient in `(R_e, R_F)`; `None` if some
    /// sample's 7x7 matrix is not definite. Constant `R_e`.
    #[cfg(test)]
    pub(super) fn data_cost(&self, r_e: &JointVector, r_f: &Vector6<f64>) -> Option<(f64, JointVector, Vector6<f64>)> {
        self.data_cost_at(r_e, r_f, None).map(|c| (c.cost, c.g_e, c.g_f))
    }

    /// Mean weighted squared error and its gradient, with `R_e(dq) = r_e + b w(dq / v)`
    /// per row when `speed = (b, v, profile)` is given. The gradient in `v` is taken in
    /// `ln v`.
    pub(super) fn data_cost_at(&self, r_e: &JointVector, r_f: &Vector6<f64>, speed: Option<(JointVector, JointVector, SpeedProfile)>) -> Option<Cost> {
        let n = self.rows.len() as f64;
        let mut cost = 0.0;
        let mut g_e = JointVector::zeros();
        let mut g_f = Vector6::zeros();
        let mut g_b = JointVector::zeros();
        let mut g_v = JointVector::zeros();
        for row in self.rows.iter() {
            let rfj = SMatrix::<f64, 6, DOF>::from_fn(|r, c| r_f[r] * row.j[(r, c)]);
            let mut a = row.j.transpose() * rfj;
            // w and dw/d ln v per joint, when R_e depends on the speed.
            let mut w = JointVector::zeros();
            let mut dw = JointVector::zeros();
            if let Some((b, v, profile)) = &speed {
                for i in 0..DOF {
                    let x = row.dq[i] / v[i];
                    (w[i], dw[i]) = profile.eval(x * x);
                    a[(i, i)] += b[i] * w[i];
                }
            }
            for i in 0..DOF {
                a[(i, i)] += r_e[i];
            }
            let chol = Cholesky::new(a)?;
            let y = chol.solve(&row.tau);
            let u = row.j * y;
            let f_hat = r_f.component_mul(&u);
            let r = f_hat - row.f;
            let mr = self.m.component_mul(&r);
            cost += r.dot(&mr);
            // dL/df_hat = 2 M r; z = A^-1 J^T R_F g (A symmetric).
            let g = 2.0 * mr;
            let z = chol.solve(&(row.j.transpose() * r_f.component_mul(&g)));
            let jz = row.j * z;
            g_f += u.component_mul(&(g - jz));
            let ge = z.component_mul(&y);
            g_e -= ge;
            if let Some((b, _, _)) = &speed {
                g_b -= ge.component_mul(&w);
                g_v -= ge.component_mul(&dw).component_mul(b);
            }
        }
        Some(Cost { cost: cost / n, g_e: g_e / n, g_f: g_f / n, g_b: g_b / n, g_v: g_v / n })
    }

    pub(super) fn evaluate(&self, theta: &[f64]) -> (f64, Vec<f64>) {
        if let Some((p, c, g)) = self.cache.borrow().as_ref() {
            if p.as_slice() == theta {
                return (*c, g.clone());
            }
        }
        let (r_e, r_f) = self.weights(theta);
        let speed = self.speed_weights(theta);
        let (cost, grad) = match self.data_cost_at(&r_e, &r_f, speed) {
            Some(Cost { cost: c, g_e, g_f, g_b, g_v }) => {
                let mut grad = vec![0.0; theta.len()];
                for i in 0..self.e_params {
                    grad[i] = g_e[i] * r_e[i] / self.scale;
                }
                for j in 0..6 {
                    if let Some(k) = self.f_index(j) {
                        grad[k] += g_f[j] * r_f[j] / self.scale;
                    }
                }
                if let (Some(s), Some((b, _, _))) = (self.speed, speed) {
                    let o = self.speed_offset();
                    for i in 0..DOF {
                        if let Some(g) = grad.get_mut(o + i) {
                            *g += g_b[i] * b[i] / self.scale;
                        }
                        if let Some(g) = grad.get_mut(self.speed_scale_index(s.shared_speed, i)) {
                            *g += g_v[i] / self.scale;
                        }
                    }
                }
                let mut cost = c / self.scale;
                for (g, t) in grad.iter_mut().zip(theta) {
                    cost += self.ridge * t * t;
                    *g += 2.0 * self.ridge * t;
                }
                (cost, grad)
            }
            // Outside the definite region: a wall the line search backs off from.
            None => (f64::INFINITY, vec![0.0; theta.len()]),
        };
        *self.cache.borrow_mut() = Some((theta.to_vec(), cost, grad.clone()));
        (cost, grad)
    }
}

/// The calibration cost of one parameter set and its gradient in the weights.
pub(super) struct Cost {
    pub cost: f64,
    pub g_e: JointVector,
    pub g_f: Vector6<f64>,
    /// Gradient in the speed term's `b`.
    pub g_b: JointVector,
    /// Gradient in the speed scales' logarithms, per joint.
    pub g_v: JointVector,
}

impl CostFunction for Problem {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, p: &Self::Param) -> Result<f64, argmin::core::Error> {
        Ok(self.evaluate(p).0)
    }
}

impl Gradient for Problem {
    type Param = Vec<f64>;
    type Gradient = Vec<f64>;
    fn gradient(&self, p: &Self::Param) -> Result<Vec<f64>, argmin::core::Error> {
        Ok(self.evaluate(p).1)
    }
}

/// Per-joint variance of the residual torque `tau_bar` (eq. 10.7) of a run without
/// external wrench: there `tau_bar = e`, so this is the diagonal of `R_e = Var[e]` the
/// way the thesis defines it (10.3.1), measured instead of fitted. Joints whose model
/// is worst (gravity and dynamics errors, friction misfit) get the largest entries.
/// `None` for an empty run or a non-finite residual.
pub fn free_motion_r_e(friction: &FrictionModel, samples: &[JointSample]) -> Option<[f64; DOF]> {
    if samples.is_empty() {
        return None;
    }
    let mut sum = JointVector::zeros();
    for s in samples {
        let e = s.tau_tilde() - friction.compensation(s);
        sum += e.component_mul(&e);
    }
    let var = sum / samples.len() as f64;
    var.iter().all(|v| v.is_finite() && *v > 0.0).then(|| std::array::from_fn(|i| var[i]))
}

/// Calibrates `R_e`, `R_F` (thesis 10.4 step 4) for `arm` with identified `friction`
/// from known-load runs, minimizing eq. B.4.
pub fn calibrate(
    arm: &ArmModel,
    friction: &FrictionModel,
    runs: &[KnownLoadRun<'_>],
    opts: &CalibrationOptions,
) -> Result<CalibrationResult, Vec<EstimateError>> {
    let mut errors = opts.initial.validate();
    if opts.initial.r_e.iter().chain(opts.initial.r_f.iter()).any(|v| *v <= 0.0) {
        errors.push(EstimateError::Calibration { reason: "initial weights must be strictly positive".into(), location: Span::default() });
    }
    if opts.m.iter().any(|v| !(v.is_finite() && *v >= 0.0)) {
        errors.push(EstimateError::Calibration { reason: "the weighting M must be finite and non-negative".into(), location: Span::default() });
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    let chain = arm.chain();
    let m = Vector6::from(opts.m);
    let mut rows = Vec::new();
    let mut skipped = 0;
    let mut load = Vector6::zeros();
    for run in runs {
        if !run.wrench.iter().all(|v| v.is_finite()) {
            return Err(vec![EstimateError::NonFiniteInput { what: "calibration wrench", location: Span::default() }]);
        }
        for s in run.samples {
            let j = chain.jacobian(&s.q);
            let tau = s.tau_tilde() - friction.compensation(s);
            if !(manipulability(&j) >= opts.min_manipulability) || !tau.iter().all(|v| v.is_finite()) {
                skipped += 1;
                continue;
            }
            load += m.component_mul(&run.wrench.abs());
            rows.push(Row::at(j, tau, run.wrench, s.dq));
        }
    }
    if rows.is_empty() {
        return Err(vec![EstimateError::Calibration { reason: "no usable (non-singular, finite) samples".into(), location: Span::default() }]);
    }
    if load.max() <= 0.0 {
        return Err(vec![EstimateError::Calibration { reason: "the known load is zero in every weighted component".into(), location: Span::default() }]);
    }
    let fixed = load.imax();
    let samples = rows.len();
    let held = opts.fit_r_e.then_some(fixed);
    let rows = Rc::new(rows);
    // The cost is not convex in the weights: a fit can settle where some joint's R_e has
    // grown large or small enough to flatten the cost around it. Later starts begin with
    // R_e smaller by 10x each (trusting the torques more) and the lowest cost wins.
    let mut best: Option<Fit> = None;
    let mut rms_initial = f64::NAN;
    let mut iterations = 0;
    // With R_e held, a smaller R_e start is only a rescaling of R_F: one start.
    let starts = if opts.fit_r_e { opts.starts.max(1) } else { 1 };
    for k in 0..starts {
        let scale = 0.1f64.powi(k as i32);
        let initial = Weights { r_e: opts.initial.r_e.map(|v| v * scale), r_f: opts.initial.r_f };
        let fit = fit_from(&rows, opts, &initial, held, None)?;
        if k == 0 {
            rms_initial = fit.rms_initial;
        }
        iterations += fit.iterations;
        if best.as_ref().is_none_or(|b| fit.rms_final < b.rms_final) {
            best = Some(fit);
        }
    }
    let Some(best) = best else {
        return Err(vec![EstimateError::Calibration { reason: "no calibration start".into(), location: Span::default() }]);
    };
    let constant = ConstantFit { weights: best.weights, rms_final: best.rms_final };
    let mut chosen = best;
    if let Some(sf) = &opts.speed {
        // From the constant optimum: R_e(dq) = R_e + b w(dq / v) with b > 0 to start.
        if !(sf.b_ratio.is_finite() && sf.b_ratio > 0.0 && sf.speed.is_finite() && sf.speed > 0.0) {
            return Err(vec![EstimateError::Calibration { reason: "the speed term must start from b_ratio > 0 and speed > 0".into(), location: Span::default() }]);
        }
        let start = SpeedStart {
            b: JointVector::from(constant.weights.r_e.map(|v| v.max(f64::MIN_POSITIVE))) * sf.b_ratio,
            speed: JointVector::repeat(sf.speed),
            profile: sf.profile,
            shared_speed: sf.shared_speed,
        };
        let fit = fit_from(&rows, opts, &constant.weights, held, Some(start))?;
        iterations += fit.iterations;
        if fit.rms_final < chosen.rms_final {
            chosen = fit;
        }
    }
    let (weights, rms_final, speed) = (chosen.weights, chosen.rms_final, chosen.speed);
    let constant = opts.speed.map(|_| constant);
    Ok(CalibrationResult { weights, speed, constant, rms_initial, rms_final, iterations, samples, skipped_singular: skipped, fixed_component: fixed })
}

/// One L-BFGS run of the calibration.
struct Fit {
    weights: Weights,
    speed: Option<SpeedWeights>,
    rms_initial: f64,
    rms_final: f64,
    iterations: u64,
}

/// Minimizes eq. B.4 over `rows` from the weights `initial`.
fn fit_from(rows: &Rc<Vec<Row>>, opts: &CalibrationOptions, initial: &Weights, held: Option<usize>, speed: Option<SpeedStart>) -> Result<Fit, Vec<EstimateError>> {
    let view = || {
        let mut p = Problem::with_r_e(Vec::new(), opts.m, initial, opts.structure, held, opts.ridge);
        p.rows = Rc::clone(rows);
        p.speed = speed;
        p
    };
    let mut problem = view();
    // A second view of the same data, to evaluate the result after the executor has
    // consumed the problem.
    let check = view();
    let theta0 = vec![0.0; problem.dimension()];
    let (c0, _) = problem.evaluate(&theta0);
    if !c0.is_finite() {
        return Err(vec![EstimateError::Calibration { reason: "the initial weights are degenerate".into(), location: Span::default() }]);
    }
    problem.scale = c0.max(1e-300);
    *problem.cache.borrow_mut() = None;

    let solver = LBFGS::new(MoreThuenteLineSearch::new(), 10)
        .with_tolerance_grad(1e-10)
        .and_then(|s| s.with_tolerance_cost(1e-12))
        .map_err(|e| vec![EstimateError::Calibration { reason: e.to_string(), location: Span::default() }])?;
    let max_iters = opts.max_iterations;
    let result = Executor::new(problem, solver)
        .configure(|state| state.param(theta0.clone()).max_iters(max_iters))
        .run()
        .map_err(|e| vec![EstimateError::Calibration { reason: e.to_string(), location: Span::default() }])?;
    let state = result.state();
    let theta = state.get_best_param().cloned().unwrap_or(theta0);
    let (r_e, r_f) = check.weights(&theta);
    let sw = check.speed_weights(&theta);
    let rms_final = check.data_cost_at(&r_e, &r_f, sw).map_or(f64::INFINITY, |c| c.cost.sqrt());
    let weights = Weights { r_e: std::array::from_fn(|i| r_e[i]), r_f: std::array::from_fn(|i| r_f[i]) };
    let speed = sw.map(|(b, v, profile)| SpeedWeights { b: std::array::from_fn(|i| b[i]), speed: std::array::from_fn(|i| v[i]), profile });
    Ok(Fit { weights, speed, rms_initial: c0.sqrt(), rms_final, iterations: state.get_iter() })
}
