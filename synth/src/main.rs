//! `hssv-synth`: the HSSV LPV rate-loop synthesis.
//!
//! `cargo run --release -p hssv-synth -- --config synth/config/envelope.toml --out data/` writes
//! `controller.json` (docs/interfaces.md 5), `synthesis_report.json`, `synthesis_report.md` and the
//! plots `synthesis_hinf.png` (closed-loop norms over the envelope) and
//! `synthesis_time_varying.png` (the LPV closed loop along a rate-bound trajectory).

use clap::Parser;
use hssv::error::PathError;
use hssv::plot::{Panel, plot_against};
use hssv::results::Table;
use hssv::vehicle::sixdof::PlantParams;
use hssv_synth::SynthError;
use hssv_synth::design::{Config, Report, design, markdown};
use std::path::{Path, PathBuf};

/// Why `hssv-synth` stopped: the design's error as it is, and which file. The Display text is
/// what it prints after `hssv-synth: `.
#[derive(Debug, thiserror::Error)]
enum CliError {
    /// A file or folder could not be read, created or written.
    #[error(transparent)]
    Io(#[from] PathError),
    /// The config file is refused.
    #[error("{}: {source}", path.display())]
    Config {
        path: PathBuf,
        #[source]
        source: SynthError,
    },
    /// The plant parameter file does not parse.
    #[error("{}: {source}", path.display())]
    PlantFile {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    #[error(transparent)]
    Synth(#[from] SynthError),
    #[error(transparent)]
    Data(#[from] hssv::lpv::DataError),
    /// The report could not be written as JSON.
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    #[error(transparent)]
    Plot(#[from] hssv::plot::PlotError),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CliError + '_ {
    move |source| PathError::at(path)(source).into()
}

/// Command line.
#[derive(Parser, Debug)]
#[command(
    version,
    about = "LPV synthesis of the HSSV rate controller (docs/synthesis.md)"
)]
struct Args {
    /// The design config (TOML).
    #[arg(long, default_value = "synth/config/envelope.toml")]
    config: PathBuf,
    /// Output directory.
    #[arg(long, default_value = "data")]
    out: PathBuf,
    /// Plant parameters as JSON (default: the plant defaults).
    #[arg(long)]
    plant: Option<PathBuf>,
}

fn run() -> Result<(), CliError> {
    let args = Args::parse();
    hssv_synth::lmi::single_thread_blas();
    let text = std::fs::read_to_string(&args.config).map_err(io(&args.config))?;
    let cfg = Config::from_toml(&text).map_err(|source| CliError::Config {
        path: args.config.clone(),
        source,
    })?;
    let params = match &args.plant {
        Some(p) => {
            let t = std::fs::read_to_string(p).map_err(io(p))?;
            serde_json::from_str(&t).map_err(|source| CliError::PlantFile {
                path: p.clone(),
                source,
            })?
        }
        None => PlantParams::default(),
    };
    let start = std::time::Instant::now();
    let mut log = |m: &str| eprintln!("[{:7.1} s] {m}", start.elapsed().as_secs_f64());
    let (data, report) = design(&cfg, &params, &mut log)?;
    std::fs::create_dir_all(&args.out).map_err(io(&args.out))?;
    let w = |name: &str, text: String| -> Result<(), CliError> {
        let p = args.out.join(name);
        std::fs::write(&p, text).map_err(io(&p))?;
        eprintln!("wrote {}", p.display());
        Ok(())
    };
    w("controller.json", data.to_json()?)?;
    w("synthesis_report.json", serde_json::to_string(&report)?)?;
    w("synthesis_report.md", markdown(&report))?;
    let png = args.out.join("synthesis_hinf.png");
    if report.config.scheduling.v.len() > 1 {
        plot_norms(&report, &png)?;
        eprintln!("wrote {}", png.display());
    }
    let png = args.out.join("synthesis_time_varying.png");
    plot_time_varying(&report, &png)?;
    eprintln!("wrote {}", png.display());
    Ok(())
}

/// The time-varying check: the scheduling trajectory, |e| and |d|, and the closed-loop state norm.
fn plot_time_varying(report: &Report, path: &Path) -> Result<(), hssv::plot::PlotError> {
    let tv = &report.time_varying;
    let names = ["time", "V", "sigma", "|d|", "|e|", "|x|"];
    let mut table = Table::new(names.iter().map(|s| s.to_string()).collect());
    for k in 0..tv.series.t.len() {
        let rho = &tv.series.rho[k];
        table.rows.push(vec![
            tv.series.t[k],
            rho[0],
            rho[1],
            tv.series.d_norm[k],
            tv.series.e_norm[k],
            tv.series.x_norm[k],
        ]);
    }
    let title = format!(
        "LPV closed loop along the rate-bound trajectory: ||e||/||d|| = {:.3}, gamma = {:.3}",
        tv.ratio, report.gamma
    );
    plot_against(
        &table,
        "time",
        "time [s]",
        &title,
        &[
            Panel {
                title: "V [m/s]",
                columns: &["V"],
                scale: 1.0,
            },
            Panel {
                title: "sigma [-]",
                columns: &["sigma"],
                scale: 1.0,
            },
            Panel {
                title: "|d| and |e| (normalized signals) [-]",
                columns: &["|d|", "|e|"],
                scale: 1.0,
            },
            Panel {
                title: "closed-loop state 2-norm [-]",
                columns: &["|x|"],
                scale: 1.0,
            },
        ],
        path,
    )
}

/// The closed-loop H-infinity norm against V on the analysis grid, one line per sigma breakpoint,
/// with the common gamma.
fn plot_norms(report: &Report, path: &Path) -> Result<(), hssv::plot::PlotError> {
    let sig = &report.config.scheduling.sigma;
    let mut vs: Vec<f64> = report.analysis.iter().map(|a| a.rho[0]).collect();
    vs.sort_by(f64::total_cmp);
    vs.dedup();
    let names: Vec<String> = std::iter::once("V".to_string())
        .chain(std::iter::once("gamma".to_string()))
        .chain(sig.iter().map(|s| format!("sigma {s:.3}")))
        .collect();
    let mut table = Table::new(names.clone());
    for v in &vs {
        let mut row = vec![*v, report.gamma];
        for s in sig {
            let h = report
                .analysis
                .iter()
                .find(|a| a.rho[0] == *v && (a.rho[1] - s).abs() < 1e-12)
                .map_or(f64::NAN, |a| a.hinf);
            row.push(h);
        }
        table.rows.push(row);
    }
    let cols: Vec<&str> = names[1..].iter().map(String::as_str).collect();
    plot_against(
        &table,
        "V",
        "V [m/s]",
        "Closed-loop H-infinity norm on the analysis grid (frozen rho)",
        &[Panel {
            title: "||T_ed||_inf against the common gamma [-]",
            columns: &cols,
            scale: 1.0,
        }],
        path,
    )
}

fn main() {
    if let Err(e) = run() {
        eprintln!("hssv-synth: {e}");
        std::process::exit(1);
    }
}
