//! Gridded, rate-bounded induced-L2 **state-feedback** synthesis (docs/synthesis.md 1.6, the LPVTools
//! `lpvsfsyn` engine) and its realization as an output-feedback controller without an observer.
//!
//! The state-feedback problem keeps only the X-LMI of section 1.2 (with the whole exogenous input
//! `d` in the disturbance block) and the bounds on X; there is no Y and no coupling. The gain
//! `u = F(rho) x` follows from `X(rho)` alone, so it does not depend on `rho_dot` even when X
//! depends on `rho`: a parameter-dependent X costs the controller nothing, unlike the
//! output-feedback reconstruction of 1.4 (whose `AK` is affine in `rho_dot`).
//!
//! [`replica_controller`] turns `F` into an ordinary controller `(AK, BK, CK, DK)` for a
//! generalized plant whose first `k` states are read from the measurements and whose other states
//! are filters the controller can run itself (actuator lags, delay approximations, the ideal
//! model, the performance weights). With exact measurements the two loops have the same transfer
//! from every exogenous input the replicas are told about (tested).

use crate::analysis::{Controller, GenPlant};
use crate::error::AlgorithmError;
use crate::lmi::{Check, LinIneq, Lmi, Problem, Sense, Size, SymVar};
use crate::lpvsyn::{
    Balance, Basis, GridPlant, StageReport, balance, certify_stage1, full_basis, stage_report,
    vertices,
};
use nalgebra::DMatrix;

/// Options of [`synthesize`].
#[derive(Debug, Clone)]
pub struct Options {
    /// Basis of X.
    pub xbasis: Basis,
    /// Lower rate bounds per parameter.
    pub rate_lo: Vec<f64>,
    /// Upper rate bounds per parameter.
    pub rate_hi: Vec<f64>,
    /// Back-off factor (a feasibility stage at `factor * gamma*`, whose central point keeps the
    /// gain away from the high-gain edge of the feasible set); `None` skips it.
    pub backoff: Option<f64>,
    /// Strictness margin of the X-LMIs in stage 1.
    pub eps: f64,
    /// The margin in the back-off stage.
    pub backoff_eps: f64,
    /// Lower bound on X (LPVTools 1e-6).
    pub x_lb: f64,
    /// Upper bound on X (LPVTools 1e6).
    pub x_ub: f64,
    /// Osborne balancing of the plant (on by default).
    pub balance: bool,
    /// clarabel output.
    pub verbose: bool,
    /// At a single point with a constant X: take gamma* from the Riccati bisection of
    /// [`crate::riccati`] (to [`RICCATI_REL_TOL`]) instead of the LMI's stage 1, and solve only the
    /// back-off stage; the LMI stage 1 runs after all when that stage fails its check.
    pub riccati_gamma_star: bool,
    /// Threads of each SDP solve (0: clarabel's default, all cores); see [`Problem::max_threads`].
    pub threads: u32,
}

impl Options {
    /// LPVTools defaults with the given basis and symmetric rate bounds.
    pub fn new(xbasis: Basis, rate: &[f64]) -> Options {
        Options {
            xbasis,
            rate_lo: rate.iter().map(|r| -r).collect(),
            rate_hi: rate.to_vec(),
            backoff: Some(1.2),
            eps: 1e-8,
            backoff_eps: 1e-7,
            x_lb: 1e-6,
            x_ub: 1e6,
            balance: true,
            verbose: false,
            riccati_gamma_star: true,
            threads: 0,
        }
    }
}

/// Relative accuracy of the Riccati bisection's gamma* (the LMI's stage 1 reaches about 1e-6 with
/// clarabel's 1e-8 gap tolerance; the back-off stage then scales gamma* by 1.2).
pub const RICCATI_REL_TOL: f64 = 1e-6;

/// A plant normalized for state feedback: `D12 = [0; I]` by `e_n = U e`, `u = Tr u_n`.
#[derive(Debug, Clone)]
struct SfPlant {
    a: DMatrix<f64>,
    b1: DMatrix<f64>,
    b2: DMatrix<f64>,
    c1: DMatrix<f64>,
    d11: DMatrix<f64>,
    tr: DMatrix<f64>,
}

/// Normalizes D12 of a (balanced) plant; errors when D12 lacks full column rank.
fn normalize(p: &GenPlant) -> Result<SfPlant, AlgorithmError> {
    let (nu, ne) = (p.nu, p.ne);
    let d12 = p.d12();
    let s12 = d12.singular_values();
    if s12.len() < nu || s12.min() <= 1e-9 * s12.max().max(1.0) {
        return Err(AlgorithmError::Rank {
            matrix: "D12",
            kind: "column",
            rank: nu,
            values: format!("{s12:?}"),
        });
    }
    let q = full_basis(&d12);
    let mut u = DMatrix::zeros(ne, ne);
    u.rows_mut(0, ne - nu)
        .copy_from(&q.columns(nu, ne - nu).transpose());
    u.rows_mut(ne - nu, nu)
        .copy_from(&q.columns(0, nu).transpose());
    let r12 = q.columns(0, nu).transpose() * &d12;
    let tr = r12.try_inverse().ok_or(AlgorithmError::Singular("R12"))?;
    Ok(SfPlant {
        a: p.a.clone(),
        b1: p.b1(),
        b2: p.b2() * &tr,
        c1: &u * p.c1(),
        d11: &u * p.d11(),
        tr,
    })
}

/// The exogenous inputs that matter for state feedback: the columns of `[B1; D11]` that are not
/// zero at some grid point (measurement noise enters only `y` and drops out).
fn active_inputs(plants: &[GenPlant]) -> Vec<usize> {
    let nd = plants[0].nd;
    (0..nd)
        .filter(|&j| {
            plants.iter().any(|p| {
                p.b1().column(j).iter().any(|v| *v != 0.0)
                    || p.d11().column(j).iter().any(|v| *v != 0.0)
            })
        })
        .collect()
}

/// The columns `cols` of `m`, in that order.
pub fn columns(m: &DMatrix<f64>, cols: &[usize]) -> DMatrix<f64> {
    DMatrix::from_fn(m.nrows(), cols.len(), |i, j| m[(i, cols[j])])
}

/// The plant restricted to the exogenous inputs `cols` (and with no measurements).
fn restrict(p: &GenPlant, cols: &[usize]) -> GenPlant {
    let pick = |m: &DMatrix<f64>| columns(m, cols);
    let (n, nu) = (p.n(), p.nu);
    GenPlant::from_parts(
        p.a.clone(),
        &pick(&p.b1()),
        &p.b2(),
        &p.c1(),
        &DMatrix::zeros(0, n),
        &pick(&p.d11()),
        &p.d12(),
        &DMatrix::zeros(0, cols.len()),
        &DMatrix::zeros(0, nu),
    )
}

struct Built {
    prob: Problem,
    g: usize,
    xs: Vec<SymVar>,
}

/// The X-LMIs of 1.6 at every point and rate vertex, the bounds on X, and `g` bounds; `gamma_ub`
/// turns it into the feasibility problem at that gamma.
fn build(
    pts: &[Vec<f64>],
    norm: &[SfPlant],
    opt: &Options,
    gamma_ub: Option<f64>,
) -> Result<Built, AlgorithmError> {
    let n = norm[0].a.nrows();
    let np = pts[0].len();
    let mut prob = Problem::new();
    let xs: Vec<SymVar> = (0..opt.xbasis.len()).map(|_| prob.sym(n)).collect();
    let g = prob.scalar();
    let eps = if gamma_ub.is_some() {
        opt.backoff_eps
    } else {
        opt.eps
    };
    let xconst = opt.xbasis.is_constant_on(pts);
    let id = |k: usize| DMatrix::<f64>::identity(k, k);
    for (i, (rho, p)) in pts.iter().zip(norm).enumerate() {
        let (nd, e1) = (p.b1.ncols(), p.c1.nrows() - p.b2.ncols());
        let crate::riccati::SfLmiData {
            ahat,
            bhat,
            c11,
            d: d11_r1,
            ..
        } = lmi_data(p);
        let (fx, dfx) = opt.xbasis.eval(rho);
        let js: Vec<usize> = (0..np)
            .filter(|&j| dfx.iter().any(|d| d[j] != 0.0))
            .collect();
        for &j in &js {
            if !(opt.rate_lo[j].is_finite() && opt.rate_hi[j].is_finite()) {
                return Err(AlgorithmError::InfiniteRateBound(j));
            }
        }
        for (q, v) in vertices(&js, &opt.rate_lo, &opt.rate_hi).iter().enumerate() {
            let mut l = Lmi::new(
                format!("SF-LMI point {i} vertex {q}"),
                &[n, e1, nd],
                Sense::Neg,
                eps,
            );
            for (k, x) in xs.iter().enumerate() {
                l.add_sym(0, 0, &ahat, *x, &id(n), fx[k], true);
                let rate: f64 = (0..np).map(|j| v[j] * dfx[k][j]).sum();
                l.add_sym(0, 0, &id(n), *x, &id(n), -rate, false);
                l.add_sym(1, 0, &c11, *x, &id(n), fx[k], false);
            }
            l.add_const(0, 0, &(-(&p.b2 * p.b2.transpose())), false);
            l.add_const(1, 1, &(-id(e1)), false);
            l.add_const(2, 2, &(-id(nd)), false);
            l.add_scalar(2, 0, g, &bhat.transpose(), false);
            l.add_scalar(2, 1, g, &d11_r1.transpose(), false);
            prob.push(l);
        }
        if i == 0 || !xconst {
            let mut lo = Lmi::new(format!("X > lb point {i}"), &[n], Sense::Pos, 0.0);
            let mut hi = Lmi::new(format!("X < ub point {i}"), &[n], Sense::Neg, 0.0);
            for (k, x) in xs.iter().enumerate() {
                lo.add_sym(0, 0, &id(n), *x, &id(n), fx[k], false);
                hi.add_sym(0, 0, &id(n), *x, &id(n), fx[k], false);
            }
            lo.add_const(0, 0, &(-id(n) * opt.x_lb), false);
            hi.add_const(0, 0, &(-id(n) * opt.x_ub), false);
            prob.push(lo);
            prob.push(hi);
        }
    }
    let glb = gamma_ub.map_or(1e-6, |gub| 1.0 / gub);
    prob.ineqs.push(LinIneq {
        coeffs: vec![(g, -1.0)],
        rhs: -glb,
    });
    prob.ineqs.push(LinIneq {
        coeffs: vec![(g, 1.0)],
        rhs: 1e6,
    });
    prob.objective = if gamma_ub.is_some() {
        vec![]
    } else {
        vec![(g, -1.0)]
    };
    Ok(Built { prob, g, xs })
}

/// The result of a state-feedback synthesis.
#[derive(Debug, Clone)]
pub struct SfSynthesis {
    /// Stage 1 optimum gamma*.
    pub gamma_star: f64,
    /// The gamma of the returned X (the back-off stage's when it ran and passed its check).
    pub gamma: f64,
    /// Stage 1 report.
    pub stage1: StageReport,
    /// The back-off stage, when it ran.
    pub stage2: Option<StageReport>,
    /// Problem size (stage 1).
    pub size: Size,
    /// X_k.
    pub xk: Vec<DMatrix<f64>>,
    /// The balancing used.
    pub balance: Balance,
    /// The exogenous inputs kept (columns of the raw plant's B1).
    pub inputs: Vec<usize>,
    /// The options.
    pub options: Options,
    /// The decision variables of the returned stage.
    pub x: Vec<f64>,
}

/// Balances, normalizes, maximizes g, then (optionally) backs off; fails when no stage passes
/// the a-posteriori eigenvalue check of every LMI.
pub fn synthesize(grid: &GridPlant, opt: &Options) -> Result<SfSynthesis, AlgorithmError> {
    let inputs = active_inputs(&grid.plants);
    let plants: Vec<GenPlant> = grid.plants.iter().map(|p| restrict(p, &inputs)).collect();
    let bal = if opt.balance {
        balance(&plants)
    } else {
        Balance::identity(plants[0].n())
    };
    let norm: Vec<SfPlant> = plants
        .iter()
        .enumerate()
        .map(|(i, p)| normalize(&bal.apply(p)).map_err(|e| crate::lpvsyn::grid_point(i, e)))
        .collect::<Result<_, _>>()?;
    let b1 = build(&grid.points, &norm, opt, None)?;
    let size = b1.prob.size();
    if let Some(found) = riccati_stages(grid, &norm, &b1, opt)? {
        return Ok(found.finish(b1, bal, inputs, opt));
    }
    let mut b1 = b1;
    b1.prob.max_threads = opt.threads;
    let s1 = b1.prob.solve(opt.verbose)?;
    let (s1, _, stage1) = certify_stage1(&b1.prob, s1, b1.g);
    let gamma_star = stage1.gamma;
    let (mut x, mut built, mut stage2) = (s1.x, b1, None);
    if let Some(f) = opt.backoff {
        let mut b2 = build(&grid.points, &norm, opt, Some(f * gamma_star))?;
        b2.prob.max_threads = opt.threads;
        let s2 = b2.prob.solve(opt.verbose)?;
        let c2 = built.prob.check(&s2.x);
        let mut r = stage_report(&s2, &c2, b2.g);
        r.objective = "feasibility".into();
        if r.check_passed || !stage1.check_passed {
            x = s2.x;
            built = b2;
        }
        stage2 = Some(r);
    }
    let returned = match &stage2 {
        Some(r) if r.check_passed || !stage1.check_passed => r,
        _ => &stage1,
    };
    if !returned.check_passed {
        return Err(AlgorithmError::CheckFailed {
            status: returned.status.clone(),
            eig: returned.worst_lmi_eig,
            normalized: returned.worst_lmi_eig_normalized,
            lmi: returned.worst_lmi.clone(),
        });
    }
    Ok(SfSynthesis {
        gamma_star,
        gamma: 1.0 / x[built.g],
        stage1,
        stage2,
        size,
        xk: built.xs.iter().map(|v| v.value(&x)).collect(),
        balance: bal,
        inputs,
        options: opt.clone(),
        x,
    })
}

/// The back-off stage at `backoff * gamma*` with gamma* from the Riccati bisection, when it
/// applies (one point, constant X, [`Options::riccati_gamma_star`]) and its point passes the
/// a-posteriori check of the stage-1 LMIs; `None` otherwise (the caller runs the LMI stage 1).
fn riccati_stages(
    grid: &GridPlant,
    norm: &[SfPlant],
    b1: &Built,
    opt: &Options,
) -> Result<Option<RiccatiStages>, AlgorithmError> {
    let (Some(f), [rho], [p]) = (opt.backoff, grid.points.as_slice(), norm) else {
        return Ok(None);
    };
    if !opt.riccati_gamma_star || !opt.xbasis.is_constant_on(std::slice::from_ref(rho)) {
        return Ok(None);
    }
    let start = std::time::Instant::now();
    let Some(bis) = crate::riccati::gamma_star(&lmi_data(p), RICCATI_REL_TOL, 1.0 / 1e-6) else {
        return Ok(None);
    };
    let elapsed = start.elapsed().as_secs_f64();
    let mut b2 = build(&grid.points, norm, opt, Some(f * bis.gamma))?;
    b2.prob.max_threads = opt.threads;
    let s2 = b2.prob.solve(opt.verbose)?;
    let c2 = b1.prob.check(&s2.x);
    let mut r = stage_report(&s2, &c2, b2.g);
    r.objective = "feasibility".into();
    if !r.check_passed {
        return Ok(None);
    }
    let stage1 = StageReport {
        status: format!(
            "Riccati bisection ({} tests, gamma* in ({:.6e}, {:.6e}])",
            bis.tests, bis.lower, bis.gamma
        ),
        solve_time: elapsed,
        wall_time: elapsed,
        iterations: bis.tests,
        gamma: bis.gamma,
        worst_lmi_eig: 0.0,
        worst_lmi_eig_normalized: 0.0,
        worst_lmi: "none (no LMI point: gamma* from the Riccati bisection)".into(),
        check_passed: false,
        objective: "gamma".into(),
        g_shrink: 0.0,
    };
    Ok(Some(RiccatiStages {
        gamma_star: bis.gamma,
        stage1,
        stage2: r,
        built: b2,
        x: s2.x,
    }))
}

struct RiccatiStages {
    gamma_star: f64,
    stage1: StageReport,
    stage2: StageReport,
    built: Built,
    x: Vec<f64>,
}

impl RiccatiStages {
    fn finish(self, b1: Built, bal: Balance, inputs: Vec<usize>, opt: &Options) -> SfSynthesis {
        let built = self.built;
        SfSynthesis {
            gamma_star: self.gamma_star,
            gamma: 1.0 / self.x[built.g],
            stage1: self.stage1,
            stage2: Some(self.stage2),
            size: b1.prob.size(),
            xk: built.xs.iter().map(|v| v.value(&self.x)).collect(),
            balance: bal,
            inputs,
            options: opt.clone(),
            x: self.x,
        }
    }
}

/// The stage-1 LMI's data at one normalized point: the blocks [`build`] writes and the Riccati
/// bisection reads.
fn lmi_data(p: &SfPlant) -> crate::riccati::SfLmiData {
    let (ne, nu) = (p.c1.nrows(), p.b2.ncols());
    let e1 = ne - nu;
    let c12 = p.c1.rows(e1, nu).into_owned();
    let d11_r2 = p.d11.rows(e1, nu).into_owned();
    crate::riccati::SfLmiData {
        ahat: &p.a - &p.b2 * &c12,
        bhat: &p.b1 - &p.b2 * &d11_r2,
        b2: p.b2.clone(),
        c11: p.c1.rows(0, e1).into_owned(),
        d: p.d11.rows(0, e1).into_owned(),
    }
}

impl SfSynthesis {
    fn normalized(&self, p: &GenPlant) -> Result<SfPlant, AlgorithmError> {
        normalize(&self.balance.apply(&restrict(p, &self.inputs)))
    }

    /// X(rho).
    pub fn x_at(&self, rho: &[f64]) -> DMatrix<f64> {
        let (fx, _) = self.options.xbasis.eval(rho);
        let n = self.xk[0].nrows();
        self.xk
            .iter()
            .zip(&fx)
            .fold(DMatrix::zeros(n, n), |acc, (m, f)| acc + m * *f)
    }

    /// The a-posteriori check of the X-LMIs (every rate vertex) with this solution at other
    /// points, each with its own balanced and normalized plant.
    pub fn check_at(&self, grid: &GridPlant) -> Result<Check, AlgorithmError> {
        let norm: Vec<SfPlant> = grid
            .plants
            .iter()
            .map(|p| self.normalized(p))
            .collect::<Result<_, _>>()?;
        let b = build(&grid.points, &norm, &self.options, None)?;
        Ok(b.prob.check(&self.x))
    }

    /// The state-feedback gain `u = F x` at `rho` for the raw plant `p` there (original states
    /// and controls): `F = -(D12' Rh D12)^-1 [(B2 + gamma^-2 B1 D11' Rh D12)' X^-1 + D12' Rh C1]`
    /// with `Rh = (I - gamma^-2 D11 D11')^-1` in the normalized signals (1.4 with no filter part).
    pub fn gain(&self, rho: &[f64], p: &GenPlant) -> Result<DMatrix<f64>, AlgorithmError> {
        let sp = self.normalized(p)?;
        let x = self.x_at(rho);
        let xi = x.try_inverse().ok_or(AlgorithmError::Gain("X(rho)"))?;
        let (ne, nu) = (sp.c1.nrows(), sp.b2.ncols());
        let gi2 = 1.0 / (self.gamma * self.gamma);
        let mut d12 = DMatrix::zeros(ne, nu);
        d12.rows_mut(ne - nu, nu)
            .copy_from(&DMatrix::<f64>::identity(nu, nu));
        let rh = (DMatrix::<f64>::identity(ne, ne) - &sp.d11 * sp.d11.transpose() * gi2)
            .try_inverse()
            .ok_or(AlgorithmError::Gain("I - gamma^-2 D11 D11'"))?;
        let m = (d12.transpose() * &rh * &d12)
            .try_inverse()
            .ok_or(AlgorithmError::Gain("D12' Rh D12"))?;
        let f_n = -m
            * ((&sp.b2 + &sp.b1 * sp.d11.transpose() * &rh * &d12 * gi2).transpose() * &xi
                + d12.transpose() * &rh * &sp.c1);
        // Undo the balancing (x_b = Dx x, u_b = d2 u) and the normalization (u_b = Tr u_n).
        let dx = &self.balance.dx;
        let fb = &sp.tr * f_n;
        Ok(DMatrix::from_fn(nu, dx.len(), |i, j| {
            fb[(i, j)] * dx[j] / self.balance.d2
        }))
    }
}

/// The closed loop of the state feedback `u = F x` from the exogenous inputs `cols`.
pub fn state_feedback_loop(p: &GenPlant, f: &DMatrix<f64>, cols: &[usize]) -> crate::analysis::Ss {
    let pick = |m: &DMatrix<f64>| columns(m, cols);
    crate::analysis::Ss {
        a: &p.a + p.b2() * f,
        b: pick(&p.b1()),
        c: p.c1() + p.d12() * f,
        d: pick(&p.d11()),
    }
}

/// How an observer-free controller learns the state: the first `k` plant states are
/// `x_m = T y` (`T`, k x ny), and the exogenous inputs that drive the other states are
/// `G y` (`G`, (n - k) x ny, replacing `B1_c d`).
#[derive(Debug, Clone)]
pub struct Readout {
    /// Number of measured states (the first ones).
    pub k: usize,
    /// `x_m = T y`.
    pub t: DMatrix<f64>,
    /// `B1_c d = G y` on the replicated states.
    pub g: DMatrix<f64>,
}

/// The controller that applies `u = F x` with the measured states read out of `y` and the other
/// states run as replicas inside the controller:
/// `xc' = A_cc xc + (A_cm T + G) y + B2_c u`, `u = F_m T y + F_c xc`, i.e.
/// `AK = A_cc + B2_c F_c`, `BK = A_cm T + G + B2_c F_m T`, `CK = F_c`, `DK = F_m T`.
pub fn replica_controller(p: &GenPlant, f: &DMatrix<f64>, r: &Readout) -> Controller {
    let (n, k) = (p.n(), r.k);
    let nc = n - k;
    let b2 = p.b2();
    let acc = p.a.view((k, k), (nc, nc)).into_owned();
    let acm = p.a.view((k, 0), (nc, k)).into_owned();
    let b2c = b2.rows(k, nc).into_owned();
    let fm = f.columns(0, k).into_owned();
    let fc = f.columns(k, nc).into_owned();
    let dk = &fm * &r.t;
    Controller {
        ak: &acc + &b2c * &fc,
        bk: &acm * &r.t + &r.g + &b2c * &dk,
        ck: fc,
        dk,
    }
}

/// The generalized plant with a first-order command filter between the controller and the plant:
/// new states `x_f' = (u' - x_f) / tau` appended last, the plant driven by `x_f`, the errors of
/// `p` evaluated with `x_f` as the command (`C1 -> [C1, D12]`), and `nu` new error rows
/// `kappa R u'` (`R' R = D12' D12`, a diagonal `R` when D12'D12 is diagonal) on the new control
/// `u'`, which give D12 its rank. A state-feedback controller of this plant is strictly proper
/// from the measurements once realized by [`replica_controller`] and [`filtered_output`]: its
/// output is the filter state.
pub fn with_command_filter(p: &GenPlant, tau: f64, kappa: f64) -> GenPlant {
    let (n, nd, nu, ne, ny) = (p.n(), p.nd, p.nu, p.ne, p.ny);
    let mut a = DMatrix::zeros(n + nu, n + nu);
    a.view_mut((0, 0), (n, n)).copy_from(&p.a);
    a.view_mut((0, n), (n, nu)).copy_from(&p.b2());
    let mut b1 = DMatrix::zeros(n + nu, nd);
    b1.rows_mut(0, n).copy_from(&p.b1());
    let mut b2 = DMatrix::zeros(n + nu, nu);
    for i in 0..nu {
        a[(n + i, n + i)] = -1.0 / tau;
        b2[(n + i, i)] = 1.0 / tau;
    }
    let mut c1 = DMatrix::zeros(ne + nu, n + nu);
    c1.view_mut((0, 0), (ne, n)).copy_from(&p.c1());
    c1.view_mut((0, n), (ne, nu)).copy_from(&p.d12());
    let mut d11 = DMatrix::zeros(ne + nu, nd);
    d11.rows_mut(0, ne).copy_from(&p.d11());
    let dtd = p.d12().transpose() * p.d12();
    let r = dtd
        .clone()
        .cholesky()
        .map(|c| c.l().transpose())
        .unwrap_or(dtd);
    let mut d12 = DMatrix::zeros(ne + nu, nu);
    d12.rows_mut(ne, nu).copy_from(&(r * kappa));
    let mut c2 = DMatrix::zeros(ny, n + nu);
    c2.columns_mut(0, n).copy_from(&p.c2());
    GenPlant::from_parts(a, &b1, &b2, &c1, &c2, &d11, &d12, &p.d21(), &p.d22())
}

/// The generalized plant with the exogenous inputs `cols` (references the controller measures)
/// passed through first-order filters `x_r' = (d_j - x_r) / tau` before they act: new states
/// appended last, `B1[:, j]` and `D11[:, j]` moved onto them. The state-feedback controller then
/// knows the reference through the filter state, which is what lets it act before the ideal
/// model has moved (full information in the limit `tau -> 0`).
pub fn with_reference_filter(p: &GenPlant, cols: &[usize], tau: f64) -> GenPlant {
    let (n, nd, nr) = (p.n(), p.nd, cols.len());
    let mut a = DMatrix::zeros(n + nr, n + nr);
    a.view_mut((0, 0), (n, n)).copy_from(&p.a);
    let mut b1 = DMatrix::zeros(n + nr, nd);
    b1.rows_mut(0, n).copy_from(&p.b1());
    let mut b2 = DMatrix::zeros(n + nr, p.nu);
    b2.rows_mut(0, n).copy_from(&p.b2());
    let mut c1 = DMatrix::zeros(p.ne, n + nr);
    c1.columns_mut(0, n).copy_from(&p.c1());
    let mut d11 = p.d11();
    let mut c2 = DMatrix::zeros(p.ny, n + nr);
    c2.columns_mut(0, n).copy_from(&p.c2());
    for (k, &j) in cols.iter().enumerate() {
        let xr = n + k;
        for i in 0..n {
            a[(i, xr)] = b1[(i, j)];
            b1[(i, j)] = 0.0;
        }
        for i in 0..p.ne {
            c1[(i, xr)] = d11[(i, j)];
            d11[(i, j)] = 0.0;
        }
        a[(xr, xr)] = -1.0 / tau;
        b1[(xr, j)] = 1.0 / tau;
    }
    GenPlant::from_parts(a, &b1, &b2, &c1, &c2, &d11, &p.d12(), &p.d21(), &p.d22())
}

/// The controller of [`replica_controller`] on a [`with_command_filter`] plant, with its output
/// taken from the replica of the filter state (the last `nu` controller states): `CK` selects
/// them, `DK = 0`. On the plant without the filter this is the same closed loop.
pub fn filtered_output(k: &Controller, nu: usize) -> Controller {
    let nk = k.ak.nrows();
    let mut ck = DMatrix::zeros(nu, nk);
    for i in 0..nu {
        ck[(i, nk - nu + i)] = 1.0;
    }
    Controller {
        ak: k.ak.clone(),
        bk: k.bk.clone(),
        ck,
        dk: DMatrix::zeros(nu, k.bk.ncols()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::{closed_loop, hinf_norm, spectral_abscissa};

    /// A two-state plant with an actuator lag: x1 measured, x2 (the actuator) replicated.
    fn lag_plant(a1: f64) -> GenPlant {
        // x1' = a1 x1 + x2 + d1, x2' = -20 x2 + 20 u; e = (x1, 0.1 u); y = (x1 + 0.01 d2).
        let a = DMatrix::from_row_slice(2, 2, &[a1, 1.0, 0.0, -20.0]);
        let b1 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let b2 = DMatrix::from_row_slice(2, 1, &[0.0, 20.0]);
        let c1 = DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]);
        let d11 = DMatrix::zeros(2, 2);
        let d12 = DMatrix::from_row_slice(2, 1, &[0.0, 0.1]);
        let c2 = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
        let d21 = DMatrix::from_row_slice(1, 2, &[0.0, 0.01]);
        GenPlant::from_parts(
            a,
            &b1,
            &b2,
            &c1,
            &c2,
            &d11,
            &d12,
            &d21,
            &DMatrix::zeros(1, 1),
        )
    }

    /// [`lag_plant`] with a disturbance that also reaches the error directly (D11 != 0 in a row
    /// the control does not reach) and a second, stable mode driven by it.
    fn coupled_plant() -> GenPlant {
        let a = DMatrix::from_row_slice(3, 3, &[2.0, 1.0, 0.5, 0.0, -20.0, 0.0, 0.0, 0.0, -3.0]);
        let b1 = DMatrix::from_row_slice(3, 2, &[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]);
        let b2 = DMatrix::from_row_slice(3, 1, &[0.0, 20.0, 0.0]);
        let c1 = DMatrix::from_row_slice(2, 3, &[1.0, 0.0, 0.2, 0.0, 0.0, 0.0]);
        let d11 = DMatrix::from_row_slice(2, 2, &[0.0, 0.1, 0.0, 0.0]);
        let d12 = DMatrix::from_row_slice(2, 1, &[0.0, 0.1]);
        GenPlant::from_parts(
            a,
            &b1,
            &b2,
            &c1,
            &DMatrix::from_row_slice(1, 3, &[1.0, 0.0, 0.0]),
            &d11,
            &d12,
            &DMatrix::zeros(1, 2),
            &DMatrix::zeros(1, 1),
        )
    }

    #[test]
    fn the_riccati_gamma_star_is_the_optimum_the_lmi_reaches() {
        let grid = GridPlant {
            points: vec![vec![0.0]],
            plants: vec![coupled_plant()],
        };
        // The LMI's own stage 1.
        let mut opt = Options::new(Basis::constant(1), &[0.0]);
        opt.backoff = None;
        let lmi = synthesize(&grid, &opt).unwrap();
        // The bisection on the same balanced, normalized plant.
        let norm = lmi.normalized(&grid.plants[0]).unwrap();
        let bis = crate::riccati::gamma_star(&lmi_data(&norm), 1e-8, 1e6).unwrap();
        // No LMI point certifies less than the optimum (clarabel's stage 1 stops at about 1e-6
        // relative of it on a problem this small)...
        assert!(
            bis.gamma <= lmi.gamma_star * (1.0 + 1e-6),
            "Riccati {} > LMI {}",
            bis.gamma,
            lmi.gamma_star
        );
        assert!(bis.gamma >= lmi.gamma_star * (1.0 - 1e-3));
        // ... and the LMI is feasible, with its a-posteriori check, just above the bisection's
        // gamma*: the back-off stage of a synthesis that takes gamma* from the bisection.
        let mut opt = Options::new(Basis::constant(1), &[0.0]);
        opt.backoff = Some(1.001);
        let s = synthesize(&grid, &opt).unwrap();
        assert!(
            s.stage1.status.starts_with("Riccati"),
            "{}",
            s.stage1.status
        );
        assert!(s.stage2.as_ref().unwrap().check_passed);
        assert!(s.gamma <= 1.001 * s.gamma_star * (1.0 + 1e-9));
        // The gain's closed loop: within its certificate, and not better than the optimum.
        let f = s.gain(&[0.0], &grid.plants[0]).unwrap();
        let sf = state_feedback_loop(&grid.plants[0], &f, &s.inputs);
        assert!(spectral_abscissa(&sf.a) < 0.0);
        let h = hinf_norm(&sf, 1e-9).value;
        assert!(h <= s.gamma * (1.0 + 1e-6), "{h} > {}", s.gamma);
        assert!(
            h >= bis.lower * (1.0 - 1e-6),
            "{h} below the optimum {}",
            bis.lower
        );
    }

    #[test]
    fn the_gain_meets_its_certificate_and_the_replica_loop_equals_it() {
        let grid = GridPlant {
            points: vec![vec![0.0]],
            plants: vec![lag_plant(2.0)],
        };
        let mut opt = Options::new(Basis::constant(1), &[0.0]);
        opt.backoff = None;
        let s = synthesize(&grid, &opt).unwrap();
        // The measurement-noise column drops out of the state-feedback problem.
        assert_eq!(s.inputs, vec![0]);
        let f = s.gain(&[0.0], &grid.plants[0]).unwrap();
        let sf = state_feedback_loop(&grid.plants[0], &f, &[0]);
        assert!(spectral_abscissa(&sf.a) < 0.0);
        let h = hinf_norm(&sf, 1e-8).value;
        // The LMI certifies ||T_ed|| <= gamma; at the optimum the bound is nearly tight
        // (clarabel's accuracy, about 1e-6 relative, and the strictness margin).
        assert!(h <= s.gamma * (1.0 + 1e-6), "{h} > {}", s.gamma);
        assert!(h >= s.gamma * (1.0 - 1e-3), "{h} << {}", s.gamma);
        // The replica controller: x1 = y, the actuator run inside, no exogenous input on it.
        let r = Readout {
            k: 1,
            t: DMatrix::from_element(1, 1, 1.0),
            g: DMatrix::zeros(1, 1),
        };
        let k = replica_controller(&grid.plants[0], &f, &r);
        assert_eq!((k.ak.nrows(), k.bk.ncols(), k.ck.nrows()), (1, 1, 1));
        let cl = closed_loop(&grid.plants[0], &k);
        assert!(spectral_abscissa(&cl.a) < 0.0);
        // From d1 the loops are the same (the replica error is never excited).
        let cl1 = crate::analysis::Ss {
            b: cl.b.columns(0, 1).into_owned(),
            d: cl.d.columns(0, 1).into_owned(),
            ..cl
        };
        let h1 = hinf_norm(&cl1, 1e-8).value;
        assert!((h1 - h).abs() <= 1e-6 * h, "{h1} vs {h}");
    }

    #[test]
    fn a_reference_filter_is_a_first_order_lag_on_that_input_and_nothing_else() {
        let p = lag_plant(-3.0);
        let tau = 0.05;
        let pr = with_reference_filter(&p, &[0], tau);
        assert_eq!(pr.n(), p.n() + 1);
        // Open loop (u = 0) from d -> e: column 0 gains 1 / (tau s + 1), column 1 is unchanged.
        let ol = |g: &GenPlant| crate::analysis::Ss {
            a: g.a.clone(),
            b: g.b1(),
            c: g.c1(),
            d: g.d11(),
        };
        for w in [0.1, 3.0, 40.0] {
            let (h0, h1) = (ol(&p).freqresp(w), ol(&pr).freqresp(w));
            let lag = nalgebra::Complex::new(1.0, tau * w).inv();
            for i in 0..p.ne {
                assert!(
                    (h1[(i, 0)] - h0[(i, 0)] * lag).norm() < 1e-12,
                    "w {w} row {i}"
                );
                assert!((h1[(i, 1)] - h0[(i, 1)]).norm() < 1e-12, "w {w} row {i}");
            }
        }
    }

    #[test]
    fn a_command_filter_makes_the_realized_controller_strictly_proper() {
        let p = lag_plant(2.0);
        let pf = with_command_filter(&p, 0.002, 0.1);
        let grid = GridPlant {
            points: vec![vec![0.0]],
            plants: vec![pf.clone()],
        };
        let s = synthesize(&grid, &Options::new(Basis::constant(1), &[0.0])).unwrap();
        let f = s.gain(&[0.0], &pf).unwrap();
        let sf = state_feedback_loop(&pf, &f, &[0]);
        let h = hinf_norm(&sf, 1e-8).value;
        assert!(h <= s.gamma * (1.0 + 1e-6), "{h} > {}", s.gamma);
        let r = Readout {
            k: 1,
            t: DMatrix::from_element(1, 1, 1.0),
            g: DMatrix::zeros(2, 1),
        };
        let k = filtered_output(&replica_controller(&pf, &f, &r), 1);
        assert_eq!(k.dk, DMatrix::zeros(1, 1));
        // On the plant without the filter, from d1, the loop is the designed one (the filter's
        // own error row is not an error of the original plant: compare the shared rows).
        let cl = closed_loop(&p, &k);
        assert!(spectral_abscissa(&cl.a) < 0.0);
        let cl1 = crate::analysis::Ss {
            b: cl.b.columns(0, 1).into_owned(),
            d: cl.d.columns(0, 1).into_owned(),
            ..cl
        };
        let sf1 = crate::analysis::Ss {
            c: sf.c.rows(0, 2).into_owned(),
            d: sf.d.rows(0, 2).into_owned(),
            ..sf
        };
        let (h1, h2) = (hinf_norm(&cl1, 1e-8).value, hinf_norm(&sf1, 1e-8).value);
        assert!((h1 - h2).abs() <= 1e-6 * h2, "{h1} vs {h2}");
    }

    #[test]
    fn an_affine_x_gives_a_rate_free_gain_that_certifies_every_vertex() {
        // x1' = rho x1 + x2 + d over rho in [-1, 3] with |rho_dot| <= 1.
        let pts: Vec<Vec<f64>> = [-1.0, 0.0, 1.0, 2.0, 3.0]
            .iter()
            .map(|r| vec![*r])
            .collect();
        let grid = GridPlant {
            plants: pts.iter().map(|r| lag_plant(r[0])).collect(),
            points: pts.clone(),
        };
        let affine = Basis {
            names: vec!["1".into(), "rho".into()],
            funcs: vec![
                std::sync::Arc::new(|_r: &[f64]| (1.0, vec![0.0])),
                std::sync::Arc::new(|r: &[f64]| (r[0], vec![1.0])),
            ],
        };
        let s = synthesize(&grid, &Options::new(affine, &[1.0])).unwrap();
        let c = Options::new(Basis::constant(1), &[1.0]);
        let s0 = synthesize(&grid, &c).unwrap();
        // The affine X can only do better than the constant one (it contains it).
        assert!(s.gamma_star <= s0.gamma_star * (1.0 + 1e-6));
        for (rho, p) in pts.iter().zip(&grid.plants) {
            let f = s.gain(rho, p).unwrap();
            let sf = state_feedback_loop(p, &f, &[0]);
            assert!(spectral_abscissa(&sf.a) < 0.0, "unstable at {rho:?}");
            // Frozen-rho norms are within the certificate (which also covers rho moving).
            let h = hinf_norm(&sf, 1e-8).value;
            assert!(h <= s.gamma * (1.0 + 1e-6), "{h} > {} at {rho:?}", s.gamma);
        }
        assert!(s.check_at(&grid).unwrap().holds());
    }
}
