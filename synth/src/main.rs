//! `hssv-synth`: the HSSV LPV rate-loop synthesis.
//!
//! `cargo run --release -p hssv-synth -- --config synth/config/default.toml --out data/` writes
//! `controller.json` (interfaces.md 5), `synthesis_report.json` and `synthesis_report.md`.

use clap::Parser;
use hssv::vehicle::sixdof::PlantParams;
use hssv_synth::hssv::{Config, design, markdown};
use std::path::PathBuf;

/// Command line.
#[derive(Parser, Debug)]
#[command(
    version,
    about = "LPV synthesis of the HSSV rate controller (lpv-synthesis.md)"
)]
struct Args {
    /// The design config (TOML).
    #[arg(long, default_value = "synth/config/default.toml")]
    config: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "data")]
    out: PathBuf,
    /// Plant parameters as JSON (default: the plant defaults).
    #[arg(long)]
    plant: Option<PathBuf>,
}

fn run() -> Result<(), String> {
    let args = Args::parse();
    hssv_synth::lmi::single_thread_blas();
    let text = std::fs::read_to_string(&args.config)
        .map_err(|e| format!("{}: {e}", args.config.display()))?;
    let cfg = Config::from_toml(&text).map_err(|e| format!("{}: {e}", args.config.display()))?;
    let params = match &args.plant {
        Some(p) => {
            let t = std::fs::read_to_string(p).map_err(|e| format!("{}: {e}", p.display()))?;
            serde_json::from_str(&t).map_err(|e| format!("{}: {e}", p.display()))?
        }
        None => PlantParams::default(),
    };
    let start = std::time::Instant::now();
    let mut log = |m: &str| eprintln!("[{:7.1} s] {m}", start.elapsed().as_secs_f64());
    let (data, report) = design(&cfg, &params, &mut log)?;
    std::fs::create_dir_all(&args.out).map_err(|e| e.to_string())?;
    let w = |name: &str, text: String| -> Result<(), String> {
        let p = args.out.join(name);
        std::fs::write(&p, text).map_err(|e| format!("{}: {e}", p.display()))?;
        eprintln!("wrote {}", p.display());
        Ok(())
    };
    w("controller.json", data.to_json()?)?;
    w(
        "synthesis_report.json",
        serde_json::to_string(&report).map_err(|e| e.to_string())?,
    )?;
    w("synthesis_report.md", markdown(&report))?;
    Ok(())
}

fn main() {
    if let Err(e) = run() {
        eprintln!("hssv-synth: {e}");
        std::process::exit(1);
    }
}
