//! Compiles the C shim that receives the variadic FMI logger for the importer.
fn main() {
    println!("cargo:rerun-if-changed=csrc/logger_shim.c");
    if std::env::var_os("CARGO_FEATURE_IMPORT").is_none() {
        return; // the export glue calls the master's logger; it needs no shim
    }
    cc::Build::new()
        .file("csrc/logger_shim.c")
        .warnings(true)
        .compile("naodrl_fmi2_logger_shim");
}
