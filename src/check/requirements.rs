//! What a skill asks of the cell: a condition on forces or torques needs the sensor that
//! measures them among the skill's `requires`, or the linker selects the skill for an arm
//! that cannot supervise it. A composite is selected by its own `requires`, so it must
//! cover what the conditions of all its parts need.

use super::{CheckError, Cx};
use crate::dims::Quantity;
use crate::ir::{Part, SkillTemplate};
use crate::span::Span;

/// The sensors the conditions of `part` read, each with the first condition reading it.
fn sensors_read(part: &Part) -> Vec<(&'static str, Span)> {
    let mut found: Vec<(&'static str, Span)> = Vec::new();
    for rule in &part.r2_2 {
        for c in &rule.conditions {
            for d in c.select.dims.iter() {
                let sensor = match d.quantity() {
                    Quantity::Force => "force",
                    Quantity::Torque => "torque",
                    _ => continue,
                };
                if !found.iter().any(|(s, _)| *s == sensor) {
                    found.push((sensor, c.select.span));
                }
            }
        }
    }
    found
}

fn requires(skill: &SkillTemplate, sensor: &str) -> bool {
    skill.meta.sensors.iter().any(|s| s.value == sensor)
}

/// A primitive's conditions against its own `requires`.
pub(super) fn check(cx: &Cx, out: &mut Vec<CheckError>) {
    for (sensor, at) in sensors_read(cx.part) {
        if !requires(cx.skill, sensor) {
            out.push(CheckError::ConditionWithoutSensor {
                sensor,
                skill: cx.skill.name.clone(),
                part: None,
                location: at,
                requires: Some(cx.skill.meta.sensors.first().map_or(cx.skill.name_span, |s| s.span)),
            });
        }
    }
}

/// A composite's `requires` against the conditions of every part; reported at the
/// composite, in the user's file.
pub(super) fn composite(skill: &SkillTemplate, out: &mut Vec<CheckError>) {
    let mut reported: Vec<&str> = Vec::new();
    for part in &skill.parts {
        for (sensor, _) in sensors_read(part) {
            if !requires(skill, sensor) && !reported.contains(&sensor) {
                reported.push(sensor);
                let at = skill.meta.sensors.first().map_or(skill.name_span, |s| s.span);
                out.push(CheckError::ConditionWithoutSensor {
                    sensor,
                    skill: skill.name.clone(),
                    part: Some(part.skill.clone()),
                    location: at,
                    requires: None,
                });
            }
        }
    }
}
