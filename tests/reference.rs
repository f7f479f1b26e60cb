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

/// The rows of the CSV `text` restricted to the columns named `columns`, in that order, each
/// row written back as CSV: a reference holds the outputs it was recorded with, and an output
/// added since (nao-3d's, which the 2D models leave at 0) is not part of it.
fn columns_of(text: &str, columns: &[String]) -> Vec<String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(text.as_bytes());
    let mut rows = reader.records().map(|r| r.expect("a CSV row"));
    let header = rows.next().expect("a header");
    let index: Vec<usize> = columns
        .iter()
        .map(|c| {
            header
                .iter()
                .position(|h| h == c)
                .unwrap_or_else(|| panic!("column {c} is not simulated any more"))
        })
        .collect();
    let line = |r: &csv::StringRecord| {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(index.iter().map(|&i| &r[i])).unwrap();
        String::from_utf8(w.into_inner().unwrap())
            .unwrap()
            .trim_end()
            .to_owned()
    };
    std::iter::once(line(&header))
        .chain(rows.map(|r| line(&r)))
        .collect()
}

fn check(r: &Reference) {
    let want = std::fs::read_to_string(repo(r.csv)).expect("the reference CSV");
    let header = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(want.as_bytes())
        .records()
        .next()
        .expect("a header")
        .expect("a CSV header");
    let columns: Vec<String> = header.iter().map(str::to_owned).collect();
    let (g, w) = (
        columns_of(&simulated(r), &columns),
        columns_of(&want, &columns),
    );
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
