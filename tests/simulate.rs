//! `naodrl simulate` on an FMU that is not ours to shape: the fmi2 fixture, packed here, with a
//! stop time off the step grid, a step it discards part way, and a String output.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use fmi2::package::write_fmu;
use naodrl::simulate::{simulate, SimulateArgs};
use naodrl_integration::{target_dir, Scratch};

/// The fixture cdylib (cargo builds it as a dependency of this crate), packed once.
fn fixture_fmu() -> &'static Path {
    static FMU: OnceLock<(Scratch, PathBuf)> = OnceLock::new();
    let (_, fmu) = FMU.get_or_init(|| {
        let scratch = Scratch::new();
        let so = ["deps", "."]
            .iter()
            .map(|d| target_dir().join(d).join("libfmi2_fixture.so"))
            .find(|p| p.is_file())
            .expect("libfmi2_fixture.so next to the test binary (cargo test --release)");
        let xml = fmi2::model_description::<fmi2_fixture::Counter>().expect("valid table");
        let out = scratch.join("Fmi2Fixture.fmu");
        write_fmu(&out, &xml, &so, "Fmi2Fixture", &[]).expect("write the fixture fmu");
        (scratch, out)
    });
    fmu
}

/// Simulates the fixture and returns the CSV rows (header first).
fn run(stop_time: f64, step_size: f64, set: &[&str]) -> Vec<String> {
    let scratch = Scratch::new();
    let out = scratch.join("out.csv");
    simulate(&SimulateArgs {
        fmu: fixture_fmu().to_path_buf(),
        start_time: 0.0,
        stop_time,
        step_size,
        input: None,
        set: set.iter().map(|s| (*s).to_owned()).collect(),
        out: out.clone(),
    })
    .expect("naodrl simulate");
    let text = std::fs::read_to_string(&out).expect("the output CSV");
    text.lines().map(str::to_owned).collect()
}

/// The column `name` of `rows` (none of the tested cells holds a comma).
fn column(rows: &[String], name: &str) -> Vec<String> {
    let k = rows[0]
        .split(',')
        .position(|c| c == name)
        .unwrap_or_else(|| panic!("no column {name} in {}", rows[0]));
    rows[1..]
        .iter()
        .map(|r| r.split(',').nth(k).expect("a cell").to_owned())
        .collect()
}

#[test]
fn a_stop_time_off_the_grid_gets_a_last_short_step() {
    let rows = run(0.25, 0.1, &["u=2"]);
    assert_eq!(column(&rows, "time"), ["0", "0.1", "0.2", "0.25"]);
    // x = k u t: the last step is 0.05 s long, not skipped and not a full 0.1 s.
    let x: f64 = column(&rows, "x")[3].parse().expect("a number");
    assert!((x - 0.5).abs() < 1e-12, "x(0.25) = {x}");
    assert_eq!(column(&rows, "n").last().map(String::as_str), Some("3"));
}

#[test]
fn a_discarded_step_ends_at_the_last_successful_time() {
    let rows = run(1.0, 0.2, &["u=1", "limit=0.3", "stop_at_limit=true"]);
    let times = column(&rows, "time");
    // Steps to 0.2, then the step to 0.4 stops where x meets 0.3: at t = 0.3, not 0.4.
    assert_eq!(times.len(), 3, "{rows:?}");
    let last: f64 = times[2].parse().expect("a time");
    assert!((last - 0.3).abs() < 1e-12, "last row at {last}");
    assert_eq!(column(&rows, "x").last().map(String::as_str), Some("0.3"));
}

#[test]
fn string_outputs_are_written_and_quoted() {
    let rows = run(0.2, 0.1, &["label=a \"b\""]);
    assert!(rows[0].ends_with(",label_out"), "{}", rows[0]);
    // `label, "n"` in CSV: quoted, inner quotes doubled.
    assert!(
        rows[2].ends_with(r#","a ""b"", ""1""""#),
        "row after one step: {}",
        rows[2]
    );
}
