//! [`Slave`]: what a co-simulation master needs from an instance, implemented by an imported
//! FMU (`Instance`, feature `import`) and by a model run in process ([`crate::NativeInstance`]).

use crate::error::CallError;

/// How a step ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StepOutcome {
    /// `fmi2OK` or `fmi2Warning`: the step completed.
    Completed,
    /// `fmi2Discard`: the slave asks to end the simulation.
    Discarded,
}

/// A co-simulation slave, addressed by value reference: the lifecycle a master drives, then
/// get, set and step.
pub trait Slave {
    /// `fmi2SetupExperiment` without a tolerance.
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), CallError>;
    /// `fmi2EnterInitializationMode`.
    fn enter_initialization_mode(&mut self) -> Result<(), CallError>;
    /// `fmi2ExitInitializationMode`.
    fn exit_initialization_mode(&mut self) -> Result<(), CallError>;
    /// `fmi2Terminate`.
    fn terminate(&mut self) -> Result<(), CallError>;
    /// `fmi2SetString`.
    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), CallError>;
    /// `fmi2SetReal`.
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError>;
    /// `fmi2GetReal`.
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), CallError>;
    /// `fmi2SetInteger`.
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError>;
    /// `fmi2GetInteger`.
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), CallError>;
    /// `fmi2SetBoolean`.
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError>;
    /// `fmi2GetBoolean`.
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), CallError>;
    /// `fmi2GetString`.
    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, CallError>;
    /// `fmi2GetBooleanStatus(fmi2Terminated)`: after a discarded step, whether the slave asks
    /// to end the simulation.
    fn terminated(&mut self) -> Result<bool, CallError>;
    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`: after a discarded step, the time the slave
    /// actually reached.
    fn last_successful_time(&mut self) -> Result<f64, CallError>;
    /// `fmi2DoStep` from `t` to `t + h`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, CallError>;
    /// `fmi2GetFMUstate` + `fmi2SerializeFMUstate`: a checkpoint as bytes.
    fn save_state(&mut self) -> Result<Vec<u8>, CallError>;
    /// `fmi2DeSerializeFMUstate` + `fmi2SetFMUstate`: back to a checkpoint.
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), CallError>;
}
