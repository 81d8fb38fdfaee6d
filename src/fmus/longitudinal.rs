//! `HssvLongitudinal`: the Dzielski-Kurdila benchmark plant (docs/model.md 1) as an FMI 2.0
//! co-simulation model. Variable names are those of docs/interfaces.md 3.
//!
//! The physics is [`crate::vehicle::benchmark`]; this file holds the variable table, the parameter
//! checks and the stepping: classical RK4 at a fixed `internal_step` (default 1e-5 s, the spec's
//! reference simulation), the communication interval split by [`substeps`], and the cavity memory kept
//! in a [`History`] of `[z, θ, w]` with their derivatives, sampled after every internal step and read
//! at `t − τ` (τ = L/V) by cubic Hermite interpolation. The initial history is constant,
//! `x(t) = x(t0)` for `t < t0` (docs/model.md 1.6, normative).
//!
//! All states refer to the cavitator (nose): `z` its depth (Earth frame, down +), `θ` the pitch angle
//! (nose up +), `w` its vertical velocity in body axes (body z, down +), `q` the pitch rate.

use crate::fmi2::{
    Access, FmuModel, Log, LogCategory, ModelError, ModelInfo, StepError, Variable, field,
};
use crate::integrate::{History, rk4_step, substeps};
use crate::vehicle::benchmark::{Benchmark, BenchmarkParams, MAX_ANGLE, Planing};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// DefaultExperiment stop time (s).
///
/// Measured with the defaults (memory on, RK4 at 1e-5 s): the open-loop run from `w0 = 0.1 m/s`
/// first touches the lower cavity wall at 0.2249 s (spec: about 0.23 s), then slaps on the upper wall
/// at 0.345 s, the lower at 0.437 s, the upper at 0.508 s and the lower at 0.564 s with growing
/// amplitude. At 0.6 s, |α| and |θ| have stayed below 0.06 rad, a fifth of the 0.3 rad validity
/// limit [`MAX_ANGLE`], which the run leaves only at about 0.847 s. A longer run mostly shows the
/// growth of an unstable open-loop system (+15.5 1/s) towards the limits of the model.
pub const DEFAULT_STOP_TIME: f64 = 0.6;
/// DefaultExperiment communication step (s).
pub const DEFAULT_STEP: f64 = 1e-3;
/// Default internal RK4 step (s), the spec's reference simulation (docs/model.md 1.7).
pub const DEFAULT_INTERNAL_STEP: f64 = 1e-5;
/// Default initial nose vertical velocity `w0` (m/s): a small perturbation of the trim so that the
/// DefaultExperiment shows the open-loop divergence into tail-slap (docs/model.md 1.7, V11).
pub const DEFAULT_W0: f64 = 0.1;

/// Column names of the rows returned by [`simulate`]: time, then the outputs in table order.
pub const RESULT_COLUMNS: [&str; 9] = [
    "time",
    "z",
    "theta",
    "w",
    "q",
    "alpha",
    "planing_force",
    "immersion",
    "cavity_radius_transom",
];

/// The value references, one per variable (Real unless marked).
mod vr {
    pub const TIME: u32 = 0;
    // Inputs.
    pub const DELTA_F: u32 = 1;
    pub const DELTA_C: u32 = 2;
    // Outputs, in `RESULT_COLUMNS` order.
    pub const Z: u32 = 10;
    pub const THETA: u32 = 11;
    pub const W: u32 = 12;
    pub const Q: u32 = 13;
    pub const ALPHA: u32 = 14;
    pub const PLANING_FORCE: u32 = 15;
    pub const IMMERSION: u32 = 16;
    pub const CAVITY_RADIUS_TRANSOM: u32 = 17;
    // Parameters.
    pub const V: u32 = 20;
    pub const SIGMA: u32 = 21;
    pub const L: u32 = 22;
    pub const R: u32 = 23;
    pub const R_N: u32 = 24;
    pub const N: u32 = 25;
    pub const DENSITY_RATIO: u32 = 26;
    pub const C_X0: u32 = 27;
    pub const RHO: u32 = 28;
    pub const G: u32 = 29;
    pub const Z0: u32 = 30;
    pub const THETA0: u32 = 31;
    pub const W0: u32 = 32;
    pub const Q0: u32 = 33;
    pub const INTERNAL_STEP: u32 = 34;
    pub const PLANING_COEFFICIENT: u32 = 35;
    // Integer.
    pub const CAVITY_VARIANT: u32 = 100;
    // Boolean.
    pub const MEMORY_EFFECT: u32 = 200;
    pub const CAVITY_BUOYANCY: u32 = 201;
}

/// The benchmark plant as an FMU model: parameters, inputs, state, time and cavity history.
///
/// `Clone` and serde give FMU state snapshots; a restored copy continues bit for bit.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HssvLongitudinal {
    /// Parameters as set by the master (checked at initialization).
    params: BenchmarkParams,
    /// Initial state `[z0, θ0, w0, q0]`.
    initial_state: [f64; 4],
    /// Internal RK4 step (s).
    internal_step: f64,
    /// Inputs `[δ_f, δ_c]` (rad).
    input: [f64; 2],
    /// The model with validated parameters (rebuilt at initialization).
    model: Benchmark,
    /// Model time (s).
    time: f64,
    /// State `[z, θ, w, q]` at `time`.
    state: [f64; 4],
    /// `ẋ` at `(time, state, input)`.
    derivative: [f64; 4],
    /// Planing at `(time, state)`.
    planing: Planing,
    /// Past of `[z, θ, w]` and their derivatives, for the memory form.
    history: History,
}

fn finite(name: &str, v: f64) -> Result<(), ModelError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ModelError::invalid(
            name,
            format!("parameter {name} = {v} must be finite"),
        ))
    }
}

impl HssvLongitudinal {
    /// A native instance with the given parameters, initial state `[z0, θ0, w0, q0]` and internal step,
    /// its inputs at the trim of these parameters, initialized at `t = 0`.
    pub fn from_params(
        params: BenchmarkParams,
        initial_state: [f64; 4],
        internal_step: f64,
    ) -> Result<Self, ModelError> {
        let model = Benchmark::new(params.clone())?;
        let input = model.trim()?;
        let mut m = HssvLongitudinal {
            params,
            initial_state,
            internal_step,
            input,
            history: History::new(0.0, &[0.0; 3], &[0.0; 3], &[0.0; 3], 1.0),
            model,
            time: 0.0,
            state: initial_state,
            derivative: [0.0; 4],
            planing: Planing::default(),
        };
        m.initialize(0.0, &mut crate::fmi2::NoLog)?;
        Ok(m)
    }

    /// Model time (s).
    pub fn time(&self) -> f64 {
        self.time
    }

    /// State `[z, θ, w, q]` (nose; m, rad, m/s, rad/s).
    pub fn state(&self) -> [f64; 4] {
        self.state
    }

    /// Sets the inputs `[δ_f, δ_c]` (rad), as the master would between steps.
    pub fn set_input(&mut self, input: [f64; 2]) {
        self.input = input;
    }

    /// The validated model (parameters as of the last initialization).
    pub fn model(&self) -> &Benchmark {
        &self.model
    }

    /// The planing at the current time.
    pub fn planing(&self) -> Planing {
        self.planing
    }

    /// The outputs in the order of [`RESULT_COLUMNS`] (without time): `z, θ, w, q, α, planing force
    /// (N), immersion (m), cavity radius at the transom (m)`.
    pub fn outputs(&self) -> [f64; 8] {
        let [z, theta, w, q] = self.state;
        [
            z,
            theta,
            w,
            q,
            w / self.model.params().v,
            self.planing_force_newton(),
            self.planing.immersion,
            self.model.cavity().r_c,
        ]
    }

    fn planing_force_newton(&self) -> f64 {
        let p = self.model.params();
        p.rho * std::f64::consts::PI * p.r * p.r * self.planing.force
    }

    /// `[z, θ, w](t)` from the history (only read in the memory form).
    fn delayed(model: &Benchmark, history: &History, t: f64) -> [f64; 3] {
        let mut d = [0.0; 3];
        if model.params().memory_effect {
            history.eval(t, &mut d);
        }
        d
    }

    /// Why a state is outside the model's validity, if it is.
    fn invalid(&self, x: &[f64; 4], dx: &[f64; 4]) -> Option<String> {
        if x.iter().chain(dx).any(|v| !v.is_finite()) {
            return Some(format!(
                "the state became non-finite: x = {x:?}, dx/dt = {dx:?}"
            ));
        }
        let alpha = x[2] / self.model.params().v;
        if alpha.abs() > MAX_ANGLE {
            return Some(format!(
                "angle of attack alpha = w/V = {alpha:.4} rad exceeds the small-angle validity limit {MAX_ANGLE} rad"
            ));
        }
        if x[1].abs() > MAX_ANGLE {
            return Some(format!(
                "pitch angle theta = {:.4} rad exceeds the small-angle validity limit {MAX_ANGLE} rad",
                x[1]
            ));
        }
        None
    }

    /// Recomputes `ẋ` and the planing at the current point with the present inputs, and makes the
    /// newest history sample carry that derivative.
    fn refresh_derivative(&mut self) {
        let tau = self.model.params().tau();
        let d = Self::delayed(&self.model, &self.history, self.time - tau);
        let (dx, pl) = self.model.rhs(&self.state, &self.input, &d);
        self.derivative = dx;
        self.planing = pl;
        let [z, theta, w, _] = self.state;
        self.history
            .push(self.time, &[z, theta, w], &[dx[0], dx[1], dx[2]]);
    }

    /// One internal RK4 step from `(t, state)` over `h`. On `Err` nothing has changed.
    fn advance(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), StepError> {
        let (model, history, u) = (&self.model, &self.history, self.input);
        let tau = model.params().tau();
        let mut k1 = Some(self.derivative);
        let mut f = |ts: f64, x: &[f64; 4]| -> [f64; 4] {
            // The first stage is at (t, state): its derivative is already known.
            if let Some(k) = k1.take() {
                return k;
            }
            model.rhs(x, &u, &Self::delayed(model, history, ts - tau)).0
        };
        let x = rk4_step(&mut f, t, &self.state, h);
        let t_new = t + h;
        let (dx, pl) = model.rhs(&x, &u, &Self::delayed(model, history, t_new - tau));
        if let Some(why) = self.invalid(&x, &dx) {
            return Err(StepError::Discard {
                message: format!(
                    "step from t = {t} s to {t_new} s discarded: {why}; the model stays at t = {t} s"
                ),
                time: t,
            });
        }
        let was = self.planing;
        if pl.active() != was.active() || (pl.active() && pl.lower_wall != was.lower_wall) {
            let msg = if pl.active() {
                format!(
                    "t = {t_new:.6} s: planing onset, the transom touches the {} cavity wall",
                    if pl.lower_wall { "lower" } else { "upper" }
                )
            } else {
                format!("t = {t_new:.6} s: planing ends, the transom is back inside the cavity")
            };
            log.log(LogCategory::Events, &msg);
        }
        self.history
            .push(t_new, &[x[0], x[1], x[2]], &[dx[0], dx[1], dx[2]]);
        self.time = t_new;
        self.state = x;
        self.derivative = dx;
        self.planing = pl;
        Ok(())
    }
}

/// Why [`simulate`] or [`simulate_default`] stopped.
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// A communication step that is not finite and positive.
    #[error("communication step {0} must be finite and > 0")]
    Step(f64),
    /// The model refused its start values or initialization.
    #[error(transparent)]
    Model(#[from] crate::fmi2::ModelError),
    /// A step was discarded: the model left its validity domain ([`StepError::Discard`]).
    #[error("{message}")]
    Discard {
        /// What was wrong, naming the quantity.
        message: String,
        /// The time the model reached (s).
        time: f64,
    },
    /// A step failed ([`StepError::Error`]).
    #[error("{0}")]
    Fault(String),
}

/// Runs `model` (already initialized) from its time to `stop_time` with communication step `step`,
/// inputs held, and returns one row per communication point (columns [`RESULT_COLUMNS`]), the first
/// at the start time. Communication points are `t0 + k·step`, as a fixed-step master computes them.
pub fn simulate(
    model: &mut HssvLongitudinal,
    stop_time: f64,
    step: f64,
    log: &mut dyn Log,
) -> Result<Vec<[f64; 9]>, SimulateError> {
    if !(step > 0.0 && step.is_finite()) {
        return Err(SimulateError::Step(step));
    }
    let t0 = model.time();
    let n = ((stop_time - t0) / step).round().max(0.0) as usize;
    let row = |m: &HssvLongitudinal| {
        let mut r = [0.0; 9];
        r[0] = m.time();
        r[1..].copy_from_slice(&m.outputs());
        r
    };
    let mut rows = Vec::with_capacity(n + 1);
    rows.push(row(model));
    for k in 0..n {
        let t = t0 + k as f64 * step;
        let t_next = t0 + (k + 1) as f64 * step;
        model.do_step(t, t_next - t, log).map_err(|e| match e {
            StepError::Discard { message, time } => SimulateError::Discard { message, time },
            StepError::Error(message) => SimulateError::Fault(message),
        })?;
        rows.push(row(model));
    }
    Ok(rows)
}

/// Runs the DefaultExperiment natively (default parameters, trim inputs, `w0` = 0.1 m/s, stop at
/// [`DEFAULT_STOP_TIME`] with step [`DEFAULT_STEP`]) and returns its rows ([`RESULT_COLUMNS`]): the
/// reference result of the FMU.
pub fn simulate_default() -> Result<Vec<[f64; 9]>, SimulateError> {
    let info = HssvLongitudinal::info();
    let mut m = HssvLongitudinal::new(None)?;
    m.initialize(info.start_time, &mut crate::fmi2::NoLog)?;
    simulate(
        &mut m,
        info.stop_time,
        info.step_size,
        &mut crate::fmi2::NoLog,
    )
}

impl FmuModel for HssvLongitudinal {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "HssvLongitudinal",
            model_identifier: "HssvLongitudinal",
            description: "Longitudinal (pitch-plane) Dzielski-Kurdila benchmark of a supercavitating vehicle at \
                          constant speed, reference point the cavitator (nose), with planing at the transom and \
                          optional cavity memory (delay L/V). Open-loop unstable: the DefaultExperiment starts \
                          at the trim with w0 = 0.1 m/s and shows the divergence into tail-slap.",
            version: env!("CARGO_PKG_VERSION"),
            start_time: 0.0,
            // Wall contact at 0.225 s, five alternating slaps by 0.6 s, far from the validity limit
            // (reached at 0.847 s): see DEFAULT_STOP_TIME.
            stop_time: DEFAULT_STOP_TIME,
            step_size: DEFAULT_STEP,
            provides_directional_derivative: false,
            needs_resources: false,
        }
    }

    fn variables() -> Vec<Variable<Self>> {
        use super::domain::DEFLECTION_MAX;
        type V = Variable<HssvLongitudinal>;
        let defaults = BenchmarkParams::default();
        // Input start values: the trim at the default parameters (docs/model.md 1.7, V4). The
        // defaults are valid, so the trim exists; the fallback is never used.
        let trim = Benchmark::new(defaults.clone())
            .and_then(|b| b.trim())
            .unwrap_or([0.0; 2]);
        vec![
            V::time(vr::TIME, |m| m.time),
            V::input("delta_f", vr::DELTA_F, field!(input[0]), trim[0])
                .bounds(Some(-DEFLECTION_MAX), Some(DEFLECTION_MAX))
                .unit("rad")
                .describe(
                    "Fin deflection at the transom (x = L aft of the nose), body frame; positive like a \
                     positive angle of attack (fin force upward, -z). Start value: the level trim at the default \
                     parameters (docs/model.md 1.7)",
                ),
            V::input("delta_c", vr::DELTA_C, field!(input[1]), trim[1])
                .bounds(Some(-DEFLECTION_MAX), Some(DEFLECTION_MAX))
                .unit("rad")
                .describe(
                    "Cavitator deflection at the nose, body frame; positive like a positive angle of attack \
                     (cavitator force upward, -z). Start value: the level trim at the default parameters \
                     (docs/model.md 1.7)",
                ),
            V::output("z", vr::Z, |m| m.state[0])
                .unit("m")
                .describe("Depth of the cavitator (nose), Earth frame, down positive"),
            V::output("theta", vr::THETA, |m| m.state[1])
                .unit("rad")
                .describe("Pitch angle of the body axis, nose up positive"),
            V::output("w", vr::W, |m| m.state[2])
                .unit("m/s")
                .describe("Vertical velocity of the cavitator (nose), body z axis, down positive"),
            V::output("q", vr::Q, |m| m.state[3])
                .unit("rad/s")
                .describe("Pitch rate, body frame, nose up positive"),
            V::output("alpha", vr::ALPHA, |m| m.state[2] / m.model.params().v)
                .unit("rad")
                .describe("Angle of attack at the cavitator (nose), w/V, body frame"),
            V::output("planing_force", vr::PLANING_FORCE, |m| m.planing_force_newton())
                .unit("N")
                .describe(
                    "Planing force at the transom (x = L aft of the nose), body z axis, down positive: \
                     rho*pi*R^2*F_planing (docs/model.md 1.5/1.6); zero inside the cavity",
                ),
            V::output("immersion", vr::IMMERSION, |m| m.planing.immersion)
                .unit("m")
                .describe(
                    "Immersion of the transom into the cavity wall (radial, m); zero inside the cavity",
                ),
            V::output("cavity_radius_transom", vr::CAVITY_RADIUS_TRANSOM, |m| m.model.cavity().r_c)
                .unit("m")
                .describe(
                    "Cavity radius at the transom (x = L aft of the cavitator), Logvinovich profile (docs/model.md 1.4)",
                ),
            V::parameter("V", vr::V, field!(params.v), defaults.v)
                .unit("m/s")
                .describe("Forward speed, constant (body x). RECONSTRUCTED (docs/model.md 1.2)"),
            V::parameter("sigma", vr::SIGMA, field!(params.sigma), defaults.sigma)
                .unit("1")
                .describe(
                    "Cavitation number. RECONSTRUCTED (docs/model.md 1.2). Valid below about 0.0369 (cavity must clear \
                     the body at the transom, docs/model.md 1.4)",
                ),
            V::parameter("L", vr::L, field!(params.l), defaults.l)
                .unit("m")
                .describe("Body length, cavitator (nose) to transom. RECONSTRUCTED (docs/model.md 1.2)"),
            V::parameter("R", vr::R, field!(params.r), defaults.r)
                .unit("m")
                .describe("Body (cylinder) radius. RECONSTRUCTED (docs/model.md 1.2)"),
            V::parameter("R_n", vr::R_N, field!(params.r_n), defaults.r_n)
                .unit("m")
                .describe("Cavitator (disk) radius, at the nose. RECONSTRUCTED (docs/model.md 1.2)"),
            V::parameter("n", vr::N, field!(params.n), defaults.n)
                .unit("1")
                .describe(
                    "Fin effectiveness: fin lift over cavitator lift coefficient. RECONSTRUCTED (docs/model.md 1.2)",
                ),
            V::parameter(
                "density_ratio",
                vr::DENSITY_RATIO,
                field!(params.density_ratio),
                defaults.density_ratio,
            )
            .unit("1")
            .describe(
                "Body density over water density (uniform cone + cylinder body). RECONSTRUCTED (docs/model.md 1.2)",
            ),
            V::parameter("C_x0", vr::C_X0, field!(params.c_x0), defaults.c_x0)
                .unit("1")
                .describe(
                    "Disk drag coefficient at sigma = 0; C_x = C_x0 (1 + sigma). RECONSTRUCTED for the benchmark \
                     (value VERIFIED in third-party code, docs/model.md 1.2)",
                ),
            V::parameter("rho", vr::RHO, field!(params.rho), defaults.rho)
                .unit("kg/m3")
                .describe(
                    "Water density, for the dimensional planing force only (cancels from the normalised \
                     equations). Project decision (docs/model.md 1.2)",
                ),
            V::parameter("g", vr::G, field!(params.g), defaults.g)
                .unit("m/s2")
                .describe(
                    "Gravitational acceleration, acting at the c.g. (17/28 L aft of the nose), Earth z down. \
                     RECONSTRUCTED (docs/model.md 1.2)",
                ),
            V::parameter("z0", vr::Z0, field!(initial_state[0]), 0.0)
                .unit("m")
                .describe("Initial depth of the cavitator (nose), Earth frame, down positive"),
            V::parameter("theta0", vr::THETA0, field!(initial_state[1]), 0.0)
                .unit("rad")
                .describe("Initial pitch angle, nose up positive"),
            V::parameter("w0", vr::W0, field!(initial_state[2]), DEFAULT_W0)
                .unit("m/s")
                .describe(
                    "Initial vertical velocity of the cavitator (nose), body z, down positive. Default 0.1: a \
                     perturbation of the trim that shows the open-loop divergence (docs/model.md 1.7, V11)",
                ),
            V::parameter("q0", vr::Q0, field!(initial_state[3]), 0.0)
                .unit("rad/s")
                .describe("Initial pitch rate, body frame, nose up positive"),
            V::parameter(
                "internal_step",
                vr::INTERNAL_STEP,
                field!(internal_step),
                DEFAULT_INTERNAL_STEP,
            )
            .unit("s")
            .describe(
                "Fixed internal RK4 step; 0 < internal_step <= L/(2V). Default 1e-5 s as in the spec's \
                 reference simulation (docs/model.md 1.7)",
            ),
            V::parameter(
                "planing_coefficient",
                vr::PLANING_COEFFICIENT,
                field!(params.planing_coefficient),
                defaults.planing_coefficient,
            )
            .unit("1")
            .describe(
                "Leading coefficient of the planing force (multiplies rho*pi*R^2*V^2). Default 1. \
                 RECONSTRUCTED (docs/model.md 1.5: the pi and 1/2 factors are uncertain)",
            ),
            V::parameter(
                "cavity_variant",
                vr::CAVITY_VARIANT,
                field!(params.cavity_variant),
                defaults.cavity_variant,
            )
            .bounds(Some(1.0), Some(2.0))
            .describe(
                "Cavity profile at the transom: 1 = K1 = 1 - x/L_c (recommended default), 2 = K1 = \
                 1 - (x - 2 R_n)/L_c (Semenenko offset). The variant is RECONSTRUCTED (docs/model.md 1.4)",
            ),
            V::parameter(
                "memory_effect",
                vr::MEMORY_EFFECT,
                field!(params.memory_effect),
                defaults.memory_effect,
            )
            .describe(
                "Planing immersion against the cavity section formed L/V earlier, centred on the nose's \
                 past depth (docs/model.md 1.6); false: the memoryless benchmark form (1.5). RECONSTRUCTED",
            ),
            V::parameter(
                "cavity_buoyancy",
                vr::CAVITY_BUOYANCY,
                field!(params.cavity_buoyancy),
                defaults.cavity_buoyancy,
            )
            .describe(
                "With memory_effect: the cavity section formed L/V earlier has risen by g (L/V)^2/2 \
                 (buoyant drift, about 2.8 mm at the defaults; docs/model.md 1.6, optional term). RECONSTRUCTED",
            ),
        ]
    }

    fn new(_resources: Option<&Path>) -> Result<Self, ModelError> {
        let mut m = Self::from_params(
            BenchmarkParams::default(),
            [0.0, 0.0, DEFAULT_W0, 0.0],
            DEFAULT_INTERNAL_STEP,
        )?;
        // Every variable at its declared start value (the table is the one source of truth).
        for v in Self::variables() {
            match v.access {
                Access::Real {
                    set: Some(set),
                    start: Some(s),
                    ..
                } => set(&mut m, s),
                Access::Integer {
                    set: Some(set),
                    start: Some(s),
                    ..
                } => set(&mut m, s),
                Access::Boolean {
                    set: Some(set),
                    start: Some(s),
                    ..
                } => set(&mut m, s),
                _ => {}
            }
        }
        m.initialize(0.0, &mut crate::fmi2::NoLog)?;
        Ok(m)
    }

    fn initialize(&mut self, start_time: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        finite("start time", start_time)?;
        let model = Benchmark::new(self.params.clone())?;
        let tau = model.params().tau();
        let dt = self.internal_step;
        if !(dt > 0.0 && dt <= 0.5 * tau) {
            return Err(ModelError::invalid(
                "internal_step",
                format!(
                    "parameter internal_step = {dt} s must be > 0 and <= tau/2 = L/(2V) = {} s",
                    0.5 * tau
                ),
            ));
        }
        for (name, v) in ["z0", "theta0", "w0", "q0"].iter().zip(self.initial_state) {
            finite(name, v)?;
        }
        let x0 = self.initial_state;
        let alpha0 = x0[2] / model.params().v;
        if alpha0.abs() > MAX_ANGLE || x0[1].abs() > MAX_ANGLE {
            return Err(ModelError::invalid(
                "initial state",
                format!(
                    "initial state outside the small-angle validity limit {MAX_ANGLE} rad: w0/V = {alpha0}, theta0 = {}",
                    x0[1]
                ),
            ));
        }
        // Constant initial history x(t) = x(t0) for t < t0 (docs/model.md 1.6, normative). Its
        // first sample's derivative is set by refresh_derivative below.
        let keep = tau + 4.0 * dt;
        self.history = History::new(start_time, &x0[..3], &[0.0; 3], &[0.0; 3], keep);
        self.model = model;
        self.time = start_time;
        self.state = x0;
        self.refresh_derivative();
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), StepError> {
        for (name, v) in [("delta_f", self.input[0]), ("delta_c", self.input[1])] {
            if !v.is_finite() {
                return Err(StepError::Error(format!(
                    "input {name} = {v} is not finite at t = {t} s; the step was refused, the state is unchanged"
                )));
            }
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(StepError::Error(format!(
                "communication step size h = {h} must be finite and > 0"
            )));
        }
        if (t - self.time).abs() > 1e-9 * t.abs().max(1.0) {
            return Err(StepError::Error(format!(
                "do_step from t = {t} s, but the model is at t = {} s",
                self.time
            )));
        }
        // The inputs may have changed since the last step: the derivative at the start uses them.
        self.refresh_derivative();
        for (ti, hi) in substeps(self.time, t + h, self.internal_step) {
            self.advance(ti, hi, log)?;
        }
        Ok(())
    }
}

impl super::Documented for HssvLongitudinal {
    fn equations_html() -> String {
        include_str!("docs/longitudinal.html").to_string()
    }
}

#[cfg(test)]
mod tests {
    //! Reference numbers cite docs/model.md (section / V-number); tolerances are stated per check.
    use super::*;
    use crate::fmi2::{BaseType, Causality, NoLog, Variability, units};
    use std::collections::HashSet;

    /// Counts the Events messages and remembers them.
    #[derive(Default)]
    struct Events(Vec<String>);
    impl Log for Events {
        fn log(&mut self, category: LogCategory, message: &str) {
            assert_eq!(category, LogCategory::Events);
            self.0.push(message.to_string());
        }
    }

    fn fresh() -> HssvLongitudinal {
        HssvLongitudinal::new(None).expect("defaults are valid")
    }

    fn run_to(m: &mut HssvLongitudinal, stop: f64, step: f64) {
        let t0 = m.time();
        let n = ((stop - t0) / step).round() as usize;
        for k in 0..n {
            let t = t0 + k as f64 * step;
            m.do_step(t, t0 + (k + 1) as f64 * step - t, &mut NoLog)
                .expect("step within validity");
        }
    }

    fn bits(m: &HssvLongitudinal) -> Vec<u64> {
        std::iter::once(m.time())
            .chain(m.outputs())
            .map(f64::to_bits)
            .collect()
    }

    /// docs/interfaces.md 3: exactly the normative names (plus time, internal_step and the two
    /// extra RECONSTRUCTED switches), unique value references per base type, units from the unit
    /// table, descriptions everywhere, parameters fixed.
    #[test]
    fn variable_table_matches_the_interface() {
        let vars = HssvLongitudinal::variables();
        let names: Vec<_> = vars.iter().map(|v| v.name).collect();
        let normative = [
            "delta_f",
            "delta_c",
            "z",
            "theta",
            "w",
            "q",
            "alpha",
            "planing_force",
            "immersion",
            "cavity_radius_transom",
            "V",
            "sigma",
            "L",
            "R",
            "R_n",
            "n",
            "density_ratio",
            "C_x0",
            "rho",
            "g",
            "cavity_variant",
            "memory_effect",
            "z0",
            "theta0",
            "w0",
            "q0",
        ];
        for n in normative {
            assert!(names.contains(&n), "missing {n}");
        }
        let extra: Vec<_> = names.iter().filter(|n| !normative.contains(n)).collect();
        assert_eq!(
            extra,
            [
                &"time",
                &"internal_step",
                &"planing_coefficient",
                &"cavity_buoyancy"
            ]
        );
        let mut seen = HashSet::new();
        for v in &vars {
            assert!(
                seen.insert((v.access.base_type(), v.vr)),
                "duplicate vr {} of {}",
                v.vr,
                v.name
            );
            assert!(!v.description.is_empty(), "{} has no description", v.name);
            if let Some(u) = v.unit {
                assert!(
                    units::find(u).is_some(),
                    "unit {u} of {} is not in the unit table",
                    v.name
                );
            }
            match v.causality {
                Causality::Parameter => {
                    assert_eq!(v.variability, Variability::Fixed, "{}", v.name);
                    assert!(v.access.settable() && v.access.has_start(), "{}", v.name);
                }
                Causality::Input => assert!(v.access.settable() && v.access.has_start()),
                Causality::Output => assert!(!v.access.settable() && v.depends_on.is_empty()),
                Causality::Independent => assert_eq!((v.name, v.vr), ("time", 0)),
                c => panic!("unexpected causality {c:?} of {}", v.name),
            }
        }
        let int = vars
            .iter()
            .find(|v| v.name == "cavity_variant")
            .expect("declared");
        assert_eq!(int.access.base_type(), BaseType::Integer);
    }

    /// The outputs are [`RESULT_COLUMNS`] after `time`, in table order at consecutive value
    /// references, and their getters read what [`HssvLongitudinal::outputs`] returns.
    #[test]
    fn outputs_are_the_result_columns() {
        let mut m = fresh();
        run_to(&mut m, 0.35, 1e-3);
        assert!(m.planing().active(), "every output non-trivial");
        let outputs: Vec<_> = HssvLongitudinal::variables()
            .into_iter()
            .filter(|v| v.causality == Causality::Output)
            .collect();
        let names: Vec<_> = outputs.iter().map(|v| v.name).collect();
        assert_eq!(names, RESULT_COLUMNS[1..]);
        for (k, v) in outputs.iter().enumerate() {
            assert_eq!(v.vr, vr::Z + k as u32, "{}", v.name);
            match v.access {
                Access::Real { get, .. } => {
                    assert_eq!(get(&m).to_bits(), m.outputs()[k].to_bits(), "{}", v.name)
                }
                _ => panic!("{} is Real", v.name),
            }
        }
    }

    /// V4 (docs/model.md 1.7): input start values are the trim, δ_f = 0.09933, δ_c = 0.03214 rad;
    /// and `new` applies every start value (w0 = 0.1 m/s).
    #[test]
    fn start_values_are_the_trim() {
        let vars = HssvLongitudinal::variables();
        let start = |name: &str| match vars.iter().find(|v| v.name == name).map(|v| &v.access) {
            Some(Access::Real { start: Some(s), .. }) => *s,
            _ => panic!("{name} has no Real start"),
        };
        assert!((start("delta_f") - 0.09933).abs() < 5e-6);
        assert!((start("delta_c") - 0.03214).abs() < 5e-6);
        let m = fresh();
        assert_eq!(m.input, [start("delta_f"), start("delta_c")]);
        assert_eq!(m.state(), [0.0, 0.0, 0.1, 0.0]);
        assert_eq!(m.internal_step, 1e-5);
        assert!(m.params.memory_effect && m.params.cavity_variant == 1);
        // V6: the cavity radius output at the defaults.
        assert!((m.outputs()[7] - 0.09018).abs() < 5e-6);
    }

    /// Bad parameters are refused at initialization with a message naming them.
    #[test]
    fn initialize_refuses_bad_parameters() {
        type Spoil = fn(&mut HssvLongitudinal);
        let cases: [(&str, Spoil); 8] = [
            ("L", |m| m.params.l = 0.0),
            ("R_n", |m| m.params.r_n = f64::NAN),
            ("density_ratio", |m| m.params.density_ratio = 0.0),
            ("sigma", |m| m.params.sigma = 0.038),
            ("cavity_variant", |m| m.params.cavity_variant = 0),
            ("internal_step", |m| m.internal_step = 0.013),
            ("internal_step", |m| m.internal_step = 0.0),
            ("w0", |m| m.initial_state[2] = f64::INFINITY),
        ];
        for (name, spoil) in cases {
            let mut m = fresh();
            spoil(&mut m);
            let e = m.initialize(0.0, &mut NoLog).expect_err(name);
            assert!(
                matches!(&e, ModelError::Invalid { quantity, .. } if quantity == name),
                "{e:?}"
            );
            assert!(e.to_string().contains(name), "message for {name}: {e}");
        }
        // tau/2 itself is allowed.
        let mut m = fresh();
        m.internal_step = 0.012;
        assert!(m.initialize(0.0, &mut NoLog).is_ok());
    }

    /// A NaN input is an Error naming the input, and the state is untouched.
    #[test]
    fn nan_input_is_an_error_and_leaves_the_state() {
        let mut m = fresh();
        run_to(&mut m, 0.01, 1e-3);
        let before = postcard::to_allocvec(&m).expect("serializable");
        m.set_input([0.1, f64::NAN]);
        match m.do_step(0.01, 1e-3, &mut NoLog) {
            Err(StepError::Error(msg)) => assert!(msg.contains("delta_c"), "{msg}"),
            other => panic!("expected an error, got {other:?}"),
        }
        m.set_input(m.model.trim().expect("trim"));
        assert_eq!(postcard::to_allocvec(&m).expect("serializable"), before);
    }

    /// Leaving the small-angle validity gives Discard at the last good internal step, with the
    /// model consistent there. The memoryless run leaves it near 0.312 s (measured).
    #[test]
    fn leaving_validity_discards_at_the_last_good_step() {
        let mut m = fresh();
        m.params.memory_effect = false;
        m.initialize(0.0, &mut NoLog).expect("valid");
        let mut k = 0;
        let (msg, time) = loop {
            let t = k as f64 * 1e-3;
            match m.do_step(t, 1e-3, &mut NoLog) {
                Ok(()) => k += 1,
                Err(StepError::Discard { message, time }) => break (message, time),
                Err(e) => panic!("unexpected {e:?}"),
            }
            assert!(k < 1000, "never left validity");
        };
        assert!(msg.contains("0.3 rad"), "{msg}");
        assert_eq!(time, m.time());
        assert!((0.30..0.32).contains(&time), "discard at {time}");
        let o = m.outputs();
        assert!(
            o.iter().all(|v| v.is_finite()) && o[1].abs() <= MAX_ANGLE && o[4].abs() <= MAX_ANGLE
        );
        // Consistent: the history ends at the reported time.
        assert_eq!(m.history.newest_time(), time);
    }

    /// V11 (docs/model.md 1.7): the DefaultExperiment diverges, reaches the wall near 0.23 s (tolerance
    /// ±0.01 s; measured 0.2249 s) and then slaps on the lower and upper walls alternately, with growing
    /// amplitude, without leaving validity.
    #[test]
    fn v11_default_experiment_diverges_into_tail_slap() {
        let rows = simulate_default().expect("the DefaultExperiment stays valid");
        let info = HssvLongitudinal::info();
        assert_eq!(rows.len(), 601);
        assert_eq!(rows[600][0], info.stop_time);
        let first = rows
            .iter()
            .find(|r| r[7] > 0.0)
            .expect("the tail reaches the wall");
        assert!(
            (first[0] - 0.23).abs() < 0.01,
            "first wall contact at {} s",
            first[0]
        );
        assert!(
            first[6] < 0.0,
            "first contact on the lower wall pushes the tail up"
        );
        // Contacts: maximal runs of rows with planing, and their wall (sign of the force).
        let mut contacts: Vec<(f64, f64)> = Vec::new(); // (sign, peak |w|)
        let mut prev = false;
        for r in &rows {
            let on = r[7] > 0.0;
            if on && !prev {
                contacts.push((r[6].signum(), 0.0));
            }
            if let Some(c) = contacts.last_mut() {
                c.1 = c.1.max(r[3].abs());
            }
            prev = on;
        }
        assert!(contacts.len() >= 5, "{} contacts", contacts.len());
        for pair in contacts.windows(2) {
            assert_eq!(pair[0].0, -pair[1].0, "walls alternate");
        }
        assert!(
            contacts[4].1 > 1.5 * contacts[0].1,
            "amplitude grows: {contacts:?}"
        );
        let amax = rows.iter().map(|r| r[5].abs()).fold(0.0, f64::max);
        assert!(amax < 0.5 * MAX_ANGLE, "max |alpha| {amax}");
    }

    /// Planing onset and end are logged once per transition, and nothing is logged without planing.
    #[test]
    fn planing_transitions_are_logged_once() {
        let mut m = fresh();
        let mut log = Events::default();
        for k in 0..200 {
            m.do_step(k as f64 * 1e-3, 1e-3, &mut log).expect("valid");
        }
        assert!(log.0.is_empty(), "{:?}", log.0);
        for k in 200..600 {
            m.do_step(k as f64 * 1e-3, 1e-3, &mut log).expect("valid");
        }
        let onsets = log.0.iter().filter(|s| s.contains("onset")).count();
        let ends = log.0.iter().filter(|s| s.contains("ends")).count();
        assert!(
            onsets >= 5 && (onsets == ends || onsets == ends + 1),
            "{:?}",
            log.0
        );
        assert!(
            log.0[0].contains("lower") && log.0[2].contains("upper"),
            "{:?}",
            log.0
        );
    }

    /// Before the first wall contact the memory and memoryless forms give identical trajectories
    /// (the delayed state only enters through planing).
    #[test]
    fn memory_does_not_act_inside_the_cavity() {
        let mut a = fresh();
        let mut b = fresh();
        b.params.memory_effect = false;
        b.initialize(0.0, &mut NoLog).expect("valid");
        run_to(&mut a, 0.2, 1e-3);
        run_to(&mut b, 0.2, 1e-3);
        assert_eq!(bits(&a), bits(&b));
    }

    /// Trim inputs with w0 = 0 keep the vehicle at its equilibrium (1.9 check 2, dynamically).
    #[test]
    fn trim_is_an_equilibrium() {
        let mut m = fresh();
        m.initial_state = [0.0; 4];
        m.initialize(0.0, &mut NoLog).expect("valid");
        run_to(&mut m, 0.3, 1e-3);
        for v in m.state() {
            assert!(v.abs() < 1e-10, "{:?}", m.state());
        }
    }

    /// Step-halving on a smooth interval (no planing, [0, 0.2] s): the RK4 global error falls by
    /// 2^4 = 16 per halving (tolerance ±2), measured against a 1e-5 s reference.
    #[test]
    fn rk4_order_on_a_smooth_interval() {
        let at = |dt: f64| {
            let mut m = fresh();
            m.internal_step = dt;
            m.initialize(0.0, &mut NoLog).expect("valid");
            m.do_step(0.0, 0.2, &mut NoLog).expect("valid");
            assert!(!m.planing().active());
            m.state()
        };
        let reference = at(1e-5);
        let err = |dt| {
            let x = at(dt);
            (0..4)
                .map(|i| (x[i] - reference[i]).abs() / (1e-3 + reference[i].abs()))
                .fold(0.0, f64::max)
        };
        let (e1, e2, e3) = (err(4e-3), err(2e-3), err(1e-3));
        for (r, what) in [(e1 / e2, "4e-3 / 2e-3"), (e2 / e3, "2e-3 / 1e-3")] {
            assert!(
                (r - 16.0).abs() < 2.0,
                "error ratio {what} = {r} (errors {e1:e}, {e2:e}, {e3:e})"
            );
        }
    }

    /// A clone taken mid-run (during tail-slap, with a full history) continues bit for bit.
    #[test]
    fn snapshot_continues_bit_for_bit() {
        let mut m = fresh();
        run_to(&mut m, 0.35, 1e-3);
        assert!(m.planing().active(), "snapshot taken during planing");
        let mut copy = m.clone();
        for k in 350..450 {
            let t = k as f64 * 1e-3;
            m.do_step(t, 1e-3, &mut NoLog).expect("valid");
            copy.do_step(t, 1e-3, &mut NoLog).expect("valid");
            assert_eq!(bits(&m), bits(&copy), "at t = {t}");
        }
        assert_eq!(m.history, copy.history);
    }

    /// The postcard form of the struct restores an instance that continues identically.
    #[test]
    fn postcard_round_trip_continues_identically() {
        let mut m = fresh();
        run_to(&mut m, 0.35, 1e-3);
        let bytes = postcard::to_allocvec(&m).expect("serializable");
        let mut restored: HssvLongitudinal = postcard::from_bytes(&bytes).expect("deserializable");
        assert_eq!(
            postcard::to_allocvec(&restored).expect("serializable"),
            bytes
        );
        run_to(&mut m, 0.45, 1e-3);
        run_to(&mut restored, 0.45, 1e-3);
        assert_eq!(bits(&m), bits(&restored));
        assert_eq!(
            postcard::to_allocvec(&m).expect("ok"),
            postcard::to_allocvec(&restored).expect("ok")
        );
    }

    /// A communication point that does not match the model time is refused.
    #[test]
    fn do_step_checks_the_communication_point() {
        let mut m = fresh();
        assert!(matches!(
            m.do_step(0.5, 1e-3, &mut NoLog),
            Err(StepError::Error(_))
        ));
        assert!(matches!(
            m.do_step(0.0, 0.0, &mut NoLog),
            Err(StepError::Error(_))
        ));
        assert!(m.do_step(0.0, 1e-3, &mut NoLog).is_ok());
    }

    /// V12 (docs/model.md 1.7, smoke test, not a paper value): the LQR with
    /// Q = diag(100, 100, 1, 1), R = diag(10, 10) has closed-loop poles
    /// {−392.5, −51.2, −11.76 ± 11.91j} (tolerance 0.1 1/s), and from w0 = 2.5 m/s, with planing
    /// and memory, it brings the vehicle back to trim within about 0.5 s. The gain comes from
    /// integrating the Riccati equation to steady state; the feedback u = u_trim − K x is applied at
    /// a 1e-4 s communication step.
    #[test]
    fn v12_lqr_smoke_test() {
        use nalgebra::{Matrix2, Matrix4};
        let m0 = fresh();
        let (a, b) = m0.model().linearize();
        let q = Matrix4::from_diagonal(&nalgebra::Vector4::new(100.0, 100.0, 1.0, 1.0));
        let r_inv = Matrix2::from_diagonal_element(0.1);
        let ric =
            |p: &Matrix4<f64>| a.transpose() * p + p * a - p * b * r_inv * b.transpose() * p + q;
        let mut p = Matrix4::zeros();
        let h = 2e-5;
        for _ in 0..200_000 {
            let k1 = ric(&p);
            let k2 = ric(&(p + k1 * (0.5 * h)));
            let k3 = ric(&(p + k2 * (0.5 * h)));
            let k4 = ric(&(p + k3 * h));
            p += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
        }
        assert!(
            ric(&p).norm() < 1e-6 * p.norm(),
            "Riccati residual {}",
            ric(&p).norm()
        );
        let k = r_inv * b.transpose() * p;
        let mut ev: Vec<_> = (a - b * k).complex_eigenvalues().iter().copied().collect();
        ev.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
        let want = [
            (-392.5, 0.0),
            (-51.2, 0.0),
            (-11.76, -11.91),
            (-11.76, 11.91),
        ];
        for (e, w) in ev.iter().zip(want) {
            assert!(
                (e.re - w.0).abs() < 0.1 && (e.im - w.1).abs() < 0.1,
                "poles {ev:?}"
            );
        }
        let mut m = fresh();
        m.initial_state = [0.0, 0.0, 2.5, 0.0];
        m.initialize(0.0, &mut NoLog).expect("valid");
        let trim = m.model().trim().expect("trim");
        let mut planed = false;
        for i in 0..5000 {
            let x = m.state();
            let du = k * nalgebra::Vector4::from(x);
            m.set_input([trim[0] - du[0], trim[1] - du[1]]);
            m.do_step(i as f64 * 1e-4, 1e-4, &mut NoLog)
                .expect("the closed loop stays valid");
            planed |= m.planing().active();
        }
        assert!(planed, "the run starts beyond the planing onset");
        let x = m.state();
        assert!(
            x[0].abs() < 1e-3 && x[1].abs() < 1e-3 && x[2].abs() < 1e-2 && x[3].abs() < 1e-2,
            "state at 0.5 s {x:?}"
        );
    }
}
