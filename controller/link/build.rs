//! Generates the message types from `lcm/*.lcm` (and, for the tests, `lcmgen/test_types.lcm`)
//! into `OUT_DIR`, where `src/messages` includes them.

#[path = "lcmgen/mod.rs"]
mod lcmgen;

use std::path::Path;

fn read(paths: &[&Path]) -> Vec<(String, String)> {
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p)
                .unwrap_or_else(|e| panic!("reading {}: {e}", p.display()));
            (p.display().to_string(), text)
        })
        .collect()
}

fn generate(paths: &[&Path], out: &str) {
    let code = lcmgen::generate(&read(paths), "crate::lcm").unwrap_or_else(|e| panic!("{e}"));
    let dir = std::env::var("OUT_DIR").expect("cargo sets OUT_DIR");
    let path = Path::new(&dir).join(out);
    std::fs::write(&path, code).unwrap_or_else(|e| panic!("writing {}: {e}", path.display()));
}

fn main() {
    println!("cargo:rerun-if-changed=lcm");
    println!("cargo:rerun-if-changed=lcmgen");
    let mut lcm: Vec<_> = std::fs::read_dir("lcm")
        .expect("controller/link/lcm")
        .map(|e| e.expect("listing lcm/").path())
        .filter(|p| p.extension().is_some_and(|x| x == "lcm"))
        .collect();
    lcm.sort();
    generate(
        &lcm.iter().map(|p| p.as_path()).collect::<Vec<_>>(),
        "messages.rs",
    );
    generate(&[Path::new("lcmgen/test_types.lcm")], "test_types.rs");
}
