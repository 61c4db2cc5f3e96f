//! Entering states and ending skills: a state's command and budget, goals, the error path
//! into a part's failure state, and the reports of skills that end.

#[allow(clippy::wildcard_imports)]
use super::*;
use super::command::command_for;

impl<C: Controller> Engine<'_, '_, C> {
    /// Enters state `to` of arm `a`'s active part and executes its action.
    pub(super) fn enter(&mut self, a: usize, to: usize, now: f64) {
        let program = self.it.program;
        let Some(arm) = self.arms.get(a) else { return };
        let Some(act) = arm.active.as_ref() else { return };
        let (skill_i, part_i) = (act.skill, act.part);
        let Some(skill) = program.arms.get(a).and_then(|x| x.skills.get(skill_i)) else { return };
        let Some(st) = skill.parts.get(part_i).and_then(|p| p.net.states.get(to)) else { return };
        let home = program.arms.get(a).map_or([0.0; 6], |x| x.home);
        let sample_pose = self.ctl.sample(arm.unit).map(|s| s.pose());
        if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
            act.state = to;
            act.entered = now;
            act.budget = self.it.options.state_timeout;
            act.command = None;
            act.motion_end = None;
            act.tool_done = false;
            act.dropout_since = None;
            act.lo = [f64::INFINITY; crate::dims::NDIMS];
            act.hi = [f64::NEG_INFINITY; crate::dims::NDIMS];
        }
        match st.kind {
            StateKind::Success => self.set_outcome(a, true),
            StateKind::Failure => self.set_outcome(a, false),
            StateKind::Goal => {
                self.goal(a, &st.name, now);
                return;
            }
            _ => {}
        }
        if !matches!(st.kind, StateKind::Motion | StateKind::Tool) {
            return;
        }
        if st.kind == StateKind::Tool {
            // Tool actions happen at rest: a gripper must not open while the arm still
            // pushes on (Insert's descent after the completion criterion) or moves.
            self.command(a, RobotCommand::Idle);
        }
        let Some(arm) = self.arms.get_mut(a) else { return };
        if let Some(p) = sample_pose {
            for i in 0..6 {
                if arm.force_axes & (1 << i) != 0 {
                    if let (Some(x), Some(v)) = (arm.programmed.get_mut(i), p.get(i)) {
                        *x = *v;
                    }
                }
            }
        }
        let Some((cmd, nominal)) = command_for(st, &mut arm.programmed, &home, skill.speed, &self.it.options) else { return };
        arm.force_axes = 0;
        if let RobotCommand::ForceControl { setpoint, .. } | RobotCommand::Spiral { setpoint, .. } = &cmd {
            for (i, m) in setpoint.mode.iter().enumerate() {
                if *m == ControlMode::Force {
                    arm.force_axes |= 1 << i;
                }
            }
        }
        if matches!(cmd, RobotCommand::Spiral { .. }) {
            // The spiral ends where the search stopped: x and y are measured, like force axes.
            arm.force_axes |= 0b11;
        }
        if matches!(cmd, RobotCommand::ForceControl { .. }) {
            // A force motion ends where the contact let it go, in its force axes and in the
            // position axes it was left on early (a turn stopped by its bayonet): the next
            // motion starts from the measured pose in every axis.
            arm.force_axes = 0b11_1111;
        }
        // The tare rule (docs/language.md, "Taring the force reading"): a motion whose
        // exits compare forces or torques, after one whose exits did not, zeroes the
        // reading first. After a force-supervised motion the tool may still touch (a
        // back-off before a retry), and a tare there would zero the contact itself.
        let supervised = st.kind == StateKind::Motion
            && self.it.compiled.get(a).and_then(|s| s.get(skill_i)).and_then(|p| p.get(part_i)).is_some_and(|cp| cp.force_supervised(to));
        let tare = supervised && !arm.supervised_last;
        arm.supervised_last = supervised;
        let unit = arm.unit;
        if tare {
            if let Err(err) = self.ctl.tare(unit) {
                let e = InterpError::Controller { skill: self.skill_label(a, skill_i), source: err, location: Span::default() };
                self.end_skill(a, SkillResult::Error, Some(e));
                return;
            }
        }
        let id = self.command(a, cmd);
        if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
            act.command = id;
            act.budget = self.it.options.state_timeout + 2.0 * nominal;
        }
    }

    pub(super) fn set_outcome(&mut self, a: usize, ok: bool) {
        if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
            act.outcome = Some(ok);
        }
    }

    /// A goal of the active part was reached.
    pub(super) fn goal(&mut self, a: usize, name: &str, now: f64) {
        let program = self.it.program;
        let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) else { return };
        act.goal = Some(name.to_string());
        let failed = act.outcome == Some(false);
        let nparts = program.arms.get(a).and_then(|x| x.skills.get(act.skill)).map_or(0, |s| s.parts.len());
        if failed {
            self.end_skill(a, SkillResult::Failure, None);
        } else if act.part + 1 < nparts {
            // A hand-over: the part's last motion ends here, and the next part starts from
            // rest (a descent left running past Insert's `ok` would push on into the next
            // part's start).
            self.command(a, RobotCommand::Idle);
            let Some(act) = self.arms.get(a).and_then(|x| x.active.as_ref()) else { return };
            let (skill, part, start) = (act.skill, act.part + 1, act.skill_start);
            let (i, r) = (act.interrupts, act.retry_count);
            let mut next = self.new_active(a, skill, part, start, now);
            next.interrupts = i;
            next.retry_count = r;
            if let Some(arm) = self.arms.get_mut(a) {
                arm.active = Some(next);
            }
        } else {
            self.end_skill(a, SkillResult::Success, None);
        }
    }

    /// The error path: stop the arm and enter the failure state, or end the skill.
    pub(super) fn error_path(&mut self, a: usize, cause: Cause, exhausted: Option<usize>, waited: String, now: f64) {
        let it = self.it;
        let Some(act) = self.arms.get(a).and_then(|x| x.active.as_ref()) else { return };
        let (skill_i, part_i, state_i) = (act.skill, act.part, act.state);
        let failure = it.compiled.get(a).and_then(|s| s.get(skill_i)).and_then(|p| p.get(part_i)).and_then(|c| c.failure);
        // A precondition that never holds means the net never started: nothing to recover.
        let started = it.compiled.get(a).and_then(|s| s.get(skill_i)).and_then(|p| p.get(part_i)).and_then(|c| c.states.get(state_i)).is_some_and(|s| s.kind != StateKind::Initial);
        let recover = started && !act.recovering && failure.is_some_and(|f| f != state_i);
        let part = it.program.arms.get(a).and_then(|x| x.skills.get(skill_i)).and_then(|s| s.parts.get(part_i));
        let name = |i: usize| part.and_then(|p| p.net.states.get(i)).map_or("?".to_string(), |s| s.name.clone());
        let recovery = match failure {
            Some(f) if recover => format!("the arm stopped and the net took its failure path through `{}`", name(f)),
            _ => "no failure path is left: the arm stopped and the run ends".to_string(),
        };
        let mut label = self.skill_label(a, skill_i);
        if part.is_some_and(|_| it.program.arms.get(a).and_then(|x| x.skills.get(skill_i)).is_some_and(|s| s.parts.len() > 1)) {
            label = format!("{label} ({})", part.map_or("", |p| p.skill.as_str()));
        }
        let state = name(state_i);
        // The plan action the state's part carries out (a composite's parts follow its
        // actions in order; an inserted transfer has none).
        let loc = it
            .program
            .arms
            .get(a)
            .and_then(|x| x.skills.get(skill_i))
            .and_then(|s| s.actions.get(part_i).or(s.actions.first()))
            .map_or_else(Span::default, |ac| ac.span);
        let err = match cause {
            Cause::Timeout => InterpError::StateTimeout { skill: label, state, budget: act.budget, time: now, recovery, waited: waited_for(&waited), location: loc },
            Cause::MotionEnded => {
                let outcome = match act.motion_end.map(|x| x.1) {
                    Some(MotionOutcome::Collision) => "collision",
                    Some(MotionOutcome::ProtectiveStop) => "protective stop",
                    _ => "goal reached",
                };
                InterpError::MotionEnded { skill: label, state, outcome: outcome.into(), time: now, recovery, waited: waited_for(&waited), location: loc }
            }
            Cause::RetryBound => {
                let t = exhausted.and_then(|i| part.and_then(|p| p.net.transitions.get(i)));
                let transition = t.map_or("?".to_string(), |t| t.label.clone().unwrap_or_else(|| format!("{}->{}", name(t.from), name(t.to))));
                InterpError::RetryBound { skill: label, transition, max: t.and_then(|t| t.max_retries).unwrap_or(0), time: now, recovery, location: loc }
            }
            Cause::SensorDropout => {
                let duration = act.dropout_since.map_or(0.0, |t0| now - t0);
                InterpError::SensorDropout { skill: label, state, duration, time: now, recovery, location: loc }
            }
        };
        self.errors.push(err.clone());
        self.command(a, RobotCommand::Idle);
        match failure {
            Some(f) if recover => {
                if let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.as_mut()) {
                    act.recovering = true;
                    act.error = Some(err);
                }
                self.enter(a, f, now);
            }
            _ => self.end_skill(a, SkillResult::Error, Some(err)),
        }
    }

    pub(super) fn report(&self, a: usize, skill_i: usize, start: f64, end: f64, result: SkillResult) -> Option<SkillReport> {
        skill_report(self.program(), a, skill_i, start, end, result)
    }

    /// Ends the active skill of arm `a`.
    pub(super) fn end_skill(&mut self, a: usize, result: SkillResult, error: Option<InterpError>) {
        let now = self.ctl.time();
        let Some(act) = self.arms.get_mut(a).and_then(|x| x.active.take()) else { return };
        if let Some(arm) = self.arms.get_mut(a) {
            arm.next = act.skill + 1;
        }
        let Some(mut rep) = self.report(a, act.skill, act.skill_start, now, result) else { return };
        rep.goal = act.goal;
        rep.interrupts = act.interrupts;
        rep.retries = act.retry_count;
        rep.error = error.or(act.error);
        if result != SkillResult::Success {
            self.stop = true;
        }
        self.trace.skill_finished(&rep);
        if let Some(slot) = self.reports.get_mut(a).and_then(|v| v.get_mut(act.skill)) {
            *slot = Some(rep);
        }
    }

    /// Stops every arm that still runs a skill.
    pub(super) fn stop_all(&mut self) {
        for a in 0..self.arms.len() {
            if self.arms.get(a).is_some_and(|x| x.active.is_some()) {
                if let Some(unit) = self.arms.get(a).map(|x| x.unit) {
                    let _ = self.ctl.command(unit, RobotCommand::Idle);
                }
                self.end_skill(a, SkillResult::Stopped, None);
            }
        }
    }
}
