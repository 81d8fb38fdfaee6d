//! The parts of an FMI 2.0 `modelDescription.xml` a co-simulation master needs.
//!
//! Parsed with quick-xml's event reader; anything the master does not use (units, type
//! definitions, model structure, vendor annotations) is skipped. Unknown attributes are ignored,
//! malformed values of the attributes we read are errors naming the variable.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use quick_xml::Reader;
use quick_xml::events::{BytesStart, Event};

use super::error::{CosimError, DescriptionError, Result, ValueError};

/// The base type of a scalar variable (which `fmi2Get*`/`fmi2Set*` family accesses it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum VarType {
    /// `<Real>`: `fmi2GetReal`/`fmi2SetReal`.
    Real,
    /// `<Integer>`, and `<Enumeration>` (FMI 2.0 accesses enumerations as integers).
    Integer,
    /// `<Boolean>`.
    Boolean,
    /// `<String>`.
    String,
}

/// `causality` and `variability` of a scalar variable: the same enums the exporting shell writes,
/// with their XML names (`local` and `continuous` are the defaults when the attribute is absent).
pub use crate::fmi2::model::{Causality, Variability};

/// A typed value (start values, values given on the command line).
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// A Real.
    Real(f64),
    /// An Integer or Enumeration.
    Integer(i32),
    /// A Boolean.
    Boolean(bool),
    /// A String.
    String(String),
}

impl Value {
    /// Parses `text` as a value of type `ty` (Booleans: `true`/`false`/`1`/`0`).
    pub fn parse(ty: VarType, text: &str) -> std::result::Result<Value, ValueError> {
        let t = text.trim();
        let refused = || ValueError {
            text: text.to_string(),
            ty,
        };
        match ty {
            VarType::Real => t.parse::<f64>().map(Value::Real).map_err(|_| refused()),
            VarType::Integer => t.parse::<i32>().map(Value::Integer).map_err(|_| refused()),
            VarType::Boolean => match t {
                "true" | "1" => Ok(Value::Boolean(true)),
                "false" | "0" => Ok(Value::Boolean(false)),
                _ => Err(refused()),
            },
            VarType::String => Ok(Value::String(text.to_string())),
        }
    }

    /// The value as a Real (Booleans 0/1), `None` for strings.
    pub fn as_f64(&self) -> Option<f64> {
        match self {
            Value::Real(v) => Some(*v),
            Value::Integer(v) => Some(f64::from(*v)),
            Value::Boolean(v) => Some(if *v { 1.0 } else { 0.0 }),
            Value::String(_) => None,
        }
    }
}

/// One `<ScalarVariable>`.
#[derive(Debug, Clone, PartialEq)]
pub struct ScalarVariable {
    /// `name`, unique in the FMU.
    pub name: String,
    /// `valueReference`.
    pub value_reference: u32,
    /// The base type.
    pub ty: VarType,
    /// `causality`.
    pub causality: Causality,
    /// `variability`.
    pub variability: Variability,
    /// `start`, if given.
    pub start: Option<Value>,
    /// `description`, if given.
    pub description: Option<String>,
}

/// The `<CoSimulation>` element.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct CoSimulation {
    /// `modelIdentifier`: the shared library's base name.
    pub model_identifier: String,
    /// `canHandleVariableCommunicationStepSize`.
    pub can_handle_variable_communication_step_size: bool,
    /// `canGetAndSetFMUstate`.
    pub can_get_and_set_fmu_state: bool,
    /// `canSerializeFMUstate`.
    pub can_serialize_fmu_state: bool,
    /// `needsExecutionTool`.
    pub needs_execution_tool: bool,
}

/// `<DefaultExperiment>`; every attribute is optional.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DefaultExperiment {
    /// `startTime`.
    pub start_time: Option<f64>,
    /// `stopTime`.
    pub stop_time: Option<f64>,
    /// `tolerance`.
    pub tolerance: Option<f64>,
    /// `stepSize`.
    pub step_size: Option<f64>,
}

/// What the master knows about an FMU from its `modelDescription.xml`.
#[derive(Debug, Clone, PartialEq)]
pub struct ModelDescription {
    /// `fmiVersion` (always "2.0..." here; other versions are rejected).
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `guid`, passed unchanged to `fmi2Instantiate`.
    pub guid: String,
    /// The co-simulation interface.
    pub co_simulation: CoSimulation,
    /// The default experiment (all `None` if absent).
    pub default_experiment: DefaultExperiment,
    /// The variables, in document order.
    pub variables: Vec<ScalarVariable>,
}

impl ModelDescription {
    /// Reads and parses `path`.
    pub fn from_file(path: &Path) -> Result<ModelDescription> {
        let text = std::fs::read_to_string(path).map_err(|e| CosimError::io(path, e))?;
        ModelDescription::parse(&text).map_err(|source| CosimError::Description {
            path: path.to_path_buf(),
            source,
        })
    }

    /// The variable called `name`.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.variables.iter().find(|v| v.name == name)
    }

    /// The variables with causality output, in document order.
    pub fn outputs(&self) -> impl Iterator<Item = &ScalarVariable> {
        self.variables
            .iter()
            .filter(|v| v.causality == Causality::Output)
    }

    /// Parses the text of a `modelDescription.xml`. The error says what is wrong.
    pub fn parse(xml: &str) -> std::result::Result<ModelDescription, DescriptionError> {
        let mut reader = Reader::from_str(xml);
        let mut root: Option<HashMap<String, String>> = None;
        let mut co_simulation: Option<CoSimulation> = None;
        let mut default_experiment = DefaultExperiment::default();
        let mut variables: Vec<ScalarVariable> = Vec::new();
        // The ScalarVariable being read: its attributes and, once seen, its type element.
        let mut open_var: Option<OpenVar> = None;
        let mut depth = 0usize;
        loop {
            let event = reader
                .read_event()
                .map_err(|source| DescriptionError::Xml {
                    position: reader.error_position(),
                    source,
                })?;
            let (element, empty) = match &event {
                Event::Start(e) => (Some(e), false),
                Event::Empty(e) => (Some(e), true),
                Event::End(e) => {
                    depth = depth.saturating_sub(1);
                    if e.local_name().as_ref() == b"ScalarVariable"
                        && let Some(var) = open_var.take()
                    {
                        variables.push(finish_variable(var, variables.len() + 1)?);
                    }
                    continue;
                }
                Event::Eof => break,
                _ => continue,
            };
            let Some(element) = element else { continue };
            let name = element.local_name();
            let name = name.as_ref();
            if depth == 0 {
                if name != b"fmiModelDescription" {
                    return Err(DescriptionError::RootElement(
                        String::from_utf8_lossy(name).into_owned(),
                    ));
                }
                root = Some(attributes(element)?);
            } else {
                match name {
                    b"CoSimulation" if depth == 1 => {
                        co_simulation = Some(parse_co_simulation(&attributes(element)?)?);
                    }
                    b"DefaultExperiment" if depth == 1 => {
                        default_experiment = parse_default_experiment(&attributes(element)?)?;
                    }
                    b"ScalarVariable" => {
                        let attrs = attributes(element)?;
                        if empty {
                            variables.push(finish_variable((attrs, None), variables.len() + 1)?);
                        } else {
                            open_var = Some((attrs, None));
                        }
                    }
                    b"Real" | b"Integer" | b"Boolean" | b"String" | b"Enumeration" => {
                        if let Some((_, ty @ None)) = open_var.as_mut() {
                            let base = match name {
                                b"Real" => VarType::Real,
                                b"Boolean" => VarType::Boolean,
                                b"String" => VarType::String,
                                _ => VarType::Integer,
                            };
                            *ty = Some((base, attributes(element)?));
                        }
                    }
                    _ => {}
                }
            }
            if !empty {
                depth += 1;
            }
        }

        let root = root.ok_or(DescriptionError::NoRoot)?;
        let fmi_version = root
            .get("fmiVersion")
            .cloned()
            .ok_or(DescriptionError::NoFmiVersion)?;
        if !(fmi_version == "2.0" || fmi_version.starts_with("2.0.")) {
            return Err(DescriptionError::FmiVersion(fmi_version));
        }
        let guid = root.get("guid").cloned().ok_or(DescriptionError::NoGuid)?;
        let model_name = root.get("modelName").cloned().unwrap_or_default();
        let co_simulation = co_simulation.ok_or(DescriptionError::NoCoSimulation)?;
        let mut seen = HashSet::new();
        for v in &variables {
            if !seen.insert(v.name.as_str()) {
                return Err(DescriptionError::DuplicateName(v.name.clone()));
            }
        }
        Ok(ModelDescription {
            fmi_version,
            model_name,
            guid,
            co_simulation,
            default_experiment,
            variables,
        })
    }
}

fn attributes(
    element: &BytesStart<'_>,
) -> std::result::Result<HashMap<String, String>, DescriptionError> {
    let tag = String::from_utf8_lossy(element.local_name().as_ref()).into_owned();
    let mut map = HashMap::new();
    for attr in element.attributes() {
        let attr = attr.map_err(|e| DescriptionError::Attribute {
            tag: tag.clone(),
            message: e.to_string(),
        })?;
        let key = String::from_utf8_lossy(attr.key.local_name().as_ref()).into_owned();
        let value = attr
            .unescape_value()
            .map_err(|e| DescriptionError::AttributeValue {
                tag: tag.clone(),
                key: key.clone(),
                message: e.to_string(),
            })?
            .into_owned();
        map.insert(key, value);
    }
    Ok(map)
}

fn flag(attrs: &HashMap<String, String>, key: &str) -> std::result::Result<bool, DescriptionError> {
    match attrs.get(key).map(|s| s.trim()) {
        None => Ok(false),
        Some("true" | "1") => Ok(true),
        Some("false" | "0") => Ok(false),
        Some(other) => Err(DescriptionError::NotABoolean {
            key: key.to_string(),
            value: other.to_string(),
        }),
    }
}

fn real(
    attrs: &HashMap<String, String>,
    key: &str,
) -> std::result::Result<Option<f64>, DescriptionError> {
    attrs
        .get(key)
        .map(|s| {
            s.trim()
                .parse::<f64>()
                .map_err(|_| DescriptionError::NotANumber {
                    key: key.to_string(),
                    value: s.clone(),
                })
        })
        .transpose()
}

fn parse_co_simulation(
    attrs: &HashMap<String, String>,
) -> std::result::Result<CoSimulation, DescriptionError> {
    let model_identifier = attrs
        .get("modelIdentifier")
        .cloned()
        .ok_or(DescriptionError::NoModelIdentifier)?;
    let valid = !model_identifier.is_empty()
        && !model_identifier.starts_with(|c: char| c.is_ascii_digit())
        && model_identifier
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid {
        return Err(DescriptionError::ModelIdentifier(model_identifier));
    }
    Ok(CoSimulation {
        model_identifier,
        can_handle_variable_communication_step_size: flag(
            attrs,
            "canHandleVariableCommunicationStepSize",
        )?,
        can_get_and_set_fmu_state: flag(attrs, "canGetAndSetFMUstate")?,
        can_serialize_fmu_state: flag(attrs, "canSerializeFMUstate")?,
        needs_execution_tool: flag(attrs, "needsExecutionTool")?,
    })
}

fn parse_default_experiment(
    attrs: &HashMap<String, String>,
) -> std::result::Result<DefaultExperiment, DescriptionError> {
    let d = DefaultExperiment {
        start_time: real(attrs, "startTime")?,
        stop_time: real(attrs, "stopTime")?,
        tolerance: real(attrs, "tolerance")?,
        step_size: real(attrs, "stepSize")?,
    };
    if d.step_size.is_some_and(|h| !(h > 0.0 && h.is_finite())) {
        return Err(DescriptionError::StepSize);
    }
    Ok(d)
}

type OpenVar = (
    HashMap<String, String>,
    Option<(VarType, HashMap<String, String>)>,
);

fn finish_variable(
    (attrs, ty): OpenVar,
    index: usize,
) -> std::result::Result<ScalarVariable, DescriptionError> {
    let name = attrs
        .get("name")
        .cloned()
        .ok_or(DescriptionError::Unnamed(index))?;
    let vr_text = attrs
        .get("valueReference")
        .ok_or_else(|| DescriptionError::NoValueReference(name.clone()))?;
    let value_reference =
        vr_text
            .trim()
            .parse::<u32>()
            .map_err(|_| DescriptionError::ValueReference {
                name: name.clone(),
                text: vr_text.clone(),
            })?;
    let causality = match attrs.get("causality") {
        None => Causality::Local,
        Some(c) => Causality::parse(c).ok_or_else(|| DescriptionError::Causality {
            name: name.clone(),
            value: c.clone(),
        })?,
    };
    let variability = match attrs.get("variability") {
        None => Variability::Continuous,
        Some(v) => Variability::parse(v).ok_or_else(|| DescriptionError::Variability {
            name: name.clone(),
            value: v.clone(),
        })?,
    };
    let (ty, type_attrs) = ty.ok_or_else(|| DescriptionError::NoType(name.clone()))?;
    let start = match type_attrs.get("start") {
        None => None,
        Some(text) => Some(
            Value::parse(ty, text).map_err(|source| DescriptionError::Start {
                name: name.clone(),
                source,
            })?,
        ),
    };
    Ok(ScalarVariable {
        name,
        value_reference,
        ty,
        causality,
        variability,
        start,
        description: attrs.get("description").cloned(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{abc}">
  <CoSimulation modelIdentifier="m_1" canHandleVariableCommunicationStepSize="true"/>
  <TypeDefinitions><SimpleType name="T"><Real unit="m"/></SimpleType></TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="2.5" stepSize="1e-3"/>
  <ModelVariables>
    <ScalarVariable name="time" valueReference="0" causality="independent"><Real/></ScalarVariable>
    <ScalarVariable name="u &amp; v" valueReference="1" causality="input"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="n" valueReference="1" causality="parameter" variability="fixed"><Integer start="3"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="2" causality="output" variability="discrete"><Boolean/></ScalarVariable>
    <ScalarVariable name="e" valueReference="3" causality="parameter" variability="fixed"><Enumeration declaredType="E" start="2"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure><Outputs><Unknown index="4"/></Outputs></ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn parses_the_parts_the_master_needs() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(md.guid, "{abc}");
        assert_eq!(md.co_simulation.model_identifier, "m_1");
        assert!(md.co_simulation.can_handle_variable_communication_step_size);
        assert_eq!(md.default_experiment.stop_time, Some(2.5));
        assert_eq!(md.default_experiment.step_size, Some(1e-3));
        assert_eq!(md.variables.len(), 5);
        let u = md.variable("u & v").unwrap();
        assert_eq!(
            (u.value_reference, u.ty, u.causality),
            (1, VarType::Real, Causality::Input)
        );
        assert_eq!(u.start, Some(Value::Real(0.5)));
        assert_eq!(md.variable("n").unwrap().start, Some(Value::Integer(3)));
        assert_eq!(md.variable("e").unwrap().ty, VarType::Integer);
        assert_eq!(
            md.outputs().map(|v| v.name.as_str()).collect::<Vec<_>>(),
            ["b"]
        );
        assert_eq!(
            md.variable("time").unwrap().variability,
            Variability::Continuous
        );
    }

    #[test]
    fn rejects_what_it_cannot_run_with_a_reason() {
        use DescriptionError as E;
        type Kind = fn(&E) -> bool;
        let cases: [(String, Kind, &str); 10] = [
            (
                XML.replace("fmiVersion=\"2.0\"", "fmiVersion=\"3.0\""),
                |e| matches!(e, E::FmiVersion(v) if v == "3.0"),
                "FMI 2.0 only",
            ),
            (
                XML.replace("<CoSimulation", "<ModelExchange"),
                |e| matches!(e, E::NoCoSimulation),
                "co-simulation",
            ),
            (
                XML.replace("guid=\"{abc}\"", ""),
                |e| matches!(e, E::NoGuid),
                "guid",
            ),
            (
                XML.replace("valueReference=\"3\"", "valueReference=\"-3\""),
                |e| matches!(e, E::ValueReference { name, text } if name == "e" && text == "-3"),
                "'e': valueReference",
            ),
            (
                XML.replace("start=\"3\"", "start=\"x\""),
                |e| matches!(e, E::Start { name, .. } if name == "n"),
                "'n': start value",
            ),
            (
                XML.replace("name=\"b\"", "name=\"n\""),
                |e| matches!(e, E::DuplicateName(n) if n == "n"),
                "used twice",
            ),
            (
                XML.replace("m_1", "1m"),
                |e| matches!(e, E::ModelIdentifier(m) if m == "1m"),
                "C identifier",
            ),
            (
                XML.replace("</ModelVariables>", "</ModelVariable>"),
                |e| matches!(e, E::Xml { .. }),
                "malformed XML",
            ),
            (
                "<other/>".to_string(),
                |e| matches!(e, E::RootElement(r) if r == "other"),
                "root element",
            ),
            (
                String::new(),
                |e| matches!(e, E::NoRoot),
                "no <fmiModelDescription>",
            ),
        ];
        for (xml, kind, expected) in cases {
            let err = ModelDescription::parse(&xml).unwrap_err();
            assert!(
                kind(&err),
                "{err:?} is not the expected kind ({expected:?})"
            );
            assert!(
                err.to_string().contains(expected),
                "{err:?} should mention {expected:?}"
            );
        }
    }
}
