//! The gridded design model: `sixdof::linearize` at the zero-incidence trims, reduced to the rate
//! loop `x_p = (w, q, v, r, p)`, the six physical deflections mixed from the five virtual controls
//! by a fixed mixer ([`mixer`]); the cavity-memory coupling; the flyable envelope; the plant digest
//! of docs/interfaces.md 5.

use super::config::WeightsConfig;
use super::genplant::generalized_plant;
use crate::analysis::GenPlant;
use crate::error::SynthError;
use hssv::lpv::data::{INCIDENCE_INPUTS, PHYSICAL_CHANNELS, sha256_hex};
use hssv::vehicle::sixdof::{self, Linearization, Plant, PlantParams};
use nalgebra::DMatrix;

/// The mixer (6 x 5): physical (delta_c_pitch, delta_c_yaw, delta_f1..4) = M virtual
/// (delta_e, delta_c_p, delta_r, delta_c_y, delta_a): elevator f1 = -f3, rudder f2 = -f4, aileron
/// equal on all four fins (docs/model.md 2.4); the fourth fin combination is held at 0.
pub fn mixer() -> DMatrix<f64> {
    let mut m = DMatrix::zeros(6, 5);
    m[(0, 1)] = 1.0;
    m[(1, 3)] = 1.0;
    m[(2, 0)] = 1.0;
    m[(4, 0)] = -1.0;
    m[(3, 2)] = 1.0;
    m[(5, 2)] = -1.0;
    for f in 2..6 {
        m[(f, 4)] = 1.0;
    }
    m
}

/// Rate-loop states by name.
pub const RATE_STATES: [&str; 5] = ["w", "q", "v", "r", "p"];

/// A linearization without the variable `name` of `kind`.
fn missing(kind: &'static str, name: &str) -> SynthError {
    SynthError::NoVariable {
        kind,
        name: name.to_string(),
    }
}

/// The rate-loop model `(A_p 5x5, B_p 5x5 virtual)` from a linearization.
pub fn rate_loop(lin: &Linearization) -> Result<(DMatrix<f64>, DMatrix<f64>), SynthError> {
    let si: Vec<usize> = RATE_STATES
        .iter()
        .map(|s| lin.state_index(s).ok_or_else(|| missing("state", s)))
        .collect::<Result<_, _>>()?;
    let ui: Vec<usize> = PHYSICAL_CHANNELS
        .iter()
        .map(|s| lin.input_index(s).ok_or_else(|| missing("input", s)))
        .collect::<Result<_, _>>()?;
    let (a, b) = (lin.a_matrix(), lin.b_matrix());
    let ap = DMatrix::from_fn(5, 5, |i, j| a[(si[i], si[j])]);
    let bphys = DMatrix::from_fn(5, 6, |i, j| b[(si[i], ui[j])]);
    Ok((ap, bphys * mixer()))
}

/// Rate-loop outputs `(alpha, beta)` of a linearization: their rows of C on [`RATE_STATES`]
/// (2 x 5; at the zero-incidence trim `d alpha / d w = 1/V`, `d beta / d v = 1/V`).
pub fn incidence_rows(lin: &Linearization) -> Result<DMatrix<f64>, SynthError> {
    let si: Vec<usize> = RATE_STATES
        .iter()
        .map(|s| lin.state_index(s).ok_or_else(|| missing("state", s)))
        .collect::<Result<_, _>>()?;
    let oi: Vec<usize> = INCIDENCE_INPUTS
        .iter()
        .map(|s| lin.output_index(s).ok_or_else(|| missing("output", s)))
        .collect::<Result<_, _>>()?;
    let c = lin.c_matrix();
    Ok(DMatrix::from_fn(2, 5, |i, j| c[(oi[i], si[j])]))
}

/// The cavity-memory coupling of the design model ([`WeightsConfig::memory_coupling`]):
/// `A_qs - A_f = u w` on the rate-loop states, reached through a first-order lag `lag = L/V`.
#[derive(Debug, Clone)]
pub struct MemoryCoupling {
    /// 5 x k: where the coupling acts (singular vectors times singular values).
    pub u: DMatrix<f64>,
    /// k x 5: what drives it.
    pub w: DMatrix<f64>,
    /// The lag \[s\].
    pub lag: f64,
}

impl MemoryCoupling {
    /// The low-rank factorization of `a_qs - a_f` (singular values above 1e-9 of the largest
    /// entry of `a_f` kept) with the lag `lag`; `None` when the difference vanishes.
    pub fn new(a_f: &DMatrix<f64>, a_qs: &DMatrix<f64>, lag: f64) -> Option<MemoryCoupling> {
        let d = a_qs - a_f;
        let svd = d.clone().svd(true, true);
        let (u, vt) = (svd.u?, svd.v_t?);
        let tol = 1e-9 * a_f.amax().max(1.0);
        let keep: Vec<usize> = (0..svd.singular_values.len())
            .filter(|&k| svd.singular_values[k] > tol)
            .collect();
        if keep.is_empty() {
            return None;
        }
        let uu = DMatrix::from_fn(5, keep.len(), |i, k| {
            u[(i, keep[k])] * svd.singular_values[keep[k]]
        });
        let ww = DMatrix::from_fn(keep.len(), 5, |k, j| vt[(keep[k], j)]);
        Some(MemoryCoupling { u: uu, w: ww, lag })
    }
}

/// One linearized scheduling point.
#[derive(Debug, Clone)]
pub struct PlantPoint {
    /// (V, sigma).
    pub rho: Vec<f64>,
    /// The linearization.
    pub lin: Linearization,
    /// The generalized plant.
    pub gp: GenPlant,
    /// Cavity radius at the transom at the trim \[m\].
    pub cavity_radius_transom: f64,
    /// Trim fin immersion \[1\].
    pub fin_immersion: f64,
}

/// Linearizes and builds the generalized plant at (V, sigma); errors when the cavity does not
/// reach the transom (its radius there must exceed the body radius).
pub fn plant_point(
    params: &PlantParams,
    w: &WeightsConfig,
    v: f64,
    sigma: f64,
) -> Result<PlantPoint, SynthError> {
    let plant_err = |e: &dyn std::fmt::Display| SynthError::Plant(e.to_string());
    let lin = sixdof::linearize(params, v, sigma).map_err(|e| plant_err(&e))?;
    let plant = Plant::trimmed(params.clone(), 0.0, v, sigma).map_err(|e| plant_err(&e))?;
    let out = plant.outputs().map_err(|e| plant_err(&e))?;
    let tr = sixdof::trim(params, v, sigma).map_err(|e| plant_err(&e))?;
    if out.cavity_radius_transom <= params.radius {
        return Err(SynthError::Plant(format!(
            "at V = {v}, sigma = {sigma} the cavity does not reach the transom: R_c = {} m <= R = {} m",
            out.cavity_radius_transom, params.radius
        )));
    }
    let (ap, bv) = rate_loop(&lin)?;
    let c_inc = incidence_rows(&lin)?;
    // The incidence unit of this point (scheduled in V and sigma when the config says so).
    let mut w_here = w.clone();
    if let Some(inc) = w_here.incidence.as_mut() {
        inc.max = inc.max_at(v, sigma);
    }
    let w = &w_here;
    let tau = w.tau_act.unwrap_or(params.tau_act);
    let coupling = if w.memory_coupling {
        let qs = sixdof::linearize_with_cavity(params, v, sigma, sixdof::LinearCavity::QuasiSteady)
            .map_err(|e| plant_err(&e))?;
        let (aq, _) = rate_loop(&qs)?;
        MemoryCoupling::new(&ap, &aq, params.length / v)
    } else {
        None
    };
    Ok(PlantPoint {
        rho: vec![v, sigma],
        gp: generalized_plant(&ap, &bv, &c_inc, coupling.as_ref(), w, tau),
        cavity_radius_transom: out.cavity_radius_transom,
        fin_immersion: tr.fin_immersion,
        lin,
    })
}

/// Row-major (V outer, sigma inner) points of two breakpoint lists.
pub fn grid_points(v: &[f64], s: &[f64]) -> Vec<(f64, f64)> {
    v.iter()
        .flat_map(|&a| s.iter().map(move |&b| (a, b)))
        .collect()
}

/// The plant digest of docs/interfaces.md 5: SHA-256 of the plant parameters, the model version and
/// the grid, in the data file's hex form ([`sha256_hex`]).
pub fn plant_digest(params: &PlantParams, v: &[f64], s: &[f64]) -> String {
    let text = serde_json::json!({
        "plant_params": params,
        "model_version": format!("hssv {}", env!("CARGO_PKG_VERSION")),
        "grid": {"V": v, "sigma": s},
    })
    .to_string();
    sha256_hex(text.as_bytes())
}

/// The flyable envelope over the design box (trim authority at most
/// [`sixdof::TRIM_AUTHORITY_FRACTION`], `hssv::vehicle::sixdof::envelope`), tabulated every 5 m/s
/// and at every V breakpoint; for a single-point design, at that point.
pub fn flyable_envelope(
    params: &PlantParams,
    vb: &[f64],
    sb: &[f64],
) -> Result<sixdof::Envelope, SynthError> {
    let (v0, v1) = (vb[0], vb[vb.len() - 1]);
    let mut speeds: Vec<f64> = vb.to_vec();
    let mut v = (v0 / 5.0).ceil() * 5.0;
    while v < v1 {
        speeds.push(v);
        v += 5.0;
    }
    speeds.sort_by(f64::total_cmp);
    speeds.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    sixdof::Envelope::compute(
        params,
        &speeds,
        sb[0],
        sb[sb.len() - 1],
        sixdof::TRIM_AUTHORITY_FRACTION,
    )
    .map_err(|e| SynthError::Plant(e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mixer_maps_virtual_to_physical() {
        let m = mixer();
        // Pure elevator: f1 = -f3, nothing else.
        let e = m.column(0);
        assert_eq!(
            e.iter().copied().collect::<Vec<_>>(),
            vec![0.0, 0.0, 1.0, 0.0, -1.0, 0.0]
        );
        // Aileron: equal on all four fins.
        assert_eq!(
            m.column(4).iter().copied().collect::<Vec<_>>(),
            vec![0.0, 0.0, 1.0, 1.0, 1.0, 1.0]
        );
        assert_eq!(m.rank(1e-12), 5);
    }
}
