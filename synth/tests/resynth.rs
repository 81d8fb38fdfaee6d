//! Re-synthesizes a small committed case (issue 4 item 8, made machine-independent by issue 13):
//! the single-point baseline of `synth/config/baseline.toml` (one point, a few seconds) is designed
//! again from the plant's own linearization and checked against what the method guarantees, not
//! against the committed numbers of one machine's run.
//!
//! Why not the committed numbers: the interior-point iterates depend on the BLAS kernels the CPU
//! selects (OpenBLAS picks them at run time), and the back-off stage, which maximizes a coupling
//! margin at a fixed gamma bound, ends wherever its stopping rule fires. On one machine the back-off
//! certified 1.1998, on another 1.0902, from the same gamma* = 0.99985: both are right. What the
//! method guarantees, and what is asserted here:
//!
//! 1. gamma* (stage 1, a minimization whose optimum is unique) is reproduced to the solver's
//!    accuracy: relative [`GAMMA_STAR_TOL`] plus the certification shrinks of both runs (when the
//!    solver's last iterate sits a hair outside the feasible set, g is shrunk by up to 1e-2 to
//!    certify it, which raises gamma* by that fraction).
//! 2. Every a-posteriori LMI check of the returned stage passes (stage 1 passes; the back-off
//!    stage that is used passes), and the dense check of the report has a negative worst eigenvalue.
//! 3. The certified bound satisfies gamma* <= gamma <= backoff * gamma* (the back-off never
//!    certifies more than the factor allows, nor less than the optimum).
//! 4. The closed-loop H-infinity norm computed independently (Hamiltonian iteration on the
//!    reconstructed controller, confirmed by sigma_max at the peak) is below the certified gamma,
//!    and the closed loop is stable.
//! 5. The committed `data/baseline/` files satisfy 1-4 as well and belong to the current plant
//!    (same plant digest): they are a run of the same method, whichever machine produced them.
//!
//! A change of the plant, the weights or the synthesis that alters the result still fails here
//! (through the digest or gamma*) until the data are regenerated
//! (`cargo run --release -p hssv-synth -- --config synth/config/baseline.toml --out data/baseline/`).

use hssv::lpv::ControllerData;
use hssv::vehicle::sixdof::PlantParams;
use hssv_synth::design::{Config, design};
use serde_json::Value;
use std::path::Path;

/// Relative reproduction tolerance of gamma*. Justified by the solver's accuracy on this kind of
/// problem (docs/synthesis.md 7.4): clarabel stops at the gamma-boundary of a degenerate feasible set
/// (status AlmostSolved/InsufficientProgress), with gamma* agreeing with slycot to 6e-6 on an LTI
/// case and moving by at most 0.06 % between solver settings (orderings, tolerances, grid sizes)
/// on the rate-bounded one. 1e-3 covers that spread with margin; a changed plant or weight moves
/// gamma* by far more.
const GAMMA_STAR_TOL: f64 = 1e-3;

/// Slack on "at most backoff * gamma*" and "norm below gamma": the certified g is the solver's
/// variable, its bound g >= 1 / (backoff gamma*) met to the solver's feasibility tolerance (1e-8
/// when it reports Solved, clarabel's `reduced_tol_feas` 1e-4 when it stops AlmostSolved or at a
/// NumericalError: the LPVTools regression's back-off ended at 1.0200040 gamma* on one machine),
/// and the Hamiltonian norm is computed to the report's relative tolerance (`hinf_tol`, 1e-6).
const BOUND_SLACK: f64 = 1e-4;

/// One synthesis run's figures as the report records them.
struct Run {
    gamma_star: f64,
    gamma: f64,
    stage1_shrink: f64,
    stage1_passed: bool,
    /// The returned back-off attempt passed its a-posteriori check.
    returned_passed: bool,
    dense_worst_eig: f64,
    hinf: f64,
    abscissa: f64,
}

impl Run {
    fn from_report(r: &Value) -> Run {
        let f = |v: &Value, what: &str| {
            v.as_f64()
                .unwrap_or_else(|| panic!("report field {what} missing: {v}"))
        };
        let stages = r["joint"]["stages"].as_array().expect("joint.stages");
        let stage1 = &stages[0];
        // The back-off attempt that is used: the last one when it passed (attempts stop at the
        // first that passes), else stage 1's point is used.
        let returned = stages
            .last()
            .filter(|s| s["check_passed"] == Value::Bool(true))
            .unwrap_or(stage1);
        Run {
            gamma_star: f(&r["joint"]["gamma_star"], "joint.gamma_star"),
            gamma: f(&r["gamma"], "gamma"),
            stage1_shrink: stage1["g_shrink"].as_f64().unwrap_or(0.0),
            stage1_passed: stage1["check_passed"] == Value::Bool(true),
            returned_passed: returned["check_passed"] == Value::Bool(true),
            dense_worst_eig: f(&r["dense_lmi_check"][0], "dense_lmi_check"),
            hinf: f(&r["analysis"][0]["hinf"], "analysis[0].hinf"),
            abscissa: f(&r["analysis"][0]["abscissa"], "analysis[0].abscissa"),
        }
    }

    /// Asserts what the method guarantees of one run (items 2-4 of the module doc).
    fn assert_guarantees(&self, what: &str, backoff: f64) {
        assert!(
            self.stage1_passed,
            "{what}: stage 1 failed its a-posteriori LMI check"
        );
        assert!(
            self.returned_passed,
            "{what}: the returned stage failed its a-posteriori LMI check"
        );
        assert!(
            self.dense_worst_eig < 0.0,
            "{what}: dense a-posteriori LMI check, worst eigenvalue {} >= 0",
            self.dense_worst_eig
        );
        assert!(
            self.gamma >= self.gamma_star * (1.0 - BOUND_SLACK),
            "{what}: gamma {} below gamma* {}",
            self.gamma,
            self.gamma_star
        );
        assert!(
            self.gamma <= backoff * self.gamma_star * (1.0 + BOUND_SLACK),
            "{what}: gamma {} above backoff {backoff} x gamma* {}",
            self.gamma,
            self.gamma_star
        );
        assert!(
            self.abscissa < 0.0,
            "{what}: closed loop unstable (max Re = {})",
            self.abscissa
        );
        assert!(
            self.hinf <= self.gamma * (1.0 + BOUND_SLACK),
            "{what}: closed-loop norm {} above the certified gamma {}",
            self.hinf,
            self.gamma
        );
    }
}

#[test]
fn the_committed_baseline_is_reproduced() {
    hssv_synth::lmi::single_thread_blas();
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let text = std::fs::read_to_string(root.join("synth/config/baseline.toml")).unwrap();
    let cfg = Config::from_toml(&text).unwrap();
    let backoff = cfg.lyapunov.backoff;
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

    let new = Run::from_report(&serde_json::to_value(&report).unwrap());
    let old = Run::from_report(&committed_report);
    eprintln!(
        "gamma* {} (committed {}), gamma {} (committed {}), closed-loop norm {} (committed {})",
        new.gamma_star, old.gamma_star, new.gamma, old.gamma, new.hinf, old.hinf
    );
    assert_eq!(
        data.gamma, new.gamma,
        "the controller file's gamma is the report's"
    );
    assert_eq!(
        committed.gamma, old.gamma,
        "the committed controller's gamma is its report's"
    );
    new.assert_guarantees("re-synthesis", backoff);
    old.assert_guarantees("committed data/baseline", backoff);

    let tol = GAMMA_STAR_TOL + new.stage1_shrink + old.stage1_shrink;
    let rel = (new.gamma_star - old.gamma_star).abs() / old.gamma_star;
    assert!(
        rel <= tol,
        "gamma* {} vs committed {} (relative {rel:.2e} > {tol:.2e})",
        new.gamma_star,
        old.gamma_star
    );
}
