//! Each FMU's checked-in reference trajectory, re-simulated with `naodrl simulate` and compared
//! character for character (Rust prints the shortest round-tripping decimal, so equal text is
//! equal floats). `NAODRL_BLESS=1` rewrites the references instead.

use std::path::{Path, PathBuf};

use naodrl::simulate::{simulate, SimulateArgs};
use naodrl_integration::{controller_fmu, plant_fmu, Scratch};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
}

fn check(fmu: &Path, stop_time: f64, input: Option<PathBuf>, set: &[&str], reference: &str) {
    let scratch = Scratch::new();
    let out = scratch.join("out.csv");
    simulate(&SimulateArgs {
        fmu: fmu.to_path_buf(),
        start_time: 0.0,
        stop_time,
        step_size: 0.2,
        input,
        set: set.iter().map(|s| (*s).to_owned()).collect(),
        out: out.clone(),
    })
    .expect("naodrl simulate");
    let got = std::fs::read_to_string(&out).expect("the output CSV");
    let path = repo(reference);
    if std::env::var_os("NAODRL_BLESS").is_some() {
        std::fs::write(&path, &got).expect("writing the reference");
        return;
    }
    let want = std::fs::read_to_string(&path).expect("the reference CSV");
    let (g, w): (Vec<_>, Vec<_>) = (got.lines().collect(), want.lines().collect());
    assert_eq!(g.len(), w.len(), "{reference}: row count");
    assert_eq!(g[0], w[0], "{reference}: columns");
    for (i, (a, b)) in g.iter().zip(&w).enumerate() {
        assert_eq!(a, b, "{reference}: row {i} differs");
    }
}

#[test]
fn plant_reproduces_its_reference_trajectory() {
    check(
        plant_fmu(),
        20.0,
        None,
        &["vx=100", "seed=1"],
        "fmu/plant/tests/reference.csv",
    );
}

#[test]
fn controller_reproduces_its_reference_trajectory() {
    check(
        controller_fmu(),
        8.0,
        Some(repo("fmu/controller/tests/reference-input.csv")),
        &["seed=1", "scheme=NeASh", "max_episodes=10"],
        "fmu/controller/tests/reference.csv",
    );
}
