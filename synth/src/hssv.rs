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

use crate::analysis::{Controller, GenPlant, closed_loop, hinf_norm};
use crate::lpvsf::{self, Readout, SfSynthesis, replica_controller};
use crate::lpvsyn::{Basis, BasisFn, GridPlant, Options, Synthesis, synthesize};
use crate::tvsim::{Bounds, Multisine, SimOptions, Trajectory, TvSim, try_simulate_lpv};
use hssv::lpv::data::{
    CONTROLLER_INPUTS, ControllerData, GridPoint, INCIDENCE_INPUTS, MEASURED_INPUTS,
    PHYSICAL_CHANNELS, SCHEMA_VERSION, Scheduling, VIRTUAL_CONTROLS, from_dmatrix, to_dmatrix,
};
use hssv::vehicle::sixdof::{self, Linearization, Plant, PlantParams};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::sync::Arc;

/// `[scheduling]` of the config.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SchedulingConfig {
    /// V breakpoints \[m/s\].
    #[serde(rename = "V")]
    pub v: Vec<f64>,
    /// sigma breakpoints \[1\].
    pub sigma: Vec<f64>,
    /// |V_dot| \[m/s^2\], |sigma_dot| \[1/s\].
    pub rate_bounds: Vec<f64>,
    /// The performance asked at the grid points outside the flyable envelope (`sixdof::envelope`:
    /// trim authority above [`sixdof::TRIM_AUTHORITY_FRACTION`]), as a multiple `k >= 1` of the
    /// common gamma \[1\]: there the errors `e` are weighted by `1/k`, so the certificate is
    /// `||T_ed|| <= gamma` inside the envelope and `<= k gamma` outside it (stability everywhere).
    /// Where no step fits (96 % of delta_max trims at (60, 0.020)) the specification does not
    /// apply, and asking the full performance there would set gamma for the whole envelope.
    /// Default 1: the same gamma at every grid point.
    #[serde(default = "one")]
    pub relax_outside_envelope: f64,
}

fn one() -> f64 {
    1.0
}

fn sample_time() -> f64 {
    1e-3
}

/// `[regions]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RegionsConfig {
    /// V intervals \[m/s\], increasing, consecutive ones overlapping.
    #[serde(rename = "V")]
    pub v: Vec<[f64; 2]>,
}

/// `[lyapunov]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct LyapunovConfig {
    /// `"constant"` (normative default) or `"affine"` (X with the same per-region basis as Y and
    /// rho-dot terms in the controller).
    pub x: String,
    /// Per-region Y basis terms: `"1"`, `"V"`, `"sigma"` (each normalized, `(V - V_ref)/V_scale`,
    /// `(sigma - sigma_ref)/sigma_scale`) and their products `"V*sigma"`, `"V^2"`, `"sigma^2"`.
    pub y_basis: Vec<String>,
    /// Centre of the normalized V term \[m/s\].
    #[serde(rename = "V_ref")]
    pub v_ref: f64,
    /// Scale of the normalized V term \[m/s\].
    #[serde(rename = "V_scale")]
    pub v_scale: f64,
    /// Centre of the normalized sigma term \[1\].
    pub sigma_ref: f64,
    /// Scale of the normalized sigma term \[1\].
    pub sigma_scale: f64,
    /// Back-off factor.
    pub backoff: f64,
    /// Objective of the back-off stage: `"coupling"` (LPVTools MaxFeas, the default) or
    /// `"feasibility"` (docs/synthesis.md 7.8 item 7). A coupling stage that fails its check is
    /// retried as a feasibility stage either way.
    #[serde(default = "coupling")]
    pub backoff_objective: String,
    /// The controller structure: `"output"` (the default: output feedback on the measurements,
    /// X and Y, docs/synthesis.md 1.2-1.4) or `"state"` (state feedback on X alone, 1.6, realized
    /// without an observer by [`state_readout`]: the rate-loop states read from the gyros and
    /// the incidence estimate, every other state of the generalized plant run as a replica in
    /// the controller). With `"state"`, X may depend on rho (`x = "affine"`) at no cost to the
    /// controller, whose gain does not depend on rho_dot.
    #[serde(default = "output")]
    pub feedback: String,
}

fn output() -> String {
    "output".into()
}

fn coupling() -> String {
    "coupling".into()
}

/// `[weights]` (docs/synthesis.md 4.1-4.2).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct WeightsConfig {
    /// Reference sizes (p, q, r) \[rad/s\].
    pub r_max: [f64; 3],
    /// Gyro noise \[rad/s\].
    pub sigma_n: f64,
    /// Input-multiplicative uncertainty weight \[1\].
    pub w_delta: f64,
    /// Allowed virtual control size \[rad\].
    pub u_max: PerChannel,
    /// W_p high-frequency gain is 1/M \[1\].
    #[serde(rename = "wp_M")]
    pub wp_m: PerAxis,
    /// W_p low-frequency pole fraction \[1\].
    pub wp_eps: f64,
    /// W_p bandwidth \[rad/s\]: one value for all three axes, or one per axis (p, q, r).
    pub wp_omega_b: PerAxis,
    /// Diagonal scaling of the uncertainty channel per virtual control \[rad\]: `w_Delta` is
    /// counted in units of `delta_scale` of deflection and `z_Delta = a / delta_scale` (default 1).
    /// A diagonal scaling commutes with the diagonal (per-actuator) uncertainty it models, so the
    /// robust-stability block `z_Delta <- w_Delta` keeps its meaning; it only sets how large a
    /// deflection error counts as "one unit" of disturbance in the performance channels.
    pub delta_scale: Option<[f64; 5]>,
    /// Actuator time constant \[s\] (default: the plant's `tau_act`).
    pub tau_act: Option<f64>,
    /// Tracking error per axis (p, q, r) that counts as one unit in `e_p` \[rad/s\] (default
    /// `r_max`, i.e. `e_p = W_p (r_hat - R^-1 omega)`). Setting it apart from `r_max` weights a
    /// cross-axis rate like an error of the commanded axis: a roll rate of `e_scale[0]` costs as
    /// much as a pitch-rate error of `e_scale[1]`, whichever axis is commanded.
    #[serde(default)]
    pub e_scale: Option<[f64; 3]>,
    /// Bandwidths of a first-order ideal model `T_id = w_i / (s + w_i)` per axis (p, q, r)
    /// \[rad/s\]: `e_p = W_p E^-1 (T_id R r_hat - omega)` (model following, docs/synthesis.md 4.1
    /// variant); 3 more states. Absent: `e_p = W_p E^-1 (R r_hat - omega)`.
    #[serde(default)]
    pub ideal_model_omega: Option<[f64; 3]>,
    /// Loop delay lumped into the actuator lag \[s\]: the design's actuator time constant is
    /// `tau_act + delay` (a first-order approximation of `exp(-s delay)`, accurate well below
    /// `1/delay`). Default 0.
    #[serde(default)]
    pub delay: f64,
    /// Actuator-rate penalty per virtual control \[rad/s\]: errors `e_rate = (u - a) / (tau
    /// rate_max)` (the commanded actuator rate over the rate that counts as one unit; docs/synthesis.md
    /// 4.1, no new states). It makes loop bandwidth cost: the weight rises with frequency up to
    /// `1/tau`, so the design keeps its crossover where the sampled loop (one step of delay at
    /// 1 ms) can carry it. Absent: no rate penalty.
    #[serde(default)]
    pub rate_max: Option<[f64; 5]>,
    /// Loop delay per virtual control modelled by a first-order Pade approximation
    /// `(1 - s T/2) / (1 + s T/2)` in front of its actuator \[s\] (one state per non-zero entry;
    /// such a channel does not also get the lumped `delay`). Absent: none.
    #[serde(default)]
    pub pade_delay: Option<[f64; 5]>,
    /// Roll authority that the aileron weights refer to \[rad/s^2 per rad\] (absent: none). The
    /// roll acceleration per radian of aileron varies fourfold over the envelope (V^2 and the fins'
    /// immersion); with this set, the aileron's `delta_scale`, `u_max` and `rate_max` are read as
    /// deflections at this authority, i.e. multiplied at each point by `L_ref / |dp_dot/d delta_a|`,
    /// so the roll channel asks the same of the loop everywhere.
    #[serde(default)]
    pub aileron_authority: Option<f64>,
    /// Frequency-shaped input uncertainty (absent: static `w_delta`): per virtual control with
    /// `hf[i] > w_delta`, `W_Delta = hf (s + w_0) / (s + w_0 hf / w_delta)`, i.e. `w_delta` below
    /// `w_0` rising to `hf` above `w_0 hf / w_delta` (one state per such channel). It covers what
    /// the design model leaves out at high frequency: the sampled loop's hold and one-step delay
    /// (`|exp(-j w T) - 1| ~ w T`, 2 ms in all, reaches 1 at 500 rad/s) and the cavity memory, so
    /// the design keeps its crossover where they are small.
    #[serde(default)]
    pub w_delta_shape: Option<DeltaShape>,
    /// Frequency-shaped gyro noise (absent: static `sigma_n`): `n = W_n(s) n_hat` per gyro with
    /// `W_n = (sigma_hf s + sigma_n w_n) / (s + w_n)`, i.e. `sigma_n` below the corner `w_n` and
    /// `sigma_hf` above it (one state per gyro). A small `sigma_n` keeps the low-frequency tracking
    /// asked of `W_p` clear of the noise floor; a larger `sigma_hf` makes loop gain cost where the
    /// 1 ms sampled loop cannot carry it (the roll loop first: its authority is the largest).
    #[serde(default)]
    pub gyro_noise_shape: Option<NoiseShape>,
    /// The cavity-memory coupling in the design model (default false: the frozen-memory
    /// linearization alone, docs/interfaces.md 4). When true, the rigid-body model is the frozen one
    /// plus the difference to the quasi-steady (tube) cavity
    /// ([`sixdof::LinearCavity::QuasiSteady`]), reached through a first-order lag of the cavity's
    /// age at the fins, `L/V` (the memory model's delay, docs/model.md 2.6): `x_p' = A_f x_p + U z`,
    /// `z' = (W' x_p - z) / (L/V)` with `A_qs - A_f = U W'` (rank 1 on the HSSV: the fins'
    /// immersion asymmetry under sideslip and yaw rate rolls the vehicle).
    #[serde(default)]
    pub memory_coupling: bool,
    /// Incidence measured and held (absent: the rate-only design of docs/synthesis.md 4.1).
    #[serde(default)]
    pub incidence: Option<IncidenceWeights>,
    /// The command filter of a state-feedback design (`lyapunov.feedback = "state"`, required
    /// there): a first-order lag inside the controller between the gain and its output, so that
    /// the controller is strictly proper from the measurements as the FMU requires
    /// ([`crate::lpvsf::with_command_filter`]).
    #[serde(default)]
    pub command_filter: Option<CommandFilter>,
}

/// `[weights.command_filter]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct CommandFilter {
    /// Time constant \[s\].
    pub tau: f64,
    /// Weight of the filter's input relative to the command weight `e_u` \[1\].
    pub weight: f64,
    /// Time constant of a filter on the references (`r_hat`) inside the controller, through
    /// which the state feedback learns the command before the ideal model moves
    /// ([`crate::lpvsf::with_reference_filter`]); absent: none, the gain sees the reference
    /// only through the ideal model's state \[s\].
    #[serde(default)]
    pub reference_tau: Option<f64>,
}

impl CommandFilter {
    /// The plant the state-feedback synthesis sees: the reference filter (if any) and the
    /// command filter added to `p`.
    pub fn apply(&self, p: &GenPlant) -> GenPlant {
        let p = match self.reference_tau {
            Some(t) => crate::lpvsf::with_reference_filter(p, &[0, 1, 2], t),
            None => p.clone(),
        };
        crate::lpvsf::with_command_filter(&p, self.tau, self.weight)
    }

    /// [`CommandFilter::apply`] at every point of a grid.
    pub fn apply_grid(&self, grid: &GridPlant) -> GridPlant {
        GridPlant {
            points: grid.points.clone(),
            plants: grid.plants.iter().map(|p| self.apply(p)).collect(),
        }
    }
}

/// A weight given once for the three axes (p, q, r) or per axis.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerAxis {
    /// The same value on every axis.
    All(f64),
    /// One value per axis (p, q, r).
    Each([f64; 3]),
}

impl PerAxis {
    /// The value on axis `i` (0 p, 1 q, 2 r).
    pub fn axis(&self, i: usize) -> f64 {
        match self {
            PerAxis::All(v) => *v,
            PerAxis::Each(v) => v[i],
        }
    }
}

/// A weight given once for the five virtual controls or per control (delta_e, delta_c_p,
/// delta_r, delta_c_y, delta_a).
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(untagged)]
pub enum PerChannel {
    /// The same value on every channel.
    All(f64),
    /// One value per virtual control.
    Each([f64; 5]),
}

impl PerChannel {
    /// The value on virtual control `i`.
    pub fn channel(&self, i: usize) -> f64 {
        match self {
            PerChannel::All(v) => *v,
            PerChannel::Each(v) => v[i],
        }
    }
}

/// `[weights.w_delta_shape]`: see [`WeightsConfig::w_delta_shape`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct DeltaShape {
    /// High-frequency uncertainty per virtual control \[1\] (a channel with `hf <= w_delta`
    /// keeps the static weight).
    pub hf: [f64; 5],
    /// Where the weight starts to rise \[rad/s\].
    pub omega_zero: f64,
    /// Put the shaping filter on the uncertainty's output `z_Delta` (driven by the actuator
    /// state, which the controller knows) instead of its input `w_Delta`. The same weight for
    /// robust stability; a state-feedback design needs it there, because a filter of `w_Delta`
    /// is a state no controller can know (default false).
    #[serde(default)]
    pub on_output: bool,
}

/// `[weights.gyro_noise_shape]`: see [`WeightsConfig::gyro_noise_shape`].
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct NoiseShape {
    /// High-frequency noise per gyro (p, q, r) \[rad/s\].
    pub sigma_hf: PerAxis,
    /// Corner frequency \[rad/s\].
    pub omega: f64,
}

/// `[weights.incidence]`: the angle of attack and sideslip as measurements and as errors.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct IncidenceWeights {
    /// Noise of the incidence estimate \[rad\]: `y_alpha = alpha + sigma_n n_hat`.
    pub sigma_n: f64,
    /// Incidence that counts as one unit of error, (alpha, beta) \[rad\]: `e_inc = (alpha, beta) /
    /// max`, at the speed `V_ref` when that is given (see [`IncidenceWeights::max_at`]).
    pub max: [f64; 2],
    /// The speed at which `max` holds \[m/s\]; with it the unit scales as `(V_ref / V)^2`, i.e. the
    /// incidence-borne lift (proportional to `V^2 alpha`) that counts as one unit is the same at
    /// every speed. Absent: `max` at every speed.
    #[serde(default, rename = "V_ref", skip_serializing_if = "Option::is_none")]
    pub v_ref: Option<f64>,
    /// A factor on `max` against sigma, `[[sigma, factor], ...]` with sigma increasing, linear in
    /// between and constant beyond the ends \[1, 1\]. Empty: 1 everywhere.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sigma_factor: Vec<[f64; 2]>,
}

impl IncidenceWeights {
    /// The incidence unit at (V, sigma) \[rad\].
    pub fn max_at(&self, v: f64, sigma: f64) -> [f64; 2] {
        let speed = self.v_ref.map_or(1.0, |vr| (vr / v).powi(2));
        let f = &self.sigma_factor;
        let factor = match f.iter().position(|p| p[0] >= sigma) {
            _ if f.is_empty() => 1.0,
            None => f[f.len() - 1][1],
            Some(0) => f[0][1],
            Some(k) => {
                let ([s0, f0], [s1, f1]) = (f[k - 1], f[k]);
                f0 + (f1 - f0) * (sigma - s0) / (s1 - s0)
            }
        };
        self.max.map(|m| m * speed * factor)
    }
}

/// `[analysis]`.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct AnalysisConfig {
    /// Subdivisions of every V interval in the dense check grid.
    #[serde(rename = "V_subdivisions")]
    pub v_subdivisions: usize,
    /// Subdivisions of every sigma interval.
    pub sigma_subdivisions: usize,
    /// Closed-loop matrices of the dense points in the report.
    pub dense_matrices: bool,
    /// H-infinity norm relative tolerance.
    pub hinf_tol: f64,
    /// Also solve every region alone (stage 1 only) and report its gamma as a diagnostic; each costs
    /// about as much as the joint design's first stage.
    #[serde(default = "yes")]
    pub solo_regions: bool,
    /// A single-point controller data file (the baseline of issue 4 item 9, e.g.
    /// `data/baseline/controller.json`, path relative to the working directory) analyzed on the
    /// same dense grid as the LPV design; skipped when absent.
    #[serde(default)]
    pub baseline_controller: Option<String>,
    /// Time-varying check (docs/synthesis.md 3.3, 7.4 iii-e): forced duration \[s\].
    #[serde(default = "tv_duration")]
    pub tv_duration: f64,
    /// Its step \[s\].
    #[serde(default = "tv_step")]
    pub tv_step: f64,
    /// Its unforced tail \[s\] (the state must decay once the disturbance stops).
    #[serde(default = "tv_tail")]
    pub tv_tail: f64,
    /// Communication step of the sampled-loop check \[s\]: at every analysis point the design
    /// model without its delay approximations (`weights.delay`, `weights.pade_delay`), sampled
    /// with this step, closed by the controller as the FMU runs it in Gauss-Seidel order
    /// ([`crate::analysis::sampled_loop_radius`]). Default 0.001 s, the scenarios' step.
    #[serde(default = "sample_time")]
    pub sample_time: f64,
}

fn tv_duration() -> f64 {
    20.0
}

fn tv_step() -> f64 {
    1e-3
}

fn tv_tail() -> f64 {
    5.0
}

fn yes() -> bool {
    true
}

/// The design configuration (`synth/config/default.toml`).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Config {
    /// Grid and rates.
    pub scheduling: SchedulingConfig,
    /// Regions.
    pub regions: RegionsConfig,
    /// Lyapunov structure.
    pub lyapunov: LyapunovConfig,
    /// Weights.
    pub weights: WeightsConfig,
    /// Analysis.
    pub analysis: AnalysisConfig,
}

impl Config {
    /// Parses a TOML config.
    pub fn from_toml(text: &str) -> Result<Config, String> {
        let c: Config = toml::from_str(text).map_err(|e| e.to_string())?;
        c.validate()?;
        Ok(c)
    }

    fn validate(&self) -> Result<(), String> {
        let inc = |v: &[f64]| v.windows(2).all(|w| w[0] < w[1]) && !v.is_empty();
        if !inc(&self.scheduling.v) || !inc(&self.scheduling.sigma) {
            return Err("scheduling breakpoints must be strictly increasing".into());
        }
        if !["coupling", "feasibility"].contains(&self.lyapunov.backoff_objective.as_str()) {
            return Err(format!(
                "lyapunov.backoff_objective must be \"coupling\" or \"feasibility\", not {:?}",
                self.lyapunov.backoff_objective
            ));
        }
        if let Some(i) = &self.weights.incidence {
            let sig: Vec<f64> = i.sigma_factor.iter().map(|p| p[0]).collect();
            let ok = (i.sigma_factor.is_empty() || inc(&sig))
                && i.sigma_factor
                    .iter()
                    .all(|p| p[1] > 0.0 && p[1].is_finite())
                && i.v_ref.is_none_or(|v| v > 0.0 && v.is_finite())
                && i.max.iter().all(|m| *m > 0.0 && m.is_finite());
            if !ok {
                return Err(
                    "weights.incidence: max and V_ref must be positive, sigma_factor's sigma strictly \
                     increasing and its factors positive"
                        .into(),
                );
            }
        }
        if self.scheduling.rate_bounds.len() != 2 {
            return Err("rate_bounds must be [V_dot, sigma_dot]".into());
        }
        let r = &self.regions.v;
        if r.is_empty() {
            return Err("at least one region".into());
        }
        for w in r.windows(2) {
            if !(w[1][0] < w[0][1] && w[0][0] < w[1][0] && w[0][1] < w[1][1]) {
                return Err(format!(
                    "regions {:?} and {:?} must overlap in order",
                    w[0], w[1]
                ));
            }
        }
        for w in r.windows(3) {
            if w[2][0] < w[0][1] {
                return Err("overlaps of consecutive regions must not intersect".into());
            }
        }
        for (k, o) in overlaps(r).iter().enumerate() {
            let mid = 0.5 * (o.0 + o.1);
            if !self.scheduling.v.iter().any(|v| (v - mid).abs() < 1e-9) {
                return Err(format!(
                    "overlap {k} [{}, {}] has no V breakpoint at its midpoint {mid} (docs/synthesis.md 3.3)",
                    o.0, o.1
                ));
            }
        }
        Ok(())
    }
}

/// The overlaps `[a_{r+1}, b_r]` of consecutive regions.
pub fn overlaps(regions: &[[f64; 2]]) -> Vec<(f64, f64)> {
    regions.windows(2).map(|w| (w[1][0], w[0][1])).collect()
}

/// The C1 cubic ramp `1 - 3t^2 + 2t^3` on [a, b] (1 below a, 0 above b) and its derivative.
fn ramp_down(v: f64, a: f64, b: f64) -> (f64, f64) {
    if v <= a {
        (1.0, 0.0)
    } else if v >= b {
        (0.0, 0.0)
    } else {
        let t = (v - a) / (b - a);
        (
            1.0 - 3.0 * t * t + 2.0 * t * t * t,
            (-6.0 * t + 6.0 * t * t) / (b - a),
        )
    }
}

/// The partition of unity `lambda_r(V)` and `d lambda_r / dV` for chained regions.
pub fn blend(regions: &[[f64; 2]], v: f64) -> Vec<(f64, f64)> {
    let ov = overlaps(regions);
    (0..regions.len())
        .map(|r| {
            let (mut l, mut dl) = (1.0, 0.0);
            if r > 0 {
                let (f, df) = ramp_down(v, ov[r - 1].0, ov[r - 1].1);
                // rising: 1 - f
                let (g, dg) = (1.0 - f, -df);
                dl = dl * g + l * dg;
                l *= g;
            }
            if r + 1 < regions.len() {
                let (f, df) = ramp_down(v, ov[r].0, ov[r].1);
                dl = dl * f + l * df;
                l *= f;
            }
            (l, dl)
        })
        .collect()
}

/// The product basis `{lambda_r(V) f_k(rho)}` (docs/synthesis.md 3.3).
pub fn blended_basis(cfg: &Config, regions: &[[f64; 2]]) -> Result<Basis, String> {
    let ly = &cfg.lyapunov;
    let mut names = Vec::new();
    let mut funcs: Vec<BasisFn> = Vec::new();
    for r in 0..regions.len() {
        for term in &ly.y_basis {
            let regs = regions.to_vec();
            let (vr, vs, sr, ss) = (ly.v_ref, ly.v_scale, ly.sigma_ref, ly.sigma_scale);
            let f: BasisFn = match term.as_str() {
                "1" => Arc::new(|_r: &[f64]| (1.0, vec![0.0, 0.0])),
                "V" => Arc::new(move |rho: &[f64]| ((rho[0] - vr) / vs, vec![1.0 / vs, 0.0])),
                "sigma" => Arc::new(move |rho: &[f64]| ((rho[1] - sr) / ss, vec![0.0, 1.0 / ss])),
                "V*sigma" => Arc::new(move |rho: &[f64]| {
                    let (a, b) = ((rho[0] - vr) / vs, (rho[1] - sr) / ss);
                    (a * b, vec![b / vs, a / ss])
                }),
                "V^2" => Arc::new(move |rho: &[f64]| {
                    let a = (rho[0] - vr) / vs;
                    (a * a, vec![2.0 * a / vs, 0.0])
                }),
                "sigma^2" => Arc::new(move |rho: &[f64]| {
                    let b = (rho[1] - sr) / ss;
                    (b * b, vec![0.0, 2.0 * b / ss])
                }),
                other => return Err(format!("unknown basis term {other:?}")),
            };
            names.push(format!("lambda_{r}*{term}"));
            funcs.push(Arc::new(move |rho: &[f64]| {
                let (l, dl) = blend(&regs, rho[0])[r];
                let (fv, df) = f(rho);
                (l * fv, vec![dl * fv + l * df[0], l * df[1]])
            }));
        }
    }
    Ok(Basis { names, funcs })
}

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

/// The rate-loop model `(A_p 5x5, B_p 5x5 virtual)` from a linearization.
pub fn rate_loop(lin: &Linearization) -> Result<(DMatrix<f64>, DMatrix<f64>), String> {
    let si: Vec<usize> = RATE_STATES
        .iter()
        .map(|s| lin.state_index(s).ok_or(format!("no state {s}")))
        .collect::<Result<_, _>>()?;
    let ui: Vec<usize> = PHYSICAL_CHANNELS
        .iter()
        .map(|s| lin.input_index(s).ok_or(format!("no input {s}")))
        .collect::<Result<_, _>>()?;
    let (a, b) = (lin.a_matrix(), lin.b_matrix());
    let ap = DMatrix::from_fn(5, 5, |i, j| a[(si[i], si[j])]);
    let bphys = DMatrix::from_fn(5, 6, |i, j| b[(si[i], ui[j])]);
    Ok((ap, bphys * mixer()))
}

/// Rate-loop outputs `(alpha, beta)` of a linearization: their rows of C on [`RATE_STATES`]
/// (2 x 5; at the zero-incidence trim `d alpha / d w = 1/V`, `d beta / d v = 1/V`).
pub fn incidence_rows(lin: &Linearization) -> Result<DMatrix<f64>, String> {
    let si: Vec<usize> = RATE_STATES
        .iter()
        .map(|s| lin.state_index(s).ok_or(format!("no state {s}")))
        .collect::<Result<_, _>>()?;
    let oi: Vec<usize> = INCIDENCE_INPUTS
        .iter()
        .map(|s| lin.output_index(s).ok_or(format!("no output {s}")))
        .collect::<Result<_, _>>()?;
    let c = lin.c_matrix();
    Ok(DMatrix::from_fn(2, 5, |i, j| c[(oi[i], si[j])]))
}

/// The generalized plant of docs/synthesis.md 4.1 from the rate-loop model `(ap, bv)` and the
/// incidence rows `c_inc` (used only with `w.incidence`).
///
/// States: rate loop `(w, q, v, r, p)`, actuators (5, time constant `tau + w.delay`), the ideal
/// model (3, with `w.ideal_model_omega`), W_p (3), Pade delays (one per channel of
/// `w.pade_delay`). Exogenous inputs: `r_hat` (3), gyro noise (3),
/// incidence noise (2, with `w.incidence`), `w_Delta` (5). Errors: `e_p` (3), `e_u` (5), `z_Delta`
/// (5), `e_inc` (2, with `w.incidence`), `e_rate` (5, with `w.rate_max`). Measurements: `r` (3), gyros (3), incidence (2, with
/// `w.incidence`), in the order of [`MEASURED_INPUTS`].
pub fn generalized_plant(
    ap: &DMatrix<f64>,
    bv: &DMatrix<f64>,
    c_inc: &DMatrix<f64>,
    coupling: Option<&MemoryCoupling>,
    w: &WeightsConfig,
    tau: f64,
) -> GenPlant {
    let tid = w.ideal_model_omega;
    let inc = w.incidence.as_ref();
    let n_inc = if inc.is_some() { 2 } else { 0 };
    // State offsets.
    let (xa, xt) = (5, 10);
    let xw = if tid.is_some() { 13 } else { 10 };
    let pade = w.pade_delay.unwrap_or([0.0; 5]);
    // Pade states after W_p, one per delayed channel: (channel, state index).
    let pade_states: Vec<(usize, usize)> = (0..5)
        .filter(|&i| pade[i] > 0.0)
        .enumerate()
        .map(|(k, i)| (i, xw + 3 + k))
        .collect();
    // Memory-coupling lag states after the Pade states.
    let xc = xw + 3 + pade_states.len();
    let n_c = coupling.map_or(0, |c| c.u.ncols());
    // Noise-shaping states after the coupling states.
    let xn = xc + n_c;
    let n_ns = if w.gyro_noise_shape.is_some() { 3 } else { 0 };
    // Uncertainty-shaping states last: (channel, state index).
    let delta_states: Vec<(usize, usize)> = match &w.w_delta_shape {
        None => Vec::new(),
        Some(sh) => (0..5)
            .filter(|&i| sh.hf[i] > w.w_delta)
            .enumerate()
            .map(|(k, i)| (i, xn + n_ns + k))
            .collect(),
    };
    let n = xn + n_ns + delta_states.len();
    // Input, error and measurement offsets.
    let (d_r, d_n, d_ni) = (0, 3, 6);
    let d_w = 6 + n_inc;
    let nd = d_w + 5;
    let nu = 5;
    let n_rate = if w.rate_max.is_some() { 5 } else { 0 };
    let (e_p, e_u, e_z, e_i) = (0, 3, 8, 13);
    let e_r = 13 + n_inc;
    let ne = 13 + n_inc + n_rate;
    let ny = 6 + n_inc;
    let tau_d = tau + w.delay;
    // Aileron weights referred to the roll authority (see `aileron_authority`).
    let k_ail = w
        .aileron_authority
        .map_or(1.0, |l| l / bv[(4, 4)].abs().max(f64::MIN_POSITIVE));
    let ch_scale = |i: usize| if i == 4 { k_ail } else { 1.0 };
    let rm = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&w.r_max));
    let es = w.e_scale.unwrap_or(w.r_max);
    let emi = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        3,
        es.iter().map(|e| 1.0 / e),
    ));
    // omega = (p, q, r) = x_p[4], x_p[1], x_p[3].
    let mut s = DMatrix::zeros(3, n);
    s[(0, 4)] = 1.0;
    s[(1, 1)] = 1.0;
    s[(2, 3)] = 1.0;
    // The error before W_p: eps = E^-1 (x_T - omega) with the ideal model, else
    // E^-1 (R r_hat - omega); as (state row, r_hat row).
    let mut eps_x = -(&emi * &s);
    let mut eps_r = DMatrix::zeros(3, nd);
    match tid {
        Some(_) => {
            for i in 0..3 {
                eps_x[(i, xt + i)] += emi[(i, i)];
            }
        }
        None => eps_r.view_mut((0, d_r), (3, 3)).copy_from(&(&emi * &rm)),
    }
    let m = |i: usize| w.wp_m.axis(i);
    let eb = |i: usize| w.wp_eps * w.wp_omega_b.axis(i);
    let kw = |i: usize| w.wp_omega_b.axis(i) * (1.0 - w.wp_eps / m(i));
    let mut a = DMatrix::zeros(n, n);
    let mut b1 = DMatrix::zeros(n, nd);
    let mut b2 = DMatrix::zeros(n, nu);
    a.view_mut((0, 0), (5, 5)).copy_from(ap);
    a.view_mut((0, xa), (5, 5)).copy_from(bv);
    // Actuator input per channel: u_i, or the Pade output 2 x_d - u_i.
    let tau_ch = |i: usize| if pade[i] > 0.0 { tau } else { tau_d };
    for i in 0..5 {
        a[(xa + i, xa + i)] = -1.0 / tau_ch(i);
        b2[(xa + i, i)] = 1.0 / tau_ch(i);
    }
    for &(i, xd) in &pade_states {
        let t = pade[i];
        a[(xd, xd)] = -2.0 / t;
        b2[(xd, i)] = 2.0 / t;
        a[(xa + i, xd)] = 2.0 / tau;
        b2[(xa + i, i)] = -1.0 / tau;
    }
    if let Some(c) = coupling {
        a.view_mut((0, xc), (5, n_c)).copy_from(&c.u);
        for k in 0..n_c {
            a[(xc + k, xc + k)] = -1.0 / c.lag;
            for j in 0..5 {
                a[(xc + k, j)] = c.w[(k, j)] / c.lag;
            }
        }
    }
    if let Some(om) = tid {
        for i in 0..3 {
            a[(xt + i, xt + i)] = -om[i];
            b1[(xt + i, d_r + i)] = om[i] * w.r_max[i];
        }
    }
    for i in 0..3 {
        a[(xw + i, xw + i)] = -eb(i);
    }
    {
        let mut rows = a.view_mut((xw, 0), (3, n));
        rows += &eps_x;
        let mut rows = b1.view_mut((xw, 0), (3, nd));
        rows += &eps_r;
    }
    // w_Delta in units of delta_scale (rad of deflection per channel), z_Delta = a / delta_scale.
    let ds: [f64; 5] = {
        let d = w.delta_scale.unwrap_or([1.0; 5]);
        std::array::from_fn(|i| d[i] * ch_scale(i))
    };
    let dsm = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&ds));
    b1.view_mut((0, d_w), (5, 5))
        .copy_from(&(bv * &dsm * w.w_delta));
    if let Some(sh) = &w.w_delta_shape {
        // W = K (s + w0) / (s + wp): x' = -wp x + w_Delta, out = K (w0 - wp) x + K w_Delta.
        for &(i, xs) in &delta_states {
            let k = sh.hf[i];
            let (w0, wp) = (sh.omega_zero, sh.omega_zero * sh.hf[i] / w.w_delta);
            let col = bv.column(i) * ds[i];
            a[(xs, xs)] = -wp;
            if sh.on_output {
                // w_Delta enters unweighted; z_Delta = W(s) (x_a / ds) with the filter state
                // driven by the actuator: xs' = -wp xs + x_a / ds, z = K (w0 - wp) xs + K x_a / ds
                // (the z row is written below, after C1 is formed).
                for r in 0..5 {
                    b1[(r, d_w + i)] = col[r];
                }
                a[(xs, xa + i)] = 1.0 / ds[i];
            } else {
                for r in 0..5 {
                    b1[(r, d_w + i)] = col[r] * k;
                    a[(r, xs)] = col[r] * k * (w0 - wp);
                }
                b1[(xs, d_w + i)] = 1.0;
            }
        }
    }
    let mut c1 = DMatrix::zeros(ne, n);
    let mut d11 = DMatrix::zeros(ne, nd);
    for i in 0..3 {
        c1.row_mut(e_p + i).copy_from(&(eps_x.row(i) / m(i)));
        d11.row_mut(e_p + i).copy_from(&(eps_r.row(i) / m(i)));
    }
    for i in 0..3 {
        c1[(e_p + i, xw + i)] = kw(i);
    }
    for i in 0..5 {
        c1[(e_z + i, xa + i)] = 1.0 / ds[i];
    }
    if let Some(sh) = w.w_delta_shape.as_ref().filter(|sh| sh.on_output) {
        for &(i, xs) in &delta_states {
            let k = sh.hf[i];
            let (w0, wp) = (sh.omega_zero, sh.omega_zero * sh.hf[i] / w.w_delta);
            c1[(e_z + i, xa + i)] = k / ds[i];
            c1[(e_z + i, xs)] = k * (w0 - wp);
        }
    }
    let mut d12 = DMatrix::zeros(ne, nu);
    for i in 0..5 {
        d12[(e_u + i, i)] = 1.0 / (w.u_max.channel(i) * ch_scale(i));
    }
    if let Some(rm) = w.rate_max {
        for i in 0..5 {
            let k = 1.0 / (tau_ch(i) * rm[i] * ch_scale(i));
            d12[(e_r + i, i)] = k;
            c1[(e_r + i, xa + i)] = -k;
        }
        for &(i, xd) in &pade_states {
            let k = 1.0 / (tau * rm[i] * ch_scale(i));
            d12[(e_r + i, i)] = -k;
            c1[(e_r + i, xd)] = 2.0 * k;
        }
    }
    let mut c2 = DMatrix::zeros(ny, n);
    c2.view_mut((3, 0), (3, n)).copy_from(&s);
    let mut d21 = DMatrix::zeros(ny, nd);
    d21.view_mut((0, d_r), (3, 3)).copy_from(&rm);
    match &w.gyro_noise_shape {
        None => {
            for i in 0..3 {
                d21[(3 + i, d_n + i)] = w.sigma_n;
            }
        }
        Some(ns) => {
            for i in 0..3 {
                let hf = ns.sigma_hf.axis(i);
                a[(xn + i, xn + i)] = -ns.omega;
                b1[(xn + i, d_n + i)] = 1.0;
                c2[(3 + i, xn + i)] = (w.sigma_n - hf) * ns.omega;
                d21[(3 + i, d_n + i)] = hf;
            }
        }
    }
    if let Some(iw) = inc {
        for i in 0..2 {
            for j in 0..5 {
                c1[(e_i + i, j)] = c_inc[(i, j)] / iw.max[i];
                c2[(6 + i, j)] = c_inc[(i, j)];
            }
            d21[(6 + i, d_ni + i)] = iw.sigma_n;
        }
    }
    GenPlant::from_parts(
        a,
        &b1,
        &b2,
        &c1,
        &c2,
        &d11,
        &d12,
        &d21,
        &DMatrix::zeros(ny, nu),
    )
}

/// The controller inputs a design with these weights measures ([`MEASURED_INPUTS`] with
/// incidence, else [`CONTROLLER_INPUTS`]).
pub fn controller_inputs(w: &WeightsConfig) -> Vec<String> {
    let names: &[&str] = if w.incidence.is_some() {
        &MEASURED_INPUTS
    } else {
        &CONTROLLER_INPUTS
    };
    names.iter().map(|s| s.to_string()).collect()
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
) -> Result<PlantPoint, String> {
    let lin = sixdof::linearize(params, v, sigma).map_err(|e| e.to_string())?;
    let plant = Plant::trimmed(params.clone(), 0.0, v, sigma).map_err(|e| e.to_string())?;
    let out = plant.outputs().map_err(|e| e.to_string())?;
    let tr = sixdof::trim(params, v, sigma).map_err(|e| e.to_string())?;
    if out.cavity_radius_transom <= params.radius {
        return Err(format!(
            "at V = {v}, sigma = {sigma} the cavity does not reach the transom: R_c = {} m <= R = {} m",
            out.cavity_radius_transom, params.radius
        ));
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
            .map_err(|e| e.to_string())?;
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
/// the grid.
pub fn plant_digest(params: &PlantParams, v: &[f64], s: &[f64]) -> String {
    let text = serde_json::json!({
        "plant_params": params,
        "model_version": format!("hssv {}", env!("CARGO_PKG_VERSION")),
        "grid": {"V": v, "sigma": s},
    })
    .to_string();
    Sha256::digest(text.as_bytes())
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The multilinear interpolation weights at `rho` (clamped to the box) over the row-major
/// (first parameter outer) grid of two breakpoint lists: `(flat index, weight)`, weights > 0.
pub fn multilinear_weights(bps: [&[f64]; 2], rho: &[f64]) -> Vec<(usize, f64)> {
    let mut idx = [0usize; 2];
    let mut frac = [0.0; 2];
    for j in 0..2 {
        let bp = bps[j];
        let x = rho[j].clamp(bp[0], bp[bp.len() - 1]);
        let mut i = 0;
        while i + 2 < bp.len() && x > bp[i + 1] {
            i += 1;
        }
        if bp.len() > 1 {
            idx[j] = i;
            frac[j] = (x - bp[i]) / (bp[i + 1] - bp[i]);
        }
    }
    let ns = bps[1].len();
    let mut out = Vec::with_capacity(4);
    for (di, wi) in [(0, 1.0 - frac[0]), (1, frac[0])] {
        for (dj, wj) in [(0, 1.0 - frac[1]), (1, frac[1])] {
            let w = wi * wj;
            if w > 0.0 {
                out.push(((idx[0] + di) * ns + idx[1] + dj, w));
            }
        }
    }
    out
}

/// Multilinear interpolation of gridded controllers at `rho` (clamped), as the FMU does.
pub fn interpolate(cfg: &Config, ks: &[Controller], rho: &[f64]) -> Controller {
    interpolate_on([&cfg.scheduling.v, &cfg.scheduling.sigma], ks, rho)
}

/// Multilinear interpolation of controllers given on the row-major grid of `bps` at `rho`
/// (clamped).
pub fn interpolate_on(bps: [&[f64]; 2], ks: &[Controller], rho: &[f64]) -> Controller {
    let mut w = multilinear_weights(bps, rho).into_iter();
    let (i0, w0) = w.next().expect("at least one weight is positive");
    let k = &ks[i0];
    let mut out = Controller {
        ak: &k.ak * w0,
        bk: &k.bk * w0,
        ck: &k.ck * w0,
        dk: &k.dk * w0,
    };
    for (i, wi) in w {
        out.ak += &ks[i].ak * wi;
        out.bk += &ks[i].bk * wi;
        out.ck += &ks[i].ck * wi;
        out.dk += &ks[i].dk * wi;
    }
    out
}

/// Multilinear interpolation of raw generalized plants over a row-major grid (the LPV plant of the
/// time-varying check between its linearization points).
pub fn interpolate_plant(bps: [&[f64]; 2], plants: &[GenPlant], rho: &[f64]) -> GenPlant {
    let mut w = multilinear_weights(bps, rho).into_iter();
    let (i0, w0) = w.next().expect("at least one weight is positive");
    let mut out = plants[i0].clone();
    out.a *= w0;
    out.b *= w0;
    out.c *= w0;
    out.d *= w0;
    for (i, wi) in w {
        out.a += &plants[i].a * wi;
        out.b += &plants[i].b * wi;
        out.c += &plants[i].c * wi;
        out.d += &plants[i].d * wi;
    }
    out
}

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

fn run_report(name: &str, npts: usize, s: &Synthesis) -> RunReport {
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

/// The joint synthesis of either structure ([`LyapunovConfig::feedback`]).
enum Design {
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
    fn gamma(&self) -> f64 {
        match self {
            Design::Output(s) => s.gamma,
            Design::State(v, _) => v.iter().map(|s| s.1.gamma).fold(0.0, f64::max),
        }
    }
    fn gamma_star(&self) -> f64 {
        match self {
            Design::Output(s) => s.gamma_star,
            Design::State(v, _) => v.iter().map(|s| s.1.gamma_star).fold(0.0, f64::max),
        }
    }
    fn size(&self) -> crate::lmi::Size {
        match self {
            Design::Output(s) => s.size,
            Design::State(v, _) => v[0].1.size,
        }
    }
    /// Solve times of stage 1 and the back-off stage \[s\].
    fn solve_times(&self) -> (f64, f64) {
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
    fn run_report(&self, name: &str, npts: usize) -> RunReport {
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
    fn controller(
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
    fn certified_inputs(&self) -> Option<&[usize]> {
        match self {
            Design::Output(_) => None,
            Design::State(v, _) => Some(&v[0].1.inputs),
        }
    }
    fn check_at(&self, grid: &GridPlant) -> Result<crate::lmi::Check, String> {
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

/// How the state-feedback controller reads the state of [`generalized_plant`] (see
/// [`LyapunovConfig::feedback`]): the rate-loop states `(w, q, v, r, p)` from the gyros and the
/// incidence estimate (`[p, q, r, alpha, beta] = C_y x_p`, inverted), the references `r_hat`
/// from the controller's reference inputs (`R^-1`). Every other state is a filter of known
/// signals (actuator lags, the delay's Pade state, the ideal model, W_p, the memory-coupling lag)
/// and runs as a replica; inputs the controller cannot know (the uncertainty channel, noise) are
/// zero in the replicas. Needs `weights.incidence`.
pub fn state_readout(gp: &GenPlant, w: &WeightsConfig) -> Result<Readout, String> {
    if w.incidence.is_none() {
        return Err(
            "lyapunov.feedback = \"state\" needs the incidence estimate (weights.incidence)".into(),
        );
    }
    let (n, ny, k) = (gp.n(), gp.ny, RATE_STATES.len());
    let (c2, d21, b1) = (gp.c2(), gp.d21(), gp.b1());
    let cy = c2.view((3, 0), (5, k)).into_owned();
    if c2.view((3, k), (5, n - k)).iter().any(|v| *v != 0.0) {
        return Err(
            "state readout: the gyros or the incidence see a state beyond the rate loop".into(),
        );
    }
    let cyi = cy
        .try_inverse()
        .ok_or("state readout: [p, q, r, alpha, beta] do not determine (w, q, v, r, p)")?;
    let mut t = DMatrix::zeros(k, ny);
    t.view_mut((0, 3), (k, 5)).copy_from(&cyi);
    // r_hat = R^-1 y_ref: the reference columns of D21 (the first three inputs).
    let rm = d21.view((0, 0), (3, 3)).into_owned();
    let rmi = rm
        .try_inverse()
        .ok_or("state readout: the reference sizes are singular")?;
    let mut g = DMatrix::zeros(n - k, ny);
    g.view_mut((0, 0), (n - k, 3))
        .copy_from(&(b1.view((k, 0), (n - k, 3)) * rmi));
    Ok(Readout { k, t, g })
}

fn opts(cfg: &Config, ybasis: Basis, xbasis: Basis, backoff: Option<f64>) -> Options {
    let mut o = Options::new(xbasis, ybasis, &cfg.scheduling.rate_bounds);
    o.backoff = backoff;
    o.verbose = std::env::var_os("HSSV_SYNTH_VERBOSE").is_some();
    o.feasibility_backoff = cfg.lyapunov.backoff_objective == "feasibility";
    o
}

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

/// The flyable envelope over the design box (trim authority at most
/// [`sixdof::TRIM_AUTHORITY_FRACTION`], `hssv::vehicle::sixdof::envelope`), tabulated every 5 m/s
/// and at every V breakpoint; for a single-point design, at that point.
pub fn flyable_envelope(
    params: &PlantParams,
    vb: &[f64],
    sb: &[f64],
) -> Result<sixdof::Envelope, String> {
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
    .map_err(|e| e.to_string())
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
) -> Result<BaselineComparison, String> {
    let text = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let data = ControllerData::from_json(&text)?;
    let [p] = data.points.as_slice() else {
        return Err(format!(
            "{} points, not a single-point design",
            data.points.len()
        ));
    };
    // A baseline that measures fewer inputs than the design (a rate-only file against a design
    // with incidence) acts on them as zero columns, as the FMU runtime does.
    let ny = dense_plants
        .first()
        .map_or(data.inputs.len(), |pp| pp.gp.ny);
    if data.inputs.len() > ny {
        return Err(format!(
            "the baseline measures {} inputs, the design's plant offers {ny}",
            data.inputs.len()
        ));
    }
    let pad = |m: &[Vec<f64>]| {
        let d = to_dmatrix(m);
        let mut out = DMatrix::zeros(d.nrows(), ny);
        out.columns_mut(0, d.ncols()).copy_from(&d);
        out
    };
    let k = Controller {
        ak: to_dmatrix(&p.ak0),
        bk: pad(&p.bk),
        ck: to_dmatrix(&p.ck),
        dk: pad(&p.dk),
    };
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
    regional: &[(usize, [f64; 2], Vec<Controller>)],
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

/// The time-varying check of the interpolated LPV closed loop (docs/synthesis.md 3.3 last paragraph,
/// 7.4 iii-e): V and sigma sweep their box as triangle waves at exactly their rate bounds
/// ([`Trajectory::box_triangles`]), the plant is the dense analysis grid's linearizations
/// interpolated multilinearly, the controller is the one the FMU evaluates (the stored grid
/// controllers interpolated, with the rho-dot term when X depends on rho), and d is a seeded
/// multisine of unit RMS on every normalized channel over 0.1-300 rad/s. `||e||_2 / ||d||_2`
/// must not exceed gamma; it is a lower bound of the induced norm along this one trajectory.
fn time_varying_check(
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
        |rho| Ok(interpolate_plant(dense_bps, dense_plants, rho)),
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

/// The basis of X for the given regions: `{1}` for `lyapunov.x = "constant"` (the normative
/// default), the blended Y basis ([`blended_basis`]) for `"affine"`.
pub fn xbasis(cfg: &Config, regions: &[[f64; 2]]) -> Result<Basis, String> {
    match cfg.lyapunov.x.as_str() {
        "constant" => Ok(Basis::constant(2)),
        "affine" => blended_basis(cfg, regions),
        other => Err(format!(
            "lyapunov.x must be \"constant\" or \"affine\", not {other:?}"
        )),
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blend_is_a_c1_partition_of_unity() {
        let regs = [[60.0, 90.0], [70.0, 100.0]];
        for k in 0..=400 {
            let v = 60.0 + 0.1 * k as f64;
            let b = blend(&regs, v);
            let sum: f64 = b.iter().map(|x| x.0).sum();
            let dsum: f64 = b.iter().map(|x| x.1).sum();
            assert!((sum - 1.0).abs() < 1e-14 && dsum.abs() < 1e-14, "V = {v}");
            let h = 1e-6;
            let fd = (blend(&regs, v + h)[0].0 - blend(&regs, v - h)[0].0) / (2.0 * h);
            assert!((fd - b[0].1).abs() < 1e-6, "V = {v}: {fd} vs {}", b[0].1);
        }
        assert_eq!(blend(&regs, 65.0)[0].0, 1.0);
        assert_eq!(blend(&regs, 95.0)[1].0, 1.0);
        // Largest slope 1.5/(b1 - a2) at the overlap midpoint.
        assert!((blend(&regs, 80.0)[0].1 + 1.5 / 20.0).abs() < 1e-14);
    }

    #[test]
    fn the_uncertainty_weight_on_either_side_gives_the_same_channel() {
        // With one weight for all five channels, W on w_Delta or on z_Delta is the same
        // transfer w_Delta -> z_Delta (W I commutes with the plant), open loop and with any
        // controller; the output side only makes the filter states knowable.
        let params = PlantParams::default();
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/envelope.toml"))
                .unwrap();
        let cfg = Config::from_toml(&text).unwrap();
        let mut w_in = cfg.weights.clone();
        w_in.w_delta_shape.as_mut().unwrap().on_output = false;
        let (p_out, p_in) = (
            plant_point(&params, &cfg.weights, 80.0, 0.025).unwrap().gp,
            plant_point(&params, &w_in, 80.0, 0.025).unwrap().gp,
        );
        assert!(cfg.weights.w_delta_shape.as_ref().unwrap().on_output);
        // A static rate feedback closes the loop (actuators driven by the rate states).
        let mut dk = DMatrix::zeros(5, p_in.ny);
        dk[(0, 4)] = 0.3; // delta_e from q
        dk[(2, 5)] = -0.3; // delta_r from r
        dk[(4, 3)] = -0.002; // delta_a from p
        let k = Controller {
            ak: DMatrix::zeros(0, 0),
            bk: DMatrix::zeros(0, p_in.ny),
            ck: DMatrix::zeros(5, 0),
            dk,
        };
        let closed = |g: &GenPlant| {
            let cl = closed_loop(g, &k);
            crate::analysis::Ss {
                b: cl.b.columns(g.nd - 5, 5).into_owned(),
                c: cl.c.rows(8, 5).into_owned(),
                d: cl.d.view((8, g.nd - 5), (5, 5)).into_owned(),
                a: cl.a,
            }
        };
        for w in [1.0, 100.0, 700.0, 5000.0] {
            let (a, b) = (closed(&p_out).freqresp(w), closed(&p_in).freqresp(w));
            let scale = b.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let diff = (a - b).iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(
                scale > 1e-3,
                "w = {w}: the channel is not excited ({scale})"
            );
            assert!(diff <= 1e-9 * scale, "w = {w}: {diff} of {scale}");
        }
    }

    #[test]
    fn generalized_plant_meets_the_rank_conditions() {
        let params = PlantParams::default();
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/default.toml"))
                .unwrap();
        let cfg = Config::from_toml(&text).unwrap();
        // The committed design: the 13-state plant of docs/synthesis.md 4.1.
        let gp13 = plant_point(&params, &cfg.weights, 80.0, 0.03).unwrap().gp;
        assert_eq!(
            (gp13.n(), gp13.nd, gp13.nu, gp13.ne, gp13.ny),
            (13, 11, 5, 13, 6)
        );
        // The tracking design (issue 10).
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/tracking.toml"))
                .unwrap();
        let cfg = Config::from_toml(&text).unwrap();
        let pp = plant_point(&params, &cfg.weights, 80.0, 0.03).unwrap();
        let gp = &pp.gp;
        // States: rate loop 5, actuators 5, ideal model 3, W_p 3, aileron Pade 1, memory
        // coupling 1 (rank 1); d: r_hat 3, gyro noise 3, incidence noise 2, w_Delta 5; e: e_p 3,
        // e_u 5, z_Delta 5, e_inc 2; y: r 3, gyros 3, alpha and beta.
        assert_eq!((gp.n(), gp.nd, gp.nu, gp.ne, gp.ny), (18, 13, 5, 15, 8));
        assert!(gp.d22().iter().all(|v| *v == 0.0));
        let n12 = crate::lpvsyn::normalize(gp).unwrap();
        assert_eq!(n12.plant.ne, 15);
        // The same structure without the options is the 13-state plant of docs/synthesis.md 4.1.
        let mut plain = cfg.weights.clone();
        (plain.ideal_model_omega, plain.incidence, plain.pade_delay) = (None, None, None);
        plain.memory_coupling = false;
        let gp0 = plant_point(&params, &plain, 80.0, 0.03).unwrap().gp;
        assert_eq!(
            (gp0.n(), gp0.nd, gp0.nu, gp0.ne, gp0.ny),
            (13, 11, 5, 13, 6)
        );
        // The rigid-body pitch mode is unstable (docs/model.md 1.7, about +15.5 1/s at 75 m/s).
        let (ap, _) = rate_loop(&pp.lin).unwrap();
        assert!(crate::analysis::spectral_abscissa(&ap) > 5.0);
        assert!(pp.cavity_radius_transom > params.radius);
    }

    /// The Pade block is `(1 - s T/2) / (1 + s T/2)` from the aileron command to the actuator input,
    /// the memory-coupling block reproduces the quasi-steady linearization at DC, and the ideal
    /// model has unit DC gain: each checked against its formula.
    #[test]
    fn the_added_blocks_have_their_transfer_functions() {
        use crate::analysis::Ss;
        let params = PlantParams::default();
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/tracking.toml"))
                .unwrap();
        let cfg = Config::from_toml(&text).unwrap();
        let (v, sigma) = (80.0, 0.02);
        let pp = plant_point(&params, &cfg.weights, v, sigma).unwrap();
        let gp = &pp.gp;
        let tau = params.tau_act;
        let t = cfg.weights.pade_delay.unwrap()[4];
        // The aileron actuator state (index 9) from the aileron command (u index 4) (nothing
        // feeds back into the actuator and Pade states): a5 / u5 = pade(s) / (1 + s tau).
        let n = gp.n();
        let sys = Ss {
            a: gp.a.clone(),
            b: gp.b2().columns(4, 1).into_owned(),
            c: DMatrix::from_fn(1, n, |_, j| if j == 9 { 1.0 } else { 0.0 }),
            d: DMatrix::zeros(1, 1),
        };
        for w in [1.0, 100.0, 1000.0] {
            let s = nalgebra::Complex::new(0.0, w);
            let want = (1.0 - s * t / 2.0) / (1.0 + s * t / 2.0) / (1.0 + s * tau);
            let got = sys.freqresp(w)[(0, 0)];
            assert!(
                (got - want).norm() < 1e-9 * want.norm(),
                "{w}: {got} vs {want}"
            );
        }
        // Memory coupling: at DC the lag state equals W' x_p, so A_f + U W' = A_quasi-steady.
        let qs =
            sixdof::linearize_with_cavity(&params, v, sigma, sixdof::LinearCavity::QuasiSteady)
                .unwrap();
        let (aq, _) = rate_loop(&qs).unwrap();
        let (af, _) = rate_loop(&pp.lin).unwrap();
        let c = MemoryCoupling::new(&af, &aq, params.length / v).unwrap();
        assert_eq!(c.u.ncols(), 1, "the coupling is rank 1 (the roll row)");
        assert!((&af + &c.u * &c.w - &aq).amax() < 1e-9 * aq.amax());
        // dp_dot/dv is several hundred 1/(m s) at sigma = 0.02: the fins' immersion asymmetry.
        assert!(aq[(4, 2)].abs() > 100.0 && af[(4, 2)].abs() < 1.0);
    }

    #[test]
    fn every_basis_term_has_its_derivative() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/tracking.toml"))
                .unwrap();
        let mut cfg = Config::from_toml(&text).unwrap();
        cfg.lyapunov.y_basis = ["1", "V", "sigma", "V*sigma", "V^2", "sigma^2"]
            .map(String::from)
            .to_vec();
        let regions = [[60.0, 90.0], [70.0, 100.0]];
        let b = blended_basis(&cfg, &regions).unwrap();
        assert_eq!(b.names.len(), 12);
        for rho in [[62.0, 0.021], [80.0, 0.0275], [88.0, 0.034]] {
            for (k, f) in b.funcs.iter().enumerate() {
                let (_, d) = f(&rho);
                for j in 0..2 {
                    let h = [0.01, 1e-6][j];
                    let (mut up, mut dn) = (rho, rho);
                    up[j] += h;
                    dn[j] -= h;
                    let fd = (f(&up).0 - f(&dn).0) / (2.0 * h);
                    assert!(
                        (fd - d[j]).abs() <= 1e-6 * (1.0 + d[j].abs()),
                        "{} at {rho:?}, d/d rho_{j}: {} vs finite difference {fd}",
                        b.names[k],
                        d[j]
                    );
                }
            }
        }
        cfg.lyapunov.y_basis = vec!["sigma^3".into()];
        assert!(blended_basis(&cfg, &regions).is_err());
    }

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
