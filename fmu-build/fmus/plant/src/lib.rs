//! The shared library of `HssvPlant.fmu`: the 34 FMI 2.0 functions over the 6-DOF plant.
hssv::export_fmu!(hssv::fmus::plant::HssvPlant);
