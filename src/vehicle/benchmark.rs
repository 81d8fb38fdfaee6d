//! The longitudinal Dzielski-Kurdila benchmark (docs/model.md 1), as pure functions.
//!
//! Pitch-plane motion at constant forward speed `V`; the body is a cone (length L/3) followed by a
//! cylinder (2L/3) of radius `R`, with a disk cavitator of radius `R_n` at the nose and the fins at the
//! transom. The **reference point is the cavitator (nose)**; the state is
//! `x = [z, θ, w, q]` (nose depth, m, down +; pitch angle, rad, nose up +; vertical body velocity of
//! the nose, m/s, body z down +; pitch rate, rad/s) and the input `u = [δ_f, δ_c]` (fin and cavitator
//! deflection, rad).
//!
//! Equations (docs/model.md 1.3), everything divided by `m̄ ρ π R² L`:
//!
//! ```text
//! ż = w − V θ
//! θ̇ = q
//! M [ẇ; q̇] = A [w; q] + B [δ_f; δ_c] + G + (1/m̄) [1/L; 1] F_planing
//! ```
//!
//! The planing force acts at the transom (x = L aft of the nose); it is nonzero only when the transom
//! pierces the cavity wall, whose radius at the transom comes from the Logvinovich profile (1.4).
//! With `memory_effect` the immersion is measured against the cavity section formed τ = L/V earlier
//! (1.6), so the right-hand side needs the delayed state `[z, θ, w](t − τ)`.
//!
//! Provenance tags (docs/model.md 0): VERIFIED, RECONSTRUCTED, COMPUTED. Every RECONSTRUCTED
//! number is either a field of [`BenchmarkParams`], a named constant of this module, or one of the
//! cavity profile's, which the 6-DOF plant shares ([`super::logvinovich`]).
//!
//! Nothing here knows FMI; the FMU adapter is `crate::fmus::longitudinal`.

use super::logvinovich::{CavityVariant, Closed, Scales, Station};
use nalgebra::{Matrix2, Matrix4, Matrix4x2, Vector2};
use serde::{Deserialize, Serialize};

/// The largest `|w|/V` and `|θ|` (rad) for which the small-angle, linear-lift model is used.
///
/// Project choice (not from the spec): beyond 0.3 rad (17°) the linear lift laws and `cos θ ≈ 1` of
/// docs/model.md 1.1 are no longer defensible, so a step that goes there is discarded.
pub const MAX_ANGLE: f64 = 0.3;

/// Every constant of the benchmark (docs/model.md table 1.2) plus the modelling switches.
///
/// SI units. The defaults are the benchmark values; they are RECONSTRUCTED from memory of
/// Dzielski & Kurdila (2003) and not yet checked against the paper (docs/model.md 6, item 1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchmarkParams {
    /// Forward speed `V` (m/s), constant. Default 75. RECONSTRUCTED.
    pub v: f64,
    /// Cavitation number `σ` (-). Default 0.03. RECONSTRUCTED. Valid below about 0.0369 at the
    /// benchmark geometry (docs/model.md 1.4, validity).
    pub sigma: f64,
    /// Body length `L` (m), cavitator to transom. Default 1.8. RECONSTRUCTED.
    pub l: f64,
    /// Body (cylinder) radius `R` (m). Default 0.0508. RECONSTRUCTED.
    pub r: f64,
    /// Cavitator (disk) radius `R_n` (m). Default 0.0191. RECONSTRUCTED.
    pub r_n: f64,
    /// Fin effectiveness `n` (-): fin lift over cavitator lift coefficient. Default 0.5.
    /// RECONSTRUCTED.
    pub n: f64,
    /// Density ratio `m̄ = ρ_m/ρ` (-) of the uniform body. Default 2. RECONSTRUCTED.
    pub density_ratio: f64,
    /// Disk drag coefficient at σ = 0, `C_x0` (-). Default 0.82. RECONSTRUCTED for the benchmark
    /// (the same value is VERIFIED as a flat-disk constant in third-party code, docs/model.md 1.2).
    pub c_x0: f64,
    /// Water density `ρ` (kg/m³), only for dimensional outputs (mass, forces). Default 1000.
    /// Project decision (docs/model.md 1.2); it cancels from the normalised equations.
    pub rho: f64,
    /// Gravitational acceleration `g` (m/s²). Default 9.81. RECONSTRUCTED (benchmark table).
    pub g: f64,
    /// Cavity-profile variant (docs/model.md 1.4): `1` = `K1 = 1 − x/L_c` (recommended default),
    /// `2` = `K1 = 1 − (x − 2R_n)/L_c` (Semenenko's 2R_n offset). The choice is RECONSTRUCTED.
    pub cavity_variant: i32,
    /// Memory (delay) form of the planing immersion (docs/model.md 1.6) instead of the memoryless
    /// benchmark form (1.5). Default true. RECONSTRUCTED.
    pub memory_effect: bool,
    /// Leading coefficient of the planing force, multiplying `ρπR²V²` (-). Default 1. The structure
    /// is VERIFIED in third-party code, the leading coefficient (π, ½) is RECONSTRUCTED and kept
    /// configurable as docs/model.md 1.5 asks.
    pub planing_coefficient: f64,
    /// Optional buoyant drift of the cavity axis in the memory form (docs/model.md 1.6): the
    /// section formed τ earlier has risen by `g τ²/2` (≈ 2.8 mm at the defaults). Default false.
    /// RECONSTRUCTED.
    pub cavity_buoyancy: bool,
}

impl Default for BenchmarkParams {
    fn default() -> Self {
        BenchmarkParams {
            v: 75.0,
            sigma: 0.03,
            l: 1.8,
            r: 0.0508,
            r_n: 0.0191,
            n: 0.5,
            density_ratio: 2.0,
            c_x0: 0.82,
            rho: 1000.0,
            g: 9.81,
            cavity_variant: 1,
            memory_effect: true,
            planing_coefficient: 1.0,
            cavity_buoyancy: false,
        }
    }
}

/// The cavity at one station `x` aft of the cavitator (docs/model.md 1.4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CavitySection {
    /// Maximum cavity radius `R_k = R_n sqrt(C_x/σ)` (m).
    pub r_k: f64,
    /// Length scale to the max-radius section `L_c = R_n (1.92/σ − 3)` (m).
    pub l_c: f64,
    /// `a = 1 − 4.5 σ/(1 + σ)` (-).
    pub a: f64,
    /// `K1 = 1 − x/L_c` (variant 1) or `1 − (x − 2R_n)/L_c` (variant 2) (-).
    pub k1: f64,
    /// `K2 = sqrt(1 − a |K1|^(2/κ))` (-).
    pub k2: f64,
    /// Cavity radius `R_c = R_k K2` (m).
    pub r_c: f64,
    /// Slope `dR_c/dx = R_k (1/κ) a sign(K1) |K1|^(2/κ − 1) / (L_c K2)` (-), x aft.
    pub dr_dx: f64,
    /// Wall contraction rate seen by a body station, `Ṙ_c = V dR_c/dx` (m/s); negative aft of the
    /// max-radius section.
    pub r_dot: f64,
    /// Relative clearance `R' = (R_c − R)/R` (-).
    pub clearance: f64,
}

/// The planing force and the quantities it is computed from (docs/model.md 1.5, 1.6).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Planing {
    /// Normalised planing force `F_planing` (m²/s²), body z (down +), acting at the transom; the
    /// dimensional force is `ρ π R² F_planing` (N).
    pub force: f64,
    /// Immersion `h` (m) of the transom into the cavity wall; 0 when the transom is inside the cavity.
    pub immersion: f64,
    /// Planing angle `α_p` (rad); 0 when the transom is inside the cavity.
    pub alpha_p: f64,
    /// Which wall the transom touches when planing: true for the lower wall (transom below the
    /// cavity axis, `w > 0` or `Δz > 0`), false for the upper wall or no contact.
    pub lower_wall: bool,
}

impl Planing {
    /// Whether the transom touches the cavity wall.
    pub fn active(&self) -> bool {
        self.immersion > 0.0
    }
}

/// Why the benchmark refuses its parameters or has no trim. Like the 6-DOF plant's
/// [`PlantError`](crate::vehicle::sixdof::PlantError), every error names the quantity at fault
/// ([`BenchmarkError::quantity`]) and its message names the value and the violated limit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BenchmarkError {
    /// A parameter is outside its range.
    #[error("parameter {name} = {value} must be {limit}")]
    Parameter {
        /// The parameter, as the FMU names it (`V`, `sigma`, `L`, ...).
        name: &'static str,
        /// Its value.
        value: f64,
        /// The violated limit, `finite and > 0` or `finite and >= 0`.
        limit: &'static str,
    },
    /// `cavity_variant` is neither 1 nor 2.
    #[error(
        "parameter cavity_variant = {0} must be 1 (K1 = 1 - x/L_c) or 2 (K1 = 1 - (x - 2 R_n)/L_c)"
    )]
    CavityVariant(i32),
    /// The cavity is invalid for this `σ` (docs/model.md 1.4, validity).
    #[error("sigma = {sigma}: {limit}")]
    Cavity {
        /// The cavitation number.
        sigma: f64,
        /// Which validity limit is violated.
        limit: CavityLimit,
    },
    /// The mass matrix has no inverse.
    #[error("the mass matrix is singular for L = {l}, R = {r}")]
    SingularMass {
        /// Body length (m).
        l: f64,
        /// Body radius (m).
        r: f64,
    },
    /// The input matrix `B` is singular, so `B u = −G` has no solution.
    #[error("the input matrix B is singular; no trim exists")]
    NoTrim,
}

impl BenchmarkError {
    /// The quantity at fault, as [`PlantError::quantity`](crate::vehicle::sixdof::PlantError)
    /// names it: the parameter, `sigma` for the cavity's limits, `L` for the mass matrix, `B` for
    /// the trim.
    pub fn quantity(&self) -> &str {
        match self {
            BenchmarkError::Parameter { name, .. } => name,
            BenchmarkError::CavityVariant(_) => "cavity_variant",
            BenchmarkError::Cavity { .. } => "sigma",
            BenchmarkError::SingularMass { .. } => "L",
            BenchmarkError::NoTrim => "B",
        }
    }
}

/// The validity limit of the cavity a `σ` violates ([`BenchmarkParams::cavity_profile`],
/// [`BenchmarkParams::transom_cavity`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CavityLimit {
    /// `L_c ≤ 0` (or NaN).
    Length {
        /// `L_c` (m).
        l_c: f64,
    },
    /// `a ≤ 0` (or NaN).
    ProfileFactor {
        /// `a` (-).
        a: f64,
    },
    /// `1 − a|K1|^(40/17) ≤ 0` at station `x`: the cavity has closed ahead of it.
    Closed {
        /// The station (m aft of the cavitator).
        x: f64,
        /// `1 − a|K1|^(40/17)`.
        radicand: f64,
        /// `K1` there.
        k1: f64,
        /// `a`.
        a: f64,
    },
    /// `R' ≤ 0`: the cavity at the transom is not wider than the body.
    Transom {
        /// Cavity radius at the transom (m).
        r_c: f64,
        /// Body radius (m).
        r: f64,
        /// `R' = (R_c − R)/R`.
        clearance: f64,
    },
}

impl std::fmt::Display for CavityLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            CavityLimit::Length { l_c } => write!(
                f,
                "cavity length scale L_c = R_n (1.92/sigma - 3) = {l_c} m must be > 0"
            ),
            CavityLimit::ProfileFactor { a } => write!(
                f,
                "profile factor a = 1 - 4.5 sigma/(1 + sigma) = {a} must be > 0"
            ),
            CavityLimit::Closed { x, radicand, k1, a } => write!(
                f,
                "cavity profile invalid at x = {x} m, 1 - a|K1|^(40/17) = {radicand} must be > 0 \
                 (K1 = {k1}, a = {a}; the cavity has closed ahead of this station)"
            ),
            CavityLimit::Transom { r_c, r, clearance } => write!(
                f,
                "the cavity at the transom (R_c = {r_c} m) is not wider than the body (R = {r} m), \
                 R' = (R_c - R)/R = {clearance} must be > 0"
            ),
        }
    }
}

fn check_positive(name: &'static str, value: f64) -> Result<(), BenchmarkError> {
    if !value.is_finite() || value <= 0.0 {
        return Err(BenchmarkError::Parameter {
            name,
            value,
            limit: "finite and > 0",
        });
    }
    Ok(())
}

impl BenchmarkParams {
    /// Checks every parameter; the message names the parameter, its value and the violated limit.
    ///
    /// Refuses non-finite values, non-positive lengths, speed, `n`, `density_ratio`, `C_x0`, `ρ`,
    /// negative `g` or planing coefficient, an unknown `cavity_variant`, and a `σ` for which the cavity
    /// profile or the planing law is invalid at the transom (docs/model.md 1.4, validity).
    pub fn validate(&self) -> Result<(), BenchmarkError> {
        for (name, value) in [
            ("V", self.v),
            ("sigma", self.sigma),
            ("L", self.l),
            ("R", self.r),
            ("R_n", self.r_n),
            ("n", self.n),
            ("density_ratio", self.density_ratio),
            ("C_x0", self.c_x0),
            ("rho", self.rho),
        ] {
            check_positive(name, value)?;
        }
        for (name, value) in [
            ("g", self.g),
            ("planing_coefficient", self.planing_coefficient),
        ] {
            if !value.is_finite() || value < 0.0 {
                return Err(BenchmarkError::Parameter {
                    name,
                    value,
                    limit: "finite and >= 0",
                });
            }
        }
        if self.cavity_variant != 1 && self.cavity_variant != 2 {
            return Err(BenchmarkError::CavityVariant(self.cavity_variant));
        }
        self.transom_cavity().map(|_| ())
    }

    /// Disk drag coefficient `C_x = C_x0 (1 + σ)` (-) (Reichardt/Logvinovich law, RECONSTRUCTED).
    pub fn c_x(&self) -> f64 {
        self.c_x0 * (1.0 + self.sigma)
    }

    /// Lift constant `C = ½ C_x (R_n/R)²` (-) (docs/model.md 1.2).
    pub fn lift_constant(&self) -> f64 {
        0.5 * self.c_x() * (self.r_n / self.r).powi(2)
    }

    /// Mass `m = (7/9) m̄ ρ π R² L` (kg) of the cone + cylinder body.
    pub fn mass(&self) -> f64 {
        7.0 / 9.0 * self.density_ratio * self.rho * std::f64::consts::PI * self.r * self.r * self.l
    }

    /// Centre of gravity aft of the cavitator, `x_g = (17/28) L` (m).
    pub fn x_g(&self) -> f64 {
        17.0 / 28.0 * self.l
    }

    /// Pitch inertia about the cavitator, `I_nose = m̄ ρ π R² L (11/60 R² + 133/405 L²)` (kg m²).
    pub fn i_nose(&self) -> f64 {
        self.density_ratio
            * self.rho
            * std::f64::consts::PI
            * self.r
            * self.r
            * self.l
            * (11.0 / 60.0 * self.r * self.r + 133.0 / 405.0 * self.l * self.l)
    }

    /// Pitch inertia about the c.g., `I_cg = I_nose − m x_g²` (kg m²).
    pub fn i_cg(&self) -> f64 {
        self.i_nose() - self.mass() * self.x_g().powi(2)
    }

    /// Cavity advection delay `τ = L/V` (s) (docs/model.md 1.2, V8).
    pub fn tau(&self) -> f64 {
        self.l / self.v
    }

    /// Normalised mass matrix `M = [[7/9, (17/36)L], [(17/36)L, (11/60)R² + (133/405)L²]]`.
    pub fn mass_matrix(&self) -> Matrix2<f64> {
        let (l, r) = (self.l, self.r);
        Matrix2::new(
            7.0 / 9.0,
            17.0 / 36.0 * l,
            17.0 / 36.0 * l,
            11.0 / 60.0 * r * r + 133.0 / 405.0 * l * l,
        )
    }

    /// `A = (C V/m̄) [[−(1+n)/L, −n], [−n, −n L]] + [[0, (7/9)V], [0, (17/36) L V]]` (of `[w; q]`).
    pub fn a_matrix(&self) -> Matrix2<f64> {
        let (l, v, n) = (self.l, self.v, self.n);
        let k = self.lift_constant() * v / self.density_ratio;
        Matrix2::new(
            -k * (1.0 + n) / l,
            -k * n + 7.0 / 9.0 * v,
            -k * n,
            -k * n * l + 17.0 / 36.0 * l * v,
        )
    }

    /// `B = (C V²/m̄) [[−n/L, −1/L], [−n, 0]]` (of `[δ_f; δ_c]`).
    pub fn b_matrix(&self) -> Matrix2<f64> {
        let k = self.lift_constant() * self.v * self.v / self.density_ratio;
        Matrix2::new(-k * self.n / self.l, -k / self.l, -k * self.n, 0.0)
    }

    /// Gravity `G = [(7/9) g; (17/36) L g]`.
    pub fn g_vector(&self) -> Vector2<f64> {
        Vector2::new(7.0 / 9.0 * self.g, 17.0 / 36.0 * self.l * self.g)
    }

    /// Input vector of the planing force, `(1/m̄) [1/L; 1]` (force at the transom and its moment about
    /// the nose, L × force).
    pub fn planing_vector(&self) -> Vector2<f64> {
        Vector2::new(
            1.0 / (self.density_ratio * self.l),
            1.0 / self.density_ratio,
        )
    }

    /// The cavity at `x` (m aft of the cavitator), docs/model.md 1.4: the Logvinovich profile of
    /// [`super::logvinovich`] (shared with the 6-DOF plant),
    ///
    /// ```text
    /// R_k = R_n sqrt(C_x/σ),  L_c = R_n (1.92/σ − 3),  a = 1 − 4.5 σ/(1+σ)
    /// K1 = 1 − x/L_c  (variant 1)   or   1 − (x − 2 R_n)/L_c  (variant 2)
    /// K2 = sqrt(1 − a |K1|^(40/17)),  R_c = R_k K2
    /// dR_c/dx = R_k (20/17) a sign(K1) |K1|^(23/17) / (L_c K2),  Ṙ_c = V dR_c/dx
    /// ```
    ///
    /// `cavity_variant` 2 selecting the second form of `K1`, any other value the first (values
    /// other than 1 and 2 are refused by [`Self::validate`]).
    ///
    /// Errs when `L_c ≤ 0`, `a ≤ 0` or `1 − a|K1|^(40/17) ≤ 0` (the profile's validity limit), naming
    /// the limit and `σ`. Does not require `R' > 0` (ahead of the body's widest point the cavity is
    /// narrower than the body); [`Self::transom_cavity`] does.
    pub fn cavity_profile(&self, x: f64) -> Result<CavitySection, BenchmarkError> {
        let sigma = self.sigma;
        // The profile is the shared definition; the checks of L_c and a (NaN included) are the
        // benchmark's own, in this order, before the profile's check at the station.
        let scales = Scales::new(self.r_n, self.c_x0, sigma);
        let Scales { r_k, l_c, a, .. } = scales;
        if l_c.is_nan() || l_c <= 0.0 {
            return Err(BenchmarkError::Cavity {
                sigma,
                limit: CavityLimit::Length { l_c },
            });
        }
        if a.is_nan() || a <= 0.0 {
            return Err(BenchmarkError::Cavity {
                sigma,
                limit: CavityLimit::ProfileFactor { a },
            });
        }
        let variant = if self.cavity_variant == 2 {
            CavityVariant::Variant2
        } else {
            CavityVariant::Variant1
        };
        let station =
            scales
                .at(x, variant)
                .map_err(|Closed { k1, radicand }| BenchmarkError::Cavity {
                    sigma,
                    limit: CavityLimit::Closed { x, radicand, k1, a },
                })?;
        let Station {
            k1,
            k2,
            r_c,
            dr_dxi,
        } = station;
        Ok(CavitySection {
            r_k,
            l_c,
            a,
            k1,
            k2,
            r_c,
            dr_dx: dr_dxi,
            r_dot: self.v * dr_dxi,
            clearance: (r_c - self.r) / self.r,
        })
    }

    /// The cavity at the transom (x = L), also requiring the planing law's limit `R' > 0`
    /// (docs/model.md 1.4: otherwise the transom is wetted in straight flight and the planing
    /// bracket divides by zero).
    pub fn transom_cavity(&self) -> Result<CavitySection, BenchmarkError> {
        let c = self.cavity_profile(self.l)?;
        if c.clearance.is_nan() || c.clearance <= 0.0 {
            return Err(BenchmarkError::Cavity {
                sigma: self.sigma,
                limit: CavityLimit::Transom {
                    r_c: c.r_c,
                    r: self.r,
                    clearance: c.clearance,
                },
            });
        }
        Ok(c)
    }
}

/// The benchmark with its parameters validated and its constant coefficients precomputed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Benchmark {
    params: BenchmarkParams,
    cavity: CavitySection,
    /// `M⁻¹ A`, row-major.
    minv_a: [[f64; 2]; 2],
    /// `M⁻¹ B`, row-major.
    minv_b: [[f64; 2]; 2],
    /// `M⁻¹ G`.
    minv_g: [f64; 2],
    /// `M⁻¹ (1/m̄) [1/L; 1]`.
    minv_p: [f64; 2],
}

fn rows(m: &Matrix2<f64>) -> [[f64; 2]; 2] {
    [[m[(0, 0)], m[(0, 1)]], [m[(1, 0)], m[(1, 1)]]]
}

impl Benchmark {
    /// Validates `params` ([`BenchmarkParams::validate`]) and precomputes the coefficients.
    pub fn new(params: BenchmarkParams) -> Result<Self, BenchmarkError> {
        params.validate()?;
        let cavity = params.transom_cavity()?;
        let minv = params
            .mass_matrix()
            .try_inverse()
            .ok_or(BenchmarkError::SingularMass {
                l: params.l,
                r: params.r,
            })?;
        let minv_g = minv * params.g_vector();
        let minv_p = minv * params.planing_vector();
        Ok(Benchmark {
            minv_a: rows(&(minv * params.a_matrix())),
            minv_b: rows(&(minv * params.b_matrix())),
            minv_g: [minv_g[0], minv_g[1]],
            minv_p: [minv_p[0], minv_p[1]],
            cavity,
            params,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &BenchmarkParams {
        &self.params
    }

    /// The cavity at the transom.
    pub fn cavity(&self) -> &CavitySection {
        &self.cavity
    }

    /// The planing law shared by both immersion forms (docs/model.md 1.5):
    /// `F = −c_p V² [1 − (R'/(h' + R'))²] (1 + h')/(1 + 2h') α_p` with `h' = h/R`, zero for `h ≤ 0`.
    fn planing_law(&self, immersion: f64, alpha_p: f64, lower_wall: bool) -> Planing {
        if immersion.is_nan() || immersion <= 0.0 {
            return Planing::default();
        }
        let p = &self.params;
        let h = immersion / p.r;
        let rc = self.cavity.clearance;
        let ratio = rc / (h + rc);
        let force = -p.planing_coefficient * p.v * p.v * (1.0 - ratio * ratio) * (1.0 + h)
            / (1.0 + 2.0 * h)
            * alpha_p;
        Planing {
            force,
            immersion,
            alpha_p,
            lower_wall,
        }
    }

    /// Memoryless planing (benchmark form, docs/model.md 1.5) at nose velocity `w` (m/s):
    ///
    /// ```text
    /// h' = (L/R)|w|/V − R'  if positive, else 0
    /// α_p = (w − Ṙ_c)/V  if w > 0 (lower wall),   (w + Ṙ_c)/V  if w < 0 (upper wall)
    /// ```
    pub fn planing_memoryless(&self, w: f64) -> Planing {
        let p = &self.params;
        let immersion = p.l * w.abs() / p.v - self.cavity.r_c + p.r;
        let alpha_p = (w - w.signum() * self.cavity.r_dot) / p.v;
        self.planing_law(immersion, alpha_p, w > 0.0)
    }

    /// Memory-form planing (docs/model.md 1.6) from the present `(z, θ)` and the delayed
    /// `[z, θ, w](t − τ)`:
    ///
    /// ```text
    /// Δz = z + L θ − z(t−τ) [+ g τ²/2 with cavity_buoyancy]
    /// h = |Δz| − (R_c − R)
    /// α_p = θ − θ(t−τ) + w(t−τ)/V − sign(Δz) Ṙ_c/V
    /// ```
    pub fn planing_memory(&self, z: f64, theta: f64, delayed: &[f64; 3]) -> Planing {
        let p = &self.params;
        let mut dz = z + p.l * theta - delayed[0];
        if p.cavity_buoyancy {
            dz += 0.5 * p.g * p.tau() * p.tau();
        }
        let immersion = dz.abs() - (self.cavity.r_c - p.r);
        let alpha_p = theta - delayed[1] + delayed[2] / p.v - dz.signum() * self.cavity.r_dot / p.v;
        self.planing_law(immersion, alpha_p, dz > 0.0)
    }

    /// The planing at state `x` with delayed state `delayed = [z, θ, w](t − τ)` (ignored without
    /// `memory_effect`).
    pub fn planing(&self, x: &[f64; 4], delayed: &[f64; 3]) -> Planing {
        if self.params.memory_effect {
            self.planing_memory(x[0], x[1], delayed)
        } else {
            self.planing_memoryless(x[2])
        }
    }

    /// The right-hand side `ẋ = f(x, u, x(t − τ))` of docs/model.md 1.3 for `x = [z, θ, w, q]`,
    /// `u = [δ_f, δ_c]`, `delayed = [z, θ, w](t − τ)`; also returns the planing it used.
    pub fn rhs(&self, x: &[f64; 4], u: &[f64; 2], delayed: &[f64; 3]) -> ([f64; 4], Planing) {
        let pl = self.planing(x, delayed);
        let [_, theta, w, q] = *x;
        let (a, b) = (&self.minv_a, &self.minv_b);
        let mut acc = [0.0; 2];
        for (i, out) in acc.iter_mut().enumerate() {
            *out = a[i][0] * w
                + a[i][1] * q
                + b[i][0] * u[0]
                + b[i][1] * u[1]
                + self.minv_g[i]
                + self.minv_p[i] * pl.force;
        }
        ([w - self.params.v * theta, q, acc[0], acc[1]], pl)
    }

    /// Straight, level trim with `w = q = 0` and no planing: the `[δ_f, δ_c]` (rad) solving
    /// `B u = −G` (docs/model.md 1.7, V4).
    pub fn trim(&self) -> Result<[f64; 2], BenchmarkError> {
        let p = &self.params;
        let u = p
            .b_matrix()
            .lu()
            .solve(&(-p.g_vector()))
            .ok_or(BenchmarkError::NoTrim)?;
        Ok([u[0], u[1]])
    }

    /// Linearisation about any planing-free point (the model is linear there):
    /// `ẋ = A x + B u + const` for `x = [z, θ, w, q]`, `u = [δ_f, δ_c]`, with
    /// `A = [[0, −V, 1, 0], [0, 0, 0, 1], [0, 0, M⁻¹A], [0, 0, M⁻¹A]]` and `B = [0; 0; M⁻¹B]`
    /// (docs/model.md 1.7, V5).
    pub fn linearize(&self) -> (Matrix4<f64>, Matrix4x2<f64>) {
        let mut a = Matrix4::zeros();
        a[(0, 1)] = -self.params.v;
        a[(0, 2)] = 1.0;
        a[(1, 3)] = 1.0;
        let mut b = Matrix4x2::zeros();
        for i in 0..2 {
            for j in 0..2 {
                a[(2 + i, 2 + j)] = self.minv_a[i][j];
                b[(2 + i, j)] = self.minv_b[i][j];
            }
        }
        (a, b)
    }
}

#[cfg(test)]
mod tests {
    //! Reference numbers are COMPUTED values of docs/model.md (section and V-number cited per
    //! test); the tolerance is half a unit of the last printed digit unless stated.
    use super::*;

    fn bench() -> Benchmark {
        Benchmark::new(BenchmarkParams::default()).expect("default parameters are valid")
    }

    fn close(what: &str, got: f64, want: f64, tol: f64) {
        assert!(
            (got - want).abs() <= tol,
            "{what}: got {got}, spec {want}, tolerance {tol}"
        );
    }

    /// V1 / 1.9 check 1: gravity at the c.g. gives no angular acceleration, M⁻¹G = [g, 0].
    #[test]
    fn v1_gravity_decouples() {
        let p = BenchmarkParams::default();
        let x = p.mass_matrix().try_inverse().expect("M invertible") * p.g_vector();
        close("M^-1 G [0]", x[0], 9.81, 1e-12);
        close("M^-1 G [1]", x[1], 0.0, 1e-12);
    }

    /// V2 (1.2): C = 0.059698; C_x = 0.8446.
    #[test]
    fn v2_lift_constant() {
        let p = BenchmarkParams::default();
        close("C_x", p.c_x(), 0.8446, 5e-5);
        close("C", p.lift_constant(), 0.059698, 5e-7);
    }

    /// V3 (1.2, ρ = 1000): m = 22.700 kg, x_g = 1.0929 m, I_nose = 31.068, I_cg = 3.956 kg m²;
    /// V8: τ = 0.024 s.
    #[test]
    fn v3_mass_properties_and_v8_delay() {
        let p = BenchmarkParams::default();
        close("m", p.mass(), 22.700, 5e-4);
        close("x_g", p.x_g(), 1.0929, 5e-5);
        close("I_nose", p.i_nose(), 31.068, 5e-4);
        close("I_cg", p.i_cg(), 3.956, 5e-4);
        close("tau", p.tau(), 0.024, 1e-15);
    }

    /// 1.9 check 3: mass, x_g and I_nose equal the geometric integrals of the cone (L/3) + cylinder
    /// body, evaluated here by midpoint quadrature over thin disks (disk about its diameter: r²/4 per
    /// unit mass, plus x² for the station).
    #[test]
    fn check3_mass_properties_are_the_geometric_integrals() {
        let p = BenchmarkParams::default();
        let rho_m = p.density_ratio * p.rho;
        let n = 200_000;
        let dx = p.l / n as f64;
        let (mut m, mut s1, mut i) = (0.0, 0.0, 0.0);
        for k in 0..n {
            let x = (k as f64 + 0.5) * dx;
            let r = if x < p.l / 3.0 {
                p.r * x / (p.l / 3.0)
            } else {
                p.r
            };
            let dm = rho_m * std::f64::consts::PI * r * r * dx;
            m += dm;
            s1 += dm * x;
            i += dm * (x * x + r * r / 4.0);
        }
        close("m", p.mass(), m, 1e-6 * m);
        close("x_g", p.x_g(), s1 / m, 1e-6);
        close("I_nose", p.i_nose(), i, 1e-6 * i);
    }

    /// 1.7: M⁻¹A and M⁻¹B as printed (4 resp. 3 decimals).
    #[test]
    fn reduced_matrices() {
        let (a, b) = bench().linearize();
        let want_a = [[-9.8119, 79.9428], [6.7834, -5.8396]];
        let want_b = [[205.948, -941.841], [-243.319, 752.076]];
        for i in 0..2 {
            for j in 0..2 {
                close("M^-1 A", a[(2 + i, 2 + j)], want_a[i][j], 5e-5);
                close("M^-1 B", b[(2 + i, j)], want_b[i][j], 5e-4);
            }
        }
    }

    /// V4 (1.7): δ_f = 0.09933, δ_c = 0.03214 rad; 1.9 check 2: at that trim, w = q = 0 and no
    /// planing, ẇ = q̇ = 0 (and ż = θ̇ = 0).
    #[test]
    fn v4_trim_and_check2_equilibrium() {
        for memory_effect in [false, true] {
            let b = Benchmark::new(BenchmarkParams {
                memory_effect,
                ..Default::default()
            })
            .expect("valid");
            let u = b.trim().expect("trim exists");
            close("delta_f", u[0], 0.09933, 5e-6);
            close("delta_c", u[1], 0.03214, 5e-6);
            let (dx, pl) = b.rhs(&[0.3, 0.0, 0.0, 0.0], &u, &[0.3, 0.0, 0.0]);
            assert!(!pl.active());
            for d in dx {
                close("trim derivative", d, 0.0, 1e-12);
            }
        }
    }

    /// V5 (1.7): open-loop eigenvalues {0, 0, −31.197, +15.546} 1/s.
    #[test]
    fn v5_open_loop_eigenvalues() {
        let (a, _) = bench().linearize();
        let mut ev: Vec<_> = a.complex_eigenvalues().iter().copied().collect();
        ev.sort_by(|x, y| x.re.total_cmp(&y.re));
        for e in &ev {
            close("imaginary part", e.im, 0.0, 1e-9);
        }
        close("stable mode", ev[0].re, -31.197, 5e-4);
        close("zero mode", ev[1].re, 0.0, 1e-9);
        close("zero mode", ev[2].re, 0.0, 1e-9);
        close("divergent mode", ev[3].re, 15.546, 5e-4);
    }

    /// The analytic linearisation equals central differences of `rhs` away from planing.
    #[test]
    fn linearization_matches_finite_differences() {
        let b = Benchmark::new(BenchmarkParams {
            memory_effect: false,
            ..Default::default()
        })
        .expect("valid");
        let (a, bm) = b.linearize();
        let x0 = [0.1, 0.001, 0.2, -0.1];
        let u0 = b.trim().expect("trim");
        let d = [0.0; 3];
        for j in 0..6 {
            let eps = 1e-6;
            let (mut xp, mut xm, mut up, mut um) = (x0, x0, u0, u0);
            if j < 4 {
                xp[j] += eps;
                xm[j] -= eps;
            } else {
                up[j - 4] += eps;
                um[j - 4] -= eps;
            }
            let (fp, _) = b.rhs(&xp, &up, &d);
            let (fm, _) = b.rhs(&xm, &um, &d);
            for i in 0..4 {
                let fd = (fp[i] - fm[i]) / (2.0 * eps);
                let an = if j < 4 { a[(i, j)] } else { bm[(i, j - 4)] };
                close("Jacobian entry", fd, an, 1e-6 * (1.0 + an.abs()));
            }
        }
    }

    /// V6 (1.4 table): both cavity variants at the transom, and R_k, L_c, a.
    #[test]
    fn v6_cavity_at_transom() {
        let c = bench().cavity;
        close("R_k", c.r_k, 0.10134, 5e-6);
        close("L_c", c.l_c, 1.16510, 5e-6);
        close("a", c.a, 0.86893, 5e-6);
        // variant, K1, R_c, R', Rdot_c
        for (variant, k1, r_c, rp, rdot) in [
            (1, -0.54493, 0.09018, 0.77511, -3.2965),
            (2, -0.51214, 0.09177, 0.80655, -2.9783),
        ] {
            let c = BenchmarkParams {
                cavity_variant: variant,
                ..Default::default()
            }
            .transom_cavity()
            .expect("valid at the defaults");
            close("K1", c.k1, k1, 5e-6);
            close("R_c", c.r_c, r_c, 5e-6);
            close("R'", c.clearance, rp, 5e-6);
            close("Rdot_c", c.r_dot, rdot, 5e-5);
        }
    }

    /// dR_c/dx is the derivative of R_c(x) (central differences along the profile).
    #[test]
    fn cavity_slope_is_the_derivative() {
        let p = BenchmarkParams::default();
        for x in [0.3, 1.0, 1.5, 1.8] {
            let e = 1e-6;
            let fd = (p.cavity_profile(x + e).expect("valid").r_c
                - p.cavity_profile(x - e).expect("valid").r_c)
                / (2.0 * e);
            close(
                "dR_c/dx",
                p.cavity_profile(x).expect("valid").dr_dx,
                fd,
                1e-8,
            );
        }
    }

    /// 1.4 validity: R' > 0 fails above σ ≈ 0.0369, the profile above σ ≈ 0.0398; the messages name
    /// the limit.
    #[test]
    fn validity_limits_of_sigma() {
        let at = |sigma| BenchmarkParams {
            sigma,
            ..Default::default()
        };
        assert!(at(0.0365).validate().is_ok());
        let e = at(0.0375).validate().expect_err("R' <= 0");
        assert!(
            matches!(e, BenchmarkError::Cavity { sigma: 0.0375, limit: CavityLimit::Transom { clearance, .. } } if clearance <= 0.0),
            "{e:?}"
        );
        let e = at(0.0405).validate().expect_err("profile closed");
        assert!(
            matches!(e, BenchmarkError::Cavity { sigma: 0.0405, limit: CavityLimit::Closed { radicand, .. } } if radicand <= 0.0),
            "{e:?}"
        );
        // The limits themselves, by bisection, against the printed 0.0369 and 0.0398.
        let limit = |ok: &dyn Fn(f64) -> bool| {
            let (mut lo, mut hi) = (0.03, 0.05);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if ok(mid) { lo = mid } else { hi = mid }
            }
            lo
        };
        close(
            "R' limit",
            limit(&|s| at(s).transom_cavity().is_ok()),
            0.0369,
            5e-5,
        );
        close(
            "profile limit",
            limit(&|s| at(s).cavity_profile(1.8).is_ok()),
            0.0398,
            5e-5,
        );
    }

    #[test]
    fn validate_names_bad_parameters() {
        let cases: [(&str, BenchmarkParams); 8] = [
            (
                "L",
                BenchmarkParams {
                    l: 0.0,
                    ..Default::default()
                },
            ),
            (
                "R",
                BenchmarkParams {
                    r: -0.1,
                    ..Default::default()
                },
            ),
            (
                "V",
                BenchmarkParams {
                    v: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "n",
                BenchmarkParams {
                    n: 0.0,
                    ..Default::default()
                },
            ),
            (
                "density_ratio",
                BenchmarkParams {
                    density_ratio: -2.0,
                    ..Default::default()
                },
            ),
            (
                "g",
                BenchmarkParams {
                    g: f64::INFINITY,
                    ..Default::default()
                },
            ),
            (
                "cavity_variant",
                BenchmarkParams {
                    cavity_variant: 3,
                    ..Default::default()
                },
            ),
            (
                "sigma",
                BenchmarkParams {
                    sigma: 0.0,
                    ..Default::default()
                },
            ),
        ];
        for (name, p) in cases {
            let e = p.validate().expect_err(name);
            assert_eq!(e.quantity(), name, "{e:?}");
            assert!(e.to_string().contains(name), "message for {name}: {e}");
            assert!(Benchmark::new(p).is_err());
        }
    }

    /// V7 (1.5 table, recommended variant, memoryless): onset at w ≈ 1.641 m/s and the regression
    /// rows, with the dimensional force ρπR²F (ρ = 1000); 1.9 check 5: odd symmetry.
    #[test]
    fn v7_planing_table() {
        let b = bench();
        let p = b.params().clone();
        let onset = b.cavity.clearance * p.v * p.r / p.l;
        close("onset w", onset, 1.641, 5e-4);
        assert!(!b.planing_memoryless(1.64).active());
        assert!(b.planing_memoryless(1.642).active());
        let area = p.rho * std::f64::consts::PI * p.r * p.r;
        for (w, h_rel, alpha_p, f, f_dim) in [
            (2.0, 0.1698, 0.07062, -113.46, -919.9),
            (3.0, 0.6422, 0.08395, -237.95, -1929.1),
            (-2.0, 0.1698, -0.07062, 113.46, 919.9),
        ] {
            let pl = b.planing_memoryless(w);
            close("h'", pl.immersion / p.r, h_rel, 5e-5);
            close("alpha_p", pl.alpha_p, alpha_p, 5e-6);
            close("F_planing", pl.force, f, 5e-3);
            close("dimensional", area * pl.force, f_dim, 5e-2);
        }
        for w in [-5.0, -2.5, -1.0, 0.5, 1.7, 2.2, 4.0] {
            let (a, c) = (b.planing_memoryless(w), b.planing_memoryless(-w));
            assert_eq!(a.force, -c.force, "odd symmetry at w = {w}");
        }
    }

    /// 1.9 check 4: F = 0 whenever h' = 0, and F → 0 continuously as h' → 0⁺.
    #[test]
    fn check4_planing_is_continuous_at_onset() {
        let b = bench();
        let p = b.params().clone();
        let onset = b.cavity.clearance * p.v * p.r / p.l;
        for w in [0.0, 0.5, onset * (1.0 - 1e-12), -onset * (1.0 - 1e-12)] {
            assert_eq!(b.planing_memoryless(w).force, 0.0, "w = {w}");
        }
        let mut last = f64::INFINITY;
        for k in 1..8 {
            let f = b
                .planing_memoryless(onset * (1.0 + 10f64.powi(-k)))
                .force
                .abs();
            assert!(f < last, "force must shrink towards the onset");
            last = f;
        }
        // F is linear in h' near onset (bracket ≈ 2h'/R'): at w = onset (1 + 1e-7), |F| ≈ 7.4e-5.
        assert!(last < 1e-4, "force just above onset {last}");
    }

    /// 1.6: for constant w and θ with a consistent history (z(t−τ) = z − (w − Vθ)τ) the memory form
    /// equals the memoryless one.
    #[test]
    fn memory_form_reduces_to_memoryless() {
        let b = bench();
        let p = b.params().clone();
        for &w in &[-3.0, -2.0, 1.0, 1.7, 2.0, 3.0] {
            for &theta in &[0.0, 0.01, -0.02] {
                let z = 0.4;
                let delayed = [z - (w - p.v * theta) * p.tau(), theta, w];
                let (m, f) = (
                    b.planing_memory(z, theta, &delayed),
                    b.planing_memoryless(w),
                );
                close("immersion", m.immersion, f.immersion, 1e-14);
                close("alpha_p", m.alpha_p, f.alpha_p, 1e-14);
                close("force", m.force, f.force, 1e-10 * (1.0 + f.force.abs()));
            }
        }
    }

    /// Planing pushes the tail back toward the cavity axis (V9, qualitative): the force opposes the
    /// immersion, and its pitching moment turns the tail back.
    #[test]
    fn planing_opposes_immersion() {
        let b = Benchmark::new(BenchmarkParams {
            memory_effect: false,
            ..Default::default()
        })
        .expect("valid");
        let u = [0.0; 2];
        let (dx_low, pl) = b.rhs(&[0.0, 0.0, 2.5, 0.0], &u, &[0.0, 0.0, 2.5]);
        let (dx_free, _) = Benchmark::new(BenchmarkParams {
            planing_coefficient: 0.0,
            memory_effect: false,
            ..Default::default()
        })
        .expect("valid")
        .rhs(&[0.0, 0.0, 2.5, 0.0], &u, &[0.0, 0.0, 2.5]);
        assert!(pl.active() && pl.force < 0.0);
        assert!(
            dx_low[3] < dx_free[3],
            "tail pushed up must pitch the nose down"
        );
    }
}
