//! The reference interpreter's fast paths change speed only: flat code for assigned values
//! and conditions (src/rapid/vm/flat.rs) gives the bits and the errors the general
//! evaluator gives, and statements that cannot wait, run at once (src/rapid/vm/waits.rs),
//! recover from errors as the futures do: RETRY, TRYNEXT, the retry limit, a handler that
//! waits.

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

/// A module that evaluates `e` as an assigned value (flat code) and as a FUNC's argument
/// (the general evaluator: arguments have no flat code), each in a routine whose handler
/// records ERRNO, and `c` as an IF condition (flat code) and as an argument.
fn module(e: &str, c: &str) -> String {
    format!(
        "MODULE M
  VAR num a{{4}} := [1.5, -2, 0, 7.25];
  PERS num p{{3}} := [0.125, -3, 1E+20];
  VAR bool bs{{3}} := [TRUE, FALSE, TRUE];
  VAR num x := 3;
  VAR num z := 0;
  VAR bool t := TRUE;
  VAR num r1 := -99;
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

proptest! {
    #![proptest_config(ProptestConfig { cases: 160, ..ProptestConfig::default() })]

    #[test]
    fn flat_code_gives_the_bits_and_errors_of_the_general_evaluator(e in num_expr(), c in bool_expr()) {
        let o = one(&module(&e, &c), &["r1", "r2", "e1", "e2", "c1", "c2", "ce1", "ce2"]);
        prop_assert!(o.error.is_none(), "{e} / {c}: {:?}", o.error);
        // the same error number (0 when none was raised) and, without one, the same bits
        prop_assert_eq!(num(&o, 2), num(&o, 3), "errors of {}", e);
        prop_assert_eq!(num(&o, 0).to_bits(), num(&o, 1).to_bits(), "value of {}", e);
        prop_assert_eq!(num(&o, 6), num(&o, 7), "errors of {}", c);
        if num(&o, 6) == 0.0 {
            let general = value(&o, 5).bool().expect("a bool");
            prop_assert_eq!(num(&o, 4) == 1.0, general, "value of {}", c);
        }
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
