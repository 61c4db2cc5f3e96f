//! A sharded sweep on a real Slurm cluster: a single-node cluster started here (munged,
//! slurmctld and slurmd from Debian's `slurm-wlm` and `munge`, which ./test.sh installs)
//! with its configuration, key, state and sockets in a temporary directory; the sweep of the
//! example submitted as a job array of shards plus a merge job that depends on it, as
//! docs/sweep.md shows; the merged result compared byte for byte with the same sweep run
//! here. The test fails, not skips, when Slurm cannot start. The daemons run as root
//! (`SlurmUser=root`), as the test command and CI do. Every daemon it started is stopped by
//! its pid.

use std::io::Read as _;
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const PLAN: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/examples/plc_io_module/plan.xml");
const SKILLC: &str = env!("CARGO_BIN_EXE_skillc");

/// The sweep: small, so that the array runs in seconds.
const RUNS: u64 = 8;
const SHARDS: u64 = 4;
const SWEEP: &[&str] = &["--runs", "8", "--seed", "21", "--force-source", "sensor", "--vary", "pose:PCB2:0.2", "--vary", "latch:*:0.2", "--fault-rate", "missing_part:PCB3:0.3"];

/// How long the cluster may take to come up, and the jobs to run.
const START_BOUND: Duration = Duration::from_secs(60);
const JOB_BOUND: Duration = Duration::from_secs(300);

/// The daemons this test started, stopped (SIGTERM, then SIGKILL) and reaped when dropped,
/// by their pids; the jobs it submitted are cancelled first.
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
    jobs: Vec<String>,
}

impl Cluster {
    /// A command of the cluster's clients (sbatch, sinfo, scancel) reading its slurm.conf.
    fn client(&self, program: &str) -> Command {
        let mut c = Command::new(program);
        c.env("SLURM_CONF", &self.conf);
        c
    }

    /// The daemons' logs, for failure messages.
    fn logs(&self) -> String {
        let mut out = String::new();
        for name in ["munged.log", "slurmctld.log", "slurmd.log"] {
            let text = std::fs::read_to_string(self.dir.join(name)).unwrap_or_default();
            let tail: Vec<&str> = text.lines().rev().take(15).collect();
            out.push_str(&format!("--- {name} (last lines)\n{}\n", tail.into_iter().rev().collect::<Vec<_>>().join("\n")));
        }
        out
    }

    fn start(&mut self, name: &'static str, mut cmd: Command) {
        cmd.stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::null());
        match cmd.spawn() {
            Ok(child) => self.daemons.push((name, child)),
            Err(e) => panic!("cannot start {name}: {e} (./test.sh installs slurm-wlm and munge)"),
        }
    }

    /// Panics when a daemon has already exited.
    fn check_alive(&mut self) {
        let mut dead = Vec::new();
        for (name, child) in &mut self.daemons {
            if let Ok(Some(status)) = child.try_wait() {
                dead.push(format!("{name} exited with {status}"));
            }
        }
        if !dead.is_empty() {
            panic!("Slurm did not start: {}\n{}", dead.join(", "), self.logs());
        }
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        for job in &self.jobs {
            let _ = self.client("scancel").arg(job).stdout(Stdio::null()).stderr(Stdio::null()).status();
        }
        // Reverse start order: slurmd, slurmctld, then munged, which both talk to.
        for (_, child) in self.daemons.iter_mut().rev() {
            let pid = child.id().to_string();
            let _ = Command::new("kill").args(["-TERM", &pid]).stderr(Stdio::null()).status();
            let deadline = Instant::now() + Duration::from_secs(10);
            while Instant::now() < deadline && !matches!(child.try_wait(), Ok(Some(_))) {
                std::thread::sleep(Duration::from_millis(50));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// A daemon's program: Debian puts them in /usr/sbin, which a non-root PATH may leave out.
fn daemon(name: &str) -> Command {
    let sbin = Path::new("/usr/sbin").join(name);
    Command::new(if sbin.is_file() { sbin } else { PathBuf::from(name) })
}

/// A TCP port nothing listens on now.
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0").and_then(|l| l.local_addr()).map(|a| a.port()).unwrap_or_else(|e| panic!("no free port: {e}"))
}

fn slurm_conf(dir: &Path) -> String {
    let d = dir.display();
    format!(
        "ClusterName=skillc-test
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket={d}/munge.socket
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/builtin
StateSaveLocation={d}/state
SlurmdSpoolDir={d}/spool
SlurmctldPidFile={d}/slurmctld.pid
SlurmdPidFile={d}/slurmd.pid
SlurmctldLogFile={d}/slurmctld.log
SlurmdLogFile={d}/slurmd.log
SlurmctldPort={}
SlurmdPort={}
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
NodeName=localhost CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=localhost Default=YES MaxTime=INFINITE State=UP
",
        free_port(),
        free_port()
    )
}

/// Starts munged, slurmctld and slurmd in the foreground on `dir` and waits (bounded) until
/// the node is idle.
fn cluster(dir: &Path) -> Cluster {
    let d = dir.to_path_buf();
    std::fs::create_dir_all(d.join("state")).expect("state dir");
    std::fs::create_dir_all(d.join("spool")).expect("spool dir");
    let mut key = vec![0u8; 1024];
    std::fs::File::open("/dev/urandom").and_then(|mut f| f.read_exact(&mut key)).expect("random key");
    let key_file = d.join("munge.key");
    std::fs::write(&key_file, &key).expect("munge key");
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&key_file, std::fs::Permissions::from_mode(0o600)).expect("key mode");
    }
    let conf = d.join("slurm.conf");
    std::fs::write(&conf, slurm_conf(&d)).expect("slurm.conf");
    let mut c = Cluster { dir: d.clone(), conf: conf.clone(), daemons: Vec::new(), jobs: Vec::new() };
    let path = |n: &str| d.join(n).display().to_string();
    let mut munged = daemon("munged");
    munged.args(["--foreground", "--socket", &path("munge.socket"), "--key-file", &path("munge.key"), "--pid-file", &path("munged.pid"), "--log-file", &path("munged.log"), "--seed-file", &path("munged.seed")]);
    c.start("munged", munged);
    // slurmctld and slurmd authenticate through munged's socket: wait for it.
    let deadline = Instant::now() + START_BOUND;
    while !d.join("munge.socket").exists() {
        c.check_alive();
        assert!(Instant::now() < deadline, "munged did not open its socket within {START_BOUND:?}\n{}", c.logs());
        std::thread::sleep(Duration::from_millis(50));
    }
    let mut ctld = daemon("slurmctld");
    ctld.args(["-D", "-i", "-f"]).arg(&conf).env("SLURM_CONF", &conf);
    c.start("slurmctld", ctld);
    let mut slurmd = daemon("slurmd");
    slurmd.args(["-D", "-N", "localhost", "-f"]).arg(&conf).env("SLURM_CONF", &conf);
    c.start("slurmd", slurmd);
    loop {
        c.check_alive();
        let out = c.client("sinfo").args(["-h", "-n", "localhost", "-o", "%T"]).output();
        let state = out.map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string()).unwrap_or_default();
        if state == "idle" {
            break;
        }
        assert!(Instant::now() < deadline, "the Slurm node is not idle within {START_BOUND:?} (state `{state}`)\n{}", c.logs());
        std::thread::sleep(Duration::from_millis(200));
    }
    c
}

/// A shell word in single quotes.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

#[test]
fn a_sharded_sweep_on_slurm_merges_into_the_local_sweep() {
    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path();
    let mut c = cluster(dir);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).expect("out dir");
    let o = |n: &str| out.join(n).display().to_string();
    let sweep: Vec<String> = SWEEP.iter().map(|a| quote(a)).collect();
    // The recipe of docs/sweep.md: one array task per shard, then the merge.
    let shard_script = dir.join("shard.sh");
    std::fs::write(
        &shard_script,
        format!("#!/bin/sh\nexec {} sweep {} {} --shard \"$SLURM_ARRAY_TASK_ID/{SHARDS}\" -o {}/shard-$SLURM_ARRAY_TASK_ID.json\n", quote(SKILLC), quote(PLAN), sweep.join(" "), quote(&out.display().to_string())),
    )
    .expect("shard script");
    let merge_script = dir.join("merge.sh");
    std::fs::write(&merge_script, format!("#!/bin/sh\nexec {} sweep merge {}/shard-*.json -o {}\n", quote(SKILLC), quote(&out.display().to_string()), quote(&o("merged.json")))).expect("merge script");

    let submit = c
        .client("sbatch")
        .args(["--parsable", &format!("--array=0-{}", SHARDS - 1), "--job-name=sweep", &format!("--output={}/shard-%a.log", out.display())])
        .arg(&shard_script)
        .output()
        .expect("sbatch runs");
    let array = String::from_utf8_lossy(&submit.stdout).trim().split(';').next().unwrap_or_default().to_string();
    assert!(submit.status.success() && !array.is_empty(), "sbatch failed: {}\n{}", String::from_utf8_lossy(&submit.stderr), c.logs());
    c.jobs.push(array.clone());
    let mut merge = c
        .client("sbatch")
        .args(["--parsable", "--wait", &format!("--dependency=afterok:{array}"), "--job-name=merge", &format!("--output={}", o("merge.log"))])
        .arg(&merge_script)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("sbatch runs");
    let deadline = Instant::now() + JOB_BOUND;
    let status = loop {
        if let Ok(Some(st)) = merge.try_wait() {
            break st;
        }
        if Instant::now() > deadline {
            let _ = merge.kill();
            let _ = merge.wait();
            let q = c.client("squeue").output().map(|o| String::from_utf8_lossy(&o.stdout).into_owned()).unwrap_or_default();
            panic!("the jobs did not finish within {JOB_BOUND:?}\n{q}\n{}", c.logs());
        }
        c.check_alive();
        std::thread::sleep(Duration::from_millis(200));
    };
    let logs = || {
        let mut s = String::new();
        for k in 0..SHARDS {
            s.push_str(&format!("--- shard {k}\n{}\n", std::fs::read_to_string(o(&format!("shard-{k}.log"))).unwrap_or_default()));
        }
        s.push_str(&format!("--- merge\n{}\n", std::fs::read_to_string(o("merge.log")).unwrap_or_default()));
        s
    };
    assert!(status.success(), "the merge job failed ({status})\n{}{}", logs(), c.logs());
    for k in 0..SHARDS {
        assert!(out.join(format!("shard-{k}.json")).is_file(), "shard {k} wrote nothing\n{}", logs());
    }

    let local = dir.join("local.json");
    let run = Command::new(SKILLC).args(["sweep", PLAN]).args(SWEEP).arg("-o").arg(&local).env_remove("RAYON_NUM_THREADS").output().expect("skillc runs");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let merged = std::fs::read_to_string(o("merged.json")).unwrap_or_else(|e| panic!("no merged result ({e})\n{}", logs()));
    let local = std::fs::read_to_string(&local).expect("local result");
    assert!(merged == local, "the merged Slurm sweep differs from the local one\n--- merged\n{merged}\n--- local\n{local}");
    let summary: serde_json::Value = serde_json::from_str(&merged).expect("JSON");
    assert_eq!((summary["runs"].as_u64(), summary["finished"].as_u64(), summary["complete"].as_bool()), (Some(RUNS), Some(RUNS), Some(true)));
}
