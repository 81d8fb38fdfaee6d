//! The a-posteriori checks of the design: the closed loop at every analysis point, and the
//! time-varying simulation of the interpolated LPV closed loop (docs/synthesis.md 3.3, 7.4 iii-e).

use super::certificate::Certificate;
use super::config::{Config, WeightsConfig};
use super::interpolation::{interpolate, interpolate_plant};
use super::plant::{PlantPoint, plant_point};
use super::synthesis::Design;
use crate::analysis::{Controller, GenPlant, closed_loop, hinf_norm};
use crate::lpvsf;
use crate::tvsim::{Bounds, Multisine, SimOptions, Trajectory, TvSim, try_simulate_lpv};
use hssv::lpv::data::from_dmatrix;
use hssv::vehicle::sixdof::PlantParams;
use serde::Serialize;

/// A closed-loop analysis at one point.
#[derive(Debug, Clone, Serialize)]
pub struct AnalysisPoint {
    /// (V, sigma).
    pub rho: Vec<f64>,
    /// On the synthesis grid.
    pub grid_point: bool,
    /// Inside the flyable envelope (the certificate at gamma there; at
    /// `scheduling.relax_outside_envelope` gamma outside it, and `hinf` is the unweighted norm).
    pub in_envelope: bool,
    /// Which controller: `"reconstructed"` (at grid points) or `"interpolated"`.
    pub controller: String,
    /// Closed-loop spectral abscissa \[1/s\].
    pub abscissa: f64,
    /// Closed-loop H-infinity norm d -> e over the inputs the certificate covers (all of d for
    /// output feedback; for state feedback, d without the measurement noise, which that problem
    /// does not model).
    pub hinf: f64,
    /// State feedback: the norm with the measurement noise too (the realized controller reads
    /// the state out of noisy measurements).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hinf_with_noise: Option<f64>,
    /// Frequency of the peak \[rad/s\].
    pub peak_freq: f64,
    /// Spectral radius of the sampled loop (`analysis.sample_time`, one step of delay; 1 or above,
    /// the co-simulated loop diverges) \[1\].
    pub sampled_radius: f64,
    /// The same as a continuous-time abscissa, `ln(radius) / sample_time` \[1/s\]: comparable with
    /// `abscissa`, positive when the sampled loop diverges.
    pub sampled_abscissa: f64,
    /// Closed-loop matrices (A, B, C, D), row-major; omitted for dense points unless configured.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub closed_loop: Option<[Vec<Vec<f64>>; 4]>,
}

/// The breakpoints `bp` with every interval cut into `k` equal parts (the dense analysis grid).
pub(super) fn subdivide(bp: &[f64], k: usize) -> Vec<f64> {
    let mut out = vec![bp[0]];
    for w in bp.windows(2) {
        for i in 1..=k {
            out.push(w[0] + (w[1] - w[0]) * i as f64 / k as f64);
        }
    }
    out
}

/// The closed loop at every dense point `dense_pts`: at the grid points `grid_pts` the plant
/// `plants[i]` with the reconstructed controller `ks[i]`, elsewhere the plant linearized there
/// with the controllers interpolated as the FMU does. Returns the analysis points and the dense
/// plants, in the order of `dense_pts`.
#[allow(clippy::too_many_arguments)]
pub(super) fn analyze(
    cfg: &Config,
    params: &PlantParams,
    syn: &Design,
    cert: &Certificate,
    grid_pts: &[(f64, f64)],
    plants: &[PlantPoint],
    ks: &[Controller],
    dense_pts: &[(f64, f64)],
) -> Result<(Vec<AnalysisPoint>, Vec<PlantPoint>), crate::SynthError> {
    // The design model without its approximations of the loop delay, for the sampled-loop check
    // (which has the delay itself).
    let no_delay = WeightsConfig {
        delay: 0.0,
        pade_delay: None,
        ..cfg.weights.clone()
    };
    let mut analysis = Vec::new();
    let on_grid = |v: f64, s: f64| {
        grid_pts
            .iter()
            .position(|&(a, b)| (a - v).abs() < 1e-9 && (b - s).abs() < 1e-9)
    };
    let mut dense_plants = Vec::new();
    for &(v, s) in dense_pts {
        let (pp, k, name, gp) = match on_grid(v, s) {
            Some(i) => (plants[i].clone(), ks[i].clone(), "reconstructed", true),
            None => {
                let pp = plant_point(params, &cfg.weights, v, s)?;
                let k = interpolate(cfg, ks, &[v, s]);
                (pp, k, "interpolated", false)
            }
        };
        let full = closed_loop(&pp.gp, &k);
        // The inputs the certificate covers (state feedback: without the measurement noise).
        let (cl, hinf_with_noise) = match syn.certified_inputs() {
            None => (full, None),
            Some(cols) => {
                let h = hinf_norm(&full, cfg.analysis.hinf_tol).value;
                (
                    crate::analysis::Ss {
                        b: lpvsf::columns(&full.b, cols),
                        d: lpvsf::columns(&full.d, cols),
                        ..full
                    },
                    Some(h),
                )
            }
        };
        let h = hinf_norm(&cl, cfg.analysis.hinf_tol);
        let sampled_radius = crate::analysis::sampled_loop_radius(
            &plant_point(params, &no_delay, v, s)?.gp,
            &k,
            cfg.analysis.sample_time,
        );
        analysis.push(AnalysisPoint {
            rho: vec![v, s],
            grid_point: gp,
            in_envelope: cert.inside(&[v, s]),
            controller: name.into(),
            abscissa: h.abscissa,
            hinf: h.value,
            hinf_with_noise,
            peak_freq: h.freq,
            sampled_radius,
            sampled_abscissa: sampled_radius.ln() / cfg.analysis.sample_time,
            closed_loop: (gp || cfg.analysis.dense_matrices).then(|| {
                [
                    from_dmatrix(&cl.a),
                    from_dmatrix(&cl.b),
                    from_dmatrix(&cl.c),
                    from_dmatrix(&cl.d),
                ]
            }),
        });
        dense_plants.push(pp);
    }
    Ok((analysis, dense_plants))
}

/// The time-varying check of the interpolated LPV closed loop (docs/synthesis.md 3.3 last paragraph,
/// 7.4 iii-e): V and sigma sweep their box as triangle waves at exactly their rate bounds
/// ([`Trajectory::box_triangles`]), the plant is the dense analysis grid's linearizations
/// interpolated multilinearly, the controller is the one the FMU evaluates (the stored grid
/// controllers interpolated, with the rho-dot term when X depends on rho), and d is a seeded
/// multisine of unit RMS on every normalized channel over 0.1-300 rad/s. `||e||_2 / ||d||_2`
/// must not exceed gamma; it is a lower bound of the induced norm along this one trajectory.
pub(super) fn time_varying_check(
    cfg: &Config,
    lpv: &[crate::lpvsyn::LpvPoint],
    ks: &[Controller],
    dense_bps: [&[f64]; 2],
    dense_plants: &[GenPlant],
) -> TvSim {
    let (vb, sb) = (&cfg.scheduling.v, &cfg.scheduling.sigma);
    let bounds = Bounds::new(
        &[vb[0], sb[0]],
        &[vb[vb.len() - 1], sb[sb.len() - 1]],
        &cfg.scheduling.rate_bounds,
    );
    let traj = Trajectory::box_triangles(&bounds);
    let nd = dense_plants[0].nd;
    let d = Multisine::new(&vec![1.0; nd], 8, (0.1, 300.0), 20261213);
    let mut opt = SimOptions::new(cfg.analysis.tv_step, cfg.analysis.tv_duration);
    opt.tail = cfg.analysis.tv_tail;
    let rate_terms = lpv.iter().any(|k| !k.ak_rate.is_empty());
    try_simulate_lpv(
        &opt,
        &traj,
        &bounds,
        |rho| Ok::<_, std::convert::Infallible>(interpolate_plant(dense_bps, dense_plants, rho)),
        |rho, rho_dot| {
            Ok(if rate_terms {
                let at: Vec<Controller> = lpv.iter().map(|k| k.at(rho_dot)).collect();
                interpolate(cfg, &at, rho)
            } else {
                interpolate(cfg, ks, rho)
            })
        },
        |t| d.eval(t),
    )
}
