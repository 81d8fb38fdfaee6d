//! `hssv campaign`: run a campaign (or a shard of it), merge shards, replay one flight; write the
//! table, its schema, the summary and the plots under `out/<campaign name>/`.

use super::{Campaign, CampaignError, METRICS, RunOptions, TableData};
use crate::cosim::Fmu;
use crate::error::PathError;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};

/// Arguments of `hssv campaign`.
#[derive(Debug, Clone, clap::Args)]
pub struct CampaignArgs {
    /// The campaign TOML file (see examples/campaigns/).
    pub file: PathBuf,
    /// Worker threads, each with its own loaded FMUs [default: all cores].
    #[arg(long, short)]
    pub jobs: Option<usize>,
    /// Fly only shard I of N (1-based: the flights with number % N == I - 1) and write its
    /// table to OUT/shards/; merge the shards with --merge.
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Merge shard tables (files, or folders holding table.shard-*.csv) into the full table,
    /// summary and plots, instead of flying.
    #[arg(long, num_args = 1.., value_name = "SHARD")]
    pub merge: Vec<PathBuf>,
    /// Re-fly one flight (its number, the table's `flight` column) and write its results, plot
    /// and metrics to OUT/replay/flight-ROW/.
    #[arg(long, value_name = "ROW")]
    pub replay: Option<usize>,
    /// Output folder OUT [default: out/NAME, NAME the campaign's name].
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// The plant FMU.
    #[arg(long, default_value = "target/fmu/HssvPlant.fmu")]
    pub plant: PathBuf,
    /// The controller FMU.
    #[arg(long, default_value = "target/fmu/HssvLpvController.fmu")]
    pub controller: PathBuf,
    /// Fly the controller FMU with this data file instead of the one it packs
    /// (docs/interfaces.md 5): the FMU is unpacked into a temporary folder and its
    /// `resources/controller.json` replaced, e.g. to judge a design of `hssv-synth` before
    /// packaging it.
    #[arg(long, value_name = "FILE.json")]
    pub controller_data: Option<PathBuf>,
    /// With --controller-data of a single-point design (the baseline, `synth/config/
    /// tracking_point.toml`): spread its constant dynamics over this LPV data file's grid, with the
    /// LPV file's trim schedule (`ControllerData::with_dynamics_of`), so that the baseline flies
    /// the envelope as the LPV controller does, trim included.
    #[arg(long, value_name = "LPV.json", requires = "controller_data")]
    pub spread_onto: Option<PathBuf>,
    /// Write the table, schema and summary only (no heat maps, histograms or worst flights).
    #[arg(long)]
    pub no_plots: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// Draw the Monte Carlo plants with this seed instead of the file's: a new sample, e.g. to
    /// check a design on plants it was not tuned on. Part of the campaign's digest, so shards
    /// of different seeds do not merge; give it again to `--replay` a flight of that sample.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
}

/// Parses `I/N` (1 <= I <= N).
pub fn parse_shard(s: &str) -> Result<(usize, usize), CampaignError> {
    let bad = || CampaignError::ShardArgument(s.to_string());
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if i == 0 || n == 0 || i > n {
        return Err(bad());
    }
    Ok((i, n))
}

/// The shard table's file name.
pub fn shard_file(i: usize, n: usize) -> String {
    format!("table.shard-{i}-of-{n}.csv")
}

static STOP: AtomicBool = AtomicBool::new(false);

/// Installs the Ctrl-C handler once: it asks the workers to stop after their current flight.
fn stop_flag() -> &'static AtomicBool {
    static INSTALLED: OnceLock<()> = OnceLock::new();
    INSTALLED.get_or_init(|| {
        let _ = ctrlc::set_handler(|| {
            if STOP.swap(true, Ordering::SeqCst) {
                // A second Ctrl-C: leave now.
                std::process::exit(130);
            }
            eprintln!("\nstopping after the flights in progress (Ctrl-C again to quit at once)");
        });
    });
    &STOP
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CampaignError + '_ {
    move |source| PathError::at(path)(source).into()
}

fn write(path: &Path, text: &str) -> Result<(), CampaignError> {
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).map_err(io(d))?;
    }
    std::fs::write(path, text).map_err(io(path))
}

/// The controller FMU unpacked into `dir` with `args.controller_data` (spread onto
/// `args.spread_onto` if given) in its resources; returns the folder to load.
fn controller_with_data(args: &CampaignArgs, dir: &Path) -> Result<PathBuf, CampaignError> {
    use crate::lpv::ControllerData;
    let read = |p: &Path| -> Result<ControllerData, CampaignError> {
        let text = std::fs::read_to_string(p).map_err(io(p))?;
        ControllerData::from_json(&text).map_err(|source| CampaignError::ControllerData {
            path: p.to_path_buf(),
            source,
        })
    };
    let Some(file) = &args.controller_data else {
        return Ok(args.controller.clone());
    };
    let mut data = read(file)?;
    if let Some(lpv) = &args.spread_onto {
        data = read(lpv)?
            .with_dynamics_of(&data)
            .map_err(|source| CampaignError::SpreadOnto {
                path: lpv.clone(),
                source,
            })?;
    }
    let fmu = std::fs::File::open(&args.controller).map_err(io(&args.controller))?;
    zip::ZipArchive::new(fmu)
        .and_then(|mut z| z.extract(dir))
        .map_err(|source| CampaignError::Zip {
            path: args.controller.clone(),
            source,
        })?;
    write(
        &dir.join("resources")
            .join(crate::fmus::controller::DATA_FILE),
        &data.to_json()?,
    )?;
    Ok(dir.to_path_buf())
}

/// Runs `hssv campaign`.
pub fn run(mut args: CampaignArgs) -> Result<(), CampaignError> {
    let c = super::load_seeded(&args.file, args.seed)?;
    // Kept alive until the campaign ends: the unpacked controller with another data file.
    let unpacked = tempfile::tempdir().map_err(CampaignError::TempDir)?;
    args.controller = controller_with_data(&args, unpacked.path())?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(&c.name));
    if let Some(row) = args.replay {
        return replay(&c, &args, &out, row);
    }
    if !args.merge.is_empty() {
        let mut texts = Vec::new();
        for p in &args.merge {
            let files = if p.is_dir() {
                let mut f: Vec<PathBuf> = std::fs::read_dir(p)
                    .map_err(io(p))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|f| {
                        f.file_name()
                            .and_then(|n| n.to_str())
                            .is_some_and(|n| n.starts_with("table.shard-") && n.ends_with(".csv"))
                    })
                    .collect();
                f.sort();
                f
            } else {
                vec![p.clone()]
            };
            for f in files {
                texts.push(std::fs::read_to_string(&f).map_err(io(&f))?);
            }
        }
        if texts.is_empty() {
            return Err(CampaignError::NoShardTables);
        }
        let table = super::merge(&c, &texts)?;
        println!(
            "{}: merged {} shard tables, {} flights",
            c.name,
            texts.len(),
            c.len()
        );
        return finish(&c, &args, &out, &table, true);
    }
    let shard = args.shard.as_deref().map(parse_shard).transpose()?;
    let jobs = args.jobs.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let opts = RunOptions {
        jobs,
        shard,
        plant: args.plant.clone(),
        controller: args.controller.clone(),
        progress: !args.quiet,
    };
    let stop = stop_flag();
    let outcome = super::run(&c, &opts, stop)?;
    let table = super::table_text(&c, &outcome.rows)?;
    let n = outcome.rows.len();
    println!(
        "{}: {n} of {} flights{} in {:.1} s ({:.1} flights/s on {} jobs)",
        c.name,
        outcome.planned,
        match shard {
            Some((i, k)) => format!(" (shard {i}/{k} of {})", c.len()),
            None => String::new(),
        },
        outcome.seconds,
        n as f64 / outcome.seconds.max(1e-9),
        jobs.min(outcome.planned.max(1)),
    );
    if let Some((i, k)) = shard {
        let path = out.join("shards").join(shard_file(i, k));
        write(&path, &table)?;
        let manifest = serde_json::json!({
            "campaign": c.name,
            "campaign_sha256": c.digest,
            "shard": i,
            "shards": k,
            "flights": outcome.planned,
            "rows": n,
            "complete": !outcome.stopped,
            "seconds": outcome.seconds,
        });
        write(
            &path.with_extension("json"),
            &(serde_json::to_string_pretty(&manifest).unwrap_or_default() + "\n"),
        )?;
        println!("  wrote {}", path.display());
        if outcome.stopped {
            return Err(CampaignError::ShardStopped);
        }
        return Ok(());
    }
    finish(&c, &args, &out, &table, !outcome.stopped)?;
    if outcome.stopped {
        return Err(CampaignError::Stopped {
            written: n,
            flights: c.len(),
        });
    }
    Ok(())
}

/// Writes the table, schema, summary and plots of a full (or merged, or stopped) table.
fn finish(
    c: &Campaign,
    args: &CampaignArgs,
    out: &Path,
    table: &str,
    complete: bool,
) -> Result<(), CampaignError> {
    let path = out.join("table.csv");
    write(&path, table)?;
    write(&out.join("schema.json"), &super::schema_json(c))?;
    let t = TableData::parse(table)?;
    let summary = super::summary(c, &t, complete);
    write(
        &out.join("summary.json"),
        &(serde_json::to_string_pretty(&summary).unwrap_or_default() + "\n"),
    )?;
    let st = &summary["status"];
    println!(
        "  ok {}, discarded {}, failed_start {}, failed {}; stable {}, within bounds {}",
        st["ok"].as_u64().unwrap_or(0),
        st["discarded"].as_u64().unwrap_or(0),
        st["failed_start"].as_u64().unwrap_or(0),
        st["failed"].as_u64().unwrap_or(0),
        summary["stable"],
        summary["within_bounds"],
    );
    for (name, unit, _) in METRICS {
        let m = &summary["metrics"][name];
        let Some(f) = m.get("flight") else { continue };
        let show = |x: f64| {
            if unit == "1" {
                format!("{:.1} %", 100.0 * x)
            } else {
                format!("{x:.3} {unit}")
            }
        };
        let bound = match c.file.bounds.text(name) {
            None => "none".to_string(),
            Some(b) => b.parse::<f64>().map_or(format!("{b} {unit}"), show),
        };
        println!(
            "  worst {name}: {} (flight {}, V {}, sigma {}, {}); bound {bound}, {} flights beyond",
            m["worst"].as_f64().map_or("not reached".into(), show),
            f["flight"],
            f["V"],
            f["sigma"],
            f["maneuver"].as_str().unwrap_or(""),
            m["flights_over_bound"],
        );
    }
    if !args.no_plots && c.file.outputs.plots {
        let plots = out.join("plots");
        // The trim authority too: where the trim alone uses most of delta_max (issue 10's
        // flyable-envelope criterion).
        let mapped = METRICS.iter().map(|m| m.0).chain(["trim_authority"]);
        for name in mapped {
            super::plots::heatmap(c, &t, name, &plots.join(format!("heatmap_{name}.png")))?;
            if c.file.monte_carlo.is_some() && name != "trim_authority" {
                super::plots::histogram(c, &t, name, &plots.join(format!("histogram_{name}.png")))?;
            }
        }
        if c.file.outputs.worst {
            let plant = Fmu::load(&args.plant)?;
            let ctrl = Fmu::load(&args.controller)?;
            for (name, _, _) in METRICS {
                let Some(k) = summary["metrics"][name]["flight"]["flight"].as_u64() else {
                    continue;
                };
                let k = k as usize;
                match c.replay(k, &plant, &ctrl, crate::cosim::LogLevel::Off) {
                    Ok((_, flight, p)) => crate::closed_loop::plot(
                        &flight.table,
                        &format!("worst {name}: flight {k}, {}", p.scenario.description),
                        &out.join("worst").join(format!("{name}.png")),
                    )?,
                    Err(e) => eprintln!("  worst {name}: flight {k} cannot be replayed: {e}"),
                }
            }
        }
        println!(
            "  wrote {}, schema.json, summary.json and plots in {}",
            path.display(),
            out.display()
        );
    } else {
        println!("  wrote {}, schema.json and summary.json", path.display());
    }
    Ok(())
}

fn replay(c: &Campaign, args: &CampaignArgs, out: &Path, row: usize) -> Result<(), CampaignError> {
    let plant = Fmu::load(&args.plant)?;
    let ctrl = Fmu::load(&args.controller)?;
    let dir = out.join("replay").join(format!("flight-{row}"));
    let (r, flight, p) = c.replay(row, &plant, &ctrl, crate::cosim::LogLevel::Warning)?;
    flight.table.write_csv(&dir.join("results.csv"))?;
    crate::closed_loop::plot(
        &flight.table,
        &p.scenario.description,
        &dir.join("plot.png"),
    )?;
    let m = crate::closed_loop::metrics_with_limit(&flight.table, p.delta_max)?;
    write(
        &dir.join("metrics.json"),
        &(serde_json::to_string_pretty(&m)? + "\n"),
    )?;
    let text = super::table_text(c, std::slice::from_ref(&r))?;
    write(&dir.join("row.csv"), &text)?;
    println!("{}", p.scenario.description);
    let t = TableData::parse(&text)?;
    for (name, value) in t.columns.iter().zip(&t.rows[0]) {
        if !value.is_empty() {
            println!("  {name} = {value}");
        }
    }
    println!("  wrote {}", dir.display());
    Ok(())
}
