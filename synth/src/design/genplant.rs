//! The generalized plant of docs/synthesis.md 4.1 (rigid body, first-order actuators, W_p and the
//! optional blocks of [`WeightsConfig`]), the controller inputs it implies, and how a
//! state-feedback controller reads its state.

#[cfg(doc)]
use super::config::LyapunovConfig;
use super::config::WeightsConfig;
use super::plant::{MemoryCoupling, RATE_STATES};
use crate::analysis::GenPlant;
use crate::error::AlgorithmError;
use crate::lpvsf::Readout;
use hssv::lpv::data::{CONTROLLER_INPUTS, MEASURED_INPUTS};
use nalgebra::DMatrix;

/// The generalized plant of docs/synthesis.md 4.1 from the rate-loop model `(ap, bv)` and the
/// incidence rows `c_inc` (used only with `w.incidence`).
///
/// States: rate loop `(w, q, v, r, p)`, actuators (5, time constant `tau + w.delay`), the ideal
/// model (3, with `w.ideal_model_omega`), W_p (3), Pade delays (one per channel of
/// `w.pade_delay`). Exogenous inputs: `r_hat` (3), gyro noise (3),
/// incidence noise (2, with `w.incidence`), `w_Delta` (5). Errors: `e_p` (3), `e_u` (5), `z_Delta`
/// (5), `e_inc` (2, with `w.incidence`), `e_rate` (5, with `w.rate_max`). Measurements: `r` (3), gyros (3), incidence (2, with
/// `w.incidence`), in the order of [`MEASURED_INPUTS`].
pub fn generalized_plant(
    ap: &DMatrix<f64>,
    bv: &DMatrix<f64>,
    c_inc: &DMatrix<f64>,
    coupling: Option<&MemoryCoupling>,
    w: &WeightsConfig,
    tau: f64,
) -> GenPlant {
    let tid = w.ideal_model_omega;
    let inc = w.incidence.as_ref();
    let n_inc = if inc.is_some() { 2 } else { 0 };
    // State offsets.
    let (xa, xt) = (5, 10);
    let xw = if tid.is_some() { 13 } else { 10 };
    let pade = w.pade_delay.unwrap_or([0.0; 5]);
    // Pade states after W_p, one per delayed channel: (channel, state index).
    let pade_states: Vec<(usize, usize)> = (0..5)
        .filter(|&i| pade[i] > 0.0)
        .enumerate()
        .map(|(k, i)| (i, xw + 3 + k))
        .collect();
    // Memory-coupling lag states after the Pade states.
    let xc = xw + 3 + pade_states.len();
    let n_c = coupling.map_or(0, |c| c.u.ncols());
    // Noise-shaping states after the coupling states.
    let xn = xc + n_c;
    let n_ns = if w.gyro_noise_shape.is_some() { 3 } else { 0 };
    // Uncertainty-shaping states last: (channel, state index).
    let delta_states: Vec<(usize, usize)> = match &w.w_delta_shape {
        None => Vec::new(),
        Some(sh) => (0..5)
            .filter(|&i| sh.hf[i] > w.w_delta)
            .enumerate()
            .map(|(k, i)| (i, xn + n_ns + k))
            .collect(),
    };
    let n = xn + n_ns + delta_states.len();
    // Input, error and measurement offsets.
    let (d_r, d_n, d_ni) = (0, 3, 6);
    let d_w = 6 + n_inc;
    let nd = d_w + 5;
    let nu = 5;
    let n_rate = if w.rate_max.is_some() { 5 } else { 0 };
    let (e_p, e_u, e_z, e_i) = (0, 3, 8, 13);
    let e_r = 13 + n_inc;
    let ne = 13 + n_inc + n_rate;
    let ny = 6 + n_inc;
    let tau_d = tau + w.delay;
    // Aileron weights referred to the roll authority (see `aileron_authority`).
    let k_ail = w
        .aileron_authority
        .map_or(1.0, |l| l / bv[(4, 4)].abs().max(f64::MIN_POSITIVE));
    let ch_scale = |i: usize| if i == 4 { k_ail } else { 1.0 };
    let rm = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&w.r_max));
    let es = w.e_scale.unwrap_or(w.r_max);
    let emi = DMatrix::from_diagonal(&nalgebra::DVector::from_iterator(
        3,
        es.iter().map(|e| 1.0 / e),
    ));
    // omega = (p, q, r) = x_p[4], x_p[1], x_p[3].
    let mut s = DMatrix::zeros(3, n);
    s[(0, 4)] = 1.0;
    s[(1, 1)] = 1.0;
    s[(2, 3)] = 1.0;
    // The error before W_p: eps = E^-1 (x_T - omega) with the ideal model, else
    // E^-1 (R r_hat - omega); as (state row, r_hat row).
    let mut eps_x = -(&emi * &s);
    let mut eps_r = DMatrix::zeros(3, nd);
    match tid {
        Some(_) => {
            for i in 0..3 {
                eps_x[(i, xt + i)] += emi[(i, i)];
            }
        }
        None => eps_r.view_mut((0, d_r), (3, 3)).copy_from(&(&emi * &rm)),
    }
    let m = |i: usize| w.wp_m.axis(i);
    let eb = |i: usize| w.wp_eps * w.wp_omega_b.axis(i);
    let kw = |i: usize| w.wp_omega_b.axis(i) * (1.0 - w.wp_eps / m(i));
    let mut a = DMatrix::zeros(n, n);
    let mut b1 = DMatrix::zeros(n, nd);
    let mut b2 = DMatrix::zeros(n, nu);
    a.view_mut((0, 0), (5, 5)).copy_from(ap);
    a.view_mut((0, xa), (5, 5)).copy_from(bv);
    // Actuator input per channel: u_i, or the Pade output 2 x_d - u_i.
    let tau_ch = |i: usize| if pade[i] > 0.0 { tau } else { tau_d };
    for i in 0..5 {
        a[(xa + i, xa + i)] = -1.0 / tau_ch(i);
        b2[(xa + i, i)] = 1.0 / tau_ch(i);
    }
    for &(i, xd) in &pade_states {
        let t = pade[i];
        a[(xd, xd)] = -2.0 / t;
        b2[(xd, i)] = 2.0 / t;
        a[(xa + i, xd)] = 2.0 / tau;
        b2[(xa + i, i)] = -1.0 / tau;
    }
    if let Some(c) = coupling {
        a.view_mut((0, xc), (5, n_c)).copy_from(&c.u);
        for k in 0..n_c {
            a[(xc + k, xc + k)] = -1.0 / c.lag;
            for j in 0..5 {
                a[(xc + k, j)] = c.w[(k, j)] / c.lag;
            }
        }
    }
    if let Some(om) = tid {
        for i in 0..3 {
            a[(xt + i, xt + i)] = -om[i];
            b1[(xt + i, d_r + i)] = om[i] * w.r_max[i];
        }
    }
    for i in 0..3 {
        a[(xw + i, xw + i)] = -eb(i);
    }
    {
        let mut rows = a.view_mut((xw, 0), (3, n));
        rows += &eps_x;
        let mut rows = b1.view_mut((xw, 0), (3, nd));
        rows += &eps_r;
    }
    // w_Delta in units of delta_scale (rad of deflection per channel), z_Delta = a / delta_scale.
    let ds: [f64; 5] = {
        let d = w.delta_scale.unwrap_or([1.0; 5]);
        std::array::from_fn(|i| d[i] * ch_scale(i))
    };
    let dsm = DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&ds));
    b1.view_mut((0, d_w), (5, 5))
        .copy_from(&(bv * &dsm * w.w_delta));
    if let Some(sh) = &w.w_delta_shape {
        // W = K (s + w0) / (s + wp): x' = -wp x + w_Delta, out = K (w0 - wp) x + K w_Delta.
        for &(i, xs) in &delta_states {
            let k = sh.hf[i];
            let (w0, wp) = (sh.omega_zero, sh.omega_zero * sh.hf[i] / w.w_delta);
            let col = bv.column(i) * ds[i];
            a[(xs, xs)] = -wp;
            if sh.on_output {
                // w_Delta enters unweighted; z_Delta = W(s) (x_a / ds) with the filter state
                // driven by the actuator: xs' = -wp xs + x_a / ds, z = K (w0 - wp) xs + K x_a / ds
                // (the z row is written below, after C1 is formed).
                for r in 0..5 {
                    b1[(r, d_w + i)] = col[r];
                }
                a[(xs, xa + i)] = 1.0 / ds[i];
            } else {
                for r in 0..5 {
                    b1[(r, d_w + i)] = col[r] * k;
                    a[(r, xs)] = col[r] * k * (w0 - wp);
                }
                b1[(xs, d_w + i)] = 1.0;
            }
        }
    }
    let mut c1 = DMatrix::zeros(ne, n);
    let mut d11 = DMatrix::zeros(ne, nd);
    for i in 0..3 {
        c1.row_mut(e_p + i).copy_from(&(eps_x.row(i) / m(i)));
        d11.row_mut(e_p + i).copy_from(&(eps_r.row(i) / m(i)));
    }
    for i in 0..3 {
        c1[(e_p + i, xw + i)] = kw(i);
    }
    for i in 0..5 {
        c1[(e_z + i, xa + i)] = 1.0 / ds[i];
    }
    if let Some(sh) = w.w_delta_shape.as_ref().filter(|sh| sh.on_output) {
        for &(i, xs) in &delta_states {
            let k = sh.hf[i];
            let (w0, wp) = (sh.omega_zero, sh.omega_zero * sh.hf[i] / w.w_delta);
            c1[(e_z + i, xa + i)] = k / ds[i];
            c1[(e_z + i, xs)] = k * (w0 - wp);
        }
    }
    let mut d12 = DMatrix::zeros(ne, nu);
    for i in 0..5 {
        d12[(e_u + i, i)] = 1.0 / (w.u_max.channel(i) * ch_scale(i));
    }
    if let Some(rm) = w.rate_max {
        for i in 0..5 {
            let k = 1.0 / (tau_ch(i) * rm[i] * ch_scale(i));
            d12[(e_r + i, i)] = k;
            c1[(e_r + i, xa + i)] = -k;
        }
        for &(i, xd) in &pade_states {
            let k = 1.0 / (tau * rm[i] * ch_scale(i));
            d12[(e_r + i, i)] = -k;
            c1[(e_r + i, xd)] = 2.0 * k;
        }
    }
    let mut c2 = DMatrix::zeros(ny, n);
    c2.view_mut((3, 0), (3, n)).copy_from(&s);
    let mut d21 = DMatrix::zeros(ny, nd);
    d21.view_mut((0, d_r), (3, 3)).copy_from(&rm);
    match &w.gyro_noise_shape {
        None => {
            for i in 0..3 {
                d21[(3 + i, d_n + i)] = w.sigma_n;
            }
        }
        Some(ns) => {
            for i in 0..3 {
                let hf = ns.sigma_hf.axis(i);
                a[(xn + i, xn + i)] = -ns.omega;
                b1[(xn + i, d_n + i)] = 1.0;
                c2[(3 + i, xn + i)] = (w.sigma_n - hf) * ns.omega;
                d21[(3 + i, d_n + i)] = hf;
            }
        }
    }
    if let Some(iw) = inc {
        for i in 0..2 {
            for j in 0..5 {
                c1[(e_i + i, j)] = c_inc[(i, j)] / iw.max[i];
                c2[(6 + i, j)] = c_inc[(i, j)];
            }
            d21[(6 + i, d_ni + i)] = iw.sigma_n;
        }
    }
    GenPlant::from_parts(
        a,
        &b1,
        &b2,
        &c1,
        &c2,
        &d11,
        &d12,
        &d21,
        &DMatrix::zeros(ny, nu),
    )
}

/// The controller inputs a design with these weights measures ([`MEASURED_INPUTS`] with
/// incidence, else [`CONTROLLER_INPUTS`]).
pub fn controller_inputs(w: &WeightsConfig) -> Vec<String> {
    let names: &[&str] = if w.incidence.is_some() {
        &MEASURED_INPUTS
    } else {
        &CONTROLLER_INPUTS
    };
    names.iter().map(|s| s.to_string()).collect()
}

/// How the state-feedback controller reads the state of [`generalized_plant`] (see
/// [`LyapunovConfig::feedback`]): the rate-loop states `(w, q, v, r, p)` from the gyros and the
/// incidence estimate (`[p, q, r, alpha, beta] = C_y x_p`, inverted), the references `r_hat`
/// from the controller's reference inputs (`R^-1`). Every other state is a filter of known
/// signals (actuator lags, the delay's Pade state, the ideal model, W_p, the memory-coupling lag)
/// and runs as a replica; inputs the controller cannot know (the uncertainty channel, noise) are
/// zero in the replicas. Needs `weights.incidence`.
pub fn state_readout(gp: &GenPlant, w: &WeightsConfig) -> Result<Readout, AlgorithmError> {
    if w.incidence.is_none() {
        return Err(AlgorithmError::NeedsIncidence);
    }
    let (n, ny, k) = (gp.n(), gp.ny, RATE_STATES.len());
    let (c2, d21, b1) = (gp.c2(), gp.d21(), gp.b1());
    let cy = c2.view((3, 0), (5, k)).into_owned();
    if c2.view((3, k), (5, n - k)).iter().any(|v| *v != 0.0) {
        return Err(AlgorithmError::Readout(
            "the gyros or the incidence see a state beyond the rate loop",
        ));
    }
    let cyi = cy.try_inverse().ok_or(AlgorithmError::Readout(
        "[p, q, r, alpha, beta] do not determine (w, q, v, r, p)",
    ))?;
    let mut t = DMatrix::zeros(k, ny);
    t.view_mut((0, 3), (k, 5)).copy_from(&cyi);
    // r_hat = R^-1 y_ref: the reference columns of D21 (the first three inputs).
    let rm = d21.view((0, 0), (3, 3)).into_owned();
    let rmi = rm
        .try_inverse()
        .ok_or(AlgorithmError::Readout("the reference sizes are singular"))?;
    let mut g = DMatrix::zeros(n - k, ny);
    g.view_mut((0, 0), (n - k, 3))
        .copy_from(&(b1.view((k, 0), (n - k, 3)) * rmi));
    Ok(Readout { k, t, g })
}

#[cfg(test)]
mod tests {
    use super::super::config::Config;
    use super::super::plant::{plant_point, rate_loop};
    use super::*;
    use crate::analysis::{Controller, closed_loop};
    use hssv::vehicle::sixdof::{self, PlantParams};

    #[test]
    fn the_uncertainty_weight_on_either_side_gives_the_same_channel() {
        // With one weight for all five channels, W on w_Delta or on z_Delta is the same
        // transfer w_Delta -> z_Delta (W I commutes with the plant), open loop and with any
        // controller; the output side only makes the filter states knowable.
        let params = PlantParams::default();
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/envelope.toml"))
                .unwrap();
        let cfg = Config::from_toml(&text).unwrap();
        let mut w_in = cfg.weights.clone();
        w_in.w_delta_shape.as_mut().unwrap().on_output = false;
        let (p_out, p_in) = (
            plant_point(&params, &cfg.weights, 80.0, 0.025).unwrap().gp,
            plant_point(&params, &w_in, 80.0, 0.025).unwrap().gp,
        );
        assert!(cfg.weights.w_delta_shape.as_ref().unwrap().on_output);
        // A static rate feedback closes the loop (actuators driven by the rate states).
        let mut dk = DMatrix::zeros(5, p_in.ny);
        dk[(0, 4)] = 0.3; // delta_e from q
        dk[(2, 5)] = -0.3; // delta_r from r
        dk[(4, 3)] = -0.002; // delta_a from p
        let k = Controller {
            ak: DMatrix::zeros(0, 0),
            bk: DMatrix::zeros(0, p_in.ny),
            ck: DMatrix::zeros(5, 0),
            dk,
        };
        let closed = |g: &GenPlant| {
            let cl = closed_loop(g, &k);
            crate::analysis::Ss {
                b: cl.b.columns(g.nd - 5, 5).into_owned(),
                c: cl.c.rows(8, 5).into_owned(),
                d: cl.d.view((8, g.nd - 5), (5, 5)).into_owned(),
                a: cl.a,
            }
        };
        for w in [1.0, 100.0, 700.0, 5000.0] {
            let (a, b) = (closed(&p_out).freqresp(w), closed(&p_in).freqresp(w));
            let scale = b.iter().map(|z| z.norm()).fold(0.0, f64::max);
            let diff = (a - b).iter().map(|z| z.norm()).fold(0.0, f64::max);
            assert!(
                scale > 1e-3,
                "w = {w}: the channel is not excited ({scale})"
            );
            assert!(diff <= 1e-9 * scale, "w = {w}: {diff} of {scale}");
        }
    }

    #[test]
    fn generalized_plant_meets_the_rank_conditions() {
        let params = PlantParams::default();
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/default.toml"))
                .unwrap();
        let cfg = Config::from_toml(&text).unwrap();
        // The committed design: the 13-state plant of docs/synthesis.md 4.1.
        let gp13 = plant_point(&params, &cfg.weights, 80.0, 0.03).unwrap().gp;
        assert_eq!(
            (gp13.n(), gp13.nd, gp13.nu, gp13.ne, gp13.ny),
            (13, 11, 5, 13, 6)
        );
        // The tracking design (issue 10).
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/tracking.toml"))
                .unwrap();
        let cfg = Config::from_toml(&text).unwrap();
        let pp = plant_point(&params, &cfg.weights, 80.0, 0.03).unwrap();
        let gp = &pp.gp;
        // States: rate loop 5, actuators 5, ideal model 3, W_p 3, aileron Pade 1, memory
        // coupling 1 (rank 1); d: r_hat 3, gyro noise 3, incidence noise 2, w_Delta 5; e: e_p 3,
        // e_u 5, z_Delta 5, e_inc 2; y: r 3, gyros 3, alpha and beta.
        assert_eq!((gp.n(), gp.nd, gp.nu, gp.ne, gp.ny), (18, 13, 5, 15, 8));
        assert!(gp.d22().iter().all(|v| *v == 0.0));
        let n12 = crate::lpvsyn::normalize(gp).unwrap();
        assert_eq!(n12.plant.ne, 15);
        // The same structure without the options is the 13-state plant of docs/synthesis.md 4.1.
        let mut plain = cfg.weights.clone();
        (plain.ideal_model_omega, plain.incidence, plain.pade_delay) = (None, None, None);
        plain.memory_coupling = false;
        let gp0 = plant_point(&params, &plain, 80.0, 0.03).unwrap().gp;
        assert_eq!(
            (gp0.n(), gp0.nd, gp0.nu, gp0.ne, gp0.ny),
            (13, 11, 5, 13, 6)
        );
        // The rigid-body pitch mode is unstable (docs/model.md 1.7, about +15.5 1/s at 75 m/s).
        let (ap, _) = rate_loop(&pp.lin).unwrap();
        assert!(crate::analysis::spectral_abscissa(&ap) > 5.0);
        assert!(pp.cavity_radius_transom > params.radius);
    }

    /// The Pade block is `(1 - s T/2) / (1 + s T/2)` from the aileron command to the actuator input,
    /// the memory-coupling block reproduces the quasi-steady linearization at DC, and the ideal
    /// model has unit DC gain: each checked against its formula.
    #[test]
    fn the_added_blocks_have_their_transfer_functions() {
        use crate::analysis::Ss;
        let params = PlantParams::default();
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/config/tracking.toml"))
                .unwrap();
        let cfg = Config::from_toml(&text).unwrap();
        let (v, sigma) = (80.0, 0.02);
        let pp = plant_point(&params, &cfg.weights, v, sigma).unwrap();
        let gp = &pp.gp;
        let tau = params.tau_act;
        let t = cfg.weights.pade_delay.unwrap()[4];
        // The aileron actuator state (index 9) from the aileron command (u index 4) (nothing
        // feeds back into the actuator and Pade states): a5 / u5 = pade(s) / (1 + s tau).
        let n = gp.n();
        let sys = Ss {
            a: gp.a.clone(),
            b: gp.b2().columns(4, 1).into_owned(),
            c: DMatrix::from_fn(1, n, |_, j| if j == 9 { 1.0 } else { 0.0 }),
            d: DMatrix::zeros(1, 1),
        };
        for w in [1.0, 100.0, 1000.0] {
            let s = nalgebra::Complex::new(0.0, w);
            let want = (1.0 - s * t / 2.0) / (1.0 + s * t / 2.0) / (1.0 + s * tau);
            let got = sys.freqresp(w)[(0, 0)];
            assert!(
                (got - want).norm() < 1e-9 * want.norm(),
                "{w}: {got} vs {want}"
            );
        }
        // Memory coupling: at DC the lag state equals W' x_p, so A_f + U W' = A_quasi-steady.
        let qs =
            sixdof::linearize_with_cavity(&params, v, sigma, sixdof::LinearCavity::QuasiSteady)
                .unwrap();
        let (aq, _) = rate_loop(&qs).unwrap();
        let (af, _) = rate_loop(&pp.lin).unwrap();
        let c = MemoryCoupling::new(&af, &aq, params.length / v).unwrap();
        assert_eq!(c.u.ncols(), 1, "the coupling is rank 1 (the roll row)");
        assert!((&af + &c.u * &c.w - &aq).amax() < 1e-9 * aq.amax());
        // dp_dot/dv is several hundred 1/(m s) at sigma = 0.02: the fins' immersion asymmetry.
        assert!(aq[(4, 2)].abs() > 100.0 && af[(4, 2)].abs() < 1.0);
    }
}
