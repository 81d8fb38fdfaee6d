//! The campaign's error: a campaign file refused, a flight that cannot start, a run, a table or a
//! merge that fails, and what `hssv campaign` adds (its arguments and files).
//!
//! A flight's failure is not an error of the run: it is a row (`failed_start` or `failed`) whose
//! `reason` cell is the Display text of the error ([`CampaignError`] for a failed start,
//! [`FlightError`] for a failed flight).

use crate::closed_loop::FlightError;
use crate::cosim::CosimError;
use crate::error::PathError;
use crate::lpv::DataError;
use crate::plot::PlotError;
use crate::results::ResultsError;
use crate::scenario::ScenarioError;
use crate::vehicle::sixdof::PlantError;
use std::path::PathBuf;

/// Why [`super::Axis::values`] refuses an axis of `[grid]`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AxisError {
    /// A list that is empty or has a non-finite value.
    #[error("an axis list must be non-empty and finite")]
    List,
    /// A range with `to < from`, a step that is not positive, or a non-finite bound.
    #[error("range from {from} to {to} step {step}: need from <= to and step > 0")]
    Range {
        /// The first value.
        from: f64,
        /// The last value.
        to: f64,
        /// The step.
        step: f64,
    },
    /// A range of more than 100000 values.
    #[error("more than 100000 values on one axis")]
    TooMany,
}

/// Why the Sobol generator ([`super::sampling::sobol`]) refuses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub enum SamplingError {
    /// More dimensions than the generator has direction numbers for.
    #[error("the Sobol generator has direction numbers for at most {max} dimensions, not {dim}")]
    Dimensions {
        /// Dimensions asked for.
        dim: usize,
        /// [`super::sampling::SOBOL_MAX_DIM`].
        max: usize,
    },
    /// More points than the generator's bits give.
    #[error("at most 2^{bits} Sobol points")]
    Points {
        /// The bits of the generator.
        bits: usize,
    },
}

/// What went wrong in a campaign. The Display text is what `hssv campaign` prints after
/// `error: `, and, for a flight that cannot start, its row's `reason`.
#[derive(Debug, thiserror::Error)]
pub enum CampaignError {
    /// A file or folder could not be read or written.
    #[error(transparent)]
    Io(#[from] PathError),
    /// The campaign file is not UTF-8 text.
    #[error("{}: {source}", path.display())]
    NotUtf8 {
        /// The campaign file.
        path: PathBuf,
        /// Where the text stops being UTF-8.
        #[source]
        source: std::string::FromUtf8Error,
    },
    /// The campaign file at `path` is refused.
    #[error("{}: {source}", path.display())]
    InFile {
        /// The campaign file.
        path: PathBuf,
        /// Why.
        #[source]
        source: Box<CampaignError>,
    },
    /// The text is not a campaign (TOML syntax, unknown or mistyped fields). Boxed, as are the
    /// other large sources, to keep the error small.
    #[error("{0}")]
    Toml(Box<toml::de::Error>),
    /// A setting is out of range, missing or not allowed there.
    #[error("{message}")]
    Invalid {
        /// The setting, as its TOML key (`name`, `flight`, `plant.V0`, `points`, `steps`,
        /// `maneuvers`, `monte_carlo`, `monte_carlo.parameters.<name>`).
        field: String,
        /// What is wrong, naming the setting and its value.
        message: String,
    },
    /// An axis of `[grid]` is refused.
    #[error("{field}: {source}")]
    Axis {
        /// `grid.V` or `grid.sigma`.
        field: &'static str,
        /// Why.
        #[source]
        source: AxisError,
    },
    /// `grid.flyable_only`: the flyable envelope cannot be computed.
    #[error("grid.flyable_only: {0}")]
    Envelope(#[source] PlantError),
    /// A plant parameter given something other than a number.
    #[error("plant parameter {name} = {value}: expected a number")]
    NotANumber {
        /// The FMU parameter name.
        name: String,
        /// The TOML value given.
        value: String,
    },
    /// A plant parameter a campaign does not set.
    #[error(
        "plant parameter {0}: a campaign sets only rho, g, L, R, R_n, span, chord, density_ratio, \
         calibration_sigma, mass_scale, inertia_scale, C_x0, fin_effectiveness, planing_coefficient, \
         tau_act, delta_max, memory_effect, internal_step (the ones the trim knows)"
    )]
    UnknownParameter(String),
    /// A scenario file of `[[scenarios]]` is refused.
    #[error(transparent)]
    Scenario(Box<ScenarioError>),
    /// The Monte Carlo design cannot be sampled.
    #[error(transparent)]
    Sampling(#[from] SamplingError),
    /// A flight's plant parameters are out of the plant's domain (a failed start).
    #[error("{}: {}", .0.quantity, .0.message)]
    PlantParams(#[source] PlantError),
    /// A flight's point has no trim (a failed start).
    #[error("no trim: {}", no_trim(.0))]
    NoTrim(#[source] PlantError),
    /// A flight's trim needs more than the position limit (a failed start).
    #[error(
        "the trim needs {authority:.3} x delta_max (delta_max = {delta_max} rad): no equilibrium to start from"
    )]
    TrimAuthority {
        /// Largest |trim deflection| / delta_max.
        authority: f64,
        /// The position limit (rad).
        delta_max: f64,
    },
    /// A flight number beyond the campaign.
    #[error("flight {index} does not exist (the campaign has {flights})")]
    NoFlight {
        /// The flight asked for.
        index: usize,
        /// Flights of the campaign.
        flights: usize,
    },
    /// The FMUs could not be loaded.
    #[error(transparent)]
    Cosim(#[from] CosimError),
    /// A replayed flight could not be flown or measured.
    #[error(transparent)]
    Flight(Box<FlightError>),
    /// The progress bar's template is refused (a bug).
    #[error("{0}")]
    Progress(#[from] indicatif::style::TemplateError),
    /// A table could not be written or read as CSV.
    #[error("{0}")]
    Csv(#[from] csv::Error),
    /// The CSV writer could not hand back the table's text.
    #[error("{0}")]
    TableText(String),
    /// A row of a table has not one cell per column.
    #[error("flight {index}: {cells} cells for {columns} columns")]
    RowLength {
        /// The flight.
        index: usize,
        /// Its cells.
        cells: usize,
        /// The table's columns.
        columns: usize,
    },
    /// A shard table (1-based) does not parse.
    #[error("shard table {shard}: {source}")]
    Shard {
        /// The shard table, counted from 1.
        shard: usize,
        /// Why.
        #[source]
        source: Box<CampaignError>,
    },
    /// A shard table has other columns than the campaign's.
    #[error("shard table {0}: its columns are not this campaign's (another campaign file?)")]
    ShardColumns(usize),
    /// A shard table's flight cell is not a number.
    #[error("shard table {shard}: bad flight number '{value}'")]
    ShardFlightNumber {
        /// The shard table, counted from 1.
        shard: usize,
        /// The cell.
        value: String,
    },
    /// A flight is in more than one shard table.
    #[error("flight {0} appears in two shards")]
    DuplicateFlight(usize),
    /// A flight is in no shard table.
    #[error("flight {0} is missing from the shards")]
    MissingFlight(usize),
    /// The shard tables hold fewer flights than the campaign (the last ones missing).
    #[error(
        "the shards hold {held} flights, the campaign has {flights} (flights {held}..{} missing)",
        .flights - 1
    )]
    MissingFlights {
        /// Flights in the shard tables.
        held: usize,
        /// Flights of the campaign.
        flights: usize,
    },
    /// `--shard` is not `I/N` with 1 <= I <= N.
    #[error("--shard {0}: expected I/N with 1 <= I <= N")]
    ShardArgument(String),
    /// A controller data file of `--controller-data` or `--spread-onto` is refused.
    #[error("{}: {source}", path.display())]
    ControllerData {
        /// The data file.
        path: PathBuf,
        /// Why.
        #[source]
        source: DataError,
    },
    /// `--spread-onto`: the dynamics cannot be spread onto that controller.
    #[error("--spread-onto {}: {source}", path.display())]
    SpreadOnto {
        /// The LPV data file.
        path: PathBuf,
        /// Why.
        #[source]
        source: DataError,
    },
    /// The controller data could not be serialized.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The controller FMU could not be unpacked.
    #[error("{}: {source}", path.display())]
    Zip {
        /// The FMU.
        path: PathBuf,
        /// What the zip reader said.
        #[source]
        source: zip::result::ZipError,
    },
    /// The temporary folder for the unpacked controller could not be made.
    #[error("temporary folder: {0}")]
    TempDir(#[source] std::io::Error),
    /// `--merge` found no shard table.
    #[error("--merge: no shard tables found")]
    NoShardTables,
    /// The run of a shard was stopped (Ctrl-C) before every flight finished.
    #[error("stopped before the shard was complete (its table holds the flights that finished)")]
    ShardStopped,
    /// The run was stopped (Ctrl-C) before every flight finished.
    #[error("stopped: {written} of {flights} flights written (summary.json says complete: false)")]
    Stopped {
        /// Flights written.
        written: usize,
        /// Flights of the campaign.
        flights: usize,
    },
    /// A replayed flight's results could not be written.
    #[error(transparent)]
    Results(#[from] ResultsError),
    /// A plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// The metrics could not be written as JSON.
    #[error("{0}")]
    Json(#[from] serde_json::Error),
}

impl From<toml::de::Error> for CampaignError {
    fn from(e: toml::de::Error) -> CampaignError {
        CampaignError::Toml(Box::new(e))
    }
}

impl From<ScenarioError> for CampaignError {
    fn from(e: ScenarioError) -> CampaignError {
        CampaignError::Scenario(Box::new(e))
    }
}

impl From<FlightError> for CampaignError {
    fn from(e: FlightError) -> CampaignError {
        CampaignError::Flight(Box::new(e))
    }
}

/// The trim's message, prefixed with its quantity unless it starts with it.
fn no_trim(e: &PlantError) -> String {
    if e.message.starts_with(&e.quantity) {
        e.message.clone()
    } else {
        format!("{}: {}", e.quantity, e.message)
    }
}

impl CampaignError {
    /// An invalid setting `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> CampaignError {
        CampaignError::Invalid {
            field: field.into(),
            message: message.into(),
        }
    }
}
