//! Closed-loop scenarios (docs/interfaces.md 6): a TOML file that says how long to fly, with which
//! step and stepping order, which start values the plant and the controller get, and which
//! references, thrust and cavitation number to feed in.
//!
//! ```toml
//! description = "q, r and p steps at 75 m/s"
//! [run]
//! stop_time = 2.5          # s
//! step = 0.001             # s, the communication step (default 0.001)
//! order = "gauss-seidel"   # or "jacobi" (every link one step late, as fmpy's SSP master)
//! [start.plant]
//! V0 = 75.0
//! [start.controller]
//! [inputs]
//! csv = "refs.csv"         # optional: time first, piecewise linear, columns by input name
//! [inputs.steps]           # piecewise constant: [time, value] pairs, the value holds until the next
//! q_ref = [[0.1, 0.1], [0.6, 0.0]]
//! [inputs.ramps]           # piecewise linear breakpoints
//! thrust = [[0.0, 2722.45], [1.0, 3000.0]]
//! ```
//!
//! A signal named in the inputs goes to every unconnected input of that name (so `sigma` reaches
//! both the plant and the controller's scheduling input); before its first breakpoint a stepped
//! signal is 0, a ramped one holds its first value. The instances are called `plant` and
//! `controller`.

use crate::cosim::input::InputTable;
use crate::cosim::master::Order;
use crate::error::PathError;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A parsed scenario.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// What the scenario shows.
    #[serde(default)]
    pub description: String,
    /// Timing and stepping order.
    pub run: Run,
    /// Start values per instance, by variable name.
    #[serde(default)]
    pub start: Starts,
    /// The external inputs.
    #[serde(default)]
    pub inputs: Inputs,
}

/// `[run]`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Run {
    /// Stop time (s).
    pub stop_time: f64,
    /// Communication step (s).
    #[serde(default = "default_step")]
    pub step: f64,
    /// `gauss-seidel` (plant, then controller) or `jacobi`.
    #[serde(default)]
    pub order: StepOrder,
}

fn default_step() -> f64 {
    1e-3
}

/// The stepping order as written in a scenario.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StepOrder {
    /// Plant first, then the controller with the plant's new outputs (one step of delay from
    /// controller output to plant input, none from plant output to controller input).
    #[default]
    GaussSeidel,
    /// Both step from the previous values (every link one step late).
    Jacobi,
}

impl From<StepOrder> for Order {
    fn from(o: StepOrder) -> Order {
        match o {
            StepOrder::GaussSeidel => Order::GaussSeidel,
            StepOrder::Jacobi => Order::Jacobi,
        }
    }
}

/// `[start.plant]` and `[start.controller]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Starts {
    /// Start values of the plant.
    #[serde(default)]
    pub plant: BTreeMap<String, toml::Value>,
    /// Start values of the controller.
    #[serde(default)]
    pub controller: BTreeMap<String, toml::Value>,
}

/// `[inputs]`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Inputs {
    /// A CSV file of inputs, relative to the scenario file.
    pub csv: Option<PathBuf>,
    /// Piecewise-constant signals as `[time, value]` pairs.
    #[serde(default)]
    pub steps: BTreeMap<String, Vec<[f64; 2]>>,
    /// Piecewise-linear signals as `[time, value]` breakpoints.
    #[serde(default)]
    pub ramps: BTreeMap<String, Vec<[f64; 2]>>,
}

/// Why a scenario is refused.
#[derive(Debug, thiserror::Error)]
pub enum ScenarioError {
    /// The file could not be read.
    #[error(transparent)]
    Io(#[from] PathError),
    /// The file is not a scenario (TOML syntax, unknown or mistyped fields).
    #[error("{}: {source}", path.display())]
    Parse {
        /// The scenario file.
        path: PathBuf,
        /// What the TOML reader said.
        #[source]
        source: toml::de::Error,
    },
    /// A setting is out of range.
    #[error("{message}")]
    Invalid {
        /// The setting (`run.stop_time`, `run.step`, or `inputs.<name>`).
        field: String,
        /// What is wrong, naming the setting and its value.
        message: String,
    },
    /// A setting of the file at `path` is out of range.
    #[error("{}: {source}", path.display())]
    InFile {
        /// The scenario file.
        path: PathBuf,
        /// The [`ScenarioError::Invalid`] error.
        #[source]
        source: Box<ScenarioError>,
    },
    /// The input signals cannot be tabulated (the CSV file of inputs has no time column, the
    /// signals do not make an input table).
    #[error("{0}")]
    Inputs(String),
    /// The CSV file of inputs cannot be read.
    #[error(transparent)]
    InputsCsv(#[from] crate::results::ResultsError),
}

fn invalid(field: impl Into<String>, message: String) -> ScenarioError {
    ScenarioError::Invalid {
        field: field.into(),
        message,
    }
}

impl Scenario {
    /// Reads and checks a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(PathError::at(path))?;
        let mut s: Scenario = toml::from_str(&text).map_err(|source| ScenarioError::Parse {
            path: path.to_path_buf(),
            source,
        })?;
        if let Some(csv) = &s.inputs.csv
            && csv.is_relative()
        {
            s.inputs.csv = Some(path.parent().unwrap_or(Path::new(".")).join(csv));
        }
        s.check().map_err(|e| ScenarioError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })?;
        Ok(s)
    }

    fn check(&self) -> Result<(), ScenarioError> {
        let r = &self.run;
        if !(r.stop_time.is_finite() && r.stop_time > 0.0) {
            return Err(invalid(
                "run.stop_time",
                format!("run.stop_time {} must be > 0", r.stop_time),
            ));
        }
        if !(r.step.is_finite() && r.step > 0.0 && r.step <= r.stop_time) {
            return Err(invalid(
                "run.step",
                format!("run.step {} must be in (0, stop_time]", r.step),
            ));
        }
        for (name, pts) in self.inputs.steps.iter().chain(&self.inputs.ramps) {
            let field = || format!("inputs.{name}");
            if pts.is_empty() {
                return Err(invalid(field(), format!("input {name} has no breakpoints")));
            }
            if pts.windows(2).any(|w| w[1][0] < w[0][0]) {
                return Err(invalid(
                    field(),
                    format!("input {name}: times must not decrease"),
                ));
            }
            if pts.iter().flatten().any(|x| !x.is_finite()) {
                return Err(invalid(
                    field(),
                    format!("input {name}: every time and value must be finite"),
                ));
            }
        }
        if let Some(dup) = self
            .inputs
            .steps
            .keys()
            .find(|k| self.inputs.ramps.contains_key(*k))
        {
            return Err(invalid(
                format!("inputs.{dup}"),
                format!("input {dup} is both stepped and ramped"),
            ));
        }
        Ok(())
    }

    /// The start values as `instance.name=value` strings for the master.
    pub fn start_values(&self) -> Vec<(String, String)> {
        let fmt = |v: &toml::Value| match v {
            toml::Value::String(s) => s.clone(),
            other => other.to_string(),
        };
        let plant = self
            .start
            .plant
            .iter()
            .map(|(k, v)| (format!("plant.{k}"), fmt(v)));
        let ctrl = self
            .start
            .controller
            .iter()
            .map(|(k, v)| (format!("controller.{k}"), fmt(v)));
        plant.chain(ctrl).collect()
    }

    /// The inline and CSV inputs merged into one piecewise-linear table (steps become jumps:
    /// two rows at the same time).
    pub fn input_table(&self) -> Result<Option<InputTable>, ScenarioError> {
        let mut signals: Vec<(String, Vec<[f64; 2]>)> = Vec::new();
        for (name, pts) in &self.inputs.steps {
            let mut out = vec![[0.0, 0.0]];
            let mut last = 0.0;
            for p in pts {
                out.push([p[0], last]);
                out.push(*p);
                last = p[1];
            }
            signals.push((name.clone(), out));
        }
        for (name, pts) in &self.inputs.ramps {
            signals.push((name.clone(), pts.clone()));
        }
        if let Some(csv) = &self.inputs.csv {
            let table = crate::results::Table::read_csv(csv)?;
            let t = table.column("time").ok_or_else(|| {
                ScenarioError::Inputs(format!("{}: no time column", csv.display()))
            })?;
            for name in table.names.iter().filter(|n| *n != "time") {
                let v = table.column(name).unwrap_or_default();
                signals.push((
                    name.clone(),
                    t.iter().zip(&v).map(|(t, v)| [*t, *v]).collect(),
                ));
            }
        }
        if signals.is_empty() {
            return Ok(None);
        }
        // One common time axis: every breakpoint of every signal (jumps keep their pairs).
        let mut times: Vec<f64> = signals
            .iter()
            .flat_map(|(_, p)| p.iter().map(|x| x[0]))
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut axis = Vec::new();
        for &t in &times {
            let jumps = signals
                .iter()
                .map(|(_, p)| p.iter().filter(|x| x[0] == t).count())
                .max()
                .unwrap_or(1);
            axis.extend(std::iter::repeat_n(t, jumps.max(1)));
        }
        let columns: Vec<Vec<f64>> = signals
            .iter()
            .map(|(_, p)| {
                let mut seen: BTreeMap<u64, usize> = BTreeMap::new();
                axis.iter()
                    .map(|&t| {
                        let k = seen.entry(t.to_bits()).or_insert(0);
                        let at: Vec<&[f64; 2]> = p.iter().filter(|x| x[0] == t).collect();
                        let v = if at.is_empty() {
                            piecewise_linear(p, t)
                        } else {
                            at[(*k).min(at.len() - 1)][1]
                        };
                        *k += 1;
                        v
                    })
                    .collect()
            })
            .collect();
        let names = signals.into_iter().map(|(n, _)| n).collect();
        InputTable::new(names, axis, columns)
            .map(Some)
            .map_err(|e| ScenarioError::Inputs(e.to_string()))
    }
}

/// Linear interpolation in `[time, value]` breakpoints, held beyond the ends.
fn piecewise_linear(p: &[[f64; 2]], t: f64) -> f64 {
    let i = p.partition_point(|x| x[0] <= t);
    if i == 0 {
        return p[0][1];
    }
    if i >= p.len() {
        return p[p.len() - 1][1];
    }
    let (a, b) = (p[i - 1], p[i]);
    a[1] + (b[1] - a[1]) * (t - a[0]) / (b[0] - a[0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_become_jumps_and_ramps_interpolate() {
        let s: Scenario = toml::from_str(
            r#"
            [run]
            stop_time = 2.0
            [inputs.steps]
            q_ref = [[0.1, 0.1], [0.6, 0.0]]
            [inputs.ramps]
            thrust = [[0.0, 100.0], [1.0, 200.0]]
            "#,
        )
        .unwrap();
        s.check().unwrap();
        assert_eq!(s.run.step, 1e-3);
        assert_eq!(s.run.order, StepOrder::GaussSeidel);
        let t = s.input_table().unwrap().unwrap();
        let q = t.names().iter().position(|n| n == "q_ref").unwrap();
        let th = t.names().iter().position(|n| n == "thrust").unwrap();
        assert_eq!(t.interpolate(q, 0.05), 0.0);
        assert_eq!(t.interpolate(q, 0.1), 0.1);
        assert_eq!(t.interpolate(q, 0.35), 0.1);
        assert_eq!(t.interpolate(q, 0.6), 0.0);
        assert!((t.interpolate(th, 0.35) - 135.0).abs() < 1e-9);
        assert!((t.interpolate(q, 0.0999) - 0.0).abs() < 1e-12);
    }

    #[test]
    fn bad_scenarios_are_refused_with_the_reason() {
        let bad: Scenario = toml::from_str("[run]\nstop_time = 1.0\nstep = 0.0\n").unwrap();
        let e = bad.check().unwrap_err();
        assert!(
            matches!(&e, ScenarioError::Invalid { field, .. } if field == "run.step"),
            "{e:?}"
        );
        assert!(e.to_string().contains("run.step"), "{e}");
        assert!(toml::from_str::<Scenario>("[run]\nstop_time = 1.0\nstpe = 0.1\n").is_err());
    }
}
