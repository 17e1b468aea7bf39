//! Nothing lost, nothing silently wrong (issue 16): the output directory's
//! lock, SIGINT/SIGTERM keeping the job in progress, the two CSVs never
//! disagreeing (a write error, a kill at any moment), `--save` checked up
//! front, `-q` quiet on success, and `:save` onto a device refused.
//!
//! The kill test runs the real binary on a small grid-maze DQN experiment
//! and kills it with SIGKILL, SIGINT and SIGTERM at 5 seeded random
//! moments each, checking every file left against an uninterrupted run.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::time::{Duration, Instant};

fn reach() -> Command {
    Command::new(env!("CARGO_BIN_EXE_reach"))
}

fn scratch(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("durable").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A grid-maze DQN experiment of five short seeds: about a second per seed
/// in the debug profile, evaluated four times per seed.
fn script(budget: u64, goals: u64, seeds: &str) -> String {
    format!(
        r#"maze tiny {{
  map: """
    #######
    #S.#..#
    #.....#
    #..#..#
    #..#.G#
    #######
  """
}}
env e = grid_maze(tiny) {{ start: from_map, goals: uniform_free, max_steps: 20 }}
agent dqn_a {{ policy: dqn(hidden: [16], batch: 16, buffer: 2000, her: future(2)) }}
experiment k {{
  env: e
  agents: [dqn_a]
  seeds: {seeds}
  budget: {budget} steps
  every {every} steps: evaluate accuracy(goals: {goals})
  output: "out"
}}
"#,
        every = budget / 3
    )
}

fn write(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("k.reach");
    std::fs::write(&path, text).unwrap();
    path
}

fn signal(child: &Child, sig: i32) {
    // SAFETY: kill(2) with a child's pid; a child that already exited and
    // was not yet reaped is a zombie, which ignores the signal.
    unsafe { libc::kill(child.id() as i32, sig) };
}

/// Wait for `child` at most `limit`; SIGKILL it (and fail) if it hangs.
fn wait_for(child: &mut Child, limit: Duration) -> ExitStatus {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            return status;
        }
        if start.elapsed() > limit {
            signal(child, libc::SIGKILL);
            let _ = child.wait();
            panic!("the run did not exit within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

fn stderr_of(child: &mut Child) -> String {
    use std::io::Read as _;
    let mut text = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut text);
    }
    text
}

/// Rows of a CSV after its header, grouped by (agent, seed) in order.
type Rows = BTreeMap<(String, u64), Vec<String>>;

/// Parse a CSV of `columns` fields whose agent and seed are at `agent`,
/// `agent + 1`, requiring every line complete.
fn parse_csv(path: &Path, header: &str, agent: usize) -> Rows {
    let text = std::fs::read_to_string(path).unwrap();
    assert!(text.ends_with('\n'), "{} ends mid-line", path.display());
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(header), "{}", path.display());
    let columns = header.split(',').count();
    let mut rows = Rows::new();
    for line in lines {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), columns, "{}: `{line}`", path.display());
        let seed: u64 = fields[agent + 1].parse().unwrap();
        rows.entry((fields[agent].to_string(), seed))
            .or_default()
            .push(line.to_string());
    }
    rows
}

const METRICS: &str = "experiment,env,agent,seed,step,metric,value";
const EPISODES: &str = "agent,seed,phase,episode,step,length,reward,reached,end";

/// The name a temporary file stands for: `.metrics.csv.12-3.reach-tmp` → `metrics.csv`.
fn real_name(name: &str) -> &str {
    match name.strip_suffix(".reach-tmp").and_then(|n| n.strip_prefix('.')) {
        Some(n) => n.rsplit_once('.').map_or(n, |(base, _)| base),
        None => name,
    }
}

fn files_under(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files_under(&path, out);
        } else {
            out.push(path);
        }
    }
}

/// Every file under `dir` is complete and parseable, by what it is; a
/// temporary file is checked as the file it stands for. Returns the tables
/// (metrics, episodes), empty when absent.
fn check_files(dir: &Path, pid: u32) -> (Rows, Rows) {
    let mut files = Vec::new();
    if dir.exists() {
        files_under(dir, &mut files);
    }
    for f in &files {
        let name = f.file_name().unwrap().to_str().unwrap();
        let real = real_name(name);
        if real == ".reach.lock" {
            // a SIGKILLed run's lock file: complete, naming it; or empty, when
            // the kill fell between creating the file and writing its holder
            // (`DirLock::acquire` flocks the file it opened, then writes) — a
            // stale lock the next run takes over, like any other
            let text = std::fs::read_to_string(f).unwrap();
            if text.is_empty() {
                continue;
            }
            assert!(text.starts_with(&format!("pid: {pid}\nhost: ")), "{text}");
            assert!(text.ends_with('\n') && text.contains("\ncommand: "), "{text}");
        } else if real == "metrics.csv" {
            parse_csv(f, METRICS, 2);
        } else if real == "episodes.csv" {
            parse_csv(f, EPISODES, 0);
        } else if real.ends_with(".ron") && f.parent().is_some_and(|p| p.ends_with("jobs")) {
            // a job file (issue 22): a whole record, named by its job's id
            let text = std::fs::read_to_string(f).unwrap();
            let record: reach::results::jobs::JobRecord =
                ron::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            assert_eq!(format!("{}.ron", record.id), real, "{}", f.display());
        } else if real == "spec.ron" {
            let text = std::fs::read_to_string(f).unwrap();
            reach::spec::Spec::from_ron(&text).unwrap_or_else(|e| panic!("{}: {e:?}", f.display()));
        } else if real.ends_with(".png") {
            let decoder = png::Decoder::new(std::fs::File::open(f).unwrap());
            let mut reader = decoder.read_info().unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            let mut buf = vec![0; reader.output_buffer_size()];
            reader
                .next_frame(&mut buf)
                .unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        } else if real.ends_with(".svg") {
            let text = std::fs::read_to_string(f).unwrap();
            assert!(
                text.starts_with("<svg") && text.trim_end().ends_with("</svg>"),
                "{}",
                f.display()
            );
        } else {
            panic!("unexpected file {}", f.display());
        }
    }
    let table = |name: &str, header: &str, agent: usize| {
        let path = dir.join(name);
        if path.exists() {
            parse_csv(&path, header, agent)
        } else {
            Rows::new()
        }
    };
    (table("metrics.csv", METRICS, 2), table("episodes.csv", EPISODES, 0))
}

/// splitmix64: the kill moments, reproducible from the test's seed.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// How a killed run ended, for the summary line.
#[derive(Debug, Default)]
struct Tally {
    finished_first: usize,
    complete_jobs: usize,
    cancelled_jobs: usize,
}

#[test]
fn kills_at_random_moments_leave_complete_agreeing_files() {
    let base = scratch("kill");
    let text = script(900, 10, "0..5");
    let args = ["run", "k.reach", "--jobs", "1", "-q", "--out", "out"];
    // the uninterrupted run
    let ref_dir = base.join("reference");
    std::fs::create_dir_all(&ref_dir).unwrap();
    write(&ref_dir, &text);
    let started = Instant::now();
    let out = reach().current_dir(&ref_dir).args(args).output().unwrap();
    let reference_time = started.elapsed();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (ref_metrics, ref_episodes) = check_files(&ref_dir.join("out"), 0);
    assert_eq!(ref_metrics.len(), 5, "five jobs");
    assert_eq!(
        ref_metrics.keys().collect::<Vec<_>>(),
        ref_episodes.keys().collect::<Vec<_>>()
    );
    let ref_spec = std::fs::read_to_string(ref_dir.join("out/spec.ron")).unwrap();
    assert!(
        !ref_metrics.values().flatten().any(|r| r.contains(",cancelled,")),
        "no cancelled row in a whole run"
    );
    let mut seed = 16u64;
    let mut tallies: BTreeMap<&str, Tally> = BTreeMap::new();
    for (sig, sig_name) in [
        (libc::SIGKILL, "SIGKILL"),
        (libc::SIGINT, "SIGINT"),
        (libc::SIGTERM, "SIGTERM"),
    ] {
        for k in 0..5 {
            // a moment from 5% to 100% of the uninterrupted run's time
            let fraction = 0.05 + 0.95 * (splitmix(&mut seed) >> 11) as f64 / (1u64 << 53) as f64;
            let moment = reference_time.mul_f64(fraction);
            let dir = base.join(format!("{sig_name}-{k}"));
            std::fs::create_dir_all(&dir).unwrap();
            write(&dir, &text);
            let mut child = reach()
                .current_dir(&dir)
                .args(args)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap();
            let pid = child.id();
            std::thread::sleep(moment);
            let tally = tallies.entry(sig_name).or_default();
            let finished_first = child.try_wait().unwrap().is_some();
            if !finished_first {
                signal(&child, sig);
            }
            let status = wait_for(&mut child, Duration::from_secs(60));
            let stderr = stderr_of(&mut child);
            let what = format!("{sig_name} at {moment:?} ({fraction:.2}): {status:?}\n{stderr}");
            let (mut metrics, mut episodes) = check_files(&dir.join("out"), pid);
            // both tables hold the same jobs; or a kill fell between the two
            // renames of one rewrite (`durable::write_all_atomic` renames
            // its staged files one after another), and the lagging table's
            // newer version is still staged beside it, holding the other's jobs
            let (m, e): (Vec<_>, Vec<_>) = (metrics.keys().collect(), episodes.keys().collect());
            if m != e {
                let lagging = if m.len() > e.len() {
                    "episodes.csv"
                } else {
                    "metrics.csv"
                };
                let (header, agent, ahead) = if lagging == "episodes.csv" {
                    (EPISODES, 0, &m)
                } else {
                    (METRICS, 2, &e)
                };
                let mut staged = Vec::new();
                files_under(&dir.join("out"), &mut staged);
                let newer = staged.iter().find(|f| {
                    let name = f.file_name().and_then(|n| n.to_str()).unwrap_or("");
                    name.ends_with(".reach-tmp") && real_name(name) == lagging
                });
                let newer = newer
                    .unwrap_or_else(|| panic!("{what}: the tables disagree ({m:?} / {e:?}) and no staged {lagging}"));
                let rows = parse_csv(newer, header, agent);
                assert_eq!(rows.keys().collect::<Vec<_>>(), *ahead, "{what}: the staged {lagging}");
                // the rows checked below are the rewrite's
                if lagging == "episodes.csv" {
                    episodes = rows;
                } else {
                    metrics = rows;
                }
            }
            if dir.join("out/spec.ron").exists() {
                assert_eq!(
                    std::fs::read_to_string(dir.join("out/spec.ron")).unwrap(),
                    ref_spec,
                    "{what}"
                );
            }
            let mut cancelled = 0;
            for (job, rows) in &metrics {
                let (ref_rows, ref_eps) = (&ref_metrics[job], &ref_episodes[job]);
                let eps = &episodes[job];
                match rows.last().filter(|r| r.contains(",cancelled,")) {
                    None => {
                        // a kept job is the uninterrupted run's, row for row
                        assert_eq!(rows, ref_rows, "{what}: metrics of {job:?}");
                        assert_eq!(eps, ref_eps, "{what}: episodes of {job:?}");
                        tally.complete_jobs += 1;
                    }
                    Some(last) => {
                        // the job in progress, cut at step `at`: its rows are the
                        // uninterrupted run's up to there, its last episode cut short
                        cancelled += 1;
                        let at: u64 = last.split(',').nth(4).unwrap().parse().unwrap();
                        assert!(last.ends_with(&format!(",{at},cancelled,{at}")), "{what}: {last}");
                        let before = &rows[..rows.len() - 1];
                        assert_eq!(before, &ref_rows[..before.len()], "{what}: metrics of {job:?}");
                        assert!(before.len() < ref_rows.len(), "{what}");
                        let (cut, whole) = eps.split_last().unwrap();
                        assert_eq!(whole, &ref_eps[..whole.len()], "{what}: episodes of {job:?}");
                        let f: Vec<&str> = cut.split(',').collect();
                        let r: Vec<&str> = ref_eps[whole.len()].split(',').collect();
                        assert_eq!(f[..4], r[..4], "{what}: the cut episode is the next one");
                        assert_eq!(
                            f[4],
                            at.to_string(),
                            "{what}: the cut episode ends where the job stopped"
                        );
                        assert!(f[5].parse::<u64>().unwrap() <= r[5].parse::<u64>().unwrap(), "{what}");
                        // its end says so, unless it ended by itself at that very step
                        assert!(
                            f[8] == "cancelled" || cut == &ref_eps[whole.len()],
                            "{what}: the cut episode's end: {cut}"
                        );
                    }
                }
            }
            tally.cancelled_jobs += cancelled;
            if finished_first {
                tally.finished_first += 1;
                assert!(status.success(), "{what}");
            }
            if sig == libc::SIGKILL {
                assert_eq!(cancelled, 0, "{what}");
                continue;
            }
            // SIGINT and SIGTERM: handled, the job in progress kept as cancelled
            assert!(cancelled <= 1, "{what}");
            match status.code() {
                Some(130) => {
                    assert!(stderr.contains("W1001") && stderr.contains("interrupted"), "{what}");
                    assert!(!dir.join("out/.reach.lock").exists(), "{what}: the lock is let go");
                    // jobs run in order: the complete ones first, then the cancelled one
                    let kept = metrics.len();
                    // (or it was cut before its first step, and is in neither table)
                    let cut_at_0 = stderr.contains("cancelled after 0 steps") || stderr.contains("cancelled before");
                    assert!(kept == 5 || cancelled == 1 || cut_at_0, "{what}");
                }
                Some(0) => assert_eq!(metrics.len(), 5, "{what}: a run that ended first is whole"),
                // the signal fell in the process's start-up, before `reach run`
                // installed its handler: the default action, and nothing written
                None if std::os::unix::process::ExitStatusExt::signal(&status) == Some(sig)
                    && !dir.join("out").exists() => {}
                _ => panic!("{what}: neither 130, nor a run that ended first, nor a kill before the handler"),
            }
        }
    }
    let total: usize = tallies.values().map(|t| t.cancelled_jobs).sum();
    eprintln!("reference run {reference_time:?}; kills: {tallies:?}");
    assert!(total >= 1, "some signal lands mid-job: {tallies:?}");
}

#[test]
fn a_second_signal_exits_at_once() {
    // an evaluation of many goals: the first SIGINT waits for it, the second does not
    let dir = scratch("second");
    write(&dir, &script(300, 200_000, "0..1"));
    let mut child = reach()
        .current_dir(&dir)
        .args(["run", "k.reach", "-q", "--no-plots"])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "still evaluating");
    signal(&child, libc::SIGINT);
    std::thread::sleep(Duration::from_millis(300));
    let second = Instant::now();
    signal(&child, libc::SIGINT);
    let status = wait_for(&mut child, Duration::from_secs(20));
    assert!(second.elapsed() < Duration::from_secs(2), "{:?}", second.elapsed());
    assert_eq!(status.code(), Some(130), "{status:?}");
    assert!(stderr_of(&mut child).contains("W1001"));
}

#[test]
fn a_second_run_into_a_held_directory_is_refused_naming_the_holder() {
    let dir = scratch("lock");
    write(&dir, &script(1_000_000, 5, "0..2"));
    let mut first = reach()
        .current_dir(&dir)
        .args([
            "run",
            "k.reach",
            "-q",
            "--no-plots",
            "--seeds",
            "0..2",
            "--out",
            "shared",
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let lock = dir.join("shared/.reach.lock");
    let start = Instant::now();
    // the run's own lock, with spec.ron written under it (the check before
    // training takes the lock for a moment too, and a signal then stops the
    // run before it writes anything)
    while !(std::fs::read_to_string(&lock).is_ok_and(|t| t.contains("command: "))
        && dir.join("shared/spec.ron").exists())
    {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the first run takes the lock"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let second = reach()
        .current_dir(&dir)
        .args(["run", "k.reach", "-q", "--seeds", "100..102", "--out", "shared"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&second.stderr);
    assert_eq!(second.status.code(), Some(2), "{err}");
    assert!(
        err.contains("E1007") && err.contains("in use by another reach run"),
        "{err}"
    );
    assert!(err.contains(&format!("process {} on host", first.id())), "{err}");
    assert!(err.contains("seeds 0..2"), "the holder's command line: {err}");
    // the first run was left alone: stop it, and its results are its own
    assert!(first.try_wait().unwrap().is_none(), "the first run still trains");
    signal(&first, libc::SIGTERM);
    let status = wait_for(&mut first, Duration::from_secs(30));
    assert_eq!(status.code(), Some(130), "{}", stderr_of(&mut first));
    let spec = std::fs::read_to_string(dir.join("shared/spec.ron")).unwrap();
    let spec = reach::spec::Spec::from_ron(&spec).unwrap();
    assert_eq!(spec.experiments["k"].seeds, [0, 1], "spec.ron is the first run's");
    let metrics = std::fs::read_to_string(dir.join("shared/metrics.csv")).unwrap();
    assert!(
        metrics
            .lines()
            .skip(1)
            .all(|l| !l.contains(",100,") && !l.contains(",101,")),
        "{metrics}"
    );
    assert!(!lock.exists(), "let go at the end");
    // no fixed temporary or probe names were left behind
    let names: Vec<String> = std::fs::read_dir(dir.join("shared"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
}

#[test]
fn quiet_prints_nothing_on_success_and_a_stale_lock_does_not_block() {
    let dir = scratch("quiet");
    write(&dir, &script(60, 2, "0..2"));
    // a crashed run's lock file, held by no process
    std::fs::create_dir_all(dir.join("out")).unwrap();
    std::fs::write(
        dir.join("out/.reach.lock"),
        "pid: 1\nhost: gone\nstarted: 2020-01-01T00:00:00Z\ncommand: reach\n",
    )
    .unwrap();
    let out = reach()
        .current_dir(&dir)
        .args(["run", "k.reach", "-q"])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(
        String::from_utf8_lossy(&out.stdout),
        "",
        "-q: no summary, no `wrote` lines"
    );
    assert_eq!(String::from_utf8_lossy(&out.stderr), "");
    assert!(dir.join("out/metrics.csv").exists() && dir.join("out/accuracy.png").exists());
    assert!(!dir.join("out/.reach.lock").exists());
    // a failing run still reports on stderr under -q
    let out = reach()
        .current_dir(&dir)
        .args(["run", "k.reach", "-q", "--experiment", "nope"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("E0804"));
}

#[test]
fn an_unwritable_save_directory_fails_before_training() {
    let dir = scratch("save");
    write(&dir, &script(3000, 5, "0..2"));
    std::fs::write(dir.join("blocker"), "a file, not a directory").unwrap();
    let out = reach()
        .current_dir(&dir)
        .args(["run", "k.reach", "-q", "--save", "blocker/ckpt"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("E1102") && err.contains("cannot write checkpoints to blocker/ckpt"),
        "{err}"
    );
    assert!(
        !dir.join("out/metrics.csv").exists(),
        "nothing trained, nothing written"
    );
    assert!(!dir.join("out/spec.ron").exists());
}

#[test]
fn a_full_disk_never_leaves_the_tables_disagreeing() {
    // A file-size limit (`ulimit -f`, SIGXFSZ ignored) stands in for a full
    // disk: writes past it fail with EFBIG. episodes.csv outgrows it first.
    let dir = scratch("full");
    write(&dir, &script(300, 2, "0..12"));
    let reach_bin = env!("CARGO_BIN_EXE_reach");
    let out = Command::new("sh")
        .current_dir(&dir)
        .arg("-c")
        // 8 blocks of 512 bytes: spec.ron (3.4 kB) and metrics.csv (1.7 kB) fit,
        // episodes.csv (8 kB for all 12 jobs) only for the first few jobs
        .arg(format!(
            "trap '' XFSZ; ulimit -f 8; exec '{reach_bin}' run k.reach --jobs 1 -q --no-plots"
        ))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "the write fails: {err}");
    assert!(err.contains("episodes.csv") && err.contains("File too large"), "{err}");
    let (metrics, episodes) = check_files(&dir.join("out"), 0);
    assert!(!metrics.is_empty(), "the jobs before the limit are kept: {err}");
    assert!(metrics.len() < 12, "{err}");
    assert_eq!(
        metrics.keys().collect::<Vec<_>>(),
        episodes.keys().collect::<Vec<_>>(),
        "both tables hold the same jobs"
    );
}

#[test]
fn saving_onto_a_device_fails_and_appends_nothing() {
    use reach::repl::{Config, Session};
    let dir = scratch("device");
    let mut s = Session::new(Config {
        base_dir: dir.clone(),
        ..Config::default()
    });
    let script = script(60, 2, "0..1");
    let (maze, rest) = script.split_at(script.find("env e").unwrap());
    let (env, rest) = rest.split_at(rest.find("agent").unwrap());
    let agent = &rest[..rest.find("experiment").unwrap()];
    for item in [maze, env, agent] {
        let r = s.eval(item.trim());
        assert!(!r.failed, "{}", r.text);
    }
    let r = s.eval(":train dqn_a in e for 50 steps");
    assert!(!r.failed, "{}", r.text);
    for junk in ["/dev/full.safetensors", "/dev/full.ron"] {
        // left by the old bug, if it ever ran here as root
        let _ = std::fs::remove_file(junk);
    }
    let r = s.eval(":save dqn_a /dev/full");
    assert!(r.failed, "{}", r.text);
    assert!(
        r.text.contains("E1102") && r.text.contains("character device"),
        "{}",
        r.text
    );
    assert!(!Path::new("/dev/full.safetensors").exists() && !Path::new("/dev/full.ron").exists());
    assert!(std::fs::metadata("/dev/full").is_ok_and(|m| !m.is_file()));
    // a checkpoint beside it in a real directory still saves
    let r = s.eval(":save dqn_a kept");
    assert!(!r.failed, "{}", r.text);
    assert!(dir.join("kept.safetensors").exists() && dir.join("kept.ron").exists());
}

#[test]
fn two_experiments_of_one_script_into_one_output_are_refused_before_training() {
    let dir = scratch("shared_output");
    let one = script(60, 2, "0..1");
    let two = one.replacen("experiment k {", "experiment k2 {", 1);
    let body = &two[two.find("experiment k2").unwrap()..];
    write(&dir, &format!("{one}\n{body}"));
    let out = reach()
        .current_dir(&dir)
        .args(["run", "k.reach", "-q"])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("E1007"), "{stderr}");
    assert!(
        stderr.contains("experiments `k` and `k2` would both write their results to"),
        "{stderr}"
    );
    assert!(stderr.contains("its own `output:`"), "{stderr}");
    assert!(!dir.join("out/metrics.csv").exists(), "nothing trained");
    assert!(!dir.join("out/.reach.lock").exists(), "the first claim let go");
}

#[test]
fn a_claimed_directory_is_held_until_its_run_has_written() {
    let dir = scratch("claim");
    let path = write(&dir, &script(60, 2, "0..1"));
    let text = std::fs::read_to_string(&path).unwrap();
    let spec = reach::check::check_source("k.reach", &text, &reach::check::MemoryLoader::new())
        .spec
        .expect("the script checks");
    let opts = reach::results::Options {
        output: Some(dir.join("out")),
        plots: false,
        ..reach::results::Options::new(&dir)
    };
    let claim = reach::results::preflight(&spec, "k", &opts).expect("free");
    // between the check and the run, no other run can take the directory
    let e = reach::results::lock::DirLock::acquire(&dir.join("out")).expect_err("held by the claim");
    assert!(e.message.contains("is in use by another reach run"), "{}", e.message);
    let report = reach::results::run_claimed(&spec, "k", &opts, claim, &reach::run::Quiet).expect("runs");
    assert!(report.errors.is_empty());
    assert!(dir.join("out/metrics.csv").exists());
    reach::results::lock::DirLock::acquire(&dir.join("out")).expect("let go after the run");
}
