//! Quick engine and synthesis tests (the slow regression is in `tests/`).

use crate::analysis::{Controller, GenPlant, Ss, closed_loop, hinf_norm, lyapunov};
use crate::lmi::{Lmi, Problem, Sense};
use crate::lpvsyn::{Basis, GridPlant, Options, balance, synthesize};
use nalgebra::DMatrix;

fn stable4() -> DMatrix<f64> {
    DMatrix::from_row_slice(
        4,
        4,
        &[
            -1.0, 2.0, 0.0, 0.3, -2.0, -0.5, 1.0, 0.0, 0.0, 0.0, -3.0, 4.0, 0.1, 0.0, -4.0, -0.2,
        ],
    )
}

#[test]
fn lyapunov_lmi_matches_direct_solve() {
    crate::lmi::single_thread_blas();
    // min trace P  s.t.  A'P + PA + I <= 0: the optimum is the Lyapunov solution.
    let a = stable4();
    let n = 4;
    let mut p = Problem::new();
    let x = p.sym(n);
    let mut l = Lmi::new("lyap", &[n], Sense::Neg, 0.0);
    let id = DMatrix::<f64>::identity(n, n);
    l.add_sym(0, 0, &a.transpose(), x, &id, 1.0, true);
    l.add_const(0, 0, &id, false);
    p.push(l);
    p.objective = (0..n).map(|i| (x.index(i, i), 1.0)).collect();
    let sol = p.solve(false).unwrap();
    let pm = x.value(&sol.x);
    let direct = lyapunov(&a, &id).unwrap();
    let err = (&pm - &direct).abs().max() / direct.abs().max();
    assert!(
        err < 1e-6,
        "relative error {err:e}, status {:?}",
        sol.status
    );
    // The constraint is active at the optimum: the check reports ~0 (not a strict certificate).
    let chk = p.check(&sol.x);
    assert!(chk.worst_normalized.abs() < 1e-6, "{chk:?}");
}

#[test]
fn bounded_real_lemma_matches_hamiltonian_norm() {
    crate::lmi::single_thread_blas();
    let a = stable4();
    let b = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.0, 1.0, 0.5, -0.3, 0.0, 2.0]);
    let c = DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, -1.0]);
    let d = DMatrix::from_row_slice(2, 2, &[0.1, 0.0, 0.2, -0.3]);
    // min g2  s.t. [A'P + PA, PB, C'; B'P, -g2 I, D'; C, D, -I] <= 0, P >= 0.
    let mut p = Problem::new();
    let x = p.sym(4);
    let g2 = p.scalar();
    let id = |k| DMatrix::<f64>::identity(k, k);
    let mut l = Lmi::new("brl", &[4, 2, 2], Sense::Neg, 0.0);
    l.add_sym(0, 0, &id(4), x, &a, 1.0, true);
    l.add_sym(1, 0, &b.transpose(), x, &id(4), 1.0, false);
    l.add_const(2, 0, &c, false);
    l.add_scalar(1, 1, g2, &(-id(2)), false);
    l.add_const(2, 1, &d, false);
    l.add_const(2, 2, &(-id(2)), false);
    p.push(l);
    let mut pos = Lmi::new("P>0", &[4], Sense::Pos, 0.0);
    pos.add_sym(0, 0, &id(4), x, &id(4), 1.0, false);
    p.push(pos);
    p.objective = vec![(g2, 1.0)];
    let sol = p.solve(false).unwrap();
    let gamma = sol.x[g2].sqrt();
    let h = hinf_norm(&Ss { a, b, c, d }, 1e-10);
    let rel = (gamma - h.value).abs() / h.value;
    assert!(
        rel < 1e-6,
        "LMI {gamma} vs Hamiltonian {} ({rel:e})",
        h.value
    );
}

/// A small unstable plant with chosen channel counts (for the reconstruction edge cases).
fn small_plant(nd: usize, nu: usize, ne: usize, ny: usize) -> GenPlant {
    let n = 3;
    let a = DMatrix::from_row_slice(3, 3, &[0.5, 1.0, 0.0, -1.0, -0.3, 0.5, 0.2, 0.0, -2.0]);
    let f = |r: usize, c: usize, s: f64| {
        DMatrix::from_fn(r, c, |i, j| ((1 + i * 7 + j * 3) as f64 * s).sin())
    };
    let b1 = f(n, nd, 0.7);
    let b2 = f(n, nu, 1.3) + DMatrix::from_fn(n, nu, |i, j| if i == j { 1.0 } else { 0.0 });
    let c1 = f(ne, n, 0.4);
    let c2 = f(ny, n, 0.9) + DMatrix::from_fn(ny, n, |i, j| if i == j { 1.0 } else { 0.0 });
    let d11 = f(ne, nd, 0.2) * 0.1;
    // Full column / row rank feedthroughs (the last nu rows / last ny columns dominant).
    let d12 = DMatrix::from_fn(ne, nu, |i, j| {
        if i == ne - nu + j {
            1.0
        } else {
            0.1 * ((i + j) as f64).cos()
        }
    });
    let d21 = DMatrix::from_fn(ny, nd, |i, j| {
        if j == nd - ny + i {
            0.5
        } else {
            0.05 * ((i * j) as f64).sin()
        }
    });
    GenPlant::from_parts(
        a,
        &b1,
        &b2,
        &c1,
        &c2,
        &d11,
        &d12,
        &d21,
        &DMatrix::zeros(ny, nu),
    )
}

fn lti_check(p: GenPlant) {
    crate::lmi::single_thread_blas();
    let grid = GridPlant {
        points: vec![vec![0.0]],
        plants: vec![p.clone()],
    };
    let mut opt = Options::new(Basis::constant(1), Basis::constant(1), &[0.0]);
    opt.backoff = Some(1.05);
    let syn = synthesize(&grid, &opt).unwrap();
    let k = syn.controller(&[0.0], &p).unwrap();
    let cl = closed_loop(&p, &k.k0);
    let h = hinf_norm(&cl, 1e-8);
    assert!(h.abscissa < 0.0, "unstable closed loop");
    assert!(
        h.value <= syn.gamma * (1.0 + 1e-6),
        "{} > gamma {}",
        h.value,
        syn.gamma
    );
    assert!(
        h.value >= 0.5 * syn.gamma_star,
        "suspiciously small {} vs {}",
        h.value,
        syn.gamma_star
    );
}

#[test]
fn lti_synthesis_general_d11() {
    lti_check(small_plant(3, 1, 3, 1));
}

#[test]
fn lti_synthesis_no_d1_channel() {
    // nd - ny = 0: the middle Y-LMI block and D1111/D1121 are empty.
    lti_check(small_plant(2, 1, 3, 2));
}

#[test]
fn lti_synthesis_no_e1_channel() {
    // ne - nu = 0: the middle X-LMI block and D1111/D1112 are empty.
    lti_check(small_plant(3, 2, 2, 1));
}

#[test]
fn balancing_pairing_cancels_in_the_closed_loop() {
    // With the (e, d) and (y, u) pairing, a controller for the balanced plant is the controller for
    // the raw plant: closed loops on both have the same d -> e map.
    let p = crate::wu96::plant(0.7);
    let bal = balance(std::slice::from_ref(&p));
    assert!(bal.d1 != 1.0 || bal.d2 != 1.0 || bal.dx.iter().any(|d| *d != 1.0));
    let pb = bal.apply(&p);
    let k = Controller {
        ak: DMatrix::from_fn(2, 2, |i, j| if i == j { -3.0 } else { 0.5 }),
        bk: DMatrix::from_fn(2, 2, |i, j| (i + 2 * j) as f64 * 0.3 - 0.2),
        ck: DMatrix::from_fn(2, 2, |i, j| (i as f64 - j as f64) * 0.7 + 0.1),
        dk: DMatrix::from_fn(2, 2, |i, j| 0.01 * (1 + i + j) as f64),
    };
    let raw = closed_loop(&p, &k);
    let bcl = closed_loop(&pb, &k);
    for w in [0.0, 0.3, 2.0, 50.0] {
        let (gr, gb) = (raw.freqresp(w), bcl.freqresp(w));
        // The balanced loop maps d_b = d1 d to e_b = d1 e: same transfer function.
        assert!(
            (gr - gb).norm() < 1e-9 * (1.0 + raw.sigma_max(w)),
            "w = {w}"
        );
    }
}

#[test]
fn the_incidence_unit_follows_its_schedule_in_speed_and_sigma() {
    use crate::design::IncidenceWeights;
    let w = IncidenceWeights {
        sigma_n: 0.001,
        max: [0.05, 0.04],
        v_ref: Some(60.0),
        v_exponent: [2.0, 2.0],
        sigma_factor: vec![[0.0275, 1.0], [0.035, 0.1]],
    };
    let close =
        |a: [f64; 2], b: [f64; 2]| (a[0] - b[0]).abs() < 1e-15 && (a[1] - b[1]).abs() < 1e-15;
    // At V_ref and at or below the first sigma: max itself.
    assert!(close(w.max_at(60.0, 0.0275), [0.05, 0.04]));
    assert!(close(w.max_at(60.0, 0.020), [0.05, 0.04]));
    // The last factor beyond the last sigma; linear in between.
    assert!(close(w.max_at(60.0, 0.040), [0.005, 0.004]));
    assert!(close(w.max_at(60.0, 0.03125), [0.05 * 0.55, 0.04 * 0.55]));
    // (V_ref / V)^2: the same V^2 alpha at every speed.
    let at100 = w.max_at(100.0, 0.020);
    assert!((at100[0] * 100.0f64.powi(2) - 0.05 * 60.0f64.powi(2)).abs() < 1e-12);
    // Another exponent per axis: (60/100)^1.5 on alpha, the square law on beta.
    let mixed = IncidenceWeights {
        v_exponent: [1.5, 2.0],
        ..w.clone()
    };
    let m100 = mixed.max_at(100.0, 0.020);
    assert!((m100[0] - 0.05 * 0.6f64.powf(1.5)).abs() < 1e-15);
    assert!(close([m100[1], m100[1]], [at100[1], at100[1]]));
    // Without a schedule, max everywhere.
    let plain = IncidenceWeights {
        v_ref: None,
        sigma_factor: vec![],
        ..w.clone()
    };
    assert!(close(plain.max_at(100.0, 0.035), [0.05, 0.04]));
}
