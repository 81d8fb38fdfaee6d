//! HssvLongitudinal: the checked-in files match the code, and the native run reproduces the
//! checked-in reference result (the first leg of the native / master / fmpy agreement; the other two
//! are in `tests/cosim_fmus.rs` and `tests/python/test_fmpy.py`).

use hssv::fmi2::{FmuModel, native, xml};
use hssv::fmus::longitudinal::HssvLongitudinal;
use hssv::results::Table;
use std::path::Path;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

#[test]
fn the_checked_in_model_description_is_what_the_code_generates() {
    let checked_in = std::fs::read_to_string(root().join("modelDescription/HssvLongitudinal.xml"))
        .expect("modelDescription/HssvLongitudinal.xml is checked in");
    assert!(
        checked_in == xml::model_description::<HssvLongitudinal>(),
        "modelDescription/HssvLongitudinal.xml drifted from the variable table: regenerate it with \
         `cargo run --release -p fmu-build -- --update-references` and review the diff"
    );
}

#[test]
fn the_variable_table_obeys_the_rules_fmpy_does_not_check() {
    // fmi2-cs 2.4: unique value references per base type, one independent variable without start,
    // legal combinations, starts where required.
    let problems = xml::check_table(&HssvLongitudinal::variables());
    assert!(problems.is_empty(), "{problems:#?}");
    let (outputs, initial_unknowns) = xml::model_structure(&HssvLongitudinal::variables());
    assert_eq!(outputs.len(), 8, "interfaces.md 3 names eight outputs");
    assert!(
        initial_unknowns.windows(2).all(|w| w[0] < w[1]),
        "ascending, no duplicates"
    );
}

#[test]
fn the_native_run_reproduces_the_reference_result() {
    let reference = Table::read_csv(&root().join("tests/reference/HssvLongitudinal_out.csv"))
        .expect("the reference result is checked in");
    let run = native::simulate::<HssvLongitudinal>(&[], None, None).expect("native run");
    assert!(run.discarded.is_none(), "{:?}", run.discarded);
    // interfaces.md 7: equal means |d| <= 1e-9 max(range, max|x|) + 1e-12 per signal.
    let (column, ratio, diff) = reference.agreement(&run.table, 1e-9).expect("same rows");
    assert!(ratio <= 1.0, "{column} differs by {diff:e}");
    assert_eq!(reference.names, run.table.names);
}

#[test]
fn the_reference_shows_the_open_loop_divergence_into_tail_slap() {
    // hssv-model 1.7 / V11: from trim plus w0 = 0.1 m/s the vehicle diverges, reaches the wall after
    // about 0.23 s, then slaps alternately on the lower and upper walls with growing amplitude.
    let reference =
        Table::read_csv(&root().join("tests/reference/HssvLongitudinal_out.csv")).unwrap();
    let t = reference.column("time").unwrap();
    let f = reference.column("planing_force").unwrap();
    let first = t
        .iter()
        .zip(&f)
        .find(|(_, f)| **f != 0.0)
        .map(|(t, _)| *t)
        .unwrap();
    assert!(
        (first - 0.23).abs() < 0.02,
        "first wall contact at {first} s"
    );
    // Alternating contacts: sign changes of the planing force between contacts.
    let mut contacts: Vec<f64> = Vec::new();
    let mut in_contact = false;
    for &x in &f {
        if x != 0.0 && !in_contact {
            contacts.push(x.signum());
        }
        in_contact = x != 0.0;
    }
    assert!(contacts.len() >= 4, "{} contacts", contacts.len());
    assert!(
        contacts.windows(2).all(|w| w[0] != w[1]),
        "walls alternate: {contacts:?}"
    );
}
