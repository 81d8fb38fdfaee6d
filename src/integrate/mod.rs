//! Fixed-step integration, kept apart from the physics (a model is `f(t, x)`; how it is integrated
//! is chosen here).
//!
//! - [`rk4_step`]: one classical Runge-Kutta step of fixed size on a fixed-size state.
//! - [`substeps`]: splits a communication interval into internal steps of a given size, the last one
//!   clipped so that the integration lands exactly on the communication point.
//! - [`dopri5_step`]: one step of the Dormand-Prince 5(4) embedded pair, with its error estimate
//!   and continuous extension ([`Dp5Step`]), for error-controlled stepping.
//! - [`History`]: the past of a set of signals, sampled at the internal steps and interpolated with
//!   cubic Hermite polynomials, for the cavity memory (delay) models.

mod dopri;
mod history;

pub use dopri::{Dp5Step, dopri5_step, step_factor};
pub use history::{History, Segment};

/// One classical fourth-order Runge-Kutta step of size `h` from `(t, x)`.
///
/// `f(t, x)` returns the time derivative. The function is pure: it does not mutate `x`.
pub fn rk4_step<const N: usize>(
    f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
    t: f64,
    x: &[f64; N],
    h: f64,
) -> [f64; N] {
    let axpy = |a: &[f64; N], k: &[f64; N], s: f64| -> [f64; N] {
        let mut out = *a;
        for (o, ki) in out.iter_mut().zip(k) {
            *o += s * ki;
        }
        out
    };
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &axpy(x, &k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &axpy(x, &k2, 0.5 * h));
    let k4 = f(t + h, &axpy(x, &k3, h));
    let mut out = *x;
    for i in 0..N {
        out[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    out
}

/// The internal steps `(t_i, h_i)` that cover `[t0, t1]` with steps of `dt`, the last one clipped to
/// land exactly on `t1`.
///
/// A remainder shorter than `1e-9 dt` (round-off of `t1 - t0`) is merged into the previous step
/// instead of producing a degenerate step. Returns no step when `t1 <= t0`.
pub fn substeps(t0: f64, t1: f64, dt: f64) -> impl Iterator<Item = (f64, f64)> {
    debug_assert!(dt > 0.0);
    let span = t1 - t0;
    let mut n_full = if span > 0.0 {
        (span / dt).floor() as u64
    } else {
        0
    };
    let rem = span - n_full as f64 * dt;
    if rem < 1e-9 * dt && n_full > 0 {
        // The remainder is round-off: the last full step absorbs it.
        n_full -= 1;
    }
    let total = if span > 0.0 { n_full + 1 } else { 0 };
    (0..total).map(move |i| {
        let t = t0 + i as f64 * dt;
        let h = if i + 1 == total { t1 - t } else { dt };
        (t, h)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn substeps_land_exactly_on_the_end_point() {
        for &(t0, t1, dt) in &[
            (0.0, 1e-3, 1e-5),
            (0.1, 0.1013, 1e-4),
            (0.0, 3e-5, 1e-4),
            (2.0, 2.5, 0.1),
        ] {
            let steps: Vec<_> = substeps(t0, t1, dt).collect();
            let (tl, hl) = *steps.last().unwrap();
            assert_eq!(tl + hl, t1, "last step must end exactly on t1");
            assert!(
                steps
                    .iter()
                    .all(|&(_, h)| h > 0.0 && h <= dt * (1.0 + 1e-9) + 1e-300 || steps.len() == 1)
            );
            let covered: f64 = steps.iter().map(|s| s.1).sum();
            assert!((covered - (t1 - t0)).abs() < 1e-12);
        }
        assert_eq!(substeps(1.0, 1.0, 0.1).count(), 0);
    }

    #[test]
    fn rk4_is_fourth_order_on_the_exponential() {
        // x' = -x, x(0) = 1: the global error at t = 1 must fall by 2^4 when h halves.
        let err = |n: usize| {
            let h = 1.0 / n as f64;
            let mut x = [1.0];
            let mut f = |_t: f64, x: &[f64; 1]| [-x[0]];
            for i in 0..n {
                x = rk4_step(&mut f, i as f64 * h, &x, h);
            }
            (x[0] - (-1.0f64).exp()).abs()
        };
        let ratio = err(20) / err(40);
        assert!((ratio - 16.0).abs() < 0.5, "observed ratio {ratio}");
    }
}
