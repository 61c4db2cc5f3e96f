//! The scene file: where the parts and their features are, beside the plan.
//!
//! A scene is TOML. Units are mm, degrees, N, N/mm, N s/mm and seconds; positions are in the
//! robot-base task frame (x forward, y left, z up, table at z = 0) unless a feature is placed
//! `on` a part, in which case its position is relative to that part's bottom centre and it
//! moves with the part. Parts keep the orientation of the base frame (the simulator tracks
//! their position and their tilt in the gripper, not a full orientation). Every table rejects
//! unknown fields.
//!
//! ```toml
//! [sim]                      # all optional; the command line overrides them
//! cycle = 0.004              # control cycle, s
//! latency = 0                # link latency, cycles each way
//! seed = 1                   # noise seed
//! force_noise = 0.02         # F/T noise standard deviation, N
//! torque_noise = 0.002       # Nm
//!
//! [[arm]]                    # optional: overrides the cell's default arm poses and limits
//! name = "ROB_R"
//! home = [350, -300, 250, 180, 0, 0]   # x y z rx ry rz
//! start = [350, -300, 250, 180, 0, 0]  # defaults to home
//! gripper = { close_time = 0.3, open_time = 0.3, grasp_tolerance = 5 }
//! limits = { accel = 1000, protective_force = 150 }
//!
//! [[part]]
//! name = "PCB1"
//! size = [60, 1.6, 40]       # extent along x y z
//! on = "pcb_tray_1"          # a fixture: the part starts on its surface
//! position = [0, 0, 0]       # bottom centre (relative to the fixture surface here)
//! grasp = [0, 0, 40]         # grasp point from the bottom centre, default top centre
//! tilt = [1.0, 0.0]          # tilt in the gripper about x and y, deg
//!
//! [[fixture]]                # a surface a part can rest on (ground contact)
//! name = "pcb_tray_1"
//! position = [500, -250, 20] # surface centre
//! radius = 15                # capture radius in xy
//! stiffness = 20             # N/mm
//! damping = 0.05             # N s/mm
//! on = "Housing"             # optional: a surface of a part
//! parts = ["Cover"]          # optional: only these parts rest on it (default: any)
//!
//! [[slot]]                   # insertion, eq. 8.1
//! name = "slot1"
//! on = "Housing"
//! position = [0, -10, 45]    # centre of the mouth
//! opening = [61, 3.6]        # width along x and y: clearance = (opening - part) / 2
//! depth = 30
//! friction = 0.3
//! wall_stiffness = 20        # N/mm
//! grasp_stiffness = 2        # N/mm, lateral give of the grasp
//! ground_stiffness = 20      # N/mm, bottom contact through the grasp
//! jam_stiffness = 50         # N/mm, axial grasp once jammed
//! damping = 0.05
//! push_limit = 3             # N: two-point friction above this jams
//!
//! [[latch]]                  # snap-fit, eq. 8.2-8.6
//! name = "lgc_latch_left"
//! on = "Light guide cover"
//! position = [-20, 0, 12]    # top of the latch, where the pusher meets it
//! radius = 6                 # capture radius of the pusher in xy
//! a = 5                      # beam width, mm
//! b = 1                      # beam height, mm
//! l = 10                     # beam length, mm
//! l1 = 1                     # bending travel, mm
//! l2 = 0.5                   # deflected travel, mm
//! alpha = 30                 # guidance angle, deg
//! e = 10000                  # modulus, N/mm^2 (10 GPa)
//! mu = 0.3
//! seat = 2.0                 # travel at which the part seats (hard stop), mm
//! seat_stiffness = 50
//!
//! [[wall]]                   # a compliant plane, force = k * penetration + c * rate
//! name = "table"
//! point = [0, 0, 0]
//! normal = [0, 0, 1]
//! stiffness = 100
//! damping = 0.1
//!
//! [[fault]]                  # see `Fault`
//! kind = "tilted_part"
//! part = "PCB2"
//! tilt = [6, 0]
//! ```

use std::collections::HashMap;

use serde::{Deserialize, Serialize};
use toml::Spanned;

use super::arm::ArmLimits;
use super::error::SimError;
use super::fault::Fault;
use super::gripper::GripperConfig;
use super::snapfit::LatchParams;
use crate::controller::Pose;
use crate::span::Span;

/// A scene as read from its file.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Simulator settings.
    #[serde(default)]
    pub sim: SimSection,
    /// Arm overrides.
    #[serde(default, rename = "arm")]
    pub arms: Vec<ArmSpec>,
    /// Parts.
    #[serde(default, rename = "part")]
    pub parts: Vec<PartSpec>,
    /// Fixtures and placement surfaces.
    #[serde(default, rename = "fixture")]
    pub fixtures: Vec<FixtureSpec>,
    /// Insertion slots.
    #[serde(default, rename = "slot")]
    pub slots: Vec<SlotSpec>,
    /// Snap-fit latches.
    #[serde(default, rename = "latch")]
    pub latches: Vec<LatchSpec>,
    /// Walls.
    #[serde(default, rename = "wall")]
    pub walls: Vec<WallSpec>,
    /// Faults to inject.
    #[serde(default, rename = "fault")]
    pub faults: Vec<Spanned<Fault>>,
}

/// `[sim]`: simulator settings (all optional).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimSection {
    /// Control cycle, s.
    pub cycle: Option<f64>,
    /// Link latency, cycles each way.
    pub latency: Option<u32>,
    /// Noise seed.
    pub seed: Option<u64>,
    /// Force noise standard deviation, N.
    pub force_noise: Option<f64>,
    /// Torque noise standard deviation, Nm.
    pub torque_noise: Option<f64>,
}

/// `[[arm]]`: poses and limits of one mechanical unit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// Mechanical unit name.
    pub name: Spanned<String>,
    /// Home pose (base frame).
    pub home: Pose,
    /// Start pose, default home.
    #[serde(default)]
    pub start: Option<Pose>,
    /// Gripper timing.
    #[serde(default)]
    pub gripper: GripperConfig,
    /// Motion limits.
    #[serde(default)]
    pub limits: ArmLimits,
}

fn zero3() -> [f64; 3] {
    [0.0; 3]
}

/// `[[part]]`: a part.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartSpec {
    /// Part name, as in the plan.
    pub name: Spanned<String>,
    /// Extent along x, y, z, mm.
    pub size: [f64; 3],
    /// Bottom centre: base frame, or relative to the fixture surface of `on`.
    #[serde(default = "zero3")]
    pub position: [f64; 3],
    /// The fixture the part starts on.
    #[serde(default)]
    pub on: Option<Spanned<String>>,
    /// Grasp point from the bottom centre, default the top centre.
    #[serde(default)]
    pub grasp: Option<[f64; 3]>,
    /// Tilt in the gripper about x and y, degrees.
    #[serde(default)]
    pub tilt: [f64; 2],
}

fn default_radius() -> f64 {
    10.0
}
fn default_ground() -> f64 {
    20.0
}
fn default_damping() -> f64 {
    0.05
}

/// `[[fixture]]`: a surface a part rests on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FixtureSpec {
    /// Fixture name.
    pub name: Spanned<String>,
    /// Surface centre: base frame, or relative to the bottom centre of part `on`.
    pub position: [f64; 3],
    /// The part this surface belongs to.
    #[serde(default)]
    pub on: Option<Spanned<String>>,
    /// Capture radius in xy, mm.
    #[serde(default = "default_radius")]
    pub radius: f64,
    /// Contact stiffness, N/mm.
    #[serde(default = "default_ground")]
    pub stiffness: f64,
    /// Contact damping, N s/mm.
    #[serde(default = "default_damping")]
    pub damping: f64,
    /// The parts this surface carries; empty means any. A rim that a cover rests on must
    /// not stop the parts that go through it.
    #[serde(default)]
    pub parts: Vec<Spanned<String>>,
}

fn default_mu() -> f64 {
    0.3
}
fn default_wall() -> f64 {
    20.0
}
fn default_grasp() -> f64 {
    2.0
}
fn default_jam() -> f64 {
    50.0
}
fn default_push() -> f64 {
    3.0
}

/// `[[slot]]`: an insertion slot (eq. 8.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SlotSpec {
    /// Slot name.
    pub name: Spanned<String>,
    /// The part the slot is in.
    #[serde(default)]
    pub on: Option<Spanned<String>>,
    /// Centre of the mouth: base frame or relative to the part's bottom centre.
    pub position: [f64; 3],
    /// Opening along x and y, mm.
    pub opening: [f64; 2],
    /// Depth, mm.
    pub depth: f64,
    /// Friction coefficient.
    #[serde(default = "default_mu")]
    pub friction: f64,
    /// Wall contact stiffness, N/mm.
    #[serde(default = "default_wall")]
    pub wall_stiffness: f64,
    /// Lateral grasp stiffness, N/mm.
    #[serde(default = "default_grasp")]
    pub grasp_stiffness: f64,
    /// Bottom contact stiffness, N/mm.
    #[serde(default = "default_ground")]
    pub ground_stiffness: f64,
    /// Axial grasp stiffness when jammed, N/mm.
    #[serde(default = "default_jam")]
    pub jam_stiffness: f64,
    /// Bottom contact damping, N s/mm.
    #[serde(default = "default_damping")]
    pub damping: f64,
    /// Largest two-point friction the push overcomes, N.
    #[serde(default = "default_push")]
    pub push_limit: f64,
}

fn default_latch_radius() -> f64 {
    6.0
}
fn default_seat_k() -> f64 {
    50.0
}

/// `[[latch]]`: a single snap-fit latch (eq. 8.2-8.6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LatchSpec {
    /// Latch name.
    pub name: Spanned<String>,
    /// The part the latch belongs to (active once the part is placed, not while held).
    #[serde(default)]
    pub on: Option<Spanned<String>>,
    /// Top of the latch: base frame or relative to the part's bottom centre.
    pub position: [f64; 3],
    /// Capture radius of the pusher in xy, mm.
    #[serde(default = "default_latch_radius")]
    pub radius: f64,
    /// Beam width, mm.
    pub a: f64,
    /// Beam height, mm.
    pub b: f64,
    /// Beam length, mm.
    pub l: f64,
    /// Bending travel, mm.
    pub l1: f64,
    /// Deflected travel, mm.
    pub l2: f64,
    /// Guidance angle, deg.
    pub alpha: f64,
    /// Modulus of elasticity, N/mm^2.
    pub e: f64,
    /// Friction coefficient.
    #[serde(default = "default_mu")]
    pub mu: f64,
    /// Travel at which the part seats, mm (default L1 + L2 + 0.5).
    #[serde(default)]
    pub seat: Option<f64>,
    /// Seat stiffness, N/mm.
    #[serde(default = "default_seat_k")]
    pub seat_stiffness: f64,
}

impl LatchSpec {
    /// The beam parameters.
    pub fn params(&self) -> LatchParams {
        LatchParams {
            a: self.a,
            b: self.b,
            l: self.l,
            l1: self.l1,
            l2: self.l2,
            alpha_deg: self.alpha,
            e: self.e,
            mu: self.mu,
        }
    }
}

/// `[[wall]]`: a compliant plane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallSpec {
    /// Wall name.
    pub name: Spanned<String>,
    /// A point on the surface.
    pub point: [f64; 3],
    /// Normal into free space (normalized when read).
    pub normal: [f64; 3],
    /// Stiffness, N/mm.
    pub stiffness: f64,
    /// Damping, N s/mm.
    #[serde(default = "default_damping")]
    pub damping: f64,
}

fn span_of<T>(s: &Spanned<T>) -> Span {
    let r = s.span();
    Span::new(r.start, r.end)
}

/// The span of a scene name or reference.
pub fn name_span(s: &Spanned<String>) -> Span {
    span_of(s)
}

impl Scene {
    /// Reads and validates a scene. Returns every problem found.
    pub fn parse(text: &str) -> Result<Scene, Vec<SimError>> {
        let scene: Scene = toml::from_str(text).map_err(|e| {
            let location = e.span().map(|r| Span::new(r.start, r.end)).unwrap_or_default();
            vec![SimError::SceneSyntax { message: e.message().to_string(), location }]
        })?;
        let errors = scene.validate();
        if errors.is_empty() {
            Ok(scene)
        } else {
            Err(errors)
        }
    }

    /// Checks names, references and ranges; returns every problem.
    pub fn validate(&self) -> Vec<SimError> {
        let mut errs = Vec::new();
        unique(&mut errs, "part", self.parts.iter().map(|p| &p.name));
        unique(&mut errs, "fixture", self.fixtures.iter().map(|p| &p.name));
        unique(&mut errs, "slot", self.slots.iter().map(|p| &p.name));
        unique(&mut errs, "latch", self.latches.iter().map(|p| &p.name));
        unique(&mut errs, "wall", self.walls.iter().map(|p| &p.name));
        unique(&mut errs, "arm", self.arms.iter().map(|p| &p.name));
        let parts = Names::new(self.parts.iter().map(|p| p.name.get_ref().as_str()));
        let fixtures = Names::new(self.fixtures.iter().map(|p| p.name.get_ref().as_str()));
        let latches = Names::new(self.latches.iter().map(|p| p.name.get_ref().as_str()));

        if let Some(c) = self.sim.cycle {
            if !(c.is_finite() && c > 0.0 && c <= 1.0) {
                errs.push(SimError::InvalidSetting { what: "cycle", value: c.to_string(), location: Span::default() });
            }
        }
        if let Some(l) = self.sim.latency {
            if l > super::MAX_LATENCY_CYCLES {
                errs.push(SimError::InvalidSetting { what: "latency", value: l.to_string(), location: Span::default() });
            }
        }
        for (what, v) in [("force_noise", self.sim.force_noise), ("torque_noise", self.sim.torque_noise)] {
            if let Some(v) = v {
                if !(v.is_finite() && v >= 0.0) {
                    errs.push(SimError::InvalidSetting { what, value: v.to_string(), location: Span::default() });
                }
            }
        }
        for a in &self.arms {
            let owner = format!("arm `{}`", a.name.get_ref());
            let loc = span_of(&a.name);
            finite_all(&mut errs, "home", &owner, &a.home, loc);
            if let Some(s) = &a.start {
                finite_all(&mut errs, "start", &owner, s, loc);
            }
            for (what, v) in [
                ("gripper close_time", a.gripper.close_time),
                ("gripper open_time", a.gripper.open_time),
                ("gripper grasp_tolerance", a.gripper.grasp_tolerance),
            ] {
                nonneg(&mut errs, what, &owner, v, loc);
            }
            for (what, v) in [
                ("limits accel", a.limits.accel),
                ("limits rot_speed", a.limits.rot_speed),
                ("limits rot_accel", a.limits.rot_accel),
                ("limits protective_force", a.limits.protective_force),
                ("limits admittance", a.limits.admittance),
                ("limits force_tolerance", a.limits.force_tolerance),
            ] {
                positive(&mut errs, what, &owner, v, loc);
            }
        }
        for p in &self.parts {
            let owner = format!("part `{}`", p.name.get_ref());
            let loc = span_of(&p.name);
            for v in p.size {
                positive(&mut errs, "size", &owner, v, loc);
            }
            finite_all(&mut errs, "position", &owner, &p.position, loc);
            if let Some(g) = &p.grasp {
                finite_all(&mut errs, "grasp", &owner, g, loc);
            }
            for t in p.tilt {
                if !(t.is_finite() && t.abs() < 45.0) {
                    errs.push(invalid("tilt", &owner, "finite and below 45 degrees", t, loc));
                }
            }
            if let Some(on) = &p.on {
                resolve(&mut errs, "fixture", on, &fixtures);
            }
        }
        for f in &self.fixtures {
            let owner = format!("fixture `{}`", f.name.get_ref());
            let loc = span_of(&f.name);
            finite_all(&mut errs, "position", &owner, &f.position, loc);
            positive(&mut errs, "radius", &owner, f.radius, loc);
            positive(&mut errs, "stiffness", &owner, f.stiffness, loc);
            nonneg(&mut errs, "damping", &owner, f.damping, loc);
            if let Some(on) = &f.on {
                resolve(&mut errs, "part", on, &parts);
            }
            for p in &f.parts {
                resolve(&mut errs, "part", p, &parts);
            }
        }
        for s in &self.slots {
            let owner = format!("slot `{}`", s.name.get_ref());
            let loc = span_of(&s.name);
            finite_all(&mut errs, "position", &owner, &s.position, loc);
            for v in s.opening {
                positive(&mut errs, "opening", &owner, v, loc);
            }
            for (what, v) in [
                ("depth", s.depth),
                ("wall_stiffness", s.wall_stiffness),
                ("grasp_stiffness", s.grasp_stiffness),
                ("ground_stiffness", s.ground_stiffness),
                ("jam_stiffness", s.jam_stiffness),
                ("push_limit", s.push_limit),
            ] {
                positive(&mut errs, what, &owner, v, loc);
            }
            nonneg(&mut errs, "friction", &owner, s.friction, loc);
            nonneg(&mut errs, "damping", &owner, s.damping, loc);
            if let Some(on) = &s.on {
                resolve(&mut errs, "part", on, &parts);
            }
        }
        for l in &self.latches {
            let owner = format!("latch `{}`", l.name.get_ref());
            let loc = span_of(&l.name);
            finite_all(&mut errs, "position", &owner, &l.position, loc);
            positive(&mut errs, "radius", &owner, l.radius, loc);
            positive(&mut errs, "seat_stiffness", &owner, l.seat_stiffness, loc);
            if let Some(seat) = l.seat {
                positive(&mut errs, "seat", &owner, seat, loc);
            }
            if !l.params().is_valid() {
                errs.push(SimError::InvalidValue {
                    what: "beam parameters",
                    owner: owner.clone(),
                    expected: "positive, alpha in (0, 90) deg and mu * tan(alpha_eff(L1)) < 1",
                    value: format!(
                        "a={} b={} l={} l1={} l2={} alpha={} e={} mu={}",
                        l.a, l.b, l.l, l.l1, l.l2, l.alpha, l.e, l.mu
                    ),
                    location: loc,
                });
            }
            if let Some(on) = &l.on {
                resolve(&mut errs, "part", on, &parts);
            }
        }
        for w in &self.walls {
            let owner = format!("wall `{}`", w.name.get_ref());
            let loc = span_of(&w.name);
            finite_all(&mut errs, "point", &owner, &w.point, loc);
            finite_all(&mut errs, "normal", &owner, &w.normal, loc);
            let n = w.normal.iter().map(|v| v * v).sum::<f64>().sqrt();
            if !(n.is_finite() && n > 1e-9) {
                errs.push(invalid("normal", &owner, "a non-zero vector", n, loc));
            }
            positive(&mut errs, "stiffness", &owner, w.stiffness, loc);
            nonneg(&mut errs, "damping", &owner, w.damping, loc);
        }
        // Placement chains: part -> fixture -> part ... must not loop. Each part has at most
        // one successor, so one walk per part with colours finds every part on a cycle in
        // linear time.
        let next: Vec<Option<usize>> = self
            .parts
            .iter()
            .map(|p| {
                let on = p.on.as_ref()?;
                let f = self.fixtures.get(fixtures.index(on.get_ref())?)?;
                parts.index(f.on.as_ref()?.get_ref())
            })
            .collect();
        for i in on_cycles(&next) {
            let p = &self.parts[i];
            errs.push(SimError::PlacementCycle {
                name: p.name.get_ref().clone(),
                location: p.on.as_ref().map(span_of).unwrap_or_default(),
            });
        }
        for f in &self.faults {
            let loc = span_of(f);
            let spec = f.get_ref().kind().to_string();
            let bad = |reason: String| SimError::InvalidFault { spec: spec.clone(), reason, location: loc };
            match f.get_ref() {
                Fault::TiltedPart { part, tilt } => {
                    if !parts.contains(part) {
                        let hint = if errs.len() < MAX_HINTED { did_you_mean(part, &parts.list) } else { String::new() };
                        errs.push(bad(format!("no part `{part}`{hint}")));
                    }
                    if tilt.iter().any(|t| !(t.is_finite() && t.abs() < 45.0)) {
                        errs.push(bad("tilts must be finite and below 45 degrees".into()));
                    }
                }
                Fault::MissingPart { part } => {
                    if !parts.contains(part) {
                        let hint = if errs.len() < MAX_HINTED { did_you_mean(part, &parts.list) } else { String::new() };
                        errs.push(bad(format!("no part `{part}`{hint}")));
                    }
                }
                Fault::StiffLatch { latch, factor } => {
                    if !latches.contains(latch) {
                        let hint = if errs.len() < MAX_HINTED { did_you_mean(latch, &latches.list) } else { String::new() };
                        errs.push(bad(format!("no latch `{latch}`{hint}")));
                    }
                    if !(factor.is_finite() && *factor > 0.0) {
                        errs.push(bad(format!("factor must be positive, got {factor}")));
                    }
                }
                Fault::NoiseSpikes { rate, magnitude, .. } => {
                    if !(rate.is_finite() && *rate > 0.0 && magnitude.is_finite() && *magnitude > 0.0) {
                        errs.push(bad("rate and magnitude must be positive".into()));
                    }
                }
                Fault::SensorDropout { from, duration, .. } => {
                    if !(from.is_finite() && *from >= 0.0 && duration.is_finite() && *duration > 0.0) {
                        errs.push(bad("start must be >= 0 and duration positive".into()));
                    }
                }
                Fault::Latency { cycles, from } => {
                    if *cycles > super::MAX_LATENCY_CYCLES || !(from.is_finite() && *from >= 0.0) {
                        errs.push(bad("latency is limited to 10000 cycles and starts at >= 0 s".into()));
                    }
                }
            }
        }
        errs
    }
}

/// ` (did you mean `x`?)` when a declared name is close, else the empty string.
pub fn did_you_mean(name: &str, known: &[&str]) -> String {
    crate::suggest::closest(name, known.iter().copied())
        .map(|k| format!(" (did you mean `{k}`?)"))
        .unwrap_or_default()
}

/// Past this many problems, unknown names get no "did you mean": a suggestion compares the
/// name with every declared one, and doing so for every reference of a hostile scene would
/// cost references times names.
const MAX_HINTED: usize = 100;

/// The declared names of one kind: in order (for suggestions) and hashed (for look-ups),
/// the first declaration of a name winning, as in the simulator.
struct Names<'a> {
    list: Vec<&'a str>,
    index: HashMap<&'a str, usize>,
}

impl<'a> Names<'a> {
    fn new(names: impl Iterator<Item = &'a str>) -> Names<'a> {
        let list: Vec<&str> = names.collect();
        let mut index = HashMap::with_capacity(list.len());
        for (i, n) in list.iter().enumerate() {
            index.entry(*n).or_insert(i);
        }
        Names { list, index }
    }

    fn contains(&self, name: &str) -> bool {
        self.index.contains_key(name)
    }

    fn index(&self, name: &str) -> Option<usize> {
        self.index.get(name).copied()
    }
}

/// The nodes that lie on a cycle of a graph in which each node has at most one successor,
/// in ascending order: each node is walked once (white, on the current walk, done).
fn on_cycles(next: &[Option<usize>]) -> Vec<usize> {
    const WHITE: u8 = 0;
    const WALKING: u8 = 1;
    const DONE: u8 = 2;
    let mut colour = vec![WHITE; next.len()];
    let mut on_cycle = vec![false; next.len()];
    let mut path = Vec::new();
    for start in 0..next.len() {
        let mut cur = Some(start);
        while let Some(n) = cur.filter(|&n| n < next.len() && colour[n] == WHITE) {
            colour[n] = WALKING;
            path.push(n);
            cur = next[n];
        }
        if let Some(hit) = cur.filter(|&n| n < next.len() && colour[n] == WALKING) {
            // The walk came back to a node of its own: that node and those after it loop.
            if let Some(at) = path.iter().position(|&n| n == hit) {
                for &n in &path[at..] {
                    on_cycle[n] = true;
                }
            }
        }
        for n in path.drain(..) {
            colour[n] = DONE;
        }
    }
    (0..next.len()).filter(|&n| on_cycle[n]).collect()
}

fn resolve(errs: &mut Vec<SimError>, kind: &'static str, name: &Spanned<String>, known: &Names<'_>) {
    if known.contains(name.get_ref()) {
        return;
    }
    let fallback = format!("the scene declares no {kind}");
    let help = if errs.len() < MAX_HINTED { crate::suggest::hint(name.get_ref(), &known.list, &fallback) } else { fallback };
    errs.push(SimError::UnknownName { kind, name: name.get_ref().clone(), help, location: span_of(name) });
}

fn unique<'a>(errs: &mut Vec<SimError>, kind: &'static str, names: impl Iterator<Item = &'a Spanned<String>>) {
    let mut seen: HashMap<&str, &Spanned<String>> = HashMap::new();
    for n in names {
        if let Some(first) = seen.get(n.get_ref().as_str()) {
            errs.push(SimError::DuplicateName {
                kind,
                name: n.get_ref().clone(),
                location: span_of(n),
                first: span_of(first),
            });
        } else {
            seen.insert(n.get_ref(), n);
        }
    }
}

fn invalid(what: &'static str, owner: &str, expected: &'static str, v: f64, loc: Span) -> SimError {
    SimError::InvalidValue { what, owner: owner.to_string(), expected, value: v.to_string(), location: loc }
}

fn positive(errs: &mut Vec<SimError>, what: &'static str, owner: &str, v: f64, loc: Span) {
    if !(v.is_finite() && v > 0.0) {
        errs.push(invalid(what, owner, "a positive number", v, loc));
    }
}

fn nonneg(errs: &mut Vec<SimError>, what: &'static str, owner: &str, v: f64, loc: Span) {
    if !(v.is_finite() && v >= 0.0) {
        errs.push(invalid(what, owner, "a non-negative number", v, loc));
    }
}

fn finite_all(errs: &mut Vec<SimError>, what: &'static str, owner: &str, v: &[f64], loc: Span) {
    if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
        errs.push(invalid(what, owner, "finite", *bad, loc));
    }
}
