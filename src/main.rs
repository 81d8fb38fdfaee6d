//! The `hssv` command-line tool: co-simulation of FMUs, the open-loop benchmark run, closed-loop
//! flights, the 6-DOF plant's trim and linearization, and (through the synthesis crate's own
//! binary) the LPV synthesis.

use clap::{Parser, Subcommand};
use hssv::cosim::cli::{CosimArgs, run as run_cosim};
use hssv::error::PathError;
use hssv::plot::PlotPanels;
use hssv::results::Table;
use hssv::vehicle::sixdof::{self, PlantParams};
use std::path::{Path, PathBuf};

/// Why a command failed: the library's errors as they are, and the context this binary adds
/// (which file, which step). The Display text is what `hssv` prints after `error: `.
#[derive(Debug, thiserror::Error)]
enum CliError {
    /// A file or folder could not be read, created or written.
    #[error(transparent)]
    Io(#[from] PathError),
    /// A JSON file (plant parameters, grid) does not parse.
    #[error("{}: {source}", path.display())]
    JsonFile {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
    /// A grid file that is neither form.
    #[error("{}: expected {{\"V\": [..], \"sigma\": [..]}} or [[V, sigma], ...]", .0.display())]
    GridFile(PathBuf),
    /// A value could not be written as JSON.
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    /// The arguments `open-loop` passes to `cosim` are refused.
    #[error("{0}")]
    Arguments(#[from] clap::Error),
    /// This executable's path is unknown (to find `hssv-synth` next to it).
    #[error("cannot locate this executable: {0}")]
    CurrentExe(#[source] std::io::Error),
    /// `hssv-synth` is not next to this executable.
    #[error(
        "{} is not built: run `cargo build --release -p hssv-synth` (or `cargo run --release -p hssv-synth -- ...`)",
        .0.display()
    )]
    SynthNotBuilt(PathBuf),
    /// `hssv-synth` failed (it printed why).
    #[error("{name} failed ({status})")]
    SynthFailed {
        name: String,
        status: std::process::ExitStatus,
    },
    /// A co-simulation ended before its stop time (the Debug form of the discarded step).
    #[error("the run stopped early: {0}")]
    RunStopped(String),
    /// A flight ended before its stop time (the discarded step).
    #[error("the flight stopped early: {0}")]
    FlightStopped(String),
    #[error(transparent)]
    Cosim(#[from] hssv::cosim::CosimError),
    #[error(transparent)]
    Results(#[from] hssv::results::ResultsError),
    #[error(transparent)]
    Plot(#[from] hssv::plot::PlotError),
    #[error(transparent)]
    Scenario(#[from] hssv::scenario::ScenarioError),
    #[error(transparent)]
    Flight(#[from] hssv::closed_loop::FlightError),
    #[error(transparent)]
    Campaign(#[from] hssv::campaign::CampaignError),
    #[error(transparent)]
    Plant(#[from] sixdof::PlantError),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> CliError + '_ {
    move |source| PathError::at(path)(source).into()
}

/// High-speed supercavitating vehicle: FMUs, co-simulation, trim and linearization.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Co-simulate FMI 2.0 co-simulation FMUs (ours or anyone's) with a fixed step.
    Cosim(CosimArgs),
    /// The benchmark's open-loop run: HssvLongitudinal.fmu from trim with a small vertical-velocity
    /// perturbation, through the in-repo master; writes results.csv and plot.png.
    OpenLoop(OpenLoopArgs),
    /// Fly a closed-loop scenario (plant + LPV controller FMUs through the in-repo master); writes
    /// results.csv, plot.png and metrics.json.
    Fly(FlyArgs),
    /// Fly a campaign (grid over V x sigma, Monte Carlo plants, maneuvers) on all cores; writes
    /// out/<name>/table.csv, schema.json, summary.json and plots. Shards, merge and replay too.
    Campaign(hssv::campaign::cli::CampaignArgs),
    /// Print the zero-incidence level trim of the 6-DOF plant at (V, sigma).
    Trim(PointArgs),
    /// Linearize the 6-DOF plant about its trim (memory frozen) and write the matrices as JSON.
    Linearize(LinearizeArgs),
    /// The LPV synthesis (`hssv synth --config synth/config/envelope.toml --out data/`): runs the
    /// `hssv-synth` binary of the synthesis crate beside this one, with these arguments (the solver
    /// lives in its own crate so that nothing shipped links it; `cargo build --release -p
    /// hssv-synth` builds it). `hssv synth --help` lists its options.
    #[command(disable_help_flag = true)]
    Synth {
        /// Arguments passed on to `hssv-synth`.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
}

/// Runs `hssv-synth` (beside this executable) with `args`; its exit status becomes ours.
fn synth(args: &[String]) -> Result<(), CliError> {
    let name = format!("hssv-synth{}", std::env::consts::EXE_SUFFIX);
    let exe = std::env::current_exe()
        .map_err(CliError::CurrentExe)?
        .with_file_name(&name);
    if !exe.exists() {
        return Err(CliError::SynthNotBuilt(exe));
    }
    let status = std::process::Command::new(&exe)
        .args(args)
        .status()
        .map_err(io(&exe))?;
    if status.success() {
        Ok(())
    } else {
        Err(CliError::SynthFailed { name, status })
    }
}

#[derive(clap::Args)]
struct OpenLoopArgs {
    /// The FMU to fly.
    #[arg(long, default_value = "target/fmu/HssvLongitudinal.fmu")]
    fmu: PathBuf,
    /// Output folder for results.csv and plot.png.
    #[arg(long, default_value = "out/longitudinal")]
    out: PathBuf,
    /// Start values or parameters, e.g. `--start w0=0.5` (repeatable).
    #[arg(long = "start", value_name = "NAME=VALUE")]
    start: Vec<String>,
    /// Stop time in seconds [default: the FMU's DefaultExperiment].
    #[arg(long)]
    stop_time: Option<f64>,
}

#[derive(clap::Args)]
struct FlyArgs {
    /// The scenario TOML file (see examples/scenarios/).
    scenario: PathBuf,
    /// The plant FMU.
    #[arg(long, default_value = "target/fmu/HssvPlant.fmu")]
    plant: PathBuf,
    /// The controller FMU.
    #[arg(long, default_value = "target/fmu/HssvLpvController.fmu")]
    controller: PathBuf,
    /// Output folder [default: out/<scenario name>].
    #[arg(long)]
    out: Option<PathBuf>,
    /// Which FMU log messages to print.
    #[arg(long, value_parser = hssv::cosim::cli::log_level_parser(), default_value = "warning")]
    log_level: hssv::cosim::LogLevel,
}

#[derive(clap::Args)]
struct PointArgs {
    /// Forward speed V (m/s).
    #[arg(long = "v", value_name = "M_PER_S", default_value_t = 75.0)]
    speed: f64,
    /// Cavitation number sigma (-).
    #[arg(long, default_value_t = 0.03)]
    sigma: f64,
    /// Plant parameters as JSON (any subset of the fields of PlantParams; others default).
    #[arg(long, value_name = "FILE.json")]
    params: Option<PathBuf>,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
}

#[derive(clap::Args)]
struct LinearizeArgs {
    #[command(flatten)]
    point: PointArgs,
    /// A grid instead of one point: JSON `{"V": [..], "sigma": [..]}` (tensor grid, row-major over
    /// V then sigma) or `[[V, sigma], ...]`.
    #[arg(long, value_name = "FILE.json")]
    grid: Option<PathBuf>,
    /// Write the JSON here instead of standard output.
    #[arg(long, short, value_name = "FILE.json")]
    output: Option<PathBuf>,
}

fn main() {
    let result = match Cli::parse().command {
        Command::Cosim(args) => run_cosim(args).map_err(CliError::from).and_then(|s| {
            if s.completed() {
                Ok(())
            } else {
                Err(CliError::RunStopped(format!("{:?}", s.discarded)))
            }
        }),
        Command::OpenLoop(args) => open_loop(args),
        Command::Fly(args) => fly(args),
        Command::Campaign(args) => hssv::campaign::cli::run(args).map_err(CliError::from),
        Command::Trim(args) => trim(args),
        Command::Linearize(args) => linearize(args),
        Command::Synth { args } => synth(&args),
    };
    if let Err(e) = result {
        eprintln!("error: {e}");
        std::process::exit(1);
    }
}

fn open_loop(args: OpenLoopArgs) -> Result<(), CliError> {
    use clap::FromArgMatches;
    std::fs::create_dir_all(&args.out).map_err(io(&args.out))?;
    let results = args.out.join("results.csv");
    let mut argv = vec![
        "cosim".to_string(),
        args.fmu.display().to_string(),
        "--output".into(),
        results.display().to_string(),
    ];
    if let Some(t) = args.stop_time {
        argv.extend(["--stop-time".into(), t.to_string()]);
    }
    for s in &args.start {
        argv.extend(["--start".into(), s.clone()]);
    }
    let cmd = <CosimArgs as clap::Args>::augment_args(clap::Command::new("cosim"));
    let matches = cmd.try_get_matches_from(&argv)?;
    let cosim = CosimArgs::from_arg_matches(&matches)?;
    let summary = run_cosim(cosim)?;
    let table = Table::read_csv(&results)?;
    let plot = args.out.join("plot.png");
    hssv::plot::plot(
        &table,
        "HssvLongitudinal: open loop from trim, w0 perturbed (in-repo master)",
        &hssv::fmus::longitudinal::HssvLongitudinal::plot_panels(),
        &plot,
    )?;
    let col = |n: &str| table.column(n).unwrap_or_default();
    let (t, f) = (col("time"), col("planing_force"));
    let contacts = f.windows(2).filter(|w| w[0] == 0.0 && w[1] != 0.0).count();
    let first = t.iter().zip(&f).find(|(_, f)| **f != 0.0).map(|(t, _)| *t);
    println!(
        "open loop: {} steps to t = {:.3} s, {:.0} ns per step in the master",
        summary.timing.steps,
        t.last().copied().unwrap_or(0.0),
        summary.timing.per_step_ns()
    );
    match first {
        Some(t0) => println!(
            "  first wall contact at t = {t0:.3} s, {contacts} contacts (tail-slap); max |theta| = {:.2} deg",
            col("theta")
                .iter()
                .fold(0.0f64, |m, x| m.max(x.abs()))
                .to_degrees()
        ),
        None => println!("  the transom stayed inside the cavity"),
    }
    println!("  wrote {} and {}", results.display(), plot.display());
    if !summary.completed() {
        return Err(CliError::RunStopped(format!("{:?}", summary.discarded)));
    }
    Ok(())
}

fn fly(args: FlyArgs) -> Result<(), CliError> {
    use hssv::closed_loop;
    let scenario = hssv::scenario::Scenario::load(&args.scenario)?;
    let stem = args
        .scenario
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let out = args.out.unwrap_or_else(|| PathBuf::from("out").join(&stem));
    std::fs::create_dir_all(&out).map_err(io(&out))?;
    let flight = closed_loop::fly(&scenario, &args.plant, &args.controller, args.log_level)?;
    let results = out.join("results.csv");
    flight.table.write_csv(&results)?;
    let plot = out.join("plot.png");
    let title = if scenario.description.is_empty() {
        stem.clone()
    } else {
        scenario.description.clone()
    };
    closed_loop::plot(&flight.table, &title, &plot)?;
    let m = closed_loop::metrics(&flight.table)?;
    let metrics = out.join("metrics.json");
    std::fs::write(&metrics, serde_json::to_string_pretty(&m)?).map_err(io(&metrics))?;
    println!(
        "{stem}: {} steps, {:.1} us per step (plant + controller + master)",
        flight.table.rows.len() - 1,
        flight.ns_per_step / 1e3
    );
    for s in &m.steps {
        println!(
            "  {} step {:+.3} rad/s at {:.2}-{:.2} s: rise {}, overshoot {:.1} %, steady-state error {:.1} %, end error {:.1} %, cross-coupling {:.1} % (at the end {:.1} %)",
            s.reference,
            s.amplitude,
            s.t_start,
            s.t_end,
            s.rise_time
                .map_or("not reached".to_string(), |r| format!("{:.3} s", r)),
            100.0 * s.overshoot,
            100.0 * s.steady_state_error,
            100.0 * s.end_error,
            100.0 * s.cross_coupling,
            100.0 * s.cross_end
        );
    }
    let peak = m
        .peak_actuator
        .iter()
        .map(|(c, p)| format!("{c} {:.3}", p))
        .collect::<Vec<_>>()
        .join(", ");
    println!("  peak actuator use [rad]: {peak}");
    println!("  time in planing: {:.3} s", m.time_in_planing);
    println!(
        "  longest at a deflection limit: {:.3} s{}; {}",
        m.longest_at_limit,
        m.longest_at_limit_channel
            .as_ref()
            .map_or(String::new(), |c| format!(" ({c})")),
        if m.stable {
            "stable"
        } else {
            "not stable (rates unbounded or error growing)"
        }
    );
    println!(
        "  wrote {}, {} and metrics.json",
        results.display(),
        plot.display()
    );
    match flight.discarded {
        Some(d) => Err(CliError::FlightStopped(d)),
        None => Ok(()),
    }
}

fn load_params(path: Option<&Path>) -> Result<PlantParams, CliError> {
    match path {
        None => Ok(PlantParams::default()),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(io(p))?;
            serde_json::from_str(&text).map_err(|source| CliError::JsonFile {
                path: p.to_path_buf(),
                source,
            })
        }
    }
}

fn trim(args: PointArgs) -> Result<(), CliError> {
    let params = load_params(args.params.as_deref())?;
    let lin = sixdof::linearize(&params, args.speed, args.sigma)?;
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "V": lin.speed, "sigma": lin.sigma, "trim": lin.trim
            }))?
        );
    } else {
        let tr = sixdof::trim(&params, args.speed, args.sigma)?;
        println!(
            "zero-incidence level trim at V = {} m/s, sigma = {}",
            args.speed, args.sigma
        );
        let i = &tr.inputs;
        println!("  delta_c_pitch = {:+.6} rad", i.delta_c_pitch);
        println!(
            "  delta_f1 = -delta_f3 = {:+.6} rad (elevator)",
            i.delta_f[0]
        );
        println!("  thrust = {:.3} N (axial drag)", i.thrust);
        println!("  fin immersion = {:.4}", tr.fin_immersion);
        println!("  residual = {:.1e}", tr.residual);
    }
    Ok(())
}

fn grid_points(path: &Path) -> Result<Vec<(f64, f64)>, CliError> {
    let text = std::fs::read_to_string(path).map_err(io(path))?;
    let value: serde_json::Value =
        serde_json::from_str(&text).map_err(|source| CliError::JsonFile {
            path: path.to_path_buf(),
            source,
        })?;
    let nums = |v: &serde_json::Value| -> Option<Vec<f64>> {
        v.as_array()?.iter().map(|x| x.as_f64()).collect()
    };
    if let (Some(vs), Some(ss)) = (
        value.get("V").and_then(nums),
        value.get("sigma").and_then(nums),
    ) {
        return Ok(vs
            .iter()
            .flat_map(|&v| ss.iter().map(move |&s| (v, s)))
            .collect());
    }
    value
        .as_array()
        .and_then(|a| {
            a.iter()
                .map(|p| nums(p).filter(|p| p.len() == 2).map(|p| (p[0], p[1])))
                .collect::<Option<Vec<_>>>()
        })
        .ok_or_else(|| CliError::GridFile(path.to_path_buf()))
}

fn linearize(args: LinearizeArgs) -> Result<(), CliError> {
    let params = load_params(args.point.params.as_deref())?;
    let json = match &args.grid {
        Some(g) => {
            let points = grid_points(g)?;
            let lins = sixdof::linearize_grid(&params, &points)?;
            serde_json::to_string(&lins)?
        }
        None => sixdof::linearize(&params, args.point.speed, args.point.sigma)?.to_json(),
    };
    match &args.output {
        Some(p) => std::fs::write(p, json + "\n").map_err(io(p)),
        None => {
            println!("{json}");
            Ok(())
        }
    }
}
