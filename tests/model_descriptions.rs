//! Every FMU's checked-in `modelDescription/<id>.xml` is what the code generates, and every
//! variable table obeys the rules fmpy does not check for FMI 2 (docs/fmi.md 2.4: value references
//! unique per base type, exactly one independent variable without start, legal combinations,
//! starts where required, dependencies naming inputs).

use hssv::fmi2::{FmuModel, xml};
use hssv::fmus::{
    controller::HssvLpvController, longitudinal::HssvLongitudinal, maneuver::HssvManeuver,
    plant::HssvPlant,
};
use std::path::Path;

fn check<M: FmuModel>() {
    let id = M::info().model_identifier;
    let problems = xml::check_table(&M::variables());
    assert!(problems.is_empty(), "{id}: {problems:#?}");
    let (outputs, initial_unknowns) = xml::model_structure(&M::variables());
    assert!(!outputs.is_empty(), "{id} has outputs");
    assert!(
        initial_unknowns.windows(2).all(|w| w[0] < w[1]),
        "{id}: InitialUnknowns ascending without duplicates"
    );
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("modelDescription/{id}.xml"));
    let checked_in = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{} is checked in: {e}", path.display()));
    assert!(
        checked_in == xml::model_description::<M>(),
        "{} drifted from the variable table: regenerate it with \
         `cargo run --release -p fmu-build -- --update-references` and review the diff",
        path.display()
    );
}

#[test]
fn hssv_longitudinal() {
    check::<HssvLongitudinal>();
}

#[test]
fn hssv_plant() {
    check::<HssvPlant>();
}

#[test]
fn hssv_lpv_controller() {
    check::<HssvLpvController>();
}

#[test]
fn hssv_maneuver() {
    check::<HssvManeuver>();
}

#[test]
fn guids_differ_between_models() {
    let g = [
        xml::guid::<HssvLongitudinal>(),
        xml::guid::<HssvPlant>(),
        xml::guid::<HssvLpvController>(),
        xml::guid::<HssvManeuver>(),
    ];
    let distinct: std::collections::BTreeSet<&String> = g.iter().collect();
    assert_eq!(distinct.len(), g.len());
}
