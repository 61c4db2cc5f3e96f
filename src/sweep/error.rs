//! Diagnostics of `skillc sweep`: the `--vary`, `--fault-rate` and `--shard` specs, and
//! shard files that cannot be merged.

use miette::Diagnostic;
use thiserror::Error;

use crate::span::Span;

/// The `--vary` syntax, one kind per alternative.
pub const VARY_SYNTAX: &str = "pose:PART|*:SIGMA_MM[:SIGMA_DEG] | fixture:NAME|*:SIGMA_MM | slot:NAME|*:SIGMA_MM | \
latch:NAME|*:SIGMA | friction:NAME|*:SIGMA | noise:SIGMA | latency:MAX_MS";

/// The `--fault-rate` syntax: a `--fault` spec and a probability.
pub const FAULT_RATE_SYNTAX: &str = "FAULT:P, FAULT a --fault spec whose part or latch may be `*` or left out \
(missing_part:0.01, tilted_part:PCB2:-8:0.05, stiff_latch:*:3:0.1, latency:25:0.2), P in [0, 1]";

/// A sweep diagnostic. Spans point into the option's text (the spec as given), except for
/// shard files, which are reported against their path.
#[derive(Debug, Clone, PartialEq, Error, Diagnostic)]
pub enum SweepError {
    /// A `--vary` or `--fault-rate` spec that does not parse.
    #[error("invalid {option} `{spec}`: {reason}")]
    #[diagnostic(code(skillc::sweep::invalid_spec), help("{help}"))]
    InvalidSpec {
        /// `--vary` or `--fault-rate`.
        option: &'static str,
        /// The spec as written.
        spec: String,
        /// What is wrong.
        reason: String,
        /// The syntax, or "did you mean" for a misspelt kind.
        help: String,
        /// The part of the spec that is wrong.
        #[label("here")]
        location: Span,
    },
    /// A spec names a part, fixture, slot or latch the scene does not have.
    #[error("{option} `{spec}`: the scene has no {kind} `{name}`")]
    #[diagnostic(code(skillc::sweep::unknown_name), help("{help}"))]
    UnknownName {
        /// `--vary` or `--fault-rate`.
        option: &'static str,
        /// The spec as written.
        spec: String,
        /// part, fixture, slot, latch, or "slot or latch".
        kind: &'static str,
        /// The name given.
        name: String,
        /// "did you mean" or the names there are.
        help: String,
        /// The name in the spec.
        #[label("not in the scene")]
        location: Span,
    },
    /// A number out of its range: a negative sigma, a probability outside [0, 1].
    #[error("{option} `{spec}`: {what} must be {expected}, got {value}")]
    #[diagnostic(code(skillc::sweep::invalid_value), help("{help}"))]
    InvalidValue {
        /// `--vary` or `--fault-rate`.
        option: &'static str,
        /// The spec as written.
        spec: String,
        /// Which number.
        what: &'static str,
        /// The allowed range, in words.
        expected: &'static str,
        /// The value as written.
        value: String,
        /// What the number means.
        help: String,
        /// The number in the spec.
        #[label("out of range")]
        location: Span,
    },
    /// `--shard K/N` that does not name one of N slices.
    #[error("invalid --shard `{spec}`: {reason}")]
    #[diagnostic(
        code(skillc::sweep::invalid_shard),
        help("--shard K/N runs the K-th of N slices, K counted from 0 (Slurm's $SLURM_ARRAY_TASK_ID with --array=0-N-1)")
    )]
    InvalidShard {
        /// The spec as written.
        spec: String,
        /// What is wrong.
        reason: String,
        /// The spec.
        #[label("here")]
        location: Span,
    },
    /// A file given to `skillc sweep merge` that is not a shard file.
    #[error("`{file}` is not a sweep shard: {reason}")]
    #[diagnostic(
        code(skillc::sweep::shard_file),
        help("`skillc sweep merge` reads the files `skillc sweep --shard K/N -o FILE` writes")
    )]
    ShardFile {
        /// The path.
        file: String,
        /// What is wrong.
        reason: String,
    },
    /// Two shards of different sweeps.
    #[error("`{file}` is a shard of another sweep: its {field} is {theirs}, `{first}` has {ours}")]
    #[diagnostic(
        code(skillc::sweep::shard_mismatch),
        help("merge only the shards of one sweep: the same plan, scene, cell, seed, number of runs, variation, faults, force source and skillc version")
    )]
    ShardMismatch {
        /// The shard that differs.
        file: String,
        /// The first shard given.
        first: String,
        /// What differs.
        field: &'static str,
        /// The first shard's value.
        ours: String,
        /// This shard's value.
        theirs: String,
    },
    /// The shards do not hold every run of the sweep exactly once.
    #[error("the shards do not cover the sweep's {runs} runs exactly once: {reason}")]
    #[diagnostic(
        code(skillc::sweep::shard_coverage),
        help("give every shard's file once; an interrupted shard (`\"complete\": false`) has to be run again")
    )]
    ShardCoverage {
        /// Runs of the sweep.
        runs: u64,
        /// Which runs are missing or twice.
        reason: String,
    },
}

/// Long explanations, for `skillc explain`.
pub const EXPLANATIONS: &[(&str, &str)] = &[
    (
        "skillc::sweep::invalid_spec",
        "`--vary KIND:TARGET:SIGMA` names what a sweep varies from run to run: part poses, \
         fixture and slot positions (normal, sigma in mm and degrees), latch stiffness and \
         sensor noise (a log-normal factor), friction (normal, absolute), latency (uniform \
         up to a bound). `--fault-rate FAULT:P` injects a `--fault` in each run with \
         probability P. docs/sweep.md lists every kind.",
    ),
    (
        "skillc::sweep::unknown_name",
        "A `--vary` or `--fault-rate` target is a part, fixture, slot or latch of the scene \
         (`*` for all of them). A misspelt name would otherwise vary nothing, and the sweep \
         would report a robustness it never tested.",
    ),
    (
        "skillc::sweep::invalid_value",
        "A standard deviation is a finite number of at least 0, a probability a number from 0 \
         to 1, a latency bound a finite number of milliseconds of at least 0 whose cycles stay \
         within the simulator's latency limit.",
    ),
    (
        "skillc::sweep::invalid_shard",
        "`--shard K/N` splits the sweep's runs into N contiguous slices and runs slice K, \
         counted from 0, so that a Slurm job array `--array=0-(N-1)` can pass \
         `$SLURM_ARRAY_TASK_ID/N`. N must be at least 1 and K below N.",
    ),
    (
        "skillc::sweep::shard_file",
        "`skillc sweep merge` reads shard files: JSON written by `skillc sweep --shard K/N -o \
         FILE`, holding the sweep's identity and the records of its runs. Anything else (a \
         summary, a truncated file, a file of another skillc version's format) is refused.",
    ),
    (
        "skillc::sweep::shard_mismatch",
        "Every shard carries the identity of its sweep: the plan and a hash of its text, the \
         scene, the cell, the seed, the number of runs, the variation and fault specs, the \
         force source and the skillc version. Shards that differ in any of them come from \
         different sweeps, and their runs cannot be summarized together.",
    ),
    (
        "skillc::sweep::shard_coverage",
        "A merged sweep is the same as the unsharded one only when every run index from 0 to \
         N-1 is there exactly once. A missing slice, a shard given twice, or an interrupted \
         shard leaves runs out or counts them twice.",
    ),
];
