//! Where the design's certificate holds at the common gamma: inside the flyable envelope; outside
//! it at `scheduling.relax_outside_envelope` times gamma, by weighting the errors of the plants the
//! LMIs see by `1/relax` there.

use super::config::Config;
use super::plant::{PlantPoint, flyable_envelope};
use crate::analysis::GenPlant;
use crate::error::SynthError;
use hssv::vehicle::sixdof::{Envelope, PlantParams};

/// The flyable envelope over the design box and the relaxation of the certificate outside it.
pub(super) struct Certificate {
    /// The flyable envelope ([`flyable_envelope`]).
    pub(super) envelope: Envelope,
    /// `scheduling.relax_outside_envelope`, a finite number >= 1.
    pub(super) relax: f64,
}

impl Certificate {
    /// The envelope over the config's grid; errors when the relaxation is not a finite number >= 1.
    pub(super) fn new(cfg: &Config, params: &PlantParams) -> Result<Certificate, SynthError> {
        let (vb, sb) = (&cfg.scheduling.v, &cfg.scheduling.sigma);
        let envelope = flyable_envelope(params, vb, sb)?;
        let relax = cfg.scheduling.relax_outside_envelope;
        if !(relax.is_finite() && relax >= 1.0) {
            return Err(SynthError::config(
                "scheduling.relax_outside_envelope",
                format!(
                    "scheduling.relax_outside_envelope = {relax}: must be a finite number >= 1"
                ),
            ));
        }
        Ok(Certificate { envelope, relax })
    }

    /// Inside the flyable envelope: the certificate at gamma; outside it at relax * gamma.
    pub(super) fn inside(&self, rho: &[f64]) -> bool {
        self.envelope.contains(rho[0], rho[1])
    }

    /// The plant the LMIs (and the reconstruction) see: errors weighted by 1/relax outside.
    pub(super) fn lmi_plant(&self, p: &PlantPoint) -> GenPlant {
        let mut gp = p.gp.clone();
        if !self.inside(&p.rho) && self.relax != 1.0 {
            for i in 0..gp.ne {
                gp.c.row_mut(i).scale_mut(1.0 / self.relax);
                gp.d.row_mut(i).scale_mut(1.0 / self.relax);
            }
        }
        gp
    }
}
