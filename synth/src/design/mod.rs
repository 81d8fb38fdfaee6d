//! The HSSV rate-loop design (docs/synthesis.md 4.1-4.2, 3.3; docs/model.md 3; docs/interfaces.md 5).
//!
//! - The gridded plant: `sixdof::linearize` at the zero-incidence trims, reduced to the rate loop
//!   `x_p = (w, q, v, r, p)`, the six physical deflections mixed from the five virtual controls
//!   `(delta_e, delta_c_p, delta_r, delta_c_y, delta_a)` by a fixed mixer ([`mixer`]).
//! - The generalized plant of 4.1 (13 states: rigid body 5, first-order actuators 5, W_p 3;
//!   d = (r_hat 3, n_hat 3, w_delta 5), e = (e_p 3, e_u 5, z_delta 5), y = (r 3, omega + noise 3)),
//!   weights from the config file ([`Config`]).
//! - Regions overlapping in V, blended by C1 cubic partitions of unity (joint synthesis with one
//!   common gamma, 3.3); per-region solo gammas as diagnostics.
//! - Reconstruction at every grid point, a-posteriori analysis on the grid and a denser grid, and
//!   the controller data file plus a report.
//!
//! [`design`] runs it; the parts live in modules named after their job, and everything public is
//! re-exported here:
//!
//! | module | job |
//! |---|---|
//! | `config` | the TOML config ([`Config`] and its sections) and its checks |
//! | `plant` | the rate-loop model per grid point ([`plant_point`]), the mixer, the memory coupling, the flyable envelope, the plant digest |
//! | `genplant` | the generalized plant of 4.1 ([`generalized_plant`]) and the state-feedback readout |
//! | `blend` | the partition of unity over the regions and the Lyapunov bases on it |
//! | `certificate` | where the certificate holds at gamma (the flyable envelope) and the plants the LMIs see |
//! | `synthesis` | the joint synthesis of either structure (output or state feedback) and the solo regions |
//! | `interpolation` | multilinear interpolation of grid controllers and plants (the FMU's) |
//! | `checks` | the closed loops at the analysis points and the time-varying check |
//! | `baselines` | the single-point and output-blending baselines |
//! | `data_file` | the controller data file of docs/interfaces.md 5, and a grid point's controller read back |
//! | `report` | the JSON report and its Markdown summary |
//! | `wall` | a data file's loop with the plant linearized on the cavity wall, planing (issue 10) |

mod baselines;
mod blend;
mod certificate;
mod checks;
mod config;
mod data_file;
mod genplant;
mod interpolation;
mod plant;
mod report;
mod synthesis;
mod wall;

pub use baselines::{BaselineComparison, BlendPoint};
pub use blend::{blend, blended_basis, overlaps, xbasis};
pub use checks::AnalysisPoint;
pub use config::{
    AnalysisConfig, CommandFilter, Config, DeltaShape, IncidenceWeights, LyapunovConfig,
    NoiseShape, PerAxis, PerChannel, RegionsConfig, SchedulingConfig, WeightsConfig,
};
pub use data_file::grid_point_controller;
pub use genplant::{controller_inputs, generalized_plant, state_readout};
pub use interpolation::{interpolate, interpolate_on, interpolate_plant, multilinear_weights};
pub use plant::{
    MemoryCoupling, PlantPoint, RATE_STATES, flyable_envelope, grid_points, incidence_rows, mixer,
    plant_digest, plant_point, rate_loop,
};
pub use report::{Report, RunReport, markdown};
pub use wall::{WallLoopPoint, grid_controller, wall_loop};

use crate::analysis::Controller;
use crate::error::SynthError;
use crate::lpvsyn::{GridPlant, LpvPoint};
use certificate::Certificate;
use hssv::lpv::data::ControllerData;
use hssv::vehicle::sixdof::PlantParams;

/// Runs the HSSV design; returns the controller data and the report.
pub fn design(
    cfg: &Config,
    params: &PlantParams,
    log: &mut dyn FnMut(&str),
) -> Result<(ControllerData, Report), SynthError> {
    let t0 = std::time::Instant::now();
    let (vb, sb) = (&cfg.scheduling.v, &cfg.scheduling.sigma);
    let pts = grid_points(vb, sb);
    let plants = linearize_grid(cfg, params, &pts, log)?;
    let cert = Certificate::new(cfg, params)?;
    let outside = plants.iter().filter(|p| !cert.inside(&p.rho)).count();
    if outside > 0 {
        log(&format!(
            "{outside} of {} grid points lie outside the flyable envelope: certified at {} gamma there",
            plants.len(),
            cert.relax
        ));
    }
    // The joint partition-of-unity synthesis.
    let grid = GridPlant {
        points: plants.iter().map(|p| p.rho.clone()).collect(),
        plants: plants.iter().map(|p| cert.lmi_plant(p)).collect(),
    };
    let syn = synthesis::joint(cfg, &grid, log)?;
    let (gamma, gamma_star, size) = (syn.gamma(), syn.gamma_star(), syn.size());
    log(&format!(
        "joint: gamma* = {gamma_star:.4}, gamma = {gamma:.4} ({} vars, {} cones, {} rows; stages {:.1} s + {:.1} s)",
        size.variables,
        size.psd_cones,
        size.rows,
        syn.solve_times().0,
        syn.solve_times().1
    ));
    let (solo, regional) = synthesis::solo_regions(cfg, &syn, &plants, &cert, log)?;
    let joint = syn.run_report("joint blended synthesis", plants.len());
    // Reconstruction at the grid points.
    let lpv: Vec<LpvPoint> = plants
        .iter()
        .map(|p| syn.controller(&p.rho, &cert.lmi_plant(p), &cfg.weights))
        .collect::<Result<_, _>>()?;
    let ks: Vec<Controller> = lpv.iter().map(|k| k.k0.clone()).collect();
    // The a-posteriori checks on the dense grid.
    let dv = checks::subdivide(vb, cfg.analysis.v_subdivisions);
    let ds = checks::subdivide(sb, cfg.analysis.sigma_subdivisions);
    let dense_pts = grid_points(&dv, &ds);
    log(&format!(
        "analysis: linearizing, closing the loop and computing H-infinity norms at {} points ...",
        dense_pts.len()
    ));
    let (analysis, dense_plants) =
        checks::analyze(cfg, params, &syn, &cert, &pts, &plants, &ks, &dense_pts)?;
    let dense_grid = GridPlant {
        points: dense_plants.iter().map(|p| p.rho.clone()).collect(),
        plants: dense_plants.iter().map(|p| p.gp.clone()).collect(),
    };
    // The LMIs re-evaluated on the dense grid, each point with the weighting the certificate
    // claims there.
    let dchk = syn.check_at(&GridPlant {
        points: dense_plants.iter().map(|p| p.rho.clone()).collect(),
        plants: dense_plants.iter().map(|p| cert.lmi_plant(p)).collect(),
    })?;
    let baseline = baselines::single_point(cfg, &analysis, &dense_plants, log);
    let output_blending = baselines::output_blending(cfg, &regional, &analysis, &dense_plants, log);
    log("time-varying simulation of the LPV closed loop along the rate bounds ...");
    let tv = checks::time_varying_check(cfg, &lpv, &ks, [&dv, &ds], &dense_grid.plants);
    log(&format!(
        "time-varying check ({}): ||e||/||d|| = {:.4} (gamma {:.4}), {:?}, state norm {:.3e} at the end of the forcing, {:.3e} after the tail, {:.1} s",
        tv.trajectory,
        tv.ratio,
        gamma,
        tv.status,
        tv.forced_end_state_norm,
        tv.final_state_norm,
        tv.wall_time
    ));
    let summary = report::summary(
        gamma,
        gamma_star,
        cert.relax,
        &analysis,
        &dchk,
        dense_grid.points.len(),
        &tv,
    );
    log(&format!("analysis: {summary}"));
    let data = data_file::controller_data(cfg, params, &plants, &lpv, &cert.envelope, gamma)?;
    let report = Report {
        config: cfg.clone(),
        plant_digest: data.plant_digest.clone(),
        plant_points: report::plant_points(&plants),
        regions_solo: solo,
        joint,
        gamma,
        dense_lmi_check: (
            dchk.worst,
            dchk.worst_normalized,
            dchk.worst_label,
            dense_grid.points.len(),
        ),
        analysis,
        output_blending,
        baseline,
        time_varying: tv,
        summary,
        total_time: t0.elapsed().as_secs_f64(),
    };
    Ok((data, report))
}

/// The plant at every grid point (`pts`, row-major), logged; errors at the first point that does
/// not linearize or where the cavity does not reach the transom.
fn linearize_grid(
    cfg: &Config,
    params: &PlantParams,
    pts: &[(f64, f64)],
    log: &mut dyn FnMut(&str),
) -> Result<Vec<PlantPoint>, SynthError> {
    let plants: Vec<PlantPoint> = pts
        .iter()
        .map(|&(v, s)| plant_point(params, &cfg.weights, v, s))
        .collect::<Result<_, _>>()?;
    log(&format!(
        "{} grid points linearized; cavity reaches the transom everywhere (min R_c(L) - R = {:.4} m)",
        plants.len(),
        plants
            .iter()
            .map(|p| p.cavity_radius_transom - params.radius)
            .fold(f64::INFINITY, f64::min)
    ));
    Ok(plants)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_relaxation_outside_the_envelope_is_at_least_one() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/tracking.toml"))
                .unwrap();
        let mut cfg = Config::from_toml(&text).unwrap();
        // Absent: 1 (every grid point at the same gamma, the committed designs' meaning).
        assert_eq!(cfg.scheduling.relax_outside_envelope, 1.0);
        for bad in [0.5, f64::NAN, f64::INFINITY] {
            cfg.scheduling.relax_outside_envelope = bad;
            let e = design(&cfg, &PlantParams::default(), &mut |_| {}).unwrap_err();
            assert!(
                matches!(
                    &e,
                    SynthError::Config {
                        key: "scheduling.relax_outside_envelope",
                        ..
                    }
                ),
                "{e:?}"
            );
            assert!(e.to_string().contains("relax_outside_envelope"), "{e}");
        }
    }
}
