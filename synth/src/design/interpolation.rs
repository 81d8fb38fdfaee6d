//! Multilinear interpolation over the scheduling grid with the controller runtime's own cell search
//! and weights ([`hssv::lpv::grid::Grid`]), so the analysis evaluates the controller as the FMU
//! does.

use super::config::Config;
use crate::analysis::{Controller, GenPlant};
use hssv::lpv::grid::Grid;

/// The multilinear interpolation weights at `rho` (clamped to the box) over the row-major
/// (first parameter outer) grid of two breakpoint lists: `(flat index, weight)` for the corners of
/// the cell holding `rho` whose weight is not zero, in the runtime's order
/// ([`Grid::weights`]). Panics unless both lists are non-empty, finite and strictly increasing.
pub fn multilinear_weights(bps: [&[f64]; 2], rho: &[f64]) -> Vec<(usize, f64)> {
    Grid::new(bps.iter().map(|b| b.to_vec()).collect())
        .unwrap_or_else(|e| panic!("interpolation grid: {e}"))
        .weights(rho)
}

/// Multilinear interpolation of gridded controllers at `rho` (clamped), as the FMU does.
pub fn interpolate(cfg: &Config, ks: &[Controller], rho: &[f64]) -> Controller {
    interpolate_on([&cfg.scheduling.v, &cfg.scheduling.sigma], ks, rho)
}

/// Multilinear interpolation of controllers given on the row-major grid of `bps` at `rho`
/// (clamped).
pub fn interpolate_on(bps: [&[f64]; 2], ks: &[Controller], rho: &[f64]) -> Controller {
    let mut w = multilinear_weights(bps, rho).into_iter();
    let (i0, w0) = w.next().expect("at least one weight is positive");
    let k = &ks[i0];
    let mut out = Controller {
        ak: &k.ak * w0,
        bk: &k.bk * w0,
        ck: &k.ck * w0,
        dk: &k.dk * w0,
    };
    for (i, wi) in w {
        out.ak += &ks[i].ak * wi;
        out.bk += &ks[i].bk * wi;
        out.ck += &ks[i].ck * wi;
        out.dk += &ks[i].dk * wi;
    }
    out
}

/// Multilinear interpolation of raw generalized plants over a row-major grid (the LPV plant of the
/// time-varying check between its linearization points).
pub fn interpolate_plant(bps: [&[f64]; 2], plants: &[GenPlant], rho: &[f64]) -> GenPlant {
    let mut w = multilinear_weights(bps, rho).into_iter();
    let (i0, w0) = w.next().expect("at least one weight is positive");
    let mut out = plants[i0].clone();
    out.a *= w0;
    out.b *= w0;
    out.c *= w0;
    out.d *= w0;
    for (i, wi) in w {
        out.a += &plants[i].a * wi;
        out.b += &plants[i].b * wi;
        out.c += &plants[i].c * wi;
        out.d += &plants[i].d * wi;
    }
    out
}
