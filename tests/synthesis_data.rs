//! The committed controller data (`data/controller.json`, docs/interfaces.md 5) is sound and not
//! stale: its content hash and dimensions check, it agrees with its synthesis report, and
//! re-linearizing the plant at every grid point reproduces the linearizations recorded in the
//! report (1e-8 relative to each matrix's largest entry). A change of the plant model or its
//! defaults that would invalidate the design fails here until the synthesis is rerun
//! (`cargo run --release -p hssv-synth -- --config synth/config/envelope.toml --out data/`).

use hssv::lpv::ControllerData;
use hssv::vehicle::sixdof::{PlantParams, linearize};
use serde_json::Value;
use std::path::Path;

fn data(file: &str) -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data")
        .join(file);
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn rel_diff(a: &[Vec<f64>], b: &Value) -> f64 {
    let b: Vec<Vec<f64>> = serde_json::from_value(b.clone()).unwrap();
    assert_eq!(a.len(), b.len(), "row count");
    let scale = a
        .iter()
        .flatten()
        .fold(0.0f64, |m, x| m.max(x.abs()))
        .max(1e-300);
    a.iter()
        .flatten()
        .zip(b.iter().flatten())
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale
}

#[test]
fn the_committed_controller_matches_its_report_and_the_current_plant() {
    let controller =
        ControllerData::from_json(&data("controller.json")).expect("a valid data file");
    let report: Value = serde_json::from_str(&data("synthesis_report.json")).unwrap();
    assert_eq!(
        report["plant_digest"].as_str(),
        Some(controller.plant_digest.as_str())
    );
    assert!(
        (report["gamma"].as_f64().unwrap() - controller.gamma).abs() <= 1e-12 * controller.gamma
    );
    let points = report["plant_points"].as_array().unwrap();
    let n_grid: usize = controller
        .scheduling
        .breakpoints
        .iter()
        .map(Vec::len)
        .product();
    assert_eq!(
        points.len(),
        n_grid,
        "the report linearized every grid point"
    );
    let params = PlantParams::default();
    for p in points {
        let (v, sigma) = (p["V"].as_f64().unwrap(), p["sigma"].as_f64().unwrap());
        let lin = linearize(&params, v, sigma).expect("the plant linearizes at the grid point");
        let recorded = &p["linearization"];
        for (name, now) in [("A", &lin.a), ("B", &lin.b), ("C", &lin.c), ("D", &lin.d)] {
            let d = rel_diff(now, &recorded[name]);
            assert!(
                d <= 1e-8,
                "{name} at V = {v}, sigma = {sigma} differs from the synthesis report by {d:e}: the \
                 committed controller is stale, rerun the synthesis"
            );
        }
    }
}
