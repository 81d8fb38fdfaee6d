//! The baselines the joint design is compared with on its dense grid: a single-point controller
//! (issue 4 item 9) and output blending of the solo regions' controllers (docs/synthesis.md 3.4).

use super::checks::AnalysisPoint;
use super::config::Config;
use super::data_file::grid_point_controller;
use super::interpolation::interpolate_on;
use super::plant::PlantPoint;
use super::synthesis::RegionControllers;
use crate::analysis::{Controller, closed_loop, hinf_norm};
use crate::error::SynthError;
use hssv::lpv::data::ControllerData;
use nalgebra::DMatrix;
use serde::Serialize;

/// The single-point baseline of `analysis.baseline_controller` on the dense grid, when configured;
/// logged, and a file that cannot be analyzed is logged and skipped.
pub(super) fn single_point(
    cfg: &Config,
    analysis: &[AnalysisPoint],
    dense_plants: &[PlantPoint],
    log: &mut dyn FnMut(&str),
) -> Option<BaselineComparison> {
    let path = cfg.analysis.baseline_controller.as_ref()?;
    match baseline_comparison(path, analysis, dense_plants, cfg) {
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
    }
}

/// [`output_blending_baseline`], with its worst figures logged when there are overlap points.
pub(super) fn output_blending(
    cfg: &Config,
    regional: &[RegionControllers],
    analysis: &[AnalysisPoint],
    dense_plants: &[PlantPoint],
    log: &mut dyn FnMut(&str),
) -> Vec<BlendPoint> {
    let output_blending = output_blending_baseline(cfg, regional, analysis, dense_plants);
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
    output_blending
}

/// The single-point baseline on the LPV design's dense grid (issue 4 item 9).
#[derive(Debug, Clone, Serialize)]
pub struct BaselineComparison {
    /// The data file.
    pub file: String,
    /// Its design point and gamma.
    pub design_point: Vec<f64>,
    /// Its gamma.
    pub gamma: f64,
    /// Per dense point: (rho, LPV H-inf, baseline H-inf, baseline max Re(lambda)).
    pub points: Vec<(Vec<f64>, f64, f64, f64)>,
    /// Points where the baseline's frozen closed loop is unstable.
    pub unstable: usize,
    /// Largest baseline norm (infinite when any point is unstable).
    pub max_hinf_baseline: f64,
    /// Largest LPV norm on the same points.
    pub max_hinf_lpv: f64,
}

fn baseline_comparison(
    path: &str,
    analysis: &[AnalysisPoint],
    dense_plants: &[PlantPoint],
    cfg: &Config,
) -> Result<BaselineComparison, SynthError> {
    let text = std::fs::read_to_string(path).map_err(hssv::error::PathError::at(path.as_ref()))?;
    let data = ControllerData::from_json(&text)?;
    let [p] = data.points.as_slice() else {
        return Err(SynthError::Baseline(format!(
            "{} points, not a single-point design",
            data.points.len()
        )));
    };
    // A baseline that measures fewer inputs than the design (a rate-only file against a design
    // with incidence) acts on them as zero columns, as the FMU runtime does.
    let ny = dense_plants
        .first()
        .map_or(data.inputs.len(), |pp| pp.gp.ny);
    if data.inputs.len() > ny {
        return Err(SynthError::Baseline(format!(
            "the baseline measures {} inputs, the design's plant offers {ny}",
            data.inputs.len()
        )));
    }
    let k = grid_point_controller(p, ny)?;
    let mut points = Vec::new();
    for (pp, an) in dense_plants.iter().zip(analysis) {
        let h = hinf_norm(&closed_loop(&pp.gp, &k), cfg.analysis.hinf_tol);
        points.push((pp.rho.clone(), an.hinf, h.value, h.abscissa));
    }
    let unstable = points.iter().filter(|q| q.3.is_nan() || q.3 >= 0.0).count();
    Ok(BaselineComparison {
        file: path.into(),
        design_point: p.rho.clone(),
        gamma: data.gamma,
        unstable,
        max_hinf_baseline: points.iter().map(|q| q.2).fold(0.0, f64::max),
        max_hinf_lpv: points.iter().map(|q| q.1).fold(0.0, f64::max),
        points,
    })
}

/// One dense point of the output-blending baseline.
#[derive(Debug, Clone, Serialize)]
pub struct BlendPoint {
    /// (V, sigma).
    pub rho: Vec<f64>,
    /// Weight of the upper region's controller (linear across the overlap, 3.4).
    pub lambda: f64,
    /// The joint partition-of-unity design's frozen closed-loop norm at this point.
    pub hinf_joint: f64,
    /// The output-blended controller's frozen closed-loop norm.
    pub hinf_blended: f64,
    /// Its closed-loop spectral abscissa \[1/s\].
    pub abscissa_blended: f64,
}

/// `u = (1 - lambda) K1(y) + lambda K2(y)`: both controllers in parallel, outputs mixed.
fn output_blend(k1: &Controller, k2: &Controller, lambda: f64) -> Controller {
    let (n1, n2) = (k1.ak.nrows(), k2.ak.nrows());
    let mut ak = DMatrix::zeros(n1 + n2, n1 + n2);
    ak.view_mut((0, 0), (n1, n1)).copy_from(&k1.ak);
    ak.view_mut((n1, n1), (n2, n2)).copy_from(&k2.ak);
    let mut bk = DMatrix::zeros(n1 + n2, k1.bk.ncols());
    bk.rows_mut(0, n1).copy_from(&k1.bk);
    bk.rows_mut(n1, n2).copy_from(&k2.bk);
    let mut ck = DMatrix::zeros(k1.ck.nrows(), n1 + n2);
    ck.columns_mut(0, n1).copy_from(&(&k1.ck * (1.0 - lambda)));
    ck.columns_mut(n1, n2).copy_from(&(&k2.ck * lambda));
    Controller {
        ak,
        bk,
        ck,
        dk: &k1.dk * (1.0 - lambda) + &k2.dk * lambda,
    }
}

/// The output-blending baseline of docs/synthesis.md 3.4 (the MathWorks "1D Controller Blend"
/// scheme, no LPV guarantee): at every dense analysis point strictly inside an overlap of regions
/// r and r+1, each region's solo controller interpolated over its own grid, run in parallel,
/// outputs mixed with lambda linear across the overlap; frozen closed-loop norm against the joint
/// design's at the same point.
fn output_blending_baseline(
    cfg: &Config,
    regional: &[RegionControllers],
    analysis: &[AnalysisPoint],
    dense_plants: &[PlantPoint],
) -> Vec<BlendPoint> {
    let sb = &cfg.scheduling.sigma;
    let region_grid = |reg: &[f64; 2]| -> Vec<f64> {
        cfg.scheduling
            .v
            .iter()
            .copied()
            .filter(|v| *v >= reg[0] - 1e-9 && *v <= reg[1] + 1e-9)
            .collect()
    };
    let mut out = Vec::new();
    for pair in regional.windows(2) {
        let ((r1, reg1, k1s), (r2, reg2, k2s)) = (&pair[0], &pair[1]);
        if r2 != &(r1 + 1) {
            continue;
        }
        let (a, b) = (reg2[0], reg1[1]);
        let (g1, g2) = (region_grid(reg1), region_grid(reg2));
        for (pp, an) in dense_plants.iter().zip(analysis) {
            let v = pp.rho[0];
            if v <= a || v >= b {
                continue;
            }
            let lambda = (v - a) / (b - a);
            let k = output_blend(
                &interpolate_on([&g1, sb], k1s, &pp.rho),
                &interpolate_on([&g2, sb], k2s, &pp.rho),
                lambda,
            );
            let h = hinf_norm(&closed_loop(&pp.gp, &k), cfg.analysis.hinf_tol);
            out.push(BlendPoint {
                rho: pp.rho.clone(),
                lambda,
                hinf_joint: an.hinf,
                hinf_blended: h.value,
                abscissa_blended: h.abscissa,
            });
        }
    }
    out
}
