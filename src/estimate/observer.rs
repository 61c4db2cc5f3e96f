//! The generalized-momentum observer (De Luca and Mattone, "Sensorless robot collision
//! detection and hybrid force/motion control", ICRA 2005; Haddadin, De Luca and
//! Albu-Schaeffer, "Robot collisions: a survey on detection, isolation, and
//! identification", IEEE T-RO 2017, eq. 22-24), on the controller's nominal model.
//!
//! Continuous form, with `tau_bar` the chapter's residual torque `J^T f` (the negative
//! of the survey's `tau_ext`, so that it feeds eq. 10.9 as it is):
//! `r = K_O (integral(tau_m - tau_f + C^T dq - g) dt - (p(t) - p(0)) - integral(r) dt)`,
//! `p = M(q) dq`, so that `dr/dt = K_O (tau_bar - r)`: `r` is `tau_bar` through a
//! first-order lag of bandwidth `K_O`, and no joint acceleration is needed (the samples
//! carry none).
//!
//! Discrete form, exact for the first-order lag when `tau_bar` is constant over a cycle:
//! with `z_k = u_k - (p_k - p_{k-1}) / dt` (the momentum balance over the cycle,
//! `u = tau_m - tau_f + C^T dq - g`) and `a = exp(-K_O dt)`,
//! `r_k = a r_{k-1} + (1 - a) z_k`, `r_0 = 0`. `dt` is the difference of the sample times.
//! The integral of `u` over the cycle is taken at its end (backward rule), not by the
//! trapezoid rule: the controller's speeds and accelerations are backward differences
//! of the encoder angles (`dq_k = (q_k - q_{k-1}) / dt`), so the torque logged at `t_k`
//! is the one that changed `dq_{k-1}` into `dq_k`, and the `M ddq` part of `u_k` equals
//! that of the momentum difference exactly. The trapezoid rule would split each jump of
//! the acceleration (the start and end of every ramp of the motion profile) into a
//! doublet of half its torque, which reads as a contact.
//!
//! The model terms come from the observer itself ([`super::momentum`]), so it takes the
//! motor torques `tau_m` and never the controller's `tau_ff`, `tau_grav` (which carry the
//! controller's acceleration). Friction compensation is the calibration's model (eq.
//! 10.10 with its load term), evaluated on the observer's gravity torque as the load: the
//! gravity load is what varies by tens of N m over the workspace, and the controller's
//! load would bring its acceleration back in.

use super::momentum::{MomentumModel, MomentumTerms};
use super::online::{OnlineEstimator, OnlineOptions, Tare};
use super::estimator::Clearance;
use super::{Calibration, EstimateError, Estimator, FrictionModel, JointSample};
use crate::kinematics::{ArmModel, Chain, Jacobian, JointVector, Pose, Wrench, DOF};
use crate::span::Span;

/// The last sample's time and momentum, for the next interval.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Previous {
    time: f64,
    p: JointVector,
}

/// One cycle of the momentum balance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Balance {
    /// The momentum residual `z_k` of the cycle (N m): `tau_bar` plus noise and model
    /// error; `None` on the first sample (no interval yet).
    pub z: Option<JointVector>,
    /// The cycle's length (s), when there was a previous sample.
    pub dt: Option<f64>,
    /// The TCP Jacobian at the sample's angles.
    pub jacobian: Jacobian,
    /// The model terms at the sample.
    pub terms: MomentumTerms,
}

/// The momentum balance per cycle, shared by the observer and the Kalman filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MomentumResidual {
    chain: Chain,
    model: MomentumModel,
    friction: FrictionModel,
    previous: Option<Previous>,
}

impl MomentumResidual {
    /// The balance for the controller's model `arm` with friction compensation `friction`.
    pub fn new(arm: &ArmModel, friction: FrictionModel) -> MomentumResidual {
        let chain = arm.chain();
        MomentumResidual { model: MomentumModel::new(arm, &chain), chain, friction, previous: None }
    }

    /// The kinematic chain.
    pub fn chain(&self) -> &Chain {
        &self.chain
    }

    /// One sample: model terms, Jacobian and the cycle's residual. Non-finite inputs and
    /// samples out of time order are errors and change nothing.
    #[inline]
    pub fn step(&mut self, s: &JointSample) -> Result<Balance, EstimateError> {
        for (name, v) in [("q", &s.q), ("dq", &s.dq), ("tau_mot", &s.tau_mot)] {
            if !v.iter().all(|x| x.is_finite()) {
                return Err(EstimateError::NonFiniteInput { what: name, location: Span::default() });
            }
        }
        if !s.time.is_finite() {
            return Err(EstimateError::NonFiniteInput { what: "time", location: Span::default() });
        }
        if let Some(prev) = &self.previous {
            // Both times are finite (checked above and when `prev` was taken).
            if s.time <= prev.time {
                return Err(EstimateError::TimeOrder { previous: prev.time, time: s.time, location: Span::default() });
            }
        }
        let mut frames = [Pose::identity(); DOF];
        self.chain.joint_frames_into(&s.q, &mut frames);
        let tcp = self.chain.tcp_pose(&frames);
        let jacobian = self.chain.jacobian_at(&frames, &tcp.translation.vector, DOF);
        let terms = self.model.terms(&frames, &s.dq);
        let tau_f = self.friction.torque_under_load(&s.dq, &terms.gravity);
        let u = s.tau_mot - tau_f + terms.coriolis_t - terms.gravity;
        let (z, dt) = match &self.previous {
            Some(prev) => {
                let dt = s.time - prev.time;
                (Some(u - (terms.p - prev.p) / dt), Some(dt))
            }
            None => (None, None),
        };
        self.previous = Some(Previous { time: s.time, p: terms.p });
        Ok(Balance { z, dt, jacobian, terms })
    }

    /// Forgets the last sample.
    pub fn reset(&mut self) {
        self.previous = None;
    }
}

/// The momentum observer with its residual mapped to a wrench by eq. 10.9 (or 10.8).
#[derive(Debug, Clone, Copy)]
pub struct MomentumObserver {
    balance: MomentumResidual,
    /// Eq. 10.9 with the calibration's weights, for the wrench from `r`.
    map: Estimator,
    clearance: Option<Clearance>,
    gain: f64,
    /// `(dt, exp(-K_O dt))` for the nominal cycle, so a regular cycle needs no `exp`.
    pole: (f64, f64),
    r: JointVector,
    tare: Tare,
}

impl MomentumObserver {
    /// The observer for the controller's model `arm` with `calibration`'s friction and
    /// weights and `options`' bandwidth.
    pub fn new(arm: &ArmModel, calibration: &Calibration, options: &OnlineOptions) -> Result<MomentumObserver, Vec<EstimateError>> {
        Ok(MomentumObserver::with_map(arm, calibration.friction, calibration.estimator(arm)?, options))
    }

    /// The observer with the wrench map `map` (its friction model is not used: the
    /// observer compensates `friction` itself).
    pub fn with_map(arm: &ArmModel, friction: FrictionModel, map: Estimator, options: &OnlineOptions) -> MomentumObserver {
        let gain = options.observer_bandwidth;
        MomentumObserver {
            balance: MomentumResidual::new(arm, friction),
            map,
            clearance: None,
            gain,
            pole: (options.cycle, (-gain * options.cycle).exp()),
            r: JointVector::zeros(),
            tare: Tare::new(options.tare_cycles),
        }
    }

    /// The residual `r` (N m): the joint torques of the contact, filtered.
    pub fn residual(&self) -> &JointVector {
        &self.r
    }

    /// The bandwidth `K_O` (1/s).
    pub fn bandwidth(&self) -> f64 {
        self.gain
    }
}

impl OnlineEstimator for MomentumObserver {
    #[inline]
    fn step(&mut self, s: &JointSample) -> Result<Wrench, EstimateError> {
        let b = self.balance.step(s)?;
        if let (Some(z), Some(dt)) = (b.z, b.dt) {
            let a = if dt == self.pole.0 { self.pole.1 } else { (-self.gain * dt).exp() };
            self.r = self.r * a + z * (1.0 - a);
        }
        let f = self.map.estimate_with_clearance(&b.jacobian, &self.r, &s.dq, &mut self.clearance)?;
        Ok(Wrench::from(self.tare.apply(f.into())))
    }

    fn tare(&mut self) {
        self.tare.tare();
    }

    fn reset(&mut self) {
        self.balance.reset();
        self.clearance = None;
        self.r = JointVector::zeros();
        self.tare.reset();
    }
}
