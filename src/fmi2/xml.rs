//! `modelDescription.xml` and the GUID, generated from a model's variable table.
//!
//! Elements are written in the order the FMI 2.0 schema's `xs:sequence` requires (CoSimulation,
//! UnitDefinitions, LogCategories, DefaultExperiment, ModelVariables, ModelStructure). Only the units
//! the variables use are defined. ModelStructure's Outputs and InitialUnknowns are computed from the
//! causality/variability/initial of each variable, each with its `dependencies`: an output's inputs
//! with direct feedthrough ([`Variable::depends_on`](super::model::Variable::depends_on)), and for an
//! InitialUnknown every parameter plus the inputs of
//! [`Variable::initial_inputs`](super::model::Variable::initial_inputs), so that importers see no
//! algebraic loop where there is none. No generation date is written, so the file
//! regenerates byte for byte and can be checked in (`modelDescription/`).
//!
//! The GUID is a hash of the description written with an empty GUID, so any change of the variable
//! table, the model info or the crate version changes it.

use super::model::{Access, Causality, FmuModel, Initial, LogCategory, Variable};
use super::units;
use quick_xml::Writer;
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::io;

/// Formats a Real for XML: the shortest representation that round-trips exactly.
fn real(x: f64) -> String {
    format!("{x:?}")
}

fn initial(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

/// The 1-based indices (ModelVariables order) of the outputs and of the InitialUnknowns.
pub fn model_structure<M>(vars: &[Variable<M>]) -> (Vec<usize>, Vec<usize>) {
    let outputs: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    // FMI 2.0 section 3.3.3: outputs with initial approx/calculated and all calculatedParameters
    // (no continuous states are exposed by co-simulation-only models).
    let initial_unknowns: Vec<usize> = vars
        .iter()
        .enumerate()
        .filter(|(_, v)| match v.causality {
            Causality::Output => matches!(
                v.effective_initial(),
                Some(Initial::Approx | Initial::Calculated)
            ),
            Causality::CalculatedParameter => true,
            _ => false,
        })
        .map(|(i, _)| i + 1)
        .collect();
    (outputs, initial_unknowns)
}

/// The 1-based indices of the inputs named in `inputs` (declared by variable `of`).
fn input_indices<M>(vars: &[Variable<M>], of: &str, inputs: &[&str]) -> Vec<usize> {
    inputs
        .iter()
        .map(|name| {
            vars.iter()
                .position(|x| x.name == *name && x.causality == Causality::Input)
                .map(|i| i + 1)
                .unwrap_or_else(|| panic!("{of} depends on unknown input {name}"))
        })
        .collect()
}

fn join(indices: &[usize]) -> String {
    indices
        .iter()
        .map(|i| i.to_string())
        .collect::<Vec<_>>()
        .join(" ")
}

/// The `dependencies` attribute of an output: the indices of the inputs it depends on directly at
/// communication points, ascending.
pub fn dependencies<M>(vars: &[Variable<M>], v: &Variable<M>) -> Vec<usize> {
    let mut d = input_indices(vars, v.name, v.depends_on);
    d.sort_unstable();
    d.dedup();
    d
}

/// The `dependencies` attribute of an InitialUnknown, ascending: every parameter (the knowns of
/// initialization mode other than inputs; never connected) and the inputs of
/// [`Variable::initial_inputs`].
pub fn initial_dependencies<M>(vars: &[Variable<M>], v: &Variable<M>) -> Vec<usize> {
    let mut d = input_indices(vars, v.name, v.initial_inputs());
    d.extend(
        vars.iter()
            .enumerate()
            .filter(|(_, x)| x.causality == Causality::Parameter)
            .map(|(i, _)| i + 1),
    );
    d.sort_unstable();
    d.dedup();
    d
}

fn write_variable<M>(w: &mut Writer<Vec<u8>>, v: &Variable<M>) -> io::Result<()> {
    let mut el = w
        .create_element("ScalarVariable")
        .with_attribute(("name", v.name))
        .with_attribute(("valueReference", v.vr.to_string().as_str()))
        .with_attribute(("description", v.description))
        .with_attribute(("causality", v.causality.as_str()))
        .with_attribute(("variability", v.variability.as_str()));
    if let Some(i) = v.initial {
        el = el.with_attribute(("initial", initial(i)));
    }
    el.write_inner_content(|w| {
        let (tag, start) = match &v.access {
            Access::Real { start, .. } => ("Real", start.map(real)),
            Access::Integer { start, .. } => ("Integer", start.map(|s| s.to_string())),
            Access::Boolean { start, .. } => (
                "Boolean",
                start.map(|s| if s { "true" } else { "false" }.to_string()),
            ),
        };
        let mut t = w.create_element(tag);
        if let Some(u) = v.unit {
            t = t.with_attribute(("unit", u));
        }
        if let Some(m) = v.min {
            let s = if tag == "Integer" {
                (m as i64).to_string()
            } else {
                real(m)
            };
            t = t.with_attribute(("min", s.as_str()));
        }
        if let Some(m) = v.max {
            let s = if tag == "Integer" {
                (m as i64).to_string()
            } else {
                real(m)
            };
            t = t.with_attribute(("max", s.as_str()));
        }
        if let Some(s) = &start {
            t = t.with_attribute(("start", s.as_str()));
        }
        t.write_empty()?;
        Ok(())
    })?;
    Ok(())
}

/// Writes the model description with the given GUID.
fn write<M: FmuModel>(guid: &str) -> io::Result<String> {
    let info = M::info();
    let vars = M::variables();
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    w.write_event(quick_xml::events::Event::Decl(
        quick_xml::events::BytesDecl::new("1.0", Some("UTF-8"), None),
    ))?;
    let generation_tool = format!("hssv {}", env!("CARGO_PKG_VERSION"));
    w.create_element("fmiModelDescription")
        .with_attribute(("fmiVersion", "2.0"))
        .with_attribute(("modelName", info.model_name))
        .with_attribute(("guid", guid))
        .with_attribute(("description", info.description))
        .with_attribute(("version", info.version))
        .with_attribute(("generationTool", generation_tool.as_str()))
        .with_attribute(("variableNamingConvention", "flat"))
        .with_attribute(("numberOfEventIndicators", "0"))
        .write_inner_content(|w| {
            let dd = if info.provides_directional_derivative {
                "true"
            } else {
                "false"
            };
            w.create_element("CoSimulation")
                .with_attribute(("modelIdentifier", info.model_identifier))
                .with_attribute(("canHandleVariableCommunicationStepSize", "true"))
                .with_attribute(("canNotUseMemoryManagementFunctions", "true"))
                .with_attribute(("canGetAndSetFMUstate", "true"))
                .with_attribute(("canSerializeFMUstate", "true"))
                .with_attribute(("providesDirectionalDerivative", dd))
                .write_empty()?;

            let used: BTreeSet<&str> = vars.iter().filter_map(|v| v.unit).collect();
            if !used.is_empty() {
                w.create_element("UnitDefinitions")
                    .write_inner_content(|w| {
                        for name in &used {
                            let u = units::find(name).unwrap_or_else(|| {
                                panic!("unit {name} is not in fmi2::units::UNITS")
                            });
                            w.create_element("Unit")
                                .with_attribute(("name", u.name))
                                .write_inner_content(|w| {
                                    let mut b = w.create_element("BaseUnit");
                                    for (attr, e) in
                                        [("kg", u.kg), ("m", u.m), ("s", u.s), ("rad", u.rad)]
                                    {
                                        if e != 0 {
                                            b = b.with_attribute((attr, e.to_string().as_str()));
                                        }
                                    }
                                    b.write_empty()?;
                                    Ok(())
                                })?;
                        }
                        Ok(())
                    })?;
            }

            w.create_element("LogCategories").write_inner_content(|w| {
                for c in LogCategory::ALL {
                    w.create_element("Category")
                        .with_attribute(("name", c.name()))
                        .with_attribute(("description", c.description()))
                        .write_empty()?;
                }
                Ok(())
            })?;

            w.create_element("DefaultExperiment")
                .with_attribute(("startTime", real(info.start_time).as_str()))
                .with_attribute(("stopTime", real(info.stop_time).as_str()))
                .with_attribute(("stepSize", real(info.step_size).as_str()))
                .write_empty()?;

            w.create_element("ModelVariables")
                .write_inner_content(|w| {
                    for (i, v) in vars.iter().enumerate() {
                        w.write_event(quick_xml::events::Event::Comment(
                            quick_xml::events::BytesText::new(&format!(" index {} ", i + 1)),
                        ))?;
                        write_variable(w, v)?;
                    }
                    Ok(())
                })?;

            let (outputs, initial_unknowns) = model_structure(&vars);
            w.create_element("ModelStructure")
                .write_inner_content(|w| {
                    if !outputs.is_empty() {
                        w.create_element("Outputs").write_inner_content(|w| {
                            for &i in &outputs {
                                let deps = join(&dependencies(&vars, &vars[i - 1]));
                                w.create_element("Unknown")
                                    .with_attribute(("index", i.to_string().as_str()))
                                    .with_attribute(("dependencies", deps.as_str()))
                                    .write_empty()?;
                            }
                            Ok(())
                        })?;
                    }
                    if !initial_unknowns.is_empty() {
                        w.create_element("InitialUnknowns")
                            .write_inner_content(|w| {
                                for &i in &initial_unknowns {
                                    let deps = join(&initial_dependencies(&vars, &vars[i - 1]));
                                    w.create_element("Unknown")
                                        .with_attribute(("index", i.to_string().as_str()))
                                        .with_attribute(("dependencies", deps.as_str()))
                                        .write_empty()?;
                                }
                                Ok(())
                            })?;
                    }
                    Ok(())
                })?;
            Ok(())
        })?;
    let mut s = String::from_utf8(w.into_inner()).map_err(io::Error::other)?;
    s.push('\n');
    Ok(s)
}

/// The GUID of `M`: a name-based UUID (version 8 layout) from the SHA-256 of its description
/// written with an empty GUID, in braces.
pub fn guid<M: FmuModel>() -> String {
    let body = write::<M>("").expect("writing XML to memory cannot fail");
    let d = Sha256::digest(body.as_bytes());
    let mut b = [0u8; 16];
    b.copy_from_slice(&d[..16]);
    b[6] = (b[6] & 0x0f) | 0x80; // version 8: custom (hash-based)
    b[8] = (b[8] & 0x3f) | 0x80; // RFC 4122 variant
    let h: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &h[0..8],
        &h[8..12],
        &h[12..16],
        &h[16..20],
        &h[20..32]
    )
}

/// The complete `modelDescription.xml` of `M`.
pub fn model_description<M: FmuModel>() -> String {
    write::<M>(&guid::<M>()).expect("writing XML to memory cannot fail")
}

/// Checks a variable table against the rules fmpy does not check for FMI 2 (docs/fmi.md 2.4) and
/// those it does: unique names, value references unique per base type, exactly one independent
/// variable without start, legal causality/variability/initial combinations, start values where
/// required and only where allowed, known units, outputs' dependencies naming inputs. Returns every
/// problem found.
pub fn check_table<M>(vars: &[Variable<M>]) -> Vec<String> {
    use super::model::Variability as V;
    let mut problems = Vec::new();
    let mut names = BTreeSet::new();
    let mut refs = BTreeSet::new();
    let mut independent = 0;
    for v in vars {
        if !names.insert(v.name) {
            problems.push(format!("duplicate name {}", v.name));
        }
        if !refs.insert((v.access.base_type(), v.vr)) {
            problems.push(format!(
                "duplicate {:?} value reference {} ({})",
                v.access.base_type(),
                v.vr,
                v.name
            ));
        }
        if v.description.trim().is_empty() {
            problems.push(format!("{} has no description", v.name));
        }
        let is_real = matches!(v.access, Access::Real { .. });
        if v.variability == V::Continuous && !is_real {
            problems.push(format!("{} is continuous but not Real", v.name));
        }
        if let Some(u) = v.unit
            && units::find(u).is_none()
        {
            problems.push(format!("{} uses undefined unit {u}", v.name));
        }
        let init = v.effective_initial();
        let legal = match (v.causality, v.variability) {
            (Causality::Parameter, V::Fixed | V::Tunable) => init == Some(Initial::Exact),
            (Causality::CalculatedParameter, V::Fixed | V::Tunable) => {
                matches!(init, Some(Initial::Calculated | Initial::Approx))
            }
            (Causality::Input, V::Discrete | V::Continuous) => v.initial.is_none(),
            (Causality::Output, V::Constant) => init == Some(Initial::Exact),
            (Causality::Output, V::Discrete | V::Continuous) => init.is_some(),
            (Causality::Local, _) => init.is_some(),
            (Causality::Independent, V::Continuous) => v.initial.is_none(),
            _ => false,
        };
        if !legal {
            problems.push(format!(
                "{}: illegal combination causality {:?}, variability {:?}, initial {:?}",
                v.name, v.causality, v.variability, v.initial
            ));
        }
        let needs_start = v.causality == Causality::Input
            || matches!(init, Some(Initial::Exact | Initial::Approx));
        let forbids_start =
            v.causality == Causality::Independent || init == Some(Initial::Calculated);
        if needs_start && !v.access.has_start() {
            problems.push(format!("{} needs a start value", v.name));
        }
        if forbids_start && v.access.has_start() {
            problems.push(format!("{} must not have a start value", v.name));
        }
        if v.causality == Causality::Independent {
            independent += 1;
        }
        if v.initial_depends_on.is_some()
            && !matches!(
                v.causality,
                Causality::Output | Causality::CalculatedParameter
            )
        {
            problems.push(format!(
                "{} is not an InitialUnknown but declares initial dependencies",
                v.name
            ));
        }
        for dep in v.initial_depends_on.unwrap_or(&[]) {
            if !vars
                .iter()
                .any(|x| x.name == *dep && x.causality == Causality::Input)
            {
                problems.push(format!(
                    "{}'s initial value depends on {dep}, which is not an input",
                    v.name
                ));
            }
        }
        for dep in v.depends_on {
            if v.causality != Causality::Output {
                problems.push(format!(
                    "{} is not an output but declares dependencies",
                    v.name
                ));
            }
            if !vars
                .iter()
                .any(|x| x.name == *dep && x.causality == Causality::Input)
            {
                problems.push(format!(
                    "{} depends on {dep}, which is not an input",
                    v.name
                ));
            }
        }
    }
    if independent != 1 {
        problems.push(format!(
            "{independent} independent variables, exactly one (time) is required"
        ));
    }
    problems
}
