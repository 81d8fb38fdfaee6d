//! LPV controller data shared by the offline synthesis (the `synth` crate, which writes it) and the
//! controller runtime shipped in `HssvLpvController.fmu` (which only reads it). No solver here.

pub mod data;
pub mod runtime;

pub use data::{ControllerData, GridPoint, Scheduling};
pub use runtime::{Command, Inputs, Jacobian, LpvController, Tables};
