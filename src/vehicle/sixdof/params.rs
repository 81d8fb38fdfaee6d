//! Parameters of the 6-DOF plant, their provenance, and the quantities derived from them.
//!
//! Provenance tags follow `docs/model.md` section 0: **VERIFIED** (read in a cited source),
//! **RECONSTRUCTED** (literature structure or first principles, not checked against the primary
//! text), **COMPUTED** (calculated from the spec's formulas), **NOT RECOVERED** (a substitute).

use super::PlantError;
use super::cavity::profile;
pub use crate::vehicle::logvinovich::CavityVariant;
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// The cavitator force model (docs/model.md 2.3).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CavitatorModel {
    /// Default: the benchmark's lifting-surface convention `f_c = -q_c A C_x [1, alpha_y, alpha_p]`
    /// (reproduces the benchmark and the seed's non-minimum-phase fin-only response).
    BenchmarkLift,
    /// The exact pressure force along the disk normal, `f_c = -q_c A C_x cos(alpha_c) n`.
    DiskNormal,
}

/// Every parameter of the 6-DOF plant (SI units, radians).
///
/// Defaults reproduce the Dzielski-Kurdila geometry (docs/model.md 1.2, 2.2), so that the 6-DOF
/// model collapses onto the longitudinal benchmark in the pitch plane (V13).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PlantParams {
    /// Water density `rho` \[kg/m^3\]. Default 1000: a project decision (docs/model.md 1.2; the
    /// benchmark is normalised and does not fix it).
    pub rho: f64,
    /// Gravity `g` \[m/s^2\]. Default 9.81, RECONSTRUCTED (benchmark table).
    pub g: f64,
    /// Body length `L`, cavitator to transom \[m\]. Default 1.8, RECONSTRUCTED (benchmark).
    pub length: f64,
    /// Body (cylinder) radius `R` \[m\]. Default 0.0508, RECONSTRUCTED (benchmark).
    pub radius: f64,
    /// Cavitator (disk) radius `R_n` \[m\]. Default 0.0191, RECONSTRUCTED (benchmark).
    pub cavitator_radius: f64,
    /// Fin span `s`, radial, from the body surface \[m\]. Default `2 R` = 0.1016: NOT RECOVERED,
    /// **arbitrary** substitute (docs/model.md 2.2).
    pub fin_span: f64,
    /// Fin chord `c` \[m\]. Default `R` = 0.0508: NOT RECOVERED, **arbitrary** substitute
    /// (docs/model.md 2.2). It enters only through the wetted area `c s_w` and is absorbed by the
    /// lift-slope calibration at the reference point.
    pub fin_chord: f64,
    /// Density ratio `m_bar = rho_m / rho` \[-\]. Default 2, RECONSTRUCTED (benchmark).
    pub density_ratio: f64,
    /// Cavity profile variant (docs/model.md 1.4). Default [`CavityVariant::Variant1`],
    /// RECONSTRUCTED.
    pub cavity_variant: CavityVariant,
    /// Cavitation number at which the fin lift slope is calibrated \[-\]. Default 0.03 (the benchmark's
    /// sigma, RECONSTRUCTED). The sigma *input* never changes the calibration
    /// (docs/interfaces.md 3).
    pub calibration_sigma: f64,
    /// Multiplier on the geometric mass \[-\]. Default 1 (mass from the cone+cylinder geometry).
    pub mass_scale: f64,
    /// Multiplier on the geometric moments of inertia \[-\]. Default 1.
    pub inertia_scale: f64,
    /// Disk drag coefficient at sigma = 0, `C_x0` \[-\]. Default 0.82, RECONSTRUCTED for the benchmark
    /// (the value is VERIFIED as a constant in third-party code, docs/model.md 1.2).
    pub c_x0: f64,
    /// Fin effectiveness `n` (fin lift / cavitator lift coefficient) \[-\]. Default 0.5,
    /// RECONSTRUCTED (benchmark). The fin lift slope is calibrated from it (docs/model.md 2.4).
    pub fin_effectiveness: f64,
    /// Cavitator force model (docs/model.md 2.3). Default [`CavitatorModel::BenchmarkLift`].
    pub cavitator_model: CavitatorModel,
    /// Cavity memory on (sections centred where the cavitator passed, docs/model.md 2.6; the
    /// principle is VERIFIED, the implementation RECONSTRUCTED) or off (a straight tube along
    /// `-v_c` from the cavitator). Default true.
    pub memory_effect: bool,
    /// Fin sweepback angle `Lambda` \[rad\]. Default 0, NOT RECOVERED. The normative calibration fixes
    /// the product `C_La,f cos(Lambda)`, so under that calibration the sweep changes only the
    /// reported `C_La,f`, not the forces (docs/model.md 2.4: "the calibration absorbs cos Lambda").
    pub fin_sweep: f64,
    /// Fin profile drag coefficient `C_D0,f` \[-\]. Default 0 (docs/model.md 2.4: non-zero breaks
    /// the benchmark collapse), NOT RECOVERED.
    pub fin_drag_coefficient: f64,
    /// Optional planing drag `|f_p| |alpha_p|` along `-x` at the transom (docs/model.md 2.5).
    /// Default false, RECONSTRUCTED.
    pub planing_drag: bool,
    /// Optional buoyant rise of the cavity sections, `-g tau^2/2` along Earth z (docs/model.md 1.6,
    /// 2.6 step 3). Default false, RECONSTRUCTED.
    pub buoyant_drift: bool,
    /// Leading coefficient of the planing force, multiplying `rho pi R^2 |v|^2` \[-\]. Default 1,
    /// RECONSTRUCTED (docs/model.md 1.5 asks that it be configurable: third-party code omits pi or
    /// uses 1/2).
    pub planing_coefficient: f64,
    /// Actuator time constant `tau_act` \[s\] of every deflection (first-order lag). Default 0.01,
    /// docs/interfaces.md 3 (a design choice, NOT RECOVERED for the vehicle).
    pub tau_act: f64,
    /// Actuator position limit `delta_max` \[rad\], symmetric. Default 0.35, docs/interfaces.md 3.
    pub delta_max: f64,
    /// Length of cavitator path kept in the history buffer \[s\]. Default 0.1 s, four times the
    /// delay `L/V` at 75 m/s (memory for speeds down to 18 m/s). A project choice.
    pub history_span: f64,
}

impl Default for PlantParams {
    fn default() -> Self {
        let radius = 0.0508;
        PlantParams {
            rho: 1000.0,
            g: 9.81,
            length: 1.8,
            radius,
            cavitator_radius: 0.0191,
            fin_span: 2.0 * radius,
            fin_chord: radius,
            density_ratio: 2.0,
            cavity_variant: CavityVariant::Variant1,
            calibration_sigma: 0.03,
            mass_scale: 1.0,
            inertia_scale: 1.0,
            c_x0: 0.82,
            fin_effectiveness: 0.5,
            cavitator_model: CavitatorModel::BenchmarkLift,
            memory_effect: true,
            fin_sweep: 0.0,
            fin_drag_coefficient: 0.0,
            planing_drag: false,
            buoyant_drift: false,
            planing_coefficient: 1.0,
            tau_act: 0.01,
            delta_max: 0.35,
            history_span: 0.1,
        }
    }
}

/// Quantities derived from [`PlantParams`] (all COMPUTED from the geometry, docs/model.md 1.2, 2.2,
/// 2.4).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Derived {
    /// Mass `m` \[kg\]: `(7/9) m_bar rho pi R^2 L`, times `mass_scale` (22.700 kg by default, V3).
    pub mass: f64,
    /// Centre of gravity aft of the cavitator, `x_g = (17/28) L` \[m\] (1.0929 m, V3).
    pub x_g: f64,
    /// Roll inertia about the c.g. `I_xx = (11/30) m_bar rho pi R^4 L`, times `inertia_scale` \[kg m^2\].
    pub i_xx: f64,
    /// Pitch = yaw inertia about the c.g. `I_cg = I_nose - m x_g^2`, times `inertia_scale` \[kg m^2\]
    /// (3.956 kg m^2 by default, V3).
    pub i_cg: f64,
    /// Cavitator position from the c.g., body axes \[m\]: `[x_g, 0, 0]` (docs/model.md 2.2,
    /// normative).
    pub r_c: [f64; 3],
    /// Transom centre from the c.g., body axes \[m\]: `[-(L - x_g), 0, 0]` (docs/model.md 2.2).
    pub r_t: [f64; 3],
    /// Wetted fin span in the calibration condition (straight flight, d = 0, sigma =
    /// `calibration_sigma`) \[m\] (0.062225 m by default).
    pub fin_wetted_span_trim: f64,
    /// Relative fin immersion `eta` in the calibration condition \[-\] (0.6124 by default).
    pub fin_immersion_trim: f64,
    /// Calibrated product `C_La,f cos(Lambda)` \[1/rad\] (docs/model.md 2.4 normative calibration:
    /// `n C_x0 (1 + sigma_cal) pi R_n^2 / (2 c s_w,trim)`, 0.07656 by default).
    pub fin_lift_slope_cos_sweep: f64,
    /// The fin lift slope `C_La,f` itself \[1/rad\] (the product over `cos(Lambda)`).
    pub fin_lift_slope: f64,
}

impl Derived {
    /// Cavitator position as a vector (body axes, from the c.g.) \[m\].
    #[inline]
    pub fn r_c(&self) -> Vector3<f64> {
        Vector3::from(self.r_c)
    }
    /// Transom centre as a vector (body axes, from the c.g.) \[m\].
    #[inline]
    pub fn r_t(&self) -> Vector3<f64> {
        Vector3::from(self.r_t)
    }
}

fn positive(name: &str, v: f64) -> Result<(), PlantError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(PlantError::new(
            name,
            format!("parameter {name} must be finite and > 0, got {v}"),
        ))
    }
}

fn non_negative(name: &str, v: f64) -> Result<(), PlantError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(PlantError::new(
            name,
            format!("parameter {name} must be finite and >= 0, got {v}"),
        ))
    }
}

impl PlantParams {
    /// Checks every parameter; the error names the offending one.
    pub fn validate(&self) -> Result<(), PlantError> {
        positive("rho", self.rho)?;
        non_negative("g", self.g)?;
        positive("L", self.length)?;
        positive("R", self.radius)?;
        positive("R_n", self.cavitator_radius)?;
        positive("span", self.fin_span)?;
        positive("chord", self.fin_chord)?;
        positive("density_ratio", self.density_ratio)?;
        positive("calibration_sigma", self.calibration_sigma)?;
        positive("mass_scale", self.mass_scale)?;
        positive("inertia_scale", self.inertia_scale)?;
        positive("C_x0", self.c_x0)?;
        positive("fin_effectiveness", self.fin_effectiveness)?;
        non_negative("C_D0_f", self.fin_drag_coefficient)?;
        non_negative("planing_coefficient", self.planing_coefficient)?;
        positive("tau_act", self.tau_act)?;
        positive("delta_max", self.delta_max)?;
        positive("history_span", self.history_span)?;
        if !(self.fin_sweep.is_finite() && self.fin_sweep.abs() < 1.4) {
            return Err(PlantError::new(
                "fin_sweep",
                format!(
                    "parameter fin_sweep must be finite with |fin_sweep| < 1.4 rad, got {}",
                    self.fin_sweep
                ),
            ));
        }
        if self.cavitator_radius >= self.radius {
            return Err(PlantError::new(
                "R_n",
                format!(
                    "parameter R_n = {} must be smaller than the body radius R = {}",
                    self.cavitator_radius, self.radius
                ),
            ));
        }
        Ok(())
    }

    /// Validates the parameters and computes the derived quantities.
    ///
    /// Fails (naming the parameter) when a parameter is out of range, or when the calibration
    /// condition has no wetted fin span (`calibration_sigma` so small that the cavity covers the
    /// fins, or so large that the cavity closes ahead of the transom).
    pub fn derive(&self) -> Result<Derived, PlantError> {
        self.validate()?;
        let (l, r) = (self.length, self.radius);
        let pi = std::f64::consts::PI;
        // Cone (length L/3) + cylinder (2L/3) of radius R, uniform density m_bar rho
        // (docs/model.md 1.2, RECONSTRUCTED and re-derived; coefficients 7/9, 17/36, 11/60,
        // 133/405).
        let rho_m_vol = self.density_ratio * self.rho * pi * r * r * l;
        let m_geom = 7.0 / 9.0 * rho_m_vol;
        let x_g = 17.0 / 28.0 * l;
        let i_nose = rho_m_vol * (11.0 / 60.0 * r * r + 133.0 / 405.0 * l * l);
        let i_cg_geom = i_nose - m_geom * x_g * x_g;
        let i_xx_geom = 11.0 / 30.0 * rho_m_vol * r * r;
        // Fin calibration (docs/model.md 2.4, normative).
        let (rc_cal, _) = profile(self, l, self.calibration_sigma).map_err(|e| {
            PlantError::new(
                "calibration_sigma",
                format!("fin calibration impossible: {}", e.message),
            )
        })?;
        let s_w = (r + self.fin_span - r.max(rc_cal)).clamp(0.0, self.fin_span);
        if s_w <= 0.0 {
            return Err(PlantError::new(
                "calibration_sigma",
                format!(
                    "fin calibration impossible: at calibration_sigma = {} the cavity radius \
                     {rc_cal} m at the transom covers the whole fin span (tip at {} m)",
                    self.calibration_sigma,
                    r + self.fin_span
                ),
            ));
        }
        let cla_cos = self.fin_effectiveness
            * self.c_x0
            * (1.0 + self.calibration_sigma)
            * pi
            * self.cavitator_radius.powi(2)
            / (2.0 * self.fin_chord * s_w);
        Ok(Derived {
            mass: m_geom * self.mass_scale,
            x_g,
            i_xx: i_xx_geom * self.inertia_scale,
            i_cg: i_cg_geom * self.inertia_scale,
            r_c: [x_g, 0.0, 0.0],
            r_t: [-(l - x_g), 0.0, 0.0],
            fin_wetted_span_trim: s_w,
            fin_immersion_trim: s_w / self.fin_span,
            fin_lift_slope_cos_sweep: cla_cos,
            fin_lift_slope: cla_cos / self.fin_sweep.cos(),
        })
    }
}
