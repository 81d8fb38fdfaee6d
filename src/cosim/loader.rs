//! Loading an FMI 2.0 co-simulation FMU: the archive or folder, its `modelDescription.xml`, its
//! shared library and the 34 functions in it.

use std::ffi::{CStr, CString, c_char};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use super::error::{CosimError, Result};
use super::ffi::Functions;
use super::instance::{Instance, InstanceOptions};
use super::model_description::ModelDescription;

/// The platform folder under `binaries/` this build loads from.
pub const PLATFORM: &str = "linux64";

/// A loaded FMU: its model description and its shared library with all 34 functions resolved.
///
/// Cheap to clone (shared). Instances keep the library loaded, and an extracted archive on disk,
/// for as long as they live.
#[derive(Clone)]
pub struct Fmu {
    pub(crate) inner: Arc<FmuInner>,
}

/// Field order is drop order: the library is unloaded before the extracted files are removed.
pub(crate) struct FmuInner {
    pub(crate) functions: Functions,
    _library: libloading::Library,
    pub(crate) model_description: ModelDescription,
    pub(crate) resource_location: CString,
    pub(crate) guid: CString,
    root: PathBuf,
    library_path: PathBuf,
    _extracted: Option<tempfile::TempDir>,
}

impl std::fmt::Debug for Fmu {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Fmu")
            .field(
                "model_identifier",
                &self.inner.model_description.co_simulation.model_identifier,
            )
            .field("root", &self.inner.root)
            .field("library", &self.inner.library_path)
            .finish()
    }
}

impl Fmu {
    /// Loads an FMU from a `.fmu` archive (extracted to a temporary folder that is removed when
    /// the last user of the FMU is dropped) or from an unpacked FMU folder.
    pub fn load(path: impl AsRef<Path>) -> Result<Fmu> {
        let path = path.as_ref();
        let meta = std::fs::metadata(path).map_err(|e| CosimError::io(path, e))?;
        if meta.is_dir() {
            Fmu::load_unpacked(path, None)
        } else {
            let dir = extract(path)?;
            let root = dir.path().to_path_buf();
            Fmu::load_unpacked(&root, Some(dir))
        }
    }

    fn load_unpacked(root: &Path, extracted: Option<tempfile::TempDir>) -> Result<Fmu> {
        let root = std::fs::canonicalize(root).map_err(|e| CosimError::io(root, e))?;
        let md_path = root.join("modelDescription.xml");
        if !md_path.is_file() {
            return Err(CosimError::md(
                &md_path,
                "not found: an FMU has modelDescription.xml at the top of its archive or folder",
            ));
        }
        let model_description = ModelDescription::from_file(&md_path)?;
        let id = &model_description.co_simulation.model_identifier;
        let library_path = root
            .join("binaries")
            .join(PLATFORM)
            .join(format!("{id}.so"));
        if !library_path.is_file() {
            return Err(CosimError::Library {
                message: format!("not found{}", available_platforms(&root)),
                path: library_path,
            });
        }
        // SAFETY: loading a shared library runs its initialisers; an FMU binary is trusted code
        // by the nature of co-simulation (the user asked to run it).
        let library = unsafe { libloading::Library::new(&library_path) }.map_err(|e| {
            CosimError::Library {
                path: library_path.clone(),
                message: e.to_string(),
            }
        })?;
        // SAFETY: the symbols are declared with the FMI 2.0 signatures (ffi.rs); the table is
        // stored next to the library in `FmuInner` and never outlives it.
        let functions =
            unsafe { Functions::load(&library) }.map_err(|names| CosimError::MissingSymbols {
                path: library_path.clone(),
                names,
            })?;
        let resource_location = CString::new(file_uri(&root.join("resources"))).map_err(|_| {
            CosimError::Config(format!("{}: path contains a NUL byte", root.display()))
        })?;
        let guid = CString::new(model_description.guid.clone())
            .map_err(|_| CosimError::md(&md_path, "the guid contains a NUL character"))?;
        Ok(Fmu {
            inner: Arc::new(FmuInner {
                functions,
                _library: library,
                model_description,
                resource_location,
                guid,
                root,
                library_path,
                _extracted: extracted,
            }),
        })
    }

    /// The parsed `modelDescription.xml`.
    pub fn model_description(&self) -> &ModelDescription {
        &self.inner.model_description
    }

    /// The unpacked FMU folder (a temporary folder for archives).
    pub fn root(&self) -> &Path {
        &self.inner.root
    }

    /// The raw table of the 34 functions, for callers that must step outside the safe wrapper
    /// (e.g. tests passing NULL pointers). The pointers are valid while this `Fmu` or a clone of
    /// it lives; calling them is `unsafe` with the FMI 2.0 contracts.
    pub fn functions(&self) -> &Functions {
        &self.inner.functions
    }

    /// The shared library that was loaded.
    pub fn library_path(&self) -> &Path {
        &self.inner.library_path
    }

    /// The `fmuResourceLocation` passed to `fmi2Instantiate`: `file:///…/resources`.
    pub fn resource_location(&self) -> &str {
        self.inner.resource_location.to_str().unwrap_or_default()
    }

    /// `fmi2GetVersion()` (should be "2.0").
    pub fn version(&self) -> String {
        // SAFETY: fmi2GetVersion takes no arguments and returns a static string (or NULL from a
        // broken FMU, handled by `static_str`).
        unsafe { static_str((self.inner.functions.get_version)()) }
    }

    /// `fmi2GetTypesPlatform()` (should be "default").
    pub fn types_platform(&self) -> String {
        // SAFETY: as for `version`.
        unsafe { static_str((self.inner.functions.get_types_platform)()) }
    }

    /// Instantiates the FMU for co-simulation under `name`, passing the model description's GUID.
    pub fn instantiate(&self, name: &str, options: &InstanceOptions) -> Result<Instance> {
        Instance::new(self.clone(), name, options)
    }
}

/// Copies a static C string returned by the FMU.
///
/// # Safety
/// `text` is NULL or a NUL-terminated string.
unsafe fn static_str(text: *const c_char) -> String {
    if text.is_null() {
        return "(NULL)".to_string();
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract.
    unsafe { CStr::from_ptr(text) }
        .to_string_lossy()
        .into_owned()
}

fn available_platforms(root: &Path) -> String {
    let Ok(entries) = std::fs::read_dir(root.join("binaries")) else {
        return "; the FMU has no binaries/ folder (a source-only FMU cannot be run)".to_string();
    };
    let mut names: Vec<String> = entries
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    if names.is_empty() {
        "; binaries/ is empty".to_string()
    } else {
        format!("; binaries/ holds: {}", names.join(", "))
    }
}

fn extract(archive: &Path) -> Result<tempfile::TempDir> {
    let zip_err = |e: zip::result::ZipError| CosimError::Zip {
        path: archive.into(),
        message: e.to_string(),
    };
    let file = std::fs::File::open(archive).map_err(|e| CosimError::io(archive, e))?;
    let mut zip = zip::ZipArchive::new(std::io::BufReader::new(file)).map_err(zip_err)?;
    let dir = tempfile::Builder::new()
        .prefix("hssv-fmu-")
        .tempdir()
        .map_err(|e| CosimError::io(std::env::temp_dir(), e))?;
    // `extract` sanitises entry names (no absolute paths, no `..`), see the zip crate's docs.
    zip.extract(dir.path()).map_err(zip_err)?;
    Ok(dir)
}

/// The `file://` URI of an absolute path, percent-encoding every byte other than the unreserved
/// characters of RFC 3986 and `/` (so spaces, `%`, `#`, `?` and non-ASCII survive).
pub fn file_uri(path: &Path) -> String {
    #[cfg(unix)]
    let bytes = {
        use std::os::unix::ffi::OsStrExt;
        path.as_os_str().as_bytes().to_vec()
    };
    #[cfg(not(unix))]
    let bytes = path.to_string_lossy().replace('\\', "/").into_bytes();
    let mut uri = String::from("file://");
    if !bytes.starts_with(b"/") {
        uri.push('/');
    }
    for b in bytes {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~' | b'/') {
            uri.push(char::from(b));
        } else {
            let _ = write!(uri, "%{b:02X}");
        }
    }
    uri
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_percent_encodes_unsafe_characters() {
        assert_eq!(
            file_uri(Path::new("/tmp/a b/100%/é#?/resources")),
            "file:///tmp/a%20b/100%25/%C3%A9%23%3F/resources"
        );
        assert_eq!(
            file_uri(Path::new("/x/y_z-1.2~/resources")),
            "file:///x/y_z-1.2~/resources"
        );
    }

    #[test]
    fn loading_a_missing_path_is_an_error_not_a_panic() {
        let err = Fmu::load("/nonexistent/nothing.fmu").unwrap_err();
        assert!(
            err.to_string().contains("/nonexistent/nothing.fmu"),
            "{err}"
        );
    }

    #[test]
    fn a_non_zip_file_is_reported_as_such() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("bad.fmu");
        std::fs::write(&f, b"not a zip").unwrap();
        let err = Fmu::load(&f).unwrap_err();
        assert!(matches!(err, CosimError::Zip { .. }), "{err}");
    }

    #[test]
    fn a_folder_without_model_description_is_reported() {
        let dir = tempfile::tempdir().unwrap();
        let err = Fmu::load(dir.path()).unwrap_err();
        assert!(err.to_string().contains("modelDescription.xml"), "{err}");
    }
}
