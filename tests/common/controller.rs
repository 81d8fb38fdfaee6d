//! Test controllers for the `controller_*` tests: small but real data files (stable LTI controllers
//! per grid point with known matrices that vary nonlinearly over a non-uniform grid), written with
//! `ControllerData::to_json` into a temporary `resources/` directory. `common::controller` of the
//! `controller_*.rs` tests (imported there as `support`).
#![allow(dead_code)]

use hssv::lpv::data::{
    CONTROLLER_INPUTS, ControllerData, GridPoint, Matrix, PHYSICAL_CHANNELS, SCHEMA_VERSION,
    Scheduling, VIRTUAL_CONTROLS,
};
use std::path::PathBuf;

/// Breakpoints of V (m/s), non-uniform.
pub const V_BP: [f64; 3] = [60.0, 70.0, 90.0];
/// Breakpoints of sigma, non-uniform.
pub const S_BP: [f64; 3] = [0.02, 0.025, 0.04];

/// The physical mixer of docs/synthesis.md 4.1 (elevator f1 = -f3, rudder f2 = -f4, aileron on all
/// four).
pub fn mixer() -> Matrix {
    vec![
        vec![0.0, 1.0, 0.0, 0.0, 0.0],
        vec![0.0, 0.0, 0.0, 1.0, 0.0],
        vec![1.0, 0.0, 0.0, 0.0, 1.0],
        vec![0.0, 0.0, 1.0, 0.0, 1.0],
        vec![-1.0, 0.0, 0.0, 0.0, 1.0],
        vec![0.0, 0.0, -1.0, 0.0, 1.0],
    ]
}

/// The trim at a grid point: 1/V² scaling times a sigma-dependent vector (rad).
pub fn trim_at(v: f64, s: f64) -> Vec<f64> {
    let k = (75.0 / v).powi(2);
    (0..6)
        .map(|i| k * (0.01 * (i as f64 + 1.0) - 0.02 + 2.0 * s * s * (i as f64 - 2.5)))
        .collect()
}

/// A grid point with `nk` states: lower-triangular stable AK0 with poles that vary as V² and
/// 1/sigma, and B, C, D entries that vary nonlinearly (so interpolation is visible).
pub fn point(v: f64, s: f64, nk: usize, stiff: bool) -> GridPoint {
    let vn = v / 75.0;
    let sn = s / 0.03;
    let mut ak0 = vec![vec![0.0; nk]; nk];
    for i in 0..nk {
        let pole = if stiff {
            // 0.1 1/s (the W_p pole) up to 3e4 1/s (docs/synthesis.md 4.1: stiff)
            -0.1 * (3e5f64).powf(i as f64 / (nk.max(2) - 1) as f64)
        } else {
            -(1.0 + i as f64) * vn * vn - 0.5 / sn
        };
        ak0[i][i] = pole;
        if i > 0 {
            ak0[i][i - 1] = 0.3 * vn * sn;
        }
    }
    let bk = (0..nk)
        .map(|i| {
            (0..6)
                .map(|k| ((i * 7 + k * 3) % 5) as f64 * 0.2 * vn - 0.3 * sn * sn + 0.1)
                .collect()
        })
        .collect();
    let ck = (0..5)
        .map(|v_| {
            (0..nk)
                .map(|k| ((v_ * 3 + k * 5) % 7) as f64 * 0.05 * vn * vn - 0.1 + 0.02 * sn)
                .collect()
        })
        .collect();
    let dk = (0..5)
        .map(|v_| {
            (0..6)
                .map(|k| ((v_ * 5 + k) % 4) as f64 * 0.04 / vn - 0.05 * sn + 0.01)
                .collect()
        })
        .collect();
    GridPoint {
        rho: vec![v, s],
        u_trim: trim_at(v, s),
        ak0,
        ak_rho_dot: vec![],
        bk,
        ck,
        dk,
    }
}

/// The whole data file over [`V_BP`] × [`S_BP`].
pub fn data(nk: usize, stiff: bool) -> ControllerData {
    data_on(&V_BP, &S_BP, nk, stiff)
}

/// A data file on given breakpoints.
pub fn data_on(vb: &[f64], sb: &[f64], nk: usize, stiff: bool) -> ControllerData {
    let mut points = Vec::new();
    for &v in vb {
        for &s in sb {
            points.push(point(v, s, nk, stiff));
        }
    }
    ControllerData {
        schema_version: SCHEMA_VERSION,
        scheduling: Scheduling {
            names: vec!["V".into(), "sigma".into()],
            units: vec!["m/s".into(), "1".into()],
            breakpoints: vec![vb.to_vec(), sb.to_vec()],
            interpolation: "multilinear".into(),
        },
        rate_bounds: vec![20.0, 0.05],
        inputs: CONTROLLER_INPUTS.iter().map(|s| s.to_string()).collect(),
        virtual_controls: VIRTUAL_CONTROLS.iter().map(|s| s.to_string()).collect(),
        physical_channels: PHYSICAL_CHANNELS.iter().map(|s| s.to_string()).collect(),
        points,
        mixer: mixer(),
        limits: vec![0.35; 6],
        gamma: 1.5,
        plant_digest: "test".into(),
        envelope: None,
        content_sha256: String::new(),
    }
}

/// A temporary `resources/` directory holding `controller.json` with the given bytes.
pub struct Resources {
    _dir: tempfile::TempDir,
    /// The resources directory.
    pub path: PathBuf,
}

impl Resources {
    /// Writes `text` as `resources/controller.json` under a fresh temporary directory whose name
    /// contains a space (URIs must percent-encode it).
    pub fn with_text(text: &str) -> Resources {
        Resources::with_bytes(text.as_bytes())
    }

    /// Writes raw bytes as `resources/controller.json`.
    pub fn with_bytes(bytes: &[u8]) -> Resources {
        let dir = tempfile::Builder::new()
            .prefix("hssv ctrl")
            .tempdir()
            .expect("temp dir");
        let path = dir.path().join("resources");
        std::fs::create_dir_all(&path).expect("mkdir");
        std::fs::write(path.join("controller.json"), bytes).expect("write");
        Resources { _dir: dir, path }
    }

    /// A valid data file.
    pub fn new(data: &ControllerData) -> Resources {
        Resources::with_text(&data.to_json().expect("serializes"))
    }

    /// The data file's path.
    pub fn file(&self) -> PathBuf {
        self.path.join("controller.json")
    }
}
