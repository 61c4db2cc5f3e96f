//! What a failed item expected, in words: pest's positives and negatives turned into the
//! diagnostic's "expected ..." list.

#[allow(clippy::wildcard_imports)]
use super::*;

pub(super) fn fail_of(e: &pest::error::Error<Rule>, base: usize) -> Fail {
    let epos = match e.location {
        InputLocation::Pos(x) => x,
        InputLocation::Span((s, _)) => s,
    };
    // Pest places the error where the last rule failed; with error detail it also knows the
    // furthest literal it tried. Prefer the furthest point when a literal we can name was
    // expected there (`tools(a b` fails at `b`, expecting `,` or `)`).
    let punct_at = |a: &pest::error::Error<Rule>| -> (usize, BTreeSet<String>) {
        let Some(att) = a.parse_attempts() else { return (0, BTreeSet::new()) };
        let toks = att
            .expected_tokens()
            .iter()
            .map(|t| t.to_string())
            .filter(|t| PUNCT.contains(&t.as_str()))
            .map(|t| format!("`{t}`"))
            .collect();
        (att.max_position, toks)
    };
    let (apos, atoks) = punct_at(e);
    let mut expected = BTreeSet::new();
    let pos = if apos > epos && !atoks.is_empty() {
        expected = atoks;
        apos
    } else {
        if let ErrorVariant::ParsingError { positives, .. } = &e.variant {
            for r in positives {
                if let Some(d) = describe(*r) {
                    expected.insert(d.to_string());
                }
            }
        }
        if apos == epos {
            expected.extend(atoks);
        }
        epos
    };
    Fail { pos: base + pos, expected }
}

/// Punctuation worth naming in "expected" lists (letters inside atomic rules are not).
pub(super) const PUNCT: &[&str] = &["{", "}", "(", ")", "[", "]", ":", ";", ",", "=", "->", "+", "!", "<", "<=", ">", ">=", "!="];

pub(super) fn join_expected(set: &BTreeSet<String>) -> String {
    let v: Vec<&String> = set.iter().collect();
    match v.len() {
        0 => "something else".to_string(),
        1 => v[0].clone(),
        _ => {
            let (last, rest) = v.split_last().map_or((v[0], &v[..0]), |(l, r)| (*l, r));
            format!("{} or {}", rest.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(", "), last)
        }
    }
}

/// A reader's name for what a rule matches.
pub(super) fn describe(r: Rule) -> Option<&'static str> {
    Some(match r {
        Rule::EOI => "end of item",
        Rule::ident | Rule::qualified | Rule::label => "a name",
        Rule::word | Rule::state_kind | Rule::transition_kind | Rule::param_type => "a word",
        Rule::number => "a number",
        Rule::quantity => "a number",
        Rule::unit => "a unit",
        Rule::string => "a string",
        Rule::value => "a value",
        Rule::dim | Rule::select_word | Rule::dim_list | Rule::cond_dims | Rule::dim_select => "a dim name",
        Rule::node_type => "a node type",
        Rule::interpolation => "an interpolation",
        Rule::command => "a command",
        Rule::control_mode => "a control mode",
        Rule::node_state_ref | Rule::ref_node => "`NODE.initial` or `NODE.final`",
        Rule::side => "`initial` or `final`",
        Rule::operator => "a comparison (`<`, `<=`, `=`, `!=`, `>=`, `>`)",
        Rule::quantifier => "`any` or `all`",
        Rule::negation => "`!`",
        Rule::skill_head | Rule::k_skill => "`skill`",
        Rule::category | Rule::k_category => "`category`",
        Rule::description | Rule::k_description => "`description`",
        Rule::activities | Rule::k_activities => "`activities`",
        Rule::requires | Rule::k_requires => "`requires`",
        Rule::lint | Rule::k_allow | Rule::k_deny => "`allow(...)` or `deny(...)`",
        Rule::lint_code => "a diagnostic code",
        Rule::tools | Rule::k_tools => "`tools`",
        Rule::sensors | Rule::k_sensors => "`sensors`",
        Rule::param_decl | Rule::k_param => "`param`",
        Rule::input_mask | Rule::k_input => "`input`",
        Rule::trajectory | Rule::k_trajectory | Rule::trajectory_head => "`trajectory`",
        Rule::node_decl | Rule::k_node => "`node`",
        Rule::r1_rule | Rule::k_map | Rule::map_head => "`map`",
        Rule::net | Rule::k_net | Rule::net_head => "`net`",
        Rule::r2_rule | Rule::k_rule => "`rule`",
        Rule::target_ref | Rule::k_target => "`target(k)`",
        Rule::offset_block | Rule::k_offset => "`+ offset { ... }`",
        Rule::with_block | Rule::k_with => "`with`",
        Rule::tolerance_block | Rule::k_tolerance => "`tolerance`",
        Rule::when_clause | Rule::k_when => "`when`",
        Rule::retry_bound | Rule::k_max => "`max`",
        Rule::priority | Rule::k_priority => "`priority`",
        Rule::controls | Rule::k_controls => "`controls`",
        Rule::supervises | Rule::k_supervises => "`supervises`",
        Rule::unproductive => "`unproductive`",
        Rule::interrupt_mark | Rule::k_interrupt => "`interrupt`",
        Rule::unit_attr | Rule::k_on => "`on`",
        Rule::k_and => "`and`",
        Rule::tool_finished | Rule::k_tool => "`tool finished`",
        Rule::motion_finished | Rule::k_motion => "`motion finished`",
        Rule::k_finished => "`finished`",
        Rule::handover | Rule::k_until => "`until STATE`",
        Rule::condition => "a condition",
        Rule::r1_side => "`initial =` or `final =`",
        Rule::state_decl | Rule::state_head => "a state",
        Rule::transition => "a transition",
        Rule::assign | Rule::assign_block => "an assignment `DIMS = VALUE`",
        Rule::r2_source => "`NODE.SIDE[DIMS]`",
        _ => return None,
    })
}
