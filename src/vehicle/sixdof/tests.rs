//! Tests of the 6-DOF plant. Every reference number cites its source: hssv-model sections and the
//! V-numbers of its section 5 (COMPUTED values unless said otherwise); tolerances follow
//! interfaces.md 7 (pitch-plane reduction: 1e-3 relative, 1e-3 1/s absolute at zero).

use super::cavity::{self, CavityMode, CavitySection, profile};
use super::forces::{self, PlaningInputs, Wrench};
use super::linearize::{LINEAR_OUTPUTS, linearize_with_step};
use super::params::{CavitatorModel, PlantParams};
use super::plant::{IDX_ACT, NX, Plant, PlantInputs, Vehicle, rigid_rhs, transom_query};
use super::rigid_body::{MassProperties, rigid_body_derivatives};
use super::{linearize, linearize_grid, trim};
use crate::integrate::rk4_step;
use nalgebra::{Complex, DMatrix, Matrix3, Vector3};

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

/// Eigenvalue `e` matches the target within 1e-3 relative (1e-3 absolute at zero), interfaces.md 7.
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
// Parameters, mass properties, calibration (hssv-model 1.2, 2.2, 2.4; V3)

#[test]
fn mass_properties_match_v3() {
    let d = PlantParams::default().derive().unwrap();
    // V3 (COMPUTED, rho = 1000): m = 22.700 kg, x_g = 1.0929 m, I_cg = 3.956 kg m^2; hssv-model
    // 1.2: I_xx = 0.02762 kg m^2.
    assert!(rel(d.mass, 22.700) < 1e-4, "m = {}", d.mass);
    assert!(rel(d.x_g, 1.0929) < 1e-4, "x_g = {}", d.x_g);
    assert!(rel(d.i_cg, 3.956) < 2e-4, "I_cg = {}", d.i_cg);
    assert!(rel(d.i_xx, 0.02762) < 2e-4, "I_xx = {}", d.i_xx);
    // I_nose = I_cg + m x_g^2 = 31.068 (V3).
    assert!(rel(d.i_cg + d.mass * d.x_g * d.x_g, 31.068) < 1e-4);
    // Positions (hssv-model 2.2, normative).
    assert!(rel(d.r_t[0], -0.7071) < 1e-4);
}

#[test]
fn fin_lift_slope_calibration_matches_2_4() {
    // hssv-model 2.4 (normative calibration, COMPUTED): s_w,trim = 0.062225 m, eta = 0.6124,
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
    // A calibration sigma at which the cavity closes ahead of the transom (hssv-model 1.4:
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
    // hssv-model 1.4 validity: no profile at sigma = 0.04.
    assert_eq!(profile(&p, 1.8, 0.04).unwrap_err().quantity, "sigma");
}

// ---------------------------------------------------------------------------------------------
// Trim and the pitch-plane reduction (V13, interfaces.md 4)

#[test]
fn trim_benchmark_lift_matches_v13() {
    let t = trim(&PlantParams::default(), 75.0, 0.03).unwrap();
    let u = t.inputs;
    // V13 / hssv-model 1.7: delta_f1 = -delta_f3 = 0.09933, delta_c,p = 0.03214, to 1e-3
    // (interfaces.md 7). Measured: 0.099330, 0.032135 (the spec's five digits, rounded).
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
    // hssv-model 2.7 / 2.3: thrust = axial drag 1/2 rho V^2 pi R_n^2 C_x0 (1+sigma) = 2722.45 N.
    assert!(rel(u.thrust, 2722.45) < 1e-5, "thrust = {}", u.thrust);
    assert!(t.residual <= 1e-9);
    // hssv-model 2.4: trim immersion 0.6124.
    assert!(rel(t.fin_immersion, 0.6124) < 1e-4);
}

#[test]
fn trim_immersion_over_sigma_matches_3() {
    // hssv-model 3 (COMPUTED): 0.284 at 0.020, 0.434 at 0.025, 0.612 at 0.030, 0.864 at 0.035.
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

/// The (z, theta, w, q) block with speed held (u and x_n columns dropped), hssv-model 2.3.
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
    // Rudder: delta_f2 = -delta_f4 (hssv-model 2.4).
    let (a, b, c, d) = yaw_plane(&l, &[("delta_f2", 1.0), ("delta_f4", -1.0)]);
    let z = siso_zeros(&a, &b, &c, d);
    // V10 (COMPUTED from hssv-model 1.3): {-45.36, +27.31} 1/s.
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
