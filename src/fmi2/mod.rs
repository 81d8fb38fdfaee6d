//! The FMI 2.0 co-simulation shell.
//!
//! - [`model`]: the trait a model implements and its variable table.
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

pub use model::{
    Access, BaseType, Causality, FmuModel, Initial, Log, LogCategory, ModelInfo, NoLog, StepError,
    Variability, Variable,
};

#[cfg(test)]
mod tests;
