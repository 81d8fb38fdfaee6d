//! Tests of the 6-DOF plant. Every reference number cites its source: docs/model.md sections and
//! the V-numbers of its section 5 (COMPUTED values unless said otherwise); tolerances follow
//! docs/interfaces.md 7 (pitch-plane reduction: 1e-3 relative, 1e-3 1/s absolute at zero).

use super::cavity::{self, CavityMode, CavitySection, profile};
use super::forces::{self, PlaningInputs, Wrench};
use super::linearize::{LINEAR_OUTPUTS, linearize_with_step};
use super::params::{CavitatorModel, PlantParams};
use super::plant::{IDX_ACT, NX, Plant, Vehicle, rigid_rhs, transom_query};
use super::rigid_body::{MassProperties, rigid_body_derivatives};
use super::{linearize, linearize_grid, trim};
use crate::integrate::rk4_step;
use nalgebra::{Complex, DMatrix, Vector3};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

fn sorted_eigs(m: &DMatrix<f64>) -> Vec<Complex<f64>> {
    let mut e: Vec<Complex<f64>> = m.clone().complex_eigenvalues().iter().copied().collect();
    e.sort_by(|a, b| {
        a.re.partial_cmp(&b.re)
            .unwrap()
            .then(a.im.partial_cmp(&b.im).unwrap())
    });
    e
}

fn sub(m: &DMatrix<f64>, rows: &[usize], cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| m[(rows[i], cols[j])])
}

/// Eigenvalue `e` matches the target within 1e-3 relative (1e-3 absolute at zero),
/// docs/interfaces.md 7.
fn eig_close(e: Complex<f64>, re: f64, im: f64) -> bool {
    let t = Complex::new(re, im);
    let d = (e - t).norm();
    if t.norm() == 0.0 {
        d <= 1e-3
    } else {
        d <= 1e-3 * t.norm()
    }
}

// ---------------------------------------------------------------------------------------------
// Parameters, mass properties, calibration (docs/model.md 1.2, 2.2, 2.4; V3)

#[test]
fn mass_properties_match_v3() {
    let d = PlantParams::default().derive().unwrap();
    // V3 (COMPUTED, rho = 1000): m = 22.700 kg, x_g = 1.0929 m, I_cg = 3.956 kg m^2;
    // docs/model.md 1.2: I_xx = 0.02762 kg m^2.
    assert!(rel(d.mass, 22.700) < 1e-4, "m = {}", d.mass);
    assert!(rel(d.x_g, 1.0929) < 1e-4, "x_g = {}", d.x_g);
    assert!(rel(d.i_cg, 3.956) < 2e-4, "I_cg = {}", d.i_cg);
    assert!(rel(d.i_xx, 0.02762) < 2e-4, "I_xx = {}", d.i_xx);
    // I_nose = I_cg + m x_g^2 = 31.068 (V3).
    assert!(rel(d.i_cg + d.mass * d.x_g * d.x_g, 31.068) < 1e-4);
    // Positions (docs/model.md 2.2, normative).
    // r_t = -(L - x_g) = -(11/28) L = -0.70714 m (docs/model.md 2.2).
    assert!(rel(d.r_t[0], -11.0 / 28.0 * 1.8) < 1e-12);
    assert!((d.r_t[0] * 1e4).round() == -7071.0, "spec value -0.7071 m");
}

#[test]
fn fin_lift_slope_calibration_matches_2_4() {
    // docs/model.md 2.4 (normative calibration, COMPUTED): s_w,trim = 0.062225 m, eta = 0.6124,
    // C_La,f cos(Lambda) = 0.07656 1/rad; variant 2: eta = 0.5967, 0.07857.
    let d = PlantParams::default().derive().unwrap();
    assert!(rel(d.fin_wetted_span_trim, 0.062225) < 1e-4);
    assert!(rel(d.fin_immersion_trim, 0.6124) < 1e-4);
    assert!(rel(d.fin_lift_slope_cos_sweep, 0.07656) < 1e-4);
    let p2 = PlantParams {
        cavity_variant: super::CavityVariant::Variant2,
        ..PlantParams::default()
    };
    let d2 = p2.derive().unwrap();
    assert!(
        rel(d2.fin_immersion_trim, 0.5967) < 2e-4,
        "{}",
        d2.fin_immersion_trim
    );
    assert!(rel(d2.fin_lift_slope_cos_sweep, 0.07857) < 2e-4);
}

#[test]
fn validate_names_the_parameter() {
    let bad = PlantParams {
        fin_chord: -1.0,
        ..PlantParams::default()
    };
    assert_eq!(bad.validate().unwrap_err().quantity, "chord");
    let bad = PlantParams {
        tau_act: f64::NAN,
        ..PlantParams::default()
    };
    assert_eq!(bad.derive().unwrap_err().quantity, "tau_act");
    // A calibration sigma at which the cavity closes ahead of the transom (docs/model.md 1.4:
    // sigma < 0.0398 for the profile to exist).
    let bad = PlantParams {
        calibration_sigma: 0.045,
        ..PlantParams::default()
    };
    let e = bad.derive().unwrap_err();
    assert_eq!(e.quantity, "calibration_sigma");
    assert!(e.message.contains("sigma"), "{}", e.message);
}

#[test]
fn cavity_profile_matches_v6() {
    // V6 (COMPUTED, variant 1): R_c(L) = 0.09018 m, Rdot_c = V dR/dx = -3.2965 m/s at V = 75.
    let p = PlantParams::default();
    let (r, dr) = profile(&p, 1.8, 0.03).unwrap();
    assert!(rel(r, 0.09018) < 1e-4, "R_c = {r}");
    assert!(rel(75.0 * dr, -3.2965) < 1e-4, "Rdot = {}", 75.0 * dr);
    // docs/model.md 1.4 validity: no profile at sigma = 0.04.
    assert_eq!(profile(&p, 1.8, 0.04).unwrap_err().quantity, "sigma");
}

// ---------------------------------------------------------------------------------------------
// Trim and the pitch-plane reduction (V13, docs/interfaces.md 4)

#[test]
fn trim_benchmark_lift_matches_v13() {
    let t = trim(&PlantParams::default(), 75.0, 0.03).unwrap();
    let u = t.inputs;
    // V13 / docs/model.md 1.7: delta_f1 = -delta_f3 = 0.09933, delta_c,p = 0.03214, to 1e-3
    // (docs/interfaces.md 7). Measured: 0.099330, 0.032135 (the spec's five digits, rounded).
    assert!(
        rel(u.delta_f[0], 0.09933) < 1e-4,
        "delta_f1 = {}",
        u.delta_f[0]
    );
    assert_eq!(u.delta_f[2], -u.delta_f[0]);
    assert!(
        rel(u.delta_c_pitch, 0.03214) < 1e-3,
        "delta_c_pitch = {}",
        u.delta_c_pitch
    );
    assert!(
        (u.delta_c_pitch - 0.03214).abs() <= 0.5e-5,
        "rounds to the spec's digits"
    );
    assert_eq!((u.delta_c_yaw, u.delta_f[1], u.delta_f[3]), (0.0, 0.0, 0.0));
    // docs/model.md 2.7 / 2.3: thrust = axial drag 1/2 rho V^2 pi R_n^2 C_x0 (1+sigma) = 2722.45 N.
    assert!(rel(u.thrust, 2722.45) < 1e-5, "thrust = {}", u.thrust);
    assert!(t.residual <= 1e-9);
    // docs/model.md 2.4: trim immersion 0.6124.
    assert!(rel(t.fin_immersion, 0.6124) < 1e-4);
}

#[test]
fn trim_immersion_over_sigma_matches_3() {
    // docs/model.md 3 (COMPUTED): 0.284 at 0.020, 0.434 at 0.025, 0.612 at 0.030, 0.864 at 0.035.
    let p = PlantParams::default();
    for (sigma, eta) in [
        (0.020, 0.284),
        (0.025, 0.434),
        (0.030, 0.612),
        (0.035, 0.864),
    ] {
        let t = trim(&p, 75.0, sigma).unwrap();
        assert!(
            (t.fin_immersion - eta).abs() < 6e-4,
            "sigma {sigma}: eta {}",
            t.fin_immersion
        );
    }
}

/// The (z, theta, w, q) block with speed held (u and x_n columns dropped), docs/model.md 2.3.
fn pitch_block(l: &super::Linearization) -> DMatrix<f64> {
    let idx: Vec<usize> = ["z_d", "theta", "w", "q"]
        .iter()
        .map(|n| l.state_index(n).unwrap())
        .collect();
    sub(&l.a_matrix(), &idx, &idx)
}

#[test]
fn pitch_plane_eigenvalues_match_v13_benchmark_lift() {
    let l = linearize(&PlantParams::default(), 75.0, 0.03).unwrap();
    let e = sorted_eigs(&pitch_block(&l));
    // V5 / V13: {0, 0, -31.197, +15.546} 1/s (the benchmark's nose states and these c.g. states
    // differ by a constant change of coordinates, which leaves eigenvalues invariant).
    assert!(eig_close(e[0], -31.197, 0.0), "{e:?}");
    assert!(
        eig_close(e[1], 0.0, 0.0) && eig_close(e[2], 0.0, 0.0),
        "{e:?}"
    );
    assert!(eig_close(e[3], 15.546, 0.0), "{e:?}");
}

#[test]
fn disk_normal_trim_and_modes_match_v13() {
    let p = PlantParams {
        cavitator_model: CavitatorModel::DiskNormal,
        ..PlantParams::default()
    };
    let t = trim(&p, 75.0, 0.03).unwrap();
    // V13: delta_c,p = 0.03216, delta_f = 0.09933; modes -1.553 +- 15.497j (speed held).
    assert!(
        rel(t.inputs.delta_c_pitch, 0.03216) < 1e-3,
        "{}",
        t.inputs.delta_c_pitch
    );
    assert!(
        (t.inputs.delta_c_pitch - 0.03216).abs() <= 0.5e-5,
        "{}",
        t.inputs.delta_c_pitch
    );
    assert!(rel(t.inputs.delta_f[0], 0.09933) < 1e-4);
    let l = linearize(&p, 75.0, 0.03).unwrap();
    let e = sorted_eigs(&pitch_block(&l));
    let osc: Vec<_> = e.iter().filter(|z| z.im.abs() > 1.0).collect();
    assert_eq!(osc.len(), 2, "{e:?}");
    assert!(eig_close(*osc[0], -1.553, -15.497), "{e:?}");
    assert!(eig_close(*osc[1], -1.553, 15.497), "{e:?}");
}

// ---------------------------------------------------------------------------------------------
// V10: transmission zeros of the yaw plane, cavitator locked, p = phi = 0 held, speed held

/// Zeros of the SISO system (A, b, c, d) with d != 0: eig(A - b c / d).
fn siso_zeros(a: &DMatrix<f64>, b: &DMatrix<f64>, c: &DMatrix<f64>, d: f64) -> Vec<Complex<f64>> {
    sorted_eigs(&(a - b * c / d))
}

/// The yaw-plane (v, r) model and the lateral acceleration at the c.g. `a_y = v_dot + u r`
/// (yaw-plane image of the benchmark's a_n = w_cg_dot - V q, V10), for a given input direction.
fn yaw_plane(
    l: &super::Linearization,
    input: &[(&str, f64)],
) -> (DMatrix<f64>, DMatrix<f64>, DMatrix<f64>, f64) {
    let a = l.a_matrix();
    let bm = l.b_matrix();
    let iv = l.state_index("v").unwrap();
    let ir = l.state_index("r").unwrap();
    let idx = [iv, ir];
    let a2 = sub(&a, &idx, &idx);
    let mut b2 = DMatrix::zeros(2, 1);
    for (name, w) in input {
        let j = l.input_index(name).unwrap();
        b2[(0, 0)] += w * bm[(iv, j)];
        b2[(1, 0)] += w * bm[(ir, j)];
    }
    let speed = l.speed;
    let c = DMatrix::from_row_slice(1, 2, &[a2[(0, 0)], a2[(0, 1)] + speed]);
    let d = b2[(0, 0)];
    (a2, b2, c, d)
}

#[test]
fn fin_only_lateral_control_is_non_minimum_phase_v10() {
    let l = linearize(&PlantParams::default(), 75.0, 0.03).unwrap();
    // Rudder: delta_f2 = -delta_f4 (docs/model.md 2.4).
    let (a, b, c, d) = yaw_plane(&l, &[("delta_f2", 1.0), ("delta_f4", -1.0)]);
    let z = siso_zeros(&a, &b, &c, d);
    // V10 (COMPUTED from docs/model.md 1.3): {-45.36, +27.31} 1/s.
    assert!(
        eig_close(z[0], -45.36, 0.0) && eig_close(z[1], 27.31, 0.0),
        "{z:?}"
    );
    // Cavitator yaw: minimum phase, -2.92 +- 24.72j.
    let (a, b, c, d) = yaw_plane(&l, &[("delta_c_yaw", 1.0)]);
    let z = siso_zeros(&a, &b, &c, d);
    assert!(z.iter().all(|z| z.re < 0.0), "{z:?}");
    assert!(
        eig_close(z[0], -2.92, -24.72) && eig_close(z[1], -2.92, 24.72),
        "{z:?}"
    );
    // The yaw-plane poles equal the pitch-plane's non-zero pair (w -> v, q -> -r).
    let e = sorted_eigs(&a);
    assert!(
        eig_close(e[0], -31.197, 0.0) && eig_close(e[1], 15.546, 0.0),
        "{e:?}"
    );
}

// ---------------------------------------------------------------------------------------------
// Rigid body check cases (docs/architecture.md lesson 10: torque-free body, ballistic drop)

fn integrate_rigid(
    mp: &MassProperties,
    x0: [f64; 12],
    wrench: impl Fn(&[f64; 12]) -> Wrench,
    h: f64,
    n: usize,
) -> [f64; 12] {
    let mut f = |_t: f64, x: &[f64; 12]| rigid_body_derivatives(mp, x, &wrench(x)).unwrap();
    let mut x = x0;
    for i in 0..n {
        x = rk4_step(&mut f, i as f64 * h, &x, h);
    }
    x
}

#[test]
fn torque_free_body_conserves_energy_and_angular_momentum() {
    let v = Vehicle::new(PlantParams::default()).unwrap();
    let mp = v.mass_properties();
    let i = Vector3::from(mp.inertia);
    let invariants = |x: &[f64; 12]| {
        let om = Vector3::new(x[3], x[4], x[5]);
        let h_b = i.component_mul(&om);
        let energy = 0.5 * om.dot(&h_b);
        let h_e = cavity::dcm_body_to_earth(x[9], x[10], x[11]) * h_b;
        (energy, h_e)
    };
    // Angular momentum nearly vertical, so theta stays away from the Euler singularity.
    let x0 = [
        3.0, 0.2, -0.1, 1.0, 0.05, 0.5, 0.0, 0.0, 0.0, 0.1, -0.05, 0.2,
    ];
    let x1 = integrate_rigid(&mp, x0, |_| Wrench::zero(), 1e-4, 10_000);
    let (e0, h0) = invariants(&x0);
    let (e1, h1) = invariants(&x1);
    assert!(rel(e1, e0) < 1e-10, "energy {e0} -> {e1}");
    assert!((h1 - h0).norm() / h0.norm() < 1e-10, "H {h0:?} -> {h1:?}");
    // The body moved (not a trivial pass): the attitude changed by a lot.
    assert!((x1[11] - x0[11]).abs() > 0.3);
}

#[test]
fn gravity_only_ballistic_drop() {
    let v = Vehicle::new(PlantParams::default()).unwrap();
    let mp = v.mass_properties();
    let g = v.params().g;
    let x0 = [10.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 0.0, 0.0, 0.0];
    let grav =
        |x: &[f64; 12]| forces::gravity(mp.mass, g, &cavity::dcm_body_to_earth(x[9], x[10], x[11]));
    let t = 0.5;
    let x = integrate_rigid(&mp, x0, grav, 1e-3, 500);
    // Exact: x_n = 1 + 10 t, z_d = 3 + g t^2/2, w = g t (attitude fixed, body = Earth axes).
    assert!((x[6] - (1.0 + 10.0 * t)).abs() < 1e-12);
    assert!((x[8] - (3.0 + 0.5 * g * t * t)).abs() < 1e-12);
    assert!((x[2] - g * t).abs() < 1e-12);
    assert_eq!((x[1], x[7], x[9], x[10], x[11]), (0.0, 2.0, 0.0, 0.0, 0.0));
}

#[test]
fn euler_singularity_is_an_error_naming_theta() {
    let v = Vehicle::new(PlantParams::default()).unwrap();
    let mut x = [75.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    x[10] = std::f64::consts::FRAC_PI_2;
    let e = rigid_body_derivatives(&v.mass_properties(), &x, &Wrench::zero()).unwrap_err();
    assert_eq!(e.quantity, "theta");
}

// ---------------------------------------------------------------------------------------------
// Planing (docs/model.md 2.5, V9)

#[test]
fn planing_opposes_immersion_and_has_no_roll_moment_v9() {
    let p = PlantParams::default();
    let d = p.derive().unwrap();
    let (rc, dr) = profile(&p, p.length, 0.03).unwrap();
    let inp = PlaningInputs {
        rho: p.rho,
        radius: p.radius,
        coefficient: 1.0,
        r_t: d.r_t(),
        drag: false,
    };
    let mut magnitudes = vec![];
    for k in 0..12 {
        // Any radial direction: the section centre offset by 50 mm (clearance is 39 mm).
        let ang = 0.3 + k as f64 * 0.5;
        let dir = Vector3::new(0.0, ang.cos(), ang.sin());
        let section = CavitySection {
            radius: rc,
            dradius_dxi: dr,
            offset: 0.05 * dir,
            tangent_aft: -Vector3::x(),
        };
        let (w, st) = forces::planing(&inp, 75.0, &section);
        assert!(st.immersion > 0.0 && st.alpha_p > 0.0);
        // The immersion points from the cavity centre to the body axis (-dir); the force pushes the
        // tail back toward the centre (+dir), it is radial, and it has no roll moment.
        assert!(w.force.dot(&dir) > 0.0);
        assert!((w.force - w.force.dot(&dir) * dir).norm() < 1e-9 * w.force.norm());
        assert_eq!(w.force.x, 0.0);
        assert_eq!(w.moment.x, 0.0);
        magnitudes.push(st.force);
    }
    // Axisymmetric: the magnitude does not depend on the direction.
    assert!(magnitudes.iter().all(|m| rel(*m, magnitudes[0]) < 1e-12));
    // Inside the cavity: no force (first planing mode).
    let section = CavitySection {
        radius: rc,
        dradius_dxi: dr,
        offset: Vector3::new(0.0, 0.02, -0.02),
        tangent_aft: -Vector3::x(),
    };
    let (w, st) = forces::planing(&inp, 75.0, &section);
    assert!(st.immersion < 0.0 && w.force == Vector3::zeros() && w.moment == Vector3::zeros());
}

#[test]
fn memoryless_planing_matches_the_benchmark_table_1_5() {
    // docs/model.md 1.5 (COMPUTED): w = 2 m/s gives -919.9 N at the transom (body z), w = -2 gives
    // +919.9 N; no planing at w = 1.64. The 6-DOF tube uses |v| and w/|v_c| where the table uses
    // V and w/V: O((w/V)^2) = 7e-4 apart.
    let p = PlantParams {
        memory_effect: false,
        ..PlantParams::default()
    };
    let v = Vehicle::new(p.clone()).unwrap();
    let fz = |w: f64| {
        let x = [75.0, 0.0, w, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let q = transom_query(&v, 0.0, &x, 0.0, 0.03);
        let s = cavity::section(&p, CavityMode::Tube, &q).unwrap();
        let e = rigid_rhs(&v, &x, &[0.0; 6], 0.0, 0.03, &s).unwrap();
        (
            e.planing.force * e.section.offset.z.signum(),
            e.planing.immersion,
        )
    };
    let (f2, _) = fz(2.0);
    assert!(rel(f2, -919.9) < 3e-3, "F(2) = {f2}");
    let (fm2, _) = fz(-2.0);
    assert!(rel(fm2, 919.9) < 3e-3, "F(-2) = {fm2}");
    let (f0, h) = fz(1.64);
    assert!(f0 == 0.0 && h < 0.0);
}

// ---------------------------------------------------------------------------------------------
// Mirror symmetries of the "+" fin layout (docs/model.md 2.4 conventions)

fn eval_tube(p: &PlantParams, x: &[f64; 12], defl: &[f64; 6]) -> super::plant::Evaluation {
    let v = Vehicle::new(p.clone()).unwrap();
    let q = transom_query(&v, 0.0, x, 0.0, 0.03);
    let s = cavity::section(p, CavityMode::Tube, &q).unwrap();
    rigid_rhs(&v, x, defl, 2000.0, 0.03, &s).unwrap()
}

fn close_vec(a: &[f64], b: &[f64]) -> bool {
    let scale = a.iter().chain(b).fold(0.0f64, |m, x| m.max(x.abs()));
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-12 * scale)
}

#[test]
fn left_right_mirror_symmetry() {
    let p = PlantParams {
        memory_effect: false,
        fin_drag_coefficient: 0.05,
        planing_drag: true,
        ..PlantParams::default()
    };
    // Large enough v, w that the transom planes (offset about 60 mm > 39 mm clearance).
    let x = [75.0, 2.0, 1.5, 0.4, -0.7, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let dl = [0.05, -0.03, 0.1, 0.02, -0.07, 0.04];
    let e = eval_tube(&p, &x, &dl);
    assert!(e.planing.force > 0.0, "the case must exercise planing");
    // y -> -y: (v, p, r) flip; delta_c_yaw flips; fins 1 <-> 3 with sign, fins 2, 4 flip sign.
    let xm = [
        x[0], -x[1], x[2], -x[3], x[4], -x[5], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let dm = [dl[0], -dl[1], -dl[4], -dl[3], -dl[2], -dl[5]];
    let em = eval_tube(&p, &xm, &dm);
    let d = e.rigid_dot;
    let expect = [d[0], -d[1], d[2], -d[3], d[4], -d[5]];
    assert!(
        close_vec(&em.rigid_dot[..6], &expect),
        "{:?} vs {expect:?}",
        &em.rigid_dot[..6]
    );
    let f = e.fin_immersion;
    assert!(close_vec(&em.fin_immersion, &[f[2], f[1], f[0], f[3]]));
}

#[test]
fn up_down_mirror_symmetry() {
    // Gravity breaks the up/down symmetry: switched off here.
    let p = PlantParams {
        memory_effect: false,
        g: 0.0,
        fin_drag_coefficient: 0.05,
        planing_drag: true,
        ..PlantParams::default()
    };
    let x = [75.0, 2.0, 1.5, 0.4, -0.7, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let dl = [0.05, -0.03, 0.1, 0.02, -0.07, 0.04];
    let e = eval_tube(&p, &x, &dl);
    assert!(e.planing.force > 0.0);
    // z -> -z: (w, p, q) flip; delta_c_pitch flips; fins 1, 3 flip sign, fins 2 <-> 4 with sign.
    let xm = [
        x[0], x[1], -x[2], -x[3], -x[4], x[5], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
    ];
    let dm = [-dl[0], dl[1], -dl[2], -dl[5], -dl[4], -dl[3]];
    let em = eval_tube(&p, &xm, &dm);
    let d = e.rigid_dot;
    let expect = [d[0], d[1], -d[2], -d[3], -d[4], d[5]];
    assert!(
        close_vec(&em.rigid_dot[..6], &expect),
        "{:?} vs {expect:?}",
        &em.rigid_dot[..6]
    );
    let f = e.fin_immersion;
    assert!(close_vec(&em.fin_immersion, &[f[0], f[3], f[2], f[1]]));
}

// ---------------------------------------------------------------------------------------------
// The plant: equilibrium, errors, determinism and state round-trip, integrator accuracy

const H_INT: f64 = 1e-4;

#[test]
fn trimmed_plant_with_memory_stays_in_equilibrium() {
    let mut plant = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
    let u = *plant.inputs();
    for k in 0..100 {
        plant.step(k as f64 * 1e-3, 1e-3, &u, H_INT).unwrap();
    }
    let o = plant.outputs().unwrap();
    assert!((plant.time() - 0.1).abs() < 1e-15);
    assert!(
        o.w.abs() < 1e-9 && o.q.abs() < 1e-9 && o.z_d.abs() < 1e-9,
        "{o:?}"
    );
    assert!((o.u - 75.0).abs() < 1e-9 && o.speed_dot.abs() < 1e-8);
    // Straight flight: the section at the transom is centred on the body axis.
    assert!(o.transom_offset < 1e-9 && o.planing_force == 0.0);
    assert!(rel(o.fin_immersion[0], 0.6124) < 1e-4 && rel(o.cavity_radius_transom, 0.09018) < 1e-4);
    assert!(rel(o.x_n, 7.5) < 1e-12);
}

#[test]
fn leaving_the_validity_domain_is_an_error_at_the_last_good_step() {
    // An open-loop cavitator deflection of 0.1 rad pitches the unstable vehicle until the transom
    // leaves the cavity (or the incidence passes MAX_INCIDENCE): the step fails naming the quantity,
    // and the plant stays at its last accepted internal step with finite outputs.
    let mut plant = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
    let mut u = *plant.inputs();
    u.delta_c_pitch += 0.1;
    let mut t = 0.0;
    let err = loop {
        match plant.step(t, 1e-3, &u, H_INT) {
            Ok(()) => t += 1e-3,
            Err(e) => break e,
        }
        assert!(t < 1.0, "the vehicle never left the validity domain");
    };
    assert!(
        ["transom_offset", "alpha", "beta"].contains(&err.quantity.as_str()),
        "{err}"
    );
    assert!(plant.time() >= t && plant.time() < t + 1e-3);
    let o = plant.outputs().unwrap();
    assert!(
        o.transom_offset < o.cavity_radius_transom && o.alpha.abs() <= super::plant::MAX_INCIDENCE
    );
}

#[test]
fn plant_errors_name_the_quantity() {
    let mut plant = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
    let mut u = *plant.inputs();
    // docs/model.md 1.4 validity: R' > 0 needs sigma < 0.0369; above it the transom is wetted.
    u.sigma = 0.0375;
    let e = plant.step(0.0, 1e-3, &u, H_INT).unwrap_err();
    assert_eq!(e.quantity, "sigma", "{e}");
    assert_eq!(
        plant.time(),
        0.0,
        "a refused step leaves the plant where it was"
    );
    u.sigma = 0.045;
    assert_eq!(
        plant.step(0.0, 1e-3, &u, H_INT).unwrap_err().quantity,
        "sigma"
    );
    u.sigma = 0.03;
    u.thrust = f64::NAN;
    assert_eq!(
        plant.step(0.0, 1e-3, &u, H_INT).unwrap_err().quantity,
        "thrust"
    );
    u.thrust = 0.0;
    assert_eq!(
        plant.step(0.0, 1e-3, &u, 0.02).unwrap_err().quantity,
        "internal_step"
    );
    assert_eq!(
        plant.step(0.5, 1e-3, &u, H_INT).unwrap_err().quantity,
        "time"
    );
    // A state outside the domain at construction.
    let mut x = [0.0; 12];
    x[0] = 0.5;
    let tr = trim(&PlantParams::default(), 75.0, 0.03).unwrap();
    let e = Plant::new(PlantParams::default(), 0.0, &x, &tr.inputs).unwrap_err();
    assert_eq!(e.quantity, "u");
}

/// A 1 s maneuver with planing and memory: trim, then an elevator pulse and later a rudder pulse
/// that drive the tail onto the cavity wall, flown by simple cavitator pitch/yaw and fin roll dampers (evaluated at the 1 ms
/// communication points, so every internal step size sees the same input sequence).
fn maneuver(internal_step: f64, t_end: f64, probe: impl FnMut(&Plant)) -> Plant {
    maneuver_with(0.1, internal_step, t_end, probe)
}

/// [`maneuver`] with a given pulse amplitude \[rad\] (0.1: planes; 0.05: stays inside the cavity).
fn maneuver_with(
    pulse: f64,
    internal_step: f64,
    t_end: f64,
    mut probe: impl FnMut(&Plant),
) -> Plant {
    let params = PlantParams::default();
    let mut plant = Plant::trimmed(params, 0.0, 75.0, 0.03).unwrap();
    let trim_u = *plant.inputs();
    let dt = 1e-3;
    let n = (t_end / dt).round() as usize;
    for k in 0..n {
        let t = k as f64 * dt;
        let x = plant.state();
        let (q, r, p) = (x[4], x[5], x[3]);
        let (theta, psi, phi) = (x[10], x[11], x[9]);
        let mut u = trim_u;
        let elevator = if (0.05..0.15).contains(&t) {
            pulse
        } else {
            0.0
        };
        let rudder = if (0.4..0.5).contains(&t) { pulse } else { 0.0 };
        // Cavitator dampers (the fins alone cannot stabilise, V10) and a roll damper on the fins.
        u.delta_c_pitch += -0.1 * q - 1.5 * theta;
        u.delta_c_yaw += 0.1 * r + 1.5 * psi;
        let roll = 0.02 * p + 0.2 * phi;
        u.delta_f[0] += roll + elevator;
        u.delta_f[2] += roll - elevator;
        u.delta_f[1] += roll + rudder;
        u.delta_f[3] += roll - rudder;
        plant.step(t, dt, &u, internal_step).unwrap();
        probe(&plant);
    }
    plant
}

#[test]
fn maneuver_exercises_planing_and_the_memory() {
    let mut max_planing: f64 = 0.0;
    let mut max_offset: f64 = 0.0;
    let plant = maneuver(H_INT, 1.0, |pl| {
        let o = pl.outputs().unwrap();
        max_planing = max_planing.max(o.planing_force);
        max_offset = max_offset.max(o.transom_offset);
    });
    let o = plant.outputs().unwrap();
    eprintln!("maneuver: max planing {max_planing} N, max offset {max_offset} m, final {o:?}");
    assert!(
        max_planing > 100.0,
        "the maneuver must plane: {max_planing}"
    );
    assert!(o.u > 60.0 && o.theta.abs() < 0.5);
}

#[test]
fn clone_and_postcard_round_trip_continue_bit_for_bit() {
    let mid = maneuver(H_INT, 0.12, |_| {});
    let bytes = postcard::to_allocvec(&mid).unwrap();
    let restored: Plant = postcard::from_bytes(&bytes).unwrap();
    assert_eq!(restored, mid);
    let cloned = mid.clone();
    let cont = |mut p: Plant| {
        let mut u = *p.inputs();
        u.delta_f[1] += 0.02;
        for k in 0..50 {
            p.step(0.12 + k as f64 * 1e-3, 1e-3, &u, H_INT).unwrap();
        }
        p
    };
    let (a, b, c) = (cont(mid), cont(restored), cont(cloned));
    for (x, y) in a.state().iter().zip(b.state()) {
        assert_eq!(x.to_bits(), y.to_bits());
    }
    assert_eq!(a, b, "state and history buffer identical");
    assert_eq!(a, c);
    // Determinism: two runs from scratch are identical.
    assert_eq!(maneuver(H_INT, 0.05, |_| {}), maneuver(H_INT, 0.05, |_| {}));
}

#[test]
fn applied_deflections_follow_first_order_lags_with_limits() {
    let mut plant = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
    let mut u = *plant.inputs();
    let d0 = plant.state()[IDX_ACT + 3];
    u.delta_f[1] = 1.0; // beyond delta_max = 0.35
    plant.step(0.0, 0.01, &u, H_INT).unwrap();
    let d = plant.state()[IDX_ACT + 3];
    // One time constant: 1 - 1/e of the way to the limit (RK4 error of the lag ~1e-12).
    let expect = d0 + (0.35 - d0) * (1.0 - (-1.0f64).exp());
    assert!((d - expect).abs() < 1e-9, "{d} vs {expect}");
    assert_eq!(plant.outputs().unwrap().applied[3], d);
}

/// Step-halving errors of a 1 s maneuver: `(|x_h - x_{h/2}|, |x_{h/2} - x_{h/4}|,
/// |x_{h/4} - x_{h/8}|, |x_h - x_{h/8}|)` with h = `h0`, max over the rigid states (m/s, rad/s,
/// m, rad), and the largest planing force seen.
fn halving(pulse: f64, h0: f64) -> ([f64; 4], f64) {
    let mut fmax: f64 = 0.0;
    let finals: Vec<[f64; NX]> = [1.0, 2.0, 4.0, 8.0]
        .iter()
        .map(|k| {
            *maneuver_with(pulse, h0 / k, 1.0, |p| {
                fmax = fmax.max(p.outputs().unwrap().planing_force)
            })
            .state()
        })
        .collect();
    let diff = |a: &[f64; NX], b: &[f64; NX]| {
        a[..12]
            .iter()
            .zip(&b[..12])
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
    };
    (
        [
            diff(&finals[0], &finals[1]),
            diff(&finals[1], &finals[2]),
            diff(&finals[2], &finals[3]),
            diff(&finals[0], &finals[3]),
        ],
        fmax,
    )
}

#[test]
fn step_halving_study_of_the_integrator() {
    // Smooth maneuver (the tail stays inside the cavity): RK4 with the Hermite history must show
    // its order 4. At the default 1e-4 s the differences are at round-off (about 3e-12 on x_n =
    // 75 m), so the order is measured from h = 1e-3 s (one internal step per communication step).
    let (e, fmax) = halving(0.05, 1e-3);
    let orders = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
    eprintln!("step halving, no planing: differences {e:?}, observed orders {orders:.2?}");
    assert_eq!(fmax, 0.0);
    assert!(orders.iter().all(|&p| p > 3.5), "orders {orders:?}");
    // With planing the switch (h = 0) and the fin clamps are slope discontinuities crossed inside
    // steps: the error no longer falls smoothly with h (the crossing phase changes), so no order
    // is asserted, only the size of the default step's error.
    let (e, fmax) = halving(0.1, H_INT);
    let orders = [(e[0] / e[1]).log2(), (e[1] / e[2]).log2()];
    eprintln!(
        "step halving, planing (max {fmax:.0} N): differences {e:?}, observed orders {orders:.2?}"
    );
    assert!(fmax > 100.0);
    assert!(e[3] < 1e-6, "default-step error vs h/8: {}", e[3]);
}

// ---------------------------------------------------------------------------------------------
// Linearization (docs/interfaces.md 4)

#[test]
fn linearization_steps_agree() {
    // Richardson-extrapolated central differences at 1e-4 (the default) against a plain central
    // difference at 1e-5 and a Richardson one at 1e-3: agreement to 1e-7 of each matrix's largest
    // entry states the accuracy of the default.
    let p = PlantParams::default();
    let l0 = linearize(&p, 75.0, 0.03).unwrap();
    for l in [
        linearize_with_step(&p, 75.0, 0.03, 1e-5, false).unwrap(),
        linearize_with_step(&p, 75.0, 0.03, 1e-3, true).unwrap(),
    ] {
        for (m0, m1) in [
            (l0.a_matrix(), l.a_matrix()),
            (l0.b_matrix(), l.b_matrix()),
            (l0.c_matrix(), l.c_matrix()),
            (l0.d_matrix(), l.d_matrix()),
        ] {
            let scale = m0.amax();
            let err = (&m0 - &m1).amax();
            assert!(err <= 1e-7 * scale, "difference {err} vs scale {scale}");
        }
    }
    // Exact structure: the applied-deflection outputs have D = identity and C = 0.
    let d = l0.d_matrix();
    let c = l0.c_matrix();
    for (k, name) in super::plant::APPLIED_NAMES.iter().enumerate() {
        let i = l0.output_index(name).unwrap();
        for j in 0..8 {
            let expect = if j == k { 1.0 } else { 0.0 };
            assert!((d[(i, j)] - expect).abs() < 1e-9);
        }
        assert!(c.row(i).amax() < 1e-9);
    }
}

#[test]
fn linearization_json_has_the_interface_layout() {
    let l = linearize_grid(&PlantParams::default(), &[(75.0, 0.03), (60.0, 0.02)]).unwrap();
    assert_eq!(l.len(), 2);
    let v: serde_json::Value = serde_json::from_str(&l[1].to_json()).unwrap();
    let obj = v.as_object().unwrap();
    let keys: Vec<&str> = obj.keys().map(|k| k.as_str()).collect();
    for k in [
        "V", "sigma", "trim", "states", "inputs", "outputs", "A", "B", "C", "D", "tau_act",
    ] {
        assert!(keys.contains(&k), "missing {k}");
    }
    assert_eq!(v["V"], 60.0);
    assert_eq!(v["states"].as_array().unwrap().len(), 12);
    assert_eq!(v["inputs"].as_array().unwrap().len(), 8);
    assert_eq!(v["outputs"].as_array().unwrap().len(), LINEAR_OUTPUTS.len());
    assert_eq!(v["A"].as_array().unwrap().len(), 12);
    assert_eq!(v["B"][0].as_array().unwrap().len(), 8);
    assert_eq!(v["C"].as_array().unwrap().len(), LINEAR_OUTPUTS.len());
    assert_eq!(v["trim"]["state"]["u"], 60.0);
    assert!(v["trim"]["input"]["delta_f1"].as_f64().unwrap() > 0.0);
    assert_eq!(v["trim"]["input"]["sigma"], 0.02);
    assert_eq!(v["tau_act"], 0.01);
    // The linear model reproduces the trim's first-order behaviour: B's thrust column is 1/m on
    // u_dot.
    let m = PlantParams::default().derive().unwrap().mass;
    assert!(rel(l[0].b[0][6], 1.0 / m) < 1e-9);
}

// ---------------------------------------------------------------------------------------------
// Cavity memory geometry (docs/model.md 2.6)

#[test]
fn memory_on_a_straight_past_path_equals_the_tube_and_ages_sigma() {
    // A body in steady translation (no rotation) at an arbitrary attitude: its cavitator path is a
    // straight line along v, so the memory section must equal the straight tube along -v_c.
    let p = PlantParams::default();
    let v = Vehicle::new(p.clone()).unwrap();
    let x = [
        74.0, 3.0, -2.0, 0.0, 0.0, 0.0, 5.0, -1.0, 2.0, 0.3, -0.2, 0.7,
    ];
    let q = transom_query(&v, 0.0, &x, 10.0, 0.03);
    let vel_e = q.dcm_be * q.v_c;
    let p_c = q.x_e + q.dcm_be * q.r_c;
    let speed = vel_e.norm();
    // sigma at formation: 0.025 before t = -0.03 s, 0.03 after (a step, smoothed by Hermite over
    // one 1e-4 s sample interval).
    let sig = |t: f64| if t < -0.03 { 0.025 } else { 0.03 };
    let t0 = -0.05;
    let at = |t: f64| {
        let pc = p_c + t * vel_e;
        [
            pc.x,
            pc.y,
            pc.z,
            vel_e.x,
            vel_e.y,
            vel_e.z,
            10.0 + speed * t,
            sig(t),
        ]
    };
    let ders = [vel_e.x, vel_e.y, vel_e.z, 0.0, 0.0, 0.0, speed, 0.0];
    let mut h = crate::integrate::History::new(t0, &at(t0), &ders, &ders, 1.0);
    for k in 1..=500 {
        let t = t0 + k as f64 * 1e-4;
        h.push(t, &at(t), &ders);
    }
    let mode = CavityMode::Memory {
        history: &h,
        oldest_valid: f64::NEG_INFINITY,
    };
    let m = cavity::section(&p, mode, &q).unwrap();
    let t = cavity::section(&p, CavityMode::Tube, &q).unwrap();
    assert!(
        (m.offset - t.offset).norm() < 1e-12,
        "{:?} vs {:?}",
        m.offset,
        t.offset
    );
    assert!((m.tangent_aft - t.tangent_aft).norm() < 1e-12);
    assert!(m.offset.norm() > 0.05, "a real offset: {}", m.offset.norm());
    // The section age is L/|v_c| = 0.0243 s, formed after the sigma step: sigma 0.03.
    assert!(rel(m.radius, 0.09018) < 1e-4);
    // Seen from t = -0.01 s (path length 0.01 |v| shorter) the transom section was formed at
    // -0.0343 s, before the sigma step: its radius is the profile at sigma = 0.025.
    let mut q_early = q;
    q_early.t = -0.01;
    q_early.path_length = 10.0 - 0.01 * speed;
    q_early.x_e -= 0.01 * vel_e;
    let early = cavity::section(&p, mode, &q_early).unwrap();
    let (r025, _) = profile(&p, 1.8, 0.025).unwrap();
    assert!(
        rel(early.radius, r025) < 1e-12,
        "{} vs {r025}",
        early.radius
    );
    assert!((early.offset - t.offset).norm() < 1e-12);
    // Pruned history: an age beyond it is an error naming the cavity age.
    let pruned = CavityMode::Memory {
        history: &h,
        oldest_valid: -0.01,
    };
    assert_eq!(
        cavity::section(&p, pruned, &q).unwrap_err().quantity,
        "cavity_age"
    );
}

/// Prints the reference numbers measured by this implementation (run with `--ignored
/// --nocapture`); the asserting tests above check them against the spec.
#[test]
#[ignore]
fn print_reference_numbers() {
    for model in [CavitatorModel::BenchmarkLift, CavitatorModel::DiskNormal] {
        let p = PlantParams {
            cavitator_model: model,
            ..PlantParams::default()
        };
        let t = trim(&p, 75.0, 0.03).unwrap();
        let l = linearize(&p, 75.0, 0.03).unwrap();
        println!(
            "{model:?}: delta_c_pitch {:.6}, delta_f1 {:.6}, thrust {:.3}, residual {:.1e}",
            t.inputs.delta_c_pitch, t.inputs.delta_f[0], t.inputs.thrust, t.residual
        );
        println!(
            "  pitch (z, theta, w, q) eigenvalues {:?}",
            sorted_eigs(&pitch_block(&l))
        );
        let (a, b, c, d) = yaw_plane(&l, &[("delta_f2", 1.0), ("delta_f4", -1.0)]);
        println!("  rudder -> a_y zeros {:?}", siso_zeros(&a, &b, &c, d));
        let (a, b, c, d) = yaw_plane(&l, &[("delta_c_yaw", 1.0)]);
        println!(
            "  cavitator yaw -> a_y zeros {:?}",
            siso_zeros(&a, &b, &c, d)
        );
        let idx: Vec<usize> = (0..12).filter(|i| ![6, 7, 8].contains(i)).collect();
        println!(
            "  full 9-state (no positions) eigenvalues {:?}",
            sorted_eigs(&sub(&l.a_matrix(), &idx, &idx))
        );
    }
    let d = PlantParams::default().derive().unwrap();
    println!("calibration: {d:?}");
}

/// A step that fails after advancing (here the transom leaves the cavity under a full elevator)
/// leaves outputs that describe the state it reached, not the evaluation it started from.
#[test]
fn outputs_after_a_failed_step_describe_the_state_reached() {
    use super::plant::Adaptive;
    let mut plant = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
    let settings = Adaptive {
        max_step: 1e-3,
        tolerance: 1e-7,
        history_step: 1e-4,
    };
    // One good step first: it leaves its last evaluation cached for the next.
    let trim = *plant.inputs();
    plant.step_adaptive(0.0, 1e-3, &trim, &settings).unwrap();
    let before = plant.outputs().unwrap();
    let mut inputs = trim;
    inputs.delta_f = [0.35, 0.0, -0.35, 0.0];
    inputs.delta_c_pitch = -0.35;
    assert!(plant.step_adaptive(1e-3, 2.0, &inputs, &settings).is_err());
    assert!(
        plant.time() > 1e-3 && plant.time() < 2.0,
        "{}",
        plant.time()
    );
    let (e, _) = plant
        .evaluate(plant.time(), plant.state(), &inputs)
        .unwrap();
    let fresh = super::plant::PlantOutputs::from_evaluation(
        &plant.rigid_state(),
        &plant.state()[IDX_ACT..IDX_ACT + 6].try_into().unwrap(),
        &e,
    );
    let now = plant.outputs().unwrap();
    assert_eq!(now, fresh);
    assert_ne!(now.transom_offset, before.transom_offset);
}
