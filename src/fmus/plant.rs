//! `HssvPlant`: the 6-DOF plant (docs/model.md 2) as an FMI 2.0 co-simulation model
//! (docs/interfaces.md 3).
//!
//! The struct holds the parameters, the inputs, the start-state parameters and, after
//! initialization, the [`Plant`] with its cavity history; `Clone` and serde make the whole instance
//! an FMU state. Value references (unique per base type) are written once, in the private module
//! `vr`.

use super::domain;
use crate::fmi2::{
    Causality, FmuModel, Log, LogCategory, ModelError, ModelInfo, StepError, Variable, field,
};
use crate::vehicle::sixdof::plant::{APPLIED_NAMES, Adaptive, INPUT_NAMES};
use crate::vehicle::sixdof::{
    CavitatorModel, CavityVariant, Plant, PlantError, PlantInputs, PlantOutputs, PlantParams, trim,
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

/// The value references, one per variable, unique per base type. Real: `time` 0, the inputs from
/// 1 (`INPUT_NAMES` order), the outputs from 10 (`PlantOutputs::named` order), the parameters
/// from 100, the initial rigid state from 150 (`RIGID_STATE_NAMES` order), the calculated
/// parameters from 200; then the Integer and the Boolean parameters, each from 1.
mod vr {
    pub const TIME: u32 = 0;
    // Inputs.
    pub const DELTA_C_PITCH: u32 = 1;
    pub const DELTA_C_YAW: u32 = 2;
    pub const DELTA_F: [u32; 4] = [3, 4, 5, 6];
    pub const THRUST: u32 = 7;
    pub const SIGMA: u32 = 8;
    // Outputs.
    pub const U: u32 = 10;
    pub const V: u32 = 11;
    pub const W: u32 = 12;
    pub const P: u32 = 13;
    pub const Q: u32 = 14;
    pub const R: u32 = 15;
    pub const X_N: u32 = 16;
    pub const Y_E: u32 = 17;
    pub const Z_D: u32 = 18;
    pub const PHI: u32 = 19;
    pub const THETA: u32 = 20;
    pub const PSI: u32 = 21;
    pub const ALPHA: u32 = 22;
    pub const BETA: u32 = 23;
    pub const SPEED: u32 = 24;
    pub const SPEED_DOT: u32 = 25;
    pub const PLANING_FORCE: u32 = 26;
    pub const FIN_IMMERSION: [u32; 4] = [27, 28, 29, 30];
    pub const CAVITY_RADIUS_TRANSOM: u32 = 31;
    pub const TRANSOM_OFFSET: u32 = 32;
    pub const APPLIED: [u32; 6] = [33, 34, 35, 36, 37, 38];
    // Parameters.
    pub const RHO: u32 = 100;
    pub const G: u32 = 101;
    pub const LENGTH: u32 = 102;
    pub const RADIUS: u32 = 103;
    pub const CAVITATOR_RADIUS: u32 = 104;
    pub const SPAN: u32 = 105;
    pub const CHORD: u32 = 106;
    pub const DENSITY_RATIO: u32 = 107;
    pub const CALIBRATION_SIGMA: u32 = 108;
    pub const MASS_SCALE: u32 = 109;
    pub const INERTIA_SCALE: u32 = 110;
    pub const C_X0: u32 = 111;
    pub const FIN_EFFECTIVENESS: u32 = 112;
    pub const SWEEP: u32 = 113;
    pub const C_D0_F: u32 = 114;
    pub const PLANING_COEFFICIENT: u32 = 115;
    pub const TAU_ACT: u32 = 116;
    pub const DELTA_MAX: u32 = 117;
    pub const HISTORY_SPAN: u32 = 118;
    pub const V0: u32 = 119;
    pub const INTERNAL_STEP: u32 = 120;
    pub const TOLERANCE: u32 = 121;
    pub const HISTORY_STEP: u32 = 122;
    pub const X0: [u32; 12] = [150, 151, 152, 153, 154, 155, 156, 157, 158, 159, 160, 161];
    // Calculated parameters.
    pub const MASS: u32 = 200;
    pub const X_G: u32 = 201;
    pub const I_XX: u32 = 202;
    pub const I_CG: u32 = 203;
    pub const FIN_LIFT_SLOPE: u32 = 204;
    // Integer.
    pub const CAVITY_VARIANT: u32 = 1;
    pub const CAVITATOR_MODEL: u32 = 2;
    pub const INTEGRATOR: u32 = 3;
    // Boolean.
    pub const MEMORY_EFFECT: u32 = 1;
    pub const START_TRIMMED: u32 = 2;
    pub const PLANING_DRAG: u32 = 3;
    pub const BUOYANT_DRIFT: u32 = 4;
}

fn derived(m: &M, f: fn(&crate::vehicle::sixdof::Derived) -> f64) -> f64 {
    m.params.derive().map(|d| f(&d)).unwrap_or(f64::NAN)
}

const SIGMA_DEP: &[&str] = &["sigma"];
const VDOT_DEP: &[&str] = &["thrust", "sigma"];
/// The plant's inputs in a static, so that dependency lists can borrow them, or one of them, for
/// `'static`.
static INPUTS: [&str; 8] = INPUT_NAMES;

impl HssvPlant {
    fn refresh_outputs(&mut self) -> Result<(), PlantError> {
        self.outputs_key = None;
        if let Some(p) = &self.plant {
            self.outputs = p.outputs_for(&self.inputs)?;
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
        use domain::{DEFLECTION_MAX, SIGMA_MAX, SIGMA_MIN, THRUST_MAX, THRUST_MIN};
        type V = Variable<HssvPlant>;
        let u0 = default_trim_inputs();
        let p0 = PlantParams::default();
        let (tl, th) = TOLERANCE_RANGE;
        let (hl, hh) = HISTORY_STEP_RANGE;
        let mut v = vec![
            V::time(vr::TIME, |m| m.time),
            // Inputs (start values: the zero-incidence trim at V0 = 75 m/s, sigma = 0.03,
            // docs/interfaces.md 4). Every input carries its physical domain (super::domain):
            // deflections within a quarter turn, thrust in [0, 1e5] N, sigma in [0.001, 0.25] (the
            // shell refuses values outside).
            V::input(
                "delta_c_pitch",
                vr::DELTA_C_PITCH,
                field!(inputs.delta_c_pitch),
                u0.delta_c_pitch,
            )
            .unit("rad")
            .bounds(Some(-DEFLECTION_MAX), Some(DEFLECTION_MAX))
            .describe(
                "Commanded cavitator pitch deflection (positive: cavitator force up, body -z); docs/model.md 2.3",
            ),
            V::input("delta_c_yaw", vr::DELTA_C_YAW, field!(inputs.delta_c_yaw), u0.delta_c_yaw)
                .unit("rad")
                .bounds(Some(-DEFLECTION_MAX), Some(DEFLECTION_MAX))
                .describe(
                    "Commanded cavitator yaw deflection (positive: cavitator force toward body -y); docs/model.md 2.3",
                ),
            V::input("delta_f1", vr::DELTA_F[0], field!(inputs.delta_f[0]), u0.delta_f[0])
                .unit("rad")
                .bounds(Some(-DEFLECTION_MAX), Some(DEFLECTION_MAX))
                .describe(
                    "Commanded deflection of fin 1 (starboard, roll angle 0); alpha = delta + v_f.n/|v_f|; docs/model.md 2.4",
                ),
            V::input("delta_f2", vr::DELTA_F[1], field!(inputs.delta_f[1]), u0.delta_f[1])
                .unit("rad")
                .bounds(Some(-DEFLECTION_MAX), Some(DEFLECTION_MAX))
                .describe("Commanded deflection of fin 2 (bottom, roll angle 90 deg); docs/model.md 2.4"),
            V::input("delta_f3", vr::DELTA_F[2], field!(inputs.delta_f[2]), u0.delta_f[2])
                .unit("rad")
                .bounds(Some(-DEFLECTION_MAX), Some(DEFLECTION_MAX))
                .describe("Commanded deflection of fin 3 (port, roll angle 180 deg); docs/model.md 2.4"),
            V::input("delta_f4", vr::DELTA_F[3], field!(inputs.delta_f[3]), u0.delta_f[3])
                .unit("rad")
                .bounds(Some(-DEFLECTION_MAX), Some(DEFLECTION_MAX))
                .describe("Commanded deflection of fin 4 (top, roll angle 270 deg); docs/model.md 2.4"),
            V::input("thrust", vr::THRUST, field!(inputs.thrust), u0.thrust)
                .unit("N")
                .bounds(Some(THRUST_MIN), Some(THRUST_MAX))
                .describe("Thrust along body +x through the c.g."),
            V::input("sigma", vr::SIGMA, field!(inputs.sigma), u0.sigma)
                .unit("1")
                .bounds(Some(SIGMA_MIN), Some(SIGMA_MAX))
                .describe(
                    "Cavitation number of the cavity being formed at the cavitator (sections keep their formation sigma)",
                ),
            // Outputs, in PlantOutputs::named order.
            V::output("u", vr::U, |m| m.outputs.u)
                .unit("m/s")
                .describe("Velocity of the c.g. relative to the water, body x"),
            V::output("v", vr::V, |m| m.outputs.v)
                .unit("m/s")
                .describe("Velocity of the c.g. relative to the water, body y (starboard)"),
            V::output("w", vr::W, |m| m.outputs.w)
                .unit("m/s")
                .describe("Velocity of the c.g. relative to the water, body z (down)"),
            V::output("p", vr::P, |m| m.outputs.p)
                .unit("rad/s")
                .describe("Roll rate, body x"),
            V::output("q", vr::Q, |m| m.outputs.q)
                .unit("rad/s")
                .describe("Pitch rate, body y"),
            V::output("r", vr::R, |m| m.outputs.r)
                .unit("rad/s")
                .describe("Yaw rate, body z"),
            V::output("x_n", vr::X_N, |m| m.outputs.x_n)
                .unit("m")
                .describe("Position of the c.g., Earth North"),
            V::output("y_e", vr::Y_E, |m| m.outputs.y_e)
                .unit("m")
                .describe("Position of the c.g., Earth East"),
            V::output("z_d", vr::Z_D, |m| m.outputs.z_d)
                .unit("m")
                .describe("Position of the c.g., Earth Down (depth change)"),
            V::output("phi", vr::PHI, |m| m.outputs.phi)
                .unit("rad")
                .describe("Roll angle, 3-2-1 Euler, body relative to Earth"),
            V::output("theta", vr::THETA, |m| m.outputs.theta)
                .unit("rad")
                .describe("Pitch angle, 3-2-1 Euler (nose up positive)"),
            V::output("psi", vr::PSI, |m| m.outputs.psi)
                .unit("rad")
                .describe("Heading, 3-2-1 Euler"),
            V::output("alpha", vr::ALPHA, |m| m.outputs.alpha)
                .unit("rad")
                .describe("Angle of attack atan2(w, u) at the c.g."),
            V::output("beta", vr::BETA, |m| m.outputs.beta)
                .unit("rad")
                .describe("Sideslip atan2(v, u) at the c.g."),
            V::output("V", vr::SPEED, |m| m.outputs.speed)
                .unit("m/s")
                .describe("Speed |v_B| of the c.g. relative to the water"),
            V::output("V_dot", vr::SPEED_DOT, |m| m.outputs.speed_dot)
                .unit("m/s2")
                .depends_on(VDOT_DEP)
                .describe("Rate of change of V, from the state derivatives"),
            V::output("planing_force", vr::PLANING_FORCE, |m| m.outputs.planing_force)
                .unit("N")
                .depends_on(SIGMA_DEP)
                .describe(
                    "Magnitude of the radial planing force at the transom (body y-z plane); 0 inside the cavity",
                ),
            V::output("fin_immersion1", vr::FIN_IMMERSION[0], |m| m.outputs.fin_immersion[0])
                .unit("1")
                .depends_on(SIGMA_DEP)
                .describe("Relative wetted span of fin 1 (starboard)"),
            V::output("fin_immersion2", vr::FIN_IMMERSION[1], |m| m.outputs.fin_immersion[1])
                .unit("1")
                .depends_on(SIGMA_DEP)
                .describe("Relative wetted span of fin 2 (bottom)"),
            V::output("fin_immersion3", vr::FIN_IMMERSION[2], |m| m.outputs.fin_immersion[2])
                .unit("1")
                .depends_on(SIGMA_DEP)
                .describe("Relative wetted span of fin 3 (port)"),
            V::output("fin_immersion4", vr::FIN_IMMERSION[3], |m| m.outputs.fin_immersion[3])
                .unit("1")
                .depends_on(SIGMA_DEP)
                .describe("Relative wetted span of fin 4 (top)"),
            V::output(
                "cavity_radius_transom",
                vr::CAVITY_RADIUS_TRANSOM,
                |m| m.outputs.cavity_radius_transom,
            )
            .unit("m")
            .depends_on(SIGMA_DEP)
            .describe(
                "Radius of the cavity section at the transom (L aft of the cavitator), formation sigma",
            ),
            V::output("transom_offset", vr::TRANSOM_OFFSET, |m| m.outputs.transom_offset)
                .unit("m")
                .depends_on(SIGMA_DEP)
                .describe(
                    "Distance |d_t| from the body axis at the transom to the cavity-section centre (body y-z plane)",
                ),
            V::output("delta_c_pitch_act", vr::APPLIED[0], |m| m.outputs.applied[0])
                .unit("rad")
                .describe("Applied cavitator pitch deflection (lag and limit)"),
            V::output("delta_c_yaw_act", vr::APPLIED[1], |m| m.outputs.applied[1])
                .unit("rad")
                .describe("Applied cavitator yaw deflection (lag and limit)"),
            V::output("delta_f1_act", vr::APPLIED[2], |m| m.outputs.applied[2])
                .unit("rad")
                .describe("Applied deflection of fin 1 (lag and limit)"),
            V::output("delta_f2_act", vr::APPLIED[3], |m| m.outputs.applied[3])
                .unit("rad")
                .describe("Applied deflection of fin 2 (lag and limit)"),
            V::output("delta_f3_act", vr::APPLIED[4], |m| m.outputs.applied[4])
                .unit("rad")
                .describe("Applied deflection of fin 3 (lag and limit)"),
            V::output("delta_f4_act", vr::APPLIED[5], |m| m.outputs.applied[5])
                .unit("rad")
                .describe("Applied deflection of fin 4 (lag and limit)"),
            // Parameters (defaults and provenance: docs/model.md 1.2, 2.2-2.7).
            V::parameter("rho", vr::RHO, field!(params.rho), p0.rho)
                .unit("kg/m3")
                .describe("Water density; project decision (the benchmark is normalised)"),
            V::parameter("g", vr::G, field!(params.g), p0.g)
                .unit("m/s2")
                .describe("Gravity; RECONSTRUCTED (benchmark)"),
            V::parameter("L", vr::LENGTH, field!(params.length), p0.length)
                .unit("m")
                .describe("Body length, cavitator to transom; RECONSTRUCTED (benchmark)"),
            V::parameter("R", vr::RADIUS, field!(params.radius), p0.radius)
                .unit("m")
                .describe("Body (cylinder) radius; RECONSTRUCTED (benchmark)"),
            V::parameter(
                "R_n",
                vr::CAVITATOR_RADIUS,
                field!(params.cavitator_radius),
                p0.cavitator_radius,
            )
            .unit("m")
            .describe("Cavitator disk radius; RECONSTRUCTED (benchmark)"),
            V::parameter("span", vr::SPAN, field!(params.fin_span), p0.fin_span)
                .unit("m")
                .describe("Fin span from the body surface; NOT RECOVERED, arbitrary default 2R"),
            V::parameter("chord", vr::CHORD, field!(params.fin_chord), p0.fin_chord)
                .unit("m")
                .describe(
                    "Fin chord; NOT RECOVERED, arbitrary default R (absorbed by the lift-slope calibration)",
                ),
            V::parameter(
                "density_ratio",
                vr::DENSITY_RATIO,
                field!(params.density_ratio),
                p0.density_ratio,
            )
            .unit("1")
            .describe("Body density over water density; RECONSTRUCTED (benchmark)"),
            V::parameter(
                "calibration_sigma",
                vr::CALIBRATION_SIGMA,
                field!(params.calibration_sigma),
                p0.calibration_sigma,
            )
            .unit("1")
            .describe(
                "Cavitation number of the fin lift-slope calibration (docs/model.md 2.4); the sigma input never changes it",
            ),
            V::parameter("mass_scale", vr::MASS_SCALE, field!(params.mass_scale), p0.mass_scale)
                .unit("1")
                .describe("Multiplier on the cone+cylinder mass"),
            V::parameter(
                "inertia_scale",
                vr::INERTIA_SCALE,
                field!(params.inertia_scale),
                p0.inertia_scale,
            )
            .unit("1")
            .describe("Multiplier on the cone+cylinder moments of inertia"),
            V::parameter("C_x0", vr::C_X0, field!(params.c_x0), p0.c_x0)
                .unit("1")
                .describe("Disk drag coefficient at sigma = 0; RECONSTRUCTED (benchmark)"),
            V::parameter(
                "fin_effectiveness",
                vr::FIN_EFFECTIVENESS,
                field!(params.fin_effectiveness),
                p0.fin_effectiveness,
            )
            .unit("1")
            .describe(
                "Benchmark fin effectiveness n from which the fin lift slope is calibrated; RECONSTRUCTED",
            ),
            V::parameter("sweep", vr::SWEEP, field!(params.fin_sweep), p0.fin_sweep)
                .unit("rad")
                .describe("Fin sweepback angle; NOT RECOVERED (the calibration absorbs cos sweep)"),
            V::parameter(
                "C_D0_f",
                vr::C_D0_F,
                field!(params.fin_drag_coefficient),
                p0.fin_drag_coefficient,
            )
            .unit("1")
            .describe(
                "Fin profile drag coefficient; NOT RECOVERED, default 0 (non-zero breaks the benchmark collapse)",
            ),
            V::parameter(
                "planing_coefficient",
                vr::PLANING_COEFFICIENT,
                field!(params.planing_coefficient),
                p0.planing_coefficient,
            )
            .unit("1")
            .describe("Leading coefficient of the planing force rho pi R^2 V^2 [..]; RECONSTRUCTED"),
            V::parameter("tau_act", vr::TAU_ACT, field!(params.tau_act), p0.tau_act)
                .unit("s")
                .describe("Time constant of every actuator's first-order lag"),
            V::parameter("delta_max", vr::DELTA_MAX, field!(params.delta_max), p0.delta_max)
                .unit("rad")
                .describe("Position limit of every deflection (symmetric)"),
            V::parameter(
                "history_span",
                vr::HISTORY_SPAN,
                field!(params.history_span),
                p0.history_span,
            )
            .unit("s")
            .describe("Length of the cavitator path kept for the cavity memory"),
            V::parameter("V0", vr::V0, field!(v0), DEFAULT_V0)
                .unit("m/s")
                .describe("Initial speed of the trimmed start (start_trimmed)"),
            V::parameter(
                "internal_step",
                vr::INTERNAL_STEP,
                field!(internal_step),
                DEFAULT_INTERNAL_STEP,
            )
            .unit("s")
            .describe(
                "Upper bound of the internal integration step (integrator 1); the fixed RK4 step and cavity history \
                 sampling step (integrator 2)",
            ),
            V::parameter("tolerance", vr::TOLERANCE, field!(tolerance), DEFAULT_TOLERANCE)
                .unit("1")
                .bounds(Some(tl), Some(th))
                .describe(
                    "Relative tolerance of the adaptive integrator's local error estimate (integrator 1)",
                ),
            V::parameter(
                "history_step",
                vr::HISTORY_STEP,
                field!(history_step),
                DEFAULT_HISTORY_STEP,
            )
            .unit("s")
            .bounds(Some(hl), Some(hh))
            .describe(
                "Spacing of the cavity-history samples, independent of the integration step (integrator 1)",
            ),
            // The initial rigid state (start_trimmed = false), RIGID_STATE_NAMES order.
            V::parameter("u_0", vr::X0[0], field!(x0[0]), DEFAULT_V0)
                .unit("m/s")
                .describe("Initial body x velocity of the c.g. (start_trimmed = false)"),
            V::parameter("v_0", vr::X0[1], field!(x0[1]), 0.0)
                .unit("m/s")
                .describe("Initial body y velocity of the c.g. (start_trimmed = false)"),
            V::parameter("w_0", vr::X0[2], field!(x0[2]), 0.0)
                .unit("m/s")
                .describe("Initial body z velocity of the c.g. (start_trimmed = false)"),
            V::parameter("p_0", vr::X0[3], field!(x0[3]), 0.0)
                .unit("rad/s")
                .describe("Initial roll rate (start_trimmed = false)"),
            V::parameter("q_0", vr::X0[4], field!(x0[4]), 0.0)
                .unit("rad/s")
                .describe("Initial pitch rate (start_trimmed = false)"),
            V::parameter("r_0", vr::X0[5], field!(x0[5]), 0.0)
                .unit("rad/s")
                .describe("Initial yaw rate (start_trimmed = false)"),
            V::parameter("x_n_0", vr::X0[6], field!(x0[6]), 0.0)
                .unit("m")
                .describe("Initial North position of the c.g. (start_trimmed = false)"),
            V::parameter("y_e_0", vr::X0[7], field!(x0[7]), 0.0)
                .unit("m")
                .describe("Initial East position of the c.g. (start_trimmed = false)"),
            V::parameter("z_d_0", vr::X0[8], field!(x0[8]), 0.0)
                .unit("m")
                .describe("Initial Down position of the c.g. (start_trimmed = false)"),
            V::parameter("phi_0", vr::X0[9], field!(x0[9]), 0.0)
                .unit("rad")
                .describe("Initial roll angle (start_trimmed = false)"),
            V::parameter("theta_0", vr::X0[10], field!(x0[10]), 0.0)
                .unit("rad")
                .describe("Initial pitch angle (start_trimmed = false)"),
            V::parameter("psi_0", vr::X0[11], field!(x0[11]), 0.0)
                .unit("rad")
                .describe("Initial heading (start_trimmed = false)"),
            // Calculated parameters (COMPUTED from the geometry, docs/model.md 1.2, 2.4).
            V::calculated("mass", vr::MASS, |m| derived(m, |d| d.mass))
                .unit("kg")
                .describe("Mass of the cone+cylinder body times mass_scale"),
            V::calculated("x_g", vr::X_G, |m| derived(m, |d| d.x_g))
                .unit("m")
                .describe("Centre of gravity aft of the cavitator, (17/28) L"),
            V::calculated("I_xx", vr::I_XX, |m| derived(m, |d| d.i_xx))
                .unit("kg.m2")
                .describe("Roll moment of inertia about the c.g."),
            V::calculated("I_cg", vr::I_CG, |m| derived(m, |d| d.i_cg))
                .unit("kg.m2")
                .describe("Pitch = yaw moment of inertia about the c.g."),
            V::calculated(
                "fin_lift_slope",
                vr::FIN_LIFT_SLOPE,
                |m| derived(m, |d| d.fin_lift_slope_cos_sweep),
            )
            .unit("1/rad")
            .describe("Calibrated fin lift slope C_La,f cos(sweep) (docs/model.md 2.4)"),
            // Integer and Boolean parameters.
            V::parameter(
                "cavity_variant",
                vr::CAVITY_VARIANT,
                (
                    |m| match m.params.cavity_variant {
                        CavityVariant::Variant1 => 1,
                        CavityVariant::Variant2 => 2,
                    },
                    |m, x| {
                        m.params.cavity_variant = if x == 2 {
                            CavityVariant::Variant2
                        } else {
                            CavityVariant::Variant1
                        }
                    },
                ),
                1,
            )
            .bounds(Some(1.0), Some(2.0))
            .describe(
                "Cavity profile K1 form: 1 = 1 - x/L_c (default), 2 = 1 - (x - 2 R_n)/L_c; docs/model.md 1.4, RECONSTRUCTED",
            ),
            V::parameter(
                "cavitator_model",
                vr::CAVITATOR_MODEL,
                (
                    |m| match m.params.cavitator_model {
                        CavitatorModel::BenchmarkLift => 1,
                        CavitatorModel::DiskNormal => 2,
                    },
                    |m, x| {
                        m.params.cavitator_model = if x == 2 {
                            CavitatorModel::DiskNormal
                        } else {
                            CavitatorModel::BenchmarkLift
                        }
                    },
                ),
                1,
            )
            .bounds(Some(1.0), Some(2.0))
            .describe(
                "Cavitator force model: 1 benchmark_lift (default), 2 disk_normal; docs/model.md 2.3",
            ),
            V::parameter("integrator", vr::INTEGRATOR, field!(integrator), INTEGRATOR_ADAPTIVE)
                .bounds(Some(1.0), Some(2.0))
                .describe(
                    "Plant integrator: 1 adaptive Dormand-Prince 5(4) with located kinks (default), 2 fixed-step RK4 at internal_step",
                ),
            V::parameter("memory_effect", vr::MEMORY_EFFECT, field!(params.memory_effect), true)
                .describe(
                    "Cavity memory on (sections centred where the cavitator passed) or a straight tube along -v_c",
                ),
            V::parameter("start_trimmed", vr::START_TRIMMED, field!(start_trimmed), true)
                .describe(
                    "Start at the zero-incidence level trim at V0 and the start sigma (else from the *_0 parameters)",
                ),
            V::parameter("planing_drag", vr::PLANING_DRAG, field!(params.planing_drag), false)
                .describe(
                    "Optional planing drag along body -x at the transom; RECONSTRUCTED, default off",
                ),
            V::parameter("buoyant_drift", vr::BUOYANT_DRIFT, field!(params.buoyant_drift), false)
                .describe(
                    "Optional buoyant rise g tau^2/2 of the cavity sections; RECONSTRUCTED, default off",
                ),
        ];
        // InitialUnknowns (docs/fmi.md 2.5): at initialization the actuator states start at the
        // clamped commanded deflections, so each applied deflection depends on its command and
        // V_dot (from the state derivatives, with the fin and cavitator forces) on all of them,
        // thrust and sigma; with start_trimmed the rigid-body state is the trim at the t0 value of
        // sigma.
        for var in &mut v {
            if var.causality != Causality::Output {
                continue;
            }
            let applied = APPLIED_NAMES.iter().position(|&n| n == var.name);
            var.initial_depends_on = Some(match (applied, var.name) {
                // Applied deflection k starts at command k, input k (DEFLECTION_NAMES order).
                (Some(k), _) => std::slice::from_ref(&INPUTS[k]),
                (None, "V_dot") => &INPUTS,
                (None, _) => SIGMA_DEP,
            });
        }
        v
    }

    fn new(_resources: Option<&Path>) -> Result<Self, ModelError> {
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

    fn initialize(&mut self, start_time: f64, log: &mut dyn Log) -> Result<(), ModelError> {
        self.params.validate()?;
        if !(self.internal_step.is_finite() && self.internal_step > 0.0) {
            return Err(ModelError::invalid(
                "internal_step",
                format!(
                    "parameter internal_step must be > 0, got {}",
                    self.internal_step
                ),
            ));
        }
        let (tl, th) = TOLERANCE_RANGE;
        if !(self.tolerance >= tl && self.tolerance <= th) {
            return Err(ModelError::invalid(
                "tolerance",
                format!(
                    "parameter tolerance must be in [{tl:e}, {th:e}], got {}",
                    self.tolerance
                ),
            ));
        }
        let (hl, hh) = HISTORY_STEP_RANGE;
        if !(self.history_step >= hl && self.history_step <= hh) {
            return Err(ModelError::invalid(
                "history_step",
                format!(
                    "parameter history_step must be in [{hl:e}, {hh:e}] s, got {}",
                    self.history_step
                ),
            ));
        }
        if !matches!(self.integrator, INTEGRATOR_ADAPTIVE | INTEGRATOR_FIXED_RK4) {
            return Err(ModelError::invalid(
                "integrator",
                format!(
                    "parameter integrator must be {INTEGRATOR_ADAPTIVE} (adaptive) or {INTEGRATOR_FIXED_RK4} (fixed RK4), got {}",
                    self.integrator
                ),
            ));
        }
        let x0 = if self.start_trimmed {
            let t = trim(&self.params, self.v0, self.inputs.sigma).map_err(|e| {
                ModelError::invalid(&e.quantity, format!("start_trimmed: {}", e.message))
            })?;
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
        let plant = Plant::new(self.params.clone(), start_time, &x0, &self.inputs)?;
        self.time = start_time;
        self.plant = Some(plant);
        Ok(self.refresh_outputs()?)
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

    /// The inputs are INPUT_NAMES and the outputs PlantOutputs::named, in their orders at
    /// consecutive value references (the x0 parameters likewise RIGID_STATE_NAMES with `_0`), and
    /// every getter reads the value of its name.
    #[test]
    fn the_table_follows_the_plant_lists() {
        use crate::vehicle::sixdof::plant::INPUT_NAMES;
        use crate::vehicle::sixdof::rigid_body::RIGID_STATE_NAMES;
        let vars = M::variables();
        let mut m = M::new(None).unwrap();
        m.initialize(0.0, &mut NoLog).unwrap();
        m.inputs.delta_f[1] += 0.05;
        for k in 0..50 {
            m.do_step(k as f64 * 1e-3, 1e-3, &mut NoLog).unwrap();
        }
        let of = |c: Causality| -> Vec<_> { vars.iter().filter(|v| v.causality == c).collect() };
        let inputs = of(Causality::Input);
        assert_eq!(inputs.len(), INPUT_NAMES.len());
        for ((v, name), x) in inputs.iter().zip(INPUT_NAMES).zip(m.inputs.to_array()) {
            assert_eq!(v.name, name);
            assert_eq!(get_real(&m, v.name).to_bits(), x.to_bits(), "{name}");
        }
        let outputs = of(Causality::Output);
        let named = m.outputs.named();
        assert_eq!(outputs.len(), named.len());
        for (k, (v, (name, x))) in outputs.iter().zip(named).enumerate() {
            assert_eq!((v.name, v.vr), (name, vr::U + k as u32));
            assert_eq!(get_real(&m, v.name).to_bits(), x.to_bits(), "{name}");
        }
        for (k, name) in RIGID_STATE_NAMES.iter().enumerate() {
            let v = vars.iter().find(|v| v.vr == vr::X0[0] + k as u32).unwrap();
            assert_eq!(v.name, format!("{name}_0"));
        }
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
        let e = m.initialize(0.0, &mut NoLog).unwrap_err();
        assert!(
            matches!(&e, ModelError::Invalid { quantity, .. } if quantity == "chord"),
            "{e:?}"
        );
        assert!(e.to_string().contains("chord"), "{e}");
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
