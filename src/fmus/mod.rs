//! Adapters binding the physics models to the FMI shell: each file declares one FMU's variable
//! table, validates its parameters and steps its model. The shell and the physics stay unaware of
//! each other; these files are the only place where both are named.

pub mod plant;
