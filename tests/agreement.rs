//! The three-way agreement of docs/interfaces.md 7 for both shipped FMUs: the native run
//! (`hssv::fmi2::native`, the model driven through the shell's `Instance` in this process), the
//! packaged FMU through the in-repo master, and the checked-in reference result.
//! Equal means |d| <= 1e-9·max(range, max|x|) + 1e-12 per signal.
//!
//! HssvPlant's DefaultExperiment sits in its trim, where every leg could be wrong in the same
//! quiet way; so it also runs a maneuver (`tests/reference/HssvPlant_maneuver_in.csv`): the
//! cavitator pitch command steps by +0.004 rad at 0.05 s and fins 2/4 (bottom/top) fly a ±0.01 rad
//! doublet from 0.1 to 0.2 s. The transom then planes on the cavity wall from t = 0.201 s on (98
//! of the 501 rows), through the tail-slap that follows. The file has one row per communication
//! point (t = k·1 ms, written in shortest round-trip form), so every importer reads the same
//! doubles whatever its interpolation formula.
//!
//! Measured (release build, x86-64): every pair is bit-identical, max |d| = 0 on every column of
//! both DefaultExperiments (native/master/reference) and of the maneuver (native/master); the
//! tolerance above is what the tests enforce. The printed lines give the numbers:
//! `cargo test --release --test agreement -- --nocapture`.
//!
//! Needs the packaged FMUs: `cargo run --release -p fmu-build`.

mod common;

use common::{fmu, root};
use hssv::cosim::input::InputTable;
use hssv::cosim::master::{Experiment, Master, Order, RunResult};
use hssv::cosim::{Fmu, InstanceOptions, LogLevel};
use hssv::fmi2::native::{self, NativeResult};
use hssv::fmi2::{FmuModel, xml};
use hssv::fmus::longitudinal::HssvLongitudinal;
use hssv::fmus::plant::HssvPlant;
use hssv::results::Table;

/// docs/interfaces.md 7.
const REL: f64 = 1e-9;

fn load(id: &str) -> Fmu {
    let path = fmu(id);
    Fmu::load(&path).unwrap_or_else(|e| panic!("loading {}: {e}", path.display()))
}

fn reference(id: &str) -> Table {
    Table::read_csv(&root().join(format!("tests/reference/{id}_out.csv")))
        .expect("the reference result is checked in")
}

fn maneuver_input() -> InputTable {
    InputTable::from_csv(root().join("tests/reference/HssvPlant_maneuver_in.csv"))
        .expect("the maneuver input is checked in")
}

/// The packaged FMU's DefaultExperiment through the master, optionally fed from an input table.
fn master_run<M: FmuModel>(inputs: Option<InputTable>) -> Table {
    let info = M::info();
    let fmu = load(info.model_identifier);
    assert_eq!(
        fmu.model_description().guid,
        xml::guid::<M>(),
        "the packaged FMU is older than the code: run `cargo run --release -p fmu-build`"
    );
    let options = InstanceOptions {
        log_level: LogLevel::Off,
        ..Default::default()
    };
    let instance = fmu.instantiate("m", &options).unwrap();
    let mut master = Master::new(vec![instance]).unwrap();
    if let Some(t) = inputs {
        master.set_inputs(t).unwrap();
    }
    let run: RunResult = master
        .run(&Experiment {
            start_time: info.start_time,
            stop_time: info.stop_time,
            step: info.step_size,
            order: Order::GaussSeidel,
            tolerance: None,
        })
        .unwrap();
    assert!(run.discarded.is_none(), "{:?}", run.discarded);
    let r = &run.recording;
    let mut table = Table::new(r.columns.clone());
    table.rows = (0..r.rows()).map(|i| r.row(i).to_vec()).collect();
    table
}

fn native_run<M: FmuModel>(inputs: Option<&InputTable>) -> Table {
    let run: NativeResult = match inputs {
        None => native::simulate::<M>(&[], None, None),
        Some(table) => {
            let vrs: Vec<u32> = table
                .names()
                .iter()
                .map(|n| {
                    M::variables()
                        .iter()
                        .find(|v| v.name == n.as_str())
                        .unwrap_or_else(|| panic!("no variable {n}"))
                        .vr
                })
                .collect();
            // The master's rule: Real inputs interpolated at the step's start time, held over it.
            let f = |t: f64| -> Vec<(u32, f64)> {
                vrs.iter()
                    .enumerate()
                    .map(|(c, &vr)| (vr, table.interpolate(c, t)))
                    .collect()
            };
            native::run::<M>(&native::Run {
                inputs: Some(&f),
                ..native::Run::default()
            })
        }
    }
    .expect("native run");
    assert!(run.discarded.is_none(), "{:?}", run.discarded);
    run.table
}

/// The largest |d| over all shared columns, and the agreement ratio of the worst column (<= 1
/// passes).
fn compare(what: &str, a: &Table, b: &Table) -> f64 {
    let (column, ratio, diff) = a
        .agreement(b, REL)
        .unwrap_or_else(|e| panic!("{what}: {e}"));
    let max_abs = a
        .names
        .iter()
        .enumerate()
        .filter_map(|(i, n)| b.column_index(n).map(|j| (i, j)))
        .flat_map(|(i, j)| {
            a.rows
                .iter()
                .zip(&b.rows)
                .map(move |(x, y)| (x[i] - y[j]).abs())
        })
        .fold(0.0f64, f64::max);
    println!(
        "{what}: max |d| = {max_abs:e} over all columns; worst column {column}: |d| = {diff:e}, \
         {ratio:.3e} of its allowance"
    );
    assert!(
        ratio <= 1.0,
        "{what}: {column} differs by {diff:e}, beyond 1e-9 of its range (ratio {ratio})"
    );
    max_abs
}

fn three_way<M: FmuModel>() {
    let id = M::info().model_identifier;
    let reference = reference(id);
    let native = native_run::<M>(None);
    let master = master_run::<M>(None);
    assert_eq!(native.names, reference.names, "{id}: native columns");
    assert_eq!(master.names, reference.names, "{id}: master columns");
    compare(&format!("{id}: native vs reference"), &reference, &native);
    compare(&format!("{id}: master vs reference"), &reference, &master);
    compare(&format!("{id}: master vs native"), &native, &master);
}

#[test]
fn hssv_longitudinal_native_master_and_reference_agree() {
    three_way::<HssvLongitudinal>();
}

#[test]
fn hssv_plant_native_master_and_reference_agree() {
    three_way::<HssvPlant>();
}

#[test]
fn hssv_plant_maneuver_with_planing_agrees_between_native_and_master() {
    let table = maneuver_input();
    let native = native_run::<HssvPlant>(Some(&table));
    let master = master_run::<HssvPlant>(Some(table));
    assert_eq!(native.names, master.names);
    compare("HssvPlant maneuver: master vs native", &native, &master);

    // The maneuver must exercise what the trim does not: planing, yaw, and the cavity memory.
    let t = master.column("time").unwrap();
    let planing = master.column("planing_force").unwrap();
    let first = t
        .iter()
        .zip(&planing)
        .find(|(_, f)| **f > 0.0)
        .map(|(t, _)| *t)
        .expect("the transom never planes in the maneuver");
    assert!(first < 0.3, "planing starts only at {first} s");
    let planing_rows = planing.iter().filter(|f| **f > 0.0).count();
    assert!(planing_rows > 50, "planing in only {planing_rows} rows");
    let r = master.column("r").unwrap();
    assert!(
        r.iter().fold(0.0f64, |m, x| m.max(x.abs())) > 0.1,
        "the fin doublet produced no yaw rate"
    );
    // And it is not the equilibrium run.
    let trim = reference("HssvPlant");
    let q_trim = trim.column("q").unwrap();
    assert!(
        q_trim.iter().all(|q| q.abs() < 1e-9),
        "the trim run is not level"
    );
}
