//! Long explanations of every diagnostic code, for `skillc explain CODE`. Each stage keeps
//! its own `EXPLANATIONS`; this module only gathers them.

/// The explanations of every stage, in pipeline order.
pub const STAGES: &[&[(&str, &str)]] = &[
    crate::parse::EXPLANATIONS,
    crate::lower::EXPLANATIONS,
    crate::library::EXPLANATIONS,
    crate::check::EXPLANATIONS,
    crate::plan::EXPLANATIONS,
    crate::cell::EXPLANATIONS,
    crate::link::EXPLANATIONS,
    crate::controller::EXPLANATIONS,
    crate::sim::EXPLANATIONS,
    crate::plot::EXPLANATIONS,
    crate::kinematics::EXPLANATIONS,
    crate::estimate::EXPLANATIONS,
    crate::rapid::EXPLANATIONS,
    crate::rapid::vm::parse::EXPLANATIONS,
    crate::rapid::vm::error::EXPLANATIONS,
    crate::fmt::EXPLANATIONS,
    crate::interp::EXPLANATIONS,
    crate::sweep::EXPLANATIONS,
];

/// Every (code, explanation), in pipeline order.
pub fn all() -> Vec<(&'static str, &'static str)> {
    STAGES.iter().flat_map(|s| s.iter().copied()).collect()
}

/// The explanation of `code`. The `skillc::` prefix and the stage may be left out
/// (`unknown_state`, `lower::unknown_state`) when that leaves one match. On failure, returns
/// the closest code, if one is near.
pub fn lookup(code: &str) -> Result<(&'static str, &'static str), Option<&'static str>> {
    let all = all();
    if let Some(hit) = all.iter().find(|(c, _)| *c == code) {
        return Ok(*hit);
    }
    let suffix = format!("::{code}");
    let hits: Vec<_> = all.iter().filter(|(c, _)| c.ends_with(&suffix)).collect();
    if let [one] = hits.as_slice() {
        return Ok(**one);
    }
    let short: Vec<&str> = all.iter().map(|(c, _)| *c).collect();
    Err(crate::suggest::closest(code, short.iter().copied()).or_else(|| {
        let tail = code.rsplit("::").next().unwrap_or(code);
        all.iter()
            .map(|(c, _)| *c)
            .find(|c| crate::suggest::closest(tail, [c.rsplit("::").next().unwrap_or(c)]).is_some())
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_are_unique_and_namespaced() {
        let all = all();
        let mut seen = std::collections::HashSet::new();
        for (c, text) in &all {
            assert!(c.starts_with("skillc::"), "{c}");
            assert!(seen.insert(*c), "duplicate {c}");
            assert!(text.len() > 40, "{c} has a too short explanation");
        }
    }

    #[test]
    fn short_codes_resolve() {
        assert_eq!(lookup("lower::unknown_state").map(|x| x.0), Ok("skillc::lower::unknown_state"));
        assert_eq!(lookup("unknown_state").map(|x| x.0), Ok("skillc::lower::unknown_state"));
        assert_eq!(lookup("skillc::lower::unknwn_state").err(), Some(Some("skillc::lower::unknown_state")));
    }
}
