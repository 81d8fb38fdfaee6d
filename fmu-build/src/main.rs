//! The packager: `cargo run --release -p fmu-build` builds every FMU's cdylib in release mode and
//! writes `target/fmu/<modelIdentifier>.fmu` with
//!
//! - `modelDescription.xml`, generated from the model's variable table by the same code the shared
//!   library was built from (so GUIDs match);
//! - `binaries/linux64/<modelIdentifier>.so`, the renamed cdylib;
//! - `documentation/index.html` (equations, variable table, the result plot) and `result.png`;
//! - `extra/org.fmi-standard.fmi-ls-ref/<modelIdentifier>_out.csv`, the checked-in reference result
//!   of the DefaultExperiment, with the layered-standard manifest.
//!
//! `--update-references` regenerates the checked-in files first (`modelDescription/<id>.xml` and
//! `tests/reference/<id>_out.csv`) from a native run; tests fail when those drift from the code.
//!
//! `HssvManeuver.fmu` ships `resources/scenario.toml`, a copy of [`MANEUVER_SCENARIO`]; its
//! reference result is checked in like the plant's. `HssvClosedLoop.ssp` holds plant, controller
//! and maneuver (see `ssp.rs`) with the scenario's start values as its default parameter set.
//!
//! `HssvLpvController.fmu` also ships `resources/controller.json`, copied from `data/controller.json`
//! (written by `hssv synth`) after its hash, schema version and dimensions are checked. While that
//! file does not exist the controller FMU is skipped with a message (never shipped with stand-in
//! data). Its reference result is computed at packaging time by a native run over the shipped data
//! file, because it belongs to that file, which a synthesis run may replace.

use hssv::fmi2::{native, xml};
use hssv::fmus::Documented;
use hssv::plot::PlotPanels;
use hssv::results::Table;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

mod error;
mod ssp;

use error::PackError;

/// One shipped FMU: its cdylib package and the packaging steps for its model type.
struct Product {
    /// Cargo package of the cdylib.
    package: &'static str,
    /// File name cargo gives the cdylib.
    library: &'static str,
    /// Packages the FMU (generic over the model type); `None` when it was skipped.
    build: fn(&Context, &Path) -> Result<Option<PathBuf>, PackError>,
}

/// Paths shared by every product.
struct Context {
    root: PathBuf,
    out_dir: PathBuf,
    update: bool,
}

const PRODUCTS: &[Product] = &[
    Product {
        package: "hssv-longitudinal-fmu",
        library: "libhssv_longitudinal_fmu.so",
        build: package::<hssv::fmus::longitudinal::HssvLongitudinal>,
    },
    Product {
        package: "hssv-plant-fmu",
        library: "libhssv_plant_fmu.so",
        build: package::<hssv::fmus::plant::HssvPlant>,
    },
    Product {
        package: "hssv-controller-fmu",
        library: "libhssv_controller_fmu.so",
        build: package_controller,
    },
    Product {
        package: "hssv-maneuver-fmu",
        library: "libhssv_maneuver_fmu.so",
        build: package_maneuver,
    },
];

/// The scenario `HssvManeuver.fmu` and the SSP carry: the reference maneuver
/// (docs/interfaces.md 6).
const MANEUVER_SCENARIO: &str = "examples/scenarios/reference.toml";

/// The committed controller data file, relative to the workspace root (docs/interfaces.md 5).
const CONTROLLER_DATA: &str = "data/controller.json";

fn main() {
    if let Err(e) = run() {
        eprintln!("fmu-build: {e}");
        std::process::exit(1);
    }
}

fn run() -> Result<(), PackError> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let update = args.iter().any(|a| a == "--update-references");
    if let Some(a) = args.iter().find(|a| *a != "--update-references") {
        return Err(PackError::Usage(a.clone()));
    }
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .ok_or(PackError::NoRoot)?
        .to_path_buf();
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"));
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(&root).args(["build", "--release"]);
    for p in PRODUCTS {
        cmd.args(["-p", p.package]);
    }
    eprintln!(
        "fmu-build: building {} shared libraries (release)",
        PRODUCTS.len()
    );
    let status = cmd.status().map_err(|source| PackError::Cargo {
        command: cargo.clone(),
        source,
    })?;
    if !status.success() {
        return Err(PackError::BuildFailed);
    }
    let ctx = Context {
        out_dir: target.join("fmu"),
        root,
        update,
    };
    std::fs::create_dir_all(&ctx.out_dir).map_err(|e| PackError::io(&ctx.out_dir, e))?;
    let mut written = Vec::new();
    for p in PRODUCTS {
        let so = target.join("release").join(p.library);
        if let Some(fmu) = (p.build)(&ctx, &so)? {
            eprintln!("fmu-build: wrote {}", fmu.display());
            written.push(fmu);
        }
    }
    closed_loop_ssp(&ctx, &written)?;
    Ok(())
}

fn read(path: &Path) -> Result<Vec<u8>, PackError> {
    std::fs::read(path).map_err(|e| PackError::io(path, e))
}

/// Checks the variable table and returns the model description, regenerating the checked-in copy
/// with `--update-references` and warning when it drifted.
fn description<M: Documented>(ctx: &Context) -> Result<String, PackError> {
    let id = M::info().model_identifier;
    let problems = xml::check_table(&M::variables());
    if !problems.is_empty() {
        return Err(PackError::Package(format!(
            "{id}: variable table problems: {}",
            problems.join("; ")
        )));
    }
    let description = xml::model_description::<M>();
    let xml_path = ctx.root.join("modelDescription").join(format!("{id}.xml"));
    if ctx.update {
        let dir = xml_path.parent().unwrap_or(&ctx.root);
        std::fs::create_dir_all(dir).map_err(|e| PackError::io(dir, e))?;
        std::fs::write(&xml_path, &description).map_err(|e| PackError::io(&xml_path, e))?;
        eprintln!("fmu-build: updated {}", xml_path.display());
    }
    let checked_in = std::fs::read_to_string(&xml_path).unwrap_or_default();
    if checked_in != description {
        eprintln!(
            "fmu-build: warning: {} differs from the generated description; run with --update-references \
             and commit it",
            xml_path.display()
        );
    }
    Ok(description)
}

/// Packages the FMU of model `M` from its shared library `so`, with its checked-in reference result.
fn package<M: Documented + PlotPanels>(
    ctx: &Context,
    so: &Path,
) -> Result<Option<PathBuf>, PackError> {
    let id = M::info().model_identifier;
    let description = description::<M>(ctx)?;
    let ref_path = ctx
        .root
        .join("tests/reference")
        .join(format!("{id}_out.csv"));
    if ctx.update {
        let run = native::simulate::<M>(&[], None, None)?;
        if let Some(d) = &run.discarded {
            return Err(PackError::Package(format!(
                "{id}: the DefaultExperiment was discarded: {d}"
            )));
        }
        run.table.write_csv(&ref_path)?;
        eprintln!("fmu-build: updated {}", ref_path.display());
    }
    let reference = Table::read_csv(&ref_path).map_err(|source| PackError::Reference { source })?;
    write_fmu::<M>(ctx, so, &description, &reference, &[]).map(Some)
}

/// Packages `HssvLpvController.fmu` with `resources/controller.json` from [`CONTROLLER_DATA`], or
/// skips it (with a message, not an error) while the synthesis has not written that file yet.
fn package_controller(ctx: &Context, so: &Path) -> Result<Option<PathBuf>, PackError> {
    use hssv::fmus::controller::{self, HssvLpvController};
    let id = "HssvLpvController";
    // The description does not depend on the data file (a user may drop in another controller),
    // so it is generated and checked even when there is no data to ship.
    let description = description::<HssvLpvController>(ctx)?;
    let data_path = ctx.root.join(CONTROLLER_DATA);
    if !data_path.exists() {
        eprintln!(
            "fmu-build: skipping {id}.fmu: {} does not exist yet (it is written by `hssv synth`); \
             no controller FMU is shipped without its synthesized data",
            data_path.display()
        );
        return Ok(None);
    }
    let bytes = read(&data_path)?;
    // Stage the resources directory exactly as the FMU will carry it, and check the data file by
    // loading it the way the FMU does (hash, schema version, dimensions).
    let staged = ctx.out_dir.join(format!("{id}.resources"));
    std::fs::create_dir_all(&staged).map_err(|e| PackError::io(&staged, e))?;
    let staged_file = staged.join(controller::DATA_FILE);
    std::fs::write(&staged_file, &bytes).map_err(|e| PackError::io(&staged_file, e))?;
    controller::load(&staged).map_err(|source| PackError::ControllerData {
        id,
        data: CONTROLLER_DATA,
        source,
    })?;
    let reference = controller::simulate(&staged, &[], None, None).map_err(|source| {
        PackError::ControllerRun {
            id,
            data: CONTROLLER_DATA,
            source,
        }
    })?;
    let resources = [(format!("resources/{}", controller::DATA_FILE), bytes)];
    write_fmu::<HssvLpvController>(ctx, so, &description, &reference, &resources).map(Some)
}

/// Packages `HssvManeuver.fmu` with `resources/scenario.toml` from [`MANEUVER_SCENARIO`] and its
/// checked-in reference result (regenerated from a native run with `--update-references`).
fn package_maneuver(ctx: &Context, so: &Path) -> Result<Option<PathBuf>, PackError> {
    use hssv::fmus::maneuver::{self, HssvManeuver};
    let id = "HssvManeuver";
    let description = description::<HssvManeuver>(ctx)?;
    let scenario_path = ctx.root.join(MANEUVER_SCENARIO);
    let scenario = hssv::scenario::Scenario::load(&scenario_path)?;
    if scenario.inputs.csv.is_some() {
        return Err(PackError::Package(format!(
            "{MANEUVER_SCENARIO}: the maneuver FMU ships the scenario file alone; inline its CSV inputs"
        )));
    }
    let bytes = read(&scenario_path)?;
    let staged = ctx.out_dir.join(format!("{id}.resources"));
    std::fs::create_dir_all(&staged).map_err(|e| PackError::io(&staged, e))?;
    let staged_file = staged.join(maneuver::SCENARIO_FILE);
    std::fs::write(&staged_file, &bytes).map_err(|e| PackError::io(&staged_file, e))?;
    let ref_path = ctx
        .root
        .join("tests/reference")
        .join(format!("{id}_out.csv"));
    if ctx.update {
        maneuver::simulate(&staged, None, None)?.write_csv(&ref_path)?;
        eprintln!("fmu-build: updated {}", ref_path.display());
    }
    let reference = Table::read_csv(&ref_path).map_err(|source| PackError::Reference { source })?;
    let resources = [(format!("resources/{}", maneuver::SCENARIO_FILE), bytes)];
    write_fmu::<HssvManeuver>(ctx, so, &description, &reference, &resources).map(Some)
}

/// The SSP's components with their default parameter set: the start values of
/// [`MANEUVER_SCENARIO`] (docs/interfaces.md 6). A start value for a parameter goes to that
/// parameter; `thrust` and `sigma` of the plant become the maneuver's `thrust0` and `sigma0` (the
/// signals it holds while the scenario has no schedule for them); start values of inputs that a
/// connection feeds are dropped (the connection sets them).
fn closed_loop_components(root: &Path) -> Result<Vec<ssp::Component>, PackError> {
    use hssv::fmus::{controller::HssvLpvController, maneuver::HssvManeuver, plant::HssvPlant};
    use ssp::{Component, Value};
    let scenario = hssv::scenario::Scenario::load(&root.join(MANEUVER_SCENARIO))?;
    let mut plant = Component::of::<HssvPlant>("plant");
    let mut controller = Component::of::<HssvLpvController>("controller");
    let mut maneuver = Component::of::<HssvManeuver>("maneuver");
    for (m, p) in [("thrust0", "thrust"), ("sigma0", "sigma")] {
        let v = ssp::start_of::<HssvPlant>(p)
            .ok_or_else(|| PackError::Package(format!("plant.{p} has no start value")))?;
        maneuver.set(m, v)?;
    }
    let value = |c: &Component, name: &str, v: &toml::Value| -> Result<Value, PackError> {
        let ty = c
            .parameters
            .iter()
            .chain(&c.inputs)
            .find(|(n, _)| *n == name)
            .map(|(_, t)| *t);
        match (v, ty) {
            (toml::Value::Float(x), _) => Ok(Value::Real(*x)),
            (toml::Value::Integer(x), Some(hssv::fmi2::BaseType::Real)) => {
                Ok(Value::Real(*x as f64))
            }
            (toml::Value::Integer(x), _) => i32::try_from(*x)
                .map(Value::Integer)
                .map_err(|e| PackError::Package(format!("{}.{name}: {e}", c.name))),
            (toml::Value::Boolean(b), _) => Ok(Value::Boolean(*b)),
            (other, _) => Err(PackError::Package(format!(
                "{}.{name}: unsupported start value {other}",
                c.name
            ))),
        }
    };
    for (name, v) in &scenario.start.plant {
        let x = value(&plant, name, v)?;
        match name.as_str() {
            "thrust" => maneuver.set("thrust0", x)?,
            "sigma" => maneuver.set("sigma0", x)?,
            _ if plant.parameters.iter().any(|(n, _)| n == name) => plant.set(name, x)?,
            _ => {
                return Err(PackError::Package(format!(
                    "{MANEUVER_SCENARIO}: start value plant.{name} is for an input a connection feeds"
                )));
            }
        }
    }
    for (name, v) in &scenario.start.controller {
        let x = value(&controller, name, v)?;
        if controller.parameters.iter().any(|(n, _)| n == name) {
            controller.set(name, x)?;
        }
        // Otherwise an input (V, sigma): fed by plant.V and maneuver.sigma.
    }
    Ok(vec![plant, controller, maneuver])
}

/// Writes `target/fmu/HssvClosedLoop.ssp` when the plant, controller and maneuver FMUs were all
/// written.
fn closed_loop_ssp(ctx: &Context, written: &[PathBuf]) -> Result<(), PackError> {
    let components = closed_loop_components(&ctx.root)?;
    let mut fmus = Vec::new();
    for c in &components {
        match written
            .iter()
            .find(|p| p.file_stem().is_some_and(|s| s == c.id))
        {
            Some(p) => fmus.push(p.as_path()),
            None => {
                eprintln!(
                    "fmu-build: skipping HssvClosedLoop.ssp: it needs {}.fmu, which was not written",
                    c.id
                );
                return Ok(());
            }
        }
    }
    let scenario = hssv::scenario::Scenario::load(&ctx.root.join(MANEUVER_SCENARIO))?;
    let description = "HssvPlant flown by HssvLpvController through the reference maneuver of HssvManeuver: \
                       angle-rate (p, q, r) tracking";
    let ssd = ssp::system_structure(
        "HssvClosedLoop",
        description,
        &components,
        &[],
        scenario.run.step,
        scenario.run.stop_time,
    )?;
    let path = ctx.out_dir.join("HssvClosedLoop.ssp");
    ssp::write(&path, &ssd, &fmus)?;
    eprintln!("fmu-build: wrote {}", path.display());

    // The variant for masters that write 0 into every connected input at the first step (fmpy's
    // simulate_ssp, docs/interfaces.md 7): the plant refuses sigma = 0 (and thrust = 0 would brake
    // the vehicle for a step), so thrust and sigma are start values there, not connections. Exact
    // only for a scenario without thrust and sigma schedules.
    let scheduled =
        |n: &str| scenario.inputs.steps.contains_key(n) || scenario.inputs.ramps.contains_key(n);
    if scheduled("thrust") || scheduled("sigma") {
        eprintln!(
            "fmu-build: skipping HssvClosedLoop_fmpy.ssp: {MANEUVER_SCENARIO} schedules thrust or sigma, \
             which that variant cannot carry"
        );
        return Ok(());
    }
    let mut held = components.clone();
    let value = |m: &str| {
        held.iter()
            .find(|c| c.name == "maneuver")
            .and_then(|c| c.values.iter().find(|(n, _)| n == m))
            .map(|(_, v)| v.clone())
            .ok_or_else(|| PackError::Package(format!("maneuver.{m} has no value")))
    };
    let (thrust, sigma) = (value("thrust0")?, value("sigma0")?);
    for c in &mut held {
        match c.name.as_str() {
            "plant" => {
                c.set("thrust", thrust.clone())?;
                c.set("sigma", sigma.clone())?;
            }
            "controller" => c.set("sigma", sigma.clone())?,
            _ => {}
        }
    }
    let ssd = ssp::system_structure(
        "HssvClosedLoop",
        &format!(
            "{description} (variant for masters that start connected inputs at 0: thrust and sigma held)"
        ),
        &held,
        &["thrust", "sigma"],
        scenario.run.step,
        scenario.run.stop_time,
    )?;
    let path = ctx.out_dir.join("HssvClosedLoop_fmpy.ssp");
    ssp::write(&path, &ssd, &fmus)?;
    eprintln!("fmu-build: wrote {}", path.display());
    Ok(())
}

/// Writes `target/fmu/<id>.fmu`: description, binary, documentation, reference result and the
/// `extra` files (archive path, bytes).
fn write_fmu<M: Documented + PlotPanels>(
    ctx: &Context,
    so: &Path,
    description: &str,
    reference: &Table,
    extra: &[(String, Vec<u8>)],
) -> Result<PathBuf, PackError> {
    let id = M::info().model_identifier;
    let plot_path = ctx.out_dir.join(format!("{id}_result.png"));
    hssv::plot::plot(
        reference,
        &format!("{id}: DefaultExperiment"),
        &M::plot_panels(),
        &plot_path,
    )?;

    let mut entries: Vec<(String, Vec<u8>)> = vec![
        (
            "modelDescription.xml".into(),
            description.as_bytes().to_vec(),
        ),
        (format!("binaries/linux64/{id}.so"), read(so)?),
        (
            "documentation/index.html".into(),
            documentation::<M>().into_bytes(),
        ),
        ("documentation/result.png".into(), read(&plot_path)?),
        (
            format!("extra/org.fmi-standard.fmi-ls-ref/{id}_out.csv"),
            reference.to_csv_string().into_bytes(),
        ),
        (
            "extra/org.fmi-standard.fmi-ls-ref/fmi-ls-manifest.xml".into(),
            REF_MANIFEST.as_bytes().to_vec(),
        ),
    ];
    entries.extend(extra.iter().cloned());
    let fmu_path = ctx.out_dir.join(format!("{id}.fmu"));
    write_zip(&fmu_path, &entries)?;
    Ok(fmu_path)
}

/// Writes a zip archive (FMU or SSP) of `(archive path, bytes)` entries, deflated, forward slashes.
pub(crate) fn write_zip(path: &Path, entries: &[(String, Vec<u8>)]) -> Result<(), PackError> {
    let file = std::fs::File::create(path).map_err(|e| PackError::io(path, e))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = zip::write::SimpleFileOptions::default()
        .compression_method(zip::CompressionMethod::Deflated)
        .unix_permissions(0o644);
    for (name, bytes) in entries {
        let entry = |source| PackError::Zip {
            entry: name.clone(),
            source,
        };
        zip.start_file(name.as_str(), options).map_err(entry)?;
        zip.write_all(bytes)
            .map_err(|e| entry(zip::result::ZipError::Io(e)))?;
    }
    zip.finish().map_err(|source| PackError::Zip {
        entry: path.display().to_string(),
        source,
    })?;
    Ok(())
}

const REF_MANIFEST: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiLayeredStandardManifest
  xmlns:fmi-ls="http://fmi-standard.org/fmi-ls-manifest"
  fmi-ls:fmi-ls-name="org.fmi-standard.fmi-ls-ref"
  fmi-ls:fmi-ls-version="1.0.0"
  fmi-ls:fmi-ls-description="Reference result of the DefaultExperiment (time and every output)"/>
"#;

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// `documentation/index.html`: the equations, the variable table and the result plot.
fn documentation<M: Documented>() -> String {
    use hssv::fmi2::Access;
    let info = M::info();
    let mut rows = String::new();
    for v in M::variables() {
        let start = match v.access {
            Access::Real { start, .. } => start.map(|x| format!("{x}")),
            Access::Integer { start, .. } => start.map(|x| x.to_string()),
            Access::Boolean { start, .. } => start.map(|x| x.to_string()),
        }
        .unwrap_or_default();
        let bound = |b: Option<f64>| b.map(|x| x.to_string()).unwrap_or_default();
        rows.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{:?}</td><td>{:?}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td></tr>\n",
            v.name,
            v.vr,
            v.causality,
            v.variability,
            v.unit.unwrap_or(""),
            start,
            bound(v.min),
            bound(v.max),
            escape(v.description)
        ));
    }
    format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{name}</title>
<style>body{{font-family:sans-serif;max-width:70em;margin:2em auto;line-height:1.4}}
table{{border-collapse:collapse;font-size:90%}}td,th{{border:1px solid #ccc;padding:2px 6px;vertical-align:top}}
pre{{background:#f6f6f6;padding:1em;overflow-x:auto}}</style></head>
<body>
<h1>{name}</h1>
<p>{desc}</p>
<p>FMI 2.0 co-simulation FMU, model identifier <code>{id}</code>, generated by hssv {version}.
DefaultExperiment: {t0} s to {t1} s, communication step {h} s.</p>
<h2>Model</h2>
{equations}
<h2>Result of the DefaultExperiment</h2>
<p><img src="result.png" alt="reference result" style="max-width:100%"></p>
<p>The same result is shipped as <code>extra/org.fmi-standard.fmi-ls-ref/{id}_out.csv</code>.</p>
<h2>Variables</h2>
<table><tr><th>name</th><th>vr</th><th>causality</th><th>variability</th><th>unit</th><th>start</th><th>min</th><th>max</th><th>description</th></tr>
{rows}</table>
</body></html>
"#,
        name = info.model_name,
        desc = escape(info.description),
        id = info.model_identifier,
        version = env!("CARGO_PKG_VERSION"),
        t0 = info.start_time,
        t1 = info.stop_time,
        h = info.step_size,
        equations = M::equations_html(),
    )
}
