//! `target/fmu/HssvClosedLoop.ssp`: the closed loop as an SSP 1.0 system (System Structure and
//! Parameterization), so SSP-capable tools load plant and controller as one system.
//!
//! The archive holds `SystemStructure.ssd` and both FMUs under `resources/`. The system connects
//! every controller output to the plant input of the same name and every plant output the
//! controller reads to the controller input of the same name (instance names `plant` and
//! `controller`, interfaces.md 3). The references `p_ref`, `q_ref`, `r_ref` are inputs of the
//! system, connected to the controller. Cavitation number and thrust are not connectors: they are
//! start values in the default parameter set (interfaces.md 7), with the default initial speed.

use hssv::fmi2::{Access, Causality, FmuModel, Variable};
use std::path::Path;

/// The system-level inputs (references), connected to the controller inputs of the same names.
pub const SYSTEM_INPUTS: [&str; 3] = ["p_ref", "q_ref", "r_ref"];

fn names<M>(vars: &[Variable<M>], c: Causality) -> Vec<&'static str> {
    vars.iter()
        .filter(|v| v.causality == c && matches!(v.access, Access::Real { .. }))
        .map(|v| v.name)
        .collect()
}

fn connectors(out: &mut String, inputs: &[&str], outputs: &[&str], indent: &str) {
    out.push_str(&format!("{indent}<ssd:Connectors>\n"));
    for (kind, list) in [("input", inputs), ("output", outputs)] {
        for n in list {
            out.push_str(&format!(
                "{indent}  <ssd:Connector name=\"{n}\" kind=\"{kind}\"><ssc:Real/></ssd:Connector>\n"
            ));
        }
    }
    out.push_str(&format!("{indent}</ssd:Connectors>\n"));
}

/// The `SystemStructure.ssd` of plant `P` and controller `C`, with the default parameter set
/// `parameters` (`instance.variable`, value).
pub fn system_structure<P: FmuModel, C: FmuModel>(
    parameters: &[(&str, f64)],
    stop_time: f64,
) -> String {
    let (pv, cv) = (P::variables(), C::variables());
    let (p_in, p_out) = (names(&pv, Causality::Input), names(&pv, Causality::Output));
    let (c_in, c_out) = (names(&cv, Causality::Input), names(&cv, Causality::Output));
    // Only the links the loop needs: controller -> plant, plant -> controller, references.
    let to_plant: Vec<&str> = c_out.iter().copied().filter(|n| p_in.contains(n)).collect();
    let to_ctrl: Vec<&str> = p_out.iter().copied().filter(|n| c_in.contains(n)).collect();
    let mut s = String::new();
    s.push_str(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n\
         <ssd:SystemStructureDescription xmlns:ssc=\"http://ssp-standard.org/SSP1/SystemStructureCommon\" \
         xmlns:ssd=\"http://ssp-standard.org/SSP1/SystemStructureDescription\" \
         xmlns:ssv=\"http://ssp-standard.org/SSP1/SystemStructureParameterValues\" \
         version=\"1.0\" name=\"HssvClosedLoop\" generationTool=\"hssv fmu-build\">\n",
    );
    s.push_str("  <ssd:System name=\"HssvClosedLoop\" description=\"HssvPlant flown by HssvLpvController: angle-rate (p, q, r) tracking\">\n");
    connectors(&mut s, &SYSTEM_INPUTS, &[], "    ");
    s.push_str("    <ssd:ParameterBindings>\n      <ssd:ParameterBinding>\n        <ssd:ParameterValues>\n");
    s.push_str("          <ssv:ParameterSet version=\"1.0\" name=\"default\">\n            <ssv:Parameters>\n");
    for (name, value) in parameters {
        s.push_str(&format!(
            "              <ssv:Parameter name=\"{name}\"><ssv:Real value=\"{value:?}\"/></ssv:Parameter>\n"
        ));
    }
    s.push_str("            </ssv:Parameters>\n          </ssv:ParameterSet>\n");
    s.push_str("        </ssd:ParameterValues>\n      </ssd:ParameterBinding>\n    </ssd:ParameterBindings>\n");
    s.push_str("    <ssd:Elements>\n");
    let ctrl_inputs: Vec<&str> = to_ctrl
        .iter()
        .chain(SYSTEM_INPUTS.iter())
        .copied()
        .collect();
    for (name, id, inputs, outputs) in [
        (
            "plant",
            P::info().model_identifier,
            to_plant.clone(),
            to_ctrl.clone(),
        ),
        (
            "controller",
            C::info().model_identifier,
            ctrl_inputs,
            to_plant.clone(),
        ),
    ] {
        s.push_str(&format!(
            "      <ssd:Component name=\"{name}\" type=\"application/x-fmu-sharedlibrary\" source=\"resources/{id}.fmu\">\n"
        ));
        connectors(&mut s, &inputs, &outputs, "        ");
        s.push_str("      </ssd:Component>\n");
    }
    s.push_str("    </ssd:Elements>\n    <ssd:Connections>\n");
    let link = |s: &mut String, a: &str, ac: &str, b: &str, bc: &str| {
        let start = if a.is_empty() {
            String::new()
        } else {
            format!(" startElement=\"{a}\"")
        };
        s.push_str(&format!(
            "      <ssd:Connection{start} startConnector=\"{ac}\" endElement=\"{b}\" endConnector=\"{bc}\"/>\n"
        ));
    };
    for n in &to_plant {
        link(&mut s, "controller", n, "plant", n);
    }
    for n in &to_ctrl {
        link(&mut s, "plant", n, "controller", n);
    }
    for n in SYSTEM_INPUTS {
        link(&mut s, "", n, "controller", n);
    }
    s.push_str("    </ssd:Connections>\n  </ssd:System>\n");
    s.push_str(&format!(
        "  <ssd:DefaultExperiment startTime=\"0.0\" stopTime=\"{stop_time:?}\"/>\n</ssd:SystemStructureDescription>\n"
    ));
    s
}

/// Writes the SSP archive: `SystemStructure.ssd` and the two FMUs under `resources/`.
pub fn write(path: &Path, ssd: &str, fmus: &[&Path]) -> Result<(), String> {
    let mut entries = vec![("SystemStructure.ssd".to_string(), ssd.as_bytes().to_vec())];
    for fmu in fmus {
        let name = fmu
            .file_name()
            .and_then(|n| n.to_str())
            .ok_or("bad FMU path")?;
        let bytes = std::fs::read(fmu).map_err(|e| format!("{}: {e}", fmu.display()))?;
        entries.push((format!("resources/{name}"), bytes));
    }
    crate::write_zip(path, &entries)
}
