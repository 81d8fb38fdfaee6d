//! Multilinear interpolation over the scheduling grid, as the controller FMU evaluates it.

use super::config::Config;
use crate::analysis::{Controller, GenPlant};

/// The multilinear interpolation weights at `rho` (clamped to the box) over the row-major
/// (first parameter outer) grid of two breakpoint lists: `(flat index, weight)`, weights > 0.
pub fn multilinear_weights(bps: [&[f64]; 2], rho: &[f64]) -> Vec<(usize, f64)> {
    let mut idx = [0usize; 2];
    let mut frac = [0.0; 2];
    for j in 0..2 {
        let bp = bps[j];
        let x = rho[j].clamp(bp[0], bp[bp.len() - 1]);
        let mut i = 0;
        while i + 2 < bp.len() && x > bp[i + 1] {
            i += 1;
        }
        if bp.len() > 1 {
            idx[j] = i;
            frac[j] = (x - bp[i]) / (bp[i + 1] - bp[i]);
        }
    }
    let ns = bps[1].len();
    let mut out = Vec::with_capacity(4);
    for (di, wi) in [(0, 1.0 - frac[0]), (1, frac[0])] {
        for (dj, wj) in [(0, 1.0 - frac[1]), (1, frac[1])] {
            let w = wi * wj;
            if w > 0.0 {
                out.push(((idx[0] + di) * ns + idx[1] + dj, w));
            }
        }
    }
    out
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
