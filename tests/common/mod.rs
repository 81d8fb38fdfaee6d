//! Support shared by the integration tests (`mod common;` in a `tests/*.rs` file): the repository
//! root, the packaged FMUs under `target/fmu/`, and the test controllers of [`controller`].
//!
//! [`fmu`] refuses an FMU that is missing or older than what the packager built it from, so that a
//! test never runs against the code of an earlier checkout: rebuild with
//! `cargo run --release -p fmu-build`.
// Each test binary uses its own part of this module.
#![allow(dead_code)]

pub mod controller;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::SystemTime;

/// The command that packages every FMU (and so the fix for a missing or stale one).
pub const REBUILD: &str = "cargo run --release -p fmu-build";

/// The repository root (the root package's manifest directory).
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// What every FMU is built from, relative to [`root`]: the library the cdylibs wrap (with its build
/// script and the C logger shim under `src/`), the packager and the FMU crates (`fmu-build/`), and
/// the manifests and lock file that pick the dependencies.
const SOURCES: &[&str] = &["src", "build.rs", "Cargo.toml", "Cargo.lock", "fmu-build"];

/// The files `fmu-build` copies into `<id>.fmu` besides its binary (fmu-build/src/main.rs): the
/// checked-in reference result, the controller's data file (from which its reference result is
/// computed at packaging time) and the maneuver's scenario.
fn packaged_files(id: &str) -> Vec<String> {
    match id {
        "HssvLpvController" => vec!["data/controller.json".into()],
        "HssvManeuver" => vec![
            "examples/scenarios/reference.toml".into(),
            format!("tests/reference/{id}_out.csv"),
        ],
        _ => vec![format!("tests/reference/{id}_out.csv")],
    }
}

/// The newest modification time of `path` or of any file below it, with that file (`None` when
/// it does not exist).
fn newest(path: &Path) -> Option<(SystemTime, PathBuf)> {
    let meta = std::fs::metadata(path).ok()?;
    let mut best = meta.modified().ok().map(|t| (t, path.to_path_buf()));
    if meta.is_dir() {
        for entry in std::fs::read_dir(path).into_iter().flatten().flatten() {
            if let Some(n) = newest(&entry.path())
                && best.as_ref().is_none_or(|b| n.0 > b.0)
            {
                best = Some(n);
            }
        }
    }
    best
}

/// The newest of [`SOURCES`], computed once per test binary.
fn newest_source() -> &'static Option<(SystemTime, PathBuf)> {
    static NEWEST: OnceLock<Option<(SystemTime, PathBuf)>> = OnceLock::new();
    NEWEST.get_or_init(|| {
        SOURCES
            .iter()
            .filter_map(|p| newest(&root().join(p)))
            .max_by_key(|n| n.0)
    })
}

/// `target/fmu/<id>.fmu`, written by the packager. Panics, naming [`REBUILD`], when it is missing
/// or older than any file it was built from (see [`SOURCES`] and [`packaged_files`]).
pub fn fmu(id: &str) -> PathBuf {
    let path = root().join("target/fmu").join(format!("{id}.fmu"));
    let built = std::fs::metadata(&path).and_then(|m| m.modified());
    let Ok(built) = built else {
        panic!("{} is missing: run `{REBUILD}` first", path.display());
    };
    let extra = packaged_files(id)
        .into_iter()
        .filter_map(|p| newest(&root().join(p)));
    if let Some((_, input)) = newest_source()
        .iter()
        .cloned()
        .chain(extra)
        .filter(|(t, _)| *t > built)
        .max_by_key(|n| n.0)
    {
        panic!(
            "{} is older than {}, which it is built from: run `{REBUILD}` to rebuild it",
            path.display(),
            input.display()
        );
    }
    path
}
