//! `naodrl slurm`: a run as a Slurm job array, one [`experiment::sweep`] shard per array task, and
//! a merge job that starts when every task has succeeded (`--dependency=afterok`).
//!
//! `naodrl slurm SCENARIO --shards N --out DIR` writes:
//! - `DIR/sweep.sbatch`: `--array=0-(N-1)`; task K runs
//!   `naodrl run SCENARIO --shard K/N --resume --out DIR/shards/K` (`--resume`: a task that is
//!   requeued or resubmitted after a failure continues where it stopped);
//! - `DIR/merge.sbatch`: `naodrl merge DIR/shards/0 ... --out DIR/merged`;
//! - `DIR/submit`: submits the array, then the merge after it (`sh DIR/submit`).
//!
//! The jobs run in the directory `naodrl slurm` ran in (`--chdir`), so the scenario path
//! means the same to them, and `ablation.md` names it as a local run would. Every other path
//! is absolute (`#SBATCH` lines are not shell lines: their paths are written as they are).
//! The plan is checked here (scenario, schemes, N no more than the jobs), so a
//! bad sweep fails before it waits in a queue.

use std::path::{Path, PathBuf};

use anyhow::Context as _;

use crate::cli::{PlanArgs, RunArgs, SlurmArgs, Via};
use experiment::sweep::{Shard, Sweep};

/// The files `naodrl slurm` writes into its `--out`.
pub const SCRIPTS: [&str; 3] = ["sweep.sbatch", "merge.sbatch", "submit"];

/// A word for a POSIX shell: single-quoted unless it is plainly safe.
pub fn quote(word: &str) -> String {
    let plain = !word.is_empty()
        && word
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || "-_./:=,+%@".contains(c));
    if plain {
        word.to_owned()
    } else {
        format!("'{}'", word.replace('\'', r"'\''"))
    }
}

fn absolute(path: &Path) -> anyhow::Result<PathBuf> {
    Ok(if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .context("the current directory")?
            .join(path)
    })
}

/// The `naodrl run` flags of the plan, as the scripts pass them on.
fn plan_flags(args: &PlanArgs) -> Vec<String> {
    let mut f = Vec::new();
    if !args.schemes.is_empty() {
        f.extend(["--schemes".into(), args.schemes.join(",")]);
    }
    for (flag, value) in [
        ("--runs", args.runs.map(|x| x.to_string())),
        ("--episodes", args.episodes.map(|x| x.to_string())),
        ("--seed", args.seed.map(|x| x.to_string())),
    ] {
        if let Some(v) = value {
            f.extend([flag.to_owned(), v]);
        }
    }
    if args.via == Via::Fmu {
        f.extend(["--via".into(), "fmu".into()]);
    }
    f
}

/// The `#SBATCH` lines both scripts share.
fn common_options(args: &SlurmArgs, cwd: &Path) -> String {
    let mut o = format!(
        "#SBATCH --time={}\n#SBATCH --chdir={}\n",
        args.time,
        cwd.display()
    );
    for (name, value) in [("partition", &args.partition), ("account", &args.account)] {
        if let Some(v) = value {
            o.push_str(&format!("#SBATCH --{name}={v}\n"));
        }
    }
    for extra in &args.sbatch {
        o.push_str(&format!("#SBATCH {extra}\n"));
    }
    o
}

/// Checks the plan and writes the three scripts; returns their paths.
pub fn write_scripts(args: &SlurmArgs) -> anyhow::Result<Vec<PathBuf>> {
    let run_args = RunArgs {
        scenario: args.scenario.clone(),
        plan: args.plan.clone(),
        jobs: Some(1),
        out: args.out.join("shards/0"),
        resume: false,
        telemetry: false,
        telemetry_decimation: 1,
        zenoh_config: None,
        checkpoint_every: 100,
        quiet: true,
        shard: None,
    };
    let n = args.shards;
    anyhow::ensure!(n >= 1, "--shards must be at least 1");
    let jobs = Sweep::of(&run_args, &run_args.out)?.jobs().len();
    Shard { index: 0, count: n }.check(jobs)?;
    std::fs::create_dir_all(args.out.join("logs"))
        .with_context(|| format!("creating {}", args.out.display()))?;
    let out = absolute(&args.out)?;
    let cwd = std::env::current_dir().context("the current directory")?;
    let bin = match &args.naodrl {
        Some(b) => absolute(b)?,
        None => std::env::current_exe().context("the naodrl executable")?,
    };
    let name = args
        .scenario
        .file_stem()
        .map_or("run".into(), |s| s.to_string_lossy().into_owned())
        .replace(
            |c: char| !c.is_ascii_alphanumeric() && c != '-' && c != '_',
            "_",
        );
    let q = |p: &Path| quote(&p.to_string_lossy());
    let flags: Vec<String> = plan_flags(&args.plan).iter().map(|f| quote(f)).collect();
    let flags = flags.join(" ");
    let throttle = args.max_parallel.map_or(String::new(), |m| format!("%{m}"));
    let mut sweep = format!(
        "#!/bin/bash\n# Written by `naodrl slurm`: {jobs} jobs of {} in {n} shards, one per array \
         task.\n#SBATCH --job-name=naodrl-{name}\n#SBATCH --array=0-{}{throttle}\n#SBATCH --cpus-per-task={}\n\
         #SBATCH --output={}\n",
        args.scenario.display(),
        n - 1,
        args.cpus_per_task,
        out.join("logs/shard-%a.out").display(),
    );
    if let Some(mem) = &args.mem {
        sweep.push_str(&format!("#SBATCH --mem={mem}\n"));
    }
    sweep.push_str(&common_options(args, &cwd));
    sweep.push_str(&format!(
        "set -euo pipefail\nexec {} run {} {flags} --jobs \"${{SLURM_CPUS_PER_TASK:-1}}\" --quiet \
         --resume \\\n  --shard \"$SLURM_ARRAY_TASK_ID/{n}\" --out {}/\"$SLURM_ARRAY_TASK_ID\"\n",
        q(&bin),
        q(&args.scenario),
        q(&out.join("shards")),
    ));
    let shard_dirs: Vec<String> = (0..n)
        .map(|k| q(&out.join("shards").join(k.to_string())))
        .collect();
    let merge = format!(
        "#!/bin/bash\n# Written by `naodrl slurm`: merges the {n} shards of {} once all succeeded.\n\
         #SBATCH --job-name=naodrl-{name}-merge\n#SBATCH --cpus-per-task=1\n#SBATCH --output={}\n{}\
         set -euo pipefail\nexec {} merge \\\n  {} \\\n  --out {}\n",
        args.scenario.display(),
        out.join("logs/merge.out").display(),
        common_options(args, &cwd),
        q(&bin),
        shard_dirs.join(" \\\n  "),
        q(&out.join("merged")),
    );
    let submit = format!(
        "#!/bin/sh\n# Written by `naodrl slurm`: submits the shards of {} and the merge that waits \
         for them.\nset -eu\ncd {}\narray=$(sbatch --parsable sweep.sbatch)\narray=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterok:\"$array\" merge.sbatch)\n\
         echo \"shards: job $array, merge: job ${{merge%%;*}}; results in {}\"\n",
        args.scenario.display(),
        q(&out),
        out.join("merged").display(),
    );
    let mut paths = Vec::new();
    for (file, text) in SCRIPTS.iter().zip([sweep, merge, submit]) {
        let path = out.join(file);
        std::fs::write(&path, text).with_context(|| format!("writing {}", path.display()))?;
        make_executable(&path)?;
        paths.push(path);
    }
    Ok(paths)
}

fn make_executable(path: &Path) -> anyhow::Result<()> {
    use std::os::unix::fs::PermissionsExt as _;
    let mut perm = std::fs::metadata(path)?.permissions();
    perm.set_mode(perm.mode() | 0o755);
    std::fs::set_permissions(path, perm).with_context(|| format!("chmod {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(extra: &[&str]) -> SlurmArgs {
        let scenario = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/kicking-2d.toml");
        let mut argv = vec!["naodrl", "slurm", scenario, "--runs", "2"];
        argv.extend_from_slice(extra);
        match crate::cli::try_parse_from(argv).unwrap().command {
            crate::cli::Command::Slurm(a) => a,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn the_scripts_run_an_array_of_shards_then_the_merge() {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("sweep");
        let o = out.to_str().unwrap();
        let a = args(&[
            "--shards",
            "7",
            "--out",
            o,
            "--partition",
            "short",
            "--max-parallel",
            "3",
            "--sbatch=--qos=low",
            "--episodes",
            "50",
        ]);
        let paths = write_scripts(&a).unwrap();
        let read = |k: usize| std::fs::read_to_string(&paths[k]).unwrap();
        let (sweep, merge, submit) = (read(0), read(1), read(2));
        assert!(sweep.contains("#SBATCH --array=0-6%3\n"), "{sweep}");
        assert!(sweep.contains("#SBATCH --partition=short\n#SBATCH --qos=low\n"));
        assert!(sweep.contains("--runs 2 --episodes 50 --jobs \"${SLURM_CPUS_PER_TASK:-1}\""));
        assert!(
            sweep.contains(&format!(
                "--shard \"$SLURM_ARRAY_TASK_ID/7\" --out {o}/shards/\"$SLURM_ARRAY_TASK_ID\""
            )),
            "{sweep}"
        );
        for k in 0..7 {
            assert!(merge.contains(&format!("{o}/shards/{k} ")), "{merge}");
        }
        assert!(merge.contains(&format!("--out {o}/merged")), "{merge}");
        assert!(submit.contains("sbatch --parsable --dependency=afterok:\"$array\" merge.sbatch"));
        // 7 schemes x 2 runs: 14 jobs, so 15 shards are refused, and so is 0.
        let e = write_scripts(&args(&["--shards", "15", "--out", o])).unwrap_err();
        assert!(format!("{e:#}").contains("only 14 jobs"), "{e:#}");
        assert!(write_scripts(&args(&["--shards", "0", "--out", o])).is_err());
    }

    /// Every plan flag, each set away from its default, reaches the shards' `naodrl run`:
    /// the flags are read from `PlanArgs` itself, so a plan flag added there and not passed
    /// on here fails this test.
    #[test]
    fn every_plan_flag_is_passed_on_to_the_shards() {
        use clap::Args as _;
        let plan = PlanArgs::augment_args(clap::Command::new("plan"));
        let mut argv = vec!["naodrl".to_owned(), "slurm".to_owned(), "s.toml".to_owned()];
        let mut longs = Vec::new();
        for arg in plan.get_arguments() {
            let long = arg.get_long().expect("plan flags are long options");
            let default = arg.get_default_values().first().cloned();
            let items: Vec<String> = arg
                .get_possible_values()
                .iter()
                .map(|p| p.get_name().to_owned())
                .collect();
            let value = if !items.is_empty() {
                let not_default = |v: &String| default.as_deref() != Some(v.as_ref());
                items
                    .into_iter()
                    .find(not_default)
                    .expect("an item besides the default")
            } else if crate::cli::takes_number(arg) {
                "7".to_owned()
            } else {
                "Ind,CRL".to_owned()
            };
            argv.extend([format!("--{long}"), value]);
            longs.push(format!("--{long}"));
        }
        argv.extend(["--shards", "1", "--out", "o"].map(str::to_owned));
        let given = match crate::cli::try_parse_from(&argv).unwrap().command {
            crate::cli::Command::Slurm(a) => a.plan,
            other => panic!("{other:?}"),
        };
        let flags = plan_flags(&given);
        for long in &longs {
            assert!(flags.contains(long), "{long} is not passed on: {flags:?}");
        }
        let mut run = vec!["naodrl", "run", "s.toml", "--out", "o"];
        run.extend(flags.iter().map(String::as_str));
        let passed = match crate::cli::try_parse_from(run).unwrap().command {
            crate::cli::Command::Run(a) => a.plan,
            other => panic!("{other:?}"),
        };
        assert_eq!(format!("{passed:?}"), format!("{given:?}"));
    }

    #[test]
    fn quoting_keeps_plain_words_and_escapes_the_rest() {
        assert_eq!(
            quote("scenarios/kicking-2d.toml"),
            "scenarios/kicking-2d.toml"
        );
        assert_eq!(quote("a b"), "'a b'");
        assert_eq!(quote("it's"), r"'it'\''s'");
        assert_eq!(quote("$HOME"), "'$HOME'");
        assert_eq!(quote(""), "''");
    }
}
