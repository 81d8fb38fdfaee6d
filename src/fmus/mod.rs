//! Adapters binding the physics models to the FMI shell: each file declares one FMU's variable
//! table, validates its parameters and steps its model. The shell and the physics stay unaware of
//! each other; these files are the only place where both are named.
pub mod controller;
pub mod domain;
pub mod longitudinal;
pub mod maneuver;
pub mod plant;

use crate::fmi2::FmuModel;

/// What the packager needs of an FMU beyond FMI itself: the equations for its documentation page.
/// (The layout of its result plot is [`crate::plot::PlotPanels`], on the plotting side.)
pub trait Documented: FmuModel {
    /// An HTML fragment with the model's equations, assumptions and the provenance of its numbers.
    fn equations_html() -> String;
}
