//! Builds the fixture cdylib once and packages it as an `.fmu`.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use fmi2::package::{write_fmu, Resource};
use fmi2_fixture::Counter;

/// The fixture's shared library: next to the test binary when cargo built it as a dependency,
/// else built here with the same cargo and target folder.
pub fn fixture_so() -> &'static Path {
    static SO: OnceLock<PathBuf> = OnceLock::new();
    SO.get_or_init(|| {
        let exe = std::env::current_exe().expect("test binary path");
        let deps = exe.parent().expect("deps folder");
        let profile = deps.parent().expect("profile folder");
        for dir in [deps, profile] {
            let so = dir.join("libfmi2_fixture.so");
            if so.is_file() {
                return so;
            }
        }
        let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
        let mut cmd = Command::new(cargo);
        cmd.args(["build", "-p", "fmi2-fixture", "--target-dir"])
            .arg(profile.parent().expect("target folder"));
        if profile.file_name().is_some_and(|n| n == "release") {
            cmd.arg("--release");
        }
        let status = cmd.status().expect("run cargo build for the fixture");
        assert!(status.success(), "building the fixture failed");
        profile.join("libfmi2_fixture.so")
    })
}

/// The fixture packaged once per test process (with or without a resource file).
pub fn fixture_fmu(with_resources: bool) -> &'static Path {
    static DIR: OnceLock<tempfile::TempDir> = OnceLock::new();
    static FMUS: OnceLock<[PathBuf; 2]> = OnceLock::new();
    let fmus = FMUS.get_or_init(|| {
        let dir = DIR
            .get_or_init(|| tempfile::tempdir().expect("scratch folder"))
            .path();
        let xml = fmi2::model_description::<Counter>().expect("valid table");
        let readme: &[(&str, Resource<'_>)] =
            &[("notes/readme.txt", Resource::Bytes(b"fixture resources"))];
        [
            (dir.join("bare.fmu"), &[][..]),
            (dir.join("Fmi2Fixture.fmu"), readme),
        ]
        .map(|(out, resources)| {
            write_fmu(&out, &xml, fixture_so(), "Fmi2Fixture", resources).expect("write the fmu");
            out
        })
    });
    &fmus[usize::from(with_resources)]
}
