//! The in-repo FMI 2.0 co-simulation master.
