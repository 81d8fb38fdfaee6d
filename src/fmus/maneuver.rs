//! `HssvManeuver`: the references (and the thrust and sigma schedules) of a closed-loop scenario
//! as outputs of an FMI 2.0 co-simulation FMU, so that tools without system-level connectors
//! (libcosim, Ecos) can fly the closed loop from an SSP whose every connection joins two
//! components (docs/interfaces.md 2, 7).
//!
//! The FMU reads `resources/scenario.toml` with [`Scenario::load`] and builds its signals with
//! [`Scenario::input_table`], the same code `hssv fly` feeds its master from: one interpretation of
//! a scenario. After initialization at t0 the outputs are the signals at t0; after `doStep(t, h)`
//! they are the signals at t + h (steps jump at their breakpoint: the value after the jump applies
//! at the breakpoint itself, as in the master's input table). A communication point within
//! [`SNAP`] of a breakpoint counts as that breakpoint, so importers whose time grid carries
//! round-off (integer nanoseconds, accumulated sums) see the jumps at the same step.
//!
//! A master that steps the maneuver *after* the instances it feeds (Gauss-Seidel order plant,
//! controller, maneuver) hands them the signal at the step's start, held over the step: exactly
//! what `hssv fly` does with its input table. In Jacobi order (every link one step late) the same
//! holds from the second step on.
//!
//! Signals the scenario does not schedule: the references are 0; `thrust` and `sigma` hold the
//! parameters `thrust0` and `sigma0` (defaults: the plant's trim thrust at its default 75 m/s and
//! σ = 0.03, i.e. the plant's input start values).
//!
//! Value references (Real) are written once, in the private module `vr`; the outputs' are
//! consecutive, in [`SIGNALS`] order.

use crate::cosim::input::InputTable;
use crate::fmi2::{FmuModel, Log, ModelError, ModelInfo, StepError, Variable, field};
use crate::scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The scenario file's name inside `resources/`.
pub const SCENARIO_FILE: &str = "scenario.toml";
/// The output signals, in value-reference order (10..14): the signals a scenario may schedule
/// (docs/interfaces.md 6).
pub const SIGNALS: [&str; 5] = {
    let r = crate::lpv::data::REFERENCE_INPUTS;
    [r[0], r[1], r[2], "thrust", "sigma"]
};
/// DefaultExperiment stop time (s): the reference maneuver's (docs/interfaces.md 6).
pub const DEFAULT_STOP_TIME: f64 = 2.5;
/// DefaultExperiment communication step (s).
pub const DEFAULT_STEP: f64 = 1e-3;
/// A communication point this close to a breakpoint (relative to max(1 s, |t|)) is evaluated at
/// the breakpoint.
pub const SNAP: f64 = 1e-9;

/// The value references (Real), one per variable.
mod vr {
    pub const TIME: u32 = 0;
    pub const THRUST0: u32 = 1;
    pub const SIGMA0: u32 = 2;
    // The outputs, in `SIGNALS` order.
    pub const P_REF: u32 = 10;
    pub const Q_REF: u32 = 11;
    pub const R_REF: u32 = 12;
    pub const THRUST: u32 = 13;
    pub const SIGMA: u32 = 14;
}

/// The maneuver FMU model: the scenario's signal table, the two hold parameters and the time.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HssvManeuver {
    /// The scenario's signals (`None` when it schedules none).
    table: Option<InputTable>,
    /// For each of [`SIGNALS`], its column in `table`.
    columns: [Option<usize>; 5],
    /// Thrust when the scenario has no thrust schedule (N).
    thrust0: f64,
    /// Cavitation number when the scenario has no sigma schedule (-).
    sigma0: f64,
    /// The scenario file, for messages.
    source: String,
    time: f64,
    out: [f64; 5],
}

impl HssvManeuver {
    /// A maneuver over the scenario file in `resources` (see [`SCENARIO_FILE`]).
    pub fn from_resources(resources: &Path) -> Result<Self, ModelError> {
        let path = resources.join(SCENARIO_FILE);
        let scenario = Scenario::load(&path).map_err(|e| ModelError::Resources(e.to_string()))?;
        Self::from_scenario(&scenario, path.display().to_string())
    }

    /// A maneuver over `scenario`; `source` names it in messages. Refuses a signal that is none
    /// of [`SIGNALS`].
    pub fn from_scenario(scenario: &Scenario, source: String) -> Result<Self, ModelError> {
        let table = scenario
            .input_table()
            .map_err(|e| ModelError::Resources(e.to_string()))?;
        let mut columns = [None; 5];
        if let Some(t) = &table {
            for (c, name) in t.names().iter().enumerate() {
                let k = SIGNALS.iter().position(|s| s == name).ok_or_else(|| {
                    ModelError::Resources(format!(
                        "scenario {source}: input {name:?} is not one of the maneuver's outputs {SIGNALS:?}"
                    ))
                })?;
                columns[k] = Some(c);
            }
        }
        let trim = super::plant::default_trim_inputs();
        let mut m = HssvManeuver {
            table,
            columns,
            thrust0: trim.thrust,
            sigma0: trim.sigma,
            source,
            time: 0.0,
            out: [0.0; 5],
        };
        m.evaluate();
        Ok(m)
    }

    /// The scenario file the maneuver was read from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The outputs at the current time, [`SIGNALS`] order.
    pub fn outputs(&self) -> [f64; 5] {
        self.out
    }

    /// The time at which the signals are evaluated: `time`, or the breakpoint within [`SNAP`].
    fn evaluation_time(&self) -> f64 {
        let t = self.time;
        let Some(table) = &self.table else {
            return t;
        };
        let times = table.times();
        let i = times.partition_point(|&x| x < t);
        let tol = SNAP * t.abs().max(1.0);
        [i.checked_sub(1), Some(i)]
            .into_iter()
            .flatten()
            .filter_map(|j| times.get(j).copied())
            .filter(|b| (b - t).abs() <= tol)
            .min_by(|a, b| (a - t).abs().total_cmp(&(b - t).abs()))
            .unwrap_or(t)
    }

    fn evaluate(&mut self) {
        let t = self.evaluation_time();
        let held = [0.0, 0.0, 0.0, self.thrust0, self.sigma0];
        for (k, out) in self.out.iter_mut().enumerate() {
            *out = match (&self.table, self.columns[k]) {
                (Some(table), Some(c)) => table.interpolate(c, t),
                _ => held[k],
            };
        }
    }
}

impl FmuModel for HssvManeuver {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "HssvManeuver",
            model_identifier: "HssvManeuver",
            description: "The rate references p_ref, q_ref, r_ref and the thrust and sigma schedules of a \
                          closed-loop scenario (resources/scenario.toml, interpreted as hssv fly does) as \
                          outputs: the source of the closed loop's SSP",
            version: env!("CARGO_PKG_VERSION"),
            start_time: 0.0,
            stop_time: DEFAULT_STOP_TIME,
            step_size: DEFAULT_STEP,
            provides_directional_derivative: false,
            needs_resources: true,
        }
    }

    fn variables() -> Vec<Variable<Self>> {
        type V = Variable<HssvManeuver>;
        let trim = super::plant::default_trim_inputs();
        vec![
            V::time(vr::TIME, |m| m.time),
            V::parameter("thrust0", vr::THRUST0, field!(thrust0), trim.thrust)
                .unit("N")
                .bounds(Some(0.0), None)
                .describe(
                    "Thrust output while the scenario has no thrust schedule; default: the plant's trim \
                     thrust at its default 75 m/s and sigma 0.03 (the plant's thrust start value, COMPUTED)",
                ),
            V::parameter("sigma0", vr::SIGMA0, field!(sigma0), trim.sigma)
                .unit("1")
                .bounds(Some(0.0), None)
                .describe(
                    "Cavitation-number output while the scenario has no sigma schedule; default 0.03, \
                     the plant's sigma start value",
                ),
            V::output("p_ref", vr::P_REF, |m| m.out[0])
                .unit("rad/s")
                .describe(
                    "Roll-rate reference, body x axis (c.g.), right wing down positive; connect to the \
                     controller's p_ref",
                ),
            V::output("q_ref", vr::Q_REF, |m| m.out[1])
                .unit("rad/s")
                .describe(
                    "Pitch-rate reference, body y axis (c.g.), nose up positive; connect to the controller's q_ref",
                ),
            V::output("r_ref", vr::R_REF, |m| m.out[2])
                .unit("rad/s")
                .describe(
                    "Yaw-rate reference, body z axis (c.g.), nose right positive; connect to the controller's r_ref",
                ),
            V::output("thrust", vr::THRUST, |m| m.out[3])
                .unit("N")
                .describe(
                    "Thrust along body x at the c.g. (the scenario's schedule, else thrust0); connect to the \
                     plant's thrust",
                ),
            V::output("sigma", vr::SIGMA, |m| m.out[4])
                .unit("1")
                .describe(
                    "Cavitation number (the scenario's schedule, else sigma0); connect to the plant's and the \
                     controller's sigma",
                ),
        ]
    }

    fn new(resources: Option<&Path>) -> Result<Self, ModelError> {
        match resources {
            Some(dir) => Self::from_resources(dir),
            None => Err(ModelError::Resources(format!(
                "HssvManeuver needs its resources/ directory (with {SCENARIO_FILE}), but none was given"
            ))),
        }
    }

    fn initialize(&mut self, start_time: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        if !start_time.is_finite() {
            return Err(ModelError::invalid(
                "start time",
                format!("start time {start_time} is not finite"),
            ));
        }
        for (name, v) in [("thrust0", self.thrust0), ("sigma0", self.sigma0)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(ModelError::invalid(
                    name,
                    format!("parameter {name} = {v} must be finite and >= 0"),
                ));
            }
        }
        self.time = start_time;
        self.evaluate();
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Log) -> Result<(), StepError> {
        let end = t + h;
        if !end.is_finite() {
            return Err(StepError::Error(format!(
                "step from t = {t} s over {h} s ends at a non-finite time"
            )));
        }
        self.time = end;
        self.evaluate();
        Ok(())
    }
}

/// Runs the FMU natively over the scenario in `resources` from its DefaultExperiment's start to
/// `stop_time` with step `step` (defaults where `None`): `time` and the five outputs at the start
/// and after every step, the reference result.
pub fn simulate(
    resources: &Path,
    stop_time: Option<f64>,
    step: Option<f64>,
) -> Result<crate::results::Table, crate::fmi2::native::NativeError> {
    use crate::fmi2::native::{self, Run};
    native::run::<HssvManeuver>(&Run {
        stop_time,
        step,
        resources: Some(resources),
        ..Run::default()
    })?
    .completed()
}

impl super::Documented for HssvManeuver {
    fn equations_html() -> String {
        include_str!("docs/maneuver.html").to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn maneuver(text: &str) -> HssvManeuver {
        let s: Scenario = toml::from_str(text).unwrap();
        HssvManeuver::from_scenario(&s, "test".into()).unwrap()
    }

    #[test]
    fn signals_follow_the_scenario_table_and_snap_to_breakpoints() {
        let mut m = maneuver(
            "[run]\nstop_time = 1.0\n[inputs.steps]\nq_ref = [[0.1, 0.1], [0.6, 0.0]]\n\
             [inputs.ramps]\nthrust = [[0.0, 100.0], [1.0, 200.0]]\n",
        );
        m.initialize(0.0, &mut crate::fmi2::NoLog).unwrap();
        assert_eq!(m.outputs(), [0.0, 0.0, 0.0, 100.0, m.sigma0]);
        m.time = 0.1 - 1e-12;
        m.evaluate();
        assert_eq!(
            m.out[1], 0.1,
            "just before the breakpoint counts as the breakpoint"
        );
        m.time = 0.35;
        m.evaluate();
        assert_eq!(m.out[1], 0.1);
        assert!((m.out[3] - 135.0).abs() < 1e-9);
        m.time = 0.6;
        m.evaluate();
        assert_eq!(m.out[1], 0.0);
    }

    /// The outputs are the [`SIGNALS`], in their order, at consecutive value references (the
    /// getters read `out` in that order).
    #[test]
    fn outputs_are_the_signals_in_value_reference_order() {
        let outputs: Vec<_> = HssvManeuver::variables()
            .into_iter()
            .filter(|v| v.causality == crate::fmi2::Causality::Output)
            .map(|v| (v.name, v.vr))
            .collect();
        let want: Vec<_> = SIGNALS
            .iter()
            .zip(vr::P_REF..)
            .map(|(&n, r)| (n, r))
            .collect();
        assert_eq!(outputs, want);
        let mut m = maneuver("[run]\nstop_time = 1.0\n");
        m.out = [1.0, 2.0, 3.0, 4.0, 5.0];
        for (k, v) in HssvManeuver::variables()
            .iter()
            .filter(|v| v.causality == crate::fmi2::Causality::Output)
            .enumerate()
        {
            match v.access {
                crate::fmi2::Access::Real { get, .. } => {
                    assert_eq!(get(&m), m.out[k], "{}", v.name)
                }
                _ => panic!("{} is Real", v.name),
            }
        }
    }

    #[test]
    fn unknown_signals_are_refused() {
        let s: Scenario =
            toml::from_str("[run]\nstop_time = 1.0\n[inputs.steps]\nV0 = [[0.1, 1.0]]\n").unwrap();
        let e = HssvManeuver::from_scenario(&s, "x.toml".into()).unwrap_err();
        assert!(matches!(e, ModelError::Resources(_)), "{e:?}");
        let e = e.to_string();
        assert!(e.contains("V0") && e.contains("x.toml"), "{e}");
    }
}
