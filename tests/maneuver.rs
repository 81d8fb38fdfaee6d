//! `HssvManeuver.fmu` and the structure of the closed loop it feeds (issue 12):
//!
//! - the maneuver's native run over the reference maneuver is the checked-in reference result;
//! - plant, controller and maneuver connected by name in the in-repo master (Gauss-Seidel, the
//!   maneuver stepped last) fly the reference maneuver exactly as `hssv fly` does with its input
//!   table: one interpretation of a scenario;
//! - the declared ModelStructure of the three FMUs has no algebraic loop, at communication points
//!   nor at initialization;
//! - the committed controller data file obeys the declared structure (strictly proper from the
//!   measured rates), and a data file that does not is refused by name.
//!
//! The master tests need the packaged FMUs (`cargo run --release -p fmu-build`).

mod common;

use common::{fmu, root};
use hssv::closed_loop;
use hssv::cosim::master::{Experiment, Master, Order};
use hssv::cosim::{Fmu, InstanceOptions, LogLevel};
use hssv::fmi2::{Causality, FmuModel, Variable, xml};
use hssv::fmus::controller::{self, HssvLpvController};
use hssv::fmus::maneuver::{self, HssvManeuver};
use hssv::fmus::plant::HssvPlant;
use hssv::lpv::data::ControllerData;
use hssv::results::Table;
use hssv::scenario::Scenario;
use std::collections::{BTreeMap, BTreeSet};

const REFERENCE: &str = "examples/scenarios/reference.toml";

fn assert_agree(what: &str, a: &Table, b: &Table, columns: &[String]) {
    for c in columns {
        let (x, y) = (a.column(c).unwrap(), b.column(c).unwrap());
        assert_eq!(x.len(), y.len(), "{what}: {c} rows");
        let range = y.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v))
            - y.iter().fold(f64::INFINITY, |m, v| m.min(*v));
        let big = y.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let allowance = 1e-9 * range.max(big) + 1e-12;
        let diff = x
            .iter()
            .zip(&y)
            .fold(0.0f64, |m, (p, q)| m.max((p - q).abs()));
        assert!(
            diff <= allowance,
            "{what}: {c} differs by {diff:e} (allowed {allowance:e})"
        );
    }
}

#[test]
fn native_run_over_the_reference_maneuver_is_the_checked_in_reference_result() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::copy(
        root().join(REFERENCE),
        dir.path().join(maneuver::SCENARIO_FILE),
    )
    .unwrap();
    let native = maneuver::simulate(dir.path(), None, None).unwrap();
    let reference = Table::read_csv(&root().join("tests/reference/HssvManeuver_out.csv")).unwrap();
    assert_eq!(native.names, reference.names);
    assert_agree("native vs reference", &native, &reference, &native.names);
    let q = native.column("q_ref").unwrap();
    let t = native.column("time").unwrap();
    let at = |time: f64| q[t.iter().position(|x| (x - time).abs() < 1e-12).unwrap()];
    assert_eq!(
        (at(0.099), at(0.1), at(0.599), at(0.6)),
        (0.0, 0.1, 0.1, 0.0)
    );
}

#[test]
fn the_maneuver_fmu_in_the_master_flies_the_reference_maneuver_like_hssv_fly() {
    let scenario = Scenario::load(&root().join(REFERENCE)).unwrap();
    let fly = closed_loop::fly(
        &scenario,
        &fmu("HssvPlant"),
        &fmu("HssvLpvController"),
        LogLevel::Error,
    )
    .unwrap();
    let opts = InstanceOptions {
        log_level: LogLevel::Error,
        ..Default::default()
    };
    let instances = [
        ("plant", "HssvPlant"),
        ("controller", "HssvLpvController"),
        ("maneuver", "HssvManeuver"),
    ]
    .iter()
    .map(|(n, id)| Fmu::load(fmu(id)).unwrap().instantiate(n, &opts).unwrap())
    .collect();
    let mut master = Master::new(instances).unwrap();
    let made = master.connect_by_name().unwrap();
    assert!(
        made.iter()
            .any(|c| c.from.instance == "maneuver" && c.to.variable == "q_ref")
    );
    for (target, value) in scenario.start_values() {
        if target.starts_with("plant.") {
            master.set_start(&target, &value).unwrap();
        }
    }
    let run = master
        .run(&Experiment {
            start_time: 0.0,
            stop_time: scenario.run.stop_time,
            step: scenario.run.step,
            order: Order::GaussSeidel,
            tolerance: None,
        })
        .unwrap();
    assert!(run.discarded.is_none());
    let table = run.recording.to_table();
    let columns: Vec<String> = fly
        .table
        .names
        .iter()
        .filter(|n| n.starts_with("plant.") || n.starts_with("controller."))
        .cloned()
        .collect();
    assert!(columns.len() > 30, "{columns:?}");
    assert_agree("maneuver FMU vs hssv fly", &table, &fly.table, &columns);
}

/// The dependency edges input -> output of one model (`instance.name` both ends), at
/// communication points or at initialization.
fn edges<M: FmuModel>(instance: &str, initial: bool) -> Vec<(String, String)> {
    let vars: Vec<Variable<M>> = M::variables();
    let (outputs, unknowns) = xml::model_structure(&vars);
    let list = if initial { unknowns } else { outputs };
    let mut e = Vec::new();
    for i in list {
        let v = &vars[i - 1];
        let deps = if initial {
            xml::initial_dependencies(&vars, v)
        } else {
            xml::dependencies(&vars, v)
        };
        for d in deps {
            if vars[d - 1].causality == Causality::Input {
                e.push((
                    format!("{instance}.{}", vars[d - 1].name),
                    format!("{instance}.{}", v.name),
                ));
            }
        }
    }
    e
}

fn outputs<M: FmuModel>() -> BTreeSet<&'static str> {
    M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.name)
        .collect()
}

fn inputs<M: FmuModel>() -> Vec<&'static str> {
    M::variables()
        .iter()
        .filter(|v| v.causality == Causality::Input)
        .map(|v| v.name)
        .collect()
}

#[test]
fn the_closed_loop_has_no_algebraic_loop_in_steps_nor_at_initialization() {
    for initial in [false, true] {
        let mut graph: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let mut add = |(a, b): (String, String)| graph.entry(a).or_default().push(b);
        edges::<HssvPlant>("plant", initial)
            .into_iter()
            .for_each(&mut add);
        edges::<HssvLpvController>("controller", initial)
            .into_iter()
            .for_each(&mut add);
        edges::<HssvManeuver>("maneuver", initial)
            .into_iter()
            .for_each(&mut add);
        // Connections by equal names (as the SSP and the master make them).
        let out = [
            ("plant", outputs::<HssvPlant>()),
            ("controller", outputs::<HssvLpvController>()),
            ("maneuver", outputs::<HssvManeuver>()),
        ];
        for (sink, ins) in [
            ("plant", inputs::<HssvPlant>()),
            ("controller", inputs::<HssvLpvController>()),
        ] {
            for i in ins {
                for (src, o) in &out {
                    if *src != sink && o.contains(i) {
                        add((format!("{src}.{i}"), format!("{sink}.{i}")));
                    }
                }
            }
        }
        // Depth-first search for a cycle.
        fn visit(
            n: &str,
            g: &BTreeMap<String, Vec<String>>,
            state: &mut BTreeMap<String, u8>,
            path: &mut Vec<String>,
        ) -> Option<Vec<String>> {
            match state.get(n) {
                Some(1) => return Some(path.clone()),
                Some(2) => return None,
                _ => {}
            }
            state.insert(n.to_string(), 1);
            path.push(n.to_string());
            for m in g.get(n).into_iter().flatten() {
                if let Some(c) = visit(m, g, state, path) {
                    return Some(c);
                }
            }
            path.pop();
            state.insert(n.to_string(), 2);
            None
        }
        let mut state = BTreeMap::new();
        for n in graph.keys() {
            let cycle = visit(n, &graph, &mut state, &mut Vec::new());
            assert!(
                cycle.is_none(),
                "algebraic loop (initial = {initial}): {cycle:?}"
            );
        }
    }
}

#[test]
fn the_committed_controller_is_strictly_proper_from_the_measured_rates() {
    let text = std::fs::read_to_string(root().join("data/controller.json")).unwrap();
    let data = ControllerData::from_json(&text).unwrap();
    let max = controller::feedthrough_by_input(&data);
    eprintln!(
        "max |mixer DK| over the grid per input (p_ref, q_ref, r_ref, p, q, r, alpha, beta): {max:?}; threshold {:e}",
        controller::RATE_FEEDTHROUGH_THRESHOLD
    );
    controller::check_structure(&data).unwrap_or_else(|e| {
        panic!("data/controller.json violates the controller FMU's declared ModelStructure: {e}")
    });
    // The declared dependencies are the rule: references, V and sigma, never the measured rates.
    for v in HssvLpvController::variables() {
        if v.causality == Causality::Output {
            assert_eq!(v.depends_on, controller::FEEDTHROUGH, "{}", v.name);
            for k in controller::MEASURED_RATES {
                assert!(!v.depends_on.contains(&hssv::lpv::data::MEASURED_INPUTS[k]));
            }
        }
    }
    // A redesign with feedthrough from a measured rate fails loudly.
    let mut bad = data.clone();
    bad.points[0].dk[0][4] = 1e-3;
    let e = controller::check_structure(&bad).unwrap_err();
    assert_eq!(e.measurement, "q", "{e}");
    assert!(e.max > controller::RATE_FEEDTHROUGH_THRESHOLD, "{e}");
    // The message the FMU logs when it refuses such a file.
    assert!(e.to_string().contains("strictly proper"), "{e}");
}

#[test]
fn the_maneuver_library_exports_the_34_functions_and_links_no_solver() {
    let f = Fmu::load(fmu("HssvManeuver")).unwrap();
    let so = f.library_path();
    let nm = std::process::Command::new("nm")
        .args(["-D", "--defined-only"])
        .arg(so)
        .output()
        .expect("cannot run nm");
    let text = String::from_utf8_lossy(&nm.stdout);
    let fmi: BTreeSet<&str> = text
        .lines()
        .filter_map(|l| l.split_whitespace().last())
        .filter(|s| s.starts_with("fmi2"))
        .collect();
    assert_eq!(fmi.len(), 34, "{fmi:?}");
    let ldd = std::process::Command::new("ldd")
        .arg(so)
        .output()
        .expect("cannot run ldd");
    let libs = String::from_utf8_lossy(&ldd.stdout).to_lowercase();
    for bad in ["openblas", "gfortran"] {
        assert!(!libs.contains(bad), "HssvManeuver links {bad}:\n{libs}");
    }
}
