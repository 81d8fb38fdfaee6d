//! Rechecks the committed synthesis report from the report alone (issue 4: "anyone can recheck the
//! claimed norms from the report alone"): for every analysis point whose closed loop is recorded,
//! the closed loop is stable, the claimed H-infinity norm is attained (sigma_max at the claimed peak
//! frequency) and not exceeded on a dense frequency sweep, and it does not exceed the common gamma.
//! The sweep evaluates sigma_max(C (jwI - A)^-1 B + D) directly, independently of the Hamiltonian
//! iteration that produced the claim.

use hssv_synth::analysis::Ss;
use nalgebra::DMatrix;
use serde_json::Value;
use std::path::Path;

fn matrix(v: &Value) -> DMatrix<f64> {
    let rows: Vec<Vec<f64>> = serde_json::from_value(v.clone()).expect("a row-major matrix");
    hssv::lpv::data::to_dmatrix(&rows)
}

#[test]
fn claimed_closed_loop_norms_hold_on_an_independent_frequency_sweep() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/synthesis_report.json");
    let text = std::fs::read_to_string(&path).expect("data/synthesis_report.json is committed");
    let report: Value = serde_json::from_str(&text).unwrap();
    let gamma = report["gamma"].as_f64().unwrap();
    let mut checked = 0;
    for point in report["analysis"].as_array().unwrap() {
        let cl = &point["closed_loop"];
        if !cl.is_array() {
            continue;
        }
        let sys = Ss {
            a: matrix(&cl[0]),
            b: matrix(&cl[1]),
            c: matrix(&cl[2]),
            d: matrix(&cl[3]),
        };
        let rho = &point["rho"];
        let hinf = point["hinf"].as_f64().unwrap();
        let peak = point["peak_freq"].as_f64().unwrap();
        let abscissa = hssv_synth::analysis::spectral_abscissa(&sys.a);
        assert!(
            abscissa < 0.0,
            "{rho}: closed loop unstable (max Re = {abscissa})"
        );
        assert!(
            hinf <= gamma * (1.0 + 1e-6),
            "{rho}: norm {hinf} above gamma {gamma}"
        );
        let at_peak = sys.sigma_max(peak);
        assert!(
            (at_peak - hinf).abs() <= 1e-4 * hinf,
            "{rho}: sigma_max({peak}) = {at_peak}, the report claims {hinf}"
        );
        for k in 0..=600 {
            let w = 10f64.powf(-3.0 + 9.0 * k as f64 / 600.0);
            let s = sys.sigma_max(w);
            assert!(
                s <= hinf * (1.0 + 1e-4),
                "{rho}: sigma_max({w}) = {s} > claimed {hinf}"
            );
        }
        checked += 1;
    }
    assert!(checked > 0, "the report records no closed loop");
}

/// The report's time-varying check (docs/synthesis.md 3.3, 7.4 iii-e) ran to completion along a
/// trajectory that uses the rate bounds, stayed in the box, ended with the state decaying once the
/// disturbance stopped, and did not contradict the common gamma.
#[test]
fn the_recorded_time_varying_check_is_consistent_with_gamma() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/synthesis_report.json");
    let report: Value = serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let gamma = report["gamma"].as_f64().unwrap();
    let tv = &report["time_varying"];
    assert_eq!(
        tv["status"],
        Value::String("Completed".into()),
        "{}",
        tv["status"]
    );
    assert_eq!(tv["inside_box"], Value::Bool(true));
    let ratio = tv["ratio"].as_f64().unwrap();
    assert!(
        ratio > 0.0 && ratio <= gamma,
        "||e||/||d|| = {ratio}, gamma {gamma}"
    );
    for r in tv["max_rate_ratio"].as_array().unwrap() {
        let r = r.as_f64().unwrap();
        assert!(
            (0.99..=1.0 + 1e-9).contains(&r),
            "rate use {r}: the trajectory must ride the bound"
        );
    }
    let forced = tv["forced_end_state_norm"].as_f64().unwrap();
    let last = tv["final_state_norm"].as_f64().unwrap();
    assert!(
        last < 0.1 * forced,
        "state {forced} -> {last}: no decay after the forcing"
    );
}
