//! Contact forces estimated from motor torques (thesis chapter 10, 11.4.3) as the
//! simulator's [`ForceSource`]: each cycle the arm's joint sample (angles, speeds, motor,
//! feed-forward and gravity torques) goes through the calibrated estimator (friction
//! compensation, eq. 10.10, then eq. 10.9), and the estimate is averaged over a short
//! window, as the thesis's signal chain did (a 15 ms acquisition loop, 11.4.1).
//!
//! The estimator's wrench is the one acting on the robot in the arm base frame (eq. 10.2,
//! 10.15); the simulator reports the wrench the robot applies in the cell frame, so the
//! estimate is rotated into the cell frame and negated.
//!
//! The method is the cell's (`"method"` of the arm's calibration): eq. 10.9 or 10.8 per
//! sample with the fast paths below, or a filter over time ([`crate::estimate::online`]:
//! the momentum observer, the Kalman filter), which gets no moving average after it
//! (it filters already, and the average would add its lag to the observer's). Every
//! method is tared at rest when the interpreter asks ([`ForceSource::tare`]).

use nalgebra::{SMatrix, UnitQuaternion, Vector3};

use super::sensor::{ForceInput, ForceSource};
use crate::controller::{pose_to_iso, Pose, Wrench};
use crate::estimate::estimator::Clearance;
use crate::estimate::friction::Branch;
use crate::estimate::online::{EstimationMethod, MovingAverage, Online, OnlineEstimator, OnlineOptions, Tare};
use crate::estimate::{Calibration, CalibrationOptions, EstimateError, Estimator, FrictionModel, JointSample};
use crate::kinematics::{ArmModel, Chain, Jacobian, JointVector, Wrench as ArmWrench, DOF};
use crate::span::Span;

/// Longest moving-average window, cycles.
pub use crate::estimate::online::MAX_WINDOW;

/// Forces estimated from an arm's motor torques.
#[derive(Debug, Clone)]
pub struct EstimatedForce {
    estimator: Estimator,
    base: UnitQuaternion<f64>,
    average: MovingAverage,
    estimates: u64,
    failures: u64,
    /// Angles and speeds of the last estimate, and the estimate's gain at them once the
    /// arm stayed.
    last_q: Option<(JointVector, JointVector)>,
    gain: Option<Gain>,
    /// Where the last singularity check proved that the check passes (the arm moves a
    /// little each cycle, so most moving cycles need no factorization for it).
    clearance: Option<Clearance>,
    /// A filtering method (observer, Kalman) instead of `estimator`'s per-sample one.
    online: Option<Box<Online>>,
    /// The tare of the reported (averaged, cell-frame) reading.
    tare: Tare,
    /// Whether tare requests are taken: by the filtering methods (observer, Kalman) only.
    /// The per-sample methods read as the thesis's estimate did, untared: on the shipped
    /// calibration a tare of eq. 10.9's reading makes the example worse (a reading tared
    /// at rest carries the speed-dependent part of its bias into the motion, and Insert
    /// stops on it), measured with tests/fault_matrix.rs.
    taring: bool,
}

/// The estimate as a linear map of the residual torque at one configuration and joint
/// speed, `f = K(q, dq) tau_bar` (eq. 10.9: `K = R_F J (J^T R_F J + R_e)^-1`, with
/// `R_e` depending on the speeds when the estimator has a speed term), taken from the
/// estimator itself column by column. An arm at rest keeps its angles exactly (and its
/// speeds at zero), so the map holds every cycle and only the residual (noise, friction
/// compensation) changes: one 6x7 product instead of two factorizations.
#[derive(Debug, Clone, Copy)]
struct Gain {
    q: JointVector,
    dq: JointVector,
    /// `None` when the estimate at `q` is no linear map (an error, or a check failed):
    /// every cycle then goes through the estimator.
    k: Option<SMatrix<f64, 6, DOF>>,
}

/// Relative agreement the gain must reach with the estimator on the cycle it is built.
const GAIN_CHECK: f64 = 1e-9;

impl EstimatedForce {
    /// A source using `estimator` for an arm whose base sits at `base` in the cell frame,
    /// averaging the last `window` estimates (1 = no filtering; clamped to `1..=MAX_WINDOW`).
    pub fn new(estimator: Estimator, base: &Pose, window: usize) -> EstimatedForce {
        EstimatedForce {
            estimator,
            base: pose_to_iso(base).rotation,
            average: MovingAverage::new(window),
            estimates: 0,
            failures: 0,
            last_q: None,
            gain: None,
            clearance: None,
            online: None,
            tare: Tare::new(crate::estimate::online::DEFAULT_TARE_CYCLES),
            taring: false,
        }
    }

    /// The source of `method` for the controller's model `arm` and `calibration`: the
    /// per-sample methods through [`EstimatedForce::new`] (averaging `window` cycles),
    /// the filters without an average.
    pub fn with_method(method: EstimationMethod, arm: &ArmModel, calibration: &Calibration, options: &OnlineOptions, base: &Pose, window: usize) -> Result<EstimatedForce, Vec<EstimateError>> {
        let errors = options.validate();
        if !errors.is_empty() {
            return Err(errors);
        }
        let mut source = match method {
            EstimationMethod::Weighted => EstimatedForce::new(calibration.estimator(arm)?, base, window),
            EstimationMethod::PseudoInverse => EstimatedForce::new(calibration.baseline(arm)?, base, window),
            EstimationMethod::MomentumObserver | EstimationMethod::Kalman => {
                let mut s = EstimatedForce::new(calibration.estimator(arm)?, base, 1);
                // Boxed: the filters' state is a few kB, the source is made once per run.
                s.online = Some(Box::new(Online::new(method, arm, calibration, options)?));
                s
            }
        };
        // The estimate is in DH frame 0 of the arm, turned by its mount from the base frame.
        source.base = crate::sim::joints::mounted(base, arm).rotation;
        source.tare = Tare::new(options.tare_cycles);
        source.taring = method.is_filter();
        Ok(source)
    }

    /// The same source averaging `window` cycles (clamped to `1..=MAX_WINDOW`); a
    /// filtering method keeps no average.
    pub fn with_window(mut self, window: usize) -> EstimatedForce {
        self.average = MovingAverage::new(if self.online.is_some() { 1 } else { window });
        self
    }

    /// Cycles whose estimate failed (singular configuration, non-finite input): the
    /// simulator reports them as invalid readings.
    pub fn failures(&self) -> u64 {
        self.failures
    }

    /// Cycles estimated so far.
    pub fn estimates(&self) -> u64 {
        self.estimates
    }

    /// The unfiltered estimate of one sample as the wrench the robot applies, cell frame.
    fn raw(&mut self, input: &ForceInput<'_>) -> Option<Wrench> {
        let s = input.joints?;
        let f = match self.online.as_deref_mut() {
            Some(o) => o.step(s).ok()?,
            None => self.estimate(s, input.jacobian).ok()?,
        };
        let force = self.base * Vector3::new(f[0], f[1], f[2]);
        let torque = self.base * Vector3::new(f[3], f[4], f[5]);
        Some([-force.x, -force.y, -force.z, -torque.x, -torque.y, -torque.z])
    }

    /// [`Estimator::estimate`] of `s`, through the gain while the arm rests, with the
    /// Jacobian given when it is on the estimator's chain.
    fn estimate(&mut self, s: &JointSample, jacobian: Option<(&Chain, &Jacobian)>) -> Result<ArmWrench, EstimateError> {
        let inputs = [("q", &s.q), ("dq", &s.dq), ("tau_mot", &s.tau_mot), ("tau_ff", &s.tau_ff), ("tau_grav", &s.tau_grav)];
        // A sum with an infinite or NaN term is not finite: only then (or when finite
        // terms overflow) is each input looked at.
        let mut total = 0.0;
        for (_, v) in &inputs {
            for x in v.as_slice() {
                total += x;
            }
        }
        if !total.is_finite() {
            for (name, v) in inputs {
                if !v.iter().all(|x| x.is_finite()) {
                    return Err(EstimateError::NonFiniteInput { what: name, location: Span::default() });
                }
            }
        }
        let tau_bar = self.estimator.residual(s);
        if let Some(Gain { q, dq, k: Some(k) }) = &self.gain {
            if *q == s.q && *dq == s.dq {
                let f = k * tau_bar;
                return if f.iter().all(|x| x.is_finite()) { Ok(f) } else { Err(EstimateError::DegenerateWeights { location: Span::default() }) };
            }
        }
        let j = match jacobian {
            Some((chain, j)) if chain == self.estimator.chain() => *j,
            _ => self.estimator.chain().jacobian(&s.q),
        };
        let f = self.estimator.estimate_with_clearance(&j, &tau_bar, &s.dq, &mut self.clearance);
        let stayed = self.last_q == Some((s.q, s.dq)) && self.gain.is_none_or(|g| g.q != s.q || g.dq != s.dq);
        if stayed {
            self.gain = Some(Gain { q: s.q, dq: s.dq, k: self.gain_at(&j, &s.dq, &tau_bar, &f) });
        }
        self.last_q = Some((s.q, s.dq));
        f
    }

    /// The estimator's map at Jacobian `j` and speeds `dq` from its response to each unit
    /// residual, accepted only when it reproduces the estimator's result `f` for `tau_bar`.
    fn gain_at(&self, j: &Jacobian, dq: &JointVector, tau_bar: &JointVector, f: &Result<ArmWrench, EstimateError>) -> Option<SMatrix<f64, 6, DOF>> {
        let f = f.as_ref().ok()?;
        let mut k = SMatrix::<f64, 6, DOF>::zeros();
        for c in 0..DOF {
            let column = self.estimator.estimate_with_jacobian_at(j, &JointVector::from_fn(|i, _| if i == c { 1.0 } else { 0.0 }), dq).ok()?;
            k.set_column(c, &column);
        }
        let err = (k * tau_bar - f).norm();
        (err <= GAIN_CHECK * (1.0 + f.norm())).then_some(k)
    }
}

impl ForceSource for EstimatedForce {
    fn measure(&mut self, input: &ForceInput<'_>) -> Option<Wrench> {
        self.estimates += 1;
        let Some(w) = self.raw(input) else {
            self.failures += 1;
            return None;
        };
        // A ring buffer of the last estimates: no allocation per cycle.
        let mean = self.average.push(w);
        Some(self.tare.apply(mean))
    }

    fn needs_joints(&self) -> bool {
        true
    }

    fn tare(&mut self) {
        if self.taring {
            self.tare.tare();
        }
    }
}

/// The calibration an uncalibrated arm starts from: the arm model's published friction
/// (fitted with the Coulomb + viscous lines of eq. 10.10 over 0.05-1 rad/s each way, or
/// none when the model publishes none) and the calibration's initial weights. The thesis
/// procedure (10.4, `skillc calibrate`) replaces it with one identified on the arm itself.
pub fn nominal_calibration(model: &ArmModel) -> Calibration {
    let mut friction = FrictionModel::default();
    if let Some(published) = &model.published_friction {
        for (j, f) in friction.joints.iter_mut().zip(published) {
            j.positive = line_fit(|v| f.torque(v), 0.05, 1.0);
            j.negative = line_fit(|v| f.torque(v), -1.0, -0.05);
        }
    }
    Calibration { arm: model.name.clone(), friction, weights: CalibrationOptions::default().initial, speed: None, fit: None }
}

/// Least-squares line `c + b v` through `f` sampled on `[lo, hi]`.
fn line_fit(f: impl Fn(f64) -> f64, lo: f64, hi: f64) -> Branch {
    let n = 64;
    let (mut sv, mut sy, mut svv, mut svy) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..n {
        let v = lo + (hi - lo) * k as f64 / (n - 1) as f64;
        let y = f(v);
        sv += v;
        sy += y;
        svv += v * v;
        svy += v * y;
    }
    let nf = n as f64;
    let det = nf * svv - sv * sv;
    if det.abs() < 1e-12 {
        return Branch { coulomb: sy / nf, viscous: 0.0, load: 0.0 };
    }
    let viscous = (nf * svy - sv * sy) / det;
    Branch { coulomb: (sy - viscous * sv) / nf, viscous, load: 0.0 }
}
