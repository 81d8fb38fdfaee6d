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
    /// A file could not be read.
    #[error("{source}")]
    Io {
        /// The file.
        path: std::path::PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A controller data file (the baseline read, or the one written) is invalid.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The baseline controller does not fit the design.
    #[error("{0}")]
    Baseline(String),
    /// The LMI synthesis, its certificate or the controller reconstruction failed (the algorithm
    /// modules [`crate::lpvsyn`], [`crate::lpvsf`], [`crate::lmi`] report their failures as text).
    #[error("{0}")]
    Synthesis(String),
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

/// The algorithm modules' text errors, met at the design boundary.
impl From<String> for SynthError {
    fn from(message: String) -> SynthError {
        SynthError::Synthesis(message)
    }
}

/// For callers that carry errors as text (the synthesis benchmark).
impl From<SynthError> for String {
    fn from(e: SynthError) -> String {
        e.to_string()
    }
}
