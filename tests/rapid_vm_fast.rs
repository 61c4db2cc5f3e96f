//! The reference interpreter's fast paths change speed only: flat code for assigned values
//! and conditions (src/rapid/vm/flat.rs) gives the bits and the errors the general
//! evaluator gives, and statements that cannot wait, run at once (src/rapid/vm/waits.rs),
//! recover from errors as the futures do: RETRY, TRYNEXT, the retry limit, a handler that
//! waits. Straight runs of assignments (src/rapid/vm/runs.rs) leave the data, the errors
//! and the cycle's statement budget as the statements one at a time do.

use nalgebra::Isometry3;
use proptest::prelude::*;

use skillc::rapid::vm::load::{load, Environment, PersTable};
use skillc::rapid::vm::parse::parse_module;
use skillc::rapid::vm::sched::{run, Outcome, Setup, TaskSpec, UnitSpec};
use skillc::rapid::vm::value::Value;
use skillc::sim::{Scene, SimConfig, Simulator};

fn one(module: &str, vars: &[&str]) -> Outcome {
    let m = parse_module(module).expect("parses");
    let setup = Setup {
        tasks: vec![TaskSpec { name: "T_ROB_R".into(), modules: vec![0], unit: Some("ROB_R".into()) }],
        units: vec![UnitSpec { name: "ROB_R".into(), tool: Isometry3::identity(), arm_angle: None }],
        signals: vec![],
        max_time: 60.0,
        watch: vec![],
        watch_vars: vars.iter().map(|s| s.to_string()).collect(),
        trace: false,
    };
    let mut sim = Simulator::new(SimConfig::default(), &Scene::default()).expect("simulator");
    run(&setup, &[m], &mut sim).expect("loads")
}

fn value(o: &Outcome, i: usize) -> Value {
    o.tasks[0].vars[i].clone().expect("declared")
}

fn num(o: &Outcome, i: usize) -> f64 {
    value(o, i).num().expect("a number")
}

/// A number expression over literals, data, elements at literal indices (some out of
/// bounds), arithmetic (division by zero included) and `Abs`.
fn num_expr() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        (-4i32..5).prop_map(|n| n.to_string()),
        Just("0.1".to_string()),
        Just("2.5".to_string()),
        Just("x".to_string()),
        Just("z".to_string()),
        (0u32..6).prop_map(|k| format!("a{{{k}}}")),
        (0u32..5).prop_map(|k| format!("p{{{k}}}")),
    ];
    leaf.prop_recursive(4, 24, 2, |inner| {
        prop_oneof![
            (inner.clone(), prop_oneof![Just("+"), Just("-"), Just("*"), Just("/")], inner.clone()).prop_map(|(a, op, b)| format!("({a} {op} {b})")),
            inner.clone().prop_map(|a| format!("-({a})")),
            inner.prop_map(|a| format!("Abs({a})")),
        ]
    })
}

/// A truth expression: comparisons of number expressions, bool data and elements, logic.
fn bool_expr() -> impl Strategy<Value = String> {
    let leaf = prop_oneof![
        (num_expr(), prop_oneof![Just("<"), Just("<="), Just(">"), Just(">=")], num_expr()).prop_map(|(a, op, b)| format!("({a} {op} {b})")),
        Just("t".to_string()),
        (0u32..4).prop_map(|k| format!("bs{{{k}}}")),
        Just("TRUE".to_string()),
    ];
    leaf.prop_recursive(3, 12, 2, |inner| {
        prop_oneof![
            (inner.clone(), prop_oneof![Just("AND"), Just("OR"), Just("XOR")], inner.clone()).prop_map(|(a, op, b)| format!("({a} {op} {b})")),
            inner.prop_map(|a| format!("NOT ({a})")),
        ]
    })
}

/// The data the generated expressions read and write.
const DATA: &str = "  VAR num a{4} := [1.5, -2, 0, 7.25];
  PERS num p{3} := [0.125, -3, 1E+20];
  VAR bool bs{3} := [TRUE, FALSE, TRUE];
  VAR num x := 3;
  VAR num z := 0;
  VAR bool t := TRUE;
";

/// A module that evaluates `e` as an assigned value (flat code) and as a FUNC's argument
/// (the general evaluator: arguments have no flat code), each in a routine whose handler
/// records ERRNO, and `c` as an IF condition (flat code) and as an argument.
fn module(e: &str, c: &str) -> String {
    format!(
        "MODULE M
{DATA}  VAR num r1 := -99;
  VAR num r2 := -99;
  VAR num e1 := 0;
  VAR num e2 := 0;
  VAR num c1 := -1;
  VAR bool c2 := FALSE;
  VAR num ce1 := 0;
  VAR num ce2 := 0;
  FUNC num SameN(num v)
    RETURN v;
  ENDFUNC
  FUNC bool SameB(bool v)
    RETURN v;
  ENDFUNC
  PROC flat()
    r1 := {e};
  ERROR
    e1 := ERRNO;
    TRYNEXT;
  ENDPROC
  PROC general()
    r2 := SameN({e});
  ERROR
    e2 := ERRNO;
    TRYNEXT;
  ENDPROC
  PROC flat_cond()
    IF {c} THEN
      c1 := 1;
    ELSE
      c1 := 0;
    ENDIF
  ERROR
    ce1 := ERRNO;
    TRYNEXT;
  ENDPROC
  PROC general_cond()
    c2 := SameB({c});
  ERROR
    ce2 := ERRNO;
    TRYNEXT;
  ENDPROC
  PROC main()
    flat;
    general;
    flat_cond;
    general_cond;
  ENDPROC
ENDMODULE
"
    )
}

/// Runs [`module`] of `e` and `c`: the same error number (0 when none was raised) from the
/// flat code and the general evaluator, and without one the same bits.
fn flat_matches_general(e: &str, c: &str) -> Result<(), TestCaseError> {
    let o = one(&module(e, c), &["r1", "r2", "e1", "e2", "c1", "c2", "ce1", "ce2"]);
    prop_assert!(o.error.is_none(), "{e} / {c}: {:?}", o.error);
    prop_assert_eq!(num(&o, 2), num(&o, 3), "errors of {}", e);
    prop_assert_eq!(num(&o, 0).to_bits(), num(&o, 1).to_bits(), "value of {}", e);
    prop_assert_eq!(num(&o, 6), num(&o, 7), "errors of {}", c);
    if num(&o, 6) == 0.0 {
        let general = value(&o, 5).bool().expect("a bool");
        prop_assert_eq!(num(&o, 4) == 1.0, general, "value of {}", c);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, ..ProptestConfig::default() })]

    #[test]
    fn flat_code_gives_the_bits_and_errors_of_the_general_evaluator(e in num_expr(), c in bool_expr()) {
        flat_matches_general(&e, &c)?;
    }
}

/// An element, in bounds or not (ERR_OUTOFBND), of num data.
fn element() -> impl Strategy<Value = String> {
    prop_oneof![(0u32..6).prop_map(|k| format!("a{{{k}}}")), (1u32..5).prop_map(|k| format!("p{{{k}}}"))]
}

/// What the background task computes: sums of element products after a first term (the
/// rotation's rows), and chains of element comparisons ORed (the band test), written as
/// RAPID reads them, left to right without brackets.
fn sums_and_bands() -> impl Strategy<Value = (String, String)> {
    let first = prop_oneof![element(), Just("x".to_string()), Just("0.5".to_string())];
    let product = (element(), element()).prop_map(|(a, b)| format!("{a} * {b}"));
    let sum = (first, proptest::collection::vec(product, 1..4)).prop_map(|(f, ps)| format!("{f} + {}", ps.join(" + ")));
    let cmp = (element(), prop_oneof![Just("<"), Just("<="), Just(">"), Just(">=")], element()).prop_map(|(a, op, b)| format!("{a} {op} {b}"));
    let band = proptest::collection::vec(cmp, 2..6).prop_map(|cs| cs.join(" OR "));
    (sum, band)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, ..ProptestConfig::default() })]

    #[test]
    fn fused_sums_and_bands_give_the_bits_and_errors_of_the_general_evaluator((e, c) in sums_and_bands()) {
        flat_matches_general(&e, &c)?;
    }
}

#[test]
fn an_error_in_a_block_run_at_once_is_retried_and_limited_like_any_other() {
    // `Bump` never waits, so its IF body runs at once; the division raises there, its
    // handler fixes the divisor and retries; then a second error is retried to the limit.
    let m = "MODULE M
  VAR num d := 0;
  VAR num tries := 0;
  VAR num r := 0;
  PROC Bump()
    IF d >= 0 THEN
      r := 10 / d;
    ENDIF
  ERROR
    tries := tries + 1;
    d := 4;
    RETRY;
  ENDPROC
  PROC main()
    Bump;
  ENDPROC
ENDMODULE
";
    let o = one(m, &["r", "tries"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    assert_eq!((num(&o, 0), num(&o, 1)), (2.5, 1.0));
    let limited = m.replace("    d := 4;\n", "");
    let o = one(&limited, &["r", "tries"]);
    let err = o.error.as_ref().expect("the retry limit stops the task").to_string();
    assert!(err.contains("ERR_EXCRTYMAX"), "{err}");
    assert_eq!(num(&o, 1), 5.0, "RETRY runs four times, the fifth is refused");
}

#[test]
fn a_handler_that_waits_still_takes_an_error_of_a_block() {
    // The handler waits, so the IF around the division runs as a future (see
    // src/rapid/vm/waits.rs); the handler's WaitTime takes controller time.
    let m = "MODULE M
  VAR num d := 0;
  VAR num r := 0;
  VAR num waited := 0;
  PROC main()
    VAR clock k;
    ClkStart k;
    IF d >= 0 THEN
      r := 10 / d;
    ENDIF
    waited := ClkRead(k);
  ERROR
    WaitTime 0.1;
    d := 5;
    RETRY;
  ENDPROC
ENDMODULE
";
    let o = one(m, &["r", "waited"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    assert_eq!(num(&o, 0), 2.0);
    assert!(num(&o, 1) >= 0.1 - 1e-9, "the handler waited: {}", num(&o, 1));
}

fn waits_of(module: &str) -> Vec<(String, bool)> {
    let m = parse_module(module).expect("parses");
    let p = load(&[&m], &Environment::default(), &mut PersTable::default()).expect("loads");
    p.routines.iter().map(|r| (r.name.clone(), r.waits)).collect()
}

#[test]
fn a_routine_waits_when_it_or_a_routine_it_calls_waits() {
    let m = "MODULE M
  VAR num n := 0;
  PROC Deep()
    WaitTime 0.1;
  ENDPROC
  PROC Middle()
    IF n > 0 THEN
      Deep;
    ENDIF
  ENDPROC
  PROC Top()
    Middle;
  ENDPROC
  PROC Plain()
    n := n + 1;
  ENDPROC
  PROC CallsPlain()
    Plain;
    Again;
  ENDPROC
  PROC Again()
    IF n < 3 THEN
      Again;
    ENDIF
  ENDPROC
  PROC Handles()
    n := 1 / n;
  ERROR
    WaitTime 0.004;
    TRYNEXT;
  ENDPROC
  PROC main()
    Top;
    CallsPlain;
  ENDPROC
ENDMODULE
";
    let w = waits_of(m);
    let get = |n: &str| w.iter().find(|(r, _)| r == n).map(|(_, b)| *b).expect("routine");
    assert!(get("Deep") && get("Middle") && get("Top") && get("main"), "{w:?}");
    assert!(!get("Plain") && !get("CallsPlain") && !get("Again"), "recursion without a wait does not wait: {w:?}");
    assert!(get("Handles"), "a waiting handler makes its routine wait: {w:?}");
}

/// A target of an assignment in a straight run: locals, task data, elements in and out of
/// bounds, a persistent's element, a bool (a type error) and a constant (refused).
fn target() -> impl Strategy<Value = &'static str> {
    prop_oneof![
        Just("l"),
        Just("x"),
        Just("z"),
        Just("a{1}"),
        Just("a{4}"),
        Just("a{5}"),
        Just("p{2}"),
        Just("t"),
        Just("k"),
    ]
}

/// `stmts` as the body of a routine whose handler counts the errors, sums their numbers
/// and goes on with the next statement; run once as written (consecutive assignments: a
/// straight run, src/rapid/vm/runs.rs) and once with a statement between every two (one
/// at a time, the statement between on the same line), each on fresh data.
fn runs_module(stmts: &[(String, String)], apart: bool) -> String {
    // on the same line, so that messages name the same lines
    let sep = if apart { " gap := TRUE;" } else { "" };
    let body: String = stmts.iter().map(|(t, e)| format!("    {t} := {e};{sep}\n")).collect();
    format!(
        "MODULE M
{DATA}  CONST num k := 2;
  VAR bool gap := FALSE;
  VAR num errs := 0;
  VAR num errsum := 0;
  VAR num lout := 0;
  PROC straight()
    VAR num l := 0.5;
{body}    lout := l;
  ERROR
    errs := errs + 1;
    errsum := errsum + ERRNO;
    TRYNEXT;
  ENDPROC
  PROC main()
    straight;
  ENDPROC
ENDMODULE
"
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 120, ..ProptestConfig::default() })]

    /// A straight run of assignments leaves the data as the statements one at a time do,
    /// to the bit, and raises the same errors at the same statements (a run stops before
    /// a statement it cannot take, the general path raises there, and the next run starts
    /// after it).
    #[test]
    fn a_straight_run_does_what_the_statements_one_at_a_time_do(
        stmts in proptest::collection::vec((target(), num_expr().prop_map(|e| e.replace("a{0}", "l"))), 2..7)
    ) {
        let stmts: Vec<(String, String)> = stmts.into_iter().map(|(t, e)| (t.to_string(), e)).collect();
        let vars = ["x", "z", "a", "p", "t", "errs", "errsum", "lout"];
        let run = one(&runs_module(&stmts, false), &vars);
        let apart = one(&runs_module(&stmts, true), &vars);
        prop_assert_eq!(run.error.as_ref().map(|e| e.to_string()), apart.error.as_ref().map(|e| e.to_string()));
        for (i, v) in vars.iter().enumerate() {
            prop_assert_eq!(format!("{:?}", run.tasks[0].vars[i]), format!("{:?}", apart.tasks[0].vars[i]), "{} after {:?}", v, stmts);
        }
    }
}

#[test]
fn straight_runs_are_marked_where_two_or_more_assignments_follow_each_other() {
    let m = parse_module(&runs_module(&[("x".into(), "x + 1".into()), ("a{2}".into(), "x * 2".into()), ("t".into(), "1 + 1".into()), ("z".into(), "x - 1".into())], false)).expect("parses");
    let p = load(&[&m], &Environment::default(), &mut PersTable::default()).expect("loads");
    let r = p.routines.iter().find(|r| r.name == "straight").expect("the routine");
    // four assignments of flat numbers to num places by their form (that `t` is a bool
    // is found when the run reaches it, which then stops); a run is two or more, so the
    // last alone is none; `lout := l` has no flat code (a bare datum)
    let runs: Vec<u32> = r.body.iter().map(|s| s.run).collect();
    assert_eq!(runs, vec![4, 3, 2, 0, 0], "{runs:?}");
    let m = parse_module(&runs_module(&[("x".into(), "x + 1".into()), ("k".into(), "x * 2".into()), ("a{2}".into(), "1 + 1".into()), ("x{1,2}".into(), "1 + 1".into()), ("z".into(), "x - 1".into())], false)).expect("parses");
    let p = load(&[&m], &Environment::default(), &mut PersTable::default()).expect("loads");
    let r = p.routines.iter().find(|r| r.name == "straight").expect("the routine");
    // the constant `k` and the two-index place are not taken: no run of two anywhere
    let runs: Vec<u32> = r.body.iter().map(|s| s.run).collect();
    assert_eq!(runs, vec![0, 0, 0, 0, 0, 0], "{runs:?}");
}

#[test]
fn a_busy_loop_of_straight_runs_is_stopped_at_the_budget() {
    let m = "MODULE M
  VAR num a := 0;
  VAR num b := 0;
  PROC main()
    WHILE TRUE DO
      a := a + 1;
      b := b + 2;
    ENDWHILE
  ENDPROC
ENDMODULE
";
    let o = one(m, &["a", "b"]);
    match &o.error {
        Some(skillc::rapid::vm::error::VmError::BusyLoop { count, at, .. }) => {
            // the budget is counted statement by statement: the WHILE, then two per pass,
            // so the statement past the budget (an odd count) is a pass's second
            assert_eq!(*count, skillc::rapid::vm::exec::STATEMENTS_PER_CYCLE + 1);
            assert_eq!(at.pos.line, 7, "the second assignment of the pass that crosses the budget");
            assert_eq!((num(&o, 0), num(&o, 1)), (1_000_000.0, 1_999_998.0), "the passes before it ran whole");
        }
        other => panic!("{other:?}"),
    }
}
