//! `target/fmu/HssvClosedLoop.ssp`: the closed loop as an SSP 1.0 system (System Structure and
//! Parameterization), portable to fmpy, libcosim, Ecos and OMSimulator (docs/interfaces.md 2, 7).
//!
//! The archive holds `SystemStructure.ssd` and the FMUs under `resources/`. Portability rules,
//! each learnt from one importer:
//!
//! - **Every connection joins two components**: no system-level connectors (libcosim and Ecos
//!   look up `startElement` on every connection and refuse a connection without it). The
//!   references and the thrust and sigma schedules come from the maneuver FMU.
//! - The connections are generated from the model descriptions: every input of a component is
//!   connected to the output **of the same name** of the one other component that has it (two
//!   candidates are an error), so a new controller input that the plant provides under the same
//!   name is connected without touching this file.
//! - The default parameter set sits **on each component** (`ssd:ParameterBindings` with inline
//!   `ssd:ParameterValues`, names without the instance prefix): libcosim and Ecos read bindings
//!   only there. Each bound parameter is also declared as a `kind="parameter"` connector.
//! - The system carries the `org.openmodelica` annotation with a fixed-step master
//!   (`oms:FixedStepMaster`): OMSimulator's import aborts without a solver annotation on the
//!   system; the other tools ignore annotations of other types.
//! - libcosim's `com.opensimulationplatform` fixed-step algorithm annotation on the default
//!   experiment gives the step to tools that read it.
//! - Components are listed plant, controller, maneuver: a tool that steps them one after the other
//!   in document order (Gauss-Seidel) then reproduces `hssv fly` exactly.

use crate::error::PackError;
use hssv::fmi2::{Access, BaseType, Causality, FmuModel};
use std::path::Path;

/// A value of the default parameter set.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    /// `ssv:Real`.
    Real(f64),
    /// `ssv:Integer`.
    Integer(i32),
    /// `ssv:Boolean`.
    Boolean(bool),
}

/// One component of the system: its instance name, its FMU and its variables.
#[derive(Debug, Clone)]
pub struct Component {
    /// Instance name (`plant`, `controller`, `maneuver`; docs/interfaces.md 3).
    pub name: String,
    /// Model identifier: the FMU is `resources/<id>.fmu`.
    pub id: &'static str,
    /// Non-String inputs, in model-description order.
    pub inputs: Vec<(&'static str, BaseType)>,
    /// Non-String outputs, in model-description order.
    pub outputs: Vec<(&'static str, BaseType)>,
    /// Parameters (name, type), for the parameter set.
    pub parameters: Vec<(&'static str, BaseType)>,
    /// The default parameter set of this component: (variable name, value).
    pub values: Vec<(String, Value)>,
}

impl Component {
    /// The component `name` of model `M`, with an empty parameter set.
    pub fn of<M: FmuModel>(name: &str) -> Component {
        let vars = M::variables();
        let pick = |c: Causality| {
            vars.iter()
                .filter(|v| v.causality == c)
                .map(|v| (v.name, v.access.base_type()))
                .collect::<Vec<_>>()
        };
        Component {
            name: name.to_string(),
            id: M::info().model_identifier,
            inputs: pick(Causality::Input),
            outputs: pick(Causality::Output),
            parameters: pick(Causality::Parameter),
            values: Vec::new(),
        }
    }

    /// Adds `variable = value` to the default parameter set; the variable must be a parameter or
    /// an input of the component, of the value's type.
    pub fn set(&mut self, variable: &str, value: Value) -> Result<(), PackError> {
        let ty = self
            .parameters
            .iter()
            .chain(&self.inputs)
            .find(|(n, _)| *n == variable)
            .map(|(_, t)| *t)
            .ok_or_else(|| PackError::UnknownVariable {
                component: self.name.clone(),
                variable: variable.to_string(),
            })?;
        let ok = matches!(
            (&value, ty),
            (Value::Real(_), BaseType::Real)
                | (Value::Integer(_), BaseType::Integer)
                | (Value::Boolean(_), BaseType::Boolean)
        );
        if !ok {
            return Err(PackError::WrongType {
                component: self.name.clone(),
                variable: variable.to_string(),
                ty,
                value: format!("{value:?}"),
            });
        }
        self.values.retain(|(n, _)| n != variable);
        self.values.push((variable.to_string(), value));
        Ok(())
    }
}

/// A connection `from.output -> to.input` (component indices, variable name on both ends).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    /// Index of the source component.
    pub from: usize,
    /// Index of the sink component.
    pub to: usize,
    /// The variable name (equal at both ends).
    pub name: &'static str,
    /// Its type.
    pub ty: BaseType,
}

/// Connects every input (except those named in `open`) to the output of the same name and type of
/// the one other component that has it; an input offered by several components is an error, an
/// input nobody offers stays open.
pub fn connect_by_name(
    components: &[Component],
    open: &[&str],
) -> Result<Vec<Connection>, PackError> {
    let mut links = Vec::new();
    for (to, sink) in components.iter().enumerate() {
        for &(name, ty) in &sink.inputs {
            if open.contains(&name) {
                continue;
            }
            let sources: Vec<usize> = components
                .iter()
                .enumerate()
                .filter(|(i, c)| *i != to && c.outputs.contains(&(name, ty)))
                .map(|(i, _)| i)
                .collect();
            match sources.as_slice() {
                [] => {}
                [from] => links.push(Connection {
                    from: *from,
                    to,
                    name,
                    ty,
                }),
                several => {
                    return Err(PackError::AmbiguousInput {
                        component: sink.name.clone(),
                        input: name.to_string(),
                        sources: several
                            .iter()
                            .map(|&i| components[i].name.clone())
                            .collect(),
                    });
                }
            }
        }
    }
    Ok(links)
}

fn type_tag(ty: BaseType) -> &'static str {
    match ty {
        BaseType::Real => "ssc:Real",
        BaseType::Integer => "ssc:Integer",
        BaseType::Boolean => "ssc:Boolean",
    }
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The `SystemStructure.ssd` of `components` with the connections of [`connect_by_name`] (inputs
/// named in `open` left unconnected), the components' parameter sets, the OMSimulator fixed-step
/// annotation and libcosim's fixed-step algorithm (`step`) and the default experiment to
/// `stop_time`.
pub fn system_structure(
    name: &str,
    description: &str,
    components: &[Component],
    open: &[&str],
    step: f64,
    stop_time: f64,
) -> Result<String, PackError> {
    let links = connect_by_name(components, open)?;
    let mut s = String::new();
    s.push_str(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         xmlns:oms=\"https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd\" \
         xmlns:osp=\"http://opensimulationplatform.com/SSP/OSPAnnotations\" ",
    );
    s.push_str(&format!(
        "version=\"1.0\" name=\"{}\" generationTool=\"hssv fmu-build\">\n",
        escape(name)
    ));
    s.push_str(&format!(
        "  <ssd:System name=\"{}\" description=\"{}\">\n    <ssd:Elements>\n",
        escape(name),
        escape(description)
    ));
    for (i, c) in components.iter().enumerate() {
        s.push_str(&format!(
            "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{}.fmu\">\n",
            escape(&c.name),
            c.id
        ));
        s.push_str("        <ssd:Connectors>\n");
        let connected_inputs = c
            .inputs
            .iter()
            .filter(|(n, _)| links.iter().any(|l| l.to == i && l.name == *n));
        let mut connector = |n: &str, kind: &str, ty: BaseType| {
            s.push_str(&format!(
                "          <ssd:Connector name=\"{}\" kind=\"{kind}\"><{}/></ssd:Connector>\n",
                escape(n),
                type_tag(ty)
            ));
        };
        for &(n, ty) in connected_inputs {
            connector(n, "input", ty);
        }
        for &(n, ty) in &c.outputs {
            connector(n, "output", ty);
        }
        for (n, _) in &c.values {
            if let Some(&(n, ty)) = c.parameters.iter().find(|(p, _)| p == n) {
                connector(n, "parameter", ty);
            }
        }
        s.push_str("        </ssd:Connectors>\n");
        if !c.values.is_empty() {
            s.push_str(
                "        <ssd:ParameterBindings>\n          <ssd:ParameterBinding>\n            <ssd:ParameterValues>\n",
            );
            s.push_str(
                "              <ssv:ParameterSet version=\"1.0\" name=\"default\">\n                <ssv:Parameters>\n",
            );
            for (n, v) in &c.values {
                let value = match v {
                    Value::Real(x) => format!("<ssv:Real value=\"{x:?}\"/>"),
                    Value::Integer(x) => format!("<ssv:Integer value=\"{x}\"/>"),
                    Value::Boolean(x) => format!("<ssv:Boolean value=\"{x}\"/>"),
                };
                s.push_str(&format!(
                    "                  <ssv:Parameter name=\"{}\">{value}</ssv:Parameter>\n",
                    escape(n)
                ));
            }
            s.push_str(
                "                </ssv:Parameters>\n              </ssv:ParameterSet>\n            </ssd:ParameterValues>\n          </ssd:ParameterBinding>\n        </ssd:ParameterBindings>\n",
            );
        }
        s.push_str("      </ssd:Component>\n");
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    for l in &links {
        s.push_str(&format!(
            "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>\n",
            escape(&components[l.from].name),
            escape(l.name),
            escape(&components[l.to].name),
            escape(l.name)
        ));
    }
    s.push_str("    </ssd:Connections>\n");
    s.push_str(&format!(
        "    <ssd:Annotations>\n      <ssc:Annotation type=\"org.openmodelica\">\n        <oms:Annotations>\n          \
         <oms:SimulationInformation>\n            <oms:FixedStepMaster description=\"oms-ma\" stepSize=\"{step:?}\" \
         absoluteTolerance=\"0.0001\" relativeTolerance=\"0.0001\"/>\n          </oms:SimulationInformation>\n        \
         </oms:Annotations>\n      </ssc:Annotation>\n    </ssd:Annotations>\n"
    ));
    s.push_str("  </ssd:System>\n");
    // libcosim takes its step from this annotation when the caller gives none.
    s.push_str(&format!(
        "  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{stop_time:?}\">\n    <ssd:Annotations>\n      \
         <ssc:Annotation type=\"com.opensimulationplatform\">\n        <osp:Algorithm>\n          \
         <osp:FixedStepAlgorithm baseStepSize=\"{step:?}\"/>\n        </osp:Algorithm>\n      </ssc:Annotation>\n    \
         </ssd:Annotations>\n  </ssd:DefaultExperiment>\n</ssd:SystemStructureDescription>\n"
    ));
    Ok(s)
}

/// The start value of variable `name` of `M`, as a parameter-set value.
pub fn start_of<M: FmuModel>(name: &str) -> Option<Value> {
    M::variables()
        .into_iter()
        .find(|v| v.name == name)
        .and_then(|v| match v.access {
            Access::Real { start, .. } => start.map(Value::Real),
            Access::Integer { start, .. } => start.map(Value::Integer),
            Access::Boolean { start, .. } => start.map(Value::Boolean),
        })
}

/// Writes the SSP archive: `SystemStructure.ssd` and the FMUs under `resources/`.
pub fn write(path: &Path, ssd: &str, fmus: &[&Path]) -> Result<(), PackError> {
    let mut entries = vec![("SystemStructure.ssd".to_string(), ssd.as_bytes().to_vec())];
    for fmu in fmus {
        let name = fmu
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or_else(|| PackError::Package(format!("bad FMU path {}", fmu.display())))?;
        let bytes = std::fs::read(fmu).map_err(|e| PackError::io(fmu, e))?;
        entries.push((format!("resources/{name}"), bytes));
    }
    crate::write_zip(path, &entries)
}
