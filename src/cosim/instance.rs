//! A safe wrapper around one instance of an FMI 2.0 co-simulation FMU.
//!
//! Every method calls one FMI function and maps its status: OK and Warning are success (a
//! warning's text is in the log and printed at the default verbosity), every other status is a
//! [`CosimError::Fmi`] carrying the messages the FMU logged during that call. The wrapper does
//! not re-implement the FMU's state machine: an illegal call sequence is the FMU's to report.

use std::cell::Cell;
use std::ffi::{CStr, CString, c_char, c_int};

use super::error::{CosimError, Result, Status};
use super::ffi::{
    Component, FMI2_COSIMULATION, FMI2_FALSE, FMI2_TRUE, FmuStatePtr, RawStatus, ValueReference,
    status_kind,
};
use super::loader::Fmu;
use super::log::{LogLevel, LogSink, RawCallbacks};

/// A failed `fmi2DoStep` before its error is made ([`Instance::step_error`]): the status it
/// answered (`None`: not called, the instance had answered Fatal before) and the log position
/// before the call.
#[derive(Debug, Clone, Copy)]
pub(crate) struct StepFailure {
    status: Option<Status>,
    mark: u64,
}

/// Options for `fmi2Instantiate`.
#[derive(Debug, Clone, Copy, Default)]
pub struct InstanceOptions {
    /// `visible`: ask the FMU to show its own user interface, if any.
    pub visible: bool,
    /// `loggingOn`: ask the FMU to log its debug categories. Implied by [`LogLevel::Debug`].
    pub logging_on: bool,
    /// Which of the FMU's messages the master prints (all are collected).
    pub log_level: LogLevel,
}

/// One instantiated FMU. Dropping it calls `fmi2FreeInstance`.
///
/// Not `Send`/`Sync`: FMI 2.0 requires calls on one instance to be serialized.
pub struct Instance {
    fmu: Fmu,
    component: Component,
    name: String,
    /// Set once the FMU returned Fatal: from then on nothing may be called, not even FreeInstance.
    fatal: Cell<bool>,
    /// The callback struct (kept alive for the instance's lifetime: some FMUs keep the pointer
    /// despite FMI 2.0) and the logger's environment; dropped after `fmi2FreeInstance` (see `Drop`).
    callbacks: RawCallbacks,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("name", &self.name)
            .field("fmu", &self.fmu)
            .finish()
    }
}

/// A saved FMU state (`fmi2FMUstate`) of one instance; freed with `fmi2FreeFMUstate` on drop.
pub struct FmuState<'a> {
    instance: &'a Instance,
    ptr: FmuStatePtr,
}

impl std::fmt::Debug for FmuState<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuState")
            .field("instance", &self.instance.name)
            .finish()
    }
}

impl FmuState<'_> {
    /// Frees the state now and reports the FMU's status (dropping it frees it too, silently).
    pub fn free(mut self) -> Result<()> {
        let result = self.instance.free_state_ptr(&mut self.ptr);
        self.ptr = std::ptr::null_mut();
        result
    }
}

impl Drop for FmuState<'_> {
    fn drop(&mut self) {
        if !self.ptr.is_null() {
            let _ = self.instance.free_state_ptr(&mut self.ptr);
        }
    }
}

fn c_string(what: &str, text: &str) -> Result<CString> {
    CString::new(text)
        .map_err(|_| CosimError::Config(format!("{what} '{text}' contains a NUL character")))
}

/// `fmi2Boolean` values for a call: on the stack for the common small case (no allocation in
/// the stepping loop), on the heap beyond.
enum IntBuffer {
    Stack([c_int; 32], usize),
    Heap(Vec<c_int>),
}

impl IntBuffer {
    fn zeroed(len: usize) -> IntBuffer {
        if len <= 32 {
            IntBuffer::Stack([0; 32], len)
        } else {
            IntBuffer::Heap(vec![0; len])
        }
    }

    fn as_mut_slice(&mut self) -> &mut [c_int] {
        match self {
            IntBuffer::Stack(a, len) => &mut a[..*len],
            IntBuffer::Heap(v) => v,
        }
    }
}

#[inline]
fn check_len(function: &str, vrs: usize, values: usize) -> Result<()> {
    if vrs == values {
        Ok(())
    } else {
        Err(length_mismatch(function, vrs, values))
    }
}

#[cold]
#[inline(never)]
fn length_mismatch(function: &str, vrs: usize, values: usize) -> CosimError {
    CosimError::Config(format!(
        "{function}: {vrs} value references but room for {values} values"
    ))
}

impl Instance {
    pub(crate) fn new(fmu: Fmu, name: &str, options: &InstanceOptions) -> Result<Instance> {
        let c_name = c_string("instance name", name)?;
        let callbacks = RawCallbacks::new(options.log_level);
        let logging_on = options.logging_on || options.log_level == LogLevel::Debug;
        let f = &fmu.inner;
        // SAFETY: all strings are NUL-terminated and outlive the call (`f` keeps GUID and URI);
        // the callback struct and the logger environment are boxed and live as long as the
        // instance, i.e. until after fmi2FreeInstance.
        let component = unsafe {
            (f.functions.instantiate)(
                c_name.as_ptr(),
                FMI2_COSIMULATION,
                f.guid.as_ptr(),
                f.resource_location.as_ptr(),
                callbacks.as_ptr(),
                if options.visible {
                    FMI2_TRUE
                } else {
                    FMI2_FALSE
                },
                if logging_on { FMI2_TRUE } else { FMI2_FALSE },
            )
        };
        if component.is_null() {
            return Err(CosimError::Instantiate {
                instance: name.to_string(),
                messages: callbacks.sink().messages(),
            });
        }
        Ok(Instance {
            fmu,
            component,
            name: name.to_string(),
            fatal: Cell::new(false),
            callbacks,
        })
    }

    /// The instance name passed to `fmi2Instantiate`.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The FMU this is an instance of.
    pub fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    /// The raw `fmi2Component`, for calls through [`Fmu::functions`] that the safe methods cannot
    /// express (NULL arrays, broken call sequences). It stays owned by `self`: never free it.
    pub fn component(&self) -> Component {
        self.component
    }

    /// The messages this instance logged (the last 1000).
    pub fn log(&self) -> &LogSink {
        self.callbacks.sink()
    }

    /// Maps a status; `mark` is the log position before the call. Inlined into the getters,
    /// setters and doStep, the error out of line (issue 11: the stepping loop's calls).
    #[inline]
    fn check(&self, function: &'static str, mark: u64, raw: RawStatus) -> Result<()> {
        match Status::from_raw(raw) {
            Status::Ok | Status::Warning => Ok(()),
            status => Err(self.failed(function, mark, status)),
        }
    }

    /// The error of a call that answered `status` (neither OK nor Warning).
    #[cold]
    #[inline(never)]
    fn failed(&self, function: &'static str, mark: u64, status: Status) -> CosimError {
        if status == Status::Fatal {
            self.fatal.set(true);
        }
        CosimError::Fmi {
            instance: self.name.clone(),
            function,
            status,
            messages: self.callbacks.sink().since(mark),
        }
    }

    /// Refuses every call after a Fatal status (FMI 2.0: the FMU may not be called any more).
    #[inline]
    fn guard(&self, function: &'static str) -> Result<u64> {
        if self.fatal.get() {
            return Err(self.after_fatal(function));
        }
        Ok(self.callbacks.sink().mark())
    }

    /// The error of a call after a Fatal status.
    #[cold]
    #[inline(never)]
    fn after_fatal(&self, function: &'static str) -> CosimError {
        CosimError::Fmi {
            instance: self.name.clone(),
            function,
            status: Status::Fatal,
            messages: vec![],
        }
    }

    /// `fmi2SetDebugLogging`; an empty `categories` means all categories.
    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> Result<()> {
        let mark = self.guard("fmi2SetDebugLogging")?;
        let owned = categories
            .iter()
            .map(|c| c_string("log category", c))
            .collect::<Result<Vec<_>>>()?;
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `ptrs` holds `ptrs.len()` valid C strings that outlive the call.
        let raw = unsafe {
            (self.fmu.inner.functions.set_debug_logging)(
                self.component,
                if on { FMI2_TRUE } else { FMI2_FALSE },
                ptrs.len(),
                ptrs.as_ptr(),
            )
        };
        self.check("fmi2SetDebugLogging", mark, raw)
    }

    /// `fmi2SetupExperiment`.
    pub fn setup_experiment(
        &self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<()> {
        let mark = self.guard("fmi2SetupExperiment")?;
        // SAFETY: plain values; `component` is live.
        let raw = unsafe {
            (self.fmu.inner.functions.setup_experiment)(
                self.component,
                c_int::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start_time,
                c_int::from(stop_time.is_some()),
                stop_time.unwrap_or(0.0),
            )
        };
        self.check("fmi2SetupExperiment", mark, raw)
    }

    fn call0(
        &self,
        function: &'static str,
        f: unsafe extern "C" fn(Component) -> RawStatus,
    ) -> Result<()> {
        let mark = self.guard(function)?;
        // SAFETY: `f` is one of this FMU's functions taking only the live component.
        let raw = unsafe { f(self.component) };
        self.check(function, mark, raw)
    }

    /// `fmi2EnterInitializationMode`.
    pub fn enter_initialization_mode(&self) -> Result<()> {
        self.call0(
            "fmi2EnterInitializationMode",
            self.fmu.inner.functions.enter_initialization_mode,
        )
    }

    /// `fmi2ExitInitializationMode`.
    pub fn exit_initialization_mode(&self) -> Result<()> {
        self.call0(
            "fmi2ExitInitializationMode",
            self.fmu.inner.functions.exit_initialization_mode,
        )
    }

    /// `fmi2Terminate`.
    pub fn terminate(&self) -> Result<()> {
        self.call0("fmi2Terminate", self.fmu.inner.functions.terminate)
    }

    /// `fmi2Reset`: back to the state right after instantiation.
    pub fn reset(&self) -> Result<()> {
        self.call0("fmi2Reset", self.fmu.inner.functions.reset)
    }

    /// `fmi2CancelStep`.
    pub fn cancel_step(&self) -> Result<()> {
        self.call0("fmi2CancelStep", self.fmu.inner.functions.cancel_step)
    }

    /// `fmi2GetReal` of `vrs` into `values` (same length).
    #[inline]
    pub fn get_real(&self, vrs: &[ValueReference], values: &mut [f64]) -> Result<()> {
        check_len("fmi2GetReal", vrs.len(), values.len())?;
        let mark = self.guard("fmi2GetReal")?;
        // SAFETY: both slices have `vrs.len()` elements.
        let raw = unsafe {
            (self.fmu.inner.functions.get_real)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetReal", mark, raw)
    }

    /// `fmi2SetReal` of `vrs` to `values` (same length).
    #[inline]
    pub fn set_real(&self, vrs: &[ValueReference], values: &[f64]) -> Result<()> {
        check_len("fmi2SetReal", vrs.len(), values.len())?;
        let mark = self.guard("fmi2SetReal")?;
        // SAFETY: both slices have `vrs.len()` elements.
        let raw = unsafe {
            (self.fmu.inner.functions.set_real)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetReal", mark, raw)
    }

    /// `fmi2GetInteger`.
    pub fn get_integer(&self, vrs: &[ValueReference], values: &mut [i32]) -> Result<()> {
        check_len("fmi2GetInteger", vrs.len(), values.len())?;
        let mark = self.guard("fmi2GetInteger")?;
        // SAFETY: both slices have `vrs.len()` elements.
        let raw = unsafe {
            (self.fmu.inner.functions.get_integer)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetInteger", mark, raw)
    }

    /// `fmi2SetInteger`.
    pub fn set_integer(&self, vrs: &[ValueReference], values: &[i32]) -> Result<()> {
        check_len("fmi2SetInteger", vrs.len(), values.len())?;
        let mark = self.guard("fmi2SetInteger")?;
        // SAFETY: both slices have `vrs.len()` elements.
        let raw = unsafe {
            (self.fmu.inner.functions.set_integer)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
            )
        };
        self.check("fmi2SetInteger", mark, raw)
    }

    /// `fmi2GetBoolean` (any non-zero `fmi2Boolean` is true).
    pub fn get_boolean(&self, vrs: &[ValueReference], values: &mut [bool]) -> Result<()> {
        check_len("fmi2GetBoolean", vrs.len(), values.len())?;
        let mark = self.guard("fmi2GetBoolean")?;
        let mut buffer = IntBuffer::zeroed(vrs.len());
        let raw_values = buffer.as_mut_slice();
        // SAFETY: both buffers have `vrs.len()` elements; fmi2Boolean is a C int.
        let raw = unsafe {
            (self.fmu.inner.functions.get_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                raw_values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetBoolean", mark, raw)?;
        for (v, r) in values.iter_mut().zip(raw_values.iter()) {
            *v = *r != 0;
        }
        Ok(())
    }

    /// `fmi2SetBoolean`.
    pub fn set_boolean(&self, vrs: &[ValueReference], values: &[bool]) -> Result<()> {
        check_len("fmi2SetBoolean", vrs.len(), values.len())?;
        let mark = self.guard("fmi2SetBoolean")?;
        let mut buffer = IntBuffer::zeroed(vrs.len());
        let raw_values = buffer.as_mut_slice();
        for (r, &b) in raw_values.iter_mut().zip(values) {
            *r = c_int::from(b);
        }
        // SAFETY: both buffers have `vrs.len()` elements.
        let raw = unsafe {
            (self.fmu.inner.functions.set_boolean)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                raw_values.as_ptr(),
            )
        };
        self.check("fmi2SetBoolean", mark, raw)
    }

    /// `fmi2GetString`; the strings are copied at once (the FMU's pointers are short-lived).
    pub fn get_string(&self, vrs: &[ValueReference]) -> Result<Vec<String>> {
        let mark = self.guard("fmi2GetString")?;
        let mut ptrs: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        // SAFETY: both buffers have `vrs.len()` elements.
        let raw = unsafe {
            (self.fmu.inner.functions.get_string)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_mut_ptr(),
            )
        };
        self.check("fmi2GetString", mark, raw)?;
        Ok(ptrs
            .into_iter()
            .map(|p| {
                if p.is_null() {
                    String::new()
                } else {
                    // SAFETY: the FMU returned NUL-terminated strings valid until its next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect())
    }

    /// `fmi2SetString`.
    pub fn set_string(&self, vrs: &[ValueReference], values: &[&str]) -> Result<()> {
        check_len("fmi2SetString", vrs.len(), values.len())?;
        let mark = self.guard("fmi2SetString")?;
        let owned = values
            .iter()
            .map(|v| c_string("string value", v))
            .collect::<Result<Vec<_>>>()?;
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: both buffers have `vrs.len()` elements; the strings outlive the call.
        let raw = unsafe {
            (self.fmu.inner.functions.set_string)(
                self.component,
                vrs.as_ptr(),
                vrs.len(),
                ptrs.as_ptr(),
            )
        };
        self.check("fmi2SetString", mark, raw)
    }

    /// `fmi2DoStep(current_time, step, noSetFMUStatePriorToCurrentPoint)`. Discard comes back as
    /// `CosimError::Fmi { status: Status::Discard, .. }`; see [`Instance::last_successful_time`].
    #[inline]
    pub fn do_step(&self, current_time: f64, step: f64, no_set_state_prior: bool) -> Result<()> {
        self.do_step_unchecked(current_time, step, no_set_state_prior)
            .map_err(|failure| self.step_error(failure))
    }

    /// [`Instance::do_step`] with a failure left as a [`StepFailure`], two words, so that a
    /// stepping loop moves no error value around (issue 11); [`Instance::step_error`] makes the
    /// error of one.
    #[inline]
    pub(crate) fn do_step_unchecked(
        &self,
        current_time: f64,
        step: f64,
        no_set_state_prior: bool,
    ) -> std::result::Result<(), StepFailure> {
        if self.fatal.get() {
            return Err(StepFailure {
                status: None,
                mark: 0,
            });
        }
        let mark = self.callbacks.sink().mark();
        // SAFETY: plain values; `component` is live.
        let raw = unsafe {
            (self.fmu.inner.functions.do_step)(
                self.component,
                current_time,
                step,
                if no_set_state_prior {
                    FMI2_TRUE
                } else {
                    FMI2_FALSE
                },
            )
        };
        match Status::from_raw(raw) {
            Status::Ok | Status::Warning => Ok(()),
            status => Err(StepFailure {
                status: Some(status),
                mark,
            }),
        }
    }

    /// The error of a failed [`Instance::do_step_unchecked`], as [`Instance::do_step`] gives it.
    #[cold]
    #[inline(never)]
    pub(crate) fn step_error(&self, failure: StepFailure) -> CosimError {
        match failure.status {
            None => self.after_fatal("fmi2DoStep"),
            Some(status) => self.failed("fmi2DoStep", failure.mark, status),
        }
    }

    /// `fmi2GetStatus(kind)`.
    pub fn get_status(&self, kind: c_int) -> Result<Status> {
        let mark = self.guard("fmi2GetStatus")?;
        let mut value: RawStatus = 0;
        // SAFETY: `value` is a valid out-pointer.
        let raw =
            unsafe { (self.fmu.inner.functions.get_status)(self.component, kind, &mut value) };
        self.check("fmi2GetStatus", mark, raw)?;
        Ok(Status::from_raw(value))
    }

    /// `fmi2GetRealStatus(kind)`.
    pub fn get_real_status(&self, kind: c_int) -> Result<f64> {
        let mark = self.guard("fmi2GetRealStatus")?;
        let mut value = 0.0;
        // SAFETY: `value` is a valid out-pointer.
        let raw =
            unsafe { (self.fmu.inner.functions.get_real_status)(self.component, kind, &mut value) };
        self.check("fmi2GetRealStatus", mark, raw)?;
        Ok(value)
    }

    /// `fmi2GetIntegerStatus(kind)`.
    pub fn get_integer_status(&self, kind: c_int) -> Result<i32> {
        let mark = self.guard("fmi2GetIntegerStatus")?;
        let mut value = 0;
        // SAFETY: `value` is a valid out-pointer.
        let raw = unsafe {
            (self.fmu.inner.functions.get_integer_status)(self.component, kind, &mut value)
        };
        self.check("fmi2GetIntegerStatus", mark, raw)?;
        Ok(value)
    }

    /// `fmi2GetBooleanStatus(kind)`.
    pub fn get_boolean_status(&self, kind: c_int) -> Result<bool> {
        let mark = self.guard("fmi2GetBooleanStatus")?;
        let mut value: c_int = 0;
        // SAFETY: `value` is a valid out-pointer.
        let raw = unsafe {
            (self.fmu.inner.functions.get_boolean_status)(self.component, kind, &mut value)
        };
        self.check("fmi2GetBooleanStatus", mark, raw)?;
        Ok(value != 0)
    }

    /// `fmi2GetRealStatus(fmi2LastSuccessfulTime)`: where a discarded step stopped.
    pub fn last_successful_time(&self) -> Result<f64> {
        self.get_real_status(status_kind::LAST_SUCCESSFUL_TIME)
    }

    /// `fmi2GetBooleanStatus(fmi2Terminated)`: whether the FMU wants the simulation to end.
    pub fn terminated(&self) -> Result<bool> {
        self.get_boolean_status(status_kind::TERMINATED)
    }

    /// `fmi2GetFMUstate` into a new state.
    pub fn get_fmu_state(&self) -> Result<FmuState<'_>> {
        let mut state = FmuState {
            instance: self,
            ptr: std::ptr::null_mut(),
        };
        self.update_fmu_state(&mut state)?;
        Ok(state)
    }

    /// `fmi2GetFMUstate` overwriting an existing state of this instance.
    pub fn update_fmu_state(&self, state: &mut FmuState<'_>) -> Result<()> {
        self.own(state)?;
        let mark = self.guard("fmi2GetFMUstate")?;
        // SAFETY: `state.ptr` is NULL or a state this instance's FMU returned earlier.
        let raw =
            unsafe { (self.fmu.inner.functions.get_fmu_state)(self.component, &mut state.ptr) };
        self.check("fmi2GetFMUstate", mark, raw)
    }

    /// `fmi2SetFMUstate`: restores a state of this instance.
    pub fn set_fmu_state(&self, state: &FmuState<'_>) -> Result<()> {
        self.own(state)?;
        let mark = self.guard("fmi2SetFMUstate")?;
        // SAFETY: `state.ptr` came from this instance and has not been freed.
        let raw = unsafe { (self.fmu.inner.functions.set_fmu_state)(self.component, state.ptr) };
        self.check("fmi2SetFMUstate", mark, raw)
    }

    /// `fmi2SerializedFMUstateSize` + `fmi2SerializeFMUstate`.
    pub fn serialize_fmu_state(&self, state: &FmuState<'_>) -> Result<Vec<u8>> {
        self.own(state)?;
        let mark = self.guard("fmi2SerializedFMUstateSize")?;
        let mut size = 0usize;
        // SAFETY: `state.ptr` came from this instance; `size` is a valid out-pointer.
        let raw = unsafe {
            (self.fmu.inner.functions.serialized_fmu_state_size)(
                self.component,
                state.ptr,
                &mut size,
            )
        };
        self.check("fmi2SerializedFMUstateSize", mark, raw)?;
        let mut bytes = vec![0u8; size];
        let mark = self.guard("fmi2SerializeFMUstate")?;
        // SAFETY: `bytes` has exactly `size` bytes, as the FMU asked for.
        let raw = unsafe {
            (self.fmu.inner.functions.serialize_fmu_state)(
                self.component,
                state.ptr,
                bytes.as_mut_ptr().cast(),
                size,
            )
        };
        self.check("fmi2SerializeFMUstate", mark, raw)?;
        Ok(bytes)
    }

    /// `fmi2DeSerializeFMUstate` into a new state of this instance.
    pub fn deserialize_fmu_state(&self, bytes: &[u8]) -> Result<FmuState<'_>> {
        let mark = self.guard("fmi2DeSerializeFMUstate")?;
        let mut state = FmuState {
            instance: self,
            ptr: std::ptr::null_mut(),
        };
        // SAFETY: `bytes` is valid for its length; `state.ptr` is a valid out-pointer.
        let raw = unsafe {
            (self.fmu.inner.functions.deserialize_fmu_state)(
                self.component,
                bytes.as_ptr().cast(),
                bytes.len(),
                &mut state.ptr,
            )
        };
        self.check("fmi2DeSerializeFMUstate", mark, raw)?;
        Ok(state)
    }

    fn own(&self, state: &FmuState<'_>) -> Result<()> {
        if std::ptr::eq(state.instance, self) {
            Ok(())
        } else {
            Err(CosimError::Config(format!(
                "an FMU state of '{}' cannot be used with '{}'",
                state.instance.name, self.name
            )))
        }
    }

    fn free_state_ptr(&self, ptr: &mut FmuStatePtr) -> Result<()> {
        let mark = self.guard("fmi2FreeFMUstate")?;
        // SAFETY: `ptr` came from this instance and is freed only once (the caller nulls it).
        let raw = unsafe { (self.fmu.inner.functions.free_fmu_state)(self.component, ptr) };
        self.check("fmi2FreeFMUstate", mark, raw)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        if self.fatal.get() {
            // FMI 2.0: after fmi2Fatal no function of the FMU may be called; leak the instance.
            return;
        }
        // SAFETY: `component` came from fmi2Instantiate and is freed exactly once, here; the
        // logger environment and callbacks (fields) are dropped only after this call returns.
        unsafe { (self.fmu.inner.functions.free_instance)(self.component) };
    }
}
