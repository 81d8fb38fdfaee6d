//! The controller data file (`resources/controller.json`, written by `hssv synth`;
//! docs/interfaces.md 5, normative): a versioned JSON file with the gridded continuous-time LPV
//! controller in original signals, the mixer, the limits and a content hash.
//!
//! `content_sha256` is the SHA-256 of the file's exact bytes with its own 64 hex digits replaced by
//! zeros, so the check involves no re-serialization: [`ControllerData::to_json`] writes the file with
//! the hash filled in, [`ControllerData::from_json`] verifies it before parsing anything else.

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

/// What is wrong with a controller data file (the caller adds which file). The messages are those
/// the controller FMU logs, prefixed with the file's name.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// The text has no `content_sha256` field in the compact key form.
    #[error("no \"content_sha256\" field (compact key form \"content_sha256\":\"...\")")]
    NoHash,
    /// The `content_sha256` key occurs more than once.
    #[error("\"content_sha256\" appears more than once")]
    DuplicateHash,
    /// The `content_sha256` value is not 64 hex digits in quotes.
    #[error("\"content_sha256\" is not a string of 64 hex digits")]
    MalformedHash,
    /// The bytes do not hash to the recorded `content_sha256`.
    #[error(
        "content_sha256 mismatch: the file says {claimed}, its bytes hash to {actual} (truncated or edited?)"
    )]
    HashMismatch {
        /// The hash the file records.
        claimed: String,
        /// The hash of its bytes.
        actual: String,
    },
    /// The JSON does not parse as a controller data file.
    #[error("not a controller data file: {0}")]
    Json(#[source] serde_json::Error),
    /// The data could not be serialized.
    #[error("{0}")]
    Serialize(#[source] serde_json::Error),
    /// A schema version this build does not read.
    #[error("schema_version {0} (this build reads {SCHEMA_VERSION})")]
    Schema(u32),
    /// The scheduling lists and the rate bounds differ in length.
    #[error("scheduling names, units, breakpoints and rate_bounds differ in length")]
    SchedulingLengths,
    /// The breakpoints of the named parameter are empty, non-finite or not increasing.
    #[error("breakpoints of {0} must be finite and strictly increasing")]
    Breakpoints(String),
    /// The number of grid points differs from what the breakpoints define.
    #[error("{found} grid points, the breakpoints define {expected}")]
    PointCount {
        /// Points in the file.
        found: usize,
        /// The product of the breakpoint counts.
        expected: usize,
    },
    /// A list of signal names differs from the normative one.
    #[error("{what} must be {want:?}, found {found:?}")]
    Names {
        /// Which list (`inputs`, `virtual_controls`, `physical_channels`).
        what: &'static str,
        /// The normative names.
        want: Vec<&'static str>,
        /// The names in the file.
        found: Vec<String>,
    },
    /// A matrix has the wrong shape or a non-finite entry.
    #[error("point {point}: {what} must be a finite {rows}x{cols} matrix")]
    Matrix {
        /// The grid point (0 for the mixer).
        point: usize,
        /// Which matrix (`mixer`, `AK0`, `BK`, `CK`, `DK`, `AK_rho_dot`).
        what: &'static str,
        /// Rows it must have.
        rows: usize,
        /// Columns it must have.
        cols: usize,
    },
    /// The limits are not 6 positive finite values.
    #[error("limits must be 6 positive finite values (rad)")]
    Limits,
    /// A grid point is out of row-major order.
    #[error("point {point} has rho {found:?}, row-major order needs {want:?}")]
    PointOrder {
        /// The grid point.
        point: usize,
        /// Its `rho`.
        found: Vec<f64>,
        /// The `rho` row-major order puts there.
        want: Vec<f64>,
    },
    /// A grid point's trim is not 6 finite values.
    #[error("point {point}: u_trim must hold 6 finite values")]
    Trim {
        /// The grid point.
        point: usize,
    },
    /// A grid point's rate matrices are neither absent nor one per parameter.
    #[error("point {point}: AK_rho_dot must be empty or one matrix per parameter")]
    RateMatrices {
        /// The grid point.
        point: usize,
    },
    /// The recorded performance level is not positive.
    #[error("gamma {0} must be positive")]
    Gamma(f64),
    /// The baseline of [`ControllerData::with_dynamics_of`] has more than one point.
    #[error("the baseline must be a single-point design, it has {0} points")]
    NotSinglePoint(usize),
}

/// The schema version this code reads and writes.
pub const SCHEMA_VERSION: u32 = 1;

/// Physical channels, in the normative order (rad): the plant's deflection channels
/// ([`DEFLECTION_NAMES`](crate::vehicle::sixdof::plant::DEFLECTION_NAMES)).
pub const PHYSICAL_CHANNELS: [&str; 6] = crate::vehicle::sixdof::plant::DEFLECTION_NAMES;

/// Virtual controls, in the normative order (docs/synthesis.md 4.1): elevator, cavitator pitch,
/// rudder, cavitator yaw, aileron (rad).
pub const VIRTUAL_CONTROLS: [&str; 5] = ["delta_e", "delta_c_p", "delta_r", "delta_c_y", "delta_a"];

/// The rate references, in the normative order (rad/s): roll, pitch, yaw. The first controller
/// inputs, the closed loop's reference columns and the maneuver FMU's first signals.
pub const REFERENCE_INPUTS: [&str; 3] = ["p_ref", "q_ref", "r_ref"];

/// Controller inputs, in the normative order (rad/s): references and measured body rates.
pub const CONTROLLER_INPUTS: [&str; 6] = {
    let r = REFERENCE_INPUTS;
    [r[0], r[1], r[2], "p", "q", "r"]
};

/// The incidence measurements a data file may add after [`CONTROLLER_INPUTS`] (rad): the angle of
/// attack `alpha = atan2(w, u)` and the sideslip `beta = atan2(v, u)` at the c.g., as the plant
/// outputs them (the vehicle's incidence estimate; zero at every zero-incidence trim, so the
/// controller needs no trim offset for them).
pub const INCIDENCE_INPUTS: [&str; 2] = ["alpha", "beta"];

/// Every measured input the controller FMU offers, in data-file column order:
/// [`CONTROLLER_INPUTS`] then [`INCIDENCE_INPUTS`]. A data file's `inputs` is either the first six
/// (a rate-only design, schema 1 as first published) or all eight.
pub const MEASURED_INPUTS: [&str; 8] = {
    let (c, i) = (CONTROLLER_INPUTS, INCIDENCE_INPUTS);
    [c[0], c[1], c[2], c[3], c[4], c[5], i[0], i[1]]
};

/// A dense matrix as row-major nested arrays.
pub type Matrix = Vec<Vec<f64>>;

/// A row-major [`Matrix`] as a nalgebra matrix (0 columns when it has no rows).
pub fn to_dmatrix(m: &[Vec<f64>]) -> nalgebra::DMatrix<f64> {
    let cols = m.first().map_or(0, Vec::len);
    nalgebra::DMatrix::from_fn(m.len(), cols, |i, j| m[i][j])
}

/// A nalgebra matrix as a row-major [`Matrix`].
pub fn from_dmatrix(m: &nalgebra::DMatrix<f64>) -> Matrix {
    m.row_iter().map(|r| r.iter().copied().collect()).collect()
}

/// The scheduling definition.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Scheduling {
    /// Parameter names (`V`, `sigma`).
    pub names: Vec<String>,
    /// Their units (`m/s`, `1`).
    pub units: Vec<String>,
    /// Breakpoints per parameter, strictly increasing, possibly non-uniform (including the region
    /// overlap points).
    pub breakpoints: Vec<Vec<f64>>,
    /// The interpolation rule between breakpoints (`multilinear`; outside the grid the scheduling
    /// values are clamped to it).
    pub interpolation: String,
}

/// The controller at one grid point (continuous time, original signals:
/// ẋ_K = (AK0 + Σ_j ρ̇_j AK_ρ̇,j) x_K + BK y, u_virtual = CK x_K + DK y, y = controller inputs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GridPoint {
    /// The scheduling values of this point.
    pub rho: Vec<f64>,
    /// The trim deflections of the six physical channels (rad).
    pub u_trim: Vec<f64>,
    /// AK0 (nK × nK, 1/s).
    #[serde(rename = "AK0")]
    pub ak0: Matrix,
    /// One matrix per rate parameter multiplying ρ̇_j; empty for a constant X Lyapunov matrix.
    #[serde(rename = "AK_rho_dot")]
    pub ak_rho_dot: Vec<Matrix>,
    /// BK (nK × number of inputs).
    #[serde(rename = "BK")]
    pub bk: Matrix,
    /// CK (5 × nK).
    #[serde(rename = "CK")]
    pub ck: Matrix,
    /// DK (5 × number of inputs).
    #[serde(rename = "DK")]
    pub dk: Matrix,
}

/// The whole data file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ControllerData {
    /// [`SCHEMA_VERSION`].
    pub schema_version: u32,
    /// The scheduling parameters and grid.
    pub scheduling: Scheduling,
    /// Rate bounds |ρ̇_j| per parameter (units of the parameter per second).
    pub rate_bounds: Vec<f64>,
    /// Controller inputs: [`CONTROLLER_INPUTS`], or all of [`MEASURED_INPUTS`] for a design that
    /// also measures the incidence.
    pub inputs: Vec<String>,
    /// Virtual controls, [`VIRTUAL_CONTROLS`].
    pub virtual_controls: Vec<String>,
    /// Physical channels, [`PHYSICAL_CHANNELS`].
    pub physical_channels: Vec<String>,
    /// The grid points, row-major over the breakpoints (the last parameter varies fastest).
    pub points: Vec<GridPoint>,
    /// Mixer 6 × 5: physical deflections = mixer · virtual controls.
    pub mixer: Matrix,
    /// ± limits per physical channel (rad).
    pub limits: Vec<f64>,
    /// The guaranteed induced-L2 bound of the design.
    pub gamma: f64,
    /// SHA-256 of the plant parameter set, the model version and the grid.
    pub plant_digest: String,
    /// The flyable envelope the design was made for (trim authority, see
    /// [`crate::vehicle::sixdof::envelope`]); absent in files written before it was recorded. The
    /// controller FMU warns once when it is scheduled outside it. (Always written, as `null` when
    /// absent: the FMU state serializes this struct with postcard, which cannot skip fields.)
    #[serde(default)]
    pub envelope: Option<crate::vehicle::sixdof::Envelope>,
    /// SHA-256 of the file with these 64 hex digits replaced by zeros.
    pub content_sha256: String,
}

const HASH_KEY: &str = "\"content_sha256\":";
const ZEROS: &str = "0000000000000000000000000000000000000000000000000000000000000000";

/// SHA-256 of `bytes` as 64 lowercase hex digits: the form of `content_sha256` and of
/// `plant_digest` (the synthesis computes the latter with this function too), and of a campaign
/// summary's `campaign_sha256`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Byte range of the hash's 64 hex digits in `text`.
fn hash_range(text: &str) -> Result<std::ops::Range<usize>, DataError> {
    let mut found = text.match_indices(HASH_KEY);
    let (i, _) = found.next().ok_or(DataError::NoHash)?;
    if found.next().is_some() {
        return Err(DataError::DuplicateHash);
    }
    let rest = &text[i + HASH_KEY.len()..];
    let skip = rest.len() - rest.trim_start().len();
    let start = i + HASH_KEY.len() + skip + 1;
    // Byte checks only: slicing a str at a non-character boundary would panic on odd input.
    let bytes = text.as_bytes();
    if !rest.trim_start().starts_with('"')
        || bytes.len() < start + 65
        || bytes[start + 64] != b'"'
        || !bytes[start..start + 64].iter().all(u8::is_ascii_hexdigit)
    {
        return Err(DataError::MalformedHash);
    }
    Ok(start..start + 64)
}

impl ControllerData {
    /// Number of controller states.
    pub fn n_states(&self) -> usize {
        self.points.first().map_or(0, |p| p.ak0.len())
    }

    /// Checks the dimensions and orders the runtime relies on, naming what is wrong.
    pub fn validate(&self) -> Result<(), DataError> {
        if self.schema_version != SCHEMA_VERSION {
            return Err(DataError::Schema(self.schema_version));
        }
        let s = &self.scheduling;
        let np = s.names.len();
        if s.units.len() != np || s.breakpoints.len() != np || self.rate_bounds.len() != np {
            return Err(DataError::SchedulingLengths);
        }
        for (name, bp) in s.names.iter().zip(&s.breakpoints) {
            if bp.is_empty()
                || bp.windows(2).any(|w| w[0] >= w[1])
                || bp.iter().any(|x| !x.is_finite())
            {
                return Err(DataError::Breakpoints(name.clone()));
            }
        }
        let n_points: usize = s.breakpoints.iter().map(Vec::len).product();
        if self.points.len() != n_points {
            return Err(DataError::PointCount {
                found: self.points.len(),
                expected: n_points,
            });
        }
        let strs = |v: &[String], want: &[&'static str], what: &'static str| {
            if v.iter().map(String::as_str).eq(want.iter().copied()) {
                Ok(())
            } else {
                Err(DataError::Names {
                    what,
                    want: want.to_vec(),
                    found: v.to_vec(),
                })
            }
        };
        let ny = self.inputs.len();
        if ny == CONTROLLER_INPUTS.len() {
            strs(&self.inputs, &CONTROLLER_INPUTS, "inputs")?;
        } else {
            strs(&self.inputs, &MEASURED_INPUTS, "inputs")?;
        }
        strs(
            &self.virtual_controls,
            &VIRTUAL_CONTROLS,
            "virtual_controls",
        )?;
        strs(
            &self.physical_channels,
            &PHYSICAL_CHANNELS,
            "physical_channels",
        )?;
        let shape = |m: &Matrix, rows: usize, cols: usize, what: &'static str, point: usize| {
            if m.len() == rows
                && m.iter()
                    .all(|row| row.len() == cols && row.iter().all(|x| x.is_finite()))
            {
                Ok(())
            } else {
                Err(DataError::Matrix {
                    point,
                    what,
                    rows,
                    cols,
                })
            }
        };
        shape(&self.mixer, 6, 5, "mixer", 0)?;
        if self.limits.len() != 6 || self.limits.iter().any(|l| !(l.is_finite() && *l > 0.0)) {
            return Err(DataError::Limits);
        }
        let nk = self.n_states();
        let mut idx = vec![0usize; np];
        for (k, p) in self.points.iter().enumerate() {
            // Row-major: the last parameter varies fastest.
            let want: Vec<f64> = idx
                .iter()
                .zip(&s.breakpoints)
                .map(|(&i, bp)| bp[i])
                .collect();
            if p.rho != want {
                return Err(DataError::PointOrder {
                    point: k,
                    found: p.rho.clone(),
                    want,
                });
            }
            for j in (0..np).rev() {
                idx[j] += 1;
                if idx[j] < s.breakpoints[j].len() {
                    break;
                }
                idx[j] = 0;
            }
            if p.u_trim.len() != 6 || p.u_trim.iter().any(|x| !x.is_finite()) {
                return Err(DataError::Trim { point: k });
            }
            shape(&p.ak0, nk, nk, "AK0", k)?;
            shape(&p.bk, nk, ny, "BK", k)?;
            shape(&p.ck, 5, nk, "CK", k)?;
            shape(&p.dk, 5, ny, "DK", k)?;
            if !(p.ak_rho_dot.is_empty() || p.ak_rho_dot.len() == np) {
                return Err(DataError::RateMatrices { point: k });
            }
            for m in &p.ak_rho_dot {
                shape(m, nk, nk, "AK_rho_dot", k)?;
            }
        }
        if !(self.gamma.is_finite() && self.gamma > 0.0) {
            return Err(DataError::Gamma(self.gamma));
        }
        Ok(())
    }

    /// The file's bytes: compact JSON with `content_sha256` filled in.
    pub fn to_json(&self) -> Result<String, DataError> {
        let mut copy = self.clone();
        copy.content_sha256 = ZEROS.to_string();
        let mut text = serde_json::to_string(&copy).map_err(DataError::Serialize)?;
        // The newline is part of the file, so it is hashed too (from_json hashes every byte).
        text.push('\n');
        let range = hash_range(&text)?;
        let digest = sha256_hex(text.as_bytes());
        text.replace_range(range, &digest);
        Ok(text)
    }

    /// Reads a data file: the content hash is checked on the exact bytes first, then the schema
    /// version and dimensions. Errors say what is wrong (the caller adds which file).
    pub fn from_json(text: &str) -> Result<ControllerData, DataError> {
        let range = hash_range(text)?;
        let claimed = text[range.clone()].to_string();
        let mut zeroed = text.to_string();
        zeroed.replace_range(range, ZEROS);
        let actual = sha256_hex(zeroed.as_bytes());
        if claimed != actual {
            return Err(DataError::HashMismatch { claimed, actual });
        }
        let data: ControllerData = serde_json::from_str(text).map_err(DataError::Json)?;
        data.validate()?;
        Ok(data)
    }
}

impl ControllerData {
    /// The unscheduled baseline of this design: every grid point gets the controller dynamics
    /// (AK, BK, CK, DK) of the single-point design `single` (a one-point data file), while the trim
    /// stays scheduled. Flying it against `self` isolates what scheduling the dynamics buys.
    pub fn with_dynamics_of(&self, single: &ControllerData) -> Result<ControllerData, DataError> {
        let [p] = single.points.as_slice() else {
            return Err(DataError::NotSinglePoint(single.points.len()));
        };
        let mut out = self.clone();
        // The baseline's own measurements (a rate-only baseline on an LPV file that also reads
        // the incidence keeps its six inputs).
        out.inputs = single.inputs.clone();
        for q in &mut out.points {
            q.ak0 = p.ak0.clone();
            q.ak_rho_dot = p.ak_rho_dot.clone();
            q.bk = p.bk.clone();
            q.ck = p.ck.clone();
            q.dk = p.dk.clone();
        }
        out.gamma = single.gamma;
        out.content_sha256 = String::new();
        out.validate()?;
        Ok(out)
    }
}
