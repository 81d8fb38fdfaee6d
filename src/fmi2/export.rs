//! The C boundary: the 34 FMI 2.0 functions (25 common, 9 co-simulation), written once and generic
//! over the model, and the [`export_fmu!`](crate::export_fmu) macro that emits them as unmangled
//! `extern "C"` symbols in a model's cdylib.
//!
//! Every function here only checks and converts its C arguments and then calls the safe
//! [`Instance`]; each body runs inside `catch_unwind`, so no panic crosses the ABI (a panic makes the
//! instance fatal and is logged). Pointers are checked for NULL, arrays only read when their length
//! is non-zero (NULL with `nvr = 0` is legal), `fmi2Boolean` is read as an `int`.
//!
//! Lengths are not trusted: arrays are read one element at a time ([`CArray`]), each checked before
//! the next is touched, and nothing is allocated in proportion to a length the importer gives, so
//! `nvr = 2^40` with an unknown first reference is one logged fmi2Error.
//!
//! Handles are checked against a registry of the live instances of this library (address and
//! model type), so a handle that was freed, never issued, or issued by another FMU's library is
//! refused with fmi2Error without being dereferenced. What cannot be detected: a freed handle whose
//! address was reused by a later instance of the same library (it then names that instance); the
//! standard makes passing a freed handle undefined behaviour, the registry only makes the common
//! mistakes harmless.

use super::instance::{Call, Core, Instance, LogFn, STATE_HEADER_LEN, ValueSink};
use super::model::{FmuModel, LogCategory};
use super::types::*;
use std::any::TypeId;
use std::collections::HashSet;
use std::ffi::{CStr, CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

/// The live instances of this library, by address. Read without a lock: the first
/// [`FAST_SLOTS`] addresses sit in an array of atomics that every call scans (a mutex cost each
/// fmi2GetReal and fmi2SetReal two atomic read-modify-writes, about 7 ns on this project's
/// machine, issue 11). Written under [`REGISTRY`], which also holds the instances beyond the
/// array. The model type is checked in the handle's [`Header`] once its address is found.
static FAST: [AtomicUsize; FAST_SLOTS] = [const { AtomicUsize::new(0) }; FAST_SLOTS];
/// The slots of [`FAST`] ever used are below this (it only grows, so a scan stays short).
static FAST_END: AtomicUsize = AtomicUsize::new(0);
/// How many live instances [`REGISTRY`]'s overflow list holds (readers lock only when some).
static OVERFLOW_LEN: AtomicUsize = AtomicUsize::new(0);
/// Serializes registering and unregistering; holds the instances that found no free slot. Locked
/// only to insert, remove or look up one handle, never across a model call, so calls on
/// different instances stay parallel.
static REGISTRY: Mutex<Vec<usize>> = Mutex::new(Vec::new());
const FAST_SLOTS: usize = 64;

fn registry() -> std::sync::MutexGuard<'static, Vec<usize>> {
    // A panic while the lock was held cannot leave the list inconsistent (push/swap_remove).
    REGISTRY.lock().unwrap_or_else(|e| e.into_inner())
}

/// Whether `addr` is in [`FAST`].
#[inline]
fn in_fast(addr: usize) -> bool {
    let end = FAST_END.load(Ordering::Acquire);
    FAST[..end]
        .iter()
        .any(|s| s.load(Ordering::Acquire) == addr)
}

/// Whether `addr` is a live handle of this library (of any model). Inlined into every C
/// function, the locked look-up out of line.
#[inline]
fn registered(addr: usize) -> bool {
    in_fast(addr) || (OVERFLOW_LEN.load(Ordering::Acquire) > 0 && in_overflow(addr))
}

/// Whether `addr` is in [`REGISTRY`]'s overflow list.
#[cold]
#[inline(never)]
fn in_overflow(addr: usize) -> bool {
    registry().contains(&addr)
}

/// The model of the handle at `addr`.
///
/// # Safety
/// `addr` is registered: a live `Handle` of this library, which starts with its `Header`
/// (`repr(C)`), whatever its model.
#[inline]
unsafe fn model_of(addr: usize) -> TypeId {
    // SAFETY: by the contract.
    unsafe { (*(addr as *const Header)).model }
}

/// Registers a new handle (`list` is the locked [`REGISTRY`]).
fn register(list: &mut Vec<usize>, addr: usize) {
    for (i, slot) in FAST.iter().enumerate() {
        if slot.load(Ordering::Relaxed) == 0 {
            // The lock is held: no other writer, so a plain store publishes it.
            slot.store(addr, Ordering::Release);
            FAST_END.fetch_max(i + 1, Ordering::AcqRel);
            return;
        }
    }
    list.push(addr);
    OVERFLOW_LEN.store(list.len(), Ordering::Release);
}

/// Unregisters a handle (`list` is the locked [`REGISTRY`]); false if it was not registered.
fn unregister(list: &mut Vec<usize>, addr: usize) -> bool {
    let end = FAST_END.load(Ordering::Acquire);
    if let Some(slot) = FAST[..end]
        .iter()
        .find(|s| s.load(Ordering::Relaxed) == addr)
    {
        slot.store(0, Ordering::Release);
        return true;
    }
    match list.iter().position(|&a| a == addr) {
        Some(k) => {
            list.swap_remove(k);
            OVERFLOW_LEN.store(list.len(), Ordering::Release);
            true
        }
        None => false,
    }
}

/// Whether `c` is a live instance of model `M` issued by this library.
#[inline]
pub fn is_live<M: FmuModel>(c: Fmi2Component) -> bool {
    // SAFETY: read only once registered.
    registered(c as usize) && unsafe { model_of(c as usize) } == TypeId::of::<M>()
}

/// A C array passed by the importer: read one element at a time, never as a slice of the claimed
/// length, so a length that lies is trusted only as far as the elements actually visited.
pub struct CArray<T> {
    p: *const T,
    n: usize,
}

impl<T: Copy> CArray<T> {
    /// The array at `p` with `n` claimed elements; `None` when `p` is NULL but `n > 0`.
    ///
    /// # Safety
    /// Every element the caller of [`CArray::at`] visits (index < `n`) is readable at `p`.
    pub unsafe fn new(p: *const T, n: usize) -> Option<Self> {
        (n == 0 || !p.is_null()).then_some(CArray { p, n })
    }

    /// The claimed length.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the claimed length is zero.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// Element `k` (< `len`).
    #[inline]
    pub fn at(&self, k: usize) -> T {
        if k >= self.n {
            out_of_range(k, self.n);
        }
        // SAFETY: k < n and p is non-NULL (n > 0), readable at k by the constructor's contract.
        unsafe { self.p.add(k).read_unaligned() }
    }
}

/// The panic of an index past a [`CArray`]'s or [`CArrayMut`]'s claimed length. Out of line and
/// given the numbers by value: an `assert!` formatting `self.n` took the length's address, after
/// which every write to the importer's array could alias it, and the getters' loops reloaded it
/// (and spilled the index) per value (issue 11).
#[cold]
#[inline(never)]
fn out_of_range(k: usize, n: usize) -> ! {
    panic!("C array index {k} out of range {n}")
}

/// A writable C array, written one element at a time, or a run of elements in one copy after a
/// getter has checked every reference of the run ([`ValueSink::put_run`]).
pub struct CArrayMut<T> {
    p: *mut T,
    n: usize,
}

impl<T> CArrayMut<T> {
    /// The array at `p` with `n` claimed elements; `None` when `p` is NULL but `n > 0`.
    ///
    /// # Safety
    /// Every element written through [`CArrayMut::put`] (index < `n`) is writable at `p`.
    pub unsafe fn new(p: *mut T, n: usize) -> Option<Self> {
        (n == 0 || !p.is_null()).then_some(CArrayMut { p, n })
    }

    /// Writes element `k` (< the claimed length).
    #[inline]
    pub fn put(&mut self, k: usize, v: T) {
        if k >= self.n {
            out_of_range(k, self.n);
        }
        // SAFETY: k < n and p is non-NULL (n > 0), writable at k by the constructor's contract.
        unsafe { self.p.add(k).write_unaligned(v) }
    }
}

impl<T: Copy> ValueSink<T> for CArrayMut<T> {
    #[inline]
    fn put(&mut self, k: usize, x: T) {
        CArrayMut::put(self, k, x);
    }

    /// Writes elements `start..start + xs.len()` (within the claimed length) with one copy.
    #[inline]
    fn put_run(&mut self, start: usize, xs: &[T]) {
        let end = start.saturating_add(xs.len());
        if end > self.n {
            out_of_range(end - 1, self.n);
        }
        if xs.is_empty() {
            return;
        }
        // SAFETY: start + xs.len() <= n, so p is non-NULL (n > 0) and writable at every element
        // of the run by the constructor's contract; copied as bytes, so no alignment is assumed
        // (as `put`'s unaligned write), and `xs` is the FMU's memory, not the importer's array.
        unsafe {
            std::ptr::copy_nonoverlapping(
                xs.as_ptr().cast::<u8>(),
                self.p.add(start).cast::<u8>(),
                std::mem::size_of_val(xs),
            );
        }
    }
}

/// The C layer's Boolean output array as a [`ValueSink`] of `bool` (written as `int` 0/1).
struct BooleanArray(CArrayMut<Fmi2Boolean>);

impl ValueSink<bool> for BooleanArray {
    #[inline]
    fn put(&mut self, k: usize, x: bool) {
        self.0.put(k, if x { FMI2_TRUE } else { FMI2_FALSE });
    }
}

/// Cookie at the start of every live instance, cleared on free, so a stale or foreign handle is
/// refused instead of being used (a best-effort check: reading a wild pointer is still undefined).
const INSTANCE_COOKIE: u64 = 0x4853_5356_494e_5354; // "HSSVINST"

/// The start of every [`Handle`], whatever its model: what a registered address can be read as
/// before its model is known.
#[repr(C)]
struct Header {
    cookie: u64,
    model: TypeId,
}

/// What an `fmi2Component` points to. `repr(C)`, so that it starts with its header (cookie and
/// model type), which the handle check reads before the model is known.
#[repr(C)]
pub struct Handle<M: FmuModel> {
    header: Header,
    instance: Instance<M>,
    /// The FMU states handed out and not yet freed (to refuse foreign pointers and free leftovers).
    states: HashSet<usize>,
}

/// Copies a C string argument; NULL gives `None`. Invalid UTF-8 is replaced, not trusted.
///
/// # Safety
/// `p` is NULL or points to a NUL-terminated string.
unsafe fn opt_str(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: non-NULL and NUL-terminated by the caller's contract.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// A slice from a C array; `None` when the pointer is NULL but the length is not zero.
///
/// # Safety
/// If non-NULL, `p` points to `n` valid elements.
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-NULL with n elements by the caller's contract.
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

/// A mutable slice from a C array; `None` when the pointer is NULL but the length is not zero.
///
/// # Safety
/// If non-NULL, `p` points to `n` writable elements.
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        // SAFETY: non-NULL with n writable elements by the caller's contract.
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".to_string()
    }
}

/// A logger closure calling the importer's C logger with the literal format `"%s"`.
fn c_logger(callbacks: Fmi2CallbackFunctions, instance_name: &str) -> LogFn {
    let name = CString::new(instance_name.replace('\0', " ")).unwrap_or_default();
    Box::new(
        move |status: Status, category: LogCategory, message: &str| {
            let Some(logger) = callbacks.logger else {
                return;
            };
            let msg = CString::new(message.replace('\0', " ")).unwrap_or_default();
            let cat = CString::new(category.name()).unwrap_or_default();
            // SAFETY: the importer gave this function pointer for exactly this use; every string is a
            // valid NUL-terminated C string that outlives the call, and the format "%s" consumes the one
            // vararg we pass.
            unsafe {
                logger(
                    callbacks.component_environment,
                    name.as_ptr(),
                    status.raw(),
                    cat.as_ptr(),
                    c"%s".as_ptr(),
                    msg.as_ptr(),
                );
            }
        },
    )
}

/// Runs `f` on the instance behind `c` after the state check for `call`, with panics contained.
/// Inlined into each C function (issue 11: a call and a second prologue per call otherwise).
///
/// # Safety
/// `c` is NULL or a handle returned by [`instantiate`] for the same `M` and not yet freed.
#[inline]
unsafe fn with<M: FmuModel>(
    c: Fmi2Component,
    call: Call,
    function: &str,
    f: impl FnOnce(&mut Handle<M>) -> Status,
) -> Fmi2Status {
    if c.is_null() || !is_live::<M>(c) {
        // Not an instance of this library (NULL, freed, foreign): nothing to log through.
        return Status::Error.raw();
    }
    // SAFETY: c is in the registry of live Handle<M>s of this library (inserted by `instantiate`,
    // removed by `free_instance`).
    let h = unsafe { &mut *(c as *mut Handle<M>) };
    if h.header.cookie != INSTANCE_COOKIE {
        return Status::Error.raw();
    }
    let result = catch_unwind(AssertUnwindSafe(|| {
        if let Err(s) = h.instance.check_state(call, function) {
            return s;
        }
        let s = f(h);
        h.instance.escalate(s)
    }));
    match result {
        Ok(s) => s.raw(),
        Err(payload) => h
            .instance
            .fatal(&format!(
                "panic in {function}: {}",
                panic_message(&*payload)
            ))
            .raw(),
    }
}

/// fmi2Instantiate.
///
/// # Safety
/// Pointer arguments are NULL or valid as FMI 2.0 specifies.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate<M: FmuModel>(
    guid_expected: &str,
    instance_name: Fmi2String,
    fmu_type: c_int,
    fmu_guid: Fmi2String,
    resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    logging_on: Fmi2Boolean,
) -> Fmi2Component {
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        // SAFETY: non-NULL, and points to the importer's callback struct for this call; we copy it.
        let callbacks = unsafe { *functions };
        // SAFETY: C strings from the importer, NULL or NUL-terminated.
        let (name, guid, res) = unsafe {
            (
                opt_str(instance_name),
                opt_str(fmu_guid),
                opt_str(resource_location),
            )
        };
        let name_for_log = name.clone().unwrap_or_default();
        let logger = c_logger(callbacks, &name_for_log);
        let Some(name) = name else {
            let mut l = logger;
            l(
                Status::Error,
                LogCategory::Error,
                "fmi2Instantiate: instanceName is NULL",
            );
            return std::ptr::null_mut();
        };
        if fmu_type != FMI2_CO_SIMULATION && fmu_type != FMI2_MODEL_EXCHANGE {
            let mut l = logger;
            l(
                Status::Error,
                LogCategory::Error,
                &format!(
                    "fmi2Instantiate: fmuType = {fmu_type} is not an fmi2Type (0 = fmi2ModelExchange, \
                     1 = fmi2CoSimulation); {} supports Co-Simulation only",
                    M::info().model_identifier
                ),
            );
            return std::ptr::null_mut();
        }
        match Instance::<M>::instantiate(
            &name,
            fmu_type == FMI2_CO_SIMULATION,
            guid.as_deref(),
            guid_expected,
            res.as_deref(),
            logging_on != FMI2_FALSE,
            logger,
        ) {
            Ok(instance) => {
                let c = Box::into_raw(Box::new(Handle {
                    header: Header {
                        cookie: INSTANCE_COOKIE,
                        model: TypeId::of::<M>(),
                    },
                    instance,
                    states: HashSet::new(),
                })) as Fmi2Component;
                register(&mut registry(), c as usize);
                c
            }
            Err(_) => std::ptr::null_mut(),
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// fmi2FreeInstance: frees the instance and any FMU states the importer did not free.
///
/// # Safety
/// `c` is NULL or a live handle for `M`.
pub unsafe fn free_instance<M: FmuModel>(c: Fmi2Component) {
    if c.is_null() {
        return;
    }
    let _ = catch_unwind(AssertUnwindSafe(|| {
        {
            // Checked and removed under the lock, so that of two racing frees one frees.
            let (mut list, a) = (registry(), c as usize);
            // SAFETY: read only once registered.
            let live =
                (in_fast(a) || list.contains(&a)) && unsafe { model_of(a) } == TypeId::of::<M>();
            if !live || !unregister(&mut list, a) {
                // Freed already, never issued, another library's or another model's: nothing
                // to free.
                return;
            }
        }
        // SAFETY: c was in the registry of live handles, so it came from `instantiate` and was not
        // freed; it has just been removed, so no later call can reach it.
        let h = unsafe { &mut *(c as *mut Handle<M>) };
        if h.header.cookie != INSTANCE_COOKIE {
            return;
        }
        h.header.cookie = 0;
        for &p in &h.states {
            // SAFETY: every pointer in `states` came from Box::into_raw of a Core<M>.
            drop(unsafe { Box::from_raw(p as *mut Core<M>) });
        }
        // SAFETY: the handle came from Box::into_raw in `instantiate`.
        drop(unsafe { Box::from_raw(c as *mut Handle<M>) });
    }));
}

/// fmi2SetDebugLogging.
///
/// # Safety
/// `categories` is NULL or points to `n` C strings.
pub unsafe fn set_debug_logging<M: FmuModel>(
    c: Fmi2Component,
    on: Fmi2Boolean,
    n: usize,
    categories: *const Fmi2String,
) -> Fmi2Status {
    let f = "fmi2SetDebugLogging";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::SetDebugLogging, f, |h| {
            let Some(cats) = CArray::new(categories, n) else {
                return h
                    .instance
                    .bad_argument(f, "categories is NULL but nCategories > 0");
            };
            // Each name is read and checked before the next; at most one entry per declared
            // category is kept, so nothing grows with nCategories.
            let mut refs: Vec<&'static str> = Vec::new();
            for k in 0..n {
                let Some(name) = opt_str(cats.at(k)) else {
                    return h.instance.bad_argument(f, "a category name is NULL");
                };
                match LogCategory::ALL.iter().find(|c| c.name() == name) {
                    Some(cat) if !refs.contains(&cat.name()) => refs.push(cat.name()),
                    Some(_) => {}
                    // Unknown: the instance refuses it with the list of declared categories.
                    None => return h.instance.set_debug_logging(on != FMI2_FALSE, &[&name]),
                }
            }
            h.instance.set_debug_logging(on != FMI2_FALSE, &refs)
        })
    }
}

/// fmi2SetupExperiment.
///
/// # Safety
/// `c` is NULL or a live handle for `M`.
pub unsafe fn setup_experiment<M: FmuModel>(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start: f64,
    stop_defined: Fmi2Boolean,
    stop: f64,
) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::SetupExperiment, "fmi2SetupExperiment", |h| {
            let stop = (stop_defined != FMI2_FALSE).then_some(stop);
            h.instance.setup_experiment(start, stop)
        })
    }
}

macro_rules! simple {
    ($(#[$doc:meta])* $name:ident, $call:expr, $fname:literal, $method:ident) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `c` is NULL or a live handle for `M`.
        pub unsafe fn $name<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
            // SAFETY: forwarded contract.
            unsafe { with::<M>(c, $call, $fname, |h| h.instance.$method()) }
        }
    };
}

simple!(
    /// fmi2EnterInitializationMode.
    enter_initialization_mode,
    Call::EnterInitializationMode,
    "fmi2EnterInitializationMode",
    enter_initialization_mode
);
simple!(
    /// fmi2ExitInitializationMode.
    exit_initialization_mode,
    Call::ExitInitializationMode,
    "fmi2ExitInitializationMode",
    exit_initialization_mode
);
simple!(
    /// fmi2Terminate.
    terminate,
    Call::Terminate,
    "fmi2Terminate",
    terminate
);
simple!(
    /// fmi2Reset.
    reset,
    Call::Reset,
    "fmi2Reset",
    reset
);

/// The message for a NULL array with a length above zero.
const NULL_ARRAY: &str = "vr or value is NULL but nvr > 0";

macro_rules! getter {
    ($(#[$doc:meta])* $name:ident, $fname:literal, $cty:ty, $method:ident, $sink:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `vr` and `value` are NULL or point to `nvr` elements (only as many as are visited are
        /// touched: the first unknown reference ends the call).
        pub unsafe fn $name<M: FmuModel>(
            c: Fmi2Component,
            vr: *const u32,
            nvr: usize,
            value: *mut $cty,
        ) -> Fmi2Status {
            let f = $fname;
            // SAFETY: forwarded contract.
            unsafe {
                with::<M>(c, Call::Get, f, |h| {
                    match (CArray::new(vr, nvr), CArrayMut::new(value, nvr)) {
                        (Some(v), Some(out)) => h.instance.$method(
                            nvr,
                            // By value (`move`, the array itself as the sink), so the loops
                            // hold the arrays' pointers and lengths in registers instead of
                            // reloading them through a reference after every write.
                            move |k| v.at(k),
                            $sink(out),
                        ),
                        _ => h.instance.bad_argument(f, NULL_ARRAY),
                    }
                })
            }
        }
    };
}

macro_rules! setter {
    ($(#[$doc:meta])* $name:ident, $fname:literal, $cty:ty, $method:ident, $conv:expr) => {
        $(#[$doc])*
        ///
        /// # Safety
        /// `vr` and `value` are NULL or point to `nvr` elements (each is checked before the next is
        /// read; the first refused element ends the call).
        pub unsafe fn $name<M: FmuModel>(
            c: Fmi2Component,
            vr: *const u32,
            nvr: usize,
            value: *const $cty,
        ) -> Fmi2Status {
            let f = $fname;
            // SAFETY: forwarded contract.
            unsafe {
                with::<M>(c, Call::Set, f, |h| {
                    match (CArray::new(vr, nvr), CArray::new(value, nvr)) {
                        (Some(v), Some(x)) => {
                            h.instance
                                .$method(nvr, move |k| v.at(k), move |k| $conv(x.at(k)))
                        }
                        _ => h.instance.bad_argument(f, NULL_ARRAY),
                    }
                })
            }
        }
    };
}

getter!(
    /// fmi2GetReal.
    get_real,
    "fmi2GetReal",
    f64,
    get_real_with,
    std::convert::identity
);
getter!(
    /// fmi2GetInteger.
    get_integer,
    "fmi2GetInteger",
    c_int,
    get_integer_with,
    std::convert::identity
);
getter!(
    /// fmi2GetBoolean (written as `int` 0/1).
    get_boolean,
    "fmi2GetBoolean",
    Fmi2Boolean,
    get_boolean_with,
    BooleanArray
);
setter!(
    /// fmi2SetReal.
    set_real,
    "fmi2SetReal",
    f64,
    set_real_with,
    |x: f64| x
);
setter!(
    /// fmi2SetInteger.
    set_integer,
    "fmi2SetInteger",
    c_int,
    set_integer_with,
    |x: c_int| x
);
setter!(
    /// fmi2SetBoolean (any non-zero `int` is true).
    set_boolean,
    "fmi2SetBoolean",
    Fmi2Boolean,
    set_boolean_with,
    |x: Fmi2Boolean| x != FMI2_FALSE
);

/// fmi2GetString: this FMU has no String variables.
///
/// # Safety
/// `vr` is NULL or points to `nvr` elements (only the first is read).
pub unsafe fn get_string<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *mut Fmi2String,
) -> Fmi2Status {
    let f = "fmi2GetString";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::Get, f, |h| {
            match (CArray::new(vr, nvr), CArrayMut::new(value, nvr)) {
                (Some(v), Some(_)) => h.instance.string_access(f, (nvr > 0).then(|| v.at(0))),
                _ => h.instance.bad_argument(f, NULL_ARRAY),
            }
        })
    }
}

/// fmi2SetString: this FMU has no String variables.
///
/// # Safety
/// `vr` is NULL or points to `nvr` elements (only the first is read).
pub unsafe fn set_string<M: FmuModel>(
    c: Fmi2Component,
    vr: *const u32,
    nvr: usize,
    value: *const Fmi2String,
) -> Fmi2Status {
    let f = "fmi2SetString";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::Set, f, |h| {
            match (CArray::new(vr, nvr), CArray::new(value, nvr)) {
                (Some(v), Some(_)) => h.instance.string_access(f, (nvr > 0).then(|| v.at(0))),
                _ => h.instance.bad_argument(f, NULL_ARRAY),
            }
        })
    }
}

/// The snapshot behind a state pointer we handed out, or an error status.
fn own_state<'a, M: FmuModel>(
    h: &'a mut Handle<M>,
    f: &str,
    s: Fmi2FmuState,
) -> Result<&'a mut Core<M>, Status> {
    if s.is_null() {
        return Err(h.instance.bad_argument(f, "FMUstate is NULL"));
    }
    if !h.states.contains(&(s as usize)) {
        return Err(h.instance.bad_argument(
            f,
            "FMUstate was not created by this instance or was already freed",
        ));
    }
    // SAFETY: the pointer is in `states`, so it came from Box::into_raw of a Core<M> and is live.
    Ok(unsafe { &mut *(s as *mut Core<M>) })
}

fn hand_out<M: FmuModel>(h: &mut Handle<M>, core: Core<M>) -> Fmi2FmuState {
    let p = Box::into_raw(Box::new(core)) as Fmi2FmuState;
    h.states.insert(p as usize);
    p
}

/// fmi2GetFMUstate: allocates a snapshot when `*state` is NULL, else overwrites it in place.
///
/// # Safety
/// `state` is NULL or points to a writable `fmi2FMUstate`.
pub unsafe fn get_fmu_state<M: FmuModel>(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    let f = "fmi2GetFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::FmuState, f, |h| {
            if state.is_null() {
                return h.instance.bad_argument(f, "FMUstate pointer is NULL");
            }
            let snap = h.instance.snapshot();
            if (*state).is_null() {
                *state = hand_out(h, snap);
                Status::Ok
            } else {
                match own_state(h, f, *state) {
                    Ok(core) => {
                        *core = snap;
                        Status::Ok
                    }
                    Err(s) => s,
                }
            }
        })
    }
}

/// fmi2SetFMUstate.
///
/// # Safety
/// `c` is NULL or a live handle for `M`.
pub unsafe fn set_fmu_state<M: FmuModel>(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    let f = "fmi2SetFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::FmuState, f, |h| match own_state(h, f, state) {
            Ok(core) => {
                let snap = core.clone();
                h.instance.restore(&snap);
                Status::Ok
            }
            Err(s) => s,
        })
    }
}

/// fmi2FreeFMUstate (NULL is a no-op).
///
/// # Safety
/// `state` is NULL or points to a `fmi2FMUstate`.
pub unsafe fn free_fmu_state<M: FmuModel>(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    let f = "fmi2FreeFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::FmuState, f, |h| {
            if state.is_null() || (*state).is_null() {
                return Status::Ok;
            }
            if let Err(s) = own_state(h, f, *state) {
                return s;
            }
            h.states.remove(&(*state as usize));
            drop(Box::from_raw(*state as *mut Core<M>));
            *state = std::ptr::null_mut();
            Status::Ok
        })
    }
}

/// fmi2SerializedFMUstateSize.
///
/// # Safety
/// `size` is NULL or writable.
pub unsafe fn serialized_size<M: FmuModel>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    size: *mut usize,
) -> Fmi2Status {
    let f = "fmi2SerializedFMUstateSize";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::FmuState, f, |h| {
            if size.is_null() {
                return h.instance.bad_argument(f, "size is NULL");
            }
            let core = match own_state(h, f, state) {
                Ok(core) => core.clone(),
                Err(s) => return s,
            };
            match h.instance.serialize(&core) {
                Ok(bytes) => {
                    *size = bytes.len();
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// fmi2SerializeFMUstate: writes exactly `size` bytes.
///
/// # Safety
/// `bytes` is NULL or points to `size` writable bytes.
pub unsafe fn serialize_state<M: FmuModel>(
    c: Fmi2Component,
    state: Fmi2FmuState,
    bytes: *mut Fmi2Byte,
    size: usize,
) -> Fmi2Status {
    let f = "fmi2SerializeFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::FmuState, f, |h| {
            let core = match own_state(h, f, state) {
                Ok(core) => core.clone(),
                Err(s) => return s,
            };
            let data = match h.instance.serialize(&core) {
                Ok(d) => d,
                Err(s) => return s,
            };
            if data.len() != size {
                let msg = format!(
                    "size {size} differs from fmi2SerializedFMUstateSize = {}",
                    data.len()
                );
                return h.instance.bad_argument(f, &msg);
            }
            match slice_mut(bytes as *mut u8, size) {
                Some(out) => {
                    out.copy_from_slice(&data);
                    Status::Ok
                }
                None => h.instance.bad_argument(f, "serializedState is NULL"),
            }
        })
    }
}

/// fmi2DeSerializeFMUstate: validates the bytes and creates a new snapshot (or overwrites `*state`).
///
/// # Safety
/// `bytes` is NULL or points to `size` bytes; `state` is NULL or writable.
pub unsafe fn deserialize_state<M: FmuModel>(
    c: Fmi2Component,
    bytes: *const Fmi2Byte,
    size: usize,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    let f = "fmi2DeSerializeFMUstate";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::FmuState, f, |h| {
            if state.is_null() {
                return h.instance.bad_argument(f, "FMUstate pointer is NULL");
            }
            let Some(raw) = CArray::new(bytes as *const u8, size) else {
                return h.instance.bad_argument(f, "serializedState is NULL");
            };
            // The header alone first: it records the payload length, so a `size` that lies is
            // refused before any byte beyond the header is read.
            let n_head = size.min(STATE_HEADER_LEN);
            let mut header = [0u8; STATE_HEADER_LEN];
            for (k, b) in header.iter_mut().enumerate().take(n_head) {
                *b = raw.at(k);
            }
            let s = h.instance.check_state_header(&header[..n_head], size);
            if s != Status::Ok {
                return s;
            }
            let Some(data) = slice(bytes as *const u8, size) else {
                return h.instance.bad_argument(f, "serializedState is NULL");
            };
            let core = match h.instance.deserialize(data) {
                Ok(core) => core,
                Err(s) => return s,
            };
            if (*state).is_null() {
                *state = hand_out(h, core);
                Status::Ok
            } else {
                match own_state(h, f, *state) {
                    Ok(existing) => {
                        *existing = core;
                        Status::Ok
                    }
                    Err(s) => s,
                }
            }
        })
    }
}

/// fmi2GetDirectionalDerivative.
///
/// # Safety
/// Arrays are NULL or of the given lengths.
pub unsafe fn directional_derivative<M: FmuModel>(
    c: Fmi2Component,
    unknown: *const u32,
    n_unknown: usize,
    known: *const u32,
    n_known: usize,
    dv_known: *const f64,
    dv_unknown: *mut f64,
) -> Fmi2Status {
    let f = "fmi2GetDirectionalDerivative";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::DirectionalDerivative, f, |h| {
            let (Some(u), Some(k)) = (CArray::new(unknown, n_unknown), CArray::new(known, n_known))
            else {
                return h
                    .instance
                    .bad_argument(f, "an array is NULL but its length is > 0");
            };
            // Every reference is checked, one at a time, before any array is taken whole.
            let s =
                h.instance
                    .check_derivative_references(n_unknown, &|i| u.at(i), n_known, &|i| k.at(i));
            if s != Status::Ok {
                return s;
            }
            match (
                slice(unknown, n_unknown),
                slice(known, n_known),
                slice(dv_known, n_known),
                slice_mut(dv_unknown, n_unknown),
            ) {
                (Some(u), Some(k), Some(dk), Some(du)) => {
                    h.instance.directional_derivative(u, k, dk, du)
                }
                _ => h
                    .instance
                    .bad_argument(f, "an array is NULL but its length is > 0"),
            }
        })
    }
}

/// fmi2SetRealInputDerivatives: not supported (`canInterpolateInputs="false"`).
///
/// # Safety
/// `c` is NULL or a live handle for `M`.
pub unsafe fn set_real_input_derivatives<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    let f = "fmi2SetRealInputDerivatives";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::SetRealInputDerivatives, f, |h| {
            h.instance
                .bad_argument(f, "not supported (canInterpolateInputs=\"false\")")
        })
    }
}

/// fmi2GetRealOutputDerivatives: not supported (`maxOutputDerivativeOrder="0"`).
///
/// # Safety
/// `c` is NULL or a live handle for `M`.
pub unsafe fn get_real_output_derivatives<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    let f = "fmi2GetRealOutputDerivatives";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::GetRealOutputDerivatives, f, |h| {
            h.instance
                .bad_argument(f, "not supported (maxOutputDerivativeOrder=\"0\")")
        })
    }
}

/// fmi2DoStep.
///
/// # Safety
/// `c` is NULL or a live handle for `M`.
pub unsafe fn do_step<M: FmuModel>(c: Fmi2Component, tc: f64, h_step: f64) -> Fmi2Status {
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::DoStep, "fmi2DoStep", |h| {
            h.instance.do_step(tc, h_step)
        })
    }
}

/// fmi2CancelStep: only legal while an asynchronous step is pending, which never happens.
///
/// # Safety
/// `c` is NULL or a live handle for `M`.
pub unsafe fn cancel_step<M: FmuModel>(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: forwarded contract (the state check refuses it in every state).
    unsafe { with::<M>(c, Call::CancelStep, "fmi2CancelStep", |_| Status::Error) }
}

/// fmi2GetStatus: nothing to serve (steps are synchronous): fmi2Discard.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    let f = "fmi2GetStatus";
    // SAFETY: forwarded contract.
    unsafe { with::<M>(c, Call::GetStatus, f, |h| h.instance.cannot_serve(f, kind)) }
}

/// fmi2GetRealStatus: serves fmi2LastSuccessfulTime.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_real_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    value: *mut f64,
) -> Fmi2Status {
    let f = "fmi2GetRealStatus";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::GetStatus, f, |h| {
            if value.is_null() {
                return h.instance.bad_argument(f, "value is NULL");
            }
            match h.instance.get_real_status(kind) {
                Ok(x) => {
                    *value = x;
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// fmi2GetIntegerStatus: nothing to serve: fmi2Discard.
///
/// # Safety
/// `c` is NULL or a live handle for `M`.
pub unsafe fn get_integer_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut c_int,
) -> Fmi2Status {
    let f = "fmi2GetIntegerStatus";
    // SAFETY: forwarded contract.
    unsafe { with::<M>(c, Call::GetStatus, f, |h| h.instance.cannot_serve(f, kind)) }
}

/// fmi2GetBooleanStatus: serves fmi2Terminated.
///
/// # Safety
/// `value` is NULL or writable.
pub unsafe fn get_boolean_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    value: *mut Fmi2Boolean,
) -> Fmi2Status {
    let f = "fmi2GetBooleanStatus";
    // SAFETY: forwarded contract.
    unsafe {
        with::<M>(c, Call::GetStatus, f, |h| {
            if value.is_null() {
                return h.instance.bad_argument(f, "value is NULL");
            }
            match h.instance.get_boolean_status(kind) {
                Ok(b) => {
                    *value = if b { FMI2_TRUE } else { FMI2_FALSE };
                    Status::Ok
                }
                Err(s) => s,
            }
        })
    }
}

/// fmi2GetStringStatus: nothing to serve: fmi2Discard.
///
/// # Safety
/// `c` is NULL or a live handle for `M`.
pub unsafe fn get_string_status<M: FmuModel>(
    c: Fmi2Component,
    kind: c_int,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    let f = "fmi2GetStringStatus";
    // SAFETY: forwarded contract.
    unsafe { with::<M>(c, Call::GetStatus, f, |h| h.instance.cannot_serve(f, kind)) }
}

/// Emits the 34 FMI 2.0 co-simulation functions for a model type, as unmangled `extern "C"`
/// symbols. Invoke it once, in the model's cdylib crate:
///
/// ```ignore
/// hssv::export_fmu!(hssv::fmus::longitudinal::HssvLongitudinal);
/// ```
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        mod __fmi2_exports {
            #![allow(
                non_snake_case,
                missing_docs,
                unused_imports,
                clippy::missing_safety_doc
            )]
            use super::*;
            use std::ffi::{c_char, c_int};
            use $crate::fmi2::export as ex;
            use $crate::fmi2::types::*;
            type M = $model;

            fn guid() -> &'static str {
                static GUID: std::sync::OnceLock<String> = std::sync::OnceLock::new();
                GUID.get_or_init($crate::fmi2::xml::guid::<M>)
            }

            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
                c"default".as_ptr()
            }
            #[unsafe(no_mangle)]
            pub extern "C" fn fmi2GetVersion() -> *const c_char {
                c"2.0".as_ptr()
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetDebugLogging(
                c: Fmi2Component,
                on: Fmi2Boolean,
                n: usize,
                cats: *const Fmi2String,
            ) -> Fmi2Status {
                unsafe { ex::set_debug_logging::<M>(c, on, n, cats) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Instantiate(
                name: Fmi2String,
                ty: c_int,
                guid_in: Fmi2String,
                res: Fmi2String,
                functions: *const Fmi2CallbackFunctions,
                visible: Fmi2Boolean,
                logging: Fmi2Boolean,
            ) -> Fmi2Component {
                let g = std::panic::catch_unwind(guid).unwrap_or("");
                unsafe {
                    ex::instantiate::<M>(g, name, ty, guid_in, res, functions, visible, logging)
                }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
                unsafe { ex::free_instance::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetupExperiment(
                c: Fmi2Component,
                tol_def: Fmi2Boolean,
                tol: f64,
                start: f64,
                stop_def: Fmi2Boolean,
                stop: f64,
            ) -> Fmi2Status {
                unsafe { ex::setup_experiment::<M>(c, tol_def, tol, start, stop_def, stop) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
                unsafe { ex::enter_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
                unsafe { ex::exit_initialization_mode::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
                unsafe { ex::terminate::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
                unsafe { ex::reset::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetReal(
                c: Fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut f64,
            ) -> Fmi2Status {
                unsafe { ex::get_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetInteger(
                c: Fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut c_int,
            ) -> Fmi2Status {
                unsafe { ex::get_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBoolean(
                c: Fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut Fmi2Boolean,
            ) -> Fmi2Status {
                unsafe { ex::get_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetString(
                c: Fmi2Component,
                vr: *const u32,
                n: usize,
                v: *mut Fmi2String,
            ) -> Fmi2Status {
                unsafe { ex::get_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetReal(
                c: Fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const f64,
            ) -> Fmi2Status {
                unsafe { ex::set_real::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetInteger(
                c: Fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const c_int,
            ) -> Fmi2Status {
                unsafe { ex::set_integer::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetBoolean(
                c: Fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const Fmi2Boolean,
            ) -> Fmi2Status {
                unsafe { ex::set_boolean::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetString(
                c: Fmi2Component,
                vr: *const u32,
                n: usize,
                v: *const Fmi2String,
            ) -> Fmi2Status {
                unsafe { ex::set_string::<M>(c, vr, n, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetFMUstate(
                c: Fmi2Component,
                s: *mut Fmi2FmuState,
            ) -> Fmi2Status {
                unsafe { ex::get_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetFMUstate(
                c: Fmi2Component,
                s: Fmi2FmuState,
            ) -> Fmi2Status {
                unsafe { ex::set_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2FreeFMUstate(
                c: Fmi2Component,
                s: *mut Fmi2FmuState,
            ) -> Fmi2Status {
                unsafe { ex::free_fmu_state::<M>(c, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
                c: Fmi2Component,
                s: Fmi2FmuState,
                size: *mut usize,
            ) -> Fmi2Status {
                unsafe { ex::serialized_size::<M>(c, s, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SerializeFMUstate(
                c: Fmi2Component,
                s: Fmi2FmuState,
                b: *mut Fmi2Byte,
                size: usize,
            ) -> Fmi2Status {
                unsafe { ex::serialize_state::<M>(c, s, b, size) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
                c: Fmi2Component,
                b: *const Fmi2Byte,
                size: usize,
                s: *mut Fmi2FmuState,
            ) -> Fmi2Status {
                unsafe { ex::deserialize_state::<M>(c, b, size, s) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
                c: Fmi2Component,
                u: *const u32,
                nu: usize,
                k: *const u32,
                nk: usize,
                dk: *const f64,
                du: *mut f64,
            ) -> Fmi2Status {
                unsafe { ex::directional_derivative::<M>(c, u, nu, k, nk, dk, du) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
                c: Fmi2Component,
                _vr: *const u32,
                _n: usize,
                _order: *const c_int,
                _v: *const f64,
            ) -> Fmi2Status {
                unsafe { ex::set_real_input_derivatives::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
                c: Fmi2Component,
                _vr: *const u32,
                _n: usize,
                _order: *const c_int,
                _v: *mut f64,
            ) -> Fmi2Status {
                unsafe { ex::get_real_output_derivatives::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2DoStep(
                c: Fmi2Component,
                t: f64,
                h: f64,
                _no_prior: Fmi2Boolean,
            ) -> Fmi2Status {
                unsafe { ex::do_step::<M>(c, t, h) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
                unsafe { ex::cancel_step::<M>(c) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStatus(
                c: Fmi2Component,
                k: c_int,
                v: *mut c_int,
            ) -> Fmi2Status {
                unsafe { ex::get_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetRealStatus(
                c: Fmi2Component,
                k: c_int,
                v: *mut f64,
            ) -> Fmi2Status {
                unsafe { ex::get_real_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetIntegerStatus(
                c: Fmi2Component,
                k: c_int,
                v: *mut c_int,
            ) -> Fmi2Status {
                unsafe { ex::get_integer_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetBooleanStatus(
                c: Fmi2Component,
                k: c_int,
                v: *mut Fmi2Boolean,
            ) -> Fmi2Status {
                unsafe { ex::get_boolean_status::<M>(c, k, v) }
            }
            #[unsafe(no_mangle)]
            pub unsafe extern "C" fn fmi2GetStringStatus(
                c: Fmi2Component,
                k: c_int,
                v: *mut Fmi2String,
            ) -> Fmi2Status {
                unsafe { ex::get_string_status::<M>(c, k, v) }
            }
        }
    };
}
