//! The LPV controller runtime shipped in `HssvLpvController.fmu` (docs/interfaces.md 3 and 5,
//! docs/synthesis.md 1.4, 3.3, 4.1). Pure Rust, no FMI: the adapter in `crate::fmus::controller`
//! only maps variables onto [`Inputs`] and [`Command`].
//!
//! What it evaluates, with ρ the scheduling parameters (data-file order), ρ̇ their rates and
//! y = (p_ref, q_ref, r_ref, p, q, r, alpha, beta) (a rate-only data file has no alpha and beta
//! columns; they are zero columns of BK and DK here, so the measurements do not act):
//!
//! ```text
//! ẋ_K = (AK0(ρ) + Σ_j ρ̇_j AK_j(ρ)) x_K + BK(ρ) y          (continuous time, original signals)
//! v   = CK(ρ) x_K + DK(ρ) y                                (5 virtual controls)
//! u   = u_trim(ρ) + mixer · v                              (6 physical deflections, absolute)
//! δ_c = clamp(u, −limits, +limits)                         (the commands the FMU outputs)
//! ```
//!
//! - **Interpolation.** Every gridded quantity is interpolated multilinearly in ρ on the (possibly
//!   non-uniform) breakpoints (the cell search and the weights: [`super::grid`], which the
//!   synthesis uses too); ρ is clamped to the gridded box first, so nothing is extrapolated
//!   (the first clamp of each parameter is reported once through the step's callback). The mixer is
//!   constant, so mixer·CK and mixer·DK are formed once per grid point at load time and
//!   interpolated (interpolation commutes with the constant product). u_trim scales as 1/V²
//!   (docs/interfaces.md 3): when a parameter is named `V`, V²·u_trim is interpolated and divided
//!   by V² of the clamped V. ρ̇ enters only when the data file has `AK_rho_dot`; it is clamped to
//!   the rate bounds (docs/synthesis.md 1.4: never extrapolate beyond the rate box).
//! - **Discretization.** The state is advanced by the exact zero-order-hold solution over the
//!   communication step h with y and ρ held: `exp([[A, B], [0, 0]]·h) = [[Φ, Γ], [0, I]]`,
//!   `x⁺ = Φ x + Γ y` (Padé scaling and squaring for the block-triangular generator;
//!   [`super::zoh`], which the synthesis uses too). The controller is stiff (‖AK‖ ≈ 3-6·10⁴ 1/s, docs/synthesis.md 4.1), so
//!   explicit integration would be unusable; the exact ZOH is stable for every h. Φ and Γ are
//!   cached and recomputed only when h (beyond round-off, [`STEP_DIGITS`]), the clamped ρ or the
//!   clamped ρ̇ change (in a speed sweep that is every step; [`LpvController::discretizations`]
//!   counts them). This exact path is the reference ([`LpvController::set_exact`]).
//! - **Rescheduling cheaply (the FMU's default, issue 11).** A matrix exponential costs some 60 µs
//!   for the shipped 25-state controller, and V moves every step in flight. Instead, every grid
//!   cell is divided into [`SUBDIVISIONS`] sub-cells per parameter; (Φ, Γ) are computed exactly (as
//!   above) at the corners of the sub-cell holding ρ, cached ([`NODE_CACHE`] nodes, reused by
//!   neighbouring sub-cells), and blended multilinearly inside it. Inside a grid cell the
//!   interpolated [A B] is affine in each parameter, so the blend's only error is the curvature of
//!   the exponential over one sub-cell, second order in its width Δ. `SUBDIVISIONS` = 256 makes Δ =
//!   0.039 m/s on the committed controller's 10 m/s cells (and 1e-5 in sigma): with 64 (Δ = 0.16
//!   m/s) the controller that holds the incidence at 5 mrad left w and alpha 2.9 times the
//!   1e-6-of-range bound off the exact path on the reference maneuver. Holding the last exact
//!   discretization instead errs to first order in the move. The closed loop stays within 1e-6 of
//!   every output's range of the exact path (`tests/closed_loop_accuracy.rs`). With a ρ̇ term
//!   (`AK_rho_dot` non-empty) the exact path is always used (ρ̇ would be one more interpolation
//!   dimension).
//! - **Anti-windup (conditioned ZOH state).** After each step the unsaturated command
//!   u⁺ = u_trim + mixer·(CK x⁺ + DK y) is formed; if channels S are beyond their limits, the new
//!   state is corrected by the least-norm Δx with (mixer·CK)_S Δx = −(u⁺ − clamp(u⁺))_S, so the
//!   unsaturated command of every saturated channel sits exactly on its limit. The controller state
//!   is thereby always consistent with the command actually applied (no state excursion beyond
//!   what the saturated command needs), and it cannot wind up in any direction the saturated
//!   channels see. Solved as the damped normal equations (C_S C_Sᵀ + εI) z = e, Δx = −C_Sᵀ z with
//!   ε = 1e-10·max diag(C_S C_Sᵀ), which also handles dependent rows (two fins of one virtual
//!   control saturated together).
//! - **Derivatives.** [`LpvController::jacobian`]: ∂δ_c/∂y = mixer·DK(ρ), with zero rows on saturated
//!   channels; ∂δ_c/∂ρ_j = the exact derivative of the multilinear interpolant (of u_trim, mixer·CK
//!   and mixer·DK), one-sided at grid lines (the cell above an interior grid line is used, the last
//!   cell at the upper edge), zero for a clamped parameter and on saturated channels.

use super::data::{ControllerData, DataError};
pub use super::grid::{Cell, MAX_PARAMS};
use super::grid::{Grid, GridError};
use super::zoh::ZohError;
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// Controller inputs y (p_ref, q_ref, r_ref, p, q, r, alpha, beta): [`super::data::MEASURED_INPUTS`].
pub const NY: usize = super::data::MEASURED_INPUTS.len();
/// Physical channels.
pub const NU: usize = 6;
/// Virtual controls.
pub const NV: usize = 5;

/// Why the runtime refuses controller data, a state or a step. The messages are those the
/// controller FMU logs (after the data file's name, or after the step's time and size).
#[derive(Debug, thiserror::Error)]
pub enum LpvError {
    /// The controller data file does not validate ([`ControllerData::validate`]).
    #[error(transparent)]
    Data(#[from] DataError),
    /// Not 1 to [`MAX_PARAMS`] scheduling parameters.
    #[error("{0} scheduling parameters; this runtime handles 1 to {MAX_PARAMS}")]
    ParameterCount(usize),
    /// Scheduling parameter `0` has an empty name.
    #[error("scheduling parameter {0} has an empty name")]
    EmptyName(usize),
    /// The first breakpoint of `V` is not positive (u_trim is interpolated as V² u_trim).
    #[error("breakpoints of V must be positive (u_trim is interpolated as V^2 u_trim), found {0}")]
    SpeedBreakpoint(f64),
    /// A rate bound is negative or not finite.
    #[error("rate_bounds must be finite and >= 0, found {0:?}")]
    RateBounds(Vec<f64>),
    /// The breakpoints do not make a grid.
    #[error(transparent)]
    Grid(#[from] GridError),
    /// `AK_rho_dot` is given at some grid points only.
    #[error("AK_rho_dot is given at some grid points but not at others")]
    PartialRateTerm,
    /// A state of the wrong length for [`LpvController::set_state`].
    #[error("controller state of length {found}, expected {expected}")]
    StateLength {
        /// The length given.
        found: usize,
        /// The number of controller states.
        expected: usize,
    },
    /// A step size that is not finite and positive.
    #[error("step h = {0} s must be finite and > 0")]
    Step(f64),
    /// A non-finite entry of a state, an input vector or of the state after a step.
    #[error("{what}[{index}] = {value} is not finite")]
    NotFinite {
        /// The vector (`inputs y`, `scheduling rho`, `controller state after the step`, ...).
        what: &'static str,
        /// The entry.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The zero-order hold refuses the step ([`super::zoh::discretize`]).
    #[error(transparent)]
    Zoh(#[from] ZohError),
    /// A broken internal invariant (a bug).
    #[error("internal: {0}")]
    Internal(&'static str),
}

/// Sub-cells per grid cell and parameter of the interpolated discretization (module docs).
pub const SUBDIVISIONS: usize = 256;
/// Discretized nodes kept by the interpolated discretization (2^parameters are in use at a time;
/// the rest serve the neighbouring sub-cells when the scheduling point moves back and forth).
pub const NODE_CACHE: usize = 32;

/// Significant digits to which a step size is kept for the discretization caches: steps that agree
/// to these digits are the same step, discretized at the same rounded size. A master computes h as
/// `(t + h) − t` in floating point, so a constant communication step arrives with round-off of a
/// few ulp of t: about 1e-12 of a 1 ms step at t = 2.5 s, and 1e-10 after some 400 s. Rounding
/// removes that noise, keeps every step a master specifies with at most this many digits exactly,
/// and changes (Φ, Γ) by about ε‖A h‖ for a relative change ε <= 5e-10 of h, far below the
/// interpolation error. Because the rounded step, not the first h that arrived, is discretized, a
/// cache rebuilt after an FMU state is restored gives the same (Φ, Γ) bit for bit.
pub const STEP_DIGITS: i32 = 9;

/// `h` rounded to [`STEP_DIGITS`] significant digits (see there).
pub fn canonical_step(h: f64) -> f64 {
    let scale = 10f64.powi(STEP_DIGITS - 1 - h.abs().log10().floor() as i32);
    let rounded = (h * scale).round() / scale;
    // Steps so small or large that the scale leaves the f64 range (1e-300 s, say) stay as given.
    if rounded.is_finite() && rounded != 0.0 {
        rounded
    } else {
        h
    }
}

/// The immutable part of a loaded controller: the data file and its interpolation tables.
#[derive(Debug)]
pub struct Tables {
    data: ControllerData,
    np: usize,
    nk: usize,
    /// The data file's breakpoints, for locating ρ and indexing the tables.
    grid: Grid,
    /// Index of the parameter named `V` (then V²·u_trim is tabulated).
    v_index: Option<usize>,
    has_rate: bool,
    /// Per grid point: AK0, AK_rho_dot (if any), BK, row-major.
    dyn_stride: usize,
    dyn_tab: Vec<f64>,
    /// Per grid point: mixer·CK (6 × nk), mixer·DK (6 × NY), column-major (one column of the six
    /// channels per controller state, then per input, so that a command is a sum of contiguous
    /// scaled columns), then (V²·)u_trim (6).
    out_stride: usize,
    out_tab: Vec<f64>,
    limits: [f64; NU],
}

impl Tables {
    /// Validates the data (dimensions, orders, finiteness) and builds the tables.
    pub fn new(data: ControllerData) -> Result<Tables, LpvError> {
        data.validate()?;
        let s = &data.scheduling;
        let np = s.names.len();
        if !(1..=MAX_PARAMS).contains(&np) {
            return Err(LpvError::ParameterCount(np));
        }
        if let Some(j) = s.names.iter().position(|n| n.is_empty()) {
            return Err(LpvError::EmptyName(j));
        }
        let v_index = s.names.iter().position(|n| n == "V");
        if let Some(j) = v_index
            && s.breakpoints[j][0] <= 0.0
        {
            return Err(LpvError::SpeedBreakpoint(s.breakpoints[j][0]));
        }
        if data
            .rate_bounds
            .iter()
            .any(|r| !(r.is_finite() && *r >= 0.0))
        {
            return Err(LpvError::RateBounds(data.rate_bounds.clone()));
        }
        let nk = data.n_states();
        let grid = Grid::new(s.breakpoints.clone())?;
        let has_rate = data.points.iter().any(|p| !p.ak_rho_dot.is_empty());
        if has_rate && data.points.iter().any(|p| p.ak_rho_dot.is_empty()) {
            return Err(LpvError::PartialRateTerm);
        }
        let n_rate = if has_rate { np } else { 0 };
        let dyn_stride = nk * nk * (1 + n_rate) + nk * NY;
        let out_stride = NU * nk + NU * NY + NU;
        let mut dyn_tab = Vec::with_capacity(dyn_stride * data.points.len());
        let mut out_tab = Vec::with_capacity(out_stride * data.points.len());
        let mix = &data.mixer;
        for p in &data.points {
            dyn_tab.extend(p.ak0.iter().flatten());
            for m in &p.ak_rho_dot {
                dyn_tab.extend(m.iter().flatten());
            }
            // BK and DK padded with zero columns for the inputs the data file does not use.
            let ny_data = data.inputs.len();
            for row in &p.bk {
                dyn_tab.extend((0..NY).map(|k| if k < ny_data { row[k] } else { 0.0 }));
            }
            for k in 0..nk {
                for row in mix {
                    out_tab.push((0..NV).map(|v| row[v] * p.ck[v][k]).sum());
                }
            }
            for k in 0..NY {
                for row in mix {
                    out_tab.push(if k < ny_data {
                        (0..NV).map(|v| row[v] * p.dk[v][k]).sum()
                    } else {
                        0.0
                    });
                }
            }
            let scale = v_index.map_or(1.0, |j| p.rho[j] * p.rho[j]);
            out_tab.extend(p.u_trim.iter().map(|u| scale * u));
        }
        let mut limits = [0.0; NU];
        limits.copy_from_slice(&data.limits);
        Ok(Tables {
            np,
            nk,
            grid,
            v_index,
            has_rate,
            dyn_stride,
            dyn_tab,
            out_stride,
            out_tab,
            limits,
            data,
        })
    }

    /// The data file this was built from.
    pub fn data(&self) -> &ControllerData {
        &self.data
    }

    /// Number of scheduling parameters.
    pub fn n_params(&self) -> usize {
        self.np
    }

    /// Number of controller states.
    pub fn n_states(&self) -> usize {
        self.nk
    }

    /// Whether the data file has the ρ̇ term (`AK_rho_dot` non-empty).
    pub fn has_rate_term(&self) -> bool {
        self.has_rate
    }

    /// Locates ρ (data order, first `n_params` entries) in the grid, clamping it to the box
    /// ([`Grid::locate`]).
    pub fn locate(&self, rho: &[f64; MAX_PARAMS]) -> Cell {
        self.grid.locate(rho)
    }

    /// Calls `f(flat point index, corner bits)` for every corner of a cell ([`Grid::corners`]).
    #[inline]
    fn corners(&self, c: &Cell, f: impl FnMut(usize, u32)) {
        self.grid.corners(c, f);
    }

    /// The multilinear weight of corner `bits` of cell `c` (or its derivative with respect to
    /// parameter `d`) ([`Cell::weight`]).
    #[inline]
    fn weight(&self, c: &Cell, bits: u32, d: Option<usize>) -> f64 {
        c.weight(bits, d)
    }

    /// `out = Σ_corners w · table[corner]`, with the multilinear weights (or their derivative with
    /// respect to parameter `d`).
    fn blend(&self, c: &Cell, table: &[f64], stride: usize, d: Option<usize>, out: &mut [f64]) {
        out.fill(0.0);
        self.corners(c, |idx, bits| {
            let w = self.weight(c, bits, d);
            if w != 0.0 {
                let row = &table[idx * stride..(idx + 1) * stride];
                for (o, v) in out.iter_mut().zip(row) {
                    *o += w * v;
                }
            }
        });
    }

    /// Interpolated output part at a cell: (mixer·CK, mixer·DK, (V²·)u_trim) flat.
    fn output_part(&self, c: &Cell, d: Option<usize>) -> Vec<f64> {
        let mut out = vec![0.0; self.out_stride];
        self.blend(c, &self.out_tab, self.out_stride, d, &mut out);
        out
    }

    /// The interpolated continuous-time matrices (AK(ρ, ρ̇), BK, mixer·CK, mixer·DK) and trim
    /// u_trim(ρ) at a point, as nalgebra matrices (for tests and diagnostics).
    pub fn matrices(&self, rho: &[f64; MAX_PARAMS], rho_dot: &[f64; MAX_PARAMS]) -> Matrices {
        let c = self.locate(rho);
        let (a, b) = self.dynamics(&c, &self.clamp_rate(rho_dot));
        let o = self.output_part(&c, None);
        let nk = self.nk;
        let cm = DMatrix::from_column_slice(NU, nk, &o[..NU * nk]);
        let dm = DMatrix::from_column_slice(NU, NY, &o[NU * nk..NU * nk + NU * NY]);
        (a, b, cm, dm, self.trim(&c, &o))
    }

    /// ρ̇ clamped to the rate box (zeros when the data file has no ρ̇ term).
    fn clamp_rate(&self, rho_dot: &[f64; MAX_PARAMS]) -> [f64; MAX_PARAMS] {
        let mut r = [0.0; MAX_PARAMS];
        if self.has_rate {
            for ((r, &rd), &b) in r.iter_mut().zip(rho_dot).zip(&self.data.rate_bounds) {
                *r = rd.clamp(-b, b);
            }
        }
        r
    }

    fn dynamics(&self, c: &Cell, rho_dot: &[f64; MAX_PARAMS]) -> (DMatrix<f64>, DMatrix<f64>) {
        let nk = self.nk;
        let mut v = vec![0.0; self.dyn_stride];
        self.blend(c, &self.dyn_tab, self.dyn_stride, None, &mut v);
        let mut a = DMatrix::from_row_slice(nk, nk, &v[..nk * nk]);
        if self.has_rate {
            for (j, &rd) in rho_dot.iter().enumerate().take(self.np) {
                let off = nk * nk * (1 + j);
                a += DMatrix::from_row_slice(nk, nk, &v[off..off + nk * nk]) * rd;
            }
        }
        let n_rate = if self.has_rate { self.np } else { 0 };
        let off = nk * nk * (1 + n_rate);
        let b = DMatrix::from_row_slice(nk, NY, &v[off..off + nk * NY]);
        (a, b)
    }

    /// u_trim from the blended output part (divides V²·u_trim by V² of the clamped V).
    fn trim(&self, c: &Cell, o: &[f64]) -> [f64; NU] {
        let mut u = [0.0; NU];
        u.copy_from_slice(&o[self.out_stride - NU..]);
        if let Some(j) = self.v_index {
            let v2 = c.rho[j] * c.rho[j];
            for x in &mut u {
                *x /= v2;
            }
        }
        u
    }

    /// The exact ZOH discretization of (A, B) over h: (Φ, Γ) ([`super::zoh::discretize`]).
    pub fn discretize(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        h: f64,
    ) -> Result<(DMatrix<f64>, DMatrix<f64>), ZohError> {
        super::zoh::discretize(a, b, h)
    }
}

/// The interpolated controller at a point: (AK(ρ, ρ̇), BK, mixer·CK, mixer·DK, u_trim).
pub type Matrices = (
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
    [f64; NU],
);

/// What the controller reads at a communication point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// (p_ref, q_ref, r_ref, p, q, r) in rad/s.
    pub y: [f64; NY],
    /// Scheduling values in data-file order (the first `n_params` entries are used).
    pub rho: [f64; MAX_PARAMS],
    /// Their rates (used only with the data file's `AK_rho_dot`).
    pub rho_dot: [f64; MAX_PARAMS],
}

/// The controller's command at a point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    /// The commands: absolute deflections, limited (rad).
    pub u: [f64; NU],
    /// The commands before the limits (rad).
    pub unsaturated: [f64; NU],
    /// Which channels are beyond their limits.
    pub saturated: [bool; NU],
    /// The interpolated trim u_trim(ρ) (rad).
    pub trim: [f64; NU],
}

/// ∂δ_c/∂(y, ρ) at a point (rows: physical channels).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jacobian {
    /// ∂δ_c,i/∂y_k = (mixer·DK)_ik, zero rows on saturated channels.
    pub dy: [[f64; NY]; NU],
    /// ∂δ_c,i/∂ρ_j stored as `drho[j][i]`: the interpolant's derivative, zero when ρ_j is clamped
    /// or channel i saturated.
    pub drho: [[f64; NU]; MAX_PARAMS],
}

#[derive(Debug, Clone)]
struct Zoh {
    h: f64,
    rho: [f64; MAX_PARAMS],
    rho_dot: [f64; MAX_PARAMS],
    phi: DMatrix<f64>,
    gamma: DMatrix<f64>,
}

/// The gridded LPV controller with its state.
///
/// `Clone` and serde make it part of an FMU state: the tables are shared (`Arc`) and serialized as
/// the data file's content; the cached discretization is skipped and recomputed.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LpvController {
    #[serde(with = "tables_serde")]
    tables: Arc<Tables>,
    /// Controller state x_K.
    x: Vec<f64>,
    /// Which parameters' clamping has been reported.
    clamp_reported: [bool; MAX_PARAMS],
    /// Which rates' clamping has been reported.
    rate_reported: [bool; MAX_PARAMS],
    #[serde(skip)]
    zoh: Option<Zoh>,
    #[serde(skip)]
    discretizations: u64,
    /// Exact ZOH at every scheduling point (true) or the interpolated discretization (false).
    #[serde(default = "exact_default")]
    exact: bool,
    /// Discretized nodes of the interpolated discretization (a cache: rebuilt identically).
    #[serde(skip)]
    nodes: Vec<Node>,
    /// Use counter of the node cache (least recently used node is replaced).
    #[serde(skip)]
    clock: u64,
    /// Scratch state (no allocation per step).
    #[serde(skip)]
    scratch: Vec<f64>,
}

fn exact_default() -> bool {
    true
}

/// One node of the interpolated discretization: (Φ, Γ) for step `h` at sub-grid point `key`.
#[derive(Debug, Clone)]
struct Node {
    h: f64,
    key: [usize; MAX_PARAMS],
    /// [Φ Γ] (nk × (nk + NY)), column-major: the step is a sum of columns scaled by the entries
    /// of (x, y), which vectorizes over the rows (a row-major dot product is one serial chain of
    /// additions per row).
    phi_gamma: Vec<f64>,
    used: u64,
}

mod tables_serde {
    use super::{ControllerData, Tables};
    use serde::{Deserialize, Deserializer, Serialize, Serializer, de::Error};
    use std::sync::Arc;

    pub fn serialize<S: Serializer>(t: &Arc<Tables>, s: S) -> Result<S::Ok, S::Error> {
        t.data.serialize(s)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Arc<Tables>, D::Error> {
        let data = ControllerData::deserialize(d)?;
        Tables::new(data).map(Arc::new).map_err(D::Error::custom)
    }
}

/// `x += Σ_k (w z_k) col_k`, `z = (x_K, y)`, over the contiguous columns of `cols` (each `x.len()`
/// long): one step matrix `[Φ Γ]` applied and weighted. The rows are independent, so this
/// vectorizes; see [`add_scaled_columns`] for the instruction set. The columns are added four at
/// a time, `x += (a₀c₀ + a₁c₁) + (a₂c₂ + a₃c₃)`, in this order on every instruction set.
#[inline(always)]
fn add_scaled_columns_body(w: f64, cols: &[f64], xk: &[f64], y: &[f64], x: &mut [f64]) {
    let n = x.len();
    if n == 0 {
        return;
    }
    let (cx, cy) = cols.split_at((xk.len() * n).min(cols.len()));
    for (cols, z) in [(cx, xk), (cy, y)] {
        // Four columns at a time, so that x is loaded and stored once per four.
        let quads = z.len() / 4;
        for (c4, z4) in cols.chunks_exact(4 * n).zip(z.chunks_exact(4)).take(quads) {
            let (c0, r) = c4.split_at(n);
            let (c1, r) = r.split_at(n);
            let (c2, c3) = r.split_at(n);
            let a = [w * z4[0], w * z4[1], w * z4[2], w * z4[3]];
            let cols4 = c0.iter().zip(c1).zip(c2.iter().zip(c3));
            for (xi, ((e0, e1), (e2, e3))) in x.iter_mut().zip(cols4) {
                *xi += (a[0] * e0 + a[1] * e1) + (a[2] * e2 + a[3] * e3);
            }
        }
        let done = 4 * quads;
        for (col, v) in cols[(done * n).min(cols.len())..]
            .chunks_exact(n)
            .zip(&z[done..])
        {
            let a = w * v;
            for (xi, c) in x.iter_mut().zip(col) {
                *xi += a * c;
            }
        }
    }
}

/// `acc += Σ_k z_k column_k` over contiguous columns of the [`NU`] channels, each taken as a
/// fixed-size array so that its six products unroll.
#[inline(always)]
fn add_channel_columns(acc: &mut [f64; NU], cols: &[f64], z: &[f64]) {
    for (col, zk) in cols.chunks_exact(NU).zip(z) {
        if let Ok(col) = <&[f64; NU]>::try_from(col) {
            for i in 0..NU {
                acc[i] += col[i] * zk;
            }
        }
    }
}

/// [`add_scaled_columns_body`] compiled for AVX (4 lanes instead of SSE2's 2). Bit for bit the
/// same results: every element is one multiplication and one addition in the same order (Rust
/// never contracts them into a fused multiply-add).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn add_scaled_columns_avx(w: f64, cols: &[f64], xk: &[f64], y: &[f64], x: &mut [f64]) {
    add_scaled_columns_body(w, cols, xk, y, x);
}

/// [`add_scaled_columns_body`] on the widest vectors the CPU has: the FMU is built for baseline
/// x86-64 (any importer's machine), and the step's column sums are most of the controller's cost.
fn add_scaled_columns(w: f64, cols: &[f64], xk: &[f64], y: &[f64], x: &mut [f64]) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX (checked just above), the only requirement of the function.
        return unsafe { add_scaled_columns_avx(w, cols, xk, y, x) };
    }
    add_scaled_columns_body(w, cols, xk, y, x);
}

fn check_finite(what: &'static str, v: &[f64]) -> Result<(), LpvError> {
    match v.iter().position(|x| !x.is_finite()) {
        Some(i) => Err(LpvError::NotFinite {
            what,
            index: i,
            value: v[i],
        }),
        None => Ok(()),
    }
}

impl LpvController {
    /// A controller over validated data, state zero.
    pub fn new(data: ControllerData) -> Result<LpvController, LpvError> {
        Ok(Self::from_tables(Arc::new(Tables::new(data)?)))
    }

    /// A controller over shared tables, state zero.
    pub fn from_tables(tables: Arc<Tables>) -> LpvController {
        LpvController {
            x: vec![0.0; tables.nk],
            tables,
            clamp_reported: [false; MAX_PARAMS],
            rate_reported: [false; MAX_PARAMS],
            zoh: None,
            discretizations: 0,
            exact: true,
            nodes: Vec::new(),
            clock: 0,
            scratch: Vec::new(),
        }
    }

    /// Chooses the exact ZOH at every scheduling point (`true`, the default of this type) or the
    /// interpolated discretization of the module docs (`false`, the FMU's default).
    pub fn set_exact(&mut self, exact: bool) {
        self.exact = exact;
    }

    /// Whether the exact ZOH is used at every scheduling point.
    pub fn is_exact(&self) -> bool {
        self.exact
    }

    /// The tables.
    pub fn tables(&self) -> &Tables {
        &self.tables
    }

    /// The controller state x_K.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Sets the controller state (length n_states).
    pub fn set_state(&mut self, x: &[f64]) -> Result<(), LpvError> {
        if x.len() != self.x.len() {
            return Err(LpvError::StateLength {
                found: x.len(),
                expected: self.x.len(),
            });
        }
        check_finite("controller state", x)?;
        self.x.copy_from_slice(x);
        Ok(())
    }

    /// Zero state, clamp reports cleared (the discretization cache stays valid).
    pub fn reset(&mut self) {
        self.x.fill(0.0);
        self.clamp_reported = [false; MAX_PARAMS];
        self.rate_reported = [false; MAX_PARAMS];
    }

    /// How many ZOH discretizations (matrix exponentials) have been computed.
    pub fn discretizations(&self) -> u64 {
        self.discretizations
    }

    /// The command at the current state for inputs `inp` (outputs with direct feedthrough).
    pub fn command(&self, inp: &Inputs) -> Command {
        let t = &self.tables;
        let c = t.locate(&inp.rho);
        Self::command_at(t, &c, &self.x, &inp.y)
    }

    /// The command at cell `c`, formed corner by corner from the tabulated output part (the same
    /// sums as blending the table first, without a buffer: no allocation).
    fn command_at(t: &Tables, c: &Cell, x: &[f64], y: &[f64; NY]) -> Command {
        let nk = t.nk;
        let mut v = [0.0; NU];
        let mut trim = [0.0; NU];
        t.corners(c, |idx, bits| {
            let w = t.weight(c, bits, None);
            if w == 0.0 {
                return;
            }
            let row = &t.out_tab[idx * t.out_stride..(idx + 1) * t.out_stride];
            // Σ_k z_k column_k over contiguous columns of the six channels, in a local
            // accumulator the compiler keeps in registers, then weighted.
            let (ck, rest) = row.split_at(NU * nk);
            let (dk, tr) = rest.split_at(NU * NY);
            // The states' columns, then the inputs' (two plain loops: a chained iterator would
            // branch on every column).
            let mut acc = [0.0; NU];
            add_channel_columns(&mut acc, ck, x);
            add_channel_columns(&mut acc, dk, y);
            for i in 0..NU {
                v[i] += w * acc[i];
                trim[i] += w * tr[i];
            }
        });
        if let Some(j) = t.v_index {
            let v2 = c.rho[j] * c.rho[j];
            for u in &mut trim {
                *u /= v2;
            }
        }
        let mut cmd = Command {
            u: [0.0; NU],
            unsaturated: [0.0; NU],
            saturated: [false; NU],
            trim,
        };
        for i in 0..NU {
            let u = trim[i] + v[i];
            let lim = t.limits[i];
            cmd.unsaturated[i] = u;
            cmd.u[i] = u.clamp(-lim, lim);
            cmd.saturated[i] = u.abs() > lim;
        }
        cmd
    }

    /// ∂δ_c/∂(y, ρ) at the current state (see the module docs).
    pub fn jacobian(&self, inp: &Inputs) -> Jacobian {
        let t = &self.tables;
        let nk = t.nk;
        let c = t.locate(&inp.rho);
        let o = t.output_part(&c, None);
        let cmd = Self::command_at(t, &c, &self.x, &inp.y);
        let mut jac = Jacobian {
            dy: [[0.0; NY]; NU],
            drho: [[0.0; NU]; MAX_PARAMS],
        };
        for i in (0..NU).filter(|&i| !cmd.saturated[i]) {
            for (k, d) in jac.dy[i].iter_mut().enumerate() {
                *d = o[NU * (nk + k) + i];
            }
        }
        for j in 0..t.np {
            if c.clamped[j] || c.inv_dx[j] == 0.0 {
                continue;
            }
            let d = t.output_part(&c, Some(j));
            // d(P/V²)/dρ_j = P'/V² − [j is V] 2 P/V³, P the tabulated (V²·)u_trim.
            let mut dtrim = t.trim(&c, &d);
            if t.v_index == Some(j) {
                let v = c.rho[j];
                for (dt, p) in dtrim.iter_mut().zip(&o[t.out_stride - NU..]) {
                    *dt -= 2.0 * p / (v * v * v);
                }
            }
            for i in (0..NU).filter(|&i| !cmd.saturated[i]) {
                // Row i of d(mixer·[CK DK])/dρ_j (column-major) times (x, y).
                let cols = d[..NU * (nk + NY)].chunks_exact(NU);
                jac.drho[j][i] = dtrim[i]
                    + cols
                        .zip(self.x.iter().chain(&inp.y))
                        .map(|(c, v)| c[i] * v)
                        .sum::<f64>();
            }
        }
        jac
    }

    /// Advances the state over `h` with `inp` held (exact ZOH), then applies the anti-windup
    /// correction, and returns the command at the new state ([`LpvController::command`] with
    /// `inp`, formed once here). `on_event` receives the first clamp of each scheduling parameter
    /// and rate (once each). On `Err` the state is unchanged.
    pub fn step(
        &mut self,
        inp: &Inputs,
        h: f64,
        on_event: &mut dyn FnMut(&str),
    ) -> Result<Command, LpvError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(LpvError::Step(h));
        }
        let np = self.tables.np;
        check_finite("inputs y", &inp.y)?;
        check_finite("scheduling rho", &inp.rho[..np])?;
        check_finite("scheduling rate rho_dot", &inp.rho_dot[..np])?;
        let t = Arc::clone(&self.tables);
        let c = t.locate(&inp.rho);
        let rho_dot = t.clamp_rate(&inp.rho_dot);
        let names = &t.data.scheduling.names;
        let units = &t.data.scheduling.units;
        for j in 0..np {
            if c.clamped[j] && !self.clamp_reported[j] {
                self.clamp_reported[j] = true;
                let bp = &t.data.scheduling.breakpoints[j];
                on_event(&format!(
                    "scheduling parameter {} = {}{} is outside the gridded envelope [{}, {}]; the controller \
                     is evaluated at {} (clamped, reported once)",
                    names[j],
                    inp.rho[j],
                    crate::fmi2::units::suffix(&units[j]),
                    bp[0],
                    bp[bp.len() - 1],
                    c.rho[j]
                ));
            }
            if t.has_rate && rho_dot[j] != inp.rho_dot[j] && !self.rate_reported[j] {
                self.rate_reported[j] = true;
                on_event(&format!(
                    "rate of {} = {} {} exceeds the synthesis rate bound {}; clamped (reported once)",
                    names[j],
                    inp.rho_dot[j],
                    crate::fmi2::units::per_second(&units[j]),
                    t.data.rate_bounds[j]
                ));
            }
        }
        let nk = t.nk;
        let mut x = std::mem::take(&mut self.scratch);
        x.clear();
        x.resize(nk, 0.0);
        // The step the discretizations are computed and cached for (round-off removed).
        let hc = canonical_step(h);
        let advanced = if self.exact || t.has_rate {
            self.advance_exact(&t, &c, &rho_dot, hc, &inp.y, &mut x)
        } else {
            self.advance_interpolated(&t, &c, hc, &inp.y, &mut x)
        };
        if let Err(e) = advanced {
            self.scratch = x;
            return Err(e);
        }
        let cmd = Self::condition(&t, &c, &mut x, &inp.y);
        if let Err(e) = check_finite("controller state after the step", &x) {
            self.scratch = x;
            return Err(e);
        }
        self.scratch = std::mem::replace(&mut self.x, x);
        Ok(cmd)
    }

    /// x = Φ x_K + Γ y with the exact ZOH at the clamped (ρ, ρ̇), cached while they and h hold.
    fn advance_exact(
        &mut self,
        t: &Tables,
        c: &Cell,
        rho_dot: &[f64; MAX_PARAMS],
        h: f64,
        y: &[f64; NY],
        x: &mut [f64],
    ) -> Result<(), LpvError> {
        let fresh = match &self.zoh {
            Some(z) => !(z.h == h && z.rho == c.rho && z.rho_dot == *rho_dot),
            None => true,
        };
        if fresh {
            let (a, b) = t.dynamics(c, rho_dot);
            let (phi, gamma) = Tables::discretize(&a, &b, h)?;
            self.discretizations += 1;
            self.zoh = Some(Zoh {
                h,
                rho: c.rho,
                rho_dot: *rho_dot,
                phi,
                gamma,
            });
        }
        let Some(z) = &self.zoh else {
            return Err(LpvError::Internal("no discretization"));
        };
        x.fill(0.0);
        add_scaled_columns(1.0, z.phi.as_slice(), &self.x, &[], x);
        add_scaled_columns(1.0, z.gamma.as_slice(), &[], y, x);
        Ok(())
    }

    /// x = Σ_corners w (Φ_node x_K + Γ_node y) over the corners of the sub-cell holding the
    /// clamped ρ (module docs), computing the nodes not in the cache exactly.
    fn advance_interpolated(
        &mut self,
        t: &Tables,
        c: &Cell,
        h: f64,
        y: &[f64; NY],
        x: &mut [f64],
    ) -> Result<(), LpvError> {
        let np = t.np;
        let sub = SUBDIVISIONS as f64;
        // The sub-cell: integer sub-grid index of its lower corner and the fraction inside it.
        let mut base = [0usize; MAX_PARAMS];
        let mut frac = [0.0f64; MAX_PARAMS];
        let mut single = [false; MAX_PARAMS];
        for j in 0..np {
            if c.inv_dx[j] == 0.0 {
                single[j] = true;
                continue;
            }
            let s = ((c.t[j] * sub).floor() as usize).min(SUBDIVISIONS - 1);
            base[j] = c.lo[j] * SUBDIVISIONS + s;
            frac[j] = c.t[j] * sub - s as f64;
        }
        x.fill(0.0);
        'corner: for bits in 0u32..(1 << np) {
            let mut w = 1.0;
            let mut key = [0usize; MAX_PARAMS];
            for j in 0..np {
                let up = (bits >> j) & 1 == 1;
                if single[j] {
                    if up {
                        continue 'corner;
                    }
                    continue;
                }
                key[j] = base[j] + usize::from(up);
                w *= if up { frac[j] } else { 1.0 - frac[j] };
            }
            if w == 0.0 {
                continue;
            }
            let n = self.node(t, h, &key)?;
            add_scaled_columns(w, &self.nodes[n].phi_gamma, &self.x, y, x);
        }
        Ok(())
    }

    /// The index in the node cache of the node at sub-grid point `key` for step `h`, computing it
    /// (one exact discretization) when absent.
    fn node(&mut self, t: &Tables, h: f64, key: &[usize; MAX_PARAMS]) -> Result<usize, LpvError> {
        self.clock += 1;
        if let Some(n) = self.nodes.iter().position(|n| n.h == h && n.key == *key) {
            self.nodes[n].used = self.clock;
            return Ok(n);
        }
        // The node's scheduling point: the sub-grid value, exactly the breakpoint on grid lines.
        let mut rho = [0.0; MAX_PARAMS];
        for (j, bp) in t.data.scheduling.breakpoints.iter().enumerate() {
            if bp.len() == 1 {
                rho[j] = bp[0];
                continue;
            }
            let (lo, s) = (key[j] / SUBDIVISIONS, key[j] % SUBDIVISIONS);
            rho[j] = if lo + 1 >= bp.len() {
                bp[bp.len() - 1]
            } else if s == 0 {
                bp[lo]
            } else {
                bp[lo] + (bp[lo + 1] - bp[lo]) * (s as f64 / SUBDIVISIONS as f64)
            };
        }
        let cell = t.locate(&rho);
        let (a, b) = t.dynamics(&cell, &[0.0; MAX_PARAMS]);
        let (phi, gamma) = Tables::discretize(&a, &b, h)?;
        self.discretizations += 1;
        let nk = t.nk;
        let mut phi_gamma = Vec::with_capacity(nk * (nk + NY));
        phi_gamma.extend_from_slice(phi.as_slice());
        phi_gamma.extend_from_slice(gamma.as_slice());
        let node = Node {
            h,
            key: *key,
            phi_gamma,
            used: self.clock,
        };
        if self.nodes.len() < NODE_CACHE {
            self.nodes.push(node);
            Ok(self.nodes.len() - 1)
        } else {
            let (n, _) = self
                .nodes
                .iter()
                .enumerate()
                .min_by_key(|(_, n)| n.used)
                .ok_or(LpvError::Internal("empty node cache"))?;
            self.nodes[n] = node;
            Ok(n)
        }
    }

    /// The anti-windup correction (module docs): moves x by the least-norm Δx that puts the
    /// unsaturated command of every saturated channel on its limit.
    /// Returns the command at the corrected state. Allocation-free unless a channel is saturated.
    fn condition(t: &Tables, c: &Cell, x: &mut [f64], y: &[f64; NY]) -> Command {
        let nk = t.nk;
        let cmd = Self::command_at(t, c, x, y);
        if !cmd.saturated.iter().any(|&s| s) || nk == 0 {
            return cmd;
        }
        let o = t.output_part(c, None);
        let sat: Vec<usize> = (0..NU).filter(|&i| cmd.saturated[i]).collect();
        let cs = DMatrix::from_fn(sat.len(), nk, |r, k| o[k * NU + sat[r]]);
        let excess =
            nalgebra::DVector::from_fn(sat.len(), |r, _| cmd.unsaturated[sat[r]] - cmd.u[sat[r]]);
        let mut g = &cs * cs.transpose();
        let dmax = g.diagonal().max();
        if !(dmax > 0.0 && dmax.is_finite()) {
            return cmd; // the state does not reach the saturated channels: nothing to condition
        }
        for r in 0..sat.len() {
            g[(r, r)] += 1e-10 * dmax;
        }
        if let Some(ch) = g.cholesky() {
            let z = ch.solve(&excess);
            let dx = cs.transpose() * z;
            for (xi, d) in x.iter_mut().zip(dx.iter()) {
                *xi -= d;
            }
        }
        Self::command_at(t, c, x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_column_sums_are_the_same_bits_on_every_instruction_set() {
        // Sizes around the blocking by four and the vector widths; the committed controller's
        // (25 states, 8 inputs) among them.
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for (n, ny) in [(25, 8), (13, 6), (1, 1), (7, 3), (32, 9)] {
            let cols: Vec<f64> = (0..n * (n + ny)).map(|_| rnd()).collect();
            let xk: Vec<f64> = (0..n).map(|_| rnd()).collect();
            let y: Vec<f64> = (0..ny).map(|_| rnd()).collect();
            let w = 0.37;
            let mut plain = vec![0.5; n];
            add_scaled_columns_body(w, &cols, &xk, &y, &mut plain);
            let mut dispatched = vec![0.5; n];
            add_scaled_columns(w, &cols, &xk, &y, &mut dispatched);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&plain), bits(&dispatched), "n = {n}, ny = {ny}");
            // And the sum it stands for, to rounding.
            for i in 0..n {
                let exact: f64 = 0.5
                    + (0..n + ny)
                        .map(|k| w * xk.iter().chain(&y).nth(k).unwrap() * cols[k * n + i])
                        .sum::<f64>();
                assert!((plain[i] - exact).abs() < 1e-13, "n = {n}, row {i}");
            }
        }
    }

    #[test]
    fn canonical_steps_drop_round_off_and_keep_specified_digits() {
        // A 1 ms step as masters compute it, (t + h) - t, over a long flight.
        let mut t = 0.0f64;
        for _ in 0..400_000 {
            let h = (t + 1e-3) - t;
            assert_eq!(canonical_step(h), 1e-3, "h = {h:e} at t = {t}");
            t += 1e-3;
        }
        for h in [2.5e-4, 1.0000001e-3, 0.123456789, 3.0, 1.0 / 1024.0] {
            let rounded = canonical_step(h);
            assert!((rounded - h).abs() <= 5e-10 * h, "{h:e} -> {rounded:e}");
        }
        assert_eq!(canonical_step(1.0000001e-3), 1.0000001e-3);
        for h in [5e-324, 1e-310, 1e300] {
            let rounded = canonical_step(h);
            assert!(
                rounded > 0.0 && (rounded - h).abs() <= 5e-10 * h,
                "{h:e} -> {rounded:e}"
            );
        }
    }
}
