//! A small LMI engine on top of clarabel's PSD-triangle cones (docs/synthesis.md 7.2, 7.3, 7.5).
//!
//! - Decision variables are scalars; a symmetric `n x n` matrix variable ([`SymVar`]) is `n(n+1)/2`
//!   scalars, its entry `(i, j)`, `i <= j`, at `offset + j(j+1)/2 + i` (the svec triangle order,
//!   unscaled): `X = sum_{i<=j} x_ij E_ij` with `E_ii = e_i e_i'` and `E_ij = e_i e_j' + e_j e_i'`.
//! - An [`Lmi`] is a symmetric block matrix `F(x) = F0 + sum_k x_k F_k` with a sense: `F(x) < 0`
//!   ([`Sense::Neg`]) or `F(x) > 0` ([`Sense::Pos`]) and a strictness margin `eps`. Terms are added
//!   per block `(bi, bj)` and mirrored, so only one triangle of blocks needs to be given.
//! - [`Problem::solve`] writes every LMI as `S(x) = -s T F(x) T / c - eps I ⪰ 0` (s = +1 for `Neg`,
//!   -1 for `Pos`): `T` is a diagonal congruence that equilibrates the LMI's entries (symmetric
//!   Ruiz scaling, [`Lmi::congruence`]; it leaves the feasible set unchanged) and `c` the largest
//!   absolute entry of `T F0 T` and all `T F_k T` (the per-LMI normalization of 7.5), i.e.
//!   clarabel's `A x + s = b` with `b = svec(-s T F0 T/c - eps I)` and column `k` of `A` equal to
//!   `svec(s T F_k T / c)`; svec is the upper triangle column by column with
//!   off-diagonal entries times sqrt(2) (7.2). Linear scalar inequalities go into a nonnegative
//!   cone. Settings: chordal decomposition off, faer KKT, `max_iter` 500.
//! - The solver status is reported but never trusted: [`Problem::check`] evaluates every LMI at the
//!   returned point and gives its extreme eigenvalue in the LMI's own sense (must be negative).

use crate::error::AlgorithmError;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::DMatrix;
use std::collections::HashMap;

/// A symmetric matrix decision variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SymVar {
    /// Index of its first scalar.
    pub offset: usize,
    /// Dimension.
    pub n: usize,
}

impl SymVar {
    /// Scalar index of entry `(i, j)` (either order).
    pub fn index(&self, i: usize, j: usize) -> usize {
        let (i, j) = if i <= j { (i, j) } else { (j, i) };
        self.offset + j * (j + 1) / 2 + i
    }
    /// Number of scalars.
    pub fn len(&self) -> usize {
        self.n * (self.n + 1) / 2
    }
    /// True for a 0 x 0 variable.
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }
    /// The matrix value at the solution `x`.
    pub fn value(&self, x: &[f64]) -> DMatrix<f64> {
        DMatrix::from_fn(self.n, self.n, |i, j| x[self.index(i, j)])
    }
}

/// The sense of an LMI.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Sense {
    /// `F(x) ≺ 0`.
    Neg,
    /// `F(x) ≻ 0`.
    Pos,
}

/// A symmetric linear matrix inequality in block form.
#[derive(Debug, Clone)]
pub struct Lmi {
    /// A label for reports (e.g. `"X-LMI point 3 vertex 1"`).
    pub label: String,
    /// Block sizes.
    pub blocks: Vec<usize>,
    /// Strictness margin: `-s F(x) ⪰ eps I` after normalization.
    pub eps: f64,
    /// The sense.
    pub sense: Sense,
    offsets: Vec<usize>,
    dim: usize,
    /// Upper-triangle entries `(p, q) p <= q` of the constant term.
    f0: HashMap<(usize, usize), f64>,
    /// Upper-triangle entries of the variable terms: (var, p, q) -> value.
    fk: HashMap<(usize, usize, usize), f64>,
}

impl Lmi {
    /// A zero LMI with the given block sizes.
    pub fn new(label: impl Into<String>, blocks: &[usize], sense: Sense, eps: f64) -> Lmi {
        let mut offsets = Vec::with_capacity(blocks.len());
        let mut dim = 0;
        for &b in blocks {
            offsets.push(dim);
            dim += b;
        }
        Lmi {
            label: label.into(),
            blocks: blocks.to_vec(),
            eps,
            sense,
            offsets,
            dim,
            f0: HashMap::new(),
            fk: HashMap::new(),
        }
    }

    /// Total dimension.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Adds a general block term `t` (rows of block `bi`, columns of block `bj`) to the map
    /// `sink(p, q, value)` in upper-triangle form; `herm` on a diagonal block adds `t + t'`
    /// (otherwise `t` must be symmetric there).
    fn place(
        &self,
        bi: usize,
        bj: usize,
        t: &DMatrix<f64>,
        herm: bool,
        mut sink: impl FnMut(usize, usize, f64),
    ) {
        assert_eq!(
            t.nrows(),
            self.blocks[bi],
            "{}: rows of block ({bi},{bj})",
            self.label
        );
        assert_eq!(
            t.ncols(),
            self.blocks[bj],
            "{}: cols of block ({bi},{bj})",
            self.label
        );
        let (ri, cj) = (self.offsets[bi], self.offsets[bj]);
        if bi == bj {
            for b in 0..t.ncols() {
                for a in 0..=b {
                    let v = if herm {
                        t[(a, b)] + t[(b, a)]
                    } else {
                        t[(a, b)]
                    };
                    if v != 0.0 {
                        sink(ri + a, ri + b, v);
                    }
                }
            }
        } else {
            for a in 0..t.nrows() {
                for b in 0..t.ncols() {
                    let v = t[(a, b)];
                    if v != 0.0 {
                        let (p, q) = if bi < bj {
                            (ri + a, cj + b)
                        } else {
                            (cj + b, ri + a)
                        };
                        sink(p, q, v);
                    }
                }
            }
        }
    }

    /// Adds the constant `m` to block `(bi, bj)` (and `m'` to `(bj, bi)`); `herm` on a diagonal
    /// block adds `m + m'`.
    pub fn add_const(&mut self, bi: usize, bj: usize, m: &DMatrix<f64>, herm: bool) {
        let mut tmp = Vec::new();
        self.place(bi, bj, m, herm, |p, q, v| tmp.push((p, q, v)));
        for (p, q, v) in tmp {
            *self.f0.entry((p, q)).or_insert(0.0) += v;
        }
    }

    /// Adds `x_k · m` to block `(bi, bj)` (mirrored as [`Lmi::add_const`]).
    pub fn add_scalar(&mut self, bi: usize, bj: usize, k: usize, m: &DMatrix<f64>, herm: bool) {
        let mut tmp = Vec::new();
        self.place(bi, bj, m, herm, |p, q, v| tmp.push((p, q, v)));
        for (p, q, v) in tmp {
            *self.fk.entry((k, p, q)).or_insert(0.0) += v;
        }
    }

    /// Adds `c · L X R` to block `(bi, bj)` for the symmetric variable `X` (mirrored); with `herm`
    /// on a diagonal block it adds `c (L X R + (L X R)')`.
    #[allow(clippy::too_many_arguments)]
    pub fn add_sym(
        &mut self,
        bi: usize,
        bj: usize,
        l: &DMatrix<f64>,
        x: SymVar,
        r: &DMatrix<f64>,
        c: f64,
        herm: bool,
    ) {
        if c == 0.0 {
            return;
        }
        assert_eq!(l.ncols(), x.n);
        assert_eq!(r.nrows(), x.n);
        let mut t = DMatrix::zeros(l.nrows(), r.ncols());
        for j in 0..x.n {
            for i in 0..=j {
                // L E_ij R = L[:,i] R[j,:] + L[:,j] R[i,:] (once on the diagonal).
                t.fill(0.0);
                t.ger(c, &l.column(i), &r.row(j).transpose(), 0.0);
                if i != j {
                    t.ger(c, &l.column(j), &r.row(i).transpose(), 1.0);
                }
                self.add_scalar(bi, bj, x.index(i, j), &t, herm);
            }
        }
    }

    /// `F(x)` as a dense symmetric matrix.
    pub fn eval(&self, x: &[f64]) -> DMatrix<f64> {
        let mut m = DMatrix::zeros(self.dim, self.dim);
        for (&(p, q), &v) in &self.f0 {
            m[(p, q)] += v;
            if p != q {
                m[(q, p)] += v;
            }
        }
        for (&(k, p, q), &v) in &self.fk {
            let w = v * x[k];
            m[(p, q)] += w;
            if p != q {
                m[(q, p)] += w;
            }
        }
        m
    }

    /// The diagonal congruence `T = diag(t)` that equilibrates this LMI (symmetric Ruiz scaling of
    /// the entry magnitudes `max(|F0_pq|, max_k |Fk_pq|)`: a few sweeps of `t_p <- t_p / sqrt(max_q
    /// t_p M_pq t_q)`, powers of two so the scaling itself adds no round-off). `T F(x) T ≺ 0` iff
    /// `F(x) ≺ 0`, so the feasible set is unchanged; what changes is the conditioning of the cone
    /// constraint the solver sees. Without it an LMI whose entries span many decades (the HSSV
    /// Y-LMI: `C2'C2` of the normalized gyro channels is about 1e8 against O(1) elsewhere) loses
    /// its small entries below the solver's relative accuracy, and the interior-point iteration
    /// stalls or returns points that fail the a-posteriori check.
    pub fn congruence(&self) -> Vec<f64> {
        let mut mag = vec![0.0f64; 0];
        mag.resize(self.dim * self.dim, 0.0);
        let mut put = |p: usize, q: usize, v: f64| {
            let a = v.abs();
            let (i, j) = (p * self.dim + q, q * self.dim + p);
            mag[i] = mag[i].max(a);
            mag[j] = mag[j].max(a);
        };
        for (&(p, q), &v) in &self.f0 {
            put(p, q, v);
        }
        for (&(_, p, q), &v) in &self.fk {
            put(p, q, v);
        }
        let mut t = vec![1.0f64; self.dim];
        for _ in 0..EQUILIBRATION_SWEEPS {
            let mut done = true;
            let r: Vec<f64> = (0..self.dim)
                .map(|p| {
                    (0..self.dim).fold(0.0f64, |m, q| m.max(t[p] * mag[p * self.dim + q] * t[q]))
                })
                .collect();
            for p in 0..self.dim {
                if r[p] > 0.0 {
                    // Round the correction to a power of two.
                    let f = 2f64.powi((-0.5 * r[p].log2()).round() as i32);
                    if f != 1.0 {
                        done = false;
                    }
                    t[p] *= f;
                }
            }
            if done {
                break;
            }
        }
        t
    }

    /// The largest absolute entry of `T F0 T` and all `T F_k T` for the congruence `t` of
    /// [`Lmi::congruence`] (the normalization constant, at least the smallest positive normal
    /// number).
    fn scale_with(&self, t: &[f64]) -> f64 {
        self.f0
            .iter()
            .map(|(&(p, q), v)| v * t[p] * t[q])
            .chain(self.fk.iter().map(|(&(_, p, q), v)| v * t[p] * t[q]))
            .fold(f64::MIN_POSITIVE, |m, v| m.max(v.abs()))
    }

    /// The extreme eigenvalue in the LMI's sense at `x`: `max eig F` for `Neg`, `max eig (-F)` for
    /// `Pos`; it must be negative. Returned raw (`F` as built) and for the equilibrated,
    /// normalized `T F T / c` the solver sees ([`Lmi::congruence`] and the largest entry after it). Both have the
    /// sign of the same question; the second is the better-conditioned evaluation of it.
    pub fn margin(&self, x: &[f64]) -> (f64, f64) {
        let mut f = self.eval(x);
        if self.sense == Sense::Pos {
            f.neg_mut();
        }
        let raw = f.clone().symmetric_eigenvalues().max();
        let t = self.congruence();
        let c = self.scale_with(&t);
        let g = DMatrix::from_fn(self.dim, self.dim, |p, q| f[(p, q)] * t[p] * t[q] / c);
        (raw, g.symmetric_eigenvalues().max())
    }
}

/// Sweeps of the symmetric Ruiz equilibration of [`Lmi::congruence`].
const EQUILIBRATION_SWEEPS: usize = 20;

/// A linear scalar inequality `sum a_k x_k <= b`.
#[derive(Debug, Clone)]
pub struct LinIneq {
    /// Coefficients `(k, a_k)`.
    pub coeffs: Vec<(usize, f64)>,
    /// Right-hand side.
    pub rhs: f64,
}

/// An LMI problem: minimize `c' x` subject to LMIs and linear inequalities.
#[derive(Debug, Clone, Default)]
pub struct Problem {
    nvar: usize,
    /// The LMIs.
    pub lmis: Vec<Lmi>,
    /// The linear inequalities.
    pub ineqs: Vec<LinIneq>,
    /// The objective `c` (minimized), sparse.
    pub objective: Vec<(usize, f64)>,
    /// Threads clarabel's faer factorization may use (0: its default, all cores). A caller that
    /// solves several problems side by side sets 1, so that the solves do not contend.
    pub max_threads: u32,
}

/// The outcome of a solve.
#[derive(Debug, Clone)]
pub struct Solution {
    /// The primal point.
    pub x: Vec<f64>,
    /// clarabel's status (informative only).
    pub status: SolverStatus,
    /// Objective value.
    pub objective: f64,
    /// clarabel's solve time \[s\].
    pub solve_time: f64,
    /// Wall time of setup + solve \[s\].
    pub wall_time: f64,
    /// Interior-point iterations.
    pub iterations: u32,
}

/// Problem size counters (docs/synthesis.md 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Size {
    /// Scalar decision variables.
    pub variables: usize,
    /// PSD cones.
    pub psd_cones: usize,
    /// Rows of `A` (cone rows, PSD and nonnegative).
    pub rows: usize,
    /// Largest LMI dimension.
    pub max_block: usize,
}

/// The a-posteriori check of every LMI.
#[derive(Debug, Clone)]
pub struct Check {
    /// Worst raw extreme eigenvalue over all LMIs (in their sense; must be < 0).
    pub worst: f64,
    /// Worst normalized extreme eigenvalue.
    pub worst_normalized: f64,
    /// The label of the worst LMI (normalized measure).
    pub worst_label: String,
    /// Worst linear-inequality violation `max(a'x - b)` (must be <= 0).
    pub worst_ineq: f64,
}

impl Check {
    /// True when every LMI holds strictly and every scalar inequality to `1e-7` (these only
    /// bound g and t, whose values are reported as they are).
    pub fn holds(&self) -> bool {
        self.worst < 0.0 && self.worst_normalized < 0.0 && self.worst_ineq <= 1e-7
    }
}

impl Problem {
    /// An empty problem.
    pub fn new() -> Problem {
        Problem::default()
    }
    /// Number of scalar variables.
    pub fn nvar(&self) -> usize {
        self.nvar
    }
    /// A new scalar variable.
    pub fn scalar(&mut self) -> usize {
        self.nvar += 1;
        self.nvar - 1
    }
    /// A new symmetric `n x n` variable.
    pub fn sym(&mut self, n: usize) -> SymVar {
        let v = SymVar {
            offset: self.nvar,
            n,
        };
        self.nvar += v.len();
        v
    }
    /// Adds an LMI.
    pub fn push(&mut self, lmi: Lmi) {
        self.lmis.push(lmi);
    }

    /// The size counters.
    pub fn size(&self) -> Size {
        let rows: usize = self.lmis.iter().map(|l| l.dim * (l.dim + 1) / 2).sum();
        Size {
            variables: self.nvar,
            psd_cones: self.lmis.len(),
            rows: rows + self.ineqs.len(),
            max_block: self.lmis.iter().map(Lmi::dim).max().unwrap_or(0),
        }
    }

    /// Solves with clarabel (settings of docs/synthesis.md 7.5) from scratch.
    pub fn solve(&self, verbose: bool) -> Result<Solution, AlgorithmError> {
        let start = std::time::Instant::now();
        let mut ti = Vec::new();
        let mut tj = Vec::new();
        let mut tv = Vec::new();
        let mut b = Vec::new();
        let mut cones = Vec::new();
        let sq2 = std::f64::consts::SQRT_2;
        let mut row0 = 0;
        for l in &self.lmis {
            let t = l.congruence();
            let c = l.scale_with(&t);
            let s = match l.sense {
                Sense::Neg => 1.0,
                Sense::Pos => -1.0,
            } / c;
            let m = l.dim;
            let tri = m * (m + 1) / 2;
            let svec = |p: usize, q: usize| q * (q + 1) / 2 + p;
            let mut bl = vec![0.0; tri];
            for p in 0..m {
                bl[svec(p, p)] = -l.eps;
            }
            for (&(p, q), &v) in &l.f0 {
                let w = if p == q { 1.0 } else { sq2 } * t[p] * t[q];
                bl[svec(p, q)] -= s * v * w;
            }
            for (&(k, p, q), &v) in &l.fk {
                let w = if p == q { 1.0 } else { sq2 } * t[p] * t[q];
                ti.push(row0 + svec(p, q));
                tj.push(k);
                tv.push(s * v * w);
            }
            b.extend(bl);
            cones.push(SupportedConeT::PSDTriangleConeT(m));
            row0 += tri;
        }
        if !self.ineqs.is_empty() {
            for (r, ineq) in self.ineqs.iter().enumerate() {
                for &(k, a) in &ineq.coeffs {
                    ti.push(row0 + r);
                    tj.push(k);
                    tv.push(a);
                }
                b.push(ineq.rhs);
            }
            cones.push(SupportedConeT::NonnegativeConeT(self.ineqs.len()));
            row0 += self.ineqs.len();
        }
        let a = CscMatrix::new_from_triplets(row0, self.nvar, ti, tj, tv);
        let p = CscMatrix::zeros((self.nvar, self.nvar));
        let mut q = vec![0.0; self.nvar];
        for &(k, c) in &self.objective {
            q[k] += c;
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(verbose)
            .max_iter(500)
            .chordal_decomposition_enable(false)
            .direct_solve_method("faer".to_string())
            .max_threads(self.max_threads)
            .build()
            .map_err(|e| AlgorithmError::Solver {
                stage: "settings",
                message: format!("{e:?}"),
            })?;
        let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings).map_err(|e| {
            AlgorithmError::Solver {
                stage: "setup",
                message: e.to_string(),
            }
        })?;
        solver.solve();
        let sol = &solver.solution;
        Ok(Solution {
            x: sol.x.clone(),
            status: sol.status,
            objective: sol.obj_val,
            solve_time: sol.solve_time,
            wall_time: start.elapsed().as_secs_f64(),
            iterations: sol.iterations,
        })
    }

    /// The a-posteriori check at `x` (independent of the solver's status and of its scaling).
    pub fn check(&self, x: &[f64]) -> Check {
        let mut c = Check {
            worst: f64::NEG_INFINITY,
            worst_normalized: f64::NEG_INFINITY,
            worst_label: String::new(),
            worst_ineq: f64::NEG_INFINITY,
        };
        for l in &self.lmis {
            let (raw, norm) = l.margin(x);
            c.worst = c.worst.max(raw);
            if norm > c.worst_normalized {
                c.worst_normalized = norm;
                c.worst_label = l.label.clone();
            }
        }
        for ineq in &self.ineqs {
            let v: f64 = ineq.coeffs.iter().map(|&(k, a)| a * x[k]).sum::<f64>() - ineq.rhs;
            c.worst_ineq = c.worst_ineq.max(v);
        }
        c
    }
}

/// Pins OpenBLAS (used by clarabel's dense PSD-cone kernels) to one thread (docs/synthesis.md 7.5:
/// the blocks are small and threads only add overhead). Safe to call repeatedly.
pub fn single_thread_blas() {
    unsafe extern "C" {
        fn openblas_set_num_threads(n: std::ffi::c_int);
    }
    // SAFETY: a plain setter of OpenBLAS's thread count, taking an int; the static libopenblas that
    // clarabel links through openblas-src exports it.
    unsafe { openblas_set_num_threads(1) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn svec_index_is_upper_triangle_column_by_column() {
        let v = SymVar { offset: 10, n: 3 };
        let order: Vec<usize> = [(0, 0), (0, 1), (1, 1), (0, 2), (1, 2), (2, 2)]
            .iter()
            .map(|&(i, j)| v.index(i, j) - 10)
            .collect();
        assert_eq!(order, vec![0, 1, 2, 3, 4, 5]);
        assert_eq!(v.index(2, 1), v.index(1, 2));
    }

    #[test]
    fn add_sym_builds_l_x_r() {
        let mut p = Problem::new();
        let x = p.sym(2);
        let l = DMatrix::from_row_slice(3, 2, &[1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
        let r = DMatrix::from_row_slice(2, 1, &[0.5, -1.0]);
        let mut lmi = Lmi::new("t", &[3, 1], Sense::Neg, 0.0);
        lmi.add_sym(0, 1, &l, x, &r, 2.0, false);
        let xv = [0.3, -0.7, 1.1];
        let xm = x.value(&xv);
        let want = &l * &xm * &r * 2.0;
        let f = lmi.eval(&xv);
        for a in 0..3 {
            assert!((f[(a, 3)] - want[(a, 0)]).abs() < 1e-14);
            assert!((f[(3, a)] - want[(a, 0)]).abs() < 1e-14);
        }
    }

    #[test]
    fn congruence_equilibrates_without_changing_the_sign() {
        // F = [-1e8, 1; 1, -x]: F < 0 iff x > 1e-8.
        let mut p = Problem::new();
        let x = p.scalar();
        let mut lmi = Lmi::new("t", &[1, 1], Sense::Neg, 0.0);
        lmi.add_const(0, 0, &DMatrix::from_element(1, 1, -1e8), false);
        lmi.add_const(1, 0, &DMatrix::from_element(1, 1, 1.0), false);
        lmi.add_scalar(1, 1, x, &DMatrix::from_element(1, 1, -1.0), false);
        let t = lmi.congruence();
        // Every row of T|F|T has its largest entry within a factor 2 of 1 (powers of two).
        let m = [[1e8, 1.0], [1.0, 1.0]];
        for r in 0..2 {
            let big = (0..2).fold(0.0f64, |a, c| a.max(t[r] * m[r][c] * t[c]));
            assert!((0.25..=2.0).contains(&big), "row {r}: {big}");
        }
        // Both measures agree on either side of x = 1e-8.
        for (xv, neg) in [(0.0, false), (0.5e-8, false), (2e-8, true), (1e-3, true)] {
            let (raw, eq) = lmi.margin(&[xv]);
            assert_eq!(raw < 0.0, neg, "raw {raw} at {xv}");
            assert_eq!(eq < 0.0, neg, "equilibrated {eq} at {xv}");
        }
    }
}
