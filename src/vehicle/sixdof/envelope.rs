//! The flyable envelope: where the zero-incidence trim leaves the actuators room to manoeuvre.
//!
//! The benchmark geometry needs most of its elevator to trim at low speed and low cavitation
//! number (the fins are barely immersed: 28 % of the span at sigma = 0.02): at 60 m/s,
//! sigma = 0.020 the trim takes 96 % of `delta_max`, at 70 m/s 70 %. No controller tracks a rate
//! step there, because the step's own deflection does not fit. The flyable envelope is therefore
//! defined by trim authority: a point (V, sigma) is flyable when every trim deflection (cavitator
//! and fins) is at most [`TRIM_AUTHORITY_FRACTION`] of `delta_max`. The trim deflections fall
//! monotonically with sigma at every speed (deeper immersion, more fin lift per radian), so the
//! envelope is `sigma >= sigma_min(V)` inside the design box, found by bisection.

use super::PlantError;
use super::params::PlantParams;
use super::trim::trim;
use serde::{Deserialize, Serialize};

/// Largest share of `delta_max` a trim deflection may take for the point to be flyable (-).
/// RECONSTRUCTED (project choice): 40 % of the travel is left for the manoeuvre and the loop; a
/// q step of 0.1 rad/s needs about 0.12 rad more elevator at (70, 0.0225), where the trim takes
/// 0.195 of 0.35 rad.
pub const TRIM_AUTHORITY_FRACTION: f64 = 0.6;

/// Largest |trim deflection| over the six channels, as a fraction of `delta_max` (-).
pub fn trim_authority(params: &PlantParams, speed: f64, sigma: f64) -> Result<f64, PlantError> {
    let tr = trim(params, speed, sigma)?;
    let d = tr.inputs.deflections();
    let largest = d.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    Ok(largest / params.delta_max)
}

/// The flyable envelope over a speed grid: the smallest flyable sigma per speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelope {
    /// The trim-authority fraction that defines it (-).
    pub trim_authority_fraction: f64,
    /// Speeds (m/s), strictly increasing.
    #[serde(rename = "V")]
    pub speeds: Vec<f64>,
    /// The smallest flyable sigma at each speed (-); between speeds linear. `null` where no
    /// sigma of the box is flyable.
    pub sigma_min: Vec<Option<f64>>,
    /// The largest sigma the envelope considers (the design box's upper edge) (-).
    pub sigma_max: f64,
}

impl Envelope {
    /// The envelope at `speeds` over sigma in `[sigma_lo, sigma_hi]`, `sigma_min` to 1e-6.
    pub fn compute(
        params: &PlantParams,
        speeds: &[f64],
        sigma_lo: f64,
        sigma_hi: f64,
        fraction: f64,
    ) -> Result<Envelope, PlantError> {
        let mut sigma_min = Vec::with_capacity(speeds.len());
        for &v in speeds {
            let ok = |s: f64| -> Result<bool, PlantError> {
                Ok(trim_authority(params, v, s)? <= fraction)
            };
            let found = if ok(sigma_lo)? {
                Some(sigma_lo)
            } else if !ok(sigma_hi)? {
                None
            } else {
                let (mut lo, mut hi) = (sigma_lo, sigma_hi);
                while hi - lo > 1e-6 {
                    let mid = 0.5 * (lo + hi);
                    if ok(mid)? {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                Some(hi)
            };
            sigma_min.push(found);
        }
        Ok(Envelope {
            trim_authority_fraction: fraction,
            speeds: speeds.to_vec(),
            sigma_min,
            sigma_max: sigma_hi,
        })
    }

    /// The smallest flyable sigma at speed `v` (linear between the tabulated speeds; `None`
    /// outside the speed range or where a neighbouring speed has none).
    pub fn sigma_min_at(&self, v: f64) -> Option<f64> {
        let n = self.speeds.len();
        if n == 0 || !(self.speeds[0]..=self.speeds[n - 1]).contains(&v) {
            return None;
        }
        let k = self
            .speeds
            .partition_point(|&s| s <= v)
            .clamp(1, n.max(2) - 1);
        if n == 1 {
            return self.sigma_min[0];
        }
        let (a, b) = (self.sigma_min[k - 1]?, self.sigma_min[k]?);
        let t = (v - self.speeds[k - 1]) / (self.speeds[k] - self.speeds[k - 1]);
        Some(a + t * (b - a))
    }

    /// Whether (V, sigma) lies in the flyable envelope (with a 1e-9 tolerance on sigma).
    pub fn contains(&self, v: f64, sigma: f64) -> bool {
        self.sigma_min_at(v)
            .is_some_and(|s| sigma >= s - 1e-9 && sigma <= self.sigma_max + 1e-9)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The trim authorities the issue and the README quote, recomputed: 96 % at (60, 0.020),
    /// 70 % at (70, 0.020), and the points the envelope campaign flies on either side of the
    /// 60 % boundary.
    #[test]
    fn trim_authority_matches_the_quoted_figures_and_bounds_the_envelope() {
        let p = PlantParams::default();
        let a = |v, s| trim_authority(&p, v, s).unwrap();
        assert!((a(60.0, 0.020) - 0.955).abs() < 0.01, "{}", a(60.0, 0.020));
        assert!((a(70.0, 0.020) - 0.70).abs() < 0.01, "{}", a(70.0, 0.020));
        let env = Envelope::compute(&p, &[60.0, 70.0, 80.0, 100.0], 0.020, 0.035, 0.6).unwrap();
        // At 80 and 100 m/s every sigma of the box is flyable.
        assert_eq!(env.sigma_min[2], Some(0.020));
        assert_eq!(env.sigma_min[3], Some(0.020));
        // At 60 m/s the boundary lies between 0.025 (63 %) and 0.0275 (52 %).
        let s60 = env.sigma_min[0].unwrap();
        assert!(s60 > 0.025 && s60 < 0.0275, "{s60}");
        assert!((a(60.0, s60) - 0.6).abs() < 1e-3);
        assert!(env.contains(60.0, 0.0275) && !env.contains(60.0, 0.025));
        assert!(env.contains(90.0, 0.020) && !env.contains(110.0, 0.03));
    }
}
