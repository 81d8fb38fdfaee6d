//! Vehicle physics, free of FMI: the longitudinal Dzielski-Kurdila benchmark and the 6-DOF model,
//! and the Logvinovich cavity profile both evaluate.

pub mod benchmark;
pub mod logvinovich;
pub mod sixdof;
