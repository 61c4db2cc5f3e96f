//! What the simulated arms do to the world: grasping and releasing parts, and the contact
//! wrench each arm feels from slots, surfaces, fixtures, walls and latches.

#[allow(clippy::wildcard_imports)]
use super::*;

impl Simulator {
    /// Closes the gripper of arm `i` on the nearest part within reach.
    pub(super) fn grasp(&mut self, i: usize) -> Option<usize> {
        let tcp = self.arms.get(i)?.arm.tcp.translation.vector;
        let tol = self.arms.get(i)?.gripper.config.grasp_tolerance;
        let best = (0..self.parts.len())
            .filter(|&p| self.parts.get(p).is_some_and(|q| q.present && q.held_by.is_none()))
            .map(|p| {
                let g = self.part_world(p) + self.parts.get(p).map(|q| q.grasp).unwrap_or_default();
                (p, (g - tcp).norm())
            })
            .filter(|(_, d)| *d <= tol)
            .min_by(|a, b| a.1.total_cmp(&b.1))?
            .0;
        let world = self.part_world(best);
        let hold_heading = self.arms.get(i).map_or(0.0, |a| turning::heading(&a.arm.tcp));
        self.turning_grasped(best);
        let part = self.parts.get_mut(best)?;
        part.parent = None;
        part.pos = world;
        part.jam = None;
        part.in_hole = None;
        part.held_by = Some(i);
        part.hold_offset = world - tcp;
        part.hold_heading = hold_heading;
        Some(best)
    }

    /// Releases part `p`: into the bottom of the slot it is in, onto the fixture below it,
    /// or (with nothing below) it stays where it was let go.
    pub(super) fn release(&mut self, p: usize) {
        let world = self.part_world(p);
        let Some(part) = self.parts.get(p) else { return };
        let size = part.size;
        let jam = part.jam;
        // A thread's or bayonet's part rests on it first.
        let mut rest: Option<(Vector3<f64>, Option<usize>)> = self.turning_rest(p, world);
        if let (Some(j), None) = (jam, rest) {
            if let Some(s) = self.slots.get(j.slot) {
                let mouth = self.placed_world(&s.at);
                let bottom = Vector3::new(world.x, world.y, mouth.z - j.depth);
                rest = Some((bottom, s.at.parent));
            }
        }
        if rest.is_none() {
            for s in &self.slots {
                if !self.placed_active(&s.at) || s.at.parent == Some(p) || self.is_ancestor(p, s.at.parent) {
                    continue;
                }
                let mouth = self.placed_world(&s.at);
                let rel = world - mouth;
                if rel.z < 0.0 && rel.x.abs() <= 0.5 * (s.opening[0] + size[0]) && rel.y.abs() <= 0.5 * (s.opening[1] + size[1]) {
                    // Guided by the walls, the part drops to the bottom, centred.
                    rest = Some((Vector3::new(mouth.x, mouth.y, mouth.z - s.params.depth), s.at.parent));
                    break;
                }
            }
        }
        if rest.is_none() {
            // The highest surface under the part within 10 mm of its bottom takes it.
            let mut best: Option<(f64, Option<usize>)> = None;
            for f in &self.fixtures {
                if !self.fixture_takes(f, p) {
                    continue;
                }
                let surf = self.placed_world(&f.at);
                let rel = world - surf;
                if (rel.x * rel.x + rel.y * rel.y).sqrt() <= f.radius
                    && rel.z > -10.0
                    && rel.z < 10.0
                    && best.is_none_or(|(z, _)| surf.z > z)
                {
                    best = Some((surf.z, f.at.parent));
                }
            }
            rest = best.map(|(z, parent)| (Vector3::new(world.x, world.y, z), parent));
        }
        let (pos, parent) = rest.unwrap_or((world, None));
        let parent_world = parent.map(|q| self.part_world(q)).unwrap_or_default();
        if let Some(part) = self.parts.get_mut(p) {
            part.held_by = None;
            part.parent = parent;
            part.pos = pos - parent_world;
        }
    }

    /// Contact wrench (base frame, robot applied) and what produced it, for arm `i`.
    pub(super) fn contacts(&mut self, i: usize) -> (Wrench, ContactInfo) {
        let mut info = ContactInfo::default();
        let mut f = Vector3::zeros();
        let Some(a) = self.arms.get(i) else { return ([0.0; 6], info) };
        let tcp = a.arm.tcp.translation.vector;
        let vel = a.arm.velocity;
        let holding = a.gripper.holding.filter(|&h| self.parts.get(h).is_some_and(|p| p.present));
        let mut new_jam: Option<(usize, Option<Jam>)> = None;
        let mut hole_now: Option<usize> = None;
        if let Some(h) = holding {
            // Copy what the contact models need; the part itself is updated at the end.
            let part = self.parts.get(h).map(|p| HeldPart { hold_offset: p.hold_offset, size: p.size, tilt: p.tilt, jam: p.jam, in_hole: p.in_hole });
            if let Some(part) = part {
                let bottom = tcp + part.hold_offset;
                // The geometric test first (it rejects most features, and both tests are
                // pure), then whether the feature takes contacts at all.
                for (si, s) in self.slots.iter().enumerate() {
                    let mouth = self.placed_world(&s.at);
                    let rel = bottom - mouth;
                    let depth = -rel.z;
                    let inside = depth > 0.0
                        && depth < s.params.depth + part.size[2]
                        && rel.x.abs() < 0.5 * (s.opening[0] + part.size[0])
                        && rel.y.abs() < 0.5 * (s.opening[1] + part.size[1]);
                    if !inside || !self.placed_active(&s.at) || self.is_ancestor(h, s.at.parent) {
                        continue;
                    }
                    if let Some((diameter, chamfer)) = s.capture {
                        // A surface's hole takes the peg once its axis is captured; until
                        // then the surface around the hole carries it.
                        if part.in_hole != Some(si) && !surface::captured([rel.x, rel.y], diameter, [part.size[0], part.size[1]], chamfer) {
                            continue;
                        }
                        hole_now = Some(si);
                    }
                    info.slot = Some(si);
                    info.depth = depth;
                    if let Some(j) = part.jam.filter(|j| j.slot == si) {
                        let excess = depth - j.depth;
                        if excess >= -0.05 {
                            // Stuck: the arm compresses the grasp; the wedge forces grow
                            // in proportion with the push.
                            let axial = j.axial - s.params.jam_stiffness * excess.max(0.0);
                            let scale = if j.axial.abs() > 1e-9 { axial / j.axial } else { 1.0 };
                            f += Vector3::new(j.lateral[0] * scale, j.lateral[1] * scale, axial);
                            info.slot_state = ContactState::Jammed;
                            break;
                        }
                        new_jam = Some((h, None));
                    }
                    let over = depth - s.params.depth;
                    let ground = spring_damper(over, -vel.z, s.params.ground_stiffness, s.params.damping);
                    let inserting = vel.z <= 1e-9;
                    let tx = part.tilt[1].to_radians(); // about y leans the top towards +x
                    let ty = -part.tilt[0].to_radians(); // about x leans the top towards -y
                    let gx = AxisGeometry { part_width: part.size[0], opening: s.opening[0], offset: rel.x, tilt: tx };
                    let gy = AxisGeometry { part_width: part.size[1], opening: s.opening[1], offset: rel.y, tilt: ty };
                    let cx: AxisContact = slot_axis(&gx, depth, ground, inserting, &s.params);
                    let cy: AxisContact = slot_axis(&gy, depth, ground, inserting, &s.params);
                    // Both axes carry the bottom reaction in their axial force; count it once.
                    let fz = cx.axial + cy.axial + ground * ty.cos();
                    f += Vector3::new(cx.lateral, cy.lateral, fz);
                    info.slot_state = cx.state.max(cy.state);
                    info.ground |= ground > 0.0;
                    if info.slot_state == ContactState::Jammed {
                        new_jam = Some((h, Some(Jam { slot: si, depth, axial: fz, lateral: [cx.lateral, cy.lateral] })));
                    }
                    break;
                }
                for fx in &self.fixtures {
                    let surf = self.placed_world(&fx.at);
                    let rel = bottom - surf;
                    if (rel.x * rel.x + rel.y * rel.y).sqrt() <= fx.radius && rel.z < 0.0 && rel.z > -part.size[2] && self.fixture_takes(fx, h) {
                        let g = spring_damper(-rel.z, -vel.z, fx.stiffness, fx.damping);
                        f.z -= g;
                        info.ground |= g > 0.0;
                    }
                }
                for w in &self.walls {
                    let wf = w.force([bottom.x, bottom.y, bottom.z], [vel.x, vel.y, vel.z]);
                    f += v3(wf);
                }
                for s in &self.surfaces {
                    if hole_now.is_some_and(|si| s.holes.contains(&si)) || !self.placed_active(&s.at) || self.is_ancestor(h, s.at.parent) {
                        continue;
                    }
                    let rel = bottom - self.placed_world(&s.at);
                    if surface::over([rel.x, rel.y, rel.z], s.size, [part.size[0], part.size[1]], part.size[2]) {
                        let sf = surface::surface_force(-rel.z, [vel.x, vel.y, vel.z], &s.params);
                        f += v3(sf);
                        info.ground |= sf[2] < 0.0;
                    }
                }
            }
        }
        // The pusher (the TCP) on latches.
        let mut snapped = Vec::new();
        for (li, l) in self.latches.iter().enumerate() {
            let top = self.placed_world(&l.at);
            let rel = tcp - top;
            if (rel.x * rel.x + rel.y * rel.y).sqrt() > l.radius || rel.z >= 0.0 || !self.placed_active(&l.at) {
                continue;
            }
            let z = -rel.z;
            let mut push = 0.0;
            if !l.snapped {
                if z > l.params.travel() {
                    snapped.push(li);
                } else {
                    push += l.params.force(z);
                }
            }
            if z > l.seat {
                push += spring_damper(z - l.seat, -vel.z, l.seat_stiffness, 0.0);
                info.ground = true;
            }
            f.z -= push;
            info.latch = Some((li, z));
        }
        for li in snapped {
            if let Some(l) = self.latches.get_mut(li) {
                l.snapped = true;
            }
        }
        if holding.is_none() {
            for w in &self.walls {
                f += v3(w.force([tcp.x, tcp.y, tcp.z], [vel.x, vel.y, vel.z]));
            }
        }
        if let Some((h, jam)) = new_jam {
            if let Some(p) = self.parts.get_mut(h) {
                p.jam = jam;
            }
        }
        if let Some(p) = holding.and_then(|h| self.parts.get_mut(h)) {
            p.in_hole = hole_now;
        }
        let held = holding.and_then(|h| self.parts.get(h).map(|p| (h, p.hold_offset, p.tilt, p.hold_heading)));
        let (turn_force, tz) = self.turning_contacts(i, held);
        f += turn_force;
        let w = [f.x, f.y, f.z, 0.0, 0.0, tz];
        info.wrench = w;
        (w, info)
    }
}
