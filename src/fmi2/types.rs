//! The C types of the FMI 2.0 ABI (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`, "default" platform),
//! written by hand: a handful of aliases, the status constants and the callback struct.
//!
//! Enums coming from the importer are received as raw `c_int` and matched, never transmuted, so an
//! out-of-range value cannot be undefined behaviour.

use std::ffi::{c_char, c_int, c_void};

/// `fmi2Component`: the instance handle the FMU hands out.
pub type Fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's opaque pointer, passed back to its logger.
pub type Fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`: an opaque snapshot handle.
pub type Fmi2FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type Fmi2ValueReference = u32;
/// `fmi2Real`.
pub type Fmi2Real = f64;
/// `fmi2Integer`.
pub type Fmi2Integer = c_int;
/// `fmi2Boolean`: an `int`, not a Rust `bool`; any non-zero value is true.
pub type Fmi2Boolean = c_int;
/// `fmi2String`.
pub type Fmi2String = *const c_char;
/// `fmi2Byte`.
pub type Fmi2Byte = c_char;

/// `fmi2True`.
pub const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: Fmi2Boolean = 0;

/// `fmi2Status`, as the `c_int` the ABI passes.
pub type Fmi2Status = c_int;

/// The values of `fmi2Status`, ordered by severity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[repr(i32)]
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
    /// `fmi2Pending` (asynchronous steps; never returned by our FMUs).
    Pending = 5,
}

impl Status {
    /// The C value.
    pub fn raw(self) -> Fmi2Status {
        self as Fmi2Status
    }

    /// Reads a C value; unknown values are `None`.
    pub fn from_raw(v: c_int) -> Option<Status> {
        Some(match v {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            _ => return None,
        })
    }
}

/// `fmi2Type::fmi2ModelExchange`.
pub const FMI2_MODEL_EXCHANGE: c_int = 0;
/// `fmi2Type::fmi2CoSimulation`.
pub const FMI2_CO_SIMULATION: c_int = 1;

/// `fmi2StatusKind::fmi2DoStepStatus`.
pub const FMI2_DO_STEP_STATUS: c_int = 0;
/// `fmi2StatusKind::fmi2PendingStatus`.
pub const FMI2_PENDING_STATUS: c_int = 1;
/// `fmi2StatusKind::fmi2LastSuccessfulTime`.
pub const FMI2_LAST_SUCCESSFUL_TIME: c_int = 2;
/// `fmi2StatusKind::fmi2Terminated`.
pub const FMI2_TERMINATED: c_int = 3;

/// `fmi2CallbackLogger`: C-variadic, printf-style. We always call it with the literal format `"%s"`
/// and a pre-formatted message, so a `%` in our text can never be misread.
pub type Fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        Fmi2ComponentEnvironment,
        Fmi2String,
        Fmi2Status,
        Fmi2String,
        Fmi2String,
        ...
    ),
>;
/// `fmi2CallbackAllocateMemory` (calloc semantics; unused: we declare
/// `canNotUseMemoryManagementFunctions="true"`).
pub type Fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory` (unused, as above).
pub type Fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;
/// `fmi2StepFinished` (asynchronous steps only; unused).
pub type Fmi2StepFinished = Option<unsafe extern "C" fn(Fmi2ComponentEnvironment, Fmi2Status)>;

/// `fmi2CallbackFunctions`. The importer need not keep it alive after fmi2Instantiate, so the
/// instance keeps a copy.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct Fmi2CallbackFunctions {
    /// The importer's logger (may be NULL in some importers).
    pub logger: Fmi2CallbackLogger,
    /// Memory allocation callback.
    pub allocate_memory: Fmi2CallbackAllocateMemory,
    /// Memory release callback.
    pub free_memory: Fmi2CallbackFreeMemory,
    /// Asynchronous step completion callback.
    pub step_finished: Fmi2StepFinished,
    /// Passed back unchanged as the logger's first argument.
    pub component_environment: Fmi2ComponentEnvironment,
}
