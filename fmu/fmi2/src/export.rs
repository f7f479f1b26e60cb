//! The C side of an exported FMU: one generic function per fmi2 function, which
//! [`export_fmu!`](crate::export_fmu) turns into `#[no_mangle] extern "C"` symbols.
//!
//! Every function catches panics, checks its pointers before it reads them, and turns misuse
//! into `fmi2Error` plus a logged message. The functions are `unsafe` because they trust the
//! master for what cannot be checked: that non-null pointers point at as many elements as the
//! counts say, and that the component pointer came from `fmi2Instantiate` of this FMU.
#![allow(clippy::missing_safety_doc)]

use std::collections::HashSet;
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::ffi::{self, Boolean, CallbackFunctions, CallbackLogger, Component, FmuState, Status};
use crate::glue::{resource_path, Component as Glue, Snapshot};
use crate::model::{LogSink, Model};
use crate::state::Call;

/// The logger as the master gave it, plus the instance name as a C string.
struct CLogger {
    logger: Option<CallbackLogger>,
    env: *mut c_void,
    name: CString,
}

// SAFETY: the environment pointer is only handed back to the master's logger, which the
// standard requires to accept calls from whatever thread drives the instance.
unsafe impl Send for CLogger {}

impl LogSink for CLogger {
    fn log(&self, status: Status, category: &str, message: &str) {
        let Some(logger) = self.logger else { return };
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        let category = CString::new(category).unwrap_or_default();
        // SAFETY: the logger is the master's function; every string is NUL terminated and
        // lives across the call; the message is passed as an argument of "%s", never as format.
        unsafe {
            logger(
                self.env,
                self.name.as_ptr(),
                status as c_int,
                category.as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

/// What an `fmi2Component` points at.
pub struct Exported<M: Model> {
    glue: Glue<M>,
    states: HashSet<usize>,
}

fn guard(f: impl FnOnce() -> Status) -> Status {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(Status::Error)
}

unsafe fn cstr<'a>(p: *const c_char) -> Option<&'a CStr> {
    // SAFETY: the caller passes a NUL-terminated string or null.
    (!p.is_null()).then(|| unsafe { CStr::from_ptr(p) })
}

/// A slice from a master's pointer and count; `None` for null with a non-zero count.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    match (n, p.is_null()) {
        (0, _) => Some(&[]),
        (_, true) => None,
        // SAFETY: the master guarantees `n` elements behind a non-null `p`.
        _ => Some(unsafe { std::slice::from_raw_parts(p, n) }),
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    match (n, p.is_null()) {
        (0, _) => Some(&mut []),
        (_, true) => None,
        // SAFETY: as for `slice`, and the master does not alias the output array.
        _ => Some(unsafe { std::slice::from_raw_parts_mut(p, n) }),
    }
}

/// Runs `f` on the instance behind `c`; null gives `fmi2Error`.
unsafe fn with<M: Model>(c: Component, f: impl FnOnce(&mut Exported<M>) -> Status) -> Status {
    if c.is_null() {
        return Status::Error;
    }
    // SAFETY: a non-null component came from `instantiate::<M>` and is not yet freed; the
    // standard forbids concurrent calls on one instance.
    let inst = unsafe { &mut *(c as *mut Exported<M>) };
    guard(|| f(inst))
}

fn null(inst: &Exported<impl Model>, call: Call, what: &str) -> Status {
    inst.glue
        .fail(call, Status::Error, &format!("{what} is a null pointer"))
}

/// `fmi2GetTypesPlatform`.
pub fn types_platform() -> *const c_char {
    ffi::TYPES_PLATFORM.as_ptr()
}

/// `fmi2GetVersion`.
pub fn version() -> *const c_char {
    ffi::VERSION.as_ptr()
}

/// `fmi2Instantiate`.
pub unsafe fn instantiate<M: Model>(
    name: *const c_char,
    fmu_type: c_int,
    guid: *const c_char,
    resources: *const c_char,
    functions: *const CallbackFunctions,
    _visible: Boolean,
    logging_on: Boolean,
) -> Component {
    let run = || -> Option<Component> {
        // SAFETY: the callbacks struct is valid during this call; it is copied here.
        let callbacks = unsafe { functions.as_ref() }.copied();
        let (logger, env) = callbacks.map_or((None, std::ptr::null_mut()), |c| {
            (c.logger, c.component_environment)
        });
        // SAFETY: strings from the master are NUL terminated or null.
        let name_c = unsafe { cstr(name) }
            .map(CStr::to_owned)
            .unwrap_or_default();
        let sink = CLogger {
            logger,
            env,
            name: name_c.clone(),
        };
        let name = name_c.to_string_lossy().into_owned();
        if fmu_type != ffi::FmiType::CoSimulation as c_int {
            sink.log(
                Status::Error,
                "logStatusError",
                "fmi2Instantiate: this FMU supports only fmi2CoSimulation",
            );
            return None;
        }
        // SAFETY: as above.
        let guid = unsafe { cstr(guid) }
            .and_then(|g| g.to_str().ok())
            .unwrap_or("");
        // SAFETY: as above.
        let dir = unsafe { cstr(resources) }
            .and_then(|r| r.to_str().ok())
            .and_then(resource_path);
        let glue = Glue::<M>::new(&name, guid, dir, logging_on != 0, Box::new(sink)).ok()?;
        Some(Box::into_raw(Box::new(Exported {
            glue,
            states: HashSet::new(),
        })) as Component)
    };
    catch_unwind(AssertUnwindSafe(run))
        .ok()
        .flatten()
        .unwrap_or(std::ptr::null_mut())
}

/// `fmi2FreeInstance`.
pub unsafe fn free_instance<M: Model>(c: Component) {
    if c.is_null() {
        return;
    }
    // SAFETY: `c` came from `instantiate::<M>` (Box::into_raw) and the master frees it once.
    let inst = unsafe { Box::from_raw(c as *mut Exported<M>) };
    let _ = catch_unwind(AssertUnwindSafe(move || {
        for s in &inst.states {
            // SAFETY: every registered pointer came from Box::into_raw of a Snapshot.
            drop(unsafe { Box::from_raw(*s as *mut Snapshot) });
        }
        drop(inst);
    }));
}

/// `fmi2SetDebugLogging`: off, every category (`n = 0`), or the listed ones.
pub unsafe fn set_debug_logging<M: Model>(
    c: Component,
    on: Boolean,
    n: usize,
    cats: *const *const c_char,
) -> Status {
    // SAFETY: forwarded from the master; the array and each string are checked for null.
    unsafe {
        with::<M>(c, |i| {
            let names: Option<Vec<&str>> = slice(cats, n).and_then(|ptrs| {
                ptrs.iter()
                    .map(|&p| cstr(p).and_then(|s| s.to_str().ok()))
                    .collect()
            });
            match names {
                Some(names) => i.glue.set_debug_logging(on != 0, &names),
                None => null(i, Call::SetDebugLogging, "a category name"),
            }
        })
    }
}

/// `fmi2SetupExperiment`.
pub unsafe fn setup_experiment<M: Model>(
    c: Component,
    _tol_def: Boolean,
    _tol: f64,
    start: f64,
    stop_def: Boolean,
    stop: f64,
) -> Status {
    // SAFETY: forwarded from the master.
    unsafe {
        with::<M>(c, |i| {
            i.glue
                .setup_experiment(start, (stop_def != 0).then_some(stop))
        })
    }
}

/// `fmi2EnterInitializationMode`.
pub unsafe fn enter_initialization_mode<M: Model>(c: Component) -> Status {
    // SAFETY: forwarded from the master.
    unsafe { with::<M>(c, |i| i.glue.enter_initialization_mode()) }
}

/// `fmi2ExitInitializationMode`.
pub unsafe fn exit_initialization_mode<M: Model>(c: Component) -> Status {
    // SAFETY: forwarded from the master.
    unsafe { with::<M>(c, |i| i.glue.exit_initialization_mode()) }
}

/// `fmi2Terminate`.
pub unsafe fn terminate<M: Model>(c: Component) -> Status {
    // SAFETY: forwarded from the master.
    unsafe { with::<M>(c, |i| i.glue.terminate()) }
}

/// `fmi2Reset`.
pub unsafe fn reset<M: Model>(c: Component) -> Status {
    // SAFETY: forwarded from the master.
    unsafe { with::<M>(c, |i| i.glue.reset()) }
}

macro_rules! array_io {
    ($(#[$doc:meta] $fn:ident, $call:expr, $t:ty, $ptr:ident, $slicer:ident, |$g:ident, $v:ident, $x:ident| $body:expr;)*) => {$(
        #[$doc]
        pub unsafe fn $fn<M: Model>(c: Component, vr: *const u32, n: usize, value: *$ptr $t) -> Status {
            // SAFETY: forwarded from the master; the arrays are checked for null below.
            unsafe {
                with::<M>(c, |i| match (slice(vr, n), $slicer(value, n)) {
                    (Some($v), Some($x)) => {
                        let $g = &mut i.glue;
                        $body
                    }
                    (None, _) => null(i, $call, "the value reference array"),
                    (_, None) => null(i, $call, "the value array"),
                })
            }
        }
    )*};
}

array_io! {
    /// `fmi2GetReal`.
    get_real, Call::GetReal, f64, mut, slice_mut, |g, v, x| g.get_reals(v, x);
    /// `fmi2GetInteger`.
    get_integer, Call::GetInteger, c_int, mut, slice_mut, |g, v, x| g.get_integers(v, x);
    /// `fmi2GetBoolean`.
    get_boolean, Call::GetBoolean, Boolean, mut, slice_mut, |g, v, x| g.get_booleans(v, |k, b| x[k] = Boolean::from(b));
    /// `fmi2SetReal`.
    set_real, Call::SetReal, f64, const, slice, |g, v, x| g.set_reals(v, x);
    /// `fmi2SetInteger`.
    set_integer, Call::SetInteger, c_int, const, slice, |g, v, x| g.set_integers(v, x);
    /// `fmi2SetBoolean`.
    set_boolean, Call::SetBoolean, Boolean, const, slice, |g, v, x| g.set_booleans(v, |k| x[k] != 0);
}

/// `fmi2GetString`: the pointers stay valid until the next call on this instance.
pub unsafe fn get_string<M: Model>(
    c: Component,
    vr: *const u32,
    n: usize,
    value: *mut *const c_char,
) -> Status {
    // SAFETY: forwarded from the master; arrays checked for null.
    unsafe {
        with::<M>(c, |i| match (slice(vr, n), slice_mut(value, n)) {
            (Some(v), Some(out)) => i.glue.get_with(Call::GetString, |vals| {
                for (&r, o) in v.iter().zip(out.iter_mut()) {
                    *o = vals.get_cstr(r)?.as_ptr();
                }
                Ok(())
            }),
            (None, _) => null(i, Call::GetString, "the value reference array"),
            (_, None) => null(i, Call::GetString, "the value array"),
        })
    }
}

/// `fmi2SetString`.
pub unsafe fn set_string<M: Model>(
    c: Component,
    vr: *const u32,
    n: usize,
    value: *const *const c_char,
) -> Status {
    // SAFETY: forwarded from the master; arrays and each string checked for null.
    unsafe {
        with::<M>(c, |i| match (slice(vr, n), slice(value, n)) {
            (Some(v), Some(ptrs)) => {
                let strings: Option<Vec<&CStr>> = ptrs.iter().map(|&p| cstr(p)).collect();
                match strings {
                    Some(s) => i.glue.set_strings(v, &s),
                    None => null(i, Call::SetString, "a string of the value array"),
                }
            }
            (None, _) => null(i, Call::SetString, "the value reference array"),
            (_, None) => null(i, Call::SetString, "the value array"),
        })
    }
}

/// `fmi2GetFMUstate`: allocates a state, or overwrites `*state` if it is one of ours.
pub unsafe fn get_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    // SAFETY: forwarded from the master; `state` checked for null.
    unsafe {
        with::<M>(c, |i| {
            let Some(slot) = state.as_mut() else {
                return null(i, Call::GetFmuState, "FMUstate");
            };
            match i.glue.get_state() {
                Ok(snap) => store(i, slot, snap),
                Err(s) => s,
            }
        })
    }
}

/// Puts `snap` in the master's `*slot`: over the state already there if it is one of ours,
/// else in a new allocation that the instance registers.
fn store(i: &mut Exported<impl Model>, slot: &mut FmuState, snap: Snapshot) -> Status {
    if !slot.is_null() && i.states.contains(&(*slot as usize)) {
        // SAFETY: a registered pointer is a live Box<Snapshot> of this instance.
        unsafe { *(*slot as *mut Snapshot) = snap };
    } else {
        *slot = Box::into_raw(Box::new(snap)) as FmuState;
        i.states.insert(*slot as usize);
    }
    Status::Ok
}

fn known(i: &Exported<impl Model>, call: Call, s: FmuState) -> Result<&Snapshot, Status> {
    if s.is_null() || !i.states.contains(&(s as usize)) {
        return Err(i.glue.fail(
            call,
            Status::Error,
            "the FMUstate is null or not one of this instance",
        ));
    }
    // SAFETY: registered pointers are live boxed Snapshots owned by this instance.
    Ok(unsafe { &*(s as *const Snapshot) })
}

/// `fmi2SetFMUstate`.
pub unsafe fn set_fmu_state<M: Model>(c: Component, state: FmuState) -> Status {
    // SAFETY: forwarded from the master.
    unsafe {
        with::<M>(c, |i| match known(i, Call::SetFmuState, state) {
            Ok(snap) => {
                let snap = snap.clone();
                i.glue.set_state(&snap)
            }
            Err(s) => s,
        })
    }
}

/// `fmi2FreeFMUstate`: null is a no-op; `*state` is set to null.
pub unsafe fn free_fmu_state<M: Model>(c: Component, state: *mut FmuState) -> Status {
    // SAFETY: forwarded from the master; `state` checked for null.
    unsafe {
        with::<M>(c, |i| {
            let Some(slot) = state.as_mut() else {
                return Status::Ok;
            };
            if slot.is_null() {
                return Status::Ok;
            }
            if !i.states.remove(&(*slot as usize)) {
                return i.glue.fail(
                    Call::FreeFmuState,
                    Status::Error,
                    "the FMUstate is not one of this instance",
                );
            }
            // SAFETY: it was registered, so it is a live Box<Snapshot>; now unregistered.
            drop(Box::from_raw(*slot as *mut Snapshot));
            *slot = std::ptr::null_mut();
            Status::Ok
        })
    }
}

/// `fmi2SerializedFMUstateSize`.
pub unsafe fn serialized_fmu_state_size<M: Model>(
    c: Component,
    state: FmuState,
    size: *mut usize,
) -> Status {
    // SAFETY: forwarded from the master; `size` checked for null.
    unsafe {
        with::<M>(c, |i| {
            let call = Call::SerializedFmuStateSize;
            let bytes = match known(i, call, state).and_then(|s| i.glue.serialize(s)) {
                Ok(b) => b,
                Err(s) => return s,
            };
            match size.as_mut() {
                Some(out) => {
                    *out = bytes.len();
                    Status::Ok
                }
                None => null(i, call, "size"),
            }
        })
    }
}

/// `fmi2SerializeFMUstate`.
pub unsafe fn serialize_fmu_state<M: Model>(
    c: Component,
    state: FmuState,
    out: *mut ffi::Byte,
    size: usize,
) -> Status {
    // SAFETY: forwarded from the master; `out` checked for null.
    unsafe {
        with::<M>(c, |i| {
            let call = Call::SerializeFmuState;
            let bytes = match known(i, call, state).and_then(|s| i.glue.serialize(s)) {
                Ok(b) => b,
                Err(s) => return s,
            };
            if bytes.len() != size {
                return i.glue.fail(
                    call,
                    Status::Error,
                    &format!(
                        "size {size} differs from the serialized size {}",
                        bytes.len()
                    ),
                );
            }
            match slice_mut(out.cast::<u8>(), size) {
                Some(dst) => {
                    dst.copy_from_slice(&bytes);
                    Status::Ok
                }
                None => null(i, call, "serializedState"),
            }
        })
    }
}

/// `fmi2DeSerializeFMUstate`.
pub unsafe fn deserialize_fmu_state<M: Model>(
    c: Component,
    bytes: *const ffi::Byte,
    size: usize,
    state: *mut FmuState,
) -> Status {
    // SAFETY: forwarded from the master; pointers checked for null.
    unsafe {
        with::<M>(c, |i| {
            let call = Call::DeSerializeFmuState;
            let (Some(src), Some(slot)) = (slice(bytes.cast::<u8>(), size), state.as_mut()) else {
                return null(i, call, "serializedState or FMUstate");
            };
            match i.glue.deserialize(src) {
                Ok(snap) => store(i, slot, snap),
                Err(s) => s,
            }
        })
    }
}

/// A function this FMU does not provide (directional derivatives, input/output derivatives,
/// asynchronous steps, Model Exchange): `fmi2Error` with a message naming it.
pub unsafe fn not_supported<M: Model>(c: Component, call: Call) -> Status {
    // SAFETY: forwarded from the master.
    unsafe {
        with::<M>(c, |i| match i.glue.check(call) {
            Err(s) => s,
            Ok(()) => i.glue.fail(
                call,
                Status::Error,
                "not allowed: this FMU does not provide this function",
            ),
        })
    }
}

/// `fmi2DoStep`.
pub unsafe fn do_step<M: Model>(c: Component, t: f64, h: f64, _no_prior: Boolean) -> Status {
    // SAFETY: forwarded from the master.
    unsafe { with::<M>(c, |i| i.glue.do_step(t, h)) }
}

/// `fmi2GetStatus`: there are no asynchronous steps, so `fmi2Discard`.
pub unsafe fn get_status<M: Model>(c: Component, _kind: c_int, _value: *mut c_int) -> Status {
    // SAFETY: forwarded from the master.
    unsafe {
        with::<M>(c, |i| {
            i.glue
                .check(Call::GetStatus)
                .err()
                .unwrap_or(Status::Discard)
        })
    }
}

/// `fmi2GetRealStatus`: answers `fmi2LastSuccessfulTime`.
pub unsafe fn get_real_status<M: Model>(c: Component, kind: c_int, value: *mut f64) -> Status {
    let answered = kind == ffi::status_kind::LAST_SUCCESSFUL_TIME;
    // SAFETY: forwarded from the master.
    unsafe { status::<M, _>(c, Call::GetRealStatus, answered, value, |i| i.glue.time()) }
}

/// `fmi2GetBooleanStatus`: answers `fmi2Terminated`.
pub unsafe fn get_boolean_status<M: Model>(
    c: Component,
    kind: c_int,
    value: *mut Boolean,
) -> Status {
    let answered = kind == ffi::status_kind::TERMINATED;
    // SAFETY: forwarded from the master.
    unsafe {
        status::<M, _>(c, Call::GetBooleanStatus, answered, value, |i| {
            Boolean::from(i.glue.terminate_requested())
        })
    }
}

/// A status query `call` that answers with `read` when the kind asked for is the one it
/// answers (`answered`), and with `fmi2Discard` otherwise.
unsafe fn status<M: Model, T>(
    c: Component,
    call: Call,
    answered: bool,
    value: *mut T,
    read: impl FnOnce(&Exported<M>) -> T,
) -> Status {
    // SAFETY: forwarded from the master; `value` checked for null.
    unsafe {
        with::<M>(c, |i| {
            if let Err(s) = i.glue.check(call) {
                return s;
            }
            match (value.as_mut(), answered) {
                (None, _) => null(i, call, "value"),
                (Some(v), true) => {
                    *v = read(i);
                    Status::Ok
                }
                (Some(_), false) => Status::Discard,
            }
        })
    }
}

/// `fmi2GetIntegerStatus` and `fmi2GetStringStatus`: no such status kinds, `fmi2Discard`.
pub unsafe fn get_other_status<M: Model>(c: Component, call: Call) -> Status {
    // SAFETY: forwarded from the master.
    unsafe { with::<M>(c, |i| i.glue.check(call).err().unwrap_or(Status::Discard)) }
}
