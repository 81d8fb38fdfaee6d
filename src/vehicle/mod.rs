//! Vehicle physics, free of FMI: the longitudinal Dzielski-Kurdila benchmark and the 6-DOF model.

pub mod benchmark;
pub mod sixdof;
