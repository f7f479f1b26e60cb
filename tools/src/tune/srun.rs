//! A climb step's candidates on a Slurm allocation: inside `salloc` or `sbatch`, each
//! candidate of a batch becomes one `srun` job step whose tasks run the candidate's shards
//! (`naodrl run CANDIDATE --shard $SLURM_PROCID/S`), all steps at once; then each candidate's
//! shards are merged ([`experiment::sweep::merge()`]) and its summary scored as a local evaluation
//! is. The records are the same as a local run's, so the scores, the climb and the tuned file
//! are too.
//!
//! The allocation's tasks (`SLURM_NTASKS`) are shared out among the candidates of a batch,
//! each step with `--exact` so that steps run side by side, each task with
//! `SLURM_CPUS_PER_TASK` cores. The candidates and their shards are written beside `--out`
//! (which every node of a cluster sees, where a node's /tmp is its own) and removed at the
//! end.

use std::path::{Path, PathBuf};
use std::process::Command;

use anyhow::{bail, Context};

use crate::cli::LauncherChoice;
use experiment::report::Summary;
use experiment::sweep;

/// The task script of a step: its arguments are the binary, the candidate, the scheme, runs,
/// episodes, seed, cores per task, shards and the shard root.
const TASK: &str = "exec \"$0\" run \"$1\" --schemes \"$2\" --runs \"$3\" --episodes \"$4\" \
    --seed \"$5\" --jobs \"$6\" --quiet --checkpoint-every 0 --shard \"$SLURM_PROCID/$7\" \
    --out \"$8/$SLURM_PROCID\"";

/// Where the candidates are evaluated.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Launcher {
    /// In this process.
    Local,
    /// Through srun, on this allocation.
    Srun(Allocation),
}

/// The Slurm allocation a tune runs in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Allocation {
    /// Its id.
    pub job_id: String,
    /// Tasks it may run at once (`SLURM_NTASKS`, 1 when unset).
    pub tasks: usize,
    /// Cores per task (`SLURM_CPUS_PER_TASK`, 1 when unset).
    pub cpus_per_task: usize,
}

/// One batch of candidates.
pub struct Batch<'a> {
    /// Where their files go (seen by every node).
    pub dir: &'a Path,
    /// The number of the first candidate (evaluations count from 1).
    pub first: usize,
    /// Each candidate's scenario file text.
    pub scenarios: &'a [String],
    /// The tuned scheme.
    pub scheme: &'a str,
    /// Runs per candidate.
    pub runs: usize,
    /// Episodes per run.
    pub episodes: usize,
    /// The base seed.
    pub seed: u64,
}

impl Allocation {
    /// The allocation of the environment `var` describes, if there is one.
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Option<Allocation> {
        let count = |name: &str| {
            var(name)
                .and_then(|v| v.trim().parse::<usize>().ok())
                .filter(|&n| n > 0)
                .unwrap_or(1)
        };
        let job_id = var("SLURM_JOB_ID").filter(|v| !v.is_empty())?;
        Some(Allocation {
            job_id,
            tasks: count("SLURM_NTASKS"),
            cpus_per_task: count("SLURM_CPUS_PER_TASK"),
        })
    }

    /// Shards per candidate when `candidates` share the tasks: at least 1, at most the runs.
    pub fn shards_per_candidate(&self, candidates: usize, runs: usize) -> usize {
        (self.tasks / candidates.max(1)).clamp(1, runs.max(1))
    }

    /// Evaluates a batch: one srun step per candidate, all at once, then the merges.
    pub fn evaluate(&self, batch: &Batch) -> anyhow::Result<Vec<Summary>> {
        let bin = std::env::current_exe().context("the naodrl executable")?;
        let shards = self.shards_per_candidate(batch.scenarios.len(), batch.runs);
        let mut steps = Vec::new();
        for (k, text) in batch.scenarios.iter().enumerate() {
            let n = batch.first + k;
            let file = batch.dir.join(format!("eval-{n}.toml"));
            let root = batch.dir.join(format!("eval-{n}"));
            let started = std::fs::write(&file, text)
                .with_context(|| format!("writing {}", file.display()))
                .and_then(|()| {
                    Command::new("srun")
                        .args(self.srun_args(shards, n))
                        .args(["sh", "-c", TASK])
                        .arg(&bin)
                        .arg(&file)
                        .arg(batch.scheme)
                        .args([batch.runs, batch.episodes].map(|x| x.to_string()))
                        .arg(batch.seed.to_string())
                        .args([self.cpus_per_task, shards].map(|x| x.to_string()))
                        .arg(&root)
                        .spawn()
                        .context("starting srun (is Slurm's srun on PATH?)")
                });
            match started {
                Ok(child) => steps.push((n, child, root)),
                Err(e) => {
                    // The steps already started must not outlive the tune.
                    for (_, child, _) in &mut steps {
                        let _ = child.kill();
                        let _ = child.wait();
                    }
                    return Err(e);
                }
            }
        }
        // Every step is waited for, failed or not, so none is left running.
        let mut failed = Vec::new();
        for (n, child, _) in &mut steps {
            match child.wait() {
                Ok(status) if status.success() => {}
                Ok(status) => failed.push(format!("candidate {n}: srun {status}")),
                Err(e) => failed.push(format!("candidate {n}: waiting for srun: {e}")),
            }
        }
        if !failed.is_empty() {
            bail!(
                "evaluations on allocation {} failed: {}",
                self.job_id,
                failed.join("; ")
            );
        }
        steps
            .into_iter()
            .map(|(n, _, root)| {
                let dirs: Vec<PathBuf> = (0..shards).map(|k| root.join(k.to_string())).collect();
                let mut merged = sweep::merge(&dirs, &root.join("merged"))
                    .with_context(|| format!("merging candidate {n}"))?;
                let _ = std::fs::remove_dir_all(&root);
                merged.summaries.pop().context("a merge reports its run")
            })
            .collect()
    }

    /// The options of candidate `n`'s step.
    fn srun_args(&self, shards: usize, n: usize) -> Vec<String> {
        vec![
            format!("--ntasks={shards}"),
            format!("--cpus-per-task={}", self.cpus_per_task),
            "--exact".into(),
            "--kill-on-bad-exit=1".into(),
            format!("--job-name=naodrl-tune-{n}"),
        ]
    }
}

impl Launcher {
    /// The launcher `choice` asks for, in the environment this process runs in.
    pub fn choose(choice: LauncherChoice) -> anyhow::Result<Launcher> {
        let allocation = Allocation::from_env(|v| std::env::var(v).ok());
        Ok(match (choice, allocation) {
            (LauncherChoice::Local, _) | (LauncherChoice::Auto, None) => Launcher::Local,
            (LauncherChoice::Srun | LauncherChoice::Auto, Some(a)) => {
                eprintln!(
                    "tune: candidates as srun steps on Slurm job {} ({} tasks of {} cores)",
                    a.job_id, a.tasks, a.cpus_per_task
                );
                Launcher::Srun(a)
            }
            (LauncherChoice::Srun, None) => bail!(
                "--launcher srun needs a Slurm allocation (run it under salloc or sbatch): \
                 SLURM_JOB_ID is not set"
            ),
        })
    }

    /// A scratch directory for the evaluations: the system's for a local tune; beside
    /// `out` for srun, where the allocation's nodes see it.
    pub fn scratch(&self, out: &Path) -> anyhow::Result<tempfile::TempDir> {
        match self {
            Launcher::Local => tempfile::tempdir(),
            Launcher::Srun(_) => {
                let dir = match out.parent() {
                    Some(d) if !d.as_os_str().is_empty() => d,
                    _ => Path::new("."),
                };
                std::fs::create_dir_all(dir)
                    .with_context(|| format!("creating {}", dir.display()))?;
                tempfile::Builder::new()
                    .prefix(".naodrl-tune-")
                    .tempdir_in(dir)
            }
        }
        .context("creating a scratch directory for the evaluations")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_allocation_comes_from_slurm_s_variables() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(Allocation::from_env(env(&[("SLURM_NTASKS", "4")])), None);
        let a = Allocation::from_env(env(&[
            ("SLURM_JOB_ID", "17"),
            ("SLURM_NTASKS", "8"),
            ("SLURM_CPUS_PER_TASK", "2"),
        ]))
        .unwrap();
        assert_eq!((a.job_id.as_str(), a.tasks, a.cpus_per_task), ("17", 8, 2));
        let one = Allocation::from_env(env(&[("SLURM_JOB_ID", "3")])).unwrap();
        assert_eq!((one.tasks, one.cpus_per_task), (1, 1));
        // Two neighbours share 8 tasks: 4 shards each, never more than the runs.
        assert_eq!(a.shards_per_candidate(2, 4), 4);
        assert_eq!(a.shards_per_candidate(2, 3), 3);
        assert_eq!(a.shards_per_candidate(1, 25), 8);
        assert_eq!(one.shards_per_candidate(2, 4), 1);
        let args = a.srun_args(4, 5);
        assert!(args.contains(&"--ntasks=4".to_string()) && args.contains(&"--exact".into()));
    }
}
