//! Cost of one communication step of the shipped FMUs, and what it is made of.
//!
//! `cargo bench --bench fmu_step` (after `cargo run --release -p fmu-build`). Dependency-free: each
//! figure is the best of several timed batches after a warm-up, in ns per operation, so that the
//! shared machine's noise inflates it as little as possible. Prints:
//!
//! - `fmi2DoStep` through the real packaged `.so` (1 ms communication step, default internal
//!   step), called through the raw function table;
//! - one right-hand-side evaluation of each model (HssvPlant: `Plant::derivatives`, the 6-DOF RHS
//!   with the cavity-memory lookup; HssvLongitudinal: `Benchmark::rhs`, without the delayed-state
//!   lookup, which its FMU does once per evaluation on top);
//! - the floor: RHS cost × RHS evaluations per `fmi2DoStep`;
//! - the master's per-step overhead as `RunResult::timing` reports it (single FMU, DefaultExperiment),
//!   and, as a cross-check, the master's total per step minus the bare `fmi2DoStep` cost. The
//!   timing's estimate samples every 8th `fmi2DoStep`; with steps of tens of µs that vary by tens of
//!   percent on a shared machine, the difference of two large numbers it forms is noise-dominated
//!   (it can clamp at 0): read both lines.

use hssv::cosim::master::{Experiment, Master, Order};
use hssv::cosim::{Fmu, Instance, InstanceOptions, LogLevel};
use hssv::vehicle::benchmark::{Benchmark, BenchmarkParams};
use hssv::vehicle::sixdof::{Plant, PlantParams};
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

const H: f64 = 1e-3;
/// Steps per batch: 0.5 s, the DefaultExperiment of HssvPlant, inside HssvLongitudinal's validity.
const BATCH: usize = 500;
const BATCHES: usize = 7;

/// RHS evaluations per 1 ms `fmi2DoStep`, counted from the code:
/// HssvPlant, internal step 1e-4 s: 10 RK4 steps × (4 stages + 1 evaluation at the new point for
/// the history sample) + 1 for the outputs = 51.
const PLANT_RHS_PER_STEP: f64 = 51.0;
/// HssvLongitudinal, internal step 1e-5 s: 100 RK4 steps × (3 stages, the first one reused, + 1 at
/// the new point) + 1 at the step's start (inputs may have changed) = 401.
const LONGITUDINAL_RHS_PER_STEP: f64 = 401.0;

fn quiet() -> InstanceOptions {
    InstanceOptions {
        log_level: LogLevel::Off,
        ..Default::default()
    }
}

fn load(id: &str) -> Fmu {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("target/fmu")
        .join(format!("{id}.fmu"));
    if !path.is_file() {
        eprintln!(
            "{} is missing: run `cargo run --release -p fmu-build` first",
            path.display()
        );
        std::process::exit(1);
    }
    Fmu::load(&path).unwrap_or_else(|e| panic!("{e}"))
}

fn init(inst: &Instance) {
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
}

/// Best ns per `fmi2DoStep` over [`BATCHES`] batches of [`BATCH`] steps, each from a fresh
/// initialization (excluded from the timing), the first batch a warm-up.
fn do_step_ns(id: &str) -> f64 {
    let fmu = load(id);
    let inst = fmu.instantiate("bench", &quiet()).unwrap();
    let do_step = fmu.functions().do_step;
    let c = inst.component();
    let mut best = f64::INFINITY;
    for batch in 0..=BATCHES {
        inst.reset().unwrap();
        init(&inst);
        let start = Instant::now();
        let mut t = 0.0;
        for _ in 0..BATCH {
            // SAFETY: `c` is the live, initialized instance of `fmu`, which keeps the library
            // loaded; plain value arguments.
            let s = unsafe { do_step(c, t, H, 1) };
            assert_eq!(s, 0, "{id}: fmi2DoStep at t = {t} returned {s}");
            t += H;
        }
        let ns = start.elapsed().as_nanos() as f64 / BATCH as f64;
        if batch > 0 {
            best = best.min(ns);
        }
    }
    best
}

/// Best ns per call of `f` over batches of `n` calls, after one warm-up batch.
fn per_call_ns(n: usize, mut f: impl FnMut()) -> f64 {
    let mut best = f64::INFINITY;
    for batch in 0..=BATCHES {
        let start = Instant::now();
        for _ in 0..n {
            f();
        }
        let ns = start.elapsed().as_nanos() as f64 / n as f64;
        if batch > 0 {
            best = best.min(ns);
        }
    }
    best
}

fn plant_rhs_ns() -> f64 {
    let plant = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
    let (x, u) = (*plant.state(), *plant.inputs());
    per_call_ns(20_000, || {
        black_box(
            plant
                .derivatives(black_box(0.0), black_box(&x), black_box(&u))
                .unwrap(),
        );
    })
}

fn longitudinal_rhs_ns() -> f64 {
    let model = Benchmark::new(BenchmarkParams::default()).unwrap();
    let u = model.trim().unwrap();
    let x = [0.0, 0.0, 0.1, 0.0];
    let delayed = [0.0, 0.0, 0.1];
    per_call_ns(200_000, || {
        black_box(model.rhs(black_box(&x), black_box(&u), black_box(&delayed)));
    })
}

/// The master's own cost per step (best of the batches) and its total per step, for one FMU over
/// its DefaultExperiment (HssvLongitudinal: 0.6 s, HssvPlant: 0.5 s, 1 ms steps).
fn master_ns(id: &str) -> (f64, f64) {
    let fmu = load(id);
    let de = fmu.model_description().default_experiment;
    let e = Experiment {
        start_time: de.start_time.unwrap_or(0.0),
        stop_time: de.stop_time.unwrap_or(0.5),
        step: de.step_size.unwrap_or(H),
        order: Order::GaussSeidel,
        tolerance: None,
    };
    let mut m = Master::new(vec![fmu.instantiate("bench", &quiet()).unwrap()]).unwrap();
    let (mut overhead, mut total) = (f64::INFINITY, f64::INFINITY);
    for batch in 0..=BATCHES {
        m.reset().unwrap();
        let r = m.run(&e).unwrap();
        if batch > 0 {
            overhead = overhead.min(r.timing.overhead_per_step_ns());
            total = total.min(r.timing.per_step_ns());
        }
    }
    (overhead, total)
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported (everything is cheap).
    let plant_rhs = plant_rhs_ns();
    let long_rhs = longitudinal_rhs_ns();
    println!("RHS HssvPlant (Plant::derivatives):        {plant_rhs:>10.1} ns/eval");
    println!("RHS HssvLongitudinal (Benchmark::rhs):     {long_rhs:>10.1} ns/eval");
    for (id, rhs, per_step) in [
        ("HssvPlant", plant_rhs, PLANT_RHS_PER_STEP),
        ("HssvLongitudinal", long_rhs, LONGITUDINAL_RHS_PER_STEP),
    ] {
        let step = do_step_ns(id);
        let floor = rhs * per_step;
        println!(
            "{id:<17} fmi2DoStep (1 ms, .so): {step:>10.0} ns/step; floor {per_step} RHS x {rhs:.1} ns = \
             {floor:.0} ns ({:.0} % of the step)",
            100.0 * floor / step
        );
        let (overhead, total) = master_ns(id);
        println!(
            "{id:<17} master: {total:>10.0} ns/step in total; RunResult.timing's overhead estimate \
             {overhead:.0} ns/step; total minus the bare fmi2DoStep above: {:.0} ns/step",
            total - step
        );
    }
}
