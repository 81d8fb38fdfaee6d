//! The exact zero-order-hold discretization of `x' = A x + B u` over a step `h` with `u` held:
//! `exp([[A, B], [0, 0]]·h) = [[Φ, Γ], [0, I]]`, `x⁺ = Φ x + Γ u` (nalgebra's Padé
//! scaling-and-squaring `exp`), exact and stable for every `h`, stiff systems included.
//!
//! The one definition of it: the controller runtime discretizes its controller with it
//! ([`super::runtime::Tables::discretize`]), and the synthesis (`hssv-synth`) samples its plants
//! and controllers with it (the sampled-loop check, the time-varying simulation), so the
//! synthesis's checks discretize as the FMU does.

use nalgebra::DMatrix;

/// Largest ‖[A B]·h‖₁ [`discretize`] accepts: beyond it the matrix exponential would need an
/// absurd number of squarings (and a step that long means a master error).
pub const MAX_SCALED_NORM: f64 = 1e9;

/// The exact ZOH discretization of (A, B) over h: (Φ, Γ). Errors when ‖[A B]·h‖₁ is infinite or
/// exceeds [`MAX_SCALED_NORM`]. A NaN entry passes the check (`f64::max` drops NaN) and gives NaN
/// results: callers check their matrices' finiteness where it matters (the runtime validates its
/// tables and inputs).
pub fn discretize(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    h: f64,
) -> Result<(DMatrix<f64>, DMatrix<f64>), String> {
    let (nk, ny) = (a.nrows(), b.ncols());
    let n = nk + ny;
    let mut m = DMatrix::zeros(n, n);
    m.view_mut((0, 0), (nk, nk)).copy_from(&(a * h));
    m.view_mut((0, nk), (nk, ny)).copy_from(&(b * h));
    let norm = (0..n)
        .map(|j| m.column(j).iter().map(|x| x.abs()).sum::<f64>())
        .fold(0.0, f64::max);
    if !(norm.is_finite() && norm <= MAX_SCALED_NORM) {
        return Err(format!(
            "the controller matrices times the step h = {h} s have norm {norm:e}; the zero-order-hold \
             discretization accepts at most {MAX_SCALED_NORM:e}"
        ));
    }
    let e = m.exp();
    Ok((
        e.view((0, 0), (nk, nk)).into_owned(),
        e.view((0, nk), (nk, ny)).into_owned(),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_scalar_system_has_its_closed_form_and_absurd_steps_are_refused() {
        // x' = a x + b u: Φ = e^{a h}, Γ = (e^{a h} - 1) b / a.
        let (a, b, h) = (-3.0f64, 2.0, 0.1);
        let (phi, gamma) = discretize(
            &DMatrix::from_element(1, 1, a),
            &DMatrix::from_element(1, 1, b),
            h,
        )
        .unwrap();
        let e = (a * h).exp();
        assert!((phi[(0, 0)] - e).abs() < 1e-15);
        assert!((gamma[(0, 0)] - (e - 1.0) * b / a).abs() < 1e-15);
        // No inputs: Γ has no columns.
        let (_, g0) =
            discretize(&DMatrix::from_element(1, 1, a), &DMatrix::zeros(1, 0), h).unwrap();
        assert_eq!(g0.shape(), (1, 0));
        for (a, h) in [(1e12, 1.0), (1.0, f64::INFINITY), (f64::INFINITY, 0.1)] {
            let e = discretize(&DMatrix::from_element(1, 1, a), &DMatrix::zeros(1, 1), h);
            assert!(e.is_err(), "a = {a}, h = {h}");
        }
    }
}
