//! `shard.json`: what a shard directory holds, so that a merge can check the shards against
//! each other and write the reports without the scenario file.

use std::io::Write as _;
use std::path::Path;

use anyhow::Context as _;
use serde::{Deserialize, Serialize};

use super::{Shard, SweepError};
use crate::runner::{self, PlanFingerprint, ReportSpec};

/// The manifest's file name in a shard directory.
pub const SHARD_FILE: &str = "shard.json";

/// An ablation's part of the plan: what `ablation.md` and `ablation.json` need.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AblationPlan {
    /// The ablation file as the command line named it (the title of `ablation.md`).
    pub file: String,
    /// The scheme the gains are against.
    pub compare_with: Option<String>,
}

/// One part of a sweep: the scenario, or one variant of an ablation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PartPlan {
    /// Its directory under the run directory (empty for a scenario, `<k>-<slug>` for a
    /// variant).
    pub dir: String,
    /// The variant's name.
    pub variant: Option<String>,
    /// Its `plan.json`.
    pub fingerprint: PlanFingerprint,
    /// What its reports need.
    pub report: ReportSpec,
}

/// What every shard of one run shares.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepPlan {
    /// Runs per scheme.
    pub runs: usize,
    /// Set for an ablation file.
    pub ablation: Option<AblationPlan>,
    /// The parts, in report order.
    pub parts: Vec<PartPlan>,
}

impl SweepPlan {
    /// What differs from `other`, one line per member; empty when they agree.
    pub fn differences(&self, other: &SweepPlan) -> Vec<String> {
        let mut d = Vec::new();
        if self.runs != other.runs {
            d.push(format!("runs: {} and {}", self.runs, other.runs));
        }
        if self.ablation != other.ablation {
            let file = |a: &Option<AblationPlan>| {
                a.as_ref()
                    .map_or("a scenario".to_owned(), |a| format!("ablation {}", a.file))
            };
            d.push(format!(
                "ablation: {} and {}",
                file(&self.ablation),
                file(&other.ablation)
            ));
        }
        if self.parts.len() != other.parts.len() {
            d.push(format!(
                "variants: {} and {}",
                self.parts.len(),
                other.parts.len()
            ));
        }
        for (a, b) in self.parts.iter().zip(&other.parts) {
            let at = if a.dir.is_empty() {
                String::new()
            } else {
                format!("{}: ", a.dir)
            };
            if a.dir != b.dir || a.variant != b.variant {
                d.push(format!("{at}variant {:?} and {:?}", a.variant, b.variant));
            }
            d.extend(
                b.fingerprint
                    .differences(&a.fingerprint)
                    .into_iter()
                    .map(|x| format!("{at}{}", x.replace(" there, ", " and ").replace(" now", ""))),
            );
            if a.report != b.report && a.fingerprint == b.fingerprint {
                d.push(format!("{at}report settings"));
            }
        }
        d
    }

    /// A job's name in messages.
    pub fn job_name(&self, part: usize, scheme: &str, run: usize) -> String {
        match self.parts.get(part).map(|p| p.dir.as_str()) {
            Some(dir) if !dir.is_empty() => format!("variant {dir} scheme {scheme} run {run}"),
            _ => format!("scheme {scheme} run {run}"),
        }
    }
}

/// One job a shard holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardJob {
    /// Index into [`SweepPlan::parts`].
    pub part: usize,
    /// Scheme name.
    pub scheme: String,
    /// Run index.
    pub run: usize,
    /// Whether its run file and policy are written.
    pub done: bool,
    /// Its wall time (s; 0 when it was reused on `--resume` with no earlier time).
    pub wall_s: f64,
}

/// `shard.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ShardManifest {
    /// K.
    pub shard: usize,
    /// N.
    pub of: usize,
    /// The plan it is a shard of.
    pub plan: SweepPlan,
    /// Its jobs, in report order.
    pub jobs: Vec<ShardJob>,
}

impl ShardManifest {
    /// Writes it to `dir/shard.json` (atomically).
    pub fn write(&self, dir: &Path) -> anyhow::Result<()> {
        let text = serde_json::to_string_pretty(self)? + "\n";
        runner::write_atomically(&dir.join(SHARD_FILE), |f| Ok(f.write_all(text.as_bytes())?))
    }

    /// Reads `dir/shard.json`.
    pub fn read(dir: &Path) -> Result<ShardManifest, SweepError> {
        let path = dir.join(SHARD_FILE);
        let not = |why: String| SweepError::NotAShard {
            dir: dir.display().to_string(),
            why,
        };
        let text = std::fs::read_to_string(&path)
            .map_err(|e| not(format!("reading {}: {e}", path.display())))?;
        serde_json::from_str(&text).map_err(|e| not(format!("{}: {e}", path.display())))
    }

    /// The wall time of a finished job, if this manifest holds it.
    pub fn wall_of(&self, part: usize, scheme: &str, run: usize) -> Option<f64> {
        self.jobs
            .iter()
            .find(|j| j.part == part && j.scheme == scheme && j.run == run && j.done)
            .map(|j| j.wall_s)
    }

    /// On `--resume` of shard `shard` of `plan` into `dir`: the manifest there, if any, must
    /// be of the same plan and shard. Returns it.
    pub fn check_resume(
        dir: &Path,
        plan: &SweepPlan,
        shard: Shard,
    ) -> anyhow::Result<Option<ShardManifest>> {
        if !dir.join(SHARD_FILE).exists() {
            return Ok(None);
        }
        let then = ShardManifest::read(dir).context("--resume")?;
        let mismatch = |what: String| SweepError::ResumeMismatch {
            dir: dir.display().to_string(),
            what,
        };
        let diff = then.plan.differences(plan);
        if !diff.is_empty() {
            return Err(mismatch(format!(
                "a shard of another plan (what is there, then what is asked now):\n  {}\n",
                diff.join("\n  ")
            ))
            .into());
        }
        if (then.shard, then.of) != (shard.index, shard.count) {
            return Err(mismatch(format!("shard {}/{}, not {shard}", then.shard, then.of)).into());
        }
        Ok(Some(then))
    }
}
