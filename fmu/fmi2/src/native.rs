//! [`NativeInstance`]: a [`Model`] driven in process through the same glue as the exported
//! FMU (state machine, validation, FMU states), minus the C ABI.

use std::ffi::CString;
use std::path::Path;
use std::sync::{Arc, Mutex, PoisonError};

use crate::error::{CallError, LogMessage};
use crate::ffi::Status;
use crate::glue::{Component, Snapshot};
use crate::model::{LogSink, Model};
use crate::slave::{Slave, StepOutcome};
use crate::state::{Call, Phase};

/// Collects the glue's messages for the next error.
struct Collect(Arc<Mutex<Vec<LogMessage>>>);

impl LogSink for Collect {
    fn log(&self, status: Status, category: &str, message: &str) {
        let msg = LogMessage {
            status,
            category: category.to_owned(),
            message: message.to_owned(),
        };
        self.0
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .push(msg);
    }
}

/// One instance of `M` in this process, with the API of an imported FMU instance.
pub struct NativeInstance<M: Model> {
    glue: Component<M>,
    log: Arc<Mutex<Vec<LogMessage>>>,
}

impl<M: Model> std::fmt::Debug for NativeInstance<M> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NativeInstance")
            .field("name", &self.glue.name)
            .field("phase", &self.glue.phase())
            .finish()
    }
}

impl<M: Model> NativeInstance<M> {
    /// `fmi2Instantiate` with the model's own GUID; `resources` plays `fmuResourceLocation`.
    pub fn new(name: &str, resources: Option<&Path>) -> Result<NativeInstance<M>, CallError> {
        let log = Arc::new(Mutex::new(Vec::new()));
        let sink = Box::new(Collect(Arc::clone(&log)));
        match Component::new(
            name,
            &M::info().guid,
            resources.map(Path::to_path_buf),
            false,
            sink,
        ) {
            Ok(glue) => Ok(NativeInstance { glue, log }),
            Err(_) => Err(CallError::new(
                Call::Instantiate,
                Status::Error,
                Self::drain(&log),
            )),
        }
    }

    fn drain(log: &Mutex<Vec<LogMessage>>) -> Vec<LogMessage> {
        std::mem::take(&mut *log.lock().unwrap_or_else(PoisonError::into_inner))
    }

    #[inline]
    fn ok(&self, call: Call, status: Status) -> Result<(), CallError> {
        if status <= Status::Warning {
            Ok(())
        } else {
            Err(CallError::new(call, status, Self::drain(&self.log)))
        }
    }

    /// Every message logged since the last error.
    pub fn take_log(&mut self) -> Vec<LogMessage> {
        Self::drain(&self.log)
    }

    /// The state-machine phase.
    pub fn phase(&self) -> Phase {
        self.glue.phase()
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        let s = self.glue.setup_experiment(start, stop);
        self.ok(Call::SetupExperiment, s)
    }
    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        let s = self.glue.enter_initialization_mode();
        self.ok(Call::EnterInitializationMode, s)
    }
    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        let s = self.glue.exit_initialization_mode();
        self.ok(Call::ExitInitializationMode, s)
    }
    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), CallError> {
        let s = self.glue.terminate();
        self.ok(Call::Terminate, s)
    }
    /// `fmi2Reset`.
    pub fn reset(&mut self) -> Result<(), CallError> {
        let s = self.glue.reset();
        self.ok(Call::Reset, s)
    }
    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), CallError> {
        let owned: Result<Vec<CString>, _> = values.iter().map(|v| CString::new(*v)).collect();
        let Ok(owned) = owned else {
            return Err(CallError::new(Call::SetString, Status::Error, Vec::new()));
        };
        let refs: Vec<&std::ffi::CStr> = owned.iter().map(CString::as_c_str).collect();
        let s = self.check_len(Call::SetString, vrs.len(), refs.len())?;
        let s = if s {
            self.glue.set_strings(vrs, &refs)
        } else {
            Status::Error
        };
        self.ok(Call::SetString, s)
    }
    /// `fmi2GetString`.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, CallError> {
        let mut out = Vec::with_capacity(vrs.len());
        let s = self.glue.get_with(Call::GetString, |v| {
            for &r in vrs {
                out.push(v.get_cstr(r)?.to_string_lossy().into_owned());
            }
            Ok(())
        });
        self.ok(Call::GetString, s).map(|()| out)
    }
    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub fn terminate_requested(&self) -> bool {
        self.glue.terminate_requested()
    }
    /// `fmi2GetFMUstate`.
    pub fn get_state(&mut self) -> Result<Snapshot, CallError> {
        self.glue
            .get_state()
            .map_err(|s| CallError::new(Call::GetFmuState, s, Self::drain(&self.log)))
    }
    /// `fmi2SetFMUstate`.
    pub fn set_state(&mut self, state: &Snapshot) -> Result<(), CallError> {
        let s = self.glue.set_state(state);
        self.ok(Call::SetFmuState, s)
    }
    /// `fmi2SerializeFMUstate`.
    pub fn serialize(&self, state: &Snapshot) -> Result<Vec<u8>, CallError> {
        self.glue
            .serialize(state)
            .map_err(|s| CallError::new(Call::SerializeFmuState, s, Self::drain(&self.log)))
    }
    /// `fmi2DeSerializeFMUstate`.
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot, CallError> {
        self.glue
            .deserialize(bytes)
            .map_err(|s| CallError::new(Call::DeSerializeFmuState, s, Self::drain(&self.log)))
    }

    /// `Ok(true)` when the lengths agree; logs and errs otherwise.
    #[inline]
    fn check_len(&self, call: Call, a: usize, b: usize) -> Result<bool, CallError> {
        if a == b {
            return Ok(true);
        }
        let s = self.glue.fail(
            call,
            Status::Error,
            &format!("{a} value references but {b} values"),
        );
        self.ok(call, s).map(|()| false)
    }
}

impl<M: Model> Slave for NativeInstance<M> {
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        NativeInstance::setup_experiment(self, start, stop)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        NativeInstance::enter_initialization_mode(self)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        NativeInstance::exit_initialization_mode(self)
    }
    fn terminate(&mut self) -> Result<(), CallError> {
        NativeInstance::terminate(self)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), CallError> {
        NativeInstance::set_string(self, vrs, values)
    }
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        self.check_len(Call::SetReal, vrs.len(), values.len())?;
        let s = self.glue.set_reals(vrs, values);
        self.ok(Call::SetReal, s)
    }
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), CallError> {
        self.check_len(Call::GetReal, vrs.len(), out.len())?;
        let s = self.glue.get_reals(vrs, out);
        self.ok(Call::GetReal, s)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        self.check_len(Call::SetInteger, vrs.len(), values.len())?;
        let s = self.glue.set_integers(vrs, values);
        self.ok(Call::SetInteger, s)
    }
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), CallError> {
        self.check_len(Call::GetInteger, vrs.len(), out.len())?;
        let s = self.glue.get_integers(vrs, out);
        self.ok(Call::GetInteger, s)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        self.check_len(Call::SetBoolean, vrs.len(), values.len())?;
        let s = self.glue.set_booleans(vrs, |i| values[i]);
        self.ok(Call::SetBoolean, s)
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), CallError> {
        self.check_len(Call::GetBoolean, vrs.len(), out.len())?;
        let s = self.glue.get_booleans(vrs, |i, b| out[i] = b);
        self.ok(Call::GetBoolean, s)
    }
    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, CallError> {
        NativeInstance::get_string(self, vrs)
    }
    fn terminated(&mut self) -> Result<bool, CallError> {
        Ok(self.glue.terminate_requested())
    }
    fn last_successful_time(&mut self) -> Result<f64, CallError> {
        Ok(self.glue.time())
    }
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, CallError> {
        match self.glue.do_step(t, h) {
            Status::Discard => Ok(StepOutcome::Discarded),
            s => self.ok(Call::DoStep, s).map(|()| StepOutcome::Completed),
        }
    }
    fn save_state(&mut self) -> Result<Vec<u8>, CallError> {
        let snap = self.get_state()?;
        self.serialize(&snap)
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), CallError> {
        let snap = self.deserialize(bytes)?;
        self.set_state(&snap)
    }
}
