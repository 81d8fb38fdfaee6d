//! The tracking specification of the committed controller over the flyable envelope (README "The
//! controller"): separate steps q_ref = ±0.1, r_ref = ±0.1 and p_ref = ±0.5 rad/s held 0.5 s from
//! trim, nominal plant with the cavity memory and planing on, in-repo master, 1 ms step.
//!
//! | metric (per step, relative to the step size) | bound |
//! |---|---|
//! | 10-90 % rise time, q and r | <= 0.15 s |
//! | 10-90 % rise time, p | <= 0.20 s |
//! | overshoot | <= 10 % |
//! | error at the end of the 0.5 s hold | <= 3 % |
//! | peak rate on each other axis | <= 15 % |
//! | rate on each other axis at the end of the hold | <= 5 % |
//! | validity | no fmi2Discard, no channel at its deflection limit for more than 50 ms |
//!
//! CI flies a grid it can afford: the corners and edges of the flyable envelope
//! (`hssv::vehicle::sixdof::envelope`, trim deflections at most 60 % of delta_max) and points
//! between the design grid's breakpoints, 9 points x 6 steps. The whole dense grid (V every 5 m/s,
//! sigma every 0.0025) is `examples/campaigns/envelope.toml` and the +-20 % robustness campaign is
//! `examples/campaigns/robustness.toml`, both run by `hssv campaign` (README).
//!
//! Needs the packaged FMUs (`cargo run --release -p fmu-build`).

mod common;

use common::fmu;
use hssv::campaign::{self, RunOptions, TableData};
use hssv::vehicle::sixdof::{Envelope, PlantParams, TRIM_AUTHORITY_FRACTION};
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// The CI grid: the flyable envelope's low-speed edge (60 m/s from its sigma_min up), its
/// low-sigma edge (65, 70, 80, 95, 100 m/s), its high-speed and high-sigma corners, and its
/// interior; 65 and 95 m/s and sigma = 0.0225 lie between the design grid's breakpoints.
const POINTS: [(f64, f64); 9] = [
    (60.0, 0.0275),
    (60.0, 0.035),
    (65.0, 0.025),
    (70.0, 0.0225),
    (80.0, 0.020),
    (80.0, 0.0275),
    (95.0, 0.0225),
    (100.0, 0.020),
    (100.0, 0.035),
];

const CAMPAIGN: &str = r#"
description = "issue 10 specification on the CI grid"
seed = 1
[flight]
step = 0.001
lead = 0.1
tail = 0.3
[plant]
memory_effect = true
[[steps]]
axis = "q"
size = [0.1, -0.1]
hold = 0.5
[[steps]]
axis = "r"
size = [0.1, -0.1]
hold = 0.5
[[steps]]
axis = "p"
size = [0.5, -0.5]
hold = 0.5
[bounds]
rise_time = { p = 0.20, q = 0.15, r = 0.15 }
overshoot = 0.10
end_error = 0.03
cross_peak = 0.15
cross_end = 0.05
longest_at_limit = 0.05
"#;

/// The committed controller (`synth/config/envelope.toml`) on the CI grid: every step within
/// every bound of the table.
#[test]
fn every_step_meets_the_specification_on_the_ci_grid_of_the_flyable_envelope() {
    // The points are inside the flyable envelope (else the specification does not apply).
    let env = Envelope::compute(
        &PlantParams::default(),
        &[60.0, 65.0, 70.0, 80.0, 95.0, 100.0],
        0.020,
        0.035,
        TRIM_AUTHORITY_FRACTION,
    )
    .unwrap();
    for &(v, s) in &POINTS {
        assert!(env.contains(v, s), "({v}, {s}) is not flyable: {env:?}");
    }
    let points: Vec<String> = POINTS.iter().map(|(v, s)| format!("[{v}, {s}]")).collect();
    let text = format!("points = [{}]\n{CAMPAIGN}", points.join(", "));
    let c = campaign::parse(&text, Path::new("."), "spec_ci").unwrap();
    assert_eq!(c.len(), POINTS.len() * 6);
    let out = campaign::run(
        &c,
        &RunOptions {
            jobs: 2,
            shard: None,
            plant: fmu("HssvPlant"),
            controller: fmu("HssvLpvController"),
            progress: false,
        },
        &AtomicBool::new(false),
    )
    .unwrap();
    let table = TableData::parse(&campaign::table_text(&c, &out.rows).unwrap()).unwrap();
    let col = |n: &str| table.col(n).unwrap_or_else(|| panic!("no column {n}"));
    let (v, s, axis, size) = (col("V"), col("sigma"), col("axis"), col("size"));
    let (status, within, violations) = (col("status"), col("within_bounds"), col("violations"));
    let mut failures = Vec::new();
    for (k, row) in table.rows.iter().enumerate() {
        let line = format!(
            "V = {}, sigma = {}, {} step {}: status {}, rise {}, overshoot {}, end {}, cross peak {}, \
             cross end {}, at limit {} s",
            row[v],
            row[s],
            row[axis],
            row[size],
            row[status],
            row[col("rise_time")],
            row[col("overshoot")],
            row[col("end_error")],
            row[col("cross_peak")],
            row[col("cross_end")],
            row[col("longest_at_limit")],
        );
        println!("{line}");
        if row[status] != "ok" || row[within] != "true" {
            failures.push(format!("{line}; violations: {}", row[violations]));
        }
        assert!(table.num(k, col("trim_authority")).unwrap() <= TRIM_AUTHORITY_FRACTION + 1e-9);
    }
    assert!(
        failures.is_empty(),
        "{} of {} steps outside the specification:\n{}",
        failures.len(),
        table.rows.len(),
        failures.join("\n")
    );
}
