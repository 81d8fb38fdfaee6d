//! Jacobian linearization `(A, B, C, D)` of the 6-DOF plant about the zero-incidence level trim
//! (docs/interfaces.md 4, normative; docs/model.md 3 and V10, V13).
//!
//! - The cavity memory is frozen: the offset is `d = 0` at every station
//!   ([`CavityMode::Frozen`]), so there is no planing and no delay in the linear model.
//! - The actuator lags are left out: `B` is with respect to the *applied* deflections, and
//!   `tau_act` is reported beside the matrices.
//! - States: the 12 rigid-body states `u v w p q r x_n y_e z_d phi theta psi`; inputs: the plant
//!   inputs of docs/interfaces.md 3 (`delta_c_pitch delta_c_yaw delta_f1..4 thrust sigma`);
//!   outputs: every plant output except `planing_force` and `transom_offset` (both identically zero
//!   with the memory frozen, and not differentiable there, being magnitudes), see
//!   [`LINEAR_OUTPUTS`].
//!
//! Derivatives: central differences with one Richardson extrapolation,
//! `D = (4 D(h/2) - D(h))/3` (error `O(h^4)`), with `h = 1e-4` times a per-variable scale
//! ([`perturbation_scale`]). Verified accuracy (test `linearization_steps_agree`): the matrices
//! agree with a plain central difference at `h = 1e-5 * scale` to better than 1e-7 relative to
//! each matrix's largest entry.

use super::PlantError;
use super::cavity::{self, CavityMode};
use super::params::PlantParams;
use super::plant::{
    INPUT_NAMES, N_OUTPUTS, OUTPUT_NAMES, PlantInputs, PlantOutputs, Vehicle, rigid_rhs,
    transom_query,
};
use super::rigid_body::RIGID_STATE_NAMES;
use super::trim::trim;
use nalgebra::DMatrix;
use serde::Serialize;
use serde::ser::{SerializeMap, Serializer};

/// The plant outputs the linear model leaves out: magnitudes, identically zero with the memory
/// frozen and not differentiable there.
pub const UNLINEARIZED_OUTPUTS: [&str; 2] = ["planing_force", "transom_offset"];

/// The outputs of the linear model, by plant FMU variable name (docs/interfaces.md 3): every
/// plant output ([`OUTPUT_NAMES`]) but the [`UNLINEARIZED_OUTPUTS`], in their order.
pub const LINEAR_OUTPUTS: [&str; N_OUTPUTS - UNLINEARIZED_OUTPUTS.len()] = {
    const fn same(a: &str, b: &str) -> bool {
        let (a, b) = (a.as_bytes(), b.as_bytes());
        if a.len() != b.len() {
            return false;
        }
        let mut i = 0;
        while i < a.len() {
            if a[i] != b[i] {
                return false;
            }
            i += 1;
        }
        true
    }
    let mut out = [""; N_OUTPUTS - UNLINEARIZED_OUTPUTS.len()];
    let (mut i, mut k) = (0, 0);
    while i < N_OUTPUTS {
        let name = OUTPUT_NAMES[i];
        let mut j = 0;
        while j < UNLINEARIZED_OUTPUTS.len() && !same(name, UNLINEARIZED_OUTPUTS[j]) {
            j += 1;
        }
        if j == UNLINEARIZED_OUTPUTS.len() {
            out[k] = name;
            k += 1;
        }
        i += 1;
    }
    assert!(k == out.len(), "every left-out output is a plant output");
    out
};

/// Named values serialized as a JSON object in the given order.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedValues(pub Vec<(String, f64)>);

impl Serialize for NamedValues {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(Some(self.0.len()))?;
        for (k, v) in &self.0 {
            m.serialize_entry(k, v)?;
        }
        m.end()
    }
}

impl NamedValues {
    /// The value of `name`, if present.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.0.iter().find(|(k, _)| k == name).map(|(_, v)| *v)
    }
}

/// The trim block of the linearization JSON: `{"state": {..}, "input": {..}}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrimPoint {
    /// Trim state by state name.
    pub state: NamedValues,
    /// Trim inputs by input name.
    pub input: NamedValues,
}

/// One linearization point; serializes to exactly the per-point JSON of docs/interfaces.md 4, plus
/// `tau_act` beside.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Linearization {
    /// Speed \[m/s\].
    #[serde(rename = "V")]
    pub speed: f64,
    /// Cavitation number \[-\].
    pub sigma: f64,
    /// Trim state and inputs.
    pub trim: TrimPoint,
    /// State names (columns of `A`, `C`).
    pub states: Vec<String>,
    /// Input names (columns of `B`, `D`).
    pub inputs: Vec<String>,
    /// Output names (rows of `C`, `D`).
    pub outputs: Vec<String>,
    /// `A = d x_dot / d x`, row-major.
    #[serde(rename = "A")]
    pub a: Vec<Vec<f64>>,
    /// `B = d x_dot / d u`, row-major.
    #[serde(rename = "B")]
    pub b: Vec<Vec<f64>>,
    /// `C = d y / d x`, row-major.
    #[serde(rename = "C")]
    pub c: Vec<Vec<f64>>,
    /// `D = d y / d u`, row-major.
    #[serde(rename = "D")]
    pub d: Vec<Vec<f64>>,
    /// Actuator time constant left out of the model \[s\].
    pub tau_act: f64,
}

fn to_dmatrix(m: &[Vec<f64>]) -> DMatrix<f64> {
    let rows = m.len();
    let cols = m.first().map_or(0, |r| r.len());
    DMatrix::from_fn(rows, cols, |i, j| m[i][j])
}

impl Linearization {
    /// `A` as a matrix.
    pub fn a_matrix(&self) -> DMatrix<f64> {
        to_dmatrix(&self.a)
    }
    /// `B` as a matrix.
    pub fn b_matrix(&self) -> DMatrix<f64> {
        to_dmatrix(&self.b)
    }
    /// `C` as a matrix.
    pub fn c_matrix(&self) -> DMatrix<f64> {
        to_dmatrix(&self.c)
    }
    /// `D` as a matrix.
    pub fn d_matrix(&self) -> DMatrix<f64> {
        to_dmatrix(&self.d)
    }
    /// Index of a state by name.
    pub fn state_index(&self, name: &str) -> Option<usize> {
        self.states.iter().position(|s| s == name)
    }
    /// Index of an input by name.
    pub fn input_index(&self, name: &str) -> Option<usize> {
        self.inputs.iter().position(|s| s == name)
    }
    /// Index of an output by name.
    pub fn output_index(&self, name: &str) -> Option<usize> {
        self.outputs.iter().position(|s| s == name)
    }
    /// The JSON text of docs/interfaces.md 4.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("a linearization always serializes")
    }
}

/// Perturbation scale of each state and input (the finite-difference step is a fraction of it):
/// velocities scale with the speed, rates and angles with 1 rad(/s), positions with 1 m,
/// deflections with 1 rad, thrust with the trim thrust, sigma with sigma.
pub fn perturbation_scale(speed: f64, inputs: &PlantInputs) -> ([f64; 12], [f64; 8]) {
    let mut xs = [1.0; 12];
    xs[0] = speed;
    xs[1] = speed;
    xs[2] = speed;
    let mut us = [1.0; 8];
    us[6] = inputs.thrust.abs().max(1.0);
    us[7] = inputs.sigma.abs();
    (xs, us)
}

/// The cavity a linearization sees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LinearCavity {
    /// The memory frozen: offset `d = 0` at every station (docs/interfaces.md 4, the normative
    /// linearization).
    Frozen,
    /// Quasi-steady: the cavity is the straight tube along the cavitator's present velocity
    /// ([`CavityMode::Tube`]), the cavity the memory model settles to under a slow motion. Its
    /// first-order effect is the immersion asymmetry of the fins under sideslip and yaw rate: with
    /// the elevator trimmed, a lateral cavity offset rolls the vehicle (`dp_dot/dv`,
    /// `dp_dot/dr`, several hundred 1/(m s) and 1/s at sigma = 0.02). The frozen model has none of
    /// it; the memory model has it with the cavity's age `L/V` as a delay.
    QuasiSteady,
}

/// Derivatives and outputs for the given cavity: `(x_dot[12], y[27])`.
fn frozen_eval(
    v: &Vehicle,
    x: &[f64; 12],
    u: &[f64; 8],
    cavity: LinearCavity,
) -> Result<([f64; 12], [f64; 27]), PlantError> {
    let inp = PlantInputs::from_array(u);
    let q = transom_query(v, 0.0, x, 0.0, inp.sigma);
    let mode = match cavity {
        LinearCavity::Frozen => CavityMode::Frozen,
        LinearCavity::QuasiSteady => CavityMode::Tube,
    };
    let section = cavity::section(v.params(), mode, &q)?;
    let defl = inp.deflections();
    let e = rigid_rhs(v, x, &defl, inp.thrust, inp.sigma, &section)?;
    let named = PlantOutputs::from_evaluation(x, &defl, &e).named();
    let mut y = [0.0; 27];
    for (k, name) in LINEAR_OUTPUTS.iter().enumerate() {
        y[k] = named
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, val)| *val)
            .expect("every linear output is a plant output");
    }
    Ok((e.rigid_dot, y))
}

/// Central difference of `(x_dot, y)` along one direction, optionally with one Richardson step.
#[allow(clippy::too_many_arguments)] // the evaluation point, the direction and the method, each named
fn column(
    v: &Vehicle,
    x: &[f64; 12],
    u: &[f64; 8],
    dir_state: Option<usize>,
    dir_input: Option<usize>,
    h: f64,
    richardson: bool,
    cavity: LinearCavity,
) -> Result<([f64; 12], [f64; 27]), PlantError> {
    let diff = |h: f64| -> Result<([f64; 12], [f64; 27]), PlantError> {
        let (mut xp, mut xm, mut up, mut um) = (*x, *x, *u, *u);
        if let Some(j) = dir_state {
            xp[j] += h;
            xm[j] -= h;
        }
        if let Some(j) = dir_input {
            up[j] += h;
            um[j] -= h;
        }
        let (fp, yp) = frozen_eval(v, &xp, &up, cavity)?;
        let (fm, ym) = frozen_eval(v, &xm, &um, cavity)?;
        let mut f = [0.0; 12];
        let mut y = [0.0; 27];
        for i in 0..12 {
            f[i] = (fp[i] - fm[i]) / (2.0 * h);
        }
        for i in 0..27 {
            y[i] = (yp[i] - ym[i]) / (2.0 * h);
        }
        Ok((f, y))
    };
    let (f1, y1) = diff(h)?;
    if !richardson {
        return Ok((f1, y1));
    }
    let (f2, y2) = diff(0.5 * h)?;
    let mut f = [0.0; 12];
    let mut y = [0.0; 27];
    for i in 0..12 {
        f[i] = (4.0 * f2[i] - f1[i]) / 3.0;
    }
    for i in 0..27 {
        y[i] = (4.0 * y2[i] - y1[i]) / 3.0;
    }
    Ok((f, y))
}

/// Relative finite-difference step of [`linearize`] (times [`perturbation_scale`]).
pub const FD_STEP: f64 = 1e-4;

/// Linearizes with a given relative step (exposed for the accuracy study).
pub fn linearize_with_step(
    params: &PlantParams,
    speed: f64,
    sigma: f64,
    rel_step: f64,
    richardson: bool,
) -> Result<Linearization, PlantError> {
    linearize_general(
        params,
        speed,
        sigma,
        rel_step,
        richardson,
        LinearCavity::Frozen,
    )
}

/// The linearization at the zero-incidence level trim with the given cavity (the trim itself is
/// always the frozen-memory trim of docs/interfaces.md 4; at zero incidence both cavities
/// coincide).
pub fn linearize_with_cavity(
    params: &PlantParams,
    speed: f64,
    sigma: f64,
    cavity: LinearCavity,
) -> Result<Linearization, PlantError> {
    linearize_general(params, speed, sigma, FD_STEP, true, cavity)
}

fn linearize_general(
    params: &PlantParams,
    speed: f64,
    sigma: f64,
    rel_step: f64,
    richardson: bool,
    cavity: LinearCavity,
) -> Result<Linearization, PlantError> {
    let tr = trim(params, speed, sigma)?;
    linearize_point(
        params, &tr.state, &tr.inputs, speed, rel_step, richardson, cavity,
    )
}

/// The Jacobian linearization about any rigid state `x` under `inputs`, not only the trim: for
/// the analysis of a loop away from straight flight, such as a steady pull-up with the transom
/// planing on the cavity wall (`cavity = QuasiSteady`, the tube, whose planing force the frozen
/// cavity does not have; [`super::PullUp::on_the_wall`]). The point need not be an equilibrium;
/// `trim` in the result names it. Same differences and accuracy as [`linearize`], provided the
/// point is not on a kink of the force models (the planing contact itself, a fin root or tip at
/// the cavity wall).
pub fn linearize_about(
    params: &PlantParams,
    x: &[f64; 12],
    inputs: &PlantInputs,
    cavity: LinearCavity,
) -> Result<Linearization, PlantError> {
    let speed = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
    linearize_point(params, x, inputs, speed, FD_STEP, true, cavity)
}

/// The differences about `(x, inputs)`; `speed` \[m/s\] scales the velocity perturbations and is
/// recorded in the result.
fn linearize_point(
    params: &PlantParams,
    x: &[f64; 12],
    inputs: &PlantInputs,
    speed: f64,
    rel_step: f64,
    richardson: bool,
    cavity: LinearCavity,
) -> Result<Linearization, PlantError> {
    let v = Vehicle::new(params.clone())?;
    let x = *x;
    let u = inputs.to_array();
    let sigma = inputs.sigma;
    let (xs, us) = perturbation_scale(speed, inputs);
    let mut a = vec![vec![0.0; 12]; 12];
    let mut c = vec![vec![0.0; 12]; 27];
    let mut b = vec![vec![0.0; 8]; 12];
    let mut d = vec![vec![0.0; 8]; 27];
    let col = |ds: Option<usize>, di: Option<usize>, h: f64| {
        column(&v, &x, &u, ds, di, h, richardson, cavity)
    };
    for j in 0..12 {
        let (f, y) = col(Some(j), None, rel_step * xs[j])?;
        for i in 0..12 {
            a[i][j] = f[i];
        }
        for i in 0..27 {
            c[i][j] = y[i];
        }
    }
    for j in 0..8 {
        let (f, y) = col(None, Some(j), rel_step * us[j])?;
        for i in 0..12 {
            b[i][j] = f[i];
        }
        for i in 0..27 {
            d[i][j] = y[i];
        }
    }
    let state = NamedValues(
        RIGID_STATE_NAMES
            .iter()
            .zip(x)
            .map(|(n, v)| (n.to_string(), v))
            .collect(),
    );
    let input = NamedValues(
        INPUT_NAMES
            .iter()
            .zip(u)
            .map(|(n, v)| (n.to_string(), v))
            .collect(),
    );
    Ok(Linearization {
        speed,
        sigma,
        trim: TrimPoint { state, input },
        states: RIGID_STATE_NAMES.iter().map(|s| s.to_string()).collect(),
        inputs: INPUT_NAMES.iter().map(|s| s.to_string()).collect(),
        outputs: LINEAR_OUTPUTS.iter().map(|s| s.to_string()).collect(),
        a,
        b,
        c,
        d,
        tau_act: params.tau_act,
    })
}

/// The linearization at the zero-incidence level trim at `(speed, sigma)` (docs/interfaces.md 4).
pub fn linearize(
    params: &PlantParams,
    speed: f64,
    sigma: f64,
) -> Result<Linearization, PlantError> {
    linearize_with_step(params, speed, sigma, FD_STEP, true)
}

/// Linearizations at every `(V, sigma)` point, in the given order (the first failing point's error
/// is returned, naming the point).
pub fn linearize_grid(
    params: &PlantParams,
    points: &[(f64, f64)],
) -> Result<Vec<Linearization>, PlantError> {
    points
        .iter()
        .map(|&(speed, sigma)| {
            linearize(params, speed, sigma).map_err(|e| PlantError {
                quantity: e.quantity.clone(),
                message: format!("at V = {speed}, sigma = {sigma}: {}", e.message),
            })
        })
        .collect()
}
