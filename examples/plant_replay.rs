//! Replays the plant's part of the reference maneuver in-process (for `perf record` and
//! callgrind, with symbols): flies the closed loop once through the FMUs (the recorded commands are
//! kept in `$TMPDIR/hssv_plant_replay_reference.csv`; delete it after changing the FMUs), then
//! steps `Plant::step_adaptive` with them `reps` times and prints the best ns per step.
//! `cargo run --release --example plant_replay [reps]`; `... plant_replay rhs [n]` times `n` calls
//! of `Plant::derivatives` at the trim, as the bench does; `... plant_replay stage [n]` times `n`
//! calls of `Plant::evaluate_near` as the bench's inner stage.

use hssv::closed_loop;
use hssv::cosim::LogLevel;
use hssv::scenario::Scenario;
use hssv::vehicle::sixdof::plant::Adaptive;
use hssv::vehicle::sixdof::{Plant, PlantInputs, PlantParams};
use std::path::Path;
use std::time::Instant;

/// Times `n` calls (the command line's second argument, default 5 000 000) of `f` and prints
/// `name` with the mean ns per call.
fn time_calls<T>(name: &str, mut f: impl FnMut() -> T) {
    let n: u32 = std::env::args()
        .nth(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5_000_000);
    let start = Instant::now();
    for _ in 0..n {
        std::hint::black_box(f());
    }
    println!(
        "{name} {:.1} ns",
        start.elapsed().as_nanos() as f64 / n as f64
    );
}

fn main() {
    let mode = std::env::args().nth(1);
    if matches!(mode.as_deref(), Some("rhs" | "stage")) {
        use hssv::vehicle::sixdof::rigid_body::AttitudeBase;
        use std::hint::black_box;
        let plant = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
        let (x, u) = (*plant.state(), *plant.inputs());
        if mode.as_deref() == Some("rhs") {
            time_calls("rhs", || {
                plant
                    .derivatives(black_box(0.0), black_box(&x), black_box(&u))
                    .unwrap()
            });
        } else {
            let mut xr = [0.0; 12];
            xr.copy_from_slice(&x[..12]);
            let base = AttitudeBase::of(&xr);
            let mut xs = x;
            xs[10] += 1e-4; // as the bench: a stage's attitude a little off the base
            time_calls("stage", || {
                plant
                    .evaluate_near(black_box(0.0), black_box(&xs), black_box(&u), &base)
                    .unwrap()
            });
        }
        return;
    }
    let reps: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(20);
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let scenario = Scenario::load(&root.join("examples/scenarios/reference.toml")).unwrap();
    // The closed loop's recorded commands, flown once and kept in the temporary directory.
    let cache = std::env::temp_dir().join("hssv_plant_replay_reference.csv");
    let table = match hssv::results::Table::read_csv(&cache) {
        Ok(t) => t,
        Err(_) => {
            let f = closed_loop::fly(
                &scenario,
                &root.join("target/fmu/HssvPlant.fmu"),
                &root.join("target/fmu/HssvLpvController.fmu"),
                LogLevel::Off,
            )
            .unwrap();
            f.table.write_csv(&cache).unwrap();
            f.table
        }
    };
    let t = &table;
    let col = |n: &str| {
        t.names
            .iter()
            .position(|c| c == n)
            .unwrap_or_else(|| panic!("{n}"))
    };
    let names = [
        "controller.delta_c_pitch",
        "controller.delta_c_yaw",
        "controller.delta_f1",
        "controller.delta_f2",
        "controller.delta_f3",
        "controller.delta_f4",
    ];
    let cols: Vec<usize> = names.iter().map(|n| col(n)).collect();
    let base = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
    let u0 = *base.inputs();
    let settings = Adaptive {
        max_step: 1e-3,
        tolerance: 1e-9,
        history_step: 2.5e-4,
    };
    let mut best = f64::INFINITY;
    for _ in 0..reps {
        let mut p = base.clone();
        let start = Instant::now();
        let mut n = 0;
        for w in t.rows.windows(2) {
            let (t0, t1) = (w[0][0], w[1][0]);
            let r = &w[0];
            let u = PlantInputs {
                delta_c_pitch: r[cols[0]],
                delta_c_yaw: r[cols[1]],
                delta_f: [r[cols[2]], r[cols[3]], r[cols[4]], r[cols[5]]],
                ..u0
            };
            p.step_adaptive(t0, t1 - t0, &u, &settings).unwrap();
            std::hint::black_box(p.outputs().unwrap());
            n += 1;
        }
        best = best.min(start.elapsed().as_nanos() as f64 / n as f64);
    }
    println!(
        "plant step_adaptive + outputs, reference maneuver replay: {best:.0} ns/step (best of {reps})"
    );
}
