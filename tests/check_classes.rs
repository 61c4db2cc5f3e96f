//! The checker classes for tolerances, retry ceilings and sensor requirements, through the
//! text front end as an author writes them: the faults are caught with their codes, the
//! near misses (a tiny positive band, the ceiling itself, a requirement that is there) are
//! not, and hostile numbers (negative zero, 1e308) take the same path.

use skillc::check::Options;
use skillc::library::Library;

const INSERT: &str = include_str!("fixtures/check/invalid_retry_bound.skill");

/// The fixture's clean Insert (its `max f_jam` fault repaired), as `Insert2`.
fn clean() -> String {
    INSERT.replace("/*@*/max f_jam", "max retries").replace("skill Insert", "skill Insert2")
}

fn codes_with(text: &str, options: &Options) -> Vec<String> {
    let mut lib = Library::with_stdlib();
    let id = lib.add_source("author.skill", text.as_bytes());
    let compiled = lib.compile();
    let code = |d: &skillc::library::Diag| miette::Diagnostic::code(&d.error).map(|c| c.to_string()).unwrap_or_default();
    let mut out: Vec<String> = compiled.diagnostics.iter().filter(|d| d.source == id).map(code).collect();
    out.extend(compiled.check_with(&[id], options).iter().map(code));
    out
}

fn codes(text: &str) -> Vec<String> {
    codes_with(text, &Options::default())
}

fn has(codes: &[String], code: &str) -> bool {
    codes.iter().any(|c| c == code)
}

#[test]
fn the_clean_skill_raises_none_of_the_new_codes() {
    let c = codes(&clean());
    for code in ["skillc::check::non_positive_tolerance", "skillc::check::retry_bound_too_high", "skillc::check::condition_without_sensor"] {
        assert!(!has(&c, code), "{code} on the clean skill: {c:?}");
    }
}

#[test]
fn tolerances_must_be_positive() {
    let band = |v: &str| clean().replace("tolerance { pos = pos_tol; F = f_free }", &format!("tolerance {{ pos = pos_tol; F = {v} }}"));
    for bad in ["0 N", "-0 N", "-1 N", "0"] {
        assert!(has(&codes(&band(bad)), "skillc::check::non_positive_tolerance"), "{bad} accepted");
    }
    for good in ["1e-300 N", "0.3 N"] {
        assert!(!has(&codes(&band(good)), "skillc::check::non_positive_tolerance"), "{good} refused");
    }
    // Through a parameter's default.
    let by_param = clean().replace("param f_free: force = 0.3 N", "param f_free: force = 0 N");
    assert!(has(&codes(&by_param), "skillc::check::non_positive_tolerance"));
}

#[test]
fn retry_bounds_have_a_ceiling() {
    let bound = |b: &str| clean().replace("max retries", &format!("max {b}"));
    assert!(!has(&codes(&bound("100")), "skillc::check::retry_bound_too_high"), "the ceiling itself is accepted");
    for bad in ["101", "1000000000", "1e308"] {
        assert!(has(&codes(&bound(bad)), "skillc::check::retry_bound_too_high"), "max {bad} accepted");
    }
    let by_param = clean().replace("param retries: count = 3", "param retries: count = 5000");
    assert!(has(&codes(&by_param), "skillc::check::retry_bound_too_high"));
    // A configured ceiling.
    assert!(!has(&codes_with(&by_param, &Options { max_retries: 5000 }), "skillc::check::retry_bound_too_high"));
    assert!(has(&codes_with(&bound("3"), &Options { max_retries: 2 }), "skillc::check::retry_bound_too_high"));
}

#[test]
fn force_and_torque_conditions_need_their_sensors() {
    let no_force = clean().replace("sensors(force, position)", "sensors(position)");
    assert!(has(&codes(&no_force), "skillc::check::condition_without_sensor"));
    // Torque conditions need `torque`, which the skill does not list.
    let torque = clean().replace("interrupt descend -> back_off   when any F > approach.final", "interrupt descend -> back_off   when any T > approach.final");
    assert!(has(&codes(&torque), "skillc::check::condition_without_sensor"), "{:?}", codes(&torque));
    let with_torque = torque.replace("sensors(force, position)", "sensors(force, torque, position)");
    assert!(!has(&codes(&with_torque), "skillc::check::condition_without_sensor"), "{:?}", codes(&with_torque));
}

#[test]
fn a_composite_requires_what_its_parts_supervise() {
    let own = "skill MyPickAndInsert = PickUp + Transfer + Insert {\n  category assembly\n  requires tools(gripper) sensors(position)\n}\n";
    let c = codes(own);
    assert!(has(&c, "skillc::check::condition_without_sensor"), "{c:?}");
    let inherited = "skill MyPickAndInsert = PickUp + Transfer + Insert {\n  category assembly\n}\n";
    let c = codes(inherited);
    assert!(!has(&c, "skillc::check::condition_without_sensor"), "{c:?}");
}

#[test]
fn guards_that_hold_when_their_motion_starts() {
    let stdlib_insert = include_str!("../stdlib_skills/insert.skill").replace("skill Insert", "skill Insert2");
    assert!(!has(&codes(&stdlib_insert), "skillc::check::guard_holds_on_entry"));
    // The completion's operator swapped: Fy starts at 0 N, below the 0.8 N threshold.
    let swapped = stdlib_insert.replace("when Fy >= bottom.final", "when Fy <= bottom.final");
    assert!(has(&codes(&swapped), "skillc::check::guard_holds_on_entry"), "{:?}", codes(&swapped));
    // The threshold's sign flipped: 0 N >= -0.8 N.
    let flipped = stdlib_insert.replace("param f_crit_success: force = 0.8 N", "param f_crit_success: force = -0.8 N");
    assert!(has(&codes(&flipped), "skillc::check::guard_holds_on_entry"), "{:?}", codes(&flipped));
    // A pose comparison against the start itself.
    let at_start = stdlib_insert.replace("when Fy >= bottom.final", "when z >= approach.initial");
    assert!(has(&codes(&at_start), "skillc::check::guard_holds_on_entry"), "{:?}", codes(&at_start));
    // Undecidable from the template (the targets' values are the plan's): no diagnostic.
    let unknown = stdlib_insert.replace("when Fy >= bottom.final", "when z <= approach.final");
    assert!(!has(&codes(&unknown), "skillc::check::guard_holds_on_entry"), "{:?}", codes(&unknown));
    // Negative zero is zero: 0 N >= -0 N holds.
    let neg_zero = stdlib_insert.replace("param f_crit_success: force = 0.8 N", "param f_crit_success: force = -0 N");
    assert!(has(&codes(&neg_zero), "skillc::check::guard_holds_on_entry"), "{:?}", codes(&neg_zero));
}

/// Root cause first: a net item skipped for a syntax error leaves the checker a net without
/// it; of the chain of findings that follows, only the first is kept, after the syntax
/// error and marked as its consequence.
#[test]
fn follow_on_diagnostics_of_a_syntax_error_are_cut_to_one() {
    let stdlib_insert = include_str!("../stdlib_skills/insert.skill").replace("skill Insert", "skill Insert2");
    // T21's guard emptied: from its `when` (the guard is wrapped over two lines) to `max`.
    let t21 = stdlib_insert.find("T21:").expect("T21");
    let when = t21 + stdlib_insert[t21..].find("when").expect("when");
    let max = t21 + stdlib_insert[t21..].find("max retries").expect("max");
    for broken in [
        stdlib_insert.replace("TS3:  ok -> release", "TS3:  ok release"),
        format!("{}when  {}", &stdlib_insert[..when], &stdlib_insert[max..]),
    ] {
        let mut lib = Library::with_stdlib();
        let id = lib.add_source("author.skill", broken.as_bytes());
        let compiled = lib.compile();
        let mut diags: Vec<_> = compiled.diagnostics.iter().filter(|d| d.source == id).cloned().collect();
        diags.extend(compiled.check(&[id]));
        let kinds: Vec<&str> = diags
            .iter()
            .map(|d| match &d.error {
                skillc::library::FrontendError::Parse(_) => "parse",
                skillc::library::FrontendError::Consequence(_) => "consequence",
                _ => "other",
            })
            .collect();
        assert_eq!(kinds, ["parse", "consequence"], "{diags:#?}");
        assert!(diags[1].error.to_string().contains("probably a consequence of the syntax error above"));
    }
}

fn diags_of(text: &str) -> Vec<skillc::library::Diag> {
    let mut lib = Library::with_stdlib();
    let id = lib.add_source("author.skill", text.as_bytes());
    let compiled = lib.compile();
    let mut out: Vec<_> = compiled.diagnostics.iter().filter(|d| d.source == id).cloned().collect();
    out.extend(compiled.check(&[id]));
    out
}

/// `allow(...)` and `deny(...)` in a skill: the warnings named are silenced or made errors,
/// other diagnostics are untouched, unknown codes are refused with a suggestion.
#[test]
fn lints_in_the_skill_silence_or_deny_warnings() {
    // The fixture's `retries` is unused once the bound is a literal: one warning.
    let warned = clean().replace("max retries", "max 3");
    let unused = |d: &[skillc::library::Diag]| d.iter().filter(|d| miette::Diagnostic::code(&d.error).is_some_and(|c| c.to_string() == "skillc::check::unused_param")).count();
    let d = diags_of(&warned);
    assert_eq!(unused(&d), 1);
    assert!(d.iter().all(|d| !skillc::diagnostic::is_error(&d.error)), "only the warning");
    let with = |lint: &str| warned.replace("  activities Insert\n", &format!("  activities Insert\n  {lint}\n"));
    for allow in ["allow(unused_param)", "allow(skillc::check::unused_param)", "allow(unused_node, unused_param)"] {
        assert_eq!(unused(&diags_of(&with(allow))), 0, "{allow}");
    }
    let denied = diags_of(&with("deny(unused_param)"));
    assert_eq!(unused(&denied), 1);
    let e = denied.iter().find(|d| matches!(d.error, skillc::library::FrontendError::Denied(_))).expect("denied");
    assert!(skillc::diagnostic::is_error(&e.error));
    // The last lint naming a code wins.
    assert_eq!(unused(&diags_of(&with("deny(unused_param)\n  allow(unused_param)"))), 0);
    // Errors cannot be allowed.
    let bad_bound = clean().replace("max retries", "max 1000").replace("  activities Insert\n", "  activities Insert\n  allow(retry_bound_too_high)\n");
    assert!(has(&codes(&bad_bound), "skillc::check::retry_bound_too_high"));
    // Unknown codes.
    let c = diags_of(&with("allow(unused_parm)"));
    let e = c.iter().find(|d| miette::Diagnostic::code(&d.error).is_some_and(|c| c.to_string() == "skillc::lower::unknown_lint_code")).expect("refused");
    assert!(miette::Diagnostic::help(&e.error).is_some_and(|h| h.to_string().contains("did you mean `unused_param`")));
    // `allow` and `deny` stay usable as names.
    let named = warned.replace("back_off", "allow").replace("jammed", "deny");
    assert!(diags_of(&named).iter().all(|d| !skillc::diagnostic::is_error(&d.error)), "{:?}", codes(&named));
    // The formatter keeps lint items, and they compile the same.
    let src = with("allow(unused_node, unused_param)");
    let formatted = skillc::fmt::format(&src).expect("formats");
    assert!(formatted.contains("allow(unused_node, unused_param)"), "{formatted}");
    assert_eq!(unused(&diags_of(&formatted)), 0);
}

/// A composite's override that breaks a part's rule is reported at the override, in the
/// user's file, with the part named.
#[test]
fn errors_from_an_override_point_at_the_override() {
    for (value, code) in [("0", "skillc::check::invalid_retry_bound"), ("5000", "skillc::check::retry_bound_too_high")] {
        let src = format!("skill MyPI = PickUp + Transfer + Insert {{\n  category assembly\n  param Insert.retries = {value}\n}}\n");
        let d = diags_of(&src);
        let e = d.iter().find(|d| miette::Diagnostic::code(&d.error).is_some_and(|c| c.to_string() == code)).unwrap_or_else(|| panic!("{code}: {d:#?}"));
        let mut lib = Library::with_stdlib();
        let id = lib.add_source("author.skill", src.as_bytes());
        assert_eq!(e.source, id, "in the user's file");
        let at = miette::Diagnostic::labels(&e.error).and_then(|mut l| l.next()).map(|l| l.offset());
        assert_eq!(at, src.find("param Insert.retries"), "at the override");
        assert!(e.error.to_string().contains("`Insert.retries`"), "{}", e.error);
    }
    let src = "skill MyPI = PickUp + Transfer + Insert {\n  category assembly\n  param Insert.f_free = 0 N\n}\n";
    let d = diags_of(src);
    let e = d.iter().find(|d| miette::Diagnostic::code(&d.error).is_some_and(|c| c.to_string() == "skillc::check::non_positive_tolerance")).expect("the zero band");
    assert_eq!(miette::Diagnostic::labels(&e.error).and_then(|mut l| l.next()).map(|l| l.offset()), src.find("param Insert.f_free"));
}

/// `failure` exits: from a motion or tool state into a failure state; from the complete
/// state the quality criteria decide.
#[test]
fn failure_exits_lead_from_motions_to_failure_states() {
    let probe = include_str!("../docs/language.md");
    let start = probe.find("skill Probe").expect("the example");
    let end = start + probe[start..].find("```").expect("its end");
    let probe = &probe[start..end];
    assert!(codes(probe).is_empty(), "{:?}", codes(probe));
    // Into a success state.
    let into_success = probe.replace("failure search -> not_found", "failure search -> touched");
    assert!(has(&codes(&into_success), "skillc::check::failure_exit_misplaced"));
    // From the complete state.
    let from_complete = probe.replace("quality done -> not_found when Fz <= go.final", "failure done -> not_found when Fz <= go.final");
    assert!(has(&codes(&from_complete), "skillc::check::failure_exit_misplaced"));
    // A plain transition into a failure state is still no outcome.
    let plain = probe.replace("failure search -> not_found", "search -> not_found");
    assert!(has(&codes(&plain), "skillc::check::outcome_not_from_quality"));
}

/// `allow(...)` outside every skill applies to each skill of the file; a skill's own lint
/// wins; the formatter keeps the file-level item once.
#[test]
fn file_level_lints_apply_to_every_skill() {
    let one = clean().replace("max retries", "max 3");
    let two = one.replace("skill Insert2", "skill Insert3");
    let unused = |d: &[skillc::library::Diag]| d.iter().filter(|d| miette::Diagnostic::code(&d.error).is_some_and(|c| c.to_string() == "skillc::check::unused_param")).count();
    let plain = format!("{one}\n{two}");
    assert_eq!(unused(&diags_of(&plain)), 2);
    let file = format!("// header\nallow(unused_param)\n\n{one}\n{two}");
    assert_eq!(unused(&diags_of(&file)), 0);
    // Written after the skills, it applies to them all the same.
    assert_eq!(unused(&diags_of(&format!("{one}\n{two}\ndeny(unused_node)\nallow(unused_param)\n"))), 0);
    let overridden = file.replace("skill Insert3 {\n", "skill Insert3 {\n  deny(unused_param)\n");
    let d = diags_of(&overridden);
    assert_eq!(unused(&d), 1);
    assert!(d.iter().any(|d| matches!(d.error, skillc::library::FrontendError::Denied(_))));
    let formatted = skillc::fmt::format(&file).expect("formats");
    assert_eq!(formatted.matches("allow(unused_param)").count(), 1, "{formatted}");
    assert_eq!(unused(&diags_of(&formatted)), 0);
    assert_eq!(skillc::fmt::format(&formatted).expect("formats again"), formatted);
}
