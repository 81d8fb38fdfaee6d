//! The committed controller's loop with the plant linearized on the cavity wall
//! (`hssv_synth::design::wall_loop`; README "The controller", issue 10), on the nominal plant at
//! the low-speed corner (60, 0.0275) in a +0.1 rad/s pull-up: what the README states about it.
//!
//! - Clear of the wall the sampled loop is stable (as the design's own check at the trim).
//! - On the wall the plant by itself is unstable in the design's memory model: the planing
//!   spring acting through the cavity's memory (an oscillation of several hertz), where clear of
//!   the wall its fastest mode is slower than 10 1/s.
//! - The planing's pitch derivatives jump across the wall by more than fifty times the rigid
//!   body's own M_w.
//! - A point that is not on the controller's grid is refused, not interpolated silently.

use hssv::lpv::ControllerData;
use hssv::vehicle::sixdof::PlantParams;
use hssv_synth::design::{Config, grid_controller, wall_loop};
use std::path::Path;

fn committed() -> (Config, ControllerData) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let cfg = Config::from_toml(
        &std::fs::read_to_string(root.join("synth/config/envelope.toml")).unwrap(),
    )
    .unwrap();
    let data = ControllerData::from_json(
        &std::fs::read_to_string(root.join("data/controller.json")).unwrap(),
    )
    .unwrap();
    (cfg, data)
}

#[test]
fn the_loop_on_the_cavity_wall_meets_a_plant_unstable_by_itself() {
    let (cfg, data) = committed();
    let p = PlantParams::default();
    let offsets = [-2e-3, -0.5e-3, 0.5e-3, 2e-3];
    let pts = wall_loop(&cfg.weights, &data, &p, 60.0, 0.0275, 0.1, &offsets, 1e-3).unwrap();
    let (clear, wall) = pts.split_at(2);
    for c in clear {
        assert!(c.immersion < 0.0, "{c:?}");
        assert!(
            c.radius_memory < 1.0 && c.radius_quasi_steady < 1.0,
            "{c:?}"
        );
        assert!(c.open_loop_rate < 10.0, "{c:?}");
    }
    for w in wall {
        assert!(w.immersion > 0.0, "{w:?}");
        assert!(
            w.open_loop_rate > 10.0 && w.open_loop_frequency > 1.0,
            "{w:?}"
        );
        assert!(
            (w.m_w - clear[1].m_w).abs() > 50.0 * clear[1].m_w.abs(),
            "{w:?}"
        );
        assert!(w.m_q > 0.0 && w.m_w < 0.0, "{w:?}");
    }
    let k = grid_controller(&data, &[60.0, 0.0275], data.inputs.len()).unwrap();
    assert!(k.ak.nrows() > 0);
    assert!(grid_controller(&data, &[62.5, 0.0275], data.inputs.len()).is_err());
}
