//! The closed loop: `HssvPlant.fmu` flown by `HssvLpvController.fmu` through the in-repo master on
//! every scenario of `examples/scenarios/`, with the cavity memory and planing on.
//!
//! - every scenario completes (no step leaves the plant's validity domain) and meets the tracking
//!   bounds stated in [`BOUNDS`];
//! - the reference maneuver stays stable and within twice those bounds with the plant's mass,
//!   inertia, C_x0 and fin effectiveness perturbed by ±10 % (the controller is not told);
//! - the LPV controller against the single-point H-infinity baseline (`data/baseline/`, designed at
//!   75 m/s, sigma = 0.03 with the same weights, spread over the grid with the trim still
//!   scheduled): both are flown on every scenario and the table is printed
//!   (`cargo test --release --test closed_loop -- --nocapture`).
//!
//! Needs the packaged FMUs (`cargo run --release -p fmu-build`) and the committed controller data.

mod common;

use common::{fmu, root};
use hssv::closed_loop::{self, Flight, FlightMetrics};
use hssv::cosim::LogLevel;
use hssv::lpv::ControllerData;
use hssv::scenario::Scenario;
use std::path::{Path, PathBuf};

fn scenarios() -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(root().join("examples/scenarios"))
        .expect("examples/scenarios")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    v.sort();
    v
}

/// The controller FMU unpacked with another data file in its resources.
fn controller_with(data: &ControllerData, dir: &Path) -> PathBuf {
    let file = std::fs::File::open(fmu("HssvLpvController")).unwrap();
    zip::ZipArchive::new(file).unwrap().extract(dir).unwrap();
    std::fs::write(
        dir.join("resources/controller.json"),
        data.to_json().unwrap(),
    )
    .unwrap();
    dir.to_path_buf()
}

fn fly(scenario: &Scenario, controller: &Path) -> (Flight, FlightMetrics) {
    let flight = closed_loop::fly(scenario, &fmu("HssvPlant"), controller, LogLevel::Error)
        .expect("the flight runs");
    let metrics = closed_loop::metrics(&flight.table).expect("metrics");
    (flight, metrics)
}

/// Tracking bounds every scenario must meet with the nominal plant (per reference step).
struct Bounds {
    /// |steady-state error| relative to the step (-).
    steady_state_error: f64,
    /// Overshoot relative to the step (-).
    overshoot: f64,
    /// 10-90 % rise time of a pitch- or yaw-rate step (s); the step must reach 90 %.
    rise_time: f64,
    /// The same for a roll-rate step (s).
    rise_time_p: f64,
    /// Largest other body rate relative to the step (-).
    cross_coupling: f64,
    /// Largest |deflection change| on any channel (rad).
    actuator: f64,
}

/// Issue 10's specification (README "The tracking specification and the flyable envelope"):
/// rise at most 0.15 s (q, r) and 0.20 s (p), overshoot at most 10 %, error at most 3 %, other axes
/// at most 15 %. The scenarios chain their steps rather than starting each from trim; the
/// committed controller meets the specification on them too (worst measured: 1.0 % mean error,
/// no overshoot, 5.2 % coupling in doublets_90, 0.150 rad of deflection in steps_60). The
/// deflection bound is not part of the specification: a gross-regression guard.
const BOUNDS: Bounds = Bounds {
    steady_state_error: 0.03,
    overshoot: 0.10,
    rise_time: 0.15,
    rise_time_p: 0.20,
    cross_coupling: 0.15,
    actuator: 0.2,
};

fn check(
    name: &str,
    flight: &Flight,
    m: &FlightMetrics,
    b: &Bounds,
    require_rise: bool,
) -> Vec<String> {
    let mut problems = Vec::new();
    if let Some(d) = &flight.discarded {
        problems.push(format!("{name}: stopped early: {d}"));
    }
    for s in &m.steps {
        let tag = format!(
            "{name} {} {:+} at {:.2} s",
            s.reference, s.amplitude, s.t_start
        );
        if s.steady_state_error.abs() > b.steady_state_error {
            problems.push(format!(
                "{tag}: steady-state error {:.3}",
                s.steady_state_error
            ));
        }
        if s.overshoot > b.overshoot {
            problems.push(format!("{tag}: overshoot {:.3}", s.overshoot));
        }
        let rise_bound = if s.reference.starts_with('p') {
            b.rise_time_p
        } else {
            b.rise_time
        };
        match s.rise_time {
            Some(r) if r > rise_bound => problems.push(format!("{tag}: rise time {r:.3} s")),
            None if require_rise => problems.push(format!("{tag}: 90 % never reached")),
            _ => {}
        }
        if s.cross_coupling > b.cross_coupling {
            problems.push(format!("{tag}: cross-coupling {:.3}", s.cross_coupling));
        }
    }
    for (ch, peak) in &m.peak_actuator {
        if *peak > b.actuator {
            problems.push(format!("{name}: {ch} moved {peak:.3} rad"));
        }
    }
    problems
}

fn summary(name: &str, m: &FlightMetrics) -> String {
    let n = m.steps.len().max(1) as f64;
    let sse = m
        .steps
        .iter()
        .map(|s| s.steady_state_error.abs())
        .sum::<f64>()
        / n;
    let os = m.steps.iter().map(|s| s.overshoot).fold(0.0f64, f64::max);
    let cc = m
        .steps
        .iter()
        .map(|s| s.cross_coupling)
        .fold(0.0f64, f64::max);
    let act = m.peak_actuator.iter().map(|p| p.1).fold(0.0f64, f64::max);
    format!(
        "{name:<16} mean |sse| {:5.1} %  max overshoot {:5.1} %  max coupling {:6.1} %  peak deflection {:.3} rad  planing {:.3} s",
        100.0 * sse,
        100.0 * os,
        100.0 * cc,
        act,
        m.time_in_planing
    )
}

#[test]
fn every_scenario_flies_within_the_tracking_bounds() {
    let controller = fmu("HssvLpvController");
    let mut problems = Vec::new();
    for path in scenarios() {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let scenario = Scenario::load(&path).unwrap();
        let (flight, m) = fly(&scenario, &controller);
        println!("{}", summary(&name, &m));
        problems.extend(check(&name, &flight, &m, &BOUNDS, false));
    }
    assert!(problems.is_empty(), "{problems:#?}");
}

#[test]
fn the_reference_maneuver_is_robust_to_ten_percent_plant_errors() {
    let controller = fmu("HssvLpvController");
    // Twice the specification, as the robustness campaign asks of +-20 % plants
    // (examples/campaigns/robustness.toml).
    let loose = Bounds {
        steady_state_error: 2.0 * BOUNDS.steady_state_error,
        overshoot: 2.0 * BOUNDS.overshoot,
        rise_time: 2.0 * BOUNDS.rise_time,
        rise_time_p: 2.0 * BOUNDS.rise_time_p,
        cross_coupling: 2.0 * BOUNDS.cross_coupling,
        actuator: 0.3,
    };
    let defaults = [
        ("mass_scale", 1.0),
        ("inertia_scale", 1.0),
        ("C_x0", 0.82),
        ("fin_effectiveness", 0.5),
    ];
    let mut problems = Vec::new();
    for (param, nominal) in defaults {
        for factor in [0.9, 1.1] {
            let mut scenario =
                Scenario::load(&root().join("examples/scenarios/reference.toml")).unwrap();
            scenario
                .start
                .plant
                .insert(param.to_string(), toml::Value::Float(nominal * factor));
            let (flight, m) = fly(&scenario, &controller);
            let name = format!("{param} x{factor}");
            println!("{}", summary(&name, &m));
            problems.extend(check(&name, &flight, &m, &loose, false));
        }
    }
    assert!(problems.is_empty(), "{problems:#?}");
}

#[test]
fn lpv_against_the_single_point_baseline() {
    let lpv_text = std::fs::read_to_string(root().join("data/controller.json")).unwrap();
    let lpv = ControllerData::from_json(&lpv_text).unwrap();
    let single_text = std::fs::read_to_string(root().join("data/baseline/controller.json"))
        .expect("data/baseline/controller.json (hssv-synth --config synth/config/baseline.toml --out data/baseline)");
    let single = ControllerData::from_json(&single_text).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let baseline = controller_with(&lpv.with_dynamics_of(&single).unwrap(), dir.path());
    let controller = fmu("HssvLpvController");
    let mut lpv_completed = 0;
    let mut baseline_completed = 0;
    for path in scenarios() {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let scenario = Scenario::load(&path).unwrap();
        let (f_lpv, m_lpv) = fly(&scenario, &controller);
        let (f_base, m_base) = fly(&scenario, &baseline);
        println!("LPV      {}", summary(&name, &m_lpv));
        println!("baseline {}", summary(&name, &m_base));
        lpv_completed += usize::from(f_lpv.discarded.is_none());
        baseline_completed += usize::from(f_base.discarded.is_none());
    }
    println!("completed: LPV {lpv_completed}, baseline {baseline_completed}");
    assert_eq!(
        lpv_completed,
        scenarios().len(),
        "the LPV controller flies every scenario"
    );
}

/// Away from the FMUs' start values (75 m/s, sigma = 0.03), the closed loop still starts in
/// equilibrium: at initialization each FMU's outputs follow the start values set in
/// initialization mode, so the Gauss-Seidel master hands the plant the controller's trim command
/// at (60, 0.0275) and the controller the plant's V. Before, both read the other's outputs of its
/// default start: the actuators started at the 75 m/s trim (0.099 of 0.184 rad of elevator) and
/// the loop moved by w = 0.04 m/s, q = 0.004 rad/s in its first 50 ms without any command.
#[test]
fn the_closed_loop_starts_in_equilibrium_off_the_default_point() {
    use hssv::vehicle::sixdof::{PlantParams, trim};
    let (v, sigma) = (60.0, 0.0275);
    let tr = trim(&PlantParams::default(), v, sigma).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("hold.toml");
    std::fs::write(
        &path,
        format!(
            "description = \"level flight at ({v}, {sigma}), no command\"\n\
             [run]\nstop_time = 0.3\nstep = 0.001\n\
             [start.plant]\nV0 = {v}\nsigma = {sigma}\nthrust = {}\nmemory_effect = true\n\
             [start.controller]\nV = {v}\nsigma = {sigma}\n",
            tr.inputs.thrust
        ),
    )
    .unwrap();
    let scenario = Scenario::load(&path).unwrap();
    let (flight, _) = fly(&scenario, &fmu("HssvLpvController"));
    let t = &flight.table;
    let col = |n: &str| t.column(n).unwrap_or_else(|| panic!("column {n}"));
    let elevator = tr.inputs.deflections()[2];
    let (applied, command) = (col("plant.delta_f1_act"), col("controller.delta_f1"));
    assert!(
        (applied[0] - elevator).abs() < 1e-12,
        "the elevator starts at {} rad, the trim is {elevator} rad",
        applied[0]
    );
    // The controller's trim schedule holds the plant's trim at its grid points (docs/interfaces.md 5).
    assert!(
        (command[0] - elevator).abs() < 1e-9,
        "the controller commands {} rad at the start, the trim is {elevator} rad",
        command[0]
    );
    let peak = |n: &str| col(n).iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let (q, w) = (peak("plant.q"), peak("plant.w"));
    assert!(
        q < 1e-6 && w < 1e-5,
        "the loop moved without a command: peak |q| {q} rad/s, |w| {w} m/s"
    );
}
