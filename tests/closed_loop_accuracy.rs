//! The accuracy of the fast closed loop (issue 11), stated and tested.
//!
//! The fast path is what the FMUs do by default: the plant's adaptive Dormand-Prince 5(4)
//! integrator with located kinks and the cavity history on its own grid (`integrator = 1`,
//! `internal_step = 1e-3` as an upper bound, `tolerance = 1e-9`), and the controller's
//! interpolated discretization (`exact_zoh = false`). The converged reference is the integrator
//! of the first releases at an eighth of its step, fixed-step RK4 at `internal_step = 1.25e-5` s
//! (with a history sample after every step), and the exact zero-order hold at every scheduling
//! point (`exact_zoh = true`).
//!
//! On the reference maneuver and on a planing maneuver (`skid_to_turn`: the transom planes for
//! about 0.45 s), every recorded output of both FMUs must agree with the reference to 1e-6 of its
//! range over the flight (the requirement), |Δ| ≤ 1e-6·range + 1e-15 (the floor only for
//! signals that do not move at all). The worst ratios are printed
//! (`cargo test --release --test closed_loop_accuracy -- --nocapture`).
//!
//! Needs the packaged FMUs (`cargo run --release -p fmu-build`).

mod common;

use common::{fmu, root};
use hssv::closed_loop;
use hssv::cosim::LogLevel;
use hssv::results::Table;
use hssv::scenario::Scenario;
use std::path::Path;

/// The bound: each output within this fraction of its range of the converged reference.
const RELATIVE_TO_RANGE: f64 = 1e-6;

fn fly(scenario: &Scenario) -> Table {
    fly_with(scenario, &fmu("HssvLpvController"))
}

fn fly_with(scenario: &Scenario, controller: &Path) -> Table {
    let flight = closed_loop::fly(scenario, &fmu("HssvPlant"), controller, LogLevel::Error)
        .expect("the flight runs");
    assert!(
        flight.discarded.is_none(),
        "{} discarded: {:?}",
        scenario.description,
        flight.discarded
    );
    flight.table
}

/// The scenario with the converged reference's settings.
fn reference_settings(mut s: Scenario) -> Scenario {
    s.start
        .plant
        .insert("integrator".into(), toml::Value::Integer(2));
    s.start
        .plant
        .insert("internal_step".into(), toml::Value::Float(1.25e-5));
    s.start
        .controller
        .insert("exact_zoh".into(), toml::Value::Boolean(true));
    s
}

/// Asserts every column of `fast` within the bound of `reference`; returns the worst ratio
/// |Δ|/(1e-6·range) and its column.
fn compare(name: &str, fast: &Table, reference: &Table) -> (f64, String) {
    assert_eq!(fast.names, reference.names);
    assert_eq!(fast.rows.len(), reference.rows.len(), "{name}: row count");
    let mut worst = (0.0f64, String::new());
    let mut failures = Vec::new();
    for (c, col) in reference.names.iter().enumerate().skip(1) {
        let r: Vec<f64> = reference.rows.iter().map(|row| row[c]).collect();
        let lo = r.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = r.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let bound = RELATIVE_TO_RANGE * (hi - lo) + 1e-15;
        let (k, diff) = fast
            .rows
            .iter()
            .zip(&r)
            .map(|(row, rv)| (row[c] - rv).abs())
            .enumerate()
            .fold((0, 0.0f64), |m, (k, d)| if d > m.1 { (k, d) } else { m });
        let ratio = diff / bound;
        if ratio > worst.0 {
            worst = (ratio, col.clone());
        }
        // A NaN difference fails too.
        let within = diff <= bound;
        if !within {
            failures.push(format!(
                "{col}: |Δ| = {diff:.3e} at t = {} > {bound:.3e} (range {:.3e})",
                reference.rows[k][0],
                hi - lo
            ));
        }
    }
    println!(
        "{name}: worst output {} at {:.3} of its bound (1e-6 of its range)",
        worst.1, worst.0
    );
    assert!(
        failures.is_empty(),
        "{name}: outputs off the converged reference by more than 1e-6 of their range:\n{}",
        failures.join("\n")
    );
    worst
}

fn check(scenario_file: &str) {
    let s = Scenario::load(&root().join("examples/scenarios").join(scenario_file)).unwrap();
    let fast = fly(&s);
    let reference = fly(&reference_settings(s));
    compare(scenario_file, &fast, &reference);
}

#[test]
fn the_reference_maneuver_is_within_1e_6_of_range_of_the_converged_reference() {
    check("reference.toml");
}

#[test]
fn a_planing_maneuver_is_within_1e_6_of_range_of_the_converged_reference() {
    // The skid-to-turn flown by the earlier rate-only LPV design (data/rate_only/, from
    // synth/config/default.toml), which lets the sideslip build up until the transom planes. The
    // committed controller holds the incidence and no longer planes in any shipped scenario; this
    // test is about the integrator across the planing kinks, so it takes a controller that
    // reaches them.
    let dir = tempfile::tempdir().unwrap();
    let file = std::fs::File::open(fmu("HssvLpvController")).unwrap();
    zip::ZipArchive::new(file)
        .unwrap()
        .extract(dir.path())
        .unwrap();
    std::fs::copy(
        root().join("data/rate_only/controller.json"),
        dir.path().join("resources/controller.json"),
    )
    .unwrap();
    let s = Scenario::load(&root().join("examples/scenarios/skid_to_turn.toml")).unwrap();
    let t = fly_with(&s, dir.path());
    let c = t
        .names
        .iter()
        .position(|n| n == "plant.planing_force")
        .unwrap();
    let planing = t.rows.iter().filter(|r| r[c] > 0.0).count();
    assert!(
        planing > 100,
        "skid_to_turn under the rate-only design is meant to plane: {planing} steps"
    );
    let reference = fly_with(&reference_settings(s), dir.path());
    compare("skid_to_turn (rate-only design)", &t, &reference);
}
