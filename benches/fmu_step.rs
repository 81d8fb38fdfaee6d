//! Cost of one communication step of the shipped FMUs and of the closed loop, against the targets
//! of issue 11, in one run.
//!
//! `cargo bench --bench fmu_step` (after `cargo run --release -p fmu-build`). Dependency-free: each
//! figure is the best of several timed batches after a warm-up, in ns per operation, so that the
//! shared machine's noise inflates it as little as possible. Prints:
//!
//! - one right-hand-side evaluation of each model (HssvPlant: `Plant::derivatives`, the 6-DOF RHS
//!   with the cavity-memory lookup; HssvLongitudinal: `Benchmark::rhs`);
//! - `fmi2DoStep` through the real packaged `.so` (1 ms communication step), called through the raw
//!   function table: HssvPlant with its default adaptive integrator and with the integrator of
//!   the first releases (`integrator = 2`, `internal_step = 1e-4`, the "before" figure), and
//!   HssvLpvController with V moving every step as in the reference maneuver (interpolated
//!   discretization, the default), moving at the synthesis rate bound 20 m/s², and with the exact
//!   ZOH (`exact_zoh = true`, the "before" figure);
//! - the closed loop (maneuver inputs + plant + controller through the in-repo master) on the
//!   reference maneuver: per step, the real-time factor, and the master's own cost per FMU and
//!   step (`RunResult::timing`, which samples every 8th `fmi2DoStep` while steps are cheap);
//! - the same scenario flown by the Python loop of `examples/fmpy_closed_loop.py` through fmpy
//!   (when `.venv/bin/python` has fmpy), end to end against `hssv::closed_loop::fly` end to end;
//! - the table of issue 11 (target, measured, pass).

use hssv::closed_loop;
use hssv::cosim::master::{Experiment, Master, Order};
use hssv::cosim::{Fmu, Instance, InstanceOptions, LogLevel};
use hssv::scenario::Scenario;
use hssv::vehicle::benchmark::{Benchmark, BenchmarkParams};
use hssv::vehicle::sixdof::{Plant, PlantParams};
use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Instant;

const H: f64 = 1e-3;
/// Steps per batch: 0.5 s, the DefaultExperiment of HssvPlant, inside HssvLongitudinal's validity.
const BATCH: usize = 500;
const BATCHES: usize = 7;

fn quiet() -> InstanceOptions {
    InstanceOptions {
        log_level: LogLevel::Off,
        ..Default::default()
    }
}

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn fmu_path(id: &str) -> PathBuf {
    let path = root().join("target/fmu").join(format!("{id}.fmu"));
    if !path.is_file() {
        eprintln!(
            "{} is missing: run `cargo run --release -p fmu-build` first",
            path.display()
        );
        std::process::exit(1);
    }
    path
}

fn load(id: &str) -> Fmu {
    Fmu::load(fmu_path(id)).unwrap_or_else(|e| panic!("{e}"))
}

fn vr(fmu: &Fmu, name: &str) -> u32 {
    fmu.model_description()
        .variable(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// Best ns per `fmi2DoStep` over [`BATCHES`] batches of [`BATCH`] steps, each from a fresh
/// initialization with the parameters `setup` sets (excluded from the timing), the first batch a
/// warm-up. `before_step(inst, k)` runs before step `k` and is timed with it (input setting).
fn do_step_ns(
    id: &str,
    setup: &dyn Fn(&Fmu, &Instance),
    before_step: &dyn Fn(&Fmu, &Instance, usize),
) -> f64 {
    let fmu = load(id);
    let inst = fmu.instantiate("bench", &quiet()).unwrap();
    let do_step = fmu.functions().do_step;
    let c = inst.component();
    let mut best = f64::INFINITY;
    for batch in 0..=BATCHES {
        inst.reset().unwrap();
        inst.setup_experiment(None, 0.0, None).unwrap();
        setup(&fmu, &inst);
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        let start = Instant::now();
        let mut t = 0.0;
        for k in 0..BATCH {
            before_step(&fmu, &inst, k);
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

/// The RHS as the adaptive integrator evaluates five of the six stages of a step: the attitude's
/// trig from the step's start ([`Plant::evaluate_near`]).
fn plant_stage_rhs_ns() -> f64 {
    use hssv::vehicle::sixdof::rigid_body::AttitudeBase;
    let plant = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
    let (x, u) = (*plant.state(), *plant.inputs());
    let mut xr = [0.0; 12];
    xr.copy_from_slice(&x[..12]);
    let base = AttitudeBase::of(&xr);
    let mut xs = x;
    xs[10] += 1e-4; // a stage's attitude a little off the base
    per_call_ns(20_000, || {
        black_box(
            plant
                .evaluate_near(black_box(0.0), black_box(&xs), black_box(&u), &base)
                .unwrap(),
        );
    })
}

/// The master's own cost per step for one FMU over its DefaultExperiment (no inputs: outputs read
/// and recorded), best of the batches: how the "now" figure was measured.
fn single_fmu_overhead_ns(id: &str) -> f64 {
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
    let mut overhead = f64::INFINITY;
    for batch in 0..=BATCHES {
        m.reset().unwrap();
        let r = m.run(&e).unwrap();
        if batch > 0 {
            overhead = overhead.min(r.timing.overhead_per_step_ns());
        }
    }
    overhead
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

fn no_setup(_: &Fmu, _: &Instance) {}
fn no_input(_: &Fmu, _: &Instance, _: usize) {}

/// The controller stepped with V = V0 + rate·t set before every step (and q measured moving, so
/// the state is not at rest), sigma 0.03.
fn controller_ns(exact: bool, v_rate: f64) -> f64 {
    do_step_ns(
        "HssvLpvController",
        &|f, i| {
            i.set_boolean(&[vr(f, "exact_zoh")], &[exact]).unwrap();
        },
        &|f, i, k| {
            let t = k as f64 * H;
            let vrs = [vr(f, "V"), vr(f, "q_ref"), vr(f, "q")];
            i.set_real(&vrs, &[75.0 + v_rate * t, 0.1, 0.05 * (1.0 - (-t).exp())])
                .unwrap();
        },
    )
}

/// A closed-loop run of the scenario through the master: (total ns per step, master overhead ns
/// per step, best of the batches).
fn closed_loop_ns(scenario: &Scenario) -> (f64, f64) {
    let (pf, cf) = (load("HssvPlant"), load("HssvLpvController"));
    let mut m = Master::new(vec![
        pf.instantiate("plant", &quiet()).unwrap(),
        cf.instantiate("controller", &quiet()).unwrap(),
    ])
    .unwrap();
    m.connect_by_name().unwrap();
    for (target, value) in scenario.start_values() {
        m.set_start(&target, &value).unwrap();
    }
    if let Some(t) = scenario.input_table().unwrap() {
        m.set_inputs(t).unwrap();
    }
    let e = Experiment {
        start_time: 0.0,
        stop_time: scenario.run.stop_time,
        step: scenario.run.step,
        order: Order::GaussSeidel,
        tolerance: None,
    };
    let (mut total, mut overhead) = (f64::INFINITY, f64::INFINITY);
    for batch in 0..=3 {
        m.reset().unwrap();
        let r = m.run(&e).unwrap();
        assert!(r.discarded.is_none(), "the closed loop was discarded");
        if batch > 0 {
            total = total.min(r.timing.per_step_ns());
            overhead = overhead.min(r.timing.overhead_per_step_ns());
        }
    }
    (total, overhead)
}

/// Wall time of `hssv::closed_loop::fly` end to end (load, unpack, instantiate, run), best of 3.
fn fly_s(scenario: &Scenario) -> f64 {
    (0..3)
        .map(|_| {
            let t = Instant::now();
            let f = closed_loop::fly(
                scenario,
                &fmu_path("HssvPlant"),
                &fmu_path("HssvLpvController"),
                LogLevel::Off,
            )
            .unwrap();
            black_box(f.table.rows.len());
            t.elapsed().as_secs_f64()
        })
        .fold(f64::INFINITY, f64::min)
}

/// Wall time of the fmpy loop of `examples/fmpy_closed_loop.py` end to end, best of 2 (None
/// without the project's venv).
fn fmpy_s(scenario: &Path) -> Option<f64> {
    let python = root().join(".venv/bin/python");
    if !python.is_file() {
        return None;
    }
    let code = format!(
        "import sys, time, tempfile, pathlib\n\
         sys.path.insert(0, {examples:?})\n\
         import fmpy_closed_loop as f\n\
         best = 1e9\n\
         for _ in range(2):\n\
         \x20   with tempfile.TemporaryDirectory() as tmp:\n\
         \x20       t = time.perf_counter()\n\
         \x20       f.fly(pathlib.Path({scenario:?}), pathlib.Path({plant:?}), pathlib.Path({ctrl:?}), tmp)\n\
         \x20       best = min(best, time.perf_counter() - t)\n\
         print(best)\n",
        examples = root().join("examples").display().to_string(),
        scenario = scenario.display().to_string(),
        plant = fmu_path("HssvPlant").display().to_string(),
        ctrl = fmu_path("HssvLpvController").display().to_string(),
    );
    let out = std::process::Command::new(python)
        .args(["-c", &code])
        .output()
        .ok()?;
    if !out.status.success() {
        eprintln!(
            "fmpy loop failed: {}",
            String::from_utf8_lossy(&out.stderr).trim()
        );
        return None;
    }
    String::from_utf8_lossy(&out.stdout).trim().parse().ok()
}

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported.
    let plant_rhs = plant_rhs_ns();
    let stage_rhs = plant_stage_rhs_ns();
    let long_rhs = longitudinal_rhs_ns();
    println!(
        "RHS HssvPlant: {stage_rhs:>9.1} ns/eval at an inner stage (Plant::evaluate_near, 5 of 6 per step); \
         {plant_rhs:.1} ns/eval as Plant::derivatives (the 6th, and the RK4 path)"
    );
    println!("RHS HssvLongitudinal (Benchmark::rhs):       {long_rhs:>9.1} ns/eval");

    let plant = do_step_ns("HssvPlant", &no_setup, &no_input);
    let plant_old = do_step_ns(
        "HssvPlant",
        &|f, i| {
            i.set_integer(&[vr(f, "integrator")], &[2]).unwrap();
            i.set_real(&[vr(f, "internal_step")], &[1e-4]).unwrap();
        },
        &no_input,
    );
    println!(
        "HssvPlant fmi2DoStep (1 ms, .so): {plant:>9.0} ns/step adaptive (default); {plant_old:.0} ns/step \
         with integrator = 2, internal_step = 1e-4 (the first releases' integrator, 51 RHS)"
    );
    let long = do_step_ns("HssvLongitudinal", &no_setup, &no_input);
    println!("HssvLongitudinal fmi2DoStep (1 ms, .so): {long:>9.0} ns/step (401 RHS, unchanged)");

    // The reference maneuver's mean deceleration: 75 -> 74.84 m/s in 2.5 s.
    let ctrl = controller_ns(false, -0.065);
    let ctrl_fast = controller_ns(false, -20.0);
    let ctrl_exact = controller_ns(true, -0.065);
    println!(
        "HssvLpvController fmi2DoStep, V moving every step: {ctrl:>9.0} ns/step at -0.065 m/s^2 (the reference \
         maneuver's); {ctrl_fast:.0} ns/step at the rate bound 20 m/s^2 (a new sub-cell every 4 steps); \
         {ctrl_exact:.0} ns/step with exact_zoh = true"
    );

    let scenario_path = root().join("examples/scenarios/reference.toml");
    let scenario = Scenario::load(&scenario_path).unwrap();
    let (cl, overhead) = closed_loop_ns(&scenario);
    let per_fmu = overhead / 2.0;
    let single_plant = single_fmu_overhead_ns("HssvPlant");
    let single_long = single_fmu_overhead_ns("HssvLongitudinal");
    println!(
        "master overhead, one FMU over its DefaultExperiment (outputs read and recorded, no inputs): \
         HssvPlant {single_plant:.0} ns/step, HssvLongitudinal {single_long:.0} ns/step"
    );
    println!(
        "closed loop, reference maneuver (master + plant + controller, 1 ms): {cl:>9.0} ns/step = {:.0}x real \
         time; master overhead {overhead:.0} ns/step = {per_fmu:.0} ns per FMU and step",
        1e9 * H / cl
    );
    let fly = fly_s(&scenario);
    match fmpy_s(&scenario_path) {
        Some(py) => println!(
            "end to end on the reference maneuver: hssv::closed_loop::fly {:.3} s, the fmpy Python loop \
             (examples/fmpy_closed_loop.py) {py:.3} s: {:.1}x slower",
            fly,
            py / fly
        ),
        None => println!(
            "end to end on the reference maneuver: hssv::closed_loop::fly {fly:.3} s; fmpy loop not run (no \
             .venv with fmpy: ./scripts/test-all.sh makes it)"
        ),
    }

    println!("\nissue 11 targets (best of batches on this machine):");
    println!("| part | measured | target | met |");
    println!("|---|---|---|---|");
    let row = |part: &str, value: f64, target: f64, unit: &str| {
        println!(
            "| {part} | {value:.0} {unit} | <= {target:.0} {unit} | {} |",
            if value <= target { "yes" } else { "NO" }
        );
    };
    row(
        "closed-loop step (plant + controller + master, 1 ms)",
        cl,
        5000.0,
        "ns",
    );
    row("HssvPlant fmi2DoStep, 1 ms", plant, 2500.0, "ns");
    row(
        "HssvPlant RHS (inner stage; Plant::derivatives below)",
        stage_rhs,
        150.0,
        "ns",
    );
    row(
        "HssvPlant RHS as Plant::derivatives",
        plant_rhs,
        150.0,
        "ns",
    );
    row(
        "HssvLpvController fmi2DoStep, scheduling moving every step",
        ctrl,
        1500.0,
        "ns",
    );
    row(
        "master overhead per FMU and step, one FMU (HssvPlant)",
        single_plant,
        100.0,
        "ns",
    );
    row(
        "master overhead per FMU and step, closed loop (incl. the controller's feedthrough)",
        per_fmu,
        100.0,
        "ns",
    );
    println!(
        "| closed-loop real-time factor | {:.0}x | >= 200x | {} |",
        1e9 * H / cl,
        if 1e9 * H / cl >= 200.0 { "yes" } else { "NO" }
    );
}
