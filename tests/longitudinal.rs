//! HssvLongitudinal: the native run reproduces the checked-in reference result, which shows the
//! open-loop divergence into tail-slap (the other legs of the native / master / fmpy agreement are in
//! `tests/agreement.rs` and `tests/python/test_fmpy.py`).

mod common;

use common::root;
use hssv::fmi2::native;
use hssv::fmus::longitudinal::HssvLongitudinal;
use hssv::results::Table;

#[test]
fn the_native_run_reproduces_the_reference_result() {
    let reference = Table::read_csv(&root().join("tests/reference/HssvLongitudinal_out.csv"))
        .expect("the reference result is checked in");
    let run = native::simulate::<HssvLongitudinal>(&[], None, None).expect("native run");
    assert!(run.discarded.is_none(), "{:?}", run.discarded);
    // docs/interfaces.md 7: equal means |d| <= 1e-9 max(range, max|x|) + 1e-12 per signal.
    let (column, ratio, diff) = reference.agreement(&run.table, 1e-9).expect("same rows");
    assert!(ratio <= 1.0, "{column} differs by {diff:e}");
    assert_eq!(reference.names, run.table.names);
}

#[test]
fn the_reference_shows_the_open_loop_divergence_into_tail_slap() {
    // docs/model.md 1.7 / V11: from trim plus w0 = 0.1 m/s the vehicle diverges, reaches the wall
    // after about 0.23 s, then slaps alternately on the lower and upper walls with growing
    // amplitude.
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
