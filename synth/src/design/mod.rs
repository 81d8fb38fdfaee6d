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
//! | `joint` | the joint synthesis of either structure (output or state feedback) |
//! | `interpolation` | multilinear interpolation of grid controllers and plants (the FMU's) |
//! | `checks` | the closed loops at the analysis points and the time-varying check |
//! | `baselines` | the single-point and output-blending baselines |
//! | `report` | the JSON report and its Markdown summary |

mod baselines;
mod blend;
mod checks;
mod config;
mod genplant;
mod interpolation;
mod joint;
mod plant;
mod report;

pub use baselines::{BaselineComparison, BlendPoint};
pub use blend::{blend, blended_basis, overlaps, xbasis};
pub use checks::AnalysisPoint;
pub use config::{
    AnalysisConfig, CommandFilter, Config, DeltaShape, IncidenceWeights, LyapunovConfig,
    NoiseShape, PerAxis, PerChannel, RegionsConfig, SchedulingConfig, WeightsConfig,
};
pub use genplant::{controller_inputs, generalized_plant, state_readout};
pub use interpolation::{interpolate, interpolate_on, interpolate_plant, multilinear_weights};
pub use plant::{
    MemoryCoupling, PlantPoint, RATE_STATES, flyable_envelope, grid_points, incidence_rows, mixer,
    plant_digest, plant_point, rate_loop,
};
pub use report::{Report, RunReport, markdown};

use crate::analysis::{Controller, GenPlant, closed_loop, hinf_norm};
use crate::lpvsf::{self, SfSynthesis};
use crate::lpvsyn::{Basis, GridPlant, synthesize};
use baselines::{baseline_comparison, output_blending_baseline};
use checks::time_varying_check;
use hssv::lpv::data::{
    ControllerData, GridPoint, PHYSICAL_CHANNELS, SCHEMA_VERSION, Scheduling, VIRTUAL_CONTROLS,
    from_dmatrix,
};
use hssv::vehicle::sixdof::PlantParams;
use joint::{Design, opts};
use report::run_report;

/// Runs the HSSV design; returns the controller data and the report.
pub fn design(
    cfg: &Config,
    params: &PlantParams,
    log: &mut dyn FnMut(&str),
) -> Result<(ControllerData, Report), String> {
    let t0 = std::time::Instant::now();
    let (vb, sb) = (&cfg.scheduling.v, &cfg.scheduling.sigma);
    let pts = grid_points(vb, sb);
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
    let regions = &cfg.regions.v;
    let envelope = flyable_envelope(params, vb, sb)?;
    let relax = cfg.scheduling.relax_outside_envelope;
    if !(relax.is_finite() && relax >= 1.0) {
        return Err(format!(
            "scheduling.relax_outside_envelope = {relax}: must be a finite number >= 1"
        ));
    }
    // Inside the flyable envelope: the certificate at gamma; outside it at relax * gamma.
    let inside = |rho: &[f64]| envelope.contains(rho[0], rho[1]);
    // The plant the LMIs (and the reconstruction) see: errors weighted by 1/relax outside.
    let lmi_plant = |p: &PlantPoint| -> GenPlant {
        let mut gp = p.gp.clone();
        if !inside(&p.rho) && relax != 1.0 {
            for i in 0..gp.ne {
                gp.c.row_mut(i).scale_mut(1.0 / relax);
                gp.d.row_mut(i).scale_mut(1.0 / relax);
            }
        }
        gp
    };
    let outside = plants.iter().filter(|p| !inside(&p.rho)).count();
    if outside > 0 {
        log(&format!(
            "{outside} of {} grid points lie outside the flyable envelope: certified at {relax} gamma there",
            plants.len()
        ));
    }
    // The joint partition-of-unity synthesis.
    let grid = GridPlant {
        points: plants.iter().map(|p| p.rho.clone()).collect(),
        plants: plants.iter().map(&lmi_plant).collect(),
    };
    let yb = blended_basis(cfg, regions)?;
    let pointwise = cfg.lyapunov.x == "pointwise";
    if pointwise && cfg.lyapunov.feedback != "state" {
        return Err("lyapunov.x = \"pointwise\" needs lyapunov.feedback = \"state\"".into());
    }
    let xb = if pointwise {
        Basis::constant(2)
    } else {
        xbasis(cfg, regions)?
    };
    log(&format!(
        "joint synthesis on {} points ({} regions, Y basis {:?}): gamma minimization, then the {} back-off (minutes) ...",
        grid.points.len(),
        regions.len(),
        yb.names,
        cfg.lyapunov.backoff
    ));
    let syn = match cfg.lyapunov.feedback.as_str() {
        "output" => Design::Output(Box::new(synthesize(
            &grid,
            &opts(cfg, yb, xb, Some(cfg.lyapunov.backoff)),
        )?)),
        "state" => {
            let mut o = lpvsf::Options::new(xb, &cfg.scheduling.rate_bounds);
            o.backoff = Some(cfg.lyapunov.backoff);
            o.verbose = std::env::var_os("HSSV_SYNTH_VERBOSE").is_some();
            let cf = cfg.weights.command_filter.clone().ok_or(
                "lyapunov.feedback = \"state\" needs weights.command_filter (the FMU's controller is strictly proper)",
            )?;
            let filtered = cf.apply_grid(&grid);
            let syns = if pointwise {
                // One LTI design per grid point, in the same (physical) controller coordinates:
                // the gains interpolate, but no Lyapunov function covers rho moving.
                // The points are independent: solved on all cores from one queue (the point
                // times differ by 3x), each solve on one thread, results kept in grid order.
                let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
                let n = filtered.points.len();
                let mut o = o.clone();
                o.threads = 1;
                let next = std::sync::atomic::AtomicUsize::new(0);
                let mut results: Vec<(usize, Result<SfSynthesis, String>)> =
                    std::thread::scope(|sc| {
                        let handles: Vec<_> = (0..workers.min(n))
                            .map(|_| {
                                let (f, o, next) = (&filtered, &o, &next);
                                sc.spawn(move || {
                                    let mut done = Vec::new();
                                    loop {
                                        let i =
                                            next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                                        if i >= n {
                                            break done;
                                        }
                                        let one = GridPlant {
                                            points: vec![f.points[i].clone()],
                                            plants: vec![f.plants[i].clone()],
                                        };
                                        done.push((
                                            i,
                                            lpvsf::synthesize(&one, o).map_err(|e| {
                                                format!(
                                                    "pointwise design at {:?}: {e}",
                                                    f.points[i]
                                                )
                                            }),
                                        ));
                                    }
                                })
                            })
                            .collect();
                        handles
                            .into_iter()
                            .flat_map(|h| h.join().expect("a pointwise design thread panicked"))
                            .collect()
                    });
                results.sort_by_key(|(i, _)| *i);
                let results = results.into_iter().map(|(_, r)| r);
                let mut syns = Vec::new();
                for (rho, r) in filtered.points.iter().zip(results) {
                    let s = r?;
                    log(&format!(
                        "  point {rho:?}: gamma* = {:.4}, gamma = {:.4}",
                        s.gamma_star, s.gamma
                    ));
                    syns.push((Some(rho.clone()), s));
                }
                syns
            } else {
                vec![(None, lpvsf::synthesize(&filtered, &o)?)]
            };
            Design::State(syns, cf)
        }
        other => {
            return Err(format!(
                "lyapunov.feedback must be \"output\" or \"state\", not {other:?}"
            ));
        }
    };
    let (gamma, gamma_star, size) = (syn.gamma(), syn.gamma_star(), syn.size());
    log(&format!(
        "joint: gamma* = {gamma_star:.4}, gamma = {gamma:.4} ({} vars, {} cones, {} rows; stages {:.1} s + {:.1} s)",
        size.variables,
        size.psd_cones,
        size.rows,
        syn.solve_times().0,
        syn.solve_times().1
    ));
    // Per-region solo diagnostics, after the joint design (which is the product): a region that
    // fails its a-posteriori check is reported, not fatal.
    let mut solo = Vec::new();
    let mut regional: Vec<(usize, [f64; 2], Vec<Controller>)> = Vec::new();
    for (r, reg) in regions
        .iter()
        .enumerate()
        .filter(|_| cfg.analysis.solo_regions && matches!(syn, Design::Output(_)))
    {
        let sel: Vec<&PlantPoint> = plants
            .iter()
            .filter(|p| p.rho[0] >= reg[0] - 1e-9 && p.rho[0] <= reg[1] + 1e-9)
            .collect();
        let grid = GridPlant {
            points: sel.iter().map(|p| p.rho.clone()).collect(),
            plants: sel.iter().map(|p| lmi_plant(p)).collect(),
        };
        let yb = blended_basis(cfg, &[*reg])?;
        let xb = xbasis(cfg, &[*reg])?;
        log(&format!(
            "region {r} {reg:?} solo (diagnostic) on {} points ...",
            grid.points.len()
        ));
        let s = match synthesize(&grid, &opts(cfg, yb, xb, Some(cfg.lyapunov.backoff))) {
            Ok(s) => s,
            Err(e) => {
                log(&format!(
                    "region {r} {reg:?} solo: no certified solution ({e})"
                ));
                continue;
            }
        };
        log(&format!(
            "region {r} {reg:?} solo: gamma* = {:.4} ({} points, {} vars, {} rows, {:.1} s, {})",
            s.gamma_star,
            sel.len(),
            s.size.variables,
            s.size.rows,
            s.stage1.solve_time,
            s.stage1.status
        ));
        solo.push(run_report(
            &format!("region {r} V in {reg:?} (solo)"),
            sel.len(),
            &s,
        ));
        // The region's own controllers, for the output-blending baseline (3.4).
        let ks_r: Result<Vec<Controller>, String> = sel
            .iter()
            .map(|p| s.controller(&p.rho, &lmi_plant(p)).map(|k| k.k0))
            .collect();
        match ks_r {
            Ok(k) => regional.push((r, *reg, k)),
            Err(e) => log(&format!("region {r}: reconstruction failed ({e})")),
        }
    }
    let joint = syn.run_report("joint blended synthesis", plants.len());
    // Reconstruction at the grid points.
    let lpv: Vec<crate::lpvsyn::LpvPoint> = plants
        .iter()
        .map(|p| syn.controller(&p.rho, &lmi_plant(p), &cfg.weights))
        .collect::<Result<_, _>>()?;
    let ks: Vec<Controller> = lpv.iter().map(|k| k.k0.clone()).collect();
    // Dense grid.
    let sub = |bp: &[f64], k: usize| -> Vec<f64> {
        let mut out = vec![bp[0]];
        for w in bp.windows(2) {
            for i in 1..=k {
                out.push(w[0] + (w[1] - w[0]) * i as f64 / k as f64);
            }
        }
        out
    };
    let dv = sub(vb, cfg.analysis.v_subdivisions);
    let ds = sub(sb, cfg.analysis.sigma_subdivisions);
    let dense_pts = grid_points(&dv, &ds);
    log(&format!(
        "analysis: linearizing, closing the loop and computing H-infinity norms at {} points ...",
        dense_pts.len()
    ));
    // The design model without its approximations of the loop delay, for the sampled-loop check
    // (which has the delay itself).
    let no_delay = WeightsConfig {
        delay: 0.0,
        pade_delay: None,
        ..cfg.weights.clone()
    };
    let mut analysis = Vec::new();
    let on_grid = |v: f64, s: f64| {
        pts.iter()
            .position(|&(a, b)| (a - v).abs() < 1e-9 && (b - s).abs() < 1e-9)
    };
    let mut dense_plants = Vec::new();
    for &(v, s) in &dense_pts {
        let (pp, k, name, gp) = match on_grid(v, s) {
            Some(i) => (plants[i].clone(), ks[i].clone(), "reconstructed", true),
            None => {
                let pp = plant_point(params, &cfg.weights, v, s)?;
                let k = interpolate(cfg, &ks, &[v, s]);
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
            in_envelope: inside(&[v, s]),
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
    let dense_grid = GridPlant {
        points: dense_plants.iter().map(|p| p.rho.clone()).collect(),
        plants: dense_plants.iter().map(|p| p.gp.clone()).collect(),
    };
    // The LMIs re-evaluated on the dense grid, each point with the weighting the certificate
    // claims there.
    let dchk = syn.check_at(&GridPlant {
        points: dense_plants.iter().map(|p| p.rho.clone()).collect(),
        plants: dense_plants.iter().map(&lmi_plant).collect(),
    })?;
    let baseline = match &cfg.analysis.baseline_controller {
        Some(path) => match baseline_comparison(path, &analysis, &dense_plants, cfg) {
            Ok(b) => {
                log(&format!(
                    "single-point baseline {path} on the {} dense points: {} unstable, max H-inf {:.4} (LPV {:.4})",
                    b.points.len(),
                    b.unstable,
                    b.max_hinf_baseline,
                    b.max_hinf_lpv
                ));
                Some(b)
            }
            Err(e) => {
                log(&format!("single-point baseline {path}: not analyzed ({e})"));
                None
            }
        },
        None => None,
    };
    let output_blending = output_blending_baseline(cfg, &regional, &analysis, &dense_plants);
    if !output_blending.is_empty() {
        let worst = |f: fn(&BlendPoint) -> f64| {
            output_blending
                .iter()
                .map(f)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        log(&format!(
            "output blending (3.4) at {} overlap points: max H-inf {:.4} (joint design there {:.4}), max Re(lambda) {:.3}",
            output_blending.len(),
            worst(|b| b.hinf_blended),
            worst(|b| b.hinf_joint),
            worst(|b| b.abscissa_blended)
        ));
    }
    log("time-varying simulation of the LPV closed loop along the rate bounds ...");
    let tv = time_varying_check(cfg, &lpv, &ks, [&dv, &ds], &dense_grid.plants);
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
    let worst = |f: &dyn Fn(&AnalysisPoint) -> bool| {
        analysis
            .iter()
            .filter(|a| a.in_envelope && f(a))
            .map(|a| a.hinf)
            .fold(0.0f64, f64::max)
    };
    let summary = serde_json::json!({
        "gamma": gamma,
        "gamma_star": gamma_star,
        "max_hinf_grid_points": worst(&|a| a.grid_point),
        "max_hinf_dense_points": worst(&|a| !a.grid_point),
        "max_abscissa": analysis.iter().map(|a| a.abscissa).fold(f64::NEG_INFINITY, f64::max),
        "max_sampled_radius": analysis.iter().filter(|a| a.in_envelope).map(|a| a.sampled_radius).fold(0.0f64, f64::max),
        "max_sampled_abscissa": analysis.iter().filter(|a| a.in_envelope).map(|a| a.sampled_abscissa).fold(f64::NEG_INFINITY, f64::max),
        "sampled_unstable_points": analysis.iter().filter(|a| a.in_envelope && a.sampled_radius >= 1.0).count(),
        "max_hinf_outside_envelope": analysis.iter().filter(|a| !a.in_envelope).map(|a| a.hinf).fold(0.0f64, f64::max),
        "relax_outside_envelope": relax,
        "analysis_points": analysis.len(),
        "points_in_envelope": analysis.iter().filter(|a| a.in_envelope).count(),
        "dense_lmi_worst_eig": dchk.worst,
        "dense_lmi_worst_eig_normalized": dchk.worst_normalized,
        "dense_lmi_worst": dchk.worst_label,
        "dense_lmi_points": dense_grid.points.len(),
        "time_varying_ratio": tv.ratio,
        "time_varying_consistent": tv.consistent_with(gamma),
    });
    log(&format!("analysis: {summary}"));
    // The controller data file.
    let mix = mixer();
    let digest = plant_digest(params, vb, sb);
    let points = plants
        .iter()
        .zip(&lpv)
        .map(|(p, k)| GridPoint {
            rho: p.rho.clone(),
            u_trim: PHYSICAL_CHANNELS
                .iter()
                .map(|c| p.lin.trim.input.get(c).unwrap_or(0.0))
                .collect(),
            ak0: from_dmatrix(&k.k0.ak),
            ak_rho_dot: k.ak_rate.iter().map(from_dmatrix).collect(),
            bk: from_dmatrix(&k.k0.bk),
            ck: from_dmatrix(&k.k0.ck),
            dk: from_dmatrix(&k.k0.dk),
        })
        .collect();
    let data = ControllerData {
        schema_version: SCHEMA_VERSION,
        scheduling: Scheduling {
            names: vec!["V".into(), "sigma".into()],
            units: vec!["m/s".into(), "1".into()],
            breakpoints: vec![vb.clone(), sb.clone()],
            interpolation: "multilinear".into(),
        },
        rate_bounds: cfg.scheduling.rate_bounds.clone(),
        inputs: controller_inputs(&cfg.weights),
        virtual_controls: VIRTUAL_CONTROLS.iter().map(|s| s.to_string()).collect(),
        physical_channels: PHYSICAL_CHANNELS.iter().map(|s| s.to_string()).collect(),
        points,
        mixer: from_dmatrix(&mix),
        limits: vec![params.delta_max; 6],
        gamma,
        plant_digest: digest.clone(),
        envelope: Some(envelope.clone()),
        content_sha256: String::new(),
    };
    data.validate()?;
    let plant_points = plants
        .iter()
        .map(|p| {
            serde_json::json!({
                "V": p.rho[0], "sigma": p.rho[1],
                "cavity_radius_transom": p.cavity_radius_transom,
                "fin_immersion_trim": p.fin_immersion,
                "linearization": p.lin,
            })
        })
        .collect();
    let report = Report {
        config: cfg.clone(),
        plant_digest: digest,
        plant_points,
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
            assert!(e.contains("relax_outside_envelope"), "{e}");
        }
    }
}
