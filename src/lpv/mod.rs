//! LPV controller data shared by the offline synthesis (the `synth` crate, which writes it) and the
//! controller runtime shipped in `HssvLpvController.fmu` (which only reads it). No solver here.
//! The formulas both sides evaluate are defined here once: the multilinear interpolation
//! ([`grid`]) and the zero-order hold ([`zoh`]), so the synthesis's checks run the shipped code.

pub mod data;
pub mod grid;
pub mod runtime;
pub mod zoh;

pub use data::{ControllerData, DataError, GridPoint, Scheduling};
pub use grid::GridError;
pub use runtime::{Command, Inputs, Jacobian, LpvController, LpvError, Tables};
pub use zoh::ZohError;
