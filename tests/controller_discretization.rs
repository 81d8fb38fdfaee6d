//! The controller runtime's discretization cache with 13 states (docs/synthesis.md 4.1) on a 9 x 3
//! grid: with the scheduling changing every step (a speed sweep) each step computes one matrix
//! exponential, and with the scheduling held the discretization is computed once and reused. The
//! timing of the same two runs is `benches/controller_step.rs`.

mod common;

use common::controller as support;
use hssv::lpv::runtime::{Inputs, LpvController, MAX_PARAMS};

#[test]
fn a_sweep_discretizes_every_step_and_a_held_point_once() {
    let vb: Vec<f64> = (0..9).map(|i| 60.0 + 4.0 * i as f64).collect();
    let d = support::data_on(&vb, &[0.02, 0.03, 0.04], 13, true);
    let mut c = LpvController::new(d).unwrap();
    let n = 2000;
    let mut inp = Inputs {
        y: [0.0, 0.05, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0],
        rho: [60.0, 0.03, 0.0, 0.0],
        rho_dot: [0.0; MAX_PARAMS],
    };
    for k in 0..n {
        inp.rho[0] = 60.0 + 30.0 * k as f64 / n as f64;
        c.step(&inp, 1e-3, &mut |_| {}).unwrap();
        c.command(&inp);
    }
    assert_eq!(c.discretizations(), n as u64);
    inp.rho[0] = 75.0;
    for _ in 0..n {
        c.step(&inp, 1e-3, &mut |_| {}).unwrap();
        c.command(&inp);
    }
    assert_eq!(c.discretizations(), n as u64 + 1);
}
