//! Time-varying simulation checks (docs/synthesis.md 3.3, 7.4 iii-e): the Wu example designed with
//! back-off 1.2, simulated along rho(t) = pi sin(5 t / pi) and along a triangle at the rate
//! bound 5 over [-pi, pi]; and the cost of a 26-state, 11-input stiff loop.
//!
//! The spec's run used h = 2e-4 s; here the 30 s runs use h = 1e-3 s (FOH, exact for the frozen
//! step) to keep the test short, and a 10 s run at both steps shows the ratio unchanged (0.5332
//! at both, relative difference below 1e-4; asserted below 1 %).

use hssv_synth::analysis::{Controller, GenPlant};
use hssv_synth::lpvsyn::{Options, synthesize};
use hssv_synth::tvsim::{
    Bounds, Multisine, SimOptions, SplitMix64, Status, Trajectory, TvSim, simulate_lpv,
    try_simulate_lpv,
};
use hssv_synth::wu96;
use nalgebra::DMatrix;
use std::f64::consts::PI;

fn summary(what: &str, s: &TvSim) -> String {
    format!(
        "{what}: ratio {:.4} (||e|| {:.4}, ||d|| {:.4}), max |x| {:.3}, final |x| {:.3}, \
         max |rho_dot|/bound {:.4}, {} steps, {:.2} s ({:.1} us/step), {:?}",
        s.ratio,
        s.e_l2,
        s.d_l2,
        s.max_state_norm,
        s.final_state_norm,
        s.max_rate_ratio[0],
        s.steps,
        s.wall_time,
        s.us_per_step,
        s.status
    )
}

#[test]
fn wu96_time_varying_backoff_1_2() {
    hssv_synth::lmi::single_thread_blas();
    let grid = wu96::grid(7);
    let mut opt = Options::new(wu96::basis(), wu96::basis(), &[5.0]);
    opt.backoff = Some(1.2);
    let syn = synthesize(&grid, &opt).unwrap();
    let gamma = syn.gamma;
    eprintln!("gamma* = {:.5}, gamma = {gamma:.5}", syn.gamma_star);
    let bounds = Bounds::new(&[-PI], &[PI], &[5.0]);
    // d = (d_f, d_r1, d_r2, d_n1, d_n2), unit RMS each, 8 tones per channel over 0.1-50 rad/s.
    let d = Multisine::new(&[1.0; 5], 8, (0.1, 50.0), 1996);
    let run = |traj: &Trajectory, h: f64, duration: f64, tail: f64| {
        let mut o = SimOptions::new(h, duration);
        o.tail = tail;
        try_simulate_lpv(
            &o,
            traj,
            &bounds,
            |r| Ok(wu96::plant(r[0])),
            |r, rd| syn.controller(r, &wu96::plant(r[0])).map(|k| k.at(rd)),
            |t| d.eval(t),
        )
    };
    let sine = Trajectory::sine(0.0, PI, 5.0 / PI);
    let tri = Trajectory::box_triangles(&bounds);
    // The spec's case, 30 s, then 15 s unforced: the state must decay.
    let coarse = run(&sine, 1e-3, 30.0, 15.0);
    eprintln!("{}", summary("sine, h = 1e-3, 15 s tail", &coarse));
    eprintln!(
        "  forced part: ratio {:.4}; |x| {:.3} when d stops, {:.3e} after the tail",
        coarse.ratio_forced, coarse.forced_end_state_norm, coarse.final_state_norm
    );
    // The slowest frozen pole is the reference weight's -0.2 (uncontrollable): e^-3 = 0.05 over
    // the tail; the measured decay is a little slower (8.7x, about 0.145 1/s), the other modes
    // being driven by those states.
    assert!(coarse.final_state_norm < 0.25 * coarse.forced_end_state_norm);
    // The spec's step on a third of the run: the coarser step changes the ratio little.
    let fine10 = run(&sine, 2e-4, 10.0, 0.0);
    let coarse10 = run(&sine, 1e-3, 10.0, 0.0);
    eprintln!("{}", summary("sine 10 s, h = 2e-4", &fine10));
    eprintln!("{}", summary("sine 10 s, h = 1e-3", &coarse10));
    let tr = run(&tri, 1e-3, 30.0, 0.0);
    eprintln!("{}", summary("triangle, h = 1e-3", &tr));
    // A harder disturbance: references only (the noise channels dilute ||d|| without adding
    // much ||e||), which brings the ratio closer to gamma.
    let dr = Multisine::new(&[0.0, 1.0, 1.0, 0.0, 0.0], 8, (0.1, 50.0), 1);
    let refs = try_simulate_lpv(
        &SimOptions::new(1e-3, 30.0),
        &sine,
        &bounds,
        |r| Ok(wu96::plant(r[0])),
        |r, rd| syn.controller(r, &wu96::plant(r[0])).map(|k| k.at(rd)),
        |t| dr.eval(t),
    );
    eprintln!("{}", summary("sine, references only, h = 1e-3", &refs));
    for s in [&coarse, &fine10, &coarse10, &tr, &refs] {
        assert_eq!(s.status, Status::Completed);
        assert!(s.inside_box);
        assert!(s.max_rate_ratio[0] <= 1.0 + 1e-12 && s.max_rate_ratio[0] > 0.999);
        assert!(s.ratio <= gamma, "ratio {} > gamma {gamma}", s.ratio);
        assert!(s.consistent_with(gamma));
        // Bounded (its size, ~1e3, depends on the state coordinates; the decay after the
        // forcing is checked on the first run).
        assert!(s.max_state_norm < 1e5);
        assert!(s.ratio_forced <= s.ratio);
        assert!(s.series.t.len() <= 2000 && s.series.t.len() > 100);
    }
    assert!((fine10.ratio / coarse10.ratio - 1.0).abs() < 0.01);
    // The triangle is at the bound all the time: |rho_dot| = 5 except at the turnarounds.
    assert!((tr.max_rate_ratio[0] - 1.0).abs() < 1e-12);
}

/// A stiff 26-state, 11-input loop: 14-state plant (nd 11, nu 3, ne 6, ny 3) depending on two
/// parameters, 12-state controller with `||AK|| ~ 3e4` and a rho-dot term.
#[test]
fn stiff_26_state_loop_cost() {
    let (n, nd, nu, ne, ny, nk) = (14, 11, 3, 6, 3, 12);
    let mut rng = SplitMix64(26);
    let mut rnd =
        |r: usize, c: usize, s: f64| DMatrix::from_fn(r, c, |_, _| s * (2.0 * rng.uniform() - 1.0));
    let a0 = rnd(n, n, 0.3) - DMatrix::<f64>::identity(n, n) * 3.0;
    let a1 = rnd(n, n, 0.2);
    let a2 = rnd(n, n, 0.2);
    let (b1, b2) = (rnd(n, nd, 1.0), rnd(n, nu, 1.0));
    let (c1, c2) = (rnd(ne, n, 1.0), rnd(ny, n, 1.0));
    let (d11, d12, d21) = (rnd(ne, nd, 0.1), rnd(ne, nu, 1.0), rnd(ny, nd, 1.0));
    let mut ak0 = rnd(nk, nk, 300.0);
    for i in 0..nk {
        ak0[(i, i)] = -3e4 * (1.0 + i as f64 / nk as f64);
    }
    let akr = rnd(nk, nk, 100.0);
    let (bk, ck, dk) = (rnd(nk, ny, 3e3), rnd(nu, nk, 0.3), rnd(nu, ny, 0.1));
    let plant = |r: &[f64]| {
        GenPlant::from_parts(
            &a0 + &a1 * r[0] + &a2 * r[1],
            &b1,
            &b2,
            &c1,
            &c2,
            &d11,
            &d12,
            &d21,
            &DMatrix::zeros(ny, nu),
        )
    };
    let ctrl = |r: &[f64], rd: &[f64]| Controller {
        ak: &ak0 * (1.0 + 0.2 * r[0]) + &akr * rd[1],
        bk: bk.clone(),
        ck: ck.clone(),
        dk: dk.clone(),
    };
    let bounds = Bounds::new(&[-1.0, -1.0], &[1.0, 1.0], &[2.0, 3.0]);
    let traj = Trajectory::box_triangles(&bounds);
    let d =
        Multisine::new(&[1.0; 11], 6, (0.1, 100.0), 11).with_doublets(2, 0.5, 1.0, (0.0, 30.0), 12);
    let s = simulate_lpv(
        &SimOptions::new(1.5e-3, 30.0),
        &traj,
        &bounds,
        plant,
        ctrl,
        |t| d.eval(t),
    );
    eprintln!(
        "26 states, 11 inputs, FOH: {} steps in {:.2} s ({:.1} us/step); ratio {:.4}, max |x| {:.3}, max rate ratios {:?}",
        s.steps, s.wall_time, s.us_per_step, s.ratio, s.max_state_norm, s.max_rate_ratio
    );
    assert_eq!(s.status, Status::Completed);
    assert_eq!(s.n_states, 26);
    assert_eq!(s.steps, 20000);
    assert!(s.max_state_norm.is_finite() && s.max_state_norm < 1e3);
}
