//! Building a [`Simulator`] from its configuration and scene: the arms with their
//! grippers, force sources and joint models, and the run-time parts, fixtures, slots,
//! surfaces and latches.

#[allow(clippy::wildcard_imports)]
use super::*;

impl Simulator {
    /// Builds a simulator for `scene` with `config` (whose faults are joined by the scene's).
    /// Returns every problem found in either.
    pub fn new(config: SimConfig, scene: &Scene) -> Result<Simulator, Vec<SimError>> {
        let mut errs = config.validate();
        errs.extend(scene.validate());
        let part_index = |n: &str| scene.parts.iter().position(|p| p.name.get_ref() == n);
        let fixture_index = |n: &str| scene.fixtures.iter().position(|p| p.name.get_ref() == n);
        let latch_names: Vec<&str> = scene.latches.iter().map(|l| l.name.get_ref().as_str()).collect();
        let part_names: Vec<&str> = scene.parts.iter().map(|l| l.name.get_ref().as_str()).collect();
        let units: Vec<String> = config.arms.iter().map(|a| a.name.clone()).collect();
        let mut faults = config.faults.clone();
        faults.extend(scene.faults.iter().map(|f| f.get_ref().clone()));
        for f in &config.faults {
            let bad = |reason: String| SimError::InvalidFault { spec: f.kind().to_string(), reason, location: Default::default() };
            match f {
                Fault::TiltedPart { part, .. } | Fault::MissingPart { part } if part_index(part).is_none() => {
                    errs.push(bad(format!("no part `{part}`{}", scene::did_you_mean_or_list(part, &part_names))));
                }
                Fault::StiffLatch { latch, .. } if !latch_names.contains(&latch.as_str()) => {
                    errs.push(bad(format!("no latch `{latch}`{}", scene::did_you_mean_or_list(latch, &latch_names))));
                }
                Fault::HoleOffset { hole, .. } if scene.hole(hole).is_none() => {
                    errs.push(bad(format!("no hole `{hole}`{}", scene::did_you_mean_or_list(hole, &scene.hole_names()))));
                }
                _ => {}
            }
        }
        errs.extend(turning::Turning::fault_errors(scene, &config.faults));
        for f in &faults {
            if let Fault::NoiseSpikes { unit: Some(u), .. } | Fault::SensorDropout { unit: Some(u), .. } = f {
                if !units.contains(u) {
                    let names: Vec<&str> = units.iter().map(String::as_str).collect();
                    errs.push(SimError::InvalidFault {
                        spec: f.kind().to_string(),
                        reason: format!("no arm `{u}`{}", scene::did_you_mean_or_list(u, &names)),
                        location: Default::default(),
                    });
                }
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }

        let mut parts: Vec<PartRt> = scene
            .parts
            .iter()
            .map(|p| PartRt {
                name: p.name.get_ref().clone(),
                size: p.size,
                pos: v3(p.position),
                parent: None,
                grasp: p.grasp.map(v3).unwrap_or(Vector3::new(0.0, 0.0, p.size[2])),
                tilt: p.tilt,
                held_by: None,
                hold_offset: Vector3::zeros(),
                present: true,
                jam: None,
                in_hole: None,
                hold_heading: 0.0,
            })
            .collect();
        let placed = |name: &toml::Spanned<String>, pos: [f64; 3], on: &Option<toml::Spanned<String>>| Placed {
            name: name.get_ref().clone(),
            pos: v3(pos),
            parent: on.as_ref().and_then(|o| part_index(o.get_ref())),
        };
        let fixtures: Vec<FixtureRt> = scene
            .fixtures
            .iter()
            .map(|f| FixtureRt {
                at: placed(&f.name, f.position, &f.on),
                carries: f.parts.iter().filter_map(|p| part_index(p.get_ref())).collect(),
                radius: f.radius,
                stiffness: f.stiffness,
                damping: f.damping,
            })
            .collect();
        // A part on a fixture sits on its surface (and rides with the fixture's part).
        for (i, p) in scene.parts.iter().enumerate() {
            if let Some(fi) = p.on.as_ref().and_then(|o| fixture_index(o.get_ref())) {
                if let (Some(fx), Some(part)) = (fixtures.get(fi), parts.get_mut(i)) {
                    part.pos += fx.at.pos;
                    part.parent = fx.at.parent;
                }
            }
        }
        let slots = scene
            .slots
            .iter()
            .map(|s| SlotRt {
                at: placed(&s.name, s.position, &s.on),
                opening: s.opening,
                params: SlotParams {
                    depth: s.depth,
                    mu: s.friction,
                    wall_stiffness: s.wall_stiffness,
                    grasp_stiffness: s.grasp_stiffness,
                    ground_stiffness: s.ground_stiffness,
                    jam_stiffness: s.jam_stiffness,
                    damping: s.damping,
                    push_limit: s.push_limit,
                },
                capture: None,
            })
            .collect::<Vec<_>>();
        let (slots, surfaces) = surface_slots(scene, slots, &part_index);
        let mut latches: Vec<LatchRt> = scene
            .latches
            .iter()
            .map(|l| {
                let params = l.params();
                LatchRt {
                    at: placed(&l.name, l.position, &l.on),
                    radius: l.radius,
                    params,
                    seat: l.seat.unwrap_or(params.travel() + 0.5),
                    seat_stiffness: l.seat_stiffness,
                    snapped: false,
                }
            })
            .collect();
        let turning = turning::Turning::new(scene, &faults, &part_index, &placed);
        let walls = scene
            .walls
            .iter()
            .map(|w| {
                let n = v3(w.normal).normalize();
                Wall { point: w.point, normal: [n.x, n.y, n.z], stiffness: w.stiffness, damping: w.damping }
            })
            .collect();
        let mut slots = slots;
        for f in &faults {
            match f {
                Fault::HoleOffset { hole, offset } => {
                    if let Some(s) = slots.iter_mut().find(|s| s.capture.is_some() && &s.at.name == hole) {
                        s.at.pos.x += offset[0];
                        s.at.pos.y += offset[1];
                    }
                }
                Fault::TiltedPart { part, tilt } => {
                    if let Some(p) = parts.iter_mut().find(|p| &p.name == part) {
                        p.tilt[0] += tilt[0];
                        p.tilt[1] += tilt[1];
                    }
                }
                Fault::MissingPart { part } => {
                    if let Some(p) = parts.iter_mut().find(|p| &p.name == part) {
                        p.present = false;
                    }
                }
                Fault::StiffLatch { latch, factor } => {
                    if let Some(l) = latches.iter_mut().find(|l| &l.at.name == latch) {
                        l.params.e *= factor;
                    }
                }
                _ => {}
            }
        }
        let mut joint_arms = Vec::with_capacity(config.arms.len());
        for (i, a) in config.arms.iter().enumerate() {
            let Some(jc) = config.joints.iter().find(|j| j.unit == a.name) else {
                joint_arms.push(None);
                continue;
            };
            let noise_seed = config.seed.wrapping_mul(0x9e37_79b9_7f4a_7c15).wrapping_add(i as u64 + 1);
            match JointArm::new(jc.clone(), &pose_to_iso(&a.start), noise_seed) {
                Ok(j) => joint_arms.push(Some(j)),
                Err(reason) => errs.push(SimError::Unreachable {
                    arm: a.name.clone(),
                    pose: format_pose(&a.start),
                    reason: reason.to_string(),
                    location: Default::default(),
                }),
            }
        }
        if !errs.is_empty() {
            return Err(errs);
        }
        let arms = config
            .arms
            .iter()
            .zip(joint_arms)
            .enumerate()
            .map(|(i, (a, joints))| ArmRt {
                arm: Arm {
                    name: a.name.clone(),
                    tcp: pose_to_iso(&a.start),
                    velocity: Vector3::zeros(),
                    home: pose_to_iso(&a.home),
                    task_frame: Isometry3::identity(),
                    limits: a.limits,
                    activity: Activity::Hold,
                    command: None,
                    rz: a.start[5],
                },
                gripper: Gripper::new(a.gripper),
                source: Box::new(FtSensor::new(
                    config.seed.wrapping_add(i as u64 + 1),
                    config.force_noise,
                    config.torque_noise,
                )),
                contact: ContactInfo::default(),
                last_wrench: [0.0; 6],
                measured: [0.0; 6],
                joints,
                log: None,
                pose_cache: None,
            })
            .collect::<Vec<_>>();
        let n = arms.len();
        let mut sim = Simulator {
            fault_rng: ChaCha8Rng::seed_from_u64(config.seed ^ 0x5eed_fa17),
            config,
            units,
            arms,
            parts,
            fixtures,
            slots,
            latches,
            walls,
            surfaces,
            turning,
            faults,
            cycle: 0,
            tares: 0,
            next_command: 1,
            downlink: VecDeque::new(),
            uplink: VecDeque::new(),
            last_delivery: 0,
            latest: vec![None; n],
            events: VecDeque::new(),
        };
        // Samples exist from time zero, so the interpreter can read the start state.
        for i in 0..n {
            let s = sim.make_sample(i, [0.0; 6], true);
            sim.latest[i] = Some(s);
        }
        Ok(sim)
    }
}

/// The scene's surfaces at run time, their holes appended to `slots` as slots with a capture
/// region (the slot model of eq. 8.1 inside the hole, opening = diameter along x and y).
pub(super) fn surface_slots(scene: &Scene, mut slots: Vec<SlotRt>, part_index: &dyn Fn(&str) -> Option<usize>) -> (Vec<SlotRt>, Vec<SurfaceRt>) {
    let mut surfaces = Vec::with_capacity(scene.surfaces.len());
    for s in &scene.surfaces {
        let parent = s.on.as_ref().and_then(|o| part_index(o.get_ref()));
        let first = slots.len();
        for h in &s.holes {
            slots.push(SlotRt {
                at: Placed {
                    name: h.name.get_ref().clone(),
                    pos: Vector3::new(s.position[0] + h.position[0], s.position[1] + h.position[1], s.position[2]),
                    parent,
                },
                opening: [h.diameter, h.diameter],
                params: SlotParams {
                    depth: h.depth,
                    mu: h.friction,
                    wall_stiffness: h.wall_stiffness,
                    grasp_stiffness: h.grasp_stiffness,
                    ground_stiffness: h.ground_stiffness,
                    jam_stiffness: h.jam_stiffness,
                    damping: s.damping,
                    push_limit: h.push_limit,
                },
                capture: Some((h.diameter, h.chamfer)),
            });
        }
        surfaces.push(SurfaceRt {
            at: Placed { name: s.name.get_ref().clone(), pos: v3(s.position), parent },
            size: s.size,
            params: surface::SurfaceParams { stiffness: s.stiffness, damping: s.damping, mu: s.friction },
            holes: first..slots.len(),
        });
    }
    (slots, surfaces)
}
