//! A quick timing of one controller doStep with 13 states (docs/synthesis.md 4.1) on a 9 x 3 grid,
//! with the scheduling changing every step (a speed sweep: one matrix exponential per step) and
//! held (cached discretization). Prints the figures; the only assertion is a generous ceiling so a
//! gross regression (e.g. a discretization per output evaluation) fails.

mod common;

use common::controller as support;
use hssv::lpv::runtime::{Inputs, LpvController, MAX_PARAMS};
use std::time::Instant;

#[test]
fn controller_step_timing() {
    let vb: Vec<f64> = (0..9).map(|i| 60.0 + 4.0 * i as f64).collect();
    let d = support::data_on(&vb, &[0.02, 0.03, 0.04], 13, true);
    let mut c = LpvController::new(d).unwrap();
    let n = 2000;
    let mut inp = Inputs {
        y: [0.0, 0.05, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0],
        rho: [60.0, 0.03, 0.0, 0.0],
        rho_dot: [0.0; MAX_PARAMS],
    };
    let mut sink = 0.0;
    let t0 = Instant::now();
    for k in 0..n {
        inp.rho[0] = 60.0 + 30.0 * k as f64 / n as f64;
        c.step(&inp, 1e-3, &mut |_| {}).unwrap();
        sink += c.command(&inp).u[2];
    }
    let sweep = t0.elapsed().as_secs_f64() / n as f64;
    assert_eq!(c.discretizations(), n as u64);
    inp.rho[0] = 75.0;
    let t1 = Instant::now();
    for _ in 0..n {
        c.step(&inp, 1e-3, &mut |_| {}).unwrap();
        sink += c.command(&inp).u[2];
    }
    let held = t1.elapsed().as_secs_f64() / n as f64;
    assert_eq!(c.discretizations(), n as u64 + 1);
    println!(
        "controller doStep (13 states, 9x3 grid): {:.1} us with a scheduling change every step, \
         {:.2} us with the discretization cached (checksum {sink:.3e})",
        sweep * 1e6,
        held * 1e6
    );
    assert!(sweep < 5e-3, "one step took {sweep} s");
}
