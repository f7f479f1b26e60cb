//! The importer: [`Fmu::load`] unzips an `.fmu` into a private temporary folder, reads its
//! model description and loads its binary; [`Fmu::instantiate`] gives an [`Instance`] that
//! borrows the `Fmu`, so it cannot outlive the loaded library.

mod sys;

use std::ffi::{c_char, c_int, c_void, CString};
use std::fs::File;
use std::path::Path;
use std::sync::{Mutex, PoisonError};

use libloading::Library;

use crate::error::{CallError, ImportError, LogMessage};
use crate::ffi::{CallbackFunctions, Status};
use crate::md_read::ModelDescription;
use crate::package::binary_path;
use crate::slave::{Slave, StepOutcome};
use crate::state::Call;

/// A loaded FMU. Dropping it unloads the binary and removes the unpacked folder.
pub struct Fmu {
    api: sys::Api,
    // Field order matters: the library is unloaded before the folder is removed.
    _library: Library,
    description: ModelDescription,
    resource_uri: CString,
    dir: tempfile::TempDir,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field("model", &self.description.model_name)
            .field("dir", &self.dir.path())
            .finish()
    }
}

/// `file://` URI of a directory, with bytes outside the unreserved set percent-escaped.
fn file_uri(path: &Path) -> String {
    use std::os::unix::ffi::OsStrExt;
    let mut uri = String::from("file://");
    for &b in path.as_os_str().as_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            uri.push(char::from(b));
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

impl Fmu {
    /// Unpacks and loads an FMI 2.0 co-simulation FMU.
    pub fn load(path: &Path) -> Result<Fmu, ImportError> {
        let io = |p: &Path| {
            let p = p.to_path_buf();
            move |source| ImportError::Io { path: p, source }
        };
        let dir = tempfile::Builder::new()
            .prefix("naodrl-fmu-")
            .tempdir()
            .map_err(io(path))?;
        let file = File::open(path).map_err(io(path))?;
        let unzip = |source| ImportError::Unzip {
            path: path.to_path_buf(),
            source,
        };
        zip::ZipArchive::new(file)
            .and_then(|mut z| z.extract(dir.path()))
            .map_err(unzip)?;
        let md_path = dir.path().join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md_path).map_err(io(&md_path))?;
        let description = ModelDescription::parse(&xml).map_err(ImportError::ModelDescription)?;
        if description.fmi_version != "2.0" {
            return Err(ImportError::Unsupported(format!(
                "fmiVersion is {}",
                description.fmi_version
            )));
        }
        let Some(cs) = &description.co_simulation else {
            return Err(ImportError::Unsupported("no CoSimulation element".into()));
        };
        let binary = binary_path(dir.path(), &cs.model_identifier);
        if !binary.is_file() {
            return Err(ImportError::MissingBinary(binary));
        }
        let library = sys::open(&binary)?;
        let api = sys::Api::load(&library)?;
        let uri = file_uri(&dir.path().join("resources"));
        let resource_uri =
            CString::new(uri).map_err(|_| ImportError::Unsupported("NUL in path".into()))?;
        Ok(Fmu {
            api,
            _library: library,
            description,
            resource_uri,
            dir,
        })
    }

    /// The parsed model description.
    pub fn model_description(&self) -> &ModelDescription {
        &self.description
    }

    /// The folder the FMU was unpacked into (removed when the `Fmu` drops).
    pub fn unpacked_dir(&self) -> &Path {
        self.dir.path()
    }

    /// The value reference of the variable called `name`.
    pub fn value_reference(&self, name: &str) -> Result<u32, ImportError> {
        self.description
            .variable(name)
            .map(|v| v.value_reference)
            .ok_or_else(|| ImportError::UnknownVariable(name.to_owned()))
    }

    /// `fmi2Instantiate` as co-simulation slave.
    pub fn instantiate(
        &self,
        name: &str,
        visible: bool,
        logging: bool,
    ) -> Result<Instance<'_>, CallError> {
        let err = |messages| CallError::new(Call::Instantiate, Status::Error, messages);
        let mut env = Box::new(Env {
            header: EnvHeader {
                forward,
                ctx: std::ptr::null_mut(),
            },
            callbacks: CallbackFunctions {
                logger: None,
                allocate_memory: None,
                free_memory: None,
                step_finished: None,
                component_environment: std::ptr::null_mut(),
            },
            log: Mutex::new(Vec::new()),
        });
        env.header.ctx = std::ptr::addr_of!(env.log) as *mut c_void;
        let (alloc, free) = sys::allocators();
        env.callbacks = CallbackFunctions {
            logger: Some(sys::shim_logger()),
            allocate_memory: Some(alloc),
            free_memory: Some(free),
            step_finished: None,
            component_environment: std::ptr::addr_of_mut!(env.header).cast(),
        };
        let name_c = CString::new(name).map_err(|_| err(Vec::new()))?;
        let guid = CString::new(self.description.guid.as_str()).map_err(|_| err(Vec::new()))?;
        match self.api.instantiate(
            &name_c,
            &guid,
            &self.resource_uri,
            &env.callbacks,
            visible,
            logging,
        ) {
            Some(handle) => Ok(Instance {
                fmu: self,
                handle: Some(handle),
                env,
                states: Vec::new(),
                scratch: Vec::new(),
                may_restore: false,
            }),
            None => Err(err(drain(&env.log))),
        }
    }
}

/// What the shim sees behind the component environment pointer (`naodrl_fmi2_log_env`).
#[repr(C)]
struct EnvHeader {
    forward: sys::Forward,
    ctx: *mut c_void,
}

/// The per-instance environment, boxed so its address is stable for the FMU.
struct Env {
    header: EnvHeader,
    callbacks: CallbackFunctions,
    log: Mutex<Vec<LogMessage>>,
}

extern "C" fn forward(
    ctx: *mut c_void,
    _instance: *const c_char,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        if let Some(log) = sys::collector::<Mutex<Vec<LogMessage>>>(ctx) {
            let msg = LogMessage {
                status: Status::from_raw(status),
                category: sys::text(category),
                message: sys::text(message),
            };
            log.lock().unwrap_or_else(PoisonError::into_inner).push(msg);
        }
    });
}

fn drain(log: &Mutex<Vec<LogMessage>>) -> Vec<LogMessage> {
    std::mem::take(&mut *log.lock().unwrap_or_else(PoisonError::into_inner))
}

/// A saved FMU state of one [`Instance`] (freed by [`Instance::free_state`] or with the instance).
#[derive(Debug, PartialEq, Eq)]
pub struct StateHandle {
    index: usize,
    owner: usize,
}

/// One instantiated co-simulation slave of an [`Fmu`].
pub struct Instance<'fmu> {
    fmu: &'fmu Fmu,
    handle: Option<sys::Handle>,
    env: Box<Env>,
    states: Vec<Option<sys::StatePtr>>,
    scratch: Vec<c_int>,
    /// The caller has taken or set an FMU state, so it may go back to an earlier point:
    /// `fmi2DoStep` then passes `noSetFMUStatePriorToCurrentPoint = false`, as the standard asks.
    may_restore: bool,
}

impl std::fmt::Debug for Instance<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("model", &self.fmu.description.model_name)
            .finish()
    }
}

// SAFETY: FMI 2.0 allows an instance to be called from any thread as long as calls do not
// overlap, which `&mut self` on every call guarantees; the logger environment is a Mutex.
unsafe impl Send for Instance<'_> {}

macro_rules! handle {
    ($s:ident, $call:expr) => {
        match $s.handle.as_mut() {
            Some(h) => h,
            None => return Err(CallError::new($call, Status::Fatal, Vec::new())),
        }
    };
}

impl<'fmu> Instance<'fmu> {
    /// The FMU this instance belongs to.
    pub fn fmu(&self) -> &'fmu Fmu {
        self.fmu
    }

    #[inline]
    fn ok(&self, call: Call, status: Status) -> Result<(), CallError> {
        if status <= Status::Warning {
            Ok(())
        } else {
            Err(CallError::new(call, status, drain(&self.env.log)))
        }
    }

    /// Every message the FMU logged since the last error.
    pub fn take_log(&mut self) -> Vec<LogMessage> {
        drain(&self.env.log)
    }

    /// The value reference of the variable called `name`.
    pub fn value_reference(&self, name: &str) -> Result<u32, ImportError> {
        self.fmu.value_reference(name)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Result<(), CallError> {
        let api = self.fmu.api;
        let s = api.setup_experiment(handle!(self, Call::SetupExperiment), tolerance, start, stop);
        self.ok(Call::SetupExperiment, s)
    }

    fn unary(&mut self, call: Call, which: u8) -> Result<(), CallError> {
        let api = self.fmu.api;
        let s = api.unary(handle!(self, call), which);
        self.ok(call, s)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        self.unary(Call::EnterInitializationMode, 0)
    }
    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        self.unary(Call::ExitInitializationMode, 1)
    }
    /// `fmi2Terminate`.
    pub fn terminate(&mut self) -> Result<(), CallError> {
        self.unary(Call::Terminate, 2)
    }
    /// `fmi2Reset`.
    pub fn reset(&mut self) -> Result<(), CallError> {
        self.unary(Call::Reset, 3)
    }

    /// `fmi2DoStep` with an explicit `noSetFMUStatePriorToCurrentPoint`.
    pub fn do_step_with(
        &mut self,
        t: f64,
        h: f64,
        no_set_prior: bool,
    ) -> Result<StepOutcome, CallError> {
        let api = self.fmu.api;
        match api.do_step(handle!(self, Call::DoStep), t, h, no_set_prior) {
            Status::Discard => Ok(StepOutcome::Discarded),
            s => self.ok(Call::DoStep, s).map(|()| StepOutcome::Completed),
        }
    }

    /// `fmi2SetString`.
    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), CallError> {
        let owned: Result<Vec<CString>, _> = values.iter().map(|v| CString::new(*v)).collect();
        let owned =
            owned.map_err(|_| CallError::new(Call::SetString, Status::Error, Vec::new()))?;
        let refs: Vec<&std::ffi::CStr> = owned.iter().map(CString::as_c_str).collect();
        let api = self.fmu.api;
        let s = api.set_string(handle!(self, Call::SetString), vrs, &refs);
        self.ok(Call::SetString, s)
    }

    /// `fmi2GetString`.
    pub fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, CallError> {
        let api = self.fmu.api;
        let (s, out) = api.get_string(handle!(self, Call::GetString), vrs);
        self.ok(Call::GetString, s).map(|()| out)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub fn terminate_requested(&mut self) -> Result<bool, CallError> {
        let api = self.fmu.api;
        let (s, v) = api.terminated(handle!(self, Call::GetBooleanStatus));
        self.ok(Call::GetBooleanStatus, s).map(|()| v)
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub fn last_successful_time(&mut self) -> Result<f64, CallError> {
        let api = self.fmu.api;
        let (s, v) = api.last_successful_time(handle!(self, Call::GetRealStatus));
        self.ok(Call::GetRealStatus, s).map(|()| v)
    }

    fn owner(&self) -> usize {
        std::ptr::addr_of!(*self.env) as usize
    }

    fn store(&mut self, p: sys::StatePtr) -> StateHandle {
        let index = match self.states.iter().position(Option::is_none) {
            Some(i) => {
                self.states[i] = Some(p);
                i
            }
            None => {
                self.states.push(Some(p));
                self.states.len() - 1
            }
        };
        StateHandle {
            index,
            owner: self.owner(),
        }
    }

    /// The live handle and the stored state `s`, borrowed together.
    fn with_state(
        &mut self,
        call: Call,
        s: &StateHandle,
    ) -> Result<(&mut sys::Handle, &sys::StatePtr), CallError> {
        let owner = self.owner();
        let Instance { handle, states, .. } = self;
        match (handle.as_mut(), states.get(s.index)) {
            (Some(h), Some(Some(p))) if s.owner == owner => Ok((h, p)),
            _ => Err(CallError::new(call, Status::Error, Vec::new())),
        }
    }

    /// `fmi2GetFMUstate`.
    pub fn get_state(&mut self) -> Result<StateHandle, CallError> {
        self.may_restore = true;
        let api = self.fmu.api;
        let (s, p) = api.get_state(handle!(self, Call::GetFmuState));
        self.ok(Call::GetFmuState, s)?;
        p.map(|p| self.store(p))
            .ok_or_else(|| CallError::new(Call::GetFmuState, Status::Error, Vec::new()))
    }

    /// `fmi2SetFMUstate`.
    pub fn set_state(&mut self, state: &StateHandle) -> Result<(), CallError> {
        let api = self.fmu.api;
        let (h, p) = self.with_state(Call::SetFmuState, state)?;
        let s = api.set_state(h, p);
        self.ok(Call::SetFmuState, s)
    }

    /// `fmi2FreeFMUstate`.
    pub fn free_state(&mut self, state: StateHandle) -> Result<(), CallError> {
        self.with_state(Call::FreeFmuState, &state)?;
        let api = self.fmu.api;
        let p = self.states[state.index].take();
        let h = handle!(self, Call::FreeFmuState);
        let s = p.map_or(Status::Ok, |p| api.free_state(h, p));
        self.ok(Call::FreeFmuState, s)
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub fn serialize(&mut self, state: &StateHandle) -> Result<Vec<u8>, CallError> {
        let api = self.fmu.api;
        let (h, p) = self.with_state(Call::SerializeFmuState, state)?;
        let (s, bytes) = api.serialize(h, p);
        self.ok(Call::SerializeFmuState, s).map(|()| bytes)
    }

    /// `fmi2DeSerializeFMUstate`.
    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<StateHandle, CallError> {
        self.may_restore = true;
        let api = self.fmu.api;
        let (s, p) = api.deserialize(handle!(self, Call::DeSerializeFmuState), bytes);
        self.ok(Call::DeSerializeFmuState, s)?;
        p.map(|p| self.store(p))
            .ok_or_else(|| CallError::new(Call::DeSerializeFmuState, Status::Error, Vec::new()))
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        let api = self.fmu.api;
        if let Some(mut h) = self.handle.take() {
            for p in self.states.drain(..).flatten() {
                api.free_state(&mut h, p);
            }
            api.free_instance(h);
        }
    }
}

impl Slave for Instance<'_> {
    fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), CallError> {
        Instance::setup_experiment(self, None, start, stop)
    }
    fn enter_initialization_mode(&mut self) -> Result<(), CallError> {
        Instance::enter_initialization_mode(self)
    }
    fn exit_initialization_mode(&mut self) -> Result<(), CallError> {
        Instance::exit_initialization_mode(self)
    }
    fn terminate(&mut self) -> Result<(), CallError> {
        Instance::terminate(self)
    }
    fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), CallError> {
        Instance::set_string(self, vrs, values)
    }
    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), CallError> {
        let api = self.fmu.api;
        let s = api.set_real(handle!(self, Call::SetReal), vrs, values);
        self.ok(Call::SetReal, s)
    }
    #[inline]
    fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), CallError> {
        let api = self.fmu.api;
        let s = api.get_real(handle!(self, Call::GetReal), vrs, out);
        self.ok(Call::GetReal, s)
    }
    #[inline]
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<(), CallError> {
        let api = self.fmu.api;
        let s = api.set_int(handle!(self, Call::SetInteger), vrs, values, false);
        self.ok(Call::SetInteger, s)
    }
    #[inline]
    fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Result<(), CallError> {
        let api = self.fmu.api;
        let s = api.get_int(handle!(self, Call::GetInteger), vrs, out, false);
        self.ok(Call::GetInteger, s)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Result<(), CallError> {
        let mut buf = std::mem::take(&mut self.scratch);
        buf.clear();
        buf.extend(values.iter().map(|&b| c_int::from(b)));
        let api = self.fmu.api;
        let s = match self.handle.as_mut() {
            Some(h) => api.set_int(h, vrs, &buf, true),
            None => Status::Fatal,
        };
        self.scratch = buf;
        self.ok(Call::SetBoolean, s)
    }
    fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Result<(), CallError> {
        let mut buf = std::mem::take(&mut self.scratch);
        buf.clear();
        buf.resize(out.len(), 0);
        let api = self.fmu.api;
        let s = match self.handle.as_mut() {
            Some(h) => api.get_int(h, vrs, &mut buf, true),
            None => Status::Fatal,
        };
        for (o, &b) in out.iter_mut().zip(&buf) {
            *o = b != 0;
        }
        self.scratch = buf;
        self.ok(Call::GetBoolean, s)
    }
    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<StepOutcome, CallError> {
        self.do_step_with(t, h, !self.may_restore)
    }
    fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>, CallError> {
        Instance::get_string(self, vrs)
    }
    fn terminated(&mut self) -> Result<bool, CallError> {
        self.terminate_requested()
    }
    fn last_successful_time(&mut self) -> Result<f64, CallError> {
        Instance::last_successful_time(self)
    }
    fn save_state(&mut self) -> Result<Vec<u8>, CallError> {
        let s = self.get_state()?;
        let bytes = self.serialize(&s);
        self.free_state(s)?;
        bytes
    }
    fn restore_state(&mut self, bytes: &[u8]) -> Result<(), CallError> {
        let s = self.deserialize(bytes)?;
        let r = self.set_state(&s);
        self.free_state(s)?;
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_escape_spaces_and_decode_back() {
        let uri = file_uri(Path::new("/tmp/a b/résources"));
        assert_eq!(uri, "file:///tmp/a%20b/r%C3%A9sources");
        assert_eq!(
            crate::glue::resource_path(&uri),
            Some(std::path::PathBuf::from("/tmp/a b/résources"))
        );
    }
}
