//! Each FMU's checked-in reference trajectory, re-simulated with `naodrl simulate` and compared
//! character for character (Rust prints the shortest round-tripping decimal, so equal text is
//! equal floats): the plant under both kicking models (`eq2`, the default, and
//! `authors-2d`), the controller.
//!
//! After a deliberate change of behaviour, rewrite them by name, never by an environment a run
//! might carry:
//!
//! ```text
//! cargo test --release -p naodrl-integration -- --ignored reference::bless
//! ```

use std::path::{Path, PathBuf};

use naodrl::simulate::{simulate, SimulateArgs};
use naodrl_integration::{controller_fmu, plant_fmu, Scratch};

fn repo(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(path)
}

/// One reference: the FMU, how long, the input file, the parameters, the CSV.
struct Reference {
    fmu: fn() -> &'static Path,
    stop_time: f64,
    input: Option<&'static str>,
    set: &'static [&'static str],
    csv: &'static str,
}

const PLANT_EQ2: Reference = Reference {
    fmu: plant_fmu,
    stop_time: 20.0,
    input: None,
    set: &["vx=100", "seed=1"],
    csv: "fmu/plant/tests/reference.csv",
};

const PLANT_AUTHORS_2D: Reference = Reference {
    fmu: plant_fmu,
    stop_time: 20.0,
    input: None,
    set: &["vx=100", "seed=1", "model=authors-2d"],
    csv: "fmu/plant/tests/reference-authors-2d.csv",
};

const CONTROLLER: Reference = Reference {
    fmu: controller_fmu,
    stop_time: 8.0,
    input: Some("fmu/controller/tests/reference-input.csv"),
    set: &["seed=1", "scheme=NeASh", "max_episodes=10"],
    csv: "fmu/controller/tests/reference.csv",
};

/// The trajectory `r` describes, simulated now.
fn simulated(r: &Reference) -> String {
    let scratch = Scratch::new();
    let out = scratch.join("out.csv");
    simulate(&SimulateArgs {
        fmu: (r.fmu)().to_path_buf(),
        start_time: 0.0,
        stop_time: r.stop_time,
        step_size: 0.2,
        input: r.input.map(repo),
        set: r.set.iter().map(|s| (*s).to_owned()).collect(),
        out: out.clone(),
    })
    .expect("naodrl simulate");
    std::fs::read_to_string(&out).expect("the output CSV")
}

fn check(r: &Reference) {
    let got = simulated(r);
    let want = std::fs::read_to_string(repo(r.csv)).expect("the reference CSV");
    let (g, w): (Vec<_>, Vec<_>) = (got.lines().collect(), want.lines().collect());
    let bless = "cargo test --release -p naodrl-integration -- --ignored reference::bless";
    assert_eq!(
        g.len(),
        w.len(),
        "{}: row count (rewrite with `{bless}`)",
        r.csv
    );
    for (i, (a, b)) in g.iter().zip(&w).enumerate() {
        assert_eq!(a, b, "{}: row {i} differs (rewrite with `{bless}`)", r.csv);
    }
}

#[test]
fn plant_reproduces_its_reference_trajectory() {
    check(&PLANT_EQ2);
}

#[test]
fn authors_2d_plant_reproduces_its_reference_trajectory() {
    check(&PLANT_AUTHORS_2D);
}

#[test]
fn controller_reproduces_its_reference_trajectory() {
    check(&CONTROLLER);
}

/// Rewrites every reference from the models as they are now (run by name, see the module
/// doc).
#[test]
#[ignore = "rewrites the references; run it by name after a deliberate change"]
fn bless() {
    for r in [&PLANT_EQ2, &PLANT_AUTHORS_2D, &CONTROLLER] {
        std::fs::write(repo(r.csv), simulated(r)).expect("writing the reference");
    }
}
