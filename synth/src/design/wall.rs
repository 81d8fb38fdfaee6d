//! The rate loop on the cavity wall (issue 10): a controller of a data file with the plant
//! linearized in a steady pull-up at incidences around the wall, where the transom planes.
//!
//! The design model is linearized at the zero-incidence trims, clear of the wall, so it has no
//! planing. A pitch step on a heavy plant takes the transom to the wall (README "The
//! controller"). [`wall_loop`] linearizes the plant there ([`sixdof::pull_up_at`] for the steady
//! deflections, [`sixdof::linearize_about`]), builds the design's generalized plant from the
//! linearization and reports the sampled loop with the controller, as the design's checks do
//! ([`crate::analysis::sampled_loop_radius`]), in two cavity models:
//!
//! - quasi-steady: the tube along the cavitator's present velocity, so the planing moment answers
//!   the cavitator's incidence `(w - q x_c)/V` at once;
//! - the design's memory model: the frozen cavity (no planing) plus the tube's difference reached
//!   through the lag `L/V` ([`MemoryCoupling`]), how the design model sees the cavity.
//!
//! The plant alone is reported too: on the wall it is unstable (the planing spring acting
//! through the cavity's memory, the mechanism of tail-slap).
//!
//! Run by `cargo run --release -p hssv-synth --example wall_loop` (a robustness flight's plant and
//! point, the committed controller).

use super::config::WeightsConfig;
use super::data_file::grid_point_controller;
use super::genplant::generalized_plant;
use super::plant::{MemoryCoupling, incidence_rows, rate_loop};
use crate::analysis::{Controller, eigenvalues, sampled_loop_eigenvalues, sampled_loop_radius};
use crate::error::SynthError;
use hssv::lpv::ControllerData;
use hssv::vehicle::sixdof::{self, LinearCavity, PlantInputs, PlantParams};
use serde::Serialize;

/// The loop at one incidence of a steady pull-up ([`wall_loop`]).
#[derive(Debug, Clone, Serialize)]
pub struct WallLoopPoint {
    /// Incidence \[rad\].
    pub alpha: f64,
    /// Incidence past the tube's wall incidence \[rad\] (negative: clear of the wall).
    pub past_wall: f64,
    /// Planing immersion of the transom \[m\] (negative: clear of the wall).
    pub immersion: f64,
    /// `d q_dot / d w` of the quasi-steady linearization \[1/(m s)\].
    pub m_w: f64,
    /// `d q_dot / d q` of the quasi-steady linearization \[1/s\].
    pub m_q: f64,
    /// Spectral radius of the sampled loop, quasi-steady cavity (-); above 1 unstable.
    pub radius_quasi_steady: f64,
    /// Spectral radius of the sampled loop, the design's memory model (-).
    pub radius_memory: f64,
    /// The memory model's dominant mode: continuous rate `ln|z| / h` \[1/s\] ...
    pub rate: f64,
    /// ... and frequency `|arg z| / (2 pi h)` \[Hz\].
    pub frequency: f64,
    /// The plant alone in the memory model (the generalized plant's continuous eigenvalues; the
    /// weights are stable): the largest real part \[1/s\] ...
    pub open_loop_rate: f64,
    /// ... and its frequency `|Im| / (2 pi)` \[Hz\].
    pub open_loop_frequency: f64,
}

/// The controller of `data` at its grid point `rho` ([`grid_point_controller`]); an error when
/// `rho` is not one of its grid points.
pub fn grid_controller(
    data: &ControllerData,
    rho: &[f64],
    ny: usize,
) -> Result<Controller, SynthError> {
    let p = data
        .points
        .iter()
        .find(|p| p.rho.iter().zip(rho).all(|(a, b)| (a - b).abs() < 1e-9))
        .ok_or_else(|| {
            SynthError::Baseline(format!(
                "{rho:?} is not a grid point of the controller data"
            ))
        })?;
    grid_point_controller(p, ny)
}

/// The sampled loop (communication step `h` \[s\]) of the controller of `data` at its grid point
/// `(v, sigma)` with the plant `params` linearized in the steady pull-up at rate `q` \[rad/s\], at
/// the incidences `wall + offsets[i]` \[rad\] (signed like `q`), `wall` the tube's wall incidence
/// of [`sixdof::pull_up`]. `weights` are the design's (its delay and Padé terms are dropped, as in
/// the design's sampled-loop check, which has the step's delay itself).
#[allow(clippy::too_many_arguments)]
pub fn wall_loop(
    weights: &WeightsConfig,
    data: &ControllerData,
    params: &PlantParams,
    v: f64,
    sigma: f64,
    q: f64,
    offsets: &[f64],
    h: f64,
) -> Result<Vec<WallLoopPoint>, SynthError> {
    let plant_err = |e: &dyn std::fmt::Display| SynthError::Plant(e.to_string());
    let mut w = WeightsConfig {
        delay: 0.0,
        pade_delay: None,
        ..weights.clone()
    };
    if let Some(inc) = w.incidence.as_mut() {
        inc.max = inc.max_at(v, sigma);
    }
    let tr = sixdof::trim(params, v, sigma).map_err(|e| plant_err(&e))?;
    let wall = sixdof::pull_up(params, v, sigma, q)
        .map_err(|e| plant_err(&e))?
        .alpha_wall;
    let tau = w.tau_act.unwrap_or(params.tau_act);
    let mut out = Vec::with_capacity(offsets.len());
    for &off in offsets {
        let alpha = wall + off;
        let (x, y, immersion) =
            sixdof::pull_up_at(params, v, sigma, q, alpha).map_err(|e| plant_err(&e))?;
        let inputs = PlantInputs {
            delta_c_pitch: y[0],
            delta_f: [y[1], 0.0, -y[1], 0.0],
            ..tr.inputs
        };
        let lin = |cavity| {
            sixdof::linearize_about(params, &x, &inputs, cavity).map_err(|e| plant_err(&e))
        };
        let (tube, frozen) = (lin(LinearCavity::QuasiSteady)?, lin(LinearCavity::Frozen)?);
        let (aq, bq) = rate_loop(&tube)?;
        let (af, bf) = rate_loop(&frozen)?;
        let gp_q = generalized_plant(&aq, &bq, &incidence_rows(&tube)?, None, &w, tau);
        let coupling = MemoryCoupling::new(&af, &aq, params.length / v);
        let gp_m = generalized_plant(
            &af,
            &bf,
            &incidence_rows(&frozen)?,
            coupling.as_ref(),
            &w,
            tau,
        );
        let k = grid_controller(data, &[v, sigma], gp_q.ny)?;
        // The memory model's largest eigenvalue (the first of the largest modulus), for its mode.
        let dominant = sampled_loop_eigenvalues(&gp_m, &k, h).and_then(|ev| {
            ev.into_iter()
                .reduce(|b, z| if z.norm() > b.norm() { z } else { b })
        });
        let open =
            eigenvalues(&gp_m.a).and_then(|ev| ev.into_iter().max_by(|a, b| a.re.total_cmp(&b.re)));
        // Rate-loop states (w, q, v, r, p): rows and columns 0 and 1 are w and q.
        out.push(WallLoopPoint {
            alpha,
            past_wall: off,
            immersion,
            m_w: aq[(1, 0)],
            m_q: aq[(1, 1)],
            radius_quasi_steady: sampled_loop_radius(&gp_q, &k, h),
            radius_memory: dominant.map_or(f64::INFINITY, |z| z.norm()),
            rate: dominant.map_or(f64::NAN, |z| z.norm().ln() / h),
            frequency: dominant.map_or(f64::NAN, |z| {
                z.arg().abs() / (2.0 * std::f64::consts::PI * h)
            }),
            open_loop_rate: open.map_or(f64::NAN, |z| z.re),
            open_loop_frequency: open
                .map_or(f64::NAN, |z| z.im.abs() / (2.0 * std::f64::consts::PI)),
        });
    }
    Ok(out)
}
