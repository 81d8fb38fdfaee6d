//! The closed loop: `HssvPlant.fmu` and `HssvLpvController.fmu` connected by name in the in-repo
//! master and flown through a [`Scenario`]; tracking metrics of the result.
//!
//! Stepping order (docs/fmi.md 1.7): in the default Gauss-Seidel order the plant steps first, then
//! the controller receives the plant's new outputs (p, q, r, V at t + h) and steps; the deflections
//! it computes at t + h reach the plant at its next step. So the measured rates reach the
//! controller without delay and the commands reach the plant one communication step (1 ms) late, as
//! a sampled controller with a one-sample computation delay. In Jacobi order both links are one
//! step late.

use crate::cosim::master::{Experiment, Master, Order};
use crate::cosim::{CosimError, Fmu, InstanceOptions, LogLevel};
use crate::plot::PlotError;
use crate::results::Table;
use crate::scenario::{Scenario, ScenarioError};
use std::path::Path;

/// Why a flight could not be flown or measured.
#[derive(Debug, thiserror::Error)]
pub enum FlightError {
    /// Loading, instantiating, connecting or running the FMUs failed.
    #[error(transparent)]
    Cosim(#[from] CosimError),
    /// The scenario's inputs cannot be tabulated.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The flight's table lacks a column the metrics need.
    #[error("the results have no column {0}")]
    MissingColumn(String),
}

/// What a flight produced.
#[derive(Debug, Clone)]
pub struct Flight {
    /// Every output of both instances (`plant.x`, `controller.y`), plus the references as applied
    /// (`p_ref`, `q_ref`, `r_ref`), time first.
    pub table: Table,
    /// Wall time per communication step of the whole loop (ns).
    pub ns_per_step: f64,
    /// Set when a step was discarded (the flight ended there).
    pub discarded: Option<String>,
}

/// The reference signals, in the order of the controller's inputs.
pub const REFERENCES: [&str; 3] = crate::lpv::data::REFERENCE_INPUTS;

/// Flies `scenario` with the given plant and controller FMUs (`.fmu` or unpacked folders).
pub fn fly(
    scenario: &Scenario,
    plant: &Path,
    controller: &Path,
    log_level: LogLevel,
) -> Result<Flight, FlightError> {
    let plant_fmu = Fmu::load(plant)?;
    let ctrl_fmu = Fmu::load(controller)?;
    fly_loaded(scenario, &plant_fmu, &ctrl_fmu, log_level)
}

/// Flies `scenario` with FMUs already loaded (a campaign worker loads them once and flies many
/// scenarios): fresh `plant` and `controller` instances, connected by name, every flight. This
/// is the one flight code; [`fly`] loads the FMUs and calls it.
pub fn fly_loaded(
    scenario: &Scenario,
    plant_fmu: &Fmu,
    ctrl_fmu: &Fmu,
    log_level: LogLevel,
) -> Result<Flight, FlightError> {
    let opts = InstanceOptions {
        log_level,
        ..Default::default()
    };
    let instances = vec![
        plant_fmu.instantiate("plant", &opts)?,
        ctrl_fmu.instantiate("controller", &opts)?,
    ];
    let mut master = Master::new(instances)?;
    master.connect_by_name()?;
    for (target, value) in scenario.start_values() {
        master.set_start(&target, &value)?;
    }
    let inputs = scenario.input_table()?;
    if let Some(table) = inputs.clone() {
        master.set_inputs(table)?;
    }
    let run = master.run(&Experiment {
        start_time: 0.0,
        stop_time: scenario.run.stop_time,
        step: scenario.run.step,
        order: Order::from(scenario.run.order),
        tolerance: None,
    })?;
    let mut table = run.recording.to_table();
    // The references as the controller saw them during each step (held from the step's start).
    let times: Vec<f64> = table.rows.iter().map(|r| r[0]).collect();
    for name in REFERENCES {
        let column = inputs
            .as_ref()
            .and_then(|t| t.names().iter().position(|n| n == name));
        table.names.push(name.to_string());
        for (row, &t) in table.rows.iter_mut().zip(&times) {
            let v = match (&inputs, column) {
                (Some(tab), Some(c)) => tab.interpolate(c, t),
                _ => 0.0,
            };
            row.push(v);
        }
    }
    Ok(Flight {
        table,
        ns_per_step: run.timing.per_step_ns(),
        discarded: run.discarded.map(|d| format!("{d:?}")),
    })
}

/// Tracking metrics of one reference step.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct StepMetrics {
    /// The reference (`p_ref`, `q_ref`, `r_ref`).
    pub reference: String,
    /// Start and end of the step (s).
    pub t_start: f64,
    /// End of the step (s).
    pub t_end: f64,
    /// Step amplitude (rad/s).
    pub amplitude: f64,
    /// 10 % to 90 % rise time (s); `None` when 90 % is never reached.
    pub rise_time: Option<f64>,
    /// Overshoot beyond the amplitude, relative to it (-).
    pub overshoot: f64,
    /// Mean error over the last 20 % of the step, relative to the amplitude (-).
    pub steady_state_error: f64,
    /// Largest |other body rate| during the step, relative to the amplitude (-): the peak rate
    /// on the other axes (the larger of the two).
    pub cross_coupling: f64,
    /// |error| at the end of the hold: `|1 - y/amplitude|` at the step's last sample (-).
    pub end_error: f64,
    /// Largest |other body rate| at the step's last sample, relative to the amplitude (-).
    pub cross_end: f64,
}

/// Metrics of a whole flight.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FlightMetrics {
    /// One entry per non-zero reference step.
    pub steps: Vec<StepMetrics>,
    /// Largest |commanded deflection − its initial value| per physical channel (rad).
    pub peak_actuator: Vec<(String, f64)>,
    /// Time with the transom planing on the cavity wall (s).
    pub time_in_planing: f64,
    /// The longest contiguous time any applied deflection (`plant.delta_*_act`) sat at its
    /// position limit, |delta| >= delta_max (1 - 1e-9) (s); 0 when the plant's applied
    /// deflections are not in the table.
    pub longest_at_limit: f64,
    /// The channel of [`FlightMetrics::longest_at_limit`] (`None` if none reached its limit).
    pub longest_at_limit_channel: Option<String>,
    /// The flight's judgement "stable": every rate finite and bounded (|p|, |q|, |r| at most
    /// [`STABLE_RATE_FACTOR`] times the largest |reference|, or 1 rad/s without references) and
    /// the tracking error not growing at the end (its peak over the last 10 % of the flight is at
    /// most its peak over the 10 % before, or below 5 % of the largest |reference|).
    pub stable: bool,
}

/// The bound on |body rate| relative to the largest |reference| above which a flight counts
/// as diverged (see [`FlightMetrics::stable`]).
pub const STABLE_RATE_FACTOR: f64 = 10.0;

/// The actuator position limit of the plant by default (`delta_max`, docs/interfaces.md 3) (rad).
pub const DEFAULT_DELTA_MAX: f64 = 0.35;

const RATES: [&str; 3] = ["plant.p", "plant.q", "plant.r"];
/// The physical channels, in the data file's normative order.
const CHANNELS: [&str; 6] = crate::lpv::data::PHYSICAL_CHANNELS;

/// Computes the tracking metrics of a flight's table, with the plant's default position limit
/// [`DEFAULT_DELTA_MAX`] for the time at the limit.
pub fn metrics(table: &Table) -> Result<FlightMetrics, FlightError> {
    metrics_with_limit(table, DEFAULT_DELTA_MAX)
}

/// Computes the tracking metrics of a flight's table; `delta_max` (rad) is the plant's position
/// limit, against which the applied deflections are judged.
pub fn metrics_with_limit(table: &Table, delta_max: f64) -> Result<FlightMetrics, FlightError> {
    let col = |n: &str| {
        table
            .column(n)
            .ok_or_else(|| FlightError::MissingColumn(n.to_string()))
    };
    let t = col("time")?;
    let rates: Vec<Vec<f64>> = RATES.iter().map(|n| col(n)).collect::<Result<_, _>>()?;
    let mut steps = Vec::new();
    for (axis, name) in REFERENCES.iter().enumerate() {
        let r = col(name)?;
        // Segments of constant, non-zero reference.
        let mut i = 0;
        while i < r.len() {
            let mut j = i;
            while j + 1 < r.len() && r[j + 1] == r[i] {
                j += 1;
            }
            let amp = r[i];
            if amp != 0.0 && j > i + 2 {
                let y = &rates[axis][i..=j];
                let ts = &t[i..=j];
                let rel: Vec<f64> = y.iter().map(|v| v / amp).collect();
                let t10 = ts
                    .iter()
                    .zip(&rel)
                    .find(|(_, v)| **v >= 0.1)
                    .map(|(t, _)| *t);
                let t90 = ts
                    .iter()
                    .zip(&rel)
                    .find(|(_, v)| **v >= 0.9)
                    .map(|(t, _)| *t);
                let tail = ((j - i + 1) / 5).max(1);
                let sse =
                    rel[rel.len() - tail..].iter().map(|v| 1.0 - v).sum::<f64>() / tail as f64;
                let coupling = (0..3)
                    .filter(|&k| k != axis)
                    .flat_map(|k| rates[k][i..=j].iter())
                    .fold(0.0f64, |m, v| m.max(v.abs()))
                    / amp.abs();
                steps.push(StepMetrics {
                    reference: name.to_string(),
                    t_start: t[i],
                    t_end: t[j],
                    amplitude: amp,
                    rise_time: t10.zip(t90).map(|(a, b)| b - a),
                    overshoot: (rel.iter().fold(f64::NEG_INFINITY, |m, v| m.max(*v)) - 1.0)
                        .max(0.0),
                    steady_state_error: sse,
                    cross_coupling: coupling,
                    end_error: (1.0 - rel[rel.len() - 1]).abs(),
                    cross_end: (0..3)
                        .filter(|&k| k != axis)
                        .fold(0.0f64, |m, k| m.max(rates[k][j].abs()))
                        / amp.abs(),
                });
            }
            i = j + 1;
        }
    }
    let mut peak_actuator = Vec::new();
    for ch in CHANNELS {
        let v = col(&format!("controller.{ch}"))?;
        let peak = v.iter().fold(0.0f64, |m, x| m.max((x - v[0]).abs()));
        peak_actuator.push((ch.to_string(), peak));
    }
    let f = col("plant.planing_force")?;
    let time_in_planing = t
        .windows(2)
        .zip(f.iter().skip(1))
        .filter(|(_, f)| **f != 0.0)
        .map(|(w, _)| w[1] - w[0])
        .fold(0.0, |a, b| a + b);
    // The longest run of samples at the limit, each sample counting the interval that ends at it
    // (the convention of time_in_planing).
    let at = delta_max * (1.0 - 1e-9);
    let (mut longest_at_limit, mut longest_at_limit_channel) = (0.0f64, None);
    for ch in CHANNELS {
        let Some(d) = table.column(&format!("plant.{ch}_act")) else {
            continue;
        };
        let mut run = 0.0;
        for k in 1..d.len() {
            if d[k].abs() >= at {
                run += t[k] - t[k - 1];
                if run > longest_at_limit {
                    longest_at_limit = run;
                    longest_at_limit_channel = Some(ch.to_string());
                }
            } else {
                run = 0.0;
            }
        }
    }
    let refs: Vec<Vec<f64>> = REFERENCES
        .iter()
        .map(|n| col(n))
        .collect::<Result<_, _>>()?;
    let scale = refs.iter().flatten().fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = if scale > 0.0 { scale } else { 1.0 };
    let n = t.len();
    let err = |k: usize| {
        (0..3).fold(0.0f64, |m, a| {
            let e = (refs[a][k] - rates[a][k]).abs();
            if e.is_nan() { f64::INFINITY } else { m.max(e) }
        })
    };
    let tenth = (n / 10).max(1);
    let peak = |r: std::ops::Range<usize>| r.map(err).fold(0.0f64, f64::max);
    let last = peak(n.saturating_sub(tenth)..n);
    let before = peak(n.saturating_sub(2 * tenth)..n.saturating_sub(tenth));
    let bounded = rates
        .iter()
        .flatten()
        .all(|v| v.is_finite() && v.abs() <= STABLE_RATE_FACTOR * scale);
    let stable = bounded && last.is_finite() && (last <= before || last <= 0.05 * scale);
    Ok(FlightMetrics {
        steps,
        peak_actuator,
        time_in_planing,
        longest_at_limit,
        longest_at_limit_channel,
        stable,
    })
}

/// Plots a flight: rates against references, the actuator commands, speed and planing.
pub fn plot(table: &Table, title: &str, path: &Path) -> Result<(), PlotError> {
    use crate::plot::Panel;
    let deg = 180.0 / std::f64::consts::PI;
    crate::plot::plot(
        table,
        title,
        &[
            Panel {
                title: "roll rate p and reference [deg/s]",
                columns: &["p_ref", "plant.p"],
                scale: deg,
            },
            Panel {
                title: "pitch rate q and reference [deg/s]",
                columns: &["q_ref", "plant.q"],
                scale: deg,
            },
            Panel {
                title: "yaw rate r and reference [deg/s]",
                columns: &["r_ref", "plant.r"],
                scale: deg,
            },
            Panel {
                title: "cavitator commands [deg]",
                columns: &["controller.delta_c_pitch", "controller.delta_c_yaw"],
                scale: deg,
            },
            Panel {
                title: "fin commands [deg]",
                columns: &[
                    "controller.delta_f1",
                    "controller.delta_f2",
                    "controller.delta_f3",
                    "controller.delta_f4",
                ],
                scale: deg,
            },
            Panel {
                title: "planing force [N]",
                columns: &["plant.planing_force"],
                scale: 1.0,
            },
        ],
        path,
    )
}
