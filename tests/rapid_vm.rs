//! The RAPID reference interpreter on small modules written for the purpose: error
//! recovery (RETRY, TRYNEXT, RAISE, the retry limit), control flow, persistents shared
//! between tasks, rendezvous with and without timeout, moves and searches on the
//! simulator, and the budgets that keep a run from hanging.

use nalgebra::Isometry3;

use skillc::rapid::vm::parse::parse_module;
use skillc::rapid::vm::sched::{run, Outcome, Setup, SignalSpec, SignalUse, TaskSpec, UnitSpec};
use skillc::rapid::vm::value::Value;
use skillc::rapid::vm::VmError;
use skillc::sim::{Scene, SimConfig, Simulator};

fn sim() -> Simulator {
    Simulator::new(SimConfig::default(), &Scene::default()).expect("simulator")
}

fn units() -> Vec<UnitSpec> {
    ["ROB_R", "ROB_L"].iter().map(|n| UnitSpec { name: n.to_string(), tool: Isometry3::identity(), arm_angle: None }).collect()
}

/// Runs modules: each task is (name, module index, unit).
fn run_tasks(mods: &[&str], tasks: &[(&str, usize, Option<&str>)], watch_vars: &[&str]) -> Result<Outcome, VmError> {
    let modules: Vec<_> = mods.iter().map(|m| parse_module(m).expect("parses")).collect();
    let setup = Setup {
        tasks: tasks.iter().map(|(n, m, u)| TaskSpec { name: n.to_string(), modules: vec![*m], unit: u.map(str::to_string) }).collect(),
        units: units(),
        signals: vec![SignalSpec { name: "aiFz_R".into(), kind: SignalUse::Force("ROB_R".into(), 2) }],
        max_time: 60.0,
        watch: vec![],
        watch_vars: watch_vars.iter().map(|s| s.to_string()).collect(),
        trace: false,
    };
    let mut s = sim();
    run(&setup, &modules, &mut s)
}

fn one(module: &str, vars: &[&str]) -> Outcome {
    run_tasks(&[module], &[("T_ROB_R", 0, Some("ROB_R"))], vars).expect("loads")
}

fn var(o: &Outcome, task: usize, i: usize) -> f64 {
    o.tasks[task].vars[i].as_ref().and_then(Value::num).expect("a number")
}

#[test]
fn retry_runs_the_failing_statement_again_and_trynext_goes_on() {
    let m = "MODULE M
  VAR num n := 0;
  VAR num tries := 0;
  VAR num after := 0;
  PROC main()
    tries := tries + 1;
    n := 10 / (tries - 2);
    after := 1;
    n := 1 / 0;
    after := 2;
  ERROR
    IF ERRNO = ERR_DIVZERO AND tries < 3 THEN
      tries := tries + 1;
      RETRY;
    ENDIF
    TRYNEXT;
  ENDPROC
ENDMODULE
";
    let o = one(m, &["n", "tries", "after"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    // tries=1 raises at 10/(1-2)? no: 10/-1 = -10; the first division is fine.
    assert_eq!(var(&o, 0, 0), -10.0);
    // 1/0 raises; the handler retries it (tries 2, then 3), then TRYNEXT goes on to `after := 2`.
    assert_eq!(var(&o, 0, 1), 3.0);
    assert_eq!(var(&o, 0, 2), 2.0);
}

#[test]
fn raise_in_a_handler_reaches_the_callers_handler() {
    let m = "MODULE M
  VAR errnum e_mine := -1;
  VAR num seen := 0;
  VAR num after := 0;
  PROC main()
    BookErrNo e_mine;
    inner;
    after := 1;
  ERROR
    IF ERRNO = e_mine THEN
      seen := 1;
      TRYNEXT;
    ENDIF
    RAISE;
  ENDPROC
  PROC inner()
    RAISE e_mine;
    seen := 99;
  ERROR
    RAISE;
  ENDPROC
ENDMODULE
";
    let o = one(m, &["seen", "after"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    assert_eq!(var(&o, 0, 0), 1.0, "main's handler took the error raised in inner");
    assert_eq!(var(&o, 0, 1), 1.0, "TRYNEXT went on after the call");
}

#[test]
fn an_unhandled_error_stops_the_task_at_the_line_that_raised_it() {
    let m = "MODULE M
  PROC main()
    sub;
  ENDPROC
  PROC sub()
    VAR num x;
    x := 1;
    x := x / 0;
  ENDPROC
ENDMODULE
";
    let o = one(m, &[]);
    match o.error {
        Some(VmError::Unhandled { errno_name, at, .. }) => {
            assert_eq!(errno_name, "ERR_DIVZERO");
            assert_eq!(at.pos.line, 8);
            assert_eq!(at.routine.as_deref(), Some("sub"));
        }
        other => panic!("expected an unhandled error, got {other:?}"),
    }
}

#[test]
fn retry_past_the_system_limit_raises_err_excrtymax_unless_the_count_is_reset() {
    let body = |reset: &str| {
        format!(
            "MODULE M
  VAR num tries := 0;
  PROC main()
    bump_tries;
  ERROR
    {reset}
    RETRY;
  ENDPROC
  PROC bump_tries()
    tries := tries + 1;
    IF tries < 7 RAISE 5;
  ENDPROC
ENDMODULE
"
        )
    };
    let o = one(&body(""), &["tries"]);
    match &o.error {
        Some(VmError::Unhandled { errno_name, .. }) => assert_eq!(errno_name, "ERR_EXCRTYMAX"),
        other => panic!("expected ERR_EXCRTYMAX, got {other:?}"),
    }
    let o = one(&body("ResetRetryCount;"), &["tries"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    assert_eq!(var(&o, 0, 0), 7.0);
}

#[test]
fn loops_tests_functions_and_reference_parameters() {
    let m = "MODULE M
  VAR num sum := 0;
  VAR num picked := 0;
  VAR num a{3} := [1, 2, 3];
  VAR num w := 0;
  PROC main()
    FOR i FROM 1 TO 3 DO
      sum := sum + a{i};
    ENDFOR
    FOR i FROM 3 TO 1 DO
      sum := sum + i * 10;
    ENDFOR
    WHILE w < 5 DO
      w := w + 2;
    ENDWHILE
    TEST sum
    CASE 1, 2:
      picked := 1;
    CASE 66:
      picked := twice(33);
    DEFAULT:
      picked := -1;
    ENDTEST
    bump w;
  ENDPROC
  FUNC num twice(num x)
    RETURN 2 * x;
  ENDFUNC
  PROC bump(INOUT num v)
    v := v + 100;
  ENDPROC
ENDMODULE
";
    let o = one(m, &["sum", "picked", "w"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    assert_eq!(var(&o, 0, 0), 66.0);
    assert_eq!(var(&o, 0, 1), 66.0);
    assert_eq!(var(&o, 0, 2), 106.0);
}

#[test]
fn a_persistent_is_shared_by_name_and_waituntil_polls_it() {
    let a = "MODULE A
  PERS bool b_go := FALSE;
  VAR num seen_at := 0;
  PROC main()
    WaitUntil b_go;
    seen_at := ClkRead(k);
  ENDPROC
  VAR clock k;
ENDMODULE
";
    let b = "MODULE B
  PERS bool b_go := FALSE;
  PROC main()
    WaitTime 0.5;
    b_go := TRUE;
    WHILE TRUE DO
      WaitTime 0.004;
    ENDWHILE
  ENDPROC
ENDMODULE
";
    let o = run_tasks(&[a, b], &[("T_ROB_R", 0, Some("ROB_R")), ("T_BG", 1, None)], &[]).expect("loads");
    assert!(o.error.is_none(), "{:?}", o.error);
    // The flag rose at 0.5 s; WaitUntil polls every 0.1 s, so the motion task ends at the
    // first poll after it, and the background loop ends with the run.
    let end = o.tasks[0].time.expect("ended");
    assert!((0.5..=0.61).contains(&end), "ended at {end}");
    assert!(o.tasks[1].time.is_none());
}

const SYNC: &str = "MODULE S
  PERS tasks t_all{2} := [[\"T_ROB_R\"],[\"T_ROB_L\"]];
  VAR syncident s_one;
  VAR syncident s_two;
  VAR num n_res := 0;
  PROC main()
    IF GetTaskName() = \"T_ROB_R\" THEN
      WaitTime 1;
      WaitSyncTask s_one, t_all \\TimeOut:=5;
    ELSE
      WaitSyncTask s_one, t_all \\TimeOut:=5;
    ENDIF
    n_res := 1;
  ERROR
    IF ERRNO = ERR_WAITSYNCTASK THEN
      n_res := 7;
      RETURN;
    ENDIF
    RAISE;
  ENDPROC
ENDMODULE
";

#[test]
fn waitsynctask_meets_and_times_out() {
    let tasks = [("T_ROB_R", 0, Some("ROB_R")), ("T_ROB_L", 0, Some("ROB_L"))];
    let o = run_tasks(&[SYNC], &tasks, &["n_res"]).expect("loads");
    assert!(o.error.is_none(), "{:?}", o.error);
    assert_eq!(var(&o, 0, 0), 1.0);
    assert_eq!(var(&o, 1, 0), 1.0);
    let tl = o.tasks[1].time.expect("ended");
    assert!((1.0..1.02).contains(&tl), "the left arm waited for the right one: {tl}");
    // Different sync points: both time out after 5 s and take their handlers.
    let split = SYNC.replacen("WaitSyncTask s_one, t_all \\TimeOut:=5;\n    ELSE\n      WaitSyncTask s_one", "WaitSyncTask s_one, t_all \\TimeOut:=5;\n    ELSE\n      WaitSyncTask s_two", 1);
    assert_ne!(split, SYNC);
    let o = run_tasks(&[&split], &tasks, &["n_res"]).expect("loads");
    assert!(o.error.is_none(), "{:?}", o.error);
    assert_eq!(var(&o, 0, 0), 7.0);
    assert_eq!(var(&o, 1, 0), 7.0);
}

#[test]
fn a_rendezvous_nobody_else_reaches_without_timeout_is_a_deadlock_with_each_tasks_line() {
    let m = SYNC.replace(" \\TimeOut:=5", "").replacen("ELSE\n      WaitSyncTask s_one", "ELSE\n      WaitSyncTask s_two", 1);
    let o = run_tasks(&[&m], &[("T_ROB_R", 0, Some("ROB_R")), ("T_ROB_L", 0, Some("ROB_L"))], &[]).expect("loads");
    match o.error {
        Some(VmError::Deadlock { waiting, .. }) => {
            assert_eq!(waiting.len(), 2);
            assert_eq!(waiting[0].task, "T_ROB_R");
            assert_eq!(waiting[0].at.pos.line, 9);
            assert_eq!(waiting[1].at.pos.line, 11);
        }
        other => panic!("expected a deadlock, got {other:?}"),
    }
}

#[test]
fn movel_moves_the_arm_and_crobt_reads_it_back() {
    let m = "MODULE M
  VAR robtarget p;
  VAR num x := 0;
  VAR num z := 0;
  PROC main()
    p := CRobT(\\Tool:=tool0 \\WObj:=wobj0);
    MoveL Offs(p, 10, 0, -20), v100, fine, tool0 \\WObj:=wobj0;
    p := CRobT(\\Tool:=tool0);
    x := p.trans.x;
    z := p.trans.z;
  ENDPROC
ENDMODULE
";
    let start = SimConfig::default().arms[0].start;
    let o = one(m, &["x", "z"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    assert!((var(&o, 0, 0) - (start[0] + 10.0)).abs() < 0.05, "x {}", var(&o, 0, 0));
    assert!((var(&o, 0, 1) - (start[2] - 20.0)).abs() < 0.05, "z {}", var(&o, 0, 1));
    // 22.4 mm at 100 mm/s with acceleration: a fine point waits for the end.
    assert!(o.tasks[0].time.expect("ended") > 0.22);
}

#[test]
fn searchl_raises_err_perssupsearch_on_a_set_flag_and_err_whlsearch_without_a_hit() {
    let m = |init: &str| {
        format!(
            "MODULE M
  PERS bool b_flag := {init};
  VAR robtarget p;
  VAR robtarget hit;
  VAR num code := 0;
  PROC main()
    b_flag := {init};
    p := CRobT(\\Tool:=tool0);
    SearchL \\Stop, b_flag, hit, Offs(p, 0, 0, -5), v50, tool0;
    code := 1;
  ERROR
    IF ERRNO = ERR_PERSSUPSEARCH code := 2;
    IF ERRNO = ERR_WHLSEARCH code := 3;
    RETURN;
  ENDPROC
ENDMODULE
"
        )
    };
    let o = one(&m("TRUE"), &["code"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    assert_eq!(var(&o, 0, 0), 2.0);
    let o = one(&m("FALSE"), &["code"]);
    assert_eq!(var(&o, 0, 0), 3.0);
}

#[test]
fn a_loop_that_never_waits_and_a_run_that_never_ends_are_stopped() {
    let busy = "MODULE M
  VAR num i := 0;
  PROC main()
    WHILE TRUE DO
      i := i + 1;
    ENDWHILE
  ENDPROC
ENDMODULE
";
    assert!(matches!(one(busy, &[]).error, Some(VmError::BusyLoop { .. })));
    let forever = "MODULE M
  PROC main()
    WHILE TRUE DO
      WaitTime 1;
    ENDWHILE
  ENDPROC
ENDMODULE
";
    match one(forever, &[]).error {
        Some(VmError::TimeBudget { waiting, .. }) => assert_eq!(waiting[0].at.pos.line, 4),
        other => panic!("expected the time budget, got {other:?}"),
    }
}

#[test]
fn unknown_names_and_unsupported_instructions_are_load_errors_with_their_line() {
    let m = "MODULE M
  PROC main()
    n_undeclared := 1;
  ENDPROC
ENDMODULE
";
    match run_tasks(&[m], &[("T_ROB_R", 0, Some("ROB_R"))], &[]) {
        Err(VmError::UnknownName { name, at, .. }) => {
            assert_eq!(name, "n_undeclared");
            assert_eq!((at.pos.line, at.pos.col), (3, 5));
        }
        other => panic!("expected an unknown name, got {:?}", other.err()),
    }
    let m = "MODULE M
  PROC main()
    ArcLStart p, v100, sm1, wd1, fine, tool0;
  ENDPROC
ENDMODULE
";
    match run_tasks(&[m], &[("T_ROB_R", 0, Some("ROB_R"))], &[]) {
        Err(VmError::Unsupported { what, at, .. }) => {
            assert!(what.contains("ArcLStart"), "{what}");
            assert_eq!(at.pos.line, 3);
        }
        other => panic!("expected an unsupported instruction, got {:?}", other.err()),
    }
}

#[test]
fn analog_inputs_read_the_simulated_sensor() {
    let m = "MODULE M
  VAR num fz := 99;
  PROC main()
    WaitTime 0.1;
    fz := AInput(aiFz_R);
  ENDPROC
ENDMODULE
";
    let o = one(m, &["fz"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    // free space: noise only (0.02 N standard deviation)
    assert!(var(&o, 0, 0).abs() < 0.2, "{}", var(&o, 0, 0));
}

#[test]
fn comparisons_bind_tighter_than_or_and_and() {
    let m = "MODULE M
  VAR num f{2} := [0.83, 0];
  VAR num hi{2} := [0.8, 9E+09];
  VAR num lo{2} := [-9E+09, -9E+09];
  VAR bool flag := FALSE;
  VAR num r := 0;
  PROC main()
    IF f{1} >= hi{1} OR f{1} <= lo{1} OR f{2} >= hi{2} OR f{2} <= lo{2} flag := TRUE;
    IF flag r := 1;
    IF 1 + 2 * 3 = 7 AND NOT 2 > 3 r := r + 10;
  ENDPROC
ENDMODULE
";
    let o = one(m, &["r"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    assert_eq!(var(&o, 0, 0), 11.0);
}

/// The numeric fast paths give what the general evaluation gives, errors included: each
/// statement here is evaluated once through them and once as data the fast path does not
/// take (a record component, a function call), and the two results must agree.
#[test]
fn numeric_fast_paths_agree_with_the_general_evaluation() {
    let m = "MODULE M
  VAR num a{3} := [1.5, -2, 4];
  VAR pos p := [1.5, -2, 4];
  VAR num fast := 0;
  VAR num slow := 0;
  VAR num idx := 2;
  VAR num bad := 0;
  VAR num divz := 0;
  VAR num oob := 0;
  VAR bool both := FALSE;
  VAR pos q := [0, 0, 0];
  PROC main()
    fast := a{1} * a{idx} + Abs(a{2}) / a{3} - -a{1};
    slow := p.x * p.y + Abs(p.y) / p.z - -p.x;
    both := a{1} < a{3} AND NOT (a{2} >= a{1}) AND (a{2} <= -2 OR a{3} > 10);
    ! pos arithmetic and assignment take the general path
    q := p + p * 2;
    ! errors: division by zero, an index out of bounds, a fractional index
    divz := a{1} / (a{2} + 2);
    oob := a{4};
    bad := a{1.5};
  ERROR
    IF ERRNO = ERR_DIVZERO THEN
      divz := -1;
      TRYNEXT;
    ENDIF
    IF ERRNO = ERR_OUTOFBND THEN
      IF oob = 0 THEN
        oob := -1;
      ELSE
        bad := -1;
      ENDIF
      TRYNEXT;
    ENDIF
  ENDPROC
ENDMODULE
";
    let o = one(m, &["fast", "slow", "both", "q", "divz", "oob", "bad"]);
    assert!(o.error.is_none(), "{:?}", o.error);
    let expected = 1.5 * -2.0 + 2.0 / 4.0 + 1.5;
    assert_eq!(var(&o, 0, 0), expected);
    assert_eq!(var(&o, 0, 1), expected);
    assert_eq!(o.tasks[0].vars[2].as_ref().and_then(Value::bool), Some(true));
    let q = o.tasks[0].vars[3].as_ref().and_then(skillc::rapid::vm::value::nums).expect("a pos");
    assert_eq!(q, vec![4.5, -6.0, 12.0]);
    assert_eq!(var(&o, 0, 4), -1.0, "division by zero raised ERR_DIVZERO");
    assert_eq!(var(&o, 0, 5), -1.0, "a{{4}} raised ERR_OUTOFBND");
    assert_eq!(var(&o, 0, 6), -1.0, "a{{1.5}} raised ERR_OUTOFBND");
}

/// A number assigned to data of another type is refused as before, though numbers take
/// a fast path to numeric data.
#[test]
fn a_number_assigned_to_a_record_is_still_an_error() {
    let m = "MODULE M
  VAR pos p := [0, 0, 0];
  VAR num a{2} := [1, 2];
  PROC main()
    p := a{1} + a{2};
  ENDPROC
ENDMODULE
";
    let o = one(m, &[]);
    let e = o.error.map(|e| e.to_string()).unwrap_or_default();
    assert!(e.contains("assignment of"), "{e}");
}
