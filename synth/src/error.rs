//! The error of the synthesis crate's design API ([`crate::design`]): loading a config, building
//! the plant grid, the synthesis and the controller data file.

use hssv::lpv::data::DataError;

/// What went wrong in a design. The Display text is the message the CLI prints.
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// The TOML config does not parse.
    #[error("{0}")]
    ConfigParse(#[from] toml::de::Error),
    /// A config setting is invalid.
    #[error("{message}")]
    Config {
        /// The setting, as its TOML key (e.g. `scheduling.relax_outside_envelope`).
        key: &'static str,
        /// What is wrong, naming the setting and its value.
        message: String,
    },
    /// The vehicle model cannot be trimmed, linearized or evaluated where the design needs it.
    #[error("{0}")]
    Plant(String),
    /// A linearization lacks a state, input or output the design model reads.
    #[error("no {kind} {name}")]
    NoVariable {
        /// `state`, `input` or `output`.
        kind: &'static str,
        /// Its name.
        name: String,
    },
    /// A file could not be read (the message is the I/O error's; callers add the path).
    #[error("{}", .0.source)]
    Io(#[from] hssv::error::PathError),
    /// A controller data file (the baseline read, or the one written) is invalid.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The baseline controller does not fit the design.
    #[error("{0}")]
    Baseline(String),
    /// The LMI synthesis, its certificate or the controller reconstruction failed.
    #[error(transparent)]
    Algorithm(#[from] AlgorithmError),
}

/// Why an algorithm module failed: the LMI solver ([`crate::lmi`]), the output- and
/// state-feedback syntheses ([`crate::lpvsyn`], [`crate::lpvsf`]), the controller reconstruction
/// and gains, the state readout ([`crate::design::state_readout`]), the pointwise designs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AlgorithmError {
    /// The SDP solver refused its settings or the problem.
    #[error("clarabel {stage}: {message}")]
    Solver {
        /// `settings` or `setup`.
        stage: &'static str,
        /// What clarabel said.
        message: String,
    },
    /// D12 (column rank nu) or D21 (row rank ny) is rank deficient.
    #[error("{matrix} has not full {kind} rank {rank}: singular values {values}")]
    Rank {
        /// `D12` or `D21`.
        matrix: &'static str,
        /// `column` or `row`.
        kind: &'static str,
        /// The rank it needs.
        rank: usize,
        /// Its singular values.
        values: String,
    },
    /// A factor of the normalization is singular (`R12`, `R21`).
    #[error("{0} singular")]
    Singular(&'static str),
    /// A matrix the reconstruction inverts is singular.
    #[error("reconstruction: {0} is singular")]
    Reconstruction(&'static str),
    /// A matrix the state-feedback gain inverts is singular.
    #[error("gain: {0} is singular")]
    Gain(&'static str),
    /// A Lyapunov basis depends on a parameter whose rate is unbounded.
    #[error("basis depends on parameter {0} with an infinite rate bound")]
    InfiniteRateBound(usize),
    /// The returned stage fails the a-posteriori eigenvalue check of its LMIs.
    #[error(
        "a-posteriori LMI check failed (status {status}): worst eigenvalue {eig:.3e} ({normalized:.3e} normalized) in {lmi}"
    )]
    CheckFailed {
        /// The solver status of the stage.
        status: String,
        /// The worst eigenvalue.
        eig: f64,
        /// The worst eigenvalue, normalized.
        normalized: f64,
        /// The LMI where it is.
        lmi: String,
    },
    /// A plant with a direct feedthrough from the controls to the measurements.
    #[error("D22 must be zero (docs/synthesis.md 1.1 item 1)")]
    D22,
    /// The plant at a grid point is refused.
    #[error("grid point {point}: {source}")]
    GridPoint {
        /// The grid point.
        point: usize,
        /// Why.
        #[source]
        source: Box<AlgorithmError>,
    },
    /// The state readout needs `weights.incidence`.
    #[error("lyapunov.feedback = \"state\" needs the incidence estimate (weights.incidence)")]
    NeedsIncidence,
    /// The measurements do not determine the rate-loop states.
    #[error("state readout: {0}")]
    Readout(&'static str),
    /// A pointwise check over no point.
    #[error("no points to check")]
    NoPoints,
    /// The state-feedback design at a grid point failed.
    #[error("pointwise design at {rho:?}: {source}")]
    Pointwise {
        /// The grid point.
        rho: Vec<f64>,
        /// Why.
        #[source]
        source: Box<AlgorithmError>,
    },
}

impl SynthError {
    /// An invalid setting `key`.
    pub fn config(key: &'static str, message: impl Into<String>) -> SynthError {
        SynthError::Config {
            key,
            message: message.into(),
        }
    }
}
