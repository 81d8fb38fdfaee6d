//! The in-repo FMI 2.0 co-simulation master: an ordinary importer that runs anyone's FMI 2.0 CS
//! FMU, not only ours.
//!
//! - [`loader`]: `.fmu` archive or unpacked folder → [`Fmu`] (model description, shared library,
//!   the 34 functions resolved eagerly).
//! - [`model_description`]: the parts of `modelDescription.xml` a master needs.
//! - [`instance`]: [`Instance`], a safe wrapper of one `fmi2Component`.
//! - [`log`]: the FMU's log messages, collected per instance (C logger shim in `logger.c`).
//! - [`master`]: connecting several instances and stepping them with a fixed communication
//!   step (Gauss-Seidel or Jacobi), recording every output (CSV in fmpy's layout).
//! - [`input`]: input time series from CSV, interpolated.
//! - [`error`]: [`CosimError`] and the FMI [`Status`].
//! - [`cli`]: the `hssv cosim` command.
//! - [`ffi`]: the FMI 2.0 C types and function table (importer side).

pub mod cli;
pub mod error;
pub mod ffi;
pub mod input;
pub mod instance;
pub mod loader;
pub mod log;
pub mod master;
pub mod model_description;

pub use error::{CosimError, DescriptionError, Result, Status, ValueError};
pub use instance::{FmuState, Instance, InstanceOptions};
pub use loader::Fmu;
pub use log::{LogLevel, LogMessage, LogSink, RawCallbacks};
pub use model_description::{
    Causality, ModelDescription, ScalarVariable, Value, VarType, Variability,
};
