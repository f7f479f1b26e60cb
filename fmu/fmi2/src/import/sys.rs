//! Every raw call into a loaded FMU binary, behind safe methods. The soundness argument is the
//! same for all of them, checked once here:
//! - the function pointers were resolved from a `Library` that outlives this `Api` (both are
//!   fields of `Fmu`, and an `Instance` borrows the `Fmu`);
//! - a [`Handle`] is only made by [`Api::instantiate`] from a non-null component and consumed by
//!   [`Api::free_instance`], so every call gets a live component;
//! - a [`StatePtr`] is only made from a state the FMU returned for that component;
//! - slices are passed with their own lengths, and lengths are checked equal before the call.

use std::ffi::{c_char, c_int, c_void, CStr};
use std::path::Path;

use libloading::Library;

use crate::error::ImportError;
use crate::ffi::{Boolean, CallbackFunctions, CallbackLogger, Component, FmuState, Status};

type Comp = Component;
type Vr = *const u32;
type Instantiate = unsafe extern "C" fn(
    *const c_char,
    c_int,
    *const c_char,
    *const c_char,
    *const CallbackFunctions,
    Boolean,
    Boolean,
) -> Comp;
type Free = unsafe extern "C" fn(Comp);
type Setup = unsafe extern "C" fn(Comp, Boolean, f64, f64, Boolean, f64) -> c_int;
type Unary = unsafe extern "C" fn(Comp) -> c_int;
type GetR = unsafe extern "C" fn(Comp, Vr, usize, *mut f64) -> c_int;
type GetI = unsafe extern "C" fn(Comp, Vr, usize, *mut c_int) -> c_int;
type GetS = unsafe extern "C" fn(Comp, Vr, usize, *mut *const c_char) -> c_int;
type SetR = unsafe extern "C" fn(Comp, Vr, usize, *const f64) -> c_int;
type SetI = unsafe extern "C" fn(Comp, Vr, usize, *const c_int) -> c_int;
type SetS = unsafe extern "C" fn(Comp, Vr, usize, *const *const c_char) -> c_int;
type GetState = unsafe extern "C" fn(Comp, *mut FmuState) -> c_int;
type SetState = unsafe extern "C" fn(Comp, FmuState) -> c_int;
type Size = unsafe extern "C" fn(Comp, FmuState, *mut usize) -> c_int;
type Serialize = unsafe extern "C" fn(Comp, FmuState, *mut c_char, usize) -> c_int;
type Deserialize = unsafe extern "C" fn(Comp, *const c_char, usize, *mut FmuState) -> c_int;
type DoStep = unsafe extern "C" fn(Comp, f64, f64, Boolean) -> c_int;
type BoolStatus = unsafe extern "C" fn(Comp, c_int, *mut Boolean) -> c_int;
type RealStatus = unsafe extern "C" fn(Comp, c_int, *mut f64) -> c_int;

/// Functions of the common and co-simulation API that must all be exported (as fmpy demands).
const REQUIRED: &[&str] = &[
    "fmi2GetTypesPlatform",
    "fmi2GetVersion",
    "fmi2SetDebugLogging",
    "fmi2Instantiate",
    "fmi2FreeInstance",
    "fmi2SetupExperiment",
    "fmi2EnterInitializationMode",
    "fmi2ExitInitializationMode",
    "fmi2Terminate",
    "fmi2Reset",
    "fmi2GetReal",
    "fmi2GetInteger",
    "fmi2GetBoolean",
    "fmi2GetString",
    "fmi2SetReal",
    "fmi2SetInteger",
    "fmi2SetBoolean",
    "fmi2SetString",
    "fmi2GetFMUstate",
    "fmi2SetFMUstate",
    "fmi2FreeFMUstate",
    "fmi2SerializedFMUstateSize",
    "fmi2SerializeFMUstate",
    "fmi2DeSerializeFMUstate",
    "fmi2GetDirectionalDerivative",
    "fmi2SetRealInputDerivatives",
    "fmi2GetRealOutputDerivatives",
    "fmi2DoStep",
    "fmi2CancelStep",
    "fmi2GetStatus",
    "fmi2GetRealStatus",
    "fmi2GetIntegerStatus",
    "fmi2GetBooleanStatus",
    "fmi2GetStringStatus",
];

/// The receiving end of the C shim (`csrc/logger_shim.c`).
pub(super) type Forward =
    extern "C" fn(*mut c_void, *const c_char, c_int, *const c_char, *const c_char);

extern "C" {
    fn naodrl_fmi2_logger(
        env: *mut c_void,
        instance: *const c_char,
        status: c_int,
        category: *const c_char,
        format: *const c_char,
        ...
    );
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// The logger shim as an `fmi2CallbackLogger`.
pub(super) fn shim_logger() -> CallbackLogger {
    naodrl_fmi2_logger
}

/// The C allocator, for FMUs that use the master's memory callbacks.
pub(super) fn allocators() -> (
    crate::ffi::CallbackAllocateMemory,
    crate::ffi::CallbackFreeMemory,
) {
    (calloc, free)
}

/// Opens a shared library.
pub(super) fn open(path: &Path) -> Result<Library, ImportError> {
    // SAFETY: loading runs the library's initialisers; an FMU binary is trusted code that the
    // user chose to load, as with any plug-in.
    unsafe { Library::new(path) }.map_err(|source| ImportError::Library {
        path: path.to_path_buf(),
        source,
    })
}

/// A live component of one instance.
#[derive(Debug)]
pub(super) struct Handle(Comp);

/// A state the FMU returned for a component.
#[derive(Debug)]
pub(super) struct StatePtr(FmuState);

/// The resolved function pointers.
#[derive(Debug, Clone, Copy)]
pub(super) struct Api {
    instantiate: Instantiate,
    free_instance: Free,
    setup_experiment: Setup,
    enter_init: Unary,
    exit_init: Unary,
    terminate: Unary,
    reset: Unary,
    get_real: GetR,
    get_integer: GetI,
    get_boolean: GetI,
    get_string: GetS,
    set_real: SetR,
    set_integer: SetI,
    set_boolean: SetI,
    set_string: SetS,
    get_state: GetState,
    set_state: SetState,
    free_state: GetState,
    state_size: Size,
    serialize: Serialize,
    deserialize: Deserialize,
    do_step: DoStep,
    get_boolean_status: BoolStatus,
    get_real_status: RealStatus,
}

fn sym<T: Copy>(lib: &Library, name: &'static str) -> Result<T, ImportError> {
    let mut z = Vec::with_capacity(name.len() + 1);
    z.extend_from_slice(name.as_bytes());
    z.push(0);
    // SAFETY: `T` is the fmi2 function type of `name` as the standard declares it; the pointer
    // is copied out and used only while the library stays loaded (see the module docs).
    unsafe { lib.get::<T>(&z).map(|s| *s) }.map_err(|source| ImportError::Symbol { name, source })
}

#[inline]
fn st(raw: c_int) -> Status {
    Status::from_raw(raw)
}

impl Api {
    /// Resolves every required function.
    pub(super) fn load(lib: &Library) -> Result<Api, ImportError> {
        for name in REQUIRED {
            sym::<unsafe extern "C" fn()>(lib, name)?;
        }
        Ok(Api {
            instantiate: sym(lib, "fmi2Instantiate")?,
            free_instance: sym(lib, "fmi2FreeInstance")?,
            setup_experiment: sym(lib, "fmi2SetupExperiment")?,
            enter_init: sym(lib, "fmi2EnterInitializationMode")?,
            exit_init: sym(lib, "fmi2ExitInitializationMode")?,
            terminate: sym(lib, "fmi2Terminate")?,
            reset: sym(lib, "fmi2Reset")?,
            get_real: sym(lib, "fmi2GetReal")?,
            get_integer: sym(lib, "fmi2GetInteger")?,
            get_boolean: sym(lib, "fmi2GetBoolean")?,
            get_string: sym(lib, "fmi2GetString")?,
            set_real: sym(lib, "fmi2SetReal")?,
            set_integer: sym(lib, "fmi2SetInteger")?,
            set_boolean: sym(lib, "fmi2SetBoolean")?,
            set_string: sym(lib, "fmi2SetString")?,
            get_state: sym(lib, "fmi2GetFMUstate")?,
            set_state: sym(lib, "fmi2SetFMUstate")?,
            free_state: sym(lib, "fmi2FreeFMUstate")?,
            state_size: sym(lib, "fmi2SerializedFMUstateSize")?,
            serialize: sym(lib, "fmi2SerializeFMUstate")?,
            deserialize: sym(lib, "fmi2DeSerializeFMUstate")?,
            do_step: sym(lib, "fmi2DoStep")?,
            get_boolean_status: sym(lib, "fmi2GetBooleanStatus")?,
            get_real_status: sym(lib, "fmi2GetRealStatus")?,
        })
    }

    /// `fmi2Instantiate`; `callbacks` must stay at its address until `free_instance`.
    pub(super) fn instantiate(
        &self,
        name: &CStr,
        guid: &CStr,
        resources: &CStr,
        callbacks: &CallbackFunctions,
        visible: bool,
        logging: bool,
    ) -> Option<Handle> {
        // SAFETY: all strings are NUL terminated and live across the call; the callbacks point
        // at our shim and allocators, and the caller keeps them alive for the instance's life.
        let c = unsafe {
            (self.instantiate)(
                name.as_ptr(),
                crate::ffi::FmiType::CoSimulation as c_int,
                guid.as_ptr(),
                resources.as_ptr(),
                callbacks,
                Boolean::from(visible),
                Boolean::from(logging),
            )
        };
        (!c.is_null()).then_some(Handle(c))
    }

    /// `fmi2FreeInstance`.
    pub(super) fn free_instance(&self, h: Handle) {
        // SAFETY: live handle (module docs), consumed here so it is freed once.
        unsafe { (self.free_instance)(h.0) }
    }

    /// `fmi2SetupExperiment`.
    pub(super) fn setup_experiment(
        &self,
        h: &mut Handle,
        tol: Option<f64>,
        start: f64,
        stop: Option<f64>,
    ) -> Status {
        // SAFETY: live handle; plain values.
        st(unsafe {
            (self.setup_experiment)(
                h.0,
                Boolean::from(tol.is_some()),
                tol.unwrap_or(0.0),
                start,
                Boolean::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        })
    }

    /// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`, `fmi2Terminate`, `fmi2Reset`
    /// (`which` = 0, 1, 2, 3).
    pub(super) fn unary(&self, h: &mut Handle, which: u8) -> Status {
        let f = match which {
            0 => self.enter_init,
            1 => self.exit_init,
            2 => self.terminate,
            _ => self.reset,
        };
        // SAFETY: live handle.
        st(unsafe { f(h.0) })
    }

    /// `fmi2GetReal`.
    #[inline]
    pub(super) fn get_real(&self, h: &mut Handle, vrs: &[u32], out: &mut [f64]) -> Status {
        if vrs.len() != out.len() {
            return Status::Error;
        }
        // SAFETY: live handle; both arrays hold `vrs.len()` elements.
        st(unsafe { (self.get_real)(h.0, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) })
    }

    /// `fmi2GetInteger` (`boolean` selects `fmi2GetBoolean`, same C layout).
    #[inline]
    pub(super) fn get_int(
        &self,
        h: &mut Handle,
        vrs: &[u32],
        out: &mut [c_int],
        boolean: bool,
    ) -> Status {
        if vrs.len() != out.len() {
            return Status::Error;
        }
        let f = if boolean {
            self.get_boolean
        } else {
            self.get_integer
        };
        // SAFETY: live handle; both arrays hold `vrs.len()` elements.
        st(unsafe { f(h.0, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) })
    }

    /// `fmi2SetReal`.
    #[inline]
    pub(super) fn set_real(&self, h: &mut Handle, vrs: &[u32], xs: &[f64]) -> Status {
        if vrs.len() != xs.len() {
            return Status::Error;
        }
        // SAFETY: live handle; both arrays hold `vrs.len()` elements.
        st(unsafe { (self.set_real)(h.0, vrs.as_ptr(), vrs.len(), xs.as_ptr()) })
    }

    /// `fmi2SetInteger` (`boolean` selects `fmi2SetBoolean`).
    #[inline]
    pub(super) fn set_int(
        &self,
        h: &mut Handle,
        vrs: &[u32],
        xs: &[c_int],
        boolean: bool,
    ) -> Status {
        if vrs.len() != xs.len() {
            return Status::Error;
        }
        let f = if boolean {
            self.set_boolean
        } else {
            self.set_integer
        };
        // SAFETY: live handle; both arrays hold `vrs.len()` elements.
        st(unsafe { f(h.0, vrs.as_ptr(), vrs.len(), xs.as_ptr()) })
    }

    /// `fmi2GetString`, copied out at once (the FMU's pointers live until its next call).
    pub(super) fn get_string(&self, h: &mut Handle, vrs: &[u32]) -> (Status, Vec<String>) {
        let mut ptrs = vec![std::ptr::null::<c_char>(); vrs.len()];
        // SAFETY: live handle; both arrays hold `vrs.len()` elements.
        let s = st(unsafe { (self.get_string)(h.0, vrs.as_ptr(), vrs.len(), ptrs.as_mut_ptr()) });
        if s > Status::Warning {
            return (s, Vec::new());
        }
        let strings = ptrs
            .iter()
            .map(|&p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: the FMU returned NUL-terminated strings valid until its next call,
                    // and they are copied before any other call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect();
        (s, strings)
    }

    /// `fmi2SetString`.
    pub(super) fn set_string(&self, h: &mut Handle, vrs: &[u32], xs: &[&CStr]) -> Status {
        if vrs.len() != xs.len() {
            return Status::Error;
        }
        let ptrs: Vec<*const c_char> = xs.iter().map(|s| s.as_ptr()).collect();
        // SAFETY: live handle; arrays of `vrs.len()` elements; strings live across the call.
        st(unsafe { (self.set_string)(h.0, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) })
    }

    /// `fmi2DoStep`.
    #[inline]
    pub(super) fn do_step(&self, h: &mut Handle, t: f64, dt: f64, no_prior: bool) -> Status {
        // SAFETY: live handle; plain values.
        st(unsafe { (self.do_step)(h.0, t, dt, Boolean::from(no_prior)) })
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`.
    pub(super) fn terminated(&self, h: &mut Handle) -> (Status, bool) {
        let mut v: Boolean = 0;
        // SAFETY: live handle; `v` is a valid out pointer.
        let s = st(unsafe {
            (self.get_boolean_status)(h.0, crate::ffi::status_kind::TERMINATED, &mut v)
        });
        (s, v != 0)
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`.
    pub(super) fn last_successful_time(&self, h: &mut Handle) -> (Status, f64) {
        let mut v = f64::NAN;
        // SAFETY: live handle; `v` is a valid out pointer.
        let s = st(unsafe {
            (self.get_real_status)(h.0, crate::ffi::status_kind::LAST_SUCCESSFUL_TIME, &mut v)
        });
        (s, v)
    }

    /// `fmi2GetFMUstate` into a new state.
    pub(super) fn get_state(&self, h: &mut Handle) -> (Status, Option<StatePtr>) {
        let mut p: FmuState = std::ptr::null_mut();
        // SAFETY: live handle; `p` starts null so the FMU allocates a new state.
        let s = st(unsafe { (self.get_state)(h.0, &mut p) });
        (s, (!p.is_null()).then_some(StatePtr(p)))
    }

    /// `fmi2SetFMUstate`.
    pub(super) fn set_state(&self, h: &mut Handle, state: &StatePtr) -> Status {
        // SAFETY: live handle; the state came from this component.
        st(unsafe { (self.set_state)(h.0, state.0) })
    }

    /// `fmi2FreeFMUstate`.
    pub(super) fn free_state(&self, h: &mut Handle, state: StatePtr) -> Status {
        let mut p = state.0;
        // SAFETY: live handle; the state came from this component and is consumed here.
        st(unsafe { (self.free_state)(h.0, &mut p) })
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub(super) fn serialize(&self, h: &mut Handle, state: &StatePtr) -> (Status, Vec<u8>) {
        let mut n = 0usize;
        // SAFETY: live handle and state; `n` is a valid out pointer.
        let s = st(unsafe { (self.state_size)(h.0, state.0, &mut n) });
        if s > Status::Warning {
            return (s, Vec::new());
        }
        let mut buf = vec![0u8; n];
        // SAFETY: live handle and state; `buf` holds `n` bytes.
        let s = st(unsafe { (self.serialize)(h.0, state.0, buf.as_mut_ptr().cast(), n) });
        (s, buf)
    }

    /// `fmi2DeSerializeFMUstate` into a new state.
    pub(super) fn deserialize(&self, h: &mut Handle, bytes: &[u8]) -> (Status, Option<StatePtr>) {
        let mut p: FmuState = std::ptr::null_mut();
        // SAFETY: live handle; `bytes` holds `bytes.len()` bytes; `p` starts null.
        let s = st(unsafe { (self.deserialize)(h.0, bytes.as_ptr().cast(), bytes.len(), &mut p) });
        (s, (!p.is_null()).then_some(StatePtr(p)))
    }
}

/// Copies a string the shim passes (null reads as empty).
pub(super) fn text(p: *const c_char) -> String {
    if p.is_null() {
        return String::new();
    }
    // SAFETY: the shim passes NUL-terminated strings valid during the callback.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

/// Recovers the collector from the shim's context pointer.
pub(super) fn collector<'a, T>(ctx: *mut c_void) -> Option<&'a T> {
    // SAFETY: `ctx` is the address of the collector inside the instance's boxed environment,
    // which lives until after `fmi2FreeInstance`, the last moment the FMU may log.
    unsafe { ctx.cast::<T>().as_ref() }
}
