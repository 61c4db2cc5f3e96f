//! RAPID identifiers derived from plan and skill names: legal (a letter, then letters,
//! digits and `_`), at most 32 characters, not reserved, unique without regard to case
//! (RAPID ignores case), and shortened deterministically with a hash of the full name.

use std::sync::OnceLock;

use rustc_hash::{FxHashMap, FxHashSet};

/// RAPID's longest identifier.
pub const MAX_IDENT: usize = 32;

/// The reserved words of the RAPID kernel. An identifier may not be one of these in any case.
pub const RESERVED: &[&str] = &[
    "ALIAS", "AND", "BACKWARD", "CASE", "CONNECT", "CONST", "DEFAULT", "DIV", "DO", "ELSE",
    "ELSEIF", "ENDFOR", "ENDFUNC", "ENDIF", "ENDMODULE", "ENDPROC", "ENDRECORD", "ENDTEST",
    "ENDTRAP", "ENDWHILE", "ERROR", "EXIT", "FALSE", "FOR", "FROM", "FUNC", "GOTO", "IF",
    "INOUT", "LOCAL", "MOD", "MODULE", "NOSTEPIN", "NOT", "NOVIEW", "OR", "PERS", "PROC",
    "RAISE", "READONLY", "RECORD", "RETRY", "RETURN", "STEP", "SYSMODULE", "TASK", "TEST",
    "THEN", "TO", "TRAP", "TRUE", "TRYNEXT", "UNDO", "VAR", "VIEWONLY", "WHILE", "WITH", "XOR",
];

/// Predefined names of RobotWare and the SmartGripper add-in that the emitted code uses or
/// that a module must not shadow; checked like reserved words.
pub const PREDEFINED: &[&str] = &[
    "ERRNO", "tool0", "wobj0", "load0", "fine", "vmax", "Offs", "RelTool", "CRobT", "CJointT",
    "MoveL", "MoveJ", "MoveAbsJ", "ConfL", "Incr", "ERR_WHLSEARCH", "ERR_WAITSYNCTASK", "ERR_SYNCMOVEON", "ERR_SYNCMOVEOFF", "SearchL", "WaitTime", "WaitUntil", "WaitSyncTask",
    "SyncMoveOn", "SyncMoveOff", "SetDO", "Reset", "Set", "Stop", "EXIT", "TPWrite", "Abs",
    "EulerZYX", "OrientZYX", "GetTaskName", "BookErrNo", "ResetRetryCount", "TestSignDefine",
    "TestSignRead", "TestSignReset", "AInput", "ClkRead", "ClkReset", "ClkStart", "g_GripIn",
    "g_GripOut", "g_Init", "FCCalib", "FCAct", "FCDeact", "FCRefForce", "FCCondForce",
    "FCCondWaitWhile", "FCRefStart", "FCRefStop", "FCGetForce", "FCRefLine", "main",
];

/// The reserved and predefined names, lowercased, for O(1) lookups.
fn reserved_set() -> &'static FxHashSet<String> {
    static SET: OnceLock<FxHashSet<String>> = OnceLock::new();
    SET.get_or_init(|| RESERVED.iter().chain(PREDEFINED).map(|r| r.to_ascii_lowercase()).collect())
}

/// The longest reserved or predefined name: longer names need no set lookup (most derived
/// names are longer).
fn reserved_max_len() -> usize {
    static LEN: OnceLock<usize> = OnceLock::new();
    *LEN.get_or_init(|| RESERVED.iter().chain(PREDEFINED).map(|r| r.len()).max().unwrap_or(0))
}

/// True when `s` is a reserved word or a predefined name (case-insensitively).
pub fn is_reserved(s: &str) -> bool {
    s.len() <= MAX_IDENT && reserved_set().contains(&s.to_ascii_lowercase())
}

/// True when `s` is a legal RAPID identifier: ASCII letter first, then letters, digits or
/// `_`, at most 32 characters, not reserved.
pub fn is_legal(s: &str) -> bool {
    is_legal_lower(s, &s.to_ascii_lowercase())
}

/// [`is_legal`] given the lowercased name too.
fn is_legal_lower(s: &str, lower: &str) -> bool {
    s.as_bytes().first().is_some_and(|c| c.is_ascii_alphabetic())
        && s.len() <= MAX_IDENT
        && s.bytes().all(|c| c.is_ascii_alphanumeric() || c == b'_')
        && (lower.len() > reserved_max_len() || !reserved_set().contains(lower))
}

/// 32-bit FNV-1a: a fixed, dependency-free hash so that shortened names are the same on
/// every machine and in every release.
pub fn fnv1a(s: &str) -> u32 {
    let mut h: u32 = 0x811c_9dc5;
    for b in s.bytes() {
        h ^= u32::from(b);
        h = h.wrapping_mul(0x0100_0193);
    }
    h
}

/// Maps every character that may not appear in an identifier to `_`, collapses runs of
/// `_`, and trims them at both ends. May return an empty string.
pub fn clean(raw: &str) -> String {
    let mut out = String::with_capacity(raw.len().min(64));
    clean_into(raw, &mut out);
    out
}

/// [`clean`] appended to `out`.
fn clean_into(raw: &str, out: &mut String) {
    // Most parts (skill names, numbers, arm names, state names) are already clean.
    let bytes = raw.as_bytes();
    if bytes.first().is_some_and(u8::is_ascii_alphanumeric)
        && bytes.last().is_some_and(u8::is_ascii_alphanumeric)
        && !raw.contains("__")
        && bytes.iter().all(|&b| b.is_ascii_alphanumeric() || b == b'_')
    {
        out.push_str(raw);
        return;
    }
    let start = out.len();
    let mut last_us = true;
    // Bytes, not chars: a non-ASCII character is a run of non-alphanumeric bytes, which
    // becomes one `_` exactly as the character alone would.
    for &b in bytes {
        if b.is_ascii_alphanumeric() {
            out.push(char::from(b));
            last_us = false;
        } else if !last_us {
            out.push('_');
            last_us = true;
        }
    }
    while out.len() > start && out.ends_with('_') {
        out.pop();
    }
}

/// `stem` cut so that `stem + "_" + 8 hex digits` fits in 32 characters.
fn with_hash(stem: &str, key: &str) -> String {
    let keep = MAX_IDENT - 9;
    let cut: String = stem.chars().take(keep).collect();
    let cut = cut.trim_end_matches('_');
    format!("{cut}_{:08x}", fnv1a(key))
}

/// Allocates identifiers for one module: the same (kind, key) always gets the same name,
/// different keys never get names equal without regard to case. Each name costs two hash
/// lookups on first use and one after (plus its length); only a new name allocates. The
/// tables use FxHash: the keys are short strings that the emitter builds itself, so a
/// fast non-keyed hash is safe here and SipHash was a fifth of the emission time.
#[derive(Debug, Default, Clone)]
pub struct Namer {
    /// Lowercased names already given out.
    taken: FxHashSet<String>,
    /// prefix, U+001E, key -> index into `names`.
    given: FxHashMap<Box<str>, usize>,
    /// The names given out, in order.
    names: Vec<String>,
    /// Scratch buffer for the lookup key.
    scratch: String,
}

impl Namer {
    /// A namer with nothing allocated.
    pub fn new() -> Self {
        Namer::default()
    }

    /// Makes room for about `n` more names, so that a large module does not rehash its
    /// tables again and again while it grows.
    pub fn reserve_names(&mut self, n: usize) {
        self.taken.reserve(n);
        self.given.reserve(n);
        self.names.reserve(n);
    }

    /// Marks a fixed name (one the emitter writes itself) as taken.
    pub fn reserve(&mut self, name: &str) {
        self.taken.insert(name.to_ascii_lowercase());
    }

    /// The identifier for `parts` with kind prefix `prefix` (e.g. `p_`), allocating it on
    /// first use. The name is the prefix and the cleaned parts joined by `_`, cut and given a
    /// hash suffix of the full parts when it is too long, reserved or already taken.
    pub fn name(&mut self, prefix: &str, parts: &[&str]) -> String {
        self.name_ref(prefix, parts).to_string()
    }

    /// [`Namer::name`] without copying the name out.
    pub fn name_ref(&mut self, prefix: &str, parts: &[&str]) -> &str {
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch.clear();
        scratch.push_str(prefix);
        scratch.push('\u{1e}');
        let key_start = scratch.len();
        for (i, p) in parts.iter().enumerate() {
            if i > 0 {
                scratch.push('\u{1f}');
            }
            scratch.push_str(p);
        }
        let index = match self.given.get(scratch.as_str()) {
            Some(&i) => i,
            None => {
                let candidate = self.allocate(prefix, parts, scratch.get(key_start..).unwrap_or(""));
                let i = self.names.len();
                self.names.push(candidate);
                self.given.insert(Box::from(scratch.as_str()), i);
                i
            }
        };
        self.scratch = scratch;
        self.names.get(index).map_or("", String::as_str)
    }

    fn allocate(&mut self, prefix: &str, parts: &[&str], key: &str) -> String {
        let mut stem = String::with_capacity(prefix.len() + parts.iter().map(|p| p.len() + 1).sum::<usize>());
        stem.push_str(prefix);
        let mut first = true;
        for p in parts {
            let mark = stem.len();
            if !first {
                stem.push('_');
            }
            let body = stem.len();
            clean_into(p, &mut stem);
            if stem.len() == body {
                stem.truncate(mark);
            } else {
                first = false;
            }
        }
        while stem.ends_with('_') {
            stem.pop();
        }
        // The cleaned name is kept when it fits; a hash of the full key is added only when it
        // does not fit or is already taken (then the hash tells the two apart).
        let mut candidate = if stem.len() <= MAX_IDENT { stem.clone() } else { with_hash(&stem, key) };
        // Bounded: each round changes the hash input; 64 rounds cannot all collide in practice,
        // and the last fallback is a counter no other name uses.
        let mut round = 0u32;
        loop {
            let lower = candidate.to_ascii_lowercase();
            // `insert` is the "not taken" test and the claim in one lookup.
            if (is_legal_lower(&candidate, &lower) && self.taken.insert(lower)) || round > 128 {
                break;
            }
            round += 1;
            candidate = if round < 64 {
                with_hash(&stem, &format!("{key}#{round}"))
            } else {
                format!("{}{}", prefix, self.taken.len() + round as usize)
            };
        }
        candidate
    }
}
