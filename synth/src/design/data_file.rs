//! The controller data file of docs/interfaces.md 5 from the design's grid controllers.

use super::config::Config;
use super::genplant::controller_inputs;
use super::plant::{PlantPoint, mixer, plant_digest};
use crate::analysis::Controller;
use crate::error::SynthError;
use crate::lpvsyn::LpvPoint;
use hssv::lpv::data::{
    ControllerData, DataError, GridPoint, PHYSICAL_CHANNELS, SCHEMA_VERSION, Scheduling,
    VIRTUAL_CONTROLS, from_dmatrix, to_dmatrix,
};
use hssv::vehicle::sixdof::{Envelope, PlantParams};
use nalgebra::DMatrix;

/// The data file of the controllers `lpv` at the grid points `plants` (the config's grid,
/// row-major), certified at `gamma` over `envelope`; validated. Its `content_sha256` is left
/// empty ([`ControllerData::to_json`] fills it in).
pub(super) fn controller_data(
    cfg: &Config,
    params: &PlantParams,
    plants: &[PlantPoint],
    lpv: &[LpvPoint],
    envelope: &Envelope,
    gamma: f64,
) -> Result<ControllerData, DataError> {
    let (vb, sb) = (&cfg.scheduling.v, &cfg.scheduling.sigma);
    let mix = mixer();
    let digest = plant_digest(params, vb, sb);
    let points = plants
        .iter()
        .zip(lpv)
        .map(|(p, k)| GridPoint {
            rho: p.rho.clone(),
            u_trim: PHYSICAL_CHANNELS
                .iter()
                .map(|c| p.lin.trim.input.get(c).unwrap_or(0.0))
                .collect(),
            ak0: from_dmatrix(&k.k0.ak),
            ak_rho_dot: k.ak_rate.iter().map(from_dmatrix).collect(),
            bk: from_dmatrix(&k.k0.bk),
            ck: from_dmatrix(&k.k0.ck),
            dk: from_dmatrix(&k.k0.dk),
        })
        .collect();
    let data = ControllerData {
        schema_version: SCHEMA_VERSION,
        scheduling: Scheduling {
            names: vec!["V".into(), "sigma".into()],
            units: vec!["m/s".into(), "1".into()],
            breakpoints: vec![vb.clone(), sb.clone()],
            interpolation: "multilinear".into(),
        },
        rate_bounds: cfg.scheduling.rate_bounds.clone(),
        inputs: controller_inputs(&cfg.weights),
        virtual_controls: VIRTUAL_CONTROLS.iter().map(|s| s.to_string()).collect(),
        physical_channels: PHYSICAL_CHANNELS.iter().map(|s| s.to_string()).collect(),
        points,
        mixer: from_dmatrix(&mix),
        limits: vec![params.delta_max; 6],
        gamma,
        plant_digest: digest,
        envelope: Some(envelope.clone()),
        content_sha256: String::new(),
    };
    data.validate()?;
    Ok(data)
}

/// The controller of a data file's grid point `p` (AK at `rho_dot = 0`), read back for analysis:
/// its measurement columns padded with zeros to `ny`, as the FMU runtime acts on a file that
/// measures fewer inputs than the plant offers (a rate-only file against a design with
/// incidence). An error when it measures more than `ny`.
pub fn grid_point_controller(p: &GridPoint, ny: usize) -> Result<Controller, SynthError> {
    let pad = |m: &[Vec<f64>]| -> Result<DMatrix<f64>, SynthError> {
        let d = to_dmatrix(m);
        if d.ncols() > ny {
            return Err(SynthError::Baseline(format!(
                "the controller measures {} inputs, the plant offers {ny}",
                d.ncols()
            )));
        }
        let mut out = DMatrix::zeros(d.nrows(), ny);
        out.columns_mut(0, d.ncols()).copy_from(&d);
        Ok(out)
    };
    Ok(Controller {
        ak: to_dmatrix(&p.ak0),
        bk: pad(&p.bk)?,
        ck: to_dmatrix(&p.ck),
        dk: pad(&p.dk)?,
    })
}
