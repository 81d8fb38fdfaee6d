//! The shared library of `HssvManeuver.fmu`: the 34 FMI 2.0 functions over a scenario's signals.
hssv::export_fmu!(hssv::fmus::maneuver::HssvManeuver);
