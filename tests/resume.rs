//! `naodrl run --resume`: a run killed (SIGKILL) after its first checkpoints ends with the
//! same `episodes.csv`, byte for byte, as the run that was never stopped; a corrupt checkpoint
//! is refused by name; and a resume with another seed, episode count, scheme list or scenario
//! is refused, saying what differs.

use std::path::Path;
use std::time::{Duration, Instant};

use naodrl_integration::Scratch;

const SCENARIO: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/kicking-2d.toml");

fn args<'a>(out: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "run",
        SCENARIO,
        "--schemes",
        "Ind,NeASh-SrcHQ",
        "--runs",
        "2",
        "--episodes",
        "400",
        "--seed",
        "3",
        "--jobs",
        "1",
        "--quiet",
        "--out",
        out,
    ];
    a.extend_from_slice(extra);
    a
}

fn any_checkpoint(dir: &Path) -> bool {
    std::fs::read_dir(dir.join("checkpoints"))
        .map(|d| {
            d.flatten()
                .any(|e| e.path().extension().is_some_and(|x| x == "ckpt"))
        })
        .unwrap_or(false)
}

#[test]
fn killed_run_resumed_from_checkpoints_equals_the_unbroken_run() {
    let s = Scratch::new();
    s.run_ok(&args("whole", &[]));

    let mut child = s
        .naodrl()
        .args(args("broken", &["--checkpoint-every", "10"]))
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("spawning naodrl run");
    let broken = s.join("broken");
    let started = Instant::now();
    while !any_checkpoint(&broken) && started.elapsed() < Duration::from_secs(60) {
        if child.try_wait().expect("polling").is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    // A few more checkpoints, then SIGKILL in the middle of the first job.
    std::thread::sleep(Duration::from_millis(100));
    child.kill().expect("SIGKILL");
    child.wait().expect("reaping");
    assert!(any_checkpoint(&broken), "no checkpoint before the kill");
    assert!(
        !broken.join("episodes.csv").exists(),
        "the run finished before the kill: the test did not interrupt anything"
    );

    refuses_corrupt_checkpoints(&s, &broken);

    s.run_ok(&args("broken", &["--checkpoint-every", "10", "--resume"]));
    let whole = std::fs::read(s.join("whole/episodes.csv")).expect("episodes.csv");
    let resumed = std::fs::read(broken.join("episodes.csv")).expect("resumed episodes.csv");
    assert_eq!(String::from_utf8_lossy(&whole).lines().count(), 1 + 1600);
    assert!(whole == resumed, "the resumed run's episodes.csv differs");
}

/// `--resume` over a copy of `broken` whose checkpoint is flipped, cut short, of another
/// version or not a checkpoint: an error that names the checkpoint and the defect, no panic.
fn refuses_corrupt_checkpoints(s: &Scratch, broken: &Path) {
    let copy = s.join("corrupt");
    let status = std::process::Command::new("cp")
        .args(["-r", broken.to_str().unwrap(), copy.to_str().unwrap()])
        .status()
        .expect("cp");
    assert!(status.success());
    let ckpt = std::fs::read_dir(copy.join("checkpoints"))
        .expect("checkpoints")
        .flatten()
        .map(|e| e.path())
        .find(|p| p.extension().is_some_and(|x| x == "ckpt"))
        .expect("a checkpoint");
    let good = std::fs::read(&ckpt).expect("checkpoint");
    let flipped = |at: usize, mask: u8| {
        let mut bad = good.clone();
        bad[at] ^= mask;
        bad
    };
    let cases = [
        (flipped(good.len() / 2, 1), "checkpoint is corrupt"),
        (good[..good.len() - 1].to_vec(), "checkpoint truncated"),
        (flipped(8, 0x03), "checkpoint version 1"),
        (b"#!/bin/sh\n".to_vec(), "checkpoint expected"),
    ];
    for (bytes, want) in cases {
        std::fs::write(&ckpt, bytes).expect("writing the corrupt checkpoint");
        let err = s.run_err(&args("corrupt", &["--resume"]));
        assert!(err.contains(want), "{want:?} not in {err}");
        assert!(!err.contains("panicked"), "{err}");
    }
}

#[test]
fn resume_refuses_a_changed_plan_and_says_what_differs() {
    let s = Scratch::new();
    let plan = |scenario: &str, schemes: &str, episodes: &str, seed: &str, resume: bool| {
        let mut a: Vec<String> = [
            "run",
            scenario,
            "--schemes",
            schemes,
            "--runs",
            "1",
            "--episodes",
            episodes,
            "--seed",
            seed,
            "--jobs",
            "1",
            "--quiet",
            "--out",
        ]
        .iter()
        .map(|x| x.to_string())
        .collect();
        a.push(s.join("d").to_str().unwrap().to_owned());
        if resume {
            a.push("--resume".into());
        }
        a
    };
    let run = |args: &[String]| s.naodrl().args(args).output().expect("running naodrl");
    assert!(run(&plan(SCENARIO, "Ind", "30", "3", false))
        .status
        .success());
    // The same plan resumes (every run file is reused).
    assert!(run(&plan(SCENARIO, "Ind", "30", "3", true))
        .status
        .success());
    let refused = |args: Vec<String>, want: &str| {
        let out = run(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} was not refused");
        assert!(err.contains(want), "{args:?}: {want:?} not in {err}");
    };
    refused(
        plan(SCENARIO, "Ind", "30", "4", true),
        "seed: 3 there, 4 now",
    );
    refused(
        plan(SCENARIO, "Ind", "40", "3", true),
        "episodes: 30 there, 40 now",
    );
    refused(
        plan(SCENARIO, "Ind,NeASh-SrcHQ", "30", "3", true),
        "schemes: Ind there, Ind,NeASh-SrcHQ now",
    );
    // Another scenario content under the same name (its default run count changed).
    let text = std::fs::read_to_string(SCENARIO).expect("scenario");
    assert!(text.contains("\nruns = 25\n"));
    let other = s.write(
        "other.toml",
        &text.replace("\nruns = 25\n", "\nruns = 26\n"),
    );
    refused(
        plan(other.to_str().unwrap(), "Ind", "30", "3", true),
        "scenario content (hash)",
    );
    // The refused attempts changed nothing: the original plan still resumes.
    assert!(run(&plan(SCENARIO, "Ind", "30", "3", true))
        .status
        .success());
}
