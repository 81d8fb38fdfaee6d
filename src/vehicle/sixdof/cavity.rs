//! The cavity: the steady Logvinovich profile (docs/model.md 1.4, defined once in
//! [`crate::vehicle::logvinovich`]) and the cavity section at a body station, with memory
//! (docs/model.md 2.6), as a straight tube, or frozen (d = 0, for trim and linearization).
//!
//! # The memory model (docs/model.md 2.6; principle VERIFIED, implementation RECONSTRUCTED)
//!
//! The plant logs the inertial cavitator path in a [`History`] whose channels are
//! [`HIST_WIDTH`] = 8 values per sample:
//!
//! | index | channel | derivative pushed with it |
//! |---|---|---|
//! | 0..3 | `p_c`, cavitator position, Earth axes (N, E, D) \[m\] | `p_c_dot` |
//! | 3..6 | `p_c_dot`, cavitator inertial velocity, Earth axes \[m/s\] | cavitator acceleration |
//! | 6 | `s`, cumulative cavitator path length \[m\] | `|p_c_dot|` |
//! | 7 | `sigma`, cavitation number at formation \[-\] | 0 |
//!
//! The section a distance `xi` aft of the cavitator was formed at the time `t_f` at which the
//! cavitator was a path length `xi` behind its present position: `s(t) - s(t_f) = xi` (at
//! constant speed, `t - t_f = xi / V`). Its centre is `p_c(t_f)` (optionally risen by `g tau^2/2`),
//! its radius is the steady profile at `x = xi` with the sigma stored at `t_f`, and the aft-pointing
//! tangent of the cavity centreline there is `-p_c_dot(t_f)/|p_c_dot(t_f)|`.
//!
//! The normative initial history is the level straight past path
//! `p_c(t) = p_c(0) + t |v(0)| [cos psi0, sin psi0, 0]` for `t < 0`, see [`initial_history`]. The
//! first sample carries that path's velocity; if the initial state is not consistent with it (for
//! example a non-zero `q(0)`, which moves the cavitator at `t = 0` differently), the difference is
//! blended in over the first internal step.

use super::PlantError;
use super::params::PlantParams;
use crate::integrate::History;
use crate::vehicle::logvinovich::{Closed, Scales};
use nalgebra::{Matrix3, Vector3};
use std::cell::Cell;

/// Number of history channels (see the module documentation).
pub const HIST_WIDTH: usize = 8;

/// The steady cavity profile `(R_c, dR_c/dxi)` at a distance `xi` aft of the cavitator for
/// cavitation number `sigma` (docs/model.md 1.4, RECONSTRUCTED): the Logvinovich profile of
/// [`crate::vehicle::logvinovich`], shared with the longitudinal benchmark.
///
/// `R_c` in m, `dR_c/dxi` dimensionless (the wall contraction rate seen by a body station moving at
/// speed `V` is `V dR_c/dxi`). Errors name `sigma` when the profile does not exist (sigma not in
/// (0, 0.64), or the cavity closes ahead of the station: `1 - a |K1|^(40/17) <= 0`).
pub fn profile(p: &PlantParams, xi: f64, sigma: f64) -> Result<(f64, f64), PlantError> {
    // The plant's own checks, which differ from the benchmark's (and are kept, with their
    // messages and results): sigma first; `L_c <= 0` without NaN (a NaN `L_c` fails the station's
    // check instead); no check of `a = 1 - 4.5 sigma/(1 + sigma)`, so 0.2857 < sigma < 0.64 gives
    // a profile (with a < 0) where the benchmark refuses one.
    if !(sigma.is_finite() && sigma > 0.0) {
        return Err(PlantError::new(
            "sigma",
            format!("cavitation number sigma must be finite and > 0, got {sigma}"),
        ));
    }
    let scales = Scales::new(p.cavitator_radius, p.c_x0, sigma);
    if scales.l_c <= 0.0 {
        return Err(PlantError::new(
            "sigma",
            format!("cavity length scale L_c = R_n (1.92/sigma - 3) <= 0 at sigma = {sigma}"),
        ));
    }
    let station = scales
        .at(xi, p.cavity_variant)
        .map_err(|Closed { radicand, .. }| {
            PlantError::new(
                "sigma",
                format!(
                    "the cavity closes ahead of the station {xi} m aft of the cavitator at sigma = \
                     {sigma} (1 - a|K1|^(40/17) = {radicand} <= 0)"
                ),
            )
        })?;
    Ok((station.r_c, station.dr_dxi))
}

/// The last [`profile`] evaluated, for one parameter set: the plant asks for the profile at the
/// transom with the same sigma over and over (a constant input stored in the history), and each
/// evaluation costs two transcendental functions. A cache only: clones start empty, and it never
/// makes two plants unequal.
#[derive(Debug, Clone)]
pub struct ProfileMemo(Cell<[f64; 4]>);

impl Default for ProfileMemo {
    fn default() -> Self {
        // NaN keys match nothing.
        ProfileMemo(Cell::new([f64::NAN; 4]))
    }
}

impl PartialEq for ProfileMemo {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl ProfileMemo {
    /// [`profile`]`(p, xi, sigma)`, from the memo when `(xi, sigma)` are those of the last call.
    /// `p` must be the same parameter set at every call.
    // Always inlined (the lookup, not `profile` on a miss): the plant's right-hand side calls it
    // from code compiled for its own instruction set (`Plant::evaluate_avx2`).
    #[inline(always)]
    pub fn profile(&self, p: &PlantParams, xi: f64, sigma: f64) -> Result<(f64, f64), PlantError> {
        let [mx, ms, r, dr] = self.0.get();
        if mx == xi && ms == sigma {
            return Ok((r, dr));
        }
        let (r, dr) = profile(p, xi, sigma)?;
        self.0.set([xi, sigma, r, dr]);
        Ok((r, dr))
    }
}

/// The cavity cross-section at a body station, as the force models see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CavitySection {
    /// Section radius `R_c(xi)` \[m\].
    pub radius: f64,
    /// Profile slope `dR_c/dxi` at the station \[-\] (negative aft of the maximum radius).
    pub dradius_dxi: f64,
    /// Offset `d` from the body axis to the section centre, body axes (x component 0) \[m\].
    pub offset: Vector3<f64>,
    /// Aft-pointing unit tangent of the cavity centreline at the section, body axes \[-\].
    pub tangent_aft: Vector3<f64>,
}

/// How the cavity section is obtained.
#[derive(Debug, Clone, Copy)]
pub enum CavityMode<'a> {
    /// Memory (docs/model.md 2.6): from the logged cavitator path.
    Memory {
        /// The logged path (channels in the module documentation).
        history: &'a History,
        /// Formation times earlier than this are no longer stored (pruned).
        oldest_valid: f64,
    },
    /// No memory: a straight tube along `-v_c` from the cavitator (docs/interfaces.md 3).
    Tube,
    /// Memory frozen: offset d = 0, tangent `-x`, radius at the current sigma (linearization and
    /// trim, docs/interfaces.md 4).
    Frozen,
}

/// 3-2-1 direction cosine matrix from body to Earth axes (`x_E_dot = DCM_BE v_B`).
pub fn dcm_body_to_earth(phi: f64, theta: f64, psi: f64) -> Matrix3<f64> {
    dcm_from_trig(phi.sin_cos(), theta.sin_cos(), psi.sin_cos())
}

/// [`dcm_body_to_earth`] from the `(sin, cos)` of phi, theta and psi.
#[inline]
pub fn dcm_from_trig(
    (sf, cf): (f64, f64),
    (st, ct): (f64, f64),
    (sp, cp): (f64, f64),
) -> Matrix3<f64> {
    Matrix3::new(
        ct * cp,
        sf * st * cp - cf * sp,
        cf * st * cp + sf * sp,
        ct * sp,
        sf * st * sp + cf * cp,
        cf * st * sp - sf * cp,
        -st,
        sf * ct,
        cf * ct,
    )
}

/// What the cavity lookup needs of the vehicle at the present instant.
#[derive(Debug, Clone, Copy)]
pub struct StationQuery {
    /// Present time \[s\].
    pub t: f64,
    /// Distance aft of the cavitator \[m\].
    pub xi: f64,
    /// c.g. position, Earth axes \[m\].
    pub x_e: Vector3<f64>,
    /// Body-to-Earth DCM.
    pub dcm_be: Matrix3<f64>,
    /// Cavitator position from the c.g., body axes \[m\].
    pub r_c: Vector3<f64>,
    /// Cavitator velocity relative to the water, body axes \[m/s\].
    pub v_c: Vector3<f64>,
    /// Its magnitude `|v_c|` \[m/s\].
    pub speed: f64,
    /// Present cumulative cavitator path length \[m\].
    pub path_length: f64,
    /// Present cavitation number \[-\].
    pub sigma: f64,
}

/// The cavity section at station `q.xi`. No heap allocation.
pub fn section(
    p: &PlantParams,
    mode: CavityMode<'_>,
    q: &StationQuery,
) -> Result<CavitySection, PlantError> {
    section_with(p, &ProfileMemo::default(), mode, q)
}

/// [`section`] with the profile taken through `memo`.
#[inline(always)]
pub fn section_with(
    p: &PlantParams,
    memo: &ProfileMemo,
    mode: CavityMode<'_>,
    q: &StationQuery,
) -> Result<CavitySection, PlantError> {
    match mode {
        CavityMode::Frozen => {
            let (radius, dradius_dxi) = memo.profile(p, q.xi, q.sigma)?;
            Ok(CavitySection {
                radius,
                dradius_dxi,
                offset: Vector3::zeros(),
                tangent_aft: -Vector3::x(),
            })
        }
        CavityMode::Tube => {
            let (radius, dradius_dxi) = memo.profile(p, q.xi, q.sigma)?;
            let vc = q.speed;
            if !vc.is_finite() {
                return Err(PlantError::new(
                    "V",
                    format!("cavitator speed {vc} m/s is not finite (the state overflowed)"),
                ));
            }
            if vc <= 0.0 {
                return Err(PlantError::new(
                    "V",
                    "cavitator speed is zero: no cavity direction",
                ));
            }
            let dir = q.v_c / vc;
            // Tube axis point xi behind the cavitator minus the body-axis point xi behind it.
            let mut offset = q.xi * (Vector3::x() - dir);
            offset.x = 0.0;
            Ok(CavitySection {
                radius,
                dradius_dxi,
                offset,
                tangent_aft: -dir,
            })
        }
        CavityMode::Memory {
            history,
            oldest_valid,
        } => memory_section(p, memo, history, oldest_valid, q),
    }
}

#[inline(always)]
fn memory_section(
    p: &PlantParams,
    memo: &ProfileMemo,
    history: &History,
    oldest_valid: f64,
    q: &StationQuery,
) -> Result<CavitySection, PlantError> {
    let target = q.path_length - q.xi;
    let speed_now = q.speed;
    if !speed_now.is_finite() {
        return Err(PlantError::new(
            "V",
            format!("cavitator speed {speed_now} m/s is not finite (the state overflowed)"),
        ));
    }
    if speed_now <= 1e-6 {
        return Err(PlantError::new(
            "V",
            format!(
                "cavitator speed {speed_now} m/s is zero to 1e-6 m/s: the cavity memory cannot be aged"
            ),
        ));
    }
    // Newton iteration on s(t_f) = s(t) - xi on the path-length channel, with the slope of its
    // interpolant (ds/dt = |p_c_dot|). An iterate that is expected to converge is read with every
    // channel at once (its channel 6 is `eval_channel`'s value bit for bit): the usual lookup is
    // the guess, one step, and that read.
    let mut t_f = q.t - q.xi / speed_now;
    let tol = 1e-13 * q.path_length.abs().max(1.0) + 1e-12;
    let mut seg = history.segment(t_f);
    let (s0, mut ds) = history.channel_at(&seg, 6);
    let mut err = s0 - target;
    let mut read: Option<[f64; HIST_WIDTH]> = None;
    for _ in 0..40 {
        if err.abs() <= tol {
            break;
        }
        let sp = if ds > 1e-6 { ds } else { speed_now };
        t_f -= err / sp;
        seg = history.segment(t_f);
        let all: [f64; HIST_WIDTH] = history.array_at(&seg);
        err = all[6] - target;
        if err.abs() <= tol {
            read = Some(all);
            break;
        }
        ds = history.channel_at(&seg, 6).1;
    }
    let converged = err.abs() <= tol;
    if !converged || !t_f.is_finite() {
        return Err(no_section_age(q.xi, q.t));
    }
    if t_f < oldest_valid {
        return Err(PlantError::new(
            "cavity_age",
            format!(
                "cavity memory: the section at the transom is {} s old, older than the stored history \
                 (history_span too short for the present speed)",
                q.t - t_f
            ),
        ));
    }
    if t_f > history.newest_time() {
        return Err(PlantError::new(
            "internal_step",
            format!(
                "cavity memory: the section age {} s is shorter than the internal step",
                q.t - t_f
            ),
        ));
    }
    // The guess itself converged: its segment is still the one to read.
    let ch = read.unwrap_or_else(|| history.array_at(&seg));
    let tau = q.t - t_f;
    let mut centre = Vector3::new(ch[0], ch[1], ch[2]);
    if p.buoyant_drift {
        // Buoyant rise of the section: up = -z in Earth axes (docs/model.md 2.6 step 3).
        centre.z -= 0.5 * p.g * tau * tau;
    }
    let vel = Vector3::new(ch[3], ch[4], ch[5]);
    let vn = vel.norm();
    if vn.is_nan() || vn <= 0.0 {
        return Err(PlantError::new(
            "V",
            "cavity memory: the stored cavitator velocity is zero",
        ));
    }
    let sigma_f = ch[7];
    let (radius, dradius_dxi) = memo.profile(p, q.xi, sigma_f)?;
    // Body-axis point at the station, Earth axes.
    let axis = q.x_e + q.dcm_be * (q.r_c - q.xi * Vector3::x());
    let dcm_eb = q.dcm_be.transpose();
    let mut offset = dcm_eb * (centre - axis);
    offset.x = 0.0;
    let tangent_aft = -(dcm_eb * vel) / vn;
    Ok(CavitySection {
        radius,
        dradius_dxi,
        offset,
        tangent_aft,
    })
}

/// The error of a lookup that found no section age for the station `xi` \[m\] at time `t` \[s\].
// Its own function, with the values passed by value: a message formatted in place borrows the
// station query's fields, which keeps the whole query in memory on the hot path too.
#[cold]
fn no_section_age(xi: f64, t: f64) -> PlantError {
    PlantError::new(
        "cavity_age",
        format!(
            "cavity memory: no section age found for the station {xi} m aft of the cavitator at t = {t}"
        ),
    )
}

/// The normative initial history (docs/model.md 2.6 step 6): the level straight past path through
/// the cavitator position `p_c0` (Earth axes) at speed `speed0 = |v(0)|` on heading `psi0`, with
/// path length 0 and cavitation number `sigma0` at `t0`.
pub fn initial_history(
    t0: f64,
    p_c0: Vector3<f64>,
    speed0: f64,
    psi0: f64,
    sigma0: f64,
    keep: f64,
) -> History {
    let (sp, cp) = psi0.sin_cos();
    let vel = [speed0 * cp, speed0 * sp, 0.0];
    let x0 = [p_c0.x, p_c0.y, p_c0.z, vel[0], vel[1], vel[2], 0.0, sigma0];
    let slope = [vel[0], vel[1], vel[2], 0.0, 0.0, 0.0, speed0, 0.0];
    History::new(t0, &x0, &slope, &slope, keep)
}
