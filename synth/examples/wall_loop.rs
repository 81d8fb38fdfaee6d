//! The loop of a robustness flight's pitch step with the plant linearized on the cavity wall
//! (issue 10; `hssv_synth::design::wall_loop`).
//!
//! `cargo run --release -p hssv-synth --example wall_loop -- [--flight 1956] [--seed N]
//! [--campaign examples/campaigns/robustness.toml] [--controller data/controller.json]
//! [--config synth/config/envelope.toml]`
//!
//! Takes flight `--flight`'s plant, point and pitch step from the campaign (its Monte Carlo sample,
//! or `--seed`'s), the controller at that grid point of the data file and the design weights of
//! the config, and prints per incidence around the tube's wall: the immersion, the planing's pitch
//! derivatives, and the sampled loop's spectral radius in the quasi-steady cavity and in the
//! design's memory model, with the latter's dominant mode, and the plant's own fastest mode.

use clap::Parser;
use hssv::campaign::{self, Maneuver};
use hssv::lpv::ControllerData;
use hssv_synth::design::{Config, wall_loop};
use std::path::PathBuf;

#[derive(Parser)]
struct Args {
    /// The flight (a pitch step) whose plant, point and step size are analyzed.
    #[arg(long, default_value_t = 1956)]
    flight: usize,
    /// Another Monte Carlo sample of the campaign (as `hssv campaign --seed`).
    #[arg(long)]
    seed: Option<u64>,
    #[arg(long, default_value = "examples/campaigns/robustness.toml")]
    campaign: PathBuf,
    #[arg(long, default_value = "data/controller.json")]
    controller: PathBuf,
    #[arg(long, default_value = "synth/config/envelope.toml")]
    config: PathBuf,
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let a = Args::parse();
    let c = campaign::load_seeded(&a.campaign, a.seed)?;
    let id = c.flight(a.flight);
    let Maneuver::Step { axis: 1, size, .. } = &c.maneuvers[id.maneuver] else {
        return Err(format!("flight {} is not a pitch step", a.flight).into());
    };
    let (v, sigma) = c.points[id.point];
    let params = c.plant_of(a.flight)?;
    let cfg = Config::from_toml(&std::fs::read_to_string(&a.config)?)?;
    let data = ControllerData::from_json(&std::fs::read_to_string(&a.controller)?)?;
    println!(
        "flight {} (plant {}, V = {v} m/s, sigma = {sigma}, q step {size} rad/s), controller {}",
        a.flight,
        id.plant,
        a.controller.display()
    );
    let offsets: Vec<f64> = [-2.0, -0.5, 0.2, 0.5, 1.0, 2.0, 3.0]
        .iter()
        .map(|mrad| mrad * 1e-3 * size.signum())
        .collect();
    let points = wall_loop(
        &cfg.weights,
        &data,
        &params,
        v,
        sigma,
        *size,
        &offsets,
        1e-3,
    )?;
    println!(
        "| past the wall [mrad] | immersion [mm] | M_w [1/(m s)] | M_q [1/s] | radius, quasi-steady | radius, memory model | its dominant mode | plant alone, memory model |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for p in points {
        println!(
            "| {:+.1} | {:+.2} | {:.1} | {:.1} | {:.4} | {:.4} | {:+.1} 1/s at {:.1} Hz | {:+.1} 1/s at {:.1} Hz |",
            p.past_wall * 1e3,
            p.immersion * 1e3,
            p.m_w,
            p.m_q,
            p.radius_quasi_steady,
            p.radius_memory,
            p.rate,
            p.frequency,
            p.open_loop_rate,
            p.open_loop_frequency
        );
    }
    Ok(())
}
