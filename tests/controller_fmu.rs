//! `HssvLpvController` through the FMI shell (`hssv::fmi2::instance::Instance`) with a temporary
//! resources directory: the variable table, data-file refusals, a native run, feedthrough after
//! fmi2SetReal, directional derivatives and FMU state.

mod common;

use common::controller as support;
use hssv::fmi2::instance::{Instance, InstantiateError};
use hssv::fmi2::types::Status;
use hssv::fmi2::{Causality, FmuModel, ModelError, xml};
use hssv::fmus::controller::{self, HssvLpvController};
use hssv::lpv::data::{CONTROLLER_INPUTS, INCIDENCE_INPUTS, PHYSICAL_CHANNELS};
use hssv::lpv::runtime::{LpvController, MAX_PARAMS};
use std::cell::RefCell;
use std::rc::Rc;
use support::Resources;

/// The synthetic data file of `support::data`, made strictly proper from the measured rates: the
/// structural rule the FMU declares and enforces (`controller::check_structure`, issue 12).
fn data(nk: usize, stiff: bool) -> hssv::lpv::data::ControllerData {
    let mut d = support::data(nk, stiff);
    for p in &mut d.points {
        for row in &mut p.dk {
            let n = row.len();
            for k in controller::MEASURED_RATES.into_iter().filter(|&k| k < n) {
                row[k] = 0.0;
            }
        }
    }
    d
}

type Log = Rc<RefCell<Vec<String>>>;

fn instantiate(uri: Option<&str>) -> (Result<Instance<HssvLpvController>, InstantiateError>, Log) {
    let log: Log = Rc::default();
    let sink = log.clone();
    let guid = xml::guid::<HssvLpvController>();
    let r = Instance::<HssvLpvController>::instantiate(
        "controller",
        true,
        Some(&guid),
        &guid,
        uri,
        false,
        Box::new(move |_s, _c, m| sink.borrow_mut().push(m.to_string())),
    );
    (r, log)
}

fn initialized(res: &Resources) -> Instance<HssvLpvController> {
    let (inst, log) = instantiate(Some(&hssv::cosim::loader::file_uri(&res.path)));
    let mut inst = inst.unwrap_or_else(|e| panic!("{e}; log {:?}", log.borrow()));
    assert_eq!(inst.setup_experiment(0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    inst
}

fn vr(name: &str) -> u32 {
    HssvLpvController::variables()
        .iter()
        .find(|v| v.name == name)
        .map(|v| v.vr)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

const OUTPUTS: [&str; 6] = PHYSICAL_CHANNELS;
/// docs/interfaces.md 3: the references and measured rates, the scheduling parameters and their
/// rates, the incidence measurements.
const INPUTS: [&str; 12] = {
    let (c, i) = (CONTROLLER_INPUTS, INCIDENCE_INPUTS);
    [
        c[0],
        c[1],
        c[2],
        c[3],
        c[4],
        c[5],
        "V",
        "sigma",
        "V_dot",
        "sigma_dot",
        i[0],
        i[1],
    ]
};

fn outputs(inst: &mut Instance<HssvLpvController>) -> [f64; 6] {
    let vrs: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let mut out = [0.0; 6];
    assert_eq!(inst.get_real(&vrs, &mut out), Status::Ok);
    out
}

fn set(inst: &mut Instance<HssvLpvController>, name: &str, x: f64) {
    assert_eq!(inst.set_real(&[vr(name)], &[x]), Status::Ok, "{name}");
}

#[test]
fn variable_table_passes_the_checks_and_matches_interfaces_md() {
    let vars = HssvLpvController::variables();
    let problems = xml::check_table(&vars);
    assert!(problems.is_empty(), "{problems:?}");
    let names = |c: Causality| -> Vec<&str> {
        vars.iter()
            .filter(|v| v.causality == c)
            .map(|v| v.name)
            .collect()
    };
    assert_eq!(names(Causality::Input), INPUTS);
    assert_eq!(names(Causality::Output), OUTPUTS);
    assert_eq!(names(Causality::Independent), ["time"]);
    assert_eq!(vr("time"), 0);
    for v in vars.iter().filter(|v| v.causality == Causality::Output) {
        assert_eq!(v.unit, Some("rad"));
        assert!(v.depends_on.contains(&"q_ref") && v.depends_on.contains(&"V"));
        assert!(!v.depends_on.contains(&"V_dot"));
    }
    let start = |n: &str| match vars.iter().find(|v| v.name == n).unwrap().access {
        hssv::fmi2::Access::Real { start, .. } => start,
        _ => None,
    };
    assert_eq!(start("V"), Some(75.0));
    assert_eq!(start("sigma"), Some(0.03));
    for n in CONTROLLER_INPUTS.into_iter().chain(["V_dot", "sigma_dot"]) {
        assert_eq!(start(n), Some(0.0), "{n}");
    }
    let info = HssvLpvController::info();
    assert!(info.needs_resources && info.provides_directional_derivative);
    let md = xml::model_description::<HssvLpvController>();
    assert!(md.contains("providesDirectionalDerivative=\"true\""));
    assert!(md.contains("dependencies="), "feedthrough declared");
}

#[test]
fn data_file_refusals_name_the_file_and_the_problem() {
    let good = data(3, false).to_json().unwrap();
    let mut wrong_schema = data(3, false);
    wrong_schema.schema_version = 2;
    let mut wrong_dims = data(3, false);
    wrong_dims.points[4].bk.pop();
    let mut wrong_name = data(3, false);
    wrong_name.scheduling.names[1] = "depth".into();
    let edited = {
        // Change one digit of a matrix entry, keeping the hash: a mismatch.
        let i = good.find("\"AK0\":[[").unwrap() + 9;
        let mut b = good.clone().into_bytes();
        b[i] = if b[i] == b'1' { b'2' } else { b'1' };
        String::from_utf8(b).unwrap()
    };
    let cases: Vec<(&str, Option<Vec<u8>>, &str)> = vec![
        ("missing", None, "cannot read"),
        (
            "truncated",
            Some(good.as_bytes()[..good.len() / 2].to_vec()),
            "content_sha256",
        ),
        (
            "edited byte",
            Some(edited.into_bytes()),
            "content_sha256 mismatch",
        ),
        (
            "schema",
            Some(wrong_schema.to_json().unwrap().into_bytes()),
            "schema_version 2",
        ),
        (
            "dimensions",
            Some(wrong_dims.to_json().unwrap().into_bytes()),
            "BK must be a finite 3x6 matrix",
        ),
        (
            "scheduling name",
            Some(wrong_name.to_json().unwrap().into_bytes()),
            "\"depth\"",
        ),
        ("not UTF-8", Some(vec![b'{', 0xff, 0xfe, b'}']), "not UTF-8"),
        ("empty", Some(Vec::new()), "content_sha256"),
    ];
    for (what, text, problem) in cases {
        let res = Resources::with_bytes(text.as_deref().unwrap_or(b""));
        if text.is_none() {
            std::fs::remove_file(res.file()).unwrap();
        }
        let (r, log) = instantiate(Some(&hssv::cosim::loader::file_uri(&res.path)));
        let e = match r {
            Err(InstantiateError::Model(ModelError::Resources(m))) => m,
            Err(other) => panic!("{what}: refused as {other:?}, not for its resources"),
            Ok(_) => panic!("{what}: accepted"),
        };
        let file = res.file().display().to_string();
        assert!(e.contains(&file), "{what}: {e} does not name {file}");
        assert!(e.contains(problem), "{what}: {e} does not say {problem}");
        assert!(
            log.borrow().iter().any(|m| m.contains(problem)),
            "{what}: logged"
        );
    }
    // No resource location at all.
    let (r, _) = instantiate(None);
    assert!(
        matches!(r, Err(InstantiateError::Resources { location: None })),
        "{:?}",
        r.err()
    );
    assert!(matches!(
        HssvLpvController::new(None),
        Err(hssv::fmi2::ModelError::Resources(m)) if m.contains("resources")
    ));
}

#[test]
fn every_resource_uri_form_is_accepted() {
    let res = Resources::new(&data(2, false));
    let p = res.path.display().to_string();
    let enc = hssv::cosim::loader::file_uri(&res.path);
    assert!(enc.contains("%20"), "the temp dir name has a space: {enc}");
    for uri in [
        enc.clone(),
        format!("{enc}/"),
        enc.replacen("file://", "file:", 1),
        enc.replacen("file://", "file://localhost", 1),
        p.clone(),
    ] {
        let (r, log) = instantiate(Some(&uri));
        assert!(r.is_ok(), "{uri}: {:?}", log.borrow());
    }
}

#[test]
fn native_run_commands_the_trim_and_follows_inputs() {
    let d = data(3, false);
    let res = Resources::new(&d);
    // Compare with the data as the FMU parses it (serde_json may round a value by 1 ulp).
    let d = hssv::lpv::data::ControllerData::from_json(&d.to_json().unwrap()).unwrap();
    let ctrl = LpvController::new(d.clone()).unwrap();
    let trim = |v: f64, s: f64| {
        ctrl.tables()
            .matrices(&[v, s, 0.0, 0.0], &[0.0; MAX_PARAMS])
            .4
    };
    // The DefaultExperiment (all inputs at their start values) holds the trim at V = 75, sigma = 0.03.
    let table = controller::simulate(&res.path, &[], Some(0.05), None).unwrap();
    assert_eq!(table.rows.len(), 51);
    let t75 = trim(75.0, 0.03);
    for row in &table.rows {
        assert_eq!(&row[1..], &t75, "t = {}", row[0]);
    }
    // Through the instance: outputs follow inputs set after a step (direct feedthrough).
    let mut inst = initialized(&res);
    assert_eq!(outputs(&mut inst), t75);
    assert_eq!(inst.do_step(0.0, 1e-3), Status::Ok);
    set(&mut inst, "V", 80.0);
    assert_eq!(outputs(&mut inst), trim(80.0, 0.03), "V set after the step");
    set(&mut inst, "q_ref", 0.1);
    let (.., dm, _) = ctrl
        .tables()
        .matrices(&[80.0, 0.03, 0.0, 0.0], &[0.0; MAX_PARAMS]);
    let out = outputs(&mut inst);
    for i in 0..6 {
        let want = trim(80.0, 0.03)[i] + dm[(i, 1)] * 0.1;
        assert!((out[i] - want).abs() < 1e-15, "{i}: {} vs {want}", out[i]);
    }
    // A sweep in V with a varying step: the same as the runtime stepped directly (in the FMU's
    // default discretization, the interpolated one).
    let mut direct = LpvController::new(d).unwrap();
    direct.set_exact(false);
    let mut t = 1e-3;
    for k in 0..200 {
        let v = 62.0 + 0.13 * k as f64;
        let h = if k % 3 == 0 { 2e-3 } else { 1e-3 };
        set(&mut inst, "V", v);
        set(&mut inst, "q", 0.02 * (k as f64 * 0.1).sin());
        let inp = hssv::lpv::runtime::Inputs {
            y: [
                0.0,
                0.1,
                0.0,
                0.0,
                0.02 * (k as f64 * 0.1).sin(),
                0.0,
                0.0,
                0.0,
            ],
            rho: [v, 0.03, 0.0, 0.0],
            rho_dot: [0.0; MAX_PARAMS],
        };
        if k == 0 {
            // Same state as the instance after its first step (q_ref was 0, V 75 then).
            let first = hssv::lpv::runtime::Inputs {
                y: [0.0; hssv::lpv::runtime::NY],
                rho: [75.0, 0.03, 0.0, 0.0],
                rho_dot: [0.0; MAX_PARAMS],
            };
            direct.step(&first, 1e-3, &mut |_| {}).unwrap();
        }
        assert_eq!(inst.do_step(t, h), Status::Ok);
        direct.step(&inp, h, &mut |_| {}).unwrap();
        t += h;
        // The shell steps over (t + h) - t, which may differ from h in the last bit.
        let (a, b) = (outputs(&mut inst), direct.command(&inp).u);
        for i in 0..6 {
            assert!((a[i] - b[i]).abs() <= 1e-14, "k = {k}: {a:?} vs {b:?}");
        }
    }
    assert!(
        inst.model()
            .controller()
            .state()
            .iter()
            .any(|x| x.abs() > 1e-6)
    );
}

#[test]
fn clamping_is_logged_once() {
    let res = Resources::new(&data(2, false));
    let (inst, log) = instantiate(Some(&hssv::cosim::loader::file_uri(&res.path)));
    let mut inst = inst.unwrap();
    set(&mut inst, "V", 150.0);
    assert_eq!(inst.setup_experiment(0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    // The clamp is reported once, by a Warning message, and the step that logs it answers
    // fmi2Warning (issue 13 item 4: the status agrees with the message); later steps are OK.
    for k in 0..10 {
        let want = if k == 0 { Status::Warning } else { Status::Ok };
        assert_eq!(inst.do_step(k as f64 * 1e-3, 1e-3), want, "step {k}");
    }
    let n = log
        .borrow()
        .iter()
        .filter(|m| m.contains("envelope"))
        .count();
    assert_eq!(n, 1, "{:?}", log.borrow());
    let msg = log
        .borrow()
        .iter()
        .find(|m| m.contains("envelope"))
        .cloned();
    assert!(
        msg.as_deref().is_some_and(|m| m.contains("V = 150 m/s")),
        "{msg:?}"
    );
}

#[test]
fn directional_derivatives_match_finite_differences() {
    let res = Resources::new(&data(3, false));
    let mut inst = initialized(&res);
    for (n, x) in [
        ("q_ref", 0.05),
        ("p", 0.01),
        ("r", -0.02),
        ("V", 66.0),
        ("sigma", 0.03),
    ] {
        set(&mut inst, n, x);
    }
    for _ in 0..5 {
        let t = inst.time();
        assert_eq!(inst.do_step(t, 1e-3), Status::Ok);
    }
    let unknowns: Vec<u32> = OUTPUTS.iter().map(|n| vr(n)).collect();
    let check = |inst: &mut Instance<HssvLpvController>, at: &str| {
        for name in INPUTS {
            let mut dv = [0.0; 6];
            assert_eq!(
                inst.directional_derivative(&unknowns, &[vr(name)], &[1.0], &mut dv),
                Status::Ok
            );
            let mut x = [0.0];
            inst.get_real(&[vr(name)], &mut x);
            let dh = match name {
                "V" => 1e-5,
                "sigma" => 1e-7,
                _ => 1e-6,
            };
            let u0 = outputs(inst);
            set(inst, name, x[0] + dh);
            let u1 = outputs(inst);
            set(inst, name, x[0]);
            for i in 0..6 {
                let fd = (u1[i] - u0[i]) / dh;
                assert!(
                    (fd - dv[i]).abs() < 1e-6 * fd.abs().max(1e-3),
                    "{at}: d {} / d {name}: {fd} vs {}",
                    OUTPUTS[i],
                    dv[i]
                );
            }
        }
    };
    check(&mut inst, "interior");
    set(&mut inst, "V", 70.0); // an interior grid line: right-sided
    check(&mut inst, "grid line V = 70");
    set(&mut inst, "V", 200.0); // clamped: zero
    check(&mut inst, "clamped");
    let mut dv = [1.0; 6];
    inst.directional_derivative(&unknowns, &[vr("V")], &[1.0], &mut dv);
    assert_eq!(dv, [0.0; 6]);
    // Several knowns at once: the sum of the columns.
    set(&mut inst, "V", 66.0);
    let mut both = [0.0; 6];
    let mut a = [0.0; 6];
    let mut b = [0.0; 6];
    inst.directional_derivative(&unknowns, &[vr("q"), vr("V")], &[2.0, -3.0], &mut both);
    inst.directional_derivative(&unknowns, &[vr("q")], &[2.0], &mut a);
    inst.directional_derivative(&unknowns, &[vr("V")], &[-3.0], &mut b);
    for i in 0..6 {
        assert!((both[i] - a[i] - b[i]).abs() < 1e-15);
    }
    // Unknowns must be outputs.
    assert_ne!(
        inst.directional_derivative(&[vr("q")], &[vr("q")], &[1.0], &mut [0.0]),
        Status::Ok
    );
}

#[test]
fn fmu_state_round_trip_continues_bit_for_bit() {
    let res = Resources::new(&data(4, true));
    let mut inst = initialized(&res);
    set(&mut inst, "q_ref", 0.1);
    for k in 0..10 {
        set(&mut inst, "V", 70.0 + k as f64);
        assert_eq!(inst.do_step(k as f64 * 1e-3, 1e-3), Status::Ok);
    }
    let snap = inst.snapshot();
    let bytes = inst.serialize(&snap).unwrap();
    let run = |inst: &mut Instance<HssvLpvController>| {
        let mut rows = Vec::new();
        for k in 10..20 {
            set(inst, "V", 70.0 + k as f64);
            assert_eq!(inst.do_step(k as f64 * 1e-3, 1e-3), Status::Ok);
            rows.push(outputs(inst));
        }
        rows
    };
    let first = run(&mut inst);
    let restored = inst.deserialize(&bytes).unwrap();
    inst.restore(&restored);
    assert_eq!(run(&mut inst), first);
}

/// Issue 13 item 4: a dimensionless scheduling parameter prints without a unit ("sigma = 0.036",
/// not "sigma = 0.036 1"; here 0.046, outside the test grid), a dimensional one with it.
#[test]
fn clamping_messages_print_units_properly() {
    let res = Resources::new(&data(2, false));
    let (inst, log) = instantiate(Some(&hssv::cosim::loader::file_uri(&res.path)));
    let mut inst = inst.unwrap();
    set(&mut inst, "sigma", 0.046);
    assert_eq!(inst.setup_experiment(0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.exit_initialization_mode(), Status::Ok);
    assert_eq!(inst.do_step(0.0, 1e-3), Status::Warning);
    let log = log.borrow();
    let msg = log
        .iter()
        .find(|m| m.contains("envelope"))
        .expect("a clamp message");
    assert!(msg.contains("sigma = 0.046 is outside"), "{msg}");
}

/// Issue 13 item 3: the scheduling inputs carry their physical domain; a value outside is refused
/// with fmi2Discard, naming the variable and the domain, and the input keeps its value.
#[test]
fn scheduling_inputs_outside_their_physical_domain_are_refused() {
    let res = Resources::new(&data(2, false));
    let (inst, log) = instantiate(Some(&hssv::cosim::loader::file_uri(&res.path)));
    let mut inst = inst.unwrap();
    let v = inst.table().by_name("V").unwrap().vr;
    let s = inst.table().by_name("sigma").unwrap().vr;
    let p = inst.table().by_name("p").unwrap().vr;
    // The fuzzer's finding: measured rates of -1e300 rad/s made the controller state NaN.
    assert_eq!(inst.set_real(&[p], &[-1e300]), Status::Discard);
    let last = log.borrow().last().cloned().unwrap_or_default();
    assert!(
        last.contains("p refused: its domain is [-100, 100] rad/s"),
        "{last}"
    );
    for (vr, x, needle) in [
        (v, -1.0, "V refused: its domain is [0, 1500] m/s"),
        (v, 1e308, "V refused: its domain is [0, 1500] m/s"),
        (s, 0.0, "sigma refused: its domain is [0.001, 0.25]"),
        (s, f64::INFINITY, "sigma refused"),
    ] {
        assert_eq!(inst.set_real(&[vr], &[x]), Status::Discard, "{x}");
        let last = log.borrow().last().cloned().unwrap_or_default();
        assert!(last.contains(needle), "{last}");
    }
    let mut out = [0.0; 2];
    assert_eq!(inst.setup_experiment(0.0, None), Status::Ok);
    assert_eq!(inst.enter_initialization_mode(), Status::Ok);
    assert_eq!(inst.get_real(&[v, s], &mut out), Status::Ok);
    assert_eq!(out, [75.0, 0.03], "the refused writes changed nothing");
}
