//! "Did you mean" suggestions for misspelt names and keywords.

use std::cell::Cell;

/// Edit-distance table cells one [`bounded`] scope may spend on suggestions (about 50 ms):
/// a file with thousands of misspelt names among thousands of declared ones would
/// otherwise cost names times names. Past it, suggestions stop and diagnostics fall back
/// to the list of valid words.
pub const MAX_CELLS: u64 = 1 << 24;

thread_local! {
    /// Cells left in the current scope (`None` outside any scope: unbounded).
    static CELLS_LEFT: Cell<Option<u64>> = const { Cell::new(None) };
}

/// Runs `f` with at most [`MAX_CELLS`] spent on suggestions, restoring the enclosing
/// scope's budget afterwards.
pub fn bounded<R>(f: impl FnOnce() -> R) -> R {
    let outer = CELLS_LEFT.with(|c| c.replace(Some(MAX_CELLS)));
    let r = f();
    CELLS_LEFT.with(|c| c.set(outer));
    r
}

/// Takes `cells` from the scope's budget; false when that would exceed it.
fn spend(cells: u64) -> bool {
    CELLS_LEFT.with(|c| match c.get() {
        None => true,
        Some(left) if left >= cells => {
            c.set(Some(left - cells));
            true
        }
        Some(_) => {
            c.set(Some(0));
            false
        }
    })
}

/// The candidate closest to `word`, if it is close enough to be a likely typo: the same word
/// in another case, or within an edit distance that grows with the word's length.
pub fn closest<'a>(word: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    if CELLS_LEFT.with(|c| c.get() == Some(0)) {
        return None;
    }
    let lower = word.to_lowercase();
    let len = word.chars().count();
    let budget = match len {
        0..=2 => 1,
        3..=5 => 2,
        _ => 3,
    };
    let mut best: Option<(usize, &'a str)> = None;
    for c in candidates {
        if c == word {
            continue;
        }
        // The distance is at least the difference in length: skip without computing it.
        let clen = c.chars().count();
        if clen.abs_diff(len) > budget {
            continue;
        }
        let d = if c.to_lowercase() == lower {
            0
        } else if spend((len as u64 + 1) * (clen as u64 + 1)) {
            strsim::damerau_levenshtein(word, c)
        } else {
            break;
        };
        if d <= budget && best.is_none_or(|(bd, _)| d < bd) {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

/// A help line: "did you mean `x`?" when a close candidate exists, else the list of valid
/// words (up to a dozen) or `fallback` when there are none.
pub fn hint<'a>(word: &str, candidates: &[&'a str], fallback: &str) -> String {
    if let Some(c) = closest(word, candidates.iter().copied()) {
        return format!("did you mean `{c}`?");
    }
    if candidates.is_empty() {
        return fallback.to_string();
    }
    let shown: Vec<String> = candidates.iter().take(12).map(|c| format!("`{c}`")).collect();
    let more = if candidates.len() > 12 { ", ..." } else { "" };
    format!("expected one of {}{more}", shown.join(", "))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_typos_and_case_slips() {
        let cands = ["param", "category", "trajectory", "net"];
        assert_eq!(closest("parm", cands), Some("param"));
        assert_eq!(closest("trajectroy", cands), Some("trajectory"));
        assert_eq!(closest("NET", cands), Some("net"));
        assert_eq!(closest("banana", cands), None);
    }

    #[test]
    fn a_bounded_scope_stops_suggesting_when_its_budget_is_spent() {
        let names: Vec<String> = (0..10_000).map(|i| format!("state{i:05}")).collect();
        let refs: Vec<&str> = names.iter().map(String::as_str).collect();
        assert_eq!(closest("state00042x", refs.iter().copied()), Some("state00042"));
        bounded(|| {
            // 10,000 candidates of 10 characters: 1.3 M cells per look-up, 12 fit.
            let found = (0..40).filter(|_| closest("state00042x", refs.iter().copied()).is_some()).count();
            assert!((10..=13).contains(&found), "{found}");
            // Spent: no more look-ups at all, not even a scan of the candidates.
            assert_eq!(closest("STATE00042", refs.iter().copied()), None);
        });
        // Outside the scope, unbounded again.
        assert_eq!(closest("state00042x", refs.iter().copied()), Some("state00042"));
    }

    #[test]
    fn hint_lists_candidates_when_nothing_is_close() {
        assert_eq!(hint("zzz", &["a", "b"], "-"), "expected one of `a`, `b`");
        assert_eq!(hint("aa", &["a", "b"], "-"), "did you mean `a`?");
        assert_eq!(hint("zzz", &[], "no names here"), "no names here");
    }
}
