//! The fixed-step co-simulation master.
//!
//! Several named instances, connected output → input (explicitly, or by equal variable names),
//! stepped with one fixed communication step in one of two orders:
//!
//! - **Gauss-Seidel** (default): the instances step one after the other in the order given; just
//!   before its step each instance receives the latest outputs of its sources, so an instance
//!   listed after its source sees that source's output at the end of the current step
//!   (plant-then-controller: the controller computes u(t+h) from y(t+h)).
//! - **Jacobi**: all instances step from the same values, then all links are copied: every link
//!   is one step late, and connected inputs are 0 (false) during the first step, as in fmpy's SSP
//!   master (docs/interfaces.md 7).
//! - **Jacobi from initialization** (`jacobi-init`): as Jacobi, but the connected inputs get their
//!   sources' initial outputs at initialization (as in Gauss-Seidel) and keep them for the first
//!   step instead of 0: the order libcosim and Ecos use (measured on `HssvClosedLoop.ssp`).
//!
//! External inputs (an [`InputTable`]) are set before each step at the step's start time and
//! held during the step, as fmpy's `simulate_fmu` does. Every output (Real, Integer, Boolean) is
//! recorded after initialization and after every step; the columns are named like fmpy's
//! (`time` first; `instance.name` when there are several instances, just `name` for one).

use std::path::Path;
use std::time::{Duration, Instant};

use super::error::{CosimError, Result, Status};
use super::input::{InputTable, Row};
use super::instance::Instance;
use super::log::LogMessage;
use super::model_description::{Causality, ScalarVariable, Value, VarType, Variability};

/// The order in which instances step and links are copied.
///
/// Its command-line names (`--order gauss-seidel|jacobi|jacobi-init`) are given in
/// [`super::cli`], so that this module, which the FMU adapters use (a scenario names an order),
/// names no command-line parser.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Order {
    /// One instance after the other, in the order given; links within a step are immediate.
    #[default]
    GaussSeidel,
    /// All instances step in parallel from the previous step's values; links one step late.
    Jacobi,
    /// Jacobi, but the links are set from the initial outputs during initialization and hold
    /// those values in the first step (libcosim's and Ecos's fixed-step order), not 0.
    JacobiInit,
}

/// One end of a connection: `instance.variable`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Endpoint {
    /// The instance name.
    pub instance: String,
    /// The variable name.
    pub variable: String,
}

/// A connection between an output and an input, e.g. `plant.q -> controller.q`.
///
/// Parsed from `a.x -> b.y` or `a.x=b.y`; the direction follows the causalities, so
/// `b.y=a.x` means the same.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Connection {
    /// One end (normally the output).
    pub from: Endpoint,
    /// The other end (normally the input).
    pub to: Endpoint,
}

/// Why a connection's text does not parse.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum ConnectionError {
    /// Not two ends joined by `=` or `->`.
    #[error("connection '{text}' is not of the form a.x=b.y or a.x->b.y")]
    Form {
        /// The connection as given.
        text: String,
    },
    /// An end that is not `instance.variable`.
    #[error("'{end}' in connection '{text}' is not of the form instance.variable")]
    Endpoint {
        /// The end at fault.
        end: String,
        /// The connection as given.
        text: String,
    },
}

impl std::str::FromStr for Connection {
    type Err = ConnectionError;
    fn from_str(text: &str) -> std::result::Result<Connection, ConnectionError> {
        let (a, b) = text
            .split_once("->")
            .or_else(|| text.split_once('='))
            .ok_or_else(|| ConnectionError::Form {
                text: text.to_string(),
            })?;
        let end = |s: &str| -> std::result::Result<Endpoint, ConnectionError> {
            let s = s.trim();
            let (instance, variable) = s
                .split_once('.')
                .filter(|(i, v)| !i.is_empty() && !v.is_empty())
                .ok_or_else(|| ConnectionError::Endpoint {
                    end: s.to_string(),
                    text: text.to_string(),
                })?;
            Ok(Endpoint {
                instance: instance.to_string(),
                variable: variable.to_string(),
            })
        };
        Ok(Connection {
            from: end(a)?,
            to: end(b)?,
        })
    }
}

/// Start time, stop time, communication step and order of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Experiment {
    /// Start time (s).
    pub start_time: f64,
    /// Stop time (s).
    pub stop_time: f64,
    /// Communication step (s).
    pub step: f64,
    /// Stepping order.
    pub order: Order,
    /// Passed to `fmi2SetupExperiment` if given.
    pub tolerance: Option<f64>,
}

/// Why a run ended before the stop time.
#[derive(Debug, Clone, PartialEq)]
pub struct Discarded {
    /// The instance whose `fmi2DoStep` returned Discard.
    pub instance: String,
    /// The start time of the refused step.
    pub step_start: f64,
    /// `fmi2LastSuccessfulTime` as reported by the FMU (`None` if it could not say).
    pub last_successful_time: Option<f64>,
    /// What the FMU logged during the refused step.
    pub messages: Vec<LogMessage>,
}

/// Timing of the stepping loop (initialization and file output excluded).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Timing {
    /// Communication steps taken.
    pub steps: usize,
    /// Wall time of the stepping loop.
    pub total: Duration,
    /// Of which inside `fmi2DoStep` (all instances): estimated from every 8th step while steps
    /// are cheap, measured at every step once they average more than 2 us (timed with the
    /// time-stamp counter where it is invariant, converted with its rate over the loop).
    pub in_do_step: Duration,
}

impl Timing {
    /// Wall time per step, in nanoseconds.
    pub fn per_step_ns(&self) -> f64 {
        self.total.as_nanos() as f64 / self.steps.max(1) as f64
    }

    /// The master's own cost per step in nanoseconds: everything outside `fmi2DoStep`, i.e.
    /// input interpolation, link copying, the get/set calls, recording and the clock reads.
    pub fn overhead_per_step_ns(&self) -> f64 {
        self.total.saturating_sub(self.in_do_step).as_nanos() as f64 / self.steps.max(1) as f64
    }
}

/// The recorded outputs of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct Recording {
    /// Column names, `time` first.
    pub columns: Vec<String>,
    /// Row-major values, `columns.len()` per row.
    pub values: Vec<f64>,
}

impl Recording {
    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.values.len() / self.columns.len().max(1)
    }

    /// One row.
    pub fn row(&self, i: usize) -> &[f64] {
        let w = self.columns.len();
        &self.values[i * w..(i + 1) * w]
    }

    /// The column called `name`, if recorded.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let c = self.columns.iter().position(|n| n == name)?;
        Some(
            self.values
                .chunks_exact(self.columns.len())
                .map(|row| row[c])
                .collect(),
        )
    }

    /// The recording as a result table (the project's one CSV form).
    pub fn to_table(&self) -> crate::results::Table {
        crate::results::Table {
            names: self.columns.clone(),
            rows: (0..self.rows()).map(|i| self.row(i).to_vec()).collect(),
        }
    }

    /// Writes the recording as CSV in fmpy's layout (see [`crate::results::Table::write_csv`]).
    pub fn write_csv(&self, path: impl AsRef<Path>) -> Result<()> {
        self.to_table()
            .write_csv(path.as_ref())
            .map_err(|e| CosimError::Config(e.to_string()))
    }
}

/// The outcome of [`Master::run`].
#[derive(Debug, Clone, PartialEq)]
pub struct RunResult {
    /// The recorded outputs.
    pub recording: Recording,
    /// Set if an FMU discarded a step: the run stopped there (the recording ends at the last
    /// completed communication point).
    pub discarded: Option<Discarded>,
    /// Timing of the stepping loop.
    pub timing: Timing,
}

/// Outputs of one instance by base type, with a cache of their latest values.
#[derive(Debug, Default)]
struct Outputs {
    real_vrs: Vec<u32>,
    real: Vec<f64>,
    int_vrs: Vec<u32>,
    int: Vec<i32>,
    bool_vrs: Vec<u32>,
    boolean: Vec<bool>,
    /// Document order for recording: (type, index into the typed cache).
    order: Vec<(VarType, usize)>,
}

impl Outputs {
    /// Whether every recorded output is a Real (then the record order is that of `real`).
    fn only_real(&self) -> bool {
        self.int.is_empty() && self.boolean.is_empty()
    }
}

/// Where a connected input's value comes from.
#[derive(Debug, Clone, Copy)]
struct Source {
    unit: usize,
    /// Position in the source unit's cached outputs of the connection's base type.
    slot: usize,
}

/// Inputs of one instance set by the master, by base type.
#[derive(Debug)]
struct Feeds<S> {
    real_vrs: Vec<u32>,
    real_src: Vec<S>,
    int_vrs: Vec<u32>,
    int_src: Vec<S>,
    bool_vrs: Vec<u32>,
    bool_src: Vec<S>,
}

impl<S> Default for Feeds<S> {
    fn default() -> Self {
        Feeds {
            real_vrs: Vec::new(),
            real_src: Vec::new(),
            int_vrs: Vec::new(),
            int_src: Vec::new(),
            bool_vrs: Vec::new(),
            bool_src: Vec::new(),
        }
    }
}

impl<S: Copy> Feeds<S> {
    fn push(&mut self, ty: VarType, vr: u32, source: S) {
        match ty {
            VarType::Real => {
                self.real_vrs.push(vr);
                self.real_src.push(source);
            }
            VarType::Integer => {
                self.int_vrs.push(vr);
                self.int_src.push(source);
            }
            VarType::Boolean => {
                self.bool_vrs.push(vr);
                self.bool_src.push(source);
            }
            VarType::String => {}
        }
    }
}

/// The inputs of one base type that a step sets on one unit: the external inputs first, then the
/// connected ones, set with one call (fmi2SetReal, fmi2SetInteger or fmi2SetBoolean), so that the
/// FMU checks and refreshes once per step. Their sources are resolved when the run starts, so a
/// step fills the buffer with straight indexed copies from each source unit's cached outputs,
/// without matching on a source's type per value (issue 11), and allocates nothing.
struct StepValues<T> {
    vrs: Vec<u32>,
    values: Vec<T>,
    /// The input table's column of each external input (`values[..columns.len()]`).
    columns: Vec<usize>,
    /// The source of each connected input (the rest of `values`): its position in its unit's
    /// outputs of this type (connections join variables of equal type).
    slots: Vec<usize>,
    /// Runs of consecutive connected inputs fed by one unit: (unit, end of the run in `slots`),
    /// so that a unit's outputs are looked up once per run, not per value.
    runs: Vec<(usize, usize)>,
}

/// Which of a unit's inputs [`StepInputs::apply`] sets: in initialization the external ones
/// first, for every unit, then the connected ones from the sources' initial outputs; at a step
/// both with one call per base type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Part {
    External,
    Links,
    All,
}

impl<T: Copy + Default> StepValues<T> {
    /// The positions in `vrs` and `values` of `part`.
    fn range(&self, part: Part) -> std::ops::Range<usize> {
        let n = self.columns.len();
        match part {
            Part::External => 0..n,
            Part::Links => n..self.vrs.len(),
            Part::All => 0..self.vrs.len(),
        }
    }

    fn new(ext_vrs: &[u32], columns: &[usize], link_vrs: &[u32], links: &[Source]) -> Self {
        let vrs: Vec<u32> = ext_vrs.iter().chain(link_vrs).copied().collect();
        let mut runs: Vec<(usize, usize)> = Vec::new();
        for (k, s) in links.iter().enumerate() {
            match runs.last_mut() {
                Some((unit, end)) if *unit == s.unit => *end = k + 1,
                _ => runs.push((s.unit, k + 1)),
            }
        }
        StepValues {
            values: vec![T::default(); vrs.len()],
            vrs,
            columns: columns.to_vec(),
            slots: links.iter().map(|s| s.slot).collect(),
            runs,
        }
    }

    /// Fills the buffer: external inputs from `column`, connected ones from `outputs(unit)`, or
    /// their type's zero when `zero_links` (Jacobi's first step).
    #[inline]
    fn fill<'a>(
        &mut self,
        column: impl Fn(usize) -> T,
        outputs: impl Fn(usize) -> &'a [T],
        zero_links: bool,
    ) where
        T: 'a,
    {
        let (ext, linked) = self.values.split_at_mut(self.columns.len());
        for (v, &c) in ext.iter_mut().zip(&self.columns) {
            *v = column(c);
        }
        if zero_links {
            linked.fill(T::default());
            return;
        }
        let mut start = 0;
        for &(unit, end) in &self.runs {
            let source = outputs(unit);
            for (v, &s) in linked[start..end].iter_mut().zip(&self.slots[start..end]) {
                *v = source[s];
            }
            start = end;
        }
    }
}

/// The Real, Integer and Boolean [`StepValues`] of one unit.
struct StepInputs {
    real: StepValues<f64>,
    int: StepValues<i32>,
    boolean: StepValues<bool>,
}

impl StepInputs {
    fn new(ext: &Feeds<usize>, links: &Feeds<Source>) -> StepInputs {
        StepInputs {
            real: StepValues::new(
                &ext.real_vrs,
                &ext.real_src,
                &links.real_vrs,
                &links.real_src,
            ),
            int: StepValues::new(&ext.int_vrs, &ext.int_src, &links.int_vrs, &links.int_src),
            boolean: StepValues::new(
                &ext.bool_vrs,
                &ext.bool_src,
                &links.bool_vrs,
                &links.bool_src,
            ),
        }
    }

    /// Fills the inputs at time `t`, the input table's row at `t` being `row` (Jacobi: the
    /// connected inputs are 0 at the first step), and sets those of `part`.
    fn apply(
        &mut self,
        units: &[Unit],
        table: Option<(&InputTable, Row)>,
        t: f64,
        zero_links: bool,
        part: Part,
        instance: &Instance,
    ) -> Result<()> {
        // A unit has external inputs only when there is a table (`set_inputs`).
        let interpolate = |c| table.map_or(0.0, |(tb, row)| tb.interpolate_row(c, row, t));
        let hold = |c| table.map_or(0.0, |(tb, row)| tb.hold_row(c, row));
        let r = self.real.range(part);
        if !r.is_empty() {
            self.real
                .fill(interpolate, |u| &units[u].outputs.real, zero_links);
            instance.set_real(&self.real.vrs[r.clone()], &self.real.values[r])?;
        }
        if self.int.vrs.is_empty() && self.boolean.vrs.is_empty() {
            return Ok(());
        }
        let r = self.int.range(part);
        if !r.is_empty() {
            self.int.fill(
                |c| hold(c).round() as i32,
                |u| &units[u].outputs.int,
                zero_links,
            );
            instance.set_integer(&self.int.vrs[r.clone()], &self.int.values[r])?;
        }
        let r = self.boolean.range(part);
        if !r.is_empty() {
            self.boolean.fill(
                |c| hold(c) != 0.0,
                |u| &units[u].outputs.boolean,
                zero_links,
            );
            instance.set_boolean(&self.boolean.vrs[r.clone()], &self.boolean.values[r])?;
        }
        Ok(())
    }
}

struct Unit {
    instance: Instance,
    outputs: Outputs,
    /// External inputs: the column of the input table.
    external: Feeds<usize>,
    starts: Vec<(u32, Value, bool)>,
}

impl Unit {
    #[inline(always)]
    fn refresh_outputs(&mut self) -> Result<()> {
        let o = &mut self.outputs;
        if !o.real_vrs.is_empty() {
            self.instance.get_real(&o.real_vrs, &mut o.real)?;
        }
        if !o.int_vrs.is_empty() {
            self.instance.get_integer(&o.int_vrs, &mut o.int)?;
        }
        if !o.bool_vrs.is_empty() {
            self.instance.get_boolean(&o.bool_vrs, &mut o.boolean)?;
        }
        Ok(())
    }

    fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.instance.fmu().model_description().variable(name)
    }
}

/// A set of connected instances and the settings of a run.
pub struct Master {
    units: Vec<Unit>,
    /// Connected inputs per unit (beside `units`, so they can be filled from other units'
    /// cached outputs without a copy).
    links: Vec<Feeds<Source>>,
    inputs: Option<InputTable>,
    /// (unit, vr) of every input already fed by a link or the input table.
    fed: Vec<(usize, u32, String)>,
}

impl std::fmt::Debug for Master {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Master")
            .field(
                "instances",
                &self
                    .units
                    .iter()
                    .map(|u| u.instance.name())
                    .collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl Master {
    /// A master over `instances`, which step in this order (Gauss-Seidel). Instance names must
    /// be unique.
    pub fn new(instances: Vec<Instance>) -> Result<Master> {
        if instances.is_empty() {
            return Err(CosimError::Config("no FMU to simulate".into()));
        }
        let mut units = Vec::with_capacity(instances.len());
        for (i, instance) in instances.into_iter().enumerate() {
            if units
                .iter()
                .any(|u: &Unit| u.instance.name() == instance.name())
            {
                return Err(CosimError::Config(format!(
                    "two instances are called '{}' (number {} and an earlier one); give them distinct names",
                    instance.name(),
                    i + 1
                )));
            }
            let mut outputs = Outputs::default();
            for v in instance.fmu().model_description().outputs() {
                let slot = match v.ty {
                    VarType::Real => {
                        outputs.real_vrs.push(v.value_reference);
                        outputs.real.push(0.0);
                        outputs.real.len() - 1
                    }
                    VarType::Integer => {
                        outputs.int_vrs.push(v.value_reference);
                        outputs.int.push(0);
                        outputs.int.len() - 1
                    }
                    VarType::Boolean => {
                        outputs.bool_vrs.push(v.value_reference);
                        outputs.boolean.push(false);
                        outputs.boolean.len() - 1
                    }
                    VarType::String => continue,
                };
                outputs.order.push((v.ty, slot));
            }
            units.push(Unit {
                instance,
                outputs,
                external: Feeds::default(),
                starts: Vec::new(),
            });
        }
        let links = units.iter().map(|_| Feeds::default()).collect();
        Ok(Master {
            units,
            links,
            inputs: None,
            fed: Vec::new(),
        })
    }

    /// The instances, in stepping order.
    pub fn instances(&self) -> impl Iterator<Item = &Instance> {
        self.units.iter().map(|u| &u.instance)
    }

    fn unit_index(&self, name: &str) -> Result<usize> {
        self.units
            .iter()
            .position(|u| u.instance.name() == name)
            .ok_or_else(|| {
                CosimError::Config(format!(
                    "no instance called '{name}' (instances: {})",
                    self.units
                        .iter()
                        .map(|u| u.instance.name())
                        .collect::<Vec<_>>()
                        .join(", ")
                ))
            })
    }

    fn lookup(&self, end: &Endpoint) -> Result<(usize, &ScalarVariable)> {
        let u = self.unit_index(&end.instance)?;
        let v = self.units[u].variable(&end.variable).ok_or_else(|| {
            CosimError::Config(format!(
                "instance '{}' has no variable '{}'",
                end.instance, end.variable
            ))
        })?;
        Ok((u, v))
    }

    /// Resolves `instance.variable`, or a bare `variable` when there is a single instance.
    fn resolve(&self, target: &str) -> Result<(usize, &ScalarVariable)> {
        if let Some((i, v)) = target.split_once('.')
            && let Ok(u) = self.unit_index(i)
            && let Some(var) = self.units[u].variable(v)
        {
            return Ok((u, var));
        }
        if self.units.len() == 1
            && let Some(var) = self.units[0].variable(target)
        {
            return Ok((0, var));
        }
        Err(CosimError::Config(if self.units.len() == 1 {
            format!(
                "'{target}' is not a variable of '{}'",
                self.units[0].instance.name()
            )
        } else {
            format!(
                "'{target}' names no variable; write instance.variable (instances: {})",
                self.units
                    .iter()
                    .map(|u| u.instance.name())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        }))
    }

    fn is_fed(&self, unit: usize, vr: u32, ty: VarType) -> Option<&str> {
        self.fed
            .iter()
            .find(|(u, r, _)| *u == unit && *r == vr)
            .filter(|_| ty != VarType::String)
            .map(|(_, _, by)| by.as_str())
    }

    /// Connects an output to an input (the direction follows the causalities).
    pub fn connect(&mut self, connection: &Connection) -> Result<()> {
        let (mut a, mut b) = (&connection.from, &connection.to);
        {
            let (_, va) = self.lookup(a)?;
            let (_, vb) = self.lookup(b)?;
            if va.causality == Causality::Input && vb.causality == Causality::Output {
                std::mem::swap(&mut a, &mut b);
            }
        }
        let (ua, va) = self.lookup(a)?;
        let (ub, vb) = self.lookup(b)?;
        let name = |e: &Endpoint| format!("{}.{}", e.instance, e.variable);
        if va.causality != Causality::Output || vb.causality != Causality::Input {
            return Err(CosimError::Config(format!(
                "cannot connect {} to {}: a connection joins an output to an input",
                name(a),
                name(b)
            )));
        }
        if va.ty != vb.ty || va.ty == VarType::String {
            return Err(CosimError::Config(format!(
                "cannot connect {} ({:?}) to {} ({:?}): connections join Real, Integer or Boolean variables of equal type",
                name(a),
                va.ty,
                name(b),
                vb.ty
            )));
        }
        if ua == ub {
            return Err(CosimError::Config(format!(
                "cannot connect {} to {}: both belong to the same instance",
                name(a),
                name(b)
            )));
        }
        let (ty, out_vr, in_vr) = (va.ty, va.value_reference, vb.value_reference);
        if let Some(by) = self.is_fed(ub, in_vr, ty) {
            return Err(CosimError::Config(format!(
                "{} is already fed by {by}",
                name(b)
            )));
        }
        let slot = self.units[ua]
            .outputs
            .order
            .iter()
            .zip(
                self.units[ua]
                    .instance
                    .fmu()
                    .model_description()
                    .outputs()
                    .filter(|v| v.ty != VarType::String),
            )
            .find(|(_, v)| v.value_reference == out_vr && v.ty == ty)
            .map(|((_, slot), _)| *slot)
            .ok_or_else(|| CosimError::Config(format!("{} is not a recorded output", name(a))))?;
        self.links[ub].push(ty, in_vr, Source { unit: ua, slot });
        self.fed.push((ub, in_vr, name(a)));
        Ok(())
    }

    /// Connects every input not yet fed to the output of the same name in another instance.
    /// Returns the connections made; an input matched by outputs of several instances is an
    /// error (connect it explicitly).
    pub fn connect_by_name(&mut self) -> Result<Vec<Connection>> {
        let mut made = Vec::new();
        for ub in 0..self.units.len() {
            let inputs: Vec<ScalarVariable> = self.units[ub]
                .instance
                .fmu()
                .model_description()
                .variables
                .iter()
                .filter(|v| v.causality == Causality::Input && v.ty != VarType::String)
                .cloned()
                .collect();
            for input in inputs {
                if self.is_fed(ub, input.value_reference, input.ty).is_some() {
                    continue;
                }
                let sources: Vec<usize> = (0..self.units.len())
                    .filter(|&ua| ua != ub)
                    .filter(|&ua| {
                        self.units[ua]
                            .variable(&input.name)
                            .is_some_and(|v| v.causality == Causality::Output && v.ty == input.ty)
                    })
                    .collect();
                match sources.as_slice() {
                    [] => {}
                    [ua] => {
                        let c = Connection {
                            from: Endpoint {
                                instance: self.units[*ua].instance.name().into(),
                                variable: input.name.clone(),
                            },
                            to: Endpoint {
                                instance: self.units[ub].instance.name().into(),
                                variable: input.name.clone(),
                            },
                        };
                        self.connect(&c)?;
                        made.push(c);
                    }
                    several => {
                        return Err(CosimError::Config(format!(
                            "input {}.{} matches outputs of several instances ({}); connect it explicitly",
                            self.units[ub].instance.name(),
                            input.name,
                            several
                                .iter()
                                .map(|&u| self.units[u].instance.name())
                                .collect::<Vec<_>>()
                                .join(", ")
                        )));
                    }
                }
            }
        }
        Ok(made)
    }

    /// Sets a start value: `instance.variable` (or `variable` for a single instance) to `value`
    /// parsed according to the variable's type. Applied before initialization (inputs during
    /// initialization mode).
    pub fn set_start(&mut self, target: &str, value: &str) -> Result<()> {
        let (u, var) = self.resolve(target)?;
        if var.causality == Causality::Independent || var.variability == Variability::Constant {
            return Err(CosimError::Config(format!(
                "'{target}' cannot be given a start value: it is {}",
                if var.causality == Causality::Independent {
                    "the independent variable"
                } else {
                    "a constant"
                }
            )));
        }
        let parsed = Value::parse(var.ty, value)
            .map_err(|e| CosimError::Config(format!("{target}: {e}")))?;
        let (vr, is_input) = (var.value_reference, var.causality == Causality::Input);
        let ty = var.ty;
        let starts = &mut self.units[u].starts;
        starts.retain(|(r, v, _)| !(*r == vr && value_type(v) == ty));
        starts.push((vr, parsed, is_input));
        Ok(())
    }

    /// Feeds inputs from a table: each column goes to every not-connected input of that name
    /// (`instance.name` picks one instance).
    pub fn set_inputs(&mut self, table: InputTable) -> Result<()> {
        for (column, name) in table.names().iter().enumerate() {
            let mut targets: Vec<(usize, u32, VarType)> = Vec::new();
            let explicit = name.split_once('.').and_then(|(i, v)| {
                let u = self.unit_index(i).ok()?;
                let var = self.units[u].variable(v)?;
                Some((u, var.clone()))
            });
            let candidates: Vec<(usize, ScalarVariable)> = match explicit {
                Some(one) => vec![one],
                None => (0..self.units.len())
                    .filter_map(|u| self.units[u].variable(name).map(|v| (u, v.clone())))
                    .collect(),
            };
            for (u, var) in &candidates {
                if var.causality != Causality::Input {
                    continue;
                }
                if let Some(by) = self.is_fed(*u, var.value_reference, var.ty) {
                    return Err(CosimError::Config(format!(
                        "input column '{name}': {}.{} is already fed by {by}",
                        self.units[*u].instance.name(),
                        var.name
                    )));
                }
                if var.ty == VarType::String {
                    return Err(CosimError::Config(format!(
                        "input column '{name}': String inputs cannot be fed from CSV"
                    )));
                }
                targets.push((*u, var.value_reference, var.ty));
            }
            if targets.is_empty() {
                let inputs: Vec<String> = self
                    .units
                    .iter()
                    .flat_map(|u| {
                        let prefix = if self.units.len() > 1 {
                            format!("{}.", u.instance.name())
                        } else {
                            String::new()
                        };
                        u.instance
                            .fmu()
                            .model_description()
                            .variables
                            .iter()
                            .filter(|v| v.causality == Causality::Input)
                            .map(move |v| format!("{prefix}{}", v.name))
                    })
                    .collect();
                return Err(CosimError::Config(format!(
                    "input column '{name}' matches no input (inputs: {})",
                    if inputs.is_empty() {
                        "none".to_string()
                    } else {
                        inputs.join(", ")
                    }
                )));
            }
            for (u, vr, ty) in targets {
                self.units[u].external.push(ty, vr, column);
                self.fed.push((u, vr, format!("input column '{name}'")));
            }
        }
        self.inputs = Some(table);
        Ok(())
    }

    /// The recorded column names: `time`, then every output (prefixed by `instance.` when there
    /// are several instances).
    pub fn columns(&self) -> Vec<String> {
        let mut columns = vec!["time".to_string()];
        let prefix = self.units.len() > 1;
        for u in &self.units {
            for v in u
                .instance
                .fmu()
                .model_description()
                .outputs()
                .filter(|v| v.ty != VarType::String)
            {
                columns.push(if prefix {
                    format!("{}.{}", u.instance.name(), v.name)
                } else {
                    v.name.clone()
                });
            }
        }
        columns
    }

    fn record(&self, t: f64, values: &mut Vec<f64>) {
        values.push(t);
        for u in &self.units {
            let o = &u.outputs;
            if o.only_real() {
                // Document order is the Real cache's order: one copy (issue 11).
                values.extend_from_slice(&o.real);
                continue;
            }
            for &(ty, slot) in &o.order {
                values.push(match ty {
                    VarType::Real => o.real[slot],
                    VarType::Integer => f64::from(o.int[slot]),
                    VarType::Boolean => f64::from(u8::from(o.boolean[slot])),
                    VarType::String => f64::NAN,
                });
            }
        }
    }

    /// Communication points from start to stop: start + k·step, the last one exactly stop.
    fn grid(&self, e: &Experiment) -> Result<Vec<f64>> {
        if !(e.step > 0.0 && e.step.is_finite()) {
            return Err(CosimError::Config(format!(
                "the step must be a positive number, not {}",
                e.step
            )));
        }
        if !(e.start_time.is_finite() && e.stop_time.is_finite() && e.stop_time > e.start_time) {
            return Err(CosimError::Config(format!(
                "the stop time ({}) must be after the start time ({})",
                e.stop_time, e.start_time
            )));
        }
        let ratio = (e.stop_time - e.start_time) / e.step;
        if ratio > 1e9 {
            return Err(CosimError::Config(format!(
                "{ratio:.3e} steps is too many; use a larger step"
            )));
        }
        let whole = (ratio - ratio.round()).abs() <= 1e-9 * ratio.max(1.0);
        let n = if whole {
            ratio.round().max(1.0)
        } else {
            ratio.ceil()
        } as usize;
        if !whole
            && let Some(u) = self.units.iter().find(|u| {
                !u.instance
                    .fmu()
                    .model_description()
                    .co_simulation
                    .can_handle_variable_communication_step_size
            })
        {
            return Err(CosimError::Config(format!(
                "stop time − start time ({}) is not a multiple of the step ({}), and '{}' cannot \
                     handle a shorter last step (canHandleVariableCommunicationStepSize=false)",
                e.stop_time - e.start_time,
                e.step,
                u.instance.name()
            )));
        }
        let mut grid: Vec<f64> = (0..n).map(|k| e.start_time + k as f64 * e.step).collect();
        grid.push(e.stop_time);
        Ok(grid)
    }

    /// Initializes every instance and steps them from start to stop time.
    ///
    /// Sequence per instance (in order): `fmi2SetupExperiment`, start values of non-inputs,
    /// `fmi2EnterInitializationMode`, start values of inputs, external inputs at the start time;
    /// then connected inputs (Gauss-Seidel: from the sources' initial outputs, in order;
    /// Jacobi: left at their start values), `fmi2ExitInitializationMode`, the first row. Each step:
    /// external inputs at the step's start, connected inputs (Jacobi: 0.0 at the first step, then
    /// the previous step's outputs), `fmi2DoStep`, outputs. At the end `fmi2Terminate`.
    /// A Discard stops the run with [`RunResult::discarded`] set; other failures are errors.
    ///
    /// The instances end terminated: call [`Master::reset`] before running again.
    pub fn run(&mut self, e: &Experiment) -> Result<RunResult> {
        let grid = self.grid(e)?;
        let columns = self.columns();
        let mut values = Vec::with_capacity(grid.len() * columns.len());
        let mut step_inputs: Vec<StepInputs> = (0..self.units.len())
            .map(|u| StepInputs::new(&self.units[u].external, &self.links[u]))
            .collect();
        let start_row = self.inputs.as_ref().map(|tb| (tb, tb.row(e.start_time)));

        for (u, inputs) in step_inputs.iter_mut().enumerate() {
            let unit = &self.units[u];
            unit.instance
                .setup_experiment(e.tolerance, e.start_time, Some(e.stop_time))?;
            set_values(&unit.instance, unit.starts.iter().filter(|s| !s.2))?;
            unit.instance.enter_initialization_mode()?;
            set_values(&unit.instance, unit.starts.iter().filter(|s| s.2))?;
            inputs.apply(
                &self.units,
                start_row,
                e.start_time,
                false,
                Part::External,
                &unit.instance,
            )?;
        }
        for (u, inputs) in step_inputs.iter_mut().enumerate() {
            match e.order {
                // Connected inputs keep their start values through initialization and are written
                // as 0.0 at the first step, as fmpy's SSP master does (docs/interfaces.md 7).
                Order::Jacobi => {}
                Order::GaussSeidel | Order::JacobiInit => {
                    let l = &self.links[u];
                    let sources: Vec<usize> = l
                        .real_src
                        .iter()
                        .chain(&l.int_src)
                        .chain(&l.bool_src)
                        .map(|s| s.unit)
                        .collect();
                    for s in sources {
                        self.units[s].refresh_outputs()?;
                    }
                    inputs.apply(
                        &self.units,
                        start_row,
                        e.start_time,
                        false,
                        Part::Links,
                        &self.units[u].instance,
                    )?;
                }
            }
        }
        for u in &mut self.units {
            u.instance.exit_initialization_mode()?;
        }
        for u in &mut self.units {
            u.refresh_outputs()?;
        }
        self.record(e.start_time, &mut values);

        let mut timing = Timing::default();
        let mut discarded = None;
        let mut clock = SampledClock::start();
        for (k, w) in grid.windows(2).enumerate() {
            let (t, h) = (w[0], w[1] - w[0]);
            if let Some(d) = self.step(k, t, h, e.order, &mut step_inputs, &mut clock)? {
                discarded = Some(d);
                break;
            }
            timing.steps += 1;
            self.record(w[1], &mut values);
        }
        (timing.total, timing.in_do_step) = clock.finish(timing.steps);

        for u in &self.units {
            let terminated = u.instance.terminate();
            // After a Discard the refusing instance may also refuse to terminate; the Discard
            // is the news, so keep it rather than the follow-up error.
            match (&discarded, terminated) {
                (_, Ok(())) => {}
                (Some(d), Err(_)) if d.instance == u.instance.name() => {}
                (_, Err(e)) => return Err(e),
            }
        }
        Ok(RunResult {
            recording: Recording { columns, values },
            discarded,
            timing,
        })
    }

    /// Communication step `k`, from `t` over `h`, of every instance in `order` (see
    /// [`Master::run`]): `Ok(Some(_))` when an instance discarded it. Its own function, out of
    /// [`Master::run`]'s, so that the loop's state stays in registers (issue 11).
    #[inline(never)]
    fn step(
        &mut self,
        k: usize,
        t: f64,
        h: f64,
        order: Order,
        step_inputs: &mut [StepInputs],
        clock: &mut SampledClock,
    ) -> Result<Option<Discarded>> {
        // The table's row at t, found once for every unit and column.
        let table = self.inputs.as_ref().map(|tb| (tb, tb.row(t)));
        let zero_links = order == Order::Jacobi && k == 0;
        for (u, inputs) in step_inputs.iter_mut().enumerate() {
            inputs.apply(
                &self.units,
                table,
                t,
                zero_links,
                Part::All,
                &self.units[u].instance,
            )?;
            if order == Order::GaussSeidel {
                if let Some(d) = self.do_step(u, k, t, h, clock)? {
                    return Ok(Some(d));
                }
                self.units[u].refresh_outputs()?;
            }
        }
        if order != Order::GaussSeidel {
            for u in 0..self.units.len() {
                if let Some(d) = self.do_step(u, k, t, h, clock)? {
                    return Ok(Some(d));
                }
            }
            for u in &mut self.units {
                u.refresh_outputs()?;
            }
        }
        Ok(None)
    }

    /// `fmi2DoStep` of unit `u` from `t` over `h` (step `k`, timed by `clock`): `Ok(Some(_))`
    /// when the instance discarded the step.
    #[inline(always)]
    fn do_step(
        &self,
        u: usize,
        k: usize,
        t: f64,
        h: f64,
        clock: &mut SampledClock,
    ) -> Result<Option<Discarded>> {
        let instance = &self.units[u].instance;
        match clock.time(k, || instance.do_step_unchecked(t, h, true)) {
            Ok(()) => Ok(None),
            Err(failure) => self.discard(u, t, Err(instance.step_error(failure))),
        }
    }

    /// `fmi2Reset` on every instance: back to the state after instantiation, start values
    /// included, so that [`Master::run`] can run again (start values set with
    /// [`Master::set_start`] are applied again by the next run).
    pub fn reset(&mut self) -> Result<()> {
        for u in &self.units {
            u.instance.reset()?;
        }
        Ok(())
    }

    /// Turns a Discard of `fmi2DoStep` into [`Discarded`]; passes other errors on.
    fn discard(&self, u: usize, t: f64, stepped: Result<()>) -> Result<Option<Discarded>> {
        match stepped {
            Ok(()) => Ok(None),
            Err(CosimError::Fmi {
                status: Status::Discard,
                instance,
                messages,
                ..
            }) => {
                let last_successful_time = self.units[u].instance.last_successful_time().ok();
                Ok(Some(Discarded {
                    instance,
                    step_start: t,
                    last_successful_time,
                    messages,
                }))
            }
            Err(other) => Err(other),
        }
    }
}

/// Times `fmi2DoStep` on every [`SampledClock::EVERY`]-th step only while steps are cheap, so that
/// the clock reads do not inflate the overhead they are meant to separate out; once the sampled
/// steps average more than [`SampledClock::EVERY_STEP_ABOVE`], every step is timed (for steps of
/// tens of microseconds that vary from step to step, extrapolating from a sample gave an overhead
/// estimate that was mostly noise). The steps are timed in [`Ticks`], converted to time at the end
/// with the rate measured over the whole loop against [`Instant`], which also times the loop.
#[derive(Debug)]
struct SampledClock {
    ticks: Ticks,
    /// When the stepping loop started, by both clocks.
    started: (Instant, u64),
    /// [`SampledClock::EVERY_STEP_ABOVE`] in ticks (rounded up), measured at the first decision.
    threshold: Option<u64>,
    sampled: u64,
    sampled_steps: usize,
    last_step: Option<usize>,
    /// Whether the sampled steps average more than [`SampledClock::EVERY_STEP_ABOVE`], so that
    /// every step is timed: decided after each timed call (only those change the averages), so
    /// that an untimed call costs one test.
    every_step: bool,
}

impl SampledClock {
    const EVERY: usize = 8;
    const EVERY_STEP_ABOVE: Duration = Duration::from_micros(2);

    /// A clock for a stepping loop that starts now.
    fn start() -> Self {
        let ticks = Ticks::new();
        SampledClock {
            started: (Instant::now(), ticks.now()),
            ticks,
            threshold: None,
            sampled: 0,
            sampled_steps: 0,
            last_step: None,
            every_step: false,
        }
    }

    #[inline(always)]
    fn time<T>(&mut self, step: usize, f: impl FnOnce() -> T) -> T {
        if !self.every_step && !step.is_multiple_of(Self::EVERY) {
            return f();
        }
        if self.last_step != Some(step) {
            self.last_step = Some(step);
            self.sampled_steps += 1;
        }
        let started = self.ticks.now();
        let result = f();
        self.sampled += self.ticks.now().wrapping_sub(started);
        self.every_step = self.sampled > self.threshold().saturating_mul(self.sampled_steps as u64);
        result
    }

    /// [`SampledClock::EVERY_STEP_ABOVE`] in ticks, at the rate since the loop started (at least
    /// one step: close enough for a threshold).
    #[inline]
    fn threshold(&mut self) -> u64 {
        if let Some(threshold) = self.threshold {
            return threshold;
        }
        let (at, at_ticks) = self.started;
        let elapsed = self.ticks.now().wrapping_sub(at_ticks) as f64;
        let ns = at.elapsed().as_nanos().max(1) as f64;
        let threshold = (elapsed / ns * Self::EVERY_STEP_ABOVE.as_nanos() as f64).ceil() as u64;
        self.threshold = Some(threshold);
        threshold
    }

    /// The wall time of the loop and the estimated time in `fmi2DoStep` over its `steps` steps.
    fn finish(&self, steps: usize) -> (Duration, Duration) {
        let (total, total_ticks) = (
            self.started.0.elapsed(),
            self.ticks.now().wrapping_sub(self.started.1),
        );
        if self.sampled_steps == 0 || total_ticks == 0 {
            return (total, Duration::ZERO);
        }
        let sampled = total.mul_f64(self.sampled as f64 / total_ticks as f64);
        (
            total,
            sampled.mul_f64(steps as f64 / self.sampled_steps as f64),
        )
    }
}

/// The counter [`SampledClock`] reads: the CPU's time-stamp counter where it runs at a constant
/// rate (x86-64 with an invariant TSC), else [`Instant`] in nanoseconds. Every step of the plant
/// is timed (its ~2.6 us are above [`SampledClock::EVERY_STEP_ABOVE`]), two reads per step and
/// FMU, and a read's cost counts as the master's overhead: RDTSC took 18 ns on this project's
/// 2-core VM, `Instant::now` 46 ns (issue 11).
#[derive(Debug, Clone, Copy)]
struct Ticks {
    base: Instant,
    tsc: bool,
}

impl Ticks {
    fn new() -> Self {
        Ticks {
            base: Instant::now(),
            tsc: invariant_tsc(),
        }
    }

    #[inline]
    fn now(&self) -> u64 {
        #[cfg(target_arch = "x86_64")]
        if self.tsc {
            // SAFETY: RDTSC exists on every x86-64 CPU and only reads the counter.
            return unsafe { std::arch::x86_64::_rdtsc() };
        }
        self.base.elapsed().as_nanos() as u64
    }
}

/// Whether the time-stamp counter runs at a constant rate in every power state (CPUID leaf
/// 0x8000_0007, EDX bit 8, "invariant TSC"), so that ticks are proportional to wall time.
#[cfg(target_arch = "x86_64")]
fn invariant_tsc() -> bool {
    use std::arch::x86_64::__cpuid;
    // Leaf 0x8000_0007 is read only if the highest extended leaf (0x8000_0000, EAX) reaches it.
    __cpuid(0x8000_0000).eax >= 0x8000_0007 && __cpuid(0x8000_0007).edx & (1 << 8) != 0
}

#[cfg(not(target_arch = "x86_64"))]
fn invariant_tsc() -> bool {
    false
}

fn value_type(v: &Value) -> VarType {
    match v {
        Value::Real(_) => VarType::Real,
        Value::Integer(_) => VarType::Integer,
        Value::Boolean(_) => VarType::Boolean,
        Value::String(_) => VarType::String,
    }
}

fn set_values<'a>(
    instance: &Instance,
    values: impl Iterator<Item = &'a (u32, Value, bool)>,
) -> Result<()> {
    for (vr, value, _) in values {
        match value {
            Value::Real(v) => instance.set_real(&[*vr], &[*v])?,
            Value::Integer(v) => instance.set_integer(&[*vr], &[*v])?,
            Value::Boolean(v) => instance.set_boolean(&[*vr], &[*v])?,
            Value::String(v) => instance.set_string(&[*vr], &[v.as_str()])?,
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_connections_in_both_spellings() {
        let a: Connection = "plant.q -> controller.q".parse().unwrap();
        let b: Connection = "plant.q=controller.q".parse().unwrap();
        assert_eq!(a, b);
        assert_eq!(
            a.from,
            Endpoint {
                instance: "plant".into(),
                variable: "q".into()
            }
        );
        assert!(matches!(
            "plant.q".parse::<Connection>(),
            Err(ConnectionError::Form { .. })
        ));
        let e = "plant=controller.q".parse::<Connection>().unwrap_err();
        assert!(matches!(&e, ConnectionError::Endpoint { end, .. } if end == "plant"));
        assert!(e.to_string().contains("instance.variable"));
    }
}
