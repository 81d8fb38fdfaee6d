//! The C side of an FMI 2.0 co-simulation FMU as seen by an importer: platform types, status
//! constants, the callback struct and the table of the 34 functions a CS FMU exports.
//!
//! Written from the FMI 2.0 tables in `docs/fmi.md` 1.1-1.4. The export side
//! (`crate::fmi2`) has its own types; the master deliberately shares nothing with it, so that it
//! stays an ordinary importer of anyone's FMU.

use std::ffi::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: the instance handle returned by `fmi2Instantiate`.
pub type Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's opaque pointer handed back to the logger.
pub type ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: an opaque saved-state handle owned by the FMU.
pub type FmuStatePtr = *mut c_void;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;
/// `fmi2Boolean` (a C `int`, not a Rust `bool`).
pub type Fmi2Boolean = c_int;
/// `fmi2Status` as the raw C integer.
pub type RawStatus = c_int;

/// `fmi2CoSimulation` for the `fmuType` argument of `fmi2Instantiate`.
pub const FMI2_COSIMULATION: c_int = 1;
/// `fmi2True`.
pub const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: Fmi2Boolean = 0;

/// `fmi2StatusKind` values used by the master.
pub mod status_kind {
    use std::ffi::c_int;
    /// `fmi2DoStepStatus`.
    pub const DO_STEP_STATUS: c_int = 0;
    /// `fmi2PendingStatus`.
    pub const PENDING_STATUS: c_int = 1;
    /// `fmi2LastSuccessfulTime`.
    pub const LAST_SUCCESSFUL_TIME: c_int = 2;
    /// `fmi2Terminated`.
    pub const TERMINATED: c_int = 3;
}

/// The C-variadic logger: `void logger(env, instanceName, status, category, message, ...)`.
pub type LoggerFn = unsafe extern "C" fn(
    ComponentEnvironment,
    *const c_char,
    RawStatus,
    *const c_char,
    *const c_char,
    ...
);
/// `void* allocateMemory(size_t nobj, size_t size)` (calloc semantics).
pub type AllocateMemoryFn = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `void freeMemory(void* obj)`.
pub type FreeMemoryFn = unsafe extern "C" fn(*mut c_void);
/// `void stepFinished(env, status)` (asynchronous doStep only).
pub type StepFinishedFn = unsafe extern "C" fn(ComponentEnvironment, RawStatus);

/// `fmi2CallbackFunctions`, field order as in `fmi2FunctionTypes.h`.
#[repr(C)]
#[derive(Debug, Clone, Copy)]
pub struct CallbackFunctions {
    /// The printf-style logger.
    pub logger: Option<LoggerFn>,
    /// calloc.
    pub allocate_memory: Option<AllocateMemoryFn>,
    /// free.
    pub free_memory: Option<FreeMemoryFn>,
    /// Always NULL: the master never runs doStep asynchronously.
    pub step_finished: Option<StepFinishedFn>,
    /// Handed back unchanged as the logger's first argument.
    pub component_environment: ComponentEnvironment,
}

unsafe extern "C" {
    /// The C shim (`src/cosim/logger.c`): formats the variadic message with `vsnprintf` and
    /// forwards it to the Rust sink whose pointer heads the environment (see `log.rs`).
    pub fn hssv_cosim_logger(
        env: ComponentEnvironment,
        instance_name: *const c_char,
        status: RawStatus,
        category: *const c_char,
        message: *const c_char,
        ...
    );
    /// `calloc` from the C library, via the shim.
    pub fn hssv_cosim_calloc(nobj: usize, size: usize) -> *mut c_void;
    /// `free` from the C library, via the shim.
    pub fn hssv_cosim_free(obj: *mut c_void);
}

/// Declares the function table and its eager loader from one list, so that the field, its C
/// signature and the exported symbol name cannot drift apart.
macro_rules! fmi2_functions {
    ($( $field:ident = $symbol:literal : fn($($arg:ty),*) $(-> $ret:ty)? ;)*) => {
        /// Every one of the 34 functions of an FMI 2.0 CS FMU, resolved from its shared library.
        ///
        /// The pointers are only valid while the library they came from stays loaded; the table
        /// is therefore always kept next to its `libloading::Library` (see `loader.rs`).
        #[derive(Clone, Copy)]
        pub struct Functions {
            $(
                #[doc = concat!("`", $symbol, "`")]
                pub $field: unsafe extern "C" fn($($arg),*) $(-> $ret)?,
            )*
        }

        /// The names of all symbols in [`Functions`], in declaration order.
        pub const FUNCTION_NAMES: &[&str] = &[$($symbol),*];

        impl Functions {
            /// Resolves all 34 symbols. On failure returns the name of every missing symbol.
            ///
            /// # Safety
            /// `lib` must be an FMI 2.0 binary whose symbols of these names have the FMI 2.0 C
            /// signatures; the returned pointers must not be used after `lib` is unloaded.
            pub unsafe fn load(lib: &libloading::Library) -> Result<Functions, Vec<String>> {
                let mut missing: Vec<String> = Vec::new();
                $(
                    // SAFETY: the caller guarantees the symbol has this FMI 2.0 signature; the
                    // pointer is copied out of the `Symbol` and kept only next to the library.
                    let $field = match unsafe {
                        lib.get::<unsafe extern "C" fn($($arg),*) $(-> $ret)?>(
                            concat!($symbol, "\0").as_bytes(),
                        )
                    } {
                        Ok(sym) => Some(*sym),
                        Err(_) => {
                            missing.push($symbol.to_string());
                            None
                        }
                    };
                )*
                if !missing.is_empty() {
                    return Err(missing);
                }
                // Every field is `Some` here: otherwise `missing` would not be empty.
                match ($($field,)*) {
                    ($(Some($field),)*) => Ok(Functions { $($field),* }),
                    #[allow(unreachable_patterns)]
                    _ => Err(vec!["(internal: inconsistent symbol table)".to_string()]),
                }
            }
        }
    };
}

fmi2_functions! {
    get_types_platform = "fmi2GetTypesPlatform": fn() -> *const c_char;
    get_version = "fmi2GetVersion": fn() -> *const c_char;
    set_debug_logging = "fmi2SetDebugLogging":
        fn(Component, Fmi2Boolean, usize, *const *const c_char) -> RawStatus;
    instantiate = "fmi2Instantiate": fn(
        *const c_char, c_int, *const c_char, *const c_char, *const CallbackFunctions,
        Fmi2Boolean, Fmi2Boolean
    ) -> Component;
    free_instance = "fmi2FreeInstance": fn(Component);
    setup_experiment = "fmi2SetupExperiment":
        fn(Component, Fmi2Boolean, f64, f64, Fmi2Boolean, f64) -> RawStatus;
    enter_initialization_mode = "fmi2EnterInitializationMode": fn(Component) -> RawStatus;
    exit_initialization_mode = "fmi2ExitInitializationMode": fn(Component) -> RawStatus;
    terminate = "fmi2Terminate": fn(Component) -> RawStatus;
    reset = "fmi2Reset": fn(Component) -> RawStatus;
    get_real = "fmi2GetReal":
        fn(Component, *const ValueReference, usize, *mut f64) -> RawStatus;
    get_integer = "fmi2GetInteger":
        fn(Component, *const ValueReference, usize, *mut c_int) -> RawStatus;
    get_boolean = "fmi2GetBoolean":
        fn(Component, *const ValueReference, usize, *mut Fmi2Boolean) -> RawStatus;
    get_string = "fmi2GetString":
        fn(Component, *const ValueReference, usize, *mut *const c_char) -> RawStatus;
    set_real = "fmi2SetReal":
        fn(Component, *const ValueReference, usize, *const f64) -> RawStatus;
    set_integer = "fmi2SetInteger":
        fn(Component, *const ValueReference, usize, *const c_int) -> RawStatus;
    set_boolean = "fmi2SetBoolean":
        fn(Component, *const ValueReference, usize, *const Fmi2Boolean) -> RawStatus;
    set_string = "fmi2SetString":
        fn(Component, *const ValueReference, usize, *const *const c_char) -> RawStatus;
    get_fmu_state = "fmi2GetFMUstate": fn(Component, *mut FmuStatePtr) -> RawStatus;
    set_fmu_state = "fmi2SetFMUstate": fn(Component, FmuStatePtr) -> RawStatus;
    free_fmu_state = "fmi2FreeFMUstate": fn(Component, *mut FmuStatePtr) -> RawStatus;
    serialized_fmu_state_size = "fmi2SerializedFMUstateSize":
        fn(Component, FmuStatePtr, *mut usize) -> RawStatus;
    serialize_fmu_state = "fmi2SerializeFMUstate":
        fn(Component, FmuStatePtr, *mut c_char, usize) -> RawStatus;
    deserialize_fmu_state = "fmi2DeSerializeFMUstate":
        fn(Component, *const c_char, usize, *mut FmuStatePtr) -> RawStatus;
    get_directional_derivative = "fmi2GetDirectionalDerivative": fn(
        Component, *const ValueReference, usize, *const ValueReference, usize,
        *const f64, *mut f64
    ) -> RawStatus;
    set_real_input_derivatives = "fmi2SetRealInputDerivatives":
        fn(Component, *const ValueReference, usize, *const c_int, *const f64) -> RawStatus;
    get_real_output_derivatives = "fmi2GetRealOutputDerivatives":
        fn(Component, *const ValueReference, usize, *const c_int, *mut f64) -> RawStatus;
    do_step = "fmi2DoStep": fn(Component, f64, f64, Fmi2Boolean) -> RawStatus;
    cancel_step = "fmi2CancelStep": fn(Component) -> RawStatus;
    get_status = "fmi2GetStatus": fn(Component, c_int, *mut RawStatus) -> RawStatus;
    get_real_status = "fmi2GetRealStatus": fn(Component, c_int, *mut f64) -> RawStatus;
    get_integer_status = "fmi2GetIntegerStatus": fn(Component, c_int, *mut c_int) -> RawStatus;
    get_boolean_status = "fmi2GetBooleanStatus":
        fn(Component, c_int, *mut Fmi2Boolean) -> RawStatus;
    get_string_status = "fmi2GetStringStatus":
        fn(Component, c_int, *mut *const c_char) -> RawStatus;
}

#[cfg(test)]
mod tests {
    use super::FUNCTION_NAMES;

    #[test]
    fn table_has_the_34_cs_functions_once_each() {
        assert_eq!(FUNCTION_NAMES.len(), 34);
        let mut names = FUNCTION_NAMES.to_vec();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 34);
    }
}
