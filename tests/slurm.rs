//! `reach run --slurm` (issue 22, part 4). The faults are tested anywhere,
//! with stand-ins for Slurm's commands on `PATH`. The runs against a real
//! Slurm need one: `.ci/run` starts a one-node Slurm (`.ci/slurm.sh`) and
//! sets `REACH_SLURM_TEST=1`, and then they fail unless it answers; without
//! the variable they say they were skipped.

use std::collections::BTreeSet;
use std::io::{BufRead, BufReader, Write};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

const SCRIPT: &str = "experiments/sweep_small.reach";

fn reach() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_reach"));
    // the script as the tests name it, from the repository's root
    c.current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("reach-slurm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn text(out: &Output) -> (String, String) {
    (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// A directory holding stand-ins for Slurm's commands: each `(name, body)`
/// becomes an executable shell script.
fn fake_slurm(dir: &Path, commands: &[(&str, &str)]) -> PathBuf {
    let bin = dir.join("bin");
    std::fs::create_dir_all(&bin).unwrap();
    for (name, body) in commands {
        let path = bin.join(name);
        std::fs::write(&path, format!("#!/bin/sh\n{body}\n")).unwrap();
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    bin
}

/// `reach run SCRIPT --slurm EXTRA… --out OUT` with only `path` on PATH (the stand-ins).
fn submit(path: &Path, extra: &[&str], out: &Path) -> Output {
    reach()
        .env("PATH", path)
        .args(["run", SCRIPT, "--slurm"])
        .args(extra)
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn a_missing_sbatch_is_named_and_nothing_is_written() {
    let dir = temp_dir("no-sbatch");
    let empty = fake_slurm(&dir, &[]);
    let out = dir.join("out");
    let run = submit(&empty, &[], &out);
    let (_, err) = text(&run);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(
        err.contains("error[E1012]") && err.contains("`sbatch` was not found on PATH"),
        "{err}"
    );
    assert!(err.contains("slurm-client"), "a hint on where to get it: {err}");
    assert!(!out.exists(), "nothing is written when sbatch is missing");

    // --wait needs squeue too: named before anything is submitted
    let marker = dir.join("sbatch-ran");
    let only_sbatch = fake_slurm(&dir, &[("sbatch", &format!("touch '{}'; echo 1", marker.display()))]);
    let run = submit(&only_sbatch, &["--wait"], &out);
    let (_, err) = text(&run);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(
        err.contains("error[E1012]") && err.contains("`squeue` was not found"),
        "{err}"
    );
    assert!(!marker.exists(), "sbatch was called although --wait could not work");
}

#[test]
fn a_failing_sbatch_shows_what_it_said_and_keeps_the_script() {
    let dir = temp_dir("sbatch-fails");
    let bin = fake_slurm(
        &dir,
        &[(
            "sbatch",
            "echo 'sbatch: error: invalid partition specified: nope' >&2\necho 'sbatch: error: Batch job submission failed' >&2\nexit 1",
        )],
    );
    let out = dir.join("out");
    let run = submit(&bin, &["--partition", "nope"], &out);
    let (_, err) = text(&run);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(
        err.contains("error[E1013]") && err.contains("failed (exit status: 1)"),
        "{err}"
    );
    assert!(
        err.contains("invalid partition specified: nope"),
        "sbatch's stderr: {err}"
    );
    let kept = out.join("slurm/rejected.sbatch");
    assert!(err.contains(&kept.display().to_string()), "{err}");
    let script = std::fs::read_to_string(&kept).unwrap();
    assert!(script.contains("#SBATCH --partition=nope\n"), "{script}");
    assert!(script.contains("#SBATCH --array=0-11\n"), "one task per job: {script}");

    // an answer that is no job id
    let bin = fake_slurm(&dir, &[("sbatch", "echo 'Submitted batch job'")]);
    let run = submit(&bin, &[], &out);
    let (_, err) = text(&run);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("error[E1013]") && err.contains("not a job id"), "{err}");
}

#[test]
fn slurm_options_that_mean_nothing_are_refused() {
    let dir = temp_dir("flags");
    let marker = dir.join("sbatch-ran");
    let bin = fake_slurm(&dir, &[("sbatch", &format!("touch '{}'; echo 7", marker.display()))]);
    let out = dir.join("out");
    let out = out.to_str().unwrap();
    let cases: &[(&[&str], &str)] = &[
        (&["--slurm", "--job", "d042e46f397e"], "cannot be used with"),
        (&["--slurm", "--shard", "1/3"], "cannot be used with"),
        (&["--slurm", "--jobs", "2"], "cannot be used with"),
        (&["--partition", "p"], "--slurm"),
        (&["--wait"], "--slurm"),
        (&["--slurm", "--tasks", "0"], "--tasks"),
        (&["--slurm", "--cpus-per-task", "0"], "--cpus-per-task"),
        (
            &["--slurm", "--listen", "tcp/127.0.0.1:7447"],
            "every array task would listen on the same endpoint",
        ),
        (&["--slurm", "--sbatch-arg", "--mem=4G\necho hi"], "holds a line break"),
    ];
    for (args, said) in cases {
        let run = reach()
            .env("PATH", &bin)
            .args(["run", SCRIPT, "--out", out])
            .args(*args)
            .output()
            .unwrap();
        let (_, err) = text(&run);
        assert_eq!(run.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(said), "{args:?}: expected {said:?} in\n{err}");
        assert!(!marker.exists(), "{args:?}: sbatch was called");
    }

    // the tasks need a directory to write into
    let script = std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join(SCRIPT)).unwrap();
    let nowhere = dir.join("nowhere.reach");
    std::fs::write(&nowhere, script.replace("output: \"results/sweep_small\"", "")).unwrap();
    let run = reach()
        .env("PATH", &bin)
        .args(["run", "--slurm"])
        .arg(&nowhere)
        .output()
        .unwrap();
    let (_, err) = text(&run);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(
        err.contains("error[E1002]")
            && err.contains("has no `output:` and no --out was given")
            && err.contains("give --out DIR"),
        "{err}"
    );
    assert!(!marker.exists(), "sbatch was called with nowhere to write");
}

// ---- against a real Slurm ----

/// Whether the real-Slurm tests run: only with `REACH_SLURM_TEST` set, and
/// then Slurm must answer.
fn slurm_here() -> bool {
    if std::env::var_os("REACH_SLURM_TEST").is_none() {
        // straight to stderr, past the test harness's capture, so a plain
        // `cargo test` shows that this test did not run
        let _ = writeln!(
            std::io::stderr(),
            "SKIPPED tests/slurm.rs against a real Slurm: REACH_SLURM_TEST is unset (.ci/run starts one with .ci/slurm.sh and sets it)"
        );
        return false;
    }
    let sinfo = Command::new("sinfo").args(["-h", "-N", "-o", "%T"]).output();
    let states = sinfo
        .as_ref()
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_default();
    assert!(
        sinfo.as_ref().is_ok_and(|o| o.status.success()) && states.lines().any(|s| s == "idle" || s == "mixed"),
        "REACH_SLURM_TEST is set but Slurm has no node up (sinfo: {sinfo:?}): run .ci/slurm.sh and export SLURM_CONF"
    );
    true
}

/// The files a merge writes that the local run writes too.
const TABLES: [&str; 7] = [
    "spec.ron",
    "metrics.csv",
    "episodes.csv",
    "accuracy.png",
    "accuracy.svg",
    "sensitivity.png",
    "sensitivity.svg",
];

/// The job ids of the script in job order (`reach jobs`).
fn job_ids() -> Vec<String> {
    let out = reach().args(["jobs", SCRIPT]).output().unwrap();
    assert!(out.status.success());
    text(&out)
        .0
        .lines()
        .skip(1)
        .map(|l| l.split('\t').next().unwrap().to_string())
        .collect()
}

/// The array id in "submitted … as Slurm array ID (…)".
fn array_id(stdout: &str) -> String {
    let at = stdout
        .find("Slurm array ")
        .unwrap_or_else(|| panic!("no array id in {stdout}"));
    stdout[at + "Slurm array ".len()..]
        .split_whitespace()
        .next()
        .unwrap()
        .to_string()
}

/// A child killed when dropped, so a failing test leaves no process behind.
struct Kill(Child);

impl Drop for Kill {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn a_sweep_through_slurm_equals_the_local_run_and_resumes_only_the_failed_task() {
    if !slurm_here() {
        return;
    }
    let dir = temp_dir("real");
    let local = dir.join("local");
    let out = dir.join("slurm");
    let run = reach()
        .args(["run", SCRIPT, "-q", "--out"])
        .arg(&local)
        .output()
        .unwrap();
    assert!(run.status.success(), "{}", text(&run).1);
    let ids = job_ids();
    assert_eq!(ids.len(), 12);

    // four tasks of three jobs; task 2 fails before reach starts
    let run = reach()
        .args(["run", SCRIPT, "--slurm", "--wait", "--tasks", "4", "--time", "10"])
        .args([
            "--prelude",
            r#"[ "$SLURM_ARRAY_TASK_ID" != 2 ] || { echo "task 2 fails on purpose" >&2; exit 3; }"#,
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let (said, err) = text(&run);
    assert_eq!(run.status.code(), Some(1), "{said}\n{err}");
    assert!(said.contains("submitted 12 jobs as Slurm array"), "{said}");
    let first = array_id(&said);
    assert!(
        said.contains(&format!("array {first} ended: 3 COMPLETED, 1 FAILED")),
        "{said}"
    );
    let log = out.join(format!("slurm/logs/{first}_2.out"));
    assert!(
        err.contains("error[E1014]")
            && err.contains(&format!(
                "task 2: FAILED (exit 3:0), no complete fault-free result for jobs {}, {}, {}; log {}",
                ids[2],
                ids[6],
                ids[10],
                log.display()
            )),
        "{err}"
    );
    assert!(std::fs::read_to_string(&log)
        .unwrap()
        .contains("task 2 fails on purpose"));
    assert_eq!(err.matches("task ").count(), 1, "only task 2 is listed: {err}");
    // the merge keeps the nine jobs that ran and names the three that did not
    assert!(
        err.contains("error[E1011]: 3 jobs of the run have no complete file"),
        "{err}"
    );
    for (k, id) in ids.iter().enumerate() {
        assert_eq!(out.join(format!("jobs/{id}.ron")).exists(), k % 4 != 2, "job {k} {id}");
    }
    let script = std::fs::read_to_string(out.join(format!("slurm/{first}.sbatch"))).unwrap();
    assert!(
        script.contains("#SBATCH --time=10\n") && script.contains("#SBATCH --array=0-3\n"),
        "{script}"
    );
    let sacct = Command::new("sacct")
        .args(["-j", &first, "-X", "-P", "-o", "JobID,JobName,State,ExitCode,Elapsed"])
        .output()
        .unwrap();
    eprintln!("sacct of the first array:\n{}", text(&sacct).0);

    // resumed: only task 2's three jobs go again, publishing to a watcher
    std::fs::write(
        dir.join("z.json5"),
        "{ scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }\n",
    )
    .unwrap();
    let port = TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port();
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let mut watcher = Kill(
        reach()
            .args(["watch", "reach/slurmtest/**", "--format", "jsonl", "--timeout", "300"])
            .args(["--listen", &endpoint, "--zenoh-config"])
            .arg(dir.join("z.json5"))
            .stdout(Stdio::piped())
            .stderr(Stdio::inherit())
            .spawn()
            .unwrap(),
    );
    let (tx, lines) = mpsc::channel();
    let stdout = watcher.0.stdout.take().unwrap();
    std::thread::spawn(move || {
        for line in BufReader::new(stdout).lines().map_while(Result::ok) {
            if tx.send(line).is_err() {
                break;
            }
        }
    });
    let until = Instant::now() + Duration::from_secs(20);
    while std::net::TcpStream::connect(("127.0.0.1", port)).is_err() {
        assert!(Instant::now() < until, "reach watch never listened");
        std::thread::sleep(Duration::from_millis(20));
    }
    let run = reach()
        .args([
            "run",
            SCRIPT,
            "--slurm",
            "--wait",
            "--resume",
            "--publish",
            "reach/slurmtest",
        ])
        .args(["--connect", &endpoint, "--zenoh-config"])
        .arg(dir.join("z.json5"))
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let (said, err) = text(&run);
    assert!(run.status.success(), "{said}\n{err}");
    assert!(said.contains("submitted 3 jobs as Slurm array"), "{said}");
    assert!(
        said.contains("kept 9 finished jobs from an earlier run (--resume)"),
        "{said}"
    );
    let second = array_id(&said);
    assert!(said.contains(&format!("array {second} ended: 3 COMPLETED")), "{said}");
    let script = std::fs::read_to_string(out.join(format!("slurm/{second}.sbatch"))).unwrap();
    for (k, id) in ids.iter().enumerate() {
        assert_eq!(script.contains(id.as_str()), k % 4 == 2, "job {k} {id} in\n{script}");
    }
    // the merged tables and plots are the local run's, byte for byte
    for name in TABLES {
        let (a, b) = (
            std::fs::read(local.join(name)).unwrap(),
            std::fs::read(out.join(name)).unwrap(),
        );
        assert!(a == b, "{name} differs between the local run and the Slurm run");
    }
    // the watcher saw every job of the array, each published by its own task
    let mut seen = BTreeSet::new();
    let until = Instant::now() + Duration::from_secs(30);
    while seen.len() < 3 && Instant::now() < until {
        if let Ok(line) = lines.recv_timeout(Duration::from_millis(200)) {
            let m: serde_json::Value = serde_json::from_str(&line).unwrap();
            if m["kind"] == "metric" {
                seen.insert((m["agent"].to_string(), m["seed"].to_string()));
            }
        }
    }
    assert_eq!(
        seen.len(),
        3,
        "metrics of the three resubmitted jobs reached reach watch: {seen:?}"
    );
    drop(watcher);
    let sacct = Command::new("sacct")
        .args(["-j", &second, "-X", "-P", "-o", "JobID,JobName,State,ExitCode,Elapsed"])
        .output()
        .unwrap();
    eprintln!("sacct of the resumed array:\n{}", text(&sacct).0);

    // nothing left: nothing submitted
    let run = reach()
        .args(["run", SCRIPT, "--slurm", "--resume", "--out"])
        .arg(&out)
        .output()
        .unwrap();
    let (said, err) = text(&run);
    assert!(run.status.success(), "{err}");
    assert!(said.contains("all 12 jobs have complete results"), "{said}");
    let scripts = std::fs::read_dir(out.join("slurm")).unwrap().count();
    assert_eq!(scripts, 3, "two scripts and the logs directory");
}
