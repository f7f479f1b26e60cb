//! `naodrl pack`: the two FMUs, from the models' own variable tables and the cdylibs cargo
//! built beside this binary.

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use drl_controller::ControllerModel;
use fmi2::package::{write_fmu_with, Compression, Resource};
use fmi2::{model_description_with, start_values_text, Model, Slave, Start, START_VALUES_FILE};
use plant_fmu::PlantModel;

/// Where the cdylibs are: `$NAODRL_LIB_DIR`, else the directory of this executable or its
/// parent (cargo puts test binaries one level down, in `deps/`).
fn library_dirs() -> Vec<PathBuf> {
    let mut dirs = Vec::new();
    if let Some(dir) = std::env::var_os("NAODRL_LIB_DIR") {
        dirs.push(PathBuf::from(dir));
    }
    if let Ok(exe) = std::env::current_exe() {
        if let Some(dir) = exe.parent() {
            dirs.push(dir.to_path_buf());
            if let Some(up) = dir.parent() {
                dirs.push(up.to_path_buf());
            }
        }
    }
    dirs
}

/// The built shared library of a model.
pub fn find_library(identifier: &str) -> anyhow::Result<PathBuf> {
    let file = format!("lib{identifier}.so");
    let dirs = library_dirs();
    for dir in &dirs {
        let path = dir.join(&file);
        if path.is_file() {
            return Ok(path);
        }
    }
    bail!(
        "{file} is not built (looked in {}); build it with `cargo build --release --workspace`",
        dirs.iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    )
}

/// Packs `M` into `out`; `starts` become its own start values (in the description and in
/// `resources/start-values.txt`, which the binary applies at instantiation).
fn pack_one<M: Model>(
    out: &Path,
    resources: &[(&str, Resource<'_>)],
    starts: &[(String, Start)],
    compression: Compression,
) -> anyhow::Result<PathBuf> {
    let id = M::info().identifier;
    let xml =
        model_description_with::<M>(starts).with_context(|| format!("{id}: variable table"))?;
    let path = out.join(format!("{id}.fmu"));
    let own = start_values_text(&M::variables(), starts)?;
    let mut resources = resources.to_vec();
    if !starts.is_empty() {
        resources.push((START_VALUES_FILE, Resource::Bytes(own.as_bytes())));
    }
    write_fmu_with(
        &path,
        &xml,
        &find_library(&id)?,
        &id,
        &resources,
        compression,
    )
    .with_context(|| format!("writing {}", path.display()))?;
    check_binary::<M>(&path).with_context(|| {
        format!("{}: the shared library is older than this naodrl; rebuild with `cargo build --release --workspace`", path.display())
    })?;
    Ok(path)
}

/// Reads every variable of the table back from the packed binary: a library built from an
/// older table refuses the value references it does not know.
fn check_binary<M: Model>(path: &Path) -> anyhow::Result<()> {
    let fmu = fmi2::Fmu::load(path)?;
    let mut inst = fmu.instantiate("pack-check", false, false)?;
    inst.setup_experiment(None, 0.0, None)?;
    inst.enter_initialization_mode()?;
    for v in M::variables() {
        let vr = [v.vr];
        match v.var_type {
            fmi2::VarType::Real => inst.get_real(&vr, &mut [0.0])?,
            fmi2::VarType::Integer => inst.get_integer(&vr, &mut [0])?,
            fmi2::VarType::Boolean => inst.get_boolean(&vr, &mut [false])?,
            fmi2::VarType::String => drop(inst.get_string(&vr)?),
        }
    }
    Ok(())
}

/// Writes `out/DrlController.fmu` and `out/NaoPlant.fmu`.
pub fn pack(out: &Path) -> anyhow::Result<[PathBuf; 2]> {
    pack_configured(out, &[], &[])
}

/// [`pack`] uncompressed, for FMUs that this process unpacks at once (a run's, the bench's):
/// deflating the controller's binary cost more than a short run.
pub fn pack_stored(out: &Path) -> anyhow::Result<[PathBuf; 2]> {
    pack_all(out, &[], &[], Compression::Stored)
}

/// [`pack`] with start values of the controller's and the plant's parameters that the FMUs
/// carry as their own defaults (for `export-ssp`: a master that applies no parameters still
/// runs the chosen scheme).
pub fn pack_configured(
    out: &Path,
    controller: &[(String, Start)],
    plant: &[(String, Start)],
) -> anyhow::Result<[PathBuf; 2]> {
    pack_all(out, controller, plant, Compression::Deflated)
}

fn pack_all(
    out: &Path,
    controller: &[(String, Start)],
    plant: &[(String, Start)],
    compression: Compression,
) -> anyhow::Result<[PathBuf; 2]> {
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let scenario = include_bytes!("../../scenarios/kicking-2d.toml");
    let controller = pack_one::<ControllerModel>(
        out,
        &[("kicking-2d.toml", Resource::Bytes(scenario))],
        controller,
        compression,
    )?;
    let plant = pack_one::<PlantModel>(out, &[], plant, compression)?;
    Ok([controller, plant])
}
