//! The zero-incidence level trim (docs/interfaces.md 4, normative).
//!
//! At `(V, sigma)`: body axis horizontal, `alpha = theta = 0`, `w = v = 0`, `p = q = r = 0`,
//! `phi = psi = 0`, `u = V`; the cavitator pitch deflection `delta_c_pitch` and the elevator
//! `delta_f1 = -delta_f3` solve the pitch equations (`w_dot = q_dot = 0`); yaw and roll deflections
//! are zero; the thrust equals the axial drag (`u_dot = 0`). The cavity offset is `d = 0` (straight
//! flight: the memory and the tube give the same section), so the trim does not depend on
//! `memory_effect`.
//!
//! Solved by Newton's method on the two pitch unknowns with a central-difference Jacobian (the
//! `benchmark_lift` equations are linear in them and converge in one step; `disk_normal` needs two
//! or three), the thrust then directly from the axial force. The result is checked: every
//! dynamic derivative (`u_dot .. r_dot`) must vanish to [`TRIM_TOLERANCE`].

use super::PlantError;
use super::cavity::{self, CavityMode};
use super::params::PlantParams;
use super::plant::{PlantInputs, Vehicle, rigid_rhs, transom_query};
use serde::Serialize;

/// Largest accepted dynamic derivative at the trim \[m/s^2 or rad/s^2\].
pub const TRIM_TOLERANCE: f64 = 1e-9;

/// A trim point.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Trim {
    /// Speed `V` \[m/s\].
    pub speed: f64,
    /// Cavitation number \[-\].
    pub sigma: f64,
    /// Rigid state (layout of [`super::rigid_body`]): `u = V`, all else zero.
    pub state: [f64; 12],
    /// Trim inputs (deflections, thrust = axial drag, sigma).
    pub inputs: PlantInputs,
    /// Largest |dynamic derivative| left at the trim (the residual check).
    pub residual: f64,
    /// Relative fin immersion of every fin at the trim \[-\] (equal by symmetry).
    pub fin_immersion: f64,
}

/// Evaluates `(u_dot, w_dot, q_dot, max |dyn. derivative|, immersion)` at a candidate trim.
fn residual(
    v: &Vehicle,
    state: &[f64; 12],
    inp: &PlantInputs,
) -> Result<([f64; 3], f64, f64), PlantError> {
    let q = transom_query(v, 0.0, state, 0.0, inp.sigma);
    let section = cavity::section(v.params(), CavityMode::Frozen, &q)?;
    let e = rigid_rhs(
        v,
        state,
        &inp.deflections(),
        inp.thrust,
        inp.sigma,
        &section,
    )?;
    let d = e.rigid_dot;
    let max = d[..6].iter().fold(0.0f64, |m, x| m.max(x.abs()));
    Ok(([d[0], d[2], d[4]], max, e.fin_immersion[0]))
}

fn inputs_of(y: [f64; 2], thrust: f64, sigma: f64) -> PlantInputs {
    PlantInputs {
        delta_c_pitch: y[0],
        delta_c_yaw: 0.0,
        delta_f: [y[1], 0.0, -y[1], 0.0],
        thrust,
        sigma,
    }
}

/// How [`newton2`] ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum NewtonEnd {
    /// The residual fell below the tolerance.
    Converged,
    /// The Jacobian was singular or not finite at the returned point.
    Singular,
    /// [`NEWTON_ITERATIONS`] iterations without convergence.
    Exhausted,
}

/// Iterations [`newton2`] makes at most.
const NEWTON_ITERATIONS: usize = 20;

/// Newton's method on two equations in two unknowns (the pitch plane's force and moment in the
/// trim and the pull-up), with a central-difference Jacobian of step 1e-6: from `y`, until
/// `max |r(y)| < tol`. Returns the last iterate and how the iteration ended; errors are
/// `residual`'s.
pub(super) fn newton2(
    residual: impl Fn([f64; 2]) -> Result<[f64; 2], PlantError>,
    mut y: [f64; 2],
    tol: f64,
) -> Result<([f64; 2], NewtonEnd), PlantError> {
    let eps = 1e-6;
    for _ in 0..NEWTON_ITERATIONS {
        let r0 = residual(y)?;
        if r0[0].abs().max(r0[1].abs()) < tol {
            return Ok((y, NewtonEnd::Converged));
        }
        let mut jac = [[0.0; 2]; 2];
        for k in 0..2 {
            let mut yp = y;
            let mut ym = y;
            yp[k] += eps;
            ym[k] -= eps;
            let (rp, rm) = (residual(yp)?, residual(ym)?);
            for i in 0..2 {
                jac[i][k] = (rp[i] - rm[i]) / (2.0 * eps);
            }
        }
        let det = jac[0][0] * jac[1][1] - jac[0][1] * jac[1][0];
        if det == 0.0 || !det.is_finite() {
            return Ok((y, NewtonEnd::Singular));
        }
        let dy0 = (jac[1][1] * r0[0] - jac[0][1] * r0[1]) / det;
        let dy1 = (-jac[1][0] * r0[0] + jac[0][0] * r0[1]) / det;
        y = [y[0] - dy0, y[1] - dy1];
    }
    Ok((y, NewtonEnd::Exhausted))
}

/// The zero-incidence level trim at speed `speed` \[m/s\] and cavitation number `sigma`.
///
/// Errors name `V` or `sigma` when the point is outside the model's domain, and `trim` when the
/// Newton iteration does not reach [`TRIM_TOLERANCE`]. The deflections are not checked against
/// `delta_max` (a trim beyond the limits is reported as it is; the plant would clamp it).
pub fn trim(params: &PlantParams, speed: f64, sigma: f64) -> Result<Trim, PlantError> {
    if !(speed.is_finite() && speed > 0.0) {
        return Err(PlantError::new(
            "V",
            format!("trim speed V must be finite and > 0, got {speed}"),
        ));
    }
    let v = Vehicle::new(params.clone())?;
    let mut state = [0.0; 12];
    state[0] = speed;
    let mass = v.derived().mass;
    // Thrust for given deflections: cancel the axial acceleration (linear in the thrust).
    let thrust_for = |y: [f64; 2]| -> Result<f64, PlantError> {
        let (r, _, _) = residual(&v, &state, &inputs_of(y, 0.0, sigma))?;
        Ok(-mass * r[0])
    };
    let pitch_res = |y: [f64; 2]| -> Result<[f64; 2], PlantError> {
        let (r, _, _) = residual(&v, &state, &inputs_of(y, 0.0, sigma))?;
        Ok([r[1], r[2]])
    };
    let (y, end) = newton2(pitch_res, [0.0, 0.0], 0.1 * TRIM_TOLERANCE)?;
    if end == NewtonEnd::Singular {
        return Err(PlantError::new(
            "trim",
            "trim: singular pitch Jacobian (no control authority)",
        ));
    }
    let thrust = thrust_for(y)?;
    let inputs = inputs_of(y, thrust, sigma);
    let (_, max, immersion) = residual(&v, &state, &inputs)?;
    if max.is_nan() || max > TRIM_TOLERANCE {
        return Err(PlantError::new(
            "trim",
            format!("trim at V = {speed}, sigma = {sigma} did not converge: residual {max}"),
        ));
    }
    Ok(Trim {
        speed,
        sigma,
        state,
        inputs,
        residual: max,
        fin_immersion: immersion,
    })
}
