//! Per-run seeds and variation draws. A run's seed is a pure function of the sweep's seed
//! and the run's index, and everything random about the run comes from it: its scene and
//! settings are drawn from an RNG seeded with it, the simulator's noise and fault timing
//! are seeded with it. So a run is the same whichever thread, shard or machine runs it.

use std::collections::BTreeMap;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

use crate::sim::{Fault, Scene, SimConfig, MAX_LATENCY_CYCLES};

/// The golden-ratio increment of SplitMix64.
const GAMMA: u64 = 0x9e37_79b9_7f4a_7c15;

/// The SplitMix64 output function: a bijection that mixes every input bit into every
/// output bit, so neighbouring indices give unrelated seeds.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of run `index` of a sweep with seed `seed`: the `index + 1`-th SplitMix64 output
/// of the stream that starts at `seed`.
pub fn run_seed(seed: u64, index: u64) -> u64 {
    mix(seed.wrapping_add(GAMMA.wrapping_mul(index.wrapping_add(1))))
}

/// One resolved thing a run varies: an index into the scene, the key its values are
/// recorded under, and the spread.
#[derive(Debug, Clone, PartialEq)]
pub enum Item {
    /// A part's x and y offsets and tilts.
    Pose {
        /// Index into [`Scene::parts`].
        part: usize,
        /// `pose:NAME`.
        key: String,
        /// mm.
        sigma_mm: f64,
        /// Degrees.
        sigma_deg: f64,
    },
    /// A fixture's x, y, z offsets.
    Fixture {
        /// Index into [`Scene::fixtures`].
        fixture: usize,
        /// `fixture:NAME`.
        key: String,
        /// mm.
        sigma_mm: f64,
    },
    /// A slot's x, y, z offsets.
    Slot {
        /// Index into [`Scene::slots`].
        slot: usize,
        /// `slot:NAME`.
        key: String,
        /// mm.
        sigma_mm: f64,
    },
    /// A latch's stiffness factor.
    Latch {
        /// Index into [`Scene::latches`].
        latch: usize,
        /// `latch:NAME:stiffness`.
        key: String,
        /// Log-normal sigma.
        sigma: f64,
    },
    /// A slot's friction coefficient.
    SlotFriction {
        /// Index into [`Scene::slots`].
        slot: usize,
        /// `friction:NAME`.
        key: String,
        /// Absolute sigma.
        sigma: f64,
    },
    /// A latch's friction coefficient.
    LatchFriction {
        /// Index into [`Scene::latches`].
        latch: usize,
        /// `friction:NAME`.
        key: String,
        /// Absolute sigma.
        sigma: f64,
    },
    /// The sensor noise factor.
    Noise {
        /// Log-normal sigma.
        sigma: f64,
    },
    /// Extra latency, uniform in whole cycles.
    Latency {
        /// Largest extra latency, cycles.
        max_cycles: u32,
        /// The control cycle, s (to record the latency in ms).
        cycle: f64,
    },
    /// A fault injected with a probability.
    Fault {
        /// `fault:SPEC`.
        key: String,
        /// The fault.
        fault: Fault,
        /// Probability.
        p: f64,
    },
}

/// Everything a sweep varies, resolved against its scene.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Variation {
    /// In the order of the specs, `*` expanded in scene order; each draws a fixed number of
    /// random numbers, so one item's values never depend on another's.
    pub items: Vec<Item>,
}

/// One run's scene and simulator settings, and the values drawn for it.
#[derive(Debug, Clone)]
pub struct Drawn {
    /// The scene with the drawn offsets and factors applied.
    pub scene: Scene,
    /// The settings with the run's seed, noise, latency and faults.
    pub config: SimConfig,
    /// Every drawn value by key (offsets in mm and degrees, factors, friction coefficients,
    /// latency in ms, 1 or 0 for a fault injected or not).
    pub values: BTreeMap<String, f64>,
}

/// A standard normal draw.
fn z(rng: &mut ChaCha8Rng) -> f64 {
    rng.sample::<f64, _>(StandardNormal)
}

/// Adds `v` to the value under `key` (specs that overlap, `pose:*` and `pose:PCB2`, add up).
fn add(values: &mut BTreeMap<String, f64>, key: String, v: f64) {
    *values.entry(key).or_insert(0.0) += v;
}

impl Variation {
    /// Draws run `seed`'s scene and settings from `scene` and `config`.
    pub fn draw(&self, scene: &Scene, config: &SimConfig, seed: u64) -> Drawn {
        let mut scene = scene.clone();
        let mut config = config.clone();
        config.seed = seed;
        // Its own stream: the simulator's noise is seeded with `seed` itself.
        let mut rng = ChaCha8Rng::seed_from_u64(mix(seed ^ 0x7377_6565_705f_7661));
        let mut values = BTreeMap::new();
        let mut noise = 1.0;
        for item in &self.items {
            match item {
                Item::Pose { part, key, sigma_mm, sigma_deg } => {
                    let d = [z(&mut rng) * sigma_mm, z(&mut rng) * sigma_mm, z(&mut rng) * sigma_deg, z(&mut rng) * sigma_deg];
                    if let Some(p) = scene.parts.get_mut(*part) {
                        p.position[0] += d[0];
                        p.position[1] += d[1];
                        p.tilt[0] += d[2];
                        p.tilt[1] += d[3];
                    }
                    add(&mut values, format!("{key}:x"), d[0]);
                    add(&mut values, format!("{key}:y"), d[1]);
                    if *sigma_deg > 0.0 {
                        add(&mut values, format!("{key}:tilt_x"), d[2]);
                        add(&mut values, format!("{key}:tilt_y"), d[3]);
                    }
                }
                Item::Fixture { fixture, key, sigma_mm } => {
                    let d = [z(&mut rng) * sigma_mm, z(&mut rng) * sigma_mm, z(&mut rng) * sigma_mm];
                    if let Some(f) = scene.fixtures.get_mut(*fixture) {
                        (0..3).for_each(|k| f.position[k] += d[k]);
                    }
                    for (axis, v) in ["x", "y", "z"].iter().zip(d) {
                        add(&mut values, format!("{key}:{axis}"), v);
                    }
                }
                Item::Slot { slot, key, sigma_mm } => {
                    let d = [z(&mut rng) * sigma_mm, z(&mut rng) * sigma_mm, z(&mut rng) * sigma_mm];
                    if let Some(s) = scene.slots.get_mut(*slot) {
                        (0..3).for_each(|k| s.position[k] += d[k]);
                    }
                    for (axis, v) in ["x", "y", "z"].iter().zip(d) {
                        add(&mut values, format!("{key}:{axis}"), v);
                    }
                }
                Item::Latch { latch, key, sigma } => {
                    let factor = (z(&mut rng) * sigma).exp();
                    if let Some(l) = scene.latches.get_mut(*latch) {
                        l.e *= factor;
                    }
                    let v = values.entry(key.clone()).or_insert(1.0);
                    *v *= factor;
                }
                Item::SlotFriction { slot, key, sigma } => {
                    let d = z(&mut rng) * sigma;
                    if let Some(s) = scene.slots.get_mut(*slot) {
                        s.friction = (s.friction + d).max(0.0);
                        values.insert(key.clone(), s.friction);
                    }
                }
                Item::LatchFriction { latch, key, sigma } => {
                    let d = z(&mut rng) * sigma;
                    if let Some(l) = scene.latches.get_mut(*latch) {
                        l.mu = (l.mu + d).max(0.0);
                        values.insert(key.clone(), l.mu);
                    }
                }
                Item::Noise { sigma } => {
                    let factor = (z(&mut rng) * sigma).exp();
                    noise *= factor;
                    config.force_noise *= factor;
                    config.torque_noise *= factor;
                    values.insert("noise:factor".to_string(), noise);
                }
                Item::Latency { max_cycles, cycle } => {
                    let u: f64 = rng.random();
                    let extra = (u * f64::from(*max_cycles + 1)).floor().min(f64::from(*max_cycles)) as u32;
                    config.latency = (config.latency + extra).min(MAX_LATENCY_CYCLES);
                    add(&mut values, "latency:ms".to_string(), f64::from(extra) * cycle * 1000.0);
                }
                Item::Fault { key, fault, p } => {
                    let u: f64 = rng.random();
                    let hit = u < *p;
                    if hit {
                        config.faults.push(fault.clone());
                    }
                    let v = values.entry(key.clone()).or_insert(0.0);
                    *v = v.max(if hit { 1.0 } else { 0.0 });
                }
            }
        }
        Drawn { scene, config, values }
    }
}
