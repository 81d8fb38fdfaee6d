//! The synthesis report: its JSON structure (`synthesis_report.json`) and the Markdown summary.

use super::baselines::{BaselineComparison, BlendPoint};
use super::checks::AnalysisPoint;
use super::config::Config;
use super::plant::PlantPoint;
use crate::lmi::Check;
use crate::lpvsyn::Synthesis;
use crate::tvsim::TvSim;
use serde::Serialize;

/// A synthesis run summary.
#[derive(Debug, Clone, Serialize)]
pub struct RunReport {
    /// What was solved.
    pub name: String,
    /// Grid points used.
    pub grid_points: usize,
    /// gamma*.
    pub gamma_star: f64,
    /// gamma after back-off (when run).
    pub gamma: f64,
    /// Stage reports.
    pub stages: Vec<crate::lpvsyn::StageReport>,
    /// Problem size.
    pub size: crate::lmi::Size,
    /// Basis of X and Y.
    pub x_basis: Vec<String>,
    /// Basis of Y.
    pub y_basis: Vec<String>,
}

pub(super) fn run_report(name: &str, npts: usize, s: &Synthesis) -> RunReport {
    let mut stages = vec![s.stage1.clone()];
    stages.extend(s.stage2_attempts.iter().cloned());
    RunReport {
        name: name.into(),
        grid_points: npts,
        gamma_star: s.gamma_star,
        gamma: s.gamma,
        stages,
        size: s.size,
        x_basis: s.options.xbasis.names.clone(),
        y_basis: s.options.ybasis.names.clone(),
    }
}

/// The whole report.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// The config used.
    pub config: Config,
    /// Plant digest.
    pub plant_digest: String,
    /// Per grid point: (V, sigma), cavity radius at the transom, trim fin immersion, and the
    /// linearization (for the staleness test of docs/interfaces.md 5).
    pub plant_points: Vec<serde_json::Value>,
    /// Per-region solo synthesis (diagnostics, stage 1 only).
    pub regions_solo: Vec<RunReport>,
    /// The joint synthesis.
    pub joint: RunReport,
    /// The common gamma of the controller.
    pub gamma: f64,
    /// Dense a-posteriori LMI check: worst eigenvalue (raw, normalized) and its LMI.
    pub dense_lmi_check: (f64, f64, String, usize),
    /// Closed-loop analysis per point.
    pub analysis: Vec<AnalysisPoint>,
    /// The single-point baseline controller on the same dense grid (when configured).
    pub baseline: Option<BaselineComparison>,
    /// The output-blending baseline (docs/synthesis.md 3.4) at the dense points inside each region
    /// overlap: the solo regions' own controllers run in parallel, outputs mixed linearly.
    pub output_blending: Vec<BlendPoint>,
    /// The time-varying simulation of the LPV closed loop with the parameters at their rate
    /// bounds.
    pub time_varying: TvSim,
    /// Summary: worst norm at grid points / dense points, worst abscissa.
    pub summary: serde_json::Value,
    /// Wall time of the whole run \[s\].
    pub total_time: f64,
}

/// The report's summary: worst norms at the grid points, the dense points and outside the
/// envelope, the sampled loop, the dense LMI check (`dense_lmi`, on `dense_points` points), the
/// time-varying check.
pub(super) fn summary(
    gamma: f64,
    gamma_star: f64,
    relax: f64,
    analysis: &[AnalysisPoint],
    dense_lmi: &Check,
    dense_points: usize,
    tv: &TvSim,
) -> serde_json::Value {
    let worst = |f: &dyn Fn(&AnalysisPoint) -> bool| {
        analysis
            .iter()
            .filter(|a| a.in_envelope && f(a))
            .map(|a| a.hinf)
            .fold(0.0f64, f64::max)
    };
    serde_json::json!({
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
        "dense_lmi_worst_eig": dense_lmi.worst,
        "dense_lmi_worst_eig_normalized": dense_lmi.worst_normalized,
        "dense_lmi_worst": dense_lmi.worst_label,
        "dense_lmi_points": dense_points,
        "time_varying_ratio": tv.ratio,
        "time_varying_consistent": tv.consistent_with(gamma),
    })
}

/// [`Report::plant_points`]: per grid point (V, sigma), the cavity radius at the transom, the trim
/// fin immersion and the linearization.
pub(super) fn plant_points(plants: &[PlantPoint]) -> Vec<serde_json::Value> {
    plants
        .iter()
        .map(|p| {
            serde_json::json!({
                "V": p.rho[0], "sigma": p.rho[1],
                "cavity_radius_transom": p.cavity_radius_transom,
                "fin_immersion_trim": p.fin_immersion,
                "linearization": p.lin,
            })
        })
        .collect()
}

/// The human-readable summary.
pub fn markdown(r: &Report) -> String {
    let mut s = String::new();
    s.push_str("# HSSV LPV rate-loop synthesis report\n\n");
    s.push_str(&format!(
        "Generated by `hssv-synth` from the design config embedded in `synthesis_report.json` \
         (total {:.0} s). Plant digest `{}`.\n\n",
        r.total_time, r.plant_digest
    ));
    s.push_str(&format!(
        "**Common gamma = {:.4}** (joint partition-of-unity synthesis, gamma* = {:.4}, back-off {}).\n\n",
        r.gamma, r.joint.gamma_star, r.config.lyapunov.backoff
    ));
    s.push_str("## Syntheses\n\n| run | points | vars | PSD cones | rows | max block | gamma* | gamma | stage times [s] | stages: objective, solver status | worst LMI eig (normalized) |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
    for run in r.regions_solo.iter().chain(std::iter::once(&r.joint)) {
        s.push_str(&format!(
            "| {} | {} | {} | {} | {} | {} | {:.4} | {:.4} | {} | {} | {} |\n",
            run.name,
            run.grid_points,
            run.size.variables,
            run.size.psd_cones,
            run.size.rows,
            run.size.max_block,
            run.gamma_star,
            run.gamma,
            run.stages
                .iter()
                .map(|x| format!("{:.1}", x.solve_time))
                .collect::<Vec<_>>()
                .join(" + "),
            run.stages
                .iter()
                .map(|x| format!(
                    "{} {}{}",
                    x.objective,
                    x.status,
                    if x.check_passed {
                        ""
                    } else {
                        " (check failed)"
                    }
                ))
                .collect::<Vec<_>>()
                .join(", "),
            run.stages
                .iter()
                .map(|x| format!("{:.1e}", x.worst_lmi_eig_normalized))
                .collect::<Vec<_>>()
                .join(", "),
        ));
    }
    s.push_str(&format!(
        "\nSolo regions are diagnostics: each region alone on its own grid points with the regional basis and its own back-off (their controllers are the output-blending baseline below); the controller uses the joint design's single gamma.\n\n\
         ## A-posteriori checks\n\n- LMIs of the joint solution re-evaluated on the dense grid ({} points, every rate vertex): worst eigenvalue {:.3e} (normalized {:.3e}) in {}.\n- Closed loops (plant linearized at the point, controller reconstructed at grid points, interpolated multilinearly elsewhere): {}\n\n",
        r.dense_lmi_check.3, r.dense_lmi_check.0, r.dense_lmi_check.1, r.dense_lmi_check.2, r.summary
    ));
    let tv = &r.time_varying;
    s.push_str(&format!(
        "## Time-varying check\n\nThe interpolated LPV closed loop (plant: dense-grid linearizations interpolated; controller: as the FMU evaluates it) along {}, driven by a multisine of unit RMS on every normalized channel for {} s, then {} s unforced: **||e||_2 / ||d||_2 = {:.4}** (forced part only {:.4}) against gamma = {:.4}; status {:?}; largest |rho_dot| / bound {:?}; state norm {:.3e} at the end of the forcing, {:.3e} after the tail (largest {:.3e}); {} steps of {} s, {:.0} us per step. Plot: `synthesis_time_varying.png`.\n\n",
        tv.trajectory,
        tv.options.duration,
        tv.options.tail,
        tv.ratio,
        tv.ratio_forced,
        r.gamma,
        tv.status,
        tv.max_rate_ratio,
        tv.forced_end_state_norm,
        tv.final_state_norm,
        tv.max_state_norm,
        tv.steps,
        tv.options.h,
        tv.us_per_step
    ));
    s.push_str("Closed-loop norms over the envelope: `synthesis_hinf.png`.\n\n");
    if let Some(b) = &r.baseline {
        s.push_str(&format!(
            "## The single-point baseline on the same grid\n\n`{}` (designed at {:?} alone, gamma {:.4}, the same weights), its constant controller closed around the plant at each of the {} dense points: **{} unstable**, max frozen H-inf {:.4}, against {:.4} for the LPV design on the same points. Per V (worst over sigma):\n\n| V [m/s] | LPV H-inf | baseline H-inf |\n|---|---|---|\n",
            b.file,
            b.design_point,
            b.gamma,
            b.points.len(),
            b.unstable,
            b.max_hinf_baseline,
            b.max_hinf_lpv
        ));
        let mut vs: Vec<f64> = b.points.iter().map(|q| q.0[0]).collect();
        vs.dedup();
        for v in vs {
            let sel = b.points.iter().filter(|q| q.0[0] == v);
            let (l, bl) = sel.fold((0.0f64, 0.0f64), |(a, c), q| (a.max(q.1), c.max(q.2)));
            s.push_str(&format!("| {v:.2} | {l:.4} | {bl:.4} |\n"));
        }
        s.push('\n');
    }
    if !r.output_blending.is_empty() {
        let ob = &r.output_blending;
        let mx = |f: fn(&BlendPoint) -> f64| ob.iter().map(f).fold(f64::NEG_INFINITY, f64::max);
        s.push_str(&format!(
            "## Output blending (docs/synthesis.md 3.4) against the joint design\n\nThe solo regions' own controllers (each with its own back-off) run in parallel inside each overlap, outputs mixed with a weight linear in V; no LPV guarantee. At {} dense points strictly inside the overlaps: max frozen closed-loop norm **{:.4}** (the joint design there: {:.4}), max closed-loop Re(lambda) {:.3} 1/s.\n\n| V [m/s] | sigma | lambda | joint H-inf | blended H-inf | blended max Re(lambda) |\n|---|---|---|---|---|---|\n",
            ob.len(),
            mx(|b| b.hinf_blended),
            mx(|b| b.hinf_joint),
            mx(|b| b.abscissa_blended)
        ));
        for b in ob {
            s.push_str(&format!(
                "| {:.2} | {:.4} | {:.3} | {:.4} | {:.4} | {:.3} |\n",
                b.rho[0], b.rho[1], b.lambda, b.hinf_joint, b.hinf_blended, b.abscissa_blended
            ));
        }
        s.push('\n');
    }
    s.push_str("## Closed-loop norm per analysis point\n\n");
    s.push_str(&format!(
        "Inside the flyable envelope the certificate is gamma; at the points outside it (in envelope: no) it is {} gamma (`scheduling.relax_outside_envelope`), and the maxima above are over the points inside. H-inf is the unweighted closed-loop norm.\n\n",
        r.config.scheduling.relax_outside_envelope
    ));
    s.push_str(&format!("Sampled: the loop sampled every {} s as the master runs it (one step of delay), its spectral radius r as a continuous abscissa ln(r)/h (positive: the co-simulated loop diverges).\n\n| V [m/s] | sigma | in envelope | controller | max Re(lambda) [1/s] | H-inf | peak [rad/s] | sampled ln(r)/h [1/s] |\n|---|---|---|---|---|---|---|---|\n", r.config.analysis.sample_time));
    for a in &r.analysis {
        s.push_str(&format!(
            "| {:.2} | {:.4} | {} | {} | {:.3} | {:.4} | {:.2} | {:.3} |\n",
            a.rho[0],
            a.rho[1],
            if a.in_envelope { "yes" } else { "no" },
            a.controller,
            a.abscissa,
            a.hinf,
            a.peak_freq,
            a.sampled_abscissa
        ));
    }
    s
}
