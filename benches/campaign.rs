//! Campaign throughput: flights per second of the envelope step test on 1 and 2 jobs (the
//! scaling), and the Dask driver's overhead per shard.
//!
//! `cargo bench --bench campaign` (after `cargo run --release -p fmu-build`). By default it flies a
//! 36-flight slice of `examples/campaigns/envelope.toml` (V 60, 80, 100 m/s x sigma 0.025, 0.03, the
//! six steps, 0.9 s each) so that it takes seconds; `HSSV_BENCH_FULL=1` flies all 378 flights.
//! Each figure is the best of `HSSV_BENCH_REPEAT` (default 2) runs, so the noise of a shared
//! machine inflates it as little as possible. The table is checked to be the same bytes on 1 and
//! 2 jobs. With the test venv present (`.venv`, made by scripts/test-all.sh) and `--dask` given
//! (`cargo bench --bench campaign -- --dask`), it also runs `scripts/campaign_dask.py` on the
//! quick campaign over a 2-worker LocalCluster and prints its timing line.

use hssv::campaign::{self, Campaign, RunOptions};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn slice(full: bool) -> Campaign {
    let path = root().join("examples/campaigns/envelope.toml");
    let text = std::fs::read_to_string(&path).expect("envelope.toml");
    let text = if full {
        text
    } else {
        text.replace(
            "V = { from = 60.0, to = 100.0, step = 5.0 }\nsigma = { from = 0.020, to = 0.035, step = 0.0025 }",
            "V = [60.0, 80.0, 100.0]\nsigma = [0.025, 0.030]",
        )
    };
    campaign::parse(&text, path.parent().unwrap(), "envelope").expect("campaign")
}

fn main() {
    let full = std::env::var_os("HSSV_BENCH_FULL").is_some();
    let repeat: usize = std::env::var("HSSV_BENCH_REPEAT")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let c = slice(full);
    let fmu = |id: &str| {
        let p = root().join(format!("target/fmu/{id}.fmu"));
        assert!(
            p.exists(),
            "{} missing: cargo run --release -p fmu-build",
            p.display()
        );
        p
    };
    let (plant, controller) = (fmu("HssvPlant"), fmu("HssvLpvController"));
    let steps_per_flight = (c.file.flight.lead + 0.5 + c.file.flight.tail) / c.file.flight.step;
    println!(
        "campaign bench: {} flights of {:.0} communication steps ({}; cores: {})",
        c.len(),
        steps_per_flight,
        if full {
            "full envelope"
        } else {
            "envelope slice, HSSV_BENCH_FULL=1 for all"
        },
        std::thread::available_parallelism().map_or(1, |n| n.get())
    );
    let mut tables = Vec::new();
    let mut rate = Vec::new();
    for jobs in [1, 2] {
        let mut best = f64::INFINITY;
        for _ in 0..repeat {
            let opts = RunOptions {
                jobs,
                shard: None,
                plant: plant.clone(),
                controller: controller.clone(),
                progress: false,
            };
            let r = campaign::run(&c, &opts, &AtomicBool::new(false)).expect("run");
            best = best.min(r.seconds);
            tables.push(campaign::table_text(&c, &r.rows).expect("table"));
        }
        let fps = c.len() as f64 / best;
        rate.push(fps);
        println!(
            "  jobs {jobs}: {best:.2} s, {fps:.2} flights/s, {:.1} us per communication step per job",
            best * jobs as f64 / (c.len() as f64 * steps_per_flight) * 1e6
        );
    }
    assert!(
        tables.windows(2).all(|w| w[0] == w[1]),
        "tables differ between runs"
    );
    println!(
        "  scaling 1 -> 2 jobs: x{:.2} (the table is the same bytes)",
        rate[1] / rate[0]
    );
    // The scaling is only as good as the cores are free: say how busy the machine was.
    if let Ok(load) = std::fs::read_to_string("/proc/loadavg") {
        println!(
            "  load average (1, 5, 15 min): {}",
            load.split_whitespace()
                .take(3)
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    if std::env::args().any(|a| a == "--dask") {
        let python = root().join(".venv/bin/python");
        let hssv = root().join("target/release/hssv");
        if !python.exists() || !hssv.exists() {
            println!(
                "  dask: skipped (needs .venv from scripts/test-all.sh and target/release/hssv)"
            );
            return;
        }
        let out = tempfile::tempdir().expect("tempdir");
        let o = std::process::Command::new(python)
            .arg(root().join("scripts/campaign_dask.py"))
            .arg(root().join("examples/campaigns/quick.toml"))
            .args(["--workers", "2", "--shards", "6", "--no-plots", "--out"])
            .arg(out.path())
            .output()
            .expect("python");
        let text = String::from_utf8_lossy(&o.stdout);
        match text.lines().last() {
            Some(line) if o.status.success() => {
                println!("  dask (quick campaign, 2 workers, 6 shards): {line}")
            }
            _ => println!("  dask: failed: {}", String::from_utf8_lossy(&o.stderr)),
        }
    }
}
