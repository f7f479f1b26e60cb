//! Sweeps across machines: a run cut into shards that any scheduler can run apart, and the
//! merge that puts them back together, byte for byte the files of the one-process run.
//!
//! A plan's jobs are its (scheme, run) pairs in report order, or (variant, scheme, run) for
//! an ablation file. Shard `K/N` (K from 0, as `SLURM_ARRAY_TASK_ID` and
//! `JOB_COMPLETION_INDEX` count) holds the jobs whose index i has `i % N == K`: round robin,
//! so that cheap and costly schemes spread over the shards. `naodrl run --shard K/N --out DIR`
//! runs those jobs into DIR with the usual layout of a run directory (`plan.json`, `runs/`,
//! `policies/`, `checkpoints/`; per variant `<k>-<slug>/` for an ablation) and writes
//! [`SHARD_FILE`], the [`ShardManifest`]: the [`SweepPlan`] (every part's plan fingerprint
//! and what its reports need) and the jobs it holds, with their wall times once done. No
//! reports are written into a shard: [`merge()`] writes them.
//!
//! - [`Shard`]: `K/N`, parsed and checked against the number of jobs.
//! - [`run_shard`]: `naodrl run --shard`; `--resume` continues it like any run.
//! - [`merge()`]: `naodrl merge DIR... --out DIR`.
//! - [`SweepError`]: what is refused, and why.

mod manifest;
pub mod merge;

use std::path::Path;
use std::str::FromStr;

use anyhow::Context as _;

use crate::ablation;
use crate::args::RunArgs;
use crate::runner::{self, Job, Plan, ReportSpec};
use crate::scenario::Scenario;

pub use manifest::{AblationPlan, PartPlan, ShardJob, ShardManifest, SweepPlan, SHARD_FILE};
pub use merge::{merge, merge_command, Merged};

/// What a sweep refuses: a bad `--shard`, shards that do not make one run, a corrupt shard.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SweepError {
    /// `--shard` is not `K/N` with 0 <= K < N.
    #[error("--shard {given:?}: {why} (write K/N with K from 0 to N-1, e.g. 0/4 ... 3/4)")]
    BadShard {
        /// What was given.
        given: String,
        /// What is wrong with it.
        why: String,
    },
    /// More shards than jobs: some shard would hold nothing.
    #[error("--shard {index}/{count}: the plan has only {jobs} jobs, so N may be 1 to {jobs}")]
    TooManyShards {
        /// K.
        index: usize,
        /// N.
        count: usize,
        /// Jobs of the plan.
        jobs: usize,
    },
    /// A directory given to merge is not a shard (or its manifest does not read).
    #[error("{dir} is not a readable shard directory: {why}")]
    NotAShard {
        /// The directory.
        dir: String,
        /// Why.
        why: String,
    },
    /// `--resume` of a shard with another plan or another K/N than the directory's.
    #[error(
        "--resume refused: {dir} holds {what}; use a new --out, or drop --resume to start over"
    )]
    ResumeMismatch {
        /// The shard directory.
        dir: String,
        /// What it holds instead.
        what: String,
    },
    /// Two shards of different plans.
    #[error("{a} and {b} are shards of different plans:\n  {}", .differences.join("\n  "))]
    DifferentPlans {
        /// One shard.
        a: String,
        /// The other.
        b: String,
        /// What differs, one line each.
        differences: Vec<String>,
    },
    /// Jobs missing from the shards, or held by two of them.
    #[error("the shards do not hold every job exactly once; nothing was written:\n  {}", .problems.join("\n  "))]
    Coverage {
        /// One line per missing or doubled job.
        problems: Vec<String>,
    },
    /// A shard lists a job whose results are not (all) there.
    #[error("shard {dir}: {job}: {why}; rerun the shard with --resume")]
    Unfinished {
        /// The shard directory.
        dir: String,
        /// The job.
        job: String,
        /// What is missing.
        why: String,
    },
    /// The merge's output directory holds something else.
    #[error("--out {dir}: {why}; nothing was written")]
    BadOut {
        /// The output directory.
        dir: String,
        /// Why it is refused.
        why: String,
    },
}

/// Shard `index` of `count` (0-based index).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// K, from 0.
    pub index: usize,
    /// N, from 1.
    pub count: usize,
}

impl FromStr for Shard {
    type Err = SweepError;

    fn from_str(s: &str) -> Result<Shard, SweepError> {
        let bad = |why: &str| SweepError::BadShard {
            given: s.to_owned(),
            why: why.to_owned(),
        };
        let (k, n) = s.split_once('/').ok_or_else(|| bad("no '/'"))?;
        let index: usize = k.trim().parse().map_err(|_| bad("K is not a number"))?;
        let count: usize = n.trim().parse().map_err(|_| bad("N is not a number"))?;
        if count == 0 {
            return Err(bad("N must be at least 1"));
        }
        if index >= count {
            return Err(bad("K counts from 0, so it must be below N"));
        }
        Ok(Shard { index, count })
    }
}

impl std::fmt::Display for Shard {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Checks that a plan of `jobs` jobs can be cut into `count` shards.
    pub fn check(&self, jobs: usize) -> Result<(), SweepError> {
        if self.count > jobs {
            return Err(SweepError::TooManyShards {
                index: self.index,
                count: self.count,
                jobs,
            });
        }
        Ok(())
    }

    /// Whether the job at `index` (in [`Sweep::jobs`] order) belongs to this shard.
    pub fn holds(&self, index: usize) -> bool {
        index % self.count == self.index
    }
}

/// A job of a sweep: a part (the scenario, or one variant of an ablation) and a job of its
/// plan.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SweepJob {
    /// Index into [`Sweep::parts`].
    pub part: usize,
    /// The job within the part's plan.
    pub job: Job,
}

/// The plans of a `naodrl run` command line: one for a scenario, one per variant for an
/// ablation file, each with its output directory under `out`.
pub struct Sweep {
    /// What the shards must agree on.
    pub plan: SweepPlan,
    /// The runnable plans, in [`SweepPlan::parts`] order.
    pub parts: Vec<Plan>,
}

impl Sweep {
    /// The sweep of `args` (its `--out` replaced by `out`).
    pub fn of(args: &RunArgs, out: &Path) -> anyhow::Result<Sweep> {
        let mut parts = Vec::new();
        let mut plans = Vec::new();
        let mut ablation = None;
        if ablation::is_ablation(&args.scenario)? {
            let (args_for, variants) = ablation::variants(args)?;
            for v in variants {
                let plan = runner::plan(&args_for, v.scenario, &out.join(&v.dir))?;
                parts.push(PartPlan::of(&plan, v.dir, Some(v.name))?);
                plans.push(plan);
            }
            ablation = Some(AblationPlan {
                file: args.scenario.to_string_lossy().into_owned(),
                compare_with: args_for.plan.schemes.first().cloned(),
            });
        } else {
            let plan = runner::plan(args, Scenario::load(&args.scenario)?, out)?;
            parts.push(PartPlan::of(&plan, String::new(), None)?);
            plans.push(plan);
        }
        let runs = plans.first().map_or(0, |p| p.runs);
        Ok(Sweep {
            plan: SweepPlan {
                runs,
                ablation,
                parts,
            },
            parts: plans,
        })
    }

    /// Every job, in report order: part by part, scheme by scheme, run by run.
    pub fn jobs(&self) -> Vec<SweepJob> {
        self.parts
            .iter()
            .enumerate()
            .flat_map(|(part, plan)| {
                runner::all_jobs(plan)
                    .into_iter()
                    .map(move |job| SweepJob { part, job })
            })
            .collect()
    }
}

impl PartPlan {
    fn of(plan: &Plan, dir: String, variant: Option<String>) -> anyhow::Result<PartPlan> {
        Ok(PartPlan {
            dir,
            variant,
            fingerprint: runner::fingerprint(plan)?,
            report: ReportSpec::of(plan),
        })
    }
}

/// `naodrl run --shard K/N`: runs the shard's jobs into `args.out` and returns its manifest.
pub fn run_shard(args: &RunArgs, shard: Shard) -> anyhow::Result<ShardManifest> {
    let sweep = Sweep::of(args, &args.out)?;
    let jobs = sweep.jobs();
    shard.check(jobs.len())?;
    let previous = if args.resume {
        ShardManifest::check_resume(&args.out, &sweep.plan, shard)?
    } else {
        None
    };
    let mut manifest = ShardManifest {
        shard: shard.index,
        of: shard.count,
        plan: sweep.plan.clone(),
        jobs: jobs
            .iter()
            .enumerate()
            .filter(|(i, _)| shard.holds(*i))
            .map(|(_, j)| {
                let plan = &sweep.parts[j.part];
                let scheme = plan.scenario.schemes[j.job.scheme].name.clone();
                let wall_s = previous
                    .as_ref()
                    .and_then(|m| m.wall_of(j.part, &scheme, j.job.run));
                ShardJob {
                    part: j.part,
                    scheme,
                    run: j.job.run,
                    done: false,
                    wall_s: wall_s.unwrap_or(0.0),
                }
            })
            .collect(),
    };
    manifest.write(&args.out)?;
    for (p, plan) in sweep.parts.iter().enumerate() {
        let mine: Vec<Job> = jobs
            .iter()
            .enumerate()
            .filter(|(i, j)| shard.holds(*i) && j.part == p)
            .map(|(_, j)| j.job)
            .collect();
        if mine.is_empty() {
            continue;
        }
        if let Some(name) = &sweep.plan.parts[p].variant {
            eprintln!("== variant {p}: {name}");
        }
        let fmu_dir = runner::prepare(plan)?;
        let outcomes = runner::execute(plan, fmu_dir.as_deref(), &mine)?;
        for (job, outcome) in mine.iter().zip(outcomes) {
            let name = &plan.scenario.schemes[job.scheme].name;
            let entry = manifest
                .jobs
                .iter_mut()
                .find(|e| e.part == p && &e.scheme == name && e.run == job.run)
                .context("every job of the shard is in its manifest")?;
            entry.done = true;
            if !outcome.reused {
                entry.wall_s = outcome.wall_s;
            }
        }
        manifest.write(&args.out)?;
    }
    eprintln!(
        "shard {shard}: {} jobs in {}; `naodrl merge` puts the shards together",
        manifest.jobs.len(),
        args.out.display()
    );
    Ok(manifest)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_shard_is_k_of_n_from_zero() {
        let s: Shard = "2/7".parse().unwrap();
        assert_eq!((s.index, s.count), (2, 7));
        assert_eq!(s.to_string(), "2/7");
        for bad in ["7/7", "1/0", "3", "a/4", "-1/4", "1/"] {
            let e = bad.parse::<Shard>().unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("K/N"), "{bad}: {e}");
        }
        assert!(s.check(7).is_ok());
        let e = s.check(6).unwrap_err().to_string();
        assert!(e.contains("only 6 jobs"), "{e}");
    }

    #[test]
    fn the_shards_of_a_plan_hold_every_job_once() {
        for n in 1..=9 {
            let mut held = vec![0; 23];
            for k in 0..n {
                let s = Shard { index: k, count: n };
                for (i, h) in held.iter_mut().enumerate() {
                    *h += usize::from(s.holds(i));
                }
            }
            assert!(held.iter().all(|&h| h == 1), "{n}: {held:?}");
        }
    }
}
