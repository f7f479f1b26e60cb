//! The experiment runner: every (scheme, run) of a scenario as a job on a pool of threads, each
//! a closed loop of the controller against the plant (natively or through the packed FMUs),
//! checkpointed as it goes, then the reports of [`crate::report`].
//!
//! Files under the output directory:
//! - `runs/<scheme>/run-<k>.csv`: a finished job's episodes (written atomically; `--resume`
//!   skips jobs that have one);
//! - `checkpoints/<scheme>-run-<k>.ckpt`: an unfinished job's last checkpoint;
//! - `policies/<scheme>-run-<k>.policy`: the learned policy of each run;
//! - `plan.json`: the [`PlanFingerprint`] (scenario, schemes, seed, episodes, binary);
//!   `--resume` refuses a directory whose fingerprint differs from the plan's, and says what
//!   differs;
//! - `episodes.csv`, `curves.csv`, `summary.json`, `summary.md`, `learning-curves.png`.
//!
//! [`run`] is three steps: [`prepare`] the directory, [`execute`] the jobs, and
//! [`ReportSpec::write`] the reports. A shard ([`crate::sweep`]) takes the first two for its
//! share of the jobs, and `naodrl merge` the third, so both write what `run` writes.
//!
//! Seeds: run k of every scheme sees the same plant seed (common random numbers make the
//! comparison between schemes sharper); the controller's seed depends on the run only.

mod checkpoint;
pub mod job;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;
use std::time::Instant;

use anyhow::Context;
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::args::{RunArgs, Via};
use serde::{Deserialize, Serialize};

use crate::report::{self, EpisodeRecord, EpisodeWriter, MetricSpec, PaperFigures, Summary};
use crate::scenario::{Scenario, SchemeSpec};

pub use checkpoint::{PlanFingerprint, PLAN_FILE};
pub use job::{run_job, Job, JobOutcome};

/// Everything a run of a scenario needs, after the command line has been applied.
pub struct Plan {
    /// The scenario.
    pub scenario: Scenario,
    /// Indices of the schemes to run, in scenario order.
    pub schemes: Vec<usize>,
    /// Runs per scheme.
    pub runs: usize,
    /// Episodes per run.
    pub episodes: usize,
    /// Base seed.
    pub seed: u64,
    /// Native or FMU.
    pub via: Via,
    /// Worker threads.
    pub jobs: usize,
    /// Output directory.
    pub out: PathBuf,
    /// Continue from what the output directory holds.
    pub resume: bool,
    /// Episodes between checkpoints (0: none).
    pub checkpoint_every: usize,
    /// Zenoh telemetry, when on.
    pub telemetry: Option<job::Telemetry>,
    /// Progress bars on stderr.
    pub progress: bool,
}

/// `naodrl run`.
pub fn run_command(args: &RunArgs) -> anyhow::Result<Summary> {
    let plan = plan(args, Scenario::load(&args.scenario)?, &args.out)?;
    let summary = run(&plan)?;
    eprintln!(
        "{}",
        report::summary_markdown(&summary, &paper_figures(&plan))
    );
    Ok(summary)
}

/// The plan of `scenario` under the command line `args`, written to `out`.
pub fn plan(args: &RunArgs, scenario: Scenario, out: &Path) -> anyhow::Result<Plan> {
    let selected: Vec<usize> = {
        let chosen = scenario.select(&args.plan.schemes)?;
        scenario
            .schemes
            .iter()
            .enumerate()
            .filter(|(_, s)| chosen.iter().any(|c| c.name == s.name))
            .map(|(i, _)| i)
            .collect()
    };
    let telemetry = if args.telemetry {
        Some(job::Telemetry::open(
            args.zenoh_config.as_deref(),
            args.telemetry_decimation,
        )?)
    } else {
        None
    };
    Ok(Plan {
        runs: args.plan.runs.unwrap_or(scenario.runs),
        episodes: args.plan.episodes.unwrap_or(scenario.episodes),
        seed: args.plan.seed.unwrap_or(scenario.seed),
        scenario,
        schemes: selected,
        via: args.plan.via,
        jobs: args.jobs.unwrap_or_else(default_jobs),
        out: out.to_path_buf(),
        resume: args.resume,
        checkpoint_every: args.checkpoint_every,
        telemetry,
        progress: !args.quiet,
    })
}

/// All cores.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// The paper's figures of the plan's schemes, by name.
pub fn paper_figures(plan: &Plan) -> BTreeMap<String, PaperFigures> {
    plan.schemes
        .iter()
        .map(|&i| {
            let s = &plan.scenario.schemes[i];
            (s.name.clone(), s.paper)
        })
        .collect()
}

/// The finished episodes file of a job.
pub fn run_file(out: &Path, scheme: &str, run: usize) -> PathBuf {
    out.join("runs").join(scheme).join(format!("run-{run}.csv"))
}

/// The fingerprint of a plan: what `plan.json` holds.
pub fn fingerprint(plan: &Plan) -> anyhow::Result<PlanFingerprint> {
    PlanFingerprint::of(
        &plan.scenario,
        plan.schemes
            .iter()
            .map(|&i| plan.scenario.schemes[i].name.clone())
            .collect(),
        plan.seed,
        plan.episodes,
    )
}

/// Every job of a plan, in report order: scheme by scheme, run by run.
pub fn all_jobs(plan: &Plan) -> Vec<Job> {
    plan.schemes
        .iter()
        .flat_map(|&i| (0..plan.runs).map(move |run| Job { scheme: i, run }))
        .collect()
}

/// Runs a plan and writes its reports.
pub fn run(plan: &Plan) -> anyhow::Result<Summary> {
    let fmu_dir = prepare(plan)?;
    let jobs = all_jobs(plan);
    let outcomes = execute(plan, fmu_dir.as_deref(), &jobs)?;
    let mut wall: BTreeMap<String, f64> = BTreeMap::new();
    let mut records: Vec<EpisodeRecord> = Vec::new();
    for (job, outcome) in jobs.iter().zip(outcomes) {
        let scheme = &plan.scenario.schemes[job.scheme];
        *wall.entry(scheme.name.clone()).or_default() += outcome.wall_s;
        records.extend(outcome.records);
    }
    ReportSpec::of(plan).write(&plan.out, &records, &wall)
}

/// Readies the output directory of a plan: checks it may be resumed (with `--resume`),
/// writes `plan.json`, creates `policies/` and packs the FMUs of an FMU run. Returns where
/// the FMUs are.
pub fn prepare(plan: &Plan) -> anyhow::Result<Option<PathBuf>> {
    let fingerprint = fingerprint(plan)?;
    if plan.resume {
        fingerprint.check_resume(&plan.out)?;
    }
    fingerprint.write(&plan.out)?;
    let policies = plan.out.join("policies");
    std::fs::create_dir_all(&policies)
        .with_context(|| format!("creating {}", policies.display()))?;
    match plan.via {
        Via::Fmu => {
            let dir = plan.out.join("fmus");
            crate::pack::pack_stored(&dir)?;
            Ok(Some(dir))
        }
        Via::Native => Ok(None),
    }
}

/// Runs `jobs` of a [`prepare`]d plan on the plan's worker threads (reusing finished ones on
/// `--resume`) and returns their outcomes in the order of `jobs`. Each finished job leaves
/// its run file and its policy in the output directory.
pub fn execute(
    plan: &Plan,
    fmu_dir: Option<&Path>,
    jobs: &[Job],
) -> anyhow::Result<Vec<JobOutcome>> {
    let bars = Bars::new(plan, jobs);
    let next = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<anyhow::Result<JobOutcome>>>> =
        Mutex::new((0..jobs.len()).map(|_| None).collect());
    let ctx = job::Context { plan, fmu_dir };
    std::thread::scope(|scope| {
        for _ in 0..plan.jobs.clamp(1, jobs.len().max(1)) {
            scope.spawn(|| {
                let mut fmus = None;
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(job) = jobs.get(k) else { break };
                    let bar = &bars.per_scheme[&job.scheme];
                    let outcome = run_or_reuse(&ctx, job, &mut fmus, bar);
                    results.lock().expect("no worker panics holding it")[k] = Some(outcome);
                }
            });
        }
    });
    bars.finish();
    jobs.iter()
        .zip(results.into_inner().expect("workers joined"))
        .map(|(job, outcome)| {
            outcome.expect("every job ran").with_context(|| {
                format!(
                    "scheme {} run {}",
                    plan.scenario.schemes[job.scheme].name, job.run
                )
            })
        })
        .collect()
}

/// What the reports of a run need besides its records: kept in a shard's manifest, so that
/// `naodrl merge` writes the reports without the scenario file. Its numbers (a threshold,
/// the paper's figures) are short decimals, which JSON gives back bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportSpec {
    /// The scenario's name.
    pub scenario: String,
    /// Its performance index.
    pub metric: MetricSpec,
    /// Episodes per run.
    pub episodes: usize,
    /// The paper's figures, by scheme.
    pub paper: BTreeMap<String, PaperFigures>,
    /// The schemes, in report order.
    pub schemes: Vec<String>,
}

impl ReportSpec {
    /// The report inputs of a plan.
    pub fn of(plan: &Plan) -> ReportSpec {
        ReportSpec {
            scenario: plan.scenario.name.clone(),
            metric: plan.scenario.metric.clone(),
            episodes: plan.episodes,
            paper: paper_figures(plan),
            schemes: plan
                .schemes
                .iter()
                .map(|&i| plan.scenario.schemes[i].name.clone())
                .collect(),
        }
    }

    /// Writes `episodes.csv` and the reports of [`report::write_reports`] into `dir`, from
    /// every job's records in report order and the wall time per scheme (s).
    pub fn write(
        &self,
        dir: &Path,
        records: &[EpisodeRecord],
        wall: &BTreeMap<String, f64>,
    ) -> anyhow::Result<Summary> {
        let mut writer = EpisodeWriter::create(&dir.join(report::EPISODES_CSV))?;
        writer.write_all(records)?;
        report::write_reports(
            dir,
            &self.scenario,
            &self.metric,
            self.episodes,
            records,
            wall,
            &self.paper,
            &self.schemes,
        )
    }
}

/// A finished job's records from disk (on `--resume`), or the job run now.
fn run_or_reuse(
    ctx: &job::Context,
    job: &Job,
    fmus: &mut Option<job::LoadedFmus>,
    bar: &ProgressBar,
) -> anyhow::Result<JobOutcome> {
    let scheme: &SchemeSpec = &ctx.plan.scenario.schemes[job.scheme];
    let file = run_file(&ctx.plan.out, &scheme.name, job.run);
    if ctx.plan.resume && file.exists() {
        let records = report::read_episodes(&file)?;
        if records.len() == ctx.plan.episodes {
            bar.inc(records.len() as u64);
            return Ok(JobOutcome {
                records,
                wall_s: 0.0,
                reused: true,
            });
        }
    }
    let started = Instant::now();
    let mut outcome = run_job(ctx, job, fmus, &|n| bar.inc(n))?;
    outcome.wall_s = started.elapsed().as_secs_f64();
    write_atomically(&file, |w| {
        let mut writer = EpisodeWriter::new(w, true)?;
        writer.write_all(&outcome.records)?;
        Ok(())
    })?;
    Ok(outcome)
}

/// Writes `path` through a temporary file and a rename, so a kill leaves the old file or the
/// new one, never half of one.
pub fn write_atomically(
    path: &Path,
    write: impl FnOnce(&mut std::fs::File) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    let dir = path.parent().unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let tmp = path.with_extension("tmp");
    let mut file =
        std::fs::File::create(&tmp).with_context(|| format!("creating {}", tmp.display()))?;
    write(&mut file)?;
    file.sync_all()?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming to {}", path.display()))?;
    Ok(())
}

/// One progress bar per scheme, with an ETA.
struct Bars {
    multi: MultiProgress,
    per_scheme: BTreeMap<usize, ProgressBar>,
}

impl Bars {
    fn new(plan: &Plan, jobs: &[Job]) -> Bars {
        let target = if plan.progress {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let multi = MultiProgress::with_draw_target(target);
        let style = ProgressStyle::with_template(
            "{prefix:>14} [{bar:30}] {pos}/{len} episodes {per_sec} eta {eta}",
        )
        .expect("a valid template")
        .progress_chars("=> ");
        let per_scheme = plan
            .schemes
            .iter()
            .map(|&i| {
                let runs = jobs.iter().filter(|j| j.scheme == i).count();
                let bar = multi.add(ProgressBar::new((runs * plan.episodes) as u64));
                bar.set_style(style.clone());
                bar.set_prefix(plan.scenario.schemes[i].name.clone());
                (i, bar)
            })
            .collect();
        Bars { multi, per_scheme }
    }

    fn finish(&self) {
        for bar in self.per_scheme.values() {
            bar.finish();
        }
        let _ = self.multi.clear();
    }
}
