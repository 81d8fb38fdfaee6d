//! The steady Logvinovich cavity profile (docs/model.md 1.4, RECONSTRUCTED: the Semenenko
//! RTO-EN-010 form): the one definition that the longitudinal benchmark
//! ([`super::benchmark`]) and the 6-DOF plant ([`super::sixdof::cavity`]) both evaluate.
//!
//! ```text
//! C_x = C_x0 (1 + σ),  R_k = R_n sqrt(C_x/σ),  L_c = R_n (1.92/σ − 3),  a = 1 − 4.5 σ/(1 + σ)
//! K1 = 1 − x/L_c,  x = ξ (variant 1)  or  ξ − 2 R_n (variant 2)
//! K2 = sqrt(1 − a |K1|^(2/κ)),  R_c = R_k K2
//! dR_c/dξ = R_k (1/κ) a sign(K1) |K1|^(2/κ − 1) / (L_c K2)
//! ```
//!
//! with `ξ` the distance aft of the cavitator and `κ = 0.85` (`2/κ = 40/17`). `R_c` is in the unit
//! of `R_n`, `dR_c/dξ` is dimensionless (a body station moving at speed `V` sees the wall contract
//! at `V dR_c/dξ`).
//!
//! The validity checks on `σ`, `L_c` and `a` belong to the callers, whose checks differ and whose
//! messages name their own parameters: [`Scales::new`] checks nothing. [`Scales::at`] refuses only
//! a station where the profile does not exist, `1 − a |K1|^(2/κ)` NaN or `<= 0` (the cavity has
//! closed ahead of it), which every caller refuses alike.

use serde::{Deserialize, Serialize};

/// The `1.92` of `L_c = R_n (1.92/σ − 3)`, the distance scale to the maximum-radius section; also
/// the ratio `R_1/R_n` of the cavity radius at the start of the profile to the cavitator radius
/// (docs/model.md 1.4, RECONSTRUCTED).
pub const LC_NUMERATOR: f64 = 1.92;
/// The `3` of `L_c = R_n (1.92/σ − 3)` (docs/model.md 1.4, RECONSTRUCTED).
pub const LC_OFFSET: f64 = 3.0;
/// The `4.5` of `a = 1 − 4.5 σ/(1 + σ)` (`= 1 − R_1²/R_k²` with `R_1 = 1.92 R_n`), docs/model.md
/// 1.4, RECONSTRUCTED.
pub const A_FACTOR: f64 = 4.5;
/// The profile exponent `κ` (`K2 = sqrt(1 − a |K1|^(2/κ))`, `2/κ = 40/17`), docs/model.md 1.4,
/// RECONSTRUCTED.
pub const KAPPA: f64 = 0.85;
/// The variant 2 offset of the profile abscissa in cavitator radii (`x = ξ − 2 R_n`),
/// docs/model.md 1.4.
pub const VARIANT2_OFFSET_RN: f64 = 2.0;

/// Which form of the cavity profile's `K1` is used (docs/model.md 1.4; the benchmark's form is
/// uncertain, RECONSTRUCTED).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum CavityVariant {
    /// `K1 = 1 - x/L_c` (recommended default, docs/model.md 1.4).
    Variant1,
    /// `K1 = 1 - (x - 2 R_n)/L_c` (Semenenko's offset `x1 = 2 R_n`).
    Variant2,
}

impl CavityVariant {
    /// The profile abscissa `x` of the station `xi` aft of a cavitator of radius `r_n`.
    pub fn abscissa(self, xi: f64, r_n: f64) -> f64 {
        match self {
            CavityVariant::Variant1 => xi,
            CavityVariant::Variant2 => xi - VARIANT2_OFFSET_RN * r_n,
        }
    }
}

/// The scales of the profile at one cavitation number, unchecked (see the module documentation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// Cavitator radius `R_n`.
    pub r_n: f64,
    /// Maximum cavity radius `R_k = R_n sqrt(C_x/σ)`.
    pub r_k: f64,
    /// Distance scale to the maximum-radius section `L_c = R_n (1.92/σ − 3)`.
    pub l_c: f64,
    /// `a = 1 − 4.5 σ/(1 + σ)` \[-\].
    pub a: f64,
}

/// The profile at one station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Station {
    /// `K1 = 1 − x/L_c` \[-\].
    pub k1: f64,
    /// `K2 = sqrt(1 − a |K1|^(2/κ))` \[-\].
    pub k2: f64,
    /// Cavity radius `R_c = R_k K2`.
    pub r_c: f64,
    /// Slope `dR_c/dξ` \[-\], `ξ` aft (negative aft of the maximum-radius section).
    pub dr_dxi: f64,
}

/// A station at which the profile does not exist: the cavity has closed ahead of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Closed {
    /// `K1` at the station \[-\].
    pub k1: f64,
    /// `1 − a |K1|^(2/κ)`, NaN or `<= 0` \[-\].
    pub radicand: f64,
}

impl Scales {
    /// The scales for a disk cavitator of radius `r_n` with drag coefficient `c_x0` at `σ = 0`, at
    /// cavitation number `sigma`. No checks: a `sigma` or `r_n` outside the profile's domain gives
    /// non-finite or non-positive scales, which the caller refuses as it sees fit.
    pub fn new(r_n: f64, c_x0: f64, sigma: f64) -> Scales {
        let c_x = c_x0 * (1.0 + sigma);
        Scales {
            r_n,
            r_k: r_n * (c_x / sigma).sqrt(),
            l_c: r_n * (LC_NUMERATOR / sigma - LC_OFFSET),
            a: 1.0 - A_FACTOR * sigma / (1.0 + sigma),
        }
    }

    /// The profile at the station `xi` aft of the cavitator, with `K1` in the form of `variant`;
    /// [`Closed`] where `1 − a |K1|^(2/κ)` is NaN or `<= 0`.
    pub fn at(&self, xi: f64, variant: CavityVariant) -> Result<Station, Closed> {
        let x = variant.abscissa(xi, self.r_n);
        let k1 = 1.0 - x / self.l_c;
        let k1a = k1.abs();
        // 2/kappa = 40/17, 2/kappa - 1 = 23/17, 1/kappa = 20/17.
        let k1a_e2 = k1a.powf(2.0 / KAPPA);
        let radicand = 1.0 - self.a * k1a_e2;
        if radicand.is_nan() || radicand <= 0.0 {
            return Err(Closed { k1, radicand });
        }
        let k2 = radicand.sqrt();
        // |K1|^(2/kappa - 1) = |K1|^(2/kappa) / |K1| (one power; |K1| = 0 gives slope 0).
        let k1a_e2m1 = if k1a > 0.0 { k1a_e2 / k1a } else { 0.0 };
        Ok(Station {
            k1,
            k2,
            r_c: self.r_k * k2,
            dr_dxi: self.r_k * (1.0 / KAPPA) * self.a * k1.signum() * k1a_e2m1 / (self.l_c * k2),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// V6 (docs/model.md 1.4 table, COMPUTED) at the benchmark's defaults: R_k, L_c, a, and K1,
    /// R_c, V dR_c/dξ at the transom for both variants.
    #[test]
    fn v6_at_the_transom() {
        let s = Scales::new(0.0191, 0.82, 0.03);
        let close = |what: &str, got: f64, want: f64, tol: f64| {
            assert!((got - want).abs() < tol, "{what} = {got}, want {want}")
        };
        close("R_k", s.r_k, 0.10134, 5e-6);
        close("L_c", s.l_c, 1.16510, 5e-6);
        close("a", s.a, 0.86893, 5e-6);
        for (variant, k1, r_c, rdot) in [
            (CavityVariant::Variant1, -0.54493, 0.09018, -3.2965),
            (CavityVariant::Variant2, -0.51214, 0.09177, -2.9783),
        ] {
            let p = s
                .at(1.8, variant)
                .expect("the profile exists at the transom");
            close("K1", p.k1, k1, 5e-6);
            close("R_c", p.r_c, r_c, 5e-6);
            close("Rdot_c", 75.0 * p.dr_dxi, rdot, 5e-5);
        }
        // The cavity has closed ahead of the transom at sigma = 0.041.
        let closed = Scales::new(0.0191, 0.82, 0.041).at(1.8, CavityVariant::Variant1);
        assert!(closed.is_err_and(|c| c.radicand <= 0.0), "{closed:?}");
    }
}
