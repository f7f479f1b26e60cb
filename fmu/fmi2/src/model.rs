//! The [`Model`] trait a model crate implements, and the data it returns.

use std::path::PathBuf;

use crate::ffi::Status;
use crate::values::Values;
use crate::variable::Variable;

/// `DefaultExperiment` of the model description.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    /// Start time (s).
    pub start_time: f64,
    /// Stop time (s).
    pub stop_time: f64,
    /// Communication step size (s).
    pub step_size: f64,
}

/// The header of the model description.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ModelInfo {
    /// `modelName`.
    pub name: String,
    /// `modelIdentifier`: the binary's name without extension, e.g. `"NaoPlant"`.
    pub identifier: String,
    /// `guid`, e.g. `"{8c4e810f-3df3-4a00-8276-176fa3c9f000}"`; checked at instantiate.
    pub guid: String,
    /// `description`.
    pub description: String,
    /// `author`.
    pub author: String,
    /// `version`.
    pub version: String,
    /// `generationTool`.
    pub generation_tool: String,
    /// `DefaultExperiment`.
    pub default_experiment: Option<DefaultExperiment>,
}

impl ModelInfo {
    /// The header of one of naodrl's own models: author, version and tool are naodrl's, the
    /// `modelName` is the identifier, and the default experiment is a minute of the 0.2 s
    /// control period that both the plant and the controller step at.
    pub fn naodrl(identifier: &str, guid: &str, description: &str) -> ModelInfo {
        ModelInfo {
            name: identifier.into(),
            identifier: identifier.into(),
            guid: guid.into(),
            description: description.into(),
            author: "naodrl".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            generation_tool: "naodrl".into(),
            default_experiment: Some(DefaultExperiment {
                start_time: 0.0,
                stop_time: 60.0,
                step_size: 0.2,
            }),
        }
    }
}

/// Where the model runs: resources and instance name, and a logger for its constructor.
pub struct Environment<'a> {
    /// The FMU's `resources` folder, decoded from the `fmuResourceLocation` URI.
    pub resource_dir: Option<PathBuf>,
    /// The instance name given at instantiate.
    pub instance_name: &'a str,
    pub(crate) sink: &'a dyn LogSink,
}

impl Environment<'_> {
    /// Sends a message through the master's logger (category `logModel`).
    pub fn log(&self, status: Status, message: &str) {
        self.sink.log(status, "logModel", message);
    }
}

/// What a model's code can do, declared by the model and written to the `<CoSimulation>`
/// element; the glue enforces each flag, so the XML never promises more than the code does.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Capabilities {
    /// `canHandleVariableCommunicationStepSize`: `do_step` takes any positive step. Without
    /// it the glue rejects a step that differs from the first one.
    pub variable_step_size: bool,
    /// `canGetAndSetFMUstate`: the model implements [`Model::save`] and [`Model::load`].
    pub get_and_set_state: bool,
    /// `canSerializeFMUstate`: saved states may be turned into bytes and back (needs
    /// `get_and_set_state`).
    pub serialize_state: bool,
    /// `canBeInstantiatedOnlyOncePerProcess`: the model keeps process-wide state.
    pub only_one_instance_per_process: bool,
}

impl Capabilities {
    /// A fixed-step model without FMU states, which may be instantiated many times.
    pub const MINIMAL: Capabilities = Capabilities {
        variable_step_size: false,
        get_and_set_state: false,
        serialize_state: false,
        only_one_instance_per_process: false,
    };

    /// Any step size, FMU states in memory and as bytes, many instances per process.
    pub const FULL: Capabilities = Capabilities {
        variable_step_size: true,
        get_and_set_state: true,
        serialize_state: true,
        only_one_instance_per_process: false,
    };
}

/// Why a step did not complete.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// The model asks to end the simulation: `fmi2Discard`, and
    /// `fmi2GetBooleanStatus(fmi2Terminated)` answers true.
    Terminate(String),
    /// The model could not pass time `at` inside the step (an event it stops at) and asks to
    /// end the simulation: `fmi2Discard`, and `fmi2GetRealStatus(fmi2LastSuccessfulTime)`
    /// answers `at`.
    StopAt {
        /// The time reached, within the step.
        at: f64,
        /// Why.
        why: String,
    },
    /// The step failed: `fmi2Error`; only reset or free are useful afterwards.
    Fail(String),
}

/// A model behind the FMI glue. The glue owns the [`Values`]; the model reads its parameters and
/// inputs there and writes its outputs there. Optional capabilities default to "not allowed".
pub trait Model: Sized + Send + 'static {
    /// The model description header.
    fn info() -> ModelInfo;

    /// The variable table (served by the glue and written to `modelDescription.xml`).
    fn variables() -> Vec<Variable>;

    /// Builds the model at `fmi2ExitInitializationMode` from the parameters in `values`; it also
    /// writes the outputs' initial values (`initial = calculated`) there.
    fn new(values: &mut Values, env: &Environment) -> Result<Self, String>;

    /// Advances from `time` to `time + step`: reads inputs from `values`, writes outputs.
    fn do_step(&mut self, values: &mut Values, time: f64, step: f64) -> Result<(), StepError>;

    /// Called at `fmi2Terminate`.
    fn terminate(&mut self, _values: &Values) -> Result<(), String> {
        Ok(())
    }

    /// What the model can do ([`Capabilities::MINIMAL`] unless it says more).
    const CAPABILITIES: Capabilities = Capabilities::MINIMAL;

    /// The model's internal state as bytes (the glue saves the [`Values`] itself).
    fn save(&self) -> Result<Vec<u8>, String> {
        Err("saving the model state is not supported by this model".into())
    }

    /// Rebuilds a model from [`Model::save`]'s bytes.
    fn load(_values: &Values, _env: &Environment, _bytes: &[u8]) -> Result<Self, String> {
        Err("loading a model state is not supported by this model".into())
    }

    /// Restores [`Model::save`]'s bytes into this live model (`fmi2SetFMUstate` on an
    /// instance that has one). The default rebuilds it with [`Model::load`]; a model that
    /// holds something that is not part of its state (a network session) keeps it. On
    /// error the model must be left as it was.
    fn restore(&mut self, values: &Values, env: &Environment, bytes: &[u8]) -> Result<(), String> {
        *self = Self::load(values, env, bytes)?;
        Ok(())
    }
}

/// Receives the glue's log messages (the C logger for an exported FMU, a buffer natively).
pub(crate) trait LogSink: Send {
    fn log(&self, status: Status, category: &str, message: &str);
}
