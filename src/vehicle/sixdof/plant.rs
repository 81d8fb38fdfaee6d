//! The 6-DOF plant: rigid body, cavitator path length, actuator lags and the cavity history, its
//! derivatives, its two integrators and the outputs of docs/interfaces.md 3.
//!
//! # Integrators
//! - [`Plant::step_adaptive`] (the FMU's default): the Dormand-Prince 5(4) pair with error
//!   control ([`Adaptive`]), the steps ending on the kinks of the force models (located as sign
//!   changes of [`forces::switching_functions`]), and the cavity history sampled on a fixed time
//!   grid from the pair's continuous extension, independently of the step.
//! - [`Plant::step`]: fixed-step classical RK4 with a history sample after every internal step
//!   (the integrator of the first releases, kept as the converged reference at small steps).
//!
//! # Plant state
//! `[f64; NX]` with `NX = 19`: the 12 rigid-body states of [`super::rigid_body`] (0..12), the
//! cumulative cavitator path length `s` \[m\] (12, `s_dot = |v_c|`, used to age the cavity sections),
//! and the six applied deflections `delta_c_pitch, delta_c_yaw, delta_f1..4` \[rad\] (13..19), each a
//! first-order lag `delta_dot = (clamp(cmd, +-delta_max) - delta)/tau_act` (docs/interfaces.md 3).
//! The cavity [`History`] completes the state (docs/model.md 2.6): it is cloned and serialized
//! with it.

use super::PlantError;
use super::cavity::{self, CavityMode, CavitySection, StationQuery, dcm_body_to_earth};
use super::forces::{self, BodyMotion, FinInputs, PlaningInputs, PlaningState};
use super::params::{Derived, PlantParams};
use super::rigid_body::{
    Attitude, AttitudeBase, MassProperties, RIGID_STATE_NAMES, rigid_body_derivatives_at,
};
use crate::integrate::{Dp5Step, History, dopri5_step, rk4_step, step_factor, substeps};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

/// Number of plant states (12 rigid + path length + 6 actuators).
pub const NX: usize = 19;
/// Index of the cavitator path length in the plant state.
pub const IDX_PATH: usize = 12;
/// Index of the first actuator state (`delta_c_pitch_act`) in the plant state.
pub const IDX_ACT: usize = 13;

/// Lowest forward speed `u` of the validity domain \[m/s\]. Below it the cavity model (built for
/// high speed) is meaningless; the plant returns an error naming `u`.
pub const MIN_FORWARD_SPEED: f64 = 1.0;

/// Largest angle of attack `|α| = |atan2(w, u)|` and sideslip `|β| = |atan2(v, u)|` of the validity
/// domain \[rad\] (a project decision, not from the papers): the cavitator and fin force models of
/// docs/model.md 2.3-2.4 are small-angle (linear in the incidence), and the same 0.3 rad bounds the
/// longitudinal benchmark FMU. Beyond it a step ends in an error naming `alpha` or `beta`.
pub const MAX_INCIDENCE: f64 = 0.3;

/// Defines the deflection channels once: their names and, from them, the names of the applied
/// deflections.
macro_rules! deflection_channels {
    ($($name:literal),* $(,)?) => {
        /// Names of the six deflection channels (docs/interfaces.md 3), in actuator order: the
        /// plant's commanded deflections (its first six inputs) and the controller's outputs
        /// ([`crate::lpv::data::PHYSICAL_CHANNELS`]).
        pub const DEFLECTION_NAMES: [&str; 6] = [$($name),*];
        /// Names of the applied deflections (outputs), in actuator-state order: each channel's
        /// name with `_act`.
        pub const APPLIED_NAMES: [&str; 6] = [$(concat!($name, "_act")),*];
    };
}

deflection_channels!(
    "delta_c_pitch",
    "delta_c_yaw",
    "delta_f1",
    "delta_f2",
    "delta_f3",
    "delta_f4",
);

/// Names of the plant inputs (docs/interfaces.md 3), in the order of [`PlantInputs::to_array`]:
/// the [`DEFLECTION_NAMES`], thrust and sigma.
pub const INPUT_NAMES: [&str; 8] = {
    let d = DEFLECTION_NAMES;
    [d[0], d[1], d[2], d[3], d[4], d[5], "thrust", "sigma"]
};

/// The parameters together with the quantities derived from them (always consistent: only built
/// by [`Vehicle::new`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Vehicle {
    params: PlantParams,
    derived: Derived,
}

impl Vehicle {
    /// Validates `params` and derives mass properties, positions and the fin calibration.
    pub fn new(params: PlantParams) -> Result<Self, PlantError> {
        let derived = params.derive()?;
        Ok(Vehicle { params, derived })
    }
    /// The parameters.
    pub fn params(&self) -> &PlantParams {
        &self.params
    }
    /// The derived quantities.
    pub fn derived(&self) -> &Derived {
        &self.derived
    }
    /// Mass and principal inertias about the c.g.
    #[inline]
    pub fn mass_properties(&self) -> MassProperties {
        let d = &self.derived;
        MassProperties {
            mass: d.mass,
            inertia: [d.i_xx, d.i_cg, d.i_cg],
        }
    }
}

/// Inputs of the plant (docs/interfaces.md 3): commanded deflections (rad, conventions of
/// docs/model.md 2.3-2.4), thrust along body x (N) and the cavitation number (-). Held constant
/// over a step.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PlantInputs {
    /// Cavitator pitch deflection command \[rad\] (positive: cavitator force up).
    pub delta_c_pitch: f64,
    /// Cavitator yaw deflection command \[rad\] (positive: cavitator force toward -y).
    pub delta_c_yaw: f64,
    /// Fin deflection commands `delta_f1..4` \[rad\] (fin 1 starboard, 2 bottom, 3 port, 4 top).
    pub delta_f: [f64; 4],
    /// Thrust along body x \[N\].
    pub thrust: f64,
    /// Cavitation number \[-\].
    pub sigma: f64,
}

impl PlantInputs {
    /// The six deflections in actuator order (`delta_c_pitch, delta_c_yaw, delta_f1..4`).
    pub fn deflections(&self) -> [f64; 6] {
        let f = self.delta_f;
        [self.delta_c_pitch, self.delta_c_yaw, f[0], f[1], f[2], f[3]]
    }
    /// All inputs in the order of [`INPUT_NAMES`].
    pub fn to_array(&self) -> [f64; 8] {
        let d = self.deflections();
        [d[0], d[1], d[2], d[3], d[4], d[5], self.thrust, self.sigma]
    }
    /// Inverse of [`PlantInputs::to_array`].
    pub fn from_array(a: &[f64; 8]) -> Self {
        PlantInputs {
            delta_c_pitch: a[0],
            delta_c_yaw: a[1],
            delta_f: [a[2], a[3], a[4], a[5]],
            thrust: a[6],
            sigma: a[7],
        }
    }
}

/// The plant evaluated at one instant: rigid-body derivatives and the force-model diagnostics.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Evaluation {
    /// Time derivative of the 12 rigid-body states.
    pub rigid_dot: [f64; 12],
    /// Planing at the transom.
    pub planing: PlaningState,
    /// Relative wetted span of fins 1..4 \[-\].
    pub fin_immersion: [f64; 4],
    /// Cavity section at the transom.
    pub section: CavitySection,
    /// Cavitator speed through the water `|v_c|` \[m/s\].
    pub cavitator_speed: f64,
}

/// The station query for the transom section (`xi = L`) of rigid state `x`.
pub fn transom_query(
    v: &Vehicle,
    t: f64,
    x: &[f64; 12],
    path_length: f64,
    sigma: f64,
) -> StationQuery {
    transom_query_at(
        v,
        t,
        x,
        path_length,
        sigma,
        &dcm_body_to_earth(x[9], x[10], x[11]),
    )
}

/// [`transom_query`] with the body-to-Earth DCM of `x` already computed.
#[inline]
pub fn transom_query_at(
    v: &Vehicle,
    t: f64,
    x: &[f64; 12],
    path_length: f64,
    sigma: f64,
    dcm_be: &Matrix3<f64>,
) -> StationQuery {
    let r_c = v.derived.r_c();
    let v_c = motion_of(x).velocity_at(&r_c);
    StationQuery {
        t,
        xi: v.params.length,
        x_e: Vector3::new(x[6], x[7], x[8]),
        dcm_be: *dcm_be,
        r_c,
        v_c,
        speed: v_c.norm(),
        path_length,
        sigma,
    }
}

/// The name of plant state `k`.
fn state_name(k: usize) -> &'static str {
    if k < 12 {
        RIGID_STATE_NAMES[k]
    } else if k == IDX_PATH {
        "path_length"
    } else {
        APPLIED_NAMES[k - IDX_ACT]
    }
}

/// The Euler angles `phi, theta, psi` of plant state `x` \[rad\].
fn angles_of(x: &[f64; NX]) -> [f64; 3] {
    [x[9], x[10], x[11]]
}

#[inline]
fn motion_of(x: &[f64; 12]) -> BodyMotion {
    BodyMotion {
        v_b: Vector3::new(x[0], x[1], x[2]),
        omega: Vector3::new(x[3], x[4], x[5]),
    }
}

/// Checks an accepted state against the limits of the force models: the incidence limits
/// [`MAX_INCIDENCE`], and the transom's axis inside the cavity section (`|d_t| < R_c(L)`; beyond
/// it the whole transom is out of the cavity and the thin-layer planing law of docs/model.md 2.5 is
/// extrapolated far outside its range). Intermediate Runge-Kutta stages are not checked.
pub fn check_validity(x: &[f64; NX], e: &Evaluation) -> Result<(), PlantError> {
    let (u, v, w) = (x[0], x[1], x[2]);
    for (name, lateral) in [("alpha", w), ("beta", v)] {
        // |atan2(c, u)| <= |c|/u for u > 0: the arctangent only when that bound allows a breach.
        if u > 0.0 && lateral.abs() <= MAX_INCIDENCE * u {
            continue;
        }
        let angle = lateral.atan2(u);
        if angle.abs() > MAX_INCIDENCE {
            return Err(PlantError::new(
                name,
                format!(
                    "{name} = {angle:.4} rad left the validity domain |{name}| <= {MAX_INCIDENCE} rad of the \
                     small-angle force models"
                ),
            ));
        }
    }
    let d = e.section.offset.norm();
    if d >= e.section.radius {
        return Err(PlantError::new(
            "transom_offset",
            format!(
                "transom_offset = {d:.4} m reached the cavity radius R_c(L) = {:.4} m: the transom left the \
                 cavity, outside the validity of the planing model",
                e.section.radius
            ),
        ));
    }
    Ok(())
}

/// Checks the rigid state against the validity domain (finite values, forward speed).
// Inlined: the check runs at every evaluation; the error path is [`state_error`].
#[inline]
pub fn check_state(x: &[f64; 12]) -> Result<(), PlantError> {
    // Every element tested, without an early exit, so that the tests run side by side.
    if x.iter().fold(true, |ok, v| ok & v.is_finite()) && x[0] >= MIN_FORWARD_SPEED {
        return Ok(());
    }
    state_error(x)
}

/// The error of [`check_state`] for a state outside the domain.
#[cold]
#[inline(never)]
fn state_error(x: &[f64; 12]) -> Result<(), PlantError> {
    for (k, xi) in x.iter().enumerate() {
        if !xi.is_finite() {
            let name = RIGID_STATE_NAMES[k];
            return Err(PlantError::new(
                name,
                format!("state {name} is not finite ({xi})"),
            ));
        }
    }
    if x[0] < MIN_FORWARD_SPEED {
        return Err(PlantError::new(
            "u",
            format!(
                "forward speed u = {} m/s is below the validity domain (u >= {MIN_FORWARD_SPEED} m/s)",
                x[0]
            ),
        ));
    }
    Ok(())
}

/// The rigid-body right-hand side with every force subsystem, for a given cavity section at the
/// transom. No heap allocation on success.
///
/// Assembly order (docs/model.md 2.1 eqs. 5-6): thrust, cavitator, fins 1..4, planing, gravity;
/// every wrench in body axes about the c.g. `defl` are the applied deflections in actuator order.
/// Errors name the quantity: a state outside the domain, `sigma` when the cavity at the transom is
/// no wider than the body (`R_c(L) <= R`: the transom is wetted in straight flight and the planing
/// law has no meaning, docs/model.md 1.4 validity), `theta` at the Euler singularity.
pub fn rigid_rhs(
    v: &Vehicle,
    x: &[f64; 12],
    defl: &[f64; 6],
    thrust: f64,
    sigma: f64,
    section: &CavitySection,
) -> Result<Evaluation, PlantError> {
    rigid_rhs_at(v, x, &Attitude::of(x), defl, thrust, sigma, section)
}

/// [`rigid_rhs`] with the attitude of `x` already computed (the plant computes it once per
/// evaluation, for the cavity lookup and the rigid body).
// Inlined so that the evaluation is built in its caller's result, not copied out of a `Result`.
#[inline(always)]
pub fn rigid_rhs_at(
    v: &Vehicle,
    x: &[f64; 12],
    att: &Attitude,
    defl: &[f64; 6],
    thrust: f64,
    sigma: f64,
    section: &CavitySection,
) -> Result<Evaluation, PlantError> {
    let v_c = motion_of(x).velocity_at(&v.derived.r_c());
    let cavitator = CavitatorVelocity {
        v_c,
        speed: v_c.norm(),
    };
    rigid_rhs_with(v, x, att, defl, thrust, sigma, section, &cavitator)
}

/// The cavitator's velocity through the water, body axes \[m/s\], and its magnitude `|v_c|`
/// \[m/s\]: computed once per evaluation for the cavity lookup, the path-length rate and the
/// cavitator force.
#[derive(Debug, Clone, Copy)]
struct CavitatorVelocity {
    v_c: Vector3<f64>,
    speed: f64,
}

/// [`rigid_rhs_at`] with the cavitator velocity of `x` already computed.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rigid_rhs_with(
    v: &Vehicle,
    x: &[f64; 12],
    att: &Attitude,
    defl: &[f64; 6],
    thrust: f64,
    sigma: f64,
    section: &CavitySection,
    cavitator: &CavitatorVelocity,
) -> Result<Evaluation, PlantError> {
    let p = &v.params;
    let d = &v.derived;
    check_state(x)?;
    if section.radius.is_nan() || section.radius <= p.radius {
        return Err(PlantError::new(
            "sigma",
            format!(
                "the cavity no longer clears the transom: R_c(L) = {} m <= R = {} m (sigma = {sigma})",
                section.radius, p.radius
            ),
        ));
    }
    let motion = motion_of(x);
    let dcm_be = &att.dcm_be;
    let cavitator_speed = cavitator.speed;

    let w_thrust = forces::thrust(thrust);
    let w_cav = forces::cavitator_with(
        &forces::cavitator_inputs(p, d, defl[0], defl[1], sigma),
        &cavitator.v_c,
        cavitator.speed,
    );
    let fin_in = FinInputs {
        rho: p.rho,
        radius: p.radius,
        span: p.fin_span,
        chord: p.fin_chord,
        lift_slope: d.fin_lift_slope_cos_sweep,
        drag_coefficient: p.fin_drag_coefficient,
        r_t: d.r_t(),
        deltas: [defl[2], defl[3], defl[4], defl[5]],
    };
    let (w_fins, fin_immersion) = forces::fins(&fin_in, &motion, section);
    let pl_in = PlaningInputs {
        rho: p.rho,
        radius: p.radius,
        coefficient: p.planing_coefficient,
        r_t: d.r_t(),
        drag: p.planing_drag,
    };
    let (w_pl, planing) = forces::planing(&pl_in, motion.v_b.norm(), section);
    let w_g = forces::gravity(d.mass, p.g, dcm_be);
    let total = w_thrust + w_cav + w_fins + w_pl + w_g;
    let rigid_dot = rigid_body_derivatives_at(&v.mass_properties(), x, &total, att)?;
    Ok(Evaluation {
        rigid_dot,
        planing,
        fin_immersion,
        section: *section,
        cavitator_speed,
    })
}

/// The actuators' first-order lags (docs/interfaces.md 3): `d delta/dt = (clamp(cmd) - delta) /
/// tau_act` for the six channels of `x`, written into `dx`, with the commands clamped to
/// `+-delta_max` (the position limit). One formula for the fresh evaluation and for the cached
/// last stage, so that both give the same bits.
#[inline(always)]
fn actuator_rates(p: &PlantParams, inputs: &PlantInputs, x: &[f64; NX], dx: &mut [f64; NX]) {
    for (k, c) in inputs.deflections().iter().enumerate() {
        dx[IDX_ACT + k] = (c.clamp(-p.delta_max, p.delta_max) - x[IDX_ACT + k]) / p.tau_act;
    }
}

/// Every output of the plant FMU (docs/interfaces.md 3).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PlantOutputs {
    /// c.g. velocity, body axes \[m/s\].
    pub u: f64,
    /// c.g. velocity, body axes \[m/s\].
    pub v: f64,
    /// c.g. velocity, body axes \[m/s\].
    pub w: f64,
    /// Roll rate, body axes \[rad/s\].
    pub p: f64,
    /// Pitch rate, body axes \[rad/s\].
    pub q: f64,
    /// Yaw rate, body axes \[rad/s\].
    pub r: f64,
    /// c.g. North position, Earth axes \[m\].
    pub x_n: f64,
    /// c.g. East position, Earth axes \[m\].
    pub y_e: f64,
    /// c.g. depth (Down), Earth axes \[m\].
    pub z_d: f64,
    /// Roll angle (3-2-1) \[rad\].
    pub phi: f64,
    /// Pitch angle (3-2-1) \[rad\].
    pub theta: f64,
    /// Heading (3-2-1) \[rad\].
    pub psi: f64,
    /// Angle of attack `atan2(w, u)` at the c.g. \[rad\].
    pub alpha: f64,
    /// Sideslip `atan2(v, u)` at the c.g. \[rad\].
    pub beta: f64,
    /// Speed `|v_B|` of the c.g. \[m/s\].
    pub speed: f64,
    /// `dV/dt` from the state derivatives \[m/s^2\].
    pub speed_dot: f64,
    /// Magnitude of the planing force at the transom \[N\].
    pub planing_force: f64,
    /// Relative wetted span of fins 1..4 \[-\].
    pub fin_immersion: [f64; 4],
    /// Cavity section radius at the transom \[m\].
    pub cavity_radius_transom: f64,
    /// Offset `|d_t|` of the cavity-section centre from the body axis at the transom \[m\].
    pub transom_offset: f64,
    /// Applied deflections in actuator order \[rad\].
    pub applied: [f64; 6],
}

/// Number of named outputs (see [`PlantOutputs::named`]).
pub const N_OUTPUTS: usize = 29;

/// Names of the plant outputs (docs/interfaces.md 3), in the order of [`PlantOutputs::named`]:
/// the rigid-body states ([`RIGID_STATE_NAMES`]), the incidence, speed and planing quantities,
/// and the applied deflections ([`APPLIED_NAMES`]).
pub const OUTPUT_NAMES: [&str; N_OUTPUTS] = {
    let (x, a) = (RIGID_STATE_NAMES, APPLIED_NAMES);
    [
        x[0],
        x[1],
        x[2],
        x[3],
        x[4],
        x[5],
        x[6],
        x[7],
        x[8],
        x[9],
        x[10],
        x[11],
        "alpha",
        "beta",
        "V",
        "V_dot",
        "planing_force",
        "fin_immersion1",
        "fin_immersion2",
        "fin_immersion3",
        "fin_immersion4",
        "cavity_radius_transom",
        "transom_offset",
        a[0],
        a[1],
        a[2],
        a[3],
        a[4],
        a[5],
    ]
};

impl PlantOutputs {
    /// Builds the outputs from the rigid state, the applied deflections and an evaluation.
    pub fn from_evaluation(x: &[f64; 12], applied: &[f64; 6], e: &Evaluation) -> Self {
        let speed = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        let dv = &e.rigid_dot;
        PlantOutputs {
            u: x[0],
            v: x[1],
            w: x[2],
            p: x[3],
            q: x[4],
            r: x[5],
            x_n: x[6],
            y_e: x[7],
            z_d: x[8],
            phi: x[9],
            theta: x[10],
            psi: x[11],
            alpha: x[2].atan2(x[0]),
            beta: x[1].atan2(x[0]),
            speed,
            speed_dot: (x[0] * dv[0] + x[1] * dv[1] + x[2] * dv[2]) / speed,
            planing_force: e.planing.force,
            fin_immersion: e.fin_immersion,
            cavity_radius_transom: e.section.radius,
            transom_offset: e.section.offset.norm(),
            applied: *applied,
        }
    }

    /// `(FMU variable name, value)` of every output (docs/interfaces.md 3), names from
    /// [`OUTPUT_NAMES`].
    pub fn named(&self) -> [(&'static str, f64); N_OUTPUTS] {
        let a = &self.applied;
        let f = &self.fin_immersion;
        let values = [
            self.u,
            self.v,
            self.w,
            self.p,
            self.q,
            self.r,
            self.x_n,
            self.y_e,
            self.z_d,
            self.phi,
            self.theta,
            self.psi,
            self.alpha,
            self.beta,
            self.speed,
            self.speed_dot,
            self.planing_force,
            f[0],
            f[1],
            f[2],
            f[3],
            self.cavity_radius_transom,
            self.transom_offset,
            a[0],
            a[1],
            a[2],
            a[3],
            a[4],
            a[5],
        ];
        std::array::from_fn(|k| (OUTPUT_NAMES[k], values[k]))
    }
}

/// The 6-DOF plant with its cavity memory (docs/model.md 2). `Clone` + serde: the history buffer is
/// part of the state, so a clone or a postcard round-trip continues bit for bit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Plant {
    vehicle: Vehicle,
    t: f64,
    t_start: f64,
    x: [f64; NX],
    history: History,
    inputs: PlantInputs,
    /// Index `k` of the next history sample `t_start + k history_step` of the adaptive integrator.
    next_sample: u64,
    /// The adaptive integrator's proposal for its next step size \[s\] (0: none yet).
    h_next: f64,
    /// The evaluation at the present `(t, x)` for [`Cached::thrust`] and [`Cached::sigma`]: the
    /// last stage of the last Dormand-Prince step (FSAL), reused for the next step's first stage
    /// and for the outputs. Derived data: rebuilt identically when absent.
    #[serde(skip)]
    cached: Option<Cached>,
    /// The cavity profile at the transom for the last sigma (a cache).
    #[serde(skip)]
    memo: cavity::ProfileMemo,
}

/// The plant evaluated at its present point (see [`Plant`]).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Cached {
    thrust: f64,
    sigma: f64,
    eval: Evaluation,
    /// Rigid-body and path-length derivatives (the actuator part depends on the commands).
    dx: [f64; NX],
    /// The attitude trig at the present point: the next step's [`AttitudeBase`].
    base: AttitudeBase,
}

/// What one evaluation of the plant gives ([`Plant::evaluate_at`]): the evaluation and the
/// derivative of the plant state, as [`Plant::evaluate`] returns them.
type Stage = (Evaluation, [f64; NX]);

/// Settings of [`Plant::step_adaptive`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Adaptive {
    /// Upper bound of the step \[s\] (the FMU's `internal_step`), in `(0, tau_act]`.
    pub max_step: f64,
    /// Relative tolerance of the local error estimate \[-\]; the absolute tolerance of state `i` is
    /// `tolerance * ERROR_SCALE[i]`.
    pub tolerance: f64,
    /// Spacing of the cavity-history samples \[s\] (docs/model.md 1.6: a fixed step `<= 1e-4` s).
    pub history_step: f64,
}

/// Absolute error scale of each state for the adaptive integrator (units of the state): 1 m/s,
/// 1 rad/s, 1 m, 1 rad, 1 m of path, 1 rad per deflection. The error norm is the RMS of the local
/// error over `tolerance * (ERROR_SCALE + |x|)`.
pub const ERROR_SCALE: [f64; NX] = [1.0; NX];

/// Most step attempts of [`Plant::step_adaptive`] in one call (a guard against a step-size
/// collapse; a 1 ms communication step takes one or two).
pub const MAX_ATTEMPTS: usize = 100_000;

fn check_inputs(
    p: &PlantParams,
    u: &PlantInputs,
    memo: &cavity::ProfileMemo,
) -> Result<(), PlantError> {
    for (name, val) in INPUT_NAMES.iter().zip(u.to_array()) {
        if !val.is_finite() {
            return Err(PlantError::new(
                name,
                format!("input {name} is not finite ({val})"),
            ));
        }
    }
    // The profile validates sigma (positive, cavity reaching the transom) and the section formed
    // now must clear the transom when it gets there (docs/model.md 1.4 validity: R' > 0).
    let (r_c, _) = memo.profile(p, p.length, u.sigma)?;
    if r_c.is_nan() || r_c <= p.radius {
        return Err(PlantError::new(
            "sigma",
            format!(
                "sigma = {} is too large: the cavity radius at the transom R_c(L) = {r_c} m does not \
                 clear the body radius R = {} m",
                u.sigma, p.radius
            ),
        ));
    }
    Ok(())
}

impl Plant {
    /// A plant at time `t0` in rigid state `x0` (layout of [`super::rigid_body`]), with the
    /// actuators at the (clamped) commands of `inputs` and the normative straight level past path
    /// as cavity history (docs/model.md 2.6 step 6).
    pub fn new(
        params: PlantParams,
        t0: f64,
        x0: &[f64; 12],
        inputs: &PlantInputs,
    ) -> Result<Self, PlantError> {
        let vehicle = Vehicle::new(params)?;
        check_state(x0)?;
        check_inputs(&vehicle.params, inputs, &cavity::ProfileMemo::default())?;
        let mut x = [0.0; NX];
        x[..12].copy_from_slice(x0);
        let dm = vehicle.params.delta_max;
        for (k, c) in inputs.deflections().iter().enumerate() {
            x[IDX_ACT + k] = c.clamp(-dm, dm);
        }
        let q = transom_query(&vehicle, t0, x0, 0.0, inputs.sigma);
        let p_c0 = q.x_e + q.dcm_be * q.r_c;
        let speed0 = (x0[0] * x0[0] + x0[1] * x0[1] + x0[2] * x0[2]).sqrt();
        let history = cavity::initial_history(
            t0,
            p_c0,
            speed0,
            x0[11],
            inputs.sigma,
            vehicle.params.history_span,
        );
        let plant = Plant {
            vehicle,
            t: t0,
            t_start: t0,
            x,
            history,
            inputs: *inputs,
            next_sample: 1,
            h_next: 0.0,
            cached: None,
            memo: cavity::ProfileMemo::default(),
        };
        // Fail now, not at the first step, if the initial point is outside the domain.
        plant.evaluate(t0, &plant.x, inputs)?;
        Ok(plant)
    }

    /// A plant at the zero-incidence level trim at `(speed, sigma)` ([`super::trim()`]), with the
    /// trim inputs.
    pub fn trimmed(
        params: PlantParams,
        t0: f64,
        speed: f64,
        sigma: f64,
    ) -> Result<Self, PlantError> {
        let tr = super::trim::trim(&params, speed, sigma)?;
        Plant::new(params, t0, &tr.state, &tr.inputs)
    }

    /// Present time \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }
    /// Present plant state (layout in the module documentation).
    pub fn state(&self) -> &[f64; NX] {
        &self.x
    }
    /// The rigid-body part of the state.
    pub fn rigid_state(&self) -> [f64; 12] {
        let mut r = [0.0; 12];
        r.copy_from_slice(&self.x[..12]);
        r
    }
    /// The vehicle (parameters and derived quantities).
    pub fn vehicle(&self) -> &Vehicle {
        &self.vehicle
    }
    /// The cavity history (part of the state).
    pub fn history(&self) -> &History {
        &self.history
    }
    /// The inputs of the last step (or of construction).
    pub fn inputs(&self) -> &PlantInputs {
        &self.inputs
    }

    #[inline]
    fn mode(&self) -> CavityMode<'_> {
        if self.vehicle.params.memory_effect {
            let horizon = self.history.newest_time() - self.vehicle.params.history_span;
            CavityMode::Memory {
                history: &self.history,
                oldest_valid: if horizon < self.t_start {
                    f64::NEG_INFINITY
                } else {
                    horizon
                },
            }
        } else {
            CavityMode::Tube
        }
    }

    /// Evaluates the plant at `(t, x)` with the present history: derivatives and diagnostics.
    /// `t` must not be earlier than the newest history sample minus the delay (RK4 stages are).
    pub fn evaluate(
        &self,
        t: f64,
        x: &[f64; NX],
        inputs: &PlantInputs,
    ) -> Result<(Evaluation, [f64; NX]), PlantError> {
        self.evaluate_at(t, x, inputs, None, None)
    }

    /// [`Plant::evaluate`] as the adaptive integrator evaluates its inner stages: the attitude's
    /// trig from that of the step's start `base` by angle addition ([`Attitude::near`]; a few ulp
    /// from [`Plant::evaluate`], three sine-cosine pairs cheaper).
    pub fn evaluate_near(
        &self,
        t: f64,
        x: &[f64; NX],
        inputs: &PlantInputs,
        base: &AttitudeBase,
    ) -> Result<(Evaluation, [f64; NX]), PlantError> {
        self.evaluate_at(t, x, inputs, Some(base), None)
    }

    /// The evaluation and the derivative at `(t, x)`, the attitude of `x` from `base` when given
    /// (else computed afresh), and written to `base_out` when given, as the base of a step from
    /// `x`.
    ///
    /// The one entry of the right-hand side: on a CPU with AVX2 it runs [`Plant::evaluate_avx2`],
    /// the same code compiled for AVX2 (the FMU is built for baseline x86-64, any importer's
    /// machine). Every function on the way returns this same `Result` type, so that the result
    /// (about 400 bytes) is built once, in the caller's slot, instead of being copied out of one
    /// `Result` into the next.
    #[inline]
    fn evaluate_at(
        &self,
        t: f64,
        x: &[f64; NX],
        inputs: &PlantInputs,
        base: Option<&AttitudeBase>,
        base_out: Option<&mut AttitudeBase>,
    ) -> Result<Stage, PlantError> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above), the only requirement of the function.
            return unsafe { self.evaluate_avx2(t, x, inputs, base, base_out) };
        }
        self.evaluate_body(t, x, inputs, base, base_out)
    }

    /// [`Plant::evaluate_body`] compiled for AVX2, with the force models, the cavity lookup and
    /// the rigid body inlined into it (`#[inline(always)]` on each): three-operand instructions
    /// instead of SSE2's register copies, and the four fins in one 4-lane register. Bit for bit
    /// the results of the baseline build: without `fma` enabled, every operation is the same IEEE
    /// operation in the same order (Rust never contracts `a * b + c` into a fused multiply-add;
    /// checked by a test).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn evaluate_avx2(
        &self,
        t: f64,
        x: &[f64; NX],
        inputs: &PlantInputs,
        base: Option<&AttitudeBase>,
        base_out: Option<&mut AttitudeBase>,
    ) -> Result<Stage, PlantError> {
        self.evaluate_body(t, x, inputs, base, base_out)
    }

    /// The derivative of [`Plant::evaluate_at`] alone, for the callers that keep nothing else
    /// (the inner stages of a step, [`Plant::derivatives`]): an entry of its own, so that the
    /// derivative is built in the caller's slot and the evaluation's diagnostics are never stored
    /// (copying the derivative out of the pair cost a `memcpy` per call).
    #[inline]
    fn derivatives_at(
        &self,
        t: f64,
        x: &[f64; NX],
        inputs: &PlantInputs,
        base: Option<&AttitudeBase>,
    ) -> Result<[f64; NX], PlantError> {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (checked just above), the only requirement of the function.
            return unsafe { self.derivatives_avx2(t, x, inputs, base) };
        }
        self.evaluate_body(t, x, inputs, base, None)
            .map(|(_, dx)| dx)
    }

    /// [`Plant::derivatives_at`] compiled for AVX2 (as [`Plant::evaluate_avx2`]).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn derivatives_avx2(
        &self,
        t: f64,
        x: &[f64; NX],
        inputs: &PlantInputs,
        base: Option<&AttitudeBase>,
    ) -> Result<[f64; NX], PlantError> {
        self.evaluate_body(t, x, inputs, base, None)
            .map(|(_, dx)| dx)
    }

    /// The body of [`Plant::evaluate_at`] and [`Plant::derivatives_at`].
    #[inline(always)]
    fn evaluate_body(
        &self,
        t: f64,
        x: &[f64; NX],
        inputs: &PlantInputs,
        base: Option<&AttitudeBase>,
        base_out: Option<&mut AttitudeBase>,
    ) -> Result<Stage, PlantError> {
        let mut xr = [0.0; 12];
        xr.copy_from_slice(&x[..12]);
        let mut defl = [0.0; 6];
        defl.copy_from_slice(&x[IDX_ACT..IDX_ACT + 6]);
        let att = match base {
            Some(b) => Attitude::near(b, &xr),
            None => Attitude::of(&xr),
        };
        if let Some(out) = base_out {
            *out = att.base(angles_of(x));
        }
        let q = transom_query_at(
            &self.vehicle,
            t,
            &xr,
            x[IDX_PATH],
            inputs.sigma,
            &att.dcm_be,
        );
        let section = cavity::section_with(&self.vehicle.params, &self.memo, self.mode(), &q)?;
        let cavitator = CavitatorVelocity {
            v_c: q.v_c,
            speed: q.speed,
        };
        let e = rigid_rhs_with(
            &self.vehicle,
            &xr,
            &att,
            &defl,
            inputs.thrust,
            inputs.sigma,
            &section,
            &cavitator,
        )?;
        let mut dx = [0.0; NX];
        dx[..12].copy_from_slice(&e.rigid_dot);
        dx[IDX_PATH] = e.cavitator_speed;
        actuator_rates(&self.vehicle.params, inputs, x, &mut dx);
        Ok((e, dx))
    }

    /// The time derivative of the plant state at `(t, x)` under `inputs` (history as it stands).
    pub fn derivatives(
        &self,
        t: f64,
        x: &[f64; NX],
        inputs: &PlantInputs,
    ) -> Result<[f64; NX], PlantError> {
        self.derivatives_at(t, x, inputs, None)
    }

    /// Advances from `t` (which must be the present time) by `h` with fixed RK4 steps of at most
    /// `internal_step`, inputs held constant, pushing a history sample after every internal step.
    ///
    /// On error (validity domain left, cavity not clearing the transom, bad input) the plant stays
    /// at the last successful internal step ([`Plant::time`] says where) and the error names the
    /// quantity. The state never holds NaN.
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        inputs: &PlantInputs,
        internal_step: f64,
    ) -> Result<(), PlantError> {
        self.check_step(t, h, inputs, internal_step, None)?;
        self.inputs = *inputs;
        self.cached = None;
        self.h_next = 0.0;
        let t_end = self.t + h;
        for (ti, hi) in substeps(self.t, t_end, internal_step) {
            let mut failure: Option<PlantError> = None;
            let x_new = {
                let mut f = |tt: f64, xx: &[f64; NX]| match self.derivatives(tt, xx, inputs) {
                    Ok(d) => d,
                    Err(e) => {
                        failure.get_or_insert(e);
                        [0.0; NX]
                    }
                };
                rk4_step(&mut f, ti, &self.x, hi)
            };
            if let Some(e) = failure {
                return Err(e);
            }
            if let Some(k) = x_new.iter().position(|v| !v.is_finite()) {
                let name = state_name(k);
                return Err(PlantError::new(
                    name,
                    format!("state {name} became non-finite"),
                ));
            }
            let t_new = ti + hi;
            let (e, dx) = self.evaluate(t_new, &x_new, inputs)?;
            check_validity(&x_new, &e)?;
            self.push_history(t_new, &x_new, &dx, inputs.sigma);
            self.x = x_new;
            self.t = t_new;
        }
        self.t = t_end;
        Ok(())
    }

    /// Advances from `t` (which must be the present time) by `h` with error-controlled
    /// Dormand-Prince 5(4) steps of at most `settings.max_step`, inputs held constant.
    ///
    /// - **Error control**: a step is accepted when the RMS of its local error estimate over
    ///   `tolerance * (ERROR_SCALE + |x|)` is at most 1; the next step is proposed from it
    ///   ([`step_factor`]) and remembered across calls.
    /// - **Kinks**: when a switching function of the force models
    ///   ([`forces::switching_functions`]: planing contact, fin root and tip leaving the cavity
    ///   wall) changes sign over an accepted step, its root is located on the step's continuous
    ///   extension (Illinois method, to 1e-12 s) and the step is redone to end just past it, so
    ///   that no step integrates across a kink.
    /// - **History**: samples at the fixed times `t_start + k history_step`, from the continuous
    ///   extension (fourth order) and its derivative, whatever the steps.
    ///
    /// Errors and the state reached on error as for [`Plant::step`].
    pub fn step_adaptive(
        &mut self,
        t: f64,
        h: f64,
        inputs: &PlantInputs,
        settings: &Adaptive,
    ) -> Result<(), PlantError> {
        let max_step = settings.max_step;
        self.check_step(t, h, inputs, max_step, Some(settings))?;
        let hs = settings.history_step;
        self.inputs = *inputs;
        let t_end = self.t + h;
        if h == 0.0 {
            return Ok(());
        }
        let (mut e0, mut k1, mut base) = self.present(inputs)?;
        // From here the state may advance before an error: the outputs must then come from the
        // state reached, not from the evaluation at the start of the step.
        self.cached = None;
        let p = &self.vehicle.params;
        let (radius, span) = (p.radius, p.fin_span);
        let mut g0 = forces::switching_functions(radius, span, &e0.section);
        let atol = ERROR_SCALE.map(|s| s * settings.tolerance);
        let mut hn = if self.h_next > 0.0 {
            self.h_next
        } else {
            max_step
        };
        // A step shortened to end on a kink (its size is not a proposal for the next one).
        let mut event_step: Option<f64> = None;
        let mut attempts = 0;
        while self.t < t_end {
            attempts += 1;
            if attempts > MAX_ATTEMPTS {
                return Err(PlantError::new(
                    "tolerance",
                    format!(
                        "the adaptive integrator made {MAX_ATTEMPTS} attempts in one step at t = {} \
                         (step size {hn} s): the tolerance cannot be met",
                        self.t
                    ),
                ));
            }
            let remaining = t_end - self.t;
            let mut hi = event_step.unwrap_or(hn).min(max_step);
            // Land exactly on t_end; never leave a sliver behind.
            let last = hi >= remaining * (1.0 - 1e-9);
            if last {
                hi = remaining;
            }
            let (step, e1, base1) = self.trial(inputs, &k1, hi, &base)?;
            let err = step.error_norm(&self.x, &atol, settings.tolerance);
            // NaN compares false: a non-finite error norm is a rejection too.
            let accepted = err <= 1.0;
            if !accepted {
                hn = hi * step_factor(err).min(0.9);
                event_step = None;
                if hn < 1e-14 * self.t.abs().max(1.0) {
                    return Err(PlantError::new(
                        "tolerance",
                        format!(
                            "the adaptive integrator's step fell below {hn} s at t = {}: the tolerance \
                             cannot be met",
                            self.t
                        ),
                    ));
                }
                continue;
            }
            let g1 = forces::switching_functions(radius, span, &e1.section);
            if event_step.is_none()
                && let Some(theta) = self.first_crossing(&step, &g0, &g1, inputs)?
            {
                // Redo the step to end just past the kink.
                event_step = Some(theta * hi);
                continue;
            }
            let t_new = if last { t_end } else { self.t + hi };
            check_validity(&step.x, &e1)?;
            self.sample_history(&step, t_new, inputs.sigma, hs, &base);
            self.x = step.x;
            self.t = t_new;
            if event_step.is_none() {
                hn = (hi * step_factor(err)).min(max_step);
            }
            event_step = None;
            k1 = step.dx;
            g0 = g1;
            e0 = e1;
            base = base1;
        }
        self.t = t_end;
        self.h_next = hn;
        self.cached = Some(Cached {
            thrust: inputs.thrust,
            sigma: inputs.sigma,
            eval: e0,
            dx: k1,
            base,
        });
        Ok(())
    }

    /// The arguments of [`Plant::step`] and [`Plant::step_adaptive`], checked in this order: `t` is
    /// the present time, `h` is finite and >= 0, the largest internal step `max_step`
    /// (`internal_step`, or the adaptive `max_step`) is in (0, tau_act] (the actuator lag's
    /// stability bound), the `adaptive` settings' tolerance is finite and > 0 and their history
    /// step finite and >= 1e-9 s, and the inputs are valid ([`check_inputs`]). The first failure
    /// is the error.
    fn check_step(
        &self,
        t: f64,
        h: f64,
        inputs: &PlantInputs,
        max_step: f64,
        adaptive: Option<&Adaptive>,
    ) -> Result<(), PlantError> {
        if (t - self.t).abs() > 1e-9 * self.t.abs().max(1.0) {
            return Err(PlantError::new(
                "time",
                format!("step starts at t = {t} but the plant is at t = {}", self.t),
            ));
        }
        if !(h.is_finite() && h >= 0.0) {
            return Err(PlantError::new(
                "step",
                format!("step size must be finite and >= 0, got {h}"),
            ));
        }
        let tau = self.vehicle.params.tau_act;
        if !(max_step.is_finite() && max_step > 0.0 && max_step <= tau) {
            return Err(PlantError::new(
                "internal_step",
                format!(
                    "internal_step must be in (0, tau_act = {tau}] s for a stable actuator lag, got {max_step}"
                ),
            ));
        }
        if let Some(settings) = adaptive {
            if !(settings.tolerance.is_finite() && settings.tolerance > 0.0) {
                return Err(PlantError::new(
                    "tolerance",
                    format!(
                        "tolerance must be finite and > 0, got {}",
                        settings.tolerance
                    ),
                ));
            }
            let hs = settings.history_step;
            // At least 1e-9 s: a smaller spacing would push more than a million samples per
            // millisecond (a hang, not a result).
            if !(hs.is_finite() && hs >= 1e-9) {
                return Err(PlantError::new(
                    "history_step",
                    format!("history_step must be finite and >= 1e-9 s, got {hs}"),
                ));
            }
        }
        check_inputs(&self.vehicle.params, inputs, &self.memo)
    }

    /// The evaluation and derivative at the present point under `inputs`: the cached last stage
    /// when thrust and sigma are those it was computed with (the commands enter only the actuator
    /// derivatives, recomputed here), else a fresh evaluation.
    /// With the attitude base of the present point, for the next step.
    fn present(
        &self,
        inputs: &PlantInputs,
    ) -> Result<(Evaluation, [f64; NX], AttitudeBase), PlantError> {
        match &self.cached {
            Some(c) if c.thrust == inputs.thrust && c.sigma == inputs.sigma => {
                let mut dx = c.dx;
                actuator_rates(&self.vehicle.params, inputs, &self.x, &mut dx);
                Ok((c.eval, dx, c.base))
            }
            _ => {
                let mut base = AttitudeBase::default();
                let (e, dx) = self.evaluate_at(self.t, &self.x, inputs, None, Some(&mut base))?;
                Ok((e, dx, base))
            }
        }
    }

    /// The evaluation of [`Plant::present`] alone (for the outputs).
    fn present_evaluation(&self, inputs: &PlantInputs) -> Result<Evaluation, PlantError> {
        match &self.cached {
            Some(c) if c.thrust == inputs.thrust && c.sigma == inputs.sigma => Ok(c.eval),
            _ => self.evaluate(self.t, &self.x, inputs).map(|(e, _)| e),
        }
    }

    /// One Dormand-Prince trial step of size `h` from the present point (attitude `base`), with
    /// the evaluation and the attitude base at its end. The state is not changed.
    fn trial(
        &self,
        inputs: &PlantInputs,
        k1: &[f64; NX],
        h: f64,
        base: &AttitudeBase,
    ) -> Result<(Dp5Step<NX>, Evaluation, AttitudeBase), PlantError> {
        let mut failure: Option<PlantError> = None;
        let mut last: Option<(Evaluation, AttitudeBase)> = None;
        let mut calls = 0;
        let step = {
            let mut f = |tt: f64, xx: &[f64; NX]| {
                calls += 1;
                // The inner stages from the step's attitude; the last one (at the new point, the
                // next step's first stage and the outputs) exactly as `evaluate`, so that it
                // depends on the new state alone (a restored FMU state continues bit for bit).
                let r = if calls < 6 {
                    self.derivatives_at(tt, xx, inputs, Some(base))
                } else {
                    let mut b = AttitudeBase::default();
                    self.evaluate_at(tt, xx, inputs, None, Some(&mut b))
                        .map(|(e, d)| {
                            last = Some((e, b));
                            d
                        })
                };
                match r {
                    Ok(d) => d,
                    Err(e) => {
                        failure.get_or_insert(e);
                        [0.0; NX]
                    }
                }
            };
            dopri5_step(&mut f, self.t, &self.x, k1, h)
        };
        if let Some(e) = failure {
            return Err(e);
        }
        if let Some(k) = step.x.iter().position(|v| !v.is_finite()) {
            let name = state_name(k);
            return Err(PlantError::new(
                name,
                format!("state {name} became non-finite"),
            ));
        }
        match last {
            Some((e, b)) => Ok((step, e, b)),
            None => Err(PlantError::new(
                "step",
                "internal: no evaluation in the step",
            )),
        }
    }

    /// The fraction `θ` of `step` just past the earliest root of a switching function that changes
    /// sign over it (`None` when none does, or the root lies at the step's start).
    fn first_crossing(
        &self,
        step: &Dp5Step<NX>,
        g0: &[f64; forces::N_SWITCH],
        g1: &[f64; forces::N_SWITCH],
        inputs: &PlantInputs,
    ) -> Result<Option<f64>, PlantError> {
        let crosses = |a: f64, b: f64| a != 0.0 && (a > 0.0) != (b > 0.0);
        if !(0..forces::N_SWITCH).any(|i| crosses(g0[i], g1[i])) {
            return Ok(None);
        }
        let p = &self.vehicle.params;
        let g_at = |theta: f64| -> Result<[f64; forces::N_SWITCH], PlantError> {
            let (x, _) = step.dense(theta);
            let section = self.section_at(step.t + theta * step.h, &x, inputs.sigma)?;
            Ok(forces::switching_functions(p.radius, p.fin_span, &section))
        };
        // Bracket [lo, hi] of the earliest crossing: the earliest root over every component
        // that changes sign, each located by the Illinois method on the continuous extension.
        let tol = 1e-12 / step.h;
        let mut best = 1.0f64;
        for i in (0..forces::N_SWITCH).filter(|&i| crosses(g0[i], g1[i])) {
            let (mut lo, mut hi) = (0.0f64, best);
            let (mut glo, mut ghi) = (g0[i], if best < 1.0 { g_at(best)?[i] } else { g1[i] });
            if !crosses(glo, ghi) {
                continue; // this one crosses after the earliest found so far
            }
            let mut side = 0i8;
            for _ in 0..60 {
                if hi - lo <= tol {
                    break;
                }
                let mut m = (lo * ghi - hi * glo) / (ghi - glo);
                if !(m > lo && m < hi) {
                    m = 0.5 * (lo + hi);
                }
                let gm = g_at(m)?[i];
                if crosses(glo, gm) {
                    hi = m;
                    ghi = gm;
                    if side == 1 {
                        glo *= 0.5;
                    }
                    side = 1;
                } else {
                    lo = m;
                    glo = gm;
                    if side == -1 {
                        ghi *= 0.5;
                    }
                    side = -1;
                }
            }
            best = best.min(hi);
        }
        // A root at the very start (a kink the previous step ended on) is not split again.
        Ok(if best * step.h <= 1e-12 || best >= 1.0 {
            None
        } else {
            Some(best)
        })
    }

    /// The cavity section at the transom for `(t, x)`.
    fn section_at(&self, t: f64, x: &[f64; NX], sigma: f64) -> Result<CavitySection, PlantError> {
        let mut xr = [0.0; 12];
        xr.copy_from_slice(&x[..12]);
        let q = transom_query(&self.vehicle, t, &xr, x[IDX_PATH], sigma);
        cavity::section_with(&self.vehicle.params, &self.memo, self.mode(), &q)
    }

    /// Pushes the history samples of the grid `t_start + k hs` that fall in the accepted step
    /// ending at `t_new`, from its continuous extension. `base`: the attitude at the step's start;
    /// the samples' sines and cosines follow by the angle-addition formulas (the angles move by
    /// |omega| h, milliradians, over a step).
    fn sample_history(
        &mut self,
        step: &Dp5Step<NX>,
        t_new: f64,
        sigma: f64,
        hs: f64,
        base: &AttitudeBase,
    ) {
        let newest = self.history.newest_time();
        loop {
            let tk = self.t_start + self.next_sample as f64 * hs;
            if tk <= newest {
                self.next_sample += 1;
                continue;
            }
            if tk > t_new {
                break;
            }
            let theta = ((tk - step.t) / step.h).clamp(0.0, 1.0);
            let (x, dx) = if tk == t_new {
                (step.x, step.dx)
            } else {
                // The history logs the rigid state and the path length alone: the actuator
                // states (IDX_ACT..) of the continuous extension are not needed (left 0).
                let (mut x, mut dx) = ([0.0; NX], [0.0; NX]);
                for i in 0..IDX_ACT {
                    (x[i], dx[i]) = step.dense_component(theta, i);
                }
                (x, dx)
            };
            let mut xr = [0.0; 12];
            xr.copy_from_slice(&x[..12]);
            let dcm = Attitude::near(base, &xr).dcm_be;
            self.push_history_with(tk, &x, &dx, sigma, &dcm);
            self.next_sample += 1;
        }
    }

    /// Logs the cavitator position, velocity (with acceleration), path length and sigma.
    fn push_history(&mut self, t: f64, x: &[f64; NX], dx: &[f64; NX], sigma: f64) {
        let dcm = dcm_body_to_earth(x[9], x[10], x[11]);
        self.push_history_with(t, x, dx, sigma, &dcm);
    }

    /// [`Plant::push_history`] with the body-to-Earth DCM of `x` given.
    fn push_history_with(
        &mut self,
        t: f64,
        x: &[f64; NX],
        dx: &[f64; NX],
        sigma: f64,
        dcm: &Matrix3<f64>,
    ) {
        let r_c = self.vehicle.derived.r_c();
        let v = Vector3::new(x[0], x[1], x[2]);
        let om = Vector3::new(x[3], x[4], x[5]);
        let vd = Vector3::new(dx[0], dx[1], dx[2]);
        let omd = Vector3::new(dx[3], dx[4], dx[5]);
        let p_c = Vector3::new(x[6], x[7], x[8]) + dcm * r_c;
        let v_c_body = v + om.cross(&r_c);
        let pd = dcm * v_c_body;
        // Inertial acceleration of the cavitator point, body axes, then Earth axes.
        let a_body = vd + om.cross(&v) + omd.cross(&r_c) + om.cross(&om.cross(&r_c));
        let pdd = dcm * a_body;
        let vals = [p_c.x, p_c.y, p_c.z, pd.x, pd.y, pd.z, x[IDX_PATH], sigma];
        let ders = [pd.x, pd.y, pd.z, pdd.x, pdd.y, pdd.z, dx[IDX_PATH], 0.0];
        self.history.push(t, &vals, &ders);
    }

    /// Every output of docs/interfaces.md 3 at the present state and the last inputs.
    pub fn outputs(&self) -> Result<PlantOutputs, PlantError> {
        self.outputs_for(&self.inputs)
    }

    /// Every output at the present state with other inputs (e.g. inputs just set by a master:
    /// `V_dot` depends on the thrust and sigma without delay).
    pub fn outputs_for(&self, inputs: &PlantInputs) -> Result<PlantOutputs, PlantError> {
        check_inputs(&self.vehicle.params, inputs, &self.memo)?;
        let e = self.present_evaluation(inputs)?;
        let mut applied = [0.0; 6];
        applied.copy_from_slice(&self.x[IDX_ACT..IDX_ACT + 6]);
        Ok(PlantOutputs::from_evaluation(
            &self.rigid_state(),
            &applied,
            &e,
        ))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every number of an evaluation and its derivative, as bits.
    fn bits((e, dx): &Stage) -> Vec<u64> {
        let s = &e.section;
        let pl = &e.planing;
        let mut v: Vec<f64> = e.rigid_dot.to_vec();
        v.extend([pl.immersion, pl.alpha_p, pl.force]);
        v.extend(e.fin_immersion);
        v.extend([s.radius, s.dradius_dxi]);
        v.extend(s.offset.iter().chain(s.tangent_aft.iter()));
        v.push(e.cavitator_speed);
        v.extend(dx);
        v.into_iter().map(f64::to_bits).collect()
    }

    /// The right-hand side compiled for AVX2 gives the bits of the baseline (SSE2) build, at the
    /// trim and along a manoeuvre that wets the fins, planes and ages the cavity memory, for the
    /// first stage of a step (fresh attitude) and the inner ones (attitude from a base).
    #[test]
    fn the_right_hand_side_is_the_same_bits_on_every_instruction_set() {
        #[cfg(target_arch = "x86_64")]
        if !std::arch::is_x86_feature_detected!("avx2") {
            eprintln!("no AVX2 on this CPU: only the baseline build runs");
            return;
        }
        let mut plant = Plant::trimmed(PlantParams::default(), 0.0, 75.0, 0.03).unwrap();
        let settings = Adaptive {
            max_step: 1e-3,
            tolerance: 1e-7,
            history_step: 1e-4,
        };
        let mut inputs = *plant.inputs();
        inputs.delta_f = [0.3, -0.1, -0.3, 0.1];
        inputs.delta_c_pitch = -0.3;
        inputs.delta_c_yaw = 0.05;
        let (mut planing, mut checked) = (0, 0);
        for k in 0..400 {
            if plant
                .step_adaptive(k as f64 * 1e-3, 1e-3, &inputs, &settings)
                .is_err()
            {
                break;
            }
            let (t, x) = (plant.time(), *plant.state());
            let mut xr = [0.0; 12];
            xr.copy_from_slice(&x[..12]);
            // A stage's point: a little ahead of the state, its attitude from the state's.
            let base = AttitudeBase::of(&xr);
            let mut ahead = x;
            for (xi, d) in ahead
                .iter_mut()
                .zip(plant.derivatives(t, &x, &inputs).unwrap())
            {
                *xi += 3e-4 * d;
            }
            for (point, b) in [(&x, None), (&ahead, Some(&base))] {
                let mut b_plain = AttitudeBase::default();
                let plain = plant.evaluate_body(t, point, &inputs, b, Some(&mut b_plain));
                #[cfg(target_arch = "x86_64")]
                {
                    let mut b_wide = AttitudeBase::default();
                    // SAFETY: AVX2 was detected at the start of the test.
                    let wide =
                        unsafe { plant.evaluate_avx2(t, point, &inputs, b, Some(&mut b_wide)) };
                    assert_eq!(plain.is_ok(), wide.is_ok(), "t = {t}");
                    if let (Ok(p), Ok(w)) = (&plain, &wide) {
                        assert_eq!(bits(p), bits(w), "t = {t}, base {}", b.is_some());
                        assert_eq!(b_plain, b_wide, "t = {t}");
                    }
                    // SAFETY: as above.
                    let dx_wide = unsafe { plant.derivatives_avx2(t, point, &inputs, b) };
                    assert_eq!(plain.is_ok(), dx_wide.is_ok(), "t = {t}");
                    if let (Ok((_, dx)), Ok(dw)) = (&plain, &dx_wide) {
                        assert_eq!(dx.map(f64::to_bits), dw.map(f64::to_bits), "t = {t}");
                    }
                }
                if let Ok((e, _)) = &plain {
                    planing += usize::from(e.planing.force > 0.0);
                    checked += 1;
                }
            }
        }
        // The manoeuvre reached the regimes the test is about.
        assert!(checked > 50, "{checked} points");
        assert!(planing > 0, "no planing in {checked} points");
    }
}
