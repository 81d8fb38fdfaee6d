//! Regions overlapping in V, blended by C1 cubic partitions of unity (docs/synthesis.md 3.3), and
//! the Lyapunov bases built on them.

use super::config::Config;
use crate::error::SynthError;
use crate::lpvsyn::{Basis, BasisFn};
use std::sync::Arc;

/// The overlaps `[a_{r+1}, b_r]` of consecutive regions.
pub fn overlaps(regions: &[[f64; 2]]) -> Vec<(f64, f64)> {
    regions.windows(2).map(|w| (w[1][0], w[0][1])).collect()
}

/// The C1 cubic ramp `1 - 3t^2 + 2t^3` on [a, b] (1 below a, 0 above b) and its derivative.
fn ramp_down(v: f64, a: f64, b: f64) -> (f64, f64) {
    if v <= a {
        (1.0, 0.0)
    } else if v >= b {
        (0.0, 0.0)
    } else {
        let t = (v - a) / (b - a);
        (
            1.0 - 3.0 * t * t + 2.0 * t * t * t,
            (-6.0 * t + 6.0 * t * t) / (b - a),
        )
    }
}

/// The partition of unity `lambda_r(V)` and `d lambda_r / dV` for chained regions.
pub fn blend(regions: &[[f64; 2]], v: f64) -> Vec<(f64, f64)> {
    let ov = overlaps(regions);
    (0..regions.len())
        .map(|r| {
            let (mut l, mut dl) = (1.0, 0.0);
            if r > 0 {
                let (f, df) = ramp_down(v, ov[r - 1].0, ov[r - 1].1);
                // rising: 1 - f
                let (g, dg) = (1.0 - f, -df);
                dl = dl * g + l * dg;
                l *= g;
            }
            if r + 1 < regions.len() {
                let (f, df) = ramp_down(v, ov[r].0, ov[r].1);
                dl = dl * f + l * df;
                l *= f;
            }
            (l, dl)
        })
        .collect()
}

/// The product basis `{lambda_r(V) f_k(rho)}` (docs/synthesis.md 3.3).
pub fn blended_basis(cfg: &Config, regions: &[[f64; 2]]) -> Result<Basis, SynthError> {
    let ly = &cfg.lyapunov;
    let mut names = Vec::new();
    let mut funcs: Vec<BasisFn> = Vec::new();
    for r in 0..regions.len() {
        for term in &ly.y_basis {
            let regs = regions.to_vec();
            let (vr, vs, sr, ss) = (ly.v_ref, ly.v_scale, ly.sigma_ref, ly.sigma_scale);
            let f: BasisFn = match term.as_str() {
                "1" => Arc::new(|_r: &[f64]| (1.0, vec![0.0, 0.0])),
                "V" => Arc::new(move |rho: &[f64]| ((rho[0] - vr) / vs, vec![1.0 / vs, 0.0])),
                "sigma" => Arc::new(move |rho: &[f64]| ((rho[1] - sr) / ss, vec![0.0, 1.0 / ss])),
                "V*sigma" => Arc::new(move |rho: &[f64]| {
                    let (a, b) = ((rho[0] - vr) / vs, (rho[1] - sr) / ss);
                    (a * b, vec![b / vs, a / ss])
                }),
                "V^2" => Arc::new(move |rho: &[f64]| {
                    let a = (rho[0] - vr) / vs;
                    (a * a, vec![2.0 * a / vs, 0.0])
                }),
                "sigma^2" => Arc::new(move |rho: &[f64]| {
                    let b = (rho[1] - sr) / ss;
                    (b * b, vec![0.0, 2.0 * b / ss])
                }),
                other => {
                    return Err(SynthError::config(
                        "lyapunov.y_basis",
                        format!("unknown basis term {other:?}"),
                    ));
                }
            };
            names.push(format!("lambda_{r}*{term}"));
            funcs.push(Arc::new(move |rho: &[f64]| {
                let (l, dl) = blend(&regs, rho[0])[r];
                let (fv, df) = f(rho);
                (l * fv, vec![dl * fv + l * df[0], l * df[1]])
            }));
        }
    }
    Ok(Basis { names, funcs })
}

/// The basis of X for the given regions: `{1}` for `lyapunov.x = "constant"` (the normative
/// default), the blended Y basis ([`blended_basis`]) for `"affine"`.
pub fn xbasis(cfg: &Config, regions: &[[f64; 2]]) -> Result<Basis, SynthError> {
    match cfg.lyapunov.x.as_str() {
        "constant" => Ok(Basis::constant(2)),
        "affine" => blended_basis(cfg, regions),
        other => Err(SynthError::config(
            "lyapunov.x",
            format!("lyapunov.x must be \"constant\" or \"affine\", not {other:?}"),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn blend_is_a_c1_partition_of_unity() {
        let regs = [[60.0, 90.0], [70.0, 100.0]];
        for k in 0..=400 {
            let v = 60.0 + 0.1 * k as f64;
            let b = blend(&regs, v);
            let sum: f64 = b.iter().map(|x| x.0).sum();
            let dsum: f64 = b.iter().map(|x| x.1).sum();
            assert!((sum - 1.0).abs() < 1e-14 && dsum.abs() < 1e-14, "V = {v}");
            let h = 1e-6;
            let fd = (blend(&regs, v + h)[0].0 - blend(&regs, v - h)[0].0) / (2.0 * h);
            assert!((fd - b[0].1).abs() < 1e-6, "V = {v}: {fd} vs {}", b[0].1);
        }
        assert_eq!(blend(&regs, 65.0)[0].0, 1.0);
        assert_eq!(blend(&regs, 95.0)[1].0, 1.0);
        // Largest slope 1.5/(b1 - a2) at the overlap midpoint.
        assert!((blend(&regs, 80.0)[0].1 + 1.5 / 20.0).abs() < 1e-14);
    }
    #[test]
    fn every_basis_term_has_its_derivative() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/tracking.toml"))
                .unwrap();
        let mut cfg = Config::from_toml(&text).unwrap();
        cfg.lyapunov.y_basis = ["1", "V", "sigma", "V*sigma", "V^2", "sigma^2"]
            .map(String::from)
            .to_vec();
        let regions = [[60.0, 90.0], [70.0, 100.0]];
        let b = blended_basis(&cfg, &regions).unwrap();
        assert_eq!(b.names.len(), 12);
        for rho in [[62.0, 0.021], [80.0, 0.0275], [88.0, 0.034]] {
            for (k, f) in b.funcs.iter().enumerate() {
                let (_, d) = f(&rho);
                for j in 0..2 {
                    let h = [0.01, 1e-6][j];
                    let (mut up, mut dn) = (rho, rho);
                    up[j] += h;
                    dn[j] -= h;
                    let fd = (f(&up).0 - f(&dn).0) / (2.0 * h);
                    assert!(
                        (fd - d[j]).abs() <= 1e-6 * (1.0 + d[j].abs()),
                        "{} at {rho:?}, d/d rho_{j}: {} vs finite difference {fd}",
                        b.names[k],
                        d[j]
                    );
                }
            }
        }
        cfg.lyapunov.y_basis = vec!["sigma^3".into()];
        assert!(blended_basis(&cfg, &regions).is_err());
    }
}
