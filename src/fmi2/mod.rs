//! The FMI 2.0 co-simulation shell.
//!
//! - [`model`]: the trait a model implements and its variable table, with the typed constructors
//!   ([`Variable::input`], [`Variable::output`], [`Variable::parameter`], ...) the tables are written in.
//! - [`units`]: the unit definitions every variable's unit must come from.
//! - [`xml`]: `modelDescription.xml` and the GUID, generated from the variable table.
//! - [`instance`]: the instance, its call-sequence state machine, FMU state snapshots.
//! - [`types`]: the C types of the FMI 2.0 ABI.
//! - [`export`]: the `export_fmu!` macro that emits the 34 `extern "C"` functions.

pub mod export;
pub mod instance;
pub mod model;
pub mod native;
pub mod types;
pub mod units;
pub mod xml;

pub(crate) use model::field;
pub use model::{
    Access, Accessor, BaseType, Causality, FmuModel, Initial, Log, LogCategory, ModelError,
    ModelInfo, NoLog, ScalarValue, StepError, Variability, Variable,
};

#[cfg(test)]
mod tests;
