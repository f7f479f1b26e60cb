//! The logic behind every fmi2 function, in safe Rust: [`Component`] holds one instance of a
//! [`Model`], its [`Values`] and its [`Phase`], checks each call against the state machine and
//! validates arguments before the model sees them. The C export and the native adapter both
//! drive it, so the two behave identically.

use std::ffi::CStr;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

use crate::ffi::Status;
use crate::log::Logger;
use crate::model::{Environment, LogSink, Model, StepError};
use crate::state::{Call, Phase};
use crate::values::Values;

/// Time comparisons accept this relative difference (masters compute times in floating point).
pub(crate) const TIME_TOLERANCE: f64 = 1e-9;

const STATE_MAGIC: &[u8; 8] = b"NDRLFMI2";

/// A saved instance (the target of an `fmi2FMUstate` pointer).
#[derive(Debug, Clone)]
pub struct Snapshot {
    phase: Phase,
    time: f64,
    terminate_requested: bool,
    values: Values,
    model: Option<Vec<u8>>,
}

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
                &format!("invalid start time {start} or stop time {stop:?}"),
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
                    "currentCommunicationPoint {t} differs from the instance time {}",
                    self.time
                ),
            );
        }
        if !(h > 0.0 && h.is_finite()) {
            return self.fail(
                call,
                Status::Error,
                &format!("communicationStepSize {h} must be positive"),
            );
        }
        if !M::CAPABILITIES.variable_step_size {
            match self.fixed_step {
                Some(fixed) if !close(h, fixed) => {
                    return self.fail(
                        call,
                        Status::Error,
                        &format!(
                            "communicationStepSize {h} differs from the first step {fixed}: \
                             this model needs a fixed step \
                             (canHandleVariableCommunicationStepSize=false)"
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
                    &format!("step to {} passes stopTime {stop}", t + h),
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
                        self.time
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

    /// Shared prologue of the setters: state check and the "initialized" flag.
    #[inline]
    pub(crate) fn set_with(
        &mut self,
        call: Call,
        f: impl FnOnce(&mut Values, bool) -> Result<(), String>,
    ) -> Status {
        if let Err(s) = self.check(call) {
            return s;
        }
        let initialized = self.phase.initialized();
        match f(&mut self.values, initialized) {
            Ok(()) => {
                // What the preview was built from has changed.
                self.preview = None;
                Status::Ok
            }
            Err(e) => self.fail(call, Status::Error, &e),
        }
    }

    /// Shared prologue of the getters.
    #[inline]
    pub(crate) fn get_with(
        &mut self,
        call: Call,
        f: impl FnOnce(&Values) -> Result<(), String>,
    ) -> Status {
        if let Err(s) = self.check(call) {
            return s;
        }
        if let Err(s) = self.preview_outputs(call) {
            return s;
        }
        match f(&self.values) {
            Ok(()) => Status::Ok,
            Err(e) => self.fail(call, Status::Error, &e),
        }
    }

    /// `fmi2SetReal`: a non-finite input is stored and answered with `fmi2Warning`.
    pub(crate) fn set_reals(&mut self, vrs: &[u32], xs: &[f64]) -> Status {
        let mut warning = None;
        let status = self.set_with(Call::SetReal, |v, init| {
            warning = v.set_reals_checked(vrs, xs, init)?;
            Ok(())
        });
        match warning {
            Some(w) if status == Status::Ok => self.fail(Call::SetReal, Status::Warning, &w),
            _ => status,
        }
    }
    pub(crate) fn set_integers(&mut self, vrs: &[u32], xs: &[i32]) -> Status {
        self.set_with(Call::SetInteger, |v, init| {
            v.set_integers_checked(vrs, xs, init)
        })
    }
    pub(crate) fn set_booleans(&mut self, vrs: &[u32], xs: impl Fn(usize) -> bool) -> Status {
        self.set_with(Call::SetBoolean, |v, init| {
            v.set_booleans_checked(vrs, xs, init)
        })
    }
    pub(crate) fn set_strings(&mut self, vrs: &[u32], xs: &[&CStr]) -> Status {
        self.set_with(Call::SetString, |v, init| {
            v.set_strings_checked(vrs, xs, init)
        })
    }
    pub(crate) fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        self.get_with(Call::GetReal, |v| v.get_reals(vrs, out))
    }
    pub(crate) fn get_integers(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get_with(Call::GetInteger, |v| v.get_integers(vrs, out))
    }
    pub(crate) fn get_booleans(&mut self, vrs: &[u32], put: impl FnMut(usize, bool)) -> Status {
        self.get_with(Call::GetBoolean, |v| v.get_booleans(vrs, put))
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub(crate) fn terminate_requested(&self) -> bool {
        self.terminate_requested
    }

    fn no_state(&self, call: Call) -> Option<Status> {
        let caps = M::CAPABILITIES;
        let serializing = matches!(
            call,
            Call::SerializeFmuState | Call::DeSerializeFmuState | Call::SerializedFmuStateSize
        );
        if !caps.get_and_set_state {
            return Some(self.fail(
                call,
                Status::Error,
                "not allowed: the model does not support FMU states (canGetAndSetFMUstate=false)",
            ));
        }
        if serializing && !caps.serialize_state {
            return Some(self.fail(
                call,
                Status::Error,
                "not allowed: the model cannot serialize FMU states (canSerializeFMUstate=false)",
            ));
        }
        self.check(call).err()
    }

    pub(crate) fn get_state(&mut self) -> Result<Snapshot, Status> {
        let call = Call::GetFmuState;
        if let Some(s) = self.no_state(call) {
            return Err(s);
        }
        let model = match self.guarded(|c| c.model.as_ref().map(M::save).transpose()) {
            Ok(m) => m,
            Err(e) => return Err(self.fail(call, Status::Error, &e)),
        };
        Ok(Snapshot {
            phase: self.phase,
            time: self.time,
            terminate_requested: self.terminate_requested,
            values: self.values.clone(),
            model,
        })
    }

    pub(crate) fn set_state(&mut self, snap: &Snapshot) -> Status {
        let call = Call::SetFmuState;
        if let Some(s) = self.no_state(call) {
            return s;
        }
        // A live model is restored in place (it may keep what is not part of its state);
        // otherwise one is built from the bytes. A failed restore leaves the old model.
        let model = self.guarded(|c| match (&snap.model, c.model.take()) {
            (Some(bytes), Some(mut m)) => {
                let env = c.env();
                let restored = m.restore(&snap.values, &env, bytes);
                c.model = Some(m);
                restored.map(|()| c.model.take())
            }
            (Some(bytes), None) => M::load(&snap.values, &c.env(), bytes).map(Some),
            (None, m) => {
                c.model = m;
                Ok(None)
            }
        });
        match model {
            Ok(model) => {
                self.model = model;
                self.phase = snap.phase;
                self.time = snap.time;
                self.terminate_requested = snap.terminate_requested;
                self.values = snap.values.clone();
                Status::Ok
            }
            Err(e) => self.fail(call, Status::Error, &e),
        }
    }

    pub(crate) fn serialize(&self, snap: &Snapshot) -> Result<Vec<u8>, Status> {
        if let Some(s) = self.no_state(Call::SerializeFmuState) {
            return Err(s);
        }
        let guid = M::info().guid;
        let mut out = Vec::with_capacity(64);
        out.extend_from_slice(STATE_MAGIC);
        out.extend_from_slice(&(guid.len() as u64).to_le_bytes());
        out.extend_from_slice(guid.as_bytes());
        out.push(snap.phase.to_byte());
        out.push(u8::from(snap.terminate_requested));
        out.extend_from_slice(&snap.time.to_le_bytes());
        snap.values.write_bytes(&mut out);
        match &snap.model {
            Some(m) => {
                out.push(1);
                out.extend_from_slice(&(m.len() as u64).to_le_bytes());
                out.extend_from_slice(m);
            }
            None => out.push(0),
        }
        Ok(out)
    }

    pub(crate) fn deserialize(&self, bytes: &[u8]) -> Result<Snapshot, Status> {
        let call = Call::DeSerializeFmuState;
        if let Some(s) = self.no_state(call) {
            return Err(s);
        }
        self.parse_state(bytes)
            .map_err(|e| self.fail(call, Status::Error, &e))
    }

    fn parse_state(&self, mut input: &[u8]) -> Result<Snapshot, String> {
        fn take<'a>(input: &mut &'a [u8], n: usize) -> Result<&'a [u8], String> {
            if input.len() < n {
                return Err("the serialized state is truncated".into());
            }
            let (head, tail) = input.split_at(n);
            *input = tail;
            Ok(head)
        }
        fn len(input: &mut &[u8]) -> Result<usize, String> {
            let b: [u8; 8] = take(input, 8)?.try_into().map_err(|_| "bad length")?;
            usize::try_from(u64::from_le_bytes(b)).map_err(|_| "length too large".into())
        }
        if take(&mut input, 8)? != STATE_MAGIC {
            return Err("the bytes are not a serialized state of this glue".into());
        }
        let n = len(&mut input)?;
        let guid = take(&mut input, n)?;
        if guid != M::info().guid.as_bytes() {
            return Err("the serialized state belongs to another model (GUID differs)".into());
        }
        let phase = Phase::from_byte(take(&mut input, 1)?[0]).ok_or("bad phase byte")?;
        let terminate_requested = take(&mut input, 1)?[0] != 0;
        let time = f64::from_le_bytes(take(&mut input, 8)?.try_into().map_err(|_| "bad time")?);
        let mut values = self.values.clone();
        values.read_bytes(&mut input)?;
        let model = match take(&mut input, 1)?[0] {
            0 => None,
            _ => {
                let n = len(&mut input)?;
                Some(take(&mut input, n)?.to_vec())
            }
        };
        if !input.is_empty() {
            return Err(format!(
                "{} trailing bytes after the serialized state",
                input.len()
            ));
        }
        Ok(Snapshot {
            phase,
            time,
            terminate_requested,
            values,
            model,
        })
    }
}

/// Applies the FMU's own start values, if its resources carry them (see `defaults`).
fn own_starts(values: &mut Values, resource_dir: Option<&std::path::Path>) -> Result<(), String> {
    let Some(path) = resource_dir
        .map(|d| d.join(crate::START_VALUES_FILE))
        .filter(|p| p.is_file())
    else {
        return Ok(());
    };
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    crate::defaults::apply(values, &text)
}

/// Turns an `fmuResourceLocation` URI (`file:///a/b%20c`, `file:/a/b`, `file://localhost/a`)
/// into a path; `None` for anything else.
pub fn resource_path(uri: &str) -> Option<PathBuf> {
    let rest = uri.strip_prefix("file:")?;
    let rest = if let Some(r) = rest.strip_prefix("//") {
        // authority: empty or localhost
        let slash = r.find('/')?;
        let (host, path) = r.split_at(slash);
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return None;
        }
        path
    } else {
        rest
    };
    if !rest.starts_with('/') {
        return None;
    }
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    use std::os::unix::ffi::OsStringExt;
    Some(PathBuf::from(std::ffi::OsString::from_vec(out)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_uris_of_every_form_decode() {
        let want = Some(PathBuf::from("/tmp/a b/resources"));
        assert_eq!(resource_path("file:///tmp/a%20b/resources"), want);
        assert_eq!(resource_path("file:/tmp/a%20b/resources"), want);
        assert_eq!(resource_path("file://localhost/tmp/a%20b/resources"), want);
        assert_eq!(resource_path("file://server/x"), None);
        assert_eq!(resource_path("http://x/y"), None);
        assert_eq!(resource_path("file:///bad%2"), None);
        assert_eq!(resource_path("file:relative"), None);
    }

    #[test]
    fn times_compare_with_a_tolerance() {
        assert!(close(0.1 + 0.2, 0.3));
        assert!(close(1e6 + 1e-4, 1e6));
        assert!(!close(1.0, 1.0 + 1e-6));
    }
}
