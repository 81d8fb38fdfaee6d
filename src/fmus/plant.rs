//! `HssvPlant`: the 6-DOF plant (docs/model.md 2) as an FMI 2.0 co-simulation model
//! (docs/interfaces.md 3).
//!
//! The struct holds the parameters, the inputs, the start-state parameters and, after
//! initialization, the [`Plant`] with its cavity history; `Clone` and serde make the whole instance
//! an FMU state. Value references (unique per base type): Real `time` 0, inputs 1..8, outputs
//! 10..38, parameters 100.., initial-state parameters 150.., calculated parameters 200..;
//! Integer `cavity_variant` 1, `cavitator_model` 2; Boolean `memory_effect` 1, `start_trimmed` 2,
//! `planing_drag` 3, `buoyant_drift` 4.

use super::domain;
use crate::fmi2::{
    Causality, FmuModel, Log, LogCategory, ModelInfo, StepError, Variability, Variable,
};
use crate::vehicle::sixdof::plant::Adaptive;
use crate::vehicle::sixdof::{
    CavitatorModel, CavityVariant, Plant, PlantInputs, PlantOutputs, PlantParams, trim,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Default initial speed `V0` \[m/s\] (the benchmark's 75 m/s, RECONSTRUCTED).
pub const DEFAULT_V0: f64 = 75.0;
/// Default cavitation number input (the benchmark's 0.03, RECONSTRUCTED).
pub const DEFAULT_SIGMA: f64 = 0.03;
/// Default upper bound of the internal step \[s\]: the default communication step, so the adaptive
/// integrator takes one Dormand-Prince step per 1 ms communication step when the error allows (a
/// project choice, issue 11). With `integrator = 2` it is the fixed RK4 step.
pub const DEFAULT_INTERNAL_STEP: f64 = 1e-3;
/// Default relative tolerance of the adaptive integrator's local error estimate \[-\] (a project
/// choice, issue 11: the closed loop stays within 1e-6 of each output's range of the converged
/// fixed-step reference, `tests/closed_loop_accuracy.rs`; measured worst output at 0.15 of that
/// bound on the planing maneuver, against 0.74 at 1e-8).
pub const DEFAULT_TOLERANCE: f64 = 1e-9;
/// Default spacing of the cavity-history samples \[s\] (a project choice, issue 11). The samples
/// come from the integrator's fourth-order continuous extension, with their derivatives, and are
/// interpolated by cubic Hermite polynomials; docs/model.md 1.6 asks for <= 1e-4 s of the
/// benchmark's ring buffer with linear or Hermite interpolation. Measured on the planing maneuver
/// against the converged reference: worst output at 0.15 of the 1e-6-of-range bound with 1e-4 s,
/// 0.17 with 2.5e-4 s, 1.8 (failing) with 5e-4 s; 2.5e-4 s costs 4 samples per 1 ms step, not 10.
pub const DEFAULT_HISTORY_STEP: f64 = 2.5e-4;
/// Domain of `tolerance` \[-\]: from near round-off (below it the error estimate is noise) to
/// 1e-2 (a project choice).
pub const TOLERANCE_RANGE: (f64, f64) = (1e-14, 1e-2);
/// Domain of `history_step` \[s\]: at least 1e-6 s (a 1 ms step then pushes 1000 samples; a
/// smaller spacing only costs), at most 5e-3 s (a fifth of the delay L/V at 75 m/s).
pub const HISTORY_STEP_RANGE: (f64, f64) = (1e-6, 5e-3);
/// `integrator` value of the adaptive Dormand-Prince integrator (the default).
pub const INTEGRATOR_ADAPTIVE: i32 = 1;
/// `integrator` value of the fixed-step RK4 integrator of the first releases.
pub const INTEGRATOR_FIXED_RK4: i32 = 2;

/// The HssvPlant FMU model.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct HssvPlant {
    params: PlantParams,
    inputs: PlantInputs,
    v0: f64,
    start_trimmed: bool,
    internal_step: f64,
    tolerance: f64,
    history_step: f64,
    integrator: i32,
    /// Explicit initial rigid state (used when `start_trimmed` is false).
    x0: [f64; 12],
    time: f64,
    plant: Option<Plant>,
    outputs: PlantOutputs,
    /// (thrust, sigma) the outputs were computed with (the only inputs with direct feedthrough).
    outputs_key: Option<(f64, f64)>,
}

/// The trim inputs at the default `V0` and sigma: the inputs' start values.
pub fn default_trim_inputs() -> PlantInputs {
    trim(&PlantParams::default(), DEFAULT_V0, DEFAULT_SIGMA)
        .map(|t| t.inputs)
        .unwrap_or(PlantInputs {
            delta_c_pitch: 0.0,
            delta_c_yaw: 0.0,
            delta_f: [0.0; 4],
            thrust: 0.0,
            sigma: DEFAULT_SIGMA,
        })
}

type M = HssvPlant;

fn output(
    name: &'static str,
    vr: u32,
    get: fn(&M) -> f64,
    unit: &'static str,
    d: &'static str,
) -> Variable<M> {
    Variable::real(name, vr, Causality::Output, Variability::Continuous, get)
        .unit(unit)
        .describe(d)
}

fn param(
    name: &'static str,
    vr: u32,
    get: fn(&M) -> f64,
    set: fn(&mut M, f64),
    start: f64,
    unit: &'static str,
    d: &'static str,
) -> Variable<M> {
    Variable::real(name, vr, Causality::Parameter, Variability::Fixed, get)
        .real_setter(set, start)
        .unit(unit)
        .describe(d)
}

fn calculated(
    name: &'static str,
    vr: u32,
    get: fn(&M) -> f64,
    unit: &'static str,
    d: &'static str,
) -> Variable<M> {
    Variable::real(
        name,
        vr,
        Causality::CalculatedParameter,
        Variability::Fixed,
        get,
    )
    .unit(unit)
    .describe(d)
}

fn derived(m: &M, f: fn(&crate::vehicle::sixdof::Derived) -> f64) -> f64 {
    m.params.derive().map(|d| f(&d)).unwrap_or(f64::NAN)
}

const SIGMA_DEP: &[&str] = &["sigma"];
const VDOT_DEP: &[&str] = &["thrust", "sigma"];
/// What V_dot depends on at initialization: the actuator states start at the commands.
const INITIAL_VDOT_DEP: &[&str] = &[
    "delta_c_pitch",
    "delta_c_yaw",
    "delta_f1",
    "delta_f2",
    "delta_f3",
    "delta_f4",
    "thrust",
    "sigma",
];

impl HssvPlant {
    fn refresh_outputs(&mut self) -> Result<(), String> {
        self.outputs_key = None;
        if let Some(p) = &self.plant {
            self.outputs = p.outputs_for(&self.inputs).map_err(|e| e.message)?;
            self.outputs_key = Some((self.inputs.thrust, self.inputs.sigma));
        }
        Ok(())
    }
}

impl FmuModel for HssvPlant {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "HssvPlant",
            model_identifier: "HssvPlant",
            description: "6-DOF high-speed supercavitating vehicle (Vanek et al. CEP 2010 style) with the \
                          Logvinovich cavity memory model, fins with immersion, planing, actuator lags",
            version: env!("CARGO_PKG_VERSION"),
            start_time: 0.0,
            stop_time: 0.5,
            step_size: 1e-3,
            provides_directional_derivative: false,
            needs_resources: false,
        }
    }

    fn variables() -> Vec<Variable<Self>> {
        let u0 = default_trim_inputs();
        let p0 = PlantParams::default();
        let mut v = vec![
            Variable::real(
                "time",
                0,
                Causality::Independent,
                Variability::Continuous,
                |m: &M| m.time,
            )
            .unit("s")
            .describe("Simulation time"),
        ];
        // Inputs (start values: the zero-incidence trim at V0 = 75 m/s, sigma = 0.03,
        // docs/interfaces.md 4). Every input carries its physical domain (super::domain):
        // deflections within a quarter turn, thrust in [0, 1e5] N, sigma in [0.001, 0.25] (the
        // shell refuses values outside).
        let inp = |name, vr, get: fn(&M) -> f64, set: fn(&mut M, f64), start, unit, d| {
            let (lo, hi) = match name {
                "thrust" => (domain::THRUST_MIN, domain::THRUST_MAX),
                "sigma" => (domain::SIGMA_MIN, domain::SIGMA_MAX),
                _ => (-domain::DEFLECTION_MAX, domain::DEFLECTION_MAX),
            };
            Variable::real(name, vr, Causality::Input, Variability::Continuous, get)
                .real_setter(set, start)
                .bounds(Some(lo), Some(hi))
                .unit(unit)
                .describe(d)
        };
        v.push(inp("delta_c_pitch", 1, |m| m.inputs.delta_c_pitch, |m, x| m.inputs.delta_c_pitch = x, u0.delta_c_pitch, "rad",
            "Commanded cavitator pitch deflection (positive: cavitator force up, body -z); docs/model.md 2.3"));
        v.push(inp("delta_c_yaw", 2, |m| m.inputs.delta_c_yaw, |m, x| m.inputs.delta_c_yaw = x, u0.delta_c_yaw, "rad",
            "Commanded cavitator yaw deflection (positive: cavitator force toward body -y); docs/model.md 2.3"));
        v.push(inp("delta_f1", 3, |m| m.inputs.delta_f[0], |m, x| m.inputs.delta_f[0] = x, u0.delta_f[0], "rad",
            "Commanded deflection of fin 1 (starboard, roll angle 0); alpha = delta + v_f.n/|v_f|; docs/model.md 2.4"));
        v.push(inp(
            "delta_f2",
            4,
            |m| m.inputs.delta_f[1],
            |m, x| m.inputs.delta_f[1] = x,
            u0.delta_f[1],
            "rad",
            "Commanded deflection of fin 2 (bottom, roll angle 90 deg); docs/model.md 2.4",
        ));
        v.push(inp(
            "delta_f3",
            5,
            |m| m.inputs.delta_f[2],
            |m, x| m.inputs.delta_f[2] = x,
            u0.delta_f[2],
            "rad",
            "Commanded deflection of fin 3 (port, roll angle 180 deg); docs/model.md 2.4",
        ));
        v.push(inp(
            "delta_f4",
            6,
            |m| m.inputs.delta_f[3],
            |m, x| m.inputs.delta_f[3] = x,
            u0.delta_f[3],
            "rad",
            "Commanded deflection of fin 4 (top, roll angle 270 deg); docs/model.md 2.4",
        ));
        v.push(inp(
            "thrust",
            7,
            |m| m.inputs.thrust,
            |m, x| m.inputs.thrust = x,
            u0.thrust,
            "N",
            "Thrust along body +x through the c.g.",
        ));
        v.push(inp("sigma", 8, |m| m.inputs.sigma, |m, x| m.inputs.sigma = x, u0.sigma, "1",
            "Cavitation number of the cavity being formed at the cavitator (sections keep their formation sigma)"));

        // Outputs.
        v.push(output(
            "u",
            10,
            |m| m.outputs.u,
            "m/s",
            "Velocity of the c.g. relative to the water, body x",
        ));
        v.push(output(
            "v",
            11,
            |m| m.outputs.v,
            "m/s",
            "Velocity of the c.g. relative to the water, body y (starboard)",
        ));
        v.push(output(
            "w",
            12,
            |m| m.outputs.w,
            "m/s",
            "Velocity of the c.g. relative to the water, body z (down)",
        ));
        v.push(output(
            "p",
            13,
            |m| m.outputs.p,
            "rad/s",
            "Roll rate, body x",
        ));
        v.push(output(
            "q",
            14,
            |m| m.outputs.q,
            "rad/s",
            "Pitch rate, body y",
        ));
        v.push(output(
            "r",
            15,
            |m| m.outputs.r,
            "rad/s",
            "Yaw rate, body z",
        ));
        v.push(output(
            "x_n",
            16,
            |m| m.outputs.x_n,
            "m",
            "Position of the c.g., Earth North",
        ));
        v.push(output(
            "y_e",
            17,
            |m| m.outputs.y_e,
            "m",
            "Position of the c.g., Earth East",
        ));
        v.push(output(
            "z_d",
            18,
            |m| m.outputs.z_d,
            "m",
            "Position of the c.g., Earth Down (depth change)",
        ));
        v.push(output(
            "phi",
            19,
            |m| m.outputs.phi,
            "rad",
            "Roll angle, 3-2-1 Euler, body relative to Earth",
        ));
        v.push(output(
            "theta",
            20,
            |m| m.outputs.theta,
            "rad",
            "Pitch angle, 3-2-1 Euler (nose up positive)",
        ));
        v.push(output(
            "psi",
            21,
            |m| m.outputs.psi,
            "rad",
            "Heading, 3-2-1 Euler",
        ));
        v.push(output(
            "alpha",
            22,
            |m| m.outputs.alpha,
            "rad",
            "Angle of attack atan2(w, u) at the c.g.",
        ));
        v.push(output(
            "beta",
            23,
            |m| m.outputs.beta,
            "rad",
            "Sideslip atan2(v, u) at the c.g.",
        ));
        v.push(output(
            "V",
            24,
            |m| m.outputs.speed,
            "m/s",
            "Speed |v_B| of the c.g. relative to the water",
        ));
        v.push(
            output(
                "V_dot",
                25,
                |m| m.outputs.speed_dot,
                "m/s2",
                "Rate of change of V, from the state derivatives",
            )
            .depends_on(VDOT_DEP),
        );
        v.push(output("planing_force", 26, |m| m.outputs.planing_force, "N",
            "Magnitude of the radial planing force at the transom (body y-z plane); 0 inside the cavity")
            .depends_on(SIGMA_DEP));
        v.push(
            output(
                "fin_immersion1",
                27,
                |m| m.outputs.fin_immersion[0],
                "1",
                "Relative wetted span of fin 1 (starboard)",
            )
            .depends_on(SIGMA_DEP),
        );
        v.push(
            output(
                "fin_immersion2",
                28,
                |m| m.outputs.fin_immersion[1],
                "1",
                "Relative wetted span of fin 2 (bottom)",
            )
            .depends_on(SIGMA_DEP),
        );
        v.push(
            output(
                "fin_immersion3",
                29,
                |m| m.outputs.fin_immersion[2],
                "1",
                "Relative wetted span of fin 3 (port)",
            )
            .depends_on(SIGMA_DEP),
        );
        v.push(
            output(
                "fin_immersion4",
                30,
                |m| m.outputs.fin_immersion[3],
                "1",
                "Relative wetted span of fin 4 (top)",
            )
            .depends_on(SIGMA_DEP),
        );
        v.push(output("cavity_radius_transom", 31, |m| m.outputs.cavity_radius_transom, "m",
            "Radius of the cavity section at the transom (L aft of the cavitator), formation sigma")
            .depends_on(SIGMA_DEP));
        v.push(output("transom_offset", 32, |m| m.outputs.transom_offset, "m",
            "Distance |d_t| from the body axis at the transom to the cavity-section centre (body y-z plane)")
            .depends_on(SIGMA_DEP));
        v.push(output(
            "delta_c_pitch_act",
            33,
            |m| m.outputs.applied[0],
            "rad",
            "Applied cavitator pitch deflection (lag and limit)",
        ));
        v.push(output(
            "delta_c_yaw_act",
            34,
            |m| m.outputs.applied[1],
            "rad",
            "Applied cavitator yaw deflection (lag and limit)",
        ));
        v.push(output(
            "delta_f1_act",
            35,
            |m| m.outputs.applied[2],
            "rad",
            "Applied deflection of fin 1 (lag and limit)",
        ));
        v.push(output(
            "delta_f2_act",
            36,
            |m| m.outputs.applied[3],
            "rad",
            "Applied deflection of fin 2 (lag and limit)",
        ));
        v.push(output(
            "delta_f3_act",
            37,
            |m| m.outputs.applied[4],
            "rad",
            "Applied deflection of fin 3 (lag and limit)",
        ));
        v.push(output(
            "delta_f4_act",
            38,
            |m| m.outputs.applied[5],
            "rad",
            "Applied deflection of fin 4 (lag and limit)",
        ));

        // Parameters (defaults and provenance: docs/model.md 1.2, 2.2-2.7).
        v.push(param(
            "rho",
            100,
            |m| m.params.rho,
            |m, x| m.params.rho = x,
            p0.rho,
            "kg/m3",
            "Water density; project decision (the benchmark is normalised)",
        ));
        v.push(param(
            "g",
            101,
            |m| m.params.g,
            |m, x| m.params.g = x,
            p0.g,
            "m/s2",
            "Gravity; RECONSTRUCTED (benchmark)",
        ));
        v.push(param(
            "L",
            102,
            |m| m.params.length,
            |m, x| m.params.length = x,
            p0.length,
            "m",
            "Body length, cavitator to transom; RECONSTRUCTED (benchmark)",
        ));
        v.push(param(
            "R",
            103,
            |m| m.params.radius,
            |m, x| m.params.radius = x,
            p0.radius,
            "m",
            "Body (cylinder) radius; RECONSTRUCTED (benchmark)",
        ));
        v.push(param(
            "R_n",
            104,
            |m| m.params.cavitator_radius,
            |m, x| m.params.cavitator_radius = x,
            p0.cavitator_radius,
            "m",
            "Cavitator disk radius; RECONSTRUCTED (benchmark)",
        ));
        v.push(param(
            "span",
            105,
            |m| m.params.fin_span,
            |m, x| m.params.fin_span = x,
            p0.fin_span,
            "m",
            "Fin span from the body surface; NOT RECOVERED, arbitrary default 2R",
        ));
        v.push(param("chord", 106, |m| m.params.fin_chord, |m, x| m.params.fin_chord = x, p0.fin_chord, "m",
            "Fin chord; NOT RECOVERED, arbitrary default R (absorbed by the lift-slope calibration)"));
        v.push(param(
            "density_ratio",
            107,
            |m| m.params.density_ratio,
            |m, x| m.params.density_ratio = x,
            p0.density_ratio,
            "1",
            "Body density over water density; RECONSTRUCTED (benchmark)",
        ));
        v.push(param("calibration_sigma", 108, |m| m.params.calibration_sigma, |m, x| m.params.calibration_sigma = x,
            p0.calibration_sigma, "1", "Cavitation number of the fin lift-slope calibration (docs/model.md 2.4); the sigma input never changes it"));
        v.push(param(
            "mass_scale",
            109,
            |m| m.params.mass_scale,
            |m, x| m.params.mass_scale = x,
            p0.mass_scale,
            "1",
            "Multiplier on the cone+cylinder mass",
        ));
        v.push(param(
            "inertia_scale",
            110,
            |m| m.params.inertia_scale,
            |m, x| m.params.inertia_scale = x,
            p0.inertia_scale,
            "1",
            "Multiplier on the cone+cylinder moments of inertia",
        ));
        v.push(param(
            "C_x0",
            111,
            |m| m.params.c_x0,
            |m, x| m.params.c_x0 = x,
            p0.c_x0,
            "1",
            "Disk drag coefficient at sigma = 0; RECONSTRUCTED (benchmark)",
        ));
        v.push(param("fin_effectiveness", 112, |m| m.params.fin_effectiveness, |m, x| m.params.fin_effectiveness = x,
            p0.fin_effectiveness, "1", "Benchmark fin effectiveness n from which the fin lift slope is calibrated; RECONSTRUCTED"));
        v.push(param(
            "sweep",
            113,
            |m| m.params.fin_sweep,
            |m, x| m.params.fin_sweep = x,
            p0.fin_sweep,
            "rad",
            "Fin sweepback angle; NOT RECOVERED (the calibration absorbs cos sweep)",
        ));
        v.push(param("C_D0_f", 114, |m| m.params.fin_drag_coefficient, |m, x| m.params.fin_drag_coefficient = x,
            p0.fin_drag_coefficient, "1", "Fin profile drag coefficient; NOT RECOVERED, default 0 (non-zero breaks the benchmark collapse)"));
        v.push(param(
            "planing_coefficient",
            115,
            |m| m.params.planing_coefficient,
            |m, x| m.params.planing_coefficient = x,
            p0.planing_coefficient,
            "1",
            "Leading coefficient of the planing force rho pi R^2 V^2 [..]; RECONSTRUCTED",
        ));
        v.push(param(
            "tau_act",
            116,
            |m| m.params.tau_act,
            |m, x| m.params.tau_act = x,
            p0.tau_act,
            "s",
            "Time constant of every actuator's first-order lag",
        ));
        v.push(param(
            "delta_max",
            117,
            |m| m.params.delta_max,
            |m, x| m.params.delta_max = x,
            p0.delta_max,
            "rad",
            "Position limit of every deflection (symmetric)",
        ));
        v.push(param(
            "history_span",
            118,
            |m| m.params.history_span,
            |m, x| m.params.history_span = x,
            p0.history_span,
            "s",
            "Length of the cavitator path kept for the cavity memory",
        ));
        v.push(param(
            "V0",
            119,
            |m| m.v0,
            |m, x| m.v0 = x,
            DEFAULT_V0,
            "m/s",
            "Initial speed of the trimmed start (start_trimmed)",
        ));
        v.push(param(
            "internal_step",
            120,
            |m| m.internal_step,
            |m, x| m.internal_step = x,
            DEFAULT_INTERNAL_STEP,
            "s",
            "Upper bound of the internal integration step (integrator 1); the fixed RK4 step and cavity history \
             sampling step (integrator 2)",
        ));
        v.push(param(
            "tolerance",
            121,
            |m| m.tolerance,
            |m, x| m.tolerance = x,
            DEFAULT_TOLERANCE,
            "1",
            "Relative tolerance of the adaptive integrator's local error estimate (integrator 1)",
        )
        .bounds(Some(TOLERANCE_RANGE.0), Some(TOLERANCE_RANGE.1)));
        v.push(param(
            "history_step",
            122,
            |m| m.history_step,
            |m, x| m.history_step = x,
            DEFAULT_HISTORY_STEP,
            "s",
            "Spacing of the cavity-history samples, independent of the integration step (integrator 1)",
        )
        .bounds(Some(HISTORY_STEP_RANGE.0), Some(HISTORY_STEP_RANGE.1)));
        const X0_NAMES: [(&str, &str, &str); 12] = [
            (
                "u_0",
                "m/s",
                "Initial body x velocity of the c.g. (start_trimmed = false)",
            ),
            (
                "v_0",
                "m/s",
                "Initial body y velocity of the c.g. (start_trimmed = false)",
            ),
            (
                "w_0",
                "m/s",
                "Initial body z velocity of the c.g. (start_trimmed = false)",
            ),
            ("p_0", "rad/s", "Initial roll rate (start_trimmed = false)"),
            ("q_0", "rad/s", "Initial pitch rate (start_trimmed = false)"),
            ("r_0", "rad/s", "Initial yaw rate (start_trimmed = false)"),
            (
                "x_n_0",
                "m",
                "Initial North position of the c.g. (start_trimmed = false)",
            ),
            (
                "y_e_0",
                "m",
                "Initial East position of the c.g. (start_trimmed = false)",
            ),
            (
                "z_d_0",
                "m",
                "Initial Down position of the c.g. (start_trimmed = false)",
            ),
            ("phi_0", "rad", "Initial roll angle (start_trimmed = false)"),
            (
                "theta_0",
                "rad",
                "Initial pitch angle (start_trimmed = false)",
            ),
            ("psi_0", "rad", "Initial heading (start_trimmed = false)"),
        ];
        let x0_get: [fn(&M) -> f64; 12] = [
            |m| m.x0[0],
            |m| m.x0[1],
            |m| m.x0[2],
            |m| m.x0[3],
            |m| m.x0[4],
            |m| m.x0[5],
            |m| m.x0[6],
            |m| m.x0[7],
            |m| m.x0[8],
            |m| m.x0[9],
            |m| m.x0[10],
            |m| m.x0[11],
        ];
        let x0_set: [fn(&mut M, f64); 12] = [
            |m, x| m.x0[0] = x,
            |m, x| m.x0[1] = x,
            |m, x| m.x0[2] = x,
            |m, x| m.x0[3] = x,
            |m, x| m.x0[4] = x,
            |m, x| m.x0[5] = x,
            |m, x| m.x0[6] = x,
            |m, x| m.x0[7] = x,
            |m, x| m.x0[8] = x,
            |m, x| m.x0[9] = x,
            |m, x| m.x0[10] = x,
            |m, x| m.x0[11] = x,
        ];
        for (k, (name, unit, d)) in X0_NAMES.iter().enumerate() {
            let start = if k == 0 { DEFAULT_V0 } else { 0.0 };
            v.push(param(
                name,
                150 + k as u32,
                x0_get[k],
                x0_set[k],
                start,
                unit,
                d,
            ));
        }
        // Calculated parameters (COMPUTED from the geometry, docs/model.md 1.2, 2.4).
        v.push(calculated(
            "mass",
            200,
            |m| derived(m, |d| d.mass),
            "kg",
            "Mass of the cone+cylinder body times mass_scale",
        ));
        v.push(calculated(
            "x_g",
            201,
            |m| derived(m, |d| d.x_g),
            "m",
            "Centre of gravity aft of the cavitator, (17/28) L",
        ));
        v.push(calculated(
            "I_xx",
            202,
            |m| derived(m, |d| d.i_xx),
            "kg.m2",
            "Roll moment of inertia about the c.g.",
        ));
        v.push(calculated(
            "I_cg",
            203,
            |m| derived(m, |d| d.i_cg),
            "kg.m2",
            "Pitch = yaw moment of inertia about the c.g.",
        ));
        v.push(calculated(
            "fin_lift_slope",
            204,
            |m| derived(m, |d| d.fin_lift_slope_cos_sweep),
            "1/rad",
            "Calibrated fin lift slope C_La,f cos(sweep) (docs/model.md 2.4)",
        ));

        // Integer and Boolean parameters.
        v.push(Variable::integer("cavity_variant", 1, Causality::Parameter, Variability::Fixed, |m: &M| {
            match m.params.cavity_variant { CavityVariant::Variant1 => 1, CavityVariant::Variant2 => 2 }
        })
        .integer_setter(|m, x| m.params.cavity_variant = if x == 2 { CavityVariant::Variant2 } else { CavityVariant::Variant1 }, 1)
        .bounds(Some(1.0), Some(2.0))
        .describe("Cavity profile K1 form: 1 = 1 - x/L_c (default), 2 = 1 - (x - 2 R_n)/L_c; docs/model.md 1.4, RECONSTRUCTED"));
        v.push(
            Variable::integer(
                "cavitator_model",
                2,
                Causality::Parameter,
                Variability::Fixed,
                |m: &M| match m.params.cavitator_model {
                    CavitatorModel::BenchmarkLift => 1,
                    CavitatorModel::DiskNormal => 2,
                },
            )
            .integer_setter(
                |m, x| {
                    m.params.cavitator_model = if x == 2 {
                        CavitatorModel::DiskNormal
                    } else {
                        CavitatorModel::BenchmarkLift
                    }
                },
                1,
            )
            .bounds(Some(1.0), Some(2.0))
            .describe(
                "Cavitator force model: 1 benchmark_lift (default), 2 disk_normal; docs/model.md 2.3",
            ),
        );
        v.push(
            Variable::integer(
                "integrator",
                3,
                Causality::Parameter,
                Variability::Fixed,
                |m: &M| m.integrator,
            )
            .integer_setter(|m, x| m.integrator = x, INTEGRATOR_ADAPTIVE)
            .bounds(Some(1.0), Some(2.0))
            .describe(
                "Plant integrator: 1 adaptive Dormand-Prince 5(4) with located kinks (default), 2 fixed-step RK4 at internal_step",
            ),
        );
        v.push(Variable::boolean("memory_effect", 1, Causality::Parameter, Variability::Fixed, |m: &M| m.params.memory_effect)
            .boolean_setter(|m, x| m.params.memory_effect = x, true)
            .describe("Cavity memory on (sections centred where the cavitator passed) or a straight tube along -v_c"));
        v.push(Variable::boolean("start_trimmed", 2, Causality::Parameter, Variability::Fixed, |m: &M| m.start_trimmed)
            .boolean_setter(|m, x| m.start_trimmed = x, true)
            .describe("Start at the zero-incidence level trim at V0 and the start sigma (else from the *_0 parameters)"));
        v.push(
            Variable::boolean(
                "planing_drag",
                3,
                Causality::Parameter,
                Variability::Fixed,
                |m: &M| m.params.planing_drag,
            )
            .boolean_setter(|m, x| m.params.planing_drag = x, false)
            .describe(
                "Optional planing drag along body -x at the transom; RECONSTRUCTED, default off",
            ),
        );
        v.push(Variable::boolean("buoyant_drift", 4, Causality::Parameter, Variability::Fixed, |m: &M| m.params.buoyant_drift)
            .boolean_setter(|m, x| m.params.buoyant_drift = x, false)
            .describe("Optional buoyant rise g tau^2/2 of the cavity sections; RECONSTRUCTED, default off"));
        // InitialUnknowns (docs/fmi.md 2.5): at initialization the actuator states start at the
        // clamped commanded deflections, so each applied deflection depends on its command and
        // V_dot (from the state derivatives, with the fin and cavitator forces) on all of them,
        // thrust and sigma; with start_trimmed the rigid-body state is the trim at the t0 value of
        // sigma.
        for var in &mut v {
            if var.causality != Causality::Output {
                continue;
            }
            var.initial_depends_on = Some(match var.name {
                "delta_c_pitch_act" => &["delta_c_pitch"],
                "delta_c_yaw_act" => &["delta_c_yaw"],
                "delta_f1_act" => &["delta_f1"],
                "delta_f2_act" => &["delta_f2"],
                "delta_f3_act" => &["delta_f3"],
                "delta_f4_act" => &["delta_f4"],
                "V_dot" => INITIAL_VDOT_DEP,
                _ => SIGMA_DEP,
            });
        }
        v
    }

    fn new(_resources: Option<&Path>) -> Result<Self, String> {
        let inputs = default_trim_inputs();
        let mut x0 = [0.0; 12];
        x0[0] = DEFAULT_V0;
        let mut m = HssvPlant {
            params: PlantParams::default(),
            inputs,
            v0: DEFAULT_V0,
            start_trimmed: true,
            internal_step: DEFAULT_INTERNAL_STEP,
            tolerance: DEFAULT_TOLERANCE,
            history_step: DEFAULT_HISTORY_STEP,
            integrator: INTEGRATOR_ADAPTIVE,
            x0,
            time: 0.0,
            plant: None,
            outputs: PlantOutputs::default(),
            outputs_key: None,
        };
        // Outputs before initialization: those of the default trimmed start.
        if let Ok(p) = Plant::new(m.params.clone(), 0.0, &x0, &inputs) {
            m.outputs = p.outputs().unwrap_or_default();
        }
        Ok(m)
    }

    fn initialize(&mut self, start_time: f64, log: &mut dyn Log) -> Result<(), String> {
        self.params.validate().map_err(|e| e.message)?;
        if !(self.internal_step.is_finite() && self.internal_step > 0.0) {
            return Err(format!(
                "parameter internal_step must be > 0, got {}",
                self.internal_step
            ));
        }
        let (tl, th) = TOLERANCE_RANGE;
        if !(self.tolerance >= tl && self.tolerance <= th) {
            return Err(format!(
                "parameter tolerance must be in [{tl:e}, {th:e}], got {}",
                self.tolerance
            ));
        }
        let (hl, hh) = HISTORY_STEP_RANGE;
        if !(self.history_step >= hl && self.history_step <= hh) {
            return Err(format!(
                "parameter history_step must be in [{hl:e}, {hh:e}] s, got {}",
                self.history_step
            ));
        }
        if !matches!(self.integrator, INTEGRATOR_ADAPTIVE | INTEGRATOR_FIXED_RK4) {
            return Err(format!(
                "parameter integrator must be {INTEGRATOR_ADAPTIVE} (adaptive) or {INTEGRATOR_FIXED_RK4} (fixed RK4), got {}",
                self.integrator
            ));
        }
        let x0 = if self.start_trimmed {
            let t = trim(&self.params, self.v0, self.inputs.sigma)
                .map_err(|e| format!("start_trimmed: {}", e.message))?;
            let dmax = t
                .inputs
                .deflections()
                .iter()
                .fold(0.0f64, |m, d| m.max(d.abs()));
            if dmax > self.params.delta_max {
                log.log(
                    LogCategory::Warning,
                    &format!(
                        "the trim at V0 = {} needs a deflection of {dmax} rad, beyond delta_max",
                        self.v0
                    ),
                );
            }
            t.state
        } else {
            self.x0
        };
        let plant = Plant::new(self.params.clone(), start_time, &x0, &self.inputs)
            .map_err(|e| e.message)?;
        self.time = start_time;
        self.plant = Some(plant);
        self.refresh_outputs()
    }

    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), StepError> {
        let Some(plant) = self.plant.as_mut() else {
            return Err(StepError::Error("do_step before initialization".into()));
        };
        let was_planing = self.outputs.planing_force > 0.0;
        let r = if self.integrator == INTEGRATOR_FIXED_RK4 {
            plant.step(t, h, &self.inputs, self.internal_step)
        } else {
            let settings = Adaptive {
                max_step: self.internal_step,
                tolerance: self.tolerance,
                history_step: self.history_step,
            };
            plant.step_adaptive(t, h, &self.inputs, &settings)
        };
        self.time = plant.time();
        if let Err(e) = r {
            let time = plant.time();
            // Keep the outputs consistent with the state reached (the last valid internal step).
            if let Ok(o) = plant.outputs() {
                self.outputs = o;
            }
            return Err(if e.quantity == "time" {
                StepError::Error(e.message)
            } else {
                StepError::Discard {
                    message: e.message,
                    time,
                }
            });
        }
        match plant.outputs_for(&self.inputs) {
            Ok(o) => {
                self.outputs = o;
                self.outputs_key = Some((self.inputs.thrust, self.inputs.sigma));
            }
            Err(e) => {
                return Err(StepError::Discard {
                    message: e.message,
                    time: plant.time(),
                });
            }
        }
        let planing = self.outputs.planing_force > 0.0;
        if planing != was_planing {
            log.log(
                LogCategory::Events,
                &format!(
                    "t = {}: planing {}",
                    self.time,
                    if planing { "starts" } else { "ends" }
                ),
            );
        }
        Ok(())
    }

    fn inputs_changed(&mut self) -> bool {
        // Direct feedthrough from thrust and sigma only (V_dot; sigma in the tube mode): the
        // commanded deflections act through the actuator states. Invalid inputs surface at do_step.
        if self.outputs_key != Some((self.inputs.thrust, self.inputs.sigma)) {
            let _ = self.refresh_outputs();
            return true;
        }
        false
    }
}

impl super::Documented for HssvPlant {
    fn equations_html() -> String {
        include_str!("docs/plant.html").to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi2::{Access, BaseType, NoLog};
    use std::collections::HashSet;

    fn get_real(m: &M, name: &str) -> f64 {
        let v = M::variables().into_iter().find(|v| v.name == name).unwrap();
        match v.access {
            Access::Real { get, .. } => get(m),
            _ => panic!("{name} is not Real"),
        }
    }

    #[test]
    fn variable_table_is_consistent() {
        let vars = M::variables();
        let mut names = HashSet::new();
        let mut vrs: HashSet<(BaseType, u32)> = HashSet::new();
        for v in &vars {
            assert!(names.insert(v.name), "duplicate name {}", v.name);
            assert!(
                vrs.insert((v.access.base_type(), v.vr)),
                "duplicate vr {} ({})",
                v.vr,
                v.name
            );
            assert!(!v.description.is_empty(), "{} has no description", v.name);
            if let Some(u) = v.unit {
                assert!(crate::fmi2::units::find(u).is_some(), "unknown unit {u}");
            }
        }
        let time = vars.iter().find(|v| v.name == "time").unwrap();
        assert_eq!((time.vr, time.causality), (0, Causality::Independent));
        // Every plant output and input of docs/interfaces.md 3 is present.
        let out = PlantOutputs::default().named();
        for (n, _) in out {
            assert!(names.contains(n), "missing output {n}");
        }
        for n in crate::vehicle::sixdof::plant::INPUT_NAMES {
            assert!(names.contains(n), "missing input {n}");
        }
        for n in [
            "rho",
            "g",
            "L",
            "R",
            "R_n",
            "span",
            "chord",
            "density_ratio",
            "cavity_variant",
            "calibration_sigma",
            "mass_scale",
            "inertia_scale",
            "C_x0",
            "fin_effectiveness",
            "cavitator_model",
            "memory_effect",
            "tau_act",
            "delta_max",
            "V0",
            "start_trimmed",
            "internal_step",
        ] {
            assert!(names.contains(n), "missing parameter {n}");
        }
        let info = M::info();
        assert_eq!((info.stop_time, info.step_size), (0.5, 1e-3));
    }

    #[test]
    fn default_experiment_starts_in_equilibrium() {
        let mut m = M::new(None).unwrap();
        // Input start values are the trim at V0 = 75, sigma = 0.03 (V13).
        assert!((get_real(&m, "delta_f1") - 0.09933).abs() < 1e-5);
        assert!((get_real(&m, "delta_c_pitch") - 0.03214).abs() < 1e-5);
        m.initialize(0.0, &mut NoLog).unwrap();
        for k in 0..500 {
            m.do_step(k as f64 * 1e-3, 1e-3, &mut NoLog).unwrap();
        }
        // Open-loop unstable at +15.5 1/s: only round-off grows, e^(15.5 * 0.5) = 2300.
        assert!(get_real(&m, "w").abs() < 1e-8, "w = {}", get_real(&m, "w"));
        assert!((get_real(&m, "x_n") - 37.5).abs() < 1e-9);
        assert!((get_real(&m, "mass") - 22.700).abs() < 1e-3);
    }

    #[test]
    fn leaving_validity_is_a_discard_naming_the_quantity() {
        let mut m = M::new(None).unwrap();
        m.initialize(0.0, &mut NoLog).unwrap();
        m.inputs.sigma = 0.038;
        match m.do_step(0.0, 1e-3, &mut NoLog) {
            Err(StepError::Discard { message, time }) => {
                assert!(message.contains("sigma"), "{message}");
                assert_eq!(time, 0.0);
            }
            other => panic!("expected a discard, got {other:?}"),
        }
        // Bad parameters are refused at initialization, naming them.
        let mut m = M::new(None).unwrap();
        m.params.fin_chord = 0.0;
        assert!(m.initialize(0.0, &mut NoLog).unwrap_err().contains("chord"));
    }

    /// Issue 13 item 3: thrust = 1e308 (the shell now refuses it, this bypasses the shell) makes
    /// the speed overflow; the step is refused with a message naming that cause, not "cavitator
    /// speed is zero".
    #[test]
    fn an_overflowing_speed_is_named_as_such() {
        for memory in [true, false] {
            let mut m = M::new(None).unwrap();
            m.params.memory_effect = memory;
            m.initialize(0.0, &mut NoLog).unwrap();
            m.inputs.thrust = 1e308;
            let mut msg = String::new();
            for k in 0..10 {
                match m.do_step(k as f64 * 1e-3, 1e-3, &mut NoLog) {
                    Ok(()) => {}
                    Err(StepError::Discard { message, .. }) | Err(StepError::Error(message)) => {
                        msg = message;
                        break;
                    }
                }
            }
            assert!(
                !msg.is_empty(),
                "memory {memory}: the overflow was not refused"
            );
            assert!(!msg.contains("speed is zero"), "memory {memory}: {msg}");
            assert!(
                msg.contains("not finite") || msg.contains("non-finite"),
                "memory {memory}: {msg}"
            );
            // V_dot of the last state under this thrust may itself overflow: the shell answers a
            // read of it with fmi2Error (fmi2::tests::a_non_finite_output_is_never_returned_with_ok).
            eprintln!("memory {memory}: {msg}");
        }
    }

    /// Issue 13 item 3 (found by the fuzzer): a parameter set outside its physical range before
    /// initialization makes calculated parameters NaN; reading one answers fmi2Error naming the
    /// variable and the likely cause, and fmi2ExitInitializationMode names the parameter.
    #[test]
    fn a_nan_calculated_parameter_is_refused_naming_the_cause() {
        use crate::fmi2::instance::Instance;
        use crate::fmi2::types::Status;
        use std::cell::RefCell;
        use std::rc::Rc;
        let log: Rc<RefCell<Vec<String>>> = Rc::default();
        let sink = log.clone();
        let guid = crate::fmi2::xml::guid::<M>();
        let mut inst = Instance::<M>::instantiate(
            "plant",
            true,
            Some(&guid),
            &guid,
            None,
            false,
            Box::new(move |_, _, m| sink.borrow_mut().push(m.to_string())),
        )
        .unwrap();
        assert_eq!(inst.set_real(&[inst_vr("R_n")], &[-1e308]), Status::Ok);
        assert_eq!(inst.setup_experiment(0.0, None), Status::Ok);
        assert_eq!(inst.enter_initialization_mode(), Status::Ok);
        let mut x = [0.0];
        let mut refused = None;
        for v in M::variables() {
            if v.causality == Causality::CalculatedParameter
                && matches!(v.access, Access::Real { .. })
                && inst.get_real(&[v.vr], &mut x) == Status::Error
            {
                refused = Some(v.name);
                break;
            }
        }
        let name = refused.expect("a calculated parameter is NaN with R_n = -1e308");
        let last = log.borrow().last().cloned().unwrap_or_default();
        assert!(
            last.contains(name) && last.contains("outside its physical range"),
            "{last}"
        );
        assert_eq!(inst.reset(), Status::Ok);
    }

    fn inst_vr(name: &str) -> u32 {
        M::variables()
            .into_iter()
            .find(|v| v.name == name)
            .unwrap()
            .vr
    }

    #[test]
    fn fmu_state_round_trips_through_postcard() {
        let mut m = M::new(None).unwrap();
        m.initialize(0.0, &mut NoLog).unwrap();
        m.inputs.delta_f[1] += 0.05;
        for k in 0..20 {
            m.do_step(k as f64 * 1e-3, 1e-3, &mut NoLog).unwrap();
        }
        let bytes = postcard::to_allocvec(&m).unwrap();
        let mut r: M = postcard::from_bytes(&bytes).unwrap();
        for k in 20..40 {
            m.do_step(k as f64 * 1e-3, 1e-3, &mut NoLog).unwrap();
            r.do_step(k as f64 * 1e-3, 1e-3, &mut NoLog).unwrap();
        }
        assert_eq!(m.plant, r.plant);
        assert_eq!(get_real(&m, "y_e").to_bits(), get_real(&r, "y_e").to_bits());
    }
}
