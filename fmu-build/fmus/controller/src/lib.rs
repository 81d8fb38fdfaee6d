//! The shared library of `HssvLpvController.fmu`: the 34 FMI 2.0 functions over the LPV controller
//! runtime. The controller itself is read from the FMU's `resources/controller.json`.
hssv::export_fmu!(hssv::fmus::controller::HssvLpvController);
