//! Build script: compiles the co-simulation master's C logger shim (`src/cosim/logger.c`).
//!
//! FMI 2.0's logger is C-variadic; defining a variadic function in stable Rust is impossible, so a
//! small C function formats the message and forwards it to Rust (docs/fmi.md 5.4, 7(c)).
fn main() {
    println!("cargo:rerun-if-changed=src/cosim/logger.c");
    cc::Build::new()
        .file("src/cosim/logger.c")
        .warnings(true)
        .compile("hssv_cosim_logger");
}
