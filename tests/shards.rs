//! Shards and merge: the shards of a run, merged, are the one-process run byte for byte (the
//! measured wall times aside); what cannot be merged is refused, naming the job, and leaves
//! nothing behind.

use std::path::{Path, PathBuf};

use naodrl_integration::Scratch;

const KICKING: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/kicking-2d.toml");
const ABLATION: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../scenarios/kicking-ablation.toml"
);

/// kicking-2d, every scheme, 2 runs of 40 episodes: 14 jobs.
const SMALL: [&str; 8] = [
    "--runs",
    "2",
    "--episodes",
    "40",
    "--seed",
    "7",
    "--quiet",
    "--jobs",
];

fn run_args<'a>(scenario: &'a str, plan: &[&'a str], out: &'a str) -> Vec<&'a str> {
    let mut a = vec!["run", scenario];
    a.extend_from_slice(plan);
    a.extend(["2", "--out", out]);
    a
}

/// Runs shards 0..n of the plan into `<name>-<k>` and returns their directories.
fn shards(s: &Scratch, scenario: &str, plan: &[&str], name: &str, n: usize) -> Vec<String> {
    (0..n)
        .map(|k| {
            let dir = s.join(&format!("{name}-{k}")).display().to_string();
            let shard = format!("{k}/{n}");
            let mut a = run_args(scenario, plan, &dir);
            a.extend(["--shard", &shard]);
            s.run_ok(&a);
            dir
        })
        .collect()
}

fn merge(s: &Scratch, dirs: &[String], out: &str) {
    let mut a = vec!["merge"];
    a.extend(dirs.iter().map(String::as_str));
    a.extend(["--out", out]);
    s.run_ok(&a);
}

/// The wall times of `summary.json` and `summary.md`, which measure the machine, replaced by
/// `W`; every other byte kept. In `summary.md` they are the last column of the first table
/// (the end-cause table after it is left alone).
fn without_wall_times(name: &str, bytes: Vec<u8>) -> Vec<u8> {
    let text = String::from_utf8(bytes).expect("a text report");
    let mut first_table = true;
    let lines: Vec<String> = text
        .split('\n')
        .map(|l| {
            first_table &= !l.starts_with("End causes");
            match name {
                "summary.json" if l.trim_start().starts_with("\"wall_s\":") => {
                    format!("{}W", &l[..l.find(':').expect("a colon") + 2])
                }
                "summary.md" if first_table && l.starts_with("| ") && l.ends_with(" |") => {
                    let cut = l[..l.len() - 2].rfind("| ").expect("cells");
                    if l[cut + 2..l.len() - 2].parse::<f64>().is_ok() {
                        format!("{}| W |", &l[..cut])
                    } else {
                        l.to_owned()
                    }
                }
                _ => l.to_owned(),
            }
        })
        .collect();
    lines.join("\n").into_bytes()
}

/// Every file under `dir` but the checkpoints and packed FMUs, relative to it, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).expect("a directory").flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).expect("under dir").to_path_buf();
            let skip = ["checkpoints", "fmus"].iter().any(|x| p.ends_with(x));
            if p.is_dir() && !skip {
                todo.push(p);
            } else if !skip {
                out.push(rel);
            }
        }
    }
    out.sort();
    out
}

/// Asserts that `merged` holds exactly the files of `whole`, byte for byte (wall times
/// aside), and that the reports are among them. Returns how many files were compared.
fn assert_same_run(whole: &Path, merged: &Path, reports: &[&str]) -> usize {
    let (a, b) = (files(whole), files(merged));
    assert_eq!(a, b, "the merged directory holds other files");
    for r in reports {
        assert!(
            a.iter().any(|p| p.ends_with(r)),
            "no {r} in {}",
            whole.display()
        );
    }
    for rel in &a {
        let name = rel.file_name().unwrap().to_string_lossy().into_owned();
        let read = |d: &Path| {
            let bytes = std::fs::read(d.join(rel)).expect("a file");
            if name.starts_with("summary.") {
                without_wall_times(&name, bytes)
            } else {
                bytes
            }
        };
        assert!(
            read(whole) == read(merged),
            "{} differs between the one-process run and the merge",
            rel.display()
        );
    }
    a.len()
}

/// The whole run of `scenario` under `plan` in one process, and its merges of 1, 3 and 7
/// shards.
fn whole_and_merged(s: &Scratch, scenario: &str, plan: &[&str]) -> (PathBuf, [PathBuf; 3]) {
    let whole = s.join("whole");
    s.run_ok(&run_args(scenario, plan, whole.to_str().unwrap()));
    let merged = [1, 3, 7].map(|n| {
        let dirs = shards(s, scenario, plan, &format!("of{n}"), n);
        let merged = s.join(&format!("merged-{n}"));
        merge(s, &dirs, merged.to_str().unwrap());
        merged
    });
    (whole, merged)
}

const REPORTS: [&str; 6] = [
    "episodes.csv",
    "curves.csv",
    "summary.json",
    "summary.md",
    "learning-curves.png",
    "plan.json",
];

#[test]
fn shards_1_3_and_7_merged_equal_the_one_process_run() {
    let s = Scratch::new();
    let (whole, merges) = whole_and_merged(&s, KICKING, &SMALL);
    for merged in merges {
        // 6 reports, 14 run files, 14 policies.
        assert_eq!(assert_same_run(&whole, &merged, &REPORTS), 6 + 14 + 14);
        let text = std::fs::read_to_string(merged.join("summary.json")).unwrap();
        let zero = |l: &str| matches!(l.trim(), "\"wall_s\": 0.0" | "\"wall_s\": 0.0,");
        assert!(!text.lines().any(zero), "a wall time is lost: {text}");
    }
    // The time only measures: equal records under other wall times are still checked.
    let md = std::fs::read(whole.join("summary.md")).unwrap();
    assert_ne!(without_wall_times("summary.md", md.clone()), md);
}

#[test]
fn an_ablation_s_shards_merge_into_its_variant_directories_and_tables() {
    let s = Scratch::new();
    // Every variant of the file x 3 schemes x 1 run of 25 episodes.
    let variants = std::fs::read_to_string(ABLATION)
        .unwrap()
        .matches("[[variant]]")
        .count();
    assert!(variants > 7, "more variants than the largest shard count");
    let plan = [
        "--runs",
        "1",
        "--episodes",
        "25",
        "--seed",
        "5",
        "--quiet",
        "--jobs",
    ];
    let (whole, merges) = whole_and_merged(&s, ABLATION, &plan);
    for merged in merges {
        let mut reports = REPORTS.to_vec();
        reports.extend(["ablation.md", "ablation.json"]);
        // 2 tables, and per variant 6 reports, 3 run files, 3 policies.
        assert_eq!(
            assert_same_run(&whole, &merged, &reports),
            2 + variants * (6 + 3 + 3)
        );
    }
}

#[test]
fn a_missing_doubled_or_foreign_shard_is_refused_naming_the_job_and_nothing_is_written() {
    let s = Scratch::new();
    let dirs = shards(&s, KICKING, &SMALL, "of3", 3);
    let out = s.join("merged");
    let out_arg = out.to_str().unwrap();
    let refused = |dirs: &[&str], want: &[&str]| {
        let mut a = vec!["merge"];
        a.extend_from_slice(dirs);
        a.extend(["--out", out_arg]);
        let err = s.run_err(&a);
        for w in want {
            assert!(err.contains(w), "{w:?} not in: {err}");
        }
        assert!(!out.exists(), "a refused merge wrote {}", out.display());
    };
    // Jobs go round robin: shard 2 of 3 holds jobs 2, 5, 8 and 11 of 14.
    refused(
        &[&dirs[0], &dirs[1]],
        &[
            "missing: scheme CoSh-SrcHQ run 0 (shard 2/3 holds it)",
            "missing: scheme CoSh-SrcLQ run 1 (shard 2/3 holds it)",
            "missing: scheme NeASh-SrcLQ run 0 (shard 2/3 holds it)",
            "missing: scheme SrcHQ run 1 (shard 2/3 holds it)",
        ],
    );
    refused(
        &[&dirs[0], &dirs[1], &dirs[2], &dirs[1]],
        &[&format!(
            "doubled: scheme Ind run 1 in {} and {}",
            dirs[1], dirs[1]
        )],
    );
    // A shard of another seed: another plan.
    let mut other = SMALL;
    other[5] = "8";
    let foreign = shards(&s, KICKING, &other, "seed8", 3);
    refused(
        &[&dirs[0], &dirs[1], &foreign[2]],
        &["shards of different plans", "seed: 7 and 8"],
    );
    // A shard whose run file is gone, or whose manifest is corrupt.
    let run_file = Path::new(&dirs[2]).join("runs/SrcHQ/run-1.csv");
    let kept = std::fs::read(&run_file).unwrap();
    std::fs::remove_file(&run_file).unwrap();
    refused(
        &[&dirs[0], &dirs[1], &dirs[2]],
        &[
            "scheme SrcHQ run 1",
            "run-1.csv",
            "rerun the shard with --resume",
        ],
    );
    std::fs::write(&run_file, &kept).unwrap();
    let manifest = Path::new(&dirs[1]).join("shard.json");
    let text = std::fs::read_to_string(&manifest).unwrap();
    std::fs::write(&manifest, &text[..text.len() / 2]).unwrap();
    refused(
        &[&dirs[0], &dirs[1], &dirs[2]],
        &[&format!("{} is not a readable shard directory", dirs[1])],
    );
    std::fs::write(&manifest, &text).unwrap();
    // Bad --shard values, before anything runs.
    for (shard, want) in [
        ("3/3", "K counts from 0"),
        ("0/15", "only 14 jobs"),
        ("1", "no '/'"),
    ] {
        let dir = s.join("bad");
        let mut a = run_args(KICKING, &SMALL, dir.to_str().unwrap());
        a.extend(["--shard", shard]);
        let err = s.run_err(&a);
        assert!(err.contains(want), "--shard {shard}: {want:?} not in {err}");
        assert!(!dir.join("shard.json").exists());
    }
    // Merging into a shard, or into another run's directory, is refused too.
    let mut a = vec!["merge", &dirs[0], &dirs[1], &dirs[2], "--out", &dirs[0]];
    assert!(s.run_err(&a).contains("it is one of the shards"));
    let busy = s.join("busy");
    std::fs::create_dir_all(&busy).unwrap();
    std::fs::write(busy.join("notes.txt"), "mine").unwrap();
    let busy_arg = busy.display().to_string();
    a[5] = &busy_arg;
    assert!(s.run_err(&a).contains("holds something other than a merge"));
    assert_eq!(
        std::fs::read_to_string(busy.join("notes.txt")).unwrap(),
        "mine"
    );
    // After all that, the shards still merge.
    merge(&s, &dirs, out_arg);
    assert!(out.join("summary.json").exists());
}

#[test]
fn a_shard_resumes_only_its_own_unfinished_jobs() {
    let s = Scratch::new();
    let whole = s.join("whole");
    s.run_ok(&run_args(KICKING, &SMALL, whole.to_str().unwrap()));
    let dirs = shards(&s, KICKING, &SMALL, "of3", 3);
    let manifest = |d: &str| std::fs::read_to_string(Path::new(d).join("shard.json")).unwrap();
    let before = manifest(&dirs[1]);
    // As after a failure: one job's results are gone.
    std::fs::remove_file(Path::new(&dirs[1]).join("runs/Ind/run-1.csv")).unwrap();
    let resume = |shard: &'static str| {
        let mut a = run_args(KICKING, &SMALL, &dirs[1]);
        a.extend(["--shard", shard, "--resume"]);
        a
    };
    let err = s.run_err(&resume("0/3"));
    assert!(
        err.contains("--resume refused") && err.contains("shard 1/3, not 0/3"),
        "{err}"
    );
    s.run_ok(&resume("1/3"));
    let after = manifest(&dirs[1]);
    assert_ne!(before, after, "the rerun job has a new wall time");
    let changed: Vec<(&str, &str)> = before
        .lines()
        .zip(after.lines())
        .filter(|(a, b)| a != b)
        .collect();
    assert_eq!(changed.len(), 1, "only the rerun job changes: {changed:?}");
    let merged = s.join("merged");
    merge(&s, &dirs, merged.to_str().unwrap());
    assert_eq!(assert_same_run(&whole, &merged, &REPORTS), 6 + 14 + 14);
}
