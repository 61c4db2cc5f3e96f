//! `skillc sweep` as a process: the same bytes for any number of threads, shards merged into
//! exactly the unsharded sweep, bad specs and foreign shards diagnosed with nothing written,
//! and Ctrl-C writing the finished runs marked incomplete.

use std::io::{BufRead as _, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const PLAN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/plc_io_module/plan.xml");

/// A variation under which some runs of the example fail: a PCB3 that is missing in about
/// a third of the runs, the PCB2 placement and the latch stiffness spread.
const VARY: &[&str] = &["--vary", "pose:PCB2:0.2", "--vary", "latch:*:0.2", "--vary", "noise:0.3", "--fault-rate", "missing_part:PCB3:0.3"];

struct Out {
    code: i32,
    stdout: String,
    stderr: String,
}

fn skillc(args: &[&str], env: &[(&str, &str)]) -> Out {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_skillc"));
    cmd.args(args).env_remove("RAYON_NUM_THREADS");
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap_or_else(|e| panic!("cannot run skillc: {e}"));
    Out { code: out.status.code().unwrap_or(-1), stdout: String::from_utf8_lossy(&out.stdout).into_owned(), stderr: String::from_utf8_lossy(&out.stderr).into_owned() }
}

fn sweep(extra: &[&str], env: &[(&str, &str)]) -> Out {
    let mut args = vec!["sweep", PLAN, "--seed", "11", "--force-source", "sensor"];
    args.extend_from_slice(VARY);
    args.extend_from_slice(extra);
    skillc(&args, env)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

fn json(text: &str) -> serde_json::Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

/// Rendered diagnostics with their line wrapping undone: the box-drawing margin dropped and
/// runs of white space made one space.
fn flat(text: &str) -> String {
    text.replace('│', " ").split_whitespace().collect::<Vec<_>>().join(" ")
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

#[test]
fn threads_do_not_change_a_byte() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (o1, r1, o2, r2) = (dir.path().join("t1.json"), dir.path().join("t1.jsonl"), dir.path().join("t2.json"), dir.path().join("t2.jsonl"));
    // Estimated forces here: the estimator copied into every run's simulator is part of what
    // must not depend on the thread that runs it.
    let common = ["sweep", PLAN, "--runs", "6", "--seed", "5", "--vary", "pose:*:0.1", "--vary", "friction:*:0.05", "--force-source", "estimated", "--format", "json"];
    let one = skillc(&[&common[..], &["--threads", "1", "-o", &s(&o1), "--runs-out", &s(&r1)]].concat(), &[]);
    assert_eq!(one.code, 0, "{}", one.stderr);
    assert!(one.stderr.contains("on 1 thread:"), "{}", one.stderr);
    let two = skillc(&[&common[..], &["-o", &s(&o2), "--runs-out", &s(&r2)]].concat(), &[("RAYON_NUM_THREADS", "2")]);
    assert_eq!(two.code, 0, "{}", two.stderr);
    assert!(two.stderr.contains("on 2 threads:"), "{}", two.stderr);
    assert_eq!(one.stdout, two.stdout);
    assert_eq!(read(&o1), read(&o2));
    assert_eq!(read(&r1), read(&r2));
    let doc = json(&one.stdout);
    let summary = &doc["output"];
    assert_eq!(summary["finished"], 6);
    assert_eq!(summary["sweep"]["force_source"], "estimated");
    assert_eq!(read(&r1).lines().count(), 6);
}

#[test]
fn shards_merge_into_exactly_the_unsharded_sweep() {
    let dir = tempfile::tempdir().expect("temp dir");
    let p = |n: &str| dir.path().join(n);
    let full = sweep(&["--runs", "8", "-o", &s(&p("full.json")), "--runs-out", &s(&p("full.jsonl")), "--report", &s(&p("full.html")), "--format", "json"], &[]);
    assert_eq!(full.code, 0, "{}", full.stderr);
    let table = sweep(&["--runs", "8"], &[]);
    assert_eq!(table.code, 0, "{}", table.stderr);
    for k in 0..3 {
        let shard = format!("{k}/3");
        let r = sweep(&["--runs", "8", "--shard", &shard, "-o", &s(&p(&format!("shard{k}.json")))], &[]);
        assert_eq!(r.code, 0, "{}", r.stderr);
        assert!(r.stdout.contains(&format!("shard {k}/3")), "{}", r.stdout);
    }
    let shards = [s(&p("shard2.json")), s(&p("shard0.json")), s(&p("shard1.json"))];
    let merged = skillc(&[&["sweep", "merge"], &shards.each_ref().map(String::as_str)[..], &["-o", &s(&p("merged.json")), "--runs-out", &s(&p("merged.jsonl")), "--report", &s(&p("merged.html")), "--format", "json"]].concat(), &[]);
    assert_eq!(merged.code, 0, "{}", merged.stderr);
    assert_eq!(merged.stdout, full.stdout);
    for ext in ["json", "jsonl", "html"] {
        assert!(read(&p(&format!("merged.{ext}"))) == read(&p(&format!("full.{ext}"))), "merged.{ext} differs from full.{ext}");
    }
    let human = skillc(&[&["sweep", "merge"], &shards.each_ref().map(String::as_str)[..]].concat(), &[]);
    assert_eq!(human.code, 0, "{}", human.stderr);
    assert_eq!(human.stdout, table.stdout);

    // What the result says, and that it is worth comparing: some runs failed.
    let summary = json(&read(&p("full.json")));
    assert_eq!((summary["complete"].as_bool(), summary["runs"].as_u64(), summary["finished"].as_u64()), (Some(true), Some(8), Some(8)));
    let failures = summary["failures"].as_array().cloned().unwrap_or_default();
    assert!(!failures.is_empty(), "no run failed: {summary}");
    assert!(failures.iter().all(|f| f["step"].is_u64() && f["skill"].is_string() && f["state"].is_string() && f["transition"].is_string()), "{failures:?}");
    let rate = &summary["success"];
    let (lo, r, hi) = (rate["wilson95"][0].as_f64().unwrap_or(-1.0), rate["rate"].as_f64().unwrap_or(-1.0), rate["wilson95"][1].as_f64().unwrap_or(-1.0));
    assert!(0.0 <= lo && lo <= r && r <= hi && hi <= 1.0, "{rate}");
    assert!(summary["failed_runs"].as_array().is_some_and(|f| f.iter().all(|r| r["vary"]["pose:PCB2:x"].is_f64())));
    for line in read(&p("full.jsonl")).lines() {
        let r = json(line);
        assert!(r["index"].is_u64() && r["seed"].is_u64() && r["vary"]["latch:Cover latches:stiffness"].is_f64(), "{line}");
    }
    let page = read(&p("full.html"));
    assert!(page.contains("id=\"causes\""));
    // pose x and y, three latches, the noise factor and the fault: seven quantities.
    assert_eq!(page.matches("<figure class=\"quantity\">").count(), 7);
    assert!(table.stdout.contains("Failures by step and cause:"), "{}", table.stdout);
    assert!(table.stdout.contains("Success: "), "{}", table.stdout);
}

#[test]
fn bad_specs_are_diagnosed_and_nothing_is_written() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("out.json");
    let o = s(&out);
    let cases: &[(&[&str], i32, &[&str])] = &[
        (&["--vary", "pose:PCB22:0.5"], 1, &["skillc::sweep::unknown_name", "the scene has no part `PCB22`", "did you mean `PCB2`?"]),
        (&["--vary", "latch:LGC latch lft:0.1"], 1, &["did you mean `LGC latch left`?"]),
        (&["--vary", "pose:PCB2:-1"], 2, &["skillc::sweep::invalid_value", "must be a finite number of at least 0, got -1"]),
        (&["--vary", "pos:*:1"], 2, &["skillc::sweep::invalid_spec", "did you mean `pose`?"]),
        (&["--fault-rate", "missing_part:PCB3:1.5"], 2, &["skillc::sweep::invalid_value", "a number from 0 to 1"]),
        (&["--fault-rate", "stiff_latch:Cover latchs:3:0.1"], 1, &["the scene has no latch `Cover latchs`", "did you mean `Cover latches`?"]),
        (&["--shard", "4/4"], 2, &["skillc::sweep::invalid_shard", "K must be below N"]),
        (&["--fault", "missing_part:PCB9"], 1, &["no part `PCB9`"]),
    ];
    for (extra, code, needles) in cases {
        let r = skillc(&[&["sweep", PLAN, "--runs", "2", "-o", &o], *extra].concat(), &[]);
        assert_eq!(r.code, *code, "{extra:?}: {}", r.stderr);
        for n in *needles {
            assert!(flat(&r.stderr).contains(n), "{extra:?}: no `{n}` in\n{}", r.stderr);
        }
        assert!(!out.exists(), "{extra:?} wrote {o}");
    }
    let r = skillc(&["sweep", PLAN, "--shard", "1/4"], &[]);
    assert_eq!(r.code, 2, "--shard needs -o: {}", r.stderr);
    assert!(std::fs::read_dir(dir.path()).map(|d| d.count()).unwrap_or(1) == 0, "temporary files left");
}

#[test]
fn merge_refuses_shards_of_other_sweeps_and_gaps() {
    let dir = tempfile::tempdir().expect("temp dir");
    let p = |n: &str| s(&dir.path().join(n));
    let shard = |k: &str, extra: &[&str], file: &str| {
        let r = skillc(&[&["sweep", PLAN, "--force-source", "sensor", "--shard", k, "-o", &p(file)], extra].concat(), &[]);
        assert_eq!(r.code, 0, "{}", r.stderr);
    };
    shard("0/2", &["--runs", "2", "--seed", "1"], "a0.json");
    shard("1/2", &["--runs", "2", "--seed", "1"], "a1.json");
    shard("1/2", &["--runs", "2", "--seed", "2"], "seed.json");
    shard("1/2", &["--runs", "2", "--seed", "1", "--vary", "noise:0.1"], "vary.json");
    shard("1/2", &["--runs", "4", "--seed", "1"], "runs.json");
    let merged = p("merged.json");
    let cases: &[(&[&str], &str)] = &[
        (&["a0.json", "seed.json"], "its seed is 2, `"),
        (&["a0.json", "vary.json"], "its --vary is noise:0.1"),
        (&["a0.json", "runs.json"], "its number of runs is 4"),
        (&["a0.json"], "1 runs missing: 1"),
        (&["a0.json", "a1.json", "a1.json"], "run 1 is in `"),
    ];
    for (files, needle) in cases {
        let args: Vec<String> = files.iter().map(|f| p(f)).collect();
        let r = skillc(&[&["sweep", "merge", "-o", &merged], &args.iter().map(String::as_str).collect::<Vec<_>>()[..]].concat(), &[]);
        assert_eq!(r.code, 1, "{files:?}: {}", r.stderr);
        assert!(flat(&r.stderr).contains(needle), "{files:?}: no `{needle}` in\n{}", r.stderr);
        assert!(!Path::new(&merged).exists());
    }
    let ok = skillc(&["sweep", "merge", &p("a1.json"), &p("a0.json"), "-o", &merged], &[]);
    assert_eq!(ok.code, 0, "{}", ok.stderr);
    assert_eq!(json(&read(Path::new(&merged)))["finished"], 2);
}

/// Starts a sweep too long to finish, waits until it runs, sends SIGINT, and returns its
/// exit status and stderr.
fn interrupted(extra: &[&str]) -> (i32, String) {
    let mut child = Command::new(env!("CARGO_BIN_EXE_skillc"))
        .args([&["sweep", PLAN, "--runs", "1000000", "--force-source", "sensor", "--threads", "2"], extra].concat())
        .env_remove("RAYON_NUM_THREADS")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("cannot run skillc: {e}"));
    let mut stderr = BufReader::new(child.stderr.take().expect("stderr"));
    let mut seen = String::new();
    loop {
        let mut line = String::new();
        if stderr.read_line(&mut line).unwrap_or(0) == 0 {
            panic!("the sweep ended before it ran: {seen}");
        }
        seen.push_str(&line);
        if line.starts_with("running ") {
            break;
        }
    }
    // Let a few runs finish first, so there is something to write.
    std::thread::sleep(Duration::from_millis(500));
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status();
    assert!(kill.is_ok_and(|s| s.success()), "cannot send SIGINT");
    let deadline = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Ok(Some(st)) = child.try_wait() {
            break st;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            let _ = child.wait();
            panic!("the sweep did not stop within 120 s of SIGINT");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let mut rest = String::new();
    let _ = std::io::Read::read_to_string(&mut stderr, &mut rest);
    seen.push_str(&rest);
    (status.code().unwrap_or(-1), seen)
}

#[test]
fn ctrl_c_writes_the_finished_runs_marked_incomplete() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (out, runs) = (dir.path().join("out.json"), dir.path().join("runs.jsonl"));
    let (code, stderr) = interrupted(&["-o", &s(&out), "--runs-out", &s(&runs)]);
    assert_eq!(code, 130, "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    let summary = json(&read(&out));
    assert_eq!(summary["complete"], false);
    assert_eq!(summary["runs"], 1_000_000);
    let finished = summary["finished"].as_u64().unwrap_or(0);
    assert!(finished < 1_000_000);
    assert!(!summary["unfinished"].as_array().is_some_and(Vec::is_empty));
    let lines: Vec<String> = read(&runs).lines().filter(|l| !l.is_empty()).map(str::to_string).collect();
    assert_eq!(lines.len() as u64, finished);
    for l in &lines {
        assert!(json(l)["index"].is_u64(), "{l}");
    }

    // A shard interrupted is written incomplete, and merge says it was.
    let shard = dir.path().join("shard.json");
    let (code, stderr) = interrupted(&["--shard", "0/1", "-o", &s(&shard)]);
    assert_eq!(code, 130, "{stderr}");
    let file = json(&read(&shard));
    assert_eq!((file["complete"].as_bool(), file["format"].as_str()), (Some(false), Some("skillc-sweep-shard/1")));
    // JSON diagnostics: the message unwrapped, with the path whole.
    let r = skillc(&["sweep", "merge", "--format", "json", &s(&shard)], &[]);
    assert_eq!(r.code, 1);
    let doc = json(&r.stdout);
    let message = doc["diagnostics"][0]["message"].as_str().unwrap_or_default().to_string();
    assert!(message.contains(&format!("(interrupted: `{}`)", s(&shard))), "{}", r.stdout);
    assert_eq!(doc["diagnostics"][0]["code"], "skillc::sweep::shard_coverage");
    let names: Vec<String> = std::fs::read_dir(dir.path()).map(|d| d.flatten().map(|e| e.file_name().to_string_lossy().into_owned()).collect()).unwrap_or_default();
    assert_eq!(names.len(), 3, "only the outputs, no temporary files: {names:?}");
}
