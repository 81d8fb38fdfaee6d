//! # hssv: a high-speed supercavitating vehicle as FMI 2.0 co-simulation FMUs
//!
//! The crate is split along the seams of the system (see `docs/architecture.md`):
//!
//! - [`vehicle`]: the physics, pure functions of time, state, inputs and parameters. It knows
//!   nothing of FMI.
//! - [`integrate`]: fixed-step integrators and the history buffer of the cavity memory.
//! - [`fmi2`]: the FMI 2.0 co-simulation shell, written once and generic over [`fmi2::FmuModel`].
//!   It knows nothing of physics.
//! - [`fmus`]: the thin adapters that bind a physics model to the shell (variable table, parameter
//!   validation, stepping).
//! - [`scenario`] and [`closed_loop`]: closed-loop scenario files, flying them through the master,
//!   tracking metrics.
//! - [`cosim`]: an ordinary FMI 2.0 importer and fixed-step co-simulation master (libloading).
//! - [`campaign`]: flight campaigns over the envelope and Monte Carlo plants (`hssv campaign`).
//! - [`results`]: result tables and their CSV form; [`plot`]: PNG plots of them.

pub mod campaign;
pub mod closed_loop;
pub mod cosim;
pub mod error;
pub mod fmi2;
pub mod fmus;
pub mod integrate;
pub mod lpv;
pub mod plot;
pub mod results;
pub mod scenario;
pub mod vehicle;
