//! Helpers for the integration tests: where the built `naodrl` binary and the cdylibs are, the
//! two FMUs packed once per test process, and [`Scratch`], a scratch directory to run CLI
//! commands in.
#![deny(missing_docs)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

use drl_controller::ControllerModel;
pub use experiment::master::{initialize, Loop, StepSignals, VarMap};
pub use experiment::scenario::Value;
use fmi2::{Fmu, Instance, Model, NativeInstance, Slave};
use plant_fmu::PlantModel;

/// The directory cargo put this test executable's artifacts in (`target/<profile>`): the
/// executable lives in its `deps/`.
pub fn target_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("the test executable has a path");
    let deps = exe.parent().expect("the executable is in a directory");
    deps.parent().unwrap_or(deps).to_path_buf()
}

/// The `naodrl` binary: `$NAODRL_BIN`, else the one cargo built beside the tests.
pub fn naodrl_bin() -> PathBuf {
    match std::env::var_os("NAODRL_BIN") {
        Some(p) => PathBuf::from(p),
        None => target_dir().join("naodrl"),
    }
}

/// The two packed FMUs of this build, `[DrlController.fmu, NaoPlant.fmu]`, packed once per
/// test process into `target/<profile>/integration-fmus-<pid>` (removed by the next run).
pub fn fmus() -> &'static [PathBuf; 2] {
    static FMUS: OnceLock<[PathBuf; 2]> = OnceLock::new();
    FMUS.get_or_init(|| {
        let root = target_dir();
        // Directories of earlier test processes: gone once their process is.
        if let Ok(entries) = std::fs::read_dir(&root) {
            for e in entries.flatten() {
                if e.file_name()
                    .to_string_lossy()
                    .starts_with("integration-fmus-")
                {
                    let _ = std::fs::remove_dir_all(e.path());
                }
            }
        }
        let dir = root.join(format!("integration-fmus-{}", std::process::id()));
        experiment::pack::pack(&dir).expect("packing the FMUs (build the cdylibs first)")
    })
}

/// The packed controller FMU.
pub fn controller_fmu() -> &'static Path {
    &fmus()[0]
}

/// The packed plant FMU.
pub fn plant_fmu() -> &'static Path {
    &fmus()[1]
}

/// A scratch directory for CLI tests, removed on drop.
pub struct Scratch {
    dir: tempfile::TempDir,
}

impl Scratch {
    /// A fresh, empty directory.
    pub fn new() -> Scratch {
        let dir = tempfile::Builder::new()
            .prefix("naodrl-test-")
            .tempdir()
            .expect("a temporary directory");
        Scratch { dir }
    }

    /// The directory.
    pub fn path(&self) -> &Path {
        self.dir.path()
    }

    /// `name` inside the directory.
    pub fn join(&self, name: &str) -> PathBuf {
        self.dir.path().join(name)
    }

    /// Writes a file into the directory and returns its path.
    pub fn write(&self, name: &str, contents: &str) -> PathBuf {
        let path = self.join(name);
        std::fs::write(&path, contents).expect("writing into the scratch directory");
        path
    }

    /// A `naodrl` command with its working directory here.
    pub fn naodrl(&self) -> Command {
        let mut cmd = Command::new(naodrl_bin());
        cmd.current_dir(self.path());
        cmd
    }

    /// Runs `naodrl ARGS` here to its end.
    fn output(&self, args: &[&str]) -> Output {
        self.naodrl()
            .args(args)
            .output()
            .unwrap_or_else(|e| panic!("starting {}: {e}", naodrl_bin().display()))
    }

    /// Runs `naodrl ARGS` here and returns its output, panicking with stderr on failure.
    pub fn run_ok(&self, args: &[&str]) -> Output {
        let out = self.output(args);
        assert!(
            out.status.success(),
            "naodrl {} failed: {}\n{}",
            args.join(" "),
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        out
    }

    /// Runs `naodrl ARGS` here, expecting it to fail, and returns its stderr.
    pub fn run_err(&self, args: &[&str]) -> String {
        let out = self.output(args);
        assert!(
            !out.status.success(),
            "naodrl {} succeeded, but should have failed",
            args.join(" ")
        );
        String::from_utf8_lossy(&out.stderr).into_owned()
    }
}

impl Default for Scratch {
    fn default() -> Self {
        Scratch::new()
    }
}

/// The native controller and plant, initialized with `cparams` and `pparams`, in a loop.
pub fn native_loop(
    cparams: &[(&str, Value)],
    pparams: &[(&str, Value)],
) -> Loop<NativeInstance<ControllerModel>, NativeInstance<PlantModel>> {
    let cvars = VarMap::from_variables(&ControllerModel::variables());
    let pvars = VarMap::from_variables(&PlantModel::variables());
    let mut c = NativeInstance::<ControllerModel>::new("controller", None).expect("instantiate");
    let mut p = NativeInstance::<PlantModel>::new("plant", None).expect("instantiate");
    initialize(&mut c, &cvars, &owned(cparams)).expect("controller parameters");
    initialize(&mut p, &pvars, &owned(pparams)).expect("plant parameters");
    Loop::new(c, p, &cvars, &pvars, 0.2).expect("wiring")
}

/// The two FMUs loaded with our importer: `(controller, plant)`.
pub fn load_fmus() -> (Fmu, Fmu) {
    let c = Fmu::load(controller_fmu()).expect("loading DrlController.fmu");
    let p = Fmu::load(plant_fmu()).expect("loading NaoPlant.fmu");
    (c, p)
}

/// Instances of the loaded FMUs, initialized with `cparams` and `pparams`, in a loop.
pub fn fmu_loop<'a>(
    (cfmu, pfmu): &'a (Fmu, Fmu),
    cparams: &[(&str, Value)],
    pparams: &[(&str, Value)],
) -> Loop<Instance<'a>, Instance<'a>> {
    let cvars = VarMap::from_description(cfmu.model_description());
    let pvars = VarMap::from_description(pfmu.model_description());
    let mut c = cfmu
        .instantiate("controller", false, false)
        .expect("instantiate");
    let mut p = pfmu
        .instantiate("plant", false, false)
        .expect("instantiate");
    initialize(&mut c, &cvars, &owned(cparams)).expect("controller parameters");
    initialize(&mut p, &pvars, &owned(pparams)).expect("plant parameters");
    Loop::new(c, p, &cvars, &pvars, 0.2).expect("wiring")
}

fn owned(params: &[(&str, Value)]) -> Vec<(String, Value)> {
    params
        .iter()
        .map(|(k, v)| ((*k).to_owned(), v.clone()))
        .collect()
}

/// Steps a loop `steps` times and returns every signal it moved, as bits: per step the plant's
/// observation and rewards, its done flag, the controller's command and its epsilon and beta.
pub fn trace<C: Slave, P: Slave>(lp: &mut Loop<C, P>, steps: usize) -> Vec<u64> {
    let mut sig = StepSignals::default();
    let mut bits = Vec::with_capacity(steps * 13);
    for _ in 0..steps {
        lp.step(&mut sig, false).expect("a loop step");
        bits.extend(sig.signals.iter().map(|x| x.to_bits()));
        bits.push(u64::from(sig.done));
        bits.extend(sig.command.iter().map(|x| x.to_bits()));
        bits.extend(lp.schedule().expect("epsilon, beta").map(f64::to_bits));
    }
    bits
}
