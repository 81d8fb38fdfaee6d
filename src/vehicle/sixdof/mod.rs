//! The 6-DOF high-speed supercavitating vehicle (docs/model.md 2): a pure library, free of FMI.
//!
//! - [`params`]: every parameter with unit, default and provenance; derived mass properties,
//!   positions and the calibrated fin lift slope.
//! - [`rigid_body`]: the 12-state rigid body at the c.g. with 3-2-1 Euler kinematics.
//! - [`forces`]: thrust, cavitator, fins, planing, gravity, each a body-axes wrench about the c.g.
//! - [`cavity`]: the Logvinovich profile and the cavity section with memory (docs/model.md 2.6).
//! - [`plant`]: the plant (rigid body + path length + actuator lags + cavity history), its
//!   derivatives, RK4 stepping and outputs (docs/interfaces.md 3).
//! - [`mod@trim`]: the zero-incidence level trim (docs/interfaces.md 4).
//! - [`mod@linearize`]: the Jacobian linearization about the trim with memory frozen, and its JSON.
//!
//! Frames: body axes x forward, y starboard, z down, origin at the c.g.; Earth axes North, East,
//! Down. SI units, radians.

pub mod cavity;
pub mod envelope;
pub mod forces;
pub mod linearize;
pub mod params;
pub mod plant;
pub mod rigid_body;
pub mod trim;

#[cfg(test)]
mod tests;

pub use envelope::{
    Envelope, PullUp, TRIM_AUTHORITY_FRACTION, WallRide, pull_up, pull_up_at, trim_authority,
};
pub use linearize::{
    LinearCavity, Linearization, linearize, linearize_about, linearize_grid, linearize_with_cavity,
};
pub use params::{CavitatorModel, CavityVariant, Derived, PlantParams};
pub use plant::{Plant, PlantInputs, PlantOutputs, Vehicle};
pub use trim::{Trim, trim};

/// An error of the 6-DOF plant: which quantity left its domain, and a message saying how.
#[derive(Debug, Clone, PartialEq)]
pub struct PlantError {
    /// The quantity (parameter, state or input name) at fault, e.g. `"theta"`, `"sigma"`, `"L"`.
    pub quantity: String,
    /// A human-readable message that names the quantity and its value.
    pub message: String,
}

impl PlantError {
    /// An error about `quantity`.
    pub fn new(quantity: &str, message: impl Into<String>) -> Self {
        PlantError {
            quantity: quantity.to_string(),
            message: message.into(),
        }
    }
}

impl std::fmt::Display for PlantError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for PlantError {}
