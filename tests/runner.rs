//! The runner: `--via fmu` and `--via native` write the same `episodes.csv` for the same seed,
//! and a seed is a run.

use std::path::Path;

use experiment::args::Via;
use experiment::runner::{run, Plan};
use experiment::scenario::Scenario;
use naodrl_integration::Scratch;

/// Kicking, Ind and NeASh-SrcHQ, 2 runs of 60 episodes.
pub fn small_plan(out: &Path, via: Via, seed: u64) -> Plan {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/kicking-2d.toml");
    let scenario = Scenario::load(&path).expect("the kicking scenario");
    let schemes = ["Ind", "NeASh-SrcHQ"]
        .map(|name| scenario.scheme_index(name).unwrap())
        .to_vec();
    Plan {
        scenario,
        schemes,
        runs: 2,
        episodes: 60,
        seed,
        via,
        jobs: 2,
        out: out.to_path_buf(),
        resume: false,
        checkpoint_every: 0,
        telemetry: None,
        progress: false,
    }
}

fn episodes(dir: &Path) -> Vec<u8> {
    std::fs::read(dir.join("episodes.csv")).expect("episodes.csv")
}

#[test]
fn via_fmu_and_via_native_write_the_same_episodes() {
    let (a, b) = (Scratch::new(), Scratch::new());
    run(&small_plan(a.path(), Via::Native, 7)).expect("native run");
    run(&small_plan(b.path(), Via::Fmu, 7)).expect("FMU run");
    let (na, fm) = (episodes(a.path()), episodes(b.path()));
    // Header + 2 schemes x 2 runs x 60 episodes.
    assert_eq!(String::from_utf8_lossy(&na).lines().count(), 1 + 240);
    assert!(
        na == fm,
        "episodes.csv differs between --via native and --via fmu"
    );
}

#[test]
fn same_seed_same_run_other_seed_other_run() {
    let (a, b, c) = (Scratch::new(), Scratch::new(), Scratch::new());
    run(&small_plan(a.path(), Via::Native, 7)).expect("first run");
    run(&small_plan(b.path(), Via::Native, 7)).expect("second run");
    run(&small_plan(c.path(), Via::Native, 8)).expect("other seed");
    assert!(
        episodes(a.path()) == episodes(b.path()),
        "one seed, two runs"
    );
    assert!(
        episodes(a.path()) != episodes(c.path()),
        "the seed changed nothing"
    );
}

/// Guards that taking a checkpoint (fmi2GetFMUstate + serialize of both slaves) leaves the
/// run alone: a save that drew from a generator or touched the traces would change the episodes.
#[test]
fn regression_checkpointing_does_not_perturb_the_run() {
    let (a, b) = (Scratch::new(), Scratch::new());
    run(&small_plan(a.path(), Via::Native, 7)).expect("without checkpoints");
    let mut plan = small_plan(b.path(), Via::Native, 7);
    plan.checkpoint_every = 3;
    run(&plan).expect("with checkpoints");
    assert!(
        b.join("checkpoints").read_dir().is_ok(),
        "no checkpoint was written"
    );
    assert!(
        episodes(a.path()) == episodes(b.path()),
        "checkpoints changed the run"
    );
}
