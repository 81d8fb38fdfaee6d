//! The LPV controller runtime (`hssv::lpv::runtime`): interpolation, clamping, exact ZOH, trim,
//! anti-windup and the Jacobian, on small test controllers with known matrices.

mod common;

use common::controller as support;
use hssv::lpv::ZohError;
use hssv::lpv::data::ControllerData;
use hssv::lpv::runtime::{Inputs, LpvController, LpvError, MAX_PARAMS, Matrices, Tables};
use nalgebra::DMatrix;
use support::{S_BP, V_BP, data, mixer, point};

fn rho(v: f64, s: f64) -> [f64; MAX_PARAMS] {
    [v, s, 0.0, 0.0]
}

/// Runtime inputs from the six rate-loop inputs (the synthetic data file is rate-only: its alpha
/// and beta columns are zero).
fn inputs(y6: [f64; 6], v: f64, s: f64) -> Inputs {
    let mut y = [0.0; hssv::lpv::runtime::NY];
    y[..6].copy_from_slice(&y6);
    Inputs {
        y,
        rho: rho(v, s),
        rho_dot: [0.0; MAX_PARAMS],
    }
}

fn m(rows: &[Vec<f64>]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), rows[0].len(), |i, j| rows[i][j])
}

fn close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64) -> bool {
    let scale = b.amax().max(1.0);
    (a - b).amax() <= tol * scale
}

/// Interpolated quantities at (v, s): AK, BK, mixer·CK, mixer·DK, trim.
fn at(t: &Tables, v: f64, s: f64) -> Matrices {
    t.matrices(&rho(v, s), &[0.0; MAX_PARAMS])
}

#[test]
fn interpolation_is_exact_at_grid_points() {
    let d = data(3, false);
    let t = Tables::new(d.clone()).unwrap();
    let mix = m(&mixer());
    for p in &d.points {
        let (a, b, cm, dm, trim) = at(&t, p.rho[0], p.rho[1]);
        // A and B are copies of the grid values: bit for bit.
        assert_eq!(a, m(&p.ak0), "AK0 at {:?}", p.rho);
        // The data file is rate-only: its 6 columns, then zero columns for alpha and beta.
        assert_eq!(b.columns(0, 6), m(&p.bk), "BK at {:?}", p.rho);
        assert!(b.columns(6, 2).iter().all(|x| *x == 0.0));
        assert!(close(&cm, &(&mix * m(&p.ck)), 1e-15));
        assert!(close(
            &dm.columns(0, 6).into_owned(),
            &(&mix * m(&p.dk)),
            1e-15
        ));
        assert!(dm.columns(6, 2).iter().all(|x| *x == 0.0));
        for (x, y) in trim.iter().zip(&p.u_trim) {
            assert!(
                (x - y).abs() <= 1e-15 * y.abs().max(1e-3),
                "trim {x} vs {y}"
            );
        }
    }
}

#[test]
fn interpolation_is_multilinear_between_breakpoints() {
    let d = data(3, false);
    let t = Tables::new(d).unwrap();
    // A point inside the non-uniform cell [70, 90] x [0.025, 0.04]: fractions 0.3 and 0.6.
    let (tv, ts) = (0.3, 0.6);
    let v = 70.0 + tv * 20.0;
    let s = 0.025 + ts * 0.015;
    let g = |v, s| m(&point(v, s, 3, false).ak0);
    let want = g(70.0, 0.025) * ((1.0 - tv) * (1.0 - ts))
        + g(90.0, 0.025) * (tv * (1.0 - ts))
        + g(70.0, 0.04) * ((1.0 - tv) * ts)
        + g(90.0, 0.04) * (tv * ts);
    let (a, ..) = at(&t, v, s);
    assert!(close(&a, &want, 1e-14), "{a} vs {want}");
    // Linear along one parameter on a grid line of the other; the grid data vary as V^2, so
    // interpolation (not re-evaluation) is what is checked.
    let (a60, ..) = at(&t, 60.0, 0.02);
    let (a70, ..) = at(&t, 70.0, 0.02);
    let (a64, ..) = at(&t, 64.0, 0.02);
    assert!(close(&a64, &(&a60 * 0.6 + &a70 * 0.4), 1e-14));
    assert!(
        !close(&a64, &g(64.0, 0.02), 1e-6),
        "data must be nonlinear in V for this test"
    );
}

#[test]
fn trim_is_interpolated_as_v_squared_times_u_trim() {
    let t = Tables::new(data(2, false)).unwrap();
    let (v, s) = (65.0, 0.02);
    let (.., trim) = at(&t, v, s);
    let p60 = point(60.0, s, 2, false).u_trim;
    let p70 = point(70.0, s, 2, false).u_trim;
    for i in 0..6 {
        let want = (0.5 * 3600.0 * p60[i] + 0.5 * 4900.0 * p70[i]) / (v * v);
        assert!(
            (trim[i] - want).abs() < 1e-15,
            "channel {i}: {} vs {want}",
            trim[i]
        );
    }
    // The test trim is exactly c(sigma)/V^2, so V^2-interpolation reproduces it between V points.
    let exact = support::trim_at(v, s);
    for i in 0..6 {
        assert!((trim[i] - exact[i]).abs() < 1e-15);
    }
}

#[test]
fn scheduling_is_clamped_and_reported_once() {
    let t = Tables::new(data(2, false)).unwrap();
    let edge = at(&t, 90.0, 0.04);
    let out = at(&t, 120.0, 0.5);
    assert_eq!(edge, out, "beyond the envelope the edge values are used");
    let low = at(&t, 10.0, -1.0);
    assert_eq!(low, at(&t, 60.0, 0.02));
    let mut c = LpvController::new(data(2, false)).unwrap();
    let mut events = Vec::new();
    for _ in 0..5 {
        c.step(&inputs([0.0; 6], 120.0, 0.03), 1e-3, &mut |m| {
            events.push(m.to_string())
        })
        .unwrap();
    }
    assert_eq!(events.len(), 1, "{events:?}");
    assert!(
        events[0].contains("V = 120") && events[0].contains("[60, 90]"),
        "{}",
        events[0]
    );
    c.step(&inputs([0.0; 6], 120.0, 0.5), 1e-3, &mut |m| {
        events.push(m.to_string())
    })
    .unwrap();
    assert_eq!(events.len(), 2);
    assert!(events[1].contains("sigma"));
}

#[test]
fn zoh_matches_the_scalar_solution() {
    for (a, b, h) in [
        (-2.0, 3.0, 0.1),
        (0.5, -1.0, 0.37),
        (-3e4, 2e4, 1e-3),
        (-1e-9, 1.0, 1.0),
    ] {
        let (phi, gamma) = Tables::discretize(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            h,
        )
        .unwrap();
        let e = (a * h).exp();
        let g = if (a * h).abs() < 1e-6 {
            b * h * (1.0 + a * h / 2.0)
        } else {
            (e - 1.0) / a * b
        };
        // Relative 1e-12 also for e^-30 (scaling and squaring loses a few digits on tiny entries).
        assert!(
            (phi[(0, 0)] - e).abs() <= 1e-12 * e,
            "{a} {h}: {} vs {e}",
            phi[(0, 0)]
        );
        assert!(
            (gamma[(0, 0)] - g).abs() <= 1e-13 * g.abs(),
            "{a} {h}: {} vs {g}",
            gamma[(0, 0)]
        );
    }
}

#[test]
fn zoh_matches_the_2x2_solution() {
    // A = [[l1, 1], [0, l2]]: e^{At} = [[e1, (e1 - e2)/(l1 - l2)], [0, e2]]; B = [0; 1]:
    // Gamma = int_0^h e^{As} B ds = [((e1-1)/l1 - (e2-1)/l2)/(l1-l2); (e2-1)/l2].
    for (l1, l2, h) in [(-1.0, -3.0, 0.2), (-30.0, -3e4, 1e-3), (0.7, -2.0, 0.5)] {
        let a = DMatrix::from_row_slice(2, 2, &[l1, 1.0, 0.0, l2]);
        let b = DMatrix::from_row_slice(2, 1, &[0.0, 1.0]);
        let (phi, gamma) = Tables::discretize(&a, &b, h).unwrap();
        let (e1, e2) = ((l1 * h).exp(), (l2 * h).exp());
        let phi_want = DMatrix::from_row_slice(2, 2, &[e1, (e1 - e2) / (l1 - l2), 0.0, e2]);
        let g2 = (e2 - 1.0) / l2;
        let g1 = ((e1 - 1.0) / l1 - g2) / (l1 - l2);
        let gamma_want = DMatrix::from_row_slice(2, 1, &[g1, g2]);
        assert!(close(&phi, &phi_want, 1e-13), "{phi} vs {phi_want}");
        assert!(close(&gamma, &gamma_want, 1e-13), "{gamma} vs {gamma_want}");
    }
}

#[test]
fn exact_discretization_does_not_depend_on_the_step() {
    // Stiff test controller (poles 0.1 .. 3e4 1/s): explicit Euler at 1e-3 s would explode.
    let y = [0.01, -0.02, 0.03, 0.001, 0.002, -0.004];
    let inp = inputs(y, 72.0, 0.03);
    let run = |steps: &[f64]| {
        let mut c = LpvController::new(data(6, true)).unwrap();
        c.set_state(&[0.01, -0.02, 0.005, 0.0, 0.1, -0.3]).unwrap();
        for &h in steps {
            c.step(&inp, h, &mut |_| {}).unwrap();
        }
        (c.state().to_vec(), c.discretizations())
    };
    let (one, n1) = run(&[0.1]);
    let (many, n2) = run(&[1e-3; 100]);
    let (mixed, n3) = run(&[0.03, 1e-3, 0.019, 0.05]);
    assert_eq!(
        (n1, n2, n3),
        (1, 1, 4),
        "cache: recomputed only when h changes"
    );
    for (x, (y1, y2)) in one.iter().zip(many.iter().zip(&mixed)) {
        let tol = 1e-10 * x.abs().max(1e-6);
        assert!(
            (x - y1).abs() <= tol && (x - y2).abs() <= tol,
            "{x} {y1} {y2}"
        );
    }
    assert!(one.iter().all(|x| x.is_finite() && x.abs() < 10.0));
}

#[test]
fn zero_inputs_and_state_command_the_trim_exactly() {
    let c = LpvController::new(data(3, false)).unwrap();
    for (v, s) in [
        (60.0, 0.02),
        (70.0, 0.025),
        (77.3, 0.031),
        (90.0, 0.04),
        (100.0, 0.01),
    ] {
        let cmd = c.command(&inputs([0.0; 6], v, s));
        let (.., trim) = at(c.tables(), v, s);
        assert_eq!(cmd.u, trim, "at V = {v}, sigma = {s}");
        assert_eq!(cmd.u, cmd.trim);
        assert!(cmd.saturated.iter().all(|s| !s));
    }
}

/// A controller with a near-integrator (pole -1e-3 1/s) and enough gain to saturate.
fn integrating() -> ControllerData {
    let mut d = data(2, false);
    for p in &mut d.points {
        p.ak0 = vec![vec![-1e-3, 0.0], vec![0.0, -50.0]];
        p.bk = vec![
            vec![1.0, 1.0, 1.0, -1.0, -1.0, -1.0],
            vec![0.0, 5.0, 0.0, 0.0, -5.0, 0.0],
        ];
        p.ck = vec![vec![0.5, 0.1]; 5];
        p.dk = vec![vec![0.01; 6]; 5];
    }
    d
}

#[test]
fn anti_windup_keeps_the_state_bounded_under_sustained_saturation() {
    let d = integrating();
    let mut c = LpvController::new(d.clone()).unwrap();
    let big = inputs([2.0, 2.0, 2.0, 0.0, 0.0, 0.0], 75.0, 0.03);
    let h = 1e-3;
    for _ in 0..20_000 {
        c.step(&big, h, &mut |_| {}).unwrap();
    }
    let cmd = c.command(&big);
    assert!(
        cmd.saturated.iter().any(|s| *s),
        "the test must saturate: {cmd:?}"
    );
    let x_aw = c.state()[0];
    // Without anti-windup the integrator state grows to ~ 6 * 20 s = 120 (minus the slow leak).
    let t = c.tables();
    let (a, b, ..) = t.matrices(&big.rho, &[0.0; MAX_PARAMS]);
    let (phi, gamma) = Tables::discretize(&a, &b, h).unwrap();
    let mut x = DMatrix::zeros(2, 1);
    let y = DMatrix::from_row_slice(hssv::lpv::runtime::NY, 1, &big.y);
    for _ in 0..20_000 {
        x = &phi * &x + &gamma * &y;
    }
    assert!(x[0] > 100.0, "the unconditioned state winds up: {}", x[0]);
    assert!(x_aw.abs() < 2.0, "conditioned state stays bounded: {x_aw}");
    // The unsaturated command of saturated channels sits on the limit (up to the damping).
    for i in 0..6 {
        if cmd.saturated[i] {
            assert!((cmd.unsaturated[i].abs() - 0.35).abs() < 1e-6, "{cmd:?}");
        }
    }
    // Recovery: with the references removed, the command leaves saturation at once.
    let zero = inputs([0.0; 6], 75.0, 0.03);
    c.step(&zero, h, &mut |_| {}).unwrap();
    let after = c.command(&zero);
    assert!(after.saturated.iter().all(|s| !s), "{after:?}");
}

fn fd_rho(c: &LpvController, inp: &Inputs, j: usize, dh: f64) -> [f64; 6] {
    let mut p = *inp;
    p.rho[j] += dh;
    let (u1, u0) = (c.command(&p).u, c.command(inp).u);
    std::array::from_fn(|i| (u1[i] - u0[i]) / dh)
}

#[test]
fn jacobian_matches_finite_differences() {
    let mut c = LpvController::new(data(3, false)).unwrap();
    c.set_state(&[0.02, -0.01, 0.03]).unwrap();
    let y = [0.01, 0.02, -0.01, 0.005, -0.003, 0.002];
    // Interior, on an interior grid line of V (right-sided), at the upper V edge (left-sided).
    for (v, s) in [(66.0, 0.03), (70.0, 0.03), (90.0, 0.022)] {
        let inp = inputs(y, v, s);
        let jac = c.jacobian(&inp);
        for k in 0..6 {
            let mut p = inp;
            p.y[k] += 1e-6;
            let (u1, u0) = (c.command(&p).u, c.command(&inp).u);
            for i in 0..6 {
                let fd = (u1[i] - u0[i]) / 1e-6;
                assert!(
                    (fd - jac.dy[i][k]).abs() < 1e-8,
                    "dy[{i}][{k}]: {fd} vs {}",
                    jac.dy[i][k]
                );
            }
        }
        let dv = if v == 90.0 { -1e-6 } else { 1e-6 };
        let fd_v = fd_rho(&c, &inp, 0, dv);
        let fd_s = fd_rho(&c, &inp, 1, 1e-6);
        for i in 0..6 {
            assert!(
                (fd_v[i] - jac.drho[0][i]).abs() < 1e-7 * fd_v[i].abs().max(1e-4),
                "dV {v}: {fd_v:?} vs {:?}",
                jac.drho[0]
            );
            assert!(
                (fd_s[i] - jac.drho[1][i]).abs() < 1e-5 * fd_s[i].abs().max(1e-2),
                "dsigma: {fd_s:?} vs {:?}",
                jac.drho[1]
            );
        }
        assert!(
            jac.drho[0].iter().any(|x| x.abs() > 1e-6),
            "V must matter: {:?}",
            jac.drho[0]
        );
    }
    // At a grid line the left and right derivatives differ (the data are nonlinear in V):
    // the Jacobian is the right-sided one.
    let inp = inputs(y, 70.0, 0.03);
    let left = fd_rho(&c, &inp, 0, -1e-6);
    let jac = c.jacobian(&inp);
    assert!(
        (0..6).any(|i| (left[i] - jac.drho[0][i]).abs() > 1e-5),
        "{left:?} vs {:?}",
        jac.drho[0]
    );
    // Clamped: zero derivative (and the command indeed does not move).
    let inp = inputs(y, 95.0, 0.05);
    let jac = c.jacobian(&inp);
    assert_eq!(jac.drho, [[0.0; 6]; MAX_PARAMS]);
    assert_eq!(fd_rho(&c, &inp, 0, 1e-3), [0.0; 6]);
}

#[test]
fn jacobian_rows_of_saturated_channels_are_zero() {
    let c = LpvController::new(integrating()).unwrap();
    let inp = inputs([40.0, 0.0, 0.0, 0.0, 0.0, 0.0], 75.0, 0.03);
    let cmd = c.command(&inp);
    let jac = c.jacobian(&inp);
    let (.., dm, _) = c.tables().matrices(&inp.rho, &[0.0; MAX_PARAMS]);
    assert!(cmd.saturated.iter().any(|s| *s));
    for i in 0..6 {
        let row: [f64; hssv::lpv::runtime::NY] = std::array::from_fn(|k| dm[(i, k)]);
        if cmd.saturated[i] {
            assert_ne!(
                row,
                [0.0; hssv::lpv::runtime::NY],
                "channel {i} would have a zero row anyway"
            );
            assert_eq!(jac.dy[i], [0.0; hssv::lpv::runtime::NY]);
            assert_eq!((jac.drho[0][i], jac.drho[1][i]), (0.0, 0.0));
        } else {
            assert_eq!(jac.dy[i], row);
        }
    }
}

#[test]
fn rate_term_is_used_and_clamped_when_present() {
    let mut d = data(2, false);
    for p in &mut d.points {
        p.ak_rho_dot = vec![vec![vec![0.01, 0.0], vec![0.0, 0.0]], vec![vec![0.0; 2]; 2]];
    }
    let t = Tables::new(d).unwrap();
    let r = rho(75.0, 0.03);
    let (a0, ..) = t.matrices(&r, &[0.0; MAX_PARAMS]);
    let (a1, ..) = t.matrices(&r, &[10.0, 0.0, 0.0, 0.0]);
    let (a2, ..) = t.matrices(&r, &[1000.0, 0.0, 0.0, 0.0]);
    assert!((a1[(0, 0)] - a0[(0, 0)] - 0.1).abs() < 1e-14);
    assert!(
        (a2[(0, 0)] - a0[(0, 0)] - 0.2).abs() < 1e-14,
        "clamped at the rate bound 20"
    );
    // Without AK_rho_dot the rate is ignored.
    let t = Tables::new(data(2, false)).unwrap();
    assert_eq!(
        t.matrices(&r, &[0.0; MAX_PARAMS]),
        t.matrices(&r, &[10.0, 0.0, 0.0, 0.0])
    );
}

#[test]
fn serde_round_trip_continues_identically() {
    let mut c = LpvController::new(data(3, true)).unwrap();
    let inp = inputs([0.01, 0.0, 0.0, 0.0, 0.02, 0.0], 71.0, 0.03);
    for _ in 0..3 {
        c.step(&inp, 1e-3, &mut |_| {}).unwrap();
    }
    let bytes = postcard::to_allocvec(&c).unwrap();
    let mut d: LpvController = postcard::from_bytes(&bytes).unwrap();
    for _ in 0..3 {
        c.step(&inp, 1e-3, &mut |_| {}).unwrap();
        d.step(&inp, 1e-3, &mut |_| {}).unwrap();
    }
    assert_eq!(c.state(), d.state());
    assert_eq!(c.command(&inp), d.command(&inp));
}

#[test]
fn bad_steps_and_inputs_are_refused_without_change() {
    let mut c = LpvController::new(data(2, false)).unwrap();
    let ok = inputs([0.0; 6], 75.0, 0.03);
    for h in [0.0, -1e-3, f64::NAN, f64::INFINITY] {
        let e = c.step(&ok, h, &mut |_| {}).unwrap_err();
        assert!(
            matches!(e, LpvError::Step(x) if x.to_bits() == h.to_bits()),
            "{e:?}"
        );
    }
    let mut bad = ok;
    bad.y[4] = f64::NAN;
    let e = c.step(&bad, 1e-3, &mut |_| {}).unwrap_err();
    assert!(
        matches!(
            e,
            LpvError::NotFinite {
                what: "inputs y",
                index: 4,
                ..
            }
        ),
        "{e:?}"
    );
    let e = c.step(&ok, 1e12, &mut |_| {}).unwrap_err();
    assert!(matches!(e, LpvError::Zoh(ZohError::Norm { .. })), "{e:?}");
    assert_eq!(c.state(), &[0.0, 0.0]);
    let _ = (V_BP, S_BP);
}

#[test]
fn data_file_round_trips_through_its_hash() {
    // Regression: to_json used to hash the text before appending the final newline, so no file it
    // wrote passed from_json.
    let d = data(2, false);
    let text = d.to_json().unwrap();
    assert!(text.ends_with('\n'));
    let back = ControllerData::from_json(&text).unwrap();
    // serde_json's default float parser is not always correctly rounded (1 ulp; its
    // `float_roundtrip` feature is off in this workspace), so compare to 2 ulp.
    for (a, b) in back.points.iter().zip(&d.points) {
        let (fa, fb) = (
            serde_json::to_value(a).unwrap(),
            serde_json::to_value(b).unwrap(),
        );
        let flat = |v: &serde_json::Value| -> Vec<f64> {
            let mut out = Vec::new();
            fn walk(v: &serde_json::Value, out: &mut Vec<f64>) {
                match v {
                    serde_json::Value::Number(n) => out.push(n.as_f64().unwrap()),
                    serde_json::Value::Array(a) => a.iter().for_each(|x| walk(x, out)),
                    serde_json::Value::Object(o) => o.values().for_each(|x| walk(x, out)),
                    _ => {}
                }
            }
            walk(v, &mut out);
            out
        };
        let (xa, xb) = (flat(&fa), flat(&fb));
        assert_eq!(xa.len(), xb.len());
        for (x, y) in xa.iter().zip(&xb) {
            assert!((x - y).abs() <= 4.5e-16 * y.abs(), "{x} vs {y}");
        }
    }
}

/// The interpolated discretization (the FMU's default) is the exact one at the nodes of its
/// sub-grid, by construction (one corner of weight 1): at breakpoints a run of steps matches the
/// exact path bit for bit; at sub-cell corners inside a cell to the round-off of locating the
/// point in its cell (a fraction of 1e-16 on the neighbouring corner); between nodes it differs.
#[test]
fn the_interpolated_discretization_is_exact_at_its_nodes() {
    use hssv::lpv::runtime::SUBDIVISIONS;
    let d = data(6, true);
    let (v0, v1) = (V_BP[0], V_BP[1]);
    let (s0, s1) = (S_BP[0], S_BP[1]);
    let node = |k: usize, kk: usize| {
        (
            v0 + (v1 - v0) * (k as f64 / SUBDIVISIONS as f64),
            s0 + (s1 - s0) * (kk as f64 / SUBDIVISIONS as f64),
        )
    };
    let run = |exact: bool, v: f64, s: f64| {
        let mut c = LpvController::new(d.clone()).unwrap();
        c.set_exact(exact);
        assert_eq!(c.is_exact(), exact);
        let inp = inputs([0.0, 0.1, 0.0, 0.0, 0.02, -0.01], v, s);
        for _ in 0..20 {
            c.step(&inp, 1e-3, &mut |_| {}).unwrap();
        }
        (c.state().to_vec(), c.command(&inp).u)
    };
    for (v, s) in [(v0, s0), (v1, s1)] {
        assert_eq!(
            run(true, v, s),
            run(false, v, s),
            "at the breakpoint ({v}, {s})"
        );
    }
    for (v, s) in [node(3, 0), node(17, 40), node(0, 63)] {
        let ((xe, ue), (xi, ui)) = (run(true, v, s), run(false, v, s));
        let scale = xe.iter().chain(&ue).fold(0.0f64, |m, x| m.max(x.abs()));
        for (a, b) in xe.iter().chain(&ue).zip(xi.iter().chain(&ui)) {
            assert!(
                (a - b).abs() <= 1e-12 * scale,
                "at the node ({v}, {s}): {a} vs {b}"
            );
        }
    }
    let (v, s) = node(17, 40);
    let off = (v + 0.3 * (v1 - v0) / SUBDIVISIONS as f64, s);
    assert_ne!(run(true, off.0, off.1).0, run(false, off.0, off.1).0);
}
