//! The regression example: Wu et al. 1996 as packaged in the LPVTools grid-synthesis tutorial
//! (docs/synthesis.md Appendix A). 8 states, rho in [-pi, pi], |rho_dot| <= 5, basis {1, cos, sin}.
//! Published (LPVTools, BackOffFactor 1.02): gamma = 0.9250; the spec's trial: gamma* = 0.9058.

use crate::analysis::GenPlant;
use crate::lpvsyn::{Basis, GridPlant};
use nalgebra::DMatrix;
use std::sync::Arc;

/// The generalized plant at `rho`: states (x1..x4, W_r states 2, W_n states 2); d = (d_f, d_r1,
/// d_r2, d_n1, d_n2); u = (u1, u2); e = (u/280, v - W_r d_r); y = v - W_r d_r + W_n d_n.
pub fn plant(rho: f64) -> GenPlant {
    let (c, s) = (rho.cos(), rho.sin());
    let mut a = DMatrix::zeros(8, 8);
    let ag = [
        [0.75, 2.0, c, s],
        [0.0, 0.5, -s, c],
        [0.0, 0.0, -10.0, 0.0],
        [0.0, 0.0, 0.0, -10.0],
    ];
    for i in 0..4 {
        for j in 0..4 {
            a[(i, j)] = ag[i][j];
        }
    }
    let (ar, br, cr) = (-0.2, 20f64.sqrt(), 20f64.sqrt());
    let (an, bn, cn, dn) = (-1000.0, 9900f64.sqrt(), -(9900f64.sqrt()), 10.0);
    a[(4, 4)] = ar;
    a[(5, 5)] = ar;
    a[(6, 6)] = an;
    a[(7, 7)] = an;
    let mut b1 = DMatrix::zeros(8, 5);
    b1[(1, 0)] = 3.0;
    b1[(4, 1)] = br;
    b1[(5, 2)] = br;
    b1[(6, 3)] = bn;
    b1[(7, 4)] = bn;
    let mut b2 = DMatrix::zeros(8, 2);
    b2[(2, 0)] = 10.0;
    b2[(3, 1)] = 10.0;
    // e = (u1/280, u2/280, x1 - cr xr1, x2 - cr xr2)
    let mut c1 = DMatrix::zeros(4, 8);
    c1[(2, 0)] = 1.0;
    c1[(2, 4)] = -cr;
    c1[(3, 1)] = 1.0;
    c1[(3, 5)] = -cr;
    let mut d12 = DMatrix::zeros(4, 2);
    d12[(0, 0)] = 1.0 / 280.0;
    d12[(1, 1)] = 1.0 / 280.0;
    // y = x - cr xr + cn xn + dn dn
    let mut c2 = DMatrix::zeros(2, 8);
    c2[(0, 0)] = 1.0;
    c2[(0, 4)] = -cr;
    c2[(0, 6)] = cn;
    c2[(1, 1)] = 1.0;
    c2[(1, 5)] = -cr;
    c2[(1, 7)] = cn;
    let mut d21 = DMatrix::zeros(2, 5);
    d21[(0, 3)] = dn;
    d21[(1, 4)] = dn;
    GenPlant::from_parts(
        a,
        &b1,
        &b2,
        &c1,
        &c2,
        &DMatrix::zeros(4, 5),
        &d12,
        &d21,
        &DMatrix::zeros(2, 2),
    )
}

/// The 7-point grid on [-pi, pi].
pub fn grid(npoints: usize) -> GridPlant {
    let pi = std::f64::consts::PI;
    let points: Vec<Vec<f64>> = (0..npoints)
        .map(|k| vec![-pi + 2.0 * pi * k as f64 / (npoints - 1) as f64])
        .collect();
    GridPlant {
        plants: points.iter().map(|r| plant(r[0])).collect(),
        points,
    }
}

/// The basis {1, cos rho, sin rho}.
pub fn basis() -> Basis {
    Basis {
        names: vec!["1".into(), "cos(rho)".into(), "sin(rho)".into()],
        funcs: vec![
            Arc::new(|_r: &[f64]| (1.0, vec![0.0])),
            Arc::new(|r: &[f64]| (r[0].cos(), vec![-r[0].sin()])),
            Arc::new(|r: &[f64]| (r[0].sin(), vec![r[0].cos()])),
        ],
    }
}

/// `plant` with `k` extra "dummy" states appended (docs/synthesis.md 7.5), only there to grow the
/// state dimension `n` of a benchmark while the problem stays essentially the same: state `j`
/// (`0..k`) has the stable pole `-(1 + 0.3 j)` (-1, -1.3, -1.6, ...), is driven with gain 1 by the
/// exogenous input `d_(j mod nd)`, and is seen with the weak gain 0.1 in one error channel that
/// does not carry `u` (a zero row of D12; for [`plant`] these are e2 = the two tracking errors,
/// taken in turn) and in the measurement `y_(j mod ny)`. It does not enter the original states, and
/// D11, D12, D21, D22 are unchanged (so D12 and D21 keep their ranks and D22 stays 0); gamma* of the
/// Wu example stays about 0.905.
///
/// Panics when every error channel carries `u` (no zero row of D12).
pub fn with_dummy_states(plant: &GenPlant, k: usize) -> GenPlant {
    let (n0, nd, nu, ne, ny) = (plant.n(), plant.nd, plant.nu, plant.ne, plant.ny);
    let d12 = plant.d12();
    let free: Vec<usize> = (0..ne)
        .filter(|&i| d12.row(i).iter().all(|v| *v == 0.0))
        .collect();
    assert!(
        !free.is_empty(),
        "with_dummy_states: every error channel carries u (D12 has no zero row)"
    );
    let n = n0 + k;
    let mut a = DMatrix::zeros(n, n);
    a.view_mut((0, 0), (n0, n0)).copy_from(&plant.a);
    let mut b1 = DMatrix::zeros(n, nd);
    b1.view_mut((0, 0), (n0, nd)).copy_from(&plant.b1());
    let mut b2 = DMatrix::zeros(n, nu);
    b2.view_mut((0, 0), (n0, nu)).copy_from(&plant.b2());
    let mut c1 = DMatrix::zeros(ne, n);
    c1.view_mut((0, 0), (ne, n0)).copy_from(&plant.c1());
    let mut c2 = DMatrix::zeros(ny, n);
    c2.view_mut((0, 0), (ny, n0)).copy_from(&plant.c2());
    for j in 0..k {
        let s = n0 + j;
        a[(s, s)] = -(1.0 + 0.3 * j as f64);
        b1[(s, j % nd)] = 1.0;
        c1[(free[j % free.len()], s)] = 0.1;
        c2[(j % ny, s)] = 0.1;
    }
    GenPlant::from_parts(
        a,
        &b1,
        &b2,
        &c1,
        &c2,
        &plant.d11(),
        &d12,
        &plant.d21(),
        &plant.d22(),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dummy_states_only_grow_n() {
        let p = plant(0.4);
        let q = with_dummy_states(&p, 3);
        assert_eq!((q.n(), q.nd, q.nu, q.ne, q.ny), (11, 5, 2, 4, 2));
        assert_eq!(q.a.view((0, 0), (8, 8)), p.a);
        assert_eq!(q.d, p.d);
        assert!(q.a.view((0, 8), (8, 3)).iter().all(|v| *v == 0.0));
        assert!(q.b2().rows(8, 3).iter().all(|v| *v == 0.0));
        let poles: Vec<f64> = (8..11).map(|i| q.a[(i, i)]).collect();
        assert_eq!(poles, vec![-1.0, -1.3, -1.6]);
        // Seen in the tracking errors (e rows 2, 3) only, weakly.
        assert!(q.c1().view((0, 8), (2, 3)).iter().all(|v| *v == 0.0));
        assert_eq!(q.c1()[(2, 8)], 0.1);
        assert_eq!(q.c1()[(3, 9)], 0.1);
        assert!(crate::lpvsyn::normalize(&q).is_ok());
        assert_eq!(with_dummy_states(&p, 0), p);
    }
}
