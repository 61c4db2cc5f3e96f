//! AST to [`SkillTemplate`] (the constructs are described in docs/language.md): resolves names
//! to indices, checks the closed word sets (commands, node types, dims, units, kinds) with "did
//! you mean", converts quantities to canonical units, and expands composites across the
//! library. Every error is collected; a skill with errors has no template.

mod composite;
pub mod error;
mod net;
mod primitive;
#[cfg(test)]
mod tests;

use std::collections::{HashMap, HashSet};

use crate::ast;
use crate::dims::{parse_unit, DimSet, Quantity};
use crate::ir::{
    Assign, Command, ConditionTemplate, ControlMode, DimSelect, Event, InputItem, Interpolation,
    Metadata, NetTemplate, NodeType, Op, Param, Part, Quantifier, R1Rule, R1Side, R21Rule, R22Rule,
    RetryBound, SelectItem, Side, SkillTemplate, Spanned, StateId, StateKind, StateSource, TemplateNode,
    TemplateState, TemplateTransition, TransitionKind, Value,
};
use crate::span::Span;
use crate::suggest;

pub use error::LowerError;
use composite::lower_composite;
use primitive::lower_primitive;

/// Long explanations of the lowering's codes, for `skillc explain`.
pub const EXPLANATIONS: &[(&str, &str)] = error::EXPLANATIONS;

/// One skill to lower and the file it comes from.
#[derive(Debug, Clone, Copy)]
pub struct Input<'a> {
    /// The parsed skill.
    pub skill: &'a ast::Skill,
    /// The path of its file (stored in the template).
    pub file: &'a str,
}

/// The outcome of lowering one skill.
#[derive(Debug, Clone, PartialEq)]
pub struct Lowered {
    /// The template; None when the skill has errors.
    pub template: Option<SkillTemplate>,
    /// Every error found in the skill (spans in its own file).
    pub errors: Vec<LowerError>,
}

/// Lowers every skill; composites are expanded from the other skills of `inputs` (the whole
/// library), so their parts may live in other files. The result is in the order of `inputs`.
/// When two inputs share a name, composites use the first.
pub fn lower_all(inputs: &[Input<'_>]) -> Vec<Lowered> {
    let mut out: Vec<Option<Lowered>> = vec![None; inputs.len()];
    let mut index: HashMap<&str, usize> = HashMap::new();
    for (i, inp) in inputs.iter().enumerate() {
        index.entry(inp.skill.name.text.as_str()).or_insert(i);
        if !inp.skill.composite {
            out[i] = Some(lower_primitive(inp.skill, inp.file));
        }
    }
    // Composites in dependency order, by an explicit-stack depth-first walk (no recursion, so
    // a long chain of composites cannot overflow the stack).
    #[derive(Clone, Copy, PartialEq)]
    enum St {
        Todo,
        Active,
        Done,
    }
    let mut state: Vec<St> = inputs.iter().map(|i| if i.skill.composite { St::Todo } else { St::Done }).collect();
    let mut cyclic: Vec<Vec<usize>> = vec![Vec::new(); inputs.len()];
    let mut names: Vec<&str> = index.keys().copied().collect();
    names.sort_unstable();
    for root in 0..inputs.len() {
        if state[root] != St::Todo {
            continue;
        }
        state[root] = St::Active;
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        while let Some(top) = stack.last_mut() {
            let (j, k) = *top;
            if let Some(part) = inputs[j].skill.parts.get(k) {
                top.1 += 1;
                if let Some(&t) = index.get(part.text.as_str()) {
                    match state[t] {
                        St::Todo => {
                            state[t] = St::Active;
                            stack.push((t, 0));
                        }
                        St::Active => cyclic[j].push(k),
                        St::Done => {}
                    }
                }
            } else {
                let lowered = {
                    let lookups: Vec<PartLookup<'_>> = inputs[j]
                        .skill
                        .parts
                        .iter()
                        .map(|w| match index.get(w.text.as_str()) {
                            None => PartLookup::Unknown,
                            Some(&t) => match &out[t] {
                                Some(Lowered { template: Some(tpl), .. }) => PartLookup::Found(tpl),
                                Some(_) => PartLookup::Failed(inputs[t].file.to_string()),
                                None => PartLookup::Cycle,
                            },
                        })
                        .collect();
                    lower_composite(inputs[j].skill, inputs[j].file, &lookups, &cyclic[j], &names)
                };
                out[j] = Some(lowered);
                state[j] = St::Done;
                stack.pop();
            }
        }
    }
    out.into_iter()
        .map(|o| o.unwrap_or(Lowered { template: None, errors: Vec::new() }))
        .collect()
}

/// Lowers one skill that needs no other skills (a primitive). A composite given here has
/// its parts reported as unknown; use [`lower_all`] for composites.
pub fn lower_skill(skill: &ast::Skill, file: &str) -> Lowered {
    lower_all(&[Input { skill, file }]).remove(0)
}

/// What a composite finds when it looks up a part.
enum PartLookup<'a> {
    Found(&'a SkillTemplate),
    Failed(String),
    Cycle,
    Unknown,
}

// ---------------------------------------------------------------- word sets

const STATE_KINDS: &[(&str, StateKind)] = &[
    ("initial", StateKind::Initial),
    ("motion", StateKind::Motion),
    ("tool", StateKind::Tool),
    ("complete", StateKind::Complete),
    ("success", StateKind::Success),
    ("failure", StateKind::Failure),
    ("goal", StateKind::Goal),
];

const TRANSITION_KINDS: &[(&str, TransitionKind)] = &[
    ("precondition", TransitionKind::Precondition),
    ("interrupt", TransitionKind::Interrupt),
    ("retry", TransitionKind::Retry),
    ("completion", TransitionKind::Completion),
    ("failure", TransitionKind::Failure),
    ("quality", TransitionKind::Quality),
];

const INTERPOLATIONS: &[(&str, Interpolation)] = &[
    ("linear", Interpolation::Linear),
    ("polynomial", Interpolation::Polynomial),
    ("spline", Interpolation::Spline),
];

const CONTROL_MODES: &[(&str, ControlMode)] = &[
    ("position", ControlMode::Position),
    ("force", ControlMode::Force),
    ("unused", ControlMode::Unused),
];

const NODE_TYPES: &[&str] = &["unsupervised", "constant", "finiteChange", "infiniteChange", "zero"];
const PARAM_TYPES: &[&str] = &["force", "torque", "length", "angle", "speed", "count", "duration"];
const UNITS: &[&str] = &["mm", "deg", "N", "Nm", "mm/s", "deg/s", "s", "ms"];
const DIM_WORDS: &[&str] = &[
    "x", "y", "z", "rx", "ry", "rz", "Fx", "Fy", "Fz", "Tx", "Ty", "Tz", "pos", "rot", "pose", "F",
    "T", "wrench",
];

fn names_of<T>(set: &[(&'static str, T)]) -> Vec<&'static str> {
    set.iter().map(|(n, _)| *n).collect()
}

fn lookup<T: Copy>(set: &[(&str, T)], w: &str) -> Option<T> {
    set.iter().find(|(n, _)| *n == w).map(|(_, v)| *v)
}

fn hint_for(word: &str, candidates: &[&str], none: &str) -> suggest::Hint {
    suggest::suggestion(word, candidates, none)
}

// ---------------------------------------------------------------- primitive skills

/// Lowering state of one primitive skill.
struct Prim<'a> {
    skill: &'a ast::Skill,
    errors: Vec<LowerError>,
    params: Vec<Param>,
    /// Parameters whose declaration had an error: uses are not reported again.
    failed_params: Vec<String>,
    nodes: Vec<TemplateNode>,
    states: Vec<TemplateState>,
    transitions: Vec<TemplateTransition>,
    r1: Vec<R1Rule>,
    r2_1: Vec<R21Rule>,
    r2_2: Vec<R22Rule>,
    /// Name look-ups, hashed: a skill of thousands of states would otherwise cost states
    /// times references.
    index: Index,
}

/// The first declaration of each name, by kind: indices into `Prim`'s lists.
#[derive(Default)]
struct Index {
    params: HashMap<String, usize>,
    failed_params: HashSet<String>,
    nodes: HashMap<String, usize>,
    states: HashMap<String, usize>,
    labels: HashMap<String, usize>,
    /// Unknown names already reported, by kind: the index of their error in `Prim::errors`.
    /// A name missing from its declarations is one fault, however often it is used.
    unknown: HashMap<(Unknown, String), usize>,
}

/// The kinds of names whose unknown uses are reported once per name.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
enum Unknown {
    Node,
    State,
    Param,
}

/// Keeps the first occurrence of a once-only item and reports the others.
fn once<'a, T>(slot: &mut Option<(&'a T, Span)>, item: &'a T, span: Span, kw: &str, skill: &str, errors: &mut Vec<LowerError>) {
    match slot {
        Some((_, first)) => errors.push(LowerError::DuplicateItem {
            name: kw.to_string(),
            skill: skill.to_string(),
            location: span,
            first: *first,
        }),
        None => *slot = Some((item, span)),
    }
}

/// The metadata items of a skill body, first occurrence of each.
#[derive(Default)]
struct MetaItems<'a> {
    category: Option<(&'a ast::Word, Span)>,
    description: Option<(&'a ast::StringLit, Span)>,
    activities: Option<(&'a Vec<ast::Word>, Span)>,
    input: Option<(&'a Vec<ast::InputItem>, Span)>,
    tools: Option<Vec<&'a ast::Word>>,
    sensors: Option<Vec<&'a ast::Word>>,
    lints: Vec<crate::ir::Lint>,
}

fn meta_items<'a>(skill: &'a ast::Skill, errors: &mut Vec<LowerError>) -> MetaItems<'a> {
    let mut m = MetaItems::default();
    let name = &skill.name.text;
    for item in &skill.items {
        match item {
            ast::Item::Category(w) => once(&mut m.category, w, w.span, "category", name, errors),
            ast::Item::Description(s) => once(&mut m.description, s, s.span, "description", name, errors),
            ast::Item::Activities { names, span } => once(&mut m.activities, names, *span, "activities", name, errors),
            ast::Item::Input { items, span } => once(&mut m.input, items, *span, "input", name, errors),
            ast::Item::Requires { tools, sensors, .. } => {
                // One vocabulary with the cell format (docs/cell.md): a word no cell can
                // list would make the skill fit no arm, reported only at link time.
                for (words, kind, known) in [(tools, "tool", crate::cell::TOOLS), (sensors, "sensor", crate::cell::SENSORS)] {
                    for w in words.iter().flatten().filter(|w| !known.contains(&w.text.as_str())) {
                        // Without a close word the hint lists the vocabulary.
                        errors.push(LowerError::UnknownResource { kind, name: w.text.clone(), hint: hint_for(&w.text, known, ""), location: w.span });
                    }
                }
                if let Some(t) = tools {
                    m.tools.get_or_insert_with(Vec::new).extend(t.iter());
                }
                if let Some(s) = sensors {
                    m.sensors.get_or_insert_with(Vec::new).extend(s.iter());
                }
            }
            ast::Item::Lint { level, codes, .. } => {
                for w in codes {
                    match lint_code(&w.text) {
                        Some(code) => m.lints.push(crate::ir::Lint { level: *level, code: Spanned { value: code, span: w.span } }),
                        None => {
                            let known: Vec<&str> = crate::check::EXPLANATIONS.iter().filter_map(|(c, _)| c.strip_prefix("skillc::check::")).collect();
                            let short = w.text.strip_prefix("skillc::check::").unwrap_or(&w.text);
                            errors.push(LowerError::UnknownLintCode {
                                name: w.text.clone(),
                                // The prefix, when written, stays.
                                hint: hint_for(short, &known, "").map(|c| format!("{}{c}", &w.text[..w.text.len() - short.len()])),
                                location: w.span,
                            });
                        }
                    }
                }
            }
            _ => {}
        }
    }
    m
}

/// The full code of a checker diagnostic named in `allow(...)` or `deny(...)`: with or
/// without its `skillc::check::` prefix.
fn lint_code(name: &str) -> Option<String> {
    let full = if name.contains("::") { name.to_string() } else { format!("skillc::check::{name}") };
    crate::check::EXPLANATIONS.iter().any(|(c, _)| *c == full).then_some(full)
}

fn spanned_word(w: &ast::Word) -> Spanned<String> {
    Spanned { value: w.text.clone(), span: w.span }
}

/// Spanned names without repeats (first occurrence kept).
fn dedup(words: impl IntoIterator<Item = Spanned<String>>) -> Vec<Spanned<String>> {
    let mut out: Vec<Spanned<String>> = Vec::new();
    for w in words {
        if !out.iter().any(|o| o.value == w.value) {
            out.push(w);
        }
    }
    out
}

/// Converts a literal to its canonical unit; reports an unknown unit.
fn literal(q: &ast::QuantityLit, errors: &mut Vec<LowerError>) -> Option<(f64, Option<Quantity>)> {
    match &q.unit {
        None => Some((q.value, None)),
        Some(u) => match parse_unit(&u.text) {
            Some((quantity, factor)) => Some((q.value * factor, Some(quantity))),
            None => {
                errors.push(LowerError::UnknownUnit {
                    name: u.text.clone(),
                    hint: hint_for(&u.text, UNITS, ""),
                    location: u.span,
                });
                None
            }
        },
    }
}

/// A default for a parameter of quantity `qty`, in canonical units.
fn typed_default(q: &ast::QuantityLit, qty: Quantity, errors: &mut Vec<LowerError>) -> Option<f64> {
    let (v, got) = literal(q, errors)?;
    match (qty, got) {
        (Quantity::Count, None) => Some(v),
        (Quantity::Count, Some(g)) => {
            errors.push(LowerError::UnitMismatch {
                found: format!("a {} in {}", g.param_type(), q.unit.as_ref().map_or("", |u| u.text.as_str())),
                expected: "count".to_string(),
                hint: suggest::Hint::replace(format!("a count is a bare number: write `{}`", q.value), q.span, q.value.to_string()),
                location: q.span,
            });
            None
        }
        (_, None) => {
            errors.push(LowerError::UnitMismatch {
                found: "a bare number".to_string(),
                expected: qty.param_type().to_string(),
                hint: suggest::Hint::replace(format!("write the unit: `{} {}`", q.value, qty.unit()), q.span, format!("{} {}", q.value, qty.unit())),
                location: q.span,
            });
            None
        }
        (_, Some(g)) if g == qty => Some(v),
        (_, Some(g)) => {
            errors.push(LowerError::UnitMismatch {
                found: format!("a {} in {}", g.param_type(), q.unit.as_ref().map_or("", |u| u.text.as_str())),
                expected: qty.param_type().to_string(),
                hint: format!("a {} is written in {}", qty.param_type(), qty.unit()).into(),
                location: q.span,
            });
            None
        }
    }
}

/// The dim keyword set, for editors and completion.
pub fn dim_words() -> &'static [&'static str] {
    DIM_WORDS
}
