//! The command line: flags only. Each subcommand hands its arguments to a library function.

use std::path::PathBuf;

use clap::{Parser, Subcommand, ValueEnum};

pub use experiment::args::{PlanArgs, RunArgs, Via};

/// naodrl: decentralized RL for a NAO's walk, as FMI 2.0 FMUs, with a co-simulation master,
/// an experiment runner and a zenoh robot bridge.
#[derive(Debug, Parser)]
#[command(name = "naodrl", version, about, propagate_version = true)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// [`Cli`]'s parser, in which every option that takes a number (or a `K/N`) also takes a value
/// that starts with `-`, so that a wrong number gets the command's own message:
/// `--step-size -0.1` says "need a positive step size", where clap alone reads `-0` as an
/// unknown flag. Options that take free text (paths, names) keep clap's reading, so that
/// `--out --runs 3` still says that `--out` lacks its value.
pub fn command() -> clap::Command {
    numbers_take_hyphens(<Cli as clap::CommandFactory>::command())
}

/// Parses the process's arguments with [`command`]; exits with clap's message on an error.
pub fn parse() -> Cli {
    try_parse_from(std::env::args_os()).unwrap_or_else(|e| e.exit())
}

/// Parses `args` (the program name first) with [`command`].
pub fn try_parse_from<I, T>(args: I) -> Result<Cli, clap::Error>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let matches = command().try_get_matches_from(args)?;
    <Cli as clap::FromArgMatches>::from_arg_matches(&matches)
}

fn numbers_take_hyphens(cmd: clap::Command) -> clap::Command {
    cmd.mut_args(|arg| {
        if !arg.is_positional() && takes_number(&arg) {
            arg.allow_hyphen_values(true)
        } else {
            arg
        }
    })
    .mut_subcommands(numbers_take_hyphens)
}

/// Whether an argument's values are numbers (or shards, `K/N`).
pub fn takes_number(arg: &clap::Arg) -> bool {
    use std::any::TypeId;
    let ty = arg.get_value_parser().type_id();
    [
        TypeId::of::<f64>(),
        TypeId::of::<f32>(),
        TypeId::of::<u8>(),
        TypeId::of::<u16>(),
        TypeId::of::<u32>(),
        TypeId::of::<u64>(),
        TypeId::of::<usize>(),
        TypeId::of::<i8>(),
        TypeId::of::<i16>(),
        TypeId::of::<i32>(),
        TypeId::of::<i64>(),
        TypeId::of::<isize>(),
        TypeId::of::<experiment::sweep::Shard>(),
    ]
    .iter()
    .any(|number| ty == *number)
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Write DIR/DrlController.fmu and DIR/NaoPlant.fmu.
    Pack {
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Simulate any FMI 2.0 co-simulation FMU alone; the CSV has time first, then the outputs.
    Simulate(SimulateArgs),
    /// Run a scenario: every scheme, every run, and the reports; on an ablation file, every
    /// variant of its base scenario and the ablation table.
    Run(RunArgs),
    /// Merge the shard directories of one run into the run directory the one-process run
    /// writes.
    Merge(MergeArgs),
    /// Write a Slurm job array for a scenario's shards, a dependent merge job and a script
    /// that submits both.
    Slurm(SlurmArgs),
    /// Hill-climb scheme parameters on our plant and write the best as a scenario file.
    Tune(TuneArgs),
    /// Run a source or a policy on the kicking plant from given start poses, one episode
    /// each, with the columns of the authors' reference trajectories.
    Rollout(crate::rollout::RolloutArgs),
    /// Re-render the reports and plots of a finished run directory.
    Plot {
        /// A directory written by `naodrl run`.
        dir: PathBuf,
    },
    /// Write the closed loop as an SSP file (both FMUs and their connections).
    ExportSsp {
        /// Scenario file.
        scenario: PathBuf,
        /// The scheme whose parameters the controller gets.
        #[arg(long)]
        scheme: Option<String>,
        /// Output .ssp file.
        #[arg(long)]
        out: PathBuf,
    },
    /// Measure per-step costs and memory: DRL vs CRL, plant, FMU vs native, bridge round trip.
    Bench {
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
        /// Steps measured per figure (after warm-up).
        #[arg(long, default_value_t = 20_000)]
        steps: usize,
        /// Skip the zenoh round-trip measurement.
        #[arg(long)]
        no_bridge: bool,
    },
    /// The robot bridge: robot state in, the controller's walk command out, with a watchdog.
    Robot(RobotArgs),
    /// A stand-in robot: the plant behind the robot's keys.
    RobotSim(RobotSimArgs),
    /// Record what is heard on naodrl/** to an LCM log file (the loopback endpoint can be
    /// moved with NAODRL_ZENOH_ENDPOINT).
    Record {
        /// Output LCM log file.
        #[arg(long)]
        out: PathBuf,
        /// Key expression to record.
        #[arg(long, default_value = "naodrl/**")]
        key: String,
        /// Stop after this many seconds (default: until interrupted).
        #[arg(long)]
        duration: Option<f64>,
        /// Zenoh JSON5 config (default: peer on loopback).
        #[arg(long)]
        zenoh_config: Option<PathBuf>,
    },
    /// Encode or decode one LCM message as JSON (for tests and debugging).
    Msg {
        /// encode (JSON on stdin, LCM bytes on stdout) or decode (the reverse).
        #[arg(value_parser = ["encode", "decode"])]
        direction: String,
        /// Message type: robot_state, walk_command, step_telemetry, episode_summary, controller_episode.
        kind: String,
    },
}

/// Arguments of `naodrl merge`.
#[derive(Debug, Clone, clap::Args)]
pub struct MergeArgs {
    /// The shard directories (`naodrl run --shard K/N --out DIR`), in any order.
    #[arg(required = true)]
    pub shards: Vec<PathBuf>,
    /// Output directory: new, empty, or an earlier merge of the same shards.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `naodrl slurm`.
#[derive(Debug, Clone, clap::Args)]
pub struct SlurmArgs {
    /// Scenario or ablation file (as the jobs will name it, from the current directory).
    pub scenario: PathBuf,
    /// Shards: array tasks 0 to N-1, one `naodrl run --shard K/N` each.
    #[arg(long)]
    pub shards: usize,
    /// Where the scripts go; the shards write DIR/shards/K, the merge DIR/merged.
    #[arg(long)]
    pub out: PathBuf,
    /// The plan: which schemes, runs, episodes, seed, and how the models are reached.
    #[command(flatten)]
    pub plan: PlanArgs,
    /// sbatch --partition.
    #[arg(long)]
    pub partition: Option<String>,
    /// sbatch --time of each task and of the merge.
    #[arg(long, default_value = "1:00:00")]
    pub time: String,
    /// sbatch --cpus-per-task: each shard runs that many jobs at once.
    #[arg(long, default_value_t = 1)]
    pub cpus_per_task: usize,
    /// sbatch --mem (per task), e.g. 2G.
    #[arg(long)]
    pub mem: Option<String>,
    /// sbatch --account.
    #[arg(long)]
    pub account: Option<String>,
    /// Run at most this many shards at once (--array=0-N%M).
    #[arg(long)]
    pub max_parallel: Option<usize>,
    /// Any other sbatch option, for both scripts (repeatable), e.g. --sbatch=--qos=short.
    #[arg(long = "sbatch", value_name = "OPTION", allow_hyphen_values = true)]
    pub sbatch: Vec<String>,
    /// The naodrl binary the jobs run (default: this one).
    #[arg(long)]
    pub naodrl: Option<PathBuf>,
}

/// Arguments of `naodrl robot`.
#[derive(Debug, clap::Args)]
pub struct RobotArgs {
    /// Robot id (the keys naodrl/robot/<id>/...).
    #[arg(long)]
    pub robot: String,
    /// Policy file to run (default: the kicking source alone).
    #[arg(long)]
    pub policy: Option<PathBuf>,
    /// Keep learning online with the task's reward.
    #[arg(long)]
    pub learn: bool,
    /// Judge the task's reward and episode ends here, from the state, by the plant's code
    /// (for a robot that reports none, such as the NAOqi agent): kicking.
    #[arg(long)]
    pub task_reward: Option<String>,
    /// Also publish each command as a CDR geometry_msgs/Twist on this key.
    #[arg(long)]
    pub ros2_twist: Option<String>,
    /// Watchdog: zero command after this many seconds without fresh state.
    #[arg(long, default_value_t = 0.8)]
    pub timeout: f64,
    /// Drop states the robot reports older than this (s, their age_us, measured on the
    /// robot's own clock; no clocks are compared).
    #[arg(long, default_value_t = 0.8)]
    pub max_state_age: f64,
    /// While the robot does not see the ball: turn in place at this rate to search (deg/s,
    /// clamped into the walk's limits) instead of standing still. Those steps are never
    /// learned from.
    #[arg(long)]
    pub search_turn: Option<f64>,
    /// Stop after this many seconds (default: until interrupted).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Zenoh JSON5 config (default: peer on loopback).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Write the bridge's counters as JSON here on exit.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Write the (learned) policy here on exit.
    #[arg(long)]
    pub save_policy: Option<PathBuf>,
    /// Seed of the controller's random draws (exploration while learning).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Publish every Nth step's telemetry on naodrl/run/<robot>/telemetry.
    #[arg(long, default_value_t = 10)]
    pub telemetry_decimation: u32,
    /// Loopback meeting endpoint instead of tcp/127.0.0.1:7447 (also NAODRL_ZENOH_ENDPOINT).
    #[arg(long)]
    pub endpoint: Option<String>,
}

/// Arguments of `naodrl robot-sim`.
#[derive(Debug, clap::Args)]
pub struct RobotSimArgs {
    /// Robot id.
    #[arg(long)]
    pub robot: String,
    /// Task: kicking or dribbling.
    #[arg(long, default_value = "kicking")]
    pub task: String,
    /// Step in real time (one control period per 0.2 s) instead of as fast as commands come.
    #[arg(long)]
    pub realtime: bool,
    /// Seed of the plant.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Stop after this many episodes.
    #[arg(long)]
    pub episodes: Option<u64>,
    /// Stop after this many seconds.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Stop by itself when no valid command came for this long (s).
    #[arg(long, default_value_t = 0.5)]
    pub timeout: f64,
    /// Injected loss probability on both directions.
    #[arg(long, default_value_t = 0.0)]
    pub loss: f64,
    /// Injected delay (s), plus uniform jitter up to --jitter.
    #[arg(long, default_value_t = 0.0)]
    pub delay: f64,
    /// Injected jitter (s).
    #[arg(long, default_value_t = 0.0)]
    pub jitter: f64,
    /// Injected duplication probability.
    #[arg(long, default_value_t = 0.0)]
    pub duplicate: f64,
    /// Injected reordering probability (a reordered message is held back 0.1 s).
    #[arg(long, default_value_t = 0.0)]
    pub reorder: f64,
    /// Injected clock skew: added to the wall-clock label (utime) of every state, s (e.g. 10
    /// or -10). Nothing on either side compares it with another clock.
    #[arg(long, default_value_t = 0.0)]
    pub clock_skew: f64,
    /// Zenoh JSON5 config (default: peer on loopback).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Write per-episode metrics and gate counters as JSON here on exit.
    #[arg(long)]
    pub stats: Option<PathBuf>,
    /// Loopback meeting endpoint instead of tcp/127.0.0.1:7447 (also NAODRL_ZENOH_ENDPOINT).
    #[arg(long)]
    pub endpoint: Option<String>,
}

/// Arguments of `naodrl simulate`.
#[derive(Debug, Clone, clap::Args)]
pub struct SimulateArgs {
    /// The FMU to simulate.
    pub fmu: PathBuf,
    /// Stop time in seconds.
    #[arg(long)]
    pub stop_time: f64,
    /// Communication step size in seconds.
    #[arg(long)]
    pub step_size: f64,
    /// Start time in seconds.
    #[arg(long, default_value_t = 0.0)]
    pub start_time: f64,
    /// Input CSV: a `time` column, then one column per input variable, held between rows.
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Parameter start values, NAME=VALUE (repeatable).
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// Output CSV.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `naodrl tune`.
#[derive(Debug, Clone, clap::Args)]
pub struct TuneArgs {
    /// Scenario file.
    pub scenario: PathBuf,
    /// The scheme to tune.
    #[arg(long)]
    pub scheme: String,
    /// Parameters to climb, one dimension per try.
    #[arg(long, value_delimiter = ',', default_value = "dec,neash_rho")]
    pub params: Vec<String>,
    /// Runs per evaluation.
    #[arg(long, default_value_t = 4)]
    pub runs: usize,
    /// Episodes per run (default: the scenario's).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Hill-climbing passes over all parameters.
    #[arg(long, default_value_t = 2)]
    pub passes: usize,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Base seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Where to write the tuned scenario.
    #[arg(long)]
    pub out: PathBuf,
    /// Where the candidates run: here, or as shards through srun on the Slurm allocation
    /// the tune runs in (auto: srun when SLURM_JOB_ID is set).
    #[arg(long, value_enum, default_value_t = LauncherChoice::Auto)]
    pub launcher: LauncherChoice,
}

/// `naodrl tune --launcher`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum LauncherChoice {
    /// srun inside a Slurm allocation (SLURM_JOB_ID set), else here.
    Auto,
    /// Here, on this machine's cores.
    Local,
    /// srun: each candidate's runs as shards on the allocation's tasks.
    Srun,
}
