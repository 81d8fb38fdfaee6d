//! `HssvLpvController`: the gridded LPV angle-rate controller (docs/synthesis.md 1.4, 3.3, 4.1) as
//! an FMI 2.0 co-simulation model, variables exactly as docs/interfaces.md 3 names them.
//!
//! The controller itself is [`crate::lpv::runtime`] (interpolation, exact ZOH, mixer, limits,
//! anti-windup, derivatives); this file maps the FMI variables onto it and loads
//! `resources/controller.json` (docs/interfaces.md 5) in [`FmuModel::new`]. The variable table, and
//! with it `modelDescription.xml` and the GUID, does not depend on the data file: a user may drop
//! in another synthesized controller.
//!
//! Value references are written once, in the private module `vr`, which the variable table and
//! [`FmuModel::directional_derivative`] both read; the outputs' are consecutive, in
//! [`PHYSICAL_CHANNELS`] order.
//!
//! Timing (docs/fmi.md 1.7): doStep(t, h) advances the controller state over [t, t + h] with the
//! inputs set before the call held (zero-order hold); afterwards the outputs are
//! `clamp(u_trim(ρ) + mixer·(CK x_K(t+h) + DK y))` with y and ρ the inputs currently set, and they
//! follow every later fmi2SetReal of a reference, of V or of sigma (direct feedthrough, declared in
//! ModelStructure); the measured rates act only through the state ([`FEEDTHROUGH`]).

use super::domain;
use crate::fmi2::{FmuModel, Log, LogCategory, ModelError, ModelInfo, StepError, Variable, field};
use crate::lpv::data::{CONTROLLER_INPUTS, ControllerData, PHYSICAL_CHANNELS};
use crate::lpv::runtime::{Inputs, LpvController, MAX_PARAMS, NU, NY};
use crate::results::Table;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The data file's name inside `resources/`.
pub const DATA_FILE: &str = "controller.json";
/// Start value of the speed input V (m/s): the benchmark's 75 m/s (docs/interfaces.md 3).
pub const DEFAULT_V: f64 = 75.0;
/// Start value of the cavitation-number input (docs/interfaces.md 3).
pub const DEFAULT_SIGMA: f64 = 0.03;
/// DefaultExperiment stop time (s).
pub const DEFAULT_STOP_TIME: f64 = 1.0;
/// DefaultExperiment communication step (s): 1 ms, the closed-loop step of docs/synthesis.md 4.2.
pub const DEFAULT_STEP: f64 = 1e-3;

/// The value references, one per variable (Real unless marked).
mod vr {
    pub const TIME: u32 = 0;
    // Inputs: the references and measured rates (`y[0..6]`, `CONTROLLER_INPUTS` order), the
    // scheduling parameters (`sched`, `SCHEDULING_INPUTS` order) and their rates (`sched_dot`),
    // the incidence measurements (`y[6..8]`, `INCIDENCE_INPUTS` order).
    pub const P_REF: u32 = 1;
    pub const Q_REF: u32 = 2;
    pub const R_REF: u32 = 3;
    pub const P: u32 = 4;
    pub const Q: u32 = 5;
    pub const R: u32 = 6;
    pub const V: u32 = 7;
    pub const SIGMA: u32 = 8;
    pub const V_DOT: u32 = 9;
    pub const SIGMA_DOT: u32 = 10;
    pub const ALPHA: u32 = 11;
    pub const BETA: u32 = 12;
    // Outputs (`out`), `PHYSICAL_CHANNELS` order.
    pub const DELTA_C_PITCH: u32 = 20;
    pub const DELTA_C_YAW: u32 = 21;
    pub const DELTA_F1: u32 = 22;
    pub const DELTA_F2: u32 = 23;
    pub const DELTA_F3: u32 = 24;
    pub const DELTA_F4: u32 = 25;
    // Boolean.
    pub const EXACT_ZOH: u32 = 1;
}
/// The scheduling inputs the FMU offers, in value-reference order (`V`, `sigma`; their rates
/// `V_dot`, `sigma_dot` likewise).
const SCHEDULING_INPUTS: [&str; 2] = ["V", "sigma"];
/// The inputs every output depends on at the same instant (ModelStructure `dependencies`, fixed
/// so that the description and the GUID never depend on the data file, docs/interfaces.md 5): the
/// references through mixer·DK, and V and sigma through the interpolation of u_trim, CK and DK.
///
/// The rule: **the controller is strictly proper from the measurements** p, q, r, alpha, beta
/// (the plant outputs it is connected to), so the loop
/// plant → controller → plant has no algebraic loop. A data file whose |mixer·DK| entry from a
/// measured rate exceeds [`RATE_FEEDTHROUGH_THRESHOLD`] at any grid point is refused by
/// [`load`] (and so by the packager and by a test on `data/controller.json`). DK from the
/// references may be anything (the maneuver source has no inputs). V_dot and sigma_dot act only
/// on the state.
pub const FEEDTHROUGH: &[&str] = &["p_ref", "q_ref", "r_ref", "V", "sigma"];

/// Largest |mixer·DK| entry (rad per rad/s) from a measured rate that still counts as no
/// feedthrough: far above the round-off of a synthesis (about 1e-16) and far below anything
/// physical (1e-12 rad of command for a rate of 1 rad/s).
pub const RATE_FEEDTHROUGH_THRESHOLD: f64 = 1e-12;

/// The positions of the measurements p, q, r, alpha, beta in the controller's input vector
/// ([`crate::lpv::data::MEASURED_INPUTS`]; a rate-only data file has zero alpha and beta columns).
pub const MEASURED_RATES: [usize; 5] = [3, 4, 5, 6, 7];

/// The largest |mixer·DK| entry of `data` over the whole grid from each controller input
/// (`CONTROLLER_INPUTS` order), rad per rad/s.
pub fn feedthrough_by_input(data: &ControllerData) -> [f64; NY] {
    let mut max = [0.0f64; NY];
    for p in &data.points {
        for row in &data.mixer {
            for (k, m) in max.iter_mut().enumerate() {
                let d: f64 = row
                    .iter()
                    .zip(&p.dk)
                    .map(|(mix, dk)| mix * dk.get(k).copied().unwrap_or(0.0))
                    .sum();
                *m = m.max(d.abs());
            }
        }
    }
    max
}

/// Checks the declared structure ([`FEEDTHROUGH`]) against the data: no feedthrough from the
/// measured rates beyond [`RATE_FEEDTHROUGH_THRESHOLD`].
pub fn check_structure(data: &ControllerData) -> Result<(), RateFeedthrough> {
    let max = feedthrough_by_input(data);
    for k in MEASURED_RATES {
        if max[k].is_nan() || max[k] > RATE_FEEDTHROUGH_THRESHOLD {
            return Err(RateFeedthrough {
                measurement: crate::lpv::data::MEASURED_INPUTS[k],
                max: max[k],
            });
        }
    }
    Ok(())
}

/// A data file [`check_structure`] refuses: its controller feeds a measured rate through.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "max |mixer * DK| from the measurement {measurement} is {max:e} rad per rad/s over the grid, above \
     {RATE_FEEDTHROUGH_THRESHOLD:e}: the FMU declares its outputs independent of the measured rates \
     (strictly proper), so a data file with feedthrough from them is refused"
)]
pub struct RateFeedthrough {
    /// The measured rate (`p`, `q` or `r`).
    pub measurement: &'static str,
    /// Its largest `|mixer * DK|` over the grid (rad per rad/s).
    pub max: f64,
}

/// The controller FMU model: the controller with its state, the inputs and the outputs.
///
/// `Clone` and serde make the whole struct an FMU state (the controller tables are serialized as
/// the data file's content, the cached discretization is recomputed).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HssvLpvController {
    ctrl: LpvController,
    /// The data file, for messages.
    source: String,
    /// For each scheduling parameter of the data file: 0 = V, 1 = sigma.
    map: [usize; MAX_PARAMS],
    /// (p_ref, q_ref, r_ref, p, q, r) rad/s, (alpha, beta) rad.
    y: [f64; NY],
    /// (V, sigma).
    sched: [f64; 2],
    /// (V_dot, sigma_dot).
    sched_dot: [f64; 2],
    /// The commands at the current point (rad).
    out: [f64; NU],
    time: f64,
    /// Whether the "outside the flyable envelope" warning has been logged (once per instance).
    #[serde(default)]
    envelope_warned: bool,
}

/// Reads, checks and loads `resources/controller.json`. Every error names the file and what is
/// wrong (unreadable, not UTF-8, hash mismatch, schema version, dimensions, unknown scheduling
/// parameter).
pub fn load(resources: &Path) -> Result<(LpvController, [usize; MAX_PARAMS], String), ModelError> {
    let path = resources.join(DATA_FILE);
    let source = path.display().to_string();
    let refused = |what: &dyn std::fmt::Display| {
        ModelError::Resources(format!("controller data file {source}: {what}"))
    };
    let bytes = std::fs::read(&path).map_err(|e| refused(&format_args!("cannot read it: {e}")))?;
    let text = String::from_utf8(bytes)
        .map_err(|e| refused(&format_args!("not UTF-8 text ({e}); truncated or corrupt?")))?;
    let data = ControllerData::from_json(&text).map_err(|e| refused(&e))?;
    check_structure(&data).map_err(|e| refused(&e))?;
    let mut map = [0; MAX_PARAMS];
    for (j, name) in data.scheduling.names.iter().enumerate() {
        map[j.min(MAX_PARAMS - 1)] =
            SCHEDULING_INPUTS.iter().position(|n| n == name).ok_or_else(|| {
                refused(&format_args!(
                    "scheduling parameter {name:?} is not one of the FMU's inputs {SCHEDULING_INPUTS:?}"
                ))
            })?;
    }
    let names = &data.scheduling.names;
    if let Some(n) = names
        .iter()
        .enumerate()
        .find_map(|(j, n)| names[..j].contains(n).then_some(n))
    {
        return Err(refused(&format_args!(
            "scheduling parameter {n:?} appears twice"
        )));
    }
    let ctrl = LpvController::new(data).map_err(|e| refused(&e))?;
    Ok((ctrl, map, source))
}

impl HssvLpvController {
    /// A controller over the data file in `resources`, every variable at its start value, state 0.
    pub fn from_resources(resources: &Path) -> Result<Self, ModelError> {
        let (ctrl, map, source) = load(resources)?;
        let mut m = HssvLpvController {
            ctrl,
            source,
            map,
            y: [0.0; NY],
            sched: [DEFAULT_V, DEFAULT_SIGMA],
            sched_dot: [0.0; 2],
            out: [0.0; NU],
            time: 0.0,
            envelope_warned: false,
        };
        m.ctrl.set_exact(false);
        m.refresh();
        Ok(m)
    }

    /// The runtime inputs from the FMU inputs.
    pub fn inputs(&self) -> Inputs {
        let mut inp = Inputs {
            y: self.y,
            rho: [0.0; MAX_PARAMS],
            rho_dot: [0.0; MAX_PARAMS],
        };
        for j in 0..self.ctrl.tables().n_params() {
            inp.rho[j] = self.sched[self.map[j]];
            inp.rho_dot[j] = self.sched_dot[self.map[j]];
        }
        inp
    }

    /// The controller runtime (state, tables).
    pub fn controller(&self) -> &LpvController {
        &self.ctrl
    }

    /// The path of the loaded data file.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The commands at the current point, [`PHYSICAL_CHANNELS`] order (rad).
    pub fn outputs(&self) -> [f64; NU] {
        self.out
    }

    /// Logs once when (V, sigma) leaves the flyable envelope recorded in the data file.
    fn check_envelope(&mut self, t: f64, log: &mut dyn Log) {
        if self.envelope_warned {
            return;
        }
        let Some(env) = &self.ctrl.tables().data().envelope else {
            return;
        };
        let [v, sigma] = self.sched;
        if !env.contains(v, sigma) {
            self.envelope_warned = true;
            let bound = env
                .sigma_min_at(v)
                .map_or("no flyable sigma at this speed".to_string(), |s| {
                    format!("flyable for sigma in [{s:.5}, {}]", env.sigma_max)
                });
            log.log(
                LogCategory::Warning,
                &format!(
                    "at t = {t} s the controller is scheduled outside the flyable envelope of its data \
                     file: V = {v} m/s, sigma = {sigma} ({bound}; trim deflections above {} of \
                     delta_max); tracking is not specified there (logged once)",
                    env.trim_authority_fraction
                ),
            );
        }
    }

    fn refresh(&mut self) {
        self.out = self.ctrl.command(&self.inputs()).u;
    }
}

impl FmuModel for HssvLpvController {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "HssvLpvController",
            model_identifier: "HssvLpvController",
            description: "Gridded LPV angle-rate controller of the supercavitating vehicle (induced-L2 design \
                          scheduled on V and sigma), read from resources/controller.json and discretized \
                          exactly (zero-order hold) at the communication step. Outputs absolute deflection \
                          commands = u_trim + mixer * controller output, limited, with anti-windup.",
            version: env!("CARGO_PKG_VERSION"),
            start_time: 0.0,
            stop_time: DEFAULT_STOP_TIME,
            step_size: DEFAULT_STEP,
            provides_directional_derivative: true,
            needs_resources: true,
        }
    }

    fn variables() -> Vec<Variable<Self>> {
        use domain::{ANGLE_MAX, RATE_MAX, SIGMA_MAX, SIGMA_MIN, SPEED_MAX, SPEED_MIN};
        type V = Variable<HssvLpvController>;
        // Angular rates and angles carry their physical domain, V and sigma theirs; V_dot and
        // sigma_dot are clamped to the synthesis rate bounds before use.
        vec![
            V::time(vr::TIME, |m| m.time),
            V::input("p_ref", vr::P_REF, field!(y[0]), 0.0)
                .unit("rad/s")
                .bounds(Some(-RATE_MAX), Some(RATE_MAX))
                .describe("Roll-rate reference, body x axis (c.g.), right wing down positive"),
            V::input("q_ref", vr::Q_REF, field!(y[1]), 0.0)
                .unit("rad/s")
                .bounds(Some(-RATE_MAX), Some(RATE_MAX))
                .describe("Pitch-rate reference, body y axis (c.g.), nose up positive"),
            V::input("r_ref", vr::R_REF, field!(y[2]), 0.0)
                .unit("rad/s")
                .bounds(Some(-RATE_MAX), Some(RATE_MAX))
                .describe("Yaw-rate reference, body z axis (c.g.), nose right positive"),
            V::input("p", vr::P, field!(y[3]), 0.0)
                .unit("rad/s")
                .bounds(Some(-RATE_MAX), Some(RATE_MAX))
                .describe(
                    "Measured roll rate, body x axis (rigid body, c.g.); connect to the plant's p",
                ),
            V::input("q", vr::Q, field!(y[4]), 0.0)
                .unit("rad/s")
                .bounds(Some(-RATE_MAX), Some(RATE_MAX))
                .describe(
                    "Measured pitch rate, body y axis (rigid body, c.g.); connect to the plant's q",
                ),
            V::input("r", vr::R, field!(y[5]), 0.0)
                .unit("rad/s")
                .bounds(Some(-RATE_MAX), Some(RATE_MAX))
                .describe(
                    "Measured yaw rate, body z axis (rigid body, c.g.); connect to the plant's r",
                ),
            V::input("V", vr::V, field!(sched[0]), DEFAULT_V)
                .unit("m/s")
                .bounds(Some(SPEED_MIN), Some(SPEED_MAX))
                .describe(
                    "Scheduling: speed of the c.g. relative to the water (plant output V); clamped to the \
                     gridded envelope of the data file",
                ),
            V::input("sigma", vr::SIGMA, field!(sched[1]), DEFAULT_SIGMA)
                .unit("1")
                .bounds(Some(SIGMA_MIN), Some(SIGMA_MAX))
                .describe(
                    "Scheduling: cavitation number (the plant's sigma input); clamped to the gridded envelope",
                ),
            V::input("V_dot", vr::V_DOT, field!(sched_dot[0]), 0.0)
                .unit("m/s2")
                .describe(
                    "Rate of V (plant output V_dot); used only when the data file has AK_rho_dot, then clamped \
                     to the synthesis rate bound",
                ),
            V::input("sigma_dot", vr::SIGMA_DOT, field!(sched_dot[1]), 0.0)
                .unit("1/s")
                .describe(
                    "Rate of sigma; used only when the data file has AK_rho_dot, then clamped to the synthesis \
                     rate bound",
                ),
            V::input("alpha", vr::ALPHA, field!(y[6]), 0.0)
                .unit("rad")
                .bounds(Some(-ANGLE_MAX), Some(ANGLE_MAX))
                .describe(
                    "Measured angle of attack atan2(w, u) at the c.g. (the vehicle's incidence estimate); \
                     connect to the plant's alpha. Used only when the data file lists it among its inputs",
                ),
            V::input("beta", vr::BETA, field!(y[7]), 0.0)
                .unit("rad")
                .bounds(Some(-ANGLE_MAX), Some(ANGLE_MAX))
                .describe(
                    "Measured sideslip angle atan2(v, u) at the c.g. (the vehicle's incidence estimate); \
                     connect to the plant's beta. Used only when the data file lists it among its inputs",
                ),
            V::output("delta_c_pitch", vr::DELTA_C_PITCH, |m| m.out[0])
                .unit("rad")
                .depends_on(FEEDTHROUGH)
                .describe(
                    "Commanded cavitator pitch deflection (absolute: trim + feedback), body frame, conventions \
                     of docs/model.md 2.3; limited to the data file's limit",
                ),
            V::output("delta_c_yaw", vr::DELTA_C_YAW, |m| m.out[1])
                .unit("rad")
                .depends_on(FEEDTHROUGH)
                .describe(
                    "Commanded cavitator yaw deflection (absolute), body frame, conventions of docs/model.md 2.3; \
                     limited to the data file's limit",
                ),
            V::output("delta_f1", vr::DELTA_F1, |m| m.out[2])
                .unit("rad")
                .depends_on(FEEDTHROUGH)
                .describe(
                    "Commanded deflection of fin 1 (absolute), conventions of docs/model.md 2.4; limited",
                ),
            V::output("delta_f2", vr::DELTA_F2, |m| m.out[3])
                .unit("rad")
                .depends_on(FEEDTHROUGH)
                .describe(
                    "Commanded deflection of fin 2 (absolute), conventions of docs/model.md 2.4; limited",
                ),
            V::output("delta_f3", vr::DELTA_F3, |m| m.out[4])
                .unit("rad")
                .depends_on(FEEDTHROUGH)
                .describe(
                    "Commanded deflection of fin 3 (absolute), conventions of docs/model.md 2.4; limited",
                ),
            V::output("delta_f4", vr::DELTA_F4, |m| m.out[5])
                .unit("rad")
                .depends_on(FEEDTHROUGH)
                .describe(
                    "Commanded deflection of fin 4 (absolute), conventions of docs/model.md 2.4; limited",
                ),
            V::parameter(
                "exact_zoh",
                vr::EXACT_ZOH,
                (|m| m.ctrl.is_exact(), |m, x| m.ctrl.set_exact(x)),
                false,
            )
            .describe(
                "Discretize exactly (zero-order hold, one matrix exponential) at every scheduling point; \
                 false (default): exact at the corners of a sub-cell of the grid (64 per cell and \
                 parameter) and blended multilinearly, within 1e-6 of the exact closed loop",
            ),
        ]
    }

    fn new(resources: Option<&Path>) -> Result<Self, ModelError> {
        match resources {
            Some(dir) => Self::from_resources(dir),
            None => Err(ModelError::Resources(format!(
                "HssvLpvController needs its resources/ directory (with {DATA_FILE}), but none was given"
            ))),
        }
    }

    fn initialize(&mut self, start_time: f64, log: &mut dyn Log) -> Result<(), ModelError> {
        if !start_time.is_finite() {
            return Err(ModelError::invalid(
                "start time",
                format!("start time {start_time} is not finite"),
            ));
        }
        self.ctrl.reset();
        self.time = start_time;
        self.envelope_warned = false;
        self.check_envelope(start_time, log);
        let cmd = self.ctrl.command(&self.inputs());
        for (i, name) in PHYSICAL_CHANNELS.iter().enumerate() {
            if cmd.saturated[i] {
                log.log(
                    LogCategory::Warning,
                    &format!(
                        "at the start point the command {name} = {} rad is beyond its limit (trim {} rad)",
                        cmd.unsaturated[i], cmd.trim[i]
                    ),
                );
            }
        }
        self.out = cmd.u;
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), StepError> {
        self.check_envelope(t, log);
        let inp = self.inputs();
        let cmd = self
            .ctrl
            .step(&inp, h, &mut |m| log.log(LogCategory::Warning, m))
            // Every refusal of the runtime is an Error, none a Discard: the inputs and the step
            // are checked before the state moves, so a refusal means non-finite inputs, a step the
            // zero-order hold cannot take or a non-finite state, none of which a shorter retry
            // from the same point fixes.
            .map_err(|e| StepError::Error(format!("step from t = {t} s over {h} s: {e}")))?;
        self.time = t + h;
        // The command at the new state, formed by the step (what `refresh` computes).
        self.out = cmd.u;
        Ok(())
    }

    fn inputs_changed(&mut self) -> bool {
        self.refresh();
        true
    }

    fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        dv_known: &[f64],
        dv_unknown: &mut [f64],
    ) -> Result<(), ModelError> {
        if unknowns.len() != dv_unknown.len() || knowns.len() != dv_known.len() {
            return Err(ModelError::Request(
                "the seed and result vectors must match the value-reference lists".into(),
            ));
        }
        let jac = self.ctrl.jacobian(&self.inputs());
        let n_params = self.ctrl.tables().n_params();
        for (out, &u) in dv_unknown.iter_mut().zip(unknowns) {
            // The outputs' references are consecutive, in `out` order.
            let i = u
                .checked_sub(vr::DELTA_C_PITCH)
                .map(|i| i as usize)
                .filter(|&i| i < NU)
                .ok_or_else(|| {
                    ModelError::Request(format!("value reference {u} is not an output"))
                })?;
            let mut acc = 0.0;
            for (&k, &dv) in knowns.iter().zip(dv_known) {
                let d = match k {
                    vr::P_REF..=vr::R => jac.dy[i][(k - vr::P_REF) as usize],
                    vr::V | vr::SIGMA => (0..n_params)
                        .find(|&j| self.map[j] == (k - vr::V) as usize)
                        .map_or(0.0, |j| jac.drho[j][i]),
                    vr::V_DOT | vr::SIGMA_DOT => 0.0,
                    vr::ALPHA | vr::BETA => {
                        jac.dy[i][CONTROLLER_INPUTS.len() + (k - vr::ALPHA) as usize]
                    }
                    _ => {
                        return Err(ModelError::Request(format!(
                            "value reference {k} is not an input"
                        )));
                    }
                };
                acc += d * dv;
            }
            *out = acc;
        }
        Ok(())
    }
}

/// Runs the FMU natively through the shell's [`Instance`](crate::fmi2::instance::Instance) with `resources` as its resource
/// directory (the shared native runner, [`crate::fmi2::native`]): start values applied before
/// initialization, inputs held, from the DefaultExperiment's start to `stop_time` with step `step`
/// (defaults where `None`). Returns `time` and the six outputs at the start and after every step:
/// the reference result.
pub fn simulate(
    resources: &Path,
    start: &[(&str, f64)],
    stop_time: Option<f64>,
    step: Option<f64>,
) -> Result<Table, crate::fmi2::native::NativeError> {
    use crate::fmi2::native::{self, Run, Start};
    let start: Vec<(&str, Start)> = start.iter().map(|&(n, v)| (n, Start::Real(v))).collect();
    native::run::<HssvLpvController>(&Run {
        start: &start,
        stop_time,
        step,
        resources: Some(resources),
        ..Run::default()
    })?
    .completed()
}

impl super::Documented for HssvLpvController {
    fn equations_html() -> String {
        include_str!("docs/controller.html").to_string()
    }
}
