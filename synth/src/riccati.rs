//! The optimal state-feedback H-infinity level at one frozen point by Riccati bisection
//! (docs/synthesis.md 1.6): the same quantity as the state-feedback LMI's stage 1 with a constant
//! X, found without an SDP.
//!
//! The stage-1 LMI of [`crate::lpvsf`] at one point reads, with `g = 1/gamma`,
//!
//! ```text
//! [ Ah X + X Ah' - B2 B2'   X C11'   g Bh  ]
//! [ C11 X                   -I       g D   ]  < 0,   X > 0,
//! [ g Bh'                   g D'     -I    ]
//! ```
//!
//! (`Ah`, `Bh`, `C11`, `D = D11` rows not reached by the control, in the normalized plant). Its
//! lower-right block is negative definite iff `g ||D|| < 1`; then, with
//! `N = [I, -g D; -g D', I]^-1`, the Schur complement is the Riccati inequality
//! `At X + X At' + X Q X + R < 0` with `At = Ah + g Bh N21 C11`, `Q = C11' N11 C11` and
//! `R = g^2 Bh N22 Bh' - B2 B2'`, and in `P = X^-1` the H-infinity Riccati inequality
//! `P At + At' P + Q + P R P < 0`. It has a solution `P > 0` iff the Hamiltonian
//! `H = [At, R; -Q, -At']` has no eigenvalue on the imaginary axis and the stabilizing solution of
//! the Riccati equation is positive semidefinite (the standard state-feedback result; a
//! semidefinite solution is perturbed into a strict one). Feasibility is monotone in `g`, so
//! bisection finds gamma*.
//!
//! The stabilizing solution comes from the matrix sign function of `H` (Newton's iteration with
//! determinant scaling): the stable invariant subspace is the kernel of `sign(H) + I`, spanned by
//! `[I; P]`. Only gamma* is taken from here: the design itself is still the LMI's back-off stage,
//! whose a-posteriori eigenvalue check certifies it.

use nalgebra::DMatrix;

/// The data of the stage-1 LMI at one point (normalized plant, see the module docs).
#[derive(Debug, Clone)]
pub struct SfLmiData {
    /// `Ah = A - B2 C12` (n x n).
    pub ahat: DMatrix<f64>,
    /// `Bh = B1 - B2 D11_2` (n x nd).
    pub bhat: DMatrix<f64>,
    /// `B2` (n x nu), normalized.
    pub b2: DMatrix<f64>,
    /// `C11` (e1 x n): the error rows the control does not reach.
    pub c11: DMatrix<f64>,
    /// `D11_1` (e1 x nd).
    pub d: DMatrix<f64>,
}

/// The outcome of the bisection.
#[derive(Debug, Clone, Copy)]
pub struct Bisection {
    /// The smallest gamma found feasible.
    pub gamma: f64,
    /// The largest gamma found infeasible (the optimum lies in `(lower, gamma]`).
    pub lower: f64,
    /// Feasibility tests made.
    pub tests: u32,
}

/// Whether the Riccati inequality of the module docs has a solution `P > 0` at `g = 1/gamma`.
pub fn feasible(m: &SfLmiData, g: f64) -> bool {
    let (n, e1, nd) = (m.ahat.nrows(), m.c11.nrows(), m.bhat.ncols());
    let dn = if e1 > 0 && nd > 0 { m.d.norm() } else { 0.0 };
    // ||D||_2 <= ||D||_F: a cheap sufficient test first, the exact one when it fails.
    if g * dn >= 1.0 && g * m.d.singular_values().max() >= 1.0 {
        return false;
    }
    let k = e1 + nd;
    let mut mm = DMatrix::<f64>::identity(k, k);
    mm.view_mut((0, e1), (e1, nd)).copy_from(&(-g * &m.d));
    mm.view_mut((e1, 0), (nd, e1))
        .copy_from(&(-g * m.d.transpose()));
    let Some(nn) = mm.try_inverse() else {
        return false;
    };
    let n11 = nn.view((0, 0), (e1, e1)).into_owned();
    let n21 = nn.view((e1, 0), (nd, e1)).into_owned();
    let n22 = nn.view((e1, e1), (nd, nd)).into_owned();
    let at = &m.ahat + g * &m.bhat * &n21 * &m.c11;
    let q = m.c11.transpose() * &n11 * &m.c11;
    let r = g * g * &m.bhat * &n22 * m.bhat.transpose() - &m.b2 * m.b2.transpose();
    let mut h = DMatrix::<f64>::zeros(2 * n, 2 * n);
    h.view_mut((0, 0), (n, n)).copy_from(&at);
    h.view_mut((0, n), (n, n)).copy_from(&r);
    h.view_mut((n, 0), (n, n)).copy_from(&(-&q));
    h.view_mut((n, n), (n, n)).copy_from(&(-at.transpose()));
    // Eigenvalues on (or numerically at) the imaginary axis: no stabilizing solution.
    let scale = h.abs().max().max(1e-300);
    let eig = h.complex_eigenvalues();
    if eig
        .iter()
        .any(|l| !l.re.is_finite() || l.re.abs() <= 1e-9 * scale)
    {
        return false;
    }
    let Some(w) = sign(&h) else {
        return false;
    };
    // [W12; W22 + I] P = -[W11 + I; W21].
    let mut lhs = DMatrix::<f64>::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&w.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(w.view((n, n), (n, n)) + DMatrix::<f64>::identity(n, n)));
    let mut rhs = DMatrix::<f64>::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(w.view((0, 0), (n, n)) + DMatrix::<f64>::identity(n, n))));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-w.view((n, 0), (n, n))));
    let Ok(p) = lhs.svd(true, true).solve(&rhs, 1e-12) else {
        return false;
    };
    if p.iter().any(|v| !v.is_finite()) {
        return false;
    }
    let p = (&p + p.transpose()) * 0.5;
    let pmax = p.abs().max().max(1e-300);
    p.symmetric_eigenvalues().min() >= -1e-9 * pmax
}

/// The matrix sign function by Newton's iteration with determinant scaling; `None` when it does
/// not converge (eigenvalues near the imaginary axis) or a step is singular.
fn sign(h: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let m = h.nrows() as f64;
    let mut z = h.clone();
    for _ in 0..100 {
        let lu = z.clone().lu();
        let det = lu.determinant();
        let zi = lu.try_inverse()?;
        let c = if det.is_finite() && det != 0.0 {
            det.abs().powf(-1.0 / m)
        } else {
            1.0
        };
        let next = (&z * c + zi / c) * 0.5;
        let change = (&next - &z).abs().max();
        let size = next.abs().max();
        z = next;
        if !(change.is_finite() && size.is_finite()) {
            return None;
        }
        if change <= 1e-12 * size {
            return Some(z);
        }
    }
    None
}

/// gamma* to the relative accuracy `rel`: the smallest feasible gamma of a bracket that starts
/// at `||D||` (nothing below it is feasible) and doubles from 1 until feasible (up to `gamma_max`).
/// `None` when no gamma up to `gamma_max` is feasible.
pub fn gamma_star(m: &SfLmiData, rel: f64, gamma_max: f64) -> Option<Bisection> {
    let mut tests = 0;
    let mut test = |gamma: f64| {
        tests += 1;
        feasible(m, 1.0 / gamma)
    };
    let d_norm = if m.d.nrows() > 0 && m.d.ncols() > 0 {
        m.d.singular_values().max()
    } else {
        0.0
    };
    let mut lo = d_norm.max(1e-9);
    let mut hi = lo.max(1.0);
    while !test(hi) {
        lo = hi;
        hi *= 2.0;
        if hi > gamma_max {
            return None;
        }
    }
    while hi > lo * (1.0 + rel) {
        let mid = (lo * hi).sqrt();
        if test(mid) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    Some(Bisection {
        gamma: hi,
        lower: lo,
        tests,
    })
}
