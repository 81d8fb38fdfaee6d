//! Flight campaigns (docs/interfaces.md 8): many closed-loop flights over a grid of (V, sigma),
//! Monte Carlo samples of plant parameters and a list of maneuvers, flown with the one flight and
//! metrics code of `hssv fly` ([`crate::closed_loop::fly_loaded`],
//! [`crate::closed_loop::metrics_with_limit`]), in parallel, into one table.
//!
//! A campaign file (TOML; the shipped ones are in `examples/campaigns/`):
//!
//! ```toml
//! name = "envelope"                  # default: the file stem; outputs go to out/<name>/
//! description = "steps over the envelope"
//! seed = 1                           # Monte Carlo seed
//! points = [[75.0, 0.03]]            # explicit (V, sigma) points after the grid's
//! [flight]
//! step = 0.001                       # s, communication step
//! lead = 0.1                         # s at trim before a step
//! tail = 0.4                         # s after the hold (reference back at 0)
//! [plant]                            # start values of every flight's plant (fixed overrides)
//! memory_effect = true
//! [grid]                             # a tensor grid, V-major: lists or {from, to, step}
//! V = { from = 60.0, to = 100.0, step = 5.0 }
//! sigma = [0.020, 0.025, 0.030, 0.035]
//! flyable_only = true                # only the points of the nominal plant's flyable envelope
//! points = [[75.0, 0.03]]            # (top level) explicit (V, sigma) points after the grid
//! [[steps]]                          # step tests: one flight per axis and size
//! axis = "q"
//! size = [0.1, -0.1]                 # rad/s
//! hold = 0.5                         # s
//! [[scenarios]]                      # any scenario file, flown at every point
//! file = "../scenarios/reference.toml"
//! [monte_carlo]                      # plants: samples of plant parameters
//! samples = 200
//! design = "latin-hypercube"         # "independent", "latin-hypercube" or "sobol"
//! parameters.mass_scale = { distribution = "uniform", low = 0.8, high = 1.2 }
//! parameters.C_x0 = { distribution = "normal", mean = 0.82, sd = 0.05, low = 0.7, high = 0.94 }
//! [bounds]                           # the specification (issue 10), relative to the step size
//! rise_time = { p = 0.20, q = 0.15, r = 0.15 }
//! overshoot = 0.10
//! ```
//!
//! Flight `k` is maneuver `k % M` of plant `(k / M) % S` at point `k / (M S)` (M maneuvers, S
//! plants, 1 nominal plant without Monte Carlo). Every flight starts from the zero-incidence
//! trim at its point computed with its own plant parameters ([`crate::vehicle::sixdof::trim()`]):
//! plant `V0`, `sigma`, `thrust` and deflections, controller `V` and `sigma` as start values, as
//! `examples/scenarios/steps_60.toml` does by hand. A flight that cannot start, is discarded or
//! fails is a row with its status and reason. The table is sorted by flight, formatted without
//! any dependence on timing, so it is the same bytes for any number of jobs and for merged
//! shards.

pub mod cli;
mod error;
pub mod plots;
pub mod sampling;

pub use error::{AxisError, CampaignError, SamplingError};

use crate::closed_loop::{self, FlightError, FlightMetrics, StepMetrics};
use crate::cosim::{CosimError, Fmu, LogLevel};
use crate::error::PathError;
use crate::scenario::{Inputs, Run, Scenario, StepOrder};
use crate::vehicle::sixdof::{Envelope, PlantParams, TRIM_AUTHORITY_FRACTION, trim};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

/// A campaign file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CampaignFile {
    /// The campaign's name (outputs under `out/<name>/`); default: the file stem.
    pub name: Option<String>,
    /// What the campaign measures.
    #[serde(default)]
    pub description: String,
    /// Seed of the Monte Carlo designs.
    #[serde(default)]
    pub seed: u64,
    /// Timing of every flight.
    #[serde(default)]
    pub flight: FlightSettings,
    /// Start values given to every flight's plant.
    #[serde(default)]
    pub plant: BTreeMap<String, toml::Value>,
    /// Start values given to every flight's controller.
    #[serde(default)]
    pub controller: BTreeMap<String, toml::Value>,
    /// A tensor grid over (V, sigma).
    pub grid: Option<Grid>,
    /// Explicit (V, sigma) points, after the grid's.
    #[serde(default)]
    pub points: Vec<[f64; 2]>,
    /// Step tests.
    #[serde(default)]
    pub steps: Vec<StepSpec>,
    /// Scenario files flown at every point.
    #[serde(default)]
    pub scenarios: Vec<ScenarioRef>,
    /// Monte Carlo plants.
    pub monte_carlo: Option<MonteCarlo>,
    /// Bounds each flight is checked against.
    #[serde(default)]
    pub bounds: Bounds,
    /// What to write beside the table.
    #[serde(default)]
    pub outputs: OutputSettings,
}

/// `[flight]`: timing of the step tests (scenarios keep their own).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FlightSettings {
    /// Communication step (s).
    #[serde(default = "default_step")]
    pub step: f64,
    /// Time at trim before the step (s).
    #[serde(default = "default_lead")]
    pub lead: f64,
    /// Time after the hold, reference back at zero (s).
    #[serde(default = "default_tail")]
    pub tail: f64,
    /// Stepping order.
    #[serde(default)]
    pub order: StepOrder,
}

fn default_step() -> f64 {
    1e-3
}
fn default_lead() -> f64 {
    0.1
}
fn default_tail() -> f64 {
    0.4
}
fn default_hold() -> f64 {
    0.5
}
fn default_true() -> bool {
    true
}

impl Default for FlightSettings {
    fn default() -> Self {
        FlightSettings {
            step: default_step(),
            lead: default_lead(),
            tail: default_tail(),
            order: StepOrder::default(),
        }
    }
}

/// `[grid]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Grid {
    /// Speeds (m/s).
    #[serde(rename = "V")]
    pub speed: Axis,
    /// Cavitation numbers (-).
    pub sigma: Axis,
    /// Keep only the grid points inside the flyable envelope of the nominal plant
    /// ([`crate::vehicle::sixdof::Envelope`]: trim deflections at most
    /// [`crate::vehicle::sixdof::TRIM_AUTHORITY_FRACTION`] of delta_max), where the tracking
    /// specification applies. Default `false`: the whole tensor grid.
    #[serde(default)]
    pub flyable_only: bool,
}

/// One grid axis: a list of values or an evenly spaced range with both ends included.
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged)]
pub enum Axis {
    /// Explicit values.
    List(Vec<f64>),
    /// `from`, `from + step`, ... up to `to` (included within 1e-9 of a step).
    Range {
        /// First value.
        from: f64,
        /// Last value.
        to: f64,
        /// Spacing (> 0).
        step: f64,
    },
}

impl Axis {
    /// The values of the axis. Range values are `from + k step` rounded to 12 significant
    /// digits, so that 0.02 + 3 * 0.0025 reads 0.0275 in the table.
    pub fn values(&self) -> Result<Vec<f64>, AxisError> {
        match self {
            Axis::List(v) => {
                if v.is_empty() || v.iter().any(|x| !x.is_finite()) {
                    return Err(AxisError::List);
                }
                Ok(v.clone())
            }
            Axis::Range { from, to, step } => {
                if !(from.is_finite() && to.is_finite() && step.is_finite() && *step > 0.0)
                    || to < from
                {
                    return Err(AxisError::Range {
                        from: *from,
                        to: *to,
                        step: *step,
                    });
                }
                let n = ((to - from) / step + 1e-9).floor() as usize;
                if n > 100_000 {
                    return Err(AxisError::TooMany);
                }
                Ok((0..=n).map(|k| round12(from + k as f64 * step)).collect())
            }
        }
    }
}

fn round12(x: f64) -> f64 {
    if x == 0.0 {
        return 0.0;
    }
    format!("{x:.11e}").parse().unwrap_or(x)
}

/// `[[steps]]`: a step test on one axis, one flight per size.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StepSpec {
    /// `p`, `q` or `r`.
    pub axis: String,
    /// Step sizes (rad/s), each flown separately.
    pub size: Vec<f64>,
    /// How long the step is held (s).
    #[serde(default = "default_hold")]
    pub hold: f64,
}

/// `[[scenarios]]`: a scenario file flown at every point.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioRef {
    /// The scenario file, relative to the campaign file.
    pub file: PathBuf,
    /// The maneuver's name in the table (default: the file stem).
    pub name: Option<String>,
}

/// `[monte_carlo]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarlo {
    /// Number of plants.
    pub samples: usize,
    /// The design of the samples in the unit cube.
    #[serde(default)]
    pub design: Design,
    /// The distribution of each parameter (plant parameter names).
    pub parameters: BTreeMap<String, Distribution>,
}

/// How the Monte Carlo samples fill the unit cube (then mapped to the distributions).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    /// Independent uniform draws, one random stream per sample.
    #[default]
    Independent,
    /// A Latin hypercube ([`sampling::latin_hypercube`]).
    LatinHypercube,
    /// The Sobol sequence from its second point on (the first is the cube's corner)
    /// ([`sampling::sobol`]).
    Sobol,
}

/// A parameter's distribution.
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "distribution", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Distribution {
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound.
        high: f64,
    },
    /// Normal, truncated to `[low, high]` when given (by the inverse distribution function, so a
    /// unit-cube design keeps its structure).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation (> 0).
        sd: f64,
        /// Lower truncation bound.
        low: Option<f64>,
        /// Upper truncation bound.
        high: Option<f64>,
    },
}

impl Distribution {
    /// Maps `u` in [0, 1) to the distribution.
    pub fn map(&self, u: f64) -> f64 {
        match *self {
            Distribution::Uniform { low, high } => low + (high - low) * u,
            Distribution::Normal {
                mean,
                sd,
                low,
                high,
            } => {
                let a = low.map_or(0.0, |l| sampling::normal_cdf((l - mean) / sd));
                let b = high.map_or(1.0, |h| sampling::normal_cdf((h - mean) / sd));
                let p = (a + (b - a) * u).clamp(1e-12, 1.0 - 1e-12);
                let x = mean + sd * sampling::normal_quantile(p);
                x.clamp(
                    low.unwrap_or(f64::NEG_INFINITY),
                    high.unwrap_or(f64::INFINITY),
                )
            }
        }
    }

    fn check(&self, name: &str) -> Result<(), CampaignError> {
        let ok = match *self {
            Distribution::Uniform { low, high } => {
                low.is_finite() && high.is_finite() && low <= high
            }
            Distribution::Normal {
                mean,
                sd,
                low,
                high,
            } => {
                mean.is_finite()
                    && sd.is_finite()
                    && sd > 0.0
                    && low.is_none_or(f64::is_finite)
                    && high.is_none_or(f64::is_finite)
                    && low.zip(high).is_none_or(|(l, h)| l < h)
            }
        };
        if ok {
            Ok(())
        } else {
            Err(CampaignError::invalid(
                format!("monte_carlo.parameters.{name}"),
                format!("monte_carlo.parameters.{name}: {self:?} is not a valid distribution"),
            ))
        }
    }
}

/// A rise-time bound: one for all axes or one per axis.
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(untagged)]
pub enum AxisBound {
    /// The same bound on every axis (s).
    All(f64),
    /// Per axis (s).
    PerAxis {
        /// Roll.
        p: f64,
        /// Pitch.
        q: f64,
        /// Yaw.
        r: f64,
    },
}

impl AxisBound {
    fn get(&self, axis: usize) -> f64 {
        match *self {
            AxisBound::All(b) => b,
            AxisBound::PerAxis { p, q, r } => [p, q, r][axis],
        }
    }
}

/// `[bounds]`: the specification each flight is checked against (absent: not checked). All
/// relative to the step size except the times.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bounds {
    /// 10-90 % rise time (s).
    pub rise_time: Option<AxisBound>,
    /// Overshoot (-).
    pub overshoot: Option<f64>,
    /// |error| at the end of the hold (-).
    pub end_error: Option<f64>,
    /// Peak rate on the other axes (-).
    pub cross_peak: Option<f64>,
    /// Rate on the other axes at the end of the hold (-).
    pub cross_end: Option<f64>,
    /// Longest contiguous time of a channel at its deflection limit (s).
    pub longest_at_limit: Option<f64>,
    /// Whether a flight must be judged stable ([`FlightMetrics::stable`]).
    #[serde(default)]
    pub stable: bool,
}

impl Bounds {
    /// The distinct bounds of a metric column (several for per-axis rise-time bounds), for plots.
    pub fn lines(&self, metric: &str) -> Vec<f64> {
        match (metric, self.rise_time) {
            ("rise_time", Some(AxisBound::PerAxis { p, q, r })) => {
                let mut v = vec![p, q, r];
                v.sort_by(f64::total_cmp);
                v.dedup();
                v
            }
            _ => self.of(metric).into_iter().collect(),
        }
    }

    /// The bound of a metric as text (per axis when the axes differ).
    pub fn text(&self, metric: &str) -> Option<String> {
        match (metric, self.rise_time) {
            ("rise_time", Some(AxisBound::PerAxis { p, q, r })) => {
                Some(format!("p {p}, q {q}, r {r}"))
            }
            _ => self.of(metric).map(|b| b.to_string()),
        }
    }

    /// The bound of a metric column as one number (the largest of per-axis bounds).
    pub fn of(&self, metric: &str) -> Option<f64> {
        match metric {
            "rise_time" => self.rise_time.map(|b| match b {
                AxisBound::All(x) => x,
                AxisBound::PerAxis { p, q, r } => p.max(q).max(r),
            }),
            "overshoot" => self.overshoot,
            "end_error" => self.end_error,
            "cross_peak" => self.cross_peak,
            "cross_end" => self.cross_end,
            "longest_at_limit" => self.longest_at_limit,
            _ => None,
        }
    }
}

/// `[outputs]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSettings {
    /// Heat maps and histograms.
    #[serde(default = "default_true")]
    pub plots: bool,
    /// Re-fly the worst flight of each metric and plot its time history.
    #[serde(default = "default_true")]
    pub worst: bool,
}

impl Default for OutputSettings {
    fn default() -> Self {
        OutputSettings {
            plots: true,
            worst: true,
        }
    }
}

/// The metrics of the table that have bounds and plots: (column, unit, description).
pub const METRICS: [(&str, &str, &str); 6] = [
    (
        "rise_time",
        "s",
        "10-90 % rise time of the commanded rate (worst over the flight's steps; empty: 90 % never reached)",
    ),
    (
        "overshoot",
        "1",
        "overshoot beyond the step, relative to the step size",
    ),
    (
        "end_error",
        "1",
        "|error| at the last sample of the hold, relative to the step size",
    ),
    (
        "cross_peak",
        "1",
        "peak |rate| on the other two axes during the hold, relative to the step size",
    ),
    (
        "cross_end",
        "1",
        "|rate| on the other two axes at the last sample of the hold, relative to the step size",
    ),
    (
        "longest_at_limit",
        "s",
        "longest contiguous time an applied deflection sat at delta_max",
    ),
];

/// A maneuver of the campaign.
#[derive(Debug, Clone)]
pub enum Maneuver {
    /// A step on one axis from trim.
    Step {
        /// 0 = p, 1 = q, 2 = r.
        axis: usize,
        /// Step size (rad/s).
        size: f64,
        /// Hold (s).
        hold: f64,
    },
    /// A scenario flown from the point's trim.
    Scenario {
        /// Its name in the table.
        name: String,
        /// The scenario.
        scenario: Box<Scenario>,
    },
}

impl Maneuver {
    /// The maneuver's name in the table, e.g. `q+0.1`.
    pub fn name(&self) -> String {
        match self {
            Maneuver::Step { axis, size, .. } => format!("{}{:+}", AXES[*axis], size),
            Maneuver::Scenario { name, .. } => name.clone(),
        }
    }
}

const AXES: [&str; 3] = ["p", "q", "r"];

/// An expanded campaign: its points, plants and maneuvers.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Name (outputs under `out/<name>/`).
    pub name: String,
    /// Description.
    pub description: String,
    /// The file as parsed.
    pub file: CampaignFile,
    /// SHA-256 of the campaign file's bytes (hex): shards of different files do not merge.
    pub digest: String,
    /// The (V, sigma) points.
    pub points: Vec<(f64, f64)>,
    /// Monte Carlo parameter names (columns of the table), sorted.
    pub parameters: Vec<String>,
    /// Plants: `None` for the nominal plant, or the sample's parameter values (in the order of
    /// `parameters`).
    pub plants: Vec<Option<Vec<f64>>>,
    /// The maneuvers.
    pub maneuvers: Vec<Maneuver>,
}

/// What one flight is: indices into the campaign's lists.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FlightId {
    /// The flight's number (row of the table).
    pub index: usize,
    /// Point number.
    pub point: usize,
    /// Plant number.
    pub plant: usize,
    /// Maneuver number.
    pub maneuver: usize,
}

/// A flight ready to fly: its scenario and what its metrics need.
#[derive(Debug, Clone)]
pub struct Prepared {
    /// The scenario built in memory.
    pub scenario: Scenario,
    /// The plant's position limit (rad).
    pub delta_max: f64,
    /// Largest |trim deflection| / delta_max at the point (-).
    pub trim_authority: f64,
    /// For a pitch step: the largest deflection / delta_max a steady pitch at the step's rate
    /// needs at the best incidence short of planing ([`crate::vehicle::sixdof::pull_up`]) (-);
    /// `None` for other maneuvers or when no steady solution exists.
    pub pull_up_authority: Option<f64>,
    /// For a pitch step: the same held with the transom planing on the cavity wall
    /// ([`crate::vehicle::sixdof::PullUp::on_the_wall`]) (-); `None` for other maneuvers or when
    /// no steady solution was found there.
    pub wall_ride_authority: Option<f64>,
}

/// Plant parameters (FMU names) a campaign may set, with the [`PlantParams`] field each
/// changes, so that the trim is computed for the plant that flies.
fn set_param(p: &mut PlantParams, name: &str, value: &toml::Value) -> Result<(), CampaignError> {
    let x = match value {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        toml::Value::Boolean(b) if name == "memory_effect" => {
            p.memory_effect = *b;
            return Ok(());
        }
        other => {
            return Err(CampaignError::NotANumber {
                name: name.to_string(),
                value: other.to_string(),
            });
        }
    };
    let field = match name {
        "rho" => &mut p.rho,
        "g" => &mut p.g,
        "L" => &mut p.length,
        "R" => &mut p.radius,
        "R_n" => &mut p.cavitator_radius,
        "span" => &mut p.fin_span,
        "chord" => &mut p.fin_chord,
        "density_ratio" => &mut p.density_ratio,
        "calibration_sigma" => &mut p.calibration_sigma,
        "mass_scale" => &mut p.mass_scale,
        "inertia_scale" => &mut p.inertia_scale,
        "C_x0" => &mut p.c_x0,
        "fin_effectiveness" => &mut p.fin_effectiveness,
        "planing_coefficient" => &mut p.planing_coefficient,
        "tau_act" => &mut p.tau_act,
        "delta_max" => &mut p.delta_max,
        // Not in the trim: passed to the FMU only.
        "internal_step" => return Ok(()),
        _ => {
            return Err(CampaignError::UnknownParameter(name.to_string()));
        }
    };
    *field = x;
    Ok(())
}

/// The plant variables a campaign sets from each point's trim: every input, `V0` and
/// `start_trimmed` (only ever searched, so their order does not matter).
const RESERVED_PLANT: [&str; 10] = {
    let i = crate::vehicle::sixdof::plant::INPUT_NAMES;
    [
        "V0",
        i[0],
        i[1],
        i[2],
        i[3],
        i[4],
        i[5],
        i[6],
        i[7],
        "start_trimmed",
    ]
};

/// Reads and expands a campaign file.
pub fn load(path: &Path) -> Result<Campaign, CampaignError> {
    load_seeded(path, None)
}

/// [`load`] with the Monte Carlo seed replaced by `seed` when given (`hssv campaign --seed`).
pub fn load_seeded(path: &Path, seed: Option<u64>) -> Result<Campaign, CampaignError> {
    let bytes = std::fs::read(path).map_err(PathError::at(path))?;
    let text = String::from_utf8(bytes).map_err(|source| CampaignError::NotUtf8 {
        path: path.to_path_buf(),
        source,
    })?;
    let stem = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "campaign".into());
    parse_seeded(&text, path.parent().unwrap_or(Path::new(".")), &stem, seed).map_err(|e| {
        CampaignError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        }
    })
}

/// Parses and expands a campaign from its text; `dir` resolves scenario files, `default_name`
/// names it when the file does not.
pub fn parse(text: &str, dir: &Path, default_name: &str) -> Result<Campaign, CampaignError> {
    parse_seeded(text, dir, default_name, None)
}

/// [`parse`] with the Monte Carlo seed replaced by `seed` when given; the digest then covers the
/// replacement too.
pub fn parse_seeded(
    text: &str,
    dir: &Path,
    default_name: &str,
    seed: Option<u64>,
) -> Result<Campaign, CampaignError> {
    let mut file: CampaignFile = toml::from_str(text)?;
    let digest = match seed {
        None => crate::lpv::data::sha256_hex(text.as_bytes()),
        Some(s) => {
            file.seed = s;
            crate::lpv::data::sha256_hex(format!("{text}\n# hssv campaign --seed {s}\n").as_bytes())
        }
    };
    let name = file
        .name
        .clone()
        .unwrap_or_else(|| default_name.to_string());
    if name.is_empty() || name.contains(['/', '\\']) || name.starts_with('.') {
        return Err(CampaignError::invalid(
            "name",
            format!("name '{name}' must be a plain folder name"),
        ));
    }
    let f = &file.flight;
    if !(f.step > 0.0 && f.lead >= 0.0 && f.tail >= 0.0 && f.step.is_finite()) {
        return Err(CampaignError::invalid(
            "flight",
            "flight: need step > 0, lead >= 0, tail >= 0",
        ));
    }
    for k in file.plant.keys() {
        if RESERVED_PLANT.contains(&k.as_str()) {
            return Err(CampaignError::invalid(
                format!("plant.{k}"),
                format!("plant.{k}: set by the campaign from the point's trim, not in [plant]"),
            ));
        }
        set_param(&mut PlantParams::default(), k, &file.plant[k])?;
    }
    let mut points = Vec::new();
    if let Some(g) = &file.grid {
        let axis = |field| move |source| CampaignError::Axis { field, source };
        let vs = g.speed.values().map_err(axis("grid.V"))?;
        let ss = g.sigma.values().map_err(axis("grid.sigma"))?;
        let envelope = if g.flyable_only {
            let (lo, hi) = ss
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
                    (a.min(s), b.max(s))
                });
            Some(
                Envelope::compute(
                    &PlantParams::default(),
                    &vs,
                    lo,
                    hi,
                    TRIM_AUTHORITY_FRACTION,
                )
                .map_err(CampaignError::Envelope)?,
            )
        } else {
            None
        };
        for &v in &vs {
            for &s in &ss {
                if envelope.as_ref().is_none_or(|e| e.contains(v, s)) {
                    points.push((v, s));
                }
            }
        }
    }
    points.extend(file.points.iter().map(|p| (p[0], p[1])));
    if points.is_empty() {
        return Err(CampaignError::invalid(
            "points",
            "no points: give [grid] or points",
        ));
    }
    let mut maneuvers = Vec::new();
    for s in &file.steps {
        let axis = AXES.iter().position(|a| *a == s.axis).ok_or_else(|| {
            CampaignError::invalid(
                "steps.axis",
                format!("steps: axis '{}' is not p, q or r", s.axis),
            )
        })?;
        if !(s.hold > 0.0 && s.hold.is_finite()) {
            return Err(CampaignError::invalid(
                "steps.hold",
                format!("steps on {}: hold must be > 0", s.axis),
            ));
        }
        for &size in &s.size {
            if size == 0.0 || !size.is_finite() {
                return Err(CampaignError::invalid(
                    "steps.size",
                    format!("steps on {}: size {size} must be non-zero", s.axis),
                ));
            }
            maneuvers.push(Maneuver::Step {
                axis,
                size,
                hold: s.hold,
            });
        }
    }
    for r in &file.scenarios {
        let path = if r.file.is_relative() {
            dir.join(&r.file)
        } else {
            r.file.clone()
        };
        let scenario = Scenario::load(&path)?;
        let name = r.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
        maneuvers.push(Maneuver::Scenario {
            name,
            scenario: Box::new(scenario),
        });
    }
    if maneuvers.is_empty() {
        return Err(CampaignError::invalid(
            "maneuvers",
            "no maneuvers: give [[steps]] or [[scenarios]]",
        ));
    }
    let (parameters, plants) = match &file.monte_carlo {
        None => (Vec::new(), vec![None]),
        Some(mc) => {
            if mc.samples == 0 || mc.parameters.is_empty() {
                return Err(CampaignError::invalid(
                    "monte_carlo",
                    "monte_carlo: need samples >= 1 and at least one parameter",
                ));
            }
            let names: Vec<String> = mc.parameters.keys().cloned().collect();
            for (n, d) in &mc.parameters {
                if RESERVED_PLANT.contains(&n.as_str()) || n == "memory_effect" {
                    return Err(CampaignError::invalid(
                        format!("monte_carlo.parameters.{n}"),
                        format!("monte_carlo.parameters.{n}: not a sampled parameter"),
                    ));
                }
                set_param(&mut PlantParams::default(), n, &toml::Value::Float(1.0))?;
                d.check(n)?;
            }
            let dim = names.len();
            let unit = match mc.design {
                Design::Independent => sampling::independent(mc.samples, dim, file.seed),
                Design::LatinHypercube => sampling::latin_hypercube(mc.samples, dim, file.seed),
                Design::Sobol => {
                    let mut s = sampling::sobol(mc.samples + 1, dim)?;
                    s.remove(0);
                    s
                }
            };
            let plants = unit
                .iter()
                .map(|u| {
                    Some(
                        names
                            .iter()
                            .zip(u)
                            .map(|(n, &u)| round12(mc.parameters[n].map(u)))
                            .collect(),
                    )
                })
                .collect();
            (names, plants)
        }
    };
    Ok(Campaign {
        name,
        description: file.description.clone(),
        file,
        digest,
        points,
        parameters,
        plants,
        maneuvers,
    })
}

/// The one number format of the table: the shortest text that reads back as the same f64
/// (Rust's `Display`, or its scientific form below 1e-4 and from 1e15 on), no negative zero,
/// empty for a missing or non-finite value. It depends on the value only, never on timing.
pub fn fmt_f(x: f64) -> String {
    let x = x + 0.0;
    if !x.is_finite() {
        String::new()
    } else if x == 0.0 || (1e-4..1e15).contains(&x.abs()) {
        format!("{x}")
    } else {
        format!("{x:e}")
    }
}

impl Campaign {
    /// Number of flights.
    pub fn len(&self) -> usize {
        self.points.len() * self.plants.len() * self.maneuvers.len()
    }

    /// Whether the campaign has no flight (never, once parsed).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Which point, plant and maneuver flight `index` is.
    pub fn flight(&self, index: usize) -> FlightId {
        let m = self.maneuvers.len();
        let s = self.plants.len();
        FlightId {
            index,
            maneuver: index % m,
            plant: (index / m) % s,
            point: index / (m * s),
        }
    }

    /// The flights of shard `i` of `n` (1-based): those with `index % n == i - 1`.
    pub fn shard(&self, shard: Option<(usize, usize)>) -> Vec<usize> {
        match shard {
            None => (0..self.len()).collect(),
            Some((i, n)) => (0..self.len()).filter(|k| k % n == i - 1).collect(),
        }
    }

    /// The plant parameters flight `index` flies with (the file's `[plant]` and its Monte Carlo
    /// draw), for analyses of that flight outside the campaign.
    pub fn plant_of(&self, index: usize) -> Result<PlantParams, CampaignError> {
        let (params, _) = self.plant_params(self.flight(index))?;
        params.validate().map_err(CampaignError::PlantParams)?;
        Ok(params)
    }

    /// The plant parameters of flight `id` (start values by FMU name, and the trim's params).
    fn plant_params(
        &self,
        id: FlightId,
    ) -> Result<(PlantParams, Vec<(String, toml::Value)>), CampaignError> {
        let mut params = PlantParams::default();
        let mut starts = Vec::new();
        for (k, v) in &self.file.plant {
            set_param(&mut params, k, v)?;
            starts.push((k.clone(), v.clone()));
        }
        if let Some(values) = &self.plants[id.plant] {
            for (k, &x) in self.parameters.iter().zip(values) {
                let v = toml::Value::Float(x);
                set_param(&mut params, k, &v)?;
                starts.push((k.clone(), v));
            }
        }
        Ok((params, starts))
    }

    /// Builds flight `index`'s scenario: the maneuver from the trim at its point with its plant.
    /// An error is the reason the flight cannot start (its row says `failed_start`).
    pub fn prepare(&self, index: usize) -> Result<Prepared, CampaignError> {
        let id = self.flight(index);
        let (speed, sigma) = self.points[id.point];
        let (params, plant_starts) = self.plant_params(id)?;
        params.validate().map_err(CampaignError::PlantParams)?;
        let tr = trim(&params, speed, sigma).map_err(CampaignError::NoTrim)?;
        let defl = tr.inputs.deflections();
        let trim_authority = defl.iter().fold(0.0f64, |m, d| m.max(d.abs())) / params.delta_max;
        // A trim beyond the position limit cannot be held: the plant would clamp it and the
        // flight would not start in equilibrium.
        if trim_authority > 1.0 {
            return Err(CampaignError::TrimAuthority {
                authority: trim_authority,
                delta_max: params.delta_max,
            });
        }
        let pull_up = match &self.maneuvers[id.maneuver] {
            Maneuver::Step { axis: 1, size, .. } => {
                crate::vehicle::sixdof::pull_up(&params, speed, sigma, *size).ok()
            }
            _ => None,
        };
        let pull_up_authority = pull_up.map(|p| p.authority);
        let wall_ride_authority = pull_up.and_then(|p| p.on_the_wall).map(|w| w.authority);
        let mut scenario = match &self.maneuvers[id.maneuver] {
            Maneuver::Step { axis, size, hold } => {
                let f = &self.file.flight;
                let mut inputs = Inputs::default();
                inputs.steps.insert(
                    closed_loop::REFERENCES[*axis].to_string(),
                    vec![[f.lead, *size], [f.lead + hold, 0.0]],
                );
                Scenario {
                    description: String::new(),
                    run: Run {
                        stop_time: f.lead + hold + f.tail,
                        step: f.step,
                        order: f.order,
                    },
                    start: Default::default(),
                    inputs,
                }
            }
            Maneuver::Scenario { scenario, .. } => (**scenario).clone(),
        };
        scenario.description = format!(
            "{}: {} at V = {speed} m/s, sigma = {sigma}{}",
            self.name,
            self.maneuvers[id.maneuver].name(),
            match id.plant {
                _ if self.plants[id.plant].is_none() => String::new(),
                k => format!(", plant {k}"),
            }
        );
        let plant = &mut scenario.start.plant;
        for (k, v) in plant_starts {
            plant.insert(k, v);
        }
        let names = crate::lpv::data::PHYSICAL_CHANNELS;
        for (n, d) in names.iter().zip(defl) {
            plant.insert(n.to_string(), toml::Value::Float(d));
        }
        plant.insert("V0".into(), toml::Value::Float(speed));
        plant.insert("sigma".into(), toml::Value::Float(sigma));
        plant.insert("thrust".into(), toml::Value::Float(tr.inputs.thrust));
        let ctrl = &mut scenario.start.controller;
        for (k, v) in &self.file.controller {
            ctrl.insert(k.clone(), v.clone());
        }
        ctrl.insert("V".into(), toml::Value::Float(speed));
        ctrl.insert("sigma".into(), toml::Value::Float(sigma));
        Ok(Prepared {
            scenario,
            delta_max: params.delta_max,
            trim_authority,
            pull_up_authority,
            wall_ride_authority,
        })
    }

    /// The table's column names.
    pub fn columns(&self) -> Vec<String> {
        let mut c: Vec<String> = ["flight", "point", "V", "sigma", "plant"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        c.extend(self.parameters.iter().cloned());
        c.extend(
            [
                "maneuver",
                "axis",
                "size",
                "status",
                "reason",
                "trim_authority",
                "pull_up_authority",
                "wall_ride_authority",
                "rise_time",
                "overshoot",
                "end_error",
                "steady_state_error",
                "cross_peak",
                "cross_end",
                "longest_at_limit",
                "limit_channel",
                "time_in_planing",
                "peak_deflection",
                "stable",
                "within_bounds",
                "violations",
            ]
            .iter()
            .map(|s| s.to_string()),
        );
        c
    }

    /// Flies flight `index` with loaded FMUs and makes its row. Never fails: a flight that
    /// cannot start, is discarded or fails is a row with its status and reason.
    pub fn fly(&self, index: usize, plant: &Fmu, controller: &Fmu) -> Row {
        let prepared = self.prepare(index);
        let outcome = prepared.as_ref().map(|p| {
            let flight = closed_loop::fly_loaded(&p.scenario, plant, controller, LogLevel::Off);
            (p, flight)
        });
        self.row(index, outcome)
    }

    /// Flies flight `index` and returns its results table too (for `--replay` and the worst
    /// flights' plots).
    pub fn replay(
        &self,
        index: usize,
        plant: &Fmu,
        controller: &Fmu,
        log_level: LogLevel,
    ) -> Result<(Row, closed_loop::Flight, Prepared), CampaignError> {
        if index >= self.len() {
            return Err(CampaignError::NoFlight {
                index,
                flights: self.len(),
            });
        }
        let p = self.prepare(index)?;
        let flight = closed_loop::fly_loaded(&p.scenario, plant, controller, log_level)?;
        let row = self.row(index, Ok((&p, Ok(flight.clone()))));
        Ok((row, flight, p))
    }

    fn row(
        &self,
        index: usize,
        outcome: Result<(&Prepared, Result<closed_loop::Flight, FlightError>), &CampaignError>,
    ) -> Row {
        let id = self.flight(index);
        let (speed, sigma) = self.points[id.point];
        let mut cells = vec![
            index.to_string(),
            id.point.to_string(),
            fmt_f(speed),
            fmt_f(sigma),
            match &self.plants[id.plant] {
                None => String::new(),
                Some(_) => id.plant.to_string(),
            },
        ];
        match &self.plants[id.plant] {
            None => cells.extend(self.parameters.iter().map(|_| String::new())),
            Some(v) => cells.extend(v.iter().map(|x| fmt_f(*x))),
        }
        let maneuver = &self.maneuvers[id.maneuver];
        cells.push(maneuver.name());
        match maneuver {
            Maneuver::Step { axis, size, .. } => {
                cells.push(AXES[*axis].to_string());
                cells.push(fmt_f(*size));
            }
            Maneuver::Scenario { .. } => cells.extend([String::new(), String::new()]),
        }
        let clean = |e: &dyn std::fmt::Display| e.to_string().replace(['\n', '\r'], " ");
        // trim_authority, pull_up_authority, wall_ride_authority .. peak_deflection; then stable,
        // within_bounds, violations.
        let blank_metrics = 13;
        let (prepared, flight) = match outcome {
            Err(reason) => {
                cells.extend(["failed_start".to_string(), clean(reason)]);
                cells.extend(std::iter::repeat_n(String::new(), blank_metrics));
                cells.extend(["false".into(), "false".into(), "validity".into()]);
                return Row { index, cells };
            }
            Ok(x) => x,
        };
        let flight = match flight {
            Err(reason) => {
                cells.extend(["failed".to_string(), clean(&reason)]);
                cells.push(fmt_f(prepared.trim_authority));
                cells.push(prepared.pull_up_authority.map_or(String::new(), fmt_f));
                cells.push(prepared.wall_ride_authority.map_or(String::new(), fmt_f));
                cells.extend(std::iter::repeat_n(String::new(), blank_metrics - 3));
                cells.extend(["false".into(), "false".into(), "validity".into()]);
                return Row { index, cells };
            }
            Ok(f) => f,
        };
        let m = match closed_loop::metrics_with_limit(&flight.table, prepared.delta_max) {
            Ok(m) => m,
            Err(reason) => {
                cells.extend(["failed".to_string(), clean(&reason)]);
                cells.push(fmt_f(prepared.trim_authority));
                cells.push(prepared.pull_up_authority.map_or(String::new(), fmt_f));
                cells.push(prepared.wall_ride_authority.map_or(String::new(), fmt_f));
                cells.extend(std::iter::repeat_n(String::new(), blank_metrics - 3));
                cells.extend(["false".into(), "false".into(), "validity".into()]);
                return Row { index, cells };
            }
        };
        match &flight.discarded {
            Some(d) => cells.extend(["discarded".to_string(), clean(&discard_reason(d))]),
            None => cells.extend(["ok".to_string(), String::new()]),
        }
        cells.push(fmt_f(prepared.trim_authority));
        cells.push(prepared.pull_up_authority.map_or(String::new(), fmt_f));
        cells.push(prepared.wall_ride_authority.map_or(String::new(), fmt_f));
        let violations = self.violations(&m, flight.discarded.is_some());
        let worst = |f: &dyn Fn(&StepMetrics) -> f64| {
            m.steps.iter().map(f).fold(None, |a: Option<f64>, x| {
                Some(a.map_or(x, |a| {
                    if x.is_nan() || a.is_nan() {
                        f64::NAN
                    } else {
                        a.max(x)
                    }
                }))
            })
        };
        let opt = |x: Option<f64>| x.map_or(String::new(), fmt_f);
        // Rise time: empty when any step never reached 90 % (or there was no step).
        let rise = worst(&|s: &StepMetrics| s.rise_time.unwrap_or(f64::NAN));
        cells.push(opt(rise));
        cells.push(opt(worst(&|s| s.overshoot)));
        cells.push(opt(worst(&|s| s.end_error)));
        cells.push(opt(worst(&|s| s.steady_state_error.abs())));
        cells.push(opt(worst(&|s| s.cross_coupling)));
        cells.push(opt(worst(&|s| s.cross_end)));
        cells.push(fmt_f(m.longest_at_limit));
        cells.push(m.longest_at_limit_channel.clone().unwrap_or_default());
        cells.push(fmt_f(m.time_in_planing));
        cells.push(fmt_f(
            m.peak_actuator.iter().fold(0.0f64, |a, (_, p)| a.max(*p)),
        ));
        cells.push(m.stable.to_string());
        cells.push(violations.is_empty().to_string());
        cells.push(violations.join(";"));
        Row { index, cells }
    }

    /// The metrics of a flight beyond their bounds (names of [`METRICS`], `validity`, `stable`).
    fn violations(&self, m: &FlightMetrics, discarded: bool) -> Vec<String> {
        let b = &self.file.bounds;
        let mut v = Vec::new();
        if discarded {
            v.push("validity".to_string());
        }
        let axis = |s: &StepMetrics| {
            REFS_AXIS
                .iter()
                .position(|r| *r == s.reference)
                .unwrap_or(0)
        };
        let mut check = |name: &str, over: bool| {
            if over && !v.iter().any(|x| x == name) {
                v.push(name.to_string());
            }
        };
        for s in &m.steps {
            if let Some(r) = b.rise_time {
                check(
                    "rise_time",
                    s.rise_time.is_none_or(|t| beyond(t, r.get(axis(s)))),
                );
            }
            let over = |x: f64, bound: Option<f64>| bound.is_some_and(|bd| beyond(x, bd));
            check("overshoot", over(s.overshoot, b.overshoot));
            check("end_error", over(s.end_error, b.end_error));
            check("cross_peak", over(s.cross_coupling, b.cross_peak));
            check("cross_end", over(s.cross_end, b.cross_end));
        }
        if let Some(l) = b.longest_at_limit
            && beyond(m.longest_at_limit, l)
        {
            check("longest_at_limit", true);
        }
        if b.stable && !m.stable {
            check("stable", true);
        }
        v
    }
}

const REFS_AXIS: [&str; 3] = closed_loop::REFERENCES;

/// Whether `x` is beyond `bound` (a NaN metric counts as beyond).
fn beyond(x: f64, bound: f64) -> bool {
    x.is_nan() || x > bound
}

fn discard_reason(d: &str) -> String {
    // The master's Debug form of Discarded; keep it short but complete enough to act on.
    let mut s = d.to_string();
    if s.len() > 400 {
        s.truncate(400);
        s.push_str("...");
    }
    s
}

/// One row of the table: the flight's number and its cells, formatted.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Row {
    /// The flight's number.
    pub index: usize,
    /// The cells, in the order of [`Campaign::columns`].
    pub cells: Vec<String>,
}

/// How to run a campaign.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Worker threads (each loads the FMUs once).
    pub jobs: usize,
    /// Only this shard `(i, n)`, 1-based.
    pub shard: Option<(usize, usize)>,
    /// The plant FMU.
    pub plant: PathBuf,
    /// The controller FMU.
    pub controller: PathBuf,
    /// Show a progress bar (on a terminal).
    pub progress: bool,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The rows flown, sorted by flight.
    pub rows: Vec<Row>,
    /// The flights the run was asked to fly.
    pub planned: usize,
    /// Wall time of the flights (s).
    pub seconds: f64,
    /// Whether the run was stopped early (Ctrl-C).
    pub stopped: bool,
}

/// Flies the campaign's flights (of a shard) on `jobs` threads; `stop` ends it early and keeps
/// the rows finished. The rows come back sorted by flight.
pub fn run(
    c: &Campaign,
    opts: &RunOptions,
    stop: &AtomicBool,
) -> Result<RunOutcome, CampaignError> {
    let todo = c.shard(opts.shard);
    let jobs = opts.jobs.max(1).min(todo.len().max(1));
    let next = AtomicUsize::new(0);
    let bar = if opts.progress {
        let b = indicatif::ProgressBar::new(todo.len() as u64);
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{msg} [{bar:30}] {pos}/{len} flights, {rate}, {elapsed} elapsed, ETA {eta}",
            )?
            .with_key(
                "rate",
                |s: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ =
                        std::fmt::Write::write_fmt(w, format_args!("{:.1} flights/s", s.per_sec()));
                },
            )
            .progress_chars("=> "),
        );
        b.set_message(c.name.clone());
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let start = std::time::Instant::now();
    let (tx, rx) = std::sync::mpsc::channel::<Result<Row, CosimError>>();
    let mut rows = Vec::with_capacity(todo.len());
    let mut first_error = None;
    std::thread::scope(|scope| {
        for _ in 0..jobs {
            let tx = tx.clone();
            let (todo, next) = (&todo, &next);
            scope.spawn(move || {
                let load = || -> Result<(Fmu, Fmu), CosimError> {
                    Ok((Fmu::load(&opts.plant)?, Fmu::load(&opts.controller)?))
                };
                let (plant, ctrl) = match load() {
                    Ok(f) => f,
                    Err(e) => {
                        let _ = tx.send(Err(e));
                        return;
                    }
                };
                while !stop.load(Ordering::Relaxed) {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    let Some(&index) = todo.get(k) else { break };
                    if tx.send(Ok(c.fly(index, &plant, &ctrl))).is_err() {
                        break;
                    }
                }
            });
        }
        drop(tx);
        for r in rx {
            match r {
                Ok(row) => {
                    rows.push(row);
                    bar.inc(1);
                }
                Err(e) => {
                    stop.store(true, Ordering::Relaxed);
                    first_error.get_or_insert(e);
                }
            }
        }
    });
    bar.finish_and_clear();
    if let Some(e) = first_error {
        return Err(e.into());
    }
    rows.sort_by_key(|r| r.index);
    Ok(RunOutcome {
        stopped: rows.len() < todo.len(),
        planned: todo.len(),
        rows,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The table as CSV text (header, then the rows as given): the one formatting of every table.
pub fn table_text(c: &Campaign, rows: &[Row]) -> Result<String, CampaignError> {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    let columns = c.columns();
    w.write_record(&columns)?;
    for r in rows {
        if r.cells.len() != columns.len() {
            return Err(CampaignError::RowLength {
                index: r.index,
                cells: r.cells.len(),
                columns: columns.len(),
            });
        }
        w.write_record(&r.cells)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| CampaignError::TableText(e.to_string()))?;
    String::from_utf8(bytes).map_err(|e| CampaignError::TableText(e.to_string()))
}

/// A table read back: columns and rows of cells.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TableData {
    /// Column names.
    pub columns: Vec<String>,
    /// Rows of cells.
    pub rows: Vec<Vec<String>>,
}

impl TableData {
    /// Parses a table written by [`table_text`].
    pub fn parse(text: &str) -> Result<TableData, CampaignError> {
        let mut r = csv::ReaderBuilder::new().from_reader(text.as_bytes());
        let columns = r.headers()?.iter().map(String::from).collect();
        let rows = r
            .records()
            .map(|rec| rec.map(|r| r.iter().map(String::from).collect()))
            .collect::<Result<_, _>>()?;
        Ok(TableData { columns, rows })
    }

    /// Index of a column.
    pub fn col(&self, name: &str) -> Option<usize> {
        self.columns.iter().position(|c| c == name)
    }

    /// The numeric value of a cell (`None` when empty or not a number).
    pub fn num(&self, row: usize, col: usize) -> Option<f64> {
        self.rows[row][col].parse().ok()
    }
}

/// Merges shard tables (CSV texts) into the full table's text: the same header, every flight of
/// the campaign exactly once, sorted by flight. The result is byte-identical to an unsharded
/// run's table.
pub fn merge(c: &Campaign, shards: &[String]) -> Result<String, CampaignError> {
    let columns = c.columns();
    let mut rows: Vec<Row> = Vec::new();
    for (k, text) in shards.iter().enumerate() {
        let t = TableData::parse(text).map_err(|e| CampaignError::Shard {
            shard: k + 1,
            source: Box::new(e),
        })?;
        if t.columns != columns {
            return Err(CampaignError::ShardColumns(k + 1));
        }
        for cells in t.rows {
            let index: usize = cells[0]
                .parse()
                .map_err(|_| CampaignError::ShardFlightNumber {
                    shard: k + 1,
                    value: cells[0].clone(),
                })?;
            rows.push(Row { index, cells });
        }
    }
    rows.sort_by_key(|r| r.index);
    for (k, r) in rows.iter().enumerate() {
        if r.index != k {
            return Err(if r.index < k {
                CampaignError::DuplicateFlight(r.index)
            } else {
                CampaignError::MissingFlight(k)
            });
        }
    }
    if rows.len() != c.len() {
        return Err(CampaignError::MissingFlights {
            held: rows.len(),
            flights: c.len(),
        });
    }
    table_text(c, &rows)
}

/// The table's schema as a Frictionless Table Schema (JSON): every column with its type, unit
/// and description.
pub fn schema_json(c: &Campaign) -> String {
    let describe = |name: &str| -> (&str, &str, String) {
        if let Some((_, unit, d)) = METRICS.iter().find(|m| m.0 == name) {
            return ("number", unit, d.to_string());
        }
        if c.parameters.iter().any(|p| p == name) {
            return (
                "number",
                "",
                format!("Monte Carlo value of the plant parameter {name} (FMU parameter name)"),
            );
        }
        match name {
            "flight" => ("integer", "", "flight number: the row's identity, sorted".into()),
            "point" => ("integer", "", "number of the (V, sigma) point".into()),
            "V" => ("number", "m/s", "speed of the point (trim and scheduling)".into()),
            "sigma" => ("number", "1", "cavitation number of the point (plant and controller)".into()),
            "plant" => ("integer", "", "Monte Carlo plant number (empty: nominal plant)".into()),
            "maneuver" => ("string", "", "the maneuver: axis and step size, or a scenario name".into()),
            "axis" => ("string", "", "the stepped axis p, q or r (empty for a scenario)".into()),
            "size" => ("number", "rad/s", "step size".into()),
            "status" => ("string", "", "ok, discarded (fmi2Discard), failed_start (no trim, a trim beyond delta_max, or invalid parameters) or failed".into()),
            "reason" => ("string", "", "why the flight is not ok".into()),
            "trim_authority" => ("number", "1", "largest |trim deflection| / delta_max at the point".into()),
            "pull_up_authority" => ("number", "1", "pitch steps: largest deflection / delta_max that a steady pitch at the step's rate needs at the best incidence short of planing (quasi-steady, tube cavity; above 1 only planing holds the rate); empty for other maneuvers".into()),
            "wall_ride_authority" => ("number", "1", "pitch steps: the same held with the transom planing on the cavity wall, at the best incidence from the wall to twice it (quasi-steady, tube cavity); empty for other maneuvers or when no steady solution was found there".into()),
            "steady_state_error" => ("number", "1", "|mean error| over the last 20 % of the hold, relative to the step size".into()),
            "limit_channel" => ("string", "", "the channel of longest_at_limit".into()),
            "time_in_planing" => ("number", "s", "time with the transom planing on the cavity wall".into()),
            "peak_deflection" => ("number", "rad", "largest |command - initial command| over the channels".into()),
            "stable" => ("boolean", "", "bounded rates and a tracking error not growing at the end of the flight".into()),
            "within_bounds" => ("boolean", "", "every metric within the campaign's [bounds] and the flight valid".into()),
            "violations" => ("string", "", "the metrics beyond their bounds, ';'-separated (validity: not a completed flight)".into()),
            _ => ("string", "", String::new()),
        }
    };
    let fields: Vec<serde_json::Value> = c
        .columns()
        .iter()
        .map(|n| {
            let (ty, unit, d) = describe(n);
            let mut f = serde_json::json!({"name": n, "type": ty, "description": d});
            if !unit.is_empty() {
                f["unit"] = unit.into();
            }
            if n == "status" {
                f["constraints"] =
                    serde_json::json!({"enum": ["ok", "discarded", "failed_start", "failed"]});
            }
            if n == "flight" {
                f["constraints"] = serde_json::json!({"required": true, "unique": true});
            }
            f
        })
        .collect();
    let schema = serde_json::json!({
        "$comment": format!("Frictionless Table Schema of out/{}/table.csv (hssv campaign)", c.name),
        "fields": fields,
        "primaryKey": ["flight"],
        "missingValues": [""],
        "trueValues": ["true"],
        "falseValues": ["false"],
    });
    serde_json::to_string_pretty(&schema).unwrap_or_default() + "\n"
}

/// The summary: counts by status, and per metric the worst flight (with its point, plant and
/// maneuver), its bound and how many flights exceed it.
pub fn summary(c: &Campaign, t: &TableData, complete: bool) -> serde_json::Value {
    let col = |n: &str| t.col(n).unwrap_or(0);
    let (status, viol) = (col("status"), col("violations"));
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for r in &t.rows {
        *counts.entry(r[status].clone()).or_default() += 1;
    }
    let stable = t.rows.iter().filter(|r| r[col("stable")] == "true").count();
    let within = t
        .rows
        .iter()
        .filter(|r| r[col("within_bounds")] == "true")
        .count();
    let describe = |k: usize| {
        let r = &t.rows[k];
        serde_json::json!({
            "flight": r[0].parse::<usize>().unwrap_or(0),
            "V": r[col("V")].parse::<f64>().ok(),
            "sigma": r[col("sigma")].parse::<f64>().ok(),
            "plant": r[col("plant")].parse::<usize>().ok(),
            "maneuver": r[col("maneuver")],
            "status": r[status],
        })
    };
    let mut worst = serde_json::Map::new();
    for (name, unit, _) in METRICS {
        let m = col(name);
        // Flown flights only; an empty rise time of a flown flight means 90 % was never reached
        // (the worst there is).
        let mut best: Option<(usize, f64)> = None;
        for (k, r) in t.rows.iter().enumerate() {
            if r[status] != "ok" && r[status] != "discarded" {
                continue;
            }
            let x = r[m].parse::<f64>().unwrap_or(f64::INFINITY);
            if best.is_none_or(|(_, b)| x > b) {
                best = Some((k, x));
            }
        }
        let over = t
            .rows
            .iter()
            .filter(|r| r[viol].split(';').any(|v| v == name))
            .count();
        let mut entry = serde_json::json!({
            "unit": unit,
            "bound": c.file.bounds.of(name),
            "flights_over_bound": over,
        });
        if let Some((k, x)) = best {
            entry["worst"] = if x.is_finite() {
                x.into()
            } else {
                serde_json::Value::Null
            };
            if !x.is_finite() {
                entry["note"] = "90 % of the step never reached".into();
            }
            entry["flight"] = describe(k);
        }
        worst.insert(name.to_string(), entry);
    }
    let not_ok: Vec<serde_json::Value> = t
        .rows
        .iter()
        .enumerate()
        .filter(|(_, r)| r[status] != "ok")
        .take(20)
        .map(|(k, r)| {
            let mut d = describe(k);
            d["reason"] = r[col("reason")].clone().into();
            d
        })
        .collect();
    let mut summary = serde_json::json!({
        "campaign": c.name,
        "description": c.description,
        "campaign_sha256": c.digest,
        "flights": c.len(),
        "rows": t.rows.len(),
        "complete": complete,
        "status": counts,
        "stable": stable,
        "within_bounds": within,
        "metrics": worst,
        "not_ok_first_20": not_ok,
    });
    if c.file.monte_carlo.is_some() {
        // The sample flown: the file's seed or `--seed`.
        summary["seed"] = c.file.seed.into();
    }
    summary
}
