//! The syntheses of the design: the joint one of either controller structure
//! ([`LyapunovConfig::feedback`]: output feedback on the blended bases, or state feedback, one
//! joint design or one per grid point, on the plants with the command filter), and each region
//! alone as a diagnostic.

use super::blend::{blended_basis, xbasis};
use super::certificate::Certificate;
#[cfg(doc)]
use super::config::LyapunovConfig;
use super::config::{CommandFilter, Config, WeightsConfig};
use super::genplant::state_readout;
use super::plant::PlantPoint;
use super::report::{RunReport, run_report};
use crate::analysis::{Controller, GenPlant};
use crate::error::AlgorithmError;
use crate::error::SynthError;
use crate::lpvsf::{self, SfSynthesis, replica_controller};
use crate::lpvsyn::{Basis, GridPlant, Options, Synthesis, synthesize};

/// State-feedback designs, each with the grid point it holds at (`None`: one joint design that
/// holds everywhere).
pub(super) type StateDesigns = Vec<(Option<Vec<f64>>, SfSynthesis)>;

/// The joint synthesis of either structure ([`LyapunovConfig::feedback`]).
pub(super) enum Design {
    Output(Box<Synthesis>),
    /// The state-feedback synthesis on the plants with the command filter: one joint design
    /// (`x` = `"constant"` or `"affine"`), or one design per grid point (`"pointwise"`), each
    /// with the point it holds at.
    State(StateDesigns, CommandFilter),
}

/// The design that holds at `rho` among `syns`: the joint one, or the pointwise design at the
/// nearest grid point (distance relative to the extent of the grid in each parameter).
fn design_at<'a>(syns: &'a [(Option<Vec<f64>>, SfSynthesis)], rho: &[f64]) -> &'a SfSynthesis {
    let pts: Vec<&Vec<f64>> = syns.iter().filter_map(|s| s.0.as_ref()).collect();
    let extent: Vec<f64> = (0..rho.len())
        .map(|j| {
            let (lo, hi) = pts
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p[j]), b.max(p[j]))
                });
            if hi > lo { hi - lo } else { 1.0 }
        })
        .collect();
    let dist = |p: &Option<Vec<f64>>| {
        p.as_ref().map_or(0.0, |p| {
            (0..rho.len())
                .map(|j| ((p[j] - rho[j]) / extent[j]).powi(2))
                .sum::<f64>()
        })
    };
    &syns
        .iter()
        .min_by(|a, b| dist(&a.0).total_cmp(&dist(&b.0)))
        .expect("at least one design")
        .1
}

impl Design {
    pub(super) fn gamma(&self) -> f64 {
        match self {
            Design::Output(s) => s.gamma,
            Design::State(v, _) => v.iter().map(|s| s.1.gamma).fold(0.0, f64::max),
        }
    }
    pub(super) fn gamma_star(&self) -> f64 {
        match self {
            Design::Output(s) => s.gamma_star,
            Design::State(v, _) => v.iter().map(|s| s.1.gamma_star).fold(0.0, f64::max),
        }
    }
    pub(super) fn size(&self) -> crate::lmi::Size {
        match self {
            Design::Output(s) => s.size,
            Design::State(v, _) => v[0].1.size,
        }
    }
    /// Solve times of stage 1 and the back-off stage \[s\].
    pub(super) fn solve_times(&self) -> (f64, f64) {
        match self {
            Design::Output(s) => (
                s.stage1.solve_time,
                s.stage2().map_or(0.0, |r| r.solve_time),
            ),
            Design::State(v, _) => v.iter().fold((0.0, 0.0), |(a, b), (_, s)| {
                (
                    a + s.stage1.solve_time,
                    b + s.stage2.as_ref().map_or(0.0, |r| r.solve_time),
                )
            }),
        }
    }
    pub(super) fn run_report(&self, name: &str, npts: usize) -> RunReport {
        match self {
            Design::Output(s) => run_report(name, npts, s),
            Design::State(v, _) => RunReport {
                name: if v.len() > 1 {
                    format!(
                        "{name} (state feedback, docs/synthesis.md 1.6, one design per grid point)"
                    )
                } else {
                    format!("{name} (state feedback, docs/synthesis.md 1.6)")
                },
                grid_points: npts,
                gamma_star: self.gamma_star(),
                gamma: self.gamma(),
                stages: v
                    .iter()
                    .flat_map(|(_, s)| std::iter::once(s.stage1.clone()).chain(s.stage2.clone()))
                    .collect(),
                size: v[0].1.size,
                x_basis: v[0].1.options.xbasis.names.clone(),
                y_basis: Vec::new(),
            },
        }
    }
    /// The controller at a grid point with the (LMI-weighted) plant there.
    pub(super) fn controller(
        &self,
        rho: &[f64],
        gp: &GenPlant,
        w: &WeightsConfig,
    ) -> Result<crate::lpvsyn::LpvPoint, AlgorithmError> {
        match self {
            Design::Output(s) => s.controller(rho, gp),
            Design::State(v, cf) => {
                let gf = cf.apply(gp);
                let f = design_at(v, rho).gain(rho, &gf)?;
                let k = replica_controller(&gf, &f, &state_readout(&gf, w)?);
                Ok(crate::lpvsyn::LpvPoint {
                    k0: lpvsf::filtered_output(&k, gp.nu),
                    ak_rate: Vec::new(),
                })
            }
        }
    }
    /// The exogenous inputs the certificate covers, when not all of them.
    pub(super) fn certified_inputs(&self) -> Option<&[usize]> {
        match self {
            Design::Output(_) => None,
            Design::State(v, _) => Some(&v[0].1.inputs),
        }
    }
    pub(super) fn check_at(&self, grid: &GridPlant) -> Result<crate::lmi::Check, AlgorithmError> {
        match self {
            Design::Output(s) => s.check_at(grid),
            Design::State(v, cf) if v.len() == 1 => v[0].1.check_at(&cf.apply_grid(grid)),
            // Pointwise: each point checked with the design of the nearest grid point.
            Design::State(v, cf) => {
                let mut worst: Option<crate::lmi::Check> = None;
                for (rho, p) in grid.points.iter().zip(&grid.plants) {
                    let c = design_at(v, rho).check_at(&GridPlant {
                        points: vec![rho.clone()],
                        plants: vec![cf.apply(p)],
                    })?;
                    if worst
                        .as_ref()
                        .is_none_or(|w| c.worst_normalized > w.worst_normalized)
                    {
                        worst = Some(crate::lmi::Check {
                            worst_label: format!("{} at {rho:?}", c.worst_label),
                            ..c
                        });
                    }
                }
                worst.ok_or(AlgorithmError::NoPoints)
            }
        }
    }
}

fn opts(cfg: &Config, ybasis: Basis, xbasis: Basis, backoff: Option<f64>) -> Options {
    let mut o = Options::new(xbasis, ybasis, &cfg.scheduling.rate_bounds);
    o.backoff = backoff;
    o.verbose = std::env::var_os("HSSV_SYNTH_VERBOSE").is_some();
    o.feasibility_backoff = cfg.lyapunov.backoff_objective == "feasibility";
    o
}

/// The joint partition-of-unity synthesis on `grid` (the plants the LMIs see at every grid
/// point), of the structure `lyapunov.feedback` asks for.
pub(super) fn joint(
    cfg: &Config,
    grid: &GridPlant,
    log: &mut dyn FnMut(&str),
) -> Result<Design, SynthError> {
    let regions = &cfg.regions.v;
    let yb = blended_basis(cfg, regions)?;
    let pointwise = cfg.lyapunov.x == "pointwise";
    if pointwise && cfg.lyapunov.feedback != "state" {
        return Err(SynthError::config(
            "lyapunov.x",
            "lyapunov.x = \"pointwise\" needs lyapunov.feedback = \"state\"",
        ));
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
    Ok(match cfg.lyapunov.feedback.as_str() {
        "output" => Design::Output(Box::new(synthesize(
            grid,
            &opts(cfg, yb, xb, Some(cfg.lyapunov.backoff)),
        )?)),
        "state" => {
            let mut o = lpvsf::Options::new(xb, &cfg.scheduling.rate_bounds);
            o.backoff = Some(cfg.lyapunov.backoff);
            o.verbose = std::env::var_os("HSSV_SYNTH_VERBOSE").is_some();
            let cf = cfg.weights.command_filter.clone().ok_or(SynthError::config(
                "weights.command_filter",
                "lyapunov.feedback = \"state\" needs weights.command_filter (the FMU's controller is strictly proper)",
            ))?;
            let filtered = cf.apply_grid(grid);
            let syns = if pointwise {
                pointwise_designs(&filtered, &o, log)?
            } else {
                vec![(None, lpvsf::synthesize(&filtered, &o)?)]
            };
            Design::State(syns, cf)
        }
        other => {
            return Err(SynthError::config(
                "lyapunov.feedback",
                format!("lyapunov.feedback must be \"output\" or \"state\", not {other:?}"),
            ));
        }
    })
}

/// One LTI state-feedback design per grid point of `filtered`, in the same (physical) controller
/// coordinates: the gains interpolate, but no Lyapunov function covers rho moving. Each with the
/// point it holds at, in grid order; logged per point, the first failure in grid order returned.
fn pointwise_designs(
    filtered: &GridPlant,
    o: &lpvsf::Options,
    log: &mut dyn FnMut(&str),
) -> Result<StateDesigns, AlgorithmError> {
    // The points are independent: solved on all cores from one queue (the point
    // times differ by 3x), each solve on one thread, results kept in grid order.
    let workers = std::thread::available_parallelism().map_or(1, |n| n.get());
    let n = filtered.points.len();
    let mut o = o.clone();
    o.threads = 1;
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut results: Vec<(usize, Result<SfSynthesis, AlgorithmError>)> = std::thread::scope(|sc| {
        let handles: Vec<_> = (0..workers.min(n))
            .map(|_| {
                let (f, o, next) = (filtered, &o, &next);
                sc.spawn(move || {
                    let mut done = Vec::new();
                    loop {
                        let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        if i >= n {
                            break done;
                        }
                        let one = GridPlant {
                            points: vec![f.points[i].clone()],
                            plants: vec![f.plants[i].clone()],
                        };
                        done.push((
                            i,
                            lpvsf::synthesize(&one, o).map_err(|e| AlgorithmError::Pointwise {
                                rho: f.points[i].clone(),
                                source: Box::new(e),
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
    Ok(syns)
}

/// A solo region's own controllers at its grid points, for the output-blending baseline (3.4):
/// (region index, its V interval, the controllers in grid order).
pub(super) type RegionControllers = (usize, [f64; 2], Vec<Controller>);

/// Per-region solo diagnostics (`analysis.solo_regions`, output feedback only), after the joint
/// design (which is the product): each region alone on its grid points with the regional bases
/// and its own back-off. A region that fails its a-posteriori check or its reconstruction is
/// logged, not fatal.
pub(super) fn solo_regions(
    cfg: &Config,
    syn: &Design,
    plants: &[PlantPoint],
    cert: &Certificate,
    log: &mut dyn FnMut(&str),
) -> Result<(Vec<RunReport>, Vec<RegionControllers>), SynthError> {
    let mut solo = Vec::new();
    let mut regional: Vec<RegionControllers> = Vec::new();
    for (r, reg) in cfg
        .regions
        .v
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
            plants: sel.iter().map(|p| cert.lmi_plant(p)).collect(),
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
        let ks_r: Result<Vec<Controller>, AlgorithmError> = sel
            .iter()
            .map(|p| s.controller(&p.rho, &cert.lmi_plant(p)).map(|k| k.k0))
            .collect();
        match ks_r {
            Ok(k) => regional.push((r, *reg, k)),
            Err(e) => log(&format!("region {r}: reconstruction failed ({e})")),
        }
    }
    Ok((solo, regional))
}
