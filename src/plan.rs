//! The plan reader: the assembly-tree XML of thesis 11.2.1 (schema:
//! `grammar/assembly-tree.xsd`) into typed values.
//!
//! Reading is two passes. The first turns quick-xml events into a small element tree that
//! borrows from the plan, with byte spans, under hard bounds (depth, sizes, element count); it
//! rejects any `<!DOCTYPE>`, so no DTD or external entity is ever loaded, and quick-xml only
//! expands the predefined entities. The second pass checks every element against the schema
//! and converts it, collecting all diagnostics instead of stopping at the first. Unlike the
//! XSD it does not insist on the order of child elements; everything else the XSD says, and
//! what it cannot say (rigid transforms, finite numbers), is checked.
//!
//! Units are mm, deg, N, Nm and mm/s; matrices are row-major 4x4 with the translation in the
//! last column; 12-vectors follow the thesis order `x y z rx ry rz Fx Fy Fz Tx Ty Tz`.

pub mod error;
#[cfg(test)]
mod tests;

pub use error::{PlanError, EXPLANATIONS};

use std::borrow::Cow;
use std::collections::HashMap;

use quick_xml::events::attributes::Attributes;
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use serde::{Deserialize, Serialize};

use crate::dims::NDIMS;
use crate::span::Span;

/// Bounds on hostile input. The defaults handle plans of 200,000 actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Maximum element nesting depth.
    pub max_depth: usize,
    /// Maximum bytes of one attribute value.
    pub max_attribute: usize,
    /// Maximum bytes of one text node.
    pub max_text: usize,
    /// Maximum number of elements in the document.
    pub max_elements: usize,
    /// Maximum bytes of the document.
    pub max_document: usize,
    /// Maximum attributes of one element.
    pub max_attributes: usize,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_depth: 64,
            max_attribute: 4096,
            max_text: 64 * 1024,
            max_elements: 2_000_000,
            max_document: 128 * 1024 * 1024,
            max_attributes: 64,
        }
    }
}

/// A 4x4 homogeneous matrix, row-major.
pub type Matrix = [f64; 16];
/// A 12-D pose-wrench vector or tolerance vector.
pub type Vec12 = [f64; NDIMS];

/// The identity transform.
pub const IDENTITY: Matrix = [
    1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0,
];

/// Tolerances used when a target gives none: 1 mm, 2 deg, 5 N, 0.5 Nm.
pub const DEFAULT_TOLERANCE: Vec12 = [1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 5.0, 5.0, 5.0, 0.5, 0.5, 0.5];

/// A read plan: the root assembly (the finished product).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plan {
    /// The root node.
    pub root: Assembly,
}

/// An assembly node A_i: a sub-assembly, or the finished product at the root.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Assembly {
    /// Name of the (sub-)assembly.
    pub name: String,
    /// Name of the task performed at this node (`task` attribute, defaults to the name).
    pub task: String,
    /// Sequence indicator among siblings: lower first.
    pub sequence: Option<u64>,
    /// Assembled position relative to the parent.
    pub transform: Matrix,
    /// Link to a picture.
    pub picture: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// Resources needed by the task at this node.
    pub resources: Resources,
    /// Actions handling this node in its parent's task.
    pub actions: Vec<Action>,
    /// At most two children, in document order.
    pub children: Vec<Node>,
    /// Element path.
    pub path: String,
    /// Span of the start tag.
    pub span: Span,
}

/// A part node P_i: a leaf.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// Part name.
    pub name: String,
    /// Sequence indicator among siblings: lower first.
    pub sequence: Option<u64>,
    /// Assembled position relative to the parent.
    pub transform: Matrix,
    /// Link to the CAD model.
    pub cad: Option<String>,
    /// Link to a picture.
    pub picture: Option<String>,
    /// Free text.
    pub description: Option<String>,
    /// Resources needed by this part's actions.
    pub resources: Resources,
    /// Actions handling this part in its parent's task.
    pub actions: Vec<Action>,
    /// Element path.
    pub path: String,
    /// Span of the start tag.
    pub span: Span,
}

/// A child of an assembly.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind")]
pub enum Node {
    /// A leaf part.
    Part(Part),
    /// A sub-assembly.
    Assembly(Assembly),
}

impl Node {
    /// The node's name.
    pub fn name(&self) -> &str {
        match self {
            Node::Part(p) => &p.name,
            Node::Assembly(a) => &a.name,
        }
    }

    /// The node's actions.
    pub fn actions(&self) -> &[Action] {
        match self {
            Node::Part(p) => &p.actions,
            Node::Assembly(a) => &a.actions,
        }
    }

    /// The node's resources.
    pub fn resources(&self) -> &Resources {
        match self {
            Node::Part(p) => &p.resources,
            Node::Assembly(a) => &a.resources,
        }
    }

    /// The sequence indicator.
    pub fn sequence(&self) -> Option<u64> {
        match self {
            Node::Part(p) => p.sequence,
            Node::Assembly(a) => a.sequence,
        }
    }

    /// The element path.
    pub fn path(&self) -> &str {
        match self {
            Node::Part(p) => &p.path,
            Node::Assembly(a) => &a.path,
        }
    }
}

/// Resources R_i (6.3.2).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Resources {
    /// Necessary sensors.
    pub sensors: Vec<String>,
    /// Necessary tools.
    pub tools: Vec<String>,
    /// Requirements on the executing unit.
    pub requirements: Vec<Requirement>,
    /// Span of the element (zero-width when absent).
    pub span: Span,
}

/// A requirement on the executing unit: `arms` (number of arms) or `dof` (per arm).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Requirement {
    /// `arms` or `dof`.
    pub name: String,
    /// The minimum.
    pub value: u64,
    /// Span of the element.
    pub span: Span,
}

/// An assembly action a_ik.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Action {
    /// Descriptive name (defaults to the activity).
    pub name: String,
    /// Activity indicator used for skill selection.
    pub activity: String,
    /// TCP speed in mm/s.
    pub speed: f64,
    /// Mechanical unit (arm) executing the action.
    pub mec_unit: String,
    /// Manual parametrization: `parameters` override the skill's parameters.
    pub manual: bool,
    /// An explicit skill choice.
    pub skill: Option<String>,
    /// Task frame TF (defaults to the identity: the robot base).
    pub task_frame: Matrix,
    /// Up to three targets.
    pub targets: Vec<Target>,
    /// Interruption condition: a 12-D threshold vector.
    pub interruption: Option<Vec12>,
    /// Manual parameter overrides.
    pub parameters: Vec<ParamOverride>,
    /// Element path.
    pub path: String,
    /// Span of the start tag.
    pub span: Span,
}

/// One target tau_ikl with tolerances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Target {
    /// How the target is given.
    pub value: TargetValue,
    /// One tolerance per dimension.
    pub tolerance: Vec12,
    /// Element path.
    pub path: String,
    /// Span of the start tag.
    pub span: Span,
}

/// The three ways of writing a target (11.2.1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "camelCase", tag = "kind")]
pub enum TargetValue {
    /// An explicit point in pose-wrench space.
    PoseWrench {
        /// The 12 values.
        values: Vec12,
    },
    /// An ABB RAPID robtarget: translation, quaternion (q1 = w), arm configuration.
    RobTarget {
        /// Translation in mm.
        trans: [f64; 3],
        /// Orientation quaternion q1..q4 (normalized on read).
        rot: [f64; 4],
        /// Arm configuration cf1 cf4 cf6 cfx.
        robconf: [f64; 4],
    },
    /// An offset from the previous target (or the arm's previous final pose).
    Offset {
        /// Translation offset in mm.
        trans: [f64; 3],
        /// Rotation offset in deg.
        rot: [f64; 3],
        /// Wrench offset in N and Nm.
        wrench: [f64; 6],
    },
}

impl TargetValue {
    /// The 12-D value of an absolute target (None for an offset).
    pub fn absolute(&self) -> Option<Vec12> {
        match self {
            TargetValue::PoseWrench { values } => Some(*values),
            TargetValue::RobTarget { trans, rot, .. } => {
                let [rx, ry, rz] = quaternion_to_euler_zyx(*rot);
                let mut v = [0.0; NDIMS];
                v[..3].copy_from_slice(trans);
                v[3] = rx;
                v[4] = ry;
                v[5] = rz;
                Some(v)
            }
            TargetValue::Offset { .. } => None,
        }
    }

    /// Applies an offset to a base vector; an absolute target ignores the base.
    pub fn resolve(&self, base: &Vec12) -> Vec12 {
        match self {
            TargetValue::Offset { trans, rot, wrench } => {
                let mut v = *base;
                for i in 0..3 {
                    v[i] += trans[i];
                    v[3 + i] += rot[i];
                }
                for i in 0..6 {
                    v[6 + i] += wrench[i];
                }
                v
            }
            other => other.absolute().unwrap_or(*base),
        }
    }
}

/// Z-Y-X Euler angles (rx, ry, rz) in degrees of a unit quaternion (w, x, y, z).
pub fn quaternion_to_euler_zyx(q: [f64; 4]) -> [f64; 3] {
    let uq = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
    let (r, p, y) = uq.euler_angles();
    [r.to_degrees(), p.to_degrees(), y.to_degrees()]
}

/// A manual override of a skill parameter.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamOverride {
    /// Parameter name (qualified `Part.name` in a composite skill).
    pub name: String,
    /// The value as written.
    pub value: f64,
    /// The unit as written (None: the parameter's canonical unit).
    pub unit: Option<String>,
    /// Span of the element.
    pub span: Span,
}

/// Reads a plan with the default [`Limits`]. Returns every diagnostic found.
pub fn read(src: &str) -> Result<Plan, Vec<PlanError>> {
    read_with(src, Limits::default())
}

/// Reads a plan with explicit bounds.
pub fn read_with(src: &str, limits: Limits) -> Result<Plan, Vec<PlanError>> {
    if src.len() > limits.max_document {
        return Err(vec![PlanError::TooLarge {
            what: "the plan".into(),
            limit: limits.max_document,
            location: Span::new(0, 0),
        }]);
    }
    let tree = build_tree(src, limits).map_err(|e| vec![e])?;
    let Some(root) = tree.elems.first() else {
        return Err(vec![PlanError::BadRoot { found: "no element".into(), location: Span::new(src.len(), src.len()) }]);
    };
    let mut cx = Convert { src, tree: &tree, errors: Vec::new() };
    if root.name != "Assembly" {
        return Err(vec![PlanError::BadRoot { found: format!("<{}>", root.name), location: root.span }]);
    }
    let assembly = cx.assembly(root, format!("/{}", root.name));
    if cx.errors.is_empty() {
        Ok(Plan { root: assembly })
    } else {
        // Document order reads best; the sort is stable for errors at the same place.
        cx.errors.sort_by_key(|e| first_offset(e));
        Err(cx.errors)
    }
}

// ---------------------------------------------------------------------------------------
// Pass 1: events to a bounded element tree.
//
// The tree borrows names, attribute values and text from the plan (quick-xml hands out
// slices of the input; only values with entities are unescaped into owned strings), and an
// element keeps its index among same-named siblings instead of its path: paths are built
// in pass 2 for the typed nodes and for diagnostics only.

/// The raw tree: every element in document order (pre-order), so an element's descendants
/// are the elements after it up to its `end`, and all attributes in one list: two growing
/// vectors instead of a vector of children and one of attributes per element.
#[derive(Debug, Default)]
struct Tree<'s> {
    elems: Vec<Elem<'s>>,
    attrs: Vec<Attr<'s>>,
}

/// An element of the raw tree.
#[derive(Debug)]
struct Elem<'s> {
    name: &'s str,
    /// 1-based index among the parent's children of the same name (the `[n]` of its path).
    nth: usize,
    /// Its index in [`Tree::elems`].
    id: usize,
    /// One past the index of its last descendant.
    end: usize,
    /// Its attributes: a range of [`Tree::attrs`].
    attrs: (usize, usize),
    /// Text content (unescaped), from the first non-blank text node on; leading blank text
    /// is dropped because every use trims or splits it.
    text: Cow<'s, str>,
    /// Bytes of text seen, blank included (the `max_text` bound).
    text_len: usize,
    /// The span of the first non-blank text.
    text_span: Option<Span>,
    /// The start tag.
    span: Span,
}

#[derive(Debug)]
struct Attr<'s> {
    name: &'s str,
    value: Cow<'s, str>,
    span: Span,
}

impl<'s> Tree<'s> {
    fn children<'t>(&'t self, e: &Elem) -> Children<'t, 's> {
        Children { tree: self, at: e.id + 1, end: e.end }
    }

    fn attrs(&self, e: &Elem) -> &[Attr<'s>] {
        self.attrs.get(e.attrs.0..e.attrs.1).unwrap_or(&[])
    }
}

/// The children of an element: each one's subtree is skipped to reach the next.
struct Children<'t, 's> {
    tree: &'t Tree<'s>,
    at: usize,
    end: usize,
}

impl<'t, 's> Iterator for Children<'t, 's> {
    type Item = &'t Elem<'s>;

    fn next(&mut self) -> Option<&'t Elem<'s>> {
        if self.at >= self.end {
            return None;
        }
        let c = self.tree.elems.get(self.at)?;
        // `end` is past the element itself, so this always moves forward.
        self.at = c.end.max(self.at + 1);
        Some(c)
    }
}

/// Counts the children of one open element per name, for the `[n]` of their paths. A few
/// names are scanned linearly; a wide element with many distinct names goes to a map, so
/// hostile input cannot make reading quadratic. One counter per depth, reused.
#[derive(Debug, Default)]
struct SiblingCount<'s> {
    few: Vec<(&'s str, usize)>,
    many: HashMap<&'s str, usize>,
}

impl<'s> SiblingCount<'s> {
    const FEW: usize = 8;

    fn clear(&mut self) {
        self.few.clear();
        self.many.clear();
    }

    fn next(&mut self, name: &'s str) -> usize {
        if let Some((_, n)) = self.few.iter_mut().find(|(k, _)| *k == name) {
            *n += 1;
            return *n;
        }
        if self.few.len() < Self::FEW {
            self.few.push((name, 1));
            return 1;
        }
        let n = self.many.entry(name).or_insert(0);
        *n += 1;
        *n
    }
}

/// The element path of the open elements, plus optionally one more child.
fn stack_path(tree: &Tree, stack: &[usize], child: Option<(&str, usize)>) -> String {
    let mut out = String::new();
    for (i, e) in stack.iter().filter_map(|&id| tree.elems.get(id)).enumerate() {
        push_segment(&mut out, e.name, (i > 0).then_some(e.nth));
    }
    if let Some((name, nth)) = child {
        push_segment(&mut out, name, (!stack.is_empty()).then_some(nth));
    }
    out
}

fn push_segment(out: &mut String, name: &str, nth: Option<usize>) {
    out.push('/');
    out.push_str(name);
    if let Some(n) = nth {
        out.push('[');
        push_decimal(out, n);
        out.push(']');
    }
}

/// Appends `n` in decimal, without the formatting machinery (paths are built per node).
fn push_decimal(out: &mut String, mut n: usize) {
    let mut digits = [0u8; 20];
    let mut len = 0;
    loop {
        if let Some(d) = digits.get_mut(len) {
            *d = b'0' + (n % 10) as u8;
        }
        len += 1;
        n /= 10;
        if n == 0 || len >= digits.len() {
            break;
        }
    }
    // `len` is at most 20, the digits of `usize::MAX`.
    for d in digits.get(..len).unwrap_or(&[]).iter().rev() {
        out.push(char::from(*d));
    }
}

fn build_tree(src: &str, limits: Limits) -> Result<Tree<'_>, PlanError> {
    let mut reader = Reader::from_str(src);
    reader.config_mut().check_end_names = true;
    let mut tree = Tree::default();
    // The open elements, as indices into the tree; counts[i] counts the children of stack[i].
    let mut stack: Vec<usize> = Vec::new();
    let mut counts: Vec<SiblingCount> = Vec::new();
    loop {
        let before = reader.buffer_position() as usize;
        let event = match reader.read_event() {
            Ok(e) => e,
            Err(e) => {
                let at = reader.error_position() as usize;
                return Err(PlanError::MalformedXml { message: e.to_string(), location: Span::new(at, at.saturating_add(1).min(src.len())) });
            }
        };
        let after = reader.buffer_position() as usize;
        let span = Span::new(before, after);
        match event {
            Event::DocType(_) => return Err(PlanError::Doctype { location: span }),
            Event::Start(ref e) | Event::Empty(ref e) => {
                if tree.elems.len() >= limits.max_elements {
                    return Err(PlanError::TooLarge { what: format!("a plan of more than {} elements", limits.max_elements), limit: limits.max_elements, location: span });
                }
                if stack.len() >= limits.max_depth {
                    return Err(PlanError::TooDeep { limit: limits.max_depth, location: span });
                }
                if !tree.elems.is_empty() && stack.is_empty() {
                    return Err(PlanError::MalformedXml { message: "more than one root element".into(), location: span });
                }
                start_elem(src, e, span, &mut tree, &stack, &mut counts, limits)?;
                if matches!(event, Event::Start(_)) {
                    match counts.get_mut(stack.len()) {
                        Some(c) => c.clear(),
                        None => counts.push(SiblingCount::default()),
                    }
                    stack.push(tree.elems.len() - 1);
                }
            }
            Event::End(_) => {
                // check_end_names guarantees a matching start.
                let end = tree.elems.len();
                if let Some(e) = stack.pop().and_then(|id| tree.elems.get_mut(id)) {
                    e.end = end;
                }
            }
            Event::Text(t) => {
                let text = t.unescape().map_err(|e| PlanError::BadEntity {
                    path: if stack.is_empty() { "/".to_string() } else { stack_path(&tree, &stack, None) },
                    message: e.to_string(),
                    location: span,
                })?;
                push_text(&mut tree, &stack, text, span, limits)?;
            }
            Event::CData(t) => {
                let text = String::from_utf8_lossy(&t.into_inner()).into_owned();
                push_text(&mut tree, &stack, Cow::Owned(text), span, limits)?;
            }
            Event::Eof => break,
            Event::Comment(_) | Event::Decl(_) | Event::PI(_) => {}
        }
    }
    if let Some(open) = stack.last().and_then(|&id| tree.elems.get(id)) {
        return Err(PlanError::MalformedXml { message: format!("<{}> is not closed", open.name), location: open.span });
    }
    if tree.elems.is_empty() {
        return Err(PlanError::BadRoot { found: "no element".into(), location: Span::new(src.len(), src.len()) });
    }
    Ok(tree)
}

fn push_text<'s>(tree: &mut Tree<'s>, stack: &[usize], text: Cow<'s, str>, span: Span, limits: Limits) -> Result<(), PlanError> {
    // Text outside the root: only whitespace is well-formed, and quick-xml reports the rest.
    let Some(&top) = stack.last() else { return Ok(()) };
    let too_long = tree.elems.get(top).is_some_and(|e| e.text_len + text.len() > limits.max_text);
    if too_long {
        return Err(PlanError::TooLarge { what: format!("the text of {}", stack_path(tree, stack, None)), limit: limits.max_text, location: span });
    }
    let Some(top) = tree.elems.get_mut(top) else { return Ok(()) };
    top.text_len += text.len();
    if top.text_span.is_none() {
        if text.trim().is_empty() {
            return Ok(());
        }
        let lead = text.len() - text.trim_start().len();
        let trimmed = text.trim().len();
        top.text_span = Some(Span::new(span.start + lead, (span.start + lead + trimmed).min(span.end)));
        top.text = text;
    } else {
        top.text.to_mut().push_str(&text);
    }
    Ok(())
}

/// Appends the element of a start tag (and its attributes) to the tree.
fn start_elem<'s>(src: &'s str, e: &BytesStart, span: Span, tree: &mut Tree<'s>, stack: &[usize], counts: &mut [SiblingCount<'s>], limits: Limits) -> Result<(), PlanError> {
    // The tag's content (name and attributes, without `<`, `/` and `>`) as a slice of the
    // plan, so names and values can borrow from it.
    let content = span.start.checked_add(1).and_then(|from| src.get(from..from.checked_add(e.len())?)).filter(|c| c.as_bytes() == &**e);
    let Some(content) = content else {
        return Err(PlanError::MalformedXml { message: "a start tag that is not valid UTF-8".into(), location: span });
    };
    let name_len = e.name().as_ref().len();
    let name = content.get(..name_len).unwrap_or(content);
    let nth = match stack.len().checked_sub(1).and_then(|i| counts.get_mut(i)) {
        Some(c) => c.next(name),
        None => 1,
    };
    let tag = src.get(span.start..span.end).unwrap_or("");
    let first_attr = tree.attrs.len();
    // quick-xml's own duplicate check compares each attribute with every earlier one
    // (quadratic in the attributes of a tag); the count is bounded here and duplicates are
    // found below with a scan over at most `max_attributes` names.
    for a in Attributes::new(content, name_len).with_checks(false) {
        let a = a.map_err(|err| PlanError::MalformedXml { message: err.to_string(), location: span })?;
        let key_bytes = a.key.into_inner();
        let key = std::str::from_utf8(key_bytes).unwrap_or("");
        let aspan = attr_span(src, key_bytes, &a.value)
            .or_else(|| find_attr(tag, key).map(|(s, l)| Span::new(span.start + s, span.start + s + l)))
            .unwrap_or(span);
        let earlier = tree.attrs.get(first_attr..).unwrap_or(&[]);
        if earlier.len() >= limits.max_attributes {
            return Err(PlanError::TooManyAttributes { path: stack_path(tree, stack, Some((name, nth))), limit: limits.max_attributes, location: aspan });
        }
        if earlier.iter().any(|b| b.name == key) {
            return Err(PlanError::MalformedXml { message: format!("duplicate attribute `{key}`"), location: aspan });
        }
        if a.value.len() > limits.max_attribute {
            return Err(PlanError::TooLarge { what: format!("attribute `{key}` of {}", stack_path(tree, stack, Some((name, nth)))), limit: limits.max_attribute, location: aspan });
        }
        let value = a
            .unescape_value()
            .map_err(|err| PlanError::BadEntity { path: stack_path(tree, stack, Some((name, nth))), message: err.to_string(), location: aspan })?;
        tree.attrs.push(Attr { name: key, value, span: aspan });
    }
    let id = tree.elems.len();
    tree.elems.push(Elem { name, nth, id, end: id + 1, attrs: (first_attr, tree.attrs.len()), text: Cow::Borrowed(""), text_len: 0, text_span: None, span });
    Ok(())
}

/// The span of an attribute, `key="value"` up to the closing quote, from where quick-xml's
/// slices of its key and raw value lie in the plan (they borrow from it).
fn attr_span(src: &str, key: &[u8], value: &[u8]) -> Option<Span> {
    let base = src.as_ptr() as usize;
    let start = (key.as_ptr() as usize).checked_sub(base)?;
    let value_start = (value.as_ptr() as usize).checked_sub(base)?;
    let end = value_start.checked_add(value.len())?.checked_add(1)?;
    (start < value_start && end <= src.len()).then(|| Span::new(start, end))
}

/// Byte offset and length of `key="value"` inside a start tag (when the slices do not lie
/// in the plan).
fn find_attr(tag: &str, key: &str) -> Option<(usize, usize)> {
    let bytes = tag.as_bytes();
    let mut from = 0;
    while let Some(i) = tag.get(from..)?.find(key) {
        let at = from + i;
        let before_ok = at > 0 && bytes.get(at - 1).is_some_and(|b| b.is_ascii_whitespace());
        let rest = tag.get(at + key.len()..)?;
        let after = rest.trim_start();
        if before_ok && after.starts_with('=') {
            let v = after[1..].trim_start();
            let quote = v.chars().next()?;
            let vstart = tag.len() - v.len();
            let close = v.get(1..)?.find(quote)?;
            return Some((at, vstart + close + 2 - at));
        }
        from = at + key.len();
    }
    None
}

// ---------------------------------------------------------------------------------------
// Pass 2: schema checks and conversion.

struct Convert<'s, 't> {
    src: &'s str,
    tree: &'t Tree<'s>,
    errors: Vec<PlanError>,
}

/// Allowed attributes and child elements of each element.
const ASSEMBLY_ATTRS: &[&str] = &["name", "task", "sequence"];
const ASSEMBLY_CHILDREN: &[&str] = &["Transform", "Picture", "Description", "Resources", "Action", "Part", "Assembly"];
const PART_ATTRS: &[&str] = &["name", "sequence"];
const PART_CHILDREN: &[&str] = &["Transform", "Cad", "Picture", "Description", "Resources", "Action"];
const ACTION_ATTRS: &[&str] = &["name", "activity", "speed", "mecUnit", "manual", "skill"];
const ACTION_CHILDREN: &[&str] = &["TaskFrame", "Target", "Interruption", "Parameter"];
const TARGET_CHILDREN: &[&str] = &["PoseWrench", "RobTarget", "Offset", "Tolerance"];
const RESOURCE_CHILDREN: &[&str] = &["Sensor", "Tool", "Requirement"];
const SENSORS: &[&str] = &["position", "force", "torque", "vision"];
const TOOLS: &[&str] = &["gripper", "suctionGripper", "screwdriver", "padding"];
const UNITS: &[&str] = &["mm", "deg", "N", "Nm", "mm/s", "deg/s", "s", "ms", ""];

fn suggest(word: &str, options: &[&str]) -> Option<String> {
    options
        .iter()
        .map(|o| (strsim::jaro_winkler(&word.to_lowercase(), &o.to_lowercase()), *o))
        .filter(|(s, _)| *s > 0.8)
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, o)| o.to_string())
}

fn allowed_help(word: &str, options: &[&str], kind: &str) -> String {
    let list = options.iter().map(|o| if kind == "element" { format!("<{o}>") } else { format!("`{o}`") }).collect::<Vec<_>>().join(", ");
    match suggest(word, options) {
        Some(s) => format!("did you mean `{s}`? allowed here: {list}"),
        None => format!("allowed here: {list}"),
    }
}

/// An element's path, rendered only for typed nodes and diagnostics.
#[derive(Debug, Clone, Copy)]
enum ElemPath<'a> {
    /// A built path (typed nodes carry theirs).
    Known(&'a str),
    /// Child `name[nth]` of the element at a built path.
    Child(&'a str, &'a str, usize),
}

impl ElemPath<'_> {
    fn render(self) -> String {
        match self {
            ElemPath::Known(p) => p.to_string(),
            ElemPath::Child(parent, name, nth) => {
                // Built by hand: one path per typed node adds up in big plans.
                let mut out = String::with_capacity(parent.len() + name.len() + 8);
                out.push_str(parent);
                push_segment(&mut out, name, Some(nth));
                out
            }
        }
    }

    /// The path of one of the element's attributes.
    fn attr(self, name: &str) -> String {
        format!("{}/@{name}", self.render())
    }
}

/// The path of `c`, a child of the element at `parent`.
fn child_of<'a>(parent: &'a str, c: &'a Elem) -> ElemPath<'a> {
    ElemPath::Child(parent, c.name, c.nth)
}

/// The built path of `c`, a child of the element at `parent`.
fn child_path(parent: &str, c: &Elem) -> String {
    child_of(parent, c).render()
}

impl<'s, 't> Convert<'s, 't> {
    fn children(&self, e: &Elem) -> Children<'t, 's> {
        self.tree.children(e)
    }

    fn attrs(&self, e: &Elem) -> &'t [Attr<'s>] {
        self.tree.attrs(e)
    }

    fn check_attrs(&mut self, e: &Elem, p: ElemPath, allowed: &[&str]) {
        for a in self.attrs(e) {
            // Namespace declarations and xsi: hints (schemaLocation) are harmless.
            if a.name.starts_with("xmlns") || a.name.starts_with("xsi:") {
                continue;
            }
            if !allowed.contains(&a.name) {
                self.errors.push(PlanError::UnknownAttribute {
                    name: a.name.to_string(),
                    path: p.render(),
                    help: if allowed.is_empty() { "this element takes no attributes".into() } else { allowed_help(a.name, allowed, "attribute") },
                    location: a.span,
                });
            }
        }
    }

    /// Reports unknown children and text in a structural element.
    fn check_children(&mut self, e: &Elem, p: ElemPath, allowed: &[&str]) {
        for c in self.children(e) {
            if !allowed.contains(&c.name) {
                self.errors.push(PlanError::UnknownElement {
                    name: c.name.to_string(),
                    path: p.render(),
                    help: allowed_help(c.name, allowed, "element"),
                    location: c.span,
                });
            }
        }
        if let Some(t) = e.text_span {
            self.errors.push(PlanError::UnexpectedText { path: p.render(), location: t });
        }
    }

    /// A leaf element: no attributes (unless allowed), no children.
    fn check_leaf(&mut self, e: &Elem, p: ElemPath, attrs: &[&str]) {
        self.check_attrs(e, p, attrs);
        for c in self.children(e) {
            self.errors.push(PlanError::UnknownElement {
                name: c.name.to_string(),
                path: p.render(),
                help: "this element holds a value, not elements".into(),
                location: c.span,
            });
        }
    }

    fn attr(&self, e: &Elem, name: &str) -> Option<&'t Attr<'s>> {
        self.attrs(e).iter().find(|a| a.name == name)
    }

    fn required(&mut self, e: &Elem, p: ElemPath, name: &str) -> Option<(&'t str, Span)> {
        match self.attr(e, name) {
            Some(a) => Some((&a.value, a.span)),
            None => {
                self.errors.push(PlanError::MissingAttribute { name: name.into(), path: p.render(), location: e.span });
                None
            }
        }
    }

    /// The single child called `name`, reporting duplicates.
    fn single(&mut self, e: &Elem, p: ElemPath, name: &str) -> Option<&'t Elem<'s>> {
        let mut found = self.children(e).filter(|c| c.name == name);
        let first = found.next();
        if let Some(second) = found.next() {
            self.errors.push(PlanError::TooManyElements {
                name: name.into(),
                path: p.render(),
                max: 1,
                help: format!("keep one <{name}> in this element"),
                location: second.span,
                parent: e.span,
            });
        }
        first
    }

    fn text_of(&mut self, e: &Elem, p: ElemPath) -> String {
        self.check_leaf(e, p, &[]);
        e.text.trim().to_string()
    }

    fn opt_text(&mut self, e: &Elem, path: &str, name: &str) -> Option<String> {
        let c = self.single(e, ElemPath::Known(path), name)?;
        Some(self.text_of(c, child_of(path, c)))
    }

    /// Parses whitespace-separated finite numbers; `expected` (at most 16) is the required
    /// count. `path` names the element or attribute in diagnostics.
    fn numbers(&mut self, text: &str, span: Span, path: &dyn Fn() -> String, expected: usize, what: &str) -> Option<[f64; 16]> {
        if text.is_ascii() {
            // Plans are ASCII in practice: split bytes on the ASCII characters that
            // `split_whitespace` splits on (tab to carriage return, space), without decoding.
            let toks = text.as_bytes().split(|b| matches!(b, 9..=13 | 32)).filter(|t| !t.is_empty()).map(|t| std::str::from_utf8(t).unwrap_or(""));
            self.numbers_in(toks, span, path, expected, what)
        } else {
            self.numbers_in(text.split_whitespace(), span, path, expected, what)
        }
    }

    fn numbers_in<'a>(&mut self, toks: impl Iterator<Item = &'a str>, span: Span, path: &dyn Fn() -> String, expected: usize, what: &str) -> Option<[f64; 16]> {
        let mut out = [0.0; 16];
        let mut parsed = 0usize;
        let mut found = 0usize;
        let mut ok = true;
        for tok in toks {
            found += 1;
            // Parsing past the bound is pointless: the count is reported below.
            if parsed > expected + 1 {
                continue;
            }
            match tok.parse::<f64>() {
                Ok(v) if v.is_finite() => {
                    if let Some(slot) = out.get_mut(parsed) {
                        *slot = v;
                    }
                    parsed += 1;
                }
                Ok(_) => {
                    ok = false;
                    self.errors.push(PlanError::NonFinite { text: tok.into(), path: path(), location: token_span(self.src, span, tok) });
                }
                Err(_) => {
                    ok = false;
                    self.errors.push(PlanError::BadNumber { text: truncate(tok), path: path(), location: token_span(self.src, span, tok) });
                }
            }
        }
        if !ok {
            return None;
        }
        if found != expected || expected > out.len() {
            self.errors.push(PlanError::WrongCount { path: path(), expected, found, help: what.into(), location: span });
            return None;
        }
        Some(out)
    }

    fn elem_numbers(&mut self, e: &Elem, p: ElemPath, expected: usize, what: &str) -> Option<[f64; 16]> {
        self.check_leaf(e, p, &[]);
        let span = e.text_span.unwrap_or(e.span);
        self.numbers(&e.text, span, &|| p.render(), expected, what)
    }

    fn attr_numbers(&mut self, e: &Elem, p: ElemPath, name: &str, expected: usize, what: &str) -> Option<[f64; 16]> {
        let a = self.attr(e, name)?;
        self.numbers(&a.value, a.span, &|| p.attr(name), expected, what)
    }

    fn matrix(&mut self, e: &Elem, path: &str, name: &str) -> Matrix {
        let Some(c) = self.single(e, ElemPath::Known(path), name) else { return IDENTITY };
        let Some(v) = self.elem_numbers(c, child_of(path, c), 16, "a 4x4 matrix: 16 numbers, row-major, translation in mm in the last column") else {
            return IDENTITY;
        };
        let m: Matrix = v;
        if let Some(detail) = rigid_defect(&m) {
            self.errors.push(PlanError::NonRigidTransform { path: child_path(path, c), detail, location: c.text_span.unwrap_or(c.span) });
        }
        m
    }

    fn sequence(&mut self, e: &Elem, path: &str) -> Option<u64> {
        let a = self.attr(e, "sequence")?;
        match a.value.trim().parse::<u64>() {
            Ok(v) => Some(v),
            Err(_) => {
                self.errors.push(PlanError::BadValue {
                    value: truncate(&a.value),
                    what: "sequence".into(),
                    path: path.to_string(),
                    help: "the sequence indicator is a non-negative integer; lower values are assembled first".into(),
                    location: a.span,
                });
                None
            }
        }
    }

    fn name(&mut self, e: &Elem, path: &str) -> String {
        self.required(e, ElemPath::Known(path), "name").map(|(v, _)| v.to_string()).unwrap_or_default()
    }

    fn assembly(&mut self, e: &Elem, path: String) -> Assembly {
        let p = ElemPath::Known(&path);
        self.check_attrs(e, p, ASSEMBLY_ATTRS);
        self.check_children(e, p, ASSEMBLY_CHILDREN);
        let name = self.name(e, &path);
        let task = self.attr(e, "task").map_or_else(|| name.clone(), |a| a.value.to_string());
        let sequence = self.sequence(e, &path);
        let transform = self.matrix(e, &path, "Transform");
        let picture = self.opt_text(e, &path, "Picture");
        let description = self.opt_text(e, &path, "Description");
        let resources = self.resources(e, &path);
        let actions = self.actions(e, &path);
        let mut children = Vec::new();
        let mut count = 0;
        for c in self.children(e) {
            if c.name != "Part" && c.name != "Assembly" {
                continue;
            }
            count += 1;
            if count == 3 {
                self.errors.push(PlanError::TooManyChildren { path: path.clone(), location: c.span, parent: e.span });
            }
            if count > 2 {
                continue;
            }
            if c.name == "Part" {
                children.push(Node::Part(self.part(c, child_path(&path, c))));
            } else {
                children.push(Node::Assembly(self.assembly(c, child_path(&path, c))));
            }
        }
        Assembly { name, task, sequence, transform, picture, description, resources, actions, children, path, span: e.span }
    }

    fn part(&mut self, e: &Elem, path: String) -> Part {
        let p = ElemPath::Known(&path);
        self.check_attrs(e, p, PART_ATTRS);
        self.check_children(e, p, PART_CHILDREN);
        let name = self.name(e, &path);
        let sequence = self.sequence(e, &path);
        let transform = self.matrix(e, &path, "Transform");
        let cad = self.opt_text(e, &path, "Cad");
        let picture = self.opt_text(e, &path, "Picture");
        let description = self.opt_text(e, &path, "Description");
        let resources = self.resources(e, &path);
        let actions = self.actions(e, &path);
        Part { name, sequence, transform, cad, picture, description, resources, actions, path, span: e.span }
    }

    fn resources(&mut self, e: &Elem, path: &str) -> Resources {
        let Some(r) = self.single(e, ElemPath::Known(path), "Resources") else { return Resources::default() };
        // Nodes with resources are few: their path is built once for the children's sake.
        let rpath = child_path(path, r);
        let rp = ElemPath::Known(&rpath);
        self.check_attrs(r, rp, &[]);
        self.check_children(r, rp, RESOURCE_CHILDREN);
        let mut out = Resources { span: r.span, ..Resources::default() };
        for c in self.children(r) {
            let cp = child_of(&rpath, c);
            match c.name {
                "Sensor" | "Tool" => {
                    let v = self.text_of(c, cp);
                    let (options, list) = if c.name == "Sensor" { (SENSORS, &mut out.sensors) } else { (TOOLS, &mut out.tools) };
                    if options.contains(&v.as_str()) {
                        list.push(v);
                    } else {
                        self.errors.push(PlanError::BadValue {
                            value: truncate(&v),
                            what: c.name.to_lowercase(),
                            path: cp.render(),
                            help: allowed_help(&v, options, "value"),
                            location: c.text_span.unwrap_or(c.span),
                        });
                    }
                }
                "Requirement" => {
                    self.check_leaf(c, cp, &["name", "value"]);
                    let name = self.required(c, cp, "name");
                    let value = self.required(c, cp, "value");
                    if let (Some((n, nspan)), Some((v, vspan))) = (name, value) {
                        if n != "arms" && n != "dof" {
                            self.errors.push(PlanError::BadValue { value: truncate(n), what: "requirement".into(), path: cp.render(), help: allowed_help(n, &["arms", "dof"], "value"), location: nspan });
                        } else {
                            match v.trim().parse::<u64>() {
                                Ok(x) if x > 0 => out.requirements.push(Requirement { name: n.to_string(), value: x, span: c.span }),
                                _ => self.errors.push(PlanError::BadValue { value: truncate(v), what: "requirement value".into(), path: cp.render(), help: "a positive integer".into(), location: vspan }),
                            }
                        }
                    }
                }
                _ => {}
            }
        }
        out
    }

    fn actions(&mut self, e: &Elem, path: &str) -> Vec<Action> {
        self.children(e).filter(|c| c.name == "Action").map(|c| self.action(c, child_path(path, c))).collect()
    }

    fn action(&mut self, e: &Elem, path: String) -> Action {
        let p = ElemPath::Known(&path);
        self.check_attrs(e, p, ACTION_ATTRS);
        self.check_children(e, p, ACTION_CHILDREN);
        let activity = self.required(e, p, "activity").map(|(v, s)| self.identifier(p, "activity", v, s)).unwrap_or_default();
        let name = self.attr(e, "name").map_or_else(|| activity.clone(), |a| a.value.to_string());
        let speed = match self.required(e, p, "speed") {
            Some((v, s)) => match v.trim().parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 && x <= 10_000.0 => x,
                Ok(x) if !x.is_finite() => {
                    self.errors.push(PlanError::NonFinite { text: truncate(v), path: p.attr("speed"), location: s });
                    0.0
                }
                Ok(_) => {
                    self.errors.push(PlanError::BadValue { value: truncate(v), what: "speed".into(), path: path.clone(), help: "speeds are TCP speeds in mm/s, greater than 0 and at most 10000".into(), location: s });
                    0.0
                }
                Err(_) => {
                    self.errors.push(PlanError::BadNumber { text: truncate(v), path: p.attr("speed"), location: s });
                    0.0
                }
            },
            None => 0.0,
        };
        let mec_unit = self.required(e, p, "mecUnit").map(|(v, s)| self.identifier(p, "mecUnit", v, s)).unwrap_or_default();
        let manual = match self.attr(e, "manual") {
            None => false,
            Some(a) => match a.value.trim() {
                "true" | "1" => true,
                "false" | "0" => false,
                other => {
                    self.errors.push(PlanError::BadValue { value: truncate(other), what: "manual".into(), path: path.clone(), help: "`manual` is true or false".into(), location: a.span });
                    false
                }
            },
        };
        let skill = self.attr(e, "skill").map(|a| self.identifier(p, "skill", &a.value, a.span));
        let task_frame = self.matrix(e, &path, "TaskFrame");
        let mut targets = Vec::new();
        for c in self.children(e).filter(|c| c.name == "Target") {
            if targets.len() == 3 {
                self.errors.push(PlanError::TooManyElements {
                    name: "Target".into(),
                    path: path.clone(),
                    max: 3,
                    help: "an action has at most three targets (thesis 11.2.1); split the motion into two actions".into(),
                    location: c.span,
                    parent: e.span,
                });
                break;
            }
            targets.push(self.target(c, child_path(&path, c)));
        }
        let interruption = self.single(e, p, "Interruption").and_then(|c| {
            self.elem_numbers(c, child_of(&path, c), NDIMS, "an interruption condition: 12 thresholds x y z rx ry rz Fx Fy Fz Tx Ty Tz").map(to12)
        });
        let mut parameters = Vec::new();
        for c in self.children(e).filter(|c| c.name == "Parameter") {
            let cp = child_of(&path, c);
            self.check_leaf(c, cp, &["name", "value", "unit"]);
            let name = self.required(c, cp, "name");
            let value = self.required(c, cp, "value");
            let unit = self.attr(c, "unit").map(|a| (&*a.value, a.span));
            if let Some((u, s)) = unit {
                if !UNITS.contains(&u) {
                    self.errors.push(PlanError::BadValue { value: truncate(u), what: "unit".into(), path: cp.render(), help: format!("{}, or no unit for the parameter's own unit", allowed_help(u, &UNITS[..UNITS.len() - 1], "value")), location: s });
                }
            }
            if let (Some((n, _)), Some((v, vs))) = (name, value) {
                match v.trim().parse::<f64>() {
                    Ok(x) if x.is_finite() => parameters.push(ParamOverride { name: n.to_string(), value: x, unit: unit.map(|u| u.0.to_string()), span: c.span }),
                    Ok(_) => self.errors.push(PlanError::NonFinite { text: truncate(v), path: cp.attr("value"), location: vs }),
                    Err(_) => self.errors.push(PlanError::BadNumber { text: truncate(v), path: cp.attr("value"), location: vs }),
                }
            }
        }
        Action { name, activity, speed, mec_unit, manual, skill, task_frame, targets, interruption, parameters, path, span: e.span }
    }

    fn identifier(&mut self, p: ElemPath, what: &str, v: &str, span: Span) -> String {
        let ok = v.len() <= 64
            && v.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && v.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
        if !ok {
            self.errors.push(PlanError::BadValue {
                value: truncate(v),
                what: what.into(),
                path: p.render(),
                help: format!("`{what}` is an identifier: a letter or _ then letters, digits or _, at most 64 characters"),
                location: span,
            });
        }
        v.to_string()
    }

    fn target(&mut self, e: &Elem, path: String) -> Target {
        let p = ElemPath::Known(&path);
        self.check_attrs(e, p, &[]);
        self.check_children(e, p, TARGET_CHILDREN);
        let mut kinds = self.children(e).filter(|c| matches!(c.name, "PoseWrench" | "RobTarget" | "Offset"));
        let first = kinds.next();
        if let Some(extra) = kinds.next() {
            self.errors.push(PlanError::TooManyElements {
                name: extra.name.to_string(),
                path: path.clone(),
                max: 1,
                help: "a target is one of <PoseWrench>, <RobTarget> or <Offset>".into(),
                location: extra.span,
                parent: e.span,
            });
        }
        let value = match first {
            None => {
                self.errors.push(PlanError::MissingElement {
                    name: "PoseWrench".into(),
                    path: path.clone(),
                    help: "give the target as <PoseWrench> (12 numbers), <RobTarget trans=.. rot=..> or <Offset trans=..>".into(),
                    location: e.span,
                });
                TargetValue::PoseWrench { values: [0.0; NDIMS] }
            }
            Some(k) => {
                let kp = child_of(&path, k);
                match k.name {
                    "PoseWrench" => {
                        let v = self.elem_numbers(k, kp, NDIMS, "a pose-wrench vector: 12 numbers x y z rx ry rz Fx Fy Fz Tx Ty Tz (mm, deg, N, Nm)");
                        TargetValue::PoseWrench { values: v.map(to12).unwrap_or([0.0; NDIMS]) }
                    }
                    "RobTarget" => {
                        self.check_leaf(k, kp, &["trans", "rot", "robconf"]);
                        for req in ["trans", "rot"] {
                            if self.attr(k, req).is_none() {
                                self.errors.push(PlanError::MissingAttribute { name: req.into(), path: kp.render(), location: k.span });
                            }
                        }
                        let trans = self.attr_numbers(k, kp, "trans", 3, "a translation x y z in mm");
                        let rot = self.attr_numbers(k, kp, "rot", 4, "an orientation quaternion q1 q2 q3 q4 (RAPID order, q1 = w)");
                        let robconf = self.attr_numbers(k, kp, "robconf", 4, "an arm configuration cf1 cf4 cf6 cfx");
                        let mut q = rot.map_or([1.0, 0.0, 0.0, 0.0], |r| [r[0], r[1], r[2], r[3]]);
                        let norm = q.iter().map(|x| x * x).sum::<f64>().sqrt();
                        if norm < 1e-9 {
                            if let Some(a) = self.attr(k, "rot") {
                                self.errors.push(PlanError::BadValue { value: a.value.to_string(), what: "rot".into(), path: kp.render(), help: "a quaternion must not be zero; the identity is 1 0 0 0".into(), location: a.span });
                            }
                            q = [1.0, 0.0, 0.0, 0.0];
                        } else {
                            q.iter_mut().for_each(|x| *x /= norm);
                        }
                        TargetValue::RobTarget {
                            trans: trans.map_or([0.0; 3], |t| [t[0], t[1], t[2]]),
                            rot: q,
                            robconf: robconf.map_or([0.0; 4], |r| [r[0], r[1], r[2], r[3]]),
                        }
                    }
                    _ => {
                        self.check_leaf(k, kp, &["trans", "rot", "wrench"]);
                        if self.attr(k, "trans").is_none() {
                            self.errors.push(PlanError::MissingAttribute { name: "trans".into(), path: kp.render(), location: k.span });
                        }
                        let trans = self.attr_numbers(k, kp, "trans", 3, "a translation offset dx dy dz in mm");
                        let rot = self.attr_numbers(k, kp, "rot", 3, "a rotation offset drx dry drz in deg");
                        let wrench = self.attr_numbers(k, kp, "wrench", 6, "a wrench offset dFx dFy dFz dTx dTy dTz in N and Nm");
                        TargetValue::Offset {
                            trans: trans.map_or([0.0; 3], |t| [t[0], t[1], t[2]]),
                            rot: rot.map_or([0.0; 3], |t| [t[0], t[1], t[2]]),
                            wrench: wrench.map_or([0.0; 6], |w| [w[0], w[1], w[2], w[3], w[4], w[5]]),
                        }
                    }
                }
            }
        };
        let tolerance = match self.single(e, p, "Tolerance") {
            None => DEFAULT_TOLERANCE,
            Some(t) => {
                let tp = child_of(&path, t);
                match self.elem_numbers(t, tp, NDIMS, "12 tolerances x y z rx ry rz Fx Fy Fz Tx Ty Tz (mm, deg, N, Nm)") {
                    Some(v) => {
                        let v = to12(v);
                        if let Some(neg) = v.iter().find(|x| **x < 0.0) {
                            self.errors.push(PlanError::BadValue { value: neg.to_string(), what: "tolerance".into(), path: tp.render(), help: "tolerances are radii of the hypertube and cannot be negative".into(), location: t.text_span.unwrap_or(t.span) });
                        }
                        v
                    }
                    None => DEFAULT_TOLERANCE,
                }
            }
        };
        Target { value, tolerance, path, span: e.span }
    }
}

/// Offset of a diagnostic's first label.
pub(crate) fn first_offset(d: &dyn miette::Diagnostic) -> usize {
    d.labels().and_then(|mut l| l.next()).map_or(0, |l| l.offset())
}

fn to12(v: [f64; 16]) -> Vec12 {
    let mut a = [0.0; NDIMS];
    a.copy_from_slice(&v[..NDIMS]);
    a
}

/// Keeps messages short when a hostile value is huge.
fn truncate(s: &str) -> String {
    if s.chars().count() <= 40 {
        s.to_string()
    } else {
        format!("{}...", s.chars().take(40).collect::<String>())
    }
}

/// The span of `tok` inside the text at `span` (the whole span if not found).
fn token_span(src: &str, span: Span, tok: &str) -> Span {
    src.get(span.start..span.end)
        .and_then(|t| t.find(tok))
        .map_or(span, |i| Span::new(span.start + i, span.start + i + tok.len()))
}

/// Why a row-major 4x4 matrix is not a rigid transform, if it is not.
pub fn rigid_defect(m: &Matrix) -> Option<String> {
    const TOL: f64 = 1e-3;
    if m[12].abs() > TOL || m[13].abs() > TOL || m[14].abs() > TOL || (m[15] - 1.0).abs() > TOL {
        return Some(format!("the last row is {} {} {} {}, not 0 0 0 1", m[12], m[13], m[14], m[15]));
    }
    let r = nalgebra::Matrix3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let err = (r.transpose() * r - nalgebra::Matrix3::identity()).abs().max();
    if err > TOL {
        return Some(format!("the rotation is not orthonormal (R^T R differs from I by {err:.3})"));
    }
    let det = r.determinant();
    if det < 0.0 {
        return Some("the rotation is a reflection (determinant -1)".into());
    }
    None
}
