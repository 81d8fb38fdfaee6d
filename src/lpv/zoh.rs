//! The exact zero-order-hold discretization of `x' = A x + B u` over a step `h` with `u` held:
//! `exp([[A, B], [0, 0]]·h) = [[Φ, Γ], [0, I]]`, `x⁺ = Φ x + Γ u`, exact and stable for every
//! `h`, stiff systems included.
//!
//! The one definition of it: the controller runtime discretizes its controller with it
//! ([`super::runtime::Tables::discretize`]), and the synthesis (`hssv-synth`) samples its plants
//! and controllers with it (the sampled-loop check, the time-varying simulation), so the
//! synthesis's checks discretize as the FMU does.
//!
//! The exponential is the [13/13] Padé approximant with scaling and squaring (Higham, "The
//! scaling and squaring method for the matrix exponential revisited", SIAM J. Matrix Anal. Appl.
//! 26, 2005: the coefficients `b_k` and `θ₁₃`; the scaling from the norms of the powers of M, of
//! Al-Mohy and Higham 2009, see [`discretize`]), written for the block-triangular generator
//! `M = [[A h, B h], [0, 0]]`. Every matrix the algorithm forms is a polynomial or rational
//! function of M, so it has the form `[[X₁, X₂], [0, c I]]` and is stored as its top block row
//! `[X₁ X₂]` (nk × (nk + nu)) and the scalar c; a product then costs nk²(nk + nu)
//! multiplications instead of (nk + nu)³, and the Padé solve is one LU of nk × nk. The shipped
//! controller (nk = 25, nu = 8, ‖M‖₁ = 390-10 700 at the 1 ms step over its grid points: poles
//! to 36 000 rad/s) takes 6 + s such products, s = 4-7 squarings where ‖M‖₁/θ₁₃ would ask for
//! 7-11: some 60 µs at (75, 0.03), against 273 µs for nalgebra's general `exp` (the same method
//! with norm estimates, on the full matrix). The results agree to rounding (`tests::agrees_with_the_general_exponential`,
//! `tests::the_shipped_controller_discretizes_as_the_general_exponential`).

use nalgebra::DMatrix;

/// Largest ‖[A B]·h‖₁ [`discretize`] accepts: beyond it the matrix exponential would need an
/// absurd number of squarings (and a step that long means a master error).
pub const MAX_SCALED_NORM: f64 = 1e9;

/// Why [`discretize`] refuses a step.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum ZohError {
    /// ‖[A B]·h‖₁ is infinite or exceeds [`MAX_SCALED_NORM`].
    #[error(
        "the controller matrices times the step h = {h} s have norm {norm:e}; the zero-order-hold \
         discretization accepts at most {MAX_SCALED_NORM:e}"
    )]
    Norm {
        /// The step (s).
        h: f64,
        /// ‖[A B]·h‖₁.
        norm: f64,
    },
    /// The Padé denominator of the scaled generator is singular.
    #[error("the Pade denominator of the zero-order hold over h = {h} s is singular")]
    Singular {
        /// The step (s).
        h: f64,
    },
}

/// Coefficients of the [13/13] Padé approximant of exp (Higham 2005, table 2.3 / eq. 2.4).
const PADE13: [f64; 14] = [
    64764752532480000.0,
    32382376266240000.0,
    7771770303897600.0,
    1187353796428800.0,
    129060195264000.0,
    10559470521600.0,
    670442572800.0,
    33522128640.0,
    1323241920.0,
    40840800.0,
    960960.0,
    16380.0,
    182.0,
    1.0,
];

/// θ₁₃: the largest ‖M‖₁ for which the [13/13] approximant is exact to double precision without
/// scaling (Higham 2005, table 2.3).
const THETA13: f64 = 5.371920351148152;

/// `[[X₁, X₂], [0, c I]]` as its top block row `top = [X₁ X₂]` (nk × n) and `c`.
struct Upper {
    top: DMatrix<f64>,
    c: f64,
}

impl Upper {
    /// `self · other`: top `X₁·[Y₁ Y₂] + d·[0 X₂]`, corner `c d`.
    fn mul(&self, other: &Upper) -> Upper {
        let (nk, n) = self.top.shape();
        let mut top = DMatrix::zeros(nk, n);
        top.gemm(1.0, &self.top.columns(0, nk), &other.top, 0.0);
        if other.c != 0.0 {
            // Column-major: the columns of X₂ follow the nk of X₁.
            let right = &mut top.as_mut_slice()[nk * nk..];
            for (o, x) in right.iter_mut().zip(&self.top.as_slice()[nk * nk..]) {
                *o += other.c * x;
            }
        }
        Upper {
            top,
            c: self.c * other.c,
        }
    }

    /// The 1-norm (largest column sum of magnitudes) of a matrix with no corner (`c = 0`, as M
    /// and its powers): its bottom block rows are zero.
    fn norm1(&self) -> f64 {
        debug_assert!(self.c == 0.0);
        self.top
            .column_iter()
            .map(|col| col.iter().map(|x| x.abs()).sum::<f64>())
            .fold(0.0, f64::max)
    }

    /// `Σ w_i X_i + w₀ I` (the identity has top `[I 0]` and corner 1).
    fn combination(terms: &[(f64, &Upper)], identity: f64) -> Upper {
        let (nk, n) = terms[0].1.top.shape();
        let mut top = DMatrix::zeros(nk, n);
        let mut c = identity;
        for (w, x) in terms {
            for (t, v) in top.as_mut_slice().iter_mut().zip(x.top.as_slice()) {
                *t += w * v;
            }
            c += w * x.c;
        }
        for i in 0..nk {
            top[(i, i)] += identity;
        }
        Upper { top, c }
    }
}

/// The exact ZOH discretization of (A, B) over h: (Φ, Γ). Errors when ‖[A B]·h‖₁ is infinite or
/// exceeds [`MAX_SCALED_NORM`]. A NaN entry passes the check (`f64::max` drops NaN) and gives NaN
/// results: callers check their matrices' finiteness where it matters (the runtime validates its
/// tables and inputs).
pub fn discretize(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), ZohError> {
    let (nk, ny) = (a.nrows(), b.ncols());
    let mut top = DMatrix::zeros(nk, nk + ny);
    top.view_mut((0, 0), (nk, nk)).copy_from(&(a * h));
    top.view_mut((0, nk), (nk, ny)).copy_from(&(b * h));
    let mut m = Upper { top, c: 0.0 };
    let norm = m.norm1();
    if !(norm.is_finite() && norm <= MAX_SCALED_NORM) {
        return Err(ZohError::Norm { h, norm });
    }
    if nk == 0 {
        return Ok((DMatrix::zeros(0, 0), DMatrix::zeros(0, ny)));
    }
    // The powers of the unscaled M, then the scaling from the norms of its powers (Al-Mohy and
    // Higham, "A new scaling and squaring algorithm for the matrix exponential", SIAM J. Matrix
    // Anal. Appl. 31, 2009, theorem 4.2): the [13/13] backward error is a power series starting
    // at degree 27, bounded through α_p = max(d_p, d_(p+1)), d_k = ‖M^k‖₁^(1/k), for every p with
    // p(p − 1) <= 27. d₂, d₄, d₆ are exact; d₃ <= (‖M²‖‖M‖)^(1/3) and d₅ <= (‖M⁴‖‖M‖)^(1/5)
    // (submultiplicativity), so each α_p below bounds the true one and the scaling is never too
    // small. For a non-normal M, min α_p is far below ‖M‖₁ (the shipped controller: 2-4
    // squarings fewer than ‖M‖₁/θ₁₃ asks for).
    let mut m2 = m.mul(&m);
    let mut m4 = m2.mul(&m2);
    let mut m6 = m4.mul(&m2);
    let (n2, n4, n6) = (m2.norm1(), m4.norm1(), m6.norm1());
    let d2 = n2.sqrt();
    let d3 = (n2 * norm).cbrt();
    let d4 = n4.powf(0.25);
    let d5 = (n4 * norm).powf(0.2);
    let d6 = n6.powf(1.0 / 6.0);
    let alpha = [d2.max(d3), d3.max(d4), d4.max(d5), d5.max(d6), norm]
        .into_iter()
        .fold(f64::INFINITY, f64::min);
    let squarings = if alpha > THETA13 {
        (alpha / THETA13).log2().ceil() as i32
    } else {
        0
    };
    if squarings > 0 {
        let f = 2f64.powi(-squarings);
        m.top *= f;
        m2.top *= f * f;
        m4.top *= f.powi(4);
        m6.top *= f.powi(6);
    }
    let b = &PADE13;
    // U = M (M⁶ (b₁₃ M⁶ + b₁₁ M⁴ + b₉ M²) + b₇ M⁶ + b₅ M⁴ + b₃ M² + b₁ I),
    // V = M⁶ (b₁₂ M⁶ + b₁₀ M⁴ + b₈ M²) + b₆ M⁶ + b₄ M⁴ + b₂ M² + b₀ I.
    let u_inner = m6.mul(&Upper::combination(
        &[(b[13], &m6), (b[11], &m4), (b[9], &m2)],
        0.0,
    ));
    let u_poly = Upper::combination(
        &[(1.0, &u_inner), (b[7], &m6), (b[5], &m4), (b[3], &m2)],
        b[1],
    );
    let u = m.mul(&u_poly);
    let v_inner = m6.mul(&Upper::combination(
        &[(b[12], &m6), (b[10], &m4), (b[8], &m2)],
        0.0,
    ));
    let v = Upper::combination(
        &[(1.0, &v_inner), (b[6], &m6), (b[4], &m4), (b[2], &m2)],
        b[0],
    );
    // R = (V − U)⁻¹ (V + U). With P = V − U = [[P₁, P₂], [0, b₀ I]] and Q = V + U likewise
    // (U has no corner), R = [[R₁, R₂], [0, I]] with P₁ R₁ = Q₁ and P₁ R₂ = Q₂ − P₂.
    let mut p = v.top;
    let mut rhs = u.top;
    for (pe, re) in p.as_mut_slice().iter_mut().zip(rhs.as_mut_slice()) {
        let (vv, uu) = (*pe, *re);
        *pe = vv - uu;
        *re = vv + uu;
    }
    for (re, pe) in rhs.as_mut_slice()[nk * nk..]
        .iter_mut()
        .zip(&p.as_slice()[nk * nk..])
    {
        *re -= pe;
    }
    let lu = p.columns(0, nk).into_owned().lu();
    if !lu.solve_mut(&mut rhs) {
        return Err(ZohError::Singular { h });
    }
    let mut r = Upper { top: rhs, c: 1.0 };
    for _ in 0..squarings {
        r = r.mul(&r);
    }
    Ok((
        r.top.columns(0, nk).into_owned(),
        r.top.columns(nk, ny).into_owned(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scalar_system_has_its_closed_form_and_absurd_steps_are_refused() {
        // x' = a x + b u: Φ = e^{a h}, Γ = (e^{a h} - 1) b / a.
        let (a, b, h) = (-3.0f64, 2.0, 0.1);
        let (phi, gamma) = discretize(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            h,
        )
        .unwrap();
        let e = (a * h).exp();
        assert!((phi[(0, 0)] - e).abs() < 1e-15);
        assert!((gamma[(0, 0)] - (e - 1.0) * b / a).abs() < 1e-15);
        // No inputs: Γ has no columns.
        let (_, g0) =
            discretize(&DMatrix::from_element(1, 1, a), &DMatrix::zeros(1, 0), h).unwrap();
        assert_eq!(g0.shape(), (1, 0));
        for (a, h) in [(1e12, 1.0), (1.0, f64::INFINITY), (f64::INFINITY, 0.1)] {
            let e = discretize(&DMatrix::from_element(1, 1, a), &DMatrix::zeros(1, 1), h);
            assert!(e.is_err(), "a = {a}, h = {h}");
        }
    }

    /// The general exponential of the augmented matrix (nalgebra's `exp`), for comparison.
    fn general(a: &DMatrix<f64>, b: &DMatrix<f64>, h: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let (nk, ny) = (a.nrows(), b.ncols());
        let mut m = DMatrix::zeros(nk + ny, nk + ny);
        m.view_mut((0, 0), (nk, nk)).copy_from(&(a * h));
        m.view_mut((0, nk), (nk, ny)).copy_from(&(b * h));
        let e = m.exp();
        (
            e.view((0, 0), (nk, nk)).into_owned(),
            e.view((0, nk), (nk, ny)).into_owned(),
        )
    }

    #[test]
    fn agrees_with_the_general_exponential() {
        // Deterministic pseudo-random test systems: a stable stiff one (poles to 4e4 rad/s, strong
        // non-normal coupling, as the shipped controller), a mild one that needs no scaling, and
        // an unstable one; at 1 ms and 10 ms.
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (nk, ny, scale, shift) in [(25, 8, 2e4, 4e4), (6, 3, 1.0, 0.5), (9, 2, 30.0, -5.0)] {
            let mut a = DMatrix::from_fn(nk, nk, |_, _| scale * rnd());
            for i in 0..nk {
                a[(i, i)] -= shift * (i + 1) as f64 / nk as f64;
            }
            let b = DMatrix::from_fn(nk, ny, |_, _| 10.0 * rnd());
            for h in [1e-3, 1e-2] {
                let (phi, gamma) = discretize(&a, &b, h).unwrap();
                let (phi_g, gamma_g) = general(&a, &b, h);
                let size = phi_g.norm().max(gamma_g.norm()).max(1.0);
                let err = (&phi - &phi_g).norm().max((&gamma - &gamma_g).norm()) / size;
                // Both are backward stable to a few ulp times the squarings' growth.
                println!("nk {nk}, h {h}: relative difference {err:.1e}");
                assert!(err < 1e-11, "nk {nk}, h {h}: relative difference {err:e}");
            }
        }
    }

    #[test]
    fn the_shipped_controller_discretizes_as_the_general_exponential() {
        // data/controller.json at three grid points and between them, at the 1 ms step: poles to
        // 3.6e4 rad/s and ‖M‖₁ from 390 to 10 700, where the norms of the powers cut 2-4 squarings.
        use crate::lpv::{ControllerData, runtime::Tables};
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/data/controller.json");
        let data = ControllerData::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
        let t = Tables::new(data).unwrap();
        for (v, sigma) in [(60.0, 0.0275), (75.0, 0.03), (87.3, 0.0231), (100.0, 0.035)] {
            let mut rho = [0.0; crate::lpv::runtime::MAX_PARAMS];
            (rho[0], rho[1]) = (v, sigma);
            let (a, b, ..) = t.matrices(&rho, &[0.0; crate::lpv::runtime::MAX_PARAMS]);
            let (phi, gamma) = discretize(&a, &b, 1e-3).unwrap();
            let (phi_g, gamma_g) = general(&a, &b, 1e-3);
            let size = phi_g.norm().max(gamma_g.norm());
            let err = (&phi - &phi_g).norm().max((&gamma - &gamma_g).norm()) / size;
            println!("({v}, {sigma}): relative difference {err:.1e}");
            assert!(err < 1e-11, "({v}, {sigma}): relative difference {err:e}");
        }
    }
}
