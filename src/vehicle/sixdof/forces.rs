//! Force and moment subsystems. Each takes typed inputs and returns a [`Wrench`]: a force and a
//! moment **in body axes, about the c.g.** (moments as `r x F` with `r` from the c.g. to the point
//! of application; the seed's "force x arm" form with arms pointing to the c.g. is the same thing,
//! docs/model.md 2.1).
//!
//! Assembly order (docs/model.md 2.1 eq. 5-6, the order of [`super::plant::rigid_rhs`]): thrust,
//! cavitator, fins 1..4, planing, gravity.

use super::cavity::CavitySection;
use super::params::{CavitatorModel, Derived, PlantParams};
use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

/// A force and a moment, body axes, about the c.g.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    /// Force, body axes \[N\].
    pub force: Vector3<f64>,
    /// Moment about the c.g., body axes \[N m\].
    pub moment: Vector3<f64>,
}

impl Wrench {
    /// The zero wrench.
    #[inline]
    pub fn zero() -> Self {
        Wrench {
            force: Vector3::zeros(),
            moment: Vector3::zeros(),
        }
    }

    /// A force applied at `r` (from the c.g., body axes).
    #[inline]
    pub fn at(r: &Vector3<f64>, force: Vector3<f64>) -> Self {
        Wrench {
            force,
            moment: r.cross(&force),
        }
    }
}

impl std::ops::Add for Wrench {
    type Output = Wrench;
    #[inline]
    fn add(self, o: Wrench) -> Wrench {
        Wrench {
            force: self.force + o.force,
            moment: self.moment + o.moment,
        }
    }
}

/// Rigid-body motion relative to the (still) water, body axes at the c.g.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodyMotion {
    /// Velocity of the c.g. `[u, v, w]`, body axes \[m/s\].
    pub v_b: Vector3<f64>,
    /// Angular velocity `[p, q, r]`, body axes \[rad/s\].
    pub omega: Vector3<f64>,
}

impl BodyMotion {
    /// Velocity of the body point at `r` (from the c.g., body axes), body axes \[m/s\].
    #[inline]
    pub fn velocity_at(&self, r: &Vector3<f64>) -> Vector3<f64> {
        self.v_b + self.omega.cross(r)
    }
}

/// Thrust `f_t = [T, 0, 0]` along body x through the c.g. (docs/model.md 2.7): no moment.
#[inline]
pub fn thrust(t: f64) -> Wrench {
    Wrench {
        force: Vector3::new(t, 0.0, 0.0),
        moment: Vector3::zeros(),
    }
}

/// Inputs of the cavitator force (docs/model.md 2.3).
#[derive(Debug, Clone, Copy)]
pub struct CavitatorInputs {
    /// Force model.
    pub model: CavitatorModel,
    /// Water density \[kg/m^3\].
    pub rho: f64,
    /// Disk area `pi R_n^2` \[m^2\].
    pub area: f64,
    /// Drag coefficient `C_x = C_x0 (1 + sigma)` at the present sigma \[-\].
    pub c_x: f64,
    /// Cavitator position from the c.g., body axes \[m\].
    pub r_c: Vector3<f64>,
    /// Pitch deflection `delta_c,p` \[rad\] (positive: force up, along -z).
    pub delta_pitch: f64,
    /// Yaw deflection `delta_c,y` \[rad\] (positive: force along -y).
    pub delta_yaw: f64,
}

/// The cavitator wrench (docs/model.md 2.3), applied at `r_c`.
///
/// `BenchmarkLift`: `f_c = -q_c A C_x [1, alpha_y, alpha_p]` with `alpha_p = w_c/|v_c| + delta_p`,
/// `alpha_y = v_c/|v_c| + delta_y`. `DiskNormal`: `f_c = -q_c A C_x cos(alpha_c) n` with the disk
/// normal `n = [cos dp cos dy, cos dp sin dy, sin dp]` (body axes) and `cos(alpha_c) = v_c.n/|v_c|`.
/// `v_c` (body axes) is the cavitator's velocity through the water; the caller guarantees
/// `|v_c| > 0`.
pub fn cavitator(inp: &CavitatorInputs, motion: &BodyMotion) -> Wrench {
    let vc = motion.velocity_at(&inp.r_c);
    cavitator_with(inp, &vc, vc.norm())
}

/// [`cavitator`] with the cavitator's velocity `vc` (body axes) \[m/s\] and its magnitude `speed`
/// already computed (the plant needs them for the cavity lookup too).
#[inline]
pub fn cavitator_with(inp: &CavitatorInputs, vc: &Vector3<f64>, speed: f64) -> Wrench {
    let qa = 0.5 * inp.rho * speed * speed * inp.area * inp.c_x;
    let force = match inp.model {
        CavitatorModel::BenchmarkLift => {
            let a_p = vc.z / speed + inp.delta_pitch;
            let a_y = vc.y / speed + inp.delta_yaw;
            -qa * Vector3::new(1.0, a_y, a_p)
        }
        CavitatorModel::DiskNormal => {
            let (sp, cp) = inp.delta_pitch.sin_cos();
            let (sy, cy) = inp.delta_yaw.sin_cos();
            let n = Vector3::new(cp * cy, cp * sy, sp);
            let cos_a = vc.dot(&n) / speed;
            -qa * cos_a * n
        }
    };
    Wrench::at(&inp.r_c, force)
}

/// Roll angle `phi_i` of fin `i` (0-based) in the "+" layout, measured from +y toward +z
/// (docs/model.md 2.4): fin 1 starboard (0), fin 2 bottom (90 deg), fin 3 port, fin 4 top.
pub const FIN_ROLL_ANGLES: [f64; 4] = [0.0, 0.5 * PI, PI, 1.5 * PI];

/// Radial unit vector `e_i = [0, cos phi_i, sin phi_i]` of fin `i`, body axes. Exact zeros are
/// used for the four "+" angles so that the layout's mirror symmetries hold bit for bit.
#[inline(always)]
pub fn fin_radial(i: usize) -> Vector3<f64> {
    match i {
        0 => Vector3::new(0.0, 1.0, 0.0),
        1 => Vector3::new(0.0, 0.0, 1.0),
        2 => Vector3::new(0.0, -1.0, 0.0),
        _ => Vector3::new(0.0, 0.0, -1.0),
    }
}

/// Body-fixed (undeflected) normal `n_i = x x e_i = [0, -sin phi_i, cos phi_i]` of fin `i`, body
/// axes.
#[inline(always)]
pub fn fin_normal(i: usize) -> Vector3<f64> {
    Vector3::x().cross(&fin_radial(i))
}

/// Wetted span of a fin (docs/model.md 2.4): `s_w = clamp(R + s - max(R, r*), 0, s)` with the
/// radius `r* = e.d + sqrt(R_c^2 - |d|^2 + (e.d)^2)` at which the fin leaves the cavity. Returns
/// `(s_w, max(R, r*))`. Fully wetted (`s_w = s`, root at `R`) when the root of the square root is
/// not positive or the body axis lies outside the section (`|d| >= R_c`): a documented
/// simplification. The clamps are the seed's slope discontinuities.
#[inline(always)]
pub fn wetted_span(
    radius: f64,
    span: f64,
    e: &Vector3<f64>,
    section: &CavitySection,
) -> (f64, f64) {
    let d = &section.offset;
    let ed = e.dot(d);
    let d2 = d.norm_squared();
    let disc = section.radius * section.radius - d2 + ed * ed;
    if disc <= 0.0 || d2 >= section.radius * section.radius {
        return (span, radius);
    }
    let r_star = ed + disc.sqrt();
    let root = radius.max(r_star);
    ((radius + span - root).clamp(0.0, span), root)
}

/// Number of switching functions of the force models ([`switching_functions`]).
pub const N_SWITCH: usize = 9;

/// The switching functions of the force models at a section: where one of them changes sign, a
/// force is continuous but its slope jumps (a kink), so an integrator step must end there rather
/// than integrate across it (docs/model.md 2.4-2.5). In order: the planing immersion
/// `h = |d| + R - R_c` (planing iff > 0, [`planing`]); then per fin `r* - R` (the fin root leaves
/// the cavity wall: the `max(R, r*)` of [`wetted_span`]) and `R + s - r*` (the fin tip leaves it:
/// the clamp at 0). `r*` as in [`wetted_span`], with a negative square-root argument taken as 0.
pub fn switching_functions(radius: f64, span: f64, section: &CavitySection) -> [f64; N_SWITCH] {
    let d = &section.offset;
    let d2 = d.norm_squared();
    let mut g = [0.0; N_SWITCH];
    g[0] = d2.sqrt() + radius - section.radius;
    let r2 = section.radius * section.radius - d2;
    for i in 0..4 {
        let ed = fin_radial(i).dot(d);
        let r_star = ed + (r2 + ed * ed).max(0.0).sqrt();
        g[1 + 2 * i] = r_star - radius;
        g[2 + 2 * i] = radius + span - r_star;
    }
    g
}

/// Inputs of the fin forces (docs/model.md 2.4).
#[derive(Debug, Clone, Copy)]
pub struct FinInputs {
    /// Water density \[kg/m^3\].
    pub rho: f64,
    /// Body radius `R` (fin root) \[m\].
    pub radius: f64,
    /// Fin span `s` \[m\].
    pub span: f64,
    /// Fin chord `c` \[m\].
    pub chord: f64,
    /// Calibrated `C_La,f cos(Lambda)` \[1/rad\].
    pub lift_slope: f64,
    /// Profile drag coefficient `C_D0,f` \[-\].
    pub drag_coefficient: f64,
    /// Transom centre from the c.g., body axes \[m\].
    pub r_t: Vector3<f64>,
    /// Applied deflections `delta_f^1..4` \[rad\].
    pub deltas: [f64; 4],
}

/// The four fins' wrench and their relative immersions `eta_i = s_w,i / s`.
///
/// Per fin: `v_f = v_B + omega x r_f` at `r_f = r_t + r_cp e_i` with `r_cp = max(R, r*) + s_w/2`,
/// `alpha = delta_i + v_f.n_i/|v_f|`, force `-1/2 rho |v_f|^2 c s_w C_La cos(Lambda) alpha n_i`
/// plus the optional drag `1/2 rho |v_f|^2 c s_w C_D0 (-v_f/|v_f|)`, all body axes.
#[inline(always)]
pub fn fins(inp: &FinInputs, motion: &BodyMotion, section: &CavitySection) -> (Wrench, [f64; 4]) {
    // The four fins side by side, one array lane per fin, one pass per quantity and no early exit
    // (a fin that is dry or at rest gets a zero force through `active`): their square roots and
    // divisions are independent and pair up in SIMD registers instead of forming one chain of
    // four (issue 11: the fins were a third of the RHS). The "+" layout's axes
    // e_i = [0, c_i, s_i] and n_i = [0, -s_i, c_i], (c_i, s_i) = (1, 0), (0, 1), (-1, 0), (0, -1),
    // are written out: each product with c_i or s_i is the term itself, its negation or absent,
    // which is the per-fin formula above operation for operation ([`wetted_span`],
    // `velocity_at`, `norm`) without the multiplications by 0 and 1.
    fn lanes(f: impl FnMut(usize) -> f64) -> [f64; 4] {
        std::array::from_fn(f)
    }
    let d = &section.offset;
    let d2 = d.norm_squared();
    let rc2 = section.radius * section.radius;
    let (r, span) = (inp.radius, inp.span);
    let (rt, v, w) = (&inp.r_t, &motion.v_b, &motion.omega);
    // wetted_span(R, s, e_i, section), fully wetted when `full`: e_i.d = +-d_y (fins 1, 3) or
    // +-d_z (fins 2, 4), so opposite fins share (e.d)^2 and the square root.
    let ed = [d.y, d.z, -d.y, -d.z];
    let disc_yz = [rc2 - d2 + d.y * d.y, rc2 - d2 + d.z * d.z];
    let sq_yz = disc_yz.map(|x| x.max(0.0).sqrt());
    let (disc, sq) = (|i: usize| disc_yz[i % 2], |i: usize| sq_yz[i % 2]);
    let full = |i: usize| disc(i) <= 0.0 || d2 >= rc2;
    let root = lanes(|i| if full(i) { r } else { r.max(ed[i] + sq(i)) });
    let s_w = lanes(|i| {
        if full(i) {
            span
        } else {
            (r + span - root[i]).clamp(0.0, span)
        }
    });
    let eta = lanes(|i| s_w[i] / span);
    // r_f = r_t + (root + s_w/2) e_i and v_f = v_B + omega x r_f.
    let k = lanes(|i| root[i] + 0.5 * s_w[i]);
    let ry = [rt.y + k[0], rt.y, rt.y - k[2], rt.y];
    let rz = [rt.z, rt.z + k[1], rt.z, rt.z - k[3]];
    let vx = lanes(|i| v.x + (w.y * rz[i] - w.z * ry[i]));
    let vy = lanes(|i| v.y + (w.z * rt.x - w.x * rz[i]));
    let vz = lanes(|i| v.z + (w.x * ry[i] - w.y * rt.x));
    let speed = lanes(|i| (vx[i] * vx[i] + vy[i] * vy[i] + vz[i] * vz[i]).sqrt());
    let active = |i: usize| s_w[i] > 0.0 && speed[i] > 0.0;
    let q_area = lanes(|i| 0.5 * inp.rho * speed[i] * speed[i] * inp.chord * s_w[i]);
    // v_f.n_i
    let vn = [vz[0], -vy[1], -vz[2], vy[3]];
    let alpha = lanes(|i| inp.deltas[i] + vn[i] / speed[i]);
    let g = lanes(|i| -q_area[i] * inp.lift_slope * alpha[i]);
    let mut total = Wrench::zero();
    for i in (0..4).filter(|&i| active(i)) {
        // The lift -g n_i... with the sign of g: g n_i = [0, -s_i g, c_i g].
        let mut f = match i {
            0 => Vector3::new(0.0, 0.0, g[0]),
            1 => Vector3::new(0.0, -g[1], 0.0),
            2 => Vector3::new(0.0, 0.0, -g[2]),
            _ => Vector3::new(0.0, g[3], 0.0),
        };
        if inp.drag_coefficient != 0.0 {
            f -= q_area[i] * inp.drag_coefficient * Vector3::new(vx[i], vy[i], vz[i]) / speed[i];
        }
        total.force += f;
        total.moment += Vector3::new(rt.x, ry[i], rz[i]).cross(&f);
    }
    (total, eta)
}

/// Inputs of the planing force (docs/model.md 2.5).
#[derive(Debug, Clone, Copy)]
pub struct PlaningInputs {
    /// Water density \[kg/m^3\].
    pub rho: f64,
    /// Body radius `R` \[m\].
    pub radius: f64,
    /// Leading coefficient (1 by default) \[-\].
    pub coefficient: f64,
    /// Transom centre from the c.g., body axes \[m\].
    pub r_t: Vector3<f64>,
    /// Planing drag along -x on (default off).
    pub drag: bool,
}

/// Result of the planing computation, besides the wrench.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaningState {
    /// Immersion `h = |d_t| + R - R_c` \[m\] (planing iff > 0).
    pub immersion: f64,
    /// Planing angle `alpha_p` \[rad\] (positive = penetrating); 0 without planing.
    pub alpha_p: f64,
    /// Magnitude of the radial planing force \[N\].
    pub force: f64,
}

/// The planing wrench at the transom (docs/model.md 2.5). With `n = -d_t/|d_t|` (body axes, the
/// direction of immersion), `a` the aft-pointing cavity tangent (body axes) and `R' = (R_c - R)/R`:
/// `alpha_p = -n.a - Rdot_c/|v|` (with `Rdot_c/|v| = dR_c/dxi`) and
/// `f_p = -c rho pi R^2 |v|^2 [1 - (R'/(h'+R'))^2] (1+h')/(1+2h') alpha_p n`, radial and applied on
/// the body axis at `r_t`, so it has no roll moment (V9). Requires `R_c > R` (the caller checks).
// Inlined so that the caller's `speed` (a square root) is only computed when the transom planes.
#[inline]
pub fn planing(inp: &PlaningInputs, speed: f64, section: &CavitySection) -> (Wrench, PlaningState) {
    let d = section.offset;
    let dn = d.norm();
    let h = dn + inp.radius - section.radius;
    if h.is_nan() || h <= 0.0 || dn <= 0.0 {
        return (
            Wrench::zero(),
            PlaningState {
                immersion: h,
                alpha_p: 0.0,
                force: 0.0,
            },
        );
    }
    let n = -d / dn;
    let hp = h / inp.radius;
    let rp = (section.radius - inp.radius) / inp.radius;
    let alpha_p = -n.dot(&section.tangent_aft) - section.dradius_dxi;
    let ratio = rp / (hp + rp);
    let mag = inp.coefficient
        * inp.rho
        * PI
        * inp.radius
        * inp.radius
        * speed
        * speed
        * (1.0 - ratio * ratio)
        * (1.0 + hp)
        / (1.0 + 2.0 * hp);
    let mut f = -mag * alpha_p * n;
    let fmag = (mag * alpha_p).abs();
    if inp.drag {
        f.x -= fmag * alpha_p.abs();
    }
    (
        Wrench::at(&inp.r_t, f),
        PlaningState {
            immersion: h,
            alpha_p,
            force: fmag,
        },
    )
}

/// Gravity `f_g = DCM_EB [0, 0, m g]` at the c.g. (docs/model.md 2.7, VERIFIED): no moment.
/// Buoyancy is zero (the body is in gas).
#[inline]
pub fn gravity(mass: f64, g: f64, dcm_be: &Matrix3<f64>) -> Wrench {
    Wrench {
        force: dcm_be.transpose() * Vector3::new(0.0, 0.0, mass * g),
        moment: Vector3::zeros(),
    }
}

/// The cavitator inputs for the present deflections and sigma.
#[inline]
pub fn cavitator_inputs(
    p: &PlantParams,
    d: &Derived,
    delta_pitch: f64,
    delta_yaw: f64,
    sigma: f64,
) -> CavitatorInputs {
    CavitatorInputs {
        model: p.cavitator_model,
        rho: p.rho,
        area: PI * p.cavitator_radius * p.cavitator_radius,
        c_x: p.c_x0 * (1.0 + sigma),
        r_c: d.r_c(),
        delta_pitch,
        delta_yaw,
    }
}
