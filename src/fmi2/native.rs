//! Native runs: a model driven through the same [`Instance`] the C functions use, without loading a
//! shared library. This is the "native" leg of the three-way agreement (native, in-repo master,
//! fmpy) and produces the reference results the packager ships.

use super::instance::Instance;
use super::model::{Access, Causality, FmuModel};
use super::types::Status;
use super::xml;
use crate::results::Table;
use std::cell::RefCell;
use std::path::Path;
use std::rc::Rc;

/// Why a native run failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum NativeError {
    /// The instance refused to instantiate.
    #[error("{0}")]
    Instantiate(super::instance::InstantiateError),
    /// A start value for a variable the model does not have.
    #[error("{model} has no variable {name}")]
    NoVariable {
        /// The model identifier.
        model: String,
        /// The name asked for.
        name: String,
    },
    /// A call did not return OK (start values, initialization, inputs, a step that errs).
    #[error("{what} failed: {}", .messages.join("; "))]
    Failed {
        /// What was being done (`setting V`, `initialization`, `doStep at t = 0.1`).
        what: String,
        /// Every message the instance had logged up to then.
        messages: Vec<String>,
    },
    /// [`NativeResult::completed`]: a step was discarded (the message logged with it).
    #[error("{0}")]
    Discarded(String),
}

/// A start value given by name.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Start {
    /// For a Real variable.
    Real(f64),
    /// For an Integer variable.
    Integer(i32),
    /// For a Boolean variable.
    Boolean(bool),
}

/// What a native run produced.
#[derive(Debug, Clone)]
pub struct NativeResult {
    /// `time` and every Real output, at the start time and after every step.
    pub table: Table,
    /// Messages the instance logged (status, text).
    pub log: Vec<(Status, String)>,
    /// Set when a step was discarded: the run ended early at the last successful time.
    pub discarded: Option<String>,
}

impl NativeResult {
    /// The table of a run that completed, or the discard message as the error.
    pub fn completed(self) -> Result<Table, NativeError> {
        match self.discarded {
            Some(d) => Err(NativeError::Discarded(d)),
            None => Ok(self.table),
        }
    }
}

/// Input values at a communication time: `(value reference, value)` of Real inputs.
pub type InputFn<'a> = &'a dyn Fn(f64) -> Vec<(u32, f64)>;

/// What to run: every field has a default (the DefaultExperiment, start values, no inputs, no
/// resources).
#[derive(Default, Clone, Copy)]
pub struct Run<'a> {
    /// Start values applied in the instantiated state.
    pub start: &'a [(&'a str, Start)],
    /// Stop time (s); the DefaultExperiment's when `None`.
    pub stop_time: Option<f64>,
    /// Communication step (s); the DefaultExperiment's when `None`.
    pub step: Option<f64>,
    /// Real inputs, applied like the in-repo master and fmpy apply an input table: at the start
    /// time in initialization mode, then before each `doStep` at the step's start time, held over
    /// the step (zero-order hold at the communication points). Without them inputs stay at their
    /// start values.
    pub inputs: Option<InputFn<'a>>,
    /// The unpacked `resources/` directory the instance gets (models that need resources).
    pub resources: Option<&'a Path>,
}

/// Runs `M` from `start_time` to `stop_time` with communication step `step` (the DefaultExperiment
/// where `None`), after applying `start` values in the instantiated state, inputs held at their
/// start values.
pub fn simulate<M: FmuModel>(
    start: &[(&str, Start)],
    stop_time: Option<f64>,
    step: Option<f64>,
) -> Result<NativeResult, NativeError> {
    run::<M>(&Run {
        start,
        stop_time,
        step,
        ..Run::default()
    })
}

/// Runs `M` as `opts` says.
pub fn run<M: FmuModel>(opts: &Run<'_>) -> Result<NativeResult, NativeError> {
    let Run {
        start,
        stop_time,
        step,
        inputs,
        resources,
    } = *opts;
    let info = M::info();
    let (t0, t1, h) = (
        info.start_time,
        stop_time.unwrap_or(info.stop_time),
        step.unwrap_or(info.step_size),
    );
    let log: Rc<RefCell<Vec<(Status, String)>>> = Rc::default();
    let sink = log.clone();
    let guid = xml::guid::<M>();
    // A plain absolute path is a resource location the instance accepts as it is.
    let location = resources.map(|p| p.to_string_lossy().into_owned());
    let mut inst = Instance::<M>::instantiate(
        "native",
        true,
        Some(&guid),
        &guid,
        location.as_deref(),
        false,
        Box::new(move |s, _c, m| sink.borrow_mut().push((s, m.to_string()))),
    )
    .map_err(NativeError::Instantiate)?;
    let fail = |what: &str, log: &Rc<RefCell<Vec<(Status, String)>>>| NativeError::Failed {
        what: what.to_string(),
        messages: log.borrow().iter().map(|(_, m)| m.clone()).collect(),
    };
    for (name, value) in start {
        let Some(v) = inst.table().by_name(name) else {
            return Err(NativeError::NoVariable {
                model: info.model_identifier.to_string(),
                name: name.to_string(),
            });
        };
        let vr = v.vr;
        let s = match value {
            Start::Real(x) => inst.set_real(&[vr], &[*x]),
            Start::Integer(x) => inst.set_integer(&[vr], &[*x]),
            Start::Boolean(x) => inst.set_boolean(&[vr], &[*x]),
        };
        if s != Status::Ok {
            return Err(fail(&format!("setting {name}"), &log));
        }
    }
    let apply = |inst: &mut Instance<M>, t: f64| -> Status {
        let Some(f) = inputs else {
            return Status::Ok;
        };
        let (vrs, values): (Vec<u32>, Vec<f64>) = f(t).into_iter().unzip();
        inst.set_real(&vrs, &values)
    };
    if inst.setup_experiment(t0, Some(t1)) != Status::Ok
        || inst.enter_initialization_mode() != Status::Ok
        || apply(&mut inst, t0) != Status::Ok
        || !matches!(
            inst.exit_initialization_mode(),
            Status::Ok | Status::Warning
        )
    {
        return Err(fail("initialization", &log));
    }
    let outputs: Vec<(String, u32)> = inst
        .table()
        .vars
        .iter()
        .filter(|v| v.causality == Causality::Output && matches!(v.access, Access::Real { .. }))
        .map(|v| (v.name.to_string(), v.vr))
        .collect();
    let vrs: Vec<u32> = outputs.iter().map(|o| o.1).collect();
    let mut names = vec!["time".to_string()];
    names.extend(outputs.iter().map(|o| o.0.clone()));
    let mut table = Table::new(names);
    let mut values = vec![0.0; vrs.len()];
    let mut record = |inst: &mut Instance<M>, t: f64, table: &mut Table| {
        inst.get_real(&vrs, &mut values);
        let mut row = vec![t];
        row.extend_from_slice(&values);
        table.rows.push(row);
    };
    record(&mut inst, t0, &mut table);
    let n = ((t1 - t0) / h).round() as u64;
    let mut discarded = None;
    for k in 0..n {
        // Communication points start + k h, as fmpy computes them, so rows line up with its results.
        let t = t0 + k as f64 * h;
        let t_next = t0 + (k + 1) as f64 * h;
        if apply(&mut inst, t) != Status::Ok {
            return Err(fail(&format!("setting the inputs at t = {t}"), &log));
        }
        match inst.do_step(inst.time(), t_next - inst.time()) {
            // A Warning (e.g. the controller clamping a scheduling parameter) is a completed step.
            Status::Ok | Status::Warning => record(&mut inst, t_next, &mut table),
            Status::Discard => {
                discarded = log.borrow().last().map(|m| m.1.clone());
                break;
            }
            _ => return Err(fail(&format!("doStep at t = {t}"), &log)),
        }
    }
    let log = log.borrow().clone();
    Ok(NativeResult {
        table,
        log,
        discarded,
    })
}
