//! Build script (the master's C logger shim is added here).
fn main() {}
