//! [`export_fmu!`](crate::export_fmu): every fmi2 symbol, one line each, for one [`Model`](crate::Model).

/// Exports every FMI 2.0 function (common, co-simulation, and the Model Exchange ones, which
/// answer `fmi2Error`) for a type implementing [`Model`](crate::Model). Invoke it once in a
/// `cdylib` crate whose library name is the model identifier.
///
/// ```ignore
/// fmi2::export_fmu!(my_crate::MyModel);
/// ```
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        const _: () = {
            use ::std::ffi::{c_char, c_int, c_void};
            use $crate::export as e;
            use $crate::ffi::{
                Boolean as B, CallbackFunctions, Component as C, FmuState as S, Status as St,
            };
            use $crate::Call;
            type M = $model;
            type Vr = *const u32;

            #[no_mangle]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                e::types_platform()
            }
            #[no_mangle]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                e::version()
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: C,
                on: B,
                n: usize,
                k: *const *const c_char,
            ) -> St {
                e::set_debug_logging::<M>(c, on, n, k)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Instantiate(
                n: *const c_char,
                t: c_int,
                g: *const c_char,
                r: *const c_char,
                f: *const CallbackFunctions,
                v: B,
                l: B,
            ) -> C {
                e::instantiate::<M>(n, t, g, r, f, v, l)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeInstance(c: C) {
                e::free_instance::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: C,
                td: B,
                t: f64,
                s: f64,
                sd: B,
                st: f64,
            ) -> St {
                e::setup_experiment::<M>(c, td, t, s, sd, st)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: C) -> St {
                e::enter_initialization_mode::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: C) -> St {
                e::exit_initialization_mode::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Terminate(c: C) -> St {
                e::terminate::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2Reset(c: C) -> St {
                e::reset::<M>(c)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetReal(c: C, r: Vr, n: usize, v: *mut f64) -> St {
                e::get_real::<M>(c, r, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetInteger(c: C, r: Vr, n: usize, v: *mut c_int) -> St {
                e::get_integer::<M>(c, r, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBoolean(c: C, r: Vr, n: usize, v: *mut B) -> St {
                e::get_boolean::<M>(c, r, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetString(
                c: C,
                r: Vr,
                n: usize,
                v: *mut *const c_char,
            ) -> St {
                e::get_string::<M>(c, r, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetReal(c: C, r: Vr, n: usize, v: *const f64) -> St {
                e::set_real::<M>(c, r, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetInteger(c: C, r: Vr, n: usize, v: *const c_int) -> St {
                e::set_integer::<M>(c, r, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetBoolean(c: C, r: Vr, n: usize, v: *const B) -> St {
                e::set_boolean::<M>(c, r, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetString(
                c: C,
                r: Vr,
                n: usize,
                v: *const *const c_char,
            ) -> St {
                e::set_string::<M>(c, r, n, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetFMUstate(c: C, s: *mut S) -> St {
                e::get_fmu_state::<M>(c, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetFMUstate(c: C, s: S) -> St {
                e::set_fmu_state::<M>(c, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2FreeFMUstate(c: C, s: *mut S) -> St {
                e::free_fmu_state::<M>(c, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: C, s: S, z: *mut usize) -> St {
                e::serialized_fmu_state_size::<M>(c, s, z)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: C,
                s: S,
                b: *mut c_char,
                z: usize,
            ) -> St {
                e::serialize_fmu_state::<M>(c, s, b, z)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: C,
                b: *const c_char,
                z: usize,
                s: *mut S,
            ) -> St {
                e::deserialize_fmu_state::<M>(c, b, z, s)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: C,
                _u: Vr,
                _nu: usize,
                _k: Vr,
                _nk: usize,
                _dk: *const f64,
                _du: *mut f64,
            ) -> St {
                e::not_supported::<M>(c, Call::GetDirectionalDerivative)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: C,
                _r: Vr,
                _n: usize,
                _o: *const c_int,
                _v: *const f64,
            ) -> St {
                e::not_supported::<M>(c, Call::SetRealInputDerivatives)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: C,
                _r: Vr,
                _n: usize,
                _o: *const c_int,
                _v: *mut f64,
            ) -> St {
                e::not_supported::<M>(c, Call::GetRealOutputDerivatives)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2DoStep(c: C, t: f64, h: f64, p: B) -> St {
                e::do_step::<M>(c, t, h, p)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CancelStep(c: C) -> St {
                e::not_supported::<M>(c, Call::CancelStep)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStatus(c: C, k: c_int, v: *mut c_int) -> St {
                e::get_status::<M>(c, k, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetRealStatus(c: C, k: c_int, v: *mut f64) -> St {
                e::get_real_status::<M>(c, k, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(c: C, _k: c_int, _v: *mut c_int) -> St {
                e::get_other_status::<M>(c, Call::GetIntegerStatus)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(c: C, k: c_int, v: *mut B) -> St {
                e::get_boolean_status::<M>(c, k, v)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: C,
                _k: c_int,
                _v: *mut *const c_char,
            ) -> St {
                e::get_other_status::<M>(c, Call::GetStringStatus)
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterEventMode(c: C) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2EnterEventMode"))
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2NewDiscreteStates(c: C, _i: *mut c_void) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2NewDiscreteStates"))
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: C) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2EnterContinuousTimeMode"))
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
                c: C,
                _p: B,
                _e: *mut B,
                _t: *mut B,
            ) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2CompletedIntegratorStep"))
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetTime(c: C, _t: f64) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2SetTime"))
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2SetContinuousStates(
                c: C,
                _x: *const f64,
                _n: usize,
            ) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2SetContinuousStates"))
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetDerivatives(c: C, _x: *mut f64, _n: usize) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2GetDerivatives"))
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetEventIndicators(c: C, _x: *mut f64, _n: usize) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2GetEventIndicators"))
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetContinuousStates(c: C, _x: *mut f64, _n: usize) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2GetContinuousStates"))
            }
            #[no_mangle]
            pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
                c: C,
                _x: *mut f64,
                _n: usize,
            ) -> St {
                e::not_supported::<M>(c, Call::ModelExchange("fmi2GetNominalsOfContinuousStates"))
            }
        };
    };
}
