//! The design configuration: the TOML file's sections (`synth/config/*.toml`) and their checks.

use super::blend::overlaps;
use crate::analysis::GenPlant;
use crate::error::SynthError;
use crate::lpvsyn::GridPlant;
#[cfg(doc)]
use hssv::vehicle::sixdof;
use serde::{Deserialize, Serialize};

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
    /// without an observer by [`state_readout`](super::state_readout): the rate-loop states read
    /// from the gyros and the incidence estimate, every other state of the generalized plant run
    /// as a replica in the controller). With `"state"`, X may depend on rho (`x = "affine"`) at no cost to the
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
    /// The exponents of that speed scaling, (alpha, beta) \[1\]: the unit is `max (V_ref /
    /// V)^k`. Default 2 on both axes (the same incidence-borne lift at every speed); a smaller
    /// alpha exponent leaves the pitch plane more incidence at high speed. Used only with `V_ref`.
    #[serde(
        default = "square_law",
        rename = "V_exponent",
        skip_serializing_if = "is_square_law"
    )]
    pub v_exponent: [f64; 2],
    /// A factor on `max` against sigma, `[[sigma, factor], ...]` with sigma increasing, linear in
    /// between and constant beyond the ends \[1, 1\]. Empty: 1 everywhere.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub sigma_factor: Vec<[f64; 2]>,
}

impl IncidenceWeights {
    /// The incidence unit at (V, sigma) \[rad\].
    pub fn max_at(&self, v: f64, sigma: f64) -> [f64; 2] {
        let speed = |k: f64| {
            self.v_ref.map_or(1.0, |vr| {
                // powi for the default, so that a design without V_exponent keeps its bits.
                if k == 2.0 {
                    (vr / v).powi(2)
                } else {
                    (vr / v).powf(k)
                }
            })
        };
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
        [
            self.max[0] * speed(self.v_exponent[0]) * factor,
            self.max[1] * speed(self.v_exponent[1]) * factor,
        ]
    }
}

fn square_law() -> [f64; 2] {
    [2.0, 2.0]
}

fn is_square_law(k: &[f64; 2]) -> bool {
    *k == square_law()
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
    pub fn from_toml(text: &str) -> Result<Config, SynthError> {
        let c: Config = toml::from_str(text)?;
        c.validate()?;
        Ok(c)
    }

    fn validate(&self) -> Result<(), SynthError> {
        let inc = |v: &[f64]| v.windows(2).all(|w| w[0] < w[1]) && !v.is_empty();
        if !inc(&self.scheduling.v) || !inc(&self.scheduling.sigma) {
            return Err(SynthError::config(
                "scheduling",
                "scheduling breakpoints must be strictly increasing",
            ));
        }
        if !["coupling", "feasibility"].contains(&self.lyapunov.backoff_objective.as_str()) {
            return Err(SynthError::config(
                "lyapunov.backoff_objective",
                format!(
                    "lyapunov.backoff_objective must be \"coupling\" or \"feasibility\", not {:?}",
                    self.lyapunov.backoff_objective
                ),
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
                return Err(SynthError::config(
                    "weights.incidence",
                    "weights.incidence: max and V_ref must be positive, sigma_factor's sigma strictly \
                     increasing and its factors positive",
                ));
            }
        }
        if self.scheduling.rate_bounds.len() != 2 {
            return Err(SynthError::config(
                "scheduling.rate_bounds",
                "rate_bounds must be [V_dot, sigma_dot]",
            ));
        }
        let r = &self.regions.v;
        if r.is_empty() {
            return Err(SynthError::config("regions.v", "at least one region"));
        }
        for w in r.windows(2) {
            if !(w[1][0] < w[0][1] && w[0][0] < w[1][0] && w[0][1] < w[1][1]) {
                return Err(SynthError::config(
                    "regions.v",
                    format!("regions {:?} and {:?} must overlap in order", w[0], w[1]),
                ));
            }
        }
        for w in r.windows(3) {
            if w[2][0] < w[0][1] {
                return Err(SynthError::config(
                    "regions.v",
                    "overlaps of consecutive regions must not intersect",
                ));
            }
        }
        for (k, o) in overlaps(r).iter().enumerate() {
            let mid = 0.5 * (o.0 + o.1);
            if !self.scheduling.v.iter().any(|v| (v - mid).abs() < 1e-9) {
                return Err(SynthError::config(
                    "regions.v",
                    format!(
                        "overlap {k} [{}, {}] has no V breakpoint at its midpoint {mid} (docs/synthesis.md 3.3)",
                        o.0, o.1
                    ),
                ));
            }
        }
        Ok(())
    }
}
