//! `naodrl merge DIR... --out DIR`: the shards of one run back into the run directory the
//! one-process run writes. Everything is checked before anything is written: one plan, every
//! job exactly once, every job's run file complete and its policy present, and an output
//! directory that holds nothing else.
//!
//! The reports come from the same code as the one-process run's ([`ReportSpec::write`]),
//! fed the same records in the same order (run files read back bit for bit), so
//! `episodes.csv`, `curves.csv`, the plots, the policies, `ablation.md` and `ablation.json`
//! are byte for byte the one-process run's. So are `summary.json` and `summary.md` but for
//! the measured wall times: the merge sums the jobs' times that the shards measured, as the
//! one-process run sums its own.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::Context as _;

use super::{ShardManifest, SweepError, SweepPlan};
use crate::ablation;
use crate::report::{self, EpisodeRecord, Summary};
use crate::runner::{self, PlanFingerprint, ReportSpec, PLAN_FILE};

/// A job found in a shard, ready to merge.
struct Found {
    /// Its shard directory's part directory.
    part_dir: PathBuf,
    records: Vec<EpisodeRecord>,
    wall_s: f64,
}

/// What a merge wrote.
#[derive(Debug, Clone)]
pub struct Merged {
    /// Each part's summary, in plan order.
    pub summaries: Vec<Summary>,
    /// The tables a one-process run prints: its summary, or an ablation's `ablation.md`.
    pub tables: String,
}

/// `naodrl merge`: merges, then prints the tables as `naodrl run` does.
pub fn merge_command(dirs: &[PathBuf], out: &Path) -> anyhow::Result<Merged> {
    let merged = merge(dirs, out)?;
    eprintln!("{}", merged.tables);
    Ok(merged)
}

/// Merges the shard directories `dirs` into `out`.
pub fn merge(dirs: &[PathBuf], out: &Path) -> anyhow::Result<Merged> {
    let manifests = dirs
        .iter()
        .map(|d| ShardManifest::read(d))
        .collect::<Result<Vec<_>, _>>()?;
    let Some(first) = manifests.first() else {
        anyhow::bail!("naodrl merge needs at least one shard directory");
    };
    let plan = &first.plan;
    for (dir, m) in dirs.iter().zip(&manifests).skip(1) {
        let differences = plan.differences(&m.plan);
        if !differences.is_empty() {
            return Err(SweepError::DifferentPlans {
                a: dirs[0].display().to_string(),
                b: dir.display().to_string(),
                differences,
            }
            .into());
        }
    }
    let found = collect(dirs, &manifests, plan)?;
    check_out(out, dirs, plan)?;
    write(out, plan, found)
}

/// Every job of the plan, in report order: (part, scheme, run).
fn expected(plan: &SweepPlan) -> Vec<(usize, String, usize)> {
    plan.parts
        .iter()
        .enumerate()
        .flat_map(|(p, part)| {
            part.fingerprint
                .schemes
                .iter()
                .flat_map(move |s| (0..plan.runs).map(move |run| (p, s.clone(), run)))
        })
        .collect()
}

/// Checks that every job is held exactly once and is complete, and reads it.
fn collect(
    dirs: &[PathBuf],
    manifests: &[ShardManifest],
    plan: &SweepPlan,
) -> anyhow::Result<Vec<Found>> {
    let jobs = expected(plan);
    let mut holders: Vec<Vec<usize>> = vec![Vec::new(); jobs.len()];
    let mut problems = Vec::new();
    for (d, m) in manifests.iter().enumerate() {
        for j in &m.jobs {
            match jobs
                .iter()
                .position(|(p, s, r)| *p == j.part && *s == j.scheme && *r == j.run)
            {
                Some(i) => holders[i].push(d),
                None => problems.push(format!(
                    "{} lists {}, which the plan does not have",
                    dirs[d].display(),
                    plan.job_name(j.part, &j.scheme, j.run)
                )),
            }
        }
    }
    let same_split = manifests.iter().all(|m| m.of == manifests[0].of);
    for (i, ((p, s, r), held)) in jobs.iter().zip(&holders).enumerate() {
        let name = plan.job_name(*p, s, *r);
        match held.as_slice() {
            [] if same_split => {
                let of = manifests[0].of;
                problems.push(format!("missing: {name} (shard {}/{of} holds it)", i % of));
            }
            [] => problems.push(format!("missing: {name}")),
            [_] => {}
            many => {
                let names: Vec<String> = many
                    .iter()
                    .map(|&d| dirs[d].display().to_string())
                    .collect();
                problems.push(format!("doubled: {name} in {}", names.join(" and ")));
            }
        }
    }
    if !problems.is_empty() {
        return Err(SweepError::Coverage { problems }.into());
    }
    jobs.iter()
        .zip(&holders)
        .map(|((p, s, r), held)| {
            let d = held[0];
            let entry = manifests[d]
                .jobs
                .iter()
                .find(|j| j.part == *p && j.scheme == *s && j.run == *r)
                .expect("a holder lists the job");
            read_job(&dirs[d], plan, *p, s, *r, entry.done).map(|records| Found {
                part_dir: dirs[d].join(&plan.parts[*p].dir),
                records,
                wall_s: entry.wall_s,
            })
        })
        .collect()
}

/// A job's records from its shard, after checking that the shard finished it.
fn read_job(
    dir: &Path,
    plan: &SweepPlan,
    part: usize,
    scheme: &str,
    run: usize,
    done: bool,
) -> anyhow::Result<Vec<EpisodeRecord>> {
    let unfinished = |why: String| SweepError::Unfinished {
        dir: dir.display().to_string(),
        job: plan.job_name(part, scheme, run),
        why,
    };
    if !done {
        return Err(unfinished("not finished".into()).into());
    }
    let spec = &plan.parts[part];
    let part_dir = dir.join(&spec.dir);
    let there = std::fs::read_to_string(part_dir.join(PLAN_FILE))
        .ok()
        .and_then(|t| serde_json::from_str::<PlanFingerprint>(&t).ok());
    if there.as_ref() != Some(&spec.fingerprint) {
        return Err(unfinished(format!(
            "{} is missing or disagrees with {}",
            part_dir.join(PLAN_FILE).display(),
            super::SHARD_FILE
        ))
        .into());
    }
    let file = runner::run_file(&part_dir, scheme, run);
    let records = report::read_episodes(&file)
        .map_err(|e| unfinished(format!("{}: {e:#}", file.display())))?;
    let episodes = spec.report.episodes;
    let right = |r: &EpisodeRecord| r.scheme == scheme && r.run as usize == run;
    if records.len() != episodes || !records.iter().all(right) {
        return Err(unfinished(format!(
            "{} holds {} episodes of it, not {episodes}",
            file.display(),
            records.iter().filter(|r| right(r)).count()
        ))
        .into());
    }
    let policy = policy_file(&part_dir, scheme, run);
    if !policy.is_file() {
        return Err(unfinished(format!("no policy {}", policy.display())).into());
    }
    Ok(records)
}

fn policy_file(part_dir: &Path, scheme: &str, run: usize) -> PathBuf {
    part_dir
        .join("policies")
        .join(format!("{scheme}-run-{run}.policy"))
}

/// The output may be new, empty, or an earlier merge of the same plan; never a shard.
fn check_out(out: &Path, dirs: &[PathBuf], plan: &SweepPlan) -> Result<(), SweepError> {
    let bad = |why: String| SweepError::BadOut {
        dir: out.display().to_string(),
        why,
    };
    let canonical = |p: &Path| std::fs::canonicalize(p).ok();
    if let Some(o) = canonical(out) {
        if dirs.iter().any(|d| canonical(d).as_ref() == Some(&o)) {
            return Err(bad("it is one of the shards".into()));
        }
    }
    let empty = match std::fs::read_dir(out) {
        Ok(mut entries) => entries.next().is_none(),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => true,
        Err(e) => return Err(bad(format!("cannot read it: {e}"))),
    };
    let earlier_merge = plan.parts.iter().all(|part| {
        std::fs::read_to_string(out.join(&part.dir).join(PLAN_FILE))
            .ok()
            .and_then(|t| serde_json::from_str::<PlanFingerprint>(&t).ok())
            .is_some_and(|f| f == part.fingerprint)
    });
    if !empty && !earlier_merge {
        return Err(bad(
            "it holds something other than a merge of these shards; merge into a new directory"
                .into(),
        ));
    }
    Ok(())
}

/// Writes every part's run directory and, for an ablation, its tables.
fn write(out: &Path, plan: &SweepPlan, found: Vec<Found>) -> anyhow::Result<Merged> {
    let mut found = found.into_iter();
    let mut summaries = Vec::new();
    let mut tables = String::new();
    let mut rows = Vec::new();
    for part in &plan.parts {
        let dir = out.join(&part.dir);
        std::fs::create_dir_all(dir.join("policies"))
            .with_context(|| format!("creating {}", dir.display()))?;
        part.fingerprint.write(&dir)?;
        let mut records = Vec::new();
        let mut wall: BTreeMap<String, f64> = BTreeMap::new();
        for scheme in &part.fingerprint.schemes {
            for run in 0..plan.runs {
                let job = found.next().context("one found job per expected job")?;
                copy(
                    &runner::run_file(&job.part_dir, scheme, run),
                    &runner::run_file(&dir, scheme, run),
                )?;
                copy(
                    &policy_file(&job.part_dir, scheme, run),
                    &policy_file(&dir, scheme, run),
                )?;
                *wall.entry(scheme.clone()).or_default() += job.wall_s;
                records.extend(job.records);
            }
        }
        let summary = ReportSpec::write(&part.report, &dir, &records, &wall)?;
        if let Some(a) = &plan.ablation {
            let name = part.variant.as_deref().unwrap_or(&part.dir);
            rows.extend(ablation::rows_of(name, &summary, a.compare_with.as_deref()));
        } else {
            tables.push_str(&report::summary_markdown(&summary, &part.report.paper));
        }
        summaries.push(summary);
    }
    if let Some(a) = &plan.ablation {
        tables = ablation::write_tables(out, &rows, Path::new(&a.file))?;
    }
    Ok(Merged { summaries, tables })
}

fn copy(from: &Path, to: &Path) -> anyhow::Result<()> {
    if let Some(dir) = to.parent() {
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    }
    std::fs::copy(from, to)
        .with_context(|| format!("copying {} to {}", from.display(), to.display()))?;
    Ok(())
}
