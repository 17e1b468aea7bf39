//! The `reach` command line.
//!
//! Exit codes: 0 success, 1 the script has errors, 2 usage or I/O errors,
//! 130 a `reach run` stopped by SIGINT (Ctrl-C) or SIGTERM after writing
//! what its jobs had.
//! Every error is a [`Diagnostic`], printed through `reach::diag` in the
//! `--message-format` asked for.
#![deny(clippy::unwrap_used, clippy::expect_used)]

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

use clap::{Parser, Subcommand, ValueEnum};

use reach::app::select::dir_for;
use reach::check::{self, Checked, DiskLoader};
use reach::diag::{codes, render as show, ColorMode, Diagnostic, Format as Shown};
use reach::registry::Registry;
use reach::render::{Format, RenderError};
use reach::results::Options;
use reach::run::RunOptions;
use reach::span::SourceMap;

#[derive(Parser)]
#[command(
    name = "reach",
    version,
    about = "A declarative experiment language for goal-based RL navigation",
    disable_help_subcommand = true
)]
struct Cli {
    /// How diagnostics are printed.
    #[arg(long, value_enum, default_value_t = MessageFormat::Human, global = true)]
    message_format: MessageFormat,
    /// Colour in diagnostics: on a terminal by default.
    #[arg(long, value_enum, default_value_t = Color::Auto, global = true)]
    color: Color,
    /// Warn when one (agent, seed) job may need more memory than this (`check`, `compile`, `run`): `8G`, `512M`, bytes.
    #[arg(long, value_name = "SIZE", value_parser = check::parse_size, global = true, default_value = "8G")]
    memory_limit: u64,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Check scripts (or runs' `spec.ron` files) and report every error, without running anything.
    Check {
        #[arg(required = true)]
        files: Vec<PathBuf>,
    },
    /// Check a script and print the lowered spec the runtime would run.
    Compile {
        file: PathBuf,
        #[arg(long, value_enum, default_value_t = Emit::Ron)]
        emit: Emit,
    },
    /// Run the experiments of a script (or of a run's `spec.ron`): train,
    /// plan, evaluate on schedule, write CSV and plots.
    Run {
        file: PathBuf,
        /// Run only this experiment (default: every experiment of the script).
        #[arg(conflicts_with = "experiment_flag")]
        experiment: Option<String>,
        /// Run only this experiment (the same as the positional name).
        #[arg(long = "experiment", value_name = "NAME")]
        experiment_flag: Option<String>,
        /// Run these seeds instead of the experiment's: `0..3` (end excluded), `0..=2`, or `1,4,7`.
        #[arg(long, value_parser = parse_seeds)]
        seeds: Option<Seeds>,
        /// Write results here instead of the experiment's `output:`.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Save every (agent, seed) learner as a checkpoint in this directory.
        #[arg(long)]
        save: Option<PathBuf>,
        /// (agent, seed) jobs run at once; each uses one core (default: all cores).
        #[arg(long)]
        jobs: Option<usize>,
        /// Print nothing on success: no progress, summary or list of files (errors still go to stderr).
        #[arg(long, short)]
        quiet: bool,
        /// Write CSV only, no plots.
        #[arg(long)]
        no_plots: bool,
        /// Publish live state on zenoh under this key prefix (overrides the script's `publish:`).
        #[arg(long, value_name = "KEY")]
        publish: Option<String>,
        /// When publishing: keep answering snapshot queries this many seconds after the run
        /// ends, so a reader that was away still learns how it ended.
        #[arg(long, value_name = "SECS", default_value_t = 0.0)]
        linger: f64,
        /// Stop a job that takes no env step for this many seconds (a planner whose graph
        /// grows without bound, an evaluation too large): it fails with E1009 saying where it
        /// was, and its results so far are kept. 0 turns the guard off.
        #[arg(long, value_name = "SECS", default_value_t = reach::run::STALL_LIMIT.as_secs_f64())]
        stall_limit: f64,
        /// Run only these jobs (ids from `reach jobs`), each writing its own file under
        /// `OUT/jobs/`; `reach merge` gathers them into the tables and plots.
        #[arg(long = "job", value_name = "ID", num_args = 1.., conflicts_with = "shard")]
        job: Vec<String>,
        /// Run shard K of N (1 ≤ K ≤ N): the jobs whose place in the run, counted from 0,
        /// is K-1 modulo N. Like --job, it leaves the tables to `reach merge`.
        #[arg(long, value_name = "K/N", value_parser = parse_shard)]
        shard: Option<(usize, usize)>,
        /// Keep the jobs whose files under `OUT/jobs/` are complete for this very spec and
        /// run the rest; results of another spec are refused, naming both hashes.
        #[arg(long)]
        resume: bool,
        #[command(flatten)]
        slurm: Box<SlurmArgs>,
        #[command(flatten)]
        zenoh: Box<ZenohArgs>,
    },
    /// List the jobs of a script's experiments — (experiment, agent, sweep point, seed) —
    /// with the stable ids `reach run --job` takes.
    Jobs {
        file: PathBuf,
        /// Only this experiment.
        experiment: Option<String>,
        /// List these seeds instead of the experiment's (as `reach run --seeds`).
        #[arg(long, value_parser = parse_seeds)]
        seeds: Option<Seeds>,
    },
    /// Gather the job files of results directories (shards run apart, or a run cut
    /// short) into the tidy CSVs and plots, the same bytes as a run in one process.
    Merge {
        /// Results directories, each with the run's `spec.ron` and its `jobs/`.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Write the tables and plots here (default: the first directory).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write CSV only, no plots.
        #[arg(long)]
        no_plots: bool,
        /// Print nothing on success.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Watch runs that publish on zenoh: a terminal dashboard, or the raw messages.
    Watch {
        /// A zenoh key expression, e.g. `reach/**` or `reach/four_rooms/**`.
        #[arg(default_value = "reach/**")]
        keyexpr: String,
        /// `tui`: the dashboard; `jsonl`: every message as one line of JSON on stdout.
        #[arg(long, value_enum, default_value_t = WatchFormat::Tui)]
        format: WatchFormat,
        /// Stop after this many messages.
        #[arg(long)]
        count: Option<usize>,
        /// Stop after this many seconds.
        #[arg(long, value_name = "SECS")]
        timeout: Option<f64>,
        /// Stop once every run seen has ended.
        #[arg(long)]
        until_end: bool,
        /// Serve the dashboard as a web page on ADDR instead (default 127.0.0.1:8080; port 0 takes a free one).
        #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = reach::live::web::DEFAULT_ADDRESS,
              conflicts_with_all = ["format", "count", "until_end"])]
        web: Option<String>,
        /// With --web: serve on an address other machines reach (not loopback).
        #[arg(long, requires = "web")]
        web_public: bool,
        #[command(flatten)]
        zenoh: ZenohArgs,
    },
    /// List the registered components, or describe one with its parameters.
    Help { name: Option<String> },
    /// Draw a maze, road network, arena or pinball table (or the world of an env) to PNG or SVG, or a maze as ASCII.
    Render {
        file: PathBuf,
        /// A maze, road or env of the script, an imported name, or an id such as `std::mazes::hard`.
        item: String,
        /// The picture to write: `.png` or `.svg`.
        #[arg(short, long, required_unless_present = "ascii", conflicts_with = "ascii")]
        output: Option<PathBuf>,
        /// Print a maze's map as text instead (`#`/`.`/`S`/`G` rows, or `+--+` thin walls).
        #[arg(long)]
        ascii: bool,
        /// Pixels per tile (mazes), metre (arenas), road unit (roads) or table side (pinball tables), 1 to 256.
        /// Default: 12 px a tile; arenas and roads fitted to 800 and 640 px, tables 600 px a side.
        #[arg(long, value_name = "PX", conflicts_with = "ascii")]
        scale: Option<u32>,
        /// Draw an env as the first episode of this seed starts it: a `grid_world`'s layout
        /// (drawn from the seed when generated), objects and agent (seed 0 without it), a `pinball` env's ball.
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Explore worlds, agents and planners interactively (`:help` inside).
    Repl {
        /// A script to load first.
        file: Option<PathBuf>,
        /// Run this transcript non-interactively and print it with the replies.
        #[arg(long)]
        script: Option<PathBuf>,
    },
}

/// `reach run --slurm`: the jobs as a Slurm job array.
#[derive(clap::Args, Clone, Debug, Default)]
struct SlurmArgs {
    /// Submit the jobs to Slurm as a job array instead of running them here: an sbatch
    /// script under `OUT/slurm/` whose task K runs `reach run FILE --job ID…` (this binary,
    /// the same --out and options); prints the array's id. With --resume, only the jobs
    /// whose results are missing or invalid are submitted.
    #[arg(long, conflicts_with_all = ["job", "shard", "jobs"])]
    slurm: bool,
    /// The Slurm partition to run in (`#SBATCH --partition`).
    #[arg(long, value_name = "P", requires = "slurm")]
    partition: Option<String>,
    /// Each task's time limit, as sbatch takes it: `30`, `1:00:00`, `2-00:00:00`.
    #[arg(long, value_name = "T", requires = "slurm")]
    time: Option<String>,
    /// CPUs per array task; a task with several jobs runs this many at once (default 1).
    #[arg(long, value_name = "C", requires = "slurm", value_parser = clap::value_parser!(u32).range(1..=4096))]
    cpus_per_task: Option<u32>,
    /// One more `#SBATCH` line, e.g. `--sbatch-arg=--account=proj` or `--sbatch-arg=--mem=4G`; repeatable.
    #[arg(
        long = "sbatch-arg",
        value_name = "ARG",
        requires = "slurm",
        allow_hyphen_values = true
    )]
    sbatch_arg: Vec<String>,
    /// A shell line each task runs before reach, e.g. `--prelude 'module load gcc'`; repeatable.
    #[arg(long, value_name = "LINE", requires = "slurm")]
    prelude: Vec<String>,
    /// At most N array tasks, the jobs dealt to them round-robin as `--shard K/N` deals
    /// them (default: one task per job).
    #[arg(long, value_name = "N", requires = "slurm", value_parser = clap::value_parser!(u32).range(1..))]
    tasks: Option<u32>,
    /// Wait until the array has ended (polling squeue, then sacct), list the tasks that
    /// failed with their logs, and merge the job files into the tables and plots.
    #[arg(long, requires = "slurm")]
    wait: bool,
}

/// `reach watch --web`: take the address first (a port in use is an error
/// before zenoh starts), then serve until the timeout or Ctrl-C.
fn watch_web(
    cli: &Cli,
    address: &str,
    public: bool,
    options: &reach::live::watch::WatchOptions,
) -> Result<ExitCode, Diagnostic> {
    let address = reach::live::web::parse_address(address)?;
    let listener = reach::live::web::bind(address, public)?;
    if !address.ip().is_loopback() {
        emit(
            cli,
            &[Diagnostic::warning(
                codes::WEB_PUBLIC,
                format!("the dashboard is served to every machine that reaches {address}"),
            )
            .help("the page is read-only, but anyone who opens it sees the runs, unencrypted")],
        );
    }
    reach::live::web::serve(listener, options, |at| {
        reach::errln!("the dashboard is at http://{at}/ (Ctrl-C stops it)");
    })
    .map_err(|e| Diagnostic::error(codes::LIVE, format!("{e:#}")))?;
    Ok(ExitCode::SUCCESS)
}

/// How to reach other zenoh nodes (default: zenoh's peer mode, which finds
/// peers on this machine and network by multicast scouting).
#[derive(clap::Args, Clone, Debug, Default)]
struct ZenohArgs {
    /// Connect to this zenoh endpoint (a router or peer), e.g. `tcp/192.168.1.7:7447`; repeatable.
    #[arg(long, value_name = "ENDPOINT")]
    connect: Vec<String>,
    /// Listen on this zenoh endpoint, e.g. `tcp/0.0.0.0:7447`; repeatable.
    #[arg(long, value_name = "ENDPOINT")]
    listen: Vec<String>,
    /// zenoh's own JSON5 configuration file (`--connect`/`--listen` override its endpoints).
    #[arg(long, value_name = "FILE")]
    zenoh_config: Option<PathBuf>,
}

impl ZenohArgs {
    fn options(&self) -> reach::live::ZenohOptions {
        reach::live::ZenohOptions {
            connect: self.connect.clone(),
            listen: self.listen.clone(),
            config: self.zenoh_config.clone(),
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum WatchFormat {
    Tui,
    Jsonl,
}

#[derive(Clone, Copy, ValueEnum)]
enum MessageFormat {
    Human,
    Json,
}

#[derive(Clone, Copy, ValueEnum)]
enum Color {
    Auto,
    Always,
    Never,
}

#[derive(Clone, Copy, ValueEnum)]
enum Emit {
    Ron,
    Json,
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => return usage_error(&e),
    };
    match run(&cli) {
        Ok(code) => code,
        Err(e) => {
            emit(&cli, &[e]);
            ExitCode::from(2)
        }
    }
}

/// Bad arguments: clap's own text (usage and all), or under
/// `--message-format json` one diagnostic whose notes hold the usage.
fn usage_error(e: &clap::Error) -> ExitCode {
    let args: Vec<String> = std::env::args().collect();
    let json = args.windows(2).any(|w| w[0] == "--message-format" && w[1] == "json")
        || args.iter().any(|a| a == "--message-format=json");
    if !json || !e.use_stderr() {
        e.exit()
    }
    let text = e.render().to_string();
    let mut lines = text.trim().lines();
    let message = lines.next().unwrap_or_default();
    let rest = lines.collect::<Vec<_>>().join("\n");
    let mut fault = Diagnostic::error(codes::BAD_ARGUMENT, message.strip_prefix("error: ").unwrap_or(message));
    if !rest.trim().is_empty() {
        fault = fault.note(rest.trim());
    }
    let text = show(&SourceMap::default(), &[fault], Shown::Json);
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
    ExitCode::from(2)
}

/// What stops a command: one diagnostic (exit code 2).
type Outcome = Result<ExitCode, Diagnostic>;

/// Print span-less diagnostics to stderr in the chosen format.
fn emit(cli: &Cli, diagnostics: &[Diagnostic]) {
    emit_in(cli, &SourceMap::default(), diagnostics);
}

/// Print diagnostics that may point into `sources` (a job's fault names
/// its agent's line in the script).
fn emit_in(cli: &Cli, sources: &SourceMap, diagnostics: &[Diagnostic]) {
    let text = show(sources, diagnostics, format(cli));
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

/// `--message-format` and `--color`, for stderr.
fn format(cli: &Cli) -> Shown {
    match cli.message_format {
        MessageFormat::Json => Shown::Json,
        MessageFormat::Human => Shown::Human(match cli.color {
            Color::Always => ColorMode::Always,
            Color::Never => ColorMode::Never,
            Color::Auto if std::io::stderr().is_terminal() => ColorMode::Always,
            Color::Auto => ColorMode::Never,
        }),
    }
}

/// Write to stdout. `reach compile x | head`: a closed pipe is the reader's
/// choice, not an error.
fn print(bytes: &[u8]) -> Result<(), Diagnostic> {
    match std::io::stdout().lock().write_all(bytes) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(Diagnostic::error(
            codes::CANNOT_WRITE,
            format!("cannot write to stdout: {e}"),
        )),
        _ => Ok(()),
    }
}

/// A script that cannot be read.
fn unreadable(e: check::ReadError) -> Diagnostic {
    Diagnostic::error(codes::CANNOT_READ, e.to_string())
}

/// Check a script, or a spec (`.ron`: a run's `spec.ron`, validated as a
/// script is), and add the cost model's warnings about what its jobs need.
fn check_file(cli: &Cli, file: &Path) -> Result<Checked, check::ReadError> {
    let mut checked = if file.extension().is_some_and(|e| e == "ron") {
        check::check_spec_path(file, &DiskLoader)?
    } else {
        check::check_path(file, &DiskLoader)?
    };
    if let Some(spec) = &checked.spec {
        let limits = check::Limits {
            memory: cli.memory_limit,
        };
        checked.diagnostics.extend(check::resources(spec, &limits));
    }
    Ok(checked)
}

fn run(cli: &Cli) -> Outcome {
    match &cli.command {
        Command::Check { files } => {
            // Every file is checked; the exit code is the worst outcome.
            let (mut failed, mut unreadable_file) = (false, false);
            for file in files {
                match check_file(cli, file) {
                    Ok(checked) => {
                        report(cli, &checked);
                        failed |= checked.spec.is_none();
                    }
                    Err(e) => {
                        emit(cli, &[unreadable(e)]);
                        unreadable_file = true;
                    }
                }
            }
            Ok(if unreadable_file {
                ExitCode::from(2)
            } else if failed {
                ExitCode::from(1)
            } else {
                ExitCode::SUCCESS
            })
        }
        Command::Compile { file, emit } => {
            let checked = check_file(cli, file).map_err(unreadable)?;
            report(cli, &checked);
            let Some(spec) = &checked.spec else {
                return Ok(ExitCode::from(1));
            };
            let text = match emit {
                Emit::Ron => spec.to_ron().map_err(|e| e.to_string()),
                Emit::Json => spec.to_json().map_err(|e| e.to_string()),
            }
            .map_err(|e| Diagnostic::error(codes::INTERNAL, format!("cannot serialise the spec: {e}")))?;
            print(format!("{text}\n").as_bytes())?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Run {
            file,
            experiment,
            experiment_flag,
            seeds,
            no_plots,
            out,
            save,
            jobs,
            quiet,
            publish,
            linger,
            stall_limit,
            job,
            shard,
            resume,
            slurm,
            zenoh,
        } => run_experiments(
            cli,
            file,
            experiment.as_deref().or(experiment_flag.as_deref()),
            RunArgs {
                seeds: seeds.as_ref().map(|s| s.0.clone()),
                plots: !*no_plots,
                out: out.clone(),
                save: save.clone(),
                jobs: *jobs,
                quiet: *quiet,
                publish: publish.clone(),
                linger: *linger,
                stall_limit: *stall_limit,
                select: match (shard, job.is_empty()) {
                    (Some((k, n)), _) => Some(reach::results::Select::Shard { k: *k, n: *n }),
                    (None, false) => Some(reach::results::Select::Jobs(job.clone())),
                    (None, true) => None,
                },
                resume: *resume,
                zenoh: zenoh.options(),
                slurm: slurm.slurm.then(|| (**slurm).clone()),
            },
        ),
        Command::Jobs {
            file,
            experiment,
            seeds,
        } => list_jobs(cli, file, experiment.as_deref(), seeds.as_ref().map(|s| s.0.clone())),
        Command::Merge {
            dirs,
            out,
            no_plots,
            quiet,
        } => merge(cli, dirs, out.as_deref(), !*no_plots, *quiet),
        Command::Watch {
            keyexpr,
            format,
            count,
            timeout,
            until_end,
            web,
            web_public,
            zenoh,
        } => {
            let timeout = match timeout {
                Some(t) if !(t.is_finite() && *t > 0.0) => {
                    return Err(Diagnostic::error(
                        codes::BAD_ARGUMENT,
                        "--timeout must be a positive number of seconds",
                    ));
                }
                t => t.map(std::time::Duration::from_secs_f64),
            };
            let options = reach::live::watch::WatchOptions {
                keyexpr: keyexpr.clone(),
                zenoh: zenoh.options(),
                count: *count,
                timeout,
                until_end: *until_end,
            };
            if let Some(address) = web {
                return watch_web(cli, address, *web_public, &options);
            }
            let watched = match format {
                WatchFormat::Jsonl => reach::live::watch::jsonl(&options, &mut std::io::stdout().lock()),
                WatchFormat::Tui => {
                    if !std::io::stdout().is_terminal() {
                        return Err(Diagnostic::error(codes::TERMINAL, "the dashboard needs a terminal")
                            .help("use --format jsonl to print the messages"));
                    }
                    reach::live::watch::tui(&options)
                }
            };
            watched.map_err(|e| Diagnostic::error(codes::LIVE, format!("{e:#}")))?;
            Ok(ExitCode::SUCCESS)
        }
        Command::Help { name } => help(cli, name.as_deref()),
        Command::Render {
            file,
            item,
            output,
            ascii,
            scale,
            seed,
        } => render(cli, file, item, output.as_deref(), *ascii, *scale, *seed),
        Command::Repl { file, script } => {
            let style = reach::repl::terminal::Style {
                json: matches!(cli.message_format, MessageFormat::Json),
                color: match cli.color {
                    Color::Always => Some(true),
                    Color::Never => Some(false),
                    Color::Auto => None,
                },
            };
            let code = match script {
                Some(script) => reach::repl::terminal::script(file.as_deref(), script, style),
                None => reach::repl::terminal::interactive(file.as_deref(), style),
            };
            Ok(ExitCode::from(code as u8))
        }
    }
}

/// The options of `reach run` besides the file and experiment.
struct RunArgs {
    seeds: Option<Vec<u64>>,
    plots: bool,
    out: Option<PathBuf>,
    save: Option<PathBuf>,
    jobs: Option<usize>,
    quiet: bool,
    publish: Option<String>,
    linger: f64,
    stall_limit: f64,
    select: Option<reach::results::Select>,
    resume: bool,
    zenoh: reach::live::ZenohOptions,
    /// `--slurm`: submit instead of running here.
    slurm: Option<SlurmArgs>,
}

/// `reach jobs`: one line per job — id, experiment, series, seed.
fn list_jobs(cli: &Cli, file: &Path, only: Option<&str>, seeds: Option<Vec<u64>>) -> Outcome {
    let checked = check_file(cli, file).map_err(unreadable)?;
    report(cli, &checked);
    let Some(spec) = &checked.spec else {
        return Ok(ExitCode::from(1));
    };
    let chosen = reach::app::select::experiments(spec, file, only).map_err(Diagnostic::from)?;
    let mut text = String::from("id\texperiment\tagent\tseed\tpoint\n");
    for id in &chosen {
        let opts = RunOptions {
            seeds: seeds.clone(),
            ..RunOptions::new(".")
        };
        let plan = reach::run::Plan::new(spec, id, &opts).map_err(Diagnostic::from)?;
        for j in plan.jobs() {
            let point: Vec<String> = j
                .sweep
                .iter()
                .filter_map(|(n, v)| Some(format!("{n}={}", v.as_ref()?)))
                .collect();
            text.push_str(&format!(
                "{}\t{}\t{}\t{}\t{}\n",
                j.id,
                j.experiment,
                j.agent,
                j.seed,
                point.join(" ")
            ));
        }
    }
    print(text.as_bytes())?;
    Ok(ExitCode::SUCCESS)
}

/// `reach merge DIR…`.
fn merge(cli: &Cli, dirs: &[PathBuf], out: Option<&Path>, plots: bool, quiet: bool) -> Outcome {
    let first = dirs
        .first()
        .ok_or_else(|| Diagnostic::error(codes::BAD_ARGUMENT, "name a results directory"))?;
    let spec_path = first.join("spec.ron");
    if !spec_path.is_file() {
        return Err(Diagnostic::error(
            codes::CANNOT_READ,
            format!("{} has no spec.ron: it is not a results directory", first.display()),
        )
        .help("merge the directories `reach run --job` or `--shard` wrote into (its --out or `output:`)"));
    }
    let checked = check_file(cli, &spec_path).map_err(unreadable)?;
    report(cli, &checked);
    let Some(spec) = &checked.spec else {
        return Ok(ExitCode::from(1));
    };
    let text = std::fs::read_to_string(&spec_path)
        .map_err(|e| Diagnostic::error(codes::CANNOT_READ, format!("{}: {e}", spec_path.display())))?;
    let out = out.unwrap_or(first);
    let merged = reach::results::merge(spec, &text, dirs, out, plots)?;
    emit(cli, &merged.errors);
    let missing = !merged.missing.is_empty();
    if missing {
        let n = merged.missing.len();
        emit(
            cli,
            &[Diagnostic::error(
                codes::MISSING_JOBS,
                format!(
                    "{n} job{} of the run {} no complete file in {}: {}",
                    if n == 1 { "" } else { "s" },
                    if n == 1 { "has" } else { "have" },
                    dirs.iter()
                        .map(|d| d.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", "),
                    merged.missing.join(", ")
                ),
            )
            .help("run them (`reach run FILE --job ID…`, or `--resume` into one directory), then merge again")],
        );
    }
    if !quiet {
        reach::outln!("merged {} job{}", merged.jobs, if merged.jobs == 1 { "" } else { "s" });
        for f in &merged.files {
            reach::outln!("  wrote {}", f.display());
        }
    }
    Ok(if missing || !merged.errors.is_empty() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// `--shard K/N` with 1 ≤ K ≤ N.
fn parse_shard(text: &str) -> Result<(usize, usize), String> {
    let bad = || format!("`{text}` is not a shard: write K/N with 1 ≤ K ≤ N, e.g. `--shard 1/3`");
    let (k, n) = text.split_once('/').ok_or_else(bad)?;
    let k: usize = k.trim().parse().map_err(|_| bad())?;
    let n: usize = n.trim().parse().map_err(|_| bad())?;
    if n == 0 {
        return Err(format!("`{text}`: a run cannot be cut into 0 shards (N is at least 1)"));
    }
    if k == 0 || k > n {
        return Err(format!(
            "`{text}`: shards are counted from 1 to {n}, so K must be between 1 and {n}"
        ));
    }
    Ok((k, n))
}

fn run_experiments(cli: &Cli, file: &Path, only: Option<&str>, args: RunArgs) -> Outcome {
    if let Some(slurm) = args.slurm.clone() {
        return run_on_slurm(cli, file, only, &args, &slurm);
    }
    let RunArgs {
        seeds,
        plots,
        out,
        save,
        jobs,
        quiet,
        publish,
        linger,
        stall_limit,
        select,
        resume,
        zenoh,
        slurm: _,
    } = args;
    if !(linger.is_finite() && (0.0..=86_400.0).contains(&linger)) {
        return Err(Diagnostic::error(
            codes::BAD_ARGUMENT,
            "--linger must be a number of seconds from 0 to 86400",
        ));
    }
    if !(stall_limit.is_finite() && (0.0..=1e9).contains(&stall_limit)) {
        return Err(Diagnostic::error(
            codes::BAD_ARGUMENT,
            "--stall-limit must be a number of seconds, from 0 (no guard) up",
        ));
    }
    let stall_limit = (stall_limit > 0.0).then(|| std::time::Duration::from_secs_f64(stall_limit));
    // SIGINT (Ctrl-C) and SIGTERM ask every job to stop at its next step;
    // what they have is written, flagged as cancelled, and the run exits
    // 130. A second signal exits at once.
    let interrupted = Arc::new(AtomicBool::new(false));
    {
        let flag = interrupted.clone();
        let warning = Diagnostic::warning(
            codes::INTERRUPTED,
            "interrupted: every job stops at its next step and what they have is written",
        )
        .note("a second Ctrl-C (or SIGTERM) exits at once");
        let text = show(&SourceMap::default(), &[warning], format(cli));
        let installed = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
            let _ = std::io::stderr().lock().write_all(text.as_bytes());
        });
        if let Err(e) = installed {
            let warning = Diagnostic::warning(
                codes::INTERRUPTED,
                format!("cannot handle Ctrl-C and SIGTERM: {e}; they will stop the run without writing"),
            );
            emit(cli, &[warning]);
        }
    }
    if let Some(key) = &publish {
        reach::live::check_prefix(key)
            .map_err(|e| Diagnostic::error(codes::BAD_ARGUMENT, format!("--publish: {e}")))?;
    }
    // a bad zenoh configuration is an error now, not after the first experiment
    reach::live::config(&zenoh).map_err(|e| Diagnostic::error(codes::LIVE, e.to_string()))?;
    // a script, or a run's spec.ron validated as a script is
    let checked = check_file(cli, file).map_err(unreadable)?;
    report(cli, &checked);
    let sources = &checked.sources;
    let Some(spec) = &checked.spec else {
        return Ok(ExitCode::from(1));
    };
    let mut chosen = reach::app::select::experiments(spec, file, only).map_err(Diagnostic::from)?;
    let base_dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
    // --job: the ids of each experiment; an id of none of them is refused
    let mut own: std::collections::BTreeMap<String, Vec<String>> = std::collections::BTreeMap::new();
    if let Some(reach::results::Select::Jobs(ids)) = &select {
        for id in &chosen {
            let opts = RunOptions {
                seeds: seeds.clone(),
                ..RunOptions::new(base_dir.clone())
            };
            let plan = reach::run::Plan::new(spec, id, &opts).map_err(Diagnostic::from)?;
            own.insert(id.clone(), plan.jobs().into_iter().map(|j| j.id).collect());
        }
        let known: Vec<&str> = own.values().flatten().map(String::as_str).collect();
        if let Some(bad) = ids.iter().find(|i| !known.contains(&i.as_str())) {
            return Err(Diagnostic::error(
                codes::BAD_ARGUMENT,
                format!("--job {bad}: no experiment run here has such a job"),
            )
            .maybe_help(reach::diag::did_you_mean(bad, known.iter().copied()))
            .note("`reach jobs FILE` lists the jobs with their ids"));
        }
        chosen.retain(|id| own.get(id).is_some_and(|o| ids.iter().any(|i| o.contains(i))));
    }
    let options = |id: &str| Options {
        run: RunOptions {
            jobs: jobs.unwrap_or_else(reach::learn::threads::cores),
            seeds: seeds.clone(),
            cancel: Some(interrupted.clone()),
            stall_limit,
            ..RunOptions::new(base_dir.clone())
        },
        // several experiments with one --out each get a subdirectory
        output: out.as_ref().map(|o| dir_for(o, id, chosen.len())),
        save: save.as_ref().map(|d| dir_for(d, id, chosen.len())),
        progress: !quiet,
        plots,
        select: match &select {
            // each experiment runs the ids that are its own
            Some(reach::results::Select::Jobs(ids)) => Some(reach::results::Select::Jobs(
                ids.iter()
                    .filter(|i| own.get(id).is_some_and(|o| o.contains(*i)))
                    .cloned()
                    .collect(),
            )),
            other => other.clone(),
        },
        resume,
    };
    // Every output and --save directory is checked, and every output
    // directory held from now until its experiment has written its last
    // file, before the first experiment trains: no other run can take one
    // in between.
    let mut claims = Vec::new();
    for id in &chosen {
        let claim = reach::results::claim(spec, id, &options(id), &claims)
            .map_err(|e| e.context(format_args!("experiment `{id}`")))?;
        claims.push(claim);
    }
    let mut claims = claims.into_iter();
    let mut failed = false;
    for (k, id) in chosen.iter().enumerate() {
        let claim = claims.next();
        if interrupted.load(Ordering::SeqCst) {
            // say so: a signal before an experiment begins leaves nothing of it
            let left: Vec<String> = chosen[k..].iter().map(|e| format!("`{e}`")).collect();
            let note = Diagnostic::error(
                codes::CANCELLED,
                format!(
                    "cancelled before it began: {} (nothing of it was run or written)",
                    left.join(", ")
                ),
            );
            emit(cli, &[note]);
            break;
        }
        let opts = options(id);
        let started = std::time::Instant::now();
        let live = reach::live::publish::PublishOptions::of(&spec.experiments[id], publish.as_deref(), zenoh.clone())
            .map(|o| reach::live::publish::PublishOptions {
                linger: std::time::Duration::from_secs_f64(linger),
                ..o
            });
        let publisher = match &live {
            Some(live) => {
                let run_seeds = seeds.clone().unwrap_or_else(|| spec.experiments[id].seeds.clone());
                match reach::live::publish::Publisher::start(spec, id, &run_seeds, live) {
                    Ok(p) => {
                        if !quiet {
                            reach::errln!("publishing experiment `{id}` on zenoh under `{}/**`", live.prefix);
                        }
                        Some(p)
                    }
                    // the results matter more than the live view
                    Err(e) => {
                        let warning =
                            Diagnostic::warning(codes::LIVE, format!("experiment `{id}`: not publishing: {e}"));
                        emit(cli, &[warning]);
                        None
                    }
                }
            }
            None => None,
        };
        let listener: &dyn reach::run::Sink = match &publisher {
            Some(p) => p,
            None => &reach::run::Quiet,
        };
        let report = match claim {
            Some(claim) => reach::results::run_claimed(spec, id, &opts, claim, listener),
            None => reach::results::run_with(spec, id, &opts, listener),
        };
        if let Some(p) = publisher {
            if linger > 0.0 && !quiet {
                reach::errln!("answering snapshot queries for {linger} s more (--linger)");
            }
            p.finish();
        }
        let report = report.map_err(|e| e.context(format_args!("experiment `{id}`")))?;
        // the jobs' warnings, then their faults, each in its experiment
        for found in [&report.warnings, &report.errors] {
            let found: Vec<Diagnostic> = found
                .iter()
                .map(|d| d.clone().context(format_args!("experiment `{id}`")))
                .collect();
            emit_in(cli, sources, &found);
        }
        failed |= !report.errors.is_empty();
        if quiet {
            // -q: nothing on success; faults went to stderr above
            continue;
        }
        let steps: u64 = report.jobs.iter().map(|j| j.steps).sum();
        let secs = started.elapsed().as_secs_f64();
        reach::outln!(
            "experiment `{id}`: {} job{}, {steps} env steps in {secs:.1} s ({:.0} steps/s)",
            report.jobs.len(),
            if report.jobs.len() == 1 { "" } else { "s" },
            steps as f64 / secs.max(1e-9)
        );
        for j in &report.jobs {
            if let Some(last) = j.evals.iter().rev().find(|e| !reach::run::is_graph_metric(&e.metric)) {
                let size = |m: &str| j.evals.iter().rev().find(|e| e.metric == m).map(|e| e.value);
                let graph = match (size("nodes"), size("finite_edges")) {
                    (Some(n), Some(e)) => format!(
                        ", graph of {n} node{} and {e} finite edge{}",
                        if n == 1.0 { "" } else { "s" },
                        if e == 1.0 { "" } else { "s" }
                    ),
                    _ => String::new(),
                };
                reach::outln!(
                    "  {} seed {}: {} {:.3} at step {}{graph}",
                    j.agent,
                    j.seed,
                    last.metric,
                    last.value,
                    last.step
                );
            }
            if let Some(c) = &j.checkpoint {
                reach::outln!("    saved {}", c.display());
            }
        }
        if report.resumed > 0 {
            reach::outln!(
                "  kept {} finished job{} from an earlier run (--resume)",
                report.resumed,
                if report.resumed == 1 { "" } else { "s" }
            );
        }
        for f in &report.files {
            reach::outln!("  wrote {}", f.display());
        }
        if let (Some(dir), Some(_)) = (&report.output, &opts.select) {
            reach::outln!(
                "  job files in {}; `reach merge {}` gathers them into the tables and plots",
                dir.join(reach::results::jobs::JOBS_DIR).display(),
                dir.display()
            );
        }
        if report.output.is_none() {
            reach::outln!("  (no `output:` and no --out: results were not written)");
        }
    }
    Ok(if interrupted.load(Ordering::SeqCst) {
        ExitCode::from(130)
    } else if failed {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// `reach run --slurm`: each chosen experiment's jobs (with `--resume`, those
/// without a complete file) as one Slurm job array; with `--wait`, the
/// arrays waited for, failed tasks listed with their logs, and the job files
/// merged as `reach merge` does.
fn run_on_slurm(cli: &Cli, file: &Path, only: Option<&str>, args: &RunArgs, slurm: &SlurmArgs) -> Outcome {
    use reach::app::slurm;
    let absolute = |p: &Path| {
        std::path::absolute(p).map_err(|e| Diagnostic::error(codes::BAD_ARGUMENT, format!("{}: {e}", p.display())))
    };
    if !args.zenoh.listen.is_empty() {
        return Err(Diagnostic::error(
            codes::BAD_ARGUMENT,
            "--listen with --slurm: every array task would listen on the same endpoint",
        )
        .help("listen in one place (`reach watch --listen ENDPOINT`, or a zenoh router) and give the tasks --connect ENDPOINT"));
    }
    if let Some(key) = &args.publish {
        reach::live::check_prefix(key)
            .map_err(|e| Diagnostic::error(codes::BAD_ARGUMENT, format!("--publish: {e}")))?;
    }
    reach::live::config(&args.zenoh).map_err(|e| Diagnostic::error(codes::LIVE, e.to_string()))?;
    slurm::check_commands(slurm.wait)?;
    let checked = check_file(cli, file).map_err(unreadable)?;
    report(cli, &checked);
    let Some(spec) = &checked.spec else {
        return Ok(ExitCode::from(1));
    };
    let chosen = reach::app::select::experiments(spec, file, only).map_err(Diagnostic::from)?;
    let base_dir = file.parent().map(Path::to_path_buf).unwrap_or_default();
    let cpus = slurm.cpus_per_task.unwrap_or(1);
    let opts = slurm::Options {
        partition: slurm.partition.clone(),
        time: slurm.time.clone(),
        cpus_per_task: slurm.cpus_per_task.map(|c| c as usize),
        sbatch_args: slurm.sbatch_arg.clone(),
        prelude: slurm.prelude.clone(),
        tasks: slurm.tasks.map(|t| t as usize),
        resume: args.resume,
    };
    // what every task is told besides its experiment, directory and jobs
    let mut forward: Vec<String> = vec![
        "--jobs".into(),
        cpus.to_string(),
        "--memory-limit".into(),
        cli.memory_limit.to_string(),
        "--stall-limit".into(),
        args.stall_limit.to_string(),
    ];
    if matches!(cli.message_format, MessageFormat::Json) {
        forward.extend(["--message-format".into(), "json".into()]);
    }
    if let Some(seeds) = &args.seeds {
        let list: Vec<String> = seeds.iter().map(u64::to_string).collect();
        forward.extend(["--seeds".into(), list.join(",")]);
    }
    if let Some(key) = &args.publish {
        forward.extend(["--publish".into(), key.clone()]);
    }
    if args.linger > 0.0 {
        forward.extend(["--linger".into(), args.linger.to_string()]);
    }
    for c in &args.zenoh.connect {
        forward.extend(["--connect".into(), c.clone()]);
    }
    if let Some(c) = &args.zenoh.config {
        forward.extend(["--zenoh-config".into(), absolute(c)?.display().to_string()]);
    }
    let exe = std::env::current_exe()
        .map_err(|e| Diagnostic::error(codes::INTERNAL, format!("cannot tell where this reach binary is: {e}")))?;
    let workdir = std::env::current_dir()
        .map_err(|e| Diagnostic::error(codes::BAD_ARGUMENT, format!("cannot tell the current directory: {e}")))?;
    let mut arrays = Vec::new();
    for id in &chosen {
        let options = Options {
            output: args.out.as_ref().map(|o| dir_for(o, id, chosen.len())),
            ..Options::new(base_dir.clone())
        };
        let dir = reach::results::output_dir(spec, id, &options).ok_or_else(|| {
            Diagnostic::error(
                codes::RUN,
                format!("experiment `{id}` has no `output:` and no --out was given: --slurm's tasks write their results into a directory"),
            )
            .help("give --out DIR, on a file system every node sees")
        })?;
        let dir = absolute(&dir)?;
        let mut task_forward = forward.clone();
        if let Some(save) = &args.save {
            task_forward.extend([
                "--save".into(),
                absolute(&dir_for(save, id, chosen.len()))?.display().to_string(),
            ]);
        }
        let array = slurm::prepare(spec, id, args.seeds.as_deref(), &dir, &opts)
            .map_err(|e| e.context(format_args!("experiment `{id}`")))?;
        if array.tasks.is_empty() {
            if !args.quiet {
                reach::outln!(
                    "experiment `{id}`: all {} jobs have complete results in {}; nothing to submit",
                    array.total,
                    dir.display()
                );
            }
            arrays.push((array, None));
            continue;
        }
        let command = slurm::TaskCommand {
            exe: exe.clone(),
            workdir: workdir.clone(),
            file: file.to_path_buf(),
            forward: task_forward,
        };
        let text = slurm::script(&array, &command, &opts)?;
        let submitted = slurm::submit(&array, &text).map_err(|e| e.context(format_args!("experiment `{id}`")))?;
        if args.quiet {
            reach::outln!("{}", submitted.id);
        } else {
            let n = array.submitted();
            let t = array.tasks.len();
            reach::outln!(
                "experiment `{id}`: submitted {n} job{} as Slurm array {} ({t} task{})",
                if n == 1 { "" } else { "s" },
                submitted.id,
                if t == 1 { "" } else { "s" }
            );
            if array.kept > 0 {
                reach::outln!(
                    "  kept {} finished job{} from an earlier run (--resume)",
                    array.kept,
                    if array.kept == 1 { "" } else { "s" }
                );
            }
            reach::outln!("  script {}", submitted.script.display());
            reach::outln!(
                "  logs {}",
                dir.join(slurm::SLURM_DIR)
                    .join("logs")
                    .join(format!("{}_*.out", submitted.id))
                    .display()
            );
            if !slurm.wait {
                reach::outln!(
                    "  `reach merge {}` gathers the results once the array has ended (or run with --wait)",
                    dir.display()
                );
            }
        }
        arrays.push((array, Some(submitted)));
    }
    if !slurm.wait {
        return Ok(ExitCode::SUCCESS);
    }
    let mut failed = false;
    for (array, submitted) in &arrays {
        if let Some(sub) = submitted {
            let ends = slurm::wait(&sub.id, array.tasks.len(), !args.quiet)?;
            if let (Some(ends), false) = (&ends, args.quiet) {
                let mut counts: std::collections::BTreeMap<&str, usize> = std::collections::BTreeMap::new();
                for e in ends {
                    *counts.entry(e.state.as_str()).or_default() += 1;
                }
                let said: Vec<String> = counts.iter().map(|(s, n)| format!("{n} {s}")).collect();
                reach::outln!("array {} ended: {}", sub.id, said.join(", "));
            }
            let bad = slurm::failed(array, &sub.id, ends.as_deref());
            if !bad.is_empty() {
                emit(cli, &[slurm::failed_diagnostic(array, &sub.id, &bad)]);
                failed = true;
            }
        }
        let merged = merge(cli, std::slice::from_ref(&array.dir), None, args.plots, args.quiet)?;
        failed |= merged != ExitCode::SUCCESS;
    }
    Ok(if failed { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

fn render(
    cli: &Cli,
    file: &Path,
    item: &str,
    output: Option<&Path>,
    ascii: bool,
    scale: Option<u32>,
    seed: Option<u64>,
) -> Outcome {
    if let Some(path) = output {
        if Format::from_path(path).is_none() {
            return Err(RenderError::UnknownFormat(path.to_path_buf()).into());
        }
    }
    if let Some(s) = scale.filter(|s| !reach::render::SCALES.contains(s)) {
        return Err(RenderError::Scale(s).into());
    }
    let checked = check::check_path(file, &DiskLoader).map_err(unreadable)?;
    report(cli, &checked);
    if checked.spec.is_none() {
        return Ok(ExitCode::from(1));
    }
    let found = reach::app::named::find_seeded(&checked, item, &DiskLoader, seed)?;
    match output {
        Some(path) if !ascii => reach::outln!("wrote `{}`: {}", path.display(), found.write_scaled(path, scale)?),
        _ => {
            let maze = found
                .as_text()
                .map_err(|e| Diagnostic::error(codes::NOTHING_TO_DRAW, e).help("use `-o FILE.png` or `-o FILE.svg`"))?;
            let text = reach::render::ascii(&maze);
            let notes: Vec<Diagnostic> = text
                .notes
                .iter()
                .map(|note| Diagnostic::warning(codes::NOT_SHOWN, note.clone()))
                .collect();
            emit(cli, &notes);
            print(text.text.as_bytes())?;
        }
    }
    Ok(ExitCode::SUCCESS)
}

/// Print a script's diagnostics to stderr in the chosen format.
fn report(cli: &Cli, checked: &Checked) {
    if checked.diagnostics.is_empty() {
        return;
    }
    let format = format(cli);
    let mut text = show(&checked.sources, &checked.diagnostics, format);
    let errors = checked.error_count();
    if errors > 0 && format != Shown::Json {
        let s = if errors == 1 { "" } else { "s" };
        text.push_str(&format!("error: could not check the script: {errors} error{s}\n"));
    }
    let _ = std::io::stderr().lock().write_all(text.as_bytes());
}

fn help(cli: &Cli, name: Option<&str>) -> Outcome {
    let registry = Registry::get();
    let mut out = String::new();
    match name {
        None => {
            out.push_str("reach items and components (`reach help NAME` for fields, parameters and examples):\n");
            out.push_str(&registry.listing());
            out.push_str("\nstdlib modules: ");
            out.push_str(&reach::stdlib::module_names().collect::<Vec<_>>().join(", "));
            out.push('\n');
        }
        Some(name) => {
            let Some(described) = registry.describe(name) else {
                let names = registry.help_names();
                let unknown = Diagnostic::error(
                    codes::UNKNOWN_COMPONENT,
                    format!("no item, line or component named `{name}`"),
                )
                .maybe_help(reach::diag::did_you_mean(name, names))
                .note("`reach help` lists them all");
                emit(cli, &[unknown]);
                return Ok(ExitCode::from(2));
            };
            out.push_str(&described);
        }
    }
    print(out.as_bytes())?;
    Ok(ExitCode::SUCCESS)
}

/// The seeds of `--seeds`.
#[derive(Clone, Debug)]
struct Seeds(Vec<u64>);

/// `0..3`, `0..=2` or `1,4,7`.
fn parse_seeds(text: &str) -> Result<Seeds, String> {
    let bad = || format!("`{text}` is not a seed range: write `0..3` (3 excluded), `0..=2` or `1,4,7`");
    let num = |s: &str| s.trim().parse::<u64>().map_err(|_| bad());
    let seeds: Vec<u64> = if let Some((a, b)) = text.split_once("..=") {
        (num(a)?..=num(b)?).collect()
    } else if let Some((a, b)) = text.split_once("..") {
        (num(a)?..num(b)?).collect()
    } else {
        text.split(',').map(num).collect::<Result<_, _>>()?
    };
    if seeds.is_empty() {
        return Err(format!("`{text}` names no seed"));
    }
    Ok(Seeds(seeds))
}
