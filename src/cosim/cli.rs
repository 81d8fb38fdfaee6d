//! `hssv cosim`: run one or more FMI 2.0 co-simulation FMUs and write their outputs to CSV.

use std::path::PathBuf;

use clap::builder::{EnumValueParser, TypedValueParser};

use super::error::{CosimError, Result};
use super::input::InputTable;
use super::instance::InstanceOptions;
use super::loader::Fmu;
use super::log::LogLevel;
use super::master::{Connection, ConnectionError, Discarded, Experiment, Master, Order, Timing};

/// Co-simulate FMI 2.0 co-simulation FMUs (ours or anyone's) with a fixed communication step.
///
/// Each FMU becomes an instance. With several FMUs, every input is connected to the output of
/// the same name in another instance (unless --no-auto-connect), plus any --connect. All
/// outputs are written to a CSV file, time first, in fmpy's column layout (names are prefixed
/// with `instance.` when there is more than one FMU).
///
/// Example: hssv cosim plant=target/fmu/HssvPlant.fmu controller=target/fmu/HssvLpvController.fmu
/// --stop-time 2.5 --step 0.001 --input refs.csv --output results.csv
#[derive(Debug, Clone, clap::Args)]
pub struct CosimArgs {
    /// The FMUs, each a `.fmu` archive or an unpacked FMU folder, optionally named with
    /// `NAME=`. Without a name an instance is called by its modelIdentifier. The instances step
    /// in this order.
    #[arg(required = true, value_name = "[NAME=]FMU")]
    pub fmus: Vec<String>,

    /// Start time in seconds [default: the first FMU's DefaultExperiment startTime, else 0].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub start_time: Option<f64>,

    /// Stop time in seconds [default: the first DefaultExperiment stopTime found, else 1].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub stop_time: Option<f64>,

    /// Communication step in seconds, also the output interval [default: the first
    /// DefaultExperiment stepSize found, else (stop - start) / 500, as fmpy does].
    #[arg(long, value_name = "SECONDS", allow_negative_numbers = true)]
    pub step: Option<f64>,

    /// Set a start value or parameter before initialization, e.g. `--start plant.V0=80` (the
    /// `instance.` prefix may be left out with a single FMU). Repeatable.
    #[arg(long = "start", value_name = "NAME=VALUE")]
    pub starts: Vec<String>,

    /// Feed inputs from a CSV file: a header row, time first, then one column per input,
    /// named `name` (every unconnected input of that name) or `instance.name`. Real inputs
    /// are interpolated linearly, set at the start of each step and held during it.
    #[arg(long, value_name = "FILE.csv")]
    pub input: Option<PathBuf>,

    /// Connect an output to an input, e.g. `--connect plant.q=controller.q_meas`
    /// (`a.x->b.y` works too; the direction follows the variables' causality). Repeatable.
    #[arg(long = "connect", value_name = "A.X=B.Y")]
    pub connections: Vec<String>,

    /// Do not connect inputs to equally named outputs automatically; use only --connect.
    #[arg(long)]
    pub no_auto_connect: bool,

    /// Stepping order: `gauss-seidel` steps the FMUs one after another in the order given, each
    /// seeing the outputs its predecessors just computed; `jacobi` steps all from the previous
    /// step's values, so every connection is one step late and connected inputs are 0 during
    /// the first step (like fmpy's SSP master); `jacobi-init` is Jacobi with the connected inputs
    /// set from the initial outputs instead (like libcosim and Ecos).
    #[arg(long, value_parser = order_parser(), default_value = "gauss-seidel")]
    pub order: Order,

    /// Where to write the results.
    #[arg(long, short, value_name = "FILE.csv", default_value = "results.csv")]
    pub output: PathBuf,

    /// Which FMU log messages to print (all are kept for error reports); `debug` also turns
    /// the FMUs' own debug logging on.
    #[arg(long, value_parser = log_level_parser(), default_value = "warning")]
    pub log_level: LogLevel,
}

/// The command-line names of [`Order`], with the help of each. They are here, not derived on the
/// master's type, so that what the FMU adapters use (`HssvManeuver` reads a scenario, which names
/// an order) names no command-line parser. The conversions both ways are exhaustive matches, so a
/// variant added to either enum fails to build until the other has it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum OrderArg {
    /// One instance after the other, in the order given; links within a step are immediate.
    GaussSeidel,
    /// All instances step in parallel from the previous step's values; links one step late.
    Jacobi,
    /// Jacobi, but the links are set from the initial outputs during initialization and hold
    /// those values in the first step (libcosim's and Ecos's fixed-step order), not 0.
    JacobiInit,
}

impl From<OrderArg> for Order {
    fn from(o: OrderArg) -> Order {
        match o {
            OrderArg::GaussSeidel => Order::GaussSeidel,
            OrderArg::Jacobi => Order::Jacobi,
            OrderArg::JacobiInit => Order::JacobiInit,
        }
    }
}

impl From<Order> for OrderArg {
    fn from(o: Order) -> OrderArg {
        match o {
            Order::GaussSeidel => OrderArg::GaussSeidel,
            Order::Jacobi => OrderArg::Jacobi,
            Order::JacobiInit => OrderArg::JacobiInit,
        }
    }
}

/// The command-line names of [`LogLevel`], with the help of each (see [`OrderArg`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum LogLevelArg {
    /// Print nothing.
    Off,
    /// Print messages logged with status Error or Fatal.
    Error,
    /// Also print Warning and Discard messages (the default).
    Warning,
    /// Print every message the FMU logs.
    Info,
    /// Like `info`, and also switch the FMU's own debug logging on (`loggingOn`,
    /// `fmi2SetDebugLogging` for all categories).
    Debug,
}

impl From<LogLevelArg> for LogLevel {
    fn from(l: LogLevelArg) -> LogLevel {
        match l {
            LogLevelArg::Off => LogLevel::Off,
            LogLevelArg::Error => LogLevel::Error,
            LogLevelArg::Warning => LogLevel::Warning,
            LogLevelArg::Info => LogLevel::Info,
            LogLevelArg::Debug => LogLevel::Debug,
        }
    }
}

impl From<LogLevel> for LogLevelArg {
    fn from(l: LogLevel) -> LogLevelArg {
        match l {
            LogLevel::Off => LogLevelArg::Off,
            LogLevel::Error => LogLevelArg::Error,
            LogLevel::Warning => LogLevelArg::Warning,
            LogLevel::Info => LogLevelArg::Info,
            LogLevel::Debug => LogLevelArg::Debug,
        }
    }
}

/// The parser of an [`Order`] argument (`#[arg(value_parser = order_parser())]`): the names
/// `gauss-seidel`, `jacobi` and `jacobi-init`, listed with their help.
pub fn order_parser() -> impl TypedValueParser<Value = Order> {
    EnumValueParser::<OrderArg>::new().map(Order::from)
}

/// The parser of a [`LogLevel`] argument (`#[arg(value_parser = log_level_parser())]`): the names
/// `off`, `error`, `warning`, `info` and `debug`, listed with their help.
pub fn log_level_parser() -> impl TypedValueParser<Value = LogLevel> {
    EnumValueParser::<LogLevelArg>::new().map(LogLevel::from)
}

/// What a `hssv cosim` run did.
#[derive(Debug, Clone, PartialEq)]
pub struct CosimSummary {
    /// The CSV written.
    pub output: PathBuf,
    /// Rows written (initial point included).
    pub rows: usize,
    /// The connections used (explicit and automatic).
    pub connections: Vec<Connection>,
    /// Set if a step was discarded and the run stopped early.
    pub discarded: Option<Discarded>,
    /// Timing of the stepping loop.
    pub timing: Timing,
    /// The experiment actually run.
    pub experiment: Experiment,
}

impl CosimSummary {
    /// Whether the run reached the stop time (no step was discarded). A caller may want a
    /// non-zero exit status otherwise; the results up to the discard are written either way.
    pub fn completed(&self) -> bool {
        self.discarded.is_none()
    }
}

/// Splits `NAME=PATH`; a bare path (or an existing file containing `=`) has no name.
fn split_name(arg: &str) -> (Option<&str>, &str) {
    match arg.split_once('=') {
        Some((name, path))
            if !name.is_empty() && !name.contains('/') && !std::path::Path::new(arg).exists() =>
        {
            (Some(name), path)
        }
        _ => (None, arg),
    }
}

/// Runs `hssv cosim`.
pub fn run(args: CosimArgs) -> Result<CosimSummary> {
    let options = InstanceOptions {
        visible: false,
        logging_on: false,
        log_level: args.log_level,
    };
    let mut instances = Vec::new();
    let mut fmus = Vec::new();
    for arg in &args.fmus {
        let (name, path) = split_name(arg);
        let fmu = Fmu::load(path)?;
        let name = name.map(str::to_string).unwrap_or_else(|| {
            fmu.model_description()
                .co_simulation
                .model_identifier
                .clone()
        });
        if instances.iter().any(|(n, _): &(String, Fmu)| *n == name) {
            return Err(CosimError::Config(format!(
                "two FMUs would both be called '{name}'; name them, e.g. a={path} b=…"
            )));
        }
        fmus.push(fmu.clone());
        instances.push((name, fmu));
    }
    let instances = instances
        .iter()
        .map(|(name, fmu)| fmu.instantiate(name, &options))
        .collect::<Result<Vec<_>>>()?;
    let mut master = Master::new(instances)?;

    let mut connections = Vec::new();
    for text in &args.connections {
        let c: Connection = text
            .parse()
            .map_err(|e: ConnectionError| CosimError::Config(e.to_string()))?;
        master.connect(&c)?;
        connections.push(c);
    }
    if let Some(path) = &args.input {
        master.set_inputs(InputTable::from_csv(path)?)?;
    }
    if !args.no_auto_connect && fmus.len() > 1 {
        connections.extend(master.connect_by_name()?);
    }
    for text in &args.starts {
        let (name, value) = text.split_once('=').ok_or_else(|| {
            CosimError::Config(format!("--start '{text}' is not of the form name=value"))
        })?;
        master.set_start(name.trim(), value)?;
    }

    let defaults = |f: fn(&super::model_description::DefaultExperiment) -> Option<f64>| {
        fmus.iter()
            .find_map(|fmu| f(&fmu.model_description().default_experiment))
    };
    let start_time = args
        .start_time
        .or_else(|| fmus[0].model_description().default_experiment.start_time)
        .unwrap_or(0.0);
    let stop_time = args
        .stop_time
        .or_else(|| defaults(|d| d.stop_time))
        .unwrap_or(1.0);
    let step = args
        .step
        .or_else(|| defaults(|d| d.step_size))
        .unwrap_or((stop_time - start_time) / 500.0);
    let experiment = Experiment {
        start_time,
        stop_time,
        step,
        order: args.order,
        tolerance: None,
    };
    let result = master.run(&experiment)?;
    result.recording.write_csv(&args.output)?;

    let rows = result.recording.rows();
    if args.log_level != LogLevel::Off {
        for c in &connections {
            eprintln!(
                "connected {}.{} -> {}.{}",
                c.from.instance, c.from.variable, c.to.instance, c.to.variable
            );
        }
        if let Some(d) = &result.discarded {
            eprintln!(
                "warning: '{}' discarded the step from t = {}{}; the run stopped there",
                d.instance,
                d.step_start,
                d.last_successful_time
                    .map(|t| format!(" (last successful time {t})"))
                    .unwrap_or_default()
            );
        }
        eprintln!(
            "wrote {} ({rows} rows × {} columns); {} steps, {:.0} ns/step, of which the master's own overhead {:.0} ns/step",
            args.output.display(),
            result.recording.columns.len(),
            result.timing.steps,
            result.timing.per_step_ns(),
            result.timing.overhead_per_step_ns()
        );
    }
    Ok(CosimSummary {
        output: args.output,
        rows,
        connections,
        discarded: result.discarded,
        timing: result.timing,
        experiment,
    })
}
