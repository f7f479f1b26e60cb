//! The C types of the FMI 2.0 API (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`).
//!
//! Only plain data and function-pointer types live here; no function of this module is unsafe to
//! name, only to call.

use std::ffi::{c_char, c_double, c_int, c_uint, c_void};

/// `fmi2Component`: the opaque instance pointer.
pub type Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the master's opaque pointer handed back to the logger.
pub type ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: an opaque pointer to a saved instance state.
pub type FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;
/// `fmi2Real`.
pub type Real = c_double;
/// `fmi2Integer`.
pub type Integer = c_int;
/// `fmi2Boolean` (`fmi2True` = 1, `fmi2False` = 0).
pub type Boolean = c_int;
/// `fmi2String`.
pub type FmiString = *const c_char;
/// `fmi2Byte`.
pub type Byte = c_char;

/// `fmi2True`.
pub const TRUE: Boolean = 1;
/// `fmi2False`.
pub const FALSE: Boolean = 0;

/// The value of `fmi2GetTypesPlatform()`.
pub const TYPES_PLATFORM: &std::ffi::CStr = c"default";
/// The value of `fmi2GetVersion()`.
pub const VERSION: &std::ffi::CStr = c"2.0";

/// `fmi2Status`, ordered by severity.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Status {
    /// `fmi2OK`.
    Ok = 0,
    /// `fmi2Warning`.
    Warning = 1,
    /// `fmi2Discard`.
    Discard = 2,
    /// `fmi2Error`.
    Error = 3,
    /// `fmi2Fatal`.
    Fatal = 4,
    /// `fmi2Pending`.
    Pending = 5,
}

impl Status {
    /// Decodes a raw status as an FMU returns it; unknown codes count as `Fatal`.
    pub fn from_raw(raw: c_int) -> Status {
        match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            5 => Status::Pending,
            _ => Status::Fatal,
        }
    }

    /// The name used in the standard, e.g. `"fmi2Error"`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "fmi2OK",
            Status::Warning => "fmi2Warning",
            Status::Discard => "fmi2Discard",
            Status::Error => "fmi2Error",
            Status::Fatal => "fmi2Fatal",
            Status::Pending => "fmi2Pending",
        }
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `fmi2Type`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FmiType {
    /// `fmi2ModelExchange`.
    ModelExchange = 0,
    /// `fmi2CoSimulation`.
    CoSimulation = 1,
}

/// `fmi2StatusKind` (raw values).
pub mod status_kind {
    /// `fmi2DoStepStatus`.
    pub const DO_STEP_STATUS: i32 = 0;
    /// `fmi2PendingStatus`.
    pub const PENDING_STATUS: i32 = 1;
    /// `fmi2LastSuccessfulTime`.
    pub const LAST_SUCCESSFUL_TIME: i32 = 2;
    /// `fmi2Terminated`.
    pub const TERMINATED: i32 = 3;
}

/// `fmi2CallbackLogger`: variadic, `printf` style.
pub type CallbackLogger = unsafe extern "C" fn(
    env: ComponentEnvironment,
    instance_name: FmiString,
    status: c_int,
    category: FmiString,
    message: FmiString,
    ...
);
/// `fmi2CallbackAllocateMemory`.
pub type CallbackAllocateMemory = unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type CallbackFreeMemory = unsafe extern "C" fn(obj: *mut c_void);
/// `fmi2StepFinished`.
pub type StepFinished = unsafe extern "C" fn(env: ComponentEnvironment, status: c_int);

/// `fmi2CallbackFunctions`. Valid only during `fmi2Instantiate`: the glue copies it.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct CallbackFunctions {
    /// The logger (may be null).
    pub logger: Option<CallbackLogger>,
    /// The allocator (unused by our FMUs, which allocate in Rust).
    pub allocate_memory: Option<CallbackAllocateMemory>,
    /// The deallocator (unused by our FMUs).
    pub free_memory: Option<CallbackFreeMemory>,
    /// The asynchronous step callback (unused: we never return `fmi2Pending`).
    pub step_finished: Option<StepFinished>,
    /// The master's environment pointer, passed back to the logger.
    pub component_environment: ComponentEnvironment,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_round_trips_and_orders_by_severity() {
        for s in [
            Status::Ok,
            Status::Warning,
            Status::Discard,
            Status::Error,
            Status::Fatal,
            Status::Pending,
        ] {
            assert_eq!(Status::from_raw(s as c_int), s);
        }
        assert_eq!(Status::from_raw(42), Status::Fatal);
        assert!(Status::Warning < Status::Error);
        assert_eq!(Status::Discard.to_string(), "fmi2Discard");
    }

    #[test]
    fn callbacks_have_the_c_layout() {
        assert_eq!(
            std::mem::size_of::<CallbackFunctions>(),
            5 * std::mem::size_of::<*const c_void>()
        );
    }
}
