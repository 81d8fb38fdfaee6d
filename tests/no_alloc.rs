//! No heap allocation per communication step (issue 11): a counting global allocator counts the
//! allocations of this test binary while
//!
//! - `HssvPlant` and `HssvLpvController` are stepped through the same `fmi2::Instance` the C
//!   functions call (fmi2SetReal of the connected inputs, fmi2DoStep, fmi2GetReal of every
//!   output), the controller with its scheduling point V moving every step;
//! - the in-repo master runs the packaged FMUs (their `.so` files allocate with their own
//!   allocator, so only the master's allocations are counted here), with an input table, in
//!   Gauss-Seidel and jacobi-init order: a run of twice the steps must allocate exactly as often
//!   as a short one (the per-run buffers are sized up front).
//!
//! Not covered, and documented: a step on which the controller's scheduling point enters a
//! sub-cell whose corner discretizations are not cached (one matrix exponential each, through
//! nalgebra's dynamic matrices) and a step with a saturated channel (the anti-windup solve)
//! allocate. Errors and logged warnings allocate their messages. Each test counts the allocations of its own thread
//! (the harness prints a finished test's result from another thread while the next one counts,
//! which made a global count fail now and then).

mod common;

use common::{fmu, root};
use hssv::fmi2::instance::Instance;
use hssv::fmi2::types::Status;
use hssv::fmi2::{FmuModel, xml};
use hssv::fmus::controller::HssvLpvController;
use hssv::fmus::plant::HssvPlant;
use hssv::lpv::data::PHYSICAL_CHANNELS;
use hssv::vehicle::sixdof::plant::DEFLECTION_NAMES;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::Path;

struct Counting;

thread_local! {
    /// Allocations of this thread: the harness's other threads (which print a finished test's
    /// result while another test counts) are not the code under test.
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    // `try_with`: the allocator also runs while a thread's locals are torn down.
    let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
}

// SAFETY: forwards to the system allocator; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        // SAFETY: forwarded contract.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded contract.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        // SAFETY: forwarded contract.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// The tests of this file run one at a time (each counts its own thread's allocations).
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn instance<M: FmuModel>(resources: Option<&Path>) -> Instance<M> {
    let guid = xml::guid::<M>();
    let location = resources.map(|p| p.to_string_lossy().into_owned());
    let mut inst = Instance::<M>::instantiate(
        "alloc",
        true,
        Some(&guid),
        &guid,
        location.as_deref(),
        false,
        Box::new(|_, _, _| {}),
    )
    .unwrap();
    assert_eq!(inst.setup_experiment(0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    inst
}

fn vrs<M: FmuModel>(inst: &Instance<M>, names: &[&str]) -> Vec<u32> {
    names
        .iter()
        .map(|n| inst.table().by_name(n).unwrap_or_else(|| panic!("{n}")).vr)
        .collect()
}

fn outputs<M: FmuModel>(inst: &Instance<M>) -> Vec<u32> {
    let mut v: Vec<u32> = M::variables()
        .iter()
        .filter(|v| v.causality == hssv::fmi2::Causality::Output)
        .map(|v| v.vr)
        .collect();
    v.sort();
    let _ = inst;
    v
}

#[test]
fn plant_and_controller_steps_allocate_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let mut plant = instance::<HssvPlant>(None);
    let mut ctrl = instance::<HssvLpvController>(Some(&root().join("data")));
    // The plant's commanded deflections, which the controller's commands feed.
    let plant_in = vrs(&plant, &DEFLECTION_NAMES);
    let plant_out = outputs(&plant);
    let ctrl_in = vrs(&ctrl, &["q_ref", "p", "q", "r", "V", "sigma"]);
    let ctrl_cmd = vrs(&ctrl, &PHYSICAL_CHANNELS);
    let ctrl_out = outputs(&ctrl);
    let idx = |name: &str| {
        let vr = plant.table().by_name(name).unwrap().vr;
        plant_out.iter().position(|&v| v == vr).unwrap()
    };
    let (ip, iq, ir) = (idx("p"), idx("q"), idx("r"));
    let mut po = vec![0.0; plant_out.len()];
    let mut co = vec![0.0; ctrl_out.len()];
    let mut cmd = vec![0.0; ctrl_cmd.len()];
    let h = 1e-3;
    let mut step =
        |k: usize, plant: &mut Instance<HssvPlant>, ctrl: &mut Instance<HssvLpvController>| {
            let t = k as f64 * h;
            assert_eq!(ctrl.get_real(&ctrl_cmd, &mut cmd), Status::Ok);
            assert_eq!(plant.set_real(&plant_in, &cmd), Status::Ok);
            assert_eq!(plant.do_step(t, h), Status::Ok);
            assert_eq!(plant.get_real(&plant_out, &mut po), Status::Ok);
            let q_ref = if t > 0.1 { 0.1 } else { 0.0 };
            // V moves every step, inside one sub-cell of the controller's grid ([74.92, 75] m/s):
            // entering a new one computes its corners (allocating, see the module docs).
            let v = 74.99 - 1e-5 * k as f64 / 600.0;
            assert_eq!(
                ctrl.set_real(&ctrl_in, &[q_ref, po[ip], po[iq], po[ir], v, 0.03]),
                Status::Ok
            );
            assert_eq!(ctrl.do_step(t, h), Status::Ok);
            assert_eq!(ctrl.get_real(&ctrl_out, &mut co), Status::Ok);
        };
    // Warm-up: the history buffer reaches its span (0.1 s), the controller's nodes are cached.
    for k in 0..300 {
        step(k, &mut plant, &mut ctrl);
    }
    let before = allocations();
    for k in 300..600 {
        step(k, &mut plant, &mut ctrl);
    }
    let n = allocations() - before;
    assert_eq!(n, 0, "{n} allocations in 300 closed-loop steps");
}

#[test]
fn the_master_allocates_nothing_per_step() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    use hssv::cosim::input::InputTable;
    use hssv::cosim::master::{Experiment, Master, Order};
    use hssv::cosim::{Fmu, InstanceOptions, LogLevel};
    let (p, c) = (fmu("HssvPlant"), fmu("HssvLpvController"));
    assert!(
        p.is_file() && c.is_file(),
        "run `cargo run --release -p fmu-build` first"
    );
    let opts = InstanceOptions {
        log_level: LogLevel::Error,
        ..Default::default()
    };
    let pf = Fmu::load(&p).unwrap();
    let cf = Fmu::load(&c).unwrap();
    let mut m = Master::new(vec![
        pf.instantiate("plant", &opts).unwrap(),
        cf.instantiate("controller", &opts).unwrap(),
    ])
    .unwrap();
    m.connect_by_name().unwrap();
    // External inputs as the reference maneuver has them: a q_ref step, interpolated and set
    // with the connected inputs at every step.
    let steps = InputTable::new(
        vec!["q_ref".into()],
        vec![0.0, 0.05, 0.05, 0.3, 0.3],
        vec![vec![0.0, 0.0, 0.1, 0.1, 0.0]],
    )
    .unwrap();
    m.set_inputs(steps).unwrap();
    // Not Order::Jacobi: its first step feeds the controller V = 0 (every link starts at 0), which
    // it answers with a logged warning, and a logged message allocates (the module docs).
    for order in [Order::GaussSeidel, Order::JacobiInit] {
        let mut run = |stop: f64| {
            m.reset().unwrap();
            let before = allocations();
            let r = m
                .run(&Experiment {
                    start_time: 0.0,
                    stop_time: stop,
                    step: 1e-3,
                    order,
                    tolerance: None,
                })
                .unwrap();
            assert!(r.discarded.is_none());
            let n = allocations() - before;
            drop(r);
            n
        };
        run(0.2); // warm-up
        let short = run(0.2);
        let long = run(0.4);
        assert_eq!(
            short, long,
            "{order:?}: the master allocated {short} times in 200 steps and {long} times in 400"
        );
    }
}
