//! Independent analysis, free of LMIs and of the SDP solver: stability, the H-infinity norm by a
//! Boyd-Balakrishnan Hamiltonian iteration whose axis crossings are confirmed by evaluating
//! `sigma_max(G(jw))` (docs/synthesis.md 7.3 lesson), a Kronecker Lyapunov solver, closed-loop
//! interconnection, and zero-order-hold simulation (the controller FMU's [`hssv::lpv::zoh`]).

use hssv::lpv::zoh::{ZohError, discretize};
use nalgebra::{Complex, DMatrix, DVector};

/// A continuous-time state-space system `(A, B, C, D)`.
#[derive(Debug, Clone, PartialEq)]
pub struct Ss {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// Input matrix.
    pub b: DMatrix<f64>,
    /// Output matrix.
    pub c: DMatrix<f64>,
    /// Feedthrough.
    pub d: DMatrix<f64>,
}

/// Eigenvalues by nalgebra's real Schur form with a bounded iteration count (the unbounded
/// default can spin on stiff, badly scaled matrices); `None` when it does not converge.
///
/// The matrix is first Osborne-balanced; if the QR iteration stalls, faer's eigenvalue routine is
/// tried, then nalgebra again after fixed orthogonal similarity transforms (same spectrum,
/// different iteration path).
pub fn eigenvalues(a: &DMatrix<f64>) -> Option<Vec<Complex<f64>>> {
    let n = a.nrows();
    let t = balance_diag(a);
    let ab = DMatrix::from_fn(n, n, |i, j| a[(i, j)] * t[j] / t[i]);
    if let Some(s) = ab.clone().try_schur(1e-14, 500 * n.max(10)) {
        return Some(s.complex_eigenvalues().iter().copied().collect());
    }
    // faer's real Schur form (aggressive early deflation) where nalgebra's stalls.
    let fm = faer::Mat::<f64>::from_fn(n, n, |i, j| ab[(i, j)]);
    if let Ok(ev) = fm.eigenvalues_from_real()
        && ev.iter().all(|c| c.re.is_finite() && c.im.is_finite())
    {
        return Some(ev.iter().map(|c| Complex::new(c.re, c.im)).collect());
    }
    for attempt in 1..4 {
        let r = DMatrix::from_fn(n, n, |i, j| {
            ((1 + i * 31 + j * 17 + attempt * 7) as f64 * 0.618).sin()
        });
        let q = r.qr().q();
        let m = q.transpose() * &ab * q;
        if let Some(s) = m.try_schur(1e-14, 500 * n.max(10)) {
            return Some(s.complex_eigenvalues().iter().copied().collect());
        }
    }
    None
}

/// Largest real part of the eigenvalues of `a` (`-inf` for an empty matrix, `+inf` when the
/// eigenvalue iteration fails: then stability is not established).
pub fn spectral_abscissa(a: &DMatrix<f64>) -> f64 {
    if a.is_empty() {
        return f64::NEG_INFINITY;
    }
    eigenvalues(a).map_or(f64::INFINITY, |e| {
        e.iter().fold(f64::NEG_INFINITY, |m, l| m.max(l.re))
    })
}

/// Solves `A' P + P A + Q = 0` by the Kronecker form (small `n` only).
pub fn lyapunov(a: &DMatrix<f64>, q: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = a.nrows();
    let i = DMatrix::<f64>::identity(n, n);
    let at = a.transpose();
    // vec(A'P) = (I ⊗ A') vec P, vec(P A) = (A' ⊗ I) vec P (column-major vec).
    let k = i.kronecker(&at) + at.kronecker(&i);
    let rhs = DVector::from_iterator(n * n, q.iter().map(|v| -v));
    let p = k.lu().solve(&rhs)?;
    let p = DMatrix::from_column_slice(n, n, p.as_slice());
    Some((&p + p.transpose()) * 0.5)
}

/// Osborne balancing of a square matrix: a diagonal `t` (powers of 2 not enforced) with
/// `T^{-1} A T` balanced in row/column 2-norms; returns `t`.
pub fn balance_diag(a: &DMatrix<f64>) -> DVector<f64> {
    let n = a.nrows();
    let mut t = DVector::from_element(n, 1.0);
    for _ in 0..50 {
        let mut converged = true;
        for i in 0..n {
            let (mut r, mut c) = (0.0, 0.0);
            for j in 0..n {
                if j != i {
                    // entry (T^{-1} A T)_ij = a_ij t_j / t_i
                    r += (a[(i, j)] * t[j] / t[i]).powi(2);
                    c += (a[(j, i)] * t[i] / t[j]).powi(2);
                }
            }
            if r > 0.0 && c > 0.0 {
                let f = (r / c).powf(0.25);
                if !(0.95..=1.05).contains(&f) {
                    converged = false;
                }
                t[i] *= f.clamp(1e-4, 1e4);
            }
        }
        if converged {
            break;
        }
    }
    t
}

impl Ss {
    /// Number of states.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }

    /// The same transfer function in state coordinates balanced by [`balance_diag`].
    pub fn balanced(&self) -> Ss {
        let t = balance_diag(&self.a);
        let n = self.n();
        Ss {
            a: DMatrix::from_fn(n, n, |i, j| self.a[(i, j)] * t[j] / t[i]),
            b: DMatrix::from_fn(n, self.b.ncols(), |i, j| self.b[(i, j)] / t[i]),
            c: DMatrix::from_fn(self.c.nrows(), n, |i, j| self.c[(i, j)] * t[j]),
            d: self.d.clone(),
        }
    }

    /// `G(jw)`.
    pub fn freqresp(&self, w: f64) -> DMatrix<Complex<f64>> {
        let n = self.n();
        let cm = |m: &DMatrix<f64>| m.map(|v| Complex::new(v, 0.0));
        let mut m = cm(&self.a).map(|v| -v);
        for i in 0..n {
            m[(i, i)] += Complex::new(0.0, w);
        }
        let x = m.lu().solve(&cm(&self.b)).unwrap_or_else(|| {
            DMatrix::from_element(n, self.b.ncols(), Complex::new(f64::INFINITY, 0.0))
        });
        cm(&self.c) * x + cm(&self.d)
    }

    /// `sigma_max(G(jw))`.
    pub fn sigma_max(&self, w: f64) -> f64 {
        let g = self.freqresp(w);
        if g.is_empty() {
            return 0.0;
        }
        if g.iter().any(|z| !z.re.is_finite() || !z.im.is_finite()) {
            return f64::INFINITY;
        }
        g.singular_values().max()
    }
}

/// The result of [`hinf_norm`].
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct HinfNorm {
    /// The norm (the confirmed lower bound; the upper bound is within the relative tolerance).
    pub value: f64,
    /// A frequency where it is attained \[rad/s\] (0 for the static term / DC).
    pub freq: f64,
    /// Upper bound at termination.
    pub upper: f64,
    /// Spectral abscissa of `A`.
    pub abscissa: f64,
}

/// H-infinity norm of a stable system; `value = inf` when `A` is not Hurwitz.
///
/// Boyd-Balakrishnan: at a level `g` slightly above the current lower bound, the imaginary-axis
/// eigenvalues of the Hamiltonian
/// `[A + B R^-1 D'C, B R^-1 B'; -C'(I + D R^-1 D')C, -(A + B R^-1 D'C)']`, `R = g^2 I - D'D`,
/// are the frequencies where `g` is a singular value. Candidates (eigenvalues near the axis) are
/// *confirmed* by evaluating `sigma_max` at them and at their midpoints; the lower bound only ever
/// rises to evaluated values, so a false candidate cannot inflate the norm. No confirmed crossing
/// ends the iteration with upper bound `g`. The system is first balanced (same transfer function),
/// and the initial lower bound includes a log sweep from 1e-3 to 1e5 rad/s and the pole magnitudes.
pub fn hinf_norm(sys: &Ss, rel_tol: f64) -> HinfNorm {
    let sys = sys.balanced();
    let sys = &sys;
    let abscissa = spectral_abscissa(&sys.a);
    if abscissa >= 0.0 {
        return HinfNorm {
            value: f64::INFINITY,
            freq: f64::NAN,
            upper: f64::INFINITY,
            abscissa,
        };
    }
    let n = sys.n();
    let (nu, ny) = (sys.b.ncols(), sys.c.nrows());
    let mut lb = if sys.d.is_empty() {
        0.0
    } else {
        sys.d.singular_values().max()
    };
    let mut wpk = f64::INFINITY;
    let consider = |w: f64, lb: &mut f64, wpk: &mut f64| {
        let s = sys.sigma_max(w);
        if s > *lb {
            *lb = s;
            *wpk = w;
        }
    };
    consider(0.0, &mut lb, &mut wpk);
    for k in 0..=80 {
        consider(10f64.powf(-3.0 + 8.0 * k as f64 / 80.0), &mut lb, &mut wpk);
    }
    for l in eigenvalues(&sys.a).unwrap_or_default().iter() {
        consider(l.norm(), &mut lb, &mut wpk);
        consider(l.im.abs(), &mut lb, &mut wpk);
    }
    if lb == 0.0 {
        return HinfNorm {
            value: 0.0,
            freq: 0.0,
            upper: 0.0,
            abscissa,
        };
    }
    let mut upper = f64::INFINITY;
    for _ in 0..60 {
        let g = lb * (1.0 + 2.0 * rel_tol);
        let r = DMatrix::<f64>::identity(nu, nu) * (g * g) - sys.d.transpose() * &sys.d;
        let Some(ri) = r.clone().try_inverse() else {
            break;
        };
        let ae = &sys.a + &sys.b * &ri * sys.d.transpose() * &sys.c;
        let mut h = DMatrix::zeros(2 * n, 2 * n);
        h.view_mut((0, 0), (n, n)).copy_from(&ae);
        h.view_mut((0, n), (n, n))
            .copy_from(&(&sys.b * &ri * sys.b.transpose()));
        let q = DMatrix::<f64>::identity(ny, ny) + &sys.d * &ri * sys.d.transpose();
        h.view_mut((n, 0), (n, n))
            .copy_from(&(-(sys.c.transpose() * q * &sys.c)));
        h.view_mut((n, n), (n, n)).copy_from(&(-ae.transpose()));
        let hn = h.abs().max().max(1.0);
        let Some(eh) = eigenvalues(&h) else {
            // No Hamiltonian spectrum: report the confirmed lower bound, upper bound unknown.
            break;
        };
        let mut cand: Vec<f64> = eh
            .iter()
            .filter(|l| l.im >= 0.0 && l.re.abs() <= 1e-6 * (hn.sqrt() + l.norm()))
            .map(|l| l.im)
            .collect();
        cand.sort_by(f64::total_cmp);
        let mut tests = cand.clone();
        for w in cand.windows(2) {
            tests.push(0.5 * (w[0] + w[1]));
        }
        let before = lb;
        for &w in &tests {
            consider(w, &mut lb, &mut wpk);
        }
        if lb <= g {
            // No crossing confirmed by an evaluation above g.
            upper = g;
            break;
        }
        if lb <= before * (1.0 + 1e-12) {
            upper = g;
            break;
        }
    }
    HinfNorm {
        value: lb,
        freq: wpk,
        upper,
        abscissa,
    }
}

/// A generalized plant at one point, partitioned `d, u -> e, y` (D22 must be 0).
#[derive(Debug, Clone, PartialEq)]
pub struct GenPlant {
    /// State matrix.
    pub a: DMatrix<f64>,
    /// `[B1 B2]`.
    pub b: DMatrix<f64>,
    /// `[C1; C2]`.
    pub c: DMatrix<f64>,
    /// `[D11 D12; D21 D22]`.
    pub d: DMatrix<f64>,
    /// Number of exogenous inputs `d`.
    pub nd: usize,
    /// Number of controls `u`.
    pub nu: usize,
    /// Number of errors `e`.
    pub ne: usize,
    /// Number of measurements `y`.
    pub ny: usize,
}

impl GenPlant {
    /// States.
    pub fn n(&self) -> usize {
        self.a.nrows()
    }
    /// B1.
    pub fn b1(&self) -> DMatrix<f64> {
        self.b.columns(0, self.nd).into_owned()
    }
    /// B2.
    pub fn b2(&self) -> DMatrix<f64> {
        self.b.columns(self.nd, self.nu).into_owned()
    }
    /// C1.
    pub fn c1(&self) -> DMatrix<f64> {
        self.c.rows(0, self.ne).into_owned()
    }
    /// C2.
    pub fn c2(&self) -> DMatrix<f64> {
        self.c.rows(self.ne, self.ny).into_owned()
    }
    /// D11.
    pub fn d11(&self) -> DMatrix<f64> {
        self.d.view((0, 0), (self.ne, self.nd)).into_owned()
    }
    /// D12.
    pub fn d12(&self) -> DMatrix<f64> {
        self.d.view((0, self.nd), (self.ne, self.nu)).into_owned()
    }
    /// D21.
    pub fn d21(&self) -> DMatrix<f64> {
        self.d.view((self.ne, 0), (self.ny, self.nd)).into_owned()
    }
    /// D22.
    pub fn d22(&self) -> DMatrix<f64> {
        self.d
            .view((self.ne, self.nd), (self.ny, self.nu))
            .into_owned()
    }
    /// Assembles from the partitioned blocks.
    #[allow(clippy::too_many_arguments)]
    pub fn from_parts(
        a: DMatrix<f64>,
        b1: &DMatrix<f64>,
        b2: &DMatrix<f64>,
        c1: &DMatrix<f64>,
        c2: &DMatrix<f64>,
        d11: &DMatrix<f64>,
        d12: &DMatrix<f64>,
        d21: &DMatrix<f64>,
        d22: &DMatrix<f64>,
    ) -> GenPlant {
        let (nd, nu, ne, ny) = (b1.ncols(), b2.ncols(), c1.nrows(), c2.nrows());
        let n = a.nrows();
        let mut b = DMatrix::zeros(n, nd + nu);
        b.columns_mut(0, nd).copy_from(b1);
        b.columns_mut(nd, nu).copy_from(b2);
        let mut c = DMatrix::zeros(ne + ny, n);
        c.rows_mut(0, ne).copy_from(c1);
        c.rows_mut(ne, ny).copy_from(c2);
        let mut d = DMatrix::zeros(ne + ny, nd + nu);
        d.view_mut((0, 0), (ne, nd)).copy_from(d11);
        d.view_mut((0, nd), (ne, nu)).copy_from(d12);
        d.view_mut((ne, 0), (ny, nd)).copy_from(d21);
        d.view_mut((ne, nd), (ny, nu)).copy_from(d22);
        GenPlant {
            a,
            b,
            c,
            d,
            nd,
            nu,
            ne,
            ny,
        }
    }
}

/// A controller `x_K' = AK x_K + BK y, u = CK x_K + DK y`.
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    /// AK.
    pub ak: DMatrix<f64>,
    /// BK.
    pub bk: DMatrix<f64>,
    /// CK.
    pub ck: DMatrix<f64>,
    /// DK.
    pub dk: DMatrix<f64>,
}

/// The closed loop `d -> e` of `p` with `k` (requires D22 = 0).
pub fn closed_loop(p: &GenPlant, k: &Controller) -> Ss {
    assert!(
        p.d22().iter().all(|v| *v == 0.0),
        "closed_loop needs D22 = 0"
    );
    let (a, b1, b2, c1, c2) = (&p.a, p.b1(), p.b2(), p.c1(), p.c2());
    let (d11, d12, d21) = (p.d11(), p.d12(), p.d21());
    let (n, nk) = (p.n(), k.ak.nrows());
    let mut acl = DMatrix::zeros(n + nk, n + nk);
    acl.view_mut((0, 0), (n, n))
        .copy_from(&(a + &b2 * &k.dk * &c2));
    acl.view_mut((0, n), (n, nk)).copy_from(&(&b2 * &k.ck));
    acl.view_mut((n, 0), (nk, n)).copy_from(&(&k.bk * &c2));
    acl.view_mut((n, n), (nk, nk)).copy_from(&k.ak);
    let mut bcl = DMatrix::zeros(n + nk, p.nd);
    bcl.rows_mut(0, n).copy_from(&(&b1 + &b2 * &k.dk * &d21));
    bcl.rows_mut(n, nk).copy_from(&(&k.bk * &d21));
    let mut ccl = DMatrix::zeros(p.ne, n + nk);
    ccl.columns_mut(0, n).copy_from(&(&c1 + &d12 * &k.dk * &c2));
    ccl.columns_mut(n, nk).copy_from(&(&d12 * &k.ck));
    let dcl = &d11 + &d12 * &k.dk * &d21;
    Ss {
        a: acl,
        b: bcl,
        c: ccl,
        d: dcl,
    }
}

/// Spectral radius of the sampled loop of `p` (its `u -> y` part, `D22 = 0`) under `k` as the
/// co-simulation runs it with communication step `h` in Gauss-Seidel order (docs/fmi.md 1.7): the plant
/// steps over `[t, t + h]` with the command held, the controller then reads `y(t + h)`, steps its
/// exact zero-order-hold discretization (as the controller FMU does) and outputs the command the
/// plant holds over `[t + h, t + 2 h]`. With `z = (x_p, x_k)`:
/// `x_p+ = (Ad + Bd DK C) x_p + Bd CK x_k`, `x_k+ = Phi x_k + Gamma C x_p+`. Below 1: the sampled
/// loop is stable; the continuous analysis cannot see the step's delay. Both discretizations are
/// the controller FMU's ([`hssv::lpv::zoh::discretize`]); infinite when one of them is refused
/// (‖[A B] h‖ infinite or beyond [`hssv::lpv::zoh::MAX_SCALED_NORM`]) or the eigenvalues fail.
pub fn sampled_loop_radius(p: &GenPlant, k: &Controller, h: f64) -> f64 {
    sampled_loop_eigenvalues(p, k, h).map_or(f64::INFINITY, |ev| {
        ev.iter().map(|z| z.norm()).fold(0.0, f64::max)
    })
}

/// The eigenvalues of the sampled loop of [`sampled_loop_radius`] (`None` when a discretization is
/// refused or the eigenvalues fail): a mode `z` has the continuous rate `ln|z| / h` \[1/s\] and
/// the frequency `arg z / (2 pi h)` \[Hz\].
pub fn sampled_loop_eigenvalues(p: &GenPlant, k: &Controller, h: f64) -> Option<Vec<Complex<f64>>> {
    let (n, nk) = (p.n(), k.ak.nrows());
    let (c2, b2) = (p.c2(), p.b2());
    let (Ok((ad, bd)), Ok((phi, gam))) = (discretize(&p.a, &b2, h), discretize(&k.ak, &k.bk, h))
    else {
        return None;
    };
    let top_left = &ad + &bd * &k.dk * &c2;
    let top_right = &bd * &k.ck;
    let mut m = DMatrix::zeros(n + nk, n + nk);
    m.view_mut((n, 0), (nk, n))
        .copy_from(&(&gam * &c2 * &top_left));
    m.view_mut((n, n), (nk, nk))
        .copy_from(&(&phi + &gam * &c2 * &top_right));
    m.view_mut((0, 0), (n, n)).copy_from(&top_left);
    m.view_mut((0, n), (n, nk)).copy_from(&top_right);
    eigenvalues(&m)
}

/// Simulates a (possibly time-varying) system with inputs held over each step:
/// `sys_at(k)` gives the system on step `k` (`t = k h`), `input(k)` the input; returns the
/// outputs at the start of every step and the final state. Zero initial state. Each step is the
/// controller FMU's zero-order hold ([`hssv::lpv::zoh::discretize`]), whose refusal is returned.
pub fn simulate(
    steps: usize,
    h: f64,
    mut sys_at: impl FnMut(usize) -> Ss,
    mut input: impl FnMut(usize) -> DVector<f64>,
) -> Result<(Vec<DVector<f64>>, DVector<f64>), ZohError> {
    let mut out = Vec::with_capacity(steps);
    let mut x: Option<DVector<f64>> = None;
    for k in 0..steps {
        let s = sys_at(k);
        let xs = x.take().unwrap_or_else(|| DVector::zeros(s.n()));
        let u = input(k);
        out.push(&s.c * &xs + &s.d * &u);
        let (ad, bd) = discretize(&s.a, &s.b, h)?;
        x = Some(ad * xs + bd * u);
    }
    Ok((out, x.unwrap_or_else(|| DVector::zeros(0))))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The sampled loop on cases worked by hand. Plant x' = a x + u, y = x; h = 1 ms.
    #[test]
    fn sampled_loop_radius_of_hand_worked_loops() {
        let m = |r: usize, c: usize, v: &[f64]| DMatrix::from_row_slice(r, c, v);
        let plant = |a: f64| {
            GenPlant::from_parts(
                m(1, 1, &[a]),
                &m(1, 1, &[0.0]),
                &m(1, 1, &[1.0]),
                &m(1, 1, &[1.0]),
                &m(1, 1, &[1.0]),
                &m(1, 1, &[0.0]),
                &m(1, 1, &[0.0]),
                &m(1, 1, &[1.0]),
                &m(1, 1, &[0.0]),
            )
        };
        let h = 1e-3;
        // Integral control u = -g x_k, x_k' = y, around the integrator (a = 0): the sampled loop
        // matrix [[1, -g h], [h, 1 - g h^2]] has determinant 1 and trace 2 - g h^2, so both
        // eigenvalues lie on the unit circle while g h^2 < 4 (an undamped pair).
        let k = Controller {
            ak: m(1, 1, &[0.0]),
            bk: m(1, 1, &[1.0]),
            ck: m(1, 1, &[-100.0]),
            dk: m(1, 1, &[0.0]),
        };
        assert!((sampled_loop_radius(&plant(0.0), &k, h) - 1.0).abs() < 1e-9);
        // A fast first-order controller u = -K x_k, x_k' = (y - x_k) / tau around the integrator:
        // continuous loop s^2 + s/tau + K/tau, stable for every K > 0; sampled with the step's
        // delay it diverges once K h is of order 1 (K = 3000 1/s, tau = 1e-4 s: the roll loop's
        // failure mode), and is stable at K = 300 1/s.
        let fast = |gain: f64| Controller {
            ak: m(1, 1, &[-1e4]),
            bk: m(1, 1, &[1e4]),
            ck: m(1, 1, &[-gain]),
            dk: m(1, 1, &[0.0]),
        };
        let slow = sampled_loop_radius(&plant(0.0), &fast(300.0), h);
        let quick = sampled_loop_radius(&plant(0.0), &fast(3000.0), h);
        assert!(slow < 1.0 && quick > 1.0, "{slow} {quick}");
        // Static feedback (DK only) acts within the step: x+ = e^{a h} x + (e^{a h} - 1)/a u with
        // u = -g x, the radius |e^{a h} - g (e^{a h} - 1)/a|.
        let k = Controller {
            ak: DMatrix::zeros(0, 0),
            bk: DMatrix::zeros(0, 1),
            ck: DMatrix::zeros(1, 0),
            dk: m(1, 1, &[-50.0]),
        };
        let a: f64 = 20.0;
        let e = (a * h).exp();
        let want = (e - 50.0 * (e - 1.0) / a).abs();
        assert!((sampled_loop_radius(&plant(a), &k, h) - want).abs() < 1e-12);
    }

    fn example() -> Ss {
        Ss {
            a: DMatrix::from_row_slice(
                4,
                4,
                &[
                    -1.0, 2.0, 0.0, 0.3, -2.0, -0.5, 1.0, 0.0, 0.0, 0.0, -3.0, 4.0, 0.1, 0.0, -4.0,
                    -0.2,
                ],
            ),
            b: DMatrix::from_row_slice(4, 2, &[1.0, 0.0, 0.0, 1.0, 0.5, -0.3, 0.0, 2.0]),
            c: DMatrix::from_row_slice(2, 4, &[1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 0.0, -1.0]),
            d: DMatrix::from_row_slice(2, 2, &[0.1, 0.0, 0.2, -0.3]),
        }
    }

    #[test]
    fn hinf_matches_a_dense_sweep() {
        let s = example();
        let h = hinf_norm(&s, 1e-9);
        // A dense sweep is a lower bound; refine around its peak by golden-section-free brute force.
        let mut best: f64 = 0.0;
        let mut wbest = 0.0;
        for k in 0..20000 {
            let w = 10f64.powf(-2.0 + 4.0 * k as f64 / 20000.0);
            let v = s.sigma_max(w);
            if v > best {
                best = v;
                wbest = w;
            }
        }
        for k in 0..20000 {
            let w = wbest * (0.999 + 0.002 * k as f64 / 20000.0);
            best = best.max(s.sigma_max(w));
        }
        assert!(
            h.value >= best * (1.0 - 1e-9),
            "{} vs sweep {}",
            h.value,
            best
        );
        assert!(
            (h.value - best).abs() / best < 1e-6,
            "{} vs sweep {}",
            h.value,
            best
        );
        assert!(h.upper >= h.value && h.upper <= h.value * (1.0 + 3e-9));
    }

    #[test]
    fn unstable_gives_infinity() {
        let mut s = example();
        s.a[(0, 0)] = 5.0;
        assert!(hinf_norm(&s, 1e-6).value.is_infinite());
    }

    #[test]
    fn lyapunov_residual() {
        let s = example();
        let q = DMatrix::<f64>::identity(4, 4);
        let p = lyapunov(&s.a, &q).unwrap();
        let r = s.a.transpose() * &p + &p * &s.a + &q;
        assert!(r.abs().max() < 1e-12);
    }

    #[test]
    fn zoh_matches_fine_euler_step_response() {
        let s = example();
        let (ad, bd) = discretize(&s.a, &s.b, 0.1).unwrap();
        let u = DVector::from_vec(vec![1.0, -0.5]);
        let mut x = DVector::zeros(4);
        let n = 100_000;
        let dt = 0.1 / n as f64;
        for _ in 0..n {
            // RK2 with a tiny step.
            let k1 = &s.a * &x + &s.b * &u;
            let xm = &x + &k1 * (0.5 * dt);
            x += (&s.a * xm + &s.b * &u) * dt;
        }
        let xz = bd * u;
        assert!((x - xz).abs().max() < 1e-9);
        assert!(ad.iter().all(|v| v.is_finite()));
    }
}
