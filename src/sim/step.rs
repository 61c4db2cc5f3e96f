//! The [`Controller`] interface of the [`Simulator`]: commands, tares and one control
//! cycle of every arm (motion, contacts, joints, sensor, events).

#[allow(clippy::wildcard_imports)]
use super::*;

impl Controller for Simulator {
    fn units(&self) -> &[String] {
        &self.units
    }

    fn cycle(&self) -> f64 {
        self.config.cycle
    }

    fn time(&self) -> f64 {
        self.cycle as f64 * self.config.cycle
    }

    fn set_task_frame(&mut self, unit: UnitId, frame: Isometry3<f64>) -> Result<(), ControllerError> {
        let finite = frame.translation.vector.iter().chain(frame.rotation.coords.iter()).all(|v| v.is_finite());
        let a = self.arms.get_mut(unit.0).ok_or(ControllerError::UnknownUnit { unit: unit.0, location: Default::default() })?;
        if !finite {
            return Err(ControllerError::InvalidFrame { unit: unit.0, location: Default::default() });
        }
        a.arm.set_task_frame(frame);
        Ok(())
    }

    fn tare(&mut self, unit: UnitId) -> Result<(), ControllerError> {
        let a = self.arms.get_mut(unit.0).ok_or(ControllerError::UnknownUnit { unit: unit.0, location: Default::default() })?;
        // The readings so far are of cycles before the next command starts (commands
        // start after the link latency): the tare sees the arm at rest.
        a.source.tare();
        self.tares += 1;
        Ok(())
    }

    fn command(&mut self, unit: UnitId, command: RobotCommand) -> Result<CommandId, ControllerError> {
        if unit.0 >= self.arms.len() {
            return Err(ControllerError::UnknownUnit { unit: unit.0, location: Default::default() });
        }
        Simulator::validate_command(&command)?;
        let id = CommandId(self.next_command);
        self.next_command += 1;
        let at = self.cycle + 1 + self.latency_now();
        self.downlink.push_back((at, unit.0, id, command));
        Ok(id)
    }

    fn step(&mut self) -> Result<(), ControllerError> {
        let mut unreachable: Option<ControllerError> = None;
        self.cycle += 1;
        let dt = self.config.cycle;
        let time = self.time();
        // Commands whose downlink delay has passed start now, in issue order.
        while self.downlink.front().is_some_and(|(at, ..)| *at <= self.cycle) {
            if let Some((_, i, id, cmd)) = self.downlink.pop_front() {
                self.start(i, id, cmd);
            }
        }
        for i in 0..self.arms.len() {
            // Gripper.
            let gstep = self.arms.get_mut(i).map(|a| a.gripper.step(dt)).unwrap_or(GripperStep::Busy);
            match gstep {
                GripperStep::Busy => {}
                GripperStep::Closed(id) => {
                    let got = match self.arms.get(i).and_then(|a| a.gripper.holding) {
                        Some(h) => Some(h),
                        None => self.grasp(i),
                    };
                    if let Some(a) = self.arms.get_mut(i) {
                        a.gripper.holding = got;
                    }
                    let holding = got.and_then(|h| self.parts.get(h)).map(|p| p.name.clone());
                    self.emit(ControllerEvent::ToolFinished { unit: UnitId(i), command: id, closed: true, holding, time });
                }
                GripperStep::Opened(id) => {
                    if let Some(h) = self.arms.get_mut(i).and_then(|a| a.gripper.holding.take()) {
                        self.release(h);
                    }
                    self.emit(ControllerEvent::ToolFinished { unit: UnitId(i), command: id, closed: false, holding: None, time });
                }
            }
            // Motion.
            let reached = match self.arms.get_mut(i) {
                Some(a) => {
                    let m = a.measured;
                    a.arm.advance(dt, &m)
                }
                None => false,
            };
            // Joints follow the TCP; a pose they cannot reach stops the arm where it was.
            if let Some(a) = self.arms.get_mut(i) {
                if let Some(j) = a.joints.as_mut() {
                    if let Err(reason) = j.track(&a.arm.tcp, dt) {
                        let wanted = controller::iso_to_pose(&a.arm.tcp);
                        a.arm.tcp = j.tcp();
                        a.arm.velocity = Vector3::zeros();
                        a.arm.activity = Activity::Hold;
                        a.arm.command = None;
                        if unreachable.is_none() {
                            unreachable = Some(ControllerError::Unreachable {
                                unit: a.arm.name.clone(),
                                pose: format_pose(&wanted),
                                reason: reason.to_string(),
                                time,
                                location: Default::default(),
                            });
                        }
                    }
                }
            }
            let (wrench, info) = self.contacts(i);
            let fmag = (wrench[0] * wrench[0] + wrench[1] * wrench[1] + wrench[2] * wrench[2]).sqrt();
            let mut finished: Option<(CommandId, MotionOutcome)> = None;
            if let Some(a) = self.arms.get_mut(i) {
                let cmd = a.arm.command;
                let moving = !matches!(a.arm.activity, Activity::Hold);
                // Motion supervision stops a motion that pushes harder than the limit; one
                // that relieves the contact (a retraction) may go on.
                let before = a.contact.wrench;
                let fmag_before = (before[0] * before[0] + before[1] * before[1] + before[2] * before[2]).sqrt();
                a.contact = info;
                if moving && fmag > a.arm.limits.protective_force && fmag >= fmag_before {
                    a.arm.activity = Activity::Hold;
                    finished = cmd.map(|c| (c, MotionOutcome::ProtectiveStop));
                } else {
                    let mut next: Option<Activity> = None;
                    match &a.arm.activity {
                        Activity::Linear { motion, until_contact: Some((limit, retract, speed)) } if fmag > *limit => {
                            // First-aid retraction back along the path (thesis 11.4.1).
                            let here = a.arm.tcp;
                            let back = motion.from.translation.vector - here.translation.vector;
                            let dist = back.norm().min(*retract);
                            let goal = if back.norm() > 1e-9 {
                                Isometry3::from_parts(
                                    Translation3::from(here.translation.vector + back.normalize() * dist),
                                    here.rotation,
                                )
                            } else {
                                here
                            };
                            next = Some(Activity::Retract(LinearMove::new(here, goal, *speed, &a.arm.limits)));
                        }
                        Activity::Retract(_) if reached => {
                            next = Some(Activity::Hold);
                            finished = cmd.map(|c| (c, MotionOutcome::Collision));
                        }
                        Activity::Linear { .. } | Activity::Force(_) | Activity::Spiral(_) if reached => {
                            next = Some(Activity::Hold);
                            finished = cmd.map(|c| (c, MotionOutcome::Reached));
                        }
                        _ => {}
                    }
                    if let Some(n) = next {
                        a.arm.activity = n;
                    }
                }
                if finished.is_some() {
                    a.arm.command = None;
                }
            }
            if let Some((command, outcome)) = finished {
                self.emit(ControllerEvent::MotionFinished { unit: UnitId(i), command, outcome, time });
            }
            // Sensing: the joint sample of the real arm, then the force source.
            let reading = match self.arms.get_mut(i) {
                Some(a) => {
                    // The real arm's torques (a full RNEA) are only worth computing for a
                    // source that estimates from them or for the joint log; the F/T sensor
                    // reads the wrench directly, and tracking alone already checks reach.
                    let wants_torques = a.log.is_some() || a.source.needs_joints();
                    let logging = a.log.as_ref().is_some_and(|l| l.len() < MAX_LOG_SAMPLES);
                    let external = match a.joints.as_mut().filter(|_| wants_torques) {
                        Some(j) => {
                            let external = j.external_wrench(&wrench);
                            j.measure(time, &external, logging);
                            Some(external)
                        }
                        None => None,
                    };
                    let measured = a.joints.as_ref().filter(|_| external.is_some());
                    if let (Some(log), Some(apart), Some(external)) = (a.log.as_mut().filter(|_| logging), measured.and_then(|j| j.logged()), external) {
                        log.push((*apart, external));
                    }
                    let input = ForceInput {
                        time,
                        unit: UnitId(i),
                        tcp: a.arm.tcp,
                        velocity: [a.arm.velocity.x, a.arm.velocity.y, a.arm.velocity.z],
                        contact: wrench,
                        joints: measured.map(|j| j.sample()),
                        jacobian: measured.and_then(|j| j.jacobian().map(|jac| (j.chain(), jac))),
                    };
                    a.source.measure(&input)
                }
                None => Some(wrench),
            };
            let (reading, valid) = self.apply_sensor_faults(i, reading);
            let sample = self.make_sample(i, reading, valid);
            if let Some(a) = self.arms.get_mut(i) {
                a.measured = [sample.state[6], sample.state[7], sample.state[8], sample.state[9], sample.state[10], sample.state[11]];
            }
            let at = (self.cycle + self.latency_now()).max(self.last_delivery);
            self.last_delivery = at;
            self.uplink.push_back((at, Packet::Sample(sample)));
        }
        // Deliver what has arrived.
        while self.uplink.front().is_some_and(|(at, _)| *at <= self.cycle) {
            match self.uplink.pop_front() {
                Some((_, Packet::Sample(s))) => {
                    if let Some(slot) = self.latest.get_mut(s.unit.0) {
                        *slot = Some(s);
                    }
                }
                Some((_, Packet::Event(e))) => self.events.push_back(e),
                None => break,
            }
        }
        match unreachable {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    fn sample(&self, unit: UnitId) -> Option<Sample> {
        self.latest.get(unit.0).copied().flatten()
    }

    fn poll_event(&mut self) -> Option<ControllerEvent> {
        self.events.pop_front()
    }
}
