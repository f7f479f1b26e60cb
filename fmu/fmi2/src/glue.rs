//! The logic behind every fmi2 function, in safe Rust: [`Component`] holds one instance of a
//! [`Model`], its [`Values`] and its [`Phase`], checks each call against the state machine and
//! validates arguments before the model sees them. The C export and the native adapter both
//! drive it, so the two behave identically.

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use shortest::Shortest;

use crate::ffi::Status;
use crate::log::Logger;
use crate::model::{Environment, LogSink, Model, StepError};
use crate::state::{Call, Phase};
use crate::values::Values;

mod access;
mod fmu_state;
mod resources;

pub use fmu_state::Snapshot;
use resources::own_starts;
pub use resources::resource_path;

/// Time comparisons accept this relative difference (masters compute times in floating point).
pub(crate) const TIME_TOLERANCE: f64 = 1e-9;

/// One instance of `M` behind the FMI state machine.
pub(crate) struct Component<M: Model> {
    pub(crate) name: String,
    resource_dir: Option<PathBuf>,
    sink: Logger,
    phase: Phase,
    pub(crate) values: Values,
    model: Option<M>,
    /// The model built in Initialization Mode so that outputs read there are the true initial
    /// values; dropped when a later set changes what it was built from, kept by
    /// `fmi2ExitInitializationMode` otherwise (so the model is built once in the usual order).
    preview: Option<M>,
    /// The first step size, for a model without variable step sizes.
    fixed_step: Option<f64>,
    time: f64,
    stop_time: Option<f64>,
    terminate_requested: bool,
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> &str {
    p.downcast_ref::<&str>()
        .copied()
        .or_else(|| p.downcast_ref::<String>().map(String::as_str))
        .unwrap_or("(no message)")
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= TIME_TOLERANCE * a.abs().max(b.abs()).max(1.0)
}

impl<M: Model> Component<M> {
    /// A new instance in phase `Instantiated`; `guid` must match the model's.
    pub(crate) fn new(
        name: &str,
        guid: &str,
        resource_dir: Option<PathBuf>,
        logging_on: bool,
        sink: Box<dyn LogSink>,
    ) -> Result<Component<M>, String> {
        let info = M::info();
        if guid != info.guid {
            let msg = format!(
                "fmi2Instantiate: GUID {guid} does not match the model's {}",
                info.guid
            );
            sink.log(Status::Error, "logStatusError", &msg);
            return Err(msg);
        }
        let mut values = Values::new(M::variables()).map_err(|e| {
            let msg = format!("fmi2Instantiate: the variable table is invalid: {e}");
            sink.log(Status::Error, "logStatusError", &msg);
            msg
        })?;
        if let Err(e) = own_starts(&mut values, resource_dir.as_deref()) {
            let msg = format!("fmi2Instantiate: {e}");
            sink.log(Status::Error, "logStatusError", &msg);
            return Err(msg);
        }
        Ok(Component {
            name: name.to_owned(),
            resource_dir,
            sink: Logger::new(sink, logging_on),
            phase: Phase::Instantiated,
            values,
            model: None,
            preview: None,
            fixed_step: None,
            time: 0.0,
            stop_time: None,
            terminate_requested: false,
        })
    }

    pub(crate) fn phase(&self) -> Phase {
        self.phase
    }

    pub(crate) fn time(&self) -> f64 {
        self.time
    }

    /// Logs `call: message` with `status` and returns `status`.
    #[cold]
    pub(crate) fn fail(&self, call: Call, status: Status, message: &str) -> Status {
        let category = if status == Status::Warning {
            "logStatusWarning"
        } else {
            "logStatusError"
        };
        self.sink
            .log(status, category, &format!("{call}: {message}"));
        status
    }

    /// Checks the state machine; `Err` holds the status to return.
    #[inline]
    pub(crate) fn check(&self, call: Call) -> Result<(), Status> {
        if call.allowed_in(self.phase) {
            Ok(())
        } else {
            Err(self.fail(
                call,
                Status::Error,
                &format!("not allowed in phase {}", self.phase.name()),
            ))
        }
    }

    fn env(&self) -> Environment<'_> {
        Environment {
            resource_dir: self.resource_dir.clone(),
            instance_name: &self.name,
            sink: &self.sink,
        }
    }

    /// `fmi2SetDebugLogging` over the categories of `<LogCategories>`.
    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        if let Err(s) = self.check(Call::SetDebugLogging) {
            return s;
        }
        match self.sink.set(on, categories) {
            Ok(()) => Status::Ok,
            Err(e) => self.fail(Call::SetDebugLogging, Status::Error, &e),
        }
    }

    pub(crate) fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Status {
        let call = Call::SetupExperiment;
        if let Err(s) = self.check(call) {
            return s;
        }
        if !start.is_finite() || stop.is_some_and(|t| !t.is_finite() || t < start) {
            return self.fail(
                call,
                Status::Error,
                &format!(
                    "invalid start time {} or stop time {}",
                    Shortest(start),
                    stop.map_or("none".into(), |t| Shortest(t).to_string())
                ),
            );
        }
        self.time = start;
        self.stop_time = stop;
        Status::Ok
    }

    pub(crate) fn enter_initialization_mode(&mut self) -> Status {
        if let Err(s) = self.check(Call::EnterInitializationMode) {
            return s;
        }
        self.phase = Phase::InitializationMode;
        Status::Ok
    }

    /// Runs model code, turning a panic into `Err`.
    fn guarded<T>(&mut self, f: impl FnOnce(&mut Self) -> Result<T, String>) -> Result<T, String> {
        match catch_unwind(AssertUnwindSafe(|| f(self))) {
            Ok(r) => r,
            Err(p) => Err(format!("the model panicked: {}", panic_text(&*p))),
        }
    }

    pub(crate) fn exit_initialization_mode(&mut self) -> Status {
        let call = Call::ExitInitializationMode;
        if let Err(s) = self.check(call) {
            return s;
        }
        let built = match self.preview.take() {
            Some(model) => Ok(model),
            None => self.build(),
        };
        match built {
            Ok(m) => {
                self.model = Some(m);
                self.phase = Phase::StepComplete;
                Status::Ok
            }
            Err(e) => {
                self.phase = Phase::Error;
                self.fail(call, Status::Error, &e)
            }
        }
    }

    /// Builds the model from the values set so far; on success the values hold its initial
    /// outputs.
    fn build(&mut self) -> Result<M, String> {
        self.guarded(|c| {
            let mut values = c.values.clone();
            let model = M::new(&mut values, &c.env())?;
            c.values = values;
            Ok(model)
        })
    }

    /// In Initialization Mode, makes the outputs the model's initial values for the
    /// parameters and inputs set so far (`initial = calculated` outputs are InitialUnknowns).
    fn preview_outputs(&mut self, call: Call) -> Result<(), Status> {
        if self.phase != Phase::InitializationMode || self.preview.is_some() {
            return Ok(());
        }
        match self.build() {
            Ok(model) => {
                self.preview = Some(model);
                Ok(())
            }
            Err(e) => Err(self.fail(
                call,
                Status::Error,
                &format!("the initial outputs cannot be computed yet: {e}"),
            )),
        }
    }

    pub(crate) fn do_step(&mut self, t: f64, h: f64) -> Status {
        let call = Call::DoStep;
        if let Err(s) = self.check(call) {
            return s;
        }
        if !close(t, self.time) {
            return self.fail(
                call,
                Status::Error,
                &format!(
                    "currentCommunicationPoint {} differs from the instance time {}",
                    Shortest(t),
                    Shortest(self.time)
                ),
            );
        }
        if !(h > 0.0 && h.is_finite()) {
            return self.fail(
                call,
                Status::Error,
                &format!("communicationStepSize {} must be positive", Shortest(h)),
            );
        }
        if !M::CAPABILITIES.variable_step_size {
            match self.fixed_step {
                Some(fixed) if !close(h, fixed) => {
                    return self.fail(
                        call,
                        Status::Error,
                        &format!(
                            "communicationStepSize {} differs from the first step {}: \
                             this model needs a fixed step \
                             (canHandleVariableCommunicationStepSize=false)",
                            Shortest(h),
                            Shortest(fixed)
                        ),
                    )
                }
                Some(_) => {}
                None => self.fixed_step = Some(h),
            }
        }
        if let Some(stop) = self.stop_time {
            if t + h > stop && !close(t + h, stop) {
                return self.fail(
                    call,
                    Status::Error,
                    &format!(
                        "step to {} passes stopTime {}",
                        Shortest(t + h),
                        Shortest(stop)
                    ),
                );
            }
        }
        let outcome = match &mut self.model {
            Some(model) => {
                let values = &mut self.values;
                match catch_unwind(AssertUnwindSafe(|| model.do_step(values, t, h))) {
                    Ok(r) => r,
                    Err(p) => Err(StepError::Fail(format!(
                        "the model panicked: {}",
                        panic_text(&*p)
                    ))),
                }
            }
            None => Err(StepError::Fail("no model (internal error)".into())),
        };
        match outcome {
            Ok(()) => {
                self.time = t + h;
                Status::Ok
            }
            Err(StepError::Terminate(why)) => {
                self.time = t + h;
                self.terminate_requested = true;
                self.phase = Phase::StepFailed;
                self.fail(
                    call,
                    Status::Discard,
                    &format!("the model asks to terminate: {why}"),
                )
            }
            Err(StepError::StopAt { at, why }) => {
                self.time = if at.is_finite() {
                    at.clamp(t, t + h)
                } else {
                    t
                };
                self.terminate_requested = true;
                self.phase = Phase::StepFailed;
                self.fail(
                    call,
                    Status::Discard,
                    &format!(
                        "the model stopped at t = {} and asks to terminate: {why}",
                        Shortest(self.time)
                    ),
                )
            }
            Err(StepError::Fail(why)) => {
                self.phase = Phase::Error;
                self.fail(call, Status::Error, &why)
            }
        }
    }

    pub(crate) fn terminate(&mut self) -> Status {
        let call = Call::Terminate;
        if let Err(s) = self.check(call) {
            return s;
        }
        let r = self.guarded(|c| match &mut c.model {
            Some(m) => m.terminate(&c.values),
            None => Ok(()),
        });
        match r {
            Ok(()) => {
                self.phase = Phase::Terminated;
                Status::Ok
            }
            Err(e) => {
                self.phase = Phase::Error;
                self.fail(call, Status::Error, &e)
            }
        }
    }

    pub(crate) fn reset(&mut self) -> Status {
        if let Err(s) = self.check(Call::Reset) {
            return s;
        }
        self.model = None;
        self.preview = None;
        self.fixed_step = None;
        self.phase = Phase::Instantiated;
        self.time = 0.0;
        self.stop_time = None;
        self.terminate_requested = false;
        let reset = self.values.reset();
        match reset.and_then(|()| own_starts(&mut self.values, self.resource_dir.as_deref())) {
            Ok(()) => Status::Ok,
            Err(e) => self.fail(Call::Reset, Status::Error, &e),
        }
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub(crate) fn terminate_requested(&self) -> bool {
        self.terminate_requested
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn times_compare_with_a_tolerance() {
        assert!(close(0.1 + 0.2, 0.3));
        assert!(close(1e6 + 1e-4, 1e6));
        assert!(!close(1.0, 1.0 + 1e-6));
    }
}
