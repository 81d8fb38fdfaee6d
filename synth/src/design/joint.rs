//! The joint synthesis of either controller structure ([`LyapunovConfig::feedback`]): output
//! feedback on the blended bases, or state feedback (one joint design or one per grid point) on the
//! plants with the command filter.

#[cfg(doc)]
use super::config::LyapunovConfig;
use super::config::{CommandFilter, Config, WeightsConfig};
use super::genplant::state_readout;
use super::report::{RunReport, run_report};
use crate::analysis::GenPlant;
use crate::lpvsf::{self, SfSynthesis, replica_controller};
use crate::lpvsyn::{Basis, GridPlant, Options, Synthesis};

/// The joint synthesis of either structure ([`LyapunovConfig::feedback`]).
pub(super) enum Design {
    Output(Box<Synthesis>),
    /// The state-feedback synthesis on the plants with the command filter: one joint design
    /// (`x` = `"constant"` or `"affine"`), or one design per grid point (`"pointwise"`), each
    /// with the point it holds at.
    State(Vec<(Option<Vec<f64>>, SfSynthesis)>, CommandFilter),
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
    ) -> Result<crate::lpvsyn::LpvPoint, String> {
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
    pub(super) fn check_at(&self, grid: &GridPlant) -> Result<crate::lmi::Check, String> {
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
                worst.ok_or_else(|| "no points to check".to_string())
            }
        }
    }
}
pub(super) fn opts(cfg: &Config, ybasis: Basis, xbasis: Basis, backoff: Option<f64>) -> Options {
    let mut o = Options::new(xbasis, ybasis, &cfg.scheduling.rate_bounds);
    o.backoff = backoff;
    o.verbose = std::env::var_os("HSSV_SYNTH_VERBOSE").is_some();
    o.feasibility_backoff = cfg.lyapunov.backoff_objective == "feasibility";
    o
}
