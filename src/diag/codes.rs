//! The codes of diagnostics that have no place in a script: the command
//! line and files, the runtime, checkpoints and the REPL's commands. The
//! checker's codes (E00xx–E07xx) are written where they are reported; every
//! code is listed in `docs/errors.md`.

// ------------------------------------------------ command line and files (E08xx)

/// A file cannot be read (a script, a spec, a transcript, a file to `:load`).
pub const CANNOT_READ: &str = "E0801";
/// A file or directory cannot be written.
pub const CANNOT_WRITE: &str = "E0802";
/// A command-line value out of its range (`--timeout`, `--publish`).
pub const BAD_ARGUMENT: &str = "E0803";
/// `reach run FILE NAME` names no experiment of the script.
pub const UNKNOWN_EXPERIMENT: &str = "E0804";
/// `reach run` of a script that defines no experiment.
pub const NO_EXPERIMENT: &str = "E0805";
/// A `.ron` file that is not a reach spec.
pub const NOT_A_SPEC: &str = "E0806";
/// A `spec.ron` of another spec version than this reach reads.
pub const OTHER_SPEC_VERSION: &str = "E0820";
/// `reach help NAME` of no component.
pub const UNKNOWN_COMPONENT: &str = "E0807";
/// zenoh: a bad configuration, or the session cannot start.
pub const LIVE: &str = "E0808";
/// The terminal is needed and missing, or fails (the dashboard, the line editor).
pub const TERMINAL: &str = "E0809";

/// `reach watch --web`: the address to serve on is in use or cannot be taken.
pub const WEB_ADDRESS: &str = "E0814";
/// `reach watch --web` on an address other machines reach, without `--web-public`.
pub const WEB_NOT_LOOPBACK: &str = "E0815";
/// Warning: `reach watch --web --web-public` serves the runs to whoever reaches the address.
pub const WEB_PUBLIC: &str = "W0812";

// ------------------------------------------------ pictures (E08xx, from E0810)

/// `reach render` / `:render` of a name that is no maze, road, arena or env.
pub const UNKNOWN_ITEM: &str = "E0810";
/// The item exists but has no picture of the kind asked for.
pub const NOTHING_TO_DRAW: &str = "E0811";
/// An output file that is neither `.png` nor `.svg`.
pub const PICTURE_FORMAT: &str = "E0812";
/// Drawing or writing a picture failed.
pub const DRAWING: &str = "E0813";
/// Warning: part of an item cannot be shown as text (a point off the tiles, a diagonal wall).
pub const NOT_SHOWN: &str = "W0811";

// ------------------------------------------------ the runtime (E10xx)

/// A spec the runtime cannot build (a hand-edited `spec.ron`).
pub const BUILD: &str = "E1001";
/// The run cannot start or write its results.
pub const RUN: &str = "E1002";
/// A job failed: a NaN loss, a non-finite reward, a component that does not fit.
pub const JOB: &str = "E1003";
/// A `skill_graph` job without a novelty module (a hand-edited `spec.ron`).
pub const SKILL_NO_NOVELTY: &str = "E1040";
/// A job was cancelled before its budget.
pub const CANCELLED: &str = "E1004";
/// The plots of a run could not be drawn (the CSV files were written).
pub const PLOTS: &str = "E1005";
/// A write of the results during the run failed (the last one succeeded).
pub const INTERMEDIATE_WRITE: &str = "E1006";
/// The output directory is held by another run (its lock names the holder).
pub const OUTPUT_LOCKED: &str = "E1007";
/// Warning: `reach run` got SIGINT or SIGTERM; its jobs stop at their next step.
pub const INTERRUPTED: &str = "W1001";
/// A job's buffers (replay, minibatch) could not be allocated: only that job fails.
pub const OUT_OF_MEMORY: &str = "E1008";
/// A job took no env step for the stall limit: stopped, saying where, its results kept.
pub const STALLED: &str = "E1009";
/// `--resume` or `reach merge` over results of another spec (both hashes named).
pub const OTHER_RUN: &str = "E1010";
/// `reach merge`: jobs of the run with no job file in any directory given.
pub const MISSING_JOBS: &str = "E1011";
/// `reach run --slurm`: a Slurm command (`sbatch`, `squeue`) is not installed.
pub const SLURM_MISSING: &str = "E1012";
/// `reach run --slurm`: a Slurm command failed (its stderr shown) or said something unreadable.
pub const SLURM_FAILED: &str = "E1013";
/// `reach run --slurm --wait`: tasks of the array failed (each with its state and log).
pub const SLURM_TASKS_FAILED: &str = "E1014";
/// An `evaluate … in ENV` whose env's observations, goals or actions differ
/// from the training env's (a hand-edited spec the checker did not see).
pub const EVAL_SHAPE: &str = "E1020";
/// Warning: a job's estimated memory is above `--memory-limit`.
pub const MEMORY_ESTIMATE: &str = "W1002";
/// Warning: a job's estimated work is very large (hours of compute, a huge evaluation).
pub const TIME_ESTIMATE: &str = "W1003";
/// Warning: a job froze its policy (`freeze:`, or for its planner) after
/// pretraining that made no update: it acts as initialised.
pub const FROZEN_UNTRAINED: &str = "W1004";
/// Warning: a planner's graph holds no finite edge after a quarter of its
/// planning steps: it cannot plan, and the agent acts as its bare policy.
pub const GRAPH_NOT_GROWING: &str = "W1005";

// ------------------------------------------------ checkpoints (E11xx)

/// A checkpoint cannot be loaded: missing, not a checkpoint, or of other shapes.
pub const CHECKPOINT_LOAD: &str = "E1101";
/// A checkpoint cannot be saved.
pub const CHECKPOINT_SAVE: &str = "E1102";
/// A checkpoint holds a NaN or infinite weight (the tensor is named).
pub const CHECKPOINT_NON_FINITE: &str = "E1103";
/// A checkpoint's tensor data does not match the checksum in its header.
pub const CHECKPOINT_CHECKSUM: &str = "E1104";

// ------------------------------------------------ REPL commands (E12xx)

/// An unknown `:command`, or `:help` of an unknown topic.
pub const UNKNOWN_COMMAND: &str = "E1201";
/// A command's arguments do not parse (usage, a step count, a tile, an action).
pub const USAGE: &str = "E1202";
/// A command names no item, agent or env of the session.
pub const UNKNOWN_NAME: &str = "E1203";
/// A command needs state the session lacks: a live env, a trained agent, a loaded file.
pub const NOT_READY: &str = "E1204";
/// A command given a thing of the wrong kind (a let, an agent without a planner).
pub const WRONG_KIND: &str = "E1205";

// ------------------------------------------------ embedding (E13xx): the Python package

/// `reach.make` / `reach.make_vec`: the script has no env, or no rewards
/// block, of the name given.
pub const UNKNOWN_EMBEDDED: &str = "E1301";

/// A bug in reach (a panic caught in a job): please report it.
pub const INTERNAL: &str = "E0999";
