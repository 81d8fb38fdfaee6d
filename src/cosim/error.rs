//! The master's error type and the FMI status.

use std::fmt;
use std::path::PathBuf;

use super::ffi::RawStatus;
use super::log::LogMessage;
use super::model_description::VarType;

/// `fmi2Status` as returned by an FMU (unknown values are kept, not transmuted).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// `fmi2OK`.
    Ok,
    /// `fmi2Warning`: the call succeeded, but look at the log.
    Warning,
    /// `fmi2Discard`: the call (typically doStep) was not, or not fully, carried out.
    Discard,
    /// `fmi2Error`: the instance is unusable.
    Error,
    /// `fmi2Fatal`: no instance of this FMU may be used any more.
    Fatal,
    /// `fmi2Pending`: asynchronous doStep (the master never asks for it).
    Pending,
    /// A value outside the FMI 2.0 enumeration.
    Unknown(RawStatus),
}

impl Status {
    /// Converts the raw C value.
    pub fn from_raw(raw: RawStatus) -> Status {
        match raw {
            0 => Status::Ok,
            1 => Status::Warning,
            2 => Status::Discard,
            3 => Status::Error,
            4 => Status::Fatal,
            5 => Status::Pending,
            other => Status::Unknown(other),
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Status::Ok => f.write_str("OK"),
            Status::Warning => f.write_str("Warning"),
            Status::Discard => f.write_str("Discard"),
            Status::Error => f.write_str("Error"),
            Status::Fatal => f.write_str("Fatal"),
            Status::Pending => f.write_str("Pending"),
            Status::Unknown(raw) => write!(f, "unknown status {raw}"),
        }
    }
}

/// Everything that can go wrong while loading or running FMUs.
#[derive(Debug)]
pub enum CosimError {
    /// A file or directory could not be read or written.
    Io {
        /// The path involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The `.fmu` archive could not be opened or extracted.
    Zip {
        /// The archive.
        path: PathBuf,
        /// What the zip reader said.
        message: String,
    },
    /// `modelDescription.xml` does not parse or is unsupported ([`DescriptionError`]).
    Description {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: DescriptionError,
    },
    /// `modelDescription.xml` does not fit the FMU (its binary, its guid).
    ModelDescription {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// The shared library could not be loaded.
    Library {
        /// The library path.
        path: PathBuf,
        /// What the dynamic loader said.
        message: String,
    },
    /// The shared library lacks some of the 34 FMI 2.0 CS functions.
    MissingSymbols {
        /// The library path.
        path: PathBuf,
        /// Every missing symbol, by name.
        names: Vec<String>,
    },
    /// `fmi2Instantiate` returned NULL.
    Instantiate {
        /// The instance name asked for.
        instance: String,
        /// What the FMU logged while refusing.
        messages: Vec<LogMessage>,
    },
    /// An FMI function returned Discard, Error, Fatal, Pending or an unknown status.
    Fmi {
        /// The instance name.
        instance: String,
        /// The FMI function, e.g. `fmi2DoStep`.
        function: &'static str,
        /// The status it returned.
        status: Status,
        /// What the FMU logged during that call.
        messages: Vec<LogMessage>,
    },
    /// A user-supplied setting (variable name, connection, value, step...) is invalid.
    Config(String),
    /// An input CSV file is malformed.
    Csv {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
}

impl CosimError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> CosimError {
        CosimError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn md(path: impl Into<PathBuf>, message: impl Into<String>) -> CosimError {
        CosimError::ModelDescription {
            path: path.into(),
            message: message.into(),
        }
    }
}

fn write_messages(f: &mut fmt::Formatter<'_>, messages: &[LogMessage]) -> fmt::Result {
    if messages.is_empty() {
        return f.write_str(" (the FMU logged nothing)");
    }
    f.write_str("; the FMU logged:")?;
    for m in messages {
        write!(f, "\n  {m}")?;
    }
    Ok(())
}

impl fmt::Display for CosimError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CosimError::Io { path, source } => write!(f, "{}: {source}", path.display()),
            CosimError::Zip { path, message } => {
                write!(
                    f,
                    "{}: cannot read the FMU archive: {message}",
                    path.display()
                )
            }
            CosimError::Description { path, source } => write!(f, "{}: {source}", path.display()),
            CosimError::ModelDescription { path, message } => {
                write!(f, "{}: {message}", path.display())
            }
            CosimError::Library { path, message } => {
                write!(
                    f,
                    "{}: cannot load the FMU's shared library: {message}",
                    path.display()
                )
            }
            CosimError::MissingSymbols { path, names } => write!(
                f,
                "{}: not an FMI 2.0 co-simulation binary, {} of the 34 required functions are missing: {}",
                path.display(),
                names.len(),
                names.join(", ")
            ),
            CosimError::Instantiate { instance, messages } => {
                write!(f, "fmi2Instantiate of '{instance}' failed (returned NULL)")?;
                write_messages(f, messages)
            }
            CosimError::Fmi {
                instance,
                function,
                status,
                messages,
            } => {
                write!(f, "{function} of '{instance}' returned {status}")?;
                write_messages(f, messages)
            }
            CosimError::Config(message) => f.write_str(message),
            CosimError::Csv { path, message } => write!(f, "{}: {message}", path.display()),
        }
    }
}

impl std::error::Error for CosimError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            CosimError::Io { source, .. } => Some(source),
            CosimError::Description { source, .. } => Some(source),
            _ => None,
        }
    }
}

/// Shorthand for results of the master.
pub type Result<T, E = CosimError> = std::result::Result<T, E>;

/// A start value that is not of its variable's type ([`super::model_description::Value::parse`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("'{text}' is not {}", expected(*.ty))]
pub struct ValueError {
    /// The text given.
    pub text: String,
    /// The variable's type.
    pub ty: VarType,
}

fn expected(ty: VarType) -> &'static str {
    match ty {
        VarType::Real => "a Real number",
        VarType::Integer => "an Integer (32-bit)",
        VarType::Boolean => "a Boolean (true, false, 1 or 0)",
        VarType::String => "a String",
    }
}

/// What is wrong with the text of a `modelDescription.xml`
/// ([`super::model_description::ModelDescription::parse`]).
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    /// Not well-formed XML.
    #[error("malformed XML near byte {position}: {source}")]
    Xml {
        /// The reader's position.
        position: u64,
        /// What the XML reader said.
        #[source]
        source: quick_xml::Error,
    },
    /// A malformed attribute.
    #[error("malformed attribute in <{tag}>: {message}")]
    Attribute {
        /// The element.
        tag: String,
        /// What the XML reader said.
        message: String,
    },
    /// An attribute value that does not unescape.
    #[error("malformed value of {key} in <{tag}>: {message}")]
    AttributeValue {
        /// The element.
        tag: String,
        /// The attribute.
        key: String,
        /// What the XML reader said.
        message: String,
    },
    /// The root element is not `<fmiModelDescription>`.
    #[error("the root element is <{0}>, expected <fmiModelDescription>")]
    RootElement(String),
    /// No element at all.
    #[error("no <fmiModelDescription> element")]
    NoRoot,
    /// No `fmiVersion` attribute.
    #[error("fmiVersion is missing")]
    NoFmiVersion,
    /// An FMI version other than 2.0.
    #[error("fmiVersion is \"{0}\"; this master imports FMI 2.0 only")]
    FmiVersion(String),
    /// No `guid` attribute.
    #[error("the guid attribute is missing")]
    NoGuid,
    /// No `<CoSimulation>` element (a Model Exchange FMU).
    #[error(
        "no <CoSimulation> element: this FMU does not support co-simulation \
         (Model Exchange is not supported by this master)"
    )]
    NoCoSimulation,
    /// Two variables of one name.
    #[error("the variable name '{0}' is used twice")]
    DuplicateName(String),
    /// A boolean attribute that is not `true`, `false`, `1` or `0`.
    #[error("{key}=\"{value}\" is not a boolean")]
    NotABoolean {
        /// The attribute.
        key: String,
        /// Its value.
        value: String,
    },
    /// A numeric attribute that is not a number.
    #[error("{key}=\"{value}\" is not a number")]
    NotANumber {
        /// The attribute.
        key: String,
        /// Its value.
        value: String,
    },
    /// `<CoSimulation>` without `modelIdentifier`.
    #[error("<CoSimulation> has no modelIdentifier")]
    NoModelIdentifier,
    /// A `modelIdentifier` that is not a C identifier.
    #[error("modelIdentifier \"{0}\" is not a C identifier (FMI 2.0 requires one)")]
    ModelIdentifier(String),
    /// A `DefaultExperiment` step size that is not positive and finite.
    #[error("DefaultExperiment stepSize must be a positive number")]
    StepSize,
    /// A `ScalarVariable` (counted from 1) without a name.
    #[error("ScalarVariable number {0} has no name")]
    Unnamed(usize),
    /// A variable without `valueReference`.
    #[error("variable '{0}' has no valueReference")]
    NoValueReference(String),
    /// A `valueReference` that is not an unsigned 32-bit integer.
    #[error("variable '{name}': valueReference \"{text}\" is not an unsigned 32-bit integer")]
    ValueReference {
        /// The variable.
        name: String,
        /// The attribute's text.
        text: String,
    },
    /// An unknown causality.
    #[error("variable '{name}': unknown causality \"{value}\"")]
    Causality {
        /// The variable.
        name: String,
        /// The attribute's text.
        value: String,
    },
    /// An unknown variability.
    #[error("variable '{name}': unknown variability \"{value}\"")]
    Variability {
        /// The variable.
        name: String,
        /// The attribute's text.
        value: String,
    },
    /// A variable without a type element.
    #[error(
        "variable '{0}' has no type element (<Real>, <Integer>, <Boolean>, <String> or <Enumeration>)"
    )]
    NoType(String),
    /// A start value that is not of the variable's type.
    #[error("variable '{name}': start value {source}")]
    Start {
        /// The variable.
        name: String,
        /// Why.
        #[source]
        source: ValueError,
    },
}
