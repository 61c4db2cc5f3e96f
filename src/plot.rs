//! Pose-wrench plots of a run (thesis Figures 10.4, 12.3, 12.5): current and desired state of
//! chosen dimensions over time (or over a position dimension), the tolerance hypertube as a
//! band around the desired state, and a vertical marker where a transition fired, one panel
//! per dimension. The SVG is plain text written here; it names only the generic
//! `sans-serif` font family, so it needs no font installed.

pub mod error;

#[cfg(test)]
mod tests;

use std::fmt::Write as _;

use serde::{Deserialize, Serialize};

pub use error::{PlotError, EXPLANATIONS};

use crate::dims::{Dim, DimSet, NDIMS};
use crate::graph::layout::xml_escape;
use crate::plan::DEFAULT_TOLERANCE;
use crate::program::Program;
use crate::span::Span;

/// Rows read at most from one trace.
pub const MAX_ROWS: usize = 2_000_000;
/// Points drawn at most per line; longer series are thinned evenly.
pub const MAX_POINTS: usize = 4000;

/// One row of a trace as `skillc run --trace` writes it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// 1-based line number in the file.
    pub line: u64,
    /// Byte span of the line.
    pub span: Span,
    /// Time, s.
    pub time: f64,
    /// Arm number.
    pub arm: u32,
    /// 1-based step in the linking order.
    pub step: usize,
    /// Skill and parametrization number (`Insert 1`).
    pub skill: String,
    /// Component skill.
    pub part: String,
    /// Active state.
    pub state: String,
    /// Current state.
    pub current: [f64; NDIMS],
    /// Desired state.
    pub desired: [f64; NDIMS],
    /// Fired transition label, `from->to`, `!cause`, or empty.
    pub fired: String,
    /// Tolerance of the supervising node, when known from the plan.
    pub tolerance: Option<[f64; NDIMS]>,
}

/// A parsed trace.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Trace {
    /// Rows in file order.
    pub rows: Vec<Row>,
}

fn line_span(text: &str, start: usize) -> Span {
    let rest = text.get(start..).unwrap_or("");
    let end = rest.find('\n').map_or(text.len(), |i| start + i);
    Span::new(start.min(text.len()), end)
}

/// Reads a trace. All problems are returned (up to a few dozen bad lines).
pub fn parse_trace(text: &str) -> Result<Trace, Vec<PlotError>> {
    parse_trace_bounded(text, MAX_ROWS)
}

/// [`parse_trace`] with a row bound other than [`MAX_ROWS`].
pub fn parse_trace_bounded(text: &str, max_rows: usize) -> Result<Trace, Vec<PlotError>> {
    let whole = Span::new(0, text.len());
    let mut reader = csv::ReaderBuilder::new().has_headers(true).flexible(false).from_reader(text.as_bytes());
    let header_span = line_span(text, 0);
    let headers = match reader.headers() {
        Ok(h) => h.clone(),
        Err(e) => return Err(vec![PlotError::BadRow { line: 1, message: e.to_string(), location: header_span }]),
    };
    if headers.is_empty() || text.trim().is_empty() {
        return Err(vec![PlotError::EmptyTrace { location: whole }]);
    }
    let col = |name: &str| headers.iter().position(|h| h.trim() == name);
    let mut errors = Vec::new();
    let mut need = |name: &str| -> usize {
        col(name).unwrap_or_else(|| {
            errors.push(PlotError::MissingColumn { column: name.to_string(), location: header_span });
            usize::MAX
        })
    };
    let c_time = need("time");
    let c_arm = need("arm");
    let c_step = need("step");
    let c_skill = need("skill");
    let c_part = need("part");
    let c_state = need("state");
    let c_fired = need("fired");
    let c_cur: Vec<usize> = Dim::ALL.iter().map(|d| need(d.name())).collect();
    let c_des: Vec<usize> = Dim::ALL.iter().map(|d| need(&format!("d_{}", d.name()))).collect();
    if !errors.is_empty() {
        return Err(errors);
    }
    let mut rows = Vec::new();
    for rec in reader.records() {
        if errors.len() >= 50 {
            break;
        }
        let rec = match rec {
            Ok(r) => r,
            Err(e) => {
                let (line, start) = e.position().map_or((0, 0), |p| (p.line(), p.byte() as usize));
                errors.push(PlotError::BadRow { line, message: e.to_string(), location: line_span(text, start) });
                continue;
            }
        };
        let (line, start) = rec.position().map_or((0, 0), |p| (p.line(), p.byte() as usize));
        let span = line_span(text, start);
        if rows.len() >= max_rows {
            errors.push(PlotError::TooLong { max: max_rows, location: span });
            break;
        }
        let get = |c: usize| rec.get(c).unwrap_or("").trim();
        let mut bad = |what: &str, v: &str| {
            errors.push(PlotError::BadRow { line, message: format!("`{v}` is not a valid {what}"), location: span });
        };
        let num = |c: usize| get(c).parse::<f64>().ok().filter(|v| v.is_finite());
        let Some(time) = num(c_time) else {
            bad("time", get(c_time));
            continue;
        };
        let Ok(arm) = get(c_arm).parse::<u32>() else {
            bad("arm number", get(c_arm));
            continue;
        };
        let Ok(step) = get(c_step).parse::<usize>() else {
            bad("step number", get(c_step));
            continue;
        };
        let mut current = [0.0; NDIMS];
        let mut desired = [0.0; NDIMS];
        let mut ok = true;
        for (i, (&cc, &cd)) in c_cur.iter().zip(&c_des).enumerate() {
            match (num(cc), num(cd)) {
                (Some(a), Some(b)) => {
                    current[i] = a;
                    desired[i] = b;
                }
                _ => ok = false,
            }
        }
        if !ok {
            bad("state vector (12 finite numbers each for current and desired)", "…");
            continue;
        }
        rows.push(Row {
            line,
            span,
            time,
            arm,
            step,
            skill: get(c_skill).to_string(),
            part: get(c_part).to_string(),
            state: get(c_state).to_string(),
            current,
            desired,
            fired: get(c_fired).to_string(),
            tolerance: None,
        });
    }
    if !errors.is_empty() {
        return Err(errors);
    }
    if rows.is_empty() {
        return Err(vec![PlotError::EmptyTrace { location: whole }]);
    }
    Ok(Trace { rows })
}

/// Checks that every row belongs to `program` and gives each the tolerance of its state's
/// supervising node (the larger of the node's initial and final tolerance per dimension).
pub fn attach_tolerances(trace: &mut Trace, program: &Program) -> Result<(), Vec<PlotError>> {
    let mut errors = Vec::new();
    for row in &mut trace.rows {
        if errors.len() >= 20 {
            break;
        }
        let mut fail = |message: String| errors.push(PlotError::ForeignTrace { line: row.line, message, location: row.span });
        let Some(r) = row.step.checked_sub(1).and_then(|i| program.order.get(i)) else {
            fail(format!("the plan has {} steps, the row is step {}", program.order.len(), row.step));
            continue;
        };
        let (Some(arm), Some(skill)) = (program.arms.get(r.arm), program.skill(*r)) else {
            fail(format!("step {} is not linked", row.step));
            continue;
        };
        let name = format!("{} {}{}", skill.template, if skill.inserted { "*" } else { "" }, skill.number);
        if name != row.skill || arm.number != row.arm {
            fail(format!("step {} is `{name}` on arm {}, the row says `{}` on arm {}", row.step, arm.number, row.skill, row.arm));
            continue;
        }
        let Some(part) = skill.parts.iter().find(|p| p.skill == row.part) else {
            fail(format!("`{name}` has no part `{}`", row.part));
            continue;
        };
        let Some(state) = part.net.states.iter().find(|s| s.name == row.state) else {
            fail(format!("`{}` has no state `{}`", row.part, row.state));
            continue;
        };
        row.tolerance = state.supervises.and_then(|n| part.trajectory.get(n)).map(|n| {
            let mut t = [0.0; NDIMS];
            for (i, v) in t.iter_mut().enumerate() {
                *v = n.initial.tolerance[i].max(n.final_.tolerance[i]);
            }
            t
        });
    }
    if errors.is_empty() { Ok(()) } else { Err(errors) }
}

/// What to draw.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlotOptions {
    /// One panel per dimension, in this order.
    pub dims: Vec<Dim>,
    /// Horizontal axis: a dimension of the current state instead of time.
    pub vs: Option<Dim>,
    /// Rows of one skill only: a step number, `Insert 1`, or a template name.
    pub skill: Option<String>,
    /// Picture title.
    pub title: String,
    /// Prefix for element ids, unique per page.
    pub id_prefix: String,
}

impl Default for PlotOptions {
    fn default() -> Self {
        PlotOptions { dims: vec![Dim::Fx, Dim::Fy, Dim::Fz, Dim::Z], vs: None, skill: None, title: String::from("trace"), id_prefix: String::from("p") }
    }
}

/// Parses `Fy,z` or `F,pos` (dims and groups) into dimensions, in order, without repeats.
/// Spans of the diagnostics point into `spec`.
pub fn parse_dims(spec: &str) -> Result<Vec<Dim>, Vec<PlotError>> {
    let mut out = Vec::new();
    let mut errors = Vec::new();
    let mut start = 0;
    for piece in spec.split([',', ' ']) {
        let at = start;
        start += piece.len() + 1;
        let name = piece.trim();
        if name.is_empty() {
            continue;
        }
        let lead = piece.len() - piece.trim_start().len();
        match DimSet::from_name(name) {
            Some(set) => out.extend(set.iter().filter(|d| !out.contains(d)).collect::<Vec<_>>()),
            None => errors.push(unknown_dim_at(name, Span::new(at + lead, at + lead + name.len()))),
        }
    }
    if out.is_empty() && errors.is_empty() {
        errors.push(unknown_dim_at(spec, Span::new(0, spec.len())));
    }
    if errors.is_empty() { Ok(out) } else { Err(errors) }
}

/// The diagnostic for a name that is not a dimension.
pub fn unknown_dim(name: &str) -> PlotError {
    unknown_dim_at(name, Span::new(0, name.len()))
}

fn unknown_dim_at(name: &str, location: Span) -> PlotError {
    let known: Vec<&str> = Dim::ALL.iter().map(|d| d.name()).chain(["pos", "rot", "pose", "F", "T", "wrench"]).collect();
    PlotError::UnknownDim { name: name.to_string(), help: crate::link::suggest_help(name, &known, "dimensions"), location }
}

/// True when `row` is selected by a `--skill` selector.
pub fn selects(sel: &str, row: &Row) -> bool {
    let sel = sel.trim();
    match sel.parse::<usize>() {
        Ok(step) => row.step == step,
        Err(_) => row.skill == sel || row.skill.split(' ').next() == Some(sel) || row.part == sel,
    }
}

/// The rows `options.skill` selects (all without a selector).
pub fn select<'t>(trace: &'t Trace, options: &PlotOptions) -> Result<Vec<&'t Row>, Vec<PlotError>> {
    let rows: Vec<&Row> = match &options.skill {
        None => trace.rows.iter().collect(),
        Some(sel) => trace.rows.iter().filter(|r| selects(sel, r)).collect(),
    };
    if rows.is_empty() {
        let mut names: Vec<String> = trace.rows.iter().map(|r| format!("{} `{}`", r.step, r.skill)).collect();
        names.dedup();
        names.truncate(20);
        let sel = options.skill.clone().unwrap_or_default();
        return Err(vec![PlotError::UnknownSkill { skill: sel, help: format!("the trace has steps {}", names.join(", ")), location: Span::new(0, 0) }]);
    }
    Ok(rows)
}

const PANEL_W: f64 = 760.0;
const PANEL_H: f64 = 180.0;
const LEFT: f64 = 70.0;
const RIGHT: f64 = 20.0;
const TOP: f64 = 40.0;
const GAP: f64 = 50.0;

fn fmt(v: f64) -> String {
    format!("{:.1}", if v.is_finite() { v } else { 0.0 })
}

/// A "nice" tick step for a span (1, 2 or 5 times a power of ten).
fn tick_step(span: f64) -> f64 {
    if !(span.is_finite() && span > 0.0) {
        return 1.0;
    }
    let raw = span / 5.0;
    let p = 10f64.powf(raw.log10().floor());
    let m = raw / p;
    p * if m < 1.5 { 1.0 } else if m < 3.5 { 2.0 } else if m < 7.5 { 5.0 } else { 10.0 }
}

struct Axis {
    lo: f64,
    hi: f64,
    px0: f64,
    px1: f64,
}

impl Axis {
    fn new(lo: f64, hi: f64, px0: f64, px1: f64) -> Axis {
        let (lo, hi) = if !(lo.is_finite() && hi.is_finite()) {
            (0.0, 1.0)
        } else if hi - lo < 1e-9 {
            (lo - 0.5, hi + 0.5)
        } else {
            (lo, hi)
        };
        Axis { lo, hi, px0, px1 }
    }
    fn at(&self, v: f64) -> f64 {
        self.px0 + (v - self.lo) / (self.hi - self.lo) * (self.px1 - self.px0)
    }
    fn ticks(&self) -> Vec<f64> {
        let step = tick_step(self.hi - self.lo);
        let mut t = (self.lo / step).ceil() * step;
        let mut out = Vec::new();
        while t <= self.hi + step * 1e-6 && out.len() < 20 {
            out.push(t);
            t += step;
        }
        out
    }
}

fn unit(d: Dim) -> &'static str {
    d.quantity().unit()
}

/// Indices thinned to at most [`MAX_POINTS`], always keeping the last.
fn thin(n: usize) -> Vec<usize> {
    if n <= MAX_POINTS {
        return (0..n).collect();
    }
    let stride = n.div_ceil(MAX_POINTS);
    let mut v: Vec<usize> = (0..n).step_by(stride).collect();
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

/// Font size of marker labels, px.
const LABEL_FONT: f64 = 9.0;
/// Width of one character of a marker label: a generous sans-serif average, made exact by
/// `textLength`.
const CHAR_W: f64 = 0.56 * LABEL_FONT;
/// Height of one row of marker labels.
const LABEL_ROW: f64 = 12.0;
/// Rows of labels at the top of a panel before labels are merged.
const LABEL_ROWS: usize = 5;
/// Padding inside a label box.
const LABEL_PAD: f64 = 1.5;
/// Markers closer than this share one line.
const SAME_LINE: f64 = 1.0;
/// Names a merged label spells out before it counts the rest.
const NAMED: usize = 2;

/// One label over one or more transition markers.
#[derive(Debug, Clone, PartialEq)]
struct Mark {
    /// Horizontal positions of the marker lines, px.
    lines: Vec<f64>,
    /// The transitions, in time order.
    names: Vec<String>,
    /// Left edge of the label box, px.
    x: f64,
    /// Width of the label box, px.
    width: f64,
    /// Label row, 0 at the top.
    row: usize,
}

impl Mark {
    /// The first names and how many more.
    fn text(&self) -> String {
        let shown = self.names.iter().take(NAMED).cloned().collect::<Vec<_>>().join(", ");
        match self.names.len().saturating_sub(NAMED) {
            0 => shown,
            more => format!("{shown} +{more}"),
        }
    }

    /// Width of the label's text at [`CHAR_W`].
    fn natural_width(&self) -> f64 {
        self.text().chars().count() as f64 * CHAR_W + 2.0 * LABEL_PAD
    }

    fn fit(&mut self, right: f64) {
        // A merged label that grows past the right end of the picture is squeezed
        // (textLength) rather than cut.
        self.width = self.natural_width().min((right - self.x).max(4.0 * CHAR_W));
    }
}

/// Places marker labels (px position, text) in rows so that no two boxes overlap: each label
/// goes in the first row free at its position; where all rows are taken it joins the label
/// placed last (the nearest one to its left), which then names the first transitions and
/// counts the rest. Markers closer than [`SAME_LINE`] share a line.
fn place_markers<'a>(markers: impl Iterator<Item = (f64, &'a str)>, picture_width: f64) -> Vec<Mark> {
    let mut sorted: Vec<(f64, &str)> = markers.filter(|(x, _)| x.is_finite()).collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    let right = picture_width - 1.0;
    let mut rows_end = [f64::NEG_INFINITY; LABEL_ROWS];
    let mut marks: Vec<Mark> = Vec::new();
    for (px, name) in sorted {
        let last = marks.last_mut();
        if let Some(m) = last.filter(|m| m.lines.last().is_some_and(|l| px - l < SAME_LINE)) {
            m.names.push(name.to_string());
            m.fit(right);
            if let Some(end) = rows_end.get_mut(m.row) {
                *end = m.x + m.width;
            }
            continue;
        }
        let mut m = Mark { lines: vec![px], names: vec![name.to_string()], x: px + 2.0, width: 0.0, row: 0 };
        if m.x + m.natural_width() > right {
            // Near the right end the label goes to the left of its line.
            m.x = (px - 2.0 - m.natural_width()).max(0.0);
        }
        m.fit(right);
        match rows_end.iter().position(|end| *end + 2.0 <= m.x) {
            Some(row) => {
                m.row = row;
                if let Some(end) = rows_end.get_mut(row) {
                    *end = m.x + m.width;
                }
                marks.push(m);
            }
            None => match marks.last_mut() {
                Some(prev) => {
                    prev.lines.push(px);
                    prev.names.push(name.to_string());
                    prev.fit(right);
                    if let Some(end) = rows_end.get_mut(prev.row) {
                        *end = prev.x + prev.width;
                    }
                }
                None => marks.push(m),
            },
        }
    }
    marks
}

/// A threshold of a transition condition (`Fy >= 0.8 N`), drawn as a horizontal line over
/// the rows of the skill part it belongs to, like the F_crit lines of thesis Figures 12.3
/// and 12.5.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Level {
    /// The dimension compared.
    pub dim: Dim,
    /// The threshold.
    pub value: f64,
    /// Horizontal extent in axis units (time, or the `--vs` dimension).
    pub x0: f64,
    /// Right end.
    pub x1: f64,
    /// Transition and condition, `T1C Fy >= 0.8`.
    pub label: String,
}

/// Thresholds met at most per plot (each distinct part run contributes a few).
pub const MAX_LEVELS: usize = 400;

/// The thresholds of the transitions that leave the states the rows visit, per run of a skill
/// part; `=` conditions are left out (the band shows them).
pub fn levels(program: &Program, rows: &[&Row], options: &PlotOptions) -> Vec<Level> {
    let xval = |r: &Row| match options.vs {
        None => r.time,
        Some(d) => r.current[d.index()],
    };
    /// One run of a skill part: x range and the states seen.
    struct PartRun<'r> {
        arm: u32,
        step: usize,
        part: &'r str,
        x0: f64,
        x1: f64,
        states: Vec<&'r str>,
    }
    let mut runs: Vec<PartRun> = Vec::new();
    for r in rows {
        let x = xval(r);
        match runs.iter_mut().find(|k| k.arm == r.arm && k.step == r.step && k.part == r.part) {
            Some(k) => {
                k.x0 = k.x0.min(x);
                k.x1 = k.x1.max(x);
                if !k.states.contains(&r.state.as_str()) {
                    k.states.push(r.state.as_str());
                }
            }
            None => runs.push(PartRun { arm: r.arm, step: r.step, part: &r.part, x0: x, x1: x, states: vec![r.state.as_str()] }),
        }
    }
    let mut out: Vec<Level> = Vec::new();
    for PartRun { step, part, x0, x1, states, .. } in runs {
        let Some(part) = step.checked_sub(1).and_then(|i| program.order.get(i)).and_then(|r| program.skill(*r)).and_then(|s| s.parts.iter().find(|p| p.skill == part)) else { continue };
        let first = out.len();
        for t in &part.net.transitions {
            let Some(from) = part.net.states.get(t.from) else { continue };
            if !states.contains(&from.name.as_str()) {
                continue;
            }
            for c in t.conditions.iter().filter(|c| c.op != crate::ir::Op::Eq) {
                for th in c.dims.iter().filter(|th| options.dims.contains(&th.dim)) {
                    if out.iter().skip(first).any(|l| l.dim == th.dim && l.value == th.value) || out.len() >= MAX_LEVELS {
                        continue;
                    }
                    let name = t.label.clone().unwrap_or_else(|| format!("{}→{}", from.name, part.net.states.get(t.to).map_or("?", |s| s.name.as_str())));
                    out.push(Level { dim: th.dim, value: th.value, x0, x1, label: format!("{name} {} {} {}", th.dim.name(), c.op.symbol(), crate::graph::number(th.value)) });
                }
            }
        }
    }
    out
}

/// Draws `rows` (already selected) as SVG. Lines break where the arm or step changes.
pub fn render(rows: &[&Row], options: &PlotOptions) -> String {
    render_with_levels(rows, options, &[])
}

/// [`render`] with threshold lines ([`levels`]).
pub fn render_with_levels(rows: &[&Row], options: &PlotOptions, levels: &[Level]) -> String {
    let dims = &options.dims;
    let height = TOP + dims.len() as f64 * (PANEL_H + GAP) + 10.0;
    let width = LEFT + PANEL_W + RIGHT;
    let xval = |r: &Row| match options.vs {
        None => r.time,
        Some(d) => r.current[d.index()],
    };
    let (xlo, xhi) = rows.iter().map(|r| xval(r)).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    let xlabel = match options.vs {
        None => "time [s]".to_string(),
        Some(d) => format!("{} [{}]", d.name(), unit(d)),
    };
    let mut s = String::new();
    let _ = writeln!(s, "<svg xmlns=\"http://www.w3.org/2000/svg\" class=\"trace-plot\" width=\"{}\" height=\"{}\" viewBox=\"0 0 {} {}\" font-family=\"sans-serif\" font-size=\"11\">", fmt(width), fmt(height), fmt(width), fmt(height));
    let _ = writeln!(s, "<title>{}</title>", xml_escape(&options.title));
    let _ = writeln!(s, "<rect x=\"0\" y=\"0\" width=\"{}\" height=\"{}\" fill=\"#ffffff\"/>", fmt(width), fmt(height));
    let _ = writeln!(s, "<text x=\"{LEFT}\" y=\"18\" font-size=\"14\" font-weight=\"bold\">{}</text>", xml_escape(&options.title));
    let _ = writeln!(
        s,
        "<g class=\"legend\" transform=\"translate({} 12)\"><line x1=\"0\" y1=\"6\" x2=\"20\" y2=\"6\" stroke=\"#1565c0\" stroke-width=\"1.5\"/><text x=\"24\" y=\"10\">current</text><line x1=\"80\" y1=\"6\" x2=\"100\" y2=\"6\" stroke=\"#c62828\" stroke-dasharray=\"4 3\"/><text x=\"104\" y=\"10\">desired</text><rect x=\"160\" y=\"0\" width=\"20\" height=\"12\" fill=\"#c62828\" fill-opacity=\"0.15\"/><text x=\"184\" y=\"10\">tolerance{}</text></g>",
        fmt(LEFT + PANEL_W - 280.0),
        if rows.iter().all(|r| r.tolerance.is_none()) { " (plan default)" } else { "" }
    );
    // Segments: runs of rows of one arm and step.
    let mut segments: Vec<Vec<&Row>> = Vec::new();
    for r in rows {
        match segments.last_mut() {
            Some(seg) if seg.last().is_some_and(|l| l.arm == r.arm && l.step == r.step) => seg.push(r),
            _ => segments.push(vec![r]),
        }
    }
    // Where a transition fired, and the state entered (the next row of the same arm).
    let mut markers: Vec<(f64, String)> = Vec::new();
    for (i, r) in rows.iter().enumerate() {
        if r.fired.is_empty() {
            continue;
        }
        let next = rows.iter().skip(i + 1).find(|n| n.arm == r.arm).filter(|n| n.step == r.step).map(|n| n.state.as_str());
        let label = match (next, r.fired.split_once("->")) {
            (Some(n), _) if n != r.state => format!("{}→{n}", r.state),
            (_, Some((a, b))) if !a.is_empty() && !b.is_empty() => format!("{a}→{b}"),
            _ => format!("{} ({})", r.state, r.fired),
        };
        markers.push((xval(r), label));
    }
    let xa = Axis::new(xlo, xhi, LEFT, LEFT + PANEL_W);
    let marks = place_markers(markers.iter().map(|(x, l)| (xa.at(*x), l.as_str())), width);
    let label_strip = marks.iter().map(|m| m.row + 1).max().map_or(0.0, |rows| rows as f64 * LABEL_ROW + 4.0);
    for (pi, &d) in dims.iter().enumerate() {
        let k = d.index();
        let y0 = TOP + pi as f64 * (PANEL_H + GAP);
        let tol = |r: &Row| r.tolerance.map_or(DEFAULT_TOLERANCE[k], |t| t[k]);
        let (lo, hi) = rows.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), r| {
            let t = tol(r);
            (a.min(r.current[k]).min(r.desired[k] - t), b.max(r.current[k]).max(r.desired[k] + t))
        });
        let mine: Vec<&Level> = levels.iter().filter(|l| l.dim == d && l.value.is_finite()).collect();
        let (lo, hi) = mine.iter().fold((lo, hi), |(a, b), l| (a.min(l.value), b.max(l.value)));
        let pad = (hi - lo).abs() * 0.05;
        // The label rows get their own strip at the top, so they never hide the data.
        let ya = Axis::new(lo - pad, hi + pad, y0 + PANEL_H, y0 + label_strip);
        let clip = format!("{}-clip{pi}", options.id_prefix);
        let _ = writeln!(s, "<g class=\"panel\" data-dim=\"{}\">", d.name());
        let _ = writeln!(s, "<defs><clipPath id=\"{clip}\"><rect x=\"{LEFT}\" y=\"{}\" width=\"{PANEL_W}\" height=\"{PANEL_H}\"/></clipPath></defs>", fmt(y0));
        let _ = writeln!(s, "<rect class=\"frame\" x=\"{LEFT}\" y=\"{}\" width=\"{PANEL_W}\" height=\"{PANEL_H}\" fill=\"#fcfcfc\" stroke=\"#757575\"/>", fmt(y0));
        if label_strip > 0.0 {
            let _ = writeln!(s, "<line class=\"label-strip\" x1=\"{LEFT}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"#e0e0e0\"/>", fmt(LEFT + PANEL_W), y = fmt(y0 + label_strip));
        }
        for t in ya.ticks() {
            let y = ya.at(t);
            let _ = writeln!(s, "<line x1=\"{LEFT}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"#eeeeee\"/><text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>", fmt(LEFT + PANEL_W), fmt(LEFT - 4.0), fmt(y + 4.0), crate::graph::number(t), y = fmt(y));
        }
        for t in xa.ticks() {
            let x = xa.at(t);
            let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{}</text>", fmt(x), fmt(y0 + PANEL_H + 14.0), crate::graph::number(t));
        }
        let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\" transform=\"rotate(-90 {} {})\">{} [{}]</text>", fmt(16.0), fmt(y0 + PANEL_H / 2.0), fmt(16.0), fmt(y0 + PANEL_H / 2.0), d.name(), unit(d));
        let _ = writeln!(s, "<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{}</text>", fmt(LEFT + PANEL_W), fmt(y0 + PANEL_H + 28.0), xml_escape(&xlabel));
        let _ = writeln!(s, "<g clip-path=\"url(#{clip})\">");
        for seg in &segments {
            let idx = thin(seg.len());
            let pts = |f: &dyn Fn(&Row) -> f64| -> Vec<String> { idx.iter().filter_map(|&i| seg.get(i)).map(|r| format!("{},{}", fmt(xa.at(xval(r))), fmt(ya.at(f(r))))).collect() };
            // The band: desired + tolerance forwards, desired - tolerance backwards.
            let mut band = pts(&|r| r.desired[k] + tol(r));
            let mut lower = pts(&|r| r.desired[k] - tol(r));
            lower.reverse();
            band.extend(lower);
            let _ = writeln!(s, "<polygon class=\"band\" points=\"{}\" fill=\"#c62828\" fill-opacity=\"0.15\" stroke=\"none\"/>", band.join(" "));
            let _ = writeln!(s, "<polyline class=\"desired\" points=\"{}\" fill=\"none\" stroke=\"#c62828\" stroke-width=\"1\" stroke-dasharray=\"4 3\"/>", pts(&|r| r.desired[k]).join(" "));
            let _ = writeln!(s, "<polyline class=\"current\" points=\"{}\" fill=\"none\" stroke=\"#1565c0\" stroke-width=\"1.5\"/>", pts(&|r| r.current[k]).join(" "));
        }
        // Labels of thresholds close together move left until they clear each other.
        let mut placed: Vec<(f64, f64, f64)> = Vec::new();
        for l in &mine {
            let (x0, x1, y) = (xa.at(l.x0.min(l.x1)), xa.at(l.x0.max(l.x1)), ya.at(l.value));
            let w = l.label.chars().count() as f64 * 0.56 * 8.0;
            let mut right = x1.max(x0 + 1.0);
            for _ in 0..=placed.len() {
                match placed.iter().find(|(a, b, py)| (py - y).abs() < 9.0 && *a < right && right - w < *b) {
                    Some((a, _, _)) => right = a - 4.0,
                    None => break,
                }
            }
            placed.push((right - w, right, y));
            let _ = writeln!(
                s,
                "<g class=\"threshold\"><line x1=\"{}\" y1=\"{y}\" x2=\"{}\" y2=\"{y}\" stroke=\"#6a1b9a\" stroke-width=\"1\" stroke-dasharray=\"6 2 1 2\"/><text x=\"{}\" y=\"{}\" font-size=\"8\" fill=\"#6a1b9a\" text-anchor=\"end\">{}</text></g>",
                fmt(x0),
                fmt(x1.max(x0 + 1.0)),
                fmt(right),
                fmt(ya.at(l.value) - 2.0),
                xml_escape(&l.label),
                y = fmt(y)
            );
        }
        s.push_str("</g>\n");
        for m in &marks {
            for px in &m.lines {
                let _ = writeln!(s, "<g class=\"marker\"><line x1=\"{px}\" y1=\"{}\" x2=\"{px}\" y2=\"{}\" stroke=\"#424242\" stroke-width=\"0.8\" stroke-dasharray=\"2 2\"/></g>", fmt(y0), fmt(y0 + PANEL_H), px = fmt(*px));
            }
            let top = y0 + 2.0 + m.row as f64 * LABEL_ROW;
            // textLength fixes the drawn width whatever font the viewer picks, so the boxes
            // placed here are the boxes drawn.
            let _ = writeln!(
                s,
                "<g class=\"marker-label\" data-names=\"{}\"><title>{}</title><rect class=\"label-box\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"#ffffff\" fill-opacity=\"0.85\"/><text x=\"{}\" y=\"{}\" font-size=\"{LABEL_FONT}\" fill=\"#424242\" textLength=\"{}\" lengthAdjust=\"spacingAndGlyphs\">{}</text></g>",
                m.names.len(),
                xml_escape(&m.names.join("\n")),
                fmt(m.x),
                fmt(top),
                fmt(m.width),
                fmt(LABEL_ROW - 1.0),
                fmt(m.x + LABEL_PAD),
                fmt(top + LABEL_ROW - 3.0),
                fmt(m.width - 2.0 * LABEL_PAD),
                xml_escape(&m.text())
            );
        }
        s.push_str("</g>\n");
    }
    s.push_str("</svg>\n");
    s
}

/// Parses, selects and draws in one go.
pub fn plot(text: &str, program: Option<&Program>, options: &PlotOptions) -> Result<String, Vec<PlotError>> {
    let mut trace = parse_trace(text)?;
    if let Some(p) = program {
        attach_tolerances(&mut trace, p)?;
    }
    let rows = select(&trace, options)?;
    let levels = program.map_or_else(Vec::new, |p| levels(p, &rows, options));
    Ok(render_with_levels(&rows, options, &levels))
}
