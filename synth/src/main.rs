//! The `hssv-synth` command line.
fn main() {}
