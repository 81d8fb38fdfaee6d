//! The `hssv` command-line tool.
fn main() {}
