//! The C boundary of the shipped FMUs, tested through the real packaged shared libraries
//! (`target/fmu/<id>.fmu`, extracted and loaded by the in-repo master's loader), for both FMUs.
//!
//! The safe [`Instance`] wrapper passes every call straight to the FMU (it does not re-implement
//! the state machine), so most sequences go through it; the raw [`Functions`] table is used where
//! the wrapper cannot express the call (NULL pointers, a wrong GUID, unsupported functions).
//!
//! Needs the packaged FMUs: `cargo run --release -p fmu-build`.

mod common;

use common::{fmu, root};
use hssv::cosim::ffi::{self, Component, FMI2_COSIMULATION, FMI2_FALSE, FMI2_TRUE, Functions};
use hssv::cosim::input::InputTable;
use hssv::cosim::{CosimError, Fmu, Instance, InstanceOptions, LogLevel, RawCallbacks, Status};
use std::ffi::{CString, c_char, c_int};
use std::process::Command;

const IDS: [&str; 2] = ["HssvLongitudinal", "HssvPlant"];
/// The communication step of every test (the DefaultExperiment's of both FMUs).
const H: f64 = 1e-3;

fn load(id: &str) -> Fmu {
    let path = fmu(id);
    Fmu::load(&path).unwrap_or_else(|e| panic!("loading {}: {e}", path.display()))
}

fn quiet() -> InstanceOptions {
    InstanceOptions {
        log_level: LogLevel::Off,
        ..Default::default()
    }
}

fn vr(fmu: &Fmu, name: &str) -> u32 {
    fmu.model_description()
        .variable(name)
        .unwrap_or_else(|| panic!("no variable {name}"))
        .value_reference
}

/// Value references of every Real output, in document order.
fn real_outputs(fmu: &Fmu) -> Vec<u32> {
    fmu.model_description()
        .outputs()
        .filter(|v| v.ty == hssv::cosim::VarType::Real)
        .map(|v| v.value_reference)
        .collect()
}

/// The first input of the FMU (delta_f for HssvLongitudinal, delta_c_pitch for HssvPlant).
fn first_input(fmu: &Fmu) -> u32 {
    fmu.model_description()
        .variables
        .iter()
        .find(|v| v.causality == hssv::cosim::Causality::Input)
        .expect("an input")
        .value_reference
}

/// SetupExperiment (stop 0.5 s), Enter and ExitInitializationMode.
fn init(inst: &Instance) {
    inst.setup_experiment(None, 0.0, Some(0.5)).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
}

fn fresh(fmu: &Fmu, name: &str) -> Instance {
    let inst = fmu.instantiate(name, &quiet()).unwrap();
    init(&inst);
    inst
}

/// Steps `n` times from `t`, returns the time reached.
fn steps(inst: &Instance, mut t: f64, n: usize) -> f64 {
    for _ in 0..n {
        inst.do_step(t, H, true).unwrap();
        t += H;
    }
    t
}

fn outputs(inst: &Instance) -> Vec<f64> {
    let vrs = real_outputs(inst.fmu());
    let mut v = vec![0.0; vrs.len()];
    inst.get_real(&vrs, &mut v).unwrap();
    v
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// The status and the logged messages of a failed call; panics if the call succeeded.
fn failure<T: std::fmt::Debug>(what: &str, r: hssv::cosim::Result<T>) -> (Status, String) {
    match r {
        Err(CosimError::Fmi {
            status, messages, ..
        }) => (
            status,
            messages
                .iter()
                .map(|m| m.message.clone())
                .collect::<Vec<_>>()
                .join(" | "),
        ),
        other => panic!("{what}: expected an FMI error status, got {other:?}"),
    }
}

/// Asserts the call answered `status` and logged a message containing `needle`.
fn refused<T: std::fmt::Debug>(
    what: &str,
    r: hssv::cosim::Result<T>,
    status: Status,
    needle: &str,
) {
    let (s, msg) = failure(what, r);
    assert_eq!(s, status, "{what}: {msg}");
    assert!(
        msg.contains(needle),
        "{what}: the message should mention {needle:?}: {msg:?}"
    );
}

/// The messages logged since `mark`, joined.
fn logged_since(inst: &Instance, mark: u64) -> String {
    inst.log()
        .since(mark)
        .iter()
        .map(|m| m.message.clone())
        .collect::<Vec<_>>()
        .join(" | ")
}

/// Runs a raw call and checks its status and that it logged a message (containing `needle`).
fn raw_refused(inst: &Instance, what: &str, raw: c_int, status: Status, mark: u64, needle: &str) {
    let msg = logged_since(inst, mark);
    assert_eq!(Status::from_raw(raw), status, "{what}: {msg}");
    assert!(
        msg.contains(needle),
        "{what}: no message with {needle:?}: {msg:?}"
    );
}

#[test]
fn the_shared_libraries_export_exactly_the_34_fmi2_functions() {
    let mut expected: Vec<String> = ffi::FUNCTION_NAMES.iter().map(|s| s.to_string()).collect();
    expected.sort();
    for id in IDS {
        let fmu = load(id);
        let out = Command::new("nm")
            .args(["-D", "--defined-only"])
            .arg(fmu.library_path())
            .output()
            .expect("cannot run nm (binutils)");
        assert!(out.status.success(), "nm failed on {id}");
        let mut names: Vec<String> = String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter_map(|l| l.split_whitespace().last().map(str::to_string))
            .collect();
        names.sort();
        assert_eq!(names, expected, "{id}: the dynamic symbol table");
    }
}

#[test]
fn the_shared_libraries_link_neither_openblas_nor_gfortran() {
    for id in IDS {
        let fmu = load(id);
        let out = Command::new("ldd")
            .arg(fmu.library_path())
            .output()
            .expect("cannot run ldd");
        let text = String::from_utf8_lossy(&out.stdout).to_lowercase();
        assert!(
            out.status.success() && text.contains("libc"),
            "ldd {id}: {text}"
        );
        for bad in ["openblas", "gfortran"] {
            assert!(
                !text.contains(bad),
                "{id} links {bad} (docs/interfaces.md 1):\n{text}"
            );
        }
    }
}

/// fmi2Instantiate through the raw table; returns the component (possibly NULL) and the log.
fn raw_instantiate(
    fmu: &Fmu,
    name: Option<&str>,
    fmu_type: c_int,
    guid: Option<&str>,
) -> (Component, String, RawCallbacks) {
    let cb = RawCallbacks::new(LogLevel::Off);
    let name = name.map(|n| CString::new(n).unwrap());
    let guid = guid.map(|g| CString::new(g).unwrap());
    let res = CString::new(fmu.resource_location()).unwrap();
    let ptr = |c: &Option<CString>| c.as_ref().map_or(std::ptr::null(), |c| c.as_ptr());
    // SAFETY: every string is NULL or NUL-terminated and outlives the call; the callbacks live in
    // `cb`, which the caller keeps until after fmi2FreeInstance.
    let c = unsafe {
        (fmu.functions().instantiate)(
            ptr(&name),
            fmu_type,
            ptr(&guid),
            res.as_ptr(),
            cb.as_ptr(),
            FMI2_FALSE,
            FMI2_FALSE,
        )
    };
    let log = cb
        .sink()
        .messages()
        .iter()
        .map(|m| format!("{}: {}", m.status, m.message))
        .collect::<Vec<_>>()
        .join(" | ");
    (c, log, cb)
}

/// (what, instance name, fmuType, GUID, what the log must say).
type InstantiateCase<'a> = (&'a str, Option<&'a str>, c_int, Option<&'a str>, &'a str);

#[test]
fn instantiate_refuses_bad_arguments_with_a_logged_reason() {
    for id in IDS {
        let fmu = load(id);
        let guid = fmu.model_description().guid.clone();
        let cases: [InstantiateCase; 5] = [
            (
                "wrong GUID",
                Some("i"),
                FMI2_COSIMULATION,
                Some("{00000000-0000-0000-0000-000000000000}"),
                "does not match",
            ),
            (
                "NULL GUID",
                Some("i"),
                FMI2_COSIMULATION,
                None,
                "fmuGUID is NULL",
            ),
            (
                "empty instance name",
                Some(""),
                FMI2_COSIMULATION,
                Some(&guid),
                "instanceName is empty",
            ),
            (
                "NULL instance name",
                None,
                FMI2_COSIMULATION,
                Some(&guid),
                "instanceName is NULL",
            ),
            (
                "fmi2ModelExchange",
                Some("i"),
                0,
                Some(&guid),
                "Model Exchange",
            ),
        ];
        for (what, name, ty, g, needle) in cases {
            let (c, log, _cb) = raw_instantiate(&fmu, name, ty, g);
            assert!(
                c.is_null(),
                "{id}, {what}: fmi2Instantiate should give NULL"
            );
            assert!(
                log.contains("Error") && log.contains(needle),
                "{id}, {what}: the log should say why ({needle:?}): {log:?}"
            );
        }
        // NULL callbacks: NULL, and nothing to log with.
        // SAFETY: valid strings; functions = NULL is what is being tested.
        let c = unsafe {
            let name = c"i";
            let g = CString::new(guid.clone()).unwrap();
            (fmu.functions().instantiate)(
                name.as_ptr(),
                FMI2_COSIMULATION,
                g.as_ptr(),
                std::ptr::null(),
                std::ptr::null(),
                FMI2_FALSE,
                FMI2_FALSE,
            )
        };
        assert!(c.is_null(), "{id}: NULL callbacks");
        // And the right arguments give an instance (a NULL resource location is fine for these FMUs).
        let (c, log, _cb) = raw_instantiate(&fmu, Some("ok"), FMI2_COSIMULATION, Some(&guid));
        assert!(!c.is_null(), "{id}: {log}");
        // SAFETY: `c` came from this FMU's fmi2Instantiate and is freed once.
        unsafe { (fmu.functions().free_instance)(c) };
    }
}

/// After an Error only Get*, Reset and FreeInstance (and, as the standard's table has it,
/// SetDebugLogging and the FMU-state functions) are allowed; Reset brings back Instantiated.
fn assert_in_error_then_reset(inst: &Instance, what: &str) {
    let input = first_input(inst.fmu());
    let out = real_outputs(inst.fmu());
    let mut v = vec![0.0; out.len()];
    inst.get_real(&out, &mut v)
        .unwrap_or_else(|e| panic!("{what}: Get* stays allowed after an Error: {e}"));
    refused(
        what,
        inst.do_step(0.0, H, true),
        Status::Error,
        "illegal call sequence",
    );
    refused(
        what,
        inst.set_real(&[input], &[0.0]),
        Status::Error,
        "illegal call sequence",
    );
    refused(
        what,
        inst.setup_experiment(None, 0.0, None),
        Status::Error,
        "illegal call sequence",
    );
    refused(
        what,
        inst.enter_initialization_mode(),
        Status::Error,
        "illegal call sequence",
    );
    refused(
        what,
        inst.exit_initialization_mode(),
        Status::Error,
        "illegal call sequence",
    );
    refused(
        what,
        inst.terminate(),
        Status::Error,
        "illegal call sequence",
    );
    inst.reset()
        .unwrap_or_else(|e| panic!("{what}: Reset after an Error: {e}"));
    // Instantiated: Get* is not allowed there, SetupExperiment is.
    refused(
        what,
        inst.get_real(&out, &mut v),
        Status::Error,
        "state Instantiated",
    );
    inst.reset().unwrap();
    init(inst);
    steps(inst, 0.0, 2);
    inst.reset().unwrap();
}

#[test]
fn illegal_call_sequences_are_errors_and_reset_recovers() {
    for id in IDS {
        let fmu = load(id);
        let inst = fmu.instantiate("seq", &quiet()).unwrap();
        let out = real_outputs(&fmu);
        let mut v = vec![0.0; out.len()];

        // GetReal before initialization.
        refused(
            id,
            inst.get_real(&out, &mut v),
            Status::Error,
            "illegal call sequence",
        );
        assert_in_error_then_reset(&inst, &format!("{id}: GetReal before init"));

        // DoStep before initialization.
        refused(
            id,
            inst.do_step(0.0, H, true),
            Status::Error,
            "state Instantiated",
        );
        assert_in_error_then_reset(&inst, &format!("{id}: DoStep before init"));

        // EnterInitializationMode before SetupExperiment.
        refused(
            id,
            inst.enter_initialization_mode(),
            Status::Error,
            "SetupExperiment must be called first",
        );
        assert_in_error_then_reset(&inst, &format!("{id}: EnterInit without SetupExperiment"));

        // SetupExperiment again once in initialization mode; ExitInitializationMode twice.
        inst.setup_experiment(None, 0.0, Some(0.5)).unwrap();
        inst.enter_initialization_mode().unwrap();
        refused(
            id,
            inst.setup_experiment(None, 0.0, None),
            Status::Error,
            "state InitializationMode",
        );
        assert_in_error_then_reset(&inst, &format!("{id}: SetupExperiment in init mode"));
        init(&inst);
        refused(
            id,
            inst.exit_initialization_mode(),
            Status::Error,
            "state StepComplete",
        );
        assert_in_error_then_reset(&inst, &format!("{id}: ExitInit twice"));

        // A second SetupExperiment while still Instantiated is what the FMI 2.0 state table
        // allows (a self-loop of Instantiated): the later call wins.
        inst.setup_experiment(None, 0.0, Some(0.001)).unwrap();
        inst.setup_experiment(None, 0.0, Some(0.5)).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        steps(&inst, 0.0, 3); // past the first stopTime: the second one holds
        inst.reset().unwrap();

        // DoStep after Terminate; the final values stay readable.
        init(&inst);
        let t = steps(&inst, 0.0, 5);
        inst.terminate().unwrap();
        inst.get_real(&out, &mut v).unwrap();
        refused(
            id,
            inst.do_step(t, H, true),
            Status::Error,
            "state Terminated",
        );
        assert_in_error_then_reset(&inst, &format!("{id}: DoStep after Terminate"));

        // CancelStep is never legal (no asynchronous steps).
        init(&inst);
        refused(
            id,
            inst.cancel_step(),
            Status::Error,
            "illegal call sequence",
        );
        assert_in_error_then_reset(&inst, &format!("{id}: CancelStep"));
    }
}

#[test]
fn null_arrays_are_fine_with_nvr_0_and_errors_with_nvr_above_0() {
    for id in IDS {
        let fmu = load(id);
        let f: &Functions = fmu.functions();
        let inst = fresh(&fmu, "nulls");
        let c = inst.component();
        let vr0 = [first_input(&fmu)];
        let null_u32: *const u32 = std::ptr::null();
        // SAFETY: every pointer is NULL (what is tested) or a valid one-element array; `c` is a live
        // instance of this FMU.
        unsafe {
            let ok = [
                (
                    "GetReal",
                    (f.get_real)(c, null_u32, 0, std::ptr::null_mut()),
                ),
                (
                    "GetInteger",
                    (f.get_integer)(c, null_u32, 0, std::ptr::null_mut()),
                ),
                (
                    "GetBoolean",
                    (f.get_boolean)(c, null_u32, 0, std::ptr::null_mut()),
                ),
                (
                    "GetString",
                    (f.get_string)(c, null_u32, 0, std::ptr::null_mut()),
                ),
                ("SetReal", (f.set_real)(c, null_u32, 0, std::ptr::null())),
                (
                    "SetInteger",
                    (f.set_integer)(c, null_u32, 0, std::ptr::null()),
                ),
                (
                    "SetBoolean",
                    (f.set_boolean)(c, null_u32, 0, std::ptr::null()),
                ),
                (
                    "SetString",
                    (f.set_string)(c, null_u32, 0, std::ptr::null()),
                ),
                (
                    "SetDebugLogging",
                    (f.set_debug_logging)(c, FMI2_FALSE, 0, std::ptr::null()),
                ),
            ];
            for (what, raw) in ok {
                assert_eq!(
                    Status::from_raw(raw),
                    Status::Ok,
                    "{id}: {what} with NULL, nvr = 0"
                );
            }
        }
        steps(&inst, 0.0, 1);
        let vp = vr0.as_ptr();
        let mut x = [0.0];
        for case in 0..10 {
            let c = inst.component();
            let mark = inst.log().mark();
            // SAFETY: NULL arrays with nvr = 1 are what is tested, the other array of each call
            // has one valid element; the FMU must refuse before it reads or writes through NULL.
            let (what, raw) = unsafe {
                match case {
                    0 => (
                        "GetReal NULL vr",
                        (f.get_real)(c, null_u32, 1, x.as_mut_ptr()),
                    ),
                    1 => (
                        "GetReal NULL value",
                        (f.get_real)(c, vp, 1, std::ptr::null_mut()),
                    ),
                    2 => (
                        "GetInteger NULL value",
                        (f.get_integer)(c, vp, 1, std::ptr::null_mut()),
                    ),
                    3 => (
                        "GetBoolean NULL value",
                        (f.get_boolean)(c, vp, 1, std::ptr::null_mut()),
                    ),
                    4 => (
                        "GetString NULL vr",
                        (f.get_string)(c, null_u32, 1, std::ptr::null_mut()),
                    ),
                    5 => ("SetReal NULL vr", (f.set_real)(c, null_u32, 1, x.as_ptr())),
                    6 => (
                        "SetReal NULL value",
                        (f.set_real)(c, vp, 1, std::ptr::null()),
                    ),
                    7 => (
                        "SetInteger NULL value",
                        (f.set_integer)(c, vp, 1, std::ptr::null()),
                    ),
                    8 => (
                        "SetBoolean NULL value",
                        (f.set_boolean)(c, vp, 1, std::ptr::null()),
                    ),
                    _ => (
                        "SetString NULL vr",
                        (f.set_string)(c, null_u32, 1, std::ptr::null()),
                    ),
                }
            };
            raw_refused(
                &inst,
                &format!("{id}: {what}"),
                raw,
                Status::Error,
                mark,
                "NULL",
            );
            inst.reset().unwrap();
            init(&inst);
        }
        // SAFETY: a NULL component is refused before anything is read.
        let raw = unsafe { (f.do_step)(std::ptr::null_mut(), 0.0, H, FMI2_TRUE) };
        assert_eq!(Status::from_raw(raw), Status::Error, "{id}: DoStep on NULL");
    }
}

#[test]
fn nan_inputs_are_discarded_and_leave_the_state_untouched() {
    for id in IDS {
        let fmu = load(id);
        let a = fresh(&fmu, "a");
        let b = fresh(&fmu, "b");
        let input = first_input(&fmu);
        let t = steps(&a, 0.0, 10);
        steps(&b, 0.0, 10);
        let mut before = [0.0];
        a.get_real(&[input], &mut before).unwrap();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            refused(id, a.set_real(&[input], &[bad]), Status::Discard, "refused");
        }
        // A refused call changes nothing, also not the valid value beside the bad one.
        refused(
            id,
            a.set_real(&[input, input], &[before[0] + 0.01, f64::NAN]),
            Status::Discard,
            "NaN",
        );
        let mut after = [0.0];
        a.get_real(&[input], &mut after).unwrap();
        assert_eq!(
            after[0].to_bits(),
            before[0].to_bits(),
            "{id}: the input kept its value"
        );
        assert_eq!(
            bits(&outputs(&a)),
            bits(&outputs(&b)),
            "{id}: outputs after the refusal"
        );
        // Discard is not Error: the instance steps on, exactly like its untouched twin.
        steps(&a, t, 20);
        steps(&b, t, 20);
        assert_eq!(
            bits(&outputs(&a)),
            bits(&outputs(&b)),
            "{id}: the continuation"
        );
    }
}

#[test]
fn unknown_value_references_are_errors() {
    for id in IDS {
        let fmu = load(id);
        let inst = fresh(&fmu, "unknown");
        let mut r = [0.0];
        refused(id, inst.get_real(&[9999], &mut r), Status::Error, "9999");
        inst.reset().unwrap();
        init(&inst);
        refused(id, inst.set_real(&[9999], &[1.0]), Status::Error, "9999");
        inst.reset().unwrap();
        init(&inst);
        let mut i = [0];
        refused(id, inst.get_integer(&[9999], &mut i), Status::Error, "9999");
        inst.reset().unwrap();
        init(&inst);
        let mut b = [false];
        refused(id, inst.get_boolean(&[9999], &mut b), Status::Error, "9999");
        inst.reset().unwrap();
        init(&inst);
        refused(id, inst.get_string(&[0]), Status::Error, "String");
        inst.reset().unwrap();
        init(&inst);
        // A known and an unknown one in one call: nothing is written.
        let input = first_input(&fmu);
        let mut before = [0.0];
        inst.get_real(&[input], &mut before).unwrap();
        refused(
            id,
            inst.set_real(&[input, 9999], &[before[0] + 0.01, 1.0]),
            Status::Error,
            "9999",
        );
        let mut after = [0.0];
        inst.get_real(&[input], &mut after).unwrap();
        assert_eq!(after, before, "{id}: a refused SetReal wrote a value");
    }
}

#[test]
fn a_step_past_the_stop_time_is_refused() {
    for id in IDS {
        let fmu = load(id);
        let inst = fmu.instantiate("stop", &quiet()).unwrap();
        inst.setup_experiment(None, 0.0, Some(0.01)).unwrap();
        inst.enter_initialization_mode().unwrap();
        inst.exit_initialization_mode().unwrap();
        // Ten steps of 1 ms accumulate rounding; the last one lands within tolerance of 0.01.
        let t = steps(&inst, 0.0, 10);
        refused(id, inst.do_step(t, H, true), Status::Error, "stopTime");
    }
}

#[test]
fn the_communication_point_is_checked_and_a_close_one_adopted() {
    for id in IDS {
        let fmu = load(id);
        let inst = fresh(&fmu, "tc");
        let t = steps(&inst, 0.0, 5);
        for wrong in [t + H, t - H, t + 1e-6, f64::NAN] {
            refused(
                id,
                inst.do_step(wrong, H, true),
                Status::Error,
                "currentCommunicationPoint",
            );
            inst.reset().unwrap();
            init(&inst);
            steps(&inst, 0.0, 5);
        }
        for bad_h in [0.0, -H, f64::INFINITY] {
            refused(
                id,
                inst.do_step(t, bad_h, true),
                Status::Error,
                "communicationStepSize",
            );
            inst.reset().unwrap();
            init(&inst);
            steps(&inst, 0.0, 5);
        }
        // Within the tolerance (1e-9 relative, at most h/1000) the master's time is adopted.
        let tc = t + 4e-10;
        inst.do_step(tc, H, true).unwrap();
        assert_eq!(
            inst.last_successful_time().unwrap(),
            tc + H,
            "{id}: adopted time"
        );
        inst.do_step(tc + H, H, true).unwrap();
        assert_eq!(inst.last_successful_time().unwrap(), tc + 2.0 * H);
    }
}

#[test]
fn unsupported_functions_answer_error_with_a_message() {
    for id in IDS {
        let fmu = load(id);
        let f = fmu.functions();
        let inst = fresh(&fmu, "unsupported");
        let c = inst.component();
        let input = [first_input(&fmu)];
        let output = [real_outputs(&fmu)[0]];
        let order = [1 as c_int];
        let mut value = [0.0];
        let mark = inst.log().mark();
        // SAFETY: one-element arrays for nvr = 1; `c` is live.
        let raw = unsafe {
            (f.set_real_input_derivatives)(c, input.as_ptr(), 1, order.as_ptr(), [1.0].as_ptr())
        };
        raw_refused(
            &inst,
            &format!("{id}: SetRealInputDerivatives"),
            raw,
            Status::Error,
            mark,
            "canInterpolateInputs",
        );
        inst.reset().unwrap();
        init(&inst);
        steps(&inst, 0.0, 1);
        let mark = inst.log().mark();
        // SAFETY: as above.
        let raw = unsafe {
            (f.get_real_output_derivatives)(
                inst.component(),
                output.as_ptr(),
                1,
                order.as_ptr(),
                value.as_mut_ptr(),
            )
        };
        raw_refused(
            &inst,
            &format!("{id}: GetRealOutputDerivatives"),
            raw,
            Status::Error,
            mark,
            "maxOutputDerivativeOrder",
        );
        inst.reset().unwrap();
        init(&inst);
        let mark = inst.log().mark();
        // SAFETY: one-element arrays; `c` is live.
        let raw = unsafe {
            (f.get_directional_derivative)(
                inst.component(),
                output.as_ptr(),
                1,
                input.as_ptr(),
                1,
                [1.0].as_ptr(),
                value.as_mut_ptr(),
            )
        };
        raw_refused(
            &inst,
            &format!("{id}: GetDirectionalDerivative"),
            raw,
            Status::Error,
            mark,
            "providesDirectionalDerivative",
        );
        inst.reset().unwrap();
    }
}

#[test]
fn status_kinds_the_fmu_cannot_serve_give_discard_and_change_nothing() {
    use ffi::status_kind::{DO_STEP_STATUS, LAST_SUCCESSFUL_TIME, PENDING_STATUS, TERMINATED};
    for id in IDS {
        let fmu = load(id);
        let f = fmu.functions();
        let inst = fresh(&fmu, "status");
        let t = steps(&inst, 0.0, 3);
        let c = inst.component();
        for kind in [
            DO_STEP_STATUS,
            PENDING_STATUS,
            LAST_SUCCESSFUL_TIME,
            TERMINATED,
            42,
        ] {
            let mut si: c_int = 0;
            let mut ptr: *const c_char = std::ptr::null();
            let mut x = 0.0;
            let mut b: c_int = 0;
            // SAFETY: every out-pointer is valid; `c` is live.
            let (st, it, ss, rt, bt) = unsafe {
                (
                    (f.get_status)(c, kind, &mut si),
                    (f.get_integer_status)(c, kind, &mut si),
                    (f.get_string_status)(c, kind, &mut ptr),
                    (f.get_real_status)(c, kind, &mut x),
                    (f.get_boolean_status)(c, kind, &mut b),
                )
            };
            let mark_check = |what: &str, raw: c_int, want: Status| {
                assert_eq!(Status::from_raw(raw), want, "{id}: {what}({kind})");
            };
            mark_check("fmi2GetStatus", st, Status::Discard);
            mark_check("fmi2GetIntegerStatus", it, Status::Discard);
            mark_check("fmi2GetStringStatus", ss, Status::Discard);
            if kind == LAST_SUCCESSFUL_TIME {
                mark_check("fmi2GetRealStatus", rt, Status::Ok);
                assert_eq!(x, t, "{id}: fmi2LastSuccessfulTime");
            } else {
                mark_check("fmi2GetRealStatus", rt, Status::Discard);
            }
            if kind == TERMINATED {
                mark_check("fmi2GetBooleanStatus", bt, Status::Ok);
                assert_eq!(b, FMI2_FALSE, "{id}: fmi2Terminated");
            } else {
                mark_check("fmi2GetBooleanStatus", bt, Status::Discard);
            }
        }
        let log = logged_since(&inst, 0);
        assert!(
            log.contains("cannot serve"),
            "{id}: the Discards are explained: {log}"
        );
        // Still in stepComplete: the run goes on.
        steps(&inst, t, 3);
    }
}

#[test]
fn two_instances_in_one_process_do_not_share_state() {
    for id in IDS {
        let fmu = load(id);
        let other = load(id); // a second copy of the library too
        let input = first_input(&fmu);
        let a = fresh(&fmu, "a");
        let b = fresh(&fmu, "b");
        let c = fresh(&other, "c");
        let mut u = [0.0];
        a.get_real(&[input], &mut u).unwrap();
        a.set_real(&[input], &[u[0] + 0.01]).unwrap();
        let mut t = 0.0;
        for _ in 0..100 {
            a.do_step(t, H, true).unwrap();
            b.do_step(t, H, true).unwrap();
            t += H;
        }
        steps(&c, 0.0, 100);
        let solo = fresh(&fmu, "solo");
        steps(&solo, 0.0, 100);
        assert_eq!(
            bits(&outputs(&b)),
            bits(&outputs(&solo)),
            "{id}: b was disturbed by a"
        );
        assert_eq!(
            bits(&outputs(&c)),
            bits(&outputs(&solo)),
            "{id}: the second library copy"
        );
        assert_ne!(
            bits(&outputs(&a)),
            bits(&outputs(&solo)),
            "{id}: a's input had no effect"
        );
    }
}

/// The HssvPlant maneuver of `tests/agreement.rs`, applied like the master applies an input table.
struct Maneuver {
    table: InputTable,
    vrs: Vec<u32>,
}

impl Maneuver {
    fn new(fmu: &Fmu) -> Maneuver {
        let table = InputTable::from_csv(root().join("tests/reference/HssvPlant_maneuver_in.csv"))
            .expect("the maneuver input is checked in");
        let vrs = table.names().iter().map(|n| vr(fmu, n)).collect();
        Maneuver { table, vrs }
    }

    fn apply(&self, inst: &Instance, t: f64) {
        let values: Vec<f64> = (0..self.vrs.len())
            .map(|c| self.table.interpolate(c, t))
            .collect();
        inst.set_real(&self.vrs, &values).unwrap();
    }

    fn run(&self, inst: &Instance, mut t: f64, n: usize) -> f64 {
        for _ in 0..n {
            self.apply(inst, t);
            inst.do_step(t, H, true).unwrap();
            t += H;
        }
        t
    }
}

#[test]
fn fmu_states_reproduce_the_continuation_bit_for_bit_and_bad_bytes_are_refused() {
    let foreign: Vec<Vec<u8>> = IDS
        .iter()
        .map(|id| {
            let i = fresh(&load(id), "foreign");
            steps(&i, 0.0, 2);
            let s = i.get_fmu_state().unwrap();
            i.serialize_fmu_state(&s).unwrap()
        })
        .collect();
    for (k, id) in IDS.iter().enumerate() {
        let fmu = load(id);
        let inst = fresh(&fmu, "state");
        let plant = *id == "HssvPlant";
        let maneuver = plant.then(|| Maneuver::new(&fmu));
        let run = |t: f64, n: usize| match &maneuver {
            Some(m) => m.run(&inst, t, n),
            None => steps(&inst, t, n),
        };
        // HssvPlant: well into the maneuver, with the transom planing, so the state carries the
        // cavity history that decides the planing.
        let t_saved = run(0.0, 210);
        if plant {
            let mut pf = [0.0];
            inst.get_real(&[vr(&fmu, "planing_force")], &mut pf)
                .unwrap();
            assert!(pf[0] > 0.0, "the maneuver should be planing at {t_saved} s");
        }
        let state = inst.get_fmu_state().unwrap();
        let bytes = inst.serialize_fmu_state(&state).unwrap();
        run(t_saved, 100);
        let direct = outputs(&inst);

        inst.set_fmu_state(&state).unwrap();
        run(t_saved, 100);
        assert_eq!(
            bits(&outputs(&inst)),
            bits(&direct),
            "{id}: after fmi2SetFMUstate"
        );

        let restored = inst.deserialize_fmu_state(&bytes).unwrap();
        inst.set_fmu_state(&restored).unwrap();
        run(t_saved, 100);
        assert_eq!(
            bits(&outputs(&inst)),
            bits(&direct),
            "{id}: after deserialization"
        );

        // Into a fresh instance (after Reset) too: the bytes carry the whole state.
        let other = fmu.instantiate("other", &quiet()).unwrap();
        let s = other.deserialize_fmu_state(&bytes).unwrap();
        other.set_fmu_state(&s).unwrap();
        match &maneuver {
            Some(m) => m.run(&other, t_saved, 100),
            None => steps(&other, t_saved, 100),
        };
        assert_eq!(
            bits(&outputs(&other)),
            bits(&direct),
            "{id}: in another instance"
        );

        // Corrupt, truncated, empty and foreign bytes are refused and leave the state alone.
        let mut corrupt = bytes.clone();
        let mid = corrupt.len() / 2;
        corrupt[mid] ^= 0x01;
        let mut bad_version = bytes.clone();
        bad_version[8] ^= 0xff;
        let cases: [(&str, &[u8], &str); 6] = [
            ("corrupt", &corrupt, "checksum"),
            ("truncated", &bytes[..bytes.len() - 1], "recorded length"),
            ("header only", &bytes[..30], "too few"),
            ("empty", &[], "too few"),
            ("other version", &bad_version, "format version"),
            ("foreign", &foreign[1 - k], "another GUID"),
        ];
        for (what, data, needle) in cases {
            refused(
                &format!("{id}: {what}"),
                inst.deserialize_fmu_state(data),
                Status::Error,
                needle,
            );
        }
        // In Error a saved good state may be restored (FMI 2.0 4.2.4), and the run goes on.
        inst.set_fmu_state(&state).unwrap();
        run(t_saved, 100);
        assert_eq!(
            bits(&outputs(&inst)),
            bits(&direct),
            "{id}: restored after the refusals"
        );
        if plant {
            assert!(
                bytes.len() > 10_000,
                "the plant state holds its history: {} bytes",
                bytes.len()
            );
        }
    }
}

#[test]
fn the_logger_receives_messages_with_percent_signs_intact() {
    for id in IDS {
        let fmu = load(id);
        // The GUID is echoed in the refusal: printf directives in it must arrive verbatim.
        let guid = "{%s%d%n%%-100%-%x}";
        let (c, log, _cb) = raw_instantiate(&fmu, Some("name %s"), FMI2_COSIMULATION, Some(guid));
        assert!(c.is_null());
        assert!(log.contains(guid), "{id}: {log:?}");
        // On a live instance: the instance name and an unknown category name with directives.
        let name = "inst 100% %s%n";
        let inst = fmu.instantiate(name, &quiet()).unwrap();
        let category = "%d%n%s%%";
        refused(
            id,
            inst.set_debug_logging(true, &[category]),
            Status::Error,
            category,
        );
        let m = inst.log().messages();
        assert!(m.iter().all(|m| m.instance == name), "{id}: {m:?}");
    }
}

/// Issue 13 item 2: a lying `nvr` (2^40 over one-element arrays) with an unknown value reference
/// is one logged fmi2Error for every getter and setter of every type, for the derivative
/// functions, fmi2SetDebugLogging and fmi2DeSerializeFMUstate; nothing is allocated in proportion
/// to the length (an allocation of 2^40 elements aborts this process, which is what this test
/// guards against), and the instance recovers with fmi2Reset.
#[test]
fn a_lying_nvr_is_an_error_and_allocates_nothing() {
    const HUGE: usize = 1 << 40;
    for id in IDS {
        let fmu = load(id);
        let f: &Functions = fmu.functions();
        let unknown = [123_456u32];
        let vp = unknown.as_ptr();
        let mut real = [0.0f64];
        let mut int = [0 as c_int];
        let mut string = [std::ptr::null::<c_char>()];
        let order = [1 as c_int];
        let cat = [c"noSuchCategory".as_ptr()];
        for case in 0..14 {
            let inst = fresh(&fmu, "liar");
            let c = inst.component();
            let mark = inst.log().mark();
            // SAFETY: every array holds one valid element; the claimed length is the lie under
            // test, and the FMU must stop at the first (unknown) element.
            let (what, raw) = unsafe {
                match case {
                    0 => ("GetReal", (f.get_real)(c, vp, HUGE, real.as_mut_ptr())),
                    1 => ("GetInteger", (f.get_integer)(c, vp, HUGE, int.as_mut_ptr())),
                    2 => ("GetBoolean", (f.get_boolean)(c, vp, HUGE, int.as_mut_ptr())),
                    3 => (
                        "GetString",
                        (f.get_string)(c, vp, HUGE, string.as_mut_ptr()),
                    ),
                    4 => ("SetReal", (f.set_real)(c, vp, HUGE, real.as_ptr())),
                    5 => ("SetInteger", (f.set_integer)(c, vp, HUGE, int.as_ptr())),
                    6 => ("SetBoolean", (f.set_boolean)(c, vp, HUGE, int.as_ptr())),
                    7 => ("SetString", (f.set_string)(c, vp, HUGE, string.as_ptr())),
                    8 => (
                        "SetRealInputDerivatives",
                        (f.set_real_input_derivatives)(c, vp, HUGE, order.as_ptr(), real.as_ptr()),
                    ),
                    9 => (
                        "GetRealOutputDerivatives",
                        (f.get_real_output_derivatives)(
                            c,
                            vp,
                            HUGE,
                            order.as_ptr(),
                            real.as_mut_ptr(),
                        ),
                    ),
                    10 => (
                        "GetDirectionalDerivative",
                        (f.get_directional_derivative)(
                            c,
                            vp,
                            HUGE,
                            vp,
                            HUGE,
                            real.as_ptr(),
                            real.as_mut_ptr(),
                        ),
                    ),
                    11 => (
                        "SetDebugLogging",
                        (f.set_debug_logging)(c, FMI2_TRUE, HUGE, cat.as_ptr()),
                    ),
                    12 => {
                        // A serialized state's first bytes with a size that lies.
                        let st = inst.get_fmu_state().unwrap();
                        let bytes = inst.serialize_fmu_state(&st).unwrap();
                        let mut out = std::ptr::null_mut();
                        (
                            "DeSerializeFMUstate",
                            (f.deserialize_fmu_state)(
                                c,
                                bytes.as_ptr() as *const c_char,
                                HUGE,
                                &mut out,
                            ),
                        )
                    }
                    _ => {
                        // SerializeFMUstate into a buffer claimed to be huge.
                        let mut st = std::ptr::null_mut();
                        assert_eq!((f.get_fmu_state)(c, &mut st), 0);
                        let mut buf = [0 as c_char; 8];
                        let raw = (f.serialize_fmu_state)(c, st, buf.as_mut_ptr(), HUGE);
                        (f.free_fmu_state)(c, &mut st);
                        ("SerializeFMUstate", raw)
                    }
                }
            };
            let msg = logged_since(&inst, mark);
            assert_eq!(Status::from_raw(raw), Status::Error, "{id}: {what}: {msg}");
            assert!(!msg.is_empty(), "{id}: {what} logged nothing");
            inst.reset().unwrap();
            init(&inst);
            steps(&inst, 0.0, 2);
        }
    }
}

/// Issue 13 item 4: an fmuType that is neither 0 nor 1 is named as such, not as "Model Exchange".
#[test]
fn an_unknown_fmu_type_is_named_in_the_refusal() {
    for id in IDS {
        let fmu = load(id);
        let guid = fmu.model_description().guid.clone();
        let (c, log, _cb) = raw_instantiate(&fmu, Some("i"), 7, Some(&guid));
        assert!(c.is_null(), "{id}");
        assert!(
            log.contains("fmuType = 7 is not an fmi2Type") && !log.contains("Model Exchange was"),
            "{id}: {log}"
        );
    }
}

/// Issue 13 item 3: every input declares its physical domain in the model description, and a
/// value outside it is refused with fmi2Discard naming the variable and the domain (the variable
/// keeps its value, the instance steps on). The reported case: HssvPlant accepted thrust = 1e308
/// (and -1e308 during initialization) and then returned V_dot = inf with fmi2OK.
#[test]
fn inputs_outside_their_physical_domain_are_refused_and_outputs_stay_finite() {
    for id in ["HssvLongitudinal", "HssvPlant", "HssvLpvController"] {
        let xml =
            std::fs::read_to_string(root().join(format!("modelDescription/{id}.xml"))).unwrap();
        let mut lines = xml.lines();
        while let Some(l) = lines.next() {
            if l.contains("causality=\"input\"") {
                let real = lines.next().unwrap_or_default();
                let name = l.split("name=\"").nth(1).and_then(|r| r.split('"').next());
                // V_dot and sigma_dot are clamped to the synthesis rate bounds by the controller.
                let exempt = matches!(name, Some("V_dot" | "sigma_dot"));
                assert!(
                    exempt || (real.contains(" min=") && real.contains(" max=")),
                    "{id}: input {name:?} declares no domain: {real}"
                );
            }
        }
    }
    let fmu = load("HssvPlant");
    let thrust = vr(&fmu, "thrust");
    let sigma = vr(&fmu, "sigma");
    let defl = vr(&fmu, "delta_f2");
    // During initialization.
    let inst = fmu.instantiate("domain", &quiet()).unwrap();
    inst.setup_experiment(None, 0.0, Some(0.5)).unwrap();
    inst.enter_initialization_mode().unwrap();
    refused(
        "thrust -1e308 in initialization",
        inst.set_real(&[thrust], &[-1e308]),
        Status::Discard,
        "thrust refused: its domain is [0, 100000] N",
    );
    inst.exit_initialization_mode().unwrap();
    let t = steps(&inst, 0.0, 5);
    for (what, vr, x, needle) in [
        (
            "thrust 1e308",
            thrust,
            1e308,
            "thrust refused: its domain is [0, 100000] N",
        ),
        ("thrust -1", thrust, -1.0, "thrust refused"),
        (
            "sigma 0",
            sigma,
            0.0,
            "sigma refused: its domain is [0.001, 0.25]",
        ),
        ("sigma -0.03", sigma, -0.03, "sigma refused"),
        (
            "delta_f2 2 rad",
            defl,
            2.0,
            "delta_f2 refused: its domain is [-1.5707963267948966, 1.5707963267948966] rad",
        ),
    ] {
        refused(what, inst.set_real(&[vr], &[x]), Status::Discard, needle);
    }
    let vrs = real_outputs(&fmu);
    let mut out = vec![0.0; vrs.len()];
    inst.get_real(&vrs, &mut out).unwrap();
    assert!(out.iter().all(|x| x.is_finite()), "{out:?}");
    // The instance steps on.
    steps(&inst, t, 5);
    inst.get_real(&vrs, &mut out).unwrap();
    assert!(out.iter().all(|x| x.is_finite()), "{out:?}");
    // The largest thrust of the domain is accepted; the speed it builds up leaves the model's
    // validity domain at some point, and that is a Discard naming the real cause, never a
    // non-finite output with fmi2OK.
    inst.set_real(&[thrust], &[hssv::fmus::domain::THRUST_MAX])
        .unwrap();
    let mut t = t + 5.0 * H;
    for _ in 0..500 {
        match inst.do_step(t, H, true) {
            Ok(_) => {
                inst.get_real(&vrs, &mut out).unwrap();
                assert!(out.iter().all(|x| x.is_finite()), "t = {t}: {out:?}");
                t += H;
            }
            Err(e) => {
                let (s, msg) = failure("max thrust", Err::<(), _>(e));
                assert_eq!(s, Status::Discard, "{msg}");
                assert!(!msg.contains("speed is zero"), "{msg}");
                break;
            }
        }
    }
}

/// Issue 13 item 5 (foreign handles): a handle of another FMU's library, and a pointer that was
/// never a handle, are refused with fmi2Error without being used; fmi2FreeInstance ignores them.
/// (A freed handle is exercised by the fuzzer, in its own process, where no other thread can
/// reuse the address for a new instance.)
#[test]
fn foreign_handles_are_refused() {
    let plant = load("HssvPlant");
    let lon = load("HssvLongitudinal");
    let foreign = fresh(&lon, "foreign");
    let not_a_handle = [0u64; 64];
    let f = plant.functions();
    for (what, c) in [
        ("another library's instance", foreign.component()),
        ("a stack buffer", not_a_handle.as_ptr() as Component),
    ] {
        let mut x = [0.0];
        let vrs = [vr(&plant, "V")];
        // SAFETY: the handle is not one of this library's (what is tested); arrays are valid.
        let (a, b, d) = unsafe {
            (
                (f.do_step)(c, 0.0, H, FMI2_TRUE),
                (f.get_real)(c, vrs.as_ptr(), 1, x.as_mut_ptr()),
                (f.reset)(c),
            )
        };
        for (call, raw) in [("DoStep", a), ("GetReal", b), ("Reset", d)] {
            assert_eq!(Status::from_raw(raw), Status::Error, "{what}: {call}");
        }
        // SAFETY: as above; FreeInstance must ignore a handle it did not issue.
        unsafe { (f.free_instance)(c) };
    }
    // The foreign instance was not touched: it steps on in its own library.
    steps(&foreign, 0.0, 3);
    assert_eq!(not_a_handle, [0u64; 64]);
}
