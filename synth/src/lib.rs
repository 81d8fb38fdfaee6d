//! LPV synthesis for the HSSV rate loop (issue 4; docs/synthesis.md).
//!
//! - [`lmi`]: the LMI engine on clarabel's PSD-triangle cones, with the mandatory a-posteriori
//!   eigenvalue check of every LMI.
//! - [`analysis`]: LMI-free checks: stability, the H-infinity norm (Hamiltonian iteration with
//!   sigma-max confirmation), closed loops, zero-order-hold simulation.
//! - [`lpvsf`]: the state-feedback variant (1.6) and its observer-free realization.
//! - [`lpvsyn`]: the gridded rate-bounded synthesis (Wu 1996 / LPVTools form) and the controller
//!   reconstruction.
//! - [`tvsim`]: time-varying simulation of an LPV closed loop along rate-bound trajectories (the
//!   a-posteriori induced-L2 check of 3.3 and 7.4 iii-e).
//! - [`wu96`]: the regression example of Appendix A.
//! - [`design`]: the HSSV rate-loop design (generalized plant, regions, blending, output files).
//! - [`error`]: [`SynthError`], the error of the design API.
//!
//! This crate links clarabel and OpenBLAS; no FMU crate and not the `hssv` package depend on it
//! (docs/interfaces.md 1).

pub mod analysis;
pub mod design;
pub mod error;
pub mod lmi;
pub mod lpvsf;
pub mod lpvsyn;
pub mod riccati;
pub mod tvsim;
pub mod wu96;

pub use error::{AlgorithmError, SynthError};

#[cfg(test)]
mod tests;
