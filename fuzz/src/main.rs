//! `hssv-fuzz`: random call sequences of the 34 FMI 2.0 functions against the shipped FMUs
//! (issue 13 item 5), with random and adversarial arguments, checking invariants after every call.
//!
//! ```sh
//! cargo run --release -p fmu-build                                  # the FMUs under target/fmu/
//! cargo run --release -p hssv-fuzz -- --seconds 3600 --seed 1       # an hour, all three FMUs
//! cargo run --release -p hssv-fuzz -- --replay 1:4711               # one sequence again, traced
//! cargo run --release -p hssv-fuzz -- --fmu old/HssvPlant.fmu --no-lying-lengths   # past a known defect
//! ```
//!
//! Each sequence prints `sequence SEED:N` to stderr before it starts, so after a crash the last
//! such line names the sequence to replay (with the same `--fmu`, `--calls` and
//! `--no-lying-lengths` arguments); a replay prints every call as it is made.
//!
//! Each sequence instantiates one to three instances of one FMU (and sometimes one of another FMU,
//! to have a foreign handle) and makes up to `--calls` calls chosen from a byte stream seeded by
//! (seed, sequence number), decoded with `arbitrary`. Arguments are mostly valid (known value
//! references, in-domain values, the right communication point) so sequences get deep, and
//! otherwise adversarial: NULL pointers with non-zero lengths, a lying `nvr` behind an unknown first
//! reference, NaN and infinite values, values outside the declared min/max, wrong times and steps,
//! FMU states of other instances, freed states and handles, corrupted serialized states.
//!
//! Invariants (a violation prints the seed, the sequence and its trace, and exits with status 1; a
//! crash or abort ends the process, which the CI test that spawns this binary reports; a call that
//! does not return within `--hang-seconds` makes the watchdog abort the process):
//! - every status is one of fmi2OK..fmi2Fatal; never fmi2Fatal (it means a panic inside the FMU);
//! - a call in a state where the standard does not allow it answers fmi2Error (the state table is
//!   written here from docs/fmi.md 1.5, independently of the shell's);
//! - a NULL array with a length above zero, an unknown value reference, a lying length, a foreign,
//!   freed or never-issued handle or FMU state, a corrupted serialized state answer fmi2Error;
//! - a non-finite or out-of-domain value is never accepted with fmi2OK;
//! - no Real comes back non-finite with fmi2OK (getters, directional derivatives, status values;
//!   every output is read after each successful Set and DoStep);
//! - in-domain inputs are accepted, reads of known variables answer fmi2OK, and a DoStep with valid
//!   arguments never answers fmi2Error (the models refuse what they cannot integrate with
//!   fmi2Discard and a reason);
//! - every non-OK status of a live instance comes with at least one logged message;
//! - a state saved with fmi2GetFMUstate, serialized and deserialized, continues bit for bit like
//!   the original run over the same inputs.
//!
//! What is not exercised, because it would be undefined behaviour in the fuzzer itself rather than
//! a test of the FMU: arrays shorter than their length when the first element is valid, dangling
//! pointers the FMU cannot know about (a freed handle whose address was reused by a new instance is
//! skipped), strings that are not NUL-terminated.

use arbitrary::Unstructured;
use hssv::cosim::ffi::{
    Component, FMI2_COSIMULATION, FMI2_FALSE, FMI2_TRUE, FmuStatePtr, Functions,
};
use hssv::cosim::{Causality, Fmu, LogLevel, RawCallbacks, Status, VarType};
use std::ffi::{CString, c_char, c_int};
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

/// The lie told by adversarial lengths: 2^40 elements.
const HUGE: usize = 1 << 40;
/// A value reference no FMU of the project uses.
const UNKNOWN_VR: u32 = 987_654;

/// Command-line options.
struct Options {
    fmus: Vec<PathBuf>,
    seed: u64,
    sequences: Option<u64>,
    seconds: Option<f64>,
    calls: usize,
    hang_seconds: u64,
    replay: Option<(u64, u64)>,
    lies: bool,
}

fn usage() -> ! {
    eprintln!(
        "usage: hssv-fuzz [--fmu FILE.fmu]... [--seed N] [--sequences N] [--seconds S] [--calls N]\n\
         \x20                [--hang-seconds S] [--replay SEED:SEQUENCE] [--no-lying-lengths]\n\
         Default: every target/fmu/*.fmu, seed 1, 200 sequences, 120 calls per sequence."
    );
    std::process::exit(2)
}

fn parse_options() -> Options {
    let mut o = Options {
        fmus: Vec::new(),
        seed: 1,
        sequences: None,
        seconds: None,
        calls: 120,
        hang_seconds: 60,
        replay: None,
        lies: true,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().unwrap_or_else(|| usage());
        match a.as_str() {
            "--fmu" => o.fmus.push(PathBuf::from(val())),
            "--seed" => o.seed = val().parse().unwrap_or_else(|_| usage()),
            "--sequences" => o.sequences = Some(val().parse().unwrap_or_else(|_| usage())),
            "--seconds" => o.seconds = Some(val().parse().unwrap_or_else(|_| usage())),
            "--calls" => o.calls = val().parse().unwrap_or_else(|_| usage()),
            "--no-lying-lengths" => o.lies = false,
            "--hang-seconds" => o.hang_seconds = val().parse().unwrap_or_else(|_| usage()),
            "--replay" => {
                let v = val();
                let (s, q) = v.split_once(':').unwrap_or_else(|| usage());
                o.replay = Some((
                    s.parse().unwrap_or_else(|_| usage()),
                    q.parse().unwrap_or_else(|_| usage()),
                ));
            }
            _ => usage(),
        }
    }
    if o.fmus.is_empty() {
        let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target/fmu");
        if let Ok(rd) = std::fs::read_dir(&dir) {
            let mut v: Vec<PathBuf> = rd
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
                .collect();
            v.sort();
            o.fmus = v;
        }
    }
    if o.fmus.is_empty() {
        eprintln!(
            "hssv-fuzz: no FMUs given and none under target/fmu/: run `cargo run --release -p fmu-build` first"
        );
        std::process::exit(2);
    }
    o
}

/// SplitMix64, for the byte streams the sequences are decoded from.
fn splitmix(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn bytes_for(seed: u64, sequence: u64, n: usize) -> Vec<u8> {
    let mut s = seed ^ sequence.wrapping_mul(0xA076_1D64_78BD_642F);
    let mut out = Vec::with_capacity(n + 8);
    while out.len() < n {
        out.extend_from_slice(&splitmix(&mut s).to_le_bytes());
    }
    out.truncate(n);
    out
}

/// One variable as the fuzzer needs it: value reference, type, causality, declared domain, start.
#[derive(Clone)]
struct Var {
    name: String,
    vr: u32,
    ty: VarType,
    causality: Causality,
    min: Option<f64>,
    max: Option<f64>,
    start: f64,
}

/// The FMUs under test, loaded once.
struct Target {
    fmu: Fmu,
    vars: Vec<Var>,
    outputs: Vec<u32>,
    inputs: Vec<usize>,
    step: f64,
}

/// `min` and `max` of every ScalarVariable, by name, from the model description's text (the
/// master's parser does not keep them).
fn bounds(xml: &str) -> std::collections::HashMap<String, (Option<f64>, Option<f64>)> {
    let attr = |chunk: &str, key: &str| -> Option<String> {
        let k = format!(" {key}=\"");
        let i = chunk.find(&k)? + k.len();
        let j = chunk[i..].find('"')?;
        Some(chunk[i..i + j].to_string())
    };
    xml.split("<ScalarVariable")
        .skip(1)
        .filter_map(|chunk| {
            let chunk = chunk.split("</ScalarVariable>").next()?;
            let name = attr(chunk, "name")?;
            let num = |k| attr(chunk, k).and_then(|s| s.parse().ok());
            Some((name, (num("min"), num("max"))))
        })
        .collect()
}

fn load_target(path: &PathBuf) -> Target {
    let fmu = Fmu::load(path).unwrap_or_else(|e| {
        eprintln!("hssv-fuzz: cannot load {}: {e}", path.display());
        std::process::exit(2)
    });
    let xml = std::fs::read_to_string(fmu.root().join("modelDescription.xml")).unwrap_or_default();
    let b = bounds(&xml);
    let md = fmu.model_description();
    let vars: Vec<Var> = md
        .variables
        .iter()
        .map(|v| {
            let (min, max) = b.get(&v.name).copied().unwrap_or((None, None));
            let start = match &v.start {
                Some(hssv::cosim::model_description::Value::Real(x)) => *x,
                Some(hssv::cosim::model_description::Value::Integer(x)) => f64::from(*x),
                Some(hssv::cosim::model_description::Value::Boolean(x)) => f64::from(u8::from(*x)),
                _ => 0.0,
            };
            Var {
                name: v.name.clone(),
                vr: v.value_reference,
                ty: v.ty,
                causality: v.causality,
                min,
                max,
                start,
            }
        })
        .collect();
    let outputs = vars
        .iter()
        .filter(|v| v.causality == Causality::Output && v.ty == VarType::Real)
        .map(|v| v.vr)
        .collect();
    let inputs = (0..vars.len())
        .filter(|&i| vars[i].causality == Causality::Input)
        .collect();
    let step = md.default_experiment.step_size.unwrap_or(1e-3);
    Target {
        fmu,
        vars,
        outputs,
        inputs,
        step,
    }
}

/// The call-sequence states of FMI 2.0 CS (docs/fmi.md 1.5), as the fuzzer predicts them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum St {
    Instantiated,
    Init,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

/// The function groups of the state table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Group {
    DebugLogging,
    Setup,
    EnterInit,
    ExitInit,
    Terminate,
    Get,
    Set,
    State,
    Derivative,
    DoStep,
    Status,
}

/// docs/fmi.md 1.5: in which states each group may be called. `None` means the standard's text is
/// not explicit (the FMU may answer either way; only crash-freedom and messages are checked).
fn allowed(g: Group, s: St) -> Option<bool> {
    use St::*;
    Some(match g {
        Group::DebugLogging => true,
        Group::Setup | Group::EnterInit => s == Instantiated,
        Group::ExitInit => s == Init,
        Group::Terminate => matches!(s, StepComplete | StepFailed),
        Group::Get => s != Instantiated,
        Group::Set => matches!(s, Instantiated | Init | StepComplete),
        // Get/Set/Free/(de)serialize FMU state: the table lists them for every state but Error,
        // where only SetFMUstate is named; the others are lenient there.
        Group::State => {
            if s == Error {
                return None;
            }
            true
        }
        Group::Derivative => {
            if s == Error {
                return None;
            }
            matches!(s, Init | StepComplete | StepFailed | Terminated)
        }
        Group::DoStep => s == StepComplete,
        Group::Status => {
            if s == Error {
                return None;
            }
            matches!(s, StepComplete | StepFailed | Terminated)
        }
    })
}

/// One live instance and what the fuzzer knows about it.
struct Inst {
    c: Component,
    cb: Box<RawCallbacks>,
    st: St,
    experiment: bool,
    time: f64,
    stop: Option<f64>,
    /// FMU states handed out by this instance and not freed.
    states: Vec<FmuStatePtr>,
    /// What was predicted when each of `states` was saved: (state, time, experiment set, stop).
    saved: Vec<(FmuStatePtr, St, f64, bool, Option<f64>)>,
    /// The state last passed to a successful SetFMUstate.
    restored: Option<FmuStatePtr>,
}

/// A violated invariant.
#[derive(Debug)]
struct Finding(String);

type Res<T = ()> = Result<T, Finding>;

fn fail<T>(msg: String) -> Res<T> {
    Err(Finding(msg))
}

/// Counters over the run.
#[derive(Default)]
struct Stats {
    sequences: u64,
    calls: u64,
    round_trips: u64,
    refusals: u64,
}

/// The state of one sequence.
struct Seq<'a> {
    t: &'a Target,
    other: &'a Target,
    insts: Vec<Inst>,
    /// Handles freed in this sequence (their address may be reused by a later instance).
    freed: Vec<Component>,
    /// FMU states freed in this sequence.
    freed_states: Vec<(usize, FmuStatePtr)>,
    /// An instance of another FMU, for foreign handles.
    foreign: Option<(Component, Box<RawCallbacks>)>,
    trace: Vec<String>,
    stats: &'a mut Stats,
    progress: &'a AtomicU64,
    /// Whether lying lengths are used (off to look past the first defect of an old shell).
    lies: bool,
    /// Print every call as it is made (replays: the trace survives a crash).
    verbose: bool,
}

fn status_of(raw: c_int, what: &str) -> Res<Status> {
    match Status::from_raw(raw) {
        Status::Fatal => fail(format!("{what}: fmi2Fatal (a panic inside the FMU?)")),
        Status::Pending => fail(format!("{what}: fmi2Pending from a synchronous FMU")),
        Status::Unknown(r) => fail(format!("{what}: status {r} is not an fmi2Status")),
        s => Ok(s),
    }
}

impl Seq<'_> {
    fn f(&self) -> &Functions {
        self.t.fmu.functions()
    }

    fn note(&mut self, s: String) {
        if self.verbose {
            eprintln!("  {s}");
        }
        self.stats.calls += 1;
        self.progress.fetch_add(1, Ordering::Relaxed);
        self.trace.push(s);
    }

    fn instantiate(&mut self, u: &mut Unstructured) -> Res {
        let cb = Box::new(RawCallbacks::new(LogLevel::Off));
        let guid = CString::new(self.t.fmu.model_description().guid.clone()).unwrap_or_default();
        let res = CString::new(self.t.fmu.resource_location()).unwrap_or_default();
        let bad = u.ratio(1, 6).unwrap_or(false);
        let kind = if bad {
            u.int_in_range(0..=4).unwrap_or(0)
        } else {
            99
        };
        let name = c"fuzzed";
        let wrong_guid = c"{00000000-0000-0000-0000-000000000000}";
        let (n, ty, g, r): (*const c_char, c_int, *const c_char, *const c_char) = match kind {
            0 => (
                std::ptr::null(),
                FMI2_COSIMULATION,
                guid.as_ptr(),
                res.as_ptr(),
            ),
            1 => (name.as_ptr(), 7, guid.as_ptr(), res.as_ptr()),
            2 => (
                name.as_ptr(),
                FMI2_COSIMULATION,
                wrong_guid.as_ptr(),
                res.as_ptr(),
            ),
            3 => (name.as_ptr(), 0, guid.as_ptr(), res.as_ptr()),
            4 => (
                name.as_ptr(),
                FMI2_COSIMULATION,
                std::ptr::null(),
                res.as_ptr(),
            ),
            _ => (
                name.as_ptr(),
                FMI2_COSIMULATION,
                guid.as_ptr(),
                res.as_ptr(),
            ),
        };
        let logging = if u.ratio(1, 4).unwrap_or(false) {
            FMI2_TRUE
        } else {
            FMI2_FALSE
        };
        // SAFETY: every string is NULL (tested) or NUL-terminated and outlives the call; the
        // callbacks live in `cb`, kept with the instance until after fmi2FreeInstance.
        let c = unsafe { (self.f().instantiate)(n, ty, g, r, cb.as_ptr(), FMI2_FALSE, logging) };
        self.note(format!("Instantiate(kind {kind}) -> {c:?}"));
        if bad {
            if !c.is_null() {
                return fail(format!(
                    "Instantiate with bad argument kind {kind} gave an instance"
                ));
            }
            if cb.sink().messages().is_empty() {
                return fail(format!("Instantiate refused kind {kind} without a message"));
            }
            return Ok(());
        }
        if c.is_null() {
            let log: Vec<String> = cb
                .sink()
                .messages()
                .iter()
                .map(|m| m.message.clone())
                .collect();
            return fail(format!(
                "Instantiate with valid arguments gave NULL: {log:?}"
            ));
        }
        self.freed.retain(|&p| p != c);
        self.insts.push(Inst {
            c,
            cb,
            st: St::Instantiated,
            experiment: false,
            time: 0.0,
            stop: None,
            states: Vec::new(),
            saved: Vec::new(),
            restored: None,
        });
        Ok(())
    }

    /// Whether instance `k` logged a message containing `text` since `mark`.
    fn logged(&self, k: usize, mark: u64, text: &str) -> bool {
        self.insts[k]
            .cb
            .sink()
            .since(mark)
            .iter()
            .any(|m| m.message.contains(text))
    }

    /// Checks a status against the prediction and moves the predicted state.
    fn expect(&mut self, k: usize, g: Group, what: &str, s: Status, mark: u64) -> Res {
        let st = self.insts[k].st;
        let logged = self.insts[k].cb.sink().since(mark);
        if s != Status::Ok && logged.is_empty() {
            return fail(format!("{what} in {st:?}: {s:?} without a logged message"));
        }
        match allowed(g, st) {
            Some(false) if s != Status::Error => {
                return fail(format!(
                    "{what} in {st:?}: the standard does not allow it, but it answered {s:?}"
                ));
            }
            _ => {}
        }
        if s == Status::Error {
            self.stats.refusals += 1;
            self.insts[k].st = St::Error;
        }
        Ok(())
    }

    fn pick_inst(&self, u: &mut Unstructured) -> Option<usize> {
        if self.insts.is_empty() {
            None
        } else {
            u.choose_index(self.insts.len()).ok()
        }
    }

    /// A value for variable `v`: mostly in its domain near its start, sometimes adversarial.
    fn value(&self, u: &mut Unstructured, v: &Var) -> (f64, bool) {
        let adversarial = u.ratio(1, 5).unwrap_or(false);
        if adversarial {
            let x = match u.int_in_range(0..=6).unwrap_or(0) {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => f64::NEG_INFINITY,
                3 => 1e308,
                4 => -1e308,
                5 => v.max.map_or(1e300, |m| m + 1.0 + m.abs()),
                _ => v.min.map_or(-1e300, |m| m - 1.0 - m.abs()),
            };
            let bad =
                !x.is_finite() || v.min.is_some_and(|m| x < m) || v.max.is_some_and(|m| x > m);
            return (x, bad);
        }
        let frac = f64::from(u.int_in_range(0u16..=1000).unwrap_or(500)) / 1000.0;
        let x = match (v.min, v.max) {
            // Inputs: within a little of the start, so that steps mostly stay valid.
            _ if v.causality == Causality::Input && u.ratio(3, 4).unwrap_or(true) => {
                let span = v.start.abs().max(0.01) * 0.05;
                let x = v.start + (2.0 * frac - 1.0) * span;
                x.clamp(v.min.unwrap_or(f64::MIN), v.max.unwrap_or(f64::MAX))
            }
            (Some(lo), Some(hi)) => lo + frac * (hi - lo),
            _ => v.start * (0.9 + 0.2 * frac),
        };
        (x, false)
    }

    fn one_call(&mut self, u: &mut Unstructured) -> Res {
        if (self.insts.is_empty() || u.ratio(1, 40).unwrap_or(false)) && self.insts.len() < 3 {
            return self.instantiate(u);
        }
        let Some(k) = self.pick_inst(u) else {
            return Ok(());
        };
        // Half of the calls follow the happy path from the predicted state, so that sequences
        // get deep (initialized, many steps, state round trips); the other half are any call.
        let op = if u.ratio(1, 2).unwrap_or(false) {
            match self.insts[k].st {
                St::Instantiated if !self.insts[k].experiment => 0,
                St::Instantiated => 1,
                St::Init => {
                    if u.ratio(1, 3).unwrap_or(false) {
                        8
                    } else {
                        2
                    }
                }
                St::StepComplete => match u.int_in_range(0u8..=9).unwrap_or(0) {
                    0 => 17,
                    1 => 8,
                    2 => 5,
                    _ => 12,
                },
                _ => 4,
            }
        } else {
            u.int_in_range(0u8..=27).unwrap_or(0)
        };
        let c = self.insts[k].c;
        let mark = self.insts[k].cb.sink().mark();
        let f = *self.f();
        // The predicted state may be made to follow the FMU's happy path.
        let st = self.insts[k].st;
        match op {
            0 => {
                let start = if u.ratio(1, 8).unwrap_or(false) {
                    f64::NAN
                } else {
                    0.0
                };
                let stop_def = u.ratio(1, 2).unwrap_or(false);
                let stop = if u.ratio(1, 8).unwrap_or(false) {
                    -1.0
                } else {
                    10.0
                };
                // SAFETY: c is a live instance of this library.
                let raw = unsafe {
                    (f.setup_experiment)(c, FMI2_FALSE, 0.0, start, i32::from(stop_def), stop)
                };
                let s = status_of(raw, "SetupExperiment")?;
                self.note(format!(
                    "[{k}] SetupExperiment({start}, {stop_def}, {stop}) -> {s:?}"
                ));
                let valid = start.is_finite() && (!stop_def || stop >= start);
                if allowed(Group::Setup, st) == Some(true) && valid && s != Status::Ok {
                    return fail(format!("SetupExperiment with valid arguments: {s:?}"));
                }
                if allowed(Group::Setup, st) == Some(true) && !valid && s == Status::Ok {
                    return fail(
                        "SetupExperiment accepted a non-finite start or stop < start".into(),
                    );
                }
                self.expect(k, Group::Setup, "SetupExperiment", s, mark)?;
                if s == Status::Ok {
                    let i = &mut self.insts[k];
                    i.experiment = true;
                    i.time = start;
                    i.stop = stop_def.then_some(stop);
                }
            }
            1 => {
                // SAFETY: live instance.
                let s = status_of(unsafe { (f.enter_initialization_mode)(c) }, "EnterInit")?;
                self.note(format!("[{k}] EnterInitializationMode -> {s:?}"));
                let ok_expected = st == St::Instantiated && self.insts[k].experiment;
                if ok_expected && s != Status::Ok {
                    return fail(format!(
                        "EnterInitializationMode after SetupExperiment: {s:?}"
                    ));
                }
                if st == St::Instantiated && !self.insts[k].experiment && s == Status::Ok {
                    return fail("EnterInitializationMode without SetupExperiment accepted".into());
                }
                self.expect(k, Group::EnterInit, "EnterInitializationMode", s, mark)?;
                if s == Status::Ok {
                    self.insts[k].st = St::Init;
                }
            }
            2 => {
                // SAFETY: live instance.
                let s = status_of(unsafe { (f.exit_initialization_mode)(c) }, "ExitInit")?;
                self.note(format!("[{k}] ExitInitializationMode -> {s:?}"));
                self.expect(k, Group::ExitInit, "ExitInitializationMode", s, mark)?;
                if matches!(s, Status::Ok | Status::Warning) {
                    self.insts[k].st = St::StepComplete;
                }
            }
            3 => {
                // SAFETY: live instance.
                let s = status_of(unsafe { (f.terminate)(c) }, "Terminate")?;
                self.note(format!("[{k}] Terminate -> {s:?}"));
                self.expect(k, Group::Terminate, "Terminate", s, mark)?;
                if s == Status::Ok {
                    self.insts[k].st = St::Terminated;
                }
            }
            4 => {
                // SAFETY: live instance.
                let s = status_of(unsafe { (f.reset)(c) }, "Reset")?;
                self.note(format!("[{k}] Reset -> {s:?}"));
                if s != Status::Ok {
                    return fail(format!("Reset in {st:?}: {s:?}"));
                }
                let i = &mut self.insts[k];
                i.st = St::Instantiated;
                i.experiment = false;
                i.time = 0.0;
                i.stop = None;
            }
            5..=7 => self.get(u, k, mark)?,
            8..=11 => self.set(u, k, mark)?,
            12..=15 => self.do_step(u, k, mark)?,
            16 => self.fmu_state(u, k, mark)?,
            17 => self.round_trip(u, k)?,
            18 => self.corrupt_state(u, k, mark)?,
            19 => self.status_query(u, k, mark)?,
            20 => self.derivatives(u, k, mark)?,
            21 => {
                let on = i32::from(u.ratio(1, 2).unwrap_or(false));
                let names = [
                    c"logEvents".as_ptr(),
                    c"logStatusError".as_ptr(),
                    c"noSuchCategory".as_ptr(),
                ];
                let (n, p) = match u.int_in_range(0..=3).unwrap_or(0) {
                    0 => (0, std::ptr::null()),
                    1 => (2, names.as_ptr()),
                    2 => (3, names.as_ptr()),
                    // A NULL array with a length, and a lying length behind an unknown name.
                    _ => {
                        if !self.lies || u.ratio(1, 2).unwrap_or(false) {
                            (3, std::ptr::null())
                        } else {
                            (HUGE, names[2..].as_ptr())
                        }
                    }
                };
                // SAFETY: live instance; the array holds n valid strings, except the NULL array
                // and the lie behind an unknown first name, which the FMU must refuse first.
                let s = status_of(
                    unsafe { (f.set_debug_logging)(c, on, n, p) },
                    "SetDebugLogging",
                )?;
                self.note(format!("[{k}] SetDebugLogging(n {n}) -> {s:?}"));
                let bad = n == 3 || n == HUGE;
                if bad && s == Status::Ok {
                    return fail(format!(
                        "SetDebugLogging with a bad category list (n {n}) answered OK"
                    ));
                }
                self.expect(k, Group::DebugLogging, "SetDebugLogging", s, mark)?;
            }
            22 => {
                // SAFETY: live instance.
                let s = status_of(unsafe { (f.cancel_step)(c) }, "CancelStep")?;
                self.note(format!("[{k}] CancelStep -> {s:?}"));
                if s != Status::Error {
                    return fail(format!("CancelStep without a pending step: {s:?}"));
                }
                self.expect(k, Group::DoStep, "CancelStep", s, mark)?;
            }
            23 => self.bad_handle(u)?,
            24 => self.free(u, k)?,
            _ => self.do_step(u, k, mark)?,
        }
        Ok(())
    }

    /// Reads every Real output after a call that changed the state: each must be finite when the
    /// read answers fmi2OK (and a refusal must say that a value is not finite).
    fn check_outputs(&mut self, k: usize, after: &str) -> Res {
        let f = *self.f();
        let c = self.insts[k].c;
        let vrs = &self.t.outputs;
        let mut out = vec![0.0; vrs.len()];
        let mark = self.insts[k].cb.sink().mark();
        // SAFETY: live instance; arrays of the outputs' length.
        let raw = unsafe { (f.get_real)(c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr()) };
        let s = status_of(raw, "GetReal(all outputs)")?;
        self.note(format!("[{k}] GetReal(all outputs) after {after} -> {s:?}"));
        match s {
            Status::Ok => match out.iter().position(|x| !x.is_finite()) {
                Some(i) => fail(format!(
                    "after {after}: output vr {} = {} returned with fmi2OK",
                    vrs[i], out[i]
                )),
                None => Ok(()),
            },
            _ => {
                let said = self.logged(k, mark, "not finite");
                // In initialization mode the outputs follow the values set so far; when those do
                // not allow an initial state yet (a sigma whose cavity does not clear the transom,
                // say), the read answers fmi2Warning with the previous values and says so.
                let stale = self.logged(k, mark, "could not be brought up to date");
                if s == Status::Error && said {
                    self.insts[k].st = St::Error;
                    Ok(())
                } else if s == Status::Warning && stale && self.insts[k].st == St::Init {
                    match out.iter().position(|x| !x.is_finite()) {
                        Some(i) => fail(format!(
                            "after {after}: output vr {} = {} returned with fmi2Warning",
                            vrs[i], out[i]
                        )),
                        None => Ok(()),
                    }
                } else {
                    fail(format!("after {after}: reading the outputs answered {s:?}"))
                }
            }
        }
    }

    fn get(&mut self, u: &mut Unstructured, k: usize, mark: u64) -> Res {
        let f = *self.f();
        let c = self.insts[k].c;
        let st = self.insts[k].st;
        let adversarial = u.ratio(1, 6).unwrap_or(false);
        let ty = u.int_in_range(0..=3).unwrap_or(0);
        let mut vrs: Vec<u32> = Vec::new();
        let n_pick = u.int_in_range(0..=6).unwrap_or(1);
        let of_type: Vec<&Var> = self
            .t
            .vars
            .iter()
            .filter(|v| match ty {
                0 => v.ty == VarType::Real,
                1 => v.ty == VarType::Integer,
                2 => v.ty == VarType::Boolean,
                _ => v.ty == VarType::String,
            })
            .collect();
        for _ in 0..n_pick {
            if let Ok(i) = u.choose_index(of_type.len().max(1))
                && let Some(v) = of_type.get(i)
            {
                vrs.push(v.vr);
            }
        }
        let mut kind = "valid";
        let mut n = vrs.len();
        let mut vp = vrs.as_ptr();
        let mut null_out = false;
        if adversarial {
            match u.int_in_range(0..=2).unwrap_or(0) {
                0 if self.lies => {
                    kind = "lying nvr";
                    vrs.insert(0, UNKNOWN_VR);
                    vp = vrs.as_ptr();
                    n = HUGE;
                }
                1 => {
                    kind = "NULL vr";
                    vp = std::ptr::null();
                    n = n.max(1);
                }
                _ => {
                    kind = "NULL value";
                    null_out = true;
                    n = n.max(1);
                    if vrs.is_empty() {
                        vrs.push(UNKNOWN_VR);
                        vp = vrs.as_ptr();
                    }
                }
            }
        }
        let len = vrs.len().max(1);
        let mut real = vec![0.0f64; len];
        let mut int = vec![0 as c_int; len];
        let mut string = vec![std::ptr::null::<c_char>(); len];
        // SAFETY: live instance; `vp` is NULL (tested) or has `n` valid elements, except the lying
        // length, whose first element is unknown so that the FMU must stop there; the output
        // arrays have as many elements as the FMU may write before it stops.
        let raw = unsafe {
            match ty {
                0 => (f.get_real)(
                    c,
                    vp,
                    n,
                    if null_out {
                        std::ptr::null_mut()
                    } else {
                        real.as_mut_ptr()
                    },
                ),
                1 => (f.get_integer)(
                    c,
                    vp,
                    n,
                    if null_out {
                        std::ptr::null_mut()
                    } else {
                        int.as_mut_ptr()
                    },
                ),
                2 => (f.get_boolean)(
                    c,
                    vp,
                    n,
                    if null_out {
                        std::ptr::null_mut()
                    } else {
                        int.as_mut_ptr()
                    },
                ),
                _ => (f.get_string)(
                    c,
                    vp,
                    n,
                    if null_out {
                        std::ptr::null_mut()
                    } else {
                        string.as_mut_ptr()
                    },
                ),
            }
        };
        let s = status_of(raw, "Get")?;
        self.note(format!("[{k}] Get(type {ty}, {kind}, n {n}) -> {s:?}"));
        if kind != "valid" && n > 0 && s == Status::Ok {
            return fail(format!("Get with {kind} answered OK"));
        }
        if s == Status::Ok
            && ty == 0
            && let Some(x) = real.iter().take(vrs.len()).find(|x| !x.is_finite())
        {
            return fail(format!("GetReal returned {x} with fmi2OK in {st:?}"));
        }
        if kind == "valid" && ty == 3 && n > 0 && s == Status::Ok {
            return fail("GetString of a variable that does not exist answered OK".into());
        }
        // Known references in a state that allows Get: the values, with fmi2OK, unless a value is
        // not finite (a parameter set outside its physical range makes calculated parameters NaN
        // before ExitInitializationMode refuses it): then fmi2Error saying so.
        let guarded = || self.logged(k, mark, "is not finite");
        // In initialization mode the outputs follow the values set so far, and a read answers
        // fmi2Warning (values kept, the reason logged) while those allow no initial state yet.
        let stale = || self.logged(k, mark, "could not be brought up to date");
        if kind == "valid"
            && ty < 3
            && allowed(Group::Get, st) == Some(true)
            && s != Status::Ok
            && !(s == Status::Error && guarded())
            && !(s == Status::Warning && st == St::Init && stale())
        {
            return fail(format!(
                "Get(type {ty}) of known variables in {st:?} answered {s:?}"
            ));
        }
        self.expect(k, Group::Get, "Get", s, mark)
    }

    fn set(&mut self, u: &mut Unstructured, k: usize, mark: u64) -> Res {
        let f = *self.f();
        let c = self.insts[k].c;
        let st = self.insts[k].st;
        let settable: Vec<Var> = self
            .t
            .vars
            .iter()
            .filter(|v| matches!(v.causality, Causality::Input | Causality::Parameter))
            .cloned()
            .collect();
        // Inputs far more often than parameters (a changed parameter mostly ends in an Error).
        let pool: Vec<Var> = if u.ratio(7, 8).unwrap_or(true) {
            self.t
                .inputs
                .iter()
                .map(|&i| self.t.vars[i].clone())
                .collect()
        } else {
            settable
        };
        let Ok(i) = u.choose_index(pool.len().max(1)) else {
            return Ok(());
        };
        let Some(v) = pool.get(i).cloned() else {
            return Ok(());
        };
        let (x, bad_value) = self.value(u, &v);
        let lie = self.lies && u.ratio(1, 12).unwrap_or(false);
        let vrs = if lie {
            [UNKNOWN_VR, v.vr]
        } else {
            [v.vr, v.vr]
        };
        let n = if lie { HUGE } else { 1 };
        let reals = [x, x];
        let ints = [x as c_int, x as c_int];
        let bools = [i32::from(x != 0.0), 0];
        // SAFETY: live instance; arrays of two valid elements, n = 1, or the lie behind an unknown
        // first reference.
        let raw = unsafe {
            match v.ty {
                VarType::Real => (f.set_real)(c, vrs.as_ptr(), n, reals.as_ptr()),
                VarType::Integer => (f.set_integer)(c, vrs.as_ptr(), n, ints.as_ptr()),
                VarType::Boolean => (f.set_boolean)(c, vrs.as_ptr(), n, bools.as_ptr()),
                VarType::String => (f.set_string)(c, vrs.as_ptr(), n, std::ptr::null()),
            }
        };
        let s = status_of(raw, "Set")?;
        self.note(format!("[{k}] Set({} = {x}, lie {lie}) -> {s:?}", v.name));
        if lie && s != Status::Error {
            return fail(format!("Set with a lying nvr answered {s:?}"));
        }
        if v.ty == VarType::Real && bad_value && s == Status::Ok {
            return fail(format!(
                "Set({} = {x}) outside its domain answered OK",
                v.name
            ));
        }
        let legal = allowed(Group::Set, st) == Some(true);
        if !lie
            && legal
            && !bad_value
            && v.causality == Causality::Input
            && v.ty == VarType::Real
            && s != Status::Ok
        {
            return fail(format!(
                "Set({} = {x}) inside its domain in {st:?} answered {s:?}",
                v.name
            ));
        }
        self.expect(k, Group::Set, "Set", s, mark)?;
        if s == Status::Ok && matches!(st, St::Init | St::StepComplete) {
            self.check_outputs(k, "Set")?;
        }
        Ok(())
    }

    fn do_step(&mut self, u: &mut Unstructured, k: usize, mark: u64) -> Res {
        let f = *self.f();
        let c = self.insts[k].c;
        let st = self.insts[k].st;
        let t = self.insts[k].time;
        let h0 = self.t.step;
        let (tc, h, kind) = match u.int_in_range(0..=11).unwrap_or(0) {
            0 => (t, f64::NAN, "NaN h"),
            1 => (t, -h0, "negative h"),
            2 => (t + 1.0, h0, "wrong time"),
            3 => (f64::INFINITY, h0, "infinite time"),
            4 => (t, 0.0, "zero h"),
            5 => (t, h0 * 0.5, "half step"),
            _ => (t, h0, "step"),
        };
        // SAFETY: live instance.
        let raw = unsafe { (f.do_step)(c, tc, h, FMI2_TRUE) };
        let s = status_of(raw, "DoStep")?;
        self.note(format!("[{k}] DoStep({tc}, {h}, {kind}) at {t} -> {s:?}"));
        let valid = h.is_finite() && h > 0.0 && tc == t;
        let past_stop = self.insts[k].stop.is_some_and(|stop| t + h > stop + 1e-9);
        if !valid && s != Status::Error {
            return fail(format!("DoStep with {kind} answered {s:?}"));
        }
        if valid && !past_stop && st == St::StepComplete && s == Status::Error {
            // With in-domain inputs a model fault is a finding too (the models refuse what they
            // cannot integrate with fmi2Discard and a reason).
            let msgs: Vec<String> = self.insts[k]
                .cb
                .sink()
                .since(mark)
                .iter()
                .map(|m| m.message.clone())
                .collect();
            return fail(format!(
                "DoStep with valid arguments answered Error: {msgs:?}"
            ));
        }
        self.expect(k, Group::DoStep, "DoStep", s, mark)?;
        match s {
            Status::Ok | Status::Warning => {
                self.insts[k].time = tc + h;
                self.check_outputs(k, "DoStep")?;
            }
            Status::Discard => {
                let mut last = f64::NAN;
                // SAFETY: live instance, valid out pointer.
                let raw = unsafe { (f.get_real_status)(c, 2, &mut last) };
                if Status::from_raw(raw) != Status::Ok || !last.is_finite() {
                    return fail(format!(
                        "after a Discard, LastSuccessfulTime: {raw}, {last}"
                    ));
                }
                let mut term = 0;
                // SAFETY: as above.
                let raw = unsafe { (f.get_boolean_status)(c, 3, &mut term) };
                if Status::from_raw(raw) != Status::Ok || term == 0 {
                    return fail("after a Discard, fmi2Terminated is not true".into());
                }
                self.insts[k].time = last;
                self.insts[k].st = St::StepFailed;
            }
            _ => {}
        }
        Ok(())
    }

    fn fmu_state(&mut self, u: &mut Unstructured, k: usize, mark: u64) -> Res {
        let f = *self.f();
        let c = self.insts[k].c;
        let what = u.int_in_range(0..=6).unwrap_or(0);
        let own = self.insts[k].states.clone();
        let other: Vec<FmuStatePtr> = self
            .insts
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .flat_map(|(_, i)| i.states.iter().copied())
            .collect();
        let freed: Vec<FmuStatePtr> = self.freed_states.iter().map(|x| x.1).collect();
        let junk = [0u64; 8];
        let junk_ptr = junk.as_ptr() as FmuStatePtr;
        let (label, raw, expect_error) = match what {
            0 => {
                let mut p: FmuStatePtr = std::ptr::null_mut();
                // SAFETY: live instance, valid out pointer.
                let raw = unsafe { (f.get_fmu_state)(c, &mut p) };
                if Status::from_raw(raw) == Status::Ok {
                    if p.is_null() {
                        return fail("GetFMUstate OK with a NULL state".into());
                    }
                    let i = &mut self.insts[k];
                    i.states.push(p);
                    i.saved.retain(|x| x.0 != p);
                    i.saved.push((p, i.st, i.time, i.experiment, i.stop));
                    self.freed_states.retain(|x| x.1 != p);
                }
                ("GetFMUstate(new)", raw, false)
            }
            1 if !own.is_empty() => {
                let p = own[u.choose_index(own.len()).unwrap_or(0)];
                self.insts[k].restored = Some(p);
                // SAFETY: live instance, a state of its own.
                (
                    "SetFMUstate(own)",
                    unsafe { (f.set_fmu_state)(c, p) },
                    false,
                )
            }
            2 if !own.is_empty() => {
                let i = u.choose_index(own.len()).unwrap_or(0);
                let mut p = own[i];
                // SAFETY: live instance, a state of its own.
                let raw = unsafe { (f.free_fmu_state)(c, &mut p) };
                if Status::from_raw(raw) == Status::Ok {
                    if !p.is_null() {
                        return fail("FreeFMUstate OK did not set the state to NULL".into());
                    }
                    self.insts[k].states.retain(|&q| q != own[i]);
                    self.freed_states.push((k, own[i]));
                }
                ("FreeFMUstate(own)", raw, false)
            }
            3 if !other.is_empty() => {
                let p = other[u.choose_index(other.len()).unwrap_or(0)];
                // SAFETY: live instance; the state belongs to another instance (the FMU must
                // recognise that without dereferencing it).
                (
                    "SetFMUstate(other instance's)",
                    unsafe { (f.set_fmu_state)(c, p) },
                    true,
                )
            }
            4 if !freed.is_empty() => {
                let p = freed[u.choose_index(freed.len()).unwrap_or(0)];
                if self.insts.iter().any(|i| i.states.contains(&p)) {
                    return Ok(()); // the address was reused by a live state
                }
                // SAFETY: live instance; a freed state (the FMU must not dereference it).
                (
                    "SetFMUstate(freed)",
                    unsafe { (f.set_fmu_state)(c, p) },
                    true,
                )
            }
            5 => {
                // SAFETY: live instance; a pointer that was never a state.
                (
                    "SetFMUstate(junk)",
                    unsafe { (f.set_fmu_state)(c, junk_ptr) },
                    true,
                )
            }
            _ => {
                // SAFETY: live instance; NULL out pointer.
                (
                    "GetFMUstate(NULL)",
                    unsafe { (f.get_fmu_state)(c, std::ptr::null_mut()) },
                    true,
                )
            }
        };
        let s = status_of(raw, label)?;
        self.note(format!("[{k}] {label} -> {s:?}"));
        if expect_error && s != Status::Error {
            return fail(format!("{label} answered {s:?}"));
        }
        if label == "SetFMUstate(own)" && s == Status::Ok {
            // The predicted state is the one recorded when the state was saved (an FMU state holds
            // the call-sequence state, docs/fmi.md 1.8).
            let i = &mut self.insts[k];
            let p = i.restored.take();
            if let Some(&(_, st, time, experiment, stop)) = i.saved.iter().find(|x| Some(x.0) == p)
            {
                i.st = st;
                i.time = time;
                i.experiment = experiment;
                i.stop = stop;
                return Ok(());
            }
            self.relearn(k)?;
            return Ok(());
        }
        self.expect(k, Group::State, label, s, mark)
    }

    /// After SetFMUstate the predicted state and time are unknown: learn them by probing (time from
    /// fmi2LastSuccessfulTime where available, the state from which calls succeed).
    fn relearn(&mut self, k: usize) -> Res {
        let f = *self.f();
        let c = self.insts[k].c;
        let mut last = f64::NAN;
        let mut term = 0;
        // SAFETY: live instance, valid out pointers.
        let (r1, r2) = unsafe {
            (
                (f.get_real_status)(c, 2, &mut last),
                (f.get_boolean_status)(c, 3, &mut term),
            )
        };
        let (s1, s2) = (Status::from_raw(r1), Status::from_raw(r2));
        if s1 == Status::Ok {
            self.insts[k].time = last;
            self.insts[k].st = if term != 0 {
                St::StepFailed
            } else {
                St::StepComplete
            };
        } else {
            // Status queries are refused outside stepComplete/stepFailed/terminated: the saved
            // state was Instantiated, InitializationMode or Error. Probe cheaply: a Get is legal in
            // Init and Error, illegal in Instantiated; a Set of an input is legal in Init and
            // Instantiated. Mark it lenient by treating it as Error, which allows only Get/Reset,
            // and reset to a known state.
            // SAFETY: live instance.
            let r = unsafe { (f.reset)(c) };
            if Status::from_raw(r) != Status::Ok {
                return fail(format!("Reset after SetFMUstate: {r}"));
            }
            let i = &mut self.insts[k];
            i.st = St::Instantiated;
            i.experiment = false;
            i.time = 0.0;
            i.stop = None;
        }
        let _ = s2;
        Ok(())
    }

    /// Outputs after `n` steps with inputs from `u0` held.
    fn run_outputs(&mut self, k: usize, n: usize) -> Res<Vec<u64>> {
        let f = *self.f();
        let c = self.insts[k].c;
        let mut t = self.insts[k].time;
        let mut bits = Vec::new();
        for _ in 0..n {
            // SAFETY: live instance.
            let raw = unsafe { (f.do_step)(c, t, self.t.step, FMI2_TRUE) };
            bits.push(u64::from(raw as u32));
            if Status::from_raw(raw) != Status::Ok && Status::from_raw(raw) != Status::Warning {
                break;
            }
            t += self.t.step;
            let mut out = vec![0.0; self.t.outputs.len()];
            // SAFETY: valid arrays of the outputs' length.
            let raw =
                unsafe { (f.get_real)(c, self.t.outputs.as_ptr(), out.len(), out.as_mut_ptr()) };
            bits.push(u64::from(raw as u32));
            bits.extend(out.iter().map(|x| x.to_bits()));
        }
        Ok(bits)
    }

    /// GetFMUstate, serialize, deserialize; run n steps; SetFMUstate(deserialized); run the same n
    /// steps: the outputs must agree bit for bit.
    fn round_trip(&mut self, u: &mut Unstructured, k: usize) -> Res {
        if self.insts[k].st != St::StepComplete {
            return Ok(());
        }
        let f = *self.f();
        let c = self.insts[k].c;
        let n = u.int_in_range(1..=20).unwrap_or(5);
        let t0 = self.insts[k].time;
        let mut s: FmuStatePtr = std::ptr::null_mut();
        let mut size = 0usize;
        // SAFETY: live instance; valid out pointers; the buffer has `size` bytes.
        let bytes = unsafe {
            if (f.get_fmu_state)(c, &mut s) != 0
                || (f.serialized_fmu_state_size)(c, s, &mut size) != 0
            {
                return fail(
                    "round trip: GetFMUstate or SerializedFMUstateSize failed in stepComplete"
                        .into(),
                );
            }
            let mut b = vec![0 as c_char; size];
            if (f.serialize_fmu_state)(c, s, b.as_mut_ptr(), size) != 0 {
                return fail("round trip: SerializeFMUstate failed".into());
            }
            (f.free_fmu_state)(c, &mut s);
            b
        };
        let mut d: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: the bytes just serialized, valid out pointer.
        if unsafe { (f.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut d) } != 0 {
            return fail("round trip: DeSerializeFMUstate of fresh bytes failed".into());
        }
        let first = self.run_outputs(k, n)?;
        // SAFETY: a state of this instance.
        if unsafe { (f.set_fmu_state)(c, d) } != 0 {
            return fail("round trip: SetFMUstate of the deserialized state failed".into());
        }
        self.insts[k].time = t0;
        let second = self.run_outputs(k, n)?;
        // SAFETY: a state of this instance.
        unsafe { (f.free_fmu_state)(c, &mut d) };
        self.note(format!("[{k}] round trip over {n} steps from t = {t0}"));
        self.stats.round_trips += 1;
        if first != second {
            return fail(format!(
                "round trip from t = {t0} over {n} steps: the continuation differs"
            ));
        }
        // Where the run ended decides the predicted state.
        let steps_ok = second.len() == n * (2 + self.t.outputs.len());
        if steps_ok {
            self.insts[k].time = t0 + n as f64 * self.t.step;
            // the time accumulates like the FMU's (t += h), recompute it that way
            let mut t = t0;
            for _ in 0..n {
                t += self.t.step;
            }
            self.insts[k].time = t;
        } else {
            self.relearn(k)?;
        }
        Ok(())
    }

    /// Corrupted serialized states must be refused with fmi2Error.
    fn corrupt_state(&mut self, u: &mut Unstructured, k: usize, mark: u64) -> Res {
        let f = *self.f();
        let c = self.insts[k].c;
        let st = self.insts[k].st;
        if st == St::Error {
            return Ok(());
        }
        let mut s: FmuStatePtr = std::ptr::null_mut();
        let mut size = 0usize;
        // SAFETY: live instance; valid out pointers.
        let mut bytes = unsafe {
            if (f.get_fmu_state)(c, &mut s) != 0
                || (f.serialized_fmu_state_size)(c, s, &mut size) != 0
            {
                return fail(format!(
                    "GetFMUstate/SerializedFMUstateSize failed in {st:?}"
                ));
            }
            let mut b = vec![0 as c_char; size];
            let r = (f.serialize_fmu_state)(c, s, b.as_mut_ptr(), size);
            (f.free_fmu_state)(c, &mut s);
            if r != 0 {
                return fail("SerializeFMUstate failed".into());
            }
            b
        };
        let how = u.int_in_range(0..=5).unwrap_or(0);
        let mut claimed = bytes.len();
        match how {
            0 => {
                let i = u.choose_index(bytes.len()).unwrap_or(0);
                let bit = u.int_in_range(0..=7).unwrap_or(0);
                bytes[i] ^= 1 << bit;
            }
            1 => {
                let keep = u.choose_index(bytes.len()).unwrap_or(0);
                bytes.truncate(keep);
                claimed = keep;
            }
            2 => {
                bytes.push(0);
                claimed += 1;
            }
            3 => {
                for b in bytes.iter_mut().skip(36).take(64) {
                    *b = u.arbitrary::<i8>().unwrap_or(0) as c_char;
                }
            }
            4 if self.lies => {
                // A size that lies (the buffer is only the real state).
                claimed = HUGE;
            }
            _ => {
                // Garbage of random length.
                let n = u.int_in_range(0..=200).unwrap_or(0);
                bytes = (0..n)
                    .map(|_| u.arbitrary::<i8>().unwrap_or(0) as c_char)
                    .collect();
                claimed = bytes.len();
            }
        }
        let mut d: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: live instance; `bytes` has `claimed` bytes, except the lying size, which the FMU
        // must refuse from the header.
        let raw = unsafe { (f.deserialize_fmu_state)(c, bytes.as_ptr(), claimed, &mut d) };
        let s = status_of(raw, "DeSerializeFMUstate(corrupt)")?;
        self.note(format!(
            "[{k}] DeSerializeFMUstate(corruption {how}, {claimed} bytes) -> {s:?}"
        ));
        if s == Status::Ok {
            // A corruption can only be accepted if it changed nothing (e.g. garbage that is empty).
            self.insts[k].states.push(d);
            return fail(format!(
                "a corrupted serialized state (kind {how}) was accepted"
            ));
        }
        self.expect(k, Group::State, "DeSerializeFMUstate(corrupt)", s, mark)
    }

    fn status_query(&mut self, u: &mut Unstructured, k: usize, mark: u64) -> Res {
        let f = *self.f();
        let c = self.insts[k].c;
        let kind = u.int_in_range(-1..=4).unwrap_or(0);
        let which = u.int_in_range(0..=4).unwrap_or(0);
        let null = u.ratio(1, 6).unwrap_or(false);
        let mut st: c_int = 0;
        let mut x = f64::NAN;
        let mut b: c_int = 0;
        let mut s_out: *const c_char = std::ptr::null();
        // SAFETY: live instance; out pointers valid or NULL (tested).
        let raw = unsafe {
            match which {
                0 => (f.get_status)(c, kind, if null { std::ptr::null_mut() } else { &mut st }),
                1 => (f.get_real_status)(c, kind, if null { std::ptr::null_mut() } else { &mut x }),
                2 => (f.get_integer_status)(
                    c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut st },
                ),
                3 => (f.get_boolean_status)(
                    c,
                    kind,
                    if null { std::ptr::null_mut() } else { &mut b },
                ),
                _ => (f.get_string_status)(
                    c,
                    kind,
                    if null {
                        std::ptr::null_mut()
                    } else {
                        &mut s_out
                    },
                ),
            }
        };
        let s = status_of(raw, "Get*Status")?;
        self.note(format!(
            "[{k}] Get*Status(which {which}, kind {kind}, null {null}) -> {s:?}"
        ));
        if which == 1 && s == Status::Ok && !x.is_finite() {
            return fail(format!("GetRealStatus returned {x} with OK"));
        }
        if s == Status::Ok && !(matches!((which, kind), (1, 2) | (3, 3))) {
            return fail(format!(
                "Get*Status(which {which}, kind {kind}) answered OK"
            ));
        }
        self.expect(k, Group::Status, "Get*Status", s, mark)
    }

    fn derivatives(&mut self, u: &mut Unstructured, k: usize, mark: u64) -> Res {
        let f = *self.f();
        let c = self.insts[k].c;
        let outs = &self.t.outputs;
        let ins: Vec<u32> = self.t.inputs.iter().map(|&i| self.t.vars[i].vr).collect();
        let which = u.int_in_range(0..=3).unwrap_or(0);
        let lie = self.lies && u.ratio(1, 4).unwrap_or(false);
        let mut unknown: Vec<u32> = outs.iter().take(3).copied().collect();
        let mut known: Vec<u32> = ins.iter().take(2).copied().collect();
        if lie {
            unknown.insert(0, UNKNOWN_VR);
            known.insert(0, UNKNOWN_VR);
        }
        let seed = vec![
            if u.ratio(1, 8).unwrap_or(false) {
                f64::NAN
            } else {
                1.0
            };
            known.len().max(1)
        ];
        let mut out = vec![0.0; unknown.len().max(1)];
        let order = vec![1 as c_int; known.len().max(1)];
        let (nu, nk) = if lie {
            (HUGE, HUGE)
        } else {
            (unknown.len(), known.len())
        };
        // SAFETY: live instance; arrays of their stated length, or the lie behind an unknown
        // first reference.
        let raw = unsafe {
            match which {
                0 | 1 => (f.get_directional_derivative)(
                    c,
                    unknown.as_ptr(),
                    nu,
                    known.as_ptr(),
                    nk,
                    seed.as_ptr(),
                    out.as_mut_ptr(),
                ),
                2 => (f.set_real_input_derivatives)(
                    c,
                    known.as_ptr(),
                    nk,
                    order.as_ptr(),
                    seed.as_ptr(),
                ),
                _ => (f.get_real_output_derivatives)(
                    c,
                    unknown.as_ptr(),
                    nu,
                    order.as_ptr(),
                    out.as_mut_ptr(),
                ),
            }
        };
        let s = status_of(raw, "derivatives")?;
        self.note(format!(
            "[{k}] derivative function {which} (lie {lie}) -> {s:?}"
        ));
        if lie && s != Status::Error {
            return fail(format!(
                "derivative function {which} with a lying length answered {s:?}"
            ));
        }
        if which >= 2 && s != Status::Error {
            return fail(format!(
                "an undeclared derivative capability ({which}) answered {s:?}"
            ));
        }
        if s == Status::Ok && out.iter().take(unknown.len()).any(|x| !x.is_finite()) {
            return fail(format!("GetDirectionalDerivative returned {out:?} with OK"));
        }
        if which < 2 {
            self.expect(k, Group::Derivative, "GetDirectionalDerivative", s, mark)
        } else {
            self.expect(k, Group::Get, "Set/GetReal*Derivatives", s, mark)
        }
    }

    /// NULL, freed, foreign and never-issued handles: fmi2Error from every function, no crash.
    fn bad_handle(&mut self, u: &mut Unstructured) -> Res {
        let f = *self.f();
        let junk = [0u64; 32];
        let live: Vec<Component> = self.insts.iter().map(|i| i.c).collect();
        let freed: Vec<Component> = self
            .freed
            .iter()
            .copied()
            .filter(|p| !live.contains(p))
            .collect();
        let choice = u.int_in_range(0..=3).unwrap_or(0);
        let (label, c): (&str, Component) = match choice {
            0 => ("NULL", std::ptr::null_mut()),
            1 if !freed.is_empty() => ("freed", freed[u.choose_index(freed.len()).unwrap_or(0)]),
            2 if self.foreign.is_some() => (
                "foreign",
                self.foreign.as_ref().map_or(std::ptr::null_mut(), |x| x.0),
            ),
            _ => ("never issued", junk.as_ptr() as Component),
        };
        let mut x = [0.0];
        let vr = [0u32];
        let which = u.int_in_range(0..=5).unwrap_or(0);
        // SAFETY: `c` is not a live instance of this library, which is what is tested: the FMU must
        // refuse it without dereferencing it.
        let raw = unsafe {
            match which {
                0 => (f.do_step)(c, 0.0, self.t.step, FMI2_TRUE),
                1 => (f.get_real)(c, vr.as_ptr(), 1, x.as_mut_ptr()),
                2 => (f.set_real)(c, vr.as_ptr(), 1, x.as_ptr()),
                3 => (f.reset)(c),
                4 => (f.terminate)(c),
                _ => {
                    (f.free_instance)(c);
                    3
                }
            }
        };
        self.note(format!("{label} handle, function {which} -> {raw}"));
        if raw != 3 {
            return fail(format!(
                "a {label} handle got status {raw} from function {which}"
            ));
        }
        if junk != [0u64; 32] {
            return fail("a never-issued handle's memory was written".into());
        }
        Ok(())
    }

    fn free(&mut self, u: &mut Unstructured, k: usize) -> Res {
        // Keep instances alive most of the time, so that sequences get deep.
        if !u.ratio(1, 3).unwrap_or(false) {
            return Ok(());
        }
        let inst = self.insts.swap_remove(k);
        // SAFETY: a live instance of this library, freed once.
        unsafe { (self.f().free_instance)(inst.c) };
        self.note(format!("[{k}] FreeInstance"));
        for p in &inst.states {
            self.freed_states.push((usize::MAX, *p));
        }
        self.freed.push(inst.c);
        drop(inst.cb);
        Ok(())
    }

    fn finish(&mut self) {
        for inst in self.insts.drain(..) {
            // SAFETY: a live instance, freed once (its states with it).
            unsafe { (self.t.fmu.functions().free_instance)(inst.c) };
        }
        if let Some((c, _cb)) = self.foreign.take() {
            // SAFETY: the other library's live instance, freed once.
            unsafe { (self.other.fmu.functions().free_instance)(c) };
        }
    }
}

fn run_sequence(
    targets: &[Target],
    seed: u64,
    seq: u64,
    calls: usize,
    stats: &mut Stats,
    progress: &AtomicU64,
    (lies, verbose): (bool, bool),
) -> Res {
    // One line per sequence on stderr: when a crash ends the process, the last line names the
    // sequence to replay.
    eprintln!("sequence {seed}:{seq}");
    let data = bytes_for(seed, seq, 64 * 1024);
    let mut u = Unstructured::new(&data);
    let ti = (seq as usize) % targets.len();
    let oi = (ti + 1) % targets.len();
    let mut s = Seq {
        t: &targets[ti],
        other: &targets[oi],
        insts: Vec::new(),
        freed: Vec::new(),
        freed_states: Vec::new(),
        foreign: None,
        trace: Vec::new(),
        stats,
        progress,
        lies,
        verbose,
    };
    if oi != ti && u.ratio(1, 3).unwrap_or(false) {
        let cb = Box::new(RawCallbacks::new(LogLevel::Off));
        let md = s.other.fmu.model_description();
        let guid = CString::new(md.guid.clone()).unwrap_or_default();
        let res = CString::new(s.other.fmu.resource_location()).unwrap_or_default();
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe {
            (s.other.fmu.functions().instantiate)(
                c"foreign".as_ptr(),
                FMI2_COSIMULATION,
                guid.as_ptr(),
                res.as_ptr(),
                cb.as_ptr(),
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        if !c.is_null() {
            s.foreign = Some((c, cb));
        }
    }
    let mut result = Ok(());
    for _ in 0..calls {
        if u.is_empty() {
            break;
        }
        if let Err(e) = s.one_call(&mut u) {
            result = Err(e);
            break;
        }
    }
    if !verbose && result.is_err() {
        eprintln!(
            "sequence {seed}:{seq} on {}:",
            s.t.fmu.model_description().co_simulation.model_identifier
        );
        for line in &s.trace {
            eprintln!("  {line}");
        }
    }
    s.finish();
    s.stats.sequences += 1;
    result
}

fn main() {
    let o = parse_options();
    let targets: Vec<Target> = o.fmus.iter().map(load_target).collect();
    let progress = Arc::new(AtomicU64::new(0));
    // Watchdog: a call that does not return is a hang; abort with a message.
    {
        let p = Arc::clone(&progress);
        let limit = o.hang_seconds;
        std::thread::spawn(move || {
            let mut last = p.load(Ordering::Relaxed);
            let mut since = Instant::now();
            loop {
                std::thread::sleep(Duration::from_millis(500));
                let now = p.load(Ordering::Relaxed);
                if now != last {
                    last = now;
                    since = Instant::now();
                } else if since.elapsed() > Duration::from_secs(limit) {
                    eprintln!("hssv-fuzz: FINDING: no call returned for {limit} s (a hang)");
                    std::process::abort();
                }
            }
        });
    }
    let mut stats = Stats::default();
    let start = Instant::now();
    if let Some((seed, seq)) = o.replay {
        match run_sequence(
            &targets,
            seed,
            seq,
            o.calls,
            &mut stats,
            &progress,
            (o.lies, true),
        ) {
            Ok(()) => println!("replay {seed}:{seq}: no finding"),
            Err(Finding(m)) => {
                println!("replay {seed}:{seq}: FINDING: {m}");
                std::process::exit(1);
            }
        }
        return;
    }
    let max_seq = o
        .sequences
        .unwrap_or(if o.seconds.is_some() { u64::MAX } else { 200 });
    let mut seq = 0;
    let mut next_report = 60.0;
    while seq < max_seq {
        if o.seconds
            .is_some_and(|s| start.elapsed().as_secs_f64() >= s)
        {
            break;
        }
        if let Err(Finding(m)) = run_sequence(
            &targets,
            o.seed,
            seq,
            o.calls,
            &mut stats,
            &progress,
            (o.lies, false),
        ) {
            println!(
                "hssv-fuzz: FINDING in sequence {}:{seq}: {m}\nreplay: cargo run --release -p hssv-fuzz -- --replay {}:{seq} --calls {} (and the same --fmu and --no-lying-lengths arguments)",
                o.seed, o.seed, o.calls
            );
            std::process::exit(1);
        }
        seq += 1;
        let el = start.elapsed().as_secs_f64();
        if el >= next_report {
            eprintln!(
                "hssv-fuzz: {el:.0} s, {} sequences, {} calls, {} round trips, {} refusals",
                stats.sequences, stats.calls, stats.round_trips, stats.refusals
            );
            next_report += 60.0;
        }
    }
    println!(
        "hssv-fuzz: no finding; {} FMUs, seed {}, {} sequences, {} calls, {} state round trips, {} refusals (fmi2Error), {:.1} s",
        targets.len(),
        o.seed,
        stats.sequences,
        stats.calls,
        stats.round_trips,
        stats.refusals,
        start.elapsed().as_secs_f64()
    );
}
