//! Regression against the LPVTools tutorial (docs/synthesis.md Appendix A, docs/interfaces.md 7):
//! gamma after a 1.02 back-off within 1 % of 0.9250, gamma* within 1 % of 0.9058; the
//! reconstructed controller is stable with closed-loop norm <= gamma at 25 frozen rho.

use hssv_synth::analysis::{closed_loop, hinf_norm};
use hssv_synth::lpvsyn::{Options, synthesize};
use hssv_synth::wu96;

#[test]
fn wu96_matches_lpvtools_tutorial() {
    hssv_synth::lmi::single_thread_blas();
    let grid = wu96::grid(7);
    let mut opt = Options::new(wu96::basis(), wu96::basis(), &[5.0]);
    opt.backoff = Some(1.02);
    if let Ok(e) = std::env::var("HSSV_BACKOFF_EPS") {
        opt.backoff_eps = e.parse().unwrap();
    }
    opt.verbose = std::env::var_os("HSSV_SYNTH_VERBOSE").is_some();
    let syn = synthesize(&grid, &opt).unwrap();
    eprintln!(
        "gamma* = {:.5} ({} vars, {} cones, {} rows; stage 1 {:.2} s {} it {}), gamma = {:.5} (stage 2 {:.2} s {})",
        syn.gamma_star,
        syn.size.variables,
        syn.size.psd_cones,
        syn.size.rows,
        syn.stage1.solve_time,
        syn.stage1.iterations,
        syn.stage1.status,
        syn.gamma,
        syn.stage2().unwrap().solve_time,
        syn.stage2().unwrap().status,
    );
    assert_eq!(syn.size.variables, 217);
    assert_eq!(syn.size.psd_cones, 63);
    assert!(
        (syn.gamma_star / 0.9058 - 1.0).abs() < 0.01,
        "gamma* {}",
        syn.gamma_star
    );
    assert!(
        (syn.gamma / 0.9250 - 1.0).abs() < 0.01,
        "gamma {}",
        syn.gamma
    );
    // What the method guarantees on any machine (issue 13): the published comparisons above are
    // normative (docs/interfaces.md 7) and held on every OpenBLAS kernel tried (SkylakeX, Haswell,
    // Sandybridge, Prescott: gamma* 0.9053-0.9054, gamma 0.9234-0.9235); these hold by
    // construction: the returned stage passes its a-posteriori LMI check and certifies at most
    // 1.02 gamma*.
    assert!(
        syn.returned_stage().check_passed,
        "{:?}",
        syn.returned_stage()
    );
    // The back-off's bound g >= 1 / (1.02 gamma*) is one of the solver's constraints, met to its
    // feasibility tolerance: 1e-8 when it reports Solved, clarabel's `reduced_tol_feas` (1e-4)
    // when it stops AlmostSolved or at a NumericalError with its last iterate (seen: 1.0200040
    // gamma* on one machine, stage 2 NumericalError). The certificate is at the g it returned.
    let slack = 1e-4;
    assert!(
        syn.gamma_star <= syn.gamma * (1.0 + slack)
            && syn.gamma <= 1.02 * syn.gamma_star * (1.0 + slack),
        "gamma {} outside [gamma*, 1.02 gamma*] (gamma* {})",
        syn.gamma,
        syn.gamma_star
    );
    let pi = std::f64::consts::PI;
    let mut worst: f64 = 0.0;
    for k in 0..25 {
        let rho = -pi + 2.0 * pi * k as f64 / 24.0;
        let p = wu96::plant(rho);
        let kp = syn.controller(&[rho], &p).unwrap();
        for rd in [-5.0, 0.0, 5.0] {
            let cl = closed_loop(&p, &kp.at(&[rd]));
            let h = hinf_norm(&cl, 1e-6);
            assert!(h.abscissa < 0.0, "unstable at rho {rho}, rho_dot {rd}");
            if rd == 0.0 {
                worst = worst.max(h.value);
            }
        }
    }
    eprintln!(
        "frozen-rho max closed-loop norm {worst:.4} (gamma {:.4})",
        syn.gamma
    );
    assert!(worst <= syn.gamma);
}
