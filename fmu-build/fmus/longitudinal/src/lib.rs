//! The shared library of `HssvLongitudinal.fmu`: the 34 FMI 2.0 functions over the benchmark model.
hssv::export_fmu!(hssv::fmus::longitudinal::HssvLongitudinal);
