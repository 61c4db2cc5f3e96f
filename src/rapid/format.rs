//! Text that goes into a module: numbers, RAPID data literals, and plan text made safe for
//! comments and strings. Plan text never reaches the module except through [`comment_text`]
//! and [`string_literal`].

use std::borrow::Cow;
use std::fmt::{self, Write as _};

use nalgebra::{Matrix3, Rotation3, UnitQuaternion};

use super::model::ToolSpec;

/// RAPID's "unused" value for external axes.
pub const UNUSED_AXIS: &str = "9E+09";
/// Longest string literal RAPID accepts.
pub const MAX_STRING: usize = 80;
/// Longest piece of plan text put into one comment.
pub const MAX_COMMENT_TEXT: usize = 60;

/// A number with at most 6 decimals, trailing zeros removed, never `-0`, never exponent
/// notation. Callers pass finite values only (the emitter checks them first).
pub fn num(v: f64) -> String {
    Num(v).to_string()
}

/// [`num`] as a `Display` value, so that a number is formatted straight into the module
/// text without a `String` of its own.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(NumText::new(self.0).as_str())
    }
}

/// The text of [`num`], on the stack for every value the emitter meets in practice: the
/// hot lines of a large module push it without the formatting machinery.
pub struct NumText(NumRepr);

enum NumRepr {
    Stack(StackText),
    Heap(String),
}

impl NumText {
    /// The text of `v`.
    pub fn new(v: f64) -> Self {
        // Fast path, same text as `fixed(v, 6, true)`: integers print as integers, and below
        // 1e9 (where an ulp is far below 0.5e-6) a shortest round-trip form with at most 6
        // decimals is exactly what rounding to 6 decimals and trimming zeros gives.
        if v.is_finite() && v.abs() < 1e9 {
            let mut buf = StackText::default();
            if v == v.trunc() {
                // |v| < 1e9, so the conversion is exact; -0 becomes 0.
                let i = v as i64;
                if i < 0 {
                    let _ = buf.write_str("-");
                }
                let _ = buf.write_str(Digits::new(i.unsigned_abs()).as_str());
                return NumText(NumRepr::Stack(buf));
            }
            // A shortest form with at most 6 decimals has at most 17 characters below 1e9;
            // one that does not fit has more decimals and takes the slow path.
            // Ryu gives the same shortest digits as `Display`; where it would use exponent
            // notation (which `Display` never does) the slow path decides.
            let mut ryu = ryu::Buffer::new();
            let short = ryu.format_finite(v);
            if !short.contains(['e', 'E'])
                && short.split_once('.').is_some_and(|(_, frac)| frac.len() <= 6)
                && buf.write_str(short).is_ok()
            {
                return NumText(NumRepr::Stack(buf));
            }
        }
        NumText(NumRepr::Heap(fixed(v, 6, true)))
    }

    /// The text.
    pub fn as_str(&self) -> &str {
        match &self.0 {
            NumRepr::Stack(b) => b.as_str(),
            NumRepr::Heap(s) => s.as_str(),
        }
    }
}

/// The decimal digits of an unsigned integer, on the stack.
pub struct Digits {
    buf: [u8; 20],
    start: usize,
}

impl Digits {
    /// The digits of `n`.
    pub fn new(n: u64) -> Self {
        let mut buf = [b'0'; 20];
        let mut start = buf.len();
        let mut n = n;
        loop {
            start -= 1;
            // `n % 10` is below 10.
            buf[start] = b'0' + (n % 10) as u8;
            n /= 10;
            if n == 0 || start == 0 {
                break;
            }
        }
        Digits { buf, start }
    }

    /// The digits as text.
    pub fn as_str(&self) -> &str {
        self.buf.get(self.start..).and_then(|b| std::str::from_utf8(b).ok()).unwrap_or("0")
    }
}

/// A small text buffer on the stack; writing past its end is an error, not a reallocation.
struct StackText {
    buf: [u8; 32],
    len: usize,
}

impl Default for StackText {
    fn default() -> Self {
        StackText { buf: [0; 32], len: 0 }
    }
}

impl StackText {
    fn as_str(&self) -> &str {
        // Only whole `&str` pieces are ever copied in, so the bytes are valid UTF-8.
        self.buf.get(..self.len).and_then(|b| std::str::from_utf8(b).ok()).unwrap_or("")
    }
}

impl fmt::Write for StackText {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let end = self.len + s.len();
        let slot = self.buf.get_mut(self.len..end).ok_or(fmt::Error)?;
        slot.copy_from_slice(s.as_bytes());
        self.len = end;
        Ok(())
    }
}

/// `v` with exactly `decimals` decimals, or trimmed when `trim`.
pub(crate) fn fixed(v: f64, decimals: usize, trim: bool) -> String {
    let v = if v.is_finite() { v } else { 0.0 };
    let mut s = format!("{v:.decimals$}");
    if trim && s.contains('.') {
        while s.ends_with('0') {
            s.pop();
        }
        if s.ends_with('.') {
            s.pop();
        }
    }
    if s.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        s = if trim { "0".to_string() } else { format!("{:.decimals$}", 0.0) };
    }
    s
}

/// Plan text for a comment: printable ASCII only, no quote or backslash, one line, at most
/// [`MAX_COMMENT_TEXT`] characters (cut with `...`).
pub fn comment_text(raw: &str) -> Cow<'_, str> {
    if is_clean(raw, MAX_COMMENT_TEXT) {
        Cow::Borrowed(raw)
    } else {
        Cow::Owned(sanitize(raw, MAX_COMMENT_TEXT))
    }
}

/// True when [`sanitize`] would return `raw` unchanged: printable ASCII without `"` or `\`,
/// no leading, trailing or double spaces, at most `max` characters. Most names are.
fn is_clean(raw: &str, max: usize) -> bool {
    let bytes = raw.as_bytes();
    if bytes.len() > max || bytes.first() == Some(&b' ') || bytes.last() == Some(&b' ') {
        return false;
    }
    let mut last_space = false;
    for &b in bytes {
        if !(b' '..=b'~').contains(&b) || b == b'"' || b == b'\\' || (b == b' ' && last_space) {
            return false;
        }
        last_space = b == b' ';
    }
    true
}

/// Plan text as a RAPID string literal with its quotes: printable ASCII without `"` or `\`,
/// at most [`MAX_STRING`] characters inside the quotes.
pub fn string_literal(raw: &str) -> String {
    let mut out = String::with_capacity(raw.len().min(MAX_STRING) + 2);
    push_string_literal(&mut out, raw);
    out
}

/// [`string_literal`] appended to `out` (no `String` of its own when `raw` is already clean).
pub fn push_string_literal(out: &mut String, raw: &str) {
    out.push('"');
    if is_clean(raw, MAX_STRING) {
        out.push_str(raw);
    } else {
        out.push_str(&sanitize(raw, MAX_STRING));
    }
    out.push('"');
}

fn sanitize(raw: &str, max: usize) -> String {
    let mut out = String::with_capacity(raw.len().min(max));
    let mut last_space = false;
    for c in raw.chars() {
        let c = match c {
            '"' => '\'',
            '\\' => '/',
            c if c.is_whitespace() => ' ',
            c if (' '..='~').contains(&c) => c,
            _ => '?',
        };
        if c == ' ' && last_space {
            continue;
        }
        last_space = c == ' ';
        out.push(c);
    }
    let out = out.trim().to_string();
    if out.chars().count() > max {
        let cut: String = out.chars().take(max.saturating_sub(3)).collect();
        format!("{}...", cut.trim_end())
    } else {
        out
    }
}

/// Unit quaternion `[q1, q2, q3, q4]` (scalar first, as RAPID's `orient`) of a rotation
/// matrix, re-orthonormalized, with `q1 >= 0`.
pub fn quaternion(m: &[[f64; 3]; 3]) -> [f64; 4] {
    let mat = Matrix3::from_fn(|r, c| m[r][c]);
    let rot = Rotation3::from_matrix_eps(&mat, 1e-12, 100, Rotation3::identity());
    let q = UnitQuaternion::from_rotation_matrix(&rot);
    let mut v = [q.w, q.i, q.j, q.k];
    if v[0] < 0.0 {
        v.iter_mut().for_each(|x| *x = -*x);
    }
    let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
    if n > 0.0 {
        v.iter_mut().for_each(|x| *x /= n);
    } else {
        v = [1.0, 0.0, 0.0, 0.0];
    }
    v
}

/// The rotation `Rz(rz) * Ry(ry) * Rx(rx)` of Z-Y-X Euler angles in degrees.
pub fn euler_zyx(rx: f64, ry: f64, rz: f64) -> [[f64; 3]; 3] {
    let r = Rotation3::from_euler_angles(rx.to_radians(), ry.to_radians(), rz.to_radians());
    let m = r.matrix();
    [[m[(0, 0)], m[(0, 1)], m[(0, 2)]], [m[(1, 0)], m[(1, 1)], m[(1, 2)]], [m[(2, 0)], m[(2, 1)], m[(2, 2)]]]
}

/// An `orient` literal with 8 decimals.
pub fn orient(q: [f64; 4]) -> String {
    format!("[{},{},{},{}]", fixed(q[0], 8, false), fixed(q[1], 8, false), fixed(q[2], 8, false), fixed(q[3], 8, false))
}

/// A `pos` literal.
pub fn pos(p: [f64; 3]) -> String {
    format!("[{},{},{}]", num(p[0]), num(p[1]), num(p[2]))
}

/// External axes: the arm angle in `eax_a` where given, the rest unused.
pub fn extax(arm_angle: Option<f64>) -> String {
    let first = arm_angle.map_or_else(|| UNUSED_AXIS.to_string(), num);
    format!("[{first},{u},{u},{u},{u},{u}]", u = UNUSED_AXIS)
}

/// A `robtarget` literal.
pub fn robtarget(p: [f64; 3], rot: &[[f64; 3]; 3], conf: [i32; 4], arm_angle: Option<f64>) -> String {
    robtarget_oriented(p, &orient(quaternion(rot)), conf, arm_angle)
}

/// A `robtarget` literal with the `orient` literal already made (emitters cache it: many
/// targets share an orientation, and the quaternion is the costly part).
pub fn robtarget_oriented(p: [f64; 3], orient: &str, conf: [i32; 4], arm_angle: Option<f64>) -> String {
    Robtarget { pos: p, orient, conf, arm_angle }.to_string()
}

/// A `robtarget` literal as a `Display` value (see [`robtarget_oriented`]), written straight
/// into the module text.
#[derive(Debug, Clone, Copy)]
pub struct Robtarget<'a> {
    /// Position (mm).
    pub pos: [f64; 3],
    /// The `orient` literal.
    pub orient: &'a str,
    /// Configuration data.
    pub conf: [i32; 4],
    /// Arm angle in the first external axis, or unused.
    pub arm_angle: Option<f64>,
}

impl Robtarget<'_> {
    /// Appends the literal to `out` piece by piece (no formatting machinery: a large module
    /// has one per linear motion).
    pub fn push_to(&self, out: &mut String) {
        let [x, y, z] = self.pos;
        out.push_str("[[");
        out.push_str(NumText::new(x).as_str());
        out.push(',');
        out.push_str(NumText::new(y).as_str());
        out.push(',');
        out.push_str(NumText::new(z).as_str());
        out.push_str("],");
        out.push_str(self.orient);
        out.push_str(",[");
        for (k, c) in self.conf.iter().enumerate() {
            if k > 0 {
                out.push(',');
            }
            if *c < 0 {
                out.push('-');
            }
            out.push_str(Digits::new(u64::from(c.unsigned_abs())).as_str());
        }
        out.push_str("],[");
        match self.arm_angle {
            Some(a) => out.push_str(NumText::new(a).as_str()),
            None => out.push_str(UNUSED_AXIS),
        }
        out.push_str(",9E+09,9E+09,9E+09,9E+09,9E+09]]");
    }
}

impl fmt::Display for Robtarget<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut s = String::with_capacity(160);
        self.push_to(&mut s);
        f.write_str(&s)
    }
}

/// A `loaddata` literal of the tool's load.
pub fn loaddata(t: &ToolSpec) -> String {
    format!("[{},{},[1,0,0,0],0,0,0]", num(t.mass), pos(t.cog))
}

/// A `tooldata` literal (robot-held tool).
pub fn tooldata(t: &ToolSpec) -> String {
    format!("[TRUE,[{},{}],{}]", pos(t.tcp), orient(quaternion(&t.tcp_rot)), loaddata(t))
}

/// A `wobjdata` literal whose user frame is the task frame (relative to the robot base).
pub fn wobjdata(frame: &[[f64; 4]; 4]) -> String {
    let rot = [
        [frame[0][0], frame[0][1], frame[0][2]],
        [frame[1][0], frame[1][1], frame[1][2]],
        [frame[2][0], frame[2][1], frame[2][2]],
    ];
    format!(
        "[FALSE,TRUE,\"\",[{},{}],[[0,0,0],[1,0,0,0]]]",
        pos([frame[0][3], frame[1][3], frame[2][3]]),
        orient(quaternion(&rot))
    )
}

/// A `speeddata` literal: TCP speed (mm/s), reorientation 500 deg/s, external axes default.
pub fn speeddata(v_tcp: f64) -> String {
    format!("[{},500,5000,1000]", num(v_tcp))
}
