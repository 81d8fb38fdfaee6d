//! The FMU loader and the instance wrapper, against the C fixture FMU.

#[path = "fixtures/cosim_support.rs"]
mod support;

use hssv::cosim::{CosimError, Fmu, InstanceOptions, LogLevel, Status, VarType};

fn quiet() -> InstanceOptions {
    InstanceOptions {
        log_level: LogLevel::Off,
        ..InstanceOptions::default()
    }
}

#[test]
fn loads_an_unpacked_folder_and_a_zip_archive() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    let md = fmu.model_description();
    assert_eq!(md.guid, support::GUID);
    assert_eq!(md.co_simulation.model_identifier, "c_feedthrough");
    assert_eq!(md.variable("steps").unwrap().ty, VarType::Integer);
    assert_eq!(fmu.version(), "2.0");
    assert_eq!(fmu.types_platform(), "default");

    let archive = fx.tmp.path().join("c_feedthrough.fmu");
    support::zip_fmu(&fx.root, &archive);
    let zipped = Fmu::load(&archive).unwrap();
    let extracted = zipped.root().to_path_buf();
    assert!(
        extracted
            .join("binaries/linux64/c_feedthrough.so")
            .is_file()
    );
    let inst = zipped.instantiate("z", &quiet()).unwrap();
    drop(inst);
    drop(zipped);
    assert!(
        !extracted.exists(),
        "the extracted archive is removed with the last user"
    );
}

#[test]
fn every_missing_symbol_is_named() {
    let fx = support::build(&["-DFIXTURE_OMIT_SYMBOLS"]);
    let err = Fmu::load(&fx.root).unwrap_err();
    match &err {
        CosimError::MissingSymbols { names, .. } => {
            assert_eq!(names, &["fmi2CancelStep", "fmi2GetStringStatus"]);
        }
        other => panic!("expected MissingSymbols, got {other}"),
    }
    let text = err.to_string();
    assert!(
        text.contains("fmi2CancelStep") && text.contains("fmi2GetStringStatus"),
        "{text}"
    );
}

#[test]
fn a_missing_library_names_the_expected_path() {
    let fx = support::build(&[]);
    std::fs::remove_file(fx.root.join("binaries/linux64/c_feedthrough.so")).unwrap();
    let err = Fmu::load(&fx.root).unwrap_err().to_string();
    assert!(
        err.contains("binaries/linux64/c_feedthrough.so") && err.contains("not found"),
        "{err}"
    );
}

#[test]
fn the_guid_is_passed_and_a_mismatch_reports_the_fmus_log() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    let inst = fmu.instantiate("ok", &quiet()).unwrap();
    let log = inst.log().messages();
    assert!(log[0].message.contains(support::GUID), "{log:?}");

    let md = fx.root.join("modelDescription.xml");
    let xml = std::fs::read_to_string(&md)
        .unwrap()
        .replace(support::GUID, "{stale}");
    std::fs::write(&md, xml).unwrap();
    let stale = Fmu::load(&fx.root).unwrap();
    match stale.instantiate("bad", &quiet()).unwrap_err() {
        CosimError::Instantiate { instance, messages } => {
            assert_eq!(instance, "bad");
            assert_eq!(messages.len(), 1);
            assert_eq!(messages[0].status, Status::Error);
            assert!(
                messages[0].message.contains("GUID mismatch")
                    && messages[0].message.contains("{stale}")
            );
        }
        other => panic!("expected Instantiate, got {other}"),
    }
}

#[test]
fn logger_formats_varargs_and_keeps_percent_signs_and_the_resource_uri() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    assert!(fmu.resource_location().starts_with("file:///"));
    assert!(
        fmu.resource_location()
            .ends_with("/fmu%20dir%20100%25/resources"),
        "{}",
        fmu.resource_location()
    );
    let inst = fmu.instantiate("plant", &quiet()).unwrap();
    let m = &inst.log().messages()[0];
    assert_eq!(m.instance, "plant");
    assert_eq!(m.category, "logStatusInfo");
    assert_eq!(m.status, Status::Ok);
    assert_eq!(
        m.message,
        format!(
            "instantiated 'plant' with GUID {}; resources at {}; 100% ok",
            support::GUID,
            fmu.resource_location()
        )
    );
}

#[test]
fn drop_frees_the_instance() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    // A second handle on the same library (dlopen is reference counted) to read the counter.
    // SAFETY: the fixture exports `int fixture_live_instances(void)`.
    let lib = unsafe { libloading::Library::new(fmu.library_path()) }.unwrap();
    // SAFETY: signature as declared in c_feedthrough.c.
    let live =
        unsafe { lib.get::<unsafe extern "C" fn() -> i32>(b"fixture_live_instances\0") }.unwrap();
    // SAFETY: no arguments, reads a counter.
    let count = || unsafe { live() };
    assert_eq!(count(), 0);
    let a = fmu.instantiate("a", &quiet()).unwrap();
    let b = fmu.instantiate("b", &quiet()).unwrap();
    assert_eq!(count(), 2);
    drop(a);
    assert_eq!(count(), 1);
    drop(b);
    assert_eq!(count(), 0);
}

#[test]
fn get_set_step_state_and_status_round_trip() {
    let fx = support::build(&[]);
    let fmu = Fmu::load(&fx.root).unwrap();
    let inst = fmu.instantiate("i", &quiet()).unwrap();
    inst.setup_experiment(None, 0.0, Some(1.0)).unwrap();
    inst.set_real(&[4, 5], &[2.0, 3.0]).unwrap(); // k, x0
    inst.set_integer(&[1], &[10]).unwrap(); // offset
    inst.set_boolean(&[1], &[true]).unwrap(); // negate
    inst.set_string(&[0], &["renamed 50%"]).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.set_real(&[1], &[0.5]).unwrap(); // u
    inst.exit_initialization_mode().unwrap();
    let mut r = [0.0; 2];
    inst.get_real(&[2, 3], &mut r).unwrap();
    assert_eq!(r, [3.0, -1.0]); // x = x0, y = -k u
    assert_eq!(inst.get_string(&[0]).unwrap(), ["renamed 50%"]);

    let saved = inst.get_fmu_state().unwrap();
    let bytes = inst.serialize_fmu_state(&saved).unwrap();
    inst.do_step(0.0, 0.1, true).unwrap();
    let mut after = [0.0; 1];
    inst.get_real(&[2], &mut after).unwrap();
    let expected = 0.5 + (3.0 - 0.5) * (-0.1f64).exp();
    assert!((after[0] - expected).abs() < 1e-15);
    let mut steps = [0];
    inst.get_integer(&[0], &mut steps).unwrap();
    assert_eq!(steps, [11]);
    let mut positive = [false];
    inst.get_boolean(&[0], &mut positive).unwrap();
    assert_eq!(positive, [true]);
    assert_eq!(inst.last_successful_time().unwrap(), 0.1);

    inst.set_fmu_state(&saved).unwrap();
    inst.get_real(&[2], &mut after).unwrap();
    assert_eq!(after[0], 3.0);
    saved.free().unwrap();
    let restored = inst.deserialize_fmu_state(&bytes).unwrap();
    inst.do_step(0.0, 0.1, true).unwrap();
    inst.set_fmu_state(&restored).unwrap();
    inst.get_real(&[2], &mut after).unwrap();
    assert_eq!(after[0], 3.0);
    drop(restored);

    // Non-OK statuses are typed errors with the FMU's words.
    match inst.get_real(&[99], &mut after).unwrap_err() {
        CosimError::Fmi {
            function,
            status,
            messages,
            ..
        } => {
            assert_eq!((function, status), ("fmi2GetReal", Status::Error));
            assert!(messages[0].message.contains("unknown value reference 99"));
        }
        other => panic!("{other}"),
    }
    assert!(matches!(
        inst.deserialize_fmu_state(b"junk"),
        Err(CosimError::Fmi { .. })
    ));
    assert!(matches!(
        inst.cancel_step(),
        Err(CosimError::Fmi {
            status: Status::Error,
            ..
        })
    ));
    // A wrong buffer length is refused before the FMU is called.
    assert!(matches!(
        inst.get_real(&[1, 2], &mut after),
        Err(CosimError::Config(_))
    ));

    inst.terminate().unwrap();
    inst.reset().unwrap();
    inst.setup_experiment(None, 0.0, None).unwrap();
    inst.enter_initialization_mode().unwrap();
    inst.exit_initialization_mode().unwrap();
    inst.get_real(&[2], &mut after).unwrap();
    assert_eq!(after[0], 1.0, "reset restores the start values");
}

#[test]
fn malformed_model_description_is_an_error_naming_the_file() {
    let fx = support::build(&[]);
    std::fs::write(
        fx.root.join("modelDescription.xml"),
        "<fmiModelDescription fmiVersion=\"2.0\"",
    )
    .unwrap();
    let err = Fmu::load(&fx.root).unwrap_err().to_string();
    assert!(err.contains("modelDescription.xml"), "{err}");
}
