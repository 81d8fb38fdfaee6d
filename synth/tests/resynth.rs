//! Re-synthesizes a small committed case and compares (issue 4 item 8): the single-point baseline
//! of `synth/config/baseline.toml` (13 states, one point, a few seconds) is designed again from the
//! plant's own linearization, and its gamma*, gamma and reconstructed closed-loop norm must agree
//! with the committed `data/baseline/` files. A change of the plant, the weights or the synthesis
//! that alters the result fails here until the data are regenerated
//! (`cargo run --release -p hssv-synth -- --config synth/config/baseline.toml --out data/baseline/`).
//! The envelope design itself takes minutes and is rechecked from its report by `report.rs` and
//! against the current plant by the workspace test `synthesis_data.rs`.

use hssv::lpv::ControllerData;
use hssv::vehicle::sixdof::PlantParams;
use hssv_synth::hssv::{Config, design};
use serde_json::Value;
use std::path::Path;

/// Relative agreement demanded of gamma* and gamma: the interior-point iterates depend on the BLAS
/// build's round-off, and the back-off stage ends wherever its stopping rule fires, so bit identity
/// is not expected; a changed plant or weight moves gamma by far more.
const REL_TOL: f64 = 1e-3;

#[test]
fn the_committed_baseline_is_reproduced() {
    hssv_synth::lmi::single_thread_blas();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("synth/config/baseline.toml")).unwrap();
    let cfg = Config::from_toml(&text).unwrap();
    let (data, report) = design(&cfg, &PlantParams::default(), &mut |m| eprintln!("{m}")).unwrap();
    let committed = ControllerData::from_json(
        &std::fs::read_to_string(root.join("data/baseline/controller.json")).unwrap(),
    )
    .unwrap();
    let committed_report: Value = serde_json::from_str(
        &std::fs::read_to_string(root.join("data/baseline/synthesis_report.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(data.plant_digest, committed.plant_digest, "plant digest");
    let rel = |a: f64, b: f64| (a - b).abs() / b.abs();
    let gs = committed_report["joint"]["gamma_star"].as_f64().unwrap();
    assert!(
        rel(report.joint.gamma_star, gs) < REL_TOL,
        "gamma* {} vs committed {gs}",
        report.joint.gamma_star
    );
    assert!(
        rel(data.gamma, committed.gamma) < REL_TOL,
        "gamma {} vs committed {}",
        data.gamma,
        committed.gamma
    );
    let hinf = |a: &Value| a["hinf"].as_f64().unwrap();
    let new = hinf(&serde_json::to_value(&report.analysis[0]).unwrap());
    let old = hinf(&committed_report["analysis"][0]);
    assert!(
        rel(new, old) < REL_TOL,
        "closed-loop norm {new} vs committed {old}"
    );
    assert!(
        new <= data.gamma,
        "closed-loop norm {new} above gamma {}",
        data.gamma
    );
}
