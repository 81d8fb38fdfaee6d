//! Gridded, rate-bounded induced-L2 output-feedback synthesis (docs/synthesis.md 1.2-1.5 and the
//! LPVTools algorithm of section 5): Osborne balancing with the (e, d) / (y, u) pairing, QR
//! normalization of D12 and D21, the X-, Y-, coupling and bound LMIs at every grid point and rate
//! vertex, maximization of g = 1/gamma, the MaxFeas back-off stage, and controller
//! reconstruction (1.4) at any point where the plant is known.

use crate::analysis::{Controller, GenPlant};
use crate::error::AlgorithmError;
use crate::lmi::{Check, LinIneq, Lmi, Problem, Sense, Size, SymVar};
use nalgebra::DMatrix;
use std::sync::Arc;

/// A scalar basis function of the scheduling vector with its gradient.
pub type BasisFn = Arc<dyn Fn(&[f64]) -> (f64, Vec<f64>) + Send + Sync>;

/// A set of basis functions for `X(rho) = sum_k f_k(rho) X_k`.
#[derive(Clone)]
pub struct Basis {
    /// Names (for reports).
    pub names: Vec<String>,
    /// The functions.
    pub funcs: Vec<BasisFn>,
}

impl std::fmt::Debug for Basis {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Basis").field("names", &self.names).finish()
    }
}

impl Basis {
    /// The constant basis {1} (rate-unbounded, quadratic in this matrix).
    pub fn constant(nparam: usize) -> Basis {
        Basis {
            names: vec!["1".into()],
            funcs: vec![Arc::new(move |_r: &[f64]| (1.0, vec![0.0; nparam]))],
        }
    }
    /// Number of functions.
    pub fn len(&self) -> usize {
        self.funcs.len()
    }
    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.funcs.is_empty()
    }
    /// Values and partials at `rho`: `(f[k], df[k][j])`.
    pub fn eval(&self, rho: &[f64]) -> (Vec<f64>, Vec<Vec<f64>>) {
        self.funcs.iter().map(|f| f(rho)).unzip()
    }
    /// True when every partial vanishes at every given point (a constant basis).
    pub fn is_constant_on(&self, pts: &[Vec<f64>]) -> bool {
        pts.iter()
            .all(|r| self.eval(r).1.iter().flatten().all(|d| *d == 0.0))
    }
}

/// Options of [`synthesize`].
#[derive(Debug, Clone)]
pub struct Options {
    /// Basis of X.
    pub xbasis: Basis,
    /// Basis of Y.
    pub ybasis: Basis,
    /// Lower rate bounds per parameter.
    pub rate_lo: Vec<f64>,
    /// Upper rate bounds per parameter.
    pub rate_hi: Vec<f64>,
    /// Back-off factor of stage 2 (gamma_ub = factor * gamma*); `None` skips stage 2.
    pub backoff: Option<f64>,
    /// Strictness margin of the Riccati LMIs (after normalization) in stage 1.
    pub eps: f64,
    /// The same margin in the back-off stage: there the optimum of the coupling margin leaves
    /// Riccati LMIs active, and clarabel's accuracy (about 1e-6 relative) would let them end
    /// slightly positive; a margin well above that makes the returned point strictly feasible.
    pub backoff_eps: f64,
    /// Lower bound on X and Y (LPVTools 1e-6).
    pub xy_lb: f64,
    /// Upper bound on X and Y (LPVTools 1e6).
    pub xy_ub: f64,
    /// Osborne balancing of the plant (on by default).
    pub balance: bool,
    /// clarabel output.
    pub verbose: bool,
    /// Stage 2 objective: maximize the coupling margin (LPVTools MaxFeas, `false`) or plain
    /// feasibility at the backed-off gamma (`true`, docs/synthesis.md 7.8 item 7).
    pub feasibility_backoff: bool,
}

impl Options {
    /// LPVTools defaults with the given bases and symmetric rate bounds.
    pub fn new(xbasis: Basis, ybasis: Basis, rate: &[f64]) -> Options {
        Options {
            xbasis,
            ybasis,
            rate_lo: rate.iter().map(|r| -r).collect(),
            rate_hi: rate.to_vec(),
            backoff: Some(1.2),
            eps: 1e-8,
            backoff_eps: 1e-7,
            xy_lb: 1e-6,
            xy_ub: 1e6,
            balance: true,
            verbose: false,
            feasibility_backoff: false,
        }
    }
}

/// The diagonal balancing similarity of docs/synthesis.md 5 step 2.
#[derive(Debug, Clone, PartialEq)]
pub struct Balance {
    /// State scalings `D_x`.
    pub dx: Vec<f64>,
    /// Scaling of the `e` rows and `d` columns.
    pub d1: f64,
    /// Scaling of the `y` rows and `u` columns.
    pub d2: f64,
}

impl Balance {
    /// The identity.
    pub fn identity(n: usize) -> Balance {
        Balance {
            dx: vec![1.0; n],
            d1: 1.0,
            d2: 1.0,
        }
    }
    /// `diag(Dx, d1 I, d2 I) [A B1 B2; C1 D11 D12; C2 D21 D22] diag(Dx^-1, d1^-1 I, d2^-1 I)`.
    pub fn apply(&self, p: &GenPlant) -> GenPlant {
        let n = p.n();
        let row = |i: usize| {
            if i < n {
                self.dx[i]
            } else if i < n + p.ne {
                self.d1
            } else {
                self.d2
            }
        };
        let col = |j: usize| {
            if j < n {
                self.dx[j]
            } else if j < n + p.nd {
                self.d1
            } else {
                self.d2
            }
        };
        let s = |i: usize, j: usize, v: f64| v * row(i) / col(j);
        GenPlant {
            a: DMatrix::from_fn(n, n, |i, j| s(i, j, p.a[(i, j)])),
            b: DMatrix::from_fn(n, p.nd + p.nu, |i, j| s(i, n + j, p.b[(i, j)])),
            c: DMatrix::from_fn(p.ne + p.ny, n, |i, j| s(n + i, j, p.c[(i, j)])),
            d: DMatrix::from_fn(p.ne + p.ny, p.nd + p.nu, |i, j| {
                s(n + i, n + j, p.d[(i, j)])
            }),
            ..p.clone()
        }
    }
}

/// Osborne balancing over the grid (docs/synthesis.md 5 step 2): element-wise squared magnitudes of
/// the packed `[A B; C D]`, maximum over the grid; one block per state, one block for (e rows,
/// d columns), one for (y rows, u columns); `d_k <- d_k (col/row)^(1/4)` excluding the block's own
/// entries; at most 30 sweeps, relative tolerance 1e-4, scalings clamped to [1e-8, 1e8], early stop
/// when max/min exceeds 1e10.
pub fn balance(plants: &[GenPlant]) -> Balance {
    let p0 = &plants[0];
    let (n, nd, nu, ne, ny) = (p0.n(), p0.nd, p0.nu, p0.ne, p0.ny);
    let (nr, nc) = (n + ne + ny, n + nd + nu);
    let mut m = DMatrix::<f64>::zeros(nr, nc);
    for p in plants {
        for i in 0..nr {
            for j in 0..nc {
                let v = match (i < n, j < n) {
                    (true, true) => p.a[(i, j)],
                    (true, false) => p.b[(i, j - n)],
                    (false, true) => p.c[(i - n, j)],
                    (false, false) => p.d[(i - n, j - n)],
                };
                m[(i, j)] = m[(i, j)].max(v * v);
            }
        }
    }
    let nb = n + 2;
    let rblock = |i: usize| {
        if i < n {
            i
        } else if i < n + ne {
            n
        } else {
            n + 1
        }
    };
    let cblock = |j: usize| {
        if j < n {
            j
        } else if j < n + nd {
            n
        } else {
            n + 1
        }
    };
    let mut d = vec![1.0f64; nb];
    for _ in 0..30 {
        let mut maxchange: f64 = 0.0;
        for k in 0..nb {
            let (mut rs, mut cs) = (0.0, 0.0);
            for i in 0..nr {
                for j in 0..nc {
                    let (bi, bj) = (rblock(i), cblock(j));
                    if bi == bj {
                        continue;
                    }
                    let v = m[(i, j)] * (d[bi] / d[bj]).powi(2);
                    if bi == k {
                        rs += v;
                    }
                    if bj == k {
                        cs += v;
                    }
                }
            }
            if rs > 0.0 && cs > 0.0 {
                let f = (cs / rs).powf(0.25);
                d[k] = (d[k] * f).clamp(1e-8, 1e8);
                maxchange = maxchange.max((f - 1.0).abs());
            }
        }
        let (mx, mn) = d
            .iter()
            .fold((0.0f64, f64::INFINITY), |(a, b), &v| (a.max(v), b.min(v)));
        if maxchange < 1e-4 || mx / mn > 1e10 {
            break;
        }
    }
    Balance {
        dx: d[..n].to_vec(),
        d1: d[n],
        d2: d[n + 1],
    }
}

/// A plant normalized so that D12 = [0; I] and D21 = [0 I] (docs/synthesis.md 1.1 item 3), with the
/// transforms: `e_n = U e`, `d = V d_n`, `u = Tr u_n`, `y_n = Tl' y`.
#[derive(Debug, Clone, PartialEq)]
pub struct Normalized {
    /// The normalized plant.
    pub plant: GenPlant,
    /// `Tr` (nu x nu).
    pub tr: DMatrix<f64>,
    /// `Tl'` (ny x ny).
    pub tlt: DMatrix<f64>,
}

/// A full orthonormal basis whose first `r` columns span range(m) (QR of `[m | I]`).
pub(crate) fn full_basis(m: &DMatrix<f64>) -> DMatrix<f64> {
    let (rows, cols) = m.shape();
    let mut aug = DMatrix::zeros(rows, cols + rows);
    aug.columns_mut(0, cols).copy_from(m);
    aug.columns_mut(cols, rows)
        .copy_from(&DMatrix::<f64>::identity(rows, rows));
    // Householder QR of a wide matrix gives a square Q.
    let qr = aug.qr();
    qr.q()
}

/// Normalizes a plant at one point; errors when D12 lacks full column rank or D21 full row rank.
pub fn normalize(p: &GenPlant) -> Result<Normalized, AlgorithmError> {
    let (nd, nu, ne, ny) = (p.nd, p.nu, p.ne, p.ny);
    let d12 = p.d12();
    let d21 = p.d21();
    let rank_tol = 1e-9;
    let s12 = d12.singular_values();
    let s21 = d21.singular_values();
    if s12.len() < nu || s12.min() <= rank_tol * s12.max().max(1.0) {
        return Err(AlgorithmError::Rank {
            matrix: "D12",
            kind: "column",
            rank: nu,
            values: format!("{s12:?}"),
        });
    }
    if s21.len() < ny || s21.min() <= rank_tol * s21.max().max(1.0) {
        return Err(AlgorithmError::Rank {
            matrix: "D21",
            kind: "row",
            rank: ny,
            values: format!("{s21:?}"),
        });
    }
    let q12 = full_basis(&d12);
    // U = [Q(:, nu..)'; Q(:, ..nu)'] puts range(D12) last.
    let mut u = DMatrix::zeros(ne, ne);
    u.rows_mut(0, ne - nu)
        .copy_from(&q12.columns(nu, ne - nu).transpose());
    u.rows_mut(ne - nu, nu)
        .copy_from(&q12.columns(0, nu).transpose());
    let r12 = q12.columns(0, nu).transpose() * &d12;
    let tr = r12.try_inverse().ok_or(AlgorithmError::Singular("R12"))?;
    let q21 = full_basis(&d21.transpose());
    let mut v = DMatrix::zeros(nd, nd);
    v.columns_mut(0, nd - ny)
        .copy_from(&q21.columns(ny, nd - ny));
    v.columns_mut(nd - ny, ny).copy_from(&q21.columns(0, ny));
    let m21 = &d21 * q21.columns(0, ny);
    let tlt = m21.try_inverse().ok_or(AlgorithmError::Singular("R21"))?;
    let b1 = p.b1() * &v;
    let b2 = p.b2() * &tr;
    let c1 = &u * p.c1();
    let c2 = &tlt * p.c2();
    let d11 = &u * p.d11() * &v;
    let mut d12n = &u * &d12 * &tr;
    let mut d21n = &tlt * &d21 * &v;
    let d22 = &tlt * p.d22() * &tr;
    // Clean the round-off of the exact structure.
    let mut want12 = DMatrix::zeros(ne, nu);
    want12
        .rows_mut(ne - nu, nu)
        .copy_from(&DMatrix::<f64>::identity(nu, nu));
    let mut want21 = DMatrix::zeros(ny, nd);
    want21
        .columns_mut(nd - ny, ny)
        .copy_from(&DMatrix::<f64>::identity(ny, ny));
    assert!(
        (&d12n - &want12).abs().max() < 1e-8,
        "normalized D12 {d12n}"
    );
    assert!(
        (&d21n - &want21).abs().max() < 1e-8,
        "normalized D21 {d21n}"
    );
    d12n = want12;
    d21n = want21;
    Ok(Normalized {
        plant: GenPlant::from_parts(p.a.clone(), &b1, &b2, &c1, &c2, &d11, &d12n, &d21n, &d22),
        tr,
        tlt,
    })
}

/// The blocks of section 1.1 derived from a normalized plant.
struct Parts {
    n: usize,
    e1: usize,
    d1: usize,
    nd: usize,
    ne: usize,
    b2: DMatrix<f64>,
    c2: DMatrix<f64>,
    c11: DMatrix<f64>,
    b11: DMatrix<f64>,
    d11_r1: DMatrix<f64>,
    d11_c1: DMatrix<f64>,
    ahat: DMatrix<f64>,
    bhat: DMatrix<f64>,
    atil: DMatrix<f64>,
    ctil: DMatrix<f64>,
}

fn parts(p: &GenPlant) -> Parts {
    let (n, nd, nu, ne, ny) = (p.n(), p.nd, p.nu, p.ne, p.ny);
    let (e1, d1) = (ne - nu, nd - ny);
    let (b1, b2, c1, c2, d11) = (p.b1(), p.b2(), p.c1(), p.c2(), p.d11());
    let c11 = c1.rows(0, e1).into_owned();
    let c12 = c1.rows(e1, nu).into_owned();
    let b11 = b1.columns(0, d1).into_owned();
    let b12 = b1.columns(d1, ny).into_owned();
    let d11_r1 = d11.rows(0, e1).into_owned();
    let d11_r2 = d11.rows(e1, nu).into_owned();
    let d11_c1 = d11.columns(0, d1).into_owned();
    let d11_c2 = d11.columns(d1, ny).into_owned();
    Parts {
        n,
        e1,
        d1,
        nd,
        ne,
        ahat: &p.a - &b2 * &c12,
        bhat: &b1 - &b2 * &d11_r2,
        atil: &p.a - &b12 * &c2,
        ctil: &c1 - &d11_c2 * &c2,
        b2,
        c2,
        c11,
        b11,
        d11_r1,
        d11_c1,
    }
}

/// Rate vertices at a point: every combination of lower/upper bounds over the parameters `js`
/// (bits of the vertex index), other rates 0.
pub(crate) fn vertices(js: &[usize], lo: &[f64], hi: &[f64]) -> Vec<Vec<f64>> {
    let np = lo.len();
    (0..1usize << js.len())
        .map(|q| {
            let mut v = vec![0.0; np];
            for (b, &j) in js.iter().enumerate() {
                v[j] = if q >> b & 1 == 1 { hi[j] } else { lo[j] };
            }
            v
        })
        .collect()
}

/// The per-stage solve report.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StageReport {
    /// clarabel status (informative only).
    pub status: String,
    /// clarabel solve time \[s\].
    pub solve_time: f64,
    /// Wall time including setup \[s\].
    pub wall_time: f64,
    /// Iterations.
    pub iterations: u32,
    /// gamma = 1/g at the returned point.
    pub gamma: f64,
    /// Worst raw extreme eigenvalue of all LMIs (must be < 0).
    pub worst_lmi_eig: f64,
    /// Worst normalized one.
    pub worst_lmi_eig_normalized: f64,
    /// Which LMI.
    pub worst_lmi: String,
    /// Whether the a-posteriori check passed.
    pub check_passed: bool,
    /// The stage's objective: `"gamma"` (stage 1), `"coupling"` or `"feasibility"` (back-off).
    pub objective: String,
    /// Relative reduction of g applied to the solver's point to certify it (0 when the
    /// returned point passed the check as it was).
    pub g_shrink: f64,
}

pub(crate) fn stage_report(sol: &crate::lmi::Solution, chk: &Check, g: usize) -> StageReport {
    StageReport {
        status: format!("{:?}", sol.status),
        solve_time: sol.solve_time,
        wall_time: sol.wall_time,
        iterations: sol.iterations,
        gamma: 1.0 / sol.x[g],
        worst_lmi_eig: chk.worst,
        worst_lmi_eig_normalized: chk.worst_normalized,
        worst_lmi: chk.worst_label.clone(),
        check_passed: chk.holds(),
        objective: "gamma".into(),
        g_shrink: 0.0,
    }
}

/// Stage 1's point, certified: the gamma optimum lies on the boundary of the feasible set, and
/// the solver's last iterate can sit a hair outside it. Every LMI of 1.2 and 1.6 gets strictly
/// easier as g decreases (the g-terms enter through Schur complements as g^2 B B', and the
/// coupling as X - g^2 Y^-1), so when the point fails its check the same X (and Y) with a slightly
/// smaller g (variable `g`) is tried. Returns the point, its check and its report (`g_shrink` set).
pub(crate) fn certify_stage1(
    prob: &Problem,
    mut sol: crate::lmi::Solution,
    g: usize,
) -> (crate::lmi::Solution, Check, StageReport) {
    let mut chk = prob.check(&sol.x);
    let mut shrink = 0.0;
    if !chk.holds() {
        for k in (2..=8).rev() {
            let f = 1.0 - 10f64.powi(-k);
            let mut x = sol.x.clone();
            x[g] *= f;
            let c = prob.check(&x);
            if c.holds() {
                shrink = 1.0 - f;
                sol.x = x;
                chk = c;
                break;
            }
        }
    }
    let mut r = stage_report(&sol, &chk, g);
    r.g_shrink = shrink;
    (sol, chk, r)
}

/// The result of a synthesis.
#[derive(Debug, Clone)]
pub struct Synthesis {
    /// Stage 1 optimum gamma*.
    pub gamma_star: f64,
    /// The gamma of the returned Lyapunov matrices (stage 2 if run).
    pub gamma: f64,
    /// Stage 1 report.
    pub stage1: StageReport,
    /// The a-posteriori check of stage 1's point.
    pub gamma_star_check: Check,
    /// Every back-off attempt, in order (a coupling stage that failed its check, then the
    /// feasibility retry).
    pub stage2_attempts: Vec<StageReport>,
    /// Problem size (stage 1).
    pub size: Size,
    /// X_k.
    pub xk: Vec<DMatrix<f64>>,
    /// Y_k.
    pub yk: Vec<DMatrix<f64>>,
    /// The balancing used.
    pub balance: Balance,
    /// The bases and rates.
    pub options: Options,
    /// The decision variables of the returned stage.
    pub x: Vec<f64>,
}

/// The LMI problem of section 1.2 for given (balanced) plants.
struct Built {
    prob: Problem,
    g: usize,
    xs: Vec<SymVar>,
    ys: Vec<SymVar>,
}

fn build(
    pts: &[Vec<f64>],
    norm: &[Normalized],
    opt: &Options,
    maxfeas: Option<f64>,
) -> Result<Built, AlgorithmError> {
    let n = norm[0].plant.n();
    let np = pts[0].len();
    let mut prob = Problem::new();
    let xs: Vec<SymVar> = (0..opt.xbasis.len()).map(|_| prob.sym(n)).collect();
    let ys: Vec<SymVar> = (0..opt.ybasis.len()).map(|_| prob.sym(n)).collect();
    let g = prob.scalar();
    let t = maxfeas.map(|_| prob.scalar());
    let eps = if maxfeas.is_some() {
        opt.backoff_eps
    } else {
        opt.eps
    };
    let xconst = opt.xbasis.is_constant_on(pts);
    let yconst = opt.ybasis.is_constant_on(pts);
    let id = |k: usize| DMatrix::<f64>::identity(k, k);
    for (i, (rho, nz)) in pts.iter().zip(norm).enumerate() {
        let pp = parts(&nz.plant);
        let (fx, dfx) = opt.xbasis.eval(rho);
        let (fy, dfy) = opt.ybasis.eval(rho);
        let active = |df: &[Vec<f64>]| -> Result<Vec<usize>, AlgorithmError> {
            let js: Vec<usize> = (0..np)
                .filter(|&j| df.iter().any(|d| d[j] != 0.0))
                .collect();
            for &j in &js {
                if !(opt.rate_lo[j].is_finite() && opt.rate_hi[j].is_finite()) {
                    return Err(AlgorithmError::InfiniteRateBound(j));
                }
            }
            Ok(js)
        };
        // X-LMIs.
        for (q, v) in vertices(&active(&dfx)?, &opt.rate_lo, &opt.rate_hi)
            .iter()
            .enumerate()
        {
            let mut l = Lmi::new(
                format!("X-LMI point {i} vertex {q}"),
                &[pp.n, pp.e1, pp.nd],
                Sense::Neg,
                eps,
            );
            for (k, x) in xs.iter().enumerate() {
                l.add_sym(0, 0, &pp.ahat, *x, &id(n), fx[k], true);
                let rate: f64 = (0..np).map(|j| v[j] * dfx[k][j]).sum();
                l.add_sym(0, 0, &id(n), *x, &id(n), -rate, false);
                l.add_sym(1, 0, &pp.c11, *x, &id(n), fx[k], false);
            }
            l.add_const(0, 0, &(-(&pp.b2 * pp.b2.transpose())), false);
            l.add_const(1, 1, &(-id(pp.e1)), false);
            l.add_const(2, 2, &(-id(pp.nd)), false);
            l.add_scalar(2, 0, g, &pp.bhat.transpose(), false);
            l.add_scalar(2, 1, g, &pp.d11_r1.transpose(), false);
            prob.push(l);
        }
        // Y-LMIs.
        for (q, v) in vertices(&active(&dfy)?, &opt.rate_lo, &opt.rate_hi)
            .iter()
            .enumerate()
        {
            let mut l = Lmi::new(
                format!("Y-LMI point {i} vertex {q}"),
                &[pp.n, pp.d1, pp.ne],
                Sense::Neg,
                eps,
            );
            for (k, y) in ys.iter().enumerate() {
                l.add_sym(0, 0, &id(n), *y, &pp.atil, fy[k], true);
                let rate: f64 = (0..np).map(|j| v[j] * dfy[k][j]).sum();
                l.add_sym(0, 0, &id(n), *y, &id(n), rate, false);
                l.add_sym(1, 0, &pp.b11.transpose(), *y, &id(n), fy[k], false);
            }
            l.add_const(0, 0, &(-(pp.c2.transpose() * &pp.c2)), false);
            l.add_const(1, 1, &(-id(pp.d1)), false);
            l.add_const(2, 2, &(-id(pp.ne)), false);
            l.add_scalar(2, 0, g, &pp.ctil, false);
            l.add_scalar(2, 1, g, &pp.d11_c1, false);
            prob.push(l);
        }
        // Coupling and bounds (once when both / the matrix are constant).
        if i == 0 || !(xconst && yconst) {
            let mut l = Lmi::new(format!("coupling point {i}"), &[n, n], Sense::Pos, 0.0);
            for (k, x) in xs.iter().enumerate() {
                l.add_sym(0, 0, &id(n), *x, &id(n), fx[k], false);
            }
            for (k, y) in ys.iter().enumerate() {
                l.add_sym(1, 1, &id(n), *y, &id(n), fy[k], false);
            }
            l.add_scalar(1, 0, g, &id(n), false);
            if let Some(t) = t {
                l.add_scalar(0, 0, t, &(-id(n)), false);
            }
            prob.push(l);
        }
        for (name, vars, f, constant) in [("X", &xs, &fx, xconst), ("Y", &ys, &fy, yconst)] {
            if i > 0 && constant {
                continue;
            }
            let mut lo = Lmi::new(format!("{name} > lb point {i}"), &[n], Sense::Pos, 0.0);
            let mut hi = Lmi::new(format!("{name} < ub point {i}"), &[n], Sense::Neg, 0.0);
            for (k, x) in vars.iter().enumerate() {
                lo.add_sym(0, 0, &id(n), *x, &id(n), f[k], false);
                hi.add_sym(0, 0, &id(n), *x, &id(n), f[k], false);
            }
            lo.add_const(0, 0, &(-id(n) * opt.xy_lb), false);
            hi.add_const(0, 0, &(-id(n) * opt.xy_ub), false);
            prob.push(lo);
            prob.push(hi);
        }
    }
    // 1e-6 <= g <= 1e6, or g >= 1/gamma_ub for MaxFeas.
    let glb = maxfeas.map_or(1e-6, |gub| 1.0 / gub);
    prob.ineqs.push(LinIneq {
        coeffs: vec![(g, -1.0)],
        rhs: -glb,
    });
    prob.ineqs.push(LinIneq {
        coeffs: vec![(g, 1.0)],
        rhs: 1e6,
    });
    match t {
        Some(_) if opt.feasibility_backoff => prob.objective = vec![],
        Some(t) => {
            prob.objective = vec![(t, -1.0)];
            prob.ineqs.push(LinIneq {
                coeffs: vec![(t, 1.0)],
                rhs: opt.xy_ub,
            });
            prob.ineqs.push(LinIneq {
                coeffs: vec![(t, -1.0)],
                rhs: 0.0,
            });
        }
        None => prob.objective = vec![(g, -1.0)],
    }
    Ok(Built { prob, g, xs, ys })
}

/// Verbose diagnostics: eigenvalue ranges of X(rho), Y(rho) and of the coupling at the points.
fn diag_xy(stage: &str, b: &Built, x: &[f64], pts: &[Vec<f64>], opt: &Options) {
    let xs: Vec<DMatrix<f64>> = b.xs.iter().map(|v| v.value(x)).collect();
    let ys: Vec<DMatrix<f64>> = b.ys.iter().map(|v| v.value(x)).collect();
    for rho in pts {
        let (fx, _) = opt.xbasis.eval(rho);
        let (fy, _) = opt.ybasis.eval(rho);
        let ex = weighted_sum(&xs, |k| fx[k]).symmetric_eigenvalues();
        let ey = weighted_sum(&ys, |k| fy[k]).symmetric_eigenvalues();
        eprintln!(
            "{stage} rho {rho:?}: X eig [{:.3e}, {:.3e}], Y eig [{:.3e}, {:.3e}], g {:.4e}",
            ex.min(),
            ex.max(),
            ey.min(),
            ey.max(),
            x[b.g]
        );
    }
}

/// `sum_k w(k) M_k` (a basis expansion such as `X(rho) = sum_k f_k(rho) X_k`).
fn weighted_sum(mats: &[DMatrix<f64>], w: impl Fn(usize) -> f64) -> DMatrix<f64> {
    let (r, c) = mats[0].shape();
    mats.iter()
        .enumerate()
        .fold(DMatrix::zeros(r, c), |acc, (k, m)| acc + m * w(k))
}

/// A gridded generalized plant.
#[derive(Debug, Clone)]
pub struct GridPlant {
    /// Scheduling values per point.
    pub points: Vec<Vec<f64>>,
    /// The plant at each point (raw signals).
    pub plants: Vec<GenPlant>,
}

/// Runs the synthesis: balance, normalize, stage 1 (max g), optional stage 2 (MaxFeas at
/// `backoff * gamma*`). Fails when the a-posteriori check of the returned stage fails; when only
/// the back-off stage fails it, the certified stage-1 solution is returned instead.
pub fn synthesize(grid: &GridPlant, opt: &Options) -> Result<Synthesis, AlgorithmError> {
    let s = synthesize_uncertified(grid, opt)?;
    let last = s.returned_stage();
    if !last.check_passed {
        return Err(AlgorithmError::CheckFailed {
            status: last.status.clone(),
            eig: last.worst_lmi_eig,
            normalized: last.worst_lmi_eig_normalized,
            lmi: last.worst_lmi.clone(),
        });
    }
    Ok(s)
}

/// [`synthesize`] without its final verdict: the result is returned even when the a-posteriori
/// check of the returned stage fails (then `check_passed` is false in
/// [`Synthesis::returned_stage`] and the Lyapunov matrices are not certified). For measurements
/// such as the synthesis benchmark, which records the cost of a solve whatever its outcome; a
/// design must use [`synthesize`]. Still fails on an invalid plant or a solver setup error.
pub fn synthesize_uncertified(
    grid: &GridPlant,
    opt: &Options,
) -> Result<Synthesis, AlgorithmError> {
    for p in &grid.plants {
        if p.d22().iter().any(|v| *v != 0.0) {
            return Err(AlgorithmError::D22);
        }
    }
    let bal = if opt.balance {
        balance(&grid.plants)
    } else {
        Balance::identity(grid.plants[0].n())
    };
    let norm: Vec<Normalized> = grid
        .plants
        .iter()
        .enumerate()
        .map(|(i, p)| normalize(&bal.apply(p)).map_err(|e| grid_point(i, e)))
        .collect::<Result<_, _>>()?;
    let b1 = build(&grid.points, &norm, opt, None)?;
    let size = b1.prob.size();
    let s1 = b1.prob.solve(opt.verbose)?;
    let (s1, c1, stage1) = certify_stage1(&b1.prob, s1, b1.g);
    let gamma_star = stage1.gamma;
    if opt.verbose {
        diag_xy("stage 1", &b1, &s1.x, &grid.points, opt);
        eprintln!("stage 1 check: {c1:?}");
    }
    let b1_check = b1.prob.clone();
    let (mut x, mut built) = (s1.x, b1);
    let mut stage2_attempts: Vec<StageReport> = Vec::new();
    if let Some(f) = opt.backoff {
        // LPVTools' MaxFeas stage (or plain feasibility, when asked); a MaxFeas point that fails
        // the check is retried as a feasibility problem at the same gamma, whose central-path
        // point is well inside the feasible set (docs/synthesis.md 7.8 item 7).
        let mut attempts = vec![opt.feasibility_backoff];
        if !opt.feasibility_backoff {
            attempts.push(true);
        }
        for feas in attempts {
            let mut o = opt.clone();
            o.feasibility_backoff = feas;
            let b2 = build(&grid.points, &norm, &o, Some(f * gamma_star))?;
            let s2 = b2.prob.solve(opt.verbose)?;
            // Check against the plain LMIs of section 1.2 (stage 1's problem: same variable
            // layout, the margin variable t last and unused there), not the t-shifted coupling.
            let c2 = b1_check.check(&s2.x);
            let mut r = stage_report(&s2, &c2, b2.g);
            r.objective = if feas { "feasibility" } else { "coupling" }.into();
            if opt.verbose {
                diag_xy("stage 2", &b2, &s2.x, &grid.points, opt);
                eprintln!("stage 2 ({}) check: {c2:?}", r.objective);
            }
            let passed = r.check_passed;
            // A back-off solution that fails the a-posteriori check is not used: the controller
            // is then reconstructed from the certified gamma* solution of stage 1 (recorded in
            // the report as stage 2 not passing its check).
            if passed || !stage1.check_passed {
                x = s2.x;
                built = b2;
            }
            stage2_attempts.push(r);
            if passed {
                break;
            }
        }
    }
    Ok(Synthesis {
        gamma_star,
        gamma: 1.0 / x[built.g],
        stage1,
        stage2_attempts,
        size,
        gamma_star_check: c1,
        xk: built.xs.iter().map(|v| v.value(&x)).collect(),
        yk: built.ys.iter().map(|v| v.value(&x)).collect(),
        balance: bal,
        options: opt.clone(),
        x,
    })
}

/// An LPV controller at one point: `AK(rho_dot) = AK0 + sum_j rho_dot_j AK_j`.
#[derive(Debug, Clone, PartialEq)]
pub struct LpvPoint {
    /// The controller at zero rate (original signals).
    pub k0: Controller,
    /// `AK_j` per parameter (empty when X is constant).
    pub ak_rate: Vec<DMatrix<f64>>,
}

impl LpvPoint {
    /// The controller at rate `rho_dot`.
    pub fn at(&self, rho_dot: &[f64]) -> Controller {
        let mut k = self.k0.clone();
        for (m, r) in self.ak_rate.iter().zip(rho_dot) {
            k.ak += m * *r;
        }
        k
    }
}

impl Synthesis {
    /// The back-off stage's report (its last attempt), when it ran.
    pub fn stage2(&self) -> Option<&StageReport> {
        self.stage2_attempts.last()
    }

    /// The report of the stage whose solution this is: stage 2 when it ran and passed its
    /// check (or when stage 1 did not pass either), else stage 1.
    pub fn returned_stage(&self) -> &StageReport {
        match self.stage2() {
            Some(r) if r.check_passed || !self.stage1.check_passed => r,
            _ => &self.stage1,
        }
    }

    /// The a-posteriori check of the section 1.2 LMIs (every rate vertex) with this solution at
    /// other points (e.g. a denser grid), each with its own balanced and normalized plant.
    pub fn check_at(&self, grid: &GridPlant) -> Result<Check, AlgorithmError> {
        let norm: Vec<Normalized> = grid
            .plants
            .iter()
            .map(|p| normalize(&self.balance.apply(p)))
            .collect::<Result<_, _>>()?;
        let b = build(&grid.points, &norm, &self.options, None)?;
        Ok(b.prob.check(&self.x))
    }

    /// X(rho), its partials, Y(rho).
    pub fn xy(&self, rho: &[f64]) -> (DMatrix<f64>, Vec<DMatrix<f64>>, DMatrix<f64>) {
        let (fx, dfx) = self.options.xbasis.eval(rho);
        let (fy, _) = self.options.ybasis.eval(rho);
        let dx = (0..rho.len())
            .map(|j| weighted_sum(&self.xk, |k| dfx[k][j]))
            .collect();
        (
            weighted_sum(&self.xk, |k| fx[k]),
            dx,
            weighted_sum(&self.yk, |k| fy[k]),
        )
    }

    /// Reconstructs the controller (1.4) at `rho` for the raw plant `p` there, in original
    /// signals; `AK_j` only when X depends on parameter `j`.
    pub fn controller(&self, rho: &[f64], p: &GenPlant) -> Result<LpvPoint, AlgorithmError> {
        let nz = normalize(&self.balance.apply(p))?;
        let (x, dx, y) = self.xy(rho);
        let zero = vec![0.0; rho.len()];
        let k0 = reconstruct(&nz.plant, self.gamma, &x, &dx, &y, &zero)?;
        let mut rates = Vec::new();
        if dx.iter().any(|d| d.abs().max() > 0.0) {
            for j in 0..rho.len() {
                let mut e = zero.clone();
                e[j] = 1.0;
                let kj = reconstruct(&nz.plant, self.gamma, &x, &dx, &y, &e)?;
                rates.push(kj.ak - &k0.ak);
            }
        }
        let un = |k: Controller| Controller {
            bk: &k.bk * &nz.tlt,
            ck: &nz.tr * &k.ck,
            dk: &nz.tr * &k.dk * &nz.tlt,
            ak: k.ak,
        };
        Ok(LpvPoint {
            k0: un(k0),
            ak_rate: rates,
        })
    }
}

fn inv(m: &DMatrix<f64>, what: &'static str) -> Result<DMatrix<f64>, AlgorithmError> {
    if m.is_empty() {
        return Ok(m.clone());
    }
    m.clone()
        .try_inverse()
        .ok_or(AlgorithmError::Reconstruction(what))
}

/// The refusal of the plant at grid point `point`.
pub(crate) fn grid_point(point: usize, e: AlgorithmError) -> AlgorithmError {
    AlgorithmError::GridPoint {
        point,
        source: Box::new(e),
    }
}

/// The controller reconstruction of docs/synthesis.md 1.4 for a balanced, normalized plant, in the
/// normalized signals.
pub fn reconstruct(
    p: &GenPlant,
    gamma: f64,
    x: &DMatrix<f64>,
    dx: &[DMatrix<f64>],
    y: &DMatrix<f64>,
    rho_dot: &[f64],
) -> Result<Controller, AlgorithmError> {
    let (n, nd, nu, ne, ny) = (p.n(), p.nd, p.nu, p.ne, p.ny);
    let (e1, d1) = (ne - nu, nd - ny);
    let (a, b1, b2, c1, c2) = (&p.a, p.b1(), p.b2(), p.c1(), p.c2());
    let (d11, d12, d21) = (p.d11(), p.d12(), p.d21());
    let g2 = gamma * gamma;
    let gi2 = 1.0 / g2;
    let d1122 = d11.view((e1, d1), (nu, ny)).into_owned();
    let omega = if e1 == 0 || d1 == 0 {
        -d1122
    } else {
        let d1111 = d11.view((0, 0), (e1, d1)).into_owned();
        let d1112 = d11.view((0, d1), (e1, ny)).into_owned();
        let d1121 = d11.view((e1, 0), (nu, d1)).into_owned();
        let m = DMatrix::<f64>::identity(d1, d1) * g2 - d1111.transpose() * &d1111;
        -d1122 - d1121 * inv(&m, "gamma^2 I - D1111'D1111")? * d1111.transpose() * d1112
    };
    let abar = a + &b2 * &omega * &c2;
    let b1bar = &b1 + &b2 * &omega * &d21;
    let c1bar = &c1 + &d12 * &omega * &c2;
    let d11bar = &d11 + &d12 * &omega * &d21;
    let rh = inv(
        &(DMatrix::<f64>::identity(ne, ne) - &d11bar * d11bar.transpose() * gi2),
        "Rh",
    )?;
    let rt = inv(
        &(DMatrix::<f64>::identity(nd, nd) - d11bar.transpose() * &d11bar * gi2),
        "Rt",
    )?;
    let xi = inv(x, "X")?;
    let yi = inv(y, "Y")?;
    let f = -inv(&(d12.transpose() * &rh * &d12), "D12'Rh D12")?
        * ((&b2 + &b1bar * d11bar.transpose() * &rh * &d12 * gi2).transpose() * &xi
            + d12.transpose() * &rh * &c1bar);
    let l = -(&yi * (&c2 + &d21 * &rt * d11bar.transpose() * &c1bar * gi2).transpose()
        + &b1bar * &rt * d21.transpose())
        * inv(&(&d21 * &rt * d21.transpose()), "D21 Rt D21'")?;
    let af = &abar + &b2 * &f;
    let cf = &c1bar + &d12 * &f;
    let mut xdot = DMatrix::zeros(n, n);
    for (d, r) in dx.iter().zip(rho_dot) {
        xdot += d * *r;
    }
    let xi_dot = -(&xi * xdot * &xi);
    let ml = &xi * &b1bar + cf.transpose() * &d11bar;
    let h = -(&xi * &af
        + af.transpose() * &xi
        + xi_dot
        + cf.transpose() * &cf
        + &ml * &rt * ml.transpose() * gi2);
    let q = y - &xi * gi2;
    let qi = inv(&q, "Q = Y - gamma^-2 X^-1")?;
    let z = &qi * y;
    let m = &h
        + f.transpose() * (b2.transpose() * &xi + d12.transpose() * &cf)
        + (-(&q * (&z * &l * &d21 + &b1bar)) + f.transpose() * d12.transpose() * &d11bar * gi2)
            * &rt
            * ml.transpose();
    Ok(Controller {
        ak: &af + &z * &l * &c2 - &qi * m * gi2,
        bk: -(&z * &l),
        ck: f,
        dk: omega,
    })
}
