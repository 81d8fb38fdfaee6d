//! The packager's error: what failed while building, checking or zipping an FMU or SSP.

use hssv::fmi2::BaseType;
use std::path::Path;

/// Why `fmu-build` stopped. The Display text is what it prints after `fmu-build: `.
#[derive(Debug, thiserror::Error)]
pub enum PackError {
    /// An unknown command-line argument.
    #[error(
        "unknown argument {0}\nusage: cargo run --release -p fmu-build [-- --update-references]"
    )]
    Usage(String),
    /// The workspace root (the parent of the crate's directory) does not exist.
    #[error("no workspace root")]
    NoRoot,
    /// `cargo` could not be started.
    #[error("running {command}: {source}")]
    Cargo {
        /// The cargo executable.
        command: String,
        /// Why it did not start.
        #[source]
        source: std::io::Error,
    },
    /// `cargo build` of the FMU libraries failed (its output says why).
    #[error("cargo build of the FMU libraries failed")]
    BuildFailed,
    /// A file or directory could not be read or written.
    #[error(transparent)]
    Io(#[from] hssv::error::PathError),
    /// An archive entry could not be written.
    #[error("{entry}: {source}")]
    Zip {
        /// The entry (or the archive, when finishing it).
        entry: String,
        /// What the zip writer said.
        #[source]
        source: zip::result::ZipError,
    },
    /// An SSP component has no parameter or input of that name.
    #[error("{component}: {variable} is neither a parameter nor an input")]
    UnknownVariable {
        /// The component.
        component: String,
        /// The variable.
        variable: String,
    },
    /// An SSP start value of the wrong type.
    #[error("{component}.{variable} is {ty:?}, the value {value} is not")]
    WrongType {
        /// The component.
        component: String,
        /// The variable.
        variable: String,
        /// Its type.
        ty: BaseType,
        /// The value, as written in the SSP builder (`Real(1.0)`, ...).
        value: String,
    },
    /// An input the connect-by-name rule cannot resolve.
    #[error("input {component}.{input} is offered by several components ({})", sources.join(", "))]
    AmbiguousInput {
        /// The component of the input.
        component: String,
        /// The input.
        input: String,
        /// The components offering an output of that name and type.
        sources: Vec<String>,
    },
    /// The maneuver's scenario file is refused.
    #[error(transparent)]
    Scenario(#[from] hssv::scenario::ScenarioError),
    /// A reference result could not be written, or a plot of it drawn.
    #[error(transparent)]
    Results(#[from] hssv::results::ResultsError),
    /// The result plot could not be drawn.
    #[error(transparent)]
    Plot(#[from] hssv::plot::PlotError),
    /// The checked-in reference result cannot be read.
    #[error("{source} (generate it with --update-references)")]
    Reference {
        /// Why.
        #[source]
        source: hssv::results::ResultsError,
    },
    /// The native run of a DefaultExperiment failed.
    #[error(transparent)]
    Native(#[from] hssv::fmi2::native::NativeError),
    /// The controller FMU does not load the shipped data file.
    #[error("{id}: {data} refused: {source}")]
    ControllerData {
        /// The model identifier.
        id: &'static str,
        /// The data file, relative to the workspace root.
        data: &'static str,
        /// Why.
        #[source]
        source: hssv::fmi2::ModelError,
    },
    /// The controller's DefaultExperiment over the shipped data fails.
    #[error("{id}: the DefaultExperiment over {data} failed: {source}")]
    ControllerRun {
        /// The model identifier.
        id: &'static str,
        /// The data file, relative to the workspace root.
        data: &'static str,
        /// Why.
        #[source]
        source: hssv::fmi2::native::NativeError,
    },
    /// A package cannot be made: the variable table, the shipped scenario or an SSP start value
    /// refused (the message names the FMU or file).
    #[error("{0}")]
    Package(String),
}

impl PackError {
    /// An I/O error on `path`.
    pub fn io(path: &Path, source: std::io::Error) -> PackError {
        hssv::error::PathError::at(path)(source).into()
    }
}
