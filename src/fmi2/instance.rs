//! One FMU instance in safe Rust: the call-sequence state machine, argument checks, status
//! escalation, logging, and FMU state snapshots with their serialized form.
//!
//! The C functions of [`super::export`] only convert pointers and catch panics; every rule of the
//! standard lives here, where it is testable without a C importer. The instance is generic over the
//! model and knows nothing of its physics.

use super::model::{
    Access, BaseType, Causality, FmuModel, Initial, Log, LogCategory, ModelError, StepError,
    Variability, Variable,
};
use super::types::Status;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// The states of a co-simulation slave (FMI 2.0 section 4.2.4). Asynchronous stepping is not
/// supported, so `stepInProgress` and `stepCanceled` never occur.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum State {
    /// After fmi2Instantiate or fmi2Reset.
    Instantiated,
    /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
    InitializationMode,
    /// After initialization or a successful step.
    StepComplete,
    /// A step ended in fmi2Discard.
    StepFailed,
    /// After fmi2Terminate.
    Terminated,
    /// A call returned fmi2Error: only Get*, Reset, FreeInstance and SetFMUstate remain.
    Error,
    /// A call returned fmi2Fatal: nothing but FreeInstance.
    Fatal,
}

impl State {
    const fn bit(self) -> u8 {
        1 << (self as u8)
    }
}

/// The FMI functions, grouped by their allowed states.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Call {
    /// fmi2SetDebugLogging.
    SetDebugLogging,
    /// fmi2SetupExperiment.
    SetupExperiment,
    /// fmi2EnterInitializationMode.
    EnterInitializationMode,
    /// fmi2ExitInitializationMode.
    ExitInitializationMode,
    /// fmi2Terminate.
    Terminate,
    /// fmi2Reset.
    Reset,
    /// fmi2GetReal/Integer/Boolean/String.
    Get,
    /// fmi2SetReal/Integer/Boolean/String (each variable is checked again, see `settable_in`).
    Set,
    /// fmi2Get/Set/FreeFMUstate, fmi2SerializedFMUstateSize, fmi2(De)SerializeFMUstate.
    FmuState,
    /// fmi2GetDirectionalDerivative.
    DirectionalDerivative,
    /// fmi2DoStep.
    DoStep,
    /// fmi2CancelStep.
    CancelStep,
    /// fmi2Get*Status.
    GetStatus,
    /// fmi2SetRealInputDerivatives.
    SetRealInputDerivatives,
    /// fmi2GetRealOutputDerivatives.
    GetRealOutputDerivatives,
}

use State as S;

/// Why fmi2Instantiate refused (the Display text is the message logged to the importer).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InstantiateError {
    /// instanceName is empty or blank.
    #[error("fmi2Instantiate: instanceName is empty")]
    EmptyName,
    /// Model Exchange was requested of a Co-Simulation-only FMU.
    #[error(
        "fmi2Instantiate: {model} supports Co-Simulation only, but Model Exchange was requested"
    )]
    ModelExchange {
        /// The model identifier.
        model: &'static str,
    },
    /// fmuGUID is NULL.
    #[error("fmi2Instantiate: fmuGUID is NULL")]
    NullGuid,
    /// fmuGUID is not this binary's.
    #[error(
        "fmi2Instantiate: fmuGUID {given} does not match this binary's GUID {expected} (the \
         modelDescription.xml and the shared library are from different builds)"
    )]
    GuidMismatch {
        /// The GUID the importer passed.
        given: String,
        /// This binary's GUID.
        expected: String,
    },
    /// The model needs its resources and fmuResourceLocation gives no readable folder.
    #[error(
        "fmi2Instantiate: fmuResourceLocation {location:?} is not a file URI this FMU can read its \
         resources/ from"
    )]
    Resources {
        /// The location passed.
        location: Option<String>,
    },
    /// The model refused to build (its resources, say).
    #[error("fmi2Instantiate: {0}")]
    Model(ModelError),
}

const fn mask(states: &[State]) -> u8 {
    let mut m = 0;
    let mut i = 0;
    while i < states.len() {
        m |= states[i].bit();
        i += 1;
    }
    m
}

impl Call {
    /// The states in which the function may be called (the standard's table as data).
    #[inline]
    pub const fn allowed(self) -> u8 {
        match self {
            Call::SetDebugLogging => mask(&[
                S::Instantiated,
                S::InitializationMode,
                S::StepComplete,
                S::StepFailed,
                S::Terminated,
                S::Error,
            ]),
            Call::SetupExperiment | Call::EnterInitializationMode => mask(&[S::Instantiated]),
            Call::ExitInitializationMode => mask(&[S::InitializationMode]),
            Call::Terminate => mask(&[S::StepComplete, S::StepFailed]),
            Call::Reset => mask(&[
                S::Instantiated,
                S::InitializationMode,
                S::StepComplete,
                S::StepFailed,
                S::Terminated,
                S::Error,
            ]),
            Call::Get => mask(&[
                S::InitializationMode,
                S::StepComplete,
                S::StepFailed,
                S::Terminated,
                S::Error,
            ]),
            Call::Set => mask(&[S::Instantiated, S::InitializationMode, S::StepComplete]),
            Call::FmuState => mask(&[
                S::Instantiated,
                S::InitializationMode,
                S::StepComplete,
                S::StepFailed,
                S::Terminated,
                S::Error,
            ]),
            Call::DirectionalDerivative => mask(&[
                S::InitializationMode,
                S::StepComplete,
                S::StepFailed,
                S::Terminated,
            ]),
            Call::DoStep => mask(&[S::StepComplete]),
            // Only legal while an asynchronous step is pending, which never happens here.
            Call::CancelStep => 0,
            Call::GetStatus => mask(&[S::StepComplete, S::StepFailed, S::Terminated]),
            Call::SetRealInputDerivatives => mask(&[S::InitializationMode, S::StepComplete]),
            Call::GetRealOutputDerivatives => {
                mask(&[S::StepComplete, S::StepFailed, S::Terminated])
            }
        }
    }

    /// Whether the function may be called in `state`.
    #[inline]
    pub fn allowed_in(self, state: State) -> bool {
        self.allowed() & state.bit() != 0
    }
}

/// Whether a variable may be set in a given state (FMI 2.0 section 4.2.4): parameters and
/// `initial="exact"` variables before and during initialization, `approx` ones only before it,
/// inputs always (also in `Instantiated`, leniently, because fmpy sets inputs from start values
/// there), tunable parameters also after initialization.
pub fn settable_in<M>(v: &Variable<M>, state: State) -> bool {
    if !v.access.settable() {
        return false;
    }
    match state {
        State::Instantiated => {
            v.causality == Causality::Input
                || matches!(
                    v.effective_initial(),
                    Some(Initial::Exact | Initial::Approx)
                )
        }
        State::InitializationMode => {
            v.causality == Causality::Input || v.effective_initial() == Some(Initial::Exact)
        }
        State::StepComplete => {
            v.causality == Causality::Input
                || (v.causality == Causality::Parameter && v.variability == Variability::Tunable)
        }
        _ => false,
    }
}

/// The snapshot-able part of an instance: everything a fmi2FMUstate holds.
#[derive(Clone, Serialize, Deserialize)]
pub struct Core<M> {
    /// The model (parameters, inputs, outputs, internal state and history).
    pub model: M,
    /// Call-sequence state.
    pub state: State,
    /// Current communication time (s).
    pub time: f64,
    /// startTime of fmi2SetupExperiment (s).
    pub start_time: f64,
    /// stopTime, if the master defined one (s).
    pub stop_time: Option<f64>,
    /// Whether fmi2SetupExperiment was called since instantiation or reset.
    pub experiment_set: bool,
    /// fmi2LastSuccessfulTime (s).
    pub last_successful_time: f64,
    /// fmi2Terminated: set when a step was discarded, so that fmpy stops instead of retrying.
    pub terminated: bool,
    /// The values of the table's Real outputs and locals ([`VarTable`]'s `computed`), read by the
    /// last call that computed them; empty when the model changed since. fmi2GetReal answers from
    /// it instead of calling one getter per value through a function pointer (a mispredicted
    /// indirect call each, most of the master's overhead per step; issue 11). Derived data: not
    /// serialized, and a restored state rebuilds it at its next step.
    #[serde(skip)]
    computed: Vec<f64>,
    /// Variables were set since the outputs were last brought up to date, so the next read
    /// refreshes them first: in initialization mode by [`FmuModel::initialization_outputs`], after
    /// a step by [`FmuModel::inputs_changed`] (outputs with direct feedthrough). Lazy, so that a
    /// master that sets the inputs and then steps, as every master does each step, pays for no
    /// refresh that a step recomputes anyway (issue 11). Part of a snapshot: a restored state
    /// refreshes as the saved one would have.
    outputs_stale: bool,
}

impl<M> Core<M> {
    fn fresh(model: M) -> Self {
        Core {
            model,
            state: State::Instantiated,
            time: 0.0,
            start_time: 0.0,
            stop_time: None,
            experiment_set: false,
            last_successful_time: 0.0,
            terminated: false,
            computed: Vec::new(),
            outputs_stale: false,
        }
    }
}

/// Lookup of the variable table by value reference, per base type.
pub struct VarTable<M> {
    /// The model's variables, in `modelDescription.xml` order.
    pub vars: Vec<Variable<M>>,
    index: VrIndex<M>,
    /// The Real outputs and locals: the getters [`Instance::non_finite_output`] checks after every
    /// call that computes outputs (a list, so that it does not walk the parameters).
    computed: Vec<fn(&M) -> f64>,
}

/// What a get or a checked set of one value reference needs, gathered once per table so that the
/// getters' and setters' loops do a few loads per value instead of matching on the variable's
/// causality, initial, access and optional bounds each time (issue 11: `check_write` and the
/// lookups were half the cost of fmi2SetReal).
struct Slot<M, T> {
    /// Index of the variable in [`VarTable::vars`].
    var: u32,
    /// The states it may be set in: [`settable_in`] of every [`State`], one bit each
    /// ([`State::bit`]); 0 when it has no setter.
    settable: u8,
    /// The domain a written value must lie in: `min` and `max`, or -/+`f64::MAX` without one, so
    /// that the one test `lo <= x && x <= hi` also refuses NaN and the infinities.
    lo: f64,
    hi: f64,
    get: fn(&M) -> T,
    set: Option<fn(&mut M, T)>,
}

// Manual impls: a derive would ask `M: Clone`, but the slot only holds function pointers to `M`.
impl<M, T> Clone for Slot<M, T> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<M, T> Copy for Slot<M, T> {}

impl<M, T> Slot<M, T> {
    /// The slot of variable `var` (`v`).
    fn new(var: usize, v: &Variable<M>, get: fn(&M) -> T, set: Option<fn(&mut M, T)>) -> Self {
        let settable = ALL_STATES
            .into_iter()
            .filter(|&s| settable_in(v, s))
            .fold(0, |mask, s| mask | s.bit());
        Slot {
            var: var as u32,
            settable,
            lo: v.min.filter(|&m| m > -f64::MAX).unwrap_or(-f64::MAX),
            hi: v.max.filter(|&m| m < f64::MAX).unwrap_or(f64::MAX),
            get,
            set,
        }
    }
}

/// Value reference → [`Slot`] of one base type: a dense table (the models number their references
/// from 0 in the hundreds), so that a get or set costs an array read, not a hash of every
/// reference (SipHash was a third of the closed loop's master overhead, issue 11). References
/// above [`Slots::DENSE_MAX`] go to a map.
struct Slots<M, T> {
    dense: Vec<Option<Slot<M, T>>>,
    /// What a write of each reference of `dense` is checked against, 24 bytes a reference
    /// instead of a slot's 40 and without its `Option`: the one table the setters' check pass
    /// reads when a write is accepted (issue 11). [`WriteCheck::NONE`] where `dense` has no slot.
    checks: Vec<WriteCheck>,
    /// The setter of each reference of `dense` (`None` where it has none or no slot), 8 bytes a
    /// reference: what the setters' store pass reads.
    setters: Vec<Option<Setter<M, T>>>,
    sparse: HashMap<u32, Slot<M, T>>,
}

/// A variable's setter.
type Setter<M, T> = fn(&mut M, T);

/// A [`Slot`]'s `settable`, `lo` and `hi`: a write of `x` in a state with bit `s` is accepted when
/// `settable & s != 0 && lo <= x && x <= hi`.
#[derive(Clone, Copy)]
struct WriteCheck {
    settable: u8,
    lo: f64,
    hi: f64,
}

impl WriteCheck {
    /// Accepts no write (no variable, or one that cannot be set in any state).
    const NONE: WriteCheck = WriteCheck {
        settable: 0,
        lo: 0.0,
        hi: 0.0,
    };

    /// Whether a write of `x` in the state with bit `state` passes (`lo`/`hi` are finite, so
    /// this also refuses NaN and the infinities, see [`Slot`]).
    #[inline]
    fn accepts(&self, state: u8, x: f64) -> bool {
        self.settable & state != 0 && self.lo <= x && x <= self.hi
    }
}

impl<M, T> Default for Slots<M, T> {
    fn default() -> Self {
        Slots {
            dense: Vec::new(),
            checks: Vec::new(),
            setters: Vec::new(),
            sparse: HashMap::new(),
        }
    }
}

impl<M, T> Slots<M, T> {
    const DENSE_MAX: u32 = 4096;

    fn insert(&mut self, vr: u32, slot: Slot<M, T>) {
        if vr <= Self::DENSE_MAX {
            if self.dense.len() <= vr as usize {
                self.dense.resize(vr as usize + 1, None);
                self.checks.resize(vr as usize + 1, WriteCheck::NONE);
                self.setters.resize(vr as usize + 1, None);
            }
            self.setters[vr as usize] = slot.set;
            self.dense[vr as usize] = Some(slot);
            self.checks[vr as usize] = WriteCheck {
                settable: slot.settable,
                lo: slot.lo,
                hi: slot.hi,
            };
        } else {
            self.sparse.insert(vr, slot);
        }
    }

    /// The setter of `vr`, if it has one.
    #[inline]
    fn setter(&self, vr: u32) -> Option<Setter<M, T>> {
        match self.setters.get(vr as usize) {
            Some(&set) => set,
            None => self.get(vr).and_then(|slot| slot.set),
        }
    }

    // Inlined into the FMU crates' getters and setters (a call across the crate boundary per
    // value otherwise).
    #[inline]
    fn get(&self, vr: u32) -> Option<&Slot<M, T>> {
        // The dense table is never longer than DENSE_MAX + 1: a reference inside it is one of its
        // slots (or none), one beyond it is looked up in the map only when above DENSE_MAX.
        match self.dense.get(vr as usize) {
            Some(slot) => slot.as_ref(),
            None if vr > Self::DENSE_MAX => self.sparse.get(&vr),
            None => None,
        }
    }
}

/// The slots of the three base types.
struct VrIndex<M> {
    /// Real value reference → its position in the kept values ([`Core`]'s `computed`),
    /// `u32::MAX` for a Real that is not kept (a parameter or an input) or no Real at all: the
    /// table fmi2GetReal's loop reads, 4 bytes a reference instead of a [`Slot`]'s 40 (issue 11).
    kept: Vec<u32>,
    /// Real value reference → how many references from it on (itself, the next one, ...) are
    /// kept at consecutive positions of the kept values (0 for one not kept): a request for such
    /// a run, which a master asking for an FMU's outputs in order makes, is answered with one
    /// copy after its references are compared, not one lookup per value (issue 11).
    kept_run: Vec<u32>,
    real: Slots<M, f64>,
    integer: Slots<M, i32>,
    boolean: Slots<M, bool>,
}

impl<M> VrIndex<M> {
    /// The variable index of `vr` of type `ty`.
    fn var(&self, ty: BaseType, vr: u32) -> Option<usize> {
        let var = match ty {
            BaseType::Real => self.real.get(vr).map(|s| s.var),
            BaseType::Integer => self.integer.get(vr).map(|s| s.var),
            BaseType::Boolean => self.boolean.get(vr).map(|s| s.var),
        };
        var.map(|i| i as usize)
    }
}

/// A base type's Rust value type, with its slots: lets the getters and setters be written once.
trait Typed: Copy {
    /// The FMI base type.
    const TYPE: BaseType;
    /// The name of the fmi2Get function, for messages.
    const GET: &'static str;
    /// The name of the fmi2Set function, for messages.
    const SET: &'static str;
    /// The slots of this type.
    fn slots<M>(index: &VrIndex<M>) -> &Slots<M, Self>;
    /// The value as compared with the variable's domain (and checked for finiteness).
    fn as_f64(self) -> f64;
}

impl Typed for f64 {
    const TYPE: BaseType = BaseType::Real;
    const GET: &'static str = "fmi2GetReal";
    const SET: &'static str = "fmi2SetReal";
    fn slots<M>(index: &VrIndex<M>) -> &Slots<M, f64> {
        &index.real
    }
    fn as_f64(self) -> f64 {
        self
    }
}

impl Typed for i32 {
    const TYPE: BaseType = BaseType::Integer;
    const GET: &'static str = "fmi2GetInteger";
    const SET: &'static str = "fmi2SetInteger";
    fn slots<M>(index: &VrIndex<M>) -> &Slots<M, i32> {
        &index.integer
    }
    fn as_f64(self) -> f64 {
        f64::from(self)
    }
}

impl Typed for bool {
    const TYPE: BaseType = BaseType::Boolean;
    const GET: &'static str = "fmi2GetBoolean";
    const SET: &'static str = "fmi2SetBoolean";
    fn slots<M>(index: &VrIndex<M>) -> &Slots<M, bool> {
        &index.boolean
    }
    /// A Boolean has no domain beyond true and false.
    fn as_f64(self) -> f64 {
        0.0
    }
}

/// Where a getter writes the values it answers: one element at a time ([`ValueSink::put`]), or a
/// run of consecutive elements at once ([`ValueSink::put_run`], which by default writes them one
/// by one). Every `FnMut(usize, T)` is a sink; the C layer's output array copies a run at once.
pub trait ValueSink<T: Copy> {
    /// Writes element `k`.
    fn put(&mut self, k: usize, x: T);

    /// Writes `xs` to elements `start..start + xs.len()`.
    fn put_run(&mut self, start: usize, xs: &[T]) {
        for (i, &x) in xs.iter().enumerate() {
            self.put(start + i, x);
        }
    }
}

impl<T: Copy, F: FnMut(usize, T)> ValueSink<T> for F {
    #[inline]
    fn put(&mut self, k: usize, x: T) {
        self(k, x)
    }
}

/// A slice as a [`ValueSink`] (a run is one copy).
struct SliceSink<'a, T>(&'a mut [T]);

impl<T: Copy> ValueSink<T> for SliceSink<'_, T> {
    #[inline]
    fn put(&mut self, k: usize, x: T) {
        self.0[k] = x;
    }

    #[inline]
    fn put_run(&mut self, start: usize, xs: &[T]) {
        self.0[start..start + xs.len()].copy_from_slice(xs);
    }
}

/// Why a value cannot be read: see [`read_value`].
enum ReadFault {
    /// No variable of the type has this value reference.
    Unknown(u32),
    /// Variable `.0` is not finite (`.1`).
    NonFinite(usize, f64),
}

/// One value through its getter; an unknown reference and a non-finite Real are refused. Apart
/// from the instance (which reports the refusal) so that a getter's loop can hold other borrows
/// of it.
#[inline]
fn read_value<M, T: Typed>(table: &VarTable<M>, model: &M, vr: u32) -> Result<T, ReadFault> {
    let Some(slot) = T::slots(&table.index).get(vr) else {
        return Err(ReadFault::Unknown(vr));
    };
    let x = (slot.get)(model);
    if !x.as_f64().is_finite() {
        return Err(ReadFault::NonFinite(slot.var as usize, x.as_f64()));
    }
    Ok(x)
}

/// Every state, for the settable masks.
const ALL_STATES: [State; 7] = [
    State::Instantiated,
    State::InitializationMode,
    State::StepComplete,
    State::StepFailed,
    State::Terminated,
    State::Error,
    State::Fatal,
];

impl<M: FmuModel> VarTable<M> {
    /// Builds the table of `M`.
    pub fn new() -> Self {
        let vars = M::variables();
        let mut index = VrIndex {
            kept: Vec::new(),
            kept_run: Vec::new(),
            real: Slots::default(),
            integer: Slots::default(),
            boolean: Slots::default(),
        };
        let mut computed = Vec::new();
        for (i, v) in vars.iter().enumerate() {
            match v.access {
                Access::Real { get, set, .. } => {
                    // Outputs and locals are computed and kept; a reference beyond the dense
                    // range is read through its getter (`kept` stays small).
                    if matches!(v.causality, Causality::Output | Causality::Local) {
                        if v.vr <= Slots::<M, f64>::DENSE_MAX {
                            let at = v.vr as usize;
                            if index.kept.len() <= at {
                                index.kept.resize(at + 1, u32::MAX);
                            }
                            index.kept[at] = computed.len() as u32;
                        }
                        computed.push(get);
                    }
                    index.real.insert(v.vr, Slot::new(i, v, get, set));
                }
                Access::Integer { get, set, .. } => {
                    index.integer.insert(v.vr, Slot::new(i, v, get, set));
                }
                Access::Boolean { get, set, .. } => {
                    index.boolean.insert(v.vr, Slot::new(i, v, get, set));
                }
            }
        }
        // Runs, from the last reference down: one longer than the next reference's run when
        // that one is kept right after this one.
        let kept = &index.kept;
        let mut runs = vec![0u32; kept.len()];
        for vr in (0..kept.len()).rev() {
            runs[vr] = match (kept[vr], kept.get(vr + 1)) {
                (u32::MAX, _) => 0,
                (p, Some(&next)) if next != u32::MAX && next == p + 1 => runs[vr + 1] + 1,
                _ => 1,
            };
        }
        index.kept_run = runs;
        VarTable {
            vars,
            index,
            computed,
        }
    }
}

impl<M: FmuModel> Default for VarTable<M> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M> VarTable<M> {
    /// The variable with value reference `vr` of type `ty`.
    pub fn find(&self, ty: BaseType, vr: u32) -> Option<&Variable<M>> {
        self.index.var(ty, vr).map(|i| &self.vars[i])
    }

    /// The variable called `name`.
    pub fn by_name(&self, name: &str) -> Option<&Variable<M>> {
        self.vars.iter().find(|v| v.name == name)
    }
}

/// The importer's logger as the instance sees it: (status, category, message).
pub type LogFn = Box<dyn FnMut(Status, LogCategory, &str)>;

/// Magic number at the start of a serialized FMU state ("HSSVFMUS").
pub const STATE_MAGIC: [u8; 8] = *b"HSSVFMUS";
/// Format version of the serialized FMU state; bump when `Core` or a model's state changes layout.
/// Version 2 records the payload's length in the header, so a `size` that lies is refused from the
/// header alone, before any byte past it is read.
pub const STATE_FORMAT_VERSION: u32 = 2;
/// Magic, format version, GUID tag, payload length (u64, little endian).
const HEADER_LEN: usize = 8 + 4 + 16 + 8;
const DIGEST_LEN: usize = 32;
/// The length of a serialized state's header (see [`Instance::check_state_header`]).
pub const STATE_HEADER_LEN: usize = HEADER_LEN;

/// An FMU instance.
pub struct Instance<M: FmuModel> {
    name: String,
    guid: String,
    resources: Option<PathBuf>,
    logger: LogFn,
    /// fmi2SetDebugLogging's loggingOn.
    logging_on: bool,
    /// Which categories are enabled for debug messages (indexed like `LogCategory::ALL`).
    categories: [bool; LogCategory::ALL.len()],
    table: VarTable<M>,
    core: Core<M>,
}

/// Routes a model's log messages through the instance's logger and filter.
struct ModelLog<'a> {
    logger: &'a mut LogFn,
    logging_on: bool,
    categories: &'a [bool; LogCategory::ALL.len()],
    /// Whether a message of the Warning category was logged: the call then answers fmi2Warning, so
    /// that the status and the logged message agree.
    warned: bool,
}

fn category_index(c: LogCategory) -> usize {
    LogCategory::ALL.iter().position(|&x| x == c).unwrap_or(0)
}

fn status_of(c: LogCategory) -> Status {
    match c {
        LogCategory::FmiCall | LogCategory::Events => Status::Ok,
        LogCategory::Warning => Status::Warning,
        LogCategory::Discard => Status::Discard,
        LogCategory::Error => Status::Error,
    }
}

impl ModelLog<'_> {
    fn emit(&mut self, category: LogCategory, message: &str) {
        let status = status_of(category);
        self.warned |= status == Status::Warning;
        // Messages that accompany a non-OK status always reach the importer; debug messages only
        // when debug logging is on and their category is selected.
        if status >= Status::Warning
            || (self.logging_on && self.categories[category_index(category)])
        {
            (self.logger)(status, category, message);
        }
    }
}

impl Log for ModelLog<'_> {
    fn log(&mut self, category: LogCategory, message: &str) {
        self.emit(category, message);
    }
}

/// Parses fmuResourceLocation leniently: `file:///abs`, `file:/abs`, `file://localhost/abs`, with or
/// without a trailing slash, percent-encoded; a plain absolute path is accepted too. NULL, empty or
/// an unsupported scheme give `None`.
pub fn parse_resource_location(uri: Option<&str>) -> Option<PathBuf> {
    let uri = uri?.trim();
    if uri.is_empty() {
        return None;
    }
    let path = if let Some(rest) = uri.strip_prefix("file:") {
        let rest = if let Some(r) = rest.strip_prefix("//") {
            // Authority: empty or localhost.
            let slash = r.find('/')?;
            let (host, p) = r.split_at(slash);
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return None;
            }
            p
        } else {
            rest
        };
        percent_decode(rest)?
    } else if uri.starts_with('/') {
        uri.to_string()
    } else {
        return None;
    };
    let trimmed = path.trim_end_matches('/');
    Some(PathBuf::from(if trimmed.is_empty() {
        "/"
    } else {
        trimmed
    }))
}

fn percent_decode(s: &str) -> Option<String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// Tolerance within which a master's time is taken as the expected one (docs/fmi.md 1.7): the
/// smaller of 1e-9 relative (at least 1e-9 absolute) and a thousandth of the step.
fn time_tolerance(t: f64, h: f64) -> f64 {
    (1e-9 * t.abs().max(1.0)).min(1e-3 * h)
}

impl<M: FmuModel> Instance<M> {
    /// fmi2Instantiate in Rust: checks the instance name, the FMU type and the GUID, then builds
    /// the model with every variable at its start value. Errors are logged and returned.
    pub fn instantiate(
        name: &str,
        co_simulation: bool,
        guid_given: Option<&str>,
        guid_expected: &str,
        resource_location: Option<&str>,
        logging_on: bool,
        mut logger: LogFn,
    ) -> Result<Self, InstantiateError> {
        let fail = |logger: &mut LogFn, e: InstantiateError| {
            logger(Status::Error, LogCategory::Error, &e.to_string());
            Err(e)
        };
        if name.trim().is_empty() {
            return fail(&mut logger, InstantiateError::EmptyName);
        }
        if !co_simulation {
            let model = M::info().model_identifier;
            return fail(&mut logger, InstantiateError::ModelExchange { model });
        }
        match guid_given {
            None => return fail(&mut logger, InstantiateError::NullGuid),
            Some(g) if g != guid_expected => {
                let e = InstantiateError::GuidMismatch {
                    given: g.to_string(),
                    expected: guid_expected.to_string(),
                };
                return fail(&mut logger, e);
            }
            Some(_) => {}
        }
        let resources = parse_resource_location(resource_location);
        if M::info().needs_resources && resources.is_none() {
            let location = resource_location.map(str::to_string);
            return fail(&mut logger, InstantiateError::Resources { location });
        }
        let model = match M::new(resources.as_deref()) {
            Ok(m) => m,
            Err(e) => return fail(&mut logger, InstantiateError::Model(e)),
        };
        Ok(Instance {
            name: name.to_string(),
            guid: guid_expected.to_string(),
            resources,
            logger,
            logging_on,
            categories: [true; LogCategory::ALL.len()],
            table: VarTable::new(),
            core: Core::fresh(model),
        })
    }

    /// The instance name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The current call-sequence state.
    pub fn state(&self) -> State {
        self.core.state
    }

    /// The current communication time (s).
    pub fn time(&self) -> f64 {
        self.core.time
    }

    /// The model, read-only (for native runs and tests).
    pub fn model(&self) -> &M {
        &self.core.model
    }

    /// The variable table.
    pub fn table(&self) -> &VarTable<M> {
        &self.table
    }

    /// Logs a message under `category` through the importer's logger, filtered as the model's are.
    pub fn log(&mut self, category: LogCategory, message: &str) {
        ModelLog {
            logger: &mut self.logger,
            logging_on: self.logging_on,
            categories: &self.categories,
            warned: false,
        }
        .emit(category, message);
    }

    fn error(&mut self, message: String) -> Status {
        self.log(LogCategory::Error, &message);
        self.escalate(Status::Error)
    }

    /// Applies the status escalation of the standard: Error ends the instance, Fatal makes it
    /// unusable. Returns the status unchanged.
    #[inline]
    pub fn escalate(&mut self, status: Status) -> Status {
        match status {
            Status::Error if self.core.state != State::Fatal => self.core.state = State::Error,
            Status::Fatal => self.core.state = State::Fatal,
            _ => {}
        }
        status
    }

    /// Marks the instance unusable after a panic inside the FMU, logging the panic's message.
    pub fn fatal(&mut self, message: &str) -> Status {
        self.log(
            LogCategory::Error,
            &format!("internal error, the instance is unusable: {message}"),
        );
        self.escalate(Status::Fatal)
    }

    /// Checks that `function` (for the log) of group `call` is allowed in the current state.
    /// Inlined into every C function, its logging and refusal out of line: the common case is
    /// two tests (issue 11).
    #[inline]
    pub fn check_state(&mut self, call: Call, function: &str) -> Result<(), Status> {
        if self.logging_on {
            self.log_call(function);
        }
        if call.allowed_in(self.core.state) {
            Ok(())
        } else {
            Err(self.refuse_call(function))
        }
    }

    /// The `logFmiCall` message of [`Instance::check_state`], formatted only when that category
    /// is on.
    #[cold]
    #[inline(never)]
    fn log_call(&mut self, function: &str) {
        if self.categories[category_index(LogCategory::FmiCall)] {
            let msg = format!("{function} called in state {:?}", self.core.state);
            self.log(LogCategory::FmiCall, &msg);
        }
    }

    /// The refusal of [`Instance::check_state`].
    #[cold]
    #[inline(never)]
    fn refuse_call(&mut self, function: &str) -> Status {
        if self.core.state == State::Fatal {
            // Nothing is allowed any more; do not escalate further.
            self.log(
                LogCategory::Error,
                &format!("{function}: the instance is unusable after an earlier fatal error"),
            );
            Status::Fatal
        } else {
            let msg = format!(
                "{function}: illegal call sequence, not allowed in state {:?}",
                self.core.state
            );
            self.error(msg)
        }
    }

    /// Logs and returns an error for an argument problem found by the C layer (NULL pointers).
    pub fn bad_argument(&mut self, function: &str, what: &str) -> Status {
        self.error(format!("{function}: {what}"))
    }

    /// fmi2SetDebugLogging. `categories` empty means all categories.
    pub fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Status {
        let mut selected = [categories.is_empty(); LogCategory::ALL.len()];
        for name in categories {
            match LogCategory::ALL.iter().position(|c| c.name() == *name) {
                Some(i) => selected[i] = true,
                None => {
                    let known: Vec<_> = LogCategory::ALL.iter().map(|c| c.name()).collect();
                    return self.error(format!(
                        "fmi2SetDebugLogging: unknown log category {name:?} (declared: {})",
                        known.join(", ")
                    ));
                }
            }
        }
        self.logging_on = on;
        self.categories = selected;
        Status::Ok
    }

    /// fmi2SetupExperiment.
    pub fn setup_experiment(&mut self, start_time: f64, stop_time: Option<f64>) -> Status {
        if !start_time.is_finite() {
            return self.error(format!(
                "fmi2SetupExperiment: startTime {start_time} is not finite"
            ));
        }
        if let Some(stop) = stop_time
            && (!stop.is_finite() || stop < start_time)
        {
            return self.error(format!(
                "fmi2SetupExperiment: stopTime {stop} must be finite and not before startTime {start_time}"
            ));
        }
        self.core.start_time = start_time;
        self.core.stop_time = stop_time;
        self.core.time = start_time;
        self.core.last_successful_time = start_time;
        self.core.experiment_set = true;
        Status::Ok
    }

    /// fmi2EnterInitializationMode.
    pub fn enter_initialization_mode(&mut self) -> Status {
        if !self.core.experiment_set {
            return self.error(
                "fmi2EnterInitializationMode: fmi2SetupExperiment must be called first".into(),
            );
        }
        self.core.state = State::InitializationMode;
        self.core.outputs_stale = true;
        self.core.computed.clear();
        Status::Ok
    }

    /// Before a read: when variables were set since the outputs were last computed, the model
    /// brings them up to date ([`Core::outputs_stale`]). In initialization mode
    /// ([`FmuModel::initialization_outputs`]) a Gauss-Seidel master then propagates the initial
    /// values the start values imply (an output is an InitialUnknown of the inputs and parameters
    /// it depends on, docs/fmi.md 2.5); a model that cannot compute them yet logs a warning, the
    /// read gives the previous values, and fmi2ExitInitializationMode reports the cause again.
    /// After a step ([`FmuModel::inputs_changed`]) the outputs with direct feedthrough follow the
    /// inputs; a non-finite one is this read's fmi2Error. Returns the status to answer with.
    #[inline]
    fn refresh_before_read(&mut self, function: &str) -> Status {
        if !self.core.outputs_stale {
            return Status::Ok;
        }
        self.core.outputs_stale = false;
        match self.core.state {
            State::InitializationMode => {
                self.core.computed.clear();
                match self.core.model.initialization_outputs(self.core.start_time) {
                    Ok(()) => Status::Ok,
                    Err(e) => {
                        let msg = format!(
                            "{function}: the outputs could not be brought up to date with the values \
                             set in initialization mode ({e}); they keep their previous values"
                        );
                        self.log(LogCategory::Warning, &msg);
                        Status::Warning
                    }
                }
            }
            State::StepComplete => {
                if self.core.model.inputs_changed()
                    && let Some(s) = self.non_finite_output(function)
                {
                    return s;
                }
                Status::Ok
            }
            _ => Status::Ok,
        }
    }

    /// fmi2ExitInitializationMode: the model validates its parameters and computes its initial state.
    pub fn exit_initialization_mode(&mut self) -> Status {
        let t0 = self.core.start_time;
        let mut log = ModelLog {
            logger: &mut self.logger,
            logging_on: self.logging_on,
            categories: &self.categories,
            warned: false,
        };
        self.core.computed.clear();
        self.core.outputs_stale = false;
        match self.core.model.initialize(t0, &mut log) {
            Ok(()) => {
                let warned = log.warned;
                self.core.state = State::StepComplete;
                if let Some(s) = self.non_finite_output("fmi2ExitInitializationMode") {
                    return s;
                }
                if warned { Status::Warning } else { Status::Ok }
            }
            Err(e) => self.error(format!("fmi2ExitInitializationMode: {e}")),
        }
    }

    /// fmi2Terminate.
    pub fn terminate(&mut self) -> Status {
        self.core.state = State::Terminated;
        Status::Ok
    }

    /// fmi2Reset: back to the state right after fmi2Instantiate (start values, no experiment),
    /// keeping the name, GUID, resources, logger and debug-logging settings.
    pub fn reset(&mut self) -> Status {
        match M::new(self.resources.as_deref()) {
            Ok(model) => {
                self.core = Core::fresh(model);
                Status::Ok
            }
            Err(e) => self.error(format!("fmi2Reset: {e}")),
        }
    }

    fn lookup(&mut self, function: &str, ty: BaseType, vr: u32) -> Result<usize, Status> {
        match self.table.index.var(ty, vr) {
            Some(i) => Ok(i),
            None => Err(self.unknown_reference(function, ty, vr)),
        }
    }

    /// The error for a value reference no variable of type `ty` has (out of the getters' and
    /// setters' loops, which stay small without it).
    #[cold]
    #[inline(never)]
    fn unknown_reference(&mut self, function: &str, ty: BaseType, vr: u32) -> Status {
        let msg = format!("{function}: no {ty:?} variable has value reference {vr}");
        self.error(msg)
    }

    /// The error for variable `i` read as the non-finite `x` (see [`Instance::get_values`]).
    #[cold]
    #[inline(never)]
    fn non_finite_read(&mut self, function: &str, i: usize, x: f64) -> Status {
        let v = &self.table.vars[i];
        let cause = match v.causality {
            Causality::CalculatedParameter => {
                "a parameter it is computed from is outside its physical range \
                 (fmi2ExitInitializationMode names it)"
            }
            _ => "the model's state is invalid",
        };
        let msg = format!(
            "{function}: {} is not finite ({x}) in state {:?} at t = {} s: {cause}; no \
             value is returned for it",
            v.name, self.core.state, self.core.time
        );
        self.error(msg)
    }

    /// The shared loop of the getters. Element `k` of the importer's arrays is touched only after
    /// element `k - 1` was answered, through `vr_at` and `put`, so a length that lies (`nvr` far
    /// beyond the array) is never trusted past the first unknown value reference, and nothing is
    /// allocated in proportion to it. A Real that is not finite is never handed out with fmi2OK: the
    /// call answers fmi2Error naming the variable (the model's state is then a fault,
    /// docs/fmi.md 1.7).
    #[inline]
    fn get_values<T: Typed>(
        &mut self,
        n: usize,
        vr_at: impl Fn(usize) -> u32,
        mut put: impl FnMut(usize, T),
    ) -> Status {
        let status = self.refresh_before_read(T::GET);
        if status == Status::Error {
            return status;
        }
        for k in 0..n {
            match read_value(&self.table, &self.core.model, vr_at(k)) {
                Ok(x) => put(k, x),
                Err(fault) => return self.read_fault::<T>(fault),
            }
        }
        status
    }

    /// The first Real output or local variable that is not finite, as fmi2Error with a message; `None`
    /// when all are finite. Run after every call that computes outputs, so that a non-finite value
    /// surfaces as a fault of that call and never as an output with fmi2OK.
    /// When all are finite, their values are kept for fmi2GetReal (`Core::computed`).
    fn non_finite_output(&mut self, function: &str) -> Option<Status> {
        let (model, values) = (&self.core.model, &mut self.core.computed);
        values.clear();
        let mut finite = true;
        for get in &self.table.computed {
            let x = get(model);
            finite &= x.is_finite();
            values.push(x);
        }
        if finite {
            return None;
        }
        values.clear();
        let bad = self
            .table
            .vars
            .iter()
            .find_map(|v| match (&v.access, v.causality) {
                (Access::Real { get, .. }, Causality::Output | Causality::Local) => {
                    let x = get(&self.core.model);
                    (!x.is_finite()).then_some((v.name, x))
                }
                _ => None,
            });
        let (name, x) = bad?;
        let msg = format!(
            "{function}: output {name} became non-finite ({x}) at t = {} s; the instance is unusable \
             (an input or parameter outside the model's domain?)",
            self.core.time
        );
        Some(self.error(msg))
    }

    /// fmi2GetReal over value references and an output array of `n` elements read and written one
    /// at a time (the C layer's form: element `k` is touched only after element `k - 1` was
    /// answered, so a lying `n` is never trusted past the first unknown reference). A request for
    /// a run of consecutive references kept at consecutive positions (an FMU's outputs in value
    /// reference order) is answered with one [`ValueSink::put_run`] once every reference was
    /// compared with the run's, which is what those element-by-element answers would write.
    /// That case is inlined into the C function, the others are out of line.
    #[inline]
    pub fn get_real_with(
        &mut self,
        n: usize,
        vr_at: impl Fn(usize) -> u32,
        mut out: impl ValueSink<f64>,
    ) -> Status {
        if !self.core.outputs_stale && !self.core.computed.is_empty() && n > 0 {
            // The values kept by the last call that computed them (all finite:
            // `non_finite_output` keeps them only then).
            let index = &self.table.index;
            let first = vr_at(0);
            let at = first as usize;
            if let (Some(&p), Some(&run)) = (index.kept.get(at), index.kept_run.get(at))
                && n <= run as usize
                && (1..n).all(|k| vr_at(k) == first.wrapping_add(k as u32))
                && let Some(values) = self.core.computed.get(p as usize..p as usize + n)
            {
                out.put_run(0, values);
                return Status::Ok;
            }
        }
        self.get_real_by_element(n, vr_at, out)
    }

    /// [`Instance::get_real_with`] one element at a time: after bringing stale outputs up to
    /// date, from the kept values where it can, through the getters otherwise.
    #[inline(never)]
    fn get_real_by_element(
        &mut self,
        n: usize,
        vr_at: impl Fn(usize) -> u32,
        mut out: impl ValueSink<f64>,
    ) -> Status {
        if self.core.outputs_stale {
            let status = self.refresh_before_read(f64::GET);
            if status != Status::Ok {
                // A warning or error (logged): answer through the general path with that status.
                if status == Status::Error {
                    return status;
                }
                let read = self.get_values(n, vr_at, |k, x| out.put(k, x));
                return if read == Status::Ok { status } else { read };
            }
        }
        if self.core.computed.is_empty() {
            return self.get_values(n, vr_at, |k, x| out.put(k, x));
        }
        // The values kept by the last call that computed them (all finite: `non_finite_output`
        // keeps them only then); the rest (parameters, inputs, unknown references) through
        // `get_value`. Slices, not `&Vec`s: their pointers and lengths stay in registers while
        // `put` writes to the importer's array, which the compiler must assume could alias any
        // heap memory.
        let (positions, kept) = (
            self.table.index.kept.as_slice(),
            self.core.computed.as_slice(),
        );
        for k in 0..n {
            let vr = vr_at(k);
            let x = match positions
                .get(vr as usize)
                .and_then(|&p| kept.get(p as usize))
            {
                Some(&x) => x,
                None => match read_value::<M, f64>(&self.table, &self.core.model, vr) {
                    Ok(x) => x,
                    Err(fault) => return self.read_fault::<f64>(fault),
                },
            };
            out.put(k, x);
        }
        Status::Ok
    }

    /// The fmi2Error of a refused read (see [`read_value`]).
    #[cold]
    #[inline(never)]
    fn read_fault<T: Typed>(&mut self, fault: ReadFault) -> Status {
        match fault {
            ReadFault::Unknown(vr) => self.unknown_reference(T::GET, T::TYPE, vr),
            ReadFault::NonFinite(i, x) => self.non_finite_read(T::GET, i, x),
        }
    }

    /// fmi2GetInteger, element by element.
    pub fn get_integer_with(
        &mut self,
        n: usize,
        vr_at: impl Fn(usize) -> u32,
        mut out: impl ValueSink<i32>,
    ) -> Status {
        self.get_values(n, vr_at, |k, x| out.put(k, x))
    }

    /// fmi2GetBoolean, element by element.
    pub fn get_boolean_with(
        &mut self,
        n: usize,
        vr_at: impl Fn(usize) -> u32,
        mut out: impl ValueSink<bool>,
    ) -> Status {
        self.get_values(n, vr_at, |k, x| out.put(k, x))
    }

    /// fmi2GetReal (`out` at least as long as `vrs`).
    pub fn get_real(&mut self, vrs: &[u32], out: &mut [f64]) -> Status {
        let n = vrs.len().min(out.len());
        self.get_real_with(n, |k| vrs[k], SliceSink(&mut out[..n]))
    }

    /// fmi2GetInteger.
    pub fn get_integer(&mut self, vrs: &[u32], out: &mut [i32]) -> Status {
        self.get_integer_with(vrs.len().min(out.len()), |k| vrs[k], |k, x| out[k] = x)
    }

    /// fmi2GetBoolean.
    pub fn get_boolean(&mut self, vrs: &[u32], out: &mut [bool]) -> Status {
        self.get_boolean_with(vrs.len().min(out.len()), |k| vrs[k], |k, x| out[k] = x)
    }

    /// Checks one write that the dense [`WriteCheck`]s of the setters' loop did not accept, from
    /// the reference's [`Slot`]: the variable exists, may be set in this state (`state` is its
    /// [`State::bit`]), and the value `x` is finite and within its declared domain (`min`/`max` of
    /// the model description). `Ok` for a reference beyond the dense table that passes; else the
    /// status to answer with: fmi2Error for an unknown reference or a variable that cannot be set
    /// now (illegal use), fmi2Discard for a value outside the domain (recoverable: the variable
    /// keeps its value, the instance stays usable, docs/fmi.md 1.7). Out of line: an accepted
    /// write in the dense table never gets here.
    #[cold]
    #[inline(never)]
    fn check_write<T: Typed>(&mut self, state: u8, vr: u32, x: f64) -> Result<(), Status> {
        let Some(slot) = T::slots(&self.table.index).get(vr) else {
            return Err(self.unknown_reference(T::SET, T::TYPE, vr));
        };
        if slot.settable & state == 0 {
            return Err(self.not_settable(T::SET, slot.var as usize));
        }
        // `lo`/`hi` are finite, so this also refuses NaN and the infinities (see `Slot`).
        if !(slot.lo <= x && x <= slot.hi) {
            return Err(self.refused_value(T::SET, slot.var as usize, x));
        }
        Ok(())
    }

    /// The error for a write of variable `i` in a state that does not allow it (a cold path of
    /// [`Instance::check_write`]).
    #[cold]
    #[inline(never)]
    fn not_settable(&mut self, function: &str, i: usize) -> Status {
        let state = self.core.state;
        let v = &self.table.vars[i];
        let msg = format!(
            "{function}: variable {} (causality {:?}, variability {:?}) cannot be set in state {state:?}",
            v.name, v.causality, v.variability
        );
        self.error(msg)
    }

    /// The Discard for a value outside variable `i`'s domain (a cold path of
    /// [`Instance::check_write`]).
    #[cold]
    #[inline(never)]
    fn refused_value(&mut self, function: &str, i: usize, value: f64) -> Status {
        let v = &self.table.vars[i];
        let unit = v.unit.map(super::units::suffix).unwrap_or_default();
        let domain = match (v.min, v.max) {
            (Some(lo), Some(hi)) => format!("its domain is [{lo}, {hi}]{unit}"),
            (Some(lo), None) => format!("its domain is >= {lo}{unit}"),
            (None, Some(hi)) => format!("its domain is <= {hi}{unit}"),
            (None, None) => "it must be finite".to_string(),
        };
        let msg = format!(
            "{function}: value {value}{unit} for {} refused: {domain}; the variable keeps its value",
            v.name,
        );
        self.log(LogCategory::Discard, &msg);
        Status::Discard
    }

    /// The shared body of the setters. Every (reference, value) pair is checked, element by element,
    /// before any is written, so a refused call changes nothing and a lying length is never trusted
    /// past the first refused element; then a second pass over the same elements stores them (no
    /// allocation), and outputs with direct feedthrough are marked for a refresh.
    #[inline]
    fn set_values<T: Typed>(
        &mut self,
        n: usize,
        vr_at: impl Fn(usize) -> u32,
        value_at: impl Fn(usize) -> T,
    ) -> Status {
        let state = self.core.state.bit();
        let mut from = 0;
        // Find the first element from `from` on that the dense checks do not accept; `check_write`
        // then refuses it, or accepts it beyond the dense table and the search goes on. The
        // checks are a slice held across the search: its pointer and length stay in registers
        // while the importer's arrays are read.
        while let Some(k) = {
            let checks = T::slots(&self.table.index).checks.as_slice();
            (from..n).find(|&k| {
                checks
                    .get(vr_at(k) as usize)
                    .is_none_or(|check| !check.accepts(state, value_at(k).as_f64()))
            })
        } {
            if let Err(s) = self.check_write::<T>(state, vr_at(k), value_at(k).as_f64()) {
                return s;
            }
            from = k + 1;
        }
        self.core.computed.clear();
        self.core.outputs_stale |= matches!(
            self.core.state,
            State::InitializationMode | State::StepComplete
        );
        let slots = T::slots(&self.table.index);
        let setters = slots.setters.as_slice();
        for k in 0..n {
            let vr = vr_at(k);
            // Every reference has a setter: the check pass passed (`settable` is 0 without one).
            let set = match setters.get(vr as usize) {
                Some(&set) => set,
                None => slots.setter(vr),
            };
            if let Some(set) = set {
                set(&mut self.core.model, value_at(k));
            }
        }
        Status::Ok
    }

    /// fmi2SetReal, element by element.
    pub fn set_real_with(
        &mut self,
        n: usize,
        vr_at: impl Fn(usize) -> u32,
        value_at: impl Fn(usize) -> f64,
    ) -> Status {
        self.set_values(n, vr_at, value_at)
    }

    /// fmi2SetInteger, element by element.
    pub fn set_integer_with(
        &mut self,
        n: usize,
        vr_at: impl Fn(usize) -> u32,
        value_at: impl Fn(usize) -> i32,
    ) -> Status {
        self.set_values(n, vr_at, value_at)
    }

    /// fmi2SetBoolean, element by element.
    pub fn set_boolean_with(
        &mut self,
        n: usize,
        vr_at: impl Fn(usize) -> u32,
        value_at: impl Fn(usize) -> bool,
    ) -> Status {
        self.set_values(n, vr_at, value_at)
    }

    /// fmi2SetReal (`values` at least as long as `vrs`).
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Status {
        self.set_real_with(vrs.len().min(values.len()), |k| vrs[k], |k| values[k])
    }

    /// fmi2SetInteger.
    pub fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Status {
        self.set_integer_with(vrs.len().min(values.len()), |k| vrs[k], |k| values[k])
    }

    /// fmi2SetBoolean.
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[bool]) -> Status {
        self.set_boolean_with(vrs.len().min(values.len()), |k| vrs[k], |k| values[k])
    }

    /// fmi2GetString / fmi2SetString: the models have no String variables, so any value reference is
    /// unknown (nvr = 0 is fine). Only the first reference is read.
    pub fn string_access(&mut self, function: &str, first_vr: Option<u32>) -> Status {
        match first_vr {
            None => Status::Ok,
            Some(vr) => self.error(format!(
                "{function}: no String variable has value reference {vr} (this FMU has none)"
            )),
        }
    }

    /// fmi2DoStep: integrates from the current communication point over `h`.
    pub fn do_step(&mut self, tc: f64, h: f64) -> Status {
        if !(h.is_finite() && h > 0.0) {
            return self.error(format!(
                "fmi2DoStep: communicationStepSize {h} must be finite and > 0"
            ));
        }
        if !tc.is_finite() {
            return self.error(format!(
                "fmi2DoStep: currentCommunicationPoint {tc} is not finite"
            ));
        }
        let t = self.core.time;
        if (tc - t).abs() > time_tolerance(t, h) {
            return self.error(format!(
                "fmi2DoStep: expected currentCommunicationPoint = {t}, but was {tc}"
            ));
        }
        let t_end = tc + h;
        if let Some(stop) = self.core.stop_time
            && t_end > stop + time_tolerance(stop, h)
        {
            return self.error(format!(
                "fmi2DoStep: the step to {t_end} goes past the stopTime {stop} set in fmi2SetupExperiment"
            ));
        }
        let mut log = ModelLog {
            logger: &mut self.logger,
            logging_on: self.logging_on,
            categories: &self.categories,
            warned: false,
        };
        // Adopt the master's time: integrate from the internal time to tc + h. The step computes
        // the outputs at the inputs set now, so a pending refresh is moot.
        self.core.computed.clear();
        self.core.outputs_stale = false;
        match self.core.model.do_step(t, t_end - t, &mut log) {
            Ok(()) => {
                let warned = log.warned;
                self.core.time = t_end;
                self.core.last_successful_time = t_end;
                if let Some(s) = self.non_finite_output("fmi2DoStep") {
                    return s;
                }
                if warned { Status::Warning } else { Status::Ok }
            }
            Err(StepError::Discard { message, time }) => {
                log.emit(
                    LogCategory::Discard,
                    &format!(
                        "fmi2DoStep: step from {tc} to {t_end} discarded at t = {time}: {message}"
                    ),
                );
                self.core.time = time;
                self.core.last_successful_time = time;
                self.core.terminated = true;
                self.core.state = State::StepFailed;
                Status::Discard
            }
            Err(StepError::Error(message)) => self.error(format!(
                "fmi2DoStep: step from {tc} to {t_end} failed: {message}"
            )),
        }
    }

    /// fmi2GetRealStatus.
    pub fn get_real_status(&mut self, kind: i32) -> Result<f64, Status> {
        if kind == super::types::FMI2_LAST_SUCCESSFUL_TIME {
            Ok(self.core.last_successful_time)
        } else {
            Err(self.cannot_serve("fmi2GetRealStatus", kind))
        }
    }

    /// fmi2GetBooleanStatus.
    pub fn get_boolean_status(&mut self, kind: i32) -> Result<bool, Status> {
        if kind == super::types::FMI2_TERMINATED {
            Ok(self.core.terminated)
        } else {
            Err(self.cannot_serve("fmi2GetBooleanStatus", kind))
        }
    }

    /// A status query the FMU cannot serve: fmi2Discard, state unchanged (FMI 2.0 section 4.2.3).
    pub fn cannot_serve(&mut self, function: &str, kind: i32) -> Status {
        let what = match kind {
            0 => "fmi2DoStepStatus (steps are never asynchronous)",
            1 => "fmi2PendingStatus (steps are never asynchronous)",
            2 => "fmi2LastSuccessfulTime (only fmi2GetRealStatus serves it)",
            3 => "fmi2Terminated (only fmi2GetBooleanStatus serves it)",
            _ => "an unknown fmi2StatusKind",
        };
        self.log(
            LogCategory::Discard,
            &format!("{function}: cannot serve {what} (kind {kind})"),
        );
        Status::Discard
    }

    /// Checks the value references of fmi2GetDirectionalDerivative one at a time (unknowns must be
    /// Real outputs, knowns Real inputs), stopping at the first bad one, so a lying length is never
    /// trusted past it. Returns fmi2OK or the error to answer with.
    pub fn check_derivative_references(
        &mut self,
        n_unknown: usize,
        unknown_at: &dyn Fn(usize) -> u32,
        n_known: usize,
        known_at: &dyn Fn(usize) -> u32,
    ) -> Status {
        let f = "fmi2GetDirectionalDerivative";
        if !M::info().provides_directional_derivative {
            return self.error(format!(
                "{f}: not supported (providesDirectionalDerivative=\"false\")"
            ));
        }
        let refs = (0..n_unknown)
            .map(|k| (unknown_at(k), Causality::Output))
            .chain((0..n_known).map(|k| (known_at(k), Causality::Input)));
        for (vr, want) in refs {
            let i = match self.lookup(f, BaseType::Real, vr) {
                Ok(i) => i,
                Err(s) => return s,
            };
            if self.table.vars[i].causality != want {
                let msg = format!(
                    "{f}: {} is not an {want:?} (unknowns must be outputs, knowns inputs)",
                    self.table.vars[i].name
                );
                return self.error(msg);
            }
        }
        Status::Ok
    }

    /// fmi2GetDirectionalDerivative: outputs with respect to inputs. The result is checked like an
    /// output: a non-finite entry is fmi2Error, never fmi2OK.
    pub fn directional_derivative(
        &mut self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Status {
        let f = "fmi2GetDirectionalDerivative";
        let s = self.check_derivative_references(
            unknowns.len(),
            &|k| unknowns[k],
            knowns.len(),
            &|k| knowns[k],
        );
        if s != Status::Ok {
            return s;
        }
        if let Some(x) = dv_known.iter().find(|x| !x.is_finite()) {
            return self.error(format!("{f}: seed value {x} is not finite"));
        }
        match self
            .core
            .model
            .directional_derivative(unknowns, knowns, dv_known, dv_unknown)
        {
            Ok(()) => match dv_unknown.iter().position(|x| !x.is_finite()) {
                None => Status::Ok,
                Some(k) => {
                    let msg = format!(
                        "{f}: the derivative of value reference {} is not finite ({})",
                        unknowns[k], dv_unknown[k]
                    );
                    self.error(msg)
                }
            },
            Err(e) => self.error(format!("{f}: {e}")),
        }
    }

    /// fmi2GetFMUstate: a snapshot of the whole instance state.
    pub fn snapshot(&self) -> Core<M> {
        self.core.clone()
    }

    /// fmi2SetFMUstate: restores a snapshot (time, model, history, inputs, parameters, state).
    pub fn restore(&mut self, snapshot: &Core<M>) {
        self.core = snapshot.clone();
    }

    /// The first 16 bytes of SHA-256 of the GUID, stored in serialized states.
    fn guid_tag(&self) -> [u8; 16] {
        let d = Sha256::digest(self.guid.as_bytes());
        let mut tag = [0u8; 16];
        tag.copy_from_slice(&d[..16]);
        tag
    }

    /// fmi2SerializeFMUstate's bytes: magic, format version, GUID tag, the postcard-encoded state and
    /// a SHA-256 over all of it.
    pub fn serialize(&mut self, snapshot: &Core<M>) -> Result<Vec<u8>, Status> {
        let payload = match postcard::to_allocvec(snapshot) {
            Ok(p) => p,
            Err(e) => {
                return Err(self.error(format!(
                    "fmi2SerializeFMUstate: cannot encode the state: {e}"
                )));
            }
        };
        let mut out = Vec::with_capacity(HEADER_LEN + payload.len() + DIGEST_LEN);
        out.extend_from_slice(&STATE_MAGIC);
        out.extend_from_slice(&STATE_FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&self.guid_tag());
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        let digest = Sha256::digest(&out);
        out.extend_from_slice(&digest);
        Ok(out)
    }

    /// fmi2DeSerializeFMUstate's checks on the header alone (the first [`STATE_HEADER_LEN`]
    /// bytes) against the `size` the importer claims: magic, format version, GUID tag, and the
    /// recorded payload length matching `size`. Only when they pass may the rest be read; so a
    /// `size` far beyond the buffer is refused without reading past the header.
    pub fn check_state_header(&mut self, header: &[u8], size: usize) -> Status {
        let f = "fmi2DeSerializeFMUstate";
        if size < HEADER_LEN + DIGEST_LEN || header.len() < HEADER_LEN {
            return self.error(format!(
                "{f}: {size} bytes are too few for a serialized state"
            ));
        }
        if header[..8] != STATE_MAGIC {
            return self.error(format!(
                "{f}: not a serialized state of this FMU (bad magic)"
            ));
        }
        let version = u32::from_le_bytes([header[8], header[9], header[10], header[11]]);
        if version != STATE_FORMAT_VERSION {
            return self.error(format!(
                "{f}: format version {version}, this FMU reads version {STATE_FORMAT_VERSION}"
            ));
        }
        if header[12..28] != self.guid_tag() {
            return self.error(format!(
                "{f}: the state was serialized by an FMU with another GUID"
            ));
        }
        let mut len = [0u8; 8];
        len.copy_from_slice(&header[28..36]);
        let payload = u64::from_le_bytes(len);
        let expected = (HEADER_LEN as u64 + DIGEST_LEN as u64).checked_add(payload);
        if expected != Some(size as u64) {
            return self.error(format!(
                "{f}: size {size} does not match the serialized state's recorded length \
                 ({payload} payload bytes, {} in all)",
                payload.saturating_add((HEADER_LEN + DIGEST_LEN) as u64)
            ));
        }
        Status::Ok
    }

    /// fmi2DeSerializeFMUstate: refuses bytes that are truncated, corrupt, of another format version
    /// or of another FMU, naming what is wrong.
    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<Core<M>, Status> {
        let f = "fmi2DeSerializeFMUstate";
        let s = self.check_state_header(bytes, bytes.len());
        if s != Status::Ok {
            return Err(s);
        }
        let (body, digest) = bytes.split_at(bytes.len() - DIGEST_LEN);
        if Sha256::digest(body).as_slice() != digest {
            return Err(self.error(format!("{f}: checksum mismatch, the bytes are corrupt")));
        }
        match postcard::from_bytes::<Core<M>>(&body[HEADER_LEN..]) {
            Ok(core) => Ok(core),
            Err(e) => Err(self.error(format!("{f}: cannot decode the state: {e}"))),
        }
    }

    /// The resource directory, when the importer gave one.
    pub fn resources(&self) -> Option<&Path> {
        self.resources.as_deref()
    }
}
