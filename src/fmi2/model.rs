//! The small trait every FMU model implements, and the variable table it declares.
//!
//! A model is plain Rust: a struct holding its parameters, inputs, outputs and internal state, plus
//! a table of [`Variable`]s that says, once, how each FMI variable maps onto that struct (name,
//! value reference, type, causality, variability, initial, start, unit, description, bounds, and
//! a getter/setter pair). The shell in [`super::instance`] derives everything FMI-specific from
//! that table: the getters and setters of the C ABI, which variables may be set in which state,
//! `modelDescription.xml` with its ModelStructure, and the GUID.
//!
//! A table is written with the typed constructors, one row per variable, refined by the builder
//! methods:
//!
//! ```ignore
//! vec![
//!     V::time(vr::TIME, |m| m.time),
//!     V::input("thrust", vr::THRUST, field!(inputs.thrust), 2722.0).unit("N").describe("..."),
//!     V::output("u", vr::U, |m| m.outputs.u).unit("m/s").describe("..."),
//!     V::parameter("rho", vr::RHO, field!(params.rho), 1000.0).unit("kg/m3").describe("..."),
//!     V::calculated("mass", vr::MASS, |m| m.mass()).unit("kg").describe("..."),
//! ]
//! ```
//!
//! with `type V = Variable<Model>`, the value references as constants of one module per model
//! (written once, used by the table and by any code that matches on a reference), and `field!`
//! the getter/setter pair of a field ([`Accessor`]).
//!
//! The model never sees a C type. Errors are `String`s that say what was wrong; the shell logs them
//! through the importer's logger and maps them to FMI statuses.

use serde::{Serialize, de::DeserializeOwned};
use std::path::Path;

/// FMI 2.0 `causality` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Causality {
    /// Set by the user before (or, if tunable, during) the run.
    Parameter,
    /// Computed from parameters during initialization.
    CalculatedParameter,
    /// Set by the master at every communication point.
    Input,
    /// Read by the master.
    Output,
    /// Exposed for inspection only.
    Local,
    /// The independent variable (time); at most one.
    Independent,
}

/// FMI 2.0 `variability` of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Variability {
    /// Never changes.
    Constant,
    /// Fixed after initialization.
    Fixed,
    /// May change at communication points (parameters set by the master).
    Tunable,
    /// Changes only at communication points.
    Discrete,
    /// Changes continuously in time (Real only).
    Continuous,
}

impl Causality {
    /// Every causality, in the standard's order.
    pub const ALL: [Causality; 6] = [
        Causality::Parameter,
        Causality::CalculatedParameter,
        Causality::Input,
        Causality::Output,
        Causality::Local,
        Causality::Independent,
    ];

    /// The attribute value in `modelDescription.xml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }

    /// Reads the attribute value (`None` for an unknown one).
    pub fn parse(s: &str) -> Option<Causality> {
        Self::ALL.into_iter().find(|c| c.as_str() == s)
    }
}

impl Variability {
    /// Every variability, in the standard's order.
    pub const ALL: [Variability; 5] = [
        Variability::Constant,
        Variability::Fixed,
        Variability::Tunable,
        Variability::Discrete,
        Variability::Continuous,
    ];

    /// The attribute value in `modelDescription.xml`.
    pub fn as_str(self) -> &'static str {
        match self {
            Variability::Constant => "constant",
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }

    /// Reads the attribute value (`None` for an unknown one).
    pub fn parse(s: &str) -> Option<Variability> {
        Self::ALL.into_iter().find(|v| v.as_str() == s)
    }
}

/// FMI 2.0 `initial` attribute.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Initial {
    /// The start value is used as is.
    Exact,
    /// The start value is an iteration start value.
    Approx,
    /// Computed by the FMU; no start value.
    Calculated,
}

/// The value type of a variable, and with it how the shell reads and writes it on the model.
pub enum Access<M> {
    /// `fmi2Real`.
    Real {
        /// Reads the value from the model.
        get: fn(&M) -> f64,
        /// Writes the value; `None` for variables the master never sets.
        set: Option<fn(&mut M, f64)>,
        /// The start value written to `modelDescription.xml` (and applied by `M::new`).
        start: Option<f64>,
    },
    /// `fmi2Integer`.
    Integer {
        /// Reads the value from the model.
        get: fn(&M) -> i32,
        /// Writes the value.
        set: Option<fn(&mut M, i32)>,
        /// Start value.
        start: Option<i32>,
    },
    /// `fmi2Boolean`.
    Boolean {
        /// Reads the value from the model.
        get: fn(&M) -> bool,
        /// Writes the value.
        set: Option<fn(&mut M, bool)>,
        /// Start value.
        start: Option<bool>,
    },
}

impl<M> Access<M> {
    /// The FMI base type of the variable.
    pub fn base_type(&self) -> BaseType {
        match self {
            Access::Real { .. } => BaseType::Real,
            Access::Integer { .. } => BaseType::Integer,
            Access::Boolean { .. } => BaseType::Boolean,
        }
    }

    /// Whether the variable has a start value.
    pub fn has_start(&self) -> bool {
        match self {
            Access::Real { start, .. } => start.is_some(),
            Access::Integer { start, .. } => start.is_some(),
            Access::Boolean { start, .. } => start.is_some(),
        }
    }

    /// Whether the master can write the variable at all.
    pub fn settable(&self) -> bool {
        match self {
            Access::Real { set, .. } => set.is_some(),
            Access::Integer { set, .. } => set.is_some(),
            Access::Boolean { set, .. } => set.is_some(),
        }
    }
}

/// FMI base type (value references are unique per base type).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BaseType {
    /// `fmi2Real`.
    Real,
    /// `fmi2Integer`.
    Integer,
    /// `fmi2Boolean`.
    Boolean,
}

/// One row of a model's variable table.
pub struct Variable<M> {
    /// Unique flat name, as it appears in `modelDescription.xml`.
    pub name: &'static str,
    /// Value reference, unique per base type.
    pub vr: u32,
    /// What the variable is, for the master.
    pub causality: Causality,
    /// How often it changes.
    pub variability: Variability,
    /// `initial` attribute; `None` where FMI forbids it (inputs, independent) or the default applies.
    pub initial: Option<Initial>,
    /// Value type, accessor functions and start value.
    pub access: Access<M>,
    /// Unit name (must be one of [`super::units::UNITS`]); `None` for dimensionless integers/booleans.
    pub unit: Option<&'static str>,
    /// Description: meaning, frame and reference point; for parameters, the provenance of the default.
    pub description: &'static str,
    /// Lower bound (Real and Integer), enforced by the shell when the master sets the variable.
    pub min: Option<f64>,
    /// Upper bound, enforced likewise.
    pub max: Option<f64>,
    /// For outputs: the names of the inputs with direct feedthrough to this output (ModelStructure
    /// `dependencies`). Empty means the output depends on no input at the same instant.
    pub depends_on: &'static [&'static str],
    /// For InitialUnknowns: the inputs whose values set in initialization mode this variable's
    /// initial value depends on; `None` means the same inputs as [`Variable::depends_on`]. Every
    /// parameter is always counted as a dependency of every InitialUnknown (parameters are never
    /// connected, so that conservative choice cannot create an algebraic loop).
    pub initial_depends_on: Option<&'static [&'static str]>,
}

/// The Rust type of an FMI 2.0 value: `f64` for Real, `i32` for Integer, `bool` for Boolean. The
/// typed constructors ([`Variable::parameter`]) take the base type from it.
pub trait ScalarValue: Copy + 'static {
    /// The [`Access`] of a variable of this type.
    fn access<M>(
        get: fn(&M) -> Self,
        set: Option<fn(&mut M, Self)>,
        start: Option<Self>,
    ) -> Access<M>;
}

impl ScalarValue for f64 {
    fn access<M>(
        get: fn(&M) -> f64,
        set: Option<fn(&mut M, f64)>,
        start: Option<f64>,
    ) -> Access<M> {
        Access::Real { get, set, start }
    }
}

impl ScalarValue for i32 {
    fn access<M>(
        get: fn(&M) -> i32,
        set: Option<fn(&mut M, i32)>,
        start: Option<i32>,
    ) -> Access<M> {
        Access::Integer { get, set, start }
    }
}

impl ScalarValue for bool {
    fn access<M>(
        get: fn(&M) -> bool,
        set: Option<fn(&mut M, bool)>,
        start: Option<bool>,
    ) -> Access<M> {
        Access::Boolean { get, set, start }
    }
}

/// The getter and the setter of a settable variable. `field!(path)` (crate-internal) builds the
/// pair for a field of the model, `field!(params.rho)` being
/// `(|m| m.params.rho, |m, x| m.params.rho = x)`; a variable that converts writes its own pair.
pub type Accessor<M, T> = (fn(&M) -> T, fn(&mut M, T));

/// The [`Accessor`] of a field of the model, named by its path from the model: `field!(time)`,
/// `field!(params.rho)`, `field!(inputs.delta_f[2])` (indices must be constants, so that both
/// closures stay plain function pointers).
macro_rules! field {
    ($($path:tt)+) => {
        (|m| m.$($path)+, |m, x| m.$($path)+ = x)
    };
}
pub(crate) use field;

impl<M> Variable<M> {
    /// A variable with the given role and access, every other attribute at its default; the typed
    /// constructors below and [`Variable::real`], [`Variable::integer`], [`Variable::boolean`]
    /// are this with their roles filled in.
    pub fn with_access(
        name: &'static str,
        vr: u32,
        causality: Causality,
        variability: Variability,
        access: Access<M>,
    ) -> Self {
        Variable {
            name,
            vr,
            causality,
            variability,
            initial: None,
            access,
            unit: None,
            description: "",
            min: None,
            max: None,
            depends_on: &[],
            initial_depends_on: None,
        }
    }

    /// The independent variable `time` \[s\], described as "Simulation time".
    pub fn time(vr: u32, get: fn(&M) -> f64) -> Self {
        Variable::real(
            "time",
            vr,
            Causality::Independent,
            Variability::Continuous,
            get,
        )
        .unit("s")
        .describe("Simulation time")
    }

    /// A continuous Real input the master sets, with its start value (FMI 2.0 requires one).
    pub fn input(name: &'static str, vr: u32, (get, set): Accessor<M, f64>, start: f64) -> Self {
        Variable::real(name, vr, Causality::Input, Variability::Continuous, get)
            .real_setter(set, start)
    }

    /// A continuous Real output (`initial` calculated by default: no start value).
    pub fn output(name: &'static str, vr: u32, get: fn(&M) -> f64) -> Self {
        Variable::real(name, vr, Causality::Output, Variability::Continuous, get)
    }

    /// A fixed parameter, Real, Integer or Boolean as `T` is, settable with its start value.
    pub fn parameter<T: ScalarValue>(
        name: &'static str,
        vr: u32,
        (get, set): Accessor<M, T>,
        start: T,
    ) -> Self {
        let access = T::access(get, Some(set), Some(start));
        Variable::with_access(name, vr, Causality::Parameter, Variability::Fixed, access)
    }

    /// A fixed calculated parameter (Real), computed from the parameters (`initial` calculated
    /// by default: no start value).
    pub fn calculated(name: &'static str, vr: u32, get: fn(&M) -> f64) -> Self {
        Variable::real(
            name,
            vr,
            Causality::CalculatedParameter,
            Variability::Fixed,
            get,
        )
    }

    /// A Real variable with the given role; refine it with the builder methods.
    pub fn real(
        name: &'static str,
        vr: u32,
        causality: Causality,
        variability: Variability,
        get: fn(&M) -> f64,
    ) -> Self {
        let access = f64::access(get, None, None);
        Variable::with_access(name, vr, causality, variability, access)
    }

    /// An Integer variable.
    pub fn integer(
        name: &'static str,
        vr: u32,
        causality: Causality,
        variability: Variability,
        get: fn(&M) -> i32,
    ) -> Self {
        let access = i32::access(get, None, None);
        Variable::with_access(name, vr, causality, variability, access)
    }

    /// A Boolean variable.
    pub fn boolean(
        name: &'static str,
        vr: u32,
        causality: Causality,
        variability: Variability,
        get: fn(&M) -> bool,
    ) -> Self {
        let access = bool::access(get, None, None);
        Variable::with_access(name, vr, causality, variability, access)
    }

    /// Sets the description (meaning, frame, reference point, provenance).
    pub fn describe(mut self, d: &'static str) -> Self {
        self.description = d;
        self
    }

    /// Sets the unit.
    pub fn unit(mut self, u: &'static str) -> Self {
        self.unit = Some(u);
        self
    }

    /// Sets the `initial` attribute.
    pub fn initial(mut self, i: Initial) -> Self {
        self.initial = Some(i);
        self
    }

    /// Sets the bounds the shell enforces on writes.
    pub fn bounds(mut self, min: Option<f64>, max: Option<f64>) -> Self {
        self.min = min;
        self.max = max;
        self
    }

    /// Declares the inputs this output depends on at the same instant.
    pub fn depends_on(mut self, inputs: &'static [&'static str]) -> Self {
        self.depends_on = inputs;
        self
    }

    /// Declares the inputs this InitialUnknown depends on in initialization mode, when they differ
    /// from those of [`Variable::depends_on`].
    pub fn initial_depends_on(mut self, inputs: &'static [&'static str]) -> Self {
        self.initial_depends_on = Some(inputs);
        self
    }

    /// The inputs the initial value depends on (ModelStructure `InitialUnknowns`).
    pub fn initial_inputs(&self) -> &'static [&'static str] {
        self.initial_depends_on.unwrap_or(self.depends_on)
    }

    /// Makes a Real variable settable, with its start value.
    pub fn real_setter(mut self, f: fn(&mut M, f64), start: f64) -> Self {
        if let Access::Real { set, start: s, .. } = &mut self.access {
            *set = Some(f);
            *s = Some(start);
        }
        self
    }

    /// Makes an Integer variable settable, with its start value.
    pub fn integer_setter(mut self, f: fn(&mut M, i32), start: i32) -> Self {
        if let Access::Integer { set, start: s, .. } = &mut self.access {
            *set = Some(f);
            *s = Some(start);
        }
        self
    }

    /// Makes a Boolean variable settable, with its start value.
    pub fn boolean_setter(mut self, f: fn(&mut M, bool), start: bool) -> Self {
        if let Access::Boolean { set, start: s, .. } = &mut self.access {
            *set = Some(f);
            *s = Some(start);
        }
        self
    }

    /// Gives a non-settable Real variable a start value (an output with `initial="exact"`).
    pub fn real_start(mut self, start: f64) -> Self {
        if let Access::Real { start: s, .. } = &mut self.access {
            *s = Some(start);
        }
        self
    }

    /// The `initial` value in effect: the declared one or the FMI 2.0 default for the combination.
    pub fn effective_initial(&self) -> Option<Initial> {
        if self.initial.is_some() {
            return self.initial;
        }
        match (self.causality, self.variability) {
            (Causality::Input | Causality::Independent, _) => None,
            (Causality::Parameter, _) => Some(Initial::Exact),
            (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
            (Causality::Output | Causality::Local, Variability::Constant) => Some(Initial::Exact),
            (Causality::Output | Causality::Local, _) => Some(Initial::Calculated),
        }
    }
}

/// Static facts about a model that go into `modelDescription.xml`.
#[derive(Debug, Clone)]
pub struct ModelInfo {
    /// `modelName`.
    pub model_name: &'static str,
    /// `modelIdentifier`: the shared library's base name, a C identifier.
    pub model_identifier: &'static str,
    /// One-paragraph description.
    pub description: &'static str,
    /// Version of the model (goes into the GUID).
    pub version: &'static str,
    /// DefaultExperiment: start time (s).
    pub start_time: f64,
    /// DefaultExperiment: stop time (s).
    pub stop_time: f64,
    /// DefaultExperiment: communication step (s).
    pub step_size: f64,
    /// `providesDirectionalDerivative`.
    pub provides_directional_derivative: bool,
    /// Whether the model needs `resources/` (then fmuResourceLocation must resolve).
    pub needs_resources: bool,
}

/// Why a model refuses to be instantiated or initialized, or cannot serve a request outside
/// doStep ([`FmuModel::new`], [`FmuModel::initialize`], [`FmuModel::initialization_outputs`],
/// [`FmuModel::directional_derivative`]).
///
/// Every kind is a fault the instance cannot continue from, so the shell answers each with
/// fmi2Error (fmi2Instantiate with NULL), logging the message after the function's name; the one
/// exception is [`FmuModel::initialization_outputs`], whose error is logged as a warning (the
/// values set so far need not be complete). fmi2Discard, the model leaving its validity domain
/// during a step, exists only for doStep, as [`StepError::Discard`]; a `ModelError` met during a
/// step becomes [`StepError::Error`] (`From`). The Display text is the message alone.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ModelError {
    /// The `resources/` the model needs are missing, unreadable or invalid.
    #[error("{0}")]
    Resources(String),
    /// A parameter, start value, input or the start time is refused.
    #[error("{message}")]
    Invalid {
        /// The quantity at fault (a variable name, or `start time`).
        quantity: String,
        /// What is wrong, naming the quantity and its value.
        message: String,
    },
    /// A request the model cannot serve (a value reference that is not an output or input, seed
    /// and result vectors of the wrong length).
    #[error("{0}")]
    Request(String),
    /// The model does not implement the function.
    #[error("{0}")]
    Unsupported(&'static str),
}

impl ModelError {
    /// A refused `quantity`, with a message naming it and its value.
    pub fn invalid(quantity: &str, message: impl Into<String>) -> ModelError {
        ModelError::Invalid {
            quantity: quantity.to_string(),
            message: message.into(),
        }
    }
}

impl From<crate::vehicle::sixdof::PlantError> for ModelError {
    fn from(e: crate::vehicle::sixdof::PlantError) -> ModelError {
        ModelError::Invalid {
            quantity: e.quantity,
            message: e.message,
        }
    }
}

impl From<crate::vehicle::benchmark::BenchmarkError> for ModelError {
    fn from(e: crate::vehicle::benchmark::BenchmarkError) -> ModelError {
        ModelError::invalid(e.quantity(), e.to_string())
    }
}

impl From<ModelError> for StepError {
    fn from(e: ModelError) -> StepError {
        StepError::Error(e.to_string())
    }
}

/// Where a step failed and how badly.
#[derive(Debug, Clone, PartialEq)]
pub enum StepError {
    /// The step could not be completed because the model left its validity domain (the state is left
    /// at the last time the model was valid, `time`). The master may stop or roll back.
    Discard {
        /// What was wrong, naming the quantity.
        message: String,
        /// The time the model reached before it stopped (s).
        time: f64,
    },
    /// A real fault (NaN state, inconsistent data): the instance is unusable afterwards.
    Error(String),
}

/// Category of a log message; the set is declared in `modelDescription.xml` as LogCategories.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogCategory {
    /// Calls of FMI functions (verbose; only when debug logging is on).
    FmiCall,
    /// Model events: planing onset, clamping, validity limits.
    Events,
    /// Warnings.
    Warning,
    /// Discarded steps.
    Discard,
    /// Errors: illegal calls, bad arguments, model faults.
    Error,
}

impl LogCategory {
    /// All categories, in the order they are declared.
    pub const ALL: [LogCategory; 5] = [
        LogCategory::FmiCall,
        LogCategory::Events,
        LogCategory::Warning,
        LogCategory::Discard,
        LogCategory::Error,
    ];

    /// The name used in `modelDescription.xml` and in fmi2SetDebugLogging.
    pub fn name(self) -> &'static str {
        match self {
            LogCategory::FmiCall => "logFmiCall",
            LogCategory::Events => "logEvents",
            LogCategory::Warning => "logStatusWarning",
            LogCategory::Discard => "logStatusDiscard",
            LogCategory::Error => "logStatusError",
        }
    }

    /// Description for `modelDescription.xml`.
    pub fn description(self) -> &'static str {
        match self {
            LogCategory::FmiCall => "Every FMI function call with its arguments",
            LogCategory::Events => "Model events: planing onset and end, clamping of inputs",
            LogCategory::Warning => "Messages that accompany fmi2Warning",
            LogCategory::Discard => {
                "Messages that accompany fmi2Discard (model left its validity domain)"
            }
            LogCategory::Error => {
                "Messages that accompany fmi2Error (illegal calls, bad arguments, faults)"
            }
        }
    }
}

/// The sink a model logs through (the shell routes it to the importer's logger and filters it).
pub trait Log {
    /// Logs one pre-formatted message.
    fn log(&mut self, category: LogCategory, message: &str);
}

/// A logger that drops everything (native runs without an importer).
pub struct NoLog;

impl Log for NoLog {
    fn log(&mut self, _category: LogCategory, _message: &str) {}
}

/// A co-simulation model the shell can export.
///
/// The struct itself is the complete instance state: parameters, inputs, outputs, internal state and
/// history buffers. `Clone` gives FMU state snapshots, serde gives their serialized form.
pub trait FmuModel: Clone + Serialize + DeserializeOwned + Send + 'static {
    /// Static facts for the model description.
    fn info() -> ModelInfo;

    /// The variable table (the one source of truth for variables).
    fn variables() -> Vec<Variable<Self>>;

    /// A fresh instance with every variable at its start value. `resources` is the unpacked
    /// `resources/` directory when the importer gave one.
    fn new(resources: Option<&Path>) -> Result<Self, ModelError>;

    /// Called at fmi2ExitInitializationMode: validate the parameters (refusing bad ones with a message
    /// that names them), build the initial state and compute the outputs at `start_time`.
    fn initialize(&mut self, start_time: f64, log: &mut dyn Log) -> Result<(), ModelError>;

    /// Advances the model from `t` over `h` (> 0) with the inputs held. On success the outputs are
    /// those at `t + h`. On `StepError::Discard` the model must be left consistent at the reported
    /// time.
    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), StepError>;

    /// Called in initialization mode before a read that follows writes: bring the outputs up to
    /// date with the inputs and parameters set now, as the initial state `initialize` will build
    /// from them at `start_time` implies (outputs are InitialUnknowns of what they depend on, so
    /// that a master propagating them through its connections before fmi2ExitInitializationMode
    /// starts every input at a consistent value). `Err` says why they cannot be computed yet (the
    /// shell logs it as a warning; `initialize` reports it again).
    ///
    /// Default: `initialize` itself, without its log (every model here builds its initial state
    /// from the values set alone, so running it early and again at fmi2ExitInitializationMode
    /// gives the same state).
    fn initialization_outputs(&mut self, start_time: f64) -> Result<(), ModelError> {
        self.initialize(start_time, &mut NoLog)
    }

    /// Called after the master changed inputs or tunable parameters in step-complete mode, so that
    /// outputs with direct feedthrough reflect them. Returns whether any output may have changed
    /// (the shell then checks them for non-finite values). Default: nothing, `false`.
    fn inputs_changed(&mut self) -> bool {
        false
    }

    /// Directional derivative `dv_unknown = J dv_known` of outputs with respect to inputs at the
    /// current point (only when `info().provides_directional_derivative`).
    fn directional_derivative(
        &self,
        _unknowns: &[u32],
        _knowns: &[u32],
        _dv_known: &[f64],
        _dv_unknown: &mut [f64],
    ) -> Result<(), ModelError> {
        Err(ModelError::Unsupported(
            "this FMU does not provide directional derivatives",
        ))
    }
}
