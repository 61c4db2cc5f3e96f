//! The online estimate: eq. 10.9 with calibrated diagonal weights, the pseudo-inverse
//! baseline eq. 10.8, and the Woodbury form B.3. Fixed-size nalgebra types only, so one
//! estimate allocates nothing.
//!
//! `R_e` may depend on the joint speeds ([`SpeedWeights`]): the thesis models the joint
//! torque disturbance `e` as a random variable whose major part is the friction
//! compensation error (10.3.1), and that error is far larger near standstill (static
//! friction, the Stribeck region and the sign switch of eq. 10.10) than in sliding. The
//! covariance of `e` given the state is then `R_e(dq)`, still diagonal and positive
//! semi-definite in every sample, with constant calibrated parameters. Near a reversal
//! of joint i its torque is trusted less and the other joints carry the estimate.

use nalgebra::{Cholesky, Matrix6, SMatrix, Vector6};
use serde::{Deserialize, Serialize};

use super::{EstimateError, FrictionModel, JointSample};
use crate::kinematics::{ArmModel, Chain, Jacobian, JointVector, Wrench, DOF};
use crate::span::Span;

/// Diagonals of the weighting matrices `R_e` (joint torque disturbance covariance,
/// N^2 m^2) and `R_F` (contact wrench covariance, N^2 and N^2 m^2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Weights {
    /// Diagonal of `R_e`, one entry per joint.
    pub r_e: [f64; DOF],
    /// Diagonal of `R_F`: `Fx Fy Fz Tx Ty Tz`.
    pub r_f: [f64; 6],
}

impl Weights {
    /// Every entry that is negative or not finite.
    pub fn validate(&self) -> Vec<EstimateError> {
        let e = self.r_e.iter().enumerate().map(|(i, v)| (format!("R_e[{}]", i + 1), *v));
        let f = self.r_f.iter().enumerate().map(|(i, v)| (format!("R_F[{}]", i + 1), *v));
        e.chain(f)
            .filter(|(_, v)| !(v.is_finite() && *v >= 0.0))
            .map(|(what, value)| EstimateError::BadWeight { what, value, location: Span::default() })
            .collect()
    }

    /// The same weights with both matrices scaled by `k` (the estimate is unchanged).
    pub fn scaled(&self, k: f64) -> Weights {
        Weights { r_e: self.r_e.map(|v| v * k), r_f: self.r_f.map(|v| v * k) }
    }
}

/// Shape of the speed dependence `w(x)`, `x = dq_i / speed_i`: 1 at standstill,
/// falling to 0 in sliding.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpeedProfile {
    /// `w = 1 / (1 + x^2)`: one division per joint, heavy tails.
    #[default]
    Lorentzian,
    /// `w = exp(-x^2)`, the shape of the Stribeck term itself.
    Gaussian,
}

impl SpeedProfile {
    /// `w(x)` for `x2 = x^2`, and `d w / d ln(speed)`.
    #[inline]
    pub fn eval(self, x2: f64) -> (f64, f64) {
        match self {
            SpeedProfile::Lorentzian => {
                let w = 1.0 / (1.0 + x2);
                (w, 2.0 * x2 * w * w)
            }
            SpeedProfile::Gaussian => {
                let w = (-x2).exp();
                (w, 2.0 * x2 * w)
            }
        }
    }
}

/// Speed dependence of `R_e`: `R_e,i(dq) = r_e[i] + b[i] w(dq_i / speed[i])`, with
/// `r_e` the [`Weights`] diagonal (the variance in sliding) and `b` the extra variance
/// at standstill (N^2 m^2). `b = 0` is the constant-`R_e` estimator exactly.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpeedWeights {
    /// Extra variance at standstill per joint, at least 0.
    pub b: [f64; DOF],
    /// Speed scale per joint (rad/s), positive.
    pub speed: [f64; DOF],
    /// Shape of the fall-off.
    #[serde(default)]
    pub profile: SpeedProfile,
}

impl SpeedWeights {
    /// No speed dependence (`b = 0`).
    pub fn none() -> SpeedWeights {
        SpeedWeights { b: [0.0; DOF], speed: [0.05; DOF], profile: SpeedProfile::default() }
    }

    /// Every entry that is negative or not finite, and speeds that are not positive.
    pub fn validate(&self) -> Vec<EstimateError> {
        let b = self.b.iter().enumerate().filter(|(_, v)| !(v.is_finite() && **v >= 0.0)).map(|(i, v)| (format!("R_e speed term b[{}]", i + 1), *v));
        let s = self.speed.iter().enumerate().filter(|(_, v)| !(v.is_finite() && **v > 0.0)).map(|(i, v)| (format!("R_e speed scale[{}]", i + 1), *v));
        b.chain(s).map(|(what, value)| EstimateError::BadWeight { what, value, location: Span::default() }).collect()
    }

    /// Whether every `b` is zero (the constant-`R_e` estimator).
    pub fn is_none(&self) -> bool {
        self.b.iter().all(|v| *v == 0.0)
    }

    /// `R_e(dq)` for the constant part `r_e`.
    #[inline]
    pub fn r_e_at(&self, r_e: &JointVector, dq: &JointVector) -> JointVector {
        JointVector::from_fn(|i, _| {
            let x = dq[i] / self.speed[i];
            r_e[i] + self.b[i] * self.profile.eval(x * x).0
        })
    }
}

/// Which estimation equation an [`Estimator`] uses.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Method {
    /// Eq. 10.9 with the given constant weights (the thesis form).
    Weighted(Weights),
    /// Eq. 10.9 with `R_e(dq)`: the weights' `r_e` plus the speed term, per sample.
    SpeedWeighted(Weights, SpeedWeights),
    /// The pseudo-inverse baseline eq. 10.8.
    PseudoInverse,
}

/// Default singularity threshold on the manipulability `sqrt(det(J J^T))`. The Panda's
/// manipulability is about 0.05-0.12 in its usual workspace.
pub const DEFAULT_MIN_MANIPULABILITY: f64 = 1e-3;

/// A calibrated contact-force estimator for one arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimator {
    chain: Chain,
    friction: FrictionModel,
    r_e: JointVector,
    r_f: Vector6<f64>,
    /// `R_e^-1`, `R_F^-1` for the Woodbury form (B.3), when both are invertible.
    inverse: Option<(JointVector, Vector6<f64>)>,
    weighted: bool,
    /// The speed term of `R_e`, when some `b` is not zero.
    speed: Option<SpeedTerm>,
    min_manipulability: f64,
}

impl Estimator {
    /// An estimator for `arm` with friction compensation `friction`. Weights are
    /// validated (finite, non-negative).
    pub fn new(arm: &ArmModel, friction: FrictionModel, method: Method) -> Result<Estimator, Vec<EstimateError>> {
        let (r_e, r_f, weighted, speed) = match method {
            Method::Weighted(w) => {
                let errors = w.validate();
                if !errors.is_empty() {
                    return Err(errors);
                }
                (JointVector::from(w.r_e), Vector6::from(w.r_f), true, None)
            }
            Method::SpeedWeighted(w, s) => {
                let mut errors = w.validate();
                errors.extend(s.validate());
                if !errors.is_empty() {
                    return Err(errors);
                }
                (JointVector::from(w.r_e), Vector6::from(w.r_f), true, (!s.is_none()).then(|| SpeedTerm::new(&s)))
            }
            Method::PseudoInverse => (JointVector::zeros(), Vector6::repeat(1.0), false, None),
        };
        let inv_e = r_e.map(|v| 1.0 / v);
        let inv_f = r_f.map(|v| 1.0 / v);
        let invertible = inv_e.iter().chain(inv_f.iter()).all(|v| v.is_finite() && *v > 0.0);
        let inverse = (weighted && invertible).then_some((inv_e, inv_f));
        Ok(Estimator { chain: arm.chain(), friction, r_e, r_f, inverse, weighted, speed, min_manipulability: DEFAULT_MIN_MANIPULABILITY })
    }

    /// `R_e` for joint speeds `dq` (constant unless the estimator has a speed term);
    /// the pseudo-inverse baseline has none (zeros).
    #[inline]
    pub fn r_e_at(&self, dq: &JointVector) -> JointVector {
        match &self.speed {
            Some(t) => t.r_e_at(&self.r_e, dq),
            None => self.r_e,
        }
    }

    /// Whether `R_e` depends on the joint speeds (a cache of the estimate's gain must
    /// then key on `dq` as well as `q`).
    pub fn is_speed_dependent(&self) -> bool {
        self.speed.is_some()
    }

    /// The same estimator with another singularity threshold.
    pub fn with_min_manipulability(mut self, threshold: f64) -> Estimator {
        self.min_manipulability = threshold;
        self
    }

    /// The singularity threshold on the manipulability.
    pub fn min_manipulability(&self) -> f64 {
        self.min_manipulability
    }

    /// The kinematic chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// The friction compensation in use.
    pub fn friction(&self) -> &FrictionModel {
        &self.friction
    }

    /// `tau_bar` of eq. 10.7: motor torque minus feed-forward, gravity and friction
    /// compensation.
    #[inline]
    pub fn residual(&self, s: &JointSample) -> JointVector {
        s.tau_tilde() - self.friction.compensation(s)
    }

    /// The contact wrench at the TCP in base coordinates for one control cycle: FK,
    /// Jacobian, then eq. 10.9 (or 10.8). Non-finite inputs, singular configurations and
    /// degenerate weights are errors; the result is never NaN.
    #[inline]
    pub fn estimate(&self, s: &JointSample) -> Result<Wrench, EstimateError> {
        for (name, v) in [("q", &s.q), ("dq", &s.dq), ("tau_mot", &s.tau_mot), ("tau_ff", &s.tau_ff), ("tau_grav", &s.tau_grav)] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(EstimateError::NonFiniteInput { what: name, location: Span::default() });
            }
        }
        let j = self.chain.jacobian(&s.q);
        self.estimate_with_jacobian_at(&j, &self.residual(s), &s.dq)
    }

    /// Eq. 10.9 or 10.8 for a given Jacobian and residual torque, with the singularity
    /// check, and `R_e` at standstill (`dq = 0`; the same as any `dq` when `R_e` is
    /// constant, see [`Estimator::is_speed_dependent`]).
    #[inline]
    pub fn estimate_with_jacobian(&self, j: &Jacobian, tau_bar: &JointVector) -> Result<Wrench, EstimateError> {
        self.estimate_with_jacobian_at(j, tau_bar, &JointVector::zeros())
    }

    /// Eq. 10.9 or 10.8 for a given Jacobian, residual torque and joint speeds `dq`
    /// (which set `R_e(dq)`), with the singularity check.
    #[inline]
    pub fn estimate_with_jacobian_at(&self, j: &Jacobian, tau_bar: &JointVector, dq: &JointVector) -> Result<Wrench, EstimateError> {
        let chol = Cholesky::new(crate::kinematics::gram(j));
        let w = chol.as_ref().map_or(0.0, |c| c.l_dirty().diagonal().product());
        if !(w >= self.min_manipulability) {
            return Err(EstimateError::Singular { manipulability: w, threshold: self.min_manipulability, location: Span::default() });
        }
        if self.weighted {
            return self.weighted_at(j, tau_bar, dq);
        }
        match chol {
            Some(c) => finite(c.solve(&(j * tau_bar))),
            None => Err(EstimateError::Singular { manipulability: w, threshold: self.min_manipulability, location: Span::default() }),
        }
    }

    /// [`Estimator::estimate_with_jacobian_at`] for a caller that estimates along a
    /// trajectory: the same result, with the singularity check's factorization of
    /// `J J^T` skipped while `clearance` proves that the check passes for `j` (see
    /// [`Clearance`]). A check that runs renews `clearance` (or clears it).
    #[inline]
    pub fn estimate_with_clearance(&self, j: &Jacobian, tau_bar: &JointVector, dq: &JointVector, clearance: &mut Option<Clearance>) -> Result<Wrench, EstimateError> {
        if !self.weighted {
            // The pseudo-inverse needs the factorization anyway.
            return self.estimate_with_jacobian_at(j, tau_bar, dq);
        }
        if clearance.as_ref().is_some_and(|c| c.covers(j, self.min_manipulability)) {
            return self.weighted_at(j, tau_bar, dq);
        }
        let chol = Cholesky::new(crate::kinematics::gram(j));
        let w = chol.as_ref().map_or(0.0, |c| c.l_dirty().diagonal().product());
        if !(w >= self.min_manipulability) {
            *clearance = None;
            return Err(EstimateError::Singular { manipulability: w, threshold: self.min_manipulability, location: Span::default() });
        }
        *clearance = chol.as_ref().and_then(|c| Clearance::new(j, c, w, self.min_manipulability));
        self.weighted_at(j, tau_bar, dq)
    }

    /// Eq. 10.9 (through B.3 when the weights are invertible) after the singularity check.
    #[inline(always)]
    fn weighted_at(&self, j: &Jacobian, tau_bar: &JointVector, dq: &JointVector) -> Result<Wrench, EstimateError> {
        let f = if let Some(term) = &self.speed {
            let r_e = term.r_e_at(&self.r_e, dq);
            let inv_e = r_e.map(|v| 1.0 / v);
            match &self.inverse {
                // R_e(dq) >= R_e(sliding) > 0: B.3 with this sample's R_e^-1.
                Some((_, inv_f)) if inv_e.iter().all(|v| v.is_finite()) => woodbury_inverted(j, inv_f, &inv_e, tau_bar)?,
                _ => weighted(j, &self.r_f, &r_e, tau_bar)?,
            }
        } else if let Some((inv_e, inv_f)) = &self.inverse {
            // Eq. 10.9 through B.3: a 6x6 instead of a 7x7 factorization, with the
            // weight inverses computed once.
            woodbury_inverted(j, inv_f, inv_e, tau_bar)?
        } else {
            weighted(j, &self.r_f, &self.r_e, tau_bar)?
        };
        finite(f)
    }
}

/// An estimate, or the error for one with a non-finite entry.
#[inline]
fn finite(f: Wrench) -> Result<Wrench, EstimateError> {
    if f.iter().all(|x| x.is_finite()) {
        Ok(f)
    } else {
        Err(EstimateError::DegenerateWeights { location: Span::default() })
    }
}

/// A ball of Jacobians around one that passed the singularity check in which every
/// Jacobian passes it too, so that an estimate along a trajectory needs the check's
/// factorization only when the arm has moved far enough.
///
/// Why it holds: for a full-rank 6x7 `J` with singular values `s_1 >= .. >= s_6 > 0`
/// the manipulability is `w(J) = sqrt(det(J J^T)) = s_1 .. s_6`. By Weyl's inequality
/// every singular value of `J' = J + E` is within `||E||_2 <= ||E||_F = e` of the same
/// one of `J`, so for `e < s_6` each factor is at least `s_i (1 - e / s_6)` and
/// `w(J') >= w(J) (1 - e / s_6)^6`. With `J J^T = L L^T` (the check's Cholesky factor),
/// `s_6^2 = lambda_min(J J^T) = 1 / ||L^-1||_2^2 >= 1 / ||L^-1||_F^2`, a lower bound
/// `s` of `s_6`. The ball's radius is the `e` at which the bound falls to twice the
/// threshold: `e = s (1 - (2 t / w)^(1/6))`. Inside it `w(J') >= 2 t`, so the check's
/// computed manipulability (within far less than a factor 2 of the exact one while the
/// ball is well conditioned, see [`Clearance::new`]) passes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clearance {
    centre: Jacobian,
    radius2: f64,
    threshold: f64,
}

impl Clearance {
    /// The ball around `j`, whose `J J^T` has the Cholesky factor `chol` and whose
    /// manipulability `w` passed `threshold`; `None` when no ball is proven (too close to
    /// the threshold, or a threshold that is not positive).
    fn new(j: &Jacobian, chol: &Cholesky<f64, nalgebra::U6>, w: f64, threshold: f64) -> Option<Clearance> {
        let target = 2.0 * threshold;
        if !(threshold > 0.0 && target.is_finite() && w > target) {
            return None;
        }
        // ||L^-1||_F^2, column by column by forward substitution (only L's lower
        // triangle is read).
        let l = chol.l_dirty();
        let mut inv2 = 0.0;
        for c in 0..6 {
            let mut x = [0.0; 6];
            for r in c..6 {
                let mut v = if r == c { 1.0 } else { 0.0 };
                for (k, xk) in x.iter().enumerate().take(r).skip(c) {
                    v -= l[(r, k)] * xk;
                }
                x[r] = v / l[(r, r)];
                inv2 += x[r] * x[r];
            }
        }
        // A little below the bound, for the rounding of the factor and of this sum.
        let s_min = 0.999 / inv2.sqrt();
        let radius = s_min * (1.0 - (target / w).powf(1.0 / 6.0));
        // The factor-2 margin covers the check's rounding only while every Jacobian in
        // the ball is far from singular on the scale of f64: Cholesky's relative error in
        // `lambda_min(J J^T)` grows like `42 eps cond(J)^2`. Requiring
        // `(s_6 - e)^2 >= 1e3 eps ||J'||_F^2` keeps it below 5 %, whatever threshold the
        // estimator was given.
        let reach = j.norm() + radius;
        let well_conditioned = (s_min - radius).powi(2) >= 1e3 * f64::EPSILON * reach * reach;
        (radius.is_finite() && radius > 0.0 && well_conditioned).then_some(Clearance { centre: *j, radius2: radius * radius, threshold })
    }

    /// Whether `j` is inside the ball for this `threshold`.
    #[inline]
    pub fn covers(&self, j: &Jacobian, threshold: f64) -> bool {
        let mut e2 = 0.0;
        for (a, b) in j.as_slice().iter().zip(self.centre.as_slice()) {
            let d = a - b;
            e2 += d * d;
        }
        // A non-finite `j` gives a NaN or infinite distance: not covered.
        threshold == self.threshold && e2 <= self.radius2
    }
}

/// The speed term as the online estimate uses it: `1 / speed` precomputed.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SpeedTerm {
    b: JointVector,
    inv_speed: JointVector,
    profile: SpeedProfile,
}

impl SpeedTerm {
    fn new(s: &SpeedWeights) -> SpeedTerm {
        SpeedTerm { b: JointVector::from(s.b), inv_speed: JointVector::from(s.speed.map(|v| 1.0 / v)), profile: s.profile }
    }

    #[inline]
    fn r_e_at(&self, r_e: &JointVector, dq: &JointVector) -> JointVector {
        JointVector::from_fn(|i, _| {
            let x = dq[i] * self.inv_speed[i];
            r_e[i] + self.b[i] * self.profile.eval(x * x).0
        })
    }
}


/// `sqrt(det(J J^T))` (Yoshikawa's manipulability); 0 when `J J^T` is singular.
pub fn manipulability(j: &Jacobian) -> f64 {
    Cholesky::new(crate::kinematics::gram(j)).map_or(0.0, |c| c.l_dirty().diagonal().product())
}

/// Eq. 10.9: `f = R_F J (J^T R_F J + R_e)^-1 tau_bar` with diagonal `R_F`, `R_e`.
/// Needs only positive semi-definite weights, as long as the 7x7 matrix is definite.
#[inline]
pub fn weighted(j: &Jacobian, r_f: &Vector6<f64>, r_e: &JointVector, tau_bar: &JointVector) -> Result<Wrench, EstimateError> {
    let rfj = SMatrix::<f64, 6, DOF>::from_fn(|r, c| r_f[r] * j[(r, c)]);
    let mut a = j.transpose() * rfj;
    for i in 0..DOF {
        a[(i, i)] += r_e[i];
    }
    let chol = Cholesky::new(a).ok_or_else(|| EstimateError::DegenerateWeights { location: Span::default() })?;
    Ok(rfj * chol.solve(tau_bar))
}

/// Eq. 10.8: `f = (J^T)^+ tau_bar = (J J^T)^-1 J tau_bar` for a full-rank 6x7 `J`.
/// (Remark B.1 writes `J (J^T J)^-1`; for a 7-DOF arm `J^T J` is 7x7 of rank 6, and
/// the pseudo-inverse is the limit of eq. 10.9 with `R_F = I`, `R_e = eps I`, eps -> 0.)
pub fn pseudo_inverse(j: &Jacobian, tau_bar: &JointVector) -> Result<Wrench, EstimateError> {
    let chol = Cholesky::new(j * j.transpose())
        .ok_or_else(|| EstimateError::Singular { manipulability: 0.0, threshold: 0.0, location: Span::default() })?;
    Ok(chol.solve(&(j * tau_bar)))
}

/// Eq. B.3: `f = (J R_e^-1 J^T + R_F^-1)^-1 J R_e^-1 tau_bar`, defined only for strictly
/// positive weights. Equal to eq. 10.9 by the Woodbury identity (remark B.2).
pub fn woodbury(j: &Jacobian, r_f: &Vector6<f64>, r_e: &JointVector, tau_bar: &JointVector) -> Result<Wrench, EstimateError> {
    if r_f.iter().chain(r_e.iter()).any(|v| !(*v > 0.0)) {
        return Err(EstimateError::DegenerateWeights { location: Span::default() });
    }
    woodbury_inverted(j, &r_f.map(|v| 1.0 / v), &r_e.map(|v| 1.0 / v), tau_bar)
}

/// Eq. B.3 with the inverted weight diagonals `R_F^-1`, `R_e^-1` given.
#[inline]
fn woodbury_inverted(j: &Jacobian, inv_r_f: &Vector6<f64>, inv_r_e: &JointVector, tau_bar: &JointVector) -> Result<Wrench, EstimateError> {
    let j_re_inv = SMatrix::<f64, 6, DOF>::from_fn(|r, c| j[(r, c)] * inv_r_e[c]);
    let mut m = Matrix6::zeros();
    // `J R_e^-1 J^T` is symmetric: the lower triangle's products, mirrored.
    for r in 0..6 {
        for c in 0..=r {
            let mut sum = 0.0;
            for k in 0..DOF {
                sum += j_re_inv[(r, k)] * j[(c, k)];
            }
            m[(r, c)] = sum;
            m[(c, r)] = sum;
        }
        m[(r, r)] += inv_r_f[r];
    }
    let chol = Cholesky::new(m).ok_or_else(|| EstimateError::DegenerateWeights { location: Span::default() })?;
    Ok(chol.solve(&(j_re_inv * tau_bar)))
}
