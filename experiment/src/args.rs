//! What a run is asked to do: the flags of `naodrl run` (and the plan part `naodrl slurm`
//! shares), as clap arguments so that the command line and the library take the same type.

use std::path::PathBuf;

use clap::ValueEnum;

/// How the runner reaches the models.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
pub enum Via {
    /// The same Rust models in-process, through the same FMI glue minus the C ABI.
    #[default]
    Native,
    /// The packed FMUs, loaded with the fmi2 importer.
    Fmu,
}

/// The plan flags `run` and `slurm` share: a slurm job array runs the plan `run` would.
#[derive(Debug, Clone, clap::Args)]
pub struct PlanArgs {
    /// Schemes to run (default: all of the scenario).
    #[arg(long, value_delimiter = ',')]
    pub schemes: Vec<String>,
    /// Runs per scheme (default: the scenario's).
    #[arg(long)]
    pub runs: Option<usize>,
    /// Episodes per run (default: the scenario's).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Base seed (default: the scenario's).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Native models or the packed FMUs.
    #[arg(long, value_enum, default_value_t = Via::Native)]
    pub via: Via,
}

/// Arguments of `naodrl run`.
#[derive(Debug, Clone, clap::Args)]
pub struct RunArgs {
    /// Scenario file.
    pub scenario: PathBuf,
    /// The plan: which schemes, runs, episodes, seed, and how the models are reached.
    #[command(flatten)]
    pub plan: PlanArgs,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Resume a stopped run from its checkpoints in DIR.
    #[arg(long)]
    pub resume: bool,
    /// Publish per-step telemetry and episode summaries on zenoh.
    #[arg(long)]
    pub telemetry: bool,
    /// Publish every Nth step's telemetry.
    #[arg(long, default_value_t = 10)]
    pub telemetry_decimation: u32,
    /// Zenoh JSON5 config (default: peer on loopback).
    #[arg(long)]
    pub zenoh_config: Option<PathBuf>,
    /// Episodes between checkpoints.
    #[arg(long, default_value_t = 100)]
    pub checkpoint_every: usize,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Run only shard K of N (K from 0 to N-1): every Nth job of the plan, starting at the
    /// Kth, into a shard directory for `naodrl merge`.
    #[arg(long, value_name = "K/N")]
    pub shard: Option<crate::sweep::Shard>,
}
