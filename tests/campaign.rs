//! Campaigns (`hssv campaign`, docs/interfaces.md 8): parsing and grid expansion, the samplers,
//! determinism (1 job against 2, shards merged against the full table), failing flights as rows,
//! and the CLI on the shipped quick campaign (what CI runs).
//!
//! The flying tests need the packaged FMUs (`cargo run --release -p fmu-build`). The shipped
//! envelope and robustness campaigns are not flown here (minutes): run them with
//! `cargo run --release -- campaign examples/campaigns/envelope.toml` (and `robustness.toml`).

mod common;

use common::{fmu, root};
use hssv::campaign::{self, Campaign, CampaignError, RunOptions, TableData, sampling};
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

fn parse(text: &str) -> Result<Campaign, CampaignError> {
    campaign::parse(text, &root().join("examples/campaigns"), "test")
}

fn opts(jobs: usize, shard: Option<(usize, usize)>) -> RunOptions {
    RunOptions {
        jobs,
        shard,
        plant: fmu("HssvPlant"),
        controller: fmu("HssvLpvController"),
        progress: false,
    }
}

#[test]
fn grid_expansion_and_flight_numbering() {
    let c = parse(
        r#"
        points = [[75.0, 0.03]]
        [grid]
        V = { from = 60.0, to = 100.0, step = 5.0 }
        sigma = { from = 0.020, to = 0.035, step = 0.0025 }
        [[steps]]
        axis = "q"
        size = [0.1, -0.1]
        [[steps]]
        axis = "p"
        size = [0.5]
        hold = 0.3
        "#,
    )
    .unwrap();
    assert_eq!(c.name, "test");
    // 9 speeds x 7 sigmas, V-major, then the explicit point.
    assert_eq!(c.points.len(), 9 * 7 + 1);
    assert_eq!(c.points[0], (60.0, 0.02));
    assert_eq!(
        c.points[3],
        (60.0, 0.0275),
        "grid values are rounded, not 0.027499999"
    );
    assert_eq!(c.points[7], (65.0, 0.02));
    assert_eq!(c.points[62], (100.0, 0.035));
    assert_eq!(c.points[63], (75.0, 0.03));
    let names: Vec<String> = c.maneuvers.iter().map(|m| m.name()).collect();
    assert_eq!(names, ["q+0.1", "q-0.1", "p+0.5"]);
    assert_eq!(c.len(), 64 * 3);
    let f = c.flight(3 * 5 + 2);
    assert_eq!((f.point, f.plant, f.maneuver), (5, 0, 2));
    // Shards partition the flights.
    let mut all: Vec<usize> = (1..=4).flat_map(|i| c.shard(Some((i, 4)))).collect();
    all.sort();
    assert_eq!(all, (0..c.len()).collect::<Vec<_>>());
    // The step scenario: lead, hold, stop time; start values from the trim at the point.
    let p = c.prepare(c.len() - 1).unwrap();
    let s = &p.scenario;
    assert_eq!(s.inputs.steps["p_ref"], vec![[0.1, 0.5], [0.4, 0.0]]);
    assert!((s.run.stop_time - (0.1 + 0.3 + 0.4)).abs() < 1e-12);
    let start = |k: &str| s.start.plant[k].as_float().unwrap();
    assert_eq!(start("V0"), 75.0);
    assert_eq!(start("sigma"), 0.03);
    let tr = hssv::vehicle::sixdof::trim(&Default::default(), 75.0, 0.03).unwrap();
    assert_eq!(start("thrust"), tr.inputs.thrust);
    assert_eq!(start("delta_c_pitch"), tr.inputs.delta_c_pitch);
    assert_eq!(s.start.controller["sigma"].as_float(), Some(0.03));
}

#[test]
fn shipped_campaigns_parse() {
    let dir = root().join("examples/campaigns");
    // The dense grid (9 speeds x 7 sigmas) restricted to the flyable envelope: sigma_min is
    // 0.0256 at 60 m/s (0.0275 and up flyable), 0.0234 at 65 (0.025 and up), 0.0216 at 70
    // (0.0225 and up), 0.0202 at 75 (0.0225 and up) and below 0.020 from 80 m/s: 63 - 7 = 56.
    let env = campaign::load(&dir.join("envelope.toml")).unwrap();
    assert_eq!(env.points.len(), 56);
    assert_eq!(env.len(), 56 * 6);
    let e = hssv::vehicle::sixdof::Envelope::compute(
        &Default::default(),
        &[60.0, 65.0, 70.0, 75.0, 80.0, 85.0, 90.0, 95.0, 100.0],
        0.02,
        0.035,
        hssv::vehicle::sixdof::TRIM_AUTHORITY_FRACTION,
    )
    .unwrap();
    assert!(env.points.iter().all(|&(v, s)| e.contains(v, s)));
    for (v, s) in [(60.0, 0.025), (65.0, 0.0225), (70.0, 0.02), (75.0, 0.02)] {
        assert!(!env.points.contains(&(v, s)), "({v}, {s}) is not flyable");
    }
    assert!(env.points.contains(&(60.0, 0.0275)) && env.points.contains(&(80.0, 0.02)));
    let rob = campaign::load(&dir.join("robustness.toml")).unwrap();
    assert_eq!(rob.plants.len(), 200);
    assert_eq!(rob.points.len(), 5);
    for p in &rob.plants {
        for (name, x) in rob.parameters.iter().zip(p.as_ref().unwrap()) {
            let nominal = match name.as_str() {
                "C_x0" => 0.82,
                "fin_effectiveness" => 0.5,
                "tau_act" => 0.01,
                _ => 1.0,
            };
            assert!((x / nominal - 1.0).abs() <= 0.2 + 1e-12, "{name} = {x}");
        }
    }
    // The pitch steps carry the steady pull-up's need, the other axes none. Flight 0: point 0
    // (80, 0.0275), plant 0, maneuver q+0.1; 4: p+0.5. At 80 m/s the incidence the cavity allows
    // before the wall carries more than the turn's extra lift: the need falls below the trim's.
    let q_step = rob.prepare(0).unwrap();
    let pull_up = q_step.pull_up_authority.unwrap();
    assert!(pull_up > 0.1 && pull_up < 1.0, "{pull_up}");
    assert!(rob.prepare(4).unwrap().pull_up_authority.is_none());
    let quick: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("quick"))
        .collect();
    assert_eq!(quick.len(), 1, "one campaign named quick (the one CI runs)");
}

#[test]
fn bad_campaigns_are_refused_with_the_reason() {
    let base = "points = [[75.0, 0.03]]\n[[steps]]\naxis = \"q\"\nsize = [0.1]\n";
    let err = |extra: &str| parse(&format!("{base}{extra}")).unwrap_err();
    // The setting at fault, and a message that names it.
    let invalid = |e: CampaignError, key: &str, says: &str| {
        assert!(
            matches!(&e, CampaignError::Invalid { field, .. } if field == key),
            "{e:?}"
        );
        assert!(e.to_string().contains(says), "{e}");
    };
    invalid(err("[plant]\nV0 = 80.0\n"), "plant.V0", "plant.V0");
    let e = err("[plant]\nwing_area = 1.0\n");
    assert!(
        matches!(&e, CampaignError::UnknownParameter(n) if n == "wing_area"),
        "{e:?}"
    );
    assert!(e.to_string().contains("wing_area"), "{e}");
    invalid(err("[flight]\nstep = 0.0\n"), "flight", "step");
    let e = err("bogus = 1\n");
    assert!(matches!(&e, CampaignError::Toml(_)), "{e:?}");
    assert!(e.to_string().contains("bogus"), "{e}");
    invalid(
        parse("points = [[75.0, 0.03]]\n[[steps]]\naxis = \"x\"\nsize = [0.1]\n").unwrap_err(),
        "steps.axis",
        "axis",
    );
    invalid(
        parse("points = [[75.0, 0.03]]\n").unwrap_err(),
        "maneuvers",
        "maneuvers",
    );
    invalid(
        err(
            "[monte_carlo]\nsamples = 3\nparameters.mass_scale = { distribution = \"uniform\", low = 1.2, high = 0.8 }\n",
        ),
        "monte_carlo.parameters.mass_scale",
        "mass_scale",
    );
}

#[test]
fn latin_hypercube_is_stratified_and_seeded() {
    let (n, dim) = (50, 4);
    let a = sampling::latin_hypercube(n, dim, 11);
    for d in 0..dim {
        let mut strata: Vec<usize> = a.iter().map(|p| (p[d] * n as f64) as usize).collect();
        strata.sort();
        assert_eq!(strata, (0..n).collect::<Vec<_>>(), "dimension {d}");
    }
    assert_eq!(a, sampling::latin_hypercube(n, dim, 11));
    assert_ne!(a, sampling::latin_hypercube(n, dim, 12));
    // Independent draws: sample i does not depend on how many are drawn.
    let x = sampling::independent(10, 3, 5);
    assert_eq!(x[..4], sampling::independent(4, 3, 5)[..]);
    assert!(x.iter().flatten().all(|u| (0.0..1.0).contains(u)));
}

/// `--seed` draws another sample from the same file: the file's seed given explicitly changes
/// nothing but the digest (so shards of a `--seed` run never merge with the file's), another
/// seed gives other plants.
#[test]
fn a_seed_override_draws_another_sample() {
    let dir = root().join("examples/campaigns");
    let text = std::fs::read_to_string(dir.join("robustness.toml")).unwrap();
    let file = campaign::parse(&text, &dir, "r").unwrap();
    let same = campaign::parse_seeded(&text, &dir, "r", Some(20261215)).unwrap();
    let other = campaign::parse_seeded(&text, &dir, "r", Some(777)).unwrap();
    assert_eq!(file.plants, same.plants);
    assert_ne!(file.digest, same.digest);
    assert_ne!(file.plants, other.plants);
    assert_eq!(file.plants.len(), other.plants.len());
    assert_ne!(same.digest, other.digest);
}

/// Issue 10: every pitch step of the robustness campaign, in both samples (the file's seed and
/// `--seed 777`), has a steady state within the actuators' travel, short of the cavity wall or
/// riding it with the transom planing. That includes the plants that cannot hold the rate short
/// of the wall (pull-up authority above 1: plants 126, 124, 110 and 84 of the first sample, 89 of
/// the second, all at (60, 0.0275)). So no robustness miss is out of the actuators' physical
/// reach in steady state.
#[test]
fn every_robustness_pitch_step_has_a_steady_state_on_the_cavity_wall() {
    let path = root().join("examples/campaigns/robustness.toml");
    let mut beyond_the_wall = 0;
    for seed in [None, Some(777)] {
        let rob = campaign::load_seeded(&path, seed).unwrap();
        for i in 0..rob.len() {
            let f = rob.prepare(i).unwrap();
            let Some(short) = f.pull_up_authority else {
                continue;
            };
            let ride = f.wall_ride_authority.unwrap_or(f64::INFINITY);
            // Within the travel one way or the other: short of the wall, or riding it.
            assert!(
                short.min(ride) <= 1.0,
                "flight {i} (seed {seed:?}): short of the wall {short}, on it {ride}"
            );
            if short > 1.0 {
                beyond_the_wall += 1;
                println!(
                    "flight {i} (seed {seed:?}): short of the wall {short:.3}, on it {ride:.3}"
                );
            }
        }
    }
    assert!(beyond_the_wall >= 3, "{beyond_the_wall}");
}

#[test]
fn sobol_first_points_and_projections() {
    // The first points of the unscrambled Sobol sequence (Joe-Kuo directions), as published
    // tables and scipy.stats.qmc.Sobol(scramble=False) give them.
    let s = sampling::sobol(8, 3).unwrap();
    let expected = [
        [0.0, 0.0, 0.0],
        [0.5, 0.5, 0.5],
        [0.75, 0.25, 0.25],
        [0.25, 0.75, 0.75],
        [0.375, 0.375, 0.625],
        [0.875, 0.875, 0.125],
        [0.625, 0.125, 0.875],
        [0.125, 0.625, 0.375],
    ];
    for (p, e) in s.iter().zip(&expected) {
        assert_eq!(p[..], e[..]);
    }
    // 2^m points: every one-dimensional projection is exactly the grid k / 2^m.
    let n = 256;
    let s = sampling::sobol(n, sampling::SOBOL_MAX_DIM).unwrap();
    for d in 0..sampling::SOBOL_MAX_DIM {
        let mut k: Vec<usize> = s.iter().map(|p| (p[d] * n as f64) as usize).collect();
        k.sort();
        assert_eq!(k, (0..n).collect::<Vec<_>>(), "dimension {d}");
        assert!(s.iter().all(|p| (p[d] * n as f64).fract() == 0.0));
    }
    assert!(matches!(
        sampling::sobol(4, sampling::SOBOL_MAX_DIM + 1),
        Err(campaign::SamplingError::Dimensions { .. })
    ));
}

#[test]
fn a_sobol_campaign_maps_the_sequence_from_its_second_point() {
    let c = parse(
        "points = [[75.0, 0.03]]\n[[steps]]\naxis = \"q\"\nsize = [0.1]\n[monte_carlo]\nsamples = 3\n\
         design = \"sobol\"\nparameters.mass_scale = { distribution = \"uniform\", low = 0.8, high = 1.2 }\n\
         parameters.tau_act = { distribution = \"uniform\", low = 0.008, high = 0.012 }\n",
    )
    .unwrap();
    assert_eq!(c.parameters, ["mass_scale", "tau_act"]);
    // Sobol points 1..3: (0.5, 0.5), (0.75, 0.25), (0.25, 0.75).
    let plants: Vec<Vec<f64>> = c.plants.iter().map(|p| p.clone().unwrap()).collect();
    assert_eq!(
        plants,
        [vec![1.0, 0.01], vec![1.1, 0.009], vec![0.9, 0.011]]
    );
    let p = c.prepare(2).unwrap();
    assert_eq!(p.scenario.start.plant["mass_scale"].as_float(), Some(0.9));
    assert_eq!(p.scenario.start.plant["tau_act"].as_float(), Some(0.011));
}

#[test]
fn normal_distribution_is_truncated_and_centred() {
    let d = campaign::Distribution::Normal {
        mean: 1.0,
        sd: 0.1,
        low: Some(0.9),
        high: Some(1.3),
    };
    assert!((d.map(0.0) - 0.9).abs() < 1e-6);
    assert!((d.map(1.0 - 1e-15) - 1.3).abs() < 1e-4);
    let untruncated = campaign::Distribution::Normal {
        mean: 1.0,
        sd: 0.1,
        low: None,
        high: None,
    };
    assert!((untruncated.map(0.5) - 1.0).abs() < 1e-9);
    assert!((untruncated.map(sampling::normal_cdf(1.0)) - 1.1).abs() < 1e-6);
}

const SMALL: &str = r#"
seed = 3
points = [[75.0, 0.03], [-5.0, 0.03]]
[flight]
lead = 0.05
tail = 0.05
[[steps]]
axis = "q"
size = [0.1]
hold = 0.15
[monte_carlo]
samples = 2
design = "latin-hypercube"
parameters.mass_scale = { distribution = "uniform", low = 0.9, high = 1.1 }
[bounds]
overshoot = 0.1
"#;

#[test]
fn same_bytes_for_any_jobs_and_merged_shards_and_failures_are_rows() {
    let c = parse(SMALL).unwrap();
    assert_eq!(c.len(), 4);
    let stop = AtomicBool::new(false);
    let one = campaign::run(&c, &opts(1, None), &stop).unwrap();
    let two = campaign::run(&c, &opts(2, None), &stop).unwrap();
    assert!(!one.stopped);
    let t1 = campaign::table_text(&c, &one.rows).unwrap();
    let t2 = campaign::table_text(&c, &two.rows).unwrap();
    assert_eq!(t1, t2, "the table depends on the number of jobs");
    let shards: Vec<String> = (1..=3)
        .map(|i| {
            let r = campaign::run(&c, &opts(2, Some((i, 3))), &stop).unwrap();
            campaign::table_text(&c, &r.rows).unwrap()
        })
        .collect();
    assert_eq!(campaign::merge(&c, &shards).unwrap(), t1);
    let mut reversed = shards.clone();
    reversed.reverse();
    assert_eq!(campaign::merge(&c, &reversed).unwrap(), t1);
    // Shard 1 of 3 holds flights 0 and 3, shard 2 flight 1, shard 3 flight 2.
    let e = campaign::merge(&c, &shards[..2]).unwrap_err();
    assert!(matches!(e, CampaignError::MissingFlight(2)), "{e:?}");
    let twice = [shards.clone(), shards[..1].to_vec()].concat();
    let e = campaign::merge(&c, &twice).unwrap_err();
    assert!(matches!(e, CampaignError::DuplicateFlight(0)), "{e:?}");

    let t = TableData::parse(&t1).unwrap();
    let col = |n: &str| t.col(n).unwrap();
    let (status, reason) = (col("status"), col("reason"));
    // Flights 0 and 1 at the flyable point, 2 and 3 at V = -5 m/s: no trim, failed start.
    for r in &t.rows[..2] {
        assert_eq!(r[status], "ok", "{r:?}");
        assert!(r[col("end_error")].parse::<f64>().is_ok());
        assert_eq!(r[col("stable")], "true");
    }
    for r in &t.rows[2..] {
        assert_eq!(r[status], "failed_start");
        assert!(r[reason].contains('V'), "{}", r[reason]);
        assert_eq!(r[col("within_bounds")], "false");
    }
    // The Monte Carlo values are in the table and differ between the plants.
    let m = col("mass_scale");
    assert_ne!(t.rows[0][m], t.rows[1][m]);
    assert_eq!(t.rows[0][m], t.rows[2][m], "the same plants at every point");
    let summary = campaign::summary(&c, &t, true);
    assert_eq!(summary["status"]["failed_start"], 2);
    assert_eq!(summary["status"]["ok"], 2);
}

#[test]
fn an_absurd_parameter_fails_the_start_not_the_campaign() {
    let c = parse(
        "points = [[75.0, 0.03]]\n[flight]\nlead = 0.02\ntail = 0.0\n[plant]\ntau_act = -1.0\n\
         [[steps]]\naxis = \"r\"\nsize = [0.1]\nhold = 0.05\n",
    )
    .unwrap();
    let r = campaign::run(&c, &opts(1, None), &AtomicBool::new(false)).unwrap();
    let t = TableData::parse(&campaign::table_text(&c, &r.rows).unwrap()).unwrap();
    assert_eq!(t.rows.len(), 1);
    assert_eq!(t.rows[0][t.col("status").unwrap()], "failed_start");
    assert!(t.rows[0][t.col("reason").unwrap()].contains("tau_act"));
}

#[test]
fn a_stopped_run_keeps_what_finished() {
    let c = parse(SMALL).unwrap();
    let r = campaign::run(&c, &opts(1, None), &AtomicBool::new(true)).unwrap();
    assert!(r.stopped);
    assert!(r.rows.is_empty());
}

/// The CLI on the shipped quick campaign: full run, shards merged by the CLI (same bytes),
/// replay of a row; table, schema, summary and plots written.
#[test]
fn cli_quick_campaign_shards_merge_and_replay() {
    let exe = env!("CARGO_BIN_EXE_hssv");
    let dir = tempfile::tempdir().unwrap();
    let file = root().join("examples/campaigns/quick.toml");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(exe)
            .current_dir(root())
            .arg("campaign")
            .arg(&file)
            .args(["--quiet", "--plant"])
            .arg(fmu("HssvPlant"))
            .arg("--controller")
            .arg(fmu("HssvLpvController"))
            .args(args)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "hssv campaign {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let full = dir.path().join("full");
    let sharded = dir.path().join("sharded");
    let f = full.to_str().unwrap();
    let s = sharded.to_str().unwrap();
    run(&["--jobs", "2", "--out", f]);
    for i in 1..=2 {
        run(&["--jobs", "1", "--shard", &format!("{i}/2"), "--out", s]);
    }
    run(&["--no-plots", "--out", s, "--merge", &format!("{s}/shards")]);
    let read =
        |p: PathBuf| std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    assert_eq!(
        read(full.join("table.csv")),
        read(sharded.join("table.csv"))
    );
    assert_eq!(
        read(full.join("summary.json")),
        read(sharded.join("summary.json"))
    );
    let schema: serde_json::Value = serde_json::from_str(&read(full.join("schema.json"))).unwrap();
    let t = TableData::parse(&read(full.join("table.csv"))).unwrap();
    let names: Vec<&str> = schema["fields"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, t.columns);
    for m in [
        "rise_time",
        "end_error",
        "cross_peak",
        "cross_end",
        "longest_at_limit",
    ] {
        assert!(full.join(format!("plots/heatmap_{m}.png")).exists(), "{m}");
        assert!(
            full.join(format!("plots/histogram_{m}.png")).exists(),
            "{m}"
        );
    }
    assert!(full.join("worst/end_error.png").exists());
    let summary: serde_json::Value =
        serde_json::from_str(&read(full.join("summary.json"))).unwrap();
    assert_eq!(summary["rows"], t.rows.len());
    assert_eq!(summary["complete"], true);
    // Replay of a row: the same cells as in the table.
    let stdout = run(&["--out", f, "--replay", "4"]);
    assert!(stdout.contains("flight = 4"), "{stdout}");
    let row = read(full.join("replay/flight-4/row.csv"));
    let replayed = TableData::parse(&row).unwrap();
    assert_eq!(replayed.rows[0], t.rows[4]);
    assert!(full.join("replay/flight-4/plot.png").exists());
    // Another data file through the same FMU: the committed controller's own file gives the same
    // bytes; the single-point baseline spread onto its trim schedule flies, and differently.
    let same = dir.path().join("same");
    let data = root().join("data/controller.json");
    run(&[
        "--jobs",
        "2",
        "--no-plots",
        "--out",
        same.to_str().unwrap(),
        "--controller-data",
        data.to_str().unwrap(),
    ]);
    assert_eq!(read(full.join("table.csv")), read(same.join("table.csv")));
    let spread = dir.path().join("spread");
    run(&[
        "--jobs",
        "2",
        "--no-plots",
        "--out",
        spread.to_str().unwrap(),
        "--controller-data",
        root()
            .join("data/baseline/controller.json")
            .to_str()
            .unwrap(),
        "--spread-onto",
        data.to_str().unwrap(),
    ]);
    let b = TableData::parse(&read(spread.join("table.csv"))).unwrap();
    assert_eq!(b.rows.len(), t.rows.len());
    assert_ne!(b.rows, t.rows);
}

/// The metrics of issue 10's table on a made-up flight whose answers are known: a q step of 0.1
/// rad/s from 0.1 s to 0.6 s answered by a first-order response (time constant 0.05 s) that ends
/// 2 % short, 3 % of the step in r at the end, 5 % peak in p, and fin 2 at the limit for 60 ms.
#[test]
fn step_metrics_on_a_known_flight() {
    use hssv::closed_loop::{DEFAULT_DELTA_MAX, metrics};
    use hssv::results::Table;
    let channels = hssv::lpv::data::PHYSICAL_CHANNELS;
    let mut names: Vec<String> = [
        "time", "plant.p", "plant.q", "plant.r", "p_ref", "q_ref", "r_ref",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    names.extend(channels.iter().map(|c| format!("controller.{c}")));
    names.extend(channels.iter().map(|c| format!("plant.{c}_act")));
    names.push("plant.planing_force".into());
    let (amp, tau) = (0.1, 0.05);
    let rows: Vec<Vec<f64>> = (0..=800)
        .map(|k| {
            let t = k as f64 * 1e-3;
            let on = (0.1..0.5995).contains(&t);
            let s = if on { t - 0.1 } else { 0.0 };
            let q = if on {
                0.98 * amp * (1.0 - (-s / tau).exp())
            } else {
                0.0
            };
            let r = if on { 0.03 * amp * s / 0.499 } else { 0.0 };
            let p = if on {
                0.05 * amp * (std::f64::consts::PI * s / 0.499).sin()
            } else {
                0.0
            };
            let fin2 = if (0.2..0.26).contains(&(t - 1e-9)) {
                -DEFAULT_DELTA_MAX
            } else {
                0.1
            };
            let mut row = vec![t, p, q, r, 0.0, if on { amp } else { 0.0 }, 0.0];
            row.extend([0.0; 6]);
            row.extend([0.0, 0.0, 0.0, fin2, 0.0, 0.0]);
            row.push(0.0);
            row
        })
        .collect();
    let table = Table { names, rows };
    let m = metrics(&table).unwrap();
    // The same flight with roll diverging after the step: not stable.
    let mut diverging = table.clone();
    for row in &mut diverging.rows {
        if row[0] > 0.6 {
            row[1] = 0.01 * (20.0 * (row[0] - 0.6)).exp();
        }
    }
    assert!(!metrics(&diverging).unwrap().stable);
    assert_eq!(m.steps.len(), 1);
    let s = &m.steps[0];
    assert_eq!(s.reference, "q_ref");
    // The response reaches 0.98 of the step, rel(t) = 0.98 (1 - exp(-t/tau)):
    // t10 = -tau ln(1 - 0.1/0.98), t90 = -tau ln(1 - 0.9/0.98).
    let expect = tau * ((1.0f64 - 0.1 / 0.98) / (1.0 - 0.9 / 0.98)).ln();
    assert!(
        (s.rise_time.unwrap() - expect).abs() <= 1.5e-3,
        "{:?} vs {expect}",
        s.rise_time
    );
    // The last sample of the hold is at 0.599 s, 0.499 s into the step.
    let end = 1.0 - 0.98 * (1.0 - (-0.499f64 / tau).exp());
    assert!((s.end_error - end).abs() < 1e-9, "{} vs {end}", s.end_error);
    assert!((s.cross_end - 0.03).abs() < 1e-3, "{}", s.cross_end);
    assert!(
        (s.cross_coupling - 0.05).abs() < 1e-3,
        "{}",
        s.cross_coupling
    );
    assert_eq!(s.overshoot, 0.0);
    assert!(
        (m.longest_at_limit - 0.06).abs() < 1.5e-3,
        "{}",
        m.longest_at_limit
    );
    assert_eq!(m.longest_at_limit_channel.as_deref(), Some("delta_f2"));
    assert!(m.stable);
}

/// A point whose trim needs more than delta_max has no equilibrium to start from: failed start,
/// with the number (40 m/s, sigma 0.02 needs about 2.1 x delta_max).
#[test]
fn a_trim_beyond_the_limits_is_a_failed_start() {
    let c = parse("points = [[40.0, 0.02], [75.0, 0.03]]\n[[steps]]\naxis = \"q\"\nsize = [0.1]\n")
        .unwrap();
    let e = c.prepare(0).unwrap_err();
    assert!(
        matches!(e, CampaignError::TrimAuthority { authority, .. } if authority > 1.0),
        "{e:?}"
    );
    let p = c.prepare(1).unwrap();
    assert!(
        p.trim_authority > 0.2 && p.trim_authority < 0.35,
        "{}",
        p.trim_authority
    );
}
