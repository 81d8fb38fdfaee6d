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

#[cfg(test)]
mod tests {
    use super::*;

    /// The synthesis's own weights before they were the runtime's (the cell below an interior
    /// grid line, the second parameter's corners inner), kept as the reference of the merge.
    fn previous_weights(bps: [&[f64]; 2], rho: &[f64]) -> Vec<(usize, f64)> {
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

    #[test]
    fn the_runtime_weights_are_the_previous_ones_up_to_their_order() {
        let v = [60.0, 70.0, 75.0, 80.0, 85.0, 90.0, 100.0];
        let s = [0.02, 0.025, 0.03, 0.035];
        let one = [80.0];
        for (k, bps) in [[&v[..], &s[..]], [&one[..], &s[..]], [&v[..], &one[..]]]
            .into_iter()
            .enumerate()
        {
            for i in 0..=200 {
                // Off the grid, inside, on grid lines and on grid points.
                let rho = [55.0 + 0.25 * i as f64, 0.015 + 0.000125 * i as f64];
                let mut new = multilinear_weights(bps, &rho);
                let mut old = previous_weights(bps, &rho);
                new.sort_by_key(|x| x.0);
                old.sort_by_key(|x| x.0);
                assert_eq!(new, old, "grid {k} at {rho:?}");
            }
        }
    }
}
