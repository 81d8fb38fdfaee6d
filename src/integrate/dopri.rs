//! The Dormand-Prince 5(4) embedded Runge-Kutta pair with its continuous extension.
//!
//! Dormand & Prince, "A family of embedded Runge-Kutta formulae", J. Comp. Appl. Math. 6 (1980)
//! 19-26 (the coefficients of the pair); the fourth-order continuous extension is Shampine's, as
//! Hairer, Nørsett & Wanner, *Solving Ordinary Differential Equations I*, 2nd ed. (1993), section
//! II.6, tabulate it. The fifth-order solution is propagated (local extrapolation); the difference
//! with the embedded fourth-order one estimates the local error of the fourth-order solution. The
//! last stage is the derivative at the new point (first same as last, FSAL): an accepted step
//! costs six evaluations of the right-hand side.

// The tableau (Dormand & Prince 1980, table 2).
const C2: f64 = 1.0 / 5.0;
const C3: f64 = 3.0 / 10.0;
const C4: f64 = 4.0 / 5.0;
const C5: f64 = 8.0 / 9.0;
const A21: f64 = 1.0 / 5.0;
const A31: f64 = 3.0 / 40.0;
const A32: f64 = 9.0 / 40.0;
const A41: f64 = 44.0 / 45.0;
const A42: f64 = -56.0 / 15.0;
const A43: f64 = 32.0 / 9.0;
const A51: f64 = 19372.0 / 6561.0;
const A52: f64 = -25360.0 / 2187.0;
const A53: f64 = 64448.0 / 6561.0;
const A54: f64 = -212.0 / 729.0;
const A61: f64 = 9017.0 / 3168.0;
const A62: f64 = -355.0 / 33.0;
const A63: f64 = 46732.0 / 5247.0;
const A64: f64 = 49.0 / 176.0;
const A65: f64 = -5103.0 / 18656.0;
// Fifth-order weights (also the seventh stage's row: FSAL).
const B1: f64 = 35.0 / 384.0;
const B3: f64 = 500.0 / 1113.0;
const B4: f64 = 125.0 / 192.0;
const B5: f64 = -2187.0 / 6784.0;
const B6: f64 = 11.0 / 84.0;
// Fifth- minus fourth-order weights.
const E1: f64 = 71.0 / 57600.0;
const E3: f64 = -71.0 / 16695.0;
const E4: f64 = 71.0 / 1920.0;
const E5: f64 = -17253.0 / 339200.0;
const E6: f64 = 22.0 / 525.0;
const E7: f64 = -1.0 / 40.0;
// Continuous extension (Hairer, Nørsett & Wanner 1993, II.6, the dense output of DOPRI5).
const D1: f64 = -12715105075.0 / 11282082432.0;
const D3: f64 = 87487479700.0 / 32700410799.0;
const D4: f64 = -10690763975.0 / 1880347072.0;
const D5: f64 = 701980252875.0 / 199316789632.0;
const D6: f64 = -1453857185.0 / 822651844.0;
const D7: f64 = 69997945.0 / 29380423.0;

/// One Dormand-Prince step: the new point, its derivative, the error estimate and the
/// coefficients of the continuous extension over the step.
#[derive(Debug, Clone, Copy)]
pub struct Dp5Step<const N: usize> {
    /// Start time of the step.
    pub t: f64,
    /// Step size.
    pub h: f64,
    /// The fifth-order solution at `t + h`.
    pub x: [f64; N],
    /// The derivative at `(t + h, x)` (the seventh stage; the next step's first stage).
    pub dx: [f64; N],
    /// Fifth- minus fourth-order solution: the local error estimate, per component.
    pub err: [f64; N],
    /// Continuous extension: `x(t + θh) = r0 + θ(r1 + (1-θ)(r2 + θ(r3 + (1-θ) r4)))`.
    r: [[f64; N]; 5],
}

/// One step of size `h` from `(t, x)` with `dx0 = f(t, x)` given (FSAL). `f(t, x)` returns the
/// time derivative; it is called six times, the last time at `(t + h, x_new)`.
pub fn dopri5_step<const N: usize>(
    f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
    t: f64,
    x: &[f64; N],
    dx0: &[f64; N],
    h: f64,
) -> Dp5Step<N> {
    let k1 = *dx0;
    let mut y = [0.0; N];
    for i in 0..N {
        y[i] = x[i] + h * A21 * k1[i];
    }
    let k2 = f(t + C2 * h, &y);
    for i in 0..N {
        y[i] = x[i] + h * (A31 * k1[i] + A32 * k2[i]);
    }
    let k3 = f(t + C3 * h, &y);
    for i in 0..N {
        y[i] = x[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i]);
    }
    let k4 = f(t + C4 * h, &y);
    for i in 0..N {
        y[i] = x[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i]);
    }
    let k5 = f(t + C5 * h, &y);
    for i in 0..N {
        y[i] = x[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i]);
    }
    let k6 = f(t + h, &y);
    let mut x1 = [0.0; N];
    for i in 0..N {
        x1[i] = x[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i]);
    }
    let k7 = f(t + h, &x1);
    let mut err = [0.0; N];
    let mut r = [[0.0; N]; 5];
    for i in 0..N {
        err[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i]);
        let dy = x1[i] - x[i];
        let bspl = h * k1[i] - dy;
        r[0][i] = x[i];
        r[1][i] = dy;
        r[2][i] = bspl;
        r[3][i] = dy - h * k7[i] - bspl;
        r[4][i] = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i]);
    }
    Dp5Step {
        t,
        h,
        x: x1,
        dx: k7,
        err,
        r,
    }
}

impl<const N: usize> Dp5Step<N> {
    /// The continuous extension at `t + θh` (`θ` in \[0, 1\]) and its time derivative. Fourth-order
    /// accurate; exact at both ends (`θ = 1` gives [`Dp5Step::x`] and [`Dp5Step::dx`]).
    pub fn dense(&self, theta: f64) -> ([f64; N], [f64; N]) {
        let mut x = [0.0; N];
        let mut dx = [0.0; N];
        for i in 0..N {
            (x[i], dx[i]) = self.dense_component(theta, i);
        }
        (x, dx)
    }

    /// Component `i` of [`Dp5Step::dense`] (the same values, bit for bit): for a caller that
    /// needs only some of the components. Panics when `i >= N`.
    #[inline(always)]
    pub fn dense_component(&self, theta: f64, i: usize) -> (f64, f64) {
        let (s, c) = (theta, 1.0 - theta);
        let r = &self.r;
        let sv = r[3][i] + c * r[4][i];
        let rv = r[2][i] + s * sv;
        let qv = r[1][i] + c * rv;
        let x = r[0][i] + s * qv;
        let dr = sv - s * r[4][i];
        let dq = -rv + c * dr;
        (x, (qv + s * dq) / self.h)
    }

    /// The root-mean-square of `err_i / (atol_i + rtol max(|x0_i|, |x_i|))` over the components:
    /// the step is accurate enough when this is at most 1.
    pub fn error_norm(&self, x0: &[f64; N], atol: &[f64; N], rtol: f64) -> f64 {
        let mut sum = 0.0;
        for i in 0..N {
            let sc = atol[i] + rtol * x0[i].abs().max(self.x[i].abs());
            let e = self.err[i] / sc;
            sum += e * e;
        }
        (sum / N as f64).sqrt()
    }
}

/// The step-size factor after a step of error norm `err` (order 5 of the error estimate's
/// leading term: the embedded solution is of order 4, so the exponent is 1/5), with the usual
/// safety factor 0.9 and limits \[0.2, 5\].
pub fn step_factor(err: f64) -> f64 {
    if err <= 0.0 || !err.is_finite() {
        return if err == 0.0 { 5.0 } else { 0.2 };
    }
    (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// x1' = x2, x2' = -x1 - 0.1 x1^3 + cos(t): smooth, non-linear, non-autonomous.
    fn f(t: f64, x: &[f64; 2]) -> [f64; 2] {
        [x[1], -x[0] - 0.1 * x[0].powi(3) + t.cos()]
    }

    fn run(n: usize) -> [f64; 2] {
        let h = 1.0 / n as f64;
        let mut x = [1.0, 0.0];
        let mut d = f(0.0, &x);
        for i in 0..n {
            let s = dopri5_step(&mut |t, x| f(t, x), i as f64 * h, &x, &d, h);
            x = s.x;
            d = s.dx;
        }
        x
    }

    #[test]
    fn the_pair_is_fifth_order_and_the_estimate_fourth() {
        let exact = run(4096);
        let e = |n| (run(n)[0] - exact[0]).abs();
        let ratio = e(16) / e(32);
        assert!((ratio - 32.0).abs() < 4.0, "global order 5: ratio {ratio}");
        // The local error estimate falls at least as h^5 (that of the fourth-order solution; a
        // wrong weight would leave a low-order term).
        let est = |h: f64| {
            let x = [0.3, 0.7];
            dopri5_step(&mut |t, x| f(t, x), 0.2, &x, &f(0.2, &x), h).err[0].abs()
        };
        let r = est(0.1) / est(0.05);
        assert!(r > 28.0, "estimate order >= 5: ratio {r}");
    }

    #[test]
    fn the_continuous_extension_is_fourth_order_and_exact_at_the_ends() {
        let x0 = [1.0, 0.0];
        let dense_err = |h: f64| {
            let s = dopri5_step(&mut |t, x| f(t, x), 0.0, &x0, &f(0.0, &x0), h);
            // Reference at θ = 0.37 by many small steps.
            let tq = 0.37 * h;
            let n = 200;
            let mut x = x0;
            let mut d = f(0.0, &x);
            for i in 0..n {
                let r = dopri5_step(
                    &mut |t, x| f(t, x),
                    i as f64 * tq / n as f64,
                    &x,
                    &d,
                    tq / n as f64,
                );
                x = r.x;
                d = r.dx;
            }
            let (xd, dxd) = s.dense(0.37);
            let fx = f(tq, &x);
            ((xd[0] - x[0]).abs(), (dxd[0] - fx[0]).abs())
        };
        let (a, da) = dense_err(0.2);
        let (b, db) = dense_err(0.1);
        assert!(a / b > 24.0, "local value error O(h^5): ratio {}", a / b);
        assert!(
            da / db > 12.0,
            "local derivative error O(h^4): ratio {}",
            da / db
        );
        let s = dopri5_step(&mut |t, x| f(t, x), 0.0, &x0, &f(0.0, &x0), 0.1);
        let (x1, d1) = s.dense(1.0);
        let (xs, ds) = s.dense(0.0);
        for i in 0..2 {
            assert!((x1[i] - s.x[i]).abs() <= 1e-15 * s.x[i].abs().max(1.0));
            assert!((d1[i] - s.dx[i]).abs() <= 1e-12 * s.dx[i].abs().max(1.0));
            assert_eq!(xs[i], x0[i]);
        }
        let d0 = f(0.0, &x0);
        assert!((ds[0] - d0[0]).abs() < 1e-12 && (ds[1] - d0[1]).abs() < 1e-12);
    }
}
