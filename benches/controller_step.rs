//! Cost of one step of the LPV controller runtime (`LpvController::step` and `command`, no FMI
//! shell) with 13 states (docs/synthesis.md 4.1) on a 9 x 3 grid of the stiff test controllers of
//! `tests/common/controller.rs`: with the scheduling changing every step (a speed sweep, one matrix
//! exponential per step) and held (the cached discretization).
//!
//! `cargo bench --bench controller_step` (no packaged FMU needed). Dependency-free like
//! `fmu_step`: each figure is the best of several timed batches after a warm-up, each batch a fresh
//! controller, so that the shared machine's noise inflates it as little as possible. The
//! discretization counts these two runs rely on are asserted by
//! `tests/controller_discretization.rs`.

#[path = "../tests/common/controller.rs"]
mod support;

use hssv::lpv::runtime::{Inputs, LpvController, MAX_PARAMS};
use std::hint::black_box;
use std::time::Instant;

/// Steps per timed run.
const N: usize = 2000;
/// Timed batches after the warm-up.
const BATCHES: usize = 7;
/// Communication step (s).
const H: f64 = 1e-3;

fn main() {
    // `cargo bench` passes `--bench`; a filter argument is not supported.
    let vb: Vec<f64> = (0..9).map(|i| 60.0 + 4.0 * i as f64).collect();
    let data = support::data_on(&vb, &[0.02, 0.03, 0.04], 13, true);
    let (mut sweep, mut held) = (f64::INFINITY, f64::INFINITY);
    for batch in 0..=BATCHES {
        let mut c = LpvController::new(data.clone()).unwrap();
        let mut inp = Inputs {
            y: [0.0, 0.05, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0],
            rho: [60.0, 0.03, 0.0, 0.0],
            rho_dot: [0.0; MAX_PARAMS],
        };
        let t0 = Instant::now();
        for k in 0..N {
            inp.rho[0] = 60.0 + 30.0 * k as f64 / N as f64;
            c.step(&inp, H, &mut |_| {}).unwrap();
            black_box(c.command(&inp).u[2]);
        }
        let s = t0.elapsed().as_secs_f64() / N as f64;
        inp.rho[0] = 75.0;
        let t1 = Instant::now();
        for _ in 0..N {
            c.step(&inp, H, &mut |_| {}).unwrap();
            black_box(c.command(&inp).u[2]);
        }
        let h = t1.elapsed().as_secs_f64() / N as f64;
        if batch > 0 {
            sweep = sweep.min(s);
            held = held.min(h);
        }
    }
    println!(
        "controller doStep (13 states, 9x3 grid): {:.1} us with a scheduling change every step, \
         {:.2} us with the discretization cached",
        sweep * 1e6,
        held * 1e6
    );
}
