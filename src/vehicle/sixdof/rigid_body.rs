//! The 12-state rigid body at the c.g. (docs/model.md 2.1, seed eqs. 1-4, VERIFIED).
//!
//! State layout (indices of `[f64; 12]`): `u v w` (0..3, c.g. velocity, body axes, m/s), `p q r`
//! (3..6, body rates, rad/s), `x_n y_e z_d` (6..9, c.g. position, Earth axes North-East-Down, m),
//! `phi theta psi` (9..12, 3-2-1 Euler angles, rad).
//!
//! Equations: `f_B = m (v_dot + omega x v)`, `m_B = I omega_dot + omega x (I omega)` (body axes,
//! about the c.g., `I = diag(I_xx, I_cg, I_cg)` by axial symmetry); `x_E_dot = DCM_BE v_B`;
//! `phi_dot = p + (q sin phi + r cos phi) tan theta`, `theta_dot = q cos phi - r sin phi`,
//! `psi_dot = (q sin phi + r cos phi)/cos theta`.
//!
//! **Singularity.** The 3-2-1 kinematics are singular at `theta = +-90 deg` (`cos theta = 0`).
//! [`rigid_body_derivatives`] returns an error naming `theta` when `|cos theta| <`
//! [`COS_THETA_MIN`] (about 89.94 deg), instead of producing huge or infinite rates. A
//! supercavitating vehicle never flies there (the cavity model is invalid long before).

use super::PlantError;
use super::cavity::dcm_from_trig;
use super::forces::Wrench;
use nalgebra::{Matrix3, Vector3};

/// Guard of the Euler singularity: `|cos theta|` below this is an error (theta within about 0.06 deg
/// of +-90 deg).
pub const COS_THETA_MIN: f64 = 1e-3;

/// Names of the 12 rigid-body states, as the plant FMU names them (docs/interfaces.md 3).
pub const RIGID_STATE_NAMES: [&str; 12] = [
    "u", "v", "w", "p", "q", "r", "x_n", "y_e", "z_d", "phi", "theta", "psi",
];

/// Mass properties of the rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    /// Mass \[kg\].
    pub mass: f64,
    /// Principal moments of inertia about the c.g. `[I_xx, I_yy, I_zz]`, body axes \[kg m^2\].
    pub inertia: [f64; 3],
}

/// The attitude of a rigid state: the sines and cosines of its 3-2-1 Euler angles and the
/// body-to-Earth DCM, computed once per evaluation of the right-hand side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Attitude {
    /// `sin phi`, `cos phi`.
    pub phi: (f64, f64),
    /// `sin theta`, `cos theta`.
    pub theta: (f64, f64),
    /// `sin psi`, `cos psi`.
    pub psi: (f64, f64),
    /// Body-to-Earth DCM ([`super::cavity::dcm_body_to_earth`]).
    pub dcm_be: Matrix3<f64>,
}

impl Attitude {
    /// The attitude of rigid state `x` (angles at indices 9..12).
    pub fn of(x: &[f64; 12]) -> Attitude {
        let (sf, cf) = x[9].sin_cos();
        let (st, ct) = x[10].sin_cos();
        let (sp, cp) = x[11].sin_cos();
        Attitude {
            phi: (sf, cf),
            theta: (st, ct),
            psi: (sp, cp),
            dcm_be: dcm_from_trig((sf, cf), (st, ct), (sp, cp)),
        }
    }

    /// The [`AttitudeBase`] of this attitude, whose Euler angles are `angles` (`phi`, `theta`,
    /// `psi` \[rad\]): the trig already computed, so that a step's base costs no sine or cosine
    /// when its start was the previous step's end.
    pub fn base(&self, angles: [f64; 3]) -> AttitudeBase {
        AttitudeBase {
            angles,
            trig: [self.phi, self.theta, self.psi],
        }
    }
}

impl Attitude {
    /// The attitude of rigid state `x` from that of a nearby state `base` (within a step of
    /// it): the sines and cosines by the angle-addition formulas ([`sin_cos_near`]), a few ulp from
    /// [`Attitude::of`] and a fraction of its cost.
    // Always inlined, the three angles written out (not `array::from_fn`, which the inliner left
    // as a call in the plant's right-hand side, 140 instructions a call).
    #[inline(always)]
    pub fn near(base: &AttitudeBase, x: &[f64; 12]) -> Attitude {
        let (b, a) = (&base.trig, &base.angles);
        let t = [
            sin_cos_near(b[0], a[0], x[9]),
            sin_cos_near(b[1], a[1], x[10]),
            sin_cos_near(b[2], a[2], x[11]),
        ];
        Attitude {
            phi: t[0],
            theta: t[1],
            psi: t[2],
            dcm_be: dcm_from_trig(t[0], t[1], t[2]),
        }
    }
}

/// The Euler angles of a state and their `(sin, cos)`: the base of [`Attitude::near`].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AttitudeBase {
    /// `phi`, `theta`, `psi` \[rad\].
    pub angles: [f64; 3],
    /// Their `(sin, cos)`.
    pub trig: [(f64, f64); 3],
}

impl AttitudeBase {
    /// The base at rigid state `x`.
    pub fn of(x: &[f64; 12]) -> AttitudeBase {
        let angles = [x[9], x[10], x[11]];
        AttitudeBase {
            angles,
            trig: angles.map(f64::sin_cos),
        }
    }
}

/// `(sin b, cos b)` from `(sin a, cos a)` of a nearby angle `a` by the angle-addition formulas,
/// with `sin d` and `cos d` of `d = b - a` from their Taylor series when `|d| <= 0.01` rad
/// (truncation below 1e-23, round-off a few ulp); `b.sin_cos()` otherwise.
#[inline]
pub fn sin_cos_near((sa, ca): (f64, f64), a: f64, b: f64) -> (f64, f64) {
    // The Taylor coefficients 1/k! as constants: the series in multiplications alone (dividing by
    // 6, 20, 42, ... cost six divisions per angle, 18 per evaluation, most of the attitude's time).
    const S3: f64 = 1.0 / 6.0;
    const S5: f64 = 1.0 / 120.0;
    const S7: f64 = 1.0 / 5040.0;
    const C4: f64 = 1.0 / 24.0;
    const C6: f64 = 1.0 / 720.0;
    const C8: f64 = 1.0 / 40320.0;
    let d = b - a;
    if d.abs() > 0.01 {
        return b.sin_cos();
    }
    let d2 = d * d;
    let sd = d * (1.0 - d2 * (S3 - d2 * (S5 - d2 * S7)));
    let cd = 1.0 - d2 * (0.5 - d2 * (C4 - d2 * (C6 - d2 * C8)));
    (sa * cd + ca * sd, ca * cd - sa * sd)
}

/// The time derivative of the 12 rigid-body states under the wrench `w` (body axes, about the
/// c.g.). Errors name `theta` at the Euler singularity.
pub fn rigid_body_derivatives(
    mp: &MassProperties,
    x: &[f64; 12],
    w: &Wrench,
) -> Result<[f64; 12], PlantError> {
    rigid_body_derivatives_at(mp, x, w, &Attitude::of(x))
}

/// [`rigid_body_derivatives`] with the attitude of `x` already computed.
#[inline(always)]
pub fn rigid_body_derivatives_at(
    mp: &MassProperties,
    x: &[f64; 12],
    w: &Wrench,
    att: &Attitude,
) -> Result<[f64; 12], PlantError> {
    let v = Vector3::new(x[0], x[1], x[2]);
    let om = Vector3::new(x[3], x[4], x[5]);
    let theta = x[10];
    let (st, ct) = att.theta;
    if ct.abs() < COS_THETA_MIN {
        return Err(PlantError::new(
            "theta",
            format!(
                "pitch angle theta = {theta} rad is at the 3-2-1 Euler singularity (|cos theta| < {COS_THETA_MIN})"
            ),
        ));
    }
    let i = Vector3::from(mp.inertia);
    let h = i.component_mul(&om);
    let v_dot = w.force / mp.mass - om.cross(&v);
    let om_dot = (w.moment - om.cross(&h)).component_div(&i);
    let pos_dot = att.dcm_be * v;
    let (sf, cf) = att.phi;
    let qs_rc = x[4] * sf + x[5] * cf;
    Ok([
        v_dot.x,
        v_dot.y,
        v_dot.z,
        om_dot.x,
        om_dot.y,
        om_dot.z,
        pos_dot.x,
        pos_dot.y,
        pos_dot.z,
        x[3] + qs_rc * st / ct,
        x[4] * cf - x[5] * sf,
        qs_rc / ct,
    ])
}
