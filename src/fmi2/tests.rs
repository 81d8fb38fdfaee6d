//! Native tests of the shell on a toy model (a first-order lag), without a C importer. The same
//! rules are exercised through the real shared libraries in `tests/fmu_abi.rs`.

use super::instance::{Instance, InstantiateError, State};
use super::model::*;
use super::types::Status;
use super::xml;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::rc::Rc;

/// x' = (u - x)/tau; outputs y = x (no feedthrough) and yd = x + u (feedthrough).
/// A step is discarded when |x| exceeds `limit`.
#[derive(Clone, Serialize, Deserialize)]
struct Lag {
    tau: f64,
    limit: f64,
    u: f64,
    x: f64,
    /// Calls of `inputs_changed` (feedthrough refreshes) and of `initialization_outputs`.
    refreshes: usize,
    initial_refreshes: usize,
}

impl FmuModel for Lag {
    fn info() -> ModelInfo {
        ModelInfo {
            model_name: "Lag",
            model_identifier: "Lag",
            description: "first-order lag",
            version: "1",
            start_time: 0.0,
            stop_time: 1.0,
            step_size: 0.01,
            provides_directional_derivative: true,
            needs_resources: false,
        }
    }
    fn variables() -> Vec<Variable<Self>> {
        use Causality::*;
        use Variability::*;
        type V = Variable<Lag>;
        vec![
            V::real("time", 0, Independent, Continuous, |_| 0.0)
                .describe("time")
                .unit("s"),
            V::real("tau", 1, Parameter, Fixed, |m| m.tau)
                .real_setter(|m, v| m.tau = v, 0.1)
                .bounds(Some(1e-6), None)
                .describe("time constant")
                .unit("s"),
            V::real("limit", 2, Parameter, Tunable, |m| m.limit)
                .real_setter(|m, v| m.limit = v, 10.0)
                .describe("validity limit")
                .unit("m"),
            V::real("u", 3, Input, Continuous, |m| m.u)
                .real_setter(|m, v| m.u = v, 0.0)
                .describe("input")
                .unit("m"),
            V::real("y", 4, Output, Continuous, |m| m.x)
                .describe("state")
                .unit("m"),
            V::real("yd", 5, Output, Continuous, |m| m.x + m.u)
                .describe("state plus input")
                .unit("m")
                .depends_on(&["u"]),
        ]
    }
    fn new(_: Option<&std::path::Path>) -> Result<Self, ModelError> {
        Ok(Lag {
            tau: 0.1,
            limit: 10.0,
            u: 0.0,
            x: 0.0,
            refreshes: 0,
            initial_refreshes: 0,
        })
    }
    fn initialize(&mut self, _t0: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn initialization_outputs(&mut self, _t0: f64) -> Result<(), ModelError> {
        self.initial_refreshes += 1;
        Ok(())
    }
    fn inputs_changed(&mut self) -> bool {
        // yd's getter reads the input directly: nothing to recompute, nothing to check.
        self.refreshes += 1;
        false
    }
    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Log) -> Result<(), StepError> {
        // Exact solution over the step.
        let x = self.u + (self.x - self.u) * (-h / self.tau).exp();
        if x.abs() > self.limit {
            return Err(StepError::Discard {
                message: format!("|y| = {} exceeds limit", x.abs()),
                time: t,
            });
        }
        self.x = x;
        Ok(())
    }
    fn directional_derivative(
        &self,
        u: &[u32],
        _k: &[u32],
        dk: &[f64],
        du: &mut [f64],
    ) -> Result<(), ModelError> {
        for (i, &vr) in u.iter().enumerate() {
            du[i] = if vr == 5 { dk.iter().sum() } else { 0.0 };
        }
        Ok(())
    }
}

type Messages = Rc<RefCell<Vec<(Status, String)>>>;

fn instance() -> (Instance<Lag>, Messages) {
    let msgs: Messages = Rc::default();
    let sink = msgs.clone();
    let guid = xml::guid::<Lag>();
    let inst = Instance::<Lag>::instantiate(
        "lag",
        true,
        Some(&guid),
        &guid,
        None,
        false,
        Box::new(move |s, _c, m| sink.borrow_mut().push((s, m.to_string()))),
    )
    .expect("instantiate");
    (inst, msgs)
}

fn initialized(stop: Option<f64>) -> (Instance<Lag>, Messages) {
    let (mut i, m) = instance();
    assert_eq!(i.setup_experiment(0.0, stop), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    (i, m)
}

#[test]
fn the_toy_table_is_legal_and_its_xml_has_the_expected_structure() {
    assert!(
        xml::check_table(&Lag::variables()).is_empty(),
        "{:?}",
        xml::check_table(&Lag::variables())
    );
    let x = xml::model_description::<Lag>();
    let order = [
        "<CoSimulation",
        "<UnitDefinitions",
        "<LogCategories",
        "<DefaultExperiment",
        "<ModelVariables",
        "<ModelStructure",
    ];
    let pos: Vec<usize> = order
        .iter()
        .map(|t| x.find(t).unwrap_or_else(|| panic!("{t} missing")))
        .collect();
    assert!(pos.windows(2).all(|w| w[0] < w[1]), "schema order violated");
    assert!(x.contains(r#"<Unknown index="5" dependencies=""/>"#), "{x}");
    assert!(
        x.contains(r#"<Unknown index="6" dependencies="4"/>"#),
        "{x}"
    );
    assert!(!x.contains("generationDateAndTime"));
    let g = xml::guid::<Lag>();
    assert_eq!(g.len(), 38);
    assert_eq!(g, xml::guid::<Lag>(), "the GUID is deterministic");
    assert!(x.contains(&format!("guid=\"{g}\"")));
}

#[test]
fn a_wrong_guid_or_model_exchange_is_refused_with_a_message() {
    let guid = xml::guid::<Lag>();
    let msgs: Messages = Rc::default();
    let sink = msgs.clone();
    let r = Instance::<Lag>::instantiate(
        "a",
        true,
        Some("{x}"),
        &guid,
        None,
        false,
        Box::new(move |s, _c, m| sink.borrow_mut().push((s, m.to_string()))),
    );
    assert!(matches!(r, Err(InstantiateError::GuidMismatch { ref given, .. }) if given == "{x}"));
    assert!(msgs.borrow()[0].1.contains("does not match"));
    let r = Instance::<Lag>::instantiate(
        "a",
        false,
        Some(&guid),
        &guid,
        None,
        false,
        Box::new(|_, _, _| {}),
    );
    assert!(matches!(
        r,
        Err(InstantiateError::ModelExchange { model: "Lag" })
    ));
    let r = Instance::<Lag>::instantiate(
        " ",
        true,
        Some(&guid),
        &guid,
        None,
        false,
        Box::new(|_, _, _| {}),
    );
    assert!(matches!(r, Err(InstantiateError::EmptyName)));
}

#[test]
fn illegal_call_sequences_answer_error_and_end_the_instance() {
    let (mut i, msgs) = instance();
    let mut y = [0.0];
    // Get is not allowed before initialization mode in FMI 2.0.
    assert!(
        i.check_state(super::instance::Call::Get, "fmi2GetReal")
            .is_err()
    );
    assert_eq!(i.state(), State::Error);
    assert!(
        msgs.borrow()
            .last()
            .unwrap()
            .1
            .contains("illegal call sequence")
    );
    // Error allows Get and Reset.
    assert!(
        i.check_state(super::instance::Call::DoStep, "fmi2DoStep")
            .is_err()
    );
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.state(), State::Instantiated);
    // EnterInitializationMode needs SetupExperiment first.
    assert_eq!(i.enter_initialization_mode(), Status::Error);
    let (mut i, _m) = initialized(None);
    assert_eq!(i.get_real(&[4], &mut y), Status::Ok);
    // A fixed parameter cannot be set after initialization.
    assert_eq!(i.set_real(&[1], &[0.2]), Status::Error);
}

#[test]
fn time_is_checked_adopted_and_the_stop_time_honoured() {
    let (mut i, msgs) = initialized(Some(0.02));
    assert_eq!(i.set_real(&[3], &[1.0]), Status::Ok);
    assert_eq!(i.do_step(0.0, 0.01), Status::Ok);
    // Within tolerance: adopted.
    assert_eq!(i.do_step(0.01 + 1e-13, 0.01 - 1e-13), Status::Ok);
    assert_eq!(i.time(), 0.02);
    let (mut i2, _m) = initialized(Some(0.02));
    assert_eq!(i2.do_step(0.001, 0.01), Status::Error);
    let (mut i3, _m) = initialized(Some(0.02));
    assert_eq!(i3.do_step(0.0, 0.03), Status::Error);
    assert!(!msgs.borrow().iter().any(|(s, _)| *s >= Status::Error));
    let (mut i4, _m) = initialized(None);
    assert_eq!(i4.do_step(0.0, 0.0), Status::Error);
    let (mut i5, _m) = initialized(None);
    assert_eq!(i5.do_step(0.0, f64::NAN), Status::Error);
}

#[test]
fn nan_and_out_of_range_writes_are_refused_without_changing_anything() {
    let (mut i, msgs) = instance();
    assert_eq!(i.set_real(&[1], &[-1.0]), Status::Discard);
    assert_eq!(i.set_real(&[3, 1], &[1.0, f64::NAN]), Status::Discard);
    assert_eq!(i.model().u, 0.0, "a refused call writes nothing");
    assert!(msgs.borrow().last().unwrap().1.contains("tau"));
    assert_eq!(i.set_real(&[99], &[1.0]), Status::Error);
}

#[test]
fn a_discarded_step_reports_terminated_and_the_last_successful_time() {
    let (mut i, _m) = initialized(None);
    assert_eq!(i.set_real(&[2], &[0.5]), Status::Ok, "limit is tunable");
    assert_eq!(i.set_real(&[3], &[1.0]), Status::Ok);
    let mut t = 0.0;
    let status = loop {
        let s = i.do_step(t, 0.05);
        if s != Status::Ok {
            break s;
        }
        t += 0.05;
    };
    assert_eq!(status, Status::Discard);
    assert_eq!(i.state(), State::StepFailed);
    assert_eq!(
        i.get_boolean_status(super::types::FMI2_TERMINATED),
        Ok(true)
    );
    assert_eq!(
        i.get_real_status(super::types::FMI2_LAST_SUCCESSFUL_TIME),
        Ok(t)
    );
    assert_eq!(
        i.get_real_status(super::types::FMI2_DO_STEP_STATUS),
        Err(Status::Discard)
    );
    assert_eq!(
        i.state(),
        State::StepFailed,
        "an unserved status query changes nothing"
    );
}

#[test]
fn serialized_states_round_trip_and_foreign_or_corrupt_bytes_are_refused() {
    let (mut i, _m) = initialized(None);
    i.set_real(&[3], &[1.0]);
    i.do_step(0.0, 0.03);
    let snap = i.snapshot();
    let bytes = i.serialize(&snap).unwrap();
    i.do_step(0.03, 0.03);
    let mut y_direct = [0.0];
    i.get_real(&[4], &mut y_direct);
    let back = i.deserialize(&bytes).unwrap();
    i.restore(&back);
    i.do_step(0.03, 0.03);
    let mut y_again = [0.0];
    i.get_real(&[4], &mut y_again);
    assert_eq!(
        y_direct[0].to_bits(),
        y_again[0].to_bits(),
        "bit-for-bit continuation"
    );

    let mut corrupt = bytes.clone();
    let mid = corrupt.len() / 2;
    corrupt[mid] ^= 1;
    assert!(i.deserialize(&corrupt).is_err());
    assert!(i.deserialize(&bytes[..bytes.len() - 1]).is_err());
    let mut foreign = bytes.clone();
    foreign[15] ^= 0xff;
    assert!(i.deserialize(&foreign).is_err());
    assert!(i.deserialize(b"garbage").is_err());
}

#[test]
fn directional_derivatives_check_their_references() {
    let (mut i, _m) = initialized(None);
    let mut du = [0.0];
    assert_eq!(
        i.directional_derivative(&[5], &[3], &[2.0], &mut du),
        Status::Ok
    );
    assert_eq!(du[0], 2.0);
    let (mut i, _m) = initialized(None);
    assert_eq!(
        i.directional_derivative(&[3], &[5], &[2.0], &mut du),
        Status::Error
    );
}

#[test]
fn resource_locations_are_parsed_leniently() {
    use super::instance::parse_resource_location as p;
    use std::path::PathBuf;
    let want = Some(PathBuf::from("/tmp/a b/resources"));
    assert_eq!(p(Some("file:///tmp/a%20b/resources")), want);
    assert_eq!(p(Some("file:///tmp/a%20b/resources/")), want);
    assert_eq!(p(Some("file:/tmp/a%20b/resources")), want);
    assert_eq!(p(Some("file://localhost/tmp/a%20b/resources/")), want);
    assert_eq!(p(Some("/tmp/a b/resources")), want);
    assert_eq!(p(Some("")), None);
    assert_eq!(p(None), None);
    assert_eq!(p(Some("http://x/y")), None);
    assert_eq!(p(Some("file://otherhost/x")), None);
}

/// Issue 13 item 2: a length that lies (nvr = 2^40 over a one-element array) is trusted only up to
/// the first unknown value reference, for every getter and setter: element 1 is never read or
/// written (the closures panic if it were), and the answer is a logged fmi2Error.
#[test]
fn a_lying_length_is_never_trusted_past_the_first_unknown_reference() {
    const HUGE: usize = 1 << 40;
    let vr_at = |k: usize| {
        assert_eq!(k, 0, "element {k} of a one-element array was read");
        99
    };
    let only_first = |k: usize| assert_eq!(k, 0, "element {k} was touched");
    let (mut i, msgs) = initialized(None);
    let s = i.get_real_with(HUGE, vr_at, &mut |k, _| only_first(k));
    assert_eq!(s, Status::Error);
    assert!(
        msgs.borrow()
            .last()
            .unwrap()
            .1
            .contains("value reference 99")
    );
    for call in 0..5 {
        let (mut i, msgs) = initialized(None);
        let s = match call {
            0 => i.get_integer_with(HUGE, vr_at, &mut |k, _| only_first(k)),
            1 => i.get_boolean_with(HUGE, vr_at, &mut |k, _| only_first(k)),
            2 => i.set_real_with(HUGE, vr_at, |k| {
                only_first(k);
                1.0
            }),
            3 => i.set_integer_with(HUGE, vr_at, |k| {
                only_first(k);
                1
            }),
            _ => i.set_boolean_with(HUGE, vr_at, |k| {
                only_first(k);
                true
            }),
        };
        assert_eq!(s, Status::Error, "call {call}");
        assert!(
            msgs.borrow()
                .last()
                .unwrap()
                .1
                .contains("value reference 99"),
            "call {call}: {:?}",
            msgs.borrow()
        );
    }
    // A refused element stops a setter the same way, whatever the claimed length: a value outside
    // the domain at element 0.
    let (mut i, _) = instance();
    let s = i.set_real_with(
        HUGE,
        |k| {
            assert_eq!(k, 0);
            1
        },
        |k| {
            assert_eq!(k, 0);
            -1.0
        },
    );
    assert_eq!(s, Status::Discard);
    // Directional derivatives: references checked one by one.
    let (mut i, _) = initialized(None);
    assert_eq!(
        i.check_derivative_references(HUGE, &vr_at, HUGE, &vr_at),
        Status::Error
    );
}

/// Issue 13 item 3: no Real leaves the shell non-finite with fmi2OK. The toy's output yd = x + u
/// overflows when x and u approach f64::MAX (u has no declared domain here); the step that makes it
/// non-finite answers fmi2Error naming yd, and so does every later fmi2GetReal of it.
#[test]
fn a_non_finite_output_is_never_returned_with_ok() {
    let (mut i, msgs) = initialized(None);
    assert_eq!(i.set_real(&[2], &[f64::MAX]), Status::Ok, "limit");
    assert_eq!(i.set_real(&[3], &[1e308]), Status::Ok, "u");
    let mut t = 0.0;
    let mut status = Status::Ok;
    for _ in 0..200 {
        status = i.do_step(t, 0.01);
        if status != Status::Ok {
            break;
        }
        t += 0.01;
    }
    assert_eq!(status, Status::Error);
    let last = msgs.borrow().last().unwrap().1.clone();
    assert!(last.contains("yd") && last.contains("non-finite"), "{last}");
    let mut y = [0.0; 2];
    assert_eq!(i.get_real(&[4, 5], &mut y), Status::Error);
    let last = msgs.borrow().last().unwrap().1.clone();
    assert!(last.contains("yd is not finite (inf)"), "{last}");
    assert!(
        y[0].is_finite() && y[0] > 1e307,
        "y before yd was handed out: {y:?}"
    );
    assert_eq!(y[1], 0.0, "the non-finite yd was not written");
}

/// Issue 13 item 3: a refusal names the variable, the value and the domain, with its unit.
#[test]
fn a_refused_write_names_the_variable_and_its_domain() {
    let (mut i, msgs) = instance();
    assert_eq!(i.set_real(&[1], &[-1.0]), Status::Discard);
    let last = msgs.borrow().last().unwrap().1.clone();
    assert!(
        last.contains("value -1 s for tau refused: its domain is >= 0.000001 s")
            || last.contains("value -1 s for tau refused: its domain is >= 1e-6 s"),
        "{last}"
    );
}

#[test]
fn outputs_kept_for_get_real_follow_every_change_of_the_model() {
    // fmi2GetReal answers from the values the last step computed (Core::computed); every later
    // write, restore or reset must show through.
    let get = |i: &mut Instance<Lag>| {
        let mut v = [0.0; 2];
        assert_eq!(i.get_real(&[4, 5], &mut v), Status::Ok);
        v
    };
    let (mut i, _m) = initialized(None);
    i.set_real(&[3], &[1.0]);
    i.do_step(0.0, 0.03);
    let after_step = get(&mut i);
    let snap = i.snapshot();
    // A write without a feedthrough refresh (Lag keeps the default inputs_changed) still shows.
    i.set_real(&[3], &[2.0]);
    let [y, yd] = get(&mut i);
    assert_eq!((y, yd), (after_step[0], after_step[0] + 2.0));
    i.do_step(0.03, 0.03);
    assert_ne!(get(&mut i)[0], after_step[0]);
    i.restore(&snap);
    assert_eq!(get(&mut i), after_step);
    let bytes = i.serialize(&snap).unwrap();
    i.do_step(0.03, 0.03);
    let back = i.deserialize(&bytes).unwrap();
    i.restore(&back);
    assert_eq!(get(&mut i), after_step);
    assert_eq!(i.reset(), Status::Ok);
    assert_eq!(i.setup_experiment(0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    assert_eq!(get(&mut i), [0.0, 0.0]);
}

#[test]
fn the_typed_constructors_fill_in_the_roles_of_the_long_form() {
    type V = Variable<Lag>;
    let same = |a: &V, b: &V| {
        assert_eq!(
            (a.name, a.vr, a.causality, a.variability, a.initial),
            (b.name, b.vr, b.causality, b.variability, b.initial)
        );
        assert_eq!(
            (a.unit, a.description, a.min, a.max),
            (b.unit, b.description, b.min, b.max)
        );
        assert_eq!(a.access.base_type(), b.access.base_type());
        assert_eq!(
            (a.access.settable(), a.access.has_start()),
            (b.access.settable(), b.access.has_start())
        );
    };
    use Causality::*;
    use Variability::*;
    same(
        &V::time(0, |m| m.x),
        &V::real("time", 0, Independent, Continuous, |m| m.x)
            .unit("s")
            .describe("Simulation time"),
    );
    same(
        &V::input("u", 3, field!(u), 0.5),
        &V::real("u", 3, Input, Continuous, |m| m.u).real_setter(|m, v| m.u = v, 0.5),
    );
    same(
        &V::output("y", 4, |m| m.x),
        &V::real("y", 4, Output, Continuous, |m| m.x),
    );
    same(
        &V::parameter("tau", 1, field!(tau), 0.1),
        &V::real("tau", 1, Parameter, Fixed, |m| m.tau).real_setter(|m, v| m.tau = v, 0.1),
    );
    same(
        &V::parameter("n", 1, (|_| 2, |_, _| {}), 2),
        &V::integer("n", 1, Parameter, Fixed, |_| 2).integer_setter(|_, _| {}, 2),
    );
    same(
        &V::parameter("on", 1, (|_| true, |_, _| {}), true),
        &V::boolean("on", 1, Parameter, Fixed, |_| true).boolean_setter(|_, _| {}, true),
    );
    same(
        &V::calculated("k", 6, |m| 1.0 / m.tau),
        &V::real("k", 6, CalculatedParameter, Fixed, |m| 1.0 / m.tau),
    );
    // field! reads and writes the same field.
    let (get, set): Accessor<Lag, f64> = field!(limit);
    let mut m = Lag::new(None).unwrap();
    set(&mut m, 3.5);
    assert_eq!((get(&m), m.limit), (3.5, 3.5));
    match V::parameter("limit", 2, field!(limit), 10.0).access {
        Access::Real {
            start: Some(s),
            set: Some(_),
            ..
        } => assert_eq!(s, 10.0),
        _ => panic!("a Real parameter with a setter and a start value"),
    }
}

/// Outputs are brought up to date lazily, at the first read after a write: a master that sets the
/// inputs and steps pays for no refresh (issue 11); one that reads in between gets fresh outputs,
/// in initialization mode too (the initial outputs follow the start values, issue 10).
#[test]
fn outputs_refresh_at_the_first_read_after_writes_only() {
    let (mut i, _m) = instance();
    assert_eq!(i.setup_experiment(0.0, None), Status::Ok);
    assert_eq!(i.enter_initialization_mode(), Status::Ok);
    let mut y = [0.0; 2];
    assert_eq!(i.get_real(&[4, 5], &mut y), Status::Ok);
    assert_eq!(
        i.snapshot().model.initial_refreshes,
        1,
        "the first read in initialization mode"
    );
    assert_eq!(i.get_real(&[4, 5], &mut y), Status::Ok);
    assert_eq!(i.set_real(&[3], &[0.5]), Status::Ok);
    assert_eq!(i.set_real(&[3], &[1.5]), Status::Ok);
    assert_eq!(
        i.snapshot().model.initial_refreshes,
        1,
        "writes alone do not refresh"
    );
    assert_eq!(i.get_real(&[5], &mut y[..1]), Status::Ok);
    assert_eq!(y[0], 1.5, "yd = x + u at the start");
    assert_eq!(
        i.snapshot().model.initial_refreshes,
        2,
        "one refresh for the two writes"
    );
    assert_eq!(i.exit_initialization_mode(), Status::Ok);
    // Set, step, read: the step computes the outputs; no feedthrough refresh.
    for k in 0..3 {
        assert_eq!(i.set_real(&[3], &[1.0 + k as f64]), Status::Ok);
        assert_eq!(i.do_step(0.01 * k as f64, 0.01), Status::Ok);
        assert_eq!(i.get_real(&[4, 5], &mut y), Status::Ok);
    }
    assert_eq!(i.snapshot().model.refreshes, 0);
    // Set, read: one refresh, and the read shows the write.
    assert_eq!(i.set_real(&[3], &[7.0]), Status::Ok);
    assert_eq!(i.get_real(&[4, 5], &mut y), Status::Ok);
    assert_eq!(y[1], y[0] + 7.0);
    assert_eq!(i.get_boolean(&[], &mut []), Status::Ok);
    assert_eq!(i.snapshot().model.refreshes, 1);
}

#[test]
fn the_handle_registry_holds_more_instances_than_its_lock_free_part() {
    use super::export::{free_instance, instantiate, is_live, setup_experiment};
    use super::types::{FMI2_CO_SIMULATION, Fmi2CallbackFunctions};
    use std::ffi::CString;
    let guid = xml::guid::<Lag>();
    let c_guid = CString::new(guid.clone()).unwrap();
    let callbacks = Fmi2CallbackFunctions {
        logger: None,
        allocate_memory: None,
        free_memory: None,
        step_finished: None,
        component_environment: std::ptr::null_mut(),
    };
    // More than the 64 slots read without a lock: the rest go to the locked list.
    let handles: Vec<_> = (0..100)
        .map(|k| {
            let name = CString::new(format!("lag{k}")).unwrap();
            // SAFETY: valid C strings and callbacks that outlive the call.
            unsafe {
                instantiate::<Lag>(
                    &guid,
                    name.as_ptr(),
                    FMI2_CO_SIMULATION,
                    c_guid.as_ptr(),
                    std::ptr::null(),
                    &callbacks,
                    0,
                    0,
                )
            }
        })
        .collect();
    for &c in &handles {
        assert!(!c.is_null() && is_live::<Lag>(c));
        // SAFETY: a live handle.
        let s = unsafe { setup_experiment::<Lag>(c, 0, 0.0, 0.0, 0, 0.0) };
        assert_eq!(s, Status::Ok.raw());
    }
    for &c in handles.iter().step_by(2) {
        // SAFETY: a live handle, freed once.
        unsafe { free_instance::<Lag>(c) };
    }
    for (k, &c) in handles.iter().enumerate() {
        assert_eq!(is_live::<Lag>(c), k % 2 == 1, "handle {k}");
    }
    for &c in handles.iter().skip(1).step_by(2) {
        // SAFETY: a live handle, freed once.
        unsafe { free_instance::<Lag>(c) };
    }
    assert!(handles.iter().all(|&c| !is_live::<Lag>(c)));
    // A freed handle is refused, not used.
    // SAFETY: the registry refuses it before any dereference.
    let s = unsafe { setup_experiment::<Lag>(handles[70], 0, 0.0, 0.0, 0, 0.0) };
    assert_eq!(s, Status::Error.raw());
}
