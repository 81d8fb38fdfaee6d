//! Time-varying simulation of an LPV closed loop with the scheduling parameters moving at their
//! rate bounds (docs/synthesis.md 3.3 last paragraph, 7.4 row iii-e).
//!
//! This is the independent a-posteriori check that the induced-L2 guarantee
//! `||e||_2 <= gamma ||d||_2` (every admissible trajectory, zero initial state) is not contradicted
//! along a fast trajectory. The ratio it measures is a *lower bound* on the induced norm of the
//! time-varying closed loop, so `ratio <= gamma` is necessary, not sufficient. The module knows
//! nothing about the problem: the caller supplies the raw generalized plant and the controller
//! (including its rho-dot term, e.g. [`crate::lpvsyn::LpvPoint::at`]) as closures of the parameters.
//!
//! - [`Trajectory`]: rho(t) and rho_dot(t) per parameter (triangle waves at the rate bound,
//!   sinusoids, constants, custom closures); [`check_trajectory`] measures it against [`Bounds`].
//! - [`Multisine`]: the deterministic disturbance (log-spaced tones with seeded phases from
//!   [`SplitMix64`], optional zero-mean doublets).
//! - [`simulate_lpv`] / [`try_simulate_lpv`]: the simulation, returning a serializable [`TvSim`].
//!
//! # Discretization
//!
//! Step `k` covers `[t_k, t_k + h]`. The plant and the controller are frozen at the step midpoint
//! `t_k + h/2` (rho and rho_dot of the trajectory there), the closed loop is built with
//! [`closed_loop`], and the state is advanced with the exact solution of that frozen linear system
//! for the disturbance held over the step ([`Hold::Zero`], `d = d(t_k)`) or interpolated linearly
//! between `d(t_k)` and `d(t_k + h)` ([`Hold::First`], the default). Both are exact for frozen
//! parameters (no explicit integration, so stiff loops with `||AK|| ~ 3e4` are no problem); the
//! midpoint freeze makes the time variation second-order accurate in `h`. Since only the response
//! to this step's input is needed, the input enters the exponential as the single column `B d_k`
//! (ZOH, the controller FMU's [`hssv::lpv::zoh::discretize`], size `n + 1`) or the two columns
//! `B d_k`, `B (d_{k+1} - d_k)` (FOH, [`foh_step`], size `n + 2`), independent of the number of
//! disturbance channels. Nothing is cached: every step rebuilds plant, controller, closed loop and
//! exponential.
//!
//! An optional unforced tail ([`SimOptions::tail`]) continues the run with `d = 0`: the state
//! must decay (evidence of stability along the trajectory, not just of a short run).
//!
//! # Norms
//!
//! `||d||_2` is the exact norm of the signal actually applied (piecewise constant for ZOH,
//! piecewise linear for FOH). `||e||_2` is the trapezoid rule per step on the frozen step's output
//! at both ends of the step, `e(t_k^+) = C x_k + D d_k` and `e(t_{k+1}^-) = C x_{k+1} + D d_{k+1}`
//! (`D d_k` for ZOH), so it is consistent with the simulated piecewise-frozen system and accurate to
//! `O(h^2)`.
//!
//! # Cost (measured, release build, shared 2-core VM at load ~2)
//!
//! A 26-state closed loop with 11 disturbance inputs (14-state plant, 12-state controller with
//! `||AK|| ~ 3e4` and a rho-dot term, both rebuilt every step), FOH, `h = 1.5e-3`: 20000 steps in
//! 2.4 s, 120 us per step, of which about 100 us is nalgebra's 28x28 matrix exponential (about
//! 22 times a 28x28 product). The Wu example (16 states, 5 inputs): 85-90 us per step, of which
//! about 52 us is the controller reconstruction by `Synthesis::controller` inside the caller's
//! closure and 44 us the 18x18 exponential.

use crate::analysis::{Controller, GenPlant, Ss, closed_loop};
use hssv::lpv::zoh::discretize;
use nalgebra::{DMatrix, DVector};
use std::convert::Infallible;
use std::fmt::Display;
use std::sync::Arc;
use std::time::Instant;

/// A tiny deterministic PRNG (Steele, Lea and Flood's SplitMix64), for reproducible phases.
#[derive(Debug, Clone)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` (53 random bits).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// The admissible set: the parameter box `[lo, hi]` and symmetric rate bounds `|rho_dot| <= rate`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Bounds {
    /// Lower ends of the box.
    pub lo: Vec<f64>,
    /// Upper ends of the box.
    pub hi: Vec<f64>,
    /// Rate bounds (positive).
    pub rate: Vec<f64>,
}

impl Bounds {
    /// From the three vectors (same length, `lo <= hi`, `rate > 0`; panics otherwise). A
    /// parameter with `lo == hi` is frozen (a single-point design).
    pub fn new(lo: &[f64], hi: &[f64], rate: &[f64]) -> Bounds {
        assert!(
            lo.len() == hi.len() && lo.len() == rate.len(),
            "Bounds: lengths differ"
        );
        assert!(
            lo.iter().zip(hi).all(|(l, h)| l <= h) && rate.iter().all(|r| *r > 0.0),
            "Bounds: need lo <= hi and rate > 0"
        );
        Bounds {
            lo: lo.to_vec(),
            hi: hi.to_vec(),
            rate: rate.to_vec(),
        }
    }

    /// Number of parameters.
    pub fn np(&self) -> usize {
        self.lo.len()
    }
}

/// A scalar trajectory `t -> (rho, rho_dot)`.
pub type ScalarFn = Arc<dyn Fn(f64) -> (f64, f64) + Send + Sync>;

/// One parameter's trajectory.
#[derive(Clone)]
pub enum Component {
    /// `rho = value`, `rho_dot = 0`.
    Constant(f64),
    /// `rho = centre + amplitude sin(omega t + phase)`.
    Sine {
        /// Centre.
        centre: f64,
        /// Amplitude.
        amplitude: f64,
        /// Angular frequency \[rad/s\].
        omega: f64,
        /// Phase \[rad\].
        phase: f64,
    },
    /// A triangle wave over `[lo, hi]` at speed `rate`, dwelling `dwell` at each end.
    ///
    /// One period `2 (hi - lo) / rate + 2 dwell`, laid out from the centre going up: rise to `hi`,
    /// dwell, fall to `lo`, dwell, rise to the centre. `phase` in `[0, 1)` is the fraction of the
    /// period already elapsed at `t = 0` (0: centre, rising; 0.5: centre, falling).
    /// `|rho_dot| = rate` except during the dwells (0 there).
    Triangle {
        /// Lower end.
        lo: f64,
        /// Upper end.
        hi: f64,
        /// Speed (`|rho_dot|` while moving).
        rate: f64,
        /// Time spent at each end per period \[s\].
        dwell: f64,
        /// Fraction of the period elapsed at `t = 0`.
        phase: f64,
    },
    /// A caller-supplied `t -> (rho, rho_dot)` with a label for reports.
    Custom(ScalarFn, String),
}

impl std::fmt::Debug for Component {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.describe())
    }
}

impl Component {
    /// `(rho, rho_dot)` at time `t`.
    pub fn eval(&self, t: f64) -> (f64, f64) {
        match self {
            Component::Constant(v) => (*v, 0.0),
            Component::Sine {
                centre,
                amplitude,
                omega,
                phase,
            } => {
                let a = omega * t + phase;
                (centre + amplitude * a.sin(), amplitude * omega * a.cos())
            }
            Component::Triangle {
                lo,
                hi,
                rate,
                dwell,
                phase,
            } => {
                let (lo, hi, rate, dwell) = (*lo, *hi, *rate, dwell.max(0.0));
                let run = (hi - lo) / rate; // time of one full sweep
                let period = 2.0 * run + 2.0 * dwell;
                let mid = 0.5 * (lo + hi);
                let s = (t / period + phase).rem_euclid(1.0) * period;
                // Segments: rise centre -> hi (run/2), dwell at hi, fall hi -> lo (run), dwell at
                // lo, rise lo -> centre (run/2).
                let b1 = 0.5 * run;
                let b2 = b1 + dwell;
                let b3 = b2 + run;
                let b4 = b3 + dwell;
                if s < b1 {
                    (mid + rate * s, rate)
                } else if s < b2 {
                    (hi, 0.0)
                } else if s < b3 {
                    (hi - rate * (s - b2), -rate)
                } else if s < b4 {
                    (lo, 0.0)
                } else {
                    ((lo + rate * (s - b4)).min(hi), rate)
                }
            }
            Component::Custom(f, _) => f(t),
        }
    }

    /// A one-line description.
    pub fn describe(&self) -> String {
        match self {
            Component::Constant(v) => format!("constant {v}"),
            Component::Sine {
                centre,
                amplitude,
                omega,
                phase,
            } => format!("{centre} + {amplitude} sin({omega} t + {phase})"),
            Component::Triangle {
                lo,
                hi,
                rate,
                dwell,
                phase,
            } => format!(
                "triangle [{lo}, {hi}] at rate {rate}, dwell {dwell} s, phase {phase}, period {} s",
                2.0 * (hi - lo) / rate + 2.0 * dwell
            ),
            Component::Custom(_, label) => format!("custom: {label}"),
        }
    }
}

/// A scheduling trajectory: one [`Component`] per parameter.
#[derive(Debug, Clone)]
pub struct Trajectory {
    /// Per parameter.
    pub components: Vec<Component>,
}

/// The golden ratio minus one, the "most irrational" number (used to detune periods).
const GOLDEN: f64 = 0.618_033_988_749_894_9;

impl Trajectory {
    /// From components.
    pub fn new(components: Vec<Component>) -> Trajectory {
        Trajectory { components }
    }

    /// One parameter, `rho = centre + amplitude sin(omega t)`. The Wu case of docs/synthesis.md 7.4
    /// (iii-e) is `sine(0, pi, 5 / pi)`: `|rho_dot|` peaks at `amplitude * omega = 5`.
    pub fn sine(centre: f64, amplitude: f64, omega: f64) -> Trajectory {
        Trajectory::new(vec![Component::Sine {
            centre,
            amplitude,
            omega,
            phase: 0.0,
        }])
    }

    /// Triangle waves covering the box of `b`, each parameter moving at exactly its rate bound.
    ///
    /// The choice: every parameter starts at the centre of its interval, parameter 0 rising,
    /// parameter 1 falling, and so on alternately. Parameter 0 sweeps end to end with no dwell
    /// (period `T_0 = 2 (hi - lo) / rate`). Parameter `j >= 1` also sweeps at its bound but dwells
    /// at each end so that its period is `T_j (1 + 0.1 frac(j * 0.618...))`, i.e. about 6 % longer
    /// than its natural period `T_j` for `j = 1`: the period ratio to parameter 0 is then not a
    /// ratio of small integers even when the natural periods are (e.g. 1:1), so a 2-parameter
    /// path precesses and fills the box instead of retracing one line, and the dwells sit the
    /// path in the corners of the box (the rate vertices of the synthesis) for a moment.
    /// Parameter `j >= 1` is at its rate bound a fraction `1 / (1 + 0.1 frac(j * 0.618...))` of
    /// the time (94 % for `j = 1`). A frozen parameter (`lo == hi`) stays constant.
    pub fn box_triangles(b: &Bounds) -> Trajectory {
        let comps = (0..b.np())
            .map(|j| {
                if b.hi[j] == b.lo[j] {
                    return Component::Constant(b.lo[j]);
                }
                let run = (b.hi[j] - b.lo[j]) / b.rate[j];
                let stretch = if j == 0 {
                    0.0
                } else {
                    0.1 * (j as f64 * GOLDEN).fract()
                };
                Component::Triangle {
                    lo: b.lo[j],
                    hi: b.hi[j],
                    rate: b.rate[j],
                    dwell: stretch * run,
                    phase: if j % 2 == 0 { 0.0 } else { 0.5 },
                }
            })
            .collect::<Vec<_>>();
        // With a dwell, centre-falling is still half a period in: (run + dwell) / (2 run + 2 dwell).
        Trajectory::new(comps)
    }

    /// Number of parameters.
    pub fn np(&self) -> usize {
        self.components.len()
    }

    /// `(rho, rho_dot)` at time `t`.
    pub fn eval(&self, t: f64) -> (Vec<f64>, Vec<f64>) {
        self.components.iter().map(|c| c.eval(t)).unzip()
    }

    /// A one-line description.
    pub fn describe(&self) -> String {
        self.components
            .iter()
            .enumerate()
            .map(|(j, c)| format!("rho{j}: {}", c.describe()))
            .collect::<Vec<_>>()
            .join("; ")
    }
}

/// The result of [`check_trajectory`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrajectoryCheck {
    /// `max_t |rho_dot_j(t)| / rate_j` per parameter (<= 1 when admissible).
    pub max_rate_ratio: Vec<f64>,
    /// Smallest value of each parameter.
    pub rho_min: Vec<f64>,
    /// Largest value of each parameter.
    pub rho_max: Vec<f64>,
    /// Largest excursion outside the box (0 when inside).
    pub max_excursion: f64,
    /// Every sample inside the box (to 1e-12 relative to the box size).
    pub inside: bool,
    /// Every rate ratio <= 1 + 1e-12 and inside.
    pub admissible: bool,
}

/// Samples the trajectory at `samples + 1` equally spaced times on `[t0, t1]` and measures the
/// rates and the box against `b`.
pub fn check_trajectory(
    traj: &Trajectory,
    b: &Bounds,
    t0: f64,
    t1: f64,
    samples: usize,
) -> TrajectoryCheck {
    assert_eq!(traj.np(), b.np(), "trajectory and bounds differ in size");
    let mut acc = Extent::new(b.np());
    for k in 0..=samples.max(1) {
        let t = t0 + (t1 - t0) * k as f64 / samples.max(1) as f64;
        let (r, rd) = traj.eval(t);
        acc.add(&r, &rd, b);
    }
    acc.check()
}

/// Running extent of the parameters and their rates.
struct Extent {
    rate: Vec<f64>,
    min: Vec<f64>,
    max: Vec<f64>,
    excursion: f64,
}

impl Extent {
    fn new(np: usize) -> Extent {
        Extent {
            rate: vec![0.0; np],
            min: vec![f64::INFINITY; np],
            max: vec![f64::NEG_INFINITY; np],
            excursion: 0.0,
        }
    }
    fn add(&mut self, r: &[f64], rd: &[f64], b: &Bounds) {
        for j in 0..r.len() {
            self.rate[j] = self.rate[j].max(rd[j].abs() / b.rate[j]);
            self.min[j] = self.min[j].min(r[j]);
            self.max[j] = self.max[j].max(r[j]);
            let out = (b.lo[j] - r[j]).max(r[j] - b.hi[j]).max(0.0);
            self.excursion = self.excursion.max(out / (b.hi[j] - b.lo[j]));
        }
    }
    fn check(self) -> TrajectoryCheck {
        let inside = self.excursion <= 1e-12;
        let admissible = inside && self.rate.iter().all(|r| *r <= 1.0 + 1e-12);
        TrajectoryCheck {
            max_rate_ratio: self.rate,
            rho_min: self.min,
            rho_max: self.max,
            max_excursion: self.excursion,
            inside,
            admissible,
        }
    }
}

/// One sinusoidal component `amplitude sin(omega t + phase)`.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Tone {
    /// Amplitude.
    pub amplitude: f64,
    /// Angular frequency \[rad/s\].
    pub omega: f64,
    /// Phase \[rad\].
    pub phase: f64,
}

/// A zero-mean step pair on one channel: `+amplitude` on `[start, start + width)`, `-amplitude`
/// on `[start + width, start + 2 width)`, 0 elsewhere.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Doublet {
    /// Channel index.
    pub channel: usize,
    /// Start time \[s\].
    pub start: f64,
    /// Width of each half \[s\].
    pub width: f64,
    /// Amplitude.
    pub amplitude: f64,
}

/// A deterministic multisine disturbance `d(t)` with optional doublets.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Multisine {
    /// Tones per channel.
    pub tones: Vec<Vec<Tone>>,
    /// Doublets (any channel).
    pub doublets: Vec<Doublet>,
}

impl Multisine {
    /// `rms.len()` channels with `tones_per_channel` tones each.
    ///
    /// The `nd * tones_per_channel` frequencies are spread log-uniformly over `[w_lo, w_hi]`
    /// (both ends included) and dealt round-robin (frequency `i` goes to channel `i mod nd`), so
    /// every channel spans the whole band and no two tones share a frequency. Each tone of
    /// channel `c` has amplitude `rms[c] sqrt(2 / tones_per_channel)` (the channel's RMS over a
    /// long window is then `rms[c]`) and a phase uniform in `[0, 2 pi)` drawn from
    /// [`SplitMix64`]`(seed)`, channel by channel, tone by tone.
    pub fn new(rms: &[f64], tones_per_channel: usize, band: (f64, f64), seed: u64) -> Multisine {
        let nd = rms.len();
        let k = tones_per_channel;
        let total = nd * k;
        let (w_lo, w_hi) = band;
        assert!(
            w_lo > 0.0 && w_hi >= w_lo,
            "Multisine: need 0 < w_lo <= w_hi"
        );
        let freq = |i: usize| {
            if total <= 1 {
                w_lo
            } else {
                w_lo * (w_hi / w_lo).powf(i as f64 / (total - 1) as f64)
            }
        };
        let mut rng = SplitMix64(seed);
        let tones = (0..nd)
            .map(|c| {
                (0..k)
                    .map(|q| Tone {
                        amplitude: rms[c] * (2.0 / k as f64).sqrt(),
                        omega: freq(q * nd + c),
                        phase: 2.0 * std::f64::consts::PI * rng.uniform(),
                    })
                    .collect()
            })
            .collect();
        Multisine {
            tones,
            doublets: Vec::new(),
        }
    }

    /// Adds `per_channel` doublets of half-width `width` and size `amplitude` to every channel, at
    /// start times uniform in `[window.0, window.1 - 2 width]` drawn from [`SplitMix64`]`(seed)`
    /// and signs drawn from it too. Each doublet has zero mean, so it adds no DC content.
    pub fn with_doublets(
        mut self,
        per_channel: usize,
        width: f64,
        amplitude: f64,
        window: (f64, f64),
        seed: u64,
    ) -> Multisine {
        let mut rng = SplitMix64(seed);
        let span = (window.1 - window.0 - 2.0 * width).max(0.0);
        for c in 0..self.nd() {
            for _ in 0..per_channel {
                let start = window.0 + span * rng.uniform();
                let sign = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                self.doublets.push(Doublet {
                    channel: c,
                    start,
                    width,
                    amplitude: sign * amplitude,
                });
            }
        }
        self
    }

    /// Number of channels.
    pub fn nd(&self) -> usize {
        self.tones.len()
    }

    /// `d(t)`.
    pub fn eval(&self, t: f64) -> DVector<f64> {
        let mut d = DVector::from_iterator(
            self.nd(),
            self.tones.iter().map(|ch| {
                ch.iter()
                    .map(|w| w.amplitude * (w.omega * t + w.phase).sin())
                    .sum::<f64>()
            }),
        );
        for p in &self.doublets {
            let s = t - p.start;
            if (0.0..p.width).contains(&s) {
                d[p.channel] += p.amplitude;
            } else if (p.width..2.0 * p.width).contains(&s) {
                d[p.channel] -= p.amplitude;
            }
        }
        d
    }
}

/// How the disturbance is represented over a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub enum Hold {
    /// Held at `d(t_k)` (zero-order hold).
    Zero,
    /// Linear from `d(t_k)` to `d(t_k + h)` (first-order hold, exact by the augmented exponential).
    First,
}

/// Options of [`simulate_lpv`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SimOptions {
    /// Step \[s\].
    pub h: f64,
    /// Duration \[s\] (rounded to a whole number of steps).
    pub duration: f64,
    /// Disturbance hold.
    pub hold: Hold,
    /// Divergence threshold on the closed-loop state 2-norm.
    pub max_state_norm: f64,
    /// Most samples kept in [`TvSim::series`].
    pub max_samples: usize,
    /// Unforced tail \[s\]: after `duration` the run goes on with `d = 0` for this long (the
    /// trajectory keeps moving). The state must then decay, the evidence that the states are
    /// bounded because the loop is stable along the trajectory and not merely because the run was
    /// short; `e` keeps being integrated, so the ratio covers the response that outlasts `d`.
    pub tail: f64,
}

impl SimOptions {
    /// Step and duration with the defaults: first-order hold, divergence at state norm 1e10,
    /// 2000 samples, no tail.
    pub fn new(h: f64, duration: f64) -> SimOptions {
        SimOptions {
            h,
            duration,
            hold: Hold::First,
            max_state_norm: 1e10,
            max_samples: 2000,
            tail: 0.0,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Status {
    /// Every step done.
    Completed,
    /// The state became non-finite or its norm exceeded [`SimOptions::max_state_norm`].
    Diverged {
        /// The step at whose end it was detected.
        step: usize,
        /// Its end time \[s\].
        t: f64,
        /// What was seen.
        reason: String,
    },
    /// A closure failed or the dimensions changed.
    Failed {
        /// The step.
        step: usize,
        /// Its start time \[s\].
        t: f64,
        /// The message.
        message: String,
    },
}

/// Decimated time series for plots.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct Series {
    /// Times \[s\].
    pub t: Vec<f64>,
    /// rho(t) per sample (one vector per sample).
    pub rho: Vec<Vec<f64>>,
    /// `|e(t)|` (2-norm over channels; `e(t_k^+)` of the step starting there, the last sample is
    /// the final `e(T^-)`).
    pub e_norm: Vec<f64>,
    /// `|d(t)|`.
    pub d_norm: Vec<f64>,
    /// Closed-loop state 2-norm.
    pub x_norm: Vec<f64>,
}

/// The result of [`simulate_lpv`].
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TvSim {
    /// The options used.
    pub options: SimOptions,
    /// [`Trajectory::describe`].
    pub trajectory: String,
    /// How it ended.
    pub status: Status,
    /// Steps done.
    pub steps: usize,
    /// Simulated time \[s\] (forced part and tail).
    pub t_end: f64,
    /// `||d||_2` over `[0, t_end]` (exact for the held / interpolated signal).
    pub d_l2: f64,
    /// `||e||_2` over `[0, t_end]` (trapezoid per step), tail included.
    pub e_l2: f64,
    /// `e_l2 / d_l2`.
    pub ratio: f64,
    /// `||e||_2` over the forced part `[0, duration]` only.
    pub e_l2_forced: f64,
    /// `e_l2_forced / d_l2` (the ratio without the tail; `<= ratio`).
    pub ratio_forced: f64,
    /// Largest closed-loop state 2-norm.
    pub max_state_norm: f64,
    /// Closed-loop state 2-norm at the end of the forced part (when `d` stops).
    pub forced_end_state_norm: f64,
    /// Final closed-loop state 2-norm (after the tail).
    pub final_state_norm: f64,
    /// Closed-loop states.
    pub n_states: usize,
    /// `max |rho_dot_j| / rate_j` over the values given to the controller (step midpoints).
    pub max_rate_ratio: Vec<f64>,
    /// Smallest parameter values used.
    pub rho_min: Vec<f64>,
    /// Largest parameter values used.
    pub rho_max: Vec<f64>,
    /// Every parameter value used was inside the box.
    pub inside_box: bool,
    /// Wall time \[s\].
    pub wall_time: f64,
    /// Wall time per step \[us\].
    pub us_per_step: f64,
    /// Decimated series.
    pub series: Series,
}

impl TvSim {
    /// Completed, inside the box, rates within bounds (1e-9 slack), and `ratio <= gamma`.
    pub fn consistent_with(&self, gamma: f64) -> bool {
        self.status == Status::Completed
            && self.inside_box
            && self.max_rate_ratio.iter().all(|r| *r <= 1.0 + 1e-9)
            && self.ratio <= gamma
    }
}

/// One exact step of `x' = A x + B u(t)` with `u` linear from `u0` to `u1` over `[0, h]`:
/// `x(h) = E11 x0 + E12` with `E = exp(M)`,
/// `M = [[h A, h B u0, h B (u1 - u0)], [0, 0, 0], [0, 1, 0]]` (augmented states `1` and `t / h`).
/// With `u1 = u0` this is the zero-order hold.
pub fn foh_step(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    x0: &DVector<f64>,
    u0: &DVector<f64>,
    u1: &DVector<f64>,
    h: f64,
) -> DVector<f64> {
    let n = a.nrows();
    let mut m = DMatrix::zeros(n + 2, n + 2);
    m.view_mut((0, 0), (n, n)).copy_from(&(a * h));
    m.view_mut((0, n), (n, 1)).copy_from(&(b * u0 * h));
    m.view_mut((0, n + 1), (n, 1))
        .copy_from(&(b * (u1 - u0) * h));
    m[(n + 1, n)] = 1.0;
    let e = m.exp();
    e.view((0, 0), (n, n)) * x0 + e.view((0, n), (n, 1))
}

/// [`try_simulate_lpv`] with infallible closures.
pub fn simulate_lpv(
    opt: &SimOptions,
    traj: &Trajectory,
    bounds: &Bounds,
    mut plant_at: impl FnMut(&[f64]) -> GenPlant,
    mut controller_at: impl FnMut(&[f64], &[f64]) -> Controller,
    disturbance: impl FnMut(f64) -> DVector<f64>,
) -> TvSim {
    try_simulate_lpv(
        opt,
        traj,
        bounds,
        |r| Ok::<_, Infallible>(plant_at(r)),
        |r, rd| Ok(controller_at(r, rd)),
        disturbance,
    )
}

/// Simulates the closed loop of `plant_at(rho)` (raw generalized plant, D22 = 0) and
/// `controller_at(rho, rho_dot)` along `traj` from zero initial state, driven by
/// `disturbance(t)` (length `nd`), with step `opt.h` for `opt.duration` (module doc: midpoint
/// freeze, exact ZOH/FOH of the frozen step, norms). A failing closure, a change of dimensions or
/// a refused ZOH discretization ends the run with [`Status::Failed`] (whose message is the
/// closure's error text), divergence with [`Status::Diverged`]; the figures then cover the steps
/// done. Never panics on a bad system.
pub fn try_simulate_lpv<E: Display>(
    opt: &SimOptions,
    traj: &Trajectory,
    bounds: &Bounds,
    mut plant_at: impl FnMut(&[f64]) -> Result<GenPlant, E>,
    mut controller_at: impl FnMut(&[f64], &[f64]) -> Result<Controller, E>,
    mut disturbance: impl FnMut(f64) -> DVector<f64>,
) -> TvSim {
    assert_eq!(
        traj.np(),
        bounds.np(),
        "trajectory and bounds differ in size"
    );
    let start = Instant::now();
    let h = opt.h;
    let steps_forced = (opt.duration / h).round().max(0.0) as usize;
    let steps_planned = steps_forced + (opt.tail / h).round().max(0.0) as usize;
    let stride = steps_planned.div_ceil(opt.max_samples.max(2) - 1).max(1);
    let mut ext = Extent::new(bounds.np());
    let mut series = Series::default();
    let (mut e2, mut d2) = (0.0f64, 0.0f64);
    let (mut xmax, mut status) = (0.0f64, Status::Completed);
    let mut x: Option<DVector<f64>> = None;
    let mut d0 = disturbance(0.0);
    let mut steps = 0;
    let mut last_e = 0.0;
    let (mut e2_forced, mut x_forced) = (0.0f64, 0.0f64);
    let push = |series: &mut Series, t: f64, e: f64, d: f64, xn: f64| {
        series.t.push(t);
        series.rho.push(traj.eval(t).0);
        series.e_norm.push(e);
        series.d_norm.push(d);
        series.x_norm.push(xn);
    };
    for k in 0..steps_planned {
        let t0 = k as f64 * h;
        let tm = t0 + 0.5 * h;
        let t1 = (k + 1) as f64 * h;
        let (rho, rho_dot) = traj.eval(tm);
        ext.add(&rho, &rho_dot, bounds);
        let cl = match frozen(&rho, &rho_dot, &mut plant_at, &mut controller_at) {
            Ok(cl) => cl,
            Err(message) => {
                status = Status::Failed {
                    step: k,
                    t: t0,
                    message,
                };
                break;
            }
        };
        let xs = x.take().unwrap_or_else(|| DVector::zeros(cl.n()));
        if xs.len() != cl.n() || cl.b.ncols() != d0.len() {
            status = Status::Failed {
                step: k,
                t: t0,
                message: format!(
                    "dimensions: closed loop {} states, {} inputs; state {}, disturbance {}",
                    cl.n(),
                    cl.b.ncols(),
                    xs.len(),
                    d0.len()
                ),
            };
            x = Some(xs);
            break;
        }
        if k == steps_forced {
            // The tail: d stops (a jump for FOH too; the norms are of the applied signal).
            e2_forced = e2;
            x_forced = xs.norm();
            d0.fill(0.0);
        }
        let d1 = if k < steps_forced {
            disturbance(t1)
        } else {
            DVector::zeros(d0.len())
        };
        let ea = &cl.c * &xs + &cl.d * &d0;
        if k % stride == 0 {
            push(&mut series, t0, ea.norm(), d0.norm(), xs.norm());
        }
        let (xn, eb, dd) = match opt.hold {
            Hold::Zero => {
                let bu = &cl.b * &d0;
                let (ad, bd) = match discretize(
                    &cl.a,
                    &DMatrix::from_column_slice(bu.len(), 1, bu.as_slice()),
                    h,
                ) {
                    Ok(z) => z,
                    Err(e) => {
                        status = Status::Failed {
                            step: k,
                            t: t0,
                            message: e.to_string(),
                        };
                        x = Some(xs);
                        break;
                    }
                };
                let xn = ad * &xs + bd.column(0);
                let eb = &cl.c * &xn + &cl.d * &d0;
                (xn, eb, h * d0.norm_squared())
            }
            Hold::First => {
                let xn = foh_step(&cl.a, &cl.b, &xs, &d0, &d1, h);
                let eb = &cl.c * &xn + &cl.d * &d1;
                let dd = h / 3.0 * (d0.norm_squared() + d0.dot(&d1) + d1.norm_squared());
                (xn, eb, dd)
            }
        };
        e2 += 0.5 * h * (ea.norm_squared() + eb.norm_squared());
        d2 += dd;
        last_e = eb.norm();
        steps = k + 1;
        let nx = xn.norm();
        xmax = xmax.max(nx);
        x = Some(xn);
        d0 = d1;
        if !nx.is_finite() || nx > opt.max_state_norm || !e2.is_finite() {
            status = Status::Diverged {
                step: k,
                t: t1,
                reason: format!(
                    "state norm {nx:.3e} (threshold {:.1e}), ||e||^2 {e2:.3e}",
                    opt.max_state_norm
                ),
            };
            break;
        }
    }
    let t_end = steps as f64 * h;
    let xf = x.as_ref().map_or(0.0, |v| v.norm());
    if steps <= steps_forced {
        e2_forced = e2;
        x_forced = xf;
    }
    if steps > 0 && status == Status::Completed {
        push(&mut series, t_end, last_e, d0.norm(), xf);
    }
    let (d_l2, e_l2, e_l2_forced) = (d2.sqrt(), e2.sqrt(), e2_forced.sqrt());
    let over = |e: f64| {
        if d_l2 > 0.0 {
            e / d_l2
        } else if e == 0.0 {
            0.0
        } else {
            f64::INFINITY
        }
    };
    let wall_time = start.elapsed().as_secs_f64();
    let chk = ext.check();
    TvSim {
        options: opt.clone(),
        trajectory: traj.describe(),
        status,
        steps,
        t_end,
        d_l2,
        e_l2,
        ratio: over(e_l2),
        e_l2_forced,
        ratio_forced: over(e_l2_forced),
        max_state_norm: xmax,
        forced_end_state_norm: x_forced,
        final_state_norm: xf,
        n_states: x.as_ref().map_or(0, |v| v.len()),
        max_rate_ratio: chk.max_rate_ratio,
        rho_min: chk.rho_min,
        rho_max: chk.rho_max,
        inside_box: chk.inside,
        wall_time,
        us_per_step: if steps > 0 {
            wall_time / steps as f64 * 1e6
        } else {
            0.0
        },
        series,
    }
}

/// The frozen closed loop at `(rho, rho_dot)`, with its own sanity checks.
fn frozen<E: Display>(
    rho: &[f64],
    rho_dot: &[f64],
    plant_at: &mut impl FnMut(&[f64]) -> Result<GenPlant, E>,
    controller_at: &mut impl FnMut(&[f64], &[f64]) -> Result<Controller, E>,
) -> Result<Ss, String> {
    let p = plant_at(rho).map_err(|e| format!("plant at {rho:?}: {e}"))?;
    let k = controller_at(rho, rho_dot)
        .map_err(|e| format!("controller at {rho:?}, rho_dot {rho_dot:?}: {e}"))?;
    let nk = k.ak.nrows();
    if k.ak.ncols() != nk
        || k.bk.shape() != (nk, p.ny)
        || k.ck.shape() != (p.nu, nk)
        || k.dk.shape() != (p.nu, p.ny)
    {
        return Err(format!(
            "controller shapes AK {:?} BK {:?} CK {:?} DK {:?} do not fit nu {} ny {}",
            k.ak.shape(),
            k.bk.shape(),
            k.ck.shape(),
            k.dk.shape(),
            p.nu,
            p.ny
        ));
    }
    if p.d22().iter().any(|v| *v != 0.0) {
        return Err(format!("plant at {rho:?} has D22 != 0"));
    }
    let cl = closed_loop(&p, &k);
    if cl.a.iter().chain(cl.b.iter()).any(|v| !v.is_finite()) {
        return Err(format!("non-finite closed loop at {rho:?}"));
    }
    Ok(cl)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::hinf_norm;

    fn no_controller(nu: usize, ny: usize) -> Controller {
        Controller {
            ak: DMatrix::zeros(0, 0),
            bk: DMatrix::zeros(0, ny),
            ck: DMatrix::zeros(nu, 0),
            dk: DMatrix::zeros(nu, ny),
        }
    }

    /// `x' = -a x + b d`, `e = x`: no control channels.
    fn first_order(a: f64, b: f64) -> GenPlant {
        let m = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
        GenPlant::from_parts(
            m(1, 1, &[-a]),
            &m(1, 1, &[b]),
            &DMatrix::zeros(1, 0),
            &m(1, 1, &[1.0]),
            &DMatrix::zeros(0, 1),
            &DMatrix::zeros(1, 1),
            &DMatrix::zeros(1, 0),
            &DMatrix::zeros(0, 1),
            &DMatrix::zeros(0, 0),
        )
    }

    fn unit_box() -> Bounds {
        Bounds::new(&[-1.0], &[1.0], &[1.0])
    }

    #[test]
    fn splitmix_reference_values() {
        // Reference outputs of SplitMix64 seeded with 1234567 (Vigna's splitmix64.c).
        let mut r = SplitMix64(1234567);
        assert_eq!(r.next_u64(), 6457827717110365317);
        assert_eq!(r.next_u64(), 3203168211198807973);
        let u = SplitMix64(7).uniform();
        assert!((0.0..1.0).contains(&u));
    }

    #[test]
    fn triangle_runs_at_the_rate_bound() {
        let b = Bounds::new(&[-3.0, 0.02], &[5.0, 0.035], &[4.0, 0.05]);
        let tr = Trajectory::box_triangles(&b);
        // Starts at the centre, parameter 0 rising, parameter 1 falling.
        let (r0, rd0) = tr.eval(0.0);
        assert!((r0[0] - 1.0).abs() < 1e-12 && rd0[0] == 4.0);
        assert!((r0[1] - 0.0275).abs() < 1e-12 && rd0[1] == -0.05);
        let chk = check_trajectory(&tr, &b, 0.0, 40.0, 100_000);
        assert!(chk.admissible, "{chk:?}");
        assert_eq!(chk.max_rate_ratio, vec![1.0, 1.0]);
        assert!((chk.rho_min[0] + 3.0).abs() < 1e-3 && (chk.rho_max[0] - 5.0).abs() < 1e-3);
        // Parameter 0 is always at its bound; parameter 1 except in its dwells.
        let mut moving = 0;
        let n = 100_000;
        for k in 0..n {
            let (r, rd) = tr.eval(40.0 * k as f64 / n as f64);
            assert_eq!(rd[0].abs(), 4.0);
            if rd[1] != 0.0 {
                assert_eq!(rd[1].abs(), 0.05);
                moving += 1;
            } else {
                assert!(r[1] == 0.02 || r[1] == 0.035);
            }
        }
        let frac = moving as f64 / n as f64;
        let expect = 1.0 / (1.0 + 0.1 * GOLDEN);
        assert!((frac - expect).abs() < 1e-3, "{frac} vs {expect}");
        // rho_dot is the derivative of rho away from the kinks.
        for k in 0..1000 {
            let t = 0.0137 * k as f64;
            let dt = 1e-7;
            let (rp, rd) = tr.eval(t + dt);
            let (rm, _) = tr.eval(t - dt);
            let (_, rd0) = tr.eval(t);
            for j in 0..2 {
                let fd = (rp[j] - rm[j]) / (2.0 * dt);
                if rd[j] == rd0[j] && tr.eval(t - dt).1[j] == rd0[j] {
                    assert!((fd - rd0[j]).abs() < 1e-5 * b.rate[j], "t {t} j {j}");
                }
            }
        }
        // The Wu sinusoid peaks at the bound 5.
        let pi = std::f64::consts::PI;
        let s = Trajectory::sine(0.0, pi, 5.0 / pi);
        let chk = check_trajectory(&s, &Bounds::new(&[-pi], &[pi], &[5.0]), 0.0, 30.0, 30_000);
        assert!(chk.admissible && (chk.max_rate_ratio[0] - 1.0).abs() < 1e-9);
        // And a too fast one is flagged.
        let f = Trajectory::sine(0.0, 1.0, 2.0);
        let chk = check_trajectory(&f, &unit_box(), 0.0, 10.0, 1000);
        assert!(chk.inside && !chk.admissible && (chk.max_rate_ratio[0] - 2.0).abs() < 1e-6);
    }

    #[test]
    fn multisine_is_deterministic_and_has_the_requested_rms() {
        let m = Multisine::new(&[1.0, 2.0], 6, (0.5, 20.0), 42);
        assert_eq!(m, Multisine::new(&[1.0, 2.0], 6, (0.5, 20.0), 42));
        assert_ne!(m, Multisine::new(&[1.0, 2.0], 6, (0.5, 20.0), 43));
        let mut w: Vec<f64> = m.tones.iter().flatten().map(|t| t.omega).collect();
        w.sort_by(f64::total_cmp);
        assert!((w[0] - 0.5).abs() < 1e-12 && (w[11] - 20.0).abs() < 1e-9);
        let r = w[1] / w[0];
        assert!(w.windows(2).all(|p| (p[1] / p[0] - r).abs() < 1e-9));
        let (n, t_end) = (200_000, 2000.0);
        let mut s = [0.0; 2];
        for k in 0..n {
            let d = m.eval(t_end * k as f64 / n as f64);
            s[0] += d[0] * d[0] / n as f64;
            s[1] += d[1] * d[1] / n as f64;
        }
        assert!((s[0].sqrt() - 1.0).abs() < 0.02 && (s[1].sqrt() - 2.0).abs() < 0.04);
        // Doublets have zero mean.
        let q = Multisine::new(&[0.0], 1, (1.0, 1.0), 1).with_doublets(3, 0.5, 2.0, (0.0, 10.0), 9);
        let mut mean = 0.0;
        for k in 0..100_000 {
            mean += q.eval(10.0 * k as f64 / 1e5)[0] * 1e-4;
        }
        assert!(mean.abs() < 1e-3, "{mean}");
        assert!(q.doublets.iter().all(|p| p.start + 1.0 <= 10.0));
    }

    #[test]
    fn zoh_and_foh_match_analytic_responses() {
        let (a, b) = (2.0, 3.0);
        let cons = Trajectory::new(vec![Component::Constant(0.0)]);
        let run = |hold: Hold, d: fn(f64) -> f64, h: f64| {
            let mut o = SimOptions::new(h, 4.0);
            o.hold = hold;
            o.max_samples = 100_000;
            simulate_lpv(
                &o,
                &cons,
                &unit_box(),
                |_| first_order(a, b),
                |_, _| no_controller(0, 0),
                |t| DVector::from_element(1, d(t)),
            )
        };
        // Unit step, ZOH: exact samples.
        let s = run(Hold::Zero, |_| 1.0, 0.01);
        assert_eq!(s.status, Status::Completed);
        assert_eq!(s.steps, 400);
        assert_eq!(s.series.t.len(), 401);
        for (t, e) in s.series.t.iter().zip(&s.series.e_norm) {
            let exact = b / a * (1.0 - (-a * t).exp());
            assert!((e - exact).abs() < 1e-12, "t {t}: {e} vs {exact}");
        }
        let tt = 4.0;
        let e2 = (b / a).powi(2)
            * (tt - 2.0 * (1.0 - (-a * tt).exp()) / a + (1.0 - (-2.0 * a * tt).exp()) / (2.0 * a));
        assert!((s.e_l2 - e2.sqrt()).abs() / e2.sqrt() < 1e-4);
        assert!((s.d_l2 - 2.0).abs() < 1e-12);
        // Ramp, FOH: exact samples; ZOH is not.
        let ramp = |t: f64| b / a * (t - (1.0 - (-a * t).exp()) / a);
        let f = run(Hold::First, |t| t, 0.01);
        let z = run(Hold::Zero, |t| t, 0.01);
        let mut zerr: f64 = 0.0;
        for k in 0..f.series.t.len() {
            let t = f.series.t[k];
            assert!((f.series.e_norm[k] - ramp(t)).abs() < 1e-11, "t {t}");
            zerr = zerr.max((z.series.e_norm[k] - ramp(t)).abs());
        }
        assert!(zerr > 1e-3);
        // ||d||_2 of the ramp is exact for FOH: T^3 / 3.
        assert!((f.d_l2 - (64.0f64 / 3.0).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn the_tail_decays_and_counts_in_the_ratio() {
        let (a, b) = (2.0, 3.0);
        let cons = Trajectory::new(vec![Component::Constant(0.0)]);
        let mut o = SimOptions::new(1e-3, 2.0);
        o.tail = 3.0;
        let s = simulate_lpv(
            &o,
            &cons,
            &unit_box(),
            |_| first_order(a, b),
            |_, _| no_controller(0, 0),
            |_| DVector::from_element(1, 1.0),
        );
        assert_eq!(s.status, Status::Completed);
        assert_eq!(s.steps, 5000);
        // d = 1 on [0, 2] only (the FOH step into the tail jumps to 0).
        assert!((s.d_l2 - 2f64.sqrt()).abs() < 1e-12);
        let x_t = b / a * (1.0 - (-2.0 * a).exp());
        assert!((s.forced_end_state_norm - x_t).abs() < 1e-9);
        assert!((s.final_state_norm - x_t * (-3.0 * a).exp()).abs() < 1e-9);
        // The tail adds x_T^2 / (2 a) (less the remainder) to ||e||^2.
        let add = x_t * x_t / (2.0 * a) * (1.0 - (-6.0 * a).exp());
        assert!((s.e_l2.powi(2) - s.e_l2_forced.powi(2) - add).abs() < 1e-6);
        assert!(s.ratio > s.ratio_forced);
    }

    #[test]
    fn lti_ratio_is_below_and_near_the_hinf_norm() {
        // Plant x1' = x2, x2' = -w0^2 x1 + u + d, e = w0^2 x1, y = x2; controller u = -2 z w0 y:
        // a lightly damped closed loop with its peak near w0.
        let (w0, z) = (3.0, 0.1);
        let m = |r, c, v: &[f64]| DMatrix::from_row_slice(r, c, v);
        let p = GenPlant::from_parts(
            m(2, 2, &[0.0, 1.0, -w0 * w0, 0.0]),
            &m(2, 1, &[0.0, 1.0]),
            &m(2, 1, &[0.0, 1.0]),
            &m(1, 2, &[w0 * w0, 0.0]),
            &m(1, 2, &[0.0, 1.0]),
            &DMatrix::zeros(1, 1),
            &DMatrix::zeros(1, 1),
            &DMatrix::zeros(1, 1),
            &DMatrix::zeros(1, 1),
        );
        let k = Controller {
            ak: DMatrix::zeros(0, 0),
            bk: DMatrix::zeros(0, 1),
            ck: DMatrix::zeros(1, 0),
            dk: m(1, 1, &[-2.0 * z * w0]),
        };
        let hn = hinf_norm(&closed_loop(&p, &k), 1e-9);
        assert!((hn.value - 1.0 / (2.0 * z * (1.0 - z * z).sqrt())).abs() < 1e-6);
        let cons = Trajectory::new(vec![Component::Constant(0.0)]);
        let o = SimOptions::new(2e-3, 200.0);
        let sim = |d: &Multisine| {
            simulate_lpv(
                &o,
                &cons,
                &unit_box(),
                |_| p.clone(),
                |_, _| k.clone(),
                |t| d.eval(t),
            )
        };
        // A broadband multisine: below the norm.
        let broad = Multisine::new(&[1.0], 12, (0.1, 30.0), 5);
        let s = sim(&broad);
        assert!(s.ratio < hn.value, "{} vs {}", s.ratio, hn.value);
        // A single tone at the peak frequency: close to it (the transient costs a little).
        let tone = Multisine {
            tones: vec![vec![Tone {
                amplitude: 1.0,
                omega: hn.freq,
                phase: 0.0,
            }]],
            doublets: vec![],
        };
        let s = sim(&tone);
        eprintln!(
            "peak tone: ratio {:.5}, Hinf {:.5} at {:.4} rad/s; broadband ratio lower; {:.1} us/step",
            s.ratio, hn.value, hn.freq, s.us_per_step
        );
        assert!(s.ratio <= hn.value * (1.0 + 1e-6));
        assert!(s.ratio > 0.97 * hn.value, "{} vs {}", s.ratio, hn.value);
    }

    #[test]
    fn time_varying_midpoint_freeze_is_second_order() {
        // x' = -(1.5 + sin(rho)) x + d, rho = 2 sin(3 t), d = cos(5 t); reference by RK4 with a
        // tiny step on the exact time-varying system.
        let traj = Trajectory::sine(0.0, 2.0, 3.0);
        let bounds = Bounds::new(&[-2.0], &[2.0], &[6.0]);
        let d = |t: f64| (5.0 * t).cos();
        let f = |t: f64, x: f64| -(1.5 + (2.0 * (3.0 * t).sin()).sin()) * x + d(t);
        let t_end = 2.0;
        let nref = 200_000;
        let dt = t_end / nref as f64;
        let mut x = 0.0;
        for k in 0..nref {
            let t = k as f64 * dt;
            let k1 = f(t, x);
            let k2 = f(t + dt / 2.0, x + dt / 2.0 * k1);
            let k3 = f(t + dt / 2.0, x + dt / 2.0 * k2);
            let k4 = f(t + dt, x + dt * k3);
            x += dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
        }
        let err = |h: f64| {
            let s = simulate_lpv(
                &SimOptions::new(h, t_end),
                &traj,
                &bounds,
                |r| first_order(1.5 + r[0].sin(), 1.0),
                |_, _| no_controller(0, 0),
                |t| DVector::from_element(1, d(t)),
            );
            assert!(s.max_rate_ratio[0] <= 1.0 && s.inside_box);
            (s.series.e_norm.last().unwrap() - x.abs()).abs()
        };
        let (e1, e2) = (err(0.02), err(0.01));
        assert!(e1 < 1e-3, "{e1}");
        assert!(e1 / e2 > 3.5 && e1 / e2 < 4.5, "{e1} {e2}");
    }

    #[test]
    fn divergence_and_failure_are_reported() {
        let cons = Trajectory::new(vec![Component::Constant(0.0)]);
        let s = simulate_lpv(
            &SimOptions::new(0.01, 100.0),
            &cons,
            &unit_box(),
            |_| first_order(-1.0, 1.0),
            |_, _| no_controller(0, 0),
            |_| DVector::from_element(1, 1.0),
        );
        assert!(
            matches!(s.status, Status::Diverged { .. }),
            "{:?}",
            s.status
        );
        assert!(s.t_end < 30.0 && !s.consistent_with(1e300));
        let s = try_simulate_lpv(
            &SimOptions::new(0.01, 1.0),
            &cons,
            &unit_box(),
            |_| Ok(first_order(1.0, 1.0)),
            |_, _| Err("no controller here".to_string()),
            |_| DVector::from_element(1, 1.0),
        );
        assert!(matches!(s.status, Status::Failed { step: 0, .. }));
        // Wrong disturbance size.
        let s = simulate_lpv(
            &SimOptions::new(0.01, 1.0),
            &cons,
            &unit_box(),
            |_| first_order(1.0, 1.0),
            |_, _| no_controller(0, 0),
            |_| DVector::from_element(2, 1.0),
        );
        assert!(matches!(s.status, Status::Failed { .. }));
    }
}
